//! Datasets of deformable shapes for LIMP: the dataset directory format, loaders that check
//! vertex correspondence, a versioned and checksummed cache of target distance matrices,
//! layouts of FAUST / TOSCA / SCAPE / labelled directories, seeded pair samplers, and the
//! embedded default data: a procedural family of articulated quadrupeds.
//!
//! # Principal types
//!
//! - [`DatasetManifest`] / [`ShapeEntry`]: `dataset.toml` (name; per shape: file, style label,
//!   pose label, [`Split`]). [`Dataset::load`] reads it and every mesh (OBJ, PLY, OFF through
//!   `limp-mesh`), and checks that all shapes have the same vertex count and, by default, the
//!   same faces ([`LoadOptions`]); errors name the offending file.
//! - [`TargetCache`]: per-shape `#V × #V` matrices of any [`limp_losses::Metric`] (the one
//!   distance trait: forward, VJP, fingerprint) stored as f32 or f64 files with a header
//!   (format version, `n`, options hash, input checksum, payload checksum), rebuilt when the
//!   mesh or the metric's fingerprint change. [`HeatGeodesicDistances`] is the definition of
//!   the geodesic targets (heat method, all pairs, symmetrized, robust), bound to a
//!   connectivity by [`HeatGeodesicDistances::metric`]; [`euclidean_distances`] and
//!   [`edge_graph_distances`] (a Dijkstra proxy) compute plain matrices.
//! - [`TargetSpec`] (`dataset.toml`'s `[targets]`): the metric of the dataset's target
//!   matrices, with its cache fingerprint; [`Dataset::targets`] and
//!   [`Dataset::fill_target_cache`] serve them from the dataset's cache (the one loop that
//!   training, evaluation and preparation use).
//! - [`scan_faust`], [`scan_tosca`], [`scan_scape`], [`scan_labeled`]: build the manifest of a
//!   directory of meshes from its file names (or a labels file).
//! - [`prepare`]: a collection of meshes in correspondence → a dataset directory (one
//!   connectivity, joint decimation, quality measures, provenance [`prepare::PrepareRecord`],
//!   kept-vertex map, targets), from [`prepare::PrepareOptions`] to [`prepare::PrepareReport`]
//!   with typed errors ([`prepare::PrepareError`]); `limp prepare --from` is a thin front end.
//! - [`PairSampler`]: random, isometric (same style, different pose) and non-isometric
//!   (different style) pairs; ChaCha8, serializable with serde for exact resumption.
//! - [`ProceduralFamily`]: a quadruped template (≈ 2 000 vertices by default, closed genus-0,
//!   angles 30°–110°) with 14 skinned bones; [`StyleParameters`] change proportions
//!   (non-isometric), [`PoseParameters`] rotate joints (near-isometric).
//!   [`write_procedural_dataset`] writes an `S × P` dataset directory from [`ProceduralOptions`].
//! - [`align`]: rigid alignment of point sets in correspondence (orthogonal Procrustes,
//!   reflections optional), used by the variation measures, the evaluation and the applications.
//!
//! # Example
//!
//! ```
//! use limp_data::{
//!     Dataset, DatasetManifest, LoadOptions, PairKind, PairSampler, ShapeEntry, Split, write_shape,
//! };
//! use limp_mesh::TriMesh;
//!
//! # fn main() -> Result<(), limp_data::DataError> {
//! let dir = tempfile::tempdir().unwrap();
//! // Two "styles" of a tetrahedron (the second stretched), two "poses" each (here the same).
//! let faces = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
//! let mut shapes = Vec::new();
//! for style in 0..2 {
//!     let stretch = 1.0 + style as f64;
//!     let positions = vec![[0.0, 0.0, 0.0], [stretch, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//!     for pose in 0..2 {
//!         let file = format!("s{style}p{pose}.off");
//!         write_shape(&dir.path().join(&file), &TriMesh::new(positions.clone(), faces.clone()))?;
//!         shapes.push(ShapeEntry {
//!             file: file.into(),
//!             style: style.to_string(),
//!             pose: pose.to_string(),
//!             split: Split::Train,
//!         });
//!     }
//! }
//! DatasetManifest::new("tetrahedra", shapes).write(dir.path())?;
//!
//! let dataset = Dataset::load(dir.path(), &LoadOptions::default())?;
//! let targets =
//!     dataset.target_matrices(&limp_losses::EuclideanMetric, &dataset.default_cache())?;
//! assert_eq!(targets[2].get(0, 1), 2.0); // style 1 is stretched twice along x
//!
//! let mut sampler = PairSampler::from_manifest(&dataset.manifest, Split::Train, 42);
//! let (i, j) = sampler.sample(PairKind::Isometric)?;
//! assert_eq!(dataset.manifest.shapes[i].style, dataset.manifest.shapes[j].style);
//! # Ok(())
//! # }
//! ```
//!
//! # Current state / limitations
//!
//! - The procedural template is extracted directly at the target resolution by default (surface
//!   nets, Delaunay flips, relaxation); [`QuadricDecimation`] (`limp-decimate`) is one option
//!   away (`TemplateOptions::decimation_oversampling`). Both give angles within about
//!   20°–120° from 1 000 to 2 500 vertices; below 1 000 the thin legs degrade the worst triangles.
//! - Skinning is linear-blend; bends stay ≤ 40° per joint at the default amplitude, where
//!   its volume loss is small. Strong poses (amplitude 1.5) may self-intersect.
//! - Measured isometry of the default family (heat-method geodesics, 4 styles × 4 poses, 128
//!   sources; see README): mean relative geodesic change between poses of one style 2.4 %
//!   (max 3.4 %), between styles in one pose 12.3 % (min 8.0 %).
//! - Target matrices are held in memory in full (`#V²` entries per shape); a trainer for many
//!   large shapes should load them per shape with [`TargetCache::load_or_compute`].
//! - [`PairSampler`] scans its shapes per draw (O(shapes²)); fine for thousands of shapes.
#![deny(missing_docs)]

pub mod align;
mod cache;
pub mod checksum;
mod dataset;
mod error;
mod io;
mod layouts;
mod manifest;
mod metrics;
pub mod prepare;
mod procedural;
mod sampler;
mod targets;
pub mod variation;

pub use cache::{
    CACHE_FORMAT_VERSION, CacheOutcome, CachePrecision, MatrixValues, RebuildReason, TargetCache,
    TargetMatrix, mesh_checksum, options_hash,
};
pub use dataset::{Dataset, LoadOptions, check_correspondence};
pub use error::DataError;
pub use io::{read_shape, write_shape};
pub use layouts::{SplitRule, scan_faust, scan_labeled, scan_scape, scan_tosca};
pub use manifest::{DatasetManifest, MANIFEST_FILE_NAME, MANIFEST_VERSION, ShapeEntry, Split};
pub use metrics::{HeatGeodesicDistances, edge_graph_distances, euclidean_distances};
pub use procedural::{
    BONE_NAMES, GENERATOR_VERSION, NUM_BONES, NoDecimation, POSE_GIRTH_MARGIN, PoseParameters,
    ProceduralFamily, ProceduralOptions, ProceduralRecord, QuadricDecimation, StyleParameters,
    TemplateDecimator, TemplateOptions, TemplateStats, mean_relative_change,
    write_procedural_dataset,
};
pub use sampler::{PairKind, PairSampler};
pub use targets::{TargetCounts, TargetKind, TargetSpec};
