//! `--add` objects: plain colours, built-in materials, mesh files, depth offset and shadows.

use super::*;

#[test]
fn added_objects_in_a_plain_colour_need_no_texture_coordinates() {
    // A triangle without `vt` (OBJ) and a quad without TEXCOORD_0 whose material is a colour
    // (glTF): as objects drawn in a colour they need none; in a material with maps, or as the
    // relief mesh under maps that replace the file's material (or `--mapping uv`), they are
    // refused.
    let dir = Dir::new("adduv");
    std::fs::write(
        dir.path("bare.obj"),
        "v -2 0.4 -2\nv 2 0.4 -2\nv 0 0.4 2\nf 1 3 2\n",
    )
    .unwrap();
    let quad = relief_core::Mesh::quad();
    let attrs: Vec<_> = base_attributes(&quad)
        .into_iter()
        .filter(|(name, _, _)| *name != "TEXCOORD_0")
        .collect();
    let (prim, geometry) = gltf_geometry(&attrs, &quad.indices);
    std::fs::write(
        dir.path("bare.gltf"),
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}],
 "nodes": [{{"mesh": 0}}], "meshes": [{{"primitives": [{{{prim}, "material": 0}}]}}],
 "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.05, 0.1, 0.9, 1]}}}}],
 {geometry}}}"#
        ),
    )
    .unwrap();
    let render = |add: &str| {
        let args = [
            "render", "--eye", "0,3,0.01", "--target", "0,0,0", "--size", "64x64", "--msaa", "1",
            "--add", add, "-o", "o.png",
        ];
        let o = relief(&dir.0, &args);
        assert!(o.status.success(), "{add}: {}", error_line(&o));
        image::open(dir.path("o.png")).unwrap().to_rgb8()
    };
    // The triangle covers the middle, blue; the glTF's quad (2 wide at 0.4 scale 0.5) too.
    let tri = render("bare.obj:2040ff");
    assert!(blue_pixels(&tri) > 300, "{} blue pixels", blue_pixels(&tri));
    let gltf = render("bare.gltf@0,0.4,0*0.5");
    assert!(
        blue_pixels(&gltf) > 300,
        "{} blue pixels",
        blue_pixels(&gltf)
    );
    must_fail(
        &dir,
        &["render", "--mesh", "bare.obj", "--mapping", "uv"],
        &["bare.obj", "vt", "UVs"],
    );
    must_fail(
        &dir,
        &["render", "--add", "bare.obj:noise"],
        &["bare.obj", "vt", "UVs"],
    );
    must_fail(
        &dir,
        &["render", "--mesh", "bare.gltf", "--material", "bricks"],
        &["bare.gltf", "TEXCOORD_0"],
    );
}

