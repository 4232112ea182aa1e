//! The option values' parsers (`--light`, `--size`, `--ambient`, ...): each refuses what it cannot
//! take with a message naming the value and what is accepted.

use anyhow::Result;
use glam::{Vec2, Vec3};
use relief_core::procedural::Builtin;
use relief_core::Material;
use relief_render::{Brdf, Camera, DebugView, Light};
use std::str::FromStr;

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
pub(super) fn parse_light(s: &str) -> Result<Light, String> {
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
pub(super) fn parse_hex_bytes(c: &str, what: &str) -> Result<[u8; 3], String> {
    let c = c.trim_start_matches('#');
    if c.len() != 6 || !c.chars().all(|ch| ch.is_ascii_hexdigit()) {
        return Err(format!("{what} `{c}` is not RRGGBB hex"));
    }
    let byte = |i: usize| u8::from_str_radix(&c[i..i + 2], 16).unwrap();
    Ok([byte(0), byte(2), byte(4)])
}

/// `RRGGBB` to linear RGB ([`parse_hex_bytes`]).
pub(super) fn parse_hex_color(c: &str, what: &str) -> Result<Vec3, String> {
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

pub(super) fn parse_shininess(s: &str) -> Result<f32, String> {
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

pub(super) fn parse_roughness(s: &str) -> Result<f32, String> {
    let min = relief_render::MIN_ROUGHNESS;
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (min..=1.0).contains(x))
        .ok_or_else(|| format!("roughness `{s}` is not a number in {min}..=1"))
}

pub(super) fn parse_metallic(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (0.0..=1.0).contains(x))
        .ok_or_else(|| format!("metallic `{s}` is not a number in 0..=1"))
}

pub(super) fn parse_specular(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (0.0..=10.0).contains(x))
        .ok_or_else(|| format!("specular strength `{s}` is not a number in 0..=10"))
}

/// `RRGGBB` (the background's sRGB colour) or `env` (the environment, `--env`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Background {
    /// A colour, linear.
    Colour(Vec3),
    /// The environment along each pixel's view ray.
    Env,
}

impl FromStr for Background {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("env") {
            return Ok(Background::Env);
        }
        parse_hex_color(s, "background colour (or `env`)").map(Background::Colour)
    }
}

/// `--env`: what lights the scene besides its lights.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvSpec {
    /// The uniform sky of `--ambient`.
    None,
    /// The built-in studio ([`relief_core::env::Environment::studio`]).
    Studio,
    /// An equirectangular map file.
    File(std::path::PathBuf),
}

impl FromStr for EnvSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "none" => EnvSpec::None,
            "studio" => EnvSpec::Studio,
            "" => return Err("an empty environment: give a PATH, studio or none".into()),
            path => EnvSpec::File(path.into()),
        })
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

pub(super) fn parse_debug(s: &str) -> Result<DebugView, String> {
    match s.parse::<DebugView>().map_err(|e| e.to_string())? {
        // Raw floats: only meaningful on the float target `relief bench` reads back.
        DebugView::Hit => Err("debug view `hit` is internal to `relief bench`".into()),
        DebugView::Ray => Err("debug view `ray` is internal to `--debug error`".into()),
        DebugView::Level => Err("debug view `level` is internal to `--debug error`".into()),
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

pub fn parse_lod_bias(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (-16.0..=16.0).contains(x))
        .ok_or_else(|| format!("lod bias `{s}` is not a number of levels in -16..=16"))
}

pub fn parse_penumbra_planes(s: &str) -> Result<u32, String> {
    let max = relief_render::MAX_PENUMBRA_PLANES;
    s.parse::<u32>()
        .ok()
        .filter(|n| (1..=max).contains(n))
        .ok_or_else(|| format!("penumbra planes `{s}` is not a whole number in 1..={max}"))
}

pub(super) fn parse_height_scale(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (0.0..=1.0).contains(x))
        .ok_or_else(|| format!("height scale `{s}` is not a number in 0..=1 (UV units)"))
}

pub fn parse_env_rotate(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (-3600.0..=3600.0).contains(x))
        .ok_or_else(|| {
            format!("environment rotation `{s}` is not a number of degrees in -3600..=3600")
        })
}

pub fn parse_env_intensity(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (0.0..=1000.0).contains(x))
        .ok_or_else(|| format!("environment intensity `{s}` is not a number in 0..=1000"))
}

/// `--mapping`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MappingKind {
    /// The mesh's texture coordinates.
    Uv,
    /// Projected along the object-space axes.
    Triplanar,
}

pub fn parse_mapping_scale(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && *x > 0.0 && *x <= 1e6)
        .ok_or_else(|| format!("mapping scale `{s}` is not a positive number of object units"))
}

pub fn parse_mapping_sharpness(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (1.0..=64.0).contains(x))
        .ok_or_else(|| format!("mapping sharpness `{s}` is not a number in 1..=64"))
}
