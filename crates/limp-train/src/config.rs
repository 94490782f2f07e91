//! The training configuration (`train.toml`): model, optimizer, batch composition, schedule,
//! geodesic options, checkpointing.
//!
//! Every section has defaults, so an empty file is a valid config (the `small` model on the
//! released schedule at 1 % of its length). Unknown keys are errors, reported with the file.

use crate::schedule::{Schedule, ScheduleError};
use limp_model::{ModelConfig, Preset};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Which network to train.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// A preset of DESIGN.md §6 (`faust`, `coma`, `small`); ignored when `custom` is given.
    #[serde(default = "default_preset")]
    pub preset: String,
    /// Fully custom sizes (the TOML of [`ModelConfig`]); its `num_points` must match the data.
    #[serde(default)]
    pub custom: Option<ModelConfig>,
}

fn default_preset() -> String {
    "small".into()
}

impl Default for ModelSection {
    fn default() -> Self {
        Self { preset: default_preset(), custom: None }
    }
}

/// Adam hyperparameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimizerSection {
    /// Step size (paper: 1e-4; released code: 2e-5).
    pub learning_rate: f64,
    /// Decay of Adam's first moment.
    pub beta1: f64,
    /// Decay of Adam's second moment.
    pub beta2: f64,
    /// Adam's ε.
    pub epsilon: f64,
    /// The step size at the last step, as a fraction of `learning_rate`: 1 keeps it constant;
    /// below 1 it follows a half cosine from `learning_rate` at the first step down to
    /// `final_factor · learning_rate` at the last.
    pub final_factor: f64,
}

impl Default for OptimizerSection {
    fn default() -> Self {
        Self { learning_rate: 1e-4, beta1: 0.9, beta2: 0.999, epsilon: 1e-8, final_factor: 1.0 }
    }
}

impl OptimizerSection {
    /// The step size of step `step` (0-based) of `total`.
    pub fn learning_rate_at(&self, step: u64, total: u64) -> f64 {
        if self.final_factor == 1.0 || total <= 1 {
            return self.learning_rate;
        }
        let progress = (step as f64 / (total - 1) as f64).min(1.0);
        let cosine = 0.5 * (1.0 + (std::f64::consts::PI * progress).cos());
        self.learning_rate * (self.final_factor + (1.0 - self.final_factor) * cosine)
    }
}

/// What one step decodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BatchSection {
    /// Training shapes encoded and reconstructed per step (capped at the training set size).
    pub shapes: usize,
    /// Interpolations `(1−α)z_i + αz_j` between random pairs of the batch, per step.
    pub interpolation_pairs: usize,
    /// Isometric pairs (same style, different pose) for disent-int, per step.
    pub isometric_pairs: usize,
    /// Non-isometric pairs (different style) for disent-ext, per step.
    pub non_isometric_pairs: usize,
}

impl Default for BatchSection {
    fn default() -> Self {
        Self { shapes: 8, interpolation_pairs: 4, isometric_pairs: 2, non_isometric_pairs: 2 }
    }
}

/// How geodesic distances of decoded shapes are computed in the loss.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeodesicSection {
    /// Source rows per decoded shape and step: 0 means all pairs (the paper), k > 0 an
    /// unbiased estimate from k random rows.
    pub sources: usize,
    /// Heat time step `t = t_coef · h²` (h = mean edge length of the decoded shape).
    pub t_coef: f64,
    /// Intrinsic Delaunay flips before building the operators (robust mode).
    pub robust: bool,
    /// In robust mode, the flips of each decoded shape's own geometry (`delaunay`, the
    /// default) or those of the training set's template replayed on every decoding while they
    /// stay valid (`fixed`: distances smooth in the decoded positions between re-flips; see
    /// `heat_geodesics::Triangulation::Fixed`).
    #[serde(skip_serializing_if = "GeodesicTriangulation::is_default")]
    pub triangulation: GeodesicTriangulation,
}

impl Default for GeodesicSection {
    fn default() -> Self {
        Self {
            sources: 0,
            t_coef: 1.0,
            robust: true,
            triangulation: GeodesicTriangulation::Delaunay,
        }
    }
}

