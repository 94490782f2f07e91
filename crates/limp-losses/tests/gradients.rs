//! Every term's gradient against central finite differences (f64) on small meshes, and the
//! unbiasedness of the sampled-row estimates.

mod common;

use common::*;
use limp_losses::{
    DistanceTarget, ErrorForm, EuclideanMetric, LocalEuclideanMetric, Metric, Reduction,
    ShapeTargets, SourceRows, Target, TermOptions, TermOutput, disent_extrinsic, disent_intrinsic,
    interpolation_geodesic, interpolation_local_euclidean, metric_preservation, reconstruction,
    reconstruction_local, reconstruction_points,
};

/// Step and tolerances of every check: h = 1e-5 leaves a truncation error ~h² and a rounding
/// error ~1e-16/h, both far below 1e-8 for values of order one.
const STEP: f64 = 1e-5;
const ABSOLUTE: f64 = 1e-8;
const RELATIVE: f64 = 1e-5;

/// Three data shapes on shared connectivity and their matrices; the "geodesic" targets are a
/// stand-in (Euclidean matrices of other shapes) until a geodesic metric is used.
struct Fixture {
    first: Vec<[f64; 3]>,
    second: Vec<[f64; 3]>,
    first_geodesic: Vec<f64>,
    second_geodesic: Vec<f64>,
    decoded: Vec<[f64; 3]>,
}

