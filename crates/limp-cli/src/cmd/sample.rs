//! `limp sample`: decodings of random codes `μ + sigma · s ⊙ ε` around the training codes (μ, s:
//! their per-dimension mean and standard deviation; the LIMP supplementary used sigma = 3).

use anyhow::Result;
use limp_apps::codes::{LatentCodes, NamedCode};
use limp_apps::output::{Panel, aligned_for_viewing, preview, save_png, write_shape};
use limp_apps::sample::{CodeStatistics, sample_codes};
use limp_model::ShapeCodec;

use super::apps_common::{RunArgs, dataset_codes, open, preview_options, template, written};
use super::checks;

/// Arguments of `limp sample`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub run: RunArgs,
    /// Number of samples.
    #[arg(long, default_value_t = 8)]
    pub count: usize,
    /// Standard deviation of the samples, in multiples of the training codes' (per dimension).
    #[arg(long, default_value_t = 3.0)]
    pub sigma: f64,
    /// Seed of the normal draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs `limp sample`.
pub fn run(args: Args) -> Result<()> {
    checks::at_least("--count", args.count, 1)?;
    checks::non_negative("--sigma", args.sigma)?;
    let mut model = open(&args.run)?;
    let training: Vec<Vec<f32>> = dataset_codes(&mut model)?.into_iter().map(|(_, c)| c).collect();
    let statistics = CodeStatistics::from_codes(&training)?;
    let codes = sample_codes(&statistics, args.count, args.sigma, args.seed)?;
    // Written rigidly aligned to the run's template (the decoder's frame is arbitrary).
    let reference = template(&args.run)?;
    let decoded: Vec<Vec<[f64; 3]>> =
        model.decode_codes(&codes)?.iter().map(|x| aligned_for_viewing(x, &reference)).collect();
    let out = &args.run.out;
    let file = LatentCodes {
        latent: model.latent_split(),
        codes: codes
            .iter()
            .enumerate()
            .map(|(k, c)| NamedCode { name: format!("sample{k:02}"), code: c.clone() })
            .collect(),
    };
    file.write(&written(out, "samples.json"))?;
    let mut panels = Vec::new();
    for (k, shape) in decoded.iter().enumerate() {
        write_shape(&written(out, &format!("sample{k:02}.ply")), shape, model.faces(), None)?;
        panels.push(Panel { positions: shape, colors: None, caption: format!("sample {k}") });
    }
    let mean_spread = statistics.standard_deviation.iter().sum::<f64>()
        / statistics.standard_deviation.len() as f64;
    println!(
        "{} samples at sigma = {} × the training spread (mean per-dimension std {mean_spread:.4} over {} training codes), seed {}: wrote sample*.ply and samples.json to {}",
        args.count,
        args.sigma,
        statistics.count,
        args.seed,
        out.display()
    );
    let options = preview_options(&model, &args.run, panels.len().clamp(1, 6));
    let title = format!("samples, sigma = {} x training spread, seed {}", args.sigma, args.seed);
    let image = preview(&panels, model.faces(), &title, &options)?;
    let path = written(out, "sample.png");
    save_png(&image, &path)?;
    println!("wrote {}", path.display());
    Ok(())
}
