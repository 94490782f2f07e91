//! The error type of the loss terms.

/// What can go wrong when a loss term is evaluated on a decoded shape or on data.
///
/// Every variant names what was wrong and where, so that a trainer can count and log the
/// skipped terms. Contract violations of our own callers (for example a gradient buffer of the
/// wrong length handed to a metric) panic instead.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LossError {
    /// A decoded vertex has a NaN or infinite coordinate.
    #[error("decoded vertex {vertex} has a non-finite coordinate")]
    NonFinitePosition {
        /// Index of the offending vertex.
        vertex: usize,
    },
    /// A dense target matrix does not hold `num_vertices²` entries.
    #[error(
        "target matrix has {found} entries, expected {expected} ({num_vertices} x {num_vertices})"
    )]
    TargetSize {
        /// `num_vertices²`.
        expected: usize,
        /// Length of the buffer that was given.
        found: usize,
        /// The vertex count the matrix was declared with.
        num_vertices: usize,
    },
    /// A target and the decoded shape (or two targets) disagree on the number of vertices.
    #[error("target has {target} vertices but the decoded shape has {decoded}")]
    VertexCount {
        /// Vertices of the target.
        target: usize,
        /// Vertices of the decoded shape (or of the other target).
        decoded: usize,
    },
    /// An interpolation weight outside `[0, 1]` (or NaN).
    #[error("interpolation weight alpha = {alpha} is outside [0, 1]")]
    InvalidAlpha {
        /// The weight that was given.
        alpha: f64,
    },
    /// An option of a term or metric is out of its domain.
    #[error("option `{name}` is invalid: {reason}")]
    InvalidOption {
        /// The option's field name.
        name: &'static str,
        /// Why the value was refused.
        reason: String,
    },
    /// The metric produced a non-finite distance (for example on a self-intersecting or
    /// collapsed decoded surface).
    #[error(
        "metric `{metric}` gave a non-finite distance from vertex {source_vertex} to vertex {vertex}"
    )]
    NonFiniteDistance {
        /// Name of the metric.
        metric: &'static str,
        /// Row (source vertex) of the distance.
        source_vertex: usize,
        /// Column of the distance.
        vertex: usize,
    },
    /// The value or the gradient of a term came out non-finite (a non-finite target entry,
    /// or an overflow); the term must be skipped.
    #[error("term `{term}` is not finite on this shape (value {value})")]
    NonFiniteResult {
        /// Name of the term.
        term: &'static str,
        /// The value that was computed (possibly NaN).
        value: f64,
    },
    /// The heat method refused the connectivity, the options or the decoded geometry (a
    /// degenerate face, a failed factorization, a non-finite result, …).
    #[error("heat geodesics failed: {0}")]
    Geodesic(#[from] heat_geodesics::HeatError),
    /// A metric implemented outside this crate failed.
    #[error("metric `{metric}` failed: {message}")]
    Metric {
        /// Name of the metric.
        metric: &'static str,
        /// Its own description of the failure.
        message: String,
    },
}
