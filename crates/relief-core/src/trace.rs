//! The CPU reference height-field tracer: the ground truth for the parallax techniques.
//!
//! The surface is the *bilinearly interpolated* height field as a GPU samples it at level 0:
//! texel centres at `(i + 0.5) / w`, the map tiling (wrap). A view ray enters the polygon at
//! `uv0` (depth 0) and descends to depth 1 (the deepest possible point), moving `shift` in UV per
//! unit of depth. The exact first hit is found by visiting every cell between four texel centres
//! the ray crosses (a 2D DDA, Amanatides & Woo 1987) and solving the ray against that cell's
//! bilinear patch: along a line the patch is a quadratic in the ray parameter, so the first root
//! is found in closed form. Everything is f64.

use crate::height::{Border, HeightMap};
use glam::{DMat4, DVec2, DVec3, DVec4};

/// Where a ray meets the height field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Texture coordinate of the hit (not wrapped into [0, 1]).
    pub uv: DVec2,
    /// Depth below the polygon in `[0, 1]` (`1 - h` at the hit).
    pub depth: f64,
    /// Where the ray entered the polygon (depth 0).
    pub entry: DVec2,
    /// Cells the ray crossed from the polygon to the hit, the hit's included: what a walk
    /// that solves every cell pays, and about what any exact tracer pays where no coarse bound
    /// excludes the ray (`relief bench` reports its mean).
    pub cells: u32,
}

/// The bilinear height at a point in texel space (texel centres on integers).
pub fn bilinear(map: &HeightMap, p: DVec2) -> f64 {
    let (i, j) = (p.x.floor(), p.y.floor());
    let (fx, fy) = (p.x - i, p.y - j);
    let at = |x: f64, y: f64| map.at(x as i64, y as i64, Border::Wrap) as f64;
    let h00 = at(i, j);
    let h10 = at(i + 1.0, j);
    let h01 = at(i, j + 1.0);
    let h11 = at(i + 1.0, j + 1.0);
    h00 + (h10 - h00) * fx + (h01 - h00) * fy + (h00 - h10 - h01 + h11) * fx * fy
}

