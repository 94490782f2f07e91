//! The backend-neutral interface that the trainer and the applications program against.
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
//!   backward (external gradient + `kl_weight · KL`) → Adam, and returns the loss terms.
//!
//! The dfdx VAE ([`DfdxVae`](crate::DfdxVae)) is one implementation; another backend only has
//! to implement this trait.

use std::path::Path;

use serde::{Deserialize, Serialize};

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

/// A shape autoencoder the trainer and the applications can drive (object safe).
pub trait ShapeCodec {
    /// The sizes.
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
    /// Training steps done.
    fn step(&self) -> u64;
    /// Encodes `B × N` points (B = `positions.len() / N`) into μ and log σ². In train mode batch
    /// norm uses (and updates) batch statistics, as PyTorch does.
    fn encode(&mut self, positions: &[[f32; 3]]) -> Result<Encoding, ModelError>;
    /// Decodes `M × L` codes (row-major) into `M × N` points.
    fn decode(&mut self, codes: &[f32]) -> Result<Vec<[f32; 3]>, ModelError>;
    /// One optimization step; see the module docs.
    fn train_step(
        &mut self,
        positions: &[[f32; 3]],
        plan: &LatentPlan,
        loss: &mut dyn ExternalLoss,
    ) -> Result<StepReport, ModelError>;
    /// Writes weights, config, optimizer state, step and RNG state atomically.
    fn save_checkpoint(&self, path: &Path) -> Result<(), CheckpointError>;
    /// Restores a checkpoint written for the same config (anything else is an error and leaves
    /// the model unchanged).
    fn load_checkpoint(&mut self, path: &Path) -> Result<(), CheckpointError>;
}
