//! `limp train`: trains a LIMP model on a dataset directory, with a progress bar, a JSONL
//! metrics log, atomic checkpoints, `--resume`, and Ctrl-C that saves a checkpoint.

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use limp_data::Split;
use limp_train::{
    Recipe, Start, StepLog, TrainConfig, TrainObserver, TrainOutcome, Trainer, trainer,
};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Arguments of `limp train`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Training config (TOML). Without it and without --recipe: the recipe of the dataset's
    /// layout (faust, procedural), else the defaults.
    #[arg(long, conflicts_with = "recipe")]
    pub config: Option<PathBuf>,
    /// A named recipe (procedural, procedural-quick, faust) instead of --config.
    #[arg(long, value_name = "NAME")]
    pub recipe: Option<String>,
    /// Dataset directory (holds dataset.toml).
    #[arg(long)]
    pub data: PathBuf,
    /// Run directory: checkpoint, train.toml, metrics.jsonl, summary.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Stop after this many steps in total (the schedule's length otherwise).
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Continue the run in --out from its checkpoint (on the data it was trained on).
    #[arg(long)]
    pub resume: bool,
    /// With --resume: continue on data other than the run's (its fingerprint is replaced).
    #[arg(long, requires = "resume")]
    pub allow_other_data: bool,
}

/// Runs `limp train`.
pub fn run(args: Args) -> Result<()> {
    let config = match (&args.config, &args.recipe) {
        (Some(path), _) => TrainConfig::read(path)?,
        (None, Some(name)) => {
            let recipe = Recipe::from_name(name).map_err(anyhow::Error::msg)?;
            eprintln!("config: recipe `{}`", recipe.name());
            recipe.config()?
        }
        (None, None) if args.resume => {
            let path = args.out.join("train.toml");
            TrainConfig::read(&path)
                .with_context(|| "resuming without --config reads the run's own train.toml")?
        }
        (None, None) => {
            let manifest = limp_data::DatasetManifest::read(&args.data)?;
            match manifest.layout.as_deref().and_then(Recipe::for_layout) {
                Some(recipe) => {
                    eprintln!(
                        "config: recipe `{}` (the dataset's layout; --config or --recipe to choose another)",
                        recipe.name()
                    );
                    recipe.config()?
                }
                None => TrainConfig::default(),
            }
        }
    };
    let started = Instant::now();
    let (data, report) = limp_train::load_training_set(&args.data, Split::Train)?;
    eprintln!(
        "data: {} training shapes of {} vertices from {} ({} target matrices cached, {} computed) in {:.1} s",
        report.shapes,
        report.vertices,
        args.data.display(),
        report.cached,
        report.computed,
        started.elapsed().as_secs_f64()
    );
    let start = match (args.resume, args.allow_other_data) {
        (false, _) => Start::New,
        (true, false) => Start::Resume,
        (true, true) => Start::ResumeOnOtherData,
    };
    let mut trainer = Trainer::start(config, data, &args.out, start).map_err(with_flags)?;
    limp_train::record_dataset(&args.out, &args.data)?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                eprintln!("second Ctrl-C: exiting without a checkpoint");
                std::process::exit(130);
            }
            eprintln!(
                "Ctrl-C: finishing the current step and writing a checkpoint (again to abort)"
            );
        })
        .context("installing the Ctrl-C handler")?;
    }
    let mut progress =
        Progress::new(trainer.schedule().phases.iter().map(|p| p.name.clone()).collect());
    let outcome = trainer.run(args.iterations, &stop, &mut progress);
    progress.bar.finish_and_clear();
    let outcome = outcome?;
    // A run of zero steps (`--iterations 0` on a new run) has no log yet.
    let metrics = trainer.paths().metrics();
    let logs = if metrics.exists() { trainer::read_metrics(&metrics)? } else { Vec::new() };
    let summary = summarize(&logs);
    print!("{}", summary.table);
    std::fs::write(args.out.join("summary.json"), serde_json::to_string_pretty(&summary.json)?)
        .with_context(|| format!("writing {}", args.out.join("summary.json").display()))?;
    match outcome {
        TrainOutcome::Finished { steps } => println!(
            "finished {steps} steps in {:.1} s; checkpoint {}",
            started.elapsed().as_secs_f64(),
            trainer.paths().checkpoint().display()
        ),
        TrainOutcome::Interrupted { steps } => {
            println!(
                "interrupted after {steps} steps; resume with --resume --out {}",
                args.out.display()
            );
            // The checkpoint is written, but the run did not finish: `limp train && limp eval`
            // must not go on as if it had (130 = 128 + SIGINT, as shells report it).
            use std::io::Write;
            std::io::stdout().flush().context("flushing the summary")?;
            std::process::exit(130);
        }
    }
    Ok(())
}

