//! GPU copies of meshes and materials, uploaded once and drawn every frame.

use crate::error::{RenderError, Result};
use crate::gpu::Gpu;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use relief_core::{mip, Material, Mesh};
use wgpu::util::DeviceExt;

/// One vertex as the shader's `VertexIn` reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
    pub tangent: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<Vertex>() == 48);

impl Vertex {
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 4] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4];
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
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    pub index_count: u32,
    /// Model-space bounds, for framing the camera.
    pub bounds: (Vec3, Vec3),
}

impl GpuMesh {
    /// Uploads a validated mesh that has tangents. `what` names it in errors.
    pub fn new(gpu: &Gpu, mesh: &Mesh, what: &str) -> Result<GpuMesh> {
        mesh.validate(what)?;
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
            })
            .collect();
        let device = &gpu.device;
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
            bounds: mesh.bounds(),
        })
    }
}

/// A material's three maps as mipmapped textures: albedo sRGB (the sampler linearises it), normal
/// and height linear. Mip chains are built on the CPU with the right filter for each kind of data
/// (see [`relief_core::mip`]).
pub struct GpuMaterial {
    pub albedo: wgpu::TextureView,
    pub normal: wgpu::TextureView,
    pub height: wgpu::TextureView,
    /// Level-0 heights as f32, for the exact tracer's patch solve.
    pub height_exact: wgpu::TextureView,
    /// The maximum pyramid over bilinear cells ([`relief_core::mip::max_pyramid`]).
    pub height_max: wgpu::TextureView,
    /// The height map's (minimum, maximum).
    pub height_range: (f32, f32),
    pub size: (u32, u32),
}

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

/// Creates a texture and uploads every level; `levels[i]` holds tightly packed rows.
fn upload(
    gpu: &Gpu,
    label: &str,
    format: wgpu::TextureFormat,
    levels: &[(Vec<u8>, u32, u32)],
) -> wgpu::TextureView {
    let (w, h) = (levels[0].1, levels[0].2);
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let bpp = format.block_copy_size(None).unwrap_or(4);
    for (level, (data, lw, lh)) in levels.iter().enumerate() {
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(lw * bpp),
                rows_per_image: Some(*lh),
            },
            wgpu::Extent3d {
                width: *lw,
                height: *lh,
                depth_or_array_layers: 1,
            },
        );
    }
    texture.create_view(&wgpu::TextureViewDescriptor::default())
}

/// A value in [-1, 1] as an 8-bit signed normalised byte (round to nearest, as the GPU decodes
/// `max(b / 127, -1)`).
pub fn snorm8(x: f32) -> u8 {
    ((x.clamp(-1.0, 1.0) * 127.0).round() as i8) as u8
}

/// IEEE 754 binary16 from f32, round to nearest even (for the R16Float height texture; heights
/// are in [0, 1], but the conversion is general).
pub fn f32_to_f16(x: f32) -> u16 {
    let b = x.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let man = b & 0x7f_ffff;
    if exp == 0xff {
        return sign | 0x7c00 | if man != 0 { 0x200 } else { 0 };
    }
    let e = exp - 127 + 15;
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    if e <= 0 {
        if e < -10 {
            return sign;
        }
        let m = man | 0x80_0000;
        let shift = (14 - e) as u32;
        let half = 1u32 << (shift - 1);
        let rounded = (m + half - 1 + ((m >> shift) & 1)) >> shift;
        return sign | rounded as u16;
    }
    let rounded = man + 0xfff + ((man >> 13) & 1);
    let (e, man) = if rounded & 0x80_0000 != 0 {
        (e + 1, 0)
    } else {
        (e, rounded >> 13)
    };
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    sign | ((e as u16) << 10) | man as u16
}