#[test]
fn added_objects_take_a_built_in_material_and_trace_its_relief() {
    // A cube seen from above, its top face filling the middle of the view: in the `depth` view
    // (traced depth below each polygon, white at the top) a plain cube is white, one in the
    // noise material varies.
    let dir = Dir::new("addbuiltin");
    let depth = |add: &str, out: &str, more: &[&str]| {
        let args = [
            "render", "--eye", "0,3,0.01", "--target", "0,0,0", "--size", "64x64", "--msaa", "1",
            "--debug", "depth", "--add", add, "-o", out,
        ];
        let o = relief(&dir.0, &[&args[..], more].concat());
        assert!(o.status.success(), "{add}: {}", error_line(&o));
        let img = image::open(dir.path(out)).unwrap().to_luma8();
        (24..40)
            .flat_map(|y| (24..40).map(move |x| (x, y)))
            .map(|(x, y)| img.get_pixel(x, y).0[0])
            .collect::<Vec<u8>>()
    };
    let plain = depth("cube@0,0.4,0*0.6", "plain.png", &[]);
    assert!(
        plain.iter().all(|&v| v > 245),
        "a plain cube's top: {plain:?}"
    );
    let noise = depth("cube:noise@0,0.4,0*0.6", "noise.png", &[]);
    let (lo, hi) = (noise.iter().min().unwrap(), noise.iter().max().unwrap());
    assert!(hi - lo > 60, "the noise cube's top spans {lo}..{hi}");
    // --uv-scale tiles the relief mesh's material, not the object's own.
    let tiled = depth("cube:noise@0,0.4,0*0.6", "tiled.png", &["--uv-scale", "4"]);
    assert_eq!(tiled, noise, "the object's relief under --uv-scale 4");
    // A file's geometry takes it too.
    std::fs::write(
        dir.path("tri.obj"),
        "v -2 0.4 -2\nv 2 0.4 -2\nv 0 0.4 2\nvt 0 0\nvt 1 0\nvt 0.5 1\nf 1/1 3/3 2/2\n",
    )
    .unwrap();
    let tri = depth("tri.obj:steps*1", "tri.png", &[]);
    let (lo, hi) = (tri.iter().min().unwrap(), tri.iter().max().unwrap());
    assert!(hi - lo > 60, "the stepped triangle spans {lo}..{hi}");
    must_fail(
        &dir,
        &["render", "--add", "cube:gravel"],
        &[
            "gravel",
            "RRGGBB",
            "bricks, steps, dunes, noise",
            "texture-set folder",
        ],
    );
    // A texture-set folder, its roles guessed from the names as for --material: its height
    // map's relief is traced on the object, its albedo lights it.
    std::fs::create_dir_all(dir.path("rock")).unwrap();
    image::GrayImage::from_fn(64, 64, |x, y| {
        image::Luma([(((x / 8 + y / 8) % 2) * 255) as u8])
    })
    .save(dir.path("rock/rock_height.png"))
    .unwrap();
    image::RgbImage::from_pixel(4, 4, image::Rgb([230, 30, 20]))
        .save(dir.path("rock/rock_albedo.png"))
        .unwrap();
    let rock = depth("cube:rock@0,0.4,0*0.6", "rock.png", &[]);
    let (lo, hi) = (rock.iter().min().unwrap(), rock.iter().max().unwrap());
    assert!(hi - lo > 60, "the folder's cube top spans {lo}..{hi}");
    let o = relief(
        &dir.0,
        &[
            "render",
            "--eye",
            "0,3,0.01",
            "--target",
            "0,0,0",
            "--size",
            "64x64",
            "--add",
            "cube:rock@0,0.4,0*0.6",
            "--ambient",
            "1",
            "--light",
            "dir:0,1,0@0",
            "-o",
            "lit.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let lit = image::open(dir.path("lit.png")).unwrap().to_rgb8();
    let [r, g, b] = lit.get_pixel(32, 32).0;
    assert!(
        r > 150 && g < 80 && b < 80,
        "the folder's albedo: {r},{g},{b}"
    );
    // Its files are inputs: never overwritten.
    must_fail(
        &dir,
        &["render", "--add", "cube:rock", "-o", "rock/rock_albedo.png"],
        &["also an input"],
    );
    // A folder without maps is named, with the object.
    std::fs::create_dir_all(dir.path("empty")).unwrap();
    must_fail(
        &dir,
        &["render", "--add", "cube:empty"],
        &["--add 1 (cube)", "empty"],
    );
}

#[test]
fn added_mesh_files_keep_their_own_materials_unless_given_a_colour() {
    let dir = Dir::new("addmat");
    std::fs::write(dir.path("two.gltf"), two_material_gltf()).unwrap();
    // Under the props a blue floor, so that neither of their colours can come from it.
    image::RgbImage::from_pixel(4, 4, image::Rgb([20, 40, 230]))
        .save(dir.path("blue.png"))
        .unwrap();
    std::fs::create_dir_all(dir.path("tex")).unwrap();
    image::RgbImage::from_pixel(4, 4, image::Rgb([240, 200, 10]))
        .save(dir.path("tex/yellow.png"))
        .unwrap();
    std::fs::write(dir.path("m.mtl"), "newmtl y\nmap_Kd tex/yellow.png\n").unwrap();
    // A square (its corners at ±1 in x and z) textured by its MTL.
    std::fs::write(
        dir.path("sq.obj"),
        "mtllib m.mtl\nv -1 0 1\nv 1 0 1\nv 1 0 -1\nv -1 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         vn 0 1 0\nusemtl y\nf 1/1/1 2/2/1 3/3/1 4/4/1\n",
    )
    .unwrap();
    // From above, the glTF's two quads (centres at x = ±1.05, 2 wide) scaled 0.9 to lie at a
    // quarter and three quarters of the view's width, 0.3 above the floor.
    let render = |add: &str, out: &str| {
        let args = [
            "render",
            "--albedo",
            "blue.png",
            "--technique",
            "normal",
            "--eye",
            "0,4,0.01",
            "--target",
            "0,0,0",
            "--light",
            "0,3,1@12",
            "--size",
            "96x64",
            "--msaa",
            "1",
            "--add",
            add,
            "-o",
            out,
        ];
        let o = relief(&dir.0, &args);
        assert!(o.status.success(), "{add}: {}", error_line(&o));
        image::open(dir.path(out)).unwrap().to_rgb8()
    };
    assert_red_left_green_right(&render("two.gltf@0,0.3,0*0.9", "own.png"));
    // -v names each part and its maps.
    let o = relief(
        &dir.0,
        &[
            "render",
            "--add",
            "two.gltf",
            "--add",
            "cube:steps",
            "-v",
            "--size",
            "16x16",
            "-o",
            "v.png",
        ],
    );
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{}", error_line(&o));
    for want in [
        "object --add 1 (two.gltf), material 1 of 2: 1×1 albedo",
        "object --add 1 (two.gltf), material 2 of 2:",
        "object --add 2 (cube), steps: 256×256 albedo, 256×256 normal map, 256×256 height map; 12 triangles",
    ] {
        assert!(log.contains(want), "{want}: {log}");
    }
    // Given a colour, its geometry alone in that colour: the same grey on both quads.
    let img = render("two.gltf:c8c8c8@0,0.3,0*0.9", "grey.png");
    let (w, h) = (img.width(), img.height());
    for x in [w * 7 / 24, w * 17 / 24] {
        let p = img.get_pixel(x, h / 2).0;
        let (lo, hi) = (p.iter().min().unwrap(), p.iter().max().unwrap());
        assert!(hi - lo < 12 && *lo > 60, "a grey quad at x = {x}: {p:?}");
    }
    // An OBJ keeps its MTL's texture: yellow (red and green well above blue) in the middle.
    let p = render("sq.obj@0,0.3,0*0.5", "obj.png")
        .get_pixel(w / 2, h / 2)
        .0;
    assert!(
        p[0] as i32 > p[2] as i32 + 60 && p[1] as i32 > p[2] as i32 + 60,
        "the OBJ's yellow texture: {p:?}"
    );
    let p = render("sq.obj:c8c8c8@0,0.3,0*0.5", "objgrey.png")
        .get_pixel(w / 2, h / 2)
        .0;
    assert!(p[0].abs_diff(p[2]) < 12, "the OBJ in grey: {p:?}");
    // Its material library broken: the object is named, and the way to draw it without.
    std::fs::write(dir.path("m.mtl"), "newmtl y\nmap_Kd tex/gone.png\n").unwrap();
    must_fail(
        &dir,
        &["render", "--add", "sq.obj"],
        &["--add 1 (sq.obj)", "gone.png", "sq.obj:RRGGBB"],
    );
}

#[test]
fn added_objects_meet_the_relief_where_depth_offset_puts_it() {
    let dir = Dir::new("props");
    let render = |args: &[&str]| {
        let mut all = vec!["render", "--size", "160x96", "--msaa", "1", "-o", "p.png"];
        if !args.contains(&"--height-scale") {
            all.extend(["--height-scale", "0.1"]);
        }
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        image::open(dir.path("p.png")).unwrap().to_rgb8()
    };
    // The cube's pixels: blue, where the bricks are red and the mortar grey.
    let blue = blue_pixels;
    let cube = ["--add", "cube:2040ff@0.1,0,0.2*0.3"];
    let plain = blue(&render(&cube));
    // With the traced depth written, the cube shows below the polygon down to the relief
    // (into the mortar): more of it.
    let offset = blue(&render(&[&cube[..], &["--depth-offset"]].concat()));
    eprintln!("cube pixels {plain} without depth offset, {offset} with");
    assert!(
        plain > 200 && offset > plain + 20,
        "cube pixels {plain} without depth offset, {offset} with"
    );
    // Without relief there is nothing below the polygon to show.
    let flat = |o: &[&str]| blue(&render(&[&cube[..], &["--height-scale", "0"], o].concat()));
    // (Up to the rounding of a depth recomputed in the fragment shader, along the cube's edge;
    // under MSAA a written depth is one per pixel, not per sample, so more edge pixels differ.)
    let (a, b) = (flat(&[]), flat(&["--depth-offset"]));
    assert!(
        a.abs_diff(b) <= 5,
        "flat: {a} cube pixels without depth offset, {b} with"
    );
    // Where it is put and how big.
    let centroid_x = |img: &image::RgbImage| {
        let xs: Vec<u32> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0[2] as i32 > p.0[0] as i32 + 40)
            .map(|(x, _, _)| x)
            .collect();
        xs.iter().sum::<u32>() as f64 / xs.len() as f64
    };
    let left = centroid_x(&render(&["--add", "cube:2040ff@-0.5,0,0*0.2"]));
    let right = centroid_x(&render(&["--add", "cube:2040ff@0.5,0,0*0.2"]));
    assert!(right > left + 30.0, "centroids {left} and {right}");
    let small = blue(&render(&["--add", "sphere:2040ff@0,0.3,0*0.1"]));
    let big = blue(&render(&["--add", "sphere:2040ff@0,0.3,0*0.2"]));
    assert!(
        big as f64 > 3.0 * small as f64,
        "a sphere twice as big covers {big} against {small}"
    );
    // A mesh file's geometry, at the colour given: the triangle covers the view's centre.
    std::fs::write(
        dir.path("tri.obj"),
        "v -2 0.05 -2\nv 2 0.05 -2\nv 0 0.05 2\nvt 0 0\nvt 1 0\nvt 0.5 1\nf 1/1 3/3 2/2\n",
    )
    .unwrap();
    let tri = blue(&render(&["--add", "tri.obj:2040ff*1"]));
    assert!(tri > 3000, "the OBJ's triangle covers {tri} pixels");
    must_fail(&dir, &["render", "--add", "gone.obj"], &["gone.obj"]);
    must_fail(
        &dir,
        &["render", "--add", "cone"],
        &["cone", "cube, sphere"],
    );
    must_fail(&dir, &["render", "--add", "cube:blue"], &["blue", "RRGGBB"]);
    must_fail(
        &dir,
        &["render", "--add", "cube@1,2"],
        &["cube@1,2", "X,Y,Z"],
    );
    must_fail(
        &dir,
        &["render", "--add", "cube*0"],
        &["scale", "(0, 1000]"],
    );
    must_fail(
        &dir,
        &["render", "--add", "cube", "--debug", "error"],
        &["--debug error", "--add"],
    );
}

#[test]
fn added_objects_cast_shadows_away_from_the_light() {
    let dir = Dir::new("prop-shadows");
    let render = |extra: &[&str]| {
        let mut all = vec![
            "render",
            "--size",
            "160x96",
            "--msaa",
            "1",
            "-o",
            "s.png",
            "--add",
            "cube:2040ff@0,0.4,0*0.2",
            "--light",
            "dir:1,1,0",
        ];
        all.extend_from_slice(extra);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        image::open(dir.path("s.png")).unwrap().to_rgb8()
    };
    let (on, off) = (render(&[]), render(&["--object-shadows", "off"]));
    let (mut darker, mut brighter, mut xs) = (0, 0, 0u32);
    for (i, d) in darkening(&off, &on).into_iter().enumerate() {
        if d > 15 {
            darker += 1;
            xs += i as u32 % on.width();
        } else if d < -3 {
            brighter += 1;
        }
    }
    // The light comes from +x, 45° up: the cube's shadow falls on the floor to its left, and
    // a shadow only takes light away.
    let cube_x = {
        let b: Vec<u32> = on
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0[2] as i32 > p.0[0] as i32 + 40)
            .map(|(x, _, _)| x)
            .collect();
        b.iter().sum::<u32>() as f64 / b.len().max(1) as f64
    };
    assert!(
        darker > 100 && brighter == 0,
        "{darker} pixels darker, {brighter} brighter"
    );
    let shadow_x = xs as f64 / darker as f64;
    assert!(
        shadow_x < cube_x - 10.0,
        "shadow at x {shadow_x}, cube at {cube_x}"
    );
    must_fail(
        &dir,
        &["render", "--object-shadows", "maybe"],
        &["--object-shadows", "maybe"],
    );
}
