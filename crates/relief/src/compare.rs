//! `relief render --compare a,b,c`: one view, several techniques, tiled and labelled.

use anyhow::Result;
use relief_core::label::{draw_text, fill_rect, text_height, text_width};
use relief_render::accuracy::render_samples;
use relief_render::{Gpu, Offscreen, Scene, Shading, Technique};

/// Tiles per row: up to three, two for four (2 × 2 rather than a row of three and one alone).
fn tile_columns(n: u32) -> u32 {
    if n == 4 {
        2
    } else {
        n.clamp(1, 3)
    }
}

/// Draws `scene` once per technique with `draw` (the image `relief render` writes for one
/// technique, a heatmap view's legend included, and figures to add to its label) and tiles the
/// results (see [`tile_columns`]), each labelled with its name, median GPU (or wall) time over
/// a few frames of the `w`×`h` view and mean height samples per pixel. Returns RGBA8 pixels
/// and the tiled size.
pub fn tiles(
    gpu: &Gpu,
    target: &mut Offscreen,
    scene: &Scene,
    techniques: &[Technique],
    (w, h): (u32, u32),
    mut draw: impl FnMut(&mut Offscreen, &Scene) -> Result<(image::RgbaImage, String)>,
) -> Result<(Vec<u8>, u32, u32)> {
    let cols = tile_columns(techniques.len() as u32);
    let rows = (techniques.len() as u32).div_ceil(cols);
    // Tiles left empty in the last row show the scene's background, not transparency.
    let srgb = |c: f64| {
        (relief_core::material::linear_to_srgb(c.clamp(0.0, 1.0) as f32) * 255.0).round() as u8
    };
    let [r, g, b, _] = scene.clear;
    let background = image::Rgba([srgb(r), srgb(g), srgb(b), 255]);
    // Sized by the first tile (a heatmap's legend makes it taller than the view).
    let mut out: Option<image::RgbaImage> = None;
    let scale = (w / 320).clamp(1, 4);
    for (i, &t) in techniques.iter().enumerate() {
        let s = Scene {
            shading: Shading {
                technique: t,
                ..scene.shading
            },
            ..*scene
        };
        let (mut tile, figures) = draw(target, &s)?;
        let timing = target.time(gpu, &s, 1, 5)?;
        // Counted from a half-float target where the adapter cannot render RGBA32F (GL).
        let hits = render_samples(gpu, &s, w, h)?;
        let drawn: Vec<f32> = hits.pixels.iter().flatten().map(|p| p[3]).collect();
        let samples = drawn.iter().sum::<f32>() / drawn.len().max(1) as f32;
        let label = format!(
            "{}  {:.2} ms  {:.1} samples/px{figures}",
            t.name(),
            timing.median_ms(),
            samples
        );
        // A label wider than the tile is broken at its double spaces, as many lines as needed.
        let mut lines: Vec<String> = Vec::new();
        for part in label.split("  ") {
            match lines.last_mut() {
                Some(l) if text_width(&format!("{l}  {part}"), scale) + 6 * scale <= w => {
                    *l = format!("{l}  {part}");
                }
                _ => lines.push(part.to_string()),
            }
        }
        let (tw, th) = tile.dimensions();
        let out = out
            .get_or_insert_with(|| image::RgbaImage::from_pixel(tw * cols, th * rows, background));
        let line_height = text_height(scale) + 3 * scale;
        let bar = line_height * lines.len() as u32 + 3 * scale;
        fill_rect(&mut tile, 0, 0, w, bar, [0, 0, 0, 200]);
        for (k, line) in lines.iter().enumerate() {
            draw_text(
                &mut tile,
                (3 * scale) as i64,
                (3 * scale + k as u32 * line_height) as i64,
                line,
                scale,
                [255, 255, 255, 255],
            );
        }
        let (x, y) = ((i as u32 % cols) * tw, (i as u32 / cols) * th);
        image::imageops::replace(out, &tile, x as i64, y as i64);
    }
    let out = out.expect("at least one technique");
    let (tw, th) = out.dimensions();
    Ok((out.into_raw(), tw, th))
}
