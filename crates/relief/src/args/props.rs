//! `--add` objects (props): their specs, shapes and materials.

use super::*;
use anyhow::Result;
use glam::{Mat4, Vec3};
use relief_core::material::{MaterialFiles, NormalAlpha};
use relief_core::procedural::Builtin;
use relief_core::{tangent, Material, Mesh, NormalY, TangentMethod};
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// `--add SHAPE[:RRGGBB|:MATERIAL|:DIR][@X,Y,Z][*SCALE]`: an object placed in the scene beside the mesh
/// (a cube pushed into the floor shows where `--depth-offset` puts the relief).
#[derive(Clone, Debug, PartialEq)]
pub struct PropSpec {
    pub shape: PropShape,
    /// sRGB albedo of a plain object. `None`: a mesh file keeps its own materials (a glTF's,
    /// an OBJ's MTL textures), a built-in shape is [`DEFAULT_PROP_COLOR`].
    pub color: Option<[u8; 3]>,
    /// A built-in material instead (`SHAPE:NAME`), at [`PROP_BUILTIN_SIZE`]² texels: relief
    /// on the object, traced like the mesh's.
    pub builtin: Option<Builtin>,
    /// A texture-set folder instead (`SHAPE:DIR`), its roles guessed from file names as for
    /// `--material`: relief on the object from its height map, traced like the mesh's.
    pub folder: Option<PathBuf>,
    pub position: Vec3,
    pub scale: f32,
}

/// What a prop is: a built-in shape, or a mesh file (with its materials unless a colour is given).
#[derive(Clone, Debug, PartialEq)]
pub enum PropShape {
    Builtin(Shape),
    /// An OBJ or glTF file.
    File(PathBuf),
}

impl PropShape {
    pub fn name(&self) -> String {
        match self {
            PropShape::Builtin(s) => s.name().to_string(),
            PropShape::File(p) => p.display().to_string(),
        }
    }

    /// Its mesh, validated, with MikkTSpace tangents. Without `require_uvs` a file may lack
    /// texture coordinates (an object drawn in a plain colour needs none).
    pub fn mesh(&self, require_uvs: bool) -> Result<Mesh> {
        let mut mesh = match self {
            PropShape::Builtin(s) => s.mesh(),
            PropShape::File(p) => match MeshSpec::from_str(&p.to_string_lossy()) {
                Ok(MeshSpec::Obj(p)) => relief_core::obj::load_obj_with(&p, require_uvs)?,
                Ok(MeshSpec::Gltf(p)) => {
                    // The geometry alone: its materials' images are not read.
                    let load = relief_core::gltf_file::GltfLoad {
                        require_uvs,
                        materials: false,
                    };
                    relief_core::gltf_file::load_gltf_with(&p, load)?.mesh
                }
                _ => unreachable!("parsed as a mesh file"),
            },
        };
        mesh.validate(&self.name())?;
        tangent::generate(&mut mesh, TangentMethod::MikkTSpace);
        Ok(mesh)
    }
}

/// The built-in shapes a prop can be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    Quad,
    Cube,
    Sphere,
    Torus,
}

impl Shape {
    pub fn name(self) -> &'static str {
        match self {
            Shape::Quad => "quad",
            Shape::Cube => "cube",
            Shape::Sphere => "sphere",
            Shape::Torus => "torus",
        }
    }

    /// Its mesh, as `--mesh` makes it (without tangents).
    pub fn mesh(self) -> Mesh {
        match self {
            Shape::Quad => Mesh::quad(),
            Shape::Cube => Mesh::cube(),
            Shape::Sphere => Mesh::sphere(64, 32),
            Shape::Torus => Mesh::torus(1.0, 0.4, 96, 48),
        }
    }
}

