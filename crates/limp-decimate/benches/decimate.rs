//! Criterion benches of decimation: one ~7 000-vertex mesh to 2 500 vertices (noisy blob and
//! a 6 890-vertex torus, with the default guards and as plain quadrics), and the joint
//! decimation of 100 posed shapes of the blob.
//!
//! Run: `cargo bench -p limp-decimate --bench decimate -- --warm-up-time 1 --measurement-time 3`

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use limp_decimate::{DecimateOptions, decimate_arrays, decimate_collection};

const TARGET: usize = 2500;

fn plain_quadrics() -> DecimateOptions {
    let mut options = DecimateOptions::vertices(TARGET);
    options.quality_weight = 0.0;
    options.delaunay_flips = false;
    options.max_angle_degrees = 180.0;
    options.min_angle_degrees = 0.0;
    options
}

fn single(c: &mut Criterion) {
    let blob = common::noisy_blob(26, 0.2, 7);
    let torus = limp_mesh::generators::uv_torus(1.0, 0.35, 130, 53);
    let inputs =
        [("noisy_blob_6762", blob.0, blob.1), ("torus_6890", torus.positions, torus.faces)];
    let mut group = c.benchmark_group("decimate_to_2500");
    for (name, positions, faces) in &inputs {
        group.throughput(Throughput::Elements(positions.len() as u64));
        for (variant, options) in
            [("default", DecimateOptions::vertices(TARGET)), ("plain_quadrics", plain_quadrics())]
        {
            group.bench_with_input(BenchmarkId::new(variant, name), &options, |b, options| {
                b.iter(|| decimate_arrays(positions, faces, options).expect("decimates"))
            });
        }
    }
    group.finish();
}

fn collection(c: &mut Criterion) {
    let (template, faces) = common::noisy_blob(26, 0.2, 7);
    let shapes: Vec<Vec<[f64; 3]>> = (0..100).map(|i| common::posed(&template, i)).collect();
    let views: Vec<&[[f64; 3]]> = shapes.iter().map(Vec::as_slice).collect();
    let mut group = c.benchmark_group("decimate_collection_to_2500");
    group.sample_size(10);
    group.throughput(Throughput::Elements((template.len() * shapes.len()) as u64));
    group.bench_function("posed_blob_100x6762", |b| {
        b.iter(|| {
            decimate_collection(&views, &faces, &DecimateOptions::vertices(TARGET))
                .expect("decimates")
        })
    });
    group.finish();
}

criterion_group!(benches, single, collection);
criterion_main!(benches);
