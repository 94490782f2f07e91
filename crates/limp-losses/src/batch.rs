//! One call per training step: a batch of decoded shapes, each with its term and targets, in;
//! per-term values and one gradient buffer per decoded shape out.

use crate::sampling::mix_seed;
use crate::terms::{
    ShapeTargets, TermOptions, TermOutput, disent_extrinsic, disent_intrinsic,
    interpolation_geodesic, interpolation_local_euclidean, reconstruction, reconstruction_local,
    reconstruction_points,
};
use crate::{LossError, Metric, Reduction};
use rayon::prelude::*;

/// The seven terms a batch can hold (the interpolation of Eq. (3) counts as two: its geodesic
/// and its local-Euclidean halves have their own weights in the training schedule; the
/// reconstruction has its distance-matrix form, Eq. (2), a point-wise one and a local one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TermKind {
    /// Eq. (2), [`reconstruction`].
    Reconstruction,
    /// Eq. (3) with geodesic distances, [`interpolation_geodesic`].
    InterpolationGeodesic,
    /// Eq. (3) with local Euclidean distances, [`interpolation_local_euclidean`].
    InterpolationLocalEuclidean,
    /// Eq. (5), [`disent_intrinsic`].
    DisentIntrinsic,
    /// Eq. (6), [`disent_extrinsic`].
    DisentExtrinsic,
    /// The point-wise reconstruction in the data's frame, [`reconstruction_points`].
    ReconstructionPoints,
    /// The local-Euclidean metric on the reconstruction, [`reconstruction_local`].
    ReconstructionLocal,
}

impl TermKind {
    /// Every kind, in the order of [`BatchLoss::terms`].
    pub const ALL: [TermKind; 7] = [
        TermKind::Reconstruction,
        TermKind::InterpolationGeodesic,
        TermKind::InterpolationLocalEuclidean,
        TermKind::DisentIntrinsic,
        TermKind::DisentExtrinsic,
        TermKind::ReconstructionPoints,
        TermKind::ReconstructionLocal,
    ];

    /// A short name for logs.
    pub const fn name(self) -> &'static str {
        match self {
            TermKind::Reconstruction => "reconstruction",
            TermKind::InterpolationGeodesic => "interpolation-geodesic",
            TermKind::InterpolationLocalEuclidean => "interpolation-local-euclidean",
            TermKind::DisentIntrinsic => "disent-intrinsic",
            TermKind::DisentExtrinsic => "disent-extrinsic",
            TermKind::ReconstructionPoints => "reconstruction-points",
            TermKind::ReconstructionLocal => "reconstruction-local",
        }
    }

    /// The key of the term's weight in a training schedule (`recon = 200.0` in a phase's
    /// `weights` table of a config).
    pub fn key(self) -> &'static str {
        match self {
            TermKind::Reconstruction => "recon",
            TermKind::InterpolationGeodesic => "interp_geodesic",
            TermKind::InterpolationLocalEuclidean => "interp_local_euclidean",
            TermKind::DisentIntrinsic => "disent_int",
            TermKind::DisentExtrinsic => "disent_ext",
            TermKind::ReconstructionPoints => "recon_points",
            TermKind::ReconstructionLocal => "recon_local",
        }
    }

    /// The abbreviation of a progress line (`recon=0.0012 interp_g=0.0071 …`).
    pub fn abbreviation(self) -> &'static str {
        match self {
            TermKind::Reconstruction => "recon",
            TermKind::InterpolationGeodesic => "interp_g",
            TermKind::InterpolationLocalEuclidean => "interp_l",
            TermKind::DisentIntrinsic => "int",
            TermKind::DisentExtrinsic => "ext",
            TermKind::ReconstructionPoints => "points",
            TermKind::ReconstructionLocal => "rlocal",
        }
    }

    /// The kind whose [`name`](Self::name) this is.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The kind whose [`key`](Self::key) this is.
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.key() == key)
    }

    /// Whether the term is one of the paper's metric-preservation priors (interpolation and
    /// disentanglement), which a plain VAE leaves out; the reconstruction terms are not.
    pub fn is_prior(self) -> bool {
        matches!(
            self,
            TermKind::InterpolationGeodesic
                | TermKind::InterpolationLocalEuclidean
                | TermKind::DisentIntrinsic
                | TermKind::DisentExtrinsic
        )
    }

    /// Whether the term needs geodesic distances of the decoded shapes.
    pub fn uses_geodesics(self) -> bool {
        matches!(self, TermKind::InterpolationGeodesic | TermKind::DisentExtrinsic)
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The weight of each term in the total. A zero weight switches the term off: it is not
/// computed at all (no geodesics in the phases of the schedule that do not use them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TermWeights {
    /// Weight of [`TermKind::Reconstruction`].
    pub reconstruction: f64,
    /// Weight of [`TermKind::InterpolationGeodesic`].
    pub interpolation_geodesic: f64,
    /// Weight of [`TermKind::InterpolationLocalEuclidean`].
    pub interpolation_local_euclidean: f64,
    /// Weight of [`TermKind::DisentIntrinsic`].
    pub disent_intrinsic: f64,
    /// Weight of [`TermKind::DisentExtrinsic`].
    pub disent_extrinsic: f64,
    /// Weight of [`TermKind::ReconstructionPoints`].
    pub reconstruction_points: f64,
    /// Weight of [`TermKind::ReconstructionLocal`].
    pub reconstruction_local: f64,
}

