// Shadows that objects cast on each other: shadow-map lookups with percentage-closer filtering,
// and PCSS penumbrae (Fernando 2005) from a blocker search in the raw depths.
// #import bindings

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
