//! Speed of the data pipeline: building the procedural template (2 000 vertices), generating one
//! (style, pose) shape by skinning, and reading a cached 2 000 × 2 000 f32 target matrix.
//! Styles, poses and the cached mesh are seeded.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use limp_data::{ProceduralFamily, ProceduralOptions, TargetCache, TemplateOptions};
use std::hint::black_box;
use std::path::Path;

fn bench_procedural(c: &mut Criterion) {
    let options = ProceduralOptions::default();
    let mut group = c.benchmark_group("procedural");
    group.sample_size(10);
    group.throughput(Throughput::Elements(options.template.target_vertices as u64));
    group.bench_function("template_2000", |b| {
        b.iter(|| ProceduralFamily::new(black_box(&TemplateOptions::default())).unwrap())
    });
    let family = ProceduralFamily::new(&options.template).unwrap();
    let (style, pose) = (options.style(1), options.pose(2));
    group.throughput(Throughput::Elements(family.template().num_vertices() as u64));
    group.bench_function("shape_2000", |b| {
        b.iter(|| family.shape(black_box(&style), black_box(&pose)).unwrap())
    });
    group.finish();

    let folder = tempfile::tempdir().unwrap();
    let cache = TargetCache::new(folder.path());
    let mesh = family.shape(&style, &pose).unwrap();
    let n = mesh.num_vertices() as u64;
    cache
        .load_or_compute("shape", Path::new("shape.ply"), &mesh, &limp_losses::EuclideanMetric)
        .unwrap();
    let mut group = c.benchmark_group("target_cache");
    group.throughput(Throughput::Bytes(4 * n * n));
    group.bench_function("read_hit_2000_f32", |b| {
        b.iter(|| {
            cache
                .load_or_compute(
                    "shape",
                    Path::new("shape.ply"),
                    &mesh,
                    &limp_losses::EuclideanMetric,
                )
                .unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, bench_procedural);
criterion_main!(benches);
