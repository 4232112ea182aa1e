//! Blends against the paper's formulas and their fixed points, packing's sources, seamless
//! tiling's seam and contrast, and the height estimate's high-pass.

use super::*;
use crate::tiling;

fn n(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z).normalize()
}

#[test]
fn rnm_is_the_papers_formula_and_every_blend_keeps_a_flat_details_base() {
    let (base, detail) = (n(0.3, -0.2, 0.9), n(-0.1, 0.4, 0.8));
    // Barré-Brisebois & Hill 2012, listing "RNM": on texture values tex = n/2 + 1/2,
    // t = tex1·(2, 2, 2) + (−1, −1, 0), u = tex2·(−2, −2, 2) + (1, 1, −1),
    // r = t·dot(t, u) − u·t.z, normalised.
    let tex = |v: Vec3| v * 0.5 + 0.5;
    let t = tex(base) * 2.0 + Vec3::new(-1.0, -1.0, 0.0);
    let u = tex(detail) * Vec3::new(-2.0, -2.0, 2.0) + Vec3::new(1.0, 1.0, -1.0);
    let want = (t * t.dot(u) - u * t.z).normalize();
    let got = blend_normal(base, detail, NormalBlend::Rnm);
    assert!((got - want).length() < 1e-5, "{got} vs {want}");
    // A flat detail leaves the base (RNM, UDN, whiteout; the linear blend halves its tilt),
    // and RNM on a flat base gives the detail itself.
    for m in [NormalBlend::Rnm, NormalBlend::Udn, NormalBlend::Whiteout] {
        let r = blend_normal(base, Vec3::Z, m);
        assert!((r - base).length() < 1e-5, "{m:?}: {r}");
    }
    assert!((blend_normal(Vec3::Z, detail, NormalBlend::Rnm) - detail).length() < 1e-5);
    let lin = blend_normal(base, Vec3::Z, NormalBlend::Linear);
    assert!(lin.z > base.z, "the linear blend flattens: {lin}");
    // Strength 0 is a flat detail; whiteout multiplies the Zs.
    assert_eq!(scale_normal(detail, 0.0), Vec3::Z);
    let w = blend_normal(base, detail, NormalBlend::Whiteout);
    let want = Vec3::new(base.x + detail.x, base.y + detail.y, base.z * detail.z).normalize();
    assert!((w - want).length() < 1e-6);
}

#[test]
fn a_detail_of_another_size_is_tiled_over_the_base() {
    let base = NormalMap::constant(8, 8, Vec3::Z);
    let mut detail = NormalMap::constant(2, 2, Vec3::Z);
    detail.texels[0] = n(0.5, 0.0, 1.0);
    let out = blend_normal_maps(&base, &detail, NormalBlend::Rnm, 1.0);
    // Texel (0, 0) and (2, 0), (0, 2): the detail's tilted texel, repeated every 2 texels.
    for (x, y) in [(0, 0), (2, 0), (0, 2), (6, 6)] {
        let t = out.texels[y * 8 + x];
        assert!((t - detail.texels[0]).length() < 1e-5, "({x}, {y}): {t}");
    }
    assert!((out.texels[1] - Vec3::Z).length() < 1e-5);
}

#[test]
fn channel_sources_parse_constants_files_channels_and_inversions() {
    let c = |s: &str| s.parse::<Channel>();
    assert_eq!(
        c("0.5").unwrap(),
        Channel {
            source: ChannelSource::Constant(0.5),
            invert: false
        }
    );
    assert_eq!(c("1-0.25").unwrap().source, ChannelSource::Constant(0.25));
    assert!(c("1-0.25").unwrap().invert);
    assert_eq!(
        c("rough.png:g").unwrap().source,
        ChannelSource::File("rough.png".into(), Some(1))
    );
    let g = c("1-gloss.png").unwrap();
    assert_eq!(g.source, ChannelSource::File("gloss.png".into(), None));
    assert!(g.invert);
    assert_eq!(c("1").unwrap().source, ChannelSource::Constant(1.0));
    assert!(c("2").is_err());
    assert!(c("x.png:q").unwrap_err().contains("r, g, b or a"));
    assert!(c("").is_err());
}

/// A map that does not tile: a ramp across it (a jump of its whole range at the wrap) with
/// ripples.
fn ramp(w: u32, h: u32) -> DynamicImage {
    DynamicImage::ImageRgb8(image::RgbImage::from_fn(w, h, |x, y| {
        let v = 0.15
            + 0.6 * x as f32 / w as f32
            + 0.1 * ((x as f32 * 0.7).sin() * (y as f32 * 0.5).cos());
        let b = (v * 255.0) as u8;
        image::Rgb([b, b / 2, 255 - b])
    }))
}

