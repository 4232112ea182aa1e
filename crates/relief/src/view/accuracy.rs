//! The panel's accuracy measurement: the view's hit error against the CPU reference tracer.

use super::*;
use anyhow::Result;
use relief_render::{Gpu, Scene, Shading};

/// The size the accuracy is measured at: the scene's aspect, at most 480×270 rays, so that
/// the f64 reference takes about a second on two cores.
pub fn accuracy_size(width: u32, height: u32) -> (u32, u32) {
    let k = (480.0 / width.max(1) as f32)
        .min(270.0 / height.max(1) as f32)
        .min(1.0);
    (
        ((width as f32 * k).round() as u32).max(1),
        ((height as f32 * k).round() as u32).max(1),
    )
}

/// Each shading's hit error against the CPU reference (one per height scale and tiling) at
/// `size`, as lines for the panel: the figures `relief bench` reports, for this view.
pub fn measure_accuracy(
    gpu: &Gpu,
    scene: &Scene,
    shadings: &[(&str, Shading)],
    height: &relief_core::HeightMap,
    size: (u32, u32),
    rays: relief_render::accuracy::ReferenceRays,
) -> Result<Accuracy> {
    // The reference for each height scale, tiling and depth offset (which of a mesh's
    // fragments are seen, for the shader's rays), traced once.
    type Key = (f32, glam::Vec2, bool);
    let mut references: Vec<(Key, Option<Vec<Option<relief_core::trace::Hit>>>)> = Vec::new();
    let mut lines = Vec::new();
    let mut heatmaps = Vec::new();
    for (label, shading) in shadings {
        let s = Scene {
            shading: *shading,
            scissor: None,
            viewport: None,
            ..*scene
        };
        let key = (shading.height_scale, shading.uv_scale, shading.depth_offset);
        let at = match references.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                references.push((key, None));
                references.len() - 1
            }
        };
        let (st, errors) =
            relief_render::accuracy::hit_error(gpu, &s, height, size, rays, &mut references[at].1)?;
        heatmaps.push(relief_core::heatmap::error_heatmap(&errors, size.0, size.1));
        let prefix = format!("{label}{}", shading.technique.name());
        lines.push(if st.pixels == 0 {
            format!("{prefix}: no pixel of the quad in view")
        } else {
            format!(
                "{prefix}: hit error p99 {:.3}, mean {:.3} texels, {:.1}% over one; {:.1} \
                 samples/px (max {:.0})",
                st.p99,
                st.mean,
                st.over_one * 100.0,
                st.mean_samples,
                st.max_samples
            )
        });
    }
    lines.push(format!("(at {}×{} rays)", size.0, size.1));
    Ok(Accuracy { lines, heatmaps })
}
