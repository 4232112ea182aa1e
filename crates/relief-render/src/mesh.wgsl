// relief's surface shader: the tutorial's tangent-space normal mapping and parallax mapping, with
// the places where the tutorial is loose made exact.
//
// Spaces: the vertex shader moves everything to *view space* (camera at the origin). The fragment
// shader builds the tangent frame there and uses its transpose to move the eye and light vectors
// into *tangent space*, where the normal map lives and where lighting is done, as in the tutorial.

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
// The exact pyramid is one texture level holding every level side by side (an atlas,
// relief_core::mip::exact_pyramid_atlas_size), for an adapter that reads textureLoad at one mip
// level per pixel quad (Gpu::fetches_one_level_per_quad), where lanes of a quad at different
// levels would read wrong texels; otherwise level k is mip level k.
override PYRAMID_ATLAS: bool = false;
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
    // which decides the angle per point instead (light_radius).
    params: vec4<f32>,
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
    // The exact pyramid: as an atlas (PYRAMID_ATLAS, relief_core::mip::exact_pyramid_atlas_size)
    // its width (twice the padded map's) and the rows of its level 0 (where the band of coarser
    // levels starts); in either layout its top level.
    pyramid_width: u32,
    pyramid_rows: u32,
    pyramid_top: u32,
    // --ao's radius in UV units: how far from a point the field can hide its sky.
    ao_radius: f32,
    // The material's repeats across the mesh's UVs (--uv-scale): both sets are multiplied by it
    // here, before anything reads them, so every technique, the exact pyramid's tiling and the
    // screen-space gradients see the tiled coordinates.
    uv_scale: vec2<f32>,
    // GGX (BRDF_GGX): x = perceptual roughness (MIN_ROUGHNESS..=1), y = metallic.
    pbr: vec4<f32>,
    // rgb = the material's emission factor (EMISSIVE).
    emissive: vec4<f32>,
}

@group(0) @binding(0) var<uniform> globals: Globals;
// GGX's directional albedo (relief_core::brdf::dfg_table): the (A, B) of the lobe's
// reflectance F0 · A + B under a uniform sky, texel (i, j) at √(N·V) = i / (n − 1) and
// roughness j / (n − 1), through a clamped bilinear sampler (dfg_albedo).
@group(0) @binding(1) var dfg_table: texture_2d<f32>;
@group(0) @binding(2) var dfg_sampler: sampler;
@group(1) @binding(0) var albedo_map: texture_2d<f32>;
@group(1) @binding(1) var normal_map: texture_2d<f32>;
@group(1) @binding(2) var height_map: texture_2d<f32>;
@group(1) @binding(3) var material_sampler: sampler;
// Trilinear without anisotropy: see `height_sampler` in renderer.rs.
@group(1) @binding(4) var height_sampler: sampler;
// The exact tracer's input, read with textureLoad (no filtering): its pyramid
// (relief_core::mip::exact_pyramid), padded to a multiple of its top cell (which may leave
// several top cells: the walk treats them like any level's). Level 0 holds the four f32 corner
// heights of every bilinear cell, each coarser level (c, sx, sy, thickness): a lower plane and
// how far above it the field over its cells can reach.
@group(1) @binding(5) var exact_pyramid: texture_2d<f32>;
// The material's ambient occlusion map: linear, 1 = open sky (one white texel without one).
@group(1) @binding(6) var occlusion_map: texture_2d<f32>;
// GGX's roughness and metalness maps, multiplying globals.pbr's factors (one white texel
// without them).
@group(1) @binding(7) var roughness_map: texture_2d<f32>;
@group(1) @binding(8) var metallic_map: texture_2d<f32>;
// The emission map (sRGB, decoded by the sampler; one white texel without one).
@group(1) @binding(9) var emissive_map: texture_2d<f32>;

// The casting objects' shadow maps, one array layer per shadow view (shadow.rs, which fits the
// views). Mirrors `ShadowGlobals` there; a CPU test checks size and offsets against naga's layout.
const MAX_SHADOW_VIEWS: u32 = 48u;
struct ShadowGlobals {
    // View space → each shadow view's clip space.
    clip_from_view: array<mat4x4<f32>, MAX_SHADOW_VIEWS>,
    // Per view: near and far distances from the light, a texel's world width (orthographic: w =
    // 1) or its width per unit of distance (perspective).
    view_params: array<vec4<f32>, MAX_SHADOW_VIEWS>,
    // Per light: x = its first view, y = how many (0: none; 6: a cube's faces +x −x +y −y +z −z).
    views: array<vec4<u32>, MAX_LIGHTS>,
    // x = one texel in the maps' texture coordinates.
    params: vec4<f32>,
}
@group(2) @binding(0) var shadow_maps: texture_depth_2d_array;
@group(2) @binding(1) var shadow_sampler: sampler_comparison;
@group(2) @binding(2) var<uniform> shadow_views: ShadowGlobals;
// The same maps again as plain floats, whose raw depths a penumbra's blocker search loads:
// naga's GLSL has no textureLoad from a depth texture, nor sampling one without comparison.
@group(2) @binding(3) var shadow_depths: texture_2d_array<f32>;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // xyz = tangent, w = handedness (±1), as glTF and MikkTSpace store it.
    @location(3) tangent: vec4<f32>,
    // The albedo's texture coordinate (equal to `uv` unless the mesh has a second set).
    @location(4) uv1: vec2<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) view_pos: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) normal: vec3<f32>,
    // xyz = view-space tangent, w = handedness including the transform's mirror sign.
    @location(3) tangent: vec4<f32>,
    @location(4) uv1: vec2<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    let p = globals.model_view * vec4<f32>(v.position, 1.0);
    out.clip = globals.clip_from_model * vec4<f32>(v.position, 1.0);
    out.view_pos = p.xyz;
    out.uv = v.uv * globals.uv_scale;
    out.uv1 = v.uv1 * globals.uv_scale;
    // MikkTSpace's rule (mikktspace.h, "vertex shader"): normalise N and T per vertex, do not
    // renormalise per fragment, and rebuild B per fragment from the interpolated N and T. That is
    // what makes a baked normal map come out exactly as the baker saw it.
    let nm = mat3x3<f32>(globals.normal_matrix[0].xyz, globals.normal_matrix[1].xyz, globals.normal_matrix[2].xyz);
    let mv = mat3x3<f32>(globals.model_view[0].xyz, globals.model_view[1].xyz, globals.model_view[2].xyz);
    out.normal = normalize(nm * v.normal);
    out.tangent = vec4<f32>(normalize(mv * v.tangent.xyz), v.tangent.w * globals.params.w);
    return out;
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    // Debug views write *encoded* values; the sRGB target would encode them again, so pre-decode.
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

// One height sample with explicit gradients: inside loops, implicit derivatives are undefined
// (non-uniform control flow) and would pick wrong mips at the edges of the march.
fn height_at(uv: vec2<f32>, dx: vec2<f32>, dy: vec2<f32>) -> f32 {
    return textureSampleGrad(height_map, height_sampler, uv, dx, dy).r;
}

struct Trace {
    uv: vec2<f32>,
    // Depth of the hit below the polygon, in [0, 1] (multiply by the height scale for UV units).
    depth: f32,
    samples: u32,
    // A horizon walk's result (trace_exact with `Horizon.on`): the largest f / u met, 0 if none.
    ratio: f32,
}

// What trace_exact needs for a horizon walk, the penumbra of an exact shadow (penumbra_share).
// With `on` false it finds the first hit, down to depth 1.
struct Horizon {
    on: bool,
    // The shaded point's depth on the ray: the walk covers the ray above it.
    end: f32,
    // How far above the point the walk stops (depth units: horizon_gap).
    gap: f32,
    // The ratio at which the light is wholly hidden: the walk stops there.
    stop: f32,
}

fn no_horizon() -> Horizon {
    return Horizon(false, 1.0, 0.0, 0.0);
}

