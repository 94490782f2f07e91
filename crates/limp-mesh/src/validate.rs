//! Validation of a mesh against the assumptions of the geometry crates, and repair on request.
//!
//! The checks run in this order, each assuming the ones before passed: empty mesh, indices in
//! range, finite coordinates, repeated vertex in a face, zero-area face, non-manifold edge,
//! non-manifold vertex, inconsistent orientation, unreferenced vertex. The first three are
//! always errors (nothing sensible can be made of such a mesh); each of the others follows a
//! [`Policy`] of [`ValidationOptions`].

use crate::topology::{MeshEdges, UnionFind};
use crate::vector::{cross, dot, norm, sub};
use crate::{MeshError, TriMesh};

/// What to do about one kind of defect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Policy {
    /// Report it as a [`MeshError`].
    Error,
    /// Accept it.
    Allow,
    /// Fix it in [`TriMesh::repair`] (see each option for what fixing means). Where no repair
    /// exists (non-manifold edges and vertices) `repair` reports an error as with
    /// [`Policy::Error`]. [`TriMesh::validate_with`], which never changes the mesh, also
    /// treats it as [`Policy::Error`].
    Repair,
}

/// Which defects [`TriMesh::validate_with`] reports and [`TriMesh::repair`] fixes.
///
/// The default is [`ValidationOptions::strict`]: every defect is an error.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ValidationOptions {
    /// Faces using a vertex twice. Repair: drop the face.
    pub repeated_vertices: Policy,
    /// Faces of (numerically) zero area, see `zero_area_tolerance`. Repair: drop the face.
    pub zero_area_faces: Policy,
    /// A face has zero area when twice its area over its longest edge squared (its height
    /// over its longest edge) is at most this. The default `1e-12` sits four orders of
    /// magnitude above the rounding error of an exactly degenerate face with coordinates of
    /// unit size (about `1e-16`), so such faces are caught even far from the origin, while
    /// real slivers keep a ratio many orders above it.
    pub zero_area_tolerance: f64,
    /// Edges shared by more than two faces. No repair exists.
    pub non_manifold_edges: Policy,
    /// Vertices whose faces form several fans. No repair exists.
    pub non_manifold_vertices: Policy,
    /// Neighbouring faces traversing their shared edge in the same direction. Repair: flip
    /// faces so that each component agrees with its lowest-numbered face, then flip closed
    /// components of negative signed volume so their normals point outwards; a
    /// non-orientable component is an error ([`MeshError::NonOrientable`]).
    pub orientation: Policy,
    /// Vertices used by no face. Repair: drop them (see [`Repaired::vertex_map`]).
    pub unreferenced_vertices: Policy,
}

impl ValidationOptions {
    /// Every defect is an error: what [`TriMesh::validate`] checks.
    pub fn strict() -> Self {
        Self {
            repeated_vertices: Policy::Error,
            zero_area_faces: Policy::Error,
            zero_area_tolerance: 1e-12,
            non_manifold_edges: Policy::Error,
            non_manifold_vertices: Policy::Error,
            orientation: Policy::Error,
            unreferenced_vertices: Policy::Error,
        }
    }

    /// Repairs every repairable defect; non-manifold edges and vertices stay errors.
    pub fn repair_all() -> Self {
        Self {
            repeated_vertices: Policy::Repair,
            zero_area_faces: Policy::Repair,
            orientation: Policy::Repair,
            unreferenced_vertices: Policy::Repair,
            ..Self::strict()
        }
    }
}

impl Default for ValidationOptions {
    fn default() -> Self {
        Self::strict()
    }
}

/// The result of [`TriMesh::repair`]: the repaired mesh and how it relates to the input.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Repaired {
    /// The repaired mesh.
    pub mesh: TriMesh,
    /// For each input vertex, its index in `mesh`, or `None` when it was dropped.
    pub vertex_map: Vec<Option<u32>>,
    /// For each face of `mesh`, the input face it came from.
    pub face_origins: Vec<u32>,
    /// Faces of `mesh` whose orientation was reversed (`[a, b, c]` became `[a, c, b]`).
    pub flipped_faces: Vec<u32>,
}

