//! Sources at points inside faces: a point at a vertex is that vertex's source bit for bit,
//! points on the sphere are as accurate as vertex sources, bad points are refused with errors
//! that name the face and the weights, and the VJP (through the heat source and the in-face
//! distances of the shift) matches central finite differences.

mod common;

use common::{
    Mesh, Random, finite_difference_error, great_circle, hemisphere, icosphere, jitter, merged,
    normalize, translated,
};
use heat_geodesics::{
    Boundary, HeatError, HeatGeodesicSolver, HeatOptions, Sources, SurfacePoint, distance_from,
    distance_from_points,
};

/// A point of `face` with seeded random barycentric coordinates, well inside the face.
fn random_point(face: u32, random: &mut Random) -> SurfacePoint {
    let raw = [0.1 + random.unit(), 0.1 + random.unit(), 0.1 + random.unit()];
    let sum: f64 = raw.iter().sum();
    SurfacePoint::Face { face, barycentric: raw.map(|b| b / sum) }
}

/// The position of a face point.
fn position(mesh: &Mesh, face: u32, barycentric: [f64; 3]) -> [f64; 3] {
    let corners = mesh.faces[face as usize].map(|v| mesh.positions[v as usize]);
    [0, 1, 2].map(|k| (0..3).map(|i| barycentric[i] * corners[i][k]).sum())
}

fn distance(p: [f64; 3], q: [f64; 3]) -> f64 {
    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
}

#[test]
fn a_point_at_a_vertex_gives_exactly_that_vertex_distances_and_gradient() {
    let mesh = jitter(&icosphere(2), 0.05, &mut Random(3));
    let n = mesh.positions.len();
    for robust in [false, true] {
        let options = HeatOptions { robust, ..Default::default() };
        for face in [0u32, 17, 101] {
            for corner in 0..3 {
                let mut barycentric = [0.0; 3];
                barycentric[corner] = 1.0;
                let vertex = mesh.faces[face as usize][corner];
                let point = SurfacePoint::Face { face, barycentric };
                let from_point =
                    distance_from_points(&mesh.positions, &mesh.faces, &[point], &options).unwrap();
                let from_vertex =
                    distance_from(&mesh.positions, &mesh.faces, vertex, &options).unwrap();
                assert_eq!(from_point, from_vertex, "robust {robust}, face {face}, {corner}");
                assert_eq!(from_point[vertex as usize], 0.0);

                let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options.clone()).unwrap();
                let (d_point, state_point) =
                    solver.forward_points(&mesh.positions, &[[point]]).unwrap();
                let sources = Sources::Vertices(vec![vertex]);
                let (d_vertex, state_vertex) = solver.forward(&mesh.positions, &sources).unwrap();
                assert_eq!(d_point, d_vertex.values);
                let bar: Vec<f64> = (0..n).map(|v| 1.0 + (v % 7) as f64).collect();
                assert_eq!(
                    state_point.vjp(&bar).unwrap().positions,
                    state_vertex.vjp(&bar).unwrap().positions
                );
            }
        }
    }
}