// Parallax along the tangent-space eye vector `v` (unit, v.z > 0). In tangent space +x is +u and
// +y is *image up*, i.e. -v in texture coordinates, hence the sign flip on y below. A ray that
// descends by depth 1 (the full height scale) moves `shift` in texture coordinates.
fn trace(uv0: vec2<f32>, v: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>) -> Trace {
    var t: Trace;
    t.uv = uv0;
    t.depth = 0.0;
    t.samples = 0u;
    let scale = globals.params.x;
    let tech = TECHNIQUE;
    if scale <= 0.0 || tech < TECH_PARALLAX {
        return t;
    }
    let vz = max(v.z, 1e-3);
    let dir = vec2<f32>(-v.x, v.y);
    if tech == TECH_PARALLAX {
        // The tutorial's single step (Kaneko et al. 2001): offset by the depth read at the entry
        // point. Offset limiting (Welsh 2004) drops the 1/v.z so grazing views cannot swim away.
        let depth = 1.0 - height_at(uv0, dx, dy);
        t.samples = 1u;
        var shift = dir * scale * depth;
        if !OFFSET_LIMIT {
            shift = shift / vz;
        }
        t.uv = uv0 + shift;
        t.depth = depth;
        return t;
    }
    let shift = dir / vz * scale;
    if tech == TECH_EXACT {
        // Traced from the first tile, then moved back: trace_exact's boundary nudge is a few
        // f32 ulps of texel coordinates in the thousands, and tiled UVs (--uv-scale 64 on a
        // 4096² map: coordinates in the hundreds of thousands) would outgrow it.
        let base = floor(uv0);
        var r = trace_exact(uv0 - base, shift, 0.0, no_horizon());
        r.uv += base;
        return r;
    }
    // Steep parallax (McGuire & McGuire 2005): march equal depth layers, more when grazing.
    let n_layers = mix(f32(globals.layers_max), f32(globals.layers_min), clamp(v.z, 0.0, 1.0));
    let layers = max(1.0, round(n_layers));
    let layer_depth = 1.0 / layers;
    let step_uv = shift * layer_depth;
    var uv = uv0;
    var depth = 0.0;
    var map_depth = 1.0 - height_at(uv, dx, dy);
    var samples = 1u;
    var prev_uv = uv;
    var prev_gap = map_depth; // map depth minus ray depth, > 0 while above the surface
    for (var i = 0u; i < 256u; i++) {
        if depth >= map_depth || f32(i) >= layers {
            break;
        }
        prev_uv = uv;
        prev_gap = map_depth - depth;
        uv += step_uv;
        depth += layer_depth;
        map_depth = 1.0 - height_at(uv, dx, dy);
        samples++;
    }
    if tech == TECH_POM {
        // Parallax occlusion mapping (Tatarchuk 2006, as in LearnOpenGL): intersect the segment
        // between the last two layers with the linearly interpolated height.
        let gap = map_depth - depth; // <= 0 below the surface
        let w = clamp(gap / (gap - prev_gap), 0.0, 1.0);
        uv = mix(uv, prev_uv, w);
        depth = depth - w * layer_depth;
    } else if tech == TECH_RELIEF {
        // Relief mapping (Policarpo et al. 2005): binary search between the last two layers.
        var lo_uv = prev_uv;
        var hi_uv = uv;
        var lo_d = depth - layer_depth;
        var hi_d = depth;
        for (var k = 0u; k < globals.refine_steps; k++) {
            let mid_uv = 0.5 * (lo_uv + hi_uv);
            let mid_d = 0.5 * (lo_d + hi_d);
            let md = 1.0 - height_at(mid_uv, dx, dy);
            samples++;
            if mid_d >= md {
                hi_uv = mid_uv;
                hi_d = mid_d;
            } else {
                lo_uv = mid_uv;
                lo_d = mid_d;
            }
        }
        uv = 0.5 * (lo_uv + hi_uv);
        depth = 0.5 * (lo_d + hi_d);
    }
    t.uv = uv;
    t.depth = depth;
    t.samples = samples;
    return t;
}

