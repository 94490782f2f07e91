//! End-to-end training on a tiny synthetic family: every phase runs, the loss decreases, and a
//! checkpoint + resume reproduces an uninterrupted run bit for bit; a second codec, linear and
//! without dfdx ([`linear_codec`]), trains through the same loop.

use heat_geodesics::{HeatOptions, Sources};
use limp_model::ShapeCodec;
use limp_train::schedule::{Phase, PhaseWeights, Schedule, TermWeights};
use limp_train::{
    ErrorFormName, LengthUnit, Silent, Start, TrainConfig, TrainError, TrainOutcome, Trainer,
    TrainingSet, TrainingShape, trainer,
};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// 3 styles (anisotropic scalings: not isometric to each other) × 3 poses (twists about the
/// up axis: close to isometric) of a 162-vertex icosphere.
fn tiny_family() -> TrainingSet {
    let sphere = limp_mesh::generators::icosphere(2);
    let mut shapes = Vec::new();
    for style in 0..3 {
        let scale = [1.0 + 0.25 * style as f64, 1.0, 1.0 / (1.0 + 0.25 * style as f64)];
        for pose in 0..3 {
            let twist = 0.35 * pose as f64;
            let positions: Vec<[f64; 3]> = sphere
                .positions
                .iter()
                .map(|p| {
                    let q = [p[0] * scale[0], p[1] * scale[1], p[2] * scale[2]];
                    let (s, c) = (twist * q[1]).sin_cos();
                    [c * q[0] - s * q[2], q[1], s * q[0] + c * q[2]]
                })
                .collect();
            let options = HeatOptions { symmetrize: true, ..HeatOptions::default() };
            let d = heat_geodesics::geodesic_distances(
                &positions,
                &sphere.faces,
                &Sources::All,
                &options,
            )
            .expect("geodesics of a smooth ellipsoid");
            shapes.push(TrainingShape {
                name: format!("s{style}p{pose}"),
                style: format!("s{style}"),
                pose: format!("p{pose}"),
                positions,
                geodesic: d.values.iter().map(|&v| v as f32).collect(),
            });
        }
    }
    TrainingSet { faces: sphere.faces.clone(), shapes, up_axis: None }
}

/// Four short phases with every term, so one run crosses every phase boundary.
fn tiny_config() -> TrainConfig {
    let w = |g, l, i, e| PhaseWeights {
        kl: 1e-4,
        terms: TermWeights {
            reconstruction: 1.0,
            interpolation_geodesic: g,
            interpolation_local_euclidean: l,
            disent_intrinsic: i,
            disent_extrinsic: e,
            reconstruction_points: 0.25,
            reconstruction_local: 0.5,
        },
    };
    let phases = [
        ("reconstruction", 30, w(0.0, 0.0, 0.0, 0.0)),
        ("local-euclidean", 4, w(0.0, 10.0, 10.0, 0.0)),
        ("geodesic", 4, w(1e-2, 1e2, 10.0, 10.0)),
        ("refine", 4, w(1e-3, 1e2, 1.0, 1.0)),
    ]
    .into_iter()
    .map(|(name, steps, weights)| Phase { name: name.into(), steps, weights })
    .collect();
    let mut config = TrainConfig { seed: 7, ..TrainConfig::default() };
    config.optimizer.learning_rate = 3e-3;
    config.batch.shapes = 4;
    config.batch.interpolation_pairs = 2;
    config.batch.isometric_pairs = 1;
    config.batch.non_isometric_pairs = 1;
    config.geodesic.sources = 16;
    config.checkpoint_every = 5;
    config.schedule.custom = Some(Schedule { phases, interp_scale: 0.1, disent_scale: 10.0 });
    config.validate(std::path::Path::new("test")).unwrap();
    config
}

mod linear_codec;

