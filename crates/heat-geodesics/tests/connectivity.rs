//! Meshes whose connectivity is unusual: several components (distances `+∞` between them, and
//! a gradient that ignores those), a face wound the wrong way (refused at construction, in
//! plain and robust mode), and a non-manifold (bowtie) vertex (accepted: heat and distance
//! pass through it).

mod common;

use common::{
    Mesh, Random, finite_difference_error, great_circle, icosphere, jitter, merged, translated,
};
use heat_geodesics::{HeatError, HeatGeodesicSolver, HeatOptions, Sources, geodesic_distances};

/// Two unit icospheres of `level`, the second three units away: two components.
fn two_spheres(level: usize) -> Mesh {
    let sphere = icosphere(level);
    merged(&sphere, &translated(&sphere, [3.0, 0.0, 0.0]))
}

#[test]
fn distances_between_components_are_infinite_and_within_them_unchanged() {
    let sphere = icosphere(2);
    let n = sphere.positions.len();
    let both = two_spheres(2);
    for robust in [false, true] {
        for symmetrize in [false, true] {
            let options = HeatOptions { robust, symmetrize, ..Default::default() };
            let alone =
                geodesic_distances(&sphere.positions, &sphere.faces, &Sources::All, &options)
                    .unwrap();
            let d =
                geodesic_distances(&both.positions, &both.faces, &Sources::All, &options).unwrap();
            let mut largest_change = 0.0f64;
            for s in 0..2 * n {
                assert_eq!(d.get(s, s), 0.0, "{options:?}: zero at source {s}");
                for v in 0..2 * n {
                    let distance = d.get(s, v);
                    if (s < n) != (v < n) {
                        assert_eq!(distance, f64::INFINITY, "{options:?}: {s} → {v}");
                    } else {
                        // The same sphere alone: the default shift δI acts vertex by vertex, so
                        // the blocks are those of each sphere (`PoissonShift::Mass` would halve
                        // its δ/A, A doubled).
                        let reference = alone.get(s % n, v % n);
                        largest_change = largest_change.max((distance - reference).abs());
                    }
                }
            }
            assert!(largest_change <= 1e-6, "{options:?}: within a sphere {largest_change:e}");
        }
    }
}

#[test]
fn the_gradient_ignores_infinite_distances_and_matches_finite_differences() {
    // Two different spheres (jittered apart), so that the gradient is not symmetric.
    let mesh = merged(
        &jitter(&icosphere(1), 0.05, &mut Random(21)),
        &translated(&jitter(&icosphere(1), 0.05, &mut Random(22)), [3.0, 0.5, 0.0]),
    );
    let n = mesh.positions.len();
    let sources = Sources::Vertices(vec![0, 50, 7, 81]);
    let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, HeatOptions::default()).unwrap();
    let (distances, state) = solver.forward(&mesh.positions, &sources).unwrap();
    let infinite = distances.values.iter().filter(|d| d.is_infinite()).count();
    assert_eq!(infinite, 4 * n / 2, "half of every row is on the other sphere");
    let mut random = Random(23);
    let bar: Vec<f64> = (distances.values.iter())
        .map(|d| if d.is_finite() { random.symmetric() } else { 0.0 })
        .collect();
    let gradient = state.vjp(&bar).unwrap();
    // A D̄ on an infinite distance (the gradient of a sum over every pair, say) is dropped:
    // an infinite distance is a constant.
    let on_infinite: Vec<f64> = bar
        .iter()
        .zip(&distances.values)
        .map(|(&b, d)| if d.is_finite() { b } else { 1.0 })
        .collect();
    assert_eq!(state.vjp(&on_infinite).unwrap(), gradient);
    // L = Σ over finite pairs of D̄ · D, against central differences.
    let loss = |solver: &mut HeatGeodesicSolver, positions: &[[f64; 3]]| -> f64 {
        let d = solver.distances(positions, &sources).unwrap();
        d.values.iter().zip(&bar).filter(|(d, _)| d.is_finite()).map(|(d, b)| d * b).sum()
    };
    let step = 1e-5;
    let relative = finite_difference_error(&mesh.positions, &gradient.positions, step, |p| {
        loss(&mut solver, p)
    });
    assert!(relative <= 1e-5, "relative error {relative:e}");
}

#[test]
fn a_face_wound_the_wrong_way_is_refused_at_construction_in_both_modes() {
    let mut mesh = icosphere(1);
    let [a, b, c] = mesh.faces[12];
    mesh.faces[12] = [a, c, b];
    let n = mesh.positions.len();
    for robust in [false, true] {
        let options = HeatOptions { robust, ..Default::default() };
        let error = HeatGeodesicSolver::new(n, &mesh.faces, options).unwrap_err();
        let HeatError::InconsistentOrientation { faces, edge } = error else {
            panic!("robust {robust}: {error}");
        };
        // Face 12 and a neighbour, both running the shared edge from edge[0] to edge[1].
        assert!(faces.contains(&12), "{faces:?}");
        let other = mesh.faces[faces[0] + faces[1] - 12];
        for face in [mesh.faces[12], other] {
            let runs = (0..3).any(|i| face[i] == edge[0] && face[(i + 1) % 3] == edge[1]);
            assert!(runs, "face {face:?} runs {edge:?}");
        }
        let message = error.to_string();
        assert!(message.contains("not consistently oriented"), "{message}");
        assert!(message.contains("reorient"), "{message}");
    }
}

#[test]
fn a_bowtie_vertex_joins_two_spheres_through_it() {
    // Sphere B is sphere A reflected through A's vertex 0 (and its faces rewound): the two
    // touch at that vertex only, which becomes one vertex with two fans of faces.
    let a = icosphere(3);
    let pinch = a.positions[0];
    let n = a.positions.len();
    let mut positions = a.positions.clone();
    positions.extend(a.positions[1..].iter().map(|p| [0, 1, 2].map(|i| 2.0 * pinch[i] - p[i])));
    let of_b = |v: u32| if v == 0 { 0 } else { v + n as u32 - 1 };
    let mut faces = a.faces.clone();
    faces.extend(a.faces.iter().map(|f| [of_b(f[0]), of_b(f[2]), of_b(f[1])]));
    let mesh = Mesh { positions, faces };
    let total = mesh.positions.len();
    // A source on A, a quarter of a great circle from the pinch.
    let source = (1..n).min_by(|&i, &j| {
        let off =
            |v: usize| (great_circle(a.positions[v], pinch) - std::f64::consts::FRAC_PI_2).abs();
        off(i).total_cmp(&off(j))
    });
    let source = source.unwrap() as u32;
    for robust in [false, true] {
        let options = HeatOptions { robust, ..Default::default() };
        let mut solver = HeatGeodesicSolver::new(total, &mesh.faces, options).unwrap();
        let d = solver.distances(&mesh.positions, &Sources::Vertices(vec![source])).unwrap();
        // On B, the shortest path runs through the pinch: d(s, p) + arc(p, w) on B.
        let to_pinch = great_circle(a.positions[source as usize], pinch);
        let (mut error, mut count) = (0.0, 0);
        for v in 1..n {
            let on_b = n + v - 1;
            let exact = to_pinch + great_circle(a.positions[v], pinch);
            error += (d.get(0, on_b) - exact).abs() / exact;
            count += 1;
        }
        let mean = error / count as f64;
        println!("robust {robust}: mean relative error on B {mean:.4}");
        // Measured: 0.48 % in both modes (no flips on an icosphere).
        assert!(mean < 0.02, "robust {robust}: mean relative error on B {mean}");
    }
}
