//! Runtime-shaped layers visited by dfdx's `TensorCollection`: dense (linear), batch norm, and a
//! stack of dense layers each with optional batch norm and an activation.
//!
//! Modules hold only tensors. Everything else (which slots are used, activations, batch-norm
//! constants) comes from the [`ModelConfig`](crate::ModelConfig) at forward time, because dfdx's
//! device/dtype conversions do not carry non-tensor fields. Consequently `TensorCollection::To`
//! is `()`: build a model on its device instead of converting it.

use dfdx::nn::tensor_collection::{ModuleVisitor, TensorCollection};
use dfdx::prelude::*;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::config::{BatchNormConfig, MAX_STACK_DEPTH};
use crate::memory::tensor_from_host;
use crate::ops::{Activation, Kernels, Matrix, ModelDevice, Vector, reference};
use crate::runtime_shape::tensor_options;

/// Whether batch norm uses batch statistics (and updates its running ones) or running ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// Batch statistics, running statistics updated; the encoder samples `z = μ + σ ε`.
    #[default]
    Train,
    /// Running statistics; the encoder returns `z = μ`.
    Eval,
}

/// How a forward pass runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// Train or eval semantics.
    pub mode: Mode,
    /// Fused or reference kernels.
    pub kernels: Kernels,
    /// Batch-norm constants.
    pub batch_norm: BatchNormConfig,
}

/// `y = x Wᵀ + b` with `W` of shape `(outputs, inputs)`; `b` may be empty (no bias).
#[derive(Clone, Debug)]
pub struct Dense<D: Storage<f32>> {
    /// Weight `(outputs, inputs)`.
    pub weight: Tensor<(usize, usize), f32, D>,
    /// Bias `(outputs,)`, or `(0,)` for none.
    pub bias: Tensor<(usize,), f32, D>,
}

impl<D: ModelDevice> Dense<D> {
    /// PyTorch's default initialization: weight and bias uniform in `±1/√inputs`, drawn from
    /// `rng` (so that a seed fixes the model).
    pub fn new(
        device: &D,
        inputs: usize,
        outputs: usize,
        with_bias: bool,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let bound = 1.0 / (inputs.max(1) as f32).sqrt();
        let weight: Vec<f32> =
            (0..inputs * outputs).map(|_| rng.gen_range(-bound..bound)).collect();
        let bias: Vec<f32> = if with_bias {
            (0..outputs).map(|_| rng.gen_range(-bound..bound)).collect()
        } else {
            Vec::new()
        };
        let bias_length = bias.len();
        Self {
            weight: tensor_from_host(device, &weight, (outputs, inputs)),
            bias: tensor_from_host(device, &bias, (bias_length,)),
        }
    }

    /// All-zero weight and bias (the spatial transform's last layer, so that it starts at the
    /// identity).
    pub fn zeros(device: &D, inputs: usize, outputs: usize) -> Self {
        Self { weight: device.zeros_like(&(outputs, inputs)), bias: device.zeros_like(&(outputs,)) }
    }

    /// An unused slot: 0×0 weight, no bias.
    pub fn empty(device: &D) -> Self {
        Self { weight: device.zeros_like(&(0, 0)), bias: device.zeros_like(&(0,)) }
    }

    /// `(inputs, outputs)`.
    pub fn size(&self) -> (usize, usize) {
        let (outputs, inputs) = *self.weight.shape();
        (inputs, outputs)
    }

    /// `x Wᵀ` (no bias).
    pub fn linear<T: Tape<f32, D>>(&self, x: Matrix<D, T>) -> Matrix<D, T> {
        assert_eq!(x.shape().1, self.size().0, "input width must match the layer");
        x.matmul(self.weight.retaped::<T>().permute::<_, Axes2<1, 0>>())
    }

    /// `activation(x Wᵀ + b)`.
    pub fn forward<T: Tape<f32, D>>(
        &self,
        x: Matrix<D, T>,
        activation: Activation,
        kernels: Kernels,
    ) -> Matrix<D, T> {
        D::bias_activation(self.linear(x), &self.bias, activation, kernels)
    }
}

impl<D: ModelDevice> TensorCollection<f32, D> for Dense<D> {
    type To<E2: Dtype, D2: Device<E2>> = ();

    fn iter_tensors<V: ModuleVisitor<Self, f32, D>>(visitor: &mut V) -> Result<Option<()>, V::Err> {
        visitor.visit_fields(
            (
                Self::tensor(
                    "weight",
                    |layer| &layer.weight,
                    |layer| &mut layer.weight,
                    tensor_options((0, 0), true, |tensor| {
                        let bound = 1.0 / (tensor.shape().1.max(1) as f32).sqrt();
                        tensor.try_fill_with_distr(rand_distr::Uniform::new(-bound, bound))
                    }),
                ),
                Self::tensor(
                    "bias",
                    |layer| &layer.bias,
                    |layer| &mut layer.bias,
                    tensor_options((0,), true, |tensor| tensor.try_fill_with_zeros()),
                ),
            ),
            |_| (),
        )
    }
}

