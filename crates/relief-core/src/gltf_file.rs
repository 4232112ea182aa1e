//! glTF 2.0 scenes (`.gltf` with external or embedded buffers, `.glb`) through the `gltf` crate.
//!
//! Every triangle primitive of the default scene is placed with its node's world transform
//! (normals by the inverse-transpose, tangents by the matrix, handedness flipped by mirroring
//! transforms) and merged into one mesh. Conventions match relief's own (see the crate docs):
//! glTF's UV origin is the top-left and its bitangent is `cross(normal, tangent.xyz) * w`
//! (glTF 2.0 §3.7.2.1), so UVs and supplied tangents are used as given. A primitive without
//! normals gets flat normals and its supplied tangents are ignored, as the specification says.
//! The material is the first textured one: `baseColorTexture` × `baseColorFactor` (multiplied in
//! linear light) and `normalTexture` with its `scale`, each read through the texture coordinate
//! set it names.

use crate::error::{CoreError, Result};
use crate::material::{linear_to_srgb, srgb_to_linear, Material, MaterialSources};
use crate::mesh::Mesh;
use crate::normal_map::{NormalMap, NormalY};
use crate::HeightMap;
use glam::{Mat4, Vec2, Vec3, Vec4};
use image::DynamicImage;
use std::path::Path;

/// A loaded glTF scene: one merged mesh and, when the file has one, its material.
#[derive(Debug)]
pub struct GltfScene {
    /// Every primitive merged.
    pub mesh: Mesh,
    /// The merged mesh's material: the first textured one.
    pub material: Option<Material>,
    /// The primitives grouped by material, to draw each with its own.
    pub groups: Vec<GltfGroup>,
    /// Whether every primitive supplied TANGENT (then `mesh.tangents` holds them).
    pub tangents_supplied: bool,
    /// Lines for `-v`: what was found.
    pub report: Vec<String>,
}

/// The primitives of one material.
#[derive(Debug)]
pub struct GltfGroup {
    pub mesh: Mesh,
    pub material: Option<Material>,
}

fn bad(path: &Path, reason: impl Into<String>) -> CoreError {
    CoreError::BadMesh {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

/// An image decoded by `gltf` as an `image` crate image (float formats are refused).
fn to_dynamic(path: &Path, what: &str, d: &gltf::image::Data) -> Result<DynamicImage> {
    use gltf::image::Format as F;
    let (w, h) = (d.width, d.height);
    let err = || bad(path, format!("{what}: image data does not match its size"));
    let u16s = || -> Vec<u16> {
        d.pixels
            .chunks_exact(2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]))
            .collect()
    };
    Ok(match d.format {
        F::R8 => DynamicImage::ImageLuma8(
            image::GrayImage::from_raw(w, h, d.pixels.clone()).ok_or_else(err)?,
        ),
        F::R8G8 => DynamicImage::ImageLumaA8(
            image::GrayAlphaImage::from_raw(w, h, d.pixels.clone()).ok_or_else(err)?,
        ),
        F::R8G8B8 => DynamicImage::ImageRgb8(
            image::RgbImage::from_raw(w, h, d.pixels.clone()).ok_or_else(err)?,
        ),
        F::R8G8B8A8 => DynamicImage::ImageRgba8(
            image::RgbaImage::from_raw(w, h, d.pixels.clone()).ok_or_else(err)?,
        ),
        F::R16 => {
            DynamicImage::ImageLuma16(image::ImageBuffer::from_raw(w, h, u16s()).ok_or_else(err)?)
        }
        F::R16G16 => {
            DynamicImage::ImageLumaA16(image::ImageBuffer::from_raw(w, h, u16s()).ok_or_else(err)?)
        }
        F::R16G16B16 => {
            DynamicImage::ImageRgb16(image::ImageBuffer::from_raw(w, h, u16s()).ok_or_else(err)?)
        }
        F::R16G16B16A16 => {
            DynamicImage::ImageRgba16(image::ImageBuffer::from_raw(w, h, u16s()).ok_or_else(err)?)
        }
        F::R32G32B32FLOAT | F::R32G32B32A32FLOAT => {
            return Err(bad(
                path,
                format!("{what}: float images are not supported as textures"),
            ))
        }
    })
}

