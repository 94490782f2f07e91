//! Evaluation of LIMP models: the numbers of the paper's Table 1 and the figures.
//!
//! - [`metrics`]: interpolation error, disentanglement error, reconstruction error and per-vertex
//!   metric distortion, exactly as DESIGN.md §8 defines them, on any
//!   [`ShapeCodec`](limp_model::ShapeCodec) (a trained run is one: [`limp_train::TrainedModel`]);
//!   interpolated and swapped codes come from the model's
//!   [`LatentSplit`](limp_model::LatentSplit) (`lerp`, `swap`).
//! - [`report`]: the report as Markdown, each number with its definition.
//! - [`figures`]: interpolation sequences coloured by per-vertex distortion, the style × pose
//!   grid of decoded swaps, loss curves (PNG through `limp-render`; PLY with vertex colours).
//!
//! ```
//! use limp_eval::metrics::vertex_distortion;
//! // Two points at distance 1 decoded at distance 1.1: 10 % distortion at both.
//! let target = [0.0, 1.0, 1.0, 0.0];
//! let decoded = [0.0, 1.1, 1.1, 0.0];
//! let delta = vertex_distortion(&decoded, &target, 2);
//! assert!((delta[0] - 0.1).abs() < 1e-12 && (delta[1] - 0.1).abs() < 1e-12);
//! ```
//!
//! # Current state / limitations
//! Geodesics of decodings use the heat method (the same as the targets), not exact geodesics.
//! Disentanglement needs the ground truth in the data: a shape with the style of one shape and
//! the pose of another (the procedural family has every combination; FAUST has its
//! subject × pose grid).
#![deny(missing_docs)]

pub mod figures;
pub mod metrics;
pub mod report;

pub use metrics::{EvalData, EvalOptions, EvalReport, EvalSplit, evaluate};

/// Why an evaluation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The data (or a run's files) could not be used; the message names the file or shape.
    #[error("{message}")]
    Data {
        /// What is wrong.
        message: String,
    },
    /// Opening, encoding or decoding with the trained model failed.
    #[error(transparent)]
    Train(#[from] limp_train::TrainError),
    /// The model refused a shape or code (wrong size, not finite) or failed to encode/decode.
    #[error(transparent)]
    Model(#[from] limp_model::ModelError),
    /// Writing an output failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}