impl Fixture {
    fn new(mesh: &Mesh, seed: u64) -> Self {
        let first = mesh.positions.clone();
        let second = jittered(&first, 0.15, seed + 1);
        let first_geodesic = euclidean_matrix(&jittered(&first, 0.05, seed + 2));
        let second_geodesic = euclidean_matrix(&jittered(&second, 0.05, seed + 3));
        let decoded = jittered(&first, 0.1, seed + 4);
        Self { first, second, first_geodesic, second_geodesic, decoded }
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

fn meshes() -> Vec<(&'static str, Mesh)> {
    vec![
        ("icosphere", icosphere(1)),
        ("torus", torus(8, 6, 1.0, 0.4)),
        ("bumpy sphere", bumpy_sphere(1, 0.3, 5)),
    ]
}

/// Small meshes have few pairs within 10 % of the diameter; a wider neighborhood keeps the
/// local terms non-trivial.
fn options() -> TermOptions {
    TermOptions { local_fraction: 0.4, ..TermOptions::default() }
}

fn check(label: &str, decoded: &[[f64; 3]], term: impl Fn(&[[f64; 3]]) -> TermOutput) {
    let output = term(decoded);
    assert!(output.value > 0.0, "{label}: the decoded shape should not match its target");
    assert_gradient_matches(
        label,
        decoded,
        &output.gradient,
        |p| term(p).value,
        STEP,
        ABSOLUTE,
        RELATIVE,
    );
}

#[test]
fn reconstruction_gradient_matches_finite_differences() {
    for (name, mesh) in meshes() {
        let fixture = Fixture::new(&mesh, 10);
        let (first, _) = fixture.targets();
        for form in
            [ErrorForm::relative(), ErrorForm::Absolute, ErrorForm::AbsoluteSquaredDistances]
        {
            for reduction in [Reduction::Mean, Reduction::Sum] {
                let options = TermOptions {
                    reconstruction_error: form,
                    pair_reduction: reduction,
                    ..options()
                };
                check(
                    &format!("reconstruction {form:?} {reduction:?} on {name}"),
                    &fixture.decoded,
                    |p| ok(reconstruction(p, &first, &options)),
                );
            }
        }
    }
}

#[test]
fn point_reconstruction_is_relative_to_the_spread_and_has_exact_gradients() {
    for (name, mesh) in meshes() {
        let fixture = Fixture::new(&mesh, 11);
        let (first, _) = fixture.targets();
        check(&format!("reconstruction-points on {name}"), &fixture.decoded, |p| {
            ok(reconstruction_points(p, &first))
        });
        check(&format!("reconstruction-local on {name}"), &fixture.decoded, |p| {
            ok(reconstruction_local(p, &first, &options()))
        });
        // Its definition: Σ|x' − x|² / Σ|x − x̄|².
        let n = fixture.first.len() as f64;
        let centroid: Vec<f64> =
            (0..3).map(|c| fixture.first.iter().map(|p| p[c]).sum::<f64>() / n).collect();
        let spread: f64 = fixture
            .first
            .iter()
            .map(|p| (0..3).map(|c| (p[c] - centroid[c]).powi(2)).sum::<f64>())
            .sum();
        let error: f64 = fixture
            .decoded
            .iter()
            .zip(&fixture.first)
            .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>())
            .sum();
        let value = ok(reconstruction_points(&fixture.decoded, &first)).value;
        assert!((value - error / spread).abs() < 1e-12 * value, "{name}: {value}");
        // Zero on the data itself; the same value in any unit of length.
        assert_eq!(ok(reconstruction_points(&fixture.first, &first)).value, 0.0);
        let scale = |points: &[[f64; 3]]| -> Vec<[f64; 3]> {
            points.iter().map(|p| [p[0] * 7.0, p[1] * 7.0, p[2] * 7.0]).collect()
        };
        let (data7, decoded7) = (scale(&fixture.first), scale(&fixture.decoded));
        let targets7 =
            ShapeTargets { euclidean: DistanceTarget::euclidean(&data7), geodesic: first.geodesic };
        let value7 = ok(reconstruction_points(&decoded7, &targets7)).value;
        assert!((value7 - value).abs() < 1e-12 * value, "{name}: {value7} vs {value}");
        // Unlike the distance terms, a rigid motion of the decoding is seen.
        let moved: Vec<[f64; 3]> = fixture.first.iter().map(|p| [p[1], -p[0], p[2]]).collect();
        assert!(ok(reconstruction_points(&moved, &first)).value > 0.1);
        assert!(ok(reconstruction(&moved, &first, &options())).value < 1e-20);
    }
    // A target without positions, or of another size, is refused.
    let fixture = Fixture::new(&icosphere(1), 12);
    let n = fixture.first.len();
    let matrix_only = ShapeTargets {
        euclidean: DistanceTarget::dense(&fixture.first_geodesic, n).unwrap(),
        geodesic: DistanceTarget::dense(&fixture.first_geodesic, n).unwrap(),
    };
    let error = reconstruction_points(&fixture.decoded, &matrix_only).unwrap_err().to_string();
    assert!(error.contains("positions"), "{error}");
    let (first, _) = fixture.targets();
    assert!(reconstruction_points(&fixture.decoded[1..], &first).is_err());
}

#[test]
fn interpolation_gradients_match_finite_differences() {
    for (name, mesh) in meshes() {
        let fixture = Fixture::new(&mesh, 20);
        let (first, second) = fixture.targets();
        let options = options();
        for alpha in [0.0, 0.3, 1.0] {
            check(
                &format!("interpolation-geodesic (Euclidean stand-in) α={alpha} on {name}"),
                &fixture.decoded,
                |p| {
                    ok(interpolation_geodesic(
                        &EuclideanMetric,
                        p,
                        &first,
                        &second,
                        alpha,
                        &options,
                        0,
                    ))
                },
            );
            let local = ok(interpolation_local_euclidean(
                &fixture.decoded,
                &first,
                &second,
                alpha,
                &options,
            ));
            assert!(
                local.pairs > 0 && local.pairs < mesh.positions.len() * (mesh.positions.len() - 1)
            );
            check(
                &format!("interpolation-local-euclidean α={alpha} on {name}"),
                &fixture.decoded,
                |p| ok(interpolation_local_euclidean(p, &first, &second, alpha, &options)),
            );
        }
    }
}

#[test]
fn disentanglement_gradients_match_finite_differences() {
    for (name, mesh) in meshes() {
        let fixture = Fixture::new(&mesh, 30);
        let (first, _) = fixture.targets();
        let options = options();
        check(&format!("disent-intrinsic on {name}"), &fixture.decoded, |p| {
            ok(disent_intrinsic(p, &first, &options))
        });
        check(&format!("disent-extrinsic (Euclidean stand-in) on {name}"), &fixture.decoded, |p| {
            ok(disent_extrinsic(&EuclideanMetric, p, &first, &options, 0))
        });
    }
}

#[test]
fn default_path_and_row_subsets_match_finite_differences() {
    let mesh = bumpy_sphere(1, 0.25, 9);
    let fixture = Fixture::new(&mesh, 40);
    let (first, second) = fixture.targets();
    let geodesic = Target::interpolated(first.geodesic, second.geodesic, 0.6).unwrap();
    let euclidean = Target::interpolated(first.euclidean, second.euclidean, 0.6).unwrap();
    let subset = SourceRows::Subset(vec![3, 17, 29, 40]);
    for rows in [SourceRows::All, subset] {
        let plain = FixedRows { inner: EuclideanMetric, rows: rows.clone() };
        let local = FixedRows {
            inner: LocalEuclideanMetric::new(geodesic, 0.4).unwrap(),
            rows: rows.clone(),
        };
        for reduction in [Reduction::Mean, Reduction::Sum] {
            for (label, metric, target) in [
                ("euclidean", &plain as &dyn Metric, &geodesic),
                ("local-euclidean", &local as &dyn Metric, &euclidean),
            ] {
                check(&format!("{label} rows {rows:?} {reduction:?}"), &fixture.decoded, |p| {
                    ok(metric_preservation(metric, p, target, ErrorForm::relative(), reduction, 0))
                });
            }
        }
    }
}

#[test]
fn fused_and_default_paths_agree() {
    let mesh = torus(7, 5, 1.0, 0.35);
    let fixture = Fixture::new(&mesh, 50);
    let (first, _) = fixture.targets();
    let target = Target::Single(first.geodesic);
    let fused = ok(metric_preservation(
        &EuclideanMetric,
        &fixture.decoded,
        &target,
        ErrorForm::Absolute,
        Reduction::Mean,
        0,
    ));
    let unfused_metric = FixedRows { inner: EuclideanMetric, rows: SourceRows::All };
    let unfused = ok(metric_preservation(
        &unfused_metric,
        &fixture.decoded,
        &target,
        ErrorForm::Absolute,
        Reduction::Mean,
        0,
    ));
    assert!((fused.value - unfused.value).abs() <= 1e-14 * fused.value);
    for (a, b) in fused.gradient.iter().zip(&unfused.gradient) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() <= 1e-14 * (1.0 + a[c].abs()));
        }
    }
    assert_eq!(fused.pairs, unfused.pairs);
}

