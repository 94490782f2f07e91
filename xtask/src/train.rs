//! `cargo xtask train`: build the release `limp` binary, prepare the embedded procedural
//! dataset when it is missing (`crate::prepare`), and train with a default config, writing
//! everything under `target/limp/`.

use crate::prepare::prepare_procedural;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The default dataset, under the target directory: the procedural family (4 styles × 5 poses,
/// ~1 000 vertices). The folder names the generator version (`limp_data::GENERATOR_VERSION`),
/// so that a dataset written by an older generator is not reused.
pub const DEFAULT_DATASET: &str = "limp/data/procedural-v2";

/// The main job's config: the `procedural` recipe of limp-train — the `small` preset on the
/// released schedule at 5 % of its length (2 500 steps), geodesic terms on 64 sampled source
/// rows per decoded shape.
pub const DEFAULT_CONFIG: &str = include_str!("../../crates/limp-train/recipes/procedural.toml");

/// `--quick`: the `procedural-quick` recipe — the same terms and phases at 0.4 % of the
/// released length (200 steps), fewer sampled rows; for CI and a first look.
pub const QUICK_CONFIG: &str =
    include_str!("../../crates/limp-train/recipes/procedural-quick.toml");

/// The recipe for FAUST registrations (`limp prepare --layout faust`).
pub const FAUST_CONFIG: &str = include_str!("../../crates/limp-train/recipes/faust.toml");

/// The text of recipe `name` (the names `limp train --recipe` takes).
pub fn recipe_text(name: &str) -> Result<&'static str> {
    Ok(match name {
        "procedural" => DEFAULT_CONFIG,
        "procedural-quick" => QUICK_CONFIG,
        "faust" => FAUST_CONFIG,
        other => bail!("unknown recipe `{other}` (known: procedural, procedural-quick, faust)"),
    })
}

/// The recipe of a dataset directory: `faust` when its `dataset.toml` says `layout = "faust"`,
/// else the procedural one (`quick` picks its short form).
pub fn dataset_recipe(dataset: &Path, quick: bool) -> Result<&'static str> {
    let path = dataset.join("dataset.toml");
    let layout = match std::fs::read_to_string(&path) {
        Ok(text) => {
            let value: toml::Value =
                toml::from_str(&text).with_context(|| format!("reading {}", path.display()))?;
            value.get("layout").and_then(|l| l.as_str()).map(str::to_string)
        }
        Err(_) => None,
    };
    Ok(match (layout.as_deref(), quick) {
        (Some("faust"), false) => FAUST_CONFIG,
        (_, true) => QUICK_CONFIG,
        _ => DEFAULT_CONFIG,
    })
}

/// `text` with every `KEY = …` line of `key` set to `KEY = "value"`; `None` when it has none.
pub fn with_setting(text: &str, key: &str, value: &str) -> Option<String> {
    let is_setting = |line: &str| line.trim_start().starts_with(&format!("{key} ="));
    text.lines().any(is_setting).then(|| {
        let lines: Vec<String> =
            text.lines()
                .map(|line| {
                    if is_setting(line) { format!("{key} = \"{value}\"") } else { line.to_string() }
                })
                .collect();
        lines.join("\n") + "\n"
    })
}

/// `text` with its `[model] preset` line set to `preset` (unchanged when it names none).
pub fn with_preset(text: &str, preset: &str) -> String {
    with_setting(text, "preset", preset).unwrap_or_else(|| text.to_string())
}

/// Options of `cargo xtask train`.
#[derive(Debug, Default)]
pub struct TrainArgs {
    dataset: Option<PathBuf>,
    preset: Option<String>,
    recipe: Option<String>,
    config: Option<PathBuf>,
    quick: bool,
    resume: Option<PathBuf>,
}

impl TrainArgs {
    /// Parses the arguments that follow `train`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut out = Self::default();
        let mut it = args.iter();
        while let Some(a) = it.next() {
            let mut value =
                |name: &str| it.next().cloned().with_context(|| format!("{name} needs a value"));
            match a.as_str() {
                "--dataset" => out.dataset = Some(value("--dataset")?.into()),
                "--preset" => out.preset = Some(value("--preset")?),
                "--recipe" => out.recipe = Some(value("--recipe")?),
                "--config" => out.config = Some(value("--config")?.into()),
                "--resume" => out.resume = Some(value("--resume")?.into()),
                "--quick" => out.quick = true,
                other => bail!(
                    "unknown train option `{other}` (known: --dataset DIR, --recipe NAME, --preset NAME, --config FILE, --quick, --resume RUN_DIR)"
                ),
            }
        }
        Ok(out)
    }
}

/// Builds `limp` in release mode and returns its path.
pub fn build_limp(root: &Path) -> Result<PathBuf> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(root)
        .args(["build", "--release", "--package", "limp-cli", "--bin", "limp"])
        .status()
        .context("running cargo build")?;
    if !status.success() {
        bail!("building the release `limp` binary failed");
    }
    Ok(target_dir(root).join("release").join("limp"))
}

