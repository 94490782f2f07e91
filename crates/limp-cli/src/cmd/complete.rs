//! `limp complete`: the latent code whose decoding best covers a partial scan (a mesh or point
//! cloud in any rigid pose, no correspondence), by minimizing the asymmetric Chamfer distance
//! part → decoding over the code and a rigid motion, with restarts from the training codes.

use std::path::PathBuf;

use anyhow::{Context, Result};
use limp_apps::codes::{LatentCodes, NamedCode};
use limp_apps::complete::{CompletionOptions, complete};
use limp_apps::nearest::NearestNeighbors;
use limp_apps::output::{Panel, preview_meshes, save_png, viewing_motion, write_shape};
use limp_model::ShapeCodec;
use limp_render::distortion_colors;

use super::apps_common::{RunArgs, dataset_codes, open, preview_options, template, written};
use super::checks;

/// The files `limp complete` writes in its output directory.
const OUTPUTS: [&str; 4] =
    ["completion.ply", "partial_aligned.ply", "completion.json", "complete.png"];

/// Arguments of `limp complete`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub run: RunArgs,
    /// The partial scan: a mesh file (OBJ, PLY, OFF); its vertices are the points.
    pub partial: PathBuf,
    /// Training codes optimized in full after the pose search (besides the mean code).
    #[arg(long, default_value_t = 3)]
    pub restarts: usize,
    /// Alternations of an ICP step and a gradient step on the code, per restart (at most).
    #[arg(long, default_value_t = 150)]
    pub iterations: usize,
    /// Initial gradient step, in standard deviations of the training codes (line-searched).
    #[arg(long, default_value_t = 0.1)]
    pub step: f64,
    /// Weight of the prior mean(u²) on the whitened code (0 = Chamfer only).
    #[arg(long, default_value_t = 0.0)]
    pub prior_weight: f64,
}

/// Runs `limp complete`.
pub fn run(args: Args) -> Result<()> {
    checks::positive("--step", args.step)?;
    checks::non_negative("--prior-weight", args.prior_weight)?;
    for name in OUTPUTS {
        checks::not_an_input(&written(&args.run.out, name), [args.partial.as_path()])?;
    }
    let mut model = open(&args.run)?;
    let partial = limp_mesh::read_mesh(&args.partial)
        .with_context(|| format!("reading the partial scan {}", args.partial.display()))?;
    let training: Vec<Vec<f32>> = dataset_codes(&mut model)?.into_iter().map(|(_, c)| c).collect();
    let options = CompletionOptions {
        restarts: args.restarts,
        iterations: args.iterations,
        step: args.step,
        prior_weight: args.prior_weight,
        ..CompletionOptions::default()
    };
    let faces = model.faces().to_vec();
    let mut completion = complete(&mut model, &faces, &partial.positions, &training, &options)?;
    // The completion comes out in the decoder's own frame; both it and the moved part are
    // written in the frame of the run's template (one rigid motion for both).
    let to_template = viewing_motion(&completion.positions, &template(&args.run)?);
    completion.positions = to_template.apply_all(&completion.positions);
    completion.partial_aligned = to_template.apply_all(&completion.partial_aligned);
    let out = &args.run.out;

    // === The completion coloured by each vertex's distance to the nearest (moved) part point:
    // white where the part lies, red where the model had to invent the shape.
    let tree = NearestNeighbors::new(&completion.partial_aligned)?;
    let distance: Vec<f64> =
        completion.positions.iter().map(|p| tree.nearest(p).1.sqrt()).collect();
    let scale = 10.0 * completion.chamfer.mean.max(f64::MIN_POSITIVE);
    let colors = distortion_colors(&distance, scale);
    let path = written(out, "completion.ply");
    write_shape(&path, &completion.positions, &faces, Some(&colors))?;
    let part_path = written(out, "partial_aligned.ply");
    write_shape(&part_path, &completion.partial_aligned, &partial.faces, None)?;
    LatentCodes {
        latent: model.latent_split(),
        codes: vec![NamedCode { name: "completion".into(), code: completion.code.clone() }],
    }
    .write(&written(out, "completion.json"))?;

    println!(
        "asymmetric Chamfer distance part → completion (mean over {} part points of the distance to the nearest decoded vertex):",
        partial.positions.len()
    );
    for restart in &completion.restarts {
        println!(
            "  start {:?}: after the pose search {:.5}, best {:.5}",
            restart.start, restart.initial.mean, restart.best.mean
        );
    }
    println!(
        "best: {:.5} (mean squared {:.6}, max {:.5}) from {:?}; wrote {}, {}, completion.json",
        completion.chamfer.mean,
        completion.chamfer.mean_squared,
        completion.chamfer.max,
        completion.start,
        path.display(),
        part_path.display()
    );

    let completed = Panel {
        positions: &completion.positions,
        colors: Some(colors),
        caption: format!("completion, chamfer {:.4}", completion.chamfer.mean),
    };
    let part =
        Panel { positions: &completion.partial_aligned, colors: None, caption: "partial".into() };
    let mut panels: Vec<(&Panel<'_>, &[[u32; 3]])> = vec![(&completed, &faces)];
    if !partial.faces.is_empty() {
        panels.push((&part, &partial.faces));
    }
    let opts = preview_options(&model, &args.run, panels.len());
    let title = "completion (red = far from the part) and the part moved onto it";
    let image = preview_meshes(&panels, title, &opts)?;
    let png = written(out, "complete.png");
    save_png(&image, &png)?;
    println!("wrote {}", png.display());
    Ok(())
}
