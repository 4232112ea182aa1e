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

/// Toksvig's effective specular exponent for a mean normal of length `len` (Toksvig 2005,
/// "Mipmapping normal maps"): `s · |Na| / (|Na| + s(1 − |Na|))`, at least 1. The shader applies
/// the same formula to the normal map's mip alpha.
pub fn toksvig_exponent(len: f32, s: f32) -> f32 {
    let len = len.clamp(1e-3, 1.0);
    (s * len / (len + s * (1.0 - len))).max(1.0)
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

/// Padded size and level count of the exact pyramid of a `w`×`h` height map.
///
/// A GPU mip level is `max(1, P >> k)` texels wide (rounded down), so level `k` covers the whole
/// map only if `P` is a multiple of `2^k` (or a power of two, whose levels end at one texel that
/// covers everything). Padding to powers of two keeps every level down to 1×1, but can nearly
/// double each side (a 4097² map becomes 8192²: four times the memory). So the pyramid stops at
/// the coarsest level `K` for which padding each side up to a multiple of `2^K` (or to its power
/// of two, if that is smaller) wastes at most 12.5 % or 16 texels of it; the top level then has
/// several cells, which the tracer walks like any other level. Powers of two are unchanged.
/// Returns `(padded width, padded height, levels = K + 1)`.
pub fn exact_pyramid_size(w: u32, h: u32) -> (u32, u32, u32) {
    let full = level_count(w.next_power_of_two(), h.next_power_of_two());
    let pad = |n: u32, k: u32| {
        let cell = 1u32 << k;
        if cell >= n.next_power_of_two() {
            n.next_power_of_two()
        } else {
            n.div_ceil(cell) * cell
        }
    };
    let small = |n: u32, p: u32| (p as u64) * 8 <= (n as u64) * 9 || p - n <= 16;
    (0..full)
        .rev()
        .map(|k| (pad(w, k), pad(h, k), k + 1))
        .find(|&(pw, ph, _)| small(w, pw) && small(h, ph))
        // k = 0 pads nothing, so the search always ends.
        .unwrap_or((w, h, 1))
}

/// The exact tracer's pyramid as the GPU stores it: a maximum mipmap (Tevs, Ihrke & Seidel 2008,
/// "Maximum mipmaps for fast, accurate, and scalable dynamic height field rendering") with the
/// minimum beside it and the patches themselves at the bottom.
///
/// Level 0 has one entry per *bilinear cell*, the square between texel centres `(x, y)` and
/// `(x + 1, y + 1)`: its four corner heights `[h(x, y), h(x+1, y), h(x, y+1), h(x+1, y+1)]`
/// (wrapping; zeros in the padding), whose maximum bounds the bilinear patch from above. Level
/// `k` entry `(x, y)` is `[max, min, max, min]` over the corners of level-0 cells
/// `[x·2^k, (x+1)·2^k) × [y·2^k, (y+1)·2^k)`, with the padding's zeros taken in (heights are
/// never negative, so they leave every max exact and only lower a minimum: a cell is never taken
/// for flat when it is not). Sizes are padded ([`exact_pyramid_size`]) so that level `k` is
/// exactly `max(1, P >> k)` wide (a GPU mip chain's size) and still covers the whole map;
/// entries wholly past the map's edge are unused.
///
/// One RGBA texel then serves every step of the traversal: above level 0 the bound (and, where
/// max = min, the proof that the whole cell is one flat plane, so the ray's hit there is known
/// without descending), at level 0 the patch itself. Storing max and min twice makes one rule,
/// "max and min over all channels of the 2×2 below", build every level from the one under it.
/// Returns `(levels, padded width, padded height)`.
pub fn exact_pyramid(data: &[f32], w: u32, h: u32) -> (Vec<Vec<[f32; 4]>>, u32, u32) {
    let (pw, ph, level_count) = exact_pyramid_size(w, h);
    let at = |x: u32, y: u32| data[((y % h) * w + (x % w)) as usize];
    let mut base = vec![[0.0f32; 4]; (pw * ph) as usize];
    for y in 0..h {
        for x in 0..w {
            base[(y * pw + x) as usize] = [at(x, y), at(x + 1, y), at(x, y + 1), at(x + 1, y + 1)];
        }
    }
    let mut levels = vec![base];
    let (mut lw, mut lh) = (pw, ph);
    while levels.len() < level_count as usize {
        let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
        let prev = levels.last().unwrap();
        let mut next = vec![[0.0f32; 4]; (nw * nh) as usize];
        for y in 0..nh {
            for x in 0..nw {
                // The GPU's footprint: 2×2, clamped to the level below (a 1-wide axis repeats).
                let (mut mx, mut mn) = (f32::NEG_INFINITY, f32::INFINITY);
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (sx, sy) = ((2 * x + dx).min(lw - 1), (2 * y + dy).min(lh - 1));
                    for c in prev[(sy * lw + sx) as usize] {
                        mx = mx.max(c);
                        mn = mn.min(c);
                    }
                }
                next[(y * nw + x) as usize] = [mx, mn, mx, mn];
            }
        }
        levels.push(next);
        (lw, lh) = (nw, nh);
    }
    (levels, pw, ph)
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
    fn exact_pyramid_padding_stays_small() {
        // Powers of two and small maps: padded to powers of two, every level down to 1×1.
        assert_eq!(exact_pyramid_size(1024, 1024), (1024, 1024, 11));
        assert_eq!(exact_pyramid_size(1024, 4), (1024, 4, 11));
        assert_eq!(exact_pyramid_size(5, 3), (8, 4, 4));
        // Just over a power of two: a multiple of the top cell instead of double the side.
        assert_eq!(exact_pyramid_size(4097, 4097), (4608, 4608, 10));
        assert_eq!(exact_pyramid_size(1920, 1080), (1920, 1152, 8));
        for (w, h) in [
            (37, 23),
            (200, 120),
            (3000, 3000),
            (6000, 1),
            (4097, 3),
            (1, 1),
        ] {
            let (pw, ph, levels) = exact_pyramid_size(w, h);
            for (n, p) in [(w, pw), (h, ph)] {
                assert!(
                    p >= n && (p - n <= 16 || p * 8 <= n * 9),
                    "{w}×{h}: {pw}×{ph}"
                );
                // Every level covers the map: max(1, p >> k) cells of 2^k texels.
                for k in 0..levels {
                    assert!(((p >> k).max(1) << k) >= n, "{w}×{h} level {k}");
                    assert!(p >> k == 0 || (p >> k) << k == p || p.is_power_of_two());
                }
            }
        }
    }

    #[test]
    fn a_pyramid_with_several_top_cells_bounds_every_cell() {
        // 70×45 pads to 80×48 with 5 levels: the top (16-texel cells) is 5×3.
        let (w, h) = (70u32, 45u32);
        assert_eq!(exact_pyramid_size(w, h), (80, 48, 5));
        let data: Vec<f32> = (0..w * h)
            .map(|i| ((i * 7919) % 1009) as f32 / 1009.0)
            .collect();
        let (levels, pw, _) = exact_pyramid(&data, w, h);
        assert_eq!(levels.len(), 5);
        let at = |x: u32, y: u32| data[((y % h) * w + (x % w)) as usize];
        let corners = |x: u32, y: u32| [at(x, y), at(x + 1, y), at(x, y + 1), at(x + 1, y + 1)];
        for (k, level) in levels.iter().enumerate().skip(1) {
            let lw = pw >> k;
            let span = 1u32 << k;
            for y in 0..h.div_ceil(span) {
                for x in 0..w.div_ceil(span) {
                    let (mut mx, mut mn) = (f32::MIN, f32::MAX);
                    for cy in y * span..((y + 1) * span).min(h) {
                        for cx in x * span..((x + 1) * span).min(w) {
                            for c in corners(cx, cy) {
                                (mx, mn) = (mx.max(c), mn.min(c));
                            }
                        }
                    }
                    let e = level[(y * lw + x) as usize];
                    assert_eq!(e[0], mx, "level {k} ({x}, {y}) max");
                    // The min may take in padding zeros; never above the map's own.
                    assert!(e[1] <= mn, "level {k} ({x}, {y}) min");
                }
            }
        }
    }

    #[test]
    fn exact_pyramid_bounds_every_bilinear_cell() {
        // A 5×3 map (non power of two): every level-k entry's max is the max of its cells'
        // corners (at level 0, the largest of the four corners it holds).
        let data: Vec<f32> = (0..15).map(|i| ((i * 7) % 11) as f32 / 10.0).collect();
        let (cells, pw, ph) = exact_pyramid(&data, 5, 3);
        let levels: Vec<Vec<f32>> = cells
            .iter()
            .map(|l| {
                l.iter()
                    .map(|c| c.iter().cloned().fold(f32::MIN, f32::max))
                    .collect()
            })
            .collect();
        assert_eq!((pw, ph), (8, 4));
        assert_eq!(levels.len(), 4);
        let at = |x: u32, y: u32| data[((y % 3) * 5 + x % 5) as usize];
        let cell = |x: u32, y: u32| {
            at(x, y)
                .max(at(x + 1, y))
                .max(at(x, y + 1))
                .max(at(x + 1, y + 1))
        };
        for (k, level) in levels.iter().enumerate() {
            let lw = (pw >> k).max(1);
            let span = 1u32 << k;
            for y in 0..3u32.div_ceil(span.min(4)) {
                for x in 0..5u32.div_ceil(span) {
                    let mut want = f32::NEG_INFINITY;
                    for cy in (y * span)..((y + 1) * span).min(3) {
                        for cx in (x * span)..((x + 1) * span).min(5) {
                            want = want.max(cell(cx, cy));
                        }
                    }
                    if want.is_finite() {
                        assert_eq!(level[(y * lw + x) as usize], want, "level {k} ({x}, {y})");
                    }
                }
            }
        }
        // The top entry is the global maximum.
        let global = data.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
        assert_eq!(levels.last().unwrap()[0], global);
    }

    #[test]
    fn toksvig_lowers_the_exponent_where_normals_disagree() {
        assert_eq!(toksvig_exponent(1.0, 48.0), 48.0);
        // The mip of two opposite tilts (length 0.8, see above): a much wider lobe.
        let s = toksvig_exponent(0.8, 48.0);
        assert!(s < 48.0 / 5.0, "{s}");
        assert!(toksvig_exponent(0.9, 48.0) > s);
    }

    #[test]
    fn exact_pyramid_holds_the_corners_then_the_bounds() {
        let data: Vec<f32> = (0..15)
            .map(|i| ((i * 7) % 11) as f32 / 10.0 + 0.05)
            .collect();
        let (cells, pw, ph) = exact_pyramid(&data, 5, 3);
        assert_eq!((pw, ph, cells.len()), (8, 4, 4));
        let at = |x: u32, y: u32| data[((y % 3) * 5 + x % 5) as usize];
        for y in 0..ph {
            for x in 0..pw {
                let c = cells[0][(y * pw + x) as usize];
                if x < 5 && y < 3 {
                    // The corners, in the order the shader's patch solve reads them, wrapping.
                    assert_eq!(c, [at(x, y), at(x + 1, y), at(x, y + 1), at(x + 1, y + 1)]);
                } else {
                    assert_eq!(c, [0.0; 4], "padding ({x}, {y})");
                }
            }
        }
        // Coarser levels: max and min over the corners of the cells below (the max against
        // the map-only definition in exact_pyramid_bounds_every_bilinear_cell); the min is 0
        // where the entry reaches into the padding.
        for (k, level) in cells.iter().enumerate().skip(1) {
            let lw = (pw >> k).max(1);
            let span = 1u32 << k;
            for (i, c) in level.iter().enumerate() {
                let (x, y) = (i as u32 % lw, i as u32 / lw);
                let (x0, y0) = ((x * span).min(pw - 1), (y * span).min(ph - 1));
                let (x1, y1) = (((x + 1) * span).min(pw), ((y + 1) * span).min(ph));
                if x0 >= 5 || y0 >= 3 {
                    continue;
                }
                let (mut mx, mut mn) = (f32::NEG_INFINITY, f32::INFINITY);
                for cy in y0..y1 {
                    for cx in x0..x1 {
                        for v in cells[0][(cy * pw + cx) as usize] {
                            mx = mx.max(v);
                            mn = mn.min(v);
                        }
                    }
                }
                assert_eq!(*c, [mx, mn, mx, mn], "level {k} ({x}, {y})");
                let padded = x1 > 5 || y1 > 3;
                assert_eq!(mn == 0.0, padded, "level {k} ({x}, {y}) min {mn}");
            }
        }
    }

    #[test]
    fn a_flat_region_has_equal_bounds_and_a_step_does_not() {
        // 8×8, height 0.5 except one raised texel at (6, 6): cells away from it are flat.
        let data: Vec<f32> = (0..64)
            .map(|i| if i == 6 * 8 + 6 { 0.9 } else { 0.5 })
            .collect();
        let (cells, _, _) = exact_pyramid(&data, 8, 8);
        // Level 2 (4×4 cells each): the top-left entry covers cells 0..4, all corners 0.5.
        assert_eq!(cells[2][0], [0.5; 4]);
        // The bottom-right one covers the raised texel's four cells.
        assert_eq!(cells[2][3], [0.9, 0.5, 0.9, 0.5]);
        // Level 1 entry (1, 1) covers cells (2..4, 2..4), whose corners reach texel 4 only.
        assert_eq!(cells[1][5], [0.5; 4]);
    }

    #[test]
    fn odd_sizes_keep_every_texel() {
        // A 3×1 ramp: level 1 is 1×1 and must be the mean of all three.
        let chain = height_chain(&[0.0, 0.5, 1.0], 3, 1);
        assert_eq!((chain[1].1, chain[1].2), (1, 1));
        assert!((chain[1].0[0] - 0.5).abs() < 1e-6);
    }
}
