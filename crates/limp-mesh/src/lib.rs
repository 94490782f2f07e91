//! Triangle meshes for geometry processing: the [`TriMesh`] type shared by the limp-rs crates,
//! OBJ / PLY / OFF reading and writing, validation with precise errors, and topology queries.
//!
//! Principal items:
//! - [`TriMesh`]: positions `Vec<[f64; 3]>` and faces `Vec<[u32; 3]>` (counter-clockwise seen
//!   from outside), with slice views ([`TriMesh::positions`], [`TriMesh::faces`],
//!   [`TriMesh::positions_flat`]) for the crates that take plain slices.
//! - [`read_mesh`] / [`write_mesh`] (format by extension), [`read_mesh_checked`] (read, then
//!   validate or repair, errors naming the file), stream and byte variants
//!   ([`read_mesh_from_reader`], [`read_mesh_from_bytes`]), [`write_ply`] with a
//!   [`PlyEncoding`] and per-vertex colors ([`write_ply_with_colors`]). Writers to a path are
//!   all or nothing: [`write_atomic`] writes a temporary file beside the target, syncs it and
//!   renames it over, so a failed write leaves an existing file as it was.
//! - [`TriMesh::validate`] (strict), [`TriMesh::validate_with`] and [`TriMesh::repair`] under
//!   [`ValidationOptions`], one [`Policy`] per defect; errors are [`MeshError`], naming the
//!   file and line (or byte offset and element), face, edge or vertex.
//! - Topology ([`MeshEdges`], [`TriMesh::boundary_loops`], [`TriMesh::connected_components`],
//!   [`TriMesh::euler_characteristic`], [`TriMesh::genus`], [`TriMesh::vertex_one_rings`]) and
//!   measures ([`TriMesh::bounding_box`], [`TriMesh::diameter_estimate`],
//!   [`TriMesh::mean_edge_length`]).
//! - [`generators`]: tetrahedron, octahedron, icosphere, UV torus, grid.
//!
//! ```
//! use limp_mesh::{MeshFormat, TriMesh, read_mesh_from_bytes, write_mesh_to_writer};
//!
//! // A tetrahedron, written as OFF and read back.
//! let mesh = TriMesh::new(
//!     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
//!     vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
//! );
//! mesh.validate()?;
//! let mut file = Vec::new();
//! write_mesh_to_writer(&mut file, &mesh, MeshFormat::Off)?;
//! let back = read_mesh_from_bytes(&file, MeshFormat::Off)?;
//! assert_eq!(back, mesh);
//! assert_eq!(back.euler_characteristic(), 2);
//! assert_eq!(back.genus()?, 0);
//! assert!(back.boundary_loops()?.is_empty());
//! # Ok::<(), limp_mesh::MeshError>(())
//! ```
//!
//! # Current state / limitations
//! - OBJ: only `v` and `f` are read (texture coordinates, normals, groups, materials are
//!   ignored; `v` colors or weights are ignored, not divided by). The reader is our own, not
//!   `tobj`: `tobj` renumbers vertices by first use and drops unused ones, which breaks the
//!   vertex correspondence between shapes this project relies on (see `io/obj.rs`); a test
//!   checks both agree on the geometry of every face. OBJ declares no counts, so a file cut
//!   short can read as a smaller mesh (or a shorter last number) without an error.
//! - PLY: reads every scalar type and list type; per-vertex colors are read by
//!   [`read_ply_with_colors`], other properties are skipped. Writes doubles and `uchar` colors.
//!   No normals or texture coordinates. The body must hold exactly the declared elements
//!   (OFF likewise): trailing bytes, even a final newline after a binary body, are an error.
//! - Every reader refuses a file without vertices; a file with vertices and no faces (a point
//!   cloud) is read.
//! - OFF: 3-D only, text only (`4OFF`, `nOFF` and binary OFF are refused with an error).
//! - Polygons are triangulated as fans from their first corner; non-convex polygons can give
//!   overlapping or zero-area triangles, which [`TriMesh::validate`] reports.
//! - Readers load the whole file into memory first (one buffered read; then no per-vertex
//!   allocation); there is no streaming for files larger than memory.
//! - [`write_atomic`] (every writer to a path) needs to create a file in the target's folder,
//!   and the renamed file is a new one: other hard links keep the old content, and the owner
//!   becomes the writer (the permissions are copied). Devices such as `/dev/null` are written
//!   in place, without that guarantee.
//! - Non-manifold edges and vertices can be reported but not repaired; orientation repair
//!   turns closed components outwards, open ones agree with their lowest-numbered face.
#![deny(missing_docs)]

mod error;
pub mod generators;
mod io;
mod topology;
mod validate;
pub mod vector;

pub use error::{Location, MeshError};
pub use io::{
    ColoredMesh, MeshFormat, PlyEncoding, read_mesh, read_mesh_checked, read_mesh_from_bytes,
    read_mesh_from_reader, read_ply_with_colors, read_ply_with_colors_from_bytes, write_atomic,
    write_mesh, write_mesh_to_writer, write_ply, write_ply_to_writer, write_ply_with_colors,
};
pub use topology::{BoundingBox, Components, MeshEdges, VertexNeighbors};
pub use validate::{Policy, Repaired, ValidationOptions};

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

    /// Builds a mesh from its parts, checking what every consumer needs: indices in range and
    /// finite coordinates (the topological checks are [`TriMesh::validate`]).
    pub fn try_new(positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        let mesh = Self { positions, faces };
        validate::check_indices(&mesh)?;
        validate::check_finite(&mesh)?;
        Ok(mesh)
    }

    /// Vertex positions as a slice.
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// Faces as a slice.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// Positions as one flat slice `x0, y0, z0, x1, ...` (`3 #V` values, no copy).
    pub fn positions_flat(&self) -> &[f64] {
        self.positions.as_flattened()
    }

    /// Faces as one flat slice `a0, b0, c0, a1, ...` (`3 #F` values, no copy).
    pub fn faces_flat(&self) -> &[u32] {
        self.faces.as_flattened()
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

/// The README's example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
