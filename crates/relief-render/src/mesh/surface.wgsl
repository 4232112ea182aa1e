// relief's surface shader: the tutorial's tangent-space normal mapping and parallax mapping, with
// the places where the tutorial is loose made exact.
//
// Spaces: the vertex shader moves everything to *view space* (camera at the origin). The fragment
// shader builds the tangent frame there and uses its transpose to move the eye and light vectors
// into *tangent space*, where the normal map lives and where lighting is done, as in the tutorial.
//
// The fragment shader: decode the maps at the traced texture coordinate, light in tangent
// space, and the debug views.
// #import bindings vertex height_field exact parallax shadows ao object_shadows lighting triplanar

// The height reads the shadow rays of every light (and --ao's horizons) take at this point, as
// the lit shading would take them (0 with neither): the `steps` view and `relief bench` count
// them with the view ray's, since they are as much of the cost.
fn shadow_reads(uv: vec2<f32>, depth: f32, view_to_tangent: mat3x3<f32>, view_pos: vec3<f32>, dx: vec2<f32>, dy: vec2<f32>) -> u32 {
    var reads = 0u;
    if TECHNIQUE < TECH_PARALLAX {
        return reads;
    }
    if AO {
        reads += ambient_occlusion(uv).reads;
    }
    if SHADOWS == SHADOW_OFF {
        return reads;
    }
    for (var i = 0u; i < min(globals.light_count, MAX_LIGHTS); i++) {
        let light = globals.lights[i];
        let to_light = light.position.xyz - view_pos * light.position.w;
        let l = normalize(view_to_tangent * to_light);
        reads += light_visibility(uv, depth, l, light_radius(light, to_light), dx, dy).reads;
    }
    return reads;
}

// Heat colour for a count: blue (few) → green → yellow → red (64 or more).
fn heat(x: f32) -> vec3<f32> {
    let t = clamp(x, 0.0, 1.0);
    return clamp(vec3<f32>(4.0 * t - 2.0, 2.0 - abs(4.0 * t - 2.0), 2.0 - 4.0 * t), vec3<f32>(0.0), vec3<f32>(1.0));
}

struct Shaded {
    color: vec4<f32>,
    // Clip-space depth of the traced point (for --depth-offset).
    depth: f32,
}