// The exact intersection with the bilinearly interpolated height field, by hierarchical
// traversal of a maximum pyramid (Tevs, Ihrke & Seidel 2008; Drobot 2009 "Quadtree
// displacement mapping") whose bounds are tilted planes (relief_core::mip::exact_pyramid).
// Texel space has texel centres on integers; cell c spans [c, c + 1] between four texel
// centres. Above level 0 an entry bounds the field over its cells between a lower plane and
// that plane raised by its thickness. While the ray stays above the upper plane across a cell
// it skips the whole cell (and climbs a level once it leaves the parent); otherwise it moves to
// where it meets the upper plane and descends, unless the thickness is 0 (the field there is
// that plane: the meeting point is the hit); at level 0 it solves ray against patch in closed
// form: along a line a bilinear patch is a quadratic. It never misses a feature however thin
// or grazing the view, since every cell the ray passes is either proven empty by its bound or
// solved exactly. relief_core::trace finds the same intersection in f64, cell by cell: the
// reference this is tested against.
// The ray starts at depth t_min (0 for a view ray).
//
// With `hz.on` it is a horizon walk instead (penumbra_share): it does not stop at the
// first hit but follows the ray down to `hz.end - hz.gap`, and in every level-0 cell whose
// patch may rise above it takes the maximum over the ray's segment of f / u, with f the ray's
// depth below the surface (f > 0: the surface is above the ray) and u its height above the end
// point; the traversal is unchanged, since a cell whose bound stays below the ray has f < 0
// throughout.
fn trace_exact(uv0: vec2<f32>, shift: vec2<f32>, t_min: f32, hz: Horizon) -> Trace {
    var r: Trace;
    r.ratio = 0.0;
    // Where the ray stops: depth 1 (the floor) for a first hit, above the point for a horizon.
    let t_end = select(1.0, hz.end - hz.gap, hz.on);
    let size = globals.material.zw;
    let isize = vec2<i32>(size);
    let inv_size = 1.0 / size;
    let top = i32(globals.pyramid_top);
    let p0 = uv0 * size - 0.5;
    let d = shift * size;
    // Per axis: which face of a cell the ray leaves by (+1: the high one), and 1/d (a huge value
    // where d = 0, so that axis never limits the exit).
    let forward = d >= vec2<f32>(0.0);
    let inv_d = select(vec2<f32>(1e30), 1.0 / d, abs(d) > vec2<f32>(1e-20));
    // A point on a cell boundary belongs to the cell the ray moves into. The nudge is a few f32
    // ulps at texel coordinates in the thousands (ulp 6e-5 at 1024), so a boundary point is never
    // rounded back into the cell the ray is leaving.
    let nudge = select(vec2<f32>(-2e-3), vec2<f32>(2e-3), forward);
    // Two shortcuts before the traversal: nothing lies above the map's highest point (known when
    // the material loads), so the ray starts there; and no cell coarser than the ray's whole
    // extent can help, so the traversal starts at the level whose cells are about that long.
    var t = max(1.0 - globals.material.x, t_min);
    var samples = 0u;
    let span = max(abs(d.x), abs(d.y));
    var level = clamp(i32(ceil(log2(max(span, 1.0)))), 0, top);
    // A bound on the reads (a guard against float stalls, not a quality knob): a grazing ray
    // skimming a plateau may visit every level-0 cell it crosses, up to a few per texel of its
    // path.
    var max_iter = 4u * u32(ceil(span)) + 64u;
    if hz.on && t >= t_end {
        // Nothing above the field's highest point: an empty walk.
        max_iter = 0u;
    }
    // The quadratic (a, b, c) and the extent of the level-0 cell where the ray meets its patch.
    var quad = vec4<f32>(0.0);
    var solve = false;
    for (var iter = 0u; iter < max_iter; iter++) {
        let p = p0 + d * t;
        let pc = p + nudge;
        let lv = vec2<u32>(u32(level));
        // This level's cell as the pyramid stores it (cc), its box in unwrapped texel space
        // (lo..hi) and an index whose parity says which half of its parent the cell is (cell).
        var cc: vec2<i32>;
        var cell: vec2<i32>;
        var lo: vec2<f32>;
        var hi: vec2<f32>;
        var tile = vec2<f32>(0.0);
        if TILE_POW2 {
            // Tile edges are then edges of every level's cells (of those finer than the map;
            // a coarser one spans whole tiles on that axis, its 1-wide level covering them all),
            // so cells are found in unwrapped space and wrapped with a mask.
            let ip = vec2<i32>(floor(pc));
            cell = ip >> lv;
            cc = cell & (max(isize >> lv, vec2<i32>(1)) - 1);
            lo = vec2<f32>(cell << lv);
            hi = lo + f32(1 << lv.x);
        } else {
            tile = floor(pc * inv_size) * size;
            // pc - tile is in [0, size) up to rounding, so truncation is the floor.
            let ci = min(vec2<i32>(pc - tile), isize - 1);
            cc = ci >> lv;
            cell = cc;
            lo = vec2<f32>(cc << lv) + tile;
            hi = min(lo + f32(1 << lv.x), tile + size);
        }
        // Where the ray leaves this cell's box (the nearer of the two axes), capped at its end.
        let face = select(lo, hi, forward);
        let te = (face - p0) * inv_d;
        let t_exit = max(min(min(te.x, te.y), t_end), t);
        var advance = false;
        // One read per step, whatever the level: a software rasteriser runs both sides of a
        // branch for a whole SIMD group, so a second texture read there would cost every step.
        let texel = pyramid_texel(cc, level);
        samples++;
        // Level 0 holds a cell's patch corners (h00, h10, h01, h11); a coarser level its bound
        // (c, sx, sy, thickness), the upper plane c + thickness + s·(x − lo). Both are one
        // bilinear form h00 + e1 x + e2 y + e3 x y over x = p − lo (a plane: e3 = 0), so one
        // test serves every level (on lavapipe no faster than a test per kind of level, and
        // simpler).
        let coarse = level > 0;
        let h00 = texel.r + select(0.0, texel.a, coarse);
        let e1 = texel.g - select(texel.r, 0.0, coarse);
        let e2 = texel.b - select(texel.r, 0.0, coarse);
        let e3 = select(texel.r - texel.g - texel.b + texel.a, 0.0, coarse);
        let q = p - lo;
        // f(τ) = ray depth − surface depth = (t + τ) − (1 − h(q + d τ)), a quadratic in τ
        // (linear against a plane); f < 0 above the surface.
        let a = e3 * d.x * d.y;
        let b = 1.0 + e1 * d.x + e2 * d.y + e3 * (q.x * d.y + q.y * d.x);
        let c = t - 1.0 + h00 + e1 * q.x + e2 * q.y + e3 * q.x * q.y;
        let tmax = t_exit - t;
        let f_end = (a * tmax + b) * tmax + c;
        if hz.on && !coarse {
            // max f / u over the segment, u = uu - τ (> 0: t_exit <= t_end): at its ends or
            // where (f / u)' = 0, i.e. a τ² - 2 a uu τ - (b uu + c) = 0, whose root below uu
            // is uu - sqrt(f(uu) / a) (f(uu) is f continued to the end point's depth).
            let uu = hz.end - t;
            var g = max(c / uu, f_end / (uu - tmax));
            let s2 = ((a * uu + b) * uu + c) / a;
            if abs(a) > 1e-12 && s2 > 0.0 {
                let s = sqrt(s2);
                let ts = uu - s;
                if ts > 0.0 && ts < tmax {
                    g = max(g, ((a * ts + b) * ts + c) / s);
                }
            }
            r.ratio = max(r.ratio, g);
            if r.ratio >= hz.stop {
                break;
            }
            advance = true;
        } else {
            // Whether f reaches 0 on [0, tmax], without solving for where: f(0) = c >= 0 (the
            // ray entered below), or f(tmax) >= 0 (one root between), or f is concave with its
            // apex inside and at or above 0 (two roots between; a convex f below 0 at both
            // ends stays below; a plane has no apex). The patch's root itself is solved once,
            // after the loop: a square root and two divisions here would be paid by the SIMD
            // group for every cell visited, not once per ray.
            let apex_inside = a < 0.0 && b > 0.0 && b < -2.0 * a * tmax && b * b >= 4.0 * a * c;
            if c >= 0.0 || f_end >= 0.0 || apex_inside {
                if !coarse {
                    quad = vec4<f32>(a, b, c, tmax);
                    solve = true;
                    break;
                }
                // The ray enters the bound: on to where it meets the upper plane (c < 0 <=
                // f_end says b > 0), then down to finer bounds.
                t = min(t + select(-c / b, 0.0, c >= 0.0), t_exit);
                if texel.a == 0.0 && !hz.on {
                    // The field over the cell is that plane (a terrace, a straight ramp): the
                    // ray meets it here. Exact in one read, without descending.
                    break;
                }
                level = max(level - DESCENT, 0);
                continue;
            }
            // Above the bound or the patch from entry to exit: skip the cell whole.
            advance = true;
        }
        if advance {
            if t_exit >= t_end {
                // Every height is >= 0: the ray meets the floor by depth 1 (or the horizon walk
                // has reached its point).
                t = t_end;
                break;
            }
            // Always progress, even where rounding put the exit on the entry.
            t = max(t_exit, t + 1e-6);
            // Climb one level only when the ray has left its parent cell: inside the same parent
            // the parent's bound is already known not to stop the ray. (Any level is correct;
            // this choice only saves reads.) Along the exit axis the next cell is cell ± 1: it
            // shares the parent unless this one is the parent's last cell that way (odd going
            // up, even going down), or the ray leaves the tile (whose edge need not be a
            // parent's edge on non-power-of-two maps).
            let x_exit = te.x <= te.y;
            let odd = (select(cell.y, cell.x, x_exit) & 1) == 1;
            let up = select(forward.y, forward.x, x_exit);
            var leaves_tile = false;
            if !TILE_POW2 {
                let tile_end = tile + size;
                let f = select(face.y, face.x, x_exit);
                let edge = select(select(tile.y, tile_end.y, up), select(tile.x, tile_end.x, up), x_exit);
                leaves_tile = f == edge;
            }
            if odd == up || leaves_tile {
                level = min(level + 1, top);
            }
        }
    }
    if solve {
        t += first_root(quad.x, quad.y, quad.z, quad.w);
    }
    r.uv = uv0 + shift * t;
    r.depth = t;
    r.samples = samples;
    return r;
}

// The exact pyramid's entry for cell cc of `level`. Within its level, each pair of rows is stored
// as one row, the pair's two entries of a column side by side
// (relief_core::mip::exact_pyramid_position), so that a 64-byte cache line of RGBA32F holds a
// 2×2 block of cells and the cell beyond either face of the one just read is often in the same
// line: in plain rows the cell below is a whole row away (16 KiB at 1024 wide: another line,
// another page). Measured on lavapipe: 1–6 % less time for the exact tracer. In an atlas
// (PYRAMID_ATLAS), level k >= 1 lies in the band below level 0, after levels 1..k, at
// x = width - 2 (width >> k) (relief_core::mip::exact_pyramid_atlas_origin).
fn pyramid_texel(cc: vec2<i32>, level: i32) -> vec4<f32> {
    let local = vec2<i32>((cc.x << 1u) | (cc.y & 1), cc.y >> 1u);
    if PYRAMID_ATLAS {
        let width = i32(globals.pyramid_width);
        let origin = vec2<i32>(width - 2 * (width >> u32(level)), i32(globals.pyramid_rows));
        return textureLoad(exact_pyramid, local + select(vec2<i32>(0), origin, level > 0), 0);
    }
    return textureLoad(exact_pyramid, local, level);
}

// The first τ in [0, tmax] where aτ² + bτ + c reaches 0, given that it does (trace_exact's
// test): 0 if c >= 0 already. With c < 0 the roots have opposite signs when a > 0 and, where
// trace_exact found one, are both positive when a < 0, so the first crossing is the smaller
// non-negative root. Clamped, since rounding may put it a hair outside the cell.
fn first_root(a: f32, b: f32, c: f32, tmax: f32) -> f32 {
    if c >= 0.0 {
        return 0.0;
    }
    var root: f32;
    if abs(a) < 1e-7 * (abs(b) + abs(c)) {
        // Linear: f(tmax) >= 0 > f(0), so b > 0.
        root = -c / b;
    } else {
        // The numerically stable pair of roots (Numerical Recipes §5.6).
        let disc = max(b * b - 4.0 * a * c, 0.0);
        let qq = -0.5 * (b + select(-1.0, 1.0, b >= 0.0) * sqrt(disc));
        let r1 = qq / a;
        let r2 = select(1e30, c / qq, qq != 0.0);
        let rlo = min(r1, r2);
        root = select(max(r1, r2), rlo, rlo >= 0.0);
    }
    return clamp(root, 0.0, tmax);
}

