//! The backend-neutral model interface that the trainer, the applications and the evaluation
//! program against.
//!
//! # Design: one training step as a latent plan
//!
//! A LIMP step encodes a batch, samples codes, decodes *derived* codes (reconstructions,
//! interpolations `z_α = (1−α) z_i + α z_j`, and partial interpolations of only `z_int` or only
//! `z_ext`), hands every decoded shape to losses that live outside the network (geodesic
//! distances, distance-matrix errors), and back-propagates their gradient. The trainer expresses
//! this without any dfdx type:
//!
//! - a [`LatentPlan`] lists the codes to decode; each [`DecodedCode`] is, per latent block, a
//!   linear combination of the batch's sampled codes (so interpolation, partial interpolation
//!   and swaps are all one shape of data);
//! - an [`ExternalLoss`] callback receives all decoded shapes at once as f64 positions and
//!   returns the loss and ∂loss/∂positions;
//! - [`ShapeCodec::train_step`] does encode → sample (`z = μ + σ ε` in train mode, `μ` in eval
//!   mode) → form the plan's codes → decode them all in one decoder call → callback →
//!   backward (external gradient + `kl_weight · KL`) → optimizer step, and returns the loss
//!   terms.
//!
//! # Design: one trait for every user
//!
//! [`ShapeCodec`] is the only model interface: the trainer, the applications (encode, decode,
//! the decoder's VJP for shape completion) and the evaluation all program against it. Its
//! required methods are the f32 network's; its provided methods take and return shapes as f64
//! positions, the one conversion between the two. [`TrainableCodec`] adds the constructors a
//! trainer needs. The dfdx VAE ([`DfdxVae`](crate::DfdxVae)) is one implementation; another
//! backend only has to implement these two traits (the tests of `limp-train` train a linear
//! codec without dfdx through the same loop).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::adam::AdamConfig;
use crate::config::{LatentSplit, ModelConfig};
use crate::error::{CheckpointError, ModelError};
use crate::layers::Mode;

/// A boxed error from a loss callback.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// One code to decode: per latent block, `Σ weight · z[item]` over the batch's sampled codes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecodedCode {
    /// Terms `(batch item, weight)` of the intrinsic block `z_int`.
    pub intrinsic: Vec<(usize, f32)>,
    /// Terms `(batch item, weight)` of the extrinsic block `z_ext`.
    pub extrinsic: Vec<(usize, f32)>,
}

impl DecodedCode {
    /// `z_item` itself (reconstruction).
    pub fn reconstruction(item: usize) -> Self {
        Self { intrinsic: vec![(item, 1.0)], extrinsic: vec![(item, 1.0)] }
    }

    /// `(1−α) z_i + α z_j` in both blocks.
    pub fn interpolation(i: usize, j: usize, alpha: f32) -> Self {
        Self {
            intrinsic: vec![(i, 1.0 - alpha), (j, alpha)],
            extrinsic: vec![(i, 1.0 - alpha), (j, alpha)],
        }
    }

    /// `z_int` interpolated, `z_ext` of `i` (the disentanglement of intrinsic codes).
    pub fn intrinsic_interpolation(i: usize, j: usize, alpha: f32) -> Self {
        Self { intrinsic: vec![(i, 1.0 - alpha), (j, alpha)], extrinsic: vec![(i, 1.0)] }
    }

    /// `z_ext` interpolated, `z_int` of `i`.
    pub fn extrinsic_interpolation(i: usize, j: usize, alpha: f32) -> Self {
        Self { intrinsic: vec![(i, 1.0)], extrinsic: vec![(i, 1.0 - alpha), (j, alpha)] }
    }

    /// `z_int` of `style`, `z_ext` of `pose` (style/pose transfer).
    pub fn swap(style: usize, pose: usize) -> Self {
        Self { intrinsic: vec![(style, 1.0)], extrinsic: vec![(pose, 1.0)] }
    }
}

/// What one training step decodes, and the weight of the KL term.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LatentPlan {
    /// Codes to decode, in the order the loss callback sees them.
    pub decoded: Vec<DecodedCode>,
    /// Weight of `KL = ½ mean(exp(logvar) + μ² − 1 − logvar)` in the total loss.
    pub kl_weight: f64,
}

impl LatentPlan {
    /// Reconstruction of every item of a batch of `batch`.
    pub fn reconstructions(batch: usize, kl_weight: f64) -> Self {
        Self { decoded: (0..batch).map(DecodedCode::reconstruction).collect(), kl_weight }
    }
}

/// All shapes decoded in one step, row-major f64 positions.
#[derive(Clone, Copy, Debug)]
pub struct DecodedShapes<'a> {
    /// `num_shapes × num_points` positions, shape by shape.
    pub positions: &'a [[f64; 3]],
    /// Number of decoded shapes M (the plan's length).
    pub num_shapes: usize,
    /// Points per shape N.
    pub num_points: usize,
}

impl<'a> DecodedShapes<'a> {
    /// The positions of decoded shape `index`.
    pub fn shape(&self, index: usize) -> &'a [[f64; 3]] {
        &self.positions[index * self.num_points..(index + 1) * self.num_points]
    }
}

