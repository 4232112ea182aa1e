//! The examples run as tests: `own_device` (your device, your render pass) and `offscreen`
//! (relief's headless target) draw the same scene, so they must draw the same picture.

#[allow(dead_code)]
mod own_device {
    include!("../examples/own_device.rs");
}
#[allow(dead_code)]
mod offscreen {
    include!("../examples/offscreen.rs");
}

fn load(path: &std::path::Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

#[test]
fn both_examples_draw_the_same_lit_bricks() {
    let dir = std::env::temp_dir().join(format!("relief-examples-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (a, b) = (dir.join("own_device.png"), dir.join("offscreen.png"));
    own_device::run(&a).unwrap_or_else(|e| {
        panic!("the own_device example needs a GPU adapter (Mesa's lavapipe will do; ./test installs it): {e}")
    });
    offscreen::run(&b).unwrap_or_else(|e| {
        panic!("the offscreen example needs a Vulkan adapter (Mesa's lavapipe will do; ./test installs it): {e}")
    });
    let (a, b) = (load(&a), load(&b));
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(a.dimensions(), own_device::SIZE);
    assert_eq!(b.dimensions(), offscreen::SIZE);
    assert_eq!(
        own_device::shading().technique,
        offscreen::shading().technique
    );

    // A lit surface, not a cleared target: most pixels differ from the background, and the
    // relief's light and shade span a range of values.
    let luma = |p: &image::Rgba<u8>| (p[0] as u32 + p[1] as u32 + p[2] as u32) / 3;
    let lit = a.pixels().filter(|p| luma(p) > 20).count();
    assert!(lit * 2 > a.pixels().count(), "{lit} lit pixels");
    let (lo, hi) = a
        .pixels()
        .map(luma)
        .fold((255, 0), |(lo, hi), l| (lo.min(l), hi.max(l)));
    assert!(hi - lo > 60, "luma {lo}..{hi}");

    // The same picture both ways (the two adapters may differ, Vulkan or GL: a byte or two).
    let diffs: Vec<u8> = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| x.abs_diff(*y))
        .collect();
    let mean = diffs.iter().map(|&d| d as f64).sum::<f64>() / diffs.len() as f64;
    let far = diffs.iter().filter(|&&d| d > 8).count();
    assert!(
        mean < 0.5 && far * 1000 < diffs.len(),
        "mean {mean}, {far} channels off by > 8"
    );
}
