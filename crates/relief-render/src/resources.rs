//! GPU copies of meshes and materials, uploaded once and drawn every frame.

use crate::error::{RenderError, Result};
use crate::gpu::Gpu;
use crate::mips::{MipFilter, Mipmapper};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use relief_core::half::f32_to_f16;
use relief_core::{mip, Material, Mesh};
use wgpu::util::DeviceExt;

/// One vertex as the shader's `VertexIn` reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Vertex {
    /// Position (model space).
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
    /// Texture coordinate.
    pub uv: [f32; 2],
    /// Tangent and handedness `[T.xyz, w]`.
    pub tangent: [f32; 4],
    /// The albedo's texture coordinate (= `uv` unless the mesh has a second set).
    pub uv1: [f32; 2],
    /// Linear RGBA that multiplies the base colour (a glTF's `COLOR_0`; white without), as
    /// 16-bit unorms: 8 bytes instead of 16, and finer than the 8-bit sRGB albedo it scales.
    pub color: [u16; 4],
}
const _: () = assert!(std::mem::size_of::<Vertex>() == 64);

impl Vertex {
    /// The vertex shader's inputs, locations 0-5.
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![
        0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4, 4 => Float32x2,
        5 => Unorm16x4
    ];
    /// The vertex buffer layout of [`Vertex`].
    pub fn layout() -> wgpu::VertexBufferLayout<'static> {
        wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &Self::ATTRIBUTES,
        }
    }
}

/// A mesh in vertex and index buffers.
pub struct GpuMesh {
    /// The vertex buffer ([`Vertex`]).
    pub vertices: wgpu::Buffer,
    /// The index buffer (u32 triangle list).
    pub indices: wgpu::Buffer,
    /// How many indices it holds.
    pub index_count: u32,
    /// Whether the albedo has its own texture coordinates (`uv1`).
    pub has_uv1: bool,
    /// Model-space bounds, for framing the camera.
    pub bounds: (Vec3, Vec3),
    /// The plane every vertex lies in, with every vertex normal along its normal `n`:
    /// `(n, d)` with `n · p = d` (model space). `None` for any other mesh. A plane's shadow
    /// can only fall on its far side from the light (`crate::shadow`).
    pub plane: Option<(Vec3, f32)>,
    /// Per vertex (a second vertex buffer of `[f32; 3]`): where the vertex moves, in model
    /// units, to lie one texture-coordinate unit of depth below every face it belongs to (the
    /// object shadows' casters are pushed to the bottom of their relief, `crate::shadow`). The
    /// relief under a triangle lies up to the height scale times its model-space length of a
    /// texture unit, `sqrt(area / UV area)` (mesh/surface.wgsl's `k`), below it: every vertex moves by
    /// the most over its connected part of the mesh, along the mean of its faces' normals,
    /// lengthened so that the face most inclined to that mean moves by it too (a mitre: pushed
    /// faces still meet).
    pub shadow_offsets: wgpu::Buffer,
    /// The most of the faces' model lengths of a texture unit (0 without UV area).
    pub uv_length: f32,
}

/// [`GpuMesh::plane`] of `mesh`.
pub fn plane_of(mesh: &Mesh) -> Option<(Vec3, f32)> {
    let n = *mesh.normals.first()?;
    let n = n.try_normalize()?;
    let (lo, hi) = mesh.bounds();
    let tolerance = 1e-5 * (hi - lo).length().max(1e-12);
    let d = n.dot(mesh.positions[0]);
    let flat = mesh
        .normals
        .iter()
        .all(|m| m.normalize_or_zero().dot(n) > 1.0 - 1e-6)
        && mesh
            .positions
            .iter()
            .all(|p| (n.dot(*p) - d).abs() <= tolerance);
    flat.then_some((n, d))
}

/// [`GpuMesh::shadow_offsets`] of `mesh`, and the most texture-unit length among them. A
/// triangle's ratio is capped at 8 times the mesh's overall one, `sqrt(Σ area / Σ UV area)`: a
/// sliver with next to no UV area would otherwise pull its vertices far inside the caster.
pub fn shadow_offsets_of(mesh: &Mesh) -> (Vec<[f32; 3]>, f32) {
    use std::collections::HashMap;
    let (p, u) = (&mesh.positions, &mesh.uvs);
    // Copies of a vertex (split for their normals or UVs, as a cube's corners are) share a
    // position and move together, so that the pushed faces still meet.
    let mut welded: HashMap<[u32; 3], usize> = HashMap::new();
    let at: Vec<usize> = p
        .iter()
        .map(|q| {
            let n = welded.len();
            *welded.entry(q.to_array().map(f32::to_bits)).or_insert(n)
        })
        .collect();
    let faces: Vec<(Vec3, f64, f64)> = mesh
        .indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
            let cross = (p[b] - p[a]).cross(p[c] - p[a]);
            // Facing as the vertex normals do (a mesh's winding need not say which side is out).
            let outward = (mesh.normals[a] + mesh.normals[b] + mesh.normals[c]).dot(cross) >= 0.0;
            let n = if outward { cross } else { -cross }.normalize_or_zero();
            let area = cross.length() as f64 * 0.5;
            let uv_area = ((u[b] - u[a]).perp_dot(u[c] - u[a])).abs() as f64 * 0.5;
            (n, area, uv_area)
        })
        .collect();
    let (area, uv_area) = faces
        .iter()
        .fold((0.0, 0.0), |(a, b), (_, x, y)| (a + x, b + y));
    if uv_area <= 0.0 {
        return (vec![[0.0; 3]; p.len()], 0.0);
    }
    let cap = 8.0 * (area / uv_area).sqrt();
    // The most over each connected part of the mesh, not each face's own: a traced point lies
    // along the view ray from its fragment, below other faces than its own at grazing views
    // (on a sphere, toward the pole, where the faces' lengths shrink). Parts apart (a box
    // above a floor in one file) keep their own.
    let positions = welded.len();
    let mut part: Vec<usize> = (0..positions).collect();
    fn root(part: &mut [usize], mut i: usize) -> usize {
        while part[i] != i {
            part[i] = part[part[i]];
            i = part[i];
        }
        i
    }
    for t in mesh.indices.chunks_exact(3) {
        let r = root(&mut part, at[t[0] as usize]);
        for &i in &t[1..] {
            let q = root(&mut part, at[i as usize]);
            part[q] = r;
        }
    }
    let mut part_length = vec![0.0f32; positions];
    for (t, &(_, area, uv_area)) in mesh.indices.chunks_exact(3).zip(&faces) {
        let k = if uv_area > 0.0 {
            (area / uv_area).sqrt().min(cap)
        } else {
            cap
        } as f32;
        let r = root(&mut part, at[t[0] as usize]);
        part_length[r] = part_length[r].max(k);
    }
    let mut sum = vec![Vec3::ZERO; positions];
    let mut normals: Vec<Vec<Vec3>> = vec![Vec::new(); positions];
    for (t, &(n, _, _)) in mesh.indices.chunks_exact(3).zip(&faces) {
        for c in 0..3 {
            // Weighted by the triangle's angle at the vertex, so that how a face is split into
            // triangles does not matter (a cube's corner: 90° of each face).
            let [a, b, d] = [t[c], t[(c + 1) % 3], t[(c + 2) % 3]].map(|i| p[i as usize]);
            let angle = (b - a).angle_between(d - a);
            let w = at[t[c] as usize];
            if angle.is_finite() && n != Vec3::ZERO {
                sum[w] += n * angle;
                normals[w].push(n);
            }
        }
    }
    // Along the mean of the faces' normals, as far as moves the face most inclined to it by the
    // depth (a mitre: a cube's corner goes √3 along its diagonal, each face by the depth).
    let offsets: Vec<[f32; 3]> = (0..p.len())
        .map(|i| {
            let w = at[i];
            let m = sum[w].normalize_or_zero();
            let least = normals[w].iter().map(|n| n.dot(m)).fold(1.0f32, f32::min);
            let length = part_length[root(&mut part, w)];
            (m * length / least.max(0.25)).to_array()
        })
        .collect();
    (offsets, part_length.iter().copied().fold(0.0, f32::max))
}

