//! Headless rendering into a texture and readback to CPU memory.

use crate::error::{RenderError, Result};
use crate::gpu::Gpu;
use crate::renderer::Renderer;
use crate::scene::Scene;

/// The colour format of offscreen targets: sRGB, so the lit linear colour is encoded on store.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// Bytes per row padded to wgpu's 256-byte copy alignment (`COPY_BYTES_PER_ROW_ALIGNMENT`).
pub fn padded_bytes_per_row(width: u32, bytes_per_pixel: u32) -> u32 {
    let unpadded = width * bytes_per_pixel;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

/// An offscreen colour target of a fixed size with its renderer.
pub struct Offscreen {
    pub renderer: Renderer,
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub width: u32,
    pub height: u32,
}

impl Offscreen {
    pub fn new(gpu: &Gpu, width: u32, height: u32, samples: u32) -> Result<Offscreen> {
        let max = gpu.max_texture_size();
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::BadSize { width, height, max });
        }
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("relief offscreen"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        Ok(Offscreen {
            renderer: Renderer::new(gpu, OFFSCREEN_FORMAT, samples),
            texture,
            view,
            width,
            height,
        })
    }

    /// Renders `scene` and returns tightly packed RGBA8 (sRGB-encoded) rows, top row first.
    pub fn render(&mut self, gpu: &Gpu, scene: &Scene) -> Result<Vec<u8>> {
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("relief offscreen"),
            });
        self.renderer.render(&mut encoder, &self.view, scene);
        gpu.queue.submit([encoder.finish()]);
        read_texture(gpu, &self.texture)
    }
}

/// Copies a 4-byte-per-texel texture to the CPU, removing the row padding.
pub fn read_texture(gpu: &Gpu, texture: &wgpu::Texture) -> Result<Vec<u8>> {
    let (w, h) = (texture.width(), texture.height());
    let bpp = texture.format().block_copy_size(None).unwrap_or(4);
    let padded = padded_bytes_per_row(w, bpp);
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("relief readback"),
        size: padded as u64 * h as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("relief readback"),
        });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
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
    let mapped = slice
        .get_mapped_range()
        .map_err(|e| RenderError::Readback(format!("{e:?}")))?;
    let row = (w * bpp) as usize;
    let mut out = Vec::with_capacity(row * h as usize);
    for r in mapped.chunks(padded as usize).take(h as usize) {
        out.extend_from_slice(&r[..row]);
    }
    drop(mapped);
    buffer.unmap();
    Ok(out)
}
