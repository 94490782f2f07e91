//! The LIMP network: PointNet encoder (optional spatial transform) and MLP decoder.
//!
//! This is based on: Qi et al., "PointNet: Deep Learning on Point Sets for 3D Classification
//! and Segmentation" (CVPR 2017) for the encoder, and the supplementary material of Cosmo et al.,
//! "LIMP" (ECCV 2020) for the sizes and the decoder.
//!
//! Shapes are processed as `(B·N, 3)` matrices (the points of shape b are rows `b·N..(b+1)·N`),
//! so every per-point layer is one matrix product over all points of the batch.

use dfdx::nn::tensor_collection::{ModuleVisitor, TensorCollection};
use dfdx::prelude::*;
use rand_chacha::ChaCha8Rng;

use crate::config::ModelConfig;
use crate::layers::{Dense, LayerSpec, LayerStack, RunOptions};
use crate::memory::tensor_from_host;
use crate::ops::{Activation, Matrix, ModelDevice};

/// The layer specs of every stack, derived from a [`ModelConfig`].
#[derive(Clone, Debug, PartialEq)]
pub struct NetworkSpecs {
    /// Spatial transform per-point layers (empty without a transform).
    pub transform_points: Vec<LayerSpec>,
    /// Spatial transform FC layers.
    pub transform_fc: Vec<LayerSpec>,
    /// Input width of the transform's final 9-wide layer (0 without a transform).
    pub transform_out_inputs: usize,
    /// Encoder per-point layers.
    pub encoder_points: Vec<LayerSpec>,
    /// Encoder FC layers.
    pub encoder_fc: Vec<LayerSpec>,
    /// Input width of the μ and log-variance heads.
    pub head_inputs: usize,
    /// Decoder hidden layers.
    pub decoder_hidden: Vec<LayerSpec>,
    /// Input width of the decoder's output layer.
    pub decoder_out_inputs: usize,
    /// Latent width L.
    pub latent: usize,
    /// Points per shape N.
    pub num_points: usize,
}

fn chain(
    inputs: usize,
    widths: &[usize],
    batch_norm: bool,
    activation: Activation,
) -> (Vec<LayerSpec>, usize) {
    let mut width = inputs;
    let specs = widths
        .iter()
        .map(|&outputs| {
            let spec = LayerSpec { inputs: width, outputs, batch_norm, activation };
            width = outputs;
            spec
        })
        .collect();
    (specs, width)
}

impl NetworkSpecs {
    /// The specs of a (valid) config.
    pub fn new(config: &ModelConfig) -> Self {
        let encoder = &config.encoder;
        let norm = encoder.batch_norm;
        let (transform_points, transform_fc, transform_out_inputs) =
            match &encoder.spatial_transform {
                Some(transform) => {
                    let (points, width) = chain(3, &transform.point_widths, norm, Activation::Relu);
                    let (fc, width) = chain(width, &transform.fc_widths, norm, Activation::Relu);
                    (points, fc, width)
                }
                None => (Vec::new(), Vec::new(), 0),
            };
        let (encoder_points, width) = chain(3, &encoder.point_widths, norm, Activation::Relu);
        let (encoder_fc, head_inputs) = chain(width, &encoder.fc_widths, norm, Activation::Relu);
        let latent = config.latent.total();
        let decoder = &config.decoder;
        let (decoder_hidden, decoder_out_inputs) = chain(
            latent,
            &decoder.hidden_widths,
            decoder.batch_norm,
            Activation::LeakyRelu(decoder.leaky_relu_slope),
        );
        Self {
            transform_points,
            transform_fc,
            transform_out_inputs,
            encoder_points,
            encoder_fc,
            head_inputs,
            decoder_hidden,
            decoder_out_inputs,
            latent,
            num_points: config.num_points,
        }
    }

    /// Whether the encoder has a spatial transform.
    pub fn has_transform(&self) -> bool {
        !self.transform_points.is_empty()
    }
}