/// The progress bar (drawn only on a terminal; otherwise a line every 10 % of the run).
struct Progress {
    bar: ProgressBar,
    phases: Vec<String>,
    total: u64,
    last_line: u64,
}

impl Progress {
    fn new(phases: Vec<String>) -> Self {
        let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix:>16} [{bar:30}] {pos}/{len} {msg} {per_sec} ETA {eta}",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        Self { bar, phases, total: 0, last_line: 0 }
    }
}

impl TrainObserver for Progress {
    fn started(&mut self, start_step: u64, total_steps: u64) {
        self.total = total_steps;
        self.bar.set_length(total_steps);
        self.bar.set_position(start_step);
        self.last_line = start_step;
        eprintln!("training steps {start_step}..{total_steps}");
    }

    fn step(&mut self, log: &StepLog) {
        let terms: Vec<String> =
            log.terms.iter().map(|t| format!("{}={:.4}", short(&t.name), t.value)).collect();
        let message = format!("loss={:.4} {}", log.total, terms.join(" "));
        self.bar.set_prefix(self.phases.get(log.phase).cloned().unwrap_or_default());
        self.bar.set_position(log.step);
        self.bar.set_message(message.clone());
        if let Some(problem) = &log.problem {
            self.message(&format!("step {}: {problem}", log.step));
        }
        if self.bar.is_hidden()
            && (log.step >= self.last_line + (self.total / 10).max(1) || log.step == self.total)
        {
            self.last_line = log.step;
            eprintln!(
                "step {}/{} [{}] {message} ({:.3} s/step)",
                log.step, self.total, log.phase_name, log.seconds
            );
        }
    }

    fn message(&mut self, text: &str) {
        // A hidden bar (no terminal: CI, a log file) prints nothing of its own.
        if self.bar.is_hidden() {
            eprintln!("{text}");
        } else {
            self.bar.println(text);
        }
    }
}

fn short(term: &str) -> &str {
    limp_train::schedule::TermKind::from_name(term).map_or(term, |k| k.abbreviation())
}

struct Summary {
    table: String,
    json: serde_json::Value,
}

/// Per phase: steps, steps/s, and the split of a step's time between network and losses.
fn summarize(logs: &[StepLog]) -> Summary {
    let mut phases: BTreeMap<usize, (String, Vec<&StepLog>)> = BTreeMap::new();
    for log in logs {
        phases.entry(log.phase).or_insert_with(|| (log.phase_name.clone(), Vec::new())).1.push(log);
    }
    let mut table = String::from(
        "\n| phase | steps | steps/s | s/step | network | losses (incl. geodesics) | final loss |\n|---|---|---|---|---|---|---|\n",
    );
    let mut json = Vec::new();
    for (index, (name, logs)) in &phases {
        let seconds: f64 = logs.iter().map(|l| l.seconds).sum();
        let loss: f64 = logs.iter().map(|l| l.loss_seconds).sum();
        let network: f64 = logs.iter().map(|l| l.network_seconds).sum();
        let per_step = seconds / logs.len() as f64;
        let last = logs.last().map_or(f64::NAN, |l| l.total);
        table.push_str(&format!(
            "| {index} {name} | {} | {:.2} | {per_step:.3} | {:.0} % | {:.0} % | {last:.4} |\n",
            logs.len(),
            1.0 / per_step,
            100.0 * network / seconds,
            100.0 * loss / seconds,
        ));
        json.push(serde_json::json!({
            "phase": index, "name": name, "steps": logs.len(), "seconds": seconds,
            "network_seconds": network, "loss_seconds": loss, "final_loss": last,
        }));
    }
    Summary { table, json: serde_json::json!({ "phases": json }) }
}

/// The library's error, with the flag that is the remedy where there is one.
fn with_flags(error: limp_train::TrainError) -> anyhow::Error {
    match error {
        limp_train::TrainError::RunExists { dir } => anyhow::anyhow!(
            "{} already holds a run; pass --resume to continue it or choose another directory",
            dir.display()
        ),
        limp_train::TrainError::ConfigChanged { config } => anyhow::anyhow!(
            "--resume needs the run's own config, but {} differs from the one given",
            config.display()
        ),
        other => other.into(),
    }
}
