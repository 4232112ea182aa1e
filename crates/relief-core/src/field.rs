//! The height fields the exact tracer intersects, one per mip level, and the one texture (an
//! atlas) that holds all their pyramids.
//!
//! A pixel whose footprint covers many texels cannot resolve the full-resolution field: tracing
//! it there costs reads at every texel the ray passes and aliases. So `exact` traces the
//! bilinear field of the mip level the pixel's footprint selects, the level a trilinear sample
//! with the same UV gradients reads (POM's), and intersects *that* field exactly (the filtered
//! surface the pixel can see; close up it is level 0, today's field). Field `L` is level `L` of
//! the heights' mean chain ([`crate::mip`]'s 2×2 box filter), every level quantized to 16 bits as
//! stored on the GPU; the CPU reference ([`crate::trace`]) traces the same [`HeightMap`]s.
//! Between two levels the result is blended over the top [`LOD_BLEND`] of each octave
//! ([`level_weight`]), so a ramp of footprints shows no step.
//!
//! Storage: each field's pyramid ([`crate::mip::exact_pyramid`], in its atlas layout
//! [`crate::mip::exact_pyramid_atlas_size`]) is encoded as RGBA16Uint, 8 bytes an entry, half of
//! the f32 pyramid's: level 0 holds a cell's four corner heights as 16-bit unorm values (the
//! heights as traced, exactly), a coarser level its bound as `[lower plane at the corner, slope
//! x, slope y, upper plane at the corner]`, the slopes in 16-bit fixed point scaled to the
//! entry's size, the planes' values rounded outward (unorm16 for a flat bound, fixed point for
//! a tilted one) and widened for the slopes' rounding
//! so that it still bounds the field ([`encode_bound`]).
//! Field 0's atlas lies at the origin, the coarser fields' side by side below it.

use crate::mip::{
    downsample, exact_pyramid_atlas_origin, exact_pyramid_atlas_size, exact_pyramid_coarse,
    exact_pyramid_position, exact_pyramid_size, level_count,
};
use crate::HeightMap;

/// The share of each octave of footprint over which `exact` blends the traces of two adjacent
/// levels (mesh/bindings.wgsl's `LOD_BLEND`): a quarter, so that three quarters of the pixels
/// pay one trace and the rest two (the coarser one costs about a quarter of the finer).
pub const LOD_BLEND: f32 = 0.25;

/// A height as the exact tracer stores it: 16-bit unorm, `k = round(h · 65535)`, decoded as the
/// shader does, `k · (1 / 65535)` in f32 (a multiply, correctly rounded on both sides: the GPU's
/// and the CPU's fields are the same numbers; a division is not exact in every shading language).
pub fn quantize(h: f32) -> f32 {
    decode_unorm16(unorm16(h))
}

/// A stored unorm16 value as the shader decodes it (mesh/height_field.wgsl's `unorm16`).
pub fn decode_unorm16(k: u16) -> f32 {
    k as f32 * (1.0f32 / 65535.0)
}

fn unorm16(h: f32) -> u16 {
    // round() half away from zero, without the libm call it is on x86-64's baseline (a tenth
    // of the atlas's build): x − trunc(x) is exact below 2^16.
    let x = h.clamp(0.0, 1.0) * 65535.0;
    let t = x as u32;
    (t + (x - t as f32 >= 0.5) as u32) as u16
}

/// `x.round()` (half away from zero) for |x| < 2^52, NaN as 0 (which `round` keeps as NaN and
/// every caller's cast turns into 0), without a libm call: `x - trunc(x)` is exact there.
fn round64(x: f64) -> f64 {
    let t = x as i64 as f64;
    let d = x - t;
    if d >= 0.5 {
        t + 1.0
    } else if d <= -0.5 {
        t - 1.0
    } else {
        t
    }
}

