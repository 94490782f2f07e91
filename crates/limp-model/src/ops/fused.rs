//! Fused CPU kernels (custom dfdx ops): bias + activation, batch norm + activation, max-pool.
//!
//! Each forward copies its input to the host once (dfdx 0.13 has no zero-copy view of tensor
//! data), computes the output in one or two passes, and registers a backward closure with
//! `Tape::add_backward_op` that accumulates into the gradients of the input and the parameters.
//! Reductions are split into fixed chunks of rows summed in f64 and combined in order, so the
//! result is the same for every rayon thread count (checkpoint resume relies on that).

use dfdx::prelude::*;
use rayon::prelude::*;

use super::{Activation, BatchStatistics, Matrix, Vector};
use crate::memory::{HostBuffer, tensor_from_host};

/// Rows per parallel work item; fixed so that the summation order never depends on threads.
const ROW_CHUNK: usize = 256;

/// Copies a contiguous CPU tensor's data to a (pooled) host buffer.
pub(crate) fn host_copy<S: Shape, T>(tensor: &Tensor<S, f32, Cpu, T>) -> HostBuffer {
    let mut out = HostBuffer::new(tensor.shape().num_elements());
    tensor.copy_into(&mut out);
    out
}

/// Sums `per_row(row_index, row, accumulator)` over fixed chunks of rows into one f64 vector per
/// chunk, then adds the chunks in order (deterministic).
fn chunked_column_sums<F>(rows: usize, columns: usize, width: usize, per_row: F) -> Vec<f64>
where
    F: Fn(usize, &mut [f64]) + Sync,
{
    let chunks = rows.div_ceil(ROW_CHUNK);
    let partials: Vec<Vec<f64>> = (0..chunks)
        .into_par_iter()
        .map(|chunk| {
            let mut accumulator = vec![0.0f64; width];
            for row in chunk * ROW_CHUNK..((chunk + 1) * ROW_CHUNK).min(rows) {
                per_row(row, &mut accumulator);
            }
            accumulator
        })
        .collect();
    let mut total = vec![0.0f64; width];
    for partial in partials {
        for (sum, value) in total.iter_mut().zip(partial) {
            *sum += value;
        }
    }
    debug_assert!(width >= columns);
    total
}

/// `activation(x + bias)` with bias broadcast over rows; an empty bias adds nothing.
pub fn bias_activation<T: Tape<f32, Cpu>>(
    x: Matrix<Cpu, T>,
    bias: &Vector<Cpu>,
    activation: Activation,
) -> Matrix<Cpu, T> {
    let has_bias = bias.shape().0 != 0;
    if !has_bias && activation == Activation::Identity {
        return x;
    }
    let (x, mut tape) = x.contiguous().split_tape();
    let (rows, columns) = *x.shape();
    if has_bias {
        assert_eq!(bias.shape().0, columns, "bias width must match the columns");
    }
    let input = host_copy(&x);
    let bias_values = if has_bias { bias.as_vec() } else { vec![0.0; columns] };

    // === Forward: one pass over the rows.
    let mut output = HostBuffer::new(rows * columns);
    output.par_chunks_mut(ROW_CHUNK * columns).zip(input.par_chunks(ROW_CHUNK * columns)).for_each(
        |(output_chunk, input_chunk)| {
            for (output_row, input_row) in
                output_chunk.chunks_exact_mut(columns).zip(input_chunk.chunks_exact(columns))
            {
                for ((out, &value), &offset) in
                    output_row.iter_mut().zip(input_row).zip(&bias_values)
                {
                    *out = activation.value(value + offset);
                }
            }
        },
    );
    let y = tensor_from_host(x.device(), &output, (rows, columns));

    // === Backward: g_pre = g_y · act'(x + b); x̄ += g_pre; b̄ += Σ_rows g_pre.
    let (x_ghost, y_ghost, bias_ghost) = (x.ghost(), y.ghost(), bias.ghost());
    tape.add_backward_op(move |grads| {
        grads.try_alloc_for(&x_ghost)?;
        let upstream = std::mem::take(&mut **grads.get_or_alloc_mut(&y_ghost)?);
        let pre_gradient = |row: usize, column: usize| {
            let index = row * columns + column;
            upstream[index] * activation.derivative(input[index] + bias_values[column])
        };
        {
            let input_gradient: &mut [f32] = grads.get_or_alloc_mut(&x_ghost)?;
            input_gradient.par_chunks_mut(ROW_CHUNK * columns).enumerate().for_each(
                |(chunk, gradient_chunk)| {
                    for (local, gradient_row) in
                        gradient_chunk.chunks_exact_mut(columns).enumerate()
                    {
                        let row = chunk * ROW_CHUNK + local;
                        for (column, gradient) in gradient_row.iter_mut().enumerate() {
                            *gradient += pre_gradient(row, column);
                        }
                    }
                },
            );
        }
        if has_bias {
            let sums = chunked_column_sums(rows, columns, columns, |row, accumulator| {
                for column in 0..columns {
                    accumulator[column] += f64::from(pre_gradient(row, column));
                }
            });
            let bias_gradient: &mut [f32] = grads.get_or_alloc_mut(&bias_ghost)?;
            for (gradient, sum) in bias_gradient.iter_mut().zip(sums) {
                *gradient += sum as f32;
            }
        }
        **grads.get_or_alloc_mut(&y_ghost)? = upstream;
        Ok(())
    });
    y.put_tape(tape)
}