fn run_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("limp-train-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn trains_through_every_phase_and_resumes_bit_for_bit() {
    let data = tiny_family();
    let config = tiny_config();
    let total = config.schedule.schedule().total_steps() as u64;
    let never = AtomicBool::new(false);

    // === Uninterrupted run.
    let full_dir = run_dir("full");
    let mut full = Trainer::new(config.clone(), data.clone(), &full_dir, false).unwrap();
    assert_eq!(
        full.run(None, &never, &mut Silent).unwrap(),
        TrainOutcome::Finished { steps: total }
    );
    let logs = trainer::read_metrics(&full.paths().metrics()).unwrap();
    assert_eq!(logs.len() as u64, total);
    let phases: std::collections::BTreeSet<usize> = logs.iter().map(|l| l.phase).collect();
    assert_eq!(phases.len(), 4, "every phase ran");
    assert!(logs.iter().all(|l| l.total.is_finite() && l.problem.is_none()), "no skipped term");
    // Phase 3 evaluates the geodesic terms on decoded shapes.
    let geodesic = logs.iter().find(|l| l.phase == 2).unwrap();
    let names: Vec<&str> = geodesic.terms.iter().map(|t| t.name.as_str()).collect();
    assert!(
        names.contains(&"interpolation-geodesic") && names.contains(&"disent-extrinsic"),
        "{names:?}"
    );
    // The reconstruction term decreases over the reconstruction phase.
    let recon = |l: &limp_train::StepLog| {
        l.terms.iter().find(|t| t.name == "reconstruction").unwrap().value
    };
    let first = recon(&logs[0]);
    let last = recon(&logs[29]);
    let curve: Vec<f64> = logs[..30].iter().map(recon).collect();
    assert!(last < 0.5 * first, "reconstruction {first} -> {last}: {curve:?}");

    // === The same run, stopped halfway and resumed.
    let split_dir = run_dir("split");
    let mut first_half = Trainer::new(config.clone(), data.clone(), &split_dir, false).unwrap();
    assert_eq!(
        first_half.run(Some(23), &never, &mut Silent).unwrap(),
        TrainOutcome::Finished { steps: 23 }
    );
    drop(first_half);
    // A new run in a directory that holds one is refused.
    assert!(Trainer::new(config.clone(), data.clone(), &split_dir, false).is_err());
    let mut second_half = Trainer::new(config.clone(), data.clone(), &split_dir, true).unwrap();
    assert_eq!(
        second_half.run(None, &never, &mut Silent).unwrap(),
        TrainOutcome::Finished { steps: total }
    );

    let resumed_logs = trainer::read_metrics(&second_half.paths().metrics()).unwrap();
    assert_eq!(resumed_logs.len(), logs.len());
    for (x, y) in logs.iter().zip(&resumed_logs) {
        assert_eq!(
            x.total.to_bits(),
            y.total.to_bits(),
            "step {}: {} vs {}",
            x.step,
            x.total,
            y.total
        );
    }
    // Same weights, running statistics, optimizer moments, step and RNG state, bit for bit.
    let read = |path: PathBuf| {
        let mut c = limp_model::checkpoint::read_checkpoint(&path).unwrap();
        c.tensors.sort_by(|x, y| x.name.cmp(&y.name));
        c
    };
    let (a, b) = (read(full.paths().checkpoint()), read(second_half.paths().checkpoint()));
    assert_eq!(a.step, total);
    assert_eq!(a.step, b.step);
    assert_eq!(a.rng, b.rng);
    assert_eq!(a.adam, b.adam);
    assert_eq!(a.tensors.len(), b.tensors.len());
    for (x, y) in a.tensors.iter().zip(&b.tensors) {
        assert_eq!(x.name, y.name);
        let same = x.values.iter().zip(&y.values).all(|(p, q)| p.to_bits() == q.to_bits());
        assert!(same, "tensor {} differs after resume", x.name);
    }

    // Resuming with another config is refused before any step.
    let mut other = config.clone();
    other.seed = 8;
    let e = Trainer::new(other, data.clone(), &split_dir, true).unwrap_err();
    assert!(
        matches!(e, TrainError::ConfigChanged { ref config } if config.ends_with("train.toml")),
        "{e}"
    );
    assert!(!e.to_string().contains("--"), "a library error names no flag: {e}");
    // A new run where one exists is refused; a saved config that does not parse keeps its
    // cause (file and key) as the error's source.
    let e = Trainer::new(config.clone(), data.clone(), &split_dir, false).unwrap_err();
    assert!(matches!(e, TrainError::RunExists { .. }) && !e.to_string().contains("--"), "{e}");
    let saved = std::fs::read_to_string(split_dir.join("train.toml")).unwrap();
    std::fs::write(split_dir.join("train.toml"), format!("{saved}\nunknown_key = 1\n")).unwrap();
    let e = Trainer::new(config.clone(), data.clone(), &split_dir, true).unwrap_err();
    let cause = std::error::Error::source(&e).map(ToString::to_string).unwrap_or_default();
    assert!(
        matches!(e, TrainError::RunConfig { .. }) && cause.contains("unknown_key"),
        "{e}: {cause}"
    );
    std::fs::write(split_dir.join("train.toml"), saved).unwrap();

    // Resuming on other data of the same size is refused, unless the caller says it may be.
    let recorded = limp_train::recorded_fingerprint(&split_dir).unwrap().unwrap();
    assert_eq!(recorded, data.fingerprint());
    let mut moved = data.clone();
    moved.shapes[1].positions[3][0] += 1e-9;
    assert_ne!(moved.fingerprint(), recorded);
    let e = Trainer::new(config.clone(), moved.clone(), &split_dir, true).unwrap_err();
    assert!(matches!(e, TrainError::OtherData { .. }), "{e}");
    assert!(e.to_string().contains(&recorded), "{e}");
    let mut relabelled = data.clone();
    relabelled.shapes.swap(0, 1);
    assert_ne!(relabelled.fingerprint(), recorded, "the order of the shapes matters");
    Trainer::start(config.clone(), moved.clone(), &split_dir, Start::ResumeOnOtherData).unwrap();
    assert_eq!(limp_train::recorded_fingerprint(&split_dir).unwrap(), Some(moved.fingerprint()));
    // A run that recorded no fingerprint (written before them) records the data's on resume.
    std::fs::remove_file(trainer::RunPaths { dir: split_dir.clone() }.dataset_record()).unwrap();
    Trainer::new(config.clone(), data.clone(), &split_dir, true).unwrap();
    assert_eq!(limp_train::recorded_fingerprint(&split_dir).unwrap(), Some(recorded));
    let _ = std::fs::remove_dir_all(&full_dir);
    let _ = std::fs::remove_dir_all(&split_dir);
}

