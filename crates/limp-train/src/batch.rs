//! A training step's randomness and its batch: the seed of each stream of a step
//! ([`step_seed`]), the shapes encoded and the codes decoded with what each is for (the
//! reconstructions, the interpolations and the partial interpolations of the disentanglement
//! terms: [`draw_batch`]), and the encoder input's augmentation (rotation about the up axis and
//! per-vertex jitter: [`encoder_input`]). Everything is drawn from `(seed, step)` alone, so that
//! a resumed run repeats an uninterrupted one bit for bit.

use crate::config::TrainConfig;
use crate::schedule::PhaseWeights;
use crate::training_set::TrainingSet;
use limp_data::{PairKind, PairSampler};
use limp_model::{DecodedCode, LatentPlan};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Mixes a step number into the run seed (SplitMix64 finalizer): independent streams per step.
pub fn step_seed(seed: u64, step: u64, stream: u64) -> u64 {
    let mut z = seed
        ^ step.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// What one decoded shape of a step is for.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Request {
    Reconstruction { shape: usize },
    Interpolation { first: usize, second: usize, alpha: f64 },
    DisentIntrinsic { shape: usize },
    DisentExtrinsic { shape: usize },
}

/// A step's batch: the shapes encoded, the codes decoded, and what each decoding is for.
#[derive(Debug)]
pub(crate) struct StepBatch {
    pub(crate) shapes: Vec<usize>,
    pub(crate) plan: LatentPlan,
    pub(crate) requests: Vec<Request>,
}

/// One draw of the encoder-input augmentation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Augment {
    /// The axis rotated about: 0, 1 or 2.
    pub(crate) up_axis: usize,
    /// Angles are uniform in ±this (radians); 0 = no rotation.
    pub(crate) max_angle: f64,
    /// Per-vertex offsets are uniform in ±this per coordinate (data units); 0 = none.
    pub(crate) jitter: f64,
}

/// Appends `positions` rotated about the up axis by an angle uniform in ±`max_angle`, then
/// each vertex moved by an offset uniform in ±`jitter` per coordinate (torch_geometric's
/// `RandomRotate` and `RandomTranslate`, as the authors augment FAUST).
pub(crate) fn augment_shape(
    positions: &[[f64; 3]],
    augment: &Augment,
    rng: &mut impl Rng,
    out: &mut Vec<[f32; 3]>,
) {
    let (a, b) = ((augment.up_axis + 1) % 3, (augment.up_axis + 2) % 3);
    let angle = if augment.max_angle > 0.0 {
        rng.gen_range(-augment.max_angle..=augment.max_angle)
    } else {
        0.0
    };
    let (s, c) = angle.sin_cos();
    let jitter = augment.jitter;
    for p in positions {
        let mut q = *p;
        q[a] = c * p[a] - s * p[b];
        q[b] = s * p[a] + c * p[b];
        if jitter > 0.0 {
            for coordinate in &mut q {
                *coordinate += rng.gen_range(-jitter..=jitter);
            }
        }
        out.push([q[0] as f32, q[1] as f32, q[2] as f32]);
    }
}

/// The length of the diagonal of the axis-aligned box around `points`.
pub(crate) fn bounding_box_diagonal(points: &[[f64; 3]]) -> f64 {
    let mut low = [f64::INFINITY; 3];
    let mut high = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            low[k] = low[k].min(p[k]);
            high[k] = high[k].max(p[k]);
        }
    }
    (0..3).map(|k| (high[k] - low[k]).powi(2)).sum::<f64>().sqrt()
}

pub(crate) fn pair_sampler(data: &TrainingSet, seed: u64) -> PairSampler {
    PairSampler::new(
        data.shapes.iter().enumerate().map(|(i, s)| (i, s.style.clone(), s.pose.clone())),
        seed,
    )
}

