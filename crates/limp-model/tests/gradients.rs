//! Gradients of every network tensor (and of the input points) against central finite
//! differences, for fused and reference kernels and for train and eval modes; fused vs reference
//! kernels; and the external-gradient bridge (custom op, surrogate) vs the same loss in-graph.

mod common;

use std::convert::Infallible;

use dfdx::prelude::*;
use limp_model::checkpoint::{collect_gradients, collect_tensors, restore_tensors};
use limp_model::ops::Matrix;
use limp_model::{BridgeMethod, DfdxVae, Kernels, Mode, ModelDevice, ShapeCodec, TrainingOptions};

const BATCH: usize = 8;
const POINTS: usize = 10;

/// How the decoded positions' loss `Σ w ⊙ x` enters the graph.
#[derive(Clone, Copy, PartialEq)]
enum LossPath {
    Bridge(BridgeMethod),
    InGraph,
}

struct Setup {
    model: DfdxVae,
    points: Vec<[f32; 3]>,
    noise: Vec<f32>,
    weights: Vec<f64>,
}

fn setup(kernels: Kernels, mode: Mode) -> Setup {
    let config = common::tiny_config(POINTS, true, true);
    let mut model =
        DfdxVae::new(config, TrainingOptions { seed: 7, ..Default::default() }).unwrap();
    model.set_kernels(kernels);
    let points = common::random_points(11, BATCH * POINTS);
    // Move the batch-norm running statistics away from (0, 1) before any eval-mode check.
    model.encode(&points).unwrap();
    model.set_mode(mode);
    // The spatial transform's last layer starts at zero, which hides its inner layers'
    // gradients; give it small random weights so every tensor's gradient is exercised.
    let mut tensors = collect_tensors(model.network());
    for (index, tensor) in tensors.iter_mut().enumerate() {
        if tensor.name.starts_with("encoder.transform.out.") {
            let values = common::random_values(100 + index as u64, tensor.values.len());
            tensor.values = values.iter().map(|v| 0.1 * *v as f32).collect();
        }
    }
    restore_tensors(model.network_mut(), &tensors).unwrap();
    let latent = model.config().latent.total();
    let noise = common::random_values(12, BATCH * latent).iter().map(|&v| v as f32).collect();
    let weights = common::random_values(13, BATCH * POINTS * 3);
    Setup { model, points, noise, weights }
}

/// The VAE loss `Σ w ⊙ decode(μ + σ ε) + KL(μ, logvar)` on a tape, and the same in f64 on the
/// host from the f32 forward values.
fn forward<T: Tape<f32, Cpu>>(
    setup: &mut Setup,
    input: Matrix<Cpu, T>,
    path: LossPath,
) -> (Tensor<(), f32, Cpu, T>, f64) {
    let specs = setup.model.specs().clone();
    let run = setup.model.run_options();
    let device = setup.model.device().clone();
    let latent = specs.latent;
    let (mean, log_variance) = setup.model.network_mut().encode(input, BATCH, &specs, &run);
    let (mean_values, log_variance_values) = (mean.as_vec(), log_variance.as_vec());
    let noise = device.tensor_from_vec(setup.noise.clone(), (BATCH, latent));
    let codes = mean.retaped::<T>() + (log_variance.retaped::<T>() * 0.5).exp() * noise;
    let kl = ((log_variance.retaped::<T>().exp() + mean.square() - log_variance) - 1.0)
        .mean::<(), Axes2<0, 1>>()
        * 0.5;
    let kl_host: f64 = mean_values
        .iter()
        .zip(&log_variance_values)
        .map(|(&m, &l)| {
            let (m, l) = (f64::from(m), f64::from(l));
            l.exp() + m * m - 1.0 - l
        })
        .sum::<f64>()
        * 0.5
        / (BATCH * latent) as f64;
    let decoded = setup.model.network_mut().decode(codes, &specs, &run);
    let weights = setup.weights.clone();
    let external_host: f64 =
        decoded.as_vec().iter().zip(&weights).map(|(&x, w)| f64::from(x) * w).sum();
    let external = match path {
        LossPath::Bridge(method) => {
            let (tensor, value) = <Cpu as ModelDevice>::external_loss(
                decoded,
                |x: &[f64]| {
                    Ok::<_, Infallible>((
                        x.iter().zip(&weights).map(|(x, w)| x * w).sum(),
                        weights.clone(),
                    ))
                },
                method,
            )
            .unwrap();
            assert!((value - external_host).abs() < 1e-9 * (1.0 + value.abs()));
            tensor
        }
        LossPath::InGraph => {
            let shape = *decoded.shape();
            let weights: Vec<f32> = weights.iter().map(|&w| w as f32).collect();
            (decoded * device.tensor_from_vec(weights, shape)).sum::<(), Axes2<0, 1>>()
        }
    };
    (external + kl, external_host + kl_host)
}

