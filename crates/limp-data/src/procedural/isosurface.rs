//! The zero level set of a signed distance field as a closed triangle mesh: surface nets on a
//! regular grid, a check that the result is a closed, oriented, connected 2-manifold of genus 0,
//! then tangential relaxation with re-projection onto the level set for well-shaped triangles.
//!
//! This is based on: S. F. Gibson, "Constrained elastic surface nets" (1998), in the
//! "naive surface nets" form: one vertex per grid cell crossed by the surface (the mean of the
//! cell's edge crossings), one quad per grid edge crossed by the surface.

use super::linear::{Vector, add, cross, dot, norm, scale, sub};
use std::collections::HashMap;

/// A closed triangle mesh extracted from a field, before any quality check.
pub(crate) struct Extracted {
    pub(crate) positions: Vec<Vector>,
    pub(crate) faces: Vec<[u32; 3]>,
}

/// Surface nets of `field` over the box `[lower, upper]` with grid spacing `spacing`.
/// The box must contain the surface with at least one spacing of margin, so that every crossed
/// grid edge has its four cells inside the grid.
pub(crate) fn surface_nets(
    field: &(dyn Fn(Vector) -> f64 + Sync),
    lower: Vector,
    upper: Vector,
    spacing: f64,
) -> Extracted {
    use rayon::prelude::*;
    // === Sample the field on the grid points
    let dims: [usize; 3] =
        std::array::from_fn(|a| ((upper[a] - lower[a]) / spacing).ceil() as usize + 1);
    let point = |i: usize, j: usize, k: usize| {
        [
            lower[0] + i as f64 * spacing,
            lower[1] + j as f64 * spacing,
            lower[2] + k as f64 * spacing,
        ]
    };
    let index = |i: usize, j: usize, k: usize| (k * dims[1] + j) * dims[0] + i;
    let values: Vec<f64> = (0..dims[0] * dims[1] * dims[2])
        .into_par_iter()
        .map(|flat| {
            let i = flat % dims[0];
            let j = (flat / dims[0]) % dims[1];
            let k = flat / (dims[0] * dims[1]);
            field(point(i, j, k))
        })
        .collect();
    // A grid point is inside when its value is negative; zero counts as outside, so every
    // crossing has one strictly negative end.
    let inside = |i: usize, j: usize, k: usize| values[index(i, j, k)] < 0.0;
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let boundary = i == 0
                    || j == 0
                    || k == 0
                    || i + 1 == dims[0]
                    || j + 1 == dims[1]
                    || k + 1 == dims[2];
                assert!(
                    !(boundary && inside(i, j, k)),
                    "the grid box must contain the surface with a margin"
                );
            }
        }
    }

    // === One vertex per crossed cell: the mean of its edge crossings
    let cell_index = |i: usize, j: usize, k: usize| (k * (dims[1] - 1) + j) * (dims[0] - 1) + i;
    let mut cell_vertex: HashMap<usize, u32> = HashMap::new();
    let mut positions = Vec::new();
    const CELL_EDGES: [([usize; 3], [usize; 3]); 12] = [
        ([0, 0, 0], [1, 0, 0]),
        ([0, 1, 0], [1, 1, 0]),
        ([0, 0, 1], [1, 0, 1]),
        ([0, 1, 1], [1, 1, 1]),
        ([0, 0, 0], [0, 1, 0]),
        ([1, 0, 0], [1, 1, 0]),
        ([0, 0, 1], [0, 1, 1]),
        ([1, 0, 1], [1, 1, 1]),
        ([0, 0, 0], [0, 0, 1]),
        ([1, 0, 0], [1, 0, 1]),
        ([0, 1, 0], [0, 1, 1]),
        ([1, 1, 0], [1, 1, 1]),
    ];
    for k in 0..dims[2] - 1 {
        for j in 0..dims[1] - 1 {
            for i in 0..dims[0] - 1 {
                let mut sum = [0.0; 3];
                let mut count = 0.0;
                for (from, to) in CELL_EDGES {
                    let (a, b) = (
                        (i + from[0], j + from[1], k + from[2]),
                        (i + to[0], j + to[1], k + to[2]),
                    );
                    if inside(a.0, a.1, a.2) == inside(b.0, b.1, b.2) {
                        continue;
                    }
                    let value_a = values[index(a.0, a.1, a.2)];
                    let value_b = values[index(b.0, b.1, b.2)];
                    let t = (value_a / (value_a - value_b)).clamp(0.0, 1.0);
                    let pa = point(a.0, a.1, a.2);
                    sum = add(sum, add(pa, scale(sub(point(b.0, b.1, b.2), pa), t)));
                    count += 1.0;
                }
                if count > 0.0 {
                    cell_vertex.insert(cell_index(i, j, k), positions.len() as u32);
                    positions.push(scale(sum, 1.0 / count));
                }
            }
        }
    }

    // === One quad per crossed grid edge, from the four cells around it
    // Crossed edges never lie on the grid's boundary (its points are all outside), so the four
    // cells around a crossed edge exist: the subtractions below cannot underflow.
    let mut faces = Vec::new();
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let start_inside = inside(i, j, k);
                for axis in 0..3 {
                    let mut end = [i, j, k];
                    end[axis] += 1;
                    if end[axis] >= dims[axis] || start_inside == inside(end[0], end[1], end[2]) {
                        continue;
                    }
                    // The cells around the edge along `axis`, counter-clockwise seen from +axis
                    // (the two other axes taken in cyclic order).
                    let around = match axis {
                        0 => [(i, j - 1, k - 1), (i, j, k - 1), (i, j, k), (i, j - 1, k)],
                        1 => [(i - 1, j, k - 1), (i - 1, j, k), (i, j, k), (i, j, k - 1)],
                        _ => [(i - 1, j - 1, k), (i, j - 1, k), (i, j, k), (i - 1, j, k)],
                    };
                    let mut quad = around.map(|(ci, cj, ck)| cell_vertex[&cell_index(ci, cj, ck)]);
                    // Outward normal along +axis when the start is inside; otherwise reverse.
                    if !start_inside {
                        quad.reverse();
                    }
                    faces.extend(split_quad(&positions, quad));
                }
            }
        }
    }
    Extracted { positions, faces }
}

