//! Image input and atomic PNG, APNG and EXR output.

use crate::error::{CoreError, Result};
use image::DynamicImage;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Bytes relief holds per texel of a map on its way from the decoder to the GPU, beyond the
/// decoded image itself: the linear floats or unit vectors a map becomes (a normal map's texels
/// are three f32), its CPU mips and pyramid, and the upload's staging copy. An estimate from the
/// loads measured (a 4096² material of three maps peaked at about 33 bytes per texel per map),
/// rounded up.
pub const WORKING_BYTES_PER_TEXEL: u64 = 40;

/// The memory budget of one image's load, in bytes (0: not set, [`default_memory_budget`]).
static MEMORY_BUDGET: AtomicU64 = AtomicU64::new(0);

/// Sets the memory one image's load may take (`--max-memory`): a map whose decoded size and
/// working copies ([`WORKING_BYTES_PER_TEXEL`]) would exceed it is refused before it is decoded.
pub fn set_memory_budget(bytes: u64) {
    MEMORY_BUDGET.store(bytes, Ordering::Relaxed);
}

/// The memory one image's load may take: [`set_memory_budget`]'s, or by default half of the
/// machine's memory.
pub fn memory_budget() -> u64 {
    match MEMORY_BUDGET.load(Ordering::Relaxed) {
        0 => default_memory_budget(),
        b => b,
    }
}

/// Half of the machine's memory (Linux: `MemTotal` of /proc/meminfo), or 8 GiB where it cannot
/// be read.
pub fn default_memory_budget() -> u64 {
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        m.lines()
            .find_map(|l| l.strip_prefix("MemTotal:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .map(|kib| kib * 1024)
    });
    total.map_or(8 << 30, |t| t / 2)
}

/// Refuses an image of `width`×`height` whose load (`decoded` bytes from the decoder plus the
/// working copies) would exceed the memory budget, naming `path`, the size and the flag.
pub fn check_image_budget(path: &Path, width: u32, height: u32, decoded: u64) -> Result<()> {
    let texels = width as u64 * height as u64;
    let need = decoded.saturating_add(texels.saturating_mul(WORKING_BYTES_PER_TEXEL));
    let budget = memory_budget();
    if need > budget {
        return Err(CoreError::OverBudget {
            path: path.to_owned(),
            width,
            height,
            need,
            budget,
        });
    }
    Ok(())
}

/// What one image's load takes, as its header tells: its width, height and the bytes
/// [`check_image_budget`] counts. `None` where the header cannot be read (the load itself then
/// says why).
pub fn image_need(path: &Path) -> Option<(u32, u32, u64)> {
    let decoder = image::ImageReader::open(path)
        .ok()?
        .with_guessed_format()
        .ok()?
        .into_decoder()
        .ok()?;
    let (w, h) = image::ImageDecoder::dimensions(&decoder);
    let texels = w as u64 * h as u64;
    let need = image::ImageDecoder::total_bytes(&decoder)
        .saturating_add(texels.saturating_mul(WORKING_BYTES_PER_TEXEL));
    Some((w, h, need))
}

/// Refuses images loaded together (a material's maps, decoded at once) whose loads would
/// together exceed the memory budget, though each may fit alone ([`check_image_budget`]
/// checks each one). Only the headers are read.
pub fn check_set_budget(paths: &[&Path]) -> Result<()> {
    let needs: Vec<(&Path, u32, u32, u64)> = paths
        .iter()
        .filter_map(|p| image_need(p).map(|(w, h, n)| (*p, w, h, n)))
        .collect();
    let need = needs.iter().fold(0u64, |sum, m| sum.saturating_add(m.3));
    let budget = memory_budget();
    if needs.len() > 1 && need > budget {
        let maps = needs
            .iter()
            .map(|(p, w, h, _)| format!("{} ({w}×{h})", p.display()))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(CoreError::SetOverBudget { maps, need, budget });
    }
    Ok(())
}

