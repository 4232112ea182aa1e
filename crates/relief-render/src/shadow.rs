//! Object shadows: shadow maps (Williams 1978) of the objects that cast them
//! ([`crate::Object::casts_shadow`]: the CLI's objects, relief meshes included) from every
//! light, read by the surface shader at the *traced* point (`object_shadow` in mesh/object_shadows.wgsl), so
//! that an object's shadow falls into the relief's hollows where the height field puts them
//! rather than onto the flat polygon above them.
//!
//! A caster is drawn at the bottom of its relief: each vertex pushed inward by the deepest
//! traced depth (the height scale where the material's height map reaches, times the mesh's
//! length of a texture unit: [`crate::GpuMesh::shadow_offsets`]), since its polygons
//! lie above the relief they bound and drawn where they are they would shadow every traced
//! point below them. The height field shadows itself (`--shadows`); the maps add what the
//! field does not hold: one part of a mesh shadowing another (a torus's ring, a glTF's column
//! on its floor) and objects shadowing each other. A plane ([`crate::GpuMesh::plane`]) lit
//! from its front, with the camera on that side, can only shadow what lies wholly beyond it:
//! with nothing there it is left out (a relief floor under its objects), which keeps the
//! views fitted to what does cast.
//!
//! Each light gets the fewest views that see every caster, all in the camera's view space (the
//! space the shader shades in): a directional light one orthographic view fitted to the casters,
//! a point light one perspective view of the casters' bounding sphere when it lies outside it,
//! and the six faces of a cube around it (±x, ±y, ±z of view space, each a little wider than 90°
//! so that filtering at a face's edge stays inside it) when it lies among them. A point outside
//! every view of its light is lit, since no caster lies there; depths beyond a view's far plane
//! are compared as at the far plane, so that they stay shadowed under a caster.

use crate::resources::Vertex;
use crate::scene::MAX_LIGHTS;
use crate::scene::{Object, Scene};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

/// The shadow maps' side in texels (clamped to the device's limit).
pub const SHADOW_MAP_SIZE: u32 = 1024;

/// The most shadow views a frame uses: six (a cube) for each light.
pub const MAX_SHADOW_VIEWS: usize = 6 * MAX_LIGHTS;

/// The WGSL source of the casters' depth pass.
pub const SHADOW_WGSL: &str = include_str!("shadow.wgsl");

/// Texels kept free around the casters in each view: the shader's 3×3 percentage-closer filter
/// with bilinear comparisons reads 1.5 texels around a point.
const MARGIN_TEXELS: f32 = 4.0;

/// Mirrors `ShadowGlobals` in mesh/object_shadows.wgsl (a test checks size and offsets against naga's
/// reflection).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ShadowGlobals {
    /// View space (the camera's) → each shadow view's clip space.
    pub clip_from_view: [[[f32; 4]; 4]; MAX_SHADOW_VIEWS],
    /// Per view, for penumbrae: x, y = its near and far planes' distances from the light (depth
    /// 0 and 1), z = a texel's width in world units (orthographic) or per unit of distance from
    /// the light (perspective), w = 1 for orthographic.
    pub view_params: [[f32; 4]; MAX_SHADOW_VIEWS],
    /// Per light: x = its first view, y = how many (0: no shadow, 1, or 6 for a cube's faces in
    /// the order +x, −x, +y, −y, +z, −z), zw unused.
    pub views: [[u32; 4]; MAX_LIGHTS],
    /// x = one shadow-map texel in its texture coordinates, yzw unused.
    pub params: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<ShadowGlobals>() == 3984);

/// Mirrors `Caster` in shadow.wgsl: one caster in one view (a test checks it against naga).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Caster {
    /// Model space → the view's clip space.
    pub clip_from_model: [f32; 16],
    /// x = how far each vertex is pushed inward ([`caster_push`], times the vertex's
    /// [`crate::GpuMesh::shadow_offsets`]); y = a cut-out caster's alpha cutoff, zw = its UV
    /// scale ([`cutoff_of`]).
    pub push: [f32; 4],
}
/// The size of [`Caster`].
pub const CASTER_BYTES: usize = std::mem::size_of::<Caster>();
const _: () = assert!(CASTER_BYTES == 80);

/// The corners of `o`'s bounds under `m` (model → some space).
fn corners(o: &Object, m: Mat4) -> [Vec3; 8] {
    let (lo, hi) = o.mesh.bounds;
    std::array::from_fn(|i| {
        let pick = |bit: usize, a: f32, b: f32| if i >> bit & 1 == 0 { a } else { b };
        m.transform_point3(Vec3::new(
            pick(0, lo.x, hi.x),
            pick(1, lo.y, hi.y),
            pick(2, lo.z, hi.z),
        ))
    })
}

