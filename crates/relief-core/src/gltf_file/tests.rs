//! Tests of the glTF loader, on files written here.

use super::checks::percent_decode;
use super::*;

/// A minimal `.gltf` with an embedded buffer: one quad in the XY plane facing +Z, under a
/// node with `matrix`.
pub fn quad_gltf(matrix: Option<[f32; 16]>, with_normals: bool) -> String {
    let pos: [[f32; 3]; 4] = [
        [-1.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ];
    let nrm = [[0.0f32, 0.0, 1.0]; 4];
    let uv: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let idx: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bytes = Vec::new();
    for p in pos {
        for c in p {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    for p in nrm {
        for c in p {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    for p in uv {
        for c in p {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in idx {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    let b64 = base64_encode(&bytes);
    let node = match matrix {
        Some(m) => format!(r#"{{"mesh": 0, "matrix": {:?}}}"#, m),
        None => r#"{"mesh": 0}"#.into(),
    };
    let normal_attr = if with_normals { r#", "NORMAL": 1"# } else { "" };
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{node}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0{normal_attr}, "TEXCOORD_0": 2}}, "indices": 3}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
              {{"buffer": 0, "byteOffset": 96, "byteLength": 32}}, {{"buffer": 0, "byteOffset": 128, "byteLength": 12}}],
  "accessors": [
{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
{{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}},
{{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
{{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
        len = bytes.len()
    )
}

/// The bytes of standard base64 `text` (padding ignored).
pub fn base64_decode(text: &str) -> Vec<u8> {
    const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let (mut bytes, mut acc, mut bits) = (Vec::new(), 0u32, 0);
    for c in text.bytes().filter(|c| *c != b'=') {
        acc = acc << 6 | T.iter().position(|x| *x == c).unwrap() as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            bytes.push((acc >> bits) as u8);
        }
    }
    bytes
}

pub fn base64_encode(data: &[u8]) -> String {
    const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let v = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(T[(v >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn write(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_rotated_node_turns_the_quad_to_face_up() {
    // -90° about X: the XY quad facing +Z comes to face +Y (like Mesh::quad).
    let r = Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2).to_cols_array();
    let s = load_gltf(&write("rot.gltf", &quad_gltf(Some(r), true))).unwrap();
    for n in &s.mesh.normals {
        assert!((*n - Vec3::Y).length() < 1e-5, "{n}");
    }
    // UVs as given (top-left origin): the far edge (z = -1) is v = 0, as in Mesh::quad.
    let i = s
        .mesh
        .positions
        .iter()
        .position(|p| p.z < -0.5 && p.x < -0.5)
        .unwrap();
    assert!((s.mesh.uvs[i] - Vec2::new(0.0, 0.0)).length() < 1e-6);
    assert!(!s.tangents_supplied && s.mesh.tangents.is_none());
}

#[test]
fn a_non_uniformly_scaled_node_uses_the_normal_matrix() {
    // Scale (1, 4, 1) after a 45° turn about Z: normals follow the inverse transpose, not
    // the matrix itself.
    let m = Mat4::from_scale(Vec3::new(1.0, 4.0, 1.0))
        * Mat4::from_rotation_y(std::f32::consts::FRAC_PI_4);
    let s = load_gltf(&write(
        "scale.gltf",
        &quad_gltf(Some(m.to_cols_array()), true),
    ))
    .unwrap();
    let want = (Mat3::from_mat4(m).inverse().transpose() * Vec3::Z).normalize();
    for n in &s.mesh.normals {
        assert!((*n - want).length() < 1e-5, "{n} vs {want}");
    }
    // And it is perpendicular to the transformed surface.
    let e = s.mesh.positions[1] - s.mesh.positions[0];
    assert!(want.dot(e.normalize()).abs() < 1e-5);
}

/// `quad_gltf` with a material: a 2×2 normal map and base colour, each with its own
/// `KHR_texture_transform` JSON (empty: none).
fn transformed_quad(normal_xf: &str, albedo_xf: &str) -> String {
    let mut png = Vec::new();
    image::RgbImage::from_pixel(2, 2, image::Rgb([128, 128, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let uri = format!("data:image/png;base64,{}", base64_encode(&png));
    let ext = |x: &str| {
        if x.is_empty() {
            String::new()
        } else {
            format!(r#", "extensions": {{"KHR_texture_transform": {x}}}"#)
        }
    };
    let gltf = quad_gltf(None, true);
    let gltf = gltf.replace(r#""indices": 3}"#, r#""indices": 3, "material": 0}"#);
    let tail = format!(
        r#", "extensionsUsed": ["KHR_texture_transform"],
  "materials": [{{"normalTexture": {{"index": 0{}}}, "pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0{}}}}}}}],
  "textures": [{{"source": 0}}], "images": [{{"uri": "{uri}"}}]}}"#,
        ext(normal_xf),
        ext(albedo_xf)
    );
    gltf.trim_end().strip_suffix('}').unwrap().to_string() + &tail
}

/// [`quad_gltf`] with one material (`material`, JSON) whose texture 0 is a 2×2 embedded PNG
/// of one colour.
fn quad_with_texture(material: &str, rgb: [u8; 3]) -> String {
    let mut png = Vec::new();
    image::RgbImage::from_pixel(2, 2, image::Rgb(rgb))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let uri = format!("data:image/png;base64,{}", base64_encode(&png));
    let gltf = quad_gltf(None, true);
    let gltf = gltf.replace(r#""indices": 3}"#, r#""indices": 3, "material": 0}"#);
    let tail = format!(
        r#", "materials": [{material}],
  "textures": [{{"source": 0}}], "images": [{{"uri": "{uri}"}}]}}"#
    );
    gltf.trim_end().strip_suffix('}').unwrap().to_string() + &tail
}

#[test]
fn occlusion_textures_are_read_from_red_with_their_strength() {
    // Red 64 (green and blue 255, which must not count), at strength 0.5:
    // 1 + 0.5 (64 / 255 - 1).
    let text = quad_with_texture(
        r#"{"occlusionTexture": {"index": 0, "strength": 0.5}}"#,
        [64, 255, 255],
    );
    let s = load_gltf(&write("ao.gltf", &text)).unwrap();
    let m = s.material.expect("the material");
    let occ = m.occlusion.expect("its occlusion map");
    let want = 1.0 + 0.5 * (64.0 / 255.0 - 1.0);
    assert_eq!((occ.width, occ.height), (2, 2));
    assert!(
        occ.data.iter().all(|v| (v - want).abs() < 1e-6),
        "{:?}",
        occ.data
    );
    assert!(s
        .report
        .iter()
        .any(|l| l.contains("occlusionTexture (strength 0.5)")));
}

#[test]
fn metallic_roughness_textures_are_read_from_green_and_blue_with_their_factors() {
    // Green 64 is roughness, blue 255 metalness, red (occlusion in ORM packings) unread;
    // the factors are kept to multiply them.
    let text = quad_with_texture(
        r#"{"pbrMetallicRoughness": {"metallicRoughnessTexture": {"index": 0},
  "roughnessFactor": 0.5, "metallicFactor": 0.25}}"#,
        [10, 64, 255],
    );
    let s = load_gltf(&write("mr.gltf", &text)).unwrap();
    let m = s.material.expect("the material");
    assert_eq!(m.pbr_factors, Some([0.5, 0.25]));
    let (r, mt) = (
        m.roughness.expect("roughness"),
        m.metallic.expect("metallic"),
    );
    assert!(
        r.data.iter().all(|v| (v - 64.0 / 255.0).abs() < 1e-6),
        "{:?}",
        r.data
    );
    assert!(
        mt.data.iter().all(|v| (v - 1.0).abs() < 1e-6),
        "{:?}",
        mt.data
    );
    assert!(s
        .report
        .iter()
        .any(|l| l.contains("metallicRoughnessTexture × factors (roughness 0.5")));
    // Without a texture: glTF's default factors, 1 and 1 (a rough metal), and no maps.
    let plain = load_gltf(&write("plain.gltf", &quad_gltf(None, true))).unwrap();
    if let Some(m) = plain.material {
        assert_eq!(
            (m.pbr_factors, m.roughness.is_none()),
            (Some([1.0, 1.0]), true)
        );
    }
}

#[test]
fn emission_is_its_texture_times_its_factor_and_strength() {
    let text = quad_with_texture(
        r#"{"emissiveTexture": {"index": 0}, "emissiveFactor": [1.0, 0.5, 0.25],
  "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}}"#,
        [200, 100, 50],
    );
    let s = load_gltf(&write("glow.gltf", &text)).unwrap();
    let e = s
        .material
        .expect("the material")
        .emission
        .expect("emission");
    assert_eq!(e.factor, [4.0, 2.0, 1.0]);
    let map = e.map.expect("its map");
    assert_eq!(
        map.get_pixel(1, 1).0,
        [200, 100, 50, 255],
        "kept as sRGB bytes"
    );
    assert!(s.report.iter().any(|l| l.contains("emissiveTexture")));
    // A texture under the default factor (black) emits nothing; a factor alone, its colour.
    let text = quad_with_texture(r#"{"emissiveTexture": {"index": 0}}"#, [200, 100, 50]);
    let m = load_gltf(&write("dark.gltf", &text))
        .unwrap()
        .material
        .unwrap();
    assert_eq!(m.emission, None);
    let text = quad_with_texture(r#"{"emissiveFactor": [0.0, 1.0, 0.0]}"#, [1, 2, 3]);
    let m = load_gltf(&write("green.gltf", &text))
        .unwrap()
        .material
        .unwrap();
    assert_eq!(
        m.emission,
        Some(crate::material::Emission {
            map: None,
            factor: [0.0, 1.0, 0.0]
        })
    );
}

#[test]
fn texture_transforms_are_baked_into_the_coordinates() {
    let raw = [[0.0f32, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]].map(Vec2::from_array);
    // The normal map's transform moves the main set; the base colour, untransformed, keeps
    // the raw coordinates as its own set.
    let s = load_gltf(&write(
        "xf.gltf",
        &transformed_quad(
            r#"{"offset": [0.25, 0.5], "rotation": 0.3, "scale": [2, 3]}"#,
            "",
        ),
    ))
    .unwrap();
    let (sin, cos) = 0.3f32.sin_cos();
    for (uv, r) in s.mesh.uvs.iter().zip(raw) {
        let want = Vec2::new(
            cos * 2.0 * r.x + sin * 3.0 * r.y + 0.25,
            -sin * 2.0 * r.x + cos * 3.0 * r.y + 0.5,
        );
        assert!((*uv - want).length() < 1e-5, "{uv} vs {want}");
    }
    assert_eq!(s.mesh.uvs1.as_deref(), Some(&raw[..]));
    assert!(s.report.iter().any(|l| l.contains("KHR_texture_transform")));
    // The extension's own example: offset (0, 1), a quarter turn, half scale picks the
    // lower-left quadrant (v points down the image).
    let s = load_gltf(&write(
        "ll.gltf",
        &transformed_quad(
            r#"{"offset": [0, 1], "rotation": 1.57079632679, "scale": [0.5, 0.5]}"#,
            r#"{"offset": [0, 1], "rotation": 1.57079632679, "scale": [0.5, 0.5]}"#,
        ),
    ))
    .unwrap();
    for uv in &s.mesh.uvs {
        assert!(
            (-1e-5..=0.5 + 1e-5).contains(&uv.x) && (0.5 - 1e-5..=1.0 + 1e-5).contains(&uv.y),
            "{uv}"
        );
    }
    // Same transform on both maps: one set.
    assert!(s.mesh.uvs1.is_none());
    // A texCoord override names a set the primitive lacks: drawn without its textures (its
    // factors alone, zero UVs), or refused by a caller that needs the UVs.
    let tc = write("tc.gltf", &transformed_quad(r#"{"texCoord": 1}"#, ""));
    let s = load_gltf(&tc).unwrap();
    assert!(s.groups.iter().all(|g| g.untextured));
    assert!(s.mesh.uvs.iter().all(|uv| *uv == Vec2::ZERO));
    let m = s.groups[0].material.as_ref().unwrap();
    assert_eq!((m.albedo.dimensions(), m.normal.width), ((1, 1), 1));
    assert!(
        s.report.iter().any(|l| l.contains("without TEXCOORD_1")),
        "{:?}",
        s.report
    );
    let load = GltfLoad {
        require_uvs: true,
        materials: true,
    };
    let e = load_gltf_with(&tc, load).unwrap_err().to_string();
    assert!(e.contains("TEXCOORD_1"), "{e}");
    // Rotation and mirroring turn the tangent frame; offset and positive scale do not.
    let t = |r: f32, sx: f32| UvTransform {
        rotation: r,
        scale: Vec2::new(sx, 1.0),
        offset: Vec2::new(0.3, 0.1),
        tex_coord: 0,
    };
    assert!(t(0.0, 2.0).keeps_tangents());
    assert!(!t(0.1, 2.0).keeps_tangents() && !t(0.0, -1.0).keeps_tangents());
}

#[test]
fn missing_normals_give_flat_ones() {
    let s = load_gltf(&write("flat.gltf", &quad_gltf(None, false))).unwrap();
    assert_eq!(s.mesh.vertex_count(), 6);
    assert!(s
        .mesh
        .normals
        .iter()
        .all(|n| (*n - Vec3::Z).length() < 1e-6));
    assert!(s.report.iter().any(|l| l.contains("flat")));
}

#[test]
fn malformed_files_the_gltf_crate_would_panic_on_are_errors() {
    // Found by tests/fuzz.rs: each of these made the gltf crate panic (a debug assertion on
    // a mistyped accessor, `unreachable!` on float indices, an unwrap on an image without a
    // source, an index out of range in its own validation). Each must be an error naming
    // the file, and, where relief checks it itself, the accessor.
    let good = quad_gltf(None, true);
    let cases = [
        (
            "vec2pos.gltf",
            good.replacen(r#""count": 4, "type": "VEC3""#, r#""count": 4, "type": "VEC2""#, 1),
            "POSITION accessor 0 is Vec2",
        ),
        (
            "floatidx.gltf",
            good.replace(r#""componentType": 5123, "count": 6"#, r#""componentType": 5126, "count": 6"#),
            "indices accessor 3",
        ),
        (
            "noimage.gltf",
            good.replace(
                r#""meshes": [{"primitives": [{"attributes""#,
                r#""materials": [{"normalTexture": {"index": 0}}], "textures": [{"source": 0}], "images": [{}],
  "meshes": [{"primitives": [{"material": 0, "attributes""#,
            ),
            "noimage.gltf",
        ),
        (
            "posindex.gltf",
            good.replace(r#""POSITION": 0"#, r#""POSITION": 9"#),
            "posindex.gltf",
        ),
    ];
    for (name, text, want) in cases {
        assert_ne!(text, good, "{name}: the edit did not apply");
        let p = write(name, &text);
        let e = load_gltf(&p).map(|_| ()).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
    }
}

#[test]
fn files_outside_the_gltfs_folder_are_refused_unless_allowed() {
    // The buffer moved to the folder above, the glTF naming it as ../ (or %2E%2E/).
    let good = quad_gltf(None, true);
    let b64 = good
        .split("base64,")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let dir = write("outside-marker", "").parent().unwrap().join("inner");
    std::fs::create_dir_all(&dir).unwrap();
    let bytes = base64_decode(b64);
    std::fs::write(dir.parent().unwrap().join("quad.bin"), &bytes).unwrap();
    std::fs::write(dir.join("quad.bin"), &bytes).unwrap();
    for uri in ["../quad.bin", "%2E%2E/quad.bin"] {
        let p = dir.join("up.gltf");
        let text = good.replace(&format!("data:application/octet-stream;base64,{b64}"), uri);
        std::fs::write(&p, text).unwrap();
        let e = load_gltf(&p).map(|_| ()).unwrap_err().to_string();
        assert!(
            e.contains("up.gltf") && e.contains("buffer 0") && e.contains("--allow-outside"),
            "{e}"
        );
    }
    // Beside it, the same buffer loads; and so does the outside one when allowed.
    let p = dir.join("beside.gltf");
    let text = good.replace(
        &format!("data:application/octet-stream;base64,{b64}"),
        "quad.bin",
    );
    std::fs::write(&p, text).unwrap();
    assert_eq!(load_gltf(&p).unwrap().mesh.triangle_count(), 2);
    set_allow_outside(true);
    let allowed = load_gltf(&dir.join("up.gltf"));
    set_allow_outside(false);
    assert_eq!(allowed.unwrap().mesh.triangle_count(), 2);
    assert_eq!(percent_decode("a%20b%2Fc%zz"), "a b/c%zz");
}

#[test]
fn strips_and_fans_are_the_triangles_they_describe() {
    use gltf::mesh::Mode;
    // glTF 2.0 §3.7.2.1's definitions on five vertices.
    let v: Vec<u32> = vec![10, 11, 12, 13, 14];
    assert_eq!(
        triangle_list(Mode::TriangleStrip, v.clone()),
        [10, 11, 12, 11, 13, 12, 12, 13, 14]
    );
    assert_eq!(
        triangle_list(Mode::TriangleFan, v.clone()),
        [11, 12, 10, 12, 13, 10, 13, 14, 10]
    );
    assert!(triangle_list(Mode::TriangleFan, vec![1, 2]).is_empty());
    assert_eq!(triangle_list(Mode::Triangles, v.clone()), v);
    // The quad as a list, a strip (1, 2, 0, 3) and a fan (0, 1, 2, 3): the same two
    // triangles, wound to face +Z, so lit alike.
    let good = quad_gltf(None, true);
    let strip = good
        .replace(r#""indices": 3}"#, r#""indices": 3, "mode": 5}"#)
        .replace(
            r#""count": 6, "type": "SCALAR""#,
            r#""count": 4, "type": "SCALAR""#,
        );
    let fan = strip.replace(r#""mode": 5"#, r#""mode": 6"#);
    let with_indices = |text: &str, idx: [u16; 4]| {
        let b64 = text
            .split("base64,")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let mut bytes = base64_decode(b64);
        for (k, i) in idx.iter().enumerate() {
            bytes[128 + 2 * k..130 + 2 * k].copy_from_slice(&i.to_le_bytes());
        }
        text.replace(b64, &base64_encode(&bytes))
    };
    for (name, text) in [
        ("list.gltf", good.clone()),
        ("strip.gltf", with_indices(&strip, [1, 2, 0, 3])),
        ("fan.gltf", with_indices(&fan, [0, 1, 2, 3])),
    ] {
        assert_ne!(
            name != "list.gltf",
            text == good,
            "{name}: the edit did not apply"
        );
        let m = load_gltf(&write(name, &text)).unwrap().mesh;
        assert_eq!(m.triangle_count(), 2, "{name}");
        for t in 0..2 {
            let [a, b, c] = m.triangle(t);
            let n = (m.positions[b] - m.positions[a]).cross(m.positions[c] - m.positions[a]);
            assert!(
                n.normalize().dot(Vec3::Z) > 0.999,
                "{name} triangle {t}: {n}"
            );
        }
        let mut corners: Vec<[i32; 2]> = (0..6)
            .map(|k| {
                let p = m.positions[m.indices[k] as usize];
                [p.x as i32, p.y as i32]
            })
            .collect();
        corners.sort();
        corners.dedup();
        assert_eq!(corners.len(), 4, "{name}: the quad's four corners");
    }
}

#[test]
fn required_extensions_relief_lacks_are_left_out_with_a_warning() {
    // KHR_materials_clearcoat required: the gltf crate alone refuses the file; relief draws
    // the core material and says what it left out. A required extension it implements passes
    // without a warning.
    let good = quad_gltf(None, true);
    let requiring = |exts: &str| {
        good.replacen(
            r#"{"asset": {"version": "2.0"},"#,
            &format!(r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": [{exts}], "extensionsRequired": [{exts}],"#),
            1,
        )
    };
    let text = requiring(r#""KHR_materials_clearcoat", "KHR_texture_transform""#);
    assert_ne!(text, good);
    let p = write("clearcoat.gltf", &text);
    assert!(
        gltf::Gltf::open(&p).is_err(),
        "the gltf crate now takes it: drop the workaround?"
    );
    let scene = load_gltf(&p).unwrap();
    assert_eq!(scene.mesh.triangle_count(), 2);
    assert_eq!(scene.warnings.len(), 1, "{:?}", scene.warnings);
    let w = &scene.warnings[0];
    assert!(
        w.contains("clearcoat.gltf") && w.contains("rendered without KHR_materials_clearcoat"),
        "{w}"
    );
    let fine = load_gltf(&write(
        "transform.gltf",
        &requiring(r#""KHR_texture_transform""#),
    ))
    .unwrap();
    assert!(fine.warnings.is_empty(), "{:?}", fine.warnings);
}

#[test]
fn node_cycles_shared_children_and_deep_nesting_are_refused() {
    // A cycle made the node walk loop forever; each of these must end in an error naming
    // the nodes (glTF 2.0 §3.5.2: nodes form disjoint strict trees).
    let good = quad_gltf(None, true);
    let with = |name: &str, scenes: &str, nodes: &str| {
        let text = good
            .replace(r#""scenes": [{"nodes": [0]}]"#, scenes)
            .replace(r#""nodes": [{"mesh": 0}]"#, nodes);
        assert_ne!(text, good);
        let p = write(name, &text);
        load_gltf(&p)
    };
    let one = r#""scenes": [{"nodes": [0]}]"#;
    let cases = [
        (
            "self.gltf",
            one,
            r#""nodes": [{"mesh": 0, "children": [0]}]"#,
            "node 0 is its own child",
        ),
        (
            "loop.gltf",
            one,
            r#""nodes": [{"mesh": 0, "children": [1]}, {"children": [0]}]"#,
            "node 0 is a root of scene 0 and a child of node 1",
        ),
        (
            "island.gltf",
            one,
            r#""nodes": [{"mesh": 0}, {"children": [2]}, {"children": [1]}]"#,
            "form a cycle of children",
        ),
        (
            "shared.gltf",
            r#""scenes": [{"nodes": [0, 1]}]"#,
            r#""nodes": [{"mesh": 0, "children": [2]}, {"children": [2]}, {}]"#,
            "node 2 is a child of both node 0 and node 1",
        ),
    ];
    for (name, scenes, nodes, want) in cases {
        let e = with(name, scenes, nodes).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
    }
    // A chain of nodes, each the child of the one before, the mesh at its end.
    let chain = |n: usize| {
        let mut v: Vec<String> = (0..n - 1)
            .map(|i| format!(r#"{{"children": [{}]}}"#, i + 1))
            .collect();
        v.push(r#"{"mesh": 0}"#.into());
        format!(r#""nodes": [{}]"#, v.join(", "))
    };
    let deep = with("deep.gltf", one, &chain(MAX_NODE_DEPTH + 2))
        .unwrap_err()
        .to_string();
    assert!(
        deep.contains(&format!("more than {MAX_NODE_DEPTH} deep")),
        "{deep}"
    );
    let fine = with("chain.gltf", one, &chain(50)).unwrap();
    assert_eq!(fine.mesh.triangle_count(), 2);
}

#[test]
fn bad_files_are_named() {
    let e = |name: &str, text: &[u8]| {
        let p = write(name, "");
        std::fs::write(&p, text).unwrap();
        load_gltf(&p).unwrap_err().to_string()
    };
    let msg = e("notgltf.gltf", br#"{"hello": "world"}"#);
    assert!(
        msg.contains("notgltf.gltf") && msg.contains("glTF"),
        "{msg}"
    );
    let msg = e("trunc.glb", b"glTF\x02\x00\x00\x00\xff\x00\x00\x00JSON");
    assert!(msg.contains("trunc.glb"), "{msg}");
    let good = quad_gltf(None, true);
    let missing = good.replace("data:application/octet-stream;base64,", "nothere.bin#");
    let msg = e("missingbuf.gltf", missing.as_bytes());
    assert!(msg.contains("missingbuf.gltf"), "{msg}");
    // Index 9 of 4 vertices: patch the index buffer's last u16 (byte 138..140).
    let b64 = good
        .split("base64,")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let mut bytes = base64_decode(b64);
    bytes[138] = 9;
    let bad_idx = good.replace(b64, &base64_encode(&bytes));
    let msg = e("index.gltf", bad_idx.as_bytes());
    assert!(
        msg.contains("index.gltf") && msg.contains("out of range"),
        "{msg}"
    );
    let msg = load_gltf(Path::new("/nonexistent/x.glb"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("not found"), "{msg}");
}

use glam::Mat3;

/// [`quad_gltf`] with COLOR_0 (`colors` as unorm8 RGBA or float RGB, one per corner) and a
/// material of `material_json`.
fn coloured_quad(colors: &[[f32; 4]; 4], unorm8: bool, material_json: &str) -> String {
    let mut bytes = Vec::new();
    for c in colors {
        if unorm8 {
            bytes.extend(c.map(|x| (x * 255.0).round() as u8));
        } else {
            c[..3]
                .iter()
                .for_each(|x| bytes.extend_from_slice(&x.to_le_bytes()));
        }
    }
    let (ty, comp, norm) = if unorm8 {
        ("VEC4", 5121, r#", "normalized": true"#)
    } else {
        ("VEC3", 5126, "")
    };
    let text = quad_gltf(None, true);
    let edits = [
        (
            r#""TEXCOORD_0": 2}, "indices": 3"#.to_string(),
            r#""TEXCOORD_0": 2, "COLOR_0": 4}, "indices": 3, "material": 0"#.to_string(),
        ),
        (
            r#""byteOffset": 128, "byteLength": 12}]"#.to_string(),
            format!(
                r#""byteOffset": 128, "byteLength": 12}}, {{"buffer": 1, "byteOffset": 0, "byteLength": {}}}]"#,
                bytes.len()
            ),
        ),
        (
            r#""count": 6, "type": "SCALAR"}]"#.to_string(),
            format!(
                r#""count": 6, "type": "SCALAR"}}, {{"bufferView": 4, "componentType": {comp}, "count": 4, "type": "{ty}"{norm}}}], "materials": [{material_json}]"#
            ),
        ),
        (
            r#""buffers": ["#.to_string(),
            format!(
                r#""buffers": [{{"byteLength": {}, "uri": "data:application/octet-stream;base64,{}"}}, "#,
                bytes.len(),
                base64_encode(&bytes)
            ),
        ),
    ];
    let mut out = text.clone();
    for (from, to) in edits {
        assert!(out.contains(&from), "no {from}");
        out = out.replacen(&from, &to, 1);
    }
    // The COLOR_0 buffer went first: the geometry's buffer is now 1.
    out.replace(r#"{"buffer": 0,"#, r#"{"buffer": 9,"#)
        .replace(r#"{"buffer": 1,"#, r#"{"buffer": 0,"#)
        .replace(r#"{"buffer": 9,"#, r#"{"buffer": 1,"#)
}

#[test]
fn vertex_colours_and_surface_modes_are_read() {
    let colors = [
        [1.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 0.5],
        [0.0, 0.0, 1.0, 1.0],
        [0.2, 0.4, 0.6, 1.0],
    ];
    let dir = std::env::temp_dir().join(format!("relief-gltf-colour-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let material = r#"{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1]}, "alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": false, "extensions": {"KHR_materials_unlit": {}}}"#;
    for unorm8 in [true, false] {
        let path = dir.join(format!("c{unorm8}.gltf"));
        std::fs::write(&path, coloured_quad(&colors, unorm8, material)).unwrap();
        let s = load_gltf(&path).unwrap();
        let got = s.mesh.colors.as_ref().expect("no colours");
        for (g, want) in got.iter().zip(colors) {
            // RGB accessors have alpha 1.
            let want = Vec4::new(
                want[0],
                want[1],
                want[2],
                if unorm8 { want[3] } else { 1.0 },
            );
            assert!((*g - want).abs().max_element() < 2.5e-3, "{g} for {want}");
        }
        let surface = s.groups[0].material.as_ref().unwrap().surface;
        assert_eq!(
            surface,
            crate::material::SurfaceMode {
                alpha: crate::material::AlphaMode::Mask(0.3),
                double_sided: false,
                unlit: true,
                wrap: [crate::material::Wrap::Repeat; 2],
            }
        );
    }
    // Without the fields: glTF's defaults (opaque, single-sided, lit), and no colours.
    let path = dir.join("plain.gltf");
    std::fs::write(&path, quad_gltf(None, true)).unwrap();
    let s = load_gltf(&path).unwrap();
    assert!(s.mesh.colors.is_none());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn accessors_and_views_outside_their_buffers_are_refused_naming_them() {
    // Read without the gltf crate's validation, whose reader slices views unchecked: every
    // view within its buffer, every accessor within its view, strides as §3.6.2.3 allows.
    let good = quad_gltf(None, true);
    load_gltf(&write("bounds-good.gltf", &good)).unwrap();
    let view0 = r#"{"buffer": 0, "byteOffset": 0, "byteLength": 48}"#;
    let acc0 = r#"{"bufferView": 0, "componentType": 5126, "count": 4,"#;
    let cases = [
        (
            acc0,
            r#"{"bufferView": 0, "componentType": 5126, "count": 400,"#,
            "POSITION accessor 0: 400 elements of 12 bytes, 12 apart from byte 0, overrun buffer view 0 of 48 bytes",
        ),
        (
            acc0,
            r#"{"bufferView": 0, "byteOffset": 4294967295, "componentType": 5126, "count": 4,"#,
            "overrun buffer view 0",
        ),
        (
            view0,
            r#"{"buffer": 0, "byteOffset": 0, "byteLength": 4800}"#,
            "buffer view 0: bytes 0..4800 lie outside buffer 0 of 140 bytes",
        ),
        (
            view0,
            r#"{"buffer": 0, "byteOffset": 0, "byteLength": 48, "byteStride": 8}"#,
            "elements of 12 bytes in buffer view 0 of stride 8",
        ),
        (
            view0,
            r#"{"buffer": 0, "byteOffset": 0, "byteLength": 48, "byteStride": 6}"#,
            "byteStride 6, where glTF 2.0 allows a multiple of 4 in 4..=252",
        ),
    ];
    for (i, (from, to, want)) in cases.iter().enumerate() {
        assert!(good.contains(from));
        let text = good.replacen(from, to, 1);
        let e = load_gltf(&write(&format!("bounds-{i}.gltf"), &text))
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "case {i}: {e}");
    }
}

/// `quad_gltf`'s quad as `gltfpack` quantizes it (KHR_mesh_quantization): positions as
/// shorts that are not normalized under a node scale of 1/1000, normals and tangents as
/// normalized bytes (padded to 4-byte elements), texture coordinates as normalized shorts.
/// `used`: whether the file says it uses the extension.
fn quantized_quad(used: bool) -> String {
    let pos: [[i16; 3]; 4] = [
        [-1000, -1000, 0],
        [1000, -1000, 0],
        [1000, 1000, 0],
        [-1000, 1000, 0],
    ];
    // A normal tilted off +Z, and a tangent along +X with handedness −1.
    let nrm: [i8; 4] = [0, 64, 110, 0];
    let tan: [i8; 4] = [127, 0, 0, -127];
    let uv: [[i16; 2]; 4] = [[0, 32767], [32767, 32767], [32767, 0], [0, 0]];
    let idx: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bytes = Vec::new();
    for p in pos {
        for c in p {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
        bytes.extend_from_slice(&[0, 0]); // 6 bytes padded to 8
    }
    for _ in 0..4 {
        bytes.extend(nrm.map(|c| c as u8));
    }
    for _ in 0..4 {
        bytes.extend(tan.map(|c| c as u8));
    }
    for p in uv {
        for c in p {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in idx {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    let used = if used {
        r#""extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"],"#
    } else {
        ""
    };
    format!(
        r#"{{"asset": {{"version": "2.0"}}, {used} "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0, "scale": [0.001, 0.001, 0.001]}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TANGENT": 2, "TEXCOORD_0": 3}}, "indices": 4}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 32, "byteStride": 8}},
    {{"buffer": 0, "byteOffset": 32, "byteLength": 16, "byteStride": 4}},
    {{"buffer": 0, "byteOffset": 48, "byteLength": 16, "byteStride": 4}},
    {{"buffer": 0, "byteOffset": 64, "byteLength": 16}}, {{"buffer": 0, "byteOffset": 80, "byteLength": 12}}],
  "accessors": [
{{"bufferView": 0, "componentType": 5122, "count": 4, "type": "VEC3", "min": [-1000, -1000, 0], "max": [1000, 1000, 0]}},
{{"bufferView": 1, "componentType": 5120, "normalized": true, "count": 4, "type": "VEC3"}},
{{"bufferView": 2, "componentType": 5120, "normalized": true, "count": 4, "type": "VEC4"}},
{{"bufferView": 3, "componentType": 5122, "normalized": true, "count": 4, "type": "VEC2"}},
{{"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
        b64 = base64_encode(&bytes),
        len = bytes.len()
    )
}

#[test]
fn quantized_attributes_decode_as_khr_mesh_quantization_specifies() {
    let s = load_gltf(&write("quantized.gltf", &quantized_quad(true))).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let m = &s.mesh;
    // Shorts that are not normalized keep their values; the node's scale brings them to ±1.
    let mut corners: Vec<[i32; 2]> = m
        .positions
        .iter()
        .map(|p| {
            assert!(p.z.abs() < 1e-6, "{p}");
            [(p.x * 1e4).round() as i32, (p.y * 1e4).round() as i32]
        })
        .collect();
    corners.sort();
    assert_eq!(
        corners,
        [
            [-10000, -10000],
            [-10000, 10000],
            [10000, -10000],
            [10000, 10000]
        ]
    );
    // Normalized bytes: c / 127, then made unit.
    let want_n = Vec3::new(0.0, 64.0, 110.0).normalize();
    for n in &m.normals {
        assert!((*n - want_n).length() < 1e-5, "{n} vs {want_n}");
    }
    let t = m.tangents.as_ref().expect("the supplied tangents");
    assert!(s.tangents_supplied);
    for t in t {
        assert!(
            (t.truncate() - Vec3::X).length() < 1e-5 && t.w == -1.0,
            "{t}"
        );
    }
    // Normalized shorts: c / 32767, so 32767 is exactly 1.
    let i = m
        .positions
        .iter()
        .position(|p| p.x > 0.5 && p.y > 0.5)
        .unwrap();
    assert_eq!(m.uvs[i], Vec2::new(1.0, 0.0));
    // The same accessors in a file that does not use the extension are refused, naming the
    // accessor and the extension that would allow it.
    let e = load_gltf(&write("unquantized.gltf", &quantized_quad(false)))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("POSITION accessor 0") && e.contains("KHR_mesh_quantization"),
        "{e}"
    );
}

/// `mesh` (positions, normals, UVs) as a glTF whose one primitive is a
/// KHR_draco_mesh_compression stream, encoded by draco-core at 14/10/12 quantization bits
/// (positions, normals, UVs); the accessors have no buffer views, as the extension has them.
/// `stream` edits the encoded bytes.
fn draco_gltf(mesh: &Mesh, stream: impl FnOnce(&mut Vec<u8>)) -> String {
    use draco_core::{
        DataType, EncoderBuffer, EncoderOptions, FaceIndex, GeometryAttributeType, MeshEncoder,
        PointAttribute, PointIndex,
    };
    let n = mesh.positions.len();
    let mut d = draco_core::Mesh::new();
    d.set_num_points(n);
    let mut attribute = |kind, values: Vec<f32>, dims: u8| {
        let mut a = PointAttribute::new();
        a.init(kind, dims, DataType::Float32, false, n);
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        a.buffer_mut().write(0, &bytes);
        d.add_attribute(a)
    };
    let flat3 = |v: &[Vec3]| v.iter().flat_map(|p| p.to_array()).collect::<Vec<f32>>();
    let pos = attribute(GeometryAttributeType::Position, flat3(&mesh.positions), 3);
    let nrm = attribute(GeometryAttributeType::Normal, flat3(&mesh.normals), 3);
    let uv = attribute(
        GeometryAttributeType::TexCoord,
        mesh.uvs.iter().flat_map(|p| p.to_array()).collect(),
        2,
    );
    d.set_num_faces(mesh.indices.len() / 3);
    for (i, t) in mesh.indices.chunks_exact(3).enumerate() {
        d.set_face(FaceIndex(i as u32), [t[0], t[1], t[2]].map(PointIndex));
    }
    let mut options = EncoderOptions::new();
    options.set_attribute_quantization(pos, 14);
    options.set_attribute_quantization(nrm, 10);
    options.set_attribute_quantization(uv, 12);
    let mut encoder = MeshEncoder::new();
    encoder.set_mesh(d.clone());
    let mut out = EncoderBuffer::new();
    encoder.encode(&options, &mut out).unwrap();
    let mut bytes = out.data().to_vec();
    stream(&mut bytes);
    let ids = [pos, nrm, uv].map(|a| d.attribute(a).unique_id());
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": ["KHR_draco_mesh_compression"],
  "extensionsRequired": ["KHR_draco_mesh_compression"], "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3,
    "extensions": {{"KHR_draco_mesh_compression": {{"bufferView": 0,
      "attributes": {{"POSITION": {}, "NORMAL": {}, "TEXCOORD_0": {}}}}}}}}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": {len}}}],
  "accessors": [
{{"componentType": 5126, "count": {n}, "type": "VEC3"}},
{{"componentType": 5126, "count": {n}, "type": "VEC3"}},
{{"componentType": 5126, "count": {n}, "type": "VEC2"}},
{{"componentType": 5125, "count": {i}, "type": "SCALAR"}}]}}"#,
        ids[0],
        ids[1],
        ids[2],
        b64 = base64_encode(&bytes),
        len = bytes.len(),
        i = mesh.indices.len()
    )
}

#[test]
fn draco_compressed_primitives_decode_to_the_mesh_that_was_encoded() {
    // The torus (seams in u and v): every triangle comes back, each corner within its
    // quantization step of the vertex it was (Draco may reorder the points).
    let torus = Mesh::torus(1.0, 0.35, 24, 12);
    let s = load_gltf(&write("draco.gltf", &draco_gltf(&torus, |_| {}))).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let m = &s.mesh;
    assert_eq!(m.indices.len(), torus.indices.len());
    // 14 bits over the torus's 2.7 units: a step of 1.6e-4.
    let (pos_tol, uv_tol, n_tol) = (3e-4, 5e-4, 4e-3);
    let corner = |m: &Mesh, i: u32| {
        let i = i as usize;
        (m.positions[i], m.uvs[i], m.normals[i])
    };
    let mut want: Vec<_> = torus.indices.chunks_exact(3).collect();
    let key = |p: Vec3| {
        (
            (p.x * 100.0).round() as i32,
            (p.y * 100.0).round() as i32,
            (p.z * 100.0).round() as i32,
        )
    };
    want.sort_by_key(|t| {
        key(torus.positions[t[0] as usize]
            + torus.positions[t[1] as usize]
            + torus.positions[t[2] as usize])
    });
    let mut got: Vec<_> = m.indices.chunks_exact(3).collect();
    got.sort_by_key(|t| {
        key(m.positions[t[0] as usize] + m.positions[t[1] as usize] + m.positions[t[2] as usize])
    });
    let mut matched = 0;
    for g in &got {
        // The triangle it was: the one whose corners all lie within the steps, in some rotation.
        let found = want.iter().any(|w| {
            (0..3).any(|r| {
                (0..3).all(|k| {
                    let (p, uv, n) = corner(m, g[k]);
                    let (p0, uv0, n0) = corner(&torus, w[(k + r) % 3]);
                    (p - p0).abs().max_element() < pos_tol
                        && (uv - uv0).abs().max_element() < uv_tol
                        && (n - n0).length() < n_tol
                })
            })
        });
        matched += found as usize;
    }
    assert_eq!(matched, got.len(), "triangles that match the encoded mesh");
    // A damaged stream is an error naming the file and the extension, never a panic.
    for cut in [4usize, 40, 400] {
        let text = draco_gltf(&torus, |b| b.truncate(cut));
        let e = load_gltf(&write("draco-cut.gltf", &text))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("draco-cut.gltf") && e.contains("KHR_draco_mesh_compression"),
            "{e}"
        );
    }
}

/// `quad_gltf`'s quad as `gltfpack -c` writes it (EXT_meshopt_compression over
/// KHR_mesh_quantization): positions and UVs as float streams (filter NONE), normals as
/// octahedral bytes (filter OCTAHEDRAL, tilted 45° towards +X), indices as a TRIANGLES
/// stream; the views decode into a fallback buffer with no data of its own. `stream` edits
/// the compressed bytes.
fn meshopt_quad(stream: impl FnOnce(&mut Vec<u8>)) -> String {
    use meshopt_rs::index::buffer::encode_index_buffer;
    use meshopt_rs::vertex::buffer::encode_vertex_buffer;
    let pos: [[f32; 3]; 4] = [
        [-1.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ];
    let uv: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    // Octahedral (x, y) of normalize(1, 0, 1) is (½, 0), in 8 bits with 1.0 = 127.
    let oct: [[u8; 4]; 4] = [[64, 0, 127, 0]; 4];
    let idx = [0u32, 1, 2, 0, 2, 3];
    let mut compressed = Vec::new();
    let mut streams = Vec::new();
    let mut push = |bytes: Vec<u8>| {
        streams.push((compressed.len(), bytes.len()));
        compressed.extend(bytes);
        while compressed.len() % 4 != 0 {
            compressed.push(0);
        }
    };
    let mut buf = vec![0u8; 4096];
    let n = encode_vertex_buffer(&mut buf, &pos, Default::default()).unwrap();
    push(buf[..n].to_vec());
    let n = encode_vertex_buffer(&mut buf, &uv, Default::default()).unwrap();
    push(buf[..n].to_vec());
    let n = encode_vertex_buffer(&mut buf, &oct, Default::default()).unwrap();
    push(buf[..n].to_vec());
    let n = encode_index_buffer(&mut buf, &idx, Default::default()).unwrap();
    push(buf[..n].to_vec());
    stream(&mut compressed);
    let ext = |i: usize, stride: usize, count: usize, mode: &str, filter: &str| {
        let (offset, length) = streams[i];
        format!(
            r#""extensions": {{"EXT_meshopt_compression": {{"buffer": 0, "byteOffset": {offset}, "byteLength": {length}, "byteStride": {stride}, "count": {count}, "mode": "{mode}", "filter": "{filter}"}}}}"#
        )
    };
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
  "extensionsUsed": ["EXT_meshopt_compression", "KHR_mesh_quantization"],
  "extensionsRequired": ["EXT_meshopt_compression", "KHR_mesh_quantization"],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1, "NORMAL": 2}}, "indices": 3}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}},
    {{"byteLength": 108, "extensions": {{"EXT_meshopt_compression": {{"fallback": true}}}}}}],
  "bufferViews": [{{"buffer": 1, "byteOffset": 0, "byteLength": 48, "byteStride": 12, {e0}}},
    {{"buffer": 1, "byteOffset": 48, "byteLength": 32, "byteStride": 8, {e1}}},
    {{"buffer": 1, "byteOffset": 80, "byteLength": 16, "byteStride": 4, {e2}}},
    {{"buffer": 1, "byteOffset": 96, "byteLength": 12, {e3}}}],
  "accessors": [
{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
{{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"}},
{{"bufferView": 2, "componentType": 5120, "normalized": true, "count": 4, "type": "VEC3"}},
{{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
        e0 = ext(0, 12, 4, "ATTRIBUTES", "NONE"),
        e1 = ext(1, 8, 4, "ATTRIBUTES", "NONE"),
        e2 = ext(2, 4, 4, "ATTRIBUTES", "OCTAHEDRAL"),
        e3 = ext(3, 2, 6, "TRIANGLES", "NONE"),
        len = compressed.len(),
        b64 = base64_encode(&compressed)
    )
}

#[test]
fn meshopt_compressed_views_decode_to_the_quad_that_was_encoded() {
    let s = load_gltf(&write("meshopt.gltf", &meshopt_quad(|_| {}))).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let plain = load_gltf(&write("plain.gltf", &quad_gltf(None, true))).unwrap();
    // The float streams come back bit for bit, the triangles as they were.
    assert_eq!(s.mesh.positions, plain.mesh.positions);
    assert_eq!(s.mesh.uvs, plain.mesh.uvs);
    assert_eq!(s.mesh.indices, plain.mesh.indices);
    // The octahedral normal: normalize(1, 0, 1), within the 8 bits' rounding.
    let want = Vec3::new(1.0, 0.0, 1.0).normalize();
    for n in &s.mesh.normals {
        assert!((*n - want).length() < 0.02, "{n} vs {want}");
    }
    // The ratified name, KHR_meshopt_compression, reads the same.
    let khr = meshopt_quad(|_| {}).replace("EXT_meshopt_compression", "KHR_meshopt_compression");
    let k = load_gltf(&write("meshopt-khr.gltf", &khr)).unwrap();
    assert!(k.warnings.is_empty(), "{:?}", k.warnings);
    assert_eq!(k.mesh.positions, s.mesh.positions);
    // A damaged stream is an error naming the file, the view and the extension.
    for cut in [1usize, 9, 30] {
        let e = load_gltf(&write(
            "meshopt-cut.gltf",
            &meshopt_quad(|b| b.truncate(cut)),
        ))
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("meshopt-cut.gltf")
                && e.contains("EXT_meshopt_compression")
                && e.contains("buffer view"),
            "{e}"
        );
    }
}

#[test]
fn webp_textures_are_read_through_ext_texture_webp() {
    // A 3×2 base colour as a lossless WebP, the texture's only image (no PNG fallback), in a
    // data URI and in a buffer view: the albedo is the image's pixels, as the PNG's would be.
    let img = image::RgbImage::from_fn(3, 2, |x, y| {
        image::Rgb([40 * x as u8, 200 - 90 * y as u8, 77])
    });
    let mut webp = Vec::new();
    image::DynamicImage::ImageRgb8(img.clone())
        .write_to(
            &mut std::io::Cursor::new(&mut webp),
            image::ImageFormat::WebP,
        )
        .unwrap();
    let with_texture = |image_json: &str| {
        let gltf =
            quad_gltf(None, true).replace(r#""indices": 3}"#, r#""indices": 3, "material": 0}"#);
        let tail = format!(
            r#", "extensionsUsed": ["EXT_texture_webp"], "extensionsRequired": ["EXT_texture_webp"],
  "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}}}],
  "textures": [{{"extensions": {{"EXT_texture_webp": {{"source": 0}}}}}}], "images": [{image_json}]}}"#
        );
        gltf.trim_end().strip_suffix('}').unwrap().to_string() + &tail
    };
    let uri = format!(
        r#"{{"uri": "data:image/webp;base64,{}"}}"#,
        base64_encode(&webp)
    );
    let file = std::env::temp_dir().join(format!("relief-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&file).unwrap();
    std::fs::write(file.join("albedo.webp"), &webp).unwrap();
    for (name, image_json) in [
        ("webp-data.gltf", uri),
        ("webp-file.gltf", r#"{"uri": "albedo.webp"}"#.to_string()),
    ] {
        let s = load_gltf(&write(name, &with_texture(&image_json))).unwrap();
        assert!(s.warnings.is_empty(), "{name}: {:?}", s.warnings);
        let a = s.material.expect("the material").albedo;
        assert_eq!(a.dimensions(), (3, 2), "{name}");
        for (x, y, p) in img.enumerate_pixels() {
            assert_eq!(a.get_pixel(x, y).0[..3], p.0, "{name} at {x},{y}");
        }
    }
    // A damaged WebP is an error naming the image and its texture's role.
    let bad = format!(
        r#"{{"uri": "data:image/webp;base64,{}"}}"#,
        base64_encode(&webp[..20])
    );
    let e = load_gltf(&write("webp-bad.gltf", &with_texture(&bad)))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("image 0") && e.contains("baseColorTexture") && e.contains("decode"),
        "{e}"
    );
}

#[test]
fn a_basisu_texture_without_a_fallback_is_drawn_as_its_factor() {
    // KHR_texture_basisu required, the normal texture's only image a KTX2 one: the file loads
    // with a warning naming the extension, the normal map is flat, and -v says why.
    let gltf = quad_gltf(None, true).replace(r#""indices": 3}"#, r#""indices": 3, "material": 0}"#);
    let tail = r#", "extensionsUsed": ["KHR_texture_basisu"], "extensionsRequired": ["KHR_texture_basisu"],
  "materials": [{"normalTexture": {"index": 0}}],
  "textures": [{"extensions": {"KHR_texture_basisu": {"source": 0}}}],
  "images": [{"uri": "normal.ktx2", "mimeType": "image/ktx2"}]}"#;
    let text = gltf.trim_end().strip_suffix('}').unwrap().to_string() + tail;
    let s = load_gltf(&write("basisu.gltf", &text)).unwrap();
    assert!(
        s.warnings.iter().any(|w| w.contains("KHR_texture_basisu")),
        "{:?}",
        s.warnings
    );
    assert!(
        s.report
            .iter()
            .any(|l| l.contains("normalTexture (texture 0) has no image")),
        "{:?}",
        s.report
    );
    let m = s.material.expect("the material");
    for n in &m.normal.texels {
        assert!((*n - Vec3::Z).length() < 0.01, "{n}");
    }
}

#[test]
fn a_samplers_wrap_modes_are_the_materials() {
    // wrapS CLAMP_TO_EDGE (33071), wrapT MIRRORED_REPEAT (33648); without a sampler, REPEAT.
    use crate::material::Wrap;
    let text = quad_with_texture(
        r#"{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}"#,
        [9, 9, 9],
    );
    let with = text.replace(
        r#""textures": [{"source": 0}]"#,
        r#""textures": [{"source": 0, "sampler": 0}], "samplers": [{"wrapS": 33071, "wrapT": 33648}]"#,
    );
    assert!(with != text, "the edit did not apply");
    let s = load_gltf(&write("wrap.gltf", &with)).unwrap();
    assert_eq!(
        s.material.unwrap().surface.wrap,
        [Wrap::Clamp, Wrap::Mirror]
    );
    assert!(
        s.report
            .iter()
            .any(|l| l.contains("wrapped Clamp × Mirror")),
        "{:?}",
        s.report
    );
    let s = load_gltf(&write("nowrap.gltf", &text)).unwrap();
    assert_eq!(s.material.unwrap().surface.wrap, [Wrap::Repeat; 2]);
}

/// `quad_gltf` whose node draws the quad `n` times (EXT_mesh_gpu_instancing): instance `i`
/// moved by (3i, 0, 0), and turned 90° about +Z when `rotate`. The instances' data is a second
/// buffer, with views 4 and 5 and accessors 4 and 5 after the quad's.
fn instanced_quad(n: usize, rotate: bool) -> String {
    let mut bytes = Vec::new();
    for i in 0..n {
        for c in [3.0 * i as f32, 0.0, 0.0] {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    let q = glam::Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    for _ in 0..n {
        for c in q.to_array() {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    let rotation = if rotate { r#", "ROTATION": 5"# } else { "" };
    quad_gltf(None, true)
        .replace(
            r#""nodes": [{"mesh": 0}]"#,
            &format!(
                r#""nodes": [{{"mesh": 0, "extensions": {{"EXT_mesh_gpu_instancing": {{"attributes": {{"TRANSLATION": 4{rotation}}}}}}}}}],
  "extensionsUsed": ["EXT_mesh_gpu_instancing"]"#
            ),
        )
        .replacen(
            r#""}],
  "bufferViews""#,
            &format!(
                r#""}}, {{"byteLength": {}, "uri": "data:application/octet-stream;base64,{}"}}],
  "bufferViews""#,
                bytes.len(),
                base64_encode(&bytes)
            ),
            1,
        )
        .replacen(
            r#""byteLength": 12}],"#,
            &format!(
                r#""byteLength": 12}}, {{"buffer": 1, "byteOffset": 0, "byteLength": {}}}, {{"buffer": 1, "byteOffset": {}, "byteLength": {}}}],"#,
                12 * n,
                12 * n,
                16 * n
            ),
            1,
        )
        .replacen(
            r#""type": "SCALAR"}]}"#,
            &format!(
                r#""type": "SCALAR"}}, {{"bufferView": 4, "componentType": 5126, "count": {n}, "type": "VEC3"}}, {{"bufferView": 5, "componentType": 5126, "count": {n}, "type": "VEC4"}}]}}"#
            ),
            1,
        )
}

#[test]
fn gpu_instancing_copies_the_mesh_under_each_instances_transform() {
    let text = instanced_quad(3, false);
    let s = load_gltf(&write("instanced.gltf", &text)).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.mesh.triangle_count(), 6);
    let max_x = s
        .mesh
        .positions
        .iter()
        .map(|p| p.x)
        .fold(f32::MIN, f32::max);
    assert!(
        (max_x - 7.0).abs() < 1e-5,
        "the third copy ends at x = 6 + 1: {max_x}"
    );
    assert!(
        s.report.iter().any(|l| l.contains("3 instances")),
        "{:?}",
        s.report
    );
    // Turned 90° about +Z: the quad's +Z normal stays, its +X edge becomes +Y.
    let s = load_gltf(&write("instanced-rot.gltf", &instanced_quad(2, true))).unwrap();
    for n in &s.mesh.normals {
        assert!((*n - Vec3::Z).length() < 1e-5, "{n}");
    }
    let second: Vec<Vec3> = s.mesh.positions[4..].to_vec();
    assert!(
        second.iter().all(|p| (p.x - 3.0).abs() <= 1.0 + 1e-5),
        "{second:?}"
    );
    // Copies are counted before anything is copied: a million of a million-vertex mesh is
    // 80 TB, which no budget holds (and the count saturates rather than wraps).
    assert_eq!(
        super::instancing::copies_bytes(1_000_000, 1_000_000),
        80_000_000_000_000
    );
    assert_eq!(super::instancing::copies_bytes(u64::MAX, 2), u64::MAX);
}

#[test]
fn the_materials_images_are_counted_together_against_the_budget() {
    // Each read alone might fit; a hundred 65535² maps together fit no budget, and the error
    // names the largest. One image is left to its own check.
    let many: Vec<(usize, u32, u32)> = (0..100).map(|i| (i, 65535, 65535 - i as u32)).collect();
    let e = super::check_images_budget(Path::new("many.gltf"), &many)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("many.gltf") && e.contains("100 images") && e.contains("image 0 (65535×65535)"),
        "{e}"
    );
    assert!(e.contains("--max-memory"), "{e}");
    assert!(super::check_images_budget(Path::new("one.gltf"), &many[..1]).is_ok());
    assert!(super::check_images_budget(Path::new("few.gltf"), &[(0, 64, 64), (1, 64, 64)]).is_ok());
}
