//! The local triangulation of one point of a cloud: its neighbours projected to its tangent
//! plane (PCA normal), the fan of triangles around it in the 2-D Delaunay triangulation of that
//! neighbourhood, and the union of all fans as a triangle soup with its edge index.
//!
//! This is based on: Sharp, Crane, "A Laplacian for Nonmanifold Triangle Meshes" (SGP 2020),
//! §5.6 (point clouds: the union of local Delaunay triangulations of the `k` nearest
//! neighbours), as geometry-central's `buildLocalTriangulations` does; and Belkin, Sun, Wang,
//! "Constructing Laplace operator from point clouds in ℝᵈ" (SODA 2009) for the local meshes.
//!
//! The 2-D Delaunay neighbours of the point are found as the sides of its Voronoi cell among
//! its neighbours: neighbour `j` bounds the half-plane `{x : x·p_j ≤ |p_j|²/2}`, and `j` is a
//! Delaunay neighbour exactly when that half-plane contributes an edge of positive length to
//! the intersection of all of them. `O(k²)` per point, exact up to the tolerances below, and it
//! needs no flip loop.

use mesh_calculus::{EdgeTopology, NO_FACE};

/// A Voronoi edge shorter than this, relative to the radius of the projected neighbourhood,
/// is taken as a point where three or more neighbours are cocircular with the point (a square
/// lattice, where each point and two axis neighbours are cocircular with the diagonal one):
/// rounding alone decides whether such an edge comes out a hair long or a hair short, and
/// either choice gives a valid fan.
const VORONOI_EDGE_TOLERANCE: f64 = 1e-9;

/// Two projected neighbours whose directions from the point differ by less than this (as a
/// sine), or whose half-planes differ by less than this relative to the squared radius, are
/// treated as parallel or equal constraints.
const PARALLEL_TOLERANCE: f64 = 1e-12;

/// Cosine of the largest corner angle (170°) of a kept local triangle, measured in 3-D where
/// the operators are built. A wider Delaunay triangle lies at the convex hull of the
/// neighbourhood — the point is on the cloud's boundary, or its neighbours are nearly
/// collinear — and its cotangent (below −5.7) would put a large negative weight on the edge
/// across the gap; a triangle of three collinear points (angle 180°) has no area at all.
/// Leaving it out leaves a gap in the point's fan, as on a boundary.
const MAX_CORNER_ANGLE_COSINE: f64 = -0.984_807_753_012_208_1;

/// The fan of local Delaunay triangles `[point, a, b]` around `point` (counter-clockwise in its
/// tangent plane, for a normal of arbitrary sign), from its `neighbours`. Empty when the
/// neighbourhood is degenerate: every neighbour (nearly) on one line through the point, or
/// every candidate triangle wider than 170°.
pub(crate) fn local_triangles(
    points: &[[f64; 3]],
    point: u32,
    neighbours: &[u32],
) -> Vec<[u32; 3]> {
    // === Tangent plane: the two principal directions of the neighbours' offsets.
    let centre = points[point as usize];
    let offsets: Vec<[f64; 3]> =
        neighbours.iter().map(|&j| sub(points[j as usize], centre)).collect();
    let mut covariance = [[0.0; 3]; 3];
    for d in &offsets {
        for r in 0..3 {
            for c in 0..3 {
                covariance[r][c] += d[r] * d[c];
            }
        }
    }
    let (values, vectors) = symmetric_eigen(covariance);
    let mut by_value = [0, 1, 2];
    by_value.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    let axis = |i: usize| [0, 1, 2].map(|r| vectors[r][by_value[i]]);
    let (first, second) = (axis(0), axis(1));
    let projected: Vec<[f64; 2]> =
        offsets.iter().map(|d| [dot(*d, first), dot(*d, second)]).collect();

    // === Delaunay neighbours, counter-clockwise.
    let mut fan = delaunay_neighbours(&projected);
    let angle = |j: usize| projected[j][1].atan2(projected[j][0]);
    fan.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)).then(a.cmp(&b)));

    // === Triangles between consecutive neighbours less than 180° apart.
    let mut triangles = Vec::with_capacity(fan.len());
    if fan.len() < 2 {
        return triangles;
    }
    for (i, &a) in fan.iter().enumerate() {
        let b = fan[(i + 1) % fan.len()];
        let (pa, pb) = (projected[a], projected[b]);
        if pa[0] * pb[1] - pa[1] * pb[0] <= 0.0 {
            continue;
        }
        let triangle = [point, neighbours[a], neighbours[b]];
        if corner_angles_are_kept(triangle.map(|v| points[v as usize])) {
            triangles.push(triangle);
        }
    }
    triangles
}

