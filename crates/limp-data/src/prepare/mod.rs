//! Preparing a collection of meshes in vertex correspondence as a dataset directory ready for
//! training: the pipeline behind `limp prepare --from DIR --layout …`.
//!
//! [`prepare`] runs in stages: scan the input directory with its [`Layout`] (labels and split)
//! → read every mesh (strict validation) → check that all share the first mesh's connectivity
//! (or give all the faces of [`PrepareOptions::faces_from`], checked on every shape) and, with
//! [`PrepareOptions::split_pinched`], split each pinched vertex into one copy per fan of faces,
//! the same on every shape → decimate the whole collection with one collapse sequence, vertices
//! kept as a subset ([`limp_decimate::decimate_collection`]) → measure the decimation (sampled
//! Hausdorff distance, angles, Delaunay-ness, pose and style change) → write the meshes,
//! [`KEPT_VERTICES_FILE`] (output vertex `i` is input vertex `kept[i]`, so ground-truth
//! correspondences carry over; the copies of a split vertex name the vertex they copy),
//! [`PROVENANCE_FILE`] ([`PrepareRecord`]) and `dataset.toml` → fill the dataset's cache with
//! every shape's target matrix ([`Dataset::fill_target_cache`]), the metric and cache that
//! training loads.
//!
//! The input directory is only read. The output must be missing, empty, or a dataset that
//! [`prepare`] wrote before (it has [`PROVENANCE_FILE`]): that one is replaced (the files its
//! manifest lists, the kept-vertex map and the provenance record are removed; its cache is kept,
//! so shapes that did not change are read back instead of recomputed). Any other non-empty
//! output, a dataset made another way included, is refused unless [`PrepareOptions::force`],
//! which writes into it and removes nothing.

mod connectivity;
mod quality;

pub use connectivity::{Connectivity, SplitFaces, split_pinched_vertices};
pub use quality::{Quality, Reduction, TriangleQuality, sliver_thresholds};

use crate::variation::Variation;
use crate::{
    DataError, Dataset, DatasetManifest, LoadOptions, MANIFEST_FILE_NAME, ShapeEntry, SplitRule,
    TargetCounts, scan_faust, scan_labeled, scan_scape, scan_tosca, write_shape,
};
use limp_mesh::{MeshError, MeshFormat, TriMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::time::{Duration, Instant};

/// The kept-vertex map written into a prepared dataset: one input vertex index per line
/// ([`read_kept_vertices`]).
pub const KEPT_VERTICES_FILE: &str = "kept_vertices.txt";

/// The provenance record of a prepared dataset (source, layout, counts, quality):
/// [`PrepareRecord`], read back by [`PrepareRecord::read`].
pub const PROVENANCE_FILE: &str = "prepare.json";

/// Vertex count of a prepared dataset when none is asked for (the resolution LIMP trains on).
pub const DEFAULT_VERTICES: usize = 2500;

/// TOSCA split without an option: every fifth pose of each class is a test shape.
pub const TOSCA_DEFAULT_SPLIT: SplitRule = SplitRule::TestEvery(5);

/// SCAPE split without an option: poses 0–50 train, 51–70 test (the split of the
/// shape-correspondence literature).
pub const SCAPE_DEFAULT_SPLIT: SplitRule = SplitRule::TestFromIndex(51);

/// The naming conventions of input directories (see [`scan_faust`] and its siblings).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Layout {
    /// `tr_reg_000 … tr_reg_099`: subject (style) = id / 10, pose = id % 10, test from id 80.
    Faust,
    /// `<class><index>` (`cat0`, `david3`): style = class, pose = index.
    Tosca,
    /// `meshNNN`: one subject (style 0), pose = NNN.
    Scape,
    /// Any names, labelled by a labels file ([`scan_labeled`]).
    Generic,
}

impl Layout {
    /// The up axis of the layout's data when it is known: FAUST and SCAPE are y-up.
    pub fn up_axis(self) -> Option<usize> {
        match self {
            Self::Faust | Self::Scape => Some(1),
            Self::Tosca | Self::Generic => None,
        }
    }

