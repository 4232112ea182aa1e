//! Scene options shared by `relief render` and (later) `relief view`, and the scene they build.

use anyhow::{bail, Result};
use clap::Args;
use glam::{Mat4, Vec2, Vec3};
use relief_core::material::{MaterialFiles, NormalAlpha};
use relief_core::procedural::Builtin;
use relief_core::{tangent, Material, Mesh, NormalY, TangentMethod};
use relief_render::{
    Backend, Brdf, Camera, DebugView, Light, Shading, Shadows, Technique, DEFAULT_EYE, DEFAULT_FOV,
    DEFAULT_LIGHT, DEFAULT_TARGET,
};
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// Which mesh to draw.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshSpec {
    Quad,
    Cube,
    Sphere,
    Torus,
    Obj(PathBuf),
    /// glTF 2.0, `.gltf` or `.glb`.
    Gltf(PathBuf),
}

impl FromStr for MeshSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "quad" => MeshSpec::Quad,
            "cube" => MeshSpec::Cube,
            "sphere" => MeshSpec::Sphere,
            "torus" => MeshSpec::Torus,
            p if p.to_ascii_lowercase().ends_with(".obj") => MeshSpec::Obj(PathBuf::from(p)),
            p if [".gltf", ".glb"]
                .iter()
                .any(|e| p.to_ascii_lowercase().ends_with(e)) =>
            {
                MeshSpec::Gltf(PathBuf::from(p))
            }
            other => {
                return Err(format!(
                    "unknown mesh `{other}` (expected quad, cube, sphere, torus, PATH.obj, \
                     PATH.gltf or PATH.glb)"
                ))
            }
        })
    }
}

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
/// `--ao-mode`: how height-field ambient occlusion is drawn ([`Shading::ao_baked`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AoMode {
    Exact,
    Baked,
}

impl FromStr for AoMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "exact" => Ok(AoMode::Exact),
            "baked" => Ok(AoMode::Baked),
            _ => Err(format!(
                "ambient occlusion mode `{s}` (expected exact or baked)"
            )),
        }
    }
}

/// The scene's GGX (roughness, metallic) defaults, for a material that gives one of its own
/// factors and not the other (an MTL's `Pr` without `Pm`); `--roughness` and `--metallic`
/// replace a material's factors when given.
const SCENE_PBR_FACTORS: [f32; 2] = [relief_render::DEFAULT_ROUGHNESS, 0.0];

/// A plain prop's default colour (sRGB): a light grey.
pub const DEFAULT_PROP_COLOR: [u8; 3] = [200, 200, 200];

/// A material of one sRGB colour, with a flat normal and height (every technique draws it as
/// its polygons): a plain prop's, and glTF's default material (white).
fn plain_material([r, g, b]: [u8; 3]) -> Material {
    Material::constant([r, g, b, 255], Vec3::Z)
}
/// glTF's default material, for a primitive without one (glTF 2.0 §3.9.1): white, no maps,
/// metallic and roughness factors 1 (a rough metal under `--brdf ggx`, as engines draw it).
fn gltf_default_material() -> Material {
    Material {
        pbr_factors: Some([1.0, 1.0]),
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
    pub fn parts(&self, index: usize, height_scale: f32, normal_y: NormalY) -> Result<Vec<Prop>> {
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
                // Untextured primitives need no UVs (textured ones are refused without).
                let load = relief_core::gltf_file::GltfLoad {
                    require_uvs: false,
                    materials: true,
                };
                let g = relief_core::gltf_file::load_gltf_with(&p, load).map_err(own)?;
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

/// `N[:DEG]`: `relief render --turntable`'s frames and motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Turntable {
    pub frames: u32,
    /// A swing of this many degrees side to side; `None`: a whole turn.
    pub swing: Option<f32>,
}

/// The most frames `--turntable` takes.
pub const MAX_TURNTABLE_FRAMES: u32 = 720;

impl Turntable {
    /// The camera of frame `k`: `camera` turned about the vertical through its target by a
    /// whole turn's `k / N`, or by `DEG / 2 · sin(2π k / N)` for a swing (so that either loops:
    /// frame N would be frame 0). Positive angles turn counter-clockwise seen from above
    /// (right-handed about +Y).
    pub fn camera(&self, camera: Camera, k: u32) -> Camera {
        let phase = k as f32 / self.frames as f32;
        let degrees = match self.swing {
            None => 360.0 * phase,
            Some(d) => 0.5 * d * (std::f32::consts::TAU * phase).sin(),
        };
        let turn = glam::Quat::from_rotation_y(degrees.to_radians());
        Camera {
            eye: camera.target + turn * (camera.eye - camera.target),
            ..camera
        }
    }
}

impl FromStr for Turntable {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (n, deg) = match s.split_once(':') {
            Some((n, d)) => (n, Some(d)),
            None => (s, None),
        };
        let frames = n
            .parse::<u32>()
            .ok()
            .filter(|n| (2..=MAX_TURNTABLE_FRAMES).contains(n))
            .ok_or_else(|| {
                format!("turntable `{s}`: `{n}` is not a frame count in 2..={MAX_TURNTABLE_FRAMES}")
            })?;
        let swing = match deg {
            None => None,
            Some(d) => Some(
                d.parse::<f32>()
                    .ok()
                    .filter(|d| d.is_finite() && *d > 0.0 && *d <= 360.0)
                    .ok_or_else(|| {
                        format!("turntable `{s}`: `{d}` is not a swing in (0, 360] degrees")
                    })?,
            ),
        };
        Ok(Turntable { frames, swing })
    }
}

/// `X,Y,Z` as a vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3(pub Vec3);

impl FromStr for V3 {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(format!(
                "`{s}` is not X,Y,Z (three comma-separated numbers)"
            ));
        }
        let mut v = [0.0f32; 3];
        for (o, p) in v.iter_mut().zip(&parts) {
            *o = p
                .parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{p}` in `{s}` is not a finite number"))?;
        }
        Ok(V3(Vec3::from_array(v)))
    }
}

/// `[dir:]X,Y,Z[:RRGGBB][@INTENSITY][~DEG|~rRADIUS]`: a point light at X,Y,Z, or with `dir:` a
/// directional one shining from direction X,Y,Z; `~DEG` is its own angular diameter (the
/// penumbrae of exact shadows) instead of --light-angle's, `~rRADIUS` a point light's sphere
/// radius (its angle then follows its distance).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSpec(pub Light);

impl LightSpec {
    /// Whether it is given a size of its own (`~DEG`, or a point light's `~rRADIUS`): a disc
    /// with a penumbra under exact shadows.
    pub fn has_size(&self) -> bool {
        self.0.angle.is_some_and(|a| a > 0.0) || (self.0.radius.is_some() && !self.0.directional)
    }
}

impl FromStr for LightSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let Some((rest, size)) = s.rsplit_once('~') else {
            return Ok(LightSpec(parse_light(s)?));
        };
        let light = parse_light(rest)?;
        let Some(r) = size.strip_prefix('r') else {
            return Ok(LightSpec(light.with_angle(parse_light_angle(size)?)));
        };
        if light.directional {
            return Err(format!(
                "`~{size}`: a directional light has no radius (give its angle as ~DEG)"
            ));
        }
        let radius = r
            .parse::<f32>()
            .ok()
            .filter(|x| x.is_finite() && *x > 0.0 && *x <= 1000.0)
            .ok_or_else(|| format!("light radius `{r}` is not a number in (0, 1000]"))?;
        Ok(LightSpec(light.with_radius(radius)))
    }
}

/// A light without its size, `~DEG` or `~rRADIUS` (see [`LightSpec`]).
fn parse_light(s: &str) -> Result<Light, String> {
    let (directional, s) = match s.strip_prefix("dir:") {
        Some(rest) => (true, rest),
        None => (false, s),
    };
    let default_intensity = if directional {
        Light::DEFAULT_DIRECTIONAL_INTENSITY
    } else {
        Light::DEFAULT_INTENSITY
    };
    let (rest, intensity) = match s.split_once('@') {
        Some((r, i)) => (
            r,
            i.parse::<f32>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| format!("light intensity `{i}` is not a number >= 0"))?,
        ),
        None => (s, default_intensity),
    };
    let (pos, color) = match rest.split_once(':') {
        Some((p, c)) => (p, parse_hex_color(c, "light colour")?),
        None => (rest, Vec3::ONE),
    };
    let V3(position) = pos.parse()?;
    if !directional {
        return Ok(Light::point(position, color, intensity));
    }
    if position.length() < 1e-6 {
        return Err(format!(
            "directional light `dir:{pos}` has no direction (X,Y,Z must not be 0,0,0)"
        ));
    }
    Ok(Light::directional(position, color, intensity))
}

/// `RRGGBB` (sRGB hex, as colour pickers give it, `#` allowed) as its three bytes; `what`
/// names it in the error.
fn parse_hex_bytes(c: &str, what: &str) -> Result<[u8; 3], String> {
    let c = c.trim_start_matches('#');
    if c.len() != 6 || !c.chars().all(|ch| ch.is_ascii_hexdigit()) {
        return Err(format!("{what} `{c}` is not RRGGBB hex"));
    }
    let byte = |i: usize| u8::from_str_radix(&c[i..i + 2], 16).unwrap();
    Ok([byte(0), byte(2), byte(4)])
}

/// `RRGGBB` to linear RGB ([`parse_hex_bytes`]).
fn parse_hex_color(c: &str, what: &str) -> Result<Vec3, String> {
    let [r, g, b] = parse_hex_bytes(c, what)?;
    Ok(Vec3::new(r as f32, g as f32, b as f32)
        .map(|x| relief_core::material::srgb_to_linear(x / 255.0)))
}

/// `U` or `U,V`: how many times the material repeats across the mesh's UVs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvScale(pub Vec2);

impl FromStr for UvScale {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let err =
            || format!("UV scale `{s}` is not U or U,V with each a number in (0, {MAX_UV_SCALE}]");
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.is_empty() || parts.len() > 2 {
            return Err(err());
        }
        let mut v = Vec::with_capacity(2);
        for p in &parts {
            let x: f32 = p.parse().map_err(|_| err())?;
            // Negative scales would mirror the normal map against its tangent frame.
            if !(x.is_finite() && x > 0.0 && x <= MAX_UV_SCALE) {
                return Err(err());
            }
            v.push(x);
        }
        Ok(UvScale(Vec2::new(v[0], *v.last().unwrap())))
    }
}

/// The most repeats `--uv-scale` takes per axis.
pub const MAX_UV_SCALE: f32 = 1024.0;

/// `F` (a grey), `RRGGBB`, or `RRGGBB@F`: the ambient light's linear radiance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ambient(pub Vec3);

impl FromStr for Ambient {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let number = |x: &str| {
            x.parse::<f32>()
                .ok()
                .filter(|x| x.is_finite() && (0.0..=10.0).contains(x))
                .ok_or_else(|| format!("ambient intensity `{x}` is not a number in 0..=10"))
        };
        // Six hex digits are a colour even when they are all decimal digits (`101010`).
        let hex = s.len() == 6 && s.chars().all(|c| c.is_ascii_hexdigit());
        if !hex && s.parse::<f32>().is_ok() {
            return Ok(Ambient(Vec3::splat(number(s)?)));
        }
        let (c, k) = match s.split_once('@') {
            Some((c, k)) => (c, number(k)?),
            None => (s, 1.0),
        };
        Ok(Ambient(parse_hex_color(c, "ambient colour")? * k))
    }
}

