//! Speed of shape completion's parts: nearest-neighbour queries through the k-d tree (build +
//! queries, the inner loop of every ICP and gradient step) and a whole `complete` on an exact
//! linear decoder over a 642-vertex shape.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use limp_apps::complete::{CompletionOptions, complete};
use limp_apps::nearest::NearestNeighbors;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[path = "../tests/linear/mod.rs"]
mod linear;
use linear::LinearModel;

fn benches(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let model = LinearModel::new();
    let shape = model.decode_one(&[0.3, -0.2, 0.5, 0.1]);
    let queries: Vec<[f64; 3]> =
        (0..400).map(|_| std::array::from_fn(|_| rng.gen_range(-1.5..1.5))).collect();
    let mut group = c.benchmark_group("nearest");
    group.throughput(Throughput::Elements(queries.len() as u64));
    group.bench_function("build 642 + 400 queries", |b| {
        b.iter(|| {
            let tree = NearestNeighbors::new(&shape).unwrap();
            queries.iter().map(|q| tree.nearest(q).1).sum::<f64>()
        })
    });
    group.finish();

    let partial: Vec<[f64; 3]> = shape.iter().copied().filter(|p| p[0] > 0.0).collect();
    let training: Vec<Vec<f32>> =
        (0..6).map(|_| (0..4).map(|_| rng.gen_range(-1.0f32..1.0)).collect()).collect();
    let mut group = c.benchmark_group("complete");
    group.sample_size(10);
    group.throughput(Throughput::Elements(partial.len() as u64));
    group.bench_function("linear model, 642 vertices, default options", |b| {
        let mut model = LinearModel::new();
        let faces = model.faces();
        b.iter(|| {
            complete(&mut model, &faces, &partial, &training, &CompletionOptions::default())
                .unwrap()
        })
    });
    group.finish();
}

criterion_group!(completion, benches);
criterion_main!(completion);