fn shade(in: VertexOut, front: bool) -> Shaded {
    var out: Shaded;
    out.depth = in.clip.z;
    // Full resolution for whatever reads the pyramid, until `exact` picks its field.
    use_field(0u);
    // Gradients once, in uniform control flow, before any branch or loop.
    let dx = dpdx(in.uv);
    let dy = dpdy(in.uv);
    let dx1 = dpdx(in.uv1);
    let dy1 = dpdy(in.uv1);
    let dpx = dpdx(in.view_pos);
    let dpy = dpdy(in.view_pos);
    var tp: Triplanar;
    var n_obj = normalize(in.obj_normal);
    if !front {
        n_obj = -n_obj;
    }
    if TRIPLANAR {
        tp = triplanar_setup(in.obj_pos, n_obj);
    }

    // The interpolated, unnormalised frame (MikkTSpace's per-fragment bitangent).
    var n_i = in.normal;
    if !front {
        n_i = -n_i;
    }
    let t_i = in.tangent.xyz;
    let b_i = in.tangent.w * cross(n_i, t_i);

    // An orthonormal copy of the frame: only for an orthonormal matrix is the transpose the
    // inverse, so only then does `transpose(tangent_to_view)` move vectors into tangent space.
    let n = normalize(n_i);
    var t = t_i - n * dot(n, t_i);
    if dot(t, t) < 1e-12 {
        t = select(vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(1.0, 0.0, 0.0), abs(n.x) < 0.9);
        t = t - n * dot(n, t);
    }
    t = normalize(t);
    let b = sign_or_one(in.tangent.w) * cross(n, t);
    let tangent_to_view = mat3x3<f32>(t, b, n);
    let view_to_tangent = transpose(tangent_to_view);

    let eye_ts = normalize(view_to_tangent * to_eye(in.view_pos));

    let nm = mat3x3<f32>(globals.normal_matrix[0].xyz, globals.normal_matrix[1].xyz, globals.normal_matrix[2].xyz);
    let hsize = vec2<f32>(textureDimensions(height_map, 0));
    traced_lod = footprint_level(max(length(dx * hsize), length(dy * hsize)));
    var tr: Trace;
    tr.uv = in.uv;
    tr.depth = 0.0;
    tr.samples = 0u;
    // The eye in object space (for triplanar parallax): the normal matrix's transpose is the
    // inverse of the model-view's linear part, which carries directions back.
    let eye_obj = normalize(transpose(nm) * to_eye(in.view_pos));
    if TRIPLANAR {
        // Each plane traced in its own tangent frame (triplanar.wgsl).
        let r = tri_trace(&tp, n_obj, eye_obj);
        tr.depth = r.depth;
        tr.samples = r.samples;
    } else {
        tr = faded_trace(in.uv, eye_ts, dx, dy);
    }
    let uv = tr.uv;
    // The mesh's [0, 1] UV range, tiled: [0, uv_scale].
    if SILHOUETTE && (any(uv < vec2<f32>(0.0)) || any(uv > globals.uv_scale)) {
        discard;
    }

    // The traced point lies on this pixel's view ray, `depth · scale` UV units below the polygon:
    // `depth · scale · k / v.z` further along the ray, with k the world size of one UV unit
    // (from the screen-space Jacobian: sqrt of world area over UV area).
    let uv_area = abs(dx.x * dy.y - dx.y * dy.x);
    let world_area = length(cross(dpx, dpy));
    let k = sqrt(world_area / max(uv_area, 1e-20));
    let along = tr.depth * globals.params.x * k / max(eye_ts.z, 1e-3);
    var hit_view = in.view_pos - to_eye(in.view_pos) * along;
    if TRIPLANAR {
        // A repeat is 1 / mapping.x object units: the depth below the surface in object space,
        // along the eye ray there, back to view space by the model-view.
        let mv = mat3x3<f32>(globals.model_view[0].xyz, globals.model_view[1].xyz, globals.model_view[2].xyz);
        let along_obj = tr.depth * globals.params.x / max(globals.mapping.x, 1e-6)
            / max(dot(eye_obj, n_obj), 1e-3);
        hit_view = in.view_pos - mv * (eye_obj * along_obj);
    }
    let hit_clip = globals.projection * vec4<f32>(hit_view, 1.0);
    out.depth = clamp(hit_clip.z / hit_clip.w, 0.0, 1.0);

    // The shading normal in tangent space.
    var n_ts = vec3<f32>(0.0, 0.0, 1.0);
    // Length of the mean normal over the texel footprint (alpha of the normal map's mips): 1
    // where the footprint is flat, smaller where its normals disagree.
    var normal_length = 1.0;
    if TECHNIQUE != TECH_FLAT && TRIPLANAR {
        // Blended over the planes in object space, then into this frame.
        let blended = tri_normal(tp, n_obj);
        n_ts = view_to_tangent * normalize(nm * blended.xyz);
        normal_length = clamp(blended.w, 1e-3, 1.0);
    } else if TECHNIQUE != TECH_FLAT {
        // The map was decoded from `rgb * 2 - 1` on the CPU (with the Y convention applied) and
        // stored as floats, so it is read back as the vector itself (or rebuilt from a BC5
        // file's X and Y: normal_texel).
        let texel = normal_texel(textureSampleGrad(normal_map, material_sampler, uv, dx, dy));
        let m = texel.xyz;
        normal_length = clamp(texel.w, 1e-3, 1.0);
        // Build it as MikkTSpace does, from the unnormalised frame, then express it in the
        // orthonormal frame (a change of basis only: the lighting below is unchanged by it).
        let nv = normalize(m.x * t_i + m.y * b_i + m.z * n_i);
        n_ts = view_to_tangent * nv;
    }

    var base: vec4<f32>;
    if ALBEDO_UV1 {
        // Its own set, shifted by the parallax offset found in the height / normal map's set,
        // carried over by the local Jacobian between the two sets: screen-space derivatives
        // give [dx1 dy1] = J [dx dy], so J = [dx1 dy1] [dx dy]^-1. It is exact where one set is
        // an affine function of the other (one TEXCOORD under two KHR_texture_transforms:
        // scaled, rotated or mirrored), and the first-order map between unrelated sets.
        let det = dx.x * dy.y - dx.y * dy.x;
        var offset1 = uv - in.uv;
        if abs(det) > 1e-30 {
            let inv = mat2x2<f32>(vec2<f32>(dy.y, -dx.y), vec2<f32>(-dy.x, dx.x)) * (1.0 / det);
            offset1 = (mat2x2<f32>(dx1, dy1) * inv) * offset1;
        }
        base = textureSampleGrad(albedo_map, material_sampler, in.uv1 + offset1, dx1, dy1);
    } else {
        base = map_sample(albedo_map, uv, dx, dy, tp);
    }
    // The vertex colour multiplies the base colour and its alpha (glTF 2.0 §3.7.2.1); the
    // alpha, read at the traced texture coordinate, cuts or blends (ALPHA_MODE). Before the
    // debug views, so that they show a cut-out surface as it is drawn.
    base *= in.color;
    let albedo = base.rgb;
    if ALPHA_MODE == ALPHA_MASK && base.a < globals.pbr.z {
        discard;
    }

    switch DEBUG_VIEW {
        case DEBUG_NORMALS: {
            out.color = vec4<f32>(srgb_to_linear(normalize(tangent_to_view * n_ts) * 0.5 + 0.5), 1.0);
            return out;
        }
        case DEBUG_TANGENTS: {
            out.color = vec4<f32>(srgb_to_linear(t * 0.5 + 0.5), 1.0);
            return out;
        }
        case DEBUG_BITANGENTS: {
            out.color = vec4<f32>(srgb_to_linear(b * 0.5 + 0.5), 1.0);
            return out;
        }
        case DEBUG_UV: {
            out.color = vec4<f32>(srgb_to_linear(vec3<f32>(fract(uv), 0.0)), 1.0);
            return out;
        }
        case DEBUG_HEIGHT: {
            out.color = vec4<f32>(srgb_to_linear(vec3<f32>(height_at(uv, dx, dy))), 1.0);
            return out;
        }
        case DEBUG_STEPS: {
            let reads = tr.samples + shadow_reads(uv, tr.depth, view_to_tangent, hit_view, dx, dy);
            out.color = vec4<f32>(srgb_to_linear(heat(f32(reads) / 64.0)), 1.0);
            return out;
        }
        case DEBUG_DEPTH: {
            out.color = vec4<f32>(srgb_to_linear(vec3<f32>(1.0 - tr.depth)), 1.0);
            return out;
        }
        case DEBUG_HIT: {
            let reads = tr.samples + shadow_reads(uv, tr.depth, view_to_tangent, hit_view, dx, dy);
            out.color = vec4<f32>(uv, tr.depth, f32(reads));
            return out;
        }
        case DEBUG_RAY: {
            // trace()'s ray: the entry UV and the displacement per unit of depth.
            let ray_shift = vec2<f32>(-eye_ts.x, eye_ts.y) / max(eye_ts.z, 1e-3) * globals.params.x;
            out.color = vec4<f32>(in.uv, ray_shift);
            return out;
        }
        case DEBUG_LOD: {
            // The footprint's level `exact` traces (its fields blend between integers): blue
            // level 0, green 3, red 6 or coarser.
            let top = f32(max(globals.field_count, 1u) - 1u);
            out.color = vec4<f32>(srgb_to_linear(heat(clamp(traced_lod, 0.0, top) / 6.0)), 1.0);
            return out;
        }
        case DEBUG_LEVEL: {
            out.color = vec4<f32>(traced_lod, 0.0, 0.0, 0.0);
            return out;
        }
        case DEBUG_SHADOW: {
            var vis = 1.0;
            if globals.light_count > 0u {
                let light = globals.lights[0];
                let to_light = light.position.xyz - hit_view * light.position.w;
                let l = normalize(view_to_tangent * to_light);
                vis = light_visibility(uv, tr.depth, l, light_radius(light, to_light), dx, dy).light;
                if OBJECT_SHADOWS != OBJECT_SHADOWS_OFF {
                    vis *= object_shadow(0u, hit_view, light_radius(light, to_light), in.clip.xy);
                }
            }
            out.color = vec4<f32>(srgb_to_linear(vec3<f32>(vis)), 1.0);
            return out;
        }
        default: {}
    }

    let opacity = select(1.0, base.a, ALPHA_MODE == ALPHA_BLEND);
    if UNLIT {
        // KHR_materials_unlit: the base colour as it is; emission still adds.
        var unlit = albedo;
        if EMISSIVE {
            unlit += globals.emissive.rgb * map_sample(emissive_map, uv, dx, dy, tp).rgb;
        }
        out.color = vec4<f32>(unlit, opacity);
        return out;
    }
    var shininess = globals.params.y;
    var spec_strength = globals.params.z;
    // GGX: α = roughness² (Burley 2012), widened by Toksvig below as the Blinn-Phong exponent
    // its lobe matches, s = 2 / α² − 2 (Walter et al. 2007, §5.2); F0 from 0.04 (a dielectric)
    // to the albedo (a metal), whose diffuse part goes to nothing (glTF 2.0, Appendix B).
    var roughness = globals.pbr.x;
    var metallic = globals.pbr.y;
    if BRDF == BRDF_GGX {
        // At the traced texture coordinate, as the albedo and normal are read.
        roughness *= map_sample(roughness_map, uv, dx, dy, tp).r;
        metallic *= map_sample(metallic_map, uv, dx, dy, tp).r;
    }
    roughness = max(roughness, MIN_ROUGHNESS);
    var alpha = roughness * roughness;
    let f0 = mix(vec3<f32>(0.04), albedo, metallic);
    let diffuse_color = albedo * (1.0 - metallic);
    if BRDF == BRDF_GGX {
        shininess = 2.0 / (alpha * alpha) - 2.0;
    }
    if TOKSVIG {
        // Toksvig (2005), "Mipmapping normal maps": a mean normal of length |Na| < 1 means the
        // footprint's normals spread, so the lobe widens: s' = ft·s with
        // ft = |Na| / (|Na| + s(1 − |Na|)); (1 + s')/(1 + s) keeps the highlight's energy.
        // This removes the shimmer of distant normal-mapped surfaces.
        let ft = normal_length / (normal_length + shininess * (1.0 - normal_length));
        let s_eff = max(ft * shininess, 1.0);
        if BRDF == BRDF_GGX {
            // GGX's distribution is normalised: only the width changes, and only wider (the
            // exponent's floor of 1 above would narrow a lobe rougher than s = 1's).
            alpha = max(alpha, sqrt(2.0 / (ft * shininess + 2.0)));
        } else {
            spec_strength *= (1.0 + s_eff) / (1.0 + shininess);
        }
        shininess = s_eff;
    }
    // The ambient light, a uniform sky of radiance globals.ambient: it reflects its radiance
    // times the BRDF's directional albedo, the albedo for Lambert (Blinn-Phong's lobe is left
    // out of it, as the tutorial does) and under GGX the diffuse part's plus the lobe's
    // F0 · A + B (relief_core::brdf, at the widened α).
    var ambient_albedo = albedo;
    if BRDF == BRDF_GGX {
        let dfg = dfg_albedo(max(dot(n_ts, eye_ts), 0.0), sqrt(alpha));
        ambient_albedo = diffuse_color + spec_strength * (f0 * dfg.x + dfg.y);
    }
    var ao = 1.0;
    if AO && TECHNIQUE >= TECH_PARALLAX {
        ao *= ambient_occlusion(uv).light;
    }
    if OCCLUSION_MAP {
        // At the traced texture coordinate, as the albedo and normal are read.
        ao *= map_sample(occlusion_map, uv, dx, dy, tp).r;
    }
    var color = globals.ambient.rgb * ambient_albedo * ao;
    if ENV {
        // Image-based lighting, the split sum (Karis 2013): the diffuse part lit by the
        // environment's irradiance (its Lambert radiance irradiance / π, relief's convention for
        // the uniform sky above), the lobe by the prefiltered environment along the reflected
        // ray times its directional albedo F0 · A + B. Blinn-Phong's lobe takes a dielectric's
        // F0 at the GGX roughness of the same width (Walter et al. 2007, §5.2). The height
        // field's and the map's occlusion dim the diffuse part; the specular part by the
        // specular occlusion they imply.
        let n_view = normalize(tangent_to_view * n_ts);
        let v_view = to_eye(in.view_pos);
        let nv = max(dot(n_view, v_view), 0.0);
        let r_view = reflect(-v_view, n_view);
        var r_p = sqrt(alpha);
        var spec_f0 = f0;
        var diffuse_part = diffuse_color;
        if BRDF != BRDF_GGX {
            r_p = pow(2.0 / (shininess + 2.0), 0.25);
            spec_f0 = vec3<f32>(0.04);
            diffuse_part = albedo;
        }
        let dfg = dfg_albedo(nv, r_p);
        let diffuse_env = diffuse_part * env_irradiance(n_view) / PI * ao;
        let specular_env = spec_strength * env_specular(r_view, r_p) * (spec_f0 * dfg.x + dfg.y)
            * specular_occlusion(nv, ao, r_p);
        color = diffuse_env + specular_env;
    }
    for (var i = 0u; i < min(globals.light_count, MAX_LIGHTS); i++) {
        let light = globals.lights[i];
        // Homogeneous, so one expression serves both kinds: w = 0 leaves the direction alone
        // and removes the fall-off below. From the traced point, not the polygon's: a point
        // light near deep relief is seen from the point shaded (direction, fall-off, a sphere
        // light's angle and the shadow ray's start all agree there).
        let to_light = light.position.xyz - hit_view * light.position.w;
        let d2 = dot(to_light, to_light) * light.position.w;
        let l = normalize(view_to_tangent * to_light);
        if l.z <= 0.0 {
            // Behind the polygon: the geometric surface shadows it whatever the normal map says.
            continue;
        }
        let diffuse = max(dot(n_ts, l), 0.0);
        // Blinn-Phong (Blinn 1977): the half vector between light and eye.
        let h = normalize(l + eye_ts);
        var reflected: vec3<f32>;
        if BRDF == BRDF_GGX {
            // π f_s N·L + diffuse N·L: the Lambert term keeps Blinn-Phong's albedo · N·L (π
            // folded into the light's intensity), so the specular lobe takes the same π.
            reflected = (diffuse_color + spec_strength * PI * ggx_specular(n_ts, l, eye_ts, h, alpha, f0)) * diffuse;
        } else {
            var specular = 0.0;
            if diffuse > 0.0 {
                specular = pow(max(dot(n_ts, h), 0.0), shininess);
            }
            reflected = albedo * diffuse + spec_strength * specular;
        }
        // Intensity over (1 + d²): inverse-square fall-off without the singularity at d = 0
        // (d = 0 for a directional light); a glTF light's over d², its range and spot cone.
        var attenuation = light_falloff(light, to_light, d2);
        if SHADOWS != SHADOW_OFF && TECHNIQUE >= TECH_PARALLAX {
            attenuation *= light_visibility(uv, tr.depth, l, light_radius(light, to_light), dx, dy).light;
        }
        if OBJECT_SHADOWS != OBJECT_SHADOWS_OFF {
            // At the traced point: an object's shadow falls into the relief's hollows.
            attenuation *= object_shadow(i, hit_view, light_radius(light, to_light), in.clip.xy);
        }
        color += light.color.rgb * attenuation * reflected;
    }
    if EMISSIVE {
        // Emitted radiance, at the traced texture coordinate as the albedo is read (glTF 2.0
        // §3.9.4: factor × texture); no light, shadow or occlusion changes it.
        color += globals.emissive.rgb * map_sample(emissive_map, uv, dx, dy, tp).rgb;
    }
    out.color = vec4<f32>(color, opacity);
    return out;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return shade(in, front).color;
}

struct DepthOut {
    @location(0) color: vec4<f32>,
    @builtin(frag_depth) depth: f32,
}

// --depth-offset: the same shading, and the depth of the traced point, so that parallax surfaces
// intersect other geometry where the relief says, not where the polygon is.
@fragment
fn fs_depth(in: VertexOut, @builtin(front_facing) front: bool) -> DepthOut {
    let s = shade(in, front);
    var out: DepthOut;
    out.color = s.color;
    out.depth = s.depth;
    return out;
}

fn sign_or_one(x: f32) -> f32 {
    return select(1.0, -1.0, x < 0.0);
}
