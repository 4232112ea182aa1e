//! Wavefront OBJ meshes through `tobj`.

use crate::error::{CoreError, Result};
use crate::material::MaterialSources;
use crate::mesh::Mesh;
use glam::{Vec2, Vec3};
use std::path::{Path, PathBuf};

/// Loads every object of an OBJ file into one mesh. Faces are triangulated; OBJ's bottom-left UV
/// origin is flipped to our top-left one. Normals are computed (area-weighted, smooth) when the
/// file has none; a file without UVs is refused, because normal mapping needs them.
pub fn load_obj(path: &Path) -> Result<Mesh> {
    load_obj_with(path, true)
}

/// [`load_obj`], and with `require_uvs` false an object without texture coordinates gets
/// zeros (an object drawn in a plain colour needs none; its tangents are then a fallback
/// frame).
pub fn load_obj_with(path: &Path, require_uvs: bool) -> Result<Mesh> {
    if !path.exists() {
        return Err(CoreError::NotFound {
            path: path.to_owned(),
        });
    }
    let bad = |reason: String| CoreError::BadMesh {
        path: path.to_owned(),
        reason,
    };
    scan_obj(path)?;
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // The geometry alone: the MTL library is read by mtl_textures, which checks it first
    // (tobj panics on some malformed colour lines), so tobj is given no material loader.
    let file = std::fs::File::open(path).map_err(|source| CoreError::Io {
        path: path.to_owned(),
        source,
    })?;
    let (models, _materials) =
        tobj::load_obj_buf(&mut std::io::BufReader::new(file), &opts, |_| {
            Ok(Default::default())
        })
        .map_err(|e| bad(format!("not a valid OBJ file ({e})")))?;
    mesh_from_models(path, &models, require_uvs)
}

/// The longest line relief reads from an OBJ or MTL file: 4 MiB, room for a face of
/// [`MAX_FACE_VERTICES`] corners with 7-digit indices (tobj holds a line whole).
pub const MAX_LINE_BYTES: usize = 4 << 20;

/// The most corners an OBJ face may have (it is triangulated as a fan; real polygons have a
/// handful).
pub const MAX_FACE_VERTICES: usize = 65_536;

/// Bytes of memory a byte of OBJ text may become as relief's mesh, at most: a face line of
/// about 20 bytes becomes three corners of 64-byte vertices and their indices.
pub const MESH_BYTES_PER_OBJ_BYTE: u64 = 16;

/// The largest MTL file read (a real one is a few KiB).
pub const MAX_MTL_BYTES: u64 = 64 << 20;

/// Reads an OBJ or MTL file's lines one by one, within [`MAX_LINE_BYTES`], calling `line` with
/// each (its number from 1, and its text, lossily UTF-8); an I/O error or a longer line is an
/// error naming the file and the line.
fn for_each_line(path: &Path, mut line: impl FnMut(usize, &str) -> Result<()>) -> Result<()> {
    use std::io::{BufRead, Read};
    let io = |source| CoreError::Io {
        path: path.to_owned(),
        source,
    };
    let mut reader = std::io::BufReader::new(std::fs::File::open(path).map_err(io)?);
    let mut buf = Vec::new();
    for n in 1.. {
        buf.clear();
        let read = (&mut reader)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut buf)
            .map_err(io)?;
        if read == 0 {
            break;
        }
        if buf.len() > MAX_LINE_BYTES {
            return Err(CoreError::BadMesh {
                path: path.to_owned(),
                reason: format!(
                    "line {n} is longer than {} MiB (relief reads lines of up to that)",
                    MAX_LINE_BYTES >> 20
                ),
            });
        }
        line(n, &String::from_utf8_lossy(&buf))?;
    }
    Ok(())
}

