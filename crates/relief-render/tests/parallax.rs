//! The parallax family against the CPU reference tracer (relief_core::trace), self-shadowing and
//! depth offset.

mod common;

use common::{gpu, Image, TestScene};
use glam::{Mat4, Vec3, Vec4};
use relief_core::{procedural, HeightMap, Material, Mesh};
use relief_render::accuracy::{
    angled_camera, compare, penumbra_disc_error, penumbra_error, reference_hits, reference_points,
    render_floats, render_hits, shadow_agreement, ErrorStats,
};
use relief_render::{Camera, DebugView, Light, Shadows, Technique};

const SIZE: u32 = 128;
const SCALE: f32 = 0.1;

fn scenes() -> Vec<(&'static str, Material)> {
    let m = |name, h| procedural::material_from_height(name, h, SCALE);
    vec![
        ("bricks", Material::bricks(256)),
        ("steps", m("steps", procedural::steps(256))),
        ("dunes", m("dunes", procedural::dunes(256))),
        ("noise", m("noise", procedural::noise(256))),
    ]
}

fn scene(material: &Material, technique: Technique, angle: f32) -> TestScene {
    let mut s = TestScene::new(Mesh::quad(), material.clone());
    s.camera = angled_camera(angle, 1.6, 50.0);
    s.shading.technique = technique;
    s.shading.height_scale = SCALE;
    s.size = (SIZE, SIZE);
    s
}

fn hits(s: &TestScene) -> relief_render::accuracy::HitImage {
    let g = gpu();
    s.draw(g, |scene| render_hits(g, scene, SIZE, SIZE).unwrap())
}

fn stats(material: &Material, technique: Technique, angle: f32) -> ErrorStats {
    let s = scene(material, technique, angle);
    let g = gpu();
    let h = hits(&s);
    let reference = s.draw(g, |scene| {
        reference_hits(scene, &material.height, SIZE, SIZE)
    });
    compare(
        &h,
        &reference,
        (material.height.width, material.height.height),
    )
    .0
}

#[test]
fn exact_matches_the_cpu_reference_on_every_scene() {
    for (name, m) in scenes() {
        for angle in [30.0, 60.0, 80.0] {
            let st = stats(&m, Technique::Exact, angle);
            assert!(
                st.pixels > 3000,
                "{name} {angle}: only {} pixels",
                st.pixels
            );
            assert!(
                st.p99 <= 0.5 && st.mean <= 0.05,
                "{name} {angle}°: exact error mean {} p99 {} texels",
                st.mean,
                st.p99
            );
        }
    }
}

#[test]
fn exact_under_an_orthographic_camera_matches_the_reference_s_parallel_rays() {
    // An orthographic view 60° off the normal: every pixel looks along the view axis, so the
    // eye vector in tangent space is one vector for the whole quad, and the CPU reference
    // shoots parallel rays from the near plane (relief_core::trace::quad_rays).
    let g = gpu();
    for (name, m) in scenes() {
        let mut s = scene(&m, Technique::Exact, 60.0);
        let a = angled_camera(60.0, 1.6, 50.0);
        s.camera = relief_render::Camera::orthographic(a.eye, a.target, 1.1);
        let h = hits(&s);
        let reference = s.draw(g, |scene| reference_hits(scene, &m.height, SIZE, SIZE));
        let st = compare(&h, &reference, (m.height.width, m.height.height)).0;
        assert!(
            st.pixels > 3000 && st.p99 <= 0.5 && st.mean <= 0.05,
            "{name}: {} pixels, exact error mean {} p99 {} texels",
            st.pixels,
            st.mean,
            st.p99
        );
    }
    // The rays are parallel: the parallax shift per unit depth is the same at every pixel.
    let s = scene(&Material::bricks(64), Technique::Exact, 60.0);
    let a = angled_camera(60.0, 1.6, 50.0);
    let cam = relief_render::Camera::orthographic(a.eye, a.target, 1.1);
    let vp = cam.projection(1.0) * cam.view();
    let rays = relief_core::trace::quad_rays(
        glam::DMat4::from_cols_array(&vp.to_cols_array().map(|x| x as f64)),
        (SIZE, SIZE),
        s.shading.height_scale as f64,
        glam::DVec2::ONE,
    );
    let shifts: Vec<glam::DVec2> = rays.iter().flatten().map(|r| r.1).collect();
    assert!(shifts.len() > 3000);
    assert!(shifts.iter().all(|d| (*d - shifts[0]).length() < 1e-9));
}

#[test]
fn exact_matches_the_cpu_reference_on_a_non_power_of_two_map() {
    // 200×120 texels: the pyramid is padded to 224×128 (six levels, the top one 7×4 cells of
    // 32 texels, which 80° rays cross several of) and each tile of the map ends inside a coarse
    // cell (rows 112..120 of level 4's 112..128), whose bound covers only the part on the map.
    // Rays crossing into the next tile must meet the wall, which a cell reaching past the
    // tile's end would skip.
    exact_across_tile_edges(200, 120);
}

#[test]
fn exact_matches_the_cpu_reference_on_a_non_square_power_of_two_map() {
    // 256×64 texels: the shader's power-of-two path (cells by shift and mask). From level 6 on
    // the pyramid is one texel tall, so a coarse cell spans several tiles along v, and the rays
    // (which move along v) cross many of them.
    exact_across_tile_edges(256, 64);
}

#[test]
fn exact_meets_a_straight_ramp_in_a_few_reads() {
    // A ramp rising along v, h = 0.25 + v/512, and a tiling seam where it wraps. Away from the
    // seam every coarse entry of the pyramid is that plane to within the 16-bit heights' and
    // f16 slopes' rounding (a few unorm16 steps thick), so a ray meets it within an entry or
    // two of where it enters it: where a flat (maximum) bound would descend to level 0 and
    // solve the patches there.
    let map = HeightMap::new(256, 256, |_, y| 0.25 + y as f32 / 512.0);
    let m = procedural::material_from_height("ramp", map.clone(), SCALE);
    let g = gpu();
    for angle in [60.0f32, 80.0] {
        let s = scene(&m, Technique::Exact, angle);
        let hit = hits(&s);
        let reference = s.draw(g, |scene| reference_hits(scene, &map, SIZE, SIZE));
        let st = compare(&hit, &reference, (256, 256)).0;
        assert!(
            st.pixels > 3000 && st.p99 <= 0.5 && st.mean <= 0.05,
            "{angle}°: {} pixels, exact error mean {} p99 {} texels",
            st.pixels,
            st.mean,
            st.p99
        );
        // Reads per pixel against the cells its ray crosses before the hit (what a tracer
        // that solves every cell reads): a ray descends from its starting entry (which holds
        // the seam at 80°) to the plane's entries and meets the field there. (Measured: 2.9
        // reads for 24 cells at 60°, 80°: see below; with f32 heights and bounds, exact planes:
        // 1.5 and 3.3; with flat bounds only, 4.0 and 6.5.)
        let (mut reads, mut cells, mut n) = (0.0, 0.0, 0.0);
        for (g, r) in hit.pixels.iter().zip(&reference) {
            if let (Some(g), Some(r)) = (g, r) {
                (reads, cells, n) = (reads + g[3] as f64, cells + r.cells as f64, n + 1.0);
            }
        }
        let (reads, cells) = (reads / n, cells / n);
        assert!(
            reads * 6.0 < cells,
            "{angle}°: {reads:.2} reads per pixel, {cells:.1} cells crossed"
        );
    }
}

/// A high wall a few rows into a `w`×`h` map, lower blocks and low ground on both sides of the
/// tile's edge, seen along v from both sides, so that rays cross the tile's edge both ways.
fn exact_across_tile_edges(w: u32, h: u32) {
    let map = HeightMap::new(w, h, |x, y| {
        if (4..20).contains(&y) {
            1.0
        } else if (h / 3..h * 2 / 3).contains(&y) && x % 20 < 12 {
            0.6
        } else {
            0.2
        }
    });
    let m = procedural::material_from_height("tiled", map.clone(), SCALE);
    let g = gpu();
    for from_far_side in [false, true] {
        for angle in [60.0f32, 80.0] {
            let mut s = scene(&m, Technique::Exact, angle);
            if from_far_side {
                // From -z: rays move toward +v.
                s.camera.eye.z = -s.camera.eye.z;
            }
            let hit = hits(&s);
            let reference = s.draw(g, |scene| reference_hits(scene, &map, SIZE, SIZE));
            let st = compare(&hit, &reference, (w, h)).0;
            assert!(
                st.pixels > 3000,
                "{w}×{h} {angle}: only {} pixels",
                st.pixels
            );
            // Errors here would sit only where rays cross the map's edge: count them.
            assert!(
                st.p99 <= 0.5 && st.mean <= 0.05 && st.over_one < 1e-3,
                "{w}×{h}, far side {from_far_side}, {angle}°: exact error mean {} p99 {} \
                 texels, {:.3}% over one",
                st.mean,
                st.p99,
                st.over_one * 100.0
            );
        }
    }
}

