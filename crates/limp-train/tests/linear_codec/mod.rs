//! A second [`ShapeCodec`], to show that the training loop is not tied to the dfdx VAE: a
//! linear codec in plain Rust. The encoder is a fixed random projection `μ = E x` (log σ² = 0,
//! and the code is μ: nothing is sampled); the decoder `x' = b + W z` is trained by gradient
//! descent with its hand-written gradient, `∂L/∂b = Σ_m ḡ_m`, `∂L/∂W = Σ_m ḡ_m z_mᵀ`, where
//! `ḡ_m` is the external loss's gradient at decoding m and `z_m` its code under the plan.

use std::path::Path;

use limp_model::{
    CheckpointError, DecodedShapes, Encoding, ExternalLoss, LatentPlan, Mode, ModelConfig,
    ModelError, ShapeCodec, StepReport, TrainableCodec, TrainingOptions,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// `μ = E x`, `x' = b + W z`; its checkpoint is this struct as JSON (f32 and f64 round-trip
/// exactly through it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearCodec {
    config: ModelConfig,
    /// `L × 3N`, row-major; fixed.
    encoder: Vec<f32>,
    /// `3N × L`, row-major.
    weight: Vec<f32>,
    /// `3N`.
    bias: Vec<f32>,
    learning_rate: f64,
    step: u64,
    mode: Mode,
}

impl LinearCodec {
    fn width(&self) -> (usize, usize) {
        (3 * self.config.num_points, self.config.latent.total())
    }
}

impl ShapeCodec for LinearCodec {
    fn config(&self) -> &ModelConfig {
        &self.config
    }

    fn mode(&self) -> Mode {
        self.mode
    }

    fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }

    fn encode(&mut self, positions: &[[f32; 3]]) -> Result<Encoding, ModelError> {
        let n = self.config.num_points;
        if positions.is_empty() || !positions.len().is_multiple_of(n) {
            return Err(ModelError::WrongLength {
                what: "positions (a whole number of shapes)",
                expected: n,
                found: positions.len(),
            });
        }
        let (width, latent) = self.width();
        let batch = positions.len() / n;
        let flat: Vec<f32> = positions.iter().flatten().copied().collect();
        let mut mean = vec![0.0f32; batch * latent];
        for (x, mu) in flat.chunks(width).zip(mean.chunks_mut(latent)) {
            for (k, mu_k) in mu.iter_mut().enumerate() {
                *mu_k = self.encoder[k * width..(k + 1) * width]
                    .iter()
                    .zip(x)
                    .map(|(e, x)| e * x)
                    .sum();
            }
        }
        Ok(Encoding { mean, log_variance: vec![0.0; batch * latent], batch, latent })
    }

    fn decode(&mut self, codes: &[f32]) -> Result<Vec<[f32; 3]>, ModelError> {
        let (width, latent) = self.width();
        if codes.is_empty() || !codes.len().is_multiple_of(latent) {
            return Err(ModelError::WrongLength {
                what: "codes (a whole number of latent vectors)",
                expected: latent,
                found: codes.len(),
            });
        }
        let mut points = Vec::with_capacity(codes.len() / latent * width);
        for z in codes.chunks(latent) {
            points.extend((0..width).map(|i| {
                let row = &self.weight[i * latent..(i + 1) * latent];
                self.bias[i] + row.iter().zip(z).map(|(w, z)| w * z).sum::<f32>()
            }));
        }
        Ok(points.chunks(3).map(|p| [p[0], p[1], p[2]]).collect())
    }

    fn decode_vjp(
        &mut self,
        codes: &[f32],
        points_bar: &[[f32; 3]],
    ) -> Result<(Vec<[f32; 3]>, Vec<f32>), ModelError> {
        let points = self.decode(codes)?;
        if points_bar.len() != points.len() {
            return Err(ModelError::WrongLength {
                what: "points_bar",
                expected: points.len(),
                found: points_bar.len(),
            });
        }
        let (width, latent) = self.width();
        let bar: Vec<f32> = points_bar.iter().flatten().copied().collect();
        // ∂⟨x̄, b + W z⟩/∂z = Wᵀ x̄, code by code.
        let weight = &self.weight;
        let gradient = bar
            .chunks(width)
            .flat_map(|bar| {
                (0..latent).map(move |k| (0..width).map(|i| weight[i * latent + k] * bar[i]).sum())
            })
            .collect();
        Ok((points, gradient))
    }

    fn step(&self) -> u64 {
        self.step
    }

    fn set_learning_rate(&mut self, learning_rate: f64) {
        self.learning_rate = learning_rate;
    }

    fn train_step(
        &mut self,
        positions: &[[f32; 3]],
        plan: &LatentPlan,
        loss: &mut dyn ExternalLoss,
    ) -> Result<StepReport, ModelError> {
        let (width, latent) = self.width();
        let split = self.config.latent;
        let encoding = self.encode(positions)?;

        // === The plan's codes: per block, a linear combination of the batch's codes (μ).
        let rows = plan.decoded.len();
        let mut codes = vec![0.0f32; rows * latent];
        for (entry, code) in plan.decoded.iter().enumerate() {
            for (terms, block) in [
                (&code.intrinsic, split.intrinsic_range()),
                (&code.extrinsic, split.extrinsic_range()),
            ] {
                for &(item, weight) in terms {
                    if item >= encoding.batch {
                        return Err(ModelError::InvalidPlan {
                            entry,
                            reason: format!("item {item} of a batch of {}", encoding.batch),
                        });
                    }
                    for k in block.clone() {
                        codes[entry * latent + k] += weight * encoding.mean[item * latent + k];
                    }
                }
            }
        }

        // === Decode; the external loss and its gradient at the decodings.
        let decoded: Vec<[f64; 3]> =
            self.decode(&codes)?.iter().map(|p| p.map(f64::from)).collect();
        let shapes = DecodedShapes {
            positions: &decoded,
            num_shapes: rows,
            num_points: self.config.num_points,
        };
        let value = loss.evaluate(&shapes).map_err(ModelError::ExternalLoss)?;
        if value.positions_gradient.len() != decoded.len() {
            return Err(ModelError::WrongLength {
                what: "external loss gradient",
                expected: decoded.len(),
                found: value.positions_gradient.len(),
            });
        }

        // === Gradient descent on the decoder: ∂L/∂b = Σ_m ḡ_m, ∂L/∂W = Σ_m ḡ_m z_mᵀ.
        let rate = self.learning_rate as f32;
        let gradient: Vec<f32> =
            value.positions_gradient.iter().flatten().map(|&g| g as f32).collect();
        for (g, z) in gradient.chunks(width).zip(codes.chunks(latent)) {
            for i in 0..width {
                self.bias[i] -= rate * g[i];
                for k in 0..latent {
                    self.weight[i * latent + k] -= rate * g[i] * z[k];
                }
            }
        }
        self.step += 1;

        // KL of N(μ, 1) against N(0, 1), reported; the fixed encoder does not learn from it.
        let kl = 0.5 * encoding.mean.iter().map(|&m| f64::from(m).powi(2)).sum::<f64>()
            / encoding.mean.len() as f64;
        Ok(StepReport {
            step: self.step,
            external_loss: value.value,
            kl,
            total: value.value + plan.kl_weight * kl,
        })
    }

    fn first_non_finite_weight(&self) -> Option<(String, usize, f32)> {
        [("weight", &self.weight), ("bias", &self.bias)].into_iter().find_map(|(name, values)| {
            let index = values.iter().position(|v| !v.is_finite())?;
            Some((name.to_string(), index, values[index]))
        })
    }

    fn save_checkpoint(&self, path: &Path) -> Result<(), CheckpointError> {
        // Written aside and renamed, so that a checkpoint on disk is always a whole one.
        let bytes = serde_json::to_vec(self).expect("finite numbers serialize");
        let temporary = path.with_extension("partial");
        let io = |source| CheckpointError::Io { path: path.to_path_buf(), source };
        std::fs::write(&temporary, bytes).map_err(io)?;
        std::fs::rename(&temporary, path).map_err(io)
    }
}

impl TrainableCodec for LinearCodec {
    fn build(config: ModelConfig, options: TrainingOptions) -> Result<Self, ModelError> {
        config.validate()?;
        let (width, latent) = (3 * config.num_points, config.latent.total());
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        // A projection that keeps a shape's code of order one; a small decoder weight, so the
        // first decodings are a small cloud about the origin.
        let scale = 1.0 / (width as f32).sqrt();
        let encoder = (0..latent * width).map(|_| scale * rng.gen_range(-1.0f32..1.0)).collect();
        let weight = (0..width * latent).map(|_| 0.01 * rng.gen_range(-1.0f32..1.0)).collect();
        Ok(Self {
            config,
            encoder,
            weight,
            bias: vec![0.0; width],
            learning_rate: options.adam.learning_rate,
            step: 0,
            mode: Mode::Train,
        })
    }

    fn from_checkpoint(path: &Path) -> Result<Self, CheckpointError> {
        let bytes = std::fs::read(path)
            .map_err(|source| CheckpointError::Io { path: path.to_path_buf(), source })?;
        serde_json::from_slice(&bytes).map_err(|e| CheckpointError::Format {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
    }
}
