//! Rendering tests against analytic expectations and invariances (Vulkan; lavapipe in CI).

mod common;

use common::{Image, TestScene};
use glam::{Mat4, Quat, Vec3};
use relief_core::material::{linear_to_srgb, srgb_to_linear};
use relief_core::{tangent, HeightMap, Material, Mesh, TangentMethod};
use relief_render::accuracy::{
    penumbra_error, reference_hits, reference_points, shadow_agreement, HitImage,
};
use relief_render::{Backend, Camera, DebugView, Gpu, Light, Shading, Shadows, Technique};

#[test]
fn renders_something_lit_on_a_dark_background() {
    let img = TestScene::new(Mesh::quad(), Material::bricks(256)).render();
    // Corner: background (cleared to black). Centre: the lit surface.
    assert_eq!(&img.px(0, 0)[..3], &[0, 0, 0]);
    let c = img.mean_in(70, 50, 90, 70);
    assert!(c > 30.0, "centre is too dark: {c}");
}

#[test]
fn flat_normal_map_renders_like_flat() {
    // A flat map (0, 0, 1) must reproduce vertex-normal lighting exactly, on a curved mesh whose
    // interpolated frames are not orthonormal, with specular.
    for mesh in [Mesh::sphere(32, 16), Mesh::torus(1.0, 0.4, 48, 24)] {
        let mut s = TestScene::new(mesh, Material::constant([200, 160, 120, 255], Vec3::Z));
        s.camera = Camera::new(Vec3::new(0.5, 1.6, 3.0), Vec3::ZERO, 45.0);
        s.lights[0].position = Vec3::new(1.5, 2.0, 2.0);
        s.lights[0].intensity = 8.0;
        s.shading.technique = Technique::Flat;
        let flat = s.render();
        s.shading.technique = Technique::Normal;
        let normal = s.render();
        let (max, mean) = flat.diff(&normal);
        assert!(max <= 1 && mean < 0.01, "max {max}, mean {mean}");
        assert!(flat.mean_in(60, 30, 100, 66) > 20.0, "the mesh is not lit");
    }
}

#[test]
fn shadings_that_do_not_read_the_height_map_draw_the_same_without_it() {
    // What `relief render` relies on to upload one height texel for `flat`, `normal` and
    // `exact` without soft shadows (Shading::reads_height_map; the exact fields are still
    // built from the map): the bricks with their height texture and with a one-texel stand-in
    // draw the same picture there, and a shading that samples it tells them apart.
    let mut s = TestScene::new(Mesh::torus(1.0, 0.4, 48, 24), Material::bricks(256));
    s.camera = Camera::new(Vec3::new(0.5, 1.6, 3.0), Vec3::ZERO, 45.0);
    for (technique, shadows) in [
        (Technique::Flat, Shadows::Off),
        (Technique::Normal, Shadows::Off),
        (Technique::Exact, Shadows::Off),
        (Technique::Exact, Shadows::Exact),
        (Technique::Exact, Shadows::Soft),
        (Technique::Pom, Shadows::Off),
    ] {
        s.shading.technique = technique;
        s.shading.shadows = shadows;
        s.height_map = true;
        let full = s.render();
        s.height_map = false;
        let one = s.render();
        let (max, _) = full.diff(&one);
        assert_eq!(
            max == 0,
            !s.shading.reads_height_map(),
            "{technique:?} with {shadows:?} shadows: the pictures differ by {max}"
        );
    }
}

#[test]
fn an_8bit_normal_map_renders_as_its_float_copy_does() {
    // The bricks' normals stored as 8-bit unorms (as from an 8-bit file) light the torus as the
    // half floats do, within the 8-bit rounding of the directions (under a step on average),
    // and a flat 8-bit map nearly equals vertex lighting: 8 bits hold no 0 (`128 / 255 · 2 − 1`
    // is 1/255, a tilt of 0.3°, as in an 8-bit file's own flat texels).
    let mut s = TestScene::new(Mesh::torus(1.0, 0.4, 48, 24), Material::bricks(256));
    s.camera = Camera::new(Vec3::new(0.5, 1.6, 3.0), Vec3::ZERO, 45.0);
    s.lights[0].position = Vec3::new(1.5, 2.0, 2.0);
    s.lights[0].intensity = 8.0;
    s.shading.technique = Technique::Normal;
    let floats = s.render();
    s.material.sources.normal_8bit = true;
    let unorms = s.render();
    let (max, mean) = floats.diff(&unorms);
    assert!(max <= 6 && mean < 0.5, "max {max}, mean {mean}");
    let mut flat = TestScene::new(
        Mesh::sphere(32, 16),
        Material::constant([200, 160, 120, 255], Vec3::Z),
    );
    flat.material.sources.normal_8bit = true;
    flat.camera = s.camera;
    flat.lights = s.lights.clone();
    flat.shading.technique = Technique::Flat;
    let vertex = flat.render();
    flat.shading.technique = Technique::Normal;
    let (max, mean) = vertex.diff(&flat.render());
    assert!(
        max <= 3 && mean < 0.2,
        "flat 8-bit map: max {max}, mean {mean}"
    );
}

