//! Checkpoints: one safetensors file with the weights, the Adam moments, and in its metadata the
//! model config, Adam's hyperparameters and step count, the training step, the mode, and the
//! ChaCha RNG state. Written to a temporary file in the same directory and renamed over the
//! target, so a crash never leaves a half-written checkpoint under the real name.
//!
//! Tensor keys: `model.<name>` for parameters and batch-norm running statistics,
//! `adam_first.<name>` / `adam_second.<name>` for Adam's moments, where `<name>` is the
//! `TensorCollection` path (e.g. `encoder.points.layer0.weight`). Empty slots are not stored.

use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use ::safetensors::tensor::{Dtype as SafeDtype, SafeTensors, TensorView};
use dfdx::nn::tensor_collection::{
    RecursiveWalker, TensorCollection, TensorOptions, TensorVisitor, ViewTensorMut, ViewTensorName,
    ViewTensorRef,
};
use dfdx::prelude::*;
use rand_chacha::ChaCha8Rng;

use crate::adam::{Adam, AdamConfig, Moments};
use crate::config::ModelConfig;
use crate::error::CheckpointError;
use crate::layers::Mode;

/// The `format` metadata value of this crate's checkpoints.
pub const CHECKPOINT_FORMAT: &str = "limp-model-checkpoint-1";

/// A tensor copied to the host.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedTensor {
    /// `TensorCollection` path.
    pub name: String,
    /// Shape.
    pub shape: Vec<usize>,
    /// Row-major values.
    pub values: Vec<f32>,
}

/// Everything a checkpoint holds, on the host.
#[derive(Clone, Debug)]
pub struct CheckpointContents {
    /// The network's sizes.
    pub config: ModelConfig,
    /// Optimizer state.
    pub adam: Adam,
    /// Training steps done.
    pub step: u64,
    /// Train/eval mode.
    pub mode: Mode,
    /// RNG state (noise for the next steps).
    pub rng: ChaCha8Rng,
    /// Non-empty model tensors (parameters and running statistics).
    pub tensors: Vec<NamedTensor>,
}

struct Collect {
    tensors: Vec<NamedTensor>,
}

impl<D: Device<f32>> TensorVisitor<f32, D> for Collect {
    type Viewer = (ViewTensorRef, ViewTensorName);
    type Err = std::convert::Infallible;
    type E2 = f32;
    type D2 = D;

    fn visit<S: Shape>(
        &mut self,
        _: TensorOptions<S, f32, D>,
        (tensor, name): (&Tensor<S, f32, D>, String),
    ) -> Result<Option<Tensor<S, f32, D>>, Self::Err> {
        let length = tensor.shape().num_elements();
        if length > 0 {
            let mut values = vec![0.0; length];
            tensor.copy_into(&mut values);
            self.tensors.push(NamedTensor {
                name,
                shape: tensor.shape().concrete().into(),
                values,
            });
        }
        Ok(None)
    }
}

/// Copies every non-empty tensor of `model` to the host, in visiting order.
pub fn collect_tensors<M: TensorCollection<f32, D>, D: Device<f32>>(model: &M) -> Vec<NamedTensor> {
    let mut visitor = Collect { tensors: Vec::new() };
    let result =
        M::iter_tensors(&mut RecursiveWalker { m: (model, String::new()), f: &mut visitor });
    if let Err(never) = result {
        match never {}
    }
    visitor.tensors
}

struct Restore<'a> {
    tensors: &'a HashMap<&'a str, &'a NamedTensor>,
}

impl<D: Device<f32>> TensorVisitor<f32, D> for Restore<'_> {
    type Viewer = (ViewTensorMut, ViewTensorName);
    type Err = (String, String);
    type E2 = f32;
    type D2 = D;

    fn visit<S: Shape>(
        &mut self,
        _: TensorOptions<S, f32, D>,
        (tensor, name): (&mut Tensor<S, f32, D>, String),
    ) -> Result<Option<Tensor<S, f32, D>>, Self::Err> {
        if tensor.shape().num_elements() == 0 {
            return Ok(None);
        }
        let Some(stored) = self.tensors.get(name.as_str()) else {
            return Err((name, "missing".into()));
        };
        let shape: Vec<usize> = tensor.shape().concrete().into();
        if stored.shape != shape {
            return Err((
                name,
                format!("shape {:?} in the file, {:?} in the model", stored.shape, shape),
            ));
        }
        tensor.copy_from(&stored.values);
        Ok(None)
    }
}

