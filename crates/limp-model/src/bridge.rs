//! The bridge from decoded positions (a dfdx tensor) to losses computed outside dfdx.
//!
//! A loss library sees the decoded positions as a plain f64 buffer and returns the loss and its
//! gradient with respect to those positions (also f64). The gradient enters dfdx's tape in one
//! of two equivalent ways ([`BridgeMethod`](crate::ops::BridgeMethod)):
//! - a custom backward op (CPU): the output scalar's backward adds `upstream · G` to the
//!   positions' gradient;
//! - a surrogate, on any device: `Σ x ⊙ G` with `G` a constant has gradient `G`, and adding the
//!   constant `loss − Σ x ⊙ G` makes its value the loss.
//!
//! The tests check that both give the same parameter gradients as the same loss written with
//! dfdx ops.

use dfdx::prelude::*;

use crate::memory::tensor_from_host;
use crate::ops::fused::host_copy;
use crate::ops::{ExternalValue, Matrix, Scalar};

fn check_gradient_length(gradient: &[f64], expected: usize) {
    assert_eq!(
        gradient.len(),
        expected,
        "the external loss must return one gradient value per position coordinate"
    );
}

/// External loss through a custom backward op (CPU).
///
/// `loss` receives `x` row-major as f64 and returns `(value, ∂value/∂x)` of the same length.
/// Returns the scalar on the tape and the f64 value. Panics if the gradient has the wrong
/// length (validate user callbacks before they reach here, as `DfdxVae` does).
pub fn external_loss_custom_op<T, F, E>(
    x: Matrix<Cpu, T>,
    loss: F,
) -> Result<(Scalar<Cpu, T>, f64), E>
where
    T: Tape<f32, Cpu>,
    F: FnOnce(&[f64]) -> Result<ExternalValue, E>,
{
    let (x, mut tape) = x.contiguous().split_tape();
    let positions: Vec<f64> = host_copy(&x).iter().map(|&value| f64::from(value)).collect();
    let (value, gradient) = loss(&positions)?;
    check_gradient_length(&gradient, positions.len());
    let gradient: Vec<f32> = gradient.into_iter().map(|g| g as f32).collect();
    let y = tensor_from_host(x.device(), &[value as f32], ());
    let (x_ghost, y_ghost) = (x.ghost(), y.ghost());
    tape.add_backward_op(move |grads| {
        let upstream = grads.get_or_alloc_mut(&y_ghost)?[0];
        let input_gradient: &mut [f32] = grads.get_or_alloc_mut(&x_ghost)?;
        for (out, g) in input_gradient.iter_mut().zip(&gradient) {
            *out += upstream * g;
        }
        Ok(())
    });
    Ok((y.put_tape(tape), value))
}

/// External loss through the surrogate `Σ x ⊙ G + (loss − Σ x ⊙ G)` (any device).
///
/// Same contract as [`external_loss_custom_op`].
pub fn external_loss_surrogate<D, T, F, E>(
    x: Matrix<D, T>,
    loss: F,
) -> Result<(Scalar<D, T>, f64), E>
where
    D: Device<f32>,
    T: Tape<f32, D>,
    F: FnOnce(&[f64]) -> Result<ExternalValue, E>,
{
    let shape = *x.shape();
    let positions: Vec<f64> = x.as_vec().into_iter().map(f64::from).collect();
    let (value, gradient) = loss(&positions)?;
    check_gradient_length(&gradient, positions.len());
    let gradient: Vec<f32> = gradient.into_iter().map(|g| g as f32).collect();
    let constant = tensor_from_host(x.device(), &gradient, shape);
    let inner = (x * constant).sum::<(), Axes2<0, 1>>();
    let inner_value = inner.as_vec()[0];
    Ok((inner + (value as f32 - inner_value), value))
}
