//! Datasets of deformable shapes for LIMP.
#![deny(missing_docs)]

mod cache;
mod checksum;
mod dataset;
mod error;
mod io;
mod layouts;
mod manifest;
mod metrics;
mod procedural;
mod sampler;

pub use cache::{
    CACHE_FORMAT_VERSION, CacheOutcome, CachePrecision, MatrixValues, MetricComputer,
    RebuildReason, TargetCache, TargetMatrix, mesh_checksum, options_hash,
};
pub use dataset::{Dataset, LoadOptions, check_correspondence};
pub use error::DataError;
pub use io::{read_shape, write_shape};
pub use layouts::{SplitRule, scan_faust, scan_labeled, scan_scape, scan_tosca};
pub use manifest::{DatasetManifest, MANIFEST_FILE_NAME, MANIFEST_VERSION, ShapeEntry, Split};
pub use metrics::{
    EdgeGraphDistances, EuclideanDistances, edge_graph_distances, euclidean_distances,
};
pub use procedural::{
    BONE_NAMES, NUM_BONES, NoDecimation, PoseParameters, ProceduralFamily, ProceduralOptions,
    ProceduralRecord, StyleParameters, TemplateDecimator, TemplateOptions, TemplateStats,
    mean_relative_change, write_procedural_dataset,
};
pub use sampler::{PairKind, PairSampler};
