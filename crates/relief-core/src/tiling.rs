//! Whether a map tiles: does the step across its wrap-around edge look like the map's own steps
//! between neighbouring columns (rows)?
//!
//! Tiling (`--uv-scale`) and parallax rays that wrap (every tracer wraps at the map's edges)
//! put a map's right edge beside its left one and its bottom beside its top. A map made to tile
//! steps across that seam as it steps anywhere inside; a photograph or a bake that was not
//! made to tile jumps there, and the jump shows as a line. The test compares the mean step
//! across the seam with the largest mean step between two neighbouring interior columns (or
//! rows): a brick map whose seam falls on a mortar edge steps there as much as at its other
//! mortar edges and passes, while an unrelated pair of edges steps far more than any pair of
//! neighbours in a smooth map. (Texel-frequency noise cannot be told from its own seam: there,
//! neighbours are as unrelated as the edges, and a seam does not show either.)

use crate::{HeightMap, NormalMap};

/// A seam shows when its step is more than this many times the largest interior one.
pub const SEAM_FACTOR: f64 = 2.0;

/// The step across one wrap-around edge and the largest between neighbouring columns (rows)
/// inside, both as means over the edge's length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seam {
    /// The mean step across the wrap-around edge.
    pub jump: f64,
    /// The largest mean step between neighbouring columns (rows) inside.
    pub largest_inside: f64,
}

impl Seam {
    /// The seam's step over the largest inside (1 where both are 0).
    pub fn ratio(&self) -> f64 {
        if self.largest_inside > 0.0 {
            self.jump / self.largest_inside
        } else if self.jump > 0.0 {
            f64::INFINITY
        } else {
            1.0
        }
    }

    /// Whether it would show: over [`SEAM_FACTOR`] times the largest inside step, and more than
    /// `floor` (a step too small to see).
    pub fn shows(&self, floor: f64) -> bool {
        self.jump > floor && self.ratio() > SEAM_FACTOR
    }
}

/// A map's two seams: `x` where its right edge meets its left, `y` where its bottom meets its
/// top.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seams {
    /// The left-right edge.
    pub x: Seam,
    /// The top-bottom edge.
    pub y: Seam,
}

