//! The LIMP model: a PointNet variational autoencoder of point clouds in correspondence, on
//! dfdx 0.13 with sizes chosen at run time, and the bridge that lets losses computed outside
//! the network (geodesic distances, distance-matrix errors) train it.
//!
//! This is based on: Cosmo et al., "LIMP: Learning Latent Shape Representations with Metric
//! Preservation Priors" (ECCV 2020), supplementary material (network sizes); Qi et al.,
//! "PointNet" (CVPR 2017) (encoder and spatial transform); Kingma & Welling, "Auto-Encoding
//! Variational Bayes" (ICLR 2014) (reparameterization, KL term).
//!
//! # Principal types
//! - [`ModelConfig`]: every size (N, latent split `z_int | z_ext`, widths, batch norm), from a
//!   [`Preset`] (`faust`, `coma`, `small` of DESIGN.md §6) or TOML ([`ModelConfig::from_toml_str`]).
//! - [`ShapeCodec`]: the one model trait, which the trainer, the applications and the
//!   evaluation use: encode, decode, the decoder's VJP, the latent split, mode, one training
//!   step driven by a [`LatentPlan`] and an [`ExternalLoss`] callback, checkpoint save; shapes
//!   as f64 positions through its provided methods. [`TrainableCodec`]: the constructors a
//!   trainer needs (untrained from a [`ModelConfig`], restored from a checkpoint). See [`codec`]
//!   for the design.
//! - [`LatentSplit`]: the split `z = (z_int | z_ext)` and the codes derived from codes on it:
//!   [`lerp`](LatentSplit::lerp), the partial interpolations of one block, and
//!   [`swap`](LatentSplit::swap) (style of one code, pose of another).
//! - [`DfdxVae`]: the dfdx implementation (CPU by default; the `cuda` feature adds dfdx's CUDA
//!   device through [`ModelDevice`]).
//! - [`bridge`]: decoded positions → f64 buffer → callback → (loss, ∂loss/∂positions) → tape,
//!   as a custom backward op or a surrogate ([`BridgeMethod`]).
//! - [`adam::Adam`]: Adam with serializable moments; [`checkpoint`]: safetensors checkpoints
//!   (weights, moments, config, step, RNG), written atomically.
//! - [`layers`], [`network`], [`ops`]: runtime-shaped layers visited by dfdx's
//!   `TensorCollection`, the network, and the fused CPU kernels with their dfdx-op references.
//!
//! # Example
//! ```
//! use limp_model::{
//!     BoxError, DecodedCode, DecodedShapes, DfdxVae, ExternalLossValue, LatentPlan, ModelConfig,
//!     Preset, ShapeCodec, TrainingOptions,
//! };
//!
//! // Two tetrahedra (N = 4 points each), the `small` preset's widths.
//! let tetrahedron = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let batch: Vec<[f32; 3]> =
//!     tetrahedron.iter().chain(tetrahedron.iter()).map(|p| p.map(|x| 0.5 * x)).collect();
//! let mut model = DfdxVae::new(ModelConfig::preset(Preset::Small, 4), TrainingOptions::default())?;
//!
//! // Decode a reconstruction and a half-way interpolation; the loss pulls both to the origin.
//! let plan = LatentPlan {
//!     decoded: vec![DecodedCode::reconstruction(0), DecodedCode::interpolation(0, 1, 0.5)],
//!     kl_weight: 1e-3,
//! };
//! let mut loss = |shapes: &DecodedShapes<'_>| -> Result<ExternalLossValue, BoxError> {
//!     let value = shapes.positions.iter().flatten().map(|x| x * x).sum();
//!     let gradient = shapes.positions.iter().map(|p| p.map(|x| 2.0 * x)).collect();
//!     Ok(ExternalLossValue { value, positions_gradient: gradient })
//! };
//! let first = model.train_step(&batch, &plan, &mut loss)?;
//! let mut last = first;
//! for _ in 0..20 {
//!     last = model.train_step(&batch, &plan, &mut loss)?;
//! }
//! assert!(last.external_loss < first.external_loss);
//! assert_eq!(model.encode(&batch)?.mean.len(), 2 * 32);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Current state / limitations
//! - Depth is bounded: each stack has at most [`config::MAX_STACK_DEPTH`] layers, because
//!   dfdx 0.13 visits modules through a static function that cannot see the instance. Widths,
//!   depths up to that bound, N and the latent split are all run-time values.
//! - `TensorCollection::To` is `()`: dfdx's device/dtype conversion (`to_device`) of these modules
//!   is not supported; build the model on its device ([`DfdxVae::with_device`]). For the same
//!   reason [`TrainableCodec`] (which makes its own device) is implemented for `DfdxVae<Cpu>`
//!   only: a trainer of another device's model would need the device handed in.
//! - One `unsafe` block (building dfdx's `TensorOptions` for runtime shapes) lives in
//!   `runtime_shape.rs`; it is sound for dfdx `=0.13.0` only, which the workspace pins.
//! - The fused kernels, the custom-op bridge and Adam copy tensors through the host (dfdx has no
//!   zero-copy view of tensor data). On the CPU that is a memcpy; on CUDA it would be a transfer.
//! - Memory: dfdx's allocation cache is on for [`DfdxVae::new`]; every host-built tensor is
//!   allocated by dfdx so the cache stays bounded, and [`memory::HostBuffer`] keeps about one
//!   step's worth of host scratch buffers alive between steps (see [`memory`]).
//! - The `cuda` feature compiles the model for `dfdx::tensor::Cuda` with the reference (dfdx-op)
//!   kernels and the surrogate bridge. It has only been type-checked here
//!   (`cargo check -p limp-model --features cuda,dfdx/ci-check`, which skips dfdx's PTX build);
//!   it has never run (no GPU, no CUDA toolkit). It is never needed to build or test.
//! - Device errors (out of memory) panic, as dfdx's non-`try` API does; user data (lengths,
//!   NaN, batch sizes, plans, callback failures, checkpoints) gives a [`ModelError`] or
//!   [`CheckpointError`].
#![deny(missing_docs)]

pub mod adam;
pub mod bridge;
pub mod checkpoint;
pub mod codec;
pub mod config;
pub mod error;
pub mod layers;
pub mod memory;
pub mod network;
pub mod ops;
mod runtime_shape;
mod vae;

pub use adam::{Adam, AdamConfig};
pub use codec::{
    BoxError, DecodedCode, DecodedShapes, Encoding, ExternalLoss, ExternalLossValue, LatentPlan,
    ShapeCodec, StepReport, TrainableCodec, TrainingOptions,
};
pub use config::{LatentSplit, ModelConfig, Preset};
pub use error::{CheckpointError, ConfigError, ModelError};
pub use layers::Mode;
pub use ops::{BridgeMethod, Kernels, ModelDevice};
pub use vae::DfdxVae;
