//! Invariants of the heat distances: zero at the sources, symmetry when asked, scale
//! equivariance, rigid-motion invariance, unit gradient away from the sources, backend
//! agreement, solver reuse, and the errors on bad input.

mod common;

use common::{Mesh, Random, icosphere, jitter};
use heat_geodesics::CholeskyBackend;
use heat_geodesics::{
    HeatError, HeatGeodesicSolver, HeatOptions, Sources, TimeStep, geodesic_distances,
};
use proptest::prelude::*;

fn all_pairs(mesh: &Mesh, options: &HeatOptions) -> Vec<f64> {
    geodesic_distances(&mesh.positions, &mesh.faces, &Sources::All, options).unwrap().values
}

fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// A rotation from three angles, applied with a scale and a translation.
fn transform(mesh: &Mesh, angles: [f64; 3], scale: f64, shift: [f64; 3]) -> Mesh {
    let (a, b, c) = (angles[0], angles[1], angles[2]);
    let rz = [[a.cos(), -a.sin(), 0.0], [a.sin(), a.cos(), 0.0], [0.0, 0.0, 1.0]];
    let ry = [[b.cos(), 0.0, b.sin()], [0.0, 1.0, 0.0], [-b.sin(), 0.0, b.cos()]];
    let rx = [[1.0, 0.0, 0.0], [0.0, c.cos(), -c.sin()], [0.0, c.sin(), c.cos()]];
    let apply = |m: [[f64; 3]; 3], p: [f64; 3]| {
        [0, 1, 2].map(|i| m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2])
    };
    let positions = mesh
        .positions
        .iter()
        .map(|&p| {
            let q = apply(rx, apply(ry, apply(rz, p)));
            [0, 1, 2].map(|i| scale * q[i] + shift[i])
        })
        .collect();
    Mesh { positions, faces: mesh.faces.clone() }
}

#[test]
fn solvers_and_states_can_move_between_threads() {
    fn assert_send<T: Send>() {}
    assert_send::<HeatGeodesicSolver>();
    assert_send::<heat_geodesics::HeatState>();
}

#[test]
fn distances_vanish_at_sources_and_are_positive_elsewhere() {
    let mesh = jitter(&icosphere(2), 0.02, &mut Random(1));
    let sources = Sources::Vertices(vec![0, 77, 5, 77]);
    let d = geodesic_distances(&mesh.positions, &mesh.faces, &sources, &HeatOptions::default())
        .unwrap();
    assert_eq!(d.sources, vec![0, 77, 5, 77]);
    for (r, &s) in d.sources.iter().enumerate() {
        assert_eq!(d.get(r, s as usize), 0.0);
        for v in 0..d.num_vertices {
            assert!(v == s as usize || d.get(r, v) > 0.0, "row {r} vertex {v}");
        }
    }
    // Repeated sources give identical rows.
    assert_eq!(d.row(1), d.row(3));
}

#[test]
fn symmetrize_gives_a_symmetric_matrix_close_to_the_plain_one() {
    let mesh = jitter(&icosphere(2), 0.03, &mut Random(2));
    let n = mesh.positions.len();
    let plain = all_pairs(&mesh, &HeatOptions::default());
    let symmetric = all_pairs(&mesh, &HeatOptions { symmetrize: true, ..Default::default() });
    for i in 0..n {
        for j in 0..n {
            assert_eq!(symmetric[i * n + j], symmetric[j * n + i]);
            assert_eq!(symmetric[i * n + j], 0.5 * (plain[i * n + j] + plain[j * n + i]));
        }
    }
    assert!(max_difference(&plain, &symmetric) > 0.0, "the heat method is not symmetric by itself");
    let subset = Sources::Vertices(vec![1, 2]);
    let error = geodesic_distances(
        &mesh.positions,
        &mesh.faces,
        &subset,
        &HeatOptions { symmetrize: true, ..Default::default() },
    );
    assert_eq!(error.unwrap_err(), HeatError::SymmetrizeNeedsAllSources);
}