/// Blinn-Phong exactly as the shader evaluates it, for one light, on the CPU.
fn blinn_phong(
    albedo_srgb: [u8; 3],
    n: Vec3,
    p: Vec3,
    eye: Vec3,
    light: &Light,
    shading: &Shading,
) -> [f32; 3] {
    let (ambient, shininess, ks) = (shading.ambient, shading.shininess, shading.specular);
    let albedo = Vec3::from_array(albedo_srgb.map(|c| srgb_to_linear(c as f32 / 255.0)));
    // A directional light's position is the direction toward it; it does not fall off.
    let (to_l, d2) = if light.directional {
        (light.position, 0.0)
    } else {
        let to_l = light.position - p;
        (to_l, to_l.length_squared())
    };
    let l = to_l.normalize();
    let v = (eye - p).normalize();
    let h = (l + v).normalize();
    let diffuse = n.dot(l).max(0.0);
    let spec = if diffuse > 0.0 {
        n.dot(h).max(0.0).powf(shininess)
    } else {
        0.0
    };
    let att = light.intensity / (1.0 + d2);
    let c = ambient * albedo + light.color * att * (albedo * diffuse + ks * spec);
    c.to_array()
        .map(|x| linear_to_srgb(x.clamp(0.0, 1.0)) * 255.0)
}

