//! Hit accuracy against the CPU reference tracer: render the traced UV of every pixel into a float
//! target, trace the same rays in f64 on the CPU, and measure the distance in texels.

use crate::error::Result;
use crate::gpu::Gpu;
use crate::offscreen::read_texture;
use crate::scene::{DebugView, Scene};
use glam::{DMat4, DVec2, DVec3};
use relief_core::trace::Hit;
use relief_core::HeightMap;

/// Float target format of hit images.
pub const HIT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// Per pixel `(u, v, depth, samples)` as the GPU traced it; `None` where nothing was drawn.
pub struct HitImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Per pixel, row by row: the shader's four floats, `None` where nothing was drawn.
    pub pixels: Vec<Option<[f32; 4]>>,
}

/// Renders `scene` with the `hit` debug view into a float target (no MSAA: one ray per pixel
/// centre, the rays the CPU reference traces).
pub fn render_hits(gpu: &Gpu, scene: &Scene, width: u32, height: u32) -> Result<HitImage> {
    render_floats(gpu, scene, DebugView::Hit, width, height)
}

/// Renders `scene` with debug view `debug` into the float target of [`render_hits`], the
/// shader's output as it is (`shadow`: the first light's visibility in every channel).
pub fn render_floats(
    gpu: &Gpu,
    scene: &Scene,
    debug: DebugView,
    width: u32,
    height: u32,
) -> Result<HitImage> {
    if !gpu.renders_into(HIT_FORMAT) {
        return Err(crate::error::RenderError::NoFloatTarget {
            backend: format!("{:?}", gpu.backend()),
            format: HIT_FORMAT,
            what: "the accuracy harness (relief bench, --debug error)",
        });
    }
    render_floats_as(gpu, scene, debug, width, height, HIT_FORMAT)
}

/// The half-float target [`render_samples`] falls back to.
pub const SAMPLES_FALLBACK_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// As [`render_hits`] for the height reads per pixel alone (`relief bench --no-reference`): on
/// an adapter that cannot render into RGBA32F (wgpu's GL backend, a downlevel one) it renders
/// into [`SAMPLES_FALLBACK_FORMAT`], whose half floats hold every count up to 2048 exactly but
/// UVs only to about 1/2048 of the map, too coarse for hit errors: those need [`render_hits`].
pub fn render_samples(gpu: &Gpu, scene: &Scene, width: u32, height: u32) -> Result<HitImage> {
    if gpu.renders_into(HIT_FORMAT) || !gpu.renders_into(SAMPLES_FALLBACK_FORMAT) {
        return render_hits(gpu, scene, width, height);
    }
    render_floats_as(
        gpu,
        scene,
        DebugView::Hit,
        width,
        height,
        SAMPLES_FALLBACK_FORMAT,
    )
}

fn render_floats_as(
    gpu: &Gpu,
    scene: &Scene,
    debug: DebugView,
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
) -> Result<HitImage> {
    let (texture, mut renderer) =
        crate::offscreen::prepared_target(gpu, "float debug target", (width, height), format, 1)?;
    let view = texture.create_view(&Default::default());
    let mut shading = scene.shading;
    shading.debug = debug;
    let hit_scene = Scene {
        objects: scene.objects,
        camera: scene.camera,
        lights: scene.lights,
        environment: None,
        shading,
        clear: [BACKGROUND; 4],
        scissor: None,
        viewport: None,
    };
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
    renderer.render(&mut encoder, &view, &hit_scene);
    gpu.queue.submit([encoder.finish()]);
    let bytes = read_texture(gpu, &texture)?;
    let floats: Vec<f32> = if format == wgpu::TextureFormat::Rgba16Float {
        bytes
            .chunks_exact(2)
            .map(|h| relief_core::half::f16_to_f32(u16::from_le_bytes([h[0], h[1]])))
            .collect()
    } else {
        bytemuck::cast_slice::<u8, f32>(&bytes).to_vec()
    };
    let pixels = floats
        .chunks_exact(4)
        .map(|p| (p[0] != BACKGROUND as f32).then(|| [p[0], p[1], p[2], p[3]]))
        .collect();
    Ok(HitImage {
        width,
        height,
        pixels,
    })
}

