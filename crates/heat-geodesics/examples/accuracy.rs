//! Mean relative error of the heat-method distances against exact polyhedral geodesics on a
//! mesh of the user's, for a grid of options: the measurement behind the README's accuracy
//! table.
//!
//! `cargo run --release -p heat-geodesics --example accuracy -- MESH.off EXACT.txt`
//!
//! `EXACT.txt` holds one line per source, `source d_0 d_1 …` (exact distances from the source
//! to every vertex; lines starting with `#` are ignored) — `tests/data/compare_exact.py` writes
//! it (MMP, pygeodesic) and measures potpourri3d on the same mesh and sources.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{read_mesh, relative_errors};
use heat_geodesics::{HeatOptions, PoissonShift, Sources, TimeStep, geodesic_distances};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [mesh_path, exact_path] = [0, 1].map(|i| args.get(i).cloned());
    let (Some(mesh_path), Some(exact_path)) = (mesh_path, exact_path) else {
        return Err("usage: accuracy MESH.off EXACT.txt".into());
    };
    let mesh = read_mesh(&mesh_path);
    let n = mesh.positions.len();
    let (mut sources, mut exact) = (Vec::new(), Vec::new());
    for (line, text) in std::fs::read_to_string(&exact_path)?.lines().enumerate() {
        if text.starts_with('#') || text.trim().is_empty() {
            continue;
        }
        let mut fields = text.split_whitespace();
        let source: u32 = fields.next().ok_or("empty line")?.parse()?;
        let row: Vec<f64> = fields.map(str::parse).collect::<Result<_, _>>()?;
        if row.len() != n {
            return Err(format!(
                "{exact_path}:{}: {} distances, {n} vertices",
                line + 1,
                row.len()
            )
            .into());
        }
        sources.push(source);
        exact.extend(row);
    }
    println!("{mesh_path}: {n} vertices, {} sources", sources.len());
    println!(
        "| mode | h of t = c·h² | c | symmetrized | mean relative error | relative mean error |"
    );
    println!("|---|---|---|---|---|---|");
    let all = sources.len() == n && sources.iter().enumerate().all(|(i, &s)| s as usize == i);
    let chosen = if all { Sources::All } else { Sources::Vertices(sources.clone()) };
    let run = |label: &str,
               h: &str,
               c: f64,
               options: HeatOptions|
     -> Result<(), Box<dyn std::error::Error>> {
        let d = geodesic_distances(&mesh.positions, &mesh.faces, &chosen, &options)?;
        let (relative, absolute) = relative_errors(&d.values, &exact);
        let symmetrized = if options.symmetrize { "yes" } else { "no" };
        println!(
            "| {label} | {h} | {c} | {symmetrized} | {:.3} % | {:.3} % |",
            100.0 * relative,
            100.0 * absolute
        );
        Ok(())
    };
    println!("| default | | | | | |");
    run("robust (default)", "default", f64::NAN, HeatOptions::default())?;
    // The Poisson shifts: resolution-free, and potpourri3d's (its general meshes go through
    // geometry-central's tufted cover, which doubles S, so δI acts as (δ/2)I does here).
    for (label, shift) in [
        ("robust, Poisson shift (δ/A)M", PoissonShift::Mass(1e-6)),
        ("robust, Poisson shift ½δI (potpourri3d)", PoissonShift::Identity(5e-7)),
    ] {
        let options = HeatOptions { poisson_shift: shift, ..Default::default() };
        run(label, "intrinsic", 1.0, options)?;
    }
    for coefficient in [1.0, 0.75, 0.5, 0.35, 0.25] {
        for symmetrize in [false, true].into_iter().filter(|&s| all || !s) {
            for (h, time_step) in [
                ("intrinsic", TimeStep::IntrinsicCoefficient(coefficient)),
                ("input", TimeStep::Coefficient(coefficient)),
            ] {
                let options = HeatOptions { symmetrize, time_step, ..HeatOptions::default() };
                run("robust", h, coefficient, options)?;
            }
        }
    }
    let plain = HeatOptions { robust: false, ..HeatOptions::default() };
    run("plain", "input", 1.0, plain)?;
    Ok(())
}