    /// The layout's name (`faust`, `tosca`, `scape`, `generic`), as `dataset.toml` records it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Faust => "faust",
            Self::Tosca => "tosca",
            Self::Scape => "scape",
            Self::Generic => "generic",
        }
    }

    /// Whether the layout takes a split rule: FAUST has its fixed split and a labels file carries
    /// its own.
    pub fn takes_split_rule(self) -> bool {
        matches!(self, Self::Tosca | Self::Scape)
    }

    /// The split rule used when none is given: every shape training for the layouts that take
    /// none ([`Layout::takes_split_rule`]).
    pub fn default_split(self) -> SplitRule {
        match self {
            Self::Faust | Self::Generic => SplitRule::AllTrain,
            Self::Tosca => TOSCA_DEFAULT_SPLIT,
            Self::Scape => SCAPE_DEFAULT_SPLIT,
        }
    }

    /// The split rule in words, as the provenance record states it.
    pub fn split_text(self, rule: SplitRule) -> String {
        match (self, rule) {
            (Self::Faust, _) => "faust: train 0–79, test 80–99".into(),
            (Self::Generic, _) => "from the labels file".into(),
            (_, SplitRule::AllTrain) => "all train".into(),
            (_, SplitRule::TestEvery(period)) => format!("every {period}th index is test"),
            (_, SplitRule::TestFromIndex(first)) => format!("indices from {first} are test"),
        }
    }
}

impl std::fmt::Display for Layout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What [`prepare`] does. Build with [`PrepareOptions::new`] and set the fields that differ.
#[derive(Debug, Clone, PartialEq)]
pub struct PrepareOptions {
    /// How the input files are named and labelled.
    pub layout: Layout,
    /// The labels file of [`Layout::Generic`] (one shape per line: `file style pose
    /// [train|test]`); refused with the other layouts.
    pub labels: Option<PathBuf>,
    /// The split of [`Layout::Tosca`] and [`Layout::Scape`] (`None`: the layout's default);
    /// refused with the layouts that take none.
    pub split: Option<SplitRule>,
    /// One triangulation for every shape: the faces of this mesh file (with the shapes' vertex
    /// count) instead of each file's own, which are ignored.
    pub faces_from: Option<PathBuf>,
    /// Split each pinched (non-manifold, bow-tie) vertex: every fan of faces around it but the
    /// first gets its own copy, the same on every shape.
    pub split_pinched: bool,
    /// The dataset's name in `dataset.toml` (`None`: the layout's name; generic: the input
    /// directory's name).
    pub name: Option<String>,
    /// Mesh format written (PLY is binary little-endian with double coordinates).
    pub format: MeshFormat,
    /// Write into a non-empty output that holds no prepared dataset (nothing there is removed).
    pub force: bool,
    /// Fill the dataset's cache with the target matrices (otherwise training computes them on
    /// its first load).
    pub targets: bool,
    /// The shapes' up axis (0 = x, 1 = y, 2 = z) for `dataset.toml`; `None`: the layout's.
    pub up_axis: Option<usize>,
    /// Vertices of every output shape; at or above the input count the meshes are copied.
    pub vertices: usize,
}

impl PrepareOptions {
    /// The defaults for `layout`: its split, [`DEFAULT_VERTICES`], binary PLY, targets computed.
    pub fn new(layout: Layout) -> Self {
        Self {
            layout,
            labels: None,
            split: None,
            faces_from: None,
            split_pinched: false,
            name: None,
            format: MeshFormat::Ply,
            force: false,
            targets: true,
            up_axis: None,
            vertices: DEFAULT_VERTICES,
        }
    }

    /// The split rule used: the one given, or the layout's default.
    fn split_rule(&self) -> Result<SplitRule, PrepareError> {
        match (self.split, self.layout.takes_split_rule()) {
            (Some(_), false) => Err(PrepareError::SplitNotTaken { layout: self.layout }),
            (Some(SplitRule::TestEvery(0)), true) => Err(DataError::InvalidOption {
                option: "split",
                message: "a test period of 0; every K-th index is a test shape for K ≥ 1".into(),
            }
            .into()),
            (Some(rule), true) => Ok(rule),
            (None, _) => Ok(self.layout.default_split()),
        }
    }
}