#[test]
fn a_directional_light_gives_its_blinn_phong_value_and_lights_a_plane_evenly() {
    let albedo = [180u8, 140, 90];
    let tilt = Vec3::new(0.3, -0.25, 0.9).normalize();
    let mut s = TestScene::new(
        Mesh::quad(),
        Material::constant([albedo[0], albedo[1], albedo[2], 255], tilt),
    );
    let eye = Vec3::new(-0.2, 1.5, 1.0);
    s.size = (101, 101);
    s.camera = Camera::new(eye, Vec3::ZERO, 40.0);
    s.lights = vec![Light::directional(
        Vec3::new(0.6, 1.0, 0.4),
        Vec3::new(1.0, 0.9, 0.8),
        1.3,
    )];
    s.shading.technique = Technique::Normal;
    let img = s.render();
    let m = (tilt * 127.0).round() / 127.0;
    let n = (Vec3::X * m.x + Vec3::NEG_Z * m.y + Vec3::Y * m.z).normalize();
    let want = blinn_phong(albedo, n, Vec3::ZERO, eye, &s.lights[0], &s.shading);
    let got = img.px(50, 50);
    for c in 0..3 {
        assert!(
            (got[c] as f32 - want[c]).abs() <= 2.0,
            "channel {c}: got {got:?}, want {want:?}"
        );
    }
    // Without specular (which follows the eye), a directional light gives every pixel of the
    // plane the same value; a point light at the same direction does not (it falls off and
    // its direction changes across the plane).
    s.shading.specular = 0.0;
    let spread = |img: &Image| {
        let v: Vec<f64> = [(20, 30), (50, 50), (80, 70), (30, 80), (75, 25)]
            .iter()
            .map(|&(x, y)| img.mean_in(x, y, x + 2, y + 2))
            .collect();
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    let even = spread(&s.render());
    assert!(even <= 1.0, "directional: {even} levels across the plane");
    s.lights[0] = Light::point(Vec3::new(0.6, 1.0, 0.4), Vec3::new(1.0, 0.9, 0.8), 1.3);
    let uneven = spread(&s.render());
    assert!(uneven > 8.0, "point: only {uneven} levels across the plane");
}

#[test]
fn tilted_normal_map_gives_the_blinn_phong_value_at_the_centre() {
    let albedo = [180u8, 140, 90];
    for (tilt, light_pos) in [
        (Vec3::new(0.35, 0.2, 0.9), Vec3::new(0.8, 1.2, -0.3)),
        (Vec3::new(-0.5, -0.3, 0.8), Vec3::new(-0.4, 0.9, 0.9)),
        (Vec3::new(0.0, 0.6, 0.8), Vec3::new(0.1, 1.5, 1.0)),
    ] {
        let tilt = tilt.normalize();
        let mut s = TestScene::new(
            Mesh::quad(),
            Material::constant([albedo[0], albedo[1], albedo[2], 255], tilt),
        );
        let eye = Vec3::new(0.3, 1.4, 1.1);
        // Odd size: the centre pixel's centre is exactly on the view axis, which hits the origin.
        s.size = (101, 101);
        s.camera = Camera::new(eye, Vec3::ZERO, 40.0);
        s.lights[0].position = light_pos;
        s.shading.technique = Technique::Normal;
        let img = s.render();
        // The texture stores the tilt as 8-bit signed normalised values: use them, as the GPU does.
        let m = (tilt * 127.0).round() / 127.0;
        // Quad frame: T = +X (u), B = -Z (image up), N = +Y.
        let n = (Vec3::X * m.x + Vec3::NEG_Z * m.y + Vec3::Y * m.z).normalize();
        let sh = s.shading;
        let want = blinn_phong(albedo, n, Vec3::ZERO, eye, &s.lights[0], &sh);
        let got = img.px(50, 50);
        for c in 0..3 {
            assert!(
                (got[c] as f32 - want[c]).abs() <= 2.0,
                "tilt {tilt}: channel {c}: got {got:?}, want {want:?}"
            );
        }
        // And the tilt matters: the flat-normal value is different.
        let flat = blinn_phong(albedo, Vec3::Y, Vec3::ZERO, eye, &s.lights[0], &sh);
        assert!((0..3).any(|c| (flat[c] - want[c]).abs() > 6.0));
    }
}

/// GGX's reflected radiance in f64 (the formulas of relief_render::Brdf::Ggx, written apart
/// from mesh.wgsl): Lambert `albedo · (1 − metallic) · N·L` plus `π · specular · D · V · F · N·L`
/// with the Trowbridge-Reitz D, the height-correlated Smith V and Schlick's F, α = roughness².
fn ggx(
    albedo: glam::DVec3,
    n: glam::DVec3,
    l: glam::DVec3,
    v: glam::DVec3,
    s: &Shading,
) -> glam::DVec3 {
    use std::f64::consts::PI;
    let (r, m, ks) = (s.roughness as f64, s.metallic as f64, s.specular as f64);
    let h = (l + v).normalize();
    let (nl, nv, nh, vh) = (
        n.dot(l).max(0.0),
        n.dot(v).max(1e-4),
        n.dot(h).max(0.0),
        v.dot(h),
    );
    let a2 = (r * r).powi(2);
    let d = a2 / (PI * (nh * nh * (a2 - 1.0) + 1.0).powi(2));
    let vis =
        0.5 / (nl * (nv * nv * (1.0 - a2) + a2).sqrt() + nv * (nl * nl * (1.0 - a2) + a2).sqrt());
    let f0 = glam::DVec3::splat(0.04).lerp(albedo, m);
    let f = f0 + (glam::DVec3::ONE - f0) * (1.0 - vh).powi(5);
    (albedo * (1.0 - m) + ks * PI * d * vis * f) * nl
}

#[test]
fn ggx_gives_its_analytic_value_at_the_centre() {
    // As the Blinn-Phong test above, under --brdf ggx, read back as linear floats (a metal's
    // highlight goes well over 1): tilted normal maps, directional lights of intensity 1, no
    // ambient, for smooth and rough dielectrics and metals, near the highlight and away from it.
    let g = common::gpu();
    let albedo = [180u8, 140, 90];
    let lin_cpu = glam::DVec3::from_array(albedo.map(|c| srgb_to_linear(c as f32 / 255.0) as f64));
    let mut most_specular = 0.0f64;
    for (tilt, light, roughness, metallic) in [
        (
            Vec3::new(0.35, 0.2, 0.9),
            Vec3::new(0.8, 1.2, -0.3),
            0.5,
            0.0,
        ),
        // The mirror direction of the eye's: the highlight's centre.
        (
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(-0.3, 1.4, -1.1),
            0.3,
            0.0,
        ),
        (
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(-0.3, 1.4, -1.1),
            0.3,
            1.0,
        ),
        (
            Vec3::new(-0.5, -0.3, 0.8),
            Vec3::new(-0.4, 0.9, 0.9),
            0.8,
            1.0,
        ),
        (
            Vec3::new(0.0, 0.6, 0.8),
            Vec3::new(1.0, 0.4, -1.0),
            0.15,
            0.5,
        ),
    ] {
        let tilt = tilt.normalize();
        let mut s = TestScene::new(
            Mesh::quad(),
            Material::constant([albedo[0], albedo[1], albedo[2], 255], tilt),
        );
        let eye = Vec3::new(0.3, 1.4, 1.1);
        s.size = (101, 101);
        s.camera = Camera::new(eye, Vec3::ZERO, 40.0);
        s.lights = vec![Light::directional(light, Vec3::ONE, 1.0)];
        s.shading.technique = Technique::Normal;
        s.shading.ambient = Vec3::ZERO;
        s.shading.toksvig = false;
        s.shading.brdf = relief_render::Brdf::Ggx;
        s.shading.roughness = roughness;
        s.shading.metallic = metallic;
        s.shading.specular = 1.0;
        let mut target = relief_render::Offscreen::linear(g, 101, 101, 1).unwrap();
        let at = (50 * 101 + 50) * 4;
        let mut centre = |s: &TestScene| {
            let px = s.draw(g, |scene| target.render_linear(g, scene).unwrap());
            glam::DVec3::new(px[at] as f64, px[at + 1] as f64, px[at + 2] as f64)
        };
        // The albedo as the GPU decodes the sRGB texture: the picture of a dielectric without
        // its lobe under a white ambient light alone (a metal's F0 is that albedo, its
        // highlight many times it).
        let ambient_only = Shading {
            ambient: Vec3::ONE,
            ..s.shading
        };
        let lin = centre(&TestScene {
            lights: Vec::new(),
            shading: Shading {
                specular: 0.0,
                metallic: 0.0,
                ..ambient_only
            },
            ..s.clone()
        });
        assert!(
            (lin - lin_cpu).abs().max_element() < 2e-3,
            "albedo {lin} against {lin_cpu}"
        );
        let got = centre(&s);
        // The map holds the normal as floats (NormalMap::constant; Rgba16Float on the GPU).
        let m = tilt;
        let n = (Vec3::X * m.x + Vec3::NEG_Z * m.y + Vec3::Y * m.z)
            .normalize()
            .as_dvec3();
        let want = ggx(
            lin,
            n,
            light.normalize().as_dvec3(),
            eye.normalize().as_dvec3(),
            &s.shading,
        );
        let what = format!(
            "tilt {tilt}, roughness {roughness}, metallic {metallic}: got {got}, want {want}"
        );
        eprintln!("{what}");
        // Half floats: 2^-11 relative.
        for c in 0..3 {
            assert!((got[c] - want[c]).abs() <= 2e-3 + 4e-3 * want[c], "{what}");
        }
        // The sky alone: the diffuse part's albedo plus the lobe's directional albedo
        // F0 · A + B, integrated here afresh (the renderer samples a table of it).
        let sky = centre(&TestScene {
            lights: Vec::new(),
            shading: ambient_only,
            ..s.clone()
        });
        let (a, b) = relief_core::brdf::specular_albedo(
            n.dot(eye.normalize().as_dvec3()),
            (roughness as f64).powi(2),
            8192,
        );
        let f0 = glam::DVec3::splat(0.04).lerp(lin, metallic as f64);
        let sky_want = lin * (1.0 - metallic as f64) + f0 * a + glam::DVec3::splat(b);
        let sky_what = format!("ambient: {what}: got {sky}, want {sky_want}");
        eprintln!("{sky_what}");
        for c in 0..3 {
            assert!(
                (sky[c] - sky_want[c]).abs() <= 2e-3 + 4e-3 * sky_want[c],
                "{sky_what}"
            );
        }
        // How much of it is the specular lobe.
        let lobe = want
            - ggx(
                lin,
                n,
                light.normalize().as_dvec3(),
                eye.normalize().as_dvec3(),
                &Shading {
                    specular: 0.0,
                    ..s.shading
                },
            );
        most_specular = most_specular.max(lobe.max_element());
    }
    // At the highlight's centre the lobe dominates (a metal's: F0 / (4α²) N·L, about 5 here).
    assert!(
        most_specular > 1.0,
        "the cases never reach a highlight: {most_specular}"
    );
}

#[test]
fn emission_adds_its_factor_times_its_map_whatever_lights_the_surface() {
    // A map of two colours (orange left, blue right, four texels each) times a factor over 1: in the dark (no
    // lights, no ambient) each half of the quad is factor × the texel's linear colour, and
    // under a light and the sky the picture is the unlit-by-emission one plus the same.
    let g = common::gpu();
    let texels = [[230u8, 120, 40], [30, 90, 210]];
    let factor = [1.5f32, 2.0, 0.75];
    let map = relief_core::image::RgbaImage::from_fn(8, 1, |x, _| {
        let [r, gr, b] = texels[x as usize / 4];
        relief_core::image::Rgba([r, gr, b, 255])
    });
    let plain = Material::constant([150, 150, 150, 255], Vec3::new(0.2, 0.1, 1.0).normalize());
    let glowing = Material {
        emission: Some(relief_core::material::Emission {
            map: Some(map),
            factor,
        }),
        ..plain.clone()
    };
    let mut target = relief_render::Offscreen::linear(g, 64, 48, 1).unwrap();
    let draw = |m: &Material, lit: bool, target: &mut relief_render::Offscreen| {
        let mut s = TestScene::new(Mesh::quad(), m.clone());
        s.size = (64, 48);
        s.camera = Camera::new(Vec3::new(0.0, 2.5, 0.01), Vec3::ZERO, 50.0);
        s.shading.technique = Technique::Normal;
        if lit {
            s.lights = vec![Light::directional(Vec3::new(0.3, 1.0, 0.2), Vec3::ONE, 1.0)];
            s.shading.ambient = Vec3::splat(0.2);
        } else {
            s.lights = Vec::new();
            s.shading.ambient = Vec3::ZERO;
        }
        s.draw(g, |scene| target.render_linear(g, scene).unwrap())
    };
    let px = |img: &[f32], x: usize, y: usize| {
        let at = (y * 64 + x) * 4;
        Vec3::new(img[at], img[at + 1], img[at + 2])
    };
    // The quad seen from above fills the middle; its left and right quarters, away from the
    // texels' filtered boundary.
    let dark = draw(&glowing, false, &mut target);
    for (x, t) in [(20, texels[0]), (44, texels[1])] {
        let want = Vec3::from_array(factor)
            * Vec3::from_array(t.map(|c| srgb_to_linear(c as f32 / 255.0)));
        let got = px(&dark, x, 24);
        assert!(
            (got - want).abs().max_element() <= 2e-3 + 2e-3 * want.max_element(),
            "at x = {x}: got {got}, want {want}"
        );
    }
    assert_eq!(
        px(&draw(&plain, false, &mut target), 20, 24),
        Vec3::ZERO,
        "no emission, no light: black"
    );
    let (lit, lit_glowing) = (
        draw(&plain, true, &mut target),
        draw(&glowing, true, &mut target),
    );
    for (x, y) in [(20, 24), (44, 24), (32, 10), (32, 38)] {
        let added = px(&lit_glowing, x, y) - px(&lit, x, y);
        let alone = px(&dark, x, y);
        assert!(
            (added - alone).abs().max_element() <= 2e-3 + 2e-3 * alone.max_element(),
            "at ({x}, {y}): lit + emission - lit = {added}, emission alone {alone}"
        );
    }
}

#[test]
fn ggx_maps_multiply_the_factors_and_a_materials_own_factors_win() {
    // Roughness and metalness: the scene's (0.3, 0.5), or maps of 0.5 and 1 under the scene's
    // (0.6, 0.5), or the material's own factors (0.3, 0.5, a glTF's) under other scene values:
    // the same picture, in linear floats, over the whole quad (near the highlight too).
    let g = common::gpu();
    let base = Material::constant([180, 140, 90, 255], Vec3::new(0.2, 0.1, 1.0).normalize());
    let draw = |m: Material, roughness: f32, metallic: f32| {
        let mut s = TestScene::new(Mesh::quad(), m);
        s.size = (64, 48);
        s.camera = Camera::new(Vec3::new(0.3, 1.4, 1.1), Vec3::ZERO, 40.0);
        s.lights = vec![Light::directional(
            Vec3::new(-0.3, 1.4, -1.1),
            Vec3::ONE,
            1.0,
        )];
        s.shading.technique = Technique::Normal;
        s.shading.brdf = relief_render::Brdf::Ggx;
        s.shading.toksvig = false;
        s.shading.roughness = roughness;
        s.shading.metallic = metallic;
        let mut target = relief_render::Offscreen::linear(g, 64, 48, 1).unwrap();
        s.draw(g, |scene| target.render_linear(g, scene).unwrap())
    };
    let plain = draw(base.clone(), 0.3, 0.5);
    let mapped = draw(
        Material {
            roughness: Some(HeightMap::constant(2, 2, 0.5)),
            metallic: Some(HeightMap::constant(2, 2, 1.0)),
            ..base.clone()
        },
        0.6,
        0.5,
    );
    let own = draw(
        Material {
            pbr_factors: Some([0.3, 0.5]),
            ..base.clone()
        },
        0.9,
        0.0,
    );
    let other = draw(base, 0.6, 0.5);
    let worst = |a: &[f32], b: &[f32]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs() / (1.0 + x.abs()))
            .fold(0.0f32, f32::max)
    };
    let peak = plain.iter().fold(0.0f32, |a, &b| a.max(b));
    assert!(peak > 1.0, "no highlight in view: {peak}");
    assert!(
        worst(&plain, &mapped) < 2e-3,
        "maps: {}",
        worst(&plain, &mapped)
    );
    assert!(
        worst(&plain, &own) < 2e-3,
        "own factors: {}",
        worst(&plain, &own)
    );
    // And the roughness matters here.
    assert!(
        worst(&plain, &other) > 0.05,
        "roughness 0.6: {}",
        worst(&plain, &other)
    );
}

