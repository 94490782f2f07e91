//! Checkpoints: save → load gives identical outputs, resume reproduces an uninterrupted run bit
//! for bit, a mismatched config or a foreign file is a clear error, writes are atomic.

mod common;

use std::path::PathBuf;

use limp_model::checkpoint::collect_tensors;
use limp_model::{
    BoxError, CheckpointError, DecodedCode, DecodedShapes, DfdxVae, ExternalLossValue, LatentPlan,
    Mode, ShapeCodec, TrainingOptions,
};

const POINTS: usize = 16;
const BATCH: usize = 4;

fn scratch_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("checkpoint-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Squared distance of every decoded shape to shape 0 of the batch (a deterministic toy loss).
fn toy_loss(
    target: Vec<[f32; 3]>,
) -> impl FnMut(&DecodedShapes<'_>) -> Result<ExternalLossValue, BoxError> {
    move |shapes: &DecodedShapes<'_>| {
        let mut value = 0.0;
        let mut gradient = Vec::with_capacity(shapes.positions.len());
        for (index, point) in shapes.positions.iter().enumerate() {
            let goal = target[index % target.len()];
            let mut g = [0.0; 3];
            for k in 0..3 {
                let difference = point[k] - f64::from(goal[k]);
                value += 0.5 * difference * difference;
                g[k] = difference;
            }
            gradient.push(g);
        }
        Ok(ExternalLossValue { value, positions_gradient: gradient })
    }
}

fn plan() -> LatentPlan {
    LatentPlan {
        decoded: vec![
            DecodedCode::reconstruction(0),
            DecodedCode::interpolation(0, 1, 0.3),
            DecodedCode::intrinsic_interpolation(2, 3, 0.6),
            DecodedCode::extrinsic_interpolation(1, 2, 0.5),
        ],
        kl_weight: 1e-2,
    }
}

fn new_model() -> DfdxVae {
    let options = TrainingOptions {
        seed: 42,
        adam: limp_model::AdamConfig { learning_rate: 1e-3, ..Default::default() },
    };
    DfdxVae::new(common::tiny_config(POINTS, true, true), options).unwrap()
}

fn train(model: &mut DfdxVae, steps: usize) {
    let points = common::random_points(3, BATCH * POINTS);
    let mut loss = toy_loss(points[..POINTS].to_vec());
    for _ in 0..steps {
        model.train_step(&points, &plan(), &mut loss).unwrap();
    }
}

#[test]
fn save_then_load_gives_identical_outputs() {
    let dir = scratch_dir("identical");
    let path = dir.join("model.safetensors");
    let mut model = new_model();
    train(&mut model, 3);
    model.set_mode(Mode::Eval);
    model.save_checkpoint(&path).unwrap();
    let points = common::random_points(9, BATCH * POINTS);
    let encoding = model.encode(&points).unwrap();
    let decoded = model.decode(&encoding.mean).unwrap();

    let mut restored = DfdxVae::from_checkpoint(&path).unwrap();
    assert_eq!(restored.mode(), Mode::Eval);
    assert_eq!(restored.step(), 3);
    assert_eq!(restored.encode(&points).unwrap(), encoding);
    assert_eq!(restored.decode(&encoding.mean).unwrap(), decoded);
    // Loading into an existing model with the same config works too.
    let mut other = new_model();
    other.load_checkpoint(&path).unwrap();
    assert_eq!(other.decode(&encoding.mean).unwrap(), decoded);
    // No temporary file is left next to the checkpoint.
    let names: Vec<_> =
        std::fs::read_dir(&dir).unwrap().map(|entry| entry.unwrap().file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("model.safetensors")]);
}

#[test]
fn resume_reproduces_an_uninterrupted_run_bit_for_bit() {
    let dir = scratch_dir("resume");
    let path = dir.join("half.safetensors");
    let mut uninterrupted = new_model();
    train(&mut uninterrupted, 6);

    let mut first_half = new_model();
    train(&mut first_half, 3);
    first_half.save_checkpoint(&path).unwrap();
    drop(first_half);
    let mut resumed = DfdxVae::from_checkpoint(&path).unwrap();
    train(&mut resumed, 3);

    assert_eq!(resumed.step(), 6);
    let (a, b) = (collect_tensors(uninterrupted.network()), collect_tensors(resumed.network()));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.name, y.name);
        assert!(
            x.values.iter().zip(&y.values).all(|(p, q)| p.to_bits() == q.to_bits()),
            "{} differs",
            x.name
        );
    }
    assert_eq!(uninterrupted.adam(), resumed.adam());
    // And the runs really trained (the check is not vacuous).
    assert_ne!(collect_tensors(new_model().network()), a);
}

#[test]
fn mismatched_config_is_a_clear_error_and_changes_nothing() {
    let dir = scratch_dir("mismatch");
    let path = dir.join("model.safetensors");
    new_model().save_checkpoint(&path).unwrap();
    let mut config = common::tiny_config(POINTS, true, true);
    config.decoder.hidden_widths = vec![8, 10];
    let mut other = DfdxVae::new(config, TrainingOptions::default()).unwrap();
    let before = collect_tensors(other.network());
    let error = other.load_checkpoint(&path).unwrap_err();
    match &error {
        CheckpointError::ConfigMismatch { differences, .. } => {
            assert_eq!(differences.len(), 1, "{differences:?}");
            assert!(differences[0].starts_with("decoder.hidden_widths"), "{differences:?}");
        }
        other => panic!("expected a config mismatch, got {other}"),
    }
    assert!(error.to_string().contains("model.safetensors"), "{error}");
    assert_eq!(collect_tensors(other.network()), before);
    // Different N is a mismatch too.
    let mut other_points =
        DfdxVae::new(common::tiny_config(POINTS + 1, true, true), TrainingOptions::default())
            .unwrap();
    let error = other_points.load_checkpoint(&path).unwrap_err();
    assert!(error.to_string().contains("num_points"), "{error}");
}

#[test]
fn foreign_or_missing_files_are_errors() {
    let dir = scratch_dir("foreign");
    let garbage = dir.join("garbage.safetensors");
    std::fs::write(&garbage, b"definitely not a checkpoint").unwrap();
    assert!(matches!(DfdxVae::from_checkpoint(&garbage), Err(CheckpointError::Format { .. })));
    let missing = dir.join("missing.safetensors");
    assert!(matches!(DfdxVae::from_checkpoint(&missing), Err(CheckpointError::Io { .. })));
}
