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

/// One layer of a texture's mip `level` (RGBA16F) as linear RGB, read back.
fn read_layer(texture: &wgpu::Texture, level: u32, layer: u32) -> Vec<Vec3> {
    let g = common::gpu();
    let size = (texture.width() >> level).max(1);
    let row = relief_render::offscreen::padded_bytes_per_row(size, 8);
    let buffer = g.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("cube layer"),
        size: (row * size) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = g.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: level,
            origin: wgpu::Origin3d {
                x: 0,
                y: 0,
                z: layer,
            },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(size),
            },
        },
        wgpu::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 1,
        },
    );
    g.queue.submit([encoder.finish()]);
    buffer
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.unwrap());
    g.device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let data = buffer.slice(..).get_mapped_range().unwrap().to_vec();
    let half = |i: usize| relief_core::half::f16_to_f32(u16::from_le_bytes([data[i], data[i + 1]]));
    (0..size)
        .flat_map(|y| (0..size).map(move |x| (x, y)))
        .map(|(x, y)| {
            let at = (y * row + x * 8) as usize;
            Vec3::new(half(at), half(at + 2), half(at + 4))
        })
        .collect()
}

#[test]
fn the_roughest_level_and_the_sh_irradiance_keep_the_environments_mean() {
    // Both are normalised convolutions over the sphere (GGX at roughness 1 about N = V = R,
    // whose reflected directions are uniform and weighted by n·l: the cosine lobe; and the
    // cosine lobe over π), so each keeps the mean radiance of what it convolves: the studio's,
    // computed on the CPU. (Before the source's mips weighted their rows by solid angle, the
    // roughest level, which reads coarse mips, was 5.6 % dark; now within 0.2 %.)
    let g = common::gpu();
    let studio = Environment::studio(128);
    let env = GpuEnvironment::new(g, &studio).unwrap();
    let want = studio.mean();
    // The cube's roughest level, each texel weighted by its solid angle (the same on every
    // face: dω ∝ (1 + u² + v²)^(−3/2) at face coordinates u, v).
    let level = relief_render::env::CUBE_LEVELS - 1;
    let n = (relief_render::env::CUBE_SIZE >> level).max(1);
    let (mut sum, mut weight) = (Vec3::ZERO, 0.0);
    for layer in 0..6 {
        for (i, l) in read_layer(&env.cube_texture, level, layer)
            .into_iter()
            .enumerate()
        {
            let (x, y) = ((i as u32 % n) as f32, (i as u32 / n) as f32);
            let (u, v) = (
                2.0 * (x + 0.5) / n as f32 - 1.0,
                2.0 * (y + 0.5) / n as f32 - 1.0,
            );
            let w = (1.0 + u * u + v * v).powf(-1.5);
            sum += l * w;
            weight += w;
        }
    }
    let cube_mean = sum / weight;
    // The SH irradiance's mean over the sphere is its band-0 term alone: c₀ Y₀, over π.
    let sh_mean =
        Vec3::new(env.sh[0][0], env.sh[0][1], env.sh[0][2]) * 0.282_095 / std::f32::consts::PI;
    for (what, got) in [
        ("roughness-1 level", cube_mean),
        ("SH irradiance / π", sh_mean),
    ] {
        let err = ((got - want) / want).abs().max_element();
        assert!(
            err < 0.02,
            "{what}: {got} against the mean {want} ({:.1} %)",
            err * 100.0
        );
    }
}
