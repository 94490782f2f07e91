//! Interpolation along the straight latent line between two shapes, with the geodesic
//! distortion of every decoding and a rigid alignment for viewing.
//!
//! This is based on: Cosmo et al., "LIMP" (ECCV 2020), §4.2 (interpolation; the interpolation
//! error is "the average geodesic distortion of the interpolated shapes").
//!
//! For inputs A and B with codes `z_A = enc(A)`, `z_B = enc(B)` and `α ∈ [0, 1]`, the decoding is
//! `X_α = dec((1−α) z_A + α z_B)`. Its target metric is the blend of the inputs' geodesic
//! matrices `T_α = (1−α) D_g(A) + α D_g(B)`, and its distortion at vertex i is
//! `mean_j |D_g(X_α)_ij − (T_α)_ij| / mean(T_α)` ([`vertex_distortion`]); the mean over i is the
//! interpolation error of DESIGN.md §8. Geodesics: heat method, robust, `t = h²`, symmetrized
//! ([`measurement_options`](crate::geodesics::measurement_options)).

use limp_data::align::{Reflections, align};
use limp_model::ShapeCodec;

use crate::error::AppError;
use crate::geodesics::{GeodesicMeter, vertex_distortion};
use crate::model::{check_code, check_faces, check_shape};

/// Options of [`interpolate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterpolationOptions {
    /// Number of decodings along the line, endpoints included (at least 2).
    pub steps: usize,
    /// Measure the per-vertex geodesic distortion of every decoding (all-pairs heat geodesics
    /// per decoding: the costly part).
    pub measure_distortion: bool,
}

impl Default for InterpolationOptions {
    fn default() -> Self {
        Self { steps: 5, measure_distortion: true }
    }
}

/// One decoding along the line.
#[derive(Debug, Clone, PartialEq)]
pub struct InterpolatedShape {
    /// Its α (0 at A, 1 at B).
    pub alpha: f64,
    /// Its code `(1−α) z_A + α z_B`.
    pub code: Vec<f32>,
    /// The decoding, in the decoder's frame.
    pub positions: Vec<[f64; 3]>,
    /// The decoding moved rigidly (proper rotation + translation) onto the vertex-wise blend
    /// `(1−α) A + α B'` of the inputs, B' being B rigidly aligned to A: a common frame in which
    /// a sequence can be viewed side by side.
    pub aligned: Vec<[f64; 3]>,
    /// Per-vertex geodesic distortion against `T_α` (when measured).
    pub vertex_distortion: Option<Vec<f64>>,
    /// Its mean over the vertices: the interpolation error of this decoding (when measured).
    pub mean_distortion: Option<f64>,
}

/// The result of [`interpolate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Interpolation {
    /// `z_A`.
    pub start_code: Vec<f32>,
    /// `z_B`.
    pub end_code: Vec<f32>,
    /// The decodings at [`line_alphas`]`(steps)`.
    pub shapes: Vec<InterpolatedShape>,
}

impl Interpolation {
    /// Mean of the decodings' mean distortions strictly between the endpoints (the endpoints
    /// measure reconstruction, not interpolation); `None` when not measured or `steps == 2`.
    pub fn interior_mean_distortion(&self) -> Option<f64> {
        let interior: Vec<f64> = self
            .shapes
            .iter()
            .filter(|s| s.alpha > 0.0 && s.alpha < 1.0)
            .map(|s| s.mean_distortion)
            .collect::<Option<_>>()?;
        (!interior.is_empty()).then(|| interior.iter().sum::<f64>() / interior.len() as f64)
    }
}

/// `steps` evenly spaced values from 0 to 1, both included (`steps ≥ 2`).
pub fn line_alphas(steps: usize) -> Vec<f64> {
    assert!(steps >= 2, "line_alphas: at least the two endpoints");
    (0..steps).map(|k| k as f64 / (steps - 1) as f64).collect()
}

