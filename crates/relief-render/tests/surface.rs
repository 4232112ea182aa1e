//! A material's surface modes on the GPU (Vulkan; lavapipe in CI): vertex colours, alpha
//! cut-outs and blending, sidedness and unlit materials (glTF 2.0 §3.7.2.1, §3.9.5, §3.9.6,
//! KHR_materials_unlit), each against the value it must give.

mod common;

use common::TestScene;
use glam::{Mat4, Vec3, Vec4};
use relief_core::material::srgb_to_linear;
use relief_core::{AlphaMode, Material, Mesh, SurfaceMode};
use relief_render::{Camera, Light, Offscreen, Technique};

const W: u32 = 64;
const H: u32 = 48;

/// `s` (the quad seen from `eye`, above or below it) into a linear float target.
fn draw(s: &TestScene) -> Vec<f32> {
    let g = common::gpu();
    let mut target = Offscreen::linear(g, W, H, 1).unwrap();
    s.draw(g, |scene| target.render_linear(g, scene).unwrap())
}

fn px(img: &[f32], x: u32, y: u32) -> Vec4 {
    let at = ((y * W + x) * 4) as usize;
    Vec4::from_slice(&img[at..at + 4])
}

/// The quad from straight above (or below, `eye_y` < 0), under normal mapping, lit by one
/// directional light from the same side, no specular.
fn scene(material: Material, eye_y: f32) -> TestScene {
    let mut s = TestScene::new(Mesh::quad(), material);
    s.size = (W, H);
    s.camera = Camera::new(Vec3::new(0.0, eye_y, 0.01), Vec3::ZERO, 50.0);
    s.shading.technique = Technique::Normal;
    s.shading.specular = 0.0;
    s.shading.ambient = Vec3::splat(0.1);
    s.lights = vec![Light::directional(
        Vec3::new(0.2, eye_y.signum(), 0.1),
        Vec3::ONE,
        1.0,
    )];
    s.clear = [0.0, 0.0, 0.0, 1.0];
    s
}

fn with_surface(mut m: Material, surface: SurfaceMode) -> Material {
    m.surface = surface;
    m
}

fn linear(c: [u8; 3]) -> Vec3 {
    Vec3::from_array(c.map(|c| srgb_to_linear(c as f32 / 255.0)))
}

#[test]
fn vertex_colours_multiply_the_base_colour_in_linear_light() {
    let grey = Material::constant([200, 200, 200, 255], Vec3::Z);
    let plain = draw(&scene(grey.clone(), 2.5));
    let tint = Vec4::new(0.5, 1.0, 0.25, 1.0);
    let mut s = scene(grey, 2.5);
    s.mesh.colors = Some(vec![tint; s.mesh.vertex_count()]);
    let tinted = draw(&s);
    let (a, b) = (px(&plain, W / 2, H / 2), px(&tinted, W / 2, H / 2));
    assert!(a.x > 0.1, "the quad is not lit: {a}");
    for c in 0..3 {
        let ratio = b[c] / a[c];
        assert!(
            (ratio - tint[c]).abs() < 0.01,
            "channel {c}: {ratio} for {}",
            tint[c]
        );
    }
}

#[test]
fn a_mask_cuts_where_the_alpha_is_below_its_cutoff() {
    // The left half of the albedo has alpha 0.2, the right half 0.8.
    let mut m = Material::constant([200, 200, 200, 255], Vec3::Z);
    m.albedo = relief_core::image::RgbaImage::from_fn(8, 1, |x, _| {
        relief_core::image::Rgba([200, 200, 200, if x < 4 { 51 } else { 204 }])
    });
    let at = |surface: SurfaceMode| {
        let img = draw(&scene(with_surface(m.clone(), surface), 2.5));
        // The left and right quarters of the quad, away from the filtered boundary.
        (px(&img, W / 2 - 10, H / 2).x, px(&img, W / 2 + 10, H / 2).x)
    };
    let mask = |c: f32| SurfaceMode {
        alpha: AlphaMode::Mask(c),
        ..SurfaceMode::default()
    };
    let (left, right) = at(mask(0.5));
    assert!(left == 0.0 && right > 0.1, "cutoff 0.5: {left}, {right}");
    let (left, right) = at(mask(0.9));
    assert!(left == 0.0 && right == 0.0, "cutoff 0.9: {left}, {right}");
    let (left, right) = at(mask(0.1));
    assert!(
        left > 0.1 && (left - right).abs() < 1e-3,
        "cutoff 0.1: {left}, {right}"
    );
    // Opaque ignores the alpha.
    let (left, right) = at(SurfaceMode::default());
    assert!(
        left > 0.1 && (left - right).abs() < 1e-3,
        "opaque: {left}, {right}"
    );
    // The debug views show the surface as it is drawn: cut where it is cut.
    let mut normals = scene(with_surface(m.clone(), mask(0.5)), 2.5);
    normals.shading.debug = relief_render::DebugView::Normals;
    let img = draw(&normals);
    let (left, right) = (px(&img, W / 2 - 10, H / 2), px(&img, W / 2 + 10, H / 2));
    assert!(
        left.x == 0.0 && right.z > 0.1,
        "normals view: {left}, {right}"
    );
}

