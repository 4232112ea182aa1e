//! Headless rendering into a texture and readback to CPU memory.

use crate::error::{RenderError, Result};
use crate::gpu::Gpu;
use crate::readback::map_blocking;
pub use crate::readback::{padded_bytes_per_row, read_texture, read_texture_level};
use crate::renderer::Renderer;
use crate::scene::Scene;

/// The colour format of offscreen targets: sRGB, so the lit linear colour is encoded on store.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// The linear target of [`Offscreen::linear`] (HDR output: radiance unclamped, as EXR keeps
/// it). Half floats, since WebGPU guarantees multisampling and resolve for them and not for
/// RGBA32F.
pub const LINEAR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// An offscreen colour target of a fixed size with its renderer.
pub struct Offscreen {
    /// The renderer, made for the target's format and samples.
    pub renderer: Renderer,
    /// The target texture (readable).
    pub texture: wgpu::Texture,
    /// Its view.
    pub view: wgpu::TextureView,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Offscreen {
    /// An sRGB target ([`OFFSCREEN_FORMAT`]) of `width`×`height` with `samples` per pixel (1 or 4).
    pub fn new(gpu: &Gpu, width: u32, height: u32, samples: u32) -> Result<Offscreen> {
        Offscreen::with_format(gpu, width, height, samples, OFFSCREEN_FORMAT)
    }

    /// A target of linear half floats ([`LINEAR_FORMAT`]): [`Offscreen::render_linear`] reads
    /// back the radiance itself, above 1 where it is, for HDR output.
    pub fn linear(gpu: &Gpu, width: u32, height: u32, samples: u32) -> Result<Offscreen> {
        Offscreen::with_format(gpu, width, height, samples, LINEAR_FORMAT)
    }

    fn with_format(
        gpu: &Gpu,
        width: u32,
        height: u32,
        samples: u32,
        format: wgpu::TextureFormat,
    ) -> Result<Offscreen> {
        let max = gpu.max_texture_size();
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::BadSize { width, height, max });
        }
        let (texture, renderer) = gpu.guarded("making the render target", || {
            prepared_target(gpu, "render target", (width, height), format, samples)
        })?;
        let view = texture.create_view(&Default::default());
        Ok(Offscreen {
            renderer,
            texture,
            view,
            width,
            height,
        })
    }

    /// Renders `scene` and returns tightly packed RGBA8 (sRGB-encoded) rows, top row first.
    pub fn render(&mut self, gpu: &Gpu, scene: &Scene) -> Result<Vec<u8>> {
        self.render_layers(gpu, &[*scene])
    }

    /// Renders `scene` into a [`Offscreen::linear`] target and returns its linear RGBA as f32,
    /// four per pixel, top row first.
    pub fn render_linear(&mut self, gpu: &Gpu, scene: &Scene) -> Result<Vec<f32>> {
        assert_eq!(self.texture.format(), LINEAR_FORMAT, "not a linear target");
        let bytes = self.render_layers(gpu, &[*scene])?;
        Ok(bytes
            .chunks_exact(2)
            .map(|h| relief_core::half::f16_to_f32(u16::from_le_bytes([h[0], h[1]])))
            .collect())
    }

    /// Renders several scenes in order into the same target (later ones usually with a
    /// `scissor`, as the viewer's A/B split does), then reads the result back.
    pub fn render_layers(&mut self, gpu: &Gpu, scenes: &[Scene]) -> Result<Vec<u8>> {
        gpu.guarded("rendering a frame", || self.draw_and_read(gpu, scenes))
    }

    fn draw_and_read(&mut self, gpu: &Gpu, scenes: &[Scene]) -> Result<Vec<u8>> {
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("relief offscreen"),
            });
        for scene in scenes {
            self.renderer.render(&mut encoder, &self.view, scene);
        }
        gpu.queue.submit([encoder.finish()]);
        read_texture(gpu, &self.texture)
    }
}

