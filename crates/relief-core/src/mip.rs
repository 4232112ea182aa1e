//! CPU mip chains for the three kinds of map. Each kind needs its own filter, which is why a GPU's
//! automatic mip generation (a plain byte average) is wrong for two of them:
//!
//! * colour is averaged in *linear light* (averaging sRGB bytes darkens: the mean of black and
//!   white must be linear 0.5, i.e. sRGB byte 188, not 128);
//! * normals are averaged as vectors and renormalised;
//! * heights are averaged (the exact tracer's pyramid of plane bounds, [`exact_pyramid`], is
//!   built separately).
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
pub(crate) fn downsample<T: Copy>(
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
/// several cells, which the tracer walks like any other level. Nor is the top level narrower
/// than one cell (a map taller than wide stops where its levels are one cell wide). Powers of
/// two are unchanged, except such tall ones.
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
        // A top level at least one cell wide: the GPU's layout (exact_pyramid_atlas_size)
        // stores row pairs side by side, which needs two texels per entry in every level.
        .find(|&(pw, ph, levels)| small(w, pw) && small(h, ph) && pw >= 1 << (levels - 1))
        // k = 0 pads nothing, so the search always ends.
        .unwrap_or((w, h, 1))
}

/// Where the exact pyramid's entry `(x, y)` of any level is stored in its texture (relief-render's
/// mesh/height_field.wgsl, `pyramid_texel`, reads it there): each pair of rows `2r, 2r + 1` as texture row `r`, the
/// pair's entries of column `x` side by side at `2x` and `2x + 1`. A 64-byte cache line
/// (RGBA16Uint, relief_core::field's atlas) then holds a 4×2 block of cells, so the cell a ray enters across either face of the
/// one it leaves is often in the line just read, where plain rows put the cell below a whole row
/// away (16 KiB at 1024 wide: another line, and another page). On lavapipe this took 1–6 % off
/// the exact tracer's frame time.
pub fn exact_pyramid_position(x: u32, y: u32) -> (u32, u32) {
    ((x << 1) | (y & 1), y >> 1)
}

/// The size of the one-level texture (an atlas) that holds an exact pyramid of `levels` levels
/// padded to `pw`×`ph` ([`exact_pyramid_size`]), each level in [`exact_pyramid_position`]'s
/// layout at [`exact_pyramid_atlas_origin`]: level 0's row pairs on top (twice as wide as the
/// padded map, half as tall), every coarser level side by side in one band below, as tall as
/// level 1. Every read is then a read of mip level 0, the level picked by arithmetic on the
/// coordinates, which an adapter that fetches one mip level per 2×2 pixel quad (llvmpipe's
/// OpenGL) reads right too. 1.5 times the padded map's area (a mip chain's 1.33), and on
/// lavapipe 5–10 % slower for the exact tracer than the mipmapped layout it replaced (every
/// level's rows as far apart as level 0's); `relief_core::field` puts every field's in one.
pub fn exact_pyramid_atlas_size(pw: u32, ph: u32, levels: u32) -> (u32, u32) {
    debug_assert!(pw >= 1 << (levels - 1), "{pw}×{ph} in {levels} levels");
    let band = if levels > 1 {
        (ph >> 1).max(1).div_ceil(2)
    } else {
        0
    };
    (2 * pw, ph.div_ceil(2) + band)
}

/// Where level `k` of a `pw`×`ph` exact pyramid starts in its atlas
/// ([`exact_pyramid_atlas_size`]): level 0 at the origin; level `k >= 1` below it, after levels
/// `1..k`, which take `2·(pw >> j)` texels of width each, `2·pw - 4·(pw >> k)` in all (`pw` is a
/// multiple of the top cell, so every shift is exact). mesh/height_field.wgsl's `pyramid_texel` computes the
/// same.
pub fn exact_pyramid_atlas_origin(pw: u32, ph: u32, k: u32) -> (u32, u32) {
    if k == 0 {
        (0, 0)
    } else {
        (2 * pw - 4 * (pw >> k), ph.div_ceil(2))
    }
}

