//! `relief texture`: tools for the maps themselves (no GPU but `ao --gpu`): derive a normal map from a height
//! map the way the renderer does, integrate a normal map back into a height map, convert a
//! normal map between the OpenGL and DirectX green conventions, pack a height map into a normal
//! map's alpha, check a normal map (channels, unnormalised or inward texels, which
//! convention it follows, and whether a height map agrees with it), export a built-in
//! material as a texture set, and compress maps to KTX2 / DDS ([`compress`]).

mod batch;
mod compress;
mod make;

/// A tool's report line, kept in `lines` (a batch prints each file's lines as it ends).
macro_rules! say {
    ($lines:ident, $($t:tt)*) => { $lines.push(format!($($t)*)) };
}

use crate::args::check_png_output;
use anyhow::{bail, Result};
use clap::Subcommand;
use relief_core::image_io::{load_image, write_atomic};
use relief_core::normal_map::{encode_texel, inspect};
use relief_core::{Border, HeightMap, NormalY};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct TextureArgs {
    #[command(subcommand)]
    pub tool: Tool,
}

#[derive(Subcommand, Debug)]
pub enum Tool {
    /// Compress maps to KTX2 or DDS for engines: BC7 (sRGB albedo, data), BC5 (normals), BC4 or
    /// R16 (heights), with mip chains by relief's rules; reports each level 0's PSNR (and a
    /// normal map's mean angular error); takes files, folders and globs
    ///
    /// --out-dir writes NAME.ktx2 (or NAME.dds with --format dds)
    Compress(compress::CompressArgs),
    /// Make maps tile: cross-fade with an offset copy (histogram-preserving by default, Heitz &
    /// Neyret 2018) or mirror; colour in linear light, normals as vectors
    ///
    /// --out-dir keeps each name (NAME.png)
    Seamless(make::SeamlessArgs),
    /// Lay a detail normal map over a base one: RNM, UDN, whiteout or linear (Barré-Brisebois &
    /// Hill 2012), the detail tiled where the sizes differ
    BlendNormals(make::BlendNormalsArgs),
    /// Pack channels into one image (ORM, MRA, roughness <-> smoothness): each from a file's
    /// luma or channel, a constant, or either inverted
    Pack(make::PackArgs),
    /// Estimate a normal map (and height map) from a photo or albedo, for materials without a
    /// height map: its luma high-passed, then derived as normal-from-height does (an estimate)
    ///
    /// --out-dir writes NAME_normal.png (and NAME_height.png), NAME without _albedo, _color...
    NormalFromAlbedo(make::NormalFromAlbedoArgs),
    /// Derive a tangent-space normal map from a height map (Sobel), exactly as `relief render`
    /// does when given --height alone, so lighting and parallax agree at the same height scale
    ///
    /// Inputs: height maps, grayscale PNG / JPEG / TGA / TIFF (8 or 16 bit) or float EXR /
    /// TIFF, 1 = top; --out-dir writes NAME_normal.png
    NormalFromHeight {
        #[command(flatten)]
        io: batch::Io,
        /// Depth of the height field in texture-coordinate units (as render's --height-scale)
        #[arg(long, allow_hyphen_values = true, default_value_t = relief_core::material::DEFAULT_HEIGHT_SCALE, value_name = "F")]
        height_scale: f32,
        /// Outside the map: wrap (tiling textures) or clamp (edge texels repeat)
        #[arg(long, default_value = "wrap", value_name = "wrap|clamp", value_parser = parse_border)]
        border: Border,
        /// Green channel convention of the output: up (OpenGL) or down (DirectX)
        #[arg(long, default_value = "up", value_name = "up|down")]
        normal_y: NormalY,
        /// Bits per channel of the output: 8 or 16
        #[arg(long, default_value = "8", value_name = "8|16", value_parser = parse_bits)]
        bits: u8,
        /// The input is a depth map (white = deepest): derive the normals of 1 - h
        #[arg(long)]
        invert_height: bool,
    },
    /// Integrate a normal map into a height map (least squares, exact Poisson solve on the tiling
    /// grid) for parallax with assets that ship only normals; prints the --height-scale that
    /// reproduces the map's slopes
    ///
    /// Inputs: normal maps, 2 to 4 channels, 8 or 16 bit; outputs 16-bit grayscale, 1 = top;
    /// --out-dir writes NAME_height.png
    HeightFromNormal {
        #[command(flatten)]
        io: batch::Io,
        /// Green channel convention of the input: up (OpenGL) or down (DirectX)
        #[arg(long, default_value = "up", value_name = "up|down")]
        normal_y: NormalY,
    },
    /// Pack a height map into a normal map's alpha channel (the layout of Tatarchuk's POM
    /// samples, which `relief render --normal` reads back as the height); RGB is kept as it is
    PackHeight {
        /// Normal map: PNG / JPEG / TGA / TIFF, 3 or 4 channels, 8 or 16 bit
        normal: PathBuf,
        /// Height map of the same size: grayscale, 1 = top
        height: PathBuf,
        /// Output PNG, RGBA at the normal map's bit depth (written to a temp file, then renamed)
        #[arg(short, long, value_name = "PATH")]
        output: PathBuf,
        /// The height input is a depth map (white = deepest): pack 1 - h
        #[arg(long)]
        invert_height: bool,
    },
    /// Bake a height map's ambient occlusion into a grayscale map (1 = open sky), as `relief
    /// render --ao` shades it: each texel's exact horizon in 8 azimuths, counting the relief
    /// within --radius. Linear values; the map tiles as the height map does
    ///
    /// Inputs: height maps, 1 = top; --out-dir writes NAME_ao.png
    Ao {
        #[command(flatten)]
        io: batch::Io,
        /// Depth of the height field in texture-coordinate units (as render's --height-scale)
        #[arg(long, allow_hyphen_values = true, default_value_t = relief_core::material::DEFAULT_HEIGHT_SCALE, value_name = "F")]
        height_scale: f32,
        /// How far from a texel the relief can hide its sky, in UV units (as render's --ao)
        #[arg(long, allow_hyphen_values = true, default_value_t = crate::args::DEFAULT_AO_RADIUS, value_parser = crate::args::parse_ao_radius, value_name = "RADIUS")]
        radius: f32,
        /// Azimuths of each texel's horizon, 1..=256: 8 as render's --ao takes them; more
        /// estimate the hemisphere's integral more closely, at their cost
        #[arg(long, default_value_t = relief_core::trace::AO_DIRECTIONS, value_parser = clap::value_parser!(u32).range(1..=256), value_name = "N")]
        directions: u32,
        /// Bits per channel of the output: 8 or 16
        #[arg(long, default_value = "16", value_name = "8|16", value_parser = parse_bits)]
        bits: u8,
        /// The input is a depth map (white = deepest): bake the occlusion of 1 - h
        #[arg(long)]
        invert_height: bool,
        /// Bake on the GPU (the renderer's own bake, in f32, 8 azimuths): faster than the CPU's
        /// f64 reference (4× on lavapipe for 1024², GPU start included), within 1e-3 of it
        #[arg(long)]
        gpu: bool,
    },
    /// Invert the green channel of a normal map, losslessly: OpenGL (Y up) <-> DirectX (Y down)
    ///
    /// Inputs: normal maps; the same channels and bit depth are written; --out-dir keeps each
    /// name
    FlipY {
        #[command(flatten)]
        io: batch::Io,
    },
    /// Write a built-in material's maps (albedo, normal, height) as PNGs named for
    /// `--material DIR` (NAME_albedo.png, NAME_normal.png, NAME_height.png), to use them
    /// elsewhere or as a starting point
    Export {
        /// bricks, steps, dunes or noise, at SIZE² texels (as render's --builtin)
        #[arg(value_name = "NAME[:SIZE]")]
        builtin: crate::args::BuiltinSpec,
        /// Folder to write into (made if missing; files of the same names are replaced)
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Height scale the normal map is derived for (as render's --height-scale)
        #[arg(long, allow_hyphen_values = true, default_value_t = relief_core::material::DEFAULT_HEIGHT_SCALE, value_name = "F")]
        height_scale: f32,
        /// Green channel convention of the normal map: up (OpenGL) or down (DirectX)
        #[arg(long, default_value = "up", value_name = "up|down")]
        normal_y: NormalY,
        /// Bits per channel of the normal map: 8 or 16 (the height map is always 16-bit)
        #[arg(long, default_value = "16", value_name = "8|16", value_parser = parse_bits)]
        bits: u8,
    },
    /// Report on a normal map: size, channels, bit depth, texels off unit length or pointing
    /// inward, the mean normal, which green convention it follows (from integrability) and
    /// whether it tiles; with --height, whether that height map agrees with it or is inverted
    /// (a depth map). Given a height map (one channel), its range, levels and tiling
    Check {
        /// Normal maps (PNG / JPEG / TGA / TIFF / KTX2 / DDS, 2 to 4 channels, 8 or 16 bit) or
        /// height maps: files, folders or globs
        #[arg(required = true, value_name = "INPUT")]
        inputs: Vec<PathBuf>,
        /// The material's height map, to compare its relief with the normal map's slopes
        #[arg(long, value_name = "PATH")]
        height: Option<PathBuf>,
    },
}

/// The tools' --height-scale: any finite depth, 0 included (a flat field).
fn check_height_scale(height_scale: f32) -> Result<()> {
    if !(height_scale.is_finite() && height_scale >= 0.0) {
        bail!("--height-scale {height_scale} is not a number >= 0");
    }
    Ok(())
}

fn parse_border(s: &str) -> Result<Border, String> {
    match s {
        "wrap" => Ok(Border::Wrap),
        "clamp" => Ok(Border::Clamp),
        _ => Err(format!("border `{s}` is not wrap or clamp")),
    }
}

fn parse_bits(s: &str) -> Result<u8, String> {
    match s {
        "8" => Ok(8),
        "16" => Ok(16),
        _ => Err(format!("bits `{s}` is not 8 or 16")),
    }
}

/// A normal map as an RGB image of `bits` per channel in the `y` convention.
fn normal_image(n: &relief_core::NormalMap, y: NormalY, bits: u8) -> image::DynamicImage {
    let encoded = n.texels.iter().map(|t| encode_texel(*t, y));
    if bits == 16 {
        let data: Vec<u16> = encoded
            .flat_map(|c| c.map(|v| (v * 65535.0).round() as u16))
            .collect();
        image::DynamicImage::ImageRgb16(
            image::ImageBuffer::from_raw(n.width, n.height, data).unwrap(),
        )
    } else {
        let data: Vec<u8> = encoded
            .flat_map(|c| c.map(|v| (v * 255.0).round() as u8))
            .collect();
        image::DynamicImage::ImageRgb8(
            image::ImageBuffer::from_raw(n.width, n.height, data).unwrap(),
        )
    }
}

fn save(path: &Path, img: &image::DynamicImage) -> Result<()> {
    write_atomic(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png)
            .map_err(std::io::Error::other)
    })?;
    Ok(())
}

