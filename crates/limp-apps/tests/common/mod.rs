//! The shared fixture of the integration tests: a tiny procedural dataset (3 styles × 3 small
//! poses of the 800-vertex creature; pose 2 of every style held out) and a LIMP model trained on it for a
//! few hundred steps, built once per test binary under the target directory.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use limp_data::{ProceduralOptions, Split, TemplateOptions};
use limp_train::schedule::{Phase, PhaseWeights, Schedule, TermWeights};
use limp_train::{AugmentSection, Silent, TrainConfig, TrainedModel, Trainer};

/// Where the fixture lives and what it was made with.
pub struct Fixture {
    /// The dataset directory.
    pub data_dir: PathBuf,
    /// The run directory.
    pub run_dir: PathBuf,
    /// The options the dataset was generated with (its ground truth).
    pub options: ProceduralOptions,
}

impl Fixture {
    /// Opens the trained run (each test its own copy of the model).
    pub fn open(&self) -> TrainedModel {
        TrainedModel::open(&self.run_dir, None).expect("the fixture's run opens")
    }

    /// The dataset's shape `(style, pose)`: the procedural ground truth.
    pub fn shape(&self, style: usize, pose: usize) -> Vec<[f64; 3]> {
        let path = self.data_dir.join(self.options.file_name(style, pose));
        limp_mesh::read_mesh(&path).expect("a dataset mesh").positions
    }
}

/// The training config: a reconstruction phase, then reconstruction with both disentanglement
/// terms (disent-ext's geodesics from 8 sampled rows). Tuned on this machine for a model good
/// enough to test against in about 40 s: a high learning rate (1e-2; the geodesic term spikes
/// above a small weight at this rate), a tiny KL weight (the sampling noise otherwise hides
/// the pose differences), no rotation augmentation.
pub fn train_config() -> TrainConfig {
    let weights = |interp_local, disent_intrinsic, disent_extrinsic| PhaseWeights {
        kl: 1e-6,
        terms: TermWeights {
            reconstruction: 1.0,
            interpolation_local_euclidean: interp_local,
            disent_intrinsic,
            disent_extrinsic,
            // The point-wise term keeps the decodings near the data's positions, which the
            // relative distance error (dominated by near pairs) alone reaches slowly.
            reconstruction_points: 0.1,
            ..TermWeights::ZERO
        },
    };
    let phases = vec![
        Phase { name: "reconstruction".into(), steps: 450, weights: weights(0.0, 0.0, 0.0) },
        Phase { name: "disentanglement".into(), steps: 100, weights: weights(0.0, 1.0, 0.05) },
    ];
    // The procedural family stands on the xy plane (z up).
    let mut config = TrainConfig {
        seed: 3,
        augment: AugmentSection { rotation_degrees: 0.0, jitter: 0.0 },
        up_axis: Some(2),
        ..TrainConfig::default()
    };
    config.optimizer.learning_rate = 1e-2;
    config.batch.shapes = 6;
    config.batch.interpolation_pairs = 2;
    config.batch.isometric_pairs = 2;
    config.batch.non_isometric_pairs = 2;
    config.geodesic.sources = 8;
    config.checkpoint_every = 1000;
    config.schedule.custom = Some(Schedule { phases, interp_scale: 0.1, disent_scale: 1.0 });
    config.validate(Path::new("the test config")).expect("a valid config");
    config
}

/// The fixture, built on first use.
pub fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let started = Instant::now();
        let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
        remove_stale_fixtures(&tmp);
        let root = tmp.join(format!("limp-apps-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let (data_dir, run_dir) = (root.join("data"), root.join("run"));
        let options = ProceduralOptions {
            num_styles: 3,
            num_poses: 3,
            test_poses: 1,
            template: TemplateOptions { target_vertices: 800, ..Default::default() },
            // Poses of about 3 % of the diameter (the default's 40 %): a model trained for 550
            // steps must reconstruct them well enough to test the applications against.
            pose_amplitude: 0.4,
            ..Default::default()
        };
        limp_data::write_procedural_dataset(&data_dir, &options).expect("the dataset");
        let (data, _) =
            limp_train::load_training_set(&data_dir, Split::Train).expect("the training set");
        let made = started.elapsed().as_secs_f64();
        let mut trainer = Trainer::new(train_config(), data, &run_dir, false).expect("a trainer");
        trainer.run(None, &AtomicBool::new(false), &mut Silent).expect("training");
        limp_train::record_dataset(&run_dir, &data_dir).expect("dataset.json");
        eprintln!(
            "fixture: dataset in {made:.1} s, training in {:.1} s",
            started.elapsed().as_secs_f64() - made
        );
        Fixture { data_dir, run_dir, options }
    })
}

/// Removes the fixtures of earlier test processes that are no longer running (each is ~20 MB;
/// a static fixture cannot remove itself at exit).
fn remove_stale_fixtures(tmp: &Path) {
    let Ok(entries) = std::fs::read_dir(tmp) else { return };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = name.strip_prefix("limp-apps-") else { continue };
        let running = Path::new("/proc").join(pid).exists();
        if pid != std::process::id().to_string() && !running {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}
