//! The dataset manifest `dataset.toml`: the dataset's name and one entry per shape (file, style
//! label, pose label, split).
//!
//! ```toml
//! version = 1
//! name = "faust"
//!
//! [[shapes]]
//! file = "tr_reg_000.ply"
//! style = "0"
//! pose = "0"
//! split = "train"
//! ```

use crate::DataError;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// The file name of the manifest inside a dataset directory.
pub const MANIFEST_FILE_NAME: &str = "dataset.toml";

/// The manifest format version this crate writes and reads.
pub const MANIFEST_VERSION: u32 = 1;

/// Which part of the dataset a shape belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Used for training.
    Train,
    /// Held out for evaluation.
    Test,
}

/// One shape of a dataset.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShapeEntry {
    /// The mesh file, relative to the dataset directory (OBJ, PLY or OFF).
    pub file: PathBuf,
    /// The style label: shapes with equal style labels are (near-)isometric to each other.
    pub style: String,
    /// The pose label.
    pub pose: String,
    /// Train or test.
    pub split: Split,
}

impl ShapeEntry {
    /// The shape's name: its file stem (`tr_reg_000` for `tr_reg_000.ply`).
    pub fn name(&self) -> String {
        self.file.file_stem().map(|stem| stem.to_string_lossy().into_owned()).unwrap_or_default()
    }
}

/// The content of `dataset.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetManifest {
    /// Manifest format version ([`MANIFEST_VERSION`]).
    #[serde(default = "current_version")]
    pub version: u32,
    /// The dataset's name.
    pub name: String,
    /// The shapes' up axis: 0 = x, 1 = y (FAUST, SCAPE), 2 = z (the procedural family);
    /// absent when unknown. Training augments by rotations about it and figures draw it up.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up_axis: Option<usize>,
    /// Where the shapes come from: `procedural`, or the `--layout` of `limp prepare --from`
    /// (`faust`, `tosca`, `scape`, `generic`); absent for a hand-written manifest. `limp
    /// train` picks the training recipe of the layout when it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<String>,
    /// The target distance matrices training compares its decodings with
    /// ([`TargetSpec`](crate::TargetSpec)); the default when absent.
    #[serde(default)]
    pub targets: crate::TargetSpec,
    /// The shapes, in the order that defines shape indices.
    pub shapes: Vec<ShapeEntry>,
}

fn current_version() -> u32 {
    MANIFEST_VERSION
}

impl DatasetManifest {
    /// A manifest of the current version.
    pub fn new(name: impl Into<String>, shapes: Vec<ShapeEntry>) -> Self {
        Self {
            version: MANIFEST_VERSION,
            name: name.into(),
            up_axis: None,
            layout: None,
            targets: crate::TargetSpec::default(),
            shapes,
        }
    }