/// The smallest root in `[0, tmax]` of `a τ² + b τ + c` given `c < 0`, if any.
pub fn first_root(a: f64, b: f64, c: f64, tmax: f64) -> Option<f64> {
    let ok = |r: f64| (0.0..=tmax).contains(&r).then_some(r);
    if a.abs() < 1e-14 * (b.abs() + c.abs()).max(1e-300) {
        return if b > 0.0 { ok(-c / b) } else { None };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    // The numerically stable pair of roots (Numerical Recipes §5.6).
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let (r1, r2) = (q / a, if q != 0.0 { c / q } else { f64::INFINITY });
    let (lo, hi) = if r1 < r2 { (r1, r2) } else { (r2, r1) };
    ok(lo).or_else(|| ok(hi))
}

/// Walks the cells a ray crosses from depth `t_start` down to `t_end`, in order (a 2D DDA). For each,
/// `visit(t, tmax, [a, b, c])` gets the depth where the ray enters it, the extent of depth it
/// spends inside and the quadratic `f(τ) = a τ² + b τ + c`, the ray's depth minus the surface's
/// at depth `t + τ` (`f > 0`: below the surface); it returns `true` to stop there. Returns the
/// cells visited.
fn walk(
    map: &HeightMap,
    uv0: DVec2,
    shift: DVec2,
    t_start: f64,
    t_end: f64,
    mut visit: impl FnMut(f64, f64, [f64; 3]) -> bool,
) -> u32 {
    let size = DVec2::new(map.width as f64, map.height as f64);
    let p0 = uv0 * size - 0.5;
    let d = shift * size;
    let at = |x: i64, y: i64| map.at(x, y, Border::Wrap) as f64;
    let mut t = t_start;
    let mut cells = 0u32;
    // Direction-aware cell lookup: a point on a cell boundary belongs to the cell ahead.
    let nudge = DVec2::new(d.x.signum(), d.y.signum()) * 1e-9;
    loop {
        cells += 1;
        let p = p0 + d * t;
        let c = (p + nudge).floor();
        let exit_axis = |lo: f64, di: f64, p0i: f64| {
            if di > 0.0 {
                (lo + 1.0 - p0i) / di
            } else if di < 0.0 {
                (lo - p0i) / di
            } else {
                f64::INFINITY
            }
        };
        let t_exit = exit_axis(c.x, d.x, p0.x)
            .min(exit_axis(c.y, d.y, p0.y))
            .min(t_end)
            .max(t);
        let (ix, iy) = (c.x as i64, c.y as i64);
        let h00 = at(ix, iy);
        let e1 = at(ix + 1, iy) - h00;
        let e2 = at(ix, iy + 1) - h00;
        let e3 = h00 - at(ix + 1, iy) - at(ix, iy + 1) + at(ix + 1, iy + 1);
        let q = p - c;
        // f(τ) = ray depth - surface depth = (t + τ) - (1 - h(q + d τ)).
        let a = e3 * d.x * d.y;
        let b = 1.0 + e1 * d.x + e2 * d.y + e3 * (q.x * d.y + q.y * d.x);
        let c0 = t - 1.0 + h00 + e1 * q.x + e2 * q.y + e3 * q.x * q.y;
        if visit(t, t_exit - t, [a, b, c0]) || t_exit >= t_end {
            return cells;
        }
        t = t_exit;
    }
}

/// Traces one ray. `shift` is the UV displacement per unit depth (`scale · (-V.x, V.y) / V.z` for
/// a tangent-space eye vector `V`). Always hits by depth 1, since every height is `>= 0`.
pub fn trace(map: &HeightMap, uv0: DVec2, shift: DVec2) -> Hit {
    let mut depth = 1.0;
    let cells = walk(map, uv0, shift, 0.0, 1.0, |t, tmax, [a, b, c]| {
        let hit = if c >= 0.0 {
            Some(0.0)
        } else {
            first_root(a, b, c, tmax)
        };
        if let Some(tau) = hit {
            depth = t + tau;
        }
        hit.is_some()
    });
    Hit {
        uv: uv0 + shift * depth,
        depth,
        entry: uv0,
        cells,
    }
}

/// How near the point (in texels along the light ray) a shadow ray's first hit must be for the
/// point to count as lit (the shader's `SHADOW_TOLERANCE`): a hit a hair below a surface that
/// the light grazes would otherwise shadow itself.
pub const SHADOW_TOLERANCE: f64 = 0.1;

/// Whether a light reaches the surface point at `uv`, `depth` through the height field (the
/// reference of `--shadows exact`). `climb` is the UV displacement per unit of depth risen
/// toward the light (`scale · (L.x, -L.y) / L.z` for a tangent-space light direction `L`). The
/// light's ray enters the field's box at depth 0 where the point's ray toward the light leaves
/// it, and is traced down to the point: the point is lit when that ray's first hit is the point
/// itself, within [`SHADOW_TOLERANCE`] texels.
pub fn lit(map: &HeightMap, uv: DVec2, depth: f64, climb: DVec2, height_scale: f64) -> bool {
    let top = uv + climb * depth;
    let hit = trace(map, top, -climb);
    let size = DVec2::new(map.width as f64, map.height as f64);
    let per_depth = (climb * size).extend(height_scale * size.x).length();
    (depth - hit.depth) * per_depth <= SHADOW_TOLERANCE
}

/// How much depth before the shaded point a penumbra's horizon walk leaves out (the shader's
/// `horizon_gap`): the stretch of its ray within [`SHADOW_TOLERANCE`] texels of the point,
/// measured along the ray as [`lit`] measures it. `run` is the walk's ray's run in texels per
/// unit of depth, `depth_texels` a unit of depth in texels (`height_scale · width`).
///
/// Why leave any out: at the point the ratio the walk maximises is 0 / 0, and in f32 its
/// rounding is unbounded a hair before it. Why exactly this much: so the penumbra and the
/// hard shadow judge the point's own surface alike. Hard shadows count a light ray that meets
/// the field within the tolerance of the point as reaching it, so a point on a sliver of slope
/// just behind a crest is lit; a horizon taken from there would hide the light. A gap of half
/// a texel instead (the first version) let crests within it leak light onto the points behind
/// them: against [`disc_light_fraction`] on the noise map at 45°, a 2° disc's mean error with
/// one plane was 0.029 with that gap and 0.005 with this one (256² maps, 3000 points, the
/// penumbra study example; the same on the bricks: 0.008 and 0.003).
pub fn horizon_gap(run: DVec2, depth_texels: f64) -> f64 {
    SHADOW_TOLERANCE / run.extend(depth_texels).length()
}

/// The lowest elevation, in radians (1°), at which a light disc's lower edge is taken (the
/// shader's `MIN_HORIZON`), so that a horizon walk ends: the part of a disc below it counts as
/// hidden.
pub const MIN_HORIZON: f64 = 0.017453292519943295;

/// The share of a disc light visible from the surface point at `uv`, `depth` through the height
/// field: the reference of `--shadows exact` with a `--light-angle`. `light` is the tangent-space
/// direction toward the disc's centre (`z > 0`), `radius` its angular radius in radians (> 0).
///
/// The disc is cut by the point's *horizon* toward the light's azimuth (Max 1988, "Horizon
/// mapping"): the highest elevation at which the field is seen from the point within the
/// vertical plane through the light, the share above that chord being lit. Only the field above
/// the ray at the disc's lower edge can reach the disc, so that ray is walked from depth 0 down
/// to the point (to within [`horizon_gap`] of it), and in every cell the elevation ratio is
/// maximised in closed form along it. The approximation is measured against the disc itself,
/// [`disc_light_fraction`]: close behind edges, off behind corners.
pub fn light_fraction(
    map: &HeightMap,
    uv: DVec2,
    depth: f64,
    light: DVec3,
    height_scale: f64,
    radius: f64,
) -> f64 {
    light_fraction_planes(map, uv, depth, light, height_scale, radius, 1)
}

/// [`light_fraction`] with the disc cut into `planes` vertical strips of equal width, each
/// behind the horizon in its own vertical plane (through the strip's middle): an occluder's
/// corner then hides the strips it stands in front of, not the whole width. One plane is
/// [`light_fraction`]. Each strip's walk follows the ray at its own lowest point, and its
/// visible share is the part of the strip above its horizon, in closed form.
pub fn light_fraction_planes(
    map: &HeightMap,
    uv: DVec2,
    depth: f64,
    light: DVec3,
    height_scale: f64,
    radius: f64,
    planes: u32,
) -> f64 {
    if light.z <= 0.0 {
        return 0.0;
    }
    let l = light.normalize();
    let across = if l.truncate().length() > 1e-12 {
        DVec3::Z.cross(l).normalize()
    } else {
        DVec3::X
    };
    let n = planes.max(1);
    let size = DVec2::new(map.width as f64, map.height as f64);
    let mut horizons = Vec::with_capacity(n as usize);
    for i in 0..n {
        // The strip's extent across the disc, in disc radii, and its middle's direction.
        let x0 = -1.0 + 2.0 * i as f64 / n as f64;
        let x1 = -1.0 + 2.0 * (i + 1) as f64 / n as f64;
        let d = (l + across * (0.5 * (x0 + x1) * radius).tan()).normalize();
        let run = d.truncate().length();
        let e = d.z.atan2(run);
        // The strip's lowest point: at its edge nearest the disc's centre line.
        let nearest = if x0 < 0.0 && x1 > 0.0 {
            0.0
        } else {
            x0.abs().min(x1.abs())
        };
        let half_height = (1.0 - nearest * nearest).sqrt();
        // How far the lowest point lies below the middle: differenced as an angle, as the
        // shader does (in f32 elevations near 1 rad would drown a tiny disc in rounding).
        let drop = (radius * half_height).min(e - MIN_HORIZON);
        let e_lo = e - drop;
        let k = e_lo.tan();
        let azimuth = if run > 1e-12 {
            DVec2::new(d.x, -d.y) / run
        } else {
            DVec2::X
        };
        // UV per unit of depth risen along the lower edge's ray.
        let climb = azimuth * (height_scale / k);
        let end = depth - horizon_gap(climb * size, height_scale * size.x);
        // The largest f / u met: f the ray's depth below the surface, u its height above the
        // point. A point seen at elevation ε has f / u = tan ε / k - 1 (0: on the lower edge's
        // ray).
        let mut ratio = 0.0f64;
        if end > 0.0 {
            walk(map, uv + climb * depth, -climb, 0.0, end, |t, tmax, abc| {
                ratio = ratio.max(max_ratio(abc, depth - t, tmax));
                false
            });
        }
        // The horizon above the lowest point, atan(k (1 + ratio)) - atan(k), less the drop.
        let rise = (k * ratio / (1.0 + k * k * (1.0 + ratio))).atan();
        horizons.push((rise - drop) / radius);
    }
    // Each strip behind its own horizon (one strip is the whole disc above a chord,
    // disc_share_above; with few strips a wide disc's side penumbra comes in
    // steps; a linear blend of the horizons between the planes' middles would smooth them,
    // but measured slightly further from the disc: 0.0012 against 0.0008 mean on the bricks
    // at 45° under a 6° disc with three planes, in the penumbra study).
    (0..n as usize)
        .map(|i| {
            let x0 = -1.0 + 2.0 * i as f64 / n as f64;
            strip_share_above(horizons[i], x0, x0 + 2.0 / n as f64)
        })
        .sum()
}

/// The azimuths in which [`ambient_occlusion`] takes the point's horizon (the shader's
/// `AO_DIRECTIONS`).
pub const AO_DIRECTIONS: u32 = 8;

/// Height-field ambient occlusion (the reference of `--ao`): the share of a uniform sky's
/// cosine-weighted light that reaches the surface point at `uv`, `depth`, the field hiding it
/// only within `radius` (UV units) of the point. In each of [`AO_DIRECTIONS`] azimuths
/// `(j + ½) 2π / AO_DIRECTIONS` (in UV space) the point's horizon ε is the highest elevation at
/// which the field is seen within that distance, found as a penumbra's (the largest `f / u`
/// along the ray that leaves the point at [`MIN_HORIZON`], walked from `radius` out); the
/// slice above it receives `(1 − sin² ε) / 2` of its light, so the share is the mean of
/// `cos² ε`, over `cos² MIN_HORIZON` so that a flat field gives 1 (horizon-based ambient
/// occlusion, Bavoil, Sainz & Dimitrov 2008). With a few azimuths it is an estimate of the
/// hemisphere's integral: [`ambient_occlusion_directions`] takes more.
pub fn ambient_occlusion(
    map: &HeightMap,
    uv: DVec2,
    depth: f64,
    height_scale: f64,
    radius: f64,
) -> f64 {
    ambient_occlusion_directions(map, uv, depth, height_scale, radius, AO_DIRECTIONS)
}

/// About how many cells [`ambient_occlusion_map`] walks for a `w`×`h` map: every texel, in each
/// of `directions` azimuths, walks its horizon out to `radius` (UV units) of the longer side,
/// a cell a texel. What bounds a bake's time (`relief texture ao`).
pub fn ao_bake_cells(w: u32, h: u32, radius: f64, directions: u32) -> f64 {
    let side = w.max(h) as f64;
    w as f64 * h as f64 * directions.max(1) as f64 * (radius.max(0.0) * side + 1.0)
}

/// [`ambient_occlusion_directions`] at every texel centre of `map` (row by row, first row
/// first), the surface point there being the map's own height: an ambient occlusion map, which
/// tiles as the field does. Rows are shared among the available threads.
pub fn ambient_occlusion_map(
    map: &HeightMap,
    height_scale: f64,
    radius: f64,
    directions: u32,
) -> Vec<f32> {
    let (w, h) = (map.width as usize, map.height as usize);
    let mut out = vec![0.0f32; w * h];
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let rows_per = h.div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        for (band, rows) in out.chunks_mut(rows_per * w).enumerate() {
            scope.spawn(move || {
                for (i, v) in rows.iter_mut().enumerate() {
                    let (x, y) = (i % w, band * rows_per + i / w);
                    let uv = DVec2::new((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
                    let depth = 1.0 - map.at(x as i64, y as i64, Border::Wrap) as f64;
                    *v = ambient_occlusion_directions(
                        map,
                        uv,
                        depth,
                        height_scale,
                        radius,
                        directions,
                    ) as f32;
                }
            });
        }
    });
    out
}

/// [`ambient_occlusion`] over `directions` azimuths.
pub fn ambient_occlusion_directions(
    map: &HeightMap,
    uv: DVec2,
    depth: f64,
    height_scale: f64,
    radius: f64,
    directions: u32,
) -> f64 {
    let size = DVec2::new(map.width as f64, map.height as f64);
    let k = MIN_HORIZON.tan();
    let n = directions.max(1);
    let mut sum = 0.0;
    for j in 0..n {
        let phi = (j as f64 + 0.5) * std::f64::consts::TAU / n as f64;
        let climb = DVec2::new(phi.cos(), phi.sin()) * (height_scale / k);
        let end = depth - horizon_gap(climb * size, height_scale * size.x);
        let start = (depth - radius * k / height_scale).max(0.0);
        let mut ratio = 0.0f64;
        if end > start {
            walk(
                map,
                uv + climb * depth,
                -climb,
                start,
                end,
                |t, tmax, abc| {
                    ratio = ratio.max(max_ratio(abc, depth - t, tmax));
                    false
                },
            );
        }
        let t = k * (1.0 + ratio);
        sum += 1.0 / (1.0 + t * t);
    }
    (sum / n as f64 * (1.0 + k * k)).min(1.0)
}

/// The share of a unit disc's area that lies in the vertical strip `x0 <= x <= x1` and above
/// the chord at height `h`: with `S(x) = ∫₀ˣ √(1 − s²) ds = (x √(1 − x²) + asin x) / 2`, the
/// strip's part above a chord at `h >= 0` is `S(b) − S(a) − h (b − a)` over the chord's extent
/// `|x| < √(1 − h²)`, and a chord below the centre leaves the strip's area less its mirror image.
pub fn strip_share_above(h: f64, x0: f64, x1: f64) -> f64 {
    let s = |x: f64| {
        let x = x.clamp(-1.0, 1.0);
        0.5 * (x * (1.0 - x * x).sqrt() + x.asin())
    };
    let above = |h: f64| {
        if h >= 1.0 {
            return 0.0;
        }
        let w = (1.0 - h * h).sqrt();
        let (a, b) = (x0.max(-w), x1.min(w));
        if b <= a {
            0.0
        } else {
            s(b) - s(a) - h * (b - a)
        }
    };
    let h = h.clamp(-1.0, 1.0);
    let area = if h >= 0.0 {
        above(h)
    } else {
        2.0 * (s(x1) - s(x0)) - above(-h)
    };
    area / std::f64::consts::PI
}

/// The share of a disc light visible from the surface point at `uv`, `depth`, by brute force:
/// `samples` directions spread evenly over the disc, each tested with [`lit`] (exact for the
/// bilinear field, within [`SHADOW_TOLERANCE`]). It is the ground truth for a disc light, and
/// the yardstick of [`light_fraction_planes`]' horizon approximation, which the shader's
/// penumbrae share; arguments as there. Directions below [`MIN_HORIZON`] count as hidden, as
/// in the horizon walk, so the two differ only by how they see the field.
///
/// The directions are a Vogel spiral (golden-angle steps, radius `sqrt((i + ½) / n)`): equal
/// areas of the disc per sample, without the rings of a polar grid. The disc is taken as flat
/// in angle (offsets of `radius · r` from the centre toward the elevation and azimuth axes),
/// which is what a disc of a few degrees is.
pub fn disc_light_fraction(
    map: &HeightMap,
    uv: DVec2,
    depth: f64,
    light: DVec3,
    height_scale: f64,
    radius: f64,
    samples: u32,
) -> f64 {
    let l = light.normalize();
    // The disc's axes: `across` horizontal (the azimuth's direction of change), `up` toward
    // the zenith (elevation).
    let across = if l.truncate().length() > 1e-9 {
        DVec3::Z.cross(l).normalize()
    } else {
        DVec3::X
    };
    let up = l.cross(across);
    let min_z = MIN_HORIZON.sin();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let n = samples.max(1);
    let mut seen = 0u32;
    for i in 0..n {
        let r = ((i as f64 + 0.5) / n as f64).sqrt() * radius;
        let (s, c) = (i as f64 * golden).sin_cos();
        let d = (l + (across * c + up * s) * r.tan()).normalize();
        if d.z <= min_z {
            continue;
        }
        let climb = DVec2::new(d.x, -d.y) / d.z * height_scale;
        if lit(map, uv, depth, climb, height_scale) {
            seen += 1;
        }
    }
    seen as f64 / n as f64
}

/// The largest `f(τ) / (u - τ)` for `τ` in `[0, tmax]` (`tmax < u`), `f = a τ² + b τ + c`: at
/// an end, or where the derivative vanishes, `a τ² - 2 a u τ - (b u + c) = 0`, whose root below
/// `u` is `u - sqrt(f(u) / a)`.
fn max_ratio([a, b, c]: [f64; 3], u: f64, tmax: f64) -> f64 {
    let f = |tau: f64| (a * tau + b) * tau + c;
    let mut best = (c / u).max(f(tmax) / (u - tmax));
    if a != 0.0 {
        let s2 = f(u) / a;
        if s2 > 0.0 {
            let tau = u - s2.sqrt();
            if tau > 0.0 && tau < tmax {
                best = best.max(f(tau) / (u - tau));
            }
        }
    }
    best
}

/// The share of a unit disc above a horizontal chord at height `x` (clamped to `[-1, 1]`): 1 for
/// a chord at its bottom, ½ through its centre, 0 at its top.
pub fn disc_share_above(x: f64) -> f64 {
    let x = x.clamp(-1.0, 1.0);
    0.5 - (x * (1.0 - x * x).sqrt() + x.asin()) / std::f64::consts::PI
}

/// Per-pixel reference hits for the built-in quad (`Mesh::quad`: XZ plane, `-1..1`, facing +Y,
/// `u = (x + 1) / 2`, `v = (z + 1) / 2`, tangent frame `T = +X`, `B = -Z`, `N = +Y`) seen
/// through `view_proj` (perspective or orthographic), rays through pixel centres of a `width × height` image, its
/// texture coordinates multiplied by `uv_scale` (the material tiled that many times: the shift
/// per unit depth is unchanged, being in UV units). `None` where the pixel's ray misses the quad.
pub fn quad_reference(
    map: &HeightMap,
    view_proj: DMat4,
    size: (u32, u32),
    height_scale: f64,
    uv_scale: DVec2,
) -> Vec<Option<Hit>> {
    rays_reference(map, &quad_rays(view_proj, size, height_scale, uv_scale))
}

/// The rays of [`quad_reference`]: per pixel the entry UV and the UV shift per unit depth.
pub fn quad_rays(
    view_proj: DMat4,
    (width, height): (u32, u32),
    height_scale: f64,
    uv_scale: DVec2,
) -> Vec<Option<(DVec2, DVec2)>> {
    let inv = view_proj.inverse();
    let pixel = |px: u32, py: u32| -> Option<(DVec2, DVec2)> {
        let ndc_x = (px as f64 + 0.5) / width as f64 * 2.0 - 1.0;
        let ndc_y = 1.0 - (py as f64 + 0.5) / height as f64 * 2.0;
        // The pixel's ray from its point on the near plane to the far one: through the eye for
        // a perspective projection, parallel to the view axis for an orthographic one.
        let at = |depth: f64| {
            let p = inv * DVec4::new(ndc_x, ndc_y, depth, 1.0);
            p.truncate() / p.w
        };
        let (near, far) = (at(0.0), at(1.0));
        let dir = (far - near).normalize();
        if dir.y.abs() < 1e-12 || (near.y > 0.0) == (dir.y > 0.0) {
            return None;
        }
        let s = -near.y / dir.y;
        let p = near + dir * s;
        if p.x.abs() > 1.0 || p.z.abs() > 1.0 {
            return None;
        }
        let uv0 = DVec2::new((p.x + 1.0) * 0.5, (p.z + 1.0) * 0.5) * uv_scale;
        // The eye vector (surface → eye) in tangent space (T, B, N) = (+X, -Z, +Y).
        let v = -dir;
        let v_ts = DVec3::new(v.x, -v.z, v.y);
        let shift = DVec2::new(-v_ts.x, v_ts.y) / v_ts.z.max(1e-3) * height_scale;
        Some((uv0, shift))
    };
    (0..width * height)
        .map(|i| pixel(i % width, i / width))
        .collect()
}

/// Reference hits for rays as a renderer traced them: per pixel its entry UV and UV shift per
/// unit depth (`None`: nothing drawn there), whatever the mesh. Unlike [`quad_reference`],
/// whose rays come from the camera and the quad's geometry, this checks the tracing alone.
pub fn rays_reference(map: &HeightMap, rays: &[Option<(DVec2, DVec2)>]) -> Vec<Option<Hit>> {
    in_parallel(rays.len(), |i| {
        rays[i].map(|(uv0, shift)| trace(map, uv0, shift))
    })
}

/// One ray through the fields its footprint level `lod` selects ([`crate::field`]): the hit
/// in field `L`, blended with the hit in field `L + 1` by the weight
/// [`crate::field::level_weight`] gives, as the shader's `exact` blends them. `cells` counts
/// both walks.
pub fn trace_lod(fields: &[HeightMap], uv0: DVec2, shift: DVec2, lod: f32) -> Hit {
    let (level, w) = crate::field::level_weight(lod, fields.len());
    let a = trace(&fields[level], uv0, shift);
    if w <= 0.0 {
        return a;
    }
    let b = trace(&fields[level + 1], uv0, shift);
    let w = w as f64;
    Hit {
        uv: a.uv + (b.uv - a.uv) * w,
        depth: a.depth + (b.depth - a.depth) * w,
        entry: uv0,
        cells: a.cells + b.cells,
    }
}

/// [`rays_reference`] through the fields of each ray's footprint level (`lods`, per ray as
/// the shader computed it; `None` or a missing one: level 0).
pub fn rays_reference_lod(
    fields: &[HeightMap],
    rays: &[Option<(DVec2, DVec2)>],
    lods: &[Option<f32>],
) -> Vec<Option<Hit>> {
    in_parallel(rays.len(), |i| {
        let lod = lods.get(i).copied().flatten().unwrap_or(f32::NEG_INFINITY);
        rays[i].map(|(uv0, shift)| trace_lod(fields, uv0, shift, lod))
    })
}

/// `f(0..n)` on every core, in contiguous runs: the reference visits every cell it crosses,
/// so full-HD grazing views are costly.
fn in_parallel<T: Send + Clone>(n: usize, f: impl Fn(usize) -> Option<T> + Sync) -> Vec<Option<T>> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut out = vec![None; n];
    let per = n.div_ceil(threads.max(1)).max(1);
    std::thread::scope(|scope| {
        for (chunk_index, chunk) in out.chunks_mut(per).enumerate() {
            let f = &f;
            scope.spawn(move || {
                for (i, slot) in chunk.iter_mut().enumerate() {
                    *slot = f(chunk_index * per + i);
                }
            });
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn footprint_traces_are_continuous_across_levels() {
        // Just below an integer level the blend is nearly all the next level's trace, and at
        // the integer it is that trace alone: no step where the footprint crosses a level
        // (what LOD_BLEND is for). Without the blend the two sides would be different fields.
        let fields = crate::field::exact_fields(&crate::procedural::noise(64));
        let (mut worst, mut apart) = (0.0f64, 0.0f64);
        for i in 0..200 {
            let a = i as f64 * 0.618;
            let uv0 = DVec2::new(a.fract(), (a * 1.7).fract());
            let shift = DVec2::new(a.cos(), a.sin()) * 0.05;
            for level in 1..4 {
                let below = trace_lod(&fields, uv0, shift, level as f32 - 1e-5);
                let at = trace_lod(&fields, uv0, shift, level as f32);
                worst = worst.max((below.uv - at.uv).length() * 64.0);
                // The finer field alone, for scale: the two fields' hits differ.
                let finer = trace(&fields[level - 1], uv0, shift);
                apart = apart.max((finer.uv - at.uv).length() * 64.0);
            }
        }
        assert!(worst < 1e-3, "a step of {worst} texels at a level");
        assert!(
            apart > 0.5,
            "the fields' hits differ by {apart} texels at most"
        );
    }

    fn close(a: f64, b: f64, eps: f64) -> bool {
        (a - b).abs() <= eps
    }

    #[test]
    fn a_plane_is_hit_at_its_depth() {
        for h in [1.0, 0.7, 0.25, 0.0] {
            let map = HeightMap::constant(16, 16, h);
            for shift in [DVec2::ZERO, DVec2::new(0.3, -0.2), DVec2::new(-2.0, 1.5)] {
                let hit = trace(&map, DVec2::new(0.4, 0.6), shift);
                assert!(close(hit.depth, 1.0 - h as f64, 1e-6), "h {h}: {hit:?}");
                let want = DVec2::new(0.4, 0.6) + shift * (1.0 - h as f64);
                assert!((hit.uv - want).length() < 1e-6);
            }
        }
    }

    #[test]
    fn a_wall_shadows_the_floor_behind_it_and_not_in_front() {
        // A floor at height 0 and a one-texel wall at texel column 20 of a 64² map: a ridge
        // h = 1 - |x - 20| between x = 19 and 21. The light is toward +u, 4 texels of run per
        // unit of depth risen. A floor point at x sees the ridge block it where, at some
        // height h, 1 - |x + 4h - 20| >= h: for 16 <= x < 19 (x = 16 grazes the peak).
        let map = HeightMap::new(64, 64, |x, _| if x == 20 { 1.0 } else { 0.0 });
        let scale = 0.1;
        let climb = DVec2::new(4.0 / 64.0, 0.0);
        let at = |x: f64| DVec2::new((x + 0.5) / 64.0, 0.5);
        for x in [16.5, 17.0, 18.0, 18.9] {
            assert!(
                !lit(&map, at(x), 1.0, climb, scale),
                "behind the wall at {x}"
            );
        }
        // Beyond the shadow's reach, and on the floor before the wall.
        for x in [14.0, 15.5, 22.0, 30.0] {
            assert!(lit(&map, at(x), 1.0, climb, scale), "lit at {x}");
        }
        // The ridge's peak and its slope facing the light are lit, the slope facing away is
        // not (its own surface is in the way), and a plane is lit.
        assert!(lit(&map, at(20.0), 0.0, climb, scale));
        assert!(lit(&map, at(20.5), 0.5, climb, scale));
        assert!(!lit(&map, at(19.5), 0.5, climb, scale));
        let plane = HeightMap::constant(16, 16, 0.4);
        assert!(lit(&plane, DVec2::new(0.3, 0.7), 0.6, climb, scale));
    }

    #[test]
    fn a_wall_casts_the_penumbra_of_its_top_edge() {
        // Columns 8..16 of a 64-wide map are a plateau at height 1, the rest a floor at 0; the
        // bilinear field ramps down between texel centres 15 and 16. The light shines from -u
        // at 30° with an angular radius of 5°. From a floor point at texel x > 16 the highest
        // point seen toward the light is the plateau's edge at x = 15, 0.1 · 64 = 6.4 texels
        // up: the horizon is atan(6.4 / (x - 15)), and the light's visible share is the disc's
        // above that chord (the plateau's farther points and the ramp are seen lower).
        let map = HeightMap::new(64, 64, |x, _| if (8..16).contains(&x) { 1.0 } else { 0.0 });
        let (scale, e, radius) = (0.1, 30f64.to_radians(), 5f64.to_radians());
        let light = DVec3::new(-e.cos(), 0.0, e.sin());
        let mut shares = Vec::new();
        for x in [17.0, 22.0, 24.0, 25.5, 26.1, 27.0, 28.0, 29.0, 31.0, 40.0] {
            let uv = DVec2::new((x + 0.5) / 64.0, 0.5);
            let got = light_fraction(&map, uv, 1.0, light, scale, radius);
            let want = disc_share_above(((6.4 / (x - 15.0)).atan() - e) / radius);
            assert!(close(got, want, 1e-9), "x {x}: {got} against {want}");
            shares.push(got);
        }
        // From the wall's foot (umbra) through the penumbra to full light, monotonically.
        assert_eq!(shares[0], 0.0);
        assert!(shares.windows(2).all(|w| w[0] <= w[1]), "{shares:?}");
        assert!(shares.iter().any(|s| *s > 0.05 && *s < 0.95));
        assert_eq!(*shares.last().unwrap(), 1.0);
        // The plateau is lit, a flat field is lit, and its horizon hides the share of a disc
        // straddling it that lies below MIN_HORIZON.
        let on_top = DVec2::new(12.5 / 64.0, 0.5);
        assert_eq!(light_fraction(&map, on_top, 0.0, light, scale, radius), 1.0);
        let flat = HeightMap::constant(16, 16, 0.3);
        let low = DVec3::new(1.0, 0.0, 0.02);
        let share = light_fraction(&flat, DVec2::new(0.5, 0.5), 0.7, low, scale, radius);
        let want = disc_share_above((MIN_HORIZON - 0.02f64.atan()) / radius);
        assert!(close(share, want, 1e-9), "{share} against {want}");
    }

    #[test]
    fn the_horizon_matches_the_brute_force_disc_behind_a_straight_wall() {
        // The plateau of the test above: its edge is straight and across the light's azimuth,
        // so the horizon over the disc's width is its centre's to within cos 5° (the one-plane
        // approximation holds), and the disc's share seen through 1024 exact shadow rays must
        // equal the horizon's, up to the sampling's resolution (1 / 1024 per ray, and the
        // chord cutting the spiral's points unevenly).
        let map = HeightMap::new(64, 64, |x, _| if (8..16).contains(&x) { 1.0 } else { 0.0 });
        let (scale, e, radius) = (0.1, 30f64.to_radians(), 5f64.to_radians());
        let light = DVec3::new(-e.cos(), 0.0, e.sin());
        let mut penumbra = 0;
        for i in 0..40 {
            let x = 16.2 + i as f64 * 0.4;
            let uv = DVec2::new((x + 0.5) / 64.0, 0.5);
            let horizon = light_fraction(&map, uv, 1.0, light, scale, radius);
            let truth = disc_light_fraction(&map, uv, 1.0, light, scale, radius, 1024);
            assert!(
                close(horizon, truth, 0.02),
                "x {x}: horizon {horizon}, disc {truth}"
            );
            if truth > 0.05 && truth < 0.95 {
                penumbra += 1;
            }
        }
        // The points span the penumbra, not only umbra and light.
        assert!(penumbra >= 5, "{penumbra} points in the penumbra");
        // A flat field sees the whole disc; a disc straddling MIN_HORIZON loses its lower part.
        let flat = HeightMap::constant(16, 16, 0.3);
        let uv = DVec2::new(0.5, 0.5);
        assert_eq!(
            disc_light_fraction(&flat, uv, 0.7, light, scale, radius, 256),
            1.0
        );
        let low = DVec3::new(1.0, 0.0, 0.02);
        let truth = disc_light_fraction(&flat, uv, 0.7, low, scale, radius, 1024);
        let want = disc_share_above((MIN_HORIZON - 0.02f64.atan()) / radius);
        assert!(close(truth, want, 0.02), "{truth} against {want}");
    }

    #[test]
    fn strips_add_up_to_the_disc() {
        // However the disc is cut, its strips' shares above a chord add up to the disc's, and
        // each lies between 0 and the strip's own area.
        for n in 1..=8u32 {
            for k in 0..=48 {
                let h = -1.2 + 2.4 * k as f64 / 48.0;
                let mut sum = 0.0;
                for i in 0..n {
                    let x0 = -1.0 + 2.0 * i as f64 / n as f64;
                    let x1 = -1.0 + 2.0 * (i + 1) as f64 / n as f64;
                    let part = strip_share_above(h, x0, x1);
                    let whole = strip_share_above(-1.0, x0, x1);
                    assert!(
                        (-1e-12..=whole + 1e-12).contains(&part),
                        "{n} {h}: {part} {whole}"
                    );
                    sum += part;
                }
                assert!(
                    close(sum, disc_share_above(h), 1e-12),
                    "{n} strips at {h}: {sum}"
                );
            }
        }
        // No planes asked for is one plane (light_fraction), not an empty sum.
        let map = procedural_noise(32);
        let light = DVec3::new(0.6, 0.3, 0.5);
        for i in 0..20 {
            let uv = DVec2::new(0.05 * i as f64, 0.37);
            let depth = 1.0 - bilinear(&map, uv * 32.0 - 0.5);
            let none = light_fraction_planes(&map, uv, depth, light, 0.1, 0.05, 0);
            assert_eq!(none, light_fraction(&map, uv, depth, light, 0.1, 0.05));
        }
    }

    /// White noise per texel, for tests that want a field with corners everywhere.
    fn procedural_noise(size: u32) -> HeightMap {
        HeightMap::new(size, size, |x, y| {
            let h = (x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77))
                .wrapping_mul(0x2C1B_3C6D);
            (h >> 8) as f32 / (1u32 << 24) as f32
        })
    }

    #[test]
    fn more_planes_see_an_occluders_corner() {
        // A wall along v (texel columns 8..16, height 1) that ends at row 32 of a 64² map, lit
        // from -u at 30° by a 6° disc: floor points behind the wall near its end see the
        // corner. One plane takes the horizon at the light's azimuth only, so a point just
        // past the end sees all or nothing of the corner; strips behind their own horizons
        // follow it. Against 1024 exact shadow rays over the disc, three planes are nearer
        // than one where the corner matters, and five nearer still.
        let map = HeightMap::new(64, 64, |x, y| {
            if (8..16).contains(&x) && y < 32 {
                1.0
            } else {
                0.0
            }
        });
        let (scale, e, radius) = (0.1, 30f64.to_radians(), 3f64.to_radians());
        let light = DVec3::new(-e.cos(), 0.0, e.sin());
        let mut error = [0.0f64; 3];
        let mut corner = 0;
        for i in 0..150 {
            // Points 6 to 11 texels behind the wall (whose shadow at 30° is 11 texels long),
            // across the line of its end (the bilinear field's edge of it is row 31.5).
            let (x, y) = (22.0 + (i % 6) as f64, 30.0 + 0.125 * (i / 6) as f64);
            let uv = DVec2::new((x + 0.5) / 64.0, (y + 0.5) / 64.0);
            let truth = disc_light_fraction(&map, uv, 1.0, light, scale, radius, 1024);
            if truth <= 0.02 || truth >= 0.98 {
                continue;
            }
            corner += 1;
            for (k, planes) in [1, 3, 5].into_iter().enumerate() {
                let got = light_fraction_planes(&map, uv, 1.0, light, scale, radius, planes);
                error[k] += (got - truth).abs();
            }
        }
        assert!(corner >= 10, "{corner} points in the corner's penumbra");
        // Measured: 60 points, mean errors 0.12, 0.032 and 0.011.
        assert!(
            error[1] < 0.5 * error[0] && error[2] < 0.6 * error[1],
            "summed error with 1, 3, 5 planes over {corner} points: {error:?}"
        );
    }

    #[test]
    fn a_crest_a_fraction_of_a_texel_toward_the_light_hides_it() {
        // A ridge at texel 20 (height 1, its neighbours 0.9): a point 0.3 texel down its far
        // side sees the crest at atan(0.03 · 6.4 / 0.3) = 32.6° toward the light (6.4 texels
        // per unit of height), above every part of a 6° disc at 20°. Hard shadows, the disc's
        // rays and the horizon must all hide it. The horizon walk once skipped the last half
        // texel before the point (to avoid 0 / 0), and with it this crest: light leaked onto
        // the back of every crest on fine relief.
        let map = HeightMap::new(64, 64, |x, _| match x {
            20 => 1.0,
            18 | 19 | 21 | 22 => 0.9,
            _ => 0.0,
        });
        let (scale, e, radius) = (0.1, 20f64.to_radians(), 3f64.to_radians());
        let light = DVec3::new(-e.cos(), 0.0, e.sin());
        let climb = DVec2::new(light.x, -light.y) / light.z * scale;
        let point = |x: f64| {
            let uv = DVec2::new((x + 0.5) / 64.0, 0.5);
            (uv, 1.0 - bilinear(&map, DVec2::new(x, 32.0)))
        };
        let (uv, depth) = point(20.3);
        assert!(!lit(&map, uv, depth, climb, scale));
        assert_eq!(
            disc_light_fraction(&map, uv, depth, light, scale, radius, 256),
            0.0
        );
        assert_eq!(light_fraction(&map, uv, depth, light, scale, radius), 0.0);
        // The crest's near side, facing the light, sees all of it.
        let (uv, depth) = point(19.7);
        assert!(lit(&map, uv, depth, climb, scale));
        assert_eq!(
            disc_light_fraction(&map, uv, depth, light, scale, radius, 256),
            1.0
        );
        assert_eq!(light_fraction(&map, uv, depth, light, scale, radius), 1.0);
    }

    #[test]
    fn a_small_light_shadows_as_the_exact_hard_shadow_does() {
        // The ridge of the test above, lit at 14° (4 texels of run per unit of depth): a disc
        // of 0.01° matches `lit` wherever the point is not within a hair of the shadow's edge.
        let map = HeightMap::new(64, 64, |x, _| if x == 20 { 1.0 } else { 0.0 });
        let scale = 0.1;
        let light = DVec3::new(4.0 / 64.0, 0.0, scale).normalize();
        let climb = DVec2::new(light.x, -light.y) / light.z * scale;
        for x in [14.0, 15.5, 16.5, 17.0, 18.0, 18.9, 22.0, 30.0] {
            let uv = DVec2::new((x + 0.5) / 64.0, 0.5);
            let share = light_fraction(&map, uv, 1.0, light, scale, 1e-4f64.to_radians());
            let hard = if lit(&map, uv, 1.0, climb, scale) {
                1.0
            } else {
                0.0
            };
            assert_eq!(share, hard, "x {x}");
        }
    }

    #[test]
    fn the_ratio_maximum_is_the_densely_sampled_one() {
        // Random quadratics (the bilinear patch along a line) over random spans below u.
        let mut seed = 7u64;
        let mut rand = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let abc = [rand() * 3.0, rand() * 2.0, rand() * 0.5];
            let u = 0.2 + rand().abs();
            let tmax = (u - 0.05) * rand().abs();
            let dense = (0..=4000)
                .map(|i| {
                    let tau = tmax * i as f64 / 4000.0;
                    ((abc[0] * tau + abc[1]) * tau + abc[2]) / (u - tau)
                })
                .fold(f64::MIN, f64::max);
            let got = max_ratio(abc, u, tmax);
            assert!(
                got >= dense - 1e-12 && got <= dense + 1e-6,
                "{abc:?} {u} {tmax}: {got} {dense}"
            );
        }
    }

    #[test]
    fn cells_count_every_cell_from_the_polygon_to_the_hit() {
        // 10 texels along x per unit depth from x = 3.25 (cell 3), y = 2.5 (cell 2, never left).
        let map = HeightMap::constant(64, 64, 0.5);
        let uv0 = DVec2::new((3.25 + 0.5) / 64.0, (2.5 + 0.5) / 64.0);
        let shift = DVec2::new(10.0 / 64.0, 0.0);
        // Hit at depth 0.5, x = 8.25: cells 3..=8.
        assert_eq!(trace(&map, uv0, shift).cells, 6);
        // A floor at depth 1, x = 13.25: cells 3..=13.
        assert_eq!(
            trace(&HeightMap::constant(64, 64, 0.0), uv0, shift).cells,
            11
        );
        // Straight down: the first cell.
        assert_eq!(trace(&map, uv0, DVec2::ZERO).cells, 1);
        // Diagonally, every boundary of either axis starts a cell.
        let diag = DVec2::new(10.0 / 64.0, 10.0 / 64.0);
        let uv1 = DVec2::new((3.25 + 0.5) / 64.0, (2.75 + 0.5) / 64.0);
        // x: 3.25 → 8.25 crosses 5 lines, y: 2.75 → 7.75 crosses 5: 11 cells.
        assert_eq!(trace(&map, uv1, diag).cells, 11);
    }

    #[test]
    fn a_linear_ramp_is_hit_where_the_line_meets_it() {
        // h = x / w along u (texel-centre coordinates): linear, so bilinear reproduces it
        // exactly away from the wrap seam.
        let w = 64;
        let map = HeightMap::new(w, 4, |x, _| x as f32 / w as f32);
        let uv0 = DVec2::new(0.3, 0.5);
        let shift = DVec2::new(0.2, 0.0);
        let hit = trace(&map, uv0, shift);
        // Ray depth t, surface depth 1 - h(p), p = (u·w - 0.5) texels, h = p / w:
        // t = 1 - (u0 + 0.2 t - 0.5/w)  =>  t = (1 - u0 + 0.5/w) / 1.2.
        let want = (1.0 - 0.3 + 0.5 / w as f64) / 1.2;
        assert!(close(hit.depth, want, 1e-9), "{hit:?} vs {want}");
    }

    #[test]
    fn a_raised_box_stops_rays_at_its_wall_and_top() {
        // 32² map: a box of height 1 over texels 12..20 in x and y, floor 0.
        let map = HeightMap::new(32, 32, |x, y| {
            if (12..20).contains(&x) && (12..20).contains(&y) {
                1.0
            } else {
                0.0
            }
        });
        // Straight down onto the box's top: hit at depth 0.
        let top = trace(&map, DVec2::new(16.0 / 32.0, 16.0 / 32.0), DVec2::ZERO);
        assert!(close(top.depth, 0.0, 1e-12));
        // Straight down onto the floor: depth 1.
        let floor = trace(&map, DVec2::new(4.0 / 32.0, 4.0 / 32.0), DVec2::ZERO);
        assert!(close(floor.depth, 1.0, 1e-12));
        // A slanted ray from the left, aimed to pass under where the box starts: it must stop at
        // the box's (bilinear-ramped) wall between texel centres 11 and 12, i.e. x in [11, 12].
        let uv0 = DVec2::new(8.0 / 32.0, 16.5 / 32.0);
        let shift = DVec2::new(10.0 / 32.0, 0.0);
        let hit = trace(&map, uv0, shift);
        let x = hit.uv.x * 32.0 - 0.5;
        assert!((11.0..=12.0).contains(&x), "hit at texel x {x}, {hit:?}");
        // On the wall the ramp is h = x - 11, the ray depth t = (x - 7.5) / 10 and the surface
        // depth 1 - h: solve 1 - (x - 11) = (x - 7.5) / 10  =>  x = 11.6818...
        assert!(close(x, (12.0 * 10.0 + 7.5) / 11.0, 1e-9), "{x}");
        // The brute-force answer agrees: sample the ray finely and find the first crossing.
        let mut t = 0.0;
        while t < 1.0 {
            let p = (uv0 + shift * t) * 32.0 - 0.5;
            if t >= 1.0 - bilinear(&map, p) {
                break;
            }
            t += 1e-6;
        }
        assert!(close(t, hit.depth, 2e-6), "{t} vs {}", hit.depth);
    }

    #[test]
    fn thin_features_are_not_missed_at_grazing_angles() {
        // A one-texel wall, ray nearly horizontal: a 32-layer march would step over it.
        let map = HeightMap::new(256, 4, |x, _| if x == 200 { 1.0 } else { 0.0 });
        let hit = trace(&map, DVec2::new(0.1, 0.5), DVec2::new(8.0, 0.0));
        let x = hit.uv.x * 256.0 - 0.5;
        assert!((199.0..=200.0).contains(&x), "{x}");
    }

    #[test]
    fn roots() {
        assert_eq!(first_root(0.0, 2.0, -1.0, 1.0), Some(0.5));
        assert_eq!(first_root(0.0, -2.0, -1.0, 1.0), None);
        let r = first_root(1.0, 0.0, -0.25, 1.0).unwrap();
        assert!(close(r, 0.5, 1e-12));
        assert_eq!(first_root(1.0, 0.0, -4.0, 1.0), None);
    }

    #[test]
    fn a_tiled_quad_is_the_quad_of_the_tiled_map_at_its_depth() {
        // Tiling a map k times over the quad (uv_scale k) at height scale h is the same relief
        // as the k × k tiled map drawn once at h / k: one repeat spans 1/k of the UV range, and
        // the height scale is in UV units of one repeat.
        let map = crate::procedural::noise(16);
        let eye = DVec3::new(0.3, 1.2, 1.6);
        let view = DMat4::look_at_rh(eye, DVec3::ZERO, DVec3::Y);
        let proj = DMat4::perspective_rh(45f64.to_radians(), 1.0, 0.05, 20.0);
        let h = 0.1;
        for k in [2u32, 3] {
            let tiled = HeightMap::new(16 * k, 16 * k, |x, y| {
                map.data[((y % 16) * 16 + x % 16) as usize]
            });
            let kk = DVec2::splat(k as f64);
            let scaled = quad_reference(&map, proj * view, (24, 24), h, kk);
            let once = quad_reference(&tiled, proj * view, (24, 24), h / k as f64, DVec2::ONE);
            let mut hits = 0;
            for (s, o) in scaled.iter().zip(&once) {
                assert_eq!(s.is_some(), o.is_some());
                if let (Some(s), Some(o)) = (s, o) {
                    // In texels of the pattern.
                    let err = ((s.uv / kk - o.uv) * 16.0 * kk).length();
                    assert!(err < 1e-6, "{k}×: {s:?} against {o:?}");
                    assert!((s.depth - o.depth).abs() < 1e-9);
                    hits += 1;
                }
            }
            assert!(hits > 300, "{hits} pixels hit the quad");
            // And it is not the untiled quad's relief.
            let plain = quad_reference(&map, proj * view, (24, 24), h, DVec2::ONE);
            let moved = scaled.iter().zip(&plain).filter(|(s, p)| match (s, p) {
                (Some(s), Some(p)) => ((s.uv - p.uv * kk) * 16.0).length() > 1.0,
                _ => false,
            });
            assert!(moved.count() > 50);
        }
    }

    #[test]
    fn ambient_occlusion_is_one_on_a_flat_field_and_the_walls_cos_squared_in_a_trench() {
        let flat = HeightMap::constant(32, 32, 0.4);
        let ao = ambient_occlusion(&flat, DVec2::new(0.3, 0.7), 0.6, 0.1, 0.5);
        assert!((ao - 1.0).abs() < 1e-12, "{ao}");
        // A trench along v: floor (height 0) within 4 texels of column 32, walls of height 1
        // beyond. From the floor's middle the wall's top edge, 4 texels off along u, is the
        // horizon in every azimuth: tan ε = scale / (4 texels / |cos φ|).
        let (w, scale) = (64u32, 0.05f64);
        let map = HeightMap::new(w, w, |x, _| if x.abs_diff(32) < 4 { 0.0 } else { 1.0 });
        // Column 32's centre: u = 32.5 / 64.
        let uv = DVec2::new(32.5 / w as f64, 0.5);
        let k = MIN_HORIZON.tan();
        let expected = (0..AO_DIRECTIONS)
            .map(|j| {
                let phi = (j as f64 + 0.5) * std::f64::consts::TAU / AO_DIRECTIONS as f64;
                let run = 4.0 / w as f64 / phi.cos().abs();
                let t = (scale / run).max(k);
                1.0 / (1.0 + t * t)
            })
            .sum::<f64>()
            / AO_DIRECTIONS as f64
            * (1.0 + k * k);
        let ao = ambient_occlusion(&map, uv, 1.0, scale, 1.0);
        assert!((ao - expected).abs() < 1e-6, "{ao} against {expected}");
        assert!(ao < 0.8, "a trench this deep hides much of the sky: {ao}");
        // Walls further than the radius hide nothing.
        let near = ambient_occlusion(&map, uv, 1.0, scale, 2.0 / w as f64);
        assert!((near - 1.0).abs() < 1e-9, "{near}");
        // More azimuths converge on the hemisphere's integral, which the eight approximate.
        let many = ambient_occlusion_directions(&map, uv, 1.0, scale, 1.0, 256);
        assert!(
            (many - ao).abs() < 0.05,
            "{many} with 256 azimuths, {ao} with 8"
        );
    }

    #[test]
    fn the_ambient_occlusion_map_is_the_occlusion_at_each_texel_centre() {
        let map = HeightMap::new(
            24,
            16,
            |x, y| if (x / 4 + y / 4) % 2 == 0 { 1.0 } else { 0.2 },
        );
        let ao = ambient_occlusion_map(&map, 0.1, 0.2, AO_DIRECTIONS);
        assert_eq!(ao.len(), 24 * 16);
        for (x, y) in [(0u32, 0u32), (5, 3), (23, 15), (12, 9)] {
            let uv = DVec2::new((x as f64 + 0.5) / 24.0, (y as f64 + 0.5) / 16.0);
            let depth = 1.0 - map.at(x as i64, y as i64, Border::Wrap) as f64;
            let want = ambient_occlusion(&map, uv, depth, 0.1, 0.2) as f32;
            assert_eq!(ao[(y * 24 + x) as usize], want, "texel ({x}, {y})");
        }
        // The low squares are occluded, the high ones see the whole sky.
        assert!(ao.iter().any(|&v| v < 0.9) && ao.contains(&1.0));
    }
}