#[test]
fn a_point_light_is_seen_from_the_traced_point() {
    // A height map at 0 everywhere: the exact tracer's surface is the floor, 2 · scale below the
    // quad (two world units per UV unit). The centre pixel's view ray meets it below the origin,
    // and a point light close above must light it as seen from there (direction and fall-off),
    // not as seen from the polygon's point, which would be several levels brighter.
    let albedo = [180u8, 140, 90];
    let mut m = Material::constant([albedo[0], albedo[1], albedo[2], 255], Vec3::Z);
    m.height = HeightMap::constant(1, 1, 0.0);
    let mut s = TestScene::new(Mesh::quad(), m);
    let eye = Vec3::new(0.3, 1.4, 1.1);
    s.size = (101, 101);
    s.camera = Camera::new(eye, Vec3::ZERO, 40.0);
    s.lights[0].position = Vec3::new(-0.2, 0.35, 0.1);
    s.shading.technique = Technique::Exact;
    s.shading.height_scale = 0.1;
    let got = s.render().px(50, 50);
    let dir = (-eye).normalize();
    let floor = dir * (2.0 * 0.1 / -dir.y);
    let sh = s.shading;
    let want = blinn_phong(albedo, Vec3::Y, floor, eye, &s.lights[0], &sh);
    for c in 0..3 {
        assert!(
            (got[c] as f32 - want[c]).abs() <= 2.0,
            "channel {c}: got {got:?}, want {want:?} (the floor at {floor})"
        );
    }
    let polygon = blinn_phong(albedo, Vec3::Y, Vec3::ZERO, eye, &s.lights[0], &sh);
    assert!(
        (0..3).any(|c| (polygon[c] - want[c]).abs() > 6.0),
        "{polygon:?} vs {want:?}: the test cannot tell the points apart"
    );
}

