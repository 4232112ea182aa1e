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

// Keep in sync with `DebugView` in scene.rs.
const DEBUG_NONE: u32 = 0u;
const DEBUG_NORMALS: u32 = 1u;
const DEBUG_TANGENTS: u32 = 2u;
const DEBUG_BITANGENTS: u32 = 3u;
const DEBUG_UV: u32 = 4u;
const DEBUG_HEIGHT: u32 = 5u;
const DEBUG_STEPS: u32 = 6u;

const FLAG_OFFSET_LIMIT: u32 = 1u;

struct Light {
    // View-space position; w unused.
    position: vec4<f32>,
    // Linear RGB colour; w = intensity.
    color: vec4<f32>,
}

// Mirrors `Globals` in renderer.rs; a CPU test checks size and offsets against naga's layout.
struct Globals {
    model_view: mat4x4<f32>,
    clip_from_model: mat4x4<f32>,
    // Inverse transpose of the model-view's 3×3, padded to a mat4. Normals need it; tangents do
    // not (they are surface directions and transform with the model-view itself).
    normal_matrix: mat4x4<f32>,
    lights: array<Light, 8>,
    // rgb = ambient light colour.
    ambient: vec4<f32>,
    // x = height scale (UV units), y = specular exponent, z = specular strength,
    // w = sign of det(model-view): a mirroring transform flips the handedness of every frame.
    params: vec4<f32>,
    technique: u32,
    debug_view: u32,
    light_count: u32,
    flags: u32,
    layers_min: u32,
    layers_max: u32,
    refine_steps: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> globals: Globals;
@group(1) @binding(0) var albedo_map: texture_2d<f32>;
@group(1) @binding(1) var normal_map: texture_2d<f32>;
@group(1) @binding(2) var height_map: texture_2d<f32>;
@group(1) @binding(3) var material_sampler: sampler;
// Trilinear without anisotropy: see `height_sampler` in renderer.rs.
@group(1) @binding(4) var height_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // xyz = tangent, w = handedness (±1), as glTF and MikkTSpace store it.
    @location(3) tangent: vec4<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) view_pos: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) normal: vec3<f32>,
    // xyz = view-space tangent, w = handedness including the transform's mirror sign.
    @location(3) tangent: vec4<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    let p = globals.model_view * vec4<f32>(v.position, 1.0);
    out.clip = globals.clip_from_model * vec4<f32>(v.position, 1.0);
    out.view_pos = p.xyz;
    out.uv = v.uv;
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
    samples: u32,
}

// Parallax along the tangent-space eye vector `v` (unit, v.z > 0). In tangent space +x is +u and
// +y is *image up*, i.e. -v in texture coordinates, hence the sign flip on y below. `shift` is the
// texture-coordinate displacement that reaches the deepest point (depth 1) of the height field.
fn trace(uv0: vec2<f32>, v: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>) -> Trace {
    var t: Trace;
    t.uv = uv0;
    t.samples = 0u;
    let scale = globals.params.x;
    let tech = globals.technique;
    if scale <= 0.0 || tech < TECH_PARALLAX {
        return t;
    }
    let vz = max(v.z, 1e-3);
    var dir = vec2<f32>(-v.x, v.y);
    if tech == TECH_PARALLAX {
        // The tutorial's single step (Kaneko et al. 2001): offset by the depth read at the entry
        // point. Offset limiting (Welsh 2004) drops the 1/v.z so grazing views cannot swim away.
        let depth = 1.0 - height_at(uv0, dx, dy);
        t.samples = 1u;
        var shift = dir * scale * depth;
        if (globals.flags & FLAG_OFFSET_LIMIT) == 0u {
            shift = shift / vz;
        }
        t.uv = uv0 + shift;
        return t;
    }
    // Steep parallax (McGuire & McGuire 2005): march equal depth layers, more when grazing.
    let n_layers = mix(f32(globals.layers_max), f32(globals.layers_min), clamp(v.z, 0.0, 1.0));
    let layers = max(1.0, round(n_layers));
    let layer_depth = 1.0 / layers;
    let step_uv = dir / vz * scale * layer_depth;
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
        let w = gap / (gap - prev_gap);
        uv = mix(uv, prev_uv, clamp(w, 0.0, 1.0));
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
    }
    t.uv = uv;
    t.samples = samples;
    return t;
}

