//! The LIMP training loop: batches, latent plans, losses, checkpoints, resume.
//!
//! This is based on: Cosmo et al., "LIMP", ECCV 2020, §3 (the losses) and §3.3 / supplementary
//! §1 (the schedule, Adam, the architecture). One step:
//!
//! 1. draw the step's randomness from `(seed, step)` alone — batch, pairs, α, rotations, the
//!    sampled geodesic rows — so that a resumed run repeats an uninterrupted one bit for bit
//!    (the model's own sampling noise lives in its checkpointed RNG);
//! 2. encode the batch (rotated about the up axis when augmenting), decode in one call the
//!    reconstructions, the interpolations and the partial interpolations of the disentanglement
//!    terms ([`limp_model::LatentPlan`], drawn by the `batch` module);
//! 3. evaluate the scheduled loss terms on the decoded shapes ([`LossEvaluator`], geodesics by
//!    the differentiable heat method), back-propagate, Adam.
//!
//! A term that cannot be evaluated on a degenerate decoding is skipped for that step and
//! counted; too many consecutive bad steps stop the run with the last good checkpoint intact.

pub use crate::TrainError;
pub use crate::batch::step_seed;
pub use crate::run_dir::{RunPaths, StepLog, TermLog, read_metrics, write_atomic};
pub use crate::training_set::{FINGERPRINT_TARGET_STRIDE, TrainingSet, TrainingShape};

use crate::batch::{
    Augment, Request, bounding_box_diagonal, draw_batch, encoder_input, pair_sampler,
};
use crate::config::{GeodesicTriangulation, LengthUnit, TrainConfig};
use crate::schedule::{PhaseWeights, Schedule};
use heat_geodesics::{HeatOptions, TimeStep, Triangulation};
use limp_data::PairKind;
use limp_losses::{
    DecodedShape, HeatGeodesicMetric, HeatGeodesicOptions, LossEvaluator, LossOptions,
    SourceSampling, TermKind, TermRequest,
};
use limp_model::{
    AdamConfig, BoxError, DecodedShapes, DfdxVae, ExternalLossValue, Mode, TrainableCodec,
    TrainingOptions,
};
use std::fs;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// How [`Trainer::start`] treats the run directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// A new run: the directory must not hold one.
    New,
    /// Continue the run in the directory, on the data it was trained on (its recorded
    /// fingerprint must match).
    Resume,
    /// Continue the run on other data (fine-tuning, a re-prepared dataset): the new data's
    /// fingerprint replaces the recorded one.
    ResumeOnOtherData,
}

/// Receives progress while training (the CLI draws a progress bar from it).
pub trait TrainObserver {
    /// Training starts at `start_step` (non-zero when resuming) of `total_steps`.
    fn started(&mut self, _start_step: u64, _total_steps: u64) {}
    /// A step finished.
    fn step(&mut self, _log: &StepLog) {}
    /// A notice (a term switched off, a checkpoint written, …).
    fn message(&mut self, _text: &str) {}
}

/// An observer that ignores everything.
#[derive(Debug, Default)]
pub struct Silent;

impl TrainObserver for Silent {}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrainOutcome {
    /// Every scheduled step ran.
    Finished {
        /// Steps done.
        steps: u64,
    },
    /// The stop flag was raised (Ctrl-C); a checkpoint was written.
    Interrupted {
        /// Steps done.
        steps: u64,
    },
}

/// Trains a LIMP model: any [`TrainableCodec`] `M`, the dfdx VAE by default.
#[derive(Debug)]
pub struct Trainer<M = DfdxVae> {
    config: TrainConfig,
    schedule: Schedule,
    data: TrainingSet,
    paths: RunPaths,
    model: M,
    evaluator: LossEvaluator,
    has_isometric_pairs: bool,
    has_non_isometric_pairs: bool,
    /// The encoder-input augmentation: the config's rotation range about the resolved up
    /// axis, and its jitter in data units (`augment.jitter` × the first training shape's
    /// bounding-box diagonal).
    augment: Augment,
    /// What the weights of the reconstruction, the Euclidean and the geodesic terms are
    /// multiplied by to measure their absolute errors in `loss.unit` (1 in data units).
    unit_factors: UnitFactors,
}

