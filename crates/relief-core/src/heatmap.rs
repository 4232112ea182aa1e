//! Heatmaps with legends: height samples per pixel (`steps`) and hit error (`error`).

use crate::label::{draw_text, fill_rect, text_height, text_width};
use image::{Rgba, RgbaImage};

/// Samples at which the steps heatmap saturates (red). Matches `heat(samples / 64)` in the surface shader (relief-render's mesh/surface.wgsl).
pub const STEPS_FULL_SCALE: f32 = 64.0;

/// Error (texels) at which the error heatmap saturates.
pub const ERROR_FULL_SCALE: f32 = 4.0;

/// The heat ramp of the surface shader: blue (0) → cyan → green (0.5) → yellow → red (1), as sRGB bytes.
pub fn heat(x: f32) -> [u8; 3] {
    let t = x.clamp(0.0, 1.0);
    let c = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    [
        c(4.0 * t - 2.0),
        c(2.0 - (4.0 * t - 2.0).abs()),
        c(2.0 - 4.0 * t),
    ]
}

/// Height of the legend strip added under a heatmap of width `w`.
fn legend_height(scale: u32) -> u32 {
    text_height(scale) * 2 + 14 * scale
}

fn label_scale(w: u32) -> u32 {
    (w / 480).clamp(1, 4)
}

/// Appends a legend: a colour bar over `[0, 1]` of the ramp with tick labels, and a title.
pub fn with_legend(img: &RgbaImage, title: &str, ticks: &[(f32, String)]) -> RgbaImage {
    let (w, h) = img.dimensions();
    let s = label_scale(w);
    let lh = legend_height(s);
    let mut out = RgbaImage::from_pixel(w, h + lh, Rgba([16, 16, 20, 255]));
    image::imageops::replace(&mut out, img, 0, 0);
    let margin = 8 * s;
    let title_w = text_width(title, s) + 2 * margin;
    let bar_x = title_w.min(w / 2);
    let bar_w = w.saturating_sub(bar_x + margin).max(1);
    let bar_y = h + 3 * s;
    let bar_h = 6 * s;
    for x in 0..bar_w {
        let c = heat(x as f32 / (bar_w.max(2) - 1) as f32);
        fill_rect(
            &mut out,
            bar_x + x,
            bar_y,
            1,
            bar_h,
            [c[0], c[1], c[2], 255],
        );
    }
    draw_text(
        &mut out,
        margin as i64,
        (bar_y) as i64,
        title,
        s,
        [230, 230, 230, 255],
    );
    // From the right (the full scale and the unit), skipping a tick's text where it would
    // run into the one already drawn to its right (narrow images).
    let mut free_until = f32::INFINITY;
    for (t, text) in ticks.iter().rev() {
        let x = bar_x as f32 + t.clamp(0.0, 1.0) * (bar_w - 1) as f32;
        fill_rect(
            &mut out,
            x as u32,
            bar_y + bar_h,
            s.max(1),
            2 * s,
            [230, 230, 230, 255],
        );
        let tw = text_width(text, s) as f32;
        let tx = (x - tw / 2.0).clamp(0.0, (w as f32 - tw).max(0.0));
        if tx + tw + 2.0 * s as f32 > free_until {
            continue;
        }
        free_until = tx;
        draw_text(
            &mut out,
            tx as i64,
            (bar_y + bar_h + 3 * s) as i64,
            text,
            s,
            [230, 230, 230, 255],
        );
    }
    out
}

/// A heatmap of per-pixel values (NaN = not covered, drawn dark grey), with its legend.
pub fn heatmap(
    values: &[f32],
    w: u32,
    h: u32,
    full_scale: f32,
    title: &str,
    ticks: &[f32],
    unit: &str,
) -> RgbaImage {
    let mut img = RgbaImage::new(w, h);
    for (i, v) in values.iter().enumerate() {
        let p = if v.is_nan() {
            [24, 24, 28, 255]
        } else {
            let c = heat(v / full_scale);
            [c[0], c[1], c[2], 255]
        };
        img.put_pixel(i as u32 % w, i as u32 / w, Rgba(p));
    }
    let labels: Vec<(f32, String)> = ticks
        .iter()
        .map(|t| {
            let last = (t - full_scale).abs() < 1e-6;
            let num = if t.fract() == 0.0 {
                format!("{t:.0}")
            } else {
                format!("{t}")
            };
            (
                t / full_scale,
                format!("{num}{}{unit}", if last { "+" } else { "" }),
            )
        })
        .collect();
    with_legend(&img, title, &labels)
}

/// The steps heatmap: height samples per pixel.
pub fn steps_heatmap(samples: &[f32], w: u32, h: u32) -> RgbaImage {
    heatmap(
        samples,
        w,
        h,
        STEPS_FULL_SCALE,
        "height samples",
        &[0.0, 16.0, 32.0, 48.0, 64.0],
        "",
    )
}

/// The error heatmap: distance of the hit from the reference hit, in texels.
pub fn error_heatmap(errors: &[f32], w: u32, h: u32) -> RgbaImage {
    heatmap(
        errors,
        w,
        h,
        ERROR_FULL_SCALE,
        "hit error",
        &[0.0, 0.5, 1.0, 2.0, 4.0],
        " tx",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_ends_and_middle() {
        assert_eq!(heat(0.0), [0, 0, 255]);
        assert_eq!(heat(0.5), [0, 255, 0]);
        assert_eq!(heat(1.0), [255, 0, 0]);
        assert_eq!(heat(7.0), heat(1.0));
    }

    #[test]
    fn heatmaps_keep_the_image_and_add_a_legend() {
        let v = vec![0.0, 32.0, f32::NAN, 100.0];
        let img = steps_heatmap(&v, 2, 2);
        assert_eq!(img.width(), 2);
        assert!(img.height() > 2);
        assert_eq!(img.get_pixel(0, 0).0, [0, 0, 255, 255]);
        assert_eq!(img.get_pixel(1, 0).0, [0, 255, 0, 255]);
        assert_eq!(img.get_pixel(1, 1).0, [255, 0, 0, 255]);
    }
}