pub fn run(a: &TextureArgs) -> Result<()> {
    match &a.tool {
        Tool::Compress(c) => compress::run(c)?,
        Tool::Seamless(c) => make::seamless(c)?,
        Tool::BlendNormals(c) => make::blend_normals(c)?,
        Tool::Pack(c) => make::pack(c)?,
        Tool::NormalFromAlbedo(c) => make::normal_from_albedo(c)?,
        Tool::NormalFromHeight {
            io,
            height_scale,
            border,
            normal_y,
            bits,
            invert_height,
        } => batch::each(
            io,
            batch::named("normal", &["_height", "_disp", "_displacement", "_depth"]),
            |input, output| {
                let mut lines: Vec<String> = Vec::new();
                check_png_output(output, &[input])?;
                check_height_scale(*height_scale)?;
                let h = HeightMap::load(input, *invert_height)?;
                let n = h.normals_at(*height_scale, *border);
                save(output, &normal_image(&n, *normal_y, *bits))?;
                say!(
                    lines,
                    "wrote {} ({}x{}, {bits}-bit, height scale {height_scale}, Y {})",
                    output.display(),
                    n.width,
                    n.height,
                    if *normal_y == NormalY::Up {
                        "up (OpenGL)"
                    } else {
                        "down (DirectX)"
                    }
                );
                Ok(lines.join("\n"))
            },
        )?,
        Tool::Ao {
            io,
            height_scale,
            radius,
            directions,
            bits,
            invert_height,
            gpu,
        } => batch::each(
            io,
            batch::named("ao", &["_height", "_disp", "_displacement", "_depth"]),
            |input, output| {
                let mut lines: Vec<String> = Vec::new();
                check_png_output(output, &[input])?;
                check_height_scale(*height_scale)?;
                if *radius <= 0.0 {
                    bail!("--radius {radius} leaves nothing to occlude: give a radius in (0, 1]");
                }
                let directions = *directions;
                if *gpu && directions != relief_core::trace::AO_DIRECTIONS {
                    bail!(
                    "--gpu bakes {} azimuths, as render's --ao does: drop --directions {directions} \
                     or --gpu",
                    relief_core::trace::AO_DIRECTIONS
                );
                }
                let h = HeightMap::load(input, *invert_height)?;
                if !*gpu {
                    crate::args::check_ao_bake_work(h.width, h.height, *radius as f64, directions)?;
                }
                let start = std::time::Instant::now();
                let (ao, on) = if *gpu {
                    (bake_on_gpu(&h, *height_scale, *radius)?, "the GPU")
                } else {
                    let ao = relief_core::trace::ambient_occlusion_map(
                        &h,
                        *height_scale as f64,
                        *radius as f64,
                        directions,
                    );
                    (ao, "the CPU")
                };
                let seconds = start.elapsed().as_secs_f64();
                let img = if *bits == 16 {
                    let data = ao
                        .iter()
                        .map(|v| (v.clamp(0.0, 1.0) * 65535.0).round() as u16);
                    image::DynamicImage::ImageLuma16(
                        image::ImageBuffer::from_raw(h.width, h.height, data.collect()).unwrap(),
                    )
                } else {
                    let data = ao.iter().map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
                    image::DynamicImage::ImageLuma8(
                        image::ImageBuffer::from_raw(h.width, h.height, data.collect()).unwrap(),
                    )
                };
                save(output, &img)?;
                let mean = ao.iter().map(|&v| v as f64).sum::<f64>() / ao.len() as f64;
                let least = ao.iter().copied().fold(1.0f32, f32::min);
                say!(lines,
                "wrote {} ({}x{}, {bits}-bit, height scale {height_scale}, radius {radius}, {directions} azimuths): ambient occlusion mean {mean:.3}, least {least:.3}, in {seconds:.1} s on {on}",
                output.display(),
                h.width,
                h.height
            );
                Ok(lines.join("\n"))
            },
        )?,
        Tool::Export {
            builtin,
            out,
            height_scale,
            normal_y,
            bits,
        } => {
            check_height_scale(*height_scale)?;
            std::fs::create_dir_all(out).map_err(|e| {
                anyhow::anyhow!("{}: cannot create the folder ({e})", out.display())
            })?;
            let m = builtin.material(*height_scale);
            let name = builtin.0.name();
            let (w, h) = m.albedo.dimensions();
            let albedo = image::DynamicImage::ImageRgba8(m.albedo.clone()).to_rgb8();
            let height = image::DynamicImage::ImageLuma16(
                image::ImageBuffer::from_raw(w, h, m.height.to_luma16()).unwrap(),
            );
            for (role, img) in [
                ("albedo", image::DynamicImage::ImageRgb8(albedo)),
                ("normal", normal_image(&m.normal, *normal_y, *bits)),
                ("height", height),
            ] {
                let path = out.join(format!("{name}_{role}.png"));
                save(&path, &img)?;
                println!("wrote {}", path.display());
            }
            println!(
                "{name}: {w}x{h}, normals for height scale {height_scale}, Y {}; render it \
                 with `relief render --material {} --height-scale {height_scale}{}`",
                if *normal_y == NormalY::Up {
                    "up"
                } else {
                    "down"
                },
                out.display(),
                if *normal_y == NormalY::Up {
                    ""
                } else {
                    " --normal-y down"
                }
            );
        }
        Tool::HeightFromNormal { io, normal_y } => batch::each(
            io,
            batch::named("height", &["_normal", "_nrm", "_norm"]),
            |input, output| {
                let mut lines: Vec<String> = Vec::new();
                check_png_output(output, &[input])?;
                let map =
                    relief_core::NormalMap::from_image(&load_image(input)?, *normal_y, input)?;
                let r = relief_core::integrate::height_from_normals(&map);
                let img = image::DynamicImage::ImageLuma16(
                    image::ImageBuffer::from_raw(map.width, map.height, r.height.to_luma16())
                        .unwrap(),
                );
                save(output, &img)?;
                say!(lines,
                "wrote {} ({}x{}, 16-bit); its slopes match the normal map at --height-scale {:.4}",
                output.display(),
                map.width,
                map.height,
                r.height_scale
            );
                say!(
                    lines,
                    "unmatched slope: {:.1}% of the RMS slope",
                    r.residual * 100.0
                );
                if r.residual > 0.3 {
                    say!(lines,
                    "warning: the normals are far from those of any height field; is the green \
                     convention right? (`relief texture check` tells; try --normal-y {})",
                    if *normal_y == NormalY::Up {
                        "down"
                    } else {
                        "up"
                    }
                );
                }
                let (mx, my) = r.mean_slope;
                if mx.hypot(my) > 0.02 {
                    say!(lines,
                    "warning: the map tilts as a whole (mean slope {mx:.3}, {my:.3}); a tiling \
                     height field cannot, so the tilt was dropped"
                );
                }
                Ok(lines.join("\n"))
            },
        )?,
        Tool::PackHeight {
            normal,
            height,
            output,
            invert_height,
        } => {
            check_png_output(output, &[normal, height])?;
            let img = load_image(normal)?;
            // Decoding checks the channels with the usual messages (a height map is refused).
            relief_core::NormalMap::from_image(&img, NormalY::Up, normal)?;
            if img.color().channel_count() < 3 {
                bail!(
                    "{}: an RG normal map has no room for a height channel; expected RGB or RGBA",
                    normal.display()
                );
            }
            let h = HeightMap::load(height, *invert_height)?;
            if (h.width, h.height) != (img.width(), img.height()) {
                bail!(
                    "{}: {}x{} does not match normal map {} ({}x{}); resize one of them first",
                    height.display(),
                    h.width,
                    h.height,
                    normal.display(),
                    img.width(),
                    img.height()
                );
            }
            let sixteen = img.color().bytes_per_pixel() / img.color().channel_count() >= 2;
            let packed = if sixteen {
                let mut rgba = img.to_rgba16();
                for (p, v) in rgba.pixels_mut().zip(h.to_luma16()) {
                    p[3] = v;
                }
                image::DynamicImage::ImageRgba16(rgba)
            } else {
                let mut rgba = img.to_rgba8();
                for (p, v) in rgba.pixels_mut().zip(&h.data) {
                    p[3] = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
                }
                image::DynamicImage::ImageRgba8(rgba)
            };
            save(output, &packed)?;
            println!(
                "wrote {} ({}x{}, RGBA {}-bit: normal in RGB, height in alpha)",
                output.display(),
                h.width,
                h.height,
                if sixteen { 16 } else { 8 }
            );
        }
        Tool::FlipY { io } => batch::each(io, batch::with_extension("png"), |input, output| {
            let mut lines: Vec<String> = Vec::new();
            check_png_output(output, &[input])?;
            let img = load_image(input)?;
            // Decoding checks the channel count with the usual message (a height map is refused).
            relief_core::NormalMap::from_image(&img, NormalY::Up, input)?;
            let flipped = flip_green(img);
            save(output, &flipped)?;
            say!(
                lines,
                "wrote {} (green inverted: OpenGL <-> DirectX)",
                output.display()
            );
            Ok(lines.join("\n"))
        })?,
        Tool::Check { inputs, height } => {
            let inputs = batch::expand(inputs)?;
            batch::run(
                &inputs,
                |i| i.display().to_string(),
                |input| {
                    let input = input.as_path();
                    let img = relief_core::image_io::load_height_image(input)?;
                    if is_height_image(&img) {
                        if height.is_some() {
                            anyhow::bail!(
                                "{} is a height map (one channel): give the normal map first, \
                         `relief texture check NORMAL --height {}`",
                                input.display(),
                                input.display()
                            );
                        }
                        return check_height(&img, input).map(|()| String::new());
                    }
                    let s = inspect(&img, input)?;
                    let pct = |x: f64| format!("{:.2}%", x * 100.0);
                    println!(
                        "{}: {}x{}, {} channels, {}-bit",
                        input.display(),
                        s.width,
                        s.height,
                        s.channels,
                        s.bits
                    );
                    println!(
                        "mean normal ({:.3}, {:.3}, {:.3})",
                        s.mean.x, s.mean.y, s.mean.z
                    );
                    // The test `relief render` warns with (a steep tangent-space map's mean z may be
                    // small; its mean does not lean).
                    if let Some(why) = &s.suspicion {
                        println!("warning: {why}");
                    }
                    if s.channels >= 3 {
                        println!("off unit length by > 0.1: {}", pct(s.not_unit));
                        println!("pointing into the surface (z < 0): {}", pct(s.inward));
                    } else {
                        println!(
                            "two channels: z is rebuilt from x and y (always unit, facing out)"
                        );
                    }
                    let e = s.evidence;
                    let verdict = match e.verdict() {
                Some(NormalY::Up) => "Y up (OpenGL, glTF, Blender): use --normal-y up",
                Some(NormalY::Down) => {
                    "Y down (DirectX, Unreal): use --normal-y down, or convert with `relief texture flip-y`"
                }
                None => "cannot tell (too flat, or its slopes vary along one axis only)",
            };
                    println!(
                "green convention: {verdict} (integrability residual: up {:.3e}, down {:.3e})",
                e.residual_up, e.residual_down
            );
                    let normals = relief_core::NormalMap::from_image(&img, NormalY::Up, input)?;
                    print_tiling(
                        relief_core::tiling::normal_seams(&normals),
                        relief_core::tiling::NORMAL_FLOOR,
                        "",
                    );
                    if let Some(hp) = height {
                        check_against_height(&img, input, hp)?;
                        let h = HeightMap::load(hp, false)?;
                        let what = format!("height map {}: ", hp.display());
                        print_tiling(
                            relief_core::tiling::height_seams(&h),
                            relief_core::tiling::HEIGHT_FLOOR,
                            &what,
                        );
                    }
                    Ok(String::new())
                },
            )?;
        }
    }
    Ok(())
}

