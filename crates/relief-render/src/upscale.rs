//! Stretching a texture over part of another, bilinearly filtered (`upscale.wgsl`): the viewer
//! draws its scene at a reduced render scale into a smaller texture, then onto the window's.

/// The WGSL source of the upscaling pass.
pub const UPSCALE_WGSL: &str = include_str!("upscale.wgsl");

/// A pipeline drawing a texture over a viewport of a target of one format.
pub struct Upscaler {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
}

impl Upscaler {
    /// For targets of `format`.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Upscaler {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("relief upscale"),
            source: wgpu::ShaderSource::Wgsl(UPSCALE_WGSL.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief upscale"),
            entries: &[
                crate::passes::fragment_texture_entry(0, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("relief upscale"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = crate::passes::fullscreen_pipeline(
            device,
            &module,
            &pipeline_layout,
            ("vs_main", "fs_main"),
            format,
        );
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("relief upscale"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Upscaler {
            pipeline,
            layout,
            sampler,
        }
    }

    /// Records a pass that clears `target` to `clear` and draws `src` stretched over
    /// `viewport` (`[x, y, width, height]` in the target's pixels).
    pub fn draw(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        src: &wgpu::TextureView,
        target: &wgpu::TextureView,
        viewport: [u32; 4],
        clear: [f64; 4],
    ) {
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("relief upscale"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(src),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        });
        let [r, g, b, a] = clear;
        let mut pass = crate::passes::colour_pass(
            encoder,
            "relief upscale",
            target,
            wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
        );
        let [x, y, w, h] = viewport.map(|v| v as f32);
        pass.set_viewport(x, y, w, h, 0.0, 1.0);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.draw(0..3, 0..1);
    }
}
