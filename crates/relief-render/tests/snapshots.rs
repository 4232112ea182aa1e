//! Snapshot images of the default scene under every technique and debug view, compared with
//! committed references by NVIDIA's FLIP perceptual metric (Andersson et al. 2020).
//!
//! A missing reference fails. To (re)write the references after an intended change, run
//! `RELIEF_UPDATE_SNAPSHOTS=1 cargo test -p relief-render --test snapshots` and look at the
//! diff of `tests/snapshots/*.png` before committing.

mod common;

use common::{Image, TestScene};
use glam::Vec3;
use relief_core::{Material, Mesh};
use relief_render::{DebugView, Light, Shadows, Technique};
use std::path::PathBuf;
use std::sync::OnceLock;

/// Mean FLIP above which a snapshot fails. Lavapipe is deterministic for a given Mesa build;
/// the margin absorbs rasteriser and LLVM differences between Mesa versions.
const MAX_MEAN_FLIP: f32 = 0.02;

fn bricks() -> &'static Material {
    static M: OnceLock<Material> = OnceLock::new();
    M.get_or_init(|| Material::bricks(512))
}

fn check(name: &str, img: &Image) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/snapshots")
        .join(format!("{name}.png"));
    if std::env::var_os("RELIEF_UPDATE_SNAPSHOTS").is_some() {
        relief_core::image_io::save_png_rgba8(&path, img.width, img.height, &img.rgba).unwrap();
        return;
    }
    let reference = image::open(&path).unwrap_or_else(|e| {
        panic!(
            "snapshot {} is missing or unreadable ({e}); run with RELIEF_UPDATE_SNAPSHOTS=1 to \
             create it",
            path.display()
        )
    });
    let reference = reference.to_rgba8();
    let reference = Image {
        width: reference.width(),
        height: reference.height(),
        rgba: reference.into_raw(),
    };
    assert_eq!(
        (reference.width, reference.height),
        (img.width, img.height),
        "{name}: size differs from the reference"
    );
    let flip = img.flip_mean(&reference);
    if flip > MAX_MEAN_FLIP {
        let actual = std::env::temp_dir().join(format!("relief-snapshot-{name}.png"));
        relief_core::image_io::save_png_rgba8(&actual, img.width, img.height, &img.rgba).unwrap();
        panic!(
            "{name}: mean FLIP {flip:.4} > {MAX_MEAN_FLIP} against {} (this render: {})",
            path.display(),
            actual.display()
        );
    }
}

fn default_scene() -> TestScene {
    let mut s = TestScene::new(Mesh::quad(), bricks().clone());
    s.size = (256, 144);
    s.msaa = 4;
    s.clear = [0.02, 0.02, 0.025, 1.0];
    s
}

#[test]
fn snapshot_each_technique() {
    for t in Technique::ALL.iter().copied() {
        let mut s = default_scene();
        s.shading.technique = t;
        check(&format!("technique-{t}"), &s.render());
    }
}

#[test]
fn snapshot_ggx() {
    // The metallic-roughness BRDF on the exact tracer: a rough metal and a smooth dielectric.
    for (name, roughness, metallic) in [("ggx-metal", 0.35, 1.0), ("ggx-dielectric", 0.2, 0.0)] {
        let mut s = default_scene();
        s.shading.technique = Technique::Exact;
        s.shading.brdf = relief_render::Brdf::Ggx;
        s.shading.roughness = roughness;
        s.shading.metallic = metallic;
        s.shading.specular = 1.0;
        check(name, &s.render());
    }
}

#[test]
fn snapshot_debug_views() {
    for d in DebugView::ALL.iter().copied().filter(|d| {
        !matches!(
            d,
            DebugView::None | DebugView::Hit | DebugView::Error | DebugView::Ray | DebugView::Level
        )
    }) {
        let mut s = default_scene();
        s.shading.technique = Technique::Relief;
        s.shading.debug = d;
        if d == DebugView::Shadow {
            // Exact shadows under a low sun: the view is white without shadows.
            s.shading.technique = Technique::Exact;
            s.shading.shadows = Shadows::Exact;
            s.lights = vec![Light::directional(Vec3::new(1.0, 0.3, 0.5), Vec3::ONE, 1.0)];
        }
        if d == DebugView::Lod {
            // The footprint's levels as `exact` picks them (not pinned at level 0): a
            // 1024² map grows coarser toward the horizon.
            s.shading.technique = Technique::Exact;
            s.shading.lod_bias = 0.0;
            s.material = Material::bricks(1024);
        }
        check(&format!("debug-{d}"), &s.render());
        if d == DebugView::Shadow {
            // And their penumbrae from a 4° sun.
            s.shading.light_angle = 4.0;
            check("debug-shadow-penumbra", &s.render());
        }
    }
}

#[test]
fn snapshots_tell_techniques_apart() {
    // The metric and threshold can fail: flat and relief differ by far more than the tolerance.
    let mut s = default_scene();
    s.shading.technique = Technique::Flat;
    let flat = s.render();
    s.shading.technique = Technique::Relief;
    let relief = s.render();
    let f = relief.flip_mean(&flat);
    assert!(f > 5.0 * MAX_MEAN_FLIP, "flat vs relief FLIP only {f}");
}
