//! Making and combining maps: detail-normal blending, channel packing, making a texture tile,
//! and a height estimate from a photograph.

use crate::error::{CoreError, Result};
use crate::material::{linear_to_srgb, srgb_to_linear};
use crate::{HeightMap, NormalMap};
use glam::{Vec2, Vec3};
use image::DynamicImage;
use std::str::FromStr;

/// How two normal maps are combined (Barré-Brisebois & Hill 2012, "Blending in Detail").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalBlend {
    /// Reoriented normal mapping: the detail rotated onto the base's normal, as if the detail's
    /// surface were bent by the base's (§"Reoriented Normal Mapping").
    Rnm,
    /// Unreal Developer Network: the slopes added, the base's Z kept.
    Udn,
    /// Whiteout: the slopes added, the Zs multiplied (Hill's; between UDN and RNM).
    Whiteout,
    /// The vectors added and renormalised (the naive blend; flattens both).
    Linear,
}

impl FromStr for NormalBlend {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "rnm" => Ok(NormalBlend::Rnm),
            "udn" => Ok(NormalBlend::Udn),
            "whiteout" => Ok(NormalBlend::Whiteout),
            "linear" => Ok(NormalBlend::Linear),
            _ => Err(format!(
                "blend `{s}` is not one of rnm, udn, whiteout, linear"
            )),
        }
    }
}

/// One blended normal: `base` and `detail` are unit tangent-space normals (Z out of the
/// surface). RNM is the paper's listing with `t = base + (0, 0, 1)` and
/// `u = (−detail.x, −detail.y, detail.z)`: `r = t·dot(t, u)/t.z − u`.
pub fn blend_normal(base: Vec3, detail: Vec3, method: NormalBlend) -> Vec3 {
    let r = match method {
        NormalBlend::Rnm => {
            let t = base + Vec3::Z;
            let u = Vec3::new(-detail.x, -detail.y, detail.z);
            t * t.dot(u) / t.z - u
        }
        NormalBlend::Udn => Vec3::new(base.x + detail.x, base.y + detail.y, base.z),
        NormalBlend::Whiteout => Vec3::new(base.x + detail.x, base.y + detail.y, base.z * detail.z),
        NormalBlend::Linear => base + detail,
    };
    r.try_normalize().unwrap_or(Vec3::Z)
}

/// The detail's normal scaled by `strength`: its slopes times `strength` (0: flat, 1: as it is).
pub fn scale_normal(n: Vec3, strength: f32) -> Vec3 {
    Vec3::new(n.x * strength, n.y * strength, n.z.max(1e-4))
        .try_normalize()
        .unwrap_or(Vec3::Z)
}

/// `detail` laid over `base` at `strength`, with `method`. A detail of another size is tiled
/// over the base's texels (sampled bilinearly with wrap-around, renormalised), so a small
/// detail repeats as it would on the surface.
pub fn blend_normal_maps(
    base: &NormalMap,
    detail: &NormalMap,
    method: NormalBlend,
    strength: f32,
) -> NormalMap {
    let same = (base.width, base.height) == (detail.width, detail.height);
    let texels = (0..base.height)
        .flat_map(|y| (0..base.width).map(move |x| (x, y)))
        .map(|(x, y)| {
            let d = if same {
                detail.texels[(y * base.width + x) as usize]
            } else {
                // The detail at its own texel scale: one detail texel per base texel, tiled.
                sample_wrapped(detail, Vec2::new(x as f32 + 0.5, y as f32 + 0.5))
            };
            blend_normal(
                base.texels[(y * base.width + x) as usize],
                scale_normal(d, strength),
                method,
            )
        })
        .collect();
    NormalMap {
        width: base.width,
        height: base.height,
        texels,
    }
}