/// A readable target of `format` and a renderer with its attachments made for it, allocated
/// under an out-of-memory scope: a size the device cannot hold (lavapipe fails at 16384² with
/// 4× MSAA) is an error naming `what`, its size and the memory it needed, not wgpu's panic.
pub(crate) fn prepared_target(
    gpu: &Gpu,
    what: &str,
    size: (u32, u32),
    format: wgpu::TextureFormat,
    samples: u32,
) -> Result<(wgpu::Texture, Renderer)> {
    let mut renderer = Renderer::new(gpu, format, samples);
    let texture = gpu
        .catch_out_of_memory(|| {
            renderer.prepare(size);
            readable_target(gpu, size.0, size.1, format)
        })
        .map_err(|detail| {
            let bpp = format.block_copy_size(None).unwrap_or(4);
            // The target, its attachments and the readback buffer read_texture makes.
            let bytes = size.0 as u64 * size.1 as u64 * bpp as u64
                + renderer.attachment_bytes(size)
                + padded_bytes_per_row(size.0, bpp) as u64 * size.1 as u64;
            RenderError::TargetOutOfMemory {
                what: what.to_string(),
                width: size.0,
                height: size.1,
                samples,
                mib: bytes as f64 / (1024.0 * 1024.0),
                detail,
            }
        })?;
    Ok((texture, renderer))
}

/// A render target of `format` that can be read back.
pub fn readable_target(
    gpu: &Gpu,
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    target_texture(
        &gpu.device,
        "relief target",
        (width, height),
        format,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    )
}

/// A single-sampled 2D texture of one level: what the renderer draws into (a target) and the
/// viewer keeps its frame and scene in.
pub fn target_texture(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// How frame times were measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingMethod {
    /// GPU timestamp queries around the render pass (the adapter's own clock).
    Timestamps,
    /// Wall-clock time from submit to completion, per frame (includes submission overhead).
    WallClock,
}

impl TimingMethod {
    /// How reports name it.
    pub fn name(self) -> &'static str {
        match self {
            TimingMethod::Timestamps => "GPU timestamp queries",
            TimingMethod::WallClock => "wall clock per frame (submit to completion)",
        }
    }
}

/// Frame times of one scene, in milliseconds.
#[derive(Clone, Debug)]
pub struct Timing {
    /// How the frames were timed.
    pub method: TimingMethod,
    /// Each timed frame, in milliseconds.
    pub frames_ms: Vec<f64>,
}

impl Timing {
    /// The median frame time, in milliseconds.
    pub fn median_ms(&self) -> f64 {
        let mut v = self.frames_ms.clone();
        v.sort_by(|a, b| a.total_cmp(b));
        if v.is_empty() {
            return f64::NAN;
        }
        let n = v.len();
        if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        }
    }
}

impl Offscreen {
    /// Renders `scene` `warmup + frames` times, waiting for each frame, and returns the times of
    /// the last `frames`: GPU timestamps where the device has them, else wall clock.
    pub fn time(&mut self, gpu: &Gpu, scene: &Scene, warmup: u32, frames: u32) -> Result<Timing> {
        let use_ts = gpu
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY);
        let queries = use_ts.then(|| {
            let set = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("relief timing"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            });
            let resolve = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("relief timing resolve"),
                size: 16,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let read = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("relief timing read"),
                size: 16,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            (set, resolve, read)
        });
        let period_ns = gpu.queue.get_timestamp_period() as f64;
        let mut frames_ms = Vec::with_capacity(frames as usize);
        for i in 0..warmup + frames {
            let mut encoder = gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
            let writes = queries
                .as_ref()
                .map(|(set, _, _)| wgpu::RenderPassTimestampWrites {
                    query_set: set,
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                });
            self.renderer
                .render_timed(&mut encoder, &self.view, scene, writes);
            if let Some((set, resolve, read)) = &queries {
                encoder.resolve_query_set(set, 0..2, resolve, 0);
                encoder.copy_buffer_to_buffer(resolve, 0, read, 0, 16);
            }
            let start = std::time::Instant::now();
            gpu.queue.submit([encoder.finish()]);
            gpu.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            let wall = start.elapsed().as_secs_f64() * 1e3;
            let ms = match &queries {
                Some((_, _, read)) => {
                    let ticks: [u64; 2] = {
                        let m = map_blocking(gpu, read.slice(..))?;
                        let v: &[u64] = bytemuck::cast_slice(&m);
                        [v[0], v[1]]
                    };
                    read.unmap();
                    ticks[1].saturating_sub(ticks[0]) as f64 * period_ns / 1e6
                }
                None => wall,
            };
            if i >= warmup {
                frames_ms.push(ms);
            }
        }
        Ok(Timing {
            method: if queries.is_some() {
                TimingMethod::Timestamps
            } else {
                TimingMethod::WallClock
            },
            frames_ms,
        })
    }
}