#[test]
fn rotating_mesh_camera_and_light_together_changes_nothing() {
    let mut s = TestScene::new(Mesh::sphere(32, 16), Material::bricks(256));
    s.camera = Camera::new(Vec3::new(0.4, 1.5, 2.8), Vec3::ZERO, 45.0);
    s.lights[0].position = Vec3::new(1.2, 1.0, 1.6);
    s.lights[0].intensity = 6.0;
    s.shading.technique = Technique::Pom;
    let before = s.render();
    // About the world up axis, so the camera's up vector (+Y) is unchanged.
    let r = Quat::from_rotation_y(0.83);
    s.model = Mat4::from_quat(r);
    s.camera = Camera::new(r * s.camera.eye, r * s.camera.target, 45.0);
    s.lights[0].position = r * s.lights[0].position;
    let after = s.render();
    let (max, mean) = before.diff(&after);
    assert!(max <= 3 && mean < 0.05, "max {max}, mean {mean}");
    // Rotating only the mesh does change the picture (so the test can fail).
    s.camera = Camera::new(Vec3::new(0.4, 1.5, 2.8), Vec3::ZERO, 45.0);
    s.lights[0].position = Vec3::new(1.2, 1.0, 1.6);
    let (_, mean) = before.diff(&s.render());
    assert!(mean > 1.0, "mean {mean}");
}

#[test]
fn non_uniform_scale_keeps_normals_perpendicular() {
    // A sphere squashed to an ellipsoid, flat map: `normal` must still equal `flat`, and both must
    // match the analytic ellipsoid normal at the silhouette-free centre (checked by symmetry of
    // the lighting: a light straight above the top lights it like a plane facing up).
    let mut s = TestScene::new(
        Mesh::sphere(48, 24),
        Material::constant([200, 200, 200, 255], Vec3::Z),
    );
    s.model = Mat4::from_scale(Vec3::new(1.0, 0.3, 1.0));
    s.size = (101, 101);
    s.camera = Camera::new(Vec3::new(0.0, 3.0, 0.001), Vec3::ZERO, 30.0);
    s.lights[0].position = Vec3::new(0.0, 1.3, 0.0);
    s.shading.technique = Technique::Flat;
    let img = s.render();
    // At the top of the ellipsoid the normal is +Y; with the light 1 unit above, the value is the
    // Blinn-Phong of a plane facing it.
    let want = blinn_phong(
        [200, 200, 200],
        Vec3::Y,
        Vec3::new(0.0, 0.3, 0.0),
        s.camera.eye,
        &s.lights[0],
        &s.shading,
    );
    let got = img.px(50, 50);
    assert!(
        (got[0] as f32 - want[0]).abs() <= 3.0,
        "got {got:?} want {want:?}"
    );
    // Off-centre the ellipsoid's normal tilts much less than the sphere's would with the tutorial's
    // MV3x3: the lit disc is wider than for the unsquashed sphere seen the same way.
    let ring = img.px(50, 70)[0];
    let mut unsquashed = s.clone();
    unsquashed.model = Mat4::IDENTITY;
    unsquashed.camera = Camera::new(Vec3::new(0.0, 3.7, 0.001), Vec3::ZERO, 30.0);
    unsquashed.lights[0].position = Vec3::new(0.0, 2.0, 0.0);
    let ring_sphere = unsquashed.render().px(50, 70)[0];
    assert!(ring > ring_sphere, "{ring} vs {ring_sphere}");
}