impl TriMesh {
    /// Checks every assumption of the geometry crates: non-empty, indices in range, finite
    /// coordinates, no repeated vertex in a face, no zero-area face, manifold edges and
    /// vertices, consistent orientation, no unreferenced vertex.
    ///
    /// ```
    /// use limp_mesh::{MeshError, TriMesh};
    /// let mut mesh = TriMesh::new(
    ///     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [5.0, 5.0, 5.0]],
    ///     vec![[0, 1, 2]],
    /// );
    /// assert!(matches!(mesh.validate(), Err(MeshError::UnreferencedVertex { vertex: 3, .. })));
    /// mesh.positions.pop();
    /// assert!(mesh.validate().is_ok());
    /// ```
    pub fn validate(&self) -> Result<(), MeshError> {
        self.validate_with(&ValidationOptions::strict())
    }

    /// Checks the mesh under the given options, without changing it: a defect is reported
    /// unless its policy is [`Policy::Allow`].
    pub fn validate_with(&self, options: &ValidationOptions) -> Result<(), MeshError> {
        let as_checks =
            |policy| if policy == Policy::Allow { Policy::Allow } else { Policy::Error };
        let checks = ValidationOptions {
            repeated_vertices: as_checks(options.repeated_vertices),
            zero_area_faces: as_checks(options.zero_area_faces),
            zero_area_tolerance: options.zero_area_tolerance,
            non_manifold_edges: as_checks(options.non_manifold_edges),
            non_manifold_vertices: as_checks(options.non_manifold_vertices),
            orientation: as_checks(options.orientation),
            unreferenced_vertices: as_checks(options.unreferenced_vertices),
        };
        self.repair(&checks).map(|_| ())
    }

