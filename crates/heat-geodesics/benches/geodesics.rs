//! Criterion benches of the heat method: all-pairs forward, forward + VJP (plain and robust),
//! and one source after prefactoring, on meshes of about 1 000, 2 500 and 7 000 vertices.

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use heat_geodesics::{HeatGeodesicSolver, HeatOptions, Sources};

fn bench_geodesics(c: &mut Criterion) {
    let mut group = c.benchmark_group("heat_geodesics");
    group.sample_size(10);
    for name in ["bumpy1000", "sphere2562", "torus6890"] {
        let mesh = common::named_mesh(name);
        let n = mesh.positions.len();
        for robust in [true, false] {
            let mode = if robust { "robust" } else { "plain" };
            let options = HeatOptions { robust, ..Default::default() };
            let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options).unwrap();
            group.throughput(Throughput::Elements((n * n) as u64));
            group.bench_function(BenchmarkId::new(format!("all_pairs_forward_{mode}"), n), |b| {
                b.iter(|| solver.distances(&mesh.positions, &Sources::All).unwrap())
            });
            group.bench_function(
                BenchmarkId::new(format!("all_pairs_forward_vjp_{mode}"), n),
                |b| {
                    b.iter(|| {
                        let (distances, state) =
                            solver.forward(&mesh.positions, &Sources::All).unwrap();
                        state.vjp(&distances.values).unwrap()
                    })
                },
            );
            if robust {
                solver.prefactor(&mesh.positions).unwrap();
                group.throughput(Throughput::Elements(n as u64));
                group.bench_function(BenchmarkId::new("one_source_prefactored", n), |b| {
                    b.iter(|| solver.solve(&Sources::Vertices(vec![0])).unwrap())
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench_geodesics);
criterion_main!(benches);