/// What can go wrong while preparing a dataset: every variant names the file, face or vertex at
/// fault. As [`DataError`]'s, every message is complete and no variant returns a `source()`;
/// the cause is kept in a field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PrepareError {
    /// Reading, scanning, writing or caching failed.
    #[error("{0}")]
    Data(Box<DataError>),
    /// The input is not a directory.
    #[error("{}: not a directory", .path.display())]
    InputNotADirectory {
        /// The input path.
        path: PathBuf,
    },
    /// The output lies inside the input, or the input inside the output.
    #[error(
        "the output {} and the input {} overlap; the input directory is only read, write the dataset elsewhere",
        .out.display(), .from.display()
    )]
    Overlap {
        /// The input directory.
        from: PathBuf,
        /// The output directory.
        out: PathBuf,
    },
    /// The output exists and is not a directory.
    #[error("{}: exists and is not a directory", .out.display())]
    OutputNotADirectory {
        /// The output path.
        out: PathBuf,
    },
    /// The output is not empty and holds no dataset, and `force` is off.
    #[error(
        "{}: is not empty and holds no dataset (no {MANIFEST_FILE_NAME}); nothing was written",
        .out.display()
    )]
    OutputNotEmpty {
        /// The output directory.
        out: PathBuf,
    },
    /// The output holds a dataset that [`prepare`] did not write, and `force` is off.
    #[error(
        "{}: holds a dataset that prepare did not write ({MANIFEST_FILE_NAME} but no {PROVENANCE_FILE}); nothing was written",
        .out.display()
    )]
    ForeignDataset {
        /// The output directory.
        out: PathBuf,
    },
    /// A split rule was given for a layout that has its own split.
    #[error(
        "the {layout} layout takes no split rule: {}",
        if *.layout == Layout::Faust { "faust has its fixed split (train 0–79, test 80–99)" }
        else { "a labels file carries its own split" }
    )]
    SplitNotTaken {
        /// The layout.
        layout: Layout,
    },
    /// A labels file was given for a layout that labels shapes by their file names.
    #[error(
        "a labels file is for the generic layout; the {layout} layout labels shapes by their file names"
    )]
    LabelsNotTaken {
        /// The layout.
        layout: Layout,
    },
    /// The generic layout needs a labels file.
    #[error(
        "the generic layout needs a labels file (one shape per line: file style pose [train|test])"
    )]
    LabelsMissing,
    /// No output vertex was asked for.
    #[error("the output vertex count must be positive")]
    NoVertices,
    /// A shape file of the manifest would lie outside the dataset directory.
    #[error("{}: a shape file must be a relative path without `..`", .file.display())]
    ShapeFileOutside {
        /// The file as the manifest names it.
        file: PathBuf,
    },
    /// A mesh fails the validation training needs (the error names its file and the face or
    /// vertex).
    #[error("{error}")]
    InvalidMesh {
        /// The validation error, in its file.
        error: MeshError,
    },
    /// The faces' file is not a valid connectivity.
    #[error("not a valid connectivity: {error}")]
    InvalidFacesFile {
        /// The validation error, in the faces' file.
        error: MeshError,
    },
    /// A shape has another vertex count than the faces' file.
    #[error(
        "{}: {found} vertices, but the faces' file {} has {expected}; its faces need the same vertices",
        .path.display(), .faces_from.display()
    )]
    FacesFileVertexCount {
        /// The shape.
        path: PathBuf,
        /// Its vertex count.
        found: usize,
        /// The faces' file.
        faces_from: PathBuf,
        /// The faces' file's vertex count.
        expected: usize,
    },
    /// The faces given (or the faces with their pinched vertices split) do not make a valid
    /// mesh of some shape (the error names the shape's file and the face).
    #[error(
        "{} do not make a valid mesh of every shape: {error}",
        match .faces_from {
            Some(file) => format!("the faces of {}", file.display()),
            None => "the faces with their pinched vertices split".into(),
        }
    )]
    InvalidReplacedFaces {
        /// The faces' file, or `None` when the faces are the split ones.
        faces_from: Option<PathBuf>,
        /// The validation error, in the shape's file.
        error: MeshError,
    },
    /// The joint decimation failed.
    #[error(
        "cannot decimate the collection of {num_shapes} shapes to {target_vertices} vertices: {error}"
    )]
    Decimate {
        /// Shapes of the collection.
        num_shapes: usize,
        /// The vertex count asked for.
        target_vertices: usize,
        /// The decimator's error.
        error: limp_decimate::DecimateError,
    },
}

