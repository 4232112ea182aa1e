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
        return trace_exact_lod(uv0, shift, dx, dy);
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

// trace(), faded out where the largest offset is under a texel at the sampled mip level: there
// it cannot be seen, only alias (and it costs the whole march). `exact` is never faded: it is
// the field's own surface at any footprint.
fn faded_trace(uv0: vec2<f32>, v: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>) -> Trace {
    let hsize = vec2<f32>(textureDimensions(height_map, 0));
    let footprint = max(length(dx * hsize), length(dy * hsize));
    let lod = max(log2(max(footprint, 1e-8)), 0.0);
    let max_shift = length(vec2<f32>(v.x, v.y) / max(v.z, 1e-3)) * globals.params.x;
    let fade = clamp(max_shift * max(hsize.x, hsize.y) / exp2(lod) - 1.0, 0.0, 1.0);
    var tr: Trace;
    tr.uv = uv0;
    tr.depth = 0.0;
    tr.samples = 0u;
    if fade > 0.0 || TECHNIQUE == TECH_EXACT {
        tr = trace(uv0, v, dx, dy);
        if TECHNIQUE != TECH_EXACT {
            tr.uv = mix(uv0, tr.uv, fade);
            tr.depth = tr.depth * fade;
        }
    }
    return tr;
}

// The footprint's level that `exact` traced at the pixel (trace_exact_lod; the bias applied, not
// yet clamped to the fields there are): the `lod` and `level` debug views show it.
var<private> traced_lod: f32;

// The level `exact` traces at a footprint of `footprint` texels per pixel (the larger axis's,
// as the isotropic height sampler takes it: a sharper level would alias across the other axis's
// texels it skips): the nearest mip level, the one a trilinear sample of these gradients weighs
// most (log2 rounded: half a level up, then floored), plus --lod-bias. Half a level coarser than
// flooring, on average, it cost `exact` 18 % less on lavapipe (4096² maps, 640×360).
fn footprint_level(footprint: f32) -> f32 {
    return log2(max(footprint, 1e-8)) + 0.5 + globals.lod_bias;
}

// `exact` at the pixel's footprint (relief_core::field): the bilinear field of the level
// footprint_level picks, traced exactly; over the top `globals.lod_blend` of each octave the next level's trace is blended in, so a ramp
// of footprints shows no step. Magnified pixels trace level 0, the full-resolution field. The
// shadows and the occlusion that follow read the field that weighs more.
fn trace_exact_lod(uv0: vec2<f32>, shift: vec2<f32>, dx: vec2<f32>, dy: vec2<f32>) -> Trace {
    let hsize = globals.material.zw;
    let footprint = max(length(dx * hsize), length(dy * hsize));
    let lod = footprint_level(footprint);
    traced_lod = lod;
    // relief_core::field::level_weight, in the same f32 steps.
    let top = f32(max(globals.field_count, 1u) - 1u);
    let l = clamp(lod, 0.0, top);
    let base = floor(l);
    let level = u32(base);
    var w = clamp((l - base - (1.0 - globals.lod_blend)) / globals.lod_blend, 0.0, 1.0);
    if level + 1u >= globals.field_count {
        w = 0.0;
    }
    // Traced from the first tile, then moved back: trace_exact's boundary nudge is a few f32
    // ulps of texel coordinates in the thousands, and tiled UVs (--uv-scale 64 on a 4096² map:
    // coordinates in the hundreds of thousands) would outgrow it.
    let tile = floor(uv0);
    use_field(level);
    var r = trace_exact(uv0 - tile, shift, 0.0, no_horizon());
    if w > 0.0 {
        use_field(level + 1u);
        let r2 = trace_exact(uv0 - tile, shift, 0.0, no_horizon());
        r.uv = mix(r.uv, r2.uv, w);
        r.depth = mix(r.depth, r2.depth, w);
        r.samples += r2.samples;
        if w < 0.5 {
            use_field(level);
        }
    }
    r.uv += tile;
    return r;
}
