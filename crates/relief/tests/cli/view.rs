//! `relief view` under a private Xvfb server: screenshots, A/B split, input, idle sleep.

use super::*;

/// One Xvfb at a time: concurrent `xvfb-run -a` can race for the same display number.
static XVFB: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs `program args...` under a private Xvfb server (xvfb-run), as CI does.
fn under_xvfb(dir: &Path, program: &str, args: &[&str]) -> Output {
    under_xvfb_with(dir, program, args, &[])
}

/// [`under_xvfb`] with environment variables set.
fn under_xvfb_with(dir: &Path, program: &str, args: &[&str], env: &[(&str, &str)]) -> Output {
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
        .envs(env.iter().copied())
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
fn a_lost_device_is_replaced_and_the_viewer_keeps_its_window() {
    // The device destroyed after the second frame (RELIEF_TEST_LOSE_DEVICE_AT_FRAME, as a
    // driver reset would lose it): the viewer opens a new one for the same window, uploads the
    // scene again, says so, and its screenshot shows the lit surface.
    let dir = Dir::new("view-lost");
    let o = under_xvfb_with(
        &dir.0,
        env!("CARGO_BIN_EXE_relief"),
        &[
            "view",
            "--frames",
            "5",
            "--screenshot",
            "shot.png",
            "--size",
            "800x500",
            "--msaa",
            "1",
        ],
        &[("RELIEF_TEST_LOSE_DEVICE_AT_FRAME", "2")],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("the GPU device was lost") && stderr.contains("a new one was opened"),
        "{stderr}"
    );
    let img = image::open(dir.path("shot.png")).unwrap().to_rgb8();
    let lum = img
        .get_pixel(250, 380)
        .0
        .iter()
        .map(|&c| c as u32)
        .sum::<u32>();
    assert!(lum > 150, "surface not lit: {:?}", img.get_pixel(250, 380));
    assert!(detail(&img, 100, 400, 300, 450) > 2.0);
}