/// The exact tracer's pyramid (its levels in plain rows here; the GPU stores them as
/// [`exact_pyramid_position`] says): a maximum mipmap (Tevs, Ihrke & Seidel 2008,
/// "Maximum mipmaps for fast, accurate, and scalable dynamic height field rendering") whose
/// bounds are tilted planes instead of flat maxima, with the patches themselves at the bottom.
///
/// Level 0 has one entry per *bilinear cell*, the square between texel centres `(x, y)` and
/// `(x + 1, y + 1)`: its four corner heights `[h(x, y), h(x+1, y), h(x, y+1), h(x+1, y+1)]`
/// (wrapping; zeros in the padding). Level `k` entry `(x, y)` covers the cells
/// `[x·2^k, (x+1)·2^k) × [y·2^k, (y+1)·2^k)` on the map and is `[c, sx, sy, thick]`: with
/// `(u, v)` measured in texels from the entry's corner `(x·2^k, y·2^k)`, the lower plane is
/// `L = c + sx·u + sy·v`, and over every one of those cells `L <= h <= L + thick`. A bilinear
/// patch minus a plane is bilinear, so its extremes over a cell are at the cell's corners: the
/// bounds are taken over the texels and hold for the interpolated field everywhere, with `c`
/// rounded down and `c + thick` up to f32. `thick = 0` says the field over the whole entry *is*
/// that plane (a flat terrace or a straight ramp), so the tracer meets it there without
/// descending.
///
/// A flat bound (`sx = sy = 0`, the plain maximum) is poor on slopes: a ray grazing a smooth
/// rise must come within the rise's whole height change across a cell before the cell stops
/// excluding it, while a plane along the rise excludes it until it is within the plane's
/// thickness. Each entry's plane has the field's mean gradient over the entry (exact for the
/// bilinear field, and summed up the levels from the cells' edge differences), or is flat where
/// the flat bound is the lower one on average over the entry. On the bench's maps this cut
/// the exact tracer's reads by 5–55 % (the most on the smooth dunes, the least on the noise).
///
/// On an axis along which the entry is longer than the map (a one-texel-wide top level), the
/// entry spans several tiles of the tiling material there, so its slope on that axis is 0.
/// Sizes are padded ([`exact_pyramid_size`]) so that level `k` is exactly `max(1, P >> k)` wide
/// (a GPU mip chain's size) and still covers the whole map; entries wholly past the map's edge
/// are zero and never read. Returns `(levels, padded width, padded height)`.
pub fn exact_pyramid(data: &[f32], w: u32, h: u32) -> (Vec<Vec<[f32; 4]>>, u32, u32) {
    let (coarse, pw, ph) = exact_pyramid_coarse(data, w, h);
    let mut base = vec![[0.0f32; 4]; (pw * ph) as usize];
    for y in 0..h {
        for x in 0..w {
            base[(y * pw + x) as usize] = exact_cell(data, w, h, x, y);
        }
    }
    let mut levels = vec![base];
    levels.extend(coarse);
    (levels, pw, ph)
}

/// Level 0 entry `(x, y)` of [`exact_pyramid`]: the four corner heights of bilinear cell
/// `(x, y)`, wrapping.
pub fn exact_cell(data: &[f32], w: u32, h: u32, x: u32, y: u32) -> [f32; 4] {
    let at = |x: u32, y: u32| data[((y % h) * w + x % w) as usize];
    [at(x, y), at(x + 1, y), at(x, y + 1), at(x + 1, y + 1)]
}

