//! `relief texture blend-normals`, `pack`, `seamless` and `normal-from-albedo`: making and
//! combining maps ([`relief_core::maptools`]).

use super::{batch, normal_image, parse_bits, save};
use anyhow::{bail, Result};
use relief_core::image_io::load_image;
use relief_core::maptools::{
    self, Channel, ChannelSource, NormalBlend, SeamlessKind, SeamlessMethod,
};
use relief_core::texfile::MapKind;
use relief_core::{Border, NormalMap, NormalY};
use std::path::{Path, PathBuf};

/// `relief texture blend-normals`.
#[derive(clap::Args, Debug)]
pub struct BlendNormalsArgs {
    /// The base normal map
    pub base: PathBuf,
    /// The detail normal map, laid over the base (tiled at its own texel size where the sizes
    /// differ)
    pub detail: PathBuf,
    /// Output PNG
    #[arg(short, long, value_name = "PATH")]
    pub output: PathBuf,
    /// rnm (reoriented normal mapping), udn, whiteout or linear (Barré-Brisebois & Hill 2012)
    #[arg(long, default_value = "rnm", value_name = "METHOD")]
    pub method: NormalBlend,
    /// How strongly the detail tilts: its slopes times F (0: none, 1: as it is)
    #[arg(
        long,
        default_value_t = 1.0,
        allow_hyphen_values = true,
        value_name = "F"
    )]
    pub strength: f32,
    /// Green channel convention of the base (and of the output): up (OpenGL) or down (DirectX)
    #[arg(long, default_value = "up", value_name = "up|down")]
    pub normal_y: NormalY,
    /// Green channel convention of the detail (default: the base's)
    #[arg(long, value_name = "up|down")]
    pub detail_normal_y: Option<NormalY>,
    /// Bits per channel of the output: 8 or 16
    #[arg(long, default_value = "8", value_name = "8|16", value_parser = parse_bits)]
    pub bits: u8,
}

pub fn blend_normals(a: &BlendNormalsArgs) -> Result<()> {
    crate::args::check_png_output(&a.output, &[&a.base, &a.detail])?;
    if !(a.strength.is_finite() && (0.0..=10.0).contains(&a.strength)) {
        bail!("--strength {} is not a number in 0..=10", a.strength);
    }
    let base = NormalMap::from_image(&load_image(&a.base)?, a.normal_y, &a.base)?;
    let dy = a.detail_normal_y.unwrap_or(a.normal_y);
    let detail = NormalMap::from_image(&load_image(&a.detail)?, dy, &a.detail)?;
    let out = maptools::blend_normal_maps(&base, &detail, a.method, a.strength);
    save(&a.output, &normal_image(&out, a.normal_y, a.bits))?;
    println!(
        "wrote {} ({}x{}, {:?} blend of {} over {}{}, strength {})",
        a.output.display(),
        out.width,
        out.height,
        a.method,
        a.detail.display(),
        a.base.display(),
        if (detail.width, detail.height) != (base.width, base.height) {
            format!(" (the detail's {}x{} tiled)", detail.width, detail.height)
        } else {
            String::new()
        },
        a.strength
    );
    Ok(())
}

/// `relief texture pack`.
#[derive(clap::Args, Debug)]
pub struct PackArgs {
    /// Red: a file (its luma), a file's channel (`rough.png:g`), a constant (`0.5`), or any of
    /// these inverted (`1-gloss.png`)
    #[arg(long = "r", value_name = "SRC")]
    pub red: Channel,
    /// Green, as --r
    #[arg(long = "g", value_name = "SRC")]
    pub green: Channel,
    /// Blue, as --r
    #[arg(long = "b", value_name = "SRC")]
    pub blue: Channel,
    /// Alpha, as --r (none: an RGB output)
    #[arg(long = "a", value_name = "SRC")]
    pub alpha: Option<Channel>,
    /// Output PNG
    #[arg(short, long, value_name = "PATH")]
    pub output: PathBuf,
    /// Resize every file to WxH first (needed when their sizes differ)
    #[arg(long, value_name = "WxH")]
    pub resize: Option<crate::args::Size>,
    /// Bits per channel of the output: 8 or 16
    #[arg(long, default_value = "8", value_name = "8|16", value_parser = parse_bits)]
    pub bits: u8,
}

