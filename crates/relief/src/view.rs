//! `relief view`: the interactive viewer (winit + egui), on the same render path as
//! `relief render`. Everything the panel edits lives in [`Model`], which needs no window, so the
//! loading and error paths are tested without one.

use crate::args::{BuiltinSpec, MeshSpec, SceneArgs, Size};
use anyhow::{anyhow, bail, Context, Result};
use glam::{Mat4, Vec2, Vec3, Vec4};
use relief_core::material::MaterialFiles;
use relief_core::{Material, Mesh, NormalY, TangentMethod};
use relief_render::{
    Brdf, Camera, DebugView, Gpu, GpuMaterial, GpuMesh, Light, Object, Renderer, Scene, Shading,
    Shadows, Technique,
};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Instant, SystemTime};

#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Initial window size (logical pixels)
    #[arg(long, default_value = "1280x720", value_name = "WxH")]
    size: Size,
    /// Multisample anti-aliasing: 1 or 4
    #[arg(long, default_value = "4", value_parser = crate::parse_msaa, value_name = "1|4")]
    msaa: u32,
    /// Run this many frames of the window loop, then exit (for tests and screenshots)
    #[arg(long, value_name = "N")]
    frames: Option<u32>,
    /// Run the window loop this many seconds, then exit (with -v: say how many frames it drew;
    /// an idle viewer draws only when something changes)
    #[arg(long, value_name = "S", value_parser = parse_seconds)]
    seconds: Option<f32>,
    /// With --frames or --seconds: write the window's contents (scene and panel) here before
    /// exiting
    #[arg(long, value_name = "PATH")]
    screenshot: Option<PathBuf>,
    /// Start in A/B split view: technique A left of the divider, B right of it
    #[arg(long, value_delimiter = ',', value_name = "A,B")]
    split: Vec<Technique>,
    /// Show the side panel: on or off
    #[arg(long, default_value = "on", value_parser = crate::args::parse_on_off, action = clap::ArgAction::Set, value_name = "on|off")]
    panel: bool,
    /// The scene's resolution as a fraction of its size on screen (each side), 0.25 to 1 (fewer
    /// pixels to shade, for software rasterisers and heavy settings), stretched to it bilinearly
    #[arg(long, default_value_t = 1.0, value_parser = parse_render_scale, allow_hyphen_values = true, value_name = "F")]
    render_scale: f32,
    /// Halve the resolution while the camera or a light moves, when frames at the chosen one take
    /// over 40 ms: on|off
    #[arg(long, default_value = "on", value_parser = crate::args::parse_on_off, action = clap::ArgAction::Set, value_name = "on|off")]
    adaptive_resolution: bool,
    /// Start with the camera turning about the vertical through its target (the panel's
    /// "turntable"), as `relief render --turntable` does
    #[arg(long)]
    spin: bool,
    /// Print the adapter and backend
    #[arg(short, long)]
    verbose: bool,
}

/// How fast the viewer's turntable turns the camera, radians a second (30°/s).
pub const SPIN_RATE: f32 = std::f32::consts::FRAC_PI_6;

/// The smallest render scale (`--render-scale`, the panel's slider).
pub const MIN_RENDER_SCALE: f32 = 0.25;

/// Frames slower than this at the chosen resolution are drawn at half of it while the view
/// moves (`--adaptive-resolution`): below about 25 frames a second, orbiting feels sticky.
const ADAPTIVE_FRAME_MS: f32 = 40.0;

fn parse_seconds(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}

fn parse_render_scale(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (MIN_RENDER_SCALE..=1.0).contains(&v) => Ok(v),
        _ => Err(format!(
            "render scale `{s}` is not a number in {MIN_RENDER_SCALE}..=1 (a fraction of the \
             scene's size on screen)"
        )),
    }
}

/// The render scale a frame is drawn at: the `chosen` one, or with `adaptive` half of it (not
/// below MIN_RENDER_SCALE) while the view is `moving`, if frames at the chosen one were `slow`.
pub fn frame_scale(chosen: f32, adaptive: bool, moving: bool, slow: bool) -> f32 {
    if adaptive && moving && slow {
        (chosen * 0.5).max(MIN_RENDER_SCALE)
    } else {
        chosen
    }
}

/// How long after the last change of a height scale or ambient occlusion radius the viewer
/// draws only ambient occlusion drafts: a slider being dragged changes it at every frame, and
/// each value would start a bake of its own (about 1.3 s for a 1024² map at the default radius
/// on lavapipe, more at larger radii).
pub const AO_SETTLE_SECONDS: f32 = 0.3;

/// The work a draft bake may take ([`relief_render::BakePacing`]'s texel steps): about 60 ms
/// on lavapipe (a 128² draft of a 1024² map at the default radius).
pub const DRAFT_BAKE_WORK: f64 = 1e6;

/// Spreads the ambient occlusion bakes over frames ([`relief_render::BakePacing`]): while the
/// height scales or radii are still changing, drafts alone; then bands of the full bake, each
/// sized from how long the last one took so that a frame with a band takes about
/// [`BAKE_FRAME_MS`] (or twice a plain frame, if that is longer), on a software rasteriser as
/// on a GPU.
#[derive(Clone, Debug, PartialEq)]
pub struct BakePacer {
    /// The work of the next band.
    pub band: f64,
    /// A frame's time without baking (ms), what a band's time is measured against: the scene
    /// passes' GPU time where timestamp queries give it (they leave the bakes out), else the
    /// last frame's that baked nothing.
    pub plain_ms: f32,
}

/// The frame time a band of a bake aims at (ms): the viewer stays at about 10 frames a second
/// while it bakes.
pub const BAKE_FRAME_MS: f32 = 100.0;

impl Default for BakePacer {
    fn default() -> Self {
        BakePacer {
            band: DRAFT_BAKE_WORK,
            plain_ms: 30.0,
        }
    }
}

impl BakePacer {
    /// The pacing of the next frame's bakes: no bands while `settling`.
    pub fn pacing(&self, settling: bool) -> relief_render::BakePacing {
        relief_render::BakePacing {
            draft: DRAFT_BAKE_WORK,
            band: if settling { 0.0 } else { self.band },
        }
    }

    /// After a frame that took `frame_ms` and baked `work`, its scene passes `scene_ms` on
    /// the GPU if known: a frame with no work gives the plain time; one with some sets the next
    /// band to the work that, at the rate measured, fills the target frame time, within half
    /// and twice the last band.
    pub fn frame_done(&mut self, frame_ms: f32, work: f64, scene_ms: Option<f32>) {
        if let Some(ms) = scene_ms {
            self.plain_ms = ms;
        }
        if work <= 0.0 {
            if scene_ms.is_none() {
                self.plain_ms = frame_ms;
            }
            return;
        }
        let target = BAKE_FRAME_MS.max(2.0 * self.plain_ms);
        let spent = (frame_ms - self.plain_ms).max(1.0) as f64;
        let next = work / spent * (target - self.plain_ms) as f64;
        self.band = next.clamp(self.band * 0.5, self.band * 2.0).max(1e4);
    }
}

/// The scene's size in pixels drawn at `scale` of a `w`×`h` viewport (at least 1×1).
pub fn scaled_size(w: u32, h: u32, scale: f32) -> (u32, u32) {
    let s = |n: u32| ((n as f32 * scale).round() as u32).clamp(1, n.max(1));
    (s(w), s(h))
}

/// What a dropped file is used as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Albedo,
    Normal,
    Height,
    /// An ambient occlusion map (`--ao-map`): multiplies the ambient light.
    Occlusion,
    /// GGX's roughness map, its metalness map, or both packed (green and blue).
    Roughness,
    Metallic,
    MetallicRoughness,
    /// An emission map: light the surface gives off itself.
    Emissive,
    Mesh,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Albedo => "albedo",
            Role::Normal => "normal map",
            Role::Height => "height map",
            Role::Occlusion => "ambient occlusion map",
            Role::Roughness => "roughness map",
            Role::Metallic => "metallic map",
            Role::MetallicRoughness => "metallic-roughness map",
            Role::Emissive => "emission map",
            Role::Mesh => "mesh",
        }
    }
}

/// Guesses a dropped file's role from its name: `.obj` is a mesh, images as
/// [`relief_core::material::guess_map_role`] says. `None` when nothing matches.
pub fn guess_role(path: &Path) -> Option<Role> {
    use relief_core::material::{guess_map_role, MapRole};
    let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
    if [".obj", ".gltf", ".glb"].iter().any(|e| name.ends_with(e)) {
        return Some(Role::Mesh);
    }
    guess_map_role(path).map(|r| match r {
        MapRole::Albedo => Role::Albedo,
        MapRole::Normal => Role::Normal,
        MapRole::Height => Role::Height,
        MapRole::Occlusion => Role::Occlusion,
        MapRole::Roughness => Role::Roughness,
        MapRole::Metallic => Role::Metallic,
        MapRole::MetallicRoughness => Role::MetallicRoughness,
        MapRole::Emissive => Role::Emissive,
    })
}

/// An orbit camera: `yaw` about +Y, `pitch` above the XZ plane, `distance` from `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub target: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    pub distance: f32,
    pub fov: f32,
}

impl Orbit {
    pub fn from_camera(c: &Camera) -> Orbit {
        let d = c.eye - c.target;
        let distance = d.length().max(1e-3);
        Orbit {
            target: c.target,
            yaw: d.x.atan2(d.z),
            pitch: (d.y / distance).clamp(-1.0, 1.0).asin(),
            distance,
            fov: c.fov_y_deg,
        }
    }

    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + Vec3::new(cp * sy, sp, cp * cy) * self.distance
    }

    pub fn camera(&self) -> Camera {
        Camera::new(self.eye(), self.target, self.fov)
    }

    /// Left-drag: turn around the target (pixels to radians).
    pub fn rotate(&mut self, delta: Vec2) {
        self.yaw -= delta.x * 0.008;
        self.pitch = (self.pitch + delta.y * 0.008).clamp(-1.55, 1.55);
    }

    /// Middle- or shift-drag: move the target in the view plane, scaled so the surface under the
    /// cursor follows it.
    pub fn pan(&mut self, delta: Vec2, viewport_height: f32) {
        let c = self.camera();
        let view = c.view();
        let right = Vec3::new(view.x_axis.x, view.y_axis.x, view.z_axis.x);
        let up = Vec3::new(view.x_axis.y, view.y_axis.y, view.z_axis.y);
        let per_pixel =
            2.0 * self.distance * (self.fov.to_radians() * 0.5).tan() / viewport_height.max(1.0);
        self.target += (-right * delta.x + up * delta.y) * per_pixel;
    }

    /// Wheel: zoom toward the target.
    pub fn zoom(&mut self, scroll: f32) {
        self.distance = (self.distance * (-scroll * 0.002).exp()).clamp(0.05, 500.0);
    }
}

/// Paths of the current material's maps, with the modification times last seen (hot reload).
#[derive(Clone, Debug, Default)]
struct Files {
    albedo: Option<PathBuf>,
    normal: Option<PathBuf>,
    height: Option<PathBuf>,
    occlusion: Option<PathBuf>,
    /// GGX's maps (the same file for both when packed).
    roughness: Option<PathBuf>,
    metallic: Option<PathBuf>,
    emissive: Option<PathBuf>,
    seen: Vec<(PathBuf, Option<SystemTime>)>,
}

