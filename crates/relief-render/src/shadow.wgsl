// Object shadows (shadow.rs): the shadow-casting objects drawn, depth only, from each light's
// shadow view. mesh.wgsl reads the result (`object_shadow`).

// One caster in one shadow view; one aligned slot per object and view, chosen by dynamic offset.
struct Caster {
    // The object's model space to the view's clip space.
    clip_from_model: mat4x4<f32>,
    // x = how far each vertex is pushed inward, in texture-coordinate units (the relief's
    // deepest depth): to the bottom of the object's relief, so that its polygons, which lie
    // above the relief, do not shadow it (shadow.rs). y = a cut-out caster's alpha cutoff (its
    // albedo's alpha times its vertex colour's below it casts no shadow), zw = its UV scale.
    push: vec4<f32>,
}
@group(0) @binding(0) var<uniform> caster: Caster;

@vertex
fn vs_shadow(
    @location(0) position: vec3<f32>,
    // Where one texture-coordinate unit of depth moves this vertex (GpuMesh::shadow_offsets).
    @location(6) offset: vec3<f32>,
) -> @builtin(position) vec4<f32> {
    return caster.clip_from_model * vec4<f32>(position - offset * caster.push.x, 1.0);
}

// A cut-out caster (glTF alphaMode MASK, or BLEND cut at half): its albedo's alpha, read where
// the surface shader reads it (uv1, which is uv where the mesh has one set; scaled as the
// surface's UVs are), decides which fragments cast.
@group(1) @binding(0) var albedo_map: texture_2d<f32>;
@group(1) @binding(1) var albedo_sampler: sampler;

struct CutoutOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) alpha: f32,
}

@vertex
fn vs_cutout(
    @location(0) position: vec3<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
    @location(6) offset: vec3<f32>,
) -> CutoutOut {
    var out: CutoutOut;
    out.pos = caster.clip_from_model * vec4<f32>(position - offset * caster.push.x, 1.0);
    out.uv = uv1 * caster.push.zw;
    out.alpha = color.a;
    return out;
}

@fragment
fn fs_cutout(in: CutoutOut) {
    if textureSample(albedo_map, albedo_sampler, in.uv).a * in.alpha < caster.push.y {
        discard;
    }
}
