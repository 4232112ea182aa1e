//! What a frame shows: the technique, debug view, camera, lights and shading parameters.

use glam::{Mat4, Vec2, Vec3};
use std::fmt;
use std::str::FromStr;

pub use crate::error::ParseError;
use crate::resources::{GpuMaterial, GpuMesh};

// The limits of what a scene can ask for (the shader sizes its arrays and loops by them).

/// The most point lights a frame uses (the shader's `MAX_LIGHTS`).
pub const MAX_LIGHTS: usize = 8;

/// The largest light angle (degrees, the lights' angular diameter) that penumbrae are drawn for:
/// a larger one is clamped to it.
pub const MAX_LIGHT_ANGLE: f32 = 45.0;

/// The most vertical strips a penumbra's disc is cut into ([`Shading::penumbra_planes`];
/// mesh/bindings.wgsl's `MAX_PENUMBRA_PLANES`). One plane is cheapest but has no side penumbrae beside a
/// pillar's shadow; three give them and cut the error against the brute-force disc 2-5 times
/// (docs/techniques.md, "penumbrae", has the measurements).
pub const MAX_PENUMBRA_PLANES: u32 = 8;
/// The penumbra planes a scene uses unless it says otherwise ([`MAX_PENUMBRA_PLANES`]).
pub const DEFAULT_PENUMBRA_PLANES: u32 = 3;

/// A [`Shading::lod_bias`] that keeps `exact` at level 0, the full-resolution field, whatever
/// the footprint (no footprint is 2^64 texels a pixel).
pub const FULL_RESOLUTION: f32 = -64.0;

/// The most texels a side of a sampled ambient occlusion bake has: larger height maps are
/// baked at their size halved until it fits (a 4096² map at 1024², each bake then costing what
/// a 1024² one does, about 1.3 s on lavapipe, instead of sixteen times that). The occlusion
/// varies over its radius, 51 texels of 1024 at the default radius, so a coarser grid loses
/// little.
pub const MAX_BAKED_AO_SIZE: u32 = 1024;

macro_rules! named_enum {
    ($(#[$m:meta])* $name:ident, $what:literal, { $($(#[$vm:meta])* $v:ident = $s:literal),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name { $($(#[$vm])* $v),+ }

        impl $name {
            /// Every value, in the order of their shader ids.
            pub const ALL: &'static [$name] = &[$($name::$v),+];
            /// The spelling used on the command line and in the viewer.
            pub fn name(self) -> &'static str {
                match self { $($name::$v => $s),+ }
            }
        }
        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result { f.write_str(self.name()) }
        }
        impl FromStr for $name {
            type Err = ParseError;
            fn from_str(s: &str) -> Result<Self, ParseError> {
                let lower = s.to_ascii_lowercase();
                $name::ALL.iter().copied().find(|v| v.name() == lower).ok_or_else(|| ParseError {
                    what: $what,
                    got: s.to_string(),
                    expected: $name::ALL.iter().map(|v| v.name()).collect::<Vec<_>>().join(", "),
                })
            }
        }
    };
}

named_enum!(
    /// How the surface is shaded. The numeric order is the shader's (`TECH_*` in mesh/bindings.wgsl).
    Technique, "technique", {
        /// The vertex normal only: the "before" picture.
        Flat = "flat",
        /// Tangent-space normal mapping.
        Normal = "normal",
        /// The tutorial's parallax: one offset along the eye vector by the height at the pixel.
        Parallax = "parallax",
        /// Steep parallax: a linear march through depth layers (stair-steps by design).
        Steep = "steep",
        /// Parallax occlusion mapping: the march plus linear interpolation of the last step.
        Pom = "pom",
        /// Relief mapping: the march plus binary-search refinement.
        Relief = "relief",
        /// The exact intersection with the bilinear height field, by maximum-mipmap traversal.
        Exact = "exact",
    }
);