/// [`exact_pyramid`]'s levels 1 and up, without level 0 (16 bytes a cell, 268 MB at 4096²),
/// whose entries [`exact_cell`] gives from the heights: what the atlas encodes
/// ([`crate::field::field_atlas`]). Returns `(levels 1.., padded width, padded height)`.
pub fn exact_pyramid_coarse(data: &[f32], w: u32, h: u32) -> (Vec<Vec<[f32; 4]>>, u32, u32) {
    let (pw, ph, level_count) = exact_pyramid_size(w, h);
    // A texel, wrapping: an entry's texels run to its far edge, one past the map's last.
    let at = |x: u32, y: u32| data[((y % h) * w + x % w) as usize];
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    // Per entry of the level below, for the next: the field's mean gradient over it (its mean
    // slope: an area-weighted mean of its children's, exact for the bilinear field) and the
    // max and min over its texels (its children's, shared edges included).
    let mut gradients: Vec<(f32, f32)> = Vec::new();
    let mut extremes: Vec<(f32, f32)> = Vec::new();
    let mut levels: Vec<Vec<[f32; 4]>> = Vec::new();
    let (mut lw, mut lh) = (pw, ph);
    for k in 1..level_count {
        let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
        let (span, child_span) = (1u32 << k, 1u32 << (k - 1));
        // An entry's size on the map (clipped at the map's edge), in texels.
        let extent =
            |x: u32, y: u32, s: u32| ((x * s + s).min(w) - x * s, (y * s + s).min(h) - y * s);
        let count = (nw * nh) as usize;
        let mut next_gradients = vec![(0.0f32, 0.0f32); count];
        let mut next_extremes = vec![(f32::NEG_INFINITY, f32::INFINITY); count];
        // Entry (x, y)'s mean gradient and extremes, from its children, and its tilted plane's
        // slope: the mean gradient, as the shader will see it (f32), and none along an axis on
        // which the entry is longer than the map (it spans several tiles there).
        let (prev_gradients, prev_extremes) = (&gradients, &extremes);
        let entry = |x: u32, y: u32| -> ((f32, f32), (f32, f32), [f32; 2]) {
            let (mut gx, mut gy, mut area) = (0.0f64, 0.0f64, 0.0f64);
            let mut ext = (f32::NEG_INFINITY, f32::INFINITY);
            let mut seen = [usize::MAX; 4];
            for (j, (dx, dy)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                // Clamped to the level below as a GPU mip footprint is; a 1-wide axis repeats
                // its child, counted once.
                let (cx, cy) = ((2 * x + dx).min(lw - 1), (2 * y + dy).min(lh - 1));
                let ci = (cy * lw + cx) as usize;
                if cx * child_span >= w || cy * child_span >= h || seen.contains(&ci) {
                    continue;
                }
                seen[j] = ci;
                let ((sx, sy), (mx, mn)) = if k == 1 {
                    // A level-0 cell: its bilinear patch's mean gradient is the mean of its
                    // opposite edges' differences.
                    let c = [
                        at(cx, cy),
                        at(cx + 1, cy),
                        at(cx, cy + 1),
                        at(cx + 1, cy + 1),
                    ];
                    let g = (
                        (c[1] - c[0] + c[3] - c[2]) / 2.0,
                        (c[2] - c[0] + c[3] - c[1]) / 2.0,
                    );
                    let e = (
                        c.iter().cloned().fold(f32::MIN, f32::max),
                        c.iter().cloned().fold(f32::MAX, f32::min),
                    );
                    (g, e)
                } else {
                    (prev_gradients[ci], prev_extremes[ci])
                };
                let (ex, ey) = extent(cx, cy, child_span);
                let a = (ex * ey) as f64;
                (gx, gy, area) = (gx + a * sx as f64, gy + a * sy as f64, area + a);
                ext = (ext.0.max(mx), ext.1.min(mn));
            }
            let g = (gx / area, gy / area);
            let slope = |s: f64, spans_tiles: bool| if spans_tiles { 0.0 } else { s as f32 };
            (
                (g.0 as f32, g.1 as f32),
                ext,
                [slope(g.0, span > w), slope(g.1, span > h)],
            )
        };
        // The entries on the map with their slopes, in order: rows split over the cores.
        let row_runs = (nh as usize).div_ceil(threads).max(1);
        let width = nw as usize;
        let entries: Vec<(u32, [f32; 2])> = std::thread::scope(|scope| {
            let runs: Vec<_> = next_gradients
                .chunks_mut(row_runs * width)
                .zip(next_extremes.chunks_mut(row_runs * width))
                .enumerate()
                .map(|(r, (grads, exts))| {
                    let entry = &entry;
                    scope.spawn(move || {
                        let mut out = Vec::new();
                        for (j, (g, e)) in grads.iter_mut().zip(exts.iter_mut()).enumerate() {
                            let i = r * row_runs * width + j;
                            let (x, y) = ((i % width) as u32, (i / width) as u32);
                            if x * span >= w || y * span >= h {
                                continue;
                            }
                            let (grad, ext, slope) = entry(x, y);
                            (*g, *e) = (grad, ext);
                            out.push((i as u32, slope));
                        }
                        out
                    })
                })
                .collect();
            runs.into_iter()
                .flat_map(|r| r.join().expect("a pyramid row run panicked"))
                .collect()
        });
        // The tilted plane's residual range over an entry's texel rows r0..r1 (corners
        // included: the bound must hold up to its edges).
        let range = |i: u32, [sx, sy]: [f32; 2], r0: u32, r1: u32| {
            let (sx, sy) = (sx as f64, sy as f64);
            let (x0, y0) = ((i % nw) * span, (i / nw) * span);
            let x1 = (x0 + span).min(w);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in (y0 + r0)..=(y0 + r1) {
                // Columns x0..=x1 of the row; x1 = w is column 0 again (the wrap).
                let start = (v % h) as usize * w as usize;
                let row = &data[start + x0 as usize..=start + x1.min(w - 1) as usize];
                let base = -sy * (v - y0) as f64;
                // (The wrapped column apart, so that this loop is a plain one the compiler
                // vectorises.)
                for (u, &hv) in row.iter().enumerate() {
                    let d = hv as f64 - sx * u as f64 + base;
                    lo = if d < lo { d } else { lo };
                    hi = if d > hi { d } else { hi };
                }
                if x1 == w {
                    let d = data[start] as f64 - sx * row.len() as f64 + base;
                    lo = if d < lo { d } else { lo };
                    hi = if d > hi { d } else { hi };
                }
            }
            (lo, hi)
        };
        let rows = |i: u32| extent(i % nw, i / nw, span).1;
        // The entry's bound from its plane's residual range (lo, hi) over its texels.
        let finish = |i: u32, [sx, sy]: [f32; 2], (lo, hi): (f64, f64)| -> [f32; 4] {
            let (sx, sy) = (sx as f64, sy as f64);
            let (ex, ey) = extent(i % nw, i / nw, span);
            // Of the tilted plane and the flat one (the plain maximum), the one whose upper
            // bound is lower on average over the entry: it lets more rays by.
            let (mx, mn) = next_extremes[i as usize];
            let tilted_mean = hi + (sx * ex as f64 + sy * ey as f64) / 2.0;
            let (c, sx, sy, top) = if tilted_mean < mx as f64 {
                (lo, sx, sy, hi)
            } else {
                (mn as f64, 0.0, 0.0, mx as f64)
            };
            if c == top {
                // Exactly a plane: kept exact (no rounding margin), as a flat terrace is.
                [c as f32, sx as f32, sy as f32, 0.0]
            } else {
                // Conservative rounding: the lower plane down, the upper one up.
                let mut cf = c as f32;
                if cf as f64 > c {
                    cf = cf.next_down();
                }
                let mut thick = (top - cf as f64) as f32;
                if (cf as f64 + thick as f64) < top {
                    thick = thick.next_up();
                }
                [cf, sx as f32, sy as f32, thick]
            }
        };
        // One read of every texel per level, split over the cores: by runs of entries (each
        // core writing its own run of the level), or, on the top levels' few large entries, by
        // bands of each entry's rows.
        let mut next = vec![[0.0f32; 4]; count];
        if entries.len() >= threads * 4 {
            let per = count.div_ceil(threads);
            std::thread::scope(|scope| {
                for (j, out) in next.chunks_mut(per).enumerate() {
                    let first = (j * per) as u32;
                    let lo = entries.partition_point(|e| e.0 < first);
                    let hi = entries.partition_point(|e| (e.0 as usize) < j * per + out.len());
                    let es = &entries[lo..hi];
                    let (range, rows, finish) = (&range, &rows, &finish);
                    scope.spawn(move || {
                        for &(i, s) in es {
                            out[(i - first) as usize] = finish(i, s, range(i, s, 0, rows(i)));
                        }
                    });
                }
            });
        } else {
            for &(i, s) in &entries {
                let n = rows(i) + 1;
                let band = n.div_ceil(threads as u32);
                let r = std::thread::scope(|scope| {
                    let parts: Vec<_> = (0..n)
                        .step_by(band as usize)
                        .map(|r0| {
                            let range = &range;
                            scope.spawn(move || range(i, s, r0, (r0 + band - 1).min(n - 1)))
                        })
                        .collect();
                    parts
                        .into_iter()
                        .map(|p| p.join().unwrap())
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, b| {
                            (a.0.min(b.0), a.1.max(b.1))
                        })
                });
                next[i as usize] = finish(i, s, r);
            }
        }
        levels.push(next);
        (gradients, extremes) = (next_gradients, next_extremes);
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
    fn the_atlas_holds_every_entry_once() {
        // Every level's entries land inside the atlas, each at its own texel, whatever the
        // map's shape: no two levels overlap.
        for (w, h) in [
            (1024, 1024),
            (1024, 4),
            (4, 1024),
            (5, 3),
            (37, 23),
            (200, 120),
            (1920, 1080),
            (48, 1),
            (1, 1),
            (3, 97),
        ] {
            let (pw, ph, levels) = exact_pyramid_size(w, h);
            let (aw, ah) = exact_pyramid_atlas_size(pw, ph, levels);
            let mut in_atlas = std::collections::HashSet::new();
            for k in 0..levels {
                let mut in_level = std::collections::HashSet::new();
                let (lw, lh) = ((pw >> k).max(1), (ph >> k).max(1));
                let (ox, oy) = exact_pyramid_atlas_origin(pw, ph, k);
                for (x, y) in (0..lh).flat_map(|y| (0..lw).map(move |x| (x, y))) {
                    let (sx, sy) = exact_pyramid_position(x, y);
                    let (ax, ay) = (ox + sx, oy + sy);
                    let at = format!("{w}×{h} level {k} ({x}, {y})");
                    assert!(ax < aw && ay < ah, "{at} → ({ax}, {ay}) outside the atlas");
                    assert!(in_level.insert((sx, sy)), "{at}: ({sx}, {sy}) twice");
                    assert!(sx < 2 * lw, "{at} → ({sx}, {sy}) outside its level");
                    assert!(in_atlas.insert((ax, ay)), "{at}: atlas ({ax}, {ay}) twice");
                }
            }
            // Twice as wide, three quarters as tall plus a row per band.
            assert_eq!(aw, 2 * pw);
            assert!(ah <= 3 * ph / 4 + 2, "{w}×{h}: {ah} atlas rows for {ph}");
        }
    }

    #[test]
    fn exact_pyramid_padding_stays_small() {
        // Powers of two and small maps: padded to powers of two, every level down to 1×1.
        assert_eq!(exact_pyramid_size(1024, 1024), (1024, 1024, 11));
        assert_eq!(exact_pyramid_size(1024, 4), (1024, 4, 11));
        // Tall: the levels stop at one cell wide, the top one 1×256.
        assert_eq!(exact_pyramid_size(4, 1024), (4, 1024, 3));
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
    fn toksvig_lowers_the_exponent_where_normals_disagree() {
        assert_eq!(toksvig_exponent(1.0, 48.0), 48.0);
        // The mip of two opposite tilts (length 0.8, see above): a much wider lobe.
        let s = toksvig_exponent(0.8, 48.0);
        assert!(s < 48.0 / 5.0, "{s}");
        assert!(toksvig_exponent(0.9, 48.0) > s);
    }

    /// Every coarse entry of `exact_pyramid(data, w, h)` bounds the field over its cells on the
    /// map: at each texel of them (the corners, where a bilinear patch minus a plane has its
    /// extremes), lower plane <= height <= lower plane + thickness; its upper plane is on
    /// average no higher than the entry's maximum (the flat bound it may replace); and an axis
    /// on which the entry is longer than the map has no slope. Returns the pyramid.
    fn check_bounds(data: &[f32], w: u32, h: u32) -> Vec<Vec<[f32; 4]>> {
        let (levels, pw, ph) = exact_pyramid(data, w, h);
        assert_eq!((pw, ph, levels.len() as u32), exact_pyramid_size(w, h));
        let at = |x: u32, y: u32| data[((y % h) * w + (x % w)) as usize] as f64;
        for (k, level) in levels.iter().enumerate().skip(1) {
            let lw = (pw >> k).max(1);
            let span = 1u32 << k;
            for y in 0..h.div_ceil(span).min((ph >> k).max(1)) {
                for x in 0..w.div_ceil(span).min(lw) {
                    let [c, sx, sy, thick] = level[(y * lw + x) as usize].map(|v| v as f64);
                    let what = format!("{w}×{h} level {k} ({x}, {y})");
                    assert!(thick >= 0.0, "{what}: thickness {thick}");
                    if span > w {
                        assert_eq!(sx, 0.0, "{what}");
                    }
                    if span > h {
                        assert_eq!(sy, 0.0, "{what}");
                    }
                    let (x0, y0) = (x * span, y * span);
                    let (x1, y1) = ((x0 + span).min(w), (y0 + span).min(h));
                    let mut max = f64::NEG_INFINITY;
                    for v in y0..=y1 {
                        for u in x0..=x1 {
                            let lower = c + sx * (u - x0) as f64 + sy * (v - y0) as f64;
                            let hv = at(u, v);
                            // Bounds are rounded outward to f32, except an exact plane's
                            // height, rounded to nearest (half an ulp).
                            let eps = 1e-7;
                            assert!(
                                lower <= hv + eps && hv <= lower + thick + eps,
                                "{what}: texel ({u}, {v}) height {hv} outside [{lower}, {}]",
                                lower + thick
                            );
                            max = max.max(hv);
                        }
                    }
                    let mean_top =
                        c + thick + (sx * (x1 - x0) as f64 + sy * (y1 - y0) as f64) / 2.0;
                    assert!(
                        mean_top <= max + 1e-6,
                        "{what}: mean upper bound {mean_top} > max {max}"
                    );
                }
            }
        }
        levels
    }

    #[test]
    fn exact_pyramid_bounds_every_cell_on_odd_and_tiling_sizes() {
        let noise = |w: u32, h: u32| -> Vec<f32> {
            (0..w * h)
                .map(|i| ((i * 7919) % 1009) as f32 / 1009.0)
                .collect()
        };
        // Smooth slopes (where the bounds tilt) with a seam where the tiling wraps.
        let slopes = |w: u32, h: u32| -> Vec<f32> {
            (0..w * h)
                .map(|i| {
                    let (x, y) = ((i % w) as f32, (i / w) as f32);
                    0.5 + 0.3 * (x * 0.11).sin() * (y * 0.07).cos() + 0.1 * x / w as f32
                })
                .collect()
        };
        // Degenerate sizes (one texel; one row), non-powers of two (5×3 pads to 8×4 and its
        // top levels are one texel tall; 70×45 pads to 80×48 and its top has 5×3 entries), a
        // power of two and a thin one.
        for (w, h) in [(1, 1), (7, 1), (2, 2), (5, 3), (70, 45), (64, 64), (256, 4)] {
            check_bounds(&noise(w, h), w, h);
            check_bounds(&slopes(w, h), w, h);
        }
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
        // The top entry covers the whole map: its upper bound reaches the global maximum
        // somewhere, and is never below it.
        let [c, sx, sy, thick] = cells[3][0];
        assert_eq!(sy, 0.0, "the top spans several tiles vertically");
        let global = data.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
        let top_at = |u: f32| c + thick + sx * u;
        assert!(top_at(0.0).max(top_at(5.0)) >= global - 1e-6);
    }

    #[test]
    fn terraces_and_ramps_are_exact_planes_and_a_bump_is_not() {
        // 16×16, height 0.5 except one raised texel at (12, 12): entries away from it are
        // flat planes of thickness 0, which the tracer meets without descending.
        let flat: Vec<f32> = (0..256)
            .map(|i| if i == 12 * 16 + 12 { 0.9 } else { 0.5 })
            .collect();
        let cells = check_bounds(&flat, 16, 16);
        assert_eq!(cells[2][0], [0.5, 0.0, 0.0, 0.0]);
        // Level 2 entry (2, 2) covers texels 8..=12 and holds the bump: not a plane, and its
        // upper bound reaches the bump's 0.9 at one of its corners at least.
        let [c, sx, sy, thick] = cells[2][2 * 4 + 2];
        assert!(thick > 0.0);
        assert!(c + thick + sx.max(0.0) * 4.0 + sy.max(0.0) * 4.0 >= 0.9 - 1e-6);
        // A straight ramp along u, h = 0.25 + u/64 (texel values exact in f32): every entry
        // that does not reach the wrap's seam at u = 16 is one plane of slope 1/64.
        let ramp: Vec<f32> = (0..256).map(|i| 0.25 + (i % 16) as f32 / 64.0).collect();
        let cells = check_bounds(&ramp, 16, 16);
        for (k, level) in cells.iter().enumerate().take(4).skip(1) {
            let span = 1u32 << k;
            let lw = 16 >> k;
            for x in 0..lw - 1 {
                let e = level[x as usize];
                assert_eq!(
                    e,
                    [0.25 + (x * span) as f32 / 64.0, 1.0 / 64.0, 0.0, 0.0],
                    "level {k} entry {x}"
                );
            }
            // The last column reaches texel 16, which wraps to 0.25: not a plane.
            assert!(level[lw as usize - 1][3] > 0.0);
        }
    }

    #[test]
    fn odd_sizes_keep_every_texel() {
        // A 3×1 ramp: level 1 is 1×1 and must be the mean of all three.
        let chain = height_chain(&[0.0, 0.5, 1.0], 3, 1);
        assert_eq!((chain[1].1, chain[1].2), (1, 1));
        assert!((chain[1].0[0] - 0.5).abs() < 1e-6);
    }
}