impl From<DataError> for PrepareError {
    fn from(error: DataError) -> Self {
        Self::Data(Box::new(error))
    }
}

/// Wall-clock time of each stage of [`prepare`], in order: `scan`, `read`, `check`,
/// `decimate`, `quality`, `write`, `targets`.
pub type Stages = Vec<(&'static str, Duration)>;

/// What [`prepare`] did.
#[derive(Debug, Clone)]
pub struct PrepareReport {
    /// The manifest written.
    pub manifest: DatasetManifest,
    /// Faces of the input (after any split of pinched vertices).
    pub input_faces: usize,
    /// Vertices decimated (the input's, plus the copies of split vertices).
    pub decimated_vertices: usize,
    /// Faces of every output shape.
    pub output_faces: usize,
    /// Output vertex `i` is input vertex `kept_vertices[i]` (as [`KEPT_VERTICES_FILE`]).
    pub kept_vertices: Vec<u32>,
    /// How the collection was brought to its vertex count.
    pub reduction: Reduction,
    /// The decimation's measures.
    pub quality: Quality,
    /// The connectivity decimated.
    pub connectivity: Connectivity,
    /// Where the target matrices came from (`None` when not asked for).
    pub targets: Option<TargetCounts>,
    /// Time of each stage.
    pub stages: Stages,
}

/// Scans `from` with the options' layout: the manifest of its shapes (labels, split), the files
/// relative to `from`.
pub fn scan(from: &Path, options: &PrepareOptions) -> Result<DatasetManifest, PrepareError> {
    if !from.is_dir() {
        return Err(PrepareError::InputNotADirectory { path: from.to_path_buf() });
    }
    if options.layout != Layout::Generic && options.labels.is_some() {
        return Err(PrepareError::LabelsNotTaken { layout: options.layout });
    }
    let rule = options.split_rule()?;
    Ok(match options.layout {
        Layout::Faust => scan_faust(from)?,
        Layout::Tosca => scan_tosca(from, rule)?,
        Layout::Scape => scan_scape(from, rule)?,
        Layout::Generic => {
            let labels = options.labels.as_ref().ok_or(PrepareError::LabelsMissing)?;
            let name = from
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "generic".into());
            scan_labeled(from, labels, &name)?
        }
    })
}

/// Prepares the meshes of `from` as a dataset in `out` (see the module docs).
pub fn prepare(
    from: &Path,
    out: &Path,
    options: &PrepareOptions,
) -> Result<PrepareReport, PrepareError> {
    check_options(options)?;
    let previous = check_output(from, out, options.force)?;
    let started = Instant::now();
    let scanned = scan(from, options)?;
    prepare_checked(from, scanned, started.elapsed(), out, previous, options)
}

/// [`prepare`] of a manifest [`scan`] returned (`scan_time`: how long that took, for the
/// report), for callers that report the scan before the long stages.
pub fn prepare_scanned(
    from: &Path,
    scanned: DatasetManifest,
    scan_time: Duration,
    out: &Path,
    options: &PrepareOptions,
) -> Result<PrepareReport, PrepareError> {
    check_options(options)?;
    let previous = check_output(from, out, options.force)?;
    prepare_checked(from, scanned, scan_time, out, previous, options)
}