named_enum!(
    /// A debug visualisation replacing the lit colour.
    DebugView, "debug view", {
        /// The lit picture.
        None = "none",
        /// The shading normal in view space, encoded `n * 0.5 + 0.5`.
        Normals = "normals",
        /// The tangent `T` in view space.
        Tangents = "tangents",
        /// The bitangent `B = w · cross(N, T)` in view space.
        Bitangents = "bitangents",
        /// `fract(uv)` as red/green, after parallax.
        Uv = "uv",
        /// The height map at the (traced) texture coordinate.
        Height = "height",
        /// Height samples per pixel: blue 0, green 32, red 64 or more.
        Steps = "steps",
        /// Traced depth below the polygon: white at the top, black at the deepest point.
        Depth = "depth",
        /// Raw `(u, v, depth, samples)` for a float target (what `relief bench` reads back).
        Hit = "hit",
        /// Hit error against the CPU reference tracer, in texels. Not drawn by the shader: the
        /// caller traces the reference and composes the heatmap (`accuracy::hit_error`).
        Error = "error",
        /// The first light's visibility through the height field as the shadow mode sees it, and
        /// past the casting objects ([`crate::Object::casts_shadow`]):
        /// white lit, black shadowed (white everywhere with shadows off).
        Shadow = "shadow",
        /// Raw `(u, v, shift.x, shift.y)` for a float target: the ray each pixel traces, its
        /// entry UV and UV displacement per unit depth, as the shader computed them (the CPU
        /// reference of meshes other than the built-in quad traces these).
        Ray = "ray",
        /// The footprint's mip level that `exact` traces its field at (blue level 0, green 3,
        /// red 6 or coarser; between integers two levels blend): what `--lod-bias` moves.
        Lod = "lod",
        /// Raw `(level, 0, 0, 0)` for a float target: the level [`DebugView::Lod`] shows, bias
        /// applied, before clamping (the CPU reference traces the same fields).
        Level = "level",
    }
);

named_enum!(
    /// Self-shadowing by the height field. The numeric order is the shader's (`SHADOW_*`).
    Shadows, "shadow mode", {
        /// No self-shadowing.
        Off = "off",
        /// A 16-step march toward each light; the light is dimmed by the highest occluder above
        /// the ray, weighted toward the hit (Tatarchuk 2006): a soft penumbra, but occluders
        /// thinner than a step can be stepped over.
        Soft = "soft",
        /// The exact tracer run from the light down to the shaded surface point (for `exact`
        /// its hit, for the marches the field's point at the UV they shade, since their traced
        /// point lies off the surface and would shadow itself): lit exactly when nothing of the
        /// bilinear field lies between them. Hard-edged, or with a light size (an angle or a
        /// sphere radius) the share of the light's disc above the point's exact horizon; misses
        /// no occluder however thin.
        Exact = "exact",
    }
);

named_enum!(
    /// The specular model of the lights' reflection. The numeric order is the shader's.
    Brdf, "BRDF", {
        /// Blinn-Phong (Blinn 1977), the tutorial's: Lambert diffuse plus
        /// `specular · max(N·H, 0)^shininess`.
        BlinnPhong = "blinn-phong",
        /// The metallic-roughness model of glTF 2.0 and the engines: the GGX / Trowbridge-Reitz
        /// distribution (Walter et al. 2007) with height-correlated Smith visibility (Heitz
        /// 2014) and Schlick's Fresnel, α = roughness² (Burley 2012), a dielectric's F0 = 0.04
        /// and a metal's its albedo, which then has no diffuse part.
        Ggx = "ggx",
    }
);

impl Brdf {
    /// Its id in the shader (`BRDF_*` in mesh/bindings.wgsl).
    pub fn shader_id(self) -> u32 {
        self as u32
    }
}

/// The least roughness GGX takes ([`Shading::roughness`]): below it α² falls under f32's
/// resolution of `1 − (N·H)²` at the highlight's centre (Filament clamps at the same 0.045).
pub const MIN_ROUGHNESS: f32 = 0.045;
/// The default GGX roughness.
pub const DEFAULT_ROUGHNESS: f32 = 0.5;

