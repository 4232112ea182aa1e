//! Materials: albedo (sRGB), normal map and height map, from files or generated.

use crate::error::{CoreError, Result};
use crate::height::{Border, HeightMap};
use crate::image_io::load_image;
use crate::normal_map::{NormalMap, NormalY};
use glam::Vec3;
use image::RgbaImage;
use std::path::Path;

/// The default parallax depth, in UV units (the largest texture-coordinate shift at 45°).
pub const DEFAULT_HEIGHT_SCALE: f32 = 0.05;

/// A surface material. `albedo` holds sRGB-encoded bytes (uploaded to an sRGB texture so the
/// sampler linearises them); `normal` and `height` are linear data.
#[derive(Clone, Debug)]
pub struct Material {
    /// Its name, for messages.
    pub name: String,
    /// The base colour, sRGB-encoded RGBA bytes.
    pub albedo: RgbaImage,
    /// The tangent-space normals, decoded.
    pub normal: NormalMap,
    /// The height field the parallax techniques trace.
    pub height: HeightMap,
    /// An ambient occlusion map (linear, 1 = open sky; a glTF's `occlusionTexture`, a folder's
    /// `*_ao`, `--ao-map`): the ambient term is multiplied by it at the shaded texture
    /// coordinate. `None`: none.
    pub occlusion: Option<HeightMap>,
    /// GGX's roughness and metalness maps (linear, 0..=1), which multiply the factors: a glTF's
    /// `metallicRoughnessTexture` (green and blue), a folder's `*_roughness` and `*_metallic`
    /// (or one packed `*_orm` / `*_arm` / `*_metallicroughness`, green and blue). `None`: 1.
    pub roughness: Option<HeightMap>,
    /// The metalness map (see [`Material::roughness`]).
    pub metallic: Option<HeightMap>,
    /// Its own GGX (roughness, metallic) factors: a glTF's `roughnessFactor` and
    /// `metallicFactor`. `None`: the scene's (`--roughness`, `--metallic`).
    pub pbr_factors: Option<[f32; 2]>,
    /// The light the surface gives off itself, added whatever lights it: a glTF's
    /// `emissiveTexture` × `emissiveFactor` (× `KHR_materials_emissive_strength`), a folder's
    /// `*_emissive` / `*_emission`, an MTL's `map_Ke` / `Ke`. `None`: none.
    pub emission: Option<Emission>,
    /// How the surface is drawn beyond its maps: alpha, sidedness, lighting.
    pub surface: SurfaceMode,
    /// Where each map came from, for messages (`None`: generated or derived).
    pub sources: MaterialSources,
    /// The maps a GPU texture file gave in a block format, to upload as they are where the
    /// device samples BC formats (the decoded copies above are used everywhere else).
    pub native: NativeMaps,
}

/// The block-compressed levels of a material's maps, read from KTX2 or DDS files
/// ([`crate::texfile`]): an sRGB BC7 or BC1 albedo and a BC5 normal map in the OpenGL
/// convention. Used by the renderer only where they match the decoded map's size (a map
/// downscaled to a device's limit no longer does) and the device has BC formats.
#[derive(Clone, Debug, Default)]
pub struct NativeMaps {
    /// The albedo's levels (BC7 or BC1, sRGB).
    pub albedo: Option<std::sync::Arc<crate::texfile::Texture>>,
    /// The normal map's levels (BC5: X and Y, Z rebuilt by the shader).
    pub normal: Option<std::sync::Arc<crate::texfile::Texture>>,
}

impl NativeMaps {
    /// The block levels of `path` if it is a texture file and `keep` takes its format.
    fn of(
        path: Option<&Path>,
        keep: impl Fn(&crate::texfile::Texture) -> bool,
    ) -> Option<std::sync::Arc<crate::texfile::Texture>> {
        let t = crate::image_io::read_texture_file(path?).ok()??;
        keep(&t).then(|| std::sync::Arc::new(t))
    }
}

/// What a material's alpha (the base colour's, times the vertex colour's) does: glTF 2.0
/// §3.9.6's `alphaMode`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AlphaMode {
    /// Ignored: the surface is opaque.
    #[default]
    Opaque,
    /// Cut out: fragments whose alpha is below the cutoff are discarded (glTF's `alphaCutoff`,
    /// default 0.5), the rest are opaque.
    Mask(f32),
    /// Blended over what lies behind, in linear light (`c · a + behind · (1 − a)`): drawn after
    /// the opaque objects, back to front by object centre, without writing depth.
    Blend,
}

/// How a material's surface is drawn beyond its maps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceMode {
    /// What its alpha does.
    pub alpha: AlphaMode,
    /// Drawn from both sides, the back faces with the normal and tangent frame flipped (glTF's
    /// `doubleSided`); otherwise back faces are culled. relief's own meshes and OBJ files are
    /// double-sided (a single quad must show from below); a glTF material is as it says.
    pub double_sided: bool,
    /// Not lit: its base colour (times vertex colour) is what is seen, whatever the lights
    /// (`KHR_materials_unlit`); emission still adds.
    pub unlit: bool,
    /// How its maps are read outside [0, 1] along u and v (a glTF sampler's `wrapS` and
    /// `wrapT`, glTF 2.0 §3.8.4.2; relief's own materials tile).
    pub wrap: [Wrap; 2],
}

/// A texture coordinate's wrap outside [0, 1] (glTF 2.0 §3.8.4.2, OpenGL's modes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// The map repeats (tiles).
    #[default]
    Repeat,
    /// The edge texels extend.
    Clamp,
    /// The map repeats mirrored every other tile.
    Mirror,
}

