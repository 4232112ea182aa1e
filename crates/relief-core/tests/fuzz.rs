//! Mutation fuzzing of every loader: real files of each format, written here, then mutated
//! (bit flips, interesting bytes, truncation, duplicated and deleted runs, and for the text
//! formats edited numbers and repeated lines) and loaded. Every load must end in `Ok` or an
//! error, within a time bound: never a panic, a hang or an allocation past the memory budget.
//!
//! `RELIEF_FUZZ_CASES=N` sets the mutations per seed file (default 40: a few seconds; the
//! documented long run is in docs/reliability.md), `RELIEF_FUZZ_SEED=S` the generator's seed.
//! A failing case is written to the temp folder and named in the message, to become a test.

use relief_core::image_io::{load_height_image, load_image, set_memory_budget};
use relief_core::material::{Material, MaterialFiles};
use relief_core::{gltf_file, obj, HeightMap, NormalMap, NormalY};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

/// xorshift64*: small, seedable, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One mutation of `seed` (text formats also get token edits).
fn mutate(seed: &[u8], text: bool, rng: &mut Rng) -> Vec<u8> {
    let mut v = seed.to_vec();
    let kinds = if text { 7 } else { 5 };
    for _ in 0..1 + rng.below(3) {
        if v.is_empty() {
            v.push(0);
        }
        match rng.below(kinds) {
            0 => {
                let i = rng.below(v.len());
                v[i] ^= 1 << rng.below(8);
            }
            1 => {
                let i = rng.below(v.len());
                v[i] = [0x00, 0xff, 0x7f, 0x80, 0x01, 0xfe][rng.below(6)];
            }
            2 => v.truncate(rng.below(v.len())),
            3 => {
                let (a, len) = (rng.below(v.len()), 1 + rng.below(64));
                let run: Vec<u8> = v[a..(a + len).min(v.len())].to_vec();
                let at = rng.below(v.len());
                for _ in 0..1 + rng.below(4) {
                    v.splice(at..at, run.iter().copied());
                }
            }
            4 => {
                let a = rng.below(v.len());
                let b = (a + 1 + rng.below(32)).min(v.len());
                v.drain(a..b);
            }
            5 => {
                // A number replaced by one a loader must bound or refuse.
                let digits: Vec<usize> = (0..v.len()).filter(|&i| v[i].is_ascii_digit()).collect();
                if let Some(&i) = digits.get(rng.below(digits.len())) {
                    let end = (i..v.len())
                        .find(|&j| !v[j].is_ascii_digit())
                        .unwrap_or(v.len());
                    let with: &[u8] = [
                        &b"0"[..],
                        b"-1",
                        b"4294967295",
                        b"1000000000",
                        b"18446744073709551616",
                        b"1e38",
                        b"NaN",
                        b"3",
                    ][rng.below(8)];
                    v.splice(i..end, with.iter().copied());
                }
            }
            _ => {
                // A line repeated.
                let starts: Vec<usize> = std::iter::once(0)
                    .chain((0..v.len()).filter(|&i| v[i] == b'\n').map(|i| i + 1))
                    .filter(|&i| i < v.len())
                    .collect();
                if let Some(&a) = starts.get(rng.below(starts.len())) {
                    let b = (a..v.len())
                        .find(|&j| v[j] == b'\n')
                        .map_or(v.len(), |j| j + 1);
                    let line = v[a..b].to_vec();
                    for _ in 0..1 + rng.below(8) {
                        v.splice(b..b, line.iter().copied());
                    }
                }
            }
        }
    }
    v
}

/// Runs `load` on its own thread and waits at most `limit`: a panic or an overrun is the
/// failure it returns.
fn bounded(limit: Duration, load: impl FnOnce() + Send + 'static) -> Result<(), &'static str> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let ok = std::panic::catch_unwind(std::panic::AssertUnwindSafe(load)).is_ok();
        let _ = tx.send(ok);
    });
    match rx.recv_timeout(limit) {
        Ok(true) => Ok(()),
        Ok(false) => Err("panicked"),
        Err(_) => Err("did not finish in time"),
    }
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 32×32 test pattern, as RGB bytes.
fn pattern() -> image::RgbImage {
    image::RgbImage::from_fn(32, 32, |x, y| {
        image::Rgb([(x * 8) as u8, (y * 8) as u8, ((x ^ y) * 8) as u8])
    })
}

