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

// The field the exact tracer and everything that reads the pyramid work on: one mip level's
// bilinear field (relief_core::field), set by use_field before the first read. Private, so
// that the walk, the shadows and the occlusion of one pixel share it without passing it on.
struct Field {
    // Its size in texels (its mip level's).
    size: vec2<f32>,
    // Its atlas's corner in the shared texture.
    origin: vec2<i32>,
    // Its atlas's width (twice its padded width) and level-0 rows (where the band of its
    // coarser levels starts).
    width: i32,
    rows: i32,
    // Its pyramid's top level.
    top: i32,
}

var<private> field: Field;

// Selects field `level` (clamped to the fields there are).
fn use_field(level: u32) {
    let l = min(level, max(globals.field_count, 1u) - 1u);
    let f = globals.fields[l];
    let base = vec2<u32>(globals.material.zw);
    field.size = vec2<f32>(max(base >> vec2<u32>(l), vec2<u32>(1u)));
    field.origin = vec2<i32>(f.xy);
    field.width = i32(f.z);
    field.rows = i32(f.w & 0xffffu);
    field.top = i32(f.w >> 16u);
}

// The current field's pyramid entry for cell cc of `level`, as stored (see exact_pyramid). Within
// a level, each pair of rows is stored as one row, the pair's two entries of a column side by
// side (relief_core::mip::exact_pyramid_position), so that the cell beyond either face of the
// one just read is often in the same cache line: in plain rows the cell below is a whole row
// away. Level k >= 1 lies in the band below level 0, after levels 1..k, at
// x = width - 2 (width >> k) (relief_core::mip::exact_pyramid_atlas_origin): the level is
// picked by arithmetic on the coordinates, one mip level read everywhere, which adapters that
// fetch one mip level per 2×2 pixel quad (llvmpipe's GL) also read right.
fn pyramid_texel(cc: vec2<i32>, level: i32) -> vec4<u32> {
    let local = vec2<i32>((cc.x << 1u) | (cc.y & 1), cc.y >> 1u);
    let band = vec2<i32>(field.width - 2 * (field.width >> u32(level)), field.rows);
    return textureLoad(exact_pyramid, field.origin + local + select(vec2<i32>(0), band, level > 0), 0);
}

// Unorm16 heights as stored, as f32: k · (1 / 65535), a multiply, correctly rounded, so these
// are the CPU's numbers (relief_core::field::decode_unorm16; a division need not be exact).
fn unorm16(x: vec4<u32>) -> vec4<f32> {
    return vec4<f32>(x) * (1.0 / 65535.0);
}

// 16-bit two's-complement values as stored, as f32 (a bound's fixed point values).
fn signed16(x: vec4<u32>) -> vec4<f32> {
    return vec4<f32>(bitcast<vec4<i32>>(x << vec4<u32>(16u)) >> vec4<u32>(16u));
}

// The step of a level-`level` bound's slopes, 2^-15 / 2^level (relief_core::field::slope_unit),
// built from its exponent: exact.
fn slope_unit(level: i32) -> f32 {
    return bitcast<f32>(u32(112 - level) << 23u);
}

// The step of a tilted bound's plane values (relief_core::field::PLANE_UNIT).
const PLANE_UNIT: f32 = 1.0 / 8192.0;

// The bilinearly interpolated height at uv from the current field's level 0 (the field the exact
// tracer intersects; the material tiles).
fn field_at(uv: vec2<f32>) -> f32 {
    let size = field.size;
    // uv is first brought into the first tile, so that the cell index is at least -1 and wraps
    // with non-negative operands: a signed `%` of a negative number is undefined in GLSL, which
    // naga emits as is (llvmpipe's GL returns (-1 as u32) % n: right for a power of two, a
    // wrong cell otherwise, and wrong shadows along a 300×200 map's u = 0 and v = 0 edges), and
    // without VK_KHR_maintenance8 it is poison in Vulkan's SPIR-V (gfx-rs/wgpu#9674, #9687).
    let p = (uv - floor(uv)) * size - 0.5;
    let c = floor(p);
    let f = p - c;
    let n = vec2<i32>(size);
    let corners = unorm16(pyramid_texel((vec2<i32>(c) + n) % n, 0));
    return mix(mix(corners.r, corners.g, f.x), mix(corners.b, corners.a, f.x), f.y);
}
