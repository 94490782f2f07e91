//! The heat geodesic metric inside the terms: gradients against central finite differences,
//! zero at the target, rigid-motion invariance, unbiased row sampling, degenerate decoded
//! meshes, and the solver pool under the parallel batch evaluator.

mod common;

use common::*;
use limp_losses::heat_geodesics::{HeatOptions, PoissonShift, Sources, geodesic_distances};
use limp_losses::{
    DecodedShape, DistanceTarget, ErrorForm, HeatGeodesicMetric, HeatGeodesicOptions, LossError,
    LossEvaluator, LossOptions, Metric, Reduction, ShapeTargets, SourceRows, SourceSampling,
    Target, TermKind, TermOptions, TermRequest, TermWeights, disent_extrinsic,
    interpolation_geodesic, metric_preservation,
};

/// Step of the finite differences: truncation (∝ h²) and round-off (∝ 1e-16/h) are both
/// around 1e-10 relative; the heat crate's own checks use the same step and bound.
const STEP: f64 = 1e-5;
const TOLERANCE: f64 = 1e-5;

fn meshes() -> Vec<(&'static str, Mesh)> {
    vec![
        ("icosphere", icosphere(1)),
        ("torus", torus(8, 6, 1.0, 0.4)),
        ("bumpy sphere", bumpy_sphere(1, 0.3, 5)),
    ]
}

