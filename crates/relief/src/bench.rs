//! `relief bench`: every technique on fixed scenes, timed, with samples per pixel and the hit
//! error against the CPU reference tracer.

use anyhow::{bail, Context, Result};
use relief_core::heatmap::{error_heatmap, steps_heatmap};
use relief_core::procedural::Builtin;
use relief_core::{Mesh, TangentMethod};
use relief_render::accuracy::{
    angled_camera, compare, penumbra_disc_error, penumbra_error, reference_hits, reference_points,
    render_floats, render_hits, render_samples, shadow_agreement, ErrorStats, HIT_FORMAT,
    PENUMBRA_TOLERANCE,
};
use relief_render::{
    Backend, DebugView, Gpu, GpuMaterial, GpuMesh, Light, Object, Offscreen, Scene, Shading,
    Shadows, Technique,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Small sizes (320x180 renders, 256² maps, fewer frames): a couple of minutes on 2 CPU cores
    #[arg(long)]
    quick: bool,
    /// Folder for the Markdown table, the JSON file and the steps / error heatmaps
    #[arg(long, default_value = "bench-out", value_name = "DIR")]
    out: PathBuf,
    /// Also write the results as JSON here (default: DIR/bench.json)
    #[arg(long, value_name = "PATH")]
    json: Option<PathBuf>,
    /// Techniques to run, comma-separated
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "normal,parallax,steep,pom,relief,exact",
        value_name = "LIST"
    )]
    techniques: Vec<Technique>,
    /// Timed frames per measurement (after 3 warm-up frames); default 20, or 5 with --quick
    #[arg(long, allow_hyphen_values = true, value_parser = clap::value_parser!(u32).range(1..=10_000), value_name = "N")]
    frames: Option<u32>,
    /// Scenes to run, comma-separated: built-in materials (bricks, steps, dunes, noise), each
    /// as `relief render --builtin NAME` draws it (default: all four, or bricks and noise with
    /// --scaling)
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    scenes: Option<Vec<Builtin>>,
    /// Run every scene at 256², 1024² and 4096² maps and end with a table of each technique's
    /// cost against the map size (the median over the views, and its ratio to 1024²'s)
    #[arg(long, conflicts_with = "map_size")]
    scaling: bool,
    /// View angles from the normal, degrees, comma-separated
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "30,60,80",
        allow_hyphen_values = true,
        value_name = "LIST"
    )]
    angles: Vec<f32>,
    /// Render size (default 1920x1080, or 320x180 with --quick)
    #[arg(long, value_name = "WxH")]
    size: Option<crate::args::Size>,
    /// Height-map size of every scene, N² texels (16..=4096; default 1024, or 256 with --quick)
    #[arg(long, allow_hyphen_values = true, value_parser = crate::args::parse_map_size, value_name = "N")]
    map_size: Option<u32>,
    /// Layer counts of the marching techniques (steep, pom, relief), facing and grazing
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value = "8,32",
        value_name = "MIN,MAX"
    )]
    layers: crate::args::Layers,
    /// Self-shadowing in every render: off, soft or exact
    #[arg(long, default_value = "off", value_name = "off|soft|exact")]
    shadows: Shadows,
    /// The lights' angular diameter in degrees: with --shadows exact, penumbrae (the shadow
    /// agreement column compares each pixel's visible share of the light, and one more column
    /// its error against the disc's brute-force truth)
    #[arg(long, allow_hyphen_values = true, default_value = "0", value_name = "DEG", value_parser = crate::args::parse_light_angle)]
    light_angle: f32,
    /// Vertical strips each light's disc is cut into for its penumbra (see `relief render
    /// --help`), 1 to 8
    #[arg(long, allow_hyphen_values = true, default_value_t = relief_render::DEFAULT_PENUMBRA_PLANES, value_parser = crate::args::parse_penumbra_planes, value_name = "N")]
    penumbra_planes: u32,
    /// Height-field ambient occlusion in every render of the parallax techniques, within RADIUS
    /// (UV units, default 0.05; see `relief render --help`): its horizon walks are timed and
    /// counted with the other reads. 0: off
    #[arg(long, num_args = 0..=1, allow_negative_numbers = true, default_missing_value = "0.05", default_value = "0", value_parser = crate::args::parse_ao_radius, value_name = "RADIUS")]
    ao: f32,
    /// How --ao is drawn: exact (the horizon walks per pixel, timed and counted) or baked
    /// (once per material before the timed frames, then sampled: no walks per pixel)
    #[arg(long, default_value = "exact", value_name = "exact|baked")]
    ao_mode: crate::args::AoMode,
    /// The specular model of every render: blinn-phong or ggx (at the default roughness 0.5,
    /// dielectric; see `relief render --help`)
    #[arg(long, default_value = "blinn-phong", value_name = "blinn-phong|ggx")]
    brdf: relief_render::Brdf,
    /// Added to the mip level `exact` traces at (see `relief render --help`); its rows also
    /// give the mean level traced and the p99 error against the CPU reference of those fields,
    /// in texels of each pixel's level
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0, value_parser = crate::args::parse_lod_bias, value_name = "LEVELS")]
    lod_bias: f32,
    /// Skip the CPU reference (timing and samples only; error columns are empty)
    #[arg(long)]
    no_reference: bool,
    /// wgpu backend: auto, vulkan, gl, metal, dx12
    #[arg(long, default_value = "auto", value_name = "NAME")]
    backend: Backend,
}