/// The map size of a prop's built-in material (`--add cube:steps`): a quarter of `--builtin`'s
/// on each side, since an object covers a part of the view.
pub const PROP_BUILTIN_SIZE: u32 = 256;
/// The scene's GGX (roughness, metallic) defaults, for a material that gives one of its own
/// factors and not the other (an MTL's `Pr` without `Pm`); `--roughness` and `--metallic`
/// replace a material's factors when given.
pub(super) const SCENE_PBR_FACTORS: [f32; 2] = [relief_render::DEFAULT_ROUGHNESS, 0.0];

/// A plain prop's default colour (sRGB): a light grey.
pub const DEFAULT_PROP_COLOR: [u8; 3] = [200, 200, 200];

/// A material of one sRGB colour, with a flat normal and height (every technique draws it as
/// its polygons): a plain prop's, and glTF's default material (white).
pub(super) fn plain_material([r, g, b]: [u8; 3]) -> Material {
    Material::constant([r, g, b, 255], Vec3::Z)
}
/// glTF's default material, for a primitive without one (glTF 2.0 §3.9.1): white, no maps,
/// metallic and roughness factors 1 (a rough metal under `--brdf ggx`, as engines draw it),
/// opaque and single-sided.
pub(super) fn gltf_default_material() -> Material {
    Material {
        pbr_factors: Some([1.0, 1.0]),
        surface: relief_core::SurfaceMode {
            double_sided: false,
            ..Default::default()
        },
        ..plain_material([255; 3])
    }
}
/// A prop's default size: a quarter of its shape's own (a cube 0.5 wide on the 2-wide quad).
pub const DEFAULT_PROP_SCALE: f32 = 0.25;
/// The most props `--add` takes.
pub const MAX_PROPS: usize = 16;

impl PropSpec {
    /// Model → world: scaled about its centre, then moved to its position.
    pub fn model(&self) -> Mat4 {
        Mat4::from_translation(self.position) * Mat4::from_scale(Vec3::splat(self.scale))
    }

