//! The point-cloud heat method: accuracy on the points of an icosphere (against great circles
//! and against the mesh heat method on the same sphere) and of a flat patch (against Euclidean
//! distances), its VJP against central differences, and the errors it names points in.

mod common;

use common::{
    Random, finite_difference_error, great_circle, icosphere, normalize, relative_errors,
};
use heat_geodesics::{
    HeatError, HeatOptions, PointCloudError, PointCloudHeatSolver, PointCloudOptions, PoissonShift,
    Sources, TimeStep, geodesic_distances, point_cloud_distances,
};

fn all_pairs_exact(points: &[[f64; 3]], distance: impl Fn([f64; 3], [f64; 3]) -> f64) -> Vec<f64> {
    points
        .iter()
        .flat_map(|&p| points.iter().map(move |&q| (p, q)))
        .map(|(p, q)| distance(p, q))
        .collect()
}

fn euclidean(p: [f64; 3], q: [f64; 3]) -> f64 {
    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
}

#[test]
fn icosphere_points_give_great_circle_distances_and_the_mesh_heat_method() {
    let sphere = icosphere(4);
    let n = sphere.positions.len();
    let exact = all_pairs_exact(&sphere.positions, great_circle);
    let cloud =
        point_cloud_distances(&sphere.positions, &Sources::All, &PointCloudOptions::default())
            .unwrap();
    let (cloud_relative, cloud_absolute) = relative_errors(&cloud.values, &exact);
    // The cloud's soup holds each face three times (below), so its stiffness and mass are three
    // times the mesh's, and the default shift `δI` is a third as large against them.
    let plain = HeatOptions {
        robust: false,
        poisson_shift: PoissonShift::Identity(1e-6 / 3.0),
        ..Default::default()
    };
    let mesh = geodesic_distances(&sphere.positions, &sphere.faces, &Sources::All, &plain).unwrap();
    let (mesh_relative, _) = relative_errors(&mesh.values, &exact);
    let (from_mesh, _) = relative_errors(&cloud.values, &mesh.values);
    println!(
        "n = {n}: cloud {cloud_relative:.5} / {cloud_absolute:.5}, mesh {mesh_relative:.5}, \
         cloud vs mesh {from_mesh:.3e}"
    );
    for s in 0..n {
        assert_eq!(cloud.get(s, s), 0.0, "zero at source {s}");
    }
    // Measured 0.01034, as the mesh: the local Delaunay fans of the icosphere's points are the
    // icosphere's own faces, each in the soup three times, so the two methods differ only by
    // rounding (measured 2.6e-14 relative).
    assert!(cloud_relative <= 0.0105, "mean relative error {cloud_relative}");
    assert!(from_mesh <= 1e-10, "mean relative difference from the mesh heat method {from_mesh}");
}

#[test]
fn random_ish_points_of_the_sphere_give_great_circle_distances() {
    // The icosphere's points moved by up to half a spacing in each coordinate and projected
    // back: general position, no mesh to compare with.
    let mut random = Random(5);
    let spacing = 1.1 / 16.0;
    let points: Vec<[f64; 3]> = (icosphere(4).positions.iter())
        .map(|p| normalize(p.map(|c| c + 0.5 * spacing * random.symmetric())))
        .collect();
    let exact = all_pairs_exact(&points, great_circle);
    let distances =
        point_cloud_distances(&points, &Sources::All, &PointCloudOptions::default()).unwrap();
    let (relative, absolute) = relative_errors(&distances.values, &exact);
    println!("jittered n = {}: {relative:.5} / {absolute:.5}", points.len());
    // Measured 0.01501 (0.01262 with a quarter spacing, 0.01031 on the icosphere itself).
    assert!(relative <= 0.016, "mean relative error {relative}");
}

/// A `side × side` lattice of the unit square with spacing `1/(side − 1)`, each point moved in
/// the plane by up to `jitter` spacings.
fn plane_patch(side: usize, jitter: f64, random: &mut Random) -> Vec<[f64; 3]> {
    let spacing = 1.0 / (side - 1) as f64;
    (0..side * side)
        .map(|v| {
            let (i, j) = ((v % side) as f64, (v / side) as f64);
            [
                (i + jitter * random.symmetric()) * spacing,
                (j + jitter * random.symmetric()) * spacing,
                0.0,
            ]
        })
        .collect()
}