/// What the Markdown table's and the JSON file's headers say of a run.
struct Header<'a> {
    adapter: &'a str,
    method: &'a str,
    w: u32,
    h: u32,
    map: u32,
    frames: u32,
    layers: String,
    shadows: Shadows,
    /// Degrees; above 0 only with exact shadows.
    light_angle: f32,
    penumbra_planes: u32,
    /// --ao's radius (0: off).
    ao_radius: f32,
    /// --ao-mode baked.
    ao_baked: bool,
    brdf: relief_render::Brdf,
    lod_bias: f32,
    /// `--scaling`: the rows are at every map size of [`SCALING_MAPS`].
    scaling: bool,
}

/// The map sizes of `--scaling`.
const SCALING_MAPS: [u32; 3] = [256, 1024, 4096];

/// The bench's height scale (UV units), as the issue fixes it.
const HEIGHT_SCALE: f32 = 0.1;

struct Row {
    /// The scene's name, and with --scaling its map size (`bricks@4096`).
    scene: String,
    angle: f32,
    technique: Technique,
    ms: f64,
    stats: ErrorStats,
    /// Mean cells the reference ray crosses before its hit (NaN without the reference).
    reference_cells: f64,
    /// With shadows on: the share of pixels whose visibility of the light agrees with the
    /// reference's (NaN without the reference).
    shadow_agreement: Option<f64>,
    /// With penumbrae: the mean difference in visible share from the brute-force disc
    /// (relief_core::trace::disc_light_fraction) on a subsample of the pixels, and the share
    /// of them within PENUMBRA_TOLERANCE of it (NaN without the reference).
    disc: Option<(f64, f64)>,
    /// `exact`: the mean footprint level its pixels traced (the finer of two where they blend),
    /// and its p99 error against the CPU reference of those fields, in texels of each pixel's
    /// level (NaN without the reference).
    fields: Option<(f64, f64)>,
}

/// About how many pixels of a view the penumbrae are checked at against the brute-force disc,
/// and with how many exact shadow rays each (the disc's sampling error is about 1 / DISC_RAYS).
const DISC_POINTS: usize = 10_000;
const DISC_RAYS: u32 = 256;