/// Symmetrized heat distances of a data shape, as a dataset would precompute them.
// `HeatOptions` is `#[non_exhaustive]`: it cannot be built with a struct expression here.
#[allow(clippy::field_reassign_with_default)]
fn data_geodesics(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<f64> {
    let mut options = HeatOptions::default();
    options.symmetrize = true;
    geodesic_distances(positions, faces, &Sources::All, &options).expect("data geodesics").values
}

fn metric(mesh: &Mesh, sources: SourceSampling, symmetrize: bool) -> HeatGeodesicMetric {
    let options = HeatGeodesicOptions { sources, symmetrize, ..HeatGeodesicOptions::default() };
    HeatGeodesicMetric::new(mesh.positions.len(), &mesh.faces, options).expect("heat metric")
}

struct Pair {
    first: Vec<[f64; 3]>,
    second: Vec<[f64; 3]>,
    first_geodesic: Vec<f64>,
    second_geodesic: Vec<f64>,
}

impl Pair {
    fn new(mesh: &Mesh, seed: u64) -> Self {
        let first = jittered(&mesh.positions, 0.02, seed);
        let second: Vec<[f64; 3]> = jittered(&mesh.positions, 0.02, seed + 1)
            .iter()
            .map(|p| [1.2 * p[0], p[1], 0.9 * p[2]])
            .collect();
        let first_geodesic = data_geodesics(&first, &mesh.faces);
        let second_geodesic = data_geodesics(&second, &mesh.faces);
        Self { first, second, first_geodesic, second_geodesic }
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

#[test]
fn geodesic_terms_match_finite_differences() {
    let options = TermOptions::default();
    for (name, mesh) in meshes() {
        let pair = Pair::new(&mesh, 3);
        let (first, second) = pair.targets();
        let decoded = jittered(&pair.first, 0.05, 9);
        for (label, metric) in [
            ("all pairs, symmetrized", metric(&mesh, SourceSampling::All, true)),
            ("all pairs", metric(&mesh, SourceSampling::All, false)),
            ("10 sampled rows", metric(&mesh, SourceSampling::Random { count: 10 }, true)),
        ] {
            let interpolation = |p: &[[f64; 3]]| {
                ok(interpolation_geodesic(&metric, p, &first, &second, 0.3, &options, 17))
            };
            let output = interpolation(&decoded);
            assert!(output.value > 0.0);
            let numeric = numeric_gradient(&decoded, |p| interpolation(p).value, STEP);
            let error = relative_difference(&output.gradient, &numeric);
            assert!(
                error <= TOLERANCE,
                "interpolation-geodesic, {label}, on {name}: relative error {error:e}"
            );

            let extrinsic = |p: &[[f64; 3]]| ok(disent_extrinsic(&metric, p, &first, &options, 5));
            let output = extrinsic(&decoded);
            let numeric = numeric_gradient(&decoded, |p| extrinsic(p).value, STEP);
            let error = relative_difference(&output.gradient, &numeric);
            assert!(
                error <= TOLERANCE,
                "disent-extrinsic, {label}, on {name}: relative error {error:e}"
            );
        }
    }
}

#[test]
fn relative_geodesic_error_matches_finite_differences() {
    // The relative form through the heat metric: exercises a different D̄ than the absolute one.
    let mesh = bumpy_sphere(1, 0.2, 8);
    let pair = Pair::new(&mesh, 4);
    let (first, _) = pair.targets();
    let decoded = jittered(&pair.first, 0.05, 10);
    let metric = metric(&mesh, SourceSampling::All, true);
    let target = Target::Single(first.geodesic);
    let value = |p: &[[f64; 3]]| {
        ok(metric_preservation(&metric, p, &target, ErrorForm::relative(), Reduction::Sum, 0))
    };
    let numeric = numeric_gradient(&decoded, |p| value(p).value, STEP);
    let error = relative_difference(&value(&decoded).gradient, &numeric);
    assert!(error <= TOLERANCE, "relative error {error:e}");
}

#[test]
fn geodesic_terms_vanish_at_the_target_and_ignore_rigid_motions() {
    let options = TermOptions::default();
    for (name, mesh) in meshes() {
        let pair = Pair::new(&mesh, 5);
        let (first, second) = pair.targets();
        let metric = metric(&mesh, SourceSampling::All, true);
        // The decoded shape is the data shape itself: the targets are its own heat distances.
        let at_target = ok(disent_extrinsic(&metric, &pair.first, &first, &options, 0));
        assert!(at_target.value <= 1e-24, "{name}: {}", at_target.value);
        assert!(max_abs(&at_target.gradient) <= 1e-12, "{name}");
        let at_endpoint =
            ok(interpolation_geodesic(&metric, &pair.second, &first, &second, 1.0, &options, 0));
        assert!(at_endpoint.value <= 1e-24, "{name}: α = 1 endpoint {}", at_endpoint.value);

        let decoded = jittered(&pair.first, 0.05, 11);
        let matrix = rotation([0.3, -0.5, 0.8, 0.1]);
        let moved = rigid_motion(&decoded, &matrix, [2.0, -1.0, 0.5]);
        let before =
            ok(interpolation_geodesic(&metric, &decoded, &first, &second, 0.6, &options, 0));
        let after = ok(interpolation_geodesic(&metric, &moved, &first, &second, 0.6, &options, 0));
        assert!((before.value - after.value).abs() <= 1e-9 * before.value, "{name}");
        let scale = max_abs(&before.gradient);
        for (a, b) in before.gradient.iter().zip(&after.gradient) {
            let turned = rotate(&matrix, a);
            for c in 0..3 {
                assert!(
                    (turned[c] - b[c]).abs() <= 1e-7 * scale,
                    "{name}: gradient turns with the shape"
                );
            }
        }
    }
}

/// A fixed row subset of an unsymmetrized heat metric (sampled rows are never symmetrized).
#[derive(Debug)]
struct Rows<'m> {
    inner: &'m HeatGeodesicMetric,
    rows: SourceRows,
}

impl Metric for Rows<'_> {
    fn name(&self) -> &'static str {
        "heat-rows"
    }

    fn fingerprint(&self) -> String {
        "test Rows<'_>".into()
    }
    fn select_rows(&self, _: usize, _: u64) -> SourceRows {
        self.rows.clone()
    }
    fn forward<'a>(
        &'a self,
        positions: &'a [[f64; 3]],
        rows: &SourceRows,
    ) -> Result<limp_losses::MetricForward<'a>, LossError> {
        self.inner.forward(positions, rows)
    }
}

