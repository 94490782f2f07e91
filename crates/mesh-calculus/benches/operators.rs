//! Benchmarks of building S, M and G at 2 500, 7 000 and 25 000 vertices: the full build (edge
//! topology, sparsity pattern and values) and the values-only refill that training runs every
//! step, plus the VJP chain of that refill and the intrinsic Delaunay flips.
//!
//! Inputs: seeded jittered tori (quads split along one diagonal), rotated so no coordinate
//! plane is special. Throughput is reported in vertices.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use mesh_calculus::*;

/// A jittered `major × minor` torus; a SplitMix64 stream seeded by the size keeps it fixed.
fn torus(major: usize, minor: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut state = (major * minor) as u64;
    let mut random = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    let jitter = 0.1 * std::f64::consts::TAU / minor as f64 * 0.4;
    let mut positions = Vec::with_capacity(major * minor);
    for i in 0..major {
        let u = std::f64::consts::TAU * i as f64 / major as f64;
        for j in 0..minor {
            let v = std::f64::consts::TAU * j as f64 / minor as f64;
            let r = 1.0 + 0.4 * v.cos();
            positions.push([
                r * u.cos() + jitter * random(),
                r * u.sin() + jitter * random(),
                0.4 * v.sin() + jitter * random(),
            ]);
        }
    }
    let index = |i: usize, j: usize| ((i % major) * minor + (j % minor)) as u32;
    let mut faces = Vec::with_capacity(2 * major * minor);
    for i in 0..major {
        for j in 0..minor {
            let (a, b, c, d) = (index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    (positions, faces)
}

/// The three sizes of the issue: 2 500, 7 000 and 25 000 vertices.
const SIZES: [(usize, usize); 3] = [(50, 50), (100, 70), (200, 125)];

/// S, M and the intrinsic G (per-face hat gradients) from positions, reusing the topology and
/// the sparsity pattern: what a training step does.
fn refill(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    topology: &EdgeTopology,
    assembly: &LaplacianAssembly,
) -> (Vec<f64>, Vec<f64>, Vec<[[f64; 2]; 3]>) {
    let lengths = edge_lengths(positions, &topology.edges);
    let corner_lengths = corner_lengths_from_edges(&topology.face_edges, &lengths);
    let areas = face_areas(&corner_lengths);
    let stiffness = assembly.stiffness_values(&corner_cotans(&corner_lengths));
    let mass = lumped_mass(positions.len(), faces, &areas);
    let gradients = face_hat_gradients(&corner_lengths);
    (stiffness, mass, gradients)
}

fn operators(c: &mut Criterion) {
    let mut group = c.benchmark_group("operators");
    for (major, minor) in SIZES {
        let (positions, faces) = torus(major, minor);
        let n = positions.len();
        group.throughput(Throughput::Elements(n as u64));
        let topology = EdgeTopology::new(n, &faces).unwrap();
        let assembly = LaplacianAssembly::new(n, &faces);

        group.bench_with_input(BenchmarkId::new("full_build", n), &n, |b, _| {
            b.iter(|| {
                let topology = EdgeTopology::new(n, &faces).unwrap();
                let assembly = LaplacianAssembly::new(n, &faces);
                let (stiffness, mass, gradients) = refill(&positions, &faces, &topology, &assembly);
                let s = assembly.to_csc(stiffness);
                let g = intrinsic_gradient(n, &faces, &gradients);
                black_box((s, mass, g))
            })
        });

        group.bench_with_input(BenchmarkId::new("refill_values", n), &n, |b, _| {
            b.iter(|| black_box(refill(&positions, &faces, &topology, &assembly)))
        });

        // Bars on S's slots, M's diagonal and G's per-face entries → bar on positions.
        let values_bar: Vec<f64> = (0..assembly.nnz()).map(|k| (k % 7) as f64 - 3.0).collect();
        let mass_bar: Vec<f64> = (0..n).map(|k| (k % 5) as f64 - 2.0).collect();
        let gradients_bar = vec![[[0.5, -0.25]; 3]; faces.len()];
        group.bench_with_input(BenchmarkId::new("refill_vjp", n), &n, |b, _| {
            b.iter(|| {
                let lengths = edge_lengths(&positions, &topology.edges);
                let corner_lengths = corner_lengths_from_edges(&topology.face_edges, &lengths);
                let mut corner_bar =
                    corner_cotans_vjp(&corner_lengths, &assembly.stiffness_values_vjp(&values_bar));
                let area_bar = lumped_mass_vjp(&faces, &mass_bar);
                let from_areas = face_areas_vjp(&corner_lengths, &area_bar);
                let from_gradients = face_hat_gradients_vjp(&corner_lengths, &gradients_bar);
                for ((bar, a), g) in corner_bar.iter_mut().zip(&from_areas).zip(&from_gradients) {
                    for k in 0..3 {
                        bar[k] += a[k] + g[k];
                    }
                }
                let lengths_bar = corner_lengths_from_edges_vjp(
                    &topology.face_edges,
                    topology.num_edges(),
                    &corner_bar,
                );
                black_box(edge_lengths_vjp(&positions, &topology.edges, &lengths_bar))
            })
        });

        // Stretching along x makes obtuse slivers, so the flips have work to do.
        let stretched: Vec<[f64; 3]> = positions.iter().map(|p| [3.0 * p[0], p[1], p[2]]).collect();
        let stretched_lengths = edge_lengths(&stretched, &topology.edges);
        group.bench_with_input(BenchmarkId::new("intrinsic_delaunay", n), &n, |b, _| {
            b.iter(|| {
                black_box(IntrinsicDelaunay::new(&topology, &faces, &stretched_lengths).unwrap())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, operators);
criterion_main!(benches);
