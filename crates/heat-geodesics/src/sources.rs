//! Where distances are measured from: vertices and points inside faces, alone or as sets (the
//! distance to the nearest point of a set), and how each row of distances is seeded and
//! shifted.
//!
//! This is based on geometry-central's `HeatMethodDistanceSolver::computeDistance` for a list
//! of `SurfacePoint`s (Sharp, Crane et al., geometry-central, `heat_method_distance.cpp`): a
//! point of face `f` with barycentric coordinates `b` puts the heat `b_i` on the face's corner
//! `i` (all points of a set in one right-hand side), and the Poisson solution `Φ` is shifted by
//! the weighted mean, over every point's corners, of `Φ_i − d_i`, where `d_i` is the exact
//! distance inside the face from the point to corner `i`. A vertex is the point `b = (1, 0, 0)`
//! of any of its faces, so its row is `Φ − Φ_s`.

use crate::HeatError;
use crate::options::Sources;

/// A point on the surface of the mesh: a vertex, or a point of a face given by barycentric
/// coordinates. The source of [`crate::distance_from_points`] and
/// [`crate::HeatGeodesicSolver::forward_points`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum SurfacePoint {
    /// A vertex of the mesh.
    Vertex(u32),
    /// The point `Σ_i barycentric[i] · x_{faces[face][i]}` of face `face` (inside it or on its
    /// edges). The coordinates must be finite, non-negative and sum to one, each within
    /// [`BARYCENTRIC_TOLERANCE`]; they are then clamped at zero and divided by their sum.
    Face {
        /// Index of the face in the solver's face list.
        face: u32,
        /// Weights of the face's three vertices, in the face's order.
        barycentric: [f64; 3],
    },
}

impl From<u32> for SurfacePoint {
    fn from(vertex: u32) -> Self {
        SurfacePoint::Vertex(vertex)
    }
}

/// How far a barycentric coordinate may lie below zero, and their sum away from one, before a
/// [`SurfacePoint::Face`] is refused: the rounding of coordinates computed in `f32` (about
/// `1e-7`) passes, a point outside its face does not.
pub const BARYCENTRIC_TOLERANCE: f64 = 1e-6;

/// Marks a corner that belongs to a vertex point (no face, distance 0 to its vertex).
const VERTEX_POINT: u32 = u32::MAX;

/// One corner of a source point: heat `weight` on `vertex`, at distance `offset` from the
/// point inside the point's face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Corner {
    pub vertex: u32,
    /// The point's (normalized) barycentric weight on `vertex`: `1` for a vertex point.
    pub weight: f64,
    /// Distance from the point to `vertex` in the point's face (`0` for a vertex point), for
    /// the current geometry ([`Columns::measure`]).
    pub offset: f64,
    /// Index into [`Columns::face_points`], or [`VERTEX_POINT`].
    point: u32,
    /// Which corner of the point's face `vertex` is.
    slot: u8,
}

/// A face point with validated, normalized barycentric coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FacePoint {
    face: u32,
    barycentric: [f64; 3],
}

/// The rows of one distance computation as the pipeline's columns: for each, the corners of
/// its source points (heat sources and shift weights).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Columns {
    /// The corners of column `c` are `corners[offsets[c]..offsets[c + 1]]`.
    offsets: Vec<usize>,
    corners: Vec<Corner>,
    face_points: Vec<FacePoint>,
    /// The source vertex of each column when the rows came from [`Sources`]; empty for point
    /// sets.
    vertices: Vec<u32>,
}

impl Columns {
    /// One column per source vertex.
    pub fn from_sources(sources: &Sources, num_vertices: usize) -> Result<Self, HeatError> {
        let vertices = sources.resolve(num_vertices)?;
        let corners = vertices
            .iter()
            .map(|&vertex| Corner {
                vertex,
                weight: 1.0,
                offset: 0.0,
                point: VERTEX_POINT,
                slot: 0,
            })
            .collect();
        Ok(Self {
            offsets: (0..=vertices.len()).collect(),
            corners,
            face_points: Vec::new(),
            vertices,
        })
    }

