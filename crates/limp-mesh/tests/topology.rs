//! Topology and measures checked against their definitions, on generated meshes under random
//! rigid motions, scalings and vertex relabellings.

use limp_mesh::generators::{grid, icosphere, octahedron, tetrahedron, uv_torus};
use limp_mesh::{MeshError, TriMesh};
use proptest::prelude::*;

/// Two meshes side by side as one (the second one's indices shifted).
fn disjoint_union(first: &TriMesh, second: &TriMesh) -> TriMesh {
    let offset = first.num_vertices() as u32;
    let mut positions = first.positions.clone();
    positions.extend(second.positions.iter().map(|p| [p[0] + 10.0, p[1], p[2]]));
    let mut faces = first.faces.clone();
    faces.extend(second.faces.iter().map(|face| face.map(|vertex| vertex + offset)));
    TriMesh::new(positions, faces)
}

/// An open cylinder (an annulus): two boundary loops, genus 0, χ = 0.
fn cylinder(segments: u32) -> TriMesh {
    let mut positions = Vec::new();
    for i in 0..segments {
        let angle = std::f64::consts::TAU * f64::from(i) / f64::from(segments);
        positions.push([angle.cos(), angle.sin(), 0.0]);
        positions.push([angle.cos(), angle.sin(), 1.0]);
    }
    let mut faces = Vec::new();
    for i in 0..segments {
        let [bottom, top] = [2 * i, 2 * i + 1];
        let [next_bottom, next_top] = [2 * ((i + 1) % segments), 2 * ((i + 1) % segments) + 1];
        faces.push([bottom, next_bottom, next_top]);
        faces.push([bottom, next_top, top]);
    }
    TriMesh::new(positions, faces)
}

#[test]
fn edges_follow_the_mesh_calculus_layout() {
    let mesh = icosphere(2);
    let edges = mesh.edges();
    assert_eq!(edges.num_edges(), 3 * mesh.num_faces() / 2, "closed: each edge has two faces");
    assert!(edges.edges.windows(2).all(|pair| pair[0] < pair[1]), "sorted and unique");
    for (face, vertices) in mesh.faces.iter().enumerate() {
        for corner in 0..3 {
            let edge = edges.face_edges[face][corner] as usize;
            let [a, b] = [vertices[(corner + 1) % 3], vertices[(corner + 2) % 3]];
            assert_eq!(edges.edges[edge], [a.min(b), a.max(b)], "edge opposite corner {corner}");
            assert!(edges.edge_faces(edge).contains(&(face as u32)));
        }
    }
    let open = grid(3, 2).edges();
    let boundary = (0..open.num_edges()).filter(|&edge| open.is_boundary(edge)).count();
    assert_eq!(boundary, 2 * (3 + 2));
}

#[test]
fn boundary_loops_run_counter_clockwise_around_the_surface() {
    let mesh = grid(4, 4);
    let loops = mesh.boundary_loops().unwrap();
    assert_eq!(loops.len(), 1);
    // The surface lies to the left of its boundary, so the loop is counter-clockwise seen
    // from +z: its shoelace area is +1, the area of the unit square.
    let boundary = &loops[0];
    let area: f64 = (0..boundary.len())
        .map(|i| {
            let p = mesh.positions[boundary[i] as usize];
            let q = mesh.positions[boundary[(i + 1) % boundary.len()] as usize];
            0.5 * (p[0] * q[1] - q[0] * p[1])
        })
        .sum();
    assert!((area - 1.0).abs() < 1e-12, "shoelace area {area}");
    assert_eq!(boundary[0], 0, "the loop starts at its smallest vertex");

    let tube = cylinder(8);
    let loops = tube.boundary_loops().unwrap();
    assert_eq!(loops.len(), 2);
    assert!(loops.iter().all(|cycle| cycle.len() == 8));
    assert_eq!(tube.euler_characteristic(), 0);
    assert_eq!(tube.genus().unwrap(), 0, "an annulus is a sphere with two holes");
    assert!(icosphere(1).boundary_loops().unwrap().is_empty());
}

#[test]
fn boundary_loops_report_vertices_where_two_loops_touch() {
    // Two triangles sharing only vertex 0: both boundaries pass through it.
    let mesh = TriMesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, -1.0, 0.0]],
        vec![[0, 1, 2], [0, 3, 4]],
    );
    assert!(matches!(mesh.boundary_loops(), Err(MeshError::NonManifoldVertex { vertex: 0, .. })));
}

#[test]
fn components_and_genus_add_over_disjoint_pieces() {
    let torus = uv_torus(1.0, 0.25, 10, 6);
    let both = disjoint_union(&tetrahedron(), &torus);
    let components = both.connected_components();
    assert_eq!(components.count, 2);
    assert!(components.vertex_components[..4].iter().all(|&c| c == 0));
    assert!(components.vertex_components[4..].iter().all(|&c| c == 1));
    assert_eq!(components.face_components[..4], [0; 4]);
    assert_eq!(both.euler_characteristic(), 2, "a sphere (2) and a torus (0)");
    assert_eq!(both.genus().unwrap(), 1);

    let two_tori = disjoint_union(&torus, &torus);
    assert_eq!(two_tori.genus().unwrap(), 2);

    // An unused vertex is a component of its own and adds 1 to χ, but not to the genus.
    let mut with_loose = octahedron();
    with_loose.positions.push([5.0, 5.0, 5.0]);
    assert_eq!(with_loose.connected_components().count, 2);
    assert_eq!(with_loose.euler_characteristic(), 3);
    assert_eq!(with_loose.genus().unwrap(), 0);
}

