//! `limp prepare`: writes a dataset directory ready for `limp train` — the procedural shape
//! family (`--procedural`, the embedded default data), or a collection of meshes in vertex
//! correspondence that the user brings (`--from DIR --layout faust|tosca|scape|generic`).
//!
//! `--from` runs in stages: scan DIR with the layout (labels and split) → read every mesh (strict
//! validation) → check that all share the first mesh's connectivity (or give all the faces of
//! `--faces-from FILE`, checked on every shape) and, with `--split-pinched`, split each pinched
//! vertex into one copy per fan of faces, the same on every shape → decimate the whole
//! collection to `--vertices` with one collapse sequence, vertices kept as a subset
//! (`limp_decimate::decimate_collection`) → measure the decimation (sampled Hausdorff distance,
//! angles, Delaunay-ness) → write the meshes, `kept_vertices.txt` (output vertex `i` is input
//! vertex `kept[i]`, so ground-truth correspondences carry over; the copies of a split vertex
//! name the vertex they copy), `prepare.json` (provenance) and
//! `dataset.toml` → compute every shape's geodesic target matrix into the dataset's cache, with
//! the metric and cache that `limp train` loads (`limp_train::load_training_set`).
//!
//! DIR is only read. DATA must be missing, empty, or a dataset that `limp prepare --from` wrote
//! before (it has `prepare.json`): that one is replaced (the files its manifest lists,
//! `kept_vertices.txt` and `prepare.json` are removed; its cache is kept, so shapes that did not
//! change are read back instead of recomputed). Any other non-empty DATA, a dataset made another
//! way included, is refused unless `--force`, which writes into it and removes nothing.

use anyhow::{Context, Result, anyhow, bail, ensure};
use limp_data::variation::{Variation, variation_of_entries};
use limp_data::{
    CacheOutcome, Dataset, DatasetManifest, HeatGeodesicDistances, LoadOptions, MANIFEST_FILE_NAME,
    ProceduralOptions, ShapeEntry, Split, SplitRule, TemplateOptions, read_shape, scan_faust,
    scan_labeled, scan_scape, scan_tosca, write_shape,
};
use limp_decimate::metrics::{
    bounding_box_diagonal, hausdorff_distance, max_corner_angle_degrees, min_corner_angle_degrees,
    non_delaunay_edge_fraction, sliver_faces,
};
use limp_decimate::{DecimateOptions, decimate_collection};
use limp_mesh::{MeshError, Policy, TriMesh, ValidationOptions};
use rayon::prelude::*;
use std::collections::HashMap;
use std::fs;
use std::path::{Component, Path, PathBuf};
use std::time::{Duration, Instant};

/// The kept-vertex map written into a prepared dataset: one input vertex index per line.
pub const KEPT_VERTICES_FILE: &str = "kept_vertices.txt";

/// The provenance record of a prepared dataset (source, layout, counts, quality).
pub const PROVENANCE_FILE: &str = "prepare.json";

/// Vertex count of `--from` when `--vertices` is not given (the resolution LIMP trains on).
pub const DEFAULT_VERTICES: usize = 2500;

/// TOSCA split without an option: every fifth pose of each class is a test shape.
pub const TOSCA_DEFAULT_SPLIT: SplitRule = SplitRule::TestEvery(5);

/// SCAPE split without an option: poses 0–50 train, 51–70 test (the split of the
/// shape-correspondence literature).
pub const SCAPE_DEFAULT_SPLIT: SplitRule = SplitRule::TestFromIndex(51);

/// Samples per face of the Hausdorff estimate, besides every vertex. The removed input vertices
/// carry most of the distance; one sample inside each face adds where an output face cuts across
/// removed detail. More samples cost time in proportion and, on a 7 064-vertex family decimated
/// to 2 500, did not change the maximum.
const HAUSDORFF_SAMPLES_PER_FACE: usize = 1;