pub fn pack(a: &PackArgs) -> Result<()> {
    let mut channels = vec![&a.red, &a.green, &a.blue];
    channels.extend(a.alpha.as_ref());
    let files: Vec<&Path> = channels
        .iter()
        .filter_map(|c| match &c.source {
            ChannelSource::File(p, _) => Some(p.as_path()),
            ChannelSource::Constant(_) => None,
        })
        .collect();
    crate::args::check_png_output(&a.output, &files)?;
    // Each file once, at one size.
    let mut loaded: Vec<(PathBuf, image::DynamicImage)> = Vec::new();
    for f in &files {
        if loaded.iter().all(|(p, _)| p != f) {
            let mut img = load_image(f)?;
            if let Some(crate::args::Size(w, h)) = a.resize {
                img = img.resize_exact(w, h, image::imageops::FilterType::Triangle);
            }
            loaded.push((f.to_path_buf(), img));
        }
    }
    let (w, h) = match (&a.resize, loaded.first()) {
        (Some(crate::args::Size(w, h)), _) => (*w, *h),
        (None, Some((_, img))) => (img.width(), img.height()),
        (None, None) => bail!("every channel is a constant: give a file for one, or --resize WxH"),
    };
    for (p, img) in &loaded {
        if (img.width(), img.height()) != (w, h) {
            bail!(
                "{} is {}x{} and {} is {w}x{h}: give --resize WxH to pack them at one size",
                p.display(),
                img.width(),
                img.height(),
                loaded[0].0.display()
            );
        }
    }
    let values: Vec<Vec<f32>> = channels
        .iter()
        .map(|c| {
            let v = match &c.source {
                ChannelSource::Constant(k) => vec![*k; (w * h) as usize],
                ChannelSource::File(p, ch) => {
                    let img = &loaded.iter().find(|(q, _)| q == p).unwrap().1;
                    maptools::channel_values(img, *ch)
                }
            };
            if c.invert {
                v.into_iter().map(|x| 1.0 - x).collect()
            } else {
                v
            }
        })
        .collect();
    let n = values.len();
    let interleaved =
        (0..(w * h) as usize).flat_map(|i| values.iter().map(move |v| v[i].clamp(0.0, 1.0)));
    let img = if a.bits == 16 {
        let data: Vec<u16> = interleaved.map(|v| (v * 65535.0).round() as u16).collect();
        if n == 4 {
            image::DynamicImage::ImageRgba16(image::ImageBuffer::from_raw(w, h, data).unwrap())
        } else {
            image::DynamicImage::ImageRgb16(image::ImageBuffer::from_raw(w, h, data).unwrap())
        }
    } else {
        let data: Vec<u8> = interleaved.map(|v| (v * 255.0).round() as u8).collect();
        if n == 4 {
            image::DynamicImage::ImageRgba8(image::ImageBuffer::from_raw(w, h, data).unwrap())
        } else {
            image::DynamicImage::ImageRgb8(image::ImageBuffer::from_raw(w, h, data).unwrap())
        }
    };
    save(&a.output, &img)?;
    println!(
        "wrote {} ({w}x{h}, {}, {}-bit)",
        a.output.display(),
        if n == 4 { "RGBA" } else { "RGB" },
        a.bits
    );
    Ok(())
}

/// `relief texture seamless`.
#[derive(clap::Args, Debug)]
pub struct SeamlessArgs {
    #[command(flatten)]
    pub io: batch::Io,
    /// blend (cross-fade with a copy offset by half), histogram (the same cross-fade keeping
    /// the contrast: Heitz & Neyret 2018) or mirror (the map and its mirror images, 2x each
    /// side)
    #[arg(long, default_value = "histogram", value_name = "METHOD")]
    pub method: SeamlessMethod,
    /// Width of the cross-faded bands at the edges, as a share of the map (0.01..=0.5)
    #[arg(long, default_value_t = 0.25, value_name = "F")]
    pub width: f32,
    /// What the maps are: albedo (blended in linear light), normal (as vectors), height or
    /// data (as stored); default: guessed from each name
    #[arg(long = "as", value_name = "KIND")]
    pub kind: Option<MapKind>,
    /// Green channel convention of normal maps: up (OpenGL) or down (DirectX)
    #[arg(long, default_value = "up", value_name = "up|down")]
    pub normal_y: NormalY,
}