/// `x.floor()` for |x| < 2^52 (see [`round64`]).
fn floor64(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// `x.ceil()` for |x| < 2^52 (see [`round64`]).
fn ceil64(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t < x {
        t + 1.0
    } else {
        t
    }
}

/// The map as `exact` traces it at level 0: every height [`quantize`]d.
pub fn quantized(map: &HeightMap) -> HeightMap {
    HeightMap {
        width: map.width,
        height: map.height,
        data: map.data.iter().map(|&h| quantize(h)).collect(),
    }
}

/// The fields `exact` traces for a height map: level 0 (the map, quantized to 16 bits) and
/// each level of its mean chain, the means of the quantized level below quantized again.
pub fn exact_fields(map: &HeightMap) -> Vec<HeightMap> {
    let mut out = vec![quantized(map)];
    for _ in 1..level_count(map.width, map.height) {
        let prev = out.last().expect("level 0 is there");
        let (data, width, height) = downsample(
            &prev.data,
            prev.width,
            prev.height,
            0.0f32,
            |a, b| a + b,
            |a, n| a / n,
        );
        out.push(HeightMap {
            width,
            height,
            data: data.into_iter().map(quantize).collect(),
        });
    }
    out
}

/// Which fields a pixel traces at footprint level `lod` (log2 of texels per pixel, bias
/// applied), among `fields`: `(L, w)`, the finer level and the weight of level `L + 1` in the
/// blend (0: level `L` alone). The shader (mesh/parallax.wgsl, `exact_lod`) computes the same
/// in f32.
pub fn level_weight(lod: f32, fields: usize) -> (usize, f32) {
    let top = fields.saturating_sub(1) as f32;
    let l = lod.clamp(0.0, top);
    let base = l.floor();
    let w = ((l - base - (1.0 - LOD_BLEND)) / LOD_BLEND).clamp(0.0, 1.0);
    let level = base as usize;
    (level, if level + 1 < fields { w } else { 0.0 })
}

/// Where one field's pyramid lies in the atlas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldPlace {
    /// The field's size in texels (its mip level's).
    pub size: (u32, u32),
    /// Its pyramid's padded size ([`exact_pyramid_size`]).
    pub padded: (u32, u32),
    /// Its pyramid's levels.
    pub levels: u32,
    /// The corner of its own atlas ([`exact_pyramid_atlas_size`]) in the shared one.
    pub origin: (u32, u32),
}

/// The size of the shared atlas and each field's place in it, from the map's size alone:
/// field 0's atlas at the origin, every coarser field's side by side in one band below it.
pub fn atlas_layout(w: u32, h: u32) -> ((u32, u32), Vec<FieldPlace>) {
    let mut places = Vec::new();
    let (mut fw, mut fh) = (w, h);
    let (mut x, mut band, mut top) = (0u32, 0u32, 0u32);
    let mut width = 0u32;
    for l in 0..level_count(w, h) {
        let (pw, ph, levels) = exact_pyramid_size(fw, fh);
        let (aw, ah) = exact_pyramid_atlas_size(pw, ph, levels);
        let origin = if l == 0 {
            top = ah;
            (0, 0)
        } else {
            let o = (x, top);
            x += aw;
            band = band.max(ah);
            o
        };
        width = width.max(origin.0 + aw);
        places.push(FieldPlace {
            size: (fw, fh),
            padded: (pw, ph),
            levels,
            origin,
        });
        (fw, fh) = ((fw / 2).max(1), (fh / 2).max(1));
    }
    ((width, top + band), places)
}

/// Every field's pyramid in one RGBA16Uint texture.
pub struct FieldAtlas {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// The texels, row by row.
    pub texels: Vec<[u16; 4]>,
    /// Each field's place ([`atlas_layout`]).
    pub places: Vec<FieldPlace>,
}

/// Builds the atlas of `fields` ([`exact_fields`]) in memory, from [`field_atlas_parts`].
pub fn field_atlas(fields: &[HeightMap]) -> FieldAtlas {
    let base = &fields[0];
    let ((width, height), _) = atlas_layout(base.width, base.height);
    let mut texels = vec![[0u16; 4]; width as usize * height as usize];
    let places = field_atlas_parts(fields, |part| {
        let w = part.width as usize;
        for (r, row) in part.texels.chunks(w).enumerate() {
            let at = (part.origin.1 as usize + r) * width as usize + part.origin.0 as usize;
            texels[at..at + w].copy_from_slice(row);
        }
    });
    FieldAtlas {
        width,
        height,
        texels,
        places,
    }
}

/// A rectangle of the atlas ([`field_atlas_parts`]): its corner, and its texels row by row,
/// `width` of them a row.
pub struct AtlasPart<'a> {
    /// The corner in the atlas.
    pub origin: (u32, u32),
    /// Texels a row.
    pub width: u32,
    /// The texels, row by row.
    pub texels: &'a [[u16; 4]],
}

