#![warn(missing_docs)]
//! `relief-render`: the wgpu renderer of relief.
//!
//! One render path, [`Renderer::render`]`(encoder, target view, scene)`, is used by the CLI, the
//! viewer and the tests alike. The surface shader is WGSL in `src/mesh/`, one file per concern,
//! joined by [`wgsl::compose`].
//!
//! The modules, from the bottom up; each uses only those before it (`tests/layers.rs` checks):
//! [`error`], [`wgsl`], [`passes`], [`mips`], [`gpu`], [`resources`], [`env`](mod@env),
//! [`scene`], [`shadow`], [`readback`], [`renderer`], [`offscreen`], [`accuracy`], [`upscale`].
//!
//! # Example
//!
//! The built-in bricks on a quad, traced exactly, drawn headless and read back (needs a GPU
//! adapter, Mesa's lavapipe will do; `examples/own_device.rs` draws into a device and render
//! pass of your own instead):
//!
//! ```no_run
//! use relief_core::{procedural::Builtin, tangent, Mesh, TangentMethod};
//! use relief_render::{
//!     Backend, Camera, Gpu, GpuMaterial, GpuMesh, Light, Object, Offscreen, Scene, Shading,
//!     Technique,
//! };
//!
//! # fn main() -> relief_render::Result<()> {
//! let gpu = Gpu::new(Backend::Auto)?;
//! let mut quad = Mesh::quad();
//! tangent::generate(&mut quad, TangentMethod::MikkTSpace);
//! let mesh = GpuMesh::new(&gpu, &quad, "quad")?;
//! let material = GpuMaterial::new(&gpu, &Builtin::Bricks.material(512, 0.05))?;
//! let objects = [Object {
//!     mesh: &mesh,
//!     material: &material,
//!     model: glam::Mat4::IDENTITY,
//!     casts_shadow: false,
//!     tiles: true,
//! }];
//! let scene = Scene {
//!     objects: &objects,
//!     camera: Camera::default_view(),
//!     lights: &[Light::default_light()],
//!     environment: None,
//!     shading: Shading { technique: Technique::Exact, ..Shading::default() },
//!     clear: [0.0, 0.0, 0.0, 1.0],
//!     scissor: None,
//!     viewport: None,
//! };
//! let mut target = Offscreen::new(&gpu, 640, 360, 4)?;
//! let rgba = target.render(&gpu, &scene)?; // sRGB RGBA8, top row first
//! assert_eq!(rgba.len(), 640 * 360 * 4);
//! # Ok(())
//! # }
//! ```

pub mod accuracy;
pub mod env;
pub mod error;
pub mod gpu;
/// Half floats, for the float targets read back ([`relief_core::half`]).
pub use relief_core::half;
pub mod mips;
pub mod offscreen;
pub mod passes;
pub mod readback;
pub mod renderer;
pub mod resources;
pub mod scene;
pub mod shadow;
pub mod upscale;
pub mod wgsl;

pub use env::GpuEnvironment;
pub use error::{ParseError, RenderError, Result};
pub use gpu::{Backend, Gpu};
pub use offscreen::{
    read_texture, read_texture_level, Offscreen, Timing, TimingMethod, LINEAR_FORMAT,
    OFFSCREEN_FORMAT,
};
pub use renderer::{BakePacing, BakeReport, Globals, PreparedDraws, Renderer, DEPTH_FORMAT};
pub use resources::{GpuMaterial, GpuMesh, Vertex};
pub use scene::{
    Brdf, Camera, DebugView, Light, Mapping, Object, Scene, Shading, Shadows, Spot, Technique,
    DEFAULT_AMBIENT, DEFAULT_BACKGROUND, DEFAULT_EYE, DEFAULT_FOV, DEFAULT_LIGHT,
    DEFAULT_PENUMBRA_PLANES, DEFAULT_ROUGHNESS, DEFAULT_SHININESS, DEFAULT_SPECULAR,
    DEFAULT_TARGET, FULL_RESOLUTION, MAX_LIGHTS, MAX_LIGHT_ANGLE, MAX_PENUMBRA_PLANES,
    MIN_ROUGHNESS,
};
pub use upscale::Upscaler;
pub use wgsl::mesh_wgsl;
