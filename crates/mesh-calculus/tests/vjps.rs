//! Every VJP of the crate against central finite differences (f64) on jittered icospheres, tori
//! and grids with boundary.
//!
//! Each check contracts the function's output with random weights `w` to a scalar
//! `L = ⟨w, f(x)⟩`, so that the VJP with `ȳ = w` must equal `∇L`; it is compared with the
//! central difference of `L` along a random direction `δ` (and, on one small mesh, along every
//! coordinate). Step `h = 1e-6 ×` the input's scale; central differences then carry an
//! `O(h²)` truncation error of about `1e-12` and a round-off error of about `ε/h ≈ 1e-10`
//! relative, so the tolerance is `1e-6` of the sum of the absolute contributions
//! `Σ |x̄_i δ_i|` (plus `1e-9` absolute for sums that cancel to zero).

mod common;

use common::{Mesh, Rng, any_mesh};
use mesh_calculus::*;
use proptest::prelude::*;

const STEP: f64 = 1e-6;
const TOLERANCE: f64 = 1e-6;

/// The random direction `δ` of [`directional_check`] for `seed`, and its step along it.
fn direction_and_step(x: &[f64], seed: u64) -> (Vec<f64>, f64) {
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-3);
    (Rng::new(seed).vector(x.len()), STEP * scale)
}

/// Compares `⟨gradient, δ⟩` with the central difference of `loss` along `δ`.
fn directional_check(
    loss: impl Fn(&[f64]) -> f64,
    x: &[f64],
    gradient: &[f64],
    seed: u64,
) -> Result<(), TestCaseError> {
    let (delta, h) = direction_and_step(x, seed);
    let plus: Vec<f64> = x.iter().zip(&delta).map(|(x, d)| x + h * d).collect();
    let minus: Vec<f64> = x.iter().zip(&delta).map(|(x, d)| x - h * d).collect();
    let finite_difference = (loss(&plus) - loss(&minus)) / (2.0 * h);
    let analytic: f64 = gradient.iter().zip(&delta).map(|(g, d)| g * d).sum();
    let magnitude: f64 = gradient.iter().zip(&delta).map(|(g, d)| (g * d).abs()).sum();
    prop_assert!(
        (finite_difference - analytic).abs() <= TOLERANCE * magnitude + 1e-9,
        "finite difference {finite_difference} vs VJP {analytic} (magnitude {magnitude})"
    );
    Ok(())
}

fn flatten(points: &[[f64; 3]]) -> Vec<f64> {
    points.iter().flatten().copied().collect()
}

