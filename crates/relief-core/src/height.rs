//! Height fields and the height → normal conversion.

use crate::error::{CoreError, Result};
use crate::normal_map::NormalMap;
use glam::Vec3;
use image::DynamicImage;
use std::path::Path;

/// How samples outside the map are found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Border {
    /// The map tiles (the right neighbour of the last column is the first column).
    #[default]
    Wrap,
    /// Edge texels repeat.
    Clamp,
}

/// A linear height field in `[0, 1]` (1 = outermost surface), row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightMap {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Heights row by row, top row first, each in `0..=1`.
    pub data: Vec<f32>,
}

impl HeightMap {
    /// One channel of an image (0 red … 3 alpha) as a linear map clamped to 0..=1, with no
    /// transfer curve: GGX's roughness (green) and metalness (blue) as glTF packs them.
    pub fn from_channel(img: &image::DynamicImage, channel: usize) -> HeightMap {
        let img = img.to_rgba32f();
        let (width, height) = img.dimensions();
        HeightMap {
            width,
            height,
            data: img.pixels().map(|p| p.0[channel].clamp(0.0, 1.0)).collect(),
        }
    }

    /// A map of `f(x, y)` at every texel.
    pub fn new(width: u32, height: u32, f: impl Fn(u32, u32) -> f32) -> HeightMap {
        let mut data = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                data.push(f(x, y));
            }
        }
        HeightMap {
            width,
            height,
            data,
        }
    }

    /// A map of height `h` everywhere.
    pub fn constant(width: u32, height: u32, h: f32) -> HeightMap {
        HeightMap::new(width, height, |_, _| h)
    }

    /// `h -> 1 - h`: a depth map (white = deepest, as LearnOpenGL's `bricks2_disp.jpg` and
    /// some engines' "parallax" maps) turned into the height map relief expects (1 = top).
    pub fn invert(&mut self) {
        self.data.iter_mut().for_each(|h| *h = 1.0 - *h);
    }

    /// A 32-bit float image (EXR). Heights in [0, 1] are used as they are; any other range
    /// (displacement in scene units, say) is mapped linearly from its min..max onto 0..1.
    fn from_float_image(img: &DynamicImage, what: &Path) -> Result<HeightMap> {
        let rgb = img.to_rgb32f();
        if rgb
            .pixels()
            .any(|p| (p[0] - p[1]).abs() > 1e-4 || (p[0] - p[2]).abs() > 1e-4)
        {
            return Err(CoreError::invalid(
                what.display().to_string(),
                "height map is a colour image (its R, G and B differ); expected grayscale",
            ));
        }
        let mut data: Vec<f32> = rgb.pixels().map(|p| p[0]).collect();
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::invalid(
                what.display().to_string(),
                format!(
                    "height map has a non-finite value ({}) at texel ({}, {})",
                    data[i],
                    i as u32 % rgb.width(),
                    i as u32 / rgb.width()
                ),
            ));
        }
        let (lo, hi) = data
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if lo < 0.0 || hi > 1.0 {
            let span = (hi - lo).max(1e-12);
            for v in &mut data {
                *v = (*v - lo) / span;
            }
        }
        Ok(HeightMap {
            width: img.width(),
            height: img.height(),
            data,
        })
    }

    /// The texel at integer coordinates, with the border rule applied.
    pub fn at(&self, x: i64, y: i64, border: Border) -> f32 {
        let (w, h) = (self.width as i64, self.height as i64);
        let (x, y) = match border {
            Border::Wrap => (x.rem_euclid(w), y.rem_euclid(h)),
            Border::Clamp => (x.clamp(0, w - 1), y.clamp(0, h - 1)),
        };
        self.data[(y * w + x) as usize]
    }

    /// Reads a grayscale image (8 or 16 bit). RGB images whose channels agree are accepted as
    /// gray; a coloured image is refused, since it is usually a normal or albedo map given by
    /// mistake.
    pub fn from_image(img: &DynamicImage, what: &Path) -> Result<HeightMap> {
        let (width, height) = (img.width(), img.height());
        let channels = img.color().channel_count();
        if matches!(
            img.color(),
            image::ColorType::Rgb32F | image::ColorType::Rgba32F
        ) {
            return Self::from_float_image(img, what);
        }
        let data: Vec<f32> = if channels <= 2 {
            img.to_luma16()
                .pixels()
                .map(|p| p[0] as f32 / 65535.0)
                .collect()
        } else {
            let rgb = img.to_rgb16();
            let coloured = rgb
                .pixels()
                .any(|p| p[0].abs_diff(p[1]) > 514 || p[0].abs_diff(p[2]) > 514);
            if coloured {
                return Err(CoreError::invalid(
                    what.display().to_string(),
                    "height map is a colour image (its R, G and B differ); expected grayscale — \
                     is this a normal map? pass it with --normal",
                ));
            }
            rgb.pixels().map(|p| p[0] as f32 / 65535.0).collect()
        };
        Ok(HeightMap {
            width,
            height,
            data,
        })
    }

    /// The alpha channel of an RGBA image as heights (1 = top), where normal maps carry their
    /// height map packed with them, as Tatarchuk's POM samples and many engines do. `None`
    /// when the image has no alpha channel or its alpha is constant (an opaque normal map). A
    /// two-channel image is an RG normal map, whose second channel is green, not alpha.
    pub fn from_alpha(img: &DynamicImage) -> Option<HeightMap> {
        if img.color().channel_count() != 4 {
            return None;
        }
        let data: Vec<f32> = img
            .to_rgba16()
            .pixels()
            .map(|p| p[3] as f32 / 65535.0)
            .collect();
        let first = *data.first()?;
        if data.iter().all(|&a| a == first) {
            return None;
        }
        Some(HeightMap {
            width: img.width(),
            height: img.height(),
            data,
        })
    }

    /// Reads a height map from a file ([`HeightMap::from_image`]), inverted when it is a depth
    /// map (`invert`: white = deepest).
    pub fn load(path: &Path, invert: bool) -> Result<HeightMap> {
        let mut h = HeightMap::from_image(&crate::image_io::load_height_image(path)?, path)?;
        if invert {
            h.invert();
        }
        Ok(h)
    }

    /// The normals of this relief at a depth of `height_scale` texture-coordinate units (as
    /// `--height-scale`): [`HeightMap::to_normal_map`] at the strength that makes lighting and
    /// parallax agree.
    pub fn normals_at(&self, height_scale: f32, border: Border) -> NormalMap {
        self.to_normal_map(height_scale * self.width as f32, border)
    }

    /// Tangent-space normals of the height field by the Sobel operator.
    ///
    /// The Sobel kernels, divided by 8, estimate `∂h/∂x` and `∂h/∂y` in height units per texel
    /// (exact for linear ramps). With `strength` = how many height units one texel spans
    /// horizontally, the surface `z = strength·h(x, y)` has normal
    /// `normalize(-strength·∂h/∂x, -strength·∂h/∂y_up, 1)`, where `y_up = -y` because image rows
    /// run downward while the tangent-space bitangent points up (OpenGL convention).
    ///
    /// `strength` is per texel along x (`height_scale × width` for a depth of `height_scale` in
    /// texture-coordinate units). The map spans the same texture-coordinate range both ways, so
    /// on a map that is not square a texel spans `width / height` times more of it along y, and
    /// y uses `strength × height / width`: the normals are those of the surface in texture
    /// space, the space in which parallax displaces, whatever the map's shape.
    pub fn to_normal_map(&self, strength: f32, border: Border) -> NormalMap {
        let strength_y = strength * self.height as f32 / self.width as f32;
        let mut texels = Vec::with_capacity(self.data.len());
        for y in 0..self.height as i64 {
            for x in 0..self.width as i64 {
                let h = |dx: i64, dy: i64| self.at(x + dx, y + dy, border);
                let gx =
                    (h(1, -1) + 2.0 * h(1, 0) + h(1, 1) - h(-1, -1) - 2.0 * h(-1, 0) - h(-1, 1))
                        / 8.0;
                let gy_down =
                    (h(-1, 1) + 2.0 * h(0, 1) + h(1, 1) - h(-1, -1) - 2.0 * h(0, -1) - h(1, -1))
                        / 8.0;
                let n = Vec3::new(-strength * gx, strength_y * gy_down, 1.0);
                texels.push(n.try_normalize().unwrap_or(Vec3::Z));
            }
        }
        NormalMap {
            width: self.width,
            height: self.height,
            texels,
        }
    }

    /// 16-bit grayscale bytes (native endianness) for upload or saving.
    pub fn to_luma16(&self) -> Vec<u16> {
        self.data
            .iter()
            .map(|h| (h.clamp(0.0, 1.0) * 65535.0).round() as u16)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn float_heights_map_their_range_and_a_non_finite_one_is_named_with_its_texel() {
        let img = |bad: Option<f32>| {
            let mut f = image::Rgb32FImage::from_fn(6, 4, |x, _| {
                let v = x as f32 * 2.0 - 3.0;
                image::Rgb([v, v, v])
            });
            if let Some(b) = bad {
                f.put_pixel(3, 1, image::Rgb([b, b, b]));
            }
            DynamicImage::ImageRgb32F(f)
        };
        // -3..7 in scene units, mapped onto 0..1.
        let h = HeightMap::from_image(&img(None), Path::new("d.exr")).unwrap();
        assert_eq!((h.data[0], h.data[5]), (0.0, 1.0));
        assert!((h.data[1] - 0.2).abs() < 1e-6);
        for bad in [f32::NAN, f32::INFINITY] {
            let e = HeightMap::from_image(&img(Some(bad)), Path::new("d.exr"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("d.exr") && e.contains("(3, 1)"), "{e}");
        }
    }

    #[test]
    fn sobel_of_a_plane_is_straight_up() {
        let m = HeightMap::constant(8, 8, 0.37).to_normal_map(10.0, Border::Wrap);
        assert!(m.texels.iter().all(|n| (*n - Vec3::Z).length() < 1e-6));
    }

    proptest! {
        #[test]
        fn sobel_of_a_ramp_is_the_analytic_normal(a in -0.05f32..0.05, b in -0.05f32..0.05, s in 0.1f32..20.0) {
            // h = a x + b y (y downward): the surface z = s h has normal (-s a, +s b, 1) normalised
            // in tangent space with y up.
            let m = HeightMap::new(16, 16, |x, y| 0.5 + a * x as f32 + b * y as f32)
                .to_normal_map(s, Border::Clamp);
            let expect = Vec3::new(-s * a, s * b, 1.0).normalize();
            for y in 1..15 {
                for x in 1..15 {
                    let n = m.texels[y * 16 + x];
                    prop_assert!((n - expect).length() < 1e-4, "{} vs {}", n, expect);
                }
            }
        }
    }

    #[test]
    fn a_ramp_has_the_same_normals_on_maps_of_any_shape() {
        // h = v (0 at the top row, 1 at the bottom) over the whole map, at a depth of 0.1 UV
        // units: slope 0.1 along v whatever the map's size, so the normal is
        // normalize(0, 0.1, 1) (y up: the surface rises toward the image's bottom).
        let scale = 0.1;
        let expect = Vec3::new(0.0, scale, 1.0).normalize();
        for (w, h) in [(16u32, 16u32), (32, 8), (8, 32)] {
            let m = HeightMap::new(w, h, |_, y| y as f32 / h as f32)
                .to_normal_map(scale * w as f32, Border::Clamp);
            let n = m.texels[(h / 2 * w + w / 2) as usize];
            assert!((n - expect).length() < 1e-5, "{w}×{h}: {n} vs {expect}");
        }
    }

    #[test]
    fn wrap_and_clamp_borders_differ_on_a_ramp() {
        let h = HeightMap::new(8, 1, |x, _| x as f32 / 8.0);
        let wrap = h.to_normal_map(1.0, Border::Wrap);
        let clamp = h.to_normal_map(1.0, Border::Clamp);
        // At the last column, wrapping sees the drop back to 0; clamping sees a half slope.
        assert!(wrap.texels[7].x > 0.0);
        assert!(clamp.texels[7].x < 0.0);
    }

    #[test]
    fn float_exr_heights_load_exactly_or_rescaled() {
        let dir = std::env::temp_dir().join(format!("relief-exr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let save = |name: &str, f: &dyn Fn(u32) -> f32| {
            let img = image::Rgb32FImage::from_fn(8, 4, |x, y| {
                let v = f(y * 8 + x);
                image::Rgb([v, v, v])
            });
            let p = dir.join(name);
            DynamicImage::ImageRgb32F(img).save(&p).unwrap();
            p
        };
        let p = save("unit.exr", &|i| i as f32 / 31.0);
        let h = HeightMap::from_image(&crate::image_io::load_image(&p).unwrap(), &p).unwrap();
        assert!((h.data[5] - 5.0 / 31.0).abs() < 1e-6, "{}", h.data[5]);
        // Scene-unit displacement (-2..6) is mapped onto 0..1.
        let p = save("disp.exr", &|i| -2.0 + 8.0 * i as f32 / 31.0);
        let h = HeightMap::from_image(&crate::image_io::load_image(&p).unwrap(), &p).unwrap();
        assert!(h.data[0].abs() < 1e-6 && (h.data[31] - 1.0).abs() < 1e-6);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn tiff_heights_load_in_every_sample_kind() {
        use tiff::encoder::{colortype, TiffEncoder};
        let dir = std::env::temp_dir().join(format!("relief-tiff-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = |i: u32| i as f32 / 31.0;
        let file = |name: &str| std::fs::File::create(dir.join(name)).unwrap();
        // One float channel (ZBrush's and the terrain tools' kind, which `image` does not read):
        // in 0..1 as it is, and a displacement range mapped onto 0..1, as EXR's.
        let unit: Vec<f32> = (0..32).map(f).collect();
        TiffEncoder::new(file("unit.tif"))
            .unwrap()
            .write_image::<colortype::Gray32Float>(8, 4, &unit)
            .unwrap();
        let h = HeightMap::load(&dir.join("unit.tif"), false).unwrap();
        assert_eq!((h.width, h.height), (8, 4));
        assert!(
            h.data.iter().zip(&unit).all(|(a, b)| (a - b).abs() < 1e-6),
            "{:?}",
            h.data
        );
        let disp: Vec<f64> = (0..32).map(|i| -2.0 + 8.0 * i as f64 / 31.0).collect();
        TiffEncoder::new(file("disp.tif"))
            .unwrap()
            .write_image::<colortype::Gray64Float>(8, 4, &disp)
            .unwrap();
        let h = HeightMap::load(&dir.join("disp.tif"), false).unwrap();
        assert!(
            h.data.iter().zip(&unit).all(|(a, b)| (a - b).abs() < 1e-6),
            "{:?}",
            h.data
        );
        // 32-bit integers over their range; 16-bit through `image`, as PNG's.
        let ints: Vec<u32> = (0..32)
            .map(|i| (f(i) as f64 * u32::MAX as f64) as u32)
            .collect();
        TiffEncoder::new(file("u32.tif"))
            .unwrap()
            .write_image::<colortype::Gray32>(8, 4, &ints)
            .unwrap();
        let h = HeightMap::load(&dir.join("u32.tif"), false).unwrap();
        assert!(h.data.iter().zip(&unit).all(|(a, b)| (a - b).abs() < 1e-6));
        let words: Vec<u16> = (0..32).map(|i| (f(i) * 65535.0).round() as u16).collect();
        TiffEncoder::new(file("u16.tif"))
            .unwrap()
            .write_image::<colortype::Gray16>(8, 4, &words)
            .unwrap();
        let h = HeightMap::load(&dir.join("u16.tif"), true).unwrap();
        assert!(h
            .data
            .iter()
            .zip(&unit)
            .all(|(a, b)| (a - (1.0 - b)).abs() < 1e-4));
        // Not a TIFF after its magic: named, with both readers' reasons.
        std::fs::write(dir.join("bad.tif"), b"II*\0garbage").unwrap();
        let e = HeightMap::load(&dir.join("bad.tif"), false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.tif") && e.contains("one-channel TIFF"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn coloured_height_maps_are_refused() {
        let img = DynamicImage::ImageRgb8(image::RgbImage::from_pixel(
            2,
            2,
            image::Rgb([128, 128, 255]),
        ));
        let e = HeightMap::from_image(&img, Path::new("h.png"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("h.png") && e.contains("colour"), "{e}");
        let gray =
            DynamicImage::ImageRgb8(image::RgbImage::from_pixel(2, 2, image::Rgb([51, 51, 51])));
        let h = HeightMap::from_image(&gray, Path::new("h.png")).unwrap();
        assert!((h.data[0] - 0.2).abs() < 1e-3);
    }
}