/// Splits a quad along the diagonal whose two triangles have the larger minimum angle.
fn split_quad(positions: &[Vector], quad: [u32; 4]) -> [[u32; 3]; 2] {
    let [a, b, c, d] = quad;
    let first = [[a, b, c], [a, c, d]];
    let second = [[a, b, d], [b, c, d]];
    let quality = |pair: &[[u32; 3]; 2]| {
        pair.iter().map(|f| min_angle(positions, *f)).fold(f64::INFINITY, f64::min)
    };
    if quality(&first) >= quality(&second) { first } else { second }
}

pub(crate) use limp_mesh::vector::corner_angles;

fn min_angle(positions: &[Vector], face: [u32; 3]) -> f64 {
    corner_angles(positions, face).into_iter().fold(f64::INFINITY, f64::min)
}

/// Checks that the mesh is a closed, consistently oriented, connected 2-manifold of genus 0
/// (Euler characteristic 2), with no unreferenced vertex. The message names what failed.
pub(crate) fn check_closed_genus_zero(
    num_vertices: usize,
    faces: &[[u32; 3]],
) -> Result<(), String> {
    // === Every directed edge once, and its twin once: closed and consistently oriented
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for (face_index, face) in faces.iter().enumerate() {
        for corner in 0..3 {
            let edge = (face[corner], face[(corner + 1) % 3]);
            if edge.0 == edge.1 {
                return Err(format!("face {face_index} repeats vertex {}", edge.0));
            }
            if directed.insert(edge, face_index).is_some() {
                return Err(format!(
                    "directed edge {edge:?} is used twice (non-manifold or flipped)"
                ));
            }
        }
    }
    for &(a, b) in directed.keys() {
        if !directed.contains_key(&(b, a)) {
            return Err(format!("edge ({a}, {b}) has one face only (the surface is not closed)"));
        }
    }
    // === One fan of faces around every vertex
    let mut outgoing: Vec<Vec<(u32, u32)>> = vec![Vec::new(); num_vertices];
    for face in faces {
        for corner in 0..3 {
            // Around vertex v, face (v, a, b) leads from a to b.
            outgoing[face[corner] as usize].push((face[(corner + 1) % 3], face[(corner + 2) % 3]));
        }
    }
    for (vertex, fan) in outgoing.iter().enumerate() {
        if fan.is_empty() {
            return Err(format!("vertex {vertex} belongs to no face"));
        }
        let next: HashMap<u32, u32> = fan.iter().copied().collect();
        let mut current = fan[0].0;
        let mut steps = 0;
        loop {
            current = next[&current];
            steps += 1;
            if current == fan[0].0 {
                break;
            }
        }
        if steps != fan.len() {
            return Err(format!(
                "vertex {vertex} has {} faces in more than one fan (non-manifold)",
                fan.len()
            ));
        }
    }
    // === Connected, and Euler characteristic V − E + F = 2
    let mut component = vec![u32::MAX; num_vertices];
    let mut stack = vec![0u32];
    component[0] = 0;
    while let Some(vertex) = stack.pop() {
        for &(a, _) in &outgoing[vertex as usize] {
            if component[a as usize] == u32::MAX {
                component[a as usize] = 0;
                stack.push(a);
            }
        }
    }
    if let Some(vertex) = component.iter().position(|&c| c == u32::MAX) {
        return Err(format!("vertex {vertex} is not connected to vertex 0"));
    }
    let euler = num_vertices as i64 - (directed.len() / 2) as i64 + faces.len() as i64;
    if euler != 2 {
        return Err(format!("Euler characteristic {euler} (genus 0 needs 2)"));
    }
    Ok(())
}

