//! Property tests of the operator identities on jittered icospheres, tori and grids with
//! boundary under random rigid motions and scales: symmetry, null space and semi-definiteness of
//! `S`, `S = Gᵀ W G`, `S = d0ᵀ ⋆1 d0`, `d1 d0 = 0`, area sums, exactness on linear functions,
//! positions-versus-lengths agreement and invariances.

mod common;

use common::{Mesh, Rng, Similarity, any_mesh, closed_mesh, dense, max_abs};
use mesh_calculus::*;
use nalgebra::DMatrix;
use proptest::prelude::*;

/// Everything built the intrinsic way (from edge lengths).
struct Operators {
    topology: EdgeTopology,
    corner_lengths: Vec<[f64; 3]>,
    areas: Vec<f64>,
    cotans: Vec<[f64; 3]>,
    assembly: LaplacianAssembly,
    stiffness: DMatrix<f64>,
}

fn operators(mesh: &Mesh) -> Operators {
    let n = mesh.positions.len();
    let topology = EdgeTopology::new(n, &mesh.faces).unwrap();
    let lengths = edge_lengths(&mesh.positions, &topology.edges);
    let corner_lengths = corner_lengths_from_edges(&topology.face_edges, &lengths);
    validate_corner_lengths(&corner_lengths).unwrap();
    let areas = face_areas(&corner_lengths);
    let cotans = corner_cotans(&corner_lengths);
    let assembly = LaplacianAssembly::new(n, &mesh.faces);
    let stiffness = dense(&assembly.to_csc(assembly.stiffness_values(&cotans)));
    Operators { topology, corner_lengths, areas, cotans, assembly, stiffness }
}

/// Entry scale of S for relative tolerances: its largest diagonal entry.
fn scale_of(matrix: &DMatrix<f64>) -> f64 {
    max_abs(matrix).max(f64::MIN_POSITIVE)
}