/// What the float target is cleared to: no channel of a drawn pixel is ever this (a UV, a
/// depth, a count, a visibility), and binary16 holds it exactly (its most negative finite).
const BACKGROUND: f64 = -65504.0;

/// The CPU reference hits for the built-in quad drawn with identity model matrix by `scene`,
/// in the full-resolution field as `exact` stores it (the heights quantized to 16 bits,
/// [`relief_core::field::quantized`]).
pub fn reference_hits(
    scene: &Scene,
    height: &HeightMap,
    width_px: u32,
    height_px: u32,
) -> Vec<Option<Hit>> {
    relief_core::trace::rays_reference(
        &relief_core::field::quantized(height),
        &quad_rays_of(scene, (width_px, height_px)),
    )
}

/// The rays of [`reference_hits`].
fn quad_rays_of(scene: &Scene, (width_px, height_px): (u32, u32)) -> Vec<Option<(DVec2, DVec2)>> {
    let aspect = width_px as f32 / height_px as f32;
    let vp = scene.camera.projection(aspect) * scene.camera.view();
    relief_core::trace::quad_rays(
        DMat4::from_cols_array(&vp.to_cols_array().map(|x| x as f64)),
        (width_px, height_px),
        scene.shading.height_scale as f64,
        scene.shading.uv_scale.as_dvec2(),
    )
}

/// Per pixel, the footprint level `exact` traced ([`render_levels`]; `None`: nothing drawn).
pub type Levels = Vec<Option<f32>>;

/// The footprint level `exact` traced at each pixel of `scene` (the `level` debug view: bias
/// applied, before clamping), `None` where nothing is drawn.
pub fn render_levels(gpu: &Gpu, scene: &Scene, size: (u32, u32)) -> Result<Levels> {
    let img = render_floats(gpu, scene, DebugView::Level, size.0, size.1)?;
    Ok(img.pixels.iter().map(|p| p.map(|p| p[0])).collect())
}

/// The CPU reference of `exact` in `scene` as it traces: each pixel's ray through the fields of
/// its footprint level ([`relief_core::trace::trace_lod`]), with the levels read back from the
/// GPU ([`render_levels`]). Returns the hits and the levels.
pub fn footprint_reference(
    gpu: &Gpu,
    scene: &Scene,
    height: &HeightMap,
    size: (u32, u32),
    rays: ReferenceRays,
) -> Result<(Vec<Option<Hit>>, Levels)> {
    let lods = render_levels(gpu, scene, size)?;
    let fields = relief_core::field::exact_fields(height);
    let rays = match rays {
        ReferenceRays::Quad => quad_rays_of(scene, size),
        ReferenceRays::Shader => shader_rays(gpu, scene, size)?,
    };
    Ok((
        relief_core::trace::rays_reference_lod(&fields, &rays, &lods),
        lods,
    ))
}

/// The texel size of the field each pixel traced, in level-0 texels (`2^L`, L the finer of the
/// two levels at its footprint `lods`, [`relief_core::field::level_weight`]): hit errors divided
/// by it are in texels of that level.
pub fn level_texels(lods: &[Option<f32>], fields: usize) -> Vec<f64> {
    lods.iter()
        .map(|l| {
            let lod = l.unwrap_or(f32::NEG_INFINITY);
            (relief_core::field::level_weight(lod, fields).0 as f64).exp2()
        })
        .collect()
}

/// How often the GPU's visibility of `light` (a [`render_floats`] image of the `shadow` debug
/// view) agrees with the reference's, `relief_core::trace::lit` from the surface point shaded
/// at each pixel: per pixel, the UV shaded there (`None` where nothing is drawn). The reference's point is the bilinear field's at that UV, as the
/// shader's is. Returns the share of the pixels (those where the light is above the polygon)
/// that agree, and the share that the reference has in shadow. The built-in quad with identity
/// model matrix, as [`reference_hits`]; the light's direction is taken at the shaded point, as
/// the shader does. A soft shadow counts as lit above one half.
pub fn shadow_agreement(
    vis: &HitImage,
    points: &[Option<DVec2>],
    map: &HeightMap,
    light: &crate::scene::Light,
    height_scale: f64,
) -> (f64, f64) {
    let (mut n, mut same, mut dark) = (0u64, 0u64, 0u64);
    for (v, uv, depth, l, _) in shadow_pixels(vis, points, map, light, height_scale) {
        let climb = DVec2::new(l.x, -l.y) / l.z.max(1e-3) * height_scale;
        let lit = relief_core::trace::lit(map, uv, depth, climb, height_scale);
        n += 1;
        same += ((v > 0.5) == lit) as u64;
        dark += !lit as u64;
    }
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    (same as f64 / n as f64, dark as f64 / n as f64)
}

