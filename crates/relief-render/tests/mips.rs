//! GPU-built mip chains against the CPU reference (relief_core::mip), and the uploaded exact
//! fields against the CPU build.

mod common;

use common::gpu;
use glam::Vec3;
use relief_core::{mip, HeightMap, Material, NormalMap};
use relief_render::half::f16_to_f32;
use relief_render::{read_texture_level, GpuMaterial};

/// A deterministic pseudo-random value in [0, 1).
fn rnd(i: u32) -> f32 {
    let mut x = i.wrapping_mul(0x9E37_79B9) ^ 0x5bd1_e995;
    x ^= x >> 15;
    x = x.wrapping_mul(0x2C1B_3C6D);
    x ^= x >> 12;
    (x >> 8) as f32 / (1u32 << 24) as f32
}

/// A material of odd, non-power-of-two size with random maps.
fn random_material(w: u32, h: u32) -> Material {
    let mut m = Material::constant([0, 0, 0, 255], Vec3::Z);
    m.albedo = image::RgbaImage::from_fn(w, h, |x, y| {
        let i = (y * w + x) * 4;
        image::Rgba([
            (rnd(i) * 255.0) as u8,
            (rnd(i + 1) * 255.0) as u8,
            (rnd(i + 2) * 255.0) as u8,
            255,
        ])
    });
    m.normal = NormalMap {
        width: w,
        height: h,
        texels: (0..w * h)
            .map(|i| Vec3::new(rnd(i * 3) - 0.5, rnd(i * 3 + 1) - 0.5, 0.6).normalize())
            .collect(),
    };
    m.height = HeightMap::new(w, h, |x, y| rnd(x * 7919 + y * 104_729));
    m
}

/// A one-channel map's texel as stored ([`relief_render::resources::linear_format`]).
fn linear_value(format: wgpu::TextureFormat, b: [u8; 2]) -> f32 {
    let k = u16::from_le_bytes(b);
    match format {
        wgpu::TextureFormat::R16Unorm => k as f32 / 65535.0,
        wgpu::TextureFormat::R16Float => f16_to_f32(k),
        other => panic!("a one-channel map in {other:?}"),
    }
}

#[test]
fn a_16bit_height_map_is_stored_at_its_precision() {
    // Heights one 16-bit step apart near the top, where half floats have one step for every
    // 32 of them (2^-11): level 0 holds each exactly, on every backend that has 16-bit unorm
    // formats (lavapipe's Vulkan and llvmpipe's OpenGL both do).
    let mut m = Material::constant([0, 0, 0, 255], Vec3::Z);
    m.height = HeightMap::new(64, 4, |x, y| (65535 - 64 * y - x) as f32 / 65535.0);
    let gl = relief_render::Gpu::new(relief_render::Backend::Gl).unwrap_or_else(|e| {
        panic!("this test needs an OpenGL adapter (Mesa's llvmpipe through EGL; ./test installs it): {e}")
    });
    for g in [gpu(), &gl] {
        assert_eq!(
            relief_render::resources::linear_format(g),
            wgpu::TextureFormat::R16Unorm,
            "{:?}",
            g.backend()
        );
        let gm = GpuMaterial::new(g, &m).unwrap();
        let got = read_texture_level(g, &gm.textures.height, 0).unwrap();
        let got: Vec<u16> = got
            .chunks_exact(2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]))
            .collect();
        let want: Vec<u16> = m
            .height
            .data
            .iter()
            .map(|h| (h * 65535.0).round() as u16)
            .collect();
        assert!(got == want, "{:?}: the heights changed", g.backend());
        // As half floats they would not have survived: 64 distinct values become 3.
        let mut halves: Vec<u16> = m
            .height
            .data
            .iter()
            .map(|&h| relief_render::half::f32_to_f16(h))
            .collect();
        halves.sort();
        halves.dedup();
        assert!(halves.len() < 16, "{} distinct half floats", halves.len());
    }
}