// Tolerances: every identity below holds exactly in real arithmetic; 1e-12 relative to the
// largest entry leaves room for the O(#neighbours · ε) round-off of the sums involved.
const RELATIVE: f64 = 1e-12;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn stiffness_is_symmetric_with_constants_in_its_kernel(mesh in any_mesh()) {
        let ops = operators(&mesh);
        let s = &ops.stiffness;
        let scale = scale_of(s);
        prop_assert!(max_abs(&(s - s.transpose())) <= RELATIVE * scale);
        let ones = nalgebra::DVector::from_element(s.ncols(), 1.0);
        prop_assert!((s * ones).amax() <= RELATIVE * scale);
        // nnz = #V + 2#E on a simplicial mesh.
        prop_assert_eq!(ops.assembly.nnz(), mesh.positions.len() + 2 * ops.topology.num_edges());
    }

    #[test]
    fn stiffness_is_positive_semidefinite(mesh in any_mesh(), seed in any::<u64>()) {
        let ops = operators(&mesh);
        let s = &ops.stiffness;
        // Exact check: the smallest eigenvalue is zero up to round-off.
        let eigenvalues = s.clone().symmetric_eigenvalues();
        prop_assert!(eigenvalues.min() >= -1e-10 * scale_of(s), "λ_min = {}", eigenvalues.min());
        let x = nalgebra::DVector::from_vec(Rng::new(seed).vector(s.ncols()));
        prop_assert!(x.dot(&(s * &x)) >= -1e-12 * scale_of(s) * x.norm_squared());
    }

    #[test]
    fn stiffness_factors_through_both_gradients(mesh in any_mesh()) {
        let n = mesh.positions.len();
        let ops = operators(&mesh);
        let scale = scale_of(&ops.stiffness);
        // Intrinsic: G is 2#F × #V, W = diag(A_f) ⊗ I₂.
        let hat = face_hat_gradients(&ops.corner_lengths);
        let g = dense(&intrinsic_gradient(n, &mesh.faces, &hat));
        let w = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            2 * ops.areas.len(),
            ops.areas.iter().flat_map(|&a| [a, a]),
        ));
        prop_assert!(max_abs(&(g.transpose() * &w * &g - &ops.stiffness)) <= RELATIVE * scale);
        // Extrinsic: G is 3#F × #V from positions, W = diag(A_f) ⊗ I₃.
        let hat3 = extrinsic_hat_gradients(&mesh.positions, &mesh.faces);
        let g3 = dense(&extrinsic_gradient(n, &mesh.faces, &hat3));
        let w3 = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            3 * ops.areas.len(),
            ops.areas.iter().flat_map(|&a| [a, a, a]),
        ));
        prop_assert!(max_abs(&(g3.transpose() * &w3 * &g3 - &ops.stiffness)) <= RELATIVE * scale);
        // The weak divergence is the negative area-weighted adjoint: div ∘ G = −S.
        let div = dense(&intrinsic_divergence(n, &mesh.faces, &hat, &ops.areas));
        prop_assert!(max_abs(&(div * &g + &ops.stiffness)) <= RELATIVE * scale);
        let div3 = dense(&extrinsic_divergence(n, &mesh.faces, &hat3, &ops.areas));
        prop_assert!(max_abs(&(div3 * &g3 + &ops.stiffness)) <= RELATIVE * scale);
    }

    #[test]
    fn exterior_derivatives_and_hodge_star(mesh in any_mesh()) {
        let n = mesh.positions.len();
        let ops = operators(&mesh);
        let d0 = dense(&exterior_derivative_0(n, &ops.topology.edges));
        let d1 = dense(&exterior_derivative_1(&mesh.faces, &ops.topology));
        prop_assert_eq!(max_abs(&(&d1 * &d0)), 0.0);
        let weights = edge_cotan_weights(&ops.topology.face_edges, ops.topology.num_edges(), &ops.cotans);
        let star1 = dense(&hodge_star_1(&weights));
        let scale = scale_of(&ops.stiffness);
        prop_assert!(max_abs(&(d0.transpose() * star1 * &d0 - &ops.stiffness)) <= RELATIVE * scale);
        let star2 = dense(&hodge_star_2(&ops.areas).unwrap());
        for f in 0..ops.areas.len() {
            prop_assert!((star2[(f, f)] * ops.areas[f] - 1.0).abs() < 1e-14);
        }
        let star0 = dense(&hodge_star_0(&lumped_mass(n, &mesh.faces, &ops.areas)));
        prop_assert_eq!(star0.nrows(), n);
    }

    #[test]
    fn dual_areas_sum_to_the_total_area(mesh in any_mesh()) {
        let n = mesh.positions.len();
        let ops = operators(&mesh);
        let total: f64 = ops.areas.iter().sum();
        let mass = lumped_mass(n, &mesh.faces, &ops.areas);
        prop_assert!((mass.iter().sum::<f64>() - total).abs() <= 1e-12 * total);
        for kind in [DualAreaKind::Barycentric, DualAreaKind::MixedVoronoi] {
            let dual = vertex_dual_areas(n, &mesh.faces, &ops.corner_lengths, kind);
            prop_assert!((dual.iter().sum::<f64>() - total).abs() <= 1e-12 * total);
            prop_assert!(dual.iter().all(|&a| a > 0.0));
        }
        let barycentric = vertex_dual_areas(n, &mesh.faces, &ops.corner_lengths, DualAreaKind::Barycentric);
        for (a, b) in barycentric.iter().zip(&mass) {
            prop_assert!((a - b).abs() <= 1e-14 * total);
        }
    }

    #[test]
    fn divergence_of_a_constant_field_sums_to_zero(mesh in closed_mesh(), seed in any::<u64>()) {
        let n = mesh.positions.len();
        let ops = operators(&mesh);
        let hat3 = extrinsic_hat_gradients(&mesh.positions, &mesh.faces);
        let div = intrinsic_or_extrinsic_divergence_of_constant(&mesh, &hat3, &ops.areas, seed);
        let magnitude: f64 = ops.areas.iter().sum::<f64>().sqrt();
        prop_assert!(div.iter().sum::<f64>().abs() <= 1e-12 * magnitude);
        prop_assert_eq!(div.len(), n);
    }

    #[test]
    fn gradient_of_a_linear_function_is_exact(mesh in any_mesh(), seed in any::<u64>()) {
        let n = mesh.positions.len();
        let ops = operators(&mesh);
        let mut rng = Rng::new(seed);
        let a = [rng.symmetric(), rng.symmetric(), rng.symmetric()];
        let u = nalgebra::DVector::from_iterator(
            n,
            mesh.positions.iter().map(|p| a[0] * p[0] + a[1] * p[1] + a[2] * p[2] + 0.7),
        );
        let hat3 = extrinsic_hat_gradients(&mesh.positions, &mesh.faces);
        let g3u = dense(&extrinsic_gradient(n, &mesh.faces, &hat3)) * &u;
        let hat = face_hat_gradients(&ops.corner_lengths);
        let gu = dense(&intrinsic_gradient(n, &mesh.faces, &hat)) * &u;
        for (f, face) in mesh.faces.iter().enumerate() {
            // The exact gradient is a projected onto the face plane.
            let p = [0, 1, 2].map(|c| mesh.positions[face[c] as usize]);
            let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
            let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
            let normal = nalgebra::Vector3::from(e1).cross(&nalgebra::Vector3::from(e2)).normalize();
            let a = nalgebra::Vector3::from(a);
            let tangent = a - normal * normal.dot(&a);
            for d in 0..3 {
                prop_assert!((g3u[3 * f + d] - tangent[d]).abs() <= 1e-10 * (1.0 + a.norm()));
            }
            // Intrinsically the frame is the face's own, so only the length is comparable.
            let length = (gu[2 * f].powi(2) + gu[2 * f + 1].powi(2)).sqrt();
            prop_assert!((length - tangent.norm()).abs() <= 1e-10 * (1.0 + a.norm()));
        }
    }

    #[test]
    fn operators_from_positions_equal_operators_from_lengths(mesh in any_mesh()) {
        let ops = operators(&mesh);
        let from_positions = dense(&cotan_laplacian(&mesh.positions, &mesh.faces).unwrap());
        prop_assert!(max_abs(&(from_positions - &ops.stiffness)) <= RELATIVE * scale_of(&ops.stiffness));
        let direct = corner_lengths_from_positions(&mesh.positions, &mesh.faces);
        prop_assert_eq!(&direct, &ops.corner_lengths);
        // Heron's area from lengths equals half the cross product from positions.
        for (face, &area) in mesh.faces.iter().zip(&ops.areas) {
            let p = [0, 1, 2].map(|c| nalgebra::Vector3::from(mesh.positions[face[c] as usize]));
            let cross = 0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm();
            prop_assert!((cross - area).abs() <= 1e-12 * area);
        }
    }

    #[test]
    fn stiffness_is_similarity_invariant_and_mass_scales_by_the_square(
        mesh in any_mesh(),
        seed in any::<u64>(),
    ) {
        let n = mesh.positions.len();
        let ops = operators(&mesh);
        let motion = Similarity::random(&mut Rng::new(seed));
        let moved = Mesh {
            positions: mesh.positions.iter().map(|&p| motion.apply(p)).collect(),
            ..mesh.clone()
        };
        let moved_ops = operators(&moved);
        // Positions are O(10) after translation, so relative round-off in the lengths is
        // larger than ε; 1e-9 of the entry scale is still far below any real change.
        prop_assert!(max_abs(&(&moved_ops.stiffness - &ops.stiffness)) <= 1e-9 * scale_of(&ops.stiffness));
        let mass = lumped_mass(n, &mesh.faces, &ops.areas);
        let moved_mass = lumped_mass(n, &moved.faces, &moved_ops.areas);
        let s2 = motion.scale * motion.scale;
        for (m, moved) in mass.iter().zip(&moved_mass) {
            prop_assert!((moved - s2 * m).abs() <= 1e-9 * s2 * m);
        }
    }
}