// Soft self-shadowing (Tatarchuk 2006): march from the hit toward the light through the height
// field; the light is attenuated by the highest occluder above the ray, weighted toward the hit.
fn self_shadow(uv: vec2<f32>, depth: f32, l: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>) -> Visibility {
    if depth <= 0.0 || l.z <= 0.0 {
        return Visibility(1.0, 0u);
    }
    let scale = globals.params.x;
    // Climbing by depth Δ toward the light moves Δ·scale·(l.x, l.y)/l.z in tangent space,
    // (+x, -y) in texture coordinates.
    let climb = vec2<f32>(l.x, -l.y) / max(l.z, 0.05) * scale;
    let n = 16.0;
    var occlusion = 0.0;
    var reads = 0u;
    for (var i = 1.0; i <= n; i += 1.0) {
        let up = depth * i / n;
        let ray_depth = depth - up;
        let at = uv + climb * up;
        if SILHOUETTE && (any(at < vec2<f32>(0.0)) || any(at > globals.uv_scale)) {
            // A non-tiling material ends at [0, 1] (tiled: [0, uv_scale]); the ray never comes
            // back into it.
            break;
        }
        let surface_depth = 1.0 - height_at(at, dx, dy);
        reads++;
        occlusion = max(occlusion, (ray_depth - surface_depth) * (1.0 - i / n));
    }
    return Visibility(1.0 - clamp(occlusion * globals.shadow_sharpness, 0.0, 1.0), reads);
}

// Exact self-shadowing: whether the light, from tangent-space direction l (l.z > 0), reaches the
// surface point shaded at `uv`: the bilinear field's point there (for `exact` its hit; for the
// other techniques, whose traced point lies off the surface by up to a layer and would shadow
// itself, the surface point whose texels they shade). The ray from the light enters the
// height field's box where the point's ray toward the light leaves it, at depth 0; trace_exact
// follows it down, and the point is lit when that ray's first hit is the point itself. So the
// shadow is exact for the same field as the view ray, with the same guarantee: no occluder is
// stepped over, however thin. relief_core::trace::lit is the f64 reference it is tested
// against.
//
// Under PENUMBRA the light is a disc of angular radius `radius` (radians) and the result is
// the share of it above the point's horizon toward the light, the highest elevation at which
// the field is seen from the point along the light's azimuth (horizon mapping, Max 1988, taken
// exactly from the bilinear field instead of from a precomputed table): `penumbra_share`.
fn exact_shadow(uv: vec2<f32>, l: vec3<f32>, light_radius: f32) -> Visibility {
    let depth = 1.0 - field_at(uv);
    if PENUMBRA {
        return penumbra_share(uv, depth, l, light_radius);
    }
    let scale = globals.params.x;
    let size = globals.material.zw;
    // Toward the light, rising by Δ moves Δ·climb in texture coordinates (as in self_shadow).
    let climb = vec2<f32>(l.x, -l.y) / max(l.z, 1e-3) * scale;
    let s = light_ray(uv, depth, climb, no_horizon());
    // The light ray's length per unit depth in texels: its run across the map and its drop.
    let per_depth = length(vec3<f32>(climb * size, scale * size.x));
    let lit = (depth - s.depth) * per_depth <= SHADOW_TOLERANCE;
    // The reads: the walk's, and field_at's.
    return Visibility(select(0.0, 1.0, lit), s.samples + 1u);
}

// The trace from where the point's ray toward the light (`climb` per unit of depth risen)
// leaves the height field's box down to the point at `depth`: a first hit, or with `hz.on` a
// horizon walk.
fn light_ray(uv: vec2<f32>, depth: f32, climb: vec2<f32>, hz: Horizon) -> Trace {
    return light_ray_from(uv, depth, climb, 0.0, hz);
}

// light_ray, the ray starting at depth t_start (>= 0) rather than where it leaves the box.
fn light_ray_from(uv: vec2<f32>, depth: f32, climb: vec2<f32>, t_start: f32, hz: Horizon) -> Trace {
    let top = uv + climb * depth;
    if SILHOUETTE {
        // A non-tiling material has nothing outside [0, 1] ([0, uv_scale] tiled): the light's
        // ray starts where it enters that box (the point is inside it, or the pixel was discarded), inset by half
        // a texel, since the bilinear field's outer half-texel blends in the far edge's texels.
        let inset = 0.5 / globals.material.zw;
        // The entry into [0, uv_scale] found where it lies, the walk from the first tile (the
        // shadow needs only its depth; see trace()).
        let t0 = max(square_entry(top, -climb, inset, depth), t_start);
        return trace_exact(top - floor(top), -climb, t0, hz);
    }
    // The map tiles: starting in the first tile keeps texel coordinates small.
    return trace_exact(top - floor(top), -climb, t_start, hz);
}

// Height-field ambient occlusion (--ao): the share of a uniform sky's light that reaches the
// surface point at uv through the field within `globals.ao_radius` (UV units) of it. In
// AO_DIRECTIONS azimuths the point's exact horizon ε is found by a horizon walk (as for
// penumbrae) along the ray that leaves the point at MIN_HORIZON, from `ao_radius` out; a slice
// of the hemisphere above ε receives (1 - sin² ε) / 2 of its cosine-weighted light, so the
// visible share is the mean of cos² ε over the azimuths (horizon-based AO, Bavoil, Sainz &
// Dimitrov 2008, taken here from the bilinear field itself), divided by cos² MIN_HORIZON so
// that a flat field gives 1. relief_core::trace::ambient_occlusion is its f64 reference.
fn ambient_occlusion(uv: vec2<f32>) -> Visibility {
    let depth = 1.0 - field_at(uv);
    let scale = globals.params.x;
    let size = globals.material.zw;
    let k = tan(MIN_HORIZON);
    var sum = 0.0;
    var reads = 1u;
    for (var j = 0u; j < AO_DIRECTIONS; j++) {
        let phi = (f32(j) + 0.5) * (2.0 * PI / f32(AO_DIRECTIONS));
        // UV per unit of depth risen along the azimuth's ray.
        let climb = vec2<f32>(cos(phi), sin(phi)) * (scale / k);
        // Its start: `ao_radius` out from the point, or where it leaves the field's top.
        let t_start = max(depth - globals.ao_radius * k / scale, 0.0);
        let hz = Horizon(true, depth, horizon_gap(climb * size, scale * size.x), 3e38);
        let s = light_ray_from(uv, depth, climb, t_start, hz);
        reads += s.samples;
        // tan ε = k (1 + ratio), so cos² ε = 1 / (1 + k² (1 + ratio)²).
        let t = k * (1.0 + s.ratio);
        sum += 1.0 / (1.0 + t * t);
    }
    return Visibility(min(sum / f32(AO_DIRECTIONS) * (1.0 + k * k), 1.0), reads);
}