fn mtime(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// The viewer's state without the window: scene, panel settings, messages.
pub struct Model {
    pub mesh_spec: MeshSpec,
    pub mesh: Mesh,
    /// Whether `mesh` is one plane (relief_render::resources::plane_of), found when it loads:
    /// a lone plane casts no object shadows, so the panel leaves their checkbox out.
    pub mesh_is_plane: bool,
    pub mesh_name: String,
    pub tangents: TangentMethod,
    pub normal_y: NormalY,
    /// The height map is a depth map: loaded as `1 - h` (`--invert-height`).
    pub invert_height: bool,
    /// Whether an RGBA normal map's alpha may be the height map (`--normal-alpha`).
    normal_alpha: relief_core::material::NormalAlpha,
    pub material: Material,
    /// Half the mesh's bounding diagonal (for the sun markers; the bounds walk every vertex, so
    /// they are not recomputed per frame).
    radius: f32,
    /// A multi-material glTF's other materials: more objects, each with its own material
    /// (uploaded with the mesh).
    pub extra: Vec<(Mesh, Material)>,
    /// The --add objects, each with its own model matrix (kept through mesh reloads).
    pub props: Vec<crate::args::Prop>,
    /// Whether [`Model::material`] is the glTF mesh's own (reloaded with it when the file
    /// changes, or when a panel setting changes how its maps are read) rather than maps given
    /// or dropped.
    material_from_mesh: bool,
    /// A height map added to the glTF's own materials (`--height` with a glTF mesh).
    gltf_height: Option<PathBuf>,
    /// The height map against the normal map (both from files), checked when they load: for
    /// warnings and the panel's height-scale button.
    check: Option<crate::args::MapCheck>,
    files: Files,
    /// The material drawn when no maps are loaded (`--builtin`, or the panel's choice).
    pub builtin: BuiltinSpec,
    /// The height scale the normal map was derived for, where it is derived from the height
    /// map (a built-in material, or a height map without a normal map); it follows A's
    /// height scale ([`Model::follow_height_scale`]). `None`: the normal map is its own.
    normals_scale: Option<f32>,
    pub lights: Vec<Light>,
    pub selected_light: usize,
    pub orbit_lights: bool,
    /// The camera turns about the vertical through its target (a turntable).
    pub spin: bool,
    pub a: Shading,
    pub b: Shading,
    /// The linear clear colour (--background).
    pub background: [f64; 4],
    /// The maps that do not tile ([`crate::args::seam_warnings`]): shown while A or B tiles.
    pub seams: Vec<String>,
    /// Divider position as a fraction of the scene's width; `None`: no split.
    pub split: Option<f32>,
    pub orbit: Orbit,
    home: Orbit,
    /// The last load error (shown in the panel), or an informational line.
    pub message: Option<String>,
    /// The last dropped file and the role it was given (the panel can correct it).
    pub last_drop: Option<(PathBuf, Role)>,
    /// Set when the mesh or material changed and must be uploaded again.
    pub mesh_dirty: bool,
    pub material_dirty: bool,
    /// The scene's resolution as a fraction of its size on screen, per side
    /// (MIN_RENDER_SCALE..=1).
    pub render_scale: f32,
    /// Halve it while the view moves, when frames at the chosen one are slow.
    pub adaptive_resolution: bool,
    /// The panel asked for the hit error of the current view against the CPU reference.
    pub measure: bool,
    /// The last such measurement: what it measured (the view and shadings then), one line
    /// per technique and its error heatmap.
    pub accuracy: Option<(AccuracyKey, Accuracy)>,
    /// The heatmaps as the panel's textures (made from [`Model::accuracy`] when it changes).
    heatmap_textures: Vec<egui::TextureHandle>,
    /// Whether the adapter can render the float target the hit UVs are read back from.
    pub hits_renderable: bool,
}

/// A measurement of the view's accuracy ([`measure_accuracy`]).
pub struct Accuracy {
    pub lines: Vec<String>,
    /// Per technique, the hit error per pixel as `relief render --debug error` draws it.
    pub heatmaps: Vec<image::RgbaImage>,
}

/// What an accuracy measurement depends on: when it changes, the lines are stale.
pub type AccuracyKey = (Orbit, Shading, Option<Shading>);

impl Model {
    pub fn new(args: &SceneArgs) -> Result<Model> {
        let cpu = args.build()?;
        // The files actually used (from the options, a --material folder or the OBJ's MTL).
        let src = &cpu.material.sources;
        let files = Files {
            albedo: src.albedo.clone(),
            normal: src.normal.clone(),
            height: src.height.clone(),
            occlusion: src.occlusion.clone(),
            roughness: src.roughness.clone(),
            metallic: src.metallic.clone(),
            emissive: src.emissive.clone(),
            seen: Vec::new(),
        };
        let orbit = Orbit::from_camera(&cpu.camera);
        let mut m = Model {
            mesh_spec: args.mesh.clone(),
            radius: radius_of(&cpu.mesh),
            mesh_is_plane: relief_render::resources::plane_of(&cpu.mesh).is_some(),
            mesh: cpu.mesh,
            mesh_name: cpu.mesh_name,
            tangents: args.tangent_method(),
            normal_y: args.normal_y,
            invert_height: args.invert_height,
            normal_alpha: args.normal_alpha,
            material: cpu.material,
            extra: cpu.extra,
            props: cpu.props,
            material_from_mesh: args.keeps_gltf_materials(),
            gltf_height: args.height.clone().filter(|_| args.keeps_gltf_materials()),
            files,
            builtin: args.builtin.unwrap_or_default(),
            normals_scale: None,
            check: None,
            lights: cpu.lights,
            selected_light: 0,
            orbit_lights: false,
            spin: false,
            // Baked ambient occlusion unless --ao-mode says otherwise: a frame then costs what
            // one without it does.
            a: Shading {
                ao_baked: args.ao_mode != Some(crate::args::AoMode::Exact),
                ..cpu.shading
            },
            b: Shading {
                technique: Technique::Normal,
                ao_baked: args.ao_mode != Some(crate::args::AoMode::Exact),
                ..cpu.shading
            },
            background: args.clear_color(),
            seams: Vec::new(),
            split: None,
            orbit,
            home: orbit,
            message: None,
            last_drop: None,
            mesh_dirty: true,
            material_dirty: true,
            render_scale: 1.0,
            adaptive_resolution: true,
            measure: false,
            accuracy: None,
            heatmap_textures: Vec::new(),
            hits_renderable: true,
        };
        m.remember_mtimes();
        m.normals_scale = m.derived_normals_scale();
        m.message = crate::args::no_relief_note(&m.material, m.a.technique);
        m.check = crate::args::MapCheck::of(&m.material);
        m.seams = crate::args::seam_warnings(&m.material);
        if let Some(w) = m.maps_disagree() {
            m.message = Some(w);
        }
        Ok(m)
    }

    /// The height scale at which the height map's slopes equal the normal map's.
    pub fn matching_scale(&self) -> Option<f32> {
        Some(self.check.as_ref()?.agreement.height_scale? as f32)
    }

    /// For the panel: a warning when the height and normal maps disagree about the relief (a
    /// depth map, or the wrong green convention), and a note when the normal map's slopes imply
    /// another height scale than the one set.
    fn maps_disagree(&self) -> Option<String> {
        let suspect =
            crate::args::normal_map_warning(&self.material).map(|w| format!("warning: {w}"));
        let Some(check) = self.check.as_ref() else {
            return suspect;
        };
        let warning = check
            .disagreement(self.invert_height, self.normal_y)
            .map(|note| {
                format!(
                    "warning: {note} (the panel's \"invert height\" and \"normal Y\" set these)"
                )
            });
        let scale = check
            .scale_mismatch(self.a.height_scale)
            .map(|note| format!("note: {note}"));
        let lines: Vec<String> = [suspect, warning, scale].into_iter().flatten().collect();
        (!lines.is_empty()).then(|| lines.join("\n"))
    }

    fn remember_mtimes(&mut self) {
        let f = &self.files;
        let maps = [
            &f.albedo,
            &f.normal,
            &f.height,
            &f.occlusion,
            &f.roughness,
            &f.metallic,
            &f.emissive,
        ];
        let mut paths: Vec<PathBuf> = maps.into_iter().flatten().cloned().collect();
        if let MeshSpec::Obj(p) | MeshSpec::Gltf(p) = &self.mesh_spec {
            paths.push(p.clone());
        }
        self.files.seen = paths.into_iter().map(|p| (p.clone(), mtime(&p))).collect();
    }

    /// Reloads the material from its files (after a drop, a role change, a Y-convention change
    /// or an edit on disk). On error the previous material stays and the message says why.
    pub fn reload_material(&mut self) -> Result<()> {
        if self.material_from_mesh {
            // A glTF's own materials (embedded textures, factors) are rebuilt from the file.
            return self.reload_mesh(true);
        }
        let f = &self.files;
        let result = if f.albedo.is_none() && f.normal.is_none() && f.height.is_none() {
            // The built-in material, with the occlusion, GGX and emission maps dropped on it.
            let mut m = self.builtin.material(self.a.height_scale);
            let extra = |m: &mut Material| -> relief_core::Result<()> {
                if let Some(p) = &f.occlusion {
                    m.set_occlusion_file(p)?;
                }
                if let Some(p) = &f.emissive {
                    m.set_emissive_file(p)?;
                }
                m.set_pbr_files(f.roughness.as_deref(), f.metallic.as_deref())
            };
            extra(&mut m).map(|_| m).map_err(anyhow::Error::from)
        } else {
            Material::from_files(
                &MaterialFiles {
                    albedo: f.albedo.as_deref(),
                    normal: f.normal.as_deref(),
                    height: f.height.as_deref(),
                    occlusion: f.occlusion.as_deref(),
                    roughness: f.roughness.as_deref(),
                    metallic: f.metallic.as_deref(),
                    emissive: f.emissive.as_deref(),
                    normal_y: self.normal_y,
                    invert_height: self.invert_height,
                    normal_alpha: self.normal_alpha,
                },
                self.a.height_scale,
            )
            .map_err(anyhow::Error::from)
        };
        match result {
            Ok(m) => {
                self.material = m;
                self.material_dirty = true;
                self.normals_scale = self.derived_normals_scale();
                self.remember_mtimes();
                self.check = crate::args::MapCheck::of(&self.material);
                self.seams = crate::args::seam_warnings(&self.material);
                // A successful load makes an earlier error stale; a disagreement replaces it.
                self.message = self.maps_disagree();
                Ok(())
            }
            Err(e) => {
                self.message = Some(format!("{e:#}"));
                Err(e)
            }
        }
    }

    /// Reloads the mesh (after a drop or a tangent-method change); keeps the old one on error.
    /// A multi-material glTF is split into one object per material, as `relief render` draws
    /// it, unless maps were given for the whole mesh. `adopt_material`: a newly dropped glTF
    /// brings its own material (the first group's), replacing the maps in use.
    pub fn reload_mesh(&mut self, adopt_material: bool) -> Result<()> {
        let args = SceneArgs {
            mesh: self.mesh_spec.clone(),
            tangents: Some(self.tangents),
            normal_y: self.normal_y,
            invert_height: self.invert_height,
            height: self.gltf_height.clone(),
            // --ao-map (a glTF's own occlusionTexture comes with it anyway).
            ao_map: self.files.occlusion.clone(),
            height_scale: self.a.height_scale,
            ..crate::args::default_scene_args()
        };
        let split = adopt_material || !self.extra.is_empty();
        match args.load_mesh_parts(split) {
            Ok(parts) => {
                self.radius = radius_of(&parts.mesh);
                self.mesh_is_plane = relief_render::resources::plane_of(&parts.mesh).is_some();
                self.mesh = parts.mesh;
                self.mesh_name = parts.name;
                self.extra = parts.extra;
                if let (true, Some(material)) = (adopt_material, parts.material) {
                    let src = &material.sources;
                    self.files.albedo = src.albedo.clone();
                    self.files.normal = src.normal.clone();
                    self.files.height = src.height.clone();
                    self.files.occlusion = src.occlusion.clone();
                    self.files.roughness = src.roughness.clone();
                    self.files.metallic = src.metallic.clone();
                    self.files.emissive = src.emissive.clone();
                    self.material = material;
                    self.material_dirty = true;
                    self.material_from_mesh = true;
                    self.normals_scale = None;
                    self.check = crate::args::MapCheck::of(&self.material);
                    self.seams = crate::args::seam_warnings(&self.material);
                    self.message = self.maps_disagree();
                }
                self.mesh_dirty = true;
                self.remember_mtimes();
                Ok(())
            }
            Err(e) => {
                self.message = Some(format!("{e:#}"));
                Err(e)
            }
        }
    }

    /// A's height scale, if the normal map was just derived from the height map for it: not
    /// a mesh's own materials (a glTF's maps, its other objects), and no normal map file.
    fn derived_normals_scale(&self) -> Option<f32> {
        (!self.material_from_mesh && self.material.sources.normal.is_none())
            .then_some(self.a.height_scale)
    }

    /// Derives a derived normal map again when A's height scale has changed, so that lighting
    /// shows the relief as deep as parallax traces it, as `relief render` does at its
    /// `--height-scale`. The viewer calls it once the slider is let go: each change uploads
    /// the material again.
    pub fn follow_height_scale(&mut self) {
        let scale = self.a.height_scale;
        if self.normals_scale.is_some_and(|s| s != scale) {
            self.material.normal = self
                .material
                .height
                .normals_at(scale, relief_core::Border::Wrap);
            self.normals_scale = Some(scale);
            self.material_dirty = true;
        }
    }

    /// Why the view's accuracy cannot be measured, if it cannot: the CPU reference traces one
    /// height map, on the mesh alone.
    pub fn accuracy_unavailable(&self) -> Option<&'static str> {
        if !self.extra.is_empty() {
            Some("the CPU reference traces one height map, and this mesh has several materials")
        } else if !self.props.is_empty() {
            Some("the CPU reference traces the mesh alone (the --add objects would hide it)")
        } else if !self.hits_renderable {
            Some(
                "the hit UVs are read back from an RGBA32F target, which this adapter cannot \
                 render into (wgpu's GL backend): use --backend vulkan",
            )
        } else {
            None
        }
    }

    /// The rays the reference traces: the built-in quad's own, or elsewhere the shader's.
    pub fn reference_rays(&self) -> relief_render::accuracy::ReferenceRays {
        if self.mesh_spec == MeshSpec::Quad {
            relief_render::accuracy::ReferenceRays::Quad
        } else {
            relief_render::accuracy::ReferenceRays::Shader
        }
    }

    /// What a measurement now would measure: the view, A, and B when split.
    pub fn accuracy_key(&self) -> AccuracyKey {
        (self.orbit, self.a, self.split.map(|_| self.b))
    }

    /// Whether the material is [`Model::builtin`]: no maps loaded, not the mesh's own.
    pub fn builtin_in_use(&self) -> bool {
        let f = &self.files;
        !self.material_from_mesh && f.albedo.is_none() && f.normal.is_none() && f.height.is_none()
    }

    /// Draws a built-in material instead of the maps in use (the panel's choice): the mesh's
    /// own materials and any dropped maps give way to it, as with `--builtin`.
    pub fn use_builtin(&mut self, builtin: BuiltinSpec) -> Result<()> {
        let old = (
            self.builtin,
            self.files.clone(),
            self.material_from_mesh,
            self.gltf_height.take(),
        );
        self.builtin = builtin;
        self.files.albedo = None;
        self.files.normal = None;
        self.files.height = None;
        self.material_from_mesh = false;
        let merged = if self.extra.is_empty() {
            Ok(())
        } else {
            // A multi-material glTF is drawn as one mesh under one material.
            self.extra.clear();
            self.reload_mesh(false)
        };
        let result = merged.and_then(|()| self.reload_material());
        if result.is_err() {
            (
                self.builtin,
                self.files,
                self.material_from_mesh,
                self.gltf_height,
            ) = old;
        }
        result
    }

    /// Loads a dropped file in the role its name suggests (or `role` when given). A bad file
    /// leaves the scene as it was and puts the error in [`Model::message`].
    pub fn load_dropped(&mut self, path: &Path, role: Option<Role>) -> Result<Role> {
        let role = match role.or_else(|| guess_role(path)) {
            Some(r) => r,
            None => {
                let e = anyhow!(
                    "{}: cannot tell its role from the name (expected e.g. _albedo, _normal, \
                     _height, _ao or .obj); choose one in the panel",
                    path.display()
                );
                self.message = Some(e.to_string());
                self.last_drop = Some((path.to_owned(), Role::Albedo));
                return Err(e);
            }
        };
        self.last_drop = Some((path.to_owned(), role));
        if role == Role::Mesh {
            let spec = if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
            {
                MeshSpec::Obj(path.to_owned())
            } else {
                MeshSpec::Gltf(path.to_owned())
            };
            let old = std::mem::replace(&mut self.mesh_spec, spec);
            // A new mesh brings its own materials, without the height added to the old one's.
            let old_height = self.gltf_height.take();
            if let Err(e) = self.reload_mesh(true) {
                self.mesh_spec = old;
                self.gltf_height = old_height;
                return Err(e);
            }
        } else if role == Role::Height && self.material_from_mesh {
            // A height map dropped on a glTF's own materials is added to them, as --height is.
            let old = self.gltf_height.replace(path.to_owned());
            if let Err(e) = self.reload_mesh(true) {
                self.gltf_height = old;
                return Err(e);
            }
        } else if role == Role::Occlusion {
            // As --ao-map: it multiplies the ambient light of whatever material is in use (a
            // glTF's own ones keep their maps and take it instead of their occlusionTexture).
            let old = self.files.occlusion.replace(path.to_owned());
            let result = if self.material_from_mesh {
                self.reload_mesh(true)
            } else {
                self.reload_material()
            };
            if let Err(e) = result {
                self.files.occlusion = old;
                return Err(e);
            }
        } else {
            let old = self.files.clone();
            let slot = match role {
                Role::Albedo => &mut self.files.albedo,
                Role::Normal => &mut self.files.normal,
                Role::Roughness => &mut self.files.roughness,
                Role::Metallic => &mut self.files.metallic,
                Role::Emissive => &mut self.files.emissive,
                Role::MetallicRoughness => {
                    self.files.roughness = Some(path.to_owned());
                    &mut self.files.metallic
                }
                _ => &mut self.files.height,
            };
            *slot = Some(path.to_owned());
            // A dropped map replaces the mesh's own materials with file maps.
            let from_mesh = std::mem::replace(&mut self.material_from_mesh, false);
            if let Err(e) = self.reload_material() {
                self.files = old;
                self.material_from_mesh = from_mesh;
                return Err(e);
            }
            self.gltf_height = None;
        }
        let loaded = format!("loaded {} as {}", path.display(), role.name());
        self.message = Some(match self.maps_disagree() {
            Some(w) => format!("{loaded}\n{w}"),
            None => loaded,
        });
        Ok(role)
    }

    /// Files on disk that changed since they were loaded.
    pub fn changed_on_disk(&self) -> bool {
        self.files.seen.iter().any(|(p, t)| mtime(p) != *t)
    }

    /// The hot-reload step: reloads what changed on disk (errors go to the message).
    pub fn reload_changed(&mut self) {
        if !self.changed_on_disk() {
            return;
        }
        let mesh_changed = self.files.seen.iter().any(|(p, t)| {
            matches!(&self.mesh_spec, MeshSpec::Obj(m) | MeshSpec::Gltf(m) if m == p)
                && mtime(p) != *t
        });
        // A glTF's own material is rebuilt from the glTF (factors, texture sets), not the bare
        // texture files.
        let _ = if mesh_changed || self.material_from_mesh {
            self.reload_mesh(self.material_from_mesh)
        } else {
            self.reload_material()
        };
        // Remember the new times even on failure, so a broken file is not retried every frame.
        self.remember_mtimes();
    }

    pub fn reset_view(&mut self) {
        self.orbit = self.home;
    }

    /// Frames the mesh: target its centre, back off to fit its bounding sphere.
    pub fn frame_mesh(&mut self) {
        let (lo, hi) = self.mesh.bounds();
        self.orbit.target = (lo + hi) * 0.5;
        self.orbit.distance = self.radius / (self.orbit.fov.to_radians() * 0.5).sin() * 1.1;
    }

    /// Advances the light animation and the turntable by `dt` seconds (the tutorial's moving
    /// light; the camera turning as `relief render --turntable` turns it, counter-clockwise
    /// seen from above).
    pub fn animate(&mut self, dt: f32) {
        if self.spin {
            self.orbit.yaw = (self.orbit.yaw + dt * SPIN_RATE) % std::f32::consts::TAU;
        }
        if self.orbit_lights {
            let r = glam::Quat::from_rotation_y(dt * 0.8);
            for l in &mut self.lights {
                l.position = r * l.position;
            }
        }
    }

    /// Where a light's marker is drawn: a point light at its position; a directional one at
    /// the scene's edge in its direction, seen from the orbit's target. The sphere it lies on
    /// shrinks when the camera comes closer than the scene's edge, so that a sun toward the
    /// camera never ends up behind it (markers are drawn over the scene, not depth-tested).
    pub fn light_marker(&self, l: &Light) -> Vec3 {
        if !l.directional {
            return l.position;
        }
        let radius = (self.radius * 1.5).min(self.orbit.distance * 0.75);
        self.orbit.target + l.position.normalize_or(Vec3::Y) * radius
    }

    /// Turns the selected light into a directional one shining from where it was (seen from
    /// the orbit's target), or back into a point light at its marker.
    pub fn set_directional(&mut self, i: usize, directional: bool) {
        let Some(&l) = self.lights.get(i) else {
            return;
        };
        if l.directional == directional {
            return;
        }
        let marker = self.light_marker(&l);
        let light = &mut self.lights[i];
        light.directional = directional;
        light.position = if directional {
            (marker - self.orbit.target).normalize_or(Vec3::Y)
        } else {
            marker
        };
    }

    /// Moves the selected light's marker under the cursor (the ray through `ndc`): a point
    /// light within its height plane; a directional light over the sphere its marker lies on
    /// around the orbit's target, and it then shines from there toward the target.
    pub fn drag_light(&mut self, ndc: Vec2, aspect: f32) {
        let Some(&l) = self.lights.get(self.selected_light) else {
            return;
        };
        let marker = self.light_marker(&l);
        let target = self.orbit.target;
        // The ray through the cursor.
        let c = self.orbit.camera();
        let inv = (c.projection(aspect) * c.view()).inverse();
        let far = inv * Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
        let dir = (far.truncate() / far.w - c.eye).normalize();
        let light = &mut self.lights[self.selected_light];
        if l.directional {
            // Ray against the sphere |p - target| = radius: the near hit, or the far one when
            // the camera is inside; a miss takes the ray's point nearest the target.
            let radius = (marker - target).length();
            let oc = c.eye - target;
            let b = oc.dot(dir);
            let disc = b * b - (oc.length_squared() - radius * radius);
            let t = if disc >= 0.0 {
                let (near, far) = (-b - disc.sqrt(), -b + disc.sqrt());
                if near > 0.0 {
                    near
                } else {
                    far
                }
            } else {
                -b
            };
            let p = c.eye + dir * t.max(0.0);
            light.position = (p - target).normalize_or(l.position);
        } else if dir.y.abs() >= 1e-4 {
            // Within the light's height plane.
            let t = (marker.y - c.eye.y) / dir.y;
            if t > 0.0 {
                let p = c.eye + dir * t;
                light.position = Vec3::new(p.x, marker.y, p.z);
            }
        }
    }
}

