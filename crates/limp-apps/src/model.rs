//! Checks of the shapes and codes an application receives against the model's sizes, so that
//! its errors name the input ("shape A", "style code") rather than a batch index.

use limp_model::ShapeCodec;

use crate::error::{AppError, check_finite, check_points};

/// Checks that a shape has the model's vertex count and finite coordinates.
pub(crate) fn check_shape(
    model: &dyn ShapeCodec,
    what: &'static str,
    shape: &[[f64; 3]],
) -> Result<(), AppError> {
    let n = model.num_points();
    if shape.len() != n {
        return Err(AppError::WrongLength { what, expected: n, found: shape.len() });
    }
    check_points(what, shape)
}

/// Checks that a code has the model's latent width and finite entries.
pub(crate) fn check_code(
    model: &dyn ShapeCodec,
    what: &'static str,
    code: &[f32],
) -> Result<(), AppError> {
    let latent = model.latent_split().total();
    if code.len() != latent {
        return Err(AppError::WrongLength { what, expected: latent, found: code.len() });
    }
    check_finite(what, code.iter().map(|&c| f64::from(c)))
}

/// Checks that faces index only the model's vertices (the applications mesh decodings with
/// them).
pub(crate) fn check_faces(model: &dyn ShapeCodec, faces: &[[u32; 3]]) -> Result<(), AppError> {
    let n = model.num_points();
    match faces.iter().position(|f| f.iter().any(|&v| v as usize >= n)) {
        Some(face) => Err(AppError::Invalid {
            what: "faces",
            reason: format!("face {face} indexes a vertex ≥ {n}, the model's vertex count"),
        }),
        None => Ok(()),
    }
}