/// The loss over all decoded shapes and its gradient.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalLossValue {
    /// The loss (finite).
    pub value: f64,
    /// ∂loss/∂positions, same layout as [`DecodedShapes::positions`] (finite).
    pub positions_gradient: Vec<[f64; 3]>,
}

/// A loss computed outside the network (the `limp-losses` terms, summed with their weights).
pub trait ExternalLoss {
    /// Evaluates the loss and its gradient at the decoded shapes.
    fn evaluate(&mut self, shapes: &DecodedShapes<'_>) -> Result<ExternalLossValue, BoxError>;
}

impl<F> ExternalLoss for F
where
    F: FnMut(&DecodedShapes<'_>) -> Result<ExternalLossValue, BoxError>,
{
    fn evaluate(&mut self, shapes: &DecodedShapes<'_>) -> Result<ExternalLossValue, BoxError> {
        self(shapes)
    }
}

/// The loss terms of one step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Steps done after this one.
    pub step: u64,
    /// The external loss's value.
    pub external_loss: f64,
    /// The KL term (before weighting).
    pub kl: f64,
    /// `external_loss + kl_weight · kl`.
    pub total: f64,
}

/// μ and log σ² of a batch, row-major `(B, L)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Encoding {
    /// μ, `B × L`.
    pub mean: Vec<f32>,
    /// log σ², `B × L`.
    pub log_variance: Vec<f32>,
    /// Batch size B.
    pub batch: usize,
    /// Latent width L.
    pub latent: usize,
}

/// How a codec is built for a new run (none of this changes the network's shapes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingOptions {
    /// Adam hyperparameters.
    pub adam: AdamConfig,
    /// Seed of the RNG behind the initial weights and the sampling noise (default 0).
    pub seed: u64,
}

/// A shape autoencoder: codes `z = (z_int | z_ext)` ↔ shapes of N points in correspondence.
/// The one model interface of the workspace: the trainer drives it, the applications and the
/// evaluation use it (object safe: they take `&mut dyn ShapeCodec`).
///
/// The network computes in f32, so the required methods take and return f32 buffers. The
/// applications hold shapes as f64 positions; the provided methods [`encode_shapes`],
/// [`decode_codes`] and [`decode_code_vjp`] are the one place where shapes and codes are checked
/// against the model's sizes and converted (`as f32` in, `f64::from` out). Implementations keep
/// them as they are (a wrapper, as `limp_train::TrainedModel`, hands them to what it wraps).
///
/// Building a codec is not part of this trait: see [`TrainableCodec`].
///
/// [`encode_shapes`]: ShapeCodec::encode_shapes
/// [`decode_codes`]: ShapeCodec::decode_codes
/// [`decode_code_vjp`]: ShapeCodec::decode_code_vjp
pub trait ShapeCodec {
    // === Sizes and semantics

    /// The sizes (N, the latent split, the network's widths).
    fn config(&self) -> &ModelConfig;
    /// The latent split `(z_int | z_ext)`.
    fn latent_split(&self) -> LatentSplit {
        self.config().latent
    }
    /// Points per shape N.
    fn num_points(&self) -> usize {
        self.config().num_points
    }
    /// Train or eval semantics (batch norm statistics, sampling).
    fn mode(&self) -> Mode;
    /// Switches train/eval semantics.
    fn set_mode(&mut self, mode: Mode);

    // === Encode, decode, and the decoder's vector-Jacobian product (f32)

    /// Encodes `B × N` points (B = `positions.len() / N`) into μ and log σ². In train mode batch
    /// norm uses (and updates) batch statistics, as PyTorch does.
    fn encode(&mut self, positions: &[[f32; 3]]) -> Result<Encoding, ModelError>;
    /// Decodes `M × L` codes (row-major) into `M × N` points.
    fn decode(&mut self, codes: &[f32]) -> Result<Vec<[f32; 3]>, ModelError>;
    /// Decodes `M × L` codes (row-major, as [`decode`](ShapeCodec::decode)) and pulls a
    /// cotangent of the decoded points back to the codes: returns the `M × N` decoded points
    /// and `∂⟨points_bar, decode(codes)⟩/∂codes` (`M × L`, row-major).
    ///
    /// This is what an optimization over the latent space (shape completion, fitting a code to
    /// data) needs. It runs in the current mode, as `decode` does (in eval mode each code is
    /// decoded independently; in train mode a decoder's batch norm couples the rows and updates
    /// its running statistics); it keeps no parameter gradient and leaves the optimizer's state
    /// untouched.
    fn decode_vjp(
        &mut self,
        codes: &[f32],
        points_bar: &[[f32; 3]],
    ) -> Result<(Vec<[f32; 3]>, Vec<f32>), ModelError>;

    // === Training

