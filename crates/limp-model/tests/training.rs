//! Training behaviour: Adam steps reduce a reconstruction loss on a fixed toy set; the latent
//! plan decodes exactly the combinations it describes; bad inputs are errors, not panics.

mod common;

use limp_model::{
    BoxError, DecodedCode, DecodedShapes, DfdxVae, ExternalLossValue, LatentPlan, Mode, ModelError,
    ShapeCodec, TrainingOptions,
};

const POINTS: usize = 32;
const BATCH: usize = 4;

/// Mean squared error of every decoded shape to the matching batch shape.
fn reconstruction_loss(
    targets: Vec<[f32; 3]>,
) -> impl FnMut(&DecodedShapes<'_>) -> Result<ExternalLossValue, BoxError> {
    move |shapes: &DecodedShapes<'_>| {
        let count = (shapes.positions.len() * 3) as f64;
        let mut value = 0.0;
        let gradient = shapes
            .positions
            .iter()
            .zip(&targets)
            .map(|(point, target)| {
                let mut g = [0.0; 3];
                for k in 0..3 {
                    let difference = point[k] - f64::from(target[k]);
                    value += difference * difference / count;
                    g[k] = 2.0 * difference / count;
                }
                g
            })
            .collect();
        Ok(ExternalLossValue { value, positions_gradient: gradient })
    }
}

/// Four toy shapes: noisy spheres of different radii.
fn toy_set() -> Vec<[f32; 3]> {
    let noise = common::random_points(21, BATCH * POINTS);
    (0..BATCH * POINTS)
        .map(|index| {
            let (shape, point) = (index / POINTS, index % POINTS);
            let radius = 0.5 + 0.25 * shape as f32;
            let theta = point as f32 * 2.399;
            let z = 1.0 - 2.0 * (point as f32 + 0.5) / POINTS as f32;
            let ring = (1.0 - z * z).sqrt();
            let n = noise[index];
            [
                radius * ring * theta.cos() + 0.02 * n[0],
                radius * ring * theta.sin() + 0.02 * n[1],
                radius * z + 0.02 * n[2],
            ]
        })
        .collect()
}

#[test]
fn adam_steps_reduce_the_reconstruction_loss() {
    let options = TrainingOptions {
        seed: 5,
        adam: limp_model::AdamConfig { learning_rate: 3e-3, ..Default::default() },
    };
    let mut model = DfdxVae::new(common::tiny_config(POINTS, false, false), options).unwrap();
    let shapes = toy_set();
    let mut loss = reconstruction_loss(shapes.clone());
    let plan = LatentPlan::reconstructions(BATCH, 1e-3);
    let first = model.train_step(&shapes, &plan, &mut loss).unwrap();
    let mut last = first;
    for _ in 0..60 {
        last = model.train_step(&shapes, &plan, &mut loss).unwrap();
    }
    assert_eq!(last.step, 61);
    assert!(last.external_loss < 0.3 * first.external_loss, "{first:?} → {last:?}");
    assert!((last.total - (last.external_loss + 1e-3 * last.kl)).abs() < 1e-12);
}

#[test]
fn the_plan_decodes_the_combinations_it_describes() {
    let mut model =
        DfdxVae::new(common::tiny_config(POINTS, true, false), TrainingOptions::default()).unwrap();
    let shapes = toy_set();
    model.encode(&shapes).unwrap();
    // Eval mode: z = μ and running statistics, so the step's decodings are reproducible outside it.
    model.set_mode(Mode::Eval);
    let encoding = model.encode(&shapes).unwrap();
    let split = model.latent_split();
    let latent = split.total();
    let code = |item: usize| &encoding.mean[item * latent..(item + 1) * latent];
    let plan = LatentPlan {
        decoded: vec![
            DecodedCode::interpolation(0, 1, 0.25),
            DecodedCode::intrinsic_interpolation(2, 3, 0.5),
            DecodedCode::extrinsic_interpolation(1, 3, 0.75),
            DecodedCode::swap(3, 0),
        ],
        kl_weight: 0.0,
    };
    let mut expected_codes = Vec::new();
    for decoded in &plan.decoded {
        for column in 0..latent {
            let terms = if split.intrinsic_range().contains(&column) {
                &decoded.intrinsic
            } else {
                &decoded.extrinsic
            };
            expected_codes
                .push(terms.iter().map(|&(item, weight)| weight * code(item)[column]).sum::<f32>());
        }
    }
    let expected = model.decode(&expected_codes).unwrap();
    let mut seen = Vec::new();
    let mut capture = |decoded: &DecodedShapes<'_>| -> Result<ExternalLossValue, BoxError> {
        assert_eq!((decoded.num_shapes, decoded.num_points), (4, POINTS));
        seen = decoded.positions.to_vec();
        Ok(ExternalLossValue {
            value: 0.0,
            positions_gradient: vec![[0.0; 3]; decoded.positions.len()],
        })
    };
    model.train_step(&shapes, &plan, &mut capture).unwrap();
    assert_eq!(seen.len(), expected.len());
    for (got, want) in seen.iter().zip(&expected) {
        for k in 0..3 {
            assert!((got[k] - f64::from(want[k])).abs() < 1e-5, "{got:?} vs {want:?}");
        }
    }
}

