// What every module of the surface shader shares: the pipeline's specialisation constants
// (overrides, set per technique and option by renderer.rs), the constants that mirror Rust enums and
// limits (CPU tests check each), the per-draw uniforms and the material's textures.

const MAX_LIGHTS: u32 = 8u;

// Keep in sync with `Technique` in scene.rs.
const TECH_FLAT: u32 = 0u;
const TECH_NORMAL: u32 = 1u;
const TECH_PARALLAX: u32 = 2u;
const TECH_STEEP: u32 = 3u;
const TECH_POM: u32 = 4u;
const TECH_RELIEF: u32 = 5u;
const TECH_EXACT: u32 = 6u;

// Every switch of this shader is a pipeline-overridable constant, not a uniform: each
// combination drawn gets its own pipeline with the code it does not use folded away
// (renderer.rs, `PipelineKey`). An uber-shader with uniform switches pays for its largest branch
// everywhere. Measured on lavapipe (bench quad, 960×540): normal mapping took 132 ms through the
// uber-shader against 25 ms with the technique specialised; the shadow march present but switched
// off doubled POM's time (133 against 64 ms on the bricks at 30°); the debug views' switch cost
// another 10–20 %, and the four flags below 12–22 % of normal's and POM's (2–10 % of exact's).
// On a GPU, an uber-shader's register allocation is sized for its worst branch (the exact
// tracer's loop) and costs every technique occupancy.
override TECHNIQUE: u32 = TECH_EXACT;
override DEBUG_VIEW: u32 = DEBUG_NONE;
// --shadows: self-shadowing toward each light, SHADOW_* (`Shadows` in scene.rs).
override SHADOWS: u32 = SHADOW_OFF;
// --offset-limit (Welsh 2004), for `parallax`.
override OFFSET_LIMIT: bool = false;
// --silhouette: discard where the traced UV leaves [0, 1] ([0, uv_scale] tiled).
override SILHOUETTE: bool = false;
// --light-angle > 0 under --shadows exact: penumbrae, lights as discs (penumbra_share).
override PENUMBRA: bool = false;
// --ao: the ambient term is dimmed by the height field's ambient occlusion (ambient_occlusion).
override AO: bool = false;
// The material has an ambient occlusion map (occlusion_map), which multiplies the ambient term.
override OCCLUSION_MAP: bool = false;
// The material emits light: globals.emissive times emissive_map, added whatever lights it.
override EMISSIVE: bool = false;
// Azimuths of the ambient occlusion's horizons (relief_core::trace::AO_DIRECTIONS).
const AO_DIRECTIONS: u32 = 8u;
// Toksvig specular correction from the normal map's mips (--toksvig, on by default).
override TOKSVIG: bool = true;
// The albedo has its own texture coordinates (a glTF base colour on another TEXCOORD set).
override ALBEDO_UV1: bool = false;
// The height map's sides are powers of two, so `exact` finds its cells with shifts and masks
// instead of locating the tile every step (4–10 % of exact's time on lavapipe, 1024² maps).
override TILE_POW2: bool = false;
// The most fields (mip levels) an exact pyramid atlas holds (Globals::fields).
const MAX_FIELDS: u32 = 16u;
// What the material's alpha (the base colour's times the vertex colour's) does
// (relief_core::AlphaMode, glTF 2.0 §3.9.6): ignored, a cutout at globals.pbr.z, or blended
// (the pipeline blends and does not write depth).
override ALPHA_MODE: u32 = ALPHA_OPAQUE;
const ALPHA_OPAQUE: u32 = 0u;
const ALPHA_MASK: u32 = 1u;
const ALPHA_BLEND: u32 = 2u;
// KHR_materials_unlit: the base colour is the colour seen, no light changes it.
override UNLIT: bool = false;
// Image-based lighting (env.rs): the environment's irradiance (spherical harmonics) and its
// prefiltered specular cube replace the uniform ambient sky.
override ENV: bool = false;
// Triplanar mapping (triplanar.wgsl) instead of the mesh's texture coordinates; a parallax
// technique traces each plane in its own tangent frame. The renderer turns off what reads the
// height field at one texture coordinate (its self-shadows, --ao, the silhouette cut).
override TRIPLANAR: bool = false;
// The normal map holds X and Y as unorm (BC5 uploaded as a texture file gave it): Z is rebuilt.
override NORMAL_RG: bool = false;
// The normal map is 8-bit (RGBA8 unorm, from an 8-bit file): xyz = direction · ½ + ½.
override NORMAL_UNORM8: bool = false;
// The specular model (Shading::brdf): Blinn-Phong or GGX metallic-roughness.
override BRDF: u32 = BRDF_BLINN_PHONG;
const BRDF_BLINN_PHONG: u32 = 0u;
const BRDF_GGX: u32 = 1u;
// relief_render::MIN_ROUGHNESS: below it α² falls under f32's resolution of 1 − (n·h)².
const MIN_ROUGHNESS: f32 = 0.045;
// Objects cast shadows (shadow.rs): each light is dimmed by its shadow maps at the traced point,
// OBJECT_SHADOWS_*: hard, or with penumbrae for lights with a size. Specialised, since
// llvmpipe runs every masked branch: the penumbra code present but not taken cost a hard
// shadow's frame 2.5 times its time.
override OBJECT_SHADOWS: u32 = OBJECT_SHADOWS_OFF;
const OBJECT_SHADOWS_OFF: u32 = 0u;
const OBJECT_SHADOWS_HARD: u32 = 1u;
const OBJECT_SHADOWS_SOFT: u32 = 2u;