impl Shadows {
    /// Its id in the shader (`SHADOW_*` in mesh/bindings.wgsl).
    pub fn shader_id(self) -> u32 {
        self as u32
    }
    /// The mode `technique` draws: none for `flat` and `normal`, which have no relief to
    /// shadow (so that they share one pipeline whatever the mode).
    pub fn for_technique(self, technique: Technique) -> Shadows {
        if technique.uses_height() {
            self
        } else {
            Shadows::Off
        }
    }
}

impl Technique {
    /// Its id in the shader (`TECH_*` in mesh/bindings.wgsl).
    pub fn shader_id(self) -> u32 {
        self as u32
    }
    /// Whether this technique reads the height map.
    pub fn uses_height(self) -> bool {
        self as u32 >= Technique::Parallax as u32
    }
}

impl DebugView {
    /// Its id in the shader (`DEBUG_*` in mesh/bindings.wgsl).
    pub fn shader_id(self) -> u32 {
        self as u32
    }
}

/// A light in world space: a point light, or a directional one (a sun: a point at infinity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// A point light's position; a directional light's direction *toward* the light (any
    /// length but zero).
    pub position: Vec3,
    /// Linear RGB.
    pub color: Vec3,
    /// Scales the colour; a point light falls off as `intensity / (1 + d²)`, a directional one
    /// does not fall off.
    pub intensity: f32,
    /// Directional: the same direction and intensity at every point.
    pub directional: bool,
    /// Its own angular diameter as seen from the surface, in degrees (the penumbrae of exact
    /// shadows); `None`: [`Shading::light_angle`].
    pub angle: Option<f32>,
    /// A point light's sphere radius in world units: its angle then follows its distance from
    /// each shaded point, `2 asin(r / d)` (a nearer light casts wider penumbrae); overrides
    /// `angle`. Ignored for a directional light.
    pub radius: Option<f32>,
    /// A spot light's cone (a glTF file's `KHR_lights_punctual` spot); `None`: it shines in
    /// every direction. Ignored for a directional light.
    pub spot: Option<Spot>,
    /// The distance past which a point or spot light lights nothing, reached smoothly by the
    /// window `clamp(1 − (d / range)⁴, 0, 1)` that `KHR_lights_punctual` recommends; `None`:
    /// unbounded.
    pub range: Option<f32>,
    /// It falls off as `intensity / d²` (physical: a glTF file's lights, whose intensities are
    /// candela) instead of relief's `intensity / (1 + d²)`, which has no singularity at the
    /// light and keeps the CLI's unit-scale scenes' numbers simple.
    pub inverse_square: bool,
}

/// A spot light's cone (`KHR_lights_punctual`): full intensity within `inner` radians of its
/// axis, nothing past `outer`, and between them the square of a linear ramp in the cosine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spot {
    /// The way it shines (world space, any length but zero).
    pub direction: Vec3,
    /// Where the fall-off begins, radians from the axis.
    pub inner: f32,
    /// Where it ends (the cone's half-angle).
    pub outer: f32,
}

impl Spot {
    /// The cone's (scale, offset): the attenuation is `clamp(cos θ · scale + offset, 0, 1)²`
    /// for a direction `θ` off the axis, as `KHR_lights_punctual`'s implementation note has it.
    pub fn scale_offset(&self) -> (f32, f32) {
        let (ci, co) = (self.inner.cos(), self.outer.cos());
        let scale = 1.0 / (ci - co).max(1e-3);
        (scale, -co * scale)
    }
}

impl Light {
    /// A point light's default intensity.
    pub const DEFAULT_INTENSITY: f32 = 2.0;
    /// A directional light's default intensity: a surface facing it gets its full colour.
    pub const DEFAULT_DIRECTIONAL_INTENSITY: f32 = 1.0;