/// Checks an OBJ before it is parsed: its size against the memory budget
/// ([`MESH_BYTES_PER_OBJ_BYTE`]), its lines' lengths and its faces' corners
/// ([`MAX_FACE_VERTICES`]); returns the material libraries it names (`mtllib`).
fn scan_obj(path: &Path) -> Result<Vec<String>> {
    let len = std::fs::metadata(path)
        .map_err(|source| CoreError::Io {
            path: path.to_owned(),
            source,
        })?
        .len();
    let need = len.saturating_mul(MESH_BYTES_PER_OBJ_BYTE);
    let budget = crate::image_io::memory_budget();
    if need > budget {
        return Err(CoreError::BadMesh {
            path: path.to_owned(),
            reason: format!(
                "{:.0} MiB of OBJ may take about {:.1} GiB as a mesh, over the memory budget of \
                {:.1} GiB; raise --max-memory, or split the file",
                len as f64 / (1u64 << 20) as f64,
                need as f64 / (1u64 << 30) as f64,
                budget as f64 / (1u64 << 30) as f64
            ),
        });
    }
    let mut libs = Vec::new();
    for_each_line(path, |n, line| {
        let mut words = line.split_ascii_whitespace();
        match words.next() {
            Some("f") => {
                let corners = words.count();
                if corners > MAX_FACE_VERTICES {
                    return Err(CoreError::BadMesh {
                        path: path.to_owned(),
                        reason: format!(
                            "line {n}: a face of {corners} corners (at most \
                             {MAX_FACE_VERTICES})"
                        ),
                    });
                }
            }
            // The rest of the line, spaces and all (as before: names with spaces occur).
            Some("mtllib") => libs.push(line.trim()["mtllib".len()..].trim().to_owned()),
            _ => {}
        }
        Ok(())
    })?;
    Ok(libs)
}

/// What an OBJ's MTL library gives its first textured material: the texture files, and the
/// PBR extension's scalar roughness and metalness.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlMaterial {
    /// The files its maps come from.
    pub sources: MaterialSources,
    /// `Pr` and `Pm` (GGX's roughness and metallic factors), each `None` where the material
    /// does not give it. A map (`map_Pr`, `map_Pm`) replaces its scalar, as in Blender's
    /// importer, so where one is named its factor is 1 (relief's maps multiply their factors).
    pub factors: [Option<f32>; 2],
    /// `Ke`, the emitted colour (linear RGB), which multiplies `map_Ke`'s
    /// ([`MaterialSources::emissive`]); `None` where not given.
    pub emissive: Option<[f32; 3]>,
}

impl MtlMaterial {
    /// The material's own GGX factors ([`crate::Material::pbr_factors`]), where it gives
    /// either, the other from `fallback` (the scene's); `None` where it gives neither.
    pub fn pbr_factors(&self, fallback: [f32; 2]) -> Option<[f32; 2]> {
        let [r, m] = self.factors;
        (r.is_some() || m.is_some()).then(|| [r.unwrap_or(fallback[0]), m.unwrap_or(fallback[1])])
    }

    /// Puts its `Ke` on `material` (loaded from [`MtlMaterial::sources`], `map_Ke` with factor
    /// 1): the map's factor, or a colour of its own without one; black or absent, none.
    pub fn apply_emission(&self, material: &mut crate::Material) {
        let Some(ke) = self.emissive else { return };
        match &mut material.emission {
            Some(e) => e.factor = ke,
            None => {
                material.emission =
                    ke.iter()
                        .any(|&c| c > 0.0)
                        .then_some(crate::material::Emission {
                            map: None,
                            factor: ke,
                        })
            }
        }
    }
}