/// A quad glTF whose material has a normal texture in a data URI (both the buffer and the
/// image embedded), so that mutations reach the JSON, the accessors and the image decoder.
fn quad_gltf() -> Vec<u8> {
    let mut bytes = Vec::new();
    for p in [[-1f32, -1., 0.], [1., -1., 0.], [1., 1., 0.], [-1., 1., 0.]] {
        p.iter()
            .for_each(|c| bytes.extend_from_slice(&c.to_le_bytes()));
    }
    for _ in 0..4 {
        [0f32, 0., 1.]
            .iter()
            .for_each(|c| bytes.extend_from_slice(&c.to_le_bytes()));
    }
    for uv in [[0f32, 1.], [1., 1.], [1., 0.], [0., 0.]] {
        uv.iter()
            .for_each(|c| bytes.extend_from_slice(&c.to_le_bytes()));
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    let mut png = Vec::new();
    image::DynamicImage::ImageRgb8(pattern())
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
"nodes": [{{"mesh": 0, "children": [1]}}, {{"translation": [0, 1, 0]}}],
"meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3, "material": 0}}]}}],
"materials": [{{"normalTexture": {{"index": 0}}}}],
"textures": [{{"source": 0}}],
"images": [{{"uri": "data:image/png;base64,{}"}}],
"buffers": [{{"byteLength": {}, "uri": "data:application/octet-stream;base64,{}"}}],
"bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
                {{"buffer": 0, "byteOffset": 96, "byteLength": 32}}, {{"buffer": 0, "byteOffset": 128, "byteLength": 12}}],
"accessors": [
  {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
  {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}},
  {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
  {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
        base64(&png),
        bytes.len(),
        base64(&bytes)
    )
    .into_bytes()
}

fn base64(data: &[u8]) -> String {
    const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let v = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            s.push(if k <= c.len() {
                T[(v >> (18 - 6 * k) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    s
}

/// A binary glTF (GLB) of the same quad: the JSON chunk and its buffer in the BIN chunk.
fn quad_glb() -> Vec<u8> {
    let text = String::from_utf8(quad_gltf()).unwrap();
    let b64 = text
        .split("octet-stream;base64,")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let mut bin = Vec::new();
    let (mut acc, mut bits) = (0u32, 0);
    for c in b64.bytes().filter(|c| *c != b'=') {
        let t = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        acc = acc << 6 | t.iter().position(|x| *x == c).unwrap() as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            bin.push((acc >> bits) as u8);
        }
    }
    let json = text.replace(
        &format!(r#", "uri": "data:application/octet-stream;base64,{b64}""#),
        "",
    );
    glb(json, bin)
}

/// A GLB of `json` and its BIN chunk `bin` (both padded to 4 bytes).
fn glb(json: String, mut bin: Vec<u8>) -> Vec<u8> {
    let mut json = json.into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut glb = b"glTF".to_vec();
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&((12 + 8 + json.len() + 8 + bin.len()) as u32).to_le_bytes());
    glb.extend_from_slice(&(json.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin);
    glb
}

/// A GLB of an 8×8 grid whose primitive is a KHR_draco_mesh_compression stream (positions,
/// normals, UVs quantized to 14, 10 and 12 bits, EdgeBreaker): mutations reach the decoder.
fn draco_glb() -> Vec<u8> {
    use draco_core::{
        DataType, EncoderBuffer, EncoderOptions, FaceIndex, GeometryAttributeType, MeshEncoder,
        PointAttribute, PointIndex,
    };
    let grid = relief_core::Mesh::grid(8, 8, 1.0);
    let n = grid.positions.len();
    let mut d = draco_core::Mesh::new();
    d.set_num_points(n);
    let mut add = |kind, values: Vec<f32>, dims: u8| {
        let mut a = PointAttribute::new();
        a.init(kind, dims, DataType::Float32, false, n);
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        a.buffer_mut().write(0, &bytes);
        d.add_attribute(a)
    };
    let pos = add(
        GeometryAttributeType::Position,
        grid.positions.iter().flat_map(|p| p.to_array()).collect(),
        3,
    );
    let nrm = add(
        GeometryAttributeType::Normal,
        grid.normals.iter().flat_map(|p| p.to_array()).collect(),
        3,
    );
    let uv = add(
        GeometryAttributeType::TexCoord,
        grid.uvs.iter().flat_map(|p| p.to_array()).collect(),
        2,
    );
    d.set_num_faces(grid.indices.len() / 3);
    for (i, t) in grid.indices.chunks_exact(3).enumerate() {
        d.set_face(FaceIndex(i as u32), [t[0], t[1], t[2]].map(PointIndex));
    }
    let mut options = EncoderOptions::new();
    for (a, bits) in [(pos, 14), (nrm, 10), (uv, 12)] {
        options.set_attribute_quantization(a, bits);
    }
    let ids = [pos, nrm, uv].map(|a| d.attribute(a).unique_id());
    let mut encoder = MeshEncoder::new();
    encoder.set_mesh(d);
    let mut out = EncoderBuffer::new();
    encoder.encode(&options, &mut out).unwrap();
    let bin = out.data().to_vec();
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": ["KHR_draco_mesh_compression"],
"extensionsRequired": ["KHR_draco_mesh_compression"], "scene": 0, "scenes": [{{"nodes": [0]}}],
"nodes": [{{"mesh": 0}}],
"meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3,
  "extensions": {{"KHR_draco_mesh_compression": {{"bufferView": 0, "attributes": {{"POSITION": {}, "NORMAL": {}, "TEXCOORD_0": {}}}}}}}}}]}}],
"buffers": [{{"byteLength": {len}}}], "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": {len}}}],
"accessors": [{{"componentType": 5126, "count": {n}, "type": "VEC3", "min": [-1, 0, -1], "max": [1, 0, 1]}},
  {{"componentType": 5126, "count": {n}, "type": "VEC3"}}, {{"componentType": 5126, "count": {n}, "type": "VEC2"}},
  {{"componentType": 5125, "count": {i}, "type": "SCALAR"}}]}}"#,
        ids[0],
        ids[1],
        ids[2],
        len = bin.len(),
        i = grid.indices.len()
    );
    glb(json, bin)
}