#[test]
fn marching_techniques_stay_within_their_stated_bounds() {
    // The bounds the README states for the linear marches at the default 8..32 layers, height
    // scale 0.1, 256² maps: mean error under 3 texels at 60° and under 15 at 80°. They are far from
    // exact (p99 of tens of texels at steps), which is the point of `exact`.
    for (name, m) in scenes() {
        for (angle, bound) in [(60.0, 3.0), (80.0, 15.0)] {
            let pom = stats(&m, Technique::Pom, angle);
            let relief = stats(&m, Technique::Relief, angle);
            let exact = stats(&m, Technique::Exact, angle);
            if name != "noise" {
                assert!(pom.mean < bound, "{name} {angle}: pom mean {}", pom.mean);
                assert!(
                    relief.mean < bound,
                    "{name} {angle}: relief mean {}",
                    relief.mean
                );
            } else {
                // High-frequency noise defeats every fixed-step march (mean 5-30 texels).
                assert!(
                    pom.mean < 6.0 * bound,
                    "{name} {angle}: pom mean {}",
                    pom.mean
                );
            }
            // Binary refinement never does worse than POM's interpolation by more than a hair.
            assert!(
                relief.mean <= pom.mean * 1.05 + 0.01,
                "{name} {angle}: {relief:?} vs {pom:?}"
            );
            // And the exact tracer is in another class.
            assert!(
                exact.mean * 20.0 < pom.mean,
                "{name} {angle}: {exact:?} vs {pom:?}"
            );
        }
    }
    // On smooth dunes at 60° POM is good: p99 under a texel.
    let dunes = &scenes()[2].1;
    let pom = stats(dunes, Technique::Pom, 60.0);
    assert!(pom.p99 < 1.0, "dunes pom p99 {}", pom.p99);
}

#[test]
fn steep_parallax_stair_steps() {
    // With a fixed 16 layers, every steep hit depth is a whole number of layers: the stairs.
    // POM interpolates between layers and is not quantised.
    let dunes = &scenes()[2].1;
    let on_layer = |t: Technique| {
        let mut s = scene(dunes, t, 60.0);
        s.shading.layers = (16, 16);
        let h = hits(&s);
        let depths: Vec<f32> = h.pixels.iter().flatten().map(|p| p[2]).collect();
        let q = depths
            .iter()
            .filter(|d| ((*d * 16.0) - (*d * 16.0).round()).abs() < 1e-3)
            .count();
        q as f64 / depths.len() as f64
    };
    let steep = on_layer(Technique::Steep);
    let pom = on_layer(Technique::Pom);
    assert!(steep > 0.95, "steep: {steep} of depths on layers");
    assert!(pom < 0.3, "pom: {pom} of depths on layers");
}

/// A 128² map: a raised box (h = 1) over texels 48..80 on a floor (h = 0).
fn box_material() -> Material {
    let h = HeightMap::new(128, 128, |x, y| {
        if (48..80).contains(&x) && (48..80).contains(&y) {
            1.0
        } else {
            0.0
        }
    });
    let mut m = procedural::material_from_height("box", h, SCALE);
    m.albedo = image::RgbaImage::from_pixel(1, 1, image::Rgba([200, 200, 200, 255]));
    m
}

/// The pixel where world point `p` lands.
fn project(s: &TestScene, p: Vec3) -> (u32, u32) {
    let aspect = s.size.0 as f32 / s.size.1 as f32;
    let c: Vec4 = s.camera.projection(aspect) * s.camera.view() * p.extend(1.0);
    let ndc = c.truncate() / c.w;
    (
        ((ndc.x * 0.5 + 0.5) * s.size.0 as f32) as u32,
        ((0.5 - ndc.y * 0.5) * s.size.1 as f32) as u32,
    )
}

fn luma_around(img: &Image, (x, y): (u32, u32)) -> f64 {
    img.mean_in(x - 2, y - 2, x + 3, y + 3)
}

#[test]
fn self_shadowing_darkens_the_far_side_of_a_box_only() {
    let mut s = TestScene::new(Mesh::quad(), box_material());
    s.size = (160, 160);
    s.camera = Camera::new(Vec3::new(0.0, 2.2, 0.001), Vec3::ZERO, 60.0);
    // Low light from +x: the box (x in -0.25..0.25 in world) casts its shadow toward -x. A
    // point light there, and a directional one from the same direction.
    let from = Vec3::new(2.0, 0.6, 0.0);
    for (light, mode) in [
        Light::point(from, Vec3::ONE, 6.0),
        Light::directional(from, Vec3::ONE, 1.1),
    ]
    .into_iter()
    .flat_map(|l| [(l, Shadows::Soft), (l, Shadows::Exact)])
    {
        s.lights = vec![light];
        s.shading.technique = Technique::Exact;
        s.shading.height_scale = SCALE;
        s.shading.shadows = Shadows::Off;
        let lit = s.render();
        s.shading.shadows = mode;
        let shadowed = s.render();
        // The floor just beyond the box, away from the light (world x = -0.33): darker.
        let far = project(&s, Vec3::new(-0.33, 0.0, 0.0));
        let (a, b) = (luma_around(&lit, far), luma_around(&shadowed, far));
        assert!(
            b < a * 0.6,
            "{light:?} {mode}: shadow side: {a} without, {b} with shadows"
        );
        // The floor on the lit side (x = +0.6) and the box top are left alone.
        for p in [Vec3::new(0.6, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.0)] {
            let px = project(&s, p);
            let (a, b) = (luma_around(&lit, px), luma_around(&shadowed, px));
            assert!((a - b).abs() < 2.0, "{light:?} {mode}: {p}: {a} vs {b}");
        }
    }
}

#[test]
fn exact_shadows_match_the_cpu_reference() {
    // A low sun (21° above the surface) from an azimuth off both axes, over every scene and
    // the box's thin-edged shadows: each pixel's visibility as the GPU traced it (the `shadow`
    // debug view) against relief_core::trace::lit, in f64, from the surface point at the UV
    // the GPU shades (for `exact` its hit; for POM and steep, whose traced points lie off the
    // surface, the field's point there).
    let sun = Light::directional(Vec3::new(1.0, 0.45, 0.6), Vec3::ONE, 1.0);
    let g = gpu();
    let mut materials = scenes();
    materials.push(("box", box_material()));
    for (name, m) in materials {
        for (technique, angle) in [
            (Technique::Exact, 30.0f32),
            (Technique::Exact, 70.0),
            (Technique::Pom, 70.0),
            (Technique::Steep, 30.0),
        ] {
            let mut s = scene(&m, technique, angle);
            s.lights = vec![sun];
            s.shading.shadows = Shadows::Exact;
            let vis = s.draw(g, |scene| {
                render_floats(g, scene, DebugView::Shadow, SIZE, SIZE).unwrap()
            });
            let shaded = hits(&s);
            let reference = s.draw(g, |scene| reference_hits(scene, &m.height, SIZE, SIZE));
            let points: Vec<_> = reference
                .iter()
                .zip(&shaded.pixels)
                .map(|(r, h)| {
                    r.as_ref()?;
                    let h = h.as_ref()?;
                    Some(glam::DVec2::new(h[0] as f64, h[1] as f64))
                })
                .collect();
            let n = points.iter().flatten().count();
            let (agree, dark) = shadow_agreement(&vis, &points, &m.height, &sun, SCALE as f64);
            let what = format!("{name} {technique} {angle}°");
            assert!(n > 3000, "{what}: only {n} pixels");
            // Shadows there are (so that agreement is not all-lit against all-lit)...
            assert!(dark > 0.03 && dark < 0.97, "{what}: {dark} in shadow");
            // ...and the GPU's match the reference but for pixels on their edges (measured:
            // every pixel of the twenty views).
            assert!(
                agree >= 0.99,
                "{what}: {:.2}% of pixels disagree ({:.1}% in shadow)",
                (1.0 - agree) * 100.0,
                dark * 100.0
            );
        }
    }
}

