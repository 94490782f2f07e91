//! `DfdxVae`: the LIMP VAE on dfdx, implementing [`ShapeCodec`] (and, on the CPU,
//! [`TrainableCodec`]).
//!
//! This is based on: Kingma & Welling, "Auto-Encoding Variational Bayes" (ICLR 2014) for the
//! reparameterization and the KL term, and Cosmo et al., "LIMP" (ECCV 2020) for the network.
//!
//! Every random draw (initial weights, reparameterization noise) comes from one ChaCha8 RNG that
//! is part of the checkpoint: dfdx's device RNG is not serializable, so the noise is drawn on the
//! host and passed in. With deterministic kernels (see `ops::fused`) a resumed run reproduces an
//! uninterrupted one bit for bit (same build and rayon thread count: gemm's blocking, and so its
//! rounding, may depend on the thread count).

use std::path::Path;

use dfdx::nn::ZeroGrads;
use dfdx::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::adam::Adam;
use crate::checkpoint::{self, CheckpointContents};
use crate::codec::{
    DecodedShapes, Encoding, ExternalLoss, LatentPlan, ShapeCodec, StepReport, TrainableCodec,
    TrainingOptions,
};
use crate::config::ModelConfig;
use crate::error::{CheckpointError, ModelError};
use crate::layers::{Mode, RunOptions};
use crate::memory::tensor_from_host;
use crate::network::{NetworkSpecs, VaeNetwork};
use crate::ops::{BridgeMethod, ExternalValue, Kernels, Matrix, ModelDevice};

/// The LIMP VAE on a dfdx device (the CPU by default).
#[derive(Debug)]
pub struct DfdxVae<D: ModelDevice = Cpu> {
    device: D,
    config: ModelConfig,
    specs: NetworkSpecs,
    network: VaeNetwork<D>,
    adam: Adam,
    rng: ChaCha8Rng,
    step: u64,
    mode: Mode,
    kernels: Kernels,
    bridge: BridgeMethod,
    gradients: Option<Gradients<f32, D>>,
}

impl DfdxVae<Cpu> {
    /// A new model on the CPU, with dfdx's allocation cache on (see [`crate::memory`]: every
    /// host-built tensor of this crate is allocated by dfdx, so the cache stays bounded).
    pub fn new(config: ModelConfig, options: TrainingOptions) -> Result<Self, ModelError> {
        let device = Cpu::default();
        device.enable_cache();
        Self::with_device(device, config, options)
    }

    /// Restores a model from a checkpoint on the CPU (its config comes from the file).
    pub fn from_checkpoint(path: &Path) -> Result<Self, CheckpointError> {
        let device = Cpu::default();
        device.enable_cache();
        Self::from_checkpoint_on(device, path)
    }
}

/// The number of latent vectors in `codes` (`M × latent`, row-major), checked: a whole, nonzero
/// number of them, every entry finite.
fn code_rows(codes: &[f32], latent: usize) -> Result<usize, ModelError> {
    if codes.is_empty() || !codes.len().is_multiple_of(latent) {
        return Err(ModelError::WrongLength {
            what: "codes (a whole number of latent vectors)",
            expected: latent * (codes.len() / latent).max(1),
            found: codes.len(),
        });
    }
    check_finite("codes", codes.iter().map(|&value| f64::from(value)))?;
    Ok(codes.len() / latent)
}

fn check_finite(what: &'static str, values: impl Iterator<Item = f64>) -> Result<(), ModelError> {
    for (index, value) in values.enumerate() {
        if !value.is_finite() {
            return Err(ModelError::NonFinite { what, index, value });
        }
    }
    Ok(())
}

impl<D: ModelDevice> DfdxVae<D> {
    /// A new model on `device`.
    pub fn with_device(
        device: D,
        config: ModelConfig,
        options: TrainingOptions,
    ) -> Result<Self, ModelError> {
        config.validate()?;
        let specs = NetworkSpecs::new(&config);
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        let network = VaeNetwork::new(&device, &specs, &mut rng);
        Ok(Self {
            device,
            config,
            specs,
            network,
            adam: Adam::new(options.adam),
            rng,
            step: 0,
            mode: Mode::Train,
            kernels: Kernels::Fused,
            bridge: BridgeMethod::CustomOp,
            gradients: None,
        })
    }

    /// Restores a model from a checkpoint on `device`.
    pub fn from_checkpoint_on(device: D, path: &Path) -> Result<Self, CheckpointError> {
        let config = checkpoint::read_checkpoint_config(path)?;
        let mut model =
            Self::with_device(device, config, TrainingOptions::default()).map_err(|error| {
                CheckpointError::Format { path: path.to_path_buf(), reason: error.to_string() }
            })?;
        model.load_checkpoint(path)?;
        Ok(model)
    }

