//! GPU texture files: a map encoded for an engine, with its mip chain, in a KTX2 (Khronos KTX
//! 2.0) or DDS (DirectX, DX10 header) container, and read back.
//!
//! The mip chains follow relief's own rules ([`crate::mip`]): colour averaged in linear light,
//! normals averaged as vectors and renormalised, heights and data averaged. Blocks are encoded
//! by `block_compression` (its CPU port of Intel's ISPC Texture Compressor kernels, BC1/BC4/
//! BC5/BC7, pure Rust) and decoded, to measure the result and to read files back, by the
//! separate `bcdec_rs` decoder (a port of bcdec), so what is checked is not the encoder's own
//! view of its output.

mod bc;
pub mod dds;
pub mod ktx2;

use crate::error::{CoreError, Result};
use crate::normal_map::{encode_texel, NormalMap, NormalY};
use glam::{Vec3, Vec4};
use image::DynamicImage;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

/// How a map's texels are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Codec {
    /// BC7: RGBA, 16 bytes a 4×4 block (colour and data maps).
    Bc7,
    /// BC5: two channels, 16 bytes a block (normal maps' X and Y; Z is rebuilt).
    Bc5,
    /// BC4: one channel, 8 bytes a block (heights, masks).
    Bc4,
    /// BC1: RGB with 1-bit alpha, 8 bytes a block.
    Bc1,
    /// Uncompressed RGBA, 8 bits a channel.
    Rgba8,
    /// Uncompressed RG, 8 bits a channel (normal maps' X and Y).
    Rg8,
    /// Uncompressed one channel of 16 bits: heights at the exact tracer's precision.
    R16,
}

impl Codec {
    /// Every codec, in `--codec`'s order.
    pub const ALL: [Codec; 7] = [
        Codec::Bc7,
        Codec::Bc5,
        Codec::Bc4,
        Codec::Bc1,
        Codec::Rgba8,
        Codec::Rg8,
        Codec::R16,
    ];

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Codec::Bc7 => "bc7",
            Codec::Bc5 => "bc5",
            Codec::Bc4 => "bc4",
            Codec::Bc1 => "bc1",
            Codec::Rgba8 => "rgba8",
            Codec::Rg8 => "rg8",
            Codec::R16 => "r16",
        }
    }

    /// Whether it stores 4×4 blocks.
    pub fn is_block(self) -> bool {
        matches!(self, Codec::Bc7 | Codec::Bc5 | Codec::Bc4 | Codec::Bc1)
    }

    /// Bytes a 4×4 block (block codecs) or a texel (the others) takes.
    pub fn unit_bytes(self) -> usize {
        match self {
            Codec::Bc7 | Codec::Bc5 => 16,
            Codec::Bc4 | Codec::Bc1 => 8,
            Codec::Rgba8 => 4,
            Codec::Rg8 | Codec::R16 => 2,
        }
    }

    /// The channels it keeps: 4 (RGBA), 2 (RG) or 1.
    pub fn channels(self) -> usize {
        match self {
            Codec::Bc7 | Codec::Bc1 | Codec::Rgba8 => 4,
            Codec::Bc5 | Codec::Rg8 => 2,
            Codec::Bc4 | Codec::R16 => 1,
        }
    }

    /// Bytes of a `w`×`h` level.
    pub fn level_bytes(self, w: u32, h: u32) -> usize {
        if self.is_block() {
            w.div_ceil(4) as usize * h.div_ceil(4) as usize * self.unit_bytes()
        } else {
            w as usize * h as usize * self.unit_bytes()
        }
    }
}

impl fmt::Display for Codec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Codec {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Codec::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("codec `{s}` is not one of bc7, bc5, bc4, bc1, rgba8, rg8, r16"))
    }
}

/// What a map is, which decides its mip filter, its colour space and its default codec.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapKind {
    /// Base colour: sRGB, averaged in linear light.
    Albedo,
    /// A tangent-space normal map: averaged as vectors and renormalised.
    Normal,
    /// A height map: one channel, averaged.
    Height,
    /// Any other linear map (ORM, roughness, masks): each channel averaged.
    Data,
}