impl Default for SurfaceMode {
    fn default() -> Self {
        SurfaceMode {
            alpha: AlphaMode::Opaque,
            double_sided: true,
            unlit: false,
            wrap: [Wrap::Repeat; 2],
        }
    }
}

/// Emitted radiance: `factor` (linear RGB, may exceed 1) times the map's colour (sRGB bytes,
/// decoded to linear by the GPU as the albedo is), or the factor alone without a map.
#[derive(Clone, Debug, PartialEq)]
pub struct Emission {
    /// The emission map (sRGB bytes), or `None`: the factor alone.
    pub map: Option<RgbaImage>,
    /// Linear RGB radiance the map is multiplied by.
    pub factor: [f32; 3],
}

/// The files a material's maps were read from.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialSources {
    /// The albedo's file.
    pub albedo: Option<std::path::PathBuf>,
    /// The normal map's file.
    pub normal: Option<std::path::PathBuf>,
    /// The height map's file.
    pub height: Option<std::path::PathBuf>,
    /// The ambient occlusion map's file.
    pub occlusion: Option<std::path::PathBuf>,
    /// GGX's roughness and metalness maps' files (the same file when packed).
    pub roughness: Option<std::path::PathBuf>,
    /// The metalness map's file (see `roughness`).
    pub metallic: Option<std::path::PathBuf>,
    /// The emission map's file ([`Material::emission`]).
    pub emissive: Option<std::path::PathBuf>,
    /// The height map is the alpha channel of the normal map's file ([`MaterialSources::normal`]).
    pub height_in_normal_alpha: bool,
    /// The normal map's alpha varies but was not taken as the height map because it does not
    /// follow the normal map's slopes (a gloss or mask channel): the correlations, for a note.
    pub alpha_not_height: Option<String>,
    /// Names a normal map that has no file of its own (a glTF's, often embedded), for messages.
    pub normal_label: Option<String>,
    /// The normal map was read from an image of 8 bits a channel: the renderer stores it so
    /// (RGBA8) rather than as half floats, losing nothing the file held.
    pub normal_8bit: bool,
}

/// Whether `img` holds 8 bits a channel (what [`MaterialSources::normal_8bit`] records).
pub fn is_8bit(img: &image::DynamicImage) -> bool {
    use image::DynamicImage as D;
    matches!(
        img,
        D::ImageLuma8(_) | D::ImageLumaA8(_) | D::ImageRgb8(_) | D::ImageRgba8(_)
    )
}

/// What an RGBA normal map's alpha channel is when no height map is given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalAlpha {
    /// The height map when it varies and its relief follows the normal map's slopes
    /// ([`crate::consistency`]: any strong correlation, even an inverted one, which is then
    /// warned about); otherwise not (alpha often holds gloss or a mask instead).
    #[default]
    Auto,
    /// The height map whenever it varies.
    Height,
    /// Never the height map.
    Ignore,
}

impl std::str::FromStr for NormalAlpha {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "auto" => Ok(NormalAlpha::Auto),
            "height" => Ok(NormalAlpha::Height),
            "ignore" => Ok(NormalAlpha::Ignore),
            _ => Err(format!("`{s}` is not auto, height or ignore")),
        }
    }
}

impl MaterialSources {
    /// The height map's source for messages: its file, or "the alpha channel of" the normal
    /// map's; `None` when it was not read from a file.
    pub fn height_label(&self) -> Option<String> {
        match (&self.height, &self.normal) {
            (Some(h), _) => Some(h.display().to_string()),
            (None, Some(n)) if self.height_in_normal_alpha => {
                Some(format!("the alpha channel of {}", n.display()))
            }
            _ => None,
        }
    }
}

impl Material {
    /// Names one map for an error message: its file, or what it was made from.
    pub fn describe(&self, role: &str) -> String {
        let src = match role {
            "albedo" => &self.sources.albedo,
            "normal map" => &self.sources.normal,
            "ambient occlusion map" => &self.sources.occlusion,
            "roughness map" => &self.sources.roughness,
            "metallic map" => &self.sources.metallic,
            "emission map" => &self.sources.emissive,
            _ => {
                if let Some(label) = self.sources.height_label() {
                    return format!("{role} {label}");
                }
                &self.sources.height
            }
        };
        match src {
            Some(p) => format!("{role} {}", p.display()),
            None if role == "normal map" && self.sources.height.is_some() => format!(
                "normal map derived from {}",
                self.sources.height.as_ref().unwrap().display()
            ),
            None => format!("{} {role}", self.name),
        }
    }
}

/// Which files make up a material; every field is optional.
#[derive(Clone, Debug, Default)]
pub struct MaterialFiles<'a> {
    /// The albedo (base colour) image, sRGB.
    pub albedo: Option<&'a Path>,
    /// The tangent-space normal map.
    pub normal: Option<&'a Path>,
    /// The height map (linear, 1 = outermost).
    pub height: Option<&'a Path>,
    /// An ambient occlusion map ([`Material::occlusion`]).
    pub occlusion: Option<&'a Path>,
    /// GGX's roughness and metalness maps ([`Material::roughness`], [`Material::metallic`]):
    /// read from the image's green and blue channels, which are its grey for a grayscale map
    /// and glTF's packing (and ORM's) for one file given as both.
    pub roughness: Option<&'a Path>,
    /// GGX's metalness map (see `roughness`).
    pub metallic: Option<&'a Path>,
    /// An emission map ([`Material::emission`], factor 1).
    pub emissive: Option<&'a Path>,
    /// The normal map's green convention (OpenGL Y up, DirectX Y down).
    pub normal_y: NormalY,
    /// The height map is a depth map (white = deepest): use `1 - h`.
    pub invert_height: bool,
    /// Without a height map, whether to take it from the normal map's alpha channel (the
    /// packing of Tatarchuk's POM samples and many engines' "normal + height" maps).
    pub normal_alpha: NormalAlpha,
}