#[test]
fn exact_penumbrae_match_the_cpu_reference() {
    // The sun of the test above as a disc 6° across, its penumbra seen past one horizon and
    // past three (the default): each pixel's visible share of it as the GPU found it (the
    // `shadow` debug view) against relief_core::trace::light_fraction_planes in f64, from the
    // same surface points.
    let sun = Light::directional(Vec3::new(1.0, 0.45, 0.6), Vec3::ONE, 1.0);
    let angle = 6.0f32;
    let g = gpu();
    let mut materials = scenes();
    materials.push(("box", box_material()));
    for (name, m) in materials {
        for view in [30.0f32, 70.0] {
            let mut disc_means = Vec::new();
            for planes in [1, 3] {
                let mut s = scene(&m, Technique::Exact, view);
                s.lights = vec![sun];
                s.shading.shadows = Shadows::Exact;
                s.shading.light_angle = angle;
                s.shading.penumbra_planes = planes;
                let vis = s.draw(g, |scene| {
                    render_floats(g, scene, DebugView::Shadow, SIZE, SIZE).unwrap()
                });
                let reference = s.draw(g, |scene| reference_hits(scene, &m.height, SIZE, SIZE));
                let points = reference_points(&reference);
                let (map, scale) = (&m.height, SCALE as f64);
                let e = penumbra_error(&vis, &points, map, &sun, scale, angle, planes);
                let what = format!("{name} {view}°, {planes} planes: {e:?}");
                assert!(e.pixels > 3000, "{what}");
                // Penumbrae there are (1.7-12 % of the pixels), and the GPU's shares match the
                // reference's (measured: mean 1.1e-4 or less, p99 2.2e-4 or less: f32 against
                // f64).
                assert!(e.partial > 0.01, "{what}");
                assert!(e.mean < 1e-3 && e.p99 < 5e-3, "{what}");
                // And against the disc itself, 256 exact shadow rays per point on every 7th
                // point: what the horizon approximation costs. Measured with one plane: mean
                // 0.0005-0.004 and 97-100 % within 0.02 on the smooth, stepped and bricked maps;
                // on the noise, whose peaks are corners everywhere, mean 0.022-0.025 and 86-88 %
                // within 0.02. With three: 0.0003-0.0019 and 98-100 %, the noise 0.006-0.007
                // and 90-91 %.
                let d = penumbra_disc_error(&vis, &points, map, &sun, scale, angle, 7, 256);
                let what = format!("{name} {view}°, {planes} planes, against the disc: {d:?}");
                let (mean, within) = match (name == "noise", planes) {
                    (true, 1) => (0.04, 0.8),
                    (true, _) => (0.012, 0.85),
                    (false, 1) => (0.008, 0.95),
                    (false, _) => (0.003, 0.975),
                };
                assert!(d.pixels > 1000 && d.partial > 0.01, "{what}");
                assert!(d.mean < mean && d.within > within, "{what}");
                disc_means.push(d.mean);
            }
            // Where the one plane is off (the dunes' smooth crests are edges already: there
            // both are at the rays' own resolution), three planes are nearer the disc.
            if disc_means[0] > 0.002 {
                assert!(
                    disc_means[1] < 0.7 * disc_means[0],
                    "{name} {view}°: the disc's mean error {disc_means:?} with 1 and 3 planes"
                );
            }
        }
    }
}

#[test]
fn each_light_has_its_own_angle() {
    // A light's own angle draws what the scene's light angle does, and a light without one,
    // drawn in the same pipeline as a light with one, keeps its hard shadow.
    let sun = Light::directional(Vec3::new(1.0, 0.45, 0.6), Vec3::ONE, 1.0);
    let other = Light::directional(Vec3::new(-1.0, 0.3, 0.5), Vec3::ONE, 1.0);
    let g = gpu();
    let m = Material::bricks(256);
    let shadow_view = |lights: Vec<Light>, angle: f32| {
        let mut s = scene(&m, Technique::Exact, 60.0);
        s.lights = lights;
        s.shading.shadows = Shadows::Exact;
        s.shading.light_angle = angle;
        let vis = s.draw(g, |scene| {
            render_floats(g, scene, DebugView::Shadow, SIZE, SIZE).unwrap()
        });
        (s, vis)
    };
    let (_, global) = shadow_view(vec![sun], 6.0);
    let (_, own) = shadow_view(vec![sun.with_angle(6.0)], 0.0);
    assert!(
        global.pixels == own.pixels,
        "a light's own 6° differs from the scene's"
    );
    let (s, mixed) = shadow_view(vec![sun, other.with_angle(6.0)], 0.0);

    let reference = s.draw(g, |scene| reference_hits(scene, &m.height, SIZE, SIZE));
    let (agree, dark) = shadow_agreement(
        &mixed,
        &reference_points(&reference),
        &m.height,
        &sun,
        SCALE as f64,
    );
    assert!(agree >= 0.99 && dark > 0.03, "{agree} agree, {dark} dark");
    let greys = mixed
        .pixels
        .iter()
        .flatten()
        .filter(|p| p[0] > 0.05 && p[0] < 0.95)
        .count();
    assert!(greys < 20, "{greys} grey pixels in a hard shadow");
}

#[test]
fn a_flat_floor_sees_the_whole_disc_however_small() {
    // Nothing rises above a flat field, so every pixel sees all of the light, whatever its
    // size and however many planes cut it. A disc of 1e-6 rad (a light of no size drawn in a
    // penumbra pipeline is one of 1e-5) once read 95 % lit here: its horizon was differenced
    // as elevations near 1 rad, whose f32 rounding is a tenth of such a disc.
    let sun = Light::directional(Vec3::new(1.0, 0.45, 0.6), Vec3::ONE, 1.0);
    let g = gpu();
    let flat = procedural::material_from_height("flat", HeightMap::constant(64, 64, 0.5), SCALE);
    for planes in [1, 3, 8] {
        for angle in [0.0001f32, 0.01, 1.0, 10.0] {
            let mut s = scene(&flat, Technique::Exact, 60.0);
            s.lights = vec![sun];
            s.shading.shadows = Shadows::Exact;
            s.shading.light_angle = angle;
            s.shading.penumbra_planes = planes;
            let vis = s.draw(g, |scene| {
                render_floats(g, scene, DebugView::Shadow, SIZE, SIZE).unwrap()
            });
            let lit = vis.pixels.iter().flatten().map(|p| p[0]);
            let least = lit.fold(f32::MAX, f32::min);
            assert!(
                least > 0.999,
                "{planes} planes, {angle}°: a pixel {least} lit"
            );
        }
    }
}

#[test]
fn sphere_lights_widen_their_penumbrae_near_them() {
    // A point light as a sphere of radius 0.1 half a unit above the quad: each point sees it
    // 2 asin(0.1 / d) across, as light_fraction takes it, and nearer points see wider discs.
    let light = Light::point(Vec3::new(0.3, 0.5, 0.2), Vec3::ONE, 2.0).with_radius(0.1);
    let g = gpu();
    for (name, m) in [("bricks", Material::bricks(256)), ("box", box_material())] {
        let mut s = scene(&m, Technique::Exact, 50.0);
        s.lights = vec![light];
        s.shading.shadows = Shadows::Exact;
        let vis = s.draw(g, |scene| {
            render_floats(g, scene, DebugView::Shadow, SIZE, SIZE).unwrap()
        });
        let reference = s.draw(g, |scene| reference_hits(scene, &m.height, SIZE, SIZE));
        let points = reference_points(&reference);
        let e = penumbra_error(
            &vis,
            &points,
            &m.height,
            &light,
            SCALE as f64,
            0.0,
            s.shading.penumbra_planes,
        );
        assert!(e.pixels > 3000 && e.partial > 0.01, "{name}: {e:?}");
        assert!(e.mean < 1e-3 && e.p99 < 5e-3, "{name}: {e:?}");
        // Against a fixed disc of the angle seen from the quad's far corner, the nearest
        // points' penumbrae are wider: more of the pixels are partly lit.
        let far = 2.0
            * (0.1f64 / (light.position.as_dvec3() - glam::DVec3::new(-1.0, 0.0, -1.0)).length())
                .asin();
        let mut fixed = s.lights[0];
        fixed.radius = None;
        let narrow = penumbra_error(
            &vis,
            &points,
            &m.height,
            &fixed,
            SCALE as f64,
            far.to_degrees() as f32,
            s.shading.penumbra_planes,
        );
        assert!(
            narrow.partial < e.partial,
            "{name}: {} >= {}",
            narrow.partial,
            e.partial
        );
    }
}

