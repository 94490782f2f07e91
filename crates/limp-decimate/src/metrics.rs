//! Quality measures of a decimation: extreme angles, slivers, Delaunay-ness, sampled Hausdorff
//! distance.
//!
//! These take plain slices and are meant for reports and tests. Faces must index into the
//! positions (a contract: an out-of-range index panics).

use std::f64::consts::PI;

use crate::geometry::{Point, SliverThresholds, corner_angle, dot, norm_squared, sub};

/// Largest corner angle of the mesh, in degrees (0 for a mesh without faces).
pub fn max_corner_angle_degrees(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> f64 {
    every_corner_angle(positions, faces).fold(0.0, f64::max).to_degrees()
}

/// Smallest corner angle of the mesh, in degrees (180 for a mesh without faces).
pub fn min_corner_angle_degrees(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> f64 {
    every_corner_angle(positions, faces).fold(PI, f64::min).to_degrees()
}

/// Indices of the sliver faces: those with an angle below `min_angle_degrees` or above
/// `max_angle_degrees`, the definition of the decimator's sliver guards (so with the
/// thresholds of [`crate::DecimateOptions`] this counts what [`crate::Decimated`] reports).
/// A face with two coinciding corners counts as a sliver unless the thresholds are 0° and 180°.
///
/// ```
/// use limp_decimate::metrics::sliver_faces;
/// // A right triangle, and a cap whose apex lies 0.01 above the middle of its long edge.
/// let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.5, -0.01, 0.0]];
/// let faces = [[0, 1, 2], [1, 0, 3]];
/// assert_eq!(sliver_faces(&positions, &faces, 5.0, 150.0), vec![1]);
/// assert!(sliver_faces(&positions, &faces, 0.0, 180.0).is_empty());
/// ```
pub fn sliver_faces(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    min_angle_degrees: f64,
    max_angle_degrees: f64,
) -> Vec<usize> {
    let thresholds = SliverThresholds::from_degrees(min_angle_degrees, max_angle_degrees);
    (0..faces.len())
        .filter(|&f| {
            let [p0, p1, p2] = faces[f].map(|v| positions[v as usize]);
            thresholds.is_sliver_triangle(p0, p1, p2)
        })
        .collect()
}

fn every_corner_angle<'a>(
    positions: &'a [[f64; 3]],
    faces: &'a [[u32; 3]],
) -> impl Iterator<Item = f64> + 'a {
    faces.iter().flat_map(move |f| limp_mesh::vector::corner_angles(positions, *f))
}