/// PointNet spatial transform: predicts a 3×3 matrix per shape, starting at the identity.
#[derive(Clone, Debug)]
pub struct SpatialTransform<D: Storage<f32>> {
    /// Per-point layers.
    pub points: LayerStack<D>,
    /// FC layers after the max-pool.
    pub fc: LayerStack<D>,
    /// Final layer to 9 values, zero-initialized (the identity is added outside it).
    pub out: Dense<D>,
}

impl<D: ModelDevice> TensorCollection<f32, D> for SpatialTransform<D> {
    type To<E2: Dtype, D2: Device<E2>> = ();

    fn iter_tensors<V: ModuleVisitor<Self, f32, D>>(visitor: &mut V) -> Result<Option<()>, V::Err> {
        visitor.visit_fields(
            (
                Self::module("points", |s| &s.points, |s| &mut s.points),
                Self::module("fc", |s| &s.fc, |s| &mut s.fc),
                Self::module("out", |s| &s.out, |s| &mut s.out),
            ),
            |_| (),
        )
    }
}

/// PointNet encoder with μ and log-variance heads.
#[derive(Clone, Debug)]
pub struct Encoder<D: Storage<f32>> {
    /// Spatial transform (empty tensors when the config has none).
    pub transform: SpatialTransform<D>,
    /// Per-point shared layers.
    pub points: LayerStack<D>,
    /// FC layers after the max-pool.
    pub fc: LayerStack<D>,
    /// μ head (L outputs).
    pub mean_head: Dense<D>,
    /// log σ² head (L outputs).
    pub log_variance_head: Dense<D>,
}

impl<D: ModelDevice> TensorCollection<f32, D> for Encoder<D> {
    type To<E2: Dtype, D2: Device<E2>> = ();

    fn iter_tensors<V: ModuleVisitor<Self, f32, D>>(visitor: &mut V) -> Result<Option<()>, V::Err> {
        visitor.visit_fields(
            (
                Self::module("transform", |s| &s.transform, |s| &mut s.transform),
                Self::module("points", |s| &s.points, |s| &mut s.points),
                Self::module("fc", |s| &s.fc, |s| &mut s.fc),
                Self::module("mean_head", |s| &s.mean_head, |s| &mut s.mean_head),
                Self::module(
                    "log_variance_head",
                    |s| &s.log_variance_head,
                    |s| &mut s.log_variance_head,
                ),
            ),
            |_| (),
        )
    }
}

/// MLP decoder to `3N` coordinates.
#[derive(Clone, Debug)]
pub struct Decoder<D: Storage<f32>> {
    /// Hidden layers (LeakyReLU).
    pub hidden: LayerStack<D>,
    /// Output layer to `3N` (no activation).
    pub out: Dense<D>,
}

impl<D: ModelDevice> TensorCollection<f32, D> for Decoder<D> {
    type To<E2: Dtype, D2: Device<E2>> = ();

    fn iter_tensors<V: ModuleVisitor<Self, f32, D>>(visitor: &mut V) -> Result<Option<()>, V::Err> {
        visitor.visit_fields(
            (
                Self::module("hidden", |s| &s.hidden, |s| &mut s.hidden),
                Self::module("out", |s| &s.out, |s| &mut s.out),
            ),
            |_| (),
        )
    }
}

/// The whole VAE's parameters. Tensor names (as in checkpoints) look like
/// `encoder.points.layer0.weight`, `encoder.fc.norm1.running_mean`, `decoder.out.bias`.
#[derive(Clone, Debug)]
pub struct VaeNetwork<D: Storage<f32>> {
    /// Encoder.
    pub encoder: Encoder<D>,
    /// Decoder.
    pub decoder: Decoder<D>,
}

impl<D: ModelDevice> TensorCollection<f32, D> for VaeNetwork<D> {
    type To<E2: Dtype, D2: Device<E2>> = ();

    fn iter_tensors<V: ModuleVisitor<Self, f32, D>>(visitor: &mut V) -> Result<Option<()>, V::Err> {
        visitor.visit_fields(
            (
                Self::module("encoder", |s| &s.encoder, |s| &mut s.encoder),
                Self::module("decoder", |s| &s.decoder, |s| &mut s.decoder),
            ),
            |_| (),
        )
    }
}

