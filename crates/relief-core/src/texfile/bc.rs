//! BC1/BC4/BC5/BC7 blocks: encoded by `block_compression`'s CPU path (a Rust port of Intel's
//! ISPC Texture Compressor kernels), decoded by `bcdec_rs`. A level whose sides are not
//! multiples of 4 (and the 2×2 and 1×1 ends of a chain) is padded by repeating its last row and
//! column, as the block formats require whole blocks (the padding is never sampled: the GPU
//! clamps to the level's size).

use super::{Bc7Quality, Codec};
use block_compression::{BC7Settings, CompressionVariant};

/// Encodes `texels` (`codec.channels()` bytes each, tightly packed) of a `w`×`h` level.
pub(super) fn encode(codec: Codec, texels: &[u8], w: u32, h: u32, bc7: Bc7Quality) -> Vec<u8> {
    let c = codec.channels();
    let (pw, ph) = (w.div_ceil(4) * 4, h.div_ceil(4) * 4);
    // RGBA8 with the edges repeated: the encoder reads R for BC4 and R, G for BC5.
    let mut rgba = Vec::with_capacity((pw * ph) as usize * 4);
    for y in 0..ph {
        let sy = y.min(h - 1);
        for x in 0..pw {
            let i = (sy * w + x.min(w - 1)) as usize * c;
            let t = &texels[i..i + c];
            rgba.extend_from_slice(&match c {
                4 => [t[0], t[1], t[2], t[3]],
                2 => [t[0], t[1], 0, 255],
                _ => [t[0], 0, 0, 255],
            });
        }
    }
    let variant = match codec {
        Codec::Bc7 => {
            // The opaque profiles where every alpha is 255: they skip the alpha modes' search.
            let opaque = texels.chunks_exact(4).all(|t| t[3] == 255);
            CompressionVariant::BC7(match (bc7, opaque) {
                (Bc7Quality::UltraFast, true) => BC7Settings::opaque_ultra_fast(),
                (Bc7Quality::UltraFast, false) => BC7Settings::alpha_ultrafast(),
                (Bc7Quality::VeryFast, true) => BC7Settings::opaque_very_fast(),
                (Bc7Quality::VeryFast, false) => BC7Settings::alpha_very_fast(),
                (Bc7Quality::Fast, true) => BC7Settings::opaque_fast(),
                (Bc7Quality::Fast, false) => BC7Settings::alpha_fast(),
                (Bc7Quality::Basic, true) => BC7Settings::opaque_basic(),
                (Bc7Quality::Basic, false) => BC7Settings::alpha_basic(),
                (Bc7Quality::Slow, true) => BC7Settings::opaque_slow(),
                (Bc7Quality::Slow, false) => BC7Settings::alpha_slow(),
            })
        }
        Codec::Bc1 => CompressionVariant::BC1,
        Codec::Bc5 => CompressionVariant::BC5,
        Codec::Bc4 => CompressionVariant::BC4,
        _ => unreachable!("{codec} is not a block codec"),
    };
    // Bands of block rows encoded on every core: blocks are stored row by row, so the bands'
    // blocks follow each other.
    let mut blocks = vec![0u8; variant.blocks_byte_size(pw, ph)];
    let rows = (ph / 4) as usize;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let band = rows.div_ceil(threads).max(1);
    let row_bytes = variant.blocks_byte_size(pw, 4);
    std::thread::scope(|scope| {
        for (i, out) in blocks.chunks_mut(band * row_bytes).enumerate() {
            let n = out.len() / row_bytes;
            let src = &rgba[i * band * 4 * pw as usize * 4..][..n * 4 * pw as usize * 4];
            scope.spawn(move || {
                block_compression::encode::compress_rgba8(
                    variant,
                    src,
                    out,
                    pw,
                    n as u32 * 4,
                    pw * 4,
                )
            });
        }
    });
    blocks
}

/// Decodes a `w`×`h` level's blocks to `codec.channels()` bytes a texel, tightly packed.
pub(super) fn decode(codec: Codec, blocks: &[u8], w: u32, h: u32) -> Vec<u8> {
    let c = codec.channels();
    let (bw, bh) = (w.div_ceil(4) as usize, h.div_ceil(4) as usize);
    let pitch = bw * 4 * c;
    let mut padded = vec![0u8; pitch * bh * 4];
    let unit = codec.unit_bytes();
    for by in 0..bh {
        for bx in 0..bw {
            let block = &blocks[(by * bw + bx) * unit..][..unit];
            let out = &mut padded[by * 4 * pitch + bx * 4 * c..];
            match codec {
                Codec::Bc7 => bcdec_rs::bc7(block, out, pitch),
                Codec::Bc1 => bcdec_rs::bc1(block, out, pitch),
                Codec::Bc5 => bcdec_rs::bc5(block, out, pitch, false),
                Codec::Bc4 => bcdec_rs::bc4(block, out, pitch, false),
                _ => unreachable!("{codec} is not a block codec"),
            }
        }
    }
    let mut out = Vec::with_capacity(w as usize * h as usize * c);
    for y in 0..h as usize {
        out.extend_from_slice(&padded[y * pitch..][..w as usize * c]);
    }
    out
}
