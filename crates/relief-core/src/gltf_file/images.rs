//! A glTF's images: which one a texture shows (its own source, or `EXT_texture_webp`'s),
//! their sizes from their headers (checked together against the budget before any is
//! decoded), and their decoding, each named on failure.

use super::checks::{check_uri, percent_decode};
use super::{bad, resource_error, to_dynamic};
use crate::error::Result;
use image::DynamicImage;
use std::path::{Path, PathBuf};

/// Where a glTF's images are read from: the folder its relative URIs start in, and its
/// buffers (for images in buffer views).
pub(super) struct Images<'a> {
    pub(super) base: &'a Path,
    pub(super) buffers: &'a [gltf::buffer::Data],
    pub(super) doc: &'a gltf::Document,
}

impl Images<'_> {
    /// The image texture `tex` shows: its `EXT_texture_webp` source where it has one (the
    /// extension's image is the one meant; `source` is then a PNG or JPEG fallback, or
    /// absent), else its `source`.
    /// None where the texture has neither: a KHR_texture_basisu texture without a fallback.
    pub(super) fn of<'d>(
        &'d self,
        path: &Path,
        tex: &gltf::Texture<'d>,
    ) -> Result<Option<gltf::Image<'d>>> {
        if let Some(i) = tex
            .extension_value("EXT_texture_webp")
            .and_then(|e| e.get("source"))
        {
            return i
                .as_u64()
                .and_then(|i| self.doc.images().nth(i as usize))
                .map(Some)
                .ok_or_else(|| {
                    bad(
                        path,
                        format!(
                            "texture {}: EXT_texture_webp names image {i}, which does not exist",
                            tex.index()
                        ),
                    )
                });
        }
        // Validated: a texture without a source of its own is an extension's (validated()).
        let own = self.doc.as_json().textures[tex.index()].source.value();
        Ok((own != u32::MAX as usize).then(|| tex.source()))
    }

    /// The size `image` says it has, from its header alone (None where it cannot be read: the
    /// load that follows names the fault).
    pub(super) fn dimensions(&self, path: &Path, image: &gltf::Image) -> Option<(u32, u32)> {
        let bytes = match image.source() {
            gltf::image::Source::View { view, .. } => {
                let b = &self.buffers.get(view.buffer().index())?.0;
                b.get(view.offset()..view.offset() + view.length())?
                    .to_vec()
            }
            gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
                gltf::buffer::Data::from_source_and_blob(
                    gltf::buffer::Source::Uri(uri),
                    Some(self.base),
                    &mut None,
                )
                .ok()?
                .0
            }
            gltf::image::Source::Uri { uri, .. } => {
                check_uri(path, self.base, "image", uri).ok()?;
                let file = self.base.join(percent_decode(uri));
                return image::ImageReader::open(file)
                    .ok()?
                    .with_guessed_format()
                    .ok()?
                    .into_dimensions()
                    .ok();
            }
        };
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .ok()?
            .into_dimensions()
            .ok()
    }

    /// The bytes of a WebP `image` (its URI's, data or file, or its buffer view's), or None
    /// for an image of another type.
    pub(super) fn webp_bytes(
        &self,
        path: &Path,
        image: &gltf::Image,
        what: &str,
    ) -> Result<Option<Vec<u8>>> {
        let (mime, uri) = match image.source() {
            gltf::image::Source::Uri { uri, mime_type } => (mime_type, Some(uri)),
            gltf::image::Source::View { mime_type, .. } => (Some(mime_type), None),
        };
        let webp = mime == Some("image/webp")
            || uri.is_some_and(|u| {
                u.starts_with("data:image/webp") || u.to_ascii_lowercase().ends_with(".webp")
            });
        if !webp {
            return Ok(None);
        }
        let bytes = match image.source() {
            gltf::image::Source::Uri { uri, .. } => {
                gltf::buffer::Data::from_source_and_blob(
                    gltf::buffer::Source::Uri(uri),
                    Some(self.base),
                    &mut None,
                )
                .map_err(|e| bad(path, format!("{what}: {}", resource_error(&e))))?
                .0
            }
            gltf::image::Source::View { view, .. } => {
                // Views lie within their buffers (check_views).
                let b = &self.buffers[view.buffer().index()].0;
                b[view.offset()..view.offset() + view.length()].to_vec()
            }
        };
        Ok(Some(bytes))
    }

    /// Decodes `image` (the texture of `what` in `material`), naming it on failure.
    pub(super) fn load(
        &self,
        path: &Path,
        image: gltf::Image,
        what: &str,
        material: &str,
    ) -> Result<DynamicImage> {
        let source = match image.source() {
            gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => uri.to_string(),
            gltf::image::Source::Uri { .. } => "a data URI".to_string(),
            gltf::image::Source::View { view, mime_type } => {
                format!("buffer view {}, {mime_type}", view.index())
            }
        };
        let what = format!(
            "image {} ({source}), the {what} of {material}",
            image.index()
        );
        if let gltf::image::Source::Uri { uri, .. } = image.source() {
            check_uri(path, self.base, &what, uri)?;
        }
        if let Some(bytes) = self.webp_bytes(path, &image, &what)? {
            // EXT_texture_webp: image's WebP decoder, its size checked against the budget
            // from the header before the pixels are decoded.
            let named = PathBuf::from(format!("{}, {what}", path.display()));
            let undecodable =
                |e: image::ImageError| bad(path, format!("{what}: cannot decode it ({e})"));
            let reader = || {
                image::ImageReader::with_format(
                    std::io::Cursor::new(&bytes[..]),
                    image::ImageFormat::WebP,
                )
            };
            let (w, h) = reader().into_dimensions().map_err(undecodable)?;
            crate::image_io::check_image_budget(&named, w, h, w as u64 * h as u64 * 4)?;
            return reader().decode().map_err(undecodable);
        }
        // The decoder's own limit (512 MiB) bounds the decode; the budget, what follows.
        let data = gltf::image::Data::from_source(image.source(), Some(self.base), self.buffers)
            .map_err(|e| bad(path, format!("{what}: {}", resource_error(&e))))?;
        let named = PathBuf::from(format!("{}, {what}", path.display()));
        crate::image_io::check_image_budget(
            &named,
            data.width,
            data.height,
            data.pixels.len() as u64,
        )?;
        to_dynamic(path, &what, &data)
    }
}

