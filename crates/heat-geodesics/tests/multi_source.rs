//! The distance to the nearest of several sources (one heat solve with every source in one
//! right-hand side, shifted as geometry-central shifts it): close to the minimum of the
//! single-source fields and to the exact distance on a sphere and a flat square, zero at the
//! sources up to the documented shift, exact per component, and its VJP against central
//! finite differences.

mod common;

use common::{
    Random, finite_difference_error, great_circle, icosphere, jitter, merged, square_grid,
    translated,
};
use heat_geodesics::{Boundary, HeatGeodesicSolver, HeatOptions, SurfacePoint};

/// Mean of |a − b| over the vertices, relative to the mean of `b`.
fn mean_relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let difference: f64 = a.iter().zip(b).map(|(a, b)| (a - b).abs()).sum();
    difference / b.iter().sum::<f64>()
}

fn minimum(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(a, b)| a.min(*b)).collect()
}

#[test]
fn two_sources_on_the_sphere_give_the_distance_to_the_nearer_one() {
    let mesh = icosphere(4);
    let n = mesh.positions.len();
    let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, HeatOptions::default()).unwrap();
    solver.prefactor(&mesh.positions).unwrap();
    // Vertex 0 and the vertex nearest to 100° away from it.
    let (a, b) = (0u32, {
        let target = 100f64.to_radians();
        (0..n as u32)
            .min_by(|&u, &v| {
                let gap = |w: u32| {
                    (great_circle(mesh.positions[0], mesh.positions[w as usize]) - target).abs()
                };
                gap(u).total_cmp(&gap(v))
            })
            .unwrap()
    });
    let both =
        solver.distance_from_points(&[SurfacePoint::Vertex(a), SurfacePoint::Vertex(b)]).unwrap();
    let nearer = minimum(&solver.distance_from(a).unwrap(), &solver.distance_from(b).unwrap());
    let exact: Vec<f64> = (0..n)
        .map(|v| {
            let p = mesh.positions[v];
            great_circle(mesh.positions[a as usize], p)
                .min(great_circle(mesh.positions[b as usize], p))
        })
        .collect();
    let to_nearer = mean_relative_difference(&both, &nearer);
    let (to_exact, nearer_to_exact) =
        (mean_relative_difference(&both, &exact), mean_relative_difference(&nearer, &exact));
    let largest = both.iter().zip(&nearer).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    println!(
        "vs min of singles {to_nearer:.5} (largest {largest:.4}), vs exact {to_exact:.5}, \
         singles vs exact {nearer_to_exact:.5}; at the sources {} {}",
        both[a as usize], both[b as usize]
    );
    // Measured: 0.0157 against the minimum of the singles (largest 0.086, where the two
    // fields meet: the minimum has a crease there that one smooth solve rounds off), 0.0116
    // against the exact distance (the singles' minimum: 0.0099).
    assert!(to_nearer < 0.02, "{to_nearer}");
    assert!(largest < 0.1, "{largest}");
    assert!(to_exact < 0.013, "{to_exact}");
    // The shift makes the mean of Φ over the sources zero: one source is clamped at exactly 0,
    // the other keeps the half-difference of their Φ (measured 0.0009, h = 0.075).
    let at_sources = [both[a as usize], both[b as usize]];
    assert!(at_sources.iter().fold(f64::INFINITY, |m, &d| m.min(d)) <= 1e-12, "{at_sources:?}");
    assert!(at_sources.iter().all(|&d| d < 0.01), "{at_sources:?}");
}