#[test]
fn sample_counts_include_the_shadow_rays() {
    // The `steps` view and the bench count every height read: with soft shadows each pixel
    // below the polygon (depth > 0) adds the march's 16 per light toward it; exact ones add
    // the shadow walk's reads and one to find the point's depth; a penumbra's walk reads more.
    let sun = Light::directional(Vec3::new(1.0, 0.45, 0.6), Vec3::ONE, 1.0);
    let m = Material::bricks(256);
    let count = |shadows: Shadows, angle: f32| {
        let mut s = scene(&m, Technique::Exact, 60.0);
        s.lights = vec![sun, sun];
        s.shading.shadows = shadows;
        s.shading.light_angle = angle;
        hits(&s).pixels
    };
    let off = count(Shadows::Off, 0.0);
    let soft = count(Shadows::Soft, 0.0);
    let exact = count(Shadows::Exact, 0.0);
    let penumbra = count(Shadows::Exact, 6.0);
    let (mut n, mut extra_exact, mut extra_penumbra) = (0, 0.0, 0.0);
    for i in 0..off.len() {
        let (Some(o), Some(s), Some(e), Some(p)) = (off[i], soft[i], exact[i], penumbra[i]) else {
            continue;
        };
        // The same view ray in all four.
        assert_eq!((o[0], o[1], o[2]), (s[0], s[1], s[2]));
        let want = if o[2] > 0.0 { 32.0 } else { 0.0 };
        assert_eq!(s[3] - o[3], want, "pixel {i}: {o:?} {s:?}");
        assert!(e[3] - o[3] >= 2.0, "pixel {i}: {o:?} {e:?}");
        n += 1;
        extra_exact += (e[3] - o[3]) as f64;
        extra_penumbra += (p[3] - o[3]) as f64;
    }
    assert!(n > 3000);
    assert!(
        extra_penumbra > extra_exact,
        "{extra_penumbra} <= {extra_exact}"
    );
}

#[test]
fn silhouettes_take_no_shadow_from_the_next_tile() {
    // A wall along the map's right edge (texels 124..128 of 128), a sun low from -x. Tiled, the
    // wall's copy left of u = 0 shadows the floor along the left edge (12.8 texels high at
    // scale 0.1, a shadow about 43 texels long); a non-tiling material (--silhouette) has
    // nothing there, so the same floor is lit, in both shadow modes.
    let map = HeightMap::new(128, 128, |x, _| if x >= 124 { 1.0 } else { 0.0 });
    let m = procedural::material_from_height("edge wall", map, SCALE);
    let mut s = TestScene::new(Mesh::quad(), m);
    s.size = (160, 160);
    s.camera = Camera::new(Vec3::new(0.0, 2.6, 0.001), Vec3::ZERO, 60.0);
    s.lights = vec![Light::directional(
        Vec3::new(-1.0, 0.3, 0.0),
        Vec3::ONE,
        1.0,
    )];
    s.shading.technique = Technique::Exact;
    s.shading.height_scale = SCALE;
    s.shading.debug = DebugView::Shadow;
    // Texel 16 from the left edge, mid-height; and the middle of the floor (lit either way).
    let near_edge = project(&s, Vec3::new(2.0 * 16.5 / 128.0 - 1.0, 0.0, 0.0));
    let middle = project(&s, Vec3::new(0.0, 0.0, 0.3));
    for mode in [Shadows::Soft, Shadows::Exact] {
        s.shading.shadows = mode;
        for silhouette in [false, true] {
            s.shading.silhouette = silhouette;
            let img = s.render();
            let (edge, mid) = (luma_around(&img, near_edge), luma_around(&img, middle));
            assert!(mid > 240.0, "{mode} silhouette {silhouette}: middle {mid}");
            if silhouette {
                assert!(
                    edge > 240.0,
                    "{mode}: a silhouette's edge is shadowed ({edge})"
                );
            } else {
                assert!(
                    edge < 60.0,
                    "{mode}: the tiled wall casts no shadow ({edge})"
                );
            }
        }
    }
}

#[test]
fn depth_offset_moves_the_intersection_with_a_cube() {
    // A floor whose whole surface lies at half depth, and a red cube pushed halfway into it.
    let mut floor =
        procedural::material_from_height("half", HeightMap::constant(64, 64, 0.5), SCALE);
    floor.albedo = image::RgbaImage::from_pixel(1, 1, image::Rgba([40, 90, 200, 255]));
    let mut s = TestScene::new(Mesh::quad(), floor);
    let red = Material::constant([230, 20, 20, 255], Vec3::Z);
    s.extra = vec![(Mesh::cube(), red, Mat4::from_scale(Vec3::splat(0.3)))];
    s.size = (160, 120);
    s.camera = Camera::new(Vec3::new(0.0, 1.2, 1.6), Vec3::ZERO, 45.0);
    s.shading.technique = Technique::Exact;
    s.shading.height_scale = SCALE;
    let reds = |img: &Image| {
        img.rgba
            .chunks_exact(4)
            .filter(|p| p[0] as u32 > 2 * p[2] as u32 + 10 && p[0] as u32 > 2 * p[1] as u32 + 10)
            .count()
    };
    let without = reds(&s.render());
    s.shading.depth_offset = true;
    let with = reds(&s.render());
    // The floor's visible surface is now 0.05 UV (0.1 world units) below the polygon, so more of
    // the cube shows above it.
    assert!(
        with as f64 > without as f64 * 1.08,
        "red pixels {without} -> {with}"
    );
    // A floor at full height (h = 1) is at the polygon: depth offset changes nothing there.
    let mut flat = s.clone();
    flat.material =
        procedural::material_from_height("top", HeightMap::constant(64, 64, 1.0), SCALE);
    flat.shading.depth_offset = false;
    let a = reds(&flat.render());
    flat.shading.depth_offset = true;
    let b = reds(&flat.render());
    assert!((a as i64 - b as i64).abs() <= 2, "{a} vs {b}");
}

#[test]
fn silhouette_discards_what_leaves_the_texture() {
    let m = procedural::material_from_height("steps", procedural::steps(256), SCALE);
    let mut s = scene(&m, Technique::Exact, 70.0);
    let all = hits(&s);
    s.shading.silhouette = true;
    let cut = hits(&s);
    let covered = |h: &relief_render::accuracy::HitImage| h.pixels.iter().flatten().count();
    // Near the quad's far and side edges the traced UV leaves [0, 1]: those pixels go.
    assert!(
        covered(&cut) + 50 < covered(&all),
        "{} vs {}",
        covered(&cut),
        covered(&all)
    );
    for p in cut.pixels.iter().flatten() {
        assert!(
            (0.0..=1.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1]),
            "{p:?}"
        );
    }
}

#[test]
fn parallax_fades_out_below_one_texel() {
    // At a height scale whose largest offset is a fifth of a texel, every parallax technique
    // renders exactly like plain normal mapping; at a visible scale they do not.
    let m = Material::bricks(256);
    for t in [Technique::Parallax, Technique::Pom, Technique::Relief] {
        let mut s = scene(&m, Technique::Normal, 60.0);
        s.shading.height_scale = 0.2 / (256.0 * 60f32.to_radians().tan());
        let normal = s.render();
        s.shading.technique = t;
        let faded = s.render();
        assert_eq!(normal.diff(&faded).0, 0, "{t} at a sub-texel scale");
        s.shading.height_scale = SCALE;
        let (_, mean) = normal.diff(&s.render());
        assert!(mean > 1.0, "{t} at a visible scale: {mean}");
    }
}

#[test]
fn a_second_uv_set_follows_the_parallax_offset_through_its_own_mapping() {
    // The albedo on its own set, mirrored in u (uv1 = (1 - u, v)), with the albedo image mirrored
    // to match, must render exactly as the plain material: the parallax offset found in set 0
    // moves set 1 by J·offset with J = diag(-1, 1). Applying the offset unchanged would shift
    // the bricks the wrong way along u.
    let base = Material::bricks(256);
    let mut mirrored = base.clone();
    mirrored.albedo = image::imageops::flip_horizontal(&base.albedo);
    let mut two_sets = Mesh::quad();
    two_sets.uvs1 = Some(
        two_sets
            .uvs
            .iter()
            .map(|u| glam::Vec2::new(1.0 - u.x, u.y))
            .collect(),
    );
    // Seen from the side along u as well as v, so the offset has a large u component.
    let setup = |mesh: Mesh, material: Material, scale: f32| {
        let mut s = TestScene::new(mesh, material);
        s.camera = Camera::new(Vec3::new(1.3, 0.9, 0.5), Vec3::ZERO, 45.0);
        s.shading.technique = Technique::Exact;
        s.shading.height_scale = scale;
        s.size = (SIZE, SIZE);
        s
    };
    let plain = setup(Mesh::quad(), base.clone(), SCALE).render();
    let mirrored_set = setup(two_sets, mirrored, SCALE).render();
    let (_, mean) = mirrored_set.diff(&plain);
    let flip = mirrored_set.flip_mean(&plain);
    // The check can fail: parallax moves this view's albedo by far more than the tolerance.
    let (_, moved) = setup(Mesh::quad(), base, 0.0).render().diff(&plain);
    assert!(
        moved > 5.0,
        "parallax barely moves the view: mean abs {moved}"
    );
    assert!(
        mean < 0.5 && flip < 0.01,
        "mirrored second set: mean abs {mean}, flip {flip} (parallax moves {moved})"
    );
}

