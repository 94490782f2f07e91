//! `limp encode`: latent codes of shapes (JSON and `.npy`), their reconstructions, and a
//! preview of inputs above reconstructions.

use anyhow::Result;
use limp_apps::codes::{LatentCodes, NamedCode};
use limp_apps::output::{Panel, aligned_for_viewing, preview, save_png, write_shape};
use limp_data::align::{Reflections, aligned_mean_distance};
use limp_model::ShapeCodec;

use super::apps_common::{RunArgs, open, preview_options, shape, written};

/// Arguments of `limp encode`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub run: RunArgs,
    /// Shapes: mesh files or names of the run's dataset (e.g. style000_pose001).
    #[arg(required = true)]
    pub shapes: Vec<String>,
}

/// Runs `limp encode`.
pub fn run(args: Args) -> Result<()> {
    let mut model = open(&args.run)?;
    let shapes = args.shapes.iter().map(|s| shape(&model, s)).collect::<Result<Vec<_>>>()?;
    let positions: Vec<&[[f64; 3]]> = shapes.iter().map(|s| s.positions.as_slice()).collect();
    let codes = model.encode_shapes(&positions)?;
    // Decodings come out in the decoder's own frame; they are shown and written rigidly
    // aligned to their inputs.
    let reconstructions: Vec<Vec<[f64; 3]>> = model
        .decode_codes(&codes)?
        .iter()
        .zip(&shapes)
        .map(|(x, s)| aligned_for_viewing(x, &s.positions))
        .collect();
    let file = LatentCodes {
        latent: model.latent_split(),
        codes: shapes
            .iter()
            .zip(&codes)
            .map(|(s, c)| NamedCode { name: s.name.clone(), code: c.clone() })
            .collect(),
    };
    let out = &args.run.out;
    for name in ["codes.json", "codes.npy"] {
        file.write(&written(out, name))?;
    }
    println!(
        "wrote {} codes of {} to {}/codes.json and codes.npy",
        codes.len(),
        model.latent_split().total(),
        out.display()
    );
    let mut panels = Vec::new();
    for (shape, reconstruction) in shapes.iter().zip(&reconstructions) {
        let error = aligned_mean_distance(reconstruction, &shape.positions, Reflections::Allow);
        let path = written(out, &format!("{}_reconstruction.ply", shape.name));
        write_shape(&path, reconstruction, model.faces(), None)?;
        println!(
            "{}: reconstruction error {error:.5} (mean point distance after rigid alignment), wrote {}",
            shape.name,
            path.display()
        );
        panels.push(Panel {
            positions: &shape.positions,
            colors: None,
            caption: shape.name.clone(),
        });
    }
    for (shape, reconstruction) in shapes.iter().zip(&reconstructions) {
        panels.push(Panel {
            positions: reconstruction,
            colors: None,
            caption: format!("dec(enc({}))", shape.name),
        });
    }
    let options = preview_options(&model, &args.run, shapes.len());
    let image =
        preview(&panels, model.faces(), "inputs (top), reconstructions (bottom)", &options)?;
    let path = written(out, "encode.png");
    save_png(&image, &path)?;
    println!("wrote {}", path.display());
    Ok(())
}
