//! `relief texture pack`, `blend-normals`, `seamless` and `normal-from-albedo` end to end.

use super::*;

fn ok(dir: &Dir, args: &[&str]) -> String {
    let o = relief(&dir.0, args);
    assert!(o.status.success(), "{args:?}: {}", error_line(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn pack_takes_lumas_channels_constants_and_inversions() {
    let dir = Dir::new("pack");
    image::GrayImage::from_pixel(4, 4, image::Luma([200]))
        .save(dir.path("r.png"))
        .unwrap();
    image::RgbImage::from_pixel(4, 4, image::Rgb([10, 100, 250]))
        .save(dir.path("g.png"))
        .unwrap();
    ok(
        &dir,
        &[
            "texture", "pack", "--r", "r.png", "--g", "g.png:b", "--b", "1-0.25", "--a", "1-r.png",
            "-o", "orm.png",
        ],
    );
    let px = image::open(dir.path("orm.png")).unwrap().to_rgba8();
    assert_eq!(px.get_pixel(2, 3).0, [200, 250, 191, 55]);
    // Sizes must agree, or --resize says to which.
    image::GrayImage::new(8, 8)
        .save(dir.path("big.png"))
        .unwrap();
    must_fail(
        &dir,
        &[
            "texture", "pack", "--r", "r.png", "--g", "big.png", "--b", "0", "-o", "x.png",
        ],
        &["big.png", "--resize"],
    );
    ok(
        &dir,
        &[
            "texture", "pack", "--r", "r.png", "--g", "big.png", "--b", "0", "--resize", "8x8",
            "-o", "x.png",
        ],
    );
    assert_eq!(image::open(dir.path("x.png")).unwrap().width(), 8);
    must_fail(
        &dir,
        &[
            "texture", "pack", "--r", "r.png:q", "--g", "0", "--b", "0", "-o", "y.png",
        ],
        &["r, g, b or a"],
    );
}

/// An 8-bit RGB normal map of one normal.
fn flat_normals(path: &Path, w: u32, h: u32, n: [f32; 3]) {
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let px = n.map(|c| ((c / len * 0.5 + 0.5) * 255.0).round() as u8);
    image::RgbImage::from_pixel(w, h, image::Rgb(px))
        .save(path)
        .unwrap();
}

#[test]
fn blend_normals_reorients_the_detail_and_tiles_it() {
    let dir = Dir::new("blend-normals");
    flat_normals(&dir.path("flat.png"), 8, 8, [0.0, 0.0, 1.0]);
    flat_normals(&dir.path("tilt.png"), 2, 2, [0.4, -0.3, 0.8]);
    // On a flat base, RNM gives the detail itself, tiled over the base's 8×8.
    let out = ok(
        &dir,
        &[
            "texture",
            "blend-normals",
            "flat.png",
            "tilt.png",
            "-o",
            "o.png",
        ],
    );
    assert!(out.contains("tiled"), "{out}");
    let o = image::open(dir.path("o.png")).unwrap().to_rgb8();
    let t = image::open(dir.path("tilt.png")).unwrap().to_rgb8();
    assert_eq!(o.dimensions(), (8, 8));
    for c in 0..3 {
        assert!(o.get_pixel(5, 6)[c].abs_diff(t.get_pixel(0, 0)[c]) <= 1);
    }
    // At strength 0 the base is left as it was.
    ok(
        &dir,
        &[
            "texture",
            "blend-normals",
            "tilt.png",
            "flat.png",
            "-o",
            "s.png",
            "--strength",
            "0",
        ],
    );
    let s = image::open(dir.path("s.png")).unwrap().to_rgb8();
    assert!((0..3).all(|c| s.get_pixel(1, 1)[c].abs_diff(t.get_pixel(1, 1)[c]) <= 1));
    must_fail(
        &dir,
        &[
            "texture",
            "blend-normals",
            "flat.png",
            "tilt.png",
            "-o",
            "x.png",
            "--method",
            "avg",
        ],
        &["avg"],
    );
}

#[test]
fn seamless_makes_a_normal_map_that_check_reports_as_tiling() {
    let dir = Dir::new("seamless");
    // Normals that lean left on the left edge and right on the right: a jump at the wrap.
    let (w, h) = (64u32, 48u32);
    let img = image::RgbImage::from_fn(w, h, |x, y| {
        let nx = -0.6 + 1.2 * x as f32 / w as f32 + 0.1 * (y as f32 * 0.4).sin();
        let (nx, ny) = (nx, 0.1 * (x as f32 * 0.5).cos());
        let nz = (1.0 - nx * nx - ny * ny).sqrt();
        image::Rgb([nx, ny, nz].map(|c| ((c * 0.5 + 0.5) * 255.0).round() as u8))
    });
    img.save(dir.path("lean_normal.png")).unwrap();
    let before = ok(&dir, &["texture", "check", "lean_normal.png"]);
    assert!(before.contains("tiling: it does not tile"), "{before}");
    let out = ok(
        &dir,
        &[
            "texture",
            "seamless",
            "lean_normal.png",
            "--out-dir",
            "tiled",
        ],
    );
    assert!(out.contains("Normal"), "{out}");
    let after = ok(&dir, &["texture", "check", "tiled/lean_normal.png"]);
    assert!(after.contains("tiling: seamless"), "{after}");
    // A dry run says what it would write, and writes nothing.
    let dry = ok(
        &dir,
        &[
            "texture",
            "seamless",
            "*.png",
            "--out-dir",
            "dry",
            "--dry-run",
            "--method",
            "mirror",
        ],
    );
    assert!(dry.contains("would write dry/lean_normal.png"), "{dry}");
    assert!(!dir.path("dry").exists());
}

#[test]
fn normal_from_albedo_writes_a_normal_map_and_its_height_estimate() {
    let dir = Dir::new("from-albedo");
    let img = image::RgbImage::from_fn(48, 48, |x, y| {
        let b = ((x as f32 * 0.7).sin() * (y as f32 * 0.7).sin() * 0.5 + 0.5) * 150.0 + 50.0;
        image::Rgb([b as u8, (b * 0.8) as u8, (b * 0.6) as u8])
    });
    img.save(dir.path("stone_albedo.png")).unwrap();
    let out = ok(
        &dir,
        &[
            "texture",
            "normal-from-albedo",
            "stone_albedo.png",
            "--out-dir",
            "est",
            "--with-height",
        ],
    );
    assert!(
        out.contains("est/stone_normal.png") && out.contains("est/stone_height.png"),
        "{out}"
    );
    let check = ok(&dir, &["texture", "check", "est/stone_normal.png"]);
    assert!(check.contains("48x48"), "{check}");
    let h = image::open(dir.path("est/stone_height.png")).unwrap();
    assert_eq!(h.color(), image::ColorType::L16);
    // The estimate renders as a material.
    ok(
        &dir,
        &[
            "render",
            "--albedo",
            "stone_albedo.png",
            "--normal",
            "est/stone_normal.png",
            "--height",
            "est/stone_height.png",
            "--size",
            "64x48",
            "-o",
            "r.png",
        ],
    );
}

#[test]
fn the_one_map_tools_take_folders_and_name_their_outputs() {
    let dir = Dir::new("tool-batches");
    ok(&dir, &["texture", "export", "steps:32", "--out", "a"]);
    ok(&dir, &["texture", "export", "dunes:32", "--out", "b"]);
    let out = ok(
        &dir,
        &[
            "texture",
            "normal-from-height",
            "a/*_height.png",
            "b/*_height.png",
            "--out-dir",
            "n",
        ],
    );
    assert_eq!(out.lines().count(), 2, "{out}");
    for f in ["n/steps_normal.png", "n/dunes_normal.png"] {
        assert!(dir.path(f).exists(), "{f}: {out}");
    }
    ok(
        &dir,
        &["texture", "height-from-normal", "n", "--out-dir", "h"],
    );
    assert!(dir.path("h/steps_height.png").exists() && dir.path("h/dunes_height.png").exists());
    ok(&dir, &["texture", "flip-y", "n", "--out-dir", "dx"]);
    assert!(dir.path("dx/steps_normal.png").exists());
    // Several inputs need --out-dir; flip-y into the inputs' own folder would overwrite them.
    must_fail(
        &dir,
        &["texture", "flip-y", "n", "-o", "x.png"],
        &["--out-dir"],
    );
    must_fail(
        &dir,
        &["texture", "flip-y", "n", "--out-dir", "n"],
        &["also an input"],
    );
    // check reports on each; one unreadable among them ends in exit 2 naming it.
    std::fs::write(dir.path("n/broken_normal.png"), b"not a png").unwrap();
    let o = relief(&dir.0, &["texture", "check", "n"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stdout.contains("steps_normal.png: 32x32") && stdout.contains("dunes_normal.png: 32x32"),
        "{stdout}"
    );
    let line = error_line(&o);
    assert!(
        line.contains("1 of 3 files failed") && line.contains("broken_normal.png"),
        "{line}"
    );
}