/// The stages after the scan, on options and an output already checked (`previous`: the
/// dataset being replaced, as [`check_output`] found it).
fn prepare_checked(
    from: &Path,
    scanned: DatasetManifest,
    scan_time: Duration,
    out: &Path,
    previous: Option<DatasetManifest>,
    options: &PrepareOptions,
) -> Result<PrepareReport, PrepareError> {
    let mut stages: Stages = vec![("scan", scan_time)];
    fn time<T>(
        stages: &mut Stages,
        name: &'static str,
        stage: impl FnOnce() -> Result<T, PrepareError>,
    ) -> Result<T, PrepareError> {
        let started = Instant::now();
        let value = stage()?;
        stages.push((name, started.elapsed()));
        Ok(value)
    }
    let rule = options.split_rule()?;
    let name = options.name.clone().unwrap_or_else(|| scanned.name.clone());
    let inputs: Vec<PathBuf> = scanned.shapes.iter().map(|shape| from.join(&shape.file)).collect();
    let shapes = output_entries(&scanned.shapes, options.format)?;

    // === Read every mesh; the first failure in manifest order is reported
    let meshes = time(&mut stages, "read", || {
        connectivity::read_meshes(&inputs, options.faces_from.is_some(), options.split_pinched)
    })?;

    // === One connectivity: the files' shared faces or the faces' file, pinched vertices split
    let (meshes, connectivity) = time(&mut stages, "check", || {
        connectivity::shared_connectivity(
            &inputs,
            meshes,
            options.faces_from.as_deref(),
            options.split_pinched,
        )
    })?;

    // === Decimate the collection with one collapse sequence (or copy it)
    let mut reduced = time(&mut stages, "decimate", || quality::reduce(&meshes, options.vertices))?;
    // Output vertices name input vertices: a copy made by the split names the one it copies.
    for vertex in &mut reduced.kept_vertices {
        *vertex = connectivity.origins[*vertex as usize];
    }
    let quality =
        time(&mut stages, "quality", || Ok(quality::measure(&meshes, &reduced, &scanned.shapes)))?;

    // === Write provenance, meshes, kept map, and the manifest last
    let up_axis = options.up_axis.or(options.layout.up_axis());
    let manifest = DatasetManifest::new(name, shapes)
        .with_up_axis(up_axis)
        .with_layout(Some(options.layout.name().to_string()));
    let record = PrepareRecord::new(
        from,
        options,
        rule,
        meshes[0].num_faces(),
        &reduced,
        &quality,
        &connectivity,
    );
    time(&mut stages, "write", || {
        write_dataset(out, previous.as_ref(), &manifest, &reduced, &record)?;
        manifest.write(out)?;
        Ok(())
    })?;

    // === Target matrices into the cache that training reads
    let targets = if options.targets {
        let counts = time(&mut stages, "targets", || {
            let dataset = Dataset::load(out, &LoadOptions::default())?;
            Ok(dataset.fill_target_cache()?)
        })?;
        Some(counts)
    } else {
        None
    };

    Ok(PrepareReport {
        manifest,
        input_faces: meshes[0].num_faces(),
        decimated_vertices: meshes[0].num_vertices(),
        output_faces: reduced.faces.len(),
        kept_vertices: reduced.kept_vertices,
        reduction: reduced.how,
        quality,
        connectivity,
        targets,
        stages,
    })
}

fn check_options(options: &PrepareOptions) -> Result<(), PrepareError> {
    if options.vertices == 0 {
        return Err(PrepareError::NoVertices);
    }
    if options.up_axis.is_some_and(|axis| axis > 2) {
        return Err(DataError::InvalidOption {
            option: "up_axis",
            message: format!("{:?}: the up axis is 0 (x), 1 (y) or 2 (z)", options.up_axis),
        }
        .into());
    }
    options.split_rule().map(|_| ())
}

/// Refuses an output that would touch the inputs, or a non-empty directory that holds no dataset
/// of [`prepare`] (unless `force`). Returns the manifest of the previous dataset to replace, if
/// any.
fn check_output(
    from: &Path,
    out: &Path,
    force: bool,
) -> Result<Option<DatasetManifest>, PrepareError> {
    let (from_resolved, out_resolved) = (resolve(from)?, resolve(out)?);
    if out_resolved.starts_with(&from_resolved) || from_resolved.starts_with(&out_resolved) {
        return Err(PrepareError::Overlap { from: from.to_path_buf(), out: out.to_path_buf() });
    }
    if !out.exists() {
        return Ok(None);
    }
    if !out.is_dir() {
        return Err(PrepareError::OutputNotADirectory { out: out.to_path_buf() });
    }
    let mut entries = std::fs::read_dir(out).map_err(|error| DataError::io(out, error))?;
    if entries.next().is_none() {
        return Ok(None);
    }
    match (out.join(MANIFEST_FILE_NAME).is_file(), out.join(PROVENANCE_FILE).is_file()) {
        (true, true) => Ok(Some(DatasetManifest::read(out)?)),
        // An earlier prepare stopped before it wrote the manifest: write over it.
        (false, true) => Ok(None),
        (true, false) if !force => Err(PrepareError::ForeignDataset { out: out.to_path_buf() }),
        (false, false) if !force => Err(PrepareError::OutputNotEmpty { out: out.to_path_buf() }),
        _ => Ok(None),
    }
}

