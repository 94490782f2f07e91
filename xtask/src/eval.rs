//! `cargo xtask eval`: evaluates a run with the release `limp eval`, or (`--ablation`) trains
//! and evaluates the three variants of the paper's Table 1 — a plain VAE (reconstruction +
//! KL), then with Euclidean priors, then with geodesic priors (LIMP) — on the same data and
//! seed, and writes the comparison table.

use crate::prepare::prepare_procedural;
use crate::train::{
    DEFAULT_DATASET, FAUST_CONFIG, build_limp, dataset_recipe, recipe_text, run, target_dir,
    with_setting,
};
use anyhow::{Context, Result, bail};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The ablation variants: (directory name, label in the table, `schedule.priors`).
pub const VARIANTS: [(&str, &str, &str); 3] = [
    ("plain", "plain VAE (recon + KL)", "none"),
    ("euclidean", "+ Euclidean priors", "euclidean"),
    ("geodesic", "+ geodesic priors (LIMP)", "all"),
];

/// Options of `cargo xtask eval`.
#[derive(Debug, Default, PartialEq)]
pub struct EvalArgs {
    run: Option<PathBuf>,
    data: Option<PathBuf>,
    ablation: bool,
    quick: bool,
    out: Option<PathBuf>,
    recipe: Option<String>,
    split: Option<String>,
}

impl EvalArgs {
    /// Parses the arguments that follow `eval`.
    pub fn parse(args: &[String]) -> Result<Self> {
        let mut out = Self::default();
        let mut it = args.iter();
        while let Some(a) = it.next() {
            let mut value =
                |name: &str| it.next().cloned().with_context(|| format!("{name} needs a value"));
            match a.as_str() {
                "--run" => out.run = Some(value("--run")?.into()),
                "--data" | "--dataset" => out.data = Some(value("--data")?.into()),
                "--out" => out.out = Some(value("--out")?.into()),
                "--ablation" => out.ablation = true,
                "--quick" => out.quick = true,
                "--recipe" => out.recipe = Some(value("--recipe")?),
                "--split" => out.split = Some(value("--split")?),
                other => bail!(
                    "unknown eval option `{other}` (known: --run RUN_DIR|latest, --data DIR, --ablation, --quick, --recipe NAME, --split test|train|all, --out DIR)"
                ),
            }
        }
        if out.ablation == out.run.is_some() {
            bail!("cargo xtask eval needs either --run RUN_DIR or --ablation");
        }
        Ok(out)
    }
}

/// `cargo xtask eval ...`.
pub fn eval(root: &Path, args: &EvalArgs) -> Result<()> {
    let limp = build_limp(root)?;
    if let Some(run_dir) = &args.run {
        let run_dir = if run_dir.as_os_str() == "latest" {
            latest_run(&target_dir(root).join("limp"))?
        } else {
            run_dir.clone()
        };
        let mut command = vec!["eval".to_string(), "--run".into(), run_dir.display().to_string()];
        if let Some(data) = &args.data {
            command.extend(["--data".into(), data.display().to_string()]);
        }
        if let Some(out) = &args.out {
            command.extend(["--out".into(), out.display().to_string()]);
        }
        if let Some(split) = &args.split {
            command.extend(["--split".into(), split.clone()]);
        }
        let command: Vec<&str> = command.iter().map(String::as_str).collect();
        return run(&limp, &command);
    }
    ablation(root, &limp, args)
}

/// The run under `base` whose checkpoint was written last (`--run latest`).
pub fn latest_run(base: &Path) -> Result<PathBuf> {
    let mut best: Option<(std::time::SystemTime, PathBuf)> = None;
    let entries = std::fs::read_dir(base).with_context(|| format!("reading {}", base.display()))?;
    for entry in entries {
        let dir = entry?.path();
        let checkpoint = dir.join("checkpoint.safetensors");
        if let Ok(modified) = checkpoint.metadata().and_then(|m| m.modified())
            && best.as_ref().is_none_or(|(t, _)| modified > *t)
        {
            best = Some((modified, dir));
        }
    }
    best.map(|(_, dir)| dir)
        .with_context(|| format!("no run with a checkpoint under {}", base.display()))
}

