//! `limp prepare`: writes a dataset directory ready for `limp train` — the procedural shape
//! family (`--procedural`, the embedded default data), or a collection of meshes in vertex
//! correspondence that the user brings (`--from DIR --layout faust|tosca|scape|generic`).
//!
//! The pipeline of `--from` is `limp_data::prepare` (scan, read, one connectivity, joint
//! decimation, quality, write, targets); this command maps the flags to its options, names the
//! flags in its errors where one is the remedy, and prints the summary.

use anyhow::{Context, Result, anyhow, bail};
use limp_data::prepare::{
    DEFAULT_VERTICES, KEPT_VERTICES_FILE, Layout as DataLayout, PrepareError, PrepareOptions,
    PrepareReport, Reduction, sliver_thresholds,
};
use limp_data::variation::Variation;
use limp_data::{DataError, ProceduralOptions, Split, SplitRule, TemplateOptions};
use limp_mesh::{MeshError, MeshFormat};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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

impl From<Layout> for DataLayout {
    fn from(layout: Layout) -> Self {
        match layout {
            Layout::Faust => Self::Faust,
            Layout::Tosca => Self::Tosca,
            Layout::Scape => Self::Scape,
            Layout::Generic => Self::Generic,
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

impl From<Format> for MeshFormat {
    fn from(format: Format) -> Self {
        match format {
            Format::Ply => Self::Ply,
            Format::Obj => Self::Obj,
            Format::Off => Self::Off,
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

fn run_from(from: &Path, args: &Args) -> Result<()> {
    let layout = args.layout.context("--from needs --layout faust|tosca|scape|generic")?;
    let options = options(layout, args)?;
    let run = || -> Result<PrepareReport, PrepareError> {
        let started = Instant::now();
        let scanned = limp_data::prepare::scan(from, &options)?;
        eprintln!(
            "limp prepare: {} shapes in {} ({} layout)",
            scanned.shapes.len(),
            from.display(),
            options.layout
        );
        limp_data::prepare::prepare_scanned(from, scanned, started.elapsed(), &args.out, &options)
    };
    let report = run().map_err(with_flags)?;
    print_summary(from, &args.out, &options, &report);
    Ok(())
}

/// The library's options from the flags.
fn options(layout: Layout, args: &Args) -> Result<PrepareOptions> {
    let split = match (args.all_train, args.test_every, args.test_from) {
        (true, _, _) => Some(SplitRule::AllTrain),
        (_, Some(0), _) => bail!("--test-every must be at least 1"),
        (_, Some(period), _) => Some(SplitRule::TestEvery(period)),
        (_, _, Some(first)) => Some(SplitRule::TestFromIndex(first)),
        _ => None,
    };
    let layout = DataLayout::from(layout);
    if split.is_some() && !layout.takes_split_rule() {
        bail!(
            "--test-every, --test-from and --all-train are for tosca and scape: faust has its \
             fixed split (train 0–79, test 80–99) and generic takes the split from --labels"
        );
    }
    if args.labels.is_some() && layout != DataLayout::Generic {
        bail!(
            "--labels is for --layout generic; the {layout} layout labels shapes by their file names"
        );
    }
    let vertices = args.vertices.unwrap_or(DEFAULT_VERTICES);
    if vertices == 0 {
        bail!("--vertices must be positive");
    }
    Ok(PrepareOptions {
        labels: args.labels.clone(),
        split,
        faces_from: args.faces_from.clone(),
        split_pinched: args.split_pinched,
        name: args.name.clone(),
        format: args.format.into(),
        force: args.force,
        targets: !args.no_targets,
        up_axis: args.up_axis.map(usize::from),
        vertices,
        ..PrepareOptions::new(layout)
    })
}

/// The library's error, with the flag that is the remedy where there is one.
fn with_flags(error: PrepareError) -> anyhow::Error {
    match error {
        PrepareError::InputNotADirectory { path } => {
            anyhow!("{}: not a directory (--from)", path.display())
        }
        PrepareError::Overlap { from, out } => anyhow!(
            "--out {} and --from {} overlap; the input directory is only read, write the dataset \
             elsewhere",
            out.display(),
            from.display()
        ),
        PrepareError::OutputNotADirectory { out } => {
            anyhow!("{}: exists and is not a directory (--out)", out.display())
        }
        PrepareError::OutputNotEmpty { out } => anyhow!(
            "{}: is not empty and holds no dataset (no dataset.toml); pass --force to write the \
             dataset into it anyway (nothing there is removed, files of the same names are \
             overwritten)",
            out.display()
        ),
        PrepareError::ForeignDataset { out } => anyhow!(
            "{}: holds a dataset that `limp prepare --from` did not write (dataset.toml but no \
             prepare.json); pass --force to write into it anyway (nothing there is removed; \
             dataset.toml and files of the same names are overwritten)",
            out.display()
        ),
        PrepareError::LabelsMissing => anyhow!(
            "--layout generic needs --labels FILE (one shape per line: file style pose [train|test])"
        ),
        PrepareError::InvalidMesh { error }
            if matches!(error.inner(), MeshError::NonManifoldVertex { .. }) =>
        {
            anyhow!(
                "{error} (--split-pinched gives each fan of faces its own copy of the vertex, the \
                 same on every shape)"
            )
        }
        PrepareError::InvalidFacesFile { error } => {
            anyhow!("--faces-from: not a valid connectivity: {error}")
        }
        PrepareError::FacesFileVertexCount { path, found, faces_from, expected } => anyhow!(
            "{}: {found} vertices, but --faces-from {} has {expected}; its faces need the same \
             vertices",
            path.display(),
            faces_from.display()
        ),
        PrepareError::InvalidReplacedFaces { faces_from: Some(file), error } => anyhow!(
            "the faces of --faces-from {} do not make a valid mesh of every shape: {error}",
            file.display()
        ),
        PrepareError::Data(error)
            if matches!(
                *error,
                DataError::FacesMismatch { .. } | DataError::FaceCountMismatch { .. }
            ) =>
        {
            anyhow!("{error}; --faces-from FILE gives every shape the faces of FILE")
        }
        other => anyhow::Error::new(other),
    }
}

fn print_summary(from: &Path, out: &Path, options: &PrepareOptions, report: &PrepareReport) {
    let layout = options.layout;
    let PrepareReport {
        manifest,
        input_faces,
        decimated_vertices,
        output_faces,
        kept_vertices,
        reduction,
        quality,
        connectivity,
        targets,
        stages,
    } = report;
    let train = manifest.indices_of(Split::Train).len();
    let test = manifest.indices_of(Split::Test).len();
    println!("prepared {} ({layout} layout) → {}", from.display(), out.display());
    println!();
    println!("{:<22}{:>14}{:>14}", "", "before", "after");
    let row = |label: &str, before: String, after: String| {
        println!("{label:<22}{before:>14}{after:>14}");
    };
    let split = format!("{train} / {test}");
    row("shapes (train / test)", split.clone(), split);
    let input_vertices = connectivity.num_input_vertices.to_string();
    row("vertices", input_vertices, kept_vertices.len().to_string());
    row("faces", input_faces.to_string(), output_faces.to_string());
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
            "pinched vertices split (--split-pinched): {} (vertex {}), {} copies added, \
             {decimated_vertices} vertices to decimate",
            connectivity.pinched.len(),
            named.join(", "),
            connectivity.num_copies(),
        );
    }
    match *reduction {
        Reduction::Copied => println!(
            "copied without decimating: the input has {decimated_vertices} vertices, at or below \
             --vertices {}",
            options.vertices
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
    for (name, elapsed) in stages {
        println!("{name:<22}{:>12.3} s", elapsed.as_secs_f64());
        total += *elapsed;
    }
    println!("{:<22}{:>12.3} s", "total", total.as_secs_f64());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_options_follow_the_layout() {
        let args = |layout: &str, extra: &[&str]| {
            #[derive(clap::Parser)]
            struct Wrapper {
                #[command(flatten)]
                args: Args,
            }
            let mut all = vec!["limp", "--from", "raw", "--layout", layout, "--out", "data"];
            all.extend(extra);
            <Wrapper as clap::Parser>::try_parse_from(all).unwrap().args
        };
        let split = |layout: Layout, extra: &[&str]| {
            let name = format!("{}", DataLayout::from(layout));
            options(layout, &args(&name, extra)).map(|options| options.split)
        };
        assert_eq!(split(Layout::Tosca, &[]).unwrap(), None);
        assert_eq!(
            split(Layout::Scape, &["--test-every", "3"]).unwrap(),
            Some(SplitRule::TestEvery(3))
        );
        assert_eq!(
            split(Layout::Tosca, &["--test-from", "7"]).unwrap(),
            Some(SplitRule::TestFromIndex(7))
        );
        assert_eq!(split(Layout::Tosca, &["--all-train"]).unwrap(), Some(SplitRule::AllTrain));
        assert!(split(Layout::Tosca, &["--test-every", "0"]).is_err());
        assert!(split(Layout::Generic, &["--test-every", "3"]).is_err());
        let faust = split(Layout::Faust, &["--test-from", "7"]).unwrap_err().to_string();
        assert!(faust.contains("fixed split"), "{faust}");
        let vertices = options(Layout::Faust, &args("faust", &["--vertices", "300"])).unwrap();
        assert_eq!((vertices.vertices, vertices.targets), (300, true));
        assert_eq!(vertices.layout, DataLayout::Faust);
    }
}
