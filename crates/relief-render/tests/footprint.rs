//! `exact` at the pixel's footprint (relief_core::field): the fields it picks, their accuracy
//! against the CPU reference of the same fields, and the bias.

mod common;

use common::{gpu, TestScene};
use relief_core::{field, procedural, Material, Mesh};
use relief_render::accuracy::{
    angled_camera, compare_in, footprint_reference, level_texels, render_hits, ReferenceRays,
};
use relief_render::Technique;

const SIZE: u32 = 128;
const SCALE: f32 = 0.1;

fn scene(material: &Material, angle: f32, bias: f32) -> TestScene {
    let mut s = TestScene::new(Mesh::quad(), material.clone());
    s.camera = angled_camera(angle, 1.6, 50.0);
    s.shading.technique = Technique::Exact;
    s.shading.height_scale = SCALE;
    s.shading.lod_bias = bias;
    s.size = (SIZE, SIZE);
    s
}

#[test]
fn exact_is_exact_for_the_fields_of_its_footprint() {
    // A 1024² map in a 128² view: several texels per pixel, so `exact` traces coarser fields;
    // against the CPU reference of the same fields (the levels read back), each pixel within
    // half a texel of its level at the 99th percentile. Some pixels blend two levels.
    let g = gpu();
    for (name, m) in [
        (
            "noise",
            procedural::material_from_height("noise", procedural::noise(1024), SCALE),
        ),
        ("bricks", Material::bricks(1024)),
    ] {
        for angle in [30.0, 60.0, 80.0] {
            let s = scene(&m, angle, 0.0);
            let (hits, (reference, lods)) = s.draw(g, |scene| {
                (
                    render_hits(g, scene, SIZE, SIZE).unwrap(),
                    footprint_reference(g, scene, &m.height, (SIZE, SIZE), ReferenceRays::Quad)
                        .unwrap(),
                )
            });
            let fields = field::exact_fields(&m.height).len();
            let (st, _) = compare_in(
                &hits,
                &reference,
                (1024, 1024),
                &level_texels(&lods, fields),
            );
            let levels: Vec<(usize, f32)> = lods
                .iter()
                .flatten()
                .map(|&l| field::level_weight(l, fields))
                .collect();
            let mean_level =
                levels.iter().map(|l| l.0 as f64).sum::<f64>() / levels.len().max(1) as f64;
            let blended = levels.iter().filter(|l| l.1 > 0.0 && l.1 < 1.0).count();
            assert!(
                st.pixels > 3000 && mean_level >= 2.0 && blended > 100,
                "{name} {angle}°: {} pixels, mean level {mean_level}, {blended} blended",
                st.pixels
            );
            assert!(
                st.p99 <= 0.5 && st.mean <= 0.05,
                "{name} {angle}°: error against its fields mean {} p99 {} texels of its level",
                st.mean,
                st.p99
            );
        }
    }
}

#[test]
fn the_bias_moves_the_level_and_the_cost() {
    // --lod-bias adds to the level: a full level of bias raises every pixel's level by one
    // (up to the clamp), and a coarser field costs fewer reads.
    let g = gpu();
    let m = Material::bricks(1024);
    let run = |bias: f32| {
        let s = scene(&m, 60.0, bias);
        s.draw(g, |scene| {
            let lods = relief_render::accuracy::render_levels(g, scene, (SIZE, SIZE)).unwrap();
            let hits = render_hits(g, scene, SIZE, SIZE).unwrap();
            let reads: f64 = hits.pixels.iter().flatten().map(|p| p[3] as f64).sum();
            (lods, reads)
        })
    };
    let (l0, r0) = run(0.0);
    let (l1, r1) = run(1.0);
    let (lf, rf) = run(common::FULL_RESOLUTION);
    for ((a, b), f) in l0.iter().zip(&l1).zip(&lf) {
        if let (Some(a), Some(b), Some(f)) = (a, b, f) {
            assert!((b - a - 1.0).abs() < 1e-4, "{a} → {b}");
            assert!(*f < 0.0, "{f}");
        }
    }
    assert!(
        r1 < r0 && r0 < rf,
        "reads: bias 1 {r1}, 0 {r0}, level 0 {rf}"
    );
}

#[test]
fn deferred_fields_are_built_only_when_a_technique_reads_them() {
    // A material loaded with GpuMaterial::deferred holds no exact fields (a 1×1 placeholder,
    // 8 bytes, instead of 18 bytes per height texel) while it is drawn with normal mapping or
    // POM; the first `exact` draw builds them, and it draws what an eagerly loaded one does.
    let g = gpu();
    let m = Material::bricks(256);
    let mut s = scene(&m, 60.0, 0.0);
    s.deferred = true;
    let atlas = relief_core::field::atlas_layout(256, 256).0;
    let atlas_bytes = atlas.0 as u64 * atlas.1 as u64 * 8;
    let full = relief_render::resources::material_bytes(&m);
    s.draw(g, |scene| {
        let mut target = relief_render::Offscreen::new(g, SIZE, SIZE, 1).unwrap();
        let material = scene.objects[0].material;
        assert!(material.exact_fields().is_none());
        assert_eq!(material.bytes(), full - atlas_bytes + 8);
        for technique in [Technique::Normal, Technique::Pom] {
            let mut sc = *scene;
            sc.shading.technique = technique;
            assert!(!sc.shading.reads_exact_fields());
            target.render(g, &sc).unwrap();
            assert!(
                material.exact_fields().is_none(),
                "{technique} built the fields"
            );
        }
        assert!(scene.shading.reads_exact_fields());
        target.render(g, scene).unwrap();
        assert!(material.exact_fields().is_some());
        assert_eq!(material.bytes(), full);
    });
    let deferred = s.render_on(g);
    s.deferred = false;
    let eager = s.render_on(g);
    assert!(
        deferred.rgba == eager.rgba,
        "the deferred fields draw another picture"
    );
}

