//! The one render path: `Renderer::render(encoder, target view, scene)`, shared by the CLI, the
//! viewer and the tests.

use crate::gpu::Gpu;
use crate::resources::Vertex;
use crate::scene::{
    DebugView, Object, Scene, Shadows, Technique, MAX_BAKED_AO_SIZE, MAX_LIGHTS,
    MAX_PENUMBRA_PLANES,
};
use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec4};
use relief_core::AlphaMode;
use wgpu::util::DeviceExt;

/// Depth buffer format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
/// A light as the shader reads it (mirrors `Light` in mesh/bindings.wgsl).
pub struct GpuLight {
    /// View-space position, w = 1; or direction toward the light, w = 0.
    pub position: [f32; 4],
    /// Linear colour times intensity (rgb).
    pub color: [f32; 4],
    /// x = angular radius in radians (half the light's angle), y = a point light's sphere
    /// radius in world units (0: none; it then decides the angle per point), z = the spot
    /// cone's offset ([`crate::Spot::scale_offset`]; 1 without a cone), w unused.
    pub params: [f32; 4],
    /// xyz = the spot's axis (view space, the way it shines), w = its cone's scale (0 without).
    pub cone: [f32; 4],
    /// x = the fall-off's bias b in `I / (b + d²)` (1, or ~0 for [`crate::Light::inverse_square`]),
    /// y = the range (0: unbounded), zw unused.
    pub falloff: [f32; 4],
}

/// Mirrors `Globals` in mesh/bindings.wgsl (a test checks size and offsets against naga's reflection).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Globals {
    /// Model → view.
    pub model_view: [[f32; 4]; 4],
    /// Model → clip.
    pub clip_from_model: [[f32; 4]; 4],
    /// The inverse transpose of the model-view's 3×3 (for normals), padded to a 4×4.
    pub normal_matrix: [[f32; 4]; 4],
    /// View → clip (the depth of traced points).
    pub projection: [[f32; 4]; 4],
    /// The lights, `light_count` of them used.
    pub lights: [GpuLight; MAX_LIGHTS],
    /// rgb: the ambient light.
    pub ambient: [f32; 4],
    /// x: height scale, y: specular exponent, z: specular strength, w: the sign of det(model-view).
    pub params: [f32; 4],
    /// x, y: the height map's maximum and minimum; zw: its size in texels.
    pub material: [f32; 4],
    /// How many of `lights` are used.
    pub light_count: u32,
    /// The marching techniques' fewest layers (face on).
    pub layers_min: u32,
    /// Their most layers (grazing).
    pub layers_max: u32,
    /// `relief`'s binary search steps.
    pub refine_steps: u32,
    /// Soft shadows' penumbra sharpness.
    pub shadow_sharpness: f32,
    /// The strips a penumbra's disc is cut into.
    pub penumbra_planes: u32,
    /// How many of `fields` are used.
    pub field_count: u32,
    /// [`crate::Shading::lod_bias`].
    pub lod_bias: f32,
    /// Per field of the exact tracer ([`relief_core::field::atlas_layout`]): its atlas's corner
    /// (x, y), its atlas's width, its level-0 rows | its top level << 16.
    pub fields: [[u32; 4]; MAX_FIELDS],
    /// [`relief_core::field::LOD_BLEND`].
    pub lod_blend: f32,
    /// [`crate::Shading::ao_radius`] (UV units; 0: no ambient occlusion).
    pub ao_radius: f32,
    /// [`crate::Shading::uv_scale`]: both UV sets are multiplied by it in the vertex shader.
    pub uv_scale: [f32; 2],
    /// GGX ([`crate::Brdf::Ggx`]): x = roughness, y = metallic; z = the alpha cutoff
    /// ([`relief_core::AlphaMode::Mask`]).
    pub pbr: [f32; 4],
    /// rgb = the material's emission factor ([`relief_core::Material::emission`]).
    pub emissive: [f32; 4],
    /// View → world (image-based lighting looks the environment up in world space).
    pub world_from_view: [[f32; 4]; 4],
    /// The environment's irradiance as spherical-harmonic coefficients
    /// ([`crate::GpuEnvironment::sh`]).
    pub env_sh: [[f32; 4]; 9],
    /// x = the environment's intensity, y, z = sin, cos of its rotation about +Y, w = the
    /// specular cube's last level.
    pub env: [f32; 4],
    /// Triplanar mapping ([`crate::Mapping::Triplanar`]): x = repeats per object unit, y = the
    /// blend's sharpness.
    pub mapping: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<Globals>() == 1520);

/// The most fields an exact atlas holds (mesh/bindings.wgsl's `MAX_FIELDS`): mip levels of a
/// map up to 32768 texels a side.
pub const MAX_FIELDS: usize = 16;

impl Globals {
    /// The uniforms of `material`'s ambient occlusion bake under `scene`'s shading: the
    /// height field's (scale, size, range, pyramid) and the radius; nothing is placed or lit.
    fn for_bake(
        height_scale: f32,
        radius: f32,
        material: &crate::resources::GpuMaterial,
        size: (u32, u32),
    ) -> Globals {
        Globals {
            // y, z: the bake's size in texels (fs_bake_ao's texel centres).
            params: [height_scale.max(0.0), size.0 as f32, size.1 as f32, 1.0],
            ao_radius: radius.max(0.0),
            uv_scale: [1.0; 2],
            ..Globals::zeroed()
        }
        .with_height_field(material)
    }

