//! The error type of the applications.

use std::path::PathBuf;

/// Why an application could not run. Everything that comes from user data (shapes, codes,
/// files, options) ends here rather than in a panic.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AppError {
    /// The model refused an input or failed (its message names the input).
    #[error(transparent)]
    Model(#[from] limp_model::ModelError),
    /// A buffer has the wrong length.
    #[error("{what}: expected {expected} entries, found {found}")]
    WrongLength {
        /// What the buffer is.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A value is NaN or infinite.
    #[error("{what}: entry {index} is not finite")]
    NonFinite {
        /// What the buffer is.
        what: &'static str,
        /// Index of the first bad entry (a vertex, a code coordinate, ...).
        index: usize,
    },
    /// An option or an input is outside its domain.
    #[error("{what}: {reason}")]
    Invalid {
        /// The option or input.
        what: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Heat-method geodesics failed on a shape.
    #[error("geodesic distances of {shape}: {source}")]
    Geodesics {
        /// Which shape (an input or a decoding).
        shape: String,
        /// The solver's error.
        source: heat_geodesics::HeatError,
    },
    /// A codes file could not be read or parsed.
    #[error("{path}: {reason}")]
    CodesFile {
        /// The file.
        path: PathBuf,
        /// What is wrong (the line or field where known).
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A mesh could not be read or written (the error names the file).
    #[error(transparent)]
    Mesh(#[from] limp_mesh::MeshError),
    /// A preview could not be rendered or saved (the error names the file).
    #[error(transparent)]
    Render(#[from] limp_render::RenderError),
    /// A dataset could not be read.
    #[error("dataset: {message}")]
    Data {
        /// The data crate's message (naming the file).
        message: String,
    },
}

impl From<limp_data::DataError> for AppError {
    fn from(error: limp_data::DataError) -> Self {
        AppError::Data { message: error.to_string() }
    }
}

/// The first non-finite entry of a buffer, as an error.
pub(crate) fn check_finite(
    what: &'static str,
    values: impl IntoIterator<Item = f64>,
) -> Result<(), AppError> {
    match values.into_iter().position(|value| !value.is_finite()) {
        Some(index) => Err(AppError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// Checks a point set: finite coordinates (the index reported is the vertex).
pub(crate) fn check_points(what: &'static str, points: &[[f64; 3]]) -> Result<(), AppError> {
    match points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        Some(index) => Err(AppError::NonFinite { what, index }),
        None => Ok(()),
    }
}