fn unflatten(x: &[f64]) -> Vec<[f64; 3]> {
    x.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

fn dot_triples(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    dot(&flatten(a), &flatten(b))
}

fn random_triples(rng: &mut Rng, n: usize) -> Vec<[f64; 3]> {
    (0..n).map(|_| [rng.symmetric(), rng.symmetric(), rng.symmetric()]).collect()
}

/// The mesh, its topology and its edge lengths.
fn setup(mesh: &Mesh) -> (EdgeTopology, Vec<f64>) {
    let topology = EdgeTopology::new(mesh.positions.len(), &mesh.faces).unwrap();
    let lengths = edge_lengths(&mesh.positions, &topology.edges);
    (topology, lengths)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn edge_and_corner_lengths_vjp(mesh in any_mesh(), seed in any::<u64>()) {
        let (topology, lengths) = setup(&mesh);
        let mut rng = Rng::new(seed);
        let weights = rng.vector(topology.num_edges());
        let x = flatten(&mesh.positions);
        let gradient = flatten(&edge_lengths_vjp(&mesh.positions, &topology.edges, &weights));
        directional_check(|x| dot(&weights, &edge_lengths(&unflatten(x), &topology.edges)), &x, &gradient, seed ^ 1)?;

        let corner_weights = random_triples(&mut rng, mesh.faces.len());
        let gradient = flatten(&corner_lengths_from_positions_vjp(&mesh.positions, &mesh.faces, &corner_weights));
        directional_check(
            |x| dot_triples(&corner_weights, &corner_lengths_from_positions(&unflatten(x), &mesh.faces)),
            &x, &gradient, seed ^ 2,
        )?;

        // Gathering is linear, so its VJP must be its exact transpose.
        let gathered = corner_lengths_from_edges(&topology.face_edges, &lengths);
        let scattered = corner_lengths_from_edges_vjp(&topology.face_edges, topology.num_edges(), &corner_weights);
        let lhs = dot_triples(&gathered, &corner_weights);
        prop_assert!((lhs - dot(&lengths, &scattered)).abs() <= 1e-12 * (1.0 + lhs.abs()));
    }

    #[test]
    fn face_quantities_vjp(mesh in any_mesh(), seed in any::<u64>()) {
        let (topology, lengths) = setup(&mesh);
        let corners = |l: &[f64]| corner_lengths_from_edges(&topology.face_edges, l);
        let back = |bar: &[[f64; 3]]| corner_lengths_from_edges_vjp(&topology.face_edges, topology.num_edges(), bar);
        let corner_lengths = corners(&lengths);
        let mut rng = Rng::new(seed);
        let num_faces = mesh.faces.len();

        let area_weights = rng.vector(num_faces);
        let gradient = back(&face_areas_vjp(&corner_lengths, &area_weights));
        directional_check(|l| dot(&area_weights, &face_areas(&corners(l))), &lengths, &gradient, seed ^ 3)?;

        let cotan_weights = random_triples(&mut rng, num_faces);
        let gradient = back(&corner_cotans_vjp(&corner_lengths, &cotan_weights));
        directional_check(|l| dot_triples(&cotan_weights, &corner_cotans(&corners(l))), &lengths, &gradient, seed ^ 4)?;

        let hat_weights: Vec<[[f64; 2]; 3]> =
            (0..num_faces).map(|_| [0, 1, 2].map(|_| [rng.symmetric(), rng.symmetric()])).collect();
        let hat_loss = |l: &[f64]| -> f64 {
            face_hat_gradients(&corners(l))
                .iter()
                .zip(&hat_weights)
                .map(|(g, w)| (0..3).map(|c| g[c][0] * w[c][0] + g[c][1] * w[c][1]).sum::<f64>())
                .sum()
        };
        let gradient = back(&face_hat_gradients_vjp(&corner_lengths, &hat_weights));
        directional_check(hat_loss, &lengths, &gradient, seed ^ 5)?;

        let mass_weights = rng.vector(mesh.positions.len());
        let n = mesh.positions.len();
        let gradient = back(&face_areas_vjp(&corner_lengths, &lumped_mass_vjp(&mesh.faces, &mass_weights)));
        directional_check(
            |l| dot(&mass_weights, &lumped_mass(n, &mesh.faces, &face_areas(&corners(l)))),
            &lengths, &gradient, seed ^ 6,
        )?;

        let edge_weights = rng.vector(topology.num_edges());
        let gradient = back(&corner_cotans_vjp(&corner_lengths, &edge_cotan_weights_vjp(&topology.face_edges, &edge_weights)));
        directional_check(
            |l| dot(&edge_weights, &edge_cotan_weights(&topology.face_edges, topology.num_edges(), &corner_cotans(&corners(l)))),
            &lengths, &gradient, seed ^ 7,
        )?;
    }

    #[test]
    fn extrinsic_hat_gradients_vjp_matches(mesh in any_mesh(), seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        let weights: Vec<[[f64; 3]; 3]> =
            (0..mesh.faces.len()).map(|_| [0, 1, 2].map(|_| [rng.symmetric(), rng.symmetric(), rng.symmetric()])).collect();
        let loss = |x: &[f64]| -> f64 {
            extrinsic_hat_gradients(&unflatten(x), &mesh.faces)
                .iter()
                .zip(&weights)
                .map(|(g, w)| (0..3).map(|c| dot(&g[c], &w[c])).sum::<f64>())
                .sum()
        };
        let gradient = flatten(&extrinsic_hat_gradients_vjp(&mesh.positions, &mesh.faces, &weights));
        directional_check(loss, &flatten(&mesh.positions), &gradient, seed ^ 8)?;
    }

    #[test]
    fn gradient_assembly_vjps_chain_to_lengths(mesh in any_mesh(), seed in any::<u64>()) {
        let (topology, lengths) = setup(&mesh);
        let assembly = GradientAssembly::new(mesh.positions.len(), &mesh.faces);
        let mut rng = Rng::new(seed);
        let gradient_bar = rng.vector(assembly.nnz());
        let divergence_bar = rng.vector(assembly.nnz());
        let corners = |l: &[f64]| corner_lengths_from_edges(&topology.face_edges, l);
        // L = ⟨Ḡ, G(ℓ)⟩ + ⟨D̄, div(ℓ)⟩ on the shared pattern.
        let loss = |l: &[f64]| -> f64 {
            let corner_lengths = corners(l);
            let hat = face_hat_gradients(&corner_lengths);
            dot(&gradient_bar, &assembly.gradient_values(&hat))
                + dot(&divergence_bar, &assembly.divergence_values(&hat, &face_areas(&corner_lengths)))
        };
        let corner_lengths = corners(&lengths);
        let hat = face_hat_gradients(&corner_lengths);
        let areas = face_areas(&corner_lengths);
        let mut hat_bar = assembly.gradient_values_vjp(&gradient_bar);
        let (div_hat_bar, areas_bar) = assembly.divergence_values_vjp(&hat, &areas, &divergence_bar);
        for (total, extra) in hat_bar.iter_mut().zip(&div_hat_bar) {
            for c in 0..3 {
                total[c][0] += extra[c][0];
                total[c][1] += extra[c][1];
            }
        }
        let mut corner_bar = face_hat_gradients_vjp(&corner_lengths, &hat_bar);
        for (total, extra) in corner_bar.iter_mut().zip(face_areas_vjp(&corner_lengths, &areas_bar)) {
            for c in 0..3 {
                total[c] += extra[c];
            }
        }
        let gradient = corner_lengths_from_edges_vjp(&topology.face_edges, topology.num_edges(), &corner_bar);
        directional_check(loss, &lengths, &gradient, seed ^ 10)?;
    }

    #[test]
    fn mollification_then_cotans_vjp(mesh in any_mesh(), seed in any::<u64>()) {
        let (topology, lengths) = setup(&mesh);
        // A margin of 1.5 mean edge lengths is violated by some corner of every mesh here, so
        // ε > 0 and its dependence on the lengths is exercised.
        let relative_delta = 1.5;
        let mollified = IntrinsicMollification::new(&topology.face_edges, &lengths, relative_delta).unwrap();
        prop_assert!(mollified.epsilon > 0.0);
        let mollified_corners = corner_lengths_from_edges(&topology.face_edges, &mollified.edge_lengths);
        validate_corner_lengths(&mollified_corners).unwrap();
        let weights: Vec<[f64; 3]> = {
            let mut rng = Rng::new(seed);
            (0..mesh.faces.len()).map(|_| [rng.symmetric(), rng.symmetric(), rng.symmetric()]).collect()
        };
        let loss = |l: &[f64]| -> f64 {
            let m = IntrinsicMollification::new(&topology.face_edges, l, relative_delta).unwrap();
            dot_triples(&weights, &corner_cotans(&corner_lengths_from_edges(&topology.face_edges, &m.edge_lengths)))
        };
        let corner_bar = corner_cotans_vjp(&mollified_corners, &weights);
        let bar = corner_lengths_from_edges_vjp(&topology.face_edges, topology.num_edges(), &corner_bar);
        let gradient = mollified.edge_lengths_vjp(&bar);
        // ε is a maximum over corners, linear on each piece; skip near-ties where the check's
        // step crosses to another corner's piece (its second difference is then not zero).
        let (delta, h) = direction_and_step(&lengths, seed ^ 11);
        let epsilon = |sign: f64| {
            let shifted: Vec<f64> = lengths.iter().zip(&delta).map(|(l, d)| l + sign * h * d).collect();
            IntrinsicMollification::new(&topology.face_edges, &shifted, relative_delta).unwrap().epsilon
        };
        prop_assume!((epsilon(1.0) - 2.0 * mollified.epsilon + epsilon(-1.0)).abs() <= 1e-6 * h);
        directional_check(loss, &lengths, &gradient, seed ^ 11)?;
    }

    #[test]
    fn stiffness_vjp_from_values_to_positions(mesh in any_mesh(), seed in any::<u64>()) {
        let (topology, _) = setup(&mesh);
        let assembly = LaplacianAssembly::new(mesh.positions.len(), &mesh.faces);
        let values_bar = Rng::new(seed).vector(assembly.nnz());
        let loss = |x: &[f64]| -> f64 {
            let lengths = edge_lengths(&unflatten(x), &topology.edges);
            let cotans = corner_cotans(&corner_lengths_from_edges(&topology.face_edges, &lengths));
            dot(&values_bar, &assembly.stiffness_values(&cotans))
        };
        // Reverse chain: S̄ → cotangents → corner lengths → edge lengths → positions.
        let lengths = edge_lengths(&mesh.positions, &topology.edges);
        let corner_lengths = corner_lengths_from_edges(&topology.face_edges, &lengths);
        let cotans_bar = assembly.stiffness_values_vjp(&values_bar);
        let corner_bar = corner_cotans_vjp(&corner_lengths, &cotans_bar);
        let lengths_bar = corner_lengths_from_edges_vjp(&topology.face_edges, topology.num_edges(), &corner_bar);
        let gradient = flatten(&edge_lengths_vjp(&mesh.positions, &topology.edges, &lengths_bar));
        directional_check(loss, &flatten(&mesh.positions), &gradient, seed ^ 9)?;
    }
}

#[test]
fn stiffness_vjp_every_coordinate_on_a_small_torus() {
    // Coordinate by coordinate on one mesh, so an error confined to a few entries cannot hide
    // behind a random direction.
    let mut rng = Rng::new(11);
    let mut mesh = common::torus(6, 5);
    common::jitter(&mut mesh, 0.15, &mut rng);
    let topology = EdgeTopology::new(mesh.positions.len(), &mesh.faces).unwrap();
    let assembly = LaplacianAssembly::new(mesh.positions.len(), &mesh.faces);
    let values_bar = rng.vector(assembly.nnz());
    let loss = |l: &[f64]| -> f64 {
        let cotans = corner_cotans(&corner_lengths_from_edges(&topology.face_edges, l));
        dot(&values_bar, &assembly.stiffness_values(&cotans))
    };
    let lengths = edge_lengths(&mesh.positions, &topology.edges);
    let corner_lengths = corner_lengths_from_edges(&topology.face_edges, &lengths);
    let corner_bar =
        corner_cotans_vjp(&corner_lengths, &assembly.stiffness_values_vjp(&values_bar));
    let gradient =
        corner_lengths_from_edges_vjp(&topology.face_edges, topology.num_edges(), &corner_bar);
    for e in 0..lengths.len() {
        let h = STEP * lengths[e];
        let (mut plus, mut minus) = (lengths.clone(), lengths.clone());
        plus[e] += h;
        minus[e] -= h;
        let finite_difference = (loss(&plus) - loss(&minus)) / (2.0 * h);
        assert!(
            (finite_difference - gradient[e]).abs() <= TOLERANCE * (1.0 + gradient[e].abs()),
            "edge {e}: {finite_difference} vs {}",
            gradient[e]
        );
    }
}
