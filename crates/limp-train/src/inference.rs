//! A trained run opened for use: its model (a [`ShapeCodec`]) with the faces of its decodings.
//!
//! A run directory written by [`Trainer`](crate::Trainer) holds `checkpoint.safetensors` (the
//! weights and the model config), `train.toml`, `template.ply` (the first training shape: its
//! faces mesh every decoding) and, when the command line trained it, `dataset.json` (the dataset
//! directory it was trained on). [`TrainedModel::open`] reads them and puts the model in eval
//! mode: batch norm uses its running statistics, so a shape's code does not depend on the other
//! shapes encoded with it.
//!
//! A [`TrainedModel`] is itself a [`ShapeCodec`] (every method goes to its model), so it goes
//! wherever the applications and the evaluation take one; what it adds is the run: its faces,
//! training config, directory and dataset.

use crate::config::TrainConfig;
use crate::trainer::{RunPaths, TrainError, write_atomic};
use limp_data::{Dataset, LoadOptions};
use limp_model::{
    CheckpointError, DfdxVae, Encoding, ExternalLoss, LatentPlan, LatentSplit, Mode, ModelConfig,
    ModelError, ShapeCodec, StepReport, TrainableCodec,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The content of a run's `dataset.json`: the dataset directory (when the command line
/// trained the run) and the fingerprint of the training set (written by the trainer).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct DatasetRecord {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    dataset: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fingerprint: Option<String>,
}

impl DatasetRecord {
    /// The record of `run_dir` (empty when the file does not exist).
    fn read(run_dir: &Path) -> Result<Self, TrainError> {
        let path = RunPaths { dir: run_dir.to_path_buf() }.dataset_record();
        if !path.exists() {
            return Ok(Self::default());
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|source| TrainError::Io { path: path.clone(), source })?;
        serde_json::from_str(&text)
            .map_err(|e| TrainError::Data { message: format!("{}: {e}", path.display()) })
    }

    fn write(&self, run_dir: &Path) -> Result<(), TrainError> {
        let text = serde_json::to_string_pretty(self).expect("paths and strings serialize");
        write_atomic(&RunPaths { dir: run_dir.to_path_buf() }.dataset_record(), text.as_bytes())
    }
}

/// Records in `run_dir/dataset.json` that the run trains on the dataset in `dataset_dir`
/// (stored as an absolute path), so that evaluation and the applications find its shapes.
pub fn record_dataset(run_dir: &Path, dataset_dir: &Path) -> Result<(), TrainError> {
    let dataset = std::path::absolute(dataset_dir)
        .map_err(|source| TrainError::Io { path: dataset_dir.to_path_buf(), source })?;
    DatasetRecord { dataset: Some(dataset), ..DatasetRecord::read(run_dir)? }.write(run_dir)
}

/// The dataset directory recorded in `run_dir/dataset.json`, if there is one.
pub fn recorded_dataset(run_dir: &Path) -> Result<Option<PathBuf>, TrainError> {
    Ok(DatasetRecord::read(run_dir)?.dataset)
}

/// The training set's fingerprint recorded in `run_dir/dataset.json`, if there is one.
pub fn recorded_fingerprint(run_dir: &Path) -> Result<Option<String>, TrainError> {
    Ok(DatasetRecord::read(run_dir)?.fingerprint)
}

/// Records the training set's fingerprint in `run_dir/dataset.json`, keeping its dataset.
pub(crate) fn record_fingerprint(run_dir: &Path, fingerprint: &str) -> Result<(), TrainError> {
    let record = DatasetRecord::read(run_dir)?;
    if record.fingerprint.as_deref() == Some(fingerprint) {
        return Ok(());
    }
    DatasetRecord { fingerprint: Some(fingerprint.to_owned()), ..record }.write(run_dir)
}

/// A trained model with the faces of its decodings, in eval mode; `M` is its codec (the dfdx
/// VAE by default).
#[derive(Debug)]
pub struct TrainedModel<M = DfdxVae> {
    model: M,
    faces: Vec<[u32; 3]>,
    config: TrainConfig,
    run_dir: PathBuf,
    dataset_dir: Option<PathBuf>,
}

impl TrainedModel {
    /// Opens the run in `run_dir`. `dataset` overrides the run's `dataset.json`; the faces come
    /// from the run's `template.ply`, or from the dataset's first mesh for runs without one.
    ///
    /// This is [`open_codec`](Self::open_codec) for the dfdx VAE (a default type parameter
    /// does not drive type inference, so the generic constructor has a name of its own).
    pub fn open(run_dir: &Path, dataset: Option<&Path>) -> Result<Self, TrainError> {
        Self::open_codec(run_dir, dataset)
    }
}

