// Ambient occlusion of the height field by horizon walks, per pixel or baked into a texture by
// a full-screen pass (`fs_bake_ao`).
// #import bindings height_field exact shadows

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
    let size = field.size;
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
    use_field(0u);
    var ao = ambient_occlusion(uv).light;
    if OCCLUSION_MAP {
        ao *= textureSampleLevel(occlusion_map, material_sampler, uv, 0.0).r;
    }
    return vec4<f32>(ao, 0.0, 0.0, 1.0);
}