/// Weight factors that turn errors in data units into errors in the config's unit of length.
#[derive(Debug, Clone, Copy, PartialEq)]
struct UnitFactors {
    reconstruction: f64,
    euclidean: f64,
    geodesic: f64,
}

impl UnitFactors {
    /// The factor of one term: its error's form decides (the point-wise reconstruction is in
    /// data units whatever the form of the others).
    fn of(&self, kind: TermKind) -> f64 {
        match kind {
            TermKind::Reconstruction => self.reconstruction,
            TermKind::InterpolationGeodesic | TermKind::DisentExtrinsic => self.geodesic,
            TermKind::InterpolationLocalEuclidean
            | TermKind::DisentIntrinsic
            | TermKind::ReconstructionLocal => self.euclidean,
            TermKind::ReconstructionPoints => 1.0,
        }
    }
}

impl Trainer {
    /// Prepares a run in `dir`: a new one, or (`resume`) the continuation of the run there on
    /// the same data: [`Trainer::start`] with [`Start::New`] or [`Start::Resume`].
    pub fn new(
        config: TrainConfig,
        data: TrainingSet,
        dir: &Path,
        resume: bool,
    ) -> Result<Self, TrainError> {
        Self::start(config, data, dir, if resume { Start::Resume } else { Start::New })
    }

    /// Prepares a run of the dfdx VAE in `dir` as `start` says: [`start_codec`](Self::start_codec)
    /// for [`DfdxVae`] (a default type parameter does not drive type inference, so the generic
    /// constructor has a name of its own, as `HashMap::with_hasher` has).
    pub fn start(
        config: TrainConfig,
        data: TrainingSet,
        dir: &Path,
        start: Start,
    ) -> Result<Self, TrainError> {
        Self::start_codec(config, data, dir, start)
    }
}

impl<M: TrainableCodec> Trainer<M> {
    /// Prepares a run of the codec `M` in `dir` as `start` says: a new model built from the
    /// config ([`TrainableCodec::build`]), or the run's own restored from its checkpoint
    /// ([`TrainableCodec::from_checkpoint`]).
    ///
    /// Every check that can fail happens here, before any training step: the data, the config
    /// against the data, and on resume the config against the run's own and the data's
    /// fingerprint against the one the run recorded ([`TrainingSet::fingerprint`]; a run
    /// that recorded none, written before fingerprints, records it now).
    pub fn start_codec(
        mut config: TrainConfig,
        data: TrainingSet,
        dir: &Path,
        start: Start,
    ) -> Result<Self, TrainError> {
        let resume = start != Start::New;
        data.validate()?;
        let fingerprint = data.fingerprint();
        config.up_axis = Some(config.resolved_up_axis(data.up_axis));
        let paths = RunPaths { dir: dir.to_path_buf() };
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| TrainError::Io { path, source }
        };
        let n = data.num_vertices();
        let model_config =
            config.model_config(n).map_err(|message| TrainError::Config { message })?;
        let model = if resume {
            let saved = fs::read_to_string(paths.config()).map_err(io(&paths.config()))?;
            let saved = TrainConfig::from_toml(&saved, &paths.config())
                .map_err(|source| TrainError::RunConfig { source })?;
            if saved != config {
                return Err(TrainError::ConfigChanged { config: paths.config() });
            }
            if start == Start::Resume
                && let Some(recorded) = crate::inference::recorded_fingerprint(dir)?
                && recorded != fingerprint
            {
                return Err(TrainError::OtherData {
                    run: dir.to_path_buf(),
                    recorded,
                    found: fingerprint,
                });
            }
            let model = M::from_checkpoint(&paths.checkpoint())
                .map_err(|source| TrainError::Checkpoint { path: paths.checkpoint(), source })?;
            if model.config() != &model_config {
                return Err(TrainError::Config {
                    message: format!(
                        "the checkpoint's model ({}) does not match the config: {}",
                        paths.checkpoint().display(),
                        model.config().differences(&model_config).join("; ")
                    ),
                });
            }
            model
        } else {
            if paths.checkpoint().exists() {
                return Err(TrainError::RunExists { dir: dir.to_path_buf() });
            }
            fs::create_dir_all(dir).map_err(io(dir))?;
            let o = config.optimizer;
            let options = TrainingOptions {
                adam: AdamConfig {
                    learning_rate: o.learning_rate,
                    beta1: o.beta1,
                    beta2: o.beta2,
                    epsilon: o.epsilon,
                },
                seed: config.seed,
            };
            let model =
                M::build(model_config, options).map_err(|e| TrainError::Model { source: e })?;
            write_atomic(&paths.config(), config.to_toml().as_bytes())?;
            model
        };