impl<D: ModelDevice> VaeNetwork<D> {
    /// A freshly initialized network; every random draw comes from `rng`.
    pub fn new(device: &D, specs: &NetworkSpecs, rng: &mut ChaCha8Rng) -> Self {
        let transform = SpatialTransform {
            points: LayerStack::new(device, &specs.transform_points, rng),
            fc: LayerStack::new(device, &specs.transform_fc, rng),
            out: if specs.has_transform() {
                Dense::zeros(device, specs.transform_out_inputs, 9)
            } else {
                Dense::empty(device)
            },
        };
        let encoder = Encoder {
            transform,
            points: LayerStack::new(device, &specs.encoder_points, rng),
            fc: LayerStack::new(device, &specs.encoder_fc, rng),
            mean_head: Dense::new(device, specs.head_inputs, specs.latent, true, rng),
            log_variance_head: Dense::new(device, specs.head_inputs, specs.latent, true, rng),
        };
        let decoder = Decoder {
            hidden: LayerStack::new(device, &specs.decoder_hidden, rng),
            out: Dense::new(device, specs.decoder_out_inputs, 3 * specs.num_points, true, rng),
        };
        Self { encoder, decoder }
    }

    /// The spatial transform's 3×3 matrices `(B, 9)` (row-major; points are row vectors, so a
    /// point p maps to `p · T`). `points` is `(B·N, 3)`.
    pub fn spatial_transform<T: Tape<f32, D>>(
        &mut self,
        points: Matrix<D, T>,
        batch: usize,
        specs: &NetworkSpecs,
        run: &RunOptions,
    ) -> Matrix<D, T> {
        assert!(specs.has_transform(), "the config has no spatial transform");
        let transform = &mut self.encoder.transform;
        let features = transform.points.forward(points, &specs.transform_points, run);
        let pooled = D::max_pool_points(features, batch, specs.num_points, run.kernels);
        let hidden = transform.fc.forward(pooled, &specs.transform_fc, run);
        let raw = transform.out.forward(hidden, Activation::Identity, run.kernels);
        let identity: Vec<f32> =
            (0..batch).flat_map(|_| [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]).collect();
        let identity = tensor_from_host(raw.device(), &identity, (batch, 9));
        raw + identity
    }

    /// Encodes `(B·N, 3)` points into `(μ, log σ²)`, each `(B, L)`.
    pub fn encode<T: Tape<f32, D>>(
        &mut self,
        points: Matrix<D, T>,
        batch: usize,
        specs: &NetworkSpecs,
        run: &RunOptions,
    ) -> (Matrix<D, T>, Matrix<D, T>) {
        let n = specs.num_points;
        assert_eq!(*points.shape(), (batch * n, 3), "points must be (B·N, 3)");
        let points = if specs.has_transform() {
            let matrices = self.spatial_transform(points.retaped::<T>(), batch, specs, run);
            let matrices = matrices.reshape_like(&(batch, 3, 3));
            points.reshape_like(&(batch, n, 3)).matmul(matrices).reshape_like(&(batch * n, 3))
        } else {
            points
        };
        let encoder = &mut self.encoder;
        let features = encoder.points.forward(points, &specs.encoder_points, run);
        let pooled = D::max_pool_points(features, batch, n, run.kernels);
        let hidden = encoder.fc.forward(pooled, &specs.encoder_fc, run);
        let mean =
            encoder.mean_head.forward(hidden.retaped::<T>(), Activation::Identity, run.kernels);
        let log_variance =
            encoder.log_variance_head.forward(hidden, Activation::Identity, run.kernels);
        (mean, log_variance)
    }

    /// Decodes `(M, L)` codes into `(M, 3N)` coordinates (point-major: x, y, z of point 0, ...).
    pub fn decode<T: Tape<f32, D>>(
        &mut self,
        codes: Matrix<D, T>,
        specs: &NetworkSpecs,
        run: &RunOptions,
    ) -> Matrix<D, T> {
        assert_eq!(codes.shape().1, specs.latent, "codes must be (M, L)");
        let decoder = &mut self.decoder;
        let hidden = decoder.hidden.forward(codes, &specs.decoder_hidden, run);
        decoder.out.forward(hidden, Activation::Identity, run.kernels)
    }
}