// The visible share of a disc light of angular radius `light_radius` centred on tangent-space
// direction l, from the surface point at uv, depth. The disc is cut into
// `globals.penumbra_planes` vertical strips of equal width; each is seen past the horizon in
// the vertical plane through its middle, and its visible share is its part above that horizon
// (with one strip: the share of the disc above a chord). Only the field above the ray through
// a strip's lowest point can hide any of it, so trace_exact walks that ray (Horizon) and stops
// early once the horizon passes the strip's top. Its reference is
// relief_core::trace::light_fraction_planes; one plane alone is horizon mapping's usual
// approximation, which lets an occluder's corner cast the penumbra of an edge.
fn penumbra_share(uv: vec2<f32>, depth: f32, l: vec3<f32>, light_radius: f32) -> Visibility {
    // A light of no size in a pipeline drawing penumbrae (for another light): a disc too small
    // to matter, 1e-5 rad, whose penumbra is the hard shadow's edge.
    let radius = max(light_radius, 1e-5);
    let scale = globals.params.x;
    let size = globals.material.zw;
    let ln = normalize(l);
    // The disc's horizontal axis (toward increasing azimuth); any for a light at the zenith.
    var across = vec3<f32>(1.0, 0.0, 0.0);
    if length(ln.xy) > 1e-6 {
        across = normalize(vec3<f32>(-ln.y, ln.x, 0.0));
    }
    let n = clamp(globals.penumbra_planes, 1u, MAX_PENUMBRA_PLANES);
    var share = 0.0;
    var reads = 1u;
    for (var i = 0u; i < n; i++) {
        // The strip's extent in disc radii, and the direction of its middle.
        let x0 = -1.0 + 2.0 * f32(i) / f32(n);
        let x1 = -1.0 + 2.0 * f32(i + 1u) / f32(n);
        let d = normalize(ln + across * tan(0.5 * (x0 + x1) * radius));
        let run = length(d.xy);
        let e = atan2(d.z, run);
        // Its lowest point, at its edge nearest the disc's centre line, kept above the
        // horizon, where a walk would never end; and the ray's rise per run there.
        let nearest = select(min(abs(x0), abs(x1)), 0.0, x0 < 0.0 && x1 > 0.0);
        let half_height = sqrt(1.0 - nearest * nearest);
        // How far the lowest point lies below the middle (angles are differenced as such, not
        // as elevations near 1 rad: a disc of 1e-5 rad would drown in their rounding).
        let drop = min(radius * half_height, e - MIN_HORIZON);
        let e_lo = e - drop;
        let k = tan(e_lo);
        let azimuth = select(vec2<f32>(1.0, 0.0), vec2<f32>(d.x, -d.y) / run, run > 1e-6);
        let climb = azimuth * (scale / k);
        // f / u = tan(ε) / k - 1 for a point seen at elevation ε (trace_exact's ratio): at the
        // top, tan(e_hi) / tan(e_lo) - 1 = sin(e_hi - e_lo) / (cos(e_hi) sin(e_lo)).
        var stop = 3e38;
        let e_hi = e + radius * half_height;
        if e_hi < 1.5697963 {
            stop = sin(radius * half_height + drop) / (cos(e_hi) * sin(e_lo));
        }
        let hz = Horizon(true, depth, horizon_gap(climb * size, scale * size.x), stop);
        let s = light_ray(uv, depth, climb, hz);
        reads += s.samples;
        // The horizon's elevation against the strip's middle, in disc radii: its height above
        // the lowest point, atan(k (1 + ratio)) - atan(k), less the drop.
        let rise = atan(k * s.ratio / (1.0 + k * k * (1.0 + s.ratio)));
        // Its part above that horizon (one strip: the disc above a chord; h = -1: all of it).
        share += strip_share_above((rise - drop) / radius, x0, x1);
    }
    return Visibility(share, reads);
}

// ∫₀ˣ √(1 − s²) ds: the area under a unit circle's upper half from 0 to x.
fn circle_area_to(x: f32) -> f32 {
    let c = clamp(x, -1.0, 1.0);
    return 0.5 * (c * sqrt(max(1.0 - c * c, 0.0)) + asin(c));
}

// The share of a unit disc's area in the strip x0 <= x <= x1 above the chord at height h:
// above a chord at h >= 0, the strip's part of the cap over |x| < √(1 − h²); below the centre,
// the strip's area less its mirror image's part above −h. relief_core::trace::strip_share_above.
fn strip_share_above(h_in: f32, x0: f32, x1: f32) -> f32 {
    let h = clamp(h_in, -1.0, 1.0);
    let g = abs(h);
    var above = 0.0;
    if g < 1.0 {
        let w = sqrt(1.0 - g * g);
        let a = max(x0, -w);
        let b = min(x1, w);
        if b > a {
            above = circle_area_to(b) - circle_area_to(a) - g * (b - a);
        }
    }
    var area = above;
    if h < 0.0 {
        area = 2.0 * (circle_area_to(x1) - circle_area_to(x0)) - above;
    }
    return area / PI;
}

// How much depth before the shaded point the horizon walk leaves out, for a walk whose ray runs
// `run` texels per unit of depth, a unit of depth being `depth_texels` texels: the stretch
// within SHADOW_TOLERANCE of the point along the ray. At the point f / u is 0 / 0 (unbounded in
// f32 a hair before it), and past the tolerance the hard shadow does not look either, so the
// penumbra and the hard shadow judge the point's own surface alike (a sliver of slope just
// behind a crest is lit in both). relief_core::trace::horizon_gap, whose comment has the
// measurements behind it.
fn horizon_gap(run: vec2<f32>, depth_texels: f32) -> f32 {
    return SHADOW_TOLERANCE / length(vec3<f32>(run, depth_texels));
}

// The bilinearly interpolated height at uv from the exact pyramid's level 0 (the field the exact
// tracer intersects, in f32; the material tiles).
fn field_at(uv: vec2<f32>) -> f32 {
    let size = globals.material.zw;
    // uv is first brought into the first tile, so that the cell index is at least -1 and wraps
    // with non-negative operands: a signed `%` of a negative number is undefined in GLSL, which
    // naga emits as is (llvmpipe's GL returns (-1 as u32) % n: right for a power of two, a
    // wrong cell otherwise, and wrong shadows along a 300×200 map's u = 0 and v = 0 edges), and
    // without VK_KHR_maintenance8 it is poison in Vulkan's SPIR-V (gfx-rs/wgpu#9674, #9687).
    let p = (uv - floor(uv)) * size - 0.5;
    let c = floor(p);
    let f = p - c;
    let n = vec2<i32>(size);
    let corners = pyramid_texel((vec2<i32>(c) + n) % n, 0);
    return mix(mix(corners.r, corners.g, f.x), mix(corners.b, corners.a, f.x), f.y);
}

// The first t in [0, t_max] at which uv0 + shift·t lies in [inset, uv_scale - inset] (t_max if
// it never does before): the slabs' entry, per axis.
fn square_entry(uv0: vec2<f32>, shift: vec2<f32>, inset: vec2<f32>, t_max: f32) -> f32 {
    var t = 0.0;
    for (var i = 0; i < 2; i++) {
        if abs(shift[i]) > 1e-20 {
            let a = (inset[i] - uv0[i]) / shift[i];
            let b = (globals.uv_scale[i] - inset[i] - uv0[i]) / shift[i];
            t = max(t, min(a, b));
        }
    }
    return min(t, t_max);
}

// How much of a light reaches a point, and the height reads it took to find out (what the
// `steps` view and `relief bench` count besides the view ray's).
struct Visibility {
    light: f32,
    reads: u32,
}

// How much of a light from tangent-space direction l reaches the traced point, by the shadow
// mode drawn: 1 without shadows, and 0 from behind the polygon.
fn light_visibility(uv: vec2<f32>, depth: f32, l: vec3<f32>, radius: f32, dx: vec2<f32>, dy: vec2<f32>) -> Visibility {
    if l.z <= 0.0 {
        return Visibility(0.0, 0u);
    }
    if TECHNIQUE < TECH_PARALLAX || SHADOWS == SHADOW_OFF {
        return Visibility(1.0, 0u);
    }
    if SHADOWS == SHADOW_EXACT {
        return exact_shadow(uv, l, radius);
    }
    return self_shadow(uv, depth, l, dx, dy);
}

// The height reads the shadow rays of every light (and --ao's horizons) take at this point, as
// the lit shading would take them (0 with neither): the `steps` view and `relief bench` count
// them with the view ray's, since they are as much of the cost.
fn shadow_reads(uv: vec2<f32>, depth: f32, view_to_tangent: mat3x3<f32>, view_pos: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>) -> u32 {
    var reads = 0u;
    if TECHNIQUE < TECH_PARALLAX {
        return reads;
    }
    if AO {
        reads += ambient_occlusion(uv).reads;
    }
    if SHADOWS == SHADOW_OFF {
        return reads;
    }
    for (var i = 0u; i < min(globals.light_count, MAX_LIGHTS); i++) {
        let light = globals.lights[i];
        let to_light = light.position.xyz - view_pos * light.position.w;
        let l = normalize(view_to_tangent * to_light);
        reads += light_visibility(uv, depth, l, light_radius(light, to_light), dx, dy).reads;
    }
    return reads;
}

// The most texels a penumbra's blocker search and filter reach from the point (a penumbra
// wider than twice this is drawn this wide).
const MAX_PENUMBRA_TEXELS: f32 = 64.0;

