//! How often the fixed intrinsic triangulation of a reference shape can be replayed on other
//! shapes of the same connectivity (`Triangulation::Fixed`): for each mesh given after the
//! first, whether the first's flips replay (or the geometry is flipped afresh), with the flip
//! counts.
//!
//! `cargo run --release -p heat-geodesics --example replay_rate -- REFERENCE.ply SHAPE.ply …`

use heat_geodesics::{HeatGeodesicSolver, HeatOptions, Triangulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    let [reference, others @ ..] = paths.as_slice() else {
        return Err("usage: replay_rate REFERENCE SHAPE…".into());
    };
    let reference = limp_mesh::read_mesh(reference)?;
    let options = HeatOptions { triangulation: Triangulation::Fixed, ..HeatOptions::default() };
    let n = reference.positions.len();
    let (mut replayed, mut refused) = (0, 0);
    for path in others {
        let shape = limp_mesh::read_mesh(path)?;
        let mut solver = HeatGeodesicSolver::new(n, &reference.faces, options.clone())?;
        solver.set_reference_geometry(&reference.positions)?;
        solver.prefactor(&shape.positions)?;
        let fresh = solver.num_retriangulations() > 0;
        if fresh {
            refused += 1
        } else {
            replayed += 1
        }
        println!(
            "{path}: {} ({} flips)",
            if fresh { "flipped afresh" } else { "replayed" },
            solver.num_flips()
        );
    }
    println!("replayed {replayed}, flipped afresh {refused}");
    Ok(())
}