#[test]
fn a_plane_patch_gives_euclidean_distances_away_from_the_boundary() {
    let mut random = Random(3);
    // Measured 0.01679 on the lattice (each square's four right triangles, one per corner:
    // both diagonal triangulations at once) and 0.01411 with jitter.
    for (jitter, threshold) in [(0.0, 0.018), (0.3, 0.015)] {
        let points = plane_patch(41, jitter, &mut random);
        // Sources and targets in the middle quarter, about 10 spacings from the boundary.
        let interior: Vec<u32> = (0..points.len() as u32)
            .filter(|&v| points[v as usize].iter().take(2).all(|&c| (0.25..=0.75).contains(&c)))
            .collect();
        let sources = Sources::Vertices(interior.clone());
        let distances =
            point_cloud_distances(&points, &sources, &PointCloudOptions::default()).unwrap();
        let (mut computed, mut exact) = (Vec::new(), Vec::new());
        for (r, &s) in interior.iter().enumerate() {
            for &v in &interior {
                computed.push(distances.get(r, v as usize));
                exact.push(euclidean(points[s as usize], points[v as usize]));
            }
        }
        let (relative, absolute) = relative_errors(&computed, &exact);
        println!("jitter {jitter}: {} sources, {relative:.5} / {absolute:.5}", interior.len());
        assert!(relative <= threshold, "jitter {jitter}: mean relative error {relative}");
    }
}

/// 162 points of a bumpy, jittered sphere.
fn bumpy_cloud() -> Vec<[f64; 3]> {
    let mut random = Random(11);
    icosphere(2)
        .positions
        .iter()
        .map(|p| {
            let radius = 1.0 + 0.1 * (3.0 * p[0] + 2.0 * p[1]).sin() + 0.02 * random.symmetric();
            p.map(|c| radius * c + 0.01 * random.symmetric())
        })
        .collect()
}

#[test]
fn vjp_matches_central_differences_for_the_fixed_structure() {
    let points = bumpy_cloud();
    let sources = Sources::Vertices(vec![0, 17, 101]);
    for time_step in [TimeStep::Coefficient(1.0), TimeStep::Absolute(0.05)] {
        let heat = HeatOptions { robust: false, time_step, ..Default::default() };
        let options = PointCloudOptions { neighbours: 12, heat };
        let mut solver = PointCloudHeatSolver::new(&points, options).unwrap();
        let (distances, state) = solver.forward(&points, &sources).unwrap();
        let weights: Vec<f64> =
            (0..distances.values.len()).map(|i| 0.5 + ((i * 7) % 11) as f64 / 11.0).collect();
        let gradient = state.vjp(&weights).unwrap();
        let error = finite_difference_error(&points, &gradient, 1e-6, |moved| {
            let moved = solver.distances(moved, &sources).unwrap();
            moved.values.iter().zip(&weights).map(|(d, w)| d * w).sum()
        });
        println!("{time_step:?}: relative error {error:.3e}");
        // Measured 8.5e-8 for both.
        assert!(error <= 1e-6, "{time_step:?}: relative error {error}");
    }
}

#[test]
fn distances_are_invariant_under_a_rigid_motion_with_the_structure_fixed() {
    let points = bumpy_cloud();
    let (cos, sin) = (0.6f64, 0.8f64);
    let moved: Vec<[f64; 3]> = points
        .iter()
        .map(|p| [cos * p[0] - sin * p[1] + 2.0, sin * p[0] + cos * p[1], p[2] - 1.0])
        .collect();
    let options = PointCloudOptions { neighbours: 12, ..Default::default() };
    let mut solver = PointCloudHeatSolver::new(&points, options).unwrap();
    let here = solver.distances(&points, &Sources::All).unwrap();
    let there = solver.distances(&moved, &Sources::All).unwrap();
    for (a, b) in here.values.iter().zip(&there.values) {
        assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()), "{a} vs {b}");
    }
}

