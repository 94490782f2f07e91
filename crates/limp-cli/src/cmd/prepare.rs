//! `limp prepare --procedural`: writes the procedural dataset (the embedded default data) as a
//! dataset directory — meshes, `dataset.toml`, `procedural.json` — ready for `limp train`.

use anyhow::{Result, bail};
use limp_data::{ProceduralOptions, Split, TemplateOptions};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `limp prepare`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Write the procedural shape family (a quadruped: styles × poses on one template).
    #[arg(long)]
    pub procedural: bool,
    /// Output dataset directory.
    #[arg(long, short = 'o')]
    pub out: PathBuf,
    /// Number of styles (non-isometric proportions).
    #[arg(long, default_value_t = 4)]
    pub styles: usize,
    /// Number of poses per style (near-isometric articulations).
    #[arg(long, default_value_t = 5)]
    pub poses: usize,
    /// Poses per style held out as the test split.
    #[arg(long, default_value_t = 1)]
    pub test_poses: usize,
    /// Approximate vertex count of the template.
    #[arg(long, default_value_t = 1000)]
    pub vertices: usize,
    /// Seed of the styles and poses.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs `limp prepare`.
pub fn run(args: Args) -> Result<()> {
    if !args.procedural {
        bail!(
            "limp prepare needs --procedural (preparing a real dataset is `cargo xtask prepare --from DIR`)"
        );
    }
    let started = Instant::now();
    let options = ProceduralOptions {
        seed: args.seed,
        num_styles: args.styles,
        num_poses: args.poses,
        test_poses: args.test_poses,
        template: TemplateOptions { target_vertices: args.vertices, ..TemplateOptions::default() },
        ..ProceduralOptions::default()
    };
    let manifest = limp_data::write_procedural_dataset(&args.out, &options)?;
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
    Ok(())
}