    /// Computes the uniforms of one object of `scene` drawn at `aspect` (width / height).
    pub fn new(scene: &Scene, object: &Object, aspect: f32) -> Globals {
        let model = object.model;
        let view = scene.camera.view();
        let mv = view * model;
        let proj = scene.camera.projection(aspect);
        let mv3 = Mat3::from_mat4(mv);
        // The inverse transpose keeps normals perpendicular to surfaces under non-uniform scale;
        // the tutorial's plain MV3x3 is only right for rotations and uniform scale.
        let normal = Mat4::from_mat3(mv3.inverse().transpose());
        let det_sign = if mv3.determinant() < 0.0 { -1.0 } else { 1.0 };
        let mut lights = [GpuLight::zeroed(); MAX_LIGHTS];
        for (g, l) in lights.iter_mut().zip(scene.lights.iter()) {
            // Homogeneous: w = 0 is a point at infinity, i.e. a direction (as OpenGL's glLight
            // has it); the view matrix then rotates it without translating it.
            let w = if l.directional { 0.0 } else { 1.0 };
            g.position = (view * l.position.extend(w)).to_array();
            g.color = l.color.extend(l.intensity).to_array();
            let (scale, offset, axis) = match (l.spot, l.directional) {
                (Some(spot), false) => {
                    let (scale, offset) = spot.scale_offset();
                    let axis = view.transform_vector3(spot.direction).normalize_or_zero();
                    (scale, offset, axis)
                }
                _ => (0.0, 1.0, glam::Vec3::ZERO),
            };
            g.params = [
                0.5 * l.angle_under(&scene.shading).to_radians(),
                l.sphere_radius(),
                offset,
                0.0,
            ];
            g.cone = axis.extend(scale).to_array();
            g.falloff = [
                if l.inverse_square { 1e-6 } else { 1.0 },
                l.range.filter(|r| *r > 0.0).unwrap_or(0.0),
                0.0,
                0.0,
            ];
        }
        let s = &scene.shading;
        let g = Globals {
            model_view: mv.to_cols_array_2d(),
            clip_from_model: (proj * mv).to_cols_array_2d(),
            normal_matrix: normal.to_cols_array_2d(),
            projection: proj.to_cols_array_2d(),
            lights,
            ambient: Vec4::from((s.ambient, 0.0)).to_array(),
            params: [s.height_scale.max(0.0), s.shininess, s.specular, det_sign],
            light_count: scene.lights.len().min(MAX_LIGHTS) as u32,
            layers_min: s.layers.0.clamp(1, 256),
            layers_max: s.layers.1.clamp(s.layers.0.clamp(1, 256), 256),
            refine_steps: s.refine.min(32),
            shadow_sharpness: s.shadow_sharpness,
            penumbra_planes: s.penumbra_planes.clamp(1, MAX_PENUMBRA_PLANES),
            lod_bias: if s.lod_bias.is_finite() {
                s.lod_bias
            } else {
                0.0
            },
            ao_radius: s.ao_radius.max(0.0),
            // The material's own factors (a glTF's), else the scene's; its maps multiply them.
            pbr: {
                let [r, m] = object
                    .material
                    .pbr_factors
                    .unwrap_or([s.roughness, s.metallic]);
                let cutoff = match object.material.surface.alpha {
                    AlphaMode::Mask(c) => c,
                    _ => 0.0,
                };
                [r.clamp(0.0, 1.0), m.clamp(0.0, 1.0), cutoff, 0.0]
            },
            uv_scale: if object.tiles {
                s.uv_scale.to_array()
            } else {
                [1.0; 2]
            },
            emissive: {
                let [r, g, b] = object.material.emission.unwrap_or([0.0; 3]);
                [r, g, b, 0.0]
            },
            mapping: match (s.mapping, object.tiles) {
                (crate::Mapping::Triplanar { scale, sharpness }, true) => {
                    [1.0 / scale.max(1e-6), sharpness.clamp(1.0, 64.0), 0.0, 0.0]
                }
                _ => [0.0; 4],
            },
            world_from_view: view.inverse().to_cols_array_2d(),
            env_sh: scene.environment.map_or([[0.0; 4]; 9], |e| e.sh),
            env: {
                let (sin, cos) = s.env_rotation.to_radians().sin_cos();
                let top = (crate::env::CUBE_LEVELS - 1) as f32;
                [s.env_intensity.max(0.0), sin, cos, top]
            },
            ..Globals::zeroed()
        };
        g.with_height_field(object.material)
    }

    /// These uniforms with `material`'s height field: its range and size, and where each of the
    /// exact tracer's fields lies in its atlas (a function of the map's size).
    fn with_height_field(mut self, material: &crate::resources::GpuMaterial) -> Globals {
        let (hw, hh) = material.height_size;
        let (_, places) = relief_core::field::atlas_layout(hw, hh);
        self.material = [
            // The fields' highest point: the tracer starts there.
            relief_core::field::quantize(material.height_range.1),
            material.height_range.0,
            hw as f32,
            hh as f32,
        ];
        self.field_count = places.len().min(MAX_FIELDS) as u32;
        for (f, p) in self.fields.iter_mut().zip(&places) {
            *f = [
                p.origin.0,
                p.origin.1,
                2 * p.padded.0,
                p.padded.1.div_ceil(2) | (p.levels - 1) << 16,
            ];
        }
        self.lod_blend = relief_core::field::LOD_BLEND;
        self
    }
}

/// What a pipeline is specialised for: the shader's overrides (see mesh/bindings.wgsl) and its fragment
/// entry point. Only the combinations drawn are compiled ([`Renderer::pipeline`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    technique: Technique,
    debug: DebugView,
    shadows: Shadows,
    /// Exact shadows with penumbrae (a light with an angle or a sphere radius).
    penumbra: bool,
    offset_limit: bool,
    silhouette: bool,
    toksvig: bool,
    albedo_uv1: bool,
    /// `exact` on a height map whose sides are powers of two (false for the other techniques,
    /// which ignore it, so that they share one pipeline per material size).
    tile_pow2: bool,
    /// `fs_depth` (writes the traced point's depth, --depth-offset) instead of `fs_main`.
    depth_offset: bool,
    /// Height-field ambient occlusion (`--ao`).
    ao: bool,
    /// The material has an ambient occlusion map.
    occlusion_map: bool,
    /// Shadow maps of casting objects are read ([`crate::shadow`]): mesh/object_shadows.wgsl's
    /// `OBJECT_SHADOWS_*`, 0 none, 1 hard, 2 with penumbrae.
    object_shadows: u32,
    /// The specular model ([`crate::Brdf`]; mesh/bindings.wgsl's `BRDF`).
    brdf: crate::scene::Brdf,
    /// The material emits light (mesh/bindings.wgsl's `EMISSIVE`).
    emissive: bool,
    /// What its alpha does (mesh/bindings.wgsl's `ALPHA_MODE`): 0 opaque, 1 cut out, 2 blended
    /// (then the pipeline blends and does not write depth).
    alpha: u32,
    /// Back faces are culled (a single-sided glTF material).
    cull_back: bool,
    /// Drawn unlit (mesh/bindings.wgsl's `UNLIT`).
    unlit: bool,
    /// Image-based lighting (mesh/bindings.wgsl's `ENV`).
    env: bool,
    /// Triplanar mapping (mesh/bindings.wgsl's `TRIPLANAR`).
    triplanar: bool,
    /// The normal map holds X and Y (BC5; mesh/bindings.wgsl's `NORMAL_RG`).
    normal_rg: bool,
    /// The normal map is 8-bit unorm (mesh/bindings.wgsl's `NORMAL_UNORM8`).
    normal_unorm8: bool,
}

