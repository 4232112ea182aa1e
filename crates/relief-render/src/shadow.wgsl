// Object shadows (shadow.rs): the shadow-casting objects drawn, depth only, from each light's
// shadow view. mesh.wgsl reads the result (`object_shadow`).

// One caster in one shadow view; one aligned slot per object and view, chosen by dynamic offset.
struct Caster {
    // The object's model space to the view's clip space.
    clip_from_model: mat4x4<f32>,
    // x = how far each vertex is pushed inward, in texture-coordinate units (the relief's
    // deepest depth): to the bottom of the object's relief, so that its polygons, which lie
    // above the relief, do not shadow it (shadow.rs).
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
