//! Triangle meshes: the [`TriMesh`] type shared by the limp-rs crates.
#![deny(missing_docs)]

/// A triangle mesh: vertex positions and faces as triples of vertex indices.
///
/// Faces are oriented counter-clockwise seen from outside. Geometry crates take the two
/// fields as plain slices ([`TriMesh::positions`], [`TriMesh::faces`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions, `#V` entries.
    pub positions: Vec<[f64; 3]>,
    /// Faces, `#F` entries, each three indices into `positions`.
    pub faces: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Builds a mesh from its parts without validating them.
    pub fn new(positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Self {
        Self { positions, faces }
    }

    /// Vertex positions as a slice.
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// Faces as a slice.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// Number of vertices `#V`.
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of faces `#F`.
    pub fn num_faces(&self) -> usize {
        self.faces.len()
    }
}
