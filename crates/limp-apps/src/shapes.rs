//! Shapes named on a command line: a mesh file, or the name of a shape of the run's dataset;
//! and the codes of a dataset's training shapes (the statistics of sampling and completion).

use std::path::Path;

use limp_data::{DatasetManifest, Split};
use limp_model::ShapeCodec;

use crate::error::AppError;

/// A shape and its name.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedShape {
    /// The dataset name, or the file stem.
    pub name: String,
    /// The vertex positions.
    pub positions: Vec<[f64; 3]>,
}

/// Reads `spec`: a mesh file (OBJ, PLY, OFF) when such a file exists, otherwise the name of a
/// shape in `dataset_dir`'s `dataset.toml` (its file stem, e.g. `style000_pose001`).
pub fn load_shape(spec: &str, dataset_dir: Option<&Path>) -> Result<NamedShape, AppError> {
    let path = Path::new(spec);
    if path.is_file() {
        let mesh = limp_mesh::read_mesh(path)?;
        let name =
            path.file_stem().map_or_else(|| spec.to_string(), |s| s.to_string_lossy().into());
        return Ok(NamedShape { name, positions: mesh.positions });
    }
    let Some(dir) = dataset_dir else {
        return Err(AppError::Invalid {
            what: "shape",
            reason: format!(
                "`{spec}` is not a file, and the run records no dataset to look the name up in"
            ),
        });
    };
    let manifest = DatasetManifest::read(dir)?;
    let entry = manifest.shapes.iter().find(|entry| entry.name() == spec).ok_or_else(|| {
        AppError::Invalid {
            what: "shape",
            reason: format!(
                "`{spec}` is neither a file nor a shape of {} ({} shapes, e.g. `{}`)",
                dir.join(limp_data::MANIFEST_FILE_NAME).display(),
                manifest.shapes.len(),
                manifest.shapes.first().map(|e| e.name()).unwrap_or_default()
            ),
        }
    })?;
    let mesh = limp_data::read_shape(&dir.join(&entry.file), false)?;
    Ok(NamedShape { name: entry.name(), positions: mesh.positions })
}

/// The shapes of one split of a dataset (every shape for `None`), in manifest order.
pub fn dataset_shapes(dir: &Path, split: Option<Split>) -> Result<Vec<NamedShape>, AppError> {
    let manifest = DatasetManifest::read(dir)?;
    let mut shapes = Vec::new();
    for entry in &manifest.shapes {
        if split.is_some_and(|s| s != entry.split) {
            continue;
        }
        let mesh = limp_data::read_shape(&dir.join(&entry.file), false)?;
        shapes.push(NamedShape { name: entry.name(), positions: mesh.positions });
    }
    if shapes.is_empty() {
        return Err(AppError::Invalid {
            what: "dataset",
            reason: format!("{}: no shapes in the requested split", dir.display()),
        });
    }
    Ok(shapes)
}

/// The codes of the training shapes of `dir` (encoded in batches of 16).
pub fn training_codes(
    model: &mut dyn ShapeCodec,
    dir: &Path,
) -> Result<Vec<(String, Vec<f32>)>, AppError> {
    let shapes = dataset_shapes(dir, Some(Split::Train))?;
    let mut codes = Vec::with_capacity(shapes.len());
    for chunk in shapes.chunks(16) {
        let positions: Vec<&[[f64; 3]]> = chunk.iter().map(|s| s.positions.as_slice()).collect();
        let encoded = model.encode_shapes(&positions)?;
        codes.extend(chunk.iter().map(|s| s.name.clone()).zip(encoded));
    }
    Ok(codes)
}