#[test]
fn gradient_of_the_distance_has_unit_norm_away_from_the_sources() {
    // Per face, |∇d| from the three vertex values in the face's plane; averaged over faces
    // farther than 0.3 from the source and closer than 2.5 (the antipode is a cut point).
    let mesh = icosphere(4);
    let d = geodesic_distances(
        &mesh.positions,
        &mesh.faces,
        &Sources::Vertices(vec![0]),
        &HeatOptions::default(),
    )
    .unwrap();
    let (mut sum, mut count) = (0.0, 0);
    for face in &mesh.faces {
        let [a, b, c] = face.map(|v| v as usize);
        let (pa, pb, pc) = (mesh.positions[a], mesh.positions[b], mesh.positions[c]);
        let e1 = [0, 1, 2].map(|i| pb[i] - pa[i]);
        let e2 = [0, 1, 2].map(|i| pc[i] - pa[i]);
        let (d1, d2) = (d.get(0, b) - d.get(0, a), d.get(0, c) - d.get(0, a));
        let g11: f64 = e1.iter().map(|x| x * x).sum();
        let g22: f64 = e2.iter().map(|x| x * x).sum();
        let g12: f64 = e1.iter().zip(&e2).map(|(x, y)| x * y).sum();
        let det = g11 * g22 - g12 * g12;
        // |∇d|² = [d1 d2] G⁻¹ [d1 d2]ᵀ with G the Gram matrix of the two edges.
        let squared = (g22 * d1 * d1 - 2.0 * g12 * d1 * d2 + g11 * d2 * d2) / det;
        let mean = (d.get(0, a) + d.get(0, b) + d.get(0, c)) / 3.0;
        if mean > 0.3 && mean < 2.5 {
            sum += squared.sqrt();
            count += 1;
        }
    }
    let mean_norm = sum / count as f64;
    assert!((mean_norm - 1.0).abs() < 0.02, "mean |∇d| = {mean_norm}");
}

#[test]
fn faer_and_nalgebra_sparse_backends_agree() {
    let mesh = jitter(&icosphere(2), 0.05, &mut Random(3));
    for robust in [false, true] {
        let faer = all_pairs(&mesh, &HeatOptions { robust, ..Default::default() });
        let reference = all_pairs(
            &mesh,
            &HeatOptions { robust, backend: CholeskyBackend::NalgebraSparse, ..Default::default() },
        );
        let difference = max_difference(&faer, &reference);
        assert!(difference <= 1e-9, "robust {robust}: max difference {difference:e}");
    }
}

#[test]
fn panel_width_and_threads_do_not_change_the_result() {
    let mesh = jitter(&icosphere(2), 0.05, &mut Random(4));
    let reference = all_pairs(&mesh, &HeatOptions::default());
    for (chunk_columns, threads) in [(1, 1), (7, 2), (64, 0), (1000, 1)] {
        let d = all_pairs(&mesh, &HeatOptions { chunk_columns, threads, ..Default::default() });
        assert!(max_difference(&d, &reference) <= 1e-12, "chunk {chunk_columns} threads {threads}");
    }
}

#[test]
fn a_reused_solver_matches_fresh_ones_and_keeps_states_valid() {
    let base = icosphere(2);
    let first = jitter(&base, 0.05, &mut Random(5));
    let second = jitter(&base, 0.2, &mut Random(6));
    let mut solver =
        HeatGeodesicSolver::new(base.positions.len(), &base.faces, HeatOptions::default()).unwrap();
    let (d1, state1) = solver.forward(&first.positions, &Sources::All).unwrap();
    let d2 = solver.distances(&second.positions, &Sources::All).unwrap();
    assert_eq!(d1.values, all_pairs(&first, &HeatOptions::default()));
    assert_eq!(d2.values, all_pairs(&second, &HeatOptions::default()));
    // The first state still refers to the first geometry.
    let bar = vec![1.0; d1.values.len()];
    let (_, fresh_state) =
        HeatGeodesicSolver::new(base.positions.len(), &base.faces, HeatOptions::default())
            .unwrap()
            .forward(&first.positions, &Sources::All)
            .unwrap();
    assert_eq!(state1.vjp(&bar).unwrap(), fresh_state.vjp(&bar).unwrap());
    // prefactor + solve = distances.
    solver.prefactor(&first.positions).unwrap();
    assert_eq!(solver.solve(&Sources::Vertices(vec![9])).unwrap().row(0), d1.row(9));
}

