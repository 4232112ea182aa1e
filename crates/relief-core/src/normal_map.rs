//! The normal-map codec: `n = rgb * 2 - 1` (the seed tutorial's line), both ways.
//!
//! A texel `c ∈ [0, 1]³` encodes the tangent-space unit normal `n = 2c - 1`. The Y (green)
//! convention differs between tools: OpenGL / Blender / glTF store `+B` (image up) in green
//! ([`NormalY::Up`], our default), DirectX / Unreal / 3ds Max store `-B` ([`NormalY::Down`]).
//! Two-channel (RG, e.g. BC5) maps drop `z` because it follows from unit length:
//! `z = sqrt(max(0, 1 - x² - y²))` (the normal always faces out of the surface, so `z ≥ 0`).

use crate::error::{CoreError, Result};
use glam::Vec3;
use image::DynamicImage;
use std::path::Path;
use std::str::FromStr;

/// Green-channel convention of a normal map.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalY {
    /// OpenGL convention: green = +bitangent (toward the image's top).
    #[default]
    Up,
    /// DirectX convention: green = -bitangent.
    Down,
}

impl FromStr for NormalY {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "up" | "opengl" | "gl" => Ok(NormalY::Up),
            "down" | "directx" | "dx" => Ok(NormalY::Down),
            _ => Err(format!("unknown normal-map Y convention '{s}' (up, down)")),
        }
    }
}

/// A decoded normal map: unit tangent-space normals in the OpenGL (`Y up`) convention, row-major
/// with the top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalMap {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Unit tangent-space normals row by row, top row first (+Y = image up).
    pub texels: Vec<Vec3>,
}

/// Shorter than this, a decoded vector carries no direction: an encoded unit normal is off
/// unit length by quantisation alone (under 0.01 in 8 bits), while mid-grey, (128, 128, 128)
/// in 8 bits (a mask, or a hole in a baked map), decodes to a vector 0.007 long, which
/// normalising would turn into a 55° tilt along (1, 1, 1).
pub const MIN_ENCODED_LENGTH: f32 = 0.25;

/// Decodes one encoded texel: `2c - 1`, Y flipped for DirectX maps, `z` rebuilt for RG maps, then
/// normalised (quantisation leaves encoded vectors slightly off unit length). A texel that
/// decodes to (nearly) zero, shorter than [`MIN_ENCODED_LENGTH`], becomes the flat normal,
/// never NaN nor a direction made of rounding.
pub fn decode_texel(c: [f32; 3], channels: usize, y: NormalY) -> Vec3 {
    let mut n = Vec3::new(c[0], c[1], c[2]) * 2.0 - 1.0;
    if y == NormalY::Down {
        n.y = -n.y;
    }
    if channels == 2 {
        n.z = (1.0 - n.x * n.x - n.y * n.y).max(0.0).sqrt();
    }
    if n.length() < MIN_ENCODED_LENGTH {
        return Vec3::Z;
    }
    n.normalize()
}

/// Encodes a unit normal as `n * 0.5 + 0.5` in the given convention, as floats in `[0, 1]`.
pub fn encode_texel(n: Vec3, y: NormalY) -> [f32; 3] {
    let mut n = n;
    if y == NormalY::Down {
        n.y = -n.y;
    }
    ((n * 0.5 + 0.5).clamp(Vec3::ZERO, Vec3::ONE)).to_array()
}

impl NormalMap {
    /// A map of size `w × h` filled with one normal.
    pub fn constant(width: u32, height: u32, n: Vec3) -> NormalMap {
        NormalMap {
            width,
            height,
            texels: vec![n.normalize(); (width * height) as usize],
        }
    }

