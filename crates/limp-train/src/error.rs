//! Why training stopped with an error: each variant names the file, shape or step at fault, and
//! keeps the error of the crate it came from as its `source()`. No message names a command-line
//! flag; the binary adds the flag that is the remedy.

use std::path::PathBuf;

/// Why training stopped with an error. The run directory keeps the last good checkpoint.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// The data cannot be trained on.
    #[error("data: {message}")]
    Data {
        /// What is wrong, naming the shape.
        message: String,
    },
    /// The config does not fit the data or the run directory.
    #[error("config: {message}")]
    Config {
        /// What is wrong.
        message: String,
    },
    /// Reading or writing the run directory failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// `--resume` with data other than the run's: the fingerprints differ.
    #[error(
        "the run in {} was trained on other data (fingerprint {recorded}, this data {found}); \
         resume on the run's own dataset, or say that the data may change",
        run.display()
    )]
    OtherData {
        /// The run directory.
        run: PathBuf,
        /// The fingerprint the run recorded.
        recorded: String,
        /// The fingerprint of the data given.
        found: String,
    },
    /// The dataset could not be loaded (or its targets computed).
    #[error("cannot load the dataset")]
    Dataset {
        /// The dataset crate's error, naming the file.
        #[source]
        source: limp_data::DataError,
    },
    /// A run's saved config could not be read.
    #[error("cannot read the run's config")]
    RunConfig {
        /// The config's error, naming the file and the key.
        #[source]
        source: crate::config::ConfigError,
    },
    /// Continuing a run with another config than its own.
    #[error(
        "a run continues with its own config, but {} differs from the one given",
        .config.display()
    )]
    ConfigChanged {
        /// The run's saved config.
        config: PathBuf,
    },
    /// A new run in a directory that already holds one.
    #[error("{} already holds a run; continue it, or choose another directory", .dir.display())]
    RunExists {
        /// The run directory.
        dir: PathBuf,
    },
    /// A checkpoint could not be read or written.
    #[error("checkpoint {}", .path.display())]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// The model crate's error.
        #[source]
        source: limp_model::CheckpointError,
    },
    /// The model could not be built, or failed to encode or decode.
    #[error("the model failed")]
    Model {
        /// The model crate's error.
        #[source]
        source: limp_model::ModelError,
    },
    /// The loss terms could not be set up on the data's faces.
    #[error("cannot set up the loss terms")]
    Losses {
        /// The losses crate's error.
        #[source]
        source: limp_losses::LossError,
    },
    /// The loss ran away from its running median, or the weights became non-finite: the run
    /// stops without writing them.
    #[error("training diverged at step {step}: {reason}; {}", match (checkpoint, checkpoint_step) {
        (Some(path), Some(at)) => format!("the last sound checkpoint is {} (step {at})", path.display()),
        _ => "no checkpoint was written".to_string(),
    })]
    Diverged {
        /// The step at which it was detected.
        step: u64,
        /// What was seen.
        reason: String,
        /// The checkpoint on disk, if any (written from finite weights).
        checkpoint: Option<PathBuf>,
        /// Its step.
        checkpoint_step: Option<u64>,
    },
    /// Too many consecutive steps had to skip a term or failed.
    #[error(
        "stopped at step {step}: {count} consecutive steps skipped a loss term or failed \
         (last: {last}); {}", match checkpoint {
            Some(path) => format!("the last good checkpoint is {}", path.display()),
            None => "no checkpoint was written".to_string(),
        }
    )]
    TooManySkips {
        /// The step at which training stopped.
        step: u64,
        /// The number of consecutive bad steps.
        count: usize,
        /// The last reason.
        last: String,
        /// The checkpoint left intact, if one was written.
        checkpoint: Option<PathBuf>,
    },
}