/// Whether `check` reads an image as a height map: one grey channel (with alpha or not), or
/// grey floats (EXR, TIFF).
fn is_height_image(img: &image::DynamicImage) -> bool {
    use image::ColorType as C;
    match img.color() {
        C::L8 | C::L16 | C::La8 | C::La16 => true,
        C::Rgb32F | C::Rgba32F => img
            .to_rgb32f()
            .pixels()
            .all(|p| (p[0] - p[1]).abs() <= 1e-4 && (p[0] - p[2]).abs() <= 1e-4),
        _ => false,
    }
}

/// `check` of a height map: size, depth, range, the levels it uses and how deep one level is
/// at the default height scale (an 8-bit map's terraces show at grazing angles), and tiling.
fn check_height(img: &image::DynamicImage, input: &Path) -> Result<()> {
    let h = HeightMap::from_image(img, input)?;
    let channels = img.color().channel_count();
    let bits = img.color().bytes_per_pixel() / channels * 8;
    println!(
        "{}: {}x{}, {} channel{}, {}-bit, a height map",
        input.display(),
        h.width,
        h.height,
        channels,
        if channels == 1 { "" } else { "s" },
        bits
    );
    let (lo, hi) = h
        .data
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    println!("range {lo:.4}..{hi:.4} (1 = top)");
    if hi - lo < 1e-6 {
        println!("flat: a constant height map gives no parallax");
    }
    if bits <= 16 {
        let mut levels: Vec<u32> = h
            .data
            .iter()
            .map(|v| (v * 65535.0).round() as u32)
            .collect();
        levels.sort_unstable();
        levels.dedup();
        // One level's depth in texels at the default scale, and along a ray seen at 80°.
        let step = relief_core::material::DEFAULT_HEIGHT_SCALE as f64 * h.width as f64
            / ((1u32 << bits) - 1) as f64;
        let texels = |x: f64| {
            if x >= 0.001 {
                format!("{x:.3}")
            } else {
                format!("{x:.1e}")
            }
        };
        println!(
            "{} levels used; one {bits}-bit level is {} texel deep at --height-scale {} \
             ({} along a ray seen 80° off the normal{})",
            levels.len(),
            texels(step),
            relief_core::material::DEFAULT_HEIGHT_SCALE,
            texels(step * 80f64.to_radians().tan()),
            if bits == 8 && step * 80f64.to_radians().tan() > 1.0 {
                ": parallax at grazing angles shows its terraces; a 16-bit map has none"
            } else {
                ""
            }
        );
    }
    print_tiling(
        relief_core::tiling::height_seams(&h),
        relief_core::tiling::HEIGHT_FLOOR,
        "",
    );
    Ok(())
}

