//! The batch evaluator: per-term values and one gradient per decoded shape, weights, skipped
//! (degenerate) shapes, and reproducible row sampling.

mod common;

use common::*;
use limp_losses::sampling::sample_source_rows;
use limp_losses::{
    DecodedShape, DistanceTarget, EuclideanMetric, LossError, LossEvaluator, LossOptions, Metric,
    MetricForward, Reduction, ShapeTargets, SourceRows, TermKind, TermOptions, TermRequest,
    TermWeights, disent_extrinsic, disent_intrinsic, interpolation_geodesic,
    interpolation_local_euclidean, reconstruction, reconstruction_local, reconstruction_points,
};

/// The Euclidean metric on `count` random rows per shape: a stand-in for the sampling heat metric.
#[derive(Debug)]
struct SampledEuclidean {
    count: usize,
}

impl Metric for SampledEuclidean {
    fn name(&self) -> &'static str {
        "sampled-euclidean"
    }

    fn fingerprint(&self) -> String {
        "test SampledEuclidean".into()
    }
    fn select_rows(&self, num_vertices: usize, seed: u64) -> SourceRows {
        SourceRows::Subset(sample_source_rows(num_vertices, self.count, seed))
    }
    fn forward<'a>(
        &'a self,
        positions: &'a [[f64; 3]],
        rows: &SourceRows,
    ) -> Result<MetricForward<'a>, LossError> {
        EuclideanMetric.forward(positions, rows)
    }
}

struct Data {
    shapes: Vec<Vec<[f64; 3]>>,
    geodesics: Vec<Vec<f64>>,
}

impl Data {
    fn new() -> Self {
        let base = bumpy_sphere(1, 0.2, 3).positions;
        let shapes: Vec<Vec<[f64; 3]>> = (0..3).map(|s| jittered(&base, 0.1, 100 + s)).collect();
        let geodesics = shapes.iter().map(|s| euclidean_matrix(&jittered(s, 0.03, 7))).collect();
        Self { shapes, geodesics }
    }

    fn targets(&self, index: usize) -> ShapeTargets<'_> {
        let n = self.shapes[index].len();
        ShapeTargets {
            euclidean: DistanceTarget::euclidean(&self.shapes[index]),
            geodesic: DistanceTarget::dense(&self.geodesics[index], n).unwrap(),
        }
    }
}

fn term_options() -> TermOptions {
    TermOptions { local_fraction: 0.4, ..TermOptions::default() }
}

fn weights() -> TermWeights {
    TermWeights {
        reconstruction: 1.0,
        interpolation_geodesic: 0.5,
        interpolation_local_euclidean: 2.0,
        disent_intrinsic: 3.0,
        disent_extrinsic: 0.25,
        reconstruction_points: 1.5,
        reconstruction_local: 0.7,
    }
}

fn decoded(data: &Data) -> Vec<Vec<[f64; 3]>> {
    (0..5).map(|s| jittered(&data.shapes[s % 3], 0.08, 200 + s as u64)).collect()
}

fn batch<'a>(data: &'a Data, decoded: &'a [Vec<[f64; 3]>]) -> Vec<DecodedShape<'a>> {
    vec![
        DecodedShape {
            positions: &decoded[0],
            request: TermRequest::Reconstruction { target: data.targets(0) },
        },
        DecodedShape {
            positions: &decoded[1],
            request: TermRequest::Reconstruction { target: data.targets(1) },
        },
        DecodedShape {
            positions: &decoded[2],
            request: TermRequest::Interpolation {
                first: data.targets(2),
                second: data.targets(0),
                alpha: 0.35,
            },
        },
        DecodedShape {
            positions: &decoded[3],
            request: TermRequest::DisentIntrinsic { target: data.targets(0) },
        },
        DecodedShape {
            positions: &decoded[4],
            request: TermRequest::DisentExtrinsic { target: data.targets(1) },
        },
    ]
}

