// Self-shadowing of the height field: rays toward each light from the traced point (soft, after
// Tatarchuk; exact through the pyramid), and penumbrae of a light disc cut into vertical strips.
// #import bindings height_field exact

// Soft self-shadowing (Tatarchuk 2006): march from the hit toward the light through the height
// field; the light is attenuated by the highest occluder above the ray, weighted toward the hit.
fn self_shadow(uv: vec2<f32>, depth: f32, l: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>) -> Visibility {
    if depth <= 0.0 || l.z <= 0.0 {
        return Visibility(1.0, 0u);
    }
    let scale = globals.params.x;
    // Climbing by depth Δ toward the light moves Δ·scale·(l.x, l.y)/l.z in tangent space,
    // (+x, -y) in texture coordinates.
    let climb = vec2<f32>(l.x, -l.y) / max(l.z, 0.05) * scale;
    let n = 16.0;
    var occlusion = 0.0;
    var reads = 0u;
    for (var i = 1.0; i <= n; i += 1.0) {
        let up = depth * i / n;
        let ray_depth = depth - up;
        let at = uv + climb * up;
        if SILHOUETTE && (any(at < vec2<f32>(0.0)) || any(at > globals.uv_scale)) {
            // A non-tiling material ends at [0, 1] (tiled: [0, uv_scale]); the ray never comes
            // back into it.
            break;
        }
        let surface_depth = 1.0 - height_at(at, dx, dy);
        reads++;
        occlusion = max(occlusion, (ray_depth - surface_depth) * (1.0 - i / n));
    }
    return Visibility(1.0 - clamp(occlusion * globals.shadow_sharpness, 0.0, 1.0), reads);
}

// Exact self-shadowing: whether the light, from tangent-space direction l (l.z > 0), reaches the
// surface point shaded at `uv`: the bilinear field's point there (for `exact` its hit; for the
// other techniques, whose traced point lies off the surface by up to a layer and would shadow
// itself, the surface point whose texels they shade). The ray from the light enters the
// height field's box where the point's ray toward the light leaves it, at depth 0; trace_exact
// follows it down, and the point is lit when that ray's first hit is the point itself. So the
// shadow is exact for the same field as the view ray, with the same guarantee: no occluder is
// stepped over, however thin. relief_core::trace::lit is the f64 reference it is tested
// against.
//
// Under PENUMBRA the light is a disc of angular radius `radius` (radians) and the result is
// the share of it above the point's horizon toward the light, the highest elevation at which
// the field is seen from the point along the light's azimuth (horizon mapping, Max 1988, taken
// exactly from the bilinear field instead of from a precomputed table): `penumbra_share`.
fn exact_shadow(uv: vec2<f32>, l: vec3<f32>, light_radius: f32) -> Visibility {
    let depth = 1.0 - field_at(uv);
    if PENUMBRA {
        return penumbra_share(uv, depth, l, light_radius);
    }
    let scale = globals.params.x;
    let size = field.size;
    // Toward the light, rising by Δ moves Δ·climb in texture coordinates (as in self_shadow).
    let climb = vec2<f32>(l.x, -l.y) / max(l.z, 1e-3) * scale;
    let s = light_ray(uv, depth, climb, no_horizon());
    // The light ray's length per unit depth in texels: its run across the map and its drop.
    let per_depth = length(vec3<f32>(climb * size, scale * size.x));
    let lit = (depth - s.depth) * per_depth <= SHADOW_TOLERANCE;
    // The reads: the walk's, and field_at's.
    return Visibility(select(0.0, 1.0, lit), s.samples + 1u);
}

// The trace from where the point's ray toward the light (`climb` per unit of depth risen)
// leaves the height field's box down to the point at `depth`: a first hit, or with `hz.on` a
// horizon walk.
fn light_ray(uv: vec2<f32>, depth: f32, climb: vec2<f32>, hz: Horizon) -> Trace {
    return light_ray_from(uv, depth, climb, 0.0, hz);
}