impl Material {
    /// Loads a material from files. A missing albedo is neutral grey; a missing normal map is
    /// derived from the height map by Sobel (strength matched to `height_scale`, so lighting and
    /// parallax agree) or is flat; a missing height map is flat (parallax does nothing).
    pub fn from_files(files: &MaterialFiles, height_scale: f32) -> Result<Material> {
        // Decoded together, the maps share one budget (--max-memory): refused from their
        // headers where they would exceed it together.
        let maps: Vec<&Path> = [
            files.albedo,
            files.normal,
            files.height,
            files.occlusion,
            files.roughness,
            files.metallic,
            files.emissive,
        ]
        .into_iter()
        .flatten()
        .collect();
        crate::image_io::check_set_budget(&maps)?;
        // The three large maps are decoded at once, one per core where there are several (a
        // 4096² set spends most of its load decoding PNGs); their errors are reported in the
        // order albedo, height, normal, as when they were read one after another.
        let (albedo, height, normal_image) = std::thread::scope(|scope| {
            let albedo = scope.spawn(|| files.albedo.map(|p| load_image(p).map(|i| i.to_rgba8())));
            let normal = scope.spawn(|| files.normal.map(load_image));
            let height = files.height.map(|p| HeightMap::load(p, false));
            let (albedo, normal) = (albedo.join(), normal.join());
            let (albedo, normal) = (
                albedo.unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
                normal.unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            );
            (albedo, height, normal)
        });
        let albedo = match albedo {
            Some(img) => img?,
            None => RgbaImage::from_pixel(1, 1, image::Rgba([188, 188, 188, 255])),
        };
        let mut height = height.transpose()?;
        let mut height_in_normal_alpha = false;
        let mut alpha_not_height = None;
        let mut normal_8bit = false;
        let normal = match (files.normal, normal_image) {
            (Some(p), Some(img)) => {
                let img = img?;
                normal_8bit = is_8bit(&img);
                let normal = NormalMap::from_image(&img, files.normal_y, p)?;
                let alpha = match (&height, files.normal_alpha) {
                    (None, NormalAlpha::Auto | NormalAlpha::Height) => HeightMap::from_alpha(&img),
                    _ => None,
                };
                if let Some(a) = alpha {
                    let agreement = crate::consistency::compare(&a, &normal);
                    let follows = agreement.finding() != crate::consistency::Finding::NoEvidence;
                    if follows || files.normal_alpha == NormalAlpha::Height {
                        height = Some(a);
                        height_in_normal_alpha = true;
                    } else {
                        alpha_not_height = Some(agreement.describe());
                    }
                }
                Some(normal)
            }
            _ => None,
        };
        if files.invert_height {
            if let Some(h) = &mut height {
                h.invert();
            }
        }
        let normal = match (normal, &height) {
            (Some(n), _) => n,
            (None, Some(h)) => h.normals_at(height_scale, Border::Wrap),
            (None, None) => NormalMap::constant(1, 1, Vec3::Z),
        };
        let height = height.unwrap_or_else(|| HeightMap::constant(1, 1, 1.0));
        let occlusion = match files.occlusion {
            Some(p) => Some(HeightMap::load(p, false)?),
            None => None,
        };
        let roughness = files.roughness.map(|p| channel_map(p, 1)).transpose()?;
        let metallic = files.metallic.map(|p| channel_map(p, 2)).transpose()?;
        let emission = match files.emissive {
            Some(p) => Some(Emission {
                map: Some(load_image(p)?.to_rgba8()),
                factor: [1.0; 3],
            }),
            None => None,
        };
        let name = [files.albedo, files.normal, files.height]
            .into_iter()
            .flatten()
            .next()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "custom".into());
        let own = |p: Option<&Path>| p.map(Path::to_path_buf);
        use crate::texfile::Codec;
        let native = NativeMaps {
            albedo: NativeMaps::of(files.albedo, |t| {
                t.srgb && matches!(t.codec, Codec::Bc7 | Codec::Bc1)
            }),
            // The shader rebuilds Z from X and Y as stored: in the OpenGL convention only.
            normal: NativeMaps::of(files.normal, |t| {
                t.codec == Codec::Bc5 && files.normal_y == NormalY::Up
            }),
        };
        Ok(Material {
            name,
            albedo,
            normal,
            height,
            occlusion,
            roughness,
            metallic,
            pbr_factors: None,
            emission,
            surface: Default::default(),
            sources: MaterialSources {
                albedo: own(files.albedo),
                normal: own(files.normal),
                height: own(files.height),
                occlusion: own(files.occlusion),
                roughness: own(files.roughness),
                metallic: own(files.metallic),
                emissive: own(files.emissive),
                height_in_normal_alpha,
                alpha_not_height,
                normal_label: None,
                normal_8bit,
            },
            native,
        })
    }

    /// Adds a height map from a file to a material that came without one (glTF has no height
    /// maps). Where the material has no relief in its normals (no normal map), the normals are
    /// derived from the height, as `--height` alone does.
    pub fn add_height_file(&mut self, path: &Path, invert: bool, height_scale: f32) -> Result<()> {
        let h = HeightMap::load(path, invert)?;
        if self.normal.texels.iter().all(|n| *n == Vec3::Z) {
            self.normal = h.normals_at(height_scale, Border::Wrap);
            // Derived in floats: no 8-bit file's values to keep.
            self.sources.normal_8bit = false;
        }
        self.height = h;
        self.sources.height = Some(path.to_owned());
        Ok(())
    }

    /// Sets the ambient occlusion map from a file (`--ao-map`, on any material: a glTF's own
    /// too), replacing one it had.
    pub fn set_occlusion_file(&mut self, path: &Path) -> Result<()> {
        self.occlusion = Some(HeightMap::load(path, false)?);
        self.sources.occlusion = Some(path.to_owned());
        Ok(())
    }

    /// Sets the emission map from a file (factor 1), replacing what the material emitted.
    pub fn set_emissive_file(&mut self, path: &Path) -> Result<()> {
        self.emission = Some(Emission {
            map: Some(load_image(path)?.to_rgba8()),
            factor: [1.0; 3],
        });
        self.sources.emissive = Some(path.to_owned());
        Ok(())
    }

    /// Sets GGX's roughness and metalness maps from files ([`MaterialFiles::roughness`]: green
    /// and blue), each given replacing the material's.
    pub fn set_pbr_files(
        &mut self,
        roughness: Option<&Path>,
        metallic: Option<&Path>,
    ) -> Result<()> {
        if let Some(p) = roughness {
            self.roughness = Some(channel_map(p, 1)?);
            self.sources.roughness = Some(p.to_owned());
        }
        if let Some(p) = metallic {
            self.metallic = Some(channel_map(p, 2)?);
            self.sources.metallic = Some(p.to_owned());
        }
        Ok(())
    }

    /// Negates the normal map's y: for a map in the other green convention than it was read as.
    pub fn flip_normal_y(&mut self) {
        self.normal.texels.iter_mut().for_each(|n| n.y = -n.y);
        // The file's own levels no longer hold these normals.
        self.native.normal = None;
    }

    /// A material of flat colour with a constant normal and flat height: the analytic test case.
    pub fn constant(albedo: [u8; 4], normal: Vec3) -> Material {
        Material {
            native: Default::default(),
            name: "constant".into(),
            albedo: RgbaImage::from_pixel(1, 1, image::Rgba(albedo)),
            normal: NormalMap::constant(1, 1, normal),
            height: HeightMap::constant(1, 1, 1.0),
            occlusion: None,
            roughness: None,
            metallic: None,
            pbr_factors: None,
            emission: None,
            surface: Default::default(),
            sources: MaterialSources::default(),
        }
    }

    /// The built-in default: red bricks in running bond with recessed mortar, bevelled edges and
    /// surface noise. Deterministic (integer hashing, no RNG state) and tileable.
    pub fn bricks(size: u32) -> Material {
        bricks(size, DEFAULT_HEIGHT_SCALE)
    }

    /// [`Material::bricks`] with its normal map derived for `height_scale`, so that lighting
    /// shows the relief as deep as parallax traces it (`relief render --builtin bricks`).
    pub fn bricks_at(size: u32, height_scale: f32) -> Material {
        bricks(size, height_scale)
    }

    /// Checks that every map has a non-zero size.
    pub fn validate(&self) -> Result<()> {
        for (what, w, h) in [
            ("albedo", self.albedo.width(), self.albedo.height()),
            ("normal map", self.normal.width, self.normal.height),
            ("height map", self.height.width, self.height.height),
        ] {
            if w == 0 || h == 0 {
                return Err(CoreError::invalid(what, "image has zero size"));
            }
        }
        Ok(())
    }
}

