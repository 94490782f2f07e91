//! The phased loss schedule of LIMP training.
//!
//! This is based on: Cosmo et al., "LIMP", ECCV 2020, §3.3 and supplementary §1 ("we disable
//! ℓ_interp and ℓ_disent for the first 10⁴ training epochs"), and on the authors' released FAUST
//! code, whose four phases and weights DESIGN.md §5 records:
//!
//! | phase | terms (inner weight) |
//! |---|---|
//! | 1 `reconstruction` | recon, KL |
//! | 2 `local-euclidean` | + local-Euclidean interp (×10), disent-int (×10) |
//! | 3 `geodesic` | geodesic interp (×1e-2), local-Euclidean interp (×1e2), disent-int (×10), disent-ext (×10) |
//! | 4 `refine` | geodesic interp (×1e-3), local-Euclidean interp (×1e2), disent-int (×1), disent-ext (×1) |
//!
//! and the total loss is `recon + KL + interp_scale · interp + disent_scale · (int + ext)` with
//! `interp_scale = 0.1`, `disent_scale = 10`.

pub use limp_losses::{TermKind, TermWeights};
use serde::{Deserialize, Serialize};

/// Weights of one phase: the KL divergence's and each loss term's (`limp_losses::TermKind`,
/// whose [`key`](TermKind::key) names it in a config: `recon`, `interp_geodesic`, …). A zero
/// weight turns the term off, so its (possibly expensive) computation is skipped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseWeights {
    /// KL divergence of the posterior to the unit Gaussian.
    pub kl: f64,
    /// The loss terms: the reconstruction (`recon`, paper Eq. 2; `recon_points`, point-wise in
    /// the data's frame, and `recon_local`, local-Euclidean, are not in the paper), the
    /// interpolation (Eq. 3: `interp_geodesic` on all pairs, `interp_local_euclidean` on pairs
    /// within 10 % of the target's largest geodesic distance) and the disentanglement
    /// (`disent_int`, Eq. 5, isometric pairs; `disent_ext`, Eq. 6, non-isometric pairs).
    pub terms: limp_losses::TermWeights,
}

impl Default for PhaseWeights {
    /// Every weight zero.
    fn default() -> Self {
        Self { kl: 0.0, terms: limp_losses::TermWeights::ZERO }
    }
}

impl PhaseWeights {
    /// The weight of one term.
    pub fn get(&self, kind: TermKind) -> f64 {
        self.terms.get(kind)
    }

    /// Whether any term that needs decoded interpolations is on.
    pub fn needs_pairs(&self) -> bool {
        TermKind::ALL.into_iter().any(|k| k.is_prior() && self.get(k) != 0.0)
    }

    /// Whether any term needs geodesic distances of decoded shapes.
    pub fn needs_geodesics(&self) -> bool {
        TermKind::ALL.into_iter().any(|k| k.uses_geodesics() && self.get(k) != 0.0)
    }

    /// Every weight multiplied by the group scale it belongs to: the interpolation terms by
    /// `interp_scale`, the disentanglement terms by `disent_scale`.
    pub fn scaled(&self, interp_scale: f64, disent_scale: f64) -> PhaseWeights {
        let scale = |kind| match kind {
            TermKind::InterpolationGeodesic | TermKind::InterpolationLocalEuclidean => interp_scale,
            TermKind::DisentIntrinsic | TermKind::DisentExtrinsic => disent_scale,
            _ => 1.0,
        };
        PhaseWeights {
            kl: self.kl,
            terms: limp_losses::TermWeights::from_fn(|k| self.get(k) * scale(k)),
        }
    }

    /// Every weight with its config key, KL first.
    fn iter(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        std::iter::once(("kl", self.kl))
            .chain(TermKind::ALL.into_iter().map(|k| (k.key(), self.get(k))))
    }
}

impl Serialize for PhaseWeights {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(None)?;
        for (key, value) in self.iter() {
            map.serialize_entry(key, &value)?;
        }
        map.end()
    }
}

