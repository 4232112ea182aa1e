//! `relief render --compare a,b,c`: one view, several techniques, tiled and labelled.

use anyhow::Result;
use relief_core::label::{draw_text, fill_rect, text_height};
use relief_render::accuracy::render_samples;
use relief_render::{Gpu, Offscreen, Scene, Shading, Technique};

/// Tiles per row: up to three, two for four (2 × 2 rather than a row of three and one alone).
fn tile_columns(n: u32) -> u32 {
    if n == 4 {
        2
    } else {
        n.clamp(1, 3)
    }
}

/// Renders `scene` once per technique and tiles the results (see [`tile_columns`]), each labelled
/// with its name, median GPU (or wall) time over a few frames and mean height samples per pixel.
/// Returns RGBA8 pixels and the tiled size.
pub fn tiles(
    gpu: &Gpu,
    target: &mut Offscreen,
    scene: &Scene,
    techniques: &[Technique],
    w: u32,
    h: u32,
) -> Result<(Vec<u8>, u32, u32)> {
    let cols = tile_columns(techniques.len() as u32);
    let rows = (techniques.len() as u32).div_ceil(cols);
    // Tiles left empty in the last row show the scene's background, not transparency.
    let srgb = |c: f64| {
        (relief_core::material::linear_to_srgb(c.clamp(0.0, 1.0) as f32) * 255.0).round() as u8
    };
    let [r, g, b, _] = scene.clear;
    let background = image::Rgba([srgb(r), srgb(g), srgb(b), 255]);
    let mut out = image::RgbaImage::from_pixel(w * cols, h * rows, background);
    let scale = (w / 320).clamp(1, 4);
    for (i, &t) in techniques.iter().enumerate() {
        let s = Scene {
            shading: Shading {
                technique: t,
                ..scene.shading
            },
            ..*scene
        };
        let pixels = target.render(gpu, &s)?;
        let timing = target.time(gpu, &s, 1, 5)?;
        // Counted from a half-float target where the adapter cannot render RGBA32F (GL).
        let hits = render_samples(gpu, &s, w, h)?;
        let drawn: Vec<f32> = hits.pixels.iter().flatten().map(|p| p[3]).collect();
        let samples = drawn.iter().sum::<f32>() / drawn.len().max(1) as f32;
        let mut tile = image::RgbaImage::from_raw(w, h, pixels).expect("tile size");
        let label = format!(
            "{}  {:.2} ms  {:.1} samples/px",
            t.name(),
            timing.median_ms(),
            samples
        );
        let bar = text_height(scale) + 6 * scale;
        fill_rect(&mut tile, 0, 0, w, bar, [0, 0, 0, 200]);
        draw_text(
            &mut tile,
            (3 * scale) as i64,
            (3 * scale) as i64,
            &label,
            scale,
            [255, 255, 255, 255],
        );
        let (x, y) = ((i as u32 % cols) * w, (i as u32 / cols) * h);
        image::imageops::replace(&mut out, &tile, x as i64, y as i64);
    }
    let (tw, th) = out.dimensions();
    Ok((out.into_raw(), tw, th))
}
