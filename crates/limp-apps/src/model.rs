//! The model interface the applications are written against, and its implementation for a
//! trained run ([`TrainedModel`]).
//!
//! The applications only need to encode shapes, decode codes, and pull a cotangent of the
//! decoded points back to a code (the decoder's vector-Jacobian product, for the optimization of
//! shape completion). Writing them against this trait keeps them testable on small exact models
//! and usable with another backend.

use limp_model::LatentSplit;
use limp_train::TrainedModel;

use crate::error::{AppError, check_finite, check_points};

/// Codes `z = (z_int | z_ext)` ↔ shapes in point-wise correspondence: what the evaluation
/// (`limp-eval`) needs of a model, and the base of [`ShapeModel`].
pub trait LatentModel {
    /// The latent split `(z_int | z_ext)`.
    fn latent_split(&self) -> LatentSplit;
    /// One code per shape (the encoder's mean μ; no sampling).
    fn encode(&mut self, shapes: &[&[[f64; 3]]]) -> Result<Vec<Vec<f32>>, AppError>;
    /// One shape per code.
    fn decode(&mut self, codes: &[Vec<f32>]) -> Result<Vec<Vec<[f64; 3]>>, AppError>;
}

/// A trained shape autoencoder of a fixed connectivity: a [`LatentModel`] that also knows its
/// faces and pulls cotangents of decodings back to codes.
pub trait ShapeModel: LatentModel {
    /// Vertices N of every shape.
    fn num_vertices(&self) -> usize;
    /// Latent width L.
    fn latent_size(&self) -> usize {
        self.latent_split().total()
    }
    /// The faces that mesh every decoding (and every input shape).
    fn faces(&self) -> &[[u32; 3]];
    /// Decodes one code and returns the decoded points and `∂⟨points_bar, decode(z)⟩/∂z`.
    fn decode_vjp(
        &mut self,
        code: &[f32],
        points_bar: &[[f64; 3]],
    ) -> Result<(Vec<[f64; 3]>, Vec<f64>), AppError>;
}

impl LatentModel for TrainedModel {
    fn latent_split(&self) -> LatentSplit {
        TrainedModel::latent_split(self)
    }

    fn encode(&mut self, shapes: &[&[[f64; 3]]]) -> Result<Vec<Vec<f32>>, AppError> {
        Ok(TrainedModel::encode(self, shapes)?)
    }

    fn decode(&mut self, codes: &[Vec<f32>]) -> Result<Vec<Vec<[f64; 3]>>, AppError> {
        Ok(TrainedModel::decode(self, codes)?)
    }
}

impl ShapeModel for TrainedModel {
    fn num_vertices(&self) -> usize {
        TrainedModel::num_vertices(self)
    }

    fn faces(&self) -> &[[u32; 3]] {
        TrainedModel::faces(self)
    }

    fn decode_vjp(
        &mut self,
        code: &[f32],
        points_bar: &[[f64; 3]],
    ) -> Result<(Vec<[f64; 3]>, Vec<f64>), AppError> {
        let latent = ShapeModel::latent_size(self);
        if code.len() != latent {
            return Err(AppError::WrongLength {
                what: "code",
                expected: latent,
                found: code.len(),
            });
        }
        check_finite("code", code.iter().map(|&c| f64::from(c)))?;
        check_points("points cotangent", points_bar)?;
        let bar: Vec<[f32; 3]> = points_bar.iter().map(|p| p.map(|c| c as f32)).collect();
        let (points, gradient) = self
            .model_mut()
            .decode_vjp(code, &bar)
            .map_err(|e| AppError::Model { message: e.to_string() })?;
        Ok((
            points.iter().map(|p| p.map(f64::from)).collect(),
            gradient.iter().map(|&g| f64::from(g)).collect(),
        ))
    }
}

/// Checks that every shape has the model's vertex count and finite coordinates.
pub(crate) fn check_shape(
    model: &dyn ShapeModel,
    what: &'static str,
    shape: &[[f64; 3]],
) -> Result<(), AppError> {
    let n = model.num_vertices();
    if shape.len() != n {
        return Err(AppError::WrongLength { what, expected: n, found: shape.len() });
    }
    check_points(what, shape)
}

/// Checks that a code has the model's latent width and finite entries.
pub(crate) fn check_code(
    model: &dyn ShapeModel,
    what: &'static str,
    code: &[f32],
) -> Result<(), AppError> {
    let latent = model.latent_size();
    if code.len() != latent {
        return Err(AppError::WrongLength { what, expected: latent, found: code.len() });
    }
    check_finite(what, code.iter().map(|&c| f64::from(c)))
}
