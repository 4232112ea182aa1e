//! The viewer's tests that need no window: the model's loading, drops, reloads and edits.

use super::*;
use crate::args::{BuiltinSpec, MeshSpec, SceneArgs};
use glam::{Mat4, Vec2, Vec3};
use relief_core::{Material, Mesh, NormalY, TangentMethod};
use relief_render::accuracy::ReferenceRays;
use relief_render::{Camera, Gpu, GpuMaterial, GpuMesh, Object, Scene, Shading, Technique};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// Writes a normal map as an 8-bit RGB PNG (Y up), as a tool would.
fn save_rgb_normals(path: &Path, n: &relief_core::NormalMap) {
    let rgb = n
        .encode_rgba8(NormalY::Up)
        .chunks(4)
        .flat_map(|c| [c[0], c[1], c[2]])
        .collect();
    image::RgbImage::from_raw(n.width, n.height, rgb)
        .unwrap()
        .save(path)
        .unwrap();
}

fn model() -> Model {
    Model::new(&crate::args::default_scene_args()).unwrap()
}

#[test]
fn the_resolution_halves_only_while_a_slow_view_moves() {
    for (adaptive, moving, slow, want) in [
        (true, true, true, 0.4),
        (true, true, false, 0.8),
        (true, false, true, 0.8),
        (false, true, true, 0.8),
    ] {
        assert_eq!(frame_scale(0.8, adaptive, moving, slow), want);
    }
    // Never below the smallest scale, and the drawn size rounds, at least 1×1.
    assert_eq!(frame_scale(0.3, true, true, true), MIN_RENDER_SCALE);
    assert_eq!(scaled_size(972, 720, 0.25), (243, 180));
    assert_eq!(scaled_size(972, 720, 1.0), (972, 720));
    assert_eq!(scaled_size(1, 1, 0.25), (1, 1));
}

#[test]
fn bake_bands_are_sized_to_fill_the_target_frame_time() {
    let mut p = BakePacer::default();
    // While settling: drafts, no bands.
    assert_eq!(p.pacing(true).band, 0.0);
    assert_eq!(p.pacing(false).band, p.band);
    assert_eq!(p.pacing(true).draft, DRAFT_BAKE_WORK);
    // A frame without bakes is the plain time (no timestamps).
    p.frame_done(40.0, 0.0, None);
    assert_eq!(p.plain_ms, 40.0);
    // 1e6 of work took 30 ms over the plain 40: the target's 60 ms over it is 2e6.
    p.band = 1e6;
    p.frame_done(70.0, 1e6, None);
    assert!((p.band - 2e6).abs() < 1.0, "{p:?}");
    // Far too slow: at most halved per frame, and never below 1e4.
    p.frame_done(1000.0, 2e6, None);
    assert!((p.band - 1e6).abs() < 1.0, "{p:?}");
    for _ in 0..40 {
        p.frame_done(1000.0, p.band, None);
    }
    assert_eq!(p.band, 1e4);
    // Far too quick: at most doubled.
    p.frame_done(41.0, 1e4, None);
    assert_eq!(p.band, 2e4);
    // GPU timestamps give the plain time while baking; a slow scene doubles the target.
    p.band = 1e6;
    p.frame_done(300.0, 1e6, Some(200.0));
    assert_eq!(p.plain_ms, 200.0);
    assert!((p.band - 2e6).abs() < 1.0, "{p:?}");
}