/// Whether `path` begins as a KTX2 or DDS file (its first 12 bytes; false where it cannot be
/// read).
pub fn is_texture_file(path: &Path) -> bool {
    let mut magic = [0u8; 12];
    std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut magic))
        .is_ok_and(|n| crate::texfile::sniff(&magic[..n]).is_some())
}

/// A KTX2 or DDS file (sniffed from its first bytes), read whole and checked
/// ([`crate::texfile::read`]); `None` for any other file. Its level 0 is what relief draws
/// (decoded on the CPU; relief builds its own mip chain from it).
pub fn read_texture_file(path: &Path) -> Result<Option<crate::texfile::Texture>> {
    let io = |source| CoreError::Io {
        path: path.to_owned(),
        source,
    };
    if !is_texture_file(path) {
        return Ok(None);
    }
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > memory_budget() {
        return Err(CoreError::BadImage {
            path: path.to_owned(),
            reason: format!(
                "a texture file of {:.1} GiB, over the memory budget of {:.1} GiB; raise \
                 --max-memory",
                len as f64 / (1u64 << 30) as f64,
                memory_budget() as f64 / (1u64 << 30) as f64
            ),
        });
    }
    let bytes = std::fs::read(path).map_err(io)?;
    crate::texfile::read(path, &bytes).map(Some)
}

/// Opens and decodes an image (PNG, JPEG, TGA, TIFF, EXR, and level 0 of a KTX2 or DDS texture;
/// the format is sniffed from the bytes, not trusted from the extension). Missing files and
/// corrupt data get distinct messages naming the path.
/// The header is read first: an image whose load would exceed the memory budget
/// ([`check_image_budget`]) is refused before any pixel is decoded, and the decoder may
/// allocate no more than the budget.
pub fn load_image(path: &Path) -> Result<DynamicImage> {
    if !path.exists() {
        return Err(CoreError::NotFound {
            path: path.to_owned(),
        });
    }
    if let Some(texture) = read_texture_file(path)? {
        return Ok(texture.to_image());
    }
    let mut reader = image::ImageReader::open(path)
        .map_err(|source| CoreError::Io {
            path: path.to_owned(),
            source,
        })?
        .with_guessed_format()
        .map_err(|source| CoreError::Io {
            path: path.to_owned(),
            source,
        })?;
    if reader.format().is_none() {
        return Err(CoreError::BadImage {
            path: path.to_owned(),
            reason: "unrecognised format (expected PNG, JPEG, TGA, TIFF or EXR)".into(),
        });
    }
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(memory_budget());
    reader.limits(limits);
    let bad = |e: image::ImageError| CoreError::BadImage {
        path: path.to_owned(),
        reason: e.to_string(),
    };
    let decoder = reader.into_decoder().map_err(bad)?;
    let (width, height) = image::ImageDecoder::dimensions(&decoder);
    check_image_budget(
        path,
        width,
        height,
        image::ImageDecoder::total_bytes(&decoder),
    )?;
    DynamicImage::from_decoder(decoder).map_err(bad)
}

/// [`load_image`] for a height map: also one-channel float (32 or 64 bit) and 32-bit integer
/// TIFFs, as sculpting and terrain tools often write heights and displacement, which `image`
/// does not decode; they come back as grey RGB32F, for the float path of
/// [`crate::HeightMap::from_image`] (which maps a range outside 0..1 onto it, as for EXR).
pub fn load_height_image(path: &Path) -> Result<DynamicImage> {
    match load_image(path) {
        Err(CoreError::BadImage { reason, .. }) if is_tiff(path) => {
            gray_tiff(path).map_err(|e| CoreError::BadImage {
                path: path.to_owned(),
                reason: format!("{reason}; as a one-channel TIFF: {e}"),
            })
        }
        other => other,
    }
}

fn is_tiff(path: &Path) -> bool {
    let mut magic = [0u8; 4];
    std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut magic))
        .is_ok()
        && (magic == *b"II*\0" || magic == *b"MM\0*")
}