        crate::inference::record_fingerprint(dir, &fingerprint)?;

        // A temporary checkpoint left by a killed process is never a checkpoint.
        limp_model::checkpoint::remove_stale_temporaries(&paths.checkpoint());

        if !paths.template().exists() {
            let template =
                limp_mesh::TriMesh::new(data.shapes[0].positions.clone(), data.faces.clone());
            let mut bytes = Vec::new();
            limp_mesh::write_mesh_to_writer(&mut bytes, &template, limp_mesh::MeshFormat::Ply)
                .map_err(|e| TrainError::Data { message: format!("the template mesh: {e}") })?;
            write_atomic(&paths.template(), &bytes)?;
        }

        let geodesic = HeatGeodesicMetric::new(
            n,
            &data.faces,
            HeatGeodesicOptions {
                heat: HeatOptions {
                    time_step: TimeStep::Coefficient(config.geodesic.t_coef),
                    robust: config.geodesic.robust,
                    triangulation: match config.geodesic.triangulation {
                        GeodesicTriangulation::Delaunay => Triangulation::Delaunay,
                        GeodesicTriangulation::Fixed => Triangulation::Fixed,
                    },
                    // The rest is the convention the targets use (mollification, Poisson
                    // shift), taken from their definition so the two cannot drift apart.
                    ..limp_data::HeatGeodesicDistances::default().options
                },
                sources: match config.geodesic.sources {
                    0 => SourceSampling::All,
                    count => SourceSampling::Random { count },
                },
                symmetrize: true,
            },
        )
        .map_err(|source| TrainError::Losses { source })?;
        // A fixed triangulation replays the template's flips (the first training shape, the
        // run's template.ply) on every decoding.
        let geodesic = match config.geodesic.triangulation {
            GeodesicTriangulation::Fixed if config.geodesic.robust => geodesic
                .with_reference_geometry(&data.shapes[0].positions)
                .map_err(|source| TrainError::Losses { source })?,
            _ => geodesic,
        };
        let options = LossOptions { terms: config.loss.term_options(), ..LossOptions::default() };
        let evaluator = LossEvaluator::new(Box::new(geodesic), options)
            .map_err(|source| TrainError::Losses { source })?;

