//! `limp transfer`: style/pose transfer `dec(z_int(A) | z_ext(B))`, a pose interpolation at A's
//! style and a style interpolation at B's pose (LIMP Fig. 7), and optionally a bilinear grid of
//! decodings between four shapes (Fig. 1).

use anyhow::Result;
use limp_apps::output::{Panel, aligned_for_viewing, preview, save_png, write_shape};
use limp_apps::transfer::{bilinear_grid, transfer};
use limp_model::ShapeCodec;

use super::apps_common::{RunArgs, open, preview_options, shape, written};
use super::checks;

/// Arguments of `limp transfer`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub run: RunArgs,
    /// The shape giving the style (intrinsic code).
    #[arg(long)]
    pub style: String,
    /// The shape giving the pose (extrinsic code).
    #[arg(long)]
    pub pose: String,
    /// Decodings per interpolation row, endpoints included.
    #[arg(long, default_value_t = 5)]
    pub steps: usize,
    /// Four shapes (top-left, top-right, bottom-left, bottom-right) for a bilinear grid.
    #[arg(long, num_args = 4, value_names = ["TL", "TR", "BL", "BR"])]
    pub grid: Option<Vec<String>>,
    /// Rows and columns of the grid.
    #[arg(long, default_value_t = 4)]
    pub grid_size: usize,
}

/// Runs `limp transfer`.
pub fn run(args: Args) -> Result<()> {
    checks::at_least("--steps", args.steps, 2)?;
    if args.grid.is_some() {
        checks::at_least("--grid-size", args.grid_size, 2)?;
    }
    let mut model = open(&args.run)?;
    let (a, b) = (shape(&model, &args.style)?, shape(&model, &args.pose)?);
    let mut result = transfer(&mut model, &a.positions, &b.positions, args.steps)?;
    // Decodings come out in the decoder's own frame; all are shown and written rigidly aligned
    // to the style shape A.
    let view = |x: &mut Vec<[f64; 3]>| *x = aligned_for_viewing(x, &a.positions);
    view(&mut result.swapped);
    result.pose_row.iter_mut().chain(result.style_row.iter_mut()).for_each(view);
    let out = &args.run.out;
    let faces = model.faces().to_vec();
    let path = written(out, "transfer.ply");
    write_shape(&path, &result.swapped, &faces, None)?;
    println!("dec(z_int({}) | z_ext({})): wrote {}", a.name, b.name, path.display());
    let options = preview_options(&model, &args.run, args.steps.max(3));
    let inputs = [
        Panel { positions: &a.positions, colors: None, caption: format!("style {}", a.name) },
        Panel { positions: &b.positions, colors: None, caption: format!("pose {}", b.name) },
        Panel { positions: &result.swapped, colors: None, caption: "transfer".into() },
    ];
    let mut sheets = vec![preview(&inputs, &faces, "style A + pose B -> transfer", &options)?];
    for (row, name) in [(&result.pose_row, "pose"), (&result.style_row, "style")] {
        let mut panels = Vec::new();
        for (k, (shape, alpha)) in row.iter().zip(&result.alphas).enumerate() {
            let path = written(out, &format!("{name}_interpolation{k:02}.ply"));
            write_shape(&path, shape, &faces, None)?;
            panels.push(Panel { positions: shape, colors: None, caption: format!("a={alpha:.2}") });
        }
        let title = match name {
            "pose" => "pose interpolation at A's style (z_ext from A to B)",
            _ => "style interpolation at B's pose (z_int from B to A)",
        };
        sheets.push(preview(&panels, &faces, title, &options)?);
        println!("{name} interpolation: wrote {} meshes {name}_interpolation*.ply", row.len());
    }
    let image = limp_render::grid(&sheets, 1, 8, [255, 255, 255]);
    let path = written(out, "transfer.png");
    save_png(&image, &path)?;
    println!("wrote {}", path.display());

    if let Some(corners) = &args.grid {
        let shapes = corners.iter().map(|s| shape(&model, s)).collect::<Result<Vec<_>>>()?;
        let positions: Vec<&[[f64; 3]]> = shapes.iter().map(|s| s.positions.as_slice()).collect();
        let codes = model.encode_shapes(&positions)?;
        let decoded: Vec<Vec<[f64; 3]>> = bilinear_grid(
            &mut model,
            [&codes[0], &codes[1], &codes[2], &codes[3]],
            args.grid_size,
            args.grid_size,
        )?
        .iter()
        .map(|x| aligned_for_viewing(x, &shapes[0].positions))
        .collect();
        let mut panels = Vec::new();
        for (index, shape) in decoded.iter().enumerate() {
            let (row, column) = (index / args.grid_size, index % args.grid_size);
            let path = written(out, &format!("grid_r{row}_c{column}.ply"));
            write_shape(&path, shape, &faces, None)?;
            panels.push(Panel {
                positions: shape,
                colors: None,
                caption: format!("({row}, {column})"),
            });
        }
        let options = preview_options(&model, &args.run, args.grid_size);
        let title = format!("bilinear grid: {}", corners.join(", "));
        let image = preview(&panels, &faces, &title, &options)?;
        let path = written(out, "grid.png");
        save_png(&image, &path)?;
        println!("grid {0} × {0}: wrote grid_r*_c*.ply and {1}", args.grid_size, path.display());
    }
    Ok(())
}