#[test]
fn blended_planes_mix_over_what_lies_behind_them_in_any_order_given() {
    // Unlit planes, so each contributes exactly its colour: opaque red at the bottom, green
    // and blue at half alpha above it (blue on top).
    let unlit = |rgba: [u8; 4], alpha: AlphaMode| {
        with_surface(
            Material::constant(rgba, Vec3::Z),
            SurfaceMode {
                alpha,
                unlit: true,
                ..SurfaceMode::default()
            },
        )
    };
    let red = unlit([255, 0, 0, 255], AlphaMode::Opaque);
    let green = unlit([0, 255, 0, 128], AlphaMode::Blend);
    let blue = unlit([0, 0, 255, 128], AlphaMode::Blend);
    let up = |y: f32| Mat4::from_translation(Vec3::new(0.0, y, 0.0));
    let a = 128.0 / 255.0;
    // blue over (green over red).
    let want = Vec3::new((1.0 - a) * (1.0 - a), (1.0 - a) * a, a);
    // Each order of the objects' list: the blended ones are drawn far to near whatever it is.
    let layers = [(red, 0.0), (green, 0.2), (blue, 0.4)];
    for order in [[0, 1, 2], [2, 1, 0], [1, 2, 0]] {
        let (m0, y0) = layers[order[0]].clone();
        let mut s = scene(m0, 2.5);
        s.model = up(y0);
        for &i in &order[1..] {
            let (m, y) = layers[i].clone();
            s.extra.push((Mesh::quad(), m, up(y)));
        }
        let got = px(&draw(&s), W / 2, H / 2).truncate();
        assert!(
            (got - want).abs().max_element() < 0.01,
            "order {order:?}: {got} for {want}"
        );
    }
}

#[test]
fn a_single_sided_material_is_culled_from_behind_and_a_double_sided_one_lit_there() {
    let m = Material::constant([200, 200, 200, 255], Vec3::Z);
    let single = SurfaceMode {
        double_sided: false,
        ..SurfaceMode::default()
    };
    // From above both are drawn alike.
    let above = |sm| {
        px(
            &draw(&scene(with_surface(m.clone(), sm), 2.5)),
            W / 2,
            H / 2,
        )
    };
    let (a, b) = (above(SurfaceMode::default()), above(single));
    assert!(a.x > 0.1 && (a - b).abs().max_element() < 1e-3, "{a} {b}");
    // From below, lit from below: the double-sided back face is lit as the front is from
    // above (its frame flipped); the single-sided one is not drawn.
    let below = |sm| {
        px(
            &draw(&scene(with_surface(m.clone(), sm), -2.5)),
            W / 2,
            H / 2,
        )
    };
    let back = below(SurfaceMode::default());
    assert!(
        (back - a).abs().max_element() < 0.01,
        "back {back}, front {a}"
    );
    assert_eq!(below(single).truncate(), Vec3::ZERO);
}