/// Weak divergence of a random constant ambient vector field.
fn intrinsic_or_extrinsic_divergence_of_constant(
    mesh: &Mesh,
    hat3: &[[[f64; 3]; 3]],
    areas: &[f64],
    seed: u64,
) -> Vec<f64> {
    let n = mesh.positions.len();
    let mut rng = Rng::new(seed);
    let field = [rng.symmetric(), rng.symmetric(), rng.symmetric()];
    let div = extrinsic_divergence(n, &mesh.faces, hat3, areas);
    let x = nalgebra::DVector::from_iterator(
        3 * mesh.faces.len(),
        (0..mesh.faces.len()).flat_map(|_| field),
    );
    (dense(&div) * x).iter().copied().collect()
}

#[test]
fn divergence_is_the_negative_area_weighted_adjoint_of_the_gradient() {
    // ⟨div X, u⟩ = −⟨X, G u⟩_W for arbitrary X and u on a grid with boundary.
    let mut rng = Rng::new(7);
    let mut mesh = common::grid(6, 5);
    common::jitter(&mut mesh, 0.2, &mut rng);
    let n = mesh.positions.len();
    let corner_lengths = corner_lengths_from_positions(&mesh.positions, &mesh.faces);
    let areas = face_areas(&corner_lengths);
    let hat = face_hat_gradients(&corner_lengths);
    let g = dense(&intrinsic_gradient(n, &mesh.faces, &hat));
    let div = dense(&intrinsic_divergence(n, &mesh.faces, &hat, &areas));
    let x = nalgebra::DVector::from_vec(rng.vector(2 * mesh.faces.len()));
    let u = nalgebra::DVector::from_vec(rng.vector(n));
    let lhs = (&div * &x).dot(&u);
    let gu = &g * &u;
    let rhs: f64 = -(0..mesh.faces.len())
        .map(|f| areas[f] * (x[2 * f] * gu[2 * f] + x[2 * f + 1] * gu[2 * f + 1]))
        .sum::<f64>();
    assert!((lhs - rhs).abs() < 1e-12 * (1.0 + lhs.abs()), "{lhs} vs {rhs}");
}
