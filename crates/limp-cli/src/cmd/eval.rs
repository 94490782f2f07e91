//! `limp eval`: measures a trained run (interpolation, disentanglement and reconstruction
//! errors, per-vertex distortion; DESIGN.md §8) and draws its figures.

use anyhow::{Context, Result};
use limp_eval::figures::{self, FigureOptions};
use limp_eval::metrics::{self, EvalData, EvalOptions, EvalSplit};
use limp_train::TrainedModel;
use std::path::PathBuf;
use std::time::Instant;

use super::checks;

/// Arguments of `limp eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Run directory written by `limp train`.
    #[arg(long)]
    pub run: PathBuf,
    /// Dataset directory (default: the one the run recorded in dataset.json).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Output directory (default: RUN/eval).
    #[arg(long, short = 'o')]
    pub out: Option<PathBuf>,
    /// Shapes whose pairs the interpolation error uses (the test split alone may hold no
    /// same-style pair: the procedural family holds out one pose per style).
    #[arg(long, value_enum, default_value_t = SplitArg::All)]
    pub split: SplitArg,
    /// At most this many interpolation pairs.
    #[arg(long, default_value_t = 24)]
    pub max_pairs: usize,
    /// Title of the report section (default: the run directory's name).
    #[arg(long)]
    pub title: Option<String>,
    /// Camera yaw about the up axis, degrees.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub yaw: f64,
    /// Camera elevation, degrees.
    #[arg(long, default_value_t = 15.0, allow_hyphen_values = true)]
    pub pitch: f64,
    /// The data's up axis (0 = x, 1 = y, 2 = z); default: the run's config.
    #[arg(long)]
    pub up_axis: Option<usize>,
    /// Skip the PNG and PLY figures.
    #[arg(long)]
    pub no_figures: bool,
}

/// `--split`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum SplitArg {
    /// Shapes held out of training.
    Test,
    /// Training shapes.
    Train,
    /// Every shape.
    All,
}

/// Runs `limp eval`.
pub fn run(args: Args) -> Result<()> {
    let started = Instant::now();
    // === Arguments and the output folder, before the run is opened and measured.
    checks::finite("--yaw", args.yaw)?;
    checks::finite("--pitch", args.pitch)?;
    checks::up_axis("--up-axis", args.up_axis)?;
    let out = args.out.clone().unwrap_or_else(|| args.run.join("eval"));
    checks::output_folder("--out", &out)?;

    let mut model = TrainedModel::open(&args.run, args.data.as_deref())?;
    let data_dir = model
        .dataset_dir()
        .map(PathBuf::from)
        .with_context(|| format!("{} records no dataset; pass --data", args.run.display()))?;
    let data = EvalData::load(&data_dir)?;
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let options = EvalOptions {
        split: match args.split {
            SplitArg::Test => EvalSplit::Test,
            SplitArg::Train => EvalSplit::Train,
            SplitArg::All => EvalSplit::All,
        },
        max_pairs: args.max_pairs,
        ..EvalOptions::default()
    };
    let report = limp_eval::evaluate(&mut model, &data, &options)?;
    let title = args.title.clone().unwrap_or_else(|| {
        args.run.file_name().map_or("evaluation".into(), |n| n.to_string_lossy().into_owned())
    });
    let markdown = limp_eval::report::to_markdown(&report, &title);
    let json = serde_json::json!({
        "run": std::path::absolute(&args.run)?,
        "dataset": data_dir,
        "report": report,
        "definitions": {
            "interpolation_error": limp_eval::report::INTERPOLATION_DEFINITION,
            "interpolation_error_decoded_endpoints": limp_eval::report::DECODED_ENDPOINTS_DEFINITION,
            "endpoint_geodesic_error": limp_eval::report::ENDPOINTS_DEFINITION,
            "distortion": limp_eval::report::DISTORTION_DEFINITION,
            "disentanglement_error": limp_eval::report::DISENTANGLEMENT_DEFINITION,
            "reconstruction_error": limp_eval::report::RECONSTRUCTION_DEFINITION,
            "frame": limp_eval::report::FRAME_DEFINITION,
        },
    });
    let metrics_path = out.join("metrics.json");
    checks::write_file(&metrics_path, serde_json::to_string_pretty(&json)?.as_bytes())?;
    let markdown_path = out.join("eval.md");
    checks::write_file(&markdown_path, markdown.as_bytes())?;
    print!("{markdown}");
    let measured = started.elapsed().as_secs_f64();

    if !args.no_figures {
        let figure_options = FigureOptions {
            view: limp_render::View {
                yaw_degrees: args.yaw,
                pitch_degrees: args.pitch,
                up_axis: args.up_axis.unwrap_or(model.train_config().resolved_up_axis(None)),
            },
            ..FigureOptions::default()
        };
        let mut written = vec![figures::write_inputs(&data, &out, &figure_options)?];
        let (pairs, _, _) = metrics::interpolation_pairs(&data, options.split);
        let isometric = pairs.iter().find(|&&(i, j)| data.shapes[i].style == data.shapes[j].style);
        let other = pairs.iter().find(|&&(i, j)| data.shapes[i].style != data.shapes[j].style);
        for &pair in isometric.into_iter().chain(other) {
            written.push(figures::write_interpolation_figure(
                &mut model,
                &data,
                pair,
                &out,
                &figure_options,
            )?);
        }
        written.push(figures::write_style_pose_grid(&mut model, &data, &out, &figure_options)?);
        let metrics_log = args.run.join("metrics.jsonl");
        if metrics_log.exists() {
            let logs = limp_train::trainer::read_metrics(&metrics_log)?;
            written.push(figures::write_loss_curves(&logs, &out, 25)?);
        }
        println!();
        for path in &written {
            println!("figure: {}", path.display());
        }
    }
    println!(
        "\nwrote {} and {} ({:.1} s measuring, {:.1} s in all)",
        metrics_path.display(),
        markdown_path.display(),
        measured,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