fn parse_shininess(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (1.0..=10000.0).contains(x))
        .ok_or_else(|| format!("shininess `{s}` is not a Blinn-Phong exponent in 1..=10000"))
}

/// `--specular`'s default under `brdf`: Blinn-Phong's strength, or GGX's whole lobe (its
/// Fresnel term already scales it).
pub fn default_specular(brdf: Brdf) -> f32 {
    match brdf {
        Brdf::BlinnPhong => relief_render::DEFAULT_SPECULAR,
        Brdf::Ggx => 1.0,
    }
}

fn parse_roughness(s: &str) -> Result<f32, String> {
    let min = relief_render::MIN_ROUGHNESS;
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (min..=1.0).contains(x))
        .ok_or_else(|| format!("roughness `{s}` is not a number in {min}..=1"))
}

fn parse_metallic(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (0.0..=1.0).contains(x))
        .ok_or_else(|| format!("metallic `{s}` is not a number in 0..=1"))
}

fn parse_specular(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (0.0..=10.0).contains(x))
        .ok_or_else(|| format!("specular strength `{s}` is not a number in 0..=10"))
}

/// `RRGGBB`: the background, sRGB.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Background(pub Vec3);

impl FromStr for Background {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        parse_hex_color(s, "background colour").map(Background)
    }
}

/// `WxH`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Size(pub u32, pub u32);

impl FromStr for Size {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let err = || format!("size `{s}` is not WIDTHxHEIGHT with both at least 1 (e.g. 1280x720)");
        let (w, h) = s.split_once(['x', 'X']).ok_or_else(err)?;
        let (w, h) = (w.parse().map_err(|_| err())?, h.parse().map_err(|_| err())?);
        if w == 0 || h == 0 {
            return Err(err());
        }
        Ok(Size(w, h))
    }
}

/// `NAME[:SIZE]`: a built-in material and its map size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuiltinSpec(pub Builtin, pub u32);

/// The map size of a built-in material when `--builtin` gives none (the bench's full size).
pub const BUILTIN_SIZE: u32 = 1024;

impl Default for BuiltinSpec {
    /// The default scene's material.
    fn default() -> Self {
        BuiltinSpec(Builtin::Bricks, BUILTIN_SIZE)
    }
}

impl FromStr for BuiltinSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, size) = match s.split_once(':') {
            Some((name, size)) => (name, parse_map_size(size)?),
            None => (s, BUILTIN_SIZE),
        };
        Ok(BuiltinSpec(name.parse()?, size))
    }
}

/// A built-in material's map size: a whole number in [`Builtin::SIZES`].
pub fn parse_map_size(s: &str) -> Result<u32, String> {
    let sizes = Builtin::SIZES;
    s.parse().ok().filter(|n| sizes.contains(n)).ok_or_else(|| {
        format!(
            "map size `{s}` is not a whole number in {}..={}",
            sizes.start(),
            sizes.end()
        )
    })
}

impl BuiltinSpec {
    /// The material, its normals derived for `height_scale`.
    pub fn material(self, height_scale: f32) -> Material {
        self.0.material(self.1, height_scale)
    }
}

/// `MIN,MAX`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layers(pub u32, pub u32);

impl FromStr for Layers {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let err = || format!("layers `{s}` is not MIN,MAX with 1 <= MIN <= MAX <= 256");
        let (a, b) = s.split_once(',').ok_or_else(err)?;
        let (a, b): (u32, u32) = (a.parse().map_err(|_| err())?, b.parse().map_err(|_| err())?);
        if a == 0 || a > b || b > 256 {
            return Err(err());
        }
        Ok(Layers(a, b))
    }
}

