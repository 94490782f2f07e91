//! What the application subcommands (`encode`, `decode`, `interpolate`, `transfer`, `sample`,
//! `complete`) share: opening a run, naming shapes, the output directory, previews.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use limp_apps::output::PreviewOptions;
use limp_apps::shapes::{NamedShape, load_shape, training_codes};
use limp_train::TrainedModel;

use super::checks;

/// The largest preview panel side: the renderer's sample budget at its default 2 × 2
/// supersampling.
const MAX_PANEL_SIZE: u32 = 8192;

/// Arguments every application subcommand takes.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Run directory written by `limp train` (checkpoint.safetensors, train.toml, template.ply).
    pub run: PathBuf,
    /// Dataset directory to look shape names up in (default: the run's dataset.json).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Output directory (created if needed).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Side of each preview panel in pixels.
    #[arg(long, default_value_t = 200)]
    pub panel_size: u32,
    /// The up axis of the previews (0, 1, 2 = x, y, z; default: the run's train.toml).
    #[arg(long)]
    pub up_axis: Option<usize>,
}

impl RunArgs {
    /// Checks the shared options and the output directory, before anything is opened or made.
    pub fn check(&self) -> Result<()> {
        anyhow::ensure!(
            (1..=MAX_PANEL_SIZE).contains(&self.panel_size),
            "--panel-size {}: must be 1 to {MAX_PANEL_SIZE} pixels",
            self.panel_size
        );
        checks::up_axis("--up-axis", self.up_axis)?;
        checks::output_folder("--out", &self.out)
    }
}

/// The opened run, and the output directory made (after [`RunArgs::check`]). Subcommands check
/// their own options before calling this, so that a bad one writes nothing.
pub fn open(args: &RunArgs) -> Result<TrainedModel> {
    args.check()?;
    let model = TrainedModel::open(&args.run, args.data.as_deref())
        .with_context(|| format!("opening the run {}", args.run.display()))?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    Ok(model)
}

/// A shape named by a mesh file or by its name in the run's dataset.
pub fn shape(model: &TrainedModel, spec: &str) -> Result<NamedShape> {
    Ok(load_shape(spec, model.dataset_dir())?)
}

/// The codes of the run's training shapes (the statistics of sampling and completion).
pub fn dataset_codes(model: &mut TrainedModel) -> Result<Vec<(String, Vec<f32>)>> {
    let dir: PathBuf = model.dataset_dir().map(Path::to_path_buf).context(
        "the run records no dataset (dataset.json); pass --data DIR with its training shapes",
    )?;
    training_codes(model, &dir)
        .with_context(|| format!("encoding the training shapes of {}", dir.display()))
}

/// Preview options for this run: its up axis, `columns` panels per row.
pub fn preview_options(model: &TrainedModel, args: &RunArgs, columns: usize) -> PreviewOptions {
    PreviewOptions {
        size: args.panel_size,
        columns,
        up_axis: args.up_axis.unwrap_or(model.train_config().resolved_up_axis(None)),
    }
}

/// The run's template (its first training shape): the frame decodings are shown in.
pub fn template(args: &RunArgs) -> Result<Vec<[f64; 3]>> {
    let path = args.run.join("template.ply");
    let mesh =
        limp_mesh::read_mesh(&path).with_context(|| format!("reading {}", path.display()))?;
    Ok(mesh.positions)
}

/// `dir/name`.
pub fn written(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}
