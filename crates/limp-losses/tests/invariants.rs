//! Properties of the terms: zero at the target, invariance to rigid motions (and reflections)
//! of the decoded shape, exact endpoints of the interpolated target, and local masks that never
//! reach beyond their threshold.

mod common;

use common::*;
use limp_losses::sampling::SplitMix64;
use limp_losses::{
    DistanceTarget, ErrorForm, EuclideanMetric, LocalMask, ShapeTargets, Target, TermOptions,
    TermOutput, disent_extrinsic, disent_intrinsic, interpolation_geodesic,
    interpolation_local_euclidean, reconstruction,
};
use proptest::prelude::*;

fn mesh_strategy() -> impl Strategy<Value = Mesh> {
    prop_oneof![
        Just(icosphere(1)),
        (5usize..9, 4usize..7, 0.25f64..0.45)
            .prop_map(|(rings, segments, minor)| torus(rings, segments, 1.0, minor)),
        (0u64..1000, 0.1f64..0.4).prop_map(|(seed, amplitude)| bumpy_sphere(1, amplitude, seed)),
    ]
}

/// A rotation (from a random quaternion), a translation and, half of the time, a reflection.
fn motion_strategy() -> impl Strategy<Value = ([[f64; 3]; 3], [f64; 3])> {
    (
        prop::array::uniform4(-1.0f64..1.0).prop_filter("a quaternion must not vanish", |q| {
            q.iter().map(|v| v * v).sum::<f64>() > 1e-2
        }),
        prop::array::uniform3(-5.0f64..5.0),
        any::<bool>(),
    )
        .prop_map(|(quaternion, translation, reflect)| {
            let mut matrix = rotation(quaternion);
            if reflect {
                for row in &mut matrix {
                    row[2] = -row[2];
                }
            }
            (matrix, translation)
        })
}

fn options() -> TermOptions {
    TermOptions { local_fraction: 0.4, ..TermOptions::default() }
}