impl PipelineKey {
    /// `baked`: the ambient occlusion is a bake bound as the occlusion map.
    fn new(scene: &Scene, object: &Object, object_shadows: u32, baked: bool) -> PipelineKey {
        // Triplanar mapping traces each plane's parallax (mesh/triplanar.wgsl), but what reads
        // the height field at one texture coordinate is not drawn: the relief's self-shadows,
        // its ambient occlusion and the silhouette cut.
        let triplanar =
            object.tiles && matches!(scene.shading.mapping, crate::Mapping::Triplanar { .. });
        let s = &scene.shading;
        let shadows = if triplanar {
            Shadows::Off
        } else {
            s.shadows.for_technique(s.technique)
        };
        let ao = s.ao_radius > 0.0 && s.technique.uses_height() && !baked && !triplanar;
        PipelineKey {
            ao,
            occlusion_map: object.material.has_occlusion || baked,
            technique: s.technique,
            debug: s.debug,
            shadows,
            penumbra: shadows == Shadows::Exact
                && scene.lights.iter().take(MAX_LIGHTS).any(|l| l.has_size(s)),
            offset_limit: s.offset_limit,
            silhouette: s.silhouette && !triplanar,
            toksvig: s.toksvig,
            albedo_uv1: object.mesh.has_uv1,
            tile_pow2: s.technique == Technique::Exact && {
                let (w, h) = object.material.height_size;
                w.is_power_of_two() && h.is_power_of_two()
            },
            depth_offset: s.depth_offset,
            object_shadows,
            brdf: s.brdf,
            emissive: object.material.emission.is_some(),
            alpha: match object.material.surface.alpha {
                AlphaMode::Opaque => 0,
                AlphaMode::Mask(_) => 1,
                AlphaMode::Blend => 2,
            },
            cull_back: !object.material.surface.double_sided,
            unlit: object.material.surface.unlit,
            env: scene.environment.is_some(),
            triplanar,
            normal_rg: object.material.normal_rg,
            normal_unorm8: object.material.normal_unorm8,
        }
    }

    /// The values of the shader's overrides.
    fn constants(&self) -> [(&'static str, f64); 20] {
        let b = |on: bool| if on { 1.0 } else { 0.0 };
        [
            ("TECHNIQUE", self.technique.shader_id() as f64),
            ("DEBUG_VIEW", self.debug.shader_id() as f64),
            ("SHADOWS", self.shadows.shader_id() as f64),
            ("PENUMBRA", b(self.penumbra)),
            ("OFFSET_LIMIT", b(self.offset_limit)),
            ("SILHOUETTE", b(self.silhouette)),
            ("TOKSVIG", b(self.toksvig)),
            ("ALBEDO_UV1", b(self.albedo_uv1)),
            ("TILE_POW2", b(self.tile_pow2)),
            ("OBJECT_SHADOWS", self.object_shadows as f64),
            ("AO", b(self.ao)),
            ("OCCLUSION_MAP", b(self.occlusion_map)),
            ("BRDF", self.brdf.shader_id() as f64),
            ("EMISSIVE", b(self.emissive)),
            ("ALPHA_MODE", self.alpha as f64),
            ("UNLIT", b(self.unlit)),
            ("ENV", b(self.env)),
            ("TRIPLANAR", b(self.triplanar)),
            ("NORMAL_RG", b(self.normal_rg)),
            ("NORMAL_UNORM8", b(self.normal_unorm8)),
        ]
    }
}

struct Attachments {
    size: (u32, u32),
    msaa: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
}

/// The surface renderer for one target format and sample count: its pipelines (one per
/// specialisation drawn), the attachments it draws into and the bind groups it reuses.
pub struct Renderer {
    device: wgpu::Device,
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    /// One pipeline per specialisation of the shader drawn so far (kept: a session toggles
    /// through a few dozen at most).
    pipelines: std::collections::HashMap<PipelineKey, wgpu::RenderPipeline>,
    globals_layout: wgpu::BindGroupLayout,
    queue: wgpu::Queue,
    /// GGX's directional-albedo table (group 0, with `globals`) and its sampler; a placeholder
    /// until a scene draws GGX (`dfg_ready`).
    dfg: wgpu::TextureView,
    dfg_ready: bool,
    dfg_sampler: wgpu::Sampler,
    /// The specular cube bound without an environment, and the environment's sampler.
    no_env: wgpu::TextureView,
    env_sampler: wgpu::Sampler,
    /// The environment background's layout and pipeline (`env.wgsl`'s `fs_background`), made
    /// on first use.
    background: Option<(wgpu::BindGroupLayout, wgpu::RenderPipeline)>,
    material_layout: wgpu::BindGroupLayout,
    /// The material samplers by wrap along u and v.
    samplers: std::collections::HashMap<[relief_core::Wrap; 2], wgpu::Sampler>,
    height_sampler: wgpu::Sampler,
    format: wgpu::TextureFormat,
    samples: u32,
    attachments: Option<Attachments>,
    material_groups: std::collections::HashMap<(u64, bool), wgpu::BindGroup>,
    shadows: crate::shadow::ShadowMaps,
    /// Baked ambient occlusion ([`crate::Shading::ao_baked`]): whether the adapter can render
    /// and filter the maps (R16Float), the bake's pipelines by (`TILE_POW2`,
    /// `OCCLUSION_MAP`), the bakes made and being made, by (material id, height scale, radius,
    /// width), how they are spread over frames, and whether the last render drew a draft.
    can_bake: bool,
    bake_pipelines:
        std::collections::HashMap<(bool, bool, wgpu::TextureFormat), wgpu::RenderPipeline>,
    bakes: std::collections::HashMap<BakeKey, Bake>,
    bake_pacing: Option<BakePacing>,
    bake_report: BakeReport,
    mipmapper: Option<crate::mips::Mipmapper>,
}

/// A bake's cache key: material id, height scale and radius (as bits), and the bake's width.
type BakeKey = (u64, u32, u32, u32);

/// An ambient occlusion bake, whole or being drawn band by band ([`BakePacing`]): its rows
/// `0..rows_done` are drawn, and once all are, its mips are made and `group` binds it.
struct Bake {
    texture: wgpu::Texture,
    rows_done: u32,
    group: Option<wgpu::BindGroup>,
}

/// How the ambient occlusion bakes ([`crate::Shading::ao_baked`]) are spread over frames, for
/// an interactive viewer: a bake of a 1024² map at the default radius takes about 1.3 s on
/// lavapipe, and more in proportion to the radius, too long for one frame. Work is counted in
/// texel steps: the bake's texels times the radius in height-map texels (each texel's horizon
/// walks run over that many), which is what a bake costs, whatever its size.
/// Without pacing ([`Renderer::set_ao_bake_pacing`]`(None)`, as `relief render`, the bench and
/// the tests draw) each bake is drawn whole in the frame that first needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakePacing {
    /// The most work the draft may take: drawn whole at once, at the full bake's size halved
    /// until it fits, and shown until the full bake is done. A bake that fits it is drawn whole
    /// at once, with no draft.
    pub draft: f64,
    /// The work of the full bake drawn in each frame, in whole rows (at least one; none at 0,
    /// as while a slider is being dragged: each value would start a bake of its own).
    pub band: f64,
}

