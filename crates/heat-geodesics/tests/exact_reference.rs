//! Accuracy against exact polyhedral geodesics (MMP, computed once by pygeodesic; see
//! `tests/data/make_exact_reference.py`) on a decimated bumpy sphere with many obtuse triangles.

mod common;

use common::{read_mesh, relative_errors};
use heat_geodesics::{HeatOptions, Sources, geodesic_distances};

/// `(sources, rows)` of the committed reference.
fn exact_reference() -> (Vec<u32>, Vec<f64>) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bumpy_exact.txt");
    let text = std::fs::read_to_string(path).unwrap();
    let (mut sources, mut rows) = (Vec::new(), Vec::new());
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let mut fields = line.split_whitespace();
        sources.push(fields.next().unwrap().parse().unwrap());
        rows.extend(fields.map(|x| x.parse::<f64>().unwrap()));
    }
    (sources, rows)
}

fn errors(robust: bool) -> (f64, f64) {
    let mesh = read_mesh(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bumpy_decimated.off"));
    let (sources, exact) = exact_reference();
    assert_eq!(exact.len(), sources.len() * mesh.positions.len());
    let options = HeatOptions { robust, ..Default::default() };
    let d = geodesic_distances(&mesh.positions, &mesh.faces, &Sources::Vertices(sources), &options)
        .unwrap();
    relative_errors(&d.values, &exact)
}

#[test]
fn robust_mode_is_within_two_and_a_half_percent_of_exact_geodesics() {
    let (robust_relative, robust_absolute) = errors(true);
    let (plain_relative, plain_absolute) = errors(false);
    println!(
        "robust {robust_relative:.4} / {robust_absolute:.4}; plain {plain_relative:.4} / {plain_absolute:.4}"
    );
    assert!(robust_relative <= 0.025, "robust mean relative error {robust_relative}");
    assert!(robust_relative < plain_relative, "robust {robust_relative} vs plain {plain_relative}");
}