// light_ray, the ray starting at depth t_start (>= 0) rather than where it leaves the box.
fn light_ray_from(uv: vec2<f32>, depth: f32, climb: vec2<f32>, t_start: f32, hz: Horizon) -> Trace {
    let top = uv + climb * depth;
    if SILHOUETTE {
        // A non-tiling material has nothing outside [0, 1] ([0, uv_scale] tiled): the light's
        // ray starts where it enters that box (the point is inside it, or the pixel was discarded), inset by half
        // a texel, since the bilinear field's outer half-texel blends in the far edge's texels.
        let inset = 0.5 / field.size;
        // The entry into [0, uv_scale] found where it lies, the walk from the first tile (the
        // shadow needs only its depth; see trace()).
        let t0 = max(square_entry(top, -climb, inset, depth), t_start);
        return trace_exact(top - floor(top), -climb, t0, hz);
    }
    // The map tiles: starting in the first tile keeps texel coordinates small.
    return trace_exact(top - floor(top), -climb, t_start, hz);
}

// The visible share of a disc light of angular radius `light_radius` centred on tangent-space
// direction l, from the surface point at uv, depth. The disc is cut into
// `globals.penumbra_planes` vertical strips of equal width; each is seen past the horizon in
// the vertical plane through its middle, and its visible share is its part above that horizon
// (with one strip: the share of the disc above a chord). Only the field above the ray through
// a strip's lowest point can hide any of it, so trace_exact walks that ray (Horizon) and stops
// early once the horizon passes the strip's top. Its reference is
// relief_core::trace::light_fraction_planes; one plane alone is horizon mapping's usual
// approximation, which lets an occluder's corner cast the penumbra of an edge.
fn penumbra_share(uv: vec2<f32>, depth: f32, l: vec3<f32>, light_radius: f32) -> Visibility {
    // A light of no size in a pipeline drawing penumbrae (for another light): a disc too small
    // to matter, 1e-5 rad, whose penumbra is the hard shadow's edge.
    let radius = max(light_radius, 1e-5);
    let scale = globals.params.x;
    let size = field.size;
    let ln = normalize(l);
    // The disc's horizontal axis (toward increasing azimuth); any for a light at the zenith.
    var across = vec3<f32>(1.0, 0.0, 0.0);
    if length(ln.xy) > 1e-6 {
        across = normalize(vec3<f32>(-ln.y, ln.x, 0.0));
    }
    let n = clamp(globals.penumbra_planes, 1u, MAX_PENUMBRA_PLANES);
    var share = 0.0;
    var reads = 1u;
    for (var i = 0u; i < n; i++) {
        // The strip's extent in disc radii, and the direction of its middle.
        let x0 = -1.0 + 2.0 * f32(i) / f32(n);
        let x1 = -1.0 + 2.0 * f32(i + 1u) / f32(n);
        let d = normalize(ln + across * tan(0.5 * (x0 + x1) * radius));
        let run = length(d.xy);
        let e = atan2(d.z, run);
        // Its lowest point, at its edge nearest the disc's centre line, kept above the
        // horizon, where a walk would never end; and the ray's rise per run there.
        let nearest = select(min(abs(x0), abs(x1)), 0.0, x0 < 0.0 && x1 > 0.0);
        let half_height = sqrt(1.0 - nearest * nearest);
        // How far the lowest point lies below the middle (angles are differenced as such, not
        // as elevations near 1 rad: a disc of 1e-5 rad would drown in their rounding).
        let drop = min(radius * half_height, e - MIN_HORIZON);
        let e_lo = e - drop;
        let k = tan(e_lo);
        let azimuth = select(vec2<f32>(1.0, 0.0), vec2<f32>(d.x, -d.y) / run, run > 1e-6);
        let climb = azimuth * (scale / k);
        // f / u = tan(ε) / k - 1 for a point seen at elevation ε (trace_exact's ratio): at the
        // top, tan(e_hi) / tan(e_lo) - 1 = sin(e_hi - e_lo) / (cos(e_hi) sin(e_lo)).
        var stop = 3e38;
        let e_hi = e + radius * half_height;
        if e_hi < 1.5697963 {
            stop = sin(radius * half_height + drop) / (cos(e_hi) * sin(e_lo));
        }
        let hz = Horizon(true, depth, horizon_gap(climb * size, scale * size.x), stop);
        let s = light_ray(uv, depth, climb, hz);
        reads += s.samples;
        // The horizon's elevation against the strip's middle, in disc radii: its height above
        // the lowest point, atan(k (1 + ratio)) - atan(k), less the drop.
        let rise = atan(k * s.ratio / (1.0 + k * k * (1.0 + s.ratio)));
        // Its part above that horizon (one strip: the disc above a chord; h = -1: all of it).
        share += strip_share_above((rise - drop) / radius, x0, x1);
    }
    return Visibility(share, reads);
}