pub fn parse_on_off(s: &str) -> Result<bool, String> {
    match s {
        "on" => Ok(true),
        "off" => Ok(false),
        _ => Err(format!("`{s}` is not on or off")),
    }
}

fn parse_debug(s: &str) -> Result<DebugView, String> {
    match s.parse::<DebugView>().map_err(|e| e.to_string())? {
        // Raw floats: only meaningful on the float target `relief bench` reads back.
        DebugView::Hit => Err("debug view `hit` is internal to `relief bench`".into()),
        DebugView::Ray => Err("debug view `ray` is internal to `--debug error`".into()),
        d => Ok(d),
    }
}

pub fn parse_light_angle(s: &str) -> Result<f32, String> {
    let max = relief_render::MAX_LIGHT_ANGLE;
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (0.0..=max).contains(x))
        .ok_or_else(|| format!("light angle `{s}` is not a number of degrees in 0..={max}"))
}

/// The default radius of `--ao` given without one (UV units): about 50 texels of a 1024² map.
pub const DEFAULT_AO_RADIUS: f32 = 0.05;

pub fn parse_ao_radius(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (0.0..=1.0).contains(x))
        .ok_or_else(|| {
            format!("ambient occlusion radius `{s}` is not a number in 0..=1 (UV units)")
        })
}

pub fn parse_penumbra_planes(s: &str) -> Result<u32, String> {
    let max = relief_render::MAX_PENUMBRA_PLANES;
    s.parse::<u32>()
        .ok()
        .filter(|n| (1..=max).contains(n))
        .ok_or_else(|| format!("penumbra planes `{s}` is not a whole number in 1..={max}"))
}

/// What a light angle (`--light-angle`, or a light's `~DEG`) does not do under `shadows`: it
/// only shapes exact shadows and, where objects cast them (`object_shadows`), object shadows.
pub fn light_angle_note(
    light_angle: f32,
    lights: &[LightSpec],
    shadows: Shadows,
    object_shadows: bool,
) -> Option<String> {
    if shadows == Shadows::Exact || object_shadows {
        return None;
    }
    let what = if light_angle > 0.0 {
        format!("--light-angle {light_angle}")
    } else {
        let sized = lights.iter().find(|l| l.has_size())?;
        match sized.0.radius {
            Some(r) => format!("a light's ~r{r}"),
            None => format!("a light's ~{}", sized.0.angle.unwrap_or(0.0)),
        }
    };
    Some(format!(
        "{what} has no effect under --shadows {}: only exact shadows, and the shadows of --add \
         objects, have penumbrae from it",
        shadows.name()
    ))
}

fn parse_height_scale(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (0.0..=1.0).contains(x))
        .ok_or_else(|| format!("height scale `{s}` is not a number in 0..=1 (UV units)"))
}