/// The neighbours (indices into `projected`) whose half-planes bound the Voronoi cell of the
/// origin with an edge of positive length.
fn delaunay_neighbours(projected: &[[f64; 2]]) -> Vec<usize> {
    let radius = projected.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
    if radius.is_nan() || radius == 0.0 {
        return Vec::new();
    }
    let squared = |p: [f64; 2]| p[0] * p[0] + p[1] * p[1];
    let mut kept = Vec::new();
    for (j, &pj) in projected.iter().enumerate() {
        let length = squared(pj).sqrt();
        // A neighbour straight above or below the point (in its normal direction) bounds no
        // cell in the tangent plane.
        if length <= PARALLEL_TOLERANCE * radius {
            continue;
        }
        // The boundary line of j's half-plane: midpoint + s · tangent.
        let midpoint = [0.5 * pj[0], 0.5 * pj[1]];
        let tangent = [-pj[1] / length, pj[0] / length];
        let (mut low, mut high) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut redundant = false;
        for (i, &pi) in projected.iter().enumerate() {
            if i == j {
                continue;
            }
            // (midpoint + s·tangent)·p_i ≤ |p_i|²/2  ⇔  s·(tangent·p_i) ≤ slack.
            let along = tangent[0] * pi[0] + tangent[1] * pi[1];
            let slack = 0.5 * squared(pi) - (midpoint[0] * pi[0] + midpoint[1] * pi[1]);
            if along > PARALLEL_TOLERANCE * radius {
                high = high.min(slack / along);
            } else if along < -PARALLEL_TOLERANCE * radius {
                low = low.max(slack / along);
            } else if slack < -PARALLEL_TOLERANCE * radius * radius
                || (slack <= PARALLEL_TOLERANCE * radius * radius && i < j)
            {
                // A nearer neighbour in the same direction hides j; of two equal constraints
                // the first is kept.
                redundant = true;
                break;
            }
        }
        if !redundant && high - low > VORONOI_EDGE_TOLERANCE * radius {
            kept.push(j);
        }
    }
    kept
}

/// Whether every corner angle of the triangle is at most 170° (and its sides have length).
fn corner_angles_are_kept(corners: [[f64; 3]; 3]) -> bool {
    (0..3).all(|c| {
        let u = sub(corners[(c + 1) % 3], corners[c]);
        let v = sub(corners[(c + 2) % 3], corners[c]);
        let lengths = dot(u, u).sqrt() * dot(v, v).sqrt();
        lengths > 0.0 && dot(u, v) >= MAX_CORNER_ANGLE_COSINE * lengths
    })
}

/// The edges of a triangle soup: every distinct vertex pair of its triangles once, and for
/// each triangle the edge opposite each corner, as [`EdgeTopology`] holds them.
///
/// `edge_faces` holds the first two triangles of each edge (a soup's edge may have more, or
/// repeated triangles): the plain, Neumann heat method reads only `edges` and `face_edges`.
pub(crate) fn soup_topology(triangles: &[[u32; 3]]) -> EdgeTopology {
    let opposite = |t: &[u32; 3], c: usize| {
        let (a, b) = (t[(c + 1) % 3], t[(c + 2) % 3]);
        [a.min(b), a.max(b)]
    };
    let mut edges: Vec<[u32; 2]> =
        triangles.iter().flat_map(|t| (0..3).map(move |c| opposite(t, c))).collect();
    edges.sort_unstable();
    edges.dedup();
    let mut edge_faces = vec![[NO_FACE; 2]; edges.len()];
    let face_edges = (triangles.iter().enumerate())
        .map(|(f, t)| {
            [0, 1, 2].map(|c| {
                let e = edges.binary_search(&opposite(t, c)).expect("every side is an edge");
                let faces = &mut edge_faces[e];
                if faces[0] == NO_FACE {
                    faces[0] = f as u32;
                } else if faces[1] == NO_FACE && faces[0] != f as u32 {
                    faces[1] = f as u32;
                }
                e as u32
            })
        })
        .collect();
    EdgeTopology { edges, face_edges, edge_faces }
}