impl Default for TermWeights {
    /// Every term of the paper at weight 1; the point-wise reconstruction (not in the paper)
    /// off.
    fn default() -> Self {
        Self {
            reconstruction: 1.0,
            interpolation_geodesic: 1.0,
            interpolation_local_euclidean: 1.0,
            disent_intrinsic: 1.0,
            disent_extrinsic: 1.0,
            reconstruction_points: 0.0,
            reconstruction_local: 0.0,
        }
    }
}

impl TermWeights {
    /// Every weight zero: every term off.
    pub const ZERO: TermWeights = TermWeights {
        reconstruction: 0.0,
        interpolation_geodesic: 0.0,
        interpolation_local_euclidean: 0.0,
        disent_intrinsic: 0.0,
        disent_extrinsic: 0.0,
        reconstruction_points: 0.0,
        reconstruction_local: 0.0,
    };

    /// The weight of each kind given by `weight`.
    pub fn from_fn(mut weight: impl FnMut(TermKind) -> f64) -> TermWeights {
        let mut w = TermWeights::ZERO;
        for kind in TermKind::ALL {
            w.set(kind, weight(kind));
        }
        w
    }

    /// Sets the weight of one kind.
    pub fn set(&mut self, kind: TermKind, weight: f64) {
        *match kind {
            TermKind::Reconstruction => &mut self.reconstruction,
            TermKind::InterpolationGeodesic => &mut self.interpolation_geodesic,
            TermKind::InterpolationLocalEuclidean => &mut self.interpolation_local_euclidean,
            TermKind::DisentIntrinsic => &mut self.disent_intrinsic,
            TermKind::DisentExtrinsic => &mut self.disent_extrinsic,
            TermKind::ReconstructionPoints => &mut self.reconstruction_points,
            TermKind::ReconstructionLocal => &mut self.reconstruction_local,
        } = weight;
    }

    /// The weight of one kind.
    pub fn get(&self, kind: TermKind) -> f64 {
        match kind {
            TermKind::Reconstruction => self.reconstruction,
            TermKind::InterpolationGeodesic => self.interpolation_geodesic,
            TermKind::InterpolationLocalEuclidean => self.interpolation_local_euclidean,
            TermKind::DisentIntrinsic => self.disent_intrinsic,
            TermKind::DisentExtrinsic => self.disent_extrinsic,
            TermKind::ReconstructionPoints => self.reconstruction_points,
            TermKind::ReconstructionLocal => self.reconstruction_local,
        }
    }
}