/// Where the ray from `p` along `d` (t in [0, t_max]) first enters the box `lo..hi`, if it does
/// (slabs).
fn ray_box(p: Vec3, d: Vec3, t_max: f32, lo: Vec3, hi: Vec3) -> Option<f32> {
    let (mut t0, mut t1) = (0.0f32, t_max);
    for i in 0..3 {
        if d[i].abs() < 1e-9 {
            if p[i] < lo[i] || p[i] > hi[i] {
                return None;
            }
        } else {
            let (a, b) = ((lo[i] - p[i]) / d[i], (hi[i] - p[i]) / d[i]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
    }
    (t0 <= t1).then_some(t0)
}

/// Renders `s` (a floor whose visible surface lies at height `floor_y`, and cubes as extra
/// objects given by their boxes) and checks the object shadows pixel by pixel against the
/// geometry: a floor point whose way to the light passes through a box shrunk by a margin is
/// black in the `shadow` view and, lit, as dark as with the light off; one whose way misses the
/// box grown by the margin is white, and lit as with object shadows off. Points near a box's
/// shadow edge (within the margin: pixels, shadow texels, filtering) and pixels that see a box
/// are left out. Returns the pixels found shadowed and lit.
fn check_object_shadows(s: &TestScene, boxes: &[(Vec3, Vec3)], floor_y: f32) -> (usize, usize) {
    const MARGIN: f32 = 0.04;
    let aspect = s.size.0 as f32 / s.size.1 as f32;
    let inverse = (s.camera.projection(aspect) * s.camera.view()).inverse();
    let mut debug = s.clone();
    debug.shading.debug = DebugView::Shadow;
    let vis = debug.render();
    let lit = s.render();
    let mut off = s.clone();
    off.shading.object_shadows = false;
    let unshadowed = off.render();
    let mut dark = s.clone();
    dark.lights.clear();
    let ambient = dark.render();
    let light = s.lights[0];
    let (mut shadowed, mut open) = (0, 0);
    for py in 0..s.size.1 {
        for px in 0..s.size.0 {
            let ndc = Vec3::new(
                (px as f32 + 0.5) / s.size.0 as f32 * 2.0 - 1.0,
                1.0 - (py as f32 + 0.5) / s.size.1 as f32 * 2.0,
                0.0,
            );
            let a = inverse.project_point3(ndc);
            let b = inverse.project_point3(ndc.with_z(1.0));
            let d = (b - a).normalize();
            let grow = |(lo, hi): (Vec3, Vec3), m: f32| (lo - Vec3::splat(m), hi + Vec3::splat(m));
            // Pixels that see a box (or nearly) are not the floor's.
            if boxes.iter().any(|&bx| {
                let (lo, hi) = grow(bx, MARGIN);
                ray_box(a, d, 1e9, lo, hi).is_some()
            }) {
                continue;
            }
            let t = (floor_y - a.y) / d.y;
            let p = a + d * t;
            if p.x.abs() > 0.95 || p.z.abs() > 0.95 {
                continue;
            }
            let (to, t_max) = if light.directional {
                (light.position.normalize(), 1e9)
            } else {
                let v = light.position - p;
                (v.normalize(), v.length())
            };
            let blocked = |m: f32| {
                boxes.iter().any(|&bx| {
                    let (lo, hi) = grow(bx, m);
                    ray_box(p, to, t_max, lo, hi).is_some()
                })
            };
            let at = |img: &Image| img.px(px, py);
            let what = format!("pixel ({px}, {py}), floor point {p}");
            if blocked(-MARGIN) {
                shadowed += 1;
                assert!(
                    at(&vis)[0] < 20,
                    "{what}: in shadow, visibility {:?}",
                    at(&vis)
                );
                let (l, o) = (at(&lit), at(&ambient));
                assert!(
                    (0..3).all(|c| l[c].abs_diff(o[c]) <= 2),
                    "{what}: in shadow {l:?}, with the light off {o:?}"
                );
            } else if !blocked(MARGIN) {
                open += 1;
                assert!(at(&vis)[0] > 235, "{what}: lit, visibility {:?}", at(&vis));
                assert_eq!(at(&lit), at(&unshadowed), "{what}: lit");
            }
        }
    }
    (shadowed, open)
}

/// A floor for the object-shadow tests: its whole surface at height `h` (1: the polygon).
fn shadow_floor(h: f32) -> TestScene {
    let mut floor =
        procedural::material_from_height("level", HeightMap::constant(64, 64, h), SCALE);
    floor.albedo = image::RgbaImage::from_pixel(1, 1, image::Rgba([180, 180, 180, 255]));
    let mut s = TestScene::new(Mesh::quad(), floor);
    s.size = (160, 160);
    s.camera = Camera::new(Vec3::new(0.0, 2.6, 0.001), Vec3::ZERO, 60.0);
    s.shading.technique = Technique::Exact;
    s.shading.height_scale = SCALE;
    s
}

/// A unit cube of half-size `half` at `at`, as an extra object, and its box.
fn shadow_cube(s: &mut TestScene, at: Vec3, half: f32) -> (Vec3, Vec3) {
    let grey = Material::constant([200, 200, 200, 255], Vec3::Z);
    s.extra.push((
        Mesh::cube(),
        grey,
        Mat4::from_translation(at) * Mat4::from_scale(Vec3::splat(half)),
    ));
    (at - Vec3::splat(half), at + Vec3::splat(half))
}

/// How many shadow views the renderer fits for `s`'s casters and first light.
fn shadow_view_count(s: &TestScene) -> u32 {
    s.draw(gpu(), |scene| {
        relief_render::shadow::shadow_views(scene, relief_render::shadow::SHADOW_MAP_SIZE)
            .map_or(0, |(g, _)| g.views[0][1])
    })
}

#[test]
fn objects_cast_the_shadows_their_geometry_predicts() {
    // One floating cube, under a directional light and a point light outside it (one shadow
    // view each); then two cubes with a point light between them (a cube of six views).
    let mut one = shadow_floor(1.0);
    let b = shadow_cube(&mut one, Vec3::new(0.0, 0.45, 0.1), 0.2);
    for light in [
        Light::directional(Vec3::new(1.0, 1.0, 0.3), Vec3::ONE, 1.0),
        Light::point(Vec3::new(0.7, 1.3, -0.4), Vec3::ONE, 3.0),
    ] {
        one.lights = vec![light];
        assert_eq!(shadow_view_count(&one), 1, "{light:?}");
        let (shadowed, open) = check_object_shadows(&one, &[b], 0.0);
        assert!(
            shadowed > 300 && open > 3000,
            "{light:?}: {shadowed} shadowed, {open} lit"
        );
    }
    let mut two = shadow_floor(1.0);
    let boxes = [
        shadow_cube(&mut two, Vec3::new(-0.5, 0.5, 0.0), 0.15),
        shadow_cube(&mut two, Vec3::new(0.5, 0.5, 0.2), 0.15),
    ];
    two.lights = vec![Light::point(Vec3::new(0.0, 1.1, 0.1), Vec3::ONE, 3.0)];
    // Seen from the front: from above the light, each cube would hide its own shadow.
    two.camera = Camera::new(Vec3::new(0.0, 1.8, 2.0), Vec3::new(0.0, 0.0, -0.1), 60.0);
    assert_eq!(shadow_view_count(&two), 6);
    let (shadowed, open) = check_object_shadows(&two, &boxes, 0.0);
    assert!(
        shadowed > 300 && open > 3000,
        "{shadowed} shadowed, {open} lit"
    );
}

#[test]
fn a_cut_out_caster_shadows_only_where_it_is_opaque() {
    // A plane floating at 0.3 over the floor, 0.6 wide, its albedo transparent on its left half
    // (alpha 0) and opaque on its right: MASK at 0.5 (and BLEND, which casts where over half
    // opaque). A light along (1, 0.5, 0) throws the plane's shadow 0.6 to the left: the opaque
    // half's onto x in −0.6..−0.3, the transparent half's (none) onto x in −0.9..−0.6, both
    // clear of the plane as the camera above sees it (its edge is over x = −0.34).
    let plane = |alpha: relief_core::material::AlphaMode| {
        let mut s = shadow_floor(1.0);
        let mut m = Material::constant([200, 200, 200, 255], Vec3::Z);
        m.albedo = image::RgbaImage::from_fn(8, 1, |x, _| {
            image::Rgba([200, 200, 200, if x < 4 { 0 } else { 255 }])
        });
        m.surface.alpha = alpha;
        s.extra.push((
            Mesh::quad(),
            m,
            Mat4::from_translation(Vec3::new(0.0, 0.3, 0.0)) * Mat4::from_scale(Vec3::splat(0.3)),
        ));
        s.lights = vec![Light::directional(Vec3::new(1.0, 0.5, 0.0), Vec3::ONE, 1.0)];
        s.shading.debug = DebugView::Shadow;
        s
    };
    // The shadow view's mean over a band of the floor (x0..x1, |z| < 0.15).
    let band = |s: &TestScene, img: &Image, x0: f32, x1: f32| {
        let aspect = s.size.0 as f32 / s.size.1 as f32;
        let vp = s.camera.projection(aspect) * s.camera.view();
        let (mut sum, mut n) = (0.0, 0.0);
        for i in 0..20 {
            for k in 0..10 {
                let p = Vec3::new(
                    x0 + (x1 - x0) * (i as f32 + 0.5) / 20.0,
                    0.0,
                    -0.15 + 0.3 * (k as f32 + 0.5) / 10.0,
                );
                let c = vp * p.extend(1.0);
                let (nx, ny) = (c.x / c.w, c.y / c.w);
                let px = ((nx * 0.5 + 0.5) * s.size.0 as f32) as u32;
                let py = ((0.5 - ny * 0.5) * s.size.1 as f32) as u32;
                sum += img.px(px, py)[0] as f32;
                n += 1.0;
            }
        }
        sum / n
    };
    use relief_core::material::AlphaMode;
    for alpha in [AlphaMode::Mask(0.5), AlphaMode::Blend] {
        let s = plane(alpha);
        let img = s.render();
        let (under_opaque, under_clear) =
            (band(&s, &img, -0.55, -0.38), band(&s, &img, -0.85, -0.65));
        assert!(
            under_opaque < 20.0 && under_clear > 235.0,
            "{alpha:?}: the opaque half's shadow {under_opaque}, the clear half's {under_clear}"
        );
    }
    // The same plane opaque shadows both bands: the cut is the albedo's alpha, not the plane.
    let s = plane(AlphaMode::Opaque);
    let img = s.render();
    assert!(band(&s, &img, -0.85, -0.65) < 20.0);
}

/// The objects `s` draws into its shadow maps (`relief_render::shadow::casters`), by index.
fn caster_indices(s: &TestScene) -> Vec<usize> {
    s.draw(gpu(), |scene| {
        relief_render::shadow::casters(scene)
            .into_iter()
            .map(|(o, _)| {
                let i = scene.objects.iter().position(|x| std::ptr::eq(x, o));
                i.unwrap()
            })
            .collect()
    })
}

#[test]
fn a_relief_casts_from_the_bottom_of_its_relief_and_never_on_itself() {
    // A relief plate (half-size 0.4, 0.3 above a plain floor) whose whole surface lies the
    // height scale below its polygon: 0.1 UV units, 0.2 of the quad's model units, 0.08 in the
    // world. Its shadow is cast from that depth (0.088: a tenth more), and a low light (63°
    // from the vertical) moves the shadow's edge 0.19 world units between the polygon and the
    // pushed caster, well past the check's margins.
    let mut deep =
        procedural::material_from_height("deep", HeightMap::constant(64, 64, 0.0), SCALE);
    deep.albedo = image::RgbaImage::from_pixel(1, 1, image::Rgba([200, 80, 50, 255]));
    let mut s = TestScene::new(Mesh::quad(), deep);
    s.model = Mat4::from_translation(Vec3::new(0.0, 0.3, 0.0)) * Mat4::from_scale(Vec3::splat(0.4));
    s.main_casts_shadow = true;
    s.size = (160, 160);
    s.camera = Camera::new(Vec3::new(0.0, 2.6, 0.001), Vec3::ZERO, 60.0);
    s.shading.technique = Technique::Exact;
    s.shading.height_scale = SCALE;
    let mut floor = Material::constant([180, 180, 180, 255], Vec3::Z);
    floor.name = "floor".into();
    s.extra.push((Mesh::quad(), floor, Mat4::IDENTITY));
    s.lights = vec![Light::directional(Vec3::new(1.0, 0.5, 0.2), Vec3::ONE, 1.0)];
    // The floor, a plane lit from above with everything above it, casts nothing.
    assert_eq!(caster_indices(&s), vec![0]);
    let push = 0.4 * 2.0 * SCALE * 1.1;
    let y = 0.3 - push;
    let plate = (
        Vec3::new(-0.4, y - 0.05, -0.4),
        Vec3::new(0.4, y + 0.05, 0.4),
    );
    let (shadowed, open) = check_object_shadows(&s, &[plate], 0.0);
    assert!(
        shadowed > 300 && open > 3000,
        "{shadowed} shadowed, {open} lit"
    );
    // The plate itself is not shadowed by its own polygons: it draws as when it casts nothing.
    let mut alone = s.clone();
    alone.main_casts_shadow = false;
    let (with, without) = (s.render(), alone.render());
    let mut plate_pixels = 0;
    for py in 0..s.size.1 {
        for px in 0..s.size.0 {
            let (a, b) = (with.px(px, py), without.px(px, py));
            // The plate is red-brown; the floor is grey.
            if b[0] as i32 > b[2] as i32 + 20 {
                plate_pixels += 1;
                assert_eq!(a, b, "plate pixel ({px}, {py})");
            }
        }
    }
    assert!(plate_pixels > 2000, "{plate_pixels} plate pixels");
}

#[test]
fn a_plane_casts_only_when_something_lies_beyond_it_or_it_is_seen_from_there() {
    let mut s = shadow_floor(0.5);
    s.main_casts_shadow = true;
    shadow_cube(&mut s, Vec3::new(0.0, 0.45, 0.1), 0.2);
    s.lights = vec![Light::directional(Vec3::new(1.0, 1.0, 0.3), Vec3::ONE, 1.0)];
    assert_eq!(caster_indices(&s), vec![1], "the cube above the floor");
    // The cube wholly under the floor (below its relief's bottom, 0.1 world units down).
    let mut below = s.clone();
    below.extra[0].2 =
        Mat4::from_translation(Vec3::new(0.0, -0.5, 0.1)) * Mat4::from_scale(Vec3::splat(0.2));
    assert_eq!(caster_indices(&below), vec![0, 1], "a cube below the floor");
    // Only partly under: still left out.
    let mut straddling = s.clone();
    straddling.extra[0].2 =
        Mat4::from_translation(Vec3::new(0.0, 0.0, 0.1)) * Mat4::from_scale(Vec3::splat(0.2));
    assert_eq!(
        caster_indices(&straddling),
        vec![1],
        "a cube through the floor"
    );
    // Seen from below, or lit from below: the floor may shadow what it hides.
    let mut from_below = s.clone();
    from_below.camera = Camera::new(Vec3::new(0.0, -2.0, 0.5), Vec3::ZERO, 60.0);
    assert_eq!(caster_indices(&from_below), vec![0, 1], "seen from below");
    let mut lit_from_below = s.clone();
    lit_from_below.lights = vec![Light::point(Vec3::new(0.3, -1.0, 0.0), Vec3::ONE, 2.0)];
    assert_eq!(
        caster_indices(&lit_from_below),
        vec![0, 1],
        "lit from below"
    );
    // A curved relief mesh always casts (its parts may shadow each other).
    let mut sphere = s.clone();
    sphere.mesh = Mesh::sphere(32, 16);
    relief_core::tangent::generate(&mut sphere.mesh, relief_core::TangentMethod::MikkTSpace);
    assert_eq!(caster_indices(&sphere), vec![0, 1], "a sphere");
}

#[test]
fn object_shadows_fall_onto_the_traced_relief() {
    // The floor's surface is the whole height scale below the polygon (0.1 UV, 0.2 world
    // units): the cube's shadow lies where the light meets that surface, 0.2 further along
    // the light's direction than on the polygon. Checked against the sunken plane; the same
    // floor at the polygon's height would put the shadow's edge 0.2 units off.
    let mut s = shadow_floor(0.0);
    let b = shadow_cube(&mut s, Vec3::new(0.0, 0.45, 0.1), 0.2);
    s.lights = vec![Light::directional(Vec3::new(1.0, 1.0, 0.3), Vec3::ONE, 1.0)];
    let (shadowed, open) = check_object_shadows(&s, &[b], -2.0 * SCALE);
    assert!(
        shadowed > 300 && open > 3000,
        "{shadowed} shadowed, {open} lit"
    );
}

#[test]
fn sized_lights_give_object_shadows_penumbrae_as_wide_as_the_disc_does() {
    // A square plate (half-size 0.4) 0.3 above a floor at the polygon, a directional light
    // from +x, 31° off the vertical: the plate's edge at x = -0.4 casts its shadow's edge onto
    // the floor near x = -0.58. Across it, visibility goes from 1 to 0 over a band whose width
    // grows with the light's angle; the truth is the share of the light's disc seen past the
    // plate, integrated here over the disc.
    let mut s = shadow_floor(1.0);
    let grey = Material::constant([200, 200, 200, 255], Vec3::Z);
    let (h, half) = (0.3f32, 0.4f32);
    s.extra.push((
        Mesh::quad(),
        grey,
        Mat4::from_translation(Vec3::new(0.0, h, 0.0)) * Mat4::from_scale(Vec3::splat(half)),
    ));
    let toward = Vec3::new(0.6, 1.0, 0.0).normalize();
    s.lights = vec![Light::directional(toward, Vec3::ONE, 1.0)];
    s.shading.debug = DebugView::Shadow;
    s.size = (320, 320);
    // From the side the shadow falls to, so that the plate hides none of its edge.
    s.camera = Camera::new(Vec3::new(-1.8, 1.6, 0.0), Vec3::new(-0.6, 0.0, 0.0), 40.0);
    let xs: Vec<f32> = (0..=106).map(|i| -0.95 + 0.005 * i as f32).collect();
    // Rows enough to average out the filter's dither.
    let zs: Vec<f32> = (0..=20).map(|i| -0.2 + 0.02 * i as f32).collect();
    // The x where a profile falling from 1 (far out) to 0 (under the plate) crosses 0.9 and
    // 0.1: the band's 10-90 % width.
    let width = |profile: &[f32]| {
        let cross = |level: f32| {
            let i = profile.iter().position(|&v| v < level).expect("no shadow");
            assert!(i > 0, "shadowed at the profile's start");
            let (a, b) = (profile[i - 1], profile[i]);
            xs[i - 1] + (xs[i] - xs[i - 1]) * (a - level) / (a - b)
        };
        cross(0.1) - cross(0.9)
    };
    let measured = |angle: f32| {
        let mut t = s.clone();
        t.shading.light_angle = angle;
        let img = t.render();
        let profile: Vec<f32> = xs
            .iter()
            .map(|&x| {
                zs.iter()
                    .map(|&z| img.px_at(project(&t, Vec3::new(x, 0.0, z)))[0] as f32 / 255.0)
                    .sum::<f32>()
                    / zs.len() as f32
            })
            .collect();
        width(&profile)
    };
    let truth = |angle: f32| {
        let spread = (0.5 * angle).to_radians().tan();
        let e1 = Vec3::Z;
        let e2 = toward.cross(e1).normalize();
        let n = 48;
        let profile: Vec<f32> = xs
            .iter()
            .map(|&x| {
                let (mut seen, mut all) = (0u32, 0u32);
                for i in 0..n {
                    for j in 0..n {
                        let a = (i as f32 + 0.5) / n as f32 * 2.0 - 1.0;
                        let b = (j as f32 + 0.5) / n as f32 * 2.0 - 1.0;
                        if a * a + b * b > 1.0 {
                            continue;
                        }
                        all += 1;
                        let d = (toward + (e1 * a + e2 * b) * spread).normalize();
                        let hit = Vec3::new(x, 0.0, 0.0) + d * (h / d.y);
                        if hit.x.abs() > half || hit.z.abs() > half {
                            seen += 1;
                        }
                    }
                }
                seen as f32 / all as f32
            })
            .collect();
        width(&profile)
    };
    let hard = measured(0.0);
    assert!(hard < 0.02, "a light of no size: a {hard} wide edge");
    let mut widths = Vec::new();
    for angle in [20.0f32, 40.0] {
        let (w, t) = (measured(angle), truth(angle));
        eprintln!("light angle {angle}°: penumbra {w:.4} wide, the disc's {t:.4}");
        // Percentage-closer soft shadows filter with a box as wide as the disc's penumbra: its
        // ramp is linear, 10-90 % over 0.8 of the band, where the disc's is 0.69 (1.16×); the
        // dithered grid widens the box by one tap spacing, and the blocker search averages in
        // the plate's nearer parts (it is tilted to the light), which widens it more (measured
        // 1.42× and 1.40× at 20° and 40°).
        assert!(
            (0.8..1.6).contains(&(w / t)),
            "light angle {angle}°: penumbra {w} wide, the disc's {t}"
        );
        widths.push((w, t));
    }
    let (ratio, truth_ratio) = (widths[1].0 / widths[0].0, widths[1].1 / widths[0].1);
    assert!(
        (ratio / truth_ratio - 1.0).abs() < 0.25,
        "twice the angle: {ratio}× as wide, the disc {truth_ratio}×"
    );
}

#[test]
fn ambient_occlusion_matches_the_cpu_reference() {
    // White albedo, a white ambient and no lights: the lit colour is the ambient occlusion
    // itself, which the float target keeps; against relief_core::trace::ambient_occlusion in
    // f64 at the reference hits.
    let g = gpu();
    for (name, mut m) in scenes().into_iter().filter(|(n, _)| *n != "dunes") {
        m.albedo = image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 255, 255, 255]));
        for view in [30.0f32, 70.0] {
            let mut s = scene(&m, Technique::Exact, view);
            s.lights.clear();
            s.shading.ambient = Vec3::ONE;
            s.shading.ao_radius = 0.05;
            let ao = s.draw(g, |scene| {
                render_floats(g, scene, DebugView::None, SIZE, SIZE).unwrap()
            });
            let reference = s.draw(g, |scene| reference_hits(scene, &m.height, SIZE, SIZE));
            let mut errors = Vec::new();
            let mut occluded = 0;
            for (p, r) in ao.pixels.iter().zip(reference_points(&reference)) {
                let (Some(p), Some(uv)) = (p, r) else {
                    continue;
                };
                let size = glam::DVec2::new(m.height.width as f64, m.height.height as f64);
                let depth = 1.0 - relief_core::trace::bilinear(&m.height, uv * size - 0.5);
                let want =
                    relief_core::trace::ambient_occlusion(&m.height, uv, depth, SCALE as f64, 0.05);
                errors.push((p[0] as f64 - want).abs());
                occluded += (want < 0.9) as usize;
            }
            errors.sort_by(f64::total_cmp);
            let n = errors.len();
            let mean = errors.iter().sum::<f64>() / n as f64;
            let p99 = errors[n * 99 / 100];
            let what = format!(
                "{name} {view}°: {n} pixels, {occluded} occluded, error mean {mean}, p99 {p99}"
            );
            assert!(n > 3000 && occluded > n / 50, "{what}");
            // Measured: mean 2e-6 to 2e-5, p99 2e-5 to 2e-4 (f32 against f64); 28-95 % of the
            // pixels below 0.9.
            assert!(mean < 1e-4 && p99 < 1e-3, "{what}");
        }
    }
    // Off, the ambient is the albedo's: exactly 1.
    let (_, mut m) = scenes().remove(0);
    m.albedo = image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 255, 255, 255]));
    let mut s = scene(&m, Technique::Exact, 60.0);
    s.lights.clear();
    s.shading.ambient = Vec3::ONE;
    let plain = s.draw(g, |scene| {
        render_floats(g, scene, DebugView::None, SIZE, SIZE).unwrap()
    });
    assert!(plain
        .pixels
        .iter()
        .flatten()
        .all(|p| (p[0] - 1.0).abs() < 1e-3));
}