impl GpuMesh {
    /// Uploads a validated mesh that has tangents. `what` names it in errors.
    pub fn new(gpu: &Gpu, mesh: &Mesh, what: &str) -> Result<GpuMesh> {
        mesh.validate(what)?;
        gpu.guarded(&format!("uploading mesh {what}"), || {
            Self::upload(gpu, mesh, what)
        })
    }

    fn upload(gpu: &Gpu, mesh: &Mesh, what: &str) -> Result<GpuMesh> {
        let tangents = mesh
            .tangents
            .as_ref()
            .ok_or_else(|| RenderError::NoTangents { what: what.into() })?;
        let vertices: Vec<Vertex> = (0..mesh.vertex_count())
            .map(|i| Vertex {
                position: mesh.positions[i].to_array(),
                normal: mesh.normals[i].to_array(),
                uv: mesh.uvs[i].to_array(),
                tangent: tangents[i].to_array(),
                uv1: mesh.uvs1.as_ref().map_or(mesh.uvs[i], |u| u[i]).to_array(),
                color: mesh.colors.as_ref().map_or([u16::MAX; 4], |c| {
                    c[i].to_array()
                        .map(|x| (x.clamp(0.0, 1.0) * 65535.0).round() as u16)
                }),
            })
            .collect();
        let device = &gpu.device;
        let (offsets, uv_length) = shadow_offsets_of(mesh);
        Ok(GpuMesh {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("relief vertices"),
                contents: bytemuck::cast_slice(&vertices),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("relief indices"),
                contents: bytemuck::cast_slice(&mesh.indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            index_count: mesh.indices.len() as u32,
            has_uv1: mesh.uvs1.is_some(),
            bounds: mesh.bounds(),
            plane: plane_of(mesh),
            uv_length,
            shadow_offsets: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("relief shadow caster offsets"),
                contents: bytemuck::cast_slice(&offsets),
                usage: wgpu::BufferUsages::VERTEX,
            }),
        })
    }
}

/// A material's three maps as mipmapped textures: albedo sRGB (the sampler linearises it), normal
/// and height linear. Mip chains are drawn on the GPU when it loads ([`crate::mips`]) with the
/// right filter for each kind of data; [`relief_core::mip`] is their CPU reference.
pub struct GpuMaterial {
    /// The albedo (sRGB, mipmapped).
    pub albedo: wgpu::TextureView,
    /// The normal map (linear half floats, mipmapped).
    pub normal: wgpu::TextureView,
    /// The height map (linear, mipmapped).
    pub height: wgpu::TextureView,
    /// The exact tracer's fields, one per mip level, with their pyramids
    /// ([`relief_core::field::field_atlas`]): the corner heights of every bilinear cell at
    /// level 0, bounding planes over its cells above. Built when the material loads
    /// ([`GpuMaterial::new`]) or when a technique first reads them
    /// ([`GpuMaterial::deferred`], [`GpuMaterial::ensure_exact_fields`]).
    fields: std::sync::OnceLock<ExactFields>,
    /// Until the fields are built: the heights to build them from.
    pending_heights: std::sync::Mutex<Option<relief_core::HeightMap>>,
    /// A 1×1 atlas bound in the fields' place until they are built (nothing reads it).
    placeholder: (wgpu::Texture, wgpu::TextureView),
    /// The ambient occlusion map ([`relief_core::Material::occlusion`]; 1×1 white without one).
    pub occlusion: wgpu::TextureView,
    /// Whether the material has an ambient occlusion map (pipelines without one skip it).
    pub has_occlusion: bool,
    /// GGX's roughness and metalness maps ([`relief_core::Material::roughness`],
    /// [`relief_core::Material::metallic`]; 1×1 white without them: the factor alone).
    pub roughness: wgpu::TextureView,
    /// The metalness map (see `roughness`).
    pub metallic: wgpu::TextureView,
    /// Its own GGX (roughness, metallic) factors (a glTF's); `None`: the scene's.
    pub pbr_factors: Option<[f32; 2]>,
    /// The emission's factor ([`relief_core::Material::emission`]; `None`: it emits nothing,
    /// and pipelines skip it) and its map (1×1 white without one).
    pub emission: Option<[f32; 3]>,
    /// The emission map (sRGB; see `emission`).
    pub emissive: wgpu::TextureView,
    /// The height map's (minimum, maximum).
    pub height_range: (f32, f32),
    /// The albedo's size in texels.
    pub size: (u32, u32),
    /// The height map's size (the exact fields' pyramids are padded:
    /// `relief_core::mip::exact_pyramid_size`).
    pub height_size: (u32, u32),
    /// Wall time of building the mip chains on the GPU, in milliseconds (submit to
    /// completion).
    pub mip_ms: f64,
    /// The maps whose mip chain came from the CPU reference because the adapter cannot render
    /// their format (empty on Vulkan and Metal).
    pub cpu_chains: Vec<&'static str>,
    /// The textures behind the views (for reading mip levels back in tests).
    pub textures: MaterialTextures,
    /// The normal map holds X and Y only (BC5 from a texture file; the shader's `NORMAL_RG`).
    pub normal_rg: bool,
    /// The normal map is 8-bit RGBA (from an 8-bit file; the shader's `NORMAL_UNORM8`).
    pub normal_unorm8: bool,
    /// The maps uploaded as a texture file gave them, block-compressed (`albedo bc7`, ...).
    pub native: Vec<String>,
    /// Unique per material load (renderers cache bind groups by it).
    pub id: u64,
    /// Alpha, sidedness and lighting ([`relief_core::Material::surface`]).
    pub surface: relief_core::SurfaceMode,
}

