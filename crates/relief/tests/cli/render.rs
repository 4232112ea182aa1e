//! `relief render`: the default scene, user maps and meshes, built-in materials, --compare,
//! tiling, turntables and EXR output.

use super::*;

#[test]
fn verbose_render_says_where_mip_chains_and_the_pyramid_were_built() {
    // Lavapipe's Vulkan renders every format relief's mip chains use: -v says they were all
    // drawn on the GPU; where an adapter cannot render a chain's format, -v names it. The exact
    // fields are built on the CPU, and -v says so with their time; a run whose techniques do
    // not read them (normal mapping) does not build them, and says so.
    let dir = Dir::new("verbose");
    for (name, backend) in [
        ("vulkan", relief_render::Backend::Vulkan),
        ("gl", relief_render::Backend::Gl),
    ] {
        let gpu = relief_render::Gpu::new(backend).unwrap_or_else(|e| {
            panic!("this test needs a {name} adapter (Mesa's lavapipe and llvmpipe; ./test installs them): {e}")
        });
        let cannot_render = |f: wgpu::TextureFormat| {
            !gpu.adapter
                .get_texture_format_features(f)
                .allowed_usages
                .contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
        };
        let o = relief(
            &dir.0,
            &[
                "render",
                "--backend",
                name,
                "--size",
                "32x32",
                "-v",
                "-o",
                "q.png",
            ],
        );
        assert!(o.status.success(), "{name}: {}", error_line(&o));
        let stderr = String::from_utf8_lossy(&o.stderr);
        let line = stderr
            .lines()
            .find(|l| l.starts_with("material "))
            .unwrap_or("");
        assert!(
            line.contains("mip chains built in") && line.contains("on the GPU"),
            "{name}: {line}"
        );
        assert!(
            line.contains("exact fields built in") && line.contains("ms on the CPU"),
            "{name}: {line}"
        );
        // What follows "render into: " lists the chains built on the CPU.
        let on_cpu = line.split("render into: ").nth(1).unwrap_or("");
        for (what, format) in [
            ("albedo", wgpu::TextureFormat::Rgba8UnormSrgb),
            ("normal map", relief_render::resources::NORMAL_FORMAT),
            ("height map", relief_render::resources::linear_format(&gpu)),
        ] {
            assert_eq!(
                on_cpu.contains(what),
                cannot_render(format),
                "{name} {what}: {line}"
            );
        }
        if name == "vulkan" {
            assert!(!line.contains("render into"), "{name}: {line}");
        }
        let o = relief(
            &dir.0,
            &[
                "render",
                "--backend",
                name,
                "--size",
                "32x32",
                "-v",
                "--technique",
                "normal",
                "-o",
                "n.png",
            ],
        );
        assert!(o.status.success(), "{name}: {}", error_line(&o));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            stderr.contains("exact fields not built (no technique drawn reads them)"),
            "{name}: {stderr}"
        );
    }
}