#[test]
fn baked_ambient_occlusion_is_the_reference_filtered_between_texel_centres() {
    // As the exact test above, with the occlusion baked (Shading::ao_baked): at every texel
    // centre the bake is the same walk as the per-pixel one, so at the reference hits the
    // render is the CPU reference map's bilinear interpolation, up to R16Float's rounding and
    // the mip filtering of pixels wider than a texel; against the exact value per point it
    // differs where the occlusion changes within a texel (at the foot of a wall).
    // 64² maps, so that at these views a pixel is no wider than a texel and the render samples
    // the bake's level 0 (where it is wider, trilinear filtering averages texels the bilinear
    // reference does not).
    let g = gpu();
    let m = |name, h| procedural::material_from_height(name, h, SCALE);
    let small = [
        ("bricks", Material::bricks(64)),
        ("steps", m("steps", procedural::steps(64))),
        ("noise", m("noise", procedural::noise(64))),
    ];
    for (name, mut m) in small {
        m.albedo = image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 255, 255, 255]));
        let map = HeightMap {
            width: m.height.width,
            height: m.height.height,
            data: relief_core::trace::ambient_occlusion_map(&m.height, SCALE as f64, 0.05, 8),
        };
        for view in [20.0f32, 45.0] {
            let mut s = scene(&m, Technique::Exact, view);
            s.lights.clear();
            s.shading.ambient = Vec3::ONE;
            s.shading.ao_radius = 0.05;
            s.shading.ao_baked = true;
            let ao = s.draw(g, |scene| {
                render_floats(g, scene, DebugView::None, SIZE, SIZE).unwrap()
            });
            let reference = s.draw(g, |scene| reference_hits(scene, &m.height, SIZE, SIZE));
            let (mut to_map, mut to_point) = (Vec::new(), Vec::new());
            for (p, r) in ao.pixels.iter().zip(reference_points(&reference)) {
                let (Some(p), Some(uv)) = (p, r) else {
                    continue;
                };
                let size = glam::DVec2::new(m.height.width as f64, m.height.height as f64);
                let depth = 1.0 - relief_core::trace::bilinear(&m.height, uv * size - 0.5);
                let exact =
                    relief_core::trace::ambient_occlusion(&m.height, uv, depth, SCALE as f64, 0.05);
                let filtered = relief_core::trace::bilinear(&map, uv * size - 0.5);
                to_map.push((p[0] as f64 - filtered).abs());
                to_point.push((p[0] as f64 - exact).abs());
            }
            let stats = |e: &mut Vec<f64>| {
                e.sort_by(f64::total_cmp);
                (
                    e.iter().sum::<f64>() / e.len() as f64,
                    e[e.len() * 99 / 100],
                )
            };
            let n = to_map.len();
            let (map_mean, map_p99) = stats(&mut to_map);
            let (point_mean, point_p99) = stats(&mut to_point);
            let what = format!(
                "{name} {view}°: {n} pixels; against the map's interpolation mean {map_mean} \
                 p99 {map_p99}, against each point's exact value mean {point_mean} p99 {point_p99}"
            );
            eprintln!("{what}");
            assert!(n > 3000, "{what}");
            // Against the map, measured: mean 3e-4 to 6e-4, p99 5e-4 (R16Float's step at 1 is
            // 2^-11) facing it, 0.01 at 45° (the far pixels, wider than a texel along the view,
            // sample the next mip level).
            assert!(map_mean < 1e-3 && map_p99 < 2e-2, "{what}");
            // Against each point's own value the bake is a texel coarse: with the radius only
            // three texels at 64², the occlusion changes within a texel (measured: mean 0.06 to
            // 0.10, p99 0.35); at 1024² the render barely moves (the CLI's test).
            assert!(point_mean < 0.15, "{what}");
        }
    }
}

