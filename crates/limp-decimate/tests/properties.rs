//! Property tests: arbitrary index soups never panic, and valid jittered meshes always reach
//! the exact target with their topology.

mod common;

use common::{SplitMix, check_oriented_manifold};
use limp_decimate::{DecimateOptions, decimate_arrays};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Any soup of indices and coordinates (out of range, repeated, non-manifold, NaN) gives
    /// a result or an error, never a panic; a result is a manifold with the exact count.
    #[test]
    fn arbitrary_index_soups_never_panic(
        num_vertices in 0usize..12,
        faces in prop::collection::vec([0u32..14, 0u32..14, 0u32..14], 0..24),
        coordinates in prop::collection::vec(
            prop_oneof![8 => -2.0f64..2.0, 1 => Just(f64::NAN), 1 => Just(0.0)], 36),
        target in 0usize..14,
    ) {
        let positions: Vec<[f64; 3]> = (0..num_vertices)
            .map(|v| [coordinates[3 * v], coordinates[3 * v + 1], coordinates[3 * v + 2]])
            .collect();
        if let Ok(out) = decimate_arrays(&positions, &faces, &DecimateOptions::vertices(target)) {
            prop_assert_eq!(out.positions.len(), target);
            check_oriented_manifold(target, &out.faces);
        }
    }

    /// A jittered icosphere (162 vertices) reaches every target down to 12 vertices, closed
    /// and genus 0.
    #[test]
    fn jittered_spheres_reach_every_target(seed in any::<u64>(), target in 12usize..162) {
        let sphere = limp_mesh::generators::icosphere(2);
        let mut rng = SplitMix(seed);
        let positions: Vec<[f64; 3]> = sphere
            .positions
            .iter()
            .map(|p| p.map(|x| x * (1.0 + 0.05 * rng.symmetric())))
            .collect();
        let out = decimate_arrays(&positions, &sphere.faces, &DecimateOptions::vertices(target))
            .unwrap();
        prop_assert_eq!(out.positions.len(), target);
        let (closed, euler) = check_oriented_manifold(target, &out.faces);
        prop_assert!(closed);
        prop_assert_eq!(euler, 2);
    }
}
