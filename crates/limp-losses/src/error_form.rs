//! Error forms: how one decoded distance is compared with its target, and how the pair errors
//! are reduced to one number.
//!
//! This is based on: L. Cosmo, A. Norelli, O. Halimi, R. Kimmel, E. Rodolà, "LIMP: Learning
//! Latent Shape Representations with Metric Preservation Priors", ECCV 2020, §3 ("Relative
//! error"), and on the authors' released training code (absolute errors, means over pairs).

use crate::LossError;

/// The error of one pair, target distance `A` against decoded distance `B`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ErrorForm {
    /// `(A − B)² / (A² + η)`: the paper's relative error, used for every Euclidean term.
    ///
    /// `η` only guards pairs whose target points coincide (`A = 0` off the diagonal); it has
    /// the units of a squared length, so keep it well below the squared shortest edge of the
    /// data ([`ErrorForm::DEFAULT_ETA`] = 1e-6 is (1 mm)² on metre-scale bodies).
    Relative {
        /// The guard `η ≥ 0`.
        eta: f64,
    },
    /// `(A − B)²`: the absolute squared error, used for the geodesic terms.
    Absolute,
    /// `(A² − B²)²`: the absolute squared error on **squared** distances, what the authors'
    /// released code used for the reconstruction term (`mean((De_t − De_r)²)` on
    /// `pairwise_dists`, which are squared distances).
    AbsoluteSquaredDistances,
}

impl ErrorForm {
    /// The default guard of [`ErrorForm::Relative`].
    pub const DEFAULT_ETA: f64 = 1e-6;

    /// The relative error with the default guard.
    pub fn relative() -> Self {
        Self::Relative { eta: Self::DEFAULT_ETA }
    }

    /// Refuses a negative or non-finite `η`.
    pub fn validate(&self) -> Result<(), LossError> {
        match *self {
            Self::Relative { eta } if !(eta.is_finite() && eta >= 0.0) => {
                Err(LossError::InvalidOption {
                    name: "eta",
                    reason: format!("{eta} is not a finite value >= 0"),
                })
            }
            _ => Ok(()),
        }
    }

    /// The error of one pair and its derivative with respect to the decoded distance `B`.
    ///
    /// A relative error with `η = 0` and `A = 0` is defined as `0` (with derivative `0`): such a
    /// pair carries no relative information.
    #[inline]
    pub fn pair_error(&self, target: f64, predicted: f64) -> (f64, f64) {
        match *self {
            Self::Relative { eta } => {
                let denominator = target * target + eta;
                if denominator == 0.0 {
                    return (0.0, 0.0);
                }
                let residual = predicted - target;
                (residual * residual / denominator, 2.0 * residual / denominator)
            }
            Self::Absolute => {
                let residual = predicted - target;
                (residual * residual, 2.0 * residual)
            }
            Self::AbsoluteSquaredDistances => {
                let residual = predicted * predicted - target * target;
                (residual * residual, 4.0 * residual * predicted)
            }
        }
    }
}

/// How a set of errors is reduced to one value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reduction {
    /// The mean: over the included pairs of one shape, or over the evaluated shapes of one term
    /// of a batch. This is what the released code does, and what its loss weights assume.
    #[default]
    Mean,
    /// The sum, as the paper writes Eqs. (2)–(6).
    Sum,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_follow_their_definitions() {
        let (a, b) = (1.5_f64, 2.25_f64);
        let relative = ErrorForm::Relative { eta: 0.25 };
        assert_eq!(relative.pair_error(a, b).0, (a - b).powi(2) / (a * a + 0.25));
        assert_eq!(ErrorForm::Absolute.pair_error(a, b).0, (a - b).powi(2));
        assert_eq!(ErrorForm::AbsoluteSquaredDistances.pair_error(a, b).0, (a * a - b * b).powi(2));
        assert_eq!(ErrorForm::Relative { eta: 0.0 }.pair_error(0.0, 3.0), (0.0, 0.0));
    }

    #[test]
    fn derivatives_match_central_differences() {
        let forms =
            [ErrorForm::relative(), ErrorForm::Absolute, ErrorForm::AbsoluteSquaredDistances];
        let step = 1e-6;
        for form in forms {
            for &(a, b) in &[(1.0, 0.3), (0.7, 2.0), (2.0, 2.0), (0.01, 0.02)] {
                let numeric = (form.pair_error(a, b + step).0 - form.pair_error(a, b - step).0)
                    / (2.0 * step);
                let analytic = form.pair_error(a, b).1;
                assert!(
                    (numeric - analytic).abs() <= 1e-6 * (1.0 + analytic.abs()),
                    "{form:?} at {a}, {b}"
                );
            }
        }
    }

    #[test]
    fn zero_error_at_the_target() {
        for form in
            [ErrorForm::relative(), ErrorForm::Absolute, ErrorForm::AbsoluteSquaredDistances]
        {
            assert_eq!(form.pair_error(1.25, 1.25), (0.0, 0.0));
        }
    }

    #[test]
    fn negative_eta_is_refused() {
        assert!(ErrorForm::Relative { eta: -1.0 }.validate().is_err());
        assert!(ErrorForm::Relative { eta: f64::NAN }.validate().is_err());
        assert!(ErrorForm::relative().validate().is_ok());
    }
}