/// Eigenvalues and eigenvectors (the columns of the matrix) of a symmetric 3 × 3 matrix, by
/// cyclic Jacobi rotations.
fn symmetric_eigen(mut a: [[f64; 3]; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let mut vectors = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let scale: f64 = a.iter().flatten().map(|x| x * x).sum::<f64>();
    // Jacobi converges quadratically: a handful of sweeps reaches rounding; 50 is a bound, not
    // an expectation.
    for _ in 0..50 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        if off <= 1e-30 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            // The rotation in the (p, q) plane that zeroes a[p][q] (Golub & Van Loan §8.5).
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            let mut rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            rotation[p][p] = c;
            rotation[q][q] = c;
            rotation[p][q] = s;
            rotation[q][p] = -s;
            a = multiply(transpose(rotation), multiply(a, rotation));
            vectors = multiply(vectors, rotation);
        }
    }
    ([a[0][0], a[1][1], a[2][2]], vectors)
}

fn multiply(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| (0..3).map(|k| a[r][k] * b[k][c]).sum()))
}

fn transpose(a: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| a[c][r]))
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_diagonalizes_a_symmetric_matrix() {
        let a = [[4.0, 1.0, -2.0], [1.0, 3.0, 0.5], [-2.0, 0.5, 1.0]];
        let (values, vectors) = symmetric_eigen(a);
        for k in 0..3 {
            let v = [0, 1, 2].map(|r| vectors[r][k]);
            let av = [0, 1, 2].map(|r| (0..3).map(|c| a[r][c] * v[c]).sum::<f64>());
            for r in 0..3 {
                assert!((av[r] - values[k] * v[r]).abs() < 1e-12, "{k}: {av:?} vs {values:?}");
            }
        }
        let trace: f64 = values.iter().sum();
        assert!((trace - 8.0).abs() < 1e-12);
    }

    #[test]
    fn a_hexagon_around_the_point_gives_six_triangles() {
        // The centre and a regular hexagon, plus a second ring that no Voronoi edge reaches.
        let mut points = vec![[0.0, 0.0, 0.0]];
        for ring in [1.0, 2.0] {
            for i in 0..6 {
                let angle = std::f64::consts::TAU * (i as f64 + 0.5 * (ring - 1.0)) / 6.0;
                points.push([ring * angle.cos(), ring * angle.sin(), 0.0]);
            }
        }
        let neighbours: Vec<u32> = (1..13).collect();
        let triangles = local_triangles(&points, 0, &neighbours);
        assert_eq!(triangles.len(), 6, "{triangles:?}");
        let mut used: Vec<u32> = triangles.iter().flat_map(|t| [t[1], t[2]]).collect();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used, (1..7).collect::<Vec<_>>(), "only the inner ring");
    }

    #[test]
    fn a_lattice_point_gets_a_closed_fan_and_a_boundary_point_an_open_one() {
        // A 5 × 5 unit lattice: the centre is surrounded, the middle of the bottom row is not.
        let points: Vec<[f64; 3]> =
            (0..25).map(|v| [(v % 5) as f64, (v / 5) as f64, 0.0]).collect();
        let others = |point: u32| (0..25).filter(|&v| v != point).collect::<Vec<u32>>();
        let area = |triangles: &[[u32; 3]]| {
            triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|v| points[v as usize]);
                    let (u, w) = (sub(b, a), sub(c, a));
                    0.5 * (u[0] * w[1] - u[1] * w[0]).abs()
                })
                .sum::<f64>()
        };
        let centre = local_triangles(&points, 12, &others(12));
        assert!((area(&centre) - 2.0).abs() < 1e-12, "four right triangles: {centre:?}");
        let bottom = local_triangles(&points, 2, &others(2));
        assert!((area(&bottom) - 1.0).abs() < 1e-12, "two right triangles: {bottom:?}");
    }

    #[test]
    fn collinear_neighbours_give_no_triangle() {
        let points: Vec<[f64; 3]> = (0..6).map(|i| [i as f64, 2.0 * i as f64, 0.0]).collect();
        assert!(local_triangles(&points, 2, &[0, 1, 3, 4, 5]).is_empty());
    }

    #[test]
    fn soup_topology_indexes_repeated_and_shared_edges_once() {
        let triangles = [[0, 1, 2], [1, 0, 2], [0, 1, 3], [0, 1, 4]];
        let topology = soup_topology(&triangles);
        assert_eq!(topology.edges, vec![[0, 1], [0, 2], [0, 3], [0, 4], [1, 2], [1, 3], [1, 4]]);
        for (t, edges) in triangles.iter().zip(&topology.face_edges) {
            for c in 0..3 {
                let mut pair = [t[(c + 1) % 3], t[(c + 2) % 3]];
                pair.sort_unstable();
                assert_eq!(topology.edges[edges[c] as usize], pair);
            }
        }
    }
}
