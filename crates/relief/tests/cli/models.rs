//! Real models as users bring them (#25): primitives without UVs, a file's own cameras, required
//! extensions.

use super::*;

#[test]
fn a_primitive_without_uvs_is_drawn_in_its_materials_factors_with_its_vertex_normals() {
    // The quad with a tilted normal map and a grey factor, and the same file with TEXCOORD_0
    // left out of its primitive: that one is drawn as the file without the normal map would be
    // with UVs under flat shading (its factors, its vertex normals), and -v says why.
    let dir = Dir::new("nouv");
    let mut mesh = relief_core::Mesh::quad();
    relief_core::tangent::generate(&mut mesh, relief_core::TangentMethod::MikkTSpace);
    let quad = mesh_gltf(&mesh, false, None, true);
    let no_uv = quad.replacen(r#", "TEXCOORD_0": 2"#, "", 1);
    let no_map = quad.replacen(r#", "normalTexture": {"index": 0}"#, "", 1);
    assert!(no_uv != quad && no_map != quad, "the edits did not apply");
    std::fs::write(dir.path("quad.gltf"), &quad).unwrap();
    std::fs::write(dir.path("nouv.gltf"), &no_uv).unwrap();
    std::fs::write(dir.path("nomap.gltf"), &no_map).unwrap();
    let render = |file: &str, more: &[&str]| {
        let out = format!("{file}.png");
        let args = [
            "render", "--mesh", file, "--eye", "0,3,0.01", "--target", "0,0,0", "--light",
            "2,2,1@8", "--size", "48x48", "--msaa", "1", "-v", "-o", &out,
        ];
        let o = relief(&dir.0, &[&args[..], more].concat());
        assert!(o.status.success(), "{file}: {}", error_line(&o));
        let img = image::open(dir.path(&out)).unwrap().to_rgb8();
        (img, String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (bare, log) = render("nouv.gltf", &[]);
    let (factors, _) = render("nomap.gltf", &["--technique", "flat"]);
    let (mapped, _) = render("quad.gltf", &[]);
    assert!(
        mean_diff(&bare, &factors) < 0.5,
        "{}",
        mean_diff(&bare, &factors)
    );
    assert!(
        mean_diff(&bare, &mapped) > 5.0,
        "the tilted map changes nothing"
    );
    assert!(log.contains("without TEXCOORD_0"), "{log}");
    assert!(log.contains("no parallax"), "{log}");
    // Maps that replace the file's materials need the UVs: refused, saying so.
    write_png(&dir.path("n.png"), 4, 4, image::ColorType::Rgb8);
    must_fail(
        &dir,
        &["render", "--mesh", "nouv.gltf", "--normal", "n.png"],
        &["nouv.gltf", "TEXCOORD_0", "texture coordinates"],
    );
}

#[test]
fn a_gltf_camera_is_the_view_unless_eye_or_target_is_given() {
    let dir = Dir::new("gltf-camera");
    let mut quad = relief_core::Mesh::quad();
    relief_core::tangent::generate(&mut quad, relief_core::TangentMethod::MikkTSpace);
    // A camera node at (0, 1.5, 2) turned down toward the origin (about -X by atan(1.5 / 2)),
    // with a 0.7 rad vertical field of view.
    let a = (1.5f64).atan2(2.0);
    let (s, c) = ((-a / 2.0).sin(), (-a / 2.0).cos());
    let camera_node = format!(
        r#"{{"mesh": 0}}, {{"camera": 0, "translation": [0, 1.5, 2], "rotation": [{s}, 0, 0, {c}]}}"#
    );
    let gltf = mesh_gltf(&quad, false, None, false)
        .replace(r#""scenes": [{"nodes": [0]}]"#, r#""scenes": [{"nodes": [0, 1]}]"#)
        .replace(r#""nodes": [{"mesh": 0}]"#, &format!(r#""nodes": [{camera_node}], "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.7, "znear": 0.05}}}}]"#));
    std::fs::write(dir.path("cam.gltf"), gltf).unwrap();
    let render = |args: &[&str], out: &str| {
        let mut all = vec![
            "render", "--mesh", "cam.gltf", "--height", "h.png", "--size", "96x64", "-o", out,
        ];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        (
            image::open(dir.path(out)).unwrap().to_rgb8(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    image::GrayImage::from_fn(32, 32, |x, y| image::Luma([((x ^ y) * 8) as u8]))
        .save(dir.path("h.png"))
        .unwrap();
    let (own, log) = render(&["-v"], "a.png");
    assert!(
        log.contains("camera of node 1: at (0.000, 1.500, 2.000), 40.1°"),
        "{log}"
    );
    let fov = 0.7f64.to_degrees().to_string();
    let (given, _) = render(
        &["--eye", "0,1.5,2", "--target", "0,0,0", "--fov", &fov],
        "b.png",
    );
    let d = mean_diff(&own, &given);
    assert!(
        d < 0.05,
        "the glTF's camera draws {d} off the same view given by hand"
    );
    // --eye (or --target) takes over: the mesh is framed as without a camera.
    let (framed, _) = render(&["--eye", "0,3,0.5"], "c.png");
    assert!(mean_diff(&own, &framed) > 2.0);
    // --fov given, even at its default 45, replaces the camera's 40.1° and keeps its place.
    let (wide, _) = render(&["--fov", "45"], "d.png");
    let (wide_by_hand, _) = render(
        &["--eye", "0,1.5,2", "--target", "0,0,0", "--fov", "45"],
        "e.png",
    );
    assert!(mean_diff(&wide, &wide_by_hand) < 0.05);
    assert!(
        mean_diff(&own, &wide) > 0.5,
        "--fov 45 left the camera's fov"
    );
}

#[test]
fn a_gltf_requiring_an_unsupported_extension_renders_with_a_warning_or_is_refused_strictly() {
    let dir = Dir::new("required-ext");
    let mut mesh = relief_core::Mesh::quad();
    relief_core::tangent::generate(&mut mesh, relief_core::TangentMethod::MikkTSpace);
    let quad = mesh_gltf(&mesh, false, None, true);
    let text = quad.replacen(
        r#""asset": {"version": "2.0"}"#,
        r#""asset": {"version": "2.0"}, "extensionsUsed": ["KHR_materials_clearcoat"], "extensionsRequired": ["KHR_materials_clearcoat"]"#,
        1,
    );
    assert_ne!(text, quad, "the edit did not apply");
    std::fs::write(dir.path("coat.gltf"), text).unwrap();
    let o = relief(
        &dir.0,
        &[
            "render",
            "--mesh",
            "coat.gltf",
            "--size",
            "32x32",
            "-o",
            "coat.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains(
            "warning: coat.gltf: rendered without KHR_materials_clearcoat (not supported)"
        ),
        "{stderr}"
    );
    assert!(dir.path("coat.png").exists());
    must_fail(
        &dir,
        &[
            "render",
            "--mesh",
            "coat.gltf",
            "--strict",
            "--size",
            "32x32",
            "-o",
            "strict.png",
        ],
        &["KHR_materials_clearcoat", "--strict"],
    );
    // The same for an object added with --add.
    let o = relief(
        &dir.0,
        &[
            "render",
            "--add",
            "coat.gltf",
            "--size",
            "32x32",
            "-o",
            "add.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("warning: --add 1") && stderr.contains("KHR_materials_clearcoat"),
        "{stderr}"
    );
    must_fail(
        &dir,
        &["render", "--add", "coat.gltf", "--strict", "-o", "add2.png"],
        &["--add 1", "KHR_materials_clearcoat", "--strict"],
    );
}

/// The quad of [`mesh_gltf`] (base colour 0.55, no normal map) with `lights` (the extension's JSON
/// array) on nodes at `at`, one each.
fn lit_quad(lights: &str, at: &[[f32; 3]]) -> String {
    let mut mesh = relief_core::Mesh::quad();
    relief_core::tangent::generate(&mut mesh, relief_core::TangentMethod::MikkTSpace);
    let quad =
        mesh_gltf(&mesh, false, None, true).replacen(r#", "normalTexture": {"index": 0}"#, "", 1);
    let nodes: Vec<String> = at
        .iter()
        .enumerate()
        .map(|(i, p)| {
            format!(
                r#"{{"translation": {p:?}, "rotation": [-0.7071068, 0, 0, 0.7071068], "extensions": {{"KHR_lights_punctual": {{"light": {i}}}}}}}"#
            )
        })
        .collect();
    let ids: Vec<String> = (0..=at.len()).map(|i| i.to_string()).collect();
    let text = quad.replacen(
        r#""scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}]"#,
        &format!(
            r#""extensionsUsed": ["KHR_lights_punctual"], "extensions": {{"KHR_lights_punctual": {{"lights": {lights}}}}}, "scenes": [{{"nodes": [{}]}}], "nodes": [{{"mesh": 0}}, {}]"#,
            ids.join(", "),
            nodes.join(", ")
        ),
        1,
    );
    assert_ne!(text, quad, "the edit did not apply");
    text
}

#[test]
fn a_files_own_lights_light_it_unless_light_is_given() {
    let dir = Dir::new("gltf-lights");
    let render = |file: &str, more: &[&str]| {
        let out = format!("{file}.png");
        let args = [
            "render",
            "--mesh",
            file,
            "--eye",
            "0,3,0.01",
            "--target",
            "0,0,0",
            "--size",
            "48x48",
            "--msaa",
            "1",
            "--technique",
            "normal",
            "--ambient",
            "0",
            "--specular",
            "0",
            "-o",
            &out,
        ];
        let o = relief(&dir.0, &[&args[..], more].concat());
        assert!(o.status.success(), "{file}: {}", error_line(&o));
        image::open(dir.path(&out)).unwrap().to_rgb8()
    };
    // A point light of 4π cd at half white, 2 above the centre: irradiance 0.5 · 4π / 2² = π/2
    // lux there, which the Lambert term (albedo / π · N·L · E) turns into half the albedo:
    // linear 0.275 at the centre.
    let point = r#"[{"type": "point", "intensity": 12.566371, "color": [0.5, 0.5, 0.5]}]"#;
    std::fs::write(dir.path("point.gltf"), lit_quad(point, &[[0.0, 2.0, 0.0]])).unwrap();
    let img = render("point.gltf", &[]);
    let centre = img.get_pixel(24, 24).0[1] as f32;
    let want = relief_core::material::linear_to_srgb(0.275) * 255.0;
    assert!((centre - want).abs() < 3.0, "centre {centre}, want {want}");
    // A spot light pointing down with a 10° cone: the centre lit, the quad's edge dark.
    let spot = r#"[{"type": "spot", "intensity": 12.566371, "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.17}}]"#;
    std::fs::write(dir.path("spot.gltf"), lit_quad(spot, &[[0.0, 2.0, 0.0]])).unwrap();
    let img = render("spot.gltf", &[]);
    let (centre, edge) = (img.get_pixel(24, 24).0[1], img.get_pixel(24, 12).0[1]);
    // Inside the inner cone: 4π cd at full white, E = π: the base colour itself.
    let full = relief_core::material::linear_to_srgb(0.55) * 255.0;
    assert!(
        (centre as f32 - full).abs() < 3.0 && edge < 8,
        "centre {centre} (want {full}), edge {edge}"
    );
    // --light replaces the file's: the edge is lit.
    let img = render("spot.gltf", &["--light", "0,2,0@4"]);
    assert!(img.get_pixel(24, 12).0[1] > 40);
    // A bad cone is refused naming the light.
    let bad = r#"[{"type": "spot", "intensity": 1, "spot": {"innerConeAngle": 0.5, "outerConeAngle": 0.2}}]"#;
    std::fs::write(dir.path("bad.gltf"), lit_quad(bad, &[[0.0, 2.0, 0.0]])).unwrap();
    must_fail(
        &dir,
        &["render", "--mesh", "bad.gltf"],
        &["bad.gltf", "light 0", "cone"],
    );
}

#[test]
fn a_model_without_eye_or_light_is_framed_from_the_front_and_lit_on_the_side_seen() {
    // A sphere seen from the default model view: it fills most of the height, and the side
    // facing the camera is lit everywhere (no dark half).
    let dir = Dir::new("framing");
    let o = relief(
        &dir.0,
        &[
            "render",
            "--mesh",
            "sphere",
            "--builtin",
            "noise",
            "--size",
            "96x64",
            "-o",
            "s.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let img = image::open(dir.path("s.png")).unwrap().to_luma8();
    let lit_rows = (0..64).filter(|&y| img.get_pixel(48, y).0[0] > 12).count();
    assert!(lit_rows > 40, "the sphere covers {lit_rows} of 64 rows");
    // Across the middle row, every pixel on the sphere is lit above the ambient.
    let dark = (20..76).filter(|&x| img.get_pixel(x, 32).0[0] < 25).count();
    assert_eq!(dark, 0, "{dark} dark pixels across the middle");
}

#[test]
fn camera_picks_a_files_camera_by_index_or_name() {
    let dir = Dir::new("gltf-cameras");
    let mut quad = relief_core::Mesh::quad();
    relief_core::tangent::generate(&mut quad, relief_core::TangentMethod::MikkTSpace);
    // Camera 0 in front, "top" straight above (turned −90° about X), "flat" orthographic,
    // straight above too, showing 1.2 units above and below its axis.
    let nodes = r#"{"mesh": 0}, {"camera": 0, "translation": [0, 1.5, 2]},
 {"camera": 1, "name": "top", "translation": [0, 3, 0], "rotation": [-0.7071068, 0, 0, 0.7071068]},
 {"camera": 2, "name": "flat", "translation": [0, 3, 0], "rotation": [-0.7071068, 0, 0, 0.7071068]}"#;
    let cameras = r#""cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.05}},
 {"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.05}},
 {"type": "orthographic", "orthographic": {"xmag": 1.6, "ymag": 1.2, "znear": 0.1, "zfar": 10}}]"#;
    let gltf = mesh_gltf(&quad, false, None, false)
        .replace(
            r#""scenes": [{"nodes": [0]}]"#,
            r#""scenes": [{"nodes": [0, 1, 2, 3]}]"#,
        )
        .replace(
            r#""nodes": [{"mesh": 0}]"#,
            &format!(r#""nodes": [{nodes}], {cameras}"#),
        );
    std::fs::write(dir.path("cams.gltf"), &gltf).unwrap();
    let render = |args: &[&str], out: &str| {
        let all = [
            &[
                "render",
                "--mesh",
                "cams.gltf",
                "--size",
                "64x48",
                "-o",
                out,
            ][..],
            args,
        ]
        .concat();
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        image::open(dir.path(out)).unwrap().to_rgb8()
    };
    let fov = 0.8f64.to_degrees().to_string();
    let by_hand = render(
        &["--eye", "0,3,0", "--target", "0,0,0", "--fov", &fov],
        "h.png",
    );
    for pick in ["1", "top"] {
        let img = render(&["--camera", pick], &format!("{pick}.png"));
        let d = mean_diff(&img, &by_hand);
        assert!(d < 0.05, "--camera {pick}: {d} off the view given by hand");
    }
    assert!(mean_diff(&render(&["--camera", "0"], "0.png"), &by_hand) > 1.0);
    // The orthographic camera draws the 2×2 quad at its true size: 2 / 3.2 of the 64-pixel
    // width (xmag = ymag · aspect = 1.6) and 2 / 2.4 of the 48-pixel height, centred, whatever
    // its distance.
    let flat = render(&["--camera", "flat"], "flat.png");
    // The background's colour: the corner, which the orthographic view leaves empty.
    let bg = flat.get_pixel(0, 0).0;
    let lit_box = |img: &image::RgbImage| {
        let lit: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| (0..3).map(|c| p[c].abs_diff(bg[c]) as u32).sum::<u32>() > 30)
            .map(|(x, y, _)| (x, y))
            .collect();
        let (x0, x1) = (
            lit.iter().map(|p| p.0).min().unwrap(),
            lit.iter().map(|p| p.0).max().unwrap(),
        );
        let (y0, y1) = (
            lit.iter().map(|p| p.1).min().unwrap(),
            lit.iter().map(|p| p.1).max().unwrap(),
        );
        (x0, x1 + 1, y0, y1 + 1)
    };
    let (x0, x1, y0, y1) = lit_box(&flat);
    assert!(
        (x1 - x0).abs_diff(40) <= 1 && (y1 - y0).abs_diff(40) <= 1,
        "{x0}..{x1}, {y0}..{y1}"
    );
    assert!(
        (x0 + x1).abs_diff(64) <= 1 && (y0 + y1).abs_diff(48) <= 1,
        "{x0}..{x1}, {y0}..{y1}"
    );
    must_fail(
        &dir,
        &["render", "--mesh", "cams.gltf", "--camera", "side"],
        &["--camera side", "cams.gltf", "1 (top)", "2 (flat)"],
    );
    must_fail(&dir, &["render", "--camera", "0"], &["--camera", "glTF"]);
}

/// The built-in quad's corners and normal as OBJ lines.
const QUAD_OBJ_VERTICES: &str = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvn 0 1 0\n";

/// The built-in quad as an OBJ without texture coordinates, `bare.obj` in `dir`.
fn write_bare_quad_obj(dir: &Dir) {
    std::fs::write(
        dir.path("bare.obj"),
        format!("{QUAD_OBJ_VERTICES}f 1//1 4//1 3//1\nf 1//1 3//1 2//1\n"),
    )
    .unwrap();
}

/// `mesh` under normal mapping, seen and lit from above, 64×48 (with `more` options): the
/// picture and -v's log.
fn render_from_above(dir: &Dir, mesh: &str, more: &[&str]) -> (image::RgbImage, String) {
    let out = format!("{mesh}.png");
    let args = [
        "render",
        "--mesh",
        mesh,
        "--technique",
        "normal",
        "--eye",
        "0,2.5,1",
        "--target",
        "0,0,0",
        "--light",
        "0.5,2,0.8@4",
        "--size",
        "64x48",
        "-v",
        "-o",
        &out,
    ];
    let o = relief(&dir.0, &[&args[..], more].concat());
    assert!(o.status.success(), "{mesh}: {}", error_line(&o));
    (
        image::open(dir.path(&out)).unwrap().to_rgb8(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn an_obj_without_uvs_is_mapped_triplanar_like_the_same_obj_with_them() {
    // The built-in quad as an OBJ with its UVs and without: projected from above at 2 units a
    // repeat, the bricks land where the UVs put them.
    let dir = Dir::new("triplanar");
    std::fs::write(
        dir.path("uv.obj"),
        format!(
            "{QUAD_OBJ_VERTICES}vt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\nf 1/1/1 4/4/1 3/3/1\nf 1/1/1 3/3/1 2/2/1\n"
        ),
    )
    .unwrap();
    write_bare_quad_obj(&dir);
    let render = |mesh: &str, more: &[&str]| {
        render_from_above(
            &dir,
            mesh,
            &[&["--builtin", "bricks:256"][..], more].concat(),
        )
    };
    let (uv, _) = render("uv.obj", &[]);
    let lumas: Vec<u8> = uv.pixels().map(|p| p.0[1]).collect();
    let (lo, hi) = (lumas.iter().min().unwrap(), lumas.iter().max().unwrap());
    assert!(hi - lo > 40, "the bricks are not drawn ({lo}..{hi})");
    let (tri, log) = render("bare.obj", &["--mapping-scale", "2"]);
    assert!(log.contains("mapping: triplanar"), "{log}");
    let d = mean_diff(&uv, &tri);
    assert!(d < 0.5, "triplanar is {d} off the UV-mapped quad");
    // --mapping triplanar on the mesh with UVs draws the same; --mapping uv refuses the bare one.
    let (forced, _) = render(
        "uv.obj",
        &["--mapping", "triplanar", "--mapping-scale", "2"],
    );
    assert!(mean_diff(&uv, &forced) < 0.5);
    must_fail(
        &dir,
        &["render", "--mesh", "bare.obj", "--mapping", "uv"],
        &["bare.obj", "vt"],
    );
    must_fail(
        &dir,
        &["render", "--mesh", "bare.obj", "--mapping-scale", "0"],
        &["mapping scale"],
    );
}

#[test]
fn a_gltf_without_uvs_or_materials_gets_relief_material_mapped_triplanar() {
    // A glTF primitive with neither TEXCOORD_0 nor a material of its own (Khronos'
    // TriangleWithoutIndices, SimpleSparseAccessor): relief's material, the bricks, projected
    // as on an OBJ without `vt` (not read at one texture coordinate), and -v says so.
    let dir = Dir::new("gltf-triplanar");
    write_bare_quad_obj(&dir);
    let mut quad = relief_core::Mesh::quad();
    relief_core::tangent::generate(&mut quad, relief_core::TangentMethod::MikkTSpace);
    let text = mesh_gltf(&quad, false, None, false);
    let bare = text.replacen(r#", "TEXCOORD_0": 2"#, "", 1);
    assert!(bare != text, "the edit did not apply");
    std::fs::write(dir.path("bare.gltf"), bare).unwrap();
    let render = |mesh: &str| render_from_above(&dir, mesh, &["--mapping-scale", "2"]);
    let (obj, _) = render("bare.obj");
    let (gltf, log) = render("bare.gltf");
    assert!(log.contains("mapping: triplanar"), "{log}");
    assert!(!log.contains("material's factors"), "{log}");
    let lumas: Vec<u8> = gltf.pixels().map(|p| p.0[1]).collect();
    let (lo, hi) = (lumas.iter().min().unwrap(), lumas.iter().max().unwrap());
    assert!(hi - lo > 40, "the bricks are not drawn ({lo}..{hi})");
    let d = mean_diff(&obj, &gltf);
    assert!(d < 0.5, "the glTF is {d} off the OBJ");
}