/// What the renders since the last [`Renderer::take_bake_report`] baked.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BakeReport {
    /// A draft was bound in place of an unfinished bake: draw another frame to go on with it.
    pub drew_draft: bool,
    /// The work drawn, drafts' and bands' ([`BakePacing`]'s texel steps).
    pub work: f64,
    /// The share of the unfinished bake's rows drawn (of the last one, if several).
    pub progress: f32,
}

/// A bake texel's work in [`BakePacing`]'s texel steps: the radius in the height map's texels,
/// over which its horizon walks run (at least one).
fn bake_steps(material: &crate::resources::GpuMaterial, radius: f32) -> f64 {
    let (w, h) = material.height_size;
    (radius as f64 * w.max(h) as f64).max(1.0)
}

/// The baked ambient occlusion maps' format: filterable, and half the bytes of R32Float.
const BAKED_AO_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R16Float;

/// The size of `height_size`'s sampled bake ([`MAX_BAKED_AO_SIZE`]).
pub fn baked_ao_size(height_size: (u32, u32)) -> (u32, u32) {
    let (mut w, mut h) = height_size;
    while w > MAX_BAKED_AO_SIZE || h > MAX_BAKED_AO_SIZE {
        w = (w / 2).max(1);
        h = (h / 2).max(1);
    }
    (w, h)
}