pub fn run(a: &BenchArgs) -> Result<()> {
    let (mut width, mut height, mut map) = if a.quick {
        (320, 180, 256)
    } else {
        (1920, 1080, 1024)
    };
    map = a.map_size.unwrap_or(map);
    if let Some(crate::args::Size(w, h)) = a.size {
        (width, height) = (w, h);
    }
    for &angle in &a.angles {
        if !(0.0..89.5).contains(&angle) {
            bail!("bench angle {angle} is outside 0..89.5 degrees");
        }
    }
    crate::args::check_bench_work(
        (width, height),
        !a.no_reference,
        relief_core::image_io::memory_budget(),
    )?;
    let frames = a.frames.unwrap_or(if a.quick { 5 } else { 20 });
    if a.techniques.is_empty() {
        bail!("--techniques is empty");
    }
    // Before minutes of rendering: a --json folder that does not exist would fail only at the
    // end. (--out is created below.)
    if let Some(dir) = a.json.as_deref().and_then(Path::parent) {
        if !dir.as_os_str().is_empty() && !dir.is_dir() {
            bail!(
                "{}: cannot write: the folder {} does not exist",
                a.json.as_deref().unwrap().display(),
                dir.display()
            );
        }
    }
    let gpu = Gpu::new(a.backend)?;
    let adapter = gpu.describe();
    eprintln!("{adapter}");
    if !a.no_reference && !gpu.renders_into(HIT_FORMAT) {
        // Before minutes of CPU reference: the hit UVs it is compared with need RGBA32F.
        bail!(
            "the {:?} adapter cannot render into {HIT_FORMAT:?} targets, which the hit errors \
             are read back from: use --backend vulkan, or --no-reference for timings and \
             samples only",
            gpu.backend()
        );
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut quad = Mesh::quad();
    relief_core::tangent::generate(&mut quad, TangentMethod::MikkTSpace);
    let mesh = GpuMesh::new(&gpu, &quad, "quad")?;
    let mut target = Offscreen::new(&gpu, width, height, 1)?;
    let lights = [Light::default_light()];
    let light_angle = if a.shadows == Shadows::Exact {
        a.light_angle
    } else {
        if let Some(note) = crate::args::light_angle_note(a.light_angle, &[], a.shadows, false) {
            eprintln!("note: {note}");
        }
        0.0
    };
    let mut rows = Vec::new();
    let mut method = None;
    let scenes = a.scenes.clone().unwrap_or_else(|| {
        if a.scaling {
            vec![Builtin::Bricks, Builtin::Noise]
        } else {
            Builtin::ALL.to_vec()
        }
    });
    let maps = if a.scaling {
        SCALING_MAPS.to_vec()
    } else {
        vec![map]
    };
    for (&map, &builtin) in maps.iter().flat_map(|m| scenes.iter().map(move |b| (m, b))) {
        let scene_name = if a.scaling {
            format!("{}@{map}", builtin.name())
        } else {
            builtin.name().to_string()
        };
        let material = builtin.material(map, HEIGHT_SCALE);
        let gmat = GpuMaterial::new(&gpu, &material)?;
        let objects = [Object {
            mesh: &mesh,
            material: &gmat,
            model: glam::Mat4::IDENTITY,
            casts_shadow: false,
            tiles: true,
        }];
        for &angle in &a.angles {
            let camera = angled_camera(angle, 1.6, 50.0);
            let base = Scene {
                objects: &objects,
                camera,
                lights: &lights,
                environment: None,
                shading: Shading {
                    height_scale: HEIGHT_SCALE,
                    layers: (a.layers.0, a.layers.1),
                    shadows: a.shadows,
                    light_angle,
                    penumbra_planes: a.penumbra_planes,
                    ao_radius: a.ao,
                    ao_baked: a.ao_mode == crate::args::AoMode::Baked,
                    brdf: a.brdf,
                    specular: crate::args::default_specular(a.brdf),
                    lod_bias: a.lod_bias,
                    ..Shading::default()
                },
                clear: [0.0, 0.0, 0.0, 1.0],
                scissor: None,
                viewport: None,
            };
            let reference = if a.no_reference {
                vec![None; (width * height) as usize]
            } else {
                reference_hits(&base, &material.height, width, height)
            };
            // What solving every crossed cell would cost: the floor of an exact tracer's reads
            // where no coarse bound excludes the ray (high-frequency relief).
            let (cells, rays) = reference
                .iter()
                .flatten()
                .fold((0u64, 0u64), |(c, n), h| (c + h.cells as u64, n + 1));
            let reference_cells = if rays == 0 {
                f64::NAN
            } else {
                cells as f64 / rays as f64
            };
            let scenes: Vec<Scene> = a
                .techniques
                .iter()
                .map(|&technique| Scene {
                    shading: Shading {
                        technique,
                        ..base.shading
                    },
                    ..base
                })
                .collect();
            // Frames interleave the techniques (A B C, A B C, ...), so that a machine whose
            // speed drifts (shared CPUs, thermal limits) slows them all alike; medians per
            // technique after three warm-up frames each.
            let mut times = vec![Vec::with_capacity(frames as usize); scenes.len()];
            for scene in &scenes {
                target.time(&gpu, scene, 3, 0)?;
            }
            for _ in 0..frames {
                for (scene, t) in scenes.iter().zip(&mut times) {
                    let timing = target.time(&gpu, scene, 0, 1)?;
                    method = Some(timing.method);
                    t.extend(timing.frames_ms);
                }
            }
            for ((&technique, scene), frames_ms) in a.techniques.iter().zip(&scenes).zip(times) {
                let timing = relief_render::Timing {
                    method: method.unwrap(),
                    frames_ms,
                };
                let scene = *scene;
                let hits = if a.no_reference {
                    render_samples(&gpu, &scene, width, height)?
                } else {
                    render_hits(&gpu, &scene, width, height)?
                };
                let (stats, errors) = compare(
                    &hits,
                    &reference,
                    (material.height.width, material.height.height),
                );
                let samples: Vec<f32> = hits
                    .pixels
                    .iter()
                    .map(|p| p.map_or(f32::NAN, |p| p[3]))
                    .collect();
                let stem = format!("{scene_name}-{angle:.0}-{technique}");
                save(
                    &a.out.join(format!("steps-{stem}.png")),
                    &steps_heatmap(&samples, width, height),
                )?;
                save(
                    &a.out.join(format!("error-{stem}.png")),
                    &error_heatmap(&errors, width, height),
                )?;
                // The shadow rays against the reference's, from the reference hits; penumbrae
                // also against the brute-force disc, on about DISC_POINTS of the pixels.
                let mut disc = (light_angle > 0.0).then_some((f64::NAN, f64::NAN));
                let shadow_agreement = (a.shadows != Shadows::Off).then(|| {
                    if a.no_reference {
                        return Ok(f64::NAN);
                    }
                    // Against the level-0 reference hits, so `exact` draws the shadow view at
                    // level 0 too (its shadows walk the field it traced): what is measured is
                    // the shadow tracer, as for the other techniques.
                    let level0 = Scene {
                        shading: Shading {
                            lod_bias: relief_render::FULL_RESOLUTION,
                            ..scene.shading
                        },
                        ..scene
                    };
                    let vis = render_floats(&gpu, &level0, DebugView::Shadow, width, height)?;
                    let points = reference_points(&reference);
                    let (map, scale) = (&material.height, HEIGHT_SCALE as f64);
                    let agree = if light_angle > 0.0 {
                        let stride = (points.iter().flatten().count() / DISC_POINTS).max(1);
                        let d = penumbra_disc_error(
                            &vis,
                            &points,
                            map,
                            &lights[0],
                            scale,
                            light_angle,
                            stride,
                            DISC_RAYS,
                        );
                        disc = Some((d.mean, d.within));
                        let planes = a.penumbra_planes;
                        penumbra_error(&vis, &points, map, &lights[0], scale, light_angle, planes)
                            .within
                    } else {
                        shadow_agreement(&vis, &points, map, &lights[0], scale).0
                    };
                    anyhow::Ok(agree)
                });
                // `exact` against the fields it traced (the level-0 columns above answer how
                // far that is from the full-resolution field).
                let fields = (technique == Technique::Exact).then(|| {
                    let size = (width, height);
                    if !gpu.renders_into(HIT_FORMAT) {
                        // The levels are read back as floats, as the hits are.
                        return anyhow::Ok((f64::NAN, f64::NAN));
                    }
                    let lods = relief_render::accuracy::render_levels(&gpu, &scene, size)?;
                    let (hw, hh) = (material.height.width, material.height.height);
                    let count = relief_core::mip::level_count(hw, hh) as usize;
                    let levels: Vec<f64> = lods
                        .iter()
                        .flatten()
                        .map(|&l| relief_core::field::level_weight(l, count).0 as f64)
                        .collect();
                    let mean = levels.iter().sum::<f64>() / levels.len().max(1) as f64;
                    if a.no_reference {
                        return anyhow::Ok((mean, f64::NAN));
                    }
                    let (reference, lods) = relief_render::accuracy::footprint_reference(
                        &gpu,
                        &scene,
                        &material.height,
                        size,
                        relief_render::accuracy::ReferenceRays::Quad,
                    )?;
                    let texel = relief_render::accuracy::level_texels(&lods, count);
                    let map = (material.height.width, material.height.height);
                    let st = relief_render::accuracy::compare_in(&hits, &reference, map, &texel).0;
                    anyhow::Ok((mean, st.p99))
                });
                let row = Row {
                    scene: scene_name.clone(),
                    angle,
                    technique,
                    ms: timing.median_ms(),
                    stats,
                    reference_cells,
                    shadow_agreement: shadow_agreement.transpose()?,
                    disc,
                    fields: fields.transpose()?,
                };
                eprintln!("{}", markdown_row(&row));
                rows.push(row);
            }
        }
    }
    let method = method.map_or("none", |m| m.name());
    let header = Header {
        adapter: &adapter,
        method,
        w: width,
        h: height,
        map,
        frames,
        layers: format!("{}..{}", a.layers.0, a.layers.1),
        shadows: a.shadows,
        light_angle,
        penumbra_planes: a.penumbra_planes,
        ao_radius: a.ao,
        ao_baked: a.ao_mode == crate::args::AoMode::Baked,
        brdf: a.brdf,
        lod_bias: a.lod_bias,
        scaling: a.scaling,
    };
    let md = markdown(&rows, &header);
    println!("{md}");
    let md_path = a.out.join("bench.md");
    relief_core::image_io::write_atomic(&md_path, |tmp| std::fs::write(tmp, &md))?;
    let json_path = a.json.clone().unwrap_or_else(|| a.out.join("bench.json"));
    let json = json(&rows, &header);
    relief_core::image_io::write_atomic(&json_path, |tmp| std::fs::write(tmp, &json))?;
    eprintln!(
        "wrote {}, {} and {} heatmaps in {}",
        md_path.display(),
        json_path.display(),
        rows.len() * 2,
        a.out.display()
    );
    Ok(())
}

fn save(path: &Path, img: &image::RgbaImage) -> Result<()> {
    relief_core::image_io::save_png_rgba8(path, img.width(), img.height(), img.as_raw())?;
    Ok(())
}

fn markdown_row(r: &Row) -> String {
    let s = &r.stats;
    // Without the reference (--no-reference) the error statistics are NaN: the cells stay empty,
    // as --help promises, rather than printing "NaN".
    let err = |x: f64, text: String| if x.is_finite() { text } else { String::new() };
    format!(
        "| {} | {:.0}° | {} | {:.3} | {:.1} | {:.0} | {:.1} | {} | {} | {} | {} |",
        r.scene,
        r.angle,
        r.technique,
        r.ms,
        s.mean_samples,
        s.max_samples,
        s.group_samples,
        err(s.mean, format!("{:.3}", s.mean)),
        err(s.p99, format!("{:.3}", s.p99)),
        err(s.over_one, format!("{:.1}%", s.over_one * 100.0)),
        err(r.reference_cells, format!("{:.1}", r.reference_cells))
    ) + &r.shadow_agreement.map_or(String::new(), |x| {
        format!(" {} |", err(x, format!("{:.2}%", x * 100.0)))
    }) + &r.disc.map_or(String::new(), |(mean, within)| {
        format!(
            " {} |",
            err(mean, format!("{mean:.4} / {:.1}%", within * 100.0))
        )
    }) + &r.fields.map_or(" | |".to_string(), |(level, p99)| {
        format!(
            " {} | {} |",
            err(level, format!("{level:.2}")),
            err(p99, format!("{p99:.3}"))
        )
    })
}

fn markdown(rows: &[Row], hd: &Header) -> String {
    let Header {
        adapter,
        method,
        w,
        h,
        map,
        frames,
        ref layers,
        shadows,
        light_angle,
        penumbra_planes,
        ao_radius,
        ao_baked,
        brdf,
        lod_bias,
        scaling,
    } = *hd;
    let maps = if scaling {
        "256², 1024² and 4096² maps (the scene's `@N`)".to_string()
    } else {
        format!("{map}² maps")
    };
    let reads = match (hd.shadows != Shadows::Off, ao_radius > 0.0 && !ao_baked) {
        (true, false) => ", the view ray's and the shadow ray's",
        (false, true) => ", the view ray's and the ambient occlusion's horizon walks",
        (true, true) => {
            ", the view ray's, the shadow ray's and the ambient occlusion's horizon walks"
        }
        (false, false) => "",
    };
    let ao = if ao_radius > 0.0 && ao_baked {
        format!(", ambient occlusion within {ao_radius} UV, baked once per map before the timed frames and sampled")
    } else if ao_radius > 0.0 {
        format!(", ambient occlusion within {ao_radius} UV")
    } else {
        String::new()
    };
    let shadows = if light_angle > 0.0 {
        format!(
            "{shadows} with a {light_angle}° light, {penumbra_planes} penumbra plane(s) (shadow \
             agreement: the share of pixels whose visible share of the light is within \
             {PENUMBRA_TOLERANCE} of the reference's, the horizon model the shader takes too; \
             against the disc: \
             the mean difference from the disc's true visible share, {DISC_RAYS} exact shadow \
             rays across it, at about {DISC_POINTS} of the pixels, and the share of those within \
             {PENUMBRA_TOLERANCE})"
        )
    } else {
        shadows.to_string()
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "relief bench: {w}×{h}, {maps}, height scale {HEIGHT_SCALE}, marching layers \
         {layers}, shadows {shadows}{ao}, BRDF {brdf}, median of {frames} frames interleaved across techniques ({method}); {adapter}. \
         Samples: height reads per pixel{reads}. Samples per group: the mean over 8×4 pixel blocks of the block's most samples, what a \
         32-lane SIMD group shading the block together pays (it loops until its last lane is \
         done). Reference cells: the mean number of cells the CPU reference ray crosses before \
         its hit, the reads of a tracer that solves every cell. Errors are against the \
         full-resolution field (level 0); `exact` traces the field of each pixel's footprint \
         level (lod bias {lod_bias}): its mean level and its p99 error against the CPU \
         reference of those fields, in texels of the level, close its row.\n"
    );
    s.push_str(
        "| scene | view | technique | ms/frame | samples mean | samples max | samples per group | error mean (texels) | error p99 | > 1 texel | reference cells |\n",
    );
    if hd.shadows != Shadows::Off {
        // The header's last "|\n".
        s.insert_str(s.len() - 1, " shadow agreement |");
    }
    let disc = hd.shadows == Shadows::Exact && light_angle > 0.0;
    if disc {
        s.insert_str(s.len() - 1, " against the disc (mean / within) |");
    }
    s.insert_str(s.len() - 1, " exact's level | p99 at its level |");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|");
    if hd.shadows != Shadows::Off {
        s.push_str("---|");
    }
    if disc {
        s.push_str("---|");
    }
    s.push_str("---|---|");
    s.push('\n');
    for r in rows {
        s.push_str(&markdown_row(r));
        s.push('\n');
    }
    s.push_str(&summary_markdown(rows));
    if hd.scaling {
        s.push_str(&scaling_markdown(rows));
    }
    s
}

/// With `--scaling`: per scene and technique, the median frame time over the views at each map
/// size of [`SCALING_MAPS`], and the 4096² one's ratio to the 1024² one's.
fn scaling_markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "\nScaling: each technique's median frame time over the views (ms) at each map size, and \
         its time at 4096² as a multiple of its time at 1024².\n\n\
         | scene | technique | 256² | 1024² | 4096² | 4096² / 1024² |\n\
         |---|---|---|---|---|---|\n",
    );
    let mut pairs: Vec<(&str, Technique)> = Vec::new();
    for r in rows {
        let base = r.scene.split('@').next().unwrap_or(&r.scene);
        if !pairs.contains(&(base, r.technique)) {
            pairs.push((base, r.technique));
        }
    }
    pairs.sort_by_key(|&(base, _)| rows.iter().position(|r| r.scene.starts_with(base)));
    for (base, t) in pairs {
        let median = |map: u32| {
            let name = format!("{base}@{map}");
            let mut ms: Vec<f64> = rows
                .iter()
                .filter(|r| r.technique == t && r.scene == name)
                .map(|r| r.ms)
                .collect();
            ms.sort_by(f64::total_cmp);
            match ms.len() {
                0 => f64::NAN,
                n if n % 2 == 1 => ms[n / 2],
                n => 0.5 * (ms[n / 2 - 1] + ms[n / 2]),
            }
        };
        let [a, b, c] = SCALING_MAPS.map(median);
        let _ = writeln!(
            s,
            "| {base} | {t} | {a:.2} | {b:.2} | {c:.2} | {:.2}× |",
            c / b
        );
    }
    s
}

