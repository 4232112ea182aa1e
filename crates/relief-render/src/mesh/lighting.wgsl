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

// A view-space direction as the environment sees it: to world space, then turned by the
// environment's rotation about +Y (world d sees R(−θ) d of the map; env.rs's env_direction).
fn env_dir(d_view: vec3<f32>) -> vec3<f32> {
    let w = (globals.world_from_view * vec4<f32>(d_view, 0.0)).xyz;
    let s = globals.env.y;
    let c = globals.env.z;
    return normalize(vec3<f32>(c * w.x - s * w.z, w.y, s * w.x + c * w.z));
}

// The environment's irradiance at view-space normal `n` (Ramamoorthi & Hanrahan 2001, eq. 13,
// the band factors already in the coefficients), times its intensity.
fn env_irradiance(n_view: vec3<f32>) -> vec3<f32> {
    let d = env_dir(n_view);
    let x = d.x;
    let y = d.y;
    let z = d.z;
    let c = globals.env_sh;
    let e = c[0].rgb * 0.282095
        + c[1].rgb * (0.488603 * y) + c[2].rgb * (0.488603 * z) + c[3].rgb * (0.488603 * x)
        + c[4].rgb * (1.092548 * x * y) + c[5].rgb * (1.092548 * y * z)
        + c[6].rgb * (0.315392 * (3.0 * z * z - 1.0)) + c[7].rgb * (1.092548 * x * z)
        + c[8].rgb * (0.546274 * (x * x - y * y));
    return max(e, vec3<f32>(0.0)) * globals.env.x;
}

// The prefiltered environment along view-space direction `r` for perceptual roughness `r_p`
// (the split sum's first factor, Karis 2013), times its intensity.
fn env_specular(r_view: vec3<f32>, r_p: f32) -> vec3<f32> {
    let lod = clamp(r_p, 0.0, 1.0) * globals.env.w;
    return textureSampleLevel(env_cube, env_sampler, env_dir(r_view), lod).rgb * globals.env.x;
}

// Specular occlusion from ambient occlusion `ao` (Lagarde & de Rousiers 2014, "Moving Frostbite
// to PBR", eq. 54): how much of the reflected environment the occluder still lets through.
fn specular_occlusion(nv: f32, ao: f32, roughness: f32) -> f32 {
    return clamp(pow(nv + ao, exp2(-16.0 * roughness - 1.0)) - 1.0 + ao, 0.0, 1.0);
}