    /// What it draws, ready to upload: one part, or one per material of a mesh file that keeps
    /// its own (`index`: its place among the --add objects, for names and messages). Maps are
    /// read at `height_scale` (a height map alone derives its normals for it), a texture-set
    /// folder's normal map in the `normal_y` convention (`--normal-y`, as `--material`'s),
    /// a mesh file's own in OpenGL's (glTF's).
    /// `strict`: a glTF requiring an extension relief lacks is refused (else drawn with a
    /// warning on stderr), as for the mesh.
    pub fn parts(
        &self,
        index: usize,
        height_scale: f32,
        normal_y: NormalY,
        strict: bool,
    ) -> Result<Vec<Prop>> {
        let label = format!("--add {} ({})", index + 1, self.shape.name());
        let model = self.model();
        let part = |mesh: Mesh, mut material: Material, what: Option<&str>| {
            material.name = match what {
                Some(w) => format!("{label}, {w}"),
                None => label.clone(),
            };
            Prop {
                name: material.name.clone(),
                mesh,
                material,
                model,
            }
        };
        if let Some(b) = self.builtin {
            let material = BuiltinSpec(b, PROP_BUILTIN_SIZE).material(height_scale);
            return Ok(vec![part(self.shape.mesh(true)?, material, Some(b.name()))]);
        }
        if let Some(dir) = &self.folder {
            let wrap = |e: relief_core::CoreError| anyhow::Error::from(e).context(label.clone());
            let (maps, _) = relief_core::material::maps_in_dir(dir).map_err(wrap)?;
            let files = MaterialFiles {
                albedo: maps.albedo.as_deref(),
                normal: maps.normal.as_deref(),
                height: maps.height.as_deref(),
                occlusion: maps.occlusion.as_deref(),
                roughness: maps.roughness.as_deref(),
                metallic: maps.metallic.as_deref(),
                emissive: maps.emissive.as_deref(),
                normal_y,
                invert_height: false,
                normal_alpha: NormalAlpha::Auto,
            };
            let material = Material::from_files(&files, height_scale).map_err(wrap)?;
            let what = dir.display().to_string();
            return Ok(vec![part(self.shape.mesh(true)?, material, Some(&what))]);
        }
        let file = match (&self.shape, self.color) {
            (PropShape::File(p), None) => p,
            _ => {
                let plain = plain_material(self.color.unwrap_or(DEFAULT_PROP_COLOR));
                return Ok(vec![part(self.shape.mesh(false)?, plain, None)]);
            }
        };
        // Messages name the object and, where reading its materials failed, say how to draw
        // it without them (a missing file is only that).
        let own = |e: relief_core::CoreError| -> anyhow::Error {
            if matches!(e, relief_core::CoreError::NotFound { .. }) {
                return e.into();
            }
            anyhow::Error::from(e).context(format!(
                "{label} (to draw its geometry alone, without its materials, give it a colour: \
                 {}:RRGGBB)",
                file.display()
            ))
        };
        match MeshSpec::from_str(&file.to_string_lossy()) {
            Ok(MeshSpec::Gltf(p)) => {
                // A primitive without UVs is drawn in its material's factors.
                let load = relief_core::gltf_file::GltfLoad {
                    require_uvs: false,
                    materials: true,
                };
                let g = relief_core::gltf_file::load_gltf_with(&p, load).map_err(own)?;
                for w in &g.warnings {
                    if strict {
                        anyhow::bail!(
                            "{label}: {w}; --strict refuses a file drawn without what it requires"
                        );
                    }
                    eprintln!("warning: {label}: {w}");
                }
                let count = g.groups.len();
                let mut parts = Vec::with_capacity(count);
                for (i, group) in g.groups.into_iter().enumerate() {
                    let mut mesh = group.mesh;
                    let what = (count > 1).then(|| format!("material {} of {count}", i + 1));
                    let name = what
                        .as_ref()
                        .map_or(label.clone(), |w| format!("{label}, {w}"));
                    mesh.validate(&name)?;
                    // Supplied tangents as given (glTF 2.0 §3.7.2.1), else MikkTSpace.
                    if mesh.tangents.is_none() {
                        tangent::generate(&mut mesh, TangentMethod::MikkTSpace);
                    }
                    // glTF's default material: white, no maps.
                    let material = group.material.unwrap_or_else(gltf_default_material);
                    parts.push(part(mesh, material, what.as_deref()));
                }
                Ok(parts)
            }
            Ok(MeshSpec::Obj(p)) => {
                let own_mtl = relief_core::obj::mtl_textures(&p).map_err(own)?;
                let mtl = &own_mtl.sources;
                let textured = mtl.albedo.is_some() || mtl.normal.is_some() || mtl.height.is_some();
                let mesh = self.shape.mesh(textured)?;
                let material = if !textured {
                    plain_material(DEFAULT_PROP_COLOR)
                } else {
                    let files = MaterialFiles {
                        albedo: mtl.albedo.as_deref(),
                        normal: mtl.normal.as_deref(),
                        height: mtl.height.as_deref(),
                        occlusion: None,
                        roughness: mtl.roughness.as_deref(),
                        metallic: mtl.metallic.as_deref(),
                        emissive: mtl.emissive.as_deref(),
                        normal_y: NormalY::Up,
                        invert_height: false,
                        normal_alpha: NormalAlpha::Auto,
                    };
                    let mut m = Material::from_files(&files, height_scale).map_err(own)?;
                    m.pbr_factors = own_mtl.pbr_factors(SCENE_PBR_FACTORS);
                    own_mtl.apply_emission(&mut m);
                    m
                };
                Ok(vec![part(mesh, material, None)])
            }
            _ => unreachable!("parsed as a mesh file"),
        }
    }
}

