//! The `relief` binary end to end: the default render, and every kind of bad input (message, exit
//! code 2, nothing written).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

struct Dir(PathBuf);

impl Dir {
    fn new(name: &str) -> Dir {
        let p = std::env::temp_dir().join(format!("relief-cli-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Dir(p)
    }
    fn path(&self, f: &str) -> PathBuf {
        self.0.join(f)
    }
    fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn relief(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Our error line (drivers may print their own noise to stderr before it).
fn error_line(o: &Output) -> String {
    let s = String::from_utf8_lossy(&o.stderr);
    s.lines()
        .rev()
        .find(|l| !l.trim().is_empty() && !l.contains("XDG_RUNTIME_DIR"))
        .unwrap_or("")
        .to_string()
}

/// Runs a command that must fail with exit code 2, an error naming all of `needles`, and no new
/// file in the directory.
/// A quad facing +Y with UVs and normals, using material `g` of the library `m.mtl`.
const MTL_QUAD_OBJ: &str = "mtllib m.mtl\nv -1 0 1\nv 1 0 1\nv 1 0 -1\nv -1 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\nusemtl g\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";

fn must_fail(dir: &Dir, args: &[&str], needles: &[&str]) {
    let before = dir.files();
    let o = relief(&dir.0, args);
    let line = error_line(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {line}");
    for n in needles {
        assert!(line.contains(n), "{args:?}: `{line}` lacks `{n}`");
    }
    assert_eq!(dir.files(), before, "{args:?} left files behind");
}

fn write_png(path: &Path, w: u32, h: u32, color: image::ColorType) {
    let bytes = color.bytes_per_pixel() as usize;
    let data: Vec<u8> = (0..(w * h) as usize * bytes)
        .map(|i| (i * 37 % 251) as u8)
        .collect();
    image::save_buffer(path, &data, w, h, color).unwrap();
}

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
fn verbose_render_says_where_mip_chains_and_the_pyramid_were_built() {
    // Lavapipe's Vulkan renders every format relief's mip chains use: -v says they were all
    // drawn on the GPU; where an adapter cannot render a chain's format, -v names it. The exact
    // pyramid is always built on the CPU, and -v says so with its time, and how it is stored.
    let dir = Dir::new("verbose");
    for (name, backend) in [
        ("vulkan", relief_render::Backend::Vulkan),
        ("gl", relief_render::Backend::Gl),
    ] {
        let gpu = relief_render::Gpu::new(backend).unwrap();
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
            line.contains("exact pyramid built in") && line.contains("ms on the CPU"),
            "{name}: {line}"
        );
        // llvmpipe's GL reads the pyramid from an atlas (Gpu::fetches_one_level_per_quad).
        assert_eq!(
            line.contains("stored as an atlas"),
            gpu.fetches_one_level_per_quad(),
            "{name}: {line}"
        );
        // What follows "render into: " lists the chains built on the CPU.
        let on_cpu = line.split("render into: ").nth(1).unwrap_or("");
        for (what, format) in [
            ("albedo", wgpu::TextureFormat::Rgba8UnormSrgb),
            ("normal map", relief_render::resources::NORMAL_FORMAT),
            ("height map", wgpu::TextureFormat::R16Float),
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
    must_fail(
        &dir,
        &["render", "--mesh", "nouv.obj"],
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
    let dir = Dir::new("target-memory");
    let args = [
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
fn bench_writes_table_json_and_heatmaps() {
    let dir = Dir::new("bench");
    // One small scene, one frame: what every run below shares.
    let bench = |more: &[&str]| {
        let base = [
            "bench", "--quick", "--scenes", "steps", "--angles", "60", "--frames", "1",
        ];
        relief(&dir.0, &[&base[..], more].concat())
    };
    let o = bench(&[
        "--techniques",
        "pom,exact",
        "--size",
        "64x48",
        "--out",
        "b",
        "--json",
        "r.json",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("b/bench.md")).unwrap();
    assert!(
        md.contains("| steps | 60° | pom |") && md.contains("| steps | 60° | exact |"),
        "{md}"
    );
    let json = std::fs::read_to_string(dir.path("r.json")).unwrap();
    assert_eq!(json.matches("\"technique\"").count(), 2, "{json}");
    assert!(
        json.contains("\"shadows\": \"off\"") && md.contains("shadows off"),
        "{json}"
    );
    for f in ["steps-steps-60-pom.png", "error-steps-60-exact.png"] {
        assert!(dir.path("b").join(f).exists(), "{f} missing");
    }
    // The exact row's p99 error is reported and tiny; POM's is not.
    let exact_line = md.lines().find(|l| l.contains("| exact |")).unwrap();
    let p99: f64 = exact_line
        .split('|')
        .nth(9)
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert!(p99 <= 0.5, "{exact_line}");
    // The reference's cells per ray belong to the scene: the same on every technique's row, and
    // at least the one cell a ray starts in.
    let cells = |technique: &str| -> f64 {
        let line = md.lines().find(|l| l.contains(technique)).unwrap();
        line.split('|').nth(11).unwrap().trim().parse().unwrap()
    };
    assert!(cells("| exact |") >= 1.0, "{md}");
    assert_eq!(cells("| exact |"), cells("| pom |"), "{md}");
    assert!(json.contains("\"reference_cells_mean\": "), "{json}");
    // A group pays for its slowest pixel: its samples lie between the mean and the maximum (as
    // printed: the mean and the group to 0.1, the maximum to 1).
    for technique in ["| pom |", "| exact |"] {
        let line = md.lines().find(|l| l.contains(technique)).unwrap();
        let col = |i: usize| -> f64 { line.split('|').nth(i).unwrap().trim().parse().unwrap() };
        let (mean, max, group) = (col(5), col(6), col(7));
        assert!(mean - 0.05 <= group && group <= max + 0.5, "{line}");
    }
    assert!(json.contains("\"samples_group_max_mean\": "), "{json}");
    // The summary: exact's time as a multiple of POM's, from the table's two rows (one view:
    // lowest, highest and median alike), whether that is cheaper, and its worst p99 error.
    let ms = |technique: &str| -> f64 {
        let line = md.lines().find(|l| l.contains(technique)).unwrap();
        line.split('|').nth(4).unwrap().trim().parse().unwrap()
    };
    let ratio = ms("| steps | 60° | exact |") / ms("| steps | 60° | pom |");
    let line = md
        .lines()
        .find(|l| l.starts_with("| exact | — |"))
        .unwrap_or_else(|| panic!("no summary line for exact: {md}"));
    // "| exact | — | LO–HI× (median MED×) | K of 1 views | P99 |" (the table's ms are rounded
    // to 0.001, so the ratio from them may differ in its last digit).
    let cells: Vec<&str> = line.split('|').map(str::trim).collect();
    let numbers: Vec<f64> = cells[3]
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap())
        .collect();
    assert_eq!(numbers.len(), 3, "{line}");
    for x in numbers {
        assert!((x - ratio).abs() <= 0.006, "{line} (ratio {ratio})");
    }
    if (ratio - 1.0).abs() > 0.01 {
        let cheaper = if ratio < 1.0 { 1 } else { 0 };
        assert_eq!(cells[4], format!("{cheaper} of 1 views"), "{line}");
    }
    let p99_cell: f64 = cells[5].parse().unwrap();
    assert!((p99_cell - p99).abs() <= 0.001, "{line}: p99 {p99}");
    assert!(md.contains("| pom | — | — | — |"), "{md}");
    assert!(
        json.contains("\"summary\": [") && json.contains("\"of\": \"exact\""),
        "{json}"
    );
    // Without the reference the error cells are empty and the JSON says null.
    let o = bench(&[
        "--techniques",
        "exact",
        "--size",
        "32x24",
        "--out",
        "n",
        "--no-reference",
        "--shadows",
        "exact",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("n/bench.md")).unwrap();
    assert!(md.contains("shadows exact"), "{md}");
    let line = md.lines().find(|l| l.contains("| exact |")).unwrap();
    assert!(
        line.ends_with("|  |  |  |  |") && !line.contains("NaN"),
        "{line}"
    );
    let json = std::fs::read_to_string(dir.path("n/bench.json")).unwrap();
    assert!(json.contains("\"error_p99_texels\": null"), "{json}");
    assert!(json.contains("\"reference_cells_mean\": null"), "{json}");
    must_fail(&dir, &["bench", "--scenes", "moon"], &["moon"]);
    must_fail(&dir, &["bench", "--angles", "95"], &["95"]);
    // The maps' size is the user's to choose (the scenes are the built-in materials).
    let o = bench(&[
        "--techniques",
        "exact",
        "--map-size",
        "64",
        "--size",
        "32x32",
        "--out",
        "m",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("m/bench.md")).unwrap();
    let json = std::fs::read_to_string(dir.path("m/bench.json")).unwrap();
    assert!(
        md.contains("64² maps") && json.contains("\"map_size\": 64"),
        "{md}"
    );
    must_fail(&dir, &["bench", "--map-size", "8"], &["8", "16..=4096"]);
    // Refused before anything runs (it was found only when the results were written).
    must_fail(
        &dir,
        &["bench", "--json", "nowhere/b.json"],
        &["nowhere/b.json", "does not exist"],
    );
    // With shadows, a last column: how often each pixel's light visibility matches the
    // reference's; exact shadows from exact hits match it.
    let o = bench(&[
        "--techniques",
        "exact",
        "--size",
        "64x48",
        "--out",
        "s",
        "--shadows",
        "exact",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("s/bench.md")).unwrap();
    assert!(
        md.contains("| reference cells | shadow agreement |"),
        "{md}"
    );
    let line = md.lines().find(|l| l.contains("| exact |")).unwrap();
    assert!(shadow_agreement_column(line) >= 99.0, "{line}");
    let json = std::fs::read_to_string(dir.path("s/bench.json")).unwrap();
    assert!(json.contains("\"shadow_agreement\": "), "{json}");
    // With a light angle the column compares each pixel's visible share of the light.
    let o = bench(&[
        "--techniques",
        "exact",
        "--size",
        "64x48",
        "--out",
        "p",
        "--shadows",
        "exact",
        "--light-angle",
        "4",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("p/bench.md")).unwrap();
    assert!(md.contains("shadows exact with a 4° light"), "{md}");
    let line = md.lines().find(|l| l.contains("| exact |")).unwrap();
    assert!(shadow_agreement_column(line) >= 99.0, "{line}");
    let json = std::fs::read_to_string(dir.path("p/bench.json")).unwrap();
    assert!(json.contains("\"light_angle_deg\": 4,"), "{json}");
    // And one more against the disc's brute-force truth: "mean / share within", small and
    // mostly within.
    assert!(md.contains("| shadow agreement | against the disc"), "{md}");
    let disc = line.split('|').nth(13).unwrap().trim().to_string();
    let (mean, within) = disc.split_once(" / ").unwrap();
    let mean: f64 = mean.parse().unwrap();
    let within: f64 = within.trim_end_matches('%').parse().unwrap();
    assert!(mean < 0.05 && within > 80.0, "{line}");
    assert!(json.contains("\"disc_error_mean\": 0."), "{json}");
    // With ambient occlusion its horizon walks are counted with the view ray's reads.
    let samples = |out: &str| -> f64 {
        let md = std::fs::read_to_string(dir.path(&format!("{out}/bench.md"))).unwrap();
        let line = md
            .lines()
            .find(|l| l.contains("| exact |"))
            .unwrap()
            .to_string();
        line.split('|').nth(5).unwrap().trim().parse().unwrap()
    };
    let o = bench(&[
        "--techniques",
        "exact",
        "--size",
        "64x48",
        "--out",
        "a",
        "--no-reference",
        "--ao",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("a/bench.md")).unwrap();
    assert!(md.contains("ambient occlusion within 0.05 UV"), "{md}");
    let json = std::fs::read_to_string(dir.path("a/bench.json")).unwrap();
    assert!(json.contains("\"ao_radius\": 0.05,"), "{json}");
    assert!(
        samples("a") > samples("b") + 8.0,
        "{} against {}",
        samples("a"),
        samples("b")
    );
    // Baked, it makes no walks per pixel: the view ray's reads alone.
    let o = bench(&[
        "--techniques",
        "exact",
        "--size",
        "64x48",
        "--out",
        "k",
        "--no-reference",
        "--ao",
        "--ao-mode",
        "baked",
        "--brdf",
        "ggx",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("k/bench.md")).unwrap();
    assert!(md.contains("0.05 UV, baked once per map"), "{md}");
    assert!(md.contains("BRDF ggx"), "{md}");
    let json = std::fs::read_to_string(dir.path("k/bench.json")).unwrap();
    assert!(json.contains("\"ao_baked\": true,"), "{json}");
    assert!(json.contains("\"brdf\": \"ggx\","), "{json}");
    assert_eq!(samples("k"), samples("b"));
    must_fail(&dir, &["bench", "--shadows", "hard"], &["hard"]);
    must_fail(
        &dir,
        &["bench", "--penumbra-planes", "9"],
        &["penumbra planes", "9"],
    );
    // On wgpu's GL backend, which cannot render into RGBA32F: hit errors are refused up front
    // (naming the way out), and timings with samples work, read from a half-float target.
    must_fail(
        &dir,
        &["bench", "--backend", "gl"],
        &["Rgba32Float", "--no-reference"],
    );
    let o = bench(&[
        "--backend",
        "gl",
        "--techniques",
        "pom,exact",
        "--size",
        "64x48",
        "--out",
        "gl",
        "--no-reference",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("gl/bench.md")).unwrap();
    assert!(md.contains("backend Gl"), "{md}");
    for technique in ["| pom |", "| exact |"] {
        let line = md.lines().find(|l| l.contains(technique)).unwrap();
        let samples: f64 = line.split('|').nth(5).unwrap().trim().parse().unwrap();
        assert!(samples >= 1.0, "{line}");
    }
}

/// The last column of a bench table row with shadows, in percent.
fn shadow_agreement_column(line: &str) -> f64 {
    line.split('|')
        .nth(12)
        .unwrap()
        .trim()
        .trim_end_matches('%')
        .parse()
        .unwrap()
}

/// One Xvfb at a time: concurrent `xvfb-run -a` can race for the same display number.
static XVFB: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs `program args...` under a private Xvfb server (xvfb-run), as CI does.
fn under_xvfb(dir: &Path, program: &str, args: &[&str]) -> Output {
    let _one = XVFB.lock().unwrap_or_else(|e| e.into_inner());
    let which = Command::new("sh")
        .args(["-c", "command -v xvfb-run"])
        .output()
        .unwrap();
    assert!(
        which.status.success(),
        "xvfb-run is needed for the viewer tests (apt-get install xvfb)"
    );
    Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1600x1000x24", program])
        .args(args)
        .current_dir(dir)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap()
}

/// Runs `relief view args...` under Xvfb.
fn view_under_xvfb(dir: &Path, args: &[&str]) -> Output {
    under_xvfb(
        dir,
        env!("CARGO_BIN_EXE_relief"),
        &[&["view"], args].concat(),
    )
}

/// `relief view args... --size WxH --screenshot out` under Xvfb, which must succeed: the
/// screenshot, of the window's size.
fn viewer_shot(dir: &Dir, out: &str, (w, h): (u32, u32), args: &[&str]) -> image::RgbImage {
    let size = format!("{w}x{h}");
    let o = view_under_xvfb(
        &dir.0,
        &[args, &["--size", &size, "--screenshot", out]].concat(),
    );
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let img = image::open(dir.path(out)).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (w, h), "{args:?}");
    img
}

/// The frame count `relief view --seconds S -v` prints as it exits.
fn frames_drawn(o: &Output) -> u32 {
    let err = String::from_utf8_lossy(&o.stderr);
    err.lines()
        .find_map(|l| l.strip_prefix("drew ")?.split(' ').next()?.parse().ok())
        .unwrap_or_else(|| panic!("no frame count in: {err}"))
}

/// Mean absolute difference between horizontally adjacent pixels: how much detail a region has.
fn detail(img: &image::RgbImage, x0: u32, x1: u32, y0: u32, y1: u32) -> f64 {
    let mut s = 0.0;
    let mut n = 0.0;
    for y in y0..y1 {
        for x in x0..x1 - 1 {
            let a = img.get_pixel(x, y).0;
            let b = img.get_pixel(x + 1, y).0;
            s += (0..3).map(|c| a[c].abs_diff(b[c]) as f64).sum::<f64>();
            n += 1.0;
        }
    }
    s / n
}

#[test]
fn viewer_screenshot_shows_panel_and_a_lit_surface() {
    let dir = Dir::new("view");
    let o = view_under_xvfb(
        &dir.0,
        &[
            "--frames",
            "4",
            "--screenshot",
            "shot.png",
            "--size",
            "800x500",
            "--msaa",
            "1",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(dir.path("shot.png")).unwrap().to_rgb8();
    assert_eq!((img.width(), img.height()), (800, 500));
    // The panel (right, egui's dark theme) is one flat colour over most of its area; the scene
    // (left) is lit and textured: bright, with detail.
    let mut counts = std::collections::HashMap::new();
    for x in 560..800 {
        for y in 0..500 {
            *counts.entry(img.get_pixel(x, y).0).or_insert(0usize) += 1;
        }
    }
    let (panel, same) = counts.into_iter().max_by_key(|(_, n)| *n).unwrap();
    assert!(
        same > 240 * 500 / 2,
        "panel region is not uniform: {same} of {panel:?}"
    );
    // The scene is not that colour.
    assert_ne!(img.get_pixel(250, 380).0, panel);
    let lum = |(x, y): (u32, u32)| img.get_pixel(x, y).0.iter().map(|&c| c as u32).sum::<u32>();
    assert!(
        lum((250, 380)) > 150,
        "surface not lit: {:?}",
        img.get_pixel(250, 380)
    );
    assert!(
        detail(&img, 100, 400, 300, 450) > 2.0,
        "surface not textured"
    );
}

#[test]
fn a_viewer_screenshot_shows_the_whole_ambient_occlusion_bake() {
    // The viewer spreads a bake over frames and shows a coarser draft meanwhile (BakePacer),
    // but a screenshot's frame bakes whole: against the occlusion walked at every pixel
    // (--ao-mode exact) the screenshot differs by a small part of what the occlusion darkens
    // (measured: 7 %, where the first frame's 128² draft of the 1024² bricks is 20 %).
    let dir = Dir::new("view-ao");
    let shot = |out: &str, args: &[&str]| {
        viewer_shot(&dir, out, (640, 400), &[args, &["--frames", "2"]].concat())
    };
    let none = shot("none.png", &[]);
    let exact = shot("exact.png", &["--ao", "--ao-mode", "exact"]);
    let baked = shot("baked.png", &["--ao"]);
    // The scene, left of the panel (from x = 332).
    let diff = |a: &image::RgbImage, b: &image::RgbImage| {
        let mut sum = 0.0;
        for y in 0..400 {
            for x in 0..320 {
                let (p, q) = (a.get_pixel(x, y).0, b.get_pixel(x, y).0);
                sum += (0..3).map(|c| p[c].abs_diff(q[c]) as f64).sum::<f64>();
            }
        }
        sum / (320.0 * 400.0 * 3.0)
    };
    let (darkening, off) = (diff(&none, &exact), diff(&baked, &exact));
    eprintln!("occlusion darkens by {darkening}, the screenshot is off by {off}");
    assert!(darkening > 1.0, "no occlusion: {darkening}");
    assert!(off < 0.1 * darkening, "{off} of {darkening}: a draft?");
}

#[test]
fn viewer_split_differs_as_the_techniques_do_at_any_render_scale() {
    // Left of the divider flat shading (smooth), right of it normal mapping (bevels, noise):
    // more detail. At render scale 0.5 the scene is drawn at half its size and stretched: the
    // same picture, softer, split where the divider is on screen.
    let dir = Dir::new("scale");
    let shots: Vec<image::RgbImage> = ["1", "0.5"]
        .into_iter()
        .map(|scale| {
            let args = [
                "--frames",
                "4",
                "--split",
                "flat,normal",
                "--panel",
                "off",
                "--msaa",
                "1",
                "--render-scale",
                scale,
            ];
            viewer_shot(&dir, &format!("scale{scale}.png"), (640, 400), &args)
        })
        .collect();
    let mean = |img: &image::RgbImage, x0: u32, x1: u32| {
        let mut s = 0.0;
        for y in 250..390 {
            for x in x0..x1 {
                s += img.get_pixel(x, y).0.iter().map(|&c| c as f64).sum::<f64>() / 3.0;
            }
        }
        s / ((x1 - x0) * 140) as f64
    };
    let (full, half) = (&shots[0], &shots[1]);
    for (x0, x1) in [(120, 300), (340, 520)] {
        let (a, b) = (mean(full, x0, x1), mean(half, x0, x1));
        // Measured: 0.9 % apart on the flat half, 2.3 % on the normal-mapped one (whose
        // coarser mip levels at half the size are a little brighter).
        assert!(
            (a - b).abs() < 0.05 * a,
            "x {x0}..{x1}: mean {a} at 1, {b} at 0.5"
        );
    }
    let (sharp, soft) = (
        detail(full, 340, 520, 250, 390),
        detail(half, 340, 520, 250, 390),
    );
    // Measured: 0.68 of the detail.
    assert!(
        soft < 0.8 * sharp,
        "normal-mapped detail {sharp} at 1, {soft} at 0.5"
    );
    for (img, scale) in [(full, 1.0), (half, 0.5)] {
        let left = detail(img, 120, 300, 250, 390);
        let right = detail(img, 340, 520, 250, 390);
        assert!(
            right > left * 1.5,
            "at {scale}: flat {left} vs normal {right}"
        );
    }
}

#[test]
fn the_viewer_runs_on_gl_as_on_vulkan() {
    // GL presents through the window's EGL display (the instance is given the display handle)
    // and its surface takes no copies (the frame is drawn onto it): the scene is Vulkan's.
    let dir = Dir::new("viewgl");
    let scenes: Vec<image::RgbImage> = ["vulkan", "gl"]
        .into_iter()
        .map(|backend| {
            let args = [
                "--backend",
                backend,
                "--frames",
                "3",
                "--panel",
                "off",
                "--msaa",
                "1",
            ];
            viewer_shot(&dir, &format!("{backend}.png"), (480, 300), &args)
        })
        .collect();
    let diff = mean_diff(&scenes[0], &scenes[1]);
    assert!(
        diff < 0.5,
        "GL's view differs from Vulkan's by {diff} on average"
    );
    assert!(
        detail(&scenes[1], 100, 380, 150, 290) > 2.0,
        "GL's view is not textured"
    );
}

#[test]
fn an_idle_viewer_sleeps() {
    // Nothing moves and no input comes: after its first frames (egui lays the panel out over a
    // couple of passes) the viewer draws nothing more; it used to redraw flat out, spending
    // every core of a software rasteriser on an unchanged scene.
    let dir = Dir::new("idle");
    let o = view_under_xvfb(&dir.0, &["--seconds", "2", "-v", "--size", "320x200"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let frames = frames_drawn(&o);
    assert!(
        (1..=10).contains(&frames),
        "{frames} frames in 2 s while idle"
    );
}

/// `relief view ARGS` under Xvfb while xdotool, once the window shows, holds the left button
/// down over the scene and drags it 160 pixels to the right over a second (an orbit).
fn view_with_a_drag(dir: &Path, args: &[&str]) -> Output {
    view_with_input(
        dir,
        "xdotool mousemove 120 150 mousedown 1
i=0
while [ $i -lt 20 ]; do i=$((i + 1)); xdotool mousemove $((120 + i * 8)) 150; sleep 0.05; done
xdotool mouseup 1",
        args,
    )
}

/// `relief view ARGS` under Xvfb, with `input` (xdotool commands; `$w` is the window) run a
/// second after its window appears.
fn view_with_input(dir: &Path, input: &str, args: &[&str]) -> Output {
    let which = Command::new("sh")
        .args(["-c", "command -v xdotool"])
        .output()
        .unwrap();
    assert!(
        which.status.success(),
        "xdotool is needed for the viewer's input test (apt-get install xdotool)"
    );
    let script = format!(
        r#"bin=$1; shift
"$bin" view "$@" & pid=$!
w=$(xdotool search --sync --onlyvisible --name '^relief$' | head -1)
sleep 1
{input}
wait $pid"#
    );
    let bin = env!("CARGO_BIN_EXE_relief");
    under_xvfb(dir, "sh", &[&["-c", &script, "sh", bin], args].concat())
}

#[test]
fn the_viewer_redraws_when_dragged() {
    // Drawing on demand must still answer input: a left-drag over the scene orbits the camera,
    // so the frame written at the end shows another view than an untouched viewer's, and far
    // more frames are drawn than while idle.
    let dir = Dir::new("drag");
    let args = |out: &'static str| {
        [
            "--seconds",
            "8",
            "-v",
            "--size",
            "480x300",
            "--panel",
            "off",
            "--msaa",
            "1",
            "--screenshot",
            out,
        ]
    };
    let idle = view_under_xvfb(&dir.0, &args("idle.png"));
    assert!(
        idle.status.success(),
        "{}",
        String::from_utf8_lossy(&idle.stderr)
    );
    let dragged = view_with_a_drag(&dir.0, &args("dragged.png"));
    assert!(
        dragged.status.success(),
        "{}",
        String::from_utf8_lossy(&dragged.stderr)
    );
    let (a, b) = (frames_drawn(&idle), frames_drawn(&dragged));
    assert!(b > a + 5, "{b} frames with a drag, {a} idle");
    let img = |f: &str| image::open(dir.path(f)).unwrap().to_rgb8();
    let diff = mean_diff(&img("idle.png"), &img("dragged.png"));
    assert!(
        diff > 5.0,
        "the dragged view differs by only {diff} on average"
    );
}

#[test]
fn the_viewer_measures_its_view_against_the_cpu_reference_on_m() {
    // The M key (as the panel's button) traces the view's rays on the CPU; -v prints the
    // panel's lines. Split pom | exact on the steps, where POM cuts corners.
    let dir = Dir::new("measure");
    let o = view_with_input(
        &dir.0,
        // Without a window manager the keyboard goes to the focused window only.
        "xdotool windowfocus --sync $w key m",
        &[
            "--seconds",
            "6",
            "-v",
            "--size",
            "480x300",
            "--builtin",
            "steps:128",
            "--height-scale",
            "0.1",
            "--split",
            "pom,exact",
        ],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let line = |side: &str| {
        stderr
            .lines()
            .find(|l| l.starts_with(&format!("accuracy: {side}")))
            .unwrap_or_else(|| panic!("no accuracy line for {side}: {stderr}"))
            .to_string()
    };
    let p99 = |l: &str| -> f64 {
        let rest = &l[l.find("p99 ").unwrap() + 4..];
        rest.split([',', ' ']).next().unwrap().parse().unwrap()
    };
    let (pom, exact) = (line("A pom"), line("B exact"));
    assert!(p99(&exact) <= 0.5, "{exact}");
    assert!(p99(&pom) > 1.0, "{pom}");
}

#[test]
fn viewer_bad_texture_on_the_command_line_exits_2() {
    let dir = Dir::new("viewbad");
    must_fail(
        &dir,
        &["view", "--albedo", "missing.png"],
        &["missing.png", "not found"],
    );
    must_fail(&dir, &["view", "--split", "pom"], &["two techniques"]);
    must_fail(&dir, &["view", "--screenshot", "x.png"], &["--frames"]);
    must_fail(
        &dir,
        &["view", "--render-scale", "0.1"],
        &["0.1", "0.25..=1"],
    );
    must_fail(&dir, &["view", "--seconds", "0"], &["0", "seconds"]);
}

fn b64(data: &[u8]) -> String {
    const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let v = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            s.push(if k <= c.len() {
                T[(v >> (18 - 6 * k) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    s
}

/// Like Khronos' NormalTangentMirrorTest: a 2×1 grid whose right half mirrors the left half's
/// UVs, with supplied TANGENTs (MikkTSpace's, or with every w forced to +1), and a constant tilted
/// normal map, as a self-contained .gltf.
fn mirror_gltf(force_w_positive: bool) -> String {
    use relief_core::{tangent, Mesh, TangentMethod};
    let mut m = Mesh::grid(2, 1, 1.0);
    m.mirror_uvs_right_half();
    tangent::generate(&mut m, TangentMethod::MikkTSpace);
    mesh_gltf(&m, force_w_positive, None, true)
}

/// A mesh's POSITION, NORMAL and TEXCOORD_0 as [`gltf_geometry`] attributes.
fn base_attributes(m: &relief_core::Mesh) -> Vec<(&'static str, &'static str, Vec<f32>)> {
    vec![
        (
            "POSITION",
            "VEC3",
            flat(m.positions.iter().map(|p| p.to_array())),
        ),
        (
            "NORMAL",
            "VEC3",
            flat(m.normals.iter().map(|n| n.to_array())),
        ),
        (
            "TEXCOORD_0",
            "VEC2",
            flat(m.uvs.iter().map(|u| u.to_array())),
        ),
    ]
}

/// The binary half of a self-contained glTF: each attribute `(name, accessor type, values)` and
/// the u32 indices in one base64 buffer, with a view and an accessor each (POSITION with its
/// bounds). Returns the primitive's `"attributes": {..}, "indices": N` and the `"buffers"`,
/// `"bufferViews"` and `"accessors"` members.
fn gltf_geometry(attrs: &[(&str, &str, Vec<f32>)], indices: &[u32]) -> (String, String) {
    let mut buf = Vec::new();
    let (mut names, mut views, mut accessors) = (Vec::new(), Vec::new(), Vec::new());
    for (i, (name, ty, values)) in attrs.iter().enumerate() {
        let comps = match *ty {
            "VEC2" => 2,
            "VEC3" => 3,
            _ => 4,
        };
        let count = values.len() / comps;
        views.push(format!(
            r#"{{"buffer": 0, "byteOffset": {}, "byteLength": {}}}"#,
            buf.len(),
            values.len() * 4
        ));
        values
            .iter()
            .for_each(|x| buf.extend_from_slice(&x.to_le_bytes()));
        let bounds = if *name == "POSITION" {
            let axis = |k: usize, f: fn(f32, f32) -> f32| {
                values.iter().skip(k).step_by(3).copied().reduce(f).unwrap()
            };
            format!(
                r#", "min": [{}, {}, {}], "max": [{}, {}, {}]"#,
                axis(0, f32::min),
                axis(1, f32::min),
                axis(2, f32::min),
                axis(0, f32::max),
                axis(1, f32::max),
                axis(2, f32::max)
            )
        } else {
            String::new()
        };
        accessors.push(format!(
            r#"{{"bufferView": {i}, "componentType": 5126, "count": {count}, "type": "{ty}"{bounds}}}"#
        ));
        names.push(format!(r#""{name}": {i}"#));
    }
    let n = attrs.len();
    views.push(format!(
        r#"{{"buffer": 0, "byteOffset": {}, "byteLength": {}}}"#,
        buf.len(),
        indices.len() * 4
    ));
    indices
        .iter()
        .for_each(|i| buf.extend_from_slice(&i.to_le_bytes()));
    accessors.push(format!(
        r#"{{"bufferView": {n}, "componentType": 5125, "count": {}, "type": "SCALAR"}}"#,
        indices.len()
    ));
    (
        format!(r#""attributes": {{{}}}, "indices": {n}"#, names.join(", ")),
        format!(
            r#""buffers": [{{"byteLength": {}, "uri": "data:application/octet-stream;base64,{}"}}],
 "bufferViews": [{}],
 "accessors": [{}]"#,
            buf.len(),
            b64(&buf),
            views.join(", "),
            accessors.join(", ")
        ),
    )
}

/// Flattens vectors into the f32 list of a glTF accessor.
fn flat<const N: usize>(v: impl IntoIterator<Item = [f32; N]>) -> Vec<f32> {
    v.into_iter().flatten().collect()
}

/// A PNG as a base64 data URI payload.
fn png_b64(img: image::RgbImage) -> String {
    let mut c = std::io::Cursor::new(Vec::new());
    img.write_to(&mut c, image::ImageFormat::Png).unwrap();
    b64(c.get_ref())
}

/// A self-contained .gltf of `m` (with its tangents), under a node with `matrix`, optionally with
/// a material whose normal map is a constant tilt.
fn mesh_gltf(
    m: &relief_core::Mesh,
    force_w_positive: bool,
    matrix: Option<[f32; 16]>,
    with_material: bool,
) -> String {
    let tangents = m.tangents.clone().unwrap();
    let (prim, geometry) = gltf_geometry(
        &[
            base_attributes(m),
            vec![(
                "TANGENT",
                "VEC4",
                flat(
                    tangents
                        .iter()
                        .map(|t| [t.x, t.y, t.z, if force_w_positive { 1.0 } else { t.w }]),
                ),
            )],
        ]
        .concat(),
        &m.indices,
    );
    let tilt = glam::Vec3::new(0.45, 0.35, 0.82).normalize();
    let e = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
    let png = png_b64(image::RgbImage::from_pixel(
        4,
        4,
        image::Rgb([e(tilt.x), e(tilt.y), e(tilt.z)]),
    ));
    let node = match matrix {
        Some(mx) => format!(r#"{{"mesh": 0, "matrix": {mx:?}}}"#),
        None => r#"{"mesh": 0}"#.to_string(),
    };
    let (mat_ref, mat) = if with_material {
        (
            r#", "material": 0"#.to_string(),
            format!(
                r#""materials": [{{"name": "mirror", "pbrMetallicRoughness": {{"baseColorFactor": [0.55, 0.55, 0.55, 1.0]}}, "normalTexture": {{"index": 0}}}}],
 "textures": [{{"source": 0}}], "images": [{{"uri": "data:image/png;base64,{png}"}}],"#
            ),
        )
    } else {
        (String::new(), String::new())
    };
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{node}],
 "meshes": [{{"primitives": [{{{prim}{mat_ref}}}]}}],
 {mat}
 {geometry}}}"#
    )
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
        &["webp.gltf", "image 0 (pic.webp)", "not PNG or JPEG"],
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

/// The view of [`two_material_gltf`] (as `two.gltf`) that both its tests use: from above.
const TWO_MATERIAL_VIEW: [&str; 10] = [
    "--mesh",
    "two.gltf",
    "--technique",
    "normal",
    "--eye",
    "0,4,0.01",
    "--target",
    "0,0,0",
    "--light",
    "0,3,1@12",
];

/// Two quads side by side, red (left, material 0) and green (right, material 1).
fn two_material_gltf() -> String {
    use relief_core::Mesh;
    let m = Mesh::quad();
    let (prim, geometry) = gltf_geometry(&base_attributes(&m), &m.indices);
    // Two nodes side by side share the quad's accessors; one mesh per material.
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0, 1]}}],
 "nodes": [{{"mesh": 0, "translation": [-1.05, 0, 0]}}, {{"mesh": 1, "translation": [1.05, 0, 0]}}],
 "meshes": [{{"primitives": [{{{prim}, "material": 0}}]}}, {{"primitives": [{{{prim}, "material": 1}}]}}],
 "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.9, 0.05, 0.05, 1]}}}},
               {{"pbrMetallicRoughness": {{"baseColorFactor": [0.05, 0.9, 0.05, 1]}}}}],
 {geometry}}}"#
    )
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
fn added_objects_in_a_plain_colour_need_no_texture_coordinates() {
    // A triangle without `vt` (OBJ) and a quad without TEXCOORD_0 whose material is a colour
    // (glTF): as objects drawn in a colour they need none; as the relief mesh, or in a
    // material with maps, they are refused.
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
        &["render", "--mesh", "bare.obj"],
        &["bare.obj", "vt", "UVs"],
    );
    must_fail(
        &dir,
        &["render", "--add", "bare.obj:noise"],
        &["bare.obj", "vt", "UVs"],
    );
    must_fail(
        &dir,
        &["render", "--mesh", "bare.gltf"],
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

/// The two-material glTF seen from above: the left quad red, the right one green (sampled at a
/// quarter and three quarters of the width, mid-height).
fn assert_red_left_green_right(img: &image::RgbImage) {
    let (w, h) = (img.width(), img.height());
    let (l, r) = (
        img.get_pixel(w * 7 / 24, h / 2).0,
        img.get_pixel(w * 17 / 24, h / 2).0,
    );
    assert!(
        l[0] as i32 > l[1] as i32 + 40,
        "left quad should be red: {l:?}"
    );
    assert!(
        r[1] as i32 > r[0] as i32 + 40,
        "right quad should be green: {r:?}"
    );
}

#[test]
fn viewer_draws_each_gltf_material() {
    let dir = Dir::new("view2mat");
    std::fs::write(dir.path("two.gltf"), two_material_gltf()).unwrap();
    let o = view_under_xvfb(
        &dir.0,
        &[
            &TWO_MATERIAL_VIEW[..],
            &[
                "--frames",
                "3",
                "--screenshot",
                "v.png",
                "--size",
                "192x128",
                "--panel",
                "off",
                "--msaa",
                "1",
            ],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(dir.path("v.png")).unwrap().to_rgb8();
    assert_red_left_green_right(&img);
}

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

/// Mean absolute difference of two same-sized RGB images, in 8-bit levels.
fn mean_diff(a: &image::RgbImage, b: &image::RgbImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| x.abs_diff(*y) as u64)
        .sum();
    sum as f64 / a.as_raw().len() as f64
}

/// The number that follows `prefix` in `text`.
fn number_after(text: &str, prefix: &str) -> f64 {
    text.split(prefix)
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.trim_end_matches([',', ')', ';']).parse().ok())
        .unwrap_or_else(|| panic!("no number after `{prefix}` in: {text}"))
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

/// `img` repeated `k` × `k` times.
fn tiled<P: image::Pixel>(
    img: &image::ImageBuffer<P, Vec<P::Subpixel>>,
    k: u32,
) -> image::ImageBuffer<P, Vec<P::Subpixel>> {
    let (w, h) = img.dimensions();
    image::ImageBuffer::from_fn(w * k, h * k, |x, y| *img.get_pixel(x % w, y % h))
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
    let ggx = ["--brdf", "ggx", "--light", "0.6,0.8,0.2@3"];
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

/// Per pixel (row by row), how much darker `after` is than `before`: the drop of the sum of its
/// three sRGB bytes (negative where it is lighter).
fn darkening(before: &image::RgbImage, after: &image::RgbImage) -> Vec<i32> {
    let sum = |p: &image::Rgb<u8>| p.0.iter().map(|&c| c as i32).sum::<i32>();
    before
        .pixels()
        .zip(after.pixels())
        .map(|(a, b)| sum(a) - sum(b))
        .collect()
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

/// Pixels clearly blue (an added object's colour in the tests; the bricks are red, the mortar
/// grey).
fn blue_pixels(img: &image::RgbImage) -> usize {
    img.pixels()
        .filter(|p| p.0[2] as i32 > p.0[0] as i32 + 40 && p.0[2] as i32 > p.0[1] as i32 + 40)
        .count()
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

#[test]
fn the_viewer_draws_added_objects_on_the_background_given() {
    let dir = Dir::new("view-props");
    let blue = blue_pixels;
    let args = ["--panel", "off", "--background", "000000", "--frames", "3"];
    let plain = viewer_shot(&dir, "a.png", (320, 200), &args);
    let with = viewer_shot(
        &dir,
        "b.png",
        (320, 200),
        &[&args[..], &["--add", "cube:2040ff*0.3", "--uv-scale", "2"]].concat(),
    );
    assert!(
        blue(&plain) < 10 && blue(&with) > 500,
        "blue pixels {} and {}",
        blue(&plain),
        blue(&with)
    );
    // The background is the one given.
    assert_eq!(plain.get_pixel(0, 0).0, [0, 0, 0]);
    // The cube's shadow (the default light is low on the right): the floor darker with object
    // shadows than without, and nowhere lighter.
    let cube = ["--add", "cube:2040ff@0,0.3,0*0.2"];
    let lit = viewer_shot(&dir, "c.png", (320, 200), &[&args[..], &cube].concat());
    let unshadowed = viewer_shot(
        &dir,
        "d.png",
        (320, 200),
        &[&args[..], &cube, &["--object-shadows", "off"]].concat(),
    );
    let diffs = darkening(&unshadowed, &lit);
    let darker = diffs.iter().filter(|&&d| d > 15).count();
    let lighter = diffs.iter().filter(|&&d| d < -3).count();
    assert!(
        darker > 200 && lighter == 0,
        "the viewer's cube shadow: {darker} pixels darker, {lighter} lighter"
    );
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

#[test]
fn the_viewer_turntable_turns_the_view() {
    let dir = Dir::new("view-spin");
    let args = [
        "--panel",
        "off",
        "--frames",
        "8",
        "--adaptive-resolution",
        "off",
    ];
    let still = viewer_shot(&dir, "a.png", (240, 160), &args);
    let again = viewer_shot(&dir, "b.png", (240, 160), &args);
    let spun = viewer_shot(
        &dir,
        "c.png",
        (240, 160),
        &[&args[..], &["--spin"]].concat(),
    );
    let (same, turned) = (mean_diff(&still, &again), mean_diff(&still, &spun));
    assert!(
        same < 0.01 && turned > 1.0,
        "still {same} off itself, spun {turned} off it"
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

/// The long options a `--help` text lists (`--name` at the start of a line, or after `-x, `).
fn help_options(sub: &str) -> std::collections::BTreeSet<String> {
    let o = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args([sub, "--help"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let mut set: std::collections::BTreeSet<String> = text
        .lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let l = match l.strip_prefix('-') {
                Some(rest) if !rest.starts_with('-') => rest.get(3..)?,
                _ => l,
            };
            long_options(l.split(' ').next()?).into_iter().next()
        })
        .collect();
    set.remove("help");
    set.remove("version");
    set
}

/// Every `--name` in `text`.
fn long_options(text: &str) -> Vec<String> {
    text.match_indices("--")
        .filter(|(i, _)| *i == 0 || !text.as_bytes()[i - 1].is_ascii_alphanumeric())
        .map(|(i, _)| {
            text[i + 2..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '-')
                .collect::<String>()
        })
        .filter(|name| !name.is_empty())
        .collect()
}

#[test]
fn the_readme_cli_reference_lists_every_option_and_only_real_ones() {
    // The README's "CLI reference" block against `--help`: the scene options are render's and
    // view's, "render only" render's, the `relief view` and `relief bench` lines theirs; each
    // option `--help` lists is in the block, and each one the block names exists.
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let block = readme
        .split("## CLI reference")
        .nth(1)
        .and_then(|r| r.split("```").nth(1))
        .expect("no CLI reference block");
    type Set = std::collections::BTreeSet<String>;
    // The `relief view` line, the `relief bench` line, the scene options, render only.
    let mut sets: [Set; 4] = Default::default();
    let mut section = None;
    for line in block.lines() {
        if line.starts_with("relief view") {
            section = Some(0);
        } else if line.starts_with("relief bench") {
            section = Some(1);
        } else if line.starts_with("relief ") {
            section = None;
        } else if line.starts_with("Scene options") {
            section = Some(2);
        } else if line.starts_with("render only") {
            section = Some(3);
        }
        let Some(i) = section else {
            continue;
        };
        if i >= 2 {
            // In the option tables, only the option a line starts with (its help may name
            // others).
            let trimmed = line.trim_start();
            let trimmed = trimmed.strip_prefix("-v, ").unwrap_or(trimmed);
            let trimmed = trimmed.strip_prefix("-o, ").unwrap_or(trimmed);
            if trimmed.starts_with("--") {
                sets[i].extend(long_options(trimmed.split(' ').next().unwrap()));
            }
        } else {
            sets[i].extend(long_options(line));
            if line.contains(" -v") {
                sets[i].insert("verbose".into());
            }
        }
    }
    let [view_line, bench_line, scene, render_only] = sets;
    assert!(
        scene.len() > 30 && render_only.len() > 5,
        "{scene:?} {render_only:?}"
    );
    let (render, view, bench) = (
        help_options("render"),
        help_options("view"),
        help_options("bench"),
    );
    let missing = |what: &str, named: &Set, help: &Set| {
        let gone: Vec<_> = named.difference(help).collect();
        assert!(
            gone.is_empty(),
            "the README names {what} options `--help` lacks: {gone:?}"
        );
    };
    missing("scene", &scene, &render);
    missing("scene", &scene, &view);
    missing("render-only", &render_only, &render);
    missing("view", &view_line, &view);
    missing("bench", &bench_line, &bench);
    let undocumented = |what: &str, help: &Set, named: &[&Set]| {
        let left: Vec<_> = help
            .iter()
            .filter(|o| !named.iter().any(|n| n.contains(*o)))
            .collect();
        assert!(
            left.is_empty(),
            "`{what} --help` options the README lacks: {left:?}"
        );
    };
    undocumented("render", &render, &[&scene, &render_only]);
    undocumented("view", &view, &[&scene, &view_line]);
    undocumented("bench", &bench, &[&bench_line]);
    // The texture tools: the `relief texture TOOL` line names each subcommand `--help` lists.
    let o = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(["texture", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&o.stdout).into_owned();
    let tools: Set = help
        .split("Commands:")
        .nth(1)
        .unwrap()
        .split("Options:")
        .next()
        .unwrap()
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .filter(|t| t != "help")
        .collect();
    let line = block
        .lines()
        .find(|l| l.starts_with("relief texture"))
        .unwrap();
    let named: Set = line
        .split_whitespace()
        .skip(3)
        .take_while(|w| !w.starts_with('('))
        .map(|w| w.trim_end_matches(',').to_string())
        .collect();
    assert!(tools.len() >= 7, "{tools:?}");
    assert_eq!(
        named, tools,
        "the README's texture tools against `relief texture --help`"
    );
}