#[test]
fn the_unit_of_length_scales_the_weights_of_absolute_errors_only() {
    let data = tiny_family();
    let mean = data.mean_geodesic_distance();
    // The mean of the off-diagonal target entries, recomputed.
    let n = data.num_vertices();
    let expected: f64 = data
        .shapes
        .iter()
        .map(|s| s.geodesic.iter().map(|&d| f64::from(d)).sum::<f64>() / (n * (n - 1)) as f64)
        .sum::<f64>()
        / data.shapes.len() as f64;
    assert!((mean - expected).abs() < 1e-12 && mean > 0.0);
    let first_step_weights = |unit: LengthUnit, reconstruction: ErrorFormName, name: &str| {
        let mut config = tiny_config();
        config.loss.unit = unit;
        config.loss.reconstruction = reconstruction;
        let dir = run_dir(name);
        let mut trainer = Trainer::new(config, data.clone(), &dir, false).unwrap();
        trainer.run(Some(1), &AtomicBool::new(false), &mut Silent).unwrap();
        let logs = trainer::read_metrics(&trainer.paths().metrics()).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        logs[0].terms.iter().map(|t| (t.name.clone(), t.weight)).collect::<Vec<_>>()
    };
    let weight = |terms: &[(String, f64)], name: &str| {
        terms.iter().find(|(n, _)| n == name).map(|(_, w)| *w).unwrap()
    };
    for (form, power) in [(ErrorFormName::Absolute, 2), (ErrorFormName::Squared, 4)] {
        let data_units = first_step_weights(LengthUnit::Data, form, "unit-data");
        let mean_units = first_step_weights(LengthUnit::MeanDistance, form, "unit-mean");
        let ratio = weight(&mean_units, "reconstruction") / weight(&data_units, "reconstruction");
        assert!((ratio - mean.powi(-power)).abs() < 1e-9 * ratio, "{form:?}: {ratio}");
        // The point-wise term has no unit: its weight is the same.
        assert_eq!(
            weight(&mean_units, "reconstruction-points"),
            weight(&data_units, "reconstruction-points")
        );
    }
    // A relative error is the same in any unit.
    let data_units = first_step_weights(LengthUnit::Data, ErrorFormName::Relative, "unit-rel-d");
    let mean_units =
        first_step_weights(LengthUnit::MeanDistance, ErrorFormName::Relative, "unit-rel-m");
    assert_eq!(weight(&mean_units, "reconstruction"), weight(&data_units, "reconstruction"));
}