/// The textures of a [`GpuMaterial`].
pub struct MaterialTextures {
    /// The albedo texture.
    pub albedo: wgpu::Texture,
    /// The normal map texture.
    pub normal: wgpu::Texture,
    /// The height map texture.
    pub height: wgpu::Texture,
    /// The ambient occlusion map.
    pub occlusion: wgpu::Texture,
    /// The roughness map.
    pub roughness: wgpu::Texture,
    /// The metalness map.
    pub metallic: wgpu::Texture,
    /// The emission map.
    pub emissive: wgpu::Texture,
}

/// Bytes of a `w`×`h` texture of `texel` bytes with `levels` mip levels (each level halves,
/// rounding down, to at least 1).
fn chain_bytes(w: u32, h: u32, levels: u32, texel: u64) -> u64 {
    (0..levels)
        .map(|l| ((w >> l).max(1) as u64) * ((h >> l).max(1) as u64) * texel)
        .sum()
}

impl MaterialTextures {
    /// GPU memory of the textures with all their mip levels, from their descriptors (the exact
    /// fields apart: [`GpuMaterial::bytes`]).
    pub fn bytes(&self) -> u64 {
        [
            &self.albedo,
            &self.normal,
            &self.height,
            &self.occlusion,
            &self.roughness,
            &self.metallic,
            &self.emissive,
        ]
        .iter()
        .map(|t| texture_bytes(t))
        .sum()
    }

    /// Each texture's name, format and bytes with its mips (for `relief render -v`), the
    /// one-texel stand-ins for absent maps left out.
    pub fn split(&self) -> Vec<(&'static str, wgpu::TextureFormat, u64)> {
        [
            ("albedo", &self.albedo),
            ("normals", &self.normal),
            ("heights", &self.height),
            ("occlusion", &self.occlusion),
            ("roughness", &self.roughness),
            ("metalness", &self.metallic),
            ("emission", &self.emissive),
        ]
        .into_iter()
        .filter(|(_, t)| t.width() * t.height() > 1)
        .map(|(name, t)| (name, t.format(), texture_bytes(t)))
        .collect()
    }
}

/// A texture's bytes with all its mip levels, from its descriptor.
pub fn texture_bytes(t: &wgpu::Texture) -> u64 {
    let block = t.format().block_copy_size(None).unwrap_or(0) as u64;
    // Per block of texels (one texel for the uncompressed formats, 4×4 for BC).
    let (bw, bh) = t.format().block_dimensions();
    (0..t.mip_level_count())
        .map(|l| {
            let (w, h) = ((t.width() >> l).max(1), (t.height() >> l).max(1));
            w.div_ceil(bw) as u64 * h.div_ceil(bh) as u64 * block
        })
        .sum()
}

/// A map's block-compressed levels ([`relief_core::material::NativeMaps`]) if the device can
/// sample them as they are and they hold this map: its size, a whole chain, sides a multiple
/// of 4 (WebGPU's rule for block-compressed textures).
fn native_map<'a>(
    gpu: &Gpu,
    t: Option<&'a relief_core::texfile::Texture>,
    (w, h): (u32, u32),
) -> Option<&'a relief_core::texfile::Texture> {
    t.filter(|t| {
        gpu.has_bc()
            && (t.width, t.height) == (w, h)
            && w % 4 == 0
            && h % 4 == 0
            && t.levels.len() == mip::level_count(w, h) as usize
    })
}

/// Uploads block-compressed levels as they are (no mip chain is drawn: the file has it).
fn upload_blocks(gpu: &Gpu, label: &str, t: &relief_core::texfile::Texture) -> wgpu::Texture {
    use relief_core::texfile::Codec;
    let format = match (t.codec, t.srgb) {
        (Codec::Bc7, true) => wgpu::TextureFormat::Bc7RgbaUnormSrgb,
        (Codec::Bc7, false) => wgpu::TextureFormat::Bc7RgbaUnorm,
        (Codec::Bc1, true) => wgpu::TextureFormat::Bc1RgbaUnormSrgb,
        (Codec::Bc1, false) => wgpu::TextureFormat::Bc1RgbaUnorm,
        (Codec::Bc5, _) => wgpu::TextureFormat::Bc5RgUnorm,
        (Codec::Bc4, _) => wgpu::TextureFormat::Bc4RUnorm,
        (c, _) => unreachable!("{c} is not a block codec"),
    };
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: t.width,
            height: t.height,
            depth_or_array_layers: 1,
        },
        mip_level_count: t.levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let unit = t.codec.unit_bytes() as u32;
    for (k, level) in t.levels.iter().enumerate() {
        let (w, h) = t.level_size(k);
        let (bw, bh) = (w.div_ceil(4), h.div_ceil(4));
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: k as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            level,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(bw * unit),
                rows_per_image: Some(bh),
            },
            // The level's physical size: whole blocks.
            wgpu::Extent3d {
                width: bw * 4,
                height: bh * 4,
                depth_or_array_layers: 1,
            },
        );
    }
    texture
}

