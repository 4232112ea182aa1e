//! `EXT_mesh_gpu_instancing`: a node drawn once per instance, each under its own
//! translation, rotation and scale (accessors of one element per instance, the node's own
//! transform applied after them). relief copies the mesh per instance (the CPU-side flattening
//! the extension's fallback describes), its bytes bounded by the memory budget first.

use super::{attrs, bad};
use crate::error::Result;
use glam::{Mat4, Quat, Vec3};
use std::path::Path;

const EXT: &str = "EXT_mesh_gpu_instancing";

/// The instances' transforms (T · R · S) of `node`, or None without the extension. An
/// attribute that is missing takes its identity; counts that differ, an accessor that does
/// not exist or data that does not read are errors naming the node.
pub(super) fn transforms(
    path: &Path,
    doc: &gltf::Document,
    node: &gltf::Node,
    buffers: &[gltf::buffer::Data],
) -> Result<Option<Vec<Mat4>>> {
    let Some(attributes) = node
        .extension_value(EXT)
        .and_then(|e| e.get("attributes"))
        .and_then(|a| a.as_object())
    else {
        return Ok(None);
    };
    let what = |reason: String| bad(path, format!("node {} ({EXT}): {reason}", node.index()));
    let accessor = |name: &str| -> Result<Option<gltf::Accessor>> {
        match attributes.get(name) {
            None => Ok(None),
            Some(i) => i
                .as_u64()
                .and_then(|i| doc.accessors().nth(i as usize))
                .map(Some)
                .ok_or_else(|| what(format!("{name} names accessor {i}, which does not exist"))),
        }
    };
    let translation = read::<3>(path, node, "TRANSLATION", accessor("TRANSLATION")?, buffers)?;
    let rotation = read::<4>(path, node, "ROTATION", accessor("ROTATION")?, buffers)?;
    let scale = read::<3>(path, node, "SCALE", accessor("SCALE")?, buffers)?;
    let lengths = [
        ("TRANSLATION", translation.as_ref().map(Vec::len)),
        ("ROTATION", rotation.as_ref().map(Vec::len)),
        ("SCALE", scale.as_ref().map(Vec::len)),
    ];
    let mut count = None;
    for (name, n) in lengths {
        match (count, n) {
            (Some((c, first)), Some(n)) if c != n => {
                return Err(what(format!(
                    "{name} has {n} instances where {first} has {c}"
                )))
            }
            (None, Some(n)) => count = Some((n, name)),
            _ => {}
        }
    }
    let count = count.map(|(n, _)| n);
    let n = count.unwrap_or(0);
    Ok(Some(
        (0..n)
            .map(|i| {
                let t = translation
                    .as_ref()
                    .map_or(Vec3::ZERO, |v| Vec3::from(v[i]));
                let r = rotation.as_ref().map_or(Quat::IDENTITY, |v| {
                    let q = Quat::from_array(v[i]);
                    if q.is_finite() && q.length_squared() > 1e-12 {
                        q.normalize()
                    } else {
                        Quat::IDENTITY
                    }
                });
                let s = scale.as_ref().map_or(Vec3::ONE, |v| Vec3::from(v[i]));
                Mat4::from_scale_rotation_translation(s, r, t)
            })
            .collect(),
    ))
}

/// Refuses `instances` copies of `mesh` that would exceed the memory budget (`--max-memory`):
/// a file of a few bytes could otherwise ask for a million copies of a large mesh.
pub(super) fn check_budget(
    path: &Path,
    node: &gltf::Node,
    mesh: &gltf::Mesh,
    instances: usize,
) -> Result<()> {
    let vertices: u64 = mesh
        .primitives()
        .filter_map(|p| p.get(&gltf::mesh::Semantic::Positions))
        .map(|a| a.count() as u64)
        .sum();
    let need = copies_bytes(vertices, instances);
    let budget = crate::image_io::memory_budget();
    if need > budget {
        return Err(bad(
            path,
            format!(
                "node {} ({EXT}): {instances} copies of mesh {}'s {vertices} vertices would take \
                 {:.1} GiB, over the memory budget of {:.1} GiB (--max-memory)",
                node.index(),
                mesh.index(),
                need as f64 / (1u64 << 30) as f64,
                budget as f64 / (1u64 << 30) as f64
            ),
        ));
    }
    Ok(())
}

/// The bytes `instances` copies of `vertices` vertices take (relief's Mesh: about 80 bytes a
/// vertex with its tangent frame, colours and second UV set).
pub(super) fn copies_bytes(vertices: u64, instances: usize) -> u64 {
    vertices.saturating_mul(instances as u64).saturating_mul(80)
}

/// One instance attribute of `node` (`name`, its accessor `a`) as `N` floats an instance, its
/// bounds checked first; None where the attribute is absent.
fn read<const N: usize>(
    path: &Path,
    node: &gltf::Node,
    name: &str,
    a: Option<gltf::Accessor>,
    buffers: &[gltf::buffer::Data],
) -> Result<Option<Vec<[f32; N]>>>
where
    [f32; N]: gltf::accessor::Item,
    [i8; N]: gltf::accessor::Item,
    [u8; N]: gltf::accessor::Item,
    [i16; N]: gltf::accessor::Item,
    [u16; N]: gltf::accessor::Item,
{
    let Some(a) = a else { return Ok(None) };
    super::checks::check_accessor_bounds(path, &format!("instance {name}"), &a)?;
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d.0[..]);
    attrs::floats::<N, _>(&a, get).map(Some).ok_or_else(|| {
        bad(
            path,
            format!(
                "node {} ({EXT}): its {name} accessor does not read",
                node.index()
            ),
        )
    })
}