/// Overwrites every non-empty tensor of `model` from `tensors` (by name); on error returns the
/// tensor's name and the reason.
pub fn restore_tensors<M: TensorCollection<f32, D>, D: Device<f32>>(
    model: &mut M,
    tensors: &[NamedTensor],
) -> Result<(), (String, String)> {
    let by_name: HashMap<&str, &NamedTensor> =
        tensors.iter().map(|tensor| (tensor.name.as_str(), tensor)).collect();
    let mut visitor = Restore { tensors: &by_name };
    M::iter_tensors(&mut RecursiveWalker { m: (model, String::new()), f: &mut visitor })?;
    Ok(())
}

fn to_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|value| value.to_le_bytes()).collect()
}

fn format_error(path: &Path, reason: impl Into<String>) -> CheckpointError {
    CheckpointError::Format { path: path.to_path_buf(), reason: reason.into() }
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io { path: path.to_path_buf(), source }
}

/// Writes `contents` to `path` atomically (temporary file + rename in the same directory).
///
/// Refuses (and writes nothing) when a weight, a running statistic or an Adam moment is not
/// finite: a checkpoint on disk is always one that training can go on from. The metadata holds
/// a checksum of every tensor (`checksum`), which [`read_checkpoint`] verifies.
pub fn write_checkpoint(path: &Path, contents: &CheckpointContents) -> Result<(), CheckpointError> {
    let bytes = serialize(path, contents, true)?;
    write_bytes(path, &bytes)
}

