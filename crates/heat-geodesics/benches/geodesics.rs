//! Criterion benches of the heat method: all-pairs forward, forward + VJP (plain and robust),
//! the factorization of one geometry (intrinsic flips afresh or replayed), and one source after
//! prefactoring, on meshes of about 1 000, 2 500 and 7 000 vertices; and the point-cloud heat
//! method (building the local triangulations, all-pairs forward + VJP) on the points of the
//! 2 562-vertex icosphere.

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use heat_geodesics::{
    HeatGeodesicSolver, HeatOptions, PointCloudHeatSolver, PointCloudOptions, Sources,
    Triangulation,
};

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
                // The operators of one geometry: intrinsic flips afresh, or replayed from the
                // reference (`Triangulation::Fixed`, whose reference is the first geometry).
                for triangulation in [Triangulation::Delaunay, Triangulation::Fixed] {
                    let options = HeatOptions { triangulation, ..Default::default() };
                    let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options).unwrap();
                    solver.prefactor(&mesh.positions).unwrap();
                    let id = format!("prefactor_{triangulation:?}").to_lowercase();
                    group.throughput(Throughput::Elements(n as u64));
                    group.bench_function(BenchmarkId::new(id, n), |b| {
                        b.iter(|| solver.prefactor(&mesh.positions).unwrap())
                    });
                }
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

fn bench_point_cloud(c: &mut Criterion) {
    let mut group = c.benchmark_group("point_cloud");
    group.sample_size(10);
    let points = common::named_mesh("sphere2562").positions;
    let n = points.len();
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function(BenchmarkId::new("build", n), |b| {
        b.iter(|| PointCloudHeatSolver::new(&points, PointCloudOptions::default()).unwrap())
    });
    let mut solver = PointCloudHeatSolver::new(&points, PointCloudOptions::default()).unwrap();
    group.throughput(Throughput::Elements((n * n) as u64));
    group.bench_function(BenchmarkId::new("all_pairs_forward_vjp", n), |b| {
        b.iter(|| {
            let (distances, state) = solver.forward(&points, &Sources::All).unwrap();
            state.vjp(&distances.values).unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, bench_geodesics, bench_point_cloud);
criterion_main!(benches);
