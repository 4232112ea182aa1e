// The height field the parallax techniques trace: filtered height reads, the exact tracer's
// min/max pyramid, and the results a trace returns.
// #import bindings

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