/// FNV-1a (64 bits) over every tensor's key and little-endian bytes, in key order.
fn checksum<'a>(entries: impl Iterator<Item = (&'a str, &'a [u8])>) -> u64 {
    let mut sorted: Vec<(&str, &[u8])> = entries.collect();
    sorted.sort_by(|a, b| a.0.cmp(b.0));
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for (key, bytes) in sorted {
        for &byte in key.as_bytes().iter().chain([0u8].iter()).chain(bytes) {
            hash ^= u64::from(byte);
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    hash
}

fn first_non_finite(values: &[f32]) -> Option<(usize, f32)> {
    values.iter().position(|v| !v.is_finite()).map(|index| (index, values[index]))
}

/// The checkpoint's bytes; with `check_finite`, a non-finite value is refused.
fn serialize(
    path: &Path,
    contents: &CheckpointContents,
    check_finite: bool,
) -> Result<Vec<u8>, CheckpointError> {
    // === Tensors: model, then Adam's moments.
    let mut entries: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
    for tensor in &contents.tensors {
        entries.push((
            format!("model.{}", tensor.name),
            tensor.shape.clone(),
            to_bytes(&tensor.values),
        ));
    }
    for (name, moments) in &contents.adam.moments {
        let length = vec![moments.first.len()];
        entries.push((format!("adam_first.{name}"), length.clone(), to_bytes(&moments.first)));
        entries.push((format!("adam_second.{name}"), length, to_bytes(&moments.second)));
    }
    if check_finite {
        let model = contents.tensors.iter().map(|t| (format!("model.{}", t.name), &t.values));
        let moments = contents.adam.moments.iter().flat_map(|(name, m)| {
            [(format!("adam_first.{name}"), &m.first), (format!("adam_second.{name}"), &m.second)]
        });
        if let Some((name, (index, value))) = model
            .chain(moments)
            .find_map(|(name, values)| first_non_finite(values).map(|bad| (name, bad)))
        {
            return Err(CheckpointError::NonFinite {
                path: path.to_path_buf(),
                name,
                index,
                value,
            });
        }
    }
    let sum = checksum(entries.iter().map(|(name, _, bytes)| (name.as_str(), bytes.as_slice())));
    let views: Vec<(String, TensorView<'_>)> = entries
        .iter()
        .map(|(name, shape, bytes)| {
            let view = TensorView::new(SafeDtype::F32, shape.clone(), bytes)
                .expect("byte length matches the shape");
            (name.clone(), view)
        })
        .collect();

    // === Metadata.
    let json = |value: serde_json::Result<String>| value.expect("checkpoint metadata serializes");
    let metadata: HashMap<String, String> = [
        ("format".to_owned(), CHECKPOINT_FORMAT.to_owned()),
        ("config".to_owned(), json(serde_json::to_string(&contents.config))),
        ("adam_config".to_owned(), json(serde_json::to_string(&contents.adam.config))),
        ("adam_steps".to_owned(), contents.adam.steps.to_string()),
        ("step".to_owned(), contents.step.to_string()),
        ("mode".to_owned(), json(serde_json::to_string(&contents.mode))),
        ("rng".to_owned(), json(serde_json::to_string(&contents.rng))),
        ("checksum".to_owned(), format!("{sum:016x}")),
    ]
    .into_iter()
    .collect();
    ::safetensors::serialize(views, &Some(metadata))
        .map_err(|error| format_error(path, format!("serialization failed: {error}")))
}

/// The prefix of the temporary files that [`write_checkpoint`] writes beside `path`
/// (`NAME.tmp-PID`).
fn temporary_prefix(path: &Path) -> Option<std::ffi::OsString> {
    let mut prefix = path.file_name()?.to_os_string();
    prefix.push(".tmp-");
    Some(prefix)
}

/// Removes the temporary files that [`write_checkpoint`] left beside `path` when its process
/// was killed mid-write (best effort: a file that cannot be removed is left).
pub fn remove_stale_temporaries(path: &Path) {
    let (Some(prefix), Some(folder)) = (temporary_prefix(path), path.parent()) else {
        return;
    };
    let folder = if folder.as_os_str().is_empty() { Path::new(".") } else { folder };
    let prefix = prefix.to_string_lossy().into_owned();
    for entry in fs::read_dir(folder).into_iter().flatten().flatten() {
        if entry.file_name().to_string_lossy().starts_with(&prefix) {
            let _ = fs::remove_file(entry.path());
        }
    }
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename.
fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    let mut temporary_name =
        temporary_prefix(path).ok_or_else(|| format_error(path, "not a file path"))?;
    temporary_name.push(std::process::id().to_string());
    let temporary: PathBuf = path.with_file_name(temporary_name);
    {
        let mut file = std::fs::File::create(&temporary).map_err(io_error(&temporary))?;
        file.write_all(bytes).map_err(io_error(&temporary))?;
        file.sync_all().map_err(io_error(&temporary))?;
    }
    std::fs::rename(&temporary, path).map_err(|source| {
        let _ = std::fs::remove_file(&temporary);
        CheckpointError::Io { path: path.to_path_buf(), source }
    })
}

fn metadata_entry<'a>(
    path: &Path,
    metadata: &'a HashMap<String, String>,
    key: &str,
) -> Result<&'a str, CheckpointError> {
    metadata
        .get(key)
        .map(String::as_str)
        .ok_or_else(|| format_error(path, format!("metadata `{key}` is missing")))
}

fn parse_json<T: serde::de::DeserializeOwned>(
    path: &Path,
    key: &str,
    text: &str,
) -> Result<T, CheckpointError> {
    serde_json::from_str(text)
        .map_err(|error| format_error(path, format!("metadata `{key}`: {error}")))
}

fn parse_number(path: &Path, key: &str, text: &str) -> Result<u64, CheckpointError> {
    text.parse().map_err(|error| format_error(path, format!("metadata `{key}`: {error}")))
}

fn read_header(path: &Path, bytes: &[u8]) -> Result<HashMap<String, String>, CheckpointError> {
    let (_, metadata) = SafeTensors::read_metadata(bytes)
        .map_err(|error| format_error(path, format!("not a safetensors file: {error:?}")))?;
    let metadata = metadata.metadata().clone().ok_or_else(|| format_error(path, "no metadata"))?;
    let format = metadata_entry(path, &metadata, "format")?;
    if format != CHECKPOINT_FORMAT {
        return Err(format_error(
            path,
            format!("format `{format}`, expected `{CHECKPOINT_FORMAT}`"),
        ));
    }
    Ok(metadata)
}