#[test]
fn points_inside_faces_are_as_accurate_as_vertices_on_the_sphere() {
    // Unit icosphere, n = 2 562: the exact distance from a point of a face (just inside the
    // sphere) to a vertex is, up to O(h²), the great-circle distance from its projection.
    // The shift of geometry-central (the mean of Φ_i − d_i over the point's corners) is
    // compared with the plain barycentric interpolation of Φ at the point (Φ − Σ b_i Φ_i),
    // which lands every corner of the source face near zero.
    let mesh = icosphere(4);
    let n = mesh.positions.len();
    let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, HeatOptions::default()).unwrap();
    solver.prefactor(&mesh.positions).unwrap();
    let mut random = Random(11);
    let (mut shifted, mut interpolated, mut count) = (0.0, 0.0, 0);
    for _ in 0..8 {
        let face = (random.unit() * mesh.faces.len() as f64) as u32;
        let point = random_point(face, &mut random);
        let SurfacePoint::Face { barycentric, .. } = point else { unreachable!() };
        let d = solver.distance_from_points(&[point]).unwrap();
        let x = position(&mesh, face, barycentric);
        let corners = mesh.faces[face as usize];
        // Σ b_i d_i: what the interpolated shift subtracts on top of ours.
        let extra: f64 =
            (0..3).map(|i| barycentric[i] * distance(x, mesh.positions[corners[i] as usize])).sum();
        for (v, &dv) in d.iter().enumerate() {
            let exact = great_circle(normalize(x), mesh.positions[v]);
            if exact > 1e-3 {
                shifted += (dv - exact).abs() / exact;
                interpolated += ((dv - extra).max(0.0) - exact).abs() / exact;
                count += 1;
            }
        }
    }
    let (shifted, interpolated) = (shifted / count as f64, interpolated / count as f64);
    println!("mean relative error: {shifted:.5} (ours), {interpolated:.5} (interpolated shift)");
    // Measured: 0.0051 (ours), 0.0337 (interpolated); all pairs of vertices: 0.0103.
    assert!(shifted < 0.007, "{shifted}");
    assert!(shifted < 0.3 * interpolated, "{shifted} vs {interpolated}");
}

#[test]
fn bad_points_are_refused_with_errors_naming_the_face_and_the_weights() {
    let mesh = icosphere(1);
    let (positions, faces) = (&mesh.positions, &mesh.faces);
    let num_faces = faces.len();
    let options = HeatOptions::default();
    let refuse = |points: &[SurfacePoint]| {
        distance_from_points(positions, faces, points, &options).unwrap_err()
    };
    let face = |face, barycentric| SurfacePoint::Face { face, barycentric };
    assert_eq!(
        refuse(&[face(num_faces as u32, [1.0, 0.0, 0.0])]),
        HeatError::SourceFaceOutOfRange { face: num_faces as u32, num_faces }
    );
    let infinite = [0.5, f64::INFINITY, 0.0];
    assert_eq!(
        refuse(&[face(3, infinite)]),
        HeatError::NonFiniteBarycentric { face: 3, barycentric: infinite }
    );
    assert_eq!(
        refuse(&[SurfacePoint::Vertex(0), face(4, [1.2, -0.2, 0.0])]),
        HeatError::NegativeBarycentric { face: 4, barycentric: [1.2, -0.2, 0.0] }
    );
    assert_eq!(
        refuse(&[face(5, [0.5, 0.25, 0.2])]),
        HeatError::BarycentricSum { face: 5, barycentric: [0.5, 0.25, 0.2], sum: 0.95 }
    );
    let message = refuse(&[face(5, [0.5, 0.25, 0.2])]).to_string();
    assert!(message.contains("face 5") && message.contains("0.95"), "{message}");
    assert_eq!(
        refuse(&[SurfacePoint::Vertex(positions.len() as u32)]),
        HeatError::SourceOutOfRange {
            source_vertex: positions.len() as u32,
            num_vertices: positions.len()
        }
    );
    assert_eq!(refuse(&[]), HeatError::EmptySourceSet { set: 0 });
    // Rounding within the tolerance passes (coordinates computed in f32, say).
    let nearly = face(6, [0.3, 0.7 + 3e-7, -1e-7]);
    assert!(distance_from_points(positions, faces, &[nearly], &options).is_ok());

    let mut solver = HeatGeodesicSolver::new(positions.len(), faces, options).unwrap();
    assert_eq!(solver.distance_from_points(&[nearly]), Err(HeatError::NotPrefactored));
    let sets: [&[SurfacePoint]; 2] = [&[nearly], &[]];
    assert_eq!(
        solver.forward_points(positions, &sets).unwrap_err(),
        HeatError::EmptySourceSet { set: 1 }
    );
    let symmetric = HeatOptions { symmetrize: true, ..Default::default() };
    let mut solver = HeatGeodesicSolver::new(positions.len(), faces, symmetric).unwrap();
    assert_eq!(
        solver.forward_points(positions, &[[nearly]]).unwrap_err(),
        HeatError::SymmetrizeNeedsAllSources
    );
}

