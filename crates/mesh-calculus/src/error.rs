//! The error type of this crate: what can be wrong with user-supplied faces, positions or lengths.

use thiserror::Error;

/// Everything that can be wrong with the faces, positions or edge lengths a caller passes in.
///
/// Each variant names the offending face, edge or vertex so that the caller can point at it.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CalculusError {
    /// A face refers to a vertex index `>= num_vertices`.
    #[error("face {face} refers to vertex {vertex}, but there are only {num_vertices} vertices")]
    VertexOutOfRange {
        /// The face index.
        face: usize,
        /// The out-of-range vertex index.
        vertex: u32,
        /// The number of vertices the caller declared.
        num_vertices: usize,
    },
    /// A face lists the same vertex twice (only a Δ-complex may do that, and then edges are not
    /// determined by their endpoints).
    #[error("face {face} has a repeated vertex")]
    RepeatedVertex {
        /// The face index.
        face: usize,
    },
    /// More than two faces share the edge `[a, b]`.
    #[error("edge [{}, {}] is shared by more than two faces (face {face} is the third)", edge[0], edge[1])]
    NonManifoldEdge {
        /// The edge's endpoints, smaller index first.
        edge: [u32; 2],
        /// The third face found on this edge.
        face: usize,
    },
    /// The two faces of an edge traverse it in the same direction.
    #[error("the two faces of edge [{}, {}] are oriented inconsistently", edge[0], edge[1])]
    InconsistentOrientation {
        /// The edge's endpoints, smaller index first.
        edge: [u32; 2],
    },
    /// A position has a NaN or infinite coordinate.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinitePosition {
        /// The vertex index.
        vertex: usize,
    },
    /// An edge length is NaN, infinite, zero or negative.
    #[error("edge {edge} has length {length}, which is not finite and positive")]
    InvalidEdgeLength {
        /// The edge index.
        edge: usize,
        /// The offending value.
        length: f64,
    },
    /// The three lengths of a face violate the strict triangle inequality, or its area is zero.
    #[error("face {face} is degenerate: its edge lengths do not form a triangle of positive area")]
    DegenerateFace {
        /// The face index.
        face: usize,
    },
    /// The number of edge lengths does not match the number of edges.
    #[error("expected {expected} edge lengths, got {found}")]
    EdgeCountMismatch {
        /// The number of edges of the topology.
        expected: usize,
        /// The number of lengths supplied.
        found: usize,
    },
    /// The number of faces does not match the topology they are supposed to describe.
    #[error("expected {expected} faces, got {found}")]
    FaceCountMismatch {
        /// The number of faces of the topology.
        expected: usize,
        /// The number of faces supplied.
        found: usize,
    },
    /// The intrinsic Delaunay flip loop hit its flip bound before every edge was Delaunay.
    #[error("intrinsic Delaunay flipping did not finish within {max_flips} flips")]
    FlipLimitExceeded {
        /// The bound that was hit.
        max_flips: usize,
    },
}