/// Reads only the config of a checkpoint (to build a matching model).
pub fn read_checkpoint_config(path: &Path) -> Result<ModelConfig, CheckpointError> {
    let bytes = std::fs::read(path).map_err(io_error(path))?;
    let metadata = read_header(path, &bytes)?;
    parse_json(path, "config", metadata_entry(path, &metadata, "config")?)
}

/// Reads a whole checkpoint to the host.
pub fn read_checkpoint(path: &Path) -> Result<CheckpointContents, CheckpointError> {
    let bytes = std::fs::read(path).map_err(io_error(path))?;
    let metadata = read_header(path, &bytes)?;
    let config: ModelConfig =
        parse_json(path, "config", metadata_entry(path, &metadata, "config")?)?;
    let adam_config: AdamConfig =
        parse_json(path, "adam_config", metadata_entry(path, &metadata, "adam_config")?)?;
    let adam_steps =
        parse_number(path, "adam_steps", metadata_entry(path, &metadata, "adam_steps")?)?;
    let step = parse_number(path, "step", metadata_entry(path, &metadata, "step")?)?;
    let mode: Mode = parse_json(path, "mode", metadata_entry(path, &metadata, "mode")?)?;
    let rng: ChaCha8Rng = parse_json(path, "rng", metadata_entry(path, &metadata, "rng")?)?;

    let file = SafeTensors::deserialize(&bytes)
        .map_err(|error| format_error(path, format!("not a safetensors file: {error:?}")))?;
    let views = file.tensors();
    // A checkpoint of this format from before checksums has none; any other is verified.
    if let Some(stored) = metadata.get("checksum") {
        let computed = checksum(views.iter().map(|(key, view)| (key.as_str(), view.data())));
        if *stored != format!("{computed:016x}") {
            return Err(format_error(
                path,
                format!(
                    "checksum mismatch (stored {stored}, computed {computed:016x}): the file is corrupt"
                ),
            ));
        }
    }
    let mut tensors = Vec::new();
    let mut firsts: BTreeMap<String, Vec<f32>> = BTreeMap::new();
    let mut seconds: BTreeMap<String, Vec<f32>> = BTreeMap::new();
    for (key, view) in views {
        if view.dtype() != SafeDtype::F32 {
            return Err(CheckpointError::Tensor {
                path: path.to_path_buf(),
                name: key,
                reason: format!("dtype {:?}, expected F32", view.dtype()),
            });
        }
        let values: Vec<f32> = view
            .data()
            .chunks_exact(4)
            .map(|chunk| f32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]))
            .collect();
        if let Some((index, value)) = first_non_finite(&values) {
            return Err(CheckpointError::NonFinite {
                path: path.to_path_buf(),
                name: key,
                index,
                value,
            });
        }
        if let Some(name) = key.strip_prefix("model.") {
            tensors.push(NamedTensor {
                name: name.to_owned(),
                shape: view.shape().to_vec(),
                values,
            });
        } else if let Some(name) = key.strip_prefix("adam_first.") {
            firsts.insert(name.to_owned(), values);
        } else if let Some(name) = key.strip_prefix("adam_second.") {
            seconds.insert(name.to_owned(), values);
        } else {
            return Err(CheckpointError::Tensor {
                path: path.to_path_buf(),
                name: key,
                reason: "unknown key".into(),
            });
        }
    }
    let mut moments = BTreeMap::new();
    for (name, first) in firsts {
        let Some(second) = seconds.remove(&name) else {
            return Err(CheckpointError::Tensor {
                path: path.to_path_buf(),
                name: format!("adam_second.{name}"),
                reason: "missing".into(),
            });
        };
        if second.len() != first.len() {
            return Err(CheckpointError::Tensor {
                path: path.to_path_buf(),
                name: format!("adam_second.{name}"),
                reason: "length differs from the first moment".into(),
            });
        }
        moments.insert(name, Moments { first, second });
    }
    if let Some(name) = seconds.into_keys().next() {
        return Err(CheckpointError::Tensor {
            path: path.to_path_buf(),
            name: format!("adam_first.{name}"),
            reason: "missing".into(),
        });
    }
    let mut adam = Adam::new(adam_config);
    adam.steps = adam_steps;
    adam.moments = moments;
    Ok(CheckpointContents { config, adam, step, mode, rng, tensors })
}

