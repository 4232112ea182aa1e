// Image-based lighting's preparation and its background (env.rs).
//
// fs_prefilter: one face of one mip level of the specular cube map, the environment convolved
// with GGX's lobe for the level's roughness (Karis 2013, "Real Shading in Unreal Engine 4": the
// split sum's first factor, with N = V = R), by importance sampling the lobe (Hammersley points)
// and reading the source at the mip level of each sample's solid angle (Křivánek & Colbert 2008,
// "Real-time Shading with Filtered Importance Sampling"), which removes the fireflies a small
// bright sun gives undersampled lobes.
//
// fs_background: the environment behind the scene, along each pixel's view ray.
//
// Directions are world space, +Y up; the equirectangular source's (u, v) looks along
// φ = 2π (u − ½), θ = π v (relief_core::env::direction).

const PI: f32 = 3.14159265;

@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var src_sampler: sampler;

struct Params {
    // The prefilter's: x = cube face (0..6 as +X, −X, +Y, −Y, +Z, −Z), y = roughness,
    // z = sample count, w = the source's texel count at level 0.
    prefilter: vec4<f32>,
    // The background's: clip → world direction (the inverse of projection × view, rotation only).
    world_from_clip: mat4x4<f32>,
    // x = intensity, y = sin, z = cos of the environment's rotation about +Y.
    env: vec4<f32>,
}
@group(0) @binding(2) var<uniform> params: Params;

struct VsOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) ndc: vec2<f32>,
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> VsOut {
    // One triangle covering the viewport, at the far plane (depth 1: behind everything).
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var o: VsOut;
    o.pos = vec4<f32>(uv * 2.0 - 1.0, 1.0, 1.0);
    o.ndc = uv * 2.0 - 1.0;
    return o;
}

// The source's radiance along world direction `d` at mip level `lod`.
fn source(d: vec3<f32>, lod: f32) -> vec3<f32> {
    let phi = atan2(d.x, -d.z);
    let uv = vec2<f32>(phi / (2.0 * PI) + 0.5, acos(clamp(d.y, -1.0, 1.0)) / PI);
    return textureSampleLevel(src, src_sampler, uv, lod).rgb;
}

// The direction of texel coordinate (s, t) in [-1, 1]² (t down) of cube face `face`, as the
// sampler maps directions to faces (Vulkan §16.5.4, the D3D / OpenGL table).
fn cube_direction(face: u32, s: f32, t: f32) -> vec3<f32> {
    switch face {
        case 0u: { return normalize(vec3<f32>(1.0, -t, -s)); }
        case 1u: { return normalize(vec3<f32>(-1.0, -t, s)); }
        case 2u: { return normalize(vec3<f32>(s, 1.0, t)); }
        case 3u: { return normalize(vec3<f32>(s, -1.0, -t)); }
        case 4u: { return normalize(vec3<f32>(s, -t, 1.0)); }
        default: { return normalize(vec3<f32>(-s, -t, -1.0)); }
    }
}

fn radical_inverse(i: u32) -> f32 {
    var b = (i << 16u) | (i >> 16u);
    b = ((b & 0x55555555u) << 1u) | ((b & 0xAAAAAAAAu) >> 1u);
    b = ((b & 0x33333333u) << 2u) | ((b & 0xCCCCCCCCu) >> 2u);
    b = ((b & 0x0F0F0F0Fu) << 4u) | ((b & 0xF0F0F0F0u) >> 4u);
    b = ((b & 0x00FF00FFu) << 8u) | ((b & 0xFF00FF00u) >> 8u);
    return f32(b) * 2.3283064365386963e-10;
}

@fragment
fn fs_prefilter(v: VsOut) -> @location(0) vec4<f32> {
    let face = u32(params.prefilter.x);
    let roughness = params.prefilter.y;
    let count = u32(params.prefilter.z);
    // NDC y is up; the face's t runs down.
    let n = cube_direction(face, v.ndc.x, -v.ndc.y);
    if roughness <= 0.0 || count <= 1u {
        return vec4<f32>(source(n, 0.0), 1.0);
    }
    let a = roughness * roughness;
    // A frame about n.
    let up = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(n.y) < 0.999);
    let tx = normalize(cross(up, n));
    let ty = cross(n, tx);
    // One source texel's solid angle (the map's mean: 4π over its texels).
    let omega_p = 4.0 * PI / params.prefilter.w;
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var i = 0u; i < count; i++) {
        let xi = vec2<f32>(f32(i) / f32(count), radical_inverse(i));
        // GGX's half-vector distribution (Walter et al. 2007, eq. 35–36).
        let phi = 2.0 * PI * xi.x;
        let cos_t = sqrt((1.0 - xi.y) / (1.0 + (a * a - 1.0) * xi.y));
        let sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
        let h = normalize(tx * (sin_t * cos(phi)) + ty * (sin_t * sin(phi)) + n * cos_t);
        let l = 2.0 * dot(n, h) * h - n;
        let nl = dot(n, l);
        if nl > 0.0 {
            // pdf(l) = D(h) (n·h) / (4 v·h) = D(h) / 4 with v = n.
            let d = a * a / (PI * pow(cos_t * cos_t * (a * a - 1.0) + 1.0, 2.0));
            let omega_s = 1.0 / (f32(count) * d * 0.25 + 1e-6);
            let lod = max(0.5 * log2(omega_s / omega_p) + 1.0, 0.0);
            sum += source(l, lod) * nl;
            weight += nl;
        }
    }
    return vec4<f32>(sum / max(weight, 1e-6), 1.0);
}

@fragment
fn fs_background(v: VsOut) -> @location(0) vec4<f32> {
    let far = params.world_from_clip * vec4<f32>(v.ndc, 1.0, 1.0);
    let d = normalize(far.xyz / far.w);
    // The environment turned by its rotation about +Y: world d sees R(−θ) d of the map.
    let s = params.env.y;
    let c = params.env.z;
    let e = vec3<f32>(c * d.x - s * d.z, d.y, s * d.x + c * d.z);
    return vec4<f32>(source(e, 0.0) * params.env.x, 1.0);
}