/// Arguments of `limp prepare`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
--from DIR --layout L: reads every mesh of DIR (only read), checks that all share one \
connectivity, decimates them jointly to --vertices (one collapse sequence, vertices kept as a \
subset), writes the meshes, dataset.toml (labels and split of the layout), kept_vertices.txt \
(output vertex i = input vertex on line i) and prepare.json into --out, fills --out/cache with \
the heat-method geodesic targets that `limp train` reads, and prints a summary. --out must be \
missing, empty or a dataset written by `limp prepare --from` (replaced, cache kept); anything \
else needs --force. Files that triangulate each shape differently take one triangulation with \
--faces-from; a pinched (bow-tie) vertex is split with --split-pinched.")]
pub struct Args {
    /// Write the procedural shape family (a quadruped: styles × poses on one template).
    #[arg(long, conflicts_with = "from")]
    pub procedural: bool,
    /// Prepare the meshes of this directory (read only, not recursive), named as --layout says.
    #[arg(long, value_name = "DIR", requires = "layout")]
    pub from: Option<PathBuf>,
    /// How the files of --from are named and labelled.
    #[arg(long, value_enum, requires = "from")]
    pub layout: Option<Layout>,
    /// With --layout generic: one shape per line, `file style pose [train|test]` (files
    /// relative to --from; `#` starts a comment; the split defaults to train).
    #[arg(long, value_name = "FILE", requires = "from")]
    pub labels: Option<PathBuf>,
    /// tosca/scape split: every K-th index (index % K = K − 1) is a test shape. Without a split
    /// option, tosca uses --test-every 5 and scape --test-from 51.
    #[arg(long, value_name = "K", conflicts_with_all = ["test_from", "all_train"])]
    pub test_every: Option<u32>,
    /// tosca/scape split: indices ≥ I are test shapes.
    #[arg(long, value_name = "I", conflicts_with = "all_train")]
    pub test_from: Option<u32>,
    /// tosca/scape split: every shape is a training shape.
    #[arg(long)]
    pub all_train: bool,
    /// One triangulation for every shape: the faces of this mesh file (with the shapes' vertex
    /// count) instead of each file's own, which are ignored. Checked on every shape: manifold,
    /// consistently oriented, no zero-area face.
    #[arg(long, value_name = "FILE", requires = "from")]
    pub faces_from: Option<PathBuf>,
    /// Split each pinched (non-manifold, bow-tie) vertex of the shared faces: every fan of faces
    /// around it but the first gets its own copy of the vertex, the same on every shape.
    /// kept_vertices.txt names the input vertex of each output vertex, copies included.
    #[arg(long, requires = "from")]
    pub split_pinched: bool,
    /// The dataset's name in dataset.toml (default: the layout's name; generic: the name of DIR).
    #[arg(long, requires = "from")]
    pub name: Option<String>,
    /// Mesh format written (ply is binary little-endian with double coordinates).
    #[arg(long, value_enum, default_value_t = Format::Ply, requires = "from")]
    pub format: Format,
    /// Write into a non-empty --out that holds no dataset of `limp prepare --from` (nothing
    /// there is removed; dataset.toml and files of the same names are overwritten).
    #[arg(long, requires = "from")]
    pub force: bool,
    /// Do not compute the geodesic targets (`limp train` computes them on its first load).
    #[arg(long, requires = "from")]
    pub no_targets: bool,
    /// The shapes' up axis written to dataset.toml (0 = x, 1 = y, 2 = z): training rotates
    /// about it and figures draw it up. Default: y for faust and scape, z for --procedural,
    /// unknown (y when used) for tosca and generic.
    #[arg(long, value_name = "AXIS", conflicts_with = "procedural", value_parser = clap::value_parser!(u8).range(0..=2))]
    pub up_axis: Option<u8>,
    /// Output dataset directory.
    #[arg(long, short = 'o')]
    pub out: PathBuf,
    /// --from: vertices of every output shape (default 2500; at or above the input count the
    /// meshes are copied without decimating). --procedural: approximate vertex count of the
    /// template (default 1000).
    #[arg(long)]
    pub vertices: Option<usize>,
    /// --procedural: number of styles (non-isometric proportions).
    #[arg(long, default_value_t = 4, conflicts_with = "from")]
    pub styles: usize,
    /// --procedural: number of poses per style (near-isometric articulations).
    #[arg(long, default_value_t = 5, conflicts_with = "from")]
    pub poses: usize,
    /// --procedural: poses per style held out as the test split.
    #[arg(long, default_value_t = 1, conflicts_with = "from")]
    pub test_poses: usize,
    /// --procedural: seed of the styles and poses.
    #[arg(long, default_value_t = 0, conflicts_with = "from")]
    pub seed: u64,
    /// --procedural: scale of every joint's angle range (1: the largest single-joint bend is
    /// 80°, two poses differ by about 9 % of the diameter as FAUST's do; 0: every pose is the
    /// rest pose; at most 1.5).
    #[arg(long, default_value_t = 1.0, conflicts_with = "from")]
    pub pose_amplitude: f64,
}

/// The naming conventions of `--from` directories (see `limp_data::scan_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Layout {
    /// `tr_reg_000 … tr_reg_099`: subject (style) = id / 10, pose = id % 10, test from id 80.
    Faust,
    /// `<class><index>` (`cat0`, `david3`): style = class, pose = index.
    Tosca,
    /// `meshNNN`: one subject (style 0), pose = NNN.
    Scape,
    /// Any names, labelled by a --labels file.
    Generic,
}

impl Layout {
    /// The up axis of the layout's data when it is known: FAUST and SCAPE are y-up.
    fn up_axis(self) -> Option<usize> {
        match self {
            Self::Faust | Self::Scape => Some(1),
            Self::Tosca | Self::Generic => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Faust => "faust",
            Self::Tosca => "tosca",
            Self::Scape => "scape",
            Self::Generic => "generic",
        }
    }
}

/// Mesh formats `limp prepare` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Binary PLY (exact f64 coordinates).
    Ply,
    /// Wavefront OBJ.
    Obj,
    /// Object File Format.
    Off,
}

impl Format {
    fn extension(self) -> &'static str {
        match self {
            Self::Ply => "ply",
            Self::Obj => "obj",
            Self::Off => "off",
        }
    }
}

/// Runs `limp prepare`.
pub fn run(args: Args) -> Result<()> {
    match (&args.from, args.procedural) {
        (Some(from), _) => run_from(from, &args),
        (None, true) => run_procedural(&args),
        (None, false) => bail!(
            "limp prepare needs --procedural, or --from DIR --layout faust|tosca|scape|generic"
        ),
    }
}

