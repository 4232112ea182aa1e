//! CPU mip chains for the three kinds of map. Each kind needs its own filter, which is why a GPU's
//! automatic mip generation (a plain byte average) is wrong for two of them:
//!
//! * colour is averaged in *linear light* (averaging sRGB bytes darkens: the mean of black and
//!   white must be linear 0.5, i.e. sRGB byte 188, not 128);
//! * normals are averaged as vectors and renormalised;
//! * heights are averaged (the min/max pyramid for exact tracing is built separately).
//!
//! Levels halve each dimension (rounding down, never below 1) and use a 2×2 box filter; for an odd
//! size the last row/column is folded into its neighbour so no texel is lost.

use crate::material::{linear_to_srgb, srgb_to_linear};
use glam::{Vec3, Vec4};

/// Number of levels of a full chain for a `w × h` base.
pub fn level_count(w: u32, h: u32) -> u32 {
    32 - w.max(h).max(1).leading_zeros()
}

/// One 2×2 (or 3-wide at odd edges) box-filter step over any averageable texel type.
fn downsample<T: Copy>(
    src: &[T],
    w: u32,
    h: u32,
    zero: T,
    add: impl Fn(T, T) -> T,
    finish: impl Fn(T, f32) -> T,
) -> (Vec<T>, u32, u32) {
    let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
    let mut out = Vec::with_capacity((nw * nh) as usize);
    for y in 0..nh {
        let y0 = (2 * y).min(h - 1);
        let y1 = if y == nh - 1 { h - 1 } else { 2 * y + 1 };
        for x in 0..nw {
            let x0 = (2 * x).min(w - 1);
            let x1 = if x == nw - 1 { w - 1 } else { 2 * x + 1 };
            let (mut acc, mut n) = (zero, 0.0);
            for yy in y0..=y1 {
                for xx in x0..=x1 {
                    acc = add(acc, src[(yy * w + xx) as usize]);
                    n += 1.0;
                }
            }
            out.push(finish(acc, n));
        }
    }
    (out, nw, nh)
}

/// The full chain of an sRGB-encoded RGBA8 image (level 0 included), averaged in linear light;
/// alpha is linear.
pub fn srgb_chain(rgba: &[u8], w: u32, h: u32) -> Vec<(Vec<u8>, u32, u32)> {
    let lin: Vec<Vec4> = rgba
        .chunks_exact(4)
        .map(|p| {
            Vec4::new(
                srgb_to_linear(p[0] as f32 / 255.0),
                srgb_to_linear(p[1] as f32 / 255.0),
                srgb_to_linear(p[2] as f32 / 255.0),
                p[3] as f32 / 255.0,
            )
        })
        .collect();
    let encode = |v: &[Vec4]| -> Vec<u8> {
        v.iter()
            .flat_map(|p| {
                let q = |c: f32| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
                [
                    q(linear_to_srgb(p.x)),
                    q(linear_to_srgb(p.y)),
                    q(linear_to_srgb(p.z)),
                    q(p.w),
                ]
            })
            .collect()
    };
    let mut out = vec![(rgba.to_vec(), w, h)];
    let (mut cur, mut cw, mut ch) = (lin, w, h);
    for _ in 1..level_count(w, h) {
        let (next, nw, nh) = downsample(&cur, cw, ch, Vec4::ZERO, |a, b| a + b, |a, n| a / n);
        out.push((encode(&next), nw, nh));
        (cur, cw, ch) = (next, nw, nh);
    }
    out
}

/// The full chain of a unit-normal map. Each level holds the renormalised mean direction and, in
/// the second tuple element, the length of the mean *before* renormalising (1 where the footprint
/// is flat, smaller where normals disagree: the input of Toksvig's specular correction).
pub fn normal_chain(texels: &[Vec3], w: u32, h: u32) -> Vec<(Vec<Vec3>, Vec<f32>, u32, u32)> {
    let mut out = vec![(texels.to_vec(), vec![1.0; texels.len()], w, h)];
    // Average the unnormalised vectors of the level above each time: the mean of means of unit
    // vectors is the mean over the whole footprint, so the length is the footprint's coherence.
    let mut cur: Vec<Vec3> = texels.to_vec();
    let (mut cw, mut ch) = (w, h);
    for _ in 1..level_count(w, h) {
        let (next, nw, nh) = downsample(&cur, cw, ch, Vec3::ZERO, |a, b| a + b, |a, n| a / n);
        let dirs = next
            .iter()
            .map(|v| v.try_normalize().unwrap_or(Vec3::Z))
            .collect();
        let lens = next.iter().map(|v| v.length().min(1.0)).collect();
        out.push((dirs, lens, nw, nh));
        (cur, cw, ch) = (next, nw, nh);
    }
    out
}

/// The full chain of a height field (mean of each footprint).
pub fn height_chain(data: &[f32], w: u32, h: u32) -> Vec<(Vec<f32>, u32, u32)> {
    let mut out = vec![(data.to_vec(), w, h)];
    let (mut cw, mut ch) = (w, h);
    for _ in 1..level_count(w, h) {
        let prev = &out.last().unwrap().0;
        let (next, nw, nh) = downsample(prev, cw, ch, 0.0, |a, b| a + b, |a, n| a / n);
        out.push((next, nw, nh));
        (cw, ch) = (nw, nh);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_counts() {
        assert_eq!(level_count(1, 1), 1);
        assert_eq!(level_count(1024, 1024), 11);
        assert_eq!(level_count(640, 3), 10);
    }

    #[test]
    fn black_and_white_average_to_linear_half() {
        let rgba = [
            0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 255,
        ];
        let chain = srgb_chain(&rgba, 2, 2);
        assert_eq!(chain.len(), 2);
        let got = chain[1].0[0] as f32 / 255.0;
        // Linear 0.5 is sRGB 0.735 (byte 188); a byte average would give 128.
        assert!((srgb_to_linear(got) - 0.5).abs() < 0.005, "{got}");
    }

    #[test]
    fn opposite_tilts_average_to_flat_and_shorter() {
        let a = Vec3::new(0.6, 0.0, 0.8);
        let b = Vec3::new(-0.6, 0.0, 0.8);
        let chain = normal_chain(&[a, b, a, b], 2, 2);
        let (dirs, lens, _, _) = &chain[1];
        assert!((dirs[0] - Vec3::Z).length() < 1e-6);
        assert!((lens[0] - 0.8).abs() < 1e-6);
    }

    #[test]
    fn odd_sizes_keep_every_texel() {
        // A 3×1 ramp: level 1 is 1×1 and must be the mean of all three.
        let chain = height_chain(&[0.0, 0.5, 1.0], 3, 1);
        assert_eq!((chain[1].1, chain[1].2), (1, 1));
        assert!((chain[1].0[0] - 0.5).abs() < 1e-6);
    }
}