#[test]
fn f32_points_give_the_distances_of_their_f64_values() {
    let single: Vec<[f32; 3]> = bumpy_cloud().iter().map(|p| p.map(|c| c as f32)).collect();
    let double: Vec<[f64; 3]> = single.iter().map(|p| p.map(f64::from)).collect();
    let options = PointCloudOptions { neighbours: 12, ..Default::default() };
    let sources = Sources::Vertices(vec![4, 40]);
    assert_eq!(
        point_cloud_distances(&single, &sources, &options).unwrap(),
        point_cloud_distances(&double, &sources, &options).unwrap()
    );
}

#[test]
fn separate_clusters_are_infinitely_far_apart() {
    let mut points = bumpy_cloud();
    let far: Vec<[f64; 3]> = points.iter().map(|p| [p[0] + 10.0, p[1], p[2]]).collect();
    points.extend(far);
    let options = PointCloudOptions { neighbours: 12, ..Default::default() };
    let distances =
        point_cloud_distances(&points, &Sources::Vertices(vec![0, 170]), &options).unwrap();
    assert!(distances.get(0, 161).is_finite() && distances.get(0, 162).is_infinite());
    assert!(distances.get(1, 0).is_infinite() && distances.get(1, 200).is_finite());
}

#[test]
fn errors_name_the_point() {
    let points = bumpy_cloud();
    let options = PointCloudOptions::default();
    assert_eq!(
        PointCloudHeatSolver::new(&points[..30], options.clone()).unwrap_err(),
        PointCloudError::TooFewPoints { num_points: 30, neighbours: 30 }
    );
    let mut with_nan = points.clone();
    with_nan[57][1] = f64::NAN;
    assert_eq!(
        PointCloudHeatSolver::new(&with_nan, options.clone()).unwrap_err(),
        PointCloudError::NonFinitePoint { point: 57 }
    );
    let mut duplicated = points.clone();
    duplicated[90] = duplicated[33];
    assert_eq!(
        PointCloudHeatSolver::new(&duplicated, options.clone()).unwrap_err(),
        PointCloudError::CoincidentPoints { point: 33, other: 90 }
    );
    // Points on a line have no tangent plane.
    let line: Vec<[f64; 3]> = (0..40).map(|i| [i as f64, 0.5 * i as f64, 0.0]).collect();
    assert_eq!(
        PointCloudHeatSolver::new(&line, options.clone()).unwrap_err(),
        PointCloudError::DegenerateNeighbourhood { point: 0 }
    );
    let robust = PointCloudOptions { heat: HeatOptions::default(), ..Default::default() };
    assert!(matches!(
        PointCloudHeatSolver::new(&points, robust).unwrap_err(),
        PointCloudError::InvalidOption { name: "heat.robust", .. }
    ));
    // The structure is fixed: moved positions are checked against it.
    let mut solver = PointCloudHeatSolver::new(&points, options).unwrap();
    assert_eq!(
        solver.distances(&points[1..], &Sources::All).unwrap_err(),
        PointCloudError::PointCountMismatch { expected: 162, found: 161 }
    );
    assert_eq!(
        solver.distances(&with_nan, &Sources::All).unwrap_err(),
        PointCloudError::NonFinitePoint { point: 57 }
    );
    let flattened: Vec<[f64; 3]> = points.iter().map(|p| [p[0], 0.0, 0.0]).collect();
    assert!(matches!(
        solver.distances(&flattened, &Sources::All).unwrap_err(),
        PointCloudError::DegenerateTriangle { triangle: 0, .. }
    ));
    assert_eq!(
        solver.distances(&points, &Sources::Vertices(vec![162])).unwrap_err(),
        PointCloudError::Heat(HeatError::SourceOutOfRange {
            source_vertex: 162,
            num_vertices: 162
        })
    );
    let (distances, state) = solver.forward(&points, &Sources::Vertices(vec![3])).unwrap();
    assert_eq!(
        state.vjp(&distances.values[1..]).unwrap_err(),
        PointCloudError::Heat(HeatError::GradientShapeMismatch { expected: 162, found: 161 })
    );
}