impl Renderer {
    /// `format` is the final target's format (sRGB for correct output); `samples` is 1 or 4.
    pub fn new(gpu: &Gpu, format: wgpu::TextureFormat, samples: u32) -> Renderer {
        let device = &gpu.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("relief surface shader"),
            source: wgpu::ShaderSource::Wgsl(crate::wgsl::mesh_wgsl().into()),
        });
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief globals"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(
                            std::mem::size_of::<Globals>() as u64
                        ),
                    },
                    count: None,
                },
                // GGX's directional-albedo table and its clamped bilinear sampler.
                crate::passes::fragment_texture_entry(1, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                // The environment's prefiltered specular cube and its trilinear sampler.
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::Cube,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let tex = |binding| crate::passes::fragment_texture_entry(binding, true);
        // The exact tracer's atlas (RGBA16Uint) is read with textureLoad only.
        let unsigned = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Uint,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief material"),
            entries: &[
                tex(0),
                tex(1),
                tex(2),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                unsigned(5),
                tex(6),
                tex(7),
                tex(8),
                tex(9),
            ],
        });
        let shadows = crate::shadow::ShadowMaps::new(device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("relief"),
            bind_group_layouts: &[
                Some(&globals_layout),
                Some(&material_layout),
                Some(&shadows.layout),
            ],
            immediate_size: 0,
        });
        // One material sampler per pair of wraps a material can ask for (SurfaceMode::wrap,
        // a glTF sampler's wrapS × wrapT).
        use relief_core::Wrap;
        let mode = |w: Wrap| match w {
            Wrap::Repeat => wgpu::AddressMode::Repeat,
            Wrap::Clamp => wgpu::AddressMode::ClampToEdge,
            Wrap::Mirror => wgpu::AddressMode::MirrorRepeat,
        };
        let all = [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror];
        let pairs = all.iter().flat_map(|&u| all.iter().map(move |&v| [u, v]));
        let samplers = pairs
            .map(|[u, v]| {
                let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("relief material"),
                    address_mode_u: mode(u),
                    address_mode_v: mode(v),
                    address_mode_w: wgpu::AddressMode::Repeat,
                    mag_filter: wgpu::FilterMode::Linear,
                    min_filter: wgpu::FilterMode::Linear,
                    mipmap_filter: wgpu::MipmapFilterMode::Linear,
                    // 8× anisotropic filtering keeps grazing views sharp on GPUs. Software rasterisers
                    // get plain trilinear: lavapipe's anisotropic path speckles isolated pixels where the
                    // traced UV jumps between layers (seen on `steep`).
                    anisotropy_clamp: if gpu.adapter.get_info().device_type == wgpu::DeviceType::Cpu
                    {
                        1
                    } else {
                        8
                    },
                    ..Default::default()
                });
                ([u, v], sampler)
            })
            .collect();
        // Height samples inside a march must be point estimates of the field at one LOD:
        // anisotropic filtering averages along the footprint's long axis (smearing steps), and
        // on lavapipe it adds per-pixel noise that shows as speckles on steep and relief.
        let height_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("relief height"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let dfg = crate::resources::dfg_texture(device, &gpu.queue, None)
            .create_view(&Default::default());
        // Clamped: the table's edge texels hold N·V and roughness near 0 and 1.
        let dfg_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("relief GGX directional albedo"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        // One black texel a face, bound while no environment is.
        let no_env = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("relief no environment"),
                size: wgpu::Extent3d {
                    width: 1,
                    height: 1,
                    depth_or_array_layers: 6,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba16Float,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::Cube),
                ..Default::default()
            });
        let env_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("relief environment cube"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        Renderer {
            device: device.clone(),
            queue: gpu.queue.clone(),
            no_env,
            env_sampler,
            background: None,
            dfg,
            dfg_ready: false,
            dfg_sampler,
            module,
            layout,
            pipelines: std::collections::HashMap::new(),
            globals_layout,
            material_layout,
            samplers,
            height_sampler,
            format,
            samples,
            attachments: None,
            material_groups: std::collections::HashMap::new(),
            shadows,
            can_bake: {
                let f = gpu.format_features(BAKED_AO_FORMAT);
                f.allowed_usages
                    .contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
                    && f.flags
                        .contains(wgpu::TextureFormatFeatureFlags::FILTERABLE)
            },
            bake_pipelines: std::collections::HashMap::new(),
            bakes: std::collections::HashMap::new(),
            bake_pacing: None,
            bake_report: BakeReport::default(),
            mipmapper: None,
        }
    }

    /// `material`'s ambient occlusion at every texel centre of its height map, row by row, for
    /// `height_scale` and `radius` (UV units), from the GPU in f32: the bake that
    /// [`crate::Shading::ao_baked`] samples (times the material's own occlusion map, if it has
    /// one), as `relief texture ao --gpu` writes it. Its f64 reference is
    /// `relief_core::trace::ambient_occlusion_map` with 8 azimuths.
    pub fn bake_ambient_occlusion(
        &mut self,
        gpu: &Gpu,
        material: &crate::resources::GpuMaterial,
        height_scale: f32,
        radius: f32,
    ) -> crate::error::Result<Vec<f32>> {
        let format = wgpu::TextureFormat::R32Float;
        if !gpu.renders_into(format) {
            return Err(crate::error::RenderError::NoFloatTarget {
                backend: format!("{:?}", gpu.adapter.get_info().backend),
                format,
                what: "the ambient occlusion bake",
            });
        }
        let (w, h) = material.height_size;
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("relief ambient occlusion bake (read back)"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        self.bake_ao(
            &mut encoder,
            (height_scale, radius),
            material,
            &texture,
            0..h,
        );
        gpu.queue.submit([encoder.finish()]);
        let bytes = crate::readback::read_texture(gpu, &texture)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Whether `scene` draws its ambient occlusion from bakes ([`crate::Shading::ao_baked`]):
    /// AO on, for a parallax technique, on a tiling material (a silhouette's outside is empty,
    /// which one repeat cannot hold), where the adapter can render the maps; otherwise the
    /// horizons are walked per pixel.
    fn bakes_ao(&self, scene: &Scene) -> bool {
        let s = &scene.shading;
        s.ao_baked
            && s.ao_radius > 0.0
            && s.technique.uses_height()
            && !s.silhouette
            && self.can_bake
    }

    /// How bakes are spread over frames from now on ([`BakePacing`]; `None`: whole at once).
    pub fn set_ao_bake_pacing(&mut self, pacing: Option<BakePacing>) {
        self.bake_pacing = pacing;
    }

    /// What the renders since the last call baked ([`BakeReport`]), and starts anew.
    pub fn take_bake_report(&mut self) -> BakeReport {
        std::mem::take(&mut self.bake_report)
    }

    /// The material bind group of `material` with its occlusion map replaced by its baked
    /// ambient occlusion (times its own map) for `scene`'s height scale and radius, baking it
    /// into `encoder` first if it is not cached: whole, or under [`BakePacing`] one more band
    /// of it, with a draft bound until it is done.
    fn baked_group(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        material: &crate::resources::GpuMaterial,
    ) -> wgpu::BindGroup {
        let s = &scene.shading;
        let params = (s.height_scale.max(0.0), s.ao_radius);
        let key = |w: u32| (material.id, params.0.to_bits(), params.1.to_bits(), w);
        let (w, h) = baked_ao_size(material.height_size);
        if let Some(group) = self.bakes.get(&key(w)).and_then(|b| b.group.clone()) {
            return group;
        }
        let steps = bake_steps(material, s.ao_radius);
        let work = |(w, h): (u32, u32)| w as f64 * h as f64 * steps;
        let pacing = self.bake_pacing.unwrap_or(BakePacing {
            draft: f64::INFINITY,
            band: f64::INFINITY,
        });
        let rows = if work((w, h)) <= pacing.draft {
            h
        } else if pacing.band > 0.0 {
            ((pacing.band / work((w, 1))) as u32).clamp(1, h)
        } else {
            0
        };
        if rows > 0 {
            if let Some(group) = self.bake_rows(encoder, params, material, (w, h), rows) {
                return group;
            }
        }
        let done = self.bakes.get(&key(w)).map_or(0, |b| b.rows_done);
        self.bake_report.progress = done as f32 / h as f32;
        // The full bake is unfinished: a draft that fits the pacing's, drawn whole.
        self.bake_report.drew_draft = true;
        let (mut dw, mut dh) = (w, h);
        while work((dw, dh)) > pacing.draft && (dw > 1 || dh > 1) {
            dw = (dw / 2).max(1);
            dh = (dh / 2).max(1);
        }
        self.bake_rows(encoder, params, material, (dw, dh), dh)
            .expect("a bake of all its rows is whole")
    }

    /// Draws `rows` more rows of `material`'s bake of `size` for (height scale, radius),
    /// making its texture first; once its last row is drawn, its mips and its bind group, which
    /// it returns. The cache keeps 8 bakes: when full, it keeps only those for these parameters.
    fn bake_rows(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        params: (f32, f32),
        material: &crate::resources::GpuMaterial,
        (w, h): (u32, u32),
        rows: u32,
    ) -> Option<wgpu::BindGroup> {
        let key = (material.id, params.0.to_bits(), params.1.to_bits(), w);
        if let Some(bake) = self.bakes.get(&key) {
            if bake.group.is_some() {
                return bake.group.clone();
            }
        } else {
            if self.bakes.len() >= 8 {
                self.bakes
                    .retain(|k, _| (k.0, k.1, k.2) == (key.0, key.1, key.2));
            }
            let texture = self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("relief baked ambient occlusion"),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: w.max(h).max(1).ilog2() + 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: BAKED_AO_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            let bake = Bake {
                texture,
                rows_done: 0,
                group: None,
            };
            self.bakes.insert(key, bake);
        }
        let (texture, from) = {
            let bake = &self.bakes[&key];
            (bake.texture.clone(), bake.rows_done)
        };
        let to = (from + rows).min(h);
        self.bake_ao(encoder, params, material, &texture, from..to);
        self.bake_report.work += w as f64 * (to - from) as f64 * bake_steps(material, params.1);
        self.bakes.get_mut(&key).unwrap().rows_done = to;
        if to < h {
            return None;
        }
        let mipmapper = self
            .mipmapper
            .get_or_insert_with(|| crate::mips::Mipmapper::new(&self.device));
        mipmapper.generate(
            &self.device,
            encoder,
            &texture,
            crate::mips::MipFilter::Mean,
        );
        let baked = texture.create_view(&Default::default());
        let group = self.make_material_bind_group_with(material, &baked);
        self.bakes.get_mut(&key).unwrap().group = Some(group.clone());
        Some(group)
    }

    /// Draws `material`'s ambient occlusion for (height scale, radius) at every texel centre
    /// of `rows` into level 0 of `texture` (`fs_bake_ao` in mesh/ao.wgsl; R16Float or R32Float),
    /// clearing the rest of it if `rows` starts at row 0 and keeping it otherwise.
    fn bake_ao(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        (height_scale, radius): (f32, f32),
        material: &crate::resources::GpuMaterial,
        texture: &wgpu::Texture,
        rows: std::ops::Range<u32>,
    ) {
        let (w, h) = material.height_size;
        let format = texture.format();
        let key = (
            w.is_power_of_two() && h.is_power_of_two(),
            material.has_occlusion,
            format,
        );
        if !self.bake_pipelines.contains_key(&key) {
            let b = |on: bool| if on { 1.0 } else { 0.0 };
            let constants = [("TILE_POW2", b(key.0)), ("OCCLUSION_MAP", b(key.1))];
            let pipeline = crate::passes::fullscreen_pipeline_with(
                &self.device,
                &self.module,
                &self.layout,
                ("vs_fullscreen", "fs_bake_ao"),
                format,
                &constants,
            );
            self.bake_pipelines.insert(key, pipeline);
        }
        let pipeline = self.bake_pipelines[&key].clone();
        let size = (texture.width(), texture.height());
        let globals = Globals::for_bake(height_scale, radius, material, size);
        let globals_bg = self.globals_group(&globals, None);
        let material_bg = self.material_bind_group(material);
        let level0 = texture.create_view(&wgpu::TextureViewDescriptor {
            base_mip_level: 0,
            mip_level_count: Some(1),
            ..Default::default()
        });
        let load = if rows.start == 0 {
            wgpu::LoadOp::Clear(wgpu::Color::WHITE)
        } else {
            wgpu::LoadOp::Load
        };
        let mut pass =
            crate::passes::colour_pass(encoder, "relief ambient occlusion bake", &level0, load);
        pass.set_scissor_rect(0, rows.start, size.0, rows.len() as u32);
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &globals_bg, &[]);
        pass.set_bind_group(1, &material_bg, &[]);
        pass.set_bind_group(2, self.shadows.empty_group(), &[]);
        pass.draw(0..3, 0..1);
    }

    /// The colour format it draws into.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Its samples per pixel.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Creates the depth (and MSAA colour) attachments for targets of `size` now rather than
    /// at the first [`Renderer::render`] into such a target, so that a caller can catch the
    /// allocation failing ([`Gpu::catch_out_of_memory`]); `render` itself returns nothing.
    pub fn prepare(&mut self, size: (u32, u32)) {
        self.attachments(size);
    }

    /// Bytes of the attachments [`Renderer::prepare`] creates for targets of `size`.
    pub fn attachment_bytes(&self, size: (u32, u32)) -> u64 {
        let pixels = size.0 as u64 * size.1 as u64 * self.samples as u64;
        let colour = if self.samples > 1 {
            self.format.block_copy_size(None).unwrap_or(4) as u64
        } else {
            0
        };
        let depth = DEPTH_FORMAT
            .block_copy_size(Some(wgpu::TextureAspect::DepthOnly))
            .unwrap_or(4) as u64;
        pixels * (colour + depth)
    }

    fn attachments(&mut self, size: (u32, u32)) -> &Attachments {
        if self.attachments.as_ref().map(|a| a.size) != Some(size) {
            let make = |label, format, samples| {
                self.device
                    .create_texture(&wgpu::TextureDescriptor {
                        label: Some(label),
                        size: wgpu::Extent3d {
                            width: size.0,
                            height: size.1,
                            depth_or_array_layers: 1,
                        },
                        mip_level_count: 1,
                        sample_count: samples,
                        dimension: wgpu::TextureDimension::D2,
                        format,
                        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                        view_formats: &[],
                    })
                    .create_view(&Default::default())
            };
            let msaa =
                (self.samples > 1).then(|| make("relief msaa colour", self.format, self.samples));
            let depth = make("relief depth", DEPTH_FORMAT, self.samples);
            self.attachments = Some(Attachments { size, msaa, depth });
        }
        self.attachments.as_ref().unwrap()
    }

    /// Records the drawing of `scene` into `target` (a view of a texture of this renderer's
    /// format), clearing it first. Uniforms live in a buffer created for this call, so several
    /// calls may be recorded before one submit.
    pub fn render(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        scene: &Scene,
    ) {
        self.render_timed(encoder, target, scene, None)
    }

    /// [`Renderer::render`] with GPU timestamps written at the start and end of the pass (the
    /// adapter must have `TIMESTAMP_QUERY`).
    pub fn render_timed(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        scene: &Scene,
        timestamps: Option<wgpu::RenderPassTimestampWrites>,
    ) {
        let tex = target.texture();
        let size = (tex.width(), tex.height());
        let draws = self.prepare_draws(encoder, scene, size);
        let att = self.attachments(size);
        let (view, resolve_target) = match &att.msaa {
            Some(msaa) => (msaa, Some(target)),
            None => (target, None),
        };
        let c = scene.clear;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("relief surface"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    // With a scissor the rest of the target is kept: load it (from the MSAA
                    // buffer, which is stored for that reason, when multisampling).
                    load: if scene.scissor.is_some() {
                        wgpu::LoadOp::Load
                    } else {
                        wgpu::LoadOp::Clear(wgpu::Color {
                            r: c[0],
                            g: c[1],
                            b: c[2],
                            a: c[3],
                        })
                    },
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &att.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        Self::draw(&mut pass, &draws);
    }

    /// The first half of [`Renderer::render`], for drawing into a render pass of your own:
    /// records what must come before the pass into `encoder` (the objects' shadow maps, ambient
    /// occlusion bakes) and returns each object's pipeline and bind groups for a target of
    /// `target_size`. [`Renderer::draw`] then draws them into the pass.
    pub fn prepare_draws(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        target_size: (u32, u32),
    ) -> PreparedDraws {
        let size = (target_size.0.max(1), target_size.1.max(1));
        let aspect = match scene.viewport {
            Some([_, _, w, h]) => w as f32 / h.max(1) as f32,
            None => size.0 as f32 / size.1 as f32,
        };
        if scene.shading.brdf == crate::Brdf::Ggx && !self.dfg_ready {
            let table = relief_core::brdf::dfg_table();
            self.dfg = crate::resources::dfg_texture(&self.device, &self.queue, Some(table))
                .create_view(&Default::default());
            self.dfg_ready = true;
        }
        // The casters' shadow maps first (their own passes), then the surface pass reads them.
        let (shadow_bg, object_shadows) = self.shadows.record(encoder, scene);
        // A material loaded without its exact fields (GpuMaterial::deferred) gets them before
        // the first draw that reads them, the ambient occlusion's bake included.
        for o in scene.objects {
            let key = PipelineKey::new(scene, o, 0, false);
            if key.technique == Technique::Exact || key.shadows == Shadows::Exact || key.ao {
                o.material.ensure_exact_fields(&self.device, &self.queue);
            }
        }
        let baked = self.bakes_ao(scene);
        // Per object: its pipeline (the UV-set flag belongs to the mesh), its uniforms (in a
        // buffer made for this call, so several calls may be recorded before one submit) and its
        // material's bind group.
        let draws = draw_order(scene)
            .into_iter()
            .map(|o| {
                let globals_bg =
                    self.globals_group(&Globals::new(scene, o, aspect), scene.environment);
                let material = if baked {
                    self.baked_group(encoder, scene, o.material)
                } else {
                    self.material_bind_group(o.material)
                };
                ObjectDraw {
                    pipeline: self.pipeline(PipelineKey::new(scene, o, object_shadows, baked)),
                    globals: globals_bg,
                    material,
                    vertices: o.mesh.vertices.clone(),
                    indices: o.mesh.indices.clone(),
                    index_count: o.mesh.index_count,
                }
            })
            .collect();
        let viewport = scene.viewport.map(|[x, y, w, h]| {
            let (x, y) = (x.min(size.0 - 1), y.min(size.1 - 1));
            [x, y, w.clamp(1, size.0 - x), h.clamp(1, size.1 - y)]
        });
        let scissor = scene.scissor.map(|[x, y, w, h]| {
            let (x, y) = (x.min(size.0), y.min(size.1));
            [x, y, w.min(size.0 - x), h.min(size.1 - y)]
        });
        let background = self.background_draw(scene, aspect);
        PreparedDraws {
            background,
            objects: draws,
            shadows: shadow_bg,
            viewport,
            scissor,
        }
    }

    /// The second half of [`Renderer::render`]: draws what [`Renderer::prepare_draws`] made into
    /// `pass`, whose colour target has this renderer's [`format`](Renderer::format) and
    /// [`samples`](Renderer::samples), and whose depth attachment is [`DEPTH_FORMAT`] with the
    /// same sample count, cleared to 1 (nearer is less).
    pub fn draw(pass: &mut wgpu::RenderPass<'_>, draws: &PreparedDraws) {
        if let Some([x, y, w, h]) = draws.viewport {
            pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
        }
        if let Some([x, y, w, h]) = draws.scissor {
            if w == 0 || h == 0 {
                return;
            }
            pass.set_scissor_rect(x, y, w, h);
        }
        if let Some((pipeline, bg)) = &draws.background {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bg, &[]);
            pass.draw(0..3, 0..1);
        }
        for o in &draws.objects {
            pass.set_pipeline(&o.pipeline);
            pass.set_bind_group(0, &o.globals, &[]);
            pass.set_bind_group(1, &o.material, &[]);
            pass.set_bind_group(2, &draws.shadows, &[]);
            pass.set_vertex_buffer(0, o.vertices.slice(..));
            pass.set_index_buffer(o.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..o.index_count, 0, 0..1);
        }
    }
}

