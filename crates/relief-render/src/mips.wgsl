// Mip levels built on the GPU, one render pass per level, each fragment reading its footprint in
// the level above with textureLoad. Each kind of map has its own filter (see relief_core::mip,
// the CPU reference these match):
//  * colour: the source view is sRGB, so loads return linear values and the sRGB target
//    re-encodes: the average is taken in linear light;
//  * normals: rgb = unit direction, a = length of the mean before normalising; the next level
//    averages dir·length (the unnormalised means) and stores its direction and length;
//    an 8-bit normal map (fs_normal8) stores the direction as `dir · ½ + ½`;
//  * heights: the mean.
// (The exact tracer's pyramid is built on the CPU: relief_core::mip::exact_pyramid.)
// Footprints follow the CPU rule: 2×2, and the last row / column of an odd-sized level folds into
// the last output texel, so no texel is lost.

@group(0) @binding(0) var src: texture_2d<f32>;

struct VsOut {
    @builtin(position) pos: vec4<f32>,
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> VsOut {
    // One triangle covering the viewport.
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var o: VsOut;
    o.pos = vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
    return o;
}

// The source texels [lo, hi] (inclusive) that output texel `p` of the next level covers.
fn footprint(p: vec2<u32>, out_size: vec2<u32>) -> array<vec2<u32>, 2> {
    let s = textureDimensions(src, 0);
    let lo = min(p * 2u, s - 1u);
    var hi = min(p * 2u + 1u, s - 1u);
    if p.x == out_size.x - 1u { hi.x = s.x - 1u; }
    if p.y == out_size.y - 1u { hi.y = s.y - 1u; }
    return array<vec2<u32>, 2>(lo, hi);
}

struct Size {
    out_size: vec2<u32>,
}
@group(0) @binding(1) var<uniform> size: Size;

@fragment
fn fs_mean(v: VsOut) -> @location(0) vec4<f32> {
    let f = footprint(vec2<u32>(v.pos.xy), size.out_size);
    var acc = vec4<f32>(0.0);
    var n = 0.0;
    for (var y = f[0].y; y <= f[1].y; y++) {
        for (var x = f[0].x; x <= f[1].x; x++) {
            acc += textureLoad(src, vec2<u32>(x, y), 0);
            n += 1.0;
        }
    }
    return acc / n;
}

// The next level's normal at fragment `v`: the mean of dir · length over its footprint, as
// (unit direction, length). `encoded`: the map stores directions as dir · ½ + ½ (8-bit), read
// and written so.
fn normal_mean(v: VsOut, encoded: bool) -> vec4<f32> {
    let f = footprint(vec2<u32>(v.pos.xy), size.out_size);
    var acc = vec3<f32>(0.0);
    var n = 0.0;
    for (var y = f[0].y; y <= f[1].y; y++) {
        for (var x = f[0].x; x <= f[1].x; x++) {
            let t = textureLoad(src, vec2<u32>(x, y), 0);
            var d = t.xyz;
            if encoded {
                d = d * 2.0 - 1.0;
                d = d / max(length(d), 1e-8);
            }
            acc += d * t.w;
            n += 1.0;
        }
    }
    let mean = acc / n;
    let len = length(mean);
    var dir = vec3<f32>(0.0, 0.0, 1.0);
    if len >= 1e-8 {
        dir = mean / len;
    }
    if encoded {
        dir = dir * 0.5 + 0.5;
    }
    return vec4<f32>(dir, select(0.0, min(len, 1.0), len >= 1e-8));
}

@fragment
fn fs_normal(v: VsOut) -> @location(0) vec4<f32> {
    return normal_mean(v, false);
}

// fs_normal for an 8-bit unorm normal map.
@fragment
fn fs_normal8(v: VsOut) -> @location(0) vec4<f32> {
    return normal_mean(v, true);
}