impl<M: TrainableCodec> TrainedModel<M> {
    /// [`open`](TrainedModel::open) for a run of any codec `M`.
    pub fn open_codec(run_dir: &Path, dataset: Option<&Path>) -> Result<Self, TrainError> {
        let paths = RunPaths { dir: run_dir.to_path_buf() };
        let config = TrainConfig::read(&paths.config())
            .map_err(|source| TrainError::RunConfig { source })?;
        let mut model = M::from_checkpoint(&paths.checkpoint())
            .map_err(|source| TrainError::Checkpoint { path: paths.checkpoint(), source })?;
        model.set_mode(Mode::Eval);
        let dataset_dir = match dataset {
            Some(dir) => Some(dir.to_path_buf()),
            None => recorded_dataset(run_dir)?,
        };
        let data_error = |e: String| TrainError::Data { message: e };
        let (faces, source) = if paths.template().exists() {
            let mesh =
                limp_mesh::read_mesh(paths.template()).map_err(|e| data_error(e.to_string()))?;
            (mesh.faces, paths.template())
        } else if let Some(dir) = &dataset_dir {
            let dataset = Dataset::load(dir, &LoadOptions::default())
                .map_err(|e| data_error(e.to_string()))?;
            let first = dataset.meshes.first().ok_or_else(|| {
                data_error(format!("{}: the dataset has no shapes", dir.display()))
            })?;
            (first.faces.clone(), dataset.shape_path(0))
        } else {
            return Err(data_error(format!(
                "{} has neither template.ply nor dataset.json; pass the dataset directory",
                run_dir.display()
            )));
        };
        let n = model.num_points();
        if let Some(f) = faces.iter().position(|f| f.iter().any(|&v| v as usize >= n)) {
            return Err(data_error(format!(
                "{}: face {f} indexes a vertex ≥ {n}, the model's point count",
                source.display()
            )));
        }
        Ok(Self { model, faces, config, run_dir: run_dir.to_path_buf(), dataset_dir })
    }
}

impl<M> TrainedModel<M> {
    /// Faces of every decoding.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// The run directory.
    pub fn run_dir(&self) -> &Path {
        &self.run_dir
    }

    /// The dataset the run was trained on (or the override given to [`open`](TrainedModel::open)).
    pub fn dataset_dir(&self) -> Option<&Path> {
        self.dataset_dir.as_deref()
    }

    /// The run's training config (its model's sizes are [`ShapeCodec::config`]).
    pub fn train_config(&self) -> &TrainConfig {
        &self.config
    }

    /// The model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The model (eval mode unless the caller changes it).
    pub fn model_mut(&mut self) -> &mut M {
        &mut self.model
    }
}

/// Every method goes to the model, the provided ones included (so a codec that provides its
/// own keeps them).
impl<M: ShapeCodec> ShapeCodec for TrainedModel<M> {
    fn config(&self) -> &ModelConfig {
        self.model.config()
    }
    fn latent_split(&self) -> LatentSplit {
        self.model.latent_split()
    }
    fn num_points(&self) -> usize {
        self.model.num_points()
    }
    fn mode(&self) -> Mode {
        self.model.mode()
    }
    fn set_mode(&mut self, mode: Mode) {
        self.model.set_mode(mode);
    }
    fn encode(&mut self, positions: &[[f32; 3]]) -> Result<Encoding, ModelError> {
        self.model.encode(positions)
    }
    fn decode(&mut self, codes: &[f32]) -> Result<Vec<[f32; 3]>, ModelError> {
        self.model.decode(codes)
    }
    fn decode_vjp(
        &mut self,
        codes: &[f32],
        points_bar: &[[f32; 3]],
    ) -> Result<(Vec<[f32; 3]>, Vec<f32>), ModelError> {
        self.model.decode_vjp(codes, points_bar)
    }
    fn step(&self) -> u64 {
        self.model.step()
    }
    fn set_learning_rate(&mut self, learning_rate: f64) {
        self.model.set_learning_rate(learning_rate);
    }
    fn train_step(
        &mut self,
        positions: &[[f32; 3]],
        plan: &LatentPlan,
        loss: &mut dyn ExternalLoss,
    ) -> Result<StepReport, ModelError> {
        self.model.train_step(positions, plan, loss)
    }
    fn first_non_finite_weight(&self) -> Option<(String, usize, f32)> {
        self.model.first_non_finite_weight()
    }
    fn save_checkpoint(&self, path: &Path) -> Result<(), CheckpointError> {
        self.model.save_checkpoint(path)
    }
    fn encode_shapes(&mut self, shapes: &[&[[f64; 3]]]) -> Result<Vec<Vec<f32>>, ModelError> {
        self.model.encode_shapes(shapes)
    }
    fn decode_codes(&mut self, codes: &[Vec<f32>]) -> Result<Vec<Vec<[f64; 3]>>, ModelError> {
        self.model.decode_codes(codes)
    }
    fn decode_code_vjp(
        &mut self,
        code: &[f32],
        points_bar: &[[f64; 3]],
    ) -> Result<(Vec<[f64; 3]>, Vec<f64>), ModelError> {
        self.model.decode_code_vjp(code, points_bar)
    }
}
