//! The checks a glTF passes before relief reads it: its node graph (trees, bounded depth), the
//! types and the bounds of the accessors read, its buffer views, and where its URIs lead. The
//! `gltf` crate, read without its validation, trusts them all.

use super::bad;
use crate::error::Result;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// The accessor types glTF 2.0 §3.7.2.1 allows for the attributes relief reads (and the
/// indices, §3.7.2.2), widened by KHR_mesh_quantization's where the file uses it
/// (`quantized`): the reader trusts them, and reads a mistyped one wrongly.
pub(super) fn check_accessors(
    path: &Path,
    mesh: usize,
    prim: &gltf::Primitive,
    quantized: bool,
) -> Result<()> {
    use gltf::accessor::{DataType as T, Dimensions as D};
    use gltf::mesh::Semantic as S;
    let check = |what: String, a: &gltf::Accessor, ok: bool, want: &str| {
        if ok {
            Ok(())
        } else {
            Err(bad(
                path,
                format!(
                    "mesh {mesh}: the {what} accessor {} is {:?} of {:?}{}, where glTF 2.0 allows {want}",
                    a.index(),
                    a.dimensions(),
                    a.data_type(),
                    if a.normalized() { " (normalized)" } else { "" }
                ),
            ))
        }
    };
    for (semantic, a) in prim.attributes() {
        check_accessor_bounds(path, &format!("mesh {mesh}: {}", semantic.to_string()), &a)?;
        let (t, normalized) = (a.data_type(), a.normalized());
        let floats = t == T::F32;
        // KHR_mesh_quantization's integers: any byte or short, normalized or not.
        let integers = quantized && matches!(t, T::I8 | T::U8 | T::I16 | T::U16);
        // ... and for directions, signed normalized ones.
        let directions = quantized && normalized && matches!(t, T::I8 | T::I16);
        let with = if quantized {
            " (or the integer types KHR_mesh_quantization lists)"
        } else {
            " (integer types only under KHR_mesh_quantization, which the file's extensionsUsed \
             does not list)"
        };
        match semantic {
            S::Positions => check(
                "POSITION".into(),
                &a,
                a.dimensions() == D::Vec3 && (floats || integers),
                &format!("VEC3 of floats{with}"),
            )?,
            S::Normals => check(
                "NORMAL".into(),
                &a,
                a.dimensions() == D::Vec3 && (floats || directions),
                &format!("VEC3 of floats{with}"),
            )?,
            S::Tangents => check(
                "TANGENT".into(),
                &a,
                a.dimensions() == D::Vec4 && (floats || directions),
                &format!("VEC4 of floats{with}"),
            )?,
            S::TexCoords(n) => check(
                format!("TEXCOORD_{n}"),
                &a,
                a.dimensions() == D::Vec2
                    && (floats || integers || (normalized && matches!(t, T::U8 | T::U16))),
                &format!("VEC2 of floats or normalized unsigned bytes or shorts{with}"),
            )?,
            _ => {}
        }
    }
    if let Some(a) = prim.indices() {
        check_accessor_bounds(path, &format!("mesh {mesh}: indices"), &a)?;
        let ok = a.dimensions() == D::Scalar && matches!(a.data_type(), T::U8 | T::U16 | T::U32);
        check("indices".into(), &a, ok, "SCALAR of unsigned integers")?;
    }
    Ok(())
}