    /// One column per set of points, checked against the mesh. The offsets are zero until
    /// [`Columns::measure`].
    ///
    /// # Errors
    /// [`HeatError::EmptySourceSet`], [`HeatError::SourceOutOfRange`],
    /// [`HeatError::SourceFaceOutOfRange`], [`HeatError::NonFiniteBarycentric`],
    /// [`HeatError::NegativeBarycentric`], [`HeatError::BarycentricSum`].
    pub fn from_point_sets<S: AsRef<[SurfacePoint]>>(
        sets: &[S],
        num_vertices: usize,
        faces: &[[u32; 3]],
    ) -> Result<Self, HeatError> {
        let mut columns = Self { offsets: vec![0], ..Self::default() };
        for (set, points) in sets.iter().enumerate() {
            let points = points.as_ref();
            if points.is_empty() {
                return Err(HeatError::EmptySourceSet { set });
            }
            for &point in points {
                match point {
                    SurfacePoint::Vertex(vertex) => {
                        if vertex as usize >= num_vertices {
                            return Err(HeatError::SourceOutOfRange {
                                source_vertex: vertex,
                                num_vertices,
                            });
                        }
                        columns.corners.push(Corner {
                            vertex,
                            weight: 1.0,
                            offset: 0.0,
                            point: VERTEX_POINT,
                            slot: 0,
                        });
                    }
                    SurfacePoint::Face { face, barycentric } => {
                        let barycentric = normalized_barycentric(face, barycentric, faces.len())?;
                        let point = columns.face_points.len() as u32;
                        columns.face_points.push(FacePoint { face, barycentric });
                        for (slot, (&vertex, &weight)) in
                            faces[face as usize].iter().zip(&barycentric).enumerate()
                        {
                            // A corner without heat contributes to neither the heat nor the
                            // shift: a point at a vertex is that vertex's column exactly.
                            if weight > 0.0 {
                                let slot = slot as u8;
                                columns.corners.push(Corner {
                                    vertex,
                                    weight,
                                    offset: 0.0,
                                    point,
                                    slot,
                                });
                            }
                        }
                    }
                }
            }
            columns.offsets.push(columns.corners.len());
        }
        Ok(columns)
    }

    /// Number of columns (rows of the distances).
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The corners of column `c`.
    pub fn column(&self, c: usize) -> &[Corner] {
        &self.corners[self.offsets[c]..self.offsets[c + 1]]
    }

    /// Index of the first corner of column `c` (into the corner bars of
    /// [`Columns::offsets_vjp`]).
    pub fn first_corner(&self, c: usize) -> usize {
        self.offsets[c]
    }

    /// Number of corners over all columns.
    pub fn num_corners(&self) -> usize {
        self.corners.len()
    }

    /// Whether some point lies in a face (and so its offsets depend on the geometry).
    pub fn has_face_points(&self) -> bool {
        !self.face_points.is_empty()
    }

    /// The source vertex of each column, for rows from [`Sources`] (empty for point sets).
    pub fn vertices(&self) -> &[u32] {
        &self.vertices
    }

    /// The source vertices, taken out.
    pub fn into_vertices(self) -> Vec<u32> {
        self.vertices
    }

    /// Sets every face corner's offset to the distance from its point to the corner's vertex
    /// in the point's face, from the input edge lengths (`face_edges` of the input faces).
    pub fn measure(&mut self, face_edges: &[[u32; 3]], edge_lengths: &[f64]) {
        for corner in &mut self.corners {
            if corner.point != VERTEX_POINT {
                let point = self.face_points[corner.point as usize];
                let lengths = face_lengths(face_edges, edge_lengths, point.face);
                corner.offset = corner_distance(point.barycentric, corner.slot, lengths).0;
            }
        }
    }

    /// Reverse of [`Columns::measure`]: adds `offsets_bar` (one per corner, in corner order)
    /// pushed through the offsets onto the input edge lengths.
    pub fn offsets_vjp(
        &self,
        face_edges: &[[u32; 3]],
        edge_lengths: &[f64],
        offsets_bar: &[f64],
        edge_lengths_bar: &mut [f64],
    ) {
        for (corner, &bar) in self.corners.iter().zip(offsets_bar) {
            if corner.point == VERTEX_POINT || bar == 0.0 {
                continue;
            }
            let point = self.face_points[corner.point as usize];
            let lengths = face_lengths(face_edges, edge_lengths, point.face);
            let (_, gradient) = corner_distance(point.barycentric, corner.slot, lengths);
            let edges = face_edges[point.face as usize];
            for c in 0..3 {
                edge_lengths_bar[edges[c] as usize] += bar * gradient[c];
            }
        }
    }
}

/// Checks a face point's coordinates and returns them clamped at zero and divided by their sum.
fn normalized_barycentric(
    face: u32,
    barycentric: [f64; 3],
    num_faces: usize,
) -> Result<[f64; 3], HeatError> {
    if face as usize >= num_faces {
        return Err(HeatError::SourceFaceOutOfRange { face, num_faces });
    }
    if barycentric.iter().any(|b| !b.is_finite()) {
        return Err(HeatError::NonFiniteBarycentric { face, barycentric });
    }
    if barycentric.iter().any(|&b| b < -BARYCENTRIC_TOLERANCE) {
        return Err(HeatError::NegativeBarycentric { face, barycentric });
    }
    let sum: f64 = barycentric.iter().sum();
    if (sum - 1.0).abs() > BARYCENTRIC_TOLERANCE {
        return Err(HeatError::BarycentricSum { face, barycentric, sum });
    }
    let clamped = barycentric.map(|b| b.max(0.0));
    let total: f64 = clamped.iter().sum();
    Ok(clamped.map(|b| b / total))
}

