//! Do a height map and the normal map shipped beside it describe the same relief?
//!
//! A tangent-space normal map encodes the slope of the relief, so for a matched pair its slopes
//! follow the height map's gradient, axis by axis: `-n.x / n.z` rises with `∂h/∂x` and, in the
//! OpenGL (Y up) convention, `n.y / n.z` with `∂h/∂y` taken down the image (the derivation in
//! [`crate::HeightMap::to_normal_map`]). Two mistakes are common with downloaded texture sets,
//! and each has its own signature in the signs of the two correlations:
//!
//! * a **depth map** (white = deepest, as LearnOpenGL's `bricks2_disp.jpg`) used as a height map
//!   negates the gradient on both axes;
//! * a normal map read with the **wrong green convention** (OpenGL vs DirectX) negates the y
//!   slope only.
//!
//! The x slope does not depend on the green convention, so its sign alone says whether the
//! height is inverted, and the y sign then says whether green is right. This is the same kind
//! of evidence as [`crate::normal_map::y_evidence`] (integrability), but it needs no assumption
//! about the normal map alone, only that the two maps belong together.

use crate::{HeightMap, NormalMap};
use glam::DVec2;

/// The bilinear height at texel coordinates (centres on integers), wrapping: materials tile.
fn bilinear(h: &HeightMap, x: f64, y: f64) -> f64 {
    crate::trace::bilinear(h, DVec2::new(x, y))
}

/// A correlation this strong (in either sign) is taken as evidence. Matched pairs correlate at
/// 0.8–1.0 (a normal map derived from its height map: above 0.95); unrelated maps near 0.
pub const EVIDENCE: f64 = 0.3;

/// The per-axis correlations between the normal map's slopes and the height map's gradient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Agreement {
    /// Pearson correlation of `-n.x / n.z` with `∂h/∂x`; `None` where either does not vary.
    pub x: Option<f64>,
    /// Pearson correlation of `n.y / n.z` with `∂h/∂y` (down the image); `None` likewise.
    pub y: Option<f64>,
    /// The `--height-scale` (UV units) at which the height map's slopes equal the normal
    /// map's, from a least-squares fit along x; `None` where x carries no relief.
    pub height_scale: Option<f64>,
}

/// What the correlations say.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Finding {
    /// Both maps describe the same relief (or the evidence does not contradict it).
    Agree,
    /// The height map is upside down relative to the normal map: a depth map.
    HeightInverted,
    /// The normal map's green channel follows the other convention.
    GreenFlipped,
    /// Both of the above.
    HeightInvertedAndGreenFlipped,
    /// One of the two is wrong, but the relief varies along one axis only, which cannot tell
    /// which.
    HeightInvertedOrGreenFlipped,
    /// The maps do not correlate (unrelated maps, or no relief): nothing to say.
    NoEvidence,
}

impl Agreement {
    /// What the two correlations say together ([`Finding`]).
    pub fn finding(&self) -> Finding {
        let sign = |c: Option<f64>| match c {
            Some(c) if c >= EVIDENCE => 1,
            Some(c) if c <= -EVIDENCE => -1,
            _ => 0,
        };
        match (sign(self.x), sign(self.y)) {
            (1, 1) | (1, 0) | (0, 1) => Finding::Agree,
            (-1, -1) | (-1, 0) => Finding::HeightInverted,
            (1, -1) => Finding::GreenFlipped,
            (-1, 1) => Finding::HeightInvertedAndGreenFlipped,
            (0, -1) => Finding::HeightInvertedOrGreenFlipped,
            _ => Finding::NoEvidence,
        }
    }

    /// The correlations as text, e.g. `x +0.97, y -0.95`.
    pub fn describe(&self) -> String {
        let f = |c: Option<f64>| c.map_or("n/a".to_string(), |c| format!("{c:+.2}"));
        format!("x {}, y {}", f(self.x), f(self.y))
    }
}