/// Atlas rows a band of a field's level 0 ([`field_atlas_parts`]) holds.
const BAND_ROWS: usize = 256;

/// Every field's pyramid as rectangles of the atlas ([`atlas_layout`]), handed to `put` one at
/// a time and dropped after: each level 0 in bands of rows, each coarser level whole. A caller
/// that uploads each part holds no atlas of its own (at 4096² it was 288 MiB on top of the
/// texture, the load's peak). The parts do not overlap; texels outside them are zero (the
/// padding). Returns each field's place.
pub fn field_atlas_parts(
    fields: &[HeightMap],
    mut put: impl FnMut(AtlasPart<'_>),
) -> Vec<FieldPlace> {
    let base = &fields[0];
    let (_, places) = atlas_layout(base.width, base.height);
    let threads = crate::par::threads();
    for (field, place) in fields.iter().zip(&places) {
        let (fw, fh) = (field.width, field.height);
        let (pw, ph) = place.padded;
        // Level 0, each cell's corners, straight from the heights (held as [f32; 4] cells it
        // took 16 bytes a texel more, 268 MB at 4096²), a share of each band's rows per core;
        // the padding stays zero. Before the coarse levels, so that its buffers are gone when
        // theirs are made.
        let (ox, oy) = place.origin;
        let rows = ph.div_ceil(2) as usize;
        let width = 2 * pw as usize;
        // The heights as stored, converted once rather than four times (once per cell corner).
        let k = crate::par::map(&field.data, |&h| unorm16(h));
        let (fwu, fhu) = (fw as usize, fh as usize);
        let mut band = vec![[0u16; 4]; BAND_ROWS.min(rows) * width];
        for r0 in (0..rows).step_by(BAND_ROWS) {
            let n = BAND_ROWS.min(rows - r0);
            let out = &mut band[..n * width];
            out.fill([0; 4]);
            let per = n.div_ceil(threads).max(1);
            std::thread::scope(|scope| {
                for (b, out) in out.chunks_mut(per * width).enumerate() {
                    let data = &k;
                    scope.spawn(move || {
                        for (j, row) in out.chunks_mut(width).enumerate() {
                            let r = r0 + b * per + j;
                            // Atlas row r holds map rows 2r and 2r + 1 (exact_pyramid_position),
                            // each cell the corners of crate::mip::exact_cell, wrapping.
                            for y in [2 * r, 2 * r + 1].into_iter().filter(|&y| y < fhu) {
                                let a = &data[y * fwu..][..fwu];
                                let c = &data[(y + 1) % fhu * fwu..][..fwu];
                                for x in 0..fwu {
                                    let x1 = if x + 1 == fwu { 0 } else { x + 1 };
                                    row[2 * x + (y & 1)] = [a[x], a[x1], c[x], c[x1]];
                                }
                            }
                        }
                    });
                }
            });
            put(AtlasPart {
                origin: (ox, oy + r0 as u32),
                width: width as u32,
                texels: out,
            });
        }
        drop((k, band));
        let (coarse, cw, ch) = exact_pyramid_coarse(&field.data, fw, fh);
        debug_assert_eq!((cw, ch), place.padded);
        for (k, level) in coarse.iter().enumerate() {
            let k = k as u32 + 1;
            let (lw, lh) = ((pw >> k).max(1), (ph >> k).max(1));
            let (lx, ly) = exact_pyramid_atlas_origin(pw, ph, k);
            // Encoded on every core (most of the atlas's time after the pyramids), then placed.
            let encoded = encode_level(level, k);
            let part_width = 2 * lw;
            let mut part = vec![[0u16; 4]; (part_width * lh.div_ceil(2)) as usize];
            for (i, entry) in encoded.into_iter().enumerate() {
                let (x, y) = (i as u32 % lw, i as u32 / lw);
                let (sx, sy) = exact_pyramid_position(x, y);
                part[(sy * part_width + sx) as usize] = entry;
            }
            put(AtlasPart {
                origin: (ox + lx, oy + ly),
                width: part_width,
                texels: &part,
            });
        }
    }
    places
}

/// Coarse level `k`'s bounds as the atlas stores them ([`encode_bound`]), split over the
/// cores. (Level 0's corners go straight from the heights: [`field_atlas_parts`].)
fn encode_level(level: &[[f32; 4]], k: u32) -> Vec<[u16; 4]> {
    debug_assert!(k > 0);
    crate::par::map(level, |e| encode_bound(*e, 1 << k))
}

/// A coarse entry `[c, sx, sy, thick]` ([`crate::mip::exact_pyramid`]) of an entry `span` texels wide as
/// the atlas stores it. The slopes are 16-bit fixed point in units of [`slope_unit`]`(span)`
/// (the mean gradient over an entry is at most 1 / span, heights being in `[0, 1]`, so every
/// level keeps the same relative precision); the lower plane's value at the corner is lowered
/// and the upper one's raised by the most the rounded slopes depart from the exact ones across
/// the entry (|Δs| · span per axis, each in the direction that could cut into the field), then
/// both rounded outward. A flat bound (both slopes zero) stores them as unorm16, exact for a
/// terrace (its height is a texel's), clamped to `[0, 1]` where every height lies; a tilted one
/// in units of [`PLANE_UNIT`], since a tilted plane's value at the corner may leave `[0, 1]`.
/// The shader tells them apart by the slopes.
pub fn encode_bound([c, sx, sy, thick]: [f32; 4], span: u32) -> [u16; 4] {
    let unit = slope_unit(span) as f64;
    // Divisions by the units are multiplications by their inverses, exact for powers of two.
    let per_unit = 1.0 / unit;
    let fixed = |s: f32| round64(s as f64 * per_unit).clamp(-32767.0, 32767.0) as i16;
    let (qx, qy) = (fixed(sx), fixed(sy));
    let (dx, dy) = (qx as f64 * unit - sx as f64, qy as f64 * unit - sy as f64);
    let s = span as f64;
    let (c, top) = (c as f64, c as f64 + thick as f64);
    let lo = c - (dx.max(0.0) + dy.max(0.0)) * s;
    let hi = top + ((-dx).max(0.0) + (-dy).max(0.0)) * s;
    let plane = PLANE_UNIT as f64;
    let per_plane = 1.0 / plane;
    let (lo_q, hi_q) = (floor64(lo * per_plane), ceil64(hi * per_plane));
    if qx == 0 && qy == 0 {
        return [down(lo), 0, 0, up(hi)];
    }
    if lo_q < -32767.0 || hi_q > 32767.0 {
        // Planes beyond the fixed point's range (not met on real maps): the flat bound of
        // their extremes over the entry.
        let (fx, fy) = (qx as f64 * unit, qy as f64 * unit);
        let corners = [(0.0, 0.0), (s, 0.0), (0.0, s), (s, s)];
        let lo = corners
            .iter()
            .map(|&(u, v)| lo + fx * u + fy * v)
            .fold(f64::MAX, f64::min);
        let hi = corners
            .iter()
            .map(|&(u, v)| hi + fx * u + fy * v)
            .fold(f64::MIN, f64::max);
        return [down(lo), 0, 0, up(hi)];
    }
    [lo_q as i16 as u16, qx as u16, qy as u16, hi_q as i16 as u16]
}

/// The step of a tilted bound's plane values (their 16-bit fixed point): 2^-13, so that they
/// span `[-4, 4)`.
pub const PLANE_UNIT: f32 = 1.0 / 8192.0;

/// The step of a bound's slopes for an entry `span` texels wide: 2^-15 / span (a power of two,
/// so that the shader's decoding, a multiply, is exact).
pub fn slope_unit(span: u32) -> f32 {
    // 2^-15 / span, exact for the power-of-two spans, without powi's call.
    1.0 / (32768.0 * span as f32)
}

/// An entry's slope as the shader decodes it.
pub fn decode_slope(raw: u16, span: u32) -> f32 {
    raw as i16 as f32 * slope_unit(span)
}

/// A tilted bound's plane value as the shader decodes it.
pub fn decode_plane(raw: u16) -> f32 {
    raw as i16 as f32 * PLANE_UNIT
}

/// `x` as unorm16 rounded down (a value within 1% of a step of one counts as that step: the heights
/// and the bounds built from them are exact steps up to f32 rounding).
fn down(x: f64) -> u16 {
    let v = x.clamp(0.0, 1.0) * 65535.0;
    let r = round64(v);
    (if (v - r).abs() < 1e-2 { r } else { floor64(v) }) as u16
}

/// `x` as unorm16 rounded up (see [`down`]).
fn up(x: f64) -> u16 {
    let v = x.clamp(0.0, 1.0) * 65535.0;
    let r = round64(v);
    (if (v - r).abs() < 1e-2 { r } else { ceil64(v) }) as u16
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::height::Border;

    #[test]
    fn the_rounding_helpers_are_the_std_ones() {
        // round64 / floor64 / ceil64 and unorm16 replace libm calls: the same answers on
        // halves, integers, negatives and values a hair off each, and NaN as the casts take it.
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            65534.5,
            1e15 + 0.5,
            -7.0,
        ];
        for i in 0..20_000 {
            let x = (i as f64 - 10_000.0) * 0.0625;
            xs.extend([x, x.next_up(), x.next_down()]);
        }
        for &x in &xs {
            assert_eq!(round64(x), x.round(), "round {x}");
            assert_eq!(floor64(x), x.floor(), "floor {x}");
            assert_eq!(ceil64(x), x.ceil(), "ceil {x}");
        }
        assert_eq!(round64(f64::NAN) as i16, f64::NAN.round() as i16);
        for i in 0..=200_000u32 {
            let h = i as f32 / 200_000.0;
            for h in [h, h.next_up(), h.next_down()] {
                let want = (h.clamp(0.0, 1.0) * 65535.0).round() as u16;
                assert_eq!(unorm16(h), want, "{h}");
            }
        }
        assert_eq!(unorm16(-1.0), 0);
        assert_eq!(unorm16(2.0), 65535);
    }

    fn noise(w: u32, h: u32, seed: u32) -> HeightMap {
        let mut s = seed;
        let data = (0..w * h)
            .map(|_| {
                s = s.wrapping_mul(1664525).wrapping_add(1013904223);
                (s >> 8) as f32 / (1u32 << 24) as f32
            })
            .collect();
        HeightMap {
            width: w,
            height: h,
            data,
        }
    }

    /// Decodes an atlas entry as the shader does: level 0 corners, or the bound's planes.
    fn bound(t: [u16; 4], span: u32) -> (f64, f64, f64, f64) {
        let flat = t[1] == 0 && t[2] == 0;
        let value = |v: u16| {
            if flat {
                decode_unorm16(v)
            } else {
                decode_plane(v)
            }
        };
        (
            value(t[0]) as f64,
            decode_slope(t[1], span) as f64,
            decode_slope(t[2], span) as f64,
            value(t[3]) as f64,
        )
    }

    #[test]
    fn tilted_bounds_whose_planes_leave_the_unit_range_stay_tilted() {
        // A steep ramp: the lower plane is below 0 at an entry's corner, yet the bound keeps
        // its slope (it once fell back to a flat [0, 1]-wide bound there).
        let t = encode_bound([-0.25, 0.1, 0.0, 0.01], 8);
        let (lo, sx, _, hi) = bound(t, 8);
        assert!((sx - 0.1).abs() <= slope_unit(8) as f64, "{sx}");
        assert!(
            lo <= -0.25 && lo > -0.2505 && (-0.24..-0.2394).contains(&hi),
            "{t:?}"
        );
    }

    #[test]
    fn every_encoded_bound_holds_the_field_it_covers() {
        // Noise, a steep ramp (planes leave [0, 1]) and terraces, at a power of two and not.
        let ramp = HeightMap {
            width: 40,
            height: 24,
            data: (0..40 * 24).map(|i| (i % 40) as f32 / 39.0).collect(),
        };
        let terrace = HeightMap {
            width: 32,
            height: 32,
            data: (0..32 * 32)
                .map(|i| if (i % 32) / 8 % 2 == 0 { 0.75 } else { 0.25 })
                .collect(),
        };
        for map in [noise(64, 64, 1), noise(37, 21, 2), ramp, terrace] {
            let fields = exact_fields(&map);
            let atlas = field_atlas(&fields);
            for (field, place) in fields.iter().zip(&atlas.places) {
                let (pw, ph) = place.padded;
                for k in 1..place.levels {
                    let span = 1u32 << k;
                    let (lw, lh) = ((pw >> k).max(1), (ph >> k).max(1));
                    let (ox, oy) = exact_pyramid_atlas_origin(pw, ph, k);
                    for y in 0..lh {
                        for x in 0..lw {
                            if x * span >= field.width || y * span >= field.height {
                                continue;
                            }
                            let (sx, sy) = exact_pyramid_position(x, y);
                            let t = atlas.texels[((place.origin.1 + oy + sy) * atlas.width
                                + place.origin.0
                                + ox
                                + sx) as usize];
                            let (lo, gx, gy, hi) = bound(t, span);
                            // Every texel of the entry, its far edges included (up to the f32
                            // rounding of the decoded values, which the shader shares).
                            for v in 0..=span {
                                for u in 0..=span {
                                    let (tx, ty) = (x * span + u, y * span + v);
                                    if tx > field.width || ty > field.height {
                                        continue;
                                    }
                                    let h = field.at(tx as i64, ty as i64, Border::Wrap) as f64;
                                    let p = gx * u as f64 + gy * v as f64;
                                    assert!(
                                        lo + p <= h + 1e-7 && h <= hi + p + 1e-7,
                                        "{}×{} field {}x{} level {k} entry ({x}, {y}) at \
                                         ({u}, {v}): {h} outside [{}, {}]",
                                        map.width,
                                        map.height,
                                        field.width,
                                        field.height,
                                        lo + p,
                                        hi + p
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn level_zero_holds_the_quantized_corners() {
        let map = noise(16, 8, 3);
        let fields = exact_fields(&map);
        let atlas = field_atlas(&fields);
        for y in 0..8u32 {
            for x in 0..16u32 {
                let (sx, sy) = exact_pyramid_position(x, y);
                let t = atlas.texels[(sy * atlas.width + sx) as usize];
                let at = |dx: u32, dy: u32| {
                    unorm16(fields[0].at((x + dx) as i64, (y + dy) as i64, Border::Wrap))
                };
                assert_eq!(t, [at(0, 0), at(1, 0), at(0, 1), at(1, 1)]);
                assert_eq!(
                    quantize(map.data[(y * 16 + x) as usize]),
                    fields[0].data[(y * 16 + x) as usize]
                );
            }
        }
    }

    #[test]
    fn a_flat_terrace_keeps_a_thickness_of_zero() {
        let fields = exact_fields(&HeightMap::constant(32, 32, 0.6));
        let atlas = field_atlas(&fields);
        let (pw, ph) = atlas.places[0].padded;
        let (ox, oy) = exact_pyramid_atlas_origin(pw, ph, 2);
        let t = atlas.texels[(oy * atlas.width + ox) as usize];
        assert_eq!(t[0], t[3], "{t:?}");
        assert_eq!(t[0], unorm16(0.6));
    }

    #[test]
    fn fields_are_the_quantized_mean_chain_and_fit_side_by_side() {
        let map = noise(300, 200, 4);
        let fields = exact_fields(&map);
        assert_eq!(fields.len() as u32, level_count(300, 200));
        assert_eq!((fields[1].width, fields[1].height), (150, 100));
        let mean =
            (fields[0].data[0] + fields[0].data[1] + fields[0].data[300] + fields[0].data[301])
                / 4.0;
        assert_eq!(fields[1].data[0], quantize(mean));
        let ((w, h), places) = atlas_layout(300, 200);
        // No two fields' atlases overlap, and all lie inside.
        let rects: Vec<_> = places
            .iter()
            .map(|p| {
                let (aw, ah) = exact_pyramid_atlas_size(p.padded.0, p.padded.1, p.levels);
                (p.origin.0, p.origin.1, p.origin.0 + aw, p.origin.1 + ah)
            })
            .collect();
        for (i, a) in rects.iter().enumerate() {
            assert!(a.2 <= w && a.3 <= h, "{a:?} outside {w}×{h}");
            for b in &rects[i + 1..] {
                assert!(
                    a.2 <= b.0 || b.2 <= a.0 || a.3 <= b.1 || b.3 <= a.1,
                    "{a:?} {b:?}"
                );
            }
        }
    }

    #[test]
    fn levels_blend_only_over_the_top_of_each_octave() {
        assert_eq!(level_weight(-3.0, 5), (0, 0.0));
        assert_eq!(level_weight(0.5, 5), (0, 0.0));
        assert_eq!(level_weight(1.875, 5), (1, 0.5));
        assert_eq!(level_weight(2.0, 5), (2, 0.0));
        // The coarsest field has nothing to blend into.
        assert_eq!(level_weight(9.0, 5), (4, 0.0));
        // Continuous: just below an integer the weight of the next level is nearly 1.
        let (l, w) = level_weight(2.0 - 1e-4, 5);
        assert_eq!(l, 1);
        assert!(w > 0.999);
    }
}