/// Bytes a glTF's decoded texel takes once its material is built (a normal map's three f32,
/// an albedo's four bytes, a one-channel map's f32, with room for the mips the renderer's
/// upload makes): what [`check_images_budget`] counts for every image the materials read.
const MATERIAL_BYTES_PER_TEXEL: u64 = 16;

/// Refuses the materials' images (`(index, width, height)`, each once) where, decoded and
/// kept together, they would exceed the memory budget (`--max-memory`), naming the largest.
pub(super) fn check_images_budget(path: &Path, images: &[(usize, u32, u32)]) -> Result<()> {
    let need = images.iter().fold(0u64, |sum, &(_, w, h)| {
        sum.saturating_add((w as u64 * h as u64).saturating_mul(MATERIAL_BYTES_PER_TEXEL))
    });
    let budget = crate::image_io::memory_budget();
    if images.len() > 1 && need > budget {
        let mut largest: Vec<&(usize, u32, u32)> = images.iter().collect();
        largest.sort_by_key(|&&(_, w, h)| std::cmp::Reverse(w as u64 * h as u64));
        let named: Vec<String> = (largest.iter().take(4))
            .map(|(i, w, h)| format!("image {i} ({w}×{h})"))
            .collect();
        return Err(bad(
            path,
            format!(
                "its materials read {} images that would take {:.1} GiB together ({}{}), over \
                 the memory budget of {:.1} GiB (--max-memory)",
                images.len(),
                need as f64 / (1u64 << 30) as f64,
                named.join(", "),
                if images.len() > 4 { ", ..." } else { "" },
                budget as f64 / (1u64 << 30) as f64
            ),
        ));
    }
    Ok(())
}

/// The textures `mat` reads.
pub(super) fn material_textures<'a>(mat: &gltf::Material<'a>) -> Vec<gltf::Texture<'a>> {
    let pbr = mat.pbr_metallic_roughness();
    [
        mat.normal_texture().map(|t| t.texture()),
        mat.occlusion_texture().map(|t| t.texture()),
        mat.emissive_texture().map(|t| t.texture()),
        pbr.base_color_texture().map(|t| t.texture()),
        pbr.metallic_roughness_texture().map(|t| t.texture()),
    ]
    .into_iter()
    .flatten()
    .collect()
}