/// The Euclidean metric skips pairs: a symmetric (Euclidean) target evaluates each unordered
/// pair once and counts it twice, a local mask evaluates its included pairs only. Both agree
/// with full rows through the default forward → objective → VJP path, for every error form.
#[test]
fn pair_skipping_paths_agree_with_full_rows() {
    let mesh = bumpy_sphere(2, 0.3, 5);
    let fixture = Fixture::new(&mesh, 60);
    let (first, second) = fixture.targets();
    let forms = [ErrorForm::relative(), ErrorForm::Absolute, ErrorForm::AbsoluteSquaredDistances];
    let agree = |label: &str, fast: &TermOutput, full: &TermOutput| {
        assert_eq!(fast.pairs, full.pairs, "{label}");
        assert!((fast.value - full.value).abs() <= 1e-12 * full.value, "{label}: {fast:?}");
        let scale = max_abs(&full.gradient);
        assert!(scale > 0.0, "{label}");
        for (a, b) in fast.gradient.iter().zip(&full.gradient) {
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() <= 1e-12 * scale, "{label}: {a:?} vs {b:?}");
            }
        }
    };
    let full_rows = FixedRows { inner: EuclideanMetric, rows: SourceRows::All };
    let interpolated = Target::interpolated(first.euclidean, second.euclidean, 0.3).unwrap();
    for form in forms {
        for target in [Target::Single(first.euclidean), interpolated] {
            let run = |metric: &dyn Metric| {
                ok(metric_preservation(metric, &fixture.decoded, &target, form, Reduction::Sum, 0))
            };
            agree(&format!("symmetric {form:?}"), &run(&EuclideanMetric), &run(&full_rows));
        }
        let mask = Target::interpolated(first.geodesic, second.geodesic, 0.3).unwrap();
        let local = LocalEuclideanMetric::new(mask, 0.2).unwrap();
        let local_full_rows = FixedRows { inner: local, rows: SourceRows::All };
        let run = |metric: &dyn Metric| {
            ok(metric_preservation(
                metric,
                &fixture.decoded,
                &interpolated,
                form,
                Reduction::Mean,
                0,
            ))
        };
        let (fast, full) = (run(&local), run(&local_full_rows));
        let n = fixture.decoded.len();
        assert!(fast.pairs > 0 && fast.pairs < n * (n - 1) / 2, "a local mask: {}", fast.pairs);
        agree(&format!("local {form:?}"), &fast, &full);
    }
}