/// Training-mode batch norm over rows (biased variance), scale and shift, then the activation.
pub fn batch_norm_train<T: Tape<f32, Cpu>>(
    x: Matrix<Cpu, T>,
    scale: &Vector<Cpu>,
    shift: &Vector<Cpu>,
    epsilon: f32,
    activation: Activation,
) -> (Matrix<Cpu, T>, BatchStatistics) {
    let (x, mut tape) = x.contiguous().split_tape();
    let (rows, columns) = *x.shape();
    assert_eq!(scale.shape().0, columns, "scale width must match the columns");
    assert_eq!(shift.shape().0, columns, "shift width must match the columns");
    let input = host_copy(&x);
    let scale_values = scale.as_vec();
    let shift_values = shift.as_vec();

    // === Batch statistics: mean, then the variance around it (two passes for accuracy).
    // Per-row slices are cut to `n` so that the inner loops need no bounds checks.
    let n = columns;
    let sums = chunked_column_sums(rows, columns, columns, |row, accumulator| {
        let (accumulator, input_row) = (&mut accumulator[..n], &input[row * n..(row + 1) * n]);
        for column in 0..n {
            accumulator[column] += f64::from(input_row[column]);
        }
    });
    let mean: Vec<f32> = sums.iter().map(|sum| (sum / rows as f64) as f32).collect();
    let squares = chunked_column_sums(rows, columns, columns, |row, accumulator| {
        let (accumulator, input_row) = (&mut accumulator[..n], &input[row * n..(row + 1) * n]);
        let mean = &mean[..n];
        for column in 0..n {
            let centered = f64::from(input_row[column] - mean[column]);
            accumulator[column] += centered * centered;
        }
    });
    let variance: Vec<f32> = squares.iter().map(|sum| (sum / rows as f64) as f32).collect();
    let inverse_deviation: Vec<f32> =
        variance.iter().map(|variance| 1.0 / (variance + epsilon).sqrt()).collect();

    // === Normalize, scale, shift, activate.
    let mut output = HostBuffer::new(rows * columns);
    {
        let (mean, inverse_deviation) = (&mean[..n], &inverse_deviation[..n]);
        let (scale_values, shift_values) = (&scale_values[..n], &shift_values[..n]);
        output.par_chunks_mut(ROW_CHUNK * n).zip(input.par_chunks(ROW_CHUNK * n)).for_each(
            |(output_chunk, input_chunk)| {
                for (output_row, input_row) in
                    output_chunk.chunks_exact_mut(n).zip(input_chunk.chunks_exact(n))
                {
                    let (output_row, input_row) = (&mut output_row[..n], &input_row[..n]);
                    for column in 0..n {
                        let normalized =
                            (input_row[column] - mean[column]) * inverse_deviation[column];
                        output_row[column] = activation
                            .value(scale_values[column] * normalized + shift_values[column]);
                    }
                }
            },
        );
    }
    let y = tensor_from_host(x.device(), &output, (rows, columns));
    let statistics = BatchStatistics { mean: mean.clone(), variance };

    // === Backward: with x̂ = (x − μ)/σ and g = g_y · act'(γ x̂ + β):
    // γ̄ = Σ g x̂, β̄ = Σ g, x̄ = γ/σ · (g − β̄/R − x̂ γ̄/R).
    let (x_ghost, y_ghost) = (x.ghost(), y.ghost());
    let (scale_ghost, shift_ghost) = (scale.ghost(), shift.ghost());
    tape.add_backward_op(move |grads| {
        grads.try_alloc_for(&x_ghost)?;
        let upstream = std::mem::take(&mut **grads.get_or_alloc_mut(&y_ghost)?);
        // Every per-row slice is cut to `columns` so that the inner loops need no bounds checks.
        let n = columns;
        let (mean, inverse_deviation) = (&mean[..n], &inverse_deviation[..n]);
        let (scale_values, shift_values) = (&scale_values[..n], &shift_values[..n]);
        let sums = chunked_column_sums(rows, columns, 2 * columns, |row, accumulator| {
            let input_row = &input[row * n..(row + 1) * n];
            let upstream_row = &upstream[row * n..(row + 1) * n];
            let (shift_sums, scale_sums) = accumulator.split_at_mut(n);
            let (shift_sums, scale_sums) = (&mut shift_sums[..n], &mut scale_sums[..n]);
            for column in 0..n {
                let normalized = (input_row[column] - mean[column]) * inverse_deviation[column];
                let pre = scale_values[column] * normalized + shift_values[column];
                let gradient = upstream_row[column] * activation.derivative(pre);
                shift_sums[column] += f64::from(gradient);
                scale_sums[column] += f64::from(gradient * normalized);
            }
        });
        let shift_sum: Vec<f32> = sums[..columns].iter().map(|&sum| sum as f32).collect();
        let scale_sum: Vec<f32> = sums[columns..].iter().map(|&sum| sum as f32).collect();
        {
            let rows_f32 = rows as f32;
            let gain: Vec<f32> = scale_values
                .iter()
                .zip(inverse_deviation)
                .map(|(scale, inverse)| scale * inverse)
                .collect();
            let shift_mean: Vec<f32> = shift_sum.iter().map(|sum| sum / rows_f32).collect();
            let scale_mean: Vec<f32> = scale_sum.iter().map(|sum| sum / rows_f32).collect();
            let (gain, shift_mean, scale_mean) = (&gain[..n], &shift_mean[..n], &scale_mean[..n]);
            let input_gradient: &mut [f32] = grads.get_or_alloc_mut(&x_ghost)?;
            input_gradient
                .par_chunks_mut(ROW_CHUNK * n)
                .zip(input.par_chunks(ROW_CHUNK * n))
                .zip(upstream.par_chunks(ROW_CHUNK * n))
                .for_each(|((gradient_chunk, input_chunk), upstream_chunk)| {
                    for ((gradient_row, input_row), upstream_row) in gradient_chunk
                        .chunks_exact_mut(n)
                        .zip(input_chunk.chunks_exact(n))
                        .zip(upstream_chunk.chunks_exact(n))
                    {
                        let (gradient_row, input_row, upstream_row) =
                            (&mut gradient_row[..n], &input_row[..n], &upstream_row[..n]);
                        for column in 0..n {
                            let normalized =
                                (input_row[column] - mean[column]) * inverse_deviation[column];
                            let pre = scale_values[column] * normalized + shift_values[column];
                            let gradient = upstream_row[column] * activation.derivative(pre);
                            gradient_row[column] += gain[column]
                                * (gradient - shift_mean[column] - normalized * scale_mean[column]);
                        }
                    }
                });
        }
        {
            let scale_gradient: &mut [f32] = grads.get_or_alloc_mut(&scale_ghost)?;
            for (out, sum) in scale_gradient.iter_mut().zip(&scale_sum) {
                *out += sum;
            }
        }
        {
            let shift_gradient: &mut [f32] = grads.get_or_alloc_mut(&shift_ghost)?;
            for (out, sum) in shift_gradient.iter_mut().zip(&shift_sum) {
                *out += sum;
            }
        }
        **grads.get_or_alloc_mut(&y_ghost)? = upstream;
        Ok(())
    });
    (y.put_tape(tape), statistics)
}