/// GPU memory a material's textures take, from its map sizes alone (before anything is
/// created): albedo and emission RGBA8, normals RGBA16F (RGBA8 from an 8-bit file) and heights
/// R16F with full mip chains, and the exact tracer's atlas of fields, RGBA16Uint
/// ([`relief_core::field::atlas_layout`]).
pub fn material_bytes(material: &Material) -> u64 {
    let (aw, ah) = material.albedo.dimensions();
    let (nw, nh) = (material.normal.width, material.normal.height);
    let (hw, hh) = (material.height.width, material.height.height);
    let ((sw, sh), _) = relief_core::field::atlas_layout(hw, hh);
    let levels = mip::level_count;
    // The one-channel maps (R16F), or their one white texel.
    let one_channel: u64 = [&material.occlusion, &material.roughness, &material.metallic]
        .iter()
        .map(|m| {
            let (w, h) = m.as_ref().map_or((1, 1), |o| (o.width, o.height));
            chain_bytes(w, h, levels(w, h), 2)
        })
        .sum();
    let (ew, eh) = material
        .emission
        .as_ref()
        .and_then(|e| e.map.as_ref())
        .map_or((1, 1), |m| m.dimensions());
    chain_bytes(aw, ah, levels(aw, ah), 4)
        + chain_bytes(ew, eh, levels(ew, eh), 4)
        + chain_bytes(
            nw,
            nh,
            levels(nw, nh),
            if material.sources.normal_8bit { 4 } else { 8 },
        )
        + chain_bytes(hw, hh, levels(hw, hh), 2)
        + chain_bytes(sw, sh, 1, 8)
        + one_channel
}

/// The format of a one-channel linear map (heights, ambient occlusion, roughness, metalness):
/// R16Unorm where the device has 16-bit unorm formats, which holds a 16-bit file's values
/// exactly (and an 8-bit one's: `k / 255 = 257 k / 65535`), every step 2^-16 apart; else
/// R16Float, whose steps near 1 are 2^-11 (32 of a 16-bit file's values to each).
pub fn linear_format(gpu: &Gpu) -> wgpu::TextureFormat {
    if gpu
        .device
        .features()
        .contains(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM)
    {
        wgpu::TextureFormat::R16Unorm
    } else {
        wgpu::TextureFormat::R16Float
    }
}

/// A one-channel linear map in [`linear_format`]: level 0 alone, its chain to be drawn on the
/// GPU (`gpu_chain`), or the CPU reference's mean chain where the adapter cannot render the
/// format.
fn upload_linear(
    gpu: &Gpu,
    label: &str,
    map: &relief_core::HeightMap,
    gpu_chain: bool,
) -> wgpu::Texture {
    let (w, h) = (map.width, map.height);
    let format = linear_format(gpu);
    let encode = |data: &[f32]| -> Vec<u8> {
        if format == wgpu::TextureFormat::R16Unorm {
            encode_par(data, |&c| {
                ((c.clamp(0.0, 1.0) * 65535.0).round() as u16).to_le_bytes()
            })
        } else {
            f16_texels(data)
        }
    };
    if gpu_chain {
        upload_encoded(gpu, label, format, &map.data, (w, h), encode)
    } else {
        let chain: Vec<_> = mip::height_chain(&map.data, w, h)
            .into_iter()
            .map(|(d, w, h)| (encode(&d), w, h))
            .collect();
        upload(gpu, label, format, &chain, 1)
    }
}

/// GGX's directional-albedo table ([`relief_core::brdf::dfg_table`]) as an Rg16Float texture
/// (filterable everywhere; half floats keep its 1e-3 accuracy), for the ambient light's
/// specular part; `None`: one texel of zeros, bound until a scene draws GGX (the table takes
/// about 0.1 s to integrate, which a Blinn-Phong process need not spend).
pub(crate) fn dfg_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    table: Option<&[[f32; 2]]>,
) -> wgpu::Texture {
    use wgpu::util::DeviceExt;
    let n = table.map_or(1, |_| relief_core::brdf::DFG_SIZE as u32);
    let bytes = f16_bytes(table.unwrap_or(&[[0.0; 2]]).iter().flatten().copied());
    device.create_texture_with_data(
        queue,
        &wgpu::TextureDescriptor {
            label: Some("relief GGX directional albedo"),
            size: wgpu::Extent3d {
                width: n,
                height: n,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rg16Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        &bytes,
    )
}

/// Format of the normal map: xyz = unit direction, w = length of the mean normal.
pub const NORMAL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

fn check_size(gpu: &Gpu, what: &str, w: u32, h: u32) -> Result<()> {
    let max = gpu.max_texture_size();
    if w > max || h > max {
        return Err(RenderError::TextureTooLarge {
            what: what.into(),
            width: w,
            height: h,
            max,
        });
    }
    Ok(())
}

pub(crate) fn f16_bytes(v: impl Iterator<Item = f32>) -> Vec<u8> {
    v.flat_map(|c| f32_to_f16(c).to_le_bytes()).collect()
}

/// `items` encoded `B` bytes each by `encode` into one buffer, split over the cores: a 4096²
/// map's texels are 16 M conversions, and the iterator chains above took a tenth of a 4096²
/// set's load on lavapipe's machine (one core, and a reallocation per growth).
fn encode_par<T: Sync, const B: usize>(
    items: &[T],
    encode: impl Fn(&T) -> [u8; B] + Sync,
) -> Vec<u8> {
    let mut out = vec![0u8; items.len() * B];
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let per = items.len().div_ceil(threads).max(1 << 14);
    std::thread::scope(|scope| {
        for (dst, src) in out.chunks_mut(per * B).zip(items.chunks(per)) {
            let encode = &encode;
            scope.spawn(move || {
                for (d, item) in dst.chunks_exact_mut(B).zip(src) {
                    d.copy_from_slice(&encode(item));
                }
            });
        }
    });
    out
}

/// A one-channel map's texels as R16Float.
fn f16_texels(data: &[f32]) -> Vec<u8> {
    encode_par(data, |&c| f32_to_f16(c).to_le_bytes())
}

/// Normals (unit, length 1) as Rgba16Float.
fn f16_normals(texels: &[glam::Vec3]) -> Vec<u8> {
    encode_par(texels, |n| {
        let [a, b] = f32_to_f16(n.x).to_le_bytes();
        let [c, d] = f32_to_f16(n.y).to_le_bytes();
        let [e, f] = f32_to_f16(n.z).to_le_bytes();
        let [g, h] = f32_to_f16(1.0).to_le_bytes();
        [a, b, c, d, e, f, g, h]
    })
}

/// Creates a texture with `mip_count` levels and uploads the first `levels.len()` of them
/// (`levels[i]` holds tightly packed rows); the rest are drawn on the GPU.
fn upload<B: AsRef<[u8]>>(
    gpu: &Gpu,
    label: &str,
    format: wgpu::TextureFormat,
    levels: &[(B, u32, u32)],
    mip_count: u32,
) -> wgpu::Texture {
    let (w, h) = (levels[0].1, levels[0].2);
    let texture = map_texture(gpu, label, format, (w, h), mip_count, levels.len() as u32);
    let bpp = format.block_copy_size(None).unwrap_or(4);
    let mut pending = 0;
    for (level, (data, lw, lh)) in levels.iter().enumerate() {
        debug_assert_eq!(
            data.as_ref().len(),
            (lw * lh * bpp) as usize,
            "{label} level {level}"
        );
        let rows = Rows {
            mip_level: level as u32,
            origin: (0, 0),
            width: *lw,
            bytes_per_row: lw * bpp,
        };
        write_rows(
            &gpu.device,
            &gpu.queue,
            &texture,
            &rows,
            data.as_ref(),
            &mut pending,
        );
    }
    if pending > 8 << 20 {
        flush(&gpu.device, &gpu.queue, &mut pending);
    }
    texture
}

/// A map's texture: `mip_count` levels of which the first `given` are uploaded, the rest drawn
/// on the GPU (it is then a render target).
fn map_texture(
    gpu: &Gpu,
    label: &str,
    format: wgpu::TextureFormat,
    (w, h): (u32, u32),
    mip_count: u32,
    given: u32,
) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: mip_count.max(given),
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::COPY_SRC
            | if gpu.renders_into(format) && mip_count > given {
                wgpu::TextureUsages::RENDER_ATTACHMENT
            } else {
                wgpu::TextureUsages::empty()
            },
        view_formats: &[],
    })
}