impl<'de> Deserialize<'de> for PhaseWeights {
    /// A table of weights by key; a key left out is 0, an unknown key an error that lists the
    /// known ones.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let table = std::collections::BTreeMap::<String, f64>::deserialize(deserializer)?;
        let mut weights = PhaseWeights::default();
        for (key, value) in table {
            match TermKind::from_key(&key) {
                Some(kind) => weights.terms.set(kind, value),
                None if key == "kl" => weights.kl = value,
                None => {
                    let known: Vec<&str> = weights.iter().map(|(k, _)| k).collect();
                    return Err(serde::de::Error::custom(format!(
                        "unknown weight `{key}`, expected one of {}",
                        known.join(", ")
                    )));
                }
            }
        }
        Ok(weights)
    }
}

/// One phase: a number of steps with fixed term weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phase {
    /// Short name shown in the progress bar and the metrics log.
    pub name: String,
    /// Number of optimizer steps in this phase.
    pub steps: usize,
    /// Inner weights of the terms (before the group scales).
    pub weights: PhaseWeights,
}

/// A sequence of phases plus the group scales of the total loss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// Phases, run in order.
    pub phases: Vec<Phase>,
    /// Multiplies every interpolation term (0.1 in the released code).
    #[serde(default = "default_interp_scale")]
    pub interp_scale: f64,
    /// Multiplies both disentanglement terms (10 in the released code).
    #[serde(default = "default_disent_scale")]
    pub disent_scale: f64,
}

fn default_interp_scale() -> f64 {
    0.1
}

fn default_disent_scale() -> f64 {
    10.0
}

/// Why a schedule is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScheduleError {
    /// The schedule has no phase.
    #[error("the schedule has no phase")]
    Empty,
    /// A phase has zero steps.
    #[error("phase {index} (`{name}`) has zero steps")]
    EmptyPhase {
        /// Index of the phase.
        index: usize,
        /// Its name.
        name: String,
    },
    /// A weight or scale is negative or not finite.
    #[error("phase {index} (`{name}`): weight `{term}` = {value} must be finite and ≥ 0")]
    BadWeight {
        /// Index of the phase (`usize::MAX` for the group scales).
        index: usize,
        /// Its name.
        name: String,
        /// The term.
        term: &'static str,
        /// The value found.
        value: f64,
    },
}

/// Steps of each phase of [`Schedule::released`] at `length = 1`: the paper's 10⁴
/// reconstruction-only iterations, then the three prior phases.
pub const RELEASED_PHASE_STEPS: [usize; 4] = [10_000, 10_000, 20_000, 10_000];

/// Default KL weight: small enough that the posterior does not collapse the shape detail the
/// distance-matrix losses ask for, large enough to keep the codes near the unit ball.
pub const DEFAULT_KL_WEIGHT: f64 = 1e-4;

impl Schedule {
    /// The authors' released FAUST schedule (module docs), each phase's length multiplied by
    /// `length` (at least one step per phase).
    pub fn released(length: f64) -> Self {
        let kl = DEFAULT_KL_WEIGHT;
        let w = |interpolation_geodesic,
                 interpolation_local_euclidean,
                 disent_intrinsic,
                 disent_extrinsic| PhaseWeights {
            kl,
            terms: limp_losses::TermWeights {
                reconstruction: 1.0,
                interpolation_geodesic,
                interpolation_local_euclidean,
                disent_intrinsic,
                disent_extrinsic,
                ..limp_losses::TermWeights::ZERO
            },
        };
        let names = ["reconstruction", "local-euclidean", "geodesic", "refine"];
        let weights = [
            w(0.0, 0.0, 0.0, 0.0),
            w(0.0, 10.0, 10.0, 0.0),
            w(1e-2, 1e2, 10.0, 10.0),
            w(1e-3, 1e2, 1.0, 1.0),
        ];
        let phases = names
            .iter()
            .zip(weights)
            .zip(RELEASED_PHASE_STEPS)
            .map(|((name, weights), steps)| Phase {
                name: name.to_string(),
                steps: ((steps as f64 * length).round() as usize).max(1),
                weights,
            })
            .collect();
        Schedule {
            phases,
            interp_scale: default_interp_scale(),
            disent_scale: default_disent_scale(),
        }
    }