    /// A point light at `position` (world space) of linear `color` times `intensity`, falling off as `I / (1 + d²)`.
    pub fn point(position: Vec3, color: Vec3, intensity: f32) -> Light {
        Light {
            position,
            color,
            intensity,
            directional: false,
            angle: None,
            radius: None,
            spot: None,
            range: None,
            inverse_square: false,
        }
    }

    /// A directional light (a sun) shining from direction `toward` (world space).
    pub fn directional(toward: Vec3, color: Vec3, intensity: f32) -> Light {
        Light {
            position: toward,
            color,
            intensity,
            directional: true,
            angle: None,
            radius: None,
            spot: None,
            range: None,
            inverse_square: false,
        }
    }

    /// The same light with its own angular diameter (degrees).
    pub fn with_angle(self, degrees: f32) -> Light {
        Light {
            angle: Some(degrees),
            ..self
        }
    }

    /// The same point light as a sphere of `radius` world units.
    pub fn with_radius(self, radius: f32) -> Light {
        Light {
            radius: Some(radius),
            ..self
        }
    }

    /// A point light's sphere radius (0 for none, and for a directional light).
    pub fn sphere_radius(&self) -> f32 {
        if self.directional {
            0.0
        } else {
            self.radius.unwrap_or(0.0).max(0.0)
        }
    }

    /// Whether it has a size under `shading` (an angle or a sphere radius): its exact shadows
    /// have penumbrae.
    pub fn has_size(&self, shading: &Shading) -> bool {
        self.sphere_radius() > 0.0 || self.angle_under(shading) > 0.0
    }

    /// Its angular diameter in degrees under `shading`: its own, else the scene's, clamped to
    /// [`MAX_LIGHT_ANGLE`] (a sphere light's follows its distance instead).
    pub fn angle_under(&self, shading: &Shading) -> f32 {
        self.angle
            .unwrap_or(shading.light_angle)
            .clamp(0.0, MAX_LIGHT_ANGLE)
    }

    /// The default scene's light: low over the quad's right side, so that its specular highlight
    /// lies on the visible part of the surface.
    pub fn default_light() -> Light {
        Light::point(DEFAULT_LIGHT, Vec3::ONE, Light::DEFAULT_INTENSITY)
    }
}

/// The default view of the quad: 55° off its normal.
pub const DEFAULT_EYE: Vec3 = Vec3::new(0.0, 1.25, 1.8);
/// The default camera's target.
pub const DEFAULT_TARGET: Vec3 = Vec3::new(0.0, 0.0, 0.15);
/// The default light's position.
pub const DEFAULT_LIGHT: Vec3 = Vec3::new(0.7, 0.6, 0.5);
/// The default vertical field of view, degrees.
pub const DEFAULT_FOV: f32 = 45.0;

/// A perspective or orthographic camera (right-handed, Y up, depth 0..1 as wgpu wants).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Where it is (world space).
    pub eye: Vec3,
    /// What it looks at (world space).
    pub target: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y_deg: f32,
    /// Near clip distance.
    pub near: f32,
    /// Far clip distance.
    pub far: f32,
    /// Orthographic, with this half-height of the view in world units (a glTF camera's
    /// `ymag`); `None`: perspective at `fov_y_deg`. Every pixel then looks along the view axis,
    /// so the eye vector in tangent space is the same across a flat surface (the shader tells
    /// the two apart by the projection's last row).
    pub ortho: Option<f32>,
}

impl Camera {
    /// A camera at `eye` looking at `target` with a vertical field of view in degrees.
    pub fn new(eye: Vec3, target: Vec3, fov_y_deg: f32) -> Camera {
        let d = (eye - target).length().max(1e-3);
        Camera {
            eye,
            target,
            fov_y_deg,
            near: d * 0.01,
            far: d * 100.0,
            ortho: None,
        }
    }

    /// An orthographic camera at `eye` looking at `target`, showing `half_height` world units
    /// above and below the view axis.
    pub fn orthographic(eye: Vec3, target: Vec3, half_height: f32) -> Camera {
        Camera {
            ortho: Some(half_height),
            ..Camera::new(eye, target, DEFAULT_FOV)
        }
    }