/// A one-channel TIFF's samples as grey RGB32F: floats as they are, integers over their range.
fn gray_tiff(path: &Path) -> std::result::Result<DynamicImage, String> {
    use tiff::decoder::{Decoder, DecodingResult};
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut d = Decoder::new(std::io::BufReader::new(file)).map_err(|e| e.to_string())?;
    let (w, h) = d.dimensions().map_err(|e| e.to_string())?;
    // Four bytes a sample as read, and the grey RGB floats it becomes.
    check_image_budget(path, w, h, w as u64 * h as u64 * 16).map_err(|e| e.to_string())?;
    let ct = d.colortype().map_err(|e| e.to_string())?;
    if !matches!(ct, tiff::ColorType::Gray(_)) {
        return Err(format!("its samples are {ct:?}, not one grey channel"));
    }
    let values: Vec<f32> = match d.read_image().map_err(|e| e.to_string())? {
        DecodingResult::F32(v) => v,
        DecodingResult::F64(v) => v.into_iter().map(|x| x as f32).collect(),
        DecodingResult::F16(v) => v.into_iter().map(f32::from).collect(),
        DecodingResult::U32(v) => v.into_iter().map(|x| x as f32 / u32::MAX as f32).collect(),
        DecodingResult::U16(v) => v.into_iter().map(|x| x as f32 / 65535.0).collect(),
        DecodingResult::U8(v) => v.into_iter().map(|x| x as f32 / 255.0).collect(),
        _ => {
            return Err(format!(
                "its {ct:?} samples are of a kind relief does not read"
            ))
        }
    };
    if values.len() != (w * h) as usize {
        return Err(format!("{} samples for {w}×{h} texels", values.len()));
    }
    let rgb: Vec<f32> = values.iter().flat_map(|&v| [v, v, v]).collect();
    let img = image::Rgb32FImage::from_raw(w, h, rgb).ok_or("size")?;
    Ok(DynamicImage::ImageRgb32F(img))
}

/// The temp file used while writing `path`: same folder (so the rename is atomic), hidden, and
/// unique per process.
pub fn temp_path_for(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// The temp files being written now ([`write_atomic`]), for [`remove_partial_outputs`].
static IN_PROGRESS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn in_progress() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    // A writer that panicked leaves the list as it was; it is still the right list.
    IN_PROGRESS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes the temp files of every [`write_atomic`] under way, returning how many were there:
/// what an interrupt handler (Ctrl-C) calls before the process exits, so an interrupted write
/// leaves neither a partial output nor a hidden temp file. The list stays locked until the
/// process ends (`hold`), so no write starts or renames in between.
pub fn remove_partial_outputs(hold: bool) -> usize {
    let mut list = in_progress();
    let removed = list
        .iter()
        .filter(|tmp| std::fs::remove_file(tmp).is_ok())
        .count();
    list.clear();
    if hold {
        std::mem::forget(list);
    }
    removed
}

/// Writes `bytes` to `path` atomically: into a temp file beside it, then renamed over it. On any
/// failure the temp file is removed, so no partial output is ever left; an interrupt while it
/// writes removes it too ([`remove_partial_outputs`]).
pub fn write_atomic(path: &Path, write: impl FnOnce(&Path) -> std::io::Result<()>) -> Result<()> {
    let tmp = temp_path_for(path);
    in_progress().push(tmp.clone());
    let result = write(&tmp).and_then(|_| std::fs::rename(&tmp, path));
    in_progress().retain(|t| *t != tmp);
    if let Err(source) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(CoreError::Write {
            path: path.to_owned(),
            source,
        });
    }
    Ok(())
}