/// Fraction of interior edges that are not Delaunay: the two angles facing the edge (measured
/// in 3-D, in its two triangles) sum to more than π (+1e-9 so that co-circular quads, whose sum
/// is π up to rounding, count as Delaunay). Edges with other than two faces are not counted;
/// returns 0 when there is no interior edge.
pub fn non_delaunay_edge_fraction(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> f64 {
    // (low, high, opposite angle) for every face side.
    let mut sides: Vec<(u32, u32, f64)> = Vec::with_capacity(3 * faces.len());
    for f in faces {
        let p = f.map(|v| positions[v as usize]);
        for i in 0..3 {
            let (a, b) = (f[(i + 1) % 3], f[(i + 2) % 3]);
            let angle = corner_angle(p[i], p[(i + 1) % 3], p[(i + 2) % 3]);
            sides.push((a.min(b), a.max(b), angle));
        }
    }
    sides.sort_unstable_by_key(|s| (s.0, s.1));
    let (mut interior, mut bad) = (0usize, 0usize);
    let mut i = 0;
    while i < sides.len() {
        let mut j = i + 1;
        while j < sides.len() && (sides[j].0, sides[j].1) == (sides[i].0, sides[i].1) {
            j += 1;
        }
        if j - i == 2 {
            interior += 1;
            if sides[i].2 + sides[i + 1].2 > PI + 1e-9 {
                bad += 1;
            }
        }
        i = j;
    }
    if interior == 0 { 0.0 } else { bad as f64 / interior as f64 }
}

/// Length of the diagonal of the axis-aligned bounding box of the points (0 when empty).
pub fn bounding_box_diagonal(positions: &[[f64; 3]]) -> f64 {
    let Some((low, high)) = bounding_box(positions) else { return 0.0 };
    norm_squared(sub(high, low)).sqrt()
}

fn bounding_box(positions: &[[f64; 3]]) -> Option<(Point, Point)> {
    let first = *positions.first()?;
    Some(positions.iter().fold((first, first), |(mut low, mut high), p| {
        for k in 0..3 {
            low[k] = low[k].min(p[k]);
            high[k] = high[k].max(p[k]);
        }
        (low, high)
    }))
}

/// Two-sided Hausdorff distance between two triangle meshes, estimated by sampling.
///
/// Each mesh is sampled at its vertices and at `samples_per_face` points per face (a fixed
/// low-discrepancy pattern of barycentric coordinates, so the estimate is deterministic); the
/// exact distance from every sample to the other mesh's surface (nearest point on any
/// triangle) is computed with a uniform grid. The result is the larger of the two one-sided
/// maxima, a lower bound of the true Hausdorff distance that converges as the sampling grows.
pub fn hausdorff_distance(
    positions_a: &[[f64; 3]],
    faces_a: &[[u32; 3]],
    positions_b: &[[f64; 3]],
    faces_b: &[[u32; 3]],
    samples_per_face: usize,
) -> f64 {
    let a_to_b = one_sided(positions_a, faces_a, positions_b, faces_b, samples_per_face);
    let b_to_a = one_sided(positions_b, faces_b, positions_a, faces_a, samples_per_face);
    a_to_b.max(b_to_a)
}

fn one_sided(
    from_positions: &[[f64; 3]],
    from_faces: &[[u32; 3]],
    to_positions: &[[f64; 3]],
    to_faces: &[[u32; 3]],
    samples_per_face: usize,
) -> f64 {
    if to_faces.is_empty() {
        return f64::INFINITY;
    }
    let grid = TriangleGrid::new(to_positions, to_faces);
    let mut worst = 0.0f64;
    for &p in from_positions {
        worst = worst.max(grid.distance(p));
    }
    for f in from_faces {
        let t = f.map(|v| from_positions[v as usize]);
        for k in 0..samples_per_face {
            // Square-root warping of a 2-D golden-ratio sequence: uniform on the triangle.
            let r1 = ((k as f64 + 0.5) / samples_per_face as f64).sqrt();
            let r2 = (k as f64 * 0.618_033_988_749_895).fract();
            let (wa, wb, wc) = (1.0 - r1, r1 * (1.0 - r2), r1 * r2);
            let p = [0, 1, 2].map(|i| wa * t[0][i] + wb * t[1][i] + wc * t[2][i]);
            worst = worst.max(grid.distance(p));
        }
    }
    worst
}

/// Triangles binned into a uniform grid of cubes by their bounding boxes.
struct TriangleGrid<'a> {
    positions: &'a [[f64; 3]],
    faces: &'a [[u32; 3]],
    origin: Point,
    cell: f64,
    dims: [usize; 3],
    /// CSR: triangles of cell i are `items[starts[i]..starts[i + 1]]`.
    starts: Vec<usize>,
    items: Vec<u32>,
}

impl<'a> TriangleGrid<'a> {
    fn new(positions: &'a [[f64; 3]], faces: &'a [[u32; 3]]) -> Self {
        let used: Vec<Point> = faces.iter().flatten().map(|&v| positions[v as usize]).collect();
        let (low, high) = bounding_box(&used).expect("faces are not empty");
        let extent = sub(high, low);
        // About two triangles per cell on a surface: cell ≈ sqrt(surface / faces) scaled.
        let area: f64 = faces
            .iter()
            .map(|f| {
                let t = f.map(|v| positions[v as usize]);
                0.5 * norm_squared(crate::geometry::triangle_normal(t[0], t[1], t[2])).sqrt()
            })
            .sum();
        let diagonal = norm_squared(extent).sqrt().max(f64::MIN_POSITIVE);
        let cell = (2.0 * area / faces.len() as f64).sqrt().max(diagonal * 1e-3);
        let dims = [0, 1, 2].map(|k| ((extent[k] / cell).floor() as usize + 1).min(512));
        let index = |p: Point| {
            [0, 1, 2].map(|k| (((p[k] - low[k]) / cell).floor().max(0.0) as usize).min(dims[k] - 1))
        };
        let mut counts = vec![0usize; dims[0] * dims[1] * dims[2] + 1];
        let mut pairs: Vec<(usize, u32)> = Vec::new();
        for (f, face) in faces.iter().enumerate() {
            let t = face.map(|v| positions[v as usize]);
            let (lo, hi) = bounding_box(&t).expect("three points");
            let (i0, i1) = (index(lo), index(hi));
            for x in i0[0]..=i1[0] {
                for y in i0[1]..=i1[1] {
                    for z in i0[2]..=i1[2] {
                        let cell_index = (x * dims[1] + y) * dims[2] + z;
                        counts[cell_index + 1] += 1;
                        pairs.push((cell_index, f as u32));
                    }
                }
            }
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; pairs.len()];
        for (cell_index, f) in pairs {
            items[fill[cell_index]] = f;
            fill[cell_index] += 1;
        }
        Self { positions, faces, origin: low, cell, dims, starts: counts, items }
    }