/// Per technique, its frame time against a baseline's over the views both were run on.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ratios {
    min: f64,
    median: f64,
    max: f64,
    /// Views where it was faster than the baseline, and views compared.
    cheaper: usize,
    views: usize,
}

/// One technique's line of the summary: its time against `normal` and `pom` (where they ran,
/// and it is neither), and its worst p99 hit error over the views.
struct Summary {
    technique: Technique,
    vs_normal: Option<Ratios>,
    vs_pom: Option<Ratios>,
    worst_p99: f64,
}

/// `technique`'s ms / `baseline`'s, per view (scene and angle) both have a row for.
fn ratios(rows: &[Row], technique: Technique, baseline: Technique) -> Option<Ratios> {
    if technique == baseline {
        return None;
    }
    let mut r: Vec<f64> = rows
        .iter()
        .filter(|a| a.technique == technique)
        .filter_map(|a| {
            rows.iter()
                .find(|b| b.technique == baseline && b.scene == a.scene && b.angle == a.angle)
                .map(|b| a.ms / b.ms)
        })
        .collect();
    if r.is_empty() {
        return None;
    }
    r.sort_by(f64::total_cmp);
    let n = r.len();
    Some(Ratios {
        min: r[0],
        median: if n % 2 == 1 {
            r[n / 2]
        } else {
            0.5 * (r[n / 2 - 1] + r[n / 2])
        },
        max: r[n - 1],
        cheaper: r.iter().filter(|&&x| x < 1.0).count(),
        views: n,
    })
}

