//! Criterion benchmarks of a material's load on the GPU (`cargo bench -p relief-render`): the
//! maps encoded and uploaded, their mip chains drawn (mips.wgsl), and, in the second of each
//! pair, the exact tracer's fields built on the CPU and uploaded part by part. Each iteration
//! waits for the device, so the GPU's share is counted (on lavapipe it is CPU work too).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use relief_core::Material;
use relief_render::{Backend, Gpu, GpuMaterial};
use std::hint::black_box;
use std::time::Duration;

fn upload(c: &mut Criterion) {
    let gpu = match Gpu::new(Backend::Auto) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("upload benches skipped: no GPU adapter ({e})");
            return;
        }
    };
    eprintln!("{}", gpu.describe());
    let mut g = c.benchmark_group("upload");
    g.sample_size(10).measurement_time(Duration::from_secs(6));
    for size in [1024u32, 4096] {
        let m = Material::bricks(size);
        g.throughput(Throughput::Elements(size as u64 * size as u64));
        for (name, fields) in [("maps-and-mips", false), ("with-exact-fields", true)] {
            g.bench_with_input(BenchmarkId::new(name, size), &m, |b, m| {
                b.iter(|| {
                    let gm = GpuMaterial::with_uploads(&gpu, black_box(m), fields, true).unwrap();
                    let _ = gpu.device.poll(wgpu::PollType::wait_indefinitely());
                    gm
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, upload);
criterion_main!(benches);