#[test]
fn a_paced_bake_shows_a_draft_until_its_bands_make_the_whole_bake() {
    // Renderer::set_ao_bake_pacing (the viewer's): a bake too large for the draft's work is
    // shown as a coarser draft while its bands are drawn, one per frame, and once the last is
    // drawn the picture is exactly the one an unpaced renderer draws with the bake made whole.
    let g = gpu();
    let (_, mut m) = scenes().remove(0);
    m.albedo = image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 255, 255, 255]));
    let mut s = scene(&m, Technique::Exact, 30.0);
    s.lights.clear();
    s.shading.ambient = Vec3::ONE;
    s.shading.ao_radius = 0.05;
    s.shading.ao_baked = true;
    let red = |px: Vec<f32>| px.chunks_exact(4).map(|p| p[0]).collect::<Vec<f32>>();
    let (full, draft, frames, last) = s.draw(g, |scene| {
        let mut whole = relief_render::Offscreen::linear(g, SIZE, SIZE, 1).unwrap();
        let full = red(whole.render_linear(g, scene).unwrap());
        let report = whole.renderer.take_bake_report();
        assert!(!report.drew_draft, "an unpaced bake drew a draft");
        let near = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-6;
        assert!(near(report.work, 256.0 * 256.0 * 12.8), "{report:?}");
        // 256² texels × 12.8 texels of radius: 0.84M texel steps; the draft's 1e5 allows 64².
        let mut paced = relief_render::Offscreen::linear(g, SIZE, SIZE, 1).unwrap();
        let pacing = |band| Some(relief_render::BakePacing { draft: 1e5, band });
        paced.renderer.set_ao_bake_pacing(pacing(0.0));
        let draft = red(paced.render_linear(g, scene).unwrap());
        let report = paced.renderer.take_bake_report();
        assert!(report.drew_draft);
        assert!(
            near(report.work, 64.0 * 64.0 * 12.8),
            "not the draft alone: {report:?}"
        );
        // No bands (a slider moving): the draft again, and no progress.
        assert_eq!(red(paced.render_linear(g, scene).unwrap()), draft);
        let report = paced.renderer.take_bake_report();
        assert!(report.drew_draft && report.work == 0.0, "{report:?}");
        // Bands of 61 rows (2e5 / (256 × 12.8)): five frames, the draft until the last.
        paced.renderer.set_ao_bake_pacing(pacing(2e5));
        let mut frames = 0;
        loop {
            let px = red(paced.render_linear(g, scene).unwrap());
            frames += 1;
            if !paced.renderer.take_bake_report().drew_draft || frames > 100 {
                break (full, draft, frames, px);
            }
            assert_eq!(px, draft, "frame {frames} is not the draft");
        }
    });
    assert_eq!(frames, 5, "bands of 61 rows of 256");
    assert!(last == full, "the banded bake differs from the whole one");
    // The draft: the same occlusion, a texel of it four of the full bake's.
    let (mut darkening, mut moved, mut n, mut changed) = (0.0f64, 0.0f64, 0usize, 0usize);
    for (f, d) in full.iter().zip(&draft) {
        if *f < 1.0 - 1e-3 || *d < 1.0 - 1e-3 {
            n += 1;
            darkening += 1.0 - *f as f64;
            moved += (f - d).abs() as f64;
            changed += ((f - d).abs() > 0.01) as usize;
        }
    }
    let what = format!(
        "{n} occluded pixels, {changed} changed by 0.01; mean darkening {}, mean change {}",
        darkening / n as f64,
        moved / n as f64
    );
    eprintln!("{what}");
    assert!(
        n > 1000 && changed > n / 100,
        "the draft is not coarser: {what}"
    );
    assert!(
        moved < 0.3 * darkening,
        "the draft is not the same occlusion: {what}"
    );
}