fn host_loss(setup: &mut Setup) -> f64 {
    let input = setup
        .model
        .device()
        .tensor_from_vec(setup.points.iter().flatten().copied().collect(), (BATCH * POINTS, 3));
    forward(setup, input, LossPath::Bridge(BridgeMethod::CustomOp)).1
}

/// (tensor name, gradient) for every trainable tensor, then `input` for the points.
fn analytic_gradients(setup: &mut Setup, path: LossPath) -> Vec<(String, Vec<f32>)> {
    let input: Matrix<Cpu> = setup
        .model
        .device()
        .tensor_from_vec(setup.points.iter().flatten().copied().collect(), (BATCH * POINTS, 3));
    // A leaky gradient set keeps the input's gradient after backward.
    let (loss, _) = forward(setup, input.clone().traced(Gradients::leaky()), path);
    let gradients = loss.backward();
    let mut out: Vec<(String, Vec<f32>)> = collect_gradients(setup.model.network(), &gradients)
        .into_iter()
        .map(|tensor| (tensor.name, tensor.values))
        .collect();
    out.push(("input".into(), gradients.get(&input).as_vec()));
    out
}

/// Central differences along two seeded unit directions per tensor (f64 loss on the host).
fn check_against_finite_differences(
    kernels: Kernels,
    mode: Mode,
    step: f64,
    relative: f64,
    absolute: f64,
) {
    let mut setup = setup(kernels, mode);
    let analytic = analytic_gradients(&mut setup, LossPath::Bridge(BridgeMethod::CustomOp));
    let original = collect_tensors(setup.model.network());
    let original_points = setup.points.clone();
    let mut checked = 0;
    let mut failures = Vec::new();
    for (index, (name, gradient)) in analytic.iter().enumerate() {
        for direction_seed in 0..2u64 {
            let mut direction =
                common::random_values(1000 + 10 * index as u64 + direction_seed, gradient.len());
            let norm = direction.iter().map(|d| d * d).sum::<f64>().sqrt();
            direction.iter_mut().for_each(|d| *d /= norm);
            let predicted: f64 =
                gradient.iter().zip(&direction).map(|(&g, d)| f64::from(g) * d).sum();
            let evaluate = |sign: f64, setup: &mut Setup| {
                if name == "input" {
                    let mut flat: Vec<f32> = original_points.iter().flatten().copied().collect();
                    flat.iter_mut()
                        .zip(&direction)
                        .for_each(|(x, d)| *x += (sign * step * d) as f32);
                    setup.points = flat.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
                } else {
                    let mut tensors = original.clone();
                    let tensor = tensors.iter_mut().find(|tensor| &tensor.name == name).unwrap();
                    tensor
                        .values
                        .iter_mut()
                        .zip(&direction)
                        .for_each(|(x, d)| *x += (sign * step * d) as f32);
                    restore_tensors(setup.model.network_mut(), &tensors).unwrap();
                }
                let loss = host_loss(setup);
                setup.points = original_points.clone();
                restore_tensors(setup.model.network_mut(), &original).unwrap();
                loss
            };
            let finite_difference =
                (evaluate(1.0, &mut setup) - evaluate(-1.0, &mut setup)) / (2.0 * step);
            let tolerance = relative * predicted.abs() + absolute;
            if (finite_difference - predicted).abs() > tolerance {
                failures.push(format!("{kernels:?} {mode:?} {name}: finite difference {finite_difference} vs analytic {predicted}"));
            }
            checked += 1;
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Every layer kind is present: transform, per-point, FC, heads, decoder; weights, biases, BN.
    assert!(analytic.iter().any(|(name, _)| name == "encoder.transform.points.norm1.scale"));
    assert!(analytic.iter().any(|(name, _)| name == "decoder.hidden.norm0.shift"));
    assert!(analytic.iter().any(|(name, _)| name == "encoder.log_variance_head.bias"));
    assert!(checked >= 2 * 25, "only {checked} directional checks");
}

// Tolerances. The network runs in f32, so a loss evaluation carries rounding noise of about
// 1e-7 × Σ|w ⊙ x| ≈ 2e-5 here; a central difference with step h turns that into ≈ 2e-5 / 2h.
// In eval mode the map is smooth on the scale h = 2e-3 (noise ≈ 5e-3 · scale of the loss is not
// reached): 3 % relative + 3e-4 absolute. In train mode, batch statistics over 8 rows make the
// map strongly curved and kinked (ReLU after normalization, max-pool winners), so h must be small
// (3e-4; FD converges to the analytic value as h shrinks until f32 noise takes over, which was
// checked by hand for h = 1e-2 … 1e-4) and the tolerance is 10 % relative + 1.5e-2 absolute.
// The elementwise per-layer checks in `kernels.rs` are the tight ones.

#[test]
fn eval_mode_gradients_match_finite_differences() {
    check_against_finite_differences(Kernels::Fused, Mode::Eval, 2e-3, 3e-2, 3e-4);
}

#[test]
fn fused_train_mode_gradients_match_finite_differences() {
    check_against_finite_differences(Kernels::Fused, Mode::Train, 3e-4, 1e-1, 1.5e-2);
}

#[test]
fn reference_train_mode_gradients_match_finite_differences() {
    check_against_finite_differences(Kernels::Reference, Mode::Train, 3e-4, 1e-1, 1.5e-2);
}

#[test]
fn fused_and_reference_kernels_agree() {
    let mut fused = setup(Kernels::Fused, Mode::Train);
    let mut reference = setup(Kernels::Reference, Mode::Train);
    let (loss_fused, loss_reference) = (host_loss(&mut fused), host_loss(&mut reference));
    assert!(
        (loss_fused - loss_reference).abs() < 1e-5 * (1.0 + loss_fused.abs()),
        "{loss_fused} vs {loss_reference}"
    );
    let a = analytic_gradients(&mut fused, LossPath::Bridge(BridgeMethod::CustomOp));
    let b = analytic_gradients(&mut reference, LossPath::Bridge(BridgeMethod::CustomOp));
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        let difference = common::max_relative_difference(x, y, 1e-3);
        assert!(difference < 1e-3, "{name}: fused vs reference gradients differ by {difference}");
    }
}

#[test]
fn bridge_methods_give_the_in_graph_gradients() {
    let mut setup = setup(Kernels::Fused, Mode::Train);
    let in_graph = analytic_gradients(&mut setup, LossPath::InGraph);
    for method in [BridgeMethod::CustomOp, BridgeMethod::Surrogate] {
        let bridged = analytic_gradients(&mut setup, LossPath::Bridge(method));
        assert_eq!(bridged.len(), in_graph.len());
        for ((name, x), (_, y)) in bridged.iter().zip(&in_graph) {
            let difference = common::max_relative_difference(x, y, 1e-4);
            assert!(
                difference < 1e-5,
                "{method:?} {name}: differs from the in-graph gradient by {difference}"
            );
        }
    }
}
