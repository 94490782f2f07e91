//! The evaluation metrics of a LIMP model, exactly as DESIGN.md §8 defines them.
//!
//! This is based on: Cosmo et al., "LIMP: Learning Latent Shape Representations with Metric
//! Preservation Priors", ECCV 2020, §4 (Table 1: interpolation and disentanglement errors).
//!
//! Every metric compares decodings with the data; the model is any [`ShapeCodec`] (a trained
//! run, [`limp_train::TrainedModel`], is one; the tests use exact oracles). Geodesic distances
//! of decodings use the same heat method and options as the dataset's cached targets (robust,
//! t = h², symmetrized), so a perfect decoding scores 0.

use crate::EvalError;
use heat_geodesics::{HeatGeodesicSolver, Sources};
use limp_data::align::{Reflections, align, diameter, mean_point_distance};
use limp_model::ShapeCodec;
use serde::{Deserialize, Serialize};

/// One shape of the evaluation data.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalShape {
    /// Name (file stem).
    pub name: String,
    /// Style label (equal labels: near-isometric shapes).
    pub style: String,
    /// Pose label.
    pub pose: String,
    /// Whether the shape was held out of training.
    pub test: bool,
    /// Vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// `D_g(X)`, `n × n` row-major (the dataset's cached heat-geodesic target).
    pub geodesic: Vec<f32>,
}

/// The data a model is evaluated on: every shape of a dataset, with shared faces.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalData {
    /// Faces shared by the shapes and the decodings.
    pub faces: Vec<[u32; 3]>,
    /// The shapes, in the dataset's order.
    pub shapes: Vec<EvalShape>,
    /// The heat method of the targets (`dataset.toml`'s `[targets]`): decodings are measured
    /// with it unless [`EvalOptions::heat`] says otherwise.
    pub heat: heat_geodesics::HeatOptions,
}

impl EvalData {
    /// Every shape of the dataset in `dir` with its geodesic target (read from the dataset's
    /// cache, computed and stored there when missing).
    pub fn load(dir: &std::path::Path) -> Result<Self, EvalError> {
        let manifest = limp_data::DatasetManifest::read(dir)
            .map_err(|e| EvalError::Data { message: e.to_string() })?;
        let (set, _) = limp_train::load_shapes(dir, None)?;
        let shapes = set
            .shapes
            .into_iter()
            .zip(&manifest.shapes)
            .map(|(s, entry)| EvalShape {
                name: s.name,
                style: s.style,
                pose: s.pose,
                test: entry.split == limp_data::Split::Test,
                positions: s.positions,
                geodesic: s.geodesic,
            })
            .collect();
        Ok(Self { faces: set.faces, shapes, heat: manifest.target_metric().options })
    }

    /// Vertices per shape.
    pub fn num_vertices(&self) -> usize {
        self.shapes.first().map_or(0, |s| s.positions.len())
    }

    /// The shape with these labels, if the data has one.
    pub fn find(&self, style: &str, pose: &str) -> Option<usize> {
        self.shapes.iter().position(|s| s.style == style && s.pose == pose)
    }
}

/// Which shapes the interpolation and reconstruction metrics use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EvalSplit {
    /// Shapes held out of training.
    Test,
    /// Training shapes.
    Train,
    /// Every shape.
    All,
}

/// Options of [`evaluate`].
#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    /// Shapes whose pairs the interpolation error is measured on. When the split has fewer than
    /// two shapes, every shape is used (and the report says so).
    pub split: EvalSplit,
    /// Interpolation weights α.
    pub alphas: Vec<f64>,
    /// At most this many interpolation pairs (evenly spaced in the list of all pairs).
    pub max_pairs: usize,
    /// At most this many disentanglement pairs.
    pub max_disentanglement_pairs: usize,
    /// The heat method for decodings (`None`, the default: the targets', [`EvalData::heat`]).
    pub heat: Option<heat_geodesics::HeatOptions>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            split: EvalSplit::Test,
            alphas: vec![0.25, 0.5, 0.75],
            max_pairs: 24,
            max_disentanglement_pairs: 48,
            heat: None,
        }
    }
}

