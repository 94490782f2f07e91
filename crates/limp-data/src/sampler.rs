//! Seeded, reproducible pair samplers over labelled shapes: random pairs, isometric pairs (same
//! style, different pose) and non-isometric pairs (different style). The whole sampler, its
//! ChaCha state included, serializes (serde) so that training resumes the exact sequence.

use crate::{DataError, DatasetManifest, Split};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The kind of pair to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PairKind {
    /// Any two distinct shapes.
    Random,
    /// Same style label, different pose label (near-isometric: the disent-int term).
    Isometric,
    /// Different style labels (non-isometric: the disent-ext term).
    NonIsometric,
}

impl PairKind {
    fn words(self) -> &'static str {
        match self {
            Self::Random => "random",
            Self::Isometric => "isometric (same style, different pose)",
            Self::NonIsometric => "non-isometric (different style)",
        }
    }
}

/// Draws pairs `(i, j)`, `i ≠ j`, of shape indices from a fixed set of shapes.
///
/// Each kind draws `i` uniformly among the shapes that have at least one valid partner, then
/// `j` uniformly among `i`'s partners.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairSampler {
    /// The shape indices drawn from (dataset indices), with their labels.
    members: Vec<Member>,
    rng: ChaCha8Rng,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct Member {
    index: usize,
    style: String,
    pose: String,
}

impl PairSampler {
    /// A sampler over `(index, style, pose)` triples, seeded.
    pub fn new<S: Into<String>, P: Into<String>>(
        shapes: impl IntoIterator<Item = (usize, S, P)>,
        seed: u64,
    ) -> Self {
        let members = shapes
            .into_iter()
            .map(|(index, style, pose)| Member { index, style: style.into(), pose: pose.into() })
            .collect();
        Self { members, rng: ChaCha8Rng::seed_from_u64(seed) }
    }

    /// A sampler over the shapes of one split of a manifest; pairs are manifest indices.
    pub fn from_manifest(manifest: &DatasetManifest, split: Split, seed: u64) -> Self {
        Self::new(
            manifest.indices_of(split).into_iter().map(|index| {
                let shape = &manifest.shapes[index];
                (index, shape.style.clone(), shape.pose.clone())
            }),
            seed,
        )
    }

    /// Number of shapes drawn from.
    pub fn num_shapes(&self) -> usize {
        self.members.len()
    }

    /// One pair of the given kind, or [`DataError::NoSuchPair`] when none exists.
    pub fn sample(&mut self, kind: PairKind) -> Result<(usize, usize), DataError> {
        let partners = |a: &Member, b: &Member| match kind {
            PairKind::Random => true,
            PairKind::Isometric => a.style == b.style && a.pose != b.pose,
            PairKind::NonIsometric => a.style != b.style,
        };
        // Linear scans keep the sampler's state to the members and the generator: a few
        // thousand shapes at most, against a training step that costs milliseconds.
        let firsts: Vec<usize> = (0..self.members.len())
            .filter(|&a| {
                let first = &self.members[a];
                self.members.iter().enumerate().any(|(b, second)| a != b && partners(first, second))
            })
            .collect();
        if firsts.is_empty() {
            return Err(DataError::NoSuchPair {
                kind: kind.words(),
                num_shapes: self.members.len(),
            });
        }
        let a = firsts[self.rng.gen_range(0..firsts.len())];
        let first = &self.members[a];
        let seconds: Vec<usize> = (0..self.members.len())
            .filter(|&b| a != b && partners(first, &self.members[b]))
            .collect();
        let b = seconds[self.rng.gen_range(0..seconds.len())];
        Ok((self.members[a].index, self.members[b].index))
    }

    /// `count` pairs of the given kind.
    pub fn sample_batch(
        &mut self,
        kind: PairKind,
        count: usize,
    ) -> Result<Vec<(usize, usize)>, DataError> {
        (0..count).map(|_| self.sample(kind)).collect()
    }

    /// Number of shapes per style label, for reporting.
    pub fn style_counts(&self) -> BTreeMap<&str, usize> {
        let mut counts = BTreeMap::new();
        for member in &self.members {
            *counts.entry(member.style.as_str()).or_insert(0) += 1;
        }
        counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn grid(styles: usize, poses: usize) -> Vec<(usize, String, String)> {
        (0..styles * poses)
            .map(|i| (i + 100, format!("s{}", i / poses), format!("p{}", i % poses)))
            .collect()
    }

    #[test]
    fn pairs_obey_their_kind() {
        let shapes = grid(3, 4);
        let label = |index: usize| shapes.iter().find(|s| s.0 == index).unwrap().clone();
        let mut sampler = PairSampler::new(shapes.clone(), 7);
        for _ in 0..200 {
            let (a, b) = sampler.sample(PairKind::Isometric).unwrap();
            assert_eq!(label(a).1, label(b).1);
            assert_ne!(label(a).2, label(b).2);
            let (a, b) = sampler.sample(PairKind::NonIsometric).unwrap();
            assert_ne!(label(a).1, label(b).1);
            let (a, b) = sampler.sample(PairKind::Random).unwrap();
            assert_ne!(a, b);
        }
    }

    #[test]
    fn impossible_kinds_are_errors() {
        let one_style = grid(1, 3);
        let mut sampler = PairSampler::new(one_style, 1);
        assert!(matches!(
            sampler.sample(PairKind::NonIsometric),
            Err(DataError::NoSuchPair { .. })
        ));
        assert!(sampler.sample(PairKind::Isometric).is_ok());
        let one_pose = grid(4, 1);
        let mut sampler = PairSampler::new(one_pose, 1);
        assert!(matches!(sampler.sample(PairKind::Isometric), Err(DataError::NoSuchPair { .. })));
        let mut lonely = PairSampler::new(grid(1, 1), 1);
        assert!(lonely.sample(PairKind::Random).is_err());
    }

    #[test]
    fn every_valid_pair_is_reachable() {
        let mut sampler = PairSampler::new(grid(2, 3), 3);
        let mut seen = std::collections::HashSet::new();
        for _ in 0..2000 {
            seen.insert(sampler.sample(PairKind::Isometric).unwrap());
        }
        // Two styles × (3 · 2 ordered pose pairs).
        assert_eq!(seen.len(), 12);
    }

    #[test]
    fn serialized_state_resumes_the_same_sequence() {
        let mut sampler = PairSampler::new(grid(3, 5), 42);
        sampler.sample_batch(PairKind::Random, 17).unwrap();
        let state = serde_json::to_string(&sampler).unwrap();
        let expected = sampler.sample_batch(PairKind::Isometric, 30).unwrap();
        let mut resumed: PairSampler = serde_json::from_str(&state).unwrap();
        assert_eq!(resumed.sample_batch(PairKind::Isometric, 30).unwrap(), expected);
        let mut other_seed = PairSampler::new(grid(3, 5), 43);
        other_seed.sample_batch(PairKind::Random, 17).unwrap();
        assert_ne!(other_seed.sample_batch(PairKind::Isometric, 30).unwrap(), expected);
    }

    proptest! {
        #[test]
        fn same_seed_same_pairs(seed in any::<u64>(), styles in 2usize..5, poses in 2usize..5) {
            let mut first = PairSampler::new(grid(styles, poses), seed);
            let mut second = PairSampler::new(grid(styles, poses), seed);
            for kind in [PairKind::Random, PairKind::Isometric, PairKind::NonIsometric] {
                prop_assert_eq!(first.sample_batch(kind, 8).unwrap(), second.sample_batch(kind, 8).unwrap());
            }
        }
    }
}
