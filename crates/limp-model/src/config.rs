//! Model configuration: the presets of DESIGN.md §6 and fully custom sizes from TOML.
//!
//! This is based on: the supplementary table of Cosmo et al., "LIMP: Learning Latent Shape
//! Representations with Metric Preservation Priors" (ECCV 2020), and the released FAUST network.
//!
//! Reading of the paper's table: a list that starts with the width of the previous block's output
//! includes it ("PointNet (MLP) 512,256,128,256" is 512 → 256 → 128 → 2·128), so the hidden widths
//! stored here exclude both ends. The spatial transform's "ST (MLP) 512,256" is read the same way:
//! pooled 512 → 256 → 9.

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// The largest number of layers in one stack (per-point layers, FC layers, decoder layers).
///
/// dfdx 0.13 visits a module's tensors through a static function that cannot see the instance,
/// so the number of layer slots of a stack is fixed at compile time; unused slots hold empty
/// tensors that no visitor of this crate saves or updates (see `layers::LayerStack`).
pub const MAX_STACK_DEPTH: usize = 8;

/// Size of the latent code and its split into intrinsic (style) and extrinsic (pose) blocks.
///
/// The code is laid out as `z = (z_int | z_ext)`: columns `0..intrinsic` then
/// `intrinsic..intrinsic + extrinsic`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatentSplit {
    /// Width of the intrinsic block `z_int`.
    pub intrinsic: usize,
    /// Width of the extrinsic block `z_ext`.
    pub extrinsic: usize,
}

impl LatentSplit {
    /// Total latent width `L = intrinsic + extrinsic`.
    pub fn total(&self) -> usize {
        self.intrinsic + self.extrinsic
    }

    /// Column range of the intrinsic block.
    pub fn intrinsic_range(&self) -> std::ops::Range<usize> {
        0..self.intrinsic
    }

    /// Column range of the extrinsic block.
    pub fn extrinsic_range(&self) -> std::ops::Range<usize> {
        self.intrinsic..self.total()
    }

    /// `(1−α) a + α b`, coordinate by coordinate (computed in f64), for codes of this split's
    /// width. At α = 0 and α = 1 it returns `a` and `b` exactly.
    pub fn lerp(&self, a: &[f32], b: &[f32], alpha: f64) -> Vec<f32> {
        self.check_widths("lerp", a, b);
        let mut code = a.to_vec();
        lerp_into(&mut code, a, b, alpha);
        code
    }

    /// `(lerp(z_int(source), z_int(target), α) | z_ext(source))`: the style moves towards
    /// `target`'s, the pose of `source` stays (the plan's
    /// [`DecodedCode::intrinsic_interpolation`](crate::DecodedCode::intrinsic_interpolation)).
    pub fn lerp_intrinsic(&self, source: &[f32], target: &[f32], alpha: f64) -> Vec<f32> {
        self.check_widths("lerp_intrinsic", source, target);
        let block = self.intrinsic_range();
        let mut code = source.to_vec();
        lerp_into(&mut code[block.clone()], &source[block.clone()], &target[block], alpha);
        code
    }

    /// `(z_int(source) | lerp(z_ext(source), z_ext(target), α))`: the pose moves towards
    /// `target`'s, the style of `source` stays (the plan's
    /// [`DecodedCode::extrinsic_interpolation`](crate::DecodedCode::extrinsic_interpolation)).
    pub fn lerp_extrinsic(&self, source: &[f32], target: &[f32], alpha: f64) -> Vec<f32> {
        self.check_widths("lerp_extrinsic", source, target);
        let block = self.extrinsic_range();
        let mut code = source.to_vec();
        lerp_into(&mut code[block.clone()], &source[block.clone()], &target[block], alpha);
        code
    }

    /// `(z_int(style) | z_ext(pose))`: the style (intrinsic block) of one code with the pose
    /// (extrinsic block) of another (the plan's [`DecodedCode::swap`](crate::DecodedCode::swap)).
    pub fn swap(&self, style: &[f32], pose: &[f32]) -> Vec<f32> {
        self.check_widths("swap", style, pose);
        let mut code = style.to_vec();
        code[self.extrinsic_range()].copy_from_slice(&pose[self.extrinsic_range()]);
        code
    }

    /// Codes of another width are a contract violation of the caller (the model's codes all
    /// have its split's width).
    fn check_widths(&self, what: &str, a: &[f32], b: &[f32]) {
        assert!(
            a.len() == self.total() && b.len() == self.total(),
            "LatentSplit::{what}: codes of {} and {} entries for a latent width of {}",
            a.len(),
            b.len(),
            self.total()
        );
    }
}

