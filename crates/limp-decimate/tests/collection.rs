//! Joint decimation of a procedurally posed family: one collapse sequence, shared faces,
//! kept vertices in correspondence, guards holding on every shape.

mod common;

use common::{check_oriented_manifold, noisy_blob, posed, signed_volume};
use limp_decimate::metrics::max_corner_angle_degrees;
use limp_decimate::{
    DecimateError, DecimateOptions, Placement, decimate_arrays, decimate_collection,
};

#[test]
fn a_posed_family_decimates_to_one_connectivity_in_correspondence() {
    let (template, faces) = noisy_blob(12, 0.05, 5);
    let shapes: Vec<Vec<[f64; 3]>> = (0..6).map(|i| posed(&template, i)).collect();
    let views: Vec<&[[f64; 3]]> = shapes.iter().map(Vec::as_slice).collect();
    let target = 300;
    let out = decimate_collection(&views, &faces, &DecimateOptions::vertices(target)).unwrap();
    assert_eq!(out.positions.len(), shapes.len());
    assert_eq!(out.kept_vertices.len(), target);
    let (closed, euler) = check_oriented_manifold(target, &out.faces);
    assert!(closed);
    assert_eq!(euler, 2);
    for (s, shape) in shapes.iter().enumerate() {
        // Vertex i of every output is input vertex kept_vertices[i] of the same shape.
        assert_eq!(out.positions[s].len(), target);
        for (i, &v) in out.kept_vertices.iter().enumerate() {
            assert_eq!(out.positions[s][i], shape[v as usize]);
        }
        // Every pose keeps its orientation and volume, and its triangles stay well shaped.
        let volume_in = signed_volume(shape, &faces);
        let volume_out = signed_volume(&out.positions[s], &out.faces);
        assert!(volume_out > 0.0 && (volume_out / volume_in - 1.0).abs() < 0.1, "shape {s}");
        let angle = max_corner_angle_degrees(&out.positions[s], &out.faces);
        assert!(angle < 165.0, "shape {s}: max angle {angle}");
    }
    // One shape alone is decimated differently: the joint costs do see every pose.
    let alone = decimate_arrays(&shapes[3], &faces, &DecimateOptions::vertices(target)).unwrap();
    assert_ne!(alone.kept_vertices, out.kept_vertices);
}

#[test]
fn a_collection_of_one_matches_single_mesh_decimation() {
    let (template, faces) = noisy_blob(8, 0.1, 9);
    let out = decimate_collection(&[&template], &faces, &DecimateOptions::vertices(150)).unwrap();
    let single = decimate_arrays(&template, &faces, &DecimateOptions::vertices(150)).unwrap();
    assert_eq!(out.faces, single.faces);
    assert_eq!(out.kept_vertices, single.kept_vertices);
    assert_eq!(out.positions[0], single.positions);
}

#[test]
fn collection_errors_name_the_shape() {
    let (template, faces) = noisy_blob(4, 0.0, 1);
    let short = &template[..template.len() - 1];
    assert_eq!(
        decimate_collection(&[&template, short], &faces, &DecimateOptions::vertices(50))
            .unwrap_err(),
        DecimateError::ShapeSizeMismatch {
            shape: 1,
            expected: template.len(),
            found: template.len() - 1
        }
    );
    assert_eq!(
        decimate_collection(&[], &faces, &DecimateOptions::vertices(50)).unwrap_err(),
        DecimateError::NoShapes
    );
    let mut bad = template.clone();
    bad[7][2] = f64::INFINITY;
    assert_eq!(
        decimate_collection(&[&template, &bad], &faces, &DecimateOptions::vertices(50))
            .unwrap_err(),
        DecimateError::NonFinitePosition { shape: 1, vertex: 7 }
    );
    let mut optimal = DecimateOptions::vertices(50);
    optimal.placement = Placement::Optimal;
    assert!(matches!(
        decimate_collection(&[&template, &template], &faces, &optimal).unwrap_err(),
        DecimateError::InvalidOptions { .. }
    ));
}
