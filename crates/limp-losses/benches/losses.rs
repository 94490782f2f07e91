//! Criterion benches of the loss terms at N ≈ 2 500 (a 2 562-vertex bumpy icosphere): the
//! geodesic interpolation term (all pairs and 256 sampled rows), the full interpolation
//! (geodesic + local Euclidean), and the Euclidean terms. Inputs are seeded.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use heat_geodesics::{HeatOptions, Sources, geodesic_distances};
use limp_losses::{
    DistanceTarget, HeatGeodesicMetric, HeatGeodesicOptions, ShapeTargets, SourceSampling,
    TermOptions, interpolation_geodesic, interpolation_local_euclidean, reconstruction,
};
use std::hint::black_box;

/// The unit icosphere of `limp_mesh::generators` after `subdivisions` subdivisions, with
/// seeded smooth bumps.
fn bumpy_icosphere(subdivisions: u32, amplitude: f64, seed: u64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let limp_mesh::TriMesh { mut positions, faces } =
        limp_mesh::generators::icosphere(subdivisions);
    let mut generator = limp_losses::sampling::SplitMix64::new(seed);
    let mut uniform = |low: f64, high: f64| {
        low + (high - low) * (generator.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    };
    let waves: Vec<[f64; 4]> = (0..3)
        .map(|_| [uniform(-3.0, 3.0), uniform(-3.0, 3.0), uniform(-3.0, 3.0), uniform(0.0, 6.3)])
        .collect();
    for p in &mut positions {
        let norm = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        let unit = [p[0] / norm, p[1] / norm, p[2] / norm];
        let bump: f64 = waves
            .iter()
            .map(|w| (w[0] * unit[0] + w[1] * unit[1] + w[2] * unit[2] + w[3]).sin())
            .sum();
        let scale = 1.0 + amplitude * bump / 3.0;
        *p = [unit[0] * scale, unit[1] * scale, unit[2] * scale];
    }
    (positions, faces)
}

struct Setup {
    faces: Vec<[u32; 3]>,
    first: Vec<[f64; 3]>,
    second: Vec<[f64; 3]>,
    first_geodesic: Vec<f64>,
    second_geodesic: Vec<f64>,
    decoded: Vec<[f64; 3]>,
}

impl Setup {
    // `HeatOptions` is `#[non_exhaustive]`: it cannot be built with a struct expression here.
    #[allow(clippy::field_reassign_with_default)]
    fn new() -> Self {
        let (first, faces) = bumpy_icosphere(4, 0.2, 1);
        let (second, _) = bumpy_icosphere(4, 0.3, 2);
        let geodesic = |positions: &[[f64; 3]]| {
            let mut options = HeatOptions::default();
            options.symmetrize = true;
            geodesic_distances(positions, &faces, &Sources::All, &options)
                .expect("data geodesics")
                .values
        };
        let first_geodesic = geodesic(&first);
        let second_geodesic = geodesic(&second);
        let decoded = first
            .iter()
            .zip(&second)
            .map(|(a, b)| {
                [0.6 * a[0] + 0.4 * b[0], 0.6 * a[1] + 0.4 * b[1], 1.05 * (0.6 * a[2] + 0.4 * b[2])]
            })
            .collect();
        Self { faces, first, second, first_geodesic, second_geodesic, decoded }
    }

    fn targets(&self) -> (ShapeTargets<'_>, ShapeTargets<'_>) {
        let n = self.first.len();
        (
            ShapeTargets {
                euclidean: DistanceTarget::euclidean(&self.first),
                geodesic: DistanceTarget::dense(&self.first_geodesic, n).unwrap(),
            },
            ShapeTargets {
                euclidean: DistanceTarget::euclidean(&self.second),
                geodesic: DistanceTarget::dense(&self.second_geodesic, n).unwrap(),
            },
        )
    }
}

fn bench_losses(c: &mut Criterion) {
    let setup = Setup::new();
    let n = setup.first.len();
    let (first, second) = setup.targets();
    let options = TermOptions::default();
    let alpha = 0.4;
    let mut group = c.benchmark_group("losses");
    group.sample_size(10);

    for (label, sampling) in
        [("all_pairs", SourceSampling::All), ("sampled_256", SourceSampling::Random { count: 256 })]
    {
        let metric = HeatGeodesicMetric::new(
            n,
            &setup.faces,
            HeatGeodesicOptions { sources: sampling, ..HeatGeodesicOptions::default() },
        )
        .expect("heat metric");
        let rows = match sampling {
            SourceSampling::All => n,
            SourceSampling::Random { count } => count,
        };
        group.throughput(Throughput::Elements((rows * n) as u64));
        group.bench_function(
            BenchmarkId::new("interpolation_geodesic", format!("{label}/n{n}")),
            |b| {
                let mut seed = 0;
                b.iter(|| {
                    seed += 1;
                    black_box(
                        interpolation_geodesic(
                            &metric,
                            &setup.decoded,
                            &first,
                            &second,
                            alpha,
                            &options,
                            seed,
                        )
                        .expect("geodesic term"),
                    )
                })
            },
        );
        group.bench_function(
            BenchmarkId::new("interpolation_geodesic_and_local", format!("{label}/n{n}")),
            |b| {
                let mut seed = 0;
                b.iter(|| {
                    seed += 1;
                    let geodesic = interpolation_geodesic(
                        &metric,
                        &setup.decoded,
                        &first,
                        &second,
                        alpha,
                        &options,
                        seed,
                    )
                    .expect("geodesic term");
                    let local = interpolation_local_euclidean(
                        &setup.decoded,
                        &first,
                        &second,
                        alpha,
                        &options,
                    )
                    .expect("local term");
                    black_box((geodesic, local))
                })
            },
        );
    }

    group.throughput(Throughput::Elements((n * n) as u64));
    group.bench_function(BenchmarkId::new("interpolation_local_euclidean", format!("n{n}")), |b| {
        b.iter(|| {
            black_box(
                interpolation_local_euclidean(&setup.decoded, &first, &second, alpha, &options)
                    .unwrap(),
            )
        })
    });
    group.bench_function(BenchmarkId::new("reconstruction_relative", format!("n{n}")), |b| {
        b.iter(|| black_box(reconstruction(&setup.decoded, &first, &options).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, bench_losses);
criterion_main!(benches);