/// The summary, in the order the techniques ran.
fn summary(rows: &[Row]) -> Vec<Summary> {
    let mut techniques: Vec<Technique> = Vec::new();
    for r in rows {
        if !techniques.contains(&r.technique) {
            techniques.push(r.technique);
        }
    }
    techniques
        .into_iter()
        .map(|t| Summary {
            technique: t,
            vs_normal: ratios(rows, t, Technique::Normal),
            vs_pom: ratios(rows, t, Technique::Pom),
            // NaN (no reference) where any view has none: max ignores NaN, so check first.
            worst_p99: rows
                .iter()
                .filter(|r| r.technique == t)
                // `exact` against the fields it traced (the row's level-0 error says how far
                // those are from the full-resolution field).
                .map(|r| r.fields.map_or(r.stats.p99, |f| f.1))
                .try_fold(0.0f64, |m, x| x.is_finite().then_some(m.max(x)))
                .unwrap_or(f64::NAN),
        })
        .collect()
}

fn summary_markdown(rows: &[Row]) -> String {
    let cell = |r: Option<Ratios>| {
        r.map_or("—".to_string(), |r| {
            format!("{:.2}–{:.2}× (median {:.2}×)", r.min, r.max, r.median)
        })
    };
    let mut s = String::from(
        "\nSummary: each technique's frame time as a multiple of `normal`'s and `pom`'s on the \
         same view (lowest–highest over the views, and the median), on how many views it is \
         cheaper than `pom`, and its worst p99 hit error (`exact`'s against the fields it traced, in \
         texels of their levels).\n\n\
         | technique | × normal | × pom | cheaper than pom | worst p99 error (texels) |\n\
         |---|---|---|---|---|\n",
    );
    for t in summary(rows) {
        let cheaper = t.vs_pom.map_or("—".to_string(), |r| {
            format!("{} of {} views", r.cheaper, r.views)
        });
        let p99 = if t.worst_p99.is_finite() {
            format!("{:.3}", t.worst_p99)
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {cheaper} | {p99} |",
            t.technique,
            cell(t.vs_normal),
            cell(t.vs_pom)
        );
    }
    s
}