    /// Parses a manifest from TOML text; `path` only names the source in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, DataError> {
        let manifest: Self = toml::from_str(text).map_err(|error| DataError::Manifest {
            path: path.into(),
            message: error.to_string(),
        })?;
        if manifest.version != MANIFEST_VERSION {
            return Err(DataError::Manifest {
                path: path.into(),
                message: format!(
                    "manifest version {} is not supported (this build reads version {MANIFEST_VERSION})",
                    manifest.version
                ),
            });
        }
        manifest.check(path)?;
        Ok(manifest)
    }

    /// The manifest as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a manifest of strings and paths always serializes to TOML")
    }

    /// Reads `dir/dataset.toml`.
    pub fn read(dir: impl AsRef<Path>) -> Result<Self, DataError> {
        let path = dir.as_ref().join(MANIFEST_FILE_NAME);
        let text = std::fs::read_to_string(&path).map_err(|error| DataError::io(&path, error))?;
        Self::from_toml(&text, &path)
    }

    /// Writes `dir/dataset.toml` (creating `dir` if needed) and returns the file's path.
    pub fn write(&self, dir: impl AsRef<Path>) -> Result<PathBuf, DataError> {
        let dir = dir.as_ref();
        std::fs::create_dir_all(dir).map_err(|error| DataError::io(dir, error))?;
        let path = dir.join(MANIFEST_FILE_NAME);
        let text = self.to_toml();
        limp_mesh::write_atomic(&path, |file| std::io::Write::write_all(file, text.as_bytes()))
            .map_err(|error| DataError::io(&path, error))?;
        Ok(path)
    }

    /// Indices of the shapes of one split, in manifest order.
    pub fn indices_of(&self, split: Split) -> Vec<usize> {
        (0..self.shapes.len()).filter(|&index| self.shapes[index].split == split).collect()
    }

    /// The metric of the dataset's targets.
    pub fn target_metric(&self) -> crate::HeatGeodesicDistances {
        self.targets.metric_computer()
    }

    /// The same manifest with its layout set.
    pub fn with_layout(mut self, layout: Option<String>) -> Self {
        self.layout = layout;
        self
    }

    /// The same manifest with its up axis set.
    pub fn with_up_axis(mut self, up_axis: Option<usize>) -> Self {
        self.up_axis = up_axis;
        self
    }

    /// Checks that the manifest is not empty, that no two entries share a shape name and that
    /// the up axis, when given, is 0, 1 or 2.
    pub fn check(&self, path: &Path) -> Result<(), DataError> {
        if let Some(axis) = self.up_axis.filter(|&axis| axis > 2) {
            return Err(DataError::Manifest {
                path: path.into(),
                message: format!("up_axis = {axis}: must be 0 (x), 1 (y) or 2 (z)"),
            });
        }
        self.targets.check(path)?;
        if self.shapes.is_empty() {
            return Err(DataError::EmptyDataset { path: path.into(), what: "[[shapes]]".into() });
        }
        let mut names = HashSet::new();
        for shape in &self.shapes {
            let name = shape.name();
            if !names.insert(name.clone()) {
                return Err(DataError::DuplicateShape { path: path.into(), name });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(file: &str, style: &str, pose: &str, split: Split) -> ShapeEntry {
        ShapeEntry { file: file.into(), style: style.into(), pose: pose.into(), split }
    }

    #[test]
    fn toml_round_trip_keeps_every_field() {
        let manifest = DatasetManifest::new(
            "tiny",
            vec![entry("a.ply", "s0", "p0", Split::Train), entry("b.obj", "s1", "p3", Split::Test)],
        );
        let text = manifest.to_toml();
        let back = DatasetManifest::from_toml(&text, Path::new("dataset.toml")).unwrap();
        assert_eq!(back, manifest);
        assert_eq!(back.indices_of(Split::Test), vec![1]);
        assert_eq!(back.shapes[1].name(), "b");
    }

    #[test]
    fn up_axis_is_optional_kept_and_checked() {
        let shapes = vec![entry("a.ply", "s0", "p0", Split::Train)];
        let plain = DatasetManifest::new("x", shapes.clone());
        assert!(!plain.to_toml().contains("up_axis"));
        let read = DatasetManifest::from_toml(&plain.to_toml(), Path::new("m")).unwrap();
        assert_eq!(read.up_axis, None);
        let faust = DatasetManifest::new("x", shapes).with_up_axis(Some(1));
        let back = DatasetManifest::from_toml(&faust.to_toml(), Path::new("m")).unwrap();
        assert_eq!(back.up_axis, Some(1));
        let laid_out = back.with_layout(Some("faust".into()));
        let again = DatasetManifest::from_toml(&laid_out.to_toml(), Path::new("m")).unwrap();
        assert_eq!(again.layout.as_deref(), Some("faust"));
        assert_eq!(again, laid_out);
        let bad = laid_out.with_up_axis(Some(3)).to_toml();
        let error = DatasetManifest::from_toml(&bad, Path::new("here/dataset.toml")).unwrap_err();
        let message = error.to_string();
        assert!(message.contains("here/dataset.toml") && message.contains("up_axis"), "{message}");
    }

    #[test]
    fn missing_field_names_the_file_and_line() {
        let text = "name = \"x\"\n[[shapes]]\nfile = \"a.ply\"\nstyle = \"0\"\nsplit = \"train\"\n";
        let error = DatasetManifest::from_toml(text, Path::new("here/dataset.toml")).unwrap_err();
        let message = error.to_string();
        assert!(message.contains("here/dataset.toml"), "{message}");
        assert!(message.contains("pose"), "{message}");
    }

    #[test]
    fn unknown_split_and_duplicates_and_future_versions_are_rejected() {
        let bad_split = "name = \"x\"\n[[shapes]]\nfile = \"a.ply\"\nstyle = \"0\"\npose = \"0\"\nsplit = \"val\"\n";
        assert!(DatasetManifest::from_toml(bad_split, Path::new("m")).is_err());
        let duplicate = DatasetManifest::new(
            "x",
            vec![entry("a.ply", "0", "0", Split::Train), entry("a.obj", "0", "1", Split::Train)],
        );
        let error = DatasetManifest::from_toml(&duplicate.to_toml(), Path::new("m")).unwrap_err();
        assert!(matches!(error, DataError::DuplicateShape { ref name, .. } if name == "a"));
        let mut future = DatasetManifest::new("x", vec![entry("a.ply", "0", "0", Split::Train)]);
        future.version = MANIFEST_VERSION + 1;
        assert!(DatasetManifest::from_toml(&future.to_toml(), Path::new("m")).is_err());
        let empty = "name = \"x\"\nshapes = []\n";
        assert!(matches!(
            DatasetManifest::from_toml(empty, Path::new("m")),
            Err(DataError::EmptyDataset { .. })
        ));
    }
}