    /// The default scene's camera (see [`DEFAULT_EYE`]).
    pub fn default_view() -> Camera {
        Camera::new(DEFAULT_EYE, DEFAULT_TARGET, DEFAULT_FOV)
    }

    /// The world → view matrix. The up vector is +Y unless the view looks straight along Y.
    pub fn view(&self) -> Mat4 {
        let fwd = (self.target - self.eye).normalize_or_zero();
        let up = if fwd.cross(Vec3::Y).length_squared() < 1e-6 {
            Vec3::NEG_Z
        } else {
            Vec3::Y
        };
        Mat4::look_at_rh(self.eye, self.target, up)
    }

    /// View → clip for `aspect` (width / height), depth 0..1.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        match self.ortho {
            Some(h) => Mat4::orthographic_rh(-h * aspect, h * aspect, -h, h, self.near, self.far),
            None => Mat4::perspective_rh(self.fov_y_deg.to_radians(), aspect, self.near, self.far),
        }
    }
}

/// The default ambient radiance (linear, grey).
pub const DEFAULT_AMBIENT: Vec3 = Vec3::splat(0.06);
/// The default Blinn-Phong exponent.
pub const DEFAULT_SHININESS: f32 = 48.0;
/// The default specular strength.
pub const DEFAULT_SPECULAR: f32 = 0.5;
/// The default background: a near-black blue-grey, linear RGBA.
pub const DEFAULT_BACKGROUND: [f64; 4] = [0.02, 0.02, 0.025, 1.0];