#[test]
fn genus_needs_a_manifold_orientable_mesh() {
    let mut mesh = octahedron();
    mesh.faces[0].swap(1, 2);
    assert!(matches!(mesh.genus(), Err(MeshError::InconsistentOrientation { .. })));
}

#[test]
fn one_rings_are_ordered_fans() {
    for mesh in [icosphere(1), grid(3, 3), uv_torus(2.0, 1.0, 5, 4)] {
        let rings = mesh.vertex_one_rings().unwrap();
        let neighbors = mesh.vertex_neighbors();
        let loops = mesh.boundary_loops().unwrap();
        let on_boundary = |vertex: u32| loops.iter().any(|cycle| cycle.contains(&vertex));
        for vertex in 0..mesh.num_vertices() {
            let ring = rings.of(vertex);
            let mut sorted = ring.to_vec();
            sorted.sort_unstable();
            assert_eq!(sorted, neighbors.of(vertex), "the one-ring holds every neighbour once");
            let faces = mesh.faces.iter().filter(|face| face.contains(&(vertex as u32))).count();
            let closed = !on_boundary(vertex as u32);
            assert_eq!(ring.len(), if closed { faces } else { faces + 1 });
            // Consecutive neighbours span a face of the mesh, in its orientation.
            let pairs = if closed { ring.len() } else { ring.len() - 1 };
            for i in 0..pairs {
                let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
                let v = vertex as u32;
                let found = mesh
                    .faces
                    .iter()
                    .any(|&face| face == [v, a, b] || face == [a, b, v] || face == [b, v, a]);
                assert!(found, "vertex {vertex}: ({a}, {b}) is not a face around it");
            }
        }
    }
}

#[test]
fn one_rings_report_non_manifold_vertices() {
    // Two cones meeting at their tip, vertex 0.
    let mut positions = vec![[0.0; 3]];
    let mut faces = Vec::new();
    for (cone, height) in [(0u32, 1.0), (1, -1.0)] {
        let first = positions.len() as u32;
        for i in 0..4 {
            let angle = std::f64::consts::FRAC_PI_2 * f64::from(i);
            positions.push([angle.cos(), angle.sin(), height]);
        }
        for i in 0..4 {
            let (a, b) = (first + i, first + (i + 1) % 4);
            faces.push(if cone == 0 { [0, a, b] } else { [0, b, a] });
        }
    }
    let mesh = TriMesh::new(positions, faces);
    assert!(matches!(mesh.vertex_one_rings(), Err(MeshError::NonManifoldVertex { vertex: 0, .. })));
    assert!(matches!(mesh.validate(), Err(MeshError::NonManifoldVertex { vertex: 0, fans: 2 })));
}

#[test]
fn measures_match_their_definitions() {
    let square = grid(1, 1);
    let bounds = square.bounding_box().unwrap();
    assert_eq!((bounds.min, bounds.max), ([0.0; 3], [1.0, 1.0, 0.0]));
    assert_eq!(bounds.center(), [0.5, 0.5, 0.0]);
    // Four unit sides and one diagonal.
    let expected = (4.0 + 2.0_f64.sqrt()) / 5.0;
    assert!((square.mean_edge_length().unwrap() - expected).abs() < 1e-15);
    assert!((tetrahedron().mean_edge_length().unwrap() - 8.0_f64.sqrt()).abs() < 1e-15);
    // Icosphere vertices come in antipodal pairs, so the estimate finds the diameter 2.
    assert!((icosphere(2).diameter_estimate().unwrap() - 2.0).abs() < 1e-15);
    assert_eq!(TriMesh::default().bounding_box(), None);
    assert_eq!(TriMesh::default().mean_edge_length(), None);
    assert_eq!(TriMesh::default().diameter_estimate(), None);
}

/// A rotation from three angles (Z-Y-X), a scale and a translation.
fn transform(angles: [f64; 3], scale: f64, shift: [f64; 3], point: [f64; 3]) -> [f64; 3] {
    let (sa, ca) = angles[0].sin_cos();
    let (sb, cb) = angles[1].sin_cos();
    let (sc, cc) = angles[2].sin_cos();
    let [x, y, z] = point;
    let (x, y) = (ca * x - sa * y, sa * x + ca * y);
    let (x, z) = (cb * x + sb * z, -sb * x + cb * z);
    let (y, z) = (cc * y - sc * z, sc * y + cc * z);
    [scale * x + shift[0], scale * y + shift[1], scale * z + shift[2]]
}

