//! limp-losses: metric-preservation losses (placeholder docs, replaced below).
#![deny(missing_docs)]

mod batch;
mod error;
mod error_form;
mod metric;
pub mod sampling;
mod target;
mod terms;

pub use batch::{
    BatchLoss, DecodedShape, LossEvaluator, LossOptions, SkippedTerm, TermKind, TermRequest, TermSummary,
    TermWeights,
};
pub use error::LossError;
pub use error_form::{ErrorForm, Reduction};
pub use metric::{
    EuclideanMetric, LocalEuclideanMetric, Metric, MetricForward, MetricTape, PairObjective, PairSum,
    RowObjective, SourceRows,
};
pub use target::{DistanceTarget, LocalMask, Target};
pub use terms::{
    ShapeTargets, TermOptions, TermOutput, disent_extrinsic, disent_intrinsic, interpolation_geodesic,
    interpolation_local_euclidean, metric_preservation, reconstruction,
};
