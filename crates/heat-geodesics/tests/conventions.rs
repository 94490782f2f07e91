//! geometry-central's conventions, which are this crate's defaults: the time step's `h` is the
//! mean edge length of the intrinsic Delaunay triangulation (after mollification and flips),
//! and the input lengths are mollified first (Sharp & Crane 2020, §4.5), so that a degenerate
//! face is repaired rather than refused — each checked against its definition and, for the
//! gradient, against finite differences. The old convention (`h` of the input mesh) stays
//! selectable and gives what it gave.

mod common;

use common::{
    Mesh, Random, finite_difference_error, icosphere, jitter, read_mesh, relative_errors,
};
use heat_geodesics::{
    DEFAULT_MOLLIFICATION, HeatError, HeatGeodesicSolver, HeatOptions, Sources, TimeStep,
    geodesic_distances,
};
use mesh_calculus::{EdgeTopology, IntrinsicDelaunay, edge_lengths};

fn bumpy() -> Mesh {
    read_mesh(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bumpy_decimated.off"))
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

#[test]
fn the_time_step_takes_h_from_the_triangulation_the_operators_are_built_on() {
    let mesh = bumpy();
    let n = mesh.positions.len();
    let topology = EdgeTopology::new(n, &mesh.faces).unwrap();
    let lengths = edge_lengths(&mesh.positions, &topology.edges);
    let delaunay = IntrinsicDelaunay::new(&topology, &mesh.faces, &lengths).unwrap();
    assert!(delaunay.num_flips > 100, "the test mesh must need flips");
    let (input_h, intrinsic_h) = (mean(&lengths), mean(&delaunay.edge_lengths));
    println!("h: input {input_h}, intrinsic {intrinsic_h}");
    assert!(intrinsic_h < 0.99 * input_h, "flips shorten the long edges of obtuse triangles");

    let time = |options: HeatOptions| {
        let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options).unwrap();
        solver.prefactor(&mesh.positions).unwrap();
        solver.time_step().unwrap()
    };
    // The default: c = 1 on the intrinsic h (the mesh needs no mollification: ε = 0).
    assert_eq!(HeatOptions::default().time_step, TimeStep::IntrinsicCoefficient(1.0));
    let default = time(HeatOptions::default());
    assert!((default - intrinsic_h * intrinsic_h).abs() <= 1e-14 * default, "{default}");
    let half = time(HeatOptions {
        time_step: TimeStep::IntrinsicCoefficient(0.5),
        ..HeatOptions::default()
    });
    assert!((half - 0.5 * intrinsic_h * intrinsic_h).abs() <= 1e-14 * half);
    // The old convention, and plain mode (whose triangulation is the input).
    let input =
        time(HeatOptions { time_step: TimeStep::Coefficient(1.0), ..HeatOptions::default() });
    assert_eq!(input, input_h * input_h);
    let plain = time(HeatOptions { robust: false, ..HeatOptions::default() });
    assert_eq!(plain, input_h * input_h);
}

/// Both conventions on the crate's exact reference (pygeodesic MMP, `tests/data`): on this
/// smooth mesh they are within a few hundredths of a percentage point of each other (1.62 %
/// and 1.61 %); on meshes with slivers the intrinsic `h` is clearly better (a decimated FAUST
/// registration: 2.57 % against 3.01 %, the crate's README).
#[test]
fn the_default_convention_is_as_accurate_as_the_old_one_on_the_exact_reference() {
    let mesh = bumpy();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bumpy_exact.txt");
    let text = std::fs::read_to_string(path).unwrap();
    let (mut sources, mut exact) = (Vec::new(), Vec::new());
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let mut fields = line.split_whitespace();
        sources.push(fields.next().unwrap().parse().unwrap());
        exact.extend(fields.map(|x| x.parse::<f64>().unwrap()));
    }
    let error = |options: &HeatOptions| {
        let sources = Sources::Vertices(sources.clone());
        let d = geodesic_distances(&mesh.positions, &mesh.faces, &sources, options).unwrap();
        relative_errors(&d.values, &exact).0
    };
    let default = error(&HeatOptions::default());
    let old = error(&HeatOptions { time_step: TimeStep::Coefficient(1.0), ..Default::default() });
    println!("mean relative error: intrinsic h {default:.5}, input h {old:.5}");
    assert!(default <= 0.02, "{default}");
    assert!((default - old).abs() <= 5e-4, "intrinsic {default} vs input {old}");
}

