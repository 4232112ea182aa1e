//! CPU benchmarks of relief-core (criterion): the work done when a material or mesh loads and
//! the CPU reference tracer that `relief bench` and the tests compare the GPU against. GPU frame
//! times are measured by `relief bench`, not here.
//!
//! `cargo bench -p relief-core` (all), or `cargo bench -p relief-core -- trace` (one group:
//! tangents, maps, mips, trace, decode).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::{DMat4, DVec2, DVec3};
use relief_core::{
    consistency, integrate, mip, procedural, tangent, trace, Border, Material, Mesh, TangentMethod,
};
use std::hint::black_box;
use std::time::Duration;

/// Tangent frames of a 64k-triangle sphere and a 32k-triangle torus, each method.
fn tangents(c: &mut Criterion) {
    let mut g = c.benchmark_group("tangents");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    for (name, mesh) in [
        ("sphere-65k-tris", Mesh::sphere(256, 128)),
        ("torus-32k-tris", Mesh::torus(1.0, 0.35, 128, 128)),
    ] {
        g.throughput(Throughput::Elements(mesh.triangle_count() as u64));
        for method in TangentMethod::ALL {
            g.bench_with_input(BenchmarkId::new(method.name(), name), &mesh, |b, mesh| {
                b.iter_batched_ref(
                    || mesh.clone(),
                    |m| tangent::generate(m, method),
                    criterion::BatchSize::LargeInput,
                )
            });
        }
    }
    g.finish();
}

/// Map conversions at 1024² (the built-in material's size): Sobel normals from a height map,
/// the least-squares integration back, and the height / normal consistency check.
fn maps(c: &mut Criterion) {
    let mut g = c.benchmark_group("maps");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    let height = procedural::noise(1024);
    let normals = height.to_normal_map(4.0, Border::Wrap);
    g.throughput(Throughput::Elements(1024 * 1024));
    g.bench_function("normal-from-height-1024", |b| {
        b.iter(|| black_box(&height).to_normal_map(4.0, Border::Wrap))
    });
    g.bench_function("height-from-normal-1024", |b| {
        b.iter(|| integrate::height_from_normals(black_box(&normals)))
    });
    g.bench_function("consistency-check-1024", |b| {
        b.iter(|| consistency::compare(black_box(&height), black_box(&normals)))
    });
    g.bench_function("bricks-material-1024", |b| {
        b.iter(|| Material::bricks(black_box(1024)))
    });
    g.finish();
}

/// The exact tracer's pyramid and fields (built on the CPU when a material loads: on every
/// core) and the CPU mirror of the height mip chain (the renderer draws that one on the GPU).
fn mips(c: &mut Criterion) {
    let mut g = c.benchmark_group("mips");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    let h = procedural::noise(1024);
    g.throughput(Throughput::Elements(1024 * 1024));
    g.bench_function("exact-pyramid-1024", |b| {
        b.iter(|| mip::exact_pyramid(black_box(&h.data), 1024, 1024))
    });
    g.bench_function("height-chain-1024", |b| {
        b.iter(|| mip::height_chain(black_box(&h.data), 1024, 1024))
    });
    // What a material's load spends on `exact`: its fields (the quantized mean chain), then
    // every field's pyramid encoded into the atlas (relief_core::field).
    g.bench_function("exact-fields-1024", |b| {
        b.iter(|| relief_core::field::exact_fields(black_box(&h)))
    });
    let fields = relief_core::field::exact_fields(&h);
    g.bench_function("field-atlas-1024", |b| {
        b.iter(|| relief_core::field::field_atlas(black_box(&fields)))
    });
    g.finish();
}

/// The f64 reference tracer: single grazing rays through a 1024² map, and a whole 128×128
/// view of the quad at 60° and 80° (what the CPU-reference tests render).
fn reference(c: &mut Criterion) {
    let mut g = c.benchmark_group("trace");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    let noise = procedural::noise(1024);
    let steps = procedural::steps(1024);
    for (name, map) in [("noise", &noise), ("steps", &steps)] {
        for deg in [30.0f64, 80.0] {
            // 64 rays from spread-out entry points, along the diagonal, at height scale 0.1.
            let shift =
                DVec2::splat(std::f64::consts::FRAC_1_SQRT_2) * deg.to_radians().tan() * 0.1;
            let starts: Vec<DVec2> = (0..64)
                .map(|i| DVec2::new((i as f64 * 0.618) % 1.0, (i as f64 * 0.377) % 1.0))
                .collect();
            g.throughput(Throughput::Elements(starts.len() as u64));
            g.bench_function(format!("ray-{name}-1024-{deg}deg"), |b| {
                b.iter(|| {
                    for &uv in &starts {
                        black_box(trace::trace(map, uv, shift));
                    }
                })
            });
        }
    }
    let map = procedural::noise(256);
    for deg in [60.0f64, 80.0] {
        let a = deg.to_radians();
        let eye = DVec3::new(0.0, 2.0 * a.cos(), 2.0 * a.sin());
        let view = DMat4::look_at_rh(eye, DVec3::ZERO, DVec3::Y);
        let proj = DMat4::perspective_rh(45f64.to_radians(), 1.0, 0.05, 20.0);
        g.throughput(Throughput::Elements(128 * 128));
        g.bench_function(format!("quad-view-128px-noise-256-{deg}deg"), |b| {
            b.iter(|| trace::quad_reference(&map, proj * view, (128, 128), 0.1, DVec2::ONE))
        });
    }
    g.finish();
}

/// Decoding a 1024² texture set from PNG files (what `--material DIR` spends most of its load
/// on): each map alone, and the three together as `Material::from_files` decodes them (one map
/// per core).
fn decode(c: &mut Criterion) {
    let mut g = c.benchmark_group("decode");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    let dir = std::env::temp_dir().join(format!("relief-bench-decode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bricks = Material::bricks(1024);
    let albedo = dir.join("b_albedo.png");
    bricks.albedo.save(&albedo).unwrap();
    let normal = dir.join("b_normal.png");
    image::RgbaImage::from_raw(
        1024,
        1024,
        bricks.normal.encode_rgba8(relief_core::NormalY::Up),
    )
    .unwrap()
    .save(&normal)
    .unwrap();
    let height = dir.join("b_height.png");
    let h16: Vec<u16> = (bricks.height.data.iter())
        .map(|h| (h.clamp(0.0, 1.0) * 65535.0).round() as u16)
        .collect();
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(1024, 1024, h16)
        .unwrap()
        .save(&height)
        .unwrap();
    g.throughput(Throughput::Elements(1024 * 1024));
    g.bench_function("png-albedo-rgba8-1024", |b| {
        b.iter(|| relief_core::image_io::load_image(black_box(&albedo)).unwrap())
    });
    g.bench_function("png-normal-rgba8-1024", |b| {
        b.iter(|| relief_core::image_io::load_image(black_box(&normal)).unwrap())
    });
    g.bench_function("png-height-gray16-1024", |b| {
        b.iter(|| relief_core::HeightMap::load(black_box(&height), false).unwrap())
    });
    g.throughput(Throughput::Elements(3 * 1024 * 1024));
    g.bench_function("material-from-files-1024", |b| {
        let files = relief_core::material::MaterialFiles {
            albedo: Some(&albedo),
            normal: Some(&normal),
            height: Some(&height),
            ..Default::default()
        };
        b.iter(|| Material::from_files(black_box(&files), 0.05).unwrap())
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, tangents, maps, mips, reference, decode);
criterion_main!(benches);