    /// Decodes an 8- or 16-bit image. Channels: 2 (RG, `z` reconstructed), 3 or 4 (alpha
    /// ignored). A single-channel image is refused: it is almost always a height map given where a
    /// normal map was expected.
    pub fn from_image(img: &DynamicImage, y: NormalY, what: &Path) -> Result<NormalMap> {
        let channels = img.color().channel_count() as usize;
        let (width, height) = (img.width(), img.height());
        // Whether every texel has R = G = B, found while decoding (3 and 4 channels).
        let mut gray = channels >= 3;
        let mut see = |rgb: [u16; 3]| gray &= rgb[0] == rgb[1] && rgb[1] == rgb[2];
        let texels = match channels {
            // 16-bit sources keep their precision: decode from u16 directly.
            2..=4 if img.color().bytes_per_pixel() as usize / channels == 2 => {
                let buf = img.to_rgba16();
                buf.pixels()
                    .map(|p| {
                        see([p[0], p[1], p[2]]);
                        let c = [p[0], p[1], p[2]].map(|v| v as f32 / 65535.0);
                        decode_texel(c, channels, y)
                    })
                    .collect()
            }
            2..=4 => {
                // `to_rgba8` would spread luma into RGB for a LumaA image; take the raw channels.
                let buf = img.to_rgba8();
                let raw = if channels == 2 {
                    img.to_luma_alpha8()
                        .pixels()
                        .map(|p| [p[0], p[1], 0])
                        .collect::<Vec<_>>()
                } else {
                    buf.pixels().map(|p| [p[0], p[1], p[2]]).collect()
                };
                raw.into_iter()
                    .map(|p| {
                        see(p.map(u16::from));
                        decode_texel(p.map(|v| v as f32 / 255.0), channels, y)
                    })
                    .collect()
            }
            n => {
                return Err(CoreError::invalid(
                    what.display().to_string(),
                    format!(
                        "normal map has {n} channel(s); expected 2 (RG), 3 (RGB) or 4 (RGBA) — \
                         is this a height map? pass it with --height"
                    ),
                ))
            }
        };
        // A grayscale picture saved as RGB decodes to normals along (1, 1, 1), of every length:
        // no tangent-space map looks like that, a height map does.
        if gray {
            return Err(CoreError::invalid(
                what.display().to_string(),
                "normal map is grayscale (R = G = B in every texel) — is this a height map? \
                 pass it with --height",
            ));
        }
        Ok(NormalMap {
            width,
            height,
            texels,
        })
    }

    /// Encodes to RGBA8 (alpha 255) in the OpenGL convention: the bytes the GPU samples.
    pub fn to_rgba8(&self) -> Vec<u8> {
        self.encode_rgba8(NormalY::Up)
    }

    /// Encodes to RGBA8 in convention `y`, rounding to the nearest step.
    pub fn encode_rgba8(&self, y: NormalY) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.texels.len() * 4);
        for n in &self.texels {
            let c = encode_texel(*n, y);
            out.extend(c.map(|v| (v * 255.0).round() as u8));
            out.push(255);
        }
        out
    }
}

impl NormalMap {
    /// Why this does not look like a tangent-space normal map, if it does not: many texels
    /// pointing into the surface, or a mean normal leaning far to one side (an object- or
    /// world-space map read as tangent space: a sphere's faces every way, a wall's all one
    /// way). Tangent-space normals keep z > 0, and their mean leans little: the slopes of a
    /// tiling height field sum to zero over the tile, so the normals' x and y average out
    /// however steep the relief (its mean z may be small).
    pub fn suspicion(&self) -> Option<String> {
        let n = self.texels.len().max(1) as f32;
        let inward = self.texels.iter().filter(|t| t.z < 0.0).count() as f32 / n;
        let mean = self.texels.iter().copied().sum::<Vec3>() / n;
        let why = if inward > 0.05 {
            format!(
                "{:.0}% of its normals point into the surface",
                inward * 100.0
            )
        } else if mean.truncate().length() > 0.75 {
            format!(
                "its mean normal ({:.2}, {:.2}, {:.2}) leans {:.0}° off +Z",
                mean.x,
                mean.y,
                mean.z,
                mean.angle_between(Vec3::Z).to_degrees()
            )
        } else {
            return None;
        };
        Some(format!(
            "{why}: an object- or world-space normal map, or not a normal map? relief reads \
             tangent-space maps (`relief texture check` reports on it)"
        ))
    }
}