fn std_dev(img: &DynamicImage) -> f64 {
    let v: Vec<f64> = img.to_rgb8().pixels().map(|p| p[0] as f64).collect();
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn seamless_maps_tile_and_keep_their_contrast() {
    let img = ramp(96, 64);
    let seams = |i: &DynamicImage| tiling::color_seams(&i.to_rgba8());
    assert!(
        seams(&img).x.shows(tiling::COLOR_FLOOR),
        "the ramp must not tile"
    );
    let before = std_dev(&img);
    for method in [SeamlessMethod::Blend, SeamlessMethod::Histogram] {
        let out = seamless(&img, SeamlessKind::Color, method, 0.25).unwrap();
        assert_eq!((out.width(), out.height()), (96, 64));
        let s = seams(&out);
        assert!(
            !s.x.shows(tiling::COLOR_FLOOR) && !s.y.shows(tiling::COLOR_FLOOR),
            "{method:?}: {s:?}"
        );
        let after = std_dev(&out);
        assert!(
            after >= 0.5 * before,
            "{method:?}: contrast {after} of {before}"
        );
    }
    // The histogram-preserving blend keeps more contrast than the plain cross-fade.
    let plain = std_dev(&seamless(&img, SeamlessKind::Color, SeamlessMethod::Blend, 0.4).unwrap());
    let kept =
        std_dev(&seamless(&img, SeamlessKind::Color, SeamlessMethod::Histogram, 0.4).unwrap());
    assert!(kept > plain, "{kept} vs {plain}");
    // Mirror: twice the size, and exactly symmetric.
    let m = seamless(&img, SeamlessKind::Color, SeamlessMethod::Mirror, 0.25)
        .unwrap()
        .to_rgb8();
    assert_eq!(m.dimensions(), (192, 128));
    assert_eq!(m.get_pixel(0, 5), m.get_pixel(191, 5));
    assert_eq!(m.get_pixel(7, 0), m.get_pixel(7, 127));
}

#[test]
fn mirrored_normal_maps_slope_the_other_way() {
    let tilt = n(0.5, 0.3, 1.0);
    let rgb: Vec<u8> = (0..16)
        .flat_map(|_| {
            (tilt * 0.5 + 0.5)
                .to_array()
                .map(|c| (c * 255.0).round() as u8)
        })
        .collect();
    let img = DynamicImage::ImageRgb8(image::RgbImage::from_raw(4, 4, rgb).unwrap());
    let out = seamless(
        &img,
        SeamlessKind::Normal(crate::NormalY::Up),
        SeamlessMethod::Mirror,
        0.25,
    )
    .unwrap();
    let map = NormalMap::from_image(&out, crate::NormalY::Up, std::path::Path::new("m")).unwrap();
    let at = |x: u32, y: u32| map.texels[(y * 8 + x) as usize];
    assert!((at(0, 0) - tilt).length() < 0.02);
    assert!(
        (at(7, 0) - Vec3::new(-tilt.x, tilt.y, tilt.z)).length() < 0.02,
        "{}",
        at(7, 0)
    );
    assert!(
        (at(0, 7) - Vec3::new(tilt.x, -tilt.y, tilt.z)).length() < 0.02,
        "{}",
        at(0, 7)
    );
}

#[test]
fn the_height_estimate_follows_the_detail_not_the_lighting() {
    // Bumps under lighting that varies slowly and strongly across the map (one period across
    // a tiling map), as a photo would have them.
    let (w, h) = (64u32, 64u32);
    let bumps = |x: u32, y: u32| ((x as f32 * 0.8).sin() * (y as f32 * 0.8).sin()) * 0.5 + 0.5;
    let img = DynamicImage::ImageRgb8(image::RgbImage::from_fn(w, h, |x, y| {
        let light = 0.6 + 0.4 * (std::f32::consts::TAU * x as f32 / w as f32).sin();
        let v = linear_to_srgb(light * (0.4 + 0.4 * bumps(x, y)));
        image::Rgb([(v * 255.0) as u8; 3])
    }));
    let est = height_from_albedo(&img, 4, false);
    let truth: Vec<f32> = (0..h)
        .flat_map(|y| (0..w).map(move |x| bumps(x, y)))
        .collect();
    let corr = |a: &[f32], b: &[f32]| {
        let (ma, mb) = (
            a.iter().sum::<f32>() / a.len() as f32,
            b.iter().sum::<f32>() / b.len() as f32,
        );
        let cov: f32 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
        let va: f32 = a.iter().map(|x| (x - ma).powi(2)).sum();
        let vb: f32 = b.iter().map(|y| (y - mb).powi(2)).sum();
        cov / (va * vb).sqrt()
    };
    let c = corr(&est.data, &truth);
    assert!(c > 0.8, "correlation with the bumps {c}");
    let light: Vec<f32> = (0..h)
        .flat_map(|_| (0..w).map(|x| (std::f32::consts::TAU * x as f32 / w as f32).sin()))
        .collect();
    // The lighting leaks through far less than it shows in the photo itself.
    let photo: Vec<f32> = img.to_luma32f().pixels().map(|p| p[0]).collect();
    let (l, before) = (corr(&est.data, &light), corr(&photo, &light));
    assert!(
        l.abs() < 0.4 * before.abs(),
        "lighting {l}, in the photo {before}"
    );
    let inverted = height_from_albedo(&img, 4, true);
    assert!((inverted.data[5] - (1.0 - est.data[5])).abs() < 1e-6);
    assert!(est.data.iter().all(|v| (0.0..=1.0).contains(v)));
}