/// Half a mesh's bounding diagonal (at least 1e-3).
fn radius_of(mesh: &Mesh) -> f32 {
    let (lo, hi) = mesh.bounds();
    ((hi - lo).length() * 0.5).max(1e-3)
}

/// Projects a world point to window pixels (`None` behind the camera).
fn project(c: &Camera, aspect: f32, p: Vec3, w: f32, h: f32) -> Option<Vec2> {
    let clip = c.projection(aspect) * c.view() * p.extend(1.0);
    (clip.w > 1e-4).then(|| {
        let n = clip.truncate() / clip.w;
        Vec2::new((n.x * 0.5 + 0.5) * w, (0.5 - n.y * 0.5) * h)
    })
}

/// The debug views the `D` key cycles through.
const CYCLED_VIEWS: [DebugView; 9] = [
    DebugView::None,
    DebugView::Normals,
    DebugView::Tangents,
    DebugView::Bitangents,
    DebugView::Uv,
    DebugView::Height,
    DebugView::Steps,
    DebugView::Depth,
    DebugView::Shadow,
];

/// The button that measures the view's hit error against the CPU reference, and its result.
fn accuracy_ui(ui: &mut egui::Ui, m: &mut Model) {
    let unavailable = m.accuracy_unavailable();
    let button = ui
        .add_enabled(
            unavailable.is_none(),
            egui::Button::new("measure against the CPU reference"),
        )
        .on_hover_text(
            "trace this view's rays in f64 on the CPU (relief_core::trace) and report each \
             technique's hit error in texels and its height samples per pixel",
        )
        .on_disabled_hover_text(unavailable.unwrap_or_default());
    if button.clicked() {
        m.measure = true;
    }
    let Some((key, accuracy)) = &m.accuracy else {
        return;
    };
    let stale = *key != m.accuracy_key();
    for line in &accuracy.lines {
        let text = egui::RichText::new(line).small();
        ui.label(if stale { text.weak() } else { text });
    }
    if stale {
        ui.label(
            egui::RichText::new("(of an earlier view or setting)")
                .small()
                .weak(),
        );
    }
    if m.heatmap_textures.len() != accuracy.heatmaps.len() {
        m.heatmap_textures = accuracy
            .heatmaps
            .iter()
            .enumerate()
            .map(|(i, img)| {
                let size = [img.width() as usize, img.height() as usize];
                let pixels = egui::ColorImage::from_rgba_unmultiplied(size, img.as_raw());
                ui.ctx().load_texture(
                    format!("relief hit error {i}"),
                    pixels,
                    egui::TextureOptions::LINEAR,
                )
            })
            .collect();
    }
    // Side by side when split (A left, B right), as the view.
    ui.horizontal(|ui| {
        let n = m.heatmap_textures.len().max(1) as f32;
        let width = (ui.available_width() - 4.0 * (n - 1.0)) / n;
        for t in &m.heatmap_textures {
            let [w, h] = t.size();
            let size = egui::vec2(width, width * h as f32 / w.max(1) as f32);
            ui.add(egui::Image::new((t.id(), size)));
        }
    });
}

/// The size the accuracy is measured at: the scene's aspect, at most 480×270 rays, so that
/// the f64 reference takes about a second on two cores.
pub fn accuracy_size(width: u32, height: u32) -> (u32, u32) {
    let k = (480.0 / width.max(1) as f32)
        .min(270.0 / height.max(1) as f32)
        .min(1.0);
    (
        ((width as f32 * k).round() as u32).max(1),
        ((height as f32 * k).round() as u32).max(1),
    )
}

/// Each shading's hit error against the CPU reference (one per height scale and tiling) at
/// `size`, as lines for the panel: the figures `relief bench` reports, for this view.
pub fn measure_accuracy(
    gpu: &Gpu,
    scene: &Scene,
    shadings: &[(&str, Shading)],
    height: &relief_core::HeightMap,
    size: (u32, u32),
    rays: relief_render::accuracy::ReferenceRays,
) -> Result<Accuracy> {
    // The reference for each height scale, tiling and depth offset (which of a mesh's
    // fragments are seen, for the shader's rays), traced once.
    type Key = (f32, glam::Vec2, bool);
    let mut references: Vec<(Key, Option<Vec<Option<relief_core::trace::Hit>>>)> = Vec::new();
    let mut lines = Vec::new();
    let mut heatmaps = Vec::new();
    for (label, shading) in shadings {
        let s = Scene {
            shading: *shading,
            scissor: None,
            viewport: None,
            ..*scene
        };
        let key = (shading.height_scale, shading.uv_scale, shading.depth_offset);
        let at = match references.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                references.push((key, None));
                references.len() - 1
            }
        };
        let (st, errors) =
            relief_render::accuracy::hit_error(gpu, &s, height, size, rays, &mut references[at].1)?;
        heatmaps.push(relief_core::heatmap::error_heatmap(&errors, size.0, size.1));
        let prefix = format!("{label}{}", shading.technique.name());
        lines.push(if st.pixels == 0 {
            format!("{prefix}: no pixel of the quad in view")
        } else {
            format!(
                "{prefix}: hit error p99 {:.3}, mean {:.3} texels, {:.1}% over one; {:.1} \
                 samples/px (max {:.0})",
                st.p99,
                st.mean,
                st.over_one * 100.0,
                st.mean_samples,
                st.max_samples
            )
        });
    }
    lines.push(format!("(at {}×{} rays)", size.0, size.1));
    Ok(Accuracy { lines, heatmaps })
}

/// One side's controls; `props`: the scene has --add objects (whose shadows it may switch).
fn shading_ui(ui: &mut egui::Ui, label: &str, s: &mut Shading, props: bool) {
    ui.label(egui::RichText::new(label).strong());
    egui::ComboBox::from_id_salt(format!("{label} technique"))
        .selected_text(s.technique.name())
        .show_ui(ui, |ui| {
            for t in Technique::ALL {
                ui.selectable_value(&mut s.technique, *t, t.name());
            }
        });
    egui::ComboBox::from_id_salt(format!("{label} debug"))
        .selected_text(format!("debug: {}", s.debug.name()))
        .show_ui(ui, |ui| {
            for d in CYCLED_VIEWS {
                ui.selectable_value(&mut s.debug, d, d.name());
            }
        });
    if s.technique.uses_height() {
        ui.add(egui::Slider::new(&mut s.height_scale, 0.0..=0.2).text("height scale"));
    }
    if matches!(
        s.technique,
        Technique::Steep | Technique::Pom | Technique::Relief
    ) {
        let (mut lo, mut hi) = s.layers;
        ui.add(egui::Slider::new(&mut lo, 1..=64).text("min layers"));
        ui.add(egui::Slider::new(&mut hi, 1..=256).text("max layers"));
        s.layers = (lo.min(hi), hi.max(lo));
    }
    if s.technique == Technique::Relief {
        ui.add(egui::Slider::new(&mut s.refine, 0..=16).text("refine steps"));
    }
    if s.technique == Technique::Parallax {
        ui.checkbox(&mut s.offset_limit, "offset limiting");
    }
    if s.technique.uses_height() {
        egui::ComboBox::from_id_salt(format!("{label} shadows"))
            .selected_text(format!("shadows: {}", s.shadows.name()))
            .show_ui(ui, |ui| {
                for m in Shadows::ALL {
                    ui.selectable_value(&mut s.shadows, *m, m.name());
                }
            });
        if s.shadows == Shadows::Exact {
            // The lights' angular diameter: the penumbrae of exact shadows (0: hard).
            let max = relief_render::MAX_LIGHT_ANGLE;
            ui.add(egui::Slider::new(&mut s.light_angle, 0.0..=max).text("light angle °"));
            // The strips a disc is cut into, each behind its own horizon (1: one plane).
            let planes = 1..=relief_render::MAX_PENUMBRA_PLANES;
            ui.add(egui::Slider::new(&mut s.penumbra_planes, planes).text("penumbra planes"));
        }
        ui.checkbox(&mut s.depth_offset, "depth offset");
        ui.checkbox(&mut s.silhouette, "silhouette");
        // Height-field ambient occlusion (--ao), and how far its occluders count.
        let mut ao = s.ao_radius > 0.0;
        ui.checkbox(&mut ao, "ambient occlusion");
        if ao != (s.ao_radius > 0.0) {
            s.ao_radius = if ao {
                crate::args::DEFAULT_AO_RADIUS
            } else {
                0.0
            };
        }
        if ao {
            ui.add(
                egui::Slider::new(&mut s.ao_radius, 0.005..=0.5)
                    .logarithmic(true)
                    .text("AO radius"),
            );
            // --ao-mode: baked once per material and radius, or eight walks per pixel.
            ui.checkbox(&mut s.ao_baked, "baked (exact at texel centres)")
                .on_hover_text("off: the exact horizons at every pixel, every frame (slow)");
        }
    }
    if s.technique != Technique::Flat {
        ui.checkbox(&mut s.toksvig, "Toksvig specular");
    }
    // The specular model (--brdf) and GGX's parameters (Blinn-Phong's exponent is under
    // "surface" below).
    let was = s.brdf;
    egui::ComboBox::from_id_salt(format!("{label} brdf"))
        .selected_text(format!("BRDF: {}", s.brdf.name()))
        .show_ui(ui, |ui| {
            for b in Brdf::ALL {
                ui.selectable_value(&mut s.brdf, *b, b.name());
            }
        });
    // A specular strength left at one model's default takes the other's (--specular).
    if s.brdf != was && s.specular == crate::args::default_specular(was) {
        s.specular = crate::args::default_specular(s.brdf);
    }
    if s.brdf == Brdf::Ggx {
        let min = relief_render::MIN_ROUGHNESS;
        ui.add(egui::Slider::new(&mut s.roughness, min..=1.0).text("roughness"))
            .on_hover_text("times the material's roughness map; a glTF's or MTL's own factor wins");
        ui.add(egui::Slider::new(&mut s.metallic, 0.0..=1.0).text("metallic"))
            .on_hover_text("times the material's metallic map; a glTF's or MTL's own factor wins");
    }
    if props {
        ui.checkbox(&mut s.object_shadows, "object shadows");
    }
    // Tiling and the lighting terms, folded away: most comparisons leave them alone.
    egui::CollapsingHeader::new("surface: tiling, specular, ambient")
        .id_salt(format!("{label} surface"))
        .show(ui, |ui| {
            // The material's repeats (--uv-scale): one slider, keeping a U,V ratio given on the
            // command line.
            let mut tiling = s.uv_scale.x;
            ui.add(
                egui::Slider::new(&mut tiling, 0.25..=16.0)
                    .logarithmic(true)
                    .text("tiling"),
            );
            if tiling != s.uv_scale.x {
                s.uv_scale *= tiling / s.uv_scale.x;
            }
            if s.brdf == Brdf::BlinnPhong {
                ui.add(
                    egui::Slider::new(&mut s.shininess, 1.0..=1000.0)
                        .logarithmic(true)
                        .text("shininess"),
                );
            }
            ui.add(egui::Slider::new(&mut s.specular, 0.0..=2.0).text("specular"));
            // The ambient's strength, keeping its colour (--ambient RRGGBB@F).
            let level = s.ambient.max_element();
            let mut ambient = level;
            ui.add(egui::Slider::new(&mut ambient, 0.0..=0.5).text("ambient"));
            if ambient != level {
                s.ambient = if level > 0.0 {
                    s.ambient * (ambient / level)
                } else {
                    glam::Vec3::splat(ambient)
                };
            }
        });
}