/// Pearson correlation of paired samples; `None` when either side (nearly) does not vary.
fn pearson(pairs: &[(f64, f64)]) -> Option<f64> {
    let n = pairs.len() as f64;
    if pairs.len() < 2 {
        return None;
    }
    let (ma, mb) = pairs
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for &(a, b) in pairs {
        sab += (a - ma) * (b - mb);
        saa += (a - ma) * (a - ma);
        sbb += (b - mb) * (b - mb);
    }
    // Below this the signal is quantisation noise of an 8/16-bit flat map, not relief.
    const FLAT: f64 = 1e-9;
    if saa / n < FLAT || sbb / n < FLAT {
        return None;
    }
    Some(sab / (saa * sbb).sqrt())
}

/// Compares a height map with a normal map of the same material. The maps may differ in size:
/// both are addressed by texture coordinate, and the height gradient is taken over one texel of
/// the coarser of the two, so that both see the relief at the same scale. At most about 512²
/// points are compared (a regular subset of a larger normal map).
pub fn compare(height: &HeightMap, normal: &NormalMap) -> Agreement {
    let (nw, nh) = (normal.width as usize, normal.height as usize);
    let (hw, hh) = (height.width as f64, height.height as f64);
    let stride = nw.max(nh).div_ceil(512).max(1);
    // Central differences over one texel of the coarser map, in height texels.
    let step_x = (hw / nw as f64).max(1.0);
    let step_y = (hh / nh as f64).max(1.0);
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for y in (0..nh).step_by(stride) {
        for x in (0..nw).step_by(stride) {
            let n = normal.texels[y * nw + x];
            if n.z <= 1e-3 {
                continue; // pointing along or into the surface: no slope
            }
            let u = (x as f64 + 0.5) / nw as f64;
            let v = (y as f64 + 0.5) / nh as f64;
            let (hx, hy) = (u * hw - 0.5, v * hh - 0.5);
            let gx = (bilinear(height, hx + step_x, hy) - bilinear(height, hx - step_x, hy))
                / (2.0 * step_x);
            let gy = (bilinear(height, hx, hy + step_y) - bilinear(height, hx, hy - step_y))
                / (2.0 * step_y);
            xs.push((-(n.x as f64) / n.z as f64, gx));
            ys.push((n.y as f64 / n.z as f64, gy));
        }
    }
    // The derivation in HeightMap::to_normal_map: slope = height_scale · width · ∂h/∂x per
    // height texel, so the fit through the origin of slope against gradient (its sign dropped:
    // an inverted map has the same depth) divided by the width is the scale. Taken along x,
    // which the green convention does not touch.
    let x = pearson(&xs);
    let (sg, gg) = xs
        .iter()
        .fold((0.0, 0.0), |(sg, gg), &(s, g)| (sg + s * g, gg + g * g));
    Agreement {
        x,
        y: pearson(&ys),
        height_scale: x
            .filter(|c| c.abs() >= EVIDENCE)
            .map(|_| (sg / gg).abs() / hw),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Border;

    /// A tiling relief that varies along both axes, not separably.
    fn relief(size: u32) -> HeightMap {
        let tau = std::f32::consts::TAU;
        HeightMap::new(size, size, |x, y| {
            let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
            0.5 + 0.2 * (tau * (u + 2.0 * v)).sin()
                + 0.15 * (tau * 3.0 * u).cos() * (tau * v).sin()
                + 0.1 * (tau * 5.0 * v).sin()
        })
    }

    fn inverted(h: &HeightMap) -> HeightMap {
        let mut h = h.clone();
        h.invert();
        h
    }

    fn green_flipped(n: &NormalMap) -> NormalMap {
        let mut n = n.clone();
        n.texels.iter_mut().for_each(|t| t.y = -t.y);
        n
    }

    #[test]
    fn a_normal_map_derived_from_its_height_map_agrees() {
        let h = relief(128);
        let n = h.to_normal_map(0.05 * 128.0, Border::Wrap);
        let a = compare(&h, &n);
        assert!(a.x.unwrap() > 0.95 && a.y.unwrap() > 0.95, "{a:?}");
        assert_eq!(a.finding(), Finding::Agree);
    }

    #[test]
    fn the_height_scale_that_matches_the_normal_map_is_recovered() {
        // Normals derived at several scales, on maps of both sizes: the fit returns each scale
        // (Sobel and the central difference differ only in smoothing, a few per cent here).
        for (size, scale) in [(128u32, 0.05f64), (128, 0.012), (64, 0.2)] {
            let h = relief(size);
            let n = h.to_normal_map((scale * size as f64) as f32, Border::Wrap);
            let got = compare(&h, &n).height_scale.unwrap();
            assert!((got / scale - 1.0).abs() < 0.05, "{size} {scale}: {got}");
            // The same with the depth map: depth has the same scale.
            let got = compare(&inverted(&h), &n).height_scale.unwrap();
            assert!((got / scale - 1.0).abs() < 0.05, "{size} {scale}: {got}");
        }
        // Nothing to fit without relief along x.
        let flat = HeightMap::constant(32, 32, 0.7);
        assert_eq!(
            compare(&flat, &relief(32).to_normal_map(2.0, Border::Wrap)).height_scale,
            None
        );
    }

    #[test]
    fn each_mistake_has_its_own_signature() {
        let h = relief(128);
        let n = h.to_normal_map(0.05 * 128.0, Border::Wrap);
        let cases = [
            (inverted(&h), n.clone(), Finding::HeightInverted),
            (h.clone(), green_flipped(&n), Finding::GreenFlipped),
            (
                inverted(&h),
                green_flipped(&n),
                Finding::HeightInvertedAndGreenFlipped,
            ),
        ];
        for (h, n, want) in cases {
            let a = compare(&h, &n);
            assert_eq!(a.finding(), want, "{}", a.describe());
            // The evidence is strong, not marginal.
            assert!(a.x.unwrap().abs() > 0.95 && a.y.unwrap().abs() > 0.95);
        }
    }

    #[test]
    fn the_built_in_bricks_agree_and_their_depth_map_does_not() {
        let m = crate::Material::bricks(256);
        let a = compare(&m.height, &m.normal);
        assert_eq!(a.finding(), Finding::Agree, "{}", a.describe());
        assert_eq!(
            compare(&inverted(&m.height), &m.normal).finding(),
            Finding::HeightInverted
        );
    }

    #[test]
    fn maps_of_different_sizes_are_compared_by_texture_coordinate() {
        // A 64² normal map of the relief beside its 256² height map, and the other way round.
        let fine = relief(256);
        let coarse = relief(64);
        let n_coarse = coarse.to_normal_map(0.05 * 64.0, Border::Wrap);
        let n_fine = fine.to_normal_map(0.05 * 256.0, Border::Wrap);
        for (h, n) in [(&fine, &n_coarse), (&coarse, &n_fine)] {
            let a = compare(h, n);
            assert!(a.x.unwrap() > 0.9 && a.y.unwrap() > 0.9, "{}", a.describe());
            assert_eq!(compare(&inverted(h), n).finding(), Finding::HeightInverted);
        }
    }

    #[test]
    fn one_axis_relief_cannot_tell_which_mistake() {
        // Ridges along x (the height varies down the image only): the x slope carries nothing.
        let h = HeightMap::new(64, 64, |_, y| {
            0.5 + 0.4 * (std::f32::consts::TAU * y as f32 / 64.0).sin()
        });
        let n = h.to_normal_map(3.0, Border::Wrap);
        let a = compare(&h, &n);
        assert_eq!(a.x, None);
        assert_eq!(a.finding(), Finding::Agree);
        assert_eq!(
            compare(&inverted(&h), &n).finding(),
            Finding::HeightInvertedOrGreenFlipped
        );
        assert_eq!(
            compare(&h, &green_flipped(&n)).finding(),
            Finding::HeightInvertedOrGreenFlipped
        );
    }

    #[test]
    fn flat_or_unrelated_maps_give_no_evidence() {
        let flat = HeightMap::constant(32, 32, 0.7);
        let n = relief(32).to_normal_map(2.0, Border::Wrap);
        assert_eq!(compare(&flat, &n).finding(), Finding::NoEvidence);
        assert_eq!(compare(&flat, &n).x, None);
        // High-frequency noise beside the normals of a smooth relief: unrelated maps.
        let noise = crate::procedural::noise(128);
        let a = compare(&noise, &relief(128).to_normal_map(6.4, Border::Wrap));
        assert_eq!(a.finding(), Finding::NoEvidence, "{}", a.describe());
    }
}
