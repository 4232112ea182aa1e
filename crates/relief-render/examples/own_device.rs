// relief inside your own wgpu program: you open the device, own the target and the render pass,
// and relief draws a parallax-mapped material (the exact tracer) into it.
//
//     cargo run -p relief-render --example own_device [OUT.png]
//
// The two calls that matter are `Renderer::prepare_draws` (before your pass: shadow maps and
// bakes are their own passes) and `Renderer::draw` (inside it). Your pass needs a colour target
// of the renderer's format and sample count, and a `DEPTH_FORMAT` depth attachment cleared to 1.

use relief_core::procedural::Builtin;
use relief_core::{tangent, Mesh, TangentMethod};
use relief_render::{
    Camera, Gpu, GpuMaterial, GpuMesh, Light, Object, Renderer, Scene, Shading, Technique,
    DEPTH_FORMAT,
};
use std::error::Error;
use std::path::Path;

/// The picture's size and the colour format of the target (sRGB: the shader writes linear light).
pub const SIZE: (u32, u32) = (320, 200);
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// The scene both examples draw: the built-in bricks on a quad, traced exactly, one light.
pub fn shading() -> Shading {
    Shading {
        technique: Technique::Exact,
        height_scale: 0.08,
        ..Shading::default()
    }
}

/// Opens a device the way an application would (no relief involved), draws the bricks into a
/// texture of its own through a pass of its own, and writes the texture to `out`.
pub fn run(out: &Path) -> Result<(), Box<dyn Error>> {
    // Your device. (Headless here; a windowed program passes its surface as compatible_surface.)
    // Vulkan, Metal or DX12: add wgpu::Backends::GL where a machine has only OpenGL.
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::PRIMARY;
    let instance = wgpu::Instance::new(desc);
    let adapter = pollster::block_on(
        instance.request_adapter(&wgpu::RequestAdapterOptions::default()),
    )
    .map_err(|e| {
        format!("no GPU adapter ({e}); on Linux without a GPU: apt-get install mesa-vulkan-drivers")
    })?;
    let (device, queue) =
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))?;
    let gpu = Gpu::from_wgpu(instance, adapter, device.clone(), queue.clone());

    // relief's side: a mesh with MikkTSpace tangents, a material, a renderer for your format.
    let mut mesh = Mesh::quad();
    tangent::generate(&mut mesh, TangentMethod::MikkTSpace);
    let mesh = GpuMesh::new(&gpu, &mesh, "quad")?;
    let material = GpuMaterial::new(&gpu, &Builtin::Bricks.material(512, shading().height_scale))?;
    let mut renderer = Renderer::new(&gpu, FORMAT, 1);

    // Your target and depth buffer.
    let texture = |format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("my target"),
            size: wgpu::Extent3d {
                width: SIZE.0,
                height: SIZE.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let target = texture(
        FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let depth = texture(DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let (target_view, depth_view) = (
        target.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );

    let objects = [Object {
        mesh: &mesh,
        material: &material,
        model: glam::Mat4::IDENTITY,
        casts_shadow: false,
        tiles: true,
    }];
    let lights = [Light::default_light()];
    let scene = Scene {
        objects: &objects,
        camera: Camera::default_view(),
        lights: &lights,
        environment: None,
        shading: shading(),
        clear: [0.02, 0.02, 0.03, 1.0],
        scissor: None,
        viewport: None,
    };

    let mut encoder = device.create_command_encoder(&Default::default());
    let draws = renderer.prepare_draws(&mut encoder, &scene, SIZE);
    {
        // Your pass: you choose the clear colour and may draw your own things before or after.
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("my pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 0.02,
                        g: 0.02,
                        b: 0.03,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        Renderer::draw(&mut pass, &draws);
    }
    queue.submit([encoder.finish()]);

    // Back to the CPU (rows padded to 256 bytes on the GPU side, packed here) and to a PNG,
    // written to a temporary file and renamed.
    let rgba = relief_render::read_texture(&gpu, &target)?;
    relief_core::image_io::save_png_rgba8(out, SIZE.0, SIZE.1, &rgba)?;
    Ok(())
}

#[allow(dead_code)]
fn main() -> Result<(), Box<dyn Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "own_device.png".into());
    run(Path::new(&out))?;
    println!("wrote {out}");
    Ok(())
}