/// Frame timing shown in the panel.
#[derive(Clone, Copy, Default)]
struct Stats {
    frame_ms: f32,
    render_ms: f32,
    /// GPU time of the scene passes, from timestamp queries (`None`: the adapter has none).
    gpu_ms: Option<f32>,
    /// The scene's size in pixels as drawn, and on screen (they differ below render scale 1).
    drawn: (u32, u32),
    shown: (u32, u32),
    /// An ambient occlusion bake is unfinished and its draft is shown, and its share done.
    baking: bool,
    bake_progress: f32,
}

/// Timestamp queries around the scene passes, read back without stalling: a frame's result is
/// picked up on a later frame, once its buffer has mapped.
struct GpuTimer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
    /// The read buffer is mapped or being mapped: do not write it this frame.
    in_flight: bool,
    mapped: Arc<std::sync::atomic::AtomicBool>,
    period_ns: f32,
}

impl GpuTimer {
    fn new(gpu: &Gpu) -> Option<GpuTimer> {
        if !gpu
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
        {
            return None;
        }
        let buffer = |usage, label| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 16,
                usage,
                mapped_at_creation: false,
            })
        };
        Some(GpuTimer {
            set: gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("relief view timing"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: buffer(
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                "relief view timing resolve",
            ),
            read: buffer(
                wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                "relief view timing read",
            ),
            in_flight: false,
            mapped: Arc::new(std::sync::atomic::AtomicBool::new(false)),
            period_ns: gpu.queue.get_timestamp_period(),
        })
    }

    /// The last finished measurement, if one has arrived since the previous call.
    fn poll(&mut self) -> Option<f32> {
        if !self.in_flight || !self.mapped.load(std::sync::atomic::Ordering::Acquire) {
            return None;
        }
        let ms = {
            let view = self.read.slice(..).get_mapped_range().ok()?;
            let t: &[u64] = bytemuck::cast_slice(&view);
            t[1].saturating_sub(t[0]) as f32 * self.period_ns / 1e6
        };
        self.read.unmap();
        self.in_flight = false;
        self.mapped
            .store(false, std::sync::atomic::Ordering::Release);
        Some(ms)
    }
}

fn panel_ui(ui: &mut egui::Ui, m: &mut Model, stats: &Stats) {
    ui.heading("relief");
    ui.label(format!(
        "frame {:.1} ms (CPU), scene recorded in {:.1} ms",
        stats.frame_ms, stats.render_ms
    ));
    ui.label(match stats.gpu_ms {
        Some(ms) => format!("GPU: scene {ms:.2} ms (timestamp queries)"),
        None => "GPU time: no timestamp queries on this adapter".to_string(),
    });
    if stats.baking {
        ui.label(format!(
            "baking ambient occlusion: {:.0} % (a coarser draft is shown meanwhile)",
            100.0 * stats.bake_progress
        ));
    }
    ui.add(
        egui::Slider::new(&mut m.render_scale, MIN_RENDER_SCALE..=1.0)
            .step_by(0.05)
            .text("resolution"),
    );
    ui.checkbox(&mut m.adaptive_resolution, "halve it while moving if slow")
        .on_hover_text(format!(
            "while the camera or a light moves, draw at half the resolution when frames at the \
             chosen one take over {ADAPTIVE_FRAME_MS} ms"
        ));
    if stats.drawn != stats.shown {
        ui.label(format!(
            "drawn at {}×{}, shown at {}×{}",
            stats.drawn.0, stats.drawn.1, stats.shown.0, stats.shown.1
        ));
    }
    ui.separator();
    let mut split = m.split.is_some();
    ui.checkbox(&mut split, "A/B split");
    if split != m.split.is_some() {
        m.split = split.then_some(0.5);
    }
    // Whether anything may cast object shadows: not a lone plane (which shadows nothing in
    // front of it; relief_render::shadow).
    let props = !m.props.is_empty() || !m.extra.is_empty() || !m.mesh_is_plane;
    shading_ui(
        ui,
        if split { "A (left)" } else { "Technique" },
        &mut m.a,
        props,
    );
    if split {
        ui.separator();
        shading_ui(ui, "B (right)", &mut m.b, props);
    }
    accuracy_ui(ui, m);
    ui.separator();
    ui.label(egui::RichText::new("Mesh and maps").strong());
    ui.label(format!("mesh: {}", m.mesh_name));
    // The --add objects, each part with its maps (a glTF's materials, a built-in's relief).
    for p in &m.props {
        ui.label(format!("object {}", crate::args::prop_summary(p)));
    }
    let mut tangents = m.tangents;
    egui::ComboBox::from_id_salt("tangents")
        .selected_text(format!("tangents: {}", tangents.name()))
        .show_ui(ui, |ui| {
            for t in TangentMethod::ALL {
                ui.selectable_value(&mut tangents, t, t.name());
            }
        });
    if tangents != m.tangents {
        m.tangents = tangents;
        let _ = m.reload_mesh(false);
    }
    let mut ny = m.normal_y;
    ui.horizontal(|ui| {
        ui.label("normal Y:");
        ui.selectable_value(&mut ny, NormalY::Up, "up (GL)");
        ui.selectable_value(&mut ny, NormalY::Down, "down (DX)");
    });
    if ny != m.normal_y {
        m.normal_y = ny;
        let _ = m.reload_material();
    }
    if ui
        .checkbox(&mut m.invert_height, "invert height (a depth map)")
        .changed()
    {
        let _ = m.reload_material();
    }
    if let Some(k) = m.matching_scale() {
        if ui
            .button(format!("height scale {k:.4}: as the normal map"))
            .on_hover_text("the scale at which the height map's slopes equal the normal map's")
            .clicked()
        {
            m.a.height_scale = k;
            m.b.height_scale = k;
        }
    }
    for (role, p) in [
        ("albedo", &m.files.albedo),
        ("normal", &m.files.normal),
        ("height", &m.files.height),
    ] {
        let from_alpha = role == "height" && m.material.sources.height_in_normal_alpha;
        let source = match (p, from_alpha) {
            (_, true) => m.material.sources.height_label().unwrap_or_default(),
            (Some(p), _) => p.display().to_string(),
            (None, _) if m.material_from_mesh => "the mesh's".to_string(),
            (None, _) => format!("built-in {}", m.builtin.0.name()),
        };
        ui.label(format!("{role}: {source}"));
    }
    // An ambient occlusion map, when there is one (from a file, or a glTF's occlusionTexture).
    if m.material.occlusion.is_some() {
        let source = match &m.files.occlusion {
            Some(p) => p.display().to_string(),
            None => "the mesh's".to_string(),
        };
        ui.label(format!("ambient occlusion: {source}"));
    }
    if m.material.emission.is_some() {
        let source = match &m.files.emissive {
            Some(p) => p.display().to_string(),
            None => "the mesh's".to_string(),
        };
        ui.label(format!("emission: {source}"));
    }
    // The built-in in use, if no maps are: choosing the one shown while maps are loaded
    // must bring it back, so it is shown only while in use.
    let in_use = m.builtin_in_use().then_some(m.builtin.0);
    let mut choice = in_use;
    egui::ComboBox::from_id_salt("builtin")
        .selected_text(match choice {
            Some(b) => format!("built-in: {}", b.name()),
            None => "built-in: (maps in use)".to_string(),
        })
        .show_ui(ui, |ui| {
            for b in relief_core::procedural::Builtin::ALL {
                ui.selectable_value(&mut choice, Some(b), b.name());
            }
        })
        .response
        .on_hover_text("draw a built-in material (the bench's scenes) instead of the maps");
    if let (Some(b), true) = (choice, choice != in_use) {
        let _ = m.use_builtin(BuiltinSpec(b, m.builtin.1));
    }
    if let Some((path, role)) = m.last_drop.clone() {
        let mut r = role;
        ui.horizontal(|ui| {
            ui.label("last drop as:");
            for c in [
                Role::Albedo,
                Role::Normal,
                Role::Height,
                Role::Occlusion,
                Role::Roughness,
                Role::Metallic,
                Role::Emissive,
            ] {
                ui.selectable_value(&mut r, c, c.name());
            }
        });
        if r != role {
            let _ = m.load_dropped(&path, Some(r));
        }
    }
    ui.label("drop images or an OBJ on the window");
    ui.separator();
    ui.label(egui::RichText::new("Lights").strong());
    ui.checkbox(&mut m.orbit_lights, "orbit (animate)");
    ui.checkbox(&mut m.spin, "turntable (turn the camera)");
    let mut remove = None;
    let mut make_directional = None;
    for (i, l) in m.lights.iter_mut().enumerate() {
        ui.horizontal(|ui| {
            ui.radio_value(&mut m.selected_light, i, format!("{}", i + 1));
            let mut c = l.color.to_array();
            ui.color_edit_button_rgb(&mut c);
            l.color = Vec3::from_array(c);
            ui.add(
                egui::DragValue::new(&mut l.intensity)
                    .range(0.0..=100.0)
                    .speed(0.05),
            );
            let mut sun = l.directional;
            if ui
                .checkbox(&mut sun, "sun")
                .on_hover_text("directional: the same direction everywhere, no fall-off")
                .changed()
            {
                make_directional = Some((i, sun));
            }
            if ui.small_button("x").clicked() {
                remove = Some(i);
            }
        });
        ui.horizontal(|ui| {
            for v in [&mut l.position.x, &mut l.position.y, &mut l.position.z] {
                ui.add(egui::DragValue::new(v).speed(0.01));
            }
            // Its own angular diameter (exact shadows' penumbrae), or the panel's light angle.
            let mut own = l.angle.is_some();
            if ui
                .checkbox(&mut own, "own angle")
                .on_hover_text("this light's angular diameter instead of the light angle above")
                .changed()
            {
                l.angle = own.then_some(l.angle.unwrap_or(1.0));
            }
            if let Some(a) = &mut l.angle {
                let max = relief_render::MAX_LIGHT_ANGLE;
                ui.add(
                    egui::DragValue::new(a)
                        .range(0.0..=max)
                        .speed(0.05)
                        .suffix("°"),
                );
            }
            if !l.directional {
                // A sphere light: its angle follows its distance (overrides the angle).
                let mut sphere = l.radius.is_some();
                if ui
                    .checkbox(&mut sphere, "sphere")
                    .on_hover_text("a sphere of this radius: nearer points see it wider")
                    .changed()
                {
                    l.radius = sphere.then_some(l.radius.unwrap_or(0.05));
                }
                if let Some(r) = &mut l.radius {
                    ui.add(egui::DragValue::new(r).range(0.001..=10.0).speed(0.002));
                }
            }
        });
    }
    if let Some((i, sun)) = make_directional {
        m.set_directional(i, sun);
    }
    if let Some(i) = remove {
        m.lights.remove(i);
        m.selected_light = m.selected_light.min(m.lights.len().saturating_sub(1));
    }
    if m.lights.len() < relief_render::MAX_LIGHTS && ui.button("add light").clicked() {
        m.lights.push(Light::default_light());
        m.selected_light = m.lights.len() - 1;
    }
    ui.separator();
    if let Some(msg) = &m.message {
        ui.colored_label(egui::Color32::from_rgb(255, 200, 120), msg);
    }
    if m.a.uv_scale != glam::Vec2::ONE || (m.split.is_some() && m.b.uv_scale != glam::Vec2::ONE) {
        for w in &m.seams {
            ui.colored_label(
                egui::Color32::from_rgb(255, 200, 120),
                format!("warning: {w}"),
            );
        }
    }
    ui.small("drag: orbit · shift/middle-drag: pan · wheel: zoom · right-drag: move light");
    ui.small("F frame · R reset · 1-7 technique · D debug view · S shadows · M measure accuracy · P/F12 screenshot · Esc quit");
}