fn run_procedural(args: &Args) -> Result<()> {
    let started = Instant::now();
    let options = ProceduralOptions {
        seed: args.seed,
        num_styles: args.styles,
        num_poses: args.poses,
        test_poses: args.test_poses,
        pose_amplitude: args.pose_amplitude,
        template: TemplateOptions {
            target_vertices: args.vertices.unwrap_or(1000),
            ..TemplateOptions::default()
        },
        ..ProceduralOptions::default()
    };
    let manifest = limp_data::write_procedural_dataset(&args.out, &options)?;
    let dataset = limp_data::Dataset::load(&args.out, &limp_data::LoadOptions::default())?;
    let train = manifest.indices_of(Split::Train).len();
    let test = manifest.indices_of(Split::Test).len();
    println!(
        "wrote {} shapes ({train} train, {test} test; {} styles × {} poses) to {} in {:.1} s",
        manifest.shapes.len(),
        args.styles,
        args.poses,
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    print_variation(&dataset.variation());
    Ok(())
}

/// Prints the pose and style change of a collection (what makes it hard to learn).
fn print_variation(variation: &Variation) {
    println!("{variation}");
    println!(
        "(mean point distance after rigid alignment, as the no-swap baseline of `limp eval`; \
         FAUST's poses: 9.3 %)"
    );
}

/// Wall-clock time of each stage, in order.
#[derive(Debug, Default)]
struct Stages(Vec<(&'static str, Duration)>);

impl Stages {
    fn time<T>(&mut self, name: &'static str, stage: impl FnOnce() -> Result<T>) -> Result<T> {
        let started = Instant::now();
        let value = stage()?;
        self.0.push((name, started.elapsed()));
        Ok(value)
    }
}

fn run_from(from: &Path, args: &Args) -> Result<()> {
    let layout = args.layout.context("--from needs --layout faust|tosca|scape|generic")?;
    let target_vertices = args.vertices.unwrap_or(DEFAULT_VERTICES);
    ensure!(target_vertices > 0, "--vertices must be positive");
    let rule = split_rule(layout, args)?;
    ensure!(
        layout == Layout::Generic || args.labels.is_none(),
        "--labels is for --layout generic; the {} layout labels shapes by their file names",
        layout.name()
    );
    ensure!(from.is_dir(), "{}: not a directory (--from)", from.display());
    let out = args.out.as_path();
    let previous = check_output(from, out, args.force)?;
    let mut stages = Stages::default();

    // === Scan: labels and split from the file names (or the labels file)
    let scanned = stages.time("scan", || scan(from, layout, rule, args))?;
    let name = args.name.clone().unwrap_or_else(|| scanned.name.clone());
    let inputs: Vec<PathBuf> = scanned.shapes.iter().map(|shape| from.join(&shape.file)).collect();
    eprintln!(
        "limp prepare: {} shapes in {} ({} layout)",
        inputs.len(),
        from.display(),
        layout.name()
    );

    // === Read every mesh; the first failure in manifest order is reported
    let meshes = stages.time("read", || read_meshes(&inputs, args))?;

    // === One connectivity: the files' shared faces or --faces-from, pinched vertices split
    let (meshes, connectivity) =
        stages.time("check", || shared_connectivity(&inputs, meshes, args))?;

    // === Decimate the collection with one collapse sequence (or copy it)
    let mut reduced = stages.time("decimate", || reduce(&meshes, target_vertices))?;
    // Output vertices name input vertices: a copy made by the split names the one it copies.
    for vertex in &mut reduced.kept_vertices {
        *vertex = connectivity.origins[*vertex as usize];
    }
    let quality = stages.time("quality", || Ok(measure(&meshes, &reduced, &scanned.shapes)))?;

    // === Write provenance, meshes, kept map, and the manifest last
    let shapes = output_entries(&scanned.shapes, args.format)?;
    let up_axis = args.up_axis.map(usize::from).or(layout.up_axis());
    let manifest = DatasetManifest::new(name, shapes)
        .with_up_axis(up_axis)
        .with_layout(Some(layout.name().to_string()));
    let record = provenance(from, layout, rule, &meshes[0], &reduced, &quality, &connectivity);
    stages.time("write", || {
        write_dataset(out, previous.as_ref(), &manifest, &reduced, &record)?;
        manifest.write(out)?;
        Ok(())
    })?;

    // === Geodesic targets into the cache that training reads
    let targets =
        if args.no_targets { None } else { Some(stages.time("targets", || compute_targets(out))?) };

    print_summary(&Summary {
        from,
        out,
        layout,
        manifest: &manifest,
        input: &meshes[0],
        reduced: &reduced,
        quality: &quality,
        connectivity: &connectivity,
        targets,
        stages: &stages,
    });
    Ok(())
}

/// The split rule of `layout`: the option given, or the layout's default. FAUST has a fixed split
/// and the labels file of the generic layout carries its own, so they take no split option.
fn split_rule(layout: Layout, args: &Args) -> Result<SplitRule> {
    let given = match (args.all_train, args.test_every, args.test_from) {
        (true, _, _) => Some(SplitRule::AllTrain),
        (_, Some(period), _) => {
            ensure!(period > 0, "--test-every must be at least 1");
            Some(SplitRule::TestEvery(period))
        }
        (_, _, Some(first)) => Some(SplitRule::TestFromIndex(first)),
        _ => None,
    };
    match layout {
        Layout::Faust | Layout::Generic => {
            ensure!(
                given.is_none(),
                "--test-every, --test-from and --all-train are for tosca and scape: faust has its \
                 fixed split (train 0–79, test 80–99) and generic takes the split from --labels"
            );
            Ok(SplitRule::AllTrain)
        }
        Layout::Tosca => Ok(given.unwrap_or(TOSCA_DEFAULT_SPLIT)),
        Layout::Scape => Ok(given.unwrap_or(SCAPE_DEFAULT_SPLIT)),
    }
}

fn scan(from: &Path, layout: Layout, rule: SplitRule, args: &Args) -> Result<DatasetManifest> {
    Ok(match layout {
        Layout::Faust => scan_faust(from)?,
        Layout::Tosca => scan_tosca(from, rule)?,
        Layout::Scape => scan_scape(from, rule)?,
        Layout::Generic => {
            let labels = args.labels.as_ref().context(
                "--layout generic needs --labels FILE (one shape per line: file style pose [train|test])",
            )?;
            let name = from
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "generic".into());
            scan_labeled(from, labels, &name)?
        }
    })
}

/// Refuses an output that would touch the inputs, or a non-empty directory that holds no dataset
/// of `limp prepare --from` (unless `force`). Returns the manifest of the previous dataset to
/// replace, if any.
fn check_output(from: &Path, out: &Path, force: bool) -> Result<Option<DatasetManifest>> {
    let (from_resolved, out_resolved) = (resolve(from)?, resolve(out)?);
    ensure!(
        !out_resolved.starts_with(&from_resolved) && !from_resolved.starts_with(&out_resolved),
        "--out {} and --from {} overlap; the input directory is only read, write the dataset elsewhere",
        out.display(),
        from.display()
    );
    if !out.exists() {
        return Ok(None);
    }
    ensure!(out.is_dir(), "{}: exists and is not a directory (--out)", out.display());
    let mut entries =
        fs::read_dir(out).with_context(|| format!("{}: cannot read (--out)", out.display()))?;
    if entries.next().is_none() {
        return Ok(None);
    }
    let has_manifest = out.join(MANIFEST_FILE_NAME).is_file();
    match (has_manifest, out.join(PROVENANCE_FILE).is_file()) {
        (true, true) => {
            let manifest = DatasetManifest::read(out)
                .with_context(|| format!("{}: holds an unreadable dataset.toml", out.display()))?;
            Ok(Some(manifest))
        }
        // An earlier `limp prepare` stopped before it wrote the manifest: write over it.
        (false, true) => Ok(None),
        (true, false) => {
            ensure!(
                force,
                "{}: holds a dataset that `limp prepare --from` did not write ({MANIFEST_FILE_NAME} \
                 but no {PROVENANCE_FILE}); pass --force to write into it anyway (nothing there \
                 is removed; {MANIFEST_FILE_NAME} and files of the same names are overwritten)",
                out.display()
            );
            Ok(None)
        }
        (false, false) => {
            ensure!(
                force,
                "{}: is not empty and holds no dataset (no {MANIFEST_FILE_NAME}); pass --force to \
                 write the dataset into it anyway (nothing there is removed, files of the same \
                 names are overwritten)",
                out.display()
            );
            Ok(None)
        }
    }
}

/// `path` made absolute, component by component: symbolic links resolved as far as the path
/// exists, `..` taken lexically past that (where nothing can be a link).
fn resolve(path: &Path) -> Result<PathBuf> {
    let absolute = std::path::absolute(path)
        .with_context(|| format!("{}: cannot make the path absolute", path.display()))?;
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

/// Reads every shape, the first failure in manifest order reported. Each file is validated as
/// `limp train` needs (strictly), except what the options replace: with --faces-from its own
/// faces are ignored (only its parse can fail), with --split-pinched pinched vertices are
/// allowed (they are split next).
fn read_meshes(inputs: &[PathBuf], args: &Args) -> Result<Vec<TriMesh>> {
    let read: Vec<Result<TriMesh>> = inputs
        .par_iter()
        .map(|path| {
            let mesh = read_shape(path, false)?;
            if args.faces_from.is_none() {
                let mut options = ValidationOptions::strict();
                if args.split_pinched {
                    options.non_manifold_vertices = Policy::Allow;
                }
                validate(&mesh, &options, path)?;
            }
            Ok(mesh)
        })
        .collect();
    read.into_iter().collect()
}

/// `mesh.validate_with(options)`, the error naming `path`; a pinched vertex gets a hint at
/// --split-pinched.
fn validate(mesh: &TriMesh, options: &ValidationOptions, path: &Path) -> Result<()> {
    mesh.validate_with(options).map_err(|error| {
        let pinched = matches!(error.inner(), MeshError::NonManifoldVertex { .. });
        let error = error.in_file(path);
        if pinched {
            anyhow!(
                "{error} (--split-pinched gives each fan of faces its own copy of the vertex, the \
                 same on every shape)"
            )
        } else {
            anyhow::Error::new(error)
        }
    })
}

/// The connectivity the collection is decimated with, and how its vertices relate to the
/// input's.
#[derive(Debug, Clone, PartialEq)]
struct Connectivity {
    /// `origins[i]`: the input vertex that vertex `i` is (`i` itself, or the vertex that a
    /// split copied).
    origins: Vec<u32>,
    /// The input vertices that were pinched and split (empty without --split-pinched).
    pinched: Vec<u32>,
    /// The file whose faces every shape takes (--faces-from).
    faces_from: Option<PathBuf>,
    /// Vertex count of the input files.
    num_input_vertices: usize,
}

impl Connectivity {
    /// How many vertices the split added.
    fn num_copies(&self) -> usize {
        self.origins.len() - self.num_input_vertices
    }
}

/// Gives every shape one connectivity: the faces the files share (checked to be identical), or
/// those of --faces-from (checked as a connectivity in that file, then on every shape), with
/// pinched vertices split under --split-pinched (the copies take the positions of the vertex
/// they copy). Shapes whose faces were replaced or split are validated again, the error naming
/// the shape's file and the face.
fn shared_connectivity(
    inputs: &[PathBuf],
    meshes: Vec<TriMesh>,
    args: &Args,
) -> Result<(Vec<TriMesh>, Connectivity)> {
    let num_vertices = meshes[0].num_vertices();
    let faces = match &args.faces_from {
        Some(file) => {
            let template = read_shape(file, false)
                .with_context(|| format!("--faces-from {}: cannot read", file.display()))?;
            // Its own positions do not matter; zero areas are looked for on every shape below.
            let mut options = ValidationOptions::strict();
            options.zero_area_faces = Policy::Allow;
            if args.split_pinched {
                options.non_manifold_vertices = Policy::Allow;
            }
            validate(&template, &options, file)
                .context("--faces-from: not a valid connectivity")?;
            for (path, mesh) in inputs.iter().zip(&meshes) {
                ensure!(
                    mesh.num_vertices() == template.num_vertices(),
                    "{}: {} vertices, but --faces-from {} has {}; its faces need the same vertices",
                    path.display(),
                    mesh.num_vertices(),
                    file.display(),
                    template.num_vertices()
                );
            }
            template.faces
        }
        None => {
            check_shared_connectivity(inputs, &meshes)?;
            meshes[0].faces.clone()
        }
    };
    let mut connectivity = Connectivity {
        origins: (0..num_vertices as u32).collect(),
        pinched: Vec::new(),
        faces_from: args.faces_from.clone(),
        num_input_vertices: num_vertices,
    };
    let faces = if args.split_pinched {
        let split = split_pinched_vertices(num_vertices, &faces);
        connectivity.origins = split.origins;
        connectivity.pinched = split.pinched;
        split.faces
    } else {
        faces
    };
    let origins = &connectivity.origins;
    let meshes: Vec<TriMesh> = meshes
        .into_par_iter()
        .map(|mesh| {
            let positions = origins.iter().map(|&v| mesh.positions[v as usize]).collect();
            TriMesh::new(positions, faces.clone())
        })
        .collect();
    if args.faces_from.is_some() || args.split_pinched {
        let what = match &args.faces_from {
            Some(file) => format!("the faces of --faces-from {}", file.display()),
            None => "the faces with their pinched vertices split".into(),
        };
        let checked: Vec<Result<()>> = meshes
            .par_iter()
            .zip(inputs)
            .map(|(mesh, path)| validate(mesh, &ValidationOptions::strict(), path))
            .collect();
        checked
            .into_iter()
            .collect::<Result<()>>()
            .with_context(|| format!("{what} do not make a valid mesh of every shape"))?;
    }
    Ok((meshes, connectivity))
}

/// A connectivity with its pinched vertices split (see [`split_pinched_vertices`]).
#[derive(Debug, Clone, PartialEq)]
struct SplitFaces {
    faces: Vec<[u32; 3]>,
    /// `origins[i]`: the input vertex that vertex `i` is; the first `num_vertices` are the
    /// input's own, the copies follow.
    origins: Vec<u32>,
    /// The input vertices that were split, increasing.
    pinched: Vec<u32>,
}

/// Splits every pinched vertex of `faces`: the faces around a vertex fall into fans (two faces
/// are in one fan when they share an edge at the vertex), the fan with the vertex's first face
/// keeps it, and every other fan gets a copy, numbered after the input's vertices in the order
/// of the fans' first faces. An edge of more than two faces joins no fans (validation reports
/// it afterwards).
fn split_pinched_vertices(num_vertices: usize, faces: &[[u32; 3]]) -> SplitFaces {
    // === Union-find over corners (3 f + k), each set's root its smallest corner
    let mut parent: Vec<usize> = (0..3 * faces.len()).collect();
    fn root(parent: &mut [usize], mut corner: usize) -> usize {
        while parent[corner] != corner {
            parent[corner] = parent[parent[corner]];
            corner = parent[corner];
        }
        corner
    }
    let mut edge_faces: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (f, face) in faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (face[k], face[(k + 1) % 3]);
            edge_faces.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    let corner_of = |f: usize, v: u32| {
        3 * f + faces[f].iter().position(|&x| x == v).expect("the edge's faces hold its ends")
    };
    for (&(a, b), around) in &edge_faces {
        if let &[f, g] = around.as_slice() {
            for v in [a, b] {
                let (x, y) =
                    (root(&mut parent, corner_of(f, v)), root(&mut parent, corner_of(g, v)));
                parent[x.max(y)] = x.min(y);
            }
        }
    }

    // === Every fan but a vertex's first takes a copy of the vertex
    let mut origins: Vec<u32> = (0..num_vertices as u32).collect();
    let mut first_fan = vec![usize::MAX; num_vertices];
    let mut copy_of_fan: HashMap<usize, u32> = HashMap::new();
    let mut split_faces = faces.to_vec();
    for c in 0..3 * faces.len() {
        let v = faces[c / 3][c % 3];
        let fan = root(&mut parent, c);
        let first = &mut first_fan[v as usize];
        if *first == usize::MAX {
            *first = fan;
        } else if *first != fan {
            let copy = *copy_of_fan.entry(fan).or_insert_with(|| {
                origins.push(v);
                (origins.len() - 1) as u32
            });
            split_faces[c / 3][c % 3] = copy;
        }
    }
    let mut pinched: Vec<u32> = origins[num_vertices..].to_vec();
    pinched.sort_unstable();
    pinched.dedup();
    SplitFaces { faces: split_faces, origins, pinched }
}

/// Checks that every mesh has the first mesh's vertex count and faces; the error names the first
/// file that differs, the reference file and what differs.
fn check_shared_connectivity(paths: &[PathBuf], meshes: &[TriMesh]) -> Result<()> {
    let (reference_path, reference) = (&paths[0], &meshes[0]);
    for (path, mesh) in paths.iter().zip(meshes).skip(1) {
        let difference = if mesh.num_vertices() != reference.num_vertices() {
            format!(
                "{} vertices, but {} has {}",
                mesh.num_vertices(),
                reference_path.display(),
                reference.num_vertices()
            )
        } else if mesh.num_faces() != reference.num_faces() {
            format!(
                "{} faces, but {} has {}",
                mesh.num_faces(),
                reference_path.display(),
                reference.num_faces()
            )
        } else if let Some(face) = mesh.faces.iter().zip(&reference.faces).position(|(a, b)| a != b)
        {
            format!(
                "face {face} is {:?}, but face {face} of {} is {:?}",
                mesh.faces[face],
                reference_path.display(),
                reference.faces[face]
            )
        } else {
            continue;
        };
        let hint = if mesh.num_vertices() == reference.num_vertices() {
            "; --faces-from FILE gives every shape the faces of FILE"
        } else {
            ""
        };
        bail!(
            "{}: {difference}; the shapes must share one connectivity (the same vertex count and \
             the same faces, vertex i of every shape corresponding){hint}",
            path.display()
        );
    }
    Ok(())
}

/// How the collection was brought to its vertex count.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reduction {
    /// `--vertices` is at or above the input count: meshes copied as they are.
    Copied,
    /// One collapse sequence for the whole collection.
    Decimated {
        /// Largest collapse error over all shapes together (input units).
        error: f64,
        num_collapses: usize,
        num_flips: usize,
        num_relaxations: usize,
        /// Edge flips that removed slivers (before and between the collapses).
        num_sliver_flips: usize,
    },
}

/// The collection at its output resolution.
#[derive(Debug, Clone)]
struct Reduced {
    /// Shared output faces.
    faces: Vec<[u32; 3]>,
    /// Output positions of each shape, in manifest order.
    positions: Vec<Vec<[f64; 3]>>,
    /// Output vertex `i` is input vertex `kept_vertices[i]`.
    kept_vertices: Vec<u32>,
    /// The vertex count asked for.
    target_vertices: usize,
    how: Reduction,
}

fn reduce(meshes: &[TriMesh], target_vertices: usize) -> Result<Reduced> {
    let num_vertices = meshes[0].num_vertices();
    if target_vertices >= num_vertices {
        return Ok(Reduced {
            faces: meshes[0].faces.clone(),
            positions: meshes.iter().map(|mesh| mesh.positions.clone()).collect(),
            kept_vertices: (0..num_vertices as u32).collect(),
            target_vertices,
            how: Reduction::Copied,
        });
    }
    let shapes: Vec<&[[f64; 3]]> = meshes.iter().map(|mesh| mesh.positions()).collect();
    let out =
        decimate_collection(&shapes, &meshes[0].faces, &DecimateOptions::vertices(target_vertices))
            .with_context(|| {
                format!(
                    "cannot decimate the collection of {} shapes to {target_vertices} vertices",
                    meshes.len()
                )
            })?;
    Ok(Reduced {
        faces: out.faces,
        positions: out.positions,
        kept_vertices: out.kept_vertices,
        target_vertices,
        how: Reduction::Decimated {
            error: out.error,
            num_collapses: out.num_collapses,
            num_flips: out.num_flips,
            num_relaxations: out.num_relaxations,
            num_sliver_flips: out.num_sliver_flips,
        },
    })
}

/// Triangle quality of one mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TriangleQuality {
    min_angle_degrees: f64,
    max_angle_degrees: f64,
    non_delaunay_fraction: f64,
}

impl TriangleQuality {
    fn of(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Self {
        Self {
            min_angle_degrees: min_corner_angle_degrees(positions, faces),
            max_angle_degrees: max_corner_angle_degrees(positions, faces),
            non_delaunay_fraction: non_delaunay_edge_fraction(positions, faces),
        }
    }

    /// The worse of two, measure by measure.
    fn worst(self, other: Self) -> Self {
        Self {
            min_angle_degrees: self.min_angle_degrees.min(other.min_angle_degrees),
            max_angle_degrees: self.max_angle_degrees.max(other.max_angle_degrees),
            non_delaunay_fraction: self.non_delaunay_fraction.max(other.non_delaunay_fraction),
        }
    }
}

/// The decimation's quality, worst over the shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Quality {
    before: TriangleQuality,
    after: TriangleQuality,
    /// Faces that are slivers on at least one shape (an angle beyond the decimator's sliver
    /// guards, [`sliver_thresholds`]), before and after.
    slivers: (usize, usize),
    /// Largest sampled Hausdorff distance between a shape and its decimation, as a fraction of
    /// that shape's bounding-box diagonal, and the shape (manifest index) where it is reached.
    hausdorff: (f64, usize),
    /// Pose and style change of the output shapes (`limp_data::variation`).
    variation: Variation,
}

/// The sliver thresholds of the decimation (degrees): smallest and largest angle.
fn sliver_thresholds() -> (f64, f64) {
    let options = DecimateOptions::vertices(0);
    (options.min_angle_degrees, options.max_angle_degrees)
}

fn measure(meshes: &[TriMesh], reduced: &Reduced, shapes: &[ShapeEntry]) -> Quality {
    let (min_angle, max_angle) = sliver_thresholds();
    type Slivers = Vec<usize>;
    let per_shape: Vec<(TriangleQuality, TriangleQuality, f64, Slivers, Slivers)> = meshes
        .par_iter()
        .zip(&reduced.positions)
        .map(|(mesh, positions)| {
            let before = TriangleQuality::of(&mesh.positions, &mesh.faces);
            let after = TriangleQuality::of(positions, &reduced.faces);
            let slivers_before = sliver_faces(&mesh.positions, &mesh.faces, min_angle, max_angle);
            let slivers_after = sliver_faces(positions, &reduced.faces, min_angle, max_angle);
            let hausdorff = match reduced.how {
                Reduction::Copied => 0.0,
                Reduction::Decimated { .. } => {
                    let distance = hausdorff_distance(
                        &mesh.positions,
                        &mesh.faces,
                        positions,
                        &reduced.faces,
                        HAUSDORFF_SAMPLES_PER_FACE,
                    );
                    distance / bounding_box_diagonal(&mesh.positions).max(f64::MIN_POSITIVE)
                }
            };
            (before, after, hausdorff, slivers_before, slivers_after)
        })
        .collect();
    let (mut before, mut after) = (per_shape[0].0, per_shape[0].1);
    let mut hausdorff = (0.0, 0);
    let mut sliver_before = vec![false; meshes[0].num_faces()];
    let mut sliver_after = vec![false; reduced.faces.len()];
    for (shape, (shape_before, shape_after, distance, slivers_before, slivers_after)) in
        per_shape.iter().enumerate()
    {
        before = before.worst(*shape_before);
        after = after.worst(*shape_after);
        if *distance > hausdorff.0 {
            hausdorff = (*distance, shape);
        }
        slivers_before.iter().for_each(|&f| sliver_before[f] = true);
        slivers_after.iter().for_each(|&f| sliver_after[f] = true);
    }
    let count = |flags: &[bool]| flags.iter().filter(|&&sliver| sliver).count();
    let views: Vec<&[[f64; 3]]> = reduced.positions.iter().map(Vec::as_slice).collect();
    let variation = variation_of_entries(&views, shapes);
    Quality {
        before,
        after,
        slivers: (count(&sliver_before), count(&sliver_after)),
        hausdorff,
        variation,
    }
}

/// The scanned entries with their output file names (the format's extension), which must stay
/// inside the dataset directory.
fn output_entries(scanned: &[ShapeEntry], format: Format) -> Result<Vec<ShapeEntry>> {
    scanned
        .iter()
        .map(|shape| {
            ensure!(
                is_inside(&shape.file),
                "{}: a shape file must be a relative path without `..`",
                shape.file.display()
            );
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
    reduced: &Reduced,
    record: &serde_json::Value,
) -> Result<()> {
    if let Some(previous) = previous {
        let metric = HeatGeodesicDistances::default();
        let cache = limp_data::TargetCache::new(out.join("cache"));
        let kept: std::collections::HashSet<String> =
            manifest.shapes.iter().map(ShapeEntry::name).collect();
        for shape in &previous.shapes {
            let mut stale = Vec::new();
            if is_inside(&shape.file) {
                stale.push(out.join(&shape.file));
            }
            if !kept.contains(&shape.name()) {
                stale.push(cache.file_path(&shape.name(), &metric));
            }
            for path in stale {
                remove_if_present(&path)?;
            }
        }
        for file in [MANIFEST_FILE_NAME, KEPT_VERTICES_FILE, PROVENANCE_FILE] {
            remove_if_present(&out.join(file))?;
        }
    }
    fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let path = out.join(PROVENANCE_FILE);
    let text = serde_json::to_string_pretty(record).expect("a JSON value serializes");
    fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))?;
    manifest.shapes.par_iter().zip(&reduced.positions).try_for_each(|(shape, positions)| {
        let path = out.join(&shape.file);
        if let Some(folder) = path.parent() {
            fs::create_dir_all(folder)
                .with_context(|| format!("{}: cannot create", folder.display()))?;
        }
        write_shape(&path, &TriMesh::new(positions.clone(), reduced.faces.clone()))?;
        Ok::<(), anyhow::Error>(())
    })?;
    let path = out.join(KEPT_VERTICES_FILE);
    let text: String = reduced.kept_vertices.iter().map(|vertex| format!("{vertex}\n")).collect();
    fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))
}