    /// The network's tensors.
    pub fn network(&self) -> &VaeNetwork<D> {
        &self.network
    }

    /// The network's tensors, mutably (e.g. for gradient checks).
    pub fn network_mut(&mut self) -> &mut VaeNetwork<D> {
        &mut self.network
    }

    /// The per-stack layer specs.
    pub fn specs(&self) -> &NetworkSpecs {
        &self.specs
    }

    /// The dfdx device.
    pub fn device(&self) -> &D {
        &self.device
    }

    /// Optimizer state.
    pub fn adam(&self) -> &Adam {
        &self.adam
    }

    /// Fused (default) or reference kernels.
    pub fn set_kernels(&mut self, kernels: Kernels) {
        self.kernels = kernels;
    }

    /// Custom op (default) or surrogate for the external gradient.
    pub fn set_bridge(&mut self, bridge: BridgeMethod) {
        self.bridge = bridge;
    }

    /// Number of trainable scalars (batch-norm running statistics excluded).
    pub fn num_trainable_parameters(&self) -> usize {
        use dfdx::nn::NumParams;
        self.network.num_trainable_params()
    }

    /// The run options of the current mode.
    pub fn run_options(&self) -> RunOptions {
        RunOptions { mode: self.mode, kernels: self.kernels, batch_norm: self.config.batch_norm }
    }

    fn batch_of(&self, positions: &[[f32; 3]]) -> Result<usize, ModelError> {
        let n = self.config.num_points;
        if positions.is_empty() || !positions.len().is_multiple_of(n) {
            return Err(ModelError::WrongLength {
                what: "positions (a whole number of shapes)",
                expected: n * (positions.len() / n).max(1),
                found: positions.len(),
            });
        }
        check_finite("positions", positions.iter().flatten().map(|&value| f64::from(value)))?;
        let batch = positions.len() / n;
        if self.mode == Mode::Train && self.config.encoder.batch_norm && batch < 2 {
            return Err(ModelError::BatchTooSmall { batch });
        }
        Ok(batch)
    }

    fn input_tensor(&self, positions: &[[f32; 3]]) -> Matrix<D> {
        let flat: Vec<f32> = positions.iter().flatten().copied().collect();
        tensor_from_host(&self.device, &flat, (positions.len(), 3))
    }

    /// The plan's mixing matrices `(M, B)` for each block and the block masks `(M, L)`.
    fn plan_matrices(&self, plan: &LatentPlan, batch: usize) -> Result<[Vec<f32>; 4], ModelError> {
        let rows = plan.decoded.len();
        if rows == 0 {
            return Err(ModelError::InvalidPlan {
                entry: 0,
                reason: "the plan decodes nothing".into(),
            });
        }
        if !plan.kl_weight.is_finite() {
            return Err(ModelError::InvalidPlan {
                entry: 0,
                reason: format!("KL weight {}", plan.kl_weight),
            });
        }
        if self.mode == Mode::Train && self.config.decoder.batch_norm && rows < 2 {
            return Err(ModelError::BatchTooSmall { batch: rows });
        }
        let split = self.config.latent;
        let latent = split.total();
        let mut intrinsic = vec![0.0f32; rows * batch];
        let mut extrinsic = vec![0.0f32; rows * batch];
        for (entry, code) in plan.decoded.iter().enumerate() {
            for (terms, matrix, block) in [
                (&code.intrinsic, &mut intrinsic, "intrinsic"),
                (&code.extrinsic, &mut extrinsic, "extrinsic"),
            ] {
                if terms.is_empty() {
                    return Err(ModelError::InvalidPlan {
                        entry,
                        reason: format!("no {block} terms"),
                    });
                }
                for &(item, weight) in terms {
                    if item >= batch || !weight.is_finite() {
                        return Err(ModelError::InvalidPlan {
                            entry,
                            reason: format!(
                                "{block} term ({item}, {weight}) for a batch of {batch}"
                            ),
                        });
                    }
                    matrix[entry * batch + item] += weight;
                }
            }
        }
        let mut intrinsic_mask = vec![0.0f32; rows * latent];
        let mut extrinsic_mask = vec![0.0f32; rows * latent];
        for row in 0..rows {
            intrinsic_mask[row * latent..][split.intrinsic_range()].fill(1.0);
            extrinsic_mask[row * latent..][split.extrinsic_range()].fill(1.0);
        }
        Ok([intrinsic, extrinsic, intrinsic_mask, extrinsic_mask])
    }