    /// Training steps done.
    fn step(&self) -> u64;
    /// Sets the optimizer's step size for the next updates (a learning-rate schedule calls it
    /// before each step; the optimizer's state is kept).
    fn set_learning_rate(&mut self, learning_rate: f64);
    /// One optimization step; see the module docs.
    fn train_step(
        &mut self,
        positions: &[[f32; 3]],
        plan: &LatentPlan,
        loss: &mut dyn ExternalLoss,
    ) -> Result<StepReport, ModelError>;
    /// The first weight (or running statistic) that is NaN or infinite, as (tensor name, index,
    /// value): after a diverging update the model can no longer be trained or saved.
    fn first_non_finite_weight(&self) -> Option<(String, usize, f32)>;
    /// Writes everything a resumed run needs (weights, config, optimizer state, step, RNG
    /// state) atomically, so that [`TrainableCodec::from_checkpoint`] restores it.
    fn save_checkpoint(&self, path: &Path) -> Result<(), CheckpointError>;

    // === Shapes as f64 positions (provided)

    /// μ of each shape: one code of the latent width per shape, in order (an empty list gives
    /// no codes). Each shape must have N vertices with finite coordinates (in f32).
    fn encode_shapes(&mut self, shapes: &[&[[f64; 3]]]) -> Result<Vec<Vec<f32>>, ModelError> {
        let n = self.num_points();
        let mut points = Vec::with_capacity(shapes.len() * n);
        for (shape, positions) in shapes.iter().enumerate() {
            if positions.len() != n {
                return Err(ModelError::ShapeSize { shape, expected: n, found: positions.len() });
            }
            let start = points.len();
            points.extend(positions.iter().map(|p| p.map(|c| c as f32)));
            if let Some(vertex) =
                points[start..].iter().position(|p| p.iter().any(|c| !c.is_finite()))
            {
                return Err(ModelError::NonFiniteVertex { shape, vertex });
            }
        }
        if shapes.is_empty() {
            return Ok(Vec::new());
        }
        let encoding = self.encode(&points)?;
        let latent = self.latent_split().total();
        if encoding.batch != shapes.len() || encoding.latent != latent {
            return Err(ModelError::WrongLength {
                what: "encoding (one μ of the latent width per shape)",
                expected: shapes.len() * latent,
                found: encoding.batch * encoding.latent,
            });
        }
        Ok(encoding.mean.chunks(latent).map(<[f32]>::to_vec).collect())
    }

    /// One shape of N f64 positions per code, in order (no codes give no shapes). Each code
    /// must have the latent width.
    fn decode_codes(&mut self, codes: &[Vec<f32>]) -> Result<Vec<Vec<[f64; 3]>>, ModelError> {
        let latent = self.latent_split().total();
        if let Some(code) = codes.iter().position(|c| c.len() != latent) {
            return Err(ModelError::CodeSize { code, expected: latent, found: codes[code].len() });
        }
        if codes.is_empty() {
            return Ok(Vec::new());
        }
        let points = self.decode(&codes.concat())?;
        let n = self.num_points();
        if points.len() != codes.len() * n {
            return Err(ModelError::WrongLength {
                what: "decoded points (N per code)",
                expected: codes.len() * n,
                found: points.len(),
            });
        }
        Ok(points.chunks(n).map(|s| s.iter().map(|p| p.map(f64::from)).collect()).collect())
    }

    /// Decodes one code and pulls an f64 cotangent of its N decoded points back to it: the
    /// decoded points and `∂⟨points_bar, decode(code)⟩/∂code`, in f64.
    fn decode_code_vjp(
        &mut self,
        code: &[f32],
        points_bar: &[[f64; 3]],
    ) -> Result<(Vec<[f64; 3]>, Vec<f64>), ModelError> {
        let latent = self.latent_split().total();
        if code.len() != latent {
            return Err(ModelError::CodeSize { code: 0, expected: latent, found: code.len() });
        }
        let bar: Vec<[f32; 3]> = points_bar.iter().map(|p| p.map(|c| c as f32)).collect();
        let (points, gradient) = self.decode_vjp(code, &bar)?;
        Ok((
            points.iter().map(|p| p.map(f64::from)).collect(),
            gradient.iter().map(|&g| f64::from(g)).collect(),
        ))
    }
}

/// The constructors of a [`ShapeCodec`] that a trainer needs: an untrained model for a new run,
/// and the model of a run restored from its checkpoint (to resume it, or to use it).
///
/// They are a trait of their own for two reasons. A constructor returns `Self`, which a
/// `dyn ShapeCodec` cannot; and not every codec is made this way: the exact models of the
/// tests are built from their data, and [`DfdxVae`](crate::DfdxVae) implements them only on
/// the CPU, where it makes its own device (on another device the caller hands the device to
/// [`DfdxVae::with_device`](crate::DfdxVae::with_device)).
pub trait TrainableCodec: ShapeCodec + Sized {
    /// A new, untrained model of `config`, its initial weights drawn from `options.seed`.
    fn build(config: ModelConfig, options: TrainingOptions) -> Result<Self, ModelError>;
    /// The model written by [`ShapeCodec::save_checkpoint`] (its config comes from the file),
    /// ready to continue where it stopped.
    fn from_checkpoint(path: &Path) -> Result<Self, CheckpointError>;
}