/// Mean, median and tail of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of values.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest value.
    pub max: f64,
}

impl Summary {
    /// Summarizes `values` (non-finite values are a bug of the caller and panic in debug).
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        debug_assert!(values.iter().all(|v| v.is_finite()));
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let quantile = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
        Some(Self {
            count: sorted.len(),
            mean: sorted.iter().sum::<f64>() / sorted.len() as f64,
            median: quantile(0.5),
            p90: quantile(0.9),
            p99: quantile(0.99),
            max: sorted[sorted.len() - 1],
        })
    }
}

/// Reconstruction of one shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShapeError {
    /// The shape.
    pub name: String,
    /// Held out of training.
    pub test: bool,
    /// Mean point-to-point distance after rigid alignment, data units.
    pub distance: f64,
    /// The same, % of the shape's diameter.
    pub percent_of_diameter: f64,
    /// The angle of the rotation that aligns the decoding to the data, degrees (of its proper
    /// part when it is a reflection): 0 when the decoding comes out in the data's frame.
    pub frame_degrees: f64,
    /// Whether that alignment needed a reflection (a mirrored decoding).
    pub mirrored: bool,
}

/// The rotation angle of an orthogonal `R` in degrees — of `−R` when `det R < 0` (`R` is then
/// the point reflection `−I` composed with the rotation `−R`) — and whether `R` reflects.
pub fn frame_of(rotation: &[[f64; 3]; 3]) -> (f64, bool) {
    let r = rotation;
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    let mirrored = det < 0.0;
    let sign = if mirrored { -1.0 } else { 1.0 };
    let trace = sign * (r[0][0] + r[1][1] + r[2][2]);
    (((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees(), mirrored)
}

/// One interpolation of a pair at one α.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InterpolationSample {
    /// First shape (α = 0).
    pub first: String,
    /// Second shape (α = 1).
    pub second: String,
    /// Same style (an isometric pair).
    pub isometric: bool,
    /// α.
    pub alpha: f64,
    /// Interpolation error of this decoding (relative: 0.01 = 1 %).
    pub error: f64,
    /// The same against the interpolated geodesics of the two **decoded** endpoints,
    /// `(1 − α) D_g(dec z_i) + α D_g(dec z_j)` (the target of the paper's Eq. 3, whose `X′` are
    /// decodings): how far the path is from the metric interpolation of its own ends, whatever
    /// the endpoints' reconstruction error. `None` when an endpoint's geodesics failed.
    #[serde(default)]
    pub decoded_endpoints_error: Option<f64>,
}

/// One disentanglement swap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SwapSample {
    /// Shape giving the style (z_int).
    pub style_of: String,
    /// Shape giving the pose (z_ext).
    pub pose_of: String,
    /// Ground-truth shape with that style and pose.
    pub target: String,
    /// Mean point distance of the swapped decoding to the target after alignment.
    pub distance: f64,
    /// The same, % of the target's diameter.
    pub percent_of_diameter: f64,
    /// Baseline: the style shape's own reconstruction against the target, % of diameter.
    pub baseline_percent_of_diameter: f64,
}