/// `out = (1−α) a + α b` in f64, rounded to f32; `a` and `b` themselves at α = 0 and 1.
fn lerp_into(out: &mut [f32], a: &[f32], b: &[f32], alpha: f64) {
    if alpha == 0.0 {
        out.copy_from_slice(a);
    } else if alpha == 1.0 {
        out.copy_from_slice(b);
    } else {
        for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
            *o = ((1.0 - alpha) * f64::from(x) + alpha * f64::from(y)) as f32;
        }
    }
}

/// PointNet spatial transform: per-point layers, max-pool, FC layers, then a 3×3 matrix that
/// starts at the identity.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpatialTransformConfig {
    /// Output widths of the per-point shared layers (input width 3).
    pub point_widths: Vec<usize>,
    /// Hidden widths of the FC layers after the max-pool (the final 9-wide layer is implicit).
    pub fc_widths: Vec<usize>,
}

/// PointNet encoder.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderConfig {
    /// Optional spatial transform applied to the input points first.
    pub spatial_transform: Option<SpatialTransformConfig>,
    /// Output widths of the per-point shared layers (input width 3).
    pub point_widths: Vec<usize>,
    /// Hidden widths of the FC layers after the max-pool (the two L-wide heads are implicit).
    pub fc_widths: Vec<usize>,
    /// Batch normalization after every per-point and FC layer (before its ReLU).
    pub batch_norm: bool,
}

/// MLP decoder: latent code → hidden layers (LeakyReLU) → `3N` outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecoderConfig {
    /// Hidden widths (input width L, output width 3N are implicit).
    pub hidden_widths: Vec<usize>,
    /// Negative slope of the LeakyReLU of the hidden layers, in `[0, 1)`.
    pub leaky_relu_slope: f32,
    /// Batch normalization after every hidden layer (off in the presets).
    pub batch_norm: bool,
}

/// Batch normalization constants (PyTorch's `BatchNorm1d` semantics).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchNormConfig {
    /// Added to the variance before the square root so that a constant channel does not divide
    /// by zero; PyTorch's default 1e-5.
    pub epsilon: f32,
    /// Weight of the new batch statistic in the running average (PyTorch's default 0.1).
    pub momentum: f32,
}

impl Default for BatchNormConfig {
    fn default() -> Self {
        Self { epsilon: 1e-5, momentum: 0.1 }
    }
}

/// Everything that fixes the network's shapes. Two models with equal configs have parameter
/// tensors of identical names and shapes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Number of points (mesh vertices) N of every input and decoded shape.
    pub num_points: usize,
    /// Latent width and its split.
    pub latent: LatentSplit,
    /// Encoder sizes.
    pub encoder: EncoderConfig,
    /// Decoder sizes.
    pub decoder: DecoderConfig,
    /// Batch normalization constants.
    #[serde(default)]
    pub batch_norm: BatchNormConfig,
}

/// A named preset of DESIGN.md §6.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// FAUST / DFAUST: spatial transform, 4 per-point layers, latent 128 (96 | 32).
    Faust,
    /// COMA: 2 per-point layers, latent 32 (24 | 8).
    Coma,
    /// TOSCA / HANDS: 3 per-point layers, latent 32 (24 | 8).
    Small,
}

impl Preset {
    /// Parses `faust`, `coma` or `small`.
    pub fn from_name(name: &str) -> Result<Self, ConfigError> {
        match name {
            "faust" => Ok(Self::Faust),
            "coma" => Ok(Self::Coma),
            "small" => Ok(Self::Small),
            other => Err(ConfigError::UnknownPreset { name: other.to_owned() }),
        }
    }
}

/// The LeakyReLU slope of the decoder in all presets (PyTorch's default).
const DEFAULT_LEAKY_SLOPE: f32 = 0.01;

impl ModelConfig {
    /// The preset's sizes for `num_points` points.
    pub fn preset(preset: Preset, num_points: usize) -> Self {
        let (transform, point, fc, latent, decoder) = match preset {
            Preset::Faust => (
                Some(SpatialTransformConfig {
                    point_widths: vec![64, 128, 512],
                    fc_widths: vec![256],
                }),
                vec![32, 128, 256, 512],
                vec![256, 128],
                LatentSplit { intrinsic: 96, extrinsic: 32 },
                vec![1024, 2048],
            ),
            Preset::Coma => (
                None,
                vec![64, 128],
                vec![64],
                LatentSplit { intrinsic: 24, extrinsic: 8 },
                vec![256],
            ),
            Preset::Small => (
                None,
                vec![64, 64, 128],
                vec![64, 64],
                LatentSplit { intrinsic: 24, extrinsic: 8 },
                vec![64, 128],
            ),
        };
        Self {
            num_points,
            latent,
            encoder: EncoderConfig {
                spatial_transform: transform,
                point_widths: point,
                fc_widths: fc,
                batch_norm: true,
            },
            decoder: DecoderConfig {
                hidden_widths: decoder,
                leaky_relu_slope: DEFAULT_LEAKY_SLOPE,
                batch_norm: false,
            },
            batch_norm: BatchNormConfig::default(),
        }
    }

