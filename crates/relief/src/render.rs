//! `relief render`: the scene drawn headless to a PNG, an EXR or an animated PNG.

use crate::args::{self, SceneArgs, Size};
use crate::compare;
use anyhow::Result;
use relief_render::{Gpu, GpuMaterial, GpuMesh, Object, Offscreen, Scene};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Output image size
    #[arg(long, default_value = "1280x720", value_name = "WxH")]
    size: Size,
    /// Multisample anti-aliasing: 1 or 4
    #[arg(long, default_value = "4", value_parser = parse_msaa, value_name = "1|4")]
    msaa: u32,
    /// Output PNG, or with .exr linear float OpenEXR (HDR: radiance unclamped); written to a
    /// temp file, then renamed
    #[arg(short, long, default_value = "relief.png", value_name = "PATH")]
    output: PathBuf,
    /// Render the same view with each named technique and tile them into one labelled image
    /// (technique, GPU ms per frame, height samples per pixel); with --debug error or steps,
    /// each technique's heatmap (error: its p99 in the label)
    #[arg(long, value_delimiter = ',', value_name = "A,B,..")]
    compare: Vec<relief_render::Technique>,
    /// Write an animated PNG of N frames with the camera turning about the vertical through
    /// --target: a whole turn, or with :DEG a swing of DEG degrees side to side (parallax shows
    /// in motion); it loops seamlessly
    #[arg(long, value_name = "N[:DEG]")]
    turntable: Option<args::Turntable>,
    /// Frames a second of --turntable's animation
    #[arg(long, default_value_t = DEFAULT_FPS, value_parser = parse_fps, value_name = "F")]
    fps: f32,
    /// Print the adapter, backend and timings
    #[arg(short, long)]
    verbose: bool,
}

/// --turntable's default frame rate.
const DEFAULT_FPS: f32 = 24.0;

fn parse_fps(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite() && (1.0..=100.0).contains(x))
        .ok_or_else(|| format!("fps `{s}` is not a number in 1..=100"))
}

pub(crate) fn parse_msaa(s: &str) -> Result<u32, String> {
    match s {
        "1" => Ok(1),
        "4" => Ok(4),
        _ => Err(format!("msaa `{s}` is not 1 or 4")),
    }
}

