//! `relief-render`: the wgpu renderer of relief.
//!
//! One render path, [`Renderer::render`]`(encoder, target view, scene)`, is used by the CLI, the
//! viewer and the tests alike. The surface shader is WGSL in `src/mesh/`, one file per concern,
//! joined by [`wgsl::compose`].
//!
//! The modules, from the bottom up; each uses only those before it (`tests/layers.rs` checks):
//! [`error`], [`half`], [`wgsl`], [`passes`], [`mips`], [`gpu`], [`resources`], [`scene`],
//! [`shadow`], [`readback`], [`renderer`], [`offscreen`], [`accuracy`], [`upscale`].

pub mod accuracy;
pub mod error;
pub mod gpu;
pub mod half;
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

pub use error::{ParseError, RenderError, Result};
pub use gpu::{Backend, Gpu};
pub use offscreen::{
    read_texture, read_texture_level, Offscreen, Timing, TimingMethod, LINEAR_FORMAT,
    OFFSCREEN_FORMAT,
};
pub use renderer::{BakePacing, BakeReport, Globals, PreparedDraws, Renderer, DEPTH_FORMAT};
pub use resources::{GpuMaterial, GpuMesh, Vertex};
pub use scene::{
    Brdf, Camera, DebugView, Light, Object, Scene, Shading, Shadows, Technique, DEFAULT_AMBIENT,
    DEFAULT_BACKGROUND, DEFAULT_EYE, DEFAULT_FOV, DEFAULT_LIGHT, DEFAULT_PENUMBRA_PLANES,
    DEFAULT_ROUGHNESS, DEFAULT_SHININESS, DEFAULT_SPECULAR, DEFAULT_TARGET, MAX_LIGHTS,
    MAX_LIGHT_ANGLE, MAX_PENUMBRA_PLANES, MIN_ROUGHNESS,
};
pub use upscale::Upscaler;
pub use wgsl::mesh_wgsl;