// Interleaved gradient noise (Jimenez 2014, "Next generation post processing in Call of Duty:
// Advanced Warfare"): a value in [0, 1) per pixel whose neighbours differ evenly.
fn gradient_noise(pixel: vec2<f32>) -> f32 {
    return fract(52.9829189 * fract(dot(pixel, vec2<f32>(0.06711056, 0.00583715))));
}

// The distance from the light of depth z (0..1) in shadow view `vp` (view_params).
fn shadow_distance(vp: vec4<f32>, z: f32) -> f32 {
    if vp.w > 0.5 {
        return mix(vp.x, vp.y, z);
    }
    // perspective_rh's depth is far (d − near) / (d (far − near)).
    return vp.x * vp.y / (vp.y - z * (vp.y - vp.x));
}

// How much of light i, of angular radius `light_radius` (radians) at the point, the casting
// objects let reach the view-space point p (1 lit, 0 in their shadow), from the light's shadow
// view that holds p. Outside every view nothing casts (lit); a point beyond a view's far plane
// is compared at it, and stays shadowed under a caster.
// A light of no size: a 3×3 percentage-closer filter (Reeves, Salesin & Cook 1987) of bilinear
// depth comparisons, about 1.5 texels wide. A light with a size: percentage-closer soft shadows
// (Fernando 2005): the casters' mean distance from the light over the region that could hide
// part of its disc gives the penumbra's width, 2 tan(radius) (receiver − blocker) by similar
// triangles, and the filter is that wide.
fn object_shadow(i: u32, p: vec3<f32>, light_radius: f32, pixel: vec2<f32>) -> f32 {
    let views = shadow_views.views[i];
    if views.y == 0u {
        return 1.0;
    }
    var layer = views.x;
    if views.y == 6u {
        // A cube around a point light: the face of the major axis of the direction to p.
        let d = p - globals.lights[i].position.xyz;
        let a = abs(d);
        if a.x >= a.y && a.x >= a.z {
            layer += select(1u, 0u, d.x >= 0.0);
        } else if a.y >= a.z {
            layer += select(3u, 2u, d.y >= 0.0);
        } else {
            layer += select(5u, 4u, d.z >= 0.0);
        }
    }
    let c = shadow_views.clip_from_view[layer] * vec4<f32>(p, 1.0);
    if c.w <= 0.0 {
        return 1.0;
    }
    let ndc = c.xyz / c.w;
    if any(abs(ndc.xy) > vec2<f32>(1.0)) {
        return 1.0;
    }
    let st = vec2<f32>(0.5 + 0.5 * ndc.x, 0.5 - 0.5 * ndc.y);
    let z = clamp(ndc.z, 0.0, 1.0);
    let texel = shadow_views.params.x;
    let soft = OBJECT_SHADOWS == OBJECT_SHADOWS_SOFT && light_radius > 1e-6;
    if !soft {
        // The 3×3 filter of bilinear comparisons, from the 4×4 texels it reads, as four
        // gathered 2×2 comparisons: along each axis its three taps weigh the four columns
        // (1 - f, 1, 1, f) / 3, f the point's place between texel centres (the separable tent
        // of Castaño 2013, "Shadow mapping summary"). No branch and a quarter of the filtered
        // reads: llvmpipe runs every masked branch and loop body at least once.
        let texels = st / texel - 0.5;
        let base = floor(texels);
        let f = texels - base;
        let wx = vec4<f32>(1.0 - f.x, 1.0, 1.0, f.x);
        let wy = vec4<f32>(1.0 - f.y, 1.0, 1.0, f.y);
        var lit = 0.0;
        for (var k = 0; k < 4; k++) {
            // The 2×2 block at columns 2i, 2i + 1 and rows 2j, 2j + 1 of the 4×4; a gather's
            // components are (x0, y1), (x1, y1), (x1, y0), (x0, y0).
            let i = k & 1;
            let j = k >> 1u;
            let g = textureGatherCompare(shadow_maps, shadow_sampler, (base + vec2<f32>(f32(2 * i + 1), f32(2 * j + 1))) * texel, layer, z);
            let x0 = wx[2 * i];
            let x1 = wx[2 * i + 1];
            let y0 = wy[2 * j];
            let y1 = wy[2 * j + 1];
            lit += g.x * x0 * y1 + g.y * x1 * y1 + g.z * x1 * y0 + g.w * x0 * y0;
        }
        return lit / 9.0;
    }
    // A penumbra (percentage-closer soft shadows).
    let vp = shadow_views.view_params[layer];
    let receiver = shadow_distance(vp, z);
    let world_texel = select(vp.z * receiver, vp.z, vp.w > 0.5);
    let spread = tan(light_radius);
    // Blocker search: a caster at the near plane would hide the disc from this far.
    let search = clamp((receiver - vp.x) * spread / world_texel, 1.0, MAX_PENUMBRA_TEXELS);
    let size = vec2<i32>(textureDimensions(shadow_depths));
    var sum = 0.0;
    var found = 0.0;
    for (var y = 0; y < 4; y++) {
        for (var x = 0; x < 4; x++) {
            let o = (vec2<f32>(f32(x), f32(y)) - 1.5) / 1.5 * search;
            let q = clamp(vec2<i32>(floor(st / texel + o)), vec2<i32>(0), size - 1);
            let b = textureLoad(shadow_depths, q, layer, 0).r;
            if b < z {
                sum += shadow_distance(vp, b);
                found += 1.0;
            }
        }
    }
    if found == 0.0 {
        return 1.0;
    }
    let blocker = sum / found;
    // Half the penumbra's width in texels, the filter's reach (at least the hard one's).
    let step = clamp((receiver - blocker) * spread / world_texel, 1.0, MAX_PENUMBRA_TEXELS);
    // (2n + 1)² taps over ±step texels, 3×3 up to 13×13, at most 3 texels apart where it
    // allows. A tap is a bilinear comparison, a ramp one texel wide, so taps further apart
    // would draw the penumbra in 2n + 1 steps: the grid is shifted per pixel by up to half its
    // spacing (interleaved gradient noise, Jimenez 2014), which dithers the steps into a ramp.
    let n = i32(clamp(ceil(step / 3.0), 1.0, 6.0));
    let spacing = step / f32(n);
    let shift = (vec2<f32>(gradient_noise(pixel), gradient_noise(pixel + vec2<f32>(5.588238))) - 0.5) * spacing;
    var lit = 0.0;
    for (var y = -n; y <= n; y++) {
        for (var x = -n; x <= n; x++) {
            let at = st + (vec2<f32>(f32(x), f32(y)) * spacing + shift) * texel;
            lit += textureSampleCompareLevel(shadow_maps, shadow_sampler, at, layer, z);
        }
    }
    let taps = f32(2 * n + 1);
    return lit / (taps * taps);
}

// Heat colour for a count: blue (few) → green → yellow → red (64 or more).
fn heat(x: f32) -> vec3<f32> {
    let t = clamp(x, 0.0, 1.0);
    return clamp(vec3<f32>(4.0 * t - 2.0, 2.0 - abs(4.0 * t - 2.0), 2.0 - 4.0 * t), vec3<f32>(0.0), vec3<f32>(1.0));
}

struct Shaded {
    color: vec4<f32>,
    // Clip-space depth of the traced point (for --depth-offset).
    depth: f32,
}