        let mut probe = pair_sampler(&data, 0);
        let has_isometric_pairs = probe.sample(PairKind::Isometric).is_ok();
        let has_non_isometric_pairs = probe.sample(PairKind::NonIsometric).is_ok();
        let schedule = config.schedule.schedule();
        let augment = Augment {
            up_axis: config.resolved_up_axis(data.up_axis),
            max_angle: config.augment.rotation_degrees.to_radians(),
            jitter: config.augment.jitter * bounding_box_diagonal(&data.shapes[0].positions),
        };
        let unit = match config.loss.unit {
            LengthUnit::Data => 1.0,
            LengthUnit::MeanDistance => data.mean_geodesic_distance(),
        };
        if !(unit.is_finite() && unit > 0.0) {
            return Err(TrainError::Data {
                message: format!("the training shapes' mean geodesic distance is {unit}"),
            });
        }
        let factor = |form: crate::config::ErrorFormName| unit.powi(-form.length_power());
        let unit_factors = UnitFactors {
            reconstruction: factor(config.loss.reconstruction),
            euclidean: factor(config.loss.euclidean),
            geodesic: factor(config.loss.geodesic),
        };
        Ok(Self {
            config,
            schedule,
            data,
            paths,
            model,
            evaluator,
            has_isometric_pairs,
            has_non_isometric_pairs,
            augment,
            unit_factors,
        })
    }

    /// The model being trained.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The run directory's files.
    pub fn paths(&self) -> &RunPaths {
        &self.paths
    }

    /// The schedule in use.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// Runs the remaining steps of the schedule (or up to `max_steps` in total, when given).
    /// Raising `stop` makes the loop write a checkpoint and return
    /// [`TrainOutcome::Interrupted`] after the current step.
    pub fn run(
        &mut self,
        max_steps: Option<u64>,
        stop: &AtomicBool,
        observer: &mut dyn TrainObserver,
    ) -> Result<TrainOutcome, TrainError> {
        let total = max_steps.map_or(self.schedule.total_steps() as u64, |m| {
            m.min(self.schedule.total_steps() as u64)
        });
        let start = self.model.step();
        observer.started(start, total);
        self.truncate_metrics(start)?;
        if !self.has_isometric_pairs
            && self.schedule.phases.iter().any(|p| p.weights.terms.disent_intrinsic > 0.0)
        {
            observer.message("disent-int is off: the training shapes have no isometric pair (same style, other pose)");
        }
        if !self.has_non_isometric_pairs
            && self.schedule.phases.iter().any(|p| p.weights.terms.disent_extrinsic > 0.0)
        {
            observer.message(
                "disent-ext is off: the training shapes have no non-isometric pair (other style)",
            );
        }
        self.model.set_mode(Mode::Train);
        let mut bad_steps = BadSteps { limit: self.config.max_consecutive_skips, consecutive: 0 };
        let mut watch = DivergenceWatch::new(self.config.divergence_factor);
        // A resumed run starts from its checkpoint, which loading checked to be finite.
        let mut checkpoint_step = (start > 0 && self.paths.checkpoint().exists()).then_some(start);
        let mut attempt = 0u64;
        let mut dirty_since_checkpoint = false;
        while self.model.step() < total {
            if stop.load(Ordering::SeqCst) {
                self.checkpoint()?;
                observer.message(&format!(
                    "interrupted: checkpoint written at step {}",
                    self.model.step()
                ));
                return Ok(TrainOutcome::Interrupted { steps: self.model.step() });
            }
            let (log, advanced, non_finite) = self.step_once(attempt);
            if !advanced {
                let weights = self.model.first_non_finite_weight().map(|(name, index, value)| {
                    format!("the weights are no longer finite ({name}[{index}] = {value})")
                });
                if let Some(reason) = weights.or(non_finite) {
                    observer.step(&log);
                    return Err(self.diverged(self.model.step(), reason, checkpoint_step));
                }
            }
            if let Err((count, last)) = bad_steps.record(log.problem.as_deref()) {
                observer.step(&log);
                let written = checkpoint_step.is_some() && self.paths.checkpoint().exists();
                return Err(TrainError::TooManySkips {
                    step: self.model.step(),
                    count,
                    last,
                    checkpoint: written.then(|| self.paths.checkpoint()),
                });
            }
            observer.step(&log);
            if !advanced {
                // A failed step leaves the weights and the step counter unchanged; its retry
                // draws fresh randomness from the attempt number.
                attempt += 1;
                continue;
            }
            attempt = 0;
            self.append_metrics(&log)?;
            dirty_since_checkpoint = true;
            let step = self.model.step();
            if let Some(reason) = watch.observe(log.phase, log.total) {
                return Err(self.diverged(step, reason, checkpoint_step));
            }
            // Checkpoints are written only after clean steps, so the one on disk is always good.
            if log.problem.is_none()
                && (step.is_multiple_of(self.config.checkpoint_every as u64) || step == total)
            {
                self.sound_checkpoint(step, &mut checkpoint_step)?;
                dirty_since_checkpoint = false;
            }
        }
        if dirty_since_checkpoint {
            self.sound_checkpoint(self.model.step(), &mut checkpoint_step)?;
        }
        Ok(TrainOutcome::Finished { steps: self.model.step() })
    }

    /// Writes the checkpoint after step `step`, or reports the divergence when the weights are
    /// no longer finite (the model crate refuses to write them; the file on disk stays).
    fn sound_checkpoint(
        &self,
        step: u64,
        checkpoint_step: &mut Option<u64>,
    ) -> Result<(), TrainError> {
        match self.model.save_checkpoint(&self.paths.checkpoint()) {
            Ok(()) => {
                *checkpoint_step = Some(step);
                Ok(())
            }
            Err(limp_model::CheckpointError::NonFinite { name, index, value, .. }) => Err(self
                .diverged(
                    step,
                    format!("the weights are no longer finite ({name}[{index}] = {value})"),
                    *checkpoint_step,
                )),
            Err(source) => Err(TrainError::Checkpoint { path: self.paths.checkpoint(), source }),
        }
    }

    fn diverged(&self, step: u64, reason: String, checkpoint_step: Option<u64>) -> TrainError {
        let checkpoint = self.paths.checkpoint();
        let exists = checkpoint_step.is_some() && checkpoint.exists();
        TrainError::Diverged {
            step,
            reason,
            checkpoint: exists.then_some(checkpoint),
            checkpoint_step: checkpoint_step.filter(|_| exists),
        }
    }

    /// Writes the checkpoint atomically (the model crate writes a temporary file and renames).
    pub fn checkpoint(&self) -> Result<(), TrainError> {
        self.model
            .save_checkpoint(&self.paths.checkpoint())
            .map_err(|source| TrainError::Checkpoint { path: self.paths.checkpoint(), source })
    }

    fn effective_weights(&self, step: u64) -> (usize, String, PhaseWeights) {
        let (index, phase) = self.schedule.phase_at(step as usize).unwrap_or_else(|| {
            let last = self.schedule.phases.len() - 1;
            (last, &self.schedule.phases[last])
        });
        let mut w = phase.weights.scaled(self.schedule.interp_scale, self.schedule.disent_scale);
        if !self.has_isometric_pairs {
            w.terms.disent_intrinsic = 0.0;
        }
        if !self.has_non_isometric_pairs {
            w.terms.disent_extrinsic = 0.0;
        }
        (index, phase.name.clone(), w)
    }

    /// One step; also says whether it advanced (a failed step does not) and, when it failed
    /// because a loss or a parameter became non-finite, what did.
    fn step_once(&mut self, attempt: u64) -> (StepLog, bool, Option<String>) {
        let started = Instant::now();
        let step = self.model.step();
        let total = self.schedule.total_steps() as u64;
        self.model.set_learning_rate(self.config.optimizer.learning_rate_at(step, total));
        let (phase, phase_name, weights) = self.effective_weights(step);
        let unit = self.unit_factors;
        self.evaluator
            .set_weights(limp_losses::TermWeights::from_fn(|k| weights.get(k) * unit.of(k)))
            .expect("schedule weights are validated finite and non-negative");
        let batch = draw_batch(&self.data, &self.config, step, attempt, &weights);
        let input = encoder_input(
            &self.data,
            &self.augment,
            &batch,
            step_seed(self.config.seed, step, 1_000 + attempt),
        );
        let loss_seed = step_seed(self.config.seed, step, 2_000 + attempt);

        let data = &self.data;
        let evaluator = &self.evaluator;
        let requests = &batch.requests;
        let mut outcome: Option<limp_losses::BatchLoss> = None;
        let mut loss_seconds = 0.0;
        let mut loss = |shapes: &DecodedShapes<'_>| -> Result<ExternalLossValue, BoxError> {
            let t = Instant::now();
            let mut decoded = Vec::with_capacity(requests.len());
            for (k, request) in requests.iter().enumerate() {
                let request = match *request {
                    Request::Reconstruction { shape } => {
                        TermRequest::Reconstruction { target: data.targets(shape)? }
                    }
                    Request::Interpolation { first, second, alpha } => TermRequest::Interpolation {
                        first: data.targets(first)?,
                        second: data.targets(second)?,
                        alpha,
                    },
                    Request::DisentIntrinsic { shape } => {
                        TermRequest::DisentIntrinsic { target: data.targets(shape)? }
                    }
                    Request::DisentExtrinsic { shape } => {
                        TermRequest::DisentExtrinsic { target: data.targets(shape)? }
                    }
                };
                decoded.push(DecodedShape { positions: shapes.shape(k), request });
            }
            let result = evaluator.evaluate(&decoded, loss_seed);
            let value = ExternalLossValue {
                value: result.total,
                positions_gradient: result.gradients.iter().flatten().copied().collect(),
            };
            outcome = Some(result);
            loss_seconds += t.elapsed().as_secs_f64();
            Ok(value)
        };
        let report = self.model.train_step(&input, &batch.plan, &mut loss);
        let seconds = started.elapsed().as_secs_f64();
        let mut log = StepLog {
            step: self.model.step(),
            phase,
            phase_name,
            total: f64::NAN,
            kl: f64::NAN,
            terms: Vec::new(),
            decoded: batch.plan.decoded.len(),
            seconds,
            loss_seconds,
            network_seconds: (seconds - loss_seconds).max(0.0),
            problem: None,
        };
        let advanced = report.is_ok();
        let mut non_finite = None;
        match report {
            Ok(report) => {
                log.total = report.total;
                log.kl = report.kl;
                if let Some(result) = &outcome {
                    let w = self.evaluator.options().weights;
                    for kind in TermKind::ALL {
                        let summary = result.term(kind);
                        if w.get(kind) > 0.0 {
                            log.terms.push(TermLog {
                                name: kind.name().to_string(),
                                value: summary.value,
                                weight: w.get(kind),
                                evaluated: summary.evaluated,
                                skipped: summary.skipped,
                                gradient_norm: summary.gradient_norm,
                            });
                        }
                    }
                    if let Some(first) = result.skipped.first() {
                        log.problem = Some(format!(
                            "{} term(s) skipped; first: {} on decoded shape {}: {}",
                            result.skipped.len(),
                            first.term.name(),
                            first.shape,
                            first.error
                        ));
                    }
                }
            }
            Err(e) => {
                if let limp_model::ModelError::Diverged { what, .. } = &e {
                    non_finite = Some(format!("{what} is not finite"));
                }
                log.problem = Some(format!("step failed: {e}"));
            }
        }
        (log, advanced, non_finite)
    }

    fn append_metrics(&self, log: &StepLog) -> Result<(), TrainError> {
        let path = self.paths.metrics();
        let mut file = fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|source| TrainError::Io { path: path.clone(), source })?;
        let line = serde_json::to_string(log).expect("a StepLog always serializes");
        writeln!(file, "{line}").map_err(|source| TrainError::Io { path, source })
    }

    /// Drops the metrics of steps after the checkpoint (a resumed run rewrites them).
    fn truncate_metrics(&self, keep_up_to: u64) -> Result<(), TrainError> {
        let path = self.paths.metrics();
        let Ok(text) = fs::read_to_string(&path) else { return Ok(()) };
        let kept: String = text
            .lines()
            .filter(|line| {
                serde_json::from_str::<StepLog>(line)
                    .map(|log| log.step <= keep_up_to)
                    .unwrap_or(false)
            })
            .map(|line| format!("{line}\n"))
            .collect();
        write_atomic(&path, kept.as_bytes())
    }
}

