//! The `relief` binary end to end: every subcommand, and every kind of bad input (message, exit
//! code 2, nothing written). One test binary, its modules by subcommand and subject; the helpers
//! they share are here.

mod assets;
mod bench;
mod compress;
mod docs;
mod errors;
mod faults;
mod maptools;
mod models;
mod props;
mod render;
mod shading;
mod texture;
mod view;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

struct Dir(PathBuf);

impl Dir {
    fn new(name: &str) -> Dir {
        let p = std::env::temp_dir().join(format!("relief-cli-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Dir(p)
    }
    fn path(&self, f: &str) -> PathBuf {
        self.0.join(f)
    }
    fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn relief(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Our error line (drivers may print their own noise to stderr before it).
fn error_line(o: &Output) -> String {
    let s = String::from_utf8_lossy(&o.stderr);
    s.lines()
        .rev()
        .find(|l| !l.trim().is_empty() && !l.contains("XDG_RUNTIME_DIR"))
        .unwrap_or("")
        .to_string()
}

/// Runs a command that must fail with exit code 2, an error naming all of `needles`, and no new
/// file in the directory.
/// A quad facing +Y with UVs and normals, using material `g` of the library `m.mtl`.
const MTL_QUAD_OBJ: &str = "mtllib m.mtl\nv -1 0 1\nv 1 0 1\nv 1 0 -1\nv -1 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\nusemtl g\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";

fn must_fail(dir: &Dir, args: &[&str], needles: &[&str]) {
    let before = dir.files();
    let o = relief(&dir.0, args);
    let line = error_line(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {line}");
    for n in needles {
        assert!(line.contains(n), "{args:?}: `{line}` lacks `{n}`");
    }
    assert_eq!(dir.files(), before, "{args:?} left files behind");
}

fn write_png(path: &Path, w: u32, h: u32, color: image::ColorType) {
    let bytes = color.bytes_per_pixel() as usize;
    let data: Vec<u8> = (0..(w * h) as usize * bytes)
        .map(|i| (i * 37 % 251) as u8)
        .collect();
    image::save_buffer(path, &data, w, h, color).unwrap();
}

fn b64(data: &[u8]) -> String {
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

/// Like Khronos' NormalTangentMirrorTest: a 2×1 grid whose right half mirrors the left half's
/// UVs, with supplied TANGENTs (MikkTSpace's, or with every w forced to +1), and a constant tilted
/// normal map, as a self-contained .gltf.
fn mirror_gltf(force_w_positive: bool) -> String {
    use relief_core::{tangent, Mesh, TangentMethod};
    let mut m = Mesh::grid(2, 1, 1.0);
    m.mirror_uvs_right_half();
    tangent::generate(&mut m, TangentMethod::MikkTSpace);
    mesh_gltf(&m, force_w_positive, None, true)
}

/// A mesh's POSITION, NORMAL and TEXCOORD_0 as [`gltf_geometry`] attributes.
fn base_attributes(m: &relief_core::Mesh) -> Vec<(&'static str, &'static str, Vec<f32>)> {
    vec![
        (
            "POSITION",
            "VEC3",
            flat(m.positions.iter().map(|p| p.to_array())),
        ),
        (
            "NORMAL",
            "VEC3",
            flat(m.normals.iter().map(|n| n.to_array())),
        ),
        (
            "TEXCOORD_0",
            "VEC2",
            flat(m.uvs.iter().map(|u| u.to_array())),
        ),
    ]
}

/// The binary half of a self-contained glTF: each attribute `(name, accessor type, values)` and
/// the u32 indices in one base64 buffer, with a view and an accessor each (POSITION with its
/// bounds). Returns the primitive's `"attributes": {..}, "indices": N` and the `"buffers"`,
/// `"bufferViews"` and `"accessors"` members.
fn gltf_geometry(attrs: &[(&str, &str, Vec<f32>)], indices: &[u32]) -> (String, String) {
    let mut buf = Vec::new();
    let (mut names, mut views, mut accessors) = (Vec::new(), Vec::new(), Vec::new());
    for (i, (name, ty, values)) in attrs.iter().enumerate() {
        let comps = match *ty {
            "VEC2" => 2,
            "VEC3" => 3,
            _ => 4,
        };
        let count = values.len() / comps;
        views.push(format!(
            r#"{{"buffer": 0, "byteOffset": {}, "byteLength": {}}}"#,
            buf.len(),
            values.len() * 4
        ));
        values
            .iter()
            .for_each(|x| buf.extend_from_slice(&x.to_le_bytes()));
        let bounds = if *name == "POSITION" {
            let axis = |k: usize, f: fn(f32, f32) -> f32| {
                values.iter().skip(k).step_by(3).copied().reduce(f).unwrap()
            };
            format!(
                r#", "min": [{}, {}, {}], "max": [{}, {}, {}]"#,
                axis(0, f32::min),
                axis(1, f32::min),
                axis(2, f32::min),
                axis(0, f32::max),
                axis(1, f32::max),
                axis(2, f32::max)
            )
        } else {
            String::new()
        };
        accessors.push(format!(
            r#"{{"bufferView": {i}, "componentType": 5126, "count": {count}, "type": "{ty}"{bounds}}}"#
        ));
        names.push(format!(r#""{name}": {i}"#));
    }
    let n = attrs.len();
    views.push(format!(
        r#"{{"buffer": 0, "byteOffset": {}, "byteLength": {}}}"#,
        buf.len(),
        indices.len() * 4
    ));
    indices
        .iter()
        .for_each(|i| buf.extend_from_slice(&i.to_le_bytes()));
    accessors.push(format!(
        r#"{{"bufferView": {n}, "componentType": 5125, "count": {}, "type": "SCALAR"}}"#,
        indices.len()
    ));
    (
        format!(r#""attributes": {{{}}}, "indices": {n}"#, names.join(", ")),
        format!(
            r#""buffers": [{{"byteLength": {}, "uri": "data:application/octet-stream;base64,{}"}}],
 "bufferViews": [{}],
 "accessors": [{}]"#,
            buf.len(),
            b64(&buf),
            views.join(", "),
            accessors.join(", ")
        ),
    )
}

/// Flattens vectors into the f32 list of a glTF accessor.
fn flat<const N: usize>(v: impl IntoIterator<Item = [f32; N]>) -> Vec<f32> {
    v.into_iter().flatten().collect()
}

/// A PNG as a base64 data URI payload.
fn png_b64(img: image::RgbImage) -> String {
    let mut c = std::io::Cursor::new(Vec::new());
    img.write_to(&mut c, image::ImageFormat::Png).unwrap();
    b64(c.get_ref())
}

/// A self-contained .gltf of `m` (with its tangents), under a node with `matrix`, optionally with
/// a material whose normal map is a constant tilt.
fn mesh_gltf(
    m: &relief_core::Mesh,
    force_w_positive: bool,
    matrix: Option<[f32; 16]>,
    with_material: bool,
) -> String {
    let tangents = m.tangents.clone().unwrap();
    let (prim, geometry) = gltf_geometry(
        &[
            base_attributes(m),
            vec![(
                "TANGENT",
                "VEC4",
                flat(
                    tangents
                        .iter()
                        .map(|t| [t.x, t.y, t.z, if force_w_positive { 1.0 } else { t.w }]),
                ),
            )],
        ]
        .concat(),
        &m.indices,
    );
    let tilt = glam::Vec3::new(0.45, 0.35, 0.82).normalize();
    let e = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
    let png = png_b64(image::RgbImage::from_pixel(
        4,
        4,
        image::Rgb([e(tilt.x), e(tilt.y), e(tilt.z)]),
    ));
    let node = match matrix {
        Some(mx) => format!(r#"{{"mesh": 0, "matrix": {mx:?}}}"#),
        None => r#"{"mesh": 0}"#.to_string(),
    };
    let (mat_ref, mat) = if with_material {
        (
            r#", "material": 0"#.to_string(),
            format!(
                r#""materials": [{{"name": "mirror", "pbrMetallicRoughness": {{"baseColorFactor": [0.55, 0.55, 0.55, 1.0]}}, "normalTexture": {{"index": 0}}}}],
 "textures": [{{"source": 0}}], "images": [{{"uri": "data:image/png;base64,{png}"}}],"#
            ),
        )
    } else {
        (String::new(), String::new())
    };
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{node}],
 "meshes": [{{"primitives": [{{{prim}{mat_ref}}}]}}],
 {mat}
 {geometry}}}"#
    )
}

/// The view of [`two_material_gltf`] (as `two.gltf`) that both its tests use: from above.
const TWO_MATERIAL_VIEW: [&str; 10] = [
    "--mesh",
    "two.gltf",
    "--technique",
    "normal",
    "--eye",
    "0,4,0.01",
    "--target",
    "0,0,0",
    "--light",
    "0,3,1@12",
];

/// Two quads side by side, red (left, material 0) and green (right, material 1).
fn two_material_gltf() -> String {
    use relief_core::Mesh;
    let m = Mesh::quad();
    let (prim, geometry) = gltf_geometry(&base_attributes(&m), &m.indices);
    // Two nodes side by side share the quad's accessors; one mesh per material.
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0, 1]}}],
 "nodes": [{{"mesh": 0, "translation": [-1.05, 0, 0]}}, {{"mesh": 1, "translation": [1.05, 0, 0]}}],
 "meshes": [{{"primitives": [{{{prim}, "material": 0}}]}}, {{"primitives": [{{{prim}, "material": 1}}]}}],
 "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.9, 0.05, 0.05, 1]}}}},
               {{"pbrMetallicRoughness": {{"baseColorFactor": [0.05, 0.9, 0.05, 1]}}}}],
 {geometry}}}"#
    )
}