#[test]
fn bad_inputs_are_errors() {
    let mut model =
        DfdxVae::new(common::tiny_config(POINTS, false, false), TrainingOptions::default())
            .unwrap();
    let shapes = toy_set();
    let mut zero = |decoded: &DecodedShapes<'_>| -> Result<ExternalLossValue, BoxError> {
        Ok(ExternalLossValue {
            value: 0.0,
            positions_gradient: vec![[0.0; 3]; decoded.positions.len()],
        })
    };
    let plan = LatentPlan::reconstructions(BATCH, 1.0);
    assert!(matches!(
        model.encode(&shapes[..POINTS + 1]),
        Err(ModelError::WrongLength { found: 33, .. })
    ));
    assert!(matches!(model.encode(&shapes[..POINTS]), Err(ModelError::BatchTooSmall { batch: 1 })));
    let mut with_nan = shapes.clone();
    with_nan[40][1] = f32::NAN;
    assert!(matches!(model.encode(&with_nan), Err(ModelError::NonFinite { index: 121, .. })));
    assert!(matches!(model.decode(&[0.0; 7]), Err(ModelError::WrongLength { .. })));
    let bad_plan = LatentPlan { decoded: vec![DecodedCode::reconstruction(BATCH)], kl_weight: 1.0 };
    assert!(matches!(
        model.train_step(&shapes, &bad_plan, &mut zero),
        Err(ModelError::InvalidPlan { entry: 0, .. })
    ));
    let empty_block = LatentPlan {
        decoded: vec![DecodedCode { intrinsic: vec![(0, 1.0)], extrinsic: vec![] }],
        kl_weight: 1.0,
    };
    assert!(matches!(
        model.train_step(&shapes, &empty_block, &mut zero),
        Err(ModelError::InvalidPlan { .. })
    ));
    let mut failing = |_: &DecodedShapes<'_>| -> Result<ExternalLossValue, BoxError> {
        Err("geodesics failed".into())
    };
    let error = model.train_step(&shapes, &plan, &mut failing).unwrap_err();
    assert!(error.to_string().contains("geodesics failed"), "{error}");
    let mut short = |_: &DecodedShapes<'_>| -> Result<ExternalLossValue, BoxError> {
        Ok(ExternalLossValue { value: 1.0, positions_gradient: vec![[0.0; 3]; 3] })
    };
    assert!(matches!(
        model.train_step(&shapes, &plan, &mut short),
        Err(ModelError::WrongLength { found: 3, .. })
    ));
    let mut infinite = |decoded: &DecodedShapes<'_>| -> Result<ExternalLossValue, BoxError> {
        Ok(ExternalLossValue {
            value: f64::INFINITY,
            positions_gradient: vec![[0.0; 3]; decoded.positions.len()],
        })
    };
    assert!(matches!(
        model.train_step(&shapes, &plan, &mut infinite),
        Err(ModelError::NonFinite { .. })
    ));
    // After all those failures a good step still works.
    assert_eq!(model.train_step(&shapes, &plan, &mut zero).unwrap().step, 1);
    // A trait object drives the same model.
    let codec: &mut dyn ShapeCodec = &mut model;
    assert_eq!(codec.step(), 1);
}