/// Shading parameters shared by every technique.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shading {
    /// How the surface is shaded: flat, normal mapping or a parallax technique.
    pub technique: Technique,
    /// A debug view drawn instead of the lit picture.
    pub debug: DebugView,
    /// Depth of the height field in texture-coordinate units.
    pub height_scale: f32,
    /// Parallax offset limiting (Welsh 2004) for the single-step `parallax` technique.
    pub offset_limit: bool,
    /// Layer counts for the marching techniques: `min` facing the viewer, `max` at grazing angles.
    pub layers: (u32, u32),
    /// Binary-search steps of `relief`.
    pub refine: u32,
    /// Discard fragments whose traced UV leaves `[0, 1]` (for non-tiling materials).
    pub silhouette: bool,
    /// Self-shadowing by the height field toward each light.
    pub shadows: Shadows,
    /// Write the depth of the traced point rather than the polygon's.
    pub depth_offset: bool,
    /// Toksvig's specular correction from the normal map's mip length (Toksvig 2005).
    pub toksvig: bool,
    /// Penumbra sharpness of the soft self-shadows.
    pub shadow_sharpness: f32,
    /// Angular diameter of the lights as seen from the surface, in degrees (the sun's is 0.53),
    /// for those without their own ([`Light::angle`]): with [`Shadows::Exact`], shadows get the
    /// penumbra of a disc that size; 0 gives hard shadows. Clamped to
    /// [`MAX_LIGHT_ANGLE`].
    pub light_angle: f32,
    /// Vertical strips a light's disc is cut into for its penumbra, each seen past the horizon
    /// in its own vertical plane (1: the light's plane alone, horizon mapping's usual
    /// approximation, under which an occluder's corner casts the penumbra of an edge; each
    /// more costs one more horizon walk per light and pixel in penumbra pipelines). Clamped to
    /// `1..=`[`MAX_PENUMBRA_PLANES`].
    pub penumbra_planes: u32,
    /// How many times the material repeats across the mesh's texture coordinates, per axis:
    /// both UV sets are multiplied by it before anything reads them (tiling). The height scale
    /// stays in UV units of one repeat, so a material tiled more often is shallower in the world
    /// by as much as it is smaller: the same relief, scaled. Positive.
    pub uv_scale: Vec2,
    /// Linear radiance of the ambient term, a uniform sky: multiplied by the albedo, and under
    /// GGX by the diffuse part's albedo plus the lobe's directional albedo `F0 · A + B`
    /// ([`relief_core::brdf`]) times `specular`.
    pub ambient: Vec3,
    /// Blinn-Phong exponent (Blinn 1977): larger, a smaller and sharper highlight.
    pub shininess: f32,
    /// Strength of the specular term against the diffuse one.
    pub specular: f32,
    /// The specular model: Blinn-Phong (with `shininess`) or GGX (with `roughness` and
    /// `metallic`).
    pub brdf: Brdf,
    /// GGX's perceptual roughness, [`MIN_ROUGHNESS`]..=1 (α = roughness²).
    pub roughness: f32,
    /// GGX's metalness, 0..=1: F0 runs from a dielectric's 0.04 to the albedo, and the diffuse
    /// part from the albedo to none.
    pub metallic: f32,
    /// Shadows of the objects that cast them ([`Object::casts_shadow`]) on everything drawn,
    /// through shadow maps looked up at the traced point (`crate::shadow`).
    pub object_shadows: bool,
    /// Height-field ambient occlusion: the ambient term is dimmed by the share of the sky the
    /// field leaves visible from the shaded point, counting occluders within this distance of it
    /// (UV units of one repeat; 0: off). For the parallax techniques.
    pub ao_radius: f32,
    /// Draw that ambient occlusion from a bake: once per material, height scale and radius, at
    /// every texel centre of a map the height map's size (at most
    /// [`MAX_BAKED_AO_SIZE`] a side; exact there, filtered between),
    /// sampled at the traced point, instead of eight horizon walks per pixel every frame.
    /// Where it cannot be baked (a `silhouette` material, whose outside is empty; an adapter
    /// that cannot render R16Float) the walks are made. The `steps` view counts the reads made
    /// per pixel: the walks, or none for a bake.
    pub ao_baked: bool,
    /// The environment's radiance scale (image-based lighting, [`Scene::environment`]).
    pub env_intensity: f32,
    /// The environment's rotation about +Y, degrees.
    pub env_rotation: f32,
    /// Draw the environment behind the scene (where nothing is drawn) instead of the clear
    /// colour.
    pub env_background: bool,
    /// How the relief mesh's objects ([`Object::tiles`]) read their material: through their
    /// texture coordinates, or projected along the object-space axes.
    pub mapping: Mapping,
    /// Added to the footprint's mip level before `exact` picks the fields it traces
    /// ([`relief_core::field`]): negative sharper (level 0 sooner, more reads), positive
    /// cheaper and smoother.
    pub lod_bias: f32,
}

/// How a material is laid on a mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Mapping {
    /// Through the mesh's texture coordinates.
    #[default]
    Uv,
    /// Triplanar: projected along the three object-space axes, blended by the normal's
    /// components to the power `sharpness`, `scale` object units per repeat of the material.
    /// A parallax technique traces each plane of weight at least 0.05 in the plane's own
    /// tangent frame; the relief's self-shadows, `--ao` and the silhouette are not drawn.
    /// See mesh/triplanar.wgsl.
    Triplanar {
        /// Object-space units per repeat.
        scale: f32,
        /// The blend's exponent (higher: sharper transitions between planes).
        sharpness: f32,
    },
}

impl Shading {
    /// Whether drawing with this shading reads a material's exact fields (`exact`, exact
    /// shadows, height-field ambient occlusion): materials loaded with
    /// [`crate::GpuMaterial::deferred`] build them before such a draw.
    pub fn reads_exact_fields(&self) -> bool {
        let t = self.technique;
        t == Technique::Exact
            || (t.uses_height() && (self.shadows == Shadows::Exact || self.ao_radius > 0.0))
    }