/// Bilinear sample of a normal map at texel coordinates `p` (texel centres at `i + ½`), wrapped.
fn sample_wrapped(map: &NormalMap, p: Vec2) -> Vec3 {
    let (w, h) = (map.width as i64, map.height as i64);
    let q = p - 0.5;
    let (x0, y0) = (q.x.floor(), q.y.floor());
    let (fx, fy) = (q.x - x0, q.y - y0);
    let at = |x: i64, y: i64| map.texels[(y.rem_euclid(h) * w + x.rem_euclid(w)) as usize];
    let (x0, y0) = (x0 as i64, y0 as i64);
    let top = at(x0, y0) * (1.0 - fx) + at(x0 + 1, y0) * fx;
    let bottom = at(x0, y0 + 1) * (1.0 - fx) + at(x0 + 1, y0 + 1) * fx;
    (top * (1.0 - fy) + bottom * fy)
        .try_normalize()
        .unwrap_or(Vec3::Z)
}

/// Where a packed channel comes from (`relief texture pack`'s SRC): a file's luma or one of
/// its channels, or a constant, each optionally inverted (`1-...`).
#[derive(Clone, Debug, PartialEq)]
pub enum ChannelSource {
    /// A constant in 0..=1.
    Constant(f32),
    /// A file: its luma (`None`) or channel 0..=3 (r, g, b, a).
    File(std::path::PathBuf, Option<usize>),
}

/// A packed channel: its source and whether it is inverted.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Where its values come from.
    pub source: ChannelSource,
    /// `1 - value` (roughness ↔ smoothness, gloss ↔ roughness).
    pub invert: bool,
}

impl FromStr for Channel {
    type Err = String;
    /// `0.5`, `file.png` (its luma), `file.png:g` (its green), `1-file.png`, `1-0.2`.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let (invert, rest) = match s.strip_prefix("1-") {
            Some(r) if !r.is_empty() => (true, r),
            _ => (false, s),
        };
        if let Ok(v) = rest.parse::<f32>() {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("channel constant `{rest}` is not in 0..=1"));
            }
            return Ok(Channel {
                source: ChannelSource::Constant(v),
                invert,
            });
        }
        let (file, channel) = match rest.rsplit_once(':') {
            Some((f, c)) if c.len() == 1 && !f.is_empty() => {
                let i = "rgba"
                    .find(c.to_ascii_lowercase().as_str())
                    .ok_or_else(|| format!("channel `{c}` of `{f}` is not r, g, b or a"))?;
                (f, Some(i))
            }
            _ => (rest, None),
        };
        if file.is_empty() {
            return Err(format!("channel source `{s}` is empty"));
        }
        Ok(Channel {
            source: ChannelSource::File(file.into(), channel),
            invert,
        })
    }
}

/// One channel of `img` as values in 0..=1: its luma (Rec. 709 weights of the stored values,
/// which for a grey map is its grey) or channel `c` (alpha 1 where it has none).
pub fn channel_values(img: &DynamicImage, c: Option<usize>) -> Vec<f32> {
    let rgba = img.to_rgba32f();
    rgba.pixels()
        .map(|p| match c {
            None => 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2],
            Some(i) => p[i],
        })
        .collect()
}

/// How [`seamless`] makes a map tile.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeamlessMethod {
    /// Cross-fade with a copy offset by half the map, over bands `width` of the map wide at
    /// the edges.
    Blend,
    /// The same cross-fade, histogram-preserving (Heitz & Neyret 2018): each channel is mapped
    /// to a Gaussian through its own histogram, the two are blended with variance-preserving
    /// weights `(w₁g₁ + w₂g₂)/√(w₁² + w₂²)`, and mapped back, so the blend keeps the map's
    /// contrast instead of washing it out.
    Histogram,
    /// The map and its mirror images, 2× each side: tiles exactly, with visible symmetry.
    Mirror,
}

impl FromStr for SeamlessMethod {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "blend" => Ok(SeamlessMethod::Blend),
            "histogram" => Ok(SeamlessMethod::Histogram),
            "mirror" => Ok(SeamlessMethod::Mirror),
            _ => Err(format!(
                "method `{s}` is not one of blend, histogram, mirror"
            )),
        }
    }
}