/// Moves each vertex toward the mean of its neighbours within the tangent plane, then back
/// onto the level set with Newton steps; repeated `iterations` times.
pub(crate) fn relax(
    positions: &mut [Vector],
    faces: &[[u32; 3]],
    field: &(dyn Fn(Vector) -> f64 + Sync),
    gradient: &(dyn Fn(Vector) -> Vector + Sync),
    iterations: usize,
) {
    use rayon::prelude::*;
    let mut neighbours = vec![Vec::new(); positions.len()];
    for face in faces {
        for corner in 0..3 {
            neighbours[face[corner] as usize].push(face[(corner + 1) % 3]);
        }
    }
    for _ in 0..iterations {
        let current = positions.to_vec();
        positions.par_iter_mut().enumerate().for_each(|(vertex, position)| {
            let ring = &neighbours[vertex];
            let mean = scale(
                ring.iter().fold([0.0; 3], |sum, &n| add(sum, current[n as usize])),
                1.0 / ring.len() as f64,
            );
            let normal = gradient(*position);
            let normal = scale(normal, 1.0 / norm(normal));
            let step = sub(mean, *position);
            let tangential = sub(step, scale(normal, dot(step, normal)));
            let mut moved = add(*position, scale(tangential, 0.5));
            // Newton steps onto f = 0 along the gradient; three reach f64 accuracy on a
            // distance-like field from the small offsets relaxation makes.
            for _ in 0..3 {
                let g = gradient(moved);
                moved = sub(moved, scale(g, field(moved) / dot(g, g)));
            }
            *position = moved;
        });
    }
}

/// Flips edges whose two opposite angles sum to more than π (plus a small tolerance), the
/// intrinsic Delaunay criterion applied to the embedded mesh, while the flip keeps the mesh a
/// manifold (the new edge does not exist yet, no vertex drops below valence 3) and does not fold
/// it (each new triangle's normal agrees with the old pair's). Returns the number of flips.
pub(crate) fn flip_to_delaunay(positions: &[Vector], faces: &mut [[u32; 3]]) -> usize {
    // Flips that gain less than this angle are skipped, so that near-cocircular quads do not
    // flip back and forth between passes.
    const TOLERANCE: f64 = 1e-6;
    let mut directed: HashMap<(u32, u32), (usize, usize)> = HashMap::new();
    let mut valence: HashMap<u32, usize> = HashMap::new();
    for (face_index, face) in faces.iter().enumerate() {
        for corner in 0..3 {
            directed.insert((face[corner], face[(corner + 1) % 3]), (face_index, corner));
            *valence.entry(face[corner]).or_insert(0) += 1;
        }
    }
    let normal = |face: [u32; 3]| {
        let [a, b, c] = face.map(|v| positions[v as usize]);
        cross(sub(b, a), sub(c, a))
    };
    let mut flips = 0;
    // Each pass visits every edge once; the pass count bounds the work on adversarial input,
    // and Delaunay flipping of a surface from relaxation settles in a few passes.
    for _ in 0..10 {
        let mut flipped_this_pass = 0;
        for face_index in 0..faces.len() {
            for corner in 0..3 {
                let face = faces[face_index];
                let (a, b, c) = (face[corner], face[(corner + 1) % 3], face[(corner + 2) % 3]);
                let Some(&(other_index, other_corner)) = directed.get(&(b, a)) else { continue };
                let other = faces[other_index];
                let d = other[(other_corner + 2) % 3];
                if a > b
                    || c == d
                    || directed.contains_key(&(c, d))
                    || valence[&a] <= 3
                    || valence[&b] <= 3
                {
                    continue;
                }
                let angle_c = corner_angles(positions, face)[(corner + 2) % 3];
                let angle_d = corner_angles(positions, other)[(other_corner + 2) % 3];
                if angle_c + angle_d <= std::f64::consts::PI + TOLERANCE {
                    continue;
                }
                let (first, second) = ([a, d, c], [d, b, c]);
                let old = add(normal(face), normal(other));
                if dot(normal(first), old) <= 0.0 || dot(normal(second), old) <= 0.0 {
                    continue;
                }
                for (x, y) in [(a, b), (b, c), (c, a), (b, a), (a, d), (d, b)] {
                    directed.remove(&(x, y));
                }
                faces[face_index] = first;
                faces[other_index] = second;
                for (index, new_face) in [(face_index, first), (other_index, second)] {
                    for k in 0..3 {
                        directed.insert((new_face[k], new_face[(k + 1) % 3]), (index, k));
                    }
                }
                *valence.get_mut(&a).unwrap() -= 1;
                *valence.get_mut(&b).unwrap() -= 1;
                *valence.get_mut(&c).unwrap() += 1;
                *valence.get_mut(&d).unwrap() += 1;
                flipped_this_pass += 1;
            }
        }
        flips += flipped_this_pass;
        // Loop exit: a pass without flips means every edge is locally Delaunay (or blocked).
        if flipped_this_pass == 0 {
            break;
        }
    }
    flips
}

