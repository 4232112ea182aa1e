//! `EXT_meshopt_compression` (what `gltfpack -c` writes): buffer views whose bytes are
//! meshoptimizer streams, decoded by `meshopt-rs` (a pure-Rust port of meshoptimizer's
//! decoders) into the view's place in its buffer, so that everything after reads them as
//! plain views. A view's *fallback* buffer (`"fallback": true`, no data) is allocated here.
//! The extension's rules are checked before a byte is decoded: the mode's stride, the filter's,
//! the stream within its buffer and the decoded bytes within the view's.

use super::bad;
use crate::error::Result;
use std::path::Path;

const EXT: &str = "EXT_meshopt_compression";
/// The extension's ratified name (the same fields; its version-1 vertex streams, which
/// meshopt-rs does not decode, are refused as streams that do not decode).
const KHR: &str = "KHR_meshopt_compression";

/// The extension's object on `value`'s owner, under either name.
fn ext_of<'a>(
    get: impl Fn(&str) -> Option<&'a gltf::json::Value>,
) -> Option<(&'static str, &'a gltf::json::Value)> {
    get(EXT)
        .map(|v| (EXT, v))
        .or_else(|| get(KHR).map(|v| (KHR, v)))
}

/// Whether `buffer` is a fallback buffer: it has no data of its own, only decoded views.
pub(super) fn is_fallback(buffer: &gltf::Buffer) -> bool {
    ext_of(|name| buffer.extension_value(name))
        .and_then(|(_, e)| e.get("fallback"))
        .and_then(|f| f.as_bool())
        .unwrap_or(false)
}

/// Decodes every compressed view of `doc` into `buffers` (every view already within its
/// buffer: check_views). A stream that does not decode is an error naming its view.
pub(super) fn decode_views(
    path: &Path,
    doc: &gltf::Document,
    buffers: &mut [gltf::buffer::Data],
) -> Result<()> {
    for view in doc.views() {
        let Some((name, ext)) = ext_of(|n| view.extension_value(n)) else {
            continue;
        };
        let what = |reason: String| {
            bad(
                path,
                format!("buffer view {} ({name}): {reason}", view.index()),
            )
        };
        let int = |key: &str, default: Option<u64>| {
            ext.get(key)
                .map(|v| v.as_u64())
                .unwrap_or(default)
                .ok_or_else(|| what(format!("no {key}, or one that is not a count")))
        };
        let source = int("buffer", None)? as usize;
        let offset = int("byteOffset", Some(0))? as usize;
        let length = int("byteLength", None)? as usize;
        let stride = int("byteStride", None)? as usize;
        let count = int("count", None)? as usize;
        let mode = ext.get("mode").and_then(|m| m.as_str()).unwrap_or("");
        let filter = ext.get("filter").and_then(|m| m.as_str()).unwrap_or("NONE");
        let stream = buffers
            .get(source)
            .and_then(|b| b.0.get(offset..offset.checked_add(length)?))
            .ok_or_else(|| {
                what(format!(
                    "its stream, bytes {offset}..+{length} of buffer {source}, is outside it"
                ))
            })?
            .to_vec();
        let size = count
            .checked_mul(stride)
            .filter(|&s| s <= view.length())
            .ok_or_else(|| {
                what(format!(
                    "{count} elements of {stride} bytes overrun the view's {} bytes",
                    view.length()
                ))
            })?;
        let ok_stride = match mode {
            "ATTRIBUTES" => stride.is_multiple_of(4) && (4..=256).contains(&stride),
            "TRIANGLES" => (stride == 2 || stride == 4) && count.is_multiple_of(3),
            "INDICES" => stride == 2 || stride == 4,
            _ => {
                return Err(what(format!(
                    "mode {mode:?}, not ATTRIBUTES, TRIANGLES or INDICES"
                )))
            }
        };
        let ok_filter = match filter {
            "NONE" => true,
            "OCTAHEDRAL" => mode == "ATTRIBUTES" && (stride == 4 || stride == 8),
            "QUATERNION" => mode == "ATTRIBUTES" && stride == 8,
            "EXPONENTIAL" => mode == "ATTRIBUTES",
            _ => false,
        };
        if !ok_stride || !ok_filter {
            return Err(what(format!(
                "byteStride {stride} and count {count} under mode {mode} and filter {filter}, \
                 which the extension does not allow"
            )));
        }
        let mut out = vec![0u8; size];
        crate::guard::contain(|| decode(&mut out, &stream, mode, stride, filter))
            .map_err(|panic| what(format!("the decoder failed ({panic})")))?
            .map_err(|e| what(format!("does not decode ({e})")))?;
        let dst = view.offset();
        buffers[view.buffer().index()].0[dst..dst + size].copy_from_slice(&out);
    }
    Ok(())
}