/// The order `scene`'s objects are drawn in: the opaque and cut-out ones as given, then the
/// blended ones back to front by the view depth of their bounds' centre (each blends over what
/// lies behind it; glTF 2.0 §3.9.6 leaves the order to the client, and this is the usual one,
/// exact for objects that do not overlap in depth).
fn draw_order<'s>(scene: &'s Scene<'s>) -> Vec<&'s Object<'s>> {
    let blended = |o: &Object| o.material.surface.alpha == AlphaMode::Blend;
    let mut order: Vec<&Object> = scene.objects.iter().filter(|o| !blended(o)).collect();
    let view = scene.camera.view();
    let mut far_first: Vec<(f32, &Object)> = scene
        .objects
        .iter()
        .filter(|o| blended(o))
        .map(|o| {
            let (lo, hi) = o.mesh.bounds;
            (
                view.transform_point3(o.model.transform_point3((lo + hi) * 0.5))
                    .z,
                o,
            )
        })
        .collect();
    // View space looks down −z: the farthest has the most negative z.
    far_first.sort_by(|a, b| a.0.total_cmp(&b.0));
    order.extend(far_first.into_iter().map(|(_, o)| o));
    order
}

/// One object's draw: its pipeline, bind groups and buffers.
struct ObjectDraw {
    pipeline: wgpu::RenderPipeline,
    globals: wgpu::BindGroup,
    material: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// A scene made ready to draw ([`Renderer::prepare_draws`]): what [`Renderer::draw`] records
/// into a render pass.
pub struct PreparedDraws {
    /// The environment behind the scene, drawn first.
    background: Option<(wgpu::RenderPipeline, wgpu::BindGroup)>,
    objects: Vec<ObjectDraw>,
    shadows: wgpu::BindGroup,
    viewport: Option<[u32; 4]>,
    scissor: Option<[u32; 4]>,
}

impl Renderer {
    /// The pipeline of `key`, compiled on first use: a frame that switches a setting pays one
    /// shader compile (tens of milliseconds on lavapipe), once.
    fn pipeline(&mut self, key: PipelineKey) -> wgpu::RenderPipeline {
        if let Some(p) = self.pipelines.get(&key) {
            return p.clone();
        }
        let fs = if key.depth_offset {
            "fs_depth"
        } else {
            "fs_main"
        };
        let label = format!("relief {key:?}");
        let pipeline = self
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(&label),
                layout: Some(&self.layout),
                vertex: wgpu::VertexState {
                    module: &self.module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(Vertex::layout())],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    // Double-sided unless the material says otherwise: a single quad must be
                    // visible from both sides (the shader flips the frame of back faces).
                    cull_mode: key.cull_back.then_some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    // A blended surface is seen through: it must not hide what is drawn
                    // behind it after it (blended objects are drawn back to front).
                    depth_write_enabled: Some(key.alpha != 2),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: self.samples,
                    mask: !0,
                    alpha_to_coverage_enabled: false,
                },
                fragment: Some(wgpu::FragmentState {
                    module: &self.module,
                    entry_point: Some(fs),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &key.constants(),
                        ..Default::default()
                    },
                    targets: &[Some(wgpu::ColorTargetState {
                        format: self.format,
                        // `c · a + behind · (1 − a)` in linear light (the target is linear or
                        // sRGB-encoded by the hardware after blending).
                        blend: (key.alpha == 2).then_some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
        self.pipelines.insert(key, pipeline.clone());
        pipeline
    }

    /// Group 0 holding `globals`, in a buffer of its own (so that several calls may be
    /// recorded before one submit).
    fn globals_group(
        &self,
        globals: &Globals,
        env: Option<&crate::GpuEnvironment>,
    ) -> wgpu::BindGroup {
        let buffer = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("relief globals"),
                contents: bytemuck::bytes_of(globals),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("relief globals"),
            layout: &self.globals_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&self.dfg),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&self.dfg_sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(
                        env.map_or(&self.no_env, |e| &e.cube),
                    ),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::Sampler(&self.env_sampler),
                },
            ],
        })
    }

    /// The environment background's draw for `scene` (`None` unless it has an environment
    /// and asks for it as its background).
    fn background_draw(
        &mut self,
        scene: &Scene,
        aspect: f32,
    ) -> Option<(wgpu::RenderPipeline, wgpu::BindGroup)> {
        let env = scene.environment.filter(|_| scene.shading.env_background)?;
        if self.background.is_none() {
            self.background = Some(crate::env::background_pipeline(
                &self.device,
                self.format,
                self.samples,
                DEPTH_FORMAT,
            ));
        }
        let (layout, pipeline) = self.background.as_ref().unwrap();
        let params = crate::env::background_params(
            scene.camera.view(),
            scene.camera.projection(aspect),
            scene.shading.env_rotation,
            scene.shading.env_intensity,
        );
        let bg = crate::env::bind_group(&self.device, layout, &env.source, &env.sampler, &params);
        Some((pipeline.clone(), bg))
    }

    /// The material's bind group, made once per material (cached by its id; a few live at a
    /// time, so the cache is simply cleared when it grows).
    fn material_bind_group(&mut self, m: &crate::resources::GpuMaterial) -> wgpu::BindGroup {
        // Keyed by whether the exact fields are built too: a group made with their
        // placeholder is not the one to draw them with.
        let key = (m.id, m.exact_fields().is_some());
        if let Some(bg) = self.material_groups.get(&key) {
            return bg.clone();
        }
        if self.material_groups.len() >= 16 {
            self.material_groups.clear();
        }
        let bg = self.make_material_bind_group(m);
        self.material_groups.insert(key, bg.clone());
        bg
    }

    fn make_material_bind_group(&self, m: &crate::resources::GpuMaterial) -> wgpu::BindGroup {
        self.make_material_bind_group_with(m, &m.occlusion)
    }

    /// The material's bind group with `occlusion` as its occlusion map.
    fn make_material_bind_group_with(
        &self,
        m: &crate::resources::GpuMaterial,
        occlusion: &wgpu::TextureView,
    ) -> wgpu::BindGroup {
        let view = |binding, v| wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::TextureView(v),
        };
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("relief material"),
            layout: &self.material_layout,
            entries: &[
                view(0, &m.albedo),
                view(1, &m.normal),
                view(2, &m.height),
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::Sampler(&self.samplers[&m.surface.wrap]),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::Sampler(&self.height_sampler),
                },
                view(5, m.fields_view()),
                view(6, occlusion),
                view(7, &m.roughness),
                view(8, &m.metallic),
                view(9, &m.emissive),
            ],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::{baked_ao_size, MAX_BAKED_AO_SIZE};

    #[test]
    fn large_maps_bake_at_a_halved_size_that_fits() {
        assert_eq!(baked_ao_size((1024, 1024)), (1024, 1024));
        assert_eq!(baked_ao_size((300, 200)), (300, 200));
        assert_eq!(baked_ao_size((4096, 4096)), (1024, 1024));
        assert_eq!(baked_ao_size((3000, 500)), (750, 125));
        assert_eq!(baked_ao_size((8192, 2)), (1024, 1));
        for size in [(1025, 7), (2049, 4096), (16384, 16384)] {
            let (w, h) = baked_ao_size(size);
            assert!(w <= MAX_BAKED_AO_SIZE && h <= MAX_BAKED_AO_SIZE && w >= 1 && h >= 1);
        }
    }
}
