//! Bad input of every kind: the message names the thing, the exit code is 2, nothing is written.

use super::*;

#[test]
fn headless_runs_without_xdg_runtime_dir_print_no_driver_error() {
    // libwayland, probed through EGL by wgpu's GL backend, prints "error: XDG_RUNTIME_DIR is
    // invalid..." when the variable is missing (as on CI and in containers); relief points it
    // at a private folder first, so stderr has nothing that reads like a failure.
    let dir = Dir::new("xdg");
    let o = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(["render", "--size", "32x32", "-o", "q.png"])
        .current_dir(&dir.0)
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", error_line(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("XDG_RUNTIME_DIR"), "{stderr}");
}

#[test]
fn missing_and_corrupt_images_are_named() {
    let dir = Dir::new("images");
    must_fail(
        &dir,
        &["render", "--albedo", "nope.png"],
        &["nope.png", "not found"],
    );
    std::fs::write(dir.path("bad.png"), b"\x89PNG\r\n\x1a\ngarbage").unwrap();
    must_fail(
        &dir,
        &["render", "--normal", "bad.png"],
        &["bad.png", "not a readable image"],
    );
    std::fs::write(dir.path("notes.tga"), b"hello").unwrap();
    must_fail(&dir, &["render", "--height", "notes.tga"], &["notes.tga"]);
}

#[test]
fn wrong_channel_counts_are_refused() {
    let dir = Dir::new("channels");
    write_png(&dir.path("gray.png"), 8, 8, image::ColorType::L8);
    write_png(&dir.path("colour.png"), 8, 8, image::ColorType::Rgb8);
    must_fail(
        &dir,
        &["render", "--normal", "gray.png"],
        &["gray.png", "channel"],
    );
    must_fail(&dir, &["render", "--height", "colour.png"], &["colour.png"]);
    // A height map saved as RGB, given as the normal map: refused, pointing to --height.
    let ramp = image::RgbImage::from_fn(8, 8, |x, y| image::Rgb([(x * 30 + y) as u8; 3]));
    ramp.save(dir.path("gray_rgb.png")).unwrap();
    must_fail(
        &dir,
        &["render", "--normal", "gray_rgb.png"],
        &["gray_rgb.png", "grayscale", "--height"],
    );
}

