//! `limp decode`: meshes from latent codes (a JSON or `.npy` file written by `limp encode`,
//! `limp sample`, ...), and a preview.

use std::path::PathBuf;

use anyhow::Result;
use limp_apps::codes::LatentCodes;
use limp_apps::output::{Panel, aligned_for_viewing, preview, save_png, write_shape};
use limp_model::ShapeCodec;

use super::apps_common::{RunArgs, open, preview_options, template, written};

/// Arguments of `limp decode`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub run: RunArgs,
    /// Codes file (.json or .npy, one code per row).
    pub codes: PathBuf,
    /// Mesh format of the decodings: ply, obj or off.
    #[arg(long, default_value = "ply")]
    pub format: String,
}

/// Runs `limp decode`.
pub fn run(args: Args) -> Result<()> {
    anyhow::ensure!(
        limp_mesh::MeshFormat::from_path(format!("decoding.{}", args.format)).is_some(),
        "--format {}: must be ply, obj or off",
        args.format
    );
    let mut model = open(&args.run)?;
    let codes = LatentCodes::read(&args.codes, model.latent_split())?;
    // Decodings come out in the decoder's own frame; each is written rigidly aligned to the
    // run's template (its first training shape).
    let reference = template(&args.run)?;
    let decoded: Vec<Vec<[f64; 3]>> = model
        .decode_codes(&codes.vectors())?
        .iter()
        .map(|x| aligned_for_viewing(x, &reference))
        .collect();
    let out = &args.run.out;
    let mut panels = Vec::new();
    for (code, shape) in codes.codes.iter().zip(&decoded) {
        let path = written(out, &format!("{}.{}", code.name, args.format));
        write_shape(&path, shape, model.faces(), None)?;
        println!("{}: wrote {}", code.name, path.display());
        panels.push(Panel { positions: shape, colors: None, caption: code.name.clone() });
    }
    let options = preview_options(&model, &args.run, panels.len().clamp(1, 6));
    let image = preview(&panels, model.faces(), "decodings", &options)?;
    let path = written(out, "decode.png");
    save_png(&image, &path)?;
    println!("decoded {} codes; wrote {}", decoded.len(), path.display());
    Ok(())
}
