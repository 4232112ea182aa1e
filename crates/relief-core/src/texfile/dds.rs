//! DDS with the DX10 header (`DDS_HEADER_DXT10`, Microsoft's "DDS programming guide"), written
//! and read through the `ddsfile` crate; levels are stored level 0 first, tightly packed.

use super::{Codec, Texture};
use crate::error::{CoreError, Result};
use ddsfile::DxgiFormat as F;
use std::path::Path;

/// The `DXGI_FORMAT` of a codec.
pub fn dxgi_format(codec: Codec, srgb: bool) -> F {
    match (codec, srgb) {
        (Codec::Rgba8, false) => F::R8G8B8A8_UNorm,
        (Codec::Rgba8, true) => F::R8G8B8A8_UNorm_sRGB,
        (Codec::Rg8, _) => F::R8G8_UNorm,
        (Codec::R16, _) => F::R16_UNorm,
        (Codec::Bc1, false) => F::BC1_UNorm,
        (Codec::Bc1, true) => F::BC1_UNorm_sRGB,
        (Codec::Bc4, _) => F::BC4_UNorm,
        (Codec::Bc5, _) => F::BC5_UNorm,
        (Codec::Bc7, false) => F::BC7_UNorm,
        (Codec::Bc7, true) => F::BC7_UNorm_sRGB,
    }
}

/// The file's bytes.
pub fn write(t: &Texture) -> Result<Vec<u8>> {
    let fail = |e: ddsfile::Error| CoreError::invalid("DDS", e.to_string());
    let mut dds = ddsfile::Dds::new_dxgi(ddsfile::NewDxgiParams {
        height: t.height,
        width: t.width,
        depth: None,
        format: dxgi_format(t.codec, t.srgb),
        mipmap_levels: Some(t.levels.len() as u32),
        array_layers: None,
        caps2: None,
        is_cubemap: false,
        resource_dimension: ddsfile::D3D10ResourceDimension::Texture2D,
        alpha_mode: ddsfile::AlphaMode::Unknown,
    })
    .map_err(fail)?;
    let data: Vec<u8> = t.levels.concat();
    if data.len() != dds.data.len() {
        return Err(CoreError::invalid(
            "DDS",
            format!(
                "{} bytes of levels where the DDS layout of {}×{} {} takes {}",
                data.len(),
                t.width,
                t.height,
                t.codec,
                dds.data.len()
            ),
        ));
    }
    dds.data = data;
    let mut out = Vec::new();
    dds.write(&mut out).map_err(fail)?;
    Ok(out)
}

/// Reads a 2D DDS file of one of [`Codec`]'s formats (a DX10 header, or the legacy header's
/// DXT1 and ATI1/ATI2 four-character codes).
pub fn read(path: &Path, bytes: &[u8]) -> Result<Texture> {
    let bad = |reason: String| CoreError::BadImage {
        path: path.to_owned(),
        reason,
    };
    let dds = ddsfile::Dds::read(bytes).map_err(|e| bad(format!("not a valid DDS file ({e})")))?;
    let format = dds.get_dxgi_format().or_else(|| {
        dds.get_d3d_format().and_then(|f| match f {
            ddsfile::D3DFormat::DXT1 => Some(F::BC1_UNorm),
            _ => None,
        })
    });
    let (codec, srgb) = format
        .and_then(|f| {
            Codec::ALL
                .into_iter()
                .flat_map(|c| [(c, false), (c, true)])
                .find(|&(c, s)| dxgi_format(c, s) == f)
        })
        .ok_or_else(|| {
            bad(format!(
                "its format ({format:?}) is not one relief reads (BC1, BC4, BC5, BC7, RGBA8, RG8, R16)"
            ))
        })?;
    let (w, h) = (dds.get_width(), dds.get_height());
    if dds.get_depth() > 1 || w == 0 || h == 0 {
        return Err(bad(format!(
            "not a plain 2D texture ({w}×{h}×{})",
            dds.get_depth()
        )));
    }
    let n = dds.get_num_mipmap_levels().max(1) as usize;
    if n > crate::mip::level_count(w, h) as usize {
        return Err(bad(format!("{n} levels, more than a {w}×{h} chain has")));
    }
    crate::image_io::check_image_budget(path, w, h, bytes.len() as u64)?;
    let mut levels = Vec::with_capacity(n);
    let mut at = 0;
    for k in 0..n {
        let len = codec.level_bytes((w >> k).max(1), (h >> k).max(1));
        let Some(level) = dds.data.get(at..at + len) else {
            return Err(bad(format!(
                "level {k} is cut short ({} bytes of data for {n} levels)",
                dds.data.len()
            )));
        };
        levels.push(level.to_vec());
        at += len;
    }
    Ok(Texture {
        codec,
        srgb,
        width: w,
        height: h,
        levels,
    })
}