fn remove_if_present(path: &Path) -> Result<()> {
    match fs::remove_file(path) {
        Err(error) if error.kind() != std::io::ErrorKind::NotFound => {
            Err(error).with_context(|| format!("{}: cannot remove", path.display()))
        }
        _ => Ok(()),
    }
}

/// Where the targets came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct TargetCounts {
    computed: usize,
    cached: usize,
}

/// Loads the written dataset as training will (so the cache keys match byte for byte) and fills
/// its cache with the heat-method geodesic matrix of every shape, shapes in parallel.
fn compute_targets(out: &Path) -> Result<TargetCounts> {
    let dataset = Dataset::load(out, &LoadOptions::default())
        .with_context(|| format!("{}: the dataset just written does not load", out.display()))?;
    let metric = HeatGeodesicDistances::default();
    let cache = dataset.default_cache();
    let outcomes: Vec<Result<CacheOutcome, limp_data::DataError>> = (0..dataset.len())
        .into_par_iter()
        .map(|index| {
            let name = dataset.manifest.shapes[index].name();
            let mesh = &dataset.meshes[index];
            cache
                .load_or_compute(&name, &dataset.shape_path(index), mesh, &metric)
                .map(|m| m.outcome)
        })
        .collect();
    let mut counts = TargetCounts { computed: 0, cached: 0 };
    for outcome in outcomes {
        match outcome? {
            CacheOutcome::Hit => counts.cached += 1,
            CacheOutcome::Built(_) => counts.computed += 1,
        }
    }
    Ok(counts)
}