#[test]
fn batch_matches_the_terms_one_by_one() {
    let data = Data::new();
    let decoded = decoded(&data);
    let shapes = batch(&data, &decoded);
    let options =
        LossOptions { terms: term_options(), weights: weights(), shape_reduction: Reduction::Mean };
    let evaluator = LossEvaluator::new(Box::new(EuclideanMetric), options).unwrap();
    let result = evaluator.evaluate(&shapes, 1);
    assert!(result.skipped.is_empty());

    let t = term_options();
    let recon = [
        ok(reconstruction(&decoded[0], &data.targets(0), &t)),
        ok(reconstruction(&decoded[1], &data.targets(1), &t)),
    ];
    let geodesic = ok(interpolation_geodesic(
        &EuclideanMetric,
        &decoded[2],
        &data.targets(2),
        &data.targets(0),
        0.35,
        &t,
        0,
    ));
    let local = ok(interpolation_local_euclidean(
        &decoded[2],
        &data.targets(2),
        &data.targets(0),
        0.35,
        &t,
    ));
    let intrinsic = ok(disent_intrinsic(&decoded[3], &data.targets(0), &t));
    let extrinsic = ok(disent_extrinsic(&EuclideanMetric, &decoded[4], &data.targets(1), &t, 0));

    let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * (a.abs() + b.abs());
    let recon_mean = (recon[0].value + recon[1].value) / 2.0;
    assert!(close(result.term(TermKind::Reconstruction).value, recon_mean));
    assert_eq!(result.term(TermKind::Reconstruction).evaluated, 2);
    let points = [
        ok(reconstruction_points(&decoded[0], &data.targets(0))),
        ok(reconstruction_points(&decoded[1], &data.targets(1))),
    ];
    let points_mean = (points[0].value + points[1].value) / 2.0;
    let locals = [
        ok(reconstruction_local(&decoded[0], &data.targets(0), &t)),
        ok(reconstruction_local(&decoded[1], &data.targets(1), &t)),
    ];
    // It is the local-Euclidean interpolation term with the shape at both ends.
    let same =
        ok(interpolation_local_euclidean(&decoded[0], &data.targets(0), &data.targets(0), 0.0, &t));
    assert_eq!(locals[0].value, same.value);
    assert!(locals[0].value > 0.0 && locals[0].pairs > 0);
    let local_mean = (locals[0].value + locals[1].value) / 2.0;
    assert!(close(result.term(TermKind::ReconstructionLocal).value, local_mean));
    assert!(close(result.term(TermKind::ReconstructionPoints).value, points_mean));
    assert_eq!(result.term(TermKind::ReconstructionPoints).evaluated, 2);
    assert!(close(result.term(TermKind::InterpolationGeodesic).value, geodesic.value));
    assert!(close(result.term(TermKind::InterpolationLocalEuclidean).value, local.value));
    assert!(close(result.term(TermKind::DisentIntrinsic).value, intrinsic.value));
    assert!(close(result.term(TermKind::DisentExtrinsic).value, extrinsic.value));
    let w = weights();
    let total = recon_mean
        + w.interpolation_geodesic * geodesic.value
        + w.interpolation_local_euclidean * local.value
        + w.disent_intrinsic * intrinsic.value
        + w.disent_extrinsic * extrinsic.value
        + w.reconstruction_points * points_mean
        + w.reconstruction_local * local_mean;
    assert!(close(result.total, total));

    // Shape 2 feeds both halves of the interpolation; the recon shapes share the 1/2 of the mean.
    for v in 0..decoded[2].len() {
        for c in 0..3 {
            let expected = w.interpolation_geodesic * geodesic.gradient[v][c]
                + w.interpolation_local_euclidean * local.gradient[v][c];
            assert!((result.gradients[2][v][c] - expected).abs() <= 1e-15 + 1e-12 * expected.abs());
            let expected = 0.5 * recon[0].gradient[v][c]
                + 0.5 * w.reconstruction_points * points[0].gradient[v][c]
                + 0.5 * w.reconstruction_local * locals[0].gradient[v][c];
            assert!((result.gradients[0][v][c] - expected).abs() <= 1e-15 + 1e-12 * expected.abs());
            assert!((result.gradients[3][v][c] - 3.0 * intrinsic.gradient[v][c]).abs() <= 1e-15);
        }
    }
    // Each term's share of the gradient: the norm of its weighted part over the batch.
    let norm = |parts: &[(f64, &[[f64; 3]])]| -> f64 {
        parts
            .iter()
            .flat_map(|(f, g)| g.iter().flatten().map(move |c| (f * c).powi(2)))
            .sum::<f64>()
            .sqrt()
    };
    let expected = [
        (TermKind::Reconstruction, norm(&[(0.5, &recon[0].gradient), (0.5, &recon[1].gradient)])),
        (
            TermKind::ReconstructionPoints,
            norm(&[(0.75, &points[0].gradient), (0.75, &points[1].gradient)]),
        ),
        (
            TermKind::ReconstructionLocal,
            norm(&[(0.35, &locals[0].gradient), (0.35, &locals[1].gradient)]),
        ),
        (TermKind::InterpolationGeodesic, norm(&[(0.5, &geodesic.gradient)])),
        (TermKind::InterpolationLocalEuclidean, norm(&[(2.0, &local.gradient)])),
        (TermKind::DisentIntrinsic, norm(&[(3.0, &intrinsic.gradient)])),
        (TermKind::DisentExtrinsic, norm(&[(0.25, &extrinsic.gradient)])),
    ];
    for (kind, norm) in expected {
        let found = result.term(kind).gradient_norm;
        assert!(norm > 0.0 && close(found, norm), "{kind:?}: {found} vs {norm}");
    }
}