/// As [`upload`] for level 0 alone, its chain drawn on the GPU, encoded from `texels` (`w` a
/// row) a band of rows at a time, each written as it is encoded: no encoding of the whole map
/// is held (a 4096² normal map's half floats are 128 MiB).
fn upload_encoded<T: Sync>(
    gpu: &Gpu,
    label: &str,
    format: wgpu::TextureFormat,
    texels: &[T],
    (w, h): (u32, u32),
    encode: impl Fn(&[T]) -> Vec<u8>,
) -> wgpu::Texture {
    let texture = map_texture(gpu, label, format, (w, h), mip::level_count(w, h), 1);
    let bpp = format.block_copy_size(None).unwrap_or(4);
    let band_rows = (WRITE_BAND / (w * bpp) as usize).max(1);
    let mut pending = 0;
    for (i, band) in texels.chunks(band_rows * w as usize).enumerate() {
        let rows = Rows {
            mip_level: 0,
            origin: (0, (i * band_rows) as u32),
            width: w,
            bytes_per_row: w * bpp,
        };
        let bytes = encode(band);
        debug_assert_eq!(bytes.len(), band.len() * bpp as usize, "{label}");
        write_rows(
            &gpu.device,
            &gpu.queue,
            &texture,
            &rows,
            &bytes,
            &mut pending,
        );
    }
    debug_assert_eq!(texels.len(), (w * h) as usize);
    if pending > 8 << 20 {
        flush(&gpu.device, &gpu.queue, &mut pending);
    }
    texture
}

/// An empty atlas texture of `size` for the exact tracer's fields
/// ([`relief_core::field::atlas_layout`]).
fn atlas_texture(device: &wgpu::Device, (width, height): (u32, u32)) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("relief exact fields"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: FIELD_FORMAT,
        usage: wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Where [`write_rows`] writes: a mip level, the corner, the width in texels and the bytes a
/// row of the data holds.
struct Rows {
    mip_level: u32,
    origin: (u32, u32),
    width: u32,
    bytes_per_row: u32,
}

/// The most bytes one `write_texture` call of [`write_rows`] stages.
const WRITE_BAND: usize = 16 << 20;

/// Writes `data` (whole rows of `at.bytes_per_row`) into `texture` at `at`, in bands of about
/// [`WRITE_BAND`] bytes, and whenever 64 MiB are pending flushes the queue and waits
/// ([`flush`]): wgpu holds each write's staging copy until a submit completes, so written in
/// one go and flushed once a 4096² map took twice its size while loading (the exact fields'
/// atlas, 288 MiB, was the load's peak).
fn write_rows(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    at: &Rows,
    data: &[u8],
    pending: &mut usize,
) {
    let row = at.bytes_per_row as usize;
    let band = (WRITE_BAND / row.max(1)).max(1);
    for (i, chunk) in data.chunks(band * row).enumerate() {
        let rows = (chunk.len() / row) as u32;
        if rows == 0 {
            continue;
        }
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: at.mip_level,
                origin: wgpu::Origin3d {
                    x: at.origin.0,
                    y: at.origin.1 + (i * band) as u32,
                    z: 0,
                },
                aspect: wgpu::TextureAspect::All,
            },
            chunk,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(at.bytes_per_row),
                rows_per_image: Some(rows),
            },
            wgpu::Extent3d {
                width: at.width,
                height: rows,
                depth_or_array_layers: 1,
            },
        );
        *pending += chunk.len();
        if *pending >= 64 << 20 {
            flush(device, queue, pending);
        }
    }
}

/// Submits the queue's pending writes and waits for them, freeing their staging copies.
fn flush(device: &wgpu::Device, queue: &wgpu::Queue, pending: &mut usize) {
    queue.submit([]);
    let _ = device.poll(wgpu::PollType::wait_indefinitely());
    *pending = 0;
}

/// Writes one rectangle of the atlas ([`relief_core::field::AtlasPart`]) into `texture`
/// ([`write_rows`]).
fn write_atlas_part(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    part: &relief_core::field::AtlasPart<'_>,
    pending: &mut usize,
) {
    let at = Rows {
        mip_level: 0,
        origin: part.origin,
        width: part.width,
        bytes_per_row: part.width * 8,
    };
    write_rows(
        device,
        queue,
        texture,
        &at,
        bytemuck::cast_slice(part.texels),
        pending,
    );
}

