//! Environments for image-based lighting: equirectangular radiance maps (Radiance `.hdr`,
//! float `.exr`), the built-in `studio`, and their diffuse irradiance as nine spherical-harmonic
//! coefficients (Ramamoorthi & Hanrahan 2001, "An Efficient Representation for Irradiance
//! Environment Maps").
//!
//! Directions are world space, +Y up. Texel `(u, v)` of the map (v = 0 at the top row) looks
//! along `φ = 2π (u − ½)`, `θ = π v`: `d = (sin θ sin φ, cos θ, −sin θ cos φ)`, so the middle of
//! the map is −Z (what a default camera looks toward) and +X is three quarters across.

use crate::error::{CoreError, Result};
use glam::Vec3;
use std::f32::consts::PI;
use std::path::Path;

/// The largest side an environment is kept at: larger maps are halved until they fit (the
/// specular prefilter reads the map through its mips, so detail beyond what a 128² cube face
/// shows at roughness 0 is not seen).
pub const MAX_ENV_WIDTH: u32 = 4096;

/// A linear-radiance environment, equirectangular (width = 2 × height).
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// Texels across (2 × `height`).
    pub width: u32,
    /// Texels down.
    pub height: u32,
    /// Linear RGB radiance, row by row from the top (+Y).
    pub texels: Vec<Vec3>,
}

/// The unit direction of equirectangular coordinates `(u, v)` in `[0, 1]²`.
pub fn direction(u: f32, v: f32) -> Vec3 {
    let (phi, theta) = (2.0 * PI * (u - 0.5), PI * v);
    Vec3::new(
        theta.sin() * phi.sin(),
        theta.cos(),
        -theta.sin() * phi.cos(),
    )
}

/// The equirectangular coordinates `(u, v)` of unit direction `d` (the inverse of
/// [`direction`]).
pub fn coordinates(d: Vec3) -> (f32, f32) {
    let phi = d.x.atan2(-d.z);
    (phi / (2.0 * PI) + 0.5, d.y.clamp(-1.0, 1.0).acos() / PI)
}

impl Environment {
    /// Reads an equirectangular map: a Radiance `.hdr` or a float `.exr` (any decodable image
    /// is accepted; 8-bit ones are taken as sRGB). Refused, naming the file: missing,
    /// undecodable, or not 2:1.
    pub fn load(path: &Path) -> Result<Environment> {
        let img = crate::image_io::load_image(path)?;
        let (w, h) = (img.width(), img.height());
        if w != 2 * h {
            return Err(CoreError::invalid(
                path.display().to_string(),
                format!(
                    "an environment must be equirectangular, twice as wide as high; this one is \
                     {w}×{h}"
                ),
            ));
        }
        // 8 bits a channel is display-referred (sRGB); 16-bit and float maps are linear.
        use image::ColorType as C;
        let srgb = matches!(img.color(), C::L8 | C::La8 | C::Rgb8 | C::Rgba8);
        let rgb = img.to_rgb32f();
        let texels = rgb
            .pixels()
            .map(|p| {
                let c = Vec3::from_array(p.0);
                if srgb {
                    Vec3::from_array(c.to_array().map(crate::material::srgb_to_linear))
                } else {
                    c.max(Vec3::ZERO)
                }
            })
            .collect::<Vec<_>>();
        if let Some(i) = texels.iter().position(|t| !t.is_finite()) {
            return Err(CoreError::invalid(
                path.display().to_string(),
                format!("texel {i} is not a finite radiance"),
            ));
        }
        let mut env = Environment {
            width: w,
            height: h,
            texels,
        };
        while env.width > MAX_ENV_WIDTH {
            env = env.halved();
        }
        Ok(env)
    }

    /// A uniform environment of radiance `c` (the white furnace at 1).
    pub fn uniform(c: Vec3, height: u32) -> Environment {
        let height = height.max(1);
        Environment {
            width: 2 * height,
            height,
            texels: vec![c; (2 * height * height) as usize],
        }
    }

    /// The built-in studio (`--env studio`): a dim grey room, brighter toward the zenith, a
    /// darker floor, and three soft boxes (a large key above the front right, a fill at the left,
    /// a rim behind), so that metals show highlights and dielectrics a soft gradient from every
    /// side. `height` texels down.
    pub fn studio(height: u32) -> Environment {
        let height = height.max(8);
        let width = 2 * height;
        // (centre direction, angular radius in radians, radiance).
        let boxes = [
            (Vec3::new(0.6, 0.7, 0.5).normalize(), 0.35, Vec3::splat(6.0)),
            (
                Vec3::new(-0.9, 0.25, 0.3).normalize(),
                0.3,
                Vec3::splat(2.0),
            ),
            (
                Vec3::new(0.1, 0.4, -1.0).normalize(),
                0.22,
                Vec3::new(3.0, 3.1, 3.4),
            ),
        ];
        let texels = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .map(|(x, y)| {
                let d = direction(
                    (x as f32 + 0.5) / width as f32,
                    (y as f32 + 0.5) / height as f32,
                );
                // Walls from 0.18 at the horizon to 0.35 overhead; the floor 0.08.
                let mut c = if d.y >= 0.0 {
                    Vec3::splat(0.18 + 0.17 * d.y)
                } else {
                    Vec3::splat(0.08 + 0.1 * (1.0 + d.y) * 0.5)
                };
                for (axis, radius, radiance) in boxes {
                    let angle = d.dot(axis).clamp(-1.0, 1.0).acos();
                    // A soft edge over the outer fifth of the box.
                    let t = ((radius - angle) / (0.2 * radius)).clamp(0.0, 1.0);
                    c += radiance * t;
                }
                c
            })
            .collect();
        Environment {
            width,
            height,
            texels,
        }
    }