/// `[geodesic] triangulation`: which intrinsic triangulation the decodings' geodesics use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GeodesicTriangulation {
    /// Each decoding's own intrinsic Delaunay flips.
    #[default]
    Delaunay,
    /// The template's flips, replayed on every decoding while valid.
    Fixed,
}

impl GeodesicTriangulation {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// Random changes of each encoder input, drawn anew per shape and step (the targets stay the
/// dataset's shapes).
///
/// The defaults are the authors' FAUST transforms: torch_geometric's `RandomRotate(36,
/// axis=1)` (an angle uniform in ±36° about the up axis) and `RandomTranslate(0.005)` (each
/// vertex moved by an offset uniform in ±0.005 m per coordinate: 0.25 % of FAUST's
/// bounding-box diagonal of about 2 m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AugmentSection {
    /// Largest rotation about the up axis, in degrees: angles are uniform in ±this (0 = none,
    /// 180 = any angle).
    pub rotation_degrees: f64,
    /// Largest per-vertex offset per coordinate, as a fraction of the training template's
    /// bounding-box diagonal (0 = none).
    pub jitter: f64,
}

impl Default for AugmentSection {
    fn default() -> Self {
        Self { rotation_degrees: 36.0, jitter: 0.0025 }
    }
}

/// How a term compares a decoded distance `B` with its target `A` (see `limp_losses::ErrorForm`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ErrorFormName {
    /// `(A − B)² / (A² + η)`: the paper's relative error; near pairs weigh most.
    Relative,
    /// `(A − B)²`: the absolute squared error.
    Absolute,
    /// `(A² − B²)²`: the absolute error on squared distances, the authors' released
    /// reconstruction term; far pairs weigh most.
    Squared,
}

impl ErrorFormName {
    /// The loss crate's form.
    pub fn form(self) -> limp_losses::ErrorForm {
        match self {
            Self::Relative => limp_losses::ErrorForm::relative(),
            Self::Absolute => limp_losses::ErrorForm::Absolute,
            Self::Squared => limp_losses::ErrorForm::AbsoluteSquaredDistances,
        }
    }

    /// The power of length the form's error carries: 0 (relative), 2 (absolute), 4 (squared
    /// distances).
    pub fn length_power(self) -> i32 {
        match self {
            Self::Relative => 0,
            Self::Absolute => 2,
            Self::Squared => 4,
        }
    }
}

/// The error forms of the terms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LossSection {
    /// The reconstruction term's error (Eq. 2): `relative` is the paper's, `squared` the
    /// authors' released code's.
    pub reconstruction: ErrorFormName,
    /// The error of the local-Euclidean interpolation and of disent-int (relative in the
    /// paper and the released code).
    pub euclidean: ErrorFormName,
    /// The error of the geodesic interpolation and of disent-ext (absolute in both).
    pub geodesic: ErrorFormName,
    /// The unit of length of the absolute errors: `data` (the dataset's own units, as the
    /// released code) or `mean-distance` (the training shapes' mean geodesic distance, so
    /// that the weights of the absolute terms do not depend on the data's units).
    pub unit: LengthUnit,
}

/// The unit of length in which absolute errors are measured.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LengthUnit {
    /// The dataset's own units (metres for FAUST).
    #[default]
    Data,
    /// The mean geodesic distance between two points of a training shape (mean over the
    /// training shapes of their targets' off-diagonal means).
    MeanDistance,
}

impl Default for LossSection {
    fn default() -> Self {
        Self {
            reconstruction: ErrorFormName::Relative,
            euclidean: ErrorFormName::Relative,
            geodesic: ErrorFormName::Absolute,
            unit: LengthUnit::Data,
        }
    }
}

impl LossSection {
    /// The loss crate's term options for these forms (the other options at their defaults).
    pub fn term_options(&self) -> limp_losses::TermOptions {
        limp_losses::TermOptions {
            reconstruction_error: self.reconstruction.form(),
            euclidean_error: self.euclidean.form(),
            geodesic_error: self.geodesic.form(),
            ..limp_losses::TermOptions::default()
        }
    }
}