/// Batch normalization over rows with a learned per-channel scale and shift and running
/// statistics (PyTorch's `BatchNorm1d`).
#[derive(Clone, Debug)]
pub struct BatchNorm<D: Storage<f32>> {
    /// γ, trainable, starts at 1.
    pub scale: Vector<D>,
    /// β, trainable, starts at 0.
    pub shift: Vector<D>,
    /// Running mean, starts at 0 (not trained).
    pub running_mean: Vector<D>,
    /// Running unbiased variance, starts at 1 (not trained).
    pub running_variance: Vector<D>,
}

impl<D: ModelDevice> BatchNorm<D> {
    /// A fresh batch norm over `channels`.
    pub fn new(device: &D, channels: usize) -> Self {
        Self {
            scale: device.ones_like(&(channels,)),
            shift: device.zeros_like(&(channels,)),
            running_mean: device.zeros_like(&(channels,)),
            running_variance: device.ones_like(&(channels,)),
        }
    }

    /// An unused slot.
    pub fn empty(device: &D) -> Self {
        Self::new(device, 0)
    }

    /// Batch norm then `activation`; in train mode the running statistics move towards the
    /// batch's by `momentum` (unbiased variance, as PyTorch).
    pub fn forward<T: Tape<f32, D>>(
        &mut self,
        x: Matrix<D, T>,
        activation: Activation,
        run: &RunOptions,
    ) -> Matrix<D, T> {
        let epsilon = run.batch_norm.epsilon;
        match run.mode {
            Mode::Train => {
                let rows = x.shape().0;
                assert!(rows >= 2, "batch norm in training mode needs ≥ 2 rows");
                let (y, statistics) = D::batch_norm_train(
                    x,
                    &self.scale,
                    &self.shift,
                    epsilon,
                    activation,
                    run.kernels,
                );
                let momentum = run.batch_norm.momentum;
                let correction = rows as f32 / (rows - 1) as f32;
                let mean: Vec<f32> = self
                    .running_mean
                    .as_vec()
                    .iter()
                    .zip(&statistics.mean)
                    .map(|(running, batch)| (1.0 - momentum) * running + momentum * batch)
                    .collect();
                let variance: Vec<f32> = self
                    .running_variance
                    .as_vec()
                    .iter()
                    .zip(&statistics.variance)
                    .map(|(running, batch)| {
                        (1.0 - momentum) * running + momentum * batch * correction
                    })
                    .collect();
                self.running_mean.copy_from(&mean);
                self.running_variance.copy_from(&variance);
                y
            }
            Mode::Eval => reference::batch_norm_eval(
                x,
                &self.scale,
                &self.shift,
                &self.running_mean,
                &self.running_variance,
                epsilon,
                activation,
            ),
        }
    }
}

impl<D: ModelDevice> TensorCollection<f32, D> for BatchNorm<D> {
    type To<E2: Dtype, D2: Device<E2>> = ();

    fn iter_tensors<V: ModuleVisitor<Self, f32, D>>(visitor: &mut V) -> Result<Option<()>, V::Err> {
        visitor.visit_fields(
            (
                Self::tensor(
                    "scale",
                    |norm| &norm.scale,
                    |norm| &mut norm.scale,
                    tensor_options((0,), true, |tensor| tensor.try_fill_with_ones()),
                ),
                Self::tensor(
                    "shift",
                    |norm| &norm.shift,
                    |norm| &mut norm.shift,
                    tensor_options((0,), true, |tensor| tensor.try_fill_with_zeros()),
                ),
                Self::tensor(
                    "running_mean",
                    |norm| &norm.running_mean,
                    |norm| &mut norm.running_mean,
                    tensor_options((0,), false, |tensor| tensor.try_fill_with_zeros()),
                ),
                Self::tensor(
                    "running_variance",
                    |norm| &norm.running_variance,
                    |norm| &mut norm.running_variance,
                    tensor_options((0,), false, |tensor| tensor.try_fill_with_ones()),
                ),
            ),
            |_| (),
        )
    }
}

/// One layer of a [`LayerStack`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerSpec {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Batch norm between the linear map and the activation (the layer then has no bias: the
    /// mean subtraction would cancel it exactly).
    pub batch_norm: bool,
    /// Activation after the layer.
    pub activation: Activation,
}

/// Up to [`MAX_STACK_DEPTH`] dense layers with optional batch norm, applied in order.
///
/// All `MAX_STACK_DEPTH` slots always exist (dfdx's static visitor needs a fixed count); the
/// slots past the stack's depth, and the norms of layers without batch norm, are empty tensors
/// that this crate's checkpoint and optimizer skip.
#[derive(Clone, Debug)]
pub struct LayerStack<D: Storage<f32>> {
    /// Dense layer slots.
    pub layers: Vec<Dense<D>>,
    /// Batch-norm slots.
    pub norms: Vec<BatchNorm<D>>,
}