/// Scene options.
#[derive(Args, Clone, Debug)]
pub struct SceneArgs {
    /// quad, cube, sphere, torus, a PATH.obj (with its MTL) or a glTF 2.0 PATH.gltf / PATH.glb
    #[arg(long, default_value = "quad", value_name = "MESH")]
    pub mesh: MeshSpec,
    /// Albedo (base colour) map, sRGB: PNG, JPEG, TGA or TIFF. Default: the built-in bricks
    #[arg(long, value_name = "PATH")]
    pub albedo: Option<PathBuf>,
    /// Tangent-space normal map (RGB or RG, 8 or 16 bit). Derived from --height when absent
    #[arg(long, value_name = "PATH")]
    pub normal: Option<PathBuf>,
    /// Height map, grayscale, 1 = top: 8/16-bit PNG, JPEG, TGA or TIFF, or float EXR or TIFF (a range
    /// outside 0..1 is mapped onto it). With a glTF or OBJ mesh it is added to the file's own
    /// maps
    #[arg(long, value_name = "PATH")]
    pub height: Option<PathBuf>,
    /// A texture-set folder: roles guessed from file names (*_albedo / _basecolor / _diffuse /
    /// _color, *_normal / _nrm / _nor, *_height / _disp / _depth / _bump, *_ao / _occlusion,
    /// and for --brdf ggx *_roughness, *_metallic / _metalness or packed *_orm / _arm);
    /// --albedo, --normal, --height and --ao-map override it; -v says which file took which
    /// role
    #[arg(long, value_name = "DIR")]
    pub material: Option<PathBuf>,
    /// A built-in material: bricks (the default scene), steps, dunes or noise (the scenes of
    /// `relief bench`), at SIZE² texels (16..=4096, default 1024), its normals derived for
    /// --height-scale. It replaces a mesh file's own materials
    #[arg(long, value_name = "NAME[:SIZE]", conflicts_with_all = ["albedo", "normal", "height", "material"])]
    pub builtin: Option<BuiltinSpec>,
    /// Refuse textures beyond the device's size limit instead of downscaling them with a warning
    #[arg(long)]
    pub strict: bool,
    /// Normal-map green channel convention: up (OpenGL) or down (DirectX)
    #[arg(long, default_value = "up", value_name = "up|down")]
    pub normal_y: NormalY,
    /// The height map is a depth map (white = deepest, as LearnOpenGL's bricks2_disp): use
    /// 1 - h. relief warns when a height map looks inverted against its normal map
    #[arg(long)]
    pub invert_height: bool,
    /// An RGBA normal map's alpha when no --height is given: auto (the height map, as
    /// Tatarchuk's POM samples pack it, if it varies and follows the normal map's slopes; not a
    /// gloss or mask channel), height (whenever it varies) or ignore
    #[arg(long, default_value = "auto", value_name = "auto|height|ignore")]
    pub normal_alpha: NormalAlpha,
    /// Tangent frames: mikktspace (default), uv-gradient or edge (the tutorial's; wrong on
    /// curved/mirrored UVs). A glTF file's own TANGENTs are used unless this is given
    #[arg(long, value_name = "METHOD")]
    pub tangents: Option<TangentMethod>,
    /// flat, normal, parallax, steep, pom, relief or exact
    #[arg(long, default_value = "exact", value_name = "NAME")]
    pub technique: Technique,
    /// Debug view instead of lighting: normals, tangents, bitangents, uv, height, steps, depth,
    /// error (hit error against the CPU reference tracer; one material), shadow (the first light's
    /// visibility under --shadows and past the --add objects)
    #[arg(long, default_value = "none", value_name = "VIEW", value_parser = parse_debug)]
    pub debug: DebugView,
    /// Depth of the height field in texture-coordinate units
    #[arg(long, allow_hyphen_values = true, default_value_t = relief_core::material::DEFAULT_HEIGHT_SCALE, value_parser = parse_height_scale, value_name = "F")]
    pub height_scale: f32,
    /// Parallax offset limiting (Welsh 2004) for --technique parallax
    #[arg(long)]
    pub offset_limit: bool,
    /// Layer counts of the marching techniques, facing and grazing
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value = "8,32",
        value_name = "MIN,MAX"
    )]
    pub layers: Layers,
    /// Discard pixels whose traced UV leaves [0,1] (silhouettes of non-tiling materials)
    #[arg(long)]
    pub silhouette: bool,
    /// Self-shadowing through the height field toward each light: soft (a march, the default
    /// when no mode is given) or exact (the exact tracer from the light down to the shaded
    /// surface point: no occluder missed; hard edges, or penumbrae with --light-angle)
    #[arg(long, num_args = 0..=1, default_missing_value = "soft", default_value = "off", value_name = "off|soft|exact")]
    pub shadows: Shadows,
    /// Angular diameter of the lights as seen from the surface, in degrees (the sun: 0.53):
    /// --shadows exact then draws the penumbra of a disc that size, from the point's exact
    /// horizon toward each light (sharp near the occluder, wider further from it), and the
    /// --add objects' shadows are as soft (percentage-closer soft shadows). 0: hard shadows
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0, value_parser = parse_light_angle, value_name = "DEG")]
    pub light_angle: f32,
    /// Vertical strips each light's disc is cut into for its penumbra, each seen past the
    /// horizon in its own plane: 1 (the light's plane alone: an occluder's corner casts the
    /// penumbra of an edge) to 8; each more costs a horizon walk per light and pixel
    #[arg(long, allow_hyphen_values = true, default_value_t = relief_render::DEFAULT_PENUMBRA_PLANES, value_parser = parse_penumbra_planes, value_name = "N")]
    pub penumbra_planes: u32,
    /// Write the traced point's depth, so relief intersects other geometry correctly
    #[arg(long)]
    pub depth_offset: bool,
    /// Ambient occlusion map (grayscale, linear, 1 = open sky; PNG / JPEG / TGA / TIFF / EXR):
    /// the ambient light is multiplied by it at the traced texture coordinate. A texture-set
    /// folder's *_ao / _occlusion file and a glTF's occlusionTexture are read without it; this
    /// replaces them
    #[arg(long, value_name = "PATH")]
    pub ao_map: Option<PathBuf>,
    /// Height-field ambient occlusion for the parallax techniques: the ambient light is dimmed
    /// by the share of the sky the relief leaves visible from each point (its exact horizon in 8
    /// azimuths), counting what lies within RADIUS (UV units, default 0.05) of it. 0: off
    #[arg(long, num_args = 0..=1, allow_negative_numbers = true, default_missing_value = "0.05", default_value = "0", value_parser = parse_ao_radius, value_name = "RADIUS")]
    pub ao: f32,
    /// How --ao is drawn: exact (eight horizon walks per pixel; render's default) or baked (once
    /// per material, height scale and radius, at every texel centre of a map the height map's
    /// size, sampled at the traced point: exact at the texels, filtered between, and far
    /// cheaper per frame; the viewer's default)
    #[arg(long, value_name = "exact|baked")]
    pub ao_mode: Option<AoMode>,
    /// Toksvig specular correction from the normal map's mips (removes distant shimmer): on|off
    #[arg(long, default_value = "on", value_parser = parse_on_off, action = clap::ArgAction::Set, value_name = "on|off")]
    pub toksvig: bool,
    /// Shadows of the scene's objects on everything drawn, from every light (shadow maps read at
    /// the traced point, so they fall into the relief's hollows): on|off. The relief mesh casts
    /// from the bottom of its relief (its height field shadows itself with --shadows); a plane
    /// casts only onto what lies wholly beyond it
    #[arg(long, default_value = "on", value_parser = parse_on_off, action = clap::ArgAction::Set, value_name = "on|off")]
    pub object_shadows: bool,
    /// How many times the material repeats across the mesh's UVs: U, or U,V per axis (tiling).
    /// The height scale stays in UV units of one repeat, so the relief shrinks with it. The
    /// --add objects keep their own
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value = "1",
        value_name = "U[,V]"
    )]
    pub uv_scale: UvScale,
    /// Ambient light, a uniform sky: a linear grey F, or sRGB RRGGBB[@F], multiplied by the
    /// albedo (with ggx, the diffuse part's plus the specular lobe's directional albedo)
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value = "0.06",
        value_name = "F|RRGGBB[@F]"
    )]
    pub ambient: Ambient,
    /// Blinn-Phong specular exponent (larger: a smaller, sharper highlight)
    #[arg(long, allow_hyphen_values = true, default_value_t = relief_render::DEFAULT_SHININESS, value_parser = parse_shininess, value_name = "F")]
    pub shininess: f32,
    /// Strength of the specular highlight (0: diffuse only) [default: 0.5 with blinn-phong, 1
    /// with ggx, whose F0 already says how much a surface reflects]
    #[arg(long, allow_hyphen_values = true, value_parser = parse_specular, value_name = "F")]
    pub specular: Option<f32>,
    /// The specular model: blinn-phong (the tutorial's, with --shininess) or ggx (glTF's and the
    /// engines' metallic-roughness: GGX distribution, Smith visibility, Schlick Fresnel, with
    /// --roughness and --metallic)
    #[arg(long, default_value = "blinn-phong", value_name = "blinn-phong|ggx")]
    pub brdf: Brdf,
    /// GGX perceptual roughness, 0.045..=1 (α = roughness²): the factor a material's roughness
    /// map multiplies; given, it replaces a glTF material's or an MTL's own (Pr) [default: 0.5]
    #[arg(long, allow_hyphen_values = true, value_parser = parse_roughness, value_name = "F")]
    pub roughness: Option<f32>,
    /// GGX metalness, 0..=1: F0 from a dielectric's 0.04 to the albedo, the diffuse part from
    /// the albedo to none; a factor as --roughness is (an MTL's Pm) [default: 0]
    #[arg(long, allow_hyphen_values = true, value_parser = parse_metallic, value_name = "F")]
    pub metallic: Option<f32>,
    /// Background colour, sRGB hex [default: a near-black blue-grey]
    #[arg(long, value_name = "RRGGBB")]
    pub background: Option<Background>,
    /// Add an object to the scene: SHAPE[:RRGGBB|:MATERIAL|:DIR][@X,Y,Z][*SCALE], a plain cube,
    /// sphere, torus or quad of that sRGB colour (default light grey), or a PATH.obj / .gltf /
    /// .glb with its own materials (a glTF's, an OBJ's MTL textures; given a colour, its geometry
    /// in that colour); with :bricks, :steps, :dunes or :noise, that built-in material (256²,
    /// its relief traced like the mesh's); with :DIR, a texture-set folder's maps (as
    /// --material reads them, --normal-y's convention); at X,Y,Z (default the origin), SCALE times its size
    /// (default 0.25). With --depth-offset, the relief meets it where the traced surface lies.
    /// Repeatable, up to 16
    #[arg(
        long = "add",
        allow_hyphen_values = true,
        value_name = "SHAPE[:RRGGBB|:MATERIAL|:DIR][@X,Y,Z][*S]"
    )]
    pub props: Vec<PropSpec>,
    /// Binary-search steps of --technique relief
    #[arg(long, allow_hyphen_values = true, default_value_t = 5, value_parser = clap::value_parser!(u32).range(0..=32), value_name = "N")]
    pub refine: u32,
    /// A light: point X,Y,Z[:RRGGBB][@INTENSITY] (intensity default 2, falling off as
    /// I / (1 + d²)), or directional dir:X,Y,Z[:RRGGBB][@INTENSITY], shining from direction
    /// X,Y,Z (intensity default 1, no fall-off); a trailing ~DEG gives it its own angular
    /// diameter (see --light-angle), ~rRADIUS a point light a sphere's radius, whose angle
    /// follows its distance (wider penumbrae near it). Repeatable, up to 8
    #[arg(long = "light", allow_hyphen_values = true, value_name = "SPEC")]
    pub lights: Vec<LightSpec>,
    /// Camera position
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z")]
    pub eye: Option<V3>,
    /// Point the camera looks at
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z")]
    pub target: Option<V3>,
    /// Vertical field of view in degrees [default: 45, or a glTF file's camera's when it has one
    /// and --fov is not given]
    // An Option rather than clap's default_value, so that `--fov 45` given by hand overrides a
    // glTF camera's field of view as any other value does.
    #[arg(long, allow_hyphen_values = true, value_name = "DEG")]
    pub fov: Option<f32>,
    /// wgpu backend: auto, vulkan, gl, metal, dx12
    #[arg(long, default_value = "auto", value_name = "NAME")]
    pub backend: Backend,
}

