//! Reference building blocks written with dfdx's own tensor ops (any device).

use dfdx::prelude::*;

use super::{Activation, BatchStatistics, Matrix, Vector};
use crate::memory::tensor_from_host;

/// Applies an activation with dfdx ops.
pub fn activate<D: Device<f32>, T: Tape<f32, D>>(
    x: Matrix<D, T>,
    activation: Activation,
) -> Matrix<D, T> {
    match activation {
        Activation::Identity => x,
        Activation::Relu => x.relu(),
        Activation::LeakyRelu(slope) => x.prelu(slope),
    }
}

/// `activation(x + bias)`, bias broadcast over rows; an empty bias adds nothing.
pub fn bias_activation<D: Device<f32>, T: Tape<f32, D>>(
    x: Matrix<D, T>,
    bias: &Vector<D>,
    activation: Activation,
) -> Matrix<D, T> {
    let shape = *x.shape();
    let pre = if bias.shape().0 == 0 {
        x
    } else {
        assert_eq!(bias.shape().0, shape.1, "bias width must match the columns");
        x + bias.retaped::<T>().broadcast_like::<_, Axis<0>>(&shape)
    };
    activate(pre, activation)
}

/// Training-mode batch norm (statistics over rows, biased variance) then the activation.
pub fn batch_norm_train<D: Device<f32>, T: Tape<f32, D>>(
    x: Matrix<D, T>,
    scale: &Vector<D>,
    shift: &Vector<D>,
    epsilon: f32,
    activation: Activation,
) -> (Matrix<D, T>, BatchStatistics) {
    let shape = *x.shape();
    let rows = shape.0 as f32;
    let mean = x.retaped::<T>().sum::<(usize,), Axis<0>>() / rows;
    let mean_values = mean.as_vec();
    let centered = x - mean.broadcast_like::<_, Axis<0>>(&shape);
    let variance = centered.retaped::<T>().square().sum::<(usize,), Axis<0>>() / rows;
    let variance_values = variance.as_vec();
    let inverse_deviation = (variance + epsilon).sqrt().recip();
    let normalized = centered * inverse_deviation.broadcast_like::<_, Axis<0>>(&shape);
    let pre = normalized * scale.retaped::<T>().broadcast_like::<_, Axis<0>>(&shape)
        + shift.retaped::<T>().broadcast_like::<_, Axis<0>>(&shape);
    (activate(pre, activation), BatchStatistics { mean: mean_values, variance: variance_values })
}

/// Evaluation-mode batch norm with running statistics, then the activation (any device, with
/// gradients for the input, scale and shift).
pub fn batch_norm_eval<D: Device<f32>, T: Tape<f32, D>>(
    x: Matrix<D, T>,
    scale: &Vector<D>,
    shift: &Vector<D>,
    running_mean: &Vector<D>,
    running_variance: &Vector<D>,
    epsilon: f32,
    activation: Activation,
) -> Matrix<D, T> {
    let shape = *x.shape();
    let inverse: Vec<f32> = running_variance
        .as_vec()
        .iter()
        .map(|variance| 1.0 / (variance + epsilon).sqrt())
        .collect();
    let inverse = tensor_from_host(x.device(), &inverse, (shape.1,));
    let gain = scale.retaped::<T>() * inverse;
    let centered = x - running_mean.clone().broadcast_like::<_, Axis<0>>(&shape);
    let pre = centered * gain.broadcast_like::<_, Axis<0>>(&shape)
        + shift.retaped::<T>().broadcast_like::<_, Axis<0>>(&shape);
    activate(pre, activation)
}

/// Max over the points of each shape: `(batch·points, C) → (batch, C)`. dfdx splits the
/// gradient evenly among tied maxima.
pub fn max_pool_points<D: Device<f32>, T: Tape<f32, D>>(
    x: Matrix<D, T>,
    batch: usize,
    points: usize,
) -> Matrix<D, T> {
    let (rows, channels) = *x.shape();
    assert_eq!(rows, batch * points, "rows must be batch × points");
    x.reshape_like(&(batch, points, channels)).max::<(usize, usize), Axis<1>>()
}