/// What [`seamless`] works on: colour (blended in linear light), data (heights and other linear
/// maps, as stored), or normals (blended as vectors and renormalised; mirrored copies flip X or
/// Y).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeamlessKind {
    /// sRGB colour.
    Color,
    /// Linear values (heights, masks).
    Data,
    /// A normal map, in the `y` convention of its file.
    Normal(crate::NormalY),
}

/// The cross-fade weight of the offset copy at texel `i` of `n`: 1 at the edges, falling to 0
/// over `band` texels (smoothstep).
fn edge_weight(i: u32, n: u32, band: f32) -> f32 {
    let d = (i as f32 + 0.5).min(n as f32 - i as f32 - 0.5);
    let t = (d / band.max(1.0)).clamp(0.0, 1.0);
    1.0 - t * t * (3.0 - 2.0 * t)
}

/// The map made to tile. Blend and histogram: the map cross-faded, over bands `width` (0..0.5)
/// of its size at the edges, into a copy offset by half its size, whose wrap-around edges are
/// the map's interior (so the result steps across its own edges as the map does inside); the
/// copy's own seam falls in the middle, where the map itself is kept. Mirror: 2× each side.
pub fn seamless(
    img: &DynamicImage,
    kind: SeamlessKind,
    method: SeamlessMethod,
    width: f32,
) -> Result<DynamicImage> {
    let (w, h) = (img.width(), img.height());
    if w < 4 || h < 4 {
        return Err(CoreError::invalid(
            format!("{w}×{h} image"),
            "too small to make tile (at least 4×4)",
        ));
    }
    // Texels as four linear floats (colour decoded from sRGB; normals as vectors in x, y, z).
    let rgba = img.to_rgba32f();
    let decode = |p: [f32; 4]| -> [f32; 4] {
        match kind {
            SeamlessKind::Color => [
                srgb_to_linear(p[0]),
                srgb_to_linear(p[1]),
                srgb_to_linear(p[2]),
                p[3],
            ],
            SeamlessKind::Data => p,
            SeamlessKind::Normal(_) => [p[0] * 2.0 - 1.0, p[1] * 2.0 - 1.0, p[2] * 2.0 - 1.0, p[3]],
        }
    };
    let src: Vec<[f32; 4]> = rgba.pixels().map(|p| decode(p.0)).collect();
    let at = |x: u32, y: u32| src[(y * w + x) as usize];
    let out: Vec<[f32; 4]> = match method {
        SeamlessMethod::Mirror => {
            let mut v = Vec::with_capacity((4 * w * h) as usize);
            for y in 0..2 * h {
                for x in 0..2 * w {
                    let (mx, my) = (x >= w, y >= h);
                    let sx = if mx { 2 * w - 1 - x } else { x };
                    let sy = if my { 2 * h - 1 - y } else { y };
                    let mut t = at(sx, sy);
                    if let SeamlessKind::Normal(_) = kind {
                        // A mirrored surface slopes the other way.
                        if mx {
                            t[0] = -t[0];
                        }
                        if my {
                            t[1] = -t[1];
                        }
                    }
                    v.push(t);
                }
            }
            v
        }
        SeamlessMethod::Blend | SeamlessMethod::Histogram => {
            let width = width.clamp(0.01, 0.5);
            let (bx, by) = (width * w as f32, width * h as f32);
            let weight = |x: u32, y: u32| edge_weight(x, w, bx).max(edge_weight(y, h, by));
            let shifted = |x: u32, y: u32| at((x + w / 2) % w, (y + h / 2) % h);
            let gauss = (method == SeamlessMethod::Histogram
                && !matches!(kind, SeamlessKind::Normal(_)))
            .then(|| Gaussianized::new(&src));
            (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| {
                    let k = weight(x, y);
                    let (a, b) = (at(x, y), shifted(x, y));
                    match (&gauss, kind) {
                        (_, SeamlessKind::Normal(_)) => {
                            let n = (Vec3::new(a[0], a[1], a[2]) * (1.0 - k)
                                + Vec3::new(b[0], b[1], b[2]) * k)
                                .try_normalize()
                                .unwrap_or(Vec3::Z);
                            [n.x, n.y, n.z, a[3] * (1.0 - k) + b[3] * k]
                        }
                        (Some(g), _) => {
                            let (w1, w2) = (1.0 - k, k);
                            let norm = (w1 * w1 + w2 * w2).sqrt();
                            let ia = (y * w + x) as usize;
                            let ib = (((y + h / 2) % h) * w + (x + w / 2) % w) as usize;
                            std::array::from_fn(|c| {
                                g.back(c, (w1 * g.values[c][ia] + w2 * g.values[c][ib]) / norm)
                            })
                        }
                        (None, _) => std::array::from_fn(|c| a[c] * (1.0 - k) + b[c] * k),
                    }
                })
                .collect()
        }
    };
    let (ow, oh) = if method == SeamlessMethod::Mirror {
        (2 * w, 2 * h)
    } else {
        (w, h)
    };
    let encode = |t: [f32; 4]| -> [f32; 4] {
        match kind {
            SeamlessKind::Color => [
                linear_to_srgb(t[0]),
                linear_to_srgb(t[1]),
                linear_to_srgb(t[2]),
                t[3],
            ],
            SeamlessKind::Data => t,
            SeamlessKind::Normal(_) => [t[0] * 0.5 + 0.5, t[1] * 0.5 + 0.5, t[2] * 0.5 + 0.5, t[3]],
        }
    };
    let floats: Vec<f32> = out.into_iter().flat_map(encode).collect();
    let image = image::Rgba32FImage::from_raw(ow, oh, floats).expect("sized above");
    // Written back at the input's own depth and channels.
    let img32 = DynamicImage::ImageRgba32F(image);
    Ok(match img.color() {
        image::ColorType::L8 => DynamicImage::ImageLuma8(img32.to_luma8()),
        image::ColorType::L16 => DynamicImage::ImageLuma16(img32.to_luma16()),
        image::ColorType::La8 => DynamicImage::ImageLumaA8(img32.to_luma_alpha8()),
        image::ColorType::Rgb8 => DynamicImage::ImageRgb8(img32.to_rgb8()),
        image::ColorType::Rgb16 => DynamicImage::ImageRgb16(img32.to_rgb16()),
        image::ColorType::Rgba16 => DynamicImage::ImageRgba16(img32.to_rgba16()),
        image::ColorType::Rgb32F => DynamicImage::ImageRgb32F(img32.to_rgb32f()),
        image::ColorType::Rgba32F => img32,
        _ => DynamicImage::ImageRgba8(img32.to_rgba8()),
    })
}