/// The tiling line of `check`: whether a map's right edge follows on its left and its bottom on
/// its top as its neighbouring texels do (`relief_core::tiling`).
fn print_tiling(seams: relief_core::tiling::Seams, floor: f64, what: &str) {
    match seams.describe(floor) {
        None => println!(
            "{what}tiling: seamless (across each edge it steps no more than twice as much as \
             between neighbouring texels)"
        ),
        Some(d) => println!(
            "{what}tiling: it does not tile ({d}): tiled (--uv-scale) its seams show as lines"
        ),
    }
}

/// The `check --height` lines: the normal map (read as OpenGL, Y up) against the height map's
/// gradient, per axis ([`relief_core::consistency`]).
fn check_against_height(img: &image::DynamicImage, input: &Path, hp: &Path) -> Result<()> {
    use relief_core::consistency::{compare, Finding};
    let normal = relief_core::NormalMap::from_image(img, NormalY::Up, input)?;
    let height = HeightMap::load(hp, false)?;
    let a = compare(&height, &normal);
    let verdict = match a.finding() {
        Finding::Agree => "agrees with the normal map read as Y up (OpenGL)",
        Finding::GreenFlipped => {
            "agrees with the normal map read as Y down (DirectX): use --normal-y down"
        }
        Finding::HeightInverted => {
            "is inverted against the normal map (a depth map, white = deep): use --invert-height"
        }
        Finding::HeightInvertedAndGreenFlipped => {
            "is inverted (a depth map), and the normal map is Y down (DirectX): use \
             --invert-height --normal-y down"
        }
        Finding::HeightInvertedOrGreenFlipped => {
            "disagrees with the normal map read as Y up: either it is a depth map \
             (--invert-height) or the normal map is Y down (--normal-y down); its relief varies \
             along one axis only, which cannot tell them apart"
        }
        Finding::NoEvidence => {
            "does not correlate with the normal map (flat, or not the same material's maps)"
        }
    };
    println!(
        "height map {}: {verdict} (slope correlation {})",
        hp.display(),
        a.describe()
    );
    if let Some(s) = a.height_scale {
        println!(
            "the normal map's slopes match this height map at --height-scale {s:.5} (UV units)"
        );
    }
    Ok(())
}