/// Max over the points of each shape: `(batch·points, C) → (batch, C)`. The gradient goes to the
/// first maximal point (PyTorch's choice; dfdx's own max splits it among ties).
pub fn max_pool_points<T: Tape<f32, Cpu>>(
    x: Matrix<Cpu, T>,
    batch: usize,
    points: usize,
) -> Matrix<Cpu, T> {
    let (x, mut tape) = x.contiguous().split_tape();
    let (rows, channels) = *x.shape();
    assert_eq!(rows, batch * points, "rows must be batch × points");
    assert!(points > 0, "max-pool needs at least one point");
    let input = host_copy(&x);

    // === Forward: per shape, a running maximum over its points.
    let mut output = HostBuffer::new(batch * channels);
    let mut winners = vec![0u32; batch * channels];
    output.par_chunks_mut(channels).zip(winners.par_chunks_mut(channels)).enumerate().for_each(
        |(shape, (maximum, winner))| {
            let block = &input[shape * points * channels..(shape + 1) * points * channels];
            maximum.copy_from_slice(&block[..channels]);
            for (point, row) in block.chunks_exact(channels).enumerate().skip(1) {
                for column in 0..channels {
                    if row[column] > maximum[column] {
                        maximum[column] = row[column];
                        winner[column] = point as u32;
                    }
                }
            }
        },
    );
    let y = tensor_from_host(x.device(), &output, (batch, channels));

    // === Backward: each output's gradient goes to its winning point.
    let (x_ghost, y_ghost) = (x.ghost(), y.ghost());
    tape.add_backward_op(move |grads| {
        grads.try_alloc_for(&x_ghost)?;
        let upstream = std::mem::take(&mut **grads.get_or_alloc_mut(&y_ghost)?);
        {
            let input_gradient: &mut [f32] = grads.get_or_alloc_mut(&x_ghost)?;
            input_gradient
                .par_chunks_mut(points * channels)
                .zip(upstream.par_chunks(channels))
                .zip(winners.par_chunks(channels))
                .for_each(|((block, gradient), winner)| {
                    for column in 0..channels {
                        block[winner[column] as usize * channels + column] += gradient[column];
                    }
                });
        }
        **grads.get_or_alloc_mut(&y_ghost)? = upstream;
        Ok(())
    });
    y.put_tape(tape)
}