/// `path` made absolute, component by component: symbolic links resolved as far as the path
/// exists, `..` taken lexically past that (where nothing can be a link).
fn resolve(path: &Path) -> Result<PathBuf, DataError> {
    let absolute = std::path::absolute(path).map_err(|error| DataError::io(path, error))?;
    let mut resolved = PathBuf::new();
    for component in absolute.components() {
        match component {
            Component::CurDir => {}
            Component::ParentDir => {
                resolved.pop();
            }
            other => {
                resolved.push(other);
                if let Ok(canonical) = resolved.canonicalize() {
                    resolved = canonical;
                }
            }
        }
    }
    Ok(resolved)
}

/// The scanned entries with their output file names (the format's extension), which must stay
/// inside the dataset directory.
fn output_entries(
    scanned: &[ShapeEntry],
    format: MeshFormat,
) -> Result<Vec<ShapeEntry>, PrepareError> {
    scanned
        .iter()
        .map(|shape| {
            if !is_inside(&shape.file) {
                return Err(PrepareError::ShapeFileOutside { file: shape.file.clone() });
            }
            Ok(ShapeEntry { file: shape.file.with_extension(format.extension()), ..shape.clone() })
        })
        .collect()
}

/// Whether `path` is relative and never climbs (`a/b.ply`, not `../b.ply` or `/b.ply`).
fn is_inside(path: &Path) -> bool {
    path.components().all(|component| matches!(component, Component::Normal(_) | Component::CurDir))
}

/// Removes what a previous dataset in `out` consists of (its cache stays), then writes the
/// provenance record first (it marks the directory as ours should a later step fail), the meshes
/// and the kept-vertex map.
fn write_dataset(
    out: &Path,
    previous: Option<&DatasetManifest>,
    manifest: &DatasetManifest,
    reduced: &quality::Reduced,
    record: &PrepareRecord,
) -> Result<(), PrepareError> {
    if let Some(previous) = previous {
        let metric = previous.target_metric();
        let cache = crate::TargetCache::new(out.join("cache"));
        let kept: std::collections::HashSet<String> =
            manifest.shapes.iter().map(ShapeEntry::name).collect();
        for shape in &previous.shapes {
            let mut stale = Vec::new();
            if is_inside(&shape.file) {
                stale.push(out.join(&shape.file));
            }
            if !kept.contains(&shape.name()) {
                stale.push(cache.file_path(&shape.name(), metric.name()));
            }
            for path in stale {
                remove_if_present(&path)?;
            }
        }
        for file in [MANIFEST_FILE_NAME, KEPT_VERTICES_FILE, PROVENANCE_FILE] {
            remove_if_present(&out.join(file))?;
        }
    }
    std::fs::create_dir_all(out).map_err(|error| DataError::io(out, error))?;
    record.write(out)?;
    manifest.shapes.par_iter().zip(&reduced.positions).try_for_each(|(shape, positions)| {
        let path = out.join(&shape.file);
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder).map_err(|error| DataError::io(folder, error))?;
        }
        write_shape(&path, &TriMesh::new(positions.clone(), reduced.faces.clone()))
    })?;
    write_kept_vertices(out, &reduced.kept_vertices)?;
    Ok(())
}

fn remove_if_present(path: &Path) -> Result<(), DataError> {
    match std::fs::remove_file(path) {
        Err(error) if error.kind() != std::io::ErrorKind::NotFound => {
            Err(DataError::io(path, error))
        }
        _ => Ok(()),
    }
}