/// A GLB of the 8×8 grid as `gltfpack -c` writes it (EXT_meshopt_compression): positions,
/// normals and UVs as meshopt attribute streams and the indices as a TRIANGLES stream, decoded
/// into a fallback buffer: mutations reach the meshopt decoders.
fn meshopt_glb() -> Vec<u8> {
    use meshopt_rs::index::buffer::encode_index_buffer;
    use meshopt_rs::vertex::buffer::encode_vertex_buffer;
    let grid = relief_core::Mesh::grid(8, 8, 1.0);
    let n = grid.positions.len();
    let pos: Vec<[f32; 3]> = grid.positions.iter().map(|p| p.to_array()).collect();
    let nrm: Vec<[f32; 3]> = grid.normals.iter().map(|p| p.to_array()).collect();
    let uv: Vec<[f32; 2]> = grid.uvs.iter().map(|p| p.to_array()).collect();
    let mut bin = Vec::new();
    let mut streams = Vec::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut push = |len: usize, buf: &[u8]| {
        streams.push((bin.len(), len));
        bin.extend_from_slice(&buf[..len]);
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
    };
    let len = encode_vertex_buffer(&mut buf, &pos, Default::default()).unwrap();
    push(len, &buf);
    let len = encode_vertex_buffer(&mut buf, &nrm, Default::default()).unwrap();
    push(len, &buf);
    let len = encode_vertex_buffer(&mut buf, &uv, Default::default()).unwrap();
    push(len, &buf);
    let len = encode_index_buffer(&mut buf, &grid.indices, Default::default()).unwrap();
    push(len, &buf);
    let i = grid.indices.len();
    let sizes = [12 * n, 12 * n, 8 * n, 4 * i];
    let offsets: Vec<usize> = sizes
        .iter()
        .scan(0, |o, s| {
            let at = *o;
            *o += s;
            Some(at)
        })
        .collect();
    let view = |k: usize, stride: usize, count: usize, mode: &str| {
        format!(
            r#"{{"buffer": 1, "byteOffset": {}, "byteLength": {}, "extensions": {{"EXT_meshopt_compression": {{"buffer": 0, "byteOffset": {}, "byteLength": {}, "byteStride": {stride}, "count": {count}, "mode": "{mode}"}}}}}}"#,
            offsets[k], sizes[k], streams[k].0, streams[k].1
        )
    };
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": ["EXT_meshopt_compression"],
"extensionsRequired": ["EXT_meshopt_compression"], "scene": 0, "scenes": [{{"nodes": [0]}}],
"nodes": [{{"mesh": 0}}],
"meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3}}]}}],
"buffers": [{{"byteLength": {}}}, {{"byteLength": {}, "extensions": {{"EXT_meshopt_compression": {{"fallback": true}}}}}}],
"bufferViews": [{}, {}, {}, {}],
"accessors": [{{"bufferView": 0, "componentType": 5126, "count": {n}, "type": "VEC3", "min": [-1, 0, -1], "max": [1, 0, 1]}},
  {{"bufferView": 1, "componentType": 5126, "count": {n}, "type": "VEC3"}}, {{"bufferView": 2, "componentType": 5126, "count": {n}, "type": "VEC2"}},
  {{"bufferView": 3, "componentType": 5125, "count": {i}, "type": "SCALAR"}}]}}"#,
        bin.len(),
        sizes.iter().sum::<usize>(),
        view(0, 12, n, "ATTRIBUTES"),
        view(1, 12, n, "ATTRIBUTES"),
        view(2, 8, n, "ATTRIBUTES"),
        view(3, 4, i, "TRIANGLES"),
    );
    glb(json, bin)
}