#[test]
fn batch_gradient_matches_finite_differences_of_the_total() {
    let data = Data::new();
    let decoded = decoded(&data);
    for shape_reduction in [Reduction::Mean, Reduction::Sum] {
        let options = LossOptions { terms: term_options(), weights: weights(), shape_reduction };
        let evaluator =
            LossEvaluator::new(Box::new(SampledEuclidean { count: 9 }), options).unwrap();
        let result = evaluator.evaluate(&batch(&data, &decoded), 77);
        for shape in [0, 2, 4] {
            let total_with = |positions: &[[f64; 3]]| {
                let mut moved = decoded.clone();
                moved[shape] = positions.to_vec();
                evaluator.evaluate(&batch(&data, &moved), 77).total
            };
            assert_gradient_matches(
                &format!("batch total, shape {shape}, {shape_reduction:?}"),
                &decoded[shape],
                &result.gradients[shape],
                total_with,
                1e-5,
                1e-8,
                1e-5,
            );
        }
    }
}

#[test]
fn zero_weights_switch_terms_off() {
    let data = Data::new();
    let decoded = decoded(&data);
    let weights = TermWeights { interpolation_geodesic: 0.0, disent_extrinsic: 0.0, ..weights() };
    let options = LossOptions { terms: term_options(), weights, shape_reduction: Reduction::Mean };
    // A geodesic metric that fails would show up as skipped terms if it were called.
    let evaluator = LossEvaluator::new(Box::new(Failing), options).unwrap();
    let result = evaluator.evaluate(&batch(&data, &decoded), 0);
    assert!(result.skipped.is_empty());
    assert_eq!(result.term(TermKind::InterpolationGeodesic).evaluated, 0);
    assert_eq!(result.term(TermKind::DisentExtrinsic).evaluated, 0);
    assert_eq!(result.term(TermKind::InterpolationLocalEuclidean).evaluated, 1);
    assert!(result.gradients[4].iter().all(|g| *g == [0.0; 3]));
    assert!(max_abs(&result.gradients[2]) > 0.0);
}

#[derive(Debug)]
struct Failing;

impl Metric for Failing {
    fn name(&self) -> &'static str {
        "failing"
    }

    fn fingerprint(&self) -> String {
        "test Failing".into()
    }
    fn forward<'a>(
        &'a self,
        _: &'a [[f64; 3]],
        _: &SourceRows,
    ) -> Result<MetricForward<'a>, LossError> {
        Err(LossError::Metric { metric: "failing", message: "always fails".into() })
    }
}

