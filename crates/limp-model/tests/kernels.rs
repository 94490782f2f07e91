//! Each building block (bias + activation, batch norm in train and eval mode, max-pool) against
//! elementwise central finite differences, and the fused CPU kernels against dfdx's own ops.

mod common;

use dfdx::prelude::*;
use limp_model::ops::{Activation, Matrix, Vector, fused, reference};

const ROWS: usize = 8;
const COLUMNS: usize = 5;

/// An operation with a row-major matrix input and vector parameters.
trait Op {
    fn apply<T: Tape<f32, Cpu>>(
        &self,
        x: Matrix<Cpu, T>,
        parameters: &[Vector<Cpu>],
    ) -> Matrix<Cpu, T>;
}

struct BiasActivation(Activation, bool);
impl Op for BiasActivation {
    fn apply<T: Tape<f32, Cpu>>(
        &self,
        x: Matrix<Cpu, T>,
        parameters: &[Vector<Cpu>],
    ) -> Matrix<Cpu, T> {
        if self.1 {
            fused::bias_activation(x, &parameters[0], self.0)
        } else {
            reference::bias_activation(x, &parameters[0], self.0)
        }
    }
}

struct BatchNormTrain(Activation, bool);
impl Op for BatchNormTrain {
    fn apply<T: Tape<f32, Cpu>>(
        &self,
        x: Matrix<Cpu, T>,
        parameters: &[Vector<Cpu>],
    ) -> Matrix<Cpu, T> {
        if self.1 {
            fused::batch_norm_train(x, &parameters[0], &parameters[1], 1e-5, self.0).0
        } else {
            reference::batch_norm_train(x, &parameters[0], &parameters[1], 1e-5, self.0).0
        }
    }
}

struct BatchNormEval(Vector<Cpu>, Vector<Cpu>);
impl Op for BatchNormEval {
    fn apply<T: Tape<f32, Cpu>>(
        &self,
        x: Matrix<Cpu, T>,
        parameters: &[Vector<Cpu>],
    ) -> Matrix<Cpu, T> {
        reference::batch_norm_eval(
            x,
            &parameters[0],
            &parameters[1],
            &self.0,
            &self.1,
            1e-5,
            Activation::LeakyRelu(0.2),
        )
    }
}

struct MaxPool(bool);
impl Op for MaxPool {
    fn apply<T: Tape<f32, Cpu>>(&self, x: Matrix<Cpu, T>, _: &[Vector<Cpu>]) -> Matrix<Cpu, T> {
        let points = ROWS / 2;
        if self.0 {
            fused::max_pool_points(x, 2, points)
        } else {
            reference::max_pool_points(x, 2, points)
        }
    }
}

fn device() -> Cpu {
    Cpu::default()
}

fn vector(values: &[f32]) -> Vector<Cpu> {
    device().tensor_from_vec(values.to_vec(), (values.len(),))
}

/// `Σ w ⊙ op(x)` in f64 from the f32 output.
fn host_loss(op: &impl Op, x: &[f32], parameters: &[Vec<f32>], weights: &[f64]) -> f64 {
    let input: Matrix<Cpu> = device().tensor_from_vec(x.to_vec(), (ROWS, COLUMNS));
    let parameters: Vec<Vector<Cpu>> = parameters.iter().map(|p| vector(p)).collect();
    op.apply(input, &parameters).as_vec().iter().zip(weights).map(|(&y, w)| f64::from(y) * w).sum()
}

/// Output values and the gradients of `Σ w ⊙ op(x)` for x and every parameter.
fn analytic(
    op: &impl Op,
    x: &[f32],
    parameters: &[Vec<f32>],
    weights: &[f64],
) -> (Vec<f32>, Vec<Vec<f32>>) {
    let input: Matrix<Cpu> = device().tensor_from_vec(x.to_vec(), (ROWS, COLUMNS));
    let tensors: Vec<Vector<Cpu>> = parameters.iter().map(|p| vector(p)).collect();
    let output = op.apply(input.clone().traced(Gradients::leaky()), &tensors);
    let values = output.as_vec();
    let shape = *output.shape();
    assert_eq!(values.len(), weights.len());
    let weights: Vec<f32> = weights.iter().map(|&w| w as f32).collect();
    let gradients =
        (output * device().tensor_from_vec(weights, shape)).sum::<(), Axes2<0, 1>>().backward();
    let mut out = vec![gradients.get(&input).as_vec()];
    out.extend(tensors.iter().map(|tensor| gradients.get(tensor).as_vec()));
    (values, out)
}