    /// Validates under the given options, fixing the defects whose policy is
    /// [`Policy::Repair`], and returns the repaired mesh with the maps back to this one.
    ///
    /// ```
    /// use limp_mesh::{TriMesh, ValidationOptions};
    /// // Vertex 1 is unused and the second face is wound the other way.
    /// let mesh = TriMesh::new(
    ///     vec![[0.0, 0.0, 0.0], [9.0, 9.0, 9.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
    ///     vec![[0, 2, 3], [2, 3, 4]],
    /// );
    /// let repaired = mesh.repair(&ValidationOptions::repair_all()).unwrap();
    /// assert_eq!(repaired.vertex_map, vec![Some(0), None, Some(1), Some(2), Some(3)]);
    /// assert_eq!(repaired.mesh.faces, vec![[0, 1, 2], [1, 3, 2]]);
    /// assert!(repaired.mesh.validate().is_ok());
    /// ```
    pub fn repair(&self, options: &ValidationOptions) -> Result<Repaired, MeshError> {
        // === Structural checks: always errors
        check_not_empty(self)?;
        check_indices(self)?;
        check_finite(self)?;

        // === Per-face defects
        let mut faces = Vec::with_capacity(self.faces.len());
        let mut face_origins = Vec::with_capacity(self.faces.len());
        for (face, &vertices) in self.faces.iter().enumerate() {
            if let Some(vertex) = repeated_vertex(vertices) {
                match options.repeated_vertices {
                    Policy::Error => {
                        return Err(MeshError::RepeatedVertex { face, vertices, vertex });
                    }
                    Policy::Repair => continue,
                    Policy::Allow => {}
                }
            } else {
                let ratio = face_area_ratio(self.positions(), vertices);
                if ratio <= options.zero_area_tolerance {
                    match options.zero_area_faces {
                        Policy::Error => {
                            let tolerance = options.zero_area_tolerance;
                            return Err(MeshError::ZeroAreaFace {
                                face,
                                vertices,
                                ratio,
                                tolerance,
                            });
                        }
                        Policy::Repair => continue,
                        Policy::Allow => {}
                    }
                }
            }
            faces.push(vertices);
            face_origins.push(face as u32);
        }

        // === Manifoldness and orientation
        let edges = MeshEdges::new(&faces);
        if options.non_manifold_edges != Policy::Allow {
            check_manifold_edges(&edges, &face_origins)?;
        }
        if options.non_manifold_vertices != Policy::Allow {
            check_manifold_vertices(self.num_vertices(), &faces, &edges)?;
        }
        let mut flipped_faces = Vec::new();
        match options.orientation {
            Policy::Error => check_orientation(&faces, &edges, &face_origins)?,
            Policy::Repair => {
                flipped_faces = orient(self.positions(), &mut faces, &edges, &face_origins)?;
            }
            Policy::Allow => {}
        }

        // === Unreferenced vertices
        let mut referenced = vec![false; self.num_vertices()];
        for &vertex in faces.iter().flatten() {
            referenced[vertex as usize] = true;
        }
        let unreferenced = referenced.iter().filter(|&&used| !used).count();
        let mut positions = self.positions.clone();
        let mut vertex_map: Vec<Option<u32>> = (0..self.num_vertices() as u32).map(Some).collect();
        if unreferenced > 0 {
            match options.unreferenced_vertices {
                Policy::Error => {
                    let vertex = referenced.iter().position(|&used| !used).unwrap_or_default();
                    return Err(MeshError::UnreferencedVertex { vertex, count: unreferenced });
                }
                Policy::Repair => {
                    positions.clear();
                    let mut next = 0u32;
                    for (vertex, &used) in referenced.iter().enumerate() {
                        vertex_map[vertex] = used.then(|| {
                            positions.push(self.positions[vertex]);
                            next += 1;
                            next - 1
                        });
                    }
                    for index in faces.iter_mut().flatten() {
                        // Every vertex of a kept face is referenced, so it has a new index.
                        *index = vertex_map[*index as usize].unwrap_or(u32::MAX);
                    }
                }
                Policy::Allow => {}
            }
        }
        let mesh = TriMesh::new(positions, faces);
        check_not_empty(&mesh)?;
        Ok(Repaired { mesh, vertex_map, face_origins, flipped_faces })
    }
}

pub(crate) fn check_not_empty(mesh: &TriMesh) -> Result<(), MeshError> {
    if mesh.positions.is_empty() || mesh.faces.is_empty() {
        return Err(MeshError::EmptyMesh {
            vertices: mesh.num_vertices(),
            faces: mesh.num_faces(),
        });
    }
    Ok(())
}

pub(crate) fn check_indices(mesh: &TriMesh) -> Result<(), MeshError> {
    if mesh.num_vertices() > u32::MAX as usize {
        return Err(MeshError::TooManyVertices { count: mesh.num_vertices() });
    }
    for (face, vertices) in mesh.faces.iter().enumerate() {
        for (corner, &index) in vertices.iter().enumerate() {
            if index as usize >= mesh.num_vertices() {
                let vertices = mesh.num_vertices();
                return Err(MeshError::IndexOutOfRange {
                    face,
                    corner,
                    index: index.into(),
                    vertices,
                });
            }
        }
    }
    Ok(())
}

pub(crate) fn check_finite(mesh: &TriMesh) -> Result<(), MeshError> {
    for (vertex, position) in mesh.positions.iter().enumerate() {
        for (axis, &value) in position.iter().enumerate() {
            if !value.is_finite() {
                let axis = ['x', 'y', 'z'][axis];
                return Err(MeshError::NonFiniteCoordinate { vertex, axis, value });
            }
        }
    }
    Ok(())
}

fn repeated_vertex([a, b, c]: [u32; 3]) -> Option<u32> {
    if a == b || a == c {
        Some(a)
    } else if b == c {
        Some(b)
    } else {
        None
    }
}