fn encoded(format: image::ImageFormat, img: image::DynamicImage) -> Vec<u8> {
    let mut out = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut out), format)
        .unwrap();
    out
}

/// What a loader is given: a file name and a function that loads it.
type Loader = (&'static str, fn(&Path));

fn loaders() -> Vec<(Loader, Vec<u8>, bool)> {
    use image::{DynamicImage as D, ImageFormat as F};
    let rgb = D::ImageRgb8(pattern());
    let grey16 = D::ImageLuma16(image::ImageBuffer::from_fn(32, 32, |x, y| {
        image::Luma([(x * 2000 + y * 40) as u16])
    }));
    let grey_f = D::ImageRgb32F(image::ImageBuffer::from_fn(16, 16, |x, _| {
        image::Rgb([x as f32 / 16.0; 3])
    }));
    let obj = b"mtllib q.mtl\nv -1 0 1\nv 1 0 1\nv 1 0 -1\nv -1 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\nusemtl g\nf 1/1/1 2/2/1 3/3/1 4/4/1\n".to_vec();
    let mtl = b"newmtl g\nKd 0.8 0.7 0.6\nKe 0 0 0\nPr 0.5\nPm 0\nmap_Kd a.png\n".to_vec();
    let gltf: fn(&Path) = |p| {
        let _ = gltf_file::load_gltf(p);
    };
    let image: fn(&Path) = |p| {
        if let Ok(img) = load_image(p) {
            let _ = NormalMap::from_image(&img, NormalY::Up, p);
            let _ = HeightMap::from_image(&img, p);
            let _ = relief_core::normal_map::inspect(&img, p);
        }
    };
    let height: fn(&Path) = |p| {
        let _ = load_height_image(p);
        let _ = HeightMap::load(p, false);
    };
    // GPU texture files: a BC5 normal map with its mips as KTX2 (and Zstandard-compressed
    // KTX2), a BC7 albedo as DDS.
    use relief_core::texfile::{self, Codec, Container, MapKind};
    let texture = |kind: MapKind, codec: Codec, container: Container, zstd: Option<i32>| {
        let (t, _) = texfile::encode(
            &rgb,
            kind,
            codec,
            true,
            (NormalY::Up, NormalY::Up),
            Path::new("seed"),
        )
        .unwrap();
        texfile::write(&t, container, zstd).unwrap()
    };
    let ktx2 = texture(MapKind::Normal, Codec::Bc5, Container::Ktx2, None);
    let ktx2_zstd = texture(MapKind::Data, Codec::Bc4, Container::Ktx2, Some(3));
    let dds = texture(MapKind::Albedo, Codec::Bc7, Container::Dds, None);
    vec![
        (("n.ktx2", image), ktx2, false),
        (("h.ktx2", height), ktx2_zstd, false),
        (("a.dds", image), dds, false),
        (("q.gltf", gltf), quad_gltf(), true),
        (("q.glb", gltf), quad_glb(), false),
        (("draco.glb", gltf), draco_glb(), false),
        (("meshopt.glb", gltf), meshopt_glb(), false),
        (
            ("q.obj", |p| {
                let _ = obj::load_obj(p);
                let _ = obj::mtl_textures(p);
            }),
            obj,
            true,
        ),
        (
            ("q.mtl", |p| {
                // The MTL beside the OBJ that names it.
                let obj = p.with_file_name("m.obj");
                std::fs::write(&obj, "mtllib q.mtl\nusemtl g\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n").unwrap();
                let _ = obj::mtl_textures(&obj);
            }),
            mtl,
            true,
        ),
        (("a.png", image), encoded(F::Png, rgb.clone()), false),
        (("h.png", height), encoded(F::Png, grey16.clone()), false),
        (("a.jpg", image), encoded(F::Jpeg, rgb.clone()), false),
        (("a.tga", image), encoded(F::Tga, rgb.clone()), false),
        (("a.webp", image), encoded(F::WebP, rgb.clone()), false),
        (("a.tiff", image), encoded(F::Tiff, rgb.clone()), false),
        (("h.tiff", height), encoded(F::Tiff, grey16), false),
        (("h.exr", height), encoded(F::OpenExr, grey_f), false),
        (
            ("folder/a_albedo.png", |p| {
                let files = MaterialFiles {
                    albedo: Some(p),
                    height: Some(p),
                    ..MaterialFiles::default()
                };
                let _ = Material::from_files(&files, 0.05);
            }),
            encoded(F::Png, rgb),
            false,
        ),
    ]
}

#[test]
fn no_mutated_file_makes_a_loader_panic_hang_or_overallocate() {
    // Small budget: a mutated header that claims a huge image is refused, not decoded.
    set_memory_budget(256 << 20);
    let cases: usize = std::env::var("RELIEF_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40);
    let seed: u64 = std::env::var("RELIEF_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x5eed_0f2e_11ef);
    let dir = dir();
    let mut rng = Rng(seed | 1);
    let mut failures = Vec::new();
    let mut loads = 0usize;
    let t0 = std::time::Instant::now();
    for ((name, load), original, text) in loaders() {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        // The seed itself must load without trouble (and mostly succeed).
        for k in 0..=cases {
            let bytes = if k == 0 {
                original.clone()
            } else {
                mutate(&original, text, &mut rng)
            };
            std::fs::write(&path, &bytes).unwrap();
            let p = path.clone();
            loads += 1;
            if let Err(what) = bounded(Duration::from_secs(20), move || load(&p)) {
                let keep = dir.join(format!("failing-{k}-{}", name.replace('/', "-")));
                std::fs::write(&keep, &bytes).unwrap();
                failures.push(format!("{name} mutation {k} {what}: {}", keep.display()));
                if what != "panicked" {
                    // The thread still runs; the file it reads must stay as it was.
                    break;
                }
            }
        }
    }
    eprintln!(
        "fuzz: {loads} loads over {} formats in {:.1} s (seed {seed}, {cases} a file)",
        loaders().len(),
        t0.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_seed_files_load() {
    // Without this the fuzzing could mutate files no loader ever accepted.
    let dir = dir().join("seeds");
    std::fs::create_dir_all(&dir).unwrap();
    let gltf = dir.join("q.gltf");
    std::fs::write(&gltf, quad_gltf()).unwrap();
    let scene = gltf_file::load_gltf(&gltf).unwrap();
    assert_eq!(scene.mesh.triangle_count(), 2);
    assert_eq!(scene.material.expect("its material").normal.width, 32);
    let glb = dir.join("q.glb");
    std::fs::write(&glb, quad_glb()).unwrap();
    assert_eq!(gltf_file::load_gltf(&glb).unwrap().mesh.triangle_count(), 2);
    let meshopt = dir.join("meshopt.glb");
    std::fs::write(&meshopt, meshopt_glb()).unwrap();
    assert_eq!(
        gltf_file::load_gltf(&meshopt)
            .unwrap()
            .mesh
            .triangle_count(),
        relief_core::Mesh::grid(8, 8, 1.0).triangle_count()
    );
    let draco = dir.join("draco.glb");
    std::fs::write(&draco, draco_glb()).unwrap();
    assert_eq!(
        gltf_file::load_gltf(&draco).unwrap().mesh.triangle_count(),
        relief_core::Mesh::grid(8, 8, 1.0).triangle_count()
    );
    for ((name, _), bytes, _) in loaders() {
        if name.ends_with("png") || name.ends_with("jpg") || name.ends_with("tga") {
            let p = dir.join(name.replace('/', "-"));
            std::fs::write(&p, &bytes).unwrap();
            load_image(&p).unwrap();
        }
    }
}