/// Elementwise central differences with step `h` for x and every parameter.
fn check_finite_differences(
    op: &impl Op,
    x: &[f32],
    parameters: &[Vec<f32>],
    output_len: usize,
    h: f32,
) {
    let weights = common::random_values(5, output_len);
    let (_, gradients) = analytic(op, x, parameters, &weights);
    let mut arguments: Vec<Vec<f32>> = vec![x.to_vec()];
    arguments.extend(parameters.iter().cloned());
    for (argument, gradient) in gradients.iter().enumerate() {
        for index in 0..arguments[argument].len() {
            let evaluate = |delta: f32| {
                let mut shifted = arguments.clone();
                shifted[argument][index] += delta;
                host_loss(op, &shifted[0], &shifted[1..], &weights)
            };
            let difference = (evaluate(h) - evaluate(-h)) / (2.0 * f64::from(h));
            let analytic = f64::from(gradient[index]);
            // f32 outputs: rounding of Σ w ⊙ y (≈ 40 terms of size ≤ 3) is ≈ 1e-6, i.e. ≈ 5e-5
            // after dividing by 2h = 2e-2; 1 % relative covers the O(h²) truncation.
            assert!(
                (difference - analytic).abs() <= 1e-2 * analytic.abs() + 2e-4,
                "argument {argument} index {index}: finite difference {difference} vs analytic {analytic}"
            );
        }
    }
}

/// Inputs whose pre-activations stay ≥ 0.1 away from the ReLU kink.
fn inputs_away_from_zero(seed: u64, count: usize) -> Vec<f32> {
    common::random_values(seed, count)
        .iter()
        .map(|&v| (v.signum() * (0.1 + v.abs())) as f32)
        .collect()
}

#[test]
fn bias_activation_gradients_match_finite_differences() {
    let x = inputs_away_from_zero(1, ROWS * COLUMNS);
    // A zero bias keeps x + b away from the kink; its gradient is still exercised.
    let bias = vec![vec![0.0; COLUMNS]];
    for activation in [Activation::Identity, Activation::Relu, Activation::LeakyRelu(0.3)] {
        for fused in [true, false] {
            check_finite_differences(
                &BiasActivation(activation, fused),
                &x,
                &bias,
                ROWS * COLUMNS,
                1e-2,
            );
        }
    }
}

#[test]
fn batch_norm_train_gradients_match_finite_differences() {
    let x: Vec<f32> =
        common::random_values(2, ROWS * COLUMNS).iter().map(|&v| 2.0 * v as f32 + 0.5).collect();
    let scale: Vec<f32> =
        common::random_values(3, COLUMNS).iter().map(|&v| 1.0 + 0.5 * v as f32).collect();
    let shift: Vec<f32> = common::random_values(4, COLUMNS).iter().map(|&v| v as f32).collect();
    for fused in [true, false] {
        check_finite_differences(
            &BatchNormTrain(Activation::Identity, fused),
            &x,
            &[scale.clone(), shift.clone()],
            ROWS * COLUMNS,
            1e-2,
        );
    }
}

#[test]
fn batch_norm_eval_gradients_match_finite_differences() {
    let x = inputs_away_from_zero(6, ROWS * COLUMNS);
    let running_mean = vector(&[0.0; COLUMNS]);
    let running_variance = vector(&[1.0, 0.5, 2.0, 1.5, 0.8]);
    // Unit scale and zero shift with zero running mean keep pre-activations away from 0.
    let op = BatchNormEval(running_mean, running_variance);
    check_finite_differences(
        &op,
        &x,
        &[vec![1.0; COLUMNS], vec![0.0; COLUMNS]],
        ROWS * COLUMNS,
        1e-2,
    );
}

