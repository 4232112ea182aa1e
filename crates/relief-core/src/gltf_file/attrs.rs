//! Vertex attributes as floats, whatever their component type: glTF 2.0's floats, the
//! normalized bytes and shorts it allows for texture coordinates, and the integer types
//! `KHR_mesh_quantization` allows for positions, normals, tangents and texture coordinates
//! (what `gltfpack` and other optimisers write), and `KHR_draco_mesh_compression` streams
//! (Blender's and most converters' compressed export), decoded by `draco-core`. The `gltf`
//! crate's own readers take positions, normals and tangents as floats only, and would read a
//! quantized one's bytes as floats.

use super::bad;
use crate::error::Result;
use gltf::accessor::{DataType, Item, Iter};
use gltf::mesh::Semantic;
use std::path::Path;

/// Accessor `a` read as `N` floats an element, sparse substitutions applied. Normalized
/// integers decode as glTF 2.0 §3.11 specifies: unsigned `c / (2ⁿ − 1)`, signed
/// `max(c / (2ⁿ⁻¹ − 1), −1)`; integers that are not normalized keep their values (the node's
/// transform or a `KHR_texture_transform` scales them, as the extension specifies). None for
/// a type no attribute may have (check_accessors refuses those first) or missing data.
pub(super) fn floats<'a, 's, const N: usize, F>(
    a: &gltf::Accessor<'a>,
    get: F,
) -> Option<Vec<[f32; N]>>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
    [f32; N]: Item,
    [i8; N]: Item,
    [u8; N]: Item,
    [i16; N]: Item,
    [u16; N]: Item,
{
    let norm = a.normalized();
    let scale = |max: f32| if norm { 1.0 / max } else { 1.0 };
    // −1 for a normalized signed type (its most negative value decodes below it), else none.
    let floor = if norm { -1.0 } else { f32::MIN };
    Some(match a.data_type() {
        DataType::F32 => Iter::<[f32; N]>::new(a.clone(), get)?.collect(),
        DataType::I8 => {
            let k = scale(127.0);
            Iter::<[i8; N]>::new(a.clone(), get)?
                .map(|v| v.map(|c| (c as f32 * k).max(floor)))
                .collect()
        }
        DataType::U8 => {
            let k = scale(255.0);
            Iter::<[u8; N]>::new(a.clone(), get)?
                .map(|v| v.map(|c| c as f32 * k))
                .collect()
        }
        DataType::I16 => {
            let k = scale(32767.0);
            Iter::<[i16; N]>::new(a.clone(), get)?
                .map(|v| v.map(|c| (c as f32 * k).max(floor)))
                .collect()
        }
        DataType::U16 => {
            let k = scale(65535.0);
            Iter::<[u16; N]>::new(a.clone(), get)?
                .map(|v| v.map(|c| c as f32 * k))
                .collect()
        }
        DataType::U32 => return None,
    })
}

/// A primitive's `KHR_draco_mesh_compression` stream, decoded: its points carry the
/// attributes the extension's `attributes` map names (glTF semantic → Draco unique id); the
/// primitive's other attributes are read from their accessors as usual.
pub(super) struct Draco {
    mesh: draco_core::Mesh,
    ids: Vec<(String, u32)>,
}

