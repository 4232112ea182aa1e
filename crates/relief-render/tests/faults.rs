//! GPU faults: a device lost mid-run ends in an error naming what was being done, never a
//! panic.

use relief_core::{tangent, Material, Mesh, TangentMethod};
use relief_render::{
    Backend, Camera, Gpu, GpuMaterial, GpuMesh, Light, Object, Offscreen, Scene, Shading,
};

#[test]
fn a_lost_device_is_an_error_naming_what_was_being_done() {
    // Its own device (the other tests share one): destroyed after a good frame, as a driver
    // reset or a removed GPU would lose it.
    let gpu = Gpu::new(Backend::Vulkan).expect("a Vulkan adapter (lavapipe will do)");
    let mut quad = Mesh::quad();
    tangent::generate(&mut quad, TangentMethod::MikkTSpace);
    let bricks = Material::bricks(64);
    let mesh = GpuMesh::new(&gpu, &quad, "quad").unwrap();
    let material = GpuMaterial::new(&gpu, &bricks).unwrap();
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
        shading: Shading::default(),
        clear: [0.0, 0.0, 0.0, 1.0],
        scissor: None,
        viewport: None,
    };
    let mut target = Offscreen::new(&gpu, 64, 48, 1).unwrap();
    let first = target.render(&gpu, &scene);
    assert!(first.is_ok(), "{:?}", first.err());
    assert!(gpu.lost().is_none());
    gpu.device.destroy();
    let e = target
        .render(&gpu, &scene)
        .expect_err("a frame on a destroyed device");
    assert!(e.to_string().contains("lost"), "{e}");
    assert!(gpu.lost().is_some());
    // Uploads and new targets fail the same way.
    let e = Offscreen::new(&gpu, 64, 48, 1).err().expect("a target");
    assert!(e.to_string().contains("lost"), "{e}");
    let e = GpuMaterial::new(&gpu, &bricks)
        .err()
        .expect("a material upload");
    assert!(e.to_string().contains("lost"), "{e}");
    let e = GpuMesh::new(&gpu, &quad, "quad")
        .err()
        .expect("a mesh upload");
    assert!(e.to_string().contains("lost"), "{e}");
}