impl FromStr for PropSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (rest, scale) = match s.rsplit_once('*') {
            Some((r, k)) => (
                r,
                k.parse::<f32>()
                    .ok()
                    .filter(|k| k.is_finite() && *k > 0.0 && *k <= 1000.0)
                    .ok_or_else(|| {
                        format!("prop `{s}`: scale `{k}` is not a number in (0, 1000]")
                    })?,
            ),
            None => (s, DEFAULT_PROP_SCALE),
        };
        let (rest, position) = match rest.split_once('@') {
            Some((r, p)) => (
                r,
                p.parse::<V3>().map_err(|e| format!("prop `{s}`: {e}"))?.0,
            ),
            None => (rest, Vec3::ZERO),
        };
        let builtin = |name: &str| {
            [Shape::Quad, Shape::Cube, Shape::Sphere, Shape::Torus]
                .into_iter()
                .find(|b| b.name() == name)
        };
        // The colour or material follows the shape: after a built-in shape's name its first
        // `:`, after a mesh file the `:` that ends its extension (a path may hold others:
        // `C:\models\rock.obj:C:\textures\rock`).
        let (shape, spec) = match rest.split_once(':') {
            Some((shape, spec)) if builtin(shape).is_some() => (shape, Some(spec)),
            _ => {
                let lower = rest.to_ascii_lowercase();
                [".obj:", ".gltf:", ".glb:"]
                    .iter()
                    .filter_map(|ext| lower.find(ext).map(|i| i + ext.len() - 1))
                    .min()
                    .map_or((rest, None), |i| (&rest[..i], Some(&rest[i + 1..])))
            }
        };
        let (mut color, mut material, mut folder) = (None, None, None);
        match spec {
            None => {}
            Some(c) if c.parse::<Builtin>().is_ok() => material = c.parse().ok(),
            // Kept as sRGB bytes: the prop's albedo texture is sRGB, as every colour map.
            Some(c) if parse_hex_bytes(c, "").is_ok() => color = parse_hex_bytes(c, "").ok(),
            Some(c) if Path::new(c).is_dir() => folder = Some(PathBuf::from(c)),
            Some(c) => {
                return Err(format!(
                    "prop `{s}`: `{c}` is neither an RRGGBB colour, a built-in material \
                     (bricks, steps, dunes, noise) nor a texture-set folder"
                ))
            }
        }
        let shape = match (builtin(shape), MeshSpec::from_str(shape)) {
            (Some(b), _) => PropShape::Builtin(b),
            (None, Ok(MeshSpec::Obj(p) | MeshSpec::Gltf(p))) => PropShape::File(p),
            _ => {
                return Err(format!(
                    "prop `{s}`: unknown shape `{shape}` (expected cube, sphere, torus, quad, \
                     PATH.obj, PATH.gltf or PATH.glb)"
                ))
            }
        };
        Ok(PropSpec {
            shape,
            color,
            builtin: material,
            folder,
            position,
            scale,
        })
    }
}

/// One `--add` object, ready to upload.
#[derive(Clone)]
pub struct Prop {
    pub name: String,
    pub mesh: Mesh,
    pub material: Material,
    pub model: Mat4,
}

/// One line on an `--add` object's part for `-v` and the viewer's panel: its name and maps.
pub fn prop_summary(p: &Prop) -> String {
    let m = &p.material;
    let (aw, ah) = m.albedo.dimensions();
    let flat = m.height.data.windows(2).all(|w| w[0] == w[1]);
    let height = if flat {
        "no relief".to_string()
    } else {
        format!("{}×{} height map", m.height.width, m.height.height)
    };
    let occlusion = if m.occlusion.is_some() {
        ", an occlusion map"
    } else {
        ""
    };
    let pbr = match (&m.roughness, &m.metallic) {
        (Some(_), Some(_)) => ", roughness and metallic maps",
        (Some(_), None) => ", a roughness map",
        (None, Some(_)) => ", a metallic map",
        (None, None) => "",
    };
    format!(
        "{}: {aw}×{ah} albedo, {}×{} normal map, {height}{occlusion}{pbr}; {} triangle{}",
        p.name,
        m.normal.width,
        m.normal.height,
        p.mesh.triangle_count(),
        if p.mesh.triangle_count() == 1 {
            ""
        } else {
            "s"
        }
    )
}
