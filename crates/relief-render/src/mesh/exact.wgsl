// The exact tracer (`trace_exact`, below): the first intersection of a ray with the bilinear
// height field, by a walk down a pyramid of bounds that solves each patch in closed form; also
// the horizon walk that penumbrae and ambient occlusion take through the same pyramid.
// #import bindings height_field

// The exact intersection with the bilinearly interpolated height field, by hierarchical
// traversal of a maximum pyramid (Tevs, Ihrke & Seidel 2008; Drobot 2009 "Quadtree
// displacement mapping") whose bounds are tilted planes (relief_core::mip::exact_pyramid).
// Texel space has texel centres on integers; cell c spans [c, c + 1] between four texel
// centres. Above level 0 an entry bounds the field over its cells between a lower plane and
// that plane raised by its thickness. While the ray stays above the upper plane across a cell
// it skips the whole cell (and climbs a level once it leaves the parent); otherwise it moves to
// where it meets the upper plane and descends, unless the thickness is 0 (the field there is
// that plane: the meeting point is the hit); at level 0 it solves ray against patch in closed
// form: along a line a bilinear patch is a quadratic. It never misses a feature however thin
// or grazing the view, since every cell the ray passes is either proven empty by its bound or
// solved exactly. relief_core::trace finds the same intersection in f64, cell by cell: the
// reference this is tested against.
// The ray starts at depth t_min (0 for a view ray).
//
// With `hz.on` it is a horizon walk instead (penumbra_share): it does not stop at the
// first hit but follows the ray down to `hz.end - hz.gap`, and in every level-0 cell whose
// patch may rise above it takes the maximum over the ray's segment of f / u, with f the ray's
// depth below the surface (f > 0: the surface is above the ray) and u its height above the end
// point; the traversal is unchanged, since a cell whose bound stays below the ray has f < 0
// throughout.
fn trace_exact(uv0: vec2<f32>, shift: vec2<f32>, t_min: f32, hz: Horizon) -> Trace {
    var r: Trace;
    r.ratio = 0.0;
    // Where the ray stops: depth 1 (the floor) for a first hit, above the point for a horizon.
    let t_end = select(1.0, hz.end - hz.gap, hz.on);
    let size = field.size;
    let isize = vec2<i32>(size);
    let inv_size = 1.0 / size;
    let top = field.top;
    let p0 = uv0 * size - 0.5;
    let d = shift * size;
    // Per axis: which face of a cell the ray leaves by (+1: the high one), and 1/d (a huge value
    // where d = 0, so that axis never limits the exit).
    let forward = d >= vec2<f32>(0.0);
    let inv_d = select(vec2<f32>(1e30), 1.0 / d, abs(d) > vec2<f32>(1e-20));
    // A point on a cell boundary belongs to the cell the ray moves into. The nudge is a few f32
    // ulps at texel coordinates in the thousands (ulp 6e-5 at 1024), so a boundary point is never
    // rounded back into the cell the ray is leaving.
    let nudge = select(vec2<f32>(-2e-3), vec2<f32>(2e-3), forward);
    // Two shortcuts before the traversal: nothing lies above the map's highest point (known when
    // the material loads), so the ray starts there; and no cell coarser than the ray's whole
    // extent can help, so the traversal starts at the level whose cells are about that long.
    var t = max(1.0 - globals.material.x, t_min);
    var samples = 0u;
    let span = max(abs(d.x), abs(d.y));
    var level = clamp(i32(ceil(log2(max(span, 1.0)))), 0, top);
    // A bound on the reads (a guard against float stalls, not a quality knob): a grazing ray
    // skimming a plateau may visit every level-0 cell it crosses, up to a few per texel of its
    // path.
    var max_iter = 4u * u32(ceil(span)) + 64u;
    if hz.on && t >= t_end {
        // Nothing above the field's highest point: an empty walk.
        max_iter = 0u;
    }
    // The quadratic (a, b, c) and the extent of the level-0 cell where the ray meets its patch.
    var quad = vec4<f32>(0.0);
    var solve = false;
    for (var iter = 0u; iter < max_iter; iter++) {
        let p = p0 + d * t;
        let pc = p + nudge;
        let lv = vec2<u32>(u32(level));
        // This level's cell as the pyramid stores it (cc), its box in unwrapped texel space
        // (lo..hi) and an index whose parity says which half of its parent the cell is (cell).
        var cc: vec2<i32>;
        var cell: vec2<i32>;
        var lo: vec2<f32>;
        var hi: vec2<f32>;
        var tile = vec2<f32>(0.0);
        if TILE_POW2 {
            // Tile edges are then edges of every level's cells (of those finer than the map;
            // a coarser one spans whole tiles on that axis, its 1-wide level covering them all),
            // so cells are found in unwrapped space and wrapped with a mask.
            let ip = vec2<i32>(floor(pc));
            cell = ip >> lv;
            cc = cell & (max(isize >> lv, vec2<i32>(1)) - 1);
            lo = vec2<f32>(cell << lv);
            hi = lo + f32(1 << lv.x);
        } else {
            tile = floor(pc * inv_size) * size;
            // pc - tile is in [0, size) up to rounding, so truncation is the floor.
            let ci = min(vec2<i32>(pc - tile), isize - 1);
            cc = ci >> lv;
            cell = cc;
            lo = vec2<f32>(cc << lv) + tile;
            hi = min(lo + f32(1 << lv.x), tile + size);
        }
        // Where the ray leaves this cell's box (the nearer of the two axes), capped at its end.
        let face = select(lo, hi, forward);
        let te = (face - p0) * inv_d;
        let t_exit = max(min(min(te.x, te.y), t_end), t);
        var advance = false;
        // One read per step, whatever the level: a software rasteriser runs both sides of a
        // branch for a whole SIMD group, so a second texture read there would cost every step.
        let raw = pyramid_texel(cc, level);
        samples++;
        // Level 0 holds a cell's patch corners (h00, h10, h01, h11); a coarser level its bound
        // (lower plane at the corner, sx, sy, upper plane at the corner), the upper plane
        // upper + s·(x − lo). Both are one bilinear form h00 + e1 x + e2 y + e3 x y over
        // x = p − lo (a plane: e3 = 0), so one test serves every level (on lavapipe no faster
        // than a test per kind of level, and simpler).
        let coarse = level > 0;
        let texel = unorm16(raw);
        // A bound's slopes in fixed point scaled to its level; its planes' values unorm16 where
        // it is flat (a terrace exactly), fixed point where it is tilted.
        let fixed = signed16(raw);
        let slope = fixed.yz * slope_unit(level);
        let upper = select(fixed.w * PLANE_UNIT, texel.a, (raw.g | raw.b) == 0u);
        let h00 = select(texel.r, upper, coarse);
        let e1 = select(texel.g - texel.r, slope.x, coarse);
        let e2 = select(texel.b - texel.r, slope.y, coarse);
        let e3 = select(texel.r - texel.g - texel.b + texel.a, 0.0, coarse);
        let q = p - lo;
        // f(τ) = ray depth − surface depth = (t + τ) − (1 − h(q + d τ)), a quadratic in τ
        // (linear against a plane); f < 0 above the surface.
        let a = e3 * d.x * d.y;
        let b = 1.0 + e1 * d.x + e2 * d.y + e3 * (q.x * d.y + q.y * d.x);
        let c = t - 1.0 + h00 + e1 * q.x + e2 * q.y + e3 * q.x * q.y;
        let tmax = t_exit - t;
        let f_end = (a * tmax + b) * tmax + c;
        if hz.on && !coarse {
            // max f / u over the segment, u = uu - τ (> 0: t_exit <= t_end): at its ends or
            // where (f / u)' = 0, i.e. a τ² - 2 a uu τ - (b uu + c) = 0, whose root below uu
            // is uu - sqrt(f(uu) / a) (f(uu) is f continued to the end point's depth).
            let uu = hz.end - t;
            var g = max(c / uu, f_end / (uu - tmax));
            let s2 = ((a * uu + b) * uu + c) / a;
            if abs(a) > 1e-12 && s2 > 0.0 {
                let s = sqrt(s2);
                let ts = uu - s;
                if ts > 0.0 && ts < tmax {
                    g = max(g, ((a * ts + b) * ts + c) / s);
                }
            }
            r.ratio = max(r.ratio, g);
            if r.ratio >= hz.stop {
                break;
            }
            advance = true;
        } else {
            // Whether f reaches 0 on [0, tmax], without solving for where: f(0) = c >= 0 (the
            // ray entered below), or f(tmax) >= 0 (one root between), or f is concave with its
            // apex inside and at or above 0 (two roots between; a convex f below 0 at both
            // ends stays below; a plane has no apex). The patch's root itself is solved once,
            // after the loop: a square root and two divisions here would be paid by the SIMD
            // group for every cell visited, not once per ray.
            let apex_inside = a < 0.0 && b > 0.0 && b < -2.0 * a * tmax && b * b >= 4.0 * a * c;
            if c >= 0.0 || f_end >= 0.0 || apex_inside {
                if !coarse {
                    quad = vec4<f32>(a, b, c, tmax);
                    solve = true;
                    break;
                }
                // The ray enters the bound: on to where it meets the upper plane (c < 0 <=
                // f_end says b > 0), then down to finer bounds.
                t = min(t + select(-c / b, 0.0, c >= 0.0), t_exit);
                if raw.a == raw.r && !hz.on {
                    // The field over the cell is that plane (a terrace, a straight ramp): the
                    // ray meets it here. Exact in one read, without descending.
                    break;
                }
                level = max(level - DESCENT, 0);
                continue;
            }
            // Above the bound or the patch from entry to exit: skip the cell whole.
            advance = true;
        }
        if advance {
            if t_exit >= t_end {
                // Every height is >= 0: the ray meets the floor by depth 1 (or the horizon walk
                // has reached its point).
                t = t_end;
                break;
            }
            // Always progress, even where rounding put the exit on the entry.
            t = max(t_exit, t + 1e-6);
            // Climb one level only when the ray has left its parent cell: inside the same parent
            // the parent's bound is already known not to stop the ray. (Any level is correct;
            // this choice only saves reads.) Along the exit axis the next cell is cell ± 1: it
            // shares the parent unless this one is the parent's last cell that way (odd going
            // up, even going down), or the ray leaves the tile (whose edge need not be a
            // parent's edge on non-power-of-two maps).
            let x_exit = te.x <= te.y;
            let odd = (select(cell.y, cell.x, x_exit) & 1) == 1;
            let up = select(forward.y, forward.x, x_exit);
            var leaves_tile = false;
            if !TILE_POW2 {
                let tile_end = tile + size;
                let f = select(face.y, face.x, x_exit);
                let edge = select(select(tile.y, tile_end.y, up), select(tile.x, tile_end.x, up), x_exit);
                leaves_tile = f == edge;
            }
            if odd == up || leaves_tile {
                level = min(level + 1, top);
            }
        }
    }
    if solve {
        t += first_root(quad.x, quad.y, quad.z, quad.w);
    }
    r.uv = uv0 + shift * t;
    r.depth = t;
    r.samples = samples;
    return r;
}

