//! Lighting options end to end: ambient, specular, GGX, emission, ambient occlusion and shadows.

use super::*;

#[test]
fn shadow_modes_show_in_the_shadow_view() {
    // A raised square on a floor, lit from low on +x: the `shadow` debug view is white where
    // the light arrives and black in the square's shadow, and white everywhere without shadows.
    let dir = Dir::new("shadows");
    image::GrayImage::from_fn(64, 64, |x, y| {
        image::Luma([if (24..40).contains(&x) && (24..40).contains(&y) {
            255
        } else {
            0
        }])
    })
    .save(dir.path("box.png"))
    .unwrap();
    let view_lit = |light: &str, mode: &[&str], out: &str| {
        let mut args = vec![
            "render",
            "--height",
            "box.png",
            "--height-scale",
            "0.1",
            "--debug",
            "shadow",
            "--light",
            light,
            "--eye",
            "0,2.2,0.01",
            "--target",
            "0,0,0",
            "--size",
            "96x96",
            "--msaa",
            "1",
            "-o",
            out,
        ];
        args.extend_from_slice(mode);
        let o = relief(&dir.0, &args);
        assert!(o.status.success(), "{args:?}: {}", error_line(&o));
        let img = image::open(dir.path(out)).unwrap().to_luma8();
        let black = img.pixels().filter(|p| p.0[0] < 10).count();
        let white = img.pixels().filter(|p| p.0[0] > 245).count();
        (black, white, img.len() - black - white, o)
    };
    let view = |mode: &[&str], out: &str| view_lit("dir:1,0.35,0", mode, out);
    for mode in [
        &["--shadows", "exact"][..],
        &["--shadows"],
        &["--shadows", "soft"],
    ] {
        let (black, white, _, _) = view(mode, "s.png");
        assert!(
            black > 200 && white > 2000,
            "{mode:?}: {black} black, {white} white"
        );
    }
    let (black, white, _, _) = view(&[], "off.png");
    assert!(
        black == 0 && white > 8000,
        "off: {black} black, {white} white"
    );
    // Exact shadows serve the marching techniques too (from the surface point they shade).
    for t in ["pom", "steep"] {
        let (black, white, _, _) = view(&["--shadows", "exact", "--technique", t], "m.png");
        assert!(
            black > 200 && white > 2000,
            "{t}: {black} black, {white} white"
        );
    }
    // A light 20° across gives exact shadows penumbrae: greys between the umbra and the light,
    // where hard shadows have an edge a pixel wide.
    let (_, _, hard_grey, _) = view(&["--shadows", "exact"], "h.png");
    let (black, white, grey, _) = view(&["--shadows", "exact", "--light-angle", "20"], "p.png");
    assert!(
        grey > 4 * hard_grey.max(50) && black > 50 && white > 2000,
        "{grey} grey (hard: {hard_grey}), {black} black, {white} white"
    );
    // A light's own angle (~DEG) gives the same, and overrides --light-angle.
    let (_, _, own, _) = view_lit("dir:1,0.35,0~20", &["--shadows", "exact"], "o.png");
    assert_eq!(own, grey);
    let exact_20 = ["--shadows", "exact", "--light-angle", "20"];
    let (_, _, hard, _) = view_lit("dir:1,0.35,0~0", &exact_20, "z.png");
    assert_eq!(hard, hard_grey);
    // A sphere light (~rRADIUS) has penumbrae too, a point light's hard shadows none.
    let (_, _, sphere, _) = view_lit("1.5,0.5,0~r0.1", &["--shadows", "exact"], "r.png");
    let (_, _, point, _) = view_lit("1.5,0.5,0", &["--shadows", "exact"], "t.png");
    assert!(
        sphere > 100 && point < sphere / 4,
        "{sphere} grey (point: {point})"
    );
    // Soft shadows have their own penumbrae: the angle is said to do nothing there.
    let (_, _, _, o) = view(&["--shadows", "soft", "--light-angle", "20"], "q.png");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("--light-angle 20 has no effect"),
        "{stderr}"
    );
    let o = relief(
        &dir.0,
        &[
            "render",
            "--height",
            "box.png",
            "--compare",
            "pom,exact",
            "--shadows",
            "exact",
            "--size",
            "64x48",
            "-o",
            "c.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
}

#[test]
fn ambient_specular_shininess_and_background_do_what_they_say() {
    let dir = Dir::new("lighting-options");
    let render = |args: &[&str]| {
        let mut all = vec!["render", "--size", "96x64", "-o", "l.png"];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        image::open(dir.path("l.png")).unwrap().to_rgb8()
    };
    let linear = |c: u8| {
        let c = c as f64 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    // The background is the colour given, exactly, where nothing is drawn.
    let img = render(&["--background", "3366cc"]);
    assert_eq!(img.get_pixel(0, 0).0, [0x33, 0x66, 0xcc]);
    // With the only light at intensity 0, what is left is ambient × albedo: linear in the
    // ambient, and of its colour.
    let dark = [
        "--light",
        "dir:0,1,0@0",
        "--background",
        "000000",
        "--technique",
        "flat",
    ];
    let sum =
        |img: &image::RgbImage, ch: usize| -> f64 { img.pixels().map(|p| linear(p.0[ch])).sum() };
    let low = render(&[&dark[..], &["--ambient", "0.1"]].concat());
    let high = render(&[&dark[..], &["--ambient", "0.2"]].concat());
    let ratio = sum(&high, 0) / sum(&low, 0);
    assert!(
        (ratio - 2.0).abs() < 0.05,
        "ambient 0.2 is {ratio}× ambient 0.1"
    );
    let red = render(&[&dark[..], &["--ambient", "ff0000@0.4"]].concat());
    assert!(sum(&red, 0) > 1.0 && sum(&red, 1) == 0.0 && sum(&red, 2) == 0.0);
    let none = render(&[&dark[..], &["--ambient", "0"]].concat());
    assert_eq!(sum(&none, 0) + sum(&none, 1) + sum(&none, 2), 0.0);
    // Specular 0 leaves the diffuse picture; the highlight it adds shrinks as the exponent
    // grows.
    let lit = ["--technique", "flat", "--light", "0.6,0.8,0.2@3"];
    let diffuse = render(&[&lit[..], &["--specular", "0"]].concat());
    let highlight = |shininess: &str| {
        let img = render(&[&lit[..], &["--specular", "1", "--shininess", shininess]].concat());
        img.pixels()
            .zip(diffuse.pixels())
            .filter(|(s, d)| s.0[1] as i32 - d.0[1] as i32 > 8)
            .count()
    };
    let (wide, mid, narrow) = (highlight("8"), highlight("48"), highlight("1000"));
    assert!(
        wide > mid && mid > narrow && narrow > 0,
        "highlight pixels at exponent 8, 48, 1000: {wide}, {mid}, {narrow}"
    );
    assert!(mean_diff(&diffuse, &render(&lit)) > 0.1);
    must_fail(&dir, &["render", "--ambient", "12"], &["ambient", "0..=10"]);
    must_fail(
        &dir,
        &["render", "--ambient", "red"],
        &["ambient colour", "RRGGBB"],
    );
    must_fail(
        &dir,
        &["render", "--shininess", "0"],
        &["shininess", "1..=10000"],
    );
    must_fail(
        &dir,
        &["render", "--specular", "-1"],
        &["specular", "0..=10"],
    );
    must_fail(
        &dir,
        &["render", "--background", "fff"],
        &["background colour", "RRGGBB"],
    );
}

#[test]
fn ggx_roughness_and_metallic_do_what_they_say() {
    let dir = Dir::new("ggx-options");
    let render = |args: &[&str]| {
        let mut all = vec![
            "render",
            "--size",
            "96x64",
            "--technique",
            "flat",
            "-o",
            "g.png",
        ];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        (
            image::open(dir.path("g.png")).unwrap().to_rgb8(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let lit = [
        "--light",
        "0.6,0.8,0.2@3",
        "--ambient",
        "0",
        "--env",
        "none",
        "--background",
        "000000",
    ];
    // Without its specular lobe a dielectric is Blinn-Phong's Lambert picture, byte for byte,
    // and a metal has no diffuse part: black.
    let (lambert, _) = render(&[&lit[..], &["--specular", "0"]].concat());
    let (dielectric, _) = render(&[&lit[..], &["--specular", "0", "--brdf", "ggx"]].concat());
    assert!(lambert == dielectric, "GGX's diffuse part is not Lambert's");
    let metal = ["--brdf", "ggx", "--metallic", "1", "--specular", "0"];
    let (black, _) = render(&[&lit[..], &metal[..]].concat());
    assert!(
        black.pixels().all(|p| p.0 == [0, 0, 0]),
        "a metal's diffuse part"
    );
    assert!(lambert.pixels().filter(|p| p.0[0] > 40).count() > 1000);
    // The highlight shrinks as the roughness falls (the pixels over half its peak above the
    // Lambert picture); a metal's is of its albedo's colour (the bricks': red over blue).
    let highlight = |roughness: &str, metallic: &str| {
        let ggx = [
            "--brdf",
            "ggx",
            "--roughness",
            roughness,
            "--metallic",
            metallic,
        ];
        let (img, _) = render(&[&lit[..], &ggx[..]].concat());
        let rise: Vec<(i32, [u8; 3])> = img
            .pixels()
            .zip(lambert.pixels())
            .map(|(s, d)| (s.0[1] as i32 - d.0[1] as i32, s.0))
            .collect();
        let peak = rise.iter().map(|r| r.0).max().unwrap();
        rise.into_iter()
            .filter(|r| 2 * r.0 > peak)
            .map(|r| r.1)
            .collect::<Vec<[u8; 3]>>()
    };
    let (wide, mid, narrow) = (
        highlight("0.8", "0").len(),
        highlight("0.4", "0").len(),
        highlight("0.1", "0").len(),
    );
    assert!(
        wide > mid && mid > narrow && narrow > 0,
        "highlight pixels at roughness 0.8, 0.4, 0.1: {wide}, {mid}, {narrow}"
    );
    // (Under a light dim enough not to clip the metal's highlight to white.)
    let (metal, _) = render(&[
        "--light",
        "0.6,0.8,0.2@0.05",
        "--ambient",
        "0",
        "--brdf",
        "ggx",
        "--roughness",
        "0.3",
        "--metallic",
        "1",
    ]);
    let peak = metal.pixels().map(|p| p.0[1]).max().unwrap();
    let shine: Vec<[u8; 3]> = metal
        .pixels()
        .filter(|p| 2 * p.0[1] as u32 > peak as u32)
        .map(|p| p.0)
        .collect();
    assert!(
        shine.len() > 20 && peak < 250,
        "no metal highlight, or clipped: {peak}"
    );
    let (red, blue) = shine
        .iter()
        .fold((0u32, 0u32), |(r, b), p| (r + p[0] as u32, b + p[2] as u32));
    assert!(
        red > blue * 5 / 4,
        "a metal's highlight is its albedo's colour: red {red}, blue {blue} over {} pixels",
        shine.len()
    );
    // Notes for options of the other model, and values out of range.
    let (_, log) = render(&["--roughness", "0.3"]);
    assert!(
        log.contains("--roughness has no effect with --brdf blinn-phong"),
        "{log}"
    );
    let (_, log) = render(&["--brdf", "ggx", "--shininess", "100"]);
    assert!(
        log.contains("--shininess has no effect with --brdf ggx"),
        "{log}"
    );
    must_fail(
        &dir,
        &["render", "--brdf", "ggx", "--roughness", "0"],
        &["roughness", "0.045..=1"],
    );
    must_fail(
        &dir,
        &["render", "--metallic", "1.5"],
        &["metallic", "0..=1"],
    );
    must_fail(
        &dir,
        &["render", "--brdf", "pbr"],
        &["BRDF", "blinn-phong, ggx"],
    );
    // A texture set's roughness map multiplies --roughness (-v names it): a map of 0.2 under
    // 0.5 draws what 0.1 draws, and not what 0.5 does.
    std::fs::create_dir_all(dir.path("set")).unwrap();
    image::RgbImage::from_pixel(4, 4, image::Rgb([200, 120, 60]))
        .save(dir.path("set/pipe_albedo.png"))
        .unwrap();
    image::GrayImage::from_pixel(4, 4, image::Luma([51]))
        .save(dir.path("set/pipe_roughness.png"))
        .unwrap();
    let ggx = ["--brdf", "ggx", "--env", "none", "--light", "0.6,0.8,0.2@3"];
    let (mapped, log) = render(&[&ggx[..], &["--material", "set", "-v"]].concat());
    assert!(log.contains("pipe_roughness.png -> roughness"), "{log}");
    std::fs::create_dir_all(dir.path("bare")).unwrap();
    std::fs::copy(
        dir.path("set/pipe_albedo.png"),
        dir.path("bare/pipe_albedo.png"),
    )
    .unwrap();
    let bare = |r: &str| render(&[&ggx[..], &["--material", "bare", "--roughness", r]].concat()).0;
    assert!(
        mean_diff(&mapped, &bare("0.1")) < 0.5,
        "the map does not multiply"
    );
    assert!(
        mean_diff(&mapped, &bare("0.5")) > 1.0,
        "the map does nothing"
    );
    // A glTF's own factors (here its default: metallic 1) unless --metallic is given.
    std::fs::write(dir.path("two.gltf"), two_material_gltf()).unwrap();
    let (own, _) = render(&[&ggx[..], &["--mesh", "two.gltf"]].concat());
    let (given, _) = render(&[&ggx[..], &["--mesh", "two.gltf", "--metallic", "0"]].concat());
    assert!(
        mean_diff(&own, &given) > 1.0,
        "--metallic does not replace a glTF's factor"
    );
}

#[test]
fn emission_maps_glow_in_the_dark() {
    // A folder's *_emissive map and an MTL's map_Ke / Ke: with no light and no sky, the
    // picture is the emission alone; without it, black.
    let dir = Dir::new("emission");
    std::fs::create_dir_all(dir.path("set")).unwrap();
    image::RgbImage::from_pixel(8, 8, image::Rgb([120, 120, 120]))
        .save(dir.path("set/lamp_albedo.png"))
        .unwrap();
    image::RgbImage::from_pixel(8, 8, image::Rgb([250, 180, 30]))
        .save(dir.path("set/lamp_emissive.png"))
        .unwrap();
    let dark = [
        "--light",
        "dir:0,1,0@0",
        "--ambient",
        "0",
        "--env",
        "none",
        "--size",
        "64x48",
        "-v",
    ];
    let centre = |args: &[&str]| {
        let o = relief(
            &dir.0,
            &[&["render", "-o", "o.png"], &dark[..], args].concat(),
        );
        assert!(o.status.success(), "{args:?}: {}", error_line(&o));
        let img = image::open(dir.path("o.png")).unwrap().to_rgb8();
        (
            img.get_pixel(32, 30).0,
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (glow, log) = centre(&["--material", "set"]);
    assert!(log.contains("lamp_emissive.png -> emission"), "{log}");
    for (c, want) in [250u8, 180, 30].into_iter().enumerate() {
        assert!(
            (glow[c] as i32 - want as i32).abs() <= 2,
            "the emission map's colour: {glow:?}"
        );
    }
    std::fs::remove_file(dir.path("set/lamp_emissive.png")).unwrap();
    let (black, _) = centre(&["--material", "set"]);
    assert_eq!(black, [0, 0, 0], "no emission in the dark");
    // An MTL's Ke alone, and map_Ke times Ke.
    std::fs::write(dir.path("quad.obj"), MTL_QUAD_OBJ).unwrap();
    std::fs::write(
        dir.path("m.mtl"),
        "newmtl g\nmap_Kd set/lamp_albedo.png\nKe 0 1 0\n",
    )
    .unwrap();
    let (green, _) = centre(&["--mesh", "quad.obj", "--technique", "normal"]);
    assert_eq!(green, [0, 255, 0], "Ke 0 1 0");
    std::fs::write(
        dir.path("m.mtl"),
        "newmtl g\nmap_Kd set/lamp_albedo.png\nmap_Ke set/lamp_albedo.png\nKe 0.5 0.5 0.5\n",
    )
    .unwrap();
    let (half, log) = centre(&["--mesh", "quad.obj", "--technique", "normal"]);
    assert!(
        log.contains("lamp_albedo.png -> emission (from the MTL)"),
        "{log}"
    );
    // sRGB 120 is 0.188 linear, halved 0.094: sRGB 85.
    assert!(
        half.iter().all(|&c| (c as i32 - 85).abs() <= 2),
        "map_Ke × Ke 0.5: {half:?}"
    );
}

#[test]
fn a_mesh_shadows_itself_where_one_part_hides_another() {
    // One OBJ: a floor (y = 0, ±1) and a box floating above it (half-size 0.3 at y = 0.6), lit
    // from +x, 45° up. The box's shadow falls on the floor at x - y of its points: x from -1.2
    // to 0, of which the part left of the box's outline (seen from above, x < -0.43) shows;
    // nothing brightens.
    let dir = Dir::new("selfshadow");
    let mut obj = String::new();
    let mut quads = 0;
    // A square of centre c, half-edges u and v, normal n (counter-clockwise about it).
    let mut quad = |c: [f32; 3], u: [f32; 3], v: [f32; 3], n: [f32; 3]| {
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p: Vec<f32> = (0..3).map(|i| c[i] + a * u[i] + b * v[i]).collect();
            obj.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
        }
        obj.push_str("vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n");
        obj.push_str(&format!("vn {} {} {}\n", n[0], n[1], n[2]));
        quads += 1;
        let f: Vec<String> = (1..=4)
            .map(|i| format!("{0}/{0}/{quads}", 4 * (quads - 1) + i))
            .collect();
        obj.push_str(&format!("f {}\n", f.join(" ")));
    };
    quad([0.0; 3], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]);
    let h = 0.3;
    let (y, x, z) = ([0.0, h, 0.0], [h, 0.0, 0.0], [0.0, 0.0, h]);
    let neg = |a: [f32; 3]| a.map(|c| -c);
    let at = |d: [f32; 3]| [d[0], d[1] + 0.6, d[2]];
    let unit = |a: [f32; 3]| a.map(|c| c / h);
    for (n, u, v) in [
        (y, x, neg(z)),
        (neg(y), x, z),
        (x, neg(z), y),
        (neg(x), z, y),
        (z, x, y),
        (neg(z), neg(x), y),
    ] {
        quad(at(n), u, v, unit(n));
    }
    std::fs::write(dir.path("scene.obj"), obj).unwrap();
    let render = |technique: &str, shadows: &str, out: &str| {
        let args = [
            "render",
            "--mesh",
            "scene.obj",
            "--technique",
            technique,
            "--eye",
            "0,3,0.01",
            "--target",
            "0,0,0",
            "--light",
            "dir:1,1,0",
            "--size",
            "120x120",
            "--msaa",
            "1",
            "--object-shadows",
            shadows,
            "-o",
            out,
        ];
        let o = relief(&dir.0, &args);
        assert!(o.status.success(), "{}", error_line(&o));
        image::open(dir.path(out)).unwrap().to_rgb8()
    };
    for technique in ["normal", "exact"] {
        let off = render(technique, "off", "off.png");
        let on = render(technique, "on", "on.png");
        let drop = darkening(&off, &on);
        let (w, _) = (off.width() as usize, off.height());
        // Darkened: the floor left of the box, and nothing right of the middle.
        let darker: Vec<usize> = (0..drop.len()).filter(|&i| drop[i] > 30).collect();
        assert!(
            darker.len() > 300,
            "{technique}: {} pixels darker",
            darker.len()
        );
        let right = darker.iter().filter(|&&i| i % w > w / 2).count();
        assert_eq!(
            right, 0,
            "{technique}: {right} darker pixels right of the middle"
        );
        assert!(
            drop.iter().all(|&d| d >= -3),
            "{technique}: a pixel brightened"
        );
    }
}

#[test]
fn ambient_occlusion_darkens_the_mortar_and_leaves_the_tops() {
    let dir = Dir::new("ao");
    let render = |extra: &[&str]| {
        let mut all = vec![
            "render",
            "--size",
            "160x96",
            "--msaa",
            "1",
            "-o",
            "ao.png",
            "--ambient",
            "1",
            "--specular",
            "0",
            "--light",
            "dir:0,1,0@0",
        ];
        all.extend_from_slice(extra);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        let img = image::open(dir.path("ao.png")).unwrap().to_rgb8();
        (img, String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let ((plain, _), (ao, _)) = (render(&[]), render(&["--ao"]));
    let diffs = darkening(&plain, &ao);
    // Only ambient light: occlusion only darkens, in the mortar between the bricks (a band
    // of pixels), and leaves the bricks' tops (most of them) alone.
    let darker = diffs.iter().filter(|&&d| d > 15).count();
    let same = diffs.iter().filter(|&&d| d.abs() <= 3).count();
    assert!(
        diffs.iter().all(|&d| d >= -3),
        "ambient occlusion lightened a pixel"
    );
    assert!(
        darker > 300 && same > diffs.len() / 3,
        "{darker} pixels darker, {same} unchanged of {}",
        diffs.len()
    );
    // A wider radius finds more occluders.
    let (wide, _) = render(&["--ao", "0.2"]);
    let further: i32 = darkening(&ao, &wide).iter().sum();
    assert!(further > 0, "radius 0.2 is no darker than 0.05");
    let (_, log) = render(&["--ao", "--technique", "normal"]);
    assert!(log.contains("--ao has no effect"), "{log}");
    must_fail(
        &dir,
        &["render", "--ao", "2"],
        &["ambient occlusion radius", "`2`"],
    );
    // A negative radius is the radius refused, not an unknown flag.
    must_fail(
        &dir,
        &["render", "--ao", "-1"],
        &["ambient occlusion radius", "`-1`"],
    );
    // Baked once into a map and sampled, it draws what the walks per pixel do where the map's
    // texels are larger than the pixels (a close view of the 1024² bricks: about 0.6 texels a
    // pixel); where they are smaller the bake is mip-filtered while each pixel's walk is a
    // point sample of the occlusion.
    let close = ["--eye", "0,0.5,0.5", "--target", "0,0,0", "--fov", "20"];
    let (exact, _) = render(&[&close[..], &["--ao"]].concat());
    let (baked, _) = render(&[&close[..], &["--ao", "--ao-mode", "baked"]].concat());
    let (plain, _) = render(&close);
    let mean = |v: Vec<i32>| v.iter().map(|d| d.abs() as f64).sum::<f64>() / v.len() as f64;
    let (occlusion, apart) = (
        mean(darkening(&plain, &exact)),
        mean(darkening(&exact, &baked)),
    );
    // Measured: 34 and 1.4.
    assert!(
        apart < 0.1 * occlusion,
        "baked: AO darkens by {occlusion} on average, the bake differs by {apart}"
    );
    must_fail(
        &dir,
        &["render", "--ao", "--ao-mode", "fast"],
        &["ambient occlusion mode", "`fast`", "exact or baked"],
    );
}

#[test]
fn an_ambient_occlusion_map_darkens_the_ambient_light() {
    let dir = Dir::new("ao-map");
    image::GrayImage::from_pixel(8, 8, image::Luma([128]))
        .save(dir.path("half.png"))
        .unwrap();
    let render = |extra: &[&str]| {
        let mut all = vec![
            "render",
            "--size",
            "96x64",
            "--msaa",
            "1",
            "-o",
            "o.png",
            "--ambient",
            "1",
            "--specular",
            "0",
            "--light",
            "dir:0,1,0@0",
            "-v",
        ];
        all.extend_from_slice(extra);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        let img = image::open(dir.path("o.png")).unwrap().to_rgb8();
        (img, String::from_utf8_lossy(&o.stderr).into_owned())
    };
    // Ambient light only: with a map of 128/255 everywhere each pixel's linear value is that
    // share of the one without (sRGB decoded), wherever the quad is drawn.
    let ((plain, _), (dark, _)) = (render(&[]), render(&["--ao-map", "half.png"]));
    let lin = |c: u8| relief_core::material::srgb_to_linear(c as f32 / 255.0);
    let mut ratios = Vec::new();
    for (a, b) in plain.pixels().zip(dark.pixels()) {
        if a.0[0] > 100 {
            ratios.push(lin(b.0[0]) / lin(a.0[0]));
        }
    }
    let mean = ratios.iter().sum::<f32>() / ratios.len() as f32;
    assert!(ratios.len() > 1000, "{} quad pixels", ratios.len());
    assert!(
        (mean - 128.0 / 255.0).abs() < 0.01,
        "the map darkens to {mean}"
    );
    // A texture-set folder's *_ao file is the material's occlusion map.
    let set = dir.path("set");
    std::fs::create_dir_all(&set).unwrap();
    image::GrayImage::from_pixel(8, 8, image::Luma([200]))
        .save(set.join("wall_height.png"))
        .unwrap();
    std::fs::copy(dir.path("half.png"), set.join("wall_ao.png")).unwrap();
    let (folder, log) = render(&["--material", "set"]);
    assert!(log.contains("wall_ao.png -> ambient occlusion"), "{log}");
    let (bare, _) = {
        std::fs::remove_file(set.join("wall_ao.png")).unwrap();
        render(&["--material", "set"])
    };
    assert!(
        darkening(&bare, &folder)
            .iter()
            .filter(|&&d| d > 30)
            .count()
            > 1000,
        "the folder's occlusion map does not darken"
    );
    must_fail(&dir, &["render", "--ao-map", "gone.png"], &["gone.png"]);
    // An input like the others: never the output.
    must_fail(
        &dir,
        &["render", "--ao-map", "half.png", "-o", "half.png"],
        &["half.png", "also an input"],
    );
    let o = relief(
        &dir.0,
        &[
            "render",
            "--ao-mode",
            "baked",
            "--size",
            "16x16",
            "-o",
            "m.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(
        log.contains("--ao-mode baked has no effect without --ao"),
        "{log}"
    );
}