/// How far `o`'s caster is pushed below its polygons, in texture-coordinate units of the mesh
/// (times [`crate::GpuMesh::shadow_offsets`] at each vertex: model units): the deepest point its
/// technique traces (none for `flat` and `normal`, which shade the polygon).
pub fn caster_push(o: &Object, scene: &Scene) -> f32 {
    if !scene.shading.technique.uses_height() {
        return 0.0;
    }
    let s = if o.tiles {
        scene.shading.uv_scale
    } else {
        glam::Vec2::ONE
    };
    // A tenth of the height scale more: the deepest traced points would otherwise lie on the
    // caster, where rounding decides whether they shadow themselves (acne).
    let depth = (1.0 - o.material.height_range.0).clamp(0.0, 1.0) + 0.1;
    // The height scale is in units of one repeat, 1 / uv_scale of the mesh's own.
    scene.shading.height_scale.max(0.0) * depth / (s.x * s.y).abs().sqrt().max(1e-6)
}

/// The objects drawn into the shadow maps, each with its [`caster_push`]: those that cast,
/// less planes that can shadow nothing (see the module's documentation).
pub fn casters<'a>(scene: &'a Scene) -> Vec<(&'a Object<'a>, f32)> {
    let objects = scene.objects;
    let lights = &scene.lights[..scene.lights.len().min(MAX_LIGHTS)];
    let can_shadow = |i: usize, push: f32| {
        let o = &objects[i];
        let Some((n, d)) = o.mesh.plane else {
            return true;
        };
        let n_w = o
            .model
            .inverse()
            .transpose()
            .transform_vector3(n)
            .normalize_or_zero();
        if n_w == Vec3::ZERO {
            return true;
        }
        // The plane at the relief's bottom; points within a hair of it count as on it.
        let bottom = o.model.transform_point3(n * (d - push * o.mesh.uv_length));
        let (lo, hi) = o.mesh.bounds;
        let hair = 1e-4 * o.model.transform_vector3(hi - lo).length().max(1e-6);
        let lit_side = |p: Vec3| n_w.dot(p - bottom) > -hair;
        let lit_front = lights.iter().all(|l| {
            if l.directional {
                n_w.dot(l.position) > 0.0
            } else {
                lit_side(l.position)
            }
        });
        let beyond = (0..objects.len()).filter(|&j| j != i).any(|j| {
            corners(&objects[j], objects[j].model)
                .iter()
                .all(|c| !lit_side(*c))
        });
        !lit_front || !lit_side(scene.camera.eye) || beyond
    };
    (0..objects.len())
        .filter(|&i| objects[i].casts_shadow)
        .map(|i| (i, caster_push(&objects[i], scene)))
        .filter(|&(i, push)| can_shadow(i, push))
        .map(|(i, push)| (&objects[i], push))
        .collect()
}

/// The shadow views of `scene` for maps of `size` texels, and how many there are; `None` where
/// nothing casts ([`crate::Shading::object_shadows`] off, no caster or no light).
pub fn shadow_views(scene: &Scene, size: u32) -> Option<(ShadowGlobals, usize)> {
    views_of(scene, &casters(scene), size)
}