// ∫₀ˣ √(1 − s²) ds: the area under a unit circle's upper half from 0 to x.
fn circle_area_to(x: f32) -> f32 {
    let c = clamp(x, -1.0, 1.0);
    return 0.5 * (c * sqrt(max(1.0 - c * c, 0.0)) + asin(c));
}

// The share of a unit disc's area in the strip x0 <= x <= x1 above the chord at height h:
// above a chord at h >= 0, the strip's part of the cap over |x| < √(1 − h²); below the centre,
// the strip's area less its mirror image's part above −h. relief_core::trace::strip_share_above.
fn strip_share_above(h_in: f32, x0: f32, x1: f32) -> f32 {
    let h = clamp(h_in, -1.0, 1.0);
    let g = abs(h);
    var above = 0.0;
    if g < 1.0 {
        let w = sqrt(1.0 - g * g);
        let a = max(x0, -w);
        let b = min(x1, w);
        if b > a {
            above = circle_area_to(b) - circle_area_to(a) - g * (b - a);
        }
    }
    var area = above;
    if h < 0.0 {
        area = 2.0 * (circle_area_to(x1) - circle_area_to(x0)) - above;
    }
    return area / PI;
}

// How much depth before the shaded point the horizon walk leaves out, for a walk whose ray runs
// `run` texels per unit of depth, a unit of depth being `depth_texels` texels: the stretch
// within SHADOW_TOLERANCE of the point along the ray. At the point f / u is 0 / 0 (unbounded in
// f32 a hair before it), and past the tolerance the hard shadow does not look either, so the
// penumbra and the hard shadow judge the point's own surface alike (a sliver of slope just
// behind a crest is lit in both). relief_core::trace::horizon_gap, whose comment has the
// measurements behind it.
fn horizon_gap(run: vec2<f32>, depth_texels: f32) -> f32 {
    return SHADOW_TOLERANCE / length(vec3<f32>(run, depth_texels));
}

// How much of a light reaches a point, and the height reads it took to find out (what the
// `steps` view and `relief bench` count besides the view ray's).
struct Visibility {
    light: f32,
    reads: u32,
}

// How much of a light from tangent-space direction l reaches the traced point, by the shadow
// mode drawn: 1 without shadows, and 0 from behind the polygon.
fn light_visibility(uv: vec2<f32>, depth: f32, l: vec3<f32>, radius: f32, dx: vec2<f32>, dy: vec2<f32>) -> Visibility {
    if l.z <= 0.0 {
        return Visibility(0.0, 0u);
    }
    if TECHNIQUE < TECH_PARALLAX || SHADOWS == SHADOW_OFF {
        return Visibility(1.0, 0u);
    }
    if SHADOWS == SHADOW_EXACT {
        return exact_shadow(uv, l, radius);
    }
    return self_shadow(uv, depth, l, dx, dy);
}
