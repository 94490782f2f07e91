//! The collection at its output resolution (joint decimation or a copy) and the measures of the
//! decimation: triangle quality before and after, slivers, sampled Hausdorff distance, and the
//! pose and style change of the output.

use super::PrepareError;
use crate::ShapeEntry;
use crate::variation::{Variation, variation_of_entries};
use limp_decimate::metrics::{
    bounding_box_diagonal, hausdorff_distance, max_corner_angle_degrees, min_corner_angle_degrees,
    non_delaunay_edge_fraction, sliver_faces,
};
use limp_decimate::{DecimateOptions, decimate_collection};
use limp_mesh::TriMesh;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Samples per face of the Hausdorff estimate, besides every vertex. The removed input vertices
/// carry most of the distance; one sample inside each face adds where an output face cuts across
/// removed detail. More samples cost time in proportion and, on a 7 064-vertex family decimated
/// to 2 500, did not change the maximum.
const HAUSDORFF_SAMPLES_PER_FACE: usize = 1;

/// How the collection was brought to its vertex count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reduction {
    /// The vertex count asked for is at or above the input's: meshes copied as they are.
    Copied,
    /// One collapse sequence for the whole collection.
    Decimated {
        /// Largest collapse error over all shapes together (input units).
        error: f64,
        /// Edge collapses.
        num_collapses: usize,
        /// Delaunay edge flips.
        num_flips: usize,
        /// Relaxations of the quality guards.
        num_relaxations: usize,
        /// Edge flips that removed slivers (before and between the collapses).
        num_sliver_flips: usize,
    },
}

/// The collection at its output resolution.
#[derive(Debug, Clone)]
pub(super) struct Reduced {
    /// Shared output faces.
    pub faces: Vec<[u32; 3]>,
    /// Output positions of each shape, in manifest order.
    pub positions: Vec<Vec<[f64; 3]>>,
    /// Output vertex `i` is input vertex `kept_vertices[i]`.
    pub kept_vertices: Vec<u32>,
    pub how: Reduction,
}

/// Decimates `meshes` (sharing their faces) to `target_vertices` with one collapse sequence, or
/// copies them when they have no more vertices than that.
pub(super) fn reduce(meshes: &[TriMesh], target_vertices: usize) -> Result<Reduced, PrepareError> {
    let num_vertices = meshes[0].num_vertices();
    if target_vertices >= num_vertices {
        return Ok(Reduced {
            faces: meshes[0].faces.clone(),
            positions: meshes.iter().map(|mesh| mesh.positions.clone()).collect(),
            kept_vertices: (0..num_vertices as u32).collect(),
            how: Reduction::Copied,
        });
    }
    let shapes: Vec<&[[f64; 3]]> = meshes.iter().map(|mesh| mesh.positions()).collect();
    let out =
        decimate_collection(&shapes, &meshes[0].faces, &DecimateOptions::vertices(target_vertices))
            .map_err(|error| PrepareError::Decimate {
                num_shapes: meshes.len(),
                target_vertices,
                error,
            })?;
    Ok(Reduced {
        faces: out.faces,
        positions: out.positions,
        kept_vertices: out.kept_vertices,
        how: Reduction::Decimated {
            error: out.error,
            num_collapses: out.num_collapses,
            num_flips: out.num_flips,
            num_relaxations: out.num_relaxations,
            num_sliver_flips: out.num_sliver_flips,
        },
    })
}

/// Triangle quality of one mesh (or the worst over a collection).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TriangleQuality {
    /// Smallest corner angle, degrees.
    pub min_angle_degrees: f64,
    /// Largest corner angle, degrees.
    pub max_angle_degrees: f64,
    /// Share of the interior edges that are not locally Delaunay.
    #[serde(rename = "non_delaunay_edge_fraction")]
    pub non_delaunay_fraction: f64,
}