impl Seams {
    /// How the seams that show step (`None`: it tiles), `floor` as in [`Seam::shows`].
    pub fn describe(&self, floor: f64) -> Option<String> {
        let mut parts = Vec::new();
        for (seam, edges, between) in [
            (self.x, "left and right edges", "columns"),
            (self.y, "top and bottom edges", "rows"),
        ] {
            if seam.shows(floor) {
                parts.push(format!(
                    "between its {edges} it steps {:.1}× its largest step between neighbouring {between}",
                    seam.ratio()
                ));
            }
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}

/// The seams of a `width × height` map whose step between texels `a` and `b` is `step(a, b)`.
pub fn seams(width: u32, height: u32, step: impl Fn((u32, u32), (u32, u32)) -> f64) -> Seams {
    // Mean step between column x and column x + 1 (mod width), over the column.
    let column = |x: u32| {
        let next = (x + 1) % width;
        (0..height).map(|y| step((x, y), (next, y))).sum::<f64>() / height as f64
    };
    let row = |y: u32| {
        let next = (y + 1) % height;
        (0..width).map(|x| step((x, y), (x, next))).sum::<f64>() / width as f64
    };
    let seam = |n: u32, mean: &dyn Fn(u32) -> f64| {
        if n < 2 {
            // A map one texel wide is its own neighbour: nothing to tell.
            return Seam {
                jump: 0.0,
                largest_inside: 0.0,
            };
        }
        Seam {
            jump: mean(n - 1),
            largest_inside: (0..n - 1).map(mean).fold(0.0, f64::max),
        }
    };
    Seams {
        x: seam(width, &column),
        y: seam(height, &row),
    }
}

/// The smallest height step that shows: a level of an 8-bit map.
pub const HEIGHT_FLOOR: f64 = 1.0 / 255.0;
/// The smallest normal step that shows (the length of the difference of unit vectors: half a
/// degree's tilt is 0.009).
pub const NORMAL_FLOOR: f64 = 0.01;
/// The smallest colour step that shows, per channel of 0..1 sRGB.
pub const COLOR_FLOOR: f64 = 2.0 / 255.0;

/// A height map's seams.
pub fn height_seams(map: &HeightMap) -> Seams {
    let at = |(x, y): (u32, u32)| map.data[(y * map.width + x) as usize] as f64;
    seams(map.width, map.height, |a, b| (at(a) - at(b)).abs())
}

/// A normal map's seams.
pub fn normal_seams(map: &NormalMap) -> Seams {
    let at = |(x, y): (u32, u32)| map.texels[(y * map.width + x) as usize];
    seams(map.width, map.height, |a, b| {
        (at(a) - at(b)).length() as f64
    })
}

/// Of an sRGB colour map: the mean absolute step over its three channels, in 0..1.
pub fn color_seams(img: &image::RgbaImage) -> Seams {
    let at = |(x, y): (u32, u32)| img.get_pixel(x, y).0;
    seams(img.width(), img.height(), |a, b| {
        let (p, q) = (at(a), at(b));
        (0..3).map(|i| p[i].abs_diff(q[i]) as f64).sum::<f64>() / (3.0 * 255.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::Builtin;

    #[test]
    fn the_built_in_materials_tile() {
        for b in Builtin::ALL {
            let m = b.material(128, 0.05);
            for (what, s, floor) in [
                ("height", height_seams(&m.height), HEIGHT_FLOOR),
                ("normals", normal_seams(&m.normal), NORMAL_FLOOR),
                ("albedo", color_seams(&m.albedo), COLOR_FLOOR),
            ] {
                assert_eq!(s.describe(floor), None, "{} {what}: {s:?}", b.name());
            }
        }
    }

    #[test]
    fn a_map_not_made_to_tile_shows_its_seams_and_on_which_axis() {
        // A smooth field that is not periodic across x (3.3 waves) but is across y.
        let tau = std::f32::consts::TAU;
        let map = HeightMap::new(64, 48, |x, y| {
            let (u, v) = (x as f32 / 64.0, y as f32 / 48.0);
            0.5 + 0.3 * (tau * 3.3 * u).sin() * (tau * 2.0 * v).cos().abs().max(0.3)
        });
        let s = height_seams(&map);
        assert!(s.x.shows(HEIGHT_FLOOR) && !s.y.shows(HEIGHT_FLOOR), "{s:?}");
        let text = s.describe(HEIGHT_FLOOR).unwrap();
        assert!(
            text.contains("left and right") && !text.contains("top and bottom"),
            "{text}"
        );
        // A ramp jumps by its whole range at the seam.
        let ramp = HeightMap::new(32, 32, |x, _| x as f32 / 31.0);
        assert!(height_seams(&ramp).x.ratio() > 20.0);
        // A constant map, and one a texel wide, tile.
        assert_eq!(
            height_seams(&HeightMap::constant(8, 8, 0.4)).describe(HEIGHT_FLOOR),
            None
        );
        assert_eq!(height_seams(&HeightMap::constant(1, 8, 0.4)).x.ratio(), 1.0);
        // Normals jump where the slopes do: a slow wave (1.3 across the map) whose slope at
        // the right edge is not the left edge's.
        let normals = NormalMap {
            width: 128,
            height: 128,
            texels: (0..128 * 128)
                .map(|i| {
                    let tilt = 0.12 * (tau * 1.3 * (i % 128) as f32 / 128.0).cos();
                    glam::Vec3::new(-tilt, 0.0, 1.0).normalize()
                })
                .collect(),
        };
        let ns = normal_seams(&normals);
        assert!(
            ns.x.shows(NORMAL_FLOOR) && !ns.y.shows(NORMAL_FLOOR),
            "{ns:?}"
        );
    }
}
