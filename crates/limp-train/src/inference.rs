//! A trained run opened for use: encode shapes, decode codes.
//!
//! A run directory written by [`Trainer`](crate::Trainer) holds `checkpoint.safetensors` (the
//! weights and the model config), `train.toml`, `template.ply` (the first training shape: its
//! faces mesh every decoding) and, when the command line trained it, `dataset.json` (the dataset
//! directory it was trained on). [`TrainedModel::open`] reads them and puts the model in eval
//! mode: batch norm uses its running statistics, so a shape's code does not depend on the other
//! shapes encoded with it.

use crate::config::TrainConfig;
use crate::trainer::{RunPaths, TrainError, write_atomic};
use limp_data::{Dataset, LoadOptions};
use limp_model::{DfdxVae, LatentSplit, Mode, ShapeCodec};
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

/// A trained model with the faces of its decodings, in eval mode.
#[derive(Debug)]
pub struct TrainedModel {
    model: DfdxVae,
    faces: Vec<[u32; 3]>,
    config: TrainConfig,
    run_dir: PathBuf,
    dataset_dir: Option<PathBuf>,
}

impl TrainedModel {
    /// Opens the run in `run_dir`. `dataset` overrides the run's `dataset.json`; the faces come
    /// from the run's `template.ply`, or from the dataset's first mesh for runs without one.
    pub fn open(run_dir: &Path, dataset: Option<&Path>) -> Result<Self, TrainError> {
        let paths = RunPaths { dir: run_dir.to_path_buf() };
        let config = TrainConfig::read(&paths.config())
            .map_err(|source| TrainError::RunConfig { source })?;
        let mut model = DfdxVae::from_checkpoint(&paths.checkpoint())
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
        let n = model.config().num_points;
        if let Some(f) = faces.iter().position(|f| f.iter().any(|&v| v as usize >= n)) {
            return Err(data_error(format!(
                "{}: face {f} indexes a vertex ≥ {n}, the model's point count",
                source.display()
            )));
        }
        Ok(Self { model, faces, config, run_dir: run_dir.to_path_buf(), dataset_dir })
    }

    /// Faces of every decoding.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// Vertices per shape.
    pub fn num_vertices(&self) -> usize {
        self.model.config().num_points
    }

    /// The latent split `(z_int | z_ext)`.
    pub fn latent_split(&self) -> LatentSplit {
        self.model.config().latent
    }

    /// Latent width L.
    pub fn latent_size(&self) -> usize {
        self.latent_split().total()
    }

    /// The run directory.
    pub fn run_dir(&self) -> &Path {
        &self.run_dir
    }

    /// The dataset the run was trained on (or the override given to [`open`](Self::open)).
    pub fn dataset_dir(&self) -> Option<&Path> {
        self.dataset_dir.as_deref()
    }

    /// The run's training config.
    pub fn config(&self) -> &TrainConfig {
        &self.config
    }

    /// The model (eval mode unless the caller changes it).
    pub fn model_mut(&mut self) -> &mut DfdxVae {
        &mut self.model
    }

    /// μ of each shape: one code of [`latent_size`](Self::latent_size) per shape.
    pub fn encode(&mut self, shapes: &[&[[f64; 3]]]) -> Result<Vec<Vec<f32>>, TrainError> {
        let n = self.num_vertices();
        let mut points = Vec::with_capacity(shapes.len() * n);
        for (index, shape) in shapes.iter().enumerate() {
            if shape.len() != n {
                return Err(TrainError::Data {
                    message: format!(
                        "shape {index} has {} vertices, the model expects {n}",
                        shape.len()
                    ),
                });
            }
            if let Some(v) = shape.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
                return Err(TrainError::Data {
                    message: format!("shape {index}: vertex {v} has a non-finite coordinate"),
                });
            }
            points.extend(shape.iter().map(|p| p.map(|c| c as f32)));
        }
        if shapes.is_empty() {
            return Ok(Vec::new());
        }
        let encoding = self.model.encode(&points).map_err(|source| TrainError::Model { source })?;
        Ok(encoding.mean.chunks(encoding.latent).map(<[f32]>::to_vec).collect())
    }

    /// Decodes codes into shapes of [`num_vertices`](Self::num_vertices) vertices each.
    pub fn decode(&mut self, codes: &[Vec<f32>]) -> Result<Vec<Vec<[f64; 3]>>, TrainError> {
        let latent = self.latent_size();
        if let Some(bad) = codes.iter().position(|c| c.len() != latent) {
            return Err(TrainError::Data {
                message: format!(
                    "code {bad} has {} entries, the model's latent size is {latent}",
                    codes[bad].len()
                ),
            });
        }
        if codes.is_empty() {
            return Ok(Vec::new());
        }
        let flat: Vec<f32> = codes.concat();
        let points = self.model.decode(&flat).map_err(|source| TrainError::Model { source })?;
        let n = self.num_vertices();
        Ok(points.chunks(n).map(|s| s.iter().map(|p| p.map(f64::from)).collect()).collect())
    }
}