pub fn seamless(a: &SeamlessArgs) -> Result<()> {
    if !(0.01..=0.5).contains(&a.width) {
        bail!(
            "--width {} is not a share of the map in 0.01..=0.5",
            a.width
        );
    }
    let inputs = batch::expand(&a.io.inputs)?;
    let outputs = batch::outputs(
        &inputs,
        a.io.output.as_deref(),
        a.io.out_dir.as_deref(),
        |i| {
            format!(
                "{}.png",
                i.file_stem().unwrap_or_default().to_string_lossy()
            )
        },
    )?;
    let jobs: Vec<(PathBuf, PathBuf)> = inputs.into_iter().zip(outputs).collect();
    let kind_of = |i: &Path| match a.kind.unwrap_or_else(|| MapKind::guess(i)) {
        MapKind::Albedo => SeamlessKind::Color,
        MapKind::Normal => SeamlessKind::Normal(a.normal_y),
        MapKind::Height | MapKind::Data => SeamlessKind::Data,
    };
    if batch::dry_run(a.io.dry_run, &jobs, |(i, _)| format!("{:?}", kind_of(i))) {
        return Ok(());
    }
    batch::make_dir(a.io.out_dir.as_deref())?;
    batch::run(
        &jobs,
        |(i, _)| i.display().to_string(),
        |(input, output)| {
            let img = load_image(input)?;
            let out = maptools::seamless(&img, kind_of(input), a.method, a.width)?;
            save(output, &out)?;
            Ok(format!(
                "wrote {} ({}x{}, {:?}, {:?})",
                output.display(),
                out.width(),
                out.height(),
                a.method,
                kind_of(input)
            ))
        },
    )
}

/// `relief texture normal-from-albedo`.
#[derive(clap::Args, Debug)]
pub struct NormalFromAlbedoArgs {
    #[command(flatten)]
    pub io: batch::Io,
    /// Detail larger than this many texels is taken for lighting, not relief (the high-pass)
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=1024), value_name = "TEXELS")]
    pub radius: u32,
    /// Dark is high (for materials whose crevices are bright)
    #[arg(long)]
    pub invert: bool,
    /// Depth of the estimated relief, in texture-coordinate units (as render's --height-scale)
    #[arg(long, default_value_t = relief_core::material::DEFAULT_HEIGHT_SCALE, value_name = "F")]
    pub height_scale: f32,
    /// Green channel convention of the output: up (OpenGL) or down (DirectX)
    #[arg(long, default_value = "up", value_name = "up|down")]
    pub normal_y: NormalY,
    /// Also write the estimated height map beside each normal map (NAME_height.png)
    #[arg(long)]
    pub with_height: bool,
}

/// `wall_albedo.png` → `wall`: the name without a colour-map suffix.
fn material_stem(input: &Path) -> String {
    let stem = input
        .file_stem()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned();
    for suffix in [
        "_albedo",
        "_basecolor",
        "_base_color",
        "_diffuse",
        "_color",
        "_col",
        "-albedo",
        "-diffuse",
    ] {
        if stem.to_ascii_lowercase().ends_with(suffix) {
            return stem[..stem.len() - suffix.len()].to_string();
        }
    }
    stem
}

pub fn normal_from_albedo(a: &NormalFromAlbedoArgs) -> Result<()> {
    super::check_height_scale(a.height_scale)?;
    let inputs = batch::expand(&a.io.inputs)?;
    let outputs = batch::outputs(
        &inputs,
        a.io.output.as_deref(),
        a.io.out_dir.as_deref(),
        |i| format!("{}_normal.png", material_stem(i)),
    )?;
    let height_path = |normal: &Path| {
        let name = normal.file_name().unwrap_or_default().to_string_lossy();
        let name = name.strip_suffix("_normal.png").map_or_else(
            || {
                format!(
                    "{}_height.png",
                    normal.file_stem().unwrap_or_default().to_string_lossy()
                )
            },
            |s| format!("{s}_height.png"),
        );
        normal.with_file_name(name)
    };
    let jobs: Vec<(PathBuf, PathBuf)> = inputs.into_iter().zip(outputs).collect();
    if batch::dry_run(a.io.dry_run, &jobs, |(_, o)| {
        if a.with_height {
            format!("and {}", height_path(o).display())
        } else {
            "normals".into()
        }
    }) {
        return Ok(());
    }
    batch::make_dir(a.io.out_dir.as_deref())?;
    batch::run(
        &jobs,
        |(i, _)| i.display().to_string(),
        |(input, output)| {
            let img = load_image(input)?;
            let height = maptools::height_from_albedo(&img, a.radius, a.invert);
            let normals = height.normals_at(a.height_scale, Border::Wrap);
            save(output, &normal_image(&normals, a.normal_y, 8))?;
            let mut line = format!(
                "wrote {} ({}x{}, an estimate: luma high-passed at {} texels, height scale {})",
                output.display(),
                normals.width,
                normals.height,
                a.radius,
                a.height_scale
            );
            if a.with_height {
                let hp = height_path(output);
                let img = image::DynamicImage::ImageLuma16(
                    image::ImageBuffer::from_raw(height.width, height.height, height.to_luma16())
                        .unwrap(),
                );
                save(&hp, &img)?;
                line.push_str(&format!(" and {}", hp.display()));
            }
            Ok(line)
        },
    )
}