    /// The map at half its size: each texel the mean of four, its two rows weighted by their
    /// solid angle (`sin θ`): a plain mean would give the small texels near the poles the
    /// weight of the equator's, and a coarse level read in their direction (the prefilter reads
    /// coarse levels for wide lobes) would misstate the light there.
    pub fn halved(&self) -> Environment {
        let (w, h) = ((self.width / 2).max(2), (self.height / 2).max(1));
        let at = |x: u32, y: u32| {
            self.texels[(y.min(self.height - 1) * self.width + x.min(self.width - 1)) as usize]
        };
        let row_weight =
            |y: u32| (PI * (y.min(self.height - 1) as f32 + 0.5) / self.height as f32).sin();
        let texels = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| {
                let (w0, w1) = (row_weight(2 * y), row_weight(2 * y + 1));
                ((at(2 * x, 2 * y) + at(2 * x + 1, 2 * y)) * w0
                    + (at(2 * x, 2 * y + 1) + at(2 * x + 1, 2 * y + 1)) * w1)
                    / (2.0 * (w0 + w1))
            })
            .collect();
        Environment {
            width: w,
            height: h,
            texels,
        }
    }

    /// The solid angle of a texel of row `y`: `(2π / width) (π / height) sin θ`.
    fn texel_solid_angle(&self, y: u32) -> f32 {
        let theta = PI * (y as f32 + 0.5) / self.height as f32;
        (2.0 * PI / self.width as f32) * (PI / self.height as f32) * theta.sin()
    }

    /// The mean radiance over the sphere (solid-angle weighted).
    pub fn mean(&self) -> Vec3 {
        let mut sum = Vec3::ZERO;
        for y in 0..self.height {
            let w = self.texel_solid_angle(y);
            for x in 0..self.width {
                sum += self.texels[(y * self.width + x) as usize] * w;
            }
        }
        sum / (4.0 * PI)
    }

    /// The nine spherical-harmonic coefficients of the radiance (bands 0–2), each projected
    /// with the texels' solid angles: [`Sh9::irradiance`] turns them into irradiance.
    pub fn sh9(&self) -> Sh9 {
        let mut c = [Vec3::ZERO; 9];
        for y in 0..self.height {
            let w = self.texel_solid_angle(y);
            for x in 0..self.width {
                let d = direction(
                    (x as f32 + 0.5) / self.width as f32,
                    (y as f32 + 0.5) / self.height as f32,
                );
                let l = self.texels[(y * self.width + x) as usize] * w;
                for (k, b) in sh_basis(d).into_iter().enumerate() {
                    c[k] += l * b;
                }
            }
        }
        Sh9(c)
    }
}

/// The real spherical harmonics of bands 0–2 at unit direction `d` (Ramamoorthi & Hanrahan
/// 2001, eq. 3), in the order (0,0), (1,−1), (1,0), (1,1), (2,−2), (2,−1), (2,0), (2,1), (2,2).
pub fn sh_basis(d: Vec3) -> [f32; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282_095,
        0.488_603 * y,
        0.488_603 * z,
        0.488_603 * x,
        1.092_548 * x * y,
        1.092_548 * y * z,
        0.315_392 * (3.0 * z * z - 1.0),
        1.092_548 * x * z,
        0.546_274 * (x * x - y * y),
    ]
}

/// Radiance projected on bands 0–2 of the spherical harmonics ([`Environment::sh9`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sh9(pub [Vec3; 9]);

impl Sh9 {
    /// The convolution's band factors Â_l = π, 2π/3, π/4 (Ramamoorthi & Hanrahan 2001, eq. 8)
    /// folded into the coefficients: then `Σ c_k Y_k(n)` is the irradiance at normal `n`.
    pub fn irradiance_coefficients(&self) -> [Vec3; 9] {
        let a = [
            PI,
            2.0 * PI / 3.0,
            2.0 * PI / 3.0,
            2.0 * PI / 3.0,
            PI / 4.0,
            PI / 4.0,
            PI / 4.0,
            PI / 4.0,
            PI / 4.0,
        ];
        std::array::from_fn(|k| self.0[k] * a[k])
    }

