// Draws a texture over the viewport of a render pass, bilinearly filtered: the viewer's reduced
// render scale (a scene drawn at a fraction of its on-screen size, then stretched to it). An
// sRGB source is filtered in linear light (the sampler decodes it) and an sRGB target re-encodes.

@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var src_sampler: sampler;

struct VsOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VsOut {
    // One triangle covering the viewport; uv (0, 0) at its top-left corner, as in the texture.
    let t = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var o: VsOut;
    o.pos = vec4<f32>(t.x * 2.0 - 1.0, 1.0 - t.y * 2.0, 0.0, 1.0);
    o.uv = t;
    return o;
}

@fragment
fn fs_main(v: VsOut) -> @location(0) vec4<f32> {
    return textureSampleLevel(src, src_sampler, v.uv, 0.0);
}