// Keep in sync with `DebugView` in scene.rs.
const DEBUG_NONE: u32 = 0u;
const DEBUG_NORMALS: u32 = 1u;
const DEBUG_TANGENTS: u32 = 2u;
const DEBUG_BITANGENTS: u32 = 3u;
const DEBUG_UV: u32 = 4u;
const DEBUG_HEIGHT: u32 = 5u;
const DEBUG_STEPS: u32 = 6u;
const DEBUG_DEPTH: u32 = 7u;
// Raw (u, v, depth, samples) for a float target: what `relief bench` reads back.
const DEBUG_HIT: u32 = 8u;
// Composed on the CPU from DEBUG_HIT and the reference tracer; the shader draws it lit.
const DEBUG_ERROR: u32 = 9u;
// The first light's visibility through the height field (white lit).
const DEBUG_SHADOW: u32 = 10u;
// Raw (u, v, shift) for a float target: the ray traced, for the CPU reference off the quad.
const DEBUG_RAY: u32 = 11u;
// The footprint's level `exact` traces, as a heat colour.
const DEBUG_LOD: u32 = 12u;
// Raw (level, 0, 0, 0) for a float target: the level as traced, bias applied, before clamping.
const DEBUG_LEVEL: u32 = 13u;

// Keep in sync with `Shadows` in scene.rs.
const SHADOW_OFF: u32 = 0u;
const SHADOW_SOFT: u32 = 1u;
const SHADOW_EXACT: u32 = 2u;

// How near the shaded point (texels, along the light ray) an exact shadow ray's first hit must be
// for the point to count as lit: f32 puts the point within about 1e-3 texel of the surface, and
// a point a hair below a surface the light grazes would otherwise shadow itself. Equal to
// relief_core::trace::SHADOW_TOLERANCE (a CPU test checks).
const SHADOW_TOLERANCE: f32 = 0.1;

// Penumbrae (PENUMBRA): a light disc's lower edge is taken no lower than MIN_HORIZON (radians,
// 1°) above the horizon, so that the walk has an end. Equal to relief_core::trace's MIN_HORIZON
// (a CPU test checks).
const MIN_HORIZON: f32 = 0.017453292;
// The most strips a penumbra's disc is cut into (renderer.rs's MAX_PENUMBRA_PLANES).
const MAX_PENUMBRA_PLANES: u32 = 8u;
const PI: f32 = 3.14159265;

// Levels the exact tracer descends at once when the ray enters a cell's bound. One level is the
// textbook step; three measured fewest reads on relief's bench scenes (the finer bound is still a
// bound, so any step count is exact: a larger one only skips less empty space).
const DESCENT: i32 = 3;

