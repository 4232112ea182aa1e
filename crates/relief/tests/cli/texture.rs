//! `relief texture`: deriving, flipping, checking and baking maps.

use super::*;

#[test]
fn texture_tools_derive_flip_and_check_normal_maps() {
    let dir = Dir::new("texture");
    let stdout = |o: &Output| String::from_utf8_lossy(&o.stdout).into_owned();
    // A 16-bit height field with slopes in both directions (so the green convention shows).
    let (w, h) = (48u32, 40u32);
    let field = |x: u32, y: u32| {
        0.5 + 0.25 * ((x as f32) * 0.35).sin() * ((y as f32) * 0.27).cos()
            + 0.2 * x as f32 / w as f32
    };
    let heights = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(w, h, |x, y| {
        image::Luma([(field(x, y) * 65535.0).round() as u16])
    });
    heights.save(dir.path("h.png")).unwrap();
    let run = |args: &[&str]| {
        let o = relief(&dir.0, args);
        assert!(o.status.success(), "{args:?}: {}", error_line(&o));
        o
    };
    run(&[
        "texture",
        "normal-from-height",
        "h.png",
        "-o",
        "n.png",
        "--height-scale",
        "0.05",
    ]);
    run(&[
        "texture",
        "normal-from-height",
        "h.png",
        "-o",
        "n16.png",
        "--height-scale",
        "0.05",
        "--bits",
        "16",
    ]);
    run(&[
        "texture",
        "normal-from-height",
        "h.png",
        "-o",
        "ndx.png",
        "--height-scale",
        "0.05",
        "--normal-y",
        "down",
    ]);
    run(&[
        "texture",
        "normal-from-height",
        "h.png",
        "-o",
        "nclamp.png",
        "--height-scale",
        "0.05",
        "--border",
        "clamp",
    ]);
    let rgb = |f: &str| image::open(dir.path(f)).unwrap().to_rgb8();
    let (n, ndx, nclamp) = (rgb("n.png"), rgb("ndx.png"), rgb("nclamp.png"));
    // Inside the map the Sobel normal of z = s·W·h, s = 0.05 (texels), against finite
    // differences of the field itself: x right, green toward the image's top.
    let s = 0.05 * w as f32;
    for (x, y) in [(10u32, 12u32), (30, 25), (20, 33)] {
        let dx = (field(x + 1, y) - field(x - 1, y)) * 0.5;
        let dy_down = (field(x, y + 1) - field(x, y - 1)) * 0.5;
        let len = (1.0 + s * s * (dx * dx + dy_down * dy_down)).sqrt();
        let want = [-s * dx / len, s * dy_down / len];
        let got = nclamp.get_pixel(x, y).0;
        for c in 0..2 {
            let g = got[c] as f32 / 255.0 * 2.0 - 1.0;
            assert!(
                (g - want[c]).abs() < 0.03,
                "({x}, {y}) channel {c}: {g} vs {}",
                want[c]
            );
        }
    }
    // DirectX output = OpenGL output with green inverted; flip-y converts one into the other
    // and back, losslessly.
    for (a, b) in n.pixels().zip(ndx.pixels()) {
        assert_eq!((a[0], a[2]), (b[0], b[2]));
        assert!((a[1] as i32 - (255 - b[1] as i32)).abs() <= 1);
    }
    run(&["texture", "flip-y", "n.png", "-o", "flipped.png"]);
    run(&["texture", "flip-y", "flipped.png", "-o", "back.png"]);
    let flipped = rgb("flipped.png");
    assert!(flipped
        .pixels()
        .zip(n.pixels())
        .all(|(f, o)| f[1] == 255 - o[1] && f[0] == o[0]));
    assert_eq!(rgb("back.png"), n);
    let n16 = image::open(dir.path("n16.png")).unwrap();
    assert_eq!(n16.color(), image::ColorType::Rgb16);
    run(&["texture", "flip-y", "n16.png", "-o", "f16.png"]);
    assert_eq!(
        image::open(dir.path("f16.png")).unwrap().color(),
        image::ColorType::Rgb16
    );
    // check tells the conventions apart.
    let up = stdout(&run(&["texture", "check", "n.png"]));
    assert!(
        up.contains("Y up (OpenGL") && up.contains("3 channels, 8-bit"),
        "{up}"
    );
    let down = stdout(&run(&["texture", "check", "flipped.png"]));
    assert!(down.contains("Y down (DirectX"), "{down}");
    // The derived map is the one the renderer derives from --height alone.
    let render = |extra: &[&str], out: &str| {
        let mut args = vec![
            "render",
            "--height",
            "h.png",
            "--technique",
            "normal",
            "--size",
            "96x64",
            "--msaa",
            "1",
            "-o",
            out,
        ];
        args.extend_from_slice(extra);
        run(&args);
        rgb(out)
    };
    let derived = render(&[], "a.png");
    // A lone normal map has no relief for parallax: the render says so, and how to get one.
    let o = run(&[
        "render", "--normal", "n.png", "--size", "32x32", "-o", "lone.png",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("flat height map") && err.contains("height-from-normal"),
        "{err}"
    );
    let o = run(&[
        "render",
        "--height",
        "h.png",
        "--size",
        "32x32",
        "-o",
        "with_h.png",
    ]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("flat height map"));
    let given = render(&["--normal", "n16.png"], "b.png");
    let diff: f64 = derived
        .as_raw()
        .iter()
        .zip(given.as_raw())
        .map(|(a, b)| a.abs_diff(*b) as f64)
        .sum::<f64>()
        / derived.as_raw().len() as f64;
    assert!(
        diff < 0.5,
        "render with the derived map differs by {diff}/255 on average"
    );
    // Integrating the normals of a tiling field gives the field back (stretched to 0..1) and
    // the height scale that reproduces them: 0.05 times the field's range, within a few
    // percent. (The field above ramps across the map: no tiling height field has its slopes.)
    let tiling = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(w, h, |x, y| {
        let (u, v) = (x as f32 / w as f32, y as f32 / h as f32);
        let t = std::f32::consts::TAU;
        let f = 0.5 + 0.3 * (t * u).sin() * (t * 2.0 * v).cos() + 0.15 * (t * 3.0 * u + 1.0).cos();
        image::Luma([(f * 65535.0).round() as u16])
    });
    tiling.save(dir.path("t.png")).unwrap();
    run(&[
        "texture",
        "normal-from-height",
        "t.png",
        "-o",
        "tn.png",
        "--bits",
        "16",
    ]);
    let heights = tiling;
    let out = stdout(&run(&[
        "texture",
        "height-from-normal",
        "tn.png",
        "-o",
        "back_h.png",
    ]));
    let back = image::open(dir.path("back_h.png")).unwrap();
    assert_eq!(back.color(), image::ColorType::L16);
    let back = back.to_luma16();
    let (lo, hi) = heights
        .pixels()
        .fold((u16::MAX, 0), |(l, u), p| (l.min(p[0]), u.max(p[0])));
    let range = (hi - lo) as f32 / 65535.0;
    let worst = back
        .pixels()
        .zip(heights.pixels())
        .map(|(b, o)| (b[0] as f32 / 65535.0 - (o[0] - lo) as f32 / 65535.0 / range).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 0.06, "integrated heights off by up to {worst}");
    let scale: f32 = out
        .split("--height-scale ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no scale in {out}"));
    assert!(
        (scale / (0.05 * range) - 1.0).abs() < 0.05,
        "scale {scale} vs {}",
        0.05 * range
    );
    // Read in the wrong convention, the normals fit no height field, and it says so.
    let wrong = stdout(&run(&[
        "texture",
        "height-from-normal",
        "ndx.png",
        "-o",
        "wrong_h.png",
    ]));
    assert!(wrong.contains("green convention"), "{wrong}");
    let right = stdout(&run(&[
        "texture",
        "height-from-normal",
        "ndx.png",
        "-o",
        "right_h.png",
        "--normal-y",
        "down",
    ]));
    assert!(!right.contains("green convention"), "{right}");
    // Bad input.
    must_fail(
        &dir,
        &["texture", "height-from-normal", "h.png", "-o", "x.png"],
        &["h.png", "height map"],
    );
    // A height map is checked as one (texture_check_reports_on_a_height_map has the rest).
    let o = relief(&dir.0, &["texture", "check", "h.png"]);
    assert!(o.status.success(), "{}", error_line(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("a height map"));
    must_fail(
        &dir,
        &["texture", "flip-y", "h.png", "-o", "x.png"],
        &["h.png", "height map"],
    );
    must_fail(
        &dir,
        &["texture", "flip-y", "n.png", "-o", "n.png"],
        &["n.png", "refusing"],
    );
    must_fail(
        &dir,
        &["texture", "flip-y", "n.png", "-o", "x.jpg"],
        &["x.jpg", ".png"],
    );
    must_fail(
        &dir,
        &["texture", "normal-from-height", "n.png", "-o", "x.png"],
        &["n.png", "colour"],
    );
    must_fail(
        &dir,
        &[
            "texture",
            "normal-from-height",
            "missing.png",
            "-o",
            "x.png",
        ],
        &["missing.png"],
    );
    must_fail(
        &dir,
        &[
            "texture",
            "normal-from-height",
            "h.png",
            "-o",
            "x.png",
            "--bits",
            "12",
        ],
        &["12"],
    );
}

#[test]
fn texture_check_reports_on_a_height_map() {
    let dir = Dir::new("check-height");
    // An 8-bit tiling relief 1024 wide: a level is 0.2 texel deep at the default scale, over a
    // texel along a ray at 80°, where its terraces show; the same in 16 bits has none.
    let tau = std::f32::consts::TAU;
    let f = |x: u32, y: u32| 0.5 + 0.4 * (tau * (x as f32 / 1024.0 + y as f32 / 16.0)).sin();
    image::GrayImage::from_fn(1024, 16, |x, y| {
        image::Luma([(f(x, y) * 255.0).round() as u8])
    })
    .save(dir.path("h8.png"))
    .unwrap();
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(1024, 16, |x, y| {
        image::Luma([(f(x, y) * 65535.0).round() as u16])
    })
    .save(dir.path("h16.png"))
    .unwrap();
    let check = |file: &str| {
        let o = relief(&dir.0, &["texture", "check", file]);
        assert!(o.status.success(), "{file}: {}", error_line(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let eight = check("h8.png");
    assert!(
        eight.contains("1024x16, 1 channel, 8-bit, a height map"),
        "{eight}"
    );
    assert!(
        eight.contains("range 0.0980..0.9020") && eight.contains("terraces"),
        "{eight}"
    );
    assert!(eight.contains("tiling: seamless"), "{eight}");
    let sixteen = check("h16.png");
    assert!(
        sixteen.contains("16-bit") && !sixteen.contains("terraces"),
        "{sixteen}"
    );
    // Half a wave across x does not tile.
    image::GrayImage::from_fn(64, 64, |x, _| image::Luma([(x * 3) as u8]))
        .save(dir.path("ramp.png"))
        .unwrap();
    assert!(
        check("ramp.png").contains("tiling: it does not tile (between its left and right edges")
    );
    must_fail(
        &dir,
        &["texture", "check", "h8.png", "--height", "h16.png"],
        &["h8.png", "height map", "--height"],
    );
}

#[test]
fn texture_ao_bakes_the_occlusion_render_shades() {
    let dir = Dir::new("texture-ao");
    // Squares 8 texels wide, high and low in a checkerboard; and a flat map.
    let steps =
        relief_core::HeightMap::new(
            32,
            32,
            |x, y| {
                if (x / 8 + y / 8) % 2 == 0 {
                    1.0
                } else {
                    0.0
                }
            },
        );
    image::GrayImage::from_fn(32, 32, |x, y| {
        image::Luma([(steps.at(x as i64, y as i64, relief_core::Border::Wrap) * 255.0) as u8])
    })
    .save(dir.path("h.png"))
    .unwrap();
    image::GrayImage::from_pixel(16, 16, image::Luma([128]))
        .save(dir.path("flat.png"))
        .unwrap();
    let o = relief(
        &dir.0,
        &[
            "texture",
            "ao",
            "h.png",
            "-o",
            "ao.png",
            "--height-scale",
            "0.1",
            "--radius",
            "0.2",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("32x32, 16-bit") && out.contains("8 azimuths"),
        "{out}"
    );
    let ao = image::open(dir.path("ao.png")).unwrap().to_luma16();
    assert_eq!(ao.dimensions(), (32, 32));
    // Each texel is the reference's occlusion at its centre, to the 16-bit step.
    let map = relief_core::HeightMap::load(&dir.path("h.png"), false).unwrap();
    for (x, y) in [(4u32, 4u32), (12, 4), (8, 9), (31, 0)] {
        let uv = glam::DVec2::new((x as f64 + 0.5) / 32.0, (y as f64 + 0.5) / 32.0);
        let depth = 1.0 - map.at(x as i64, y as i64, relief_core::Border::Wrap) as f64;
        let want = relief_core::trace::ambient_occlusion(&map, uv, depth, 0.1, 0.2);
        let got = ao.get_pixel(x, y).0[0] as f64 / 65535.0;
        assert!(
            (got - want).abs() < 1e-4,
            "texel ({x}, {y}): {got} against {want}"
        );
    }
    // The low squares are occluded, the high ones open.
    assert!(ao.get_pixel(12, 4).0[0] < 60000 && ao.get_pixel(4, 4).0[0] == 65535);
    let o = relief(
        &dir.0,
        &["texture", "ao", "flat.png", "-o", "f.png", "--bits", "8"],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let flat = image::open(dir.path("f.png")).unwrap();
    assert!(flat
        .as_luma8()
        .expect("8-bit grey")
        .pixels()
        .all(|p| p.0[0] == 255));
    must_fail(
        &dir,
        &["texture", "ao", "h.png", "-o", "x.png", "--radius", "0"],
        &["--radius 0"],
    );
    must_fail(
        &dir,
        &["texture", "ao", "gone.png", "-o", "x.png"],
        &["gone.png"],
    );
    must_fail(&dir, &["texture", "ao", "h.png", "-o", "h.png"], &["h.png"]);
    // On the GPU (the renderer's bake, f32): every texel within 1e-3 of the CPU's f64 one.
    let args = [
        "texture",
        "ao",
        "h.png",
        "--height-scale",
        "0.1",
        "--radius",
        "0.2",
    ];
    let o = relief(&dir.0, &[&args[..], &["-o", "gpu.png", "--gpu"]].concat());
    assert!(o.status.success(), "{}", error_line(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("on the GPU"));
    let gpu = image::open(dir.path("gpu.png")).unwrap().to_luma16();
    let worst = ao
        .pixels()
        .zip(gpu.pixels())
        .map(|(a, b)| a.0[0].abs_diff(b.0[0]))
        .max()
        .unwrap();
    assert!(
        worst as f64 / 65535.0 < 1e-3,
        "the GPU's bake is {worst} / 65535 off"
    );
    must_fail(
        &dir,
        &[&args[..], &["-o", "x.png", "--gpu", "--directions", "16"]].concat(),
        &["--gpu", "8 azimuths", "--directions 16"],
    );
}
