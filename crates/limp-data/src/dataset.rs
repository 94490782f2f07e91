//! Loading a dataset directory: the manifest, every mesh, and the correspondence checks (same
//! vertex count everywhere, and the same faces when required).

use crate::cache::{TargetCache, TargetMatrix};
use crate::{DataError, DatasetManifest, Split};
use limp_mesh::TriMesh;
use std::path::{Path, PathBuf};

/// How strictly [`Dataset::load`] checks the shapes against each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoadOptions {
    /// Every shape must have exactly the faces of the first shape (default `true`). The
    /// vertex counts must always agree, since shapes are in vertex correspondence.
    pub require_shared_faces: bool,
    /// Run the strict checks of `limp-mesh` on every mesh (default `true`): finite
    /// coordinates, manifold and consistently oriented, no degenerate face, no unreferenced
    /// vertex.
    pub validate: bool,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self { require_shared_faces: true, validate: true }
    }
}

/// A loaded dataset: the manifest and one mesh per shape, in manifest order.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The dataset directory.
    pub root: PathBuf,
    /// The parsed `dataset.toml`.
    pub manifest: DatasetManifest,
    /// The meshes, `meshes[i]` for `manifest.shapes[i]`.
    pub meshes: Vec<TriMesh>,
}

impl Dataset {
    /// Reads `dir/dataset.toml` and every mesh it names, then checks correspondence.
    pub fn load(dir: impl AsRef<Path>, options: &LoadOptions) -> Result<Self, DataError> {
        let root = dir.as_ref().to_path_buf();
        let manifest = DatasetManifest::read(&root)?;
        let mut meshes = Vec::with_capacity(manifest.shapes.len());
        for shape in &manifest.shapes {
            meshes.push(crate::io::read_shape(&root.join(&shape.file), options.validate)?);
        }
        let paths: Vec<PathBuf> =
            manifest.shapes.iter().map(|shape| root.join(&shape.file)).collect();
        check_correspondence(&paths, &meshes, options)?;
        Ok(Self { root, manifest, meshes })
    }

    /// Number of shapes.
    pub fn len(&self) -> usize {
        self.meshes.len()
    }

    /// Whether the dataset has no shape (never true for a loaded dataset).
    pub fn is_empty(&self) -> bool {
        self.meshes.is_empty()
    }

    /// Number of vertices shared by every shape.
    pub fn num_vertices(&self) -> usize {
        self.meshes[0].num_vertices()
    }

    /// The full path of shape `index`'s mesh file.
    pub fn shape_path(&self, index: usize) -> PathBuf {
        self.root.join(&self.manifest.shapes[index].file)
    }

    /// Indices of the shapes of one split.
    pub fn indices_of(&self, split: Split) -> Vec<usize> {
        self.manifest.indices_of(split)
    }

    /// The target matrix of `metric` for every shape, read from `cache` or computed and stored
    /// there when missing or stale. A metric bound to a connectivity must be bound to the
    /// shapes' faces (they must share them).
    pub fn target_matrices(
        &self,
        metric: &dyn limp_losses::Metric,
        cache: &TargetCache,
    ) -> Result<Vec<TargetMatrix>, DataError> {
        (0..self.len())
            .map(|index| {
                let name = self.manifest.shapes[index].name();
                cache.load_or_compute(&name, &self.shape_path(index), &self.meshes[index], metric)
            })
            .collect()
    }

    /// The default cache of this dataset: `<root>/cache`, f32 payloads.
    pub fn default_cache(&self) -> TargetCache {
        TargetCache::new(self.root.join("cache"))
    }
}

/// Checks that all meshes have the vertex count of the first one, and its faces when required.
/// `paths[i]` names `meshes[i]` in the error.
pub fn check_correspondence(
    paths: &[PathBuf],
    meshes: &[TriMesh],
    options: &LoadOptions,
) -> Result<(), DataError> {
    assert_eq!(paths.len(), meshes.len(), "one path per mesh");
    let Some(reference) = meshes.first() else {
        return Ok(());
    };
    for (path, mesh) in paths.iter().zip(meshes).skip(1) {
        if mesh.num_vertices() != reference.num_vertices() {
            return Err(DataError::VertexCountMismatch {
                path: path.clone(),
                found: mesh.num_vertices(),
                reference: paths[0].clone(),
                expected: reference.num_vertices(),
            });
        }
        if options.require_shared_faces && mesh.num_faces() != reference.num_faces() {
            return Err(DataError::FaceCountMismatch {
                path: path.clone(),
                found: mesh.num_faces(),
                reference: paths[0].clone(),
                expected: reference.num_faces(),
            });
        }
        if options.require_shared_faces
            && let Some(face) = mesh.faces.iter().zip(&reference.faces).position(|(a, b)| a != b)
        {
            return Err(DataError::FacesMismatch {
                path: path.clone(),
                face,
                found: mesh.faces[face],
                reference: paths[0].clone(),
                expected: reference.faces[face],
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    use limp_mesh::generators::tetrahedron;

    #[test]
    fn correspondence_errors_name_the_offending_file() {
        let paths = vec![PathBuf::from("a.off"), PathBuf::from("b.off"), PathBuf::from("c.off")];
        let mut other_faces = tetrahedron();
        other_faces.faces[2] = [0, 2, 3];
        let meshes = vec![tetrahedron(), tetrahedron(), other_faces.clone()];
        let error = check_correspondence(&paths, &meshes, &LoadOptions::default()).unwrap_err();
        assert!(
            matches!(error, DataError::FacesMismatch { ref path, face: 2, .. } if path == Path::new("c.off"))
        );
        let relaxed = LoadOptions { require_shared_faces: false, ..LoadOptions::default() };
        assert!(check_correspondence(&paths, &meshes, &relaxed).is_ok());

        let mut extra_vertex = tetrahedron();
        extra_vertex.positions.push([1.0, 1.0, 1.0]);
        let meshes = vec![tetrahedron(), extra_vertex, tetrahedron()];
        let error = check_correspondence(&paths, &meshes, &relaxed).unwrap_err();
        assert!(matches!(
            error,
            DataError::VertexCountMismatch { ref path, found: 5, expected: 4, .. } if path == Path::new("b.off")
        ));
        assert!(error.to_string().contains("b.off") && error.to_string().contains("a.off"));
    }
}