/// `relief render`: builds the scene, draws it (or its --compare tiles, or --turntable frames) and
/// writes the image atomically.
pub fn run(a: &RenderArgs) -> Result<()> {
    let folder = a.scene.folder_files();
    let mut inputs = a.scene.input_paths();
    inputs.extend(folder.iter().map(|p| p.as_path()));
    args::check_output_is_not_input(&a.output, &inputs)?;
    let exr = args::is_exr(&a.output);
    if exr {
        use relief_render::DebugView;
        let what = if !a.compare.is_empty() {
            Some("--compare (its labels)")
        } else if a.turntable.is_some() {
            Some("--turntable (an animated PNG)")
        } else if matches!(a.scene.debug, DebugView::Steps | DebugView::Error) {
            Some("a heatmap view (its legend)")
        } else {
            None
        };
        if let Some(what) = what {
            anyhow::bail!(
                "{what} is drawn as 8-bit sRGB: give a .png output, or drop it to write {}",
                a.output.display()
            );
        }
    } else if !a
        .output
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        anyhow::bail!(
            "output {} must end in .png (or .exr, for linear float)",
            a.output.display()
        );
    }
    // Before loading anything: a size or frame count the memory cannot hold.
    args::check_render_work(
        (a.size.0, a.size.1),
        a.msaa,
        a.turntable.map_or(1, |t| t.frames),
        a.compare.len() as u32,
        exr,
        relief_core::image_io::memory_budget(),
    )?;
    let t0 = Instant::now();
    let mut cpu = a.scene.build()?;
    // Before the GPU work: what the error view cannot measure.
    let error_view = cpu.shading.debug == relief_render::DebugView::Error;
    if error_view && !cpu.extra.is_empty() {
        anyhow::bail!(
            "--debug error traces one height map, and {} has {} materials: give the maps for the \
             whole mesh (--height with --albedo/--normal, or --material)",
            cpu.mesh_name,
            cpu.extra.len() + 1
        );
    }
    if error_view && !cpu.props.is_empty() {
        anyhow::bail!(
            "--debug error measures the mesh alone (the CPU reference traces nothing else): \
             drop --add"
        );
    }
    let t_load = t0.elapsed();
    let gpu = Gpu::new(a.scene.backend)?;
    if a.verbose {
        eprintln!("{}", gpu.describe());
        for line in &cpu.material_report {
            eprintln!("material: {line}");
        }
        for p in &cpu.props {
            eprintln!("object {}", args::prop_summary(p));
        }
    }
    if !a.scene.strict {
        // Every material drawn: a glTF's others too (the --add objects' at their upload).
        let others = cpu.extra.iter_mut().map(|(_, m)| m);
        for m in std::iter::once(&mut cpu.material).chain(others) {
            for note in m.fit_within(gpu.max_texture_size()) {
                eprintln!("warning: {note}");
            }
        }
    }
    let techniques = if a.compare.is_empty() {
        vec![cpu.shading.technique]
    } else {
        a.compare.clone()
    };
    // (Not for a mesh without texture coordinates, drawn in its factors: a height map would
    // not help it.)
    let has_uvs = cpu.mesh.uvs.iter().any(|uv| *uv != glam::Vec2::ZERO);
    if let Some(note) = techniques
        .iter()
        .find_map(|&t| args::no_relief_note(&cpu.material, t))
        .filter(|_| has_uvs || cpu.shading.mapping != relief_render::Mapping::Uv)
    {
        eprintln!("note: {note}");
    }
    if let Some(note) = args::alpha_height_note(&cpu.material) {
        eprintln!("note: {note}");
    }
    for note in a.scene.unused_option_notes(&techniques) {
        eprintln!("note: {note}");
    }
    if a.turntable.is_none() && a.fps != DEFAULT_FPS {
        eprintln!("note: --fps {} has no effect without --turntable", a.fps);
    }
    let (angle, lights) = (a.scene.light_angle, &a.scene.lights);
    // Whether anything casts object shadows (a lone plane casts none: relief_render::shadow).
    let object_shadows = a.scene.object_shadows
        && (!cpu.props.is_empty()
            || !cpu.extra.is_empty()
            || relief_render::resources::plane_of(&cpu.mesh).is_none());
    if let Some(note) = args::light_angle_note(angle, lights, a.scene.shadows, object_shadows) {
        eprintln!("note: {note}");
    }
    // Each material's height map against its normal map (a glTF's materials each have one).
    let materials = std::iter::once(&cpu.material).chain(cpu.extra.iter().map(|(_, m)| m));
    let materials: Vec<&relief_core::Material> = materials.collect();
    for warning in materials.iter().filter_map(|m| args::normal_map_warning(m)) {
        eprintln!("warning: {warning}");
    }
    if cpu.shading.uv_scale != glam::Vec2::ONE {
        for m in &materials {
            for w in args::seam_warnings(m) {
                eprintln!("warning: {w}");
            }
        }
    }
    for check in materials.into_iter().filter_map(args::MapCheck::of) {
        if let Some(note) = check.scale_mismatch(a.scene.height_scale) {
            eprintln!("note: {note}");
        }
        if let Some(note) = check.disagreement(a.scene.invert_height, a.scene.normal_y) {
            eprintln!("warning: {note}");
        }
    }
    let mesh = GpuMesh::new(&gpu, &cpu.mesh, &cpu.mesh_name)?;
    // The exact fields only where a technique drawn reads them (18 bytes per height texel and
    // most of a large map's load time); the renderer would build them anyway if one did.
    let reads_fields = techniques.iter().any(|&technique| {
        relief_render::Shading {
            technique,
            ..cpu.shading
        }
        .reads_exact_fields()
    });
    // Nor the height map's texture where no technique drawn samples it (`flat`, `normal`,
    // `exact` without soft shadows): one texel goes up in its place.
    let reads_heights = techniques.iter().any(|&technique| {
        relief_render::Shading {
            technique,
            ..cpu.shading
        }
        .reads_height_map()
    });
    let load =
        |m: &relief_core::Material| GpuMaterial::with_uploads(&gpu, m, reads_fields, reads_heights);
    let material = load(&cpu.material)?;
    let environment = match &cpu.environment {
        Some(env) => {
            let e = relief_render::GpuEnvironment::new(&gpu, env)?;
            if a.verbose {
                eprintln!(
                    "environment: {}×{}, prefiltered into a {}² cube of {} roughness levels and \
                     9 SH coefficients in {:.1} ms",
                    e.size.0,
                    e.size.1,
                    relief_render::env::CUBE_SIZE,
                    relief_render::env::CUBE_LEVELS,
                    e.prefilter_ms
                );
            }
            Some(e)
        }
        None => None,
    };
    if a.verbose {
        // Where the adapter cannot render a format, that chain came from the CPU reference.
        let where_built = if material.cpu_chains.is_empty() {
            "on the GPU".to_string()
        } else {
            format!(
                "on the GPU, except on the CPU for what the adapter cannot render into: {}",
                material.cpu_chains.join(", ")
            )
        };
        let mut fields = material.exact_fields().map_or(
            "exact fields not built (no technique drawn reads them)".to_string(),
            |f| format!("exact fields built in {:.1} ms on the CPU", f.ms),
        );
        if !reads_heights {
            fields.push_str(", height map not uploaded (no technique drawn reads it)");
        }
        let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
        let mut split: Vec<String> = (material.textures.split().iter())
            .map(|(name, format, bytes)| format!("{name} {format:?} {:.1}", mib(*bytes)))
            .collect();
        if let Some(f) = material.exact_fields() {
            split.push(format!(
                "exact fields {:?} {:.1}",
                f.texture.format(),
                mib(relief_render::resources::texture_bytes(&f.texture))
            ));
        }
        eprintln!(
            "material {}: {}×{} albedo, mip chains built in {:.1} ms {where_built}, {fields}; \
             {:.1} MiB of textures ({})",
            cpu.material.name,
            material.size.0,
            material.size.1,
            material.mip_ms,
            mib(material.bytes()),
            split.join(", ")
        );
    }
    if a.verbose {
        let m = &cpu.material;
        if !material.native.is_empty() {
            eprintln!(
                "material {}: uploaded block-compressed as its files hold them: {}",
                m.name,
                material.native.join(", ")
            );
        }
        let has_native = m.native.albedo.is_some() || m.native.normal.is_some();
        if has_native && material.native.is_empty() {
            eprintln!(
                "material {}: its BC maps were decoded on the CPU ({}); relief built its own mip \
                 chains from level 0",
                m.name,
                if gpu.has_bc() {
                    "their size is not the decoded map's, or not a multiple of 4"
                } else {
                    "this adapter has no BC formats"
                }
            );
        }
    }
    // The albedo's and normals' texels are on the GPU now and nothing below reads them: the
    // CPU's copies go (on a software adapter the textures are this process's memory too; a
    // 4096² set's two are 268 MB). The heights stay: --debug error traces them.
    cpu.material.albedo = relief_core::image::RgbaImage::new(0, 0);
    cpu.material.normal.texels = Vec::new();
    let mut target = if exr {
        Offscreen::linear(&gpu, a.size.0, a.size.1, a.msaa)?
    } else {
        Offscreen::new(&gpu, a.size.0, a.size.1, a.msaa)?
    };
    let mut extra = Vec::new();
    for (i, (m, mat)) in cpu.extra.iter().enumerate() {
        extra.push((
            GpuMesh::new(&gpu, m, &format!("{} (material {})", cpu.mesh_name, i + 2))?,
            load(mat)?,
        ));
    }
    // Every object casts shadows, the relief mesh's parts from the bottom of their relief
    // (relief_render::shadow).
    let mut objects = vec![Object {
        mesh: &mesh,
        material: &material,
        model: cpu.model,
        casts_shadow: true,
        tiles: true,
    }];
    objects.extend(extra.iter().map(|(m, mat)| Object {
        mesh: m,
        material: mat,
        model: cpu.model,
        casts_shadow: true,
        tiles: true,
    }));
    let (props, notes) = upload_props(&gpu, &mut cpu.props, a.scene.strict)?;
    for note in notes {
        eprintln!("warning: {note}");
    }
    objects.extend(props.iter().zip(&cpu.props).map(|((m, mat), p)| Object {
        mesh: m,
        material: mat,
        model: p.model,
        casts_shadow: true,
        tiles: false,
    }));
    let scene = Scene {
        objects: &objects,
        camera: cpu.camera,
        lights: &cpu.lights,
        environment: environment.as_ref(),
        shading: cpu.shading,
        clear: a.scene.clear_color(),
        scissor: None,
        viewport: None,
    };
    let t1 = Instant::now();
    // What one technique draws: the view, or its heatmap with the legend below (steps, and
    // error against the CPU reference, whose figures go to stderr and --compare's labels).
    let size = a.size;
    let height_map = &cpu.material.height;
    // On the built-in quad the reference's rays come from the camera and the quad itself;
    // elsewhere they are the shader's own, read back (the tracing alone is checked).
    let rays = if a.scene.mesh == args::MeshSpec::Quad {
        relief_render::accuracy::ReferenceRays::Quad
    } else {
        relief_render::accuracy::ReferenceRays::Shader
    };
    // The reference's hits are the same for every technique of one view: traced once per view
    // (a turntable's frames are views of their own).
    let mut reference = None;
    let mut reference_view = None;
    // A turntable's frame, for its error lines.
    let frame = std::cell::Cell::new(None::<u32>);
    let mut draw = |target: &mut Offscreen,
                    s: &relief_render::Scene|
     -> Result<(image::RgbaImage, String)> {
        use relief_render::DebugView;
        if s.shading.debug == DebugView::Error {
            if reference_view != Some(s.camera) {
                reference = None;
                reference_view = Some(s.camera);
            }
            let (stats, errors) = relief_render::accuracy::hit_error(
                &gpu,
                s,
                height_map,
                (size.0, size.1),
                rays,
                &mut reference,
            )?;
            let prefix = frame
                .get()
                .map_or(String::new(), |k| format!("frame {k}: "));
            eprintln!(
                    "{prefix}{}: hit error mean {:.3}, p99 {:.3}, max {:.3} texels; {:.1}% over one texel",
                    s.shading.technique,
                    stats.mean,
                    stats.p99,
                    stats.max,
                    stats.over_one * 100.0
                );
            let img = relief_core::heatmap::error_heatmap(&errors, size.0, size.1);
            return Ok((img, format!("  p99 {:.2} texels", stats.p99)));
        }
        let img = image::RgbaImage::from_raw(size.0, size.1, target.render(&gpu, s)?)
            .expect("render size");
        if s.shading.debug != DebugView::Steps {
            return Ok((img, String::new()));
        }
        let ticks = [0.0, 16.0, 32.0, 48.0, 64.0].map(|t: f32| {
            let last = t == relief_core::heatmap::STEPS_FULL_SCALE;
            (t / 64.0, format!("{t:.0}{}", if last { "+" } else { "" }))
        });
        // With shadows, the shadow rays' reads are counted too (they cost as much).
        let title = match s.shading.shadows.for_technique(s.shading.technique) {
            relief_render::Shadows::Off => "height samples",
            _ => "height samples, view + shadow rays",
        };
        Ok((
            relief_core::heatmap::with_legend(&img, title, &ticks),
            String::new(),
        ))
    };
    // One frame, or a turntable's; or the linear radiance for EXR.
    let mut frames = Vec::new();
    let (mut width, mut height) = (size.0, size.1);
    let mut linear = Vec::new();
    for k in 0..a.turntable.map_or(1, |t| t.frames) {
        let scene = relief_render::Scene {
            camera: a
                .turntable
                .map_or(scene.camera, |t| t.camera(scene.camera, k)),
            ..scene
        };
        if a.turntable.is_some() {
            frame.set(Some(k));
        }
        if exr {
            linear = target.render_linear(&gpu, &scene)?;
            continue;
        }
        let (pixels, w, h) = if a.compare.is_empty() {
            let (img, _) = draw(&mut target, &scene)?;
            let (w, h) = img.dimensions();
            (img.into_raw(), w, h)
        } else {
            compare::tiles(
                &gpu,
                &mut target,
                &scene,
                &a.compare,
                (size.0, size.1),
                &mut draw,
            )?
        };
        (width, height) = (w, h);
        frames.push(pixels);
    }
    let t_render = t1.elapsed();
    // The error names the output path itself.
    if exr {
        relief_core::image_io::save_exr_rgba32f(&a.output, width, height, &linear)?;
    } else if a.turntable.is_some() {
        relief_core::image_io::save_apng_rgba8(&a.output, width, height, &frames, a.fps)?;
    } else {
        relief_core::image_io::save_png_rgba8(&a.output, width, height, &frames[0])?;
    }
    if a.verbose {
        eprintln!(
            "scene built in {:.1} ms, rendered and read back in {:.1} ms ({} {}, {} triangles)",
            t_load.as_secs_f64() * 1e3,
            t_render.as_secs_f64() * 1e3,
            cpu.mesh_name,
            cpu.shading.technique,
            cpu.mesh.triangle_count()
        );
    }
    let animation = match a.turntable {
        Some(t) => format!(", {} frames at {} fps", t.frames, a.fps),
        None if exr => ", linear RGBA float".to_string(),
        None => String::new(),
    };
    println!(
        "wrote {} ({}x{}{animation}, {} on {}, {})",
        a.output.display(),
        width,
        height,
        if a.compare.is_empty() {
            cpu.shading.technique.to_string()
        } else {
            a.compare
                .iter()
                .map(|t| t.name())
                .collect::<Vec<_>>()
                .join(" | ")
        },
        cpu.mesh_name,
        cpu.material.name
    );
    Ok(())
}

/// The GPU side of the --add objects: each part's mesh and material.
pub type PropUploads = Vec<(GpuMesh, GpuMaterial)>;

/// Uploads the --add objects, their maps first downscaled to the device's limit unless `strict`
/// (the notes say what was).
pub fn upload_props(
    gpu: &relief_render::Gpu,
    props: &mut [args::Prop],
    strict: bool,
) -> Result<(PropUploads, Vec<String>)> {
    let mut notes = Vec::new();
    let mut uploads = Vec::with_capacity(props.len());
    for p in props {
        if !strict {
            notes.extend(p.material.fit_within(gpu.max_texture_size()));
        }
        uploads.push((
            GpuMesh::new(gpu, &p.mesh, &p.name)?,
            GpuMaterial::new(gpu, &p.material)?,
        ));
    }
    Ok((uploads, notes))
}