/// Each channel's texels mapped to standard-normal values through their own ranks (the
/// histogram transformation T of Heitz & Neyret 2018, §1.3), and back.
struct Gaussianized {
    /// Per channel, each texel's Gaussian value.
    values: [Vec<f32>; 4],
    /// Per channel, the texel values sorted (the inverse transformation's table).
    sorted: [Vec<f32>; 4],
}

impl Gaussianized {
    fn new(texels: &[[f32; 4]]) -> Gaussianized {
        let n = texels.len();
        let one = |c: usize| {
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| texels[a][c].total_cmp(&texels[b][c]));
            let mut g = vec![0.0; n];
            for (rank, &i) in order.iter().enumerate() {
                g[i] = inverse_normal_cdf((rank as f64 + 0.5) / n as f64) as f32;
            }
            let sorted = order.iter().map(|&i| texels[i][c]).collect();
            (g, sorted)
        };
        let parts: [(Vec<f32>, Vec<f32>); 4] = std::array::from_fn(one);
        let [(g0, s0), (g1, s1), (g2, s2), (g3, s3)] = parts;
        Gaussianized {
            values: [g0, g1, g2, g3],
            sorted: [s0, s1, s2, s3],
        }
    }

    /// The texel value whose Gaussian value is `g`: the inverse histogram transformation.
    fn back(&self, c: usize, g: f32) -> f32 {
        let s = &self.sorted[c];
        let p = normal_cdf(g as f64);
        let i = ((p * s.len() as f64 - 0.5).round().max(0.0) as usize).min(s.len() - 1);
        s[i]
    }
}