/// Counts consecutive steps that skipped a term or failed; reaching the limit is an error.
#[derive(Debug)]
struct BadSteps {
    limit: usize,
    consecutive: usize,
}

impl BadSteps {
    /// Records one step (`problem` is `None` for a clean step); `Err((count, last problem))`
    /// when this bad step reaches the limit.
    fn record(&mut self, problem: Option<&str>) -> Result<(), (usize, String)> {
        match problem {
            None => {
                self.consecutive = 0;
                Ok(())
            }
            Some(problem) => {
                self.consecutive += 1;
                if self.consecutive >= self.limit {
                    Err((self.consecutive, problem.to_string()))
                } else {
                    Ok(())
                }
            }
        }
    }
}

/// Watches the total loss for a run-away: a value `factor` times above the median of the last
/// [`DivergenceWatch::WINDOW`] steps of the same phase (phases change the weights, so each
/// starts its own window), or a non-finite one.
#[derive(Debug)]
struct DivergenceWatch {
    factor: f64,
    phase: usize,
    recent: std::collections::VecDeque<f64>,
}

impl DivergenceWatch {
    /// Steps in the running window.
    const WINDOW: usize = 100;
    /// Steps of a phase before the median is trusted.
    const WARM_UP: usize = 20;

    fn new(factor: f64) -> Self {
        Self { factor, phase: usize::MAX, recent: std::collections::VecDeque::new() }
    }

