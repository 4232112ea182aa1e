// relief's own headless target: the scene of the `own_device` example drawn through
// `Offscreen`, which makes the device, the target, its attachments and the readback for you.
//
//     cargo run -p relief-render --example offscreen [OUT.png]

use relief_core::procedural::Builtin;
use relief_core::{tangent, Mesh, TangentMethod};
use relief_render::{
    Backend, Camera, Gpu, GpuMaterial, GpuMesh, Light, Object, Offscreen, Scene, Shading, Technique,
};
use std::error::Error;
use std::path::Path;

/// The picture's size.
pub const SIZE: (u32, u32) = (320, 200);

/// The built-in bricks on a quad, traced exactly, one light.
pub fn shading() -> Shading {
    Shading {
        technique: Technique::Exact,
        height_scale: 0.08,
        ..Shading::default()
    }
}

/// Draws the bricks headless on the first adapter relief finds and writes them to `out`.
pub fn run(out: &Path) -> Result<(), Box<dyn Error>> {
    let gpu = Gpu::new(Backend::Auto)?;
    let mut mesh = Mesh::quad();
    tangent::generate(&mut mesh, TangentMethod::MikkTSpace);
    let mesh = GpuMesh::new(&gpu, &mesh, "quad")?;
    let material = GpuMaterial::new(&gpu, &Builtin::Bricks.material(512, shading().height_scale))?;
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
    // One sample per pixel (4 for anti-aliasing); the target is sRGB RGBA8.
    let mut target = Offscreen::new(&gpu, SIZE.0, SIZE.1, 1)?;
    let rgba = target.render(&gpu, &scene)?;
    relief_core::image_io::save_png_rgba8(out, SIZE.0, SIZE.1, &rgba)?;
    Ok(())
}

#[allow(dead_code)]
fn main() -> Result<(), Box<dyn Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "offscreen.png".into());
    run(Path::new(&out))?;
    println!("wrote {out}");
    Ok(())
}