/// [`shadow_views`] for `casters` (found once per frame by [`ShadowMaps::record`]).
fn views_of(
    scene: &Scene,
    casters: &[(&Object, f32)],
    size: u32,
) -> Option<(ShadowGlobals, usize)> {
    if !scene.shading.object_shadows || scene.lights.is_empty() {
        return None;
    }
    let view = scene.camera.view();
    let corners: Vec<Vec3> = casters
        .iter()
        .flat_map(|(o, _)| corners(o, view * o.model))
        .collect();
    if corners.is_empty() {
        return None;
    }
    let (lo, hi) = corners.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(a, b), p| (a.min(*p), b.max(*p)),
    );
    let centre = (lo + hi) * 0.5;
    let radius = corners
        .iter()
        .map(|p| (*p - centre).length())
        .fold(0.0f32, f32::max)
        .max(1e-4);
    // How far a penumbra can reach past the casters: the whole scene's extent.
    let scene_radius = scene
        .objects
        .iter()
        .map(|o| {
            let (lo, hi) = o.mesh.bounds;
            let m = view * o.model;
            let c = m.transform_point3((lo + hi) * 0.5);
            (c - centre).length() + m.transform_vector3((hi - lo) * 0.5).length()
        })
        .fold(radius, f32::max);
    let margin = MARGIN_TEXELS / size as f32;
    let mut g = ShadowGlobals::zeroed();
    g.params[0] = 1.0 / size as f32;
    let mut n = 0usize;
    for (i, light) in scene.lights.iter().take(MAX_LIGHTS).enumerate() {
        let first = n;
        let mut push = |m: Mat4, params: [f32; 4]| {
            g.clip_from_view[n] = m.to_cols_array_2d();
            g.view_params[n] = params;
            n += 1;
        };
        // The light's angular radius (its disc as the receivers see it).
        let spread = (0.5 * light.angle_under(&scene.shading).to_radians()).tan();
        if light.directional {
            // Toward the light, in view space.
            let dir = view.transform_vector3(light.position).normalize_or(Vec3::Y);
            let look = Mat4::look_at_rh(centre + dir * (2.0 * radius), centre, up_for(dir));
            let (l, h) = corners.iter().fold(
                (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
                |(a, b), p| {
                    let q = look.transform_point3(*p);
                    (a.min(q), b.max(q))
                },
            );
            // Square texels around the casters' middle; a sized light's penumbra reaches
            // past them by up to the distance from a caster to a receiver times its spread.
            let mid = (l + h) * 0.5;
            let half =
                0.5 * (h - l).truncate().max_element().max(1e-4) + (radius + scene_radius) * spread;
            let half = half * (1.0 + 2.0 * margin);
            let eps = radius * 1e-3;
            // Right-handed: the view looks down −z, so distances are −z. The far plane takes in
            // the whole scene, so that a penumbra knows how far its receiver lies.
            let (near, far) = (-h.z - eps, (-l.z).max(2.0 * radius + scene_radius) + eps);
            let proj = Mat4::orthographic_rh(
                mid.x - half,
                mid.x + half,
                mid.y - half,
                mid.y + half,
                near,
                far,
            );
            push(proj * look, [near, far, 2.0 * half / size as f32, 1.0]);
        } else {
            let at = view.transform_point3(light.position);
            let d = (centre - at).length();
            let far = corners
                .iter()
                .map(|p| (*p - at).length())
                .fold(d + scene_radius, f32::max)
                * 1.05
                + 1e-4;
            let sized = light.has_size(&scene.shading);
            if d > radius * 1.05 && !sized {
                // One view of the casters' bounding sphere.
                let dir = (centre - at) / d;
                let half = (radius / d).asin() * (1.0 + 2.0 * margin);
                let near = ((d - radius) * 0.95).max(d * 1e-4);
                let look = Mat4::look_at_rh(at, centre, up_for(dir));
                let texel = 2.0 * half.tan() / size as f32;
                push(
                    Mat4::perspective_rh(2.0 * half, 1.0, near, far) * look,
                    [near, far, texel, 0.0],
                );
            } else {
                // Among the casters, or a light with a size, whose penumbrae reach outside
                // the casters' cone: a cube's six faces.
                let near = (radius * 1e-4).max(1e-6);
                let tan_half = 1.0 + 2.0 * margin;
                let proj = Mat4::perspective_rh(2.0 * tan_half.atan(), 1.0, near, far);
                let params = [near, far, 2.0 * tan_half / size as f32, 0.0];
                for dir in [
                    Vec3::X,
                    Vec3::NEG_X,
                    Vec3::Y,
                    Vec3::NEG_Y,
                    Vec3::Z,
                    Vec3::NEG_Z,
                ] {
                    push(proj * Mat4::look_at_rh(at, at + dir, up_for(dir)), params);
                }
            }
        }
        g.views[i] = [first as u32, (n - first) as u32, 0, 0];
    }
    Some((g, n))
}

/// An up vector not along `dir`.
fn up_for(dir: Vec3) -> Vec3 {
    if dir.y.abs() > 0.9 {
        Vec3::X
    } else {
        Vec3::Y
    }
}

/// The casters' depth pass and the maps it draws into, and the surface shader's bind group
/// (group 2) that reads them.
/// The alpha below which a caster's fragments cast no shadow: glTF's `alphaCutoff` for MASK,
/// one half for BLEND (a blended surface shadows where it is more than half opaque); `None`
/// for an opaque caster, drawn without reading its albedo.
pub fn cutoff_of(surface: &relief_core::SurfaceMode) -> Option<f32> {
    match surface.alpha {
        relief_core::material::AlphaMode::Opaque => None,
        relief_core::material::AlphaMode::Mask(c) => Some(c),
        relief_core::material::AlphaMode::Blend => Some(0.5),
    }
}