/// Makes `slot` hold a `size` texture of `format` and `usage` (and its view), creating it where
/// it is missing or of another size; returns whether it did.
fn keep_sized(
    slot: &mut Option<(wgpu::Texture, wgpu::TextureView)>,
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> bool {
    if slot.as_ref().map(|(t, _)| (t.width(), t.height())) == Some((width, height)) {
        return false;
    }
    let t = relief_render::offscreen::target_texture(device, label, (width, height), format, usage);
    let v = t.create_view(&Default::default());
    *slot = Some((t, v));
    true
}

/// What the scene drawn into the viewer's scene texture shows: when it is the same, the texture is
/// shown again without drawing.
#[derive(Clone, PartialEq)]
struct SceneKey {
    orbit: Orbit,
    lights: Vec<Light>,
    a: Shading,
    b: Shading,
    split: Option<f32>,
    size: (u32, u32),
    uploads: u64,
}

/// Everything that needs the window and the GPU.
struct Running {
    window: Arc<winit::window::Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    renderer: Renderer,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    /// The frame is drawn here, then copied to the window: a screenshot reads the same pixels.
    frame: Option<(wgpu::Texture, wgpu::TextureView)>,
    /// The scene is drawn here (at the render scale), then onto the frame; it is kept, and
    /// drawn again only when `scene_key` changes.
    scaled: Option<(wgpu::Texture, wgpu::TextureView)>,
    scene_key: Option<SceneKey>,
    /// Whether this frame drew the scene (not only the panel).
    scene_fresh: bool,
    /// Counts the mesh and material uploads (a new upload is a new scene).
    uploads: u64,
    upscaler: relief_render::Upscaler,
    /// The camera and lights of the last frame, and when they last changed.
    last_view: (Orbit, Vec<Vec3>),
    moved_at: Instant,
    /// Whether the last frame drawn at the chosen render scale took over ADAPTIVE_FRAME_MS.
    slow: bool,
    /// Whether the last frame was drawn at the chosen render scale.
    at_chosen_scale: bool,
    /// The height scales and ambient occlusion radii (A, B) of the last frame, when they last
    /// changed, and the bakes' pacing.
    last_ao: [(f32, f32); 2],
    ao_changed_at: Option<Instant>,
    pacer: BakePacer,
    mesh: Option<GpuMesh>,
    material: Option<GpuMaterial>,
    /// The uploads of [`Model::extra`].
    extra: Vec<(GpuMesh, GpuMaterial)>,
    /// The uploads of [`Model::props`] (once: they never change).
    props: Option<Vec<(GpuMesh, GpuMaterial)>>,
    last: Instant,
    last_reload_check: Instant,
    /// When the window loop started (for --seconds).
    started: Instant,
    /// A frame is wanted now (input, a resize, an animation, egui), or at `repaint_at`
    /// (egui's delayed repaints, the return to full resolution after motion). Otherwise the
    /// viewer sleeps: a software rasteriser would spend every core redrawing an unchanged scene.
    dirty: bool,
    repaint_at: Option<Instant>,
    /// --seconds is up and a screenshot is wanted: one last frame writes it.
    finishing: bool,
    stats: Stats,
    timer: Option<GpuTimer>,
    frames: u32,
}

struct App {
    args: ViewArgs,
    model: Model,
    running: Option<Running>,
    result: Result<()>,
    screenshots: u32,
}

impl App {
    fn start(&mut self, el: &winit::event_loop::ActiveEventLoop) -> Result<()> {
        let attrs = winit::window::Window::default_attributes()
            .with_title("relief")
            .with_inner_size(winit::dpi::LogicalSize::new(
                self.args.size.0 as f64,
                self.args.size.1 as f64,
            ));
        let window = Arc::new(el.create_window(attrs).context("cannot open a window")?);
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = self.args.scene.backend.backends();
        // GL presents through the window system's EGL display: without the window's display
        // handle its adapter is surfaceless and cannot present to the window (no adapter found).
        desc.display = Some(Box::new(el.owned_display_handle()));
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(window.clone())
            .context("cannot create a drawing surface for the window")?;
        let gpu = Gpu::with_instance(instance, self.args.scene.backend, Some(&surface))?;
        if self.args.verbose {
            eprintln!("{}", gpu.describe());
        }
        self.model.hits_renderable =
            relief_render::accuracy::renders_into(&gpu, relief_render::accuracy::HIT_FORMAT);
        let size = window.inner_size();
        let caps = surface.get_capabilities(&gpu.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| anyhow!("the window surface offers no format"))?;
        // The frame is copied to the window where its surface allows (Vulkan), else drawn onto
        // it (GL's surface takes no copies).
        let copy_to_surface = caps.usages.contains(wgpu::TextureUsages::COPY_DST);
        let config = wgpu::SurfaceConfiguration {
            usage: if copy_to_surface {
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_DST
            } else {
                wgpu::TextureUsages::RENDER_ATTACHMENT
            },
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes[0],
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&gpu.device, &config);
        let renderer = Renderer::new(&gpu, format, self.args.msaa);
        let ctx = egui::Context::default();
        let egui_state = egui_winit::State::new(
            ctx,
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.max_texture_size() as usize),
        );
        let egui_renderer =
            egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::default());
        let timer = GpuTimer::new(&gpu);
        let upscaler = relief_render::Upscaler::new(&gpu.device, format);
        self.running = Some(Running {
            window,
            surface,
            config,
            gpu,
            renderer,
            egui_state,
            egui_renderer,
            frame: None,
            scaled: None,
            scene_key: None,
            scene_fresh: true,
            uploads: 0,
            upscaler,
            last_view: (
                self.model.orbit,
                self.model.lights.iter().map(|l| l.position).collect(),
            ),
            moved_at: Instant::now(),
            slow: false,
            at_chosen_scale: true,
            last_ao: [
                (self.model.a.height_scale, self.model.a.ao_radius),
                (self.model.b.height_scale, self.model.b.ao_radius),
            ],
            ao_changed_at: None,
            pacer: BakePacer::default(),
            mesh: None,
            material: None,
            extra: Vec::new(),
            props: None,
            last: Instant::now(),
            last_reload_check: Instant::now(),
            started: Instant::now(),
            dirty: true,
            repaint_at: None,
            finishing: false,
            stats: Stats::default(),
            timer,
            frames: 0,
        });
        Ok(())
    }

    /// One frame: input and panel (egui), scene (A, and B right of the divider), panel on top,
    /// copy to the window. Returns whether to exit.
    fn frame(&mut self) -> Result<bool> {
        let strict = self.args.scene.strict;
        let r = self.running.as_mut().unwrap();
        let m = &mut self.model;
        let now = Instant::now();
        // The ambient occlusion bakes' work this frame, if it drew the scene (BakePacer).
        let mut bake_work: Option<f64> = None;
        // Frames are drawn on demand, so the time since the last one may be an idle gap: an
        // animation advances by at most a tenth of a second per frame.
        let dt = now.duration_since(r.last).as_secs_f32().min(0.1);
        r.last = now;
        r.dirty = false;
        m.animate(dt);
        m.reload_changed();
        // Not while a button is held: dragging the height-scale slider would upload the
        // material at every step.
        if !r.egui_state.egui_ctx().input(|i| i.pointer.any_down()) {
            m.follow_height_scale();
        }
        // Uploads after loads. A material over the device limit is an error in the panel.
        if m.mesh_dirty || r.mesh.is_none() {
            r.uploads += 1;
            match GpuMesh::new(&r.gpu, &m.mesh, &m.mesh_name) {
                Ok(g) => r.mesh = Some(g),
                Err(e) => m.message = Some(e.to_string()),
            }
            r.extra.clear();
            for (i, (mesh, material)) in m.extra.iter_mut().enumerate() {
                let name = format!("{} (material {})", m.mesh_name, i + 2);
                if !strict {
                    material.fit_within(r.gpu.max_texture_size());
                }
                match GpuMesh::new(&r.gpu, mesh, &name)
                    .and_then(|g| Ok((g, GpuMaterial::new(&r.gpu, material)?)))
                {
                    Ok(g) => r.extra.push(g),
                    Err(e) => m.message = Some(e.to_string()),
                }
            }
            m.mesh_dirty = false;
        }
        if r.props.is_none() {
            match crate::upload_props(&r.gpu, &mut m.props, strict) {
                Ok((p, notes)) => {
                    if !notes.is_empty() {
                        m.message = Some(format!("warning: {}", notes.join("; ")));
                    }
                    r.props = Some(p);
                }
                Err(e) => {
                    m.message = Some(e.to_string());
                    r.props = Some(Vec::new());
                }
            }
        }
        if m.material_dirty || r.material.is_none() {
            r.uploads += 1;
            let notes = if strict {
                Vec::new()
            } else {
                m.material.fit_within(r.gpu.max_texture_size())
            };
            if !notes.is_empty() {
                m.message = Some(format!("warning: {}", notes.join("; ")));
            }
            match GpuMaterial::new(&r.gpu, &m.material) {
                Ok(g) => r.material = Some(g),
                Err(e) => m.message = Some(e.to_string()),
            }
            m.material_dirty = false;
        }
        let (w, h) = (r.config.width, r.config.height);
        let ppp = r.window.scale_factor() as f32;

        // --- egui: panel and input ---
        let raw = r.egui_state.take_egui_input(&r.window);
        let mut quit = false;
        let mut screenshot = false;
        let show_panel = self.args.panel;
        // The last frame of --frames or --seconds bakes whole (its screenshot is the finished
        // picture), so its panel does not say a bake is under way.
        let last_frame = self.args.frames.is_some_and(|n| r.frames + 1 >= n) || r.finishing;
        let stats = &Stats {
            baking: r.stats.baking && !last_frame,
            ..r.stats
        };
        let mut scene_rect =
            egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(w as f32 / ppp, h as f32 / ppp));
        let mut full = r.egui_state.egui_ctx().clone().run_ui(raw, |ui| {
            let ctx = ui.ctx().clone();
            for f in ctx.input(|i| i.raw.dropped_files.clone()) {
                let _ = m.load_dropped(f.path(), None);
            }
            if show_panel {
                egui::Panel::right("panel")
                    .default_size(300.0)
                    .show(ui, |ui| {
                        egui::ScrollArea::vertical().show(ui, |ui| panel_ui(ui, m, stats));
                    });
            }
            egui::CentralPanel::no_frame().show(ui, |ui| {
                let rect = ui.max_rect();
                scene_rect = rect;
                let resp = ui.allocate_rect(rect, egui::Sense::click_and_drag());
                let shift = ctx.input(|i| i.modifiers.shift);
                let d = resp.drag_delta();
                let delta = Vec2::new(d.x, d.y);
                let aspect = rect.width() / rect.height().max(1.0);
                // The divider: grab within 6 points of it.
                let mut on_divider = false;
                if let Some(f) = m.split {
                    let x = rect.left() + f * rect.width();
                    let near = resp
                        .interact_pointer_pos()
                        .or(resp.hover_pos())
                        .is_some_and(|p| (p.x - x).abs() < 6.0);
                    if near && resp.dragged_by(egui::PointerButton::Primary) {
                        on_divider = true;
                        if let Some(p) = resp.interact_pointer_pos() {
                            m.split = Some(((p.x - rect.left()) / rect.width()).clamp(0.0, 1.0));
                        }
                    }
                    ui.painter().line_segment(
                        [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
                        egui::Stroke::new(2.0, egui::Color32::WHITE),
                    );
                    let label = |t: &Shading| format!("{} ", t.technique.name());
                    ui.painter().text(
                        egui::pos2(x - 8.0, rect.top() + 8.0),
                        egui::Align2::RIGHT_TOP,
                        label(&m.a),
                        egui::FontId::proportional(16.0),
                        egui::Color32::WHITE,
                    );
                    ui.painter().text(
                        egui::pos2(x + 8.0, rect.top() + 8.0),
                        egui::Align2::LEFT_TOP,
                        label(&m.b),
                        egui::FontId::proportional(16.0),
                        egui::Color32::WHITE,
                    );
                }
                if !on_divider {
                    if resp.dragged_by(egui::PointerButton::Middle)
                        || (shift && resp.dragged_by(egui::PointerButton::Primary))
                    {
                        m.orbit.pan(delta, rect.height());
                    } else if resp.dragged_by(egui::PointerButton::Primary) {
                        m.orbit.rotate(delta);
                    } else if resp.dragged_by(egui::PointerButton::Secondary) {
                        if let Some(p) = resp.interact_pointer_pos() {
                            let ndc = Vec2::new(
                                (p.x - rect.left()) / rect.width() * 2.0 - 1.0,
                                1.0 - (p.y - rect.top()) / rect.height() * 2.0,
                            );
                            m.drag_light(ndc, aspect);
                        }
                    }
                }
                if resp.hovered() {
                    let scroll = ctx.input(|i| i.smooth_scroll_delta.y);
                    if scroll != 0.0 {
                        m.orbit.zoom(scroll);
                    }
                }
                // Light markers.
                let cam = m.orbit.camera();
                for (i, l) in m.lights.iter().enumerate() {
                    let at = m.light_marker(l);
                    if let Some(p) = project(&cam, aspect, at, rect.width(), rect.height()) {
                        let c = (l.color / l.color.max_element().max(1e-3)) * 255.0;
                        let pos = egui::pos2(rect.left() + p.x, rect.top() + p.y);
                        let color = egui::Color32::from_rgb(c.x as u8, c.y as u8, c.z as u8);
                        ui.painter().circle_filled(pos, 5.0, color);
                        if i == m.selected_light {
                            ui.painter().circle_stroke(
                                pos,
                                9.0,
                                egui::Stroke::new(1.5, egui::Color32::WHITE),
                            );
                        }
                    }
                }
            });
            // Keys (not while typing into a panel field).
            if !ctx.egui_wants_keyboard_input() {
                ctx.input(|i| {
                    use egui::Key;
                    let keys = [
                        Key::Num1,
                        Key::Num2,
                        Key::Num3,
                        Key::Num4,
                        Key::Num5,
                        Key::Num6,
                        Key::Num7,
                        Key::Num8,
                        Key::Num9,
                    ];
                    for (k, t) in keys.iter().zip(Technique::ALL) {
                        if i.key_pressed(*k) {
                            m.a.technique = *t;
                        }
                    }
                    if i.key_pressed(Key::D) {
                        let at = CYCLED_VIEWS
                            .iter()
                            .position(|v| *v == m.a.debug)
                            .unwrap_or(0);
                        m.a.debug = CYCLED_VIEWS[(at + 1) % CYCLED_VIEWS.len()];
                    }
                    if i.key_pressed(Key::S) {
                        let at = Shadows::ALL.iter().position(|v| *v == m.a.shadows);
                        m.a.shadows = Shadows::ALL[(at.unwrap_or(0) + 1) % Shadows::ALL.len()];
                    }
                    if i.key_pressed(Key::F) {
                        m.frame_mesh();
                    }
                    if i.key_pressed(Key::M) {
                        match m.accuracy_unavailable() {
                            None => m.measure = true,
                            Some(why) => m.message = Some(format!("cannot measure: {why}")),
                        }
                    }
                    if i.key_pressed(Key::R) {
                        m.reset_view();
                    }
                    if i.key_pressed(Key::P) || i.key_pressed(Key::F12) {
                        screenshot = true;
                    }
                    if i.key_pressed(Key::Escape) {
                        quit = true;
                    }
                });
            }
        });
        r.egui_state
            .handle_platform_output(&r.window, full.platform_output);
        let shapes = std::mem::take(&mut full.shapes);
        let jobs = r
            .egui_state
            .egui_ctx()
            .tessellate(shapes, full.pixels_per_point);

        // --- the frame texture ---
        keep_sized(
            &mut r.frame,
            &r.gpu.device,
            "relief view frame",
            (w, h),
            r.config.format,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let (frame_tex, frame_view) = r.frame.as_ref().unwrap();
        let t_render = Instant::now();
        let mut encoder = r
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        if let (Some(mesh), Some(material)) = (&r.mesh, &r.material) {
            let props = r.props.as_deref().unwrap_or_default();
            // Every object casts shadows (the relief's from the bottom of its relief: see
            // relief_render::shadow).
            // The relief's parts tile with --uv-scale; the --add objects keep their own UVs.
            let objects: Vec<Object> = std::iter::once((mesh, material, Mat4::IDENTITY, true))
                .chain(
                    r.extra
                        .iter()
                        .map(|(m, mat)| (m, mat, Mat4::IDENTITY, true)),
                )
                .chain(
                    props
                        .iter()
                        .zip(&m.props)
                        .map(|((g, mat), p)| (g, mat, p.model, false)),
                )
                .map(|(mesh, material, model, tiles)| Object {
                    mesh,
                    material,
                    model,
                    casts_shadow: true,
                    tiles,
                })
                .collect();
            // The scene fills the area left of the panel.
            let viewport = [
                (scene_rect.left() * ppp).round() as u32,
                (scene_rect.top() * ppp).round() as u32,
                ((scene_rect.width() * ppp).round() as u32).max(1),
                ((scene_rect.height() * ppp).round() as u32).max(1),
            ];
            // Its resolution: the chosen one, or half of it while the camera or a light moves
            // (and for a quarter of a second after) if frames at the chosen one are slow.
            let view_now = (m.orbit, m.lights.iter().map(|l| l.position).collect());
            if view_now != r.last_view {
                r.moved_at = now;
                r.last_view = view_now;
            }
            if r.at_chosen_scale && r.scene_fresh && !r.stats.baking {
                // The last frame drew the scene at the chosen resolution: was that slow?
                r.slow = r.stats.frame_ms.max(r.stats.gpu_ms.unwrap_or(0.0)) > ADAPTIVE_FRAME_MS;
            }
            let moving = now.duration_since(r.moved_at).as_secs_f32() < 0.25;
            let scale = frame_scale(m.render_scale, m.adaptive_resolution, moving, r.slow);
            r.at_chosen_scale = scale == m.render_scale;
            let (dw, dh) = scaled_size(viewport[2], viewport[3], scale);
            // Ambient occlusion bakes: drafts alone while a height scale or radius moves.
            let ao_now = [
                (m.a.height_scale, m.a.ao_radius),
                (m.b.height_scale, m.b.ao_radius),
            ];
            if ao_now != r.last_ao {
                r.ao_changed_at = Some(now);
                r.last_ao = ao_now;
            }
            let settling = r
                .ao_changed_at
                .is_some_and(|t| now.duration_since(t).as_secs_f32() < AO_SETTLE_SECONDS);
            // A screenshot's frame (the last of --frames or --seconds, or P) bakes whole.
            let shot =
                screenshot || self.args.frames.is_some_and(|n| r.frames + 1 >= n) || r.finishing;
            let pacing = (!shot).then(|| r.pacer.pacing(settling));
            r.renderer.set_ao_bake_pacing(pacing);
            r.stats.drawn = (dw, dh);
            r.stats.shown = (viewport[2], viewport[3]);
            if keep_sized(
                &mut r.scaled,
                &r.gpu.device,
                "relief view scene",
                (dw, dh),
                r.config.format,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            ) {
                r.scene_key = None;
            }
            let (_, target) = r.scaled.as_ref().unwrap();
            // The scene is drawn again only when something it shows changed: hovering over the
            // panel or typing into it repaints the panel alone.
            let key = SceneKey {
                orbit: m.orbit,
                lights: m.lights.clone(),
                a: m.a,
                b: m.b,
                split: m.split,
                size: (dw, dh),
                uploads: r.uploads,
            };
            // An unfinished bake is drawn on (or its draft replaced) in another frame.
            r.scene_fresh = r.scene_key.as_ref() != Some(&key) || r.stats.baking;
            let base = Scene {
                objects: &objects,
                camera: m.orbit.camera(),
                lights: &m.lights,
                shading: m.a,
                clear: m.background,
                scissor: None,
                viewport: None,
            };
            if std::mem::take(&mut m.measure) {
                let shadings: Vec<(&str, Shading)> = match m.split {
                    Some(_) => vec![("A ", m.a), ("B ", m.b)],
                    None => vec![("", m.a)],
                };
                let size = accuracy_size(viewport[2], viewport[3]);
                let rays = m.reference_rays();
                match measure_accuracy(&r.gpu, &base, &shadings, &m.material.height, size, rays) {
                    Ok(accuracy) => {
                        if self.args.verbose {
                            for line in &accuracy.lines {
                                eprintln!("accuracy: {line}");
                            }
                        }
                        m.accuracy = Some((m.accuracy_key(), accuracy));
                        m.heatmap_textures.clear();
                    }
                    Err(e) => m.message = Some(format!("{e:#}")),
                }
                // The panel shows the result in the next frame.
                r.dirty = true;
            }
            // Timestamps: the start of the first scene pass and the end of the last one.
            let timer = r.timer.as_ref().filter(|t| !t.in_flight && r.scene_fresh);
            if r.scene_fresh {
                let stamp = |begin: bool, end: bool| {
                    timer.map(|t| wgpu::RenderPassTimestampWrites {
                        query_set: &t.set,
                        beginning_of_pass_write_index: begin.then_some(0),
                        end_of_pass_write_index: end.then_some(1),
                    })
                };
                let split = m.split;
                r.renderer
                    .render_timed(&mut encoder, target, &base, stamp(true, split.is_none()));
                if let Some(f) = split {
                    let x = (f * dw as f32).round() as u32;
                    let b = Scene {
                        shading: m.b,
                        scissor: Some([x.min(dw), 0, dw.saturating_sub(x), dh]),
                        ..base
                    };
                    r.renderer
                        .render_timed(&mut encoder, target, &b, stamp(false, true));
                }
                r.scene_key = Some(key);
            }
            let bake = r.renderer.take_bake_report();
            if r.scene_fresh {
                r.stats.baking = bake.drew_draft;
                r.stats.bake_progress = bake.progress;
                bake_work = Some(bake.work);
            }
            // Onto the frame over the scene's area, stretched if drawn smaller (at render scale
            // 1, texel for texel).
            r.upscaler.draw(
                &r.gpu.device,
                &mut encoder,
                target,
                frame_view,
                viewport,
                base.clear,
            );
            if let Some(t) = timer {
                encoder.resolve_query_set(&t.set, 0..2, &t.resolve, 0);
                encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.read, 0, 16);
            }
        }
        let timed =
            r.timer.as_ref().is_some_and(|t| !t.in_flight) && r.mesh.is_some() && r.scene_fresh;
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [w, h],
            pixels_per_point: full.pixels_per_point,
        };
        // Drained: epaint checks (in debug builds) that every delta was applied.
        let mut textures = std::mem::take(&mut full.textures_delta);
        for (id, deltas) in textures.set.drain() {
            for delta in deltas {
                r.egui_renderer
                    .update_texture(&r.gpu.device, &r.gpu.queue, id, &delta);
            }
        }
        r.egui_renderer
            .update_buffers(&r.gpu.device, &r.gpu.queue, &mut encoder, &jobs, &screen);
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: frame_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            r.egui_renderer
                .render(&mut pass.forget_lifetime(), &jobs, &screen);
        }
        for id in textures.free.drain() {
            r.egui_renderer.free_texture(&id);
        }
        // To the window.
        let surface_tex = match r.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => Some(t),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                r.surface.configure(&r.gpu.device, &r.config);
                None
            }
            _ => None,
        };
        if let Some(st) = &surface_tex {
            if (st.texture.width(), st.texture.height()) == (w, h) {
                if r.config.usage.contains(wgpu::TextureUsages::COPY_DST) {
                    encoder.copy_texture_to_texture(
                        frame_tex.as_image_copy(),
                        st.texture.as_image_copy(),
                        wgpu::Extent3d {
                            width: w,
                            height: h,
                            depth_or_array_layers: 1,
                        },
                    );
                } else {
                    // Texel for texel: each pixel centre samples its texel's centre.
                    let view = st.texture.create_view(&Default::default());
                    r.upscaler.draw(
                        &r.gpu.device,
                        &mut encoder,
                        frame_view,
                        &view,
                        [0, 0, w, h],
                        [0.0, 0.0, 0.0, 1.0],
                    );
                }
            }
        }
        r.gpu.queue.submit([encoder.finish()]);
        if let Some(t) = r.timer.as_mut() {
            if timed {
                t.in_flight = true;
                let flag = t.mapped.clone();
                t.read.slice(..).map_async(wgpu::MapMode::Read, move |res| {
                    if res.is_ok() {
                        flag.store(true, std::sync::atomic::Ordering::Release);
                    }
                });
            }
            let _ = r.gpu.device.poll(wgpu::PollType::Poll);
            if let Some(ms) = t.poll() {
                r.stats.gpu_ms = Some(ms);
            }
        }
        if let Some(st) = surface_tex {
            r.window.pre_present_notify();
            r.gpu.queue.present(st);
        }
        r.stats.render_ms = t_render.elapsed().as_secs_f32() * 1e3;
        r.stats.frame_ms = now.elapsed().as_secs_f32() * 1e3;
        if let Some(work) = bake_work {
            r.pacer.frame_done(r.stats.frame_ms, work, r.stats.gpu_ms);
        }
        r.frames += 1;
        // What asks for the next frame: egui (at once, or after a delay), animated lights, and
        // the return to the chosen resolution once the view has stopped moving.
        let egui_delay = full
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .map(|v| v.repaint_delay);
        let mut later = |at: Instant| {
            r.repaint_at = Some(r.repaint_at.map_or(at, |t| t.min(at)));
        };
        match egui_delay {
            Some(d) if d.is_zero() => r.dirty = true,
            Some(d) if d < std::time::Duration::from_secs(3600) => later(now + d),
            _ => {}
        }
        // An unfinished bake: its next band at once, or once the sliders have settled.
        if r.stats.baking {
            match r.ao_changed_at {
                Some(t) if now.duration_since(t).as_secs_f32() < AO_SETTLE_SECONDS => {
                    later(t + std::time::Duration::from_secs_f32(AO_SETTLE_SECONDS + 0.01))
                }
                _ => r.dirty = true,
            }
        }
        if !r.at_chosen_scale {
            later(r.moved_at + std::time::Duration::from_millis(300));
        }
        if m.orbit_lights || m.spin {
            r.dirty = true;
        }

        let done = self.args.frames.is_some_and(|n| r.frames >= n) || r.finishing;
        if screenshot || (done && self.args.screenshot.is_some()) {
            let path = match (&self.args.screenshot, done) {
                (Some(p), true) => p.clone(),
                _ => {
                    self.screenshots += 1;
                    PathBuf::from(format!("relief-screenshot-{}.png", self.screenshots))
                }
            };
            let mut rgba = relief_render::read_texture(&r.gpu, frame_tex)?;
            if matches!(
                r.config.format,
                wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
            ) {
                for p in rgba.chunks_exact_mut(4) {
                    p.swap(0, 2);
                }
            }
            relief_core::image_io::save_png_rgba8(&path, w, h, &rgba)?;
            let msg = format!("screenshot written to {}", path.display());
            println!("{msg}");
            self.model.message = Some(msg);
        }
        Ok(quit || done)
    }
}

