//! `cargo xtask`: project automation for limp-rs (the matklad convention).
//!
//! Every subcommand builds what it needs in release mode and writes its outputs under
//! `target/`, so the main jobs never run unoptimized code.

mod bench;
mod eval;
mod prepare;
mod tidy;
mod train;

use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

const USAGE: &str = "\
usage: cargo xtask <command>

commands:
  train    train on the embedded procedural dataset (prepared when missing), under target/limp/
           [--quick] [--preset small|coma|faust] [--dataset DIR] [--config FILE] [--resume RUN_DIR]
  prepare  write a dataset directory with the release `limp prepare`:
           --procedural [--out DIR]   the embedded procedural family (train's default)
           --from DIR --layout faust|tosca|scape|generic [--vertices N] [--out DATA] [...]
                                      a collection of meshes, decimated jointly, targets cached
                                      (DATA defaults to target/limp/data/<layout>)
  eval     evaluate a run (metrics JSON, Markdown with definitions, figures) with `limp eval`
           --run RUN_DIR|latest [--data DIR] [--out DIR]   (latest: the last run trained)
           --ablation [--quick] [--data DIR] [--out DIR]: train and evaluate the plain VAE,
                                      + Euclidean and + geodesic variants; write the table
  tidy     check the architecture invariants of ARCHITECTURE.md
           [--write-graph: first rewrite its dependency table from the manifests]
  bench    run every criterion bench in release and print one table of medians
           [--quick] [--filter SUBSTRING] [-p PACKAGE]
";

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("tidy") => {
            if args.get(1).map(String::as_str) == Some("--write-graph") {
                tidy::write_graph(&project_root())?;
            }
            let problems = tidy::check(&project_root())?;
            if problems.is_empty() {
                println!("tidy: all architecture invariants hold");
                Ok(())
            } else {
                for p in &problems {
                    eprintln!("tidy: {p}");
                }
                bail!("{} architecture invariant violation(s)", problems.len())
            }
        }
        Some("train") => train::train(&project_root(), &train::TrainArgs::parse(&args[1..])?),
        Some("prepare") => prepare::prepare(&project_root(), &args[1..]),
        Some("eval") => eval::eval(&project_root(), &eval::EvalArgs::parse(&args[1..])?),
        Some("bench") => bench::run(&project_root(), &bench::BenchArgs::parse(&args[1..])?),
        Some("-h" | "--help") | None => {
            print!("{USAGE}");
            Ok(())
        }
        Some(other) => bail!("unknown command `{other}`\n\n{USAGE}"),
    }
}

/// The workspace root: the parent of this crate's manifest directory.
pub fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_path_buf()
}