fn generated_mesh() -> impl Strategy<Value = (TriMesh, i64, usize, usize)> {
    // (mesh, χ, genus, boundary loops)
    prop_oneof![
        (0u32..3).prop_map(|level| (icosphere(level), 2, 0, 0)),
        (3u32..8, 3u32..6).prop_map(|(m, n)| (uv_torus(3.0, 1.0, m, n), 0, 1, 0)),
        (1u32..6, 1u32..6).prop_map(|(c, r)| (grid(c, r), 1, 0, 1)),
        (3u32..9).prop_map(|segments| (cylinder(segments), 0, 0, 2)),
        Just((octahedron(), 2, 0, 0)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn topology_is_invariant_under_motion_scaling_and_relabelling(
        (mesh, chi, genus, boundaries) in generated_mesh(),
        angles in [-3.2..3.2f64, -3.2..3.2f64, -3.2..3.2f64],
        scale in 0.01..100.0f64,
        shift in [-50.0..50.0f64, -50.0..50.0f64, -50.0..50.0f64],
        seed in any::<u64>(),
    ) {
        // A random relabelling of the vertices (a permutation from the seed).
        let count = mesh.num_vertices();
        let mut order: Vec<u32> = (0..count as u32).collect();
        let mut state = seed | 1;
        for i in (1..count).rev() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            order.swap(i, (state % (i as u64 + 1)) as usize);
        }
        let mut positions = vec![[0.0; 3]; count];
        for (old, &new) in order.iter().enumerate() {
            positions[new as usize] = transform(angles, scale, shift, mesh.positions[old]);
        }
        let faces = mesh.faces.iter().map(|face| face.map(|vertex| order[vertex as usize])).collect();
        let moved = TriMesh::new(positions, faces);

        prop_assert!(moved.validate().is_ok());
        prop_assert_eq!(moved.euler_characteristic(), chi);
        prop_assert_eq!(moved.genus().unwrap(), genus);
        prop_assert_eq!(moved.boundary_loops().unwrap().len(), boundaries);
        prop_assert_eq!(moved.connected_components().count, 1);
        let h = mesh.mean_edge_length().unwrap();
        let moved_h = moved.mean_edge_length().unwrap();
        // Rounding of the shifted coordinates limits the agreement to about 1e-12 relative.
        prop_assert!((moved_h - scale * h).abs() <= 1e-9 * scale * h);
        let neighbors = moved.vertex_neighbors();
        let degrees: usize = neighbors.iter().map(<[u32]>::len).sum();
        prop_assert_eq!(degrees, 2 * moved.edges().num_edges(), "handshake lemma");
    }

    #[test]
    fn diameter_estimate_is_between_half_the_diameter_and_the_diameter(
        points in proptest::collection::vec([-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64], 2..60),
    ) {
        let mesh = TriMesh::new(points.clone(), vec![]);
        let mut diameter: f64 = 0.0;
        for p in &points {
            for q in &points {
                let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
                diameter = diameter.max(d);
            }
        }
        let estimate = mesh.diameter_estimate().unwrap();
        prop_assert!(estimate <= diameter * (1.0 + 1e-15));
        prop_assert!(estimate >= 0.5 * diameter);
        prop_assert!(mesh.bounding_box().unwrap().diagonal_length() >= diameter * (1.0 - 1e-15));
    }
}

/// Any faces over a few vertices, indices in range: the shape of data a user may hand us.
fn any_small_mesh() -> impl Strategy<Value = TriMesh> {
    (1usize..8).prop_flat_map(|vertices| {
        let positions =
            proptest::collection::vec([-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64], vertices);
        let index = 0..vertices as u32;
        let faces = proptest::collection::vec([index.clone(), index.clone(), index], 0..10);
        (positions, faces).prop_map(|(positions, faces)| TriMesh::new(positions, faces))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn queries_never_panic_on_arbitrary_meshes(mesh in any_small_mesh()) {
        let edges = mesh.edges();
        let _ = mesh.boundary_loops();
        let components = mesh.connected_components();
        prop_assert_eq!(components.vertex_components.len(), mesh.num_vertices());
        let _ = mesh.euler_characteristic();
        let _ = mesh.genus();
        let _ = mesh.vertex_neighbors();
        let _ = mesh.vertex_one_rings();
        let _ = mesh.validate();
        // What repair fixes stays fixed: a successful repair yields a mesh that validates,
        // and repairing it again changes nothing.
        if let Ok(repaired) = mesh.repair(&limp_mesh::ValidationOptions::repair_all()) {
            prop_assert!(repaired.mesh.validate().is_ok(), "{:?}", repaired.mesh.validate());
            let again = repaired.mesh.repair(&limp_mesh::ValidationOptions::repair_all()).unwrap();
            prop_assert_eq!(&again.mesh, &repaired.mesh);
        }
        prop_assert_eq!(edges.face_edges.len(), mesh.num_faces());
        let _ = (mesh.bounding_box(), mesh.diameter_estimate(), mesh.mean_edge_length());
    }
}