    /// Whether drawing with this shading samples a material's height map texture: a marching
    /// technique, soft self-shadows, or a debug view of the relief (its heights, its trace,
    /// its level). `flat` and `normal` do not, nor `exact` without soft shadows (it traces the
    /// exact fields, built from the map on the CPU), so a caller may upload a one-texel height
    /// map for them ([`crate::GpuMaterial::with_uploads`]; relief render does: 43 MiB less at
    /// 4096²).
    pub fn reads_height_map(&self) -> bool {
        use DebugView as D;
        let relief_view = !matches!(
            self.debug,
            D::None | D::Normals | D::Tangents | D::Bitangents | D::Uv
        );
        relief_view
            || match self.technique {
                Technique::Flat | Technique::Normal => false,
                Technique::Exact => self.shadows == Shadows::Soft,
                _ => true,
            }
    }
}

impl Default for Shading {
    fn default() -> Self {
        Shading {
            technique: Technique::Normal,
            debug: DebugView::None,
            height_scale: relief_core::material::DEFAULT_HEIGHT_SCALE,
            offset_limit: false,
            layers: (8, 32),
            refine: 5,
            silhouette: false,
            shadows: Shadows::Off,
            depth_offset: false,
            toksvig: true,
            shadow_sharpness: 12.0,
            light_angle: 0.0,
            penumbra_planes: DEFAULT_PENUMBRA_PLANES,
            uv_scale: Vec2::ONE,
            ambient: DEFAULT_AMBIENT,
            shininess: DEFAULT_SHININESS,
            specular: DEFAULT_SPECULAR,
            brdf: Brdf::BlinnPhong,
            roughness: DEFAULT_ROUGHNESS,
            metallic: 0.0,
            object_shadows: true,
            ao_radius: 0.0,
            ao_baked: false,
            env_intensity: 1.0,
            env_rotation: 0.0,
            lod_bias: 0.0,
            env_background: false,
            mapping: Mapping::Uv,
        }
    }
}

/// One drawn mesh with its material and placement.
#[derive(Clone, Copy)]
pub struct Object<'a> {
    /// Its mesh, uploaded.
    pub mesh: &'a GpuMesh,
    /// Its material, uploaded.
    pub material: &'a GpuMaterial,
    /// Model → world.
    pub model: Mat4,
    /// Whether it casts shadows on the scene ([`Shading::object_shadows`]): the CLI's objects
    /// all do. A relief mesh is drawn into the shadow maps at the bottom of its relief, so that
    /// its polygons, which lie above the relief, do not shadow the traced points under them,
    /// and a plane that can shadow nothing drawn is left out (`crate::shadow`).
    pub casts_shadow: bool,
    /// Whether [`Shading::uv_scale`] tiles its material: the relief mesh's parts do; the CLI's
    /// `--add` objects, whose materials are their own, do not.
    pub tiles: bool,
}

/// Everything one `render` call draws.
#[derive(Clone, Copy)]
pub struct Scene<'a> {
    /// What is drawn.
    pub objects: &'a [Object<'a>],
    /// From where.
    pub camera: Camera,
    /// At most [`crate::MAX_LIGHTS`] are used.
    pub lights: &'a [Light],
    /// Image-based lighting: the environment that replaces the uniform ambient sky (its
    /// diffuse irradiance and prefiltered specular, [`crate::env`]); `None`: the sky of
    /// [`Shading::ambient`].
    pub environment: Option<&'a crate::env::GpuEnvironment>,
    /// How (technique, height scale, shadows, BRDF, ...).
    pub shading: Shading,
    /// Linear RGBA background.
    pub clear: [f64; 4],
    /// Draw only inside this rectangle `[x, y, width, height]` of the target (pixels), keeping
    /// what the target holds elsewhere (the viewer's A/B split). `None`: the whole target,
    /// cleared to `clear` first.
    pub scissor: Option<[u32; 4]>,
    /// Draw into this rectangle `[x, y, width, height]` of the target (pixels) as if it were the
    /// whole target (the camera's aspect is its aspect). `None`: the whole target.
    pub viewport: Option<[u32; 4]>,
}