/// How far the GPU's penumbrae (a [`render_floats`] image of the `shadow` debug view under
/// exact shadows with a light size) are from the reference,
/// relief_core::trace::light_fraction_planes with the scene's `planes`, at the points of
/// [`shadow_agreement`]. The light's disc is as the shader takes it: a sphere light's angular
/// radius `asin(r / d)` from the shaded point, else half its angle (its own, or `light_angle`,
/// the scene's, in degrees).
pub fn penumbra_error(
    vis: &HitImage,
    points: &[Option<DVec2>],
    map: &HeightMap,
    light: &crate::scene::Light,
    height_scale: f64,
    light_angle: f32,
    planes: u32,
) -> PenumbraError {
    let planes = planes.clamp(1, crate::scene::MAX_PENUMBRA_PLANES);
    let reference = |uv, depth, l, radius| {
        relief_core::trace::light_fraction_planes(map, uv, depth, l, height_scale, radius, planes)
    };
    penumbra_against(
        vis,
        points,
        map,
        light,
        height_scale,
        light_angle,
        1,
        reference,
    )
}

/// As [`penumbra_error`], against the ground truth of a disc light rather than the horizon
/// approximation the shader and light_fraction_planes share: relief_core::trace::disc_light_fraction
/// with `rays` exact shadow rays per point, on every `stride`-th of the points (it costs
/// `rays` traces each). Its error is that of the approximation (a few vertical planes across
/// the disc: an occluder's corner casts the penumbra of a few edges), plus the rays' sampling.
#[allow(clippy::too_many_arguments)]
pub fn penumbra_disc_error(
    vis: &HitImage,
    points: &[Option<DVec2>],
    map: &HeightMap,
    light: &crate::scene::Light,
    height_scale: f64,
    light_angle: f32,
    stride: usize,
    rays: u32,
) -> PenumbraError {
    let reference = |uv, depth, l, radius| {
        relief_core::trace::disc_light_fraction(map, uv, depth, l, height_scale, radius, rays)
    };
    penumbra_against(
        vis,
        points,
        map,
        light,
        height_scale,
        light_angle,
        stride,
        reference,
    )
}

#[allow(clippy::too_many_arguments)]
fn penumbra_against(
    vis: &HitImage,
    points: &[Option<DVec2>],
    map: &HeightMap,
    light: &crate::scene::Light,
    height_scale: f64,
    light_angle: f32,
    stride: usize,
    reference: impl Fn(DVec2, f64, DVec3, f64) -> f64,
) -> PenumbraError {
    let mut errors = Vec::new();
    let mut partial = 0usize;
    let angle = light.angle.unwrap_or(light_angle);
    let angle = angle.clamp(0.0, crate::scene::MAX_LIGHT_ANGLE) as f64;
    let pixels = shadow_pixels(vis, points, map, light, height_scale);
    for (v, uv, depth, l, distance) in pixels.step_by(stride.max(1)) {
        let sphere = light.sphere_radius() as f64;
        let radius = if sphere > 0.0 {
            (sphere / distance).min(1.0).asin()
        } else {
            0.5 * angle.to_radians()
        };
        let want = reference(uv, depth, l, radius);
        // The debug view writes the value for display, pre-decoded for an sRGB target: encode
        // it back.
        let got = relief_core::material::linear_to_srgb(v as f32) as f64;
        errors.push((got - want).abs());
        partial += (want > 0.02 && want < 0.98) as usize;
    }
    let within = errors.iter().filter(|e| **e <= PENUMBRA_TOLERANCE).count();
    let n = errors.len().max(1) as f64;
    errors.sort_by(f64::total_cmp);
    PenumbraError {
        pixels: errors.len(),
        mean: errors.iter().sum::<f64>() / n,
        p99: errors
            .get((errors.len() as f64 * 0.99) as usize)
            .copied()
            .unwrap_or(0.0),
        partial: partial as f64 / n,
        within: within as f64 / n,
    }
}

