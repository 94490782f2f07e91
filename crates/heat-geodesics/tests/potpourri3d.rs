//! The defaults are geometry-central's robust heat method, checked against potpourri3d's own
//! output (`tests/data/make_potpourri3d_reference.py`, potpourri3d 1.4.0) on the decimated bumpy
//! sphere: with potpourri3d's Poisson shift the distances agree to rounding, at two time
//! coefficients; every convention of the crate that differs from it shows, by its size.

mod common;

use common::read_mesh;
use heat_geodesics::{HeatGeodesicSolver, HeatOptions, PoissonShift, TimeStep};

/// `(t_coef, source, row)` of the committed reference.
fn potpourri3d_rows() -> Vec<(f64, u32, Vec<f64>)> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bumpy_potpourri3d.txt");
    let text = std::fs::read_to_string(path).unwrap();
    let mut rows = Vec::new();
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let mut fields = line.split_whitespace();
        let t_coef = fields.next().unwrap().parse().unwrap();
        let source = fields.next().unwrap().parse().unwrap();
        rows.push((t_coef, source, fields.map(|x| x.parse().unwrap()).collect()));
    }
    rows
}

/// The largest `|ours − theirs| / max(theirs, h)` over the reference's rows with `options`
/// (their time coefficient put into `options.time_step`'s kind).
fn largest_difference(options: &HeatOptions) -> f64 {
    let mesh = read_mesh(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bumpy_decimated.off"));
    let n = mesh.positions.len();
    let mut worst = 0.0f64;
    let rows = potpourri3d_rows();
    assert_eq!(rows.len(), 3);
    for (t_coef, source, theirs) in rows {
        assert_eq!(theirs.len(), n);
        let time_step = match options.time_step {
            TimeStep::Coefficient(_) => TimeStep::Coefficient(t_coef),
            _ => TimeStep::IntrinsicCoefficient(t_coef),
        };
        let options = HeatOptions { time_step, ..options.clone() };
        let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options).unwrap();
        solver.prefactor(&mesh.positions).unwrap();
        let ours = solver.distance_from(source).unwrap();
        // Near the source both are close to 0; measure there against a length of the mesh.
        let floor = 0.05;
        for (a, b) in ours.iter().zip(&theirs) {
            worst = worst.max((a - b).abs() / b.max(floor));
        }
    }
    worst
}

#[test]
fn with_potpourri3ds_poisson_shift_the_defaults_give_potpourri3ds_distances() {
    // potpourri3d builds a general (not manifold) geometry-central mesh, whose robust heat
    // method runs on the intrinsic tufted cover: every face twice, so S twice, and its shift
    // 1e-6·I acts as 5e-7·I does on S. Measured 2.5e-14.
    let shift = PoissonShift::Identity(5e-7);
    let matched = largest_difference(&HeatOptions { poisson_shift: shift, ..Default::default() });
    // The default shift is geometry-central's on a manifold mesh (1e-6·I on S), twice as large,
    // and the mass-weighted one about as much smaller: each measured 1.8e-5 away.
    let default = largest_difference(&HeatOptions::default());
    let mass = largest_difference(&HeatOptions {
        poisson_shift: PoissonShift::Mass(1e-6),
        ..Default::default()
    });
    // The input mesh's h (the old convention), a longer time step: measured 6.7e-3.
    let input_h = largest_difference(&HeatOptions {
        time_step: TimeStep::Coefficient(1.0),
        poisson_shift: shift,
        ..Default::default()
    });
    // No mollification: the faces of this mesh all satisfy the margin, so nothing changes.
    let unmollified = largest_difference(&HeatOptions {
        mollification: 0.0,
        poisson_shift: shift,
        ..Default::default()
    });
    println!(
        "largest relative difference from potpourri3d: matched {matched:.2e}, default \
         {default:.2e}, mass-weighted shift {mass:.2e}, input h {input_h:.2e}, unmollified \
         {unmollified:.2e}"
    );
    assert!(matched <= 1e-12, "{matched}");
    assert_eq!(unmollified, matched, "a mesh within the margin is not mollified");
    for (name, difference) in [("default", default), ("mass", mass), ("input h", input_h)] {
        assert!(difference > 1e-6, "{name}: {difference} against {matched}");
    }
}
