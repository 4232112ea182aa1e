//! Scene options shared by `relief render`, `relief view` and (in part) `relief bench`, and the
//! scene they build. The parts: [`values`] (the options' value parsers), [`props`] (`--add`
//! objects), [`build`] (loading and building the scene), [`checks`] (notes, warnings and
//! output checks), [`work`] (bounds on the work an option asks for).

mod build;
mod checks;
mod props;
#[cfg(test)]
mod tests;
mod values;
mod work;

use anyhow::Result;
pub use build::camera_of_gltf;
pub use checks::*;
use clap::Args;
use glam::Mat4;
pub use props::*;
use relief_core::material::NormalAlpha;
use relief_core::{Material, Mesh, NormalY, TangentMethod};
use relief_render::{Backend, Brdf, Camera, DebugView, Light, Shading, Shadows, Technique};
use std::path::PathBuf;
use std::str::FromStr;
pub use values::*;
pub use work::*;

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
    /// Refuse textures beyond the device's size limit instead of downscaling them with a warning,
    /// and a glTF that requires an extension relief does not implement instead of drawing it
    /// without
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
    /// Added to the mip level `exact` traces at: it intersects the bilinear field of the level
    /// nearest the pixel's footprint (level 0 close up), blending two levels across each
    /// switch; negative is sharper and reads more, positive smoother and cheaper (-16..=16;
    /// see docs/techniques.md)
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0, value_parser = parse_lod_bias, value_name = "LEVELS")]
    pub lod_bias: f32,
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
    /// View through the glTF file's camera N (0-based, in node order) or the one of that name
    /// (the camera's or its node's); without it, the file's first perspective camera is the
    /// view unless --eye or --target is given
    #[arg(long, value_name = "N|NAME", conflicts_with_all = ["eye", "target"])]
    pub camera: Option<String>,
    /// Background colour, sRGB hex, or `env`: the environment (--env) behind the scene
    /// [default: a near-black blue-grey]
    #[arg(long, value_name = "RRGGBB|env")]
    pub background: Option<Background>,
    /// Image-based lighting: an equirectangular environment (2:1; Radiance .hdr, float .exr,
    /// or any image, 8-bit ones read as sRGB), `studio` (built in: a grey room with three soft
    /// boxes) or `none` (the uniform --ambient sky). Its irradiance lights the diffuse part and
    /// its GGX-prefiltered reflection the specular lobe (split sum) [default: studio under
    /// --brdf ggx, none under blinn-phong]
    #[arg(long, value_name = "PATH|studio|none")]
    pub env: Option<EnvSpec>,
    /// The environment's rotation about +Y, degrees
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0, value_parser = parse_env_rotate, value_name = "DEG")]
    pub env_rotate: f32,
    /// Scales the environment's radiance
    #[arg(long, default_value_t = 1.0, value_parser = parse_env_intensity, value_name = "F")]
    pub env_intensity: f32,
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
    /// How the material is laid on the mesh: uv (its texture coordinates) or triplanar
    /// (projected along the object-space axes, normals reoriented per plane by the whiteout
    /// blend, parallax traced per plane; no self-shadows of the relief, --ao or silhouette)
    /// [default: uv, or triplanar for an OBJ without texture coordinates]
    #[arg(long, value_name = "uv|triplanar")]
    pub mapping: Option<MappingKind>,
    /// Triplanar mapping: object-space units per repeat of the material [default: a quarter of
    /// the mesh's bounding sphere's diameter]
    #[arg(long, value_parser = parse_mapping_scale, value_name = "F")]
    pub mapping_scale: Option<f32>,
    /// Triplanar mapping: the blend's sharpness, the exponent of the normal's components that
    /// weigh the planes (1..=64; higher: sharper transitions)
    #[arg(long, default_value_t = 4.0, value_parser = parse_mapping_sharpness, value_name = "F")]
    pub mapping_sharpness: f32,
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
    /// Every camera of a glTF scene, as `--camera` lists them (`0`, `1 (top)`, ...).
    pub cameras: Vec<(String, relief_core::gltf_file::GltfCamera)>,
    /// What is drawn otherwise than the file asks, for the viewer's panel (`-v` prints it with
    /// the report): primitives without texture coordinates.
    pub notice: Option<String>,
    /// A glTF scene's `KHR_lights_punctual` lights.
    pub lights: Vec<relief_core::gltf_file::GltfLight>,
    /// The mesh has no texture coordinates (an OBJ without `vt`): triplanar by default.
    pub no_uvs: bool,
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
    /// [`MeshParts::notice`], for the viewer's panel.
    pub notice: Option<String>,
    /// The environment of `--env` (`None`: the uniform ambient sky).
    pub environment: Option<relief_core::env::Environment>,
    /// A glTF file's cameras as views of this scene, labelled as `--camera` names them (the
    /// viewer's cameras menu).
    pub file_cameras: Vec<(String, Camera)>,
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
