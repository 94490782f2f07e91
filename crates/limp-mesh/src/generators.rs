//! Small meshes with known properties, for tests, examples and benches.
//!
//! All are valid in the sense of [`TriMesh::validate`] and oriented counter-clockwise seen
//! from outside (closed ones enclose positive volume; the grid faces `+z`).
//!
//! | mesh | `#V` | `#F` | `χ` | boundary loops |
//! |---|---|---|---|---|
//! | [`tetrahedron`] | 4 | 4 | 2 | 0 |
//! | [`octahedron`] | 6 | 8 | 2 | 0 |
//! | [`icosphere`]`(k)` | `10·4^k + 2` | `20·4^k` | 2 | 0 |
//! | [`uv_torus`]`(.., m, n)` | `m·n` | `2·m·n` | 0 | 0 |
//! | [`grid`]`(c, r)` | `(c+1)(r+1)` | `2·c·r` | 1 | 1 |

use std::collections::HashMap;

use crate::TriMesh;

/// The regular tetrahedron with vertices `(±1, ±1, ±1)` of even sign parity (edge `2√2`).
pub fn tetrahedron() -> TriMesh {
    TriMesh::new(
        vec![[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]],
        vec![[0, 2, 3], [0, 3, 1], [0, 1, 2], [1, 3, 2]],
    )
}

/// The regular octahedron with vertices `±e_x, ±e_y, ±e_z`.
pub fn octahedron() -> TriMesh {
    TriMesh::new(
        vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ],
        vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ],
    )
}

/// The unit icosphere: an icosahedron whose faces are split into four `level` times, new
/// vertices pushed onto the unit sphere. `10·4^level + 2` vertices (12, 42, 162, 642, 2562, ...).
///
/// # Panics
/// When `level > 10` (more than 4·10⁷ faces is not a test mesh).
pub fn icosphere(level: u32) -> TriMesh {
    assert!(level <= 10, "icosphere level {level} is too large (at most 10)");
    let golden = (1.0 + 5.0_f64.sqrt()) / 2.0;
    let mut positions: Vec<[f64; 3]> = [
        [-1.0, golden, 0.0],
        [1.0, golden, 0.0],
        [-1.0, -golden, 0.0],
        [1.0, -golden, 0.0],
        [0.0, -1.0, golden],
        [0.0, 1.0, golden],
        [0.0, -1.0, -golden],
        [0.0, 1.0, -golden],
        [golden, 0.0, -1.0],
        [golden, 0.0, 1.0],
        [-golden, 0.0, -1.0],
        [-golden, 0.0, 1.0],
    ]
    .into_iter()
    .map(normalized)
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3 / 2);
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<[f64; 3]>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let [p, q] = [a, b].map(|vertex| positions[vertex as usize]);
                positions.push(normalized([0, 1, 2].map(|axis| 0.5 * (p[axis] + q[axis]))));
                (positions.len() - 1) as u32
            })
        };
        let mut finer = Vec::with_capacity(4 * faces.len());
        for &[a, b, c] in &faces {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            finer.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = finer;
    }
    TriMesh::new(positions, faces)
}

