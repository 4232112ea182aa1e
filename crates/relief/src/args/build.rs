//! Building the scene the options describe: meshes, materials, lights and props loaded and
//! checked, with the notes `-v` prints.

use super::*;
use anyhow::{bail, Result};
use glam::{Mat4, Vec3};
use relief_core::material::MaterialFiles;
use relief_core::{tangent, Material, Mesh, NormalY, TangentMethod};
use relief_render::{
    Brdf, Camera, Light, Shading, Shadows, Technique, DEFAULT_EYE, DEFAULT_FOV, DEFAULT_TARGET,
};
use std::path::{Path, PathBuf};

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
            lod_bias: self.lod_bias,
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
            env_intensity: self.env_intensity,
            env_rotation: self.env_rotate,
            env_background: self.background == Some(Background::Env),
            ..Shading::default()
        }
    }

    /// The environment `--env` names: a file's, the built-in studio, or none (the default
    /// under Blinn-Phong; the studio is GGX's). `--background env` without one is an error.
    pub fn environment(&self) -> Result<Option<relief_core::env::Environment>> {
        let spec = self.env.clone().unwrap_or(match self.brdf {
            Brdf::Ggx => EnvSpec::Studio,
            Brdf::BlinnPhong => EnvSpec::None,
        });
        let env = match spec {
            EnvSpec::None => None,
            EnvSpec::Studio => Some(relief_core::env::Environment::studio(256)),
            EnvSpec::File(p) => Some(relief_core::env::Environment::load(&p)?),
        };
        if env.is_none() && self.background == Some(Background::Env) {
            bail!("--background env needs an environment: give --env PATH or --env studio");
        }
        Ok(env)
    }

    /// The background as a linear RGBA clear colour.
    pub fn clear_color(&self) -> [f64; 4] {
        match self.background {
            Some(Background::Colour(c)) => [c.x as f64, c.y as f64, c.z as f64, 1.0],
            _ => relief_render::DEFAULT_BACKGROUND,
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
    pub(super) fn prepare_tangents(
        &self,
        mesh: &mut Mesh,
        supplied: bool,
        report: &mut Vec<String>,
    ) {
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
        let mut untextured = false;
        let mut notice = None;
        let mut lights = Vec::new();
        let mut cameras = Vec::new();
        let mut no_uvs = false;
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
            MeshSpec::Obj(p) => {
                // Without `vt`, the material is mapped triplanar (unless --mapping uv refuses).
                let uv = self.mapping == Some(MappingKind::Uv);
                let m = relief_core::obj::load_obj_with(p, uv)?;
                no_uvs = !uv && m.uvs.iter().all(|t| *t == glam::Vec2::ZERO);
                (m, p.display().to_string())
            }
            MeshSpec::Gltf(p) => {
                // A primitive without UVs is drawn in its material's factors; the maps given
                // to replace the file's materials need UVs.
                let triplanar = self.mapping == Some(MappingKind::Triplanar);
                let load = relief_core::gltf_file::GltfLoad {
                    require_uvs: !keeps_gltf && !triplanar,
                    materials: true,
                };
                let mut g = relief_core::gltf_file::load_gltf_with(p, load).map_err(|e| {
                    let uvs = matches!(&e, relief_core::CoreError::BadMesh { reason, .. }
                        if reason.contains("TEXCOORD"));
                    let e = anyhow::Error::from(e);
                    if uvs {
                        e.context(
                            "the maps given (--albedo, --normal, --material) replace the file's \
                             materials and need texture coordinates (without them, each \
                             primitive is drawn in its own material)",
                        )
                    } else {
                        e
                    }
                })?;
                for w in &g.warnings {
                    if self.strict {
                        bail!("{w}; --strict refuses a file drawn without what it requires");
                    }
                    eprintln!("warning: {w}");
                }
                report = g.report;
                camera = match &self.camera {
                    None => g.camera,
                    Some(want) => Some(pick_camera(p, &g.cameras, want)?),
                };
                cameras = g
                    .cameras
                    .iter()
                    .enumerate()
                    .filter_map(|(i, (_, name, view))| {
                        let label = match name {
                            Some(n) => format!("{i} ({n})"),
                            None => i.to_string(),
                        };
                        view.map(|v| (label, v))
                    })
                    .collect();
                lights = std::mem::take(&mut g.lights);
                // (A primitive without a material of its own takes relief's, mapped triplanar
                // below when it has no UVs.)
                let bare = g
                    .groups
                    .iter()
                    .filter(|g| g.untextured && g.material.is_some())
                    .count();
                if bare > 0 {
                    notice = Some(format!(
                        "{}: {bare} of its {} materials' primitives have no texture coordinates: \
                         drawn with their vertex normals and their material's factors (no \
                         textures, no normal map, no parallax)",
                        p.display(),
                        g.groups.len()
                    ));
                }
                if split && g.groups.len() > 1 {
                    let mut groups = std::mem::take(&mut g.groups).into_iter();
                    let first = groups.next().unwrap();
                    for group in groups {
                        let mut m = group.mesh;
                        let has = m.tangents.is_some();
                        self.prepare_tangents(&mut m, has, &mut Vec::new());
                        // glTF's default material: white, no maps.
                        let mut mat = group.material.unwrap_or_else(gltf_default_material);
                        if !group.untextured {
                            adapt(&mut mat, &mut report)?;
                        }
                        extra.push((m, mat));
                    }
                    supplied = first.mesh.tangents.is_some();
                    material = first.material;
                    untextured = first.untextured;
                    (first.mesh, p.display().to_string())
                } else {
                    supplied = g.tangents_supplied;
                    material = g.material;
                    untextured = g.groups.iter().all(|g| g.untextured);
                    (g.mesh, p.display().to_string())
                }
            }
        };
        if untextured && material.is_none() && self.mapping != Some(MappingKind::Uv) {
            // No UVs and no material of its own: relief's material (the bricks, or the one
            // given), mapped triplanar as an OBJ without `vt` is.
            untextured = false;
            no_uvs = true;
        }
        if untextured {
            report.push(format!(
                "mesh {name}: no texture coordinates, so no normal map and no parallax: drawn \
                 with its vertex normals and its material's factors"
            ));
        } else if let Some(m) = &mut material {
            adapt(m, &mut report)?;
        }
        mesh.validate(&name)?;
        let (space, mut uv) = mesh.degenerate_triangles();
        if untextured {
            // No UVs at all: every triangle has zero UV area, and no normal map needs them.
            uv = 0;
        }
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
            cameras,
            notice,
            lights,
            no_uvs,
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
        // GPU texture files: what they hold (render -v says how each was uploaded), from the
        // levels the material kept; the others were decoded on the CPU.
        let native = [&material.native.albedo, &material.native.normal, &None];
        for (p, kept) in [files.albedo, files.normal, files.height]
            .into_iter()
            .zip(native)
        {
            let Some(p) = p.filter(|p| relief_core::image_io::is_texture_file(p)) else {
                continue;
            };
            report.push(match kept {
                Some(t) => format!(
                    "{}: {} {}×{} with {} level(s)",
                    p.display(),
                    t.codec,
                    t.width,
                    t.height,
                    t.levels.len()
                ),
                None => format!(
                    "{}: a texture file, level 0 decoded on the CPU",
                    p.display()
                ),
            });
        }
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
        if self.camera.is_some() && !matches!(self.mesh, MeshSpec::Gltf(_)) {
            bail!("--camera picks a glTF file's camera: give --mesh FILE.gltf or .glb");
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
            cameras: gltf_cameras,
            notice,
            lights: file_lights,
            no_uvs,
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
        // The bounding sphere about the bounds' centre (tighter than the box's half-diagonal:
        // a sphere's own radius, not √3 of it).
        let centre = (lo + hi) * 0.5;
        let radius = std::iter::once(&mesh)
            .chain(extra.iter().map(|(m, _)| m))
            .flat_map(|m| m.positions.iter())
            .map(|p| (*p - centre).length())
            .fold(0.0f32, f32::max)
            .max(1e-3);
        // A glTF's own camera unless --eye or --target is given (its target the point on its
        // axis nearest the scene's centre, so that the viewer orbits the scene); non-quad
        // meshes otherwise keep the default viewing direction, scaled to the mesh's size.
        let mut fov = self.fov.unwrap_or(DEFAULT_FOV);
        // An orthographic file camera's half-height of view.
        let mut ortho = None;
        let (eye, target) = match (self.eye, self.target, &self.mesh) {
            (None, None, MeshSpec::Gltf(_)) if gltf_camera.is_some() => {
                let cam = camera_of_gltf(&gltf_camera.unwrap(), centre, radius, self.fov);
                (fov, ortho) = (cam.fov_y_deg, cam.ortho);
                (cam.eye, cam.target)
            }
            (e, t, MeshSpec::Quad) => (
                e.map_or(DEFAULT_EYE, |v| v.0),
                t.map_or(DEFAULT_TARGET, |v| v.0),
            ),
            (e, t, _) => {
                // From the front (+Z, glTF's forward) a little above, far enough for the
                // bounding sphere to fill the height of the view with a margin.
                let c = (lo + hi) * 0.5;
                let t = t.map_or(c, |v| v.0);
                let distance = 1.1 * radius / (0.5 * fov.to_radians()).sin();
                // A flat, level mesh (a floor, a terrain tile) would be a sliver from the
                // front: it is seen from the quad's 55° instead.
                let level = (hi.y - lo.y) < 0.25 * (hi.x - lo.x).max(hi.z - lo.z);
                let from = if level { DEFAULT_EYE } else { MODEL_VIEW };
                (e.map_or(t + from.normalize() * distance, |v| v.0), t)
            }
        };
        if (eye - target).length() < 1e-6 {
            bail!("--eye and --target are the same point");
        }
        let lights = if !self.lights.is_empty() {
            self.lights.iter().map(|l| l.0).collect()
        } else if !file_lights.is_empty() {
            material_report.push(format!(
                "lights: the file's {} (KHR_lights_punctual); --light replaces them",
                file_lights.len()
            ));
            file_lights.iter().map(light_of_gltf).collect()
        } else if self.mesh == MeshSpec::Quad {
            vec![Light::default_light()]
        } else {
            model_rig(eye, target, radius)
        };
        // Triplanar where asked, or by default where the mesh has no texture coordinates.
        let mut shading = self.shading();
        let mut notice = notice;
        if no_uvs && self.mapping.is_none() && notice.is_none() {
            notice = Some(format!(
                "{mesh_name} has no texture coordinates: the material is mapped triplanar \
                 (--mapping-scale), each plane's parallax traced in its own tangent frame"
            ));
        }
        if self.mapping == Some(MappingKind::Triplanar) || (no_uvs && self.mapping.is_none()) {
            let scale = self.mapping_scale.unwrap_or(radius * 0.5);
            shading.mapping = relief_render::Mapping::Triplanar {
                scale,
                sharpness: self.mapping_sharpness,
            };
            material_report.push(format!(
                "mapping: triplanar, {scale:.4} object units per repeat, sharpness {}{}{}",
                self.mapping_sharpness,
                if no_uvs && self.mapping.is_none() {
                    " (the mesh has no texture coordinates)"
                } else {
                    ""
                },
                if shading.technique.uses_height() {
                    "; parallax traced per plane (planes of weight 0.05 or more), without the \
                     relief's self-shadows, --ao or the silhouette"
                } else {
                    ""
                }
            ));
        }
        Ok(CpuScene {
            mesh,
            mesh_name,
            material,
            model: Mat4::IDENTITY,
            camera: Camera {
                ortho,
                ..Camera::new(eye, target, fov)
            },
            lights,
            shading,
            material_report,
            extra,
            props: self.props()?,
            notice,
            environment: self.environment()?,
            file_cameras: gltf_cameras
                .iter()
                .map(|(label, c)| (label.clone(), camera_of_gltf(c, centre, radius, self.fov)))
                .collect(),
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
            parts.extend(p.parts(i, self.height_scale, self.normal_y, self.strict)?);
        }
        Ok(parts)
    }
}

/// Where a model (any mesh but the quad, unless it is flat and level) is seen from without
/// `--eye`: its front (+Z, glTF's forward), 20° above.
const MODEL_VIEW: Vec3 = Vec3::new(0.0, 0.364, 1.0);

/// The lights of a model without `--light` or lights of its own: a key light above and to the
/// right of the camera and a weaker fill from its left, so that the side facing the camera is
/// lit whatever the model. Each lies 3 radii from the target, with the intensity that gives
/// the target the key's full (and the fill's 35 %) irradiance under relief's `I / (1 + d²)`.
pub fn model_rig(eye: Vec3, target: Vec3, radius: f32) -> Vec<Light> {
    let back = (eye - target).normalize_or(Vec3::Z);
    // The camera's right (looking straight down or up, +X, as `Camera::view` has it then).
    let side = Vec3::Y.cross(back);
    let right = if side.length() < 1e-3 {
        Vec3::X
    } else {
        side.normalize()
    };
    let up = back.cross(right);
    let d = 3.0 * radius;
    let at = |dir: Vec3, share: f32| {
        Light::point(
            target + dir.normalize() * d,
            Vec3::ONE,
            share * Light::DEFAULT_DIRECTIONAL_INTENSITY * (1.0 + d * d),
        )
    };
    vec![
        at(back + 0.7 * right + 0.8 * up, 1.0),
        at(back - 0.9 * right + 0.1 * up, 0.35),
    ]
}

/// A file's `KHR_lights_punctual` light as relief draws it: candela (lux for a directional
/// light) over π, since relief's Lambert term is `albedo · N·L · E` where the physical one is
/// `albedo / π · N·L · E`; falling off as `1 / d²` within its range, in its cone.
pub fn light_of_gltf(l: &relief_core::gltf_file::GltfLight) -> Light {
    use relief_core::gltf_file::GltfLightKind as K;
    let color = Vec3::from_array(l.color);
    let intensity = l.intensity / std::f32::consts::PI;
    match l.kind {
        K::Directional => Light::directional(-l.direction, color, intensity),
        K::Point | K::Spot { .. } => Light {
            spot: match l.kind {
                K::Spot { inner, outer } => Some(relief_render::Spot {
                    direction: l.direction,
                    inner,
                    outer,
                }),
                _ => None,
            },
            range: l.range,
            inverse_square: true,
            ..Light::point(l.position, color, intensity)
        },
    }
}

/// A glTF camera as a view of a scene centred at `centre` of `radius`: its position, its axis
/// (the target the point on it nearest the centre, which the viewer then orbits), its field of
/// view unless `fov` replaces it, its orthographic size.
pub fn camera_of_gltf(
    cam: &relief_core::gltf_file::GltfCamera,
    centre: Vec3,
    radius: f32,
    fov: Option<f32>,
) -> Camera {
    let along = ((centre - cam.eye).dot(cam.forward)).max(radius * 0.1);
    Camera {
        ortho: cam.ortho,
        ..Camera::new(
            cam.eye,
            cam.eye + cam.forward * along,
            fov.unwrap_or(cam.yfov_deg.clamp(1.0, 170.0)),
        )
    }
}

/// The camera `--camera` names among a glTF's (`(node, name, view)`, in node order): by its
/// index there or by name, perspective or orthographic.
fn pick_camera(
    path: &Path,
    cameras: &[(
        usize,
        Option<String>,
        Option<relief_core::gltf_file::GltfCamera>,
    )],
    want: &str,
) -> Result<relief_core::gltf_file::GltfCamera> {
    let list = || {
        if cameras.is_empty() {
            return "it has none".to_string();
        }
        let names: Vec<String> = cameras
            .iter()
            .enumerate()
            .map(|(i, (_, name, _))| match name {
                Some(n) => format!("{i} ({n})"),
                None => i.to_string(),
            })
            .collect();
        format!("it has {}", names.join(", "))
    };
    let found = match want.parse::<usize>() {
        Ok(i) => cameras.get(i),
        Err(_) => cameras
            .iter()
            .find(|(_, name, _)| name.as_deref() == Some(want)),
    };
    let Some((node, _, view)) = found else {
        bail!(
            "--camera {want}: {} has no such camera; {}",
            path.display(),
            list()
        );
    };
    view.ok_or_else(|| {
        anyhow::anyhow!(
            "--camera {want}: the camera of node {node} in {} has no view relief can draw",
            path.display()
        )
    })
}