impl winit::application::ApplicationHandler for App {
    fn resumed(&mut self, el: &winit::event_loop::ActiveEventLoop) {
        if self.running.is_none() {
            if let Err(e) = self.start(el) {
                self.result = Err(e);
                el.exit();
            }
        }
    }

    fn window_event(
        &mut self,
        el: &winit::event_loop::ActiveEventLoop,
        _id: winit::window::WindowId,
        event: winit::event::WindowEvent,
    ) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        if r.egui_state.on_window_event(&r.window, &event).repaint {
            r.dirty = true;
        }
        match event {
            winit::event::WindowEvent::CloseRequested => el.exit(),
            winit::event::WindowEvent::Resized(size) => {
                r.dirty = true;
                r.config.width = size.width.max(1);
                r.config.height = size.height.max(1);
                r.surface.configure(&r.gpu.device, &r.config);
                r.window.request_redraw();
            }
            winit::event::WindowEvent::RedrawRequested => match self.frame() {
                Ok(true) => el.exit(),
                Ok(false) => {}
                Err(e) => {
                    self.result = Err(e);
                    el.exit();
                }
            },
            _ => {}
        }
    }

    fn about_to_wait(&mut self, el: &winit::event_loop::ActiveEventLoop) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        let now = Instant::now();
        if let Some(s) = self.args.seconds {
            if r.finishing || now.duration_since(r.started).as_secs_f32() >= s {
                if !r.finishing && self.args.verbose {
                    eprintln!("drew {} frames in {s} s", r.frames);
                }
                if self.args.screenshot.is_some() {
                    // The last frame writes it, then the loop ends.
                    r.finishing = true;
                    r.window.request_redraw();
                } else {
                    el.exit();
                }
                return;
            }
        }
        // Files on disk are looked at twice a second (a few `stat`s); a change wants a frame.
        let reload_every = std::time::Duration::from_millis(500);
        if now.duration_since(r.last_reload_check) >= reload_every {
            r.last_reload_check = now;
            if self.model.changed_on_disk() {
                r.dirty = true;
            }
        }
        if r.repaint_at.is_some_and(|t| now >= t) {
            r.repaint_at = None;
            r.dirty = true;
        }
        if self.args.frames.is_some() || r.dirty {
            // --frames runs the loop flat out (tests, screenshots).
            r.window.request_redraw();
            el.set_control_flow(winit::event_loop::ControlFlow::Poll);
        } else {
            let mut wake = r.last_reload_check + reload_every;
            if let Some(t) = r.repaint_at {
                wake = wake.min(t);
            }
            if let Some(s) = self.args.seconds {
                wake = wake.min(r.started + std::time::Duration::from_secs_f32(s));
            }
            el.set_control_flow(winit::event_loop::ControlFlow::WaitUntil(wake));
        }
    }
}

pub fn run(args: ViewArgs) -> Result<()> {
    if !(args.split.is_empty() || args.split.len() == 2) {
        bail!(
            "--split takes two techniques, A,B (got {})",
            args.split.len()
        );
    }
    if args.screenshot.is_some() && args.frames.is_none() && args.seconds.is_none() {
        bail!(
            "--screenshot needs --frames N or --seconds S (the screenshot is taken after N \
             frames or S seconds)"
        );
    }
    if let Some(p) = &args.screenshot {
        crate::args::check_output_is_not_input(p, &args.scene.input_paths())?;
    }
    args.scene.backend.check_platform()?;
    let techniques = match args.split[..] {
        [a, b] => vec![a, b],
        _ => vec![args.scene.technique],
    };
    // The panel can still switch to a technique they act on.
    for note in args.scene.unused_option_notes(&techniques) {
        eprintln!("note: {note}");
    }
    let mut model = Model::new(&args.scene)?;
    model.render_scale = args.render_scale;
    model.spin = args.spin;
    model.adaptive_resolution = args.adaptive_resolution;
    if let [a, b] = args.split[..] {
        model.a.technique = a;
        model.b.technique = b;
        model.split = Some(0.5);
    }
    let event_loop = winit::event_loop::EventLoop::new().map_err(|e| {
        anyhow!("cannot open a window ({e}); is a display available (DISPLAY / WAYLAND_DISPLAY)? Use `relief render` headless")
    })?;
    event_loop.set_control_flow(winit::event_loop::ControlFlow::Poll);
    let mut app = App {
        args,
        model,
        running: None,
        result: Ok(()),
        screenshots: 0,
    };
    event_loop.run_app(&mut app).context("window event loop")?;
    app.result
}

#[cfg(test)]
mod tests {
    use super::*;
    use relief_render::accuracy::ReferenceRays;

    /// Writes a normal map as an 8-bit RGB PNG (Y up), as a tool would.
    fn save_rgb_normals(path: &Path, n: &relief_core::NormalMap) {
        let rgb = n
            .encode_rgba8(NormalY::Up)
            .chunks(4)
            .flat_map(|c| [c[0], c[1], c[2]])
            .collect();
        image::RgbImage::from_raw(n.width, n.height, rgb)
            .unwrap()
            .save(path)
            .unwrap();
    }

    fn model() -> Model {
        Model::new(&crate::args::default_scene_args()).unwrap()
    }