#[test]
fn bad_meshes_are_named() {
    let dir = Dir::new("meshes");
    must_fail(
        &dir,
        &["render", "--mesh", "gone.obj"],
        &["gone.obj", "not found"],
    );
    std::fs::write(dir.path("nouv.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    // Without texture coordinates it is mapped triplanar, unless --mapping uv asks for them.
    must_fail(
        &dir,
        &["render", "--mesh", "nouv.obj", "--mapping", "uv"],
        &["nouv.obj", "texture coordinates"],
    );
    std::fs::write(
        dir.path("nan.obj"),
        "v 0 0 0\nv nan 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    must_fail(&dir, &["render", "--mesh", "nan.obj"], &["nan.obj"]);
    std::fs::write(
        dir.path("flat.obj"),
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    must_fail(&dir, &["render", "--mesh", "flat.obj"], &["flat.obj"]);
    must_fail(&dir, &["render", "--mesh", "teapot"], &["teapot", "quad"]);
    // Some degenerate triangles among good ones render, and -v counts them: one with zero area,
    // one with zero UV area.
    std::fs::write(
        dir.path("mixed.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n\
         f 1/1 2/2 3/3\nf 1/1 2/2 4/3\nf 2/1 5/1 3/1\n",
    )
    .unwrap();
    let o = relief(
        &dir.0,
        &[
            "render",
            "--mesh",
            "mixed.obj",
            "--size",
            "32x32",
            "-v",
            "-o",
            "m.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("of 3 triangles, 1 have zero area") && err.contains("1 zero UV area"),
        "{err}"
    );
}

#[test]
fn textures_over_the_device_limit_are_refused() {
    let dir = Dir::new("limit");
    // 40000 wide is beyond every current device's 2D limit (lavapipe: 16384).
    write_png(&dir.path("wide.png"), 40000, 1, image::ColorType::L8);
    must_fail(
        &dir,
        &["render", "--height", "wide.png", "--strict"],
        &["wide.png", "texture limit"],
    );
    // Without --strict it is downscaled by whole mip levels, with a warning naming it.
    let o = relief(
        &dir.0,
        &[
            "render", "--height", "wide.png", "--size", "32x32", "-o", "w.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("warning:") && stderr.contains("wide.png") && stderr.contains("downscaled"),
        "{stderr}"
    );
}

#[test]
fn a_target_the_device_cannot_hold_is_an_error_not_a_panic() {
    // The largest size --size accepts, with 4× MSAA: 10 GiB of target, attachments and
    // readback. lavapipe cannot allocate it (wgpu's default handler panicked with exit 101);
    // a device that can must render it.
    // Under the default budget (half of this machine's memory, or less) it is refused before
    // the device is asked; with the budget raised, the device's own failure is named.
    let dir = Dir::new("target-memory");
    if relief_core::image_io::default_memory_budget() < 17 << 30 {
        must_fail(
            &dir,
            &[
                "render",
                "--size",
                "16384x16384",
                "--msaa",
                "4",
                "-o",
                "big.png",
            ],
            &["--size 16384x16384", "--max-memory"],
        );
    }
    let args = [
        "--max-memory",
        "64G",
        "render",
        "--size",
        "16384x16384",
        "--msaa",
        "4",
        "-o",
        "big.png",
    ];
    let o = relief(&dir.0, &args);
    if o.status.success() {
        assert!(dir.path("big.png").exists());
        return;
    }
    let line = error_line(&o);
    assert_eq!(o.status.code(), Some(2), "{line}");
    for needle in ["16384×16384", "4× MSAA", "ran out of memory", "MiB"] {
        assert!(line.contains(needle), "`{line}` lacks `{needle}`");
    }
    assert!(dir.files().is_empty(), "{:?}", dir.files());
}

#[test]
fn unknown_option_values_are_refused() {
    let dir = Dir::new("options");
    must_fail(&dir, &["render", "--technique", "magic"], &["magic", "pom"]);
    must_fail(&dir, &["render", "--debug", "xray"], &["xray"]);
    must_fail(&dir, &["render", "--tangents", "guess"], &["guess"]);
    must_fail(&dir, &["render", "--normal-y", "sideways"], &["sideways"]);
    must_fail(&dir, &["render", "--size", "0x10"], &["0x10"]);
    must_fail(&dir, &["render", "--msaa", "8"], &["8"]);
    must_fail(&dir, &["render", "--light", "1,2"], &["1,2"]);
    must_fail(&dir, &["render", "--light", "1,2,3:zzzzzz"], &["zzzzzz"]);
    must_fail(
        &dir,
        &["render", "--light", "dir:0,0,0"],
        &["dir:0,0,0", "no direction"],
    );
    must_fail(&dir, &["render", "--light", "dir:1,2"], &["1,2"]);
    must_fail(&dir, &["render", "--height-scale", "nan"], &["nan"]);
    // Values that start with a minus sign are values, refused with the option's own range.
    must_fail(
        &dir,
        &["render", "--height-scale", "-0.1"],
        &["-0.1", "0..=1"],
    );
    must_fail(&dir, &["render", "--light-angle", "-2"], &["-2", "0..=45"]);
    must_fail(&dir, &["render", "--fov", "-5"], &["-5", "1..=170"]);
    must_fail(&dir, &["render", "--layers", "-1,8"], &["-1,8", "MIN,MAX"]);
    must_fail(
        &dir,
        &["render", "--penumbra-planes", "-1"],
        &["-1", "1..=8"],
    );
    must_fail(&dir, &["bench", "--angles", "-30"], &["-30", "0..89.5"]);
    must_fail(&dir, &["bench", "--frames", "0"], &["0", "1..=10000"]);
    must_fail(&dir, &["render", "--shadows", "hard"], &["hard", "exact"]);
    must_fail(&dir, &["render", "--light-angle", "60"], &["60", "0..=45"]);
    must_fail(
        &dir,
        &["render", "--light-angle", "nan"],
        &["nan", "degrees"],
    );
    must_fail(
        &dir,
        &["render", "--light", "dir:1,1,1~90"],
        &["90", "0..=45"],
    );
    must_fail(
        &dir,
        &["render", "--light", "1,2,3~wide"],
        &["wide", "degrees"],
    );
    must_fail(&dir, &["render", "--light", "1,2,3~r-1"], &["-1", "radius"]);
    must_fail(
        &dir,
        &["render", "--light", "dir:1,2,3~r0.1"],
        &["~r0.1", "directional light has no radius"],
    );
    // wgpu's GL backend cannot render the float targets the accuracy harness reads back.
    must_fail(
        &dir,
        &[
            "render",
            "--backend",
            "gl",
            "--debug",
            "error",
            "--size",
            "32x24",
        ],
        &["Gl adapter", "Rgba32Float", "--backend vulkan"],
    );

    must_fail(
        &dir,
        &["render", "--eye", "0,0,0.15", "--target", "0,0,0.15"],
        &["same point"],
    );
    must_fail(&dir, &["render", "-o", "out.jpg"], &["out.jpg", ".png"]);
}

#[test]
fn negative_coordinates_are_values() {
    // `--light -1,1,0` is a light on the quad's -x side, not an unknown option `-1`: one half
    // of the image is then the brighter, and with `1,1,0` the other (a camera above the quad,
    // at a negative z, sees both the same way round).
    let dir = Dir::new("negative");
    let mut contrast = Vec::new();
    for (light, out) in [("-1,1,0", "minus.png"), ("1,1,0", "plus.png")] {
        let o = relief(
            &dir.0,
            &[
                "render",
                "--technique",
                "normal",
                "--light",
                light,
                "--eye",
                "0,2,-0.5",
                "--size",
                "64x64",
                "-o",
                out,
            ],
        );
        assert!(o.status.success(), "{light}: {}", error_line(&o));
        let img = image::open(dir.path(out)).unwrap().to_luma8();
        let mean = |x0: u32, x1: u32| {
            let px: Vec<f64> = (0..64)
                .flat_map(|y| (x0..x1).map(move |x| (x, y)))
                .map(|(x, y)| img.get_pixel(x, y)[0] as f64)
                .collect();
            px.iter().sum::<f64>() / px.len() as f64
        };
        contrast.push(mean(0, 32) - mean(32, 64));
    }
    assert!(
        contrast[0].abs() > 5.0 && contrast[1].abs() > 5.0 && contrast[0] * contrast[1] < 0.0,
        "left minus right half, light at -x and at +x: {contrast:?}"
    );
}

#[test]
fn no_adapter_says_how_to_get_one() {
    let dir = Dir::new("adapter");
    // The Vulkan loader pointed at a driver list that does not exist finds no adapter.
    let before = dir.files();
    let o = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(["render", "--backend", "vulkan", "--size", "8x8"])
        .current_dir(&dir.0)
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    let line = error_line(&o);
    assert_eq!(o.status.code(), Some(2), "{line}");
    for needle in ["no usable GPU adapter", "vulkan", "mesa-vulkan-drivers"] {
        assert!(line.contains(needle), "`{line}` lacks `{needle}`");
    }
    assert_eq!(dir.files(), before);
}

#[test]
#[cfg(target_os = "linux")]
fn a_backend_of_another_platform_is_named_as_such() {
    let dir = Dir::new("platform");
    for (backend, only_on) in [("metal", "macOS"), ("dx12", "Windows")] {
        for command in ["render", "view", "bench"] {
            must_fail(
                &dir,
                &[command, "--backend", backend],
                &[backend, only_on, "not on linux", "--backend vulkan"],
            );
        }
    }
}

#[test]
fn output_equal_to_an_input_is_refused() {
    let dir = Dir::new("overwrite");
    write_png(&dir.path("albedo.png"), 8, 8, image::ColorType::Rgb8);
    let before = std::fs::read(dir.path("albedo.png")).unwrap();
    must_fail(
        &dir,
        &["render", "--albedo", "albedo.png", "-o", "./albedo.png"],
        &["albedo.png", "also an input"],
    );
    assert_eq!(std::fs::read(dir.path("albedo.png")).unwrap(), before);
}

#[test]
fn bad_gltf_files_exit_2_naming_the_file() {
    let dir = Dir::new("gltfbad");
    std::fs::write(dir.path("t.glb"), b"glTF\x02\x00\x00\x00\xff\x00\x00\x00JS").unwrap();
    must_fail(&dir, &["render", "--mesh", "t.glb"], &["t.glb"]);
    std::fs::write(dir.path("j.gltf"), br#"{"not": "gltf"}"#).unwrap();
    must_fail(&dir, &["render", "--mesh", "j.gltf"], &["j.gltf", "glTF"]);
    // A missing or undecodable image, or a missing buffer, is named with the file.
    let image = r#""images": [{"uri": "data:image/png;base64,"#;
    let with_image = |uri: &str| {
        let g = mirror_gltf(false);
        let start = g.find(image).unwrap() + r#""images": ["#.len();
        let end = start + g[start..].find('}').unwrap() + 1;
        format!("{}{{\"uri\": \"{uri}\"}}{}", &g[..start], &g[end..])
    };
    std::fs::write(dir.path("tex.gltf"), with_image("gone.png")).unwrap();
    // Added as an object: named, with the way to draw it without its materials; given a
    // colour, its images are not read at all.
    must_fail(
        &dir,
        &["render", "--add", "tex.gltf", "--size", "32x32"],
        &["--add 1 (tex.gltf)", "gone.png", "tex.gltf:RRGGBB"],
    );
    let o = relief(
        &dir.0,
        &[
            "render",
            "--add",
            "tex.gltf:ff0000",
            "--size",
            "32x32",
            "-o",
            "p.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    std::fs::remove_file(dir.path("p.png")).unwrap();
    must_fail(
        &dir,
        &["render", "--mesh", "tex.gltf"],
        &[
            "tex.gltf",
            "image 0 (gone.png)",
            "normalTexture of material 0 (mirror)",
            "cannot read",
        ],
    );
    std::fs::write(dir.path("pic.webp"), b"RIFF\x10\0\0\0WEBPVP8 \0\0\0\0").unwrap();
    std::fs::write(dir.path("webp.gltf"), with_image("pic.webp")).unwrap();
    must_fail(
        &dir,
        &["render", "--mesh", "webp.gltf"],
        &["webp.gltf", "image 0 (pic.webp)", "cannot decode"],
    );
    // An image no material reads is not loaded (as a KTX2 variant beside a PNG would be).
    let unused = mirror_gltf(false)
        .replace(
            image,
            r#""images": [{"uri": "pic.webp"}, {"uri": "data:image/png;base64,"#,
        )
        .replace(
            r#""textures": [{"source": 0}]"#,
            r#""textures": [{"source": 1}]"#,
        );
    std::fs::write(dir.path("unused.gltf"), unused).unwrap();
    let o = relief(
        &dir.0,
        &[
            "render",
            "--mesh",
            "unused.gltf",
            "--size",
            "32x32",
            "-o",
            "u.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    std::fs::remove_file(dir.path("u.png")).unwrap();
    let missing_buf =
        mirror_gltf(false).replace("data:application/octet-stream;base64,", "gone.bin#");
    std::fs::write(dir.path("buf.gltf"), missing_buf).unwrap();
    must_fail(
        &dir,
        &["render", "--mesh", "buf.gltf"],
        &["buf.gltf", "buffer 0 (gone.bin#", "cannot read"],
    );
    must_fail(
        &dir,
        &["render", "--mesh", "nothere.glb"],
        &["nothere.glb", "not found"],
    );
}

#[test]
fn a_write_error_names_the_output_once() {
    let dir = Dir::new("write-error");
    let o = relief(
        &dir.0,
        &["render", "--size", "32x32", "-o", "no/such/dir/out.png"],
    );
    assert_eq!(o.status.code(), Some(2));
    let line = error_line(&o);
    assert!(line.contains("no/such/dir/out.png: cannot write"), "{line}");
    // Each cause once: the io error is not repeated by the error wrapped around it.
    assert_eq!(line.matches("os error").count(), 1, "{line}");
    assert_eq!(line.matches("no/such/dir/out.png").count(), 1, "{line}");
}

/// CRC-32 (ISO 3309, as PNG chunks carry it).
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A PNG whose header claims `w`×`h` grey texels, with one tiny IDAT: a few hundred bytes that a
/// decoder would expand to `w · h` bytes and relief to many times that.
fn png_claiming(path: &Path, w: u32, h: u32) {
    let chunk = |kind: &[u8], data: &[u8]| {
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        let mut c = (data.len() as u32).to_be_bytes().to_vec();
        c.extend_from_slice(&body);
        c.extend_from_slice(&crc32(&body).to_be_bytes());
        c
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]); // 8-bit grey, deflate, no interlace
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    png.extend(chunk(
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    ));
    png.extend(chunk(b"IEND", &[]));
    std::fs::write(path, png).unwrap();
}

#[test]
fn an_image_over_the_memory_budget_is_refused_before_it_is_decoded() {
    // A 20000² grey PNG took a minute and 20 GB before it rendered downscaled; over the budget,
    // its header alone refuses it, naming the file, its size and the flag.
    let dir = Dir::new("budget");
    png_claiming(&dir.path("bomb.png"), 20000, 20000);
    for role in ["--height", "--albedo", "--normal"] {
        must_fail(
            &dir,
            &[
                "render",
                role,
                "bomb.png",
                "--max-memory",
                "4G",
                "--size",
                "32x32",
                "-o",
                "q.png",
            ],
            &["bomb.png", "20000×20000", "GiB", "--max-memory"],
        );
    }
    must_fail(
        &dir,
        &["--max-memory", "4G", "texture", "check", "bomb.png"],
        &["bomb.png", "20000×20000", "--max-memory"],
    );
    // A material's maps share the budget: three 512² maps (about 11 MiB each to load) pass
    // 64M together, and under 24M each would fit alone but the three are refused, named.
    write_png(&dir.path("a.png"), 512, 512, image::ColorType::Rgb8);
    write_png(&dir.path("n.png"), 512, 512, image::ColorType::Rgb8);
    write_png(&dir.path("hh.png"), 512, 512, image::ColorType::L8);
    let set = |budget: &'static str| {
        [
            "--max-memory",
            budget,
            "render",
            "--albedo",
            "a.png",
            "--normal",
            "n.png",
            "--height",
            "hh.png",
            "--size",
            "32x32",
            "-o",
            "set.png",
        ]
    };
    let o = relief(&dir.0, &set("64M"));
    assert!(o.status.success(), "{}", error_line(&o));
    std::fs::remove_file(dir.path("set.png")).unwrap();
    must_fail(
        &dir,
        &set("24M"),
        &[
            "a.png (512×512)",
            "n.png (512×512)",
            "hh.png (512×512)",
            "together",
            "--max-memory",
        ],
    );
    // The budget is what decides: a 512² map passes 64M and is refused under 16M.
    write_png(&dir.path("h.png"), 512, 512, image::ColorType::L8);
    let o = relief(
        &dir.0,
        &[
            "render",
            "--height",
            "h.png",
            "--max-memory",
            "64M",
            "--size",
            "32x32",
            "-o",
            "ok.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    must_fail(
        &dir,
        &[
            "render",
            "--height",
            "h.png",
            "--max-memory",
            "8M",
            "--size",
            "32x32",
            "-o",
            "q.png",
        ],
        &["h.png", "512×512", "--max-memory"],
    );
    must_fail(
        &dir,
        &["render", "--max-memory", "lots"],
        &["memory size `lots`"],
    );
}

#[test]
fn an_output_that_cannot_be_written_is_named_and_an_existing_one_is_kept() {
    // A name that is a folder, a folder that cannot hold files (/proc on Linux), and a failing
    // render over an existing output: exit 2, the path named, nothing left behind, the old
    // file as it was.
    let dir = Dir::new("outputs");
    std::fs::create_dir(dir.path("taken.png")).unwrap();
    must_fail(
        &dir,
        &["render", "--size", "16x16", "-o", "taken.png"],
        &["taken.png", "cannot write"],
    );
    assert!(dir.path("taken.png").is_dir());
    if cfg!(target_os = "linux") {
        must_fail(
            &dir,
            &["render", "--size", "16x16", "-o", "/proc/relief-test.png"],
            &["/proc/relief-test.png", "cannot write"],
        );
    }
    std::fs::write(dir.path("keep.png"), b"an earlier render").unwrap();
    must_fail(
        &dir,
        &[
            "render",
            "--size",
            "16x16",
            "--albedo",
            "missing.png",
            "-o",
            "keep.png",
        ],
        &["missing.png"],
    );
    assert_eq!(
        std::fs::read(dir.path("keep.png")).unwrap(),
        b"an earlier render"
    );
}

#[test]
fn work_that_would_exhaust_memory_or_take_hours_is_refused_at_once() {
    // Refused before anything is loaded or rendered: a turntable whose frames the memory
    // cannot hold, a bench reference of 8K pixels a view, a CPU bake of hours.
    let dir = Dir::new("work-bounds");
    let start = std::time::Instant::now();
    must_fail(
        &dir,
        &[
            "--max-memory",
            "2G",
            "render",
            "--turntable",
            "720",
            "--size",
            "3840x2160",
        ],
        &["--turntable 720", "--size 3840x2160", "--max-memory"],
    );
    must_fail(
        &dir,
        &["bench", "--size", "7680x4320", "--out", "b"],
        &["--size 7680x4320", "--no-reference"],
    );
    // An OBJ of 128 KiB may become 2 MiB of mesh: over a 1 MiB budget, refused unparsed.
    let mut obj = String::from("vt 0 0\nvt 1 0\nvt 0 1\n");
    while obj.len() < 128 << 10 {
        obj.push_str("v 0.1234567 0.1234567 0.1234567\n");
    }
    obj.push_str("f 1/1 2/2 3/3\n");
    std::fs::write(dir.path("big.obj"), obj).unwrap();
    must_fail(
        &dir,
        &[
            "--max-memory",
            "1M",
            "render",
            "--mesh",
            "big.obj",
            "--size",
            "64x64",
            "--msaa",
            "1",
        ],
        &["big.obj", "MiB of OBJ", "--max-memory"],
    );
    assert!(start.elapsed().as_secs() < 10, "{:?}", start.elapsed());
    write_png(&dir.path("h.png"), 1024, 1024, image::ColorType::L16);
    must_fail(
        &dir,
        &[
            "texture",
            "ao",
            "h.png",
            "-o",
            "ao.png",
            "--radius",
            "1",
            "--directions",
            "256",
        ],
        &["--radius 1", "256 azimuths", "--gpu"],
    );
}