fn mirror_scene(method: TangentMethod) -> Image {
    let mut mesh = Mesh::grid(2, 1, 1.0);
    mesh.mirror_uvs_right_half();
    tangent::generate(&mut mesh, method);
    // A map tilted along both texture axes: on the mirrored half, +u runs to -x, so the tilt must
    // mirror with it; only a frame that follows the UVs (w = -1 there) gets this right.
    let mut s = TestScene::new(
        mesh,
        Material::constant([190, 190, 190, 255], Vec3::new(0.45, 0.35, 0.82)),
    );
    s.size = (128, 96);
    // Camera and light on the mirror plane x = 0: the correct picture is left-right symmetric.
    s.camera = Camera::new(Vec3::new(0.0, 1.6, 1.6), Vec3::ZERO, 50.0);
    s.lights[0].position = Vec3::new(0.0, 0.7, 0.3);
    s.shading.technique = Technique::Normal;
    s.render()
}

#[test]
fn mirror_seam_is_symmetric_with_mikktspace_and_broken_with_edge() {
    // (uv-gradient is not tested here: it does not split the seam's shared vertices, so their
    // tangents average to nothing; MikkTSpace splits them, which is why it is the default.)
    {
        let method = TangentMethod::MikkTSpace;
        let img = mirror_scene(method);
        let (max, mean) = img.diff(&img.flipped_x());
        assert!(mean < 0.2 && max <= 4, "{method:?}: max {max}, mean {mean}");
        // Continuity across the seam: the two columns touching it agree.
        for y in [40, 55, 70] {
            let (l, r) = (img.px(63, y), img.px(64, y));
            assert!(
                l[0].abs_diff(r[0]) <= 3,
                "{method:?} row {y}: {l:?} | {r:?}"
            );
        }
        assert!(img.mean_in(20, 40, 108, 80) > 20.0);
    }
    let img = mirror_scene(TangentMethod::Edge);
    let (_, mean) = img.diff(&img.flipped_x());
    assert!(
        mean > 5.0,
        "edge tangents should visibly break the mirror: mean {mean}"
    );
}

