//! The run directory: the names of its files (checkpoint, config, metrics log, template,
//! dataset record), the record of one step in `metrics.jsonl`, atomic writes and reading the log
//! back.

use crate::TrainError;
use serde::{Deserialize, Serialize};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The value of one loss term in one step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TermLog {
    /// The term's name.
    pub name: String,
    /// Its unweighted value (mean over the decoded shapes that evaluated it).
    pub value: f64,
    /// Its weight in the total.
    pub weight: f64,
    /// Decoded shapes that evaluated it.
    pub evaluated: usize,
    /// Decoded shapes that had to skip it.
    pub skipped: usize,
    /// The norm of its weighted gradient with respect to the decoded positions of the step
    /// (its share of the pull on the decoder; absent in logs written before it existed).
    #[serde(default)]
    pub gradient_norm: f64,
}

/// One line of `metrics.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepLog {
    /// Steps done after this one (1 for the first step).
    pub step: u64,
    /// Index of the schedule phase.
    pub phase: usize,
    /// Name of the schedule phase.
    pub phase_name: String,
    /// Total loss, `Σ weight · term + kl_weight · KL`.
    pub total: f64,
    /// The KL term (unweighted).
    pub kl: f64,
    /// The terms that were on.
    pub terms: Vec<TermLog>,
    /// Decoded shapes in this step.
    pub decoded: usize,
    /// Wall time of the step, seconds.
    pub seconds: f64,
    /// Of which in the loss terms (geodesics included), seconds.
    pub loss_seconds: f64,
    /// Of which in the network (encode, decode, backward, Adam), seconds.
    pub network_seconds: f64,
    /// Why a term was skipped or the step failed, when it was.
    pub problem: Option<String>,
}

/// The files of a run directory.
#[derive(Debug, Clone)]
pub struct RunPaths {
    /// The directory.
    pub dir: PathBuf,
}

impl RunPaths {
    /// The checkpoint (weights, model config, optimizer state, step, RNG state).
    pub fn checkpoint(&self) -> PathBuf {
        self.dir.join("checkpoint.safetensors")
    }
    /// The training config of the run.
    pub fn config(&self) -> PathBuf {
        self.dir.join("train.toml")
    }
    /// One JSON object per step.
    pub fn metrics(&self) -> PathBuf {
        self.dir.join("metrics.jsonl")
    }
    /// The first training shape as a mesh: the faces every decoding is meshed with.
    pub fn template(&self) -> PathBuf {
        self.dir.join("template.ply")
    }
    /// Where the training data came from (`{"dataset": "<absolute path>"}`), when known.
    pub fn dataset_record(&self) -> PathBuf {
        self.dir.join("dataset.json")
    }
}

/// Writes `bytes` to `path` all or nothing ([`limp_mesh::write_atomic`]: a temporary file
/// beside it, synced, renamed over it, removed when anything fails).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    limp_mesh::write_atomic(path, |file| file.write_all(bytes))
        .map_err(|source| TrainError::Io { path: path.to_path_buf(), source })
}

/// Reads every line of a `metrics.jsonl`.
pub fn read_metrics(path: &Path) -> Result<Vec<StepLog>, TrainError> {
    let text = fs::read_to_string(path)
        .map_err(|source| TrainError::Io { path: path.to_path_buf(), source })?;
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            serde_json::from_str(line).map_err(|e| TrainError::Data {
                message: format!("{} line {}: {e}", path.display(), i + 1),
            })
        })
        .collect()
}