/// Saves tightly packed RGBA8 pixels as a PNG, atomically.
pub fn save_png_rgba8(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<()> {
    assert_eq!(rgba.len(), (width * height * 4) as usize);
    write_atomic(path, |tmp| {
        image::save_buffer_with_format(
            tmp,
            rgba,
            width,
            height,
            image::ExtendedColorType::Rgba8,
            image::ImageFormat::Png,
        )
        .map_err(std::io::Error::other)
    })
}

/// Saves linear RGBA as 32-bit float OpenEXR (four floats a pixel, top row first), atomically:
/// radiance as rendered, unclamped and not sRGB-encoded.
pub fn save_exr_rgba32f(path: &Path, width: u32, height: u32, rgba: &[f32]) -> Result<()> {
    assert_eq!(rgba.len(), (width * height * 4) as usize);
    let img = image::Rgba32FImage::from_raw(width, height, rgba.to_vec()).expect("sized above");
    write_atomic(path, |tmp| {
        img.save_with_format(tmp, image::ImageFormat::OpenExr)
            .map_err(std::io::Error::other)
    })
}

/// Saves frames of tightly packed RGBA8 pixels, all `width × height`, as an animated PNG
/// (APNG: the PNG of the first frame, which viewers without animation show, and the others
/// after it; W3C PNG 3rd edition §4.3), looping forever at `fps` frames a second, atomically.
pub fn save_apng_rgba8(
    path: &Path,
    width: u32,
    height: u32,
    frames: &[Vec<u8>],
    fps: f32,
) -> Result<()> {
    assert!(!frames.is_empty());
    for f in frames {
        assert_eq!(f.len(), (width * height * 4) as usize);
    }
    // The delay as a fraction num / den of a second, den = 1000 (milliseconds), at least 1 ms.
    let delay_ms = (1000.0 / fps).round().clamp(1.0, u16::MAX as f32) as u16;
    write_atomic(path, |tmp| {
        let file = std::io::BufWriter::new(std::fs::File::create(tmp)?);
        let mut encoder = png::Encoder::new(file, width, height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        let err = std::io::Error::other;
        encoder.set_animated(frames.len() as u32, 0).map_err(err)?;
        encoder.set_frame_delay(delay_ms, 1000).map_err(err)?;
        let mut writer = encoder.write_header().map_err(err)?;
        for f in frames {
            writer.write_image_data(f).map_err(err)?;
        }
        writer.finish().map_err(err)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_and_corrupt_files_are_told_apart() {
        let dir = std::env::temp_dir().join(format!("relief-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("nope.png");
        let e = load_image(&missing).unwrap_err().to_string();
        assert!(e.contains("nope.png") && e.contains("not found"), "{e}");
        let corrupt = dir.join("bad.png");
        std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nthis is not a png").unwrap();
        let e = load_image(&corrupt).unwrap_err().to_string();
        assert!(
            e.contains("bad.png") && e.contains("not a readable image"),
            "{e}"
        );
        let text = dir.join("text.dat");
        std::fs::write(&text, b"hello").unwrap();
        let e = load_image(&text).unwrap_err().to_string();
        assert!(e.contains("unrecognised format"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn animated_pngs_hold_every_frame_in_order() {
        let dir = std::env::temp_dir().join(format!("relief-apng-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("a.png");
        let frames: Vec<Vec<u8>> = (0..5u8)
            .map(|k| {
                (0..3 * 2 * 4)
                    .map(|i| (i as u8).wrapping_mul(7) ^ (k * 40))
                    .collect()
            })
            .collect();
        save_apng_rgba8(&out, 3, 2, &frames, 25.0).unwrap();
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let control = reader.info().animation_control.unwrap();
        assert_eq!((control.num_frames, control.num_plays), (5, 0));
        let fc = reader.info().frame_control.unwrap();
        assert_eq!((fc.delay_num, fc.delay_den), (40, 1000));
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        for want in &frames {
            let info = reader.next_frame(&mut buf).unwrap();
            assert_eq!(&buf[..info.buffer_size()], &want[..]);
        }
        // A plain decoder sees the first frame.
        assert_eq!(image::open(&out).unwrap().to_rgba8().into_raw(), frames[0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn atomic_write_leaves_nothing_on_failure() {
        let dir = std::env::temp_dir().join(format!("relief-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("o.png");
        let r = write_atomic(&out, |tmp| {
            std::fs::write(tmp, b"partial")?;
            Err(std::io::Error::other("boom"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        save_png_rgba8(&out, 1, 1, &[1, 2, 3, 255]).unwrap();
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
