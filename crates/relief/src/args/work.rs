//! Bounds on the work an option value asks for: a render size, a turntable's frames, a bench's
//! CPU reference or an ambient occlusion bake that would exceed the memory budget
//! (`--max-memory`) or run for hours is refused at once, naming the options and the limit,
//! instead of being found out after minutes or by the kernel's out-of-memory killer.

use anyhow::{bail, Result};

/// Bytes a rendered pixel's targets may take, per sample (colour up to RGBA16F, 8 bytes, and
/// 32-bit depth), and once per pixel (the resolved colour, its readback and the row copy made
/// while reading it back). On a software adapter (lavapipe, llvmpipe) these are in the
/// machine's memory too.
const TARGET_BYTES_PER_SAMPLE: u64 = 12;
const TARGET_BYTES_PER_PIXEL: u64 = 16;

/// The pixels `relief bench` traces the CPU reference at: 3840×2160 (4K UHD). It runs at about
/// 0.5 µs a pixel a view on the 2-core build VM, once per view (a few seconds each at this
/// size, the default twelve views a minute or two); larger sizes are timed with
/// `--no-reference`.
pub const MAX_REFERENCE_PIXELS: u64 = 3840 * 2160;

/// Bytes a pixel of `relief bench` holds besides its targets: the hit UVs read back (RGBA32F),
/// the reference's hits and the errors, the per-pixel sample counts and the heatmaps.
const BENCH_BYTES_PER_PIXEL: u64 = 96;

/// Cells an ambient occlusion bake on the CPU may walk: [`relief_core::trace::ao_bake_cells`]'s
/// estimate. The bake walks about 3.5·10⁷ cells a core-second on the 2-core build VM, so this
/// is about 25 minutes there (a 4096² map at the default radius and 8 azimuths walks
/// 2.8·10¹⁰: 7 minutes).
pub const MAX_AO_BAKE_CELLS: f64 = 1e11;

/// Bytes in GiB, or MiB below one.
fn size(bytes: u64) -> String {
    match bytes as f64 / (1u64 << 30) as f64 {
        g if g >= 1.0 => format!("{g:.1} GiB"),
        _ => format!("{:.1} MiB", bytes as f64 / (1u64 << 20) as f64),
    }
}

/// Refuses a render whose targets and held frames would exceed the memory budget: `frames`
/// images (a turntable's, held until its animated PNG is written) of `tiles` views each
/// (`--compare`), `samples` per pixel, and for EXR the linear floats. `budget`: bytes
/// ([`relief_core::image_io::memory_budget`]).
pub fn check_render_work(
    (w, h): (u32, u32),
    samples: u32,
    frames: u32,
    tiles: u32,
    exr: bool,
    budget: u64,
) -> Result<()> {
    let px = w as u64 * h as u64;
    let targets = px * (samples as u64 * TARGET_BYTES_PER_SAMPLE + TARGET_BYTES_PER_PIXEL);
    let held = if exr {
        px * 32
    } else {
        frames as u64 * tiles.max(1) as u64 * px * 4
    };
    let need = targets.saturating_add(held);
    if need <= budget {
        return Ok(());
    }
    if frames > 1 {
        bail!(
            "--turntable {frames} at --size {w}x{h} holds {frames} frames of {} until its \
             animated PNG is written, {} in all, over the memory budget of {} (--max-memory); \
             give fewer frames or a smaller --size",
            size(tiles.max(1) as u64 * px * 4),
            size(need),
            size(budget)
        );
    }
    bail!(
        "--size {w}x{h} ({samples} samples a pixel) takes {}, over the memory budget of {} \
         (--max-memory); give a smaller --size",
        size(need),
        size(budget)
    );
}

/// Refuses a bench size whose CPU reference would take hours ([`MAX_REFERENCE_PIXELS`], unless
/// `--no-reference`) or whose read-backs would exceed the memory `budget`.
pub fn check_bench_work((w, h): (u32, u32), reference: bool, budget: u64) -> Result<()> {
    let px = w as u64 * h as u64;
    if reference && px > MAX_REFERENCE_PIXELS {
        bail!(
            "--size {w}x{h}: the CPU reference traces at most {MAX_REFERENCE_PIXELS} pixels a \
             view (3840x2160); give a smaller --size, or --no-reference to time it without the \
             error columns"
        );
    }
    // One sample a pixel: the bench renders without multisampling.
    let need = px * (TARGET_BYTES_PER_SAMPLE + TARGET_BYTES_PER_PIXEL + BENCH_BYTES_PER_PIXEL);
    if need > budget {
        bail!(
            "--size {w}x{h} takes {} of targets and read-backs, over the memory budget of {} \
             (--max-memory); give a smaller --size",
            size(need),
            size(budget)
        );
    }
    Ok(())
}

/// Refuses a CPU ambient occlusion bake of a `w`×`h` map that would walk more than
/// [`MAX_AO_BAKE_CELLS`].
pub fn check_ao_bake_work(w: u32, h: u32, radius: f64, directions: u32) -> Result<()> {
    let cells = relief_core::trace::ao_bake_cells(w, h, radius, directions);
    if cells > MAX_AO_BAKE_CELLS {
        bail!(
            "baking {w}x{h} texels at --radius {radius} over {directions} azimuths walks about \
             {cells:.1e} cells, over the {MAX_AO_BAKE_CELLS:.0e} a bake may (about 25 minutes on \
             2 cores); give a smaller --radius or fewer --directions, or bake with --gpu"
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_beyond_the_bounds_is_refused_naming_the_options() {
        let budget = 4 << 30;
        // 720 frames of 4K held for the animated PNG: 22 GiB.
        let e = check_render_work((3840, 2160), 4, 720, 1, false, budget).unwrap_err();
        let e = e.to_string();
        assert!(
            e.contains("--turntable 720") && e.contains("--max-memory"),
            "{e}"
        );
        check_render_work((1280, 720), 4, 120, 1, false, budget).unwrap();
        check_render_work((1920, 1080), 4, 1, 9, false, budget).unwrap();
        let e = check_render_work((16384, 16384), 4, 1, 1, false, budget).unwrap_err();
        assert!(e.to_string().contains("--size 16384x16384"), "{e}");
        let e = check_bench_work((5120, 2880), true, budget)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--no-reference"), "{e}");
        check_bench_work((5120, 2880), false, budget).unwrap();
        check_bench_work((1920, 1080), true, budget).unwrap();
        let e = check_bench_work((16384, 16384), false, budget).unwrap_err();
        assert!(e.to_string().contains("--max-memory"), "{e}");
        check_ao_bake_work(4096, 4096, 0.05, 8).unwrap();
        let e = check_ao_bake_work(4096, 4096, 1.0, 256)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--radius 1") && e.contains("--gpu"), "{e}");
    }
}
