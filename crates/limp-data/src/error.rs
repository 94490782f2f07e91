//! The error type of this crate: every variant names the file, line, shape or index at fault.
//!
//! Every message is complete — it holds its cause's text — and no variant returns a `source()`,
//! as in `limp-mesh`: printing the chain of causes (anyhow's `{:#}`) then shows each cause once.

use std::path::PathBuf;

/// Everything that can go wrong while reading, scanning, caching or generating a dataset.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// A file or directory could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating-system error.
        error: std::io::Error,
    },
    /// `dataset.toml` (or another TOML file) does not parse or misses a field.
    #[error("{path}: {message}")]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// What the parser said, with its line and column.
        message: String,
    },
    /// A labels file has a malformed line.
    #[error("{path}:{line}: {message}")]
    LabelsLine {
        /// The labels file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong with the line.
        message: String,
    },
    /// A mesh file could not be read, written or validated (the message names the file and
    /// the line, byte, face or vertex at fault).
    #[error("{error}")]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// The error of `limp-mesh`.
        error: limp_mesh::MeshError,
    },
    /// A shape has a different vertex count from the first shape of the dataset.
    #[error(
        "{path}: {found} vertices, but {reference} has {expected} (shapes of a dataset are in vertex correspondence)"
    )]
    VertexCountMismatch {
        /// The offending mesh file.
        path: PathBuf,
        /// Its vertex count.
        found: usize,
        /// The first shape of the dataset, which sets the count.
        reference: PathBuf,
        /// The vertex count of `reference`.
        expected: usize,
    },
    /// A shape's faces differ from the first shape's while shared faces are required.
    #[error(
        "{}: face {face} is {found:?}, but face {face} of {} is {expected:?} (shared connectivity is required)",
        .path.display(), .reference.display()
    )]
    FacesMismatch {
        /// The offending mesh file.
        path: PathBuf,
        /// The first differing face index.
        face: usize,
        /// That face in the offending file.
        found: [u32; 3],
        /// The first shape of the dataset.
        reference: PathBuf,
        /// That face in `reference`.
        expected: [u32; 3],
    },
    /// A shape has another face count than the first shape while shared faces are required.
    #[error(
        "{}: {found} faces, but {} has {expected} (shared connectivity is required)",
        .path.display(), .reference.display()
    )]
    FaceCountMismatch {
        /// The offending mesh file.
        path: PathBuf,
        /// Its face count.
        found: usize,
        /// The first shape of the dataset.
        reference: PathBuf,
        /// The face count of `reference`.
        expected: usize,
    },
    /// Two entries of a dataset point at the same shape name.
    #[error("{path}: shape `{name}` appears twice in the dataset")]
    DuplicateShape {
        /// The directory or manifest where the duplicate was found.
        path: PathBuf,
        /// The duplicated shape name (file stem).
        name: String,
    },
    /// A dataset (or a scanned directory) holds no shape.
    #[error("{path}: no shape found ({what})")]
    EmptyDataset {
        /// The directory or manifest.
        path: PathBuf,
        /// What was looked for.
        what: String,
    },
    /// A metric computer produced a matrix of the wrong size or with a non-finite entry.
    #[error("target matrix `{metric}` of {path}: {message}")]
    BadTargetMatrix {
        /// The shape whose matrix is bad.
        path: PathBuf,
        /// The metric's name.
        metric: String,
        /// What is wrong (size, or the first non-finite entry's row and column).
        message: String,
    },
    /// A metric computer failed on a shape (for instance a degenerate mesh for the heat method).
    #[error("target matrix `{metric}` of {path}: {message}")]
    MetricFailed {
        /// The shape.
        path: PathBuf,
        /// The metric's name.
        metric: String,
        /// The computer's own error, as text.
        message: String,
    },
    /// A pair sampler was asked for a kind of pair that its shapes cannot form.
    #[error("no {kind} pair exists among the {num_shapes} shapes of this sampler")]
    NoSuchPair {
        /// The requested kind, in words.
        kind: &'static str,
        /// How many shapes the sampler draws from.
        num_shapes: usize,
    },
    /// Options are outside their documented range.
    #[error("invalid option `{option}`: {message}")]
    InvalidOption {
        /// The option's name.
        option: &'static str,
        /// Why it is invalid.
        message: String,
    },
    /// The procedural template could not be built as a closed genus-0 manifold.
    #[error("procedural template: {message}")]
    Template {
        /// What failed, with the offending vertex, edge or count.
        message: String,
    },
}

impl DataError {
    /// Wraps an I/O error with the path it concerns.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), error: source }
    }
}