impl<D: ModelDevice> LayerStack<D> {
    /// Builds the layers of `specs` (at most `MAX_STACK_DEPTH`).
    pub fn new(device: &D, specs: &[LayerSpec], rng: &mut ChaCha8Rng) -> Self {
        assert!(specs.len() <= MAX_STACK_DEPTH, "a stack holds at most {MAX_STACK_DEPTH} layers");
        let mut layers = Vec::with_capacity(MAX_STACK_DEPTH);
        let mut norms = Vec::with_capacity(MAX_STACK_DEPTH);
        for spec in specs {
            layers.push(Dense::new(device, spec.inputs, spec.outputs, !spec.batch_norm, rng));
            norms.push(if spec.batch_norm {
                BatchNorm::new(device, spec.outputs)
            } else {
                BatchNorm::empty(device)
            });
        }
        while layers.len() < MAX_STACK_DEPTH {
            layers.push(Dense::empty(device));
            norms.push(BatchNorm::empty(device));
        }
        Self { layers, norms }
    }

    /// Applies the layers of `specs` (which must be the ones the stack was built with).
    pub fn forward<T: Tape<f32, D>>(
        &mut self,
        mut x: Matrix<D, T>,
        specs: &[LayerSpec],
        run: &RunOptions,
    ) -> Matrix<D, T> {
        for (index, spec) in specs.iter().enumerate() {
            let layer = &self.layers[index];
            assert_eq!(
                layer.size(),
                (spec.inputs, spec.outputs),
                "stack layer {index} does not match its spec"
            );
            if spec.batch_norm {
                let linear = layer.linear(x);
                x = self.norms[index].forward(linear, spec.activation, run);
            } else {
                x = layer.forward(x, spec.activation, run.kernels);
            }
        }
        x
    }
}

impl<D: ModelDevice> TensorCollection<f32, D> for LayerStack<D> {
    type To<E2: Dtype, D2: Device<E2>> = ();

    fn iter_tensors<V: ModuleVisitor<Self, f32, D>>(visitor: &mut V) -> Result<Option<()>, V::Err> {
        let layer_names: Vec<String> =
            (0..MAX_STACK_DEPTH).map(|index| format!("layer{index}")).collect();
        let norm_names: Vec<String> =
            (0..MAX_STACK_DEPTH).map(|index| format!("norm{index}")).collect();
        let layers: Vec<_> = (0..MAX_STACK_DEPTH)
            .map(|index| {
                Self::module(
                    &layer_names[index],
                    move |stack: &Self| &stack.layers[index],
                    move |stack: &mut Self| &mut stack.layers[index],
                )
            })
            .collect();
        let norms: Vec<_> = (0..MAX_STACK_DEPTH)
            .map(|index| {
                Self::module(
                    &norm_names[index],
                    move |stack: &Self| &stack.norms[index],
                    move |stack: &mut Self| &mut stack.norms[index],
                )
            })
            .collect();
        visitor.visit_fields((layers, norms), |_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BatchNormConfig;

    #[test]
    fn running_statistics_follow_pytorch_and_drive_eval_mode() {
        let device = Cpu::default();
        let mut norm = BatchNorm::new(&device, 2);
        // Column 0: 1, 2, 3, 6 (mean 3, unbiased variance 14/3); column 1: constant 5.
        let x: Matrix<Cpu> =
            tensor_from_host(&device, &[1.0, 5.0, 2.0, 5.0, 3.0, 5.0, 6.0, 5.0], (4, 2));
        let constants = BatchNormConfig { epsilon: 1e-5, momentum: 0.25 };
        let train =
            RunOptions { mode: Mode::Train, kernels: Kernels::Fused, batch_norm: constants };
        norm.forward(x.clone(), Activation::Identity, &train);
        let mean = norm.running_mean.as_vec();
        let variance = norm.running_variance.as_vec();
        assert!((mean[0] - 0.75 * 0.0 - 0.25 * 3.0).abs() < 1e-6 && (mean[1] - 1.25).abs() < 1e-6);
        assert!((variance[0] - (0.75 + 0.25 * 14.0 / 3.0)).abs() < 1e-5);
        assert!((variance[1] - 0.75).abs() < 1e-6, "a constant channel has variance 0");
        let eval = RunOptions { mode: Mode::Eval, ..train };
        let y = norm.forward(x, Activation::Identity, &eval).as_vec();
        let expected = (1.0 - mean[0]) / (variance[0] + 1e-5).sqrt();
        assert!((y[0] - expected).abs() < 1e-5, "{} vs {expected}", y[0]);
    }
}
