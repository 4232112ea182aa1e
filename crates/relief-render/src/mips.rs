//! Mip chains built on the GPU when a material loads: one render pass per level with the filter
//! each kind of map needs (`mips.wgsl`). [`relief_core::mip`] is the CPU reference they are
//! tested against.

use std::collections::HashMap;
use wgpu::util::DeviceExt;

/// The WGSL source of the mip shaders.
pub const MIPS_WGSL: &str = include_str!("mips.wgsl");

/// Which filter builds the next level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MipFilter {
    /// Mean (in linear light for sRGB textures: loads decode and the target re-encodes).
    Mean,
    /// Mean of `dir · length`, stored as direction and length.
    Normal,
}

impl MipFilter {
    /// The fragment entry for a target of `format`: an 8-bit normal map stores its directions
    /// as unorms (resources.rs).
    fn entry(self, format: wgpu::TextureFormat) -> &'static str {
        match (self, format) {
            (MipFilter::Mean, _) => "fs_mean",
            (MipFilter::Normal, wgpu::TextureFormat::Rgba8Unorm) => "fs_normal8",
            (MipFilter::Normal, _) => "fs_normal",
        }
    }
}

/// Builds mip levels with render passes; pipelines are made per (format, filter) on first use.
pub struct Mipmapper {
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: HashMap<(wgpu::TextureFormat, MipFilter), wgpu::RenderPipeline>,
}

fn level_view(texture: &wgpu::Texture, level: u32) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("relief mip level"),
        base_mip_level: level,
        mip_level_count: Some(1),
        ..Default::default()
    })
}

impl Mipmapper {
    /// Compiles the mip passes for `device`.
    pub fn new(device: &wgpu::Device) -> Mipmapper {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("mips.wgsl"),
            source: wgpu::ShaderSource::Wgsl(MIPS_WGSL.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief mips"),
            entries: &[
                crate::passes::fragment_texture_entry(0, false),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(8),
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("relief mips"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        Mipmapper {
            module,
            layout,
            pipeline_layout,
            pipelines: HashMap::new(),
        }
    }

    fn pipeline(
        &mut self,
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        filter: MipFilter,
    ) -> wgpu::RenderPipeline {
        let (module, layout) = (&self.module, &self.pipeline_layout);
        self.pipelines
            .entry((format, filter))
            .or_insert_with(|| {
                crate::passes::fullscreen_pipeline(
                    device,
                    module,
                    layout,
                    ("vs_fullscreen", filter.entry(format)),
                    format,
                )
            })
            .clone()
    }

    /// Draws `dst` level `dst_level` from the view `src` with `filter`.
    fn pass(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        src: &wgpu::TextureView,
        dst: &wgpu::Texture,
        dst_level: u32,
        filter: MipFilter,
    ) {
        let pipeline = self.pipeline(device, dst.format(), filter);
        let size = wgpu::Extent3d {
            width: (dst.width() >> dst_level).max(1),
            height: (dst.height() >> dst_level).max(1),
            depth_or_array_layers: 1,
        };
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("relief mip size"),
            contents: bytemuck::cast_slice(&[size.width, size.height]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("relief mip"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(src),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: uniform.as_entire_binding(),
                },
            ],
        });
        let view = level_view(dst, dst_level);
        let mut pass = crate::passes::colour_pass(
            encoder,
            "relief mip",
            &view,
            wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
        );
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.draw(0..3, 0..1);
    }

    /// Fills levels `1..` of `texture` from level 0 with `filter` (Mean or Normal).
    pub fn generate(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        filter: MipFilter,
    ) {
        for level in 1..texture.mip_level_count() {
            let src = level_view(texture, level - 1);
            self.pass(device, encoder, &src, texture, level, filter);
        }
    }
}
