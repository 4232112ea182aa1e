//! The parallax family against the CPU reference tracer (relief_core::trace).

mod common;

use common::{gpu, TestScene};
use relief_core::{procedural, Material, Mesh};
use relief_render::accuracy::{angled_camera, compare, reference_hits, render_hits, ErrorStats};
use relief_render::Technique;

const SIZE: u32 = 128;

fn stats(material: &Material, technique: Technique, angle: f32, scale: f32) -> ErrorStats {
    let mut s = TestScene::new(Mesh::quad(), material.clone());
    s.camera = angled_camera(angle, 1.6, 50.0);
    s.shading.technique = technique;
    s.shading.height_scale = scale;
    s.size = (SIZE, SIZE);
    let g = gpu();
    let hits = s.draw(g, |scene| render_hits(g, scene, SIZE, SIZE).unwrap());
    let reference = s.draw(g, |scene| {
        reference_hits(scene, &material.height, SIZE, SIZE)
    });
    compare(
        &hits,
        &reference,
        (material.height.width, material.height.height),
    )
    .0
}

#[test]
fn print_accuracy_table() {
    let bricks = Material::bricks(256);
    let steps = procedural::material_from_height("steps", procedural::steps(256), 0.1);
    let dunes = procedural::material_from_height("dunes", procedural::dunes(256), 0.1);
    let noise = procedural::material_from_height("noise", procedural::noise(256), 0.1);
    let only: Vec<Technique> = std::env::var("TECHS")
        .ok()
        .map(|v| v.split(',').map(|t| t.parse().unwrap()).collect())
        .unwrap_or(vec![
            Technique::Parallax,
            Technique::Steep,
            Technique::Pom,
            Technique::Relief,
            Technique::Exact,
        ]);
    for (name, m) in [
        ("bricks", &bricks),
        ("steps", &steps),
        ("dunes", &dunes),
        ("noise", &noise),
    ] {
        for angle in [30.0, 60.0, 80.0] {
            for t in only.iter().copied() {
                let st = stats(m, t, angle, 0.1);
                println!(
                    "{name:7} {angle:3} {t:9} n {:6} mean {:7.3} p99 {:8.3} max {:8.3} >1 {:5.3} samples {:5.1}/{:4}",
                    st.pixels, st.mean, st.p99, st.max, st.over_one, st.mean_samples, st.max_samples
                );
            }
        }
    }
}