/// Averaging the one-row estimates over every row gives the all-rows value and gradient
/// exactly (up to rounding): that is unbiasedness for a uniform choice of rows.
#[test]
fn row_estimates_average_to_the_full_term() {
    let mesh = icosphere(1);
    let fixture = Fixture::new(&mesh, 60);
    let (first, second) = fixture.targets();
    let n = mesh.positions.len();
    let geodesic = Target::interpolated(first.geodesic, second.geodesic, 0.4).unwrap();
    let euclidean = Target::interpolated(first.euclidean, second.euclidean, 0.4).unwrap();
    let local = LocalEuclideanMetric::new(geodesic, 0.4).unwrap();
    for (label, inner, target) in [
        ("all pairs", &EuclideanMetric as &dyn Metric, &geodesic),
        ("local mask", &local as &dyn Metric, &euclidean),
    ] {
        for reduction in [Reduction::Mean, Reduction::Sum] {
            let full = ok(metric_preservation(
                inner,
                &fixture.decoded,
                target,
                ErrorForm::relative(),
                reduction,
                0,
            ));
            let mut value = 0.0;
            let mut gradient = vec![[0.0; 3]; n];
            for row in 0..n as u32 {
                let metric = Borrowed { inner, rows: SourceRows::Subset(vec![row]) };
                let estimate = ok(metric_preservation(
                    &metric,
                    &fixture.decoded,
                    target,
                    ErrorForm::relative(),
                    reduction,
                    0,
                ));
                assert_eq!(estimate.rows, 1);
                value += estimate.value / n as f64;
                for (g, e) in gradient.iter_mut().zip(&estimate.gradient) {
                    for c in 0..3 {
                        g[c] += e[c] / n as f64;
                    }
                }
            }
            assert!(
                (value - full.value).abs() <= 1e-12 * full.value,
                "{label} {reduction:?}: {value} vs {}",
                full.value
            );
            let scale = max_abs(&full.gradient);
            for (g, f) in gradient.iter().zip(&full.gradient) {
                for c in 0..3 {
                    assert!(
                        (g[c] - f[c]).abs() <= 1e-12 * scale,
                        "{label} {reduction:?}: gradient"
                    );
                }
            }
        }
    }
}

/// [`FixedRows`] over a borrowed metric.
#[derive(Debug)]
struct Borrowed<'m> {
    inner: &'m dyn Metric,
    rows: SourceRows,
}

impl Metric for Borrowed<'_> {
    fn name(&self) -> &'static str {
        "borrowed"
    }

    fn fingerprint(&self) -> String {
        "test Borrowed<'_>".into()
    }
    fn select_rows(&self, _: usize, _: u64) -> SourceRows {
        self.rows.clone()
    }
    fn pair_mask(&self) -> Option<&limp_losses::LocalMask<'_>> {
        self.inner.pair_mask()
    }
    fn forward<'a>(
        &'a self,
        positions: &'a [[f64; 3]],
        rows: &SourceRows,
    ) -> Result<limp_losses::MetricForward<'a>, limp_losses::LossError> {
        self.inner.forward(positions, rows)
    }
}