/// The lengths of face `face`'s edges, `lengths[c]` opposite corner `c`.
fn face_lengths(face_edges: &[[u32; 3]], edge_lengths: &[f64], face: u32) -> [f64; 3] {
    face_edges[face as usize].map(|e| edge_lengths[e as usize])
}

/// Distance from the point with barycentric coordinates `b` to corner `slot` of a triangle
/// whose edge opposite corner `c` has length `lengths[c]`, and its gradient with respect to
/// `lengths`.
///
/// For a displacement `Δ = b − e_slot` (whose coordinates sum to zero),
/// `|Δ|² = −(ℓ₀² Δ₁Δ₂ + ℓ₁² Δ₂Δ₀ + ℓ₂² Δ₀Δ₁)` (Schindler and Chen, "Barycentric Coordinates in
/// Olympiad Geometry" (2012), §3.2; geometry-central's `baryDist`), and
/// `∂|Δ|/∂ℓ_c = −ℓ_c Δ_{c+1} Δ_{c+2} / |Δ|`. At the corner itself (`Δ = 0`) the distance is
/// `0` whatever the lengths, and so is its gradient.
fn corner_distance(b: [f64; 3], slot: u8, lengths: [f64; 3]) -> (f64, [f64; 3]) {
    let mut delta = b;
    delta[slot as usize] -= 1.0;
    let products = [delta[1] * delta[2], delta[2] * delta[0], delta[0] * delta[1]];
    let squared: f64 = -(0..3).map(|c| lengths[c] * lengths[c] * products[c]).sum::<f64>();
    // Rounding can leave a tiny negative square next to the corner.
    if squared <= 0.0 {
        return (0.0, [0.0; 3]);
    }
    let distance = squared.sqrt();
    let gradient = [0, 1, 2].map(|c| -lengths[c] * products[c] / distance);
    (distance, gradient)
}

/// The constant subtracted from `Φ` on one connected component that a column's points lie in:
/// `value = Σ w_j (Φ_{u_j} − d_j) / weight` over the column's corners `j` in `component`, with
/// `weight = Σ w_j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Shift {
    pub component: u32,
    pub value: f64,
    pub weight: f64,
}

/// The shifts of a column with these corners, sorted by component (one, component `0`, on a
/// connected mesh), where `phi(v)` is the column's `Φ` at vertex `v`.
///
/// A single vertex source gives `value = 1·(Φ_s − 0)/1 = Φ_s` exactly: the first term starts
/// the sums, so no rounding enters.
pub(crate) fn column_shifts(
    corners: &[Corner],
    components: Option<&[u32]>,
    phi: impl Fn(u32) -> f64,
) -> Vec<Shift> {
    let mut shifts: Vec<Shift> = Vec::with_capacity(1);
    for corner in corners {
        let component = components.map_or(0, |components| components[corner.vertex as usize]);
        let term = corner.weight * (phi(corner.vertex) - corner.offset);
        match shifts.iter_mut().find(|shift| shift.component == component) {
            Some(shift) => {
                shift.value += term;
                shift.weight += corner.weight;
            }
            None => shifts.push(Shift { component, value: term, weight: corner.weight }),
        }
    }
    for shift in &mut shifts {
        shift.value /= shift.weight;
    }
    shifts.sort_by_key(|shift| shift.component);
    shifts
}