    #[test]
    fn the_resolution_halves_only_while_a_slow_view_moves() {
        for (adaptive, moving, slow, want) in [
            (true, true, true, 0.4),
            (true, true, false, 0.8),
            (true, false, true, 0.8),
            (false, true, true, 0.8),
        ] {
            assert_eq!(frame_scale(0.8, adaptive, moving, slow), want);
        }
        // Never below the smallest scale, and the drawn size rounds, at least 1×1.
        assert_eq!(frame_scale(0.3, true, true, true), MIN_RENDER_SCALE);
        assert_eq!(scaled_size(972, 720, 0.25), (243, 180));
        assert_eq!(scaled_size(972, 720, 1.0), (972, 720));
        assert_eq!(scaled_size(1, 1, 0.25), (1, 1));
    }

    #[test]
    fn bake_bands_are_sized_to_fill_the_target_frame_time() {
        let mut p = BakePacer::default();
        // While settling: drafts, no bands.
        assert_eq!(p.pacing(true).band, 0.0);
        assert_eq!(p.pacing(false).band, p.band);
        assert_eq!(p.pacing(true).draft, DRAFT_BAKE_WORK);
        // A frame without bakes is the plain time (no timestamps).
        p.frame_done(40.0, 0.0, None);
        assert_eq!(p.plain_ms, 40.0);
        // 1e6 of work took 30 ms over the plain 40: the target's 60 ms over it is 2e6.
        p.band = 1e6;
        p.frame_done(70.0, 1e6, None);
        assert!((p.band - 2e6).abs() < 1.0, "{p:?}");
        // Far too slow: at most halved per frame, and never below 1e4.
        p.frame_done(1000.0, 2e6, None);
        assert!((p.band - 1e6).abs() < 1.0, "{p:?}");
        for _ in 0..40 {
            p.frame_done(1000.0, p.band, None);
        }
        assert_eq!(p.band, 1e4);
        // Far too quick: at most doubled.
        p.frame_done(41.0, 1e4, None);
        assert_eq!(p.band, 2e4);
        // GPU timestamps give the plain time while baking; a slow scene doubles the target.
        p.band = 1e6;
        p.frame_done(300.0, 1e6, Some(200.0));
        assert_eq!(p.plain_ms, 200.0);
        assert!((p.band - 2e6).abs() < 1.0, "{p:?}");
    }

