//! Reading and writing meshes: OBJ, PLY (ASCII and binary) and OFF, chosen by file extension.
//!
//! Every reader has three entry points: a path ([`read_mesh`]), any [`Read`]
//! ([`read_mesh_from_reader`]) and a byte slice ([`read_mesh_from_bytes`]); the last one is
//! what the others call, after reading the whole input into memory with one buffered read.
//! Parsing then allocates only the output vectors (and, for a PLY, a few per-element tables),
//! never per vertex.
//!
//! Readers check what a file alone can tell: syntax, indices in range, finite coordinates, at
//! least one vertex, and, where the format declares counts (OFF, PLY), that the body holds
//! exactly what the header declares: a body that ends early or goes on past the declared
//! elements is an error at the byte offset (binary) or line (text) where it happens. The
//! geometric and topological checks are [`TriMesh::validate`](crate::TriMesh::validate).
//! Files with vertices but no faces (point clouds) are read.
//! Faces with more than three corners are triangulated as a fan `(v0, v_i, v_{i+1})`; this is
//! exact for convex polygons, and validation reports the zero-area triangles a fan can make of
//! a non-convex one. Faces with fewer than three corners are an error.
//!
//! Writers print coordinates with Rust's shortest round-trip representation, so ASCII files
//! read back bitwise equal; they refuse meshes with out-of-range indices or non-finite
//! coordinates, which no reader would accept back. Writers to a path go through
//! [`write_atomic`]: a failed write leaves an existing file as it was.

mod atomic;
mod obj;
mod off;
mod ply;
mod text;

use std::fmt;
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::Path;

use crate::{MeshError, TriMesh};

pub use atomic::write_atomic;
pub use ply::PlyEncoding;

/// A mesh with optional per-vertex colors, as read by [`read_ply_with_colors`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ColoredMesh {
    /// The mesh.
    pub mesh: TriMesh,
    /// One color per vertex, when the file has them.
    pub colors: Option<Vec<[u8; 3]>>,
}

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum MeshFormat {
    /// Wavefront OBJ (`v` and `f` statements; everything else ignored).
    Obj,
    /// Stanford PLY, ASCII or binary of either byte order.
    Ply,
    /// Object File Format (`OFF`, also `COFF`/`NOFF`/`CNOFF`/`STOFF` headers).
    Off,
}

impl MeshFormat {
    /// The format named by a path's extension (case-insensitive), if any.
    pub fn from_path(path: impl AsRef<Path>) -> Option<Self> {
        let extension = path.as_ref().extension()?.to_str()?.to_ascii_lowercase();
        match extension.as_str() {
            "obj" => Some(MeshFormat::Obj),
            "ply" => Some(MeshFormat::Ply),
            "off" => Some(MeshFormat::Off),
            _ => None,
        }
    }

    /// The file extension of the format, lowercase and without the dot (`obj`, `ply`, `off`).
    pub fn extension(self) -> &'static str {
        match self {
            MeshFormat::Obj => "obj",
            MeshFormat::Ply => "ply",
            MeshFormat::Off => "off",
        }
    }

    fn of_path(path: &Path) -> Result<Self, MeshError> {
        Self::from_path(path).ok_or_else(|| MeshError::UnknownFormat { file: path.to_path_buf() })
    }
}

impl fmt::Display for MeshFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MeshFormat::Obj => "OBJ",
            MeshFormat::Ply => "PLY",
            MeshFormat::Off => "OFF",
        })
    }
}

/// Reads a mesh, choosing the format by the file extension (`.obj`, `.ply`, `.off`).
///
/// Errors name the file and the line (text) or byte offset and element (binary PLY).
pub fn read_mesh(path: impl AsRef<Path>) -> Result<TriMesh, MeshError> {
    let path = path.as_ref();
    let format = MeshFormat::of_path(path)?;
    let bytes = std::fs::read(path)
        .map_err(|error| MeshError::Io { file: Some(path.to_path_buf()), error })?;
    read_mesh_from_bytes(&bytes, format).map_err(|error| error.with_file(path))
}

/// Reads a mesh and validates it under `options`, applying the repairs they ask for; a
/// validation error names the file ([`MeshError::InFile`]).
///
/// `read_mesh_checked(path, &ValidationOptions::strict())` accepts exactly the meshes the
/// geometry crates assume; [`ValidationOptions::repair_all`](crate::ValidationOptions::repair_all)
/// cleans up common defects.
pub fn read_mesh_checked(
    path: impl AsRef<Path>,
    options: &crate::ValidationOptions,
) -> Result<crate::Repaired, MeshError> {
    let path = path.as_ref();
    let mesh = read_mesh(path)?;
    mesh.repair(options).map_err(|error| error.in_file(path))
}

/// Reads a mesh in the given format from any reader (read to its end with one buffered read).
pub fn read_mesh_from_reader(
    mut reader: impl Read,
    format: MeshFormat,
) -> Result<TriMesh, MeshError> {
    let mut bytes = Vec::new();
    reader.read_to_end(&mut bytes).map_err(|error| MeshError::Io { file: None, error })?;
    read_mesh_from_bytes(&bytes, format)
}

