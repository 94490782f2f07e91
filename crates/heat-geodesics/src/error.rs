//! The error type of this crate: what can be wrong with the mesh, the options or the numbers.

use crate::cholesky::FactorizationError;
use mesh_calculus::CalculusError;

/// Which of the two systems of the heat method a factorization failure is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum HeatSystem {
    /// `H = M + tS`, the heat step.
    Heat,
    /// `H = M + tS` restricted to the interior vertices, the Dirichlet heat step of
    /// [`crate::Boundary::Averaged`].
    DirichletHeat,
    /// `P = S + R`, the Poisson step (`R` the [`crate::PoissonShift`]).
    Poisson,
}

/// Everything that can go wrong computing heat geodesics or their gradient.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HeatError {
    /// The mesh has no face or no vertex.
    #[error("the mesh is empty ({num_vertices} vertices, {num_faces} faces)")]
    EmptyMesh {
        /// Number of vertices.
        num_vertices: usize,
        /// Number of faces.
        num_faces: usize,
    },
    /// An array of positions whose shape is not `n × 3` (one row of three coordinates per
    /// vertex).
    #[error(
        "the positions are a {rows} × {columns} array; they must be n × 3, one row per vertex{}",
        if *rows == 3 { " (for a 3 × n array, one column per vertex, pass its transpose)" } else { "" }
    )]
    PositionsShape {
        /// Rows of the array.
        rows: usize,
        /// Columns of the array.
        columns: usize,
    },
    /// A vertex belongs to no face: its heat and Poisson rows would be zero.
    #[error("vertex {vertex} belongs to no face")]
    UnreferencedVertex {
        /// The vertex index.
        vertex: usize,
    },
    /// A face's edge lengths do not form a triangle of positive area.
    #[error("face {face} is degenerate (zero area or lengths that break the triangle inequality)")]
    DegenerateFace {
        /// The face index (of the input faces).
        face: usize,
    },
    /// A face list that is not a manifold triangle mesh (or refers to missing vertices).
    #[error("non-manifold or invalid connectivity: {0}")]
    NonManifold(CalculusError),
    /// Two neighbouring faces traverse their shared edge in the same direction.
    #[error(
        "faces {} and {} share edge ({}, {}) in the same direction: the mesh is not consistently \
         oriented; reorient it so that every interior edge is traversed once each way (for \
         example with limp-mesh's `TriMesh::repair` and `orientation: Policy::Repair`; the \
         distances do not depend on the orientation, and a non-orientable surface is not \
         supported)",
        faces[0], faces[1], edge[0], edge[1]
    )]
    InconsistentOrientation {
        /// The two faces (input indices, smaller first).
        faces: [usize; 2],
        /// The edge as both faces traverse it, `(from, to)`.
        edge: [u32; 2],
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinitePosition {
        /// The vertex index.
        vertex: usize,
    },
    /// An option is out of its domain.
    #[error("invalid option `{name}`: {reason}")]
    InvalidOption {
        /// The option's field name.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A source index is not a vertex of the mesh.
    #[error("source {source_vertex} is out of range ({num_vertices} vertices)")]
    SourceOutOfRange {
        /// The offending source.
        source_vertex: u32,
        /// Number of vertices.
        num_vertices: usize,
    },
    /// A source point's face is not a face of the mesh.
    #[error("source point on face {face}: the face is out of range ({num_faces} faces)")]
    SourceFaceOutOfRange {
        /// The offending face index.
        face: u32,
        /// Number of faces.
        num_faces: usize,
    },
    /// A source point's barycentric coordinates are not all finite.
    #[error("source point on face {face}: barycentric coordinates {barycentric:?} are not finite")]
    NonFiniteBarycentric {
        /// The point's face.
        face: u32,
        /// Its coordinates, as given.
        barycentric: [f64; 3],
    },
    /// A source point's barycentric coordinate is negative beyond
    /// [`crate::BARYCENTRIC_TOLERANCE`]: the point lies outside its face.
    #[error(
        "source point on face {face}: barycentric coordinates {barycentric:?} have a negative \
         entry (the point lies outside its face)"
    )]
    NegativeBarycentric {
        /// The point's face.
        face: u32,
        /// Its coordinates, as given.
        barycentric: [f64; 3],
    },
    /// A source point's barycentric coordinates do not sum to one (within
    /// [`crate::BARYCENTRIC_TOLERANCE`]).
    #[error(
        "source point on face {face}: barycentric coordinates {barycentric:?} sum to {sum}, not 1"
    )]
    BarycentricSum {
        /// The point's face.
        face: u32,
        /// Its coordinates, as given.
        barycentric: [f64; 3],
        /// Their sum.
        sum: f64,
    },
    /// A set of source points is empty: the distance to the nearest of no points is undefined.
    #[error("source set {set} is empty: a distance needs at least one source point")]
    EmptySourceSet {
        /// Index of the set among the sets handed in.
        set: usize,
    },
    /// Symmetrization needs one row per vertex, in vertex order.
    #[error("symmetrize needs Sources::All")]
    SymmetrizeNeedsAllSources,
    /// The positions do not match the solver's vertex count.
    #[error("expected {expected} positions, got {found}")]
    PositionCountMismatch {
        /// Vertices of the solver's mesh.
        expected: usize,
        /// Positions handed in.
        found: usize,
    },
    /// The gradient handed to a VJP does not have the shape of the distances.
    #[error("expected {expected} distance gradients, got {found}")]
    GradientShapeMismatch {
        /// `sources × vertices`.
        expected: usize,
        /// Values handed in.
        found: usize,
    },
    /// An incoming gradient value is NaN or infinite.
    #[error("incoming gradient value {index} is not finite")]
    NonFiniteGradient {
        /// Index into the flattened row-major gradient.
        index: usize,
    },
    /// [`crate::HeatGeodesicSolver::solve`] was called before a geometry was factored (or after
    /// the last factorization failed).
    #[error("no geometry is factored: call prefactor, distances or forward first")]
    NotPrefactored,
    /// The intrinsic Delaunay flips failed.
    #[error("intrinsic Delaunay triangulation failed: {0}")]
    IntrinsicDelaunay(CalculusError),
    /// A sparse factorization failed.
    #[error("factorization of the {system:?} matrix failed: {error}")]
    Factorization {
        /// Which system.
        system: HeatSystem,
        /// Why.
        error: FactorizationError,
    },
    /// The memory for the results could not be allocated: too many sources at once for the
    /// size of the mesh.
    #[error(
        "out of memory: {bytes} bytes for the {what} could not be allocated; ask for fewer \
         sources at a time (Sources::Vertices)"
    )]
    OutOfMemory {
        /// What was allocated (`"distances"`, `"kept panels"`).
        what: &'static str,
        /// Its size.
        bytes: u64,
    },
    /// A result came out NaN or infinite although the inputs were finite (the mesh is too
    /// degenerate for the chosen time step, or values overflowed).
    #[error("non-finite {quantity} at row {row}, column {column}")]
    NonFiniteResult {
        /// What was computed (`"distance"`, `"position gradient"`, ...).
        quantity: &'static str,
        /// Row (source index in the output, or vertex).
        row: usize,
        /// Column (vertex, or coordinate).
        column: usize,
    },
}

impl HeatError {
    /// Maps an error of mesh-calculus about the *input* connectivity or geometry.
    pub(crate) fn from_input(error: CalculusError) -> Self {
        match error {
            CalculusError::DegenerateFace { face } => HeatError::DegenerateFace { face },
            CalculusError::NonFinitePosition { vertex } => HeatError::NonFinitePosition { vertex },
            other => HeatError::NonManifold(other),
        }
    }
}