/// The loss schedule: the released preset scaled by `length`, or explicit phases.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleSection {
    /// Multiplies every phase length of the released preset (1 = 50 000 steps).
    #[serde(default = "default_length")]
    pub length: f64,
    /// Explicit phases; when given, `length` is ignored.
    #[serde(default)]
    pub custom: Option<Schedule>,
    /// Which metric-preservation priors are on (the ablation of the paper's Table 1).
    #[serde(default)]
    pub priors: Priors,
    /// The KL weight of every phase of the released preset (ignored with `custom`).
    #[serde(default = "default_kl")]
    pub kl: f64,
    /// The weight of the point-wise reconstruction in the data's frame in every phase of the
    /// released preset (ignored with `custom`); 0 = off, as in the paper.
    #[serde(default)]
    pub recon_points: f64,
    /// The weight of the local-Euclidean metric on the reconstructions in every phase of the
    /// released preset (ignored with `custom`); 0 = off, as in the paper.
    #[serde(default)]
    pub recon_local: f64,
}

fn default_kl() -> f64 {
    crate::schedule::DEFAULT_KL_WEIGHT
}

/// The variants of the paper's ablation (Table 1): which prior terms a schedule keeps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Priors {
    /// Every term of the schedule (LIMP).
    #[default]
    All,
    /// Euclidean priors only: the geodesic terms are off.
    Euclidean,
    /// None: reconstruction and KL only (a plain VAE).
    None,
}

fn default_length() -> f64 {
    0.01
}

impl Default for ScheduleSection {
    fn default() -> Self {
        Self {
            length: default_length(),
            custom: None,
            priors: Priors::All,
            kl: default_kl(),
            recon_points: 0.0,
            recon_local: 0.0,
        }
    }
}

impl ScheduleSection {
    /// The schedule this section describes.
    pub fn schedule(&self) -> Schedule {
        let schedule = self.custom.clone().unwrap_or_else(|| {
            let mut released = Schedule::released(self.length);
            for phase in &mut released.phases {
                phase.weights.kl = self.kl;
                phase.weights.terms.reconstruction_points = self.recon_points;
                phase.weights.terms.reconstruction_local = self.recon_local;
            }
            released
        });
        match self.priors {
            Priors::All => schedule,
            Priors::Euclidean => schedule.without_geodesic_priors(),
            Priors::None => schedule.without_priors(),
        }
    }
}

/// The whole training configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Seed of every random draw (weights, batches, α, rotations, sampled rows).
    #[serde(default)]
    pub seed: u64,
    /// The network.
    #[serde(default)]
    pub model: ModelSection,
    /// Adam.
    #[serde(default)]
    pub optimizer: OptimizerSection,
    /// Batch composition.
    #[serde(default)]
    pub batch: BatchSection,
    /// Loss schedule.
    #[serde(default)]
    pub schedule: ScheduleSection,
    /// Geodesics in the loss.
    #[serde(default)]
    pub geodesic: GeodesicSection,
    /// Random changes of the encoder's inputs.
    #[serde(default)]
    pub augment: AugmentSection,
    /// How the loss terms compare distances.
    #[serde(default)]
    pub loss: LossSection,
    /// The up axis of the data: 0 = x, 1 = y (FAUST), 2 = z (the procedural family). When
    /// absent, the dataset's (`dataset.toml`) is used, and y when the dataset does not say;
    /// a run's saved config always holds the axis it trained with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up_axis: Option<usize>,
    /// Write a checkpoint every this many steps (and always at the end).
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: usize,
    /// Stop when this many consecutive steps had to skip a term or failed.
    #[serde(default = "default_max_consecutive_skips")]
    pub max_consecutive_skips: usize,
    /// Stop as diverged when a step's total loss exceeds this many times the median of the
    /// last 100 steps of its phase (0 = never).
    #[serde(default = "default_divergence_factor")]
    pub divergence_factor: f64,
}

fn default_divergence_factor() -> f64 {
    1000.0
}

/// The up axis used when neither the config nor the dataset names one (y, as FAUST).
pub const DEFAULT_UP_AXIS: usize = 1;

fn default_checkpoint_every() -> usize {
    100
}

fn default_max_consecutive_skips() -> usize {
    20
}