/// Twice the area of a face over its longest edge squared; 0 when all corners coincide.
pub(crate) fn face_area_ratio(positions: &[[f64; 3]], [a, b, c]: [u32; 3]) -> f64 {
    let [p0, p1, p2] = [a, b, c].map(|vertex| positions[vertex as usize]);
    let edge1 = sub(p1, p0);
    let edge2 = sub(p2, p0);
    let edge3 = sub(p2, p1);
    let twice_area = norm(cross(edge1, edge2));
    let longest_squared = dot(edge1, edge1).max(dot(edge2, edge2)).max(dot(edge3, edge3));
    if longest_squared == 0.0 { 0.0 } else { twice_area / longest_squared }
}

fn check_manifold_edges(edges: &MeshEdges, face_origins: &[u32]) -> Result<(), MeshError> {
    for edge in 0..edges.num_edges() {
        let faces = edges.edge_faces(edge);
        if faces.len() > 2 {
            let original = |slot: usize| face_origins[faces[slot] as usize] as usize;
            return Err(MeshError::NonManifoldEdge {
                edge: edges.edges[edge],
                count: faces.len(),
                faces: [original(0), original(1), original(2)],
            });
        }
    }
    Ok(())
}

/// A vertex is manifold when its faces form one fan: connected through the edges at the vertex.
fn check_manifold_vertices(
    num_vertices: usize,
    faces: &[[u32; 3]],
    edges: &MeshEdges,
) -> Result<(), MeshError> {
    // Union the corners at the same vertex of two faces that share an edge at that vertex;
    // a vertex is then manifold when all its corners end in one set.
    let mut corners = UnionFind::new(3 * faces.len());
    for edge in 0..edges.num_edges() {
        let [a, b] = edges.edges[edge];
        let edge_faces = edges.edge_faces(edge);
        for pair in edge_faces.windows(2) {
            for vertex in [a, b] {
                let corner_of = |face: u32| {
                    let corner =
                        faces[face as usize].iter().position(|&v| v == vertex).unwrap_or(0);
                    3 * face as usize + corner
                };
                corners.union(corner_of(pair[0]), corner_of(pair[1]));
            }
        }
    }
    let mut first_root: Vec<u32> = vec![u32::MAX; num_vertices];
    let mut offender = None;
    for (corner, &vertex) in faces.iter().flatten().enumerate() {
        let root = corners.find(corner) as u32;
        let vertex = vertex as usize;
        if first_root[vertex] == u32::MAX {
            first_root[vertex] = root;
        } else if first_root[vertex] != root {
            offender = Some(vertex);
            break;
        }
    }
    if let Some(vertex) = offender {
        // Count the fans for the message.
        let mut roots: Vec<usize> = faces
            .iter()
            .flatten()
            .enumerate()
            .filter(|&(_, &v)| v as usize == vertex)
            .map(|(corner, _)| corners.find(corner))
            .collect();
        roots.sort_unstable();
        roots.dedup();
        return Err(MeshError::NonManifoldVertex { vertex: vertex as u32, fans: roots.len() });
    }
    Ok(())
}

/// The direction in which face `face` traverses edge `[a, b]`: true for `a → b`.
fn traverses_forward(face: [u32; 3], [a, b]: [u32; 2]) -> bool {
    (0..3).any(|corner| face[corner] == a && face[(corner + 1) % 3] == b)
}

fn check_orientation(
    faces: &[[u32; 3]],
    edges: &MeshEdges,
    face_origins: &[u32],
) -> Result<(), MeshError> {
    for edge in 0..edges.num_edges() {
        // A face that repeats a vertex can list an edge twice; it has no neighbour there.
        if let &[f, g] = edges.edge_faces(edge)
            && f != g
        {
            let direction = edges.edges[edge];
            let forward = traverses_forward(faces[f as usize], direction);
            if forward == traverses_forward(faces[g as usize], direction) {
                let [a, b] = direction;
                return Err(MeshError::InconsistentOrientation {
                    edge: if forward { [a, b] } else { [b, a] },
                    faces: [face_origins[f as usize] as usize, face_origins[g as usize] as usize],
                });
            }
        }
    }
    Ok(())
}