#[test]
fn an_unlit_material_shows_its_base_colour_whatever_lights_it() {
    let colour = [180u8, 90, 40];
    let m = with_surface(
        Material::constant([colour[0], colour[1], colour[2], 255], Vec3::X),
        SurfaceMode {
            unlit: true,
            ..SurfaceMode::default()
        },
    );
    let want = linear(colour);
    for (light, ambient) in [
        (Vec3::new(0.0, 1.0, 0.0), 0.0),
        (Vec3::new(1.0, 0.2, 0.0), 0.7),
    ] {
        let mut s = scene(m.clone(), 2.5);
        s.lights = vec![Light::directional(light, Vec3::ONE, 3.0)];
        s.shading.ambient = Vec3::splat(ambient);
        let got = px(&draw(&s), W / 2, H / 2).truncate();
        assert!((got - want).abs().max_element() < 2e-3, "{got} for {want}");
    }
    // Lit, the same material is not its base colour.
    let mut lit = m.clone();
    lit.surface.unlit = false;
    let got = px(&draw(&scene(lit, 2.5)), W / 2, H / 2).truncate();
    assert!((got - want).abs().max_element() > 0.05, "{got}");
}

#[test]
fn triplanar_mapping_equals_uv_mapping_on_a_face_down_each_axis() {
    // The quad turned to face +Y, +Z and +X (as a mesh: object space turns with it), with the
    // UVs the quad has: projected along its axis, the material lands where those UVs put it,
    // upright and unmirrored, the whiteout-reoriented normals light it the same, and each
    // plane's parallax, traced in the plane's own tangent frame, moves it as the UV-mapped
    // face's does (the relief's self-shadows are off: triplanar mapping does not draw them).
    use glam::Mat4;
    use relief_render::Shadows;
    let turns = [
        ("+Y", Mat4::IDENTITY),
        ("+Z", Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2)),
        (
            "+X",
            Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2)
                * Mat4::from_rotation_z(-std::f32::consts::FRAC_PI_2),
        ),
        // X → −X, Y → −Z, Z → −Y: the face turned away, seen from behind the others.
        (
            "−Z",
            Mat4::from_mat3(glam::Mat3::from_cols(Vec3::NEG_X, Vec3::NEG_Z, Vec3::NEG_Y)),
        ),
    ];
    let bricks = Material::bricks(128);
    for (name, turn) in turns {
        let mut mesh = Mesh::quad();
        mesh.transform(turn);
        let n = turn.transform_vector3(Vec3::Y);
        let mut s = TestScene::new(mesh, bricks.clone());
        s.size = (W, H);
        // Looking at the face from well off its normal, so that the parallax shows.
        let side = if n.y.abs() > 0.5 { Vec3::Z } else { Vec3::Y };
        s.camera = Camera::new(n * 2.2 + side * 1.2, Vec3::ZERO, 50.0);
        s.shading.shadows = Shadows::Off;
        s.lights = vec![Light::directional(
            n + side * 0.5 + n.cross(side) * 0.4,
            Vec3::ONE,
            1.0,
        )];
        let mut flat = None;
        for technique in [Technique::Normal, Technique::Pom, Technique::Exact] {
            s.shading.technique = technique;
            s.shading.mapping = relief_render::Mapping::Uv;
            let uv = s.render();
            s.shading.mapping = relief_render::Mapping::Triplanar {
                scale: 2.0,
                sharpness: 4.0,
            };
            let tri = s.render();
            let (max, mean) = uv.diff(&tri);
            assert!(
                mean < 0.05 && max <= 4,
                "face {name}, {technique:?}: max {max}, mean {mean}"
            );
            // And a shifted projection does change the picture (the test can fail).
            s.shading.mapping = relief_render::Mapping::Triplanar {
                scale: 1.7,
                sharpness: 4.0,
            };
            assert!(
                s.render().diff(&uv).1 > 2.0,
                "face {name}, {technique:?}: scale changes nothing"
            );
            // The parallax is drawn: it moves the picture away from normal mapping's.
            match &flat {
                None => flat = Some(tri),
                Some(f) => assert!(
                    tri.diff(f).1 > 0.2,
                    "face {name}, {technique:?}: triplanar draws no parallax"
                ),
            }
        }
    }
}