/// A scene on the CPU, ready to upload.
/// A loaded mesh and what came with it ([`SceneArgs::load_mesh_parts`]).
pub struct MeshParts {
    pub mesh: Mesh,
    pub name: String,
    /// A glTF file's own material (of the first group when split).
    pub material: Option<Material>,
    pub report: Vec<String>,
    /// A split multi-material glTF's other groups, each with its material.
    pub extra: Vec<(Mesh, Material)>,
    /// A glTF scene's first perspective camera.
    pub camera: Option<relief_core::gltf_file::GltfCamera>,
}

pub struct CpuScene {
    pub mesh: Mesh,
    pub mesh_name: String,
    pub material: Material,
    pub model: Mat4,
    pub camera: Camera,
    pub lights: Vec<Light>,
    pub shading: Shading,
    /// Which file of a --material folder took which role.
    pub material_report: Vec<String>,
    /// More objects (a multi-material glTF's other materials), drawn with the main one.
    pub extra: Vec<(Mesh, Material)>,
    /// The --add objects: mesh, plain material, model matrix.
    pub props: Vec<Prop>,
}

/// One `--add` object, ready to upload.
#[derive(Clone)]
pub struct Prop {
    pub name: String,
    pub mesh: Mesh,
    pub material: Material,
    pub model: Mat4,
}

impl SceneArgs {
    /// Notes for options given that change nothing for the techniques drawn (`techniques`:
    /// --technique's, or every one of --compare's): they are accepted, as a renderer's settings
    /// are, but whoever gave one expected it to change the picture.
    pub fn unused_option_notes(&self, techniques: &[Technique]) -> Vec<String> {
        let names: Vec<&str> = techniques.iter().map(|t| t.name()).collect();
        let with = match names[..] {
            [one] => format!("--technique {one}"),
            _ => format!("--compare {}", names.join(",")),
        };
        let any = |f: &dyn Fn(Technique) -> bool| techniques.iter().any(|&t| f(t));
        let mut notes = Vec::new();
        if !any(&|t| t.uses_height()) {
            let mut given = Vec::new();
            if self.shadows != Shadows::Off {
                given.push(format!("--shadows {}", self.shadows.name()));
            }
            if self.depth_offset {
                given.push("--depth-offset".to_string());
            }
            if self.silhouette {
                given.push("--silhouette".to_string());
            }
            if self.ao > 0.0 {
                given.push("--ao".to_string());
            }
            if !given.is_empty() {
                let (has, acts) = if given.len() == 1 {
                    ("has", "it acts")
                } else {
                    ("have", "they act")
                };
                notes.push(format!(
                    "{} {has} no effect with {with}: {acts} on the traced height field, which \
                     only parallax, steep, pom, relief and exact trace",
                    given.join(" and ")
                ));
            }
        }
        let marching = [Technique::Steep, Technique::Pom, Technique::Relief];
        if self.layers != Layers(8, 32) && !any(&|t| marching.contains(&t)) {
            let Layers(lo, hi) = self.layers;
            notes.push(format!(
                "--layers {lo},{hi} has no effect with {with}: only steep, pom and relief march \
                 in layers"
            ));
        }
        if self.refine != 5 && !any(&|t| t == Technique::Relief) {
            notes.push(format!(
                "--refine {} has no effect with {with}: only relief refines its hit",
                self.refine
            ));
        }
        if self.offset_limit && !any(&|t| t == Technique::Parallax) {
            notes.push(format!(
                "--offset-limit has no effect with {with}: it limits the offset of parallax"
            ));
        }
        let sized_light = self.light_angle > 0.0 || self.lights.iter().any(LightSpec::has_size);
        if self.penumbra_planes != relief_render::DEFAULT_PENUMBRA_PLANES
            && (self.shadows != Shadows::Exact || !sized_light)
        {
            notes.push(format!(
                "--penumbra-planes {} has no effect without --shadows exact and a light with an \
                 angle (--light-angle, or a light's ~DEG or ~rRADIUS): only penumbrae are cut \
                 into planes",
                self.penumbra_planes
            ));
        }
        let pbr: Vec<&str> = [
            ("--roughness", self.roughness.is_some()),
            ("--metallic", self.metallic.is_some()),
        ]
        .into_iter()
        .filter_map(|(name, given)| given.then_some(name))
        .collect();
        if self.brdf == Brdf::BlinnPhong && !pbr.is_empty() {
            notes.push(format!(
                "{} {} no effect with --brdf blinn-phong: give --brdf ggx",
                pbr.join(" and "),
                if pbr.len() == 1 { "has" } else { "have" }
            ));
        }
        if self.brdf == Brdf::Ggx && self.shininess != relief_render::DEFAULT_SHININESS {
            notes.push(
                "--shininess has no effect with --brdf ggx: its lobe's width is --roughness"
                    .to_string(),
            );
        }
        if let (Some(mode), true) = (self.ao_mode, self.ao == 0.0) {
            notes.push(format!(
                "--ao-mode {} has no effect without --ao: it says how ambient occlusion is drawn",
                match mode {
                    AoMode::Exact => "exact",
                    AoMode::Baked => "baked",
                }
            ));
        }
        notes
    }

    /// Every input file named by these options (to refuse an output that would overwrite one).
    pub fn input_paths(&self) -> Vec<&Path> {
        let mut v: Vec<&Path> = [&self.albedo, &self.normal, &self.height, &self.ao_map]
            .into_iter()
            .flatten()
            .map(|p| p.as_path())
            .collect();
        if let MeshSpec::Obj(p) | MeshSpec::Gltf(p) = &self.mesh {
            v.push(p);
        }
        for prop in &self.props {
            if let PropShape::File(p) = &prop.shape {
                v.push(p);
            }
        }
        v
    }

    /// The files of the --material folder and of the --add objects' folders (so that an
    /// output there is never one of them).
    pub fn folder_files(&self) -> Vec<PathBuf> {
        self.material
            .iter()
            .chain(self.props.iter().filter_map(|p| p.folder.as_ref()))
            .filter_map(|d| std::fs::read_dir(d).ok())
            .flat_map(|r| r.filter_map(|e| e.ok().map(|e| e.path())))
            .collect()
    }

    pub fn shading(&self) -> Shading {
        Shading {
            technique: self.technique,
            debug: self.debug,
            height_scale: self.height_scale,
            offset_limit: self.offset_limit,
            layers: (self.layers.0, self.layers.1),
            refine: self.refine,
            silhouette: self.silhouette,
            shadows: self.shadows,
            light_angle: self.light_angle,
            penumbra_planes: self.penumbra_planes,
            depth_offset: self.depth_offset,
            toksvig: self.toksvig,
            object_shadows: self.object_shadows,
            ao_radius: self.ao,
            ao_baked: self.ao_mode == Some(AoMode::Baked),
            uv_scale: self.uv_scale.0,
            ambient: self.ambient.0,
            shininess: self.shininess,
            brdf: self.brdf,
            roughness: self.roughness.unwrap_or(relief_render::DEFAULT_ROUGHNESS),
            metallic: self.metallic.unwrap_or(0.0),
            specular: self.specular.unwrap_or_else(|| default_specular(self.brdf)),
            ..Shading::default()
        }
    }

    /// The background as a linear RGBA clear colour.
    pub fn clear_color(&self) -> [f64; 4] {
        match self.background {
            Some(Background(c)) => [c.x as f64, c.y as f64, c.z as f64, 1.0],
            None => relief_render::DEFAULT_BACKGROUND,
        }
    }