    /// The plain-VAE ablation: reconstruction and KL only, as many steps as `self`.
    pub fn without_priors(&self) -> Self {
        let mut s = self.clone();
        for p in &mut s.phases {
            for kind in TermKind::ALL.into_iter().filter(|k| k.is_prior()) {
                p.weights.terms.set(kind, 0.0);
            }
        }
        s
    }

    /// The Euclidean-priors ablation: every geodesic term off, the rest as in `self`.
    pub fn without_geodesic_priors(&self) -> Self {
        let mut s = self.clone();
        for p in &mut s.phases {
            for kind in TermKind::ALL.into_iter().filter(|k| k.uses_geodesics()) {
                p.weights.terms.set(kind, 0.0);
            }
        }
        s
    }

    /// Total number of steps.
    pub fn total_steps(&self) -> usize {
        self.phases.iter().map(|p| p.steps).sum()
    }

    /// The phase that step `step` (0-based) belongs to, with its index; `None` past the end.
    pub fn phase_at(&self, step: usize) -> Option<(usize, &Phase)> {
        let mut end = 0;
        for (i, p) in self.phases.iter().enumerate() {
            end += p.steps;
            if step < end {
                return Some((i, p));
            }
        }
        None
    }

    /// The effective weights at `step`: the phase's inner weights times the group scales.
    pub fn weights_at(&self, step: usize) -> Option<PhaseWeights> {
        self.phase_at(step).map(|(_, p)| p.weights.scaled(self.interp_scale, self.disent_scale))
    }

