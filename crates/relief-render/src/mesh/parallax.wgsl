// The parallax marches along the eye vector in tangent space: offset parallax (Kaneko et al.
// 2001, with Welsh 2004's offset limiting), steep parallax (McGuire & McGuire 2005), parallax
// occlusion mapping (Tatarchuk 2006), relief mapping's binary refinement (Policarpo et al. 2005),
// and the hand-over to the exact tracer.
// #import bindings height_field exact

// Parallax along the tangent-space eye vector `v` (unit, v.z > 0). In tangent space +x is +u and
// +y is *image up*, i.e. -v in texture coordinates, hence the sign flip on y below. A ray that
// descends by depth 1 (the full height scale) moves `shift` in texture coordinates.
fn trace(uv0: vec2<f32>, v: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>) -> Trace {
    var t: Trace;
    t.uv = uv0;
    t.depth = 0.0;
    t.samples = 0u;
    let scale = globals.params.x;
    let tech = TECHNIQUE;
    if scale <= 0.0 || tech < TECH_PARALLAX {
        return t;
    }
    let vz = max(v.z, 1e-3);
    let dir = vec2<f32>(-v.x, v.y);
    if tech == TECH_PARALLAX {
        // The tutorial's single step (Kaneko et al. 2001): offset by the depth read at the entry
        // point. Offset limiting (Welsh 2004) drops the 1/v.z so grazing views cannot swim away.
        let depth = 1.0 - height_at(uv0, dx, dy);
        t.samples = 1u;
        var shift = dir * scale * depth;
        if !OFFSET_LIMIT {
            shift = shift / vz;
        }
        t.uv = uv0 + shift;
        t.depth = depth;
        return t;
    }
    let shift = dir / vz * scale;
    if tech == TECH_EXACT {
        // Traced from the first tile, then moved back: trace_exact's boundary nudge is a few
        // f32 ulps of texel coordinates in the thousands, and tiled UVs (--uv-scale 64 on a
        // 4096² map: coordinates in the hundreds of thousands) would outgrow it.
        let base = floor(uv0);
        var r = trace_exact(uv0 - base, shift, 0.0, no_horizon());
        r.uv += base;
        return r;
    }
    // Steep parallax (McGuire & McGuire 2005): march equal depth layers, more when grazing.
    let n_layers = mix(f32(globals.layers_max), f32(globals.layers_min), clamp(v.z, 0.0, 1.0));
    let layers = max(1.0, round(n_layers));
    let layer_depth = 1.0 / layers;
    let step_uv = shift * layer_depth;
    var uv = uv0;
    var depth = 0.0;
    var map_depth = 1.0 - height_at(uv, dx, dy);
    var samples = 1u;
    var prev_uv = uv;
    var prev_gap = map_depth; // map depth minus ray depth, > 0 while above the surface
    for (var i = 0u; i < 256u; i++) {
        if depth >= map_depth || f32(i) >= layers {
            break;
        }
        prev_uv = uv;
        prev_gap = map_depth - depth;
        uv += step_uv;
        depth += layer_depth;
        map_depth = 1.0 - height_at(uv, dx, dy);
        samples++;
    }
    if tech == TECH_POM {
        // Parallax occlusion mapping (Tatarchuk 2006, as in LearnOpenGL): intersect the segment
        // between the last two layers with the linearly interpolated height.
        let gap = map_depth - depth; // <= 0 below the surface
        let w = clamp(gap / (gap - prev_gap), 0.0, 1.0);
        uv = mix(uv, prev_uv, w);
        depth = depth - w * layer_depth;
    } else if tech == TECH_RELIEF {
        // Relief mapping (Policarpo et al. 2005): binary search between the last two layers.
        var lo_uv = prev_uv;
        var hi_uv = uv;
        var lo_d = depth - layer_depth;
        var hi_d = depth;
        for (var k = 0u; k < globals.refine_steps; k++) {
            let mid_uv = 0.5 * (lo_uv + hi_uv);
            let mid_d = 0.5 * (lo_d + hi_d);
            let md = 1.0 - height_at(mid_uv, dx, dy);
            samples++;
            if mid_d >= md {
                hi_uv = mid_uv;
                hi_d = mid_d;
            } else {
                lo_uv = mid_uv;
                lo_d = mid_d;
            }
        }
        uv = 0.5 * (lo_uv + hi_uv);
        depth = 0.5 * (lo_d + hi_d);
    }
    t.uv = uv;
    t.depth = depth;
    t.samples = samples;
    return t;
}