/// The texture files the OBJ's MTL library names for its first textured material: `map_Kd` as
/// albedo, `map_Bump` / `bump` / `norm` as the normal map, `disp` as the height map (and the
/// PBR extension's `map_Pr` and `map_Pm` as GGX's roughness and metalness maps, `Pr` and `Pm`
/// as their factors), each file resolved from the MTL's folder. Empty when the OBJ has no MTL
/// or no textures; a texture that is named but missing, or a `Pr`/`Pm` that is not a number in
/// 0..=1, is an error naming the MTL.
pub fn mtl_textures(path: &Path) -> Result<MtlMaterial> {
    let obj_dir = path.parent().unwrap_or(Path::new("."));
    for lib in scan_obj(path)? {
        let mtl = obj_dir.join(&lib);
        // tobj says only "open file failed": the OS's reason comes from opening it here.
        let unreadable = |reason: String| CoreError::BadMesh {
            path: path.to_owned(),
            reason: format!(
                "its material library {} cannot be read ({reason}); fix the mtllib line, or \
                 give every map with --albedo, --normal and --height",
                mtl.display()
            ),
        };
        let size = std::fs::metadata(&mtl)
            .map_err(|e| unreadable(e.to_string()))?
            .len();
        if size > MAX_MTL_BYTES {
            return Err(unreadable(format!(
                "{:.0} MiB, over the {} MiB an MTL may be",
                size as f64 / (1u64 << 20) as f64,
                MAX_MTL_BYTES >> 20
            )));
        }
        let text = std::fs::read_to_string(&mtl).map_err(|e| unreadable(e.to_string()))?;
        // tobj panics on a colour of fewer than three numbers (tobj 4.0.5's parse_float3
        // unwraps): such lines are refused here first, naming the line.
        for (n, line) in text.lines().enumerate() {
            let mut words = line.split_whitespace();
            if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next() {
                if words.take(3).filter(|w| w.parse::<f32>().is_ok()).count() < 3 {
                    return Err(CoreError::BadMesh {
                        path: mtl.clone(),
                        reason: format!(
                            "line {}: `{}`: {key} needs three numbers (r g b)",
                            n + 1,
                            line.trim()
                        ),
                    });
                }
            }
        }
        let (materials, _) = tobj::load_mtl(&mtl).map_err(|e| unreadable(e.to_string()))?;
        let mtl_dir = mtl.parent().unwrap_or(obj_dir).to_path_buf();
        // Options such as `-bm 1.0` come before the file name, which is the last word.
        let file = |v: &Option<String>| -> Result<Option<PathBuf>> {
            let Some(v) = v else { return Ok(None) };
            let Some(name) = v.split_whitespace().last() else {
                return Ok(None);
            };
            let p = mtl_dir.join(name);
            if !p.exists() {
                return Err(CoreError::BadMesh {
                    path: mtl.clone(),
                    reason: format!("names texture {} which does not exist", p.display()),
                });
            }
            Ok(Some(p))
        };
        for m in &materials {
            let sources = MaterialSources {
                albedo: file(&m.diffuse_texture)?,
                normal: file(
                    &m.normal_texture
                        .clone()
                        .or_else(|| m.unknown_param.get("norm").cloned()),
                )?,
                height: file(&m.unknown_param.get("disp").cloned())?,
                // The MTL's PBR extension (as Blender writes it): GGX's roughness and
                // metalness maps, read from green and blue (a grayscale map's grey).
                roughness: file(&m.unknown_param.get("map_Pr").cloned())?,
                metallic: file(&m.unknown_param.get("map_Pm").cloned())?,
                emissive: file(&m.unknown_param.get("map_Ke").cloned())?,
                ..Default::default()
            };
            if sources.albedo.is_some() || sources.normal.is_some() || sources.height.is_some() {
                let factor = |key: &str, map: &Option<PathBuf>| -> Result<Option<f32>> {
                    if map.is_some() {
                        return Ok(Some(1.0));
                    }
                    let Some(v) = m.unknown_param.get(key) else {
                        return Ok(None);
                    };
                    v.trim()
                        .parse::<f32>()
                        .ok()
                        .filter(|x| (0.0..=1.0).contains(x))
                        .map(Some)
                        .ok_or_else(|| CoreError::BadMesh {
                            path: mtl.clone(),
                            reason: format!(
                                "material '{}' has {key} `{v}`, not a number in 0..=1",
                                m.name
                            ),
                        })
                };
                let factors = [
                    factor("Pr", &sources.roughness)?,
                    factor("Pm", &sources.metallic)?,
                ];
                // tobj reads Ke (three numbers, or the library is refused as unreadable).
                let emissive = match m.emissive {
                    Some(c) if c.iter().any(|x| !x.is_finite() || *x < 0.0) => {
                        return Err(CoreError::BadMesh {
                            path: mtl.clone(),
                            reason: format!(
                                "material '{}' has Ke {c:?}, not three numbers of at least 0",
                                m.name
                            ),
                        })
                    }
                    c => c,
                };
                return Ok(MtlMaterial {
                    sources,
                    factors,
                    emissive,
                });
            }
        }
    }
    Ok(MtlMaterial::default())
}