#[test]
fn gl_and_vulkan_agree() {
    let gl =
        Gpu::new(Backend::Gl).unwrap_or_else(|e| {
            panic!("this test needs an OpenGL adapter (Mesa's llvmpipe through EGL; ./test installs it): {e}")
        });
    let mut s = TestScene::new(Mesh::quad(), Material::bricks(256));
    s.size = (192, 108);
    for (t, shadows) in [
        (Technique::Normal, Shadows::Off),
        (Technique::Relief, Shadows::Off),
        (Technique::Exact, Shadows::Off),
        (Technique::Pom, Shadows::Soft),
        (Technique::Exact, Shadows::Exact),
    ] {
        s.shading.technique = t;
        s.shading.shadows = shadows;
        let vk = s.render();
        let g = s.render_on(&gl);
        let flip = g.flip_mean(&vk);
        let (_, mean) = g.diff(&vk);
        // Measured: FLIP 4e-5 or less. (`exact` had 0.02 where llvmpipe's GL, which fetches
        // one mip level per pixel quad, read a mipmapped pyramid: the atlas is read at level 0
        // only.)
        assert!(
            flip < 0.001 && mean < 0.05,
            "{t} shadows {shadows}: flip {flip}, mean abs {mean}"
        );
    }
    // Object shadows, hard and soft (shadow maps in an array texture, which GL's backend once
    // read as zeros, a one-layer texture being a plain 2D one there): the shadow views agree
    // but for pixels on the edges.
    let mut props = s.clone();
    props.extra.push((
        Mesh::cube(),
        Material::constant([200, 200, 200, 255], glam::Vec3::Z),
        glam::Mat4::from_translation(glam::Vec3::new(0.0, 0.35, 0.0))
            * glam::Mat4::from_scale(glam::Vec3::splat(0.15)),
    ));
    props.shading.technique = Technique::Normal;
    props.shading.debug = DebugView::Shadow;
    for angle in [0.0, 10.0] {
        props.shading.light_angle = angle;
        let (vk, g) = (props.render(), props.render_on(&gl));
        let dark = vk.rgba.chunks_exact(4).filter(|p| p[0] < 128).count();
        let (_, mean) = g.diff(&vk);
        assert!(
            dark > 200 && mean < 1.0,
            "object shadows, light angle {angle}: {dark} dark pixels, GL off by {mean} on average"
        );
    }
    // Exact shadows are a yes/no per pixel, which a FLIP bound on the lit image does not suit
    // (a pixel tipped on a shadow's edge flips all the way): each backend's visibility (the
    // shadow view) against the CPU reference's, from the reference hits.
    s.shading.technique = Technique::Exact;
    s.shading.shadows = Shadows::Exact;
    s.shading.debug = DebugView::Shadow;
    // On a power-of-two map and on one that is not: the shadows' wrap of the point's cell
    // (field_at) once used a signed `%` of a negative index, which llvmpipe's GL computes as
    // unsigned, right only for powers of two (GL agreed on 98.3 % of the 300² map's pixels).
    for material in [Material::bricks(256), Material::bricks(300)] {
        s.material = material;
        let (w, h) = s.size;
        let reference = s.draw(common::gpu(), |scene| {
            reference_hits(scene, &s.material.height, w, h)
        });
        let scale = s.shading.height_scale as f64;
        for (name, g) in [("vulkan", common::gpu()), ("gl", &gl)] {
            // The 8-bit shadow view as values, decoded by `decode`.
            let shadow_view = |img: Image, decode: fn(f32) -> f32| HitImage {
                width: w,
                height: h,
                pixels: img
                    .rgba
                    .chunks_exact(4)
                    .map(|p| Some([decode(p[0] as f32 / 255.0); 4]))
                    .collect(),
            };
            let vis = shadow_view(s.render_on(g), |v| v);
            let points = reference_points(&reference);
            let (agree, dark) =
                shadow_agreement(&vis, &points, &s.material.height, &s.lights[0], scale);
            // Measured: both agree on 99.98 % of the pixels or more (GL on 98.3 % when it read a
            // mipmapped pyramid, which llvmpipe's GL fetches at one level per pixel quad).
            let bound = 0.995;
            assert!(
                dark > 0.02 && agree >= bound,
                "{name} {}²: exact shadows agree with the reference on {agree}, {dark} in shadow",
                s.material.height.width
            );
            // And so do the penumbrae of a 6° light: the visible share of it within 0.02 of the
            // reference's (the 8-bit view, decoded as penumbra_error expects the float target's
            // values). Measured: both on 99.98 % of the pixels.
            s.shading.light_angle = 6.0;
            let vis = shadow_view(s.render_on(g), relief_core::material::srgb_to_linear);
            s.shading.light_angle = 0.0;
            let planes = s.shading.penumbra_planes;
            let map = &s.material.height;
            let e = penumbra_error(&vis, &points, map, &s.lights[0], scale, 6.0, planes);
            assert!(
                e.partial > 0.01 && e.within >= bound,
                "{name} {}²: penumbrae against the reference: {e:?}",
                s.material.height.width
            );
        }
    }
}