/// Writes [`KEPT_VERTICES_FILE`] into `dir` (atomically): one input vertex index per line.
pub fn write_kept_vertices(dir: &Path, kept: &[u32]) -> Result<(), DataError> {
    let path = dir.join(KEPT_VERTICES_FILE);
    limp_mesh::write_atomic(&path, |file| {
        kept.iter().try_for_each(|vertex| writeln!(file, "{vertex}"))
    })
    .map_err(|error| DataError::io(&path, error))
}

/// Reads [`KEPT_VERTICES_FILE`] of a prepared dataset: output vertex `i` is input vertex
/// `kept[i]`. A malformed line is reported with its number.
pub fn read_kept_vertices(dir: &Path) -> Result<Vec<u32>, DataError> {
    let path = dir.join(KEPT_VERTICES_FILE);
    let text = std::fs::read_to_string(&path).map_err(|error| DataError::io(&path, error))?;
    text.lines()
        .enumerate()
        .map(|(line, field)| {
            field.trim().parse().map_err(|_| DataError::LabelsLine {
                path: path.clone(),
                line: line + 1,
                message: format!("`{field}` is not a vertex index"),
            })
        })
        .collect()
}

/// Triangle quality and sliver count of one side of the decimation, as recorded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrianglesRecord {
    /// Worst-shape triangle quality.
    #[serde(flatten)]
    pub quality: TriangleQuality,
    /// Faces that are slivers on at least one shape.
    pub sliver_faces: usize,
}

/// Vertex and face counts and triangle quality of the input or the output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SideRecord {
    /// Vertices (the input's before any split of pinched vertices).
    pub vertices: usize,
    /// Faces.
    pub faces: usize,
    /// Triangle quality.
    pub triangles: TrianglesRecord,
}

/// The decimation as recorded: the word `"copied"`, or the collapse counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum DecimationRecord {
    /// One collapse sequence for the whole collection.
    Decimated {
        /// Largest collapse error (input units).
        collapse_error: f64,
        /// Edge collapses.
        collapses: usize,
        /// Delaunay flips.
        flips: usize,
        /// Flips that removed slivers.
        sliver_flips: usize,
        /// Relaxations of the quality guards.
        relaxations: usize,
        /// Largest sampled Hausdorff distance over the bounding-box diagonal.
        hausdorff_over_bbox_diagonal_max: f64,
    },
    /// Copied without decimating.
    Copied(Copied),
}

/// The word `"copied"` of [`DecimationRecord::Copied`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Copied {
    /// `"copied"`.
    #[serde(rename = "copied")]
    Copied,
}

/// The provenance record of a prepared dataset, [`PROVENANCE_FILE`] as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrepareRecord {
    /// The input directory, absolute.
    pub source: PathBuf,
    /// The layout's name.
    pub layout: String,
    /// The split in words.
    pub split: String,
    /// The vertex count asked for.
    pub requested_vertices: usize,
    /// The input.
    pub input: SideRecord,
    /// The output.
    pub output: SideRecord,
    /// How the vertex count was reached.
    pub decimation: DecimationRecord,
    /// Pose and style change of the output shapes.
    pub variation: Variation,
    /// The kept-vertex map's file name.
    pub kept_vertices: String,
    /// The faces' file, absolute, if the faces came from one.
    pub faces_from: Option<PathBuf>,
    /// The input vertices split as pinched.
    pub split_pinched_vertices: Vec<u32>,
    /// Vertices the split added.
    pub vertex_copies: usize,
}

