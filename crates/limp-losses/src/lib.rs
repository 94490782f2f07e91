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
//!   largest *target* geodesic distance, [`LocalMask`]), [`HeatGeodesicMetric`] (the
//!   differentiable heat method of [`heat_geodesics`]; all pairs, or a seeded random subset of
//!   source rows per step — [`SourceSampling`] — for an unbiased, cheaper estimate).
//! - [`DistanceTarget`] / [`Target`]: data matrices (dense `f64`/`f32`, or Euclidean computed on
//!   the fly from the data positions), and the convex combination `(1−α)A + αB` of two.
//! - [`ErrorForm`]: relative `(A−B)²/(A²+η)` (paper), absolute `(A−B)²`, absolute on squared
//!   distances `(A²−B²)²` (released code's reconstruction); [`Reduction`]: mean or sum.
//! - The terms: [`reconstruction`] (Eq. 2), [`interpolation_geodesic`] and
//!   [`interpolation_local_euclidean`] (Eq. 3), [`disent_intrinsic`] (Eq. 5),
//!   [`disent_extrinsic`] (Eq. 6); all built on [`metric_preservation`]. Each returns a
//!   [`TermOutput`]: value, gradient, pair and row counts.
//! - [`LossEvaluator`]: the trainer's entry point. A batch of [`DecodedShape`]s, each with its
//!   [`TermRequest`] (term + targets + α) in; per-term [`TermSummary`]s, the weighted total and
//!   one gradient buffer per shape out ([`BatchLoss`]); shapes in parallel (rayon). A term that
//!   fails on a degenerate shape is skipped and listed ([`SkippedTerm`]), never a NaN.
//!
//! # Example
//! ```
//! use limp_losses::heat_geodesics::{HeatOptions, Sources, geodesic_distances};
//! use limp_losses::{
//!     DistanceTarget, HeatGeodesicMetric, HeatGeodesicOptions, ShapeTargets, TermOptions,
//!     disent_extrinsic, reconstruction,
//! };
//!
//! // An octahedron (the data shape) and a decoding of it stretched along x.
//! let data = vec![
//!     [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
//!     [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0],
//! ];
//! let faces = vec![
//!     [0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//!     [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5],
//! ];
//! let decoded: Vec<[f64; 3]> = data.iter().map(|p| [1.2 * p[0], p[1], p[2]]).collect();
//!
//! // Targets are precomputed on the data; the Euclidean one is computed on the fly.
//! let mut heat = HeatOptions::default();
//! heat.symmetrize = true;
//! let geodesic = geodesic_distances(&data, &faces, &Sources::All, &heat)?.values;
//! let targets = ShapeTargets {
//!     euclidean: DistanceTarget::euclidean(&data),
//!     geodesic: DistanceTarget::dense(&geodesic, 6)?,
//! };
//!
//! let options = TermOptions::default();
//! let recon = reconstruction(&decoded, &targets, &options)?;
//! // Stretching is penalized: the gradient's descent direction pulls vertex 0 back (−x).
//! assert!(recon.value > 0.0 && recon.gradient[0][0] > 0.0);
//!
//! let metric = HeatGeodesicMetric::new(6, &faces, HeatGeodesicOptions::default())?;
//! let extrinsic = disent_extrinsic(&metric, &decoded, &targets, &options, 0)?;
//! assert!(extrinsic.value > 0.0 && extrinsic.gradient[0][0] > 0.0);
//! # Ok::<(), limp_losses::LossError>(())
//! ```
//!
//! # Current state / limitations
//! - Targets are dense `n × n` (or Euclidean from positions); a geodesic target of a 6890-vertex
//!   FAUST shape is 380 MB in `f64`, 190 MB in `f32`.
//! - The local-Euclidean mask is recomputed from the (interpolated) geodesic target at every
//!   evaluation (one pass for its maximum, one for the rows); it is never cached.
//! - With sampled rows the geodesic matrix is not symmetrized (that needs every row): the
//!   estimate is unbiased for the *unsymmetrized* all-pairs term.
//! - The heat metric differentiates the heat method exactly (through [`heat_geodesics`]), not
//!   the exact geodesic distance; in robust mode the gradient is exact almost everywhere (the
//!   intrinsic flip sequence is piecewise constant).
//! - Euclidean distances between coincident decoded points are not differentiable; such a
//!   pair contributes a zero (sub)gradient.
//! - Loops are written to vectorize but the crate uses no explicit SIMD; timings in
//!   `benches/losses.rs`.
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
    reconstruction_local, reconstruction_points,
};