/// The config of one variant: a recipe's config with `schedule.priors` set (its `priors` line
/// replaced when it has one, else added at the top of `[schedule]`).
pub fn variant_config(base: &str, priors: &str) -> String {
    with_setting(base, "priors", priors).unwrap_or_else(|| {
        base.replace("[schedule]\n", &format!("[schedule]\npriors = \"{priors}\"\n"))
    })
}

fn ablation(root: &Path, limp: &Path, args: &EvalArgs) -> Result<()> {
    let base = target_dir(root).join("limp");
    let dataset = match &args.data {
        Some(d) => d.clone(),
        None => {
            let d = target_dir(root).join(DEFAULT_DATASET);
            prepare_procedural(limp, &d)?;
            d
        }
    };
    let name = if args.quick { "ablation-quick" } else { "ablation" };
    let dir = match &args.out {
        Some(d) => d.clone(),
        None => (1..)
            .map(|k| base.join(format!("{name}-{k:03}")))
            .find(|p| !p.exists())
            .expect("an unbounded range"),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let base_config = match &args.recipe {
        Some(name) => recipe_text(name)?,
        None => dataset_recipe(&dataset, args.quick)?,
    };
    // FAUST is evaluated as the paper does: on the held-out subjects.
    let faust = base_config == FAUST_CONFIG;
    let split = args.split.clone().or_else(|| faust.then(|| "test".to_string()));
    let mut results = Vec::new();
    for (folder, label, priors) in VARIANTS {
        let run_dir = dir.join(folder);
        let config_path = dir.join(format!("{folder}.toml"));
        std::fs::write(&config_path, variant_config(base_config, priors))
            .with_context(|| format!("writing {}", config_path.display()))?;
        let command = train_command(&config_path, &dataset, &run_dir);
        let command: Vec<&str> = command.iter().map(String::as_str).collect();
        run(limp, &command)?;
        let train_seconds = training_seconds(&run_dir)?;
        let eval_dir = run_dir.join("eval");
        let mut command = vec![
            "eval".to_string(),
            "--run".into(),
            run_dir.display().to_string(),
            "--out".into(),
            eval_dir.display().to_string(),
            "--title".into(),
            label.to_string(),
        ];
        if let Some(split) = &split {
            command.extend(["--split".into(), split.clone()]);
        }
        let command: Vec<&str> = command.iter().map(String::as_str).collect();
        run(limp, &command)?;
        let metrics_path = eval_dir.join("metrics.json");
        let text = std::fs::read_to_string(&metrics_path)
            .with_context(|| format!("reading {}", metrics_path.display()))?;
        let metrics: Value = serde_json::from_str(&text)
            .with_context(|| format!("parsing {}", metrics_path.display()))?;
        results.push((folder, label, metrics, train_seconds));
    }
    let mut table = ablation_table(&results, &dataset, args.quick);
    if faust {
        table += PAPER_FAUST_ROWS;
    }
    let table_path = dir.join("ablation.md");
    std::fs::write(&table_path, &table)
        .with_context(|| format!("writing {}", table_path.display()))?;
    let json: Vec<Value> = results
        .iter()
        .map(|(folder, label, metrics, seconds)| {
            serde_json::json!({ "variant": folder, "label": label, "train_seconds": seconds, "metrics": metrics })
        })
        .collect();
    let json_path = dir.join("ablation.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    println!("{table}");
    eprintln!("xtask: ablation written to {}", dir.display());
    Ok(())
}

/// The paper's Table 1 on FAUST (Cosmo et al. 2020), for comparison with a FAUST ablation.
pub const PAPER_FAUST_ROWS: &str = "
The paper's Table 1, FAUST row (2 500 vertices; interpolation error: average geodesic
distortion; disentanglement error: average point-to-point distance, units not stated):

| variant | interpolation error | disentanglement error |
|---|---|---|
| VAE | 3.89e-2 | 7.16 |
| Ours Euc (Euclidean priors) | 5.08e-3 | 4.04 |
| Ours Geo (LIMP) | 3.82e-3 | 3.48 |
";

/// The `limp train` command of one variant. A run with a checkpoint is resumed: it goes on
/// where it stopped (an interruption, or a budget of `--iterations`, leaves a `summary.json` of
/// the steps so far) or, when it finished, trains no further step.
pub fn train_command(config: &Path, dataset: &Path, run_dir: &Path) -> Vec<String> {
    let mut command = vec![
        "train".to_string(),
        "--config".into(),
        config.display().to_string(),
        "--data".into(),
        dataset.display().to_string(),
        "--out".into(),
        run_dir.display().to_string(),
    ];
    if run_dir.join("checkpoint.safetensors").exists() {
        command.push("--resume".into());
    }
    command
}

/// A run's training time: the sum of its phases' seconds in `summary.json`, which `limp train`
/// computes from every step of `metrics.jsonl` — so a run resumed across sessions counts each
/// of its steps once, and a run trained before this command counts too.
pub fn training_seconds(run_dir: &Path) -> Result<f64> {
    let path = run_dir.join("summary.json");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let summary: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    summary["phases"]
        .as_array()
        .and_then(|phases| phases.iter().map(|p| p["seconds"].as_f64()).sum::<Option<f64>>())
        .with_context(|| format!("{} has no phases with their seconds", path.display()))
}

fn number(metrics: &Value, key: &str) -> Option<f64> {
    metrics["report"][key].as_f64()
}

fn reconstruction(metrics: &Value, test: bool) -> Option<f64> {
    let values: Vec<f64> = metrics["report"]["reconstruction"]
        .as_array()?
        .iter()
        .filter(|r| r["test"].as_bool() == Some(test))
        .filter_map(|r| r["percent_of_diameter"].as_f64())
        .collect();
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// The Markdown comparison of the variants, with the paper's expected ordering checked.
pub fn ablation_table(results: &[(&str, &str, Value, f64)], dataset: &Path, quick: bool) -> String {
    let show = |v: Option<f64>, scale: f64| {
        v.map_or_else(|| "–".into(), |v| format!("{:.2} %", scale * v))
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Ablation (paper Table 1) on {}{}\n",
        dataset.display(),
        if quick { ", quick schedule" } else { "" }
    );
    out += "| variant | interpolation error | same-style pairs | different-style pairs | against the decoded endpoints | at the endpoints (α = 0, 1) | distortion p90 | disentanglement error (no-swap baseline) | reconstruction train / test | training time |\n";
    out += "|---|---|---|---|---|---|---|---|---|---|\n";
    for (_, label, metrics, seconds) in results {
        let p90 = metrics["report"]["distortion"]["p90"].as_f64();
        let _ = writeln!(
            out,
            "| {label} | {} | {} | {} | {} | {} | {} | {} ({}) | {} / {} | {seconds:.0} s |",
            show(number(metrics, "interpolation_error"), 100.0),
            show(number(metrics, "interpolation_error_isometric"), 100.0),
            show(number(metrics, "interpolation_error_non_isometric"), 100.0),
            show(number(metrics, "interpolation_error_decoded_endpoints"), 100.0),
            show(number(metrics, "endpoint_geodesic_error"), 100.0),
            show(p90, 100.0),
            show(number(metrics, "disentanglement_percent"), 1.0),
            show(number(metrics, "disentanglement_baseline_percent"), 1.0),
            show(reconstruction(metrics, false), 1.0),
            show(reconstruction(metrics, true), 1.0),
        );
    }
    let errors: Vec<Option<f64>> =
        results.iter().map(|(_, _, m, _)| number(m, "interpolation_error")).collect();
    if let [Some(plain), Some(euclidean), Some(geodesic)] = errors[..] {
        let holds = geodesic < euclidean && euclidean < plain;
        let _ = writeln!(
            out,
            "\nExpected ordering on interpolation error (paper): geodesic < Euclidean < plain VAE — {}: {:.2} % vs {:.2} % vs {:.2} %.",
            if holds { "holds" } else { "does NOT hold" },
            100.0 * geodesic,
            100.0 * euclidean,
            100.0 * plain
        );
    }
    out += "\nSame data, seed, network and number of steps for every variant; only the loss terms \
differ (`schedule.priors`). Definitions of the metrics: each variant's `eval/eval.md`.\n";
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::{DEFAULT_CONFIG, QUICK_CONFIG};

    #[test]
    fn variants_differ_only_in_their_priors() {
        for (_, _, priors) in VARIANTS {
            let config = variant_config(DEFAULT_CONFIG, priors);
            assert!(config.contains(&format!("[schedule]\npriors = \"{priors}\"\n")), "{config}");
            assert_eq!(config.replace(&format!("priors = \"{priors}\"\n"), ""), DEFAULT_CONFIG);
        }
        assert!(variant_config(QUICK_CONFIG, "none").contains("priors = \"none\""));
        // A recipe that names its priors has that line replaced, not a second one added.
        let faust = variant_config(crate::train::FAUST_CONFIG, "euclidean");
        assert_eq!(faust.matches("priors =").count(), 1, "{faust}");
        assert!(faust.contains("priors = \"euclidean\""));
        assert_eq!(variant_config(crate::train::FAUST_CONFIG, "all"), crate::train::FAUST_CONFIG);
    }

    #[test]
    fn latest_is_the_last_checkpoint_written() {
        let base = std::env::temp_dir().join(format!("limp-xtask-latest-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        assert!(latest_run(&base).is_err());
        for name in ["train-002", "quick-001", "empty"] {
            std::fs::create_dir_all(base.join(name)).unwrap();
        }
        std::fs::write(base.join("train-002/checkpoint.safetensors"), b"a").unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        std::fs::write(base.join("quick-001/checkpoint.safetensors"), b"b").unwrap();
        assert_eq!(latest_run(&base).unwrap(), base.join("quick-001"));
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn a_variant_with_a_checkpoint_is_resumed_and_timed_from_its_summary() {
        let base = std::env::temp_dir().join(format!("limp-xtask-variant-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(&base).unwrap();
        let (config, data) = (Path::new("plain.toml"), Path::new("data"));
        let fresh = train_command(config, data, &base);
        let out = base.display().to_string();
        assert_eq!(fresh, ["train", "--config", "plain.toml", "--data", "data", "--out", &out]);
        // An interrupted run has a checkpoint and a summary of its steps so far: it goes on.
        std::fs::write(base.join("checkpoint.safetensors"), b"w").unwrap();
        assert_eq!(train_command(config, data, &base).last().unwrap(), "--resume");
        assert!(training_seconds(&base).is_err(), "no summary yet");
        std::fs::write(
            base.join("summary.json"),
            r#"{"phases": [{"name": "a", "seconds": 466.25}, {"name": "b", "seconds": 922.5}]}"#,
        )
        .unwrap();
        assert_eq!(training_seconds(&base).unwrap(), 1388.75);
        std::fs::write(base.join("summary.json"), r#"{"phases": [{"name": "a"}]}"#).unwrap();
        let e = training_seconds(&base).unwrap_err().to_string();
        assert!(e.contains("summary.json"), "{e}");
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn arguments_are_checked() {
        assert!(EvalArgs::parse(&[]).unwrap_err().to_string().contains("--ablation"));
        let e = EvalArgs::parse(&["--run".into(), "r".into(), "--ablation".into()]).unwrap_err();
        assert!(e.to_string().contains("either"), "{e}");
        let a = EvalArgs::parse(&["--ablation".into(), "--quick".into()]).unwrap();
        assert!(a.ablation && a.quick);
        assert!(EvalArgs::parse(&["--bogus".into()]).unwrap_err().to_string().contains("--bogus"));
    }

    #[test]
    fn the_table_checks_the_papers_ordering() {
        let metrics = |interp: f64| {
            serde_json::json!({ "report": {
                "interpolation_error": interp,
                "interpolation_error_decoded_endpoints": interp / 2.0,
                "endpoint_geodesic_error": interp / 4.0,
                "reconstruction": [{ "test": false, "percent_of_diameter": 1.0 }],
            }})
        };
        let results = vec![
            ("plain", "plain", metrics(0.05), 1.0),
            ("euclidean", "euclidean", metrics(0.03), 1.0),
            ("geodesic", "geodesic", metrics(0.02), 1.0),
        ];
        let table = ablation_table(&results, Path::new("data"), false);
        assert!(table.contains("— holds: 2.00 % vs 3.00 % vs 5.00 %"), "{table}");
        assert!(table.contains("| plain | 5.00 % |"), "{table}");
        assert!(table.contains("| – | 2.50 % | 1.25 % |"), "the endpoint columns: {table}");
        let mut swapped = results.clone();
        swapped[2].2 = metrics(0.04);
        assert!(ablation_table(&swapped, Path::new("data"), false).contains("does NOT hold"));
    }
}