    /// The reason to stop, if `total` (of a step of `phase`) is a run-away.
    fn observe(&mut self, phase: usize, total: f64) -> Option<String> {
        if self.factor <= 0.0 {
            return None;
        }
        if !total.is_finite() {
            return Some(format!("the loss is {total}"));
        }
        if phase != self.phase {
            self.phase = phase;
            self.recent.clear();
        }
        if self.recent.len() >= Self::WARM_UP {
            let mut sorted: Vec<f64> = self.recent.iter().copied().collect();
            sorted.sort_by(f64::total_cmp);
            let median = sorted[sorted.len() / 2];
            if median > 0.0 && total > self.factor * median {
                return Some(format!(
                    "the loss {total:.4e} is over {} times its running median {median:.4e}",
                    self.factor
                ));
            }
        }
        if self.recent.len() == Self::WINDOW {
            self.recent.pop_front();
        }
        self.recent.push_back(total);
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_steps_stop_only_when_consecutive() {
        let mut guard = BadSteps { limit: 3, consecutive: 0 };
        assert!(guard.record(Some("a")).is_ok());
        assert!(guard.record(Some("b")).is_ok());
        assert!(guard.record(None).is_ok(), "a clean step resets the count");
        assert!(guard.record(Some("c")).is_ok());
        assert!(guard.record(Some("d")).is_ok());
        assert_eq!(guard.record(Some("e")), Err((3, "e".to_string())));
    }

    #[test]
    fn a_run_away_loss_is_caught_within_its_phase() {
        let mut watch = DivergenceWatch::new(1000.0);
        for step in 0..200 {
            let total = 1.0 + 0.5 * ((step as f64) * 0.7).sin();
            assert_eq!(watch.observe(0, total), None, "step {step}");
        }
        // A new phase with 100× larger weights is not a divergence: it starts a new window.
        assert_eq!(watch.observe(1, 100.0), None);
        for _ in 0..30 {
            assert_eq!(watch.observe(1, 120.0), None);
        }
        assert_eq!(watch.observe(1, 1.1e4), None, "below 1000× the median");
        let reason = watch.observe(1, 2e5).unwrap();
        assert!(reason.contains("running median"), "{reason}");
        assert!(watch.observe(1, f64::NAN).unwrap().contains("NaN"));
        // Off when the factor is 0.
        let mut off = DivergenceWatch::new(0.0);
        assert_eq!(off.observe(0, f64::INFINITY), None);
    }
}