/// Everything [`evaluate`] measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Vertices per shape.
    pub num_vertices: usize,
    /// The split the interpolation pairs were drawn from (after any fallback).
    pub interpolation_split: EvalSplit,
    /// Why the requested split was replaced, if it was.
    pub split_note: Option<String>,
    /// Reconstruction of every shape.
    pub reconstruction: Vec<ShapeError>,
    /// Every interpolated decoding.
    pub interpolation: Vec<InterpolationSample>,
    /// Interpolation error: mean over every decoding of [`InterpolationSample::error`].
    pub interpolation_error: Option<f64>,
    /// The same over same-style pairs.
    pub interpolation_error_isometric: Option<f64>,
    /// The same over different-style pairs.
    pub interpolation_error_non_isometric: Option<f64>,
    /// Mean of [`InterpolationSample::decoded_endpoints_error`] over the decodings that have it.
    #[serde(default)]
    pub interpolation_error_decoded_endpoints: Option<f64>,
    /// The interpolation error at α = 0 and 1: for each shape that ends an evaluation pair, the
    /// geodesic distortion of its reconstruction against the data's geodesics (the definition
    /// of [`InterpolationSample::error`] with the reconstruction as the decoding); mean over
    /// those shapes. The interpolation error of a path starts from its ends' values.
    #[serde(default)]
    pub endpoint_geodesic_error: Option<f64>,
    /// Per-vertex distortion over every interpolated decoding (relative units).
    pub distortion: Option<Summary>,
    /// Every disentanglement swap.
    pub disentanglement: Vec<SwapSample>,
    /// Mean of [`SwapSample::distance`].
    pub disentanglement_error: Option<f64>,
    /// Mean of [`SwapSample::percent_of_diameter`].
    pub disentanglement_percent: Option<f64>,
    /// Mean of [`SwapSample::baseline_percent_of_diameter`].
    pub disentanglement_baseline_percent: Option<f64>,
    /// Decodings whose geodesics could not be computed (degenerate), skipped.
    pub failed_decodings: usize,
}

/// Per-vertex metric distortion of a decoding: `δ_i = mean_{j≠i} |D_ij − T_ij| / mean_{k≠l} T_kl`
/// for its distance matrix `D` and the target `T` (both `n × n` row-major); the mean of `δ` is
/// the decoding's interpolation error. The one definition of `limp-apps`, re-exported.
pub use limp_apps::geodesics::vertex_distortion;

/// The target of an interpolation: `(1 − α) D_g(X_i) + α D_g(X_j)`.
pub fn interpolated_target(first: &[f32], second: &[f32], alpha: f64) -> Vec<f64> {
    first
        .iter()
        .zip(second)
        .map(|(&a, &b)| (1.0 - alpha) * f64::from(a) + alpha * f64::from(b))
        .collect()
}

/// Mean point distance after the best rigid motion (reflections allowed: the distance-matrix
/// losses cannot see them).
pub fn aligned_distance(source: &[[f64; 3]], target: &[[f64; 3]]) -> f64 {
    let motion = align(source, target, Reflections::Allow);
    mean_point_distance(&motion.apply_all(source), target)
}

/// At most `max` items of `all`, evenly spaced (all of them when there are few).
pub fn evenly_spaced<T: Clone>(all: &[T], max: usize) -> Vec<T> {
    if all.len() <= max {
        return all.to_vec();
    }
    (0..max).map(|k| all[k * all.len() / max].clone()).collect()
}

/// The unordered pairs `(i, j)`, `i < j`, of the shapes of `split`, and the split actually
/// used (every shape when `split` has fewer than two).
pub fn interpolation_pairs(
    data: &EvalData,
    split: EvalSplit,
) -> (Vec<(usize, usize)>, EvalSplit, Option<String>) {
    let select = |split: EvalSplit| -> Vec<usize> {
        (0..data.shapes.len())
            .filter(|&i| match split {
                EvalSplit::Test => data.shapes[i].test,
                EvalSplit::Train => !data.shapes[i].test,
                EvalSplit::All => true,
            })
            .collect()
    };
    let mut used = split;
    let mut note = None;
    let mut members = select(split);
    if members.len() < 2 && split != EvalSplit::All {
        note = Some(format!(
            "the {split:?} split has {} shape(s); interpolation pairs use every shape",
            members.len()
        ));
        used = EvalSplit::All;
        members = select(EvalSplit::All);
    }
    let mut pairs = Vec::new();
    for (a, &i) in members.iter().enumerate() {
        for &j in &members[a + 1..] {
            pairs.push((i, j));
        }
    }
    (pairs, used, note)
}