    /// Whether a glTF mesh keeps its own materials: unless --albedo, --normal, --material or
    /// --builtin give maps for the whole mesh (--height only adds a height map to them).
    pub fn keeps_gltf_materials(&self) -> bool {
        matches!(self.mesh, MeshSpec::Gltf(_))
            && self.albedo.is_none()
            && self.normal.is_none()
            && self.material.is_none()
            && self.builtin.is_none()
    }

    /// The tangent method in effect (MikkTSpace unless --tangents says otherwise).
    pub fn tangent_method(&self) -> TangentMethod {
        self.tangents.unwrap_or_default()
    }

    /// Prepares tangents: supplied ones are used as given (glTF 2.0 §3.7.2.1) unless
    /// --tangents was given; otherwise they are generated.
    fn prepare_tangents(&self, mesh: &mut Mesh, supplied: bool, report: &mut Vec<String>) {
        if supplied && self.tangents.is_none() {
            return;
        }
        if supplied {
            report.push(format!(
                "tangents: regenerated with {}",
                self.tangent_method().name()
            ));
        }
        tangent::generate(mesh, self.tangent_method());
    }

    /// The mesh with tangents, its name, a glTF file's own material and report lines. `split`:
    /// for a multi-material glTF, the first material's primitives as the mesh and the other
    /// materials' as [`MeshParts::extra`] objects (each with its material); otherwise
    /// everything merged.
    pub fn load_mesh_parts(&self, split: bool) -> Result<MeshParts> {
        let mut extra = Vec::new();
        let mut report = Vec::new();
        let mut material = None;
        let mut supplied = false;
        let mut camera = None;
        // A glTF's own materials are kept unless --albedo, --normal or --material replace them;
        // --normal-y down flips their normals and --height adds a height map to each (glTF has
        // none).
        let keeps_gltf = self.keeps_gltf_materials();
        let adapt = |m: &mut Material, report: &mut Vec<String>| -> Result<()> {
            if !keeps_gltf {
                return Ok(());
            }
            if self.normal_y == NormalY::Down {
                m.flip_normal_y();
            }
            if let Some(h) = &self.height {
                m.add_height_file(h, self.invert_height, self.height_scale)?;
                report.push(format!(
                    "material {}: height map {} added (glTF has none)",
                    m.name,
                    h.display()
                ));
            }
            if let Some(p) = &self.ao_map {
                m.set_occlusion_file(p)?;
                report.push(format!(
                    "material {}: ambient occlusion map {}",
                    m.name,
                    p.display()
                ));
            }
            Ok(())
        };
        let (mut mesh, name) = match &self.mesh {
            MeshSpec::Quad => (Shape::Quad.mesh(), "quad".to_string()),
            MeshSpec::Cube => (Shape::Cube.mesh(), "cube".into()),
            MeshSpec::Sphere => (Shape::Sphere.mesh(), "sphere".into()),
            MeshSpec::Torus => (Shape::Torus.mesh(), "torus".into()),
            MeshSpec::Obj(p) => (relief_core::obj::load_obj(p)?, p.display().to_string()),
            MeshSpec::Gltf(p) => {
                let mut g = relief_core::gltf_file::load_gltf(p)?;
                report = g.report;
                camera = g.camera;
                if split && g.groups.len() > 1 {
                    let mut groups = std::mem::take(&mut g.groups).into_iter();
                    let first = groups.next().unwrap();
                    for group in groups {
                        let mut m = group.mesh;
                        let has = m.tangents.is_some();
                        self.prepare_tangents(&mut m, has, &mut Vec::new());
                        // glTF's default material: white, no maps.
                        let mut mat = group.material.unwrap_or_else(gltf_default_material);
                        adapt(&mut mat, &mut report)?;
                        extra.push((m, mat));
                    }
                    supplied = first.mesh.tangents.is_some();
                    material = first.material;
                    (first.mesh, p.display().to_string())
                } else {
                    supplied = g.tangents_supplied;
                    material = g.material;
                    (g.mesh, p.display().to_string())
                }
            }
        };
        if let Some(m) = &mut material {
            adapt(m, &mut report)?;
        }
        mesh.validate(&name)?;
        let (space, uv) = mesh.degenerate_triangles();
        if space + uv > 0 {
            report.push(format!(
                "mesh {name}: of {} triangles, {space} have zero area (they draw nothing) and \
                 {uv} zero UV area (their tangents are a fallback frame)",
                mesh.triangle_count()
            ));
        }
        self.prepare_tangents(&mut mesh, supplied, &mut report);
        Ok(MeshParts {
            mesh,
            name,
            material,
            report,
            extra,
            camera,
        })
    }

    /// The material and, for `--material DIR`, which file took which role.
    pub fn load_material(&self) -> Result<(Material, Vec<String>)> {
        let mut files = MaterialFiles {
            albedo: self.albedo.as_deref(),
            normal: self.normal.as_deref(),
            height: self.height.as_deref(),
            occlusion: self.ao_map.as_deref(),
            roughness: None,
            metallic: None,
            emissive: None,
            normal_y: self.normal_y,
            invert_height: self.invert_height,
            normal_alpha: self.normal_alpha,
        };
        let mut report = Vec::new();
        let folder;
        if let Some(dir) = &self.material {
            let (paths, lines) = relief_core::material::maps_in_dir(dir)?;
            folder = paths;
            files.albedo = files.albedo.or(folder.albedo.as_deref());
            files.normal = files.normal.or(folder.normal.as_deref());
            files.height = files.height.or(folder.height.as_deref());
            files.occlusion = files.occlusion.or(folder.occlusion.as_deref());
            files.roughness = folder.roughness.as_deref();
            files.metallic = folder.metallic.as_deref();
            files.emissive = folder.emissive.as_deref();
            report = lines;
        }
        // A built-in material, with --ao-map's occlusion if given.
        let builtin = |b: BuiltinSpec| -> Result<Material> {
            let mut m = b.material(self.height_scale);
            if let Some(p) = &self.ao_map {
                m.set_occlusion_file(p)?;
            }
            Ok(m)
        };
        if let Some(b) = self.builtin {
            // Before the OBJ's MTL textures: --builtin replaces a mesh file's materials.
            return Ok((builtin(b)?, report));
        }
        let mtl;
        let mut mtl_factors = None;
        let mut mtl_emission = None;
        let every_map = files.albedo.is_some() && files.normal.is_some() && files.height.is_some();
        if let (MeshSpec::Obj(obj), None, false) = (&self.mesh, &self.material, every_map) {
            // An OBJ's own MTL textures, for each role no map was given for (a --height adds
            // relief to the MTL's albedo and normal map).
            mtl = relief_core::obj::mtl_textures(obj)?;
            let m = &mtl.sources;
            for (role, slot, p) in [
                ("albedo", &mut files.albedo, &m.albedo),
                ("normal", &mut files.normal, &m.normal),
                ("height", &mut files.height, &m.height),
                ("roughness", &mut files.roughness, &m.roughness),
                ("metallic", &mut files.metallic, &m.metallic),
                ("emission", &mut files.emissive, &m.emissive),
            ] {
                if let (None, Some(p)) = (&slot, p) {
                    *slot = Some(p.as_path());
                    report.push(format!("{} -> {role} (from the MTL)", p.display()));
                }
            }
            // Its scalar Pr and Pm (1 where its map replaces them), unless --roughness and
            // --metallic replace them in turn (SceneArgs::build).
            for (key, role, (v, map)) in [
                ("Pr", "roughness", (mtl.factors[0], &m.roughness)),
                ("Pm", "metallic", (mtl.factors[1], &m.metallic)),
            ] {
                if let (Some(v), None) = (v, map) {
                    report.push(format!("{key} {v} -> {role} factor (from the MTL)"));
                }
            }
            mtl_factors = mtl.pbr_factors(SCENE_PBR_FACTORS);
            mtl_emission = Some(&mtl);
        }
        if files.albedo.is_none() && files.normal.is_none() && files.height.is_none() {
            return Ok((builtin(BuiltinSpec::default())?, report));
        }
        let mut material = Material::from_files(&files, self.height_scale)?;
        material.pbr_factors = mtl_factors;
        if let Some(mtl) = mtl_emission {
            mtl.apply_emission(&mut material);
        }
        Ok((material, report))
    }

