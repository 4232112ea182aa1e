//! KTX 2.0 (Khronos, "KTX File Format Specification" 2.0): written here field by field, read
//! through the `ktx2` crate's parser.
//!
//! Layout written: the 12-byte identifier, the header (§3.1–3.7: `vkFormat`, `typeSize`, the
//! size, `faceCount` 1, `levelCount`, `supercompressionScheme` 0 or 2 = Zstandard), the index
//! (§3.8), the level index (§3.9, level 0 first), the Data Format Descriptor (§3.10, one Basic
//! block per the Khronos Data Format Specification 1.3 §5), key/value data with `KTXwriter`
//! (§3.11), and the levels, smallest first (§3.12), each aligned to `lcm(texel block size, 4)`
//! unless supercompressed.

use super::{Codec, Texture};
use crate::error::{CoreError, Result};
use std::path::Path;

/// The file identifier, `«KTX 20»\r\n\x1A\n` (§3.1).
pub const IDENTIFIER: [u8; 12] = [
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];

/// `supercompressionScheme` 2 (§3.7).
pub const ZSTANDARD: u32 = 2;

/// The `VkFormat` of a codec (Vulkan 1.3 §"Formats").
pub fn vk_format(codec: Codec, srgb: bool) -> u32 {
    match (codec, srgb) {
        (Codec::Rgba8, false) => 37,
        (Codec::Rgba8, true) => 43,
        (Codec::Rg8, _) => 16,
        (Codec::R16, _) => 70,
        (Codec::Bc1, false) => 131,
        (Codec::Bc1, true) => 132,
        (Codec::Bc4, _) => 139,
        (Codec::Bc5, _) => 141,
        (Codec::Bc7, false) => 145,
        (Codec::Bc7, true) => 146,
    }
}

/// The codec and colour space of a `VkFormat`, where relief reads it.
pub fn codec_of(vk: u32) -> Option<(Codec, bool)> {
    // The linear reading first: formats without an sRGB twin map both ways to one VkFormat.
    Codec::ALL
        .into_iter()
        .flat_map(|c| [(c, false), (c, true)])
        .find(|&(c, s)| vk_format(c, s) == vk)
}

/// `typeSize` (§3.3): 2 for the 16-bit format, else 1.
fn type_size(codec: Codec) -> u32 {
    if codec == Codec::R16 {
        2
    } else {
        1
    }
}

/// The Data Format Descriptor (§3.10): `dfdTotalSize`, then one Basic descriptor block (KDFS
/// 1.3 §5): colour model, BT.709 primaries, linear or sRGB transfer, 4×4 texel blocks for the
/// BC formats, the bytes of a block or texel, and a sample per channel.
pub fn data_format_descriptor(codec: Codec, srgb: bool) -> Vec<u8> {
    // KDFS §5.6 colour models: RGBSDA 1, BC1A 128, BC4 131, BC5 132, BC7 134.
    let model: u8 = match codec {
        Codec::Rgba8 | Codec::Rg8 | Codec::R16 => 1,
        Codec::Bc1 => 128,
        Codec::Bc4 => 131,
        Codec::Bc5 => 132,
        Codec::Bc7 => 134,
    };
    // (bitOffset, bitLength − 1, channel id | qualifiers, sampleUpper).
    const LINEAR: u8 = 0x10;
    let samples: Vec<(u16, u8, u8, u32)> = match codec {
        Codec::Rgba8 => vec![
            (0, 7, 0, 255),
            (8, 7, 1, 255),
            (16, 7, 2, 255),
            // Alpha is linear in an sRGB format (KDFS §5.11: the sample's LINEAR qualifier).
            (24, 7, 15 | if srgb { LINEAR } else { 0 }, 255),
        ],
        Codec::Rg8 => vec![(0, 7, 0, 255), (8, 7, 1, 255)],
        Codec::R16 => vec![(0, 15, 0, 65535)],
        Codec::Bc1 | Codec::Bc4 => vec![(0, 63, 0, u32::MAX)],
        Codec::Bc5 => vec![(0, 63, 0, u32::MAX), (64, 63, 1, u32::MAX)],
        Codec::Bc7 => vec![(0, 127, 0, u32::MAX)],
    };
    let block_size = 24 + 16 * samples.len() as u32;
    let mut d = Vec::new();
    d.extend((4 + block_size).to_le_bytes());
    d.extend(0u32.to_le_bytes()); // vendorId 0 (Khronos), descriptorType 0 (basic)
    d.extend((2u32 | block_size << 16).to_le_bytes()); // versionNumber 2 (KDFS 1.3)
    d.extend([model, 1, if srgb { 2 } else { 1 }, 0]); // BT.709, sRGB or linear, straight alpha
    let dim = if codec.is_block() { 3 } else { 0 };
    d.extend([dim, dim, 0, 0]);
    d.extend([codec.unit_bytes() as u8, 0, 0, 0, 0, 0, 0, 0]);
    for (offset, length, channel, upper) in samples {
        d.extend(offset.to_le_bytes());
        d.extend([length, channel]);
        d.extend([0u8; 4]); // sample position
        d.extend(0u32.to_le_bytes()); // sampleLower
        d.extend(upper.to_le_bytes());
    }
    d
}

fn pad4(v: &mut Vec<u8>) {
    while !v.len().is_multiple_of(4) {
        v.push(0);
    }
}

