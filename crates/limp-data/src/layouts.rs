//! Layouts of the datasets users bring: each function scans a directory of mesh files and
//! returns the [`DatasetManifest`] that labels them (write it with [`DatasetManifest::write`]).
//!
//! - FAUST registrations: `tr_reg_000 ..= tr_reg_099`; subject (style) = id / 10, pose = id % 10,
//!   train 0–79, test 80–99.
//! - TOSCA: `<class><index>` (`cat0`, `cat10`, `david3`); style = class, pose = index.
//! - SCAPE: `mesh000 ..`; one subject (style `0`), pose = index.
//! - Any directory with a labels file: one line per shape, `file style pose [train|test]`.

use crate::io::is_mesh_file;
use crate::{DataError, DatasetManifest, ShapeEntry, Split};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How shapes without a standard split are divided between train and test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SplitRule {
    /// Every shape is a training shape.
    AllTrain,
    /// Shapes whose index (pose number) is at least this value are test shapes.
    TestFromIndex(u32),
    /// Every `k`-th index (`index % k == k − 1`) is a test shape.
    TestEvery(u32),
}

impl SplitRule {
    fn split(self, index: u32) -> Split {
        let test = match self {
            Self::AllTrain => false,
            Self::TestFromIndex(first) => index >= first,
            Self::TestEvery(period) => period > 0 && index % period == period - 1,
        };
        if test { Split::Test } else { Split::Train }
    }
}

/// Mesh files of `dir` (not recursive), sorted by name, each with its stem.
fn mesh_files(dir: &Path) -> Result<Vec<(String, PathBuf)>, DataError> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|error| DataError::io(dir, error))? {
        let path = entry.map_err(|error| DataError::io(dir, error))?.path();
        if path.is_file() && is_mesh_file(&path) {
            let stem =
                path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let name = path.file_name().expect("a file has a name").into();
            files.push((stem, name));
        }
    }
    files.sort();
    Ok(files)
}

/// Splits `stem` into a prefix and a trailing decimal number (`cat10` → `("cat", 10)`).
fn split_trailing_number(stem: &str) -> Option<(&str, u32)> {
    let digits = stem.len() - stem.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    if digits == 0 {
        return None;
    }
    let (prefix, number) = stem.split_at(stem.len() - digits);
    Some((prefix, number.parse().ok()?))
}

/// Builds a manifest from `(sort key, entry)` pairs, rejecting two files with one stem.
fn finish(
    dir: &Path,
    name: &str,
    mut entries: Vec<((String, u32), ShapeEntry)>,
    what: &str,
) -> Result<DatasetManifest, DataError> {
    if entries.is_empty() {
        return Err(DataError::EmptyDataset { path: dir.into(), what: what.into() });
    }
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    let manifest =
        DatasetManifest::new(name, entries.into_iter().map(|(_, entry)| entry).collect());
    manifest.check(dir)?;
    Ok(manifest)
}

/// Scans a FAUST registrations directory (`tr_reg_XXX.{ply,obj,off}`); other files are ignored.
pub fn scan_faust(dir: impl AsRef<Path>) -> Result<DatasetManifest, DataError> {
    let dir = dir.as_ref();
    let mut entries = Vec::new();
    for (stem, file) in mesh_files(dir)? {
        let Some(id) = stem.strip_prefix("tr_reg_").and_then(|digits| digits.parse::<u32>().ok())
        else {
            continue;
        };
        let entry = ShapeEntry {
            file,
            style: (id / 10).to_string(),
            pose: (id % 10).to_string(),
            split: if id < 80 { Split::Train } else { Split::Test },
        };
        entries.push(((String::new(), id), entry));
    }
    finish(dir, "faust", entries, "FAUST registrations tr_reg_XXX.{ply,obj,off}")
}

/// Scans a TOSCA directory: files `<class><index>`; style = class, pose = index.
pub fn scan_tosca(dir: impl AsRef<Path>, rule: SplitRule) -> Result<DatasetManifest, DataError> {
    let dir = dir.as_ref();
    let mut entries = Vec::new();
    for (stem, file) in mesh_files(dir)? {
        let Some((class, index)) = split_trailing_number(&stem) else { continue };
        if class.is_empty() || !class.chars().all(|c| c.is_ascii_alphabetic()) {
            continue;
        }
        let entry = ShapeEntry {
            file,
            style: class.into(),
            pose: index.to_string(),
            split: rule.split(index),
        };
        entries.push(((class.to_string(), index), entry));
    }
    finish(dir, "tosca", entries, "TOSCA shapes <class><index>.{ply,obj,off}")
}

/// Scans a SCAPE directory: files `meshNNN`; one subject (style `0`), pose = NNN.
pub fn scan_scape(dir: impl AsRef<Path>, rule: SplitRule) -> Result<DatasetManifest, DataError> {
    let dir = dir.as_ref();
    let mut entries = Vec::new();
    for (stem, file) in mesh_files(dir)? {
        let Some(index) = stem.strip_prefix("mesh").and_then(|digits| digits.parse::<u32>().ok())
        else {
            continue;
        };
        let entry = ShapeEntry {
            file,
            style: "0".into(),
            pose: index.to_string(),
            split: rule.split(index),
        };
        entries.push(((String::new(), index), entry));
    }
    finish(dir, "scape", entries, "SCAPE shapes meshNNN.{ply,obj,off}")
}

