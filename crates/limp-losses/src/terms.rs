//! The loss terms of LIMP, each a value and its gradient with respect to the decoded positions.
//!
//! This is based on: L. Cosmo, A. Norelli, O. Halimi, R. Kimmel, E. Rodolà, "LIMP: Learning
//! Latent Shape Representations with Metric Preservation Priors", ECCV 2020, §3, Eqs. (2)–(6),
//! and on the authors' released FAUST training code for the choices the paper leaves open
//! (absolute errors on geodesics, local mask `Dg_t < 0.1·max(Dg_t)`, means over pairs).
//!
//! Every term has the same shape: a metric `D` evaluated on the decoded positions `X'`, a target
//! matrix `T` computed on the data, an [`ErrorForm`] `e`, and
//! `ℓ = Σ_{(a,b) ∈ P} e(T_ab, D(X')_ab)` over the pairs `P` (all `a ≠ b`, or a local mask),
//! divided by `|P|` under [`Reduction::Mean`]. The decoded shapes themselves (`dec(z_i)`,
//! `dec((1−α)z_i + αz_j)`, …) are the trainer's business: here they are plain `n × 3` buffers.

use crate::batch::TermKind;
use crate::metric::{
    EuclideanMetric, LocalEuclideanMetric, Metric, PairObjective, SourceRows, check_positions,
};
use crate::target::{DistanceTarget, LocalMask, Target};
use crate::{ErrorForm, LossError, Reduction};

/// The precomputed distance matrices of one data shape `X_i`.
#[derive(Debug, Clone, Copy)]
pub struct ShapeTargets<'a> {
    /// `D_{R³}(X_i)`, usually [`DistanceTarget::Euclidean`] of the data positions.
    pub euclidean: DistanceTarget<'a>,
    /// `D_g(X_i)`, the geodesic distances of the data shape (precomputed once).
    pub geodesic: DistanceTarget<'a>,
}

/// How the terms compare distances. The defaults follow the paper where it is explicit
/// (relative error on every Euclidean term) and the released code elsewhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TermOptions {
    /// Error of the reconstruction term, Eq. (2): relative (paper; default) or
    /// [`ErrorForm::AbsoluteSquaredDistances`] (released code).
    pub reconstruction_error: ErrorForm,
    /// Error of the local-Euclidean interpolation and of disent-int, Eqs. (3), (5): relative.
    pub euclidean_error: ErrorForm,
    /// Error of the geodesic interpolation and of disent-ext, Eqs. (3), (6): absolute.
    pub geodesic_error: ErrorForm,
    /// The local neighborhood of the local-Euclidean interpolation, as a fraction of the largest
    /// target geodesic distance (0.1).
    pub local_fraction: f64,
    /// Mean (default, released code) or sum (paper) over the pairs of one shape.
    pub pair_reduction: Reduction,
}

impl Default for TermOptions {
    fn default() -> Self {
        Self {
            reconstruction_error: ErrorForm::relative(),
            euclidean_error: ErrorForm::relative(),
            geodesic_error: ErrorForm::Absolute,
            local_fraction: LocalMask::DEFAULT_FRACTION,
            pair_reduction: Reduction::Mean,
        }
    }
}

impl TermOptions {
    /// Refuses options outside their domain.
    pub fn validate(&self) -> Result<(), LossError> {
        self.reconstruction_error.validate()?;
        self.euclidean_error.validate()?;
        self.geodesic_error.validate()?;
        if !(self.local_fraction > 0.0 && self.local_fraction <= 1.0) {
            return Err(LossError::InvalidOption {
                name: "local_fraction",
                reason: format!("{} is not in (0, 1]", self.local_fraction),
            });
        }
        Ok(())
    }
}

/// The value of one term on one decoded shape and its gradient.
#[derive(Debug, Clone, PartialEq)]
pub struct TermOutput {
    /// `ℓ`, already reduced (mean or sum over pairs); an unbiased estimate when rows are sampled.
    pub value: f64,
    /// `∂ℓ/∂X'`, one entry per decoded vertex.
    pub gradient: Vec<[f64; 3]>,
    /// The number of pairs that entered the evaluated sum.
    pub pairs: usize,
    /// The number of source rows evaluated (`n` unless the metric samples rows).
    pub rows: usize,
}