/// The shift of `component` among `shifts` (sorted by component), if the column has one there.
pub(crate) fn shift_of(shifts: &[Shift], component: u32) -> Option<f64> {
    if let [only] = shifts {
        return (only.component == component).then_some(only.value);
    }
    shifts.binary_search_by_key(&component, |shift| shift.component).ok().map(|i| shifts[i].value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_distances_are_the_euclidean_distances_in_the_face() {
        // A 3-4-5 right triangle with corners (0,0), (4,0), (0,3): ℓ₀ = |x₁x₂| = 5,
        // ℓ₁ = |x₂x₀| = 3, ℓ₂ = |x₀x₁| = 4.
        let corners = [[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]];
        let lengths = [5.0, 3.0, 4.0];
        let b = [0.2, 0.5, 0.3];
        let point = [0, 1].map(|k| (0..3).map(|i| b[i] * corners[i][k]).sum::<f64>());
        for slot in 0..3u8 {
            let exact = ((point[0] - corners[slot as usize][0]).powi(2)
                + (point[1] - corners[slot as usize][1]).powi(2))
            .sqrt();
            let (distance, gradient) = corner_distance(b, slot, lengths);
            assert!((distance - exact).abs() < 1e-12, "{slot}: {distance} vs {exact}");
            for c in 0..3 {
                let step = 1e-6;
                let (mut plus, mut minus) = (lengths, lengths);
                plus[c] += step;
                minus[c] -= step;
                let fd = (corner_distance(b, slot, plus).0 - corner_distance(b, slot, minus).0)
                    / (2.0 * step);
                assert!((fd - gradient[c]).abs() < 1e-8, "{slot} {c}: {fd} vs {}", gradient[c]);
            }
        }
        assert_eq!(corner_distance([0.0, 1.0, 0.0], 1, lengths), (0.0, [0.0; 3]));
    }

    #[test]
    fn barycentric_coordinates_are_checked_then_normalized() {
        let check = |b| normalized_barycentric(3, b, 4);
        assert_eq!(check([1.0, 0.0, 0.0]), Ok([1.0, 0.0, 0.0]));
        let nearly = check([0.5, 0.5 + 4e-7, -2e-7]).unwrap();
        assert!(nearly[2] == 0.0 && (nearly.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert_eq!(
            normalized_barycentric(4, [1.0, 0.0, 0.0], 4),
            Err(HeatError::SourceFaceOutOfRange { face: 4, num_faces: 4 })
        );
        let nan = [0.5, f64::NAN, 0.5];
        assert!(matches!(check(nan), Err(HeatError::NonFiniteBarycentric { face: 3, .. })));
        assert_eq!(
            check([1.1, -0.1, 0.0]),
            Err(HeatError::NegativeBarycentric { face: 3, barycentric: [1.1, -0.1, 0.0] })
        );
        assert_eq!(
            check([0.5, 0.5, 0.5]),
            Err(HeatError::BarycentricSum { face: 3, barycentric: [0.5, 0.5, 0.5], sum: 1.5 })
        );
    }

    #[test]
    fn a_vertex_source_is_shifted_by_its_own_value_exactly() {
        let columns = Columns::from_sources(&Sources::Vertices(vec![2]), 4).unwrap();
        let phi = |v: u32| 0.1 * v as f64 + 1.0 / 3.0;
        let shifts = column_shifts(columns.column(0), None, phi);
        assert_eq!(shifts, vec![Shift { component: 0, value: phi(2), weight: 1.0 }]);
    }

    #[test]
    fn a_point_at_a_vertex_is_that_vertex_column() {
        let faces = [[0, 1, 2], [2, 1, 3]];
        let at_vertex = [SurfacePoint::Face { face: 1, barycentric: [1.0, 0.0, 0.0] }];
        let mut points = Columns::from_point_sets(&[at_vertex], 4, &faces).unwrap();
        points.measure(&[[0, 1, 2], [3, 4, 1]], &[1.0, 1.2, 0.9, 1.1, 1.3]);
        let vertex = Columns::from_sources(&Sources::Vertices(vec![2]), 4).unwrap();
        assert_eq!(points.column(0).len(), 1);
        let (p, v) = (points.column(0)[0], vertex.column(0)[0]);
        assert_eq!((p.vertex, p.weight, p.offset), (v.vertex, v.weight, v.offset));
    }

    #[test]
    fn shifts_are_grouped_by_component() {
        let faces = [[0, 1, 2], [3, 4, 5]];
        let set = [SurfacePoint::Vertex(0), SurfacePoint::Vertex(4), SurfacePoint::Vertex(1)];
        let columns = Columns::from_point_sets(&[set], 6, &faces).unwrap();
        let components = [0, 0, 0, 1, 1, 1];
        let shifts = column_shifts(columns.column(0), Some(&components), |v| v as f64);
        assert_eq!(shifts.len(), 2);
        assert_eq!((shifts[0].component, shifts[0].value, shifts[0].weight), (0, 0.5, 2.0));
        assert_eq!((shifts[1].component, shifts[1].value, shifts[1].weight), (1, 4.0, 1.0));
        assert_eq!(shift_of(&shifts, 1), Some(4.0));
        assert_eq!(shift_of(&shifts[..1], 1), None);
        assert_eq!(
            Columns::from_point_sets(&[&set[..], &[]], 6, &faces),
            Err(HeatError::EmptySourceSet { set: 1 })
        );
        assert_eq!(
            Columns::from_point_sets(&[[SurfacePoint::Vertex(6)]], 6, &faces),
            Err(HeatError::SourceOutOfRange { source_vertex: 6, num_vertices: 6 })
        );
    }
}