impl Default for TrainConfig {
    fn default() -> Self {
        toml::from_str("").expect("every field has a default")
    }
}

/// Why a configuration cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML is malformed or has unknown keys.
    #[error("config {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A value is outside its domain.
    #[error("config {path}: `{key}` {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The key.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The schedule is not usable.
    #[error("config {path}: schedule: {source}")]
    Schedule {
        /// The file.
        path: PathBuf,
        /// The schedule's error.
        source: ScheduleError,
    },
    /// The model section is not usable.
    #[error("config {path}: model: {message}")]
    Model {
        /// The file.
        path: PathBuf,
        /// The model crate's message.
        message: String,
    },
}

impl TrainConfig {
    /// Reads and validates a `train.toml`.
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ConfigError::Read { path: path.to_path_buf(), source })?;
        Self::from_toml(&text, path)
    }

    /// Parses and validates TOML text; `path` names it in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let config: TrainConfig = toml::from_str(text)
            .map_err(|e| ConfigError::Parse { path: path.to_path_buf(), message: e.to_string() })?;
        config.validate(path)?;
        Ok(config)
    }

    /// The TOML text of this config.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a TrainConfig always serializes")
    }

    /// Checks every value; `path` names the config in errors.
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let invalid = |key, reason: &str| ConfigError::Invalid {
            path: path.to_path_buf(),
            key,
            reason: reason.to_string(),
        };
        let o = &self.optimizer;
        if !(o.learning_rate.is_finite() && o.learning_rate > 0.0) {
            return Err(invalid("optimizer.learning_rate", "must be a finite number > 0"));
        }
        for (key, beta) in [("optimizer.beta1", o.beta1), ("optimizer.beta2", o.beta2)] {
            if !(0.0..1.0).contains(&beta) {
                return Err(invalid(key, "must lie in [0, 1)"));
            }
        }
        if !(o.epsilon.is_finite() && o.epsilon > 0.0) {
            return Err(invalid("optimizer.epsilon", "must be a finite number > 0"));
        }
        if !(o.final_factor > 0.0 && o.final_factor <= 1.0) {
            return Err(invalid("optimizer.final_factor", "must lie in (0, 1]"));
        }
        if self.batch.shapes < 2 {
            return Err(invalid(
                "batch.shapes",
                "must be at least 2 (pairs are drawn from the batch)",
            ));
        }
        if !(self.geodesic.t_coef.is_finite() && self.geodesic.t_coef > 0.0) {
            return Err(invalid("geodesic.t_coef", "must be a finite number > 0"));
        }
        if !(self.schedule.length.is_finite() && self.schedule.length > 0.0) {
            return Err(invalid("schedule.length", "must be a finite number > 0"));
        }
        if self.up_axis.is_some_and(|axis| axis > 2) {
            return Err(invalid("up_axis", "must be 0 (x), 1 (y) or 2 (z)"));
        }
        let a = &self.augment;
        if !(a.rotation_degrees.is_finite() && (0.0..=180.0).contains(&a.rotation_degrees)) {
            return Err(invalid("augment.rotation_degrees", "must lie in [0, 180]"));
        }
        if !(a.jitter.is_finite() && (0.0..0.1).contains(&a.jitter)) {
            return Err(invalid(
                "augment.jitter",
                "must lie in [0, 0.1) (a fraction of the bounding-box diagonal)",
            ));
        }
        if !(self.divergence_factor.is_finite()
            && (self.divergence_factor == 0.0 || self.divergence_factor > 1.0))
        {
            return Err(invalid("divergence_factor", "must be 0 (off) or a finite number > 1"));
        }
        if self.checkpoint_every == 0 {
            return Err(invalid("checkpoint_every", "must be at least 1"));
        }
        self.schedule
            .schedule()
            .validate()
            .map_err(|source| ConfigError::Schedule { path: path.to_path_buf(), source })?;
        match &self.model.custom {
            Some(custom) => custom.validate().map_err(|e| ConfigError::Model {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?,
            None => {
                Preset::from_name(&self.model.preset).map_err(|e| ConfigError::Model {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                })?;
            }
        }
        Ok(())
    }

    /// The up axis this config trains with when the dataset says `dataset_up_axis`: the
    /// config's own, else the dataset's, else [`DEFAULT_UP_AXIS`].
    pub fn resolved_up_axis(&self, dataset_up_axis: Option<usize>) -> usize {
        self.up_axis.or(dataset_up_axis).unwrap_or(DEFAULT_UP_AXIS)
    }

    /// The network's config for shapes of `num_points` vertices.
    pub fn model_config(&self, num_points: usize) -> Result<ModelConfig, String> {
        match &self.model.custom {
            Some(custom) if custom.num_points != num_points => Err(format!(
                "the custom model has num_points = {} but the data has {num_points} vertices",
                custom.num_points
            )),
            Some(custom) => Ok(custom.clone()),
            None => Preset::from_name(&self.model.preset)
                .map(|preset| ModelConfig::preset(preset, num_points))
                .map_err(|e| e.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<TrainConfig, ConfigError> {
        TrainConfig::from_toml(text, Path::new("train.toml"))
    }

    #[test]
    fn empty_file_is_the_default_config() {
        let c = parse("").unwrap();
        assert_eq!(c, TrainConfig::default());
        assert_eq!(c.model.preset, "small");
        assert_eq!(c.schedule.schedule().total_steps(), 500);
    }

    #[test]
    fn round_trips_through_toml() {
        let mut c = TrainConfig { seed: 42, ..TrainConfig::default() };
        c.geodesic.sources = 64;
        c.schedule.custom = Some(Schedule::released(0.002));
        let back = parse(&c.to_toml()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn priors_select_the_ablation_variants() {
        let weights = |priors: &str| {
            let c = parse(&format!("[schedule]\npriors = \"{priors}\"\n")).unwrap();
            c.schedule.schedule().phases.iter().map(|p| p.weights).collect::<Vec<_>>()
        };
        let all = weights("all");
        let euclidean = weights("euclidean");
        let none = weights("none");
        assert_eq!(
            all,
            TrainConfig::default()
                .schedule
                .schedule()
                .phases
                .iter()
                .map(|p| p.weights)
                .collect::<Vec<_>>()
        );
        assert!(
            all.iter()
                .any(|w| w.terms.interpolation_geodesic > 0.0 && w.terms.disent_extrinsic > 0.0)
        );
        assert!(
            euclidean
                .iter()
                .all(|w| w.terms.interpolation_geodesic == 0.0 && w.terms.disent_extrinsic == 0.0)
        );
        assert!(
            euclidean
                .iter()
                .any(|w| w.terms.interpolation_local_euclidean > 0.0
                    && w.terms.disent_intrinsic > 0.0)
        );
        assert!(none.iter().all(|w| !w.needs_pairs() && w.terms.reconstruction > 0.0));
        let e = parse("[schedule]\npriors = \"some\"\n").unwrap_err().to_string();
        assert!(e.contains("priors"), "{e}");
        let mut c = TrainConfig::default();
        c.schedule.priors = Priors::Euclidean;
        assert_eq!(parse(&c.to_toml()).unwrap(), c);
    }

    #[test]
    fn errors_name_the_file_and_key() {
        let e = parse("[optimizer]\nlearning_rate = -1.0\n").unwrap_err().to_string();
        assert!(e.contains("train.toml") && e.contains("optimizer.learning_rate"), "{e}");
        let e = parse("[batch]\nshapes = 1\n").unwrap_err().to_string();
        assert!(e.contains("batch.shapes"), "{e}");
        let e = parse("[model]\npreset = \"huge\"\n").unwrap_err().to_string();
        assert!(e.contains("model") && e.contains("huge"), "{e}");
        let e = parse("seeed = 3\n").unwrap_err().to_string();
        assert!(e.contains("seeed"), "{e}");
        let e = parse("up_axis = 5\n").unwrap_err().to_string();
        assert!(e.contains("up_axis"), "{e}");
    }

    #[test]
    fn augmentation_and_error_forms_are_read_and_checked() {
        let c = parse("").unwrap();
        assert_eq!(c.augment, AugmentSection { rotation_degrees: 36.0, jitter: 0.0025 });
        assert_eq!(c.loss.reconstruction, ErrorFormName::Relative);
        let c = parse(
            "[augment]\nrotation_degrees = 180.0\njitter = 0.0\n[loss]\nreconstruction = \"absolute\"\n",
        )
        .unwrap();
        assert_eq!(c.augment.rotation_degrees, 180.0);
        assert_eq!(c.loss.term_options().reconstruction_error, limp_losses::ErrorForm::Absolute);
        assert_eq!(ErrorFormName::Squared.form(), limp_losses::ErrorForm::AbsoluteSquaredDistances);
        assert_eq!(parse(&c.to_toml()).unwrap(), c);
        for (text, key) in [
            ("[augment]\nrotation_degrees = 200.0\n", "augment.rotation_degrees"),
            ("[augment]\nrotation_degrees = nan\n", "augment.rotation_degrees"),
            ("[augment]\njitter = -0.1\n", "augment.jitter"),
            ("[augment]\njitter = 0.5\n", "augment.jitter"),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.contains(key), "{text}: {e}");
        }
        let e = parse("[loss]\nreconstruction = \"cubic\"\n").unwrap_err().to_string();
        assert!(e.contains("cubic"), "{e}");
    }

    #[test]
    fn the_up_axis_comes_from_the_config_then_the_dataset() {
        let c = parse("").unwrap();
        assert_eq!(c.up_axis, None);
        assert!(!c.to_toml().contains("up_axis"));
        assert_eq!(c.resolved_up_axis(Some(2)), 2);
        assert_eq!(c.resolved_up_axis(None), DEFAULT_UP_AXIS);
        let c = parse("up_axis = 0\n").unwrap();
        assert_eq!(c.resolved_up_axis(Some(2)), 0);
    }

    #[test]
    fn kl_and_point_weights_reach_every_released_phase() {
        let c = parse("[schedule]\nkl = 0.01\nrecon_points = 0.5\npriors = \"none\"\n").unwrap();
        let phases = c.schedule.schedule().phases;
        assert_eq!(phases.len(), 4);
        assert!(
            phases
                .iter()
                .all(|p| p.weights.kl == 0.01 && p.weights.terms.reconstruction_points == 0.5)
        );
        let d = parse("").unwrap().schedule.schedule().phases;
        assert!(d.iter().all(|p| p.weights.terms.reconstruction_points == 0.0
            && p.weights.kl == crate::schedule::DEFAULT_KL_WEIGHT));
        let e = parse("[schedule]\nrecon_points = -1.0\n").unwrap_err().to_string();
        assert!(e.contains("recon_points"), "{e}");
    }

    #[test]
    fn the_learning_rate_decays_by_half_a_cosine_when_asked() {
        let constant = parse("[optimizer]\nlearning_rate = 0.01\n").unwrap().optimizer;
        assert!((0..10).all(|s| constant.learning_rate_at(s, 10) == 0.01));
        let o = parse("[optimizer]\nlearning_rate = 0.01\nfinal_factor = 0.1\n").unwrap().optimizer;
        assert_eq!(o.learning_rate_at(0, 11), 0.01);
        assert!((o.learning_rate_at(10, 11) - 0.001).abs() < 1e-15);
        assert!((o.learning_rate_at(5, 11) - 0.0055).abs() < 1e-12, "halfway: the mean");
        let rates: Vec<f64> = (0..11).map(|s| o.learning_rate_at(s, 11)).collect();
        assert!(rates.windows(2).all(|w| w[1] < w[0]), "{rates:?}");
        // Past the end (more --iterations than the schedule), the last rate.
        assert_eq!(o.learning_rate_at(40, 11), o.learning_rate_at(10, 11));
        for bad in ["0.0", "1.5", "nan"] {
            let e = parse(&format!("[optimizer]\nfinal_factor = {bad}\n")).unwrap_err();
            assert!(e.to_string().contains("optimizer.final_factor"), "{bad}: {e}");
        }
    }

    #[test]
    fn custom_model_must_match_the_data() {
        let mut c = TrainConfig::default();
        c.model.custom = Some(ModelConfig::preset(Preset::Small, 100));
        assert!(c.model_config(100).is_ok());
        assert!(c.model_config(120).unwrap_err().contains("120"));
    }
}