/// Makes orientation consistent by a breadth-first walk over the faces of each component
/// (through edges with exactly two faces), then turns closed components outwards.
fn orient(
    positions: &[[f64; 3]],
    faces: &mut [[u32; 3]],
    edges: &MeshEdges,
    face_origins: &[u32],
) -> Result<Vec<u32>, MeshError> {
    const UNSEEN: u8 = 2;
    let mut flip = vec![UNSEEN; faces.len()];
    let mut queue = std::collections::VecDeque::new();
    let mut flipped = Vec::new();
    for seed in 0..faces.len() {
        if flip[seed] != UNSEEN {
            continue;
        }
        flip[seed] = 0;
        queue.push_back(seed);
        let mut component = vec![seed];
        let mut closed = true;
        while let Some(face) = queue.pop_front() {
            for &edge in &edges.face_edges[face] {
                let edge = edge as usize;
                let neighbours = edges.edge_faces(edge);
                if neighbours.len() != 2 {
                    closed = false;
                    continue;
                }
                let other =
                    if neighbours[0] as usize == face { neighbours[1] } else { neighbours[0] }
                        as usize;
                if other == face {
                    // A face repeating a vertex lists the edge twice; it is not a neighbour.
                    continue;
                }
                let direction = edges.edges[edge];
                let face_forward = traverses_forward(faces[face], direction) != (flip[face] == 1);
                let other_forward_as_is = traverses_forward(faces[other], direction);
                // Consistent neighbours traverse the shared edge in opposite directions.
                let wanted = u8::from(other_forward_as_is == face_forward);
                if flip[other] == UNSEEN {
                    flip[other] = wanted;
                    component.push(other);
                    queue.push_back(other);
                } else if flip[other] != wanted {
                    return Err(MeshError::NonOrientable { face: face_origins[seed] as usize });
                }
            }
        }
        // A closed surface should enclose positive volume (outward normals); its signed volume
        // is the sum of the tetrahedra spanned by each face and the origin.
        if closed {
            let volume: f64 = component
                .iter()
                .map(|&face| {
                    let [a, b, c] = faces[face].map(|vertex| positions[vertex as usize]);
                    let sign = if flip[face] == 1 { -1.0 } else { 1.0 };
                    sign * dot(a, cross(b, c))
                })
                .sum();
            if volume < 0.0 {
                for &face in &component {
                    flip[face] ^= 1;
                }
            }
        }
    }
    for (face, vertices) in faces.iter_mut().enumerate() {
        if flip[face] == 1 {
            vertices.swap(1, 2);
            flipped.push(face as u32);
        }
    }
    Ok(flipped)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [[f64; 3]; 4] =
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];

    #[test]
    fn empty_mesh_is_an_error() {
        // Nothing downstream can work on a mesh without faces.
        assert!(matches!(TriMesh::default().validate(), Err(MeshError::EmptyMesh { .. })));
        let no_faces = TriMesh::new(SQUARE.to_vec(), vec![]);
        assert!(matches!(no_faces.validate(), Err(MeshError::EmptyMesh { vertices: 4, faces: 0 })));
    }

    #[test]
    fn index_out_of_range_is_an_error() {
        // Face 1 names vertex 4 of a four-vertex mesh.
        let mesh = TriMesh::new(SQUARE.to_vec(), vec![[0, 1, 2], [0, 2, 4]]);
        let error = mesh.validate().unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::IndexOutOfRange { face: 1, corner: 2, index: 4, vertices: 4 }
            ),
            "{error}"
        );
    }

    #[test]
    fn non_finite_coordinate_is_an_error() {
        // A NaN poisons every length and area it touches.
        let mut positions = SQUARE.to_vec();
        positions[3][1] = f64::NAN;
        let error = TriMesh::new(positions, vec![[0, 1, 2], [0, 2, 3]]).validate().unwrap_err();
        assert!(
            matches!(error, MeshError::NonFiniteCoordinate { vertex: 3, axis: 'y', .. }),
            "{error}"
        );
    }

    #[test]
    fn repeated_vertex_is_an_error_or_dropped() {
        // Face 1 uses vertex 2 twice: it is an edge, not a triangle.
        let mesh = TriMesh::new(SQUARE.to_vec(), vec![[0, 1, 2], [2, 3, 2], [0, 2, 3]]);
        let error = mesh.validate().unwrap_err();
        assert!(matches!(error, MeshError::RepeatedVertex { face: 1, vertex: 2, .. }), "{error}");
        let options = ValidationOptions { repeated_vertices: Policy::Repair, ..Default::default() };
        let repaired = mesh.repair(&options).unwrap();
        assert_eq!(repaired.mesh.faces, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(repaired.face_origins, vec![0, 2]);
    }

    #[test]
    fn zero_area_face_is_an_error_or_dropped() {
        // Vertex 4 lies on the segment from 0 to 1, so face [0, 4, 1] is flat.
        let mut positions = SQUARE.to_vec();
        positions.push([0.5, 0.0, 0.0]);
        let mesh = TriMesh::new(positions, vec![[0, 4, 1], [0, 1, 2], [0, 2, 3]]);
        let error = mesh.validate().unwrap_err();
        assert!(
            matches!(error, MeshError::ZeroAreaFace { face: 0, vertices: [0, 4, 1], .. }),
            "{error}"
        );
        let options = ValidationOptions {
            zero_area_faces: Policy::Repair,
            unreferenced_vertices: Policy::Repair,
            ..Default::default()
        };
        let repaired = mesh.repair(&options).unwrap();
        assert_eq!(repaired.mesh.num_faces(), 2);
        assert_eq!(repaired.vertex_map[4], None, "vertex 4 is then unused and dropped");
        // Allowed, the flat face keeps vertex 4 in use and the mesh passes.
        let allow = ValidationOptions { zero_area_faces: Policy::Allow, ..Default::default() };
        assert!(mesh.validate_with(&allow).is_ok());
    }

    #[test]
    fn non_manifold_edge_is_an_error() {
        // Three triangles hinge on edge 0-1 like pages of a book.
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mesh = TriMesh::new(positions, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
        let error = mesh.validate().unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::NonManifoldEdge { edge: [0, 1], count: 3, faces: [0, 1, 2] }
            ),
            "{error}"
        );
        let allow = ValidationOptions {
            non_manifold_edges: Policy::Allow,
            non_manifold_vertices: Policy::Allow,
            orientation: Policy::Allow,
            ..Default::default()
        };
        assert!(mesh.validate_with(&allow).is_ok());
    }

    #[test]
    fn non_manifold_vertex_is_an_error() {
        // Two triangles touch only at vertex 0 (a bow tie).
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [-1.0, -1.0, 0.0],
        ];
        let mesh = TriMesh::new(positions, vec![[0, 1, 2], [0, 3, 4]]);
        let error = mesh.validate().unwrap_err();
        assert!(matches!(error, MeshError::NonManifoldVertex { vertex: 0, fans: 2 }), "{error}");
    }

    #[test]
    fn inconsistent_orientation_is_an_error_or_flipped() {
        // Both faces run along edge 0 → 2, so one of them faces the other way.
        let mesh = TriMesh::new(SQUARE.to_vec(), vec![[0, 1, 2], [2, 0, 3]]);
        let error = mesh.validate().unwrap_err();
        assert!(
            matches!(error, MeshError::InconsistentOrientation { edge: [2, 0], faces: [0, 1] }),
            "{error}"
        );
        let options = ValidationOptions { orientation: Policy::Repair, ..Default::default() };
        let repaired = mesh.repair(&options).unwrap();
        assert_eq!(repaired.mesh.faces, vec![[0, 1, 2], [2, 3, 0]]);
        assert_eq!(repaired.flipped_faces, vec![1]);
        assert!(repaired.mesh.validate().is_ok());
    }

    #[test]
    fn closed_surfaces_are_turned_outwards() {
        // An inside-out tetrahedron is consistent, but repair makes its volume positive.
        let mut mesh = crate::generators::tetrahedron();
        for face in &mut mesh.faces {
            face.swap(1, 2);
        }
        let repaired = mesh.repair(&ValidationOptions::repair_all()).unwrap();
        assert_eq!(repaired.mesh, crate::generators::tetrahedron());
        assert_eq!(repaired.flipped_faces, vec![0, 1, 2, 3]);
    }

    #[test]
    fn a_mobius_strip_cannot_be_oriented() {
        // Six quads around a loop with a half twist: no consistent orientation exists.
        let segments = 6;
        let mut positions = Vec::new();
        for i in 0..segments {
            let angle = std::f64::consts::TAU * f64::from(i) / f64::from(segments);
            for side in [-0.3, 0.3] {
                let radius = 1.0 + side * (angle / 2.0).cos();
                positions.push([
                    radius * angle.cos(),
                    radius * angle.sin(),
                    side * (angle / 2.0).sin(),
                ]);
            }
        }
        let mut faces = Vec::new();
        for i in 0..segments {
            let (bottom, top) = (2 * i, 2 * i + 1);
            // Past the last segment the strip comes back to the first one upside down.
            let (next_bottom, next_top) =
                if i + 1 == segments { (1, 0) } else { (2 * i + 2, 2 * i + 3) };
            faces.push([bottom, next_bottom, next_top]);
            faces.push([bottom, next_top, top]);
        }
        let mesh = TriMesh::new(positions, faces);
        assert!(matches!(mesh.validate(), Err(MeshError::InconsistentOrientation { .. })));
        let error = mesh.repair(&ValidationOptions::repair_all()).unwrap_err();
        assert!(matches!(error, MeshError::NonOrientable { .. }), "{error}");
    }

    #[test]
    fn unreferenced_vertex_is_an_error_or_dropped_with_an_index_map() {
        // Vertex 1 is used by no face.
        let positions = vec![[0.0, 0.0, 0.0], [7.0, 7.0, 7.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let mesh = TriMesh::new(positions, vec![[0, 2, 3]]);
        let error = mesh.validate().unwrap_err();
        assert!(matches!(error, MeshError::UnreferencedVertex { vertex: 1, count: 1 }), "{error}");
        let options =
            ValidationOptions { unreferenced_vertices: Policy::Repair, ..Default::default() };
        let repaired = mesh.repair(&options).unwrap();
        assert_eq!(repaired.vertex_map, vec![Some(0), None, Some(1), Some(2)]);
        assert_eq!(repaired.mesh.faces, vec![[0, 1, 2]]);
        assert_eq!(repaired.mesh.positions[1], [1.0, 0.0, 0.0]);
    }

    #[test]
    fn repairs_that_leave_nothing_are_an_error() {
        // The only face is flat; dropping it leaves an empty mesh.
        let mesh = TriMesh::new(vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], vec![[0, 1, 2]]);
        let error = mesh.repair(&ValidationOptions::repair_all()).unwrap_err();
        assert!(matches!(error, MeshError::EmptyMesh { faces: 0, .. }), "{error}");
    }

    #[test]
    fn errors_from_files_name_the_file() {
        let error = TriMesh::default().validate().unwrap_err().in_file("shapes/cat.ply");
        assert!(error.to_string().starts_with("shapes/cat.ply: empty mesh"), "{error}");
        assert!(matches!(error.inner(), MeshError::EmptyMesh { .. }));
    }
}