/// Loads a `.gltf` or `.glb` file.
pub fn load_gltf(path: &Path) -> Result<GltfScene> {
    if !path.exists() {
        return Err(CoreError::NotFound {
            path: path.to_owned(),
        });
    }
    let (doc, buffers, images) =
        gltf::import(path).map_err(|e| bad(path, format!("not a readable glTF 2.0 file ({e})")))?;
    let scene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or_else(|| bad(path, "has no scene"))?;
    let mut report = Vec::new();
    // Every triangle primitive, placed in world space, with its material index.
    let mut parts: Vec<(Option<usize>, Mesh)> = Vec::new();
    // Depth-first over the node tree with world matrices.
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        for child in node.children() {
            stack.push((child, world));
        }
        let Some(gmesh) = node.mesh() else { continue };
        for prim in gmesh.primitives() {
            if prim.mode() != gltf::mesh::Mode::Triangles {
                report.push(format!(
                    "mesh {}: skipped a {:?} primitive (only triangles are drawn)",
                    gmesh.index(),
                    prim.mode()
                ));
                continue;
            }
            let mat = prim.material();
            // The UV set the maps name (the normal map's first: it is what tangents follow).
            let uv_set = mat
                .normal_texture()
                .map(|t| t.tex_coord())
                .or_else(|| {
                    mat.pbr_metallic_roughness()
                        .base_color_texture()
                        .map(|t| t.tex_coord())
                })
                .unwrap_or(0);
            // The base colour's own set, when it names a different one.
            let albedo_set = mat
                .pbr_metallic_roughness()
                .base_color_texture()
                .map(|t| t.tex_coord())
                .filter(|s| *s != uv_set);
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let positions: Vec<Vec3> = reader
                .read_positions()
                .ok_or_else(|| {
                    bad(
                        path,
                        format!("mesh {}: a primitive has no POSITION", gmesh.index()),
                    )
                })?
                .map(Vec3::from_array)
                .collect();
            let n = positions.len();
            let uvs: Vec<Vec2> = match reader.read_tex_coords(uv_set) {
                Some(t) => t.into_f32().map(Vec2::from_array).collect(),
                None => {
                    return Err(bad(
                        path,
                        format!(
                            "mesh {}: no TEXCOORD_{uv_set}; normal mapping needs UVs",
                            gmesh.index()
                        ),
                    ))
                }
            };
            let uvs1: Option<Vec<Vec2>> = match albedo_set {
                None => None,
                Some(set) => Some(
                    reader
                        .read_tex_coords(set)
                        .ok_or_else(|| {
                            bad(path, format!("mesh {}: baseColorTexture names TEXCOORD_{set}, which is absent", gmesh.index()))
                        })?
                        .into_f32()
                        .map(Vec2::from_array)
                        .collect(),
                ),
            };
            if uvs1.as_ref().is_some_and(|u| u.len() != n) {
                return Err(bad(
                    path,
                    format!(
                        "mesh {}: TEXCOORD count differs from vertex count",
                        gmesh.index()
                    ),
                ));
            }
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..n as u32).collect(),
            };
            if let Some(i) = indices.iter().find(|&&i| i as usize >= n) {
                return Err(bad(
                    path,
                    format!(
                        "mesh {}: index {i} out of range ({n} vertices)",
                        gmesh.index()
                    ),
                ));
            }
            if uvs.len() != n {
                return Err(bad(
                    path,
                    format!("mesh {}: {} UVs for {n} vertices", gmesh.index(), uvs.len()),
                ));
            }
            let mut part = match reader.read_normals() {
                Some(normals) => {
                    let normals: Vec<Vec3> = normals.map(Vec3::from_array).collect();
                    if normals.len() != n {
                        return Err(bad(
                            path,
                            format!(
                                "mesh {}: {} normals for {n} vertices",
                                gmesh.index(),
                                normals.len()
                            ),
                        ));
                    }
                    let tangents: Option<Vec<Vec4>> = reader
                        .read_tangents()
                        .map(|t| t.map(Vec4::from_array).collect());
                    if tangents.as_ref().is_some_and(|t| t.len() != n) {
                        return Err(bad(
                            path,
                            format!(
                                "mesh {}: tangent count differs from vertex count",
                                gmesh.index()
                            ),
                        ));
                    }
                    Mesh {
                        positions,
                        normals,
                        uvs,
                        uvs1,
                        tangents,
                        indices,
                    }
                }
                None => {
                    // Flat normals: one vertex per corner, the face normal on each; supplied
                    // tangents are ignored (glTF 2.0 §3.7.2.1).
                    let mut m = Mesh {
                        uvs1: uvs1.as_ref().map(|_| Vec::new()),
                        ..Mesh::default()
                    };
                    for tri in indices.chunks_exact(3) {
                        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| i as usize);
                        let fn_ = (positions[b] - positions[a])
                            .cross(positions[c] - positions[a])
                            .try_normalize()
                            .unwrap_or(Vec3::Y);
                        for i in [a, b, c] {
                            m.indices.push(m.positions.len() as u32);
                            m.positions.push(positions[i]);
                            m.uvs.push(uvs[i]);
                            if let (Some(dst), Some(src)) = (&mut m.uvs1, &uvs1) {
                                dst.push(src[i]);
                            }
                            m.normals.push(fn_);
                        }
                    }
                    report.push(format!(
                        "mesh {}: no normals, using flat ones",
                        gmesh.index()
                    ));
                    m
                }
            };
            part.transform(world);
            parts.push((mat.index(), part));
        }
    }
    if parts.is_empty() {
        return Err(bad(path, "contains no triangles"));
    }
    let all_tangents = parts.iter().all(|(_, p)| p.tangents.is_some());
    if all_tangents {
        report.push("tangents: supplied by the file (TANGENT)".into());
    }
    // One group per material, in the order first met; and everything merged (for callers that
    // draw one mesh with one material, such as the viewer).
    let mut order: Vec<Option<usize>> = Vec::new();
    for (m, _) in &parts {
        if !order.contains(m) {
            order.push(*m);
        }
    }
    let merge = |pick: &dyn Fn(Option<usize>) -> bool| -> Result<Mesh> {
        let mut mesh = Mesh::default();
        let mut tangents = Some(Vec::new());
        for (_, part) in parts.iter().filter(|(m, _)| pick(*m)) {
            append(&mut mesh, &mut tangents, part);
        }
        mesh.tangents = tangents;
        mesh.validate(&path.display().to_string())?;
        Ok(mesh)
    };
    let mesh = merge(&|_| true)?;
    let mut groups = Vec::new();
    for m in &order {
        let group_mesh = merge(&|x| x == *m)?;
        let group_material = match m.and_then(|i| doc.materials().nth(i)) {
            None => None,
            Some(mat) => Some(material(path, &mat, &images, &mut report)?),
        };
        groups.push(GltfGroup {
            mesh: group_mesh,
            material: group_material,
        });
    }
    // The merged mesh's material: the first textured one (else the first).
    let material = groups
        .iter()
        .filter_map(|g| g.material.as_ref())
        .find(|m| m.albedo.width() > 1 || m.normal.width > 1)
        .or_else(|| groups.iter().find_map(|g| g.material.as_ref()))
        .cloned();
    if groups.len() > 1 {
        report.push(format!(
            "{} materials: drawn as {} objects",
            groups.len(),
            groups.len()
        ));
    }
    Ok(GltfScene {
        mesh,
        material,
        groups,
        tangents_supplied: all_tangents,
        report,
    })
}

