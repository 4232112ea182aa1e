//! Reading textures back to CPU memory: rows padded to wgpu's 256-byte copy alignment on the
//! GPU side, tightly packed on ours.

use crate::error::{RenderError, Result};
use crate::gpu::Gpu;

/// Bytes per row padded to wgpu's 256-byte copy alignment (`COPY_BYTES_PER_ROW_ALIGNMENT`).
pub fn padded_bytes_per_row(width: u32, bytes_per_pixel: u32) -> u32 {
    let unpadded = width * bytes_per_pixel;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

/// Maps a buffer slice for reading and waits for it (after the work writing it was submitted).
pub(crate) fn map_blocking<'a>(
    gpu: &Gpu,
    slice: wgpu::BufferSlice<'a>,
) -> Result<wgpu::BufferView> {
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    slice
        .get_mapped_range()
        .map_err(|e| RenderError::Readback(format!("{e:?}")))
}

/// Copies level 0 of a texture to the CPU, removing the row padding.
pub fn read_texture(gpu: &Gpu, texture: &wgpu::Texture) -> Result<Vec<u8>> {
    read_texture_level(gpu, texture, 0)
}

/// Copies one mip level of a texture to the CPU, tightly packed, top row first.
pub fn read_texture_level(gpu: &Gpu, texture: &wgpu::Texture, level: u32) -> Result<Vec<u8>> {
    let (w, h) = (
        (texture.width() >> level).max(1),
        (texture.height() >> level).max(1),
    );
    let bpp = texture.format().block_copy_size(None).unwrap_or(4);
    let padded = padded_bytes_per_row(w, bpp);
    let bytes = padded as u64 * h as u64;
    let buffer = gpu
        .catch_out_of_memory(|| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("relief readback"),
                size: bytes,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            })
        })
        .map_err(|detail| RenderError::TargetOutOfMemory {
            what: "readback buffer".to_string(),
            width: w,
            height: h,
            samples: 1,
            mib: bytes as f64 / (1024.0 * 1024.0),
            detail,
        })?;
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("relief readback"),
        });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: level,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    let mapped = map_blocking(gpu, slice)?;
    let row = (w * bpp) as usize;
    let mut out = Vec::with_capacity(row * h as usize);
    for r in mapped.chunks(padded as usize).take(h as usize) {
        out.extend_from_slice(&r[..row]);
    }
    drop(mapped);
    buffer.unmap();
    Ok(out)
}