struct Light {
    // View-space homogeneous position: w = 1 for a point light, w = 0 for a directional one
    // (xyz = the direction toward it).
    position: vec4<f32>,
    // Linear RGB colour; w = intensity.
    color: vec4<f32>,
    // x = angular radius as seen from the surface, radians (half its --light-angle): the
    // penumbrae of exact shadows; y = a point light's sphere radius in world units, which the rigid view keeps (0: none),
    // which decides the angle per point instead (light_radius); z = the spot cone's offset
    // (1 without a cone).
    params: vec4<f32>,
    // xyz = a spot's axis (view space, the way it shines), w = its cone's scale (0 without).
    cone: vec4<f32>,
    // x = the fall-off's bias b in I / (b + d²), y = the range (0: unbounded).
    falloff: vec4<f32>,
}

// A light's fall-off at `to_light` (view space, from the point; d2 = its squared length, 0
// for a directional light): intensity over (b + d²), within its range by KHR_lights_punctual's
// window clamp(1 − (d / range)⁴, 0, 1), inside a spot's cone by the square of
// clamp(cos θ · scale + offset, 0, 1) (the extension's implementation note).
fn light_falloff(light: Light, to_light: vec3<f32>, d2: f32) -> f32 {
    var a = light.color.w / (light.falloff.x + d2);
    if light.falloff.y > 0.0 && light.position.w > 0.0 {
        let r = d2 / (light.falloff.y * light.falloff.y);
        a *= clamp(1.0 - r * r, 0.0, 1.0);
    }
    if light.cone.w > 0.0 && light.position.w > 0.0 {
        let cd = dot(light.cone.xyz, -normalize(to_light));
        let s = clamp(cd * light.cone.w + light.params.z, 0.0, 1.0);
        a *= s * s;
    }
    return a;
}

// A light's angular radius as seen from a point `to_light` away from it (view space): a
// sphere light's, asin(r / d), else its fixed one.
fn light_radius(light: Light, to_light: vec3<f32>) -> f32 {
    if light.params.y > 0.0 {
        return asin(min(light.params.y / max(length(to_light), 1e-6), 1.0));
    }
    return light.params.x;
}

// Mirrors `Globals` in renderer.rs; a CPU test checks size and offsets against naga's layout.
struct Globals {
    model_view: mat4x4<f32>,
    clip_from_model: mat4x4<f32>,
    // Inverse transpose of the model-view's 3×3, padded to a mat4. Normals need it; tangents do
    // not (they are surface directions and transform with the model-view itself).
    normal_matrix: mat4x4<f32>,
    // View → clip, for the depth of traced points (--depth-offset).
    projection: mat4x4<f32>,
    lights: array<Light, 8>,
    // rgb = ambient light colour.
    ambient: vec4<f32>,
    // x = height scale (UV units), y = specular exponent, z = specular strength,
    // w = sign of det(model-view): a mirroring transform flips the handedness of every frame.
    params: vec4<f32>,
    // x = the height map's maximum, y = its minimum (at load time); zw = its size in texels.
    material: vec4<f32>,
    light_count: u32,
    layers_min: u32,
    layers_max: u32,
    refine_steps: u32,
    // Soft-shadow penumbra sharpness (Tatarchuk 2006's scale on the occluder height).
    shadow_sharpness: f32,
    // Vertical strips a light's disc is cut into for its penumbra, each behind its own
    // horizon (penumbra_share), 1..=MAX_PENUMBRA_PLANES.
    penumbra_planes: u32,
    field_count: u32,
    // Added to the footprint's level before `exact` picks its fields (--lod-bias).
    lod_bias: f32,
    // The fields the exact tracer intersects, one per mip level (relief_core::field): per
    // field (x, y) = its atlas's corner in the shared one, z = its atlas's width (twice its
    // padded width), w = its level-0 rows | top level << 16; `field_count` of them.
    fields: array<vec4<u32>, MAX_FIELDS>,
    // Of each octave of footprint, the share over which `exact` blends two levels' traces
    // (relief_core::field::LOD_BLEND).
    lod_blend: f32,
    // --ao's radius in UV units: how far from a point the field can hide its sky.
    ao_radius: f32,
    // The material's repeats across the mesh's UVs (--uv-scale): both sets are multiplied by it
    // here, before anything reads them, so every technique, the exact pyramid's tiling and the
    // screen-space gradients see the tiled coordinates.
    uv_scale: vec2<f32>,
    // GGX (BRDF_GGX): x = perceptual roughness (MIN_ROUGHNESS..=1), y = metallic; z = the
    // alpha cutoff (ALPHA_MASK).
    pbr: vec4<f32>,
    // rgb = the material's emission factor (EMISSIVE).
    emissive: vec4<f32>,
    // View → world, for the environment's lookups (ENV).
    world_from_view: mat4x4<f32>,
    // The irradiance's SH coefficients, band factors folded in (relief_core::env::Sh9).
    env_sh: array<vec4<f32>, 9>,
    // x = intensity, y, z = sin, cos of the rotation about +Y, w = the cube's last level.
    env: vec4<f32>,
    // Triplanar mapping: x = repeats per object-space unit, y = the blend's sharpness.
    mapping: vec4<f32>,
}

