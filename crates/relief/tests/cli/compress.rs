//! `relief texture compress`: folders of maps to KTX2 and DDS, read back by the renderer, the
//! checker and the batch's error handling.

use super::*;

fn ok(dir: &Dir, args: &[&str]) -> String {
    let o = relief(&dir.0, args);
    assert!(o.status.success(), "{args:?}: {}", error_line(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn mean_diff(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let s: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| x.abs_diff(*y) as u64)
        .sum();
    s as f64 / a.as_raw().len() as f64
}

#[test]
fn a_folder_compresses_to_ktx2_and_renders_as_its_pngs_do() {
    let dir = Dir::new("compress");
    ok(&dir, &["texture", "export", "bricks:256", "--out", "set"]);
    let out = ok(&dir, &["texture", "compress", "set", "--out-dir", "out"]);
    // One line a map, each with its kind, codec and quality.
    for want in [
        "out/bricks_albedo.ktx2 (256x256, albedo, bc7 sRGB, 9 levels",
        "out/bricks_normal.ktx2 (256x256, normal, bc5, 9 levels",
        "out/bricks_height.ktx2 (256x256, height, bc4, 9 levels",
        "mean normal error",
    ] {
        assert!(out.contains(want), "{want}: {out}");
    }
    // The renderer reads them back: the BC5 normal map lights the bricks as the PNG does.
    let render = |normal: &str, png: &str| {
        ok(
            &dir,
            &[
                "render",
                "--albedo",
                "set/bricks_albedo.png",
                "--normal",
                normal,
                "--height",
                "set/bricks_height.png",
                "--size",
                "160x96",
                "--msaa",
                "1",
                "-o",
                png,
            ],
        );
        image::open(dir.path(png)).unwrap().to_rgba8()
    };
    let png = render("set/bricks_normal.png", "png.png");
    let ktx = render("out/bricks_normal.ktx2", "ktx.png");
    let d = mean_diff(&png, &ktx);
    assert!(d <= 1.5, "mean difference {d}/255");
    // -v says how it was read.
    let o = relief(
        &dir.0,
        &[
            "render",
            "--normal",
            "out/bricks_normal.ktx2",
            "--size",
            "32x32",
            "-o",
            "v.png",
            "-v",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bc5 256×256 with 9 level(s)"), "{err}");
    // lavapipe samples BC formats: the file's own levels are uploaded.
    assert!(
        err.contains("uploaded block-compressed as its files hold them: normal map bc5")
            || err.contains("this adapter has no BC formats"),
        "{err}"
    );
    // So does --material on the folder of KTX2 files (the roles from their names).
    ok(
        &dir,
        &[
            "render",
            "--material",
            "out",
            "--size",
            "160x96",
            "--msaa",
            "1",
            "-o",
            "m.png",
        ],
    );
    let m = image::open(dir.path("m.png")).unwrap().to_rgba8();
    assert!(mean_diff(&png, &m) <= 3.0, "{}", mean_diff(&png, &m));
    // The checker reads a KTX2 normal map (two channels, Z rebuilt).
    let check = ok(&dir, &["texture", "check", "out/bricks_normal.ktx2"]);
    assert!(
        check.contains("bricks_normal.ktx2") && check.contains("green convention: Y up"),
        "{check}"
    );
}

#[test]
fn dds_codecs_dry_runs_and_a_corrupt_file_in_a_batch() {
    let dir = Dir::new("compress-batch");
    ok(&dir, &["texture", "export", "dunes:64", "--out", "set"]);
    // -o names the container; the codec and the green convention can be chosen.
    let out = ok(
        &dir,
        &[
            "texture",
            "compress",
            "set/dunes_normal.png",
            "-o",
            "n.dds",
            "--codec",
            "rg8",
            "--out-normal-y",
            "down",
        ],
    );
    assert!(out.contains("n.dds (64x64, normal, rg8, 7 levels"), "{out}");
    assert_eq!(&std::fs::read(dir.path("n.dds")).unwrap()[..4], b"DDS ");
    // A dry run writes nothing.
    let out = ok(
        &dir,
        &[
            "texture",
            "compress",
            "set/*.png",
            "--out-dir",
            "dry",
            "--dry-run",
        ],
    );
    assert_eq!(out.lines().count(), 3, "{out}");
    assert!(!dir.path("dry").exists());
    // One corrupt map among good ones: the others are written, the run ends in exit 2 naming it,
    // and nothing of the bad one is left.
    std::fs::write(
        dir.path("set/broken_albedo.png"),
        b"\x89PNG\r\n\x1a\nnot a png",
    )
    .unwrap();
    let o = relief(
        &dir.0,
        &[
            "texture",
            "compress",
            "set",
            "--out-dir",
            "out",
            "--zstd",
            "9",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    let line = error_line(&o);
    assert!(
        line.contains("1 of 4 files failed") && line.contains("broken_albedo.png"),
        "{line}"
    );
    let mut written: Vec<String> = std::fs::read_dir(dir.path("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    assert_eq!(
        written,
        [
            "dunes_albedo.ktx2",
            "dunes_height.ktx2",
            "dunes_normal.ktx2"
        ]
    );
    // What a kind cannot keep, and outputs that cannot be told apart, are refused up front.
    must_fail(
        &dir,
        &[
            "texture",
            "compress",
            "set/dunes_albedo.png",
            "-o",
            "a.ktx2",
            "--codec",
            "bc5",
        ],
        &["dunes_albedo.png", "bc7, bc1 or rgba8"],
    );
    must_fail(
        &dir,
        &["texture", "compress", "set", "-o", "x.ktx2"],
        &["--out-dir"],
    );
    must_fail(
        &dir,
        &[
            "texture",
            "compress",
            "set/dunes_height.png",
            "-o",
            "h.dds",
            "--zstd",
            "3",
        ],
        &["--zstd"],
    );
}