/// The difference in visible share up to which [`PenumbraError::within`] counts a pixel as
/// agreeing with the reference.
pub const PENUMBRA_TOLERANCE: f64 = 0.02;

/// [`penumbra_error`]'s result: the visible share of the light, GPU against reference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PenumbraError {
    /// Pixels compared.
    pub pixels: usize,
    /// Mean and 99th percentile of the absolute difference.
    pub mean: f64,
    /// 99th percentile of the absolute difference.
    pub p99: f64,
    /// Share of the pixels the reference has in penumbra (between 2 % and 98 % lit).
    pub partial: f64,
    /// Share of the pixels within [`PENUMBRA_TOLERANCE`] of the reference.
    pub within: f64,
}

/// Per drawn pixel with the light above the polygon: the GPU's visibility, the shaded UV, the
/// bilinear field's depth there, the tangent-space direction toward the light and the distance
/// to it from the shaded point (infinite for a directional light), which lies `depth` of the
/// height scale below the polygon at that UV. The built-in quad with identity model matrix, as
/// [`reference_hits`].
fn shadow_pixels<'a>(
    vis: &'a HitImage,
    points: &'a [Option<DVec2>],
    map: &'a HeightMap,
    light: &'a crate::scene::Light,
    height_scale: f64,
) -> impl Iterator<Item = (f64, DVec2, f64, DVec3, f64)> + 'a {
    let size = DVec2::new(map.width as f64, map.height as f64);
    vis.pixels.iter().zip(points).filter_map(move |(v, at)| {
        let (Some(v), Some(uv)) = (v, at) else {
            return None;
        };
        // The quad: u = (x + 1) / 2, v = (z + 1) / 2; tangent frame (T, B, N) = (+X, -Z, +Y),
        // two world units per UV unit. The light is seen from the shaded point, `depth` of the
        // height scale below the polygon at `uv`, as the shader sees it.
        let depth = 1.0 - relief_core::trace::bilinear(map, *uv * size - 0.5);
        let p = DVec3::new(
            2.0 * uv.x - 1.0,
            -2.0 * depth * height_scale,
            2.0 * uv.y - 1.0,
        );
        let pos = light.position.as_dvec3();
        let to_light = if light.directional { pos } else { pos - p };
        let distance = if light.directional {
            f64::INFINITY
        } else {
            to_light.length()
        };
        let l = to_light.normalize();
        let l = DVec3::new(l.x, -l.z, l.y);
        (l.z > 0.0).then_some((v[0] as f64, *uv, depth, l, distance))
    })
}

/// The points [`shadow_agreement`] checks: each reference hit's UV, the end-to-end comparison
/// (a technique's hit error moves its shaded point).
pub fn reference_points(reference: &[Option<Hit>]) -> Vec<Option<DVec2>> {
    reference.iter().map(|r| r.map(|r| r.uv)).collect()
}

/// Error statistics in texels of the height map.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorStats {
    /// Pixels compared (drawn by the GPU and hit by the reference).
    pub pixels: usize,
    /// Mean hit error.
    pub mean: f64,
    /// 99th percentile of the hit error.
    pub p99: f64,
    /// Largest hit error.
    pub max: f64,
    /// Share of pixels more than one texel off.
    pub over_one: f64,
    /// Height samples per drawn pixel, as the shader counted them.
    pub mean_samples: f64,
    /// The most height samples a pixel took.
    pub max_samples: f64,
    /// The mean over [`GROUP`]-sized pixel blocks of the block's largest sample count
    /// ([`group_max_mean`]): what SIMD hardware pays, since a group of lanes shading a block
    /// together loops until its slowest lane is done.
    pub group_samples: f64,
}

/// The pixel block of [`ErrorStats::group_samples`]: 8×4, a 32-lane warp's worth of pixels.
/// (llvmpipe's groups are smaller, 4×2 with AVX2; the blocks a GPU shades together vary with
/// its rasteriser, so this is a model of divergence, not any one chip's.)
pub const GROUP: (u32, u32) = (8, 4);

