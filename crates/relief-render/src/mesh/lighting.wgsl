// Lighting: sRGB decoding, and GGX's specular lobe and directional albedo (Trowbridge-Reitz D,
// height-correlated Smith V after Heitz 2014, Schlick F; Karis 2013's split-sum table).
// #import bindings

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    // Debug views write *encoded* values; the sRGB target would encode them again, so pre-decode.
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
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
