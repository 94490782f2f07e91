//! Accuracy of the heat method against great-circle distances on the unit icosphere.

mod common;

use common::{great_circle, icosphere, relative_errors};
use heat_geodesics::{HeatOptions, Sources, geodesic_distances};

fn sphere_errors(level: usize, robust: bool) -> (f64, f64) {
    let mesh = icosphere(level);
    let options = HeatOptions { robust, ..Default::default() };
    let distances =
        geodesic_distances(&mesh.positions, &mesh.faces, &Sources::All, &options).unwrap();
    let n = mesh.positions.len();
    let mut exact = vec![0.0; n * n];
    for s in 0..n {
        for v in 0..n {
            exact[s * n + v] = great_circle(mesh.positions[s], mesh.positions[v]);
        }
    }
    relative_errors(&distances.values, &exact)
}

#[test]
fn icosphere_2562_mean_relative_error_is_about_one_percent() {
    let (plain_relative, plain_absolute) = sphere_errors(4, false);
    let (robust_relative, robust_absolute) = sphere_errors(4, true);
    println!(
        "plain {plain_relative:.4} / {plain_absolute:.4}, robust {robust_relative:.4} / {robust_absolute:.4}"
    );
    assert!(plain_relative <= 0.011, "plain mean relative error {plain_relative}");
    assert!(
        robust_relative <= plain_relative * 1.001,
        "robust {robust_relative} vs plain {plain_relative}"
    );
}