    /// Checks that the schedule can be run.
    pub fn validate(&self) -> Result<(), ScheduleError> {
        if self.phases.is_empty() {
            return Err(ScheduleError::Empty);
        }
        for (name, value) in
            [("interp_scale", self.interp_scale), ("disent_scale", self.disent_scale)]
        {
            if !value.is_finite() || value < 0.0 {
                return Err(ScheduleError::BadWeight {
                    index: usize::MAX,
                    name: "group scales".into(),
                    term: name,
                    value,
                });
            }
        }
        for (index, p) in self.phases.iter().enumerate() {
            if p.steps == 0 {
                return Err(ScheduleError::EmptyPhase { index, name: p.name.clone() });
            }
            for (term, value) in p.weights.iter() {
                if !value.is_finite() || value < 0.0 {
                    return Err(ScheduleError::BadWeight {
                        index,
                        name: p.name.clone(),
                        term,
                        value,
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_keyed_by_the_terms_keys() {
        let w: PhaseWeights =
            toml::from_str("kl = 0.02\nrecon = 200.0\nrecon_points = 50.0\ndisent_ext = 1.5\n")
                .unwrap();
        assert_eq!(w.kl, 0.02);
        assert_eq!(w.get(TermKind::Reconstruction), 200.0);
        assert_eq!(w.get(TermKind::ReconstructionPoints), 50.0);
        assert_eq!(w.get(TermKind::DisentExtrinsic), 1.5);
        assert_eq!(w.get(TermKind::InterpolationGeodesic), 0.0, "a key left out is 0");
        // Every key written comes back, and an unknown one is named with the known ones.
        let all = PhaseWeights { kl: 0.5, terms: TermWeights::from_fn(|k| k as u8 as f64 + 1.0) };
        let text = toml::to_string(&all).unwrap();
        assert_eq!(toml::from_str::<PhaseWeights>(&text).unwrap(), all, "{text}");
        for kind in TermKind::ALL {
            assert!(text.contains(&format!("{} = ", kind.key())), "{text}");
        }
        let e = toml::from_str::<PhaseWeights>("reconstruction = 1.0").unwrap_err().to_string();
        assert!(e.contains("`reconstruction`") && e.contains("recon, "), "{e}");
        assert!(e.contains("disent_ext"), "{e}");
    }

    #[test]
    fn released_schedule_follows_the_design() {
        let s = Schedule::released(1.0);
        s.validate().unwrap();
        assert_eq!(s.total_steps(), 50_000);
        // Phase 1 is reconstruction only: geodesics of an untrained decoder are meaningless.
        let w0 = s.weights_at(0).unwrap();
        assert!(!w0.needs_pairs() && w0.terms.reconstruction == 1.0 && w0.kl > 0.0);
        // Phase 2: local Euclidean ×10 and disent-int ×10, times the group scales 0.1 and 10.
        let w1 = s.weights_at(10_000).unwrap();
        assert_eq!(
            (
                w1.terms.interpolation_local_euclidean,
                w1.terms.disent_intrinsic,
                w1.terms.interpolation_geodesic
            ),
            (1.0, 100.0, 0.0)
        );
        assert!(!w1.needs_geodesics());
        // Phase 3: geodesic interp ×1e-2, local ×1e2, int ×10, ext ×10.
        let w2 = s.weights_at(20_000).unwrap();
        assert!((w2.terms.interpolation_geodesic - 1e-3).abs() < 1e-15);
        assert!((w2.terms.interpolation_local_euclidean - 10.0).abs() < 1e-12);
        assert_eq!((w2.terms.disent_intrinsic, w2.terms.disent_extrinsic), (100.0, 100.0));
        // Phase 4 lowers the geodesic weight and the disentanglement weights.
        let w3 = s.weights_at(49_999).unwrap();
        assert!((w3.terms.interpolation_geodesic - 1e-4).abs() < 1e-15);
        assert_eq!((w3.terms.disent_intrinsic, w3.terms.disent_extrinsic), (10.0, 10.0));
        assert!(s.weights_at(50_000).is_none());
    }

    #[test]
    fn length_scales_every_phase_and_keeps_at_least_one_step() {
        let s = Schedule::released(0.01);
        assert_eq!(s.phases.iter().map(|p| p.steps).collect::<Vec<_>>(), vec![100, 100, 200, 100]);
        let tiny = Schedule::released(1e-9);
        assert!(tiny.phases.iter().all(|p| p.steps == 1));
    }

    #[test]
    fn phase_boundaries_are_exact() {
        let s = Schedule::released(0.001);
        assert_eq!(s.phase_at(9).unwrap().0, 0);
        assert_eq!(s.phase_at(10).unwrap().0, 1);
        assert_eq!(s.phase_at(19).unwrap().0, 1);
        assert_eq!(s.phase_at(20).unwrap().0, 2);
        assert_eq!(s.phase_at(49).unwrap().0, 3);
        assert!(s.phase_at(50).is_none());
    }

    #[test]
    fn ablations_switch_off_the_right_terms() {
        let s = Schedule::released(1.0);
        let plain = s.without_priors();
        assert!(plain.phases.iter().all(|p| !p.weights.needs_pairs()));
        assert_eq!(plain.total_steps(), s.total_steps());
        let euclid = s.without_geodesic_priors();
        assert!(euclid.phases.iter().all(|p| !p.weights.needs_geodesics()));
        assert!(euclid.phases.iter().any(|p| p.weights.terms.interpolation_local_euclidean > 0.0));
        assert!(euclid.phases.iter().any(|p| p.weights.terms.disent_intrinsic > 0.0));
    }

    #[test]
    fn validation_names_the_bad_phase_and_term() {
        let mut s = Schedule::released(1.0);
        s.phases[2].weights.terms.disent_extrinsic = f64::NAN;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("phase 2") && e.contains("disent_ext"), "{e}");
        s.phases[2].weights.terms.disent_extrinsic = 1.0;
        s.phases[1].steps = 0;
        assert_eq!(
            s.validate().unwrap_err(),
            ScheduleError::EmptyPhase { index: 1, name: "local-euclidean".into() }
        );
        assert_eq!(
            Schedule { phases: vec![], interp_scale: 0.1, disent_scale: 10.0 }.validate(),
            Err(ScheduleError::Empty)
        );
    }

    #[test]
    fn toml_round_trip_and_unknown_keys_rejected() {
        let s = Schedule::released(0.5);
        let text = toml::to_string(&s).unwrap();
        let back: Schedule = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
        let bad =
            "[[phases]]\nname = \"a\"\nsteps = 3\n[phases.weights]\nrecon = 1.0\nrecoon = 2.0\n";
        let e = toml::from_str::<Schedule>(bad).unwrap_err().to_string();
        assert!(e.contains("recoon"), "{e}");
    }
}