/// Every buffer view within its buffer, and its stride as glTF 2.0 §3.6.2.3 allows (4 to 252
/// bytes, a multiple of 4): the reader slices views unchecked. `lengths`: each buffer's bytes.
pub(super) fn check_views(path: &Path, doc: &gltf::Document, lengths: &[usize]) -> Result<()> {
    for view in doc.views() {
        let b = view.buffer().index();
        let len = lengths.get(b).copied().unwrap_or(0);
        let end = view.offset().checked_add(view.length());
        if end.is_none_or(|end| end > len) {
            return Err(bad(
                path,
                format!(
                    "buffer view {}: bytes {}..{} lie outside buffer {b} of {len} bytes",
                    view.index(),
                    view.offset(),
                    end.map_or("overflow".into(), |e| e.to_string())
                ),
            ));
        }
        if let Some(stride) = view.stride() {
            if !(4..=252).contains(&stride) || stride % 4 != 0 {
                return Err(bad(
                    path,
                    format!(
                        "buffer view {}: byteStride {stride}, where glTF 2.0 allows a multiple \
                         of 4 in 4..=252",
                        view.index()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// An accessor's elements within its buffer view (glTF 2.0 §3.6.2.4): the last element, at
/// `byteOffset + (count − 1) × stride`, ends inside the view, and a view's stride is no
/// shorter than an element; the same for a sparse accessor's indices and values. Views are
/// already within their buffers ([`check_views`]).
pub(super) fn check_accessor_bounds(path: &Path, what: &str, a: &gltf::Accessor) -> Result<()> {
    let fits =
        |offset: usize, count: usize, size: usize, stride: usize, view: &gltf::buffer::View| {
            count == 0
                || (count - 1)
                    .checked_mul(stride)
                    .and_then(|x| x.checked_add(offset))
                    .and_then(|x| x.checked_add(size))
                    .is_some_and(|end| end <= view.length())
        };
    let (count, size) = (a.count(), a.size());
    if let Some(view) = a.view() {
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return Err(bad(
                path,
                format!(
                    "the {what} accessor {}: elements of {size} bytes in buffer view {} of \
                     stride {stride}",
                    a.index(),
                    view.index()
                ),
            ));
        }
        if !fits(a.offset(), count, size, stride, &view) {
            return Err(bad(
                path,
                format!(
                    "the {what} accessor {}: {count} elements of {size} bytes, {stride} apart \
                     from byte {}, overrun buffer view {} of {} bytes",
                    a.index(),
                    a.offset(),
                    view.index(),
                    view.length()
                ),
            ));
        }
    }
    if let Some(sparse) = a.sparse() {
        let n = sparse.count();
        let (indices, values) = (sparse.indices(), sparse.values());
        let index_size = match indices.index_type() {
            gltf::accessor::sparse::IndexType::U8 => 1,
            gltf::accessor::sparse::IndexType::U16 => 2,
            gltf::accessor::sparse::IndexType::U32 => 4,
        };
        let ok = n <= count
            && fits(indices.offset(), n, index_size, index_size, &indices.view())
            && fits(values.offset(), n, size, size, &values.view());
        if !ok {
            return Err(bad(
                path,
                format!(
                    "the {what} accessor {}: its {n} sparse indices or values overrun their \
                     buffer views (or outnumber its {count} elements)",
                    a.index()
                ),
            ));
        }
    }
    Ok(())
}

/// Whether a glTF's URIs may name files outside its own folder (`--allow-outside`).
static ALLOW_OUTSIDE: AtomicBool = AtomicBool::new(false);

/// Lets a glTF's buffers and images be read from anywhere its URIs point (`--allow-outside`);
/// by default only files in the glTF's folder or below it are read.
pub fn set_allow_outside(allow: bool) {
    ALLOW_OUTSIDE.store(allow, Ordering::Relaxed);
}

/// `%XX` escapes decoded (RFC 3986 §2.1), as glTF URIs are written.
pub(super) fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        match (
            b[i],
            b.get(i + 1).copied().and_then(hex),
            b.get(i + 2).copied().and_then(hex),
        ) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
            }
            (c, _, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Refuses a URI (of `what`) that names a file outside the glTF's folder `base`, unless
/// [`set_allow_outside`]: a file from elsewhere could make relief read any file the user can
/// (`../../.ssh/id_rsa` as a "buffer"). Data URIs and files that do not exist pass (the loader
/// names the latter).
pub(super) fn check_uri(path: &Path, base: &Path, what: &str, uri: &str) -> Result<()> {
    if uri.starts_with("data:") || ALLOW_OUTSIDE.load(Ordering::Relaxed) {
        return Ok(());
    }
    let decoded = percent_decode(uri);
    if let Some(scheme) = decoded.split_once("://").map(|(s, _)| s) {
        if !scheme.contains('/') {
            return Err(bad(
                path,
                format!("{what}: a {scheme}:// URI; relief reads files beside the glTF only"),
            ));
        }
    }
    let (Ok(dir), Ok(file)) = (base.canonicalize(), base.join(&decoded).canonicalize()) else {
        return Ok(());
    };
    if !file.starts_with(&dir) {
        return Err(bad(
            path,
            format!(
                "{what} lies outside the glTF's folder ({}); give --allow-outside to read it",
                file.display()
            ),
        ));
    }
    Ok(())
}

/// The deepest node hierarchy a file may have: real scenes nest a few tens deep (a skeleton's
/// joints), and a bound keeps a hostile file from making the walk's stack as long as the file.
pub const MAX_NODE_DEPTH: usize = 1024;

/// Checks that the scene's nodes form disjoint strict trees, as glTF 2.0 §3.5.2 requires (no
/// node the child of two, none its own ancestor, no root a child), no deeper than
/// [`MAX_NODE_DEPTH`]: the walk over them (below) would otherwise loop forever on a cycle.
pub(super) fn check_node_trees(
    path: &Path,
    doc: &gltf::Document,
    scene: &gltf::Scene,
) -> Result<()> {
    let count = doc.nodes().len();
    let mut parent: Vec<Option<usize>> = vec![None; count];
    for node in doc.nodes() {
        for child in node.children() {
            let c = child.index();
            if c == node.index() {
                return Err(bad(path, format!("node {c} is its own child")));
            }
            if let Some(p) = parent[c] {
                return Err(bad(
                    path,
                    format!(
                        "node {c} is a child of both node {p} and node {} (glTF nodes form trees)",
                        node.index()
                    ),
                ));
            }
            parent[c] = Some(node.index());
        }
    }
    for root in scene.nodes() {
        if let Some(p) = parent[root.index()] {
            return Err(bad(
                path,
                format!(
                    "node {} is a root of scene {} and a child of node {p}",
                    root.index(),
                    scene.index()
                ),
            ));
        }
    }
    // With one parent each, a node's ancestors are a chain: follow it up, remembering how deep
    // each node already found lies, so every node is climbed past once.
    let mut depth: Vec<Option<usize>> = vec![None; count];
    for start in 0..count {
        let mut chain = Vec::new();
        let mut at = start;
        let base = loop {
            if let Some(d) = depth[at] {
                break d;
            }
            if chain.contains(&at) || chain.len() > MAX_NODE_DEPTH {
                break usize::MAX;
            }
            chain.push(at);
            match parent[at] {
                Some(p) => at = p,
                None => break 0,
            }
        };
        if base == usize::MAX {
            return Err(bad(
                path,
                if chain.len() > MAX_NODE_DEPTH {
                    format!("node {start} is nested more than {MAX_NODE_DEPTH} deep")
                } else {
                    format!("nodes {} form a cycle of children", {
                        let i = chain.iter().position(|&n| n == at).unwrap_or(0);
                        let cycle: Vec<String> = chain[i..].iter().map(|n| n.to_string()).collect();
                        cycle.join(" -> ")
                    })
                },
            ));
        }
        for (k, &n) in chain.iter().rev().enumerate() {
            let d = base + k + 1;
            if d > MAX_NODE_DEPTH {
                return Err(bad(
                    path,
                    format!("node {n} is nested more than {MAX_NODE_DEPTH} deep"),
                ));
            }
            depth[n] = Some(d);
        }
    }
    Ok(())
}