    /// Parses a TOML document. Either a full config, or `preset = "faust" | "coma" | "small"`
    /// plus `num_points = N` (other keys then are an error).
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct PresetOnly {
            preset: String,
            num_points: usize,
        }
        let table: toml::Table = toml::from_str(text)
            .map_err(|error| ConfigError::Toml { message: error.to_string() })?;
        let config = if table.contains_key("preset") {
            let only: PresetOnly = table.try_into().map_err(|error: toml::de::Error| {
                ConfigError::Toml { message: error.to_string() }
            })?;
            Self::preset(Preset::from_name(&only.preset)?, only.num_points)
        } else {
            table.try_into().map_err(|error: toml::de::Error| ConfigError::Toml {
                message: error.to_string(),
            })?
        };
        config.validate()?;
        Ok(config)
    }

    /// Writes the full config as TOML (every size explicit).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a ModelConfig always serializes to TOML")
    }

    /// Checks every size: widths ≥ 1, depths ≤ [`MAX_STACK_DEPTH`], N ≥ 1, both latent blocks
    /// ≥ 1, finite batch-norm constants, a LeakyReLU slope in `[0, 1)`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.num_points == 0 {
            return Err(ConfigError::Invalid {
                field: "num_points".into(),
                reason: "must be ≥ 1".into(),
            });
        }
        if self.latent.intrinsic == 0 || self.latent.extrinsic == 0 {
            return Err(ConfigError::Invalid {
                field: "latent".into(),
                reason: "both blocks must be ≥ 1 wide".into(),
            });
        }
        let mut stacks: Vec<(&str, &[usize], bool)> = vec![
            ("encoder.point_widths", &self.encoder.point_widths, true),
            ("encoder.fc_widths", &self.encoder.fc_widths, false),
            ("decoder.hidden_widths", &self.decoder.hidden_widths, false),
        ];
        if let Some(transform) = &self.encoder.spatial_transform {
            stacks.push(("encoder.spatial_transform.point_widths", &transform.point_widths, true));
            stacks.push(("encoder.spatial_transform.fc_widths", &transform.fc_widths, false));
        }
        for (field, widths, needs_one) in stacks {
            if needs_one && widths.is_empty() {
                return Err(ConfigError::Invalid {
                    field: field.into(),
                    reason: "needs ≥ 1 layer".into(),
                });
            }
            if widths.len() > MAX_STACK_DEPTH {
                return Err(ConfigError::Invalid {
                    field: field.into(),
                    reason: format!("{} layers, at most {MAX_STACK_DEPTH} supported", widths.len()),
                });
            }
            if let Some(index) = widths.iter().position(|&width| width == 0) {
                return Err(ConfigError::Invalid {
                    field: format!("{field}[{index}]"),
                    reason: "width must be ≥ 1".into(),
                });
            }
        }
        let slope = self.decoder.leaky_relu_slope;
        if !(0.0..1.0).contains(&slope) {
            return Err(ConfigError::Invalid {
                field: "decoder.leaky_relu_slope".into(),
                reason: format!("{slope} is not in [0, 1)"),
            });
        }
        let norm = self.batch_norm;
        if !(norm.epsilon.is_finite() && norm.epsilon > 0.0) {
            return Err(ConfigError::Invalid {
                field: "batch_norm.epsilon".into(),
                reason: format!("{} must be finite and > 0", norm.epsilon),
            });
        }
        if !(0.0..=1.0).contains(&norm.momentum) {
            return Err(ConfigError::Invalid {
                field: "batch_norm.momentum".into(),
                reason: format!("{} is not in [0, 1]", norm.momentum),
            });
        }
        Ok(())
    }

    /// Human-readable list of the fields where `self` and `other` differ (empty when equal).
    pub fn differences(&self, other: &Self) -> Vec<String> {
        let left = serde_json::to_value(self).expect("config serializes");
        let right = serde_json::to_value(other).expect("config serializes");
        let mut out = Vec::new();
        diff_values("", &left, &right, &mut out);
        out
    }
}