#[test]
fn the_panel_swaps_built_in_materials_and_brings_one_back_over_dropped_maps() {
    use relief_core::procedural::Builtin;
    let dir = std::env::temp_dir().join(format!("relief-view-builtin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut m = model();
    assert!(m.builtin_in_use());
    assert_eq!(m.material.name, "bricks");
    m.use_builtin(BuiltinSpec(Builtin::Noise, 64)).unwrap();
    assert_eq!(m.material.name, "noise");
    assert_eq!(m.material.height.width, 64);
    assert!(m.material_dirty);
    // Its normals are derived for the height scale in use.
    assert_eq!(
        m.material.normal,
        m.material
            .height
            .normals_at(m.a.height_scale, relief_core::height::Border::Wrap)
    );
    // A dropped map takes over; choosing a built-in again drops it.
    let albedo = dir.join("moss_albedo.png");
    image::RgbImage::from_pixel(8, 8, image::Rgb([40, 160, 60]))
        .save(&albedo)
        .unwrap();
    m.load_dropped(&albedo, None).unwrap();
    assert!(!m.builtin_in_use());
    assert_eq!(m.material.albedo.dimensions(), (8, 8));
    m.use_builtin(BuiltinSpec(Builtin::Noise, 64)).unwrap();
    assert!(m.builtin_in_use());
    assert_eq!(m.material.albedo.dimensions(), (64, 64));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn derived_normals_follow_the_height_scale_and_a_normal_maps_own_do_not() {
    use relief_core::procedural::Builtin;
    let derived = |m: &Model, scale| {
        m.material
            .height
            .normals_at(scale, relief_core::Border::Wrap)
    };
    let mut m = model();
    m.use_builtin(BuiltinSpec(Builtin::Dunes, 64)).unwrap();
    m.material_dirty = false;
    m.follow_height_scale();
    assert!(!m.material_dirty, "nothing changed, nothing to upload");
    m.a.height_scale = 0.12;
    m.follow_height_scale();
    assert!(m.material_dirty);
    assert_eq!(m.material.normal, derived(&m, 0.12));
    assert_ne!(m.material.normal, derived(&m, 0.05));
    // A normal map from a file is the file's at any scale.
    let dir = std::env::temp_dir().join(format!("relief-view-follow-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let normal = dir.join("wall_normal.png");
    save_rgb_normals(&normal, &derived(&m, 0.3));
    m.load_dropped(&normal, None).unwrap();
    let own = m.material.normal.clone();
    m.material_dirty = false;
    m.a.height_scale = 0.02;
    m.follow_height_scale();
    assert!(!m.material_dirty);
    assert_eq!(m.material.normal, own);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The number after `what` in an accuracy line.
fn figure(line: &str, what: &str) -> f64 {
    let rest = &line[line.find(what).unwrap_or_else(|| panic!("{line}")) + what.len()..];
    rest.split([' ', ',']).next().unwrap().parse().unwrap()
}

#[test]
fn the_panel_measures_each_sides_hit_error_against_the_cpu_reference() {
    use relief_core::procedural::Builtin;
    let mut m = model();
    m.use_builtin(BuiltinSpec(Builtin::Steps, 128)).unwrap();
    assert_eq!(m.accuracy_unavailable(), None);
    m.a.height_scale = 0.1;
    m.b = Shading {
        technique: Technique::Pom,
        ..m.a
    };
    let gpu = Gpu::new(relief_render::Backend::Vulkan).unwrap_or_else(|e| {
        panic!(
            "this test needs a Vulkan adapter (Mesa's lavapipe will do; ./test installs it): {e}"
        )
    });
    let mesh = GpuMesh::new(&gpu, &m.mesh, "quad").unwrap();
    let material = GpuMaterial::new(&gpu, &m.material).unwrap();
    let objects = [Object {
        mesh: &mesh,
        material: &material,
        model: Mat4::IDENTITY,
        casts_shadow: false,
        tiles: true,
    }];
    let scene = Scene {
        objects: &objects,
        camera: m.orbit.camera(),
        lights: &m.lights,
        environment: None,
        shading: m.a,
        clear: [0.0; 4],
        scissor: None,
        viewport: None,
    };
    let size = accuracy_size(972, 720);
    assert_eq!(size, (365, 270));
    let accuracy = measure_accuracy(
        &gpu,
        &scene,
        &[("A ", m.a), ("B ", m.b)],
        &m.material.height,
        size,
        ReferenceRays::Quad,
    )
    .unwrap();
    let lines = &accuracy.lines;
    // A heatmap per side, the view's size with the legend below it.
    assert_eq!(accuracy.heatmaps.len(), 2);
    for h in &accuracy.heatmaps {
        assert_eq!(h.width(), size.0);
        assert!(h.height() > size.1);
    }
    // POM's is hotter: mean red minus blue over the view.
    let warmth = |img: &image::RgbaImage| {
        let view = image::imageops::crop_imm(img, 0, 0, size.0, size.1).to_image();
        view.pixels()
            .map(|p| p.0[0] as f64 - p.0[2] as f64)
            .sum::<f64>()
    };
    assert!(warmth(&accuracy.heatmaps[1]) > warmth(&accuracy.heatmaps[0]));
    assert!(
        lines[0].starts_with("A exact:") && lines[1].starts_with("B pom:"),
        "{lines:?}"
    );
    // exact is the reference's hit within its bound; POM cuts the steps' corners.
    let (exact, pom) = (figure(&lines[0], "p99 "), figure(&lines[1], "p99 "));
    assert!(exact <= 0.5, "{lines:?}");
    assert!(pom > 2.0 * exact.max(0.5), "{lines:?}");
    assert!(figure(&lines[0], "over one; ") > 0.0);
    assert!(lines[2].contains("365×270"));
    // A and B tiled differently: each is measured against a reference of its own tiling.
    let tiled = Shading {
        uv_scale: glam::Vec2::splat(2.0),
        ..m.a
    };
    let small = (size.0 / 2, size.1 / 2);
    let both = measure_accuracy(
        &gpu,
        &scene,
        &[("A ", m.a), ("B ", tiled)],
        &m.material.height,
        small,
        ReferenceRays::Quad,
    )
    .unwrap()
    .lines;
    let (a, b) = (figure(&both[0], "p99 "), figure(&both[1], "p99 "));
    assert!(a <= 0.5 && b <= 0.5, "{both:?}");
    // The shader's own rays, read back, give the quad's reference: the same figures.
    let shader = measure_accuracy(
        &gpu,
        &scene,
        &[("A ", m.a), ("B ", m.b)],
        &m.material.height,
        size,
        ReferenceRays::Shader,
    )
    .unwrap()
    .lines;
    let (exact_s, pom_s) = (figure(&shader[0], "p99 "), figure(&shader[1], "p99 "));
    assert!(exact_s <= 0.5, "{shader:?}");
    assert!(
        (pom_s - pom).abs() <= 0.05 * pom + 0.1,
        "{shader:?} against {lines:?}"
    );
    // Nor where the float target cannot be rendered (GL), nor under several materials;
    // other meshes are measured along the shader's rays.
    m.hits_renderable = false;
    assert!(m.accuracy_unavailable().unwrap().contains("RGBA32F"));
    m.hits_renderable = true;
    m.mesh_spec = MeshSpec::Torus;
    assert_eq!(m.accuracy_unavailable(), None);
    assert_eq!(m.reference_rays(), ReferenceRays::Shader);
    m.extra.push((Mesh::quad(), m.material.clone()));
    assert!(m
        .accuracy_unavailable()
        .unwrap()
        .contains("several materials"));
}

#[test]
fn the_turntable_turns_the_camera_as_render_turntable_does() {
    let mut m = model();
    let before = m.orbit;
    m.animate(1.0);
    assert_eq!(m.orbit, before, "still unless asked");
    m.spin = true;
    m.animate(0.5);
    let turned = (m.orbit.yaw - before.yaw).rem_euclid(std::f32::consts::TAU);
    assert!((turned - 0.5 * SPIN_RATE).abs() < 1e-5);
    assert_eq!(
        (m.orbit.pitch, m.orbit.distance, m.orbit.target),
        (before.pitch, before.distance, before.target)
    );
    // The same way round as --turntable's frames (right-handed about +Y): a quarter turn
    // of yaw is frame 1 of a four-frame turn.
    let turntable = crate::args::Turntable {
        frames: 4,
        swing: None,
    };
    let want = turntable.camera(before.camera(), 1).eye;
    let quarter = Orbit {
        yaw: before.yaw + std::f32::consts::FRAC_PI_2,
        ..before
    }
    .eye();
    assert!((quarter - want).length() < 1e-4, "{quarter} against {want}");
}

#[test]
fn roles_are_guessed_from_names() {
    // Meshes by extension; images as relief_core::material::guess_map_role says (tested
    // there in full).
    let g = |n: &str| guess_role(Path::new(n));
    assert_eq!(g("model.OBJ"), Some(Role::Mesh));
    assert_eq!(g("scene.glb"), Some(Role::Mesh));
    assert_eq!(g("scene.gltf"), Some(Role::Mesh));
    // Environments: Radiance files, and images named as one that no map role claims.
    assert_eq!(g("venice_sunset_2k.HDR"), Some(Role::Environment));
    assert_eq!(g("studio_hdri.exr"), Some(Role::Environment));
    assert_eq!(g("sky-4k.png"), Some(Role::Environment));
    assert_ne!(g("denver_albedo.png"), Some(Role::Environment));
    assert_eq!(g("sky_albedo.png"), Some(Role::Albedo));
    assert_eq!(g("rock_albedo.png"), Some(Role::Albedo));
    assert_eq!(g("Wall_Normal_DX.png"), Some(Role::Normal));
    assert_eq!(g("wall_disp.png"), Some(Role::Height));
    assert_eq!(g("Wall_AO.png"), Some(Role::Occlusion));
    assert_eq!(g("pipe_Roughness.png"), Some(Role::Roughness));
    assert_eq!(g("pipe_metalness.png"), Some(Role::Metallic));
    assert_eq!(g("pipe_ORM.png"), Some(Role::MetallicRoughness));
    assert_eq!(g("holiday.png"), None);
}

#[test]
fn dropped_ggx_maps_join_the_material_in_use() {
    let dir = std::env::temp_dir().join(format!("relief-view-ggx-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let orm = dir.join("pipe_orm.png");
    image::RgbImage::from_pixel(4, 4, image::Rgb([255, 51, 204]))
        .save(&orm)
        .unwrap();
    // On the built-in bricks: they stay, with roughness 0.2 and metalness 0.8.
    let mut m = model();
    let albedo = m.material.albedo.clone();
    assert_eq!(m.load_dropped(&orm, None).unwrap(), Role::MetallicRoughness);
    assert!(m.material.albedo == albedo && m.material_dirty);
    let (r, mt) = (m.material.roughness.as_ref(), m.material.metallic.as_ref());
    assert!((r.unwrap().data[0] - 0.2).abs() < 1e-6);
    assert!((mt.unwrap().data[0] - 0.8).abs() < 1e-6);
    // A separate roughness map replaces that one's roughness alone.
    let rough = dir.join("pipe_roughness.png");
    image::GrayImage::from_pixel(4, 4, image::Luma([102]))
        .save(&rough)
        .unwrap();
    assert_eq!(m.load_dropped(&rough, None).unwrap(), Role::Roughness);
    assert!((m.material.roughness.as_ref().unwrap().data[0] - 0.4).abs() < 1e-6);
    assert!((m.material.metallic.as_ref().unwrap().data[0] - 0.8).abs() < 1e-6);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_dropped_emission_map_joins_the_material_in_use() {
    let dir = std::env::temp_dir().join(format!("relief-view-glow-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let glow = dir.join("lamp_emissive.png");
    image::RgbImage::from_pixel(4, 4, image::Rgb([250, 200, 20]))
        .save(&glow)
        .unwrap();
    // On the built-in bricks: they stay, glowing with it at factor 1.
    let mut m = model();
    let albedo = m.material.albedo.clone();
    assert!(m.material.emission.is_none());
    assert_eq!(m.load_dropped(&glow, None).unwrap(), Role::Emissive);
    assert!(m.material.albedo == albedo && m.material_dirty);
    let e = m.material.emission.as_ref().expect("emission");
    assert_eq!(e.factor, [1.0; 3]);
    assert_eq!(
        e.map.as_ref().unwrap().get_pixel(0, 0).0,
        [250, 200, 20, 255]
    );
    assert_eq!(m.files.emissive.as_deref(), Some(glow.as_path()));
    // And it is watched for edits like the other maps.
    assert!(m.files.seen.iter().any(|(p, _)| p == &glow));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_dropped_occlusion_map_multiplies_the_material_in_use_and_keeps_its_maps() {
    let dir = std::env::temp_dir().join(format!("relief-view-ao-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ao = dir.join("wall_ao.png");
    image::GrayImage::from_pixel(8, 8, image::Luma([64]))
        .save(&ao)
        .unwrap();
    let quarter = |m: &Material| {
        let o = m.occlusion.as_ref().expect("an occlusion map");
        (o.width, (o.data[0] - 64.0 / 255.0).abs() < 1e-6)
    };
    // On the built-in bricks: they stay (their albedo is still the built-in's), with it.
    let mut m = model();
    let albedo = m.material.albedo.clone();
    assert!(m.material.occlusion.is_none());
    assert_eq!(m.load_dropped(&ao, None).unwrap(), Role::Occlusion);
    assert_eq!(quarter(&m.material), (8, true));
    assert!(m.material.albedo == albedo && m.material_dirty);
    assert_eq!(m.files.occlusion.as_deref(), Some(ao.as_path()));
    // On a glTF's own materials: each keeps its colour and takes the map.
    let path = write_two_material_gltf(&dir);
    assert_eq!(m.load_dropped(&path, None).unwrap(), Role::Mesh);
    assert_eq!(m.load_dropped(&ao, None).unwrap(), Role::Occlusion);
    assert!(m.material_from_mesh);
    assert!(red(&m.material) && green(&m.extra[0].1));
    assert_eq!(quarter(&m.material), (8, true));
    assert_eq!(quarter(&m.extra[0].1), (8, true));
    // A bad one keeps the scene as it was and says which file.
    let bad = dir.join("bad_ao.png");
    std::fs::write(&bad, b"not a png").unwrap();
    assert!(m.load_dropped(&bad, None).is_err());
    assert_eq!(m.files.occlusion.as_deref(), Some(ao.as_path()));
    assert!(m.message.as_deref().unwrap_or("").contains("bad_ao.png"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_dropped_depth_map_is_warned_about_and_the_checkbox_fixes_it() {
    let dir = std::env::temp_dir().join(format!("relief-view-depth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The built-in bricks' normal map beside their depth map (1 - h).
    let bricks = Material::bricks(128);
    let normal = dir.join("wall_normal.png");
    save_rgb_normals(&normal, &bricks.normal);
    let depth = dir.join("wall_depth.png");
    let levels: Vec<u16> = bricks
        .height
        .to_luma16()
        .iter()
        .map(|h| 65535 - h)
        .collect();
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(128, 128, levels)
        .unwrap()
        .save(&depth)
        .unwrap();
    let mut m = model();
    m.load_dropped(&normal, None).unwrap();
    m.load_dropped(&depth, None).unwrap();
    let msg = m.message.clone().unwrap();
    assert!(
        msg.contains("loaded") && msg.contains("wall_depth.png looks inverted"),
        "{msg}"
    );
    // What the panel's checkbox does: reload inverted; the warning goes.
    m.invert_height = true;
    m.reload_material().unwrap();
    assert_eq!(m.message, None);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_height_scale_matching_the_normal_map_is_offered() {
    let dir = std::env::temp_dir().join(format!("relief-view-scale-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Normals derived at 0.03 beside their height map, opened at the default 0.05.
    let bricks = Material::bricks(128);
    let height = dir.join("wall_height.png");
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(128, 128, bricks.height.to_luma16())
        .unwrap()
        .save(&height)
        .unwrap();
    let normal = dir.join("wall_normal.png");
    save_rgb_normals(
        &normal,
        &bricks.height.normals_at(0.03, relief_core::Border::Wrap),
    );
    let args = SceneArgs {
        normal: Some(normal),
        height: Some(height),
        ..crate::args::default_scene_args()
    };
    let mut m = Model::new(&args).unwrap();
    let k = m.matching_scale().unwrap();
    assert!((k / 0.03 - 1.0).abs() < 0.05, "{k}");
    // Without a normal map of its own (the built-in bricks), there is nothing to match.
    m = model();
    assert_eq!(m.matching_scale(), None);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_dropped_file_keeps_the_scene_and_says_why() {
    let dir = std::env::temp_dir().join(format!("relief-view-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut m = model();
    let before = (m.material.name.clone(), m.material.normal.clone());
    // Corrupt image, correctly named.
    let bad = dir.join("wall_normal.png");
    std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    assert!(m.load_dropped(&bad, None).is_err());
    let msg = m.message.clone().unwrap();
    assert!(
        msg.contains("wall_normal.png") && msg.contains("not a readable image"),
        "{msg}"
    );
    assert_eq!((m.material.name.clone(), m.material.normal.clone()), before);
    // A name that says nothing.
    assert!(m.load_dropped(&dir.join("holiday.png"), None).is_err());
    assert!(m.message.clone().unwrap().contains("role"));
    // A broken OBJ keeps the old mesh.
    let obj = dir.join("broken.obj");
    std::fs::write(&obj, "v 0 0 0\nf 1 2 3\n").unwrap();
    let mesh_before = m.mesh.clone();
    assert!(m.load_dropped(&obj, None).is_err());
    assert_eq!(m.mesh, mesh_before);
    assert_eq!(m.mesh_spec, MeshSpec::Quad);
    // A good file loads in its role, and a wrong guess can be corrected.
    let good = dir.join("wall_albedo.png");
    image::RgbImage::from_pixel(4, 4, image::Rgb([10, 200, 30]))
        .save(&good)
        .unwrap();
    assert_eq!(m.load_dropped(&good, None).unwrap(), Role::Albedo);
    assert_eq!(m.material.albedo.get_pixel(0, 0).0, [10, 200, 30, 255]);
    assert!(m.material_dirty);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two triangles side by side, each its own primitive with its own material (red, green),
/// geometry in an external .bin.
fn write_two_material_gltf(dir: &Path) -> PathBuf {
    let tri = |x: f32| [[x, 0.0, 0.0], [x + 1.0, 0.0, 0.0], [x, 0.0, -1.0]];
    let mut bin = Vec::new();
    for x in [-1.5, 0.5] {
        for p in tri(x) {
            bin.extend(p.iter().flat_map(|v| v.to_le_bytes()));
        }
    }
    for _ in 0..6 {
        bin.extend([0.0f32, 1.0, 0.0].iter().flat_map(|v| v.to_le_bytes()));
    }
    for _ in 0..2 {
        for uv in [[0.0f32, 1.0], [1.0, 1.0], [0.0, 0.0]] {
            bin.extend(uv.iter().flat_map(|v| v.to_le_bytes()));
        }
    }
    std::fs::write(dir.join("two.bin"), &bin).unwrap();
    let prim = |i: usize, m: usize| {
        format!(
            r#"{{"attributes": {{"POSITION": {}, "NORMAL": {}, "TEXCOORD_0": {}}}, "material": {m}}}"#,
            i,
            2 + i,
            4 + i
        )
    };
    let view = |i: usize, off: usize, len: usize| {
        format!(r#"{{"buffer": 0, "byteOffset": {off}, "byteLength": {len}}}"#)
            + if i < 5 { "," } else { "" }
    };
    let acc = |i: usize, ty: &str, minmax: &str| {
        format!(
            r#"{{"bufferView": {i}, "componentType": 5126, "count": 3, "type": "{ty}"{minmax}}}"#
        ) + if i < 5 { "," } else { "" }
    };
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
 "meshes": [{{"primitives": [{}, {}]}}],
 "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.9, 0.05, 0.05, 1]}}}},
           {{"pbrMetallicRoughness": {{"baseColorFactor": [0.05, 0.9, 0.05, 1]}}}}],
 "buffers": [{{"uri": "two.bin", "byteLength": {}}}],
 "bufferViews": [{} {} {} {} {} {}],
 "accessors": [{} {} {} {} {} {}]}}"#,
        prim(0, 0),
        prim(1, 1),
        bin.len(),
        view(0, 0, 36),
        view(1, 36, 36),
        view(2, 72, 36),
        view(3, 108, 36),
        view(4, 144, 24),
        view(5, 168, 24),
        acc(0, "VEC3", r#", "min": [-1.5, 0, -1], "max": [-0.5, 0, 0]"#),
        acc(1, "VEC3", r#", "min": [0.5, 0, -1], "max": [1.5, 0, 0]"#),
        acc(2, "VEC3", ""),
        acc(3, "VEC3", ""),
        acc(4, "VEC2", ""),
        acc(5, "VEC2", ""),
    );
    let path = dir.join("two.gltf");
    std::fs::write(&path, json).unwrap();
    path
}

/// The two-material glTF's colours: material 0 red, material 1 green.
fn red(m: &Material) -> bool {
    let p = m.albedo.get_pixel(0, 0).0;
    p[0] > p[1] + 100
}

fn green(m: &Material) -> bool {
    let p = m.albedo.get_pixel(0, 0).0;
    p[1] > p[0] + 100
}

#[test]
fn a_dropped_multi_material_gltf_brings_each_material() {
    let dir = std::env::temp_dir().join(format!("relief-view-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = write_two_material_gltf(&dir);
    // Dropped: the first material's triangle is the mesh, with that material; the other
    // triangle is an extra object with its own.
    let mut m = model();
    assert_eq!(m.load_dropped(&path, None).unwrap(), Role::Mesh);
    assert_eq!(m.mesh.indices.len(), 3);
    assert!(red(&m.material), "{:?}", m.material.albedo.get_pixel(0, 0));
    assert_eq!(m.extra.len(), 1);
    assert!(green(&m.extra[0].1));
    assert!(m.mesh_dirty && m.material_dirty);
    // A tangent-method change reloads both objects and keeps the materials.
    m.tangents = TangentMethod::UvGradient;
    m.reload_mesh(false).unwrap();
    assert_eq!(m.extra.len(), 1);
    assert!(red(&m.material));
    // Opened from the command line: the same split.
    let args = SceneArgs {
        mesh: MeshSpec::Gltf(path.clone()),
        ..crate::args::default_scene_args()
    };
    let m = Model::new(&args).unwrap();
    assert_eq!(m.extra.len(), 1);
    assert!(red(&m.material) && green(&m.extra[0].1));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_gltf_keeps_its_materials_through_panel_changes_and_takes_a_height_map() {
    let dir = std::env::temp_dir().join(format!("relief-view-gltf-h-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = write_two_material_gltf(&dir);
    let height = dir.join("wall_height.png");
    image::GrayImage::from_fn(16, 16, |x, _| image::Luma([(x * 16) as u8]))
        .save(&height)
        .unwrap();
    let args = SceneArgs {
        mesh: MeshSpec::Gltf(path.clone()),
        height: Some(height.clone()),
        ..crate::args::default_scene_args()
    };
    let mut m = Model::new(&args).unwrap();
    // --height with a glTF: its materials stay, each with the height map (and normals
    // derived from it, since these materials have no normal map).
    assert!(red(&m.material) && green(&m.extra[0].1));
    for mat in [&m.material, &m.extra[0].1] {
        assert_eq!(mat.height.width, 16);
        assert!(mat.normal.texels.iter().any(|n| n.x.abs() > 0.01));
    }
    let h5 = m.material.height.data[5];
    // The panel's "invert height" and "normal Y" reload from the glTF, not from bare files
    // (which would lose its embedded colours).
    m.invert_height = true;
    m.reload_material().unwrap();
    assert!(red(&m.material) && green(&m.extra[0].1));
    assert!((m.material.height.data[5] - (1.0 - h5)).abs() < 1e-6);
    m.normal_y = NormalY::Down;
    m.reload_material().unwrap();
    assert!(red(&m.material) && green(&m.extra[0].1));
    // Without --height, a height map dropped on the glTF is added the same way.
    let args = SceneArgs {
        mesh: MeshSpec::Gltf(path.clone()),
        ..crate::args::default_scene_args()
    };
    let mut m = Model::new(&args).unwrap();
    assert_eq!(m.load_dropped(&height, None).unwrap(), Role::Height);
    assert!(red(&m.material) && m.material.height.width == 16);
    assert!(green(&m.extra[0].1) && m.extra[0].1.height.width == 16);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn files_changed_on_disk_are_reloaded() {
    let dir = std::env::temp_dir().join(format!("relief-hot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("a_albedo.png");
    image::RgbImage::from_pixel(2, 2, image::Rgb([1, 2, 3]))
        .save(&p)
        .unwrap();
    let mut m = model();
    m.load_dropped(&p, None).unwrap();
    assert!(!m.changed_on_disk());
    std::thread::sleep(std::time::Duration::from_millis(20));
    image::RgbImage::from_pixel(2, 2, image::Rgb([9, 8, 7]))
        .save(&p)
        .unwrap();
    // Force a different mtime even on coarse file systems.
    let later = SystemTime::now() + std::time::Duration::from_secs(5);
    std::fs::File::options()
        .write(true)
        .open(&p)
        .unwrap()
        .set_modified(later)
        .unwrap();
    assert!(m.changed_on_disk());
    m.reload_changed();
    assert_eq!(m.material.albedo.get_pixel(0, 0).0, [9, 8, 7, 255]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn orbit_round_trips_the_camera_and_zooms() {
    let c = Camera::new(Vec3::new(0.3, 1.2, 1.7), Vec3::new(0.0, 0.0, 0.1), 45.0);
    let o = Orbit::from_camera(&c);
    assert!((o.eye() - c.eye).length() < 1e-5);
    let mut z = o;
    z.zoom(100.0);
    assert!(z.distance < o.distance);
    let mut r = o;
    r.rotate(Vec2::new(50.0, 0.0));
    assert!((r.distance - o.distance).abs() < 1e-5 && (r.eye() - o.eye()).length() > 0.1);
}

#[test]
fn a_sun_shines_from_its_marker_and_is_dragged_by_it() {
    let mut m = model();
    let before = m.lights[0].position;
    // Point -> directional -> point keeps the light where it was.
    m.set_directional(0, true);
    let sun = m.lights[0];
    assert!(sun.directional);
    let toward = (before - m.orbit.target).normalize();
    assert!(sun.position.normalize().dot(toward) > 0.9999);
    // Dragged to the screen centre: its marker lands on the view axis, and it then shines
    // from there toward the target.
    m.drag_light(Vec2::ZERO, 16.0 / 9.0);
    let l = m.lights[0];
    assert!(l.directional);
    let c = m.orbit.camera();
    let marker = m.light_marker(&l);
    let axis = (c.target - c.eye).normalize();
    assert!((marker - c.eye).normalize().dot(axis) > 0.9999, "{marker}");
    assert!(
        l.position
            .normalize()
            .dot((marker - m.orbit.target).normalize())
            > 0.9999
    );
    m.set_directional(0, false);
    assert!(!m.lights[0].directional);
    assert!((m.lights[0].position - marker).length() < 1e-4);
}

#[test]
fn a_sun_toward_the_camera_stays_in_front_of_it_when_zoomed_in() {
    let mut m = model();
    m.set_directional(0, true);
    // Zoomed in to a fifth of the scene's radius, a sun right behind the camera.
    m.orbit.distance = m.radius * 0.2;
    let c = m.orbit.camera();
    m.lights[0].position = (c.eye - c.target).normalize();
    let marker = m.light_marker(&m.lights[0]);
    let ahead = (marker - c.eye).dot((c.target - c.eye).normalize());
    assert!(ahead > 0.0, "marker {marker} is behind the eye {}", c.eye);
    // Far out, it stays at the scene's edge.
    m.orbit.distance = m.radius * 10.0;
    let marker = m.light_marker(&m.lights[0]);
    assert!(((marker - m.orbit.target).length() - m.radius * 1.5).abs() < 1e-4);
}

#[test]
fn dragging_a_light_moves_it_under_the_cursor() {
    let mut m = model();
    let y = m.lights[0].position.y;
    // The ray through the screen centre meets the light's plane on the view axis.
    m.drag_light(Vec2::ZERO, 16.0 / 9.0);
    let p = m.lights[0].position;
    assert!((p.y - y).abs() < 1e-6);
    let c = m.orbit.camera();
    let to = (p - c.eye).normalize();
    let axis = (c.target - c.eye).normalize();
    assert!(to.dot(axis) > 0.9999, "{p}");
}

#[test]
fn a_dropped_gltf_with_a_primitive_without_uvs_is_drawn_and_the_panel_says_so() {
    let dir = std::env::temp_dir().join(format!("relief-view-nouv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = write_two_material_gltf(&dir);
    let text = std::fs::read_to_string(&path).unwrap();
    let bare = text.replacen(r#", "TEXCOORD_0": 5"#, "", 1);
    assert_ne!(bare, text, "the edit did not apply");
    std::fs::write(&path, bare).unwrap();
    let mut m = model();
    assert_eq!(m.load_dropped(&path, None).unwrap(), Role::Mesh);
    assert!(red(&m.material));
    assert_eq!(m.extra.len(), 1);
    assert!(green(&m.extra[0].1));
    let message = m.message.clone().unwrap_or_default();
    assert!(message.contains("no texture coordinates"), "{message}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_dropped_environment_lights_the_scene_and_a_bad_one_keeps_the_old() {
    let dir = std::env::temp_dir().join(format!("relief-view-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("studio_hdri.exr");
    relief_core::image_io::save_exr_rgba32f(&good, 16, 8, &[0.5; 16 * 8 * 4]).unwrap();
    let mut m = model();
    assert_eq!(m.load_dropped(&good, None).unwrap(), Role::Environment);
    assert!(m.env_on && m.env_dirty);
    assert_eq!(
        m.environment.as_ref().map(|e| (e.width, e.height)),
        Some((16, 8))
    );
    // Not 2:1: refused, naming it; the environment in use stays.
    let square = dir.join("square_env.exr");
    relief_core::image_io::save_exr_rgba32f(&square, 8, 8, &[1.0; 8 * 8 * 4]).unwrap();
    assert!(m.load_dropped(&square, None).is_err());
    assert!(m
        .message
        .as_deref()
        .unwrap_or("")
        .contains("square_env.exr"));
    assert_eq!(m.environment.as_ref().map(|e| e.width), Some(16));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn hot_reload_and_drops_survive_half_written_deleted_huge_and_folder_files() {
    let dir = std::env::temp_dir().join(format!("relief-view-faults-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let png = |rgb: [u8; 3]| {
        let mut bytes = Vec::new();
        image::RgbImage::from_pixel(2, 2, image::Rgb(rgb))
            .write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Png,
            )
            .unwrap();
        bytes
    };
    // Each write gets a later mtime, even on coarse file systems.
    let mut tick = 0;
    let mut write = |p: &Path, bytes: &[u8]| {
        std::fs::write(p, bytes).unwrap();
        tick += 5;
        let t = SystemTime::now() + std::time::Duration::from_secs(tick);
        std::fs::File::options()
            .write(true)
            .open(p)
            .unwrap()
            .set_modified(t)
            .unwrap();
    };
    let p = dir.join("a_albedo.png");
    write(&p, &png([1, 2, 3]));
    let mut m = model();
    m.load_dropped(&p, None).unwrap();
    let albedo = |m: &Model| m.material.albedo.get_pixel(0, 0).0;
    // Caught half-written: the old map stays and the panel says why; once the write is done
    // the new one loads.
    let new = png([9, 8, 7]);
    write(&p, &new[..new.len() / 2]);
    m.reload_changed();
    assert_eq!(albedo(&m), [1, 2, 3, 255]);
    let msg = m.message.clone().unwrap();
    assert!(msg.contains("a_albedo.png"), "{msg}");
    write(&p, &new);
    m.reload_changed();
    assert_eq!(albedo(&m), [9, 8, 7, 255]);
    // Deleted: kept, and said.
    std::fs::remove_file(&p).unwrap();
    m.reload_changed();
    assert_eq!(albedo(&m), [9, 8, 7, 255]);
    let msg = m.message.clone().unwrap();
    assert!(
        msg.contains("a_albedo.png") && msg.contains("not found"),
        "{msg}"
    );
    // A dropped folder is a texture set (as --material DIR); one without maps is refused.
    let set = dir.join("wall");
    std::fs::create_dir(&set).unwrap();
    write(&set.join("wall_albedo.png"), &png([50, 60, 70]));
    assert_eq!(m.load_dropped(&set, None).unwrap(), Role::TextureSet);
    assert_eq!(albedo(&m), [50, 60, 70, 255]);
    let empty = dir.join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert!(m.load_dropped(&empty, Some(Role::Normal)).is_err());
    assert!(m.message.clone().unwrap().contains("no albedo"));
    assert_eq!(albedo(&m), [50, 60, 70, 255]);
    // Dropped 2 GiB files (sparse: no disk used) are refused at once, the scene kept.
    let mesh_before = m.mesh.clone();
    for name in ["huge.obj", "huge.glb", "huge_normal.png"] {
        let huge = dir.join(name);
        std::fs::File::create(&huge)
            .unwrap()
            .set_len(2 << 30)
            .unwrap();
        let start = std::time::Instant::now();
        assert!(m.load_dropped(&huge, None).is_err(), "{name}");
        assert!(
            start.elapsed().as_secs() < 5,
            "{name}: {:?}",
            start.elapsed()
        );
        assert!(m.message.clone().unwrap().contains(name));
        assert_eq!(m.mesh, mesh_before);
        assert_eq!(albedo(&m), [50, 60, 70, 255]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn dropped_ktx2_and_dds_maps_join_the_material() {
    use relief_core::texfile::{self, Codec, Container, MapKind};
    let dir = std::env::temp_dir().join(format!("relief-view-ktx2-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bricks = relief_core::procedural::Builtin::Dunes.material(64, 0.05);
    let img = image::DynamicImage::ImageRgba8(
        image::RgbaImage::from_raw(64, 64, bricks.normal.encode_rgba8(NormalY::Up)).unwrap(),
    );
    let y = (NormalY::Up, NormalY::Up);
    for (name, container) in [
        ("wall_normal.ktx2", Container::Ktx2),
        ("wall_normal.dds", Container::Dds),
    ] {
        let (t, _) =
            texfile::encode(&img, MapKind::Normal, Codec::Bc5, true, y, Path::new(name)).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, texfile::write(&t, container, None).unwrap()).unwrap();
        let mut m = model();
        assert_eq!(m.load_dropped(&path, None).unwrap(), Role::Normal, "{name}");
        assert_eq!(
            (m.material.normal.width, m.material.normal.height),
            (64, 64)
        );
        let worst = m
            .material
            .normal
            .texels
            .iter()
            .zip(&bricks.normal.texels)
            .map(|(a, b)| a.angle_between(*b))
            .fold(0.0f32, f32::max);
        assert!(worst.to_degrees() < 3.0, "{name}: {}°", worst.to_degrees());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_files_cameras_are_offered_and_an_orthographic_one_stays_orthographic() {
    let dir = std::env::temp_dir().join(format!("relief-view-cams-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plain = std::fs::read_to_string(write_two_material_gltf(&dir)).unwrap();
    let gltf = plain
        .replace(
            r#""scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],"#,
            r#""scenes": [{"nodes": [0, 1, 2]}], "nodes": [{"mesh": 0},
 {"camera": 0, "translation": [0, 1, 3]},
 {"camera": 1, "name": "plan", "translation": [0, 4, 0], "rotation": [-0.7071068, 0, 0, 0.7071068]}],
 "cameras": [{"type": "perspective", "perspective": {"yfov": 0.6, "znear": 0.05}},
 {"type": "orthographic", "orthographic": {"xmag": 2, "ymag": 1.5, "znear": 0.1, "zfar": 10}}],"#,
        );
    assert_ne!(gltf, plain, "the cameras were not added");
    let path = dir.join("cams.gltf");
    std::fs::write(&path, gltf).unwrap();
    let args = SceneArgs {
        mesh: MeshSpec::Gltf(path),
        ..crate::args::default_scene_args()
    };
    let mut m = Model::new(&args).unwrap();
    let labels: Vec<&str> = m.file_cameras.iter().map(|(l, _)| l.as_str()).collect();
    assert_eq!(labels, ["0", "1 (plan)"]);
    // The first perspective camera is the starting view; the plan view is orthographic, from
    // above, and stays so as the orbit zooms.
    assert!((m.orbit.eye() - Vec3::new(0.0, 1.0, 3.0)).length() < 1e-3);
    m.use_file_camera(1);
    let c = m.orbit.camera();
    assert!((c.ortho.unwrap() - 1.5).abs() < 1e-4, "{:?}", c.ortho);
    assert!(
        (c.eye - Vec3::new(0.0, 4.0, 0.0)).length() < 1e-3,
        "{}",
        c.eye
    );
    m.orbit.zoom(500.0);
    assert!(m.orbit.camera().ortho.unwrap() < 1.5);
    assert!(m.message.clone().unwrap().contains("orthographic"));
    std::fs::remove_dir_all(&dir).unwrap();
}