/// Relative error ‖g − g_fd‖ / ‖g‖ of the VJP of `L = ⟨D̄, D(x)⟩` for point-set rows.
fn point_vjp_error(mesh: &Mesh, options: HeatOptions, sets: &[Vec<SurfacePoint>]) -> (f64, usize) {
    let n = mesh.positions.len();
    let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options).unwrap();
    let (distances, state) = solver.forward_points(&mesh.positions, sets).unwrap();
    assert_eq!(state.num_rows(), sets.len());
    let mut random = Random(5);
    // Zero on infinite distances (other components): a loss must leave them out.
    let bar: Vec<f64> =
        distances.iter().map(|d| if d.is_finite() { random.symmetric() } else { 0.0 }).collect();
    let gradient = state.vjp(&bar).unwrap();
    let step = 1e-5;
    let error = finite_difference_error(&mesh.positions, &gradient.positions, step, |p| {
        solver.prefactor(p).unwrap();
        let d = solver.solve_points(sets).unwrap();
        d.iter().zip(&bar).filter(|(_, b)| **b != 0.0).map(|(a, b)| a * b).sum()
    });
    let flips = solver.num_flips();
    println!("relative error {error:e}, {flips} flips");
    (error, flips)
}

#[test]
fn surface_point_vjp_matches_finite_differences() {
    // Strong jitter makes obtuse triangles, so that robust mode flips edges.
    let mesh = jitter(&icosphere(1), 0.15, &mut Random(3));
    let mut random = Random(22);
    let sets = vec![
        vec![random_point(7, &mut random)],
        vec![random_point(30, &mut random), SurfacePoint::Vertex(2)],
        vec![SurfacePoint::Face { face: 12, barycentric: [0.5, 0.5, 0.0] }],
        vec![SurfacePoint::Vertex(9)],
    ];
    for robust in [false, true] {
        let options = HeatOptions { robust, ..Default::default() };
        let (error, flips) = point_vjp_error(&mesh, options, &sets);
        assert!(!robust || flips > 0, "the test mesh must need flips");
        assert!(error <= 1e-5, "robust {robust}: relative error {error:e}");
    }
}

#[test]
fn surface_point_vjp_matches_on_open_meshes_and_across_components() {
    // A hemisphere with the averaged boundary condition (a point on a rim face has heat on
    // boundary corners, which the Dirichlet heat drops), and two spheres as one mesh with a
    // set that has a point on each: each component gets its own shift.
    let flat = hemisphere(1);
    let on_rim = |v: u32| flat.positions[v as usize][2].abs() < 1e-9;
    let rim_face =
        (0..flat.faces.len() as u32).find(|&f| flat.faces[f as usize].iter().any(|&v| on_rim(v)));
    let rim_face = rim_face.expect("the hemisphere has a rim");
    let cap = jitter(&flat, 0.03, &mut Random(31));
    let mut random = Random(32);
    let cap_sets =
        vec![vec![random_point(rim_face, &mut random)], vec![random_point(3, &mut random)]];
    for boundary in [Boundary::Neumann, Boundary::Averaged] {
        let options = HeatOptions { boundary, ..Default::default() };
        let (error, _) = point_vjp_error(&cap, options, &cap_sets);
        assert!(error <= 1e-5, "{boundary:?}: relative error {error:e}");
    }

    let sphere = jitter(&icosphere(1), 0.05, &mut Random(33));
    let both = merged(&sphere, &translated(&sphere, [3.0, 0.0, 0.0]));
    let offset = sphere.faces.len() as u32;
    let sets = vec![
        vec![random_point(4, &mut random), random_point(offset + 9, &mut random)],
        vec![random_point(offset + 20, &mut random)],
    ];
    let (error, _) = point_vjp_error(&both, HeatOptions::default(), &sets);
    assert!(error <= 1e-5, "two components: relative error {error:e}");
}