pub(crate) struct ShadowMaps {
    device: wgpu::Device,
    pipeline: wgpu::RenderPipeline,
    /// Cut-out casters' pipeline: their albedo's alpha read per fragment ([`cutoff_of`]).
    cutout: wgpu::RenderPipeline,
    /// Its group 1: the caster's albedo and a sampler.
    albedo_layout: wgpu::BindGroupLayout,
    albedo_sampler: wgpu::Sampler,
    caster_layout: wgpu::BindGroupLayout,
    /// mesh/object_shadows.wgsl's group 2: the maps, their comparison sampler, [`ShadowGlobals`] and the maps
    /// again as floats (raw depths for the penumbrae's blocker search).
    pub(crate) layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    size: u32,
    /// The maps (one array layer per view) and their layer count, grown as needed.
    maps: Option<(wgpu::Texture, u32)>,
    /// Group 2 where nothing casts: a 1×1 map and no views.
    empty: wgpu::BindGroup,
}

const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

impl ShadowMaps {
    pub(crate) fn new(device: &wgpu::Device) -> ShadowMaps {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADOW_WGSL.into()),
        });
        let caster_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief shadow caster"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(CASTER_BYTES as u64),
                },
                count: None,
            }],
        });
        let albedo_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief cut-out caster"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        // The surface's own sampling: repeating, trilinear.
        let albedo_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("relief cut-out caster"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let caster_pipeline = |layouts: &[Option<&wgpu::BindGroupLayout>],
                               vs: &str,
                               fs: Option<&str>| {
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("relief shadow caster"),
                bind_group_layouts: layouts,
                immediate_size: 0,
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("relief shadow caster"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &[
                        Some(Vertex::layout()),
                        Some(wgpu::VertexBufferLayout {
                            array_stride: 12,
                            step_mode: wgpu::VertexStepMode::Vertex,
                            attributes: &wgpu::vertex_attr_array![6 => Float32x3],
                        }),
                    ],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    // Both sides: a caster may be an open quad.
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    // Pushes the stored depths back so that a caster's lit faces do not
                    // shadow themselves (shadow acne), more where a face is steep to the
                    // light: by the depth its slope spans over the filter's reach (the 3×3
                    // taps' bilinear comparisons read 2 texels out; 2.5 left a faint moiré on
                    // a cube's faces).
                    bias: wgpu::DepthBiasState {
                        constant: 8,
                        slope_scale: 4.0,
                        clamp: 0.0,
                    },
                }),
                multisample: Default::default(),
                fragment: fs.map(|entry| wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    targets: &[],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let pipeline = caster_pipeline(&[Some(&caster_layout)], "vs_shadow", None);
        let cutout = caster_pipeline(
            &[Some(&caster_layout), Some(&albedo_layout)],
            "vs_cutout",
            Some("fs_cutout"),
        );
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief shadows"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(
                            std::mem::size_of::<ShadowGlobals>() as u64,
                        ),
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
            ],
        });
        // Linear filtering of a comparison sampler compares the four nearest texels and blends
        // the results: percentage-closer filtering (Reeves, Salesin & Cook 1987) in hardware.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("relief shadows"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let size = SHADOW_MAP_SIZE.min(device.limits().max_texture_dimension_2d);
        let empty = bind_group(
            device,
            &layout,
            &sampler,
            &texture(device, 1, 1),
            &ShadowGlobals::zeroed(),
        );
        ShadowMaps {
            device: device.clone(),
            pipeline,
            cutout,
            albedo_layout,
            albedo_sampler,
            caster_layout,
            layout,
            sampler,
            size,
            maps: None,
            empty,
        }
    }

    /// Group 2 where nothing casts (for passes that read no shadows).
    pub(crate) fn empty_group(&self) -> &wgpu::BindGroup {
        &self.empty
    }

    /// Records the depth passes of `scene`'s casters into the maps and returns the surface
    /// shader's group 2 for this frame, and the pipelines' `OBJECT_SHADOWS`: 0 no shadows, 1
    /// hard ones, 2 with penumbrae (a light has a size).
    pub(crate) fn record(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
    ) -> (wgpu::BindGroup, u32) {
        let casters = casters(scene);
        let Some((globals, views)) = views_of(scene, &casters, self.size) else {
            return (self.empty.clone(), 0);
        };
        let sized = scene
            .lights
            .iter()
            .take(MAX_LIGHTS)
            .any(|l| l.has_size(&scene.shading));
        let views = views as u32;
        if self.maps.as_ref().is_none_or(|(_, n)| *n < views) {
            self.maps = Some((texture(&self.device, self.size, views), views));
        }
        let maps = self.maps.as_ref().unwrap().0.clone();
        // One Caster (shadow.wgsl) per caster and view, each at an aligned offset.
        let align = self.device.limits().min_uniform_buffer_offset_alignment as usize;
        let stride = CASTER_BYTES.next_multiple_of(align.max(1));
        let mut bytes = vec![0u8; stride * casters.len() * views as usize];
        let camera_view = scene.camera.view();
        for v in 0..views as usize {
            let clip_from_view = Mat4::from_cols_array_2d(&globals.clip_from_view[v]);
            for (c, (o, push)) in casters.iter().enumerate() {
                let uv_scale = if o.tiles {
                    scene.shading.uv_scale.to_array()
                } else {
                    [1.0; 2]
                };
                let cutoff = cutoff_of(&o.material.surface).unwrap_or(0.0);
                let caster = Caster {
                    clip_from_model: (clip_from_view * camera_view * o.model).to_cols_array(),
                    push: [*push, cutoff, uv_scale[0], uv_scale[1]],
                };
                let at = (v * casters.len() + c) * stride;
                bytes[at..at + CASTER_BYTES].copy_from_slice(bytemuck::bytes_of(&caster));
            }
        }
        let buffer = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("relief shadow casters"),
                contents: &bytes,
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let caster_bg = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("relief shadow casters"),
            layout: &self.caster_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(CASTER_BYTES as u64),
                }),
            }],
        });
        // A cut-out caster's albedo, once a frame for all views.
        let albedo_groups: Vec<Option<wgpu::BindGroup>> = casters
            .iter()
            .map(|(o, _)| {
                cutoff_of(&o.material.surface).map(|_| {
                    self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("relief cut-out caster"),
                        layout: &self.albedo_layout,
                        entries: &[
                            wgpu::BindGroupEntry {
                                binding: 0,
                                resource: wgpu::BindingResource::TextureView(&o.material.albedo),
                            },
                            wgpu::BindGroupEntry {
                                binding: 1,
                                resource: wgpu::BindingResource::Sampler(&self.albedo_sampler),
                            },
                        ],
                    })
                })
            })
            .collect();
        for v in 0..views {
            let layer = maps.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2),
                base_array_layer: v,
                array_layer_count: Some(1),
                ..Default::default()
            });
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("relief shadow map"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &layer,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            for (c, (o, _)) in casters.iter().enumerate() {
                let offset = ((v as usize * casters.len() + c) * stride) as u32;
                match &albedo_groups[c] {
                    Some(group) => {
                        pass.set_pipeline(&self.cutout);
                        pass.set_bind_group(1, group, &[]);
                    }
                    None => pass.set_pipeline(&self.pipeline),
                }
                pass.set_bind_group(0, &caster_bg, &[offset]);
                pass.set_vertex_buffer(0, o.mesh.vertices.slice(..));
                pass.set_vertex_buffer(1, o.mesh.shadow_offsets.slice(..));
                pass.set_index_buffer(o.mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..o.mesh.index_count, 0, 0..1);
            }
        }
        (
            bind_group(&self.device, &self.layout, &self.sampler, &maps, &globals),
            if sized { 2 } else { 1 },
        )
    }
}

/// The maps, in at least two layers and not a multiple of six: wgpu's GL backend guesses a
/// texture's kind from its layer count (gfx-rs/wgpu#2161, #4665), a one-layer texture being a
/// plain 2D one and six layers a cube map, which the shader's array views then read as zeros.
fn texture(device: &wgpu::Device, size: u32, layers: u32) -> wgpu::Texture {
    let layers = layers.max(2);
    let layers = if layers.is_multiple_of(6) {
        layers + 1
    } else {
        layers
    };
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("relief shadow maps"),
        size: wgpu::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: layers,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: DEPTH,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    })
}

fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    sampler: &wgpu::Sampler,
    maps: &wgpu::Texture,
    globals: &ShadowGlobals,
) -> wgpu::BindGroup {
    let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("relief shadows"),
        contents: bytemuck::bytes_of(globals),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let view = maps.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    });
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("relief shadows"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: buffer.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::TextureView(&view),
            },
        ],
    })
}
