//! limp-losses: the metric-preservation losses of LIMP on plain buffers, each with its exact
//! gradient with respect to the decoded vertex positions.
//!
//! This is based on: L. Cosmo, A. Norelli, O. Halimi, R. Kimmel, E. Rodolà, "LIMP: Learning
//! Latent Shape Representations with Metric Preservation Priors", ECCV 2020, §3 (Eqs. (2)–(6)),
//! and the authors' released FAUST training code where the paper leaves a choice open.
//!
//! A decoded shape is an `n × 3` buffer of `f64` positions in the vertex order of the data; the
//! losses compare **distance matrices** of decoded shapes with target matrices precomputed on
//! the data, through a [`Metric`] (Euclidean, local Euclidean, geodesic) and an [`ErrorForm`]
//! (relative, absolute, absolute on squared distances). The crate knows nothing of tensors:
//! values and `∂loss/∂positions` go back to the trainer as plain `Vec`s.
//!
//! # Principal types
//! - [`Metric`]: distances of a point set (rows of the matrix, all or a subset) and their VJP.
//!   [`EuclideanMetric`] (all pairs), [`LocalEuclideanMetric`] (pairs closer than 10 % of the
//!   largest *target* geodesic distance, [`LocalMask`]).
//! - [`DistanceTarget`] / [`Target`]: data matrices (dense `f64`/`f32`, or Euclidean computed on
//!   the fly from the data positions), and the convex combination `(1−α)A + αB` of two.
//! - The terms: [`reconstruction`] (Eq. 2), [`interpolation_geodesic`] and
//!   [`interpolation_local_euclidean`] (Eq. 3), [`disent_intrinsic`] (Eq. 5),
//!   [`disent_extrinsic`] (Eq. 6); all built on [`metric_preservation`]. Each returns a
//!   [`TermOutput`]: value, gradient, pair and row counts.
//! - [`LossEvaluator`]: the trainer's entry point. A batch of [`DecodedShape`]s, each with its
//!   [`TermRequest`] (term + targets + α) in; per-term [`TermSummary`]s, the weighted total and
//!   one gradient buffer per shape out ([`BatchLoss`]); shapes in parallel (rayon). A term that
//!   fails on a degenerate shape is skipped and listed, never a NaN.
//!
//! # Example
//! ```
//! use limp_losses::{DistanceTarget, ShapeTargets, TermOptions, reconstruction};
//!
//! // An octahedron (the data shape) and a slightly stretched decoding of it.
//! let data = vec![
//!     [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
//!     [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0],
//! ];
//! let decoded: Vec<[f64; 3]> = data.iter().map(|p| [1.1 * p[0], p[1], p[2]]).collect();
//! // Precomputed on the data; the Euclidean matrix can be computed on the fly.
//! let geodesic = vec![0.0; 36];
//! let targets = ShapeTargets {
//!     euclidean: DistanceTarget::euclidean(&data),
//!     geodesic: DistanceTarget::dense(&geodesic, 6)?,
//! };
//! let output = reconstruction(&decoded, &targets, &TermOptions::default())?;
//! assert!(output.value > 0.0);
//! assert_eq!(output.gradient.len(), 6);
//! // Stretching along x is penalized: the gradient pulls vertex 0 back towards -x.
//! assert!(output.gradient[0][0] > 0.0);
//! # Ok::<(), limp_losses::LossError>(())
//! ```
//!
//! # Current state / limitations
//! - Targets are dense `n × n` (or Euclidean from positions); a geodesic target of a 6890-vertex
//!   FAUST shape is 190 MB in `f64`, 95 MB in `f32`.
//! - The local-Euclidean mask is recomputed from the (interpolated) geodesic target at every
//!   evaluation: two passes over the two target matrices; it is never cached.
//! - With sampled rows, a symmetrized geodesic matrix is not available (symmetrization needs
//!   every row): the estimate is that of the unsymmetrized all-pairs term.
//! - Euclidean distances between coincident decoded points are not differentiable; such a
//!   pair contributes a zero (sub)gradient.
#![deny(missing_docs)]

mod batch;
mod error;
mod error_form;
mod geodesic;
mod metric;
pub mod sampling;
mod target;
mod terms;

pub use batch::{
    BatchLoss, DecodedShape, LossEvaluator, LossOptions, SkippedTerm, TermKind, TermRequest,
    TermSummary, TermWeights,
};
pub use error::LossError;
pub use error_form::{ErrorForm, Reduction};
pub use geodesic::{HeatGeodesicMetric, HeatGeodesicOptions, SourceSampling};
pub use heat_geodesics;
pub use metric::{
    EuclideanMetric, LocalEuclideanMetric, Metric, MetricForward, MetricTape, PairObjective,
    PairSum, RowObjective, SourceRows,
};
pub use target::{DistanceTarget, LocalMask, Target};
pub use terms::{
    ShapeTargets, TermOptions, TermOutput, disent_extrinsic, disent_intrinsic,
    interpolation_geodesic, interpolation_local_euclidean, metric_preservation, reconstruction,
};
