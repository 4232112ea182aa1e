//! A user's own assets: texture-set folders, OBJ + MTL, glTF (nodes, materials, texture sets,
//! cameras), TIFF maps, and the warnings about maps that disagree.

use super::*;

/// A tilted-normal test pattern in the OpenGL (green = up) or DirectX (green = down) convention;
/// the DirectX one is the OpenGL one with green inverted byte for byte, as converters make it.
fn write_normal_map(path: &Path, directx: bool) {
    let img = image::RgbImage::from_fn(32, 32, |x, y| {
        let nx = ((x as f32 / 31.0) - 0.5) * 0.8;
        let ny = ((y as f32 / 31.0) - 0.5) * 0.8;
        let nz = (1.0 - nx * nx - ny * ny).sqrt();
        let e = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
        let g = e(ny);
        image::Rgb([e(nx), if directx { 255 - g } else { g }, e(nz)])
    });
    img.save(path).unwrap();
}

#[test]
fn material_folders_load_with_the_right_roles() {
    let dir = Dir::new("folder");
    std::fs::create_dir_all(dir.path("gl")).unwrap();
    std::fs::create_dir_all(dir.path("dx")).unwrap();
    for set in ["gl", "dx"] {
        write_png(
            &dir.path(set).join("Rock_BaseColor.png"),
            16,
            16,
            image::ColorType::Rgb8,
        );
        write_png(
            &dir.path(set).join("rock_disp.png"),
            16,
            16,
            image::ColorType::L8,
        );
        std::fs::write(dir.path(set).join("notes.png"), b"x").unwrap();
    }
    write_normal_map(&dir.path("gl/rock_normal.png"), false);
    write_normal_map(&dir.path("dx/rock_Normal_DX.png"), true);
    let o = relief(
        &dir.0,
        &[
            "render",
            "--material",
            "gl",
            "-v",
            "--technique",
            "normal",
            "--size",
            "64x48",
            "-o",
            "gl.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    for want in [
        "Rock_BaseColor.png -> albedo",
        "rock_normal.png -> normal",
        "rock_disp.png -> height",
        "notes.png: role not recognised",
    ] {
        assert!(stderr.contains(want), "-v lacks `{want}`: {stderr}");
    }
    let o = relief(
        &dir.0,
        &[
            "render",
            "--material",
            "dx",
            "--normal-y",
            "down",
            "--technique",
            "normal",
            "--size",
            "64x48",
            "-o",
            "dx.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let gl = image::open(dir.path("gl.png")).unwrap().to_rgb8();
    let dx = image::open(dir.path("dx.png")).unwrap().to_rgb8();
    let diff = |a: &image::RgbImage, b: &image::RgbImage| -> (u8, f64) {
        let d: Vec<u8> = a
            .as_raw()
            .iter()
            .zip(b.as_raw())
            .map(|(x, y)| x.abs_diff(*y))
            .collect();
        (
            *d.iter().max().unwrap(),
            d.iter().map(|&x| x as f64).sum::<f64>() / d.len() as f64,
        )
    };
    // Equal up to float rounding in the decode.
    let (max, mean) = diff(&gl, &dx);
    assert!(
        max <= 1 && mean < 0.01,
        "DirectX set + --normal-y down vs OpenGL set: max {max}, mean {mean}"
    );
    // Without --normal-y down it does not.
    let o = relief(
        &dir.0,
        &[
            "render",
            "--material",
            "dx",
            "--technique",
            "normal",
            "--size",
            "64x48",
            "-o",
            "dx2.png",
        ],
    );
    assert!(o.status.success());
    let (_, mean) = diff(&gl, &image::open(dir.path("dx2.png")).unwrap().to_rgb8());
    assert!(mean > 0.5, "the wrong convention should show: mean {mean}");
    must_fail(
        &dir,
        &["render", "--material", "nowhere"],
        &["nowhere", "not found"],
    );
    std::fs::create_dir_all(dir.path("empty")).unwrap();
    must_fail(
        &dir,
        &["render", "--material", "empty"],
        &["empty", "no albedo"],
    );
    // An output that would overwrite a file of the folder is refused.
    must_fail(
        &dir,
        &["render", "--material", "gl", "-o", "gl/rock_normal.png"],
        &["also an input"],
    );
}

#[test]
fn obj_with_mtl_uses_its_textures() {
    let dir = Dir::new("mtl");
    std::fs::create_dir_all(dir.path("tex")).unwrap();
    image::RgbImage::from_pixel(8, 8, image::Rgb([20, 220, 40]))
        .save(dir.path("tex/green.png"))
        .unwrap();
    std::fs::write(dir.path("m.mtl"), "newmtl g\nmap_Kd tex/green.png\n").unwrap();
    std::fs::write(dir.path("quad.obj"), MTL_QUAD_OBJ).unwrap();
    let o = relief(
        &dir.0,
        &[
            "render",
            "--mesh",
            "quad.obj",
            "--technique",
            "normal",
            "--size",
            "64x48",
            "-v",
            "-o",
            "o.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("green.png -> albedo (from the MTL)"));
    let img = image::open(dir.path("o.png")).unwrap().to_rgb8();
    let p = img.get_pixel(32, 30).0;
    assert!(
        p[1] > 2 * p[0] && p[1] > 2 * p[2],
        "not the MTL's green: {p:?}"
    );
    // A --height adds relief and keeps the MTL's albedo (the roles not given come from it).
    image::GrayImage::from_fn(16, 16, |x, _| image::Luma([(x * 16) as u8]))
        .save(dir.path("ramp.png"))
        .unwrap();
    let o = relief(
        &dir.0,
        &[
            "render", "--mesh", "quad.obj", "--height", "ramp.png", "--size", "64x48", "-v", "-o",
            "h.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("green.png -> albedo (from the MTL)"), "{err}");
    assert!(!err.contains("flat height map"), "{err}");
    let p = image::open(dir.path("h.png"))
        .unwrap()
        .to_rgb8()
        .get_pixel(32, 30)
        .0;
    assert!(
        p[1] > 2 * p[0] && p[1] > 2 * p[2],
        "not the MTL's green: {p:?}"
    );
    // A colour of fewer than three numbers (which makes tobj panic): exit 2, naming the line.
    std::fs::write(
        dir.path("m.mtl"),
        "newmtl g\nKd 0.5\nmap_Kd tex/green.png\n",
    )
    .unwrap();
    must_fail(
        &dir,
        &["render", "--mesh", "quad.obj"],
        &["m.mtl", "line 2", "Kd"],
    );
    // An MTL naming a missing texture: exit 2, naming both.
    std::fs::write(dir.path("m.mtl"), "newmtl g\nmap_Kd tex/gone.png\n").unwrap();
    must_fail(
        &dir,
        &["render", "--mesh", "quad.obj"],
        &["m.mtl", "gone.png"],
    );
    // A missing MTL: exit 2, naming the OBJ, the MTL and why; with every map given, the MTL is
    // not needed and the OBJ renders.
    std::fs::remove_file(dir.path("m.mtl")).unwrap();
    must_fail(
        &dir,
        &["render", "--mesh", "quad.obj"],
        &["quad.obj", "m.mtl", "No such file", "--albedo"],
    );
    let o = relief(
        &dir.0,
        &[
            "render",
            "--mesh",
            "quad.obj",
            "--albedo",
            "tex/green.png",
            "--normal",
            "tex/green.png",
            "--height",
            "ramp.png",
            "--size",
            "32x32",
            "-o",
            "all.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
}

#[test]
fn an_object_space_normal_map_is_warned_about() {
    let dir = Dir::new("objspace");
    // A wall's object-space map: every normal along +X (red), read as tangent space.
    image::RgbImage::from_pixel(16, 16, image::Rgb([250, 140, 150]))
        .save(dir.path("wall_os_normal.png"))
        .unwrap();
    let o = relief(
        &dir.0,
        &[
            "render",
            "--normal",
            "wall_os_normal.png",
            "--size",
            "16x16",
            "-o",
            "w.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("warning: wall_os_normal.png: its mean normal")
            && stderr.contains("world-space"),
        "{stderr}"
    );
    // `texture check` says the same.
    let check = |file: &str| {
        let o = relief(&dir.0, &["texture", "check", file]);
        assert!(o.status.success(), "{}", error_line(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let report = check("wall_os_normal.png");
    assert!(
        report.contains("warning: its mean normal") && report.contains("world-space"),
        "{report}"
    );
    // A tangent-space map derived from steep noise is not, though its normals lean far.
    let noise = relief_core::procedural::noise(64).to_luma16();
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(64, 64, noise)
        .unwrap()
        .save(dir.path("noise_h.png"))
        .unwrap();
    let o = relief(
        &dir.0,
        &[
            "texture",
            "normal-from-height",
            "noise_h.png",
            "-o",
            "b_n.png",
            "--height-scale",
            "0.2",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let o = relief(
        &dir.0,
        &[
            "render", "--normal", "b_n.png", "--size", "16x16", "-o", "b.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("warning"), "{stderr}");
    let report = check("b_n.png");
    assert!(!report.contains("warning"), "{report}");
}

/// Mean left-right asymmetry of an image (0: a perfect mirror image).
fn asymmetry(img: &image::RgbImage) -> f64 {
    let (w, h) = img.dimensions();
    let mut s = 0.0;
    for y in 0..h {
        for x in 0..w {
            let a = img.get_pixel(x, y).0;
            let b = img.get_pixel(w - 1 - x, y).0;
            s += (0..3).map(|c| a[c].abs_diff(b[c]) as f64).sum::<f64>() / 3.0;
        }
    }
    s / (w * h) as f64
}

#[test]
fn gltf_mirrored_uvs_light_symmetrically_with_supplied_and_generated_tangents() {
    let dir = Dir::new("gltfmirror");
    std::fs::write(dir.path("mirror.gltf"), mirror_gltf(false)).unwrap();
    std::fs::write(dir.path("broken.gltf"), mirror_gltf(true)).unwrap();
    let view = [
        "--eye",
        "0,1.6,1.6",
        "--target",
        "0,0,0",
        "--light",
        "0,0.7,0.3",
        "--size",
        "128x96",
        "--msaa",
        "1",
    ];
    let render = |file: &str, extra: &[&str], out: &str| {
        let mut args = vec!["render", "--mesh", file, "-v", "-o", out];
        args.extend_from_slice(&view);
        args.extend_from_slice(extra);
        let o = relief(&dir.0, &args);
        assert!(o.status.success(), "{args:?}: {}", error_line(&o));
        (
            image::open(dir.path(out)).unwrap().to_rgb8(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (supplied, log) = render("mirror.gltf", &["--technique", "normal"], "s.png");
    assert!(log.contains("supplied by the file"), "{log}");
    let (generated, log) = render(
        "mirror.gltf",
        &["--technique", "normal", "--tangents", "mikktspace"],
        "g.png",
    );
    assert!(log.contains("regenerated"), "{log}");
    let (broken, _) = render("broken.gltf", &["--technique", "normal"], "b.png");
    let (a, b, c) = (
        asymmetry(&supplied),
        asymmetry(&generated),
        asymmetry(&broken),
    );
    assert!(
        a < 0.3 && b < 0.3,
        "mirrored halves should match: supplied {a}, generated {b}"
    );
    assert!(
        c > 3.0,
        "ignoring the w sign should visibly break the mirror: {c}"
    );
    // The material's normal map took effect (a tilted map differs from a flat vertex normal).
    let (flat, _) = render("mirror.gltf", &["--technique", "flat"], "f.png");
    let d: f64 = flat
        .as_raw()
        .iter()
        .zip(supplied.as_raw())
        .map(|(x, y)| x.abs_diff(*y) as f64)
        .sum::<f64>()
        / flat.as_raw().len() as f64;
    assert!(d > 2.0, "normal map had no effect: {d}");
}

#[test]
fn gltf_rotated_and_scaled_nodes_light_like_the_same_geometry_built_in() {
    use glam::{Mat4, Vec3};
    use relief_core::{tangent, Mesh, TangentMethod};
    let dir = Dir::new("gltfnodes");
    let view = [
        "--technique",
        "normal",
        "--eye",
        "0,1.3,1.7",
        "--target",
        "0,0,0",
        "--light",
        "0.5,0.8,0.4",
        "--size",
        "96x64",
        "--msaa",
        "1",
    ];
    let render = |mesh: &str, out: &str| {
        let mut args = vec!["render", "--mesh", mesh, "-o", out];
        args.extend_from_slice(&view);
        let o = relief(&dir.0, &args);
        assert!(o.status.success(), "{args:?}: {}", error_line(&o));
        image::open(dir.path(out)).unwrap().to_rgb8()
    };
    let reference = render("quad", "ref.png");
    // The quad stood up in the XY plane (facing +Z) under a node turned -90° about X: the same
    // surface as the built-in quad, so the same picture (bricks, generated tangents).
    let mut standing = Mesh::quad();
    standing.transform(Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2));
    tangent::generate(&mut standing, TangentMethod::MikkTSpace);
    let rot = Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2).to_cols_array();
    std::fs::write(
        dir.path("rot.gltf"),
        mesh_gltf(&standing, false, Some(rot), false),
    )
    .unwrap();
    let mean = |a: &image::RgbImage, b: &image::RgbImage| {
        a.as_raw()
            .iter()
            .zip(b.as_raw())
            .map(|(x, y)| x.abs_diff(*y) as f64)
            .sum::<f64>()
            / a.as_raw().len() as f64
    };
    let d = mean(&render("rot.gltf", "rot.png"), &reference);
    assert!(d < 0.5, "rotated node: mean difference {d}");
    // A node with a non-uniform scale between two turns, over a quad pre-transformed by
    // its inverse: the world geometry is the built-in quad again, but its normals come out right
    // only through the inverse-transpose (the matrix itself would tilt them).
    let m = Mat4::from_rotation_z(0.52)
        * Mat4::from_scale(Vec3::new(0.5, 3.0, 2.0))
        * Mat4::from_rotation_x(0.3);
    let mut pre = Mesh::quad();
    pre.transform(m.inverse());
    // The pre-image's normal, computed here independently: (M⁻¹)⁻ᵀ = Mᵀ.
    let n0 = (glam::Mat3::from_mat4(m).transpose() * Vec3::Y).normalize();
    pre.normals = vec![n0; pre.normals.len()];
    tangent::generate(&mut pre, TangentMethod::MikkTSpace);
    std::fs::write(
        dir.path("scale.gltf"),
        mesh_gltf(&pre, false, Some(m.to_cols_array()), false),
    )
    .unwrap();
    let d = mean(&render("scale.gltf", "scale.png"), &reference);
    assert!(d < 0.5, "scaled node: mean difference {d}");
}

#[test]
fn gltf_base_colour_reads_its_own_texcoord_set() {
    use relief_core::{tangent, Mesh, TangentMethod};
    // The built-in quad with TEXCOORD_0 as usual and TEXCOORD_1 mirrored in u; the base colour
    // (left half red, right half green) names set 1, the flat normal map set 0.
    let mut m = Mesh::quad();
    tangent::generate(&mut m, TangentMethod::MikkTSpace);
    let (prim, geometry) = gltf_geometry(
        &[
            base_attributes(&m),
            vec![(
                "TEXCOORD_1",
                "VEC2",
                flat(m.uvs.iter().map(|u| [1.0 - u.x, u.y])),
            )],
        ]
        .concat(),
        &m.indices,
    );
    let colour = png_b64(image::RgbImage::from_fn(2, 1, |x, _| {
        if x == 0 {
            image::Rgb([230, 20, 20])
        } else {
            image::Rgb([20, 230, 20])
        }
    }));
    let flat_map = png_b64(image::RgbImage::from_pixel(
        1,
        1,
        image::Rgb([128, 128, 255]),
    ));
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
 "meshes": [{{"primitives": [{{{prim}, "material": 0}}]}}],
 "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0, "texCoord": 1}}}}, "normalTexture": {{"index": 1, "texCoord": 0}}}}],
 "samplers": [{{"magFilter": 9728, "minFilter": 9728}}],
 "textures": [{{"source": 0}}, {{"source": 1}}],
 "images": [{{"uri": "data:image/png;base64,{colour}"}}, {{"uri": "data:image/png;base64,{flat_map}"}}],
 {geometry}}}"#
    );
    let dir = Dir::new("gltfuv1");
    std::fs::write(dir.path("two.gltf"), json).unwrap();
    let o = relief(
        &dir.0,
        &[
            "render",
            "--mesh",
            "two.gltf",
            "--technique",
            "normal",
            "--eye",
            "0,2.5,0.01",
            "--target",
            "0,0,0",
            "--light",
            "0,2,0@4",
            "--size",
            "64x64",
            "--msaa",
            "1",
            "-o",
            "o.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let img = image::open(dir.path("o.png")).unwrap().to_rgb8();
    // Seen from above, the quad's left (u = 0 in set 0) shows set 1's u = 1: green.
    let left = img.get_pixel(20, 32).0;
    let right = img.get_pixel(44, 32).0;
    assert!(
        left[1] as i32 > left[0] as i32 + 40,
        "left should be green: {left:?}"
    );
    assert!(
        right[0] as i32 > right[1] as i32 + 40,
        "right should be red: {right:?}"
    );
}

#[test]
fn gltf_with_two_materials_draws_each_with_its_own() {
    let json = two_material_gltf();
    let dir = Dir::new("gltf2mat");
    std::fs::write(dir.path("two.gltf"), json).unwrap();
    let args = [
        &["render"],
        &TWO_MATERIAL_VIEW[..],
        &["--size", "96x64", "--msaa", "1", "-v", "-o", "o.png"],
    ]
    .concat();
    let o = relief(&dir.0, &args);
    assert!(o.status.success(), "{}", error_line(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("2 materials"));
    let img = image::open(dir.path("o.png")).unwrap().to_rgb8();
    assert_red_left_green_right(&img);
    // --height adds a height map to each of its materials (glTF has none): the colours stay,
    // and the relief shows (a ramp: the traced depth varies across each quad).
    image::GrayImage::from_fn(32, 32, |x, _| image::Luma([(x * 8) as u8]))
        .save(dir.path("ramp.png"))
        .unwrap();
    let base = [
        &["render"],
        &TWO_MATERIAL_VIEW[..],
        &["--size", "96x64", "--msaa", "1"],
    ]
    .concat();
    let with_height = [&base[..], &["--height", "ramp.png", "-v"]].concat();
    let o = relief(&dir.0, &[&with_height[..], &["-o", "h.png"]].concat());
    assert!(o.status.success(), "{}", error_line(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("height map ramp.png added").count(), 2, "{err}");
    assert!(!err.contains("flat height map"), "{err}");
    assert_red_left_green_right(&image::open(dir.path("h.png")).unwrap().to_rgb8());
    // (Traced with exact instead of the view's normal mapping.)
    let depth: Vec<&str> = [&with_height[..], &["--debug", "depth", "-o", "d.png"]]
        .concat()
        .into_iter()
        .map(|a| if a == "normal" { "exact" } else { a })
        .collect();
    assert!(relief(&dir.0, &depth).status.success());
    let d = image::open(dir.path("d.png")).unwrap().to_luma8();
    let (w, h) = (d.width(), d.height());
    let row: Vec<u8> = (w / 8..w * 3 / 8)
        .map(|x| d.get_pixel(x, h / 2).0[0])
        .collect();
    let spread = row.iter().max().unwrap() - row.iter().min().unwrap();
    assert!(spread > 20, "depth across the left quad: {row:?}");
}

#[test]
fn a_depth_map_or_a_wrong_green_convention_is_warned_about_and_can_be_fixed() {
    let dir = Dir::new("depth-map");
    // A tiling 16-bit relief that varies along both axes, and its depth map (65535 - h).
    let n = 64u32;
    let tau = std::f32::consts::TAU;
    let field = |x: u32, y: u32| {
        let (u, v) = (x as f32 / n as f32, y as f32 / n as f32);
        0.5 + 0.2 * (tau * (u + 2.0 * v)).sin() + 0.15 * (tau * 3.0 * u).cos() * (tau * v).sin()
    };
    let level = |x, y| (field(x, y) * 65535.0).round() as u16;
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(n, n, |x, y| image::Luma([level(x, y)]))
        .save(dir.path("wall_height.png"))
        .unwrap();
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(n, n, |x, y| {
        image::Luma([65535 - level(x, y)])
    })
    .save(dir.path("wall_depth.png"))
    .unwrap();
    let run = |args: &[&str]| {
        let o = relief(&dir.0, args);
        assert!(o.status.success(), "{args:?}: {}", error_line(&o));
        (
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    for (out, y) in [("wall_normal.png", "up"), ("wall_normal_dx.png", "down")] {
        run(&[
            "texture",
            "normal-from-height",
            "wall_height.png",
            "-o",
            out,
            "--normal-y",
            y,
        ]);
    }
    // Derived from the depth map with --invert-height: the same normals as from the heights.
    run(&[
        "texture",
        "normal-from-height",
        "wall_depth.png",
        "--invert-height",
        "-o",
        "from_depth.png",
    ]);
    let from_depth = image::open(dir.path("from_depth.png")).unwrap().to_rgb8();
    let from_height = image::open(dir.path("wall_normal.png")).unwrap().to_rgb8();
    assert!(mean_diff(&from_depth, &from_height) < 0.05);

    // The traced depth shows the relief itself, whatever the lighting.
    let render = |extra: &[&str], out: &str| {
        let mut args = vec![
            "render", "--size", "160x90", "--msaa", "1", "--debug", "depth", "-o", out,
        ];
        args.extend_from_slice(extra);
        let (_, err) = run(&args);
        (image::open(dir.path(out)).unwrap().to_rgb8(), err)
    };
    let maps = |h: &'static str, nrm: &'static str| ["--height", h, "--normal", nrm];
    let (good, err) = render(&maps("wall_height.png", "wall_normal.png"), "good.png");
    assert!(!err.contains("warning") && !err.contains("note"), "{err}");
    // At four times the height scale the normals were derived at, the note gives that scale.
    let mut args = maps("wall_height.png", "wall_normal.png").to_vec();
    args.extend(["--height-scale", "0.2"]);
    let (_, err) = render(&args, "deep.png");
    let implied = number_after(&err, "slopes match --height-scale ");
    assert!((implied / 0.05 - 1.0).abs() < 0.05, "{implied}");
    // The depth map as given: warned about, and the relief comes out inside out.
    let (wrong, err) = render(&maps("wall_depth.png", "wall_normal.png"), "wrong.png");
    assert!(
        err.contains("wall_depth.png looks inverted") && err.contains("pass --invert-height"),
        "{err}"
    );
    assert!(
        mean_diff(&wrong, &good) > 10.0,
        "{}",
        mean_diff(&wrong, &good)
    );
    // With --invert-height: no warning, and the render of the true height map.
    let mut args = maps("wall_depth.png", "wall_normal.png").to_vec();
    args.push("--invert-height");
    let (fixed, err) = render(&args, "fixed.png");
    assert!(!err.contains("warning"), "{err}");
    assert!(mean_diff(&fixed, &good) < 0.1);
    // --invert-height on a true height map is warned about the other way.
    let mut args = maps("wall_height.png", "wall_normal.png").to_vec();
    args.push("--invert-height");
    let (_, err) = render(&args, "twice.png");
    assert!(err.contains("drop --invert-height"), "{err}");
    // A DirectX normal map read as OpenGL: the green channel is named, not the height.
    let (_, err) = render(&maps("wall_height.png", "wall_normal_dx.png"), "dx.png");
    assert!(
        err.contains("green channel disagrees") && err.contains("--normal-y down"),
        "{err}"
    );
    assert!(!err.contains("inverted"), "{err}");
    let mut args = maps("wall_height.png", "wall_normal_dx.png").to_vec();
    args.extend(["--normal-y", "down"]);
    let (_, err) = render(&args, "dx_fixed.png");
    assert!(!err.contains("warning"), "{err}");
    // `texture check --height` says the same.
    let (out, _) = run(&[
        "texture",
        "check",
        "wall_normal.png",
        "--height",
        "wall_depth.png",
    ]);
    assert!(
        out.contains("inverted") && out.contains("--invert-height"),
        "{out}"
    );
    let (out, _) = run(&[
        "texture",
        "check",
        "wall_normal.png",
        "--height",
        "wall_height.png",
    ]);
    assert!(
        out.contains("agrees with the normal map read as Y up"),
        "{out}"
    );
    let implied = number_after(&out, "at --height-scale ");
    assert!((implied / 0.05 - 1.0).abs() < 0.05, "{out}");
    // A bad height file is named.
    must_fail(
        &dir,
        &[
            "texture",
            "check",
            "wall_normal.png",
            "--height",
            "missing.png",
        ],
        &["missing.png", "not found"],
    );
}

#[test]
fn a_normal_maps_alpha_is_its_height_map_unless_told_otherwise() {
    let dir = Dir::new("alpha-height");
    let n = 64u32;
    let tau = std::f32::consts::TAU;
    let level = |x: u32, y: u32| {
        let (u, v) = (x as f32 / n as f32, y as f32 / n as f32);
        let h = 0.5 + 0.2 * (tau * (u + 2.0 * v)).sin() + 0.15 * (tau * 3.0 * u).cos();
        (h * 255.0).round() as u8
    };
    image::GrayImage::from_fn(n, n, |x, y| image::Luma([level(x, y)]))
        .save(dir.path("h.png"))
        .unwrap();
    let run = |args: &[&str]| {
        let o = relief(&dir.0, args);
        assert!(o.status.success(), "{args:?}: {}", error_line(&o));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    run(&["texture", "normal-from-height", "h.png", "-o", "n.png"]);
    // The packing of Tatarchuk's POM samples: normal in RGB, height in alpha; and the same with
    // a depth map in alpha.
    let rgb = image::open(dir.path("n.png")).unwrap().to_rgb8();
    for (name, depth) in [("nh.png", false), ("nd.png", true)] {
        image::RgbaImage::from_fn(n, n, |x, y| {
            let [r, g, b] = rgb.get_pixel(x, y).0;
            let h = level(x, y);
            image::Rgba([r, g, b, if depth { 255 - h } else { h }])
        })
        .save(dir.path(name))
        .unwrap();
    }
    let render = |extra: &[&str], out: &str| {
        let mut args = vec![
            "render", "--size", "160x90", "--msaa", "1", "--debug", "depth", "-o", out,
        ];
        args.extend_from_slice(extra);
        let err = run(&args);
        (image::open(dir.path(out)).unwrap().to_rgb8(), err)
    };
    let (separate, _) = render(&["--normal", "n.png", "--height", "h.png"], "a.png");
    let (packed, err) = render(&["--normal", "nh.png"], "b.png");
    assert!(
        err.contains("height map: the alpha channel of nh.png"),
        "{err}"
    );
    assert!(!err.contains("warning"), "{err}");
    assert!(mean_diff(&packed, &separate) < 0.1);
    // Told to ignore it: no relief, and the note says so.
    let (ignored, err) = render(&["--normal", "nh.png", "--normal-alpha", "ignore"], "c.png");
    assert!(err.contains("flat height map"), "{err}");
    assert!(mean_diff(&ignored, &separate) > 10.0);
    // A depth map packed in alpha is caught like a separate one.
    let (_, err) = render(&["--normal", "nd.png"], "d.png");
    assert!(
        err.contains("the alpha channel of nd.png looks inverted")
            && err.contains("--invert-height"),
        "{err}"
    );
    let (fixed, err) = render(&["--normal", "nd.png", "--invert-height"], "e.png");
    assert!(!err.contains("warning"), "{err}");
    assert!(mean_diff(&fixed, &separate) < 0.5);
    must_fail(
        &dir,
        &["render", "--normal-alpha", "roughness"],
        &["roughness"],
    );
    // A gloss-like mask in alpha does not follow the slopes: not taken unless forced.
    image::RgbaImage::from_fn(n, n, |x, y| {
        let [r, g, b] = rgb.get_pixel(x, y).0;
        image::Rgba([r, g, b, ((x * 7919 + y * 104729) % 251) as u8])
    })
    .save(dir.path("ngloss.png"))
    .unwrap();
    let (_, err) = render(&["--normal", "ngloss.png"], "f.png");
    assert!(
        err.contains("alpha channel of ngloss.png varies but does not follow its slopes")
            && err.contains("flat height map"),
        "{err}"
    );
    let (_, err) = render(
        &["--normal", "ngloss.png", "--normal-alpha", "height"],
        "g.png",
    );
    assert!(
        err.contains("height map: the alpha channel of ngloss.png"),
        "{err}"
    );
    // `texture pack-height` writes that layout: the same pixels as packed by hand above.
    run(&[
        "texture",
        "pack-height",
        "n.png",
        "h.png",
        "-o",
        "packed.png",
    ]);
    let ours = image::open(dir.path("packed.png")).unwrap().to_rgba8();
    assert_eq!(ours, image::open(dir.path("nh.png")).unwrap().to_rgba8());
    run(&[
        "texture",
        "pack-height",
        "n.png",
        "h.png",
        "--invert-height",
        "-o",
        "packed_d.png",
    ]);
    let ours = image::open(dir.path("packed_d.png")).unwrap().to_rgba8();
    assert_eq!(ours, image::open(dir.path("nd.png")).unwrap().to_rgba8());
    // Bad inputs: sizes that differ, an RG normal map, a colour image as the height.
    image::GrayImage::new(32, 32)
        .save(dir.path("small.png"))
        .unwrap();
    image::GrayAlphaImage::new(64, 64)
        .save(dir.path("rg.png"))
        .unwrap();
    must_fail(
        &dir,
        &[
            "texture",
            "pack-height",
            "n.png",
            "small.png",
            "-o",
            "x.png",
        ],
        &["small.png", "32x32", "64x64"],
    );
    must_fail(
        &dir,
        &["texture", "pack-height", "rg.png", "h.png", "-o", "x.png"],
        &["rg.png", "RG"],
    );
    must_fail(
        &dir,
        &["texture", "pack-height", "n.png", "n.png", "-o", "x.png"],
        &["n.png", "colour image"],
    );
    must_fail(
        &dir,
        &["texture", "pack-height", "n.png", "h.png", "-o", "h.png"],
        &["h.png", "input"],
    );
}

#[test]
fn a_gltfs_normal_texture_is_checked_against_an_added_height_map() {
    let dir = Dir::new("gltf-depth");
    // A quad whose embedded normal texture is derived from a relief; beside it that relief's
    // height map and its depth map.
    let n = 32u32;
    let tau = std::f32::consts::TAU;
    let field = relief_core::HeightMap::new(n, n, |x, y| {
        let (u, v) = (x as f32 / n as f32, y as f32 / n as f32);
        0.5 + 0.2 * (tau * (u + 2.0 * v)).sin() + 0.15 * (tau * 3.0 * u).cos() * (tau * v).sin()
    });
    let normals = field.to_normal_map(0.05 * n as f32, relief_core::Border::Wrap);
    let rgb: Vec<u8> = normals
        .encode_rgba8(relief_core::NormalY::Up)
        .chunks(4)
        .flat_map(|c| [c[0], c[1], c[2]])
        .collect();
    let png = png_b64(image::RgbImage::from_raw(n, n, rgb).unwrap());
    let quad = relief_core::Mesh::quad();
    let (prim, geometry) = gltf_geometry(&base_attributes(&quad), &quad.indices);
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
 "meshes": [{{"primitives": [{{{prim}, "material": 0}}]}}],
 "materials": [{{"name": "wall", "normalTexture": {{"index": 0}}}}],
 "textures": [{{"source": 0}}], "images": [{{"uri": "data:image/png;base64,{png}"}}],
 {geometry}}}"#
    );
    std::fs::write(dir.path("wall.gltf"), json).unwrap();
    let levels = field.to_luma16();
    for (name, depth) in [("h.png", false), ("d.png", true)] {
        let data: Vec<u16> = levels
            .iter()
            .map(|&l| if depth { 65535 - l } else { l })
            .collect();
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(n, n, data)
            .unwrap()
            .save(dir.path(name))
            .unwrap();
    }
    let run = |extra: &[&str]| {
        let args = [
            &[
                "render",
                "--mesh",
                "wall.gltf",
                "--size",
                "64x48",
                "-o",
                "o.png",
            ][..],
            extra,
        ]
        .concat();
        let o = relief(&dir.0, &args);
        assert!(o.status.success(), "{}", error_line(&o));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = run(&["--height", "h.png"]);
    assert!(!err.contains("warning"), "{err}");
    let err = run(&["--height", "d.png"]);
    assert!(
        err.contains("height map d.png looks inverted against normal map")
            && err.contains("wall.gltf's normalTexture (material wall)"),
        "{err}"
    );
    let err = run(&["--height", "d.png", "--invert-height"]);
    assert!(!err.contains("warning"), "{err}");
    // --normal-y down flips the glTF's normal texture: its green then disagrees with the relief.
    let err = run(&["--height", "h.png", "--normal-y", "down"]);
    assert!(
        err.contains("green channel disagrees") && err.contains("--normal-y up"),
        "{err}"
    );
}

#[test]
fn an_mtls_pr_and_pm_are_its_ggx_factors() {
    let dir = Dir::new("mtl-pbr");
    image::RgbImage::from_pixel(8, 8, image::Rgb([200, 180, 160]))
        .save(dir.path("a.png"))
        .unwrap();
    std::fs::write(dir.path("quad.obj"), MTL_QUAD_OBJ).unwrap();
    // No lobe, no sky: a metal is black, a dielectric its albedo's Lambert picture.
    let render = |mtl: &str, extra: &[&str]| {
        std::fs::write(dir.path("m.mtl"), format!("newmtl g\nmap_Kd a.png\n{mtl}")).unwrap();
        let mut args = vec![
            "render",
            "--mesh",
            "quad.obj",
            "--brdf",
            "ggx",
            "--specular",
            "0",
            "--ambient",
            "0",
            "--env",
            "none",
            "--technique",
            "normal",
            "--size",
            "64x48",
            "-v",
            "-o",
            "o.png",
        ];
        args.extend_from_slice(extra);
        let o = relief(&dir.0, &args);
        assert!(o.status.success(), "{mtl}: {}", error_line(&o));
        let img = image::open(dir.path("o.png")).unwrap().to_rgb8();
        (
            img.get_pixel(32, 30).0,
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (metal, log) = render("Pm 1\n", &[]);
    assert_eq!(metal, [0, 0, 0], "Pm 1 is not a metal");
    assert!(
        log.contains("Pm 1 -> metallic factor (from the MTL)"),
        "{log}"
    );
    let (plain, _) = render("", &[]);
    assert!(plain[0] > 60, "no Pm: not the albedo's picture: {plain:?}");
    // --metallic replaces the MTL's factor, as a glTF's.
    let (given, _) = render("Pm 1\n", &["--metallic", "0"]);
    assert_eq!(given, plain, "--metallic does not replace the MTL's Pm");
    // Half metal: half the diffuse part (in linear light).
    let (half, _) = render("Pm 0.5\n", &[]);
    let lin = |c: u8| ((c as f64 / 255.0 + 0.055) / 1.055).powf(2.4);
    assert!(
        (lin(half[0]) / lin(plain[0]) - 0.5).abs() < 0.03,
        "Pm 0.5: {half:?} against {plain:?}"
    );
    std::fs::write(dir.path("m.mtl"), "newmtl g\nmap_Kd a.png\nPr shiny\n").unwrap();
    must_fail(
        &dir,
        &["render", "--mesh", "quad.obj"],
        &["m.mtl", "Pr", "shiny", "0..=1"],
    );
}

#[test]
fn tiff_maps_render_as_their_png_twins() {
    let dir = Dir::new("tiff");
    let o = relief(&dir.0, &["texture", "export", "dunes:64", "--out", "set"]);
    assert!(o.status.success(), "{}", error_line(&o));
    let set = |f: &str| dir.path("set").join(f);
    for (png, tif) in [
        ("dunes_height.png", "h.tif"),
        ("dunes_normal.png", "n.tif"),
        ("dunes_albedo.png", "a.tif"),
    ] {
        image::open(set(png)).unwrap().save(dir.path(tif)).unwrap();
    }
    let render = |args: &[&str], out: &str| {
        let mut all = vec!["render", "--size", "96x64", "-o", out];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        image::open(dir.path(out)).unwrap().to_rgb8()
    };
    let (h, n, a) = (
        set("dunes_height.png"),
        set("dunes_normal.png"),
        set("dunes_albedo.png"),
    );
    let png = render(
        &[
            "--height",
            h.to_str().unwrap(),
            "--normal",
            n.to_str().unwrap(),
            "--albedo",
            a.to_str().unwrap(),
        ],
        "p.png",
    );
    let tif = render(
        &[
            "--height", "h.tif", "--normal", "n.tif", "--albedo", "a.tif",
        ],
        "t.png",
    );
    assert_eq!(mean_diff(&png, &tif), 0.0);
    // A folder of TIFFs is a texture set too.
    std::fs::create_dir_all(dir.path("tifs")).unwrap();
    for (from, to) in [
        ("h.tif", "dunes_height.tif"),
        ("n.tif", "dunes_normal.tiff"),
        ("a.tif", "dunes_albedo.tif"),
    ] {
        std::fs::copy(dir.path(from), dir.path("tifs").join(to)).unwrap();
    }
    let folder = render(&["--material", "tifs"], "f.png");
    assert_eq!(mean_diff(&png, &folder), 0.0);
}