    /// The irradiance at unit normal `n` (physical: a white Lambertian surface reflects
    /// `irradiance / π`).
    pub fn irradiance(&self, n: Vec3) -> Vec3 {
        let c = self.irradiance_coefficients();
        sh_basis(n)
            .into_iter()
            .zip(c)
            .map(|(b, c)| c * b)
            .sum::<Vec3>()
            .max(Vec3::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_and_coordinates_are_inverse() {
        for (u, v) in [(0.1, 0.2), (0.5, 0.5), (0.75, 0.9), (0.3, 0.6)] {
            let (a, b) = coordinates(direction(u, v));
            assert!(
                (a - u).abs() < 1e-5 && (b - v).abs() < 1e-5,
                "{u},{v} → {a},{b}"
            );
        }
        assert!((direction(0.5, 0.5) - Vec3::NEG_Z).length() < 1e-6);
        assert!((direction(0.75, 0.5) - Vec3::X).length() < 1e-6);
        assert!((direction(0.5, 0.0) - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn a_uniform_sky_has_irradiance_pi_everywhere() {
        let sh = Environment::uniform(Vec3::ONE, 32).sh9();
        for n in [
            Vec3::X,
            Vec3::Y,
            Vec3::NEG_Z,
            Vec3::new(1.0, -1.0, 0.5).normalize(),
        ] {
            let e = sh.irradiance(n);
            assert!((e - Vec3::splat(PI)).abs().max_element() < 5e-3, "{n}: {e}");
        }
    }

    #[test]
    fn sky_above_ground_black_gives_the_cosine_lobes_irradiance() {
        // Radiance 1 over the upper hemisphere: E(up) = π, E(down) = 0, E(horizontal) = π/2,
        // which bands 0–2 reproduce to within their known error (under 0.1 of π here).
        let mut env = Environment::uniform(Vec3::ZERO, 64);
        for y in 0..env.height / 2 {
            for x in 0..env.width {
                env.texels[(y * env.width + x) as usize] = Vec3::ONE;
            }
        }
        let sh = env.sh9();
        let e = |n: Vec3| sh.irradiance(n).x;
        assert!((e(Vec3::Y) - PI).abs() < 0.1 * PI, "{}", e(Vec3::Y));
        assert!(e(Vec3::NEG_Y).abs() < 0.1 * PI, "{}", e(Vec3::NEG_Y));
        assert!((e(Vec3::X) - PI / 2.0).abs() < 0.02, "{}", e(Vec3::X));
        assert!((env.mean().x - 0.5).abs() < 1e-2);
    }

    #[test]
    fn the_studio_is_brighter_above_than_below_and_halving_keeps_its_mean() {
        let s = Environment::studio(64);
        let sh = s.sh9();
        assert!(sh.irradiance(Vec3::Y).x > 2.0 * sh.irradiance(Vec3::NEG_Y).x);
        let (a, b) = (s.mean(), s.halved().mean());
        assert!(
            (a - b).abs().max_element() < 0.02 * a.max_element(),
            "{a} {b}"
        );
    }

    #[test]
    fn a_map_that_is_not_two_to_one_is_refused_naming_it() {
        let dir = std::env::temp_dir().join(format!("relief-env-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("square.exr");
        crate::image_io::save_exr_rgba32f(&p, 8, 8, &[1.0; 8 * 8 * 4]).unwrap();
        let e = Environment::load(&p).unwrap_err().to_string();
        assert!(e.contains("square.exr") && e.contains("8×8"), "{e}");
        let p = dir.join("wide.exr");
        crate::image_io::save_exr_rgba32f(&p, 16, 8, &[0.5; 16 * 8 * 4]).unwrap();
        let env = Environment::load(&p).unwrap();
        assert_eq!((env.width, env.height), (16, 8));
        assert!((env.texels[0] - Vec3::splat(0.5)).length() < 1e-6);
        // 8-bit images are sRGB-encoded; 16-bit ones (grey with alpha included) linear.
        let p8 = dir.join("srgb.png");
        image::GrayImage::from_pixel(16, 8, image::Luma([188]))
            .save(&p8)
            .unwrap();
        let lin = Environment::load(&p8).unwrap().texels[0].x;
        assert!(
            (lin - crate::material::srgb_to_linear(188.0 / 255.0)).abs() < 1e-4,
            "{lin}"
        );
        let p16 = dir.join("linear16.png");
        image::ImageBuffer::<image::LumaA<u16>, _>::from_pixel(16, 8, image::LumaA([32768, 65535]))
            .save(&p16)
            .unwrap();
        let lin = Environment::load(&p16).unwrap().texels[0].x;
        assert!((lin - 32768.0 / 65535.0).abs() < 1e-4, "{lin}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
