//! One connectivity for a collection that `prepare` decimates: the faces the files share, or the
//! faces of one given file, with pinched (bow-tie) vertices split into one copy per fan.

use super::PrepareError;
use crate::{LoadOptions, check_correspondence, read_shape};
use limp_mesh::{Policy, TriMesh, ValidationOptions};
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The connectivity the collection is decimated with, and how its vertices relate to the
/// input's.
#[derive(Debug, Clone, PartialEq)]
pub struct Connectivity {
    /// `origins[i]`: the input vertex that vertex `i` is (`i` itself, or the vertex that a
    /// split copied).
    pub origins: Vec<u32>,
    /// The input vertices that were pinched and split (empty without
    /// [`PrepareOptions::split_pinched`](super::PrepareOptions::split_pinched)), increasing.
    pub pinched: Vec<u32>,
    /// The file whose faces every shape takes
    /// ([`PrepareOptions::faces_from`](super::PrepareOptions::faces_from)).
    pub faces_from: Option<PathBuf>,
    /// Vertex count of the input files.
    pub num_input_vertices: usize,
}

impl Connectivity {
    /// How many vertices the split added.
    pub fn num_copies(&self) -> usize {
        self.origins.len() - self.num_input_vertices
    }
}

/// `mesh.validate_with(options)`, the error naming `path`.
pub(super) fn validate(
    mesh: &TriMesh,
    options: &ValidationOptions,
    path: &Path,
) -> Result<(), PrepareError> {
    mesh.validate_with(options)
        .map_err(|error| PrepareError::InvalidMesh { error: error.in_file(path) })
}

/// Gives every shape one connectivity: the faces the files share (checked to be identical), or
/// those of `faces_from` (checked as a connectivity in that file, then on every shape), with
/// pinched vertices split when `split_pinched` (the copies take the positions of the vertex they
/// copy). Shapes whose faces were replaced or split are validated again, the error naming the
/// shape's file and the face.
pub(super) fn shared_connectivity(
    inputs: &[PathBuf],
    meshes: Vec<TriMesh>,
    faces_from: Option<&Path>,
    split_pinched: bool,
) -> Result<(Vec<TriMesh>, Connectivity), PrepareError> {
    let num_vertices = meshes[0].num_vertices();
    let faces = match faces_from {
        Some(file) => {
            let template = read_shape(file, false)?;
            // Its own positions do not matter; zero areas are looked for on every shape below.
            let mut options = ValidationOptions::strict();
            options.zero_area_faces = Policy::Allow;
            if split_pinched {
                options.non_manifold_vertices = Policy::Allow;
            }
            template
                .validate_with(&options)
                .map_err(|error| PrepareError::InvalidFacesFile { error: error.in_file(file) })?;
            for (path, mesh) in inputs.iter().zip(&meshes) {
                if mesh.num_vertices() != template.num_vertices() {
                    return Err(PrepareError::FacesFileVertexCount {
                        path: path.clone(),
                        found: mesh.num_vertices(),
                        faces_from: file.to_path_buf(),
                        expected: template.num_vertices(),
                    });
                }
            }
            template.faces
        }
        None => {
            let shared = LoadOptions { require_shared_faces: true, ..LoadOptions::default() };
            check_correspondence(inputs, &meshes, &shared)?;
            meshes[0].faces.clone()
        }
    };
    let mut connectivity = Connectivity {
        origins: (0..num_vertices as u32).collect(),
        pinched: Vec::new(),
        faces_from: faces_from.map(Path::to_path_buf),
        num_input_vertices: num_vertices,
    };
    let faces = if split_pinched {
        let split = split_pinched_vertices(num_vertices, &faces);
        connectivity.origins = split.origins;
        connectivity.pinched = split.pinched;
        split.faces
    } else {
        faces
    };
    let origins = &connectivity.origins;
    let meshes: Vec<TriMesh> = meshes
        .into_par_iter()
        .map(|mesh| {
            let positions = origins.iter().map(|&v| mesh.positions[v as usize]).collect();
            TriMesh::new(positions, faces.clone())
        })
        .collect();
    if faces_from.is_some() || split_pinched {
        let checked: Vec<Result<(), limp_mesh::MeshError>> = meshes
            .par_iter()
            .zip(inputs)
            .map(|(mesh, path)| {
                mesh.validate_with(&ValidationOptions::strict()).map_err(|e| e.in_file(path))
            })
            .collect();
        checked.into_iter().collect::<Result<(), _>>().map_err(|error| {
            PrepareError::InvalidReplacedFaces {
                faces_from: faces_from.map(Path::to_path_buf),
                error,
            }
        })?;
    }
    Ok((meshes, connectivity))
}