/// Everything a [`LossEvaluator`] needs besides the geodesic metric.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LossOptions {
    /// How each term compares distances.
    pub terms: TermOptions,
    /// The weight of each term in [`BatchLoss::total`] and in the gradients.
    pub weights: TermWeights,
    /// Mean (default: batch-size independent, as the released code) or sum (paper) of one
    /// term over the shapes of the batch that evaluated it.
    pub shape_reduction: Reduction,
}

impl LossOptions {
    /// Refuses options outside their domain.
    pub fn validate(&self) -> Result<(), LossError> {
        self.terms.validate()?;
        for kind in TermKind::ALL {
            let weight = self.weights.get(kind);
            if !(weight.is_finite() && weight >= 0.0) {
                return Err(LossError::InvalidOption {
                    name: "weights",
                    reason: format!(
                        "weight of {} is {weight}, not a finite value >= 0",
                        kind.name()
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Which term a decoded shape is for, with its targets.
#[derive(Debug, Clone, Copy)]
pub enum TermRequest<'a> {
    /// The decoding of `z_i = enc(X_i)`, compared with `X_i` (Eq. (2)).
    Reconstruction {
        /// The targets of `X_i`.
        target: ShapeTargets<'a>,
    },
    /// The decoding of `(1−α)z_i + αz_j`, compared with the interpolated targets (Eq. (3)); it
    /// feeds both interpolation kinds.
    Interpolation {
        /// The targets of `X_i` (`alpha = 0`).
        first: ShapeTargets<'a>,
        /// The targets of `X_j` (`alpha = 1`).
        second: ShapeTargets<'a>,
        /// The pair's weight in `[0, 1]`.
        alpha: f64,
    },
    /// The decoding of `((1−α)z_i^int + αz_j^int | z_i^ext)` for an isometric pair (Eq. (5)).
    DisentIntrinsic {
        /// The targets of `X_i`.
        target: ShapeTargets<'a>,
    },
    /// The decoding of `(z_i^int | (1−α)z_i^ext + αz_j^ext)` for a non-isometric pair (Eq. (6)).
    DisentExtrinsic {
        /// The targets of `X_i`.
        target: ShapeTargets<'a>,
    },
}

/// One decoded shape of a batch and the term it is for.
#[derive(Debug, Clone, Copy)]
pub struct DecodedShape<'a> {
    /// The decoder's output, `n × 3`, in the target's vertex order.
    pub positions: &'a [[f64; 3]],
    /// The term and its targets.
    pub request: TermRequest<'a>,
}

/// The batch total of one term.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TermSummary {
    /// The term's value, unweighted: mean (or sum) over the shapes that evaluated it; 0 when
    /// none did.
    pub value: f64,
    /// How many shapes evaluated it.
    pub evaluated: usize,
    /// How many shapes asked for it but were skipped (see [`BatchLoss::skipped`]).
    pub skipped: usize,
    /// The Euclidean norm of its weighted share of [`BatchLoss::gradients`] (over every
    /// decoded vertex of the batch): how hard this term pulls on the decodings, to compare
    /// the terms' shares of the gradient.
    pub gradient_norm: f64,
}

/// A term that could not be evaluated on one shape; it contributes nothing (zero gradient).
#[derive(Debug)]
pub struct SkippedTerm {
    /// Index of the shape in the batch.
    pub shape: usize,
    /// Which term.
    pub term: TermKind,
    /// Why.
    pub error: LossError,
}

/// What one batch evaluation returns.
#[derive(Debug)]
pub struct BatchLoss {
    /// One summary per kind, in the order of [`TermKind::ALL`].
    pub terms: [TermSummary; TermKind::ALL.len()],
    /// `Σ_kind weight · value`.
    pub total: f64,
    /// `∂ total / ∂ positions` for each decoded shape, in batch order; all zero for a shape
    /// whose terms were all skipped or switched off.
    pub gradients: Vec<Vec<[f64; 3]>>,
    /// The terms that were skipped, with their errors (never a NaN in `total` or `gradients`).
    pub skipped: Vec<SkippedTerm>,
}

impl BatchLoss {
    /// The summary of one kind.
    pub fn term(&self, kind: TermKind) -> &TermSummary {
        &self.terms[kind.index()]
    }
}

/// Evaluates batches of decoded shapes: the trainer's entry point.
///
/// Shapes are evaluated in parallel (rayon); the geodesic metric must therefore be usable from
/// several threads at once (the heat metric keeps a pool of solvers for that).
#[derive(Debug)]
pub struct LossEvaluator {
    options: LossOptions,
    geodesic: Box<dyn Metric>,
}

impl LossEvaluator {
    /// An evaluator with `geodesic` as the metric `D_g` of the geodesic terms.
    pub fn new(geodesic: Box<dyn Metric>, options: LossOptions) -> Result<Self, LossError> {
        options.validate()?;
        Ok(Self { options, geodesic })
    }

    /// The options in use.
    pub fn options(&self) -> &LossOptions {
        &self.options
    }

    /// Changes the weights (the training schedule moves from phase to phase).
    pub fn set_weights(&mut self, weights: TermWeights) -> Result<(), LossError> {
        let options = LossOptions { weights, ..self.options };
        options.validate()?;
        self.options = options;
        Ok(())
    }

    /// The geodesic metric.
    pub fn geodesic(&self) -> &dyn Metric {
        self.geodesic.as_ref()
    }

    /// Evaluates every requested term on every shape. `seed` fixes the random source rows of a
    /// sampling geodesic metric for this step (shape `s` uses `mix_seed(seed, s)`).
    ///
    /// A term that fails on a shape (non-finite or collapsed decoded mesh, wrong target size,
    /// …) is skipped and listed in [`BatchLoss::skipped`]; the others still count.
    pub fn evaluate(&self, shapes: &[DecodedShape<'_>], seed: u64) -> BatchLoss {
        let weights = &self.options.weights;
        let options = &self.options.terms;

        // === Evaluate each (shape, term) pair, shapes in parallel
        let per_shape: Vec<Vec<(TermKind, Result<TermOutput, LossError>)>> = shapes
            .par_iter()
            .enumerate()
            .map(|(index, shape)| {
                let shape_seed = mix_seed(seed, index as u64);
                let positions = shape.positions;
                let mut outputs = Vec::with_capacity(2);
                let mut run =
                    |kind: TermKind, compute: &dyn Fn() -> Result<TermOutput, LossError>| {
                        if weights.get(kind) > 0.0 {
                            outputs.push((kind, compute()));
                        }
                    };
                match shape.request {
                    TermRequest::Reconstruction { target } => {
                        run(TermKind::Reconstruction, &|| {
                            reconstruction(positions, &target, options)
                        });
                        run(TermKind::ReconstructionPoints, &|| {
                            reconstruction_points(positions, &target)
                        });
                        run(TermKind::ReconstructionLocal, &|| {
                            reconstruction_local(positions, &target, options)
                        });
                    }
                    TermRequest::Interpolation { first, second, alpha } => {
                        run(TermKind::InterpolationGeodesic, &|| {
                            interpolation_geodesic(
                                self.geodesic.as_ref(),
                                positions,
                                &first,
                                &second,
                                alpha,
                                options,
                                shape_seed,
                            )
                        });
                        run(TermKind::InterpolationLocalEuclidean, &|| {
                            interpolation_local_euclidean(
                                positions, &first, &second, alpha, options,
                            )
                        });
                    }
                    TermRequest::DisentIntrinsic { target } => {
                        run(TermKind::DisentIntrinsic, &|| {
                            disent_intrinsic(positions, &target, options)
                        });
                    }
                    TermRequest::DisentExtrinsic { target } => {
                        run(TermKind::DisentExtrinsic, &|| {
                            disent_extrinsic(
                                self.geodesic.as_ref(),
                                positions,
                                &target,
                                options,
                                shape_seed,
                            )
                        });
                    }
                }
                outputs
            })
            .collect();

        // === Reduce each term over the shapes that evaluated it
        let mut terms = [TermSummary::default(); TermKind::ALL.len()];
        for outputs in &per_shape {
            for (kind, output) in outputs {
                let summary = &mut terms[kind.index()];
                match output {
                    Ok(output) => {
                        summary.value += output.value;
                        summary.evaluated += 1;
                    }
                    Err(_) => summary.skipped += 1,
                }
            }
        }
        let mut shape_scale = [1.0; TermKind::ALL.len()];
        if self.options.shape_reduction == Reduction::Mean {
            for (summary, scale) in terms.iter_mut().zip(&mut shape_scale) {
                if summary.evaluated > 0 {
                    *scale = 1.0 / summary.evaluated as f64;
                    summary.value *= *scale;
                }
            }
        }
        let total =
            TermKind::ALL.iter().map(|&kind| weights.get(kind) * terms[kind.index()].value).sum();

        // === Assemble one weighted gradient per shape
        let mut skipped = Vec::new();
        let mut gradients = Vec::with_capacity(shapes.len());
        for (index, (shape, outputs)) in shapes.iter().zip(per_shape).enumerate() {
            let mut gradient = vec![[0.0; 3]; shape.positions.len()];
            for (kind, output) in outputs {
                match output {
                    Ok(output) => {
                        let factor = weights.get(kind) * shape_scale[kind.index()];
                        let mut squared = 0.0;
                        for (g, o) in gradient.iter_mut().zip(&output.gradient) {
                            for c in 0..3 {
                                g[c] += factor * o[c];
                                squared += (factor * o[c]).powi(2);
                            }
                        }
                        terms[kind.index()].gradient_norm += squared;
                    }
                    Err(error) => skipped.push(SkippedTerm { shape: index, term: kind, error }),
                }
            }
            gradients.push(gradient);
        }
        for summary in &mut terms {
            summary.gradient_norm = summary.gradient_norm.sqrt();
        }
        BatchLoss { terms, total, gradients, skipped }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_has_its_own_names_and_weight() {
        for (i, kind) in TermKind::ALL.into_iter().enumerate() {
            assert_eq!(kind.index(), i);
            assert_eq!(TermKind::from_name(kind.name()), Some(kind));
            assert_eq!(TermKind::from_key(kind.key()), Some(kind));
            for other in TermKind::ALL.into_iter().filter(|&o| o != kind) {
                assert_ne!(kind.name(), other.name());
                assert_ne!(kind.key(), other.key());
                assert_ne!(kind.abbreviation(), other.abbreviation());
            }
            // `set` and `get` address the same field, and no other.
            let mut w = TermWeights::ZERO;
            w.set(kind, 2.5);
            for other in TermKind::ALL {
                assert_eq!(w.get(other), if other == kind { 2.5 } else { 0.0 }, "{other:?}");
            }
        }
        assert_eq!(TermKind::from_key("reconstruction"), None);
        let w = TermWeights::from_fn(|k| k.index() as f64);
        assert!(TermKind::ALL.into_iter().all(|k| w.get(k) == k.index() as f64));
        let priors: Vec<TermKind> = TermKind::ALL.into_iter().filter(|k| k.is_prior()).collect();
        assert_eq!(priors.len(), 4);
        assert!(TermKind::ALL.into_iter().filter(|k| k.uses_geodesics()).all(|k| k.is_prior()));
    }
}