/// What a normal-map image holds, before decoding normalises it ([`inspect`]).
#[derive(Clone, Debug, PartialEq)]
pub struct NormalStats {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Channels in the file.
    pub channels: u8,
    /// Bits per channel in the file.
    pub bits: u8,
    /// Share of texels whose encoded vector `2c - 1` is off unit length by more than 0.1
    /// (3- and 4-channel maps; an RG map's z is rebuilt, so it is always unit).
    pub not_unit: f64,
    /// Share of texels pointing into the surface (`z < 0`: blue under one half).
    pub inward: f64,
    /// Mean decoded normal (near +Z for a tangent-space map; far from it for an object-space
    /// one).
    pub mean: Vec3,
    /// Which green convention the map follows, from its integrability ([`y_evidence`]).
    pub evidence: YEvidence,
    /// Why it does not look like a tangent-space map, if it does not
    /// ([`NormalMap::suspicion`]).
    pub suspicion: Option<String>,
}

/// Reads the statistics of a normal-map image (2, 3 or 4 channels, 8 or 16 bits), decoding
/// it in the OpenGL convention.
pub fn inspect(img: &DynamicImage, what: &Path) -> Result<NormalStats> {
    let map = NormalMap::from_image(img, NormalY::Up, what)?;
    let channels = img.color().channel_count();
    let bits = img.color().bytes_per_pixel() / channels * 8;
    let rgb = img.to_rgb32f();
    let n = rgb.pixels().len().max(1) as f64;
    let mut not_unit = 0usize;
    let mut inward = 0usize;
    for p in rgb.pixels() {
        let v = Vec3::new(p[0], p[1], p[2]) * 2.0 - 1.0;
        if channels >= 3 {
            not_unit += usize::from((v.length() - 1.0).abs() > 0.1);
            inward += usize::from(v.z < 0.0);
        }
    }
    let mean = map.texels.iter().copied().sum::<Vec3>() / map.texels.len().max(1) as f32;
    Ok(NormalStats {
        width: map.width,
        height: map.height,
        channels,
        bits,
        not_unit: not_unit as f64 / n,
        inward: inward as f64 / n,
        mean,
        evidence: y_evidence(&map),
        suspicion: map.suspicion(),
    })
}

/// How well a map decoded in each green convention fits *some* height field.
///
/// A tangent-space normal `n` of the surface `z = h(x, y)` gives the slopes `p = -n.x / n.z =
/// ∂h/∂x` and `q = n.y / n.z = ∂h/∂y` (OpenGL convention, image rows downward). Slopes of a real
/// height field are integrable: the mixed derivatives agree, `∂p/∂y = ∂q/∂x`
/// (Frankot & Chellappa 1988). Reading a DirectX map as OpenGL negates `q`, so the residual of
/// that identity is small for the right convention and as large as `2·h_xy` for the wrong one.
/// Fields with no mixed derivative (flat, or ridges along one axis) cannot tell them apart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YEvidence {
    /// Mean squared `∂p/∂y − ∂q/∂x` with green read as +Y (OpenGL).
    pub residual_up: f64,
    /// The same with green read as −Y (DirectX).
    pub residual_down: f64,
}

impl YEvidence {
    /// The convention whose residual is under a quarter of the other's; `None` when neither
    /// clearly wins (or the map has no mixed slopes).
    pub fn verdict(&self) -> Option<NormalY> {
        let (u, d) = (self.residual_up, self.residual_down);
        if u + d < 1e-10 {
            None
        } else if u < 0.25 * d {
            Some(NormalY::Up)
        } else if d < 0.25 * u {
            Some(NormalY::Down)
        } else {
            None
        }
    }
}