fn json_str(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

fn json_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".into()
    }
}

fn json(rows: &[Row], hd: &Header) -> String {
    let mut s = String::from("{\n");
    let _ = writeln!(s, "  \"adapter\": {},", json_str(hd.adapter));
    let _ = writeln!(s, "  \"timing\": {},", json_str(hd.method));
    let _ = writeln!(s, "  \"layers\": {},", json_str(&hd.layers));
    let _ = writeln!(s, "  \"shadows\": {},", json_str(hd.shadows.name()));
    let _ = writeln!(s, "  \"light_angle_deg\": {},", hd.light_angle);
    let _ = writeln!(s, "  \"ao_radius\": {},", hd.ao_radius);
    let _ = writeln!(s, "  \"ao_baked\": {},", hd.ao_baked);
    let _ = writeln!(s, "  \"brdf\": {},", json_str(hd.brdf.name()));
    let _ = writeln!(s, "  \"penumbra_planes\": {},", hd.penumbra_planes);
    let _ = writeln!(s, "  \"lod_bias\": {},", hd.lod_bias);
    let _ = writeln!(s, "  \"scaling\": {},", hd.scaling);
    let _ = writeln!(
        s,
        "  \"width\": {},\n  \"height\": {},\n  \"map_size\": {},\n  \"height_scale\": {HEIGHT_SCALE},\n  \"frames\": {},",
        hd.w, hd.h, hd.map, hd.frames
    );
    s.push_str("  \"results\": [\n");
    for (i, r) in rows.iter().enumerate() {
        let st = &r.stats;
        let _ = write!(
            s,
            "    {{\"scene\": {}, \"angle_deg\": {}, \"technique\": {}, \"ms_per_frame\": {}, \
             \"samples_mean\": {}, \"samples_max\": {}, \"samples_group_max_mean\": {}, \
             \"pixels\": {}, \"error_mean_texels\": {}, \
             \"error_p99_texels\": {}, \"error_max_texels\": {}, \"share_over_one_texel\": {}, \
             \"reference_cells_mean\": {}, \"shadow_agreement\": {}, \
             \"disc_error_mean\": {}, \"disc_within\": {}, \"exact_level_mean\": {}, \
             \"exact_p99_at_level\": {}}}",
            json_str(&r.scene),
            r.angle,
            json_str(r.technique.name()),
            json_num(r.ms),
            json_num(st.mean_samples),
            json_num(st.max_samples),
            json_num(st.group_samples),
            st.pixels,
            json_num(st.mean),
            json_num(st.p99),
            json_num(st.max),
            json_num(st.over_one),
            json_num(r.reference_cells),
            r.shadow_agreement.map_or("null".into(), json_num),
            r.disc.map_or("null".into(), |d| json_num(d.0)),
            r.disc.map_or("null".into(), |d| json_num(d.1)),
            r.fields.map_or("null".into(), |f| json_num(f.0)),
            r.fields.map_or("null".into(), |f| json_num(f.1))
        );
        s.push_str(if i + 1 < rows.len() { ",\n" } else { "\n" });
    }
    s.push_str("  ],\n  \"summary\": [\n");
    let ratios = |r: Option<Ratios>| {
        r.map_or("null".to_string(), |r| {
            format!(
                "{{\"min\": {}, \"median\": {}, \"max\": {}, \"cheaper_views\": {}, \"views\": {}}}",
                json_num(r.min),
                json_num(r.median),
                json_num(r.max),
                r.cheaper,
                r.views
            )
        })
    };
    let lines = summary(rows);
    for (i, t) in lines.iter().enumerate() {
        let _ = write!(
            s,
            "    {{\"of\": {}, \"vs_normal\": {}, \"vs_pom\": {}, \"worst_p99_texels\": {}}}",
            json_str(t.technique.name()),
            ratios(t.vs_normal),
            ratios(t.vs_pom),
            json_num(t.worst_p99)
        );
        s.push_str(if i + 1 < lines.len() { ",\n" } else { "\n" });
    }
    s.push_str("  ]\n}\n");
    s
}
