//! `relief texture compress`: maps to engine-ready KTX2 or DDS files, BC-compressed with their
//! mip chains ([`relief_core::texfile`]), in a batch.

use super::batch;
use anyhow::{bail, Result};
use relief_core::texfile::{Codec, Container, MapKind};
use relief_core::NormalY;
use std::path::{Path, PathBuf};

/// `relief texture compress`'s options.
#[derive(clap::Args, Debug)]
pub struct CompressArgs {
    #[command(flatten)]
    pub io: batch::Io,
    /// Container with --out-dir: ktx2 (Khronos KTX 2.0) or dds (DX10 header)
    #[arg(long, default_value = "ktx2", value_name = "ktx2|dds")]
    pub format: Container,
    /// What the maps are: albedo (sRGB colour), normal, height or data (ORM and other linear
    /// maps); default: guessed from each name as --material does (_albedo, _normal, _height...),
    /// data otherwise
    #[arg(long = "as", value_name = "KIND")]
    pub kind: Option<MapKind>,
    /// Codec: bc7, bc5, bc4, bc1, rgba8, rg8 or r16; default by kind: albedo bc7 (sRGB),
    /// normal bc5 (X, Y; Z rebuilt), height bc4, data bc7
    #[arg(long, value_name = "CODEC")]
    pub codec: Option<Codec>,
    /// Level 0 only (by default the whole mip chain, by relief's rules: colour in linear light,
    /// normals averaged and renormalised, heights averaged)
    #[arg(long)]
    pub no_mips: bool,
    /// BC7's search: ultrafast, veryfast, fast, basic or slow (each about twice the time of
    /// the one before for under 1 dB more)
    #[arg(long, default_value = "veryfast", value_name = "PROFILE")]
    pub quality: relief_core::texfile::Bc7Quality,
    /// Zstandard-supercompress the KTX2 levels at this level (1..=22)
    #[arg(long, value_name = "LEVEL", value_parser = clap::value_parser!(i32).range(1..=22))]
    pub zstd: Option<i32>,
    /// Green channel convention of input normal maps: up (OpenGL) or down (DirectX)
    #[arg(long, default_value = "up", value_name = "up|down")]
    pub normal_y: NormalY,
    /// Green channel convention to write normal maps in (default: the input's)
    #[arg(long, value_name = "up|down")]
    pub out_normal_y: Option<NormalY>,
}

pub fn run(a: &CompressArgs) -> Result<()> {
    let inputs = batch::expand(&a.io.inputs)?;
    let container = match &a.io.output {
        Some(o) => Container::of_path(o)
            .ok_or_else(|| anyhow::anyhow!("output {} must end in .ktx2 or .dds", o.display()))?,
        None => a.format,
    };
    if a.zstd.is_some() && container != Container::Ktx2 {
        bail!("--zstd supercompresses KTX2 levels; DDS has no supercompression");
    }
    let outputs = batch::outputs(
        &inputs,
        a.io.output.as_deref(),
        a.io.out_dir.as_deref(),
        batch::with_extension(container.extension()),
    )?;
    let jobs: Vec<(PathBuf, PathBuf, MapKind, Codec)> = inputs
        .into_iter()
        .zip(outputs)
        .map(|(i, o)| {
            let kind = a.kind.unwrap_or_else(|| MapKind::guess(&i));
            let codec = a.codec.unwrap_or(kind.default_codec());
            (i, o, kind, codec)
        })
        .collect();
    if a.io.dry_run {
        for (i, o, kind, codec) in &jobs {
            println!(
                "would write {} from {} ({}, {codec}{})",
                o.display(),
                i.display(),
                kind.name(),
                if a.no_mips {
                    ", level 0 only"
                } else {
                    ", mips"
                }
            );
        }
        return Ok(());
    }
    batch::make_dir(a.io.out_dir.as_deref())?;
    let y = (a.normal_y, a.out_normal_y.unwrap_or(a.normal_y));
    batch::run(
        &jobs,
        |(i, ..)| i.display().to_string(),
        |(input, output, kind, codec)| {
            compress_one(
                input, output, *kind, *codec, !a.no_mips, y, a.quality, container, a.zstd,
            )
        },
    )
}

/// Compresses one map and says what it wrote, how close level 0 came, and how fast.
#[allow(clippy::too_many_arguments)]
fn compress_one(
    input: &Path,
    output: &Path,
    kind: MapKind,
    codec: Codec,
    mips: bool,
    y: (NormalY, NormalY),
    quality: relief_core::texfile::Bc7Quality,
    container: Container,
    zstd: Option<i32>,
) -> Result<String> {
    let img = relief_core::image_io::load_image(input)?;
    let start = std::time::Instant::now();
    let (texture, quality) =
        relief_core::texfile::encode_at(&img, kind, codec, mips, y, quality, input)?;
    let seconds = start.elapsed().as_secs_f64();
    let bytes = relief_core::texfile::write(&texture, container, zstd)?;
    relief_core::image_io::write_atomic(output, |tmp| std::fs::write(tmp, &bytes))?;
    let psnr = if quality.psnr.is_finite() {
        format!("PSNR {:.1} dB", quality.psnr)
    } else {
        "exact".to_string()
    };
    let angle = quality
        .mean_angle
        .map_or(String::new(), |a| format!(", mean normal error {a:.2}°"));
    let mpx = texture.width as f64 * texture.height as f64 / 1e6;
    Ok(format!(
        "wrote {} ({}x{}, {}, {codec}{}, {} levels, {:.1} MiB): level 0 {psnr}{angle}; encoded in \
         {seconds:.2} s ({:.1} Mpx/s)",
        output.display(),
        texture.width,
        texture.height,
        kind.name(),
        if texture.srgb { " sRGB" } else { "" },
        texture.levels.len(),
        bytes.len() as f64 / (1u64 << 20) as f64,
        mpx / seconds.max(1e-9)
    ))
}