/// The role of one map of a material.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapRole {
    /// The base colour map.
    Albedo,
    /// The tangent-space normal map.
    Normal,
    /// The height (or displacement) map.
    Height,
    /// The ambient occlusion map.
    Occlusion,
    /// GGX's roughness (`*_roughness`).
    Roughness,
    /// GGX's metalness (`*_metallic`, `*_metalness`).
    Metallic,
    /// Both packed as glTF's `metallicRoughnessTexture` is: roughness in green, metalness in
    /// blue (`*_orm`, `*_arm`, `*_metallicroughness`; their red, occlusion, is not read).
    MetallicRoughness,
    /// The emission map (`*_emissive`, `*_emission`, `*_emit`).
    Emissive,
}

impl MapRole {
    /// The role as messages name it.
    pub fn name(self) -> &'static str {
        match self {
            MapRole::Albedo => "albedo",
            MapRole::Normal => "normal",
            MapRole::Height => "height",
            MapRole::Occlusion => "ambient occlusion",
            MapRole::Roughness => "roughness",
            MapRole::Metallic => "metallic",
            MapRole::MetallicRoughness => "metallic-roughness",
            MapRole::Emissive => "emission",
        }
    }
}

/// Guesses a map's role from its file name as material libraries name them (`rock_albedo.png`,
/// `Brick_Normal_DX.tga`, `wall-disp.png`, `Wood_BaseColor.jpg`); `None` when nothing matches.
pub fn guess_map_role(path: &Path) -> Option<MapRole> {
    let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
    let stem = name.rsplit_once('.').map_or(name.as_str(), |(s, _)| s);
    let tokens: Vec<&str> = stem
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|t| !t.is_empty())
        .collect();
    let has = |words: &[&str]| {
        tokens.iter().any(|t| {
            words
                .iter()
                .any(|w| t == w || (w.len() > 3 && t.ends_with(w)))
        })
    };
    // Packed maps first: "metallicroughness" ends in "roughness"; roughness and metalness
    // last, so that a material named for its metal ("Metal_Albedo") keeps its other maps.
    if has(&[
        "orm",
        "arm",
        "metallicroughness",
        "occlusionroughnessmetallic",
    ]) {
        Some(MapRole::MetallicRoughness)
    } else if has(&["emissive", "emission", "emit"]) {
        Some(MapRole::Emissive)
    } else if has(&["ao", "occlusion", "ambientocclusion"]) {
        Some(MapRole::Occlusion)
    } else if has(&["normal", "nrm", "nor", "normalgl", "normaldx"]) {
        Some(MapRole::Normal)
    } else if has(&["height", "disp", "displacement", "depth", "bump"]) {
        Some(MapRole::Height)
    } else if has(&[
        "albedo",
        "basecolor",
        "diffuse",
        "diff",
        "color",
        "colour",
        "col",
    ]) {
        Some(MapRole::Albedo)
    } else if has(&["roughness", "rough"]) {
        Some(MapRole::Roughness)
    } else if has(&["metallic", "metalness"]) {
        Some(MapRole::Metallic)
    } else {
        None
    }
}