#[test]
fn sampled_rows_average_to_the_all_rows_term() {
    let mesh = icosphere(1);
    let n = mesh.positions.len();
    let pair = Pair::new(&mesh, 6);
    let (first, _) = pair.targets();
    let decoded = jittered(&pair.first, 0.05, 12);
    let heat = metric(&mesh, SourceSampling::All, false);
    let target = Target::Single(first.geodesic);
    let full =
        ok(metric_preservation(&heat, &decoded, &target, ErrorForm::Absolute, Reduction::Mean, 0));
    let mut value = 0.0;
    let mut gradient = vec![[0.0; 3]; n];
    for row in 0..n as u32 {
        let one = Rows { inner: &heat, rows: SourceRows::Subset(vec![row]) };
        let estimate = ok(metric_preservation(
            &one,
            &decoded,
            &target,
            ErrorForm::Absolute,
            Reduction::Mean,
            0,
        ));
        value += estimate.value / n as f64;
        for (g, e) in gradient.iter_mut().zip(&estimate.gradient) {
            for c in 0..3 {
                g[c] += e[c] / n as f64;
            }
        }
    }
    assert!((value - full.value).abs() <= 1e-10 * full.value, "{value} vs {}", full.value);
    assert!(relative_difference(&gradient, &full.gradient) <= 1e-9);

    // The sampling metric draws its rows from the seed: same seed, same rows.
    let sampled = metric(&mesh, SourceSampling::Random { count: 8 }, true);
    assert_eq!(sampled.select_rows(n, 4), sampled.select_rows(n, 4));
    assert_ne!(sampled.select_rows(n, 4), sampled.select_rows(n, 5));
    assert_eq!(sampled.select_rows(n, 4).len(n), 8);
    assert_eq!(
        metric(&mesh, SourceSampling::Random { count: 1000 }, true).select_rows(n, 0),
        SourceRows::All
    );
}

#[test]
fn degenerate_decoded_meshes_are_typed_errors_and_skipped() {
    let mesh = icosphere(1);
    let pair = Pair::new(&mesh, 7);
    let (first, second) = pair.targets();
    let metric = metric(&mesh, SourceSampling::All, true);
    let options = TermOptions::default();

    // Collapse one face: its three vertices meet at one point.
    let mut collapsed = jittered(&pair.first, 0.02, 13);
    let face = mesh.faces[4];
    for &v in &face[1..] {
        collapsed[v as usize] = collapsed[face[0] as usize];
    }
    let error = disent_extrinsic(&metric, &collapsed, &first, &options, 0).unwrap_err();
    assert!(matches!(error, LossError::Geodesic(_)), "{error}");
    // Everything at one point.
    let point = vec![[0.5, 0.5, 0.5]; pair.first.len()];
    assert!(disent_extrinsic(&metric, &point, &first, &options, 0).is_err());
    let mut not_finite = pair.first.clone();
    not_finite[3][2] = f64::NAN;
    assert!(matches!(
        disent_extrinsic(&metric, &not_finite, &first, &options, 0),
        Err(LossError::NonFinitePosition { vertex: 3 })
    ));

    let evaluator = LossEvaluator::new(Box::new(metric), LossOptions::default()).unwrap();
    let shapes = [
        DecodedShape {
            positions: &collapsed,
            request: TermRequest::Interpolation { first, second, alpha: 0.5 },
        },
        DecodedShape { positions: &point, request: TermRequest::DisentExtrinsic { target: first } },
        DecodedShape {
            positions: &pair.second,
            request: TermRequest::DisentExtrinsic { target: first },
        },
    ];
    let result = evaluator.evaluate(&shapes, 0);
    assert!(result.total.is_finite());
    assert!(result.gradients.iter().flatten().flatten().all(|c| c.is_finite()));
    assert_eq!(result.term(TermKind::InterpolationGeodesic).skipped, 1);
    assert_eq!(result.term(TermKind::DisentExtrinsic).skipped, 1);
    assert_eq!(result.term(TermKind::DisentExtrinsic).evaluated, 1);
    assert!(result.gradients[1].iter().all(|g| *g == [0.0; 3]));
    assert!(max_abs(&result.gradients[2]) > 0.0);
}

