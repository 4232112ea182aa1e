//! Procedural height fields for tests, `relief bench` and `relief render --builtin`: each
//! stresses a tracer differently.

use crate::height::{Border, HeightMap};
use crate::material::Material;
use crate::normal_map::NormalMap;
use image::RgbaImage;

/// Sharp square steps: a grid of flat-topped blocks of four heights with vertical walls, the
/// worst case for linear marches (they cut corners and miss thin walls).
pub fn steps(size: u32) -> HeightMap {
    let cell = (size / 8).max(2);
    HeightMap::new(size, size, |x, y| {
        let (cx, cy) = (x / cell, y / cell);
        let gap = x % cell < cell / 8 || y % cell < cell / 8;
        if gap {
            0.0
        } else {
            [1.0, 0.75, 0.5, 0.25][((cx * 3 + cy * 5) % 4) as usize]
        }
    })
}

/// Smooth dunes: low-frequency sines, the easy case every technique should get nearly right.
pub fn dunes(size: u32) -> HeightMap {
    use std::f32::consts::TAU;
    HeightMap::new(size, size, |x, y| {
        let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
        let a = (TAU * (2.0 * u + 0.3 * (TAU * v).sin())).sin();
        let b = (TAU * (3.0 * v + u)).sin();
        0.5 + 0.3 * a + 0.2 * b
    })
}

/// High-frequency noise: an independent random height per 2×2 texels, the hardest case for
/// mip selection and thin features.
pub fn noise(size: u32) -> HeightMap {
    HeightMap::new(size, size, |x, y| {
        let mut h = (x / 2).wrapping_mul(0x9E37_79B1) ^ (y / 2).wrapping_mul(0x85EB_CA77);
        h ^= h >> 15;
        h = h.wrapping_mul(0x2C1B_3C6D);
        h ^= h >> 12;
        (h >> 8) as f32 / (1u32 << 24) as f32
    })
}

/// A material around a height field: grey-green albedo shaded by height, normals by Sobel.
pub fn material_from_height(name: &str, height: HeightMap, height_scale: f32) -> Material {
    let normal: NormalMap = height.normals_at(height_scale, Border::Wrap);
    let albedo = RgbaImage::from_fn(height.width, height.height, |x, y| {
        let h = height.data[(y * height.width + x) as usize];
        let c = |base: f32| ((base * (0.55 + 0.45 * h)).clamp(0.0, 1.0) * 255.0) as u8;
        image::Rgba([c(0.80), c(0.78), c(0.66), 255])
    });
    Material {
        native: Default::default(),
        name: name.into(),
        albedo,
        normal,
        height,
        occlusion: None,
        roughness: None,
        metallic: None,
        pbr_factors: None,
        emission: None,
        surface: Default::default(),
        sources: Default::default(),
    }
}

/// The built-in materials: the bench's four scenes, which `relief render` and `relief view`
/// draw with `--builtin NAME[:SIZE]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    /// [`Material::bricks`], the default scene.
    Bricks,
    /// [`steps`].
    Steps,
    /// [`dunes`].
    Dunes,
    /// [`noise`].
    Noise,
}

impl Builtin {
    /// Every built-in material.
    pub const ALL: [Builtin; 4] = [
        Builtin::Bricks,
        Builtin::Steps,
        Builtin::Dunes,
        Builtin::Noise,
    ];

    /// The map sizes a built-in material can be made at (the steps need eight cells of at
    /// least two texels; 4096² already needs 341 MiB for the exact pyramid alone).
    pub const SIZES: std::ops::RangeInclusive<u32> = 16..=4096;

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Builtin::Bricks => "bricks",
            Builtin::Steps => "steps",
            Builtin::Dunes => "dunes",
            Builtin::Noise => "noise",
        }
    }

    /// The material at `size`² texels, its normal map derived for `height_scale` (Sobel, as
    /// for a height map given alone) so lighting and parallax show the same depth.
    pub fn material(self, size: u32, height_scale: f32) -> Material {
        let from = |h| material_from_height(self.name(), h, height_scale);
        match self {
            Builtin::Bricks => Material::bricks_at(size, height_scale),
            Builtin::Steps => from(steps(size)),
            Builtin::Dunes => from(dunes(size)),
            Builtin::Noise => from(noise(size)),
        }
    }
}

impl std::str::FromStr for Builtin {
    type Err = String;

    fn from_str(s: &str) -> Result<Builtin, String> {
        Builtin::ALL
            .into_iter()
            .find(|b| b.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Builtin::ALL.iter().map(|b| b.name()).collect();
                format!("no built-in material `{s}` (one of {})", names.join(", "))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_parse_by_name_and_light_at_their_height_scale() {
        for b in Builtin::ALL {
            assert_eq!(b.name().parse::<Builtin>(), Ok(b));
            let m = b.material(64, 0.1);
            assert_eq!(m.name, b.name());
            assert_eq!((m.height.width, m.height.height), (64, 64));
            // The normal map is the one a height map given alone would get at that scale.
            assert_eq!(
                m.normal,
                m.height.normals_at(0.1, Border::Wrap),
                "{}",
                b.name()
            );
        }
        assert!("marble".parse::<Builtin>().unwrap_err().contains("noise"));
        // The bricks' depth follows the scale: deeper relief, steeper normals.
        let tilt = |s: f32| {
            let n = Builtin::Bricks.material(64, s).normal;
            n.texels.iter().map(|v| 1.0 - v.z).sum::<f32>()
        };
        assert!(tilt(0.1) > 1.5 * tilt(0.05));
        assert_eq!(
            Material::bricks(64).normal,
            Material::bricks_at(64, 0.05).normal
        );
    }
}
