// The tangent frame and its spaces: the vertex shader moves position, normal and tangent to view
// space (normals by the inverse-transpose normal matrix, tangents by the model-view, the mirror sign
// folded into the handedness), where the fragment shader rebuilds B = w · cross(N, T).
// #import bindings

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // xyz = tangent, w = handedness (±1), as glTF and MikkTSpace store it.
    @location(3) tangent: vec4<f32>,
    // The albedo's texture coordinate (equal to `uv` unless the mesh has a second set).
    @location(4) uv1: vec2<f32>,
    // Linear RGBA multiplying the base colour (a glTF's COLOR_0; white without).
    @location(5) color: vec4<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) view_pos: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) normal: vec3<f32>,
    // xyz = view-space tangent, w = handedness including the transform's mirror sign.
    @location(3) tangent: vec4<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
    // Object-space position and normal (triplanar mapping).
    @location(6) obj_pos: vec3<f32>,
    @location(7) obj_normal: vec3<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    let p = globals.model_view * vec4<f32>(v.position, 1.0);
    out.clip = globals.clip_from_model * vec4<f32>(v.position, 1.0);
    out.view_pos = p.xyz;
    out.uv = v.uv * globals.uv_scale;
    out.uv1 = v.uv1 * globals.uv_scale;
    out.color = v.color;
    out.obj_pos = v.position;
    out.obj_normal = v.normal;
    // MikkTSpace's rule (mikktspace.h, "vertex shader"): normalise N and T per vertex, do not
    // renormalise per fragment, and rebuild B per fragment from the interpolated N and T. That is
    // what makes a baked normal map come out exactly as the baker saw it.
    let nm = mat3x3<f32>(globals.normal_matrix[0].xyz, globals.normal_matrix[1].xyz, globals.normal_matrix[2].xyz);
    let mv = mat3x3<f32>(globals.model_view[0].xyz, globals.model_view[1].xyz, globals.model_view[2].xyz);
    out.normal = normalize(nm * v.normal);
    out.tangent = vec4<f32>(normalize(mv * v.tangent.xyz), v.tangent.w * globals.params.w);
    return out;
}