/// The two-material glTF seen from above: the left quad red, the right one green (sampled at a
/// quarter and three quarters of the width, mid-height).
fn assert_red_left_green_right(img: &image::RgbImage) {
    let (w, h) = (img.width(), img.height());
    let (l, r) = (
        img.get_pixel(w * 7 / 24, h / 2).0,
        img.get_pixel(w * 17 / 24, h / 2).0,
    );
    assert!(
        l[0] as i32 > l[1] as i32 + 40,
        "left quad should be red: {l:?}"
    );
    assert!(
        r[1] as i32 > r[0] as i32 + 40,
        "right quad should be green: {r:?}"
    );
}

/// Mean absolute difference of two same-sized RGB images, in 8-bit levels.
fn mean_diff(a: &image::RgbImage, b: &image::RgbImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| x.abs_diff(*y) as u64)
        .sum();
    sum as f64 / a.as_raw().len() as f64
}

/// The number that follows `prefix` in `text`.
fn number_after(text: &str, prefix: &str) -> f64 {
    text.split(prefix)
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.trim_end_matches([',', ')', ';']).parse().ok())
        .unwrap_or_else(|| panic!("no number after `{prefix}` in: {text}"))
}

/// `img` repeated `k` × `k` times.
fn tiled<P: image::Pixel>(
    img: &image::ImageBuffer<P, Vec<P::Subpixel>>,
    k: u32,
) -> image::ImageBuffer<P, Vec<P::Subpixel>> {
    let (w, h) = img.dimensions();
    image::ImageBuffer::from_fn(w * k, h * k, |x, y| *img.get_pixel(x % w, y % h))
}

/// Per pixel (row by row), how much darker `after` is than `before`: the drop of the sum of its
/// three sRGB bytes (negative where it is lighter).
fn darkening(before: &image::RgbImage, after: &image::RgbImage) -> Vec<i32> {
    let sum = |p: &image::Rgb<u8>| p.0.iter().map(|&c| c as i32).sum::<i32>();
    before
        .pixels()
        .zip(after.pixels())
        .map(|(a, b)| sum(a) - sum(b))
        .collect()
}

/// Pixels clearly blue (an added object's colour in the tests; the bricks are red, the mortar
/// grey).
fn blue_pixels(img: &image::RgbImage) -> usize {
    img.pixels()
        .filter(|p| p.0[2] as i32 > p.0[0] as i32 + 40 && p.0[2] as i32 > p.0[1] as i32 + 40)
        .count()
}