/// Draws the batch of step `step` from `(seed, step, attempt)` alone.
pub(crate) fn draw_batch(
    data: &TrainingSet,
    config: &TrainConfig,
    step: u64,
    attempt: u64,
    weights: &PhaseWeights,
) -> StepBatch {
    let mut rng = ChaCha8Rng::seed_from_u64(step_seed(config.seed, step, attempt));
    let count = data.shapes.len();
    let base = config.batch.shapes.min(count);
    // Partial Fisher–Yates: `base` distinct shapes.
    let mut order: Vec<usize> = (0..count).collect();
    for k in 0..base {
        let pick = rng.gen_range(k..count);
        order.swap(k, pick);
    }
    let mut shapes: Vec<usize> = order[..base].to_vec();
    let mut pair_codes: Vec<(DecodedCode, Request)> = Vec::new();

    if weights.terms.interpolation_geodesic > 0.0
        || weights.terms.interpolation_local_euclidean > 0.0
    {
        for _ in 0..config.batch.interpolation_pairs {
            let a = rng.gen_range(0..base);
            let b = (a + rng.gen_range(1..base)) % base;
            let alpha: f64 = rng.r#gen();
            pair_codes.push((
                DecodedCode::interpolation(a, b, alpha as f32),
                Request::Interpolation {
                    first: shapes[a],
                    second: shapes[b],
                    alpha: f64::from(alpha as f32),
                },
            ));
        }
    }
    let mut sampler = pair_sampler(data, rng.r#gen());
    let mut partial =
        |kind: PairKind, count: usize, shapes: &mut Vec<usize>, rng: &mut ChaCha8Rng| {
            for _ in 0..count {
                let Ok((i, j)) = sampler.sample(kind) else { break };
                let (a, b) = (shapes.len(), shapes.len() + 1);
                shapes.extend([i, j]);
                let alpha = f64::from(rng.r#gen::<f64>() as f32);
                pair_codes.push(match kind {
                    PairKind::Isometric => (
                        DecodedCode::intrinsic_interpolation(a, b, alpha as f32),
                        Request::DisentIntrinsic { shape: i },
                    ),
                    _ => (
                        DecodedCode::extrinsic_interpolation(a, b, alpha as f32),
                        Request::DisentExtrinsic { shape: i },
                    ),
                });
            }
        };
    if weights.terms.disent_intrinsic > 0.0 {
        partial(PairKind::Isometric, config.batch.isometric_pairs, &mut shapes, &mut rng);
    }
    if weights.terms.disent_extrinsic > 0.0 {
        partial(PairKind::NonIsometric, config.batch.non_isometric_pairs, &mut shapes, &mut rng);
    }

    let mut decoded: Vec<DecodedCode> = Vec::new();
    let mut requests = Vec::new();
    for (item, &shape) in shapes.iter().enumerate() {
        decoded.push(DecodedCode::reconstruction(item));
        requests.push(Request::Reconstruction { shape });
    }
    for (code, request) in pair_codes {
        decoded.push(code);
        requests.push(request);
    }
    StepBatch { shapes, plan: LatentPlan { decoded, kl_weight: weights.kl }, requests }
}

/// The encoder input of a batch, each shape augmented by [`augment_shape`].
pub(crate) fn encoder_input(
    data: &TrainingSet,
    augment: &Augment,
    batch: &StepBatch,
    seed: u64,
) -> Vec<[f32; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(batch.shapes.len() * data.num_vertices());
    for &shape in &batch.shapes {
        augment_shape(&data.shapes[shape].positions, augment, &mut rng, &mut out);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points() -> Vec<[f64; 3]> {
        (0..40)
            .map(|k| {
                let t = k as f64 * 0.37;
                [t.cos() * (1.0 + 0.1 * k as f64), 0.05 * k as f64 - 1.0, t.sin() * 0.7]
            })
            .collect()
    }

    #[test]
    fn augmentation_rotates_about_the_up_axis_within_its_range() {
        let points = points();
        let max_angle = 36f64.to_radians();
        for up_axis in 0..3 {
            let (a, b) = ((up_axis + 1) % 3, (up_axis + 2) % 3);
            let augment = Augment { up_axis, max_angle, jitter: 0.0 };
            let mut rng = ChaCha8Rng::seed_from_u64(up_axis as u64);
            let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
            for _ in 0..200 {
                let mut out = Vec::new();
                augment_shape(&points, &augment, &mut rng, &mut out);
                // The angle of point 5 about the up axis before and after.
                let (p, q) = (points[5], out[5]);
                let angle = (q[b] as f64).atan2(q[a] as f64) - p[b].atan2(p[a]);
                let angle = (angle + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                lowest = lowest.min(angle);
                highest = highest.max(angle);
                for (p, q) in points.iter().zip(&out) {
                    // Heights and distances to the axis are kept: a rotation about it.
                    assert!((q[up_axis] as f64 - p[up_axis]).abs() < 1e-6);
                    let r = (p[a] * p[a] + p[b] * p[b]).sqrt();
                    let s = ((q[a] * q[a] + q[b] * q[b]) as f64).sqrt();
                    assert!((r - s).abs() < 1e-5, "{r} vs {s}");
                    // The same angle for every point.
                    let angle_k = (q[b] as f64).atan2(q[a] as f64) - p[b].atan2(p[a]);
                    let diff = (angle_k - angle).rem_euclid(std::f64::consts::TAU);
                    assert!(!(1e-4..=std::f64::consts::TAU - 1e-4).contains(&diff));
                }
            }
            assert!(lowest >= -max_angle - 1e-5 && highest <= max_angle + 1e-5);
            assert!(lowest < -0.8 * max_angle && highest > 0.8 * max_angle, "{lowest} {highest}");
        }
        // No range, no jitter: the data itself.
        let mut out = Vec::new();
        let none = Augment { up_axis: 1, max_angle: 0.0, jitter: 0.0 };
        augment_shape(&points, &none, &mut ChaCha8Rng::seed_from_u64(0), &mut out);
        for (p, q) in points.iter().zip(&out) {
            assert_eq!(*q, [p[0] as f32, p[1] as f32, p[2] as f32]);
        }
    }

    #[test]
    fn jitter_moves_each_vertex_within_its_bound() {
        let points = points();
        let augment = Augment { up_axis: 1, max_angle: 0.0, jitter: 0.01 };
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let (mut largest, mut sum, mut count) = (0.0f64, 0.0, 0);
        for _ in 0..50 {
            let mut out = Vec::new();
            augment_shape(&points, &augment, &mut rng, &mut out);
            for (p, q) in points.iter().zip(&out) {
                for c in 0..3 {
                    let d = q[c] as f64 - p[c];
                    largest = largest.max(d.abs());
                    sum += d;
                    count += 1;
                }
            }
        }
        assert!(largest <= 0.01 + 1e-6 && largest > 0.009, "{largest}");
        assert!((sum / count as f64).abs() < 1e-3, "offsets are centred");
    }

    #[test]
    fn step_seeds_are_distinct_per_step_and_stream() {
        let seeds: std::collections::BTreeSet<u64> = (0..100)
            .flat_map(|step| (0..3).map(move |stream| step_seed(5, step, stream)))
            .collect();
        assert_eq!(seeds.len(), 300);
        assert_eq!(step_seed(5, 7, 1), step_seed(5, 7, 1));
        assert_ne!(step_seed(5, 7, 1), step_seed(6, 7, 1));
    }
}