fn split_rule_text(layout: Layout, rule: SplitRule) -> String {
    match (layout, rule) {
        (Layout::Faust, _) => "faust: train 0–79, test 80–99".into(),
        (Layout::Generic, _) => "from the labels file".into(),
        (_, SplitRule::AllTrain) => "all train".into(),
        (_, SplitRule::TestEvery(period)) => format!("every {period}th index is test"),
        (_, SplitRule::TestFromIndex(first)) => format!("indices from {first} are test"),
    }
}

fn provenance(
    from: &Path,
    layout: Layout,
    rule: SplitRule,
    input: &TriMesh,
    reduced: &Reduced,
    quality: &Quality,
    connectivity: &Connectivity,
) -> serde_json::Value {
    let triangles = |q: &TriangleQuality, slivers: usize| {
        serde_json::json!({
            "min_angle_degrees": q.min_angle_degrees,
            "max_angle_degrees": q.max_angle_degrees,
            "non_delaunay_edge_fraction": q.non_delaunay_fraction,
            "sliver_faces": slivers,
        })
    };
    let decimation = match reduced.how {
        Reduction::Copied => serde_json::json!("copied"),
        Reduction::Decimated {
            error,
            num_collapses,
            num_flips,
            num_relaxations,
            num_sliver_flips,
        } => {
            serde_json::json!({
                "collapse_error": error,
                "collapses": num_collapses,
                "flips": num_flips,
                "sliver_flips": num_sliver_flips,
                "relaxations": num_relaxations,
                "hausdorff_over_bbox_diagonal_max": quality.hausdorff.0,
            })
        }
    };
    serde_json::json!({
        "source": std::path::absolute(from).unwrap_or_else(|_| from.to_path_buf()),
        "layout": layout.name(),
        "split": split_rule_text(layout, rule),
        "requested_vertices": reduced.target_vertices,
        "input": { "vertices": connectivity.num_input_vertices, "faces": input.num_faces(), "triangles": triangles(&quality.before, quality.slivers.0) },
        "output": { "vertices": reduced.kept_vertices.len(), "faces": reduced.faces.len(), "triangles": triangles(&quality.after, quality.slivers.1) },
        "decimation": decimation,
        "variation": quality.variation,
        "kept_vertices": KEPT_VERTICES_FILE,
        "faces_from": connectivity.faces_from.as_ref().map(|file| {
            std::path::absolute(file).unwrap_or_else(|_| file.clone())
        }),
        "split_pinched_vertices": connectivity.pinched,
        "vertex_copies": connectivity.num_copies(),
    })
}