/// Reads a mesh in the given format from bytes in memory. Never panics, whatever the bytes.
pub fn read_mesh_from_bytes(bytes: &[u8], format: MeshFormat) -> Result<TriMesh, MeshError> {
    match format {
        MeshFormat::Obj => obj::read(bytes),
        MeshFormat::Ply => ply::read(bytes).map(|colored| colored.mesh),
        MeshFormat::Off => off::read(bytes),
    }
}

/// Reads a PLY file together with its per-vertex colors, when it has `red`, `green` and
/// `blue` vertex properties (any scalar type; integer values are clamped to `0..=255`,
/// floating-point ones are taken in `[0, 1]` and scaled).
pub fn read_ply_with_colors(path: impl AsRef<Path>) -> Result<ColoredMesh, MeshError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path)
        .map_err(|error| MeshError::Io { file: Some(path.to_path_buf()), error })?;
    ply::read(&bytes).map_err(|error| error.with_file(path))
}

/// Reads a PLY with its per-vertex colors from bytes in memory (see [`read_ply_with_colors`]).
pub fn read_ply_with_colors_from_bytes(bytes: &[u8]) -> Result<ColoredMesh, MeshError> {
    ply::read(bytes)
}

/// Writes a mesh, choosing the format by the file extension; PLY is written binary
/// little-endian (use [`write_ply`] for the other encodings).
pub fn write_mesh(path: impl AsRef<Path>, mesh: &TriMesh) -> Result<(), MeshError> {
    let path = path.as_ref();
    let format = MeshFormat::of_path(path)?;
    // Check before creating the file, so a refused mesh leaves an existing file untouched.
    check_writable(mesh).map_err(|error| error.in_file(path))?;
    write_to_file(path, |writer| write_mesh_to_writer(writer, mesh, format))
}

/// Writes a mesh in the given format to any writer; PLY is written binary little-endian.
pub fn write_mesh_to_writer(
    writer: impl Write,
    mesh: &TriMesh,
    format: MeshFormat,
) -> Result<(), MeshError> {
    match format {
        MeshFormat::Obj => obj::write(writer, mesh),
        MeshFormat::Ply => ply::write(writer, mesh, PlyEncoding::BinaryLittleEndian, None),
        MeshFormat::Off => off::write(writer, mesh),
    }
}

/// Writes a PLY in the given encoding, with per-vertex colors (`property uchar red/green/blue`)
/// when given (one per vertex).
pub fn write_ply(
    path: impl AsRef<Path>,
    mesh: &TriMesh,
    encoding: PlyEncoding,
    colors: Option<&[[u8; 3]]>,
) -> Result<(), MeshError> {
    let path = path.as_ref();
    ply::check(mesh, colors).map_err(|error| error.in_file(path))?;
    write_to_file(path, |writer| write_ply_to_writer(writer, mesh, encoding, colors))
}

/// Writes a PLY in the given encoding to any writer (see [`write_ply`]).
pub fn write_ply_to_writer(
    writer: impl Write,
    mesh: &TriMesh,
    encoding: PlyEncoding,
    colors: Option<&[[u8; 3]]>,
) -> Result<(), MeshError> {
    ply::write(writer, mesh, encoding, colors)
}

/// Writes a binary little-endian PLY with one color per vertex.
pub fn write_ply_with_colors(
    path: impl AsRef<Path>,
    mesh: &TriMesh,
    colors: &[[u8; 3]],
) -> Result<(), MeshError> {
    write_ply(path, mesh, PlyEncoding::BinaryLittleEndian, Some(colors))
}

/// Writes a mesh file all or nothing ([`write_atomic`]): a failed write leaves an existing file
/// as it was.
fn write_to_file(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), MeshError>,
) -> Result<(), MeshError> {
    atomic::write_atomic_with(
        path,
        |writer| write(writer).map_err(|error| error.with_file(path)),
        |error| MeshError::Io { file: Some(path.to_path_buf()), error },
    )
}

/// What every writer checks first: a file we write must be one our readers accept back, and
/// they refuse a file without vertices.
fn check_writable(mesh: &TriMesh) -> Result<(), MeshError> {
    if mesh.positions.is_empty() {
        return Err(MeshError::EmptyMesh { vertices: 0, faces: mesh.num_faces() });
    }
    crate::validate::check_indices(mesh)?;
    crate::validate::check_finite(mesh)
}

fn io_error(error: std::io::Error) -> MeshError {
    MeshError::Io { file: None, error }
}

fn parse_error(
    format: MeshFormat,
    location: crate::Location,
    reason: impl Into<String>,
) -> MeshError {
    MeshError::Parse { file: None, format, location, reason: reason.into() }
}

#[cfg(test)]
mod format_tests {
    use super::MeshFormat;

    #[test]
    fn a_format_is_named_by_its_own_extension() {
        for format in [MeshFormat::Obj, MeshFormat::Ply, MeshFormat::Off] {
            let file = format!("shape.{}", format.extension());
            assert_eq!(MeshFormat::from_path(&file), Some(format), "{file}");
            assert_eq!(format.extension(), format.to_string().to_ascii_lowercase());
        }
    }
}
