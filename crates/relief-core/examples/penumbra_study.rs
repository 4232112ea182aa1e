//! How far the penumbrae's horizon approximation (relief_core::trace::light_fraction_planes:
//! the disc cut into PLANES vertical strips, each behind the horizon in its own plane, as the
//! shader takes it; 1 by default) is from a disc light's true visible share
//! (disc_light_fraction: exact shadow rays spread over the disc), at random surface points of
//! the bench's height maps. CPU only, f64; the figures in `horizon_gap`'s comment come from it.
//!
//! PLANES=3 cargo run --release -p relief-core --example penumbra_study

use glam::{DVec2, DVec3};
use relief_core::trace::{bilinear, disc_light_fraction, light_fraction_planes};

fn main() {
    let size = 256;
    let maps = [
        ("steps", relief_core::procedural::steps(size)),
        ("dunes", relief_core::procedural::dunes(size)),
        ("noise", relief_core::procedural::noise(size)),
        ("bricks", relief_core::Material::bricks(size).height),
    ];
    let (scale, points, rays) = (0.1, 3000, 256);
    let planes: u32 = match std::env::var("PLANES") {
        Ok(p) => p.parse().expect("PLANES is a whole number"),
        Err(_) => 1,
    };
    println!(
        "{points} random points per row, {size}² maps, height scale {scale}, light azimuth 30°, \
         {rays} rays per disc, {planes} plane(s); |horizon - disc|:"
    );
    for (name, map) in &maps {
        for elevation in [20.0f64, 45.0] {
            for diameter in [2.0f64, 6.0] {
                let (e, azimuth) = (elevation.to_radians(), 30f64.to_radians());
                let light = DVec3::new(e.cos() * azimuth.cos(), e.cos() * azimuth.sin(), e.sin());
                let radius = (diameter / 2.0).to_radians();
                // A fixed LCG, so every run and every row sees the same points.
                let mut seed = 12345u64;
                let mut random = || {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (seed >> 11) as f64 / (1u64 << 53) as f64
                };
                let mut errors = Vec::with_capacity(points);
                let mut partial = 0;
                for _ in 0..points {
                    let uv = DVec2::new(random(), random());
                    let depth = 1.0 - bilinear(map, uv * size as f64 - 0.5);
                    let horizon =
                        light_fraction_planes(map, uv, depth, light, scale, radius, planes);
                    let disc = disc_light_fraction(map, uv, depth, light, scale, radius, rays);
                    partial += (disc > 0.0 && disc < 1.0) as usize;
                    errors.push((horizon - disc).abs());
                }
                errors.sort_by(f64::total_cmp);
                let n = errors.len();
                let within = |x: f64| errors.iter().filter(|e| **e <= x).count() as f64 / n as f64;
                println!(
                    "{name:6} at {elevation:2}°, {diameter}° disc: mean {:.4}, p99 {:.3}, max {:.3}, \
                     within 0.02 {:.1} %, within 0.05 {:.1} %; {partial} points in penumbra",
                    errors.iter().sum::<f64>() / n as f64,
                    errors[n * 99 / 100],
                    errors[n - 1],
                    100.0 * within(0.02),
                    100.0 * within(0.05),
                );
            }
        }
    }
}