/// The swaps `(style of i, pose of j, target k)` over every shape: different styles, different
/// poses, and a shape `k` in the data with i's style and j's pose (the ground truth).
pub fn disentanglement_triples(data: &EvalData) -> Vec<(usize, usize, usize)> {
    let mut out = Vec::new();
    for (i, a) in data.shapes.iter().enumerate() {
        for (j, b) in data.shapes.iter().enumerate() {
            if a.style != b.style
                && a.pose != b.pose
                && let Some(k) = data.find(&a.style, &b.pose)
            {
                out.push((i, j, k));
            }
        }
    }
    out
}

/// Measures a model on `data`: reconstruction of every shape, interpolation error and
/// per-vertex distortion on pairs of `options.split`, disentanglement error on every swap that
/// has a ground truth in the data.
pub fn evaluate(
    model: &mut dyn ShapeCodec,
    data: &EvalData,
    options: &EvalOptions,
) -> Result<EvalReport, EvalError> {
    let n = data.num_vertices();
    if data.shapes.is_empty() {
        return Err(EvalError::Data { message: "no shapes to evaluate on".into() });
    }
    let split = model.latent_split();
    let inputs: Vec<&[[f64; 3]]> = data.shapes.iter().map(|s| s.positions.as_slice()).collect();
    let codes = model.encode_shapes(&inputs)?;
    let diameters: Vec<f64> = data.shapes.iter().map(|s| diameter(&s.positions)).collect();
    let percent = |distance: f64, k: usize| 100.0 * distance / diameters[k].max(f64::MIN_POSITIVE);

    // ---- Reconstruction -------------------------------------------------------------------
    let reconstructions = model.decode_codes(&codes)?;
    let reconstruction: Vec<ShapeError> = data
        .shapes
        .iter()
        .enumerate()
        .map(|(k, shape)| {
            let motion = align(&reconstructions[k], &shape.positions, Reflections::Allow);
            let distance =
                mean_point_distance(&motion.apply_all(&reconstructions[k]), &shape.positions);
            let (frame_degrees, mirrored) = frame_of(&motion.rotation);
            ShapeError {
                name: shape.name.clone(),
                test: shape.test,
                distance,
                percent_of_diameter: percent(distance, k),
                frame_degrees,
                mirrored,
            }
        })
        .collect();

    // ---- Interpolation ----------------------------------------------------------------------
    let (all_pairs, used_split, split_note) = interpolation_pairs(data, options.split);
    let pairs = evenly_spaced(&all_pairs, options.max_pairs);
    let mut solver =
        HeatGeodesicSolver::new(n, &data.faces, options.heat.clone().unwrap_or(data.heat.clone()))
            .map_err(|e| EvalError::Data { message: format!("the shared faces: {e}") })?;
    let mut interpolation = Vec::new();
    let mut distortions = Vec::new();
    let mut failed_decodings = 0;
    // Geodesics of the reconstructions that end a pair, each computed once.
    let mut endpoint_geodesics: std::collections::BTreeMap<usize, Option<Vec<f64>>> =
        std::collections::BTreeMap::new();
    for &(i, j) in &pairs {
        for k in [i, j] {
            endpoint_geodesics.entry(k).or_insert_with(|| {
                let distances = solver.distances(&reconstructions[k], &Sources::All).ok();
                distances.map(|d| d.values)
            });
        }
        let interpolated: Vec<Vec<f32>> =
            options.alphas.iter().map(|&alpha| split.lerp(&codes[i], &codes[j], alpha)).collect();
        let decodings = model.decode_codes(&interpolated)?;
        for (&alpha, decoding) in options.alphas.iter().zip(&decodings) {
            let Ok(distances) = solver.distances(decoding, &Sources::All) else {
                failed_decodings += 1;
                continue;
            };
            let target =
                interpolated_target(&data.shapes[i].geodesic, &data.shapes[j].geodesic, alpha);
            let delta = vertex_distortion(&distances.values, &target, n);
            let error = delta.iter().sum::<f64>() / n as f64;
            distortions.extend(delta);
            let decoded_endpoints_error = match (&endpoint_geodesics[&i], &endpoint_geodesics[&j]) {
                (Some(first), Some(second)) => {
                    let target: Vec<f64> = first
                        .iter()
                        .zip(second)
                        .map(|(&a, &b)| (1.0 - alpha) * a + alpha * b)
                        .collect();
                    let delta = vertex_distortion(&distances.values, &target, n);
                    Some(delta.iter().sum::<f64>() / n as f64)
                }
                _ => None,
            };
            interpolation.push(InterpolationSample {
                first: data.shapes[i].name.clone(),
                second: data.shapes[j].name.clone(),
                isometric: data.shapes[i].style == data.shapes[j].style,
                alpha,
                error,
                decoded_endpoints_error,
            });
        }
    }
    // The reconstructions' own geodesic error: the interpolation error at α = 0 and 1.
    let endpoint_errors: Vec<f64> = endpoint_geodesics
        .iter()
        .filter_map(|(&k, distances)| {
            let target: Vec<f64> = data.shapes[k].geodesic.iter().map(|&d| f64::from(d)).collect();
            let delta = vertex_distortion(distances.as_ref()?, &target, n);
            Some(delta.iter().sum::<f64>() / n as f64)
        })
        .collect();
    let mean_of = |filter: &dyn Fn(&InterpolationSample) -> bool| {
        let chosen: Vec<f64> =
            interpolation.iter().filter(|s| filter(s)).map(|s| s.error).collect();
        (!chosen.is_empty()).then(|| chosen.iter().sum::<f64>() / chosen.len() as f64)
    };

    // ---- Disentanglement --------------------------------------------------------------------
    let triples = evenly_spaced(&disentanglement_triples(data), options.max_disentanglement_pairs);
    let swapped: Vec<Vec<f32>> =
        triples.iter().map(|&(i, j, _)| split.swap(&codes[i], &codes[j])).collect();
    let swapped_decodings = model.decode_codes(&swapped)?;
    let disentanglement: Vec<SwapSample> = triples
        .iter()
        .zip(&swapped_decodings)
        .map(|(&(i, j, k), decoding)| {
            let target = &data.shapes[k].positions;
            let distance = aligned_distance(decoding, target);
            let baseline = aligned_distance(&reconstructions[i], target);
            SwapSample {
                style_of: data.shapes[i].name.clone(),
                pose_of: data.shapes[j].name.clone(),
                target: data.shapes[k].name.clone(),
                distance,
                percent_of_diameter: percent(distance, k),
                baseline_percent_of_diameter: percent(baseline, k),
            }
        })
        .collect();
    let mean = |values: Vec<f64>| {
        (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
    };

    Ok(EvalReport {
        num_vertices: n,
        interpolation_split: used_split,
        split_note,
        interpolation_error: mean_of(&|_| true),
        interpolation_error_isometric: mean_of(&|s| s.isometric),
        interpolation_error_non_isometric: mean_of(&|s| !s.isometric),
        interpolation_error_decoded_endpoints: mean(
            interpolation.iter().filter_map(|s| s.decoded_endpoints_error).collect(),
        ),
        endpoint_geodesic_error: mean(endpoint_errors),
        interpolation,
        distortion: Summary::of(&distortions),
        disentanglement_error: mean(disentanglement.iter().map(|s| s.distance).collect()),
        disentanglement_percent: mean(
            disentanglement.iter().map(|s| s.percent_of_diameter).collect(),
        ),
        disentanglement_baseline_percent: mean(
            disentanglement.iter().map(|s| s.baseline_percent_of_diameter).collect(),
        ),
        disentanglement,
        reconstruction,
        failed_decodings,
    })
}
