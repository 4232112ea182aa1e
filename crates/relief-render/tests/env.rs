//! Image-based lighting on the GPU (Vulkan; lavapipe in CI): the white furnace against the
//! split sum computed on the CPU, a mirror reflecting the half of the environment that
//! reflection geometry picks (and the other half once the environment is turned), and the
//! environment drawn behind the scene.

mod common;

use common::TestScene;
use glam::{Vec3, Vec4};
use relief_core::env::Environment;
use relief_core::{Material, Mesh};
use relief_render::{Brdf, Camera, GpuEnvironment, Offscreen, Technique};

const W: u32 = 64;
const H: u32 = 48;

fn draw(s: &TestScene, env: &GpuEnvironment) -> Vec<f32> {
    let g = common::gpu();
    let mut target = Offscreen::linear(g, W, H, 1).unwrap();
    s.draw(g, |scene| {
        let scene = relief_render::Scene {
            environment: Some(env),
            ..*scene
        };
        target.render_linear(g, &scene).unwrap()
    })
}

fn px(img: &[f32], x: u32, y: u32) -> Vec3 {
    let at = ((y * W + x) * 4) as usize;
    Vec4::from_slice(&img[at..at + 4]).truncate()
}

/// A white quad under GGX, lit by the environment alone, seen from `eye`.
fn scene(roughness: f32, metallic: f32, eye: Vec3) -> TestScene {
    let mut m = Material::constant([255, 255, 255, 255], Vec3::Z);
    m.pbr_factors = Some([roughness, metallic]);
    let mut s = TestScene::new(Mesh::quad(), m);
    s.size = (W, H);
    s.camera = Camera::new(eye, Vec3::ZERO, 40.0);
    s.lights = Vec::new();
    s.shading.technique = Technique::Normal;
    s.shading.brdf = Brdf::Ggx;
    s.shading.specular = 1.0;
    s.shading.toksvig = false;
    s
}

#[test]
fn a_white_furnace_returns_the_split_sums_value() {
    let g = common::gpu();
    let env = GpuEnvironment::new(g, &Environment::uniform(Vec3::ONE, 32)).unwrap();
    let eye = Vec3::new(0.0, 2.0, 0.01);
    for (roughness, metallic) in [(0.5, 0.0), (0.3, 1.0), (0.9, 1.0)] {
        let img = draw(&scene(roughness, metallic, eye), &env);
        let got = px(&img, W / 2, H / 2);
        // The centre looks straight down: N·V = 1. Radiance 1 everywhere: the diffuse part's
        // albedo plus the lobe's F0 · A + B from the same table the shader reads.
        let (a, b) = relief_core::brdf::dfg_lookup(1.0, roughness as f64);
        let (a, b) = (a as f32, b as f32);
        let f0 = 0.04 + (1.0 - 0.04) * metallic;
        let want = (1.0 - metallic) + f0 * a + b;
        assert!(
            (got - Vec3::splat(want)).abs().max_element() < 0.02 * want,
            "roughness {roughness}, metallic {metallic}: {got} for {want}"
        );
    }
}

#[test]
fn a_mirror_reflects_the_half_of_the_environment_reflection_puts_there() {
    // Radiance 1 toward +X (world), 0 toward −X. A flat mirror (the quad, normal +Y) seen from
    // above and in front: a pixel left of the centre reflects a ray going −X (dark), one right
    // of it +X (bright). Turned 180° about +Y, the environment swaps them.
    let mut half = Environment::uniform(Vec3::ZERO, 64);
    for y in 0..half.height {
        for x in 0..half.width {
            let d = relief_core::env::direction(
                (x as f32 + 0.5) / half.width as f32,
                (y as f32 + 0.5) / half.height as f32,
            );
            if d.x > 0.0 {
                half.texels[(y * half.width + x) as usize] = Vec3::ONE;
            }
        }
    }
    let g = common::gpu();
    let env = GpuEnvironment::new(g, &half).unwrap();
    let mut s = scene(0.05, 1.0, Vec3::new(0.0, 1.5, 1.5));
    let img = draw(&s, &env);
    let (left, right) = (px(&img, W / 2 - 12, H / 2).x, px(&img, W / 2 + 12, H / 2).x);
    assert!(left < 0.05 && right > 0.8, "left {left}, right {right}");
    s.shading.env_rotation = 180.0;
    let img = draw(&s, &env);
    let (left, right) = (px(&img, W / 2 - 12, H / 2).x, px(&img, W / 2 + 12, H / 2).x);
    assert!(
        left > 0.8 && right < 0.05,
        "turned: left {left}, right {right}"
    );
}

#[test]
fn the_environment_is_drawn_behind_the_scene_when_asked() {
    let g = common::gpu();
    let env = GpuEnvironment::new(g, &Environment::uniform(Vec3::new(0.2, 0.4, 0.6), 16)).unwrap();
    let mut s = scene(0.5, 0.0, Vec3::new(0.0, 1.0, 3.0));
    let corner = px(&draw(&s, &env), 0, 0);
    assert!(corner.max_element() < 1e-3, "cleared to black: {corner}");
    s.shading.env_background = true;
    s.shading.env_intensity = 2.0;
    let corner = px(&draw(&s, &env), 0, 0);
    assert!(
        (corner - Vec3::new(0.4, 0.8, 1.2)).abs().max_element() < 5e-3,
        "{corner}"
    );
}