impl MapKind {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            MapKind::Albedo => "albedo",
            MapKind::Normal => "normal",
            MapKind::Height => "height",
            MapKind::Data => "data",
        }
    }

    /// The codec engines use for it: BC7 sRGB for colour, BC5 for normals (X, Y; Z rebuilt),
    /// BC4 for heights, BC7 linear for data.
    pub fn default_codec(self) -> Codec {
        match self {
            MapKind::Albedo | MapKind::Data => Codec::Bc7,
            MapKind::Normal => Codec::Bc5,
            MapKind::Height => Codec::Bc4,
        }
    }

    /// The kind a file's name says (`_albedo`, `_normal`, `_height`, ...: the roles
    /// `--material` guesses), data otherwise.
    pub fn guess(path: &Path) -> MapKind {
        use crate::material::{guess_map_role, MapRole};
        match guess_map_role(path) {
            Some(MapRole::Albedo | MapRole::Emissive) => MapKind::Albedo,
            Some(MapRole::Normal) => MapKind::Normal,
            Some(MapRole::Height) => MapKind::Height,
            _ => MapKind::Data,
        }
    }
}

impl FromStr for MapKind {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "albedo" | "color" | "colour" => Ok(MapKind::Albedo),
            "normal" => Ok(MapKind::Normal),
            "height" => Ok(MapKind::Height),
            "data" => Ok(MapKind::Data),
            _ => Err(format!(
                "map kind `{s}` is not one of albedo, normal, height, data"
            )),
        }
    }
}

/// A map encoded for the GPU: its codec and colour space, and each mip level's bytes (level 0
/// first, each `max(1, size >> k)` texels a side).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// How the texels are stored.
    pub codec: Codec,
    /// Whether the colour channels are sRGB-encoded (alpha stays linear).
    pub srgb: bool,
    /// Level 0's width in texels.
    pub width: u32,
    /// Level 0's height in texels.
    pub height: u32,
    /// Each level's bytes, level 0 first.
    pub levels: Vec<Vec<u8>>,
}

impl Texture {
    /// The size of level `k`.
    pub fn level_size(&self, k: usize) -> (u32, u32) {
        ((self.width >> k).max(1), (self.height >> k).max(1))
    }

    /// Checks every level's length against the codec and the size (what a file must hold).
    pub fn check(&self, what: &Path) -> Result<()> {
        let bad = |reason: String| CoreError::BadImage {
            path: what.to_owned(),
            reason,
        };
        if self.width == 0 || self.height == 0 || self.levels.is_empty() {
            return Err(bad("no texels".into()));
        }
        if self.levels.len() > crate::mip::level_count(self.width, self.height) as usize {
            return Err(bad(format!(
                "{} levels, more than a {}×{} chain has",
                self.levels.len(),
                self.width,
                self.height
            )));
        }
        for (k, level) in self.levels.iter().enumerate() {
            let (w, h) = self.level_size(k);
            let want = self.codec.level_bytes(w, h);
            if level.len() != want {
                return Err(bad(format!(
                    "level {k} holds {} bytes where {w}×{h} {} takes {want}",
                    level.len(),
                    self.codec
                )));
            }
        }
        Ok(())
    }

    /// Level 0 decoded to an image relief reads as a map: RGBA8 (BC7, BC1, RGBA8), the two
    /// channels of BC5 and RG8 as a normal map's X and Y with Z rebuilt (RGB8), one channel as
    /// 8- or 16-bit grey.
    pub fn to_image(&self) -> DynamicImage {
        let (w, h) = (self.width, self.height);
        let texels = self.decode_level(0);
        match (self.codec.channels(), self.codec) {
            (_, Codec::R16) => {
                let v: Vec<u16> = texels
                    .chunks_exact(2)
                    .map(|b| u16::from_le_bytes([b[0], b[1]]))
                    .collect();
                DynamicImage::ImageLuma16(image::ImageBuffer::from_raw(w, h, v).unwrap())
            }
            (4, _) => DynamicImage::ImageRgba8(image::ImageBuffer::from_raw(w, h, texels).unwrap()),
            (2, _) => {
                // Two channels are a normal map's X and Y (what BC5 and RG8 hold in engines):
                // Z rebuilt, as an RGB normal map.
                let rgb = texels
                    .chunks_exact(2)
                    .flat_map(|t| {
                        let (x, y) = (t[0] as f32 / 127.5 - 1.0, t[1] as f32 / 127.5 - 1.0);
                        let z = (1.0 - x * x - y * y).max(0.0).sqrt();
                        [t[0], t[1], ((z * 0.5 + 0.5) * 255.0).round() as u8]
                    })
                    .collect();
                DynamicImage::ImageRgb8(image::ImageBuffer::from_raw(w, h, rgb).unwrap())
            }
            _ => DynamicImage::ImageLuma8(image::ImageBuffer::from_raw(w, h, texels).unwrap()),
        }
    }