/// Uploads an atlas held in memory ([`relief_core::field::FieldAtlas`]).
fn upload_atlas(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    atlas: &relief_core::field::FieldAtlas,
) -> wgpu::Texture {
    let texture = atlas_texture(device, (atlas.width, atlas.height));
    let part = relief_core::field::AtlasPart {
        origin: (0, 0),
        width: atlas.width,
        texels: &atlas.texels,
    };
    write_atlas_part(device, queue, &texture, &part, &mut 0);
    texture
}

/// The exact tracer's atlas format: 16-bit heights and bounds, 8 bytes an entry
/// ([`relief_core::field`]).
pub const FIELD_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Uint;

/// A material's exact fields on the GPU ([`GpuMaterial::exact_fields`]).
pub struct ExactFields {
    /// The atlas ([`relief_core::field::field_atlas`]).
    pub texture: wgpu::Texture,
    /// Its view.
    pub view: wgpu::TextureView,
    /// Wall time of building it on the CPU and handing it to the queue (the upload's copy), in
    /// milliseconds.
    pub ms: f64,
}

impl ExactFields {
    fn build(device: &wgpu::Device, queue: &wgpu::Queue, height: &relief_core::HeightMap) -> Self {
        let start = std::time::Instant::now();
        // Each part of the atlas goes up as it is built: the CPU never holds the whole.
        let fields = relief_core::field::exact_fields(height);
        let (size, _) = relief_core::field::atlas_layout(height.width, height.height);
        let texture = atlas_texture(device, size);
        let mut pending = 0;
        relief_core::field::field_atlas_parts(&fields, |part| {
            write_atlas_part(device, queue, &texture, &part, &mut pending)
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        ExactFields {
            texture,
            view,
            ms: start.elapsed().as_secs_f64() * 1e3,
        }
    }
}

impl GpuMaterial {
    /// Uploads a material and builds its mip chains and exact fields. A device that runs out of
    /// memory on the way is reported as an error naming the material and its size, rather than
    /// wgpu's default of a panic.
    pub fn new(gpu: &Gpu, material: &Material) -> Result<GpuMaterial> {
        Self::with_uploads(gpu, material, true, true)
    }

    /// As [`GpuMaterial::new`], but the exact fields (18 bytes per height texel, and most of
    /// the load's time) are built only when a technique first reads them: the renderer builds
    /// them before such a draw ([`GpuMaterial::ensure_exact_fields`]). For callers that may
    /// never draw `exact`, exact shadows or height-field occlusion (`--technique normal`).
    pub fn deferred(gpu: &Gpu, material: &Material) -> Result<GpuMaterial> {
        Self::with_uploads(gpu, material, false, true)
    }

    /// As [`GpuMaterial::new`] or [`GpuMaterial::deferred`] (`fields`), but with a one-texel
    /// height texture in place of the map when `height_map` is false: for callers that draw
    /// only shadings that do not sample it ([`crate::Shading::reads_height_map`]); the exact
    /// fields are still built from the whole map. 2 bytes a texel with mips saved (43 MiB at
    /// 4096²).
    pub fn with_uploads(
        gpu: &Gpu,
        material: &Material,
        fields: bool,
        height_map: bool,
    ) -> Result<GpuMaterial> {
        material.validate()?;
        gpu.guarded(&format!("uploading material {}", material.name), || {
            gpu.catch_out_of_memory(|| Self::build(gpu, material, fields, height_map))
                .map_err(|detail| RenderError::OutOfMemory {
                    what: format!("material {}", material.name),
                    mib: material_bytes(material) as f64 / (1024.0 * 1024.0),
                    detail,
                })?
        })
    }

    /// The exact fields, if built.
    pub fn exact_fields(&self) -> Option<&ExactFields> {
        self.fields.get()
    }

    /// The exact fields, built now if they were not (on the CPU, then uploaded through `queue`).
    pub fn ensure_exact_fields(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> &ExactFields {
        self.fields.get_or_init(|| {
            let heights = self
                .pending_heights
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .take()
                .expect("a material without fields keeps its heights until they are built");
            ExactFields::build(device, queue, &heights)
        })
    }

    /// What the shader binds as the exact fields: the atlas, or a 1×1 placeholder before it is
    /// built.
    pub fn fields_view(&self) -> &wgpu::TextureView {
        self.fields.get().map_or(&self.placeholder.1, |f| &f.view)
    }

    /// GPU memory of the material's textures with all their mip levels, the exact fields'
    /// (or their placeholder's) included, from their descriptors.
    pub fn bytes(&self) -> u64 {
        let fields = self
            .fields
            .get()
            .map_or(&self.placeholder.0, |f| &f.texture);
        self.textures.bytes() + texture_bytes(fields)
    }

    fn build(
        gpu: &Gpu,
        material: &Material,
        build_fields: bool,
        height_map: bool,
    ) -> Result<GpuMaterial> {
        let (aw, ah) = material.albedo.dimensions();
        let (nw, nh) = (material.normal.width, material.normal.height);
        let (hw, hh) = (material.height.width, material.height.height);
        // Height before normal: a normal map derived from an oversized height map is reported
        // as the height map's fault.
        check_size(gpu, &material.describe("albedo"), aw, ah)?;
        check_size(gpu, &material.describe("height map"), hw, hh)?;
        check_size(gpu, &material.describe("normal map"), nw, nh)?;

        let ((sw, sh), _) = relief_core::field::atlas_layout(hw, hh);
        check_size(
            gpu,
            &format!("{}'s exact fields", material.describe("height map")),
            sw,
            sh,
        )?;
        // The exact tracer's fields and their pyramids (relief_core::field), built on the CPU:
        // each coarse entry's bound is a plane fitted over all of its texels, which is no 2×2
        // mip filter. Built before the other maps go up, so that its passing buffers are not
        // held beside those textures too (on a software adapter the device's memory is the
        // process's: at 4096² this lowered the load's peak by about 0.2 GB).
        let fields = std::sync::OnceLock::new();
        let mut pending_heights = None;
        if build_fields {
            let _ = fields.set(ExactFields::build(
                &gpu.device,
                &gpu.queue,
                &material.height,
            ));
        } else {
            pending_heights = Some(material.height.clone());
        }

        // Level 0 of every map is uploaded and its mip chain drawn on the GPU (mips.wgsl), with
        // the filter each kind of data needs; where the adapter cannot render a format (GL
        // downlevel), that chain comes from the CPU reference (relief_core::mip) instead.
        let levels = |w: u32, h: u32| mip::level_count(w, h);
        use wgpu::TextureFormat as F;
        let mut gpu_chains: Vec<(&wgpu::Texture, MipFilter)> = Vec::new();
        // Whether the adapter can draw a map's chain; the maps it cannot are listed for
        // `relief render -v`.
        let mut cpu_chains = Vec::new();
        let mut on_gpu = |what: &'static str, format: F| {
            // GL's downlevel rules refuse rendering into some float formats: where the device
            // cannot, that map's mips are built on the CPU instead.
            let ok = gpu.renders_into(format);
            if !ok {
                cpu_chains.push(what);
            }
            ok
        };
        // An sRGB colour map (the albedo, the emission map), its mips averaged in linear light.
        let mut colour = |what: &'static str, img: &relief_core::image::RgbaImage| {
            let (w, h) = img.dimensions();
            if on_gpu(what, F::Rgba8UnormSrgb) {
                upload(
                    gpu,
                    what,
                    F::Rgba8UnormSrgb,
                    &[(img.as_raw().as_slice(), w, h)],
                    levels(w, h),
                )
            } else {
                upload(
                    gpu,
                    what,
                    F::Rgba8UnormSrgb,
                    &mip::srgb_chain(img.as_raw(), w, h),
                    1,
                )
            }
        };
        // A BC albedo or normal map from a texture file goes up as it is, where it can.
        let mut native = Vec::new();
        let albedo = match native_map(gpu, material.native.albedo.as_deref(), (aw, ah)) {
            Some(t) => {
                native.push(format!("albedo {}", t.codec));
                upload_blocks(gpu, "albedo", t)
            }
            None => colour("albedo", &material.albedo),
        };
        let native_normal = native_map(gpu, material.native.normal.as_deref(), (nw, nh));
        // The emission map, or one white texel (the factor alone, or nothing: EMISSIVE off).
        let white_rgba =
            relief_core::image::RgbaImage::from_pixel(1, 1, relief_core::image::Rgba([255; 4]));
        let emission_map = material
            .emission
            .as_ref()
            .and_then(|e| e.map.as_ref())
            .unwrap_or(&white_rgba);
        let (ew, eh) = emission_map.dimensions();
        check_size(gpu, &material.describe("emission map"), ew, eh)?;
        let emissive = colour("emission map", emission_map);
        // Normals are decoded on the CPU (`rgb * 2 - 1`, Y convention, RG reconstruction) and
        // stored as floats: a flat map is exactly (0, 0, 1), which 8-bit `rgb * 2 - 1` cannot
        // represent (128 decodes to +1/255). Alpha is the length of the mean normal (1 at level
        // 0), lower in the mips where normals disagree (Toksvig's input).
        // A normal map read from an 8-bit file is stored in 8 bits (NORMAL_UNORM8: `dir · ½ + ½`
        // and the length), half the bytes of the floats, and its level 0 is the file's values
        // again: `c / 255 · 2 − 1` encodes back to `c` (before normalising, which moves it
        // by under half a step).
        let normal_unorm8 = native_normal.is_none() && material.sources.normal_8bit;
        let unorm = |v: f32| ((v * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0).round() as u8;
        let normal = if let Some(t) = native_normal {
            // X and Y: the shader rebuilds Z (NORMAL_RG), and Toksvig sees unit normals.
            native.push(format!("normal map {}", t.codec));
            upload_blocks(gpu, "relief normal map", t)
        } else if normal_unorm8 && on_gpu("normal map", F::Rgba8Unorm) {
            upload_encoded(
                gpu,
                "relief normal map",
                F::Rgba8Unorm,
                &material.normal.texels,
                (nw, nh),
                |band| encode_par(band, |n| [unorm(n.x), unorm(n.y), unorm(n.z), 255]),
            )
        } else if normal_unorm8 {
            let chain: Vec<_> = mip::normal_chain(&material.normal.texels, nw, nh)
                .into_iter()
                .map(|(d, l, w, h)| {
                    let bytes = d.iter().zip(&l).flat_map(|(n, l)| {
                        [
                            unorm(n.x),
                            unorm(n.y),
                            unorm(n.z),
                            (l.clamp(0.0, 1.0) * 255.0).round() as u8,
                        ]
                    });
                    (bytes.collect::<Vec<u8>>(), w, h)
                })
                .collect();
            upload(gpu, "relief normal map", F::Rgba8Unorm, &chain, 1)
        } else if on_gpu("normal map", NORMAL_FORMAT) {
            upload_encoded(
                gpu,
                "relief normal map",
                NORMAL_FORMAT,
                &material.normal.texels,
                (nw, nh),
                f16_normals,
            )
        } else {
            let chain: Vec<_> = mip::normal_chain(&material.normal.texels, nw, nh)
                .into_iter()
                .map(|(d, l, w, h)| {
                    (
                        f16_bytes(d.iter().zip(&l).flat_map(|(n, l)| [n.x, n.y, n.z, *l])),
                        w,
                        h,
                    )
                })
                .collect();
            upload(gpu, "relief normal map", NORMAL_FORMAT, &chain, 1)
        };
        // The ambient occlusion map as the height map is stored (linear, one channel, mean
        // mips), or one white texel.
        let has_occlusion = material.occlusion.is_some();
        let white = relief_core::HeightMap::constant(1, 1, 1.0);
        let occ = material.occlusion.as_ref().unwrap_or(&white);
        check_size(
            gpu,
            &material.describe("ambient occlusion map"),
            occ.width,
            occ.height,
        )?;
        let gpu_chain = on_gpu("ambient occlusion map", linear_format(gpu));
        let occlusion = upload_linear(gpu, "relief ambient occlusion map", occ, gpu_chain);
        // GGX's roughness and metalness maps alike (mean mips), or one white texel each.
        let mut one_channel = |what: &'static str, map: &Option<relief_core::HeightMap>| {
            let m = map.as_ref().unwrap_or(&white);
            check_size(gpu, &material.describe(what), m.width, m.height)?;
            let gpu_chain = on_gpu(what, linear_format(gpu));
            Ok::<_, RenderError>(upload_linear(gpu, what, m, gpu_chain))
        };
        let roughness = one_channel("roughness map", &material.roughness)?;
        let metallic = one_channel("metallic map", &material.metallic)?;
        let gpu_chain = on_gpu("height map", linear_format(gpu));
        let stand_in;
        let heights = if height_map {
            &material.height
        } else {
            stand_in = relief_core::HeightMap::constant(1, 1, material.height.data[0]);
            &stand_in
        };
        let height = upload_linear(gpu, "relief height map", heights, gpu_chain);
        let placeholder = upload_atlas(
            &gpu.device,
            &gpu.queue,
            &relief_core::field::FieldAtlas {
                width: 1,
                height: 1,
                texels: vec![[0; 4]],
                places: Vec::new(),
            },
        );
        let placeholder_view = placeholder.create_view(&wgpu::TextureViewDescriptor::default());
        for (t, f) in [
            (&albedo, MipFilter::Mean),
            (&emissive, MipFilter::Mean),
            (&normal, MipFilter::Normal),
            (&height, MipFilter::Mean),
            (&occlusion, MipFilter::Mean),
            (&roughness, MipFilter::Mean),
            (&metallic, MipFilter::Mean),
        ] {
            if t.mip_level_count() > 1 && t.usage().contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
            {
                gpu_chains.push((t, f));
            }
        }
        let start = std::time::Instant::now();
        let mut cached = gpu.mipmapper.lock().unwrap_or_else(|e| e.into_inner());
        let mipmapper = cached.get_or_insert_with(|| Mipmapper::new(&gpu.device));
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("relief mips"),
            });
        for (t, f) in gpu_chains {
            mipmapper.generate(&gpu.device, &mut encoder, t, f);
        }
        drop(cached);
        gpu.queue.submit([encoder.finish()]);
        let _ = gpu.device.poll(wgpu::PollType::wait_indefinitely());
        let mip_ms = start.elapsed().as_secs_f64() * 1e3;
        let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        let (albedo_tex, normal_tex, height_tex) = (albedo.clone(), normal.clone(), height.clone());
        let (albedo, normal, height) = (view(&albedo), view(&normal), view(&height));
        let occlusion_tex = occlusion.clone();
        Ok(GpuMaterial {
            albedo,
            normal,
            height,
            fields,
            pending_heights: std::sync::Mutex::new(pending_heights),
            placeholder: (placeholder, placeholder_view),
            occlusion: view(&occlusion),
            has_occlusion,
            roughness: view(&roughness),
            metallic: view(&metallic),
            pbr_factors: material.pbr_factors,
            emission: material.emission.as_ref().map(|e| e.factor),
            emissive: view(&emissive),

            height_range: material
                .height
                .data
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &h| {
                    (lo.min(h), hi.max(h))
                }),
            size: (aw, ah),
            height_size: (hw, hh),
            surface: material.surface,
            mip_ms,
            cpu_chains,
            normal_rg: native_normal.is_some(),
            normal_unorm8,
            native,
            id: {
                static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
                NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            },
            textures: MaterialTextures {
                albedo: albedo_tex,
                normal: normal_tex,
                height: height_tex,
                occlusion: occlusion_tex,
                roughness,
                metallic,
                emissive,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::{plane_of, shadow_offsets_of};
    use glam::Vec3;
    use relief_core::Mesh;

    #[test]
    fn shadow_offsets_move_every_face_by_its_parts_deepest_relief() {
        // The cube (2 wide, one texture repeat per face: 2 model units per UV unit): each
        // corner's copies move together, along its diagonal, each face by 2.
        let cube = Mesh::cube();
        let (offsets, length) = shadow_offsets_of(&cube);
        assert!((length - 2.0).abs() < 1e-5, "{length}");
        for (p, o) in cube.positions.iter().zip(&offsets) {
            let o = Vec3::from_array(*o);
            assert!((o - *p * 2.0).length() < 1e-4, "corner {p}: offset {o}");
        }
        // A sphere: inward by the largest length of a texture unit (its equator's, 2π wide by
        // π high per unit: sqrt(2π²)), at the poles too, and never less against any of a
        // vertex's faces.
        let sphere = Mesh::sphere(64, 32);
        let (offsets, length) = shadow_offsets_of(&sphere);
        let equator = (2.0 * std::f32::consts::PI.powi(2)).sqrt();
        assert!(length < equator && length > 0.97 * equator, "{length}");
        let mut used = vec![false; sphere.positions.len()];
        sphere.indices.iter().for_each(|&i| used[i as usize] = true);
        for ((n, o), _) in sphere
            .normals
            .iter()
            .zip(&offsets)
            .zip(&used)
            .filter(|(_, u)| **u)
        {
            let o = Vec3::from_array(*o);
            let along = o.dot(*n);
            assert!(
                along > 0.99 * length && o.length() < 1.1 * length,
                "normal {n}: offset {o}"
            );
        }
        let p = &sphere.positions;
        for t in sphere.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
            let face = (p[b] - p[a]).cross(p[c] - p[a]).normalize_or_zero();
            let face = if face.dot(sphere.normals[a]) < 0.0 {
                -face
            } else {
                face
            };
            for i in [a, b, c].into_iter().filter(|_| face != Vec3::ZERO) {
                let o = Vec3::from_array(offsets[i]);
                assert!(
                    o.dot(face) >= 0.999 * length,
                    "vertex {i}: {o} against face {face}"
                );
            }
        }
        // Apart, two parts keep their own: the quad (2 per unit) beside a quad a tenth its
        // size (0.2 per unit).
        let mut two = Mesh::quad();
        let small = Mesh::quad();
        let n = two.positions.len() as u32;
        two.positions
            .extend(small.positions.iter().map(|p| *p * 0.1 + Vec3::Y));
        two.normals.extend(&small.normals);
        two.uvs.extend(&small.uvs);
        two.indices.extend(small.indices.iter().map(|i| i + n));
        let (offsets, _) = shadow_offsets_of(&two);
        for (i, o) in offsets.iter().enumerate() {
            let want = if (i as u32) < n { 2.0 } else { 0.2 };
            assert!(
                (Vec3::from_array(*o) - Vec3::Y * want).length() < 1e-5,
                "{i}: {o:?}"
            );
        }
        // A plane is found as one; a cube is not, nor the quad bent out of its plane.
        let (n, d) = plane_of(&Mesh::quad()).unwrap();
        assert!((n - Vec3::Y).length() < 1e-6 && d.abs() < 1e-6);
        assert!(plane_of(&cube).is_none());
        let mut bent = Mesh::quad();
        bent.positions[0].y += 0.01;
        assert!(plane_of(&bent).is_none());
    }
}