#[test]
fn parallel_batches_share_the_solver_pool() {
    let mesh = torus(8, 6, 1.0, 0.4);
    let pair = Pair::new(&mesh, 8);
    let (first, second) = pair.targets();
    let decoded: Vec<Vec<[f64; 3]>> = (0..6).map(|s| jittered(&pair.first, 0.05, 20 + s)).collect();
    let shapes: Vec<DecodedShape<'_>> = decoded
        .iter()
        .enumerate()
        .map(|(s, positions)| DecodedShape {
            positions,
            request: if s % 2 == 0 {
                TermRequest::Interpolation { first, second, alpha: 0.1 * s as f64 }
            } else {
                TermRequest::DisentExtrinsic { target: second }
            },
        })
        .collect();
    let weights = TermWeights { interpolation_local_euclidean: 0.0, ..TermWeights::default() };
    let options =
        LossOptions { weights, shape_reduction: Reduction::Sum, ..LossOptions::default() };
    let evaluator =
        LossEvaluator::new(Box::new(metric(&mesh, SourceSampling::All, true)), options).unwrap();
    let batch = evaluator.evaluate(&shapes, 3);
    assert!(batch.skipped.is_empty());
    let one_by_one = metric(&mesh, SourceSampling::All, true);
    let term_options = TermOptions::default();
    for (s, positions) in decoded.iter().enumerate() {
        let output = if s % 2 == 0 {
            ok(interpolation_geodesic(
                &one_by_one,
                positions,
                &first,
                &second,
                0.1 * s as f64,
                &term_options,
                0,
            ))
        } else {
            ok(disent_extrinsic(&one_by_one, positions, &second, &term_options, 0))
        };
        assert!(relative_difference(&batch.gradients[s], &output.gradient) <= 1e-12, "shape {s}");
    }
}

/// With a fixed triangulation replaying a reference's flips, an evaluation does not depend on
/// what the pool's solvers measured before: a shape far from the reference (its replay refused,
/// so it is flipped afresh) leaves no trace on the shapes measured after it, in any order.
#[test]
fn a_fixed_triangulation_measures_every_shape_from_the_reference() {
    use limp_losses::heat_geodesics::Triangulation;
    let mesh = bumpy_sphere(2, 0.3, 5);
    let n = mesh.positions.len();
    let options = HeatGeodesicOptions {
        heat: HeatOptions { triangulation: Triangulation::Fixed, ..HeatOptions::default() },
        ..HeatGeodesicOptions::default()
    };
    let build = || {
        HeatGeodesicMetric::new(n, &mesh.faces, options.clone())
            .unwrap()
            .with_reference_geometry(&mesh.positions)
            .unwrap()
    };
    let near = jittered(&mesh.positions, 1e-4, 1);
    let far = jittered(&mesh.positions, 0.2, 2);
    let measure = |metric: &HeatGeodesicMetric, shape: &[[f64; 3]]| {
        metric.forward(shape, &SourceRows::All).unwrap().distances
    };
    let first = build();
    let near_alone = measure(&first, &near);
    let second = build();
    let _ = measure(&second, &far);
    let near_after_far = measure(&second, &near);
    assert_eq!(near_alone, near_after_far, "the far shape's flips leaked into the next shape");
    // The near shape replays the reference's flips: its distances differ from its own fresh
    // Delaunay flips' only slightly, and the Delaunay-mode metric is refused a reference.
    let delaunay = HeatGeodesicMetric::new(n, &mesh.faces, HeatGeodesicOptions::default()).unwrap();
    let fresh = measure(&delaunay, &near);
    let difference = near_alone.iter().zip(&fresh).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    println!("fixed vs fresh flips, largest difference {difference:e}");
    assert!(difference < 1e-2, "{difference}");
    let refused = HeatGeodesicMetric::new(n, &mesh.faces, HeatGeodesicOptions::default())
        .unwrap()
        .with_reference_geometry(&mesh.positions);
    assert!(matches!(refused, Err(LossError::InvalidOption { .. })), "{refused:?}");
    assert!(Metric::fingerprint(&first).contains("triangulation=Fixed"));
}

/// The Poisson shift changes the distances, so the key: the mass-weighted shift, the only one
/// when keys were first written, keeps its old spelling, and geometry-central's `δI` (the heat
/// method's default) is spelled out.
#[test]
fn the_poisson_shift_enters_the_fingerprint_with_the_old_spelling_for_the_mass_shift() {
    let with = |poisson_shift| {
        let heat = HeatOptions { poisson_shift, ..HeatOptions::default() };
        HeatGeodesicOptions { heat, ..HeatGeodesicOptions::default() }.fingerprint()
    };
    let mass = with(PoissonShift::Mass(1e-6));
    let identity = with(PoissonShift::Identity(1e-6));
    assert!(mass.contains(" poisson_regularization=1e-6 "), "{mass}");
    assert!(identity.contains(" poisson_shift=Identity(1e-6) "), "{identity}");
    assert_eq!(HeatGeodesicOptions::default().fingerprint(), identity);
    assert_ne!(with(PoissonShift::Identity(5e-7)), identity);
    assert_ne!(with(PoissonShift::Mass(1e-5)), mass);
}