    /// Restores a checkpoint written for the same config into this model (anything else is an
    /// error and leaves the model unchanged).
    pub fn load_checkpoint(&mut self, path: &Path) -> Result<(), CheckpointError> {
        let contents = checkpoint::read_checkpoint(path)?;
        let differences = contents.config.differences(&self.config);
        if !differences.is_empty() {
            return Err(CheckpointError::ConfigMismatch { path: path.to_path_buf(), differences });
        }
        // Restore into a copy so that a bad file leaves the model unchanged.
        let mut network = self.network.clone();
        checkpoint::restore_tensors(&mut network, &contents.tensors).map_err(
            |(name, reason)| CheckpointError::Tensor { path: path.to_path_buf(), name, reason },
        )?;
        let trainable: std::collections::HashMap<String, usize> =
            checkpoint::collect_tensors(&network)
                .into_iter()
                .map(|tensor| (tensor.name, tensor.values.len()))
                .collect();
        for (name, moments) in &contents.adam.moments {
            if trainable.get(name) != Some(&moments.first.len()) {
                return Err(CheckpointError::Tensor {
                    path: path.to_path_buf(),
                    name: format!("adam_first.{name}"),
                    reason: "does not match a model tensor".into(),
                });
            }
        }
        self.network = network;
        self.adam = contents.adam;
        self.step = contents.step;
        self.mode = contents.mode;
        self.rng = contents.rng;
        self.gradients = None;
        Ok(())
    }
}