struct CollectGradients<'a, D: Storage<f32>> {
    gradients: &'a Gradients<f32, D>,
    tensors: Vec<NamedTensor>,
}

impl<D: Device<f32>> TensorVisitor<f32, D> for CollectGradients<'_, D> {
    type Viewer = (ViewTensorRef, ViewTensorName);
    type Err = std::convert::Infallible;
    type E2 = f32;
    type D2 = D;

    fn visit<S: Shape>(
        &mut self,
        options: TensorOptions<S, f32, D>,
        (tensor, name): (&Tensor<S, f32, D>, String),
    ) -> Result<Option<Tensor<S, f32, D>>, Self::Err> {
        let length = tensor.shape().num_elements();
        if options.do_gradient_update && length > 0 {
            let mut values = vec![0.0; length];
            self.gradients.get(tensor).copy_into(&mut values);
            self.tensors.push(NamedTensor {
                name,
                shape: tensor.shape().concrete().into(),
                values,
            });
        }
        Ok(None)
    }
}

/// The gradients of every trainable, non-empty tensor of `model` (each must have one in
/// `gradients`), in visiting order; e.g. for gradient norms in a training log.
pub fn collect_gradients<M: TensorCollection<f32, D>, D: Device<f32>>(
    model: &M,
    gradients: &Gradients<f32, D>,
) -> Vec<NamedTensor> {
    let mut visitor = CollectGradients { gradients, tensors: Vec::new() };
    let result =
        M::iter_tensors(&mut RecursiveWalker { m: (model, String::new()), f: &mut visitor });
    if let Err(never) = result {
        match never {}
    }
    visitor.tensors
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ModelConfig, Preset, ShapeCodec, TrainingOptions, vae::DfdxVae};

    fn saved(name: &str) -> (PathBuf, CheckpointContents) {
        let dir =
            std::env::temp_dir().join(format!("limp-model-ckpt-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("checkpoint.safetensors");
        let model =
            DfdxVae::new(ModelConfig::preset(Preset::Small, 12), TrainingOptions::default())
                .unwrap();
        model.save_checkpoint(&path).unwrap();
        let contents = read_checkpoint(&path).unwrap();
        (path, contents)
    }

    #[test]
    fn non_finite_weights_are_never_written_nor_loaded() {
        let (path, mut contents) = saved("nan");
        let before = std::fs::read(&path).unwrap();
        contents.tensors[1].values[3] = f32::NAN;
        let error = write_checkpoint(&path, &contents).unwrap_err();
        assert!(
            matches!(&error, CheckpointError::NonFinite { index: 3, name, .. } if *name == format!("model.{}", contents.tensors[1].name)),
            "{error}"
        );
        assert_eq!(std::fs::read(&path).unwrap(), before, "the good checkpoint was replaced");
        // A file that holds one anyway (written without the check) is refused on load.
        let bytes = serialize(&path, &contents, false).unwrap();
        write_bytes(&path, &bytes).unwrap();
        let error = read_checkpoint(&path).unwrap_err();
        assert!(matches!(error, CheckpointError::NonFinite { index: 3, .. }), "{error}");
        assert!(error.to_string().contains(&path.display().to_string()), "{error}");
        // An infinite Adam moment too.
        let (path, mut contents) = saved("inf");
        let moments = contents.adam.moments.values_mut().next();
        if let Some(moments) = moments {
            moments.second[0] = f32::INFINITY;
            assert!(matches!(
                write_checkpoint(&path, &contents),
                Err(CheckpointError::NonFinite { .. })
            ));
        }
    }

    #[test]
    fn a_flipped_bit_fails_the_checksum() {
        let (path, _) = saved("flip");
        let mut bytes = std::fs::read(&path).unwrap();
        // The tensor data lie at the end of the file; flip one bit of the last weight.
        let last = bytes.len() - 2;
        bytes[last] ^= 0x04;
        std::fs::write(&path, &bytes).unwrap();
        let error = read_checkpoint(&path).unwrap_err().to_string();
        assert!(error.contains("checksum mismatch"), "{error}");
        bytes[last] ^= 0x04;
        std::fs::write(&path, &bytes).unwrap();
        assert!(read_checkpoint(&path).is_ok());
    }
}