/// The integrability residuals of `map` (decoded in the OpenGL convention) for both green
/// conventions, by central differences on the wrapped grid; texels nearly edge-on (`n.z <
/// 0.05`), whose slopes are unbounded, are left out.
pub fn y_evidence(map: &NormalMap) -> YEvidence {
    let (w, h) = (map.width as i64, map.height as i64);
    // Slopes per texel (texture-space normals: a texel spans w / h times more along y on a map
    // that is not square, as in HeightMap::to_normal_map).
    let aspect = w as f32 / h as f32;
    let slope = |x: i64, y: i64| {
        let n = map.texels[(y.rem_euclid(h) * w + x.rem_euclid(w)) as usize];
        (n.z >= 0.05).then(|| (-n.x / n.z, n.y / n.z * aspect))
    };
    let (mut up, mut down, mut count) = (0.0f64, 0.0f64, 0usize);
    for y in 0..h {
        for x in 0..w {
            let (Some(py0), Some(py1), Some(qx0), Some(qx1)) = (
                slope(x, y - 1),
                slope(x, y + 1),
                slope(x - 1, y),
                slope(x + 1, y),
            ) else {
                continue;
            };
            let dp_dy = ((py1.0 - py0.0) * 0.5) as f64;
            let dq_dx = ((qx1.1 - qx0.1) * 0.5) as f64;
            up += (dp_dy - dq_dx).powi(2);
            down += (dp_dy + dq_dx).powi(2);
            count += 1;
        }
    }
    let c = count.max(1) as f64;
    YEvidence {
        residual_up: up / c,
        residual_down: down / c,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn unit(x: f32, y: f32) -> Option<Vec3> {
        let z2 = 1.0 - x * x - y * y;
        (z2 > 0.0).then(|| Vec3::new(x, y, z2.sqrt()))
    }

    #[test]
    fn object_space_maps_and_inward_normals_are_suspected_and_tangent_space_ones_not() {
        use crate::{procedural, Border};
        // Steep tangent-space relief: no suspicion.
        for h in [procedural::noise(64), procedural::steps(64)] {
            assert_eq!(h.normals_at(0.3, Border::Wrap).suspicion(), None);
        }
        // An object-space map of a sphere: normals facing every way around.
        let sphere = NormalMap {
            width: 16,
            height: 8,
            texels: (0..128)
                .map(|i| {
                    let (u, v) = ((i % 16) as f32 / 16.0, (i / 16) as f32 / 8.0 + 0.0625);
                    let (t, p) = (u * std::f32::consts::TAU, v * std::f32::consts::PI);
                    Vec3::new(p.sin() * t.cos(), p.cos(), p.sin() * t.sin())
                })
                .collect(),
        };
        let why = sphere.suspicion().unwrap();
        assert!(
            why.contains("point into") && why.contains("world-space"),
            "{why}"
        );
        // An object-space map of a wall facing +X: every normal the same way.
        let wall = NormalMap::constant(8, 8, Vec3::new(1.0, 0.1, 0.2));
        assert!(
            wall.suspicion().unwrap().contains("leans"),
            "{:?}",
            wall.suspicion()
        );
        // One texel in ten facing inward.
        let mut inward = NormalMap::constant(10, 10, Vec3::Z);
        for t in inward.texels.iter_mut().step_by(10) {
            *t = -Vec3::Z;
        }
        assert!(inward
            .suspicion()
            .unwrap()
            .contains("10% of its normals point into"));
    }

    #[test]
    fn a_grayscale_rgb_image_is_no_normal_map() {
        // 8- and 16-bit, RGB and RGBA: R = G = B everywhere is refused as a likely height map;
        // one texel of colour (a flat normal, 128 128 255) is enough to be read as normals.
        let path = Path::new("h.png");
        let ramp = |x: u32, y: u32| (x * 20 + y * 3) as u8;
        let rgb8 = image::RgbImage::from_fn(8, 8, |x, y| image::Rgb([ramp(x, y); 3]));
        let rgba16 = image::ImageBuffer::<image::Rgba<u16>, _>::from_fn(8, 8, |x, y| {
            let v = ramp(x, y) as u16 * 257;
            image::Rgba([v, v, v, 65535])
        });
        for img in [
            DynamicImage::ImageRgb8(rgb8.clone()),
            DynamicImage::ImageRgba16(rgba16),
        ] {
            let e = NormalMap::from_image(&img, NormalY::Up, path)
                .unwrap_err()
                .to_string();
            assert!(e.contains("grayscale") && e.contains("--height"), "{e}");
        }
        let mut one = rgb8;
        one.put_pixel(3, 3, image::Rgb([128, 128, 255]));
        assert!(NormalMap::from_image(&DynamicImage::ImageRgb8(one), NormalY::Up, path).is_ok());
    }

    proptest! {
        #[test]
        fn round_trip_within_one_8bit_step(x in -0.99f32..0.99, y in -0.99f32..0.99) {
            let Some(n) = unit(x, y) else { return Ok(()) };
            for conv in [NormalY::Up, NormalY::Down] {
                let c = encode_texel(n, conv).map(|v| (v * 255.0).round() / 255.0);
                let back = decode_texel(c, 3, conv);
                let again = encode_texel(back, conv);
                for (a, b) in again.iter().zip(c) {
                    prop_assert!((a - b).abs() <= 1.0 / 255.0 + 1e-6, "{:?} vs {:?}", again, c);
                }
            }
        }

        #[test]
        fn directx_flip_is_an_involution(x in -0.99f32..0.99, y in -0.99f32..0.99) {
            let Some(n) = unit(x, y) else { return Ok(()) };
            // Encoding DirectX and reading it back as OpenGL mirrors Y; doing it twice restores it.
            let once = decode_texel(encode_texel(n, NormalY::Down), 3, NormalY::Up);
            prop_assert!((once - Vec3::new(n.x, -n.y, n.z)).length() < 1e-5);
            let twice = decode_texel(encode_texel(once, NormalY::Down), 3, NormalY::Up);
            prop_assert!((twice - n).length() < 1e-5);
        }

        #[test]
        fn two_channel_maps_rebuild_z(x in -0.7f32..0.7, y in -0.7f32..0.7) {
            let Some(n) = unit(x, y) else { return Ok(()) };
            let c = encode_texel(n, NormalY::Up);
            let back = decode_texel([c[0], c[1], 0.0], 2, NormalY::Up);
            prop_assert!((back - n).length() < 1e-4);
        }
    }

    #[test]
    fn decodes_8_and_16_bit_and_refuses_one_channel() {
        let p = Path::new("n.png");
        let flat8 = DynamicImage::ImageRgb8(image::RgbImage::from_pixel(
            2,
            2,
            image::Rgb([128, 128, 255]),
        ));
        let m = NormalMap::from_image(&flat8, NormalY::Up, p).unwrap();
        assert!((m.texels[0] - Vec3::Z).length() < 0.01);
        // Mid-grey (and near it) has no direction: flat, not (1, 1, 1) normalised; a real
        // tilt, however quantised, keeps its direction.
        for grey in [[128u8; 3], [127, 128, 129], [127; 3]] {
            let c = grey.map(|v| v as f32 / 255.0);
            assert_eq!(decode_texel(c, 3, NormalY::Up), Vec3::Z, "{grey:?}");
        }
        let tilted = decode_texel(
            [0.9, 0.5, 0.7].map(|v| (v * 255.0f32).round() / 255.0),
            3,
            NormalY::Up,
        );
        assert!(tilted.x > 0.8 && tilted.length() > 0.999, "{tilted}");
        let tilt = encode_texel(Vec3::new(0.6, 0.0, 0.8), NormalY::Up)
            .map(|v| (v * 65535.0).round() as u16);
        let img16 =
            DynamicImage::ImageRgb16(image::ImageBuffer::from_pixel(1, 1, image::Rgb(tilt)));
        let m = NormalMap::from_image(&img16, NormalY::Up, p).unwrap();
        assert!((m.texels[0] - Vec3::new(0.6, 0.0, 0.8)).length() < 1e-4);
        let rg = DynamicImage::ImageLumaA8(image::ImageBuffer::from_pixel(
            1,
            1,
            image::LumaA([128, 255]),
        ));
        let m = NormalMap::from_image(&rg, NormalY::Up, p).unwrap();
        assert!(m.texels[0].y > 0.99, "{}", m.texels[0]);
        let gray = DynamicImage::ImageLuma8(image::GrayImage::new(1, 1));
        let e = NormalMap::from_image(&gray, NormalY::Up, p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("n.png") && e.contains("1 channel"), "{e}");
    }

    #[test]
    fn the_green_convention_is_told_by_integrability() {
        use crate::{procedural, Border};
        for h in [procedural::dunes(64), procedural::noise(64)] {
            let gl = h.to_normal_map(3.0, Border::Wrap);
            assert_eq!(
                y_evidence(&gl).verdict(),
                Some(NormalY::Up),
                "{:?}",
                y_evidence(&gl)
            );
            // The same map saved as DirectX and read as OpenGL: green negated.
            let mut dx = gl.clone();
            for n in &mut dx.texels {
                n.y = -n.y;
            }
            assert_eq!(y_evidence(&dx).verdict(), Some(NormalY::Down));
        }
        // A map that is not square: its normals are texture-space slopes, integrable once y is
        // taken per texel (the residual of the right convention is then near 0, not a third of
        // the wrong one's, as it would be with the 2:1 aspect left out).
        let tau = std::f32::consts::TAU;
        let wide = crate::HeightMap::new(64, 32, |x, y| {
            let (u, v) = (x as f32 / 64.0, y as f32 / 32.0);
            0.5 + 0.2 * (tau * (u + v)).sin() + 0.2 * (tau * 2.0 * u).cos() * (tau * v).sin()
        })
        .to_normal_map(3.0, Border::Wrap);
        let e = y_evidence(&wide);
        assert!(e.residual_up < 0.02 * e.residual_down, "{e:?}");
        // A flat map and a ridge along one axis have no mixed slope: no verdict.
        let flat = NormalMap::constant(8, 8, Vec3::Z);
        assert_eq!(y_evidence(&flat).verdict(), None);
        let ridges = crate::HeightMap::new(32, 32, |x, _| ((x as f32) * 0.4).sin() * 0.5 + 0.5)
            .to_normal_map(2.0, Border::Wrap);
        assert_eq!(y_evidence(&ridges).verdict(), None);
    }

    #[test]
    fn inspect_counts_unnormalised_and_inward_texels() {
        // Half the texels encode (0, 0, 1), a quarter a short vector, a quarter point inward.
        let img = image::RgbImage::from_fn(4, 4, |x, _| match x {
            0 | 1 => image::Rgb([128, 128, 255]),
            2 => image::Rgb([128, 128, 160]),
            _ => image::Rgb([128, 128, 40]),
        });
        let s = inspect(&DynamicImage::ImageRgb8(img), Path::new("t.png")).unwrap();
        assert_eq!((s.width, s.height, s.channels, s.bits), (4, 4, 3, 8));
        assert!((s.inward - 0.25).abs() < 1e-9, "{s:?}");
        assert!((s.not_unit - 0.5).abs() < 1e-9, "{s:?}");
        // A height map is refused, as everywhere a normal map is expected.
        let gray = DynamicImage::ImageLuma8(image::GrayImage::new(2, 2));
        assert!(inspect(&gray, Path::new("h.png"))
            .unwrap_err()
            .to_string()
            .contains("height map"));
    }
}
