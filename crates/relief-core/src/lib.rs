#![warn(missing_docs)]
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
//!
//! # Example
//!
//! A height field, the normal map derived from it, a mesh with MikkTSpace tangents, and one view
//! ray traced exactly by the CPU reference (what the GPU's `exact` tracer is tested against):
//!
//! ```
//! use glam::DVec2;
//! use relief_core::{tangent, trace, Border, HeightMap, Mesh, TangentMethod};
//!
//! // A raised square in the middle of a 64² map, and its normals at height scale 0.05.
//! let height = HeightMap::new(64, 64, |x, y| {
//!     if (16..48).contains(&x) && (16..48).contains(&y) { 1.0 } else { 0.0 }
//! });
//! let normals = height.normals_at(0.05, Border::Wrap);
//! assert_eq!((normals.width, normals.height), (64, 64));
//!
//! let mut quad = Mesh::quad();
//! tangent::generate(&mut quad, TangentMethod::MikkTSpace);
//! assert!(quad.tangents.is_some());
//!
//! // Straight down onto the square's top: the hit is at depth 0 where the ray enters.
//! let hit = trace::trace(&height, DVec2::new(0.5, 0.5), DVec2::ZERO);
//! assert_eq!(hit.depth, 0.0);
//! // Beside it, on the floor, the ray goes all the way down.
//! let floor = trace::trace(&height, DVec2::new(0.1, 0.1), DVec2::ZERO);
//! assert!((floor.depth - 1.0).abs() < 1e-12);
//! ```

pub mod brdf;
pub mod consistency;
pub mod env;
pub mod error;
pub mod field;
pub mod gltf_file;
pub mod guard;
pub mod half;
pub mod heatmap;
pub mod height;
pub mod image_io;
pub mod integrate;
pub mod label;
pub mod maptools;
pub mod material;
pub mod mesh;
pub mod mikktspace;
pub mod mip;
pub mod normal_map;
pub mod obj;
mod par;
pub mod procedural;
pub mod tangent;
pub mod texfile;
pub mod tiling;
pub mod trace;

pub use error::{CoreError, Result};
pub use height::{Border, HeightMap};
/// The `image` crate the maps are held in (`RgbaImage`), for crates that take them apart.
pub use image;
pub use material::{AlphaMode, Material, SurfaceMode, Wrap};
pub use mesh::Mesh;
pub use normal_map::{NormalMap, NormalY};
pub use tangent::TangentMethod;
