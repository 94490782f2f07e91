//! Edge indexing of a triangle list: the unique undirected edges, each face's three edges and
//! each edge's (up to) two faces.

use crate::CalculusError;

/// Marks a missing face in [`EdgeTopology::edge_faces`] (the far side of a boundary edge).
pub const NO_FACE: u32 = u32::MAX;

/// The edges of a simplicial triangle mesh and their incidence with the faces.
///
/// Edges are identified by their two endpoints, so this describes a *simplicial* complex: every
/// face has three distinct vertices and no two edges join the same pair of vertices. (An intrinsic
/// triangulation after flips is a Δ-complex; [`crate::IntrinsicDelaunay`] keeps its own
/// incidence for that case.)
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EdgeTopology {
    /// Unique undirected edges `[a, b]` with `a < b`, sorted lexicographically.
    pub edges: Vec<[u32; 2]>,
    /// `face_edges[f][c]` = index of the edge opposite corner `c` of face `f`, i.e. the edge
    /// joining `faces[f][(c + 1) % 3]` and `faces[f][(c + 2) % 3]`.
    pub face_edges: Vec<[u32; 3]>,
    /// The (up to) two faces of each edge, the smaller face index first; [`NO_FACE`]
    /// (`u32::MAX`) in the second slot of a boundary edge.
    pub edge_faces: Vec<[u32; 2]>,
}

impl EdgeTopology {
    /// Indexes the edges of `faces`.
    ///
    /// # Errors
    /// [`CalculusError::VertexOutOfRange`] for an index `>= num_vertices`,
    /// [`CalculusError::RepeatedVertex`] for a face with a repeated vertex, and
    /// [`CalculusError::NonManifoldEdge`] for an edge shared by more than two faces.
    /// Orientation is not checked here (the operators of this crate do not need it, except
    /// [`crate::IntrinsicDelaunay`], which checks it).
    pub fn new(num_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, CalculusError> {
        check_faces(num_vertices, faces)?;
        for (f, face) in faces.iter().enumerate() {
            if face[0] == face[1] || face[1] == face[2] || face[2] == face[0] {
                return Err(CalculusError::RepeatedVertex { face: f });
            }
        }

        // === Sort the 3#F corner-opposite edges by their endpoint pair
        // Key = (smaller endpoint, larger endpoint, face); the half-edge index is 3f + c.
        let mut keyed: Vec<(u64, u32)> = Vec::with_capacity(3 * faces.len());
        for (f, face) in faces.iter().enumerate() {
            for c in 0..3 {
                let a = face[(c + 1) % 3];
                let b = face[(c + 2) % 3];
                let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
                keyed.push((key, (3 * f + c) as u32));
            }
        }
        keyed.sort_unstable();

        // === Group equal keys into edges
        let mut edges = Vec::with_capacity(keyed.len() / 2 + 1);
        let mut edge_faces: Vec<[u32; 2]> = Vec::with_capacity(keyed.len() / 2 + 1);
        let mut face_edges = vec![[0u32; 3]; faces.len()];
        let mut i = 0;
        while i < keyed.len() {
            let key = keyed[i].0;
            let edge = [(key >> 32) as u32, key as u32];
            let e = edges.len() as u32;
            let mut incident = [NO_FACE; 2];
            let mut count = 0;
            while i < keyed.len() && keyed[i].0 == key {
                let half = keyed[i].1 as usize;
                let (f, c) = (half / 3, half % 3);
                if count == 2 {
                    return Err(CalculusError::NonManifoldEdge { edge, face: f });
                }
                incident[count] = f as u32;
                count += 1;
                face_edges[f][c] = e;
                i += 1;
            }
            edges.push(edge);
            edge_faces.push(incident);
        }
        Ok(Self { edges, face_edges, edge_faces })
    }

    /// The number of edges.
    pub fn num_edges(&self) -> usize {
        self.edges.len()
    }

    /// Whether edge `e` has only one face.
    pub fn is_boundary_edge(&self, e: usize) -> bool {
        self.edge_faces[e][1] == NO_FACE
    }
}

/// Checks that every vertex index of `faces` is `< num_vertices`.
pub(crate) fn check_faces(num_vertices: usize, faces: &[[u32; 3]]) -> Result<(), CalculusError> {
    for (f, face) in faces.iter().enumerate() {
        for &v in face {
            if v as usize >= num_vertices {
                return Err(CalculusError::VertexOutOfRange { face: f, vertex: v, num_vertices });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles sharing the diagonal of a unit square: 5 edges, one interior.
    const SQUARE: [[u32; 3]; 2] = [[0, 1, 2], [0, 2, 3]];

    #[test]
    fn square_edges_are_sorted_and_incident() {
        let topology = EdgeTopology::new(4, &SQUARE).unwrap();
        assert_eq!(topology.edges, vec![[0, 1], [0, 2], [0, 3], [1, 2], [2, 3]]);
        // Face 0 = [0, 1, 2]: opposite corner 0 is [1, 2], corner 1 is [0, 2], corner 2 is [0, 1].
        assert_eq!(topology.face_edges[0], [3, 1, 0]);
        assert_eq!(topology.face_edges[1], [4, 2, 1]);
        assert_eq!(topology.edge_faces[1], [0, 1]);
        assert!(topology.is_boundary_edge(0));
        assert!(!topology.is_boundary_edge(1));
    }

    #[test]
    fn errors_name_the_offender() {
        assert_eq!(
            EdgeTopology::new(3, &SQUARE),
            Err(CalculusError::VertexOutOfRange { face: 1, vertex: 3, num_vertices: 3 })
        );
        assert_eq!(
            EdgeTopology::new(3, &[[0, 1, 1]]),
            Err(CalculusError::RepeatedVertex { face: 0 })
        );
        // Three triangles on the edge [0, 1] (a "book" with three pages).
        let book = [[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        assert_eq!(
            EdgeTopology::new(5, &book),
            Err(CalculusError::NonManifoldEdge { edge: [0, 1], face: 2 })
        );
    }
}