#[test]
fn the_ambient_occlusion_bake_is_the_reference_at_every_texel() {
    // Renderer::bake_ambient_occlusion (what --ao-mode baked samples, in f32) against
    // relief_core::trace::ambient_occlusion_map (f64), texel by texel, on 256² maps.
    let g = gpu();
    let mut renderer = relief_render::Renderer::new(g, relief_render::OFFSCREEN_FORMAT, 1);
    for (name, m) in scenes() {
        let material = relief_render::GpuMaterial::new(g, &m).unwrap();
        let baked = renderer
            .bake_ambient_occlusion(g, &material, SCALE, 0.05)
            .unwrap();
        let reference = relief_core::trace::ambient_occlusion_map(&m.height, SCALE as f64, 0.05, 8);
        assert_eq!(baked.len(), reference.len(), "{name}");
        let mut errors: Vec<f64> = baked
            .iter()
            .zip(&reference)
            .map(|(a, b)| (*a as f64 - *b as f64).abs())
            .collect();
        errors.sort_by(f64::total_cmp);
        let n = errors.len();
        let mean = errors.iter().sum::<f64>() / n as f64;
        let (p99, worst) = (errors[n * 99 / 100], errors[n - 1]);
        let occluded = reference.iter().filter(|&&v| v < 0.9).count();
        let what = format!("{name}: mean {mean}, p99 {p99}, worst {worst}, {occluded} occluded");
        assert!(occluded > n / 50 || name == "dunes", "{what}");
        // Measured: mean 1e-6 to 4e-6, p99 2e-5 to 4e-5, worst 4e-4 (f32 against f64).
        assert!(mean < 2e-5 && p99 < 2e-4 && worst < 2e-3, "{what}");
    }
}

#[test]
fn an_occlusion_map_multiplies_the_ambient_term() {
    // White albedo, white ambient, no lights: the float target holds the occlusion map's
    // value, for normal mapping and through the exact tracer, and 1 without a map.
    let g = gpu();
    let (_, mut m) = scenes().remove(0);
    m.albedo = image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 255, 255, 255]));
    m.occlusion = Some(HeightMap::constant(4, 4, 0.25));
    for t in [Technique::Normal, Technique::Exact] {
        let mut s = scene(&m, t, 45.0);
        s.lights.clear();
        s.shading.ambient = Vec3::ONE;
        let img = s.draw(g, |scene| {
            render_floats(g, scene, DebugView::None, SIZE, SIZE).unwrap()
        });
        let px: Vec<_> = img.pixels.iter().flatten().collect();
        assert!(px.len() > 3000, "{t}");
        assert!(
            px.iter().all(|p| (p[0] - 0.25).abs() < 1e-3),
            "{t}: not the map's 0.25"
        );
    }
}
