//! Error types of the model crate.

use std::path::PathBuf;

/// A model configuration that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The TOML text does not parse or does not match the config schema.
    #[error("model config TOML: {message}")]
    Toml {
        /// The parser's message (it names the line and key).
        message: String,
    },
    /// `preset = ...` names no known preset.
    #[error("unknown model preset `{name}` (known: faust, coma, small)")]
    UnknownPreset {
        /// The name given.
        name: String,
    },
    /// A size or constant is out of range.
    #[error("model config field `{field}`: {reason}")]
    Invalid {
        /// Dotted path of the field, with an index where it is a list entry.
        field: String,
        /// Why it is rejected.
        reason: String,
    },
}

/// A failure while running the model on user data.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The config is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A buffer has the wrong length for the model's sizes.
    #[error("{what}: expected {expected} values, got {found}")]
    WrongLength {
        /// Which buffer.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A shape of a batch does not have the model's N vertices.
    #[error("shape {shape} has {found} vertices, the model expects {expected}")]
    ShapeSize {
        /// Index of the shape in the batch.
        shape: usize,
        /// The model's N.
        expected: usize,
        /// Its vertex count.
        found: usize,
    },
    /// A code of a batch does not have the model's latent width.
    #[error("code {code} has {found} entries, the model's latent size is {expected}")]
    CodeSize {
        /// Index of the code in the batch.
        code: usize,
        /// The model's latent width L.
        expected: usize,
        /// Its length.
        found: usize,
    },
    /// A vertex of a shape has a coordinate that is NaN or infinite (in f32, the network's type).
    #[error("shape {shape}: vertex {vertex} has a non-finite coordinate")]
    NonFiniteVertex {
        /// Index of the shape in the batch.
        shape: usize,
        /// The first such vertex.
        vertex: usize,
    },
    /// An input value is NaN or infinite.
    #[error("{what}: value {index} is not finite ({value})")]
    NonFinite {
        /// Which buffer.
        what: &'static str,
        /// Flat index of the first offending value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Batch statistics need at least two rows per channel (PyTorch refuses the same).
    #[error("batch of {batch} is too small for batch normalization in training mode (need ≥ 2)")]
    BatchTooSmall {
        /// The batch size given.
        batch: usize,
    },
    /// A latent plan refers to a batch item that does not exist, or is empty.
    #[error("latent plan entry {entry}: {reason}")]
    InvalidPlan {
        /// Index of the decoded code in the plan.
        entry: usize,
        /// What is wrong.
        reason: String,
    },
    /// The external loss callback failed.
    #[error("external loss failed: {0}")]
    ExternalLoss(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// The training step produced a non-finite loss or parameter.
    #[error("training step {step}: {what} is not finite")]
    Diverged {
        /// Step counter at the failure.
        step: u64,
        /// What went non-finite.
        what: String,
    },
}

/// A checkpoint that cannot be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CheckpointError {
    /// File system error.
    #[error("checkpoint {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a safetensors file of this crate's checkpoint format.
    #[error("checkpoint {path}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The checkpoint was written for a different network shape.
    #[error("checkpoint {path} was written for a different model config: {}", differences.join("; "))]
    ConfigMismatch {
        /// The file.
        path: PathBuf,
        /// One line per differing field: `field: checkpoint value vs model value`.
        differences: Vec<String>,
    },
    /// A tensor holds a NaN or an infinity: such weights are never written, nor loaded.
    #[error(
        "checkpoint {path}: tensor `{name}` holds a non-finite value ({value}) at index {index}"
    )]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// The tensor's key.
        name: String,
        /// The first non-finite entry.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// A tensor is missing or has the wrong shape.
    #[error("checkpoint {path}: tensor `{name}`: {reason}")]
    Tensor {
        /// The file.
        path: PathBuf,
        /// The tensor's key.
        name: String,
        /// What is wrong.
        reason: String,
    },
}
