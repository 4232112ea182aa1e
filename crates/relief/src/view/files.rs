//! Files: what a dropped file is used as, loading maps and meshes into the model, and hot reload
//! when they change on disk.

use super::*;
use crate::args::{BuiltinSpec, MeshSpec, SceneArgs};
use anyhow::{anyhow, Result};
use relief_core::material::MaterialFiles;
use relief_core::Material;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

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
    /// An equirectangular environment (`--env`): image-based lighting.
    Environment,
    /// A texture-set folder (`--material DIR`): its maps, roles from their names.
    TextureSet,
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
            Role::Environment => "environment",
            Role::TextureSet => "texture set",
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
    // Radiance files are environments; so is an image no map role claims whose name has a
    // word such as `hdri` or `sky` (`studio_hdri.exr`, `sky-4k.png`).
    if name.ends_with(".hdr") {
        return Some(Role::Environment);
    }
    let stem = name.rsplit_once('.').map_or(name.as_str(), |(s, _)| s);
    let env_word = stem
        .split(['_', '-', '.', ' '])
        .any(|w| ["hdri", "env", "environment", "sky", "skybox", "panorama"].contains(&w));
    if env_word && guess_map_role(path).is_none() {
        return Some(Role::Environment);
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

/// Paths of the current material's maps, with the modification times last seen (hot reload).
#[derive(Clone, Debug, Default)]
pub(super) struct Files {
    pub(super) albedo: Option<PathBuf>,
    pub(super) normal: Option<PathBuf>,
    pub(super) height: Option<PathBuf>,
    pub(super) occlusion: Option<PathBuf>,
    /// GGX's maps (the same file for both when packed).
    pub(super) roughness: Option<PathBuf>,
    pub(super) metallic: Option<PathBuf>,
    pub(super) emissive: Option<PathBuf>,
    pub(super) seen: Vec<(PathBuf, Option<SystemTime>)>,
}

pub(super) fn mtime(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

impl Model {
    pub(super) fn remember_mtimes(&mut self) {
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
                let (lo, hi) = parts.mesh.bounds();
                self.file_cameras = parts
                    .cameras
                    .iter()
                    .map(|(label, c)| {
                        let view =
                            crate::args::camera_of_gltf(c, (lo + hi) * 0.5, self.radius, None);
                        (label.clone(), view)
                    })
                    .collect();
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
                self.mesh_notice = parts.notice;
                if self.mesh_notice.is_some() {
                    self.message = self.mesh_notice.clone();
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
        // A folder is a texture set whatever role was chosen for it.
        let role = if path.is_dir() {
            Some(Role::TextureSet)
        } else {
            role.filter(|r| *r != Role::TextureSet)
        };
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
        if role == Role::Environment {
            let env = relief_core::env::Environment::load(path).map_err(|e| {
                self.message = Some(format!("{e:#}"));
                anyhow::Error::from(e)
            })?;
            self.environment = Some(env);
            self.env_on = true;
            self.env_dirty = true;
            self.message = Some(format!("loaded {} as the environment", path.display()));
            return Ok(role);
        }
        if role == Role::TextureSet {
            let (maps, _) = relief_core::material::maps_in_dir(path).map_err(|e| {
                self.message = Some(format!("{e:#}"));
                anyhow::Error::from(e)
            })?;
            // As --material: its maps replace the mesh's own materials and the maps in use.
            self.with_file_maps(|f| {
                f.albedo = maps.albedo;
                f.normal = maps.normal;
                f.height = maps.height;
                f.occlusion = maps.occlusion;
                f.roughness = maps.roughness;
                f.metallic = maps.metallic;
                f.emissive = maps.emissive;
            })?;
        } else if role == Role::Mesh {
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
            // A dropped map replaces the mesh's own materials with file maps.
            self.with_file_maps(|f| {
                let slot = match role {
                    Role::Albedo => &mut f.albedo,
                    Role::Normal => &mut f.normal,
                    Role::Roughness => &mut f.roughness,
                    Role::Metallic => &mut f.metallic,
                    Role::Emissive => &mut f.emissive,
                    Role::MetallicRoughness => {
                        f.roughness = Some(path.to_owned());
                        &mut f.metallic
                    }
                    _ => &mut f.height,
                };
                *slot = Some(path.to_owned());
            })?;
        }
        let loaded = format!("loaded {} as {}", path.display(), role.name());
        let notice = self.mesh_notice.clone().filter(|_| role == Role::Mesh);
        let lines: Vec<String> = [Some(loaded), self.maps_disagree(), notice]
            .into_iter()
            .flatten()
            .collect();
        self.message = Some(lines.join("\n"));
        Ok(role)
    }

    /// Draws the material of the file maps `change` makes of the current ones, in place of the
    /// mesh's own materials; on error the maps and the material in use stay as they were.
    fn with_file_maps(&mut self, change: impl FnOnce(&mut Files)) -> Result<()> {
        let old = self.files.clone();
        change(&mut self.files);
        let from_mesh = std::mem::replace(&mut self.material_from_mesh, false);
        if let Err(e) = self.reload_material() {
            self.files = old;
            self.material_from_mesh = from_mesh;
            return Err(e);
        }
        self.gltf_height = None;
        Ok(())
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
}