/// Removes every vertex of valence 3 (its three faces become one), which no flip can improve
/// and whose triangles are needle-shaped after relaxation; V − E + F is unchanged (−1, −3, −2).
/// Vertices are renumbered compactly in their old order. Returns the number removed.
pub(crate) fn remove_valence_three(
    positions: &mut Vec<Vector>,
    faces: &mut Vec<[u32; 3]>,
) -> usize {
    let mut fans: Vec<Vec<usize>> = vec![Vec::new(); positions.len()];
    for (face_index, face) in faces.iter().enumerate() {
        for &vertex in face {
            fans[vertex as usize].push(face_index);
        }
    }
    let mut removed_vertex = vec![false; positions.len()];
    let mut removed_face = vec![false; faces.len()];
    let mut added = Vec::new();
    for vertex in 0..positions.len() {
        let fan = &fans[vertex];
        // A neighbour that was just removed, or a face already merged, leaves this one for
        // the next call; a tetrahedron (4 vertices) cannot lose a vertex and stay closed.
        if fan.len() != 3 || fan.iter().any(|&f| removed_face[f]) || positions.len() <= 4 {
            continue;
        }
        // Around the vertex, face (v, a, b) leads from a to b: chain the three into a ring.
        let links: Vec<(u32, u32)> = fan
            .iter()
            .map(|&f| {
                let face = faces[f];
                let corner = face
                    .iter()
                    .position(|&v| v as usize == vertex)
                    .expect("fan face holds its vertex");
                (face[(corner + 1) % 3], face[(corner + 2) % 3])
            })
            .collect();
        let next: HashMap<u32, u32> = links.iter().copied().collect();
        // Start the ring at the first fan face, so that the merged face is deterministic.
        let a = links[0].0;
        let (Some(&b), true) = (next.get(&a), next.len() == 3) else { continue };
        let Some(&c) = next.get(&b) else { continue };
        if next.get(&c) != Some(&a) {
            continue;
        }
        removed_vertex[vertex] = true;
        for &f in fan {
            removed_face[f] = true;
        }
        added.push([a, b, c]);
    }
    let count = removed_vertex.iter().filter(|&&r| r).count();
    if count == 0 {
        return 0;
    }
    let mut new_index = vec![u32::MAX; positions.len()];
    let mut kept = Vec::with_capacity(positions.len() - count);
    for (vertex, &position) in positions.iter().enumerate() {
        if !removed_vertex[vertex] {
            new_index[vertex] = kept.len() as u32;
            kept.push(position);
        }
    }
    let remaining =
        faces.iter().enumerate().filter(|&(f, _)| !removed_face[f]).map(|(_, face)| *face);
    *faces = remaining.chain(added).map(|face| face.map(|v| new_index[v as usize])).collect();
    *positions = kept;
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(p: Vector) -> f64 {
        norm(p) - 1.0
    }

    fn sphere_gradient(p: Vector) -> Vector {
        scale(p, 1.0 / norm(p))
    }

    #[test]
    fn sphere_is_closed_genus_zero_outward_and_on_the_surface_after_relaxing() {
        let mut mesh = surface_nets(&sphere, [-1.3; 3], [1.3; 3], 0.11);
        check_closed_genus_zero(mesh.positions.len(), &mesh.faces).unwrap();
        relax(&mut mesh.positions, &mesh.faces, &sphere, &sphere_gradient, 5);
        check_closed_genus_zero(mesh.positions.len(), &mesh.faces).unwrap();
        // Signed volume by the divergence theorem: positive means outward orientation, and
        // it approaches the ball's 4π/3 as the polyhedron inscribes the sphere.
        let volume: f64 = mesh
            .faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| mesh.positions[v as usize]);
                dot(a, cross(b, c)) / 6.0
            })
            .sum();
        let ball = 4.0 * std::f64::consts::PI / 3.0;
        assert!(volume > 0.97 * ball && volume < ball, "volume {volume}");
        assert!(mesh.positions.iter().all(|&p| sphere(p).abs() < 1e-9));
    }

    #[test]
    fn flips_make_edges_delaunay_and_keep_the_topology() {
        let mut mesh = surface_nets(&sphere, [-1.3; 3], [1.3; 3], 0.13);
        relax(&mut mesh.positions, &mesh.faces, &sphere, &sphere_gradient, 3);
        let before = mesh.faces.clone();
        let flips = flip_to_delaunay(&mesh.positions, &mut mesh.faces);
        assert!(flips > 0);
        assert_ne!(before, mesh.faces);
        check_closed_genus_zero(mesh.positions.len(), &mesh.faces).unwrap();
        // Every interior edge now has opposite angles summing to at most π (or is blocked,
        // which a sphere's valence > 3 neighbourhoods do not need).
        let mut opposite: HashMap<(u32, u32), f64> = HashMap::new();
        for face in &mesh.faces {
            let angles = corner_angles(&mesh.positions, *face);
            for corner in 0..3 {
                let (a, b) = (face[corner], face[(corner + 1) % 3]);
                *opposite.entry((a.min(b), a.max(b))).or_insert(0.0) += angles[(corner + 2) % 3];
            }
        }
        let worst = opposite.values().copied().fold(0.0, f64::max);
        assert!(worst <= std::f64::consts::PI + 1e-5, "{worst}");
    }

    #[test]
    fn valence_three_vertices_are_merged_away() {
        // An octahedron with one face split at its centroid: the new vertex has valence 3.
        let mut positions = vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let mut faces =
            vec![[2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        positions.push([0.34, 0.33, 0.33]);
        faces.extend([[0, 2, 6], [2, 4, 6], [4, 0, 6]]);
        check_closed_genus_zero(positions.len(), &faces).unwrap();
        assert_eq!(remove_valence_three(&mut positions, &mut faces), 1);
        assert_eq!((positions.len(), faces.len()), (6, 8));
        check_closed_genus_zero(positions.len(), &faces).unwrap();
        // The merged face is the removed one, in some rotation of its corners.
        assert!([[0, 2, 4], [2, 4, 0], [4, 0, 2]].iter().any(|face| faces.contains(face)));
    }

    #[test]
    fn two_disjoint_spheres_are_rejected_as_disconnected() {
        let two = |p: Vector| sphere(sub(p, [-1.5, 0.0, 0.0])).min(sphere(sub(p, [1.5, 0.0, 0.0])));
        let mesh = surface_nets(&two, [-3.0, -1.3, -1.3], [3.0, 1.3, 1.3], 0.2);
        let error = check_closed_genus_zero(mesh.positions.len(), &mesh.faces).unwrap_err();
        assert!(error.contains("not connected"), "{error}");
    }

    #[test]
    fn a_torus_has_euler_characteristic_zero() {
        let torus = |p: Vector| ((p[0] * p[0] + p[1] * p[1]).sqrt() - 1.0).hypot(p[2]) - 0.4;
        let mesh = surface_nets(&torus, [-1.6, -1.6, -0.6], [1.6, 1.6, 0.6], 0.1);
        let error = check_closed_genus_zero(mesh.positions.len(), &mesh.faces).unwrap_err();
        assert!(error.contains("Euler characteristic 0"), "{error}");
    }

    #[test]
    fn open_or_flipped_surfaces_are_rejected() {
        let tetrahedron = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        check_closed_genus_zero(4, &tetrahedron).unwrap();
        assert!(
            check_closed_genus_zero(4, &tetrahedron[..3]).unwrap_err().contains("one face only")
        );
        let flipped = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 3, 2]];
        assert!(check_closed_genus_zero(4, &flipped).unwrap_err().contains("used twice"));
        assert!(check_closed_genus_zero(5, &tetrahedron).unwrap_err().contains("vertex 4"));
    }
}
