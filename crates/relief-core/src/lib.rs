//! `relief-core`: everything in relief that needs no GPU.
//!
//! Conventions used throughout the workspace (they are where normal mapping bugs live, so they are
//! written down once, here):
//!
//! * **UV origin is the top-left texel** (`v = 0` is the first image row), as in wgpu, glTF and
//!   DirectX. OBJ files store OpenGL-style UVs (`v = 0` at the bottom); the OBJ loader flips them.
//! * **Tangent space** is right-handed `(T, B, N)`: `T` points toward increasing `u`, `B` toward the
//!   *top* of the image (decreasing `v`), `N` out of the surface. Per vertex the tangent is stored as
//!   `[Tx, Ty, Tz, w]` and the shader rebuilds `B = w * cross(N, T)`, exactly as glTF 2.0 specifies
//!   (§3.7.2.1 "bitangent = cross(normal.xyz, tangent.xyz) * tangent.w").
//! * **Normal maps** default to the OpenGL "Y up" convention: green encodes `+B` (image up). DirectX
//!   maps ("Y down") are handled by [`normal_map::NormalY::Down`], which negates Y on decode.
//! * **Height maps** are linear in `[0, 1]`, `1` = the outermost surface, `0` = the deepest point.
//!   Parallax tracers work with depth `1 - h` below the polygon.

pub mod brdf;
pub mod consistency;
pub mod error;
pub mod gltf_file;
pub mod heatmap;
pub mod height;
pub mod image_io;
pub mod integrate;
pub mod label;
pub mod material;
pub mod mesh;
pub mod mip;
pub mod normal_map;
pub mod obj;
pub mod procedural;
pub mod tangent;
pub mod tiling;
pub mod trace;

pub use error::{CoreError, Result};
pub use height::{Border, HeightMap};
/// The `image` crate the maps are held in (`RgbaImage`), for crates that take them apart.
pub use image;
pub use material::Material;
pub use mesh::Mesh;
pub use normal_map::{NormalMap, NormalY};
pub use tangent::TangentMethod;