    /// Distance from `p` to the nearest triangle: search shells of cells around p's cell
    /// until the next shell cannot hold anything closer.
    fn distance(&self, p: Point) -> f64 {
        let center = [0, 1, 2].map(|k| {
            let i = ((p[k] - self.origin[k]) / self.cell).floor();
            i.clamp(0.0, (self.dims[k] - 1) as f64) as isize
        });
        let max_radius = *self.dims.iter().max().expect("three dims") as isize;
        let mut best = f64::INFINITY;
        for radius in 0..=max_radius {
            for x in center[0] - radius..=center[0] + radius {
                for y in center[1] - radius..=center[1] + radius {
                    for z in center[2] - radius..=center[2] + radius {
                        let on_shell = (x - center[0]).abs() == radius
                            || (y - center[1]).abs() == radius
                            || (z - center[2]).abs() == radius;
                        let inside = [x, y, z]
                            .iter()
                            .zip(self.dims)
                            .all(|(&i, d)| i >= 0 && (i as usize) < d);
                        if !on_shell || !inside {
                            continue;
                        }
                        let cell_index =
                            (x as usize * self.dims[1] + y as usize) * self.dims[2] + z as usize;
                        for &f in &self.items[self.starts[cell_index]..self.starts[cell_index + 1]]
                        {
                            let t = self.faces[f as usize].map(|v| self.positions[v as usize]);
                            best = best.min(point_triangle_distance_squared(p, t).sqrt());
                        }
                    }
                }
            }
            // Cells of the next shell are at least `radius` cells away along some axis.
            if best <= radius as f64 * self.cell {
                break;
            }
        }
        best
    }
}

/// Squared distance from `p` to the triangle `t` (closest point by Voronoi regions; Ericson,
/// "Real-Time Collision Detection", §5.1.5).
fn point_triangle_distance_squared(p: Point, t: [Point; 3]) -> f64 {
    let [a, b, c] = t;
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return norm_squared(ap);
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return norm_squared(bp);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return norm_squared(sub(ap, scale(ab, v)));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return norm_squared(cp);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return norm_squared(sub(ap, scale(ac, w)));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return norm_squared(sub(bp, scale(sub(c, b), w)));
    }
    let denominator = va + vb + vc;
    if denominator <= 0.0 {
        // Degenerate triangle: fall back to its three edges' endpoints.
        return norm_squared(ap).min(norm_squared(bp)).min(norm_squared(cp));
    }
    let (v, w) = (vb / denominator, vc / denominator);
    let closest = [0, 1, 2].map(|k| a[k] + ab[k] * v + ac[k] * w);
    norm_squared(sub(p, closest))
}

fn scale(a: Point, s: f64) -> Point {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_triangle_distance_covers_each_voronoi_region() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let cases = [
            ([0.2, 0.2, 3.0], 9.0),   // face
            ([-1.0, -1.0, 0.0], 2.0), // vertex a
            ([2.0, 0.0, 1.0], 2.0),   // vertex b
            ([0.5, -2.0, 0.0], 4.0),  // edge ab
            ([1.0, 1.0, 0.0], 0.5),   // edge bc
        ];
        for (p, want) in cases {
            assert!((point_triangle_distance_squared(p, t) - want).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn hausdorff_of_a_square_and_its_lifted_copy_is_the_lift() {
        let square = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let faces = vec![[0, 1, 2], [0, 2, 3]];
        let lifted: Vec<[f64; 3]> = square.iter().map(|p| [p[0], p[1], 0.25]).collect();
        let d = hausdorff_distance(&square, &faces, &lifted, &faces, 10);
        assert!((d - 0.25).abs() < 1e-12);
        assert!(hausdorff_distance(&square, &faces, &square, &faces, 10) < 1e-12);
    }

    #[test]
    fn a_flat_rhombus_split_along_its_long_diagonal_is_not_delaunay() {
        let p = [[0.0, 0.0, 0.0], [2.0, -0.5, 0.0], [4.0, 0.0, 0.0], [2.0, 0.5, 0.0]];
        assert_eq!(non_delaunay_edge_fraction(&p, &[[0, 1, 2], [0, 2, 3]]), 1.0);
        assert_eq!(non_delaunay_edge_fraction(&p, &[[0, 1, 3], [1, 2, 3]]), 0.0);
        let max_angle = max_corner_angle_degrees(&p, &[[0, 1, 2], [0, 2, 3]]);
        let want = 2.0 * (2.0f64).atan2(0.5).to_degrees();
        assert!((max_angle - want).abs() < 1e-9);
    }
}