#[test]
fn max_pool_gradients_match_finite_differences() {
    // Distinct values 0.1 apart: the winner of each column never changes within ±h.
    let mut values: Vec<f32> = (0..ROWS * COLUMNS).map(|i| 0.1 * i as f32 - 2.0).collect();
    let order = common::random_values(7, values.len());
    let mut indices: Vec<usize> = (0..values.len()).collect();
    indices.sort_by(|&a, &b| order[a].total_cmp(&order[b]));
    values = indices.iter().map(|&i| values[i]).collect();
    for fused in [true, false] {
        check_finite_differences(&MaxPool(fused), &values, &[], 2 * COLUMNS, 1e-2);
    }
}

#[test]
fn fused_kernels_match_reference_kernels() {
    let x: Vec<f32> = common::random_values(8, ROWS * COLUMNS).iter().map(|&v| v as f32).collect();
    let weights = common::random_values(9, ROWS * COLUMNS);
    let bias: Vec<f32> =
        common::random_values(10, COLUMNS).iter().map(|&v| 0.3 * v as f32).collect();
    let scale: Vec<f32> =
        common::random_values(11, COLUMNS).iter().map(|&v| 1.0 + 0.5 * v as f32).collect();
    for activation in [Activation::Identity, Activation::Relu, Activation::LeakyRelu(0.01)] {
        let (fused_y, fused_g) =
            analytic(&BiasActivation(activation, true), &x, std::slice::from_ref(&bias), &weights);
        let (reference_y, reference_g) =
            analytic(&BiasActivation(activation, false), &x, std::slice::from_ref(&bias), &weights);
        assert!(common::max_relative_difference(&fused_y, &reference_y, 1e-6) < 1e-6);
        for (a, b) in fused_g.iter().zip(&reference_g) {
            assert!(common::max_relative_difference(a, b, 1e-5) < 1e-5, "{activation:?}");
        }
        let parameters = [scale.clone(), bias.clone()];
        let (fused_y, fused_g) =
            analytic(&BatchNormTrain(activation, true), &x, &parameters, &weights);
        let (reference_y, reference_g) =
            analytic(&BatchNormTrain(activation, false), &x, &parameters, &weights);
        assert!(common::max_relative_difference(&fused_y, &reference_y, 1e-5) < 1e-4);
        for (a, b) in fused_g.iter().zip(&reference_g) {
            assert!(common::max_relative_difference(a, b, 1e-4) < 1e-3, "{activation:?}");
        }
    }
    let (fused_y, fused_g) = analytic(&MaxPool(true), &x, &[], &weights[..2 * COLUMNS]);
    let (reference_y, reference_g) = analytic(&MaxPool(false), &x, &[], &weights[..2 * COLUMNS]);
    assert_eq!(fused_y, reference_y);
    assert_eq!(fused_g, reference_g);
}

#[test]
fn batch_norm_statistics_are_the_batch_moments() {
    let x: Vec<f32> =
        common::random_values(12, ROWS * COLUMNS).iter().map(|&v| 3.0 * v as f32 + 1.0).collect();
    let input: Matrix<Cpu> = device().tensor_from_vec(x.clone(), (ROWS, COLUMNS));
    let (output, statistics) = fused::batch_norm_train(
        input,
        &vector(&[1.0; COLUMNS]),
        &vector(&[0.0; COLUMNS]),
        1e-5,
        Activation::Identity,
    );
    let output = output.as_vec();
    for column in 0..COLUMNS {
        let values: Vec<f64> = (0..ROWS).map(|row| f64::from(x[row * COLUMNS + column])).collect();
        let mean = values.iter().sum::<f64>() / ROWS as f64;
        let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / ROWS as f64;
        assert!((f64::from(statistics.mean[column]) - mean).abs() < 1e-5);
        assert!((f64::from(statistics.variance[column]) - variance).abs() < 1e-4);
        let normalized: Vec<f64> =
            (0..ROWS).map(|row| f64::from(output[row * COLUMNS + column])).collect();
        let normalized_mean = normalized.iter().sum::<f64>() / ROWS as f64;
        let normalized_variance = normalized.iter().map(|v| v * v).sum::<f64>() / ROWS as f64;
        assert!(normalized_mean.abs() < 1e-5 && (normalized_variance - 1.0).abs() < 1e-3);
    }
}
