//! Training and evaluation of LIMP models.
//!
//! - [`schedule`]: the phased loss schedule (which terms are on, with which weights, for how
//!   many steps), with the authors' released FAUST schedule as a preset.
//! - [`config`], [`trainer`], [`data`]: the run's TOML config, the training loop (batches,
//!   losses, checkpoints, resume) and the loading of a dataset split with its targets into a
//!   [`TrainingSet`] (checked and fingerprinted before training). The loop trains any
//!   [`TrainableCodec`](limp_model::TrainableCodec): [`Trainer<M>`](Trainer), the dfdx VAE
//!   by default (the tests also train a linear codec without dfdx through it).
//! - [`run_dir`]: the files of a run directory, the `metrics.jsonl` records ([`StepLog`]).
//! - [`TrainError`]: why training stopped; each variant keeps its cause as its `source()`.
//! - [`inference`]: a finished run opened for use ([`TrainedModel<M>`](TrainedModel): its
//!   model, itself a [`ShapeCodec`](limp_model::ShapeCodec), with the faces of its decodings).
//!
//! ```
//! use limp_train::schedule::Schedule;
//! let schedule = Schedule::released(0.01);
//! assert_eq!(schedule.phases.len(), 4);
//! let (index, phase) = schedule.phase_at(0).unwrap();
//! assert_eq!((index, phase.weights.terms.interpolation_geodesic), (0, 0.0));
//! ```
//!
//! # Current state / limitations
//! Training runs on the CPU device of `limp-model` (its `cuda` feature compiles but is untested;
//! `DfdxVae` builds itself, as a [`TrainableCodec`](limp_model::TrainableCodec), only on the
//! CPU).
//! The evaluation metrics and the applications live in their own crates on top of this one.
#![deny(missing_docs)]

mod batch;
pub mod config;
pub mod data;
mod error;
pub mod inference;
pub mod recipe;
pub mod run_dir;
pub mod schedule;
pub mod trainer;
mod training_set;

pub use config::{
    AugmentSection, DEFAULT_UP_AXIS, ErrorFormName, GeodesicTriangulation, LengthUnit, LossSection,
    Priors, TrainConfig,
};
pub use data::{LoadReport, load_shapes, load_training_set};
pub use error::TrainError;
pub use inference::{TrainedModel, record_dataset, recorded_dataset, recorded_fingerprint};
pub use recipe::Recipe;
pub use run_dir::{StepLog, TermLog};
pub use trainer::{Silent, Start, TrainObserver, TrainOutcome, Trainer};
pub use training_set::{FINGERPRINT_TARGET_STRIDE, TrainingSet, TrainingShape};