/// The mean over `block`-sized tiles of a `width`×`height` image (row-major, `None` where
/// nothing was drawn; tiles with nothing drawn are left out) of the tile's largest value.
pub fn group_max_mean(values: &[Option<f32>], width: u32, height: u32, block: (u32, u32)) -> f64 {
    let (w, h) = (width as usize, height as usize);
    let (bw, bh) = (block.0.max(1) as usize, block.1.max(1) as usize);
    let (mut sum, mut tiles) = (0.0f64, 0usize);
    for ty in (0..h).step_by(bh) {
        for tx in (0..w).step_by(bw) {
            let max = (ty..(ty + bh).min(h))
                .flat_map(|y| (tx..(tx + bw).min(w)).map(move |x| y * w + x))
                .filter_map(|i| values.get(i).copied().flatten())
                .reduce(f32::max);
            if let Some(m) = max {
                sum += m as f64;
                tiles += 1;
            }
        }
    }
    if tiles == 0 {
        f64::NAN
    } else {
        sum / tiles as f64
    }
}

/// Compares GPU hits with reference hits; also returns the per-pixel error (NaN where not
/// compared) for heatmaps.
pub fn compare(
    gpu: &HitImage,
    reference: &[Option<Hit>],
    map: (u32, u32),
) -> (ErrorStats, Vec<f32>) {
    compare_in(gpu, reference, map, &[])
}

/// [`compare`] with each pixel's error divided by `texel[i]` (level-0 texels per texel of the
/// level it traced, [`level_texels`]; a missing one: 1), so that it is in texels of that level.
pub fn compare_in(
    gpu: &HitImage,
    reference: &[Option<Hit>],
    map: (u32, u32),
    texel: &[f64],
) -> (ErrorStats, Vec<f32>) {
    let size = DVec2::new(map.0 as f64, map.1 as f64);
    let mut errors = Vec::new();
    let mut per_pixel = vec![f32::NAN; gpu.pixels.len()];
    let (mut samples_sum, mut samples_max) = (0.0f64, 0.0f64);
    let mut drawn = 0usize;
    for (i, g) in gpu.pixels.iter().enumerate() {
        let Some(g) = g else { continue };
        drawn += 1;
        samples_sum += g[3] as f64;
        samples_max = samples_max.max(g[3] as f64);
        if let Some(Some(r)) = reference.get(i) {
            let e = ((DVec2::new(g[0] as f64, g[1] as f64) - r.uv) * size).length()
                / texel.get(i).copied().unwrap_or(1.0);
            per_pixel[i] = e as f32;
            errors.push(e);
        }
    }
    let mean_samples = samples_sum / drawn.max(1) as f64;
    let samples: Vec<Option<f32>> = gpu.pixels.iter().map(|p| p.map(|p| p[3])).collect();
    let group_samples = group_max_mean(&samples, gpu.width, gpu.height, GROUP);
    if errors.is_empty() {
        return (
            ErrorStats {
                mean: f64::NAN,
                p99: f64::NAN,
                max: f64::NAN,
                over_one: f64::NAN,
                mean_samples,
                max_samples: samples_max,
                group_samples,
                ..ErrorStats::default()
            },
            per_pixel,
        );
    }
    let n = errors.len();
    let mean = errors.iter().sum::<f64>() / n as f64;
    let over = errors.iter().filter(|e| **e > 1.0).count() as f64 / n as f64;
    errors.sort_by(|a, b| a.total_cmp(b));
    let p99 = errors[((n as f64 * 0.99).ceil() as usize).clamp(1, n) - 1];
    (
        ErrorStats {
            pixels: n,
            mean,
            p99,
            max: errors[n - 1],
            over_one: over,
            mean_samples,
            max_samples: samples_max,
            group_samples,
        },
        per_pixel,
    )
}

/// Which rays the CPU reference traces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceRays {
    /// The built-in quad with identity model matrix ([`reference_hits`]): rays from the camera
    /// through pixel centres, met with the quad in f64. It checks the whole chain (geometry,
    /// interpolation, tangent frame, eye vector, tracing).
    Quad,
    /// Any mesh: the rays the shader traced, read back ([`shader_rays`]) and traced again in
    /// f64. It checks the tracing alone, for the height field of the scene's first object.
    Shader,
}