#[test]
fn gpu_mips_match_the_cpu_reference() {
    let (w, h) = (37, 23);
    let m = random_material(w, h);
    let g = gpu();
    let gm = GpuMaterial::new(g, &m).unwrap();
    // (Lavapipe renders every format used, so all these chains were drawn on the GPU.)
    for t in [
        &gm.textures.albedo,
        &gm.textures.normal,
        &gm.textures.height,
    ] {
        assert!(
            t.usage().contains(wgpu::TextureUsages::RENDER_ATTACHMENT),
            "{t:?} built on the CPU"
        );
    }
    // Colour, in linear light: within one 8-bit step.
    for (level, (want, lw, lh)) in mip::srgb_chain(m.albedo.as_raw(), w, h).iter().enumerate() {
        let got = read_texture_level(g, &gm.textures.albedo, level as u32).unwrap();
        assert_eq!(got.len(), (lw * lh * 4) as usize);
        let worst = got
            .iter()
            .zip(want)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap();
        assert!(
            worst <= 1,
            "albedo level {level} ({lw}×{lh}): off by {worst}"
        );
    }
    // Normals: direction and pre-normalisation length (half floats).
    for (level, (dirs, lens, lw, lh)) in
        mip::normal_chain(&m.normal.texels, w, h).iter().enumerate()
    {
        let got = read_texture_level(g, &gm.textures.normal, level as u32).unwrap();
        let v: Vec<f32> = got
            .chunks_exact(2)
            .map(|b| f16_to_f32(u16::from_le_bytes([b[0], b[1]])))
            .collect();
        assert_eq!(v.len(), (lw * lh * 4) as usize);
        for (i, (d, l)) in dirs.iter().zip(lens).enumerate() {
            let gd = Vec3::new(v[4 * i], v[4 * i + 1], v[4 * i + 2]);
            assert!(
                gd.dot(*d) > 0.999,
                "normal level {level} texel {i}: {gd} vs {d}"
            );
            assert!(
                (v[4 * i + 3] - l).abs() < 4e-3,
                "length level {level} texel {i}: {} vs {l}",
                v[4 * i + 3]
            );
        }
    }
    // Heights (16-bit unorm where the device has it, else half floats).
    for (level, (want, _, _)) in mip::height_chain(&m.height.data, w, h).iter().enumerate() {
        let got = read_texture_level(g, &gm.textures.height, level as u32).unwrap();
        for (i, b) in got.chunks_exact(2).enumerate() {
            let x = linear_value(gm.textures.height.format(), [b[0], b[1]]);
            assert!(
                (x - want[i]).abs() < 1e-3,
                "height level {level} texel {i}: {x} vs {}",
                want[i]
            );
        }
    }
    // The exact fields' atlas (built on the CPU and uploaded), padding included (37×23 pads to
    // 48×32 with five levels), bit for bit.
    assert_eq!(mip::exact_pyramid_size(w, h), (48, 32, 5));
    let atlas = relief_core::field::field_atlas(&relief_core::field::exact_fields(&m.height));
    let tex = &gm.exact_fields().unwrap().texture;
    assert_eq!((tex.width(), tex.height()), (atlas.width, atlas.height));
    let got = read_texture_level(g, tex, 0).unwrap();
    let got: &[[u16; 4]] = bytemuck::cast_slice(&got);
    assert!(
        got == atlas.texels.as_slice(),
        "the atlas differs from the CPU's"
    );
}

#[test]
fn black_and_white_average_to_linear_half_on_the_gpu() {
    let mut m = Material::constant([0, 0, 0, 255], Vec3::Z);
    m.albedo = image::RgbaImage::from_fn(2, 2, |x, y| {
        let v = if (x + y) % 2 == 0 { 0 } else { 255 };
        image::Rgba([v, v, v, 255])
    });
    let g = gpu();
    let gm = GpuMaterial::new(g, &m).unwrap();
    let level1 = read_texture_level(g, &gm.textures.albedo, 1).unwrap();
    // Linear 0.5 is sRGB byte 188 (a byte average would give 128).
    assert!(level1[0].abs_diff(188) <= 1, "{}", level1[0]);
}