impl TriangleQuality {
    fn of(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Self {
        Self {
            min_angle_degrees: min_corner_angle_degrees(positions, faces),
            max_angle_degrees: max_corner_angle_degrees(positions, faces),
            non_delaunay_fraction: non_delaunay_edge_fraction(positions, faces),
        }
    }

    /// The worse of two, measure by measure.
    fn worst(self, other: Self) -> Self {
        Self {
            min_angle_degrees: self.min_angle_degrees.min(other.min_angle_degrees),
            max_angle_degrees: self.max_angle_degrees.max(other.max_angle_degrees),
            non_delaunay_fraction: self.non_delaunay_fraction.max(other.non_delaunay_fraction),
        }
    }
}

/// The decimation's quality, worst over the shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    /// Triangle quality of the input, worst shape.
    pub before: TriangleQuality,
    /// Triangle quality of the output, worst shape.
    pub after: TriangleQuality,
    /// Faces that are slivers on at least one shape (an angle beyond the decimator's sliver
    /// guards, [`sliver_thresholds`]), before and after.
    pub slivers: (usize, usize),
    /// Largest sampled Hausdorff distance between a shape and its decimation, as a fraction of
    /// that shape's bounding-box diagonal, and the shape (manifest index) where it is reached.
    pub hausdorff: (f64, usize),
    /// Pose and style change of the output shapes ([`crate::variation`]).
    pub variation: Variation,
}

/// The sliver thresholds of the decimation (degrees): smallest and largest angle.
pub fn sliver_thresholds() -> (f64, f64) {
    let options = DecimateOptions::vertices(0);
    (options.min_angle_degrees, options.max_angle_degrees)
}

/// Measures the reduction of `meshes` (the input, in manifest order) to `reduced`.
pub(super) fn measure(meshes: &[TriMesh], reduced: &Reduced, shapes: &[ShapeEntry]) -> Quality {
    let (min_angle, max_angle) = sliver_thresholds();
    type Slivers = Vec<usize>;
    let per_shape: Vec<(TriangleQuality, TriangleQuality, f64, Slivers, Slivers)> = meshes
        .par_iter()
        .zip(&reduced.positions)
        .map(|(mesh, positions)| {
            let before = TriangleQuality::of(&mesh.positions, &mesh.faces);
            let after = TriangleQuality::of(positions, &reduced.faces);
            let slivers_before = sliver_faces(&mesh.positions, &mesh.faces, min_angle, max_angle);
            let slivers_after = sliver_faces(positions, &reduced.faces, min_angle, max_angle);
            let hausdorff = match reduced.how {
                Reduction::Copied => 0.0,
                Reduction::Decimated { .. } => {
                    let distance = hausdorff_distance(
                        &mesh.positions,
                        &mesh.faces,
                        positions,
                        &reduced.faces,
                        HAUSDORFF_SAMPLES_PER_FACE,
                    );
                    distance / bounding_box_diagonal(&mesh.positions).max(f64::MIN_POSITIVE)
                }
            };
            (before, after, hausdorff, slivers_before, slivers_after)
        })
        .collect();
    let (mut before, mut after) = (per_shape[0].0, per_shape[0].1);
    let mut hausdorff = (0.0, 0);
    let mut sliver_before = vec![false; meshes[0].num_faces()];
    let mut sliver_after = vec![false; reduced.faces.len()];
    for (shape, (shape_before, shape_after, distance, slivers_before, slivers_after)) in
        per_shape.iter().enumerate()
    {
        before = before.worst(*shape_before);
        after = after.worst(*shape_after);
        if *distance > hausdorff.0 {
            hausdorff = (*distance, shape);
        }
        slivers_before.iter().for_each(|&f| sliver_before[f] = true);
        slivers_after.iter().for_each(|&f| sliver_after[f] = true);
    }
    let count = |flags: &[bool]| flags.iter().filter(|&&sliver| sliver).count();
    let views: Vec<&[[f64; 3]]> = reduced.positions.iter().map(Vec::as_slice).collect();
    let variation = variation_of_entries(&views, shapes);
    Quality {
        before,
        after,
        slivers: (count(&sliver_before), count(&sliver_after)),
        hausdorff,
        variation,
    }
}
