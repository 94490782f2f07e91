//! From a dataset directory (`dataset.toml` + meshes) to a [`TrainingSet`]: the meshes of one
//! split and their geodesic target matrices, read from the dataset's cache or computed by the
//! heat method and stored there.

use crate::trainer::{TrainError, TrainingSet, TrainingShape};
use limp_data::{Dataset, LoadOptions, Split};
use std::path::Path;

/// What [`load_training_set`] did, for the caller to report.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadReport {
    /// Shapes of the split.
    pub shapes: usize,
    /// Vertices per shape.
    pub vertices: usize,
    /// Target matrices read from the cache.
    pub cached: usize,
    /// Target matrices computed (and stored in the cache).
    pub computed: usize,
}

/// Loads the shapes of `split` from the dataset in `dir`, with their target matrices (the
/// metric `dataset.toml` records: by default all-pairs heat geodesics, symmetrized, robust,
/// t = h²), read from the dataset's cache or computed there.
///
/// Every shape must share the first shape's faces: the decoder's outputs are meshed with them.
pub fn load_training_set(
    dir: &Path,
    split: Split,
) -> Result<(TrainingSet, LoadReport), TrainError> {
    let (set, report) = load_shapes(dir, Some(split))?;
    if set.shapes.len() < 2 {
        return Err(TrainError::Data {
            message: format!(
                "{}: the {split:?} split has {} shape(s); training needs at least 2",
                dir.join(limp_data::MANIFEST_FILE_NAME).display(),
                set.shapes.len()
            ),
        });
    }
    Ok((set, report))
}

/// Loads the shapes of `split` (every shape when `None`) with their geodesic targets, as
/// [`load_training_set`] does, without asking for at least two shapes.
pub fn load_shapes(
    dir: &Path,
    split: Option<Split>,
) -> Result<(TrainingSet, LoadReport), TrainError> {
    let data_error = |source| TrainError::Dataset { source };
    let dataset =
        Dataset::load(dir, &LoadOptions { require_shared_faces: true, ..LoadOptions::default() })
            .map_err(data_error)?;
    let indices = match split {
        Some(split) => dataset.indices_of(split),
        None => (0..dataset.manifest.shapes.len()).collect(),
    };
    if indices.is_empty() {
        return Err(TrainError::Data {
            message: format!(
                "{}: no shapes{}",
                dir.join(limp_data::MANIFEST_FILE_NAME).display(),
                split.map_or(String::new(), |s| format!(" in the {s:?} split"))
            ),
        });
    }
    let (targets, counts) = dataset.targets(&indices).map_err(data_error)?;
    let report = LoadReport {
        shapes: indices.len(),
        vertices: dataset.num_vertices(),
        cached: counts.cached,
        computed: counts.computed,
    };
    let shapes = indices
        .iter()
        .zip(targets)
        .map(|(&index, target)| {
            let entry = &dataset.manifest.shapes[index];
            TrainingShape {
                name: entry.name(),
                style: entry.style.clone(),
                pose: entry.pose.clone(),
                positions: dataset.meshes[index].positions.clone(),
                geodesic: target.values.to_f32(),
            }
        })
        .collect();
    let faces = dataset.meshes[indices[0]].faces.clone();
    Ok((TrainingSet { faces, shapes, up_axis: dataset.manifest.up_axis }, report))
}
