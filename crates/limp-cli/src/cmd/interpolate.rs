//! `limp interpolate`: decodings along the straight latent line between two shapes, each with
//! its per-vertex geodesic distortion against the blended metric of the inputs (PLY colours:
//! white = none, red ≥ --max-distortion), rigidly aligned for viewing, and a preview strip.

use anyhow::Result;
use limp_apps::interpolate::{InterpolationOptions, interpolate};
use limp_apps::output::{Panel, preview, save_png, write_shape};
use limp_render::distortion_colors;

use super::apps_common::{RunArgs, open, preview_options, shape, written};
use super::checks;

/// Arguments of `limp interpolate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub run: RunArgs,
    /// Start shape A (mesh file or dataset name).
    pub a: String,
    /// End shape B (mesh file or dataset name).
    pub b: String,
    /// Decodings along the line, endpoints included.
    #[arg(long, default_value_t = 5)]
    pub steps: usize,
    /// Distortion drawn fully red (relative to the mean target distance).
    #[arg(long, default_value_t = 0.1)]
    pub max_distortion: f64,
    /// Skip the geodesic distortion (all-pairs heat geodesics of every decoding).
    #[arg(long)]
    pub no_distortion: bool,
}

/// Runs `limp interpolate`.
pub fn run(args: Args) -> Result<()> {
    checks::at_least("--steps", args.steps, 2)?;
    checks::positive("--max-distortion", args.max_distortion)?;
    let mut model = open(&args.run)?;
    let (a, b) = (shape(&model, &args.a)?, shape(&model, &args.b)?);
    let options =
        InterpolationOptions { steps: args.steps, measure_distortion: !args.no_distortion };
    let faces = model.faces().to_vec();
    let interpolation = interpolate(&mut model, &faces, &a.positions, &b.positions, &options)?;
    let out = &args.run.out;
    println!(
        "interpolation {} → {}: distortion_i = mean_j |D_ij − T_ij| / mean(T), D = heat geodesics of the decoding, T = (1−α) D_g(A) + α D_g(B)",
        a.name, b.name
    );
    let mut panels = Vec::new();
    for (k, step) in interpolation.shapes.iter().enumerate() {
        let colors =
            step.vertex_distortion.as_ref().map(|d| distortion_colors(d, args.max_distortion));
        let path = written(out, &format!("step{k:02}_alpha{:.3}.ply", step.alpha));
        write_shape(&path, &step.aligned, &faces, colors.as_deref())?;
        let caption = match step.mean_distortion {
            Some(d) => format!("a={:.2} d={d:.4}", step.alpha),
            None => format!("a={:.2}", step.alpha),
        };
        match step.mean_distortion {
            Some(d) => {
                println!("α = {:.3}: mean distortion {d:.5}, wrote {}", step.alpha, path.display())
            }
            None => println!("α = {:.3}: wrote {}", step.alpha, path.display()),
        }
        panels.push(Panel { positions: &step.aligned, colors, caption });
    }
    if let Some(interior) = interpolation.interior_mean_distortion() {
        println!("interpolation error (mean distortion over 0 < α < 1): {interior:.5}");
    }
    let opts = preview_options(&model, &args.run, panels.len());
    let title = format!("{} -> {} (red = distortion >= {})", a.name, b.name, args.max_distortion);
    let image = preview(&panels, &faces, &title, &opts)?;
    let path = written(out, "interpolate.png");
    save_png(&image, &path)?;
    println!("wrote {}", path.display());
    Ok(())
}