    /// Builds the whole scene: mesh (with tangents), material, camera framing the mesh, lights.
    pub fn build(&self) -> Result<CpuScene> {
        if self.lights.len() > relief_render::MAX_LIGHTS {
            bail!(
                "{} lights given; at most {} are supported",
                self.lights.len(),
                relief_render::MAX_LIGHTS
            );
        }
        if let Some(fov) = self.fov.filter(|f| !(1.0..=170.0).contains(f)) {
            bail!("--fov {fov} is outside 1..=170 degrees");
        }
        // A multi-material glTF that keeps its materials is drawn as one object per material.
        let split = self.keeps_gltf_materials();
        let MeshParts {
            mesh,
            name: mesh_name,
            material: gltf_material,
            report: mesh_report,
            extra,
            camera: gltf_camera,
        } = self.load_mesh_parts(split)?;
        let (mut material, mut material_report) = match gltf_material {
            // A glTF's own material, unless maps were given for the whole mesh.
            Some(m) if split => (m, Vec::new()),
            _ => self.load_material()?,
        };
        // --roughness and --metallic given replace a glTF's own factors (its maps still
        // multiply them), on the mesh's every material.
        let mut extra = extra;
        for m in std::iter::once(&mut material).chain(extra.iter_mut().map(|(_, m)| m)) {
            if let Some(f) = &mut m.pbr_factors {
                f[0] = self.roughness.unwrap_or(f[0]);
                f[1] = self.metallic.unwrap_or(f[1]);
            }
        }
        material_report.extend(mesh_report);
        let (lo, hi) = extra.iter().fold(mesh.bounds(), |(lo, hi), (m, _)| {
            let (a, b) = m.bounds();
            (lo.min(a), hi.max(b))
        });
        let radius = ((hi - lo).length() * 0.5).max(1e-3);
        // A glTF's own camera unless --eye or --target is given (its target the point on its
        // axis nearest the scene's centre, so that the viewer orbits the scene); non-quad
        // meshes otherwise keep the default viewing direction, scaled to the mesh's size.
        let mut fov = self.fov.unwrap_or(DEFAULT_FOV);
        let (eye, target) = match (self.eye, self.target, &self.mesh) {
            (None, None, MeshSpec::Gltf(_)) if gltf_camera.is_some() => {
                let cam = gltf_camera.unwrap();
                if self.fov.is_none() {
                    fov = cam.yfov_deg.clamp(1.0, 170.0);
                }
                let along = (((lo + hi) * 0.5 - cam.eye).dot(cam.forward)).max(radius * 0.1);
                (cam.eye, cam.eye + cam.forward * along)
            }
            (e, t, MeshSpec::Quad) => (
                e.map_or(DEFAULT_EYE, |v| v.0),
                t.map_or(DEFAULT_TARGET, |v| v.0),
            ),
            (e, t, _) => {
                let c = (lo + hi) * 0.5;
                let t = t.map_or(c, |v| v.0);
                (
                    e.map_or(t + DEFAULT_EYE.normalize() * radius * 2.2, |v| v.0),
                    t,
                )
            }
        };
        if (eye - target).length() < 1e-6 {
            bail!("--eye and --target are the same point");
        }
        let lights = if self.lights.is_empty() {
            let scale = if self.mesh == MeshSpec::Quad {
                1.0
            } else {
                radius * 1.6
            };
            vec![Light::point(
                DEFAULT_LIGHT * scale,
                Vec3::ONE,
                Light::DEFAULT_INTENSITY * scale * scale,
            )]
        } else {
            self.lights.iter().map(|l| l.0).collect()
        };
        Ok(CpuScene {
            mesh,
            mesh_name,
            material,
            model: Mat4::IDENTITY,
            camera: Camera::new(eye, target, fov),
            lights,
            shading: self.shading(),
            material_report,
            extra,
            props: self.props()?,
        })
    }

    /// The --add objects, each as its parts ([`PropSpec::parts`]): a shape with MikkTSpace
    /// tangents and a flat material of its colour (a constant normal and height, so every
    /// technique draws it as the plain polygon), or a mesh file's parts with their materials.
    pub fn props(&self) -> Result<Vec<Prop>> {
        if self.props.len() > MAX_PROPS {
            bail!(
                "{} objects given with --add; at most {MAX_PROPS} are",
                self.props.len()
            );
        }
        let mut parts = Vec::new();
        for (i, p) in self.props.iter().enumerate() {
            parts.extend(p.parts(i, self.height_scale, self.normal_y)?);
        }
        Ok(parts)
    }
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

/// A note when a parallax technique has no relief to trace: the height map is flat (none was
/// given or found, as with glTF materials or a lone normal map), so it draws plain normal
/// mapping.
pub fn no_relief_note(material: &Material, technique: Technique) -> Option<String> {
    let flat = material.height.data.windows(2).all(|w| w[0] == w[1]);
    (technique.uses_height() && flat).then(|| {
        format!(
            "material {} has a flat height map (none was given, or it is constant), so --technique \
             {technique} draws no parallax; give --height, or derive one from the normal map with \
             `relief texture height-from-normal`",
            material.name
        )
    })
}

/// A warning when a normal map file does not look like a tangent-space one
/// ([`relief_core::NormalMap::suspicion`]).
pub fn normal_map_warning(material: &Material) -> Option<String> {
    let s = &material.sources;
    let name = match (&s.normal, &s.normal_label) {
        (Some(p), _) => p.display().to_string(),
        (None, Some(label)) => label.clone(),
        (None, None) => return None,
    };
    Some(format!("{name}: {}", material.normal.suspicion()?))
}

/// Each map of `material` that does not tile ([`relief_core::tiling`]), named, with how its
/// seams step: what `--uv-scale` (or the viewer's tiling) would show as lines. Maps without a
/// file of their own (built-in, derived, a glTF's embedded ones) are left out (a normal map
/// derived from a height map that does not tile has the height map's seam, named).
pub fn seam_warnings(material: &Material) -> Vec<String> {
    use relief_core::tiling;
    let s = &material.sources;
    let mut out = Vec::new();
    let mut check =
        |file: &Option<PathBuf>, what: &str, seams: &dyn Fn() -> tiling::Seams, floor| {
            if let Some(p) = file {
                if let Some(d) = seams().describe(floor) {
                    out.push(format!(
                        "{what} {} does not tile ({d}): tiled, its seams show as lines",
                        p.display()
                    ));
                }
            }
        };
    check(
        &s.albedo,
        "albedo",
        &|| tiling::color_seams(&material.albedo),
        tiling::COLOR_FLOOR,
    );
    check(
        &s.normal,
        "normal map",
        &|| tiling::normal_seams(&material.normal),
        tiling::NORMAL_FLOOR,
    );
    if !s.height_in_normal_alpha {
        check(
            &s.height,
            "height map",
            &|| tiling::height_seams(&material.height),
            tiling::HEIGHT_FLOOR,
        );
    }
    out
}

/// A note when the height map came from the normal map's alpha channel (it changes the picture,
/// so it is said without -v).
pub fn alpha_height_note(material: &Material) -> Option<String> {
    let s = &material.sources;
    let normal = s.normal.as_ref()?.display();
    if s.height_in_normal_alpha {
        return Some(format!(
            "height map: {} (an RGBA normal map with varying alpha); --height or \
             --normal-alpha ignore to not use it",
            s.height_label().unwrap_or_default()
        ));
    }
    s.alpha_not_height.as_ref().map(|c| {
        format!(
            "the alpha channel of {normal} varies but does not follow its slopes (correlation \
             {c}), so it is not taken as the height map (a gloss or mask channel?); \
             --normal-alpha height takes it anyway"
        )
    })
}

/// A material's height map against its normal map, both from files
/// ([`relief_core::consistency`]), compared once when the maps load; the notes below are read
/// from it.
#[derive(Clone, Debug)]
pub struct MapCheck {
    pub agreement: relief_core::consistency::Agreement,
    height: String,
    normal: String,
}

impl MapCheck {
    /// `None` unless both maps were read from files (a glTF's normal texture counts; a derived
    /// normal map agrees by construction).
    pub fn of(material: &Material) -> Option<MapCheck> {
        let s = &material.sources;
        let height = s.height_label()?;
        let normal = match &s.normal {
            Some(p) => p.display().to_string(),
            None => s.normal_label.clone()?,
        };
        Some(MapCheck {
            agreement: relief_core::consistency::compare(&material.height, &material.normal),
            height,
            normal,
        })
    }