/// Φ, the standard normal CDF (Abramowitz & Stegun 7.1.26 for erf, |error| < 1.5·10⁻⁷).
fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.3275911 * z);
    let poly = t
        * (0.254829592
            + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
    let erf = 1.0 - poly * (-z * z).exp();
    0.5 * (1.0 + if x < 0.0 { -erf } else { erf })
}

/// Φ⁻¹ (Acklam's rational approximation, relative error < 1.2·10⁻⁹).
fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383_577_518_672_69e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let p = p.clamp(1e-12, 1.0 - 1e-12);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// A height estimate from a photograph (an estimate: a photo's brightness is lighting and
/// colour as much as relief): the logarithm of its luma in linear light (so that lighting,
/// which multiplies, adds), less its mean over `radius` texels
/// (a box blur run three times, close to a Gaussian, wrapping at the edges: the high-pass keeps
/// the detail and drops the lighting's slow gradients), stretched to 0..1; `invert` for
/// materials whose crevices are bright.
pub fn height_from_albedo(img: &DynamicImage, radius: u32, invert: bool) -> HeightMap {
    let (w, h) = (img.width(), img.height());
    let luma: Vec<f32> = img
        .to_rgb32f()
        .pixels()
        .map(|p| {
            let y = 0.2126 * srgb_to_linear(p[0])
                + 0.7152 * srgb_to_linear(p[1])
                + 0.0722 * srgb_to_linear(p[2]);
            // Light multiplies reflectance: in the logarithm it adds, and the high-pass drops it.
            (y + 1e-3).ln()
        })
        .collect();
    let mut low = luma.clone();
    for _ in 0..3 {
        low = box_blur(&low, w, h, radius);
    }
    let high: Vec<f32> = luma.iter().zip(&low).map(|(a, b)| a - b).collect();
    let (lo, hi) = high
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let span = (hi - lo).max(1e-6);
    HeightMap {
        width: w,
        height: h,
        data: high
            .iter()
            .map(|&v| {
                let t = (v - lo) / span;
                if invert {
                    1.0 - t
                } else {
                    t
                }
            })
            .collect(),
    }
}

/// The mean over a `(2r + 1)²` window, wrapping (rows, then columns, each by a running sum).
fn box_blur(src: &[f32], w: u32, h: u32, r: u32) -> Vec<f32> {
    let (w, h) = (w as i64, h as i64);
    let r = r as i64;
    let n = (2 * r + 1) as f32;
    let pass = |src: &[f32], len: i64, count: i64, idx: &dyn Fn(i64, i64) -> usize| -> Vec<f32> {
        let mut out = vec![0.0; src.len()];
        for line in 0..count {
            let mut sum: f32 = (-r..=r).map(|k| src[idx(line, k.rem_euclid(len))]).sum();
            for i in 0..len {
                out[idx(line, i)] = sum / n;
                sum += src[idx(line, (i + r + 1).rem_euclid(len))]
                    - src[idx(line, (i - r).rem_euclid(len))];
            }
        }
        out
    };
    let rows = pass(src, w, h, &|y, x| (y * w + x) as usize);
    pass(&rows, h, w, &|x, y| (y * w + x) as usize)
}

#[cfg(test)]
mod tests;