/// One stream into `out` (`stride`-byte elements), then its filter (checked against the
/// stride already).
fn decode(
    out: &mut [u8],
    stream: &[u8],
    mode: &str,
    stride: usize,
    filter: &str,
) -> std::result::Result<(), String> {
    use meshopt_rs::index::buffer::decode_index_buffer;
    use meshopt_rs::index::sequence::decode_index_sequence;
    let n = out.len() / stride;
    match (mode, stride) {
        ("ATTRIBUTES", _) => vertices(out, stream, stride).map_err(|e| format!("{e:?}"))?,
        (m, _) => {
            // Decoded as 32-bit indices (the decoders' type); 16-bit ones are narrowed, and an
            // index out of range is refused later, as any view's would be.
            let mut v = vec![0u32; n];
            if m == "TRIANGLES" {
                decode_index_buffer(&mut v, stream)
            } else {
                decode_index_sequence(&mut v, stream)
            }
            .map_err(|e| format!("{e:?}"))?;
            for (o, i) in out.chunks_exact_mut(stride).zip(v) {
                o.copy_from_slice(&i.to_le_bytes()[..stride]);
            }
        }
    }
    use meshopt_rs::vertex::filter as f;
    match (filter, stride) {
        ("OCTAHEDRAL", 4) => f::decode_filter_oct_8(bytemuck::cast_slice_mut(out)),
        ("OCTAHEDRAL", _) => {
            let mut v: Vec<[u16; 4]> = bytemuck::pod_collect_to_vec(out);
            f::decode_filter_oct_16(&mut v);
            out.copy_from_slice(bytemuck::cast_slice(&v));
        }
        ("QUATERNION", _) => {
            let mut v: Vec<[u16; 4]> = bytemuck::pod_collect_to_vec(out);
            f::decode_filter_quat(&mut v);
            out.copy_from_slice(bytemuck::cast_slice(&v));
        }
        ("EXPONENTIAL", _) => {
            let mut v: Vec<u32> = bytemuck::pod_collect_to_vec(out);
            f::decode_filter_exp(&mut v);
            out.copy_from_slice(bytemuck::cast_slice(&v));
        }
        _ => {}
    }
    Ok(())
}

/// The vertex codec at a stride known only at run time: meshopt-rs takes the vertex size from
/// its element type, so each allowed stride (4 to 256, multiples of 4) has its own.
fn vertices(
    out: &mut [u8],
    stream: &[u8],
    stride: usize,
) -> std::result::Result<(), meshopt_rs::vertex::DecodeError> {
    fn at<const N: usize>(
        out: &mut [u8],
        stream: &[u8],
    ) -> std::result::Result<(), meshopt_rs::vertex::DecodeError> {
        let (v, _) = out.as_chunks_mut::<N>();
        meshopt_rs::vertex::buffer::decode_vertex_buffer(v, stream)
    }
    macro_rules! strides {
        ($($n:literal)*) => {
            match stride {
                $($n => at::<$n>(out, stream),)*
                _ => unreachable!("strides are checked before"),
            }
        };
    }
    strides!(4 8 12 16 20 24 28 32 36 40 44 48 52 56 60 64 68 72 76 80 84 88 92 96 100 104 108
        112 116 120 124 128 132 136 140 144 148 152 156 160 164 168 172 176 180 184 188 192 196
        200 204 208 212 216 220 224 228 232 236 240 244 248 252 256)
}