// Heat colour for a count: blue (few) → green → yellow → red (64 or more).
fn heat(x: f32) -> vec3<f32> {
    let t = clamp(x, 0.0, 1.0);
    return clamp(vec3<f32>(4.0 * t - 2.0, 2.0 - abs(4.0 * t - 2.0), 2.0 - 4.0 * t), vec3<f32>(0.0), vec3<f32>(1.0));
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Gradients once, in uniform control flow, before any branch or loop.
    let dx = dpdx(in.uv);
    let dy = dpdy(in.uv);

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
    let tr = trace(in.uv, eye_ts, dx, dy);
    let uv = tr.uv;

    // The shading normal in tangent space.
    var n_ts = vec3<f32>(0.0, 0.0, 1.0);
    if globals.technique != TECH_FLAT {
        // The map was decoded from `rgb * 2 - 1` on the CPU (with the Y convention applied) and
        // stored as signed normalised texels, so it is read back as the vector itself.
        let m = textureSampleGrad(normal_map, material_sampler, uv, dx, dy).xyz;
        // Build it as MikkTSpace does, from the unnormalised frame, then express it in the
        // orthonormal frame (a change of basis only: the lighting below is unchanged by it).
        let nv = normalize(m.x * t_i + m.y * b_i + m.z * n_i);
        n_ts = view_to_tangent * nv;
    }

    switch globals.debug_view {
        case DEBUG_NORMALS: {
            return vec4<f32>(srgb_to_linear(normalize(tangent_to_view * n_ts) * 0.5 + 0.5), 1.0);
        }
        case DEBUG_TANGENTS: {
            return vec4<f32>(srgb_to_linear(t * 0.5 + 0.5), 1.0);
        }
        case DEBUG_BITANGENTS: {
            return vec4<f32>(srgb_to_linear(b * 0.5 + 0.5), 1.0);
        }
        case DEBUG_UV: {
            return vec4<f32>(srgb_to_linear(vec3<f32>(fract(uv), 0.0)), 1.0);
        }
        case DEBUG_HEIGHT: {
            return vec4<f32>(srgb_to_linear(vec3<f32>(height_at(uv, dx, dy))), 1.0);
        }
        case DEBUG_STEPS: {
            return vec4<f32>(srgb_to_linear(heat(f32(tr.samples) / 64.0)), 1.0);
        }
        default: {}
    }

    let albedo = textureSampleGrad(albedo_map, material_sampler, uv, dx, dy).rgb;
    var color = globals.ambient.rgb * albedo;
    let shininess = globals.params.y;
    let spec_strength = globals.params.z;
    for (var i = 0u; i < min(globals.light_count, MAX_LIGHTS); i++) {
        let light = globals.lights[i];
        let to_light = light.position.xyz - in.view_pos;
        let d2 = dot(to_light, to_light);
        let l = normalize(view_to_tangent * to_light);
        if l.z <= 0.0 {
            // Behind the polygon: the geometric surface shadows it whatever the normal map says.
            continue;
        }
        let diffuse = max(dot(n_ts, l), 0.0);
        // Blinn-Phong (Blinn 1977): the half vector between light and eye.
        let h = normalize(l + eye_ts);
        var specular = 0.0;
        if diffuse > 0.0 {
            specular = pow(max(dot(n_ts, h), 0.0), shininess);
        }
        // Intensity over (1 + d²): inverse-square fall-off without the singularity at d = 0.
        let attenuation = light.color.w / (1.0 + d2);
        color += light.color.rgb * attenuation * (albedo * diffuse + spec_strength * specular);
    }
    return vec4<f32>(color, 1.0);
}

fn sign_or_one(x: f32) -> f32 {
    return select(1.0, -1.0, x < 0.0);
}
