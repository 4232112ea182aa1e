//! The viewer's state without a window ([`Model`]): the scene, the panel's settings and their
//! edits. Everything here is tested without a display.

use super::*;
use crate::args::{BuiltinSpec, MeshSpec, SceneArgs};
use anyhow::Result;
use glam::{Vec2, Vec3, Vec4};
use relief_core::{Material, Mesh, NormalY, TangentMethod};
use relief_render::{Light, Shading, Technique};
use std::path::PathBuf;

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
    pub(super) normal_alpha: relief_core::material::NormalAlpha,
    pub material: Material,
    /// Half the mesh's bounding diagonal (for the sun markers; the bounds walk every vertex, so
    /// they are not recomputed per frame).
    pub(super) radius: f32,
    /// A multi-material glTF's other materials: more objects, each with its own material
    /// (uploaded with the mesh).
    pub extra: Vec<(Mesh, Material)>,
    /// The --add objects, each with its own model matrix (kept through mesh reloads).
    pub props: Vec<crate::args::Prop>,
    /// Whether [`Model::material`] is the glTF mesh's own (reloaded with it when the file
    /// changes, or when a panel setting changes how its maps are read) rather than maps given
    /// or dropped.
    pub(super) material_from_mesh: bool,
    /// A height map added to the glTF's own materials (`--height` with a glTF mesh).
    pub(super) gltf_height: Option<PathBuf>,
    /// The height map against the normal map (both from files), checked when they load: for
    /// warnings and the panel's height-scale button.
    pub(super) check: Option<crate::args::MapCheck>,
    pub(super) files: Files,
    /// The material drawn when no maps are loaded (`--builtin`, or the panel's choice).
    pub builtin: BuiltinSpec,
    /// The height scale the normal map was derived for, where it is derived from the height
    /// map (a built-in material, or a height map without a normal map); it follows A's
    /// height scale ([`Model::follow_height_scale`]). `None`: the normal map is its own.
    pub(super) normals_scale: Option<f32>,
    pub lights: Vec<Light>,
    pub selected_light: usize,
    pub orbit_lights: bool,
    /// The camera turns about the vertical through its target (a turntable).
    pub spin: bool,
    pub a: Shading,
    pub b: Shading,
    /// The linear clear colour (--background).
    pub background: [f64; 4],
    /// The environment (`--env`), uploaded when the window opens; `env_on` switches it.
    pub environment: Option<relief_core::env::Environment>,
    /// Whether the environment lights the scene (the panel's checkbox).
    pub env_on: bool,
    /// A new environment was loaded (a drop): the window uploads it.
    pub env_dirty: bool,
    /// The maps that do not tile ([`crate::args::seam_warnings`]): shown while A or B tiles.
    pub seams: Vec<String>,
    /// Divider position as a fraction of the scene's width; `None`: no split.
    pub split: Option<f32>,
    pub orbit: Orbit,
    pub(super) home: Orbit,
    /// A glTF file's cameras, labelled as `--camera` names them (the panel's cameras menu).
    pub file_cameras: Vec<(String, relief_render::Camera)>,
    /// The last load error (shown in the panel), or an informational line.
    pub message: Option<String>,
    /// What the mesh file's loader said should be seen ([`crate::args::MeshParts::notice`]).
    pub(super) mesh_notice: Option<String>,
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
    pub(super) heatmap_textures: Vec<egui::TextureHandle>,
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
        let notice = cpu.notice.clone();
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
            env_on: cpu.environment.is_some(),
            env_dirty: false,
            environment: cpu.environment,
            seams: Vec::new(),
            split: None,
            orbit,
            home: orbit,
            file_cameras: cpu.file_cameras,
            message: None,
            mesh_notice: notice.clone(),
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
        if notice.is_some() {
            m.message = notice;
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
    pub(super) fn maps_disagree(&self) -> Option<String> {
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

    /// A's height scale, if the normal map was just derived from the height map for it: not
    /// a mesh's own materials (a glTF's maps, its other objects), and no normal map file.
    pub(super) fn derived_normals_scale(&self) -> Option<f32> {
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
            self.material.sources.normal_8bit = false;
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

    pub fn reset_view(&mut self) {
        self.orbit = self.home;
    }

    /// Views through the file's camera `i` ([`Model::file_cameras`]): the orbit starts from
    /// it (an orthographic one stays orthographic).
    pub fn use_file_camera(&mut self, i: usize) {
        if let Some((label, c)) = self.file_cameras.get(i) {
            self.orbit = Orbit::from_camera(c);
            self.message = Some(format!(
                "camera {label}{}",
                if c.ortho.is_some() {
                    ", orthographic"
                } else {
                    ""
                }
            ));
        }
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