@group(0) @binding(0) var<uniform> globals: Globals;
// GGX's directional albedo (relief_core::brdf::dfg_table): the (A, B) of the lobe's
// reflectance F0 · A + B under a uniform sky, texel (i, j) at √(N·V) = i / (n − 1) and
// roughness j / (n − 1), through a clamped bilinear sampler (dfg_albedo).
@group(0) @binding(1) var dfg_table: texture_2d<f32>;
@group(0) @binding(2) var dfg_sampler: sampler;
// The environment's specular cube: level k is GGX-prefiltered for roughness k / last level.
@group(0) @binding(3) var env_cube: texture_cube<f32>;
@group(0) @binding(4) var env_sampler: sampler;
@group(1) @binding(0) var albedo_map: texture_2d<f32>;
@group(1) @binding(1) var normal_map: texture_2d<f32>;

// The unit vector from a view-space point toward the eye: along the view axis for an
// orthographic projection (its last row is (0, 0, 0, 1)), else toward the origin.
fn to_eye(view_pos: vec3<f32>) -> vec3<f32> {
    if globals.projection[3][3] > 0.5 {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    return normalize(-view_pos);
}

// A normal map texel as (the normal, the length of the mean normal): the floats relief decoded
// on the CPU as they are, for NORMAL_UNORM8 the same as 8-bit unorms (`xyz * 2 - 1`; the
// shading normalises, as it does the filtered floats), or for NORMAL_RG a BC5 texel's X and Y
// (`rg * 2 - 1`) with Z rebuilt as `sqrt(1 - x² - y²)`, the length 1 (its mips hold unit
// normals: Toksvig sees no spread).
fn normal_texel(t: vec4<f32>) -> vec4<f32> {
    if NORMAL_RG {
        let xy = t.xy * 2.0 - 1.0;
        return vec4<f32>(xy, sqrt(max(0.0, 1.0 - dot(xy, xy))), 1.0);
    }
    if NORMAL_UNORM8 {
        return vec4<f32>(t.xyz * 2.0 - 1.0, t.w);
    }
    return t;
}
@group(1) @binding(2) var height_map: texture_2d<f32>;
@group(1) @binding(3) var material_sampler: sampler;
// Trilinear without anisotropy: see `height_sampler` in renderer.rs.
@group(1) @binding(4) var height_sampler: sampler;
// The exact tracer's input, read with textureLoad (no filtering): every field's pyramid
// (relief_core::field::field_atlas) in one RGBA16Uint texture. Level 0 of a field holds the four
// 16-bit corner heights of every bilinear cell; each coarser level a lower plane's value at the
// entry's corner, its slopes and the upper plane's value, in fixed point
// (relief_core::field::encode_bound; exact.wgsl decodes them).
@group(1) @binding(5) var exact_pyramid: texture_2d<u32>;
// The material's ambient occlusion map: linear, 1 = open sky (one white texel without one).
@group(1) @binding(6) var occlusion_map: texture_2d<f32>;
// GGX's roughness and metalness maps, multiplying globals.pbr's factors (one white texel
// without them).
@group(1) @binding(7) var roughness_map: texture_2d<f32>;
@group(1) @binding(8) var metallic_map: texture_2d<f32>;
// The emission map (sRGB, decoded by the sampler; one white texel without one).
@group(1) @binding(9) var emissive_map: texture_2d<f32>;