impl Draco {
    /// The decoded stream of `prim` (None without the extension), its decoded bytes bounded
    /// by the memory budget and the decoder's panics contained: a hostile stream is an error.
    pub(super) fn decode(
        path: &Path,
        mesh: usize,
        prim: &gltf::Primitive,
        doc: &gltf::Document,
        buffers: &[gltf::buffer::Data],
    ) -> Result<Option<Draco>> {
        let Some(ext) = prim.extension_value("KHR_draco_mesh_compression") else {
            return Ok(None);
        };
        let what = |reason: String| {
            bad(
                path,
                format!("mesh {mesh}: its KHR_draco_mesh_compression stream: {reason}"),
            )
        };
        let view = ext
            .get("bufferView")
            .and_then(|v| v.as_u64())
            .and_then(|i| doc.views().nth(i as usize))
            .ok_or_else(|| what("no bufferView, or one that does not exist".into()))?;
        let mut ids = Vec::new();
        for (name, id) in ext
            .get("attributes")
            .and_then(|a| a.as_object())
            .ok_or_else(|| what("no attributes map".into()))?
        {
            let id = id
                .as_u64()
                .and_then(|i| u32::try_from(i).ok())
                .ok_or_else(|| what(format!("attribute {name}: {id} is not a Draco id")))?;
            ids.push((name.clone(), id));
        }
        // The views are within their buffers (check_views).
        let data = &buffers[view.buffer().index()].0[view.offset()..view.offset() + view.length()];
        let limits = draco_core::DecodeLimits::default()
            .with_max_decoded_bytes(crate::image_io::memory_budget());
        let decoded = crate::guard::contain(|| {
            let mut buffer = draco_core::DecoderBuffer::new(data).with_limits(limits);
            let mut out = draco_core::Mesh::new();
            draco_core::MeshDecoder::new()
                .decode(&mut buffer, &mut out)
                .map(|_| out)
        })
        .map_err(|panic| what(format!("the decoder failed ({panic})")))?
        .map_err(|e| what(format!("does not decode ({e:?})")))?;
        for (name, id) in &ids {
            if decoded.attribute_by_unique_id(*id).is_none() {
                return Err(what(format!(
                    "attribute {name}: no Draco attribute {id} in it"
                )));
            }
        }
        Ok(Some(Draco { mesh: decoded, ids }))
    }

    /// The decoded points' count (every attribute has one value per point).
    pub(super) fn points(&self) -> usize {
        self.mesh.num_points()
    }

    /// The triangles, as indices of the points.
    pub(super) fn indices(&self) -> Vec<u32> {
        self.mesh
            .faces()
            .iter()
            .flat_map(|f| f.map(|p| p.0))
            .collect()
    }

    /// `semantic`'s values if the stream holds it, decoded to the type its accessor `a`
    /// declares (the extension's rule) and read as floats: normalized integers scaled as
    /// [`floats`] does.
    fn floats<const N: usize>(&self, a: &gltf::Accessor, semantic: &str) -> Option<Vec<[f32; N]>> {
        let (_, id) = self.ids.iter().find(|(name, _)| name == semantic)?;
        let att = self.mesh.attribute_by_unique_id(*id)?;
        let k = match (a.normalized(), a.data_type()) {
            (true, DataType::I8) => 1.0 / 127.0,
            (true, DataType::U8) => 1.0 / 255.0,
            (true, DataType::I16) => 1.0 / 32767.0,
            (true, DataType::U16) => 1.0 / 65535.0,
            _ => 1.0,
        };
        let values = att.read_f32s(self.points(), N);
        Some(
            values
                .chunks_exact(N)
                .map(|c| {
                    std::array::from_fn(|i| if k == 1.0 { c[i] } else { (c[i] * k).max(-1.0) })
                })
                .collect(),
        )
    }
}

/// `prim`'s attribute `semantic` as `N` floats a vertex: from its Draco stream where that
/// holds it, else from its accessor ([`floats`]).
pub(super) fn read<'a, 's, const N: usize, F>(
    prim: &gltf::Primitive<'a>,
    draco: Option<&Draco>,
    semantic: &Semantic,
    get: F,
) -> Option<Vec<[f32; N]>>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
    [f32; N]: Item,
    [i8; N]: Item,
    [u8; N]: Item,
    [i16; N]: Item,
    [u16; N]: Item,
{
    let a = prim.get(semantic)?;
    if let Some(v) = draco.and_then(|d| d.floats::<N>(&a, &semantic.to_string())) {
        return Some(v);
    }
    floats::<N, F>(&a, get)
}

/// COLOR_0 as linear RGBA (float, unorm8 or unorm16; RGB with alpha 1, or RGBA).
pub(super) fn colors<'a, 's, F>(
    prim: &gltf::Primitive<'a>,
    draco: Option<&Draco>,
    get: F,
) -> Option<Vec<[f32; 4]>>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    let s = Semantic::Colors(0);
    match prim.get(&s)?.dimensions() {
        gltf::accessor::Dimensions::Vec3 => read::<3, F>(prim, draco, &s, get)
            .map(|c| c.into_iter().map(|[r, g, b]| [r, g, b, 1.0]).collect()),
        _ => read::<4, F>(prim, draco, &s, get),
    }
}