/// Encodes A and B, decodes `steps` codes along the line between them
/// ([`LatentSplit::lerp`](limp_model::LatentSplit::lerp)), aligns each decoding for viewing,
/// and (optionally) measures its geodesic distortion against the blended metric of the inputs.
/// `faces` mesh the inputs and every decoding (a trained run's: `TrainedModel::faces`).
pub fn interpolate(
    model: &mut dyn ShapeCodec,
    faces: &[[u32; 3]],
    a: &[[f64; 3]],
    b: &[[f64; 3]],
    options: &InterpolationOptions,
) -> Result<Interpolation, AppError> {
    check_shape(model, "shape A", a)?;
    check_shape(model, "shape B", b)?;
    let [start_code, end_code]: [Vec<f32>; 2] =
        model.encode_shapes(&[a, b])?.try_into().expect("one code per shape");
    interpolate_codes(model, faces, (&start_code, a), (&end_code, b), options)
}

/// [`interpolate`] from given codes (e.g. read from a codes file); the shapes A and B are still
/// needed for the target metric and the viewing frame.
pub fn interpolate_codes(
    model: &mut dyn ShapeCodec,
    faces: &[[u32; 3]],
    (start_code, a): (&[f32], &[[f64; 3]]),
    (end_code, b): (&[f32], &[[f64; 3]]),
    options: &InterpolationOptions,
) -> Result<Interpolation, AppError> {
    if options.steps < 2 {
        return Err(AppError::Invalid {
            what: "steps",
            reason: format!("{} (at least 2: the endpoints)", options.steps),
        });
    }
    check_shape(model, "shape A", a)?;
    check_shape(model, "shape B", b)?;
    check_code(model, "code A", start_code)?;
    check_code(model, "code B", end_code)?;
    check_faces(model, faces)?;
    let split = model.latent_split();
    let alphas = line_alphas(options.steps);
    let codes: Vec<Vec<f32>> =
        alphas.iter().map(|&alpha| split.lerp(start_code, end_code, alpha)).collect();
    let decoded = model.decode_codes(&codes)?;

    // === Viewing frame: B rigidly aligned to A, then the vertex-wise blend per α.
    let b_aligned = align(b, a, Reflections::Forbid).apply_all(b);

    // === Target metrics of the inputs.
    let n = model.num_points();
    let mut meter = if options.measure_distortion {
        let mut meter = GeodesicMeter::new(n, faces)?;
        let da = meter.all_pairs(a, "shape A")?;
        let db = meter.all_pairs(b, "shape B")?;
        Some((meter, da, db))
    } else {
        None
    };

    let mut shapes = Vec::with_capacity(alphas.len());
    for ((alpha, code), positions) in alphas.into_iter().zip(codes).zip(decoded) {
        let blend: Vec<[f64; 3]> = a
            .iter()
            .zip(&b_aligned)
            .map(|(p, q)| std::array::from_fn(|c| (1.0 - alpha) * p[c] + alpha * q[c]))
            .collect();
        let aligned = align(&positions, &blend, Reflections::Forbid).apply_all(&positions);
        let (vertex, mean) = match &mut meter {
            Some((meter, da, db)) => {
                let d = meter.all_pairs(&positions, &format!("the decoding at α = {alpha}"))?;
                let target: Vec<f64> =
                    da.iter().zip(db.iter()).map(|(x, y)| (1.0 - alpha) * x + alpha * y).collect();
                let vertex = vertex_distortion(&d, &target, n);
                let mean = vertex.iter().sum::<f64>() / n as f64;
                (Some(vertex), Some(mean))
            }
            None => (None, None),
        };
        shapes.push(InterpolatedShape {
            alpha,
            code,
            positions,
            aligned,
            vertex_distortion: vertex,
            mean_distortion: mean,
        });
    }
    Ok(Interpolation { start_code: start_code.to_vec(), end_code: end_code.to_vec(), shapes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alphas_include_both_ends() {
        assert_eq!(line_alphas(2), vec![0.0, 1.0]);
        assert_eq!(line_alphas(5), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
    }
}