/// Appends `part` to `dst`; `tangents` becomes `None` once a part has none.
fn append(dst: &mut Mesh, tangents: &mut Option<Vec<Vec4>>, part: &Mesh) {
    let base = dst.positions.len() as u32;
    let before = dst.uvs.len();
    dst.positions.extend(&part.positions);
    dst.normals.extend(&part.normals);
    dst.uvs.extend(&part.uvs);
    match (&mut dst.uvs1, &part.uvs1) {
        (Some(d), Some(src)) => d.extend(src),
        (Some(d), None) => d.extend(&part.uvs),
        (None, Some(src)) => {
            // Earlier parts read the albedo through their only set.
            let mut all = dst.uvs[..before].to_vec();
            all.extend(src);
            dst.uvs1 = Some(all);
        }
        (None, None) => {}
    }
    match (tangents.as_mut(), &part.tangents) {
        (Some(t), Some(pt)) => t.extend(pt),
        _ => *tangents = None,
    }
    dst.indices.extend(part.indices.iter().map(|i| i + base));
}

fn material(
    path: &Path,
    mat: &gltf::Material,
    images: &[gltf::image::Data],
    report: &mut Vec<String>,
) -> Result<Material> {
    let name = mat.name().unwrap_or("gltf material").to_string();
    let pbr = mat.pbr_metallic_roughness();
    let factor = Vec4::from_array(pbr.base_color_factor());
    let image_of = |tex: gltf::Texture, what: &str| -> Result<DynamicImage> {
        let i = tex.source().index();
        let d = images
            .get(i)
            .ok_or_else(|| bad(path, format!("{what}: image {i} is missing")))?;
        to_dynamic(path, what, d)
    };
    // Base colour: texture (sRGB) times factor (linear), multiplied in linear light.
    let mut albedo = match pbr.base_color_texture() {
        Some(info) => image_of(info.texture(), "baseColorTexture")?.to_rgba8(),
        None => image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 255, 255, 255])),
    };
    if factor != Vec4::ONE {
        for p in albedo.pixels_mut() {
            for c in 0..3 {
                let lin = srgb_to_linear(p.0[c] as f32 / 255.0) * factor[c];
                p.0[c] = (linear_to_srgb(lin.clamp(0.0, 1.0)) * 255.0).round() as u8;
            }
            p.0[3] = ((p.0[3] as f32 / 255.0 * factor.w).clamp(0.0, 1.0) * 255.0).round() as u8;
        }
    }
    // Normal map, OpenGL convention (glTF: +Y up), x and y scaled by `scale`.
    let normal = match mat.normal_texture() {
        Some(nt) => {
            let img = image_of(nt.texture(), "normalTexture")?;
            let mut n = NormalMap::from_image(&img, NormalY::Up, path)?;
            let s = nt.scale();
            if s != 1.0 {
                for t in &mut n.texels {
                    *t = Vec3::new(t.x * s, t.y * s, t.z)
                        .try_normalize()
                        .unwrap_or(Vec3::Z);
                }
            }
            report.push(format!(
                "material {name}: normalTexture (scale {s}), TEXCOORD_{}",
                nt.tex_coord()
            ));
            n
        }
        None => NormalMap::constant(1, 1, Vec3::Z),
    };
    if pbr.base_color_texture().is_some() {
        report.push(format!(
            "material {name}: baseColorTexture × factor {:?}",
            factor.to_array()
        ));
    }
    Ok(Material {
        name,
        albedo,
        normal,
        height: HeightMap::constant(1, 1, 1.0),
        sources: MaterialSources::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal `.gltf` with an embedded buffer: one quad in the XY plane facing +Z, under a
    /// node with `matrix`.
    pub fn quad_gltf(matrix: Option<[f32; 16]>, with_normals: bool) -> String {
        let pos: [[f32; 3]; 4] = [
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
        ];
        let nrm = [[0.0f32, 0.0, 1.0]; 4];
        let uv: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
        let idx: [u16; 6] = [0, 1, 2, 0, 2, 3];
        let mut bytes = Vec::new();
        for p in pos {
            for c in p {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        for p in nrm {
            for c in p {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        for p in uv {
            for c in p {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        for i in idx {
            bytes.extend_from_slice(&i.to_le_bytes());
        }
        let b64 = base64_encode(&bytes);
        let node = match matrix {
            Some(m) => format!(r#"{{"mesh": 0, "matrix": {:?}}}"#, m),
            None => r#"{"mesh": 0}"#.into(),
        };
        let normal_attr = if with_normals { r#", "NORMAL": 1"# } else { "" };
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{node}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0{normal_attr}, "TEXCOORD_0": 2}}, "indices": 3}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
                  {{"buffer": 0, "byteOffset": 96, "byteLength": 32}}, {{"buffer": 0, "byteOffset": 128, "byteLength": 12}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}},
    {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
    {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
            len = bytes.len()
        )
    }

    pub fn base64_encode(data: &[u8]) -> String {
        const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut s = String::new();
        for c in data.chunks(3) {
            let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
            let v = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
            for k in 0..4 {
                if k <= c.len() {
                    s.push(T[(v >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    s.push('=');
                }
            }
        }
        s
    }

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("relief-gltf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn a_rotated_node_turns_the_quad_to_face_up() {
        // -90° about X: the XY quad facing +Z comes to face +Y (like Mesh::quad).
        let r = Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2).to_cols_array();
        let s = load_gltf(&write("rot.gltf", &quad_gltf(Some(r), true))).unwrap();
        for n in &s.mesh.normals {
            assert!((*n - Vec3::Y).length() < 1e-5, "{n}");
        }
        // UVs as given (top-left origin): the far edge (z = -1) is v = 0, as in Mesh::quad.
        let i = s
            .mesh
            .positions
            .iter()
            .position(|p| p.z < -0.5 && p.x < -0.5)
            .unwrap();
        assert!((s.mesh.uvs[i] - Vec2::new(0.0, 0.0)).length() < 1e-6);
        assert!(!s.tangents_supplied && s.mesh.tangents.is_none());
    }

    #[test]
    fn a_non_uniformly_scaled_node_uses_the_normal_matrix() {
        // Scale (1, 4, 1) after a 45° turn about Z: normals follow the inverse transpose, not
        // the matrix itself.
        let m = Mat4::from_scale(Vec3::new(1.0, 4.0, 1.0))
            * Mat4::from_rotation_y(std::f32::consts::FRAC_PI_4);
        let s = load_gltf(&write(
            "scale.gltf",
            &quad_gltf(Some(m.to_cols_array()), true),
        ))
        .unwrap();
        let want = (Mat3::from_mat4(m).inverse().transpose() * Vec3::Z).normalize();
        for n in &s.mesh.normals {
            assert!((*n - want).length() < 1e-5, "{n} vs {want}");
        }
        // And it is perpendicular to the transformed surface.
        let e = s.mesh.positions[1] - s.mesh.positions[0];
        assert!(want.dot(e.normalize()).abs() < 1e-5);
    }

    #[test]
    fn missing_normals_give_flat_ones() {
        let s = load_gltf(&write("flat.gltf", &quad_gltf(None, false))).unwrap();
        assert_eq!(s.mesh.vertex_count(), 6);
        assert!(s
            .mesh
            .normals
            .iter()
            .all(|n| (*n - Vec3::Z).length() < 1e-6));
        assert!(s.report.iter().any(|l| l.contains("flat")));
    }

    #[test]
    fn bad_files_are_named() {
        let e = |name: &str, text: &[u8]| {
            let p = write(name, "");
            std::fs::write(&p, text).unwrap();
            load_gltf(&p).unwrap_err().to_string()
        };
        let msg = e("notgltf.gltf", br#"{"hello": "world"}"#);
        assert!(
            msg.contains("notgltf.gltf") && msg.contains("glTF"),
            "{msg}"
        );
        let msg = e("trunc.glb", b"glTF\x02\x00\x00\x00\xff\x00\x00\x00JSON");
        assert!(msg.contains("trunc.glb"), "{msg}");
        let good = quad_gltf(None, true);
        let missing = good.replace("data:application/octet-stream;base64,", "nothere.bin#");
        let msg = e("missingbuf.gltf", missing.as_bytes());
        assert!(msg.contains("missingbuf.gltf"), "{msg}");
        // Index 9 of 4 vertices: patch the index buffer's last u16 (byte 138..140).
        let mut bytes = Vec::new();
        let b64 = good
            .split("base64,")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let t = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut acc = 0u32;
        let mut bits = 0;
        for c in b64.bytes().filter(|c| *c != b'=') {
            acc = acc << 6 | t.iter().position(|x| *x == c).unwrap() as u32;
            bits += 6;
            if bits >= 8 {
                bits -= 8;
                bytes.push((acc >> bits) as u8);
            }
        }
        bytes[138] = 9;
        let bad_idx = good.replace(b64, &base64_encode(&bytes));
        let msg = e("index.gltf", bad_idx.as_bytes());
        assert!(
            msg.contains("index.gltf") && msg.contains("out of range"),
            "{msg}"
        );
        let msg = load_gltf(Path::new("/nonexistent/x.glb"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("not found"), "{msg}");
    }

    use glam::Mat3;
}