/// Reads a labels file naming the shapes of `dir`: one shape per line, `file style pose
/// [split]` separated by whitespace or commas, `#` starts a comment, split defaults to train.
/// Every named file must exist in `dir`; the manifest keeps the file's order.
pub fn scan_labeled(
    dir: impl AsRef<Path>,
    labels_file: impl AsRef<Path>,
    name: &str,
) -> Result<DatasetManifest, DataError> {
    let dir = dir.as_ref();
    let labels_file = labels_file.as_ref();
    let text =
        std::fs::read_to_string(labels_file).map_err(|error| DataError::io(labels_file, error))?;
    let mut entries = Vec::new();
    let mut seen = BTreeMap::new();
    for (index, line) in text.lines().enumerate() {
        let bad = |message: String| DataError::LabelsLine {
            path: labels_file.into(),
            line: index + 1,
            message,
        };
        let content = line.split('#').next().unwrap_or("");
        let fields: Vec<&str> = content
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        if fields.is_empty() {
            continue;
        }
        if !(3..=4).contains(&fields.len()) {
            return Err(bad(format!(
                "expected `file style pose [split]`, found {} fields",
                fields.len()
            )));
        }
        let split = match fields.get(3) {
            None | Some(&"train") => Split::Train,
            Some(&"test") => Split::Test,
            Some(other) => {
                return Err(bad(format!("split `{other}` is neither `train` nor `test`")));
            }
        };
        let file = PathBuf::from(fields[0]);
        if !is_mesh_file(&file) {
            return Err(bad(format!("`{}` is not an .obj, .off or .ply file", fields[0])));
        }
        if !dir.join(&file).is_file() {
            return Err(bad(format!("`{}` does not exist in {}", fields[0], dir.display())));
        }
        if let Some(first) = seen.insert(file.clone(), index + 1) {
            return Err(bad(format!("`{}` is already labelled on line {first}", fields[0])));
        }
        entries.push((
            (String::new(), entries.len() as u32),
            ShapeEntry { file, style: fields[1].into(), pose: fields[2].into(), split },
        ));
    }
    finish(dir, name, entries, "labelled shapes")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn touch(dir: &Path, names: &[&str]) {
        for name in names {
            std::fs::write(dir.join(name), "OFF\n0 0 0\n").unwrap();
        }
    }

    #[test]
    fn faust_labels_follow_the_registration_ids() {
        let dir = tempfile::tempdir().unwrap();
        touch(
            dir.path(),
            &["tr_reg_000.ply", "tr_reg_079.ply", "tr_reg_080.ply", "tr_reg_093.ply", "notes.txt"],
        );
        touch(dir.path(), &["tr_scan_000.ply"]);
        let manifest = scan_faust(dir.path()).unwrap();
        let labels: Vec<(String, String, Split)> =
            manifest.shapes.iter().map(|s| (s.style.clone(), s.pose.clone(), s.split)).collect();
        assert_eq!(
            labels,
            vec![
                ("0".into(), "0".into(), Split::Train),
                ("7".into(), "9".into(), Split::Train),
                ("8".into(), "0".into(), Split::Test),
                ("9".into(), "3".into(), Split::Test),
            ]
        );
        touch(dir.path(), &["tr_reg_000.obj"]);
        assert!(matches!(scan_faust(dir.path()), Err(DataError::DuplicateShape { .. })));
        let empty = tempfile::tempdir().unwrap();
        assert!(matches!(scan_faust(empty.path()), Err(DataError::EmptyDataset { .. })));
    }

    #[test]
    fn tosca_uses_class_as_style_and_sorts_numerically() {
        let dir = tempfile::tempdir().unwrap();
        touch(dir.path(), &["cat10.off", "cat2.off", "david0.off", "wolf1.obj", "readme.off"]);
        let manifest = scan_tosca(dir.path(), SplitRule::TestFromIndex(10)).unwrap();
        let names: Vec<String> = manifest.shapes.iter().map(|s| s.name()).collect();
        assert_eq!(names, ["cat2", "cat10", "david0", "wolf1"]);
        assert_eq!(manifest.shapes[1].style, "cat");
        assert_eq!(manifest.shapes[1].pose, "10");
        assert_eq!(manifest.indices_of(Split::Test), vec![1]);
    }

    #[test]
    fn scape_is_one_subject() {
        let dir = tempfile::tempdir().unwrap();
        touch(dir.path(), &["mesh000.ply", "mesh001.ply", "mesh002.ply", "mesh003.ply"]);
        let manifest = scan_scape(dir.path(), SplitRule::TestEvery(2)).unwrap();
        assert!(manifest.shapes.iter().all(|s| s.style == "0"));
        assert_eq!(manifest.shapes[3].pose, "3");
        assert_eq!(manifest.indices_of(Split::Test), vec![1, 3]);
    }

    #[test]
    fn labels_file_errors_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        touch(dir.path(), &["a.ply", "b.obj"]);
        let labels = dir.path().join("labels.txt");
        std::fs::write(
            &labels,
            "# file style pose split\na.ply, tall, walk\nb.obj short run test\n",
        )
        .unwrap();
        let manifest = scan_labeled(dir.path(), &labels, "mine").unwrap();
        assert_eq!(manifest.shapes[0].style, "tall");
        assert_eq!(manifest.shapes[1].split, Split::Test);
        for (text, line) in [
            ("a.ply tall\n", 1),
            ("a.ply s p train\n\nc.ply s p\n", 3),
            ("a.ply s p validation\n", 1),
            ("a.ply s p\na.ply t q\n", 2),
        ] {
            std::fs::write(&labels, text).unwrap();
            let error = scan_labeled(dir.path(), &labels, "mine").unwrap_err();
            assert!(
                matches!(error, DataError::LabelsLine { line: l, .. } if l == line),
                "{text}: {error}"
            );
        }
    }
}