/// A closed mesh with one face made exactly flat: vertex `c` of face `f` moved onto the
/// midpoint of the face's other two corners, then `lift` away from their segment within the
/// face's old plane (on the side it came from).
fn flattened(lift: f64) -> (Mesh, usize) {
    let mut mesh = jitter(&icosphere(2), 0.02, &mut Random(3));
    let f = 17;
    let [a, b, c] = mesh.faces[f].map(|v| v as usize);
    let (pa, pb, pc) = (mesh.positions[a], mesh.positions[b], mesh.positions[c]);
    let u = [pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]];
    let v = [pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]];
    let normal = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let midpoint = [0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]), 0.5 * (pa[2] + pb[2])];
    let w = [pc[0] - midpoint[0], pc[1] - midpoint[1], pc[2] - midpoint[2]];
    let along = [
        u[1] * normal[2] - u[2] * normal[1],
        u[2] * normal[0] - u[0] * normal[2],
        u[0] * normal[1] - u[1] * normal[0],
    ];
    let along_length = along.iter().map(|x| x * x).sum::<f64>().sqrt();
    let side =
        if along.iter().zip(&w).map(|(p, q)| p * q).sum::<f64>() >= 0.0 { 1.0 } else { -1.0 };
    mesh.positions[c] = [0, 1, 2].map(|k| midpoint[k] + side * lift * along[k] / along_length);
    (mesh, f)
}

#[test]
fn mollification_repairs_a_flat_face_that_the_unmollified_method_refuses() {
    let (mesh, face) = flattened(0.0);
    let n = mesh.positions.len();
    let off = HeatOptions { mollification: 0.0, ..HeatOptions::default() };
    let refused = geodesic_distances(&mesh.positions, &mesh.faces, &Sources::All, &off);
    assert!(
        matches!(refused, Err(HeatError::DegenerateFace { face: f }) if f == face),
        "{refused:?}"
    );
    assert_eq!(HeatOptions::default().mollification, DEFAULT_MOLLIFICATION);
    let repaired =
        geodesic_distances(&mesh.positions, &mesh.faces, &Sources::All, &HeatOptions::default())
            .unwrap();
    assert!(repaired.values.iter().all(|d| d.is_finite()));
    // Close to the distances of the nearly flat but valid mesh, which needs no repair.
    let (valid, _) = flattened(1e-3);
    let reference =
        geodesic_distances(&valid.positions, &valid.faces, &Sources::All, &off).unwrap();
    let (relative, _) = relative_errors(&repaired.values, &reference.values);
    println!("repaired vs barely valid: mean relative difference {relative:e} over {n} vertices");
    assert!(relative < 0.01, "{relative}");
    // A mesh that satisfies the margin everywhere is unchanged bit for bit.
    let good = icosphere(2);
    let [with, without] = [HeatOptions::default(), off].map(|options| {
        geodesic_distances(&good.positions, &good.faces, &Sources::All, &options).unwrap()
    });
    assert!(with.values.iter().zip(&without.values).all(|(a, b)| a.to_bits() == b.to_bits()));
}

/// Where the mollification is active (`ε > 0`), the VJP goes through it (and through the flips
/// and the intrinsic `h`): central differences agree.
#[test]
fn the_gradient_through_an_active_mollification_matches_finite_differences() {
    // A face so thin that the margin (1e-2 of the mean edge here) is violated, but not flat.
    let (mesh, _) = flattened(2e-3);
    let n = mesh.positions.len();
    let options = HeatOptions { mollification: 1e-2, ..HeatOptions::default() };
    let off = HeatOptions { mollification: 0.0, ..options.clone() };
    let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options).unwrap();
    let (distances, state) = solver.forward(&mesh.positions, &Sources::All).unwrap();
    let unmollified =
        geodesic_distances(&mesh.positions, &mesh.faces, &Sources::All, &off).unwrap();
    assert_ne!(distances.values, unmollified.values, "the margin must be violated");
    let mut random = Random(11);
    let bar: Vec<f64> = distances.values.iter().map(|_| random.symmetric()).collect();
    let gradient = state.vjp(&bar).unwrap();
    let error = finite_difference_error(&mesh.positions, &gradient.positions, 1e-6, |p| {
        let d = solver.distances(p, &Sources::All).unwrap();
        d.values.iter().zip(&bar).map(|(a, b)| a * b).sum()
    });
    println!("relative error {error:e}");
    assert!(error <= 1e-5, "relative error {error:e}");
}
