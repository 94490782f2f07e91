//! Adam over a `TensorCollection`, with its moments in plain, serializable host buffers.
//!
//! This is based on: Kingma & Ba, "Adam: A Method for Stochastic Optimization" (ICLR 2015), in
//! PyTorch's formulation (bias-corrected step size, ε added to the corrected √v).
//!
//! dfdx's own `Adam` keeps its moments private, so a checkpoint could not hold them; this one
//! keys them by tensor name (as in checkpoints). The update runs on the host, elementwise, so it
//! is deterministic and the same on every device.

use std::collections::BTreeMap;

use dfdx::nn::tensor_collection::{
    RecursiveWalker, TensorCollection, TensorOptions, TensorVisitor, ViewTensorMut, ViewTensorName,
};
use dfdx::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Adam hyperparameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdamConfig {
    /// Step size (the paper's 1e-4 by default).
    pub learning_rate: f64,
    /// Decay of the first moment.
    pub beta1: f64,
    /// Decay of the second moment.
    pub beta2: f64,
    /// Added to √v̂ so that parameters with vanishing gradients do not take huge steps.
    pub epsilon: f64,
}

impl Default for AdamConfig {
    fn default() -> Self {
        Self { learning_rate: 1e-4, beta1: 0.9, beta2: 0.999, epsilon: 1e-8 }
    }
}

/// First and second moments of one tensor.
#[derive(Clone, Debug, PartialEq)]
pub struct Moments {
    /// m, same length as the tensor.
    pub first: Vec<f32>,
    /// v, same length as the tensor.
    pub second: Vec<f32>,
}

/// Adam state: hyperparameters, step count, moments by tensor name.
#[derive(Clone, Debug)]
pub struct Adam {
    /// Hyperparameters.
    pub config: AdamConfig,
    /// Number of updates done.
    pub steps: u64,
    /// Moments by tensor name (created at the first update of each tensor).
    pub moments: BTreeMap<String, Moments>,
    /// Reused host buffers (value, gradient), so that steps do not page-fault fresh memory.
    scratch: (Vec<f32>, Vec<f32>),
}

impl PartialEq for Adam {
    fn eq(&self, other: &Self) -> bool {
        self.config == other.config && self.steps == other.steps && self.moments == other.moments
    }
}

impl Adam {
    /// A fresh optimizer.
    pub fn new(config: AdamConfig) -> Self {
        Self { config, steps: 0, moments: BTreeMap::new(), scratch: (Vec::new(), Vec::new()) }
    }

    /// One update of every trainable, non-empty tensor of `model` with its gradient in
    /// `gradients` (every one must have a gradient, e.g. from `alloc_grads`).
    pub fn update<M, D>(&mut self, model: &mut M, gradients: &Gradients<f32, D>)
    where
        M: TensorCollection<f32, D>,
        D: Device<f32>,
    {
        self.steps += 1;
        let mut visitor = AdamVisitor { adam: self, gradients };
        let result: Result<Option<M::To<f32, D>>, std::convert::Infallible> =
            M::iter_tensors(&mut RecursiveWalker { m: (model, String::new()), f: &mut visitor });
        if let Err(never) = result {
            match never {}
        }
    }
}

struct AdamVisitor<'a, D: Storage<f32>> {
    adam: &'a mut Adam,
    gradients: &'a Gradients<f32, D>,
}

impl<D: Device<f32>> TensorVisitor<f32, D> for AdamVisitor<'_, D> {
    type Viewer = (ViewTensorMut, ViewTensorName);
    type Err = std::convert::Infallible;
    type E2 = f32;
    type D2 = D;

    fn visit<S: Shape>(
        &mut self,
        options: TensorOptions<S, f32, D>,
        (parameter, name): (&mut Tensor<S, f32, D>, String),
    ) -> Result<Option<Tensor<S, f32, D>>, Self::Err> {
        let length = parameter.shape().num_elements();
        if !options.do_gradient_update || length == 0 {
            return Ok(None);
        }
        let (values, gradient) = &mut self.adam.scratch;
        values.resize(length, 0.0);
        gradient.resize(length, 0.0);
        self.gradients.get(&*parameter).copy_into(gradient);
        parameter.copy_into(values);
        let config = self.adam.config;
        let moments = self
            .adam
            .moments
            .entry(name)
            .or_insert_with(|| Moments { first: vec![0.0; length], second: vec![0.0; length] });
        assert_eq!(moments.first.len(), length, "Adam moments do not match the tensor");

        // === Bias-corrected step (PyTorch's formulation).
        let step = self.adam.steps as i32;
        let step_size = (config.learning_rate / (1.0 - config.beta1.powi(step))) as f32;
        let correction = (1.0 - config.beta2.powi(step)).sqrt() as f32;
        let (beta1, beta2, epsilon) =
            (config.beta1 as f32, config.beta2 as f32, config.epsilon as f32);
        values
            .par_iter_mut()
            .zip(moments.first.par_iter_mut())
            .zip(moments.second.par_iter_mut())
            .zip(gradient.par_iter())
            .for_each(|(((value, first), second), &g)| {
                *first = beta1 * *first + (1.0 - beta1) * g;
                *second = beta2 * *second + (1.0 - beta2) * g * g;
                *value -= step_size * *first / (second.sqrt() / correction + epsilon);
            });
        parameter.copy_from(values);
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_textbook_update_on_a_quadratic() {
        // f(p) = ½ Σ c_i p_i², gradient c_i p_i; compare with a scalar re-implementation.
        let device = Cpu::default();
        let coefficients = [1.0f32, 10.0, 0.1];
        let mut parameter: Tensor<Rank1<3>, f32, Cpu> = device.tensor([1.0, -2.0, 3.0]);
        let config = AdamConfig { learning_rate: 0.05, ..AdamConfig::default() };
        let mut adam = Adam::new(config);
        let mut expected = [1.0f64, -2.0, 3.0];
        let (mut first, mut second) = ([0.0f64; 3], [0.0f64; 3]);
        for step in 1..=20 {
            let values = parameter.as_vec();
            let gradient: Vec<f32> = values.iter().zip(&coefficients).map(|(p, c)| p * c).collect();
            let mut gradients = Gradients::leaky();
            gradients.get_or_alloc_mut(&parameter).unwrap().copy_from_slice(&gradient);
            adam.update(&mut parameter, &gradients);
            for i in 0..3 {
                let g = expected[i] * f64::from(coefficients[i]);
                first[i] = 0.9 * first[i] + 0.1 * g;
                second[i] = 0.999 * second[i] + 0.001 * g * g;
                let first_hat = first[i] / (1.0 - 0.9f64.powi(step));
                let second_hat = second[i] / (1.0 - 0.999f64.powi(step));
                expected[i] -= 0.05 * first_hat / (second_hat.sqrt() + 1e-8);
            }
        }
        for (got, want) in parameter.as_vec().iter().zip(expected) {
            assert!((f64::from(*got) - want).abs() < 1e-4, "{got} vs {want}");
        }
        assert_eq!(adam.steps, 20);
        assert_eq!(adam.moments.len(), 1);
    }
}