    #[test]
    fn the_panel_swaps_built_in_materials_and_brings_one_back_over_dropped_maps() {
        use relief_core::procedural::Builtin;
        let dir = std::env::temp_dir().join(format!("relief-view-builtin-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut m = model();
        assert!(m.builtin_in_use());
        assert_eq!(m.material.name, "bricks");
        m.use_builtin(BuiltinSpec(Builtin::Noise, 64)).unwrap();
        assert_eq!(m.material.name, "noise");
        assert_eq!(m.material.height.width, 64);
        assert!(m.material_dirty);
        // Its normals are derived for the height scale in use.
        assert_eq!(
            m.material.normal,
            m.material
                .height
                .normals_at(m.a.height_scale, relief_core::height::Border::Wrap)
        );
        // A dropped map takes over; choosing a built-in again drops it.
        let albedo = dir.join("moss_albedo.png");
        image::RgbImage::from_pixel(8, 8, image::Rgb([40, 160, 60]))
            .save(&albedo)
            .unwrap();
        m.load_dropped(&albedo, None).unwrap();
        assert!(!m.builtin_in_use());
        assert_eq!(m.material.albedo.dimensions(), (8, 8));
        m.use_builtin(BuiltinSpec(Builtin::Noise, 64)).unwrap();
        assert!(m.builtin_in_use());
        assert_eq!(m.material.albedo.dimensions(), (64, 64));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn derived_normals_follow_the_height_scale_and_a_normal_maps_own_do_not() {
        use relief_core::procedural::Builtin;
        let derived = |m: &Model, scale| {
            m.material
                .height
                .normals_at(scale, relief_core::Border::Wrap)
        };
        let mut m = model();
        m.use_builtin(BuiltinSpec(Builtin::Dunes, 64)).unwrap();
        m.material_dirty = false;
        m.follow_height_scale();
        assert!(!m.material_dirty, "nothing changed, nothing to upload");
        m.a.height_scale = 0.12;
        m.follow_height_scale();
        assert!(m.material_dirty);
        assert_eq!(m.material.normal, derived(&m, 0.12));
        assert_ne!(m.material.normal, derived(&m, 0.05));
        // A normal map from a file is the file's at any scale.
        let dir = std::env::temp_dir().join(format!("relief-view-follow-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let normal = dir.join("wall_normal.png");
        save_rgb_normals(&normal, &derived(&m, 0.3));
        m.load_dropped(&normal, None).unwrap();
        let own = m.material.normal.clone();
        m.material_dirty = false;
        m.a.height_scale = 0.02;
        m.follow_height_scale();
        assert!(!m.material_dirty);
        assert_eq!(m.material.normal, own);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The number after `what` in an accuracy line.
    fn figure(line: &str, what: &str) -> f64 {
        let rest = &line[line.find(what).unwrap_or_else(|| panic!("{line}")) + what.len()..];
        rest.split([' ', ',']).next().unwrap().parse().unwrap()
    }

    #[test]
    fn the_panel_measures_each_sides_hit_error_against_the_cpu_reference() {
        use relief_core::procedural::Builtin;
        let mut m = model();
        m.use_builtin(BuiltinSpec(Builtin::Steps, 128)).unwrap();
        assert_eq!(m.accuracy_unavailable(), None);
        m.a.height_scale = 0.1;
        m.b = Shading {
            technique: Technique::Pom,
            ..m.a
        };
        let gpu = Gpu::new(relief_render::Backend::Vulkan).unwrap();
        let mesh = GpuMesh::new(&gpu, &m.mesh, "quad").unwrap();
        let material = GpuMaterial::new(&gpu, &m.material).unwrap();
        let objects = [Object {
            mesh: &mesh,
            material: &material,
            model: Mat4::IDENTITY,
            casts_shadow: false,
            tiles: true,
        }];
        let scene = Scene {
            objects: &objects,
            camera: m.orbit.camera(),
            lights: &m.lights,
            shading: m.a,
            clear: [0.0; 4],
            scissor: None,
            viewport: None,
        };
        let size = accuracy_size(972, 720);
        assert_eq!(size, (365, 270));
        let accuracy = measure_accuracy(
            &gpu,
            &scene,
            &[("A ", m.a), ("B ", m.b)],
            &m.material.height,
            size,
            ReferenceRays::Quad,
        )
        .unwrap();
        let lines = &accuracy.lines;
        // A heatmap per side, the view's size with the legend below it.
        assert_eq!(accuracy.heatmaps.len(), 2);
        for h in &accuracy.heatmaps {
            assert_eq!(h.width(), size.0);
            assert!(h.height() > size.1);
        }
        // POM's is hotter: mean red minus blue over the view.
        let warmth = |img: &image::RgbaImage| {
            let view = image::imageops::crop_imm(img, 0, 0, size.0, size.1).to_image();
            view.pixels()
                .map(|p| p.0[0] as f64 - p.0[2] as f64)
                .sum::<f64>()
        };
        assert!(warmth(&accuracy.heatmaps[1]) > warmth(&accuracy.heatmaps[0]));
        assert!(
            lines[0].starts_with("A exact:") && lines[1].starts_with("B pom:"),
            "{lines:?}"
        );
        // exact is the reference's hit within its bound; POM cuts the steps' corners.
        let (exact, pom) = (figure(&lines[0], "p99 "), figure(&lines[1], "p99 "));
        assert!(exact <= 0.5, "{lines:?}");
        assert!(pom > 2.0 * exact.max(0.5), "{lines:?}");
        assert!(figure(&lines[0], "over one; ") > 0.0);
        assert!(lines[2].contains("365×270"));
        // A and B tiled differently: each is measured against a reference of its own tiling.
        let tiled = Shading {
            uv_scale: glam::Vec2::splat(2.0),
            ..m.a
        };
        let small = (size.0 / 2, size.1 / 2);
        let both = measure_accuracy(
            &gpu,
            &scene,
            &[("A ", m.a), ("B ", tiled)],
            &m.material.height,
            small,
            ReferenceRays::Quad,
        )
        .unwrap()
        .lines;
        let (a, b) = (figure(&both[0], "p99 "), figure(&both[1], "p99 "));
        assert!(a <= 0.5 && b <= 0.5, "{both:?}");
        // The shader's own rays, read back, give the quad's reference: the same figures.
        let shader = measure_accuracy(
            &gpu,
            &scene,
            &[("A ", m.a), ("B ", m.b)],
            &m.material.height,
            size,
            ReferenceRays::Shader,
        )
        .unwrap()
        .lines;
        let (exact_s, pom_s) = (figure(&shader[0], "p99 "), figure(&shader[1], "p99 "));
        assert!(exact_s <= 0.5, "{shader:?}");
        assert!(
            (pom_s - pom).abs() <= 0.05 * pom + 0.1,
            "{shader:?} against {lines:?}"
        );
        // Nor where the float target cannot be rendered (GL), nor under several materials;
        // other meshes are measured along the shader's rays.
        m.hits_renderable = false;
        assert!(m.accuracy_unavailable().unwrap().contains("RGBA32F"));
        m.hits_renderable = true;
        m.mesh_spec = MeshSpec::Torus;
        assert_eq!(m.accuracy_unavailable(), None);
        assert_eq!(m.reference_rays(), ReferenceRays::Shader);
        m.extra.push((Mesh::quad(), m.material.clone()));
        assert!(m
            .accuracy_unavailable()
            .unwrap()
            .contains("several materials"));
    }

    #[test]
    fn the_turntable_turns_the_camera_as_render_turntable_does() {
        let mut m = model();
        let before = m.orbit;
        m.animate(1.0);
        assert_eq!(m.orbit, before, "still unless asked");
        m.spin = true;
        m.animate(0.5);
        let turned = (m.orbit.yaw - before.yaw).rem_euclid(std::f32::consts::TAU);
        assert!((turned - 0.5 * SPIN_RATE).abs() < 1e-5);
        assert_eq!(
            (m.orbit.pitch, m.orbit.distance, m.orbit.target),
            (before.pitch, before.distance, before.target)
        );
        // The same way round as --turntable's frames (right-handed about +Y): a quarter turn
        // of yaw is frame 1 of a four-frame turn.
        let turntable = crate::args::Turntable {
            frames: 4,
            swing: None,
        };
        let want = turntable.camera(before.camera(), 1).eye;
        let quarter = Orbit {
            yaw: before.yaw + std::f32::consts::FRAC_PI_2,
            ..before
        }
        .eye();
        assert!((quarter - want).length() < 1e-4, "{quarter} against {want}");
    }

    #[test]
    fn roles_are_guessed_from_names() {
        // Meshes by extension; images as relief_core::material::guess_map_role says (tested
        // there in full).
        let g = |n: &str| guess_role(Path::new(n));
        assert_eq!(g("model.OBJ"), Some(Role::Mesh));
        assert_eq!(g("scene.glb"), Some(Role::Mesh));
        assert_eq!(g("scene.gltf"), Some(Role::Mesh));
        assert_eq!(g("rock_albedo.png"), Some(Role::Albedo));
        assert_eq!(g("Wall_Normal_DX.png"), Some(Role::Normal));
        assert_eq!(g("wall_disp.png"), Some(Role::Height));
        assert_eq!(g("Wall_AO.png"), Some(Role::Occlusion));
        assert_eq!(g("pipe_Roughness.png"), Some(Role::Roughness));
        assert_eq!(g("pipe_metalness.png"), Some(Role::Metallic));
        assert_eq!(g("pipe_ORM.png"), Some(Role::MetallicRoughness));
        assert_eq!(g("holiday.png"), None);
    }

    #[test]
    fn dropped_ggx_maps_join_the_material_in_use() {
        let dir = std::env::temp_dir().join(format!("relief-view-ggx-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let orm = dir.join("pipe_orm.png");
        image::RgbImage::from_pixel(4, 4, image::Rgb([255, 51, 204]))
            .save(&orm)
            .unwrap();
        // On the built-in bricks: they stay, with roughness 0.2 and metalness 0.8.
        let mut m = model();
        let albedo = m.material.albedo.clone();
        assert_eq!(m.load_dropped(&orm, None).unwrap(), Role::MetallicRoughness);
        assert!(m.material.albedo == albedo && m.material_dirty);
        let (r, mt) = (m.material.roughness.as_ref(), m.material.metallic.as_ref());
        assert!((r.unwrap().data[0] - 0.2).abs() < 1e-6);
        assert!((mt.unwrap().data[0] - 0.8).abs() < 1e-6);
        // A separate roughness map replaces that one's roughness alone.
        let rough = dir.join("pipe_roughness.png");
        image::GrayImage::from_pixel(4, 4, image::Luma([102]))
            .save(&rough)
            .unwrap();
        assert_eq!(m.load_dropped(&rough, None).unwrap(), Role::Roughness);
        assert!((m.material.roughness.as_ref().unwrap().data[0] - 0.4).abs() < 1e-6);
        assert!((m.material.metallic.as_ref().unwrap().data[0] - 0.8).abs() < 1e-6);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_dropped_emission_map_joins_the_material_in_use() {
        let dir = std::env::temp_dir().join(format!("relief-view-glow-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let glow = dir.join("lamp_emissive.png");
        image::RgbImage::from_pixel(4, 4, image::Rgb([250, 200, 20]))
            .save(&glow)
            .unwrap();
        // On the built-in bricks: they stay, glowing with it at factor 1.
        let mut m = model();
        let albedo = m.material.albedo.clone();
        assert!(m.material.emission.is_none());
        assert_eq!(m.load_dropped(&glow, None).unwrap(), Role::Emissive);
        assert!(m.material.albedo == albedo && m.material_dirty);
        let e = m.material.emission.as_ref().expect("emission");
        assert_eq!(e.factor, [1.0; 3]);
        assert_eq!(
            e.map.as_ref().unwrap().get_pixel(0, 0).0,
            [250, 200, 20, 255]
        );
        assert_eq!(m.files.emissive.as_deref(), Some(glow.as_path()));
        // And it is watched for edits like the other maps.
        assert!(m.files.seen.iter().any(|(p, _)| p == &glow));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_dropped_occlusion_map_multiplies_the_material_in_use_and_keeps_its_maps() {
        let dir = std::env::temp_dir().join(format!("relief-view-ao-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ao = dir.join("wall_ao.png");
        image::GrayImage::from_pixel(8, 8, image::Luma([64]))
            .save(&ao)
            .unwrap();
        let quarter = |m: &Material| {
            let o = m.occlusion.as_ref().expect("an occlusion map");
            (o.width, (o.data[0] - 64.0 / 255.0).abs() < 1e-6)
        };
        // On the built-in bricks: they stay (their albedo is still the built-in's), with it.
        let mut m = model();
        let albedo = m.material.albedo.clone();
        assert!(m.material.occlusion.is_none());
        assert_eq!(m.load_dropped(&ao, None).unwrap(), Role::Occlusion);
        assert_eq!(quarter(&m.material), (8, true));
        assert!(m.material.albedo == albedo && m.material_dirty);
        assert_eq!(m.files.occlusion.as_deref(), Some(ao.as_path()));
        // On a glTF's own materials: each keeps its colour and takes the map.
        let path = write_two_material_gltf(&dir);
        assert_eq!(m.load_dropped(&path, None).unwrap(), Role::Mesh);
        assert_eq!(m.load_dropped(&ao, None).unwrap(), Role::Occlusion);
        assert!(m.material_from_mesh);
        assert!(red(&m.material) && green(&m.extra[0].1));
        assert_eq!(quarter(&m.material), (8, true));
        assert_eq!(quarter(&m.extra[0].1), (8, true));
        // A bad one keeps the scene as it was and says which file.
        let bad = dir.join("bad_ao.png");
        std::fs::write(&bad, b"not a png").unwrap();
        assert!(m.load_dropped(&bad, None).is_err());
        assert_eq!(m.files.occlusion.as_deref(), Some(ao.as_path()));
        assert!(m.message.as_deref().unwrap_or("").contains("bad_ao.png"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_dropped_depth_map_is_warned_about_and_the_checkbox_fixes_it() {
        let dir = std::env::temp_dir().join(format!("relief-view-depth-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // The built-in bricks' normal map beside their depth map (1 - h).
        let bricks = Material::bricks(128);
        let normal = dir.join("wall_normal.png");
        save_rgb_normals(&normal, &bricks.normal);
        let depth = dir.join("wall_depth.png");
        let levels: Vec<u16> = bricks
            .height
            .to_luma16()
            .iter()
            .map(|h| 65535 - h)
            .collect();
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(128, 128, levels)
            .unwrap()
            .save(&depth)
            .unwrap();
        let mut m = model();
        m.load_dropped(&normal, None).unwrap();
        m.load_dropped(&depth, None).unwrap();
        let msg = m.message.clone().unwrap();
        assert!(
            msg.contains("loaded") && msg.contains("wall_depth.png looks inverted"),
            "{msg}"
        );
        // What the panel's checkbox does: reload inverted; the warning goes.
        m.invert_height = true;
        m.reload_material().unwrap();
        assert_eq!(m.message, None);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_height_scale_matching_the_normal_map_is_offered() {
        let dir = std::env::temp_dir().join(format!("relief-view-scale-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // Normals derived at 0.03 beside their height map, opened at the default 0.05.
        let bricks = Material::bricks(128);
        let height = dir.join("wall_height.png");
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(128, 128, bricks.height.to_luma16())
            .unwrap()
            .save(&height)
            .unwrap();
        let normal = dir.join("wall_normal.png");
        save_rgb_normals(
            &normal,
            &bricks.height.normals_at(0.03, relief_core::Border::Wrap),
        );
        let args = SceneArgs {
            normal: Some(normal),
            height: Some(height),
            ..crate::args::default_scene_args()
        };
        let mut m = Model::new(&args).unwrap();
        let k = m.matching_scale().unwrap();
        assert!((k / 0.03 - 1.0).abs() < 0.05, "{k}");
        // Without a normal map of its own (the built-in bricks), there is nothing to match.
        m = model();
        assert_eq!(m.matching_scale(), None);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_bad_dropped_file_keeps_the_scene_and_says_why() {
        let dir = std::env::temp_dir().join(format!("relief-view-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut m = model();
        let before = (m.material.name.clone(), m.material.normal.clone());
        // Corrupt image, correctly named.
        let bad = dir.join("wall_normal.png");
        std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot really").unwrap();
        assert!(m.load_dropped(&bad, None).is_err());
        let msg = m.message.clone().unwrap();
        assert!(
            msg.contains("wall_normal.png") && msg.contains("not a readable image"),
            "{msg}"
        );
        assert_eq!((m.material.name.clone(), m.material.normal.clone()), before);
        // A name that says nothing.
        assert!(m.load_dropped(&dir.join("holiday.png"), None).is_err());
        assert!(m.message.clone().unwrap().contains("role"));
        // A broken OBJ keeps the old mesh.
        let obj = dir.join("broken.obj");
        std::fs::write(&obj, "v 0 0 0\nf 1 2 3\n").unwrap();
        let mesh_before = m.mesh.clone();
        assert!(m.load_dropped(&obj, None).is_err());
        assert_eq!(m.mesh, mesh_before);
        assert_eq!(m.mesh_spec, MeshSpec::Quad);
        // A good file loads in its role, and a wrong guess can be corrected.
        let good = dir.join("wall_albedo.png");
        image::RgbImage::from_pixel(4, 4, image::Rgb([10, 200, 30]))
            .save(&good)
            .unwrap();
        assert_eq!(m.load_dropped(&good, None).unwrap(), Role::Albedo);
        assert_eq!(m.material.albedo.get_pixel(0, 0).0, [10, 200, 30, 255]);
        assert!(m.material_dirty);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Two triangles side by side, each its own primitive with its own material (red, green),
    /// geometry in an external .bin.
    fn write_two_material_gltf(dir: &Path) -> PathBuf {
        let tri = |x: f32| [[x, 0.0, 0.0], [x + 1.0, 0.0, 0.0], [x, 0.0, -1.0]];
        let mut bin = Vec::new();
        for x in [-1.5, 0.5] {
            for p in tri(x) {
                bin.extend(p.iter().flat_map(|v| v.to_le_bytes()));
            }
        }
        for _ in 0..6 {
            bin.extend([0.0f32, 1.0, 0.0].iter().flat_map(|v| v.to_le_bytes()));
        }
        for _ in 0..2 {
            for uv in [[0.0f32, 1.0], [1.0, 1.0], [0.0, 0.0]] {
                bin.extend(uv.iter().flat_map(|v| v.to_le_bytes()));
            }
        }
        std::fs::write(dir.join("two.bin"), &bin).unwrap();
        let prim = |i: usize, m: usize| {
            format!(
                r#"{{"attributes": {{"POSITION": {}, "NORMAL": {}, "TEXCOORD_0": {}}}, "material": {m}}}"#,
                i,
                2 + i,
                4 + i
            )
        };
        let view = |i: usize, off: usize, len: usize| {
            format!(r#"{{"buffer": 0, "byteOffset": {off}, "byteLength": {len}}}"#)
                + if i < 5 { "," } else { "" }
        };
        let acc = |i: usize, ty: &str, minmax: &str| {
            format!(
                r#"{{"bufferView": {i}, "componentType": 5126, "count": 3, "type": "{ty}"{minmax}}}"#
            ) + if i < 5 { "," } else { "" }
        };
        let json = format!(
            r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
 "meshes": [{{"primitives": [{}, {}]}}],
 "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.9, 0.05, 0.05, 1]}}}},
               {{"pbrMetallicRoughness": {{"baseColorFactor": [0.05, 0.9, 0.05, 1]}}}}],
 "buffers": [{{"uri": "two.bin", "byteLength": {}}}],
 "bufferViews": [{} {} {} {} {} {}],
 "accessors": [{} {} {} {} {} {}]}}"#,
            prim(0, 0),
            prim(1, 1),
            bin.len(),
            view(0, 0, 36),
            view(1, 36, 36),
            view(2, 72, 36),
            view(3, 108, 36),
            view(4, 144, 24),
            view(5, 168, 24),
            acc(0, "VEC3", r#", "min": [-1.5, 0, -1], "max": [-0.5, 0, 0]"#),
            acc(1, "VEC3", r#", "min": [0.5, 0, -1], "max": [1.5, 0, 0]"#),
            acc(2, "VEC3", ""),
            acc(3, "VEC3", ""),
            acc(4, "VEC2", ""),
            acc(5, "VEC2", ""),
        );
        let path = dir.join("two.gltf");
        std::fs::write(&path, json).unwrap();
        path
    }

    /// The two-material glTF's colours: material 0 red, material 1 green.
    fn red(m: &Material) -> bool {
        let p = m.albedo.get_pixel(0, 0).0;
        p[0] > p[1] + 100
    }

    fn green(m: &Material) -> bool {
        let p = m.albedo.get_pixel(0, 0).0;
        p[1] > p[0] + 100
    }

    #[test]
    fn a_dropped_multi_material_gltf_brings_each_material() {
        let dir = std::env::temp_dir().join(format!("relief-view-gltf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = write_two_material_gltf(&dir);
        // Dropped: the first material's triangle is the mesh, with that material; the other
        // triangle is an extra object with its own.
        let mut m = model();
        assert_eq!(m.load_dropped(&path, None).unwrap(), Role::Mesh);
        assert_eq!(m.mesh.indices.len(), 3);
        assert!(red(&m.material), "{:?}", m.material.albedo.get_pixel(0, 0));
        assert_eq!(m.extra.len(), 1);
        assert!(green(&m.extra[0].1));
        assert!(m.mesh_dirty && m.material_dirty);
        // A tangent-method change reloads both objects and keeps the materials.
        m.tangents = TangentMethod::UvGradient;
        m.reload_mesh(false).unwrap();
        assert_eq!(m.extra.len(), 1);
        assert!(red(&m.material));
        // Opened from the command line: the same split.
        let args = SceneArgs {
            mesh: MeshSpec::Gltf(path.clone()),
            ..crate::args::default_scene_args()
        };
        let m = Model::new(&args).unwrap();
        assert_eq!(m.extra.len(), 1);
        assert!(red(&m.material) && green(&m.extra[0].1));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_gltf_keeps_its_materials_through_panel_changes_and_takes_a_height_map() {
        let dir = std::env::temp_dir().join(format!("relief-view-gltf-h-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = write_two_material_gltf(&dir);
        let height = dir.join("wall_height.png");
        image::GrayImage::from_fn(16, 16, |x, _| image::Luma([(x * 16) as u8]))
            .save(&height)
            .unwrap();
        let args = SceneArgs {
            mesh: MeshSpec::Gltf(path.clone()),
            height: Some(height.clone()),
            ..crate::args::default_scene_args()
        };
        let mut m = Model::new(&args).unwrap();
        // --height with a glTF: its materials stay, each with the height map (and normals
        // derived from it, since these materials have no normal map).
        assert!(red(&m.material) && green(&m.extra[0].1));
        for mat in [&m.material, &m.extra[0].1] {
            assert_eq!(mat.height.width, 16);
            assert!(mat.normal.texels.iter().any(|n| n.x.abs() > 0.01));
        }
        let h5 = m.material.height.data[5];
        // The panel's "invert height" and "normal Y" reload from the glTF, not from bare files
        // (which would lose its embedded colours).
        m.invert_height = true;
        m.reload_material().unwrap();
        assert!(red(&m.material) && green(&m.extra[0].1));
        assert!((m.material.height.data[5] - (1.0 - h5)).abs() < 1e-6);
        m.normal_y = NormalY::Down;
        m.reload_material().unwrap();
        assert!(red(&m.material) && green(&m.extra[0].1));
        // Without --height, a height map dropped on the glTF is added the same way.
        let args = SceneArgs {
            mesh: MeshSpec::Gltf(path.clone()),
            ..crate::args::default_scene_args()
        };
        let mut m = Model::new(&args).unwrap();
        assert_eq!(m.load_dropped(&height, None).unwrap(), Role::Height);
        assert!(red(&m.material) && m.material.height.width == 16);
        assert!(green(&m.extra[0].1) && m.extra[0].1.height.width == 16);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn files_changed_on_disk_are_reloaded() {
        let dir = std::env::temp_dir().join(format!("relief-hot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a_albedo.png");
        image::RgbImage::from_pixel(2, 2, image::Rgb([1, 2, 3]))
            .save(&p)
            .unwrap();
        let mut m = model();
        m.load_dropped(&p, None).unwrap();
        assert!(!m.changed_on_disk());
        std::thread::sleep(std::time::Duration::from_millis(20));
        image::RgbImage::from_pixel(2, 2, image::Rgb([9, 8, 7]))
            .save(&p)
            .unwrap();
        // Force a different mtime even on coarse file systems.
        let later = SystemTime::now() + std::time::Duration::from_secs(5);
        std::fs::File::options()
            .write(true)
            .open(&p)
            .unwrap()
            .set_modified(later)
            .unwrap();
        assert!(m.changed_on_disk());
        m.reload_changed();
        assert_eq!(m.material.albedo.get_pixel(0, 0).0, [9, 8, 7, 255]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn orbit_round_trips_the_camera_and_zooms() {
        let c = Camera::new(Vec3::new(0.3, 1.2, 1.7), Vec3::new(0.0, 0.0, 0.1), 45.0);
        let o = Orbit::from_camera(&c);
        assert!((o.eye() - c.eye).length() < 1e-5);
        let mut z = o;
        z.zoom(100.0);
        assert!(z.distance < o.distance);
        let mut r = o;
        r.rotate(Vec2::new(50.0, 0.0));
        assert!((r.distance - o.distance).abs() < 1e-5 && (r.eye() - o.eye()).length() > 0.1);
    }

    #[test]
    fn a_sun_shines_from_its_marker_and_is_dragged_by_it() {
        let mut m = model();
        let before = m.lights[0].position;
        // Point -> directional -> point keeps the light where it was.
        m.set_directional(0, true);
        let sun = m.lights[0];
        assert!(sun.directional);
        let toward = (before - m.orbit.target).normalize();
        assert!(sun.position.normalize().dot(toward) > 0.9999);
        // Dragged to the screen centre: its marker lands on the view axis, and it then shines
        // from there toward the target.
        m.drag_light(Vec2::ZERO, 16.0 / 9.0);
        let l = m.lights[0];
        assert!(l.directional);
        let c = m.orbit.camera();
        let marker = m.light_marker(&l);
        let axis = (c.target - c.eye).normalize();
        assert!((marker - c.eye).normalize().dot(axis) > 0.9999, "{marker}");
        assert!(
            l.position
                .normalize()
                .dot((marker - m.orbit.target).normalize())
                > 0.9999
        );
        m.set_directional(0, false);
        assert!(!m.lights[0].directional);
        assert!((m.lights[0].position - marker).length() < 1e-4);
    }

    #[test]
    fn a_sun_toward_the_camera_stays_in_front_of_it_when_zoomed_in() {
        let mut m = model();
        m.set_directional(0, true);
        // Zoomed in to a fifth of the scene's radius, a sun right behind the camera.
        m.orbit.distance = m.radius * 0.2;
        let c = m.orbit.camera();
        m.lights[0].position = (c.eye - c.target).normalize();
        let marker = m.light_marker(&m.lights[0]);
        let ahead = (marker - c.eye).dot((c.target - c.eye).normalize());
        assert!(ahead > 0.0, "marker {marker} is behind the eye {}", c.eye);
        // Far out, it stays at the scene's edge.
        m.orbit.distance = m.radius * 10.0;
        let marker = m.light_marker(&m.lights[0]);
        assert!(((marker - m.orbit.target).length() - m.radius * 1.5).abs() < 1e-4);
    }

    #[test]
    fn dragging_a_light_moves_it_under_the_cursor() {
        let mut m = model();
        let y = m.lights[0].position.y;
        // The ray through the screen centre meets the light's plane on the view axis.
        m.drag_light(Vec2::ZERO, 16.0 / 9.0);
        let p = m.lights[0].position;
        assert!((p.y - y).abs() < 1e-6);
        let c = m.orbit.camera();
        let to = (p - c.eye).normalize();
        let axis = (c.target - c.eye).normalize();
        assert!(to.dot(axis) > 0.9999, "{p}");
    }
}