#[test]
fn grazing_angles_and_zero_height_have_no_holes_or_nans() {
    const MAGENTA: [u8; 3] = [255, 0, 255];
    for (eye, scale, material) in [
        // 89° from the normal.
        (
            Vec3::new(0.0, 1.8 * 0.01745, 1.8),
            0.05,
            Material::bricks(256),
        ),
        (Vec3::new(0.0, 1.25, 1.8), 0.0, Material::bricks(256)),
        (
            Vec3::new(0.0, 0.3, 1.8),
            0.1,
            Material::constant([128, 128, 128, 255], Vec3::Z),
        ),
    ] {
        let mut s = TestScene::new(Mesh::quad(), material);
        s.camera = Camera::new(eye, Vec3::ZERO, 45.0);
        s.clear = [1.0, 0.0, 1.0, 1.0];
        s.shading.height_scale = scale;
        s.shading.technique = Technique::Flat;
        let mask = s.render();
        let covered = mask
            .rgba
            .chunks_exact(4)
            .filter(|p| p[..3] != MAGENTA)
            .count();
        assert!(
            covered > 100,
            "eye {eye}: the quad covers only {covered} pixels"
        );
        // Every technique, and exact with both shadow modes under the default light and under
        // a sun 0.3° above the surface (its shadow rays cross hundreds of texels); and the
        // penumbrae of that sun 45° across (a disc half below the horizon) and of a sphere
        // light reaching into the surface (asin(r / d) at its limit).
        let sun = Light::directional(Vec3::new(1.0, 0.005, 0.3), Vec3::ONE, 1.0);
        let sphere = Light::point(Vec3::new(0.2, 0.05, 0.1), Vec3::ONE, 2.0).with_radius(0.2);
        let runs = Technique::ALL
            .iter()
            .map(|&t| (t, Shadows::Off, None))
            .chain([Shadows::Soft, Shadows::Exact].into_iter().flat_map(|m| {
                [
                    (Technique::Exact, m, None),
                    (Technique::Exact, m, Some(sun)),
                ]
            }))
            .chain([
                (Technique::Exact, Shadows::Exact, Some(sun.with_angle(45.0))),
                (Technique::Pom, Shadows::Exact, Some(sun.with_angle(45.0))),
                (Technique::Exact, Shadows::Exact, Some(sphere)),
            ]);
        for (t, shadows, sun) in runs {
            s.shading.technique = t;
            s.shading.shadows = shadows;
            s.lights = sun.map_or_else(|| vec![Light::default_light()], |l| vec![l]);
            let img = s.render();
            let t = format!("{t} shadows {shadows} light {sun:?}");
            for (i, (m, p)) in mask
                .rgba
                .chunks_exact(4)
                .zip(img.rgba.chunks_exact(4))
                .enumerate()
            {
                if m[..3] != MAGENTA {
                    // NaN colours store as 0; the ambient term keeps every real pixel above it.
                    assert!(
                        p[..3] != [0, 0, 0] && p[..3] != MAGENTA,
                        "{t} eye {eye}: pixel {i} is {p:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn split_view_draws_each_technique_on_its_side() {
    let mut s = TestScene::new(Mesh::quad(), Material::bricks(256));
    s.msaa = 4;
    let mut a = s.shading;
    a.technique = Technique::Flat;
    let mut b = s.shading;
    b.technique = Technique::Exact;
    let split = s.size.0 / 2;
    let both = s.render_split(a, b, split);
    s.shading = a;
    let flat = s.render();
    s.shading = b;
    let exact = s.render();
    // Pixels of `a` and `b` that differ in columns x0..x1 (count, first one).
    let differ = |a: &Image, b: &Image, x0: u32, x1: u32| {
        let d: Vec<(u32, u32)> = (0..a.height)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| a.px(x, y) != b.px(x, y))
            .collect();
        (d.len(), d.first().copied())
    };
    let w = s.size.0;
    // (The column touching the divider is left out: lavapipe's multisample resolve of the second
    // pass may touch it. The viewer draws the divider line over it.)
    let l = differ(&both, &flat, 0, split - 1);
    assert_eq!(l.0, 0, "left half is A: {l:?}");
    let r = differ(&both, &exact, split, w);
    assert_eq!(r.0, 0, "right half is B: {r:?}");
    assert!(differ(&flat, &exact, split, w).0 > 100);
}

#[test]
fn toksvig_changes_only_where_mipped_normals_disagree() {
    // Columns of alternating ±x tilts, one texel wide, seen from far away: the sampled mips
    // average them to a short normal, and Toksvig widens (and dims) the highlight there.
    let tilts = relief_core::NormalMap {
        width: 64,
        height: 64,
        texels: (0..64 * 64)
            .map(|i| {
                let s = if i % 2 == 0 { 0.6 } else { -0.6 };
                Vec3::new(s, 0.0, 0.8)
            })
            .collect(),
    };
    let mut m = Material::constant([200, 200, 200, 255], Vec3::Z);
    m.normal = tilts;
    let mut s = TestScene::new(Mesh::quad(), m);
    s.size = (64, 48);
    s.camera = Camera::new(Vec3::new(0.0, 4.0, 3.0), Vec3::ZERO, 30.0);
    s.lights[0].position = Vec3::new(0.0, 2.0, -1.5);
    s.lights[0].intensity = 6.0;
    s.shading.toksvig = false;
    let off = s.render();
    s.shading.toksvig = true;
    let on = s.render();
    assert!(
        off.diff(&on).1 > 0.5,
        "Toksvig had no effect: {:?}",
        off.diff(&on)
    );
    // A flat map has full-length mips everywhere: Toksvig changes nothing.
    let mut flat = s.clone();
    flat.material = Material::constant([200, 200, 200, 255], Vec3::Z);
    let a = flat.render();
    flat.shading.toksvig = false;
    assert_eq!(a.diff(&flat.render()).0, 0);
    // Under GGX it widens a smooth lobe where the mips disagree, and never narrows one: at
    // roughness 1, already wider than any Toksvig lobe, it changes nothing.
    s.shading.brdf = relief_render::Brdf::Ggx;
    let ggx = |s: &TestScene, roughness: f32, toksvig: bool| {
        let mut s = s.clone();
        s.shading.roughness = roughness;
        s.shading.toksvig = toksvig;
        // A strong lobe, so that a rough one's change would show in 8 bits.
        s.shading.specular = 6.0;
        s.lights[0].intensity = 2.0;
        s.render()
    };
    let (off, on) = (ggx(&s, 0.2, false), ggx(&s, 0.2, true));
    assert!(
        off.diff(&on).1 > 0.5,
        "GGX: Toksvig had no effect: {:?}",
        off.diff(&on)
    );
    let (off, on) = (ggx(&s, 1.0, false), ggx(&s, 1.0, true));
    assert_eq!(off.diff(&on).0, 0, "Toksvig narrowed GGX's roughest lobe");
}

#[test]
fn the_exact_fields_reach_each_backend_intact() {
    // The exact tracer trusts every level's bounds: each backend's atlas of fields, read back,
    // must hold the CPU's bit for bit (relief_core::field::field_atlas), on a power-of-two map
    // and on one that is not.
    let gl =
        Gpu::new(Backend::Gl).unwrap_or_else(|e| {
            panic!("this test needs an OpenGL adapter (Mesa's llvmpipe through EGL; ./test installs it): {e}")
        });
    use relief_render::resources::material_bytes;
    for m in [Material::bricks(256), Material::bricks(300)] {
        let atlas = relief_core::field::field_atlas(&relief_core::field::exact_fields(&m.height));
        for (name, g) in [("vulkan", common::gpu()), ("gl", &gl)] {
            let gm = relief_render::GpuMaterial::new(g, &m).unwrap();
            assert_eq!(gm.bytes(), material_bytes(&m), "{name}: memory");
            let tex = &gm.exact_fields().unwrap().texture;
            assert_eq!((tex.width(), tex.height()), (atlas.width, atlas.height));
            let got = relief_render::offscreen::read_texture_level(g, tex, 0).unwrap();
            let got: &[[u16; 4]] = bytemuck::cast_slice(&got);
            let bad = got
                .iter()
                .zip(&atlas.texels)
                .filter(|(a, b)| a != b)
                .count();
            assert_eq!(
                bad,
                0,
                "{name} {}²: {bad} of {} entries differ",
                m.height.width,
                atlas.texels.len()
            );
        }
    }
}