/// The file's bytes, levels Zstandard-compressed at `zstd`'s level (1..=22) where given.
pub fn write(t: &Texture, zstd: Option<i32>) -> Result<Vec<u8>> {
    let n = t.levels.len();
    let dfd = data_format_descriptor(t.codec, t.srgb);
    let mut kvd = Vec::new();
    let entry = format!("KTXwriter\0relief {}\0", env!("CARGO_PKG_VERSION"));
    kvd.extend((entry.len() as u32).to_le_bytes());
    kvd.extend(entry.as_bytes());
    pad4(&mut kvd);
    let levels: Vec<Vec<u8>> = match zstd {
        Some(level) => t
            .levels
            .iter()
            .map(|l| zstd::bulk::compress(l, level))
            .collect::<std::io::Result<_>>()
            .map_err(|e| CoreError::invalid("zstd", e.to_string()))?,
        None => t.levels.clone(),
    };
    let dfd_offset = 12 + 36 + 32 + 24 * n;
    let kvd_offset = dfd_offset + dfd.len();
    let mut data_start = kvd_offset + kvd.len();
    // §3.12: levels are aligned to lcm(texel block size, 4), 1 when supercompressed.
    let align = if zstd.is_some() {
        1
    } else {
        lcm(t.codec.unit_bytes(), 4)
    };
    let mut body = Vec::new();
    let mut index = vec![(0u64, 0u64, 0u64); n];
    data_start = data_start.div_ceil(align) * align;
    for k in (0..n).rev() {
        while !(data_start + body.len()).is_multiple_of(align) {
            body.push(0);
        }
        index[k] = (
            (data_start + body.len()) as u64,
            levels[k].len() as u64,
            t.levels[k].len() as u64,
        );
        body.extend(&levels[k]);
    }
    let mut out = Vec::with_capacity(data_start + body.len());
    out.extend(IDENTIFIER);
    for v in [
        vk_format(t.codec, t.srgb),
        type_size(t.codec),
        t.width,
        t.height,
        0, // pixelDepth: a 2D texture
        0, // layerCount: not an array
        1, // faceCount
        n as u32,
        if zstd.is_some() { ZSTANDARD } else { 0 },
    ] {
        out.extend(v.to_le_bytes());
    }
    for v in [
        dfd_offset as u32,
        dfd.len() as u32,
        kvd_offset as u32,
        kvd.len() as u32,
    ] {
        out.extend(v.to_le_bytes());
    }
    out.extend(0u64.to_le_bytes()); // sgdByteOffset: no supercompression global data
    out.extend(0u64.to_le_bytes());
    for (offset, length, uncompressed) in &index {
        out.extend(offset.to_le_bytes());
        out.extend(length.to_le_bytes());
        out.extend(uncompressed.to_le_bytes());
    }
    out.extend(&dfd);
    out.extend(&kvd);
    out.resize(data_start, 0);
    out.extend(body);
    Ok(out)
}

fn lcm(a: usize, b: usize) -> usize {
    let gcd = |mut a: usize, mut b: usize| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    a / gcd(a, b) * b
}

/// Reads a 2D KTX2 file of one of [`Codec`]'s formats.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Texture> {
    let bad = |reason: String| CoreError::BadImage {
        path: path.to_owned(),
        reason,
    };
    // The parser panics on some malformed descriptors (a texel block dimension of 255
    // overflows its `dim + 1`): contained, as the glTF reader is.
    let reader = crate::guard::contain(|| ::ktx2::Reader::new(bytes))
        .map_err(|panic| {
            bad(format!(
                "not a valid KTX2 file (its reader failed: {panic})"
            ))
        })?
        .map_err(|e| bad(format!("not a valid KTX2 file ({e:?})")))?;
    let h = reader.header();
    let vk = h.format.map_or(0, |f| f.value());
    let (codec, srgb) = codec_of(vk).ok_or_else(|| {
        bad(format!(
            "its format (VkFormat {vk}) is not one relief reads (BC1, BC4, BC5, BC7, RGBA8, RG8, R16)"
        ))
    })?;
    if h.pixel_depth > 1 || h.layer_count > 1 || h.face_count != 1 || h.pixel_height == 0 {
        return Err(bad(format!(
            "not a plain 2D texture (depth {}, layers {}, faces {}, height {})",
            h.pixel_depth, h.layer_count, h.face_count, h.pixel_height
        )));
    }
    let (w, hh) = (h.pixel_width, h.pixel_height);
    let most = crate::mip::level_count(w, hh);
    if h.level_count > most {
        return Err(bad(format!(
            "{} levels, more than a {w}×{hh} chain has ({most})",
            h.level_count
        )));
    }
    let expected: u64 = (0..h.level_count.max(1))
        .map(|k| codec.level_bytes((w >> k).max(1), (hh >> k).max(1)) as u64)
        .sum();
    crate::image_io::check_image_budget(path, w, hh, expected)?;
    let zstd = match h.supercompression_scheme {
        None => false,
        Some(s) if s.value() == ZSTANDARD => true,
        Some(s) => {
            return Err(bad(format!(
                "supercompression scheme {} is not one relief reads (none or Zstandard)",
                s.value()
            )))
        }
    };
    let mut levels = Vec::new();
    for (k, level) in reader.levels().enumerate() {
        let (lw, lh) = ((w >> k).max(1), (hh >> k).max(1));
        let want = codec.level_bytes(lw, lh);
        let data = if zstd {
            // Bounded by the level's own size: a corrupt frame cannot claim more.
            zstd::bulk::decompress(level.data, want).map_err(|e| {
                bad(format!(
                    "level {k}: its Zstandard data does not decode ({e})"
                ))
            })?
        } else {
            level.data.to_vec()
        };
        levels.push(data);
    }
    Ok(Texture {
        codec,
        srgb,
        width: w,
        height: hh,
        levels,
    })
}
