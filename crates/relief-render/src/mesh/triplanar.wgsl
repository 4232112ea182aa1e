// Triplanar mapping (TRIPLANAR, `--mapping triplanar`): the material projected along the three
// object-space axes and blended by the normal's components raised to a sharpness (weights that
// sum to 1), for meshes without texture coordinates. Each plane has its own tangent frame,
// chosen so that a face looking down an axis sees the texture upright and unmirrored, as the
// built-in quad's UVs lay it out (u right, image up along B); the normal map is reoriented per
// plane by the whiteout blend (Golus 2017, "Normal Mapping for a Triplanar Shader"): the map's
// xy plus the surface normal's components along T and B, its z times the normal's along the
// axis, so that where one plane dominates the lighting is that of the same map UV-mapped.
// #import bindings height_field parallax

struct Triplanar {
    uv_x: vec2<f32>,
    uv_y: vec2<f32>,
    uv_z: vec2<f32>,
    dx_x: vec2<f32>,
    dx_y: vec2<f32>,
    dx_z: vec2<f32>,
    dy_x: vec2<f32>,
    dy_y: vec2<f32>,
    dy_z: vec2<f32>,
    // The planes' blend weights (sum 1).
    w: vec3<f32>,
    // The normal's sign along each axis (1 at 0): which side each plane is seen from.
    s: vec3<f32>,
}

// The plane tangents T and image-up directions B (object space) of the axis planes.
fn tri_t_x(s: vec3<f32>) -> vec3<f32> { return vec3<f32>(0.0, 0.0, -s.x); }
fn tri_t_y(s: vec3<f32>) -> vec3<f32> { return vec3<f32>(s.y, 0.0, 0.0); }
fn tri_t_z(s: vec3<f32>) -> vec3<f32> { return vec3<f32>(s.z, 0.0, 0.0); }
const TRI_B_X: vec3<f32> = vec3<f32>(0.0, 1.0, 0.0);
const TRI_B_Y: vec3<f32> = vec3<f32>(0.0, 0.0, -1.0);
const TRI_B_Z: vec3<f32> = vec3<f32>(0.0, 1.0, 0.0);

// The projections of object-space point `p` with unit normal `n`, and their screen-space
// gradients: call in uniform control flow. globals.mapping.x = repeats per object unit,
// y = the blend's sharpness. The origin maps to the middle of a repeat (u = v = ½), as the
// quad's centre does.
fn triplanar_setup(p: vec3<f32>, n: vec3<f32>) -> Triplanar {
    var tp: Triplanar;
    tp.s = select(vec3<f32>(1.0), vec3<f32>(-1.0), n < vec3<f32>(0.0));
    let k = globals.mapping.x;
    tp.uv_x = vec2<f32>(dot(p, tri_t_x(tp.s)), -dot(p, TRI_B_X)) * k + 0.5;
    tp.uv_y = vec2<f32>(dot(p, tri_t_y(tp.s)), -dot(p, TRI_B_Y)) * k + 0.5;
    tp.uv_z = vec2<f32>(dot(p, tri_t_z(tp.s)), -dot(p, TRI_B_Z)) * k + 0.5;
    tp.dx_x = dpdx(tp.uv_x);
    tp.dx_y = dpdx(tp.uv_y);
    tp.dx_z = dpdx(tp.uv_z);
    tp.dy_x = dpdy(tp.uv_x);
    tp.dy_y = dpdy(tp.uv_y);
    tp.dy_z = dpdy(tp.uv_z);
    let w = pow(abs(n), vec3<f32>(globals.mapping.y));
    tp.w = w / max(w.x + w.y + w.z, 1e-6);
    return tp;
}

// Texture `t` blended over the three planes.
fn tri_sample(t: texture_2d<f32>, tp: Triplanar) -> vec4<f32> {
    var c = vec4<f32>(0.0);
    if tp.w.x > 0.0 {
        c += textureSampleGrad(t, material_sampler, tp.uv_x, tp.dx_x, tp.dy_x) * tp.w.x;
    }
    if tp.w.y > 0.0 {
        c += textureSampleGrad(t, material_sampler, tp.uv_y, tp.dx_y, tp.dy_y) * tp.w.y;
    }
    if tp.w.z > 0.0 {
        c += textureSampleGrad(t, material_sampler, tp.uv_z, tp.dx_z, tp.dy_z) * tp.w.z;
    }
    return c;
}

// A map at the shaded point: at `uv` with its gradients, or blended over the planes.
fn map_sample(t: texture_2d<f32>, uv: vec2<f32>, dx: vec2<f32>, dy: vec2<f32>, tp: Triplanar) -> vec4<f32> {
    if TRIPLANAR {
        return tri_sample(t, tp);
    }
    return textureSampleGrad(t, material_sampler, uv, dx, dy);
}