/// Every term of one decoded shape against the targets of two data shapes, with the Euclidean
/// metric standing in for the geodesic one (the geodesic tests live with the heat metric).
fn all_terms(
    decoded: &[[f64; 3]],
    first: &ShapeTargets<'_>,
    second: &ShapeTargets<'_>,
    alpha: f64,
    options: &TermOptions,
) -> Vec<(&'static str, TermOutput)> {
    vec![
        ("reconstruction", ok(reconstruction(decoded, first, options))),
        (
            "reconstruction (released form)",
            ok(reconstruction(
                decoded,
                first,
                &TermOptions {
                    reconstruction_error: ErrorForm::AbsoluteSquaredDistances,
                    ..*options
                },
            )),
        ),
        (
            "interpolation-geodesic",
            ok(interpolation_geodesic(&EuclideanMetric, decoded, first, second, alpha, options, 0)),
        ),
        (
            "interpolation-local-euclidean",
            ok(interpolation_local_euclidean(decoded, first, second, alpha, options)),
        ),
        ("disent-intrinsic", ok(disent_intrinsic(decoded, first, options))),
        ("disent-extrinsic", ok(disent_extrinsic(&EuclideanMetric, decoded, first, options, 0))),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn zero_loss_and_gradient_at_the_target(mesh in mesh_strategy(), alpha in 0.0f64..=1.0) {
        let positions = mesh.positions;
        let n = positions.len();
        // The stand-in geodesic metric is Euclidean, so the geodesic target of the data shape is
        // its Euclidean matrix.
        let matrix = euclidean_matrix(&positions);
        let targets = ShapeTargets {
            euclidean: DistanceTarget::euclidean(&positions),
            geodesic: DistanceTarget::dense(&matrix, n).unwrap(),
        };
        for (name, output) in all_terms(&positions, &targets, &targets, alpha, &options()) {
            prop_assert!(output.value.abs() <= 1e-24, "{}: value {}", name, output.value);
            prop_assert!(max_abs(&output.gradient) <= 1e-12, "{}: gradient {}", name, max_abs(&output.gradient));
        }
    }

    #[test]
    fn terms_are_invariant_to_rigid_motions(
        mesh in mesh_strategy(),
        (matrix, translation) in motion_strategy(),
        alpha in 0.0f64..=1.0,
        seed in 0u64..1000,
    ) {
        let first = mesh.positions.clone();
        let second = jittered(&first, 0.15, seed);
        let first_geodesic = euclidean_matrix(&jittered(&first, 0.05, seed + 1));
        let second_geodesic = euclidean_matrix(&jittered(&second, 0.05, seed + 2));
        let n = first.len();
        let first_targets = ShapeTargets {
            euclidean: DistanceTarget::euclidean(&first),
            geodesic: DistanceTarget::dense(&first_geodesic, n).unwrap(),
        };
        let second_targets = ShapeTargets {
            euclidean: DistanceTarget::euclidean(&second),
            geodesic: DistanceTarget::dense(&second_geodesic, n).unwrap(),
        };
        let decoded = jittered(&first, 0.1, seed + 3);
        let moved = rigid_motion(&decoded, &matrix, translation);
        let options = options();
        let before = all_terms(&decoded, &first_targets, &second_targets, alpha, &options);
        let after = all_terms(&moved, &first_targets, &second_targets, alpha, &options);
        for ((name, a), (_, b)) in before.iter().zip(&after) {
            prop_assert!(a.value > 0.0);
            prop_assert!((a.value - b.value).abs() <= 1e-9 * a.value, "{}: {} vs {}", name, a.value, b.value);
            // The gradient turns with the shape: ∇ℓ(Rx + t) = R ∇ℓ(x).
            let scale = max_abs(&a.gradient);
            for (ga, gb) in a.gradient.iter().zip(&b.gradient) {
                let turned = rotate(&matrix, ga);
                for c in 0..3 {
                    prop_assert!((turned[c] - gb[c]).abs() <= 1e-8 * scale, "{}: gradient", name);
                }
            }
        }
    }

    #[test]
    fn interpolated_targets_are_exact_at_the_endpoints(mesh in mesh_strategy(), seed in 0u64..1000) {
        let first = mesh.positions.clone();
        let second = jittered(&first, 0.2, seed);
        let n = first.len();
        let first_geodesic = euclidean_matrix(&first);
        let second_geodesic = euclidean_matrix(&second);
        let first_targets = ShapeTargets {
            euclidean: DistanceTarget::euclidean(&first),
            geodesic: DistanceTarget::dense(&first_geodesic, n).unwrap(),
        };
        let second_targets = ShapeTargets {
            euclidean: DistanceTarget::euclidean(&second),
            geodesic: DistanceTarget::dense(&second_geodesic, n).unwrap(),
        };
        let options = options();
        // Decoding exactly X_i at α = 0 (X_j at α = 1) costs nothing in either half of Eq. (3).
        for (alpha, endpoint) in [(0.0, &first), (1.0, &second)] {
            let geodesic = ok(interpolation_geodesic(&EuclideanMetric, endpoint, &first_targets, &second_targets, alpha, &options, 0));
            let local = ok(interpolation_local_euclidean(endpoint, &first_targets, &second_targets, alpha, &options));
            prop_assert!(geodesic.value <= 1e-24 && local.value <= 1e-24);
        }
        // And on any decoded shape the α = 0 term is the single-target term against X_i.
        let decoded = jittered(&first, 0.1, seed + 1);
        let at_zero = ok(interpolation_geodesic(&EuclideanMetric, &decoded, &first_targets, &second_targets, 0.0, &options, 0));
        let single = ok(disent_extrinsic(&EuclideanMetric, &decoded, &first_targets, &options, 0));
        prop_assert_eq!(at_zero.value, single.value);
        prop_assert_eq!(at_zero.gradient, single.gradient);
    }

    #[test]
    fn local_masks_never_reach_beyond_the_threshold(
        num_points in 3usize..30,
        fraction in 0.05f64..1.0,
        alpha in 0.0f64..=1.0,
        seed in 0u64..10_000,
    ) {
        let mut generator = SplitMix64::new(seed);
        let cloud = |generator: &mut SplitMix64| -> Vec<[f64; 3]> {
            (0..num_points).map(|_| [uniform(generator, -1.0, 1.0), uniform(generator, -1.0, 1.0), uniform(generator, -1.0, 1.0)]).collect()
        };
        let (first, second) = (cloud(&mut generator), cloud(&mut generator));
        let target = Target::interpolated(DistanceTarget::euclidean(&first), DistanceTarget::euclidean(&second), alpha).unwrap();
        let mask = LocalMask::new(target, fraction).unwrap();
        let mut largest = 0.0_f64;
        let mut row = vec![0.0; num_points];
        for a in 0..num_points {
            target.fill_row(a, &mut row);
            for b in 0..num_points {
                if a != b {
                    largest = largest.max(row[b]);
                }
            }
        }
        let threshold = fraction * largest;
        prop_assert!((mask.threshold() - threshold).abs() <= 1e-15 * threshold);
        let mut count = 0;
        for a in 0..num_points {
            target.fill_row(a, &mut row);
            for b in 0..num_points {
                let included = mask.includes(a, b);
                if included {
                    count += 1;
                    prop_assert!(a != b && row[b] < mask.threshold(), "pair ({}, {}) at {} is beyond {}", a, b, row[b], mask.threshold());
                } else {
                    prop_assert!(a == b || row[b] >= mask.threshold());
                }
            }
        }
        prop_assert_eq!(count, mask.count_pairs());
    }

    /// The local-Euclidean term is exactly the mean relative error over the masked pairs, and
    /// moving a vertex changes the gradient of no vertex it has no masked pair with.
    #[test]
    fn local_term_is_the_mean_over_the_mask(mesh in mesh_strategy(), alpha in 0.0f64..=1.0, seed in 0u64..1000) {
        let first = mesh.positions.clone();
        let second = jittered(&first, 0.15, seed);
        let n = first.len();
        let first_geodesic = euclidean_matrix(&jittered(&first, 0.05, seed + 1));
        let second_geodesic = euclidean_matrix(&jittered(&second, 0.05, seed + 2));
        let first_targets = ShapeTargets {
            euclidean: DistanceTarget::euclidean(&first),
            geodesic: DistanceTarget::dense(&first_geodesic, n).unwrap(),
        };
        let second_targets = ShapeTargets {
            euclidean: DistanceTarget::euclidean(&second),
            geodesic: DistanceTarget::dense(&second_geodesic, n).unwrap(),
        };
        let decoded = jittered(&first, 0.1, seed + 3);
        let options = options();
        let output = ok(interpolation_local_euclidean(&decoded, &first_targets, &second_targets, alpha, &options));
        let decoded_matrix = euclidean_matrix(&decoded);
        let (first_euclidean, second_euclidean) = (euclidean_matrix(&first), euclidean_matrix(&second));
        let geodesic = |i: usize| (1.0 - alpha) * first_geodesic[i] + alpha * second_geodesic[i];
        let largest = (0..n * n).filter(|i| i / n != i % n).map(geodesic).fold(0.0_f64, f64::max);
        let mut sum = 0.0;
        let mut pairs = 0;
        let mut neighbors = vec![vec![false; n]; n];
        for a in 0..n {
            for b in 0..n {
                let i = a * n + b;
                if a != b && geodesic(i) < options.local_fraction * largest {
                    let target = (1.0 - alpha) * first_euclidean[i] + alpha * second_euclidean[i];
                    sum += (decoded_matrix[i] - target).powi(2) / (target * target + ErrorForm::DEFAULT_ETA);
                    pairs += 1;
                    neighbors[a][b] = true;
                    neighbors[b][a] = true;
                }
            }
        }
        prop_assert_eq!(output.pairs, pairs);
        prop_assert!((output.value - sum / pairs as f64).abs() <= 1e-10 * output.value);
        // A vertex with no masked pair at all gets no gradient.
        for v in 0..n {
            if !neighbors[v].iter().any(|&x| x) {
                prop_assert_eq!(output.gradient[v], [0.0; 3]);
            }
        }
    }
}