/// The general metric-preservation term `Σ_{(a,b)} e(T_ab, D(X')_ab)`: `metric` on `positions`
/// against `target`, over the metric's pairs ([`Metric::pair_mask`]; all `a ≠ b` without one).
///
/// When the metric evaluates a subset `R` of the `n` rows ([`Metric::select_rows`] with `seed`),
/// the row sums are scaled by `n/|R|` and, under [`Reduction::Mean`], divided by the pair count
/// of the **full** matrix (from the target and the mask alone), so value and gradient are
/// unbiased estimates of the all-rows ones: every row is drawn with probability `|R|/n`. A
/// mean over no pairs at all (one vertex, or an empty mask) is 0.
pub fn metric_preservation(
    metric: &dyn Metric,
    positions: &[[f64; 3]],
    target: &Target<'_>,
    form: ErrorForm,
    reduction: Reduction,
    seed: u64,
) -> Result<TermOutput, LossError> {
    evaluate("metric-preservation", metric, positions, target, form, reduction, seed)
}

fn evaluate(
    term: &'static str,
    metric: &dyn Metric,
    positions: &[[f64; 3]],
    target: &Target<'_>,
    form: ErrorForm,
    reduction: Reduction,
    seed: u64,
) -> Result<TermOutput, LossError> {
    let n = positions.len();
    if target.num_vertices() != n {
        return Err(LossError::VertexCount { target: target.num_vertices(), decoded: n });
    }
    if let Some(mask) = metric.pair_mask()
        && mask.num_vertices() != n
    {
        return Err(LossError::VertexCount { target: mask.num_vertices(), decoded: n });
    }
    form.validate()?;
    check_positions(positions)?;

    // === Evaluate the error sum over the selected rows, with its gradient
    let rows = metric.select_rows(n, seed);
    let mask = metric.pair_mask().copied();
    let objective = PairObjective::new(target, mask.as_ref(), form);
    let (sum, mut gradient) = metric.value_and_gradient(positions, &rows, &objective)?;

    // === Scale to the estimate of the full-matrix reduction
    let num_rows = rows.len(n);
    let row_scale = if num_rows == 0 { 0.0 } else { n as f64 / num_rows as f64 };
    let scale = match reduction {
        Reduction::Sum => row_scale,
        Reduction::Mean => {
            let full_pairs = match (&rows, &mask) {
                (SourceRows::All, _) => sum.pairs,
                (SourceRows::Subset(_), Some(mask)) => mask.count_pairs(),
                (SourceRows::Subset(_), None) => n * n.saturating_sub(1),
            };
            if full_pairs == 0 { 0.0 } else { row_scale / full_pairs as f64 }
        }
    };
    let value = sum.value * scale;
    for g in &mut gradient {
        for c in g.iter_mut() {
            *c *= scale;
        }
    }
    if !value.is_finite() || gradient.iter().any(|g| !g.iter().all(|c| c.is_finite())) {
        return Err(LossError::NonFiniteResult { term, value });
    }
    Ok(TermOutput { value, gradient, pairs: sum.pairs, rows: num_rows })
}

/// Geometric reconstruction, Eq. (2) of the paper:
/// `ℓ_recon = ‖D_{R³}(X'_i) − D_{R³}(X_i)‖²` — the Euclidean distance matrix of the decoded
/// shape `X'_i = dec(enc(X_i))` against that of the data shape, over all pairs `a ≠ b`, with
/// the error `options.reconstruction_error` (relative by default, as the paper's "Relative
/// error" paragraph prescribes for every Euclidean term). Invariant to rigid motions (and
/// reflections) of `X'_i`, which is why the paper says "up to a global rotation".
pub fn reconstruction(
    positions: &[[f64; 3]],
    targets: &ShapeTargets<'_>,
    options: &TermOptions,
) -> Result<TermOutput, LossError> {
    options.validate()?;
    let target = Target::Single(targets.euclidean);
    evaluate(
        TermKind::Reconstruction.name(),
        &EuclideanMetric,
        positions,
        &target,
        options.reconstruction_error,
        options.pair_reduction,
        0,
    )
}