#[test]
fn bad_input_is_reported_with_its_index() {
    let mesh = icosphere(1);
    let n = mesh.positions.len();
    let options = HeatOptions::default();
    let mut positions = mesh.positions.clone();
    positions[7][1] = f64::NAN;
    assert_eq!(
        geodesic_distances(&positions, &mesh.faces, &Sources::All, &options).unwrap_err(),
        HeatError::NonFinitePosition { vertex: 7 }
    );
    // Collapse face 3: one of its vertices moves onto another (a zero-length edge).
    let mut positions = mesh.positions.clone();
    let [a, _, c] = mesh.faces[3].map(|v| v as usize);
    positions[c] = positions[a];
    assert!(matches!(
        geodesic_distances(
            &positions,
            &mesh.faces,
            &Sources::All,
            &HeatOptions { robust: false, ..options.clone() }
        ),
        Err(HeatError::DegenerateFace { .. })
    ));
    // A third face on an existing edge.
    let mut faces = mesh.faces.clone();
    let [p, q, _] = faces[0];
    let far = (0..n as u32).find(|v| !mesh.faces[0].contains(v)).unwrap();
    faces.push([p, q, far]);
    assert!(matches!(
        HeatGeodesicSolver::new(n, &faces, options.clone()),
        Err(HeatError::NonManifold(_))
    ));
    // An extra vertex that no face uses.
    assert_eq!(
        HeatGeodesicSolver::new(n + 1, &mesh.faces, options.clone()).unwrap_err(),
        HeatError::UnreferencedVertex { vertex: n }
    );
    assert!(matches!(
        geodesic_distances(
            &mesh.positions,
            &mesh.faces,
            &Sources::Vertices(vec![n as u32]),
            &options
        ),
        Err(HeatError::SourceOutOfRange { .. })
    ));
    let bad = HeatOptions { time_step: TimeStep::Coefficient(-1.0), ..Default::default() };
    assert!(matches!(
        HeatGeodesicSolver::new(n, &mesh.faces, bad),
        Err(HeatError::InvalidOption { .. })
    ));
    let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options).unwrap();
    assert_eq!(solver.solve(&Sources::All).unwrap_err(), HeatError::NotPrefactored);
    let (_, state) = solver.forward(&mesh.positions, &Sources::Vertices(vec![1])).unwrap();
    assert!(matches!(state.vjp(&[1.0]), Err(HeatError::GradientShapeMismatch { .. })));
    let mut bar = vec![0.0; n];
    bar[4] = f64::INFINITY;
    assert_eq!(state.vjp(&bar).unwrap_err(), HeatError::NonFiniteGradient { index: 4 });
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// d(sRX + b) = s·d(X) with t = c·h² (t scales with the mesh).
    #[test]
    fn scale_equivariance_and_rigid_invariance(
        seed in any::<u64>(), scale in 0.01f64..100.0,
        a in -3.1f64..3.1, b in -3.1f64..3.1, c in -3.1f64..3.1,
        shift in proptest::array::uniform3(-10.0f64..10.0), robust in any::<bool>(),
    ) {
        let mesh = jitter(&icosphere(1), 0.1, &mut Random(seed));
        let options = HeatOptions { robust, ..Default::default() };
        let reference = all_pairs(&mesh, &options);
        let moved = all_pairs(&transform(&mesh, [a, b, c], scale, shift), &options);
        let largest = reference.iter().fold(0.0f64, |m, v| m.max(*v));
        for (x, y) in reference.iter().zip(&moved) {
            prop_assert!((scale * x - y).abs() <= 1e-8 * scale * largest, "{} vs {}", scale * x, y);
        }
    }
}