/// The image with its green channel inverted (`max - g`), every other channel and the bit depth
/// kept. For an RG (luma + alpha) image the second channel is green.
fn flip_green(mut img: image::DynamicImage) -> image::DynamicImage {
    use image::DynamicImage as D;
    fn invert<T: Copy + std::ops::Sub<Output = T>>(data: &mut [T], channels: usize, max: T) {
        data.iter_mut()
            .skip(1)
            .step_by(channels)
            .for_each(|g| *g = max - *g);
    }
    match &mut img {
        D::ImageLumaA8(b) => invert(b, 2, 255u8),
        D::ImageRgb8(b) => invert(b, 3, 255u8),
        D::ImageRgba8(b) => invert(b, 4, 255u8),
        D::ImageLumaA16(b) => invert(b, 2, 65535u16),
        D::ImageRgb16(b) => invert(b, 3, 65535u16),
        D::ImageRgba16(b) => invert(b, 4, 65535u16),
        // Float or other layouts: through 16-bit RGBA.
        other => return flip_green(D::ImageRgba16(other.to_rgba16())),
    }
    img
}

/// `relief texture ao --gpu`: the renderer's ambient occlusion bake of `h`, read back.
fn bake_on_gpu(h: &HeightMap, height_scale: f32, radius: f32) -> Result<Vec<f32>> {
    use relief_render::{Backend, Gpu, GpuMaterial, Renderer};
    let gpu = Gpu::new(Backend::Auto)?;
    let max = gpu.max_texture_size();
    if h.width > max || h.height > max {
        bail!(
            "the height map's {}×{} exceeds this device's texture limit of {max}: bake it without \
             --gpu",
            h.width,
            h.height
        );
    }
    let material = relief_core::procedural::material_from_height("ao", h.clone(), height_scale);
    let material = GpuMaterial::new(&gpu, &material)?;
    let mut renderer = Renderer::new(&gpu, relief_render::OFFSCREEN_FORMAT, 1);
    Ok(renderer.bake_ambient_occlusion(&gpu, &material, height_scale, radius)?)
}