/// The ray each pixel of `scene` traces (entry UV, UV shift per unit depth), read back from
/// the `ray` debug view at `size`; `None` where nothing is drawn. Drawn without
/// `--silhouette`, whose discards depend on each technique's hit: every pixel gets its ray.
pub fn shader_rays(
    gpu: &Gpu,
    scene: &Scene,
    size: (u32, u32),
) -> Result<Vec<Option<(DVec2, DVec2)>>> {
    let s = Scene {
        shading: crate::scene::Shading {
            silhouette: false,
            ..scene.shading
        },
        ..*scene
    };
    let img = render_floats(gpu, &s, DebugView::Ray, size.0, size.1)?;
    let d = |x: f32| x as f64;
    Ok(img
        .pixels
        .iter()
        .map(|p| p.map(|p| (DVec2::new(d(p[0]), d(p[1])), DVec2::new(d(p[2]), d(p[3])))))
        .collect())
}

/// The hit error of `scene` drawn at `size`: the GPU's hits against the CPU reference's, which
/// is traced into `reference` when that is `None` (one view and height scale may share it
/// across techniques), from the `rays` given. `exact` is measured against the fields it traced
/// instead ([`footprint_reference`], not cached), its errors in texels of the level each pixel
/// traced. Returns the statistics and the per-pixel error (for heatmaps).
pub fn hit_error(
    gpu: &Gpu,
    scene: &Scene,
    height: &HeightMap,
    size: (u32, u32),
    rays: ReferenceRays,
    reference: &mut Option<Vec<Option<Hit>>>,
) -> Result<(ErrorStats, Vec<f32>)> {
    let hits = render_hits(gpu, scene, size.0, size.1)?;
    let map = (height.width, height.height);
    if scene.shading.technique == crate::scene::Technique::Exact {
        let (reference, lods) = footprint_reference(gpu, scene, height, size, rays)?;
        let fields = relief_core::mip::level_count(height.width, height.height) as usize;
        return Ok(compare_in(
            &hits,
            &reference,
            map,
            &level_texels(&lods, fields),
        ));
    }
    if reference.is_none() {
        *reference = Some(match rays {
            ReferenceRays::Quad => reference_hits(scene, height, size.0, size.1),
            ReferenceRays::Shader => relief_core::trace::rays_reference(
                &relief_core::field::quantized(height),
                &shader_rays(gpu, scene, size)?,
            ),
        });
    }
    let reference = reference.as_ref().expect("traced above");
    Ok(compare(&hits, reference, map))
}

/// A camera on the quad's `x = 0` plane, `angle_deg` from the normal, looking at the centre.
pub fn angled_camera(angle_deg: f32, distance: f32, fov_deg: f32) -> crate::scene::Camera {
    let a = angle_deg.to_radians();
    let eye = DVec3::new(
        0.0,
        (a.cos() * distance) as f64,
        (a.sin() * distance) as f64,
    );
    crate::scene::Camera::new(eye.as_vec3(), glam::Vec3::ZERO, fov_deg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_group_pays_for_its_slowest_pixel() {
        // 10×5 pixels in 4×2 tiles: a 3×3 grid of tiles, the right column 2 wide and the bottom
        // row 1 tall. Every pixel takes 1 step but one in the first tile (9) and one in the
        // last (5); the tile at (1, 1) has nothing drawn and is left out.
        let (w, h) = (10u32, 5u32);
        let mut v: Vec<Option<f32>> = vec![Some(1.0); (w * h) as usize];
        v[(w + 2) as usize] = Some(9.0);
        v[(4 * w + 9) as usize] = Some(5.0);
        for y in 2..4 {
            for x in 4..8 {
                v[(y * w + x) as usize] = None;
            }
        }
        let m = group_max_mean(&v, w, h, (4, 2));
        assert!((m - (9.0 + 5.0 + 6.0) / 8.0).abs() < 1e-12, "{m}");
        // Tiles of one pixel: the plain mean of what was drawn.
        let drawn: Vec<f32> = v.iter().flatten().copied().collect();
        let mean = drawn.iter().sum::<f32>() as f64 / drawn.len() as f64;
        assert!((group_max_mean(&v, w, h, (1, 1)) - mean).abs() < 1e-9);
        assert!(group_max_mean(&[None; 4], 2, 2, (2, 2)).is_nan());
    }
}