/// How much larger the depth's jump between neighbouring pixels is where the footprint crosses
/// an integer level than beside it: the mean |Δdepth| over horizontal and vertical pixel pairs
/// whose levels floor differently, over the mean for the pairs within a quarter level of that
/// integer that do not cross it. About 1 where the trace is continuous across levels; a step
/// (two fields' hits meeting at the boundary) adds the fields' difference to every crossing pair.
fn step_ratio(depth: &[Option<f64>], lods: &[Option<f32>], width: usize) -> (f64, usize) {
    let (mut across, mut n_across, mut beside, mut n_beside) = (0.0, 0usize, 0.0, 0usize);
    for i in 0..depth.len() {
        for j in [i + 1, i + width] {
            if j >= depth.len() || (j == i + 1 && j % width == 0) {
                continue;
            }
            let (Some(a), Some(b), Some(la), Some(lb)) = (depth[i], depth[j], lods[i], lods[j])
            else {
                continue;
            };
            if la < 0.0 || lb < 0.0 {
                continue;
            }
            let jump = (a - b).abs();
            if la.floor() != lb.floor() {
                across += jump;
                n_across += 1;
            } else {
                let near = la.round();
                if near >= 1.0 && (la - near).abs() < 0.25 && (lb - near).abs() < 0.25 {
                    beside += jump;
                    n_beside += 1;
                }
            }
        }
    }
    (
        (across / n_across.max(1) as f64) / (beside / n_beside.max(1) as f64).max(1e-12),
        n_across,
    )
}

#[test]
fn a_ramp_of_footprints_has_no_step_in_depth() {
    // A grazing view of a noise map: the footprint's level rises smoothly from the near edge
    // to the far one, crossing several integers. Where it crosses one, `exact`'s depth (what
    // the `depth` view shows) jumps between neighbouring pixels no more than it does beside
    // the crossing: the blend leaves no seam. The control: the CPU reference traced with each
    // pixel's level floored (no blend) shows the step the metric is there to catch.
    let g = gpu();
    let m = procedural::material_from_height("noise", procedural::noise(512), SCALE);
    let size = 192u32;
    let mut s = scene(&m, 75.0, 0.0);
    s.size = (size, size);
    let (hits, rays, lods) = s.draw(g, |scene| {
        (
            render_hits(g, scene, size, size).unwrap(),
            relief_render::accuracy::shader_rays(g, scene, (size, size)).unwrap(),
            relief_render::accuracy::render_levels(g, scene, (size, size)).unwrap(),
        )
    });
    let fields = field::exact_fields(&m.height);
    let floored: Vec<Option<f32>> = lods
        .iter()
        .map(|l| l.map(|l| if l > 0.0 { l.floor() } else { l }))
        .collect();
    let depths = |hits: &[Option<relief_core::trace::Hit>]| -> Vec<Option<f64>> {
        hits.iter().map(|h| h.map(|h| h.depth)).collect()
    };
    let stepped = depths(&relief_core::trace::rays_reference_lod(
        &fields, &rays, &floored,
    ));
    let blended = depths(&relief_core::trace::rays_reference_lod(
        &fields, &rays, &lods,
    ));
    let gpu_depth: Vec<Option<f64>> = hits.pixels.iter().map(|p| p.map(|p| p[2] as f64)).collect();
    let w = size as usize;
    let (gpu_ratio, crossings) = step_ratio(&gpu_depth, &lods, w);
    let (blended_ratio, _) = step_ratio(&blended, &lods, w);
    let (stepped_ratio, _) = step_ratio(&stepped, &lods, w);
    let top = lods.iter().flatten().fold(0.0f32, |a, &b| a.max(b));
    eprintln!(
        "crossings {crossings}, top level {top}: gpu {gpu_ratio:.3}, reference {blended_ratio:.3}, unblended {stepped_ratio:.3}"
    );
    assert!(
        crossings > 300 && top >= 3.0,
        "{crossings} crossings up to level {top}"
    );
    assert!(
        stepped_ratio > 1.5,
        "the control shows no step: {stepped_ratio}"
    );
    assert!(
        gpu_ratio < 1.2 && blended_ratio < 1.2,
        "a step where the level changes: {gpu_ratio} (the reference's {blended_ratio}, unblended {stepped_ratio})"
    );
}