    /// A warning when the maps disagree about the relief: a depth map given as a height map,
    /// or a normal map read with the wrong green convention. `invert_height` and `normal_y`
    /// are the settings the maps were loaded with; the advice says which to change.
    pub fn disagreement(&self, invert_height: bool, normal_y: NormalY) -> Option<String> {
        use relief_core::consistency::Finding;
        let invert = if invert_height {
            "drop --invert-height"
        } else {
            "if it is a depth map (white = deep), pass --invert-height"
        };
        let other_y = match normal_y {
            NormalY::Up => "--normal-y down (DirectX)",
            NormalY::Down => "--normal-y up (OpenGL)",
        };
        let (h, n) = (&self.height, &self.normal);
        let what = match self.agreement.finding() {
            Finding::Agree | Finding::NoEvidence => return None,
            Finding::HeightInverted => {
                format!("height map {h} looks inverted against normal map {n}; {invert}")
            }
            Finding::GreenFlipped => format!(
                "normal map {n}'s green channel disagrees with height map {h}; try {other_y}"
            ),
            Finding::HeightInvertedAndGreenFlipped => format!(
                "height map {h} looks inverted against normal map {n}, and the normal map's \
                 green channel too; {invert}, and try {other_y}"
            ),
            Finding::HeightInvertedOrGreenFlipped => format!(
                "height map {h} and normal map {n} disagree (the relief varies along one axis, \
                 so it cannot tell which is wrong); {invert}, or try {other_y}"
            ),
        };
        Some(format!(
            "{what} (slope correlation {})",
            self.agreement.describe()
        ))
    }

    /// A note when the normal map's slopes imply a height scale more than twice or less than
    /// half the one given: lighting (from the normal map) and parallax (from the height map at
    /// `height_scale`) then show the relief at different depths.
    pub fn scale_mismatch(&self, height_scale: f32) -> Option<String> {
        let implied = self.agreement.height_scale?;
        let ratio = height_scale as f64 / implied;
        if (0.5..=2.0).contains(&ratio) || height_scale <= 0.0 {
            return None;
        }
        // Mind the magnitude: scales run from 0.001 to 1.
        let digits = (2.0 - implied.log10().floor()).clamp(2.0, 6.0) as usize;
        Some(format!(
            "normal map {}'s slopes match --height-scale {implied:.digits$} for height map {} \
             (given: {height_scale}), so lighting and parallax show the relief at different \
             depths; --height-scale {implied:.digits$} makes them agree",
            self.normal, self.height
        ))
    }
}

/// Refuses an output path that names one of the inputs (never overwrite an input).
pub fn check_output_is_not_input(out: &Path, inputs: &[&Path]) -> Result<()> {
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    let out_c = canon(out);
    for i in inputs {
        if out == *i || (out_c.is_some() && out_c == canon(i)) {
            bail!(
                "output {} is also an input; refusing to overwrite it",
                out.display()
            );
        }
    }
    Ok(())
}

/// Refuses a PNG output that does not end in `.png` or that names one of the inputs.
pub fn check_png_output(out: &Path, inputs: &[&Path]) -> Result<()> {
    check_output_is_not_input(out, inputs)?;
    if out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        != Some("png".into())
    {
        bail!("output {} must end in .png", out.display());
    }
    Ok(())
}

/// Whether `out` names an OpenEXR file (`relief render`'s linear HDR output).
pub fn is_exr(out: &Path) -> bool {
    out.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}

/// The scene options with every default, as `relief render` with no arguments has them.
pub fn default_scene_args() -> SceneArgs {
    #[derive(clap::Parser)]
    struct Wrap {
        #[command(flatten)]
        scene: SceneArgs,
    }
    <Wrap as clap::Parser>::parse_from(["relief"]).scene
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_added_object_takes_a_colour_a_built_in_material_or_a_folder_after_its_shape() {
        let p = |s: &str| s.parse::<PropSpec>().unwrap();
        let cube = p("cube:2040ff@0,1,0*0.5");
        assert_eq!(cube.shape, PropShape::Builtin(Shape::Cube));
        assert_eq!((cube.color, cube.builtin), (Some([0x20, 0x40, 0xff]), None));
        assert_eq!((cube.position, cube.scale), (Vec3::Y, 0.5));
        let steps = p("sphere:steps");
        assert_eq!((steps.color, steps.builtin), (None, Some(Builtin::Steps)));
        assert_eq!(steps.scale, DEFAULT_PROP_SCALE);
        // A path's own colon is part of it; a material or colour after it is not.
        let path = |s: &PropSpec| match &s.shape {
            PropShape::File(f) => f.to_string_lossy().into_owned(),
            other => panic!("not a file: {other:?}"),
        };
        let rock = p("C:\\models\\rock.obj");
        assert_eq!(
            (path(&rock).as_str(), rock.color, rock.builtin),
            ("C:\\models\\rock.obj", None, None)
        );
        let rock = p("C:\\models\\rock.obj:noise@1,0,0");
        assert_eq!(
            (path(&rock).as_str(), rock.builtin),
            ("C:\\models\\rock.obj", Some(Builtin::Noise))
        );
        let rock = p("rock.glb:808080");
        assert_eq!(
            (path(&rock).as_str(), rock.color),
            ("rock.glb", Some([128; 3]))
        );
        let e = "cube:gravel".parse::<PropSpec>().unwrap_err();
        assert!(
            e.contains("gravel") && e.contains("RRGGBB") && e.contains("noise"),
            "{e}"
        );
        // A folder that exists is a texture set, after a shape or a file (whose extension
        // ends it: the folder's path may hold colons of its own).
        let dir = std::env::temp_dir().join(format!("relief-prop-dir:{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let d = dir.to_string_lossy().into_owned();
        let cube = p(&format!("cube:{d}@0,1,0"));
        assert_eq!((cube.folder.as_ref(), cube.position), (Some(&dir), Vec3::Y));
        let rock = p(&format!("models/rock.OBJ:{d}*2"));
        assert_eq!(
            (path(&rock).as_str(), rock.folder.as_ref(), rock.scale),
            ("models/rock.OBJ", Some(&dir), 2.0)
        );
        let e = format!("cube:{d}-missing").parse::<PropSpec>().unwrap_err();
        assert!(e.contains("texture-set folder"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