/// Reconstruction in the data's frame: `Σ_v |x'_v − x_v|² / Σ_v |x_v − x̄|²`, the squared
/// error of every decoded vertex against its data vertex, relative to the data shape's spread
/// about its centroid `x̄` (so it does not depend on the data's units; 1 is what decoding
/// every vertex at the centroid scores).
///
/// Not a term of the paper: every distance-matrix term is blind to rigid motions and
/// reflections, so under them alone each decoding may come out in a frame of its own (tilted,
/// mirrored). A small weight on this term pins the decoder to the data's frame. Needs the data
/// positions: `targets.euclidean` must be [`DistanceTarget::Euclidean`].
pub fn reconstruction_points(
    positions: &[[f64; 3]],
    targets: &ShapeTargets<'_>,
) -> Result<TermOutput, LossError> {
    const TERM: &str = TermKind::ReconstructionPoints.name();
    let DistanceTarget::Euclidean(data) = targets.euclidean else {
        return Err(LossError::InvalidOption {
            name: "targets.euclidean",
            reason: format!("{TERM} needs the data positions (DistanceTarget::Euclidean)"),
        });
    };
    if data.len() != positions.len() {
        return Err(LossError::VertexCount { target: data.len(), decoded: positions.len() });
    }
    if let Some(vertex) = positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(LossError::NonFinitePosition { vertex });
    }
    let n = data.len().max(1) as f64;
    let mut centroid = [0.0; 3];
    for p in data {
        for c in 0..3 {
            centroid[c] += p[c] / n;
        }
    }
    let spread: f64 =
        data.iter().map(|p| (0..3).map(|c| (p[c] - centroid[c]).powi(2)).sum::<f64>()).sum();
    if !(spread.is_finite() && spread > 0.0) {
        return Err(LossError::NonFiniteResult { term: TERM, value: spread });
    }
    let mut value = 0.0;
    let gradient = positions
        .iter()
        .zip(data)
        .map(|(x, y)| {
            let d = [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
            value += (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / spread;
            [2.0 * d[0] / spread, 2.0 * d[1] / spread, 2.0 * d[2] / spread]
        })
        .collect();
    if !value.is_finite() {
        return Err(LossError::NonFiniteResult { term: TERM, value });
    }
    Ok(TermOutput { value, gradient, pairs: data.len(), rows: data.len() })
}

/// The local-Euclidean metric on a reconstruction: [`interpolation_local_euclidean`] at
/// `α = 0` with `X_i` at both ends — the relative error of the decoded Euclidean distances
/// over the pairs whose target geodesic distance is below `options.local_fraction` of its
/// maximum, with the error `options.euclidean_error`.
///
/// Not a term of the paper, whose reconstruction is global: with an absolute global error the
/// far pairs that carry the pose dominate, and this term keeps the decoded surface locally
/// accurate (edge lengths, hence geodesic distances).
pub fn reconstruction_local(
    positions: &[[f64; 3]],
    targets: &ShapeTargets<'_>,
    options: &TermOptions,
) -> Result<TermOutput, LossError> {
    interpolation_local_euclidean(positions, targets, targets, 0.0, options)
}

/// The geodesic half of metric interpolation, Eq. (3) of the paper:
/// `‖D_g(dec((1−α)z_i + αz_j)) − ((1−α)D_g(X_i) + αD_g(X_j))‖²` over all pairs `a ≠ b`, with the
/// error `options.geodesic_error` (absolute, as in the released code). `positions` is the
/// decoding of the interpolated code `z_α`; `alpha ∈ [0, 1]` is the pair's weight (the paper
/// draws it from U(0, 1) per pair). `geodesic` is the metric `D_g` (the heat method in
/// training); with a metric that samples source rows the value is an unbiased estimate, drawn
/// from `seed`.
pub fn interpolation_geodesic(
    geodesic: &dyn Metric,
    positions: &[[f64; 3]],
    first: &ShapeTargets<'_>,
    second: &ShapeTargets<'_>,
    alpha: f64,
    options: &TermOptions,
    seed: u64,
) -> Result<TermOutput, LossError> {
    options.validate()?;
    let target = Target::interpolated(first.geodesic, second.geodesic, alpha)?;
    evaluate(
        TermKind::InterpolationGeodesic.name(),
        geodesic,
        positions,
        &target,
        options.geodesic_error,
        options.pair_reduction,
        seed,
    )
}

/// The local-Euclidean half of metric interpolation, Eq. (3) of the paper:
/// `‖D_{R³}(dec(z_α)) − ((1−α)D_{R³}(X_i) + αD_{R³}(X_j))‖²` restricted to the pairs whose
/// **target geodesic** distance `(1−α)D_g(X_i) + αD_g(X_j)` is below `options.local_fraction`
/// (10 %) of its maximum, with the error `options.euclidean_error` (relative). Under
/// [`Reduction::Mean`] the sum is divided by the number of pairs in the mask, as the released
/// code does.
pub fn interpolation_local_euclidean(
    positions: &[[f64; 3]],
    first: &ShapeTargets<'_>,
    second: &ShapeTargets<'_>,
    alpha: f64,
    options: &TermOptions,
) -> Result<TermOutput, LossError> {
    options.validate()?;
    let geodesic_target = Target::interpolated(first.geodesic, second.geodesic, alpha)?;
    let euclidean_target = Target::interpolated(first.euclidean, second.euclidean, alpha)?;
    if geodesic_target.num_vertices() != positions.len() {
        return Err(LossError::VertexCount {
            target: geodesic_target.num_vertices(),
            decoded: positions.len(),
        });
    }
    let local = LocalEuclideanMetric::new(geodesic_target, options.local_fraction)?;
    evaluate(
        TermKind::InterpolationLocalEuclidean.name(),
        &local,
        positions,
        &euclidean_target,
        options.euclidean_error,
        options.pair_reduction,
        0,
    )
}

/// Intrinsic disentanglement, Eq. (5) of the paper:
/// `ℓ_int = ‖D_{R³}(dec((1−α)z_i^int + αz_j^int | z_i^ext)) − D_{R³}(X_i)‖²` for an isometric
/// pair (same style, different pose): interpolating the style codes of two poses of one subject
/// must still decode `X_i`. `positions` is that decoding; the error is
/// `options.euclidean_error` (relative) over all pairs `a ≠ b`.
pub fn disent_intrinsic(
    positions: &[[f64; 3]],
    targets: &ShapeTargets<'_>,
    options: &TermOptions,
) -> Result<TermOutput, LossError> {
    options.validate()?;
    let target = Target::Single(targets.euclidean);
    evaluate(
        TermKind::DisentIntrinsic.name(),
        &EuclideanMetric,
        positions,
        &target,
        options.euclidean_error,
        options.pair_reduction,
        0,
    )
}

/// Extrinsic disentanglement, Eq. (6) of the paper:
/// `ℓ_ext = ‖D_g(dec(z_i^int | (1−α)z_i^ext + αz_j^ext)) − D_g(X_i)‖²` for a non-isometric pair
/// (different styles): interpolating the pose codes must leave the geodesic distances of `X_i`
/// unchanged. `positions` is that decoding; the error is `options.geodesic_error` (absolute)
/// over all pairs `a ≠ b`, or an unbiased estimate from rows sampled by `geodesic` with `seed`.
pub fn disent_extrinsic(
    geodesic: &dyn Metric,
    positions: &[[f64; 3]],
    targets: &ShapeTargets<'_>,
    options: &TermOptions,
    seed: u64,
) -> Result<TermOutput, LossError> {
    options.validate()?;
    let target = Target::Single(targets.geodesic);
    evaluate(
        TermKind::DisentExtrinsic.name(),
        geodesic,
        positions,
        &target,
        options.geodesic_error,
        options.pair_reduction,
        seed,
    )
}