// The first τ in [0, tmax] where aτ² + bτ + c reaches 0, given that it does (trace_exact's
// test): 0 if c >= 0 already. With c < 0 the roots have opposite signs when a > 0 and, where
// trace_exact found one, are both positive when a < 0, so the first crossing is the smaller
// non-negative root. Clamped, since rounding may put it a hair outside the cell.
fn first_root(a: f32, b: f32, c: f32, tmax: f32) -> f32 {
    if c >= 0.0 {
        return 0.0;
    }
    var root: f32;
    if abs(a) < 1e-7 * (abs(b) + abs(c)) {
        // Linear: f(tmax) >= 0 > f(0), so b > 0.
        root = -c / b;
    } else {
        // The numerically stable pair of roots (Numerical Recipes §5.6).
        let disc = max(b * b - 4.0 * a * c, 0.0);
        let qq = -0.5 * (b + select(-1.0, 1.0, b >= 0.0) * sqrt(disc));
        let r1 = qq / a;
        let r2 = select(1e30, c / qq, qq != 0.0);
        let rlo = min(r1, r2);
        root = select(max(r1, r2), rlo, rlo >= 0.0);
    }
    return clamp(root, 0.0, tmax);
}

// The first t in [0, t_max] at which uv0 + shift·t lies in [inset, uv_scale - inset] (t_max if
// it never does before): the slabs' entry, per axis.
fn square_entry(uv0: vec2<f32>, shift: vec2<f32>, inset: vec2<f32>, t_max: f32) -> f32 {
    var t = 0.0;
    for (var i = 0; i < 2; i++) {
        if abs(shift[i]) > 1e-20 {
            let a = (inset[i] - uv0[i]) / shift[i];
            let b = (globals.uv_scale[i] - inset[i] - uv0[i]) / shift[i];
            t = max(t, min(a, b));
        }
    }
    return min(t, t_max);
}