#[test]
fn degenerate_shapes_are_skipped_with_zero_gradient() {
    let data = Data::new();
    let mut decoded = decoded(&data);
    decoded[0][5][1] = f64::NAN;
    decoded[3][0][0] = f64::INFINITY;
    let short = decoded[1][..10].to_vec();
    let mut shapes = batch(&data, &decoded);
    shapes[1].positions = &short;
    let options =
        LossOptions { terms: term_options(), weights: weights(), shape_reduction: Reduction::Mean };
    let evaluator = LossEvaluator::new(Box::new(Failing), options).unwrap();
    let result = evaluator.evaluate(&shapes, 0);

    assert!(result.total.is_finite());
    for gradient in &result.gradients {
        assert!(gradient.iter().flatten().all(|c| c.is_finite()));
    }
    let skipped: Vec<(usize, TermKind)> =
        result.skipped.iter().map(|s| (s.shape, s.term)).collect();
    assert_eq!(
        skipped,
        vec![
            (0, TermKind::Reconstruction),
            (0, TermKind::ReconstructionPoints),
            (0, TermKind::ReconstructionLocal),
            (1, TermKind::Reconstruction),
            (1, TermKind::ReconstructionPoints),
            (1, TermKind::ReconstructionLocal),
            (2, TermKind::InterpolationGeodesic),
            (3, TermKind::DisentIntrinsic),
            (4, TermKind::DisentExtrinsic),
        ]
    );
    assert!(matches!(result.skipped[0].error, LossError::NonFinitePosition { vertex: 5 }));
    assert!(matches!(result.skipped[1].error, LossError::NonFinitePosition { vertex: 5 }));
    assert!(matches!(result.skipped[3].error, LossError::VertexCount { decoded: 10, .. }));
    assert!(matches!(result.skipped[4].error, LossError::VertexCount { decoded: 10, .. }));
    assert!(matches!(result.skipped[7].error, LossError::NonFinitePosition { vertex: 0 }));
    assert_eq!(result.term(TermKind::Reconstruction).skipped, 2);
    assert_eq!(result.term(TermKind::ReconstructionPoints).skipped, 2);
    assert_eq!(result.term(TermKind::Reconstruction).evaluated, 0);
    assert_eq!(result.term(TermKind::Reconstruction).value, 0.0);
    for shape in [0, 1, 3, 4] {
        assert!(result.gradients[shape].iter().all(|g| *g == [0.0; 3]), "shape {shape}");
    }
    // The local half of the interpolation still counts.
    assert_eq!(result.term(TermKind::InterpolationLocalEuclidean).evaluated, 1);
    assert!(result.term(TermKind::InterpolationLocalEuclidean).value > 0.0);
}

#[test]
fn sampling_is_reproducible_from_the_seed() {
    let data = Data::new();
    let decoded = decoded(&data);
    let options =
        LossOptions { terms: term_options(), weights: weights(), shape_reduction: Reduction::Mean };
    let evaluator = LossEvaluator::new(Box::new(SampledEuclidean { count: 5 }), options).unwrap();
    let shapes = batch(&data, &decoded);
    let first = evaluator.evaluate(&shapes, 11);
    let again = evaluator.evaluate(&shapes, 11);
    let other = evaluator.evaluate(&shapes, 12);
    assert_eq!(first.total, again.total);
    assert_eq!(first.gradients, again.gradients);
    assert_ne!(
        first.term(TermKind::DisentExtrinsic).value,
        other.term(TermKind::DisentExtrinsic).value
    );
    // Terms that do not sample do not depend on the seed.
    assert_eq!(
        first.term(TermKind::Reconstruction).value,
        other.term(TermKind::Reconstruction).value
    );
}

#[test]
fn invalid_options_are_refused() {
    let bad_weight = LossOptions {
        weights: TermWeights { reconstruction: -1.0, ..TermWeights::default() },
        ..Default::default()
    };
    assert!(matches!(
        LossEvaluator::new(Box::new(EuclideanMetric), bad_weight),
        Err(LossError::InvalidOption { name: "weights", .. })
    ));
    let bad_fraction = LossOptions {
        terms: TermOptions { local_fraction: 0.0, ..TermOptions::default() },
        ..Default::default()
    };
    assert!(LossEvaluator::new(Box::new(EuclideanMetric), bad_fraction).is_err());
    let mut evaluator =
        LossEvaluator::new(Box::new(EuclideanMetric), LossOptions::default()).unwrap();
    assert!(
        evaluator
            .set_weights(TermWeights { disent_extrinsic: f64::NAN, ..TermWeights::default() })
            .is_err()
    );
    assert!(
        evaluator
            .set_weights(TermWeights { disent_extrinsic: 10.0, ..TermWeights::default() })
            .is_ok()
    );
    assert_eq!(evaluator.options().weights.disent_extrinsic, 10.0);
}