    /// Level `k`'s texels, tightly packed at the codec's channels (R16: two bytes a texel).
    pub fn decode_level(&self, k: usize) -> Vec<u8> {
        let (w, h) = self.level_size(k);
        if self.codec.is_block() {
            bc::decode(self.codec, &self.levels[k], w, h)
        } else {
            self.levels[k].clone()
        }
    }
}

/// How close level 0 came to its source.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// PSNR in dB over the channels kept, at the codec's bit depth (infinite where exact).
    pub psnr: f64,
    /// For normal maps, the mean angle between the decoded normals (Z rebuilt where the codec
    /// keeps two channels) and the source's, in degrees.
    pub mean_angle: Option<f64>,
}

/// How hard the BC7 encoder searches (the ISPC kernels' profiles): each step about doubles
/// the time for under 1 dB. Measured on a 1024² albedo, one core of the 2-core build VM
/// (release): ultra-fast 17 Mpx/s at 53.9 dB, very fast 0.88 Mpx/s at 55.7 dB, fast 0.59 at
/// 56.5, basic 0.27 at 57.8. The other codecs have one profile.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Bc7Quality {
    /// The quickest: for iterating.
    UltraFast,
    /// The default: near the best for a fraction of its time.
    #[default]
    VeryFast,
    /// Between.
    Fast,
    /// The most thorough profile kept (a 4096² map takes a minute on 2 cores).
    Basic,
    /// Basic with more refinement.
    Slow,
}

impl FromStr for Bc7Quality {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "ultrafast" => Ok(Bc7Quality::UltraFast),
            "veryfast" => Ok(Bc7Quality::VeryFast),
            "fast" => Ok(Bc7Quality::Fast),
            "basic" => Ok(Bc7Quality::Basic),
            "slow" => Ok(Bc7Quality::Slow),
            _ => Err(format!(
                "quality `{s}` is not one of ultrafast, veryfast, fast, basic, slow"
            )),
        }
    }
}

/// A map's texels as each kind filters them, one chain per level before encoding: RGBA8 bytes
/// (sRGB for albedo), unit normals, or linear channels.
enum Chain {
    Srgb(Vec<(Vec<u8>, u32, u32)>),
    Normals(Vec<(Vec<Vec3>, u32, u32)>),
    Linear(Vec<(Vec<Vec4>, u32, u32)>),
}

/// Encodes `img` as a map of `kind` with `codec`, with its whole mip chain unless `mips` is
/// false. Normal maps are read in the `y_in` convention and written in `y_out`. Returns the
/// texture and level 0's [`Quality`]. BC7 at [`Bc7Quality::default`]; see [`encode_at`].
pub fn encode(
    img: &DynamicImage,
    kind: MapKind,
    codec: Codec,
    mips: bool,
    y: (NormalY, NormalY),
    what: &Path,
) -> Result<(Texture, Quality)> {
    encode_at(img, kind, codec, mips, y, Bc7Quality::default(), what)
}

