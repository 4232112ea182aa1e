//! Image-based lighting on the GPU: an environment ([`relief_core::env::Environment`]) as the
//! split sum's two inputs (Karis 2013), a specular cube map prefiltered per roughness level by
//! GGX importance sampling with filtered importance sampling (`env.wgsl`), and the diffuse
//! irradiance as nine spherical-harmonic coefficients (Ramamoorthi & Hanrahan 2001, computed on
//! the CPU: a few milliseconds). The second factor of the split sum is the DFG table the ambient
//! term already uses (`relief_core::brdf`).

use crate::gpu::Gpu;
use crate::resources::f16_bytes;
use glam::{Mat4, Vec3};
use relief_core::env::Environment;
use wgpu::util::DeviceExt;

/// The WGSL of the prefilter and the background.
pub const ENV_WGSL: &str = include_str!("env.wgsl");

/// The specular cube map's side at level 0 (roughness 0: a mirror).
pub const CUBE_SIZE: u32 = 256;
/// Its levels: level `k` holds roughness `k / (CUBE_LEVELS − 1)` (256² down to 8²).
pub const CUBE_LEVELS: u32 = 6;
/// GGX samples per prefiltered texel (levels above 0): with filtered importance sampling, 64
/// leave no visible noise on the studio and on maps with a small sun.
pub const PREFILTER_SAMPLES: u32 = 64;

/// An environment uploaded for image-based lighting.
pub struct GpuEnvironment {
    /// The equirectangular source, linear RGBA half floats with a full mip chain (the
    /// background reads it; the prefilter read it).
    pub source: wgpu::TextureView,
    /// The source's sampler: trilinear, repeating across the seam in u, clamped at the poles.
    pub sampler: wgpu::Sampler,
    /// The specular cube map ([`CUBE_LEVELS`] roughness levels).
    pub cube: wgpu::TextureView,
    /// The texture behind `cube`: six RGBA16F layers (+X, −X, +Y, −Y, +Z, −Z), for reading
    /// levels back in tests.
    pub cube_texture: wgpu::Texture,
    /// The irradiance's spherical-harmonic coefficients, with the cosine lobe's band factors
    /// folded in (`Σ c_k Y_k(n)` is the irradiance at `n`; [`relief_core::env::Sh9`]).
    pub sh: [[f32; 4]; 9],
    /// The source's size in texels.
    pub size: (u32, u32),
    /// Wall time of the prefilter and the SH projection, milliseconds (submit to completion).
    pub prefilter_ms: f64,
}

fn sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("relief environment"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        address_mode_w: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default()
    })
}

/// The bind group layout of `env.wgsl`: the source, its sampler and the parameters.
pub(crate) fn layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("relief environment"),
        entries: &[
            crate::passes::fragment_texture_entry(0, true),
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 2,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
        ],
    })
}

/// Mirrors `env.wgsl`'s `Params` (a CPU test checks it against naga's layout).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct EnvParams {
    /// The prefilter's face, roughness, sample count and source texel count.
    pub prefilter: [f32; 4],
    /// The background's clip → world direction.
    pub world_from_clip: [[f32; 4]; 4],
    /// Intensity, sin and cos of the rotation about +Y.
    pub env: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<EnvParams>() == 96);

/// The bind group of `source`, read through `sampler`, with `params`.
pub(crate) fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    source: &wgpu::TextureView,
    sampler: &wgpu::Sampler,
    params: &EnvParams,
) -> wgpu::BindGroup {
    let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("relief environment params"),
        contents: bytemuck::bytes_of(params),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("relief environment"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(source),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: buffer.as_entire_binding(),
            },
        ],
    })
}

