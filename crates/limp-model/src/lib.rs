//! PointNet VAE (work in progress).
#![deny(missing_docs)]

pub mod adam;
pub mod bridge;
pub mod checkpoint;
pub mod codec;
pub mod config;
pub mod error;
pub mod layers;
pub mod network;
pub mod ops;
mod runtime_shape;
mod vae;

pub use adam::{Adam, AdamConfig};
pub use codec::{
    BoxError, DecodedCode, DecodedShapes, Encoding, ExternalLoss, ExternalLossValue, LatentPlan,
    ShapeCodec, StepReport,
};
pub use config::{LatentSplit, ModelConfig, Preset};
pub use error::{CheckpointError, ConfigError, ModelError};
pub use layers::Mode;
pub use ops::{BridgeMethod, Kernels, ModelDevice};
pub use vae::{DfdxVae, TrainingOptions};
