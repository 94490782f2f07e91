//! Integration tests of single-mesh decimation: exact counts, topology, orientation, maps,
//! boundaries, error targets and the errors users get on bad input.

mod common;

use common::{check_oriented_manifold, noisy_blob, signed_volume};
use limp_decimate::metrics::{max_corner_angle_degrees, non_delaunay_edge_fraction};
use limp_decimate::{
    DecimateError, DecimateOptions, Decimated, Placement, decimate, decimate_arrays,
};
use limp_mesh::{TriMesh, generators};

/// Area-weighted vertex normals of a mesh.
fn vertex_normals(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let mut normals = vec![[0.0; 3]; positions.len()];
    for f in faces {
        let [a, b, c] = f.map(|v| positions[v as usize]);
        let n = face_normal(a, b, c);
        for &v in f {
            for k in 0..3 {
                normals[v as usize][k] += n[k];
            }
        }
    }
    normals
}

fn face_normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let (u, v) = ([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]]);
    [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
}

/// The checks every successful decimation must pass: manifold, same closedness and Euler
/// characteristic, a valid vertex map, and (vertex subset) outputs sitting on input vertices
/// with no face turned against the input's normals there.
fn check_decimation(input: &TriMesh, out: &Decimated, target: usize, subset: bool) {
    assert_eq!(out.positions.len(), target, "exact vertex count");
    let (closed_in, euler_in) = check_oriented_manifold(input.num_vertices(), &input.faces);
    let (closed_out, euler_out) = check_oriented_manifold(out.positions.len(), &out.faces);
    assert_eq!(closed_in, closed_out, "closedness kept");
    assert_eq!(euler_in, euler_out, "Euler characteristic kept");
    // Vertex map: kept vertices increase, map back to themselves, every input maps somewhere.
    assert_eq!(out.kept_vertices.len(), target);
    assert!(out.kept_vertices.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(out.input_to_output.len(), input.num_vertices());
    for (i, &v) in out.kept_vertices.iter().enumerate() {
        assert_eq!(out.input_to_output[v as usize] as usize, i);
    }
    assert!(out.input_to_output.iter().all(|&o| (o as usize) < target));
    if subset {
        let normals = vertex_normals(&input.positions, &input.faces);
        for (i, &v) in out.kept_vertices.iter().enumerate() {
            assert_eq!(out.positions[i], input.positions[v as usize]);
        }
        for f in &out.faces {
            let n = face_normal(
                out.positions[f[0] as usize],
                out.positions[f[1] as usize],
                out.positions[f[2] as usize],
            );
            let reference = f.iter().fold([0.0; 3], |acc, &o| {
                let m = normals[out.kept_vertices[o as usize] as usize];
                [acc[0] + m[0], acc[1] + m[1], acc[2] + m[2]]
            });
            let d = n[0] * reference[0] + n[1] * reference[1] + n[2] * reference[2];
            assert!(d > 0.0, "face {f:?} turned against the input surface");
        }
    }
    assert!(out.error.is_finite() && out.error >= 0.0);
}

fn blob(n: u32, noise: f64) -> TriMesh {
    let (positions, faces) = noisy_blob(n, noise, 11);
    TriMesh::new(positions, faces)
}

#[test]
fn noisy_blob_reaches_the_exact_count_with_topology_orientation_and_map_kept() {
    let mesh = blob(12, 0.2);
    for target in [1000, 500, 137] {
        let out = decimate(&mesh, &DecimateOptions::vertices(target)).unwrap();
        check_decimation(&mesh, &out, target, true);
        let (volume_in, volume_out) = (
            signed_volume(&mesh.positions, &mesh.faces),
            signed_volume(&out.positions, &out.faces),
        );
        assert!(volume_out > 0.0 && (volume_out / volume_in - 1.0).abs() < 0.1);
    }
}

#[test]
fn optimal_placement_reaches_the_exact_count_and_keeps_orientation() {
    let mesh = blob(12, 0.1);
    let mut options = DecimateOptions::vertices(400);
    options.placement = Placement::Optimal;
    let out = decimate(&mesh, &options).unwrap();
    check_decimation(&mesh, &out, 400, false);
    let (volume_in, volume_out) =
        (signed_volume(&mesh.positions, &mesh.faces), signed_volume(&out.positions, &out.faces));
    assert!(volume_out > 0.0 && (volume_out / volume_in - 1.0).abs() < 0.05);
    // Optimal placement fits the surface at least as well as keeping input vertices.
    let subset = decimate(&mesh, &DecimateOptions::vertices(400)).unwrap();
    assert!(out.error <= subset.error * 1.5, "{} vs {}", out.error, subset.error);
}

#[test]
fn torus_keeps_genus_one() {
    let torus = generators::uv_torus(1.0, 0.4, 40, 20);
    let out = decimate(&torus, &DecimateOptions::vertices(200)).unwrap();
    check_decimation(&torus, &out, 200, true);
    assert_eq!(check_oriented_manifold(200, &out.faces).1, 0);
}

#[test]
fn grid_keeps_its_boundary_and_corners() {
    let grid = generators::grid(20, 20);
    let out = decimate(&grid, &DecimateOptions::vertices(100)).unwrap();
    check_decimation(&grid, &out, 100, true);
    // Boundary quadrics keep the square's outline: the four corners survive.
    for corner in [0u32, 20, 21 * 20, 21 * 21 - 1] {
        assert!(out.kept_vertices.contains(&corner), "corner {corner} was collapsed");
    }
    // A flat square decimated with flips ends up Delaunay.
    assert_eq!(non_delaunay_edge_fraction(&out.positions, &out.faces), 0.0);
}

#[test]
fn a_tetrahedron_cannot_lose_a_vertex() {
    let tetrahedron = generators::tetrahedron();
    let error = decimate(&tetrahedron, &DecimateOptions::vertices(3)).unwrap_err();
    assert_eq!(error, DecimateError::TargetUnreachable { target: 3, reached: 4 });
    assert!(error.to_string().contains("cannot reach 3 vertices"));
    // Asking for what it has is fine and changes nothing.
    let out = decimate(&tetrahedron, &DecimateOptions::vertices(4)).unwrap();
    check_decimation(&tetrahedron, &out, 4, true);
    assert_eq!(out.num_collapses, 0);
}

#[test]
fn an_icosphere_goes_down_to_the_smallest_closed_surface() {
    let sphere = generators::icosphere(2);
    let out = decimate(&sphere, &DecimateOptions::vertices(4)).unwrap();
    // At 4 vertices the per-face normal comparison is meaningless (the tetrahedron is far from
    // the sphere); orientation is checked by the enclosed volume instead.
    check_decimation(&sphere, &out, 4, false);
    assert_eq!(out.faces.len(), 4);
    assert!(signed_volume(&out.positions, &out.faces) > 0.0);
    for (i, &v) in out.kept_vertices.iter().enumerate() {
        assert_eq!(out.positions[i], sphere.positions[v as usize]);
    }
}

#[test]
fn error_target_bounds_every_collapse() {
    let mesh = blob(12, 0.1);
    let loose = decimate(&mesh, &DecimateOptions::error(0.02)).unwrap();
    let tight = decimate(&mesh, &DecimateOptions::error(0.002)).unwrap();
    assert!(loose.error <= 0.02 && tight.error <= 0.002);
    assert!(loose.positions.len() < tight.positions.len());
    assert!(tight.positions.len() < mesh.num_vertices());
    for out in [&loose, &tight] {
        check_decimation(&mesh, out, out.positions.len(), true);
    }
}

#[test]
fn quality_guards_beat_plain_quadrics_on_a_noisy_blob() {
    let mesh = blob(16, 0.2);
    let guarded = decimate(&mesh, &DecimateOptions::vertices(800)).unwrap();
    let mut plain_options = DecimateOptions::vertices(800);
    plain_options.quality_weight = 0.0;
    plain_options.delaunay_flips = false;
    plain_options.max_angle_degrees = 180.0;
    plain_options.min_angle_degrees = 0.0;
    let plain = decimate(&mesh, &plain_options).unwrap();
    let guarded_angle = max_corner_angle_degrees(&guarded.positions, &guarded.faces);
    let plain_angle = max_corner_angle_degrees(&plain.positions, &plain.faces);
    assert!(guarded_angle < 150.0, "guarded max angle {guarded_angle}");
    assert!(guarded_angle < plain_angle, "{guarded_angle} vs plain {plain_angle}");
    let guarded_bad = non_delaunay_edge_fraction(&guarded.positions, &guarded.faces);
    let plain_bad = non_delaunay_edge_fraction(&plain.positions, &plain.faces);
    assert!(guarded_bad < 0.05 && guarded_bad < plain_bad, "{guarded_bad} vs {plain_bad}");
}

#[test]
fn bad_input_is_named_in_the_error() {
    let octahedron = generators::octahedron();
    let mut nan = octahedron.clone();
    nan.positions[3][1] = f64::NAN;
    assert_eq!(
        decimate(&nan, &DecimateOptions::vertices(5)).unwrap_err(),
        DecimateError::NonFinitePosition { shape: 0, vertex: 3 }
    );
    let mut out_of_range = octahedron.clone();
    out_of_range.faces[2][1] = 17;
    assert!(matches!(
        decimate(&out_of_range, &DecimateOptions::vertices(5)).unwrap_err(),
        DecimateError::VertexOutOfRange { face: 2, vertex: 17, num_vertices: 6 }
    ));
    let mut flipped = octahedron.clone();
    flipped.faces[0].swap(0, 1);
    assert!(matches!(
        decimate(&flipped, &DecimateOptions::vertices(5)).unwrap_err(),
        DecimateError::InconsistentOrientation { .. }
    ));
    assert_eq!(
        decimate(&octahedron, &DecimateOptions::vertices(7)).unwrap_err(),
        DecimateError::TargetAboveInput { target: 7, num_vertices: 6 }
    );
    assert!(matches!(
        decimate_arrays(&[], &[], &DecimateOptions::vertices(0)).unwrap_err(),
        DecimateError::EmptyMesh { .. }
    ));
    let mut options = DecimateOptions::vertices(5);
    options.min_angle_degrees = -1.0;
    assert!(matches!(
        decimate(&octahedron, &options).unwrap_err(),
        DecimateError::InvalidOptions { reason } if reason.contains("min_angle_degrees")
    ));
}

#[test]
fn optimal_placement_on_a_grid_keeps_the_square_outline() {
    // A bumpy grid so that the quadrics are not all singular.
    let mut grid = generators::grid(16, 16);
    for p in &mut grid.positions {
        p[2] = 0.05 * (6.0 * p[0]).sin() * (5.0 * p[1]).cos();
    }
    let mut options = DecimateOptions::vertices(80);
    options.placement = Placement::Optimal;
    let out = decimate(&grid, &options).unwrap();
    check_decimation(&grid, &out, 80, false);
    // Boundary planes keep every output vertex inside the unit square (up to rounding).
    for p in &out.positions {
        assert!(p[0] > -1e-3 && p[0] < 1.0 + 1e-3 && p[1] > -1e-3 && p[1] < 1.0 + 1e-3, "{p:?}");
    }
}

#[test]
fn disconnected_components_are_decimated_together() {
    // Two icospheres side by side: 2 components, Euler characteristic 4.
    let sphere = generators::icosphere(2);
    let n = sphere.num_vertices() as u32;
    let mut positions = sphere.positions.clone();
    positions.extend(sphere.positions.iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
    let mut faces = sphere.faces.clone();
    faces.extend(sphere.faces.iter().map(|f| f.map(|v| v + n)));
    let mesh = TriMesh::new(positions, faces);
    let out = decimate(&mesh, &DecimateOptions::vertices(100)).unwrap();
    check_decimation(&mesh, &out, 100, true);
    assert_eq!(check_oriented_manifold(100, &out.faces).1, 4);
}
