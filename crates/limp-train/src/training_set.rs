//! The shapes a run trains on: labels, positions and geodesic targets with their shared faces,
//! checked before training, and the fingerprint that tells a resumed run its data changed.

use crate::TrainError;
use limp_losses::{DistanceTarget, ShapeTargets};
use limp_model::BoxError;

/// One training shape: its labels, its positions and its precomputed geodesic matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingShape {
    /// The shape's name (its file stem).
    pub name: String,
    /// Style label: equal labels mean (near-)isometric shapes.
    pub style: String,
    /// Pose label.
    pub pose: String,
    /// Vertex positions, `n` entries, in correspondence across shapes.
    pub positions: Vec<[f64; 3]>,
    /// `D_g(X)`, `n × n` row-major.
    pub geodesic: Vec<f32>,
}

/// The shapes a run trains on, with the connectivity they share.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingSet {
    /// Faces shared by every shape (and by every decoding).
    pub faces: Vec<[u32; 3]>,
    /// The shapes.
    pub shapes: Vec<TrainingShape>,
    /// The dataset's up axis, when its manifest names one.
    pub up_axis: Option<usize>,
}

impl TrainingSet {
    /// Number of vertices per shape.
    pub fn num_vertices(&self) -> usize {
        self.shapes.first().map_or(0, |s| s.positions.len())
    }

    /// Checks sizes and finiteness, naming the offending shape.
    pub fn validate(&self) -> Result<(), TrainError> {
        let bad = |shape: &TrainingShape, reason: String| TrainError::Data {
            message: format!("shape `{}`: {reason}", shape.name),
        };
        if self.shapes.len() < 2 {
            return Err(TrainError::Data {
                message: format!("training needs at least 2 shapes, found {}", self.shapes.len()),
            });
        }
        let n = self.num_vertices();
        for shape in &self.shapes {
            if shape.positions.len() != n {
                return Err(bad(
                    shape,
                    format!("{} vertices, expected {n}", shape.positions.len()),
                ));
            }
            if shape.geodesic.len() != n * n {
                return Err(bad(
                    shape,
                    format!(
                        "geodesic matrix has {} entries, expected {}",
                        shape.geodesic.len(),
                        n * n
                    ),
                ));
            }
            if let Some(v) = shape.positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
                return Err(bad(shape, format!("vertex {v} has a non-finite coordinate")));
            }
            if let Some(k) = shape.geodesic.iter().position(|d| !d.is_finite()) {
                return Err(bad(
                    shape,
                    format!("geodesic entry ({}, {}) is not finite", k / n, k % n),
                ));
            }
        }
        if let Some(f) = self.faces.iter().position(|f| f.iter().any(|&v| v as usize >= n)) {
            return Err(TrainError::Data { message: format!("face {f} indexes a vertex ≥ {n}") });
        }
        Ok(())
    }

    /// A fingerprint of the training set (16 hex digits, FNV-1a 64): the faces, the up axis, and
    /// for every shape in order its name, labels, positions and every
    /// [`FINGERPRINT_TARGET_STRIDE`]-th entry of its geodesic target. A run records it, so that
    /// `--resume` can tell that the data changed (a dataset of the same vertex count, shapes
    /// re-prepared, another split, targets of another metric).
    pub fn fingerprint(&self) -> String {
        let mut hash = limp_data::checksum::Fnv1a::new();
        hash.write(&(self.faces.len() as u64).to_le_bytes());
        for face in &self.faces {
            for v in face {
                hash.write(&v.to_le_bytes());
            }
        }
        hash.write(&self.up_axis.map_or(u64::MAX, |a| a as u64).to_le_bytes());
        for shape in &self.shapes {
            for label in [&shape.name, &shape.style, &shape.pose] {
                hash.write(&(label.len() as u64).to_le_bytes());
                hash.write(label.as_bytes());
            }
            for p in &shape.positions {
                for c in p {
                    hash.write(&c.to_le_bytes());
                }
            }
            for d in shape.geodesic.iter().step_by(FINGERPRINT_TARGET_STRIDE) {
                hash.write(&d.to_le_bytes());
            }
        }
        format!("{:016x}", hash.finish())
    }

    /// The mean geodesic distance between two distinct points of a shape, averaged over the
    /// shapes (from their target matrices).
    pub fn mean_geodesic_distance(&self) -> f64 {
        let n = self.num_vertices();
        if n < 2 || self.shapes.is_empty() {
            return 0.0;
        }
        let per_shape = |shape: &TrainingShape| {
            shape.geodesic.iter().map(|&d| f64::from(d)).sum::<f64>() / (n * (n - 1)) as f64
        };
        self.shapes.iter().map(per_shape).sum::<f64>() / self.shapes.len() as f64
    }

    pub(crate) fn targets(&self, index: usize) -> Result<ShapeTargets<'_>, BoxError> {
        let shape = &self.shapes[index];
        Ok(ShapeTargets {
            euclidean: DistanceTarget::euclidean(&shape.positions),
            geodesic: DistanceTarget::dense_f32(&shape.geodesic, shape.positions.len())?,
        })
    }
}

/// One geodesic target entry in this many enters [`TrainingSet::fingerprint`] (all of them
/// would hash gigabytes at 2 500 vertices; any change of metric moves most entries).
pub const FINGERPRINT_TARGET_STRIDE: usize = 61;