struct Summary<'a> {
    from: &'a Path,
    out: &'a Path,
    layout: Layout,
    manifest: &'a DatasetManifest,
    input: &'a TriMesh,
    reduced: &'a Reduced,
    quality: &'a Quality,
    connectivity: &'a Connectivity,
    targets: Option<TargetCounts>,
    stages: &'a Stages,
}

fn print_summary(summary: &Summary) {
    let Summary {
        from,
        out,
        layout,
        manifest,
        input,
        reduced,
        quality,
        connectivity,
        targets,
        stages,
    } = summary;
    let train = manifest.indices_of(Split::Train).len();
    let test = manifest.indices_of(Split::Test).len();
    println!("prepared {} ({} layout) → {}", from.display(), layout.name(), out.display());
    println!();
    println!("{:<22}{:>14}{:>14}", "", "before", "after");
    let row = |label: &str, before: String, after: String| {
        println!("{label:<22}{before:>14}{after:>14}");
    };
    let split = format!("{train} / {test}");
    row("shapes (train / test)", split.clone(), split);
    let input_vertices = connectivity.num_input_vertices.to_string();
    row("vertices", input_vertices, reduced.kept_vertices.len().to_string());
    row("faces", input.num_faces().to_string(), reduced.faces.len().to_string());
    let (before, after) = (quality.before, quality.after);
    let degrees = |value: f64| format!("{value:.2}°");
    row("min angle", degrees(before.min_angle_degrees), degrees(after.min_angle_degrees));
    row("max angle", degrees(before.max_angle_degrees), degrees(after.max_angle_degrees));
    let percent = |fraction: f64| format!("{:.2} %", 100.0 * fraction);
    row(
        "non-Delaunay edges",
        percent(before.non_delaunay_fraction),
        percent(after.non_delaunay_fraction),
    );
    let (slivers_before, slivers_after) = quality.slivers;
    row("sliver faces", slivers_before.to_string(), slivers_after.to_string());
    println!("(angles and non-Delaunay share: the worst shape)");
    let (min_angle, max_angle) = sliver_thresholds();
    println!(
        "slivers (an angle below {min_angle}° or above {max_angle}° on some shape): \
         {slivers_after} of the input's {slivers_before} remain"
    );
    print_variation(&quality.variation);
    println!();
    if let Some(file) = &connectivity.faces_from {
        println!("faces: those of {} on every shape (--faces-from)", file.display());
    }
    if !connectivity.pinched.is_empty() {
        // The first few name the place; the count says the rest.
        let mut named: Vec<String> =
            connectivity.pinched.iter().take(8).map(u32::to_string).collect();
        if connectivity.pinched.len() > named.len() {
            named.push("…".into());
        }
        println!(
            "pinched vertices split (--split-pinched): {} (vertex {}), {} copies added, {} \
             vertices to decimate",
            connectivity.pinched.len(),
            named.join(", "),
            connectivity.num_copies(),
            input.num_vertices()
        );
    }
    match reduced.how {
        Reduction::Copied => println!(
            "copied without decimating: the input has {} vertices, at or below --vertices {}",
            input.num_vertices(),
            reduced.target_vertices
        ),
        Reduction::Decimated {
            error,
            num_collapses,
            num_flips,
            num_relaxations,
            num_sliver_flips,
        } => {
            let (distance, shape) = quality.hausdorff;
            println!(
                "decimated jointly (one collapse sequence for {} shapes): {num_collapses} collapses, \
                 {num_sliver_flips} sliver flips, {num_flips} Delaunay flips, {num_relaxations} \
                 guard relaxations, collapse error {error:.3e}",
                manifest.shapes.len()
            );
            println!(
                "Hausdorff distance (sampled): at most {:.3} % of the bounding-box diagonal ({})",
                100.0 * distance,
                manifest.shapes[shape].file.display()
            );
        }
    }
    match targets {
        Some(counts) => println!(
            "geodesic targets (heat method, all pairs): {} computed, {} already cached, in {}",
            counts.computed,
            counts.cached,
            out.join("cache").display()
        ),
        None => println!(
            "geodesic targets: skipped (--no-targets); `limp train` computes them on first load"
        ),
    }
    println!(
        "kept vertices: {} (output vertex i = input vertex on line i)",
        out.join(KEPT_VERTICES_FILE).display()
    );
    println!();
    println!("{:<22}{:>14}", "stage", "time");
    let mut total = Duration::ZERO;
    for (name, elapsed) in &stages.0 {
        println!("{name:<22}{:>12.3} s", elapsed.as_secs_f64());
        total += *elapsed;
    }
    println!("{:<22}{:>12.3} s", "total", total.as_secs_f64());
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
    fn a_bow_tie_vertex_is_split_into_one_copy_per_fan() {
        // Two triangles touching at vertex 0, and two fans of two faces at vertex 2 (a closed
        // manifold fan would be left alone: see the octahedron).
        let bow_tie = [[0, 1, 2], [0, 3, 4]];
        let split = split_pinched_vertices(5, &bow_tie);
        assert_eq!(split.faces, vec![[0, 1, 2], [5, 3, 4]]);
        assert_eq!(split.origins, vec![0, 1, 2, 3, 4, 0]);
        assert_eq!(split.pinched, vec![0]);
        let fans = [[2, 0, 1], [2, 1, 3], [2, 4, 5], [2, 5, 6], [0, 7, 1]];
        let split = split_pinched_vertices(8, &fans);
        assert_eq!(split.faces, vec![[2, 0, 1], [2, 1, 3], [8, 4, 5], [8, 5, 6], [0, 7, 1]]);
        assert_eq!((split.origins[8], split.pinched.as_slice()), (2, &[2][..]));
        let octahedron = limp_mesh::generators::octahedron();
        let split = split_pinched_vertices(6, &octahedron.faces);
        assert_eq!((split.faces, split.origins.len()), (octahedron.faces, 6));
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
    fn split_options_follow_the_layout() {
        let args = |extra: &[&str]| {
            #[derive(clap::Parser)]
            struct Wrapper {
                #[command(flatten)]
                args: Args,
            }
            let mut all = vec!["limp", "--from", "raw", "--layout", "tosca", "--out", "data"];
            all.extend(extra);
            <Wrapper as clap::Parser>::try_parse_from(all).unwrap().args
        };
        assert_eq!(split_rule(Layout::Tosca, &args(&[])).unwrap(), TOSCA_DEFAULT_SPLIT);
        assert_eq!(split_rule(Layout::Scape, &args(&[])).unwrap(), SCAPE_DEFAULT_SPLIT);
        let every = args(&["--test-every", "3"]);
        assert_eq!(split_rule(Layout::Scape, &every).unwrap(), SplitRule::TestEvery(3));
        let from = args(&["--test-from", "7"]);
        assert_eq!(split_rule(Layout::Tosca, &from).unwrap(), SplitRule::TestFromIndex(7));
        assert_eq!(
            split_rule(Layout::Tosca, &args(&["--all-train"])).unwrap(),
            SplitRule::AllTrain
        );
        assert!(split_rule(Layout::Tosca, &args(&["--test-every", "0"])).is_err());
        assert!(split_rule(Layout::Generic, &every).is_err());
        assert!(split_rule(Layout::Faust, &from).is_err());
    }
}