#[test]
fn default_render_writes_relief_png_at_1280x720() {
    let dir = Dir::new("default");
    let o = relief(&dir.0, &["render"]);
    assert!(o.status.success(), "{}", error_line(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("wrote relief.png"), "{stdout}");
    let img = image::open(dir.path("relief.png")).unwrap();
    assert_eq!((img.width(), img.height()), (1280, 720));
    assert_eq!(
        dir.files(),
        vec!["relief.png".to_string()],
        "temp files left"
    );
    // Lit: the middle of the picture is far brighter than the background corner.
    let rgb = img.to_rgb8();
    let corner = rgb.get_pixel(2, 2).0.iter().map(|&c| c as u32).sum::<u32>();
    let centre = rgb
        .get_pixel(640, 450)
        .0
        .iter()
        .map(|&c| c as u32)
        .sum::<u32>();
    assert!(centre > corner + 150, "centre {centre} corner {corner}");
}

#[test]
fn user_textures_and_meshes_render() {
    let dir = Dir::new("user");
    write_png(&dir.path("albedo.png"), 64, 64, image::ColorType::Rgb8);
    write_png(&dir.path("height.png"), 64, 64, image::ColorType::L16);
    std::fs::write(
        dir.path("tri.obj"),
        "v -1 0 -1\nv 1 0 -1\nv 0 0 1\nvt 0 1\nvt 1 1\nvt 0.5 0\nf 1/1 3/3 2/2\n",
    )
    .unwrap();
    for extra in [
        &["--mesh", "tri.obj"][..],
        &[
            "--mesh",
            "torus",
            "--technique",
            "pom",
            "--light",
            "1,2,2:ffcc88@4",
            "--light",
            "dir:-1,1,0.5:a0c0ff@0.5",
            "--shadows",
        ],
        &["--debug", "tangents", "--tangents", "edge", "--msaa", "1"],
    ] {
        let mut args = vec!["render", "--albedo", "albedo.png", "--height", "height.png"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--size", "96x64", "-o", "out.png"]);
        let o = relief(&dir.0, &args);
        assert!(o.status.success(), "{args:?}: {}", error_line(&o));
        let img = image::open(dir.path("out.png")).unwrap();
        assert_eq!((img.width(), img.height()), (96, 64));
    }
}

#[test]
fn built_in_materials_render_and_their_normals_follow_the_height_scale() {
    let dir = Dir::new("builtin");
    let render = |args: &[&str]| {
        let mut all = vec!["render", "--size", "96x64", "-o", "b.png"];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        (image::open(dir.path("b.png")).unwrap().to_rgb8(), stdout)
    };
    let mean_difference = |a: &image::RgbImage, b: &image::RgbImage| {
        let d: u64 = a
            .as_raw()
            .iter()
            .zip(b.as_raw())
            .map(|(&x, &y)| (x as i64 - y as i64).unsigned_abs())
            .sum();
        d as f64 / a.as_raw().len() as f64
    };
    let (bricks, _) = render(&[]);
    let mut seen = vec![bricks.clone()];
    for name in ["bricks", "steps:256", "dunes:256", "noise:64"] {
        let (img, stdout) = render(&["--builtin", name]);
        let base = name.split(':').next().unwrap();
        assert!(stdout.contains(&format!(", {base})")), "{stdout}");
        if name == "bricks" {
            // The default scene is the built-in bricks.
            assert_eq!(mean_difference(&img, &bricks), 0.0);
        } else {
            for other in &seen {
                assert!(
                    mean_difference(&img, other) > 1.0,
                    "{name} draws as another"
                );
            }
            seen.push(img);
        }
    }
    // Normal mapping alone (no parallax) lights the dunes' slopes as deep as --height-scale
    // says: near scale 0 it is the vertex lighting, and it departs from it as the relief
    // deepens.
    let off_flat = |scale: &str| {
        let look = |technique| {
            render(&[
                "--builtin",
                "dunes:64",
                "--technique",
                technique,
                "--height-scale",
                scale,
            ])
            .0
        };
        mean_difference(&look("normal"), &look("flat"))
    };
    let (shallow, deep) = (off_flat("0.001"), off_flat("0.2"));
    assert!(
        shallow < 0.5 && deep > 3.0,
        "off flat lighting by {shallow} at 0.001, {deep} at 0.2"
    );
    // A mesh file's materials give way to it.
    std::fs::write(
        dir.path("tri.obj"),
        "v -1 0 -1\nv 1 0 -1\nv 0 0 1\nvt 0 1\nvt 1 1\nvt 0.5 0\nf 1/1 3/3 2/2\n",
    )
    .unwrap();
    let (_, stdout) = render(&["--mesh", "tri.obj", "--builtin", "steps:32"]);
    assert!(stdout.contains("tri.obj, steps)"), "{stdout}");
    std::fs::remove_file(dir.path("b.png")).unwrap();
    must_fail(
        &dir,
        &["render", "--builtin", "marble"],
        &["marble", "noise"],
    );
    must_fail(
        &dir,
        &["render", "--builtin", "noise:7"],
        &["7", "16..=4096"],
    );
    must_fail(
        &dir,
        &["render", "--builtin", "noise:big"],
        &["big", "16..=4096"],
    );
    must_fail(
        &dir,
        &["render", "--builtin", "steps", "--height", "h.png"],
        &["--builtin", "--height"],
    );
}

#[test]
fn an_exported_built_in_renders_as_the_built_in_itself() {
    let dir = Dir::new("export");
    let o = relief(
        &dir.0,
        &[
            "texture",
            "export",
            "steps:64",
            "--out",
            "set",
            "--height-scale",
            "0.1",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let mut files: Vec<String> = std::fs::read_dir(dir.path("set"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        ["steps_albedo.png", "steps_height.png", "steps_normal.png"]
    );
    // Read back as a texture-set folder, the maps give the built-in's picture: 16-bit height
    // and normals, 8-bit albedo as the built-in's own.
    let render = |args: &[&str], out: &str| {
        let mut all = vec![
            "render",
            "--height-scale",
            "0.1",
            "--size",
            "96x64",
            "-o",
            out,
        ];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"));
        image::open(dir.path(out)).unwrap().to_rgb8()
    };
    let folder = render(&["--material", "set"], "f.png");
    let builtin = render(&["--builtin", "steps:64"], "b.png");
    let diff = mean_diff(&folder, &builtin);
    assert!(
        diff < 0.1,
        "the exported set renders {diff} off the built-in on average"
    );
    std::fs::write(dir.path("afile"), b"x").unwrap();
    must_fail(
        &dir,
        &["texture", "export", "noise:16", "--out", "afile"],
        &["afile", "cannot create"],
    );
    must_fail(&dir, &["texture", "export", "marble"], &["marble", "noise"]);
}

#[test]
fn options_that_change_nothing_for_the_technique_get_a_note() {
    let dir = Dir::new("unused");
    let notes = |args: &[&str]| {
        let mut all = vec!["render", "--size", "16x16", "-o", "n.png"];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        String::from_utf8_lossy(&o.stderr)
            .lines()
            .filter(|l| l.starts_with("note:"))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let n = notes(&[
        "--technique",
        "normal",
        "--shadows",
        "exact",
        "--depth-offset",
    ]);
    assert!(
        n.len() == 1
            && n[0].contains("--shadows exact and --depth-offset have no effect")
            && n[0].contains("--technique normal"),
        "{n:?}"
    );
    let n = notes(&["--layers", "4,8", "--refine", "9", "--offset-limit"]);
    assert_eq!(n.len(), 3, "{n:?}");
    assert!(n[0].contains("--layers 4,8") && n[0].contains("steep, pom and relief"));
    assert!(n[1].contains("--refine 9") && n[2].contains("--offset-limit"));
    let n = notes(&["--penumbra-planes", "5", "--shadows", "exact"]);
    assert!(
        n.len() == 1 && n[0].contains("--penumbra-planes 5"),
        "{n:?}"
    );
    // Where an option acts on a technique drawn, nothing is said.
    for quiet in [
        &["--technique", "pom", "--layers", "4,8"][..],
        &[
            "--compare",
            "normal,relief",
            "--shadows",
            "--refine",
            "9",
            "--layers",
            "4,8",
        ],
        &[
            "--shadows",
            "exact",
            "--light-angle",
            "2",
            "--penumbra-planes",
            "5",
        ],
        &[
            "--shadows",
            "exact",
            "--light",
            "1,1,1~r0.1",
            "--penumbra-planes",
            "5",
        ],
    ] {
        assert!(notes(quiet).is_empty(), "{quiet:?}: {:?}", notes(quiet));
    }
}

#[test]
fn compare_tiles_the_techniques() {
    let dir = Dir::new("compare");
    let o = relief(
        &dir.0,
        &[
            "render",
            "--compare",
            "flat,pom,exact,relief",
            "--size",
            "80x48",
            "-o",
            "c.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let img = image::open(dir.path("c.png")).unwrap();
    // Four tiles: 2 × 2.
    assert_eq!((img.width(), img.height()), (160, 96));
    // Each tile differs from the others (different techniques), and the labels are drawn (white).
    let rgb = img.to_rgb8();
    assert!(rgb.pixels().any(|p| p.0 == [255, 255, 255]));
    // Five: three per row, the empty sixth tile opaque and the background's colour (the first
    // tile's corner below its label).
    let o = relief(
        &dir.0,
        &[
            "render",
            "--compare",
            "flat,normal,pom,exact,relief",
            "--size",
            "80x48",
            "-o",
            "c5.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    // A heatmap view tiles each technique's heatmap: error against the CPU reference, with
    // each technique's figures on stderr (before, the first technique's alone was drawn).
    let o = relief(
        &dir.0,
        &[
            "render",
            "--compare",
            "pom,exact",
            "--debug",
            "error",
            "--size",
            "160x90",
            "-o",
            "ce.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("pom: hit error") && stderr.contains("exact: hit error"),
        "{stderr}"
    );
    let tiled = image::open(dir.path("ce.png")).unwrap().to_rgb8();
    let single = |t: &str| {
        let o = relief(
            &dir.0,
            &[
                "render",
                "--technique",
                t,
                "--debug",
                "error",
                "--size",
                "160x90",
                "-o",
                "e.png",
            ],
        );
        assert!(o.status.success(), "{}", error_line(&o));
        image::open(dir.path("e.png")).unwrap().to_rgb8()
    };
    let (pom, exact) = (single("pom"), single("exact"));
    assert_eq!(tiled.dimensions(), (2 * pom.width(), pom.height()));
    // Below the labels, each tile is that technique's own heatmap.
    let below = |img: &image::RgbImage, x: u32| {
        image::imageops::crop_imm(img, x, 40, 160, img.height() - 40).to_image()
    };
    assert_eq!(below(&tiled, 0), below(&pom, 0));
    assert_eq!(below(&tiled, 160), below(&exact, 0));
    assert_ne!(below(&pom, 0), below(&exact, 0));
    let img = image::open(dir.path("c5.png")).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (240, 96));
    let background = *img.get_pixel(1, 46);
    assert_eq!(background.0[3], 255);
    for y in 48..96 {
        for x in 160..240 {
            assert_eq!(*img.get_pixel(x, y), background, "({x}, {y})");
        }
    }
    must_fail(&dir, &["render", "--compare", "pom,nope"], &["nope"]);
    // On GL too, whose adapter cannot render the RGBA32F target the sample counts were read
    // from (they come from a half-float one there): below the labels, the tiles are Vulkan's.
    let mut halves = Vec::new();
    for backend in ["vulkan", "gl"] {
        let out = format!("{backend}.png");
        let o = relief(
            &dir.0,
            &[
                "render",
                "--compare",
                "normal,exact",
                "--size",
                "80x48",
                "--backend",
                backend,
                "-o",
                &out,
            ],
        );
        assert!(o.status.success(), "{backend}: {}", error_line(&o));
        let img = image::open(dir.path(&out)).unwrap().to_rgb8();
        assert_eq!((img.width(), img.height()), (160, 48), "{backend}");
        halves.push(image::imageops::crop_imm(&img, 0, 24, 160, 24).to_image());
    }
    let diff = mean_diff(&halves[0], &halves[1]);
    assert!(
        diff < 1.0,
        "GL's tiles differ from Vulkan's by {diff} on average"
    );
}

#[test]
fn steps_view_has_a_legend() {
    let dir = Dir::new("steps");
    let o = relief(
        &dir.0,
        &[
            "render",
            "--debug",
            "steps",
            "--technique",
            "pom",
            "--size",
            "160x90",
            "-o",
            "s.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let img = image::open(dir.path("s.png")).unwrap();
    assert_eq!(img.width(), 160);
    assert!(img.height() > 90, "no legend strip");
    must_fail(&dir, &["render", "--debug", "hit"], &["hit"]);
    must_fail(&dir, &["render", "--debug", "ray"], &["ray", "internal"]);
    // The error view: exact is exact, so the heatmap is all "0" (blue) where the quad is.
    let o = relief(
        &dir.0,
        &[
            "render",
            "--debug",
            "error",
            "--technique",
            "exact",
            "--size",
            "96x64",
            "-o",
            "e.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("hit error mean"), "{stderr}");
    let img = image::open(dir.path("e.png")).unwrap().to_rgb8();
    assert_eq!(img.get_pixel(48, 40).0, [0, 0, 255]);
    // Off the quad the reference traces the shader's own rays, read back: exact is exact on
    // curved meshes too, tiled or not, and POM is not.
    let p99 = |args: &[&str]| {
        let mut all = vec![
            "render", "--debug", "error", "--size", "96x64", "-o", "e.png",
        ];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        number_after(&String::from_utf8_lossy(&o.stderr), "p99")
    };
    for mesh in ["sphere", "torus"] {
        let exact = p99(&["--mesh", mesh, "--height-scale", "0.06"]);
        let tiled = p99(&[
            "--mesh",
            mesh,
            "--height-scale",
            "0.06",
            "--uv-scale",
            "4,2",
        ]);
        let pom = p99(&[
            "--mesh",
            mesh,
            "--height-scale",
            "0.06",
            "--technique",
            "pom",
        ]);
        assert!(
            exact <= 0.5 && tiled <= 0.5 && pom > 2.0,
            "{mesh}: p99 exact {exact}, tiled {tiled}, pom {pom}"
        );
    }
}

#[test]
fn uv_scale_tiles_the_material_as_a_tiled_texture_set_would() {
    let dir = Dir::new("uv-scale");
    let o = relief(
        &dir.0,
        &[
            "texture",
            "export",
            "steps:64",
            "--out",
            "one",
            "--height-scale",
            "0.1",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    // The same maps tiled 2 × 2 into one texture set, each at its own bit depth.
    std::fs::create_dir_all(dir.path("four")).unwrap();
    let one = |f: &str| image::open(dir.path("one").join(f)).unwrap();
    let four = |f: &str| dir.path("four").join(f);
    tiled(&one("steps_albedo.png").to_rgb8(), 2)
        .save(four("steps_albedo.png"))
        .unwrap();
    tiled(&one("steps_normal.png").to_rgb16(), 2)
        .save(four("steps_normal.png"))
        .unwrap();
    tiled(&one("steps_height.png").to_luma16(), 2)
        .save(four("steps_height.png"))
        .unwrap();
    let render = |args: &[&str], out: &str| {
        let mut all = vec!["render", "--size", "96x64", "-o", out];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        (
            image::open(dir.path(out)).unwrap().to_rgb8(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    for technique in ["exact", "pom", "normal"] {
        let t = ["--technique", technique];
        // Twice over the quad at scale h is the 2 × 2 set once at h / 2 (the height scale is
        // in UV units of one repeat): the same relief, the same mip levels.
        let (a, _) = render(
            &[
                &t[..],
                &[
                    "--material",
                    "one",
                    "--uv-scale",
                    "2",
                    "--height-scale",
                    "0.1",
                ],
            ]
            .concat(),
            "a.png",
        );
        let (b, _) = render(
            &[&t[..], &["--material", "four", "--height-scale", "0.05"]].concat(),
            "b.png",
        );
        let (c, _) = render(
            &[&t[..], &["--material", "one", "--height-scale", "0.1"]].concat(),
            "c.png",
        );
        let same = mean_diff(&a, &b);
        let untiled = mean_diff(&a, &c);
        eprintln!("{technique}: {same:.3} off the tiled set, {untiled:.3} off one repeat");
        assert!(
            same < 0.3 && untiled > 5.0,
            "{technique}: tiled by --uv-scale {same} off the tiled set, {untiled} off one repeat"
        );
    }
    // The CPU reference tiles as the shader does: exact stays exact.
    let (_, stderr) = render(
        &[
            "--builtin",
            "steps:64",
            "--uv-scale",
            "2,3",
            "--height-scale",
            "0.1",
            "--debug",
            "error",
        ],
        "e.png",
    );
    let p99 = number_after(&stderr, "p99");
    assert!(p99 <= 0.5, "exact's p99 at --uv-scale 2,3: {stderr}");
    // --silhouette keeps the tiled quad whole (its UVs span [0, 2]) and still cuts its rim.
    let background = |img: &image::RgbImage| img.pixels().filter(|p| p.0 == [255, 0, 255]).count();
    let sil = |scale: &str| {
        let args = [
            "--eye",
            "0,0.8,2.4",
            "--background",
            "ff00ff",
            "--uv-scale",
            scale,
        ];
        let (plain, _) = render(&args, "p.png");
        let (cut, _) = render(&[&args[..], &["--silhouette"]].concat(), "s.png");
        (background(&plain), background(&cut))
    };
    let (plain1, cut1) = sil("1");
    let (plain2, cut2) = sil("2");
    assert!(
        cut1 > plain1 && cut2 > plain2,
        "the rim is cut: {cut1} > {plain1}, {cut2} > {plain2}"
    );
    let quad = (96 * 64 - plain1) as f64;
    assert!(
        ((cut2 - plain2) as f64) < 2.0 * (cut1 - plain1) as f64
            && ((cut2 - plain2) as f64) < 0.2 * quad,
        "tiled, the silhouette cuts {} pixels of {quad}, untiled {}",
        cut2 - plain2,
        cut1 - plain1
    );
    must_fail(
        &dir,
        &["render", "--uv-scale", "0"],
        &["UV scale", "(0, 1024]"],
    );
    must_fail(
        &dir,
        &["render", "--uv-scale", "-2,1"],
        &["UV scale", "-2,1"],
    );
    must_fail(&dir, &["render", "--uv-scale", "1,2,3"], &["U,V"]);
}

/// The frames of an animated PNG as RGB images, and its delay in seconds.
fn apng_frames(path: &Path) -> (Vec<image::RgbImage>, f64) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let n = reader
        .info()
        .animation_control
        .expect("an animated PNG")
        .num_frames;
    let fc = reader.info().frame_control.unwrap();
    let delay = fc.delay_num as f64 / fc.delay_den as f64;
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let frames = (0..n)
        .map(|_| {
            let info = reader.next_frame(&mut buf).unwrap();
            let rgba = image::RgbaImage::from_raw(
                info.width,
                info.height,
                buf[..info.buffer_size()].to_vec(),
            );
            image::DynamicImage::ImageRgba8(rgba.unwrap()).to_rgb8()
        })
        .collect();
    (frames, delay)
}

#[test]
fn a_turntable_is_an_animated_png_of_the_turning_view() {
    let dir = Dir::new("turntable");
    let base = [
        "render", "--size", "64x48", "--msaa", "1", "--target", "0,0,0",
    ];
    let run = |args: &[&str]| {
        let o = relief(&dir.0, &[&base[..], args].concat());
        assert!(o.status.success(), "{args:?}: {}", error_line(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let still = |eye: glam::DVec3| {
        let eye = format!("{:.6},{:.6},{:.6}", eye.x, eye.y, eye.z);
        run(&["--eye", &eye, "-o", "still.png"]);
        image::open(dir.path("still.png")).unwrap().to_rgb8()
    };
    // A whole turn in four frames: the camera at 0°, 90°, 180° and 270° about +Y.
    let stdout = run(&["--eye", "0,1,2", "--turntable", "4", "-o", "t.png"]);
    assert!(stdout.contains("4 frames at 24 fps"), "{stdout}");
    let (frames, delay) = apng_frames(&dir.path("t.png"));
    assert_eq!(frames.len(), 4);
    assert!((delay - 1.0 / 24.0).abs() < 1e-3, "delay {delay}");
    assert_eq!(
        mean_diff(&frames[0], &still(glam::DVec3::new(0.0, 1.0, 2.0))),
        0.0
    );
    // Right-handed about +Y, (0, 0, 2) turns to (2, 0, 0).
    let quarter = mean_diff(&frames[1], &still(glam::DVec3::new(2.0, 1.0, 0.0)));
    assert!(quarter < 0.2, "frame 1 is {quarter} off the view from +x");
    for i in 0..4 {
        for j in i + 1..4 {
            assert!(
                mean_diff(&frames[i], &frames[j]) > 1.0,
                "frames {i} and {j} are alike"
            );
        }
    }
    // A 40° swing: +20° a quarter through, back through 0 at half way, -20° at three quarters.
    run(&[
        "--eye",
        "0,1,2",
        "--turntable",
        "4:40",
        "--fps",
        "10",
        "-o",
        "s.png",
    ]);
    let (swing, delay) = apng_frames(&dir.path("s.png"));
    assert!((delay - 0.1).abs() < 1e-3, "delay {delay}");
    assert_eq!(mean_diff(&swing[0], &swing[2]), 0.0);
    let a = 20f64.to_radians();
    let plus = mean_diff(
        &swing[1],
        &still(glam::DVec3::new(2.0 * a.sin(), 1.0, 2.0 * a.cos())),
    );
    let minus = mean_diff(
        &swing[3],
        &still(glam::DVec3::new(-2.0 * a.sin(), 1.0, 2.0 * a.cos())),
    );
    assert!(
        plus < 0.2 && minus < 0.2,
        "swing frames {plus} and {minus} off their stills"
    );
    // A plain PNG reader shows the first frame.
    assert_eq!(image::open(dir.path("s.png")).unwrap().to_rgb8(), swing[0]);
    must_fail(
        &dir,
        &["render", "--turntable", "1"],
        &["turntable", "2..=720"],
    );
    must_fail(
        &dir,
        &["render", "--turntable", "8:0"],
        &["turntable", "(0, 360]"],
    );
    must_fail(
        &dir,
        &["render", "--turntable", "8:400"],
        &["400", "(0, 360]"],
    );
    must_fail(
        &dir,
        &["render", "--turntable", "many"],
        &["many", "frame count"],
    );
    must_fail(
        &dir,
        &["render", "--turntable", "8", "--fps", "0"],
        &["fps", "1..=100"],
    );
}

#[test]
fn an_exr_output_holds_the_linear_radiance_unclamped() {
    let dir = Dir::new("exr");
    let render = |out: &str, args: &[&str]| {
        let mut all = vec!["render", "--size", "96x64", "-o", out];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
    };
    let encode = |c: f32| {
        let c = c.clamp(0.0, 1.0);
        let s = if c <= 0.0031308 {
            12.92 * c
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0).round() as u8
    };
    // The same picture as the PNG, before encoding (half floats: within a level of it).
    render("a.png", &[]);
    render("a.exr", &[]);
    let png = image::open(dir.path("a.png")).unwrap().to_rgb8();
    let exr = image::open(dir.path("a.exr")).unwrap().into_rgba32f();
    let encoded = image::RgbImage::from_fn(96, 64, |x, y| {
        let p = exr.get_pixel(x, y).0;
        image::Rgb([encode(p[0]), encode(p[1]), encode(p[2])])
    });
    let d = mean_diff(&png, &encoded);
    assert!(d < 0.5, "the EXR, encoded, is {d} off the PNG");
    // A light too bright for 8 bits: the PNG clips at 255, the EXR keeps the radiance.
    let bright = ["--light", "0.6,0.8,0.2@40"];
    render("b.png", &bright);
    render("b.exr", &bright);
    let png_max = image::open(dir.path("b.png"))
        .unwrap()
        .to_rgb8()
        .pixels()
        .map(|p| p.0[0])
        .max();
    let exr = image::open(dir.path("b.exr")).unwrap().into_rgba32f();
    let exr_max = exr.pixels().map(|p| p.0[0]).fold(0.0f32, f32::max);
    assert_eq!(png_max, Some(255));
    assert!(exr_max > 2.0, "brightest red in the EXR: {exr_max}");
    must_fail(
        &dir,
        &["render", "-o", "c.exr", "--compare", "pom,exact"],
        &["--compare", ".png"],
    );
    must_fail(
        &dir,
        &["render", "-o", "c.exr", "--turntable", "4"],
        &["--turntable", ".png"],
    );
    must_fail(
        &dir,
        &["render", "-o", "c.exr", "--debug", "error"],
        &["heatmap", ".png"],
    );
    must_fail(&dir, &["render", "-o", "c.jpg"], &["c.jpg", ".png", ".exr"]);
}

#[test]
fn maps_that_do_not_tile_are_warned_about_when_tiled() {
    let dir = Dir::new("seams");
    // A smooth relief with 1.3 waves across x: its left and right edges do not meet.
    let tau = std::f32::consts::TAU;
    let field = |x: u32| 0.5 + 0.4 * (tau * 1.3 * x as f32 / 64.0).sin();
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(64, 64, |x, _| {
        image::Luma([(field(x) * 65535.0) as u16])
    })
    .save(dir.path("h.png"))
    .unwrap();
    image::RgbImage::from_fn(64, 64, |x, y| {
        image::Rgb([(x * 4) as u8, 90, (y * 2) as u8])
    })
    .save(dir.path("a.png"))
    .unwrap();
    let warnings = |args: &[&str]| {
        let mut all = vec![
            "render", "--size", "32x32", "-o", "o.png", "--albedo", "a.png", "--height", "h.png",
        ];
        all.extend_from_slice(args);
        let o = relief(&dir.0, &all);
        assert!(o.status.success(), "{all:?}: {}", error_line(&o));
        String::from_utf8_lossy(&o.stderr)
            .lines()
            .filter(|l| l.contains("does not tile"))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert!(
        warnings(&[]).is_empty(),
        "untiled, a seam is not shown: {:?}",
        warnings(&[])
    );
    let tiled = warnings(&["--uv-scale", "3"]);
    assert_eq!(tiled.len(), 2, "{tiled:?}");
    assert!(
        tiled[0].contains("albedo a.png")
            && tiled[0].contains("left and right")
            && tiled[0].contains("top and bottom")
    );
    assert!(
        tiled[1].contains("height map h.png")
            && tiled[1].contains("left and right")
            && !tiled[1].contains("top and bottom")
    );
    // The built-in materials tile.
    let o = relief(
        &dir.0,
        &[
            "render",
            "--size",
            "32x32",
            "-o",
            "o.png",
            "--uv-scale",
            "3",
        ],
    );
    assert!(!String::from_utf8_lossy(&o.stderr).contains("does not tile"));
    // `texture check` says so of a normal map and of the height map it is checked against.
    let o = relief(
        &dir.0,
        &[
            "texture",
            "normal-from-height",
            "h.png",
            "-o",
            "n.png",
            "--border",
            "clamp",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let o = relief(&dir.0, &["texture", "check", "n.png", "--height", "h.png"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("height map h.png: tiling: it does not tile"),
        "{out}"
    );
}

#[test]
fn exact_stays_exact_under_any_tiling() {
    // The built-in quad as an OBJ, so that the reference traces the shader's own rays: at
    // --uv-scale 1024 the texel coordinates reach 262144, where an f32 ulp (1/32 texel) is far
    // over the tracer's boundary nudge; the tracer walks from the first tile and stays exact
    // (before it did, p99 was 17.6 texels here).
    let dir = Dir::new("big-uv");
    std::fs::write(
        dir.path("q.obj"),
        "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvn 0 1 0\nvt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\n\
         f 1/1/1 4/4/1 3/3/1\nf 1/1/1 3/3/1 2/2/1\n",
    )
    .unwrap();
    let args = [
        "render",
        "--mesh",
        "q.obj",
        "--builtin",
        "noise:256",
        "--height-scale",
        "0.1",
        "--uv-scale",
        "1024",
        // The 55° view the built-in quad has, 3.1 away (the first default of a level mesh).
        "--eye",
        "0,1.775,2.556",
        "--target",
        "0,0,0",
        "--debug",
        "error",
        "--size",
        "128x96",
        "-o",
        "e.png",
    ];
    let o = relief(&dir.0, &args);
    assert!(o.status.success(), "{}", error_line(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let (p99, max) = (number_after(&stderr, "p99"), number_after(&stderr, "max"));
    assert!(p99 <= 0.5 && max <= 0.5, "{stderr}");
}

#[test]
fn the_height_map_goes_up_only_where_a_technique_drawn_reads_it() {
    // -v's texture split: `normal` and `exact` with exact shadows upload no height texture
    // (one texel stands in; exact's fields come from the map), `pom` and soft shadows do, and
    // `--compare normal,pom` does for both.
    let dir = Dir::new("heights-upload");
    let run = |more: &[&str]| {
        let args = [
            &[
                "render",
                "--builtin",
                "bricks:128",
                "--size",
                "48x32",
                "-v",
                "-o",
                "h.png",
            ][..],
            more,
        ]
        .concat();
        let o = relief(&dir.0, &args);
        assert!(o.status.success(), "{}", error_line(&o));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    for more in [
        &["--technique", "normal"][..],
        &["--technique", "exact", "--shadows", "exact"][..],
    ] {
        let log = run(more);
        assert!(log.contains("height map not uploaded"), "{more:?}: {log}");
        assert!(!log.contains("heights R16"), "{more:?}: {log}");
    }
    for more in [
        &["--technique", "pom"][..],
        &["--technique", "exact", "--shadows", "soft"][..],
        &["--compare", "normal,pom"][..],
    ] {
        let log = run(more);
        assert!(
            log.contains("heights R16") && !log.contains("not uploaded"),
            "{more:?}: {log}"
        );
    }
}
