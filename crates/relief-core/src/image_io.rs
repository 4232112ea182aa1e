//! Image input and atomic PNG output.

use crate::error::{CoreError, Result};
use image::DynamicImage;
use std::path::{Path, PathBuf};

/// Opens and decodes an image (PNG, JPEG, TGA; the format is sniffed from the bytes, not trusted
/// from the extension). Missing files and corrupt data get distinct messages naming the path.
pub fn load_image(path: &Path) -> Result<DynamicImage> {
    if !path.exists() {
        return Err(CoreError::NotFound {
            path: path.to_owned(),
        });
    }
    let reader = image::ImageReader::open(path)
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
            reason: "unrecognised format (expected PNG, JPEG, TGA or EXR)".into(),
        });
    }
    reader.decode().map_err(|e| CoreError::BadImage {
        path: path.to_owned(),
        reason: e.to_string(),
    })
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

/// Writes `bytes` to `path` atomically: into a temp file beside it, then renamed over it. On any
/// failure the temp file is removed, so no partial output is ever left.
pub fn write_atomic(path: &Path, write: impl FnOnce(&Path) -> std::io::Result<()>) -> Result<()> {
    let tmp = temp_path_for(path);
    let result = write(&tmp).and_then(|_| std::fs::rename(&tmp, path));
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
