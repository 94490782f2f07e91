//! Shared helpers of the integration tests: tiny configs and seeded inputs.
#![allow(dead_code)]

use limp_model::config::{DecoderConfig, EncoderConfig, SpatialTransformConfig};
use limp_model::{LatentSplit, ModelConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A config small enough for finite differences, with every kind of layer.
pub fn tiny_config(num_points: usize, transform: bool, decoder_batch_norm: bool) -> ModelConfig {
    ModelConfig {
        num_points,
        latent: LatentSplit { intrinsic: 3, extrinsic: 2 },
        encoder: EncoderConfig {
            spatial_transform: transform
                .then(|| SpatialTransformConfig { point_widths: vec![4, 6], fc_widths: vec![5] }),
            point_widths: vec![5, 7],
            fc_widths: vec![6],
            batch_norm: true,
        },
        decoder: DecoderConfig {
            hidden_widths: vec![8, 9],
            leaky_relu_slope: 0.1,
            batch_norm: decoder_batch_norm,
        },
        batch_norm: Default::default(),
    }
}

/// Seeded points uniform in the unit cube, centred.
pub fn random_points(seed: u64, count: usize) -> Vec<[f32; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)])
        .collect()
}

/// Seeded values uniform in `[-1, 1)`.
pub fn random_values(seed: u64, count: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count).map(|_| rng.gen_range(-1.0..1.0)).collect()
}

/// Largest relative difference `|a − b| / max(|a|, |b|, floor)`.
pub fn max_relative_difference(a: &[f32], b: &[f32], floor: f32) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / x.abs().max(y.abs()).max(floor))
        .fold(0.0, f32::max)
}
