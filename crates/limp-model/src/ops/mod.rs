//! The network's building-block operations and the device trait that picks their kernels.
//!
//! Every operation exists twice: a reference version written with dfdx's own tensor ops (it runs
//! on any dfdx device and is the definition the tests compare against), and on the CPU a fused
//! version written through dfdx's custom-op mechanism (`Tape::add_backward_op`). dfdx 0.13's
//! generic reductions are single-threaded and made batch norm and max-pool about half of a
//! training step in prototyping; the fused kernels do each in two passes over the data, with
//! rayon over fixed row chunks so that results do not depend on the thread count.

pub mod fused;
pub mod reference;

use dfdx::prelude::{Device, NoneTape, Tape, Tensor};

/// A runtime-shaped matrix `(rows, columns)` of f32 on device `D` carrying tape `T`.
pub type Matrix<D, T = NoneTape> = Tensor<(usize, usize), f32, D, T>;
/// A runtime-length vector of f32 on device `D`.
pub type Vector<D, T = NoneTape> = Tensor<(usize,), f32, D, T>;
/// A scalar f32 on device `D` carrying tape `T`.
pub type Scalar<D, T = NoneTape> = Tensor<(), f32, D, T>;

/// Elementwise activation after a layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Activation {
    /// `y = x`.
    Identity,
    /// `y = max(x, 0)`; its derivative at 0 is taken as 0 (dfdx's convention).
    Relu,
    /// `y = x` for `x > 0`, `slope · x` otherwise.
    LeakyRelu(f32),
}

impl Activation {
    /// The activation of a pre-activation value.
    #[inline]
    pub fn value(self, pre: f32) -> f32 {
        match self {
            Self::Identity => pre,
            Self::Relu => pre.max(0.0),
            Self::LeakyRelu(slope) => {
                if pre > 0.0 {
                    pre
                } else {
                    slope * pre
                }
            }
        }
    }

    /// Its derivative at a pre-activation value (0 for ReLU at 0, as dfdx).
    #[inline]
    pub fn derivative(self, pre: f32) -> f32 {
        match self {
            Self::Identity => 1.0,
            Self::Relu => {
                if pre > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            Self::LeakyRelu(slope) => {
                if pre > 0.0 {
                    1.0
                } else {
                    slope
                }
            }
        }
    }
}

/// Which implementation of the building blocks to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Kernels {
    /// Fused custom ops where the device has them (the CPU), else the reference ops.
    #[default]
    Fused,
    /// dfdx's own tensor ops everywhere (slower; the definition the fused ops are tested against).
    Reference,
}

/// How an external gradient enters dfdx's tape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BridgeMethod {
    /// A custom backward op that adds `upstream · ∂loss/∂x` to x's gradient (CPU only; other
    /// devices use the surrogate).
    #[default]
    CustomOp,
    /// The surrogate `Σ x ⊙ G + (loss − Σ x ⊙ G)` with G a constant: same value, same gradient.
    Surrogate,
}

/// Per-channel statistics of one batch-norm call in training mode.
#[derive(Clone, Debug, PartialEq)]
pub struct BatchStatistics {
    /// Mean over the rows, per channel.
    pub mean: Vec<f32>,
    /// Biased variance over the rows (divided by the row count), per channel.
    pub variance: Vec<f32>,
}

/// Result of the external loss callback: the loss and its gradient, both f64.
pub type ExternalValue = (f64, Vec<f64>);

/// A dfdx device the model runs on, with its choice of kernels for the building blocks.
///
/// The default methods are the reference implementations; the CPU overrides them with the fused
/// kernels. A new device only needs `impl ModelDevice for NewDevice {}`.
pub trait ModelDevice: Device<f32> {
    /// `activation(x + bias)` with bias broadcast over rows; an empty bias adds nothing.
    fn bias_activation<T: Tape<f32, Self>>(
        x: Matrix<Self, T>,
        bias: &Vector<Self>,
        activation: Activation,
        kernels: Kernels,
    ) -> Matrix<Self, T> {
        let _ = kernels;
        reference::bias_activation(x, bias, activation)
    }

    /// Training-mode batch norm over rows, then the activation; also returns the batch statistics.
    fn batch_norm_train<T: Tape<f32, Self>>(
        x: Matrix<Self, T>,
        scale: &Vector<Self>,
        shift: &Vector<Self>,
        epsilon: f32,
        activation: Activation,
        kernels: Kernels,
    ) -> (Matrix<Self, T>, BatchStatistics) {
        let _ = kernels;
        reference::batch_norm_train(x, scale, shift, epsilon, activation)
    }

    /// Max over the points of each shape: `(batch·points, C) → (batch, C)`.
    fn max_pool_points<T: Tape<f32, Self>>(
        x: Matrix<Self, T>,
        batch: usize,
        points: usize,
        kernels: Kernels,
    ) -> Matrix<Self, T> {
        let _ = kernels;
        reference::max_pool_points(x, batch, points)
    }

    /// Hands `x` (as f64, row-major) to `loss` and returns a scalar whose value is the loss and
    /// whose gradient with respect to `x` is the returned gradient; also the f64 loss itself.
    fn external_loss<T, F, E>(
        x: Matrix<Self, T>,
        loss: F,
        method: BridgeMethod,
    ) -> Result<(Scalar<Self, T>, f64), E>
    where
        T: Tape<f32, Self>,
        F: FnOnce(&[f64]) -> Result<ExternalValue, E>,
    {
        let _ = method;
        crate::bridge::external_loss_surrogate(x, loss)
    }
}

impl ModelDevice for dfdx::prelude::Cpu {
    fn bias_activation<T: Tape<f32, Self>>(
        x: Matrix<Self, T>,
        bias: &Vector<Self>,
        activation: Activation,
        kernels: Kernels,
    ) -> Matrix<Self, T> {
        match kernels {
            Kernels::Fused => fused::bias_activation(x, bias, activation),
            Kernels::Reference => reference::bias_activation(x, bias, activation),
        }
    }

    fn batch_norm_train<T: Tape<f32, Self>>(
        x: Matrix<Self, T>,
        scale: &Vector<Self>,
        shift: &Vector<Self>,
        epsilon: f32,
        activation: Activation,
        kernels: Kernels,
    ) -> (Matrix<Self, T>, BatchStatistics) {
        match kernels {
            Kernels::Fused => fused::batch_norm_train(x, scale, shift, epsilon, activation),
            Kernels::Reference => reference::batch_norm_train(x, scale, shift, epsilon, activation),
        }
    }

    fn max_pool_points<T: Tape<f32, Self>>(
        x: Matrix<Self, T>,
        batch: usize,
        points: usize,
        kernels: Kernels,
    ) -> Matrix<Self, T> {
        match kernels {
            Kernels::Fused => fused::max_pool_points(x, batch, points),
            Kernels::Reference => reference::max_pool_points(x, batch, points),
        }
    }

    fn external_loss<T, F, E>(
        x: Matrix<Self, T>,
        loss: F,
        method: BridgeMethod,
    ) -> Result<(Scalar<Self, T>, f64), E>
    where
        T: Tape<f32, Self>,
        F: FnOnce(&[f64]) -> Result<ExternalValue, E>,
    {
        match method {
            BridgeMethod::CustomOp => crate::bridge::external_loss_custom_op(x, loss),
            BridgeMethod::Surrogate => crate::bridge::external_loss_surrogate(x, loss),
        }
    }
}

#[cfg(feature = "cuda")]
impl ModelDevice for dfdx::tensor::Cuda {}