// One plane's normal-map texel reoriented onto the surface (whiteout): object space.
fn tri_whiteout(m: vec3<f32>, n: vec3<f32>, t: vec3<f32>, b: vec3<f32>, a: vec3<f32>) -> vec3<f32> {
    return normalize(t * (m.x + dot(n, t)) + b * (m.y + dot(n, b)) + a * (abs(m.z) * dot(n, a)));
}

// The blended normal (object space) at unit surface normal `n`, and (w) the blended length of
// the mean normal over the footprint, which Toksvig's correction reads.
fn tri_normal(tp: Triplanar, n: vec3<f32>) -> vec4<f32> {
    var sum = vec3<f32>(0.0);
    var length = 0.0;
    if tp.w.x > 0.0 {
        let m = normal_texel(textureSampleGrad(normal_map, material_sampler, tp.uv_x, tp.dx_x, tp.dy_x));
        sum += tri_whiteout(m.xyz, n, tri_t_x(tp.s), TRI_B_X, vec3<f32>(1.0, 0.0, 0.0)) * tp.w.x;
        length += m.w * tp.w.x;
    }
    if tp.w.y > 0.0 {
        let m = normal_texel(textureSampleGrad(normal_map, material_sampler, tp.uv_y, tp.dx_y, tp.dy_y));
        sum += tri_whiteout(m.xyz, n, tri_t_y(tp.s), TRI_B_Y, vec3<f32>(0.0, 1.0, 0.0)) * tp.w.y;
        length += m.w * tp.w.y;
    }
    if tp.w.z > 0.0 {
        let m = normal_texel(textureSampleGrad(normal_map, material_sampler, tp.uv_z, tp.dx_z, tp.dy_z));
        sum += tri_whiteout(m.xyz, n, tri_t_z(tp.s), TRI_B_Z, vec3<f32>(0.0, 0.0, 1.0)) * tp.w.z;
        length += m.w * tp.w.z;
    }
    return vec4<f32>(normalize(sum), length);
}

// Planes of less weight than this are not traced (their texture coordinate is the projection's);
// from it to twice it their traced offset fades in, so no seam shows where one starts.
const TRI_TRACE_MIN: f32 = 0.05;

// Eye vector `e` (object space) in a plane's tangent frame at the surface: the plane's T and
// image-up B made tangent to the surface (Gram-Schmidt against the unit normal `n`), `n` as the
// frame's normal. Where the surface faces down the plane's axis this is the plane's own frame,
// the frame a UV-mapped face would have.
fn tri_plane_eye(e: vec3<f32>, n: vec3<f32>, t: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    let tt = normalize(t - n * dot(n, t));
    let bb = normalize(b - n * dot(n, b) - tt * dot(tt, b));
    return vec3<f32>(dot(e, tt), dot(e, bb), dot(e, n));
}

// One plane's parallax: its projected texture coordinate moved to the traced one.
fn tri_trace_plane(uv: ptr<function, vec2<f32>>, w: f32, e: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>, acc: ptr<function, Trace>) {
    if w < TRI_TRACE_MIN {
        return;
    }
    let r = faded_trace(*uv, e, dx, dy);
    let k = clamp(w / TRI_TRACE_MIN - 1.0, 0.0, 1.0);
    *uv = mix(*uv, r.uv, k);
    (*acc).depth += r.depth * k * w;
    (*acc).samples += r.samples;
}

// Parallax per plane (a parallax technique under TRIPLANAR): every plane of weight at least
// TRI_TRACE_MIN traced by the technique in its own tangent frame (tri_plane_eye), the planes'
// coordinates replaced by the traced ones (so every map is read where each plane's ray hit),
// and the depth their weighted mean. It costs one trace per plane drawn: one where a plane
// dominates, up to three at the corners. `n`: the unit object-space normal, `e` the unit
// object-space eye vector.
fn tri_trace(tp: ptr<function, Triplanar>, n: vec3<f32>, e: vec3<f32>) -> Trace {
    var acc: Trace;
    acc.uv = vec2<f32>(0.0);
    acc.depth = 0.0;
    acc.samples = 0u;
    if TECHNIQUE < TECH_PARALLAX {
        return acc;
    }
    let s = (*tp).s;
    let w = (*tp).w;
    var uv = (*tp).uv_x;
    tri_trace_plane(&uv, w.x, tri_plane_eye(e, n, tri_t_x(s), TRI_B_X), (*tp).dx_x, (*tp).dy_x, &acc);
    (*tp).uv_x = uv;
    uv = (*tp).uv_y;
    tri_trace_plane(&uv, w.y, tri_plane_eye(e, n, tri_t_y(s), TRI_B_Y), (*tp).dx_y, (*tp).dy_y, &acc);
    (*tp).uv_y = uv;
    uv = (*tp).uv_z;
    tri_trace_plane(&uv, w.z, tri_plane_eye(e, n, tri_t_z(s), TRI_B_Z), (*tp).dx_z, (*tp).dy_z, &acc);
    (*tp).uv_z = uv;
    return acc;
}