impl PrepareRecord {
    fn new(
        from: &Path,
        options: &PrepareOptions,
        rule: SplitRule,
        input_faces: usize,
        reduced: &quality::Reduced,
        quality: &Quality,
        connectivity: &Connectivity,
    ) -> Self {
        let absolute = |path: &Path| std::path::absolute(path).unwrap_or_else(|_| path.into());
        let triangles =
            |quality: TriangleQuality, sliver_faces| TrianglesRecord { quality, sliver_faces };
        let decimation = match reduced.how {
            Reduction::Copied => DecimationRecord::Copied(Copied::Copied),
            Reduction::Decimated {
                error,
                num_collapses,
                num_flips,
                num_relaxations,
                num_sliver_flips,
            } => DecimationRecord::Decimated {
                collapse_error: error,
                collapses: num_collapses,
                flips: num_flips,
                sliver_flips: num_sliver_flips,
                relaxations: num_relaxations,
                hausdorff_over_bbox_diagonal_max: quality.hausdorff.0,
            },
        };
        Self {
            source: absolute(from),
            layout: options.layout.name().into(),
            split: options.layout.split_text(rule),
            requested_vertices: options.vertices,
            input: SideRecord {
                vertices: connectivity.num_input_vertices,
                faces: input_faces,
                triangles: triangles(quality.before, quality.slivers.0),
            },
            output: SideRecord {
                vertices: reduced.kept_vertices.len(),
                faces: reduced.faces.len(),
                triangles: triangles(quality.after, quality.slivers.1),
            },
            decimation,
            variation: quality.variation,
            kept_vertices: KEPT_VERTICES_FILE.into(),
            faces_from: connectivity.faces_from.as_deref().map(absolute),
            split_pinched_vertices: connectivity.pinched.clone(),
            vertex_copies: connectivity.num_copies(),
        }
    }

    /// Reads the record of the prepared dataset in `dir`.
    pub fn read(dir: &Path) -> Result<Self, DataError> {
        let path = dir.join(PROVENANCE_FILE);
        let text = std::fs::read_to_string(&path).map_err(|error| DataError::io(&path, error))?;
        serde_json::from_str(&text)
            .map_err(|error| DataError::Manifest { path, message: error.to_string() })
    }

    /// Writes the record into `dir` (atomically).
    pub fn write(&self, dir: &Path) -> Result<(), DataError> {
        let path = dir.join(PROVENANCE_FILE);
        let text = serde_json::to_string_pretty(self).expect("a record serializes");
        limp_mesh::write_atomic(&path, |file| file.write_all(text.as_bytes()))
            .map_err(|error| DataError::io(&path, error))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_files_must_stay_inside_the_dataset() {
        assert!(is_inside(Path::new("tr_reg_000.ply")) && is_inside(Path::new("./a/b.off")));
        assert!(!is_inside(Path::new("../b.ply")) && !is_inside(Path::new("a/../../b.ply")));
        assert!(!is_inside(Path::new("/tmp/b.ply")));
    }

    #[test]
    fn resolving_keeps_the_missing_tail_of_a_path() {
        let base = std::env::temp_dir().canonicalize().unwrap();
        let missing = base.join("limp-prepare-missing-dir").join("deeper");
        assert_eq!(resolve(&missing).unwrap(), missing);
        // `..` after a missing folder still climbs, so an output cannot hide inside the input.
        let climbing = missing.join("..").join("..").join("other");
        assert_eq!(resolve(&climbing).unwrap(), base.join("other"));
    }

    #[test]
    fn split_rules_follow_the_layout() {
        let with = |layout, split| PrepareOptions { split, ..PrepareOptions::new(layout) };
        assert_eq!(with(Layout::Tosca, None).split_rule().unwrap(), TOSCA_DEFAULT_SPLIT);
        assert_eq!(with(Layout::Scape, None).split_rule().unwrap(), SCAPE_DEFAULT_SPLIT);
        let every = Some(SplitRule::TestEvery(3));
        assert_eq!(with(Layout::Scape, every).split_rule().unwrap(), SplitRule::TestEvery(3));
        let from = Some(SplitRule::TestFromIndex(7));
        assert_eq!(with(Layout::Tosca, from).split_rule().unwrap(), SplitRule::TestFromIndex(7));
        assert!(with(Layout::Tosca, Some(SplitRule::TestEvery(0))).split_rule().is_err());
        assert!(matches!(
            with(Layout::Generic, every).split_rule(),
            Err(PrepareError::SplitNotTaken { layout: Layout::Generic })
        ));
        let faust = with(Layout::Faust, from).split_rule().unwrap_err().to_string();
        assert!(faust.contains("fixed split"), "{faust}");
        assert_eq!(with(Layout::Faust, None).split_rule().unwrap(), SplitRule::AllTrain);
    }
}