fn shade(in: VertexOut, front: bool) -> Shaded {
    var out: Shaded;
    out.depth = in.clip.z;
    // Gradients once, in uniform control flow, before any branch or loop.
    let dx = dpdx(in.uv);
    let dy = dpdy(in.uv);
    let dx1 = dpdx(in.uv1);
    let dy1 = dpdy(in.uv1);
    let dpx = dpdx(in.view_pos);
    let dpy = dpdy(in.view_pos);

    // The interpolated, unnormalised frame (MikkTSpace's per-fragment bitangent).
    var n_i = in.normal;
    if !front {
        n_i = -n_i;
    }
    let t_i = in.tangent.xyz;
    let b_i = in.tangent.w * cross(n_i, t_i);

    // An orthonormal copy of the frame: only for an orthonormal matrix is the transpose the
    // inverse, so only then does `transpose(tangent_to_view)` move vectors into tangent space.
    let n = normalize(n_i);
    var t = t_i - n * dot(n, t_i);
    if dot(t, t) < 1e-12 {
        t = select(vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(1.0, 0.0, 0.0), abs(n.x) < 0.9);
        t = t - n * dot(n, t);
    }
    t = normalize(t);
    let b = sign_or_one(in.tangent.w) * cross(n, t);
    let tangent_to_view = mat3x3<f32>(t, b, n);
    let view_to_tangent = transpose(tangent_to_view);

    let eye_ts = normalize(view_to_tangent * (-in.view_pos));

    // Parallax fades out where its largest offset is under a texel at the sampled mip level:
    // there it cannot be seen, only alias (and it costs the whole march).
    let hsize = vec2<f32>(textureDimensions(height_map, 0));
    let footprint = max(length(dx * hsize), length(dy * hsize));
    let lod = max(log2(max(footprint, 1e-8)), 0.0);
    let max_shift = length(vec2<f32>(eye_ts.x, eye_ts.y) / max(eye_ts.z, 1e-3)) * globals.params.x;
    let fade = clamp(max_shift * max(hsize.x, hsize.y) / exp2(lod) - 1.0, 0.0, 1.0);
    var tr: Trace;
    tr.uv = in.uv;
    tr.depth = 0.0;
    tr.samples = 0u;
    if fade > 0.0 || TECHNIQUE == TECH_EXACT {
        tr = trace(in.uv, eye_ts, dx, dy);
        if TECHNIQUE != TECH_EXACT {
            tr.uv = mix(in.uv, tr.uv, fade);
            tr.depth = tr.depth * fade;
        }
    }
    let uv = tr.uv;
    // The mesh's [0, 1] UV range, tiled: [0, uv_scale].
    if SILHOUETTE && (any(uv < vec2<f32>(0.0)) || any(uv > globals.uv_scale)) {
        discard;
    }

    // The traced point lies on this pixel's view ray, `depth · scale` UV units below the polygon:
    // `depth · scale · k / v.z` further along the ray, with k the world size of one UV unit
    // (from the screen-space Jacobian: sqrt of world area over UV area).
    let uv_area = abs(dx.x * dy.y - dx.y * dy.x);
    let world_area = length(cross(dpx, dpy));
    let k = sqrt(world_area / max(uv_area, 1e-20));
    let along = tr.depth * globals.params.x * k / max(eye_ts.z, 1e-3);
    let hit_view = in.view_pos + normalize(in.view_pos) * along;
    let hit_clip = globals.projection * vec4<f32>(hit_view, 1.0);
    out.depth = clamp(hit_clip.z / hit_clip.w, 0.0, 1.0);

    // The shading normal in tangent space.
    var n_ts = vec3<f32>(0.0, 0.0, 1.0);
    // Length of the mean normal over the texel footprint (alpha of the normal map's mips): 1
    // where the footprint is flat, smaller where its normals disagree.
    var normal_length = 1.0;
    if TECHNIQUE != TECH_FLAT {
        // The map was decoded from `rgb * 2 - 1` on the CPU (with the Y convention applied) and
        // stored as floats, so it is read back as the vector itself.
        let texel = textureSampleGrad(normal_map, material_sampler, uv, dx, dy);
        let m = texel.xyz;
        normal_length = clamp(texel.w, 1e-3, 1.0);
        // Build it as MikkTSpace does, from the unnormalised frame, then express it in the
        // orthonormal frame (a change of basis only: the lighting below is unchanged by it).
        let nv = normalize(m.x * t_i + m.y * b_i + m.z * n_i);
        n_ts = view_to_tangent * nv;
    }

    switch DEBUG_VIEW {
        case DEBUG_NORMALS: {
            out.color = vec4<f32>(srgb_to_linear(normalize(tangent_to_view * n_ts) * 0.5 + 0.5), 1.0);
            return out;
        }
        case DEBUG_TANGENTS: {
            out.color = vec4<f32>(srgb_to_linear(t * 0.5 + 0.5), 1.0);
            return out;
        }
        case DEBUG_BITANGENTS: {
            out.color = vec4<f32>(srgb_to_linear(b * 0.5 + 0.5), 1.0);
            return out;
        }
        case DEBUG_UV: {
            out.color = vec4<f32>(srgb_to_linear(vec3<f32>(fract(uv), 0.0)), 1.0);
            return out;
        }
        case DEBUG_HEIGHT: {
            out.color = vec4<f32>(srgb_to_linear(vec3<f32>(height_at(uv, dx, dy))), 1.0);
            return out;
        }
        case DEBUG_STEPS: {
            let reads = tr.samples + shadow_reads(uv, tr.depth, view_to_tangent, hit_view, dx, dy);
            out.color = vec4<f32>(srgb_to_linear(heat(f32(reads) / 64.0)), 1.0);
            return out;
        }
        case DEBUG_DEPTH: {
            out.color = vec4<f32>(srgb_to_linear(vec3<f32>(1.0 - tr.depth)), 1.0);
            return out;
        }
        case DEBUG_HIT: {
            let reads = tr.samples + shadow_reads(uv, tr.depth, view_to_tangent, hit_view, dx, dy);
            out.color = vec4<f32>(uv, tr.depth, f32(reads));
            return out;
        }
        case DEBUG_RAY: {
            // trace()'s ray: the entry UV and the displacement per unit of depth.
            let ray_shift = vec2<f32>(-eye_ts.x, eye_ts.y) / max(eye_ts.z, 1e-3) * globals.params.x;
            out.color = vec4<f32>(in.uv, ray_shift);
            return out;
        }
        case DEBUG_SHADOW: {
            var vis = 1.0;
            if globals.light_count > 0u {
                let light = globals.lights[0];
                let to_light = light.position.xyz - hit_view * light.position.w;
                let l = normalize(view_to_tangent * to_light);
                vis = light_visibility(uv, tr.depth, l, light_radius(light, to_light), dx, dy).light;
                if OBJECT_SHADOWS != OBJECT_SHADOWS_OFF {
                    vis *= object_shadow(0u, hit_view, light_radius(light, to_light), in.clip.xy);
                }
            }
            out.color = vec4<f32>(srgb_to_linear(vec3<f32>(vis)), 1.0);
            return out;
        }
        default: {}
    }

    var albedo: vec3<f32>;
    if ALBEDO_UV1 {
        // Its own set, shifted by the parallax offset found in the height / normal map's set,
        // carried over by the local Jacobian between the two sets: screen-space derivatives
        // give [dx1 dy1] = J [dx dy], so J = [dx1 dy1] [dx dy]^-1. It is exact where one set is
        // an affine function of the other (one TEXCOORD under two KHR_texture_transforms:
        // scaled, rotated or mirrored), and the first-order map between unrelated sets.
        let det = dx.x * dy.y - dx.y * dy.x;
        var offset1 = uv - in.uv;
        if abs(det) > 1e-30 {
            let inv = mat2x2<f32>(vec2<f32>(dy.y, -dx.y), vec2<f32>(-dy.x, dx.x)) * (1.0 / det);
            offset1 = (mat2x2<f32>(dx1, dy1) * inv) * offset1;
        }
        albedo = textureSampleGrad(albedo_map, material_sampler, in.uv1 + offset1, dx1, dy1).rgb;
    } else {
        albedo = textureSampleGrad(albedo_map, material_sampler, uv, dx, dy).rgb;
    }
    var shininess = globals.params.y;
    var spec_strength = globals.params.z;
    // GGX: α = roughness² (Burley 2012), widened by Toksvig below as the Blinn-Phong exponent
    // its lobe matches, s = 2 / α² − 2 (Walter et al. 2007, §5.2); F0 from 0.04 (a dielectric)
    // to the albedo (a metal), whose diffuse part goes to nothing (glTF 2.0, Appendix B).
    var roughness = globals.pbr.x;
    var metallic = globals.pbr.y;
    if BRDF == BRDF_GGX {
        // At the traced texture coordinate, as the albedo and normal are read.
        roughness *= textureSampleGrad(roughness_map, material_sampler, uv, dx, dy).r;
        metallic *= textureSampleGrad(metallic_map, material_sampler, uv, dx, dy).r;
    }
    roughness = max(roughness, MIN_ROUGHNESS);
    var alpha = roughness * roughness;
    let f0 = mix(vec3<f32>(0.04), albedo, metallic);
    let diffuse_color = albedo * (1.0 - metallic);
    if BRDF == BRDF_GGX {
        shininess = 2.0 / (alpha * alpha) - 2.0;
    }
    if TOKSVIG {
        // Toksvig (2005), "Mipmapping normal maps": a mean normal of length |Na| < 1 means the
        // footprint's normals spread, so the lobe widens: s' = ft·s with
        // ft = |Na| / (|Na| + s(1 − |Na|)); (1 + s')/(1 + s) keeps the highlight's energy.
        // This removes the shimmer of distant normal-mapped surfaces.
        let ft = normal_length / (normal_length + shininess * (1.0 - normal_length));
        let s_eff = max(ft * shininess, 1.0);
        if BRDF == BRDF_GGX {
            // GGX's distribution is normalised: only the width changes, and only wider (the
            // exponent's floor of 1 above would narrow a lobe rougher than s = 1's).
            alpha = max(alpha, sqrt(2.0 / (ft * shininess + 2.0)));
        } else {
            spec_strength *= (1.0 + s_eff) / (1.0 + shininess);
        }
        shininess = s_eff;
    }
    // The ambient light, a uniform sky of radiance globals.ambient: it reflects its radiance
    // times the BRDF's directional albedo, the albedo for Lambert (Blinn-Phong's lobe is left
    // out of it, as the tutorial does) and under GGX the diffuse part's plus the lobe's
    // F0 · A + B (relief_core::brdf, at the widened α).
    var ambient_albedo = albedo;
    if BRDF == BRDF_GGX {
        let dfg = dfg_albedo(max(dot(n_ts, eye_ts), 0.0), sqrt(alpha));
        ambient_albedo = diffuse_color + spec_strength * (f0 * dfg.x + dfg.y);
    }
    var color = globals.ambient.rgb * ambient_albedo;
    if AO && TECHNIQUE >= TECH_PARALLAX {
        color *= ambient_occlusion(uv).light;
    }
    if OCCLUSION_MAP {
        // At the traced texture coordinate, as the albedo and normal are read.
        color *= textureSampleGrad(occlusion_map, material_sampler, uv, dx, dy).r;
    }
    for (var i = 0u; i < min(globals.light_count, MAX_LIGHTS); i++) {
        let light = globals.lights[i];
        // Homogeneous, so one expression serves both kinds: w = 0 leaves the direction alone
        // and removes the fall-off below. From the traced point, not the polygon's: a point
        // light near deep relief is seen from the point shaded (direction, fall-off, a sphere
        // light's angle and the shadow ray's start all agree there).
        let to_light = light.position.xyz - hit_view * light.position.w;
        let d2 = dot(to_light, to_light) * light.position.w;
        let l = normalize(view_to_tangent * to_light);
        if l.z <= 0.0 {
            // Behind the polygon: the geometric surface shadows it whatever the normal map says.
            continue;
        }
        let diffuse = max(dot(n_ts, l), 0.0);
        // Blinn-Phong (Blinn 1977): the half vector between light and eye.
        let h = normalize(l + eye_ts);
        var reflected: vec3<f32>;
        if BRDF == BRDF_GGX {
            // π f_s N·L + diffuse N·L: the Lambert term keeps Blinn-Phong's albedo · N·L (π
            // folded into the light's intensity), so the specular lobe takes the same π.
            reflected = (diffuse_color + spec_strength * PI * ggx_specular(n_ts, l, eye_ts, h, alpha, f0)) * diffuse;
        } else {
            var specular = 0.0;
            if diffuse > 0.0 {
                specular = pow(max(dot(n_ts, h), 0.0), shininess);
            }
            reflected = albedo * diffuse + spec_strength * specular;
        }
        // Intensity over (1 + d²): inverse-square fall-off without the singularity at d = 0
        // (d = 0 for a directional light).
        var attenuation = light.color.w / (1.0 + d2);
        if SHADOWS != SHADOW_OFF && TECHNIQUE >= TECH_PARALLAX {
            attenuation *= light_visibility(uv, tr.depth, l, light_radius(light, to_light), dx, dy).light;
        }
        if OBJECT_SHADOWS != OBJECT_SHADOWS_OFF {
            // At the traced point: an object's shadow falls into the relief's hollows.
            attenuation *= object_shadow(i, hit_view, light_radius(light, to_light), in.clip.xy);
        }
        color += light.color.rgb * attenuation * reflected;
    }
    if EMISSIVE {
        // Emitted radiance, at the traced texture coordinate as the albedo is read (glTF 2.0
        // §3.9.4: factor × texture); no light, shadow or occlusion changes it.
        color += globals.emissive.rgb * textureSampleGrad(emissive_map, material_sampler, uv, dx, dy).rgb;
    }
    out.color = vec4<f32>(color, 1.0);
    return out;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return shade(in, front).color;
}