/// [`encode`] with the BC7 encoder's search at `bc7`.
pub fn encode_at(
    img: &DynamicImage,
    kind: MapKind,
    codec: Codec,
    mips: bool,
    (y_in, y_out): (NormalY, NormalY),
    bc7: Bc7Quality,
    what: &Path,
) -> Result<(Texture, Quality)> {
    let refuse = |reason: String| {
        Err(CoreError::invalid(
            what.display().to_string(),
            reason.as_str(),
        ))
    };
    match (kind, codec.channels()) {
        (MapKind::Albedo, c) if c < 4 => {
            return refuse(format!(
                "{codec} keeps {c} channel(s), and an albedo has colour: use bc7, bc1 or rgba8"
            ))
        }
        (MapKind::Normal, 1) => {
            return refuse(format!(
                "{codec} keeps one channel, and a normal map needs X and Y: use bc5 or rg8"
            ))
        }
        _ => {}
    }
    let (w, h) = (img.width(), img.height());
    let count = if mips {
        crate::mip::level_count(w, h) as usize
    } else {
        1
    };
    let chain = match kind {
        MapKind::Albedo => {
            let mut c = crate::mip::srgb_chain(img.to_rgba8().as_raw(), w, h);
            c.truncate(count);
            Chain::Srgb(c)
        }
        MapKind::Normal => {
            let map = NormalMap::from_image(img, y_in, what)?;
            let mut c: Vec<(Vec<Vec3>, u32, u32)> = crate::mip::normal_chain(&map.texels, w, h)
                .into_iter()
                .map(|(n, _, w, h)| (n, w, h))
                .collect();
            c.truncate(count);
            Chain::Normals(c)
        }
        MapKind::Height | MapKind::Data => {
            let level0: Vec<Vec4> = if kind == MapKind::Height {
                crate::HeightMap::from_image(img, what)?
                    .data
                    .iter()
                    .map(|&v| Vec4::new(v, v, v, 1.0))
                    .collect()
            } else {
                img.to_rgba32f()
                    .pixels()
                    .map(|p| Vec4::from_array(p.0))
                    .collect()
            };
            let mut c = vec![(level0, w, h)];
            while c.len() < count {
                let (prev, pw, ph) = c.last().unwrap();
                let next =
                    crate::mip::downsample(prev, *pw, *ph, Vec4::ZERO, |a, b| a + b, |a, n| a / n);
                c.push(next);
            }
            Chain::Linear(c)
        }
    };
    // Each level as the codec's channels, in bytes (R16: little-endian u16).
    let q8 = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    let channel_bytes = |k: usize| -> Vec<u8> {
        let n = codec.channels();
        match &chain {
            Chain::Srgb(c) => c[k].0.clone(),
            Chain::Normals(c) => c[k]
                .0
                .iter()
                .flat_map(|&v| {
                    let [x, y, z] = encode_texel(v, y_out);
                    [q8(x), q8(y), q8(z), 255].into_iter().take(n)
                })
                .collect(),
            Chain::Linear(c) if codec == Codec::R16 => c[k]
                .0
                .iter()
                .flat_map(|v| ((v.x.clamp(0.0, 1.0) * 65535.0).round() as u16).to_le_bytes())
                .collect(),
            Chain::Linear(c) => c[k]
                .0
                .iter()
                .flat_map(|v| v.to_array().map(q8).into_iter().take(n))
                .collect(),
        }
    };
    let mut levels = Vec::with_capacity(count);
    let mut level0_source = Vec::new();
    for k in 0..count {
        let (lw, lh) = ((w >> k).max(1), (h >> k).max(1));
        let texels = channel_bytes(k);
        levels.push(if codec.is_block() {
            bc::encode(codec, &texels, lw, lh, bc7)
        } else {
            texels.clone()
        });
        if k == 0 {
            level0_source = texels;
        }
    }
    let texture = Texture {
        codec,
        srgb: kind == MapKind::Albedo,
        width: w,
        height: h,
        levels,
    };
    let decoded = texture.decode_level(0);
    let psnr = if codec == Codec::R16 {
        psnr16(&level0_source, &decoded)
    } else {
        psnr8(
            &level0_source,
            &decoded,
            codec.channels(),
            kind == MapKind::Albedo || kind == MapKind::Data,
        )
    };
    let mean_angle = match &chain {
        Chain::Normals(c) => Some(mean_angle(&c[0].0, &decoded, codec.channels(), y_out)),
        _ => None,
    };
    Ok((texture, Quality { psnr, mean_angle }))
}