/// A torus around the z axis: tube centre at distance `major_radius` from the axis, tube
/// radius `minor_radius`, sampled at `major_segments × minor_segments` vertices; vertex
/// `i·minor_segments + j` is at angles `(2πi/major_segments, 2πj/minor_segments)`.
///
/// # Panics
/// When a segment count is below 3 or `0 < minor_radius < major_radius` does not hold.
pub fn uv_torus(
    major_radius: f64,
    minor_radius: f64,
    major_segments: u32,
    minor_segments: u32,
) -> TriMesh {
    assert!(
        major_segments >= 3 && minor_segments >= 3,
        "a torus needs at least 3 segments each way"
    );
    assert!(
        0.0 < minor_radius && minor_radius < major_radius,
        "a torus needs 0 < minor radius < major radius"
    );
    let (m, n) = (major_segments, minor_segments);
    let mut positions = Vec::with_capacity((m * n) as usize);
    for i in 0..m {
        let u = std::f64::consts::TAU * f64::from(i) / f64::from(m);
        for j in 0..n {
            let v = std::f64::consts::TAU * f64::from(j) / f64::from(n);
            let ring = major_radius + minor_radius * v.cos();
            positions.push([ring * u.cos(), ring * u.sin(), minor_radius * v.sin()]);
        }
    }
    let vertex = |i: u32, j: u32| (i % m) * n + (j % n);
    let mut faces = Vec::with_capacity(2 * (m * n) as usize);
    for i in 0..m {
        for j in 0..n {
            let [a, b, c, d] =
                [vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1)];
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    TriMesh::new(positions, faces)
}

/// The unit square `[0, 1]²` at `z = 0` as `columns × rows` cells of two triangles each,
/// facing `+z`; vertex `j·(columns + 1) + i` is at `(i / columns, j / rows, 0)`.
///
/// # Panics
/// When `columns` or `rows` is 0.
pub fn grid(columns: u32, rows: u32) -> TriMesh {
    assert!(columns >= 1 && rows >= 1, "a grid needs at least one cell each way");
    let mut positions = Vec::with_capacity(((columns + 1) * (rows + 1)) as usize);
    for j in 0..=rows {
        for i in 0..=columns {
            positions.push([
                f64::from(i) / f64::from(columns),
                f64::from(j) / f64::from(rows),
                0.0,
            ]);
        }
    }
    let vertex = |i: u32, j: u32| j * (columns + 1) + i;
    let mut faces = Vec::with_capacity(2 * (columns * rows) as usize);
    for j in 0..rows {
        for i in 0..columns {
            let [a, b, c, d] =
                [vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1)];
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    TriMesh::new(positions, faces)
}

fn normalized(point: [f64; 3]) -> [f64; 3] {
    let length = (point[0] * point[0] + point[1] * point[1] + point[2] * point[2]).sqrt();
    point.map(|coordinate| coordinate / length)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sum of the signed volumes of the tetrahedra (origin, face): positive when outward.
    fn signed_volume(mesh: &TriMesh) -> f64 {
        mesh.faces
            .iter()
            .map(|&[a, b, c]| {
                let [p, q, r] = [a, b, c].map(|vertex| mesh.positions[vertex as usize]);
                let cross = [
                    q[1] * r[2] - q[2] * r[1],
                    q[2] * r[0] - q[0] * r[2],
                    q[0] * r[1] - q[1] * r[0],
                ];
                (p[0] * cross[0] + p[1] * cross[1] + p[2] * cross[2]) / 6.0
            })
            .sum()
    }

    fn assert_closed_sphere(mesh: &TriMesh) {
        mesh.validate().unwrap();
        assert!(mesh.is_closed());
        assert_eq!(mesh.euler_characteristic(), 2);
        assert_eq!(mesh.genus().unwrap(), 0);
        assert!(signed_volume(mesh) > 0.0, "faces must point outwards");
    }

    #[test]
    fn tetrahedron_and_octahedron_are_outward_closed_spheres() {
        assert_closed_sphere(&tetrahedron());
        assert_closed_sphere(&octahedron());
        // The regular tetrahedron's volume is edge³ / (6√2) with edge 2√2.
        let edge = 8.0_f64.sqrt();
        assert!(
            (signed_volume(&tetrahedron()) - edge.powi(3) / (6.0 * 2.0_f64.sqrt())).abs() < 1e-12
        );
    }

    #[test]
    fn icosphere_counts_follow_the_subdivision() {
        for (level, vertices) in [(0, 12), (1, 42), (2, 162), (3, 642), (4, 2562)] {
            let mesh = icosphere(level);
            assert_eq!(mesh.num_vertices(), vertices, "level {level}");
            assert_eq!(mesh.num_faces(), 20 * 4usize.pow(level));
            assert_closed_sphere(&mesh);
            for position in &mesh.positions {
                let radius = (position.iter().map(|c| c * c).sum::<f64>()).sqrt();
                assert!((radius - 1.0).abs() < 1e-15, "vertices lie on the unit sphere");
            }
        }
        // The volume converges to that of the unit ball from below.
        let volume = signed_volume(&icosphere(4));
        assert!(
            volume < 4.0 / 3.0 * std::f64::consts::PI
                && volume > 0.99 * 4.0 / 3.0 * std::f64::consts::PI
        );
    }

    #[test]
    fn torus_is_a_closed_genus_one_surface() {
        let mesh = uv_torus(2.0, 0.5, 12, 8);
        mesh.validate().unwrap();
        assert_eq!(mesh.num_vertices(), 96);
        assert_eq!(mesh.num_faces(), 192);
        assert!(mesh.is_closed());
        assert_eq!(mesh.euler_characteristic(), 0);
        assert_eq!(mesh.genus().unwrap(), 1);
        assert!(signed_volume(&mesh) > 0.0, "faces must point outwards");
    }

    #[test]
    fn grid_is_a_disk_facing_up() {
        let mesh = grid(4, 3);
        mesh.validate().unwrap();
        assert_eq!(mesh.num_vertices(), 20);
        assert_eq!(mesh.num_faces(), 24);
        assert_eq!(mesh.euler_characteristic(), 1);
        assert_eq!(mesh.genus().unwrap(), 0);
        let loops = mesh.boundary_loops().unwrap();
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 2 * (4 + 3), "the boundary has 2(c + r) vertices");
        for &[a, b, c] in &mesh.faces {
            let [p, q, r] = [a, b, c].map(|vertex| mesh.positions[vertex as usize]);
            let normal_z = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
            assert!(normal_z > 0.0, "faces point to +z");
        }
    }
}