#[test]
fn texture_memory_is_what_the_map_sizes_predict() {
    // Square powers of two: every chain has (4^(n+1) - 1) / 3 texels; 4 + 8 + 2 bytes per
    // texel for albedo, normals and heights; the exact fields' atlas, 8 bytes a texel, is field
    // 0's (row pairs side by side, 2w × h/2, its coarser levels in a band of h/4 below) and the
    // coarser fields' below that, as tall as field 1's own (3h/8); the 2 bytes of each white
    // texel standing for no ambient occlusion, roughness or metallic map, and the 4 of the one
    // standing for no emission map.
    let m = Material::bricks(256);
    let texels = (4u64.pow(9) - 1) / 3;
    let want = texels * 14 + 512 * (128 + 64 + 96) * 8 + 3 * 2 + 4;
    assert_eq!(relief_render::resources::material_bytes(&m), want);
    let g = GpuMaterial::new(gpu(), &m).unwrap();
    assert_eq!(g.bytes(), want);
    // Odd sizes, different per map: the prediction from sizes alone matches what was created
    // (field 0's pyramid padded to 112×64, not the 128×64 of powers of two).
    let mut odd = random_material(37, 23);
    odd.height = HeightMap::new(100, 60, |x, y| rnd(x * 7 + y * 131));
    odd.normal = NormalMap::constant(50, 31, Vec3::Z);
    odd.occlusion = Some(HeightMap::constant(40, 20, 0.5));
    odd.emission = Some(relief_core::material::Emission {
        map: Some(image::RgbaImage::new(30, 17)),
        factor: [1.0; 3],
    });
    let g = GpuMaterial::new(gpu(), &odd).unwrap();
    assert_eq!(g.bytes(), relief_render::resources::material_bytes(&odd));
    assert_eq!(
        (
            g.exact_fields().unwrap().texture.width(),
            g.exact_fields().unwrap().texture.height()
        ),
        relief_core::field::atlas_layout(100, 60).0
    );
    assert_eq!(
        relief_core::field::atlas_layout(100, 60).1[0].padded,
        (112, 64)
    );
}

#[test]
fn an_8bit_normal_map_is_stored_in_8_bits_with_the_float_chains_values() {
    // The same normals marked as read from an 8-bit file: RGBA8 unorm (half the bytes of the
    // half floats), level 0 the encoded file values again, and every level's direction and
    // length within 8-bit rounding of the CPU reference chain.
    let (w, h) = (37, 23);
    let mut m = random_material(w, h);
    let floats = GpuMaterial::new(gpu(), &m).unwrap();
    m.sources.normal_8bit = true;
    let g = gpu();
    let gm = GpuMaterial::new(g, &m).unwrap();
    assert!(gm.normal_unorm8 && !floats.normal_unorm8);
    assert_eq!(gm.textures.normal.format(), wgpu::TextureFormat::Rgba8Unorm);
    assert_eq!(gm.bytes(), relief_render::resources::material_bytes(&m));
    let normal_bytes = |t: &GpuMaterial| {
        let n = &t.textures.normal;
        (0..n.mip_level_count())
            .map(|l| read_texture_level(g, n, l).unwrap().len() as u64)
            .sum::<u64>()
    };
    assert_eq!(normal_bytes(&floats), 2 * normal_bytes(&gm));
    assert!(
        gm.textures
            .normal
            .usage()
            .contains(wgpu::TextureUsages::RENDER_ATTACHMENT),
        "the 8-bit chain was built on the CPU"
    );
    let unorm = |v: f32| ((v * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0).round() as u8;
    for (level, (dirs, lens, _, _)) in mip::normal_chain(&m.normal.texels, w, h).iter().enumerate()
    {
        let got = read_texture_level(g, &gm.textures.normal, level as u32).unwrap();
        for (i, (d, l)) in dirs.iter().zip(lens).enumerate() {
            let t = &got[4 * i..4 * i + 4];
            if level == 0 {
                assert_eq!(
                    t[..3],
                    [unorm(d.x), unorm(d.y), unorm(d.z)],
                    "level 0 texel {i}"
                );
            }
            let gd = Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32) / 255.0 * 2.0 - 1.0;
            assert!(
                gd.normalize().dot(*d) > 0.9995,
                "normal level {level} texel {i}: {gd} vs {d}"
            );
            assert!(
                (t[3] as f32 / 255.0 - l).abs() <= 1.5 / 255.0,
                "length level {level} texel {i}: {} vs {l}",
                t[3]
            );
        }
    }
}