/// The background's layout and pipeline (`fs_background`) for a render pass into `format`
/// with `samples` and a `depth` attachment: drawn first, behind everything, leaving the depth
/// buffer as cleared.
pub(crate) fn background_pipeline(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    samples: u32,
    depth: wgpu::TextureFormat,
) -> (wgpu::BindGroupLayout, wgpu::RenderPipeline) {
    let layout = layout(device);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("env.wgsl"),
        source: wgpu::ShaderSource::Wgsl(ENV_WGSL.into()),
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("relief environment background"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("relief environment background"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: depth,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: samples,
            mask: !0,
            alpha_to_coverage_enabled: false,
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_background"),
            compilation_options: Default::default(),
            targets: &[Some(format.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    (layout, pipeline)
}

/// The background's parameters for a camera of `view` and `projection`, an environment
/// turned `rotation_deg` about +Y and scaled by `intensity`.
pub(crate) fn background_params(
    view: Mat4,
    projection: Mat4,
    rotation_deg: f32,
    intensity: f32,
) -> EnvParams {
    // The view's rotation alone: the ray's direction does not depend on where the eye is.
    let rot = Mat4::from_mat3(glam::Mat3::from_mat4(view));
    let (s, c) = rotation_deg.to_radians().sin_cos();
    EnvParams {
        prefilter: [0.0; 4],
        world_from_clip: (projection * rot).inverse().to_cols_array_2d(),
        env: [intensity, s, c, 0.0],
    }
}

impl GpuEnvironment {
    /// Uploads `env` and prefilters its cube map on the GPU (a render pass per face and level).
    pub fn new(gpu: &Gpu, env: &Environment) -> crate::Result<GpuEnvironment> {
        gpu.guarded("uploading the environment", || Self::upload(gpu, env))
    }

    fn upload(gpu: &Gpu, env: &Environment) -> crate::Result<GpuEnvironment> {
        let start = std::time::Instant::now();
        let device = &gpu.device;
        let max = device.limits().max_texture_dimension_2d;
        let mut level0 = env.clone();
        while level0.width > max {
            level0 = level0.halved();
        }
        // The mip chain on the CPU (each level the mean of four): at most 4096 × 2048.
        let mut chain = vec![level0];
        while chain.last().unwrap().height > 1 {
            let next = chain.last().unwrap().halved();
            chain.push(next);
        }
        let (w, h) = (chain[0].width, chain[0].height);
        let levels: Vec<(Vec<u8>, u32, u32)> = chain
            .iter()
            .map(|e| {
                let texels = e.texels.iter().flat_map(|t| [t.x, t.y, t.z, 1.0]);
                (f16_bytes(texels), e.width, e.height)
            })
            .collect();
        let format = wgpu::TextureFormat::Rgba16Float;
        let source_tex = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("relief environment source"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: levels.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (level, (data, lw, lh)) in levels.iter().enumerate() {
            gpu.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &source_tex,
                    mip_level: level as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                data,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(lw * 8),
                    rows_per_image: Some(*lh),
                },
                wgpu::Extent3d {
                    width: *lw,
                    height: *lh,
                    depth_or_array_layers: 1,
                },
            );
        }
        let source = source_tex.create_view(&Default::default());
        let source_sampler = sampler(device);
        let cube_tex = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("relief environment cube"),
            size: wgpu::Extent3d {
                width: CUBE_SIZE,
                height: CUBE_SIZE,
                depth_or_array_layers: 6,
            },
            mip_level_count: CUBE_LEVELS,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("env.wgsl"),
            source: wgpu::ShaderSource::Wgsl(ENV_WGSL.into()),
        });
        let bgl = layout(device);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("relief prefilter"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let pipeline = crate::passes::fullscreen_pipeline(
            device,
            &module,
            &pipeline_layout,
            ("vs_fullscreen", "fs_prefilter"),
            format,
        );
        let mut encoder = device.create_command_encoder(&Default::default());
        for level in 0..CUBE_LEVELS {
            let roughness = level as f32 / (CUBE_LEVELS - 1) as f32;
            for face in 0..6u32 {
                let params = EnvParams {
                    prefilter: [
                        face as f32,
                        roughness,
                        if level == 0 {
                            1.0
                        } else {
                            PREFILTER_SAMPLES as f32
                        },
                        (w * h) as f32,
                    ],
                    world_from_clip: Mat4::IDENTITY.to_cols_array_2d(),
                    env: [1.0, 0.0, 1.0, 0.0],
                };
                let bg = bind_group(device, &bgl, &source, &source_sampler, &params);
                let view = cube_tex.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("relief cube face"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_mip_level: level,
                    mip_level_count: Some(1),
                    base_array_layer: face,
                    array_layer_count: Some(1),
                    ..Default::default()
                });
                let mut pass = crate::passes::colour_pass(
                    &mut encoder,
                    "relief prefilter",
                    &view,
                    wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                );
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bg, &[]);
                pass.draw(0..3, 0..1);
            }
        }
        gpu.queue.submit([encoder.finish()]);
        let sh = env
            .sh9()
            .irradiance_coefficients()
            .map(|c| c.extend(0.0).to_array());
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| {
                crate::RenderError::Device(format!("prefiltering the environment: {e}"))
            })?;
        Ok(GpuEnvironment {
            source,
            sampler: source_sampler,
            cube: cube_tex.create_view(&wgpu::TextureViewDescriptor {
                label: Some("relief environment cube"),
                dimension: Some(wgpu::TextureViewDimension::Cube),
                ..Default::default()
            }),
            cube_texture: cube_tex,
            sh,
            size: (w, h),
            prefilter_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }
}

/// The direction `d` of world space as the environment turned `rotation_deg` about +Y sees it.
pub fn env_direction(d: Vec3, rotation_deg: f32) -> Vec3 {
    let (s, c) = rotation_deg.to_radians().sin_cos();
    Vec3::new(c * d.x - s * d.z, d.y, s * d.x + c * d.z)
}