fn mesh_from_models(path: &Path, models: &[tobj::Model], require_uvs: bool) -> Result<Mesh> {
    let bad = |reason: String| CoreError::BadMesh {
        path: path.to_owned(),
        reason,
    };
    let mut mesh = Mesh::default();
    let mut missing_normals = false;
    for model in models {
        let m = &model.mesh;
        let n = m.positions.len() / 3;
        if n == 0 {
            continue;
        }
        let uvs = m.texcoords.len() / 2 == n;
        if !uvs && require_uvs {
            return Err(bad(format!(
                "object '{}' has no texture coordinates (vt); normal mapping needs UVs",
                model.name
            )));
        }
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        if uvs {
            mesh.uvs.extend(
                m.texcoords
                    .chunks_exact(2)
                    .map(|t| Vec2::new(t[0], 1.0 - t[1])),
            );
        } else {
            mesh.uvs.extend(std::iter::repeat_n(Vec2::ZERO, n));
        }
        if m.normals.len() / 3 == n {
            mesh.normals.extend(m.normals.chunks_exact(3).map(|v| {
                Vec3::new(v[0], v[1], v[2])
                    .try_normalize()
                    .unwrap_or(Vec3::Z)
            }));
        } else {
            missing_normals = true;
            mesh.normals.extend(std::iter::repeat_n(Vec3::Z, n));
        }
        mesh.indices.extend(m.indices.iter().map(|i| i + base));
    }
    if mesh.indices.is_empty() {
        return Err(bad("contains no faces".into()));
    }
    if missing_normals {
        mesh.compute_smooth_normals();
    }
    mesh.validate(&path.display().to_string())?;
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("relief-obj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn loads_a_quad_flips_v_and_computes_normals() {
        let p = write(
            "q.obj",
            "v -1 0 1\nv 1 0 1\nv 1 0 -1\nv -1 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n",
        );
        let m = load_obj(&p).unwrap();
        assert_eq!(m.triangle_count(), 2);
        assert!(m.normals.iter().all(|n| (*n - Vec3::Y).length() < 1e-6));
        // vt (0,0) is the bottom-left in OBJ, i.e. v = 1 for us; it sits at z = +1 (near side).
        let i = m
            .positions
            .iter()
            .position(|p| *p == Vec3::new(-1.0, 0.0, 1.0))
            .unwrap();
        assert_eq!(m.uvs[i], Vec2::new(0.0, 1.0));
    }

    #[test]
    fn mtl_textures_resolve_from_the_mtl_folder() {
        let dir = std::env::temp_dir().join(format!("relief-mtl-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("mat/tex")).unwrap();
        for f in ["a.png", "n.png", "h.png", "r.png", "m.png"] {
            std::fs::write(dir.join("mat/tex").join(f), b"x").unwrap();
        }
        std::fs::write(
            dir.join("mat/m.mtl"),
            "newmtl plain\nKd 1 1 1\nnewmtl wall\nmap_Kd tex/a.png\nmap_Bump -bm 1.0 tex/n.png\ndisp tex/h.png\nmap_Pr tex/r.png\nmap_Pm tex/m.png\n",
        )
        .unwrap();
        let obj = dir.join("o.obj");
        std::fs::write(&obj, "mtllib mat/m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl wall\nf 1/1 2/2 3/3\n").unwrap();
        let mtl = mtl_textures(&obj).unwrap();
        let s = mtl.sources.clone();
        assert_eq!(s.albedo.unwrap(), dir.join("mat/tex/a.png"));
        assert_eq!(s.normal.unwrap(), dir.join("mat/tex/n.png"));
        assert_eq!(s.height.unwrap(), dir.join("mat/tex/h.png"));
        // The PBR extension's roughness and metalness maps, which replace their scalars.
        assert_eq!(s.roughness.unwrap(), dir.join("mat/tex/r.png"));
        assert_eq!(s.metallic.unwrap(), dir.join("mat/tex/m.png"));
        assert_eq!(mtl.pbr_factors([0.5, 0.0]), Some([1.0, 1.0]));
        // A missing texture names the MTL and the file.
        std::fs::remove_file(dir.join("mat/tex/n.png")).unwrap();
        let e = mtl_textures(&obj).unwrap_err().to_string();
        assert!(e.contains("m.mtl") && e.contains("n.png"), "{e}");
        // A missing library names the OBJ, the library and why (tobj alone says neither).
        std::fs::remove_file(dir.join("mat/m.mtl")).unwrap();
        let e = mtl_textures(&obj).unwrap_err().to_string();
        assert!(
            e.contains("o.obj") && e.contains("m.mtl") && e.contains("No such file"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn mtl_scalar_roughness_and_metalness_are_the_materials_factors() {
        let dir = std::env::temp_dir().join(format!("relief-mtl-pr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.png"), b"x").unwrap();
        let obj = dir.join("o.obj");
        std::fs::write(&obj, "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl wall\nf 1/1 2/2 3/3\n").unwrap();
        let mtl = |text: &str| {
            std::fs::write(dir.join("m.mtl"), text).unwrap();
            mtl_textures(&obj)
        };
        let m = mtl("newmtl wall\nmap_Kd a.png\nPr 0.3\nPm 0.8\n").unwrap();
        assert_eq!(m.factors, [Some(0.3), Some(0.8)]);
        assert_eq!(m.pbr_factors([0.5, 0.0]), Some([0.3, 0.8]));
        // One of them: the other is the scene's.
        let m = mtl("newmtl wall\nmap_Kd a.png\nPr 0.25\n").unwrap();
        assert_eq!(m.pbr_factors([0.5, 0.1]), Some([0.25, 0.1]));
        // Neither: the scene's own.
        let m = mtl("newmtl wall\nmap_Kd a.png\n").unwrap();
        assert_eq!(m.pbr_factors([0.5, 0.1]), None);
        // Ke: a map's factor, or a colour of its own; black, nothing.
        let m = mtl("newmtl wall\nmap_Kd a.png\nKe 0.5 1 2\n").unwrap();
        assert_eq!(m.emissive, Some([0.5, 1.0, 2.0]));
        let mut plain = crate::Material::constant([1, 2, 3, 255], glam::Vec3::Z);
        m.apply_emission(&mut plain);
        assert_eq!(
            plain.emission.as_ref().map(|e| e.factor),
            Some([0.5, 1.0, 2.0])
        );
        let m = mtl("newmtl wall\nmap_Kd a.png\nKe 0 0 0\n").unwrap();
        let mut plain = crate::Material::constant([1, 2, 3, 255], glam::Vec3::Z);
        m.apply_emission(&mut plain);
        assert_eq!(plain.emission, None);
        let m = mtl("newmtl wall\nmap_Kd a.png\nmap_Ke a.png\n").unwrap();
        assert_eq!(m.sources.emissive, Some(dir.join("a.png")));
        for bad in ["Ke 1 1", "Ke red", "Ke 1 -1 0", "Kd 0.5"] {
            let e = mtl(&format!("newmtl wall\nmap_Kd a.png\n{bad}\n"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("m.mtl") && e.contains(&bad[..2]), "{bad}: {e}");
        }
        for bad in ["Pr rough", "Pm 1.5", "Pr -0.1"] {
            let e = mtl(&format!("newmtl wall\nmap_Kd a.png\n{bad}\n"))
                .unwrap_err()
                .to_string();
            let key = &bad[..2];
            assert!(
                e.contains("m.mtl") && e.contains("wall") && e.contains(key) && e.contains("0..=1"),
                "{bad}: {e}"
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn refuses_missing_uvs_and_garbage() {
        let p = write("nouv.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        let e = load_obj(&p).unwrap_err().to_string();
        assert!(
            e.contains("nouv.obj") && e.contains("texture coordinates"),
            "{e}"
        );
        let p = write(
            "nan.obj",
            "v 0 0 0\nv nan 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
        );
        let e = load_obj(&p).unwrap_err().to_string();
        assert!(e.contains("nan.obj"), "{e}");
        let p = write("empty.obj", "# nothing\n");
        assert!(load_obj(&p).unwrap_err().to_string().contains("no faces"));
        let e = load_obj(Path::new("/nonexistent/x.obj"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not found"), "{e}");
    }

    #[test]
    fn long_lines_and_huge_faces_are_refused_naming_the_line() {
        let quad = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n";
        // A comment line one byte over the bound, and one exactly at it (newline included).
        let long = format!("{quad}# {}\nf 1/1 2/2 3/3\n", "x".repeat(MAX_LINE_BYTES));
        let e = load_obj(&write("long.obj", &long)).unwrap_err().to_string();
        assert!(e.contains("long.obj") && e.contains("line 7"), "{e}");
        let fits = format!("{quad}#{}\nf 1/1 2/2 3/3\n", "x".repeat(MAX_LINE_BYTES - 2));
        assert_eq!(
            load_obj(&write("fits.obj", &fits))
                .unwrap()
                .triangle_count(),
            1
        );
        // No newline at all: the bound holds for a file of one endless line too.
        let endless = "v".repeat(MAX_LINE_BYTES + 10);
        let e = load_obj(&write("endless.obj", &endless))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1"), "{e}");
        let corners = |n: usize| {
            let f: String = (0..n)
                .map(|i| format!(" {}/{}", i % 3 + 1, i % 3 + 1))
                .collect();
            format!("{quad}f{f}\n")
        };
        let e = load_obj(&write("huge.obj", &corners(MAX_FACE_VERTICES + 1)))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 7") && e.contains("65537 corners"), "{e}");
        let m = load_obj(&write("big.obj", &corners(MAX_FACE_VERTICES))).unwrap();
        assert_eq!(m.triangle_count(), MAX_FACE_VERTICES - 2);
    }
}
