//! The error type of the decimator: everything that can be wrong with user data or options.

use thiserror::Error;

/// Why a mesh (or a collection) could not be decimated.
///
/// Every variant names the offending face, vertex, edge or shape so that the message points at
/// the data. Indices are those of the input.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DecimateError {
    /// The mesh has no faces (or no vertices): there is nothing to decimate.
    #[error("the mesh is empty ({num_vertices} vertices, {num_faces} faces)")]
    EmptyMesh {
        /// Number of vertices of the input.
        num_vertices: usize,
        /// Number of faces of the input.
        num_faces: usize,
    },
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {vertex}, but the mesh has {num_vertices} vertices")]
    VertexOutOfRange {
        /// The face.
        face: usize,
        /// The out-of-range vertex index.
        vertex: u32,
        /// Number of vertices of the input.
        num_vertices: usize,
    },
    /// A face uses the same vertex twice.
    #[error("face {face} has a repeated vertex ({vertex})")]
    RepeatedVertex {
        /// The face.
        face: usize,
        /// The repeated vertex.
        vertex: u32,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} of shape {shape} has a non-finite coordinate")]
    NonFinitePosition {
        /// The shape (always 0 for a single mesh).
        shape: usize,
        /// The vertex.
        vertex: usize,
    },
    /// An edge is shared by more than two faces.
    #[error("edge ({}, {}) is shared by more than two faces (non-manifold edge)", .vertices[0], .vertices[1])]
    NonManifoldEdge {
        /// The two vertices of the edge.
        vertices: [u32; 2],
    },
    /// Two faces traverse an edge in the same direction: the faces are not consistently oriented.
    #[error("edge ({}, {}) is traversed in the same direction by two faces (inconsistent orientation)", .vertices[0], .vertices[1])]
    InconsistentOrientation {
        /// The two vertices of the edge, in the direction both faces use.
        vertices: [u32; 2],
    },
    /// The faces around a vertex form more than one fan (a "bow-tie" vertex).
    #[error("vertex {vertex} is non-manifold (its faces form more than one fan)")]
    NonManifoldVertex {
        /// The vertex.
        vertex: u32,
    },
    /// A vertex is used by no face; it would silently count towards the target.
    #[error("vertex {vertex} is not used by any face")]
    UnreferencedVertex {
        /// The vertex.
        vertex: u32,
    },
    /// A collection was given no shape.
    #[error("the collection has no shapes")]
    NoShapes,
    /// A shape of a collection has a different number of vertices than the first shape.
    #[error("shape {shape} has {found} vertices, but shape 0 has {expected}")]
    ShapeSizeMismatch {
        /// The shape.
        shape: usize,
        /// Vertex count of shape 0.
        expected: usize,
        /// Vertex count of this shape.
        found: usize,
    },
    /// The options are inconsistent (the message says which field and why).
    #[error("invalid decimation options: {reason}")]
    InvalidOptions {
        /// What is wrong.
        reason: String,
    },
    /// The target vertex count is larger than the mesh.
    #[error("target of {target} vertices exceeds the {num_vertices} vertices of the input")]
    TargetAboveInput {
        /// The requested vertex count.
        target: usize,
        /// Number of vertices of the input.
        num_vertices: usize,
    },
    /// No further edge collapse keeps the mesh a manifold of the same topology with unflipped
    /// faces (for example a tetrahedron cannot lose a vertex).
    #[error(
        "cannot reach {target} vertices: stopped at {reached}, no remaining edge collapse keeps \
         the mesh a manifold of the same topology without flipping a face"
    )]
    TargetUnreachable {
        /// The requested vertex count.
        target: usize,
        /// The vertex count reached.
        reached: usize,
    },
}