/// A connectivity with its pinched vertices split (see [`split_pinched_vertices`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SplitFaces {
    /// The faces, each pinched vertex replaced by its copy in every fan but the first.
    pub faces: Vec<[u32; 3]>,
    /// `origins[i]`: the input vertex that vertex `i` is; the first `num_vertices` are the
    /// input's own, the copies follow.
    pub origins: Vec<u32>,
    /// The input vertices that were split, increasing.
    pub pinched: Vec<u32>,
}

/// Splits every pinched vertex of `faces`: the faces around a vertex fall into fans (two faces
/// are in one fan when they share an edge at the vertex), the fan with the vertex's first face
/// keeps it, and every other fan gets a copy, numbered after the input's vertices in the order
/// of the fans' first faces. An edge of more than two faces joins no fans (validation reports
/// it afterwards).
pub fn split_pinched_vertices(num_vertices: usize, faces: &[[u32; 3]]) -> SplitFaces {
    // === Union-find over corners (3 f + k), each set's root its smallest corner
    let mut parent: Vec<usize> = (0..3 * faces.len()).collect();
    fn root(parent: &mut [usize], mut corner: usize) -> usize {
        while parent[corner] != corner {
            parent[corner] = parent[parent[corner]];
            corner = parent[corner];
        }
        corner
    }
    let mut edge_faces: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (f, face) in faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (face[k], face[(k + 1) % 3]);
            edge_faces.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    let corner_of = |f: usize, v: u32| {
        3 * f + faces[f].iter().position(|&x| x == v).expect("the edge's faces hold its ends")
    };
    for (&(a, b), around) in &edge_faces {
        if let &[f, g] = around.as_slice() {
            for v in [a, b] {
                let (x, y) =
                    (root(&mut parent, corner_of(f, v)), root(&mut parent, corner_of(g, v)));
                parent[x.max(y)] = x.min(y);
            }
        }
    }

    // === Every fan but a vertex's first takes a copy of the vertex
    let mut origins: Vec<u32> = (0..num_vertices as u32).collect();
    let mut first_fan = vec![usize::MAX; num_vertices];
    let mut copy_of_fan: HashMap<usize, u32> = HashMap::new();
    let mut split_faces = faces.to_vec();
    for c in 0..3 * faces.len() {
        let v = faces[c / 3][c % 3];
        let fan = root(&mut parent, c);
        let first = &mut first_fan[v as usize];
        if *first == usize::MAX {
            *first = fan;
        } else if *first != fan {
            let copy = *copy_of_fan.entry(fan).or_insert_with(|| {
                origins.push(v);
                (origins.len() - 1) as u32
            });
            split_faces[c / 3][c % 3] = copy;
        }
    }
    let mut pinched: Vec<u32> = origins[num_vertices..].to_vec();
    pinched.sort_unstable();
    pinched.dedup();
    SplitFaces { faces: split_faces, origins, pinched }
}

/// Reads every shape, the first failure in manifest order reported. Each file is validated as
/// training needs (strictly), except what the options replace: with `faces_from` its own faces
/// are ignored (only its parse can fail), with `split_pinched` pinched vertices are allowed
/// (they are split next).
pub(super) fn read_meshes(
    inputs: &[PathBuf],
    faces_from: bool,
    split_pinched: bool,
) -> Result<Vec<TriMesh>, PrepareError> {
    let read: Vec<Result<TriMesh, PrepareError>> = inputs
        .par_iter()
        .map(|path| {
            let mesh = read_shape(path, false).map_err(PrepareError::from)?;
            if !faces_from {
                let mut options = ValidationOptions::strict();
                if split_pinched {
                    options.non_manifold_vertices = Policy::Allow;
                }
                validate(&mesh, &options, path)?;
            }
            Ok(mesh)
        })
        .collect();
    read.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bow_tie_vertex_is_split_into_one_copy_per_fan() {
        // Two triangles touching at vertex 0, and two fans of two faces at vertex 2 (a closed
        // manifold fan would be left alone: see the octahedron).
        let bow_tie = [[0, 1, 2], [0, 3, 4]];
        let split = split_pinched_vertices(5, &bow_tie);
        assert_eq!(split.faces, vec![[0, 1, 2], [5, 3, 4]]);
        assert_eq!(split.origins, vec![0, 1, 2, 3, 4, 0]);
        assert_eq!(split.pinched, vec![0]);
        let fans = [[2, 0, 1], [2, 1, 3], [2, 4, 5], [2, 5, 6], [0, 7, 1]];
        let split = split_pinched_vertices(8, &fans);
        assert_eq!(split.faces, vec![[2, 0, 1], [2, 1, 3], [8, 4, 5], [8, 5, 6], [0, 7, 1]]);
        assert_eq!((split.origins[8], split.pinched.as_slice()), (2, &[2][..]));
        let octahedron = limp_mesh::generators::octahedron();
        let split = split_pinched_vertices(6, &octahedron.faces);
        assert_eq!((split.faces, split.origins.len()), (octahedron.faces, 6));
    }
}