impl GpuMaterial {
    pub fn new(gpu: &Gpu, material: &Material) -> Result<GpuMaterial> {
        material.validate()?;
        let (aw, ah) = material.albedo.dimensions();
        let (nw, nh) = (material.normal.width, material.normal.height);
        let (hw, hh) = (material.height.width, material.height.height);
        // Height before normal: a normal map derived from an oversized height map is reported
        // as the height map's fault.
        check_size(gpu, &material.describe("albedo"), aw, ah)?;
        check_size(gpu, &material.describe("height map"), hw, hh)?;
        check_size(gpu, &material.describe("normal map"), nw, nh)?;

        let albedo_levels = mip::srgb_chain(material.albedo.as_raw(), aw, ah);
        let albedo = upload(
            gpu,
            "relief albedo",
            wgpu::TextureFormat::Rgba8UnormSrgb,
            &albedo_levels,
        );

        // Normals are decoded on the CPU (`rgb * 2 - 1`, Y convention, RG reconstruction) and
        // stored signed: Rgba8Snorm represents 0 exactly, so a flat map is exactly (0, 0, 1),
        // which `rgb * 2 - 1` on 8-bit unorm cannot do (128 decodes to +1/255).
        let normal_levels: Vec<_> = mip::normal_chain(&material.normal.texels, nw, nh)
            .into_iter()
            .map(|(dirs, lens, w, h)| {
                // Alpha keeps the pre-normalisation length (Toksvig's input).
                let bytes = dirs
                    .iter()
                    .zip(&lens)
                    .flat_map(|(n, l)| [snorm8(n.x), snorm8(n.y), snorm8(n.z), snorm8(*l)])
                    .collect();
                (bytes, w, h)
            })
            .collect();
        let normal = upload(
            gpu,
            "relief normal map",
            wgpu::TextureFormat::Rgba8Snorm,
            &normal_levels,
        );

        let height_levels: Vec<_> = mip::height_chain(&material.height.data, hw, hh)
            .into_iter()
            .map(|(d, w, h)| {
                let bytes = d
                    .iter()
                    .flat_map(|v| f32_to_f16(*v).to_le_bytes())
                    .collect();
                (bytes, w, h)
            })
            .collect();
        let height = upload(
            gpu,
            "relief height map",
            wgpu::TextureFormat::R16Float,
            &height_levels,
        );
        let f32_bytes = |d: &[f32]| -> Vec<u8> { bytemuck::cast_slice(d).to_vec() };
        let height_exact = upload(
            gpu,
            "relief exact heights",
            wgpu::TextureFormat::R32Float,
            &[(f32_bytes(&material.height.data), hw, hh)],
        );
        let (pyramid, pw, ph) = mip::max_pyramid(&material.height.data, hw, hh);
        check_size(gpu, &material.describe("height map"), pw, ph)?;
        let max_levels: Vec<_> = pyramid
            .iter()
            .enumerate()
            .map(|(k, l)| (f32_bytes(l), (pw >> k).max(1), (ph >> k).max(1)))
            .collect();
        let height_max = upload(
            gpu,
            "relief max pyramid",
            wgpu::TextureFormat::R32Float,
            &max_levels,
        );
        Ok(GpuMaterial {
            albedo,
            normal,
            height,
            height_exact,
            height_max,
            height_range: material
                .height
                .data
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &h| {
                    (lo.min(h), hi.max(h))
                }),
            size: (aw, ah),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::f32_to_f16;

    #[test]
    fn half_conversion_known_values() {
        assert_eq!(f32_to_f16(0.0), 0x0000);
        assert_eq!(f32_to_f16(1.0), 0x3c00);
        assert_eq!(f32_to_f16(0.5), 0x3800);
        assert_eq!(f32_to_f16(-2.0), 0xc000);
        assert_eq!(f32_to_f16(65504.0), 0x7bff);
        assert_eq!(f32_to_f16(1e6), 0x7c00);
        // 1/3 rounds to 0x3555 (0.33325).
        assert_eq!(f32_to_f16(1.0 / 3.0), 0x3555);
        // Smallest subnormal.
        assert_eq!(f32_to_f16(5.960_464_5e-8), 0x0001);
    }
}