/// The maps of a texture-set folder, roles guessed from file names. Files are visited in name
/// order and the first file of each role wins; the report says which file took which role and
/// which were skipped.
pub fn maps_in_dir(dir: &Path) -> Result<(MaterialSources, Vec<String>)> {
    if !dir.exists() {
        return Err(CoreError::NotFound {
            path: dir.to_owned(),
        });
    }
    if !dir.is_dir() {
        return Err(CoreError::invalid(
            dir.display().to_string(),
            "not a folder",
        ));
    }
    let mut names: Vec<std::path::PathBuf> = std::fs::read_dir(dir)
        .map_err(|source| CoreError::Io {
            path: dir.to_owned(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .map(|e| e.to_ascii_lowercase())
                .is_some_and(|e| {
                    [
                        "png", "jpg", "jpeg", "tga", "tif", "tiff", "exr", "ktx2", "dds",
                    ]
                    .contains(&e.as_str())
                })
        })
        .collect();
    names.sort();
    let mut out = MaterialSources::default();
    let mut report = Vec::new();
    for p in names {
        let Some(role) = guess_map_role(&p) else {
            report.push(format!("{}: role not recognised, skipped", p.display()));
            continue;
        };
        if role == MapRole::MetallicRoughness {
            // One file for both, unless a role was taken by its own map already.
            if out.roughness.is_some() || out.metallic.is_some() {
                report.push(format!(
                    "{}: a roughness or metallic map came first, skipped",
                    p.display()
                ));
            } else {
                report.push(format!(
                    "{} -> roughness (green) and metallic (blue)",
                    p.display()
                ));
                out.roughness = Some(p.clone());
                out.metallic = Some(p);
            }
            continue;
        }
        let slot = match role {
            MapRole::Albedo => &mut out.albedo,
            MapRole::Normal => &mut out.normal,
            MapRole::Height => &mut out.height,
            MapRole::Occlusion => &mut out.occlusion,
            MapRole::Roughness => &mut out.roughness,
            MapRole::Metallic | MapRole::MetallicRoughness => &mut out.metallic,
            MapRole::Emissive => &mut out.emissive,
        };
        if slot.is_some() {
            report.push(format!(
                "{}: another {} map came first, skipped",
                p.display(),
                role.name()
            ));
        } else {
            report.push(format!("{} -> {}", p.display(), role.name()));
            *slot = Some(p);
        }
    }
    if out.albedo.is_none() && out.normal.is_none() && out.height.is_none() {
        return Err(CoreError::invalid(
            dir.display().to_string(),
            "no albedo, normal or height map found (names like *_albedo.png, *_normal.png, \
             *_height.png)",
        ));
    }
    Ok((out, report))
}

impl Material {
    /// Downscales every map larger than `max` texels on a side (by whole mip levels, with the
    /// map's own filter) and says what it did: for textures beyond a device's limit.
    pub fn fit_within(&mut self, max: u32) -> Vec<String> {
        let mut notes = Vec::new();
        let max = max.max(1);
        let fits = |w: u32, h: u32| w <= max && h <= max;
        let (w, h) = self.albedo.dimensions();
        if !fits(w, h) {
            let chain = crate::mip::srgb_chain(self.albedo.as_raw(), w, h);
            let (data, nw, nh) = chain.into_iter().find(|(_, w, h)| fits(*w, *h)).unwrap();
            notes.push(format!(
                "{} {w}×{h} downscaled to {nw}×{nh} (device limit {max})",
                self.describe("albedo")
            ));
            self.albedo = RgbaImage::from_raw(nw, nh, data).unwrap();
        }
        let what = self.describe("emission map");
        if let Some(map) = self.emission.as_mut().and_then(|e| e.map.as_mut()) {
            let (w, h) = map.dimensions();
            if !fits(w, h) {
                let chain = crate::mip::srgb_chain(map.as_raw(), w, h);
                let (data, nw, nh) = chain.into_iter().find(|(_, w, h)| fits(*w, *h)).unwrap();
                notes.push(format!(
                    "{what} {w}×{h} downscaled to {nw}×{nh} (device limit {max})"
                ));
                *map = RgbaImage::from_raw(nw, nh, data).unwrap();
            }
        }
        let (w, h) = (self.normal.width, self.normal.height);
        if !fits(w, h) {
            let chain = crate::mip::normal_chain(&self.normal.texels, w, h);
            let (texels, _, nw, nh) = chain.into_iter().find(|(_, _, w, h)| fits(*w, *h)).unwrap();
            notes.push(format!(
                "{} {w}×{h} downscaled to {nw}×{nh} (device limit {max})",
                self.describe("normal map")
            ));
            self.normal = NormalMap {
                width: nw,
                height: nh,
                texels,
            };
        }
        // The height map's exact pyramid must fit too: padded, and stored twice as wide
        // in one atlas (mip::exact_pyramid_atlas_size).
        let height_fits = |w: u32, h: u32| {
            let (pw, ph, levels) = crate::mip::exact_pyramid_size(w, h);
            let (sw, sh) = crate::mip::exact_pyramid_atlas_size(pw, ph, levels);
            fits(w, h) && fits(sw, sh)
        };
        let (w, h) = (self.height.width, self.height.height);
        if !height_fits(w, h) {
            let mut chain = crate::mip::height_chain(&self.height.data, w, h);
            // Down to 1×1 (stored 2×1), which fits any device.
            let i = chain
                .iter()
                .position(|(_, w, h)| height_fits(*w, *h))
                .unwrap_or(chain.len() - 1);
            let (data, nw, nh) = chain.swap_remove(i);
            notes.push(format!(
                "{} {w}×{h} downscaled to {nw}×{nh} (device limit {max}; its exact pyramid is \
                 stored twice as wide)",
                self.describe("height map")
            ));
            self.height = HeightMap {
                width: nw,
                height: nh,
                data,
            };
        }
        for role in ["ambient occlusion map", "roughness map", "metallic map"] {
            let what = self.describe(role);
            let slot = match role {
                "ambient occlusion map" => &mut self.occlusion,
                "roughness map" => &mut self.roughness,
                _ => &mut self.metallic,
            };
            let Some(o) = slot else {
                continue;
            };
            let (w, h) = (o.width, o.height);
            if !fits(w, h) {
                let chain = crate::mip::height_chain(&o.data, w, h);
                let (data, nw, nh) = chain.into_iter().find(|(_, w, h)| fits(*w, *h)).unwrap();
                notes.push(format!(
                    "{what} {w}×{h} downscaled to {nw}×{nh} (device limit {max})"
                ));
                *o = HeightMap {
                    width: nw,
                    height: nh,
                    data,
                };
            }
        }
        notes
    }
}

/// One channel (1: green, 2: blue) of an image as a linear map in 0..=1: GGX's roughness and
/// metalness as glTF packs them, or a grayscale map's grey.
fn channel_map(path: &Path, channel: usize) -> Result<HeightMap> {
    Ok(HeightMap::from_channel(&load_image(path)?, channel))
}

/// A 32-bit integer hash (Wang/Jenkins style avalanche) mapped to `[0, 1)`.
fn hash(mut x: u32) -> f32 {
    x = (x ^ 61) ^ (x >> 16);
    x = x.wrapping_mul(9);
    x ^= x >> 4;
    x = x.wrapping_mul(0x27d4_eb2d);
    x ^= x >> 15;
    (x >> 8) as f32 / (1u32 << 24) as f32
}

fn hash2(x: u32, y: u32, seed: u32) -> f32 {
    hash(x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ seed.wrapping_mul(83_492_791))
}

/// Tileable value noise with `cells` cells across the `size`-texel tile.
fn value_noise(x: u32, y: u32, size: u32, cells: u32, seed: u32) -> f32 {
    let cell = size as f32 / cells as f32;
    let (fx, fy) = (x as f32 / cell, y as f32 / cell);
    let (ix, iy) = (fx.floor() as u32, fy.floor() as u32);
    let (tx, ty) = (fx - ix as f32, fy - iy as f32);
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let c = |i: u32, j: u32| hash2(i % cells, j % cells, seed);
    let top = c(ix, iy) + (c(ix + 1, iy) - c(ix, iy)) * s(tx);
    let bot = c(ix, iy + 1) + (c(ix + 1, iy + 1) - c(ix, iy + 1)) * s(tx);
    top + (bot - top) * s(ty)
}

fn bricks(size: u32, height_scale: f32) -> Material {
    let size = size.max(16);
    let (cols, rows) = (4u32, 8u32);
    let bw = size as f32 / cols as f32;
    let bh = size as f32 / rows as f32;
    let mortar = size as f32 / 128.0; // half-width of a joint, texels
    let bevel = size as f32 / 80.0;
    let mortar_h = 0.3;
    let mut height = Vec::with_capacity((size * size) as usize);
    let mut albedo = RgbaImage::new(size, size);
    for y in 0..size {
        let row = (y as f32 / bh) as u32;
        let offset = if row % 2 == 1 { bw * 0.5 } else { 0.0 };
        let fy = y as f32 + 0.5 - row as f32 * bh;
        for x in 0..size {
            let xs = (x as f32 + 0.5 + offset) % size as f32;
            let col = (xs / bw) as u32;
            let fx = xs - col as f32 * bw;
            // Distance to the nearest joint centre line, minus the joint's half-width.
            let d = fx.min(bw - fx).min(fy).min(bh - fy) - mortar;
            let id = row * cols + col % cols;
            let fine = value_noise(x, y, size, size / 8, 7);
            let coarse = value_noise(x, y, size, 16, 3);
            let (h, rgb) = if d <= 0.0 {
                let m = 0.55 + 0.15 * fine;
                (mortar_h + 0.06 * fine, Vec3::new(m, m * 0.97, m * 0.92))
            } else {
                let t = (d / bevel).min(1.0);
                let bevel_h = t * t * (3.0 - 2.0 * t);
                let tint = hash(id * 7 + 1);
                let base = Vec3::new(
                    0.50 + 0.16 * tint,
                    0.17 + 0.06 * tint,
                    0.10 + 0.04 * hash(id),
                );
                let grime = 0.75 + 0.25 * coarse + 0.12 * (fine - 0.5);
                let top = 0.92 + 0.05 * coarse + 0.03 * fine - 0.02 * hash(id + 99);
                (mortar_h + (top - mortar_h) * bevel_h, base * grime)
            };
            height.push(h.clamp(0.0, 1.0));
            let srgb = rgb.clamp(Vec3::ZERO, Vec3::ONE).map(linear_to_srgb);
            albedo.put_pixel(
                x,
                y,
                image::Rgba([
                    (srgb.x * 255.0).round() as u8,
                    (srgb.y * 255.0).round() as u8,
                    (srgb.z * 255.0).round() as u8,
                    255,
                ]),
            );
        }
    }
    let height = HeightMap {
        width: size,
        height: size,
        data: height,
    };
    let normal = height.normals_at(height_scale, Border::Wrap);
    Material {
        native: Default::default(),
        name: "bricks".into(),
        albedo,
        normal,
        height,
        occlusion: None,
        roughness: None,
        metallic: None,
        pbr_factors: None,
        emission: None,
        surface: Default::default(),
        sources: MaterialSources::default(),
    }
}

/// The sRGB transfer function (IEC 61966-2-1).
pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Inverse of [`linear_to_srgb`].
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bricks_are_deterministic_and_have_recessed_mortar() {
        let a = Material::bricks(256);
        let b = Material::bricks(256);
        assert_eq!(a.albedo, b.albedo);
        assert_eq!(a.height, b.height);
        // A brick centre stands higher than a joint (row 0 joint runs along y = 0).
        let centre = a.height.data[(16 * 256 + 32) as usize];
        let joint = a.height.data[32];
        assert!(centre > 0.85 && joint < 0.4, "{centre} {joint}");
        // The normals tilt away from the joint at the brick's top edge: toward image-up (+y).
        let edge = a.normal.texels[(4 * 256 + 32) as usize];
        assert!(edge.y > 0.2, "{edge}");
        a.validate().unwrap();
    }

    #[test]
    fn an_rgba_normal_map_carries_its_height_in_alpha() {
        let dir = std::env::temp_dir().join(format!("relief-alpha-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // RGB: a normal tilted toward +x; alpha: a ramp of heights.
        let rgba = image::RgbaImage::from_fn(16, 8, |x, _| {
            image::Rgba([170, 128, 230, 10 + 15 * x as u8])
        });
        let packed = dir.join("wall_nh.png");
        rgba.save(&packed).unwrap();
        let opaque = dir.join("wall_n.png");
        image::RgbaImage::from_pixel(16, 8, image::Rgba([170, 128, 230, 255]))
            .save(&opaque)
            .unwrap();
        let separate = dir.join("wall_h.png");
        image::GrayImage::from_pixel(16, 8, image::Luma([200]))
            .save(&separate)
            .unwrap();
        let load = |normal: &Path, height: Option<&Path>, alpha: NormalAlpha, invert: bool| {
            Material::from_files(
                &MaterialFiles {
                    normal: Some(normal),
                    height,
                    normal_alpha: alpha,
                    invert_height: invert,
                    ..Default::default()
                },
                0.05,
            )
            .unwrap()
        };
        use NormalAlpha::{Auto, Height, Ignore};
        // (This normal map is constant, so its alpha follows no slopes: only Height takes it.)
        let m = load(&packed, None, Height, false);
        assert!(m.sources.height_in_normal_alpha);
        for x in 0..16 {
            let want = (10 + 15 * x) as f32 / 255.0;
            assert!((m.height.data[x as usize] - want).abs() < 1e-6);
        }
        // The normals come from RGB, as without alpha.
        let plain = load(&opaque, None, Height, false);
        assert_eq!(m.normal, plain.normal);
        assert!(m.describe("height map").contains("alpha channel of"));
        // An opaque (constant) alpha is no height map; nor is alpha when told to ignore it, or
        // when a height file is given.
        assert!(!plain.sources.height_in_normal_alpha);
        assert!(plain.height.data.iter().all(|&h| h == 1.0));
        let ignored = load(&packed, None, Ignore, false);
        assert!(ignored.height.data.iter().all(|&h| h == 1.0));
        let given = load(&packed, Some(&separate), Height, false);
        assert!(!given.sources.height_in_normal_alpha);
        assert!(given
            .height
            .data
            .iter()
            .all(|&h| (h - 200.0 / 255.0).abs() < 1e-6));
        // --invert-height applies to a packed height too.
        let inverted = load(&packed, None, Height, true);
        assert!((inverted.height.data[3] - (1.0 - m.height.data[3])).abs() < 1e-6);

        // Auto: the bricks' normals with their height in alpha are taken (and a depth map in
        // alpha too: the check warns about it later); with a gloss-like mask in alpha, not.
        let bricks = Material::bricks(64);
        let rgb = bricks.normal.encode_rgba8(NormalY::Up);
        let save = |name: &str, alpha: &dyn Fn(usize) -> u8| {
            let data = rgb
                .chunks(4)
                .enumerate()
                .flat_map(|(i, c)| [c[0], c[1], c[2], alpha(i)])
                .collect();
            let p = dir.join(name);
            image::RgbaImage::from_raw(64, 64, data)
                .unwrap()
                .save(&p)
                .unwrap();
            p
        };
        let h8 = |i: usize| (bricks.height.data[i] * 255.0).round() as u8;
        for (name, alpha) in [
            ("bricks_nh.png", &h8 as &dyn Fn(usize) -> u8),
            ("bricks_nd.png", &|i| 255 - h8(i)),
        ] {
            let m = load(&save(name, alpha), None, Auto, false);
            assert!(m.sources.height_in_normal_alpha, "{name}");
            assert_eq!(m.sources.alpha_not_height, None);
        }
        let mask = save("bricks_ngloss.png", &|i| ((i * 7919) % 251) as u8);
        let m = load(&mask, None, Auto, false);
        assert!(!m.sources.height_in_normal_alpha);
        assert!(m.height.data.iter().all(|&h| h == 1.0));
        assert!(m.sources.alpha_not_height.is_some());
        assert!(
            load(&mask, None, Height, false)
                .sources
                .height_in_normal_alpha
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn map_roles_from_names() {
        let g = |n: &str| guess_map_role(Path::new(n));
        assert_eq!(g("rock_albedo.png"), Some(MapRole::Albedo));
        assert_eq!(g("Rock_BaseColor.jpg"), Some(MapRole::Albedo));
        assert_eq!(g("bricks-diffuse.tga"), Some(MapRole::Albedo));
        assert_eq!(g("Wall_Normal_DX.png"), Some(MapRole::Normal));
        assert_eq!(g("wall_nrm.png"), Some(MapRole::Normal));
        assert_eq!(g("wall_nor_gl.png"), Some(MapRole::Normal));
        assert_eq!(g("wall_disp.png"), Some(MapRole::Height));
        assert_eq!(g("wall_Displacement.png"), Some(MapRole::Height));
        assert_eq!(g("wall_depth.png"), Some(MapRole::Height));
        assert_eq!(g("wall_bump.png"), Some(MapRole::Height));
        assert_eq!(g("wall_ao.png"), Some(MapRole::Occlusion));
        assert_eq!(g("Wall_AmbientOcclusion.jpg"), Some(MapRole::Occlusion));
        assert_eq!(g("wall-occlusion.tga"), Some(MapRole::Occlusion));
        assert_eq!(g("cacao_albedo.png"), Some(MapRole::Albedo));
        assert_eq!(g("holiday.png"), None);
        // GGX's maps (ambientCG's and Poly Haven's names among them).
        assert_eq!(g("Metal032_1K_Roughness.jpg"), Some(MapRole::Roughness));
        assert_eq!(g("rock_rough.png"), Some(MapRole::Roughness));
        assert_eq!(g("Metal032_1K_Metalness.jpg"), Some(MapRole::Metallic));
        assert_eq!(g("pipe_metallic.png"), Some(MapRole::Metallic));
        assert_eq!(g("lamp_emissive.png"), Some(MapRole::Emissive));
        assert_eq!(g("Lava004_2K_Emission.jpg"), Some(MapRole::Emissive));
        assert_eq!(g("rock_arm.png"), Some(MapRole::MetallicRoughness));
        assert_eq!(g("Pipe_ORM.png"), Some(MapRole::MetallicRoughness));
        assert_eq!(
            g("pipe_metallicRoughness.png"),
            Some(MapRole::MetallicRoughness)
        );
        assert_eq!(g("Metal_Albedo.png"), Some(MapRole::Albedo));
        assert_eq!(g("rock_diff_1k.jpg"), Some(MapRole::Albedo));
    }

    #[test]
    fn a_folder_packed_or_apart_gives_roughness_from_green_and_metalness_from_blue() {
        let dir = std::env::temp_dir().join(format!("relief-pbr-maps-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("packed")).unwrap();
        std::fs::create_dir_all(dir.join("apart")).unwrap();
        let albedo = RgbaImage::from_pixel(2, 2, image::Rgba([200, 100, 50, 255]));
        for sub in ["packed", "apart"] {
            albedo.save(dir.join(sub).join("pipe_albedo.png")).unwrap();
        }
        image::RgbImage::from_pixel(2, 2, image::Rgb([255, 51, 204]))
            .save(dir.join("packed/pipe_orm.png"))
            .unwrap();
        image::GrayImage::from_pixel(2, 2, image::Luma([51]))
            .save(dir.join("apart/pipe_roughness.png"))
            .unwrap();
        image::GrayImage::from_pixel(2, 2, image::Luma([204]))
            .save(dir.join("apart/pipe_metalness.png"))
            .unwrap();
        for sub in ["packed", "apart"] {
            let (maps, report) = maps_in_dir(&dir.join(sub)).unwrap();
            assert!(
                maps.roughness.is_some() && maps.metallic.is_some(),
                "{report:?}"
            );
            let files = MaterialFiles {
                albedo: maps.albedo.as_deref(),
                roughness: maps.roughness.as_deref(),
                metallic: maps.metallic.as_deref(),
                ..MaterialFiles::default()
            };
            let m = Material::from_files(&files, 0.05).unwrap();
            let (r, mt) = (m.roughness.unwrap(), m.metallic.unwrap());
            assert!(
                r.data.iter().all(|v| (v - 0.2).abs() < 1e-6),
                "{sub}: {:?}",
                r.data
            );
            assert!(
                mt.data.iter().all(|v| (v - 0.8).abs() < 1e-6),
                "{sub}: {:?}",
                mt.data
            );
            assert_eq!(m.pbr_factors, None, "a folder has no factors of its own");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn oversized_maps_are_downscaled_with_a_note() {
        let mut m = Material::bricks(64);
        let notes = m.fit_within(16);
        assert_eq!(notes.len(), 3, "{notes:?}");
        assert!(notes[0].contains("64×64 downscaled to 16×16"), "{notes:?}");
        assert_eq!(m.albedo.dimensions(), (16, 16));
        assert_eq!(m.normal.width, 16);
        // The height map's exact pyramid is stored twice as wide: 8×8 is what fits 16.
        assert_eq!((m.height.width, m.height.height), (8, 8));
        assert!(
            notes[2].contains("64×64 downscaled to 8×8") && notes[2].contains("exact pyramid"),
            "{notes:?}"
        );
        assert!(m.fit_within(16).is_empty());
        // An emission map too, its factor kept.
        m.emission = Some(Emission {
            map: Some(RgbaImage::new(40, 20)),
            factor: [2.0; 3],
        });
        let notes = m.fit_within(16);
        assert!(
            notes.len() == 1 && notes[0].contains("emission map 40×20 downscaled to 10×5"),
            "{notes:?}"
        );
        let e = m.emission.as_ref().unwrap();
        assert_eq!(
            (e.map.as_ref().unwrap().dimensions(), e.factor),
            ((10, 5), [2.0; 3])
        );
    }

    #[test]
    fn srgb_round_trip() {
        for i in 0..=255 {
            let c = i as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-5);
        }
    }
}