fn diff_values(
    path: &str,
    left: &serde_json::Value,
    right: &serde_json::Value,
    out: &mut Vec<String>,
) {
    match (left, right) {
        (serde_json::Value::Object(a), serde_json::Value::Object(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            for key in keys {
                let child = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
                let null = serde_json::Value::Null;
                diff_values(&child, a.get(key).unwrap_or(&null), b.get(key).unwrap_or(&null), out);
            }
        }
        _ if left != right => out.push(format!("{path}: {left} vs {right}")),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_follow_the_table_and_validate() {
        let faust = ModelConfig::preset(Preset::Faust, 2500);
        assert_eq!(faust.latent.total(), 128);
        assert_eq!(faust.encoder.point_widths, [32, 128, 256, 512]);
        assert!(faust.encoder.spatial_transform.is_some());
        assert_eq!(faust.decoder.hidden_widths, [1024, 2048]);
        for preset in [Preset::Faust, Preset::Coma, Preset::Small] {
            let config = ModelConfig::preset(preset, 1000);
            config.validate().unwrap();
            // The paper reserves 25 % of the code for the extrinsic part.
            assert_eq!(config.latent.extrinsic * 4, config.latent.total());
        }
    }

    #[test]
    fn toml_round_trips_and_accepts_presets() {
        let config = ModelConfig::preset(Preset::Small, 321);
        let text = config.to_toml_string();
        assert_eq!(ModelConfig::from_toml_str(&text).unwrap(), config);
        let preset = ModelConfig::from_toml_str("preset = \"coma\"\nnum_points = 77\n").unwrap();
        assert_eq!(preset, ModelConfig::preset(Preset::Coma, 77));
    }

    #[test]
    fn bad_toml_is_a_clear_error() {
        let error = ModelConfig::from_toml_str("preset = \"huge\"\nnum_points = 5\n").unwrap_err();
        assert!(error.to_string().contains("huge"), "{error}");
        let mut config = ModelConfig::preset(Preset::Small, 10);
        config.encoder.fc_widths[1] = 0;
        let error = ModelConfig::from_toml_str(&config.to_toml_string()).unwrap_err();
        assert!(error.to_string().contains("encoder.fc_widths[1]"), "{error}");
        config.encoder.fc_widths = vec![4; MAX_STACK_DEPTH + 1];
        assert!(config.validate().is_err());
        let error = ModelConfig::from_toml_str("num_points = 3\nfoo = 1\n").unwrap_err();
        assert!(matches!(error, ConfigError::Toml { .. }));
    }

    #[test]
    fn differences_name_the_field() {
        let a = ModelConfig::preset(Preset::Small, 10);
        let mut b = a.clone();
        b.decoder.hidden_widths = vec![64, 256];
        let differences = a.differences(&b);
        assert_eq!(differences.len(), 1);
        assert!(differences[0].starts_with("decoder.hidden_widths"), "{differences:?}");
        assert!(a.differences(&a).is_empty());
    }

    const SPLIT: LatentSplit = LatentSplit { intrinsic: 3, extrinsic: 2 };

    #[test]
    fn lerp_is_exact_at_its_ends() {
        let split = LatentSplit { intrinsic: 2, extrinsic: 1 };
        let (a, b) = ([1.0f32, -2.0, 0.1], [3.0f32, 2.0, 0.3]);
        assert_eq!(split.lerp(&a, &b, 0.0), a.to_vec());
        assert_eq!(split.lerp(&a, &b, 1.0), b.to_vec());
        assert_eq!(split.lerp(&a, &b, 0.5), vec![2.0, 0.0, 0.2]);
        assert_eq!(split.lerp(&[0.0, 2.0, 0.0], &[1.0, 0.0, 0.0], 0.25), vec![0.25, 1.5, 0.0]);
    }

    #[test]
    fn swap_takes_each_block_from_its_code() {
        let style = [1.0, 2.0, 3.0, 4.0, 5.0];
        let pose = [-1.0, -2.0, -3.0, -4.0, -5.0];
        assert_eq!(SPLIT.swap(&style, &pose), vec![1.0, 2.0, 3.0, -4.0, -5.0]);
    }

    #[test]
    fn block_interpolations_move_one_block() {
        let a = [0.0, 0.0, 0.0, 0.0, 0.0];
        let b = [1.0, 2.0, 3.0, 4.0, 8.0];
        assert_eq!(SPLIT.lerp_intrinsic(&a, &b, 0.5), vec![0.5, 1.0, 1.5, 0.0, 0.0]);
        assert_eq!(SPLIT.lerp_intrinsic(&a, &b, 1.0), SPLIT.swap(&b, &a));
        assert_eq!(SPLIT.lerp_extrinsic(&a, &b, 0.0), a.to_vec());
        assert_eq!(SPLIT.lerp_extrinsic(&a, &b, 0.5), vec![0.0, 0.0, 0.0, 2.0, 4.0]);
        assert_eq!(SPLIT.lerp_extrinsic(&a, &b, 1.0), SPLIT.swap(&a, &b));
    }

    #[test]
    #[should_panic(expected = "latent width of 5")]
    fn codes_of_another_width_are_a_contract_violation() {
        SPLIT.swap(&[0.0; 5], &[0.0; 4]);
    }
}