impl<D: ModelDevice> ShapeCodec for DfdxVae<D> {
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
        let batch = self.batch_of(positions)?;
        let input = self.input_tensor(positions);
        let run = self.run_options();
        let (mean, log_variance) = self.network.encode(input, batch, &self.specs, &run);
        Ok(Encoding {
            mean: mean.as_vec(),
            log_variance: log_variance.as_vec(),
            batch,
            latent: self.specs.latent,
        })
    }

    fn decode(&mut self, codes: &[f32]) -> Result<Vec<[f32; 3]>, ModelError> {
        let latent = self.specs.latent;
        let rows = code_rows(codes, latent)?;
        if self.mode == Mode::Train && self.config.decoder.batch_norm && rows < 2 {
            return Err(ModelError::BatchTooSmall { batch: rows });
        }
        let run = self.run_options();
        let codes = tensor_from_host(&self.device, codes, (rows, latent));
        let decoded = self.network.decode(codes, &self.specs, &run).as_vec();
        Ok(decoded.chunks_exact(3).map(|point| [point[0], point[1], point[2]]).collect())
    }

    fn decode_vjp(
        &mut self,
        codes: &[f32],
        points_bar: &[[f32; 3]],
    ) -> Result<(Vec<[f32; 3]>, Vec<f32>), ModelError> {
        let latent = self.specs.latent;
        let rows = code_rows(codes, latent)?;
        let n = self.config.num_points;
        if points_bar.len() != rows * n {
            return Err(ModelError::WrongLength {
                what: "points_bar (one cotangent per decoded point)",
                expected: rows * n,
                found: points_bar.len(),
            });
        }
        check_finite("points_bar", points_bar.iter().flatten().map(|&value| f64::from(value)))?;
        if self.mode == Mode::Train && self.config.decoder.batch_norm && rows < 2 {
            return Err(ModelError::BatchTooSmall { batch: rows });
        }
        let run = self.run_options();

        // === Decode with the codes on a tape (a leaky gradient set keeps the codes' gradient).
        let codes = tensor_from_host(&self.device, codes, (rows, latent));
        let decoded =
            self.network.decode(codes.clone().traced(Gradients::leaky()), &self.specs, &run);

        // === ⟨points_bar, decoded⟩ enters the tape with gradient points_bar; backward.
        let cotangent: Vec<f64> =
            points_bar.iter().flatten().map(|&value| f64::from(value)).collect();
        let mut points = Vec::new();
        let (inner, _) = D::external_loss(
            decoded,
            |flat: &[f64]| -> Result<ExternalValue, ModelError> {
                points =
                    flat.chunks_exact(3).map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]).collect();
                let value = flat.iter().zip(&cotangent).map(|(x, g)| x * g).sum();
                Ok((value, cotangent.clone()))
            },
            self.bridge,
        )?;
        let gradients = inner.backward();
        Ok((points, gradients.get(&codes).as_vec()))
    }

    fn step(&self) -> u64 {
        self.step
    }

    fn set_learning_rate(&mut self, learning_rate: f64) {
        self.adam.config.learning_rate = learning_rate;
    }

    fn train_step(
        &mut self,
        positions: &[[f32; 3]],
        plan: &LatentPlan,
        loss: &mut dyn ExternalLoss,
    ) -> Result<StepReport, ModelError> {
        type Owned<D> = OwnedTape<f32, D>;
        let batch = self.batch_of(positions)?;
        let [intrinsic, extrinsic, intrinsic_mask, extrinsic_mask] =
            self.plan_matrices(plan, batch)?;
        let (latent, n, rows) = (self.specs.latent, self.config.num_points, plan.decoded.len());
        let run = self.run_options();

        // === Encode.
        let mut gradients = self.gradients.take().unwrap_or_else(|| self.network.alloc_grads());
        self.network.zero_grads(&mut gradients);
        let input = self.input_tensor(positions).traced(gradients);
        let (mean, log_variance) = self.network.encode(input, batch, &self.specs, &run);

        // === Sample: z = μ + exp(½ logvar) ε in train mode (ε from the checkpointed RNG), μ in eval.
        let codes = match self.mode {
            Mode::Train => {
                let noise: Vec<f32> =
                    (0..batch * latent).map(|_| self.rng.sample(StandardNormal)).collect();
                let noise = tensor_from_host(&self.device, &noise, (batch, latent));
                mean.retaped::<Owned<D>>()
                    + (log_variance.retaped::<Owned<D>>() * 0.5).exp() * noise
            }
            Mode::Eval => mean.retaped::<Owned<D>>(),
        };

        // === KL = ½ mean(exp(logvar) + μ² − 1 − logvar).
        let kl = ((log_variance.retaped::<Owned<D>>().exp() + mean.square() - log_variance) - 1.0)
            .mean::<(), Axes2<0, 1>>()
            * 0.5;
        let kl_value = f64::from(kl.as_vec()[0]);

        // === Form the plan's codes: per block, a linear combination of the sampled codes.
        let mix = |values: Vec<f32>| {
            tensor_from_host(&self.device, &values, (rows, batch)).retaped::<Owned<D>>()
        };
        let mask = |values: Vec<f32>| tensor_from_host(&self.device, &values, (rows, latent));
        let mixed = mix(intrinsic).matmul(codes.retaped::<Owned<D>>()) * mask(intrinsic_mask)
            + mix(extrinsic).matmul(codes) * mask(extrinsic_mask);

        // === Decode all codes in one call; external loss on the decoded positions.
        let decoded = self.network.decode(mixed, &self.specs, &run);
        let external = D::external_loss(
            decoded,
            |flat: &[f64]| -> Result<ExternalValue, ModelError> {
                let points: Vec<[f64; 3]> =
                    flat.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
                let shapes = DecodedShapes { positions: &points, num_shapes: rows, num_points: n };
                let value = loss.evaluate(&shapes).map_err(ModelError::ExternalLoss)?;
                if value.positions_gradient.len() != points.len() {
                    return Err(ModelError::WrongLength {
                        what: "external loss gradient",
                        expected: points.len(),
                        found: value.positions_gradient.len(),
                    });
                }
                check_finite("external loss value", std::iter::once(value.value))?;
                check_finite(
                    "external loss gradient",
                    value.positions_gradient.iter().flatten().copied(),
                )?;
                Ok((value.value, value.positions_gradient.into_iter().flatten().collect()))
            },
            self.bridge,
        );
        let (external, external_value) = external?;
        if !kl_value.is_finite() {
            return Err(ModelError::Diverged {
                step: self.step,
                what: format!("KL term ({kl_value})"),
            });
        }

        // === Backward and Adam.
        let total = external + kl * (plan.kl_weight as f32);
        let gradients = total.backward();
        self.adam.update(&mut self.network, &gradients);
        self.gradients = Some(gradients);
        self.step += 1;
        Ok(StepReport {
            step: self.step,
            external_loss: external_value,
            kl: kl_value,
            total: external_value + plan.kl_weight * kl_value,
        })
    }

    fn first_non_finite_weight(&self) -> Option<(String, usize, f32)> {
        checkpoint::collect_tensors(&self.network).into_iter().find_map(|tensor| {
            let index = tensor.values.iter().position(|v| !v.is_finite())?;
            Some((tensor.name, index, tensor.values[index]))
        })
    }

    fn save_checkpoint(&self, path: &Path) -> Result<(), CheckpointError> {
        let contents = CheckpointContents {
            config: self.config.clone(),
            adam: self.adam.clone(),
            step: self.step,
            mode: self.mode,
            rng: self.rng.clone(),
            tensors: checkpoint::collect_tensors(&self.network),
        };
        checkpoint::write_checkpoint(path, &contents)
    }
}

impl TrainableCodec for DfdxVae<Cpu> {
    fn build(config: ModelConfig, options: TrainingOptions) -> Result<Self, ModelError> {
        Self::new(config, options)
    }

    fn from_checkpoint(path: &Path) -> Result<Self, CheckpointError> {
        Self::from_checkpoint(path)
    }
}
