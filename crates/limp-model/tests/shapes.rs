//! Shapes for N = 1000 and N = 2500 from one binary (runtime sizes), the presets' parameter
//! counts, the spatial transform's identity start, and a property test over custom sizes.

mod common;

use limp_model::config::{DecoderConfig, EncoderConfig, SpatialTransformConfig};
use limp_model::{
    BoxError, DecodedShapes, DfdxVae, ExternalLossValue, LatentPlan, LatentSplit, Mode,
    ModelConfig, Preset, ShapeCodec, TrainingOptions,
};
use proptest::prelude::*;

fn zero_loss(decoded: &DecodedShapes<'_>) -> Result<ExternalLossValue, BoxError> {
    Ok(ExternalLossValue {
        value: 0.0,
        positions_gradient: vec![[0.0; 3]; decoded.positions.len()],
    })
}

/// Trainable scalars of a config, counted from its definition: per-point and FC layers with
/// batch norm have a weight and (γ, β), without it a weight and a bias.
fn expected_parameters(config: &ModelConfig) -> usize {
    let stack = |inputs: usize, widths: &[usize], norm: bool| {
        let mut width = inputs;
        let mut count = 0;
        for &outputs in widths {
            count += width * outputs + if norm { 2 * outputs } else { outputs };
            width = outputs;
        }
        (count, width)
    };
    let norm = config.encoder.batch_norm;
    let mut total = 0;
    if let Some(transform) = &config.encoder.spatial_transform {
        let (points, width) = stack(3, &transform.point_widths, norm);
        let (fc, width) = stack(width, &transform.fc_widths, norm);
        total += points + fc + width * 9 + 9;
    }
    let (points, width) = stack(3, &config.encoder.point_widths, norm);
    let (fc, width) = stack(width, &config.encoder.fc_widths, norm);
    let latent = config.latent.total();
    total += points + fc + 2 * (width * latent + latent);
    let (hidden, width) = stack(latent, &config.decoder.hidden_widths, config.decoder.batch_norm);
    total + hidden + width * 3 * config.num_points + 3 * config.num_points
}

fn small_widths(num_points: usize) -> ModelConfig {
    let mut config = ModelConfig::preset(Preset::Small, num_points);
    config.encoder.spatial_transform =
        Some(SpatialTransformConfig { point_widths: vec![8, 16], fc_widths: vec![8] });
    config
}

#[test]
fn one_binary_runs_n_1000_and_n_2500() {
    for num_points in [1000, 2500] {
        let config = small_widths(num_points);
        let mut model = DfdxVae::new(config.clone(), TrainingOptions::default()).unwrap();
        assert_eq!(model.num_trainable_parameters(), expected_parameters(&config));
        let batch = 2;
        let points = common::random_points(num_points as u64, batch * num_points);
        let encoding = model.encode(&points).unwrap();
        assert_eq!((encoding.batch, encoding.latent), (batch, 32));
        assert_eq!(encoding.mean.len(), batch * 32);
        assert_eq!(model.decode(&encoding.mean).unwrap().len(), batch * num_points);
        let report = model
            .train_step(&points, &LatentPlan::reconstructions(batch, 1.0), &mut zero_loss)
            .unwrap();
        assert!(report.kl.is_finite() && report.kl > 0.0);
    }
}

#[test]
fn presets_build_with_their_table_sizes() {
    for preset in [Preset::Faust, Preset::Coma, Preset::Small] {
        let config = ModelConfig::preset(preset, 1000);
        let mut model = DfdxVae::new(config.clone(), TrainingOptions::default()).unwrap();
        assert_eq!(model.num_trainable_parameters(), expected_parameters(&config), "{preset:?}");
        model.set_mode(Mode::Eval);
        let codes = vec![0.1; 2 * config.latent.total()];
        assert_eq!(model.decode(&codes).unwrap().len(), 2 * 1000);
    }
}

#[test]
fn spatial_transform_starts_at_the_identity() {
    let config = small_widths(50);
    let mut model = DfdxVae::new(config, TrainingOptions::default()).unwrap();
    let device = model.device().clone();
    let specs = model.specs().clone();
    for mode in [Mode::Train, Mode::Eval] {
        model.set_mode(mode);
        let run = model.run_options();
        let points = common::random_points(8, 3 * 50);
        let input = dfdx::prelude::TensorFromVec::tensor_from_vec(
            &device,
            points.iter().flatten().copied().collect(),
            (3 * 50, 3),
        );
        let matrices = model.network_mut().spatial_transform(input, 3, &specs, &run).as_vec();
        let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        assert_eq!(matrices, identity.repeat(3), "{mode:?}");
    }
}

fn widths(max_depth: usize) -> impl Strategy<Value = Vec<usize>> {
    proptest::collection::vec(1usize..6, 0..=max_depth)
}

prop_compose! {
    fn custom_config()(
        num_points in 1usize..20,
        intrinsic in 1usize..4,
        extrinsic in 1usize..3,
        transform in proptest::option::of((proptest::collection::vec(1usize..6, 1..3), widths(2))),
        point_widths in proptest::collection::vec(1usize..6, 1..3),
        fc_widths in widths(2),
        encoder_norm in any::<bool>(),
        hidden_widths in widths(3),
        decoder_norm in any::<bool>(),
        slope in 0.0f32..0.5,
    ) -> ModelConfig {
        ModelConfig {
            num_points,
            latent: LatentSplit { intrinsic, extrinsic },
            encoder: EncoderConfig {
                spatial_transform: transform.map(|(point_widths, fc_widths)| SpatialTransformConfig { point_widths, fc_widths }),
                point_widths,
                fc_widths,
                batch_norm: encoder_norm,
            },
            decoder: DecoderConfig { hidden_widths, leaky_relu_slope: slope, batch_norm: decoder_norm },
            batch_norm: Default::default(),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Any valid custom config survives TOML, builds with the parameter count of its
    /// definition, and maps B × N points to B × L codes and M × L codes to M × N points.
    #[test]
    fn custom_sizes_build_and_run(config in custom_config(), batch in 2usize..4, decoded in 2usize..4) {
        prop_assert_eq!(&ModelConfig::from_toml_str(&config.to_toml_string()).unwrap(), &config);
        let mut model = DfdxVae::new(config.clone(), TrainingOptions::default()).unwrap();
        prop_assert_eq!(model.num_trainable_parameters(), expected_parameters(&config));
        let points = common::random_points(1, batch * config.num_points);
        let encoding = model.encode(&points).unwrap();
        prop_assert_eq!(encoding.mean.len(), batch * config.latent.total());
        prop_assert!(encoding.mean.iter().chain(&encoding.log_variance).all(|v| v.is_finite()));
        let codes = vec![0.5; decoded * config.latent.total()];
        prop_assert_eq!(model.decode(&codes).unwrap().len(), decoded * config.num_points);
    }
}