#[test]
fn a_materials_wrap_repeats_clamps_or_mirrors_its_maps_outside_the_unit_square() {
    // An unlit left-to-right ramp on the quad with its UVs doubled (u in [0, 2]), seen from
    // above: at the quarters of the quad (u = ¼, ¾, 1¼, 1¾) a repeat shows the ramp twice,
    // a clamp the ramp and then its last texel, a mirror the ramp and then the ramp reversed
    // (glTF 2.0 §3.8.4.2's REPEAT, CLAMP_TO_EDGE and MIRRORED_REPEAT).
    use relief_core::Wrap;
    let mut ramp = Material::constant([255; 4], Vec3::Z);
    ramp.albedo = image::RgbaImage::from_fn(16, 1, |x, _| image::Rgba([x as u8 * 16, 0, 0, 255]));
    let at = |wrap: Wrap| {
        let m = with_surface(
            ramp.clone(),
            SurfaceMode {
                unlit: true,
                wrap: [wrap, Wrap::Repeat],
                ..SurfaceMode::default()
            },
        );
        let mut s = scene(m, 2.5);
        s.shading.uv_scale = glam::Vec2::new(2.0, 1.0);
        let img = draw(&s);
        // World x to pixel column: the view's half-width at the quad is 2.5 tan 25° · 4/3.
        let half = 2.5 * 25f32.to_radians().tan() * W as f32 / H as f32;
        let col = |x: f32| (W as f32 / 2.0 * (1.0 + x / half)) as u32;
        [-0.75f32, -0.25, 0.25, 0.75].map(|x| px(&img, col(x), H / 2).x)
    };
    // (A column off a quarter by a pixel moves along the steep linear ramp: 0.05.)
    let close = |a: f32, b: f32| (a - b).abs() < 0.05;
    let [a, b, c, d] = at(Wrap::Repeat);
    assert!(
        close(a, c) && close(b, d) && !close(a, b),
        "repeat: {a} {b} {c} {d}"
    );
    let [a, b, c, d] = at(Wrap::Mirror);
    assert!(
        close(a, d) && close(b, c) && !close(a, b),
        "mirror: {a} {b} {c} {d}"
    );
    // The clamped half is the ramp's end texel, on whichever side u passes 1.
    let [a, b, c, d] = at(Wrap::Clamp);
    let end = srgb_to_linear(240.0 / 255.0);
    let clamped = (close(a, end) && close(b, end)) || (close(c, end) && close(d, end));
    assert!(
        clamped && !close(a, d),
        "clamp: {a} {b} {c} {d} (end {end})"
    );
}

#[test]
fn triplanar_parallax_on_a_sphere_covers_it_without_holes() {
    // On a sphere every blend of planes occurs (poles, equator, the diagonals where three
    // planes meet): each traced technique covers the pixels normal mapping does, with finite
    // values and no black holes (a NaN frame or a plane traced out of its tile would leave
    // some), and draws a picture of its own.
    use relief_render::Shadows;
    let mut s = TestScene::new(Mesh::sphere(48, 24), Material::bricks(128));
    s.size = (W, H);
    s.camera = Camera::new(Vec3::new(1.2, 1.4, 2.2), Vec3::ZERO, 45.0);
    s.shading.shadows = Shadows::Off;
    s.shading.ambient = Vec3::splat(0.2);
    s.clear = [0.0, 0.0, 0.0, 0.0];
    // A repeat as wide as the sphere: its bricks a few pixels each, so that the marching
    // techniques' offsets span texels of the level they sample (under one they fade out).
    s.shading.mapping = relief_render::Mapping::Triplanar {
        scale: 3.0,
        sharpness: 4.0,
    };
    s.shading.technique = Technique::Normal;
    let normal = draw(&s);
    let covered: Vec<usize> = (0..(W * H) as usize)
        .filter(|&i| normal[4 * i + 3] > 0.99)
        .collect();
    assert!(
        covered.len() > 400,
        "the sphere covers {} pixels",
        covered.len()
    );
    for technique in [
        Technique::Steep,
        Technique::Pom,
        Technique::Relief,
        Technique::Exact,
    ] {
        s.shading.technique = technique;
        let img = draw(&s);
        let holes = covered
            .iter()
            .filter(|&&i| {
                let p = &img[4 * i..4 * i + 4];
                !p.iter().all(|c| c.is_finite()) || p[3] < 0.99 || p[0] + p[1] + p[2] < 1e-3
            })
            .count();
        assert_eq!(
            holes,
            0,
            "{technique:?}: {holes} of {} pixels",
            covered.len()
        );
        let moved = covered
            .iter()
            .filter(|&&i| (img[4 * i] - normal[4 * i]).abs() > 0.02)
            .count();
        assert!(
            moved > covered.len() / 10,
            "{technique:?}: only {moved} pixels changed"
        );
    }
}
