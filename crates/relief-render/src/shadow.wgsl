// Object shadows (shadow.rs): the shadow-casting objects drawn, depth only, from each light's
// shadow view. mesh.wgsl reads the result (`object_shadow`).

// The object's model space to one shadow view's clip space; one 256-byte slot per object and
// view, chosen by dynamic offset.
@group(0) @binding(0) var<uniform> clip_from_model: mat4x4<f32>;

@vertex
fn vs_shadow(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return clip_from_model * vec4<f32>(position, 1.0);
}
