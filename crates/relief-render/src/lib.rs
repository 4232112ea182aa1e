//! `relief-render`: the wgpu renderer of relief.
//!
//! One render path, [`Renderer::render`]`(encoder, target view, scene)`, is used by the CLI, the
//! viewer and the tests alike. The surface shader is `mesh.wgsl`, next to this crate's Rust.

pub mod accuracy;
pub mod error;
pub mod gpu;
pub mod mips;
pub mod offscreen;
pub mod renderer;
pub mod resources;
pub mod scene;
pub mod shadow;
pub mod upscale;

pub use error::{RenderError, Result};
pub use gpu::{Backend, Gpu};
pub use offscreen::{
    read_texture, read_texture_level, Offscreen, Timing, TimingMethod, LINEAR_FORMAT,
    OFFSCREEN_FORMAT,
};
pub use renderer::{
    BakePacing, BakeReport, Globals, Renderer, DEFAULT_PENUMBRA_PLANES, MAX_LIGHTS,
    MAX_LIGHT_ANGLE, MAX_PENUMBRA_PLANES, MESH_WGSL,
};
pub use resources::{GpuMaterial, GpuMesh, Vertex};
pub use scene::{
    Brdf, Camera, DebugView, Light, Object, ParseError, Scene, Shading, Shadows, Technique,
    DEFAULT_AMBIENT, DEFAULT_BACKGROUND, DEFAULT_EYE, DEFAULT_FOV, DEFAULT_LIGHT,
    DEFAULT_ROUGHNESS, DEFAULT_SHININESS, DEFAULT_SPECULAR, DEFAULT_TARGET, MIN_ROUGHNESS,
};
pub use upscale::Upscaler;