#[test]
fn three_sources_on_a_flat_square_give_the_distance_to_the_nearest() {
    // The flat square [0, 1]² (32 × 32 cells), averaged boundary condition, whose exact
    // distance is Euclidean; a vertex and two points inside faces.
    let mesh = square_grid(32);
    let n = mesh.positions.len();
    let options = HeatOptions { boundary: Boundary::Averaged, ..Default::default() };
    let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options).unwrap();
    solver.prefactor(&mesh.positions).unwrap();
    let nearest_vertex = |x: f64, y: f64| {
        (0..n as u32)
            .min_by(|&u, &v| {
                let gap = |w: u32| {
                    let p = mesh.positions[w as usize];
                    (p[0] - x).hypot(p[1] - y)
                };
                gap(u).total_cmp(&gap(v))
            })
            .unwrap()
    };
    let vertex = nearest_vertex(0.25, 0.25);
    let face_at = |x: f64, y: f64| {
        let v = nearest_vertex(x, y);
        mesh.faces.iter().position(|f| f.contains(&v)).unwrap() as u32
    };
    let points = [
        SurfacePoint::Vertex(vertex),
        SurfacePoint::Face { face: face_at(0.75, 0.3), barycentric: [0.2, 0.3, 0.5] },
        SurfacePoint::Face { face: face_at(0.5, 0.8), barycentric: [0.6, 0.1, 0.3] },
    ];
    let locations: Vec<[f64; 3]> = points
        .iter()
        .map(|point| match *point {
            SurfacePoint::Vertex(v) => mesh.positions[v as usize],
            SurfacePoint::Face { face, barycentric } => {
                let corners = mesh.faces[face as usize].map(|v| mesh.positions[v as usize]);
                [0, 1, 2].map(|k| (0..3).map(|i| barycentric[i] * corners[i][k]).sum())
            }
            _ => unreachable!(),
        })
        .collect();
    let exact: Vec<f64> = (mesh.positions.iter())
        .map(|p| {
            locations.iter().map(|q| (p[0] - q[0]).hypot(p[1] - q[1])).fold(f64::INFINITY, f64::min)
        })
        .collect();
    let nearest = solver.distance_from_points(&points).unwrap();
    let singles = points.iter().map(|&p| solver.distance_from_points(&[p]).unwrap());
    let minimum_of_singles = singles.reduce(|a, b| minimum(&a, &b)).expect("three sources");
    let (to_exact, singles_to_exact) = (
        mean_relative_difference(&nearest, &exact),
        mean_relative_difference(&minimum_of_singles, &exact),
    );
    let to_singles = mean_relative_difference(&nearest, &minimum_of_singles);
    println!("vs exact {to_exact:.5} (singles {singles_to_exact:.5}), vs singles {to_singles:.5}");
    // Measured: 0.0172 against the exact distance (the singles' minimum: 0.0184), 0.0195
    // against the singles' minimum.
    assert!(to_exact < 0.02, "{to_exact}");
    assert!(to_singles < 0.025, "{to_singles}");
    assert!(nearest[vertex as usize] < 0.01, "{}", nearest[vertex as usize]);
}

#[test]
fn a_set_across_components_is_each_component_single_source_field() {
    // The heat and Poisson systems do not couple components, and each component gets the
    // shift of its own sources: bit for bit the single-source rows.
    let sphere = jitter(&icosphere(2), 0.05, &mut Random(41));
    let both = merged(&sphere, &translated(&sphere, [3.0, 0.0, 0.0]));
    let (n, half) = (both.positions.len(), sphere.positions.len());
    let mut solver = HeatGeodesicSolver::new(n, &both.faces, HeatOptions::default()).unwrap();
    solver.prefactor(&both.positions).unwrap();
    let (a, b) = (5u32, half as u32 + 70);
    let set =
        solver.distance_from_points(&[SurfacePoint::Vertex(a), SurfacePoint::Vertex(b)]).unwrap();
    let (from_a, from_b) = (solver.distance_from(a).unwrap(), solver.distance_from(b).unwrap());
    assert_eq!(set[..half], from_a[..half]);
    assert_eq!(set[half..], from_b[half..]);
    // A set in one component leaves the other at +∞.
    let one =
        solver.distance_from_points(&[SurfacePoint::Vertex(a), SurfacePoint::Vertex(9)]).unwrap();
    assert!(one[half..].iter().all(|d| *d == f64::INFINITY));
    assert!(one[..half].iter().all(|d| d.is_finite()));
}

#[test]
fn multi_source_vjp_matches_finite_differences() {
    let mesh = jitter(&icosphere(1), 0.1, &mut Random(51));
    let n = mesh.positions.len();
    let sets = vec![
        vec![SurfacePoint::Vertex(0), SurfacePoint::Vertex(30)],
        vec![
            SurfacePoint::Vertex(3),
            SurfacePoint::Face { face: 40, barycentric: [0.2, 0.3, 0.5] },
            SurfacePoint::Vertex(25),
        ],
    ];
    for robust in [false, true] {
        let options = HeatOptions { robust, ..Default::default() };
        let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options).unwrap();
        let (distances, state) = solver.forward_points(&mesh.positions, &sets).unwrap();
        let mut random = Random(52);
        let bar: Vec<f64> = distances.iter().map(|_| random.symmetric()).collect();
        let gradient = state.vjp(&bar).unwrap();
        let error = finite_difference_error(&mesh.positions, &gradient.positions, 1e-5, |p| {
            solver.prefactor(p).unwrap();
            let d = solver.solve_points(&sets).unwrap();
            d.iter().zip(&bar).map(|(a, b)| a * b).sum()
        });
        println!("robust {robust}: relative error {error:e}");
        assert!(error <= 1e-5, "robust {robust}: relative error {error:e}");
    }
}