#[test]
fn a_diverging_run_stops_and_keeps_only_a_sound_checkpoint() {
    let data = tiny_family();
    for (learning_rate, name) in [(1e3, "diverge-fast"), (30.0, "diverge-slow")] {
        let mut config = tiny_config();
        config.optimizer.learning_rate = learning_rate;
        config.checkpoint_every = 2;
        let dir = run_dir(name);
        let mut trainer = Trainer::new(config, data.clone(), &dir, false).unwrap();
        let error = trainer.run(None, &AtomicBool::new(false), &mut Silent).unwrap_err();
        let message = error.to_string();
        let limp_train::TrainError::Diverged { checkpoint, checkpoint_step, step, .. } = error
        else {
            panic!("lr {learning_rate}: expected a divergence, got {message}");
        };
        assert!(message.contains("diverged"), "{message}");
        match (checkpoint, checkpoint_step) {
            (Some(path), Some(at)) => {
                // The checkpoint named is there, loads (hence is finite) and is the one named.
                let contents = limp_model::checkpoint::read_checkpoint(&path).unwrap();
                assert_eq!(contents.step, at, "{message}");
                assert!(at < step && message.contains(&path.display().to_string()));
            }
            (None, None) => {
                assert!(message.contains("no checkpoint was written"), "{message}");
                assert!(!trainer.paths().checkpoint().exists());
            }
            other => panic!("inconsistent checkpoint report {other:?}: {message}"),
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_stop_request_writes_a_checkpoint() {
    let data = tiny_family();
    let dir = run_dir("stop");
    let mut trainer = Trainer::new(tiny_config(), data, &dir, false).unwrap();
    let stop = AtomicBool::new(true);
    assert_eq!(
        trainer.run(None, &stop, &mut Silent).unwrap(),
        TrainOutcome::Interrupted { steps: 0 }
    );
    assert!(trainer.paths().checkpoint().exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_data_is_refused_before_training() {
    let mut data = tiny_family();
    data.shapes[4].positions[17][1] = f64::NAN;
    let e = Trainer::new(tiny_config(), data, &run_dir("nan"), false).unwrap_err().to_string();
    assert!(e.contains("s1p1") && e.contains("vertex 17"), "{e}");
    let mut data = tiny_family();
    data.shapes[2].geodesic.pop();
    let e = Trainer::new(tiny_config(), data, &run_dir("short"), false).unwrap_err().to_string();
    assert!(e.contains("s0p2") && e.contains("geodesic"), "{e}");
}

/// The real data path: a procedural dataset written to disk (3 styles × 3 poses of the
/// creature at its smallest supported resolution), loaded with cached heat-geodesic targets,
/// trained through every phase.
#[test]
fn trains_on_a_procedural_dataset_directory() {
    let data_dir = run_dir("procedural-data");
    let options = limp_data::ProceduralOptions {
        num_styles: 3,
        num_poses: 3,
        test_poses: 1,
        template: limp_data::TemplateOptions { target_vertices: 800, ..Default::default() },
        ..Default::default()
    };
    limp_data::write_procedural_dataset(&data_dir, &options).unwrap();
    let (data, report) = limp_train::load_training_set(&data_dir, limp_data::Split::Train).unwrap();
    assert_eq!((report.shapes, report.computed, report.cached), (6, 6, 0));
    // A second load reads every target from the cache.
    let (again, report) =
        limp_train::load_training_set(&data_dir, limp_data::Split::Train).unwrap();
    assert_eq!((report.cached, report.computed), (6, 0));
    assert_eq!(again, data);
    // The procedural family is z-up, and its manifest says so.
    assert_eq!(data.up_axis, Some(2));

    let mut config = tiny_config();
    config.geodesic.sources = 8;
    assert_eq!(config.up_axis, None);
    let dir = run_dir("procedural-run");
    let mut trainer = Trainer::new(config.clone(), data.clone(), &dir, false).unwrap();
    // The run's config records the axis it trains with: the dataset's.
    let saved = TrainConfig::read(&trainer.paths().config()).unwrap();
    assert_eq!(saved.up_axis, Some(2));
    // An explicit axis in the config wins over the dataset's.
    let explicit_dir = run_dir("procedural-explicit-axis");
    let explicit = TrainConfig { up_axis: Some(0), ..config };
    let other = Trainer::new(explicit, data.clone(), &explicit_dir, false).unwrap();
    assert_eq!(TrainConfig::read(&other.paths().config()).unwrap().up_axis, Some(0));
    drop(other);
    let _ = std::fs::remove_dir_all(&explicit_dir);
    let total = trainer.schedule().total_steps() as u64;
    assert_eq!(
        trainer.run(None, &AtomicBool::new(false), &mut Silent).unwrap(),
        TrainOutcome::Finished { steps: total }
    );
    let logs = trainer::read_metrics(&trainer.paths().metrics()).unwrap();
    assert!(logs.iter().all(|l| l.problem.is_none() && l.total.is_finite()));
    let recon = |l: &limp_train::StepLog| {
        l.terms.iter().find(|t| t.name == "reconstruction").unwrap().value
    };
    assert!(
        recon(&logs[29]) < 0.7 * recon(&logs[0]),
        "{} -> {}",
        recon(&logs[0]),
        recon(&logs[29])
    );

    // The finished run, opened for use.
    limp_train::record_dataset(&dir, &data_dir).unwrap();
    let mut model = limp_train::TrainedModel::open(&dir, None).unwrap();
    let dataset = limp_data::Dataset::load(&data_dir, &Default::default()).unwrap();
    assert_eq!(model.faces(), dataset.meshes[0].faces.as_slice());
    assert_eq!(model.dataset_dir(), Some(std::path::absolute(&data_dir).unwrap().as_path()));
    let (a, b) = (&dataset.meshes[0].positions, &dataset.meshes[4].positions);
    let together = model.encode_shapes(&[a, b]).unwrap();
    let alone = model.encode_shapes(&[b]).unwrap();
    assert_eq!(together[1], alone[0], "eval-mode codes do not depend on the batch");
    assert_ne!(together[0], together[1]);
    let decoded = model.decode_codes(&together).unwrap();
    assert_eq!(decoded.len(), 2);
    assert_eq!(decoded[0].len(), a.len());
    let mut reference =
        limp_model::DfdxVae::from_checkpoint(&trainer.paths().checkpoint()).unwrap();
    reference.set_mode(limp_model::Mode::Eval);
    let direct = reference.decode(&together[1]).unwrap();
    for (p, q) in decoded[1].iter().zip(&direct) {
        assert_eq!(p.map(|c| c as f32), *q);
    }
    let e = model.encode_shapes(&[&a[1..]]).unwrap_err().to_string();
    assert!(e.contains(&format!("{} vertices", a.len() - 1)), "{e}");
    let e = model.decode_codes(&[vec![0.0; 3]]).unwrap_err().to_string();
    assert!(e.contains("latent size"), "{e}");
    // Without its template and dataset record a run cannot mesh its decodings.
    std::fs::remove_file(trainer.paths().template()).unwrap();
    std::fs::remove_file(trainer.paths().dataset_record()).unwrap();
    let e = limp_train::TrainedModel::open(&dir, None).unwrap_err().to_string();
    assert!(e.contains("template.ply"), "{e}");
    let again = limp_train::TrainedModel::open(&dir, Some(&data_dir)).unwrap();
    assert_eq!(again.faces(), model.faces());

    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&data_dir);
}

/// The loop of the dfdx VAE trains another codec as it is: a linear one in plain Rust
/// ([`linear_codec`]), from a new run to its resume, and the finished run opens for use.
#[test]
fn a_second_codec_trains_through_the_same_loop() {
    use limp_train::TrainedModel;
    use linear_codec::LinearCodec;

    let data = tiny_family();
    let mut config = tiny_config();
    let weights = PhaseWeights {
        kl: 1e-4,
        terms: TermWeights { reconstruction: 1.0, reconstruction_points: 1.0, ..TermWeights::ZERO },
    };
    let phases = vec![Phase { name: "reconstruction".into(), steps: 40, weights }];
    config.schedule.custom = Some(Schedule { phases, interp_scale: 1.0, disent_scale: 1.0 });
    config.optimizer.learning_rate = LINEAR_CODEC_LEARNING_RATE;
    let never = AtomicBool::new(false);

    // === Uninterrupted: the loss falls.
    let full_dir = run_dir("linear-full");
    let mut full =
        Trainer::<LinearCodec>::start_codec(config.clone(), data.clone(), &full_dir, Start::New)
            .unwrap();
    assert_eq!(full.run(None, &never, &mut Silent).unwrap(), TrainOutcome::Finished { steps: 40 });
    let logs = trainer::read_metrics(&full.paths().metrics()).unwrap();
    let totals: Vec<f64> = logs.iter().map(|l| l.total).collect();
    assert!(logs.iter().all(|l| l.problem.is_none()), "{logs:?}");
    let last = totals[35..].iter().sum::<f64>() / 5.0;
    eprintln!("linear codec: total loss {:.4} at step 1, {last:.4} over steps 36-40", totals[0]);
    assert!(last < 0.5 * totals[0], "{totals:?}");

    // === Stopped and resumed from its own checkpoint: the same steps, bit for bit.
    let split_dir = run_dir("linear-split");
    let mut first =
        Trainer::<LinearCodec>::start_codec(config.clone(), data.clone(), &split_dir, Start::New)
            .unwrap();
    first.run(Some(25), &never, &mut Silent).unwrap();
    drop(first);
    let mut rest = Trainer::<LinearCodec>::start_codec(
        config.clone(),
        data.clone(),
        &split_dir,
        Start::Resume,
    )
    .unwrap();
    assert_eq!(rest.model().step(), 25);
    rest.run(None, &never, &mut Silent).unwrap();
    let resumed = trainer::read_metrics(&rest.paths().metrics()).unwrap();
    let bits =
        |logs: &[limp_train::StepLog]| logs.iter().map(|l| l.total.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&resumed), bits(&logs));
    assert_eq!(rest.model(), full.model());

    // === The finished run opens for use, as a codec with the faces of its decodings.
    let mut model = TrainedModel::<LinearCodec>::open_codec(&full_dir, None).unwrap();
    assert_eq!(model.faces(), data.faces.as_slice());
    assert_eq!(model.mode(), limp_model::Mode::Eval);
    let codes = model.encode_shapes(&[&data.shapes[0].positions]).unwrap();
    let decoded = model.decode_codes(&codes).unwrap();
    assert_eq!(decoded[0].len(), data.num_vertices());
    let _ = std::fs::remove_dir_all(&full_dir);
    let _ = std::fs::remove_dir_all(&split_dir);
}

/// The linear codec's step size (plain gradient descent on the decoder).
const LINEAR_CODEC_LEARNING_RATE: f64 = 1.0;

/// `[geodesic] triangulation = "fixed"`: the decodings' geodesics replay the template's flips.
/// The run trains through every phase and resumes bit for bit (each evaluation starts from the
/// template, whichever pooled solver runs it), and the choice is kept in the saved config.
#[test]
fn a_fixed_triangulation_trains_and_resumes_bit_for_bit() {
    let data = tiny_family();
    let mut config = tiny_config();
    config.geodesic.triangulation = limp_train::config::GeodesicTriangulation::Fixed;
    let total = config.schedule.schedule().total_steps() as u64;
    let never = AtomicBool::new(false);
    let full_dir = run_dir("fixed-full");
    let mut full = Trainer::new(config.clone(), data.clone(), &full_dir, false).unwrap();
    full.run(None, &never, &mut Silent).unwrap();
    let split_dir = run_dir("fixed-split");
    let mut first = Trainer::new(config.clone(), data.clone(), &split_dir, false).unwrap();
    first.run(Some(41), &never, &mut Silent).unwrap();
    drop(first);
    let mut second = Trainer::new(config.clone(), data.clone(), &split_dir, true).unwrap();
    second.run(None, &never, &mut Silent).unwrap();
    let logs = trainer::read_metrics(&full.paths().metrics()).unwrap();
    let resumed = trainer::read_metrics(&second.paths().metrics()).unwrap();
    assert_eq!(logs.len() as u64, total);
    assert!(logs.iter().all(|l| l.total.is_finite() && l.problem.is_none()));
    assert!(logs.iter().zip(&resumed).all(|(x, y)| x.total.to_bits() == y.total.to_bits()));
    let saved = std::fs::read_to_string(full.paths().config()).unwrap();
    assert!(saved.contains("triangulation = \"fixed\""), "{saved}");
    let plain = std::fs::read_to_string(
        Trainer::new(tiny_config(), data, &run_dir("fixed-default"), false)
            .unwrap()
            .paths()
            .config(),
    )
    .unwrap();
    assert!(!plain.contains("triangulation"), "the default is not written: {plain}");
    for dir in [full_dir, split_dir, run_dir("fixed-default")] {
        let _ = std::fs::remove_dir_all(dir);
    }
}