/// PSNR of 8-bit channels over `channels` a texel (alpha counted only for colour and data,
/// whose alpha is theirs; a normal map's fourth byte is padding).
fn psnr8(a: &[u8], b: &[u8], channels: usize, alpha: bool) -> f64 {
    let used = if channels == 4 && !alpha { 3 } else { channels };
    let (mut sum, mut n) = (0.0f64, 0usize);
    for (ta, tb) in a.chunks_exact(channels).zip(b.chunks_exact(channels)) {
        for c in 0..used {
            let d = ta[c] as f64 - tb[c] as f64;
            sum += d * d;
            n += 1;
        }
    }
    psnr_of(sum / n.max(1) as f64, 255.0)
}

fn psnr16(a: &[u8], b: &[u8]) -> f64 {
    let v = |s: &[u8]| -> Vec<f64> {
        s.chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]) as f64)
            .collect()
    };
    let (a, b) = (v(a), v(b));
    let mse = a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len().max(1) as f64;
    psnr_of(mse, 65535.0)
}

fn psnr_of(mse: f64, peak: f64) -> f64 {
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (peak * peak / mse).log10()
    }
}

/// Mean angle in degrees between `source` normals and the `decoded` bytes (X, Y, and Z unless
/// two channels, when it is rebuilt), read in the `y` convention.
fn mean_angle(source: &[Vec3], decoded: &[u8], channels: usize, y: NormalY) -> f64 {
    let mut sum = 0.0f64;
    for (n, t) in source.iter().zip(decoded.chunks_exact(channels)) {
        let c = [t[0], t[1], if channels >= 3 { t[2] } else { 255 }].map(|v| v as f32 / 255.0);
        let d = crate::normal_map::decode_texel(c, channels.min(3), y);
        sum += (n.dot(d).clamp(-1.0, 1.0) as f64).acos().to_degrees();
    }
    sum / source.len().max(1) as f64
}

/// Whether `bytes` begin as a KTX2 or a DDS file.
pub fn sniff(bytes: &[u8]) -> Option<Container> {
    if bytes.starts_with(&ktx2::IDENTIFIER) {
        Some(Container::Ktx2)
    } else if bytes.starts_with(b"DDS ") {
        Some(Container::Dds)
    } else {
        None
    }
}

/// A texture file's container.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Container {
    /// Khronos KTX 2.0.
    Ktx2,
    /// DirectDraw Surface with the DX10 header.
    Dds,
}

impl Container {
    /// Its file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Container::Ktx2 => "ktx2",
            Container::Dds => "dds",
        }
    }

    /// The container a file name's extension names.
    pub fn of_path(path: &Path) -> Option<Container> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "ktx2" => Some(Container::Ktx2),
            "dds" => Some(Container::Dds),
            _ => None,
        }
    }
}

impl FromStr for Container {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "ktx2" => Ok(Container::Ktx2),
            "dds" => Ok(Container::Dds),
            _ => Err(format!("format `{s}` is not ktx2 or dds")),
        }
    }
}

/// Reads a KTX2 or DDS file written by relief or by another tool in one of the formats of
/// [`Codec`] (a 2D texture, one layer and face). Its size is checked against the memory budget
/// before its levels are decoded; a level of the wrong length is an error naming the file.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Texture> {
    let texture = match sniff(bytes) {
        Some(Container::Ktx2) => ktx2::read(path, bytes)?,
        Some(Container::Dds) => dds::read(path, bytes)?,
        None => {
            return Err(CoreError::BadImage {
                path: path.to_owned(),
                reason: "not a KTX2 or DDS file".into(),
            })
        }
    };
    texture.check(path)?;
    Ok(texture)
}

/// Writes `texture` in `container`'s layout; KTX2 levels are Zstandard-supercompressed at
/// `zstd`'s level where given.
pub fn write(texture: &Texture, container: Container, zstd: Option<i32>) -> Result<Vec<u8>> {
    match container {
        Container::Ktx2 => ktx2::write(texture, zstd),
        Container::Dds => dds::write(texture),
    }
}

#[cfg(test)]
mod tests;