struct DepthOut {
    @location(0) color: vec4<f32>,
    @builtin(frag_depth) depth: f32,
}

// --depth-offset: the same shading, and the depth of the traced point, so that parallax surfaces
// intersect other geometry where the relief says, not where the polygon is.
@fragment
fn fs_depth(in: VertexOut, @builtin(front_facing) front: bool) -> DepthOut {
    let s = shade(in, front);
    var out: DepthOut;
    out.color = s.color;
    out.depth = s.depth;
    return out;
}

// GGX's specular BRDF f_s = D · V · F for unit normal n, light l, eye v and their half vector
// h: the Trowbridge-Reitz distribution D = α² / (π ((n·h)² (α² − 1) + 1)²) (Walter et al. 2007),
// the height-correlated Smith visibility V = G / (4 n·l n·v) (Heitz 2014, eq. 99, in Filament's
// form) and Schlick's (1994) Fresnel on v·h. relief_render's GPU test checks it against the same
// formulas in f64.
fn ggx_specular(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, h: vec3<f32>, alpha: f32, f0: vec3<f32>) -> vec3<f32> {
    let nl = max(dot(n, l), 0.0);
    let nv = max(dot(n, v), 1e-4);
    let nh = max(dot(n, h), 0.0);
    let vh = max(dot(v, h), 0.0);
    let a2 = alpha * alpha;
    let k = nh * nh * (a2 - 1.0) + 1.0;
    let d = a2 / (PI * k * k);
    let vis = 0.5 / (nl * sqrt(nv * nv * (1.0 - a2) + a2) + nv * sqrt(nl * nl * (1.0 - a2) + a2) + 1e-7);
    let f = f0 + (vec3<f32>(1.0) - f0) * pow(1.0 - vh, 5.0);
    return d * vis * f;
}

// The table's (A, B) at N·V = nv and roughness r (relief_core::brdf::dfg_coord: the edge
// texels' centres hold 0 and 1).
fn dfg_albedo(nv: f32, r: f32) -> vec2<f32> {
    let n = vec2<f32>(textureDimensions(dfg_table));
    let coord = (clamp(vec2<f32>(sqrt(nv), r), vec2<f32>(0.0), vec2<f32>(1.0)) * (n - 1.0) + 0.5) / n;
    return textureSampleLevel(dfg_table, dfg_sampler, coord, 0.0).rg;
}

fn sign_or_one(x: f32) -> f32 {
    return select(1.0, -1.0, x < 0.0);
}

// Baked ambient occlusion (Shading::ao_baked, renderer.rs): ambient_occlusion at every texel
// centre of a target the height map's size, times the material's occlusion map, drawn once per
// material, height scale and radius and then sampled like an occlusion map at the traced
// texture coordinate. Exact at the texel centres (the material tiles, so one repeat holds every
// value), filtered between them, and eight horizon walks per texel once instead of per pixel
// every frame.
@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle over the whole target: (-1, -1), (3, -1), (-1, 3).
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_bake_ao(@builtin(position) pixel: vec4<f32>) -> @location(0) vec4<f32> {
    // The pixel's centre is the texel's: uv = (x + 0.5) / width (row 0 at v = 0, as textures),
    // the bake's size in params.yz (the height map's, or a fraction of it for large maps).
    let uv = pixel.xy / globals.params.yz;
    var ao = ambient_occlusion(uv).light;
    if OCCLUSION_MAP {
        ao *= textureSampleLevel(occlusion_map, material_sampler, uv, 0.0).r;
    }
    return vec4<f32>(ao, 0.0, 0.0, 1.0);
}
