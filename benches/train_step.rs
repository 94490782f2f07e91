//! One training step of each named recipe, end to end through the trainer: the batch draw and
//! augmentation, encode, the decoding of every planned code, every loss term with its heat
//! geodesics, backward and Adam — what a step of `limp train` costs.
//!
//! Each recipe runs the step of its `geodesic` phase (the third: every term is on, so it is the
//! most expensive step of the schedule), as a one-phase schedule long enough never to end; the
//! `faust` recipe also runs with the `faust` network preset in place of its `small` one. The
//! data are the procedural family (3 styles × 4 poses, 9 training shapes: more than a batch's
//! 8) at its smallest resolution, about 800 vertices (819). That keeps a run of this file with
//! criterion's defaults under a minute on two cores: a `faust`-network step takes 0.25 s here,
//! and its network alone takes 1.3 s at FAUST's 2 500 vertices (docs/PERFORMANCE.md), where
//! ten samples plus warm-up would take minutes for that one benchmark.
//!
//! The time of a step is the trainer's own clock (`StepLog::seconds`, returned through
//! `iter_custom`): `Trainer::run` writes a checkpoint whenever it returns, and that write (tens
//! of megabytes for the `faust` network) is not part of a step.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use limp::data::{ProceduralOptions, Split, TemplateOptions};
use limp::model::ShapeCodec;
use limp::train::schedule::Phase;
use limp::train::{
    Recipe, StepLog, TrainConfig, TrainObserver, Trainer, TrainingSet, load_training_set,
};

/// Sums the trainer's own time of each step.
#[derive(Default)]
struct StepClock {
    seconds: f64,
    steps: u64,
    decoded: usize,
}

impl TrainObserver for StepClock {
    fn step(&mut self, log: &StepLog) {
        self.seconds += log.seconds;
        self.steps += 1;
        self.decoded = log.decoded;
    }
}

/// `recipe` reduced to its geodesic phase, repeated for a million steps (the learning rate's
/// decay, if any, is then constant over a bench), on the network `preset`.
fn geodesic_phase_of(recipe: Recipe, preset: &str) -> TrainConfig {
    let mut config = recipe.config().unwrap();
    let mut schedule = config.schedule.schedule();
    let phase = schedule.phases[2].clone();
    assert_eq!(phase.name, "geodesic", "{}: the third phase is the geodesic one", recipe.name());
    schedule.phases = vec![Phase { steps: 1_000_000, ..phase }];
    config.schedule.custom = Some(schedule);
    config.model.preset = preset.into();
    config.checkpoint_every = usize::MAX;
    config
}

fn procedural_data(dir: &std::path::Path) -> TrainingSet {
    let options = ProceduralOptions {
        num_styles: 3,
        num_poses: 4,
        test_poses: 1,
        template: TemplateOptions { target_vertices: 800, ..Default::default() },
        ..Default::default()
    };
    limp::data::write_procedural_dataset(dir, &options).unwrap();
    load_training_set(dir, Split::Train).unwrap().0
}

fn training_step(c: &mut Criterion) {
    let root = tempfile::tempdir().unwrap();
    let data = procedural_data(&root.path().join("data"));
    let never = AtomicBool::new(false);
    let mut group = c.benchmark_group(format!("train_step_n{}", data.num_vertices()));
    group.sample_size(10).sampling_mode(SamplingMode::Flat);
    for (recipe, preset) in [
        (Recipe::Procedural, "small"),
        (Recipe::ProceduralQuick, "small"),
        (Recipe::Faust, "small"),
        (Recipe::Faust, "faust"),
    ] {
        let config = geodesic_phase_of(recipe, preset);
        let run_dir = root.path().join(format!("{}-{preset}", recipe.name()));
        let mut trainer = Trainer::new(config, data.clone(), &run_dir, false).unwrap();
        // One step first: it sizes the throughput (decoded shapes per step).
        let mut clock = StepClock::default();
        trainer.run(Some(1), &never, &mut clock).unwrap();
        group.throughput(Throughput::Elements(clock.decoded as u64));
        group.bench_function(format!("{}/{preset}", recipe.name()), |b| {
            b.iter_custom(|iterations| {
                let mut clock = StepClock::default();
                let target = trainer.model().step() + iterations;
                trainer.run(Some(target), &never, &mut clock).unwrap();
                assert_eq!(clock.steps, iterations, "every step advanced");
                Duration::from_secs_f64(clock.seconds)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, training_step);
criterion_main!(benches);