/// The cargo target directory.
pub fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"))
}

/// Runs `limp` with `args`, echoing the command line; fails when it fails.
pub fn run(limp: &Path, args: &[&str]) -> Result<()> {
    eprintln!("xtask: {} {}", limp.display(), args.join(" "));
    let status = Command::new(limp)
        .args(args)
        .status()
        .with_context(|| format!("running {}", limp.display()))?;
    if !status.success() {
        bail!("`limp {}` failed ({status})", args.first().copied().unwrap_or(""));
    }
    Ok(())
}

/// `cargo xtask train ...`.
pub fn train(root: &Path, args: &TrainArgs) -> Result<()> {
    let limp = build_limp(root)?;
    let base = target_dir(root).join("limp");
    let dataset = match &args.dataset {
        Some(d) => d.clone(),
        None => {
            let d = target_dir(root).join(DEFAULT_DATASET);
            prepare_procedural(&limp, &d)?;
            d
        }
    };
    if let Some(run_dir) = &args.resume {
        return run(
            &limp,
            &[
                "train",
                "--data",
                &dataset.to_string_lossy(),
                "--out",
                &run_dir.to_string_lossy(),
                "--resume",
            ],
        );
    }
    let name = if args.quick { "quick" } else { "train" };
    let run_dir = next_free(&base, name);
    std::fs::create_dir_all(&base)?;
    let config = match &args.config {
        Some(c) => c.clone(),
        None => {
            let mut text = match &args.recipe {
                Some(name) => recipe_text(name)?,
                None => dataset_recipe(&dataset, args.quick)?,
            }
            .to_string();
            if let Some(preset) = &args.preset {
                text = with_preset(&text, preset);
            }
            let path =
                base.join(format!("{}.toml", run_dir.file_name().unwrap().to_string_lossy()));
            std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
            path
        }
    };
    run(
        &limp,
        &[
            "train",
            "--config",
            &config.to_string_lossy(),
            "--data",
            &dataset.to_string_lossy(),
            "--out",
            &run_dir.to_string_lossy(),
        ],
    )?;
    eprintln!("xtask: run written to {}", run_dir.display());
    Ok(())
}

/// `base/name-001`, `base/name-002`, …: the first that does not exist.
fn next_free(base: &Path, name: &str) -> PathBuf {
    (1..)
        .map(|k| base.join(format!("{name}-{k:03}")))
        .find(|p| !p.exists())
        .expect("an unbounded range")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_names_never_overwrite() {
        let base = std::env::temp_dir().join(format!("limp-xtask-{}", std::process::id()));
        std::fs::create_dir_all(base.join("train-001")).unwrap();
        std::fs::create_dir_all(base.join("train-002")).unwrap();
        assert_eq!(next_free(&base, "train"), base.join("train-003"));
        assert_eq!(next_free(&base, "quick"), base.join("quick-001"));
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn argument_errors_are_clear() {
        let e = TrainArgs::parse(&["--frobnicate".into()]).unwrap_err().to_string();
        assert!(e.contains("--frobnicate") && e.contains("--quick"), "{e}");
        let e = TrainArgs::parse(&["--dataset".into()]).unwrap_err().to_string();
        assert!(e.contains("--dataset needs a value"), "{e}");
        let a = TrainArgs::parse(&["--quick".into(), "--preset".into(), "coma".into()]).unwrap();
        assert!(a.quick && a.preset.as_deref() == Some("coma"));
        let a = TrainArgs::parse(&["--recipe".into(), "faust".into()]).unwrap();
        assert_eq!(a.recipe.as_deref(), Some("faust"));
        assert!(recipe_text("fast").unwrap_err().to_string().contains("faust"));
    }

    #[test]
    fn the_dataset_layout_picks_the_recipe_and_presets_replace_the_line() {
        let dir = std::env::temp_dir().join(format!("limp-xtask-recipe-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let manifest = dir.join("dataset.toml");
        std::fs::write(&manifest, "version = 1\nname = \"x\"\nlayout = \"faust\"\n").unwrap();
        assert_eq!(dataset_recipe(&dir, false).unwrap(), FAUST_CONFIG);
        assert_eq!(dataset_recipe(&dir, true).unwrap(), QUICK_CONFIG);
        std::fs::write(&manifest, "version = 1\nname = \"x\"\nlayout = \"procedural\"\n").unwrap();
        assert_eq!(dataset_recipe(&dir, false).unwrap(), DEFAULT_CONFIG);
        std::fs::remove_dir_all(&dir).unwrap();
        // A missing dataset (the default one, not yet prepared) is the procedural family.
        assert_eq!(dataset_recipe(&dir, false).unwrap(), DEFAULT_CONFIG);
        let coma = with_preset(DEFAULT_CONFIG, "coma");
        assert!(coma.contains("preset = \"coma\"") && !coma.contains("preset = \"small\""));
        assert_eq!(coma.lines().count(), DEFAULT_CONFIG.lines().count());
    }
}
