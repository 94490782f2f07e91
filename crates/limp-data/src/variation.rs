//! How far a collection's poses and its styles move the points: the measure that says whether
//! a dataset is as hard as real data.
//!
//! The **pose change** of two shapes of one style in two poses is the mean point-to-point
//! distance after the best rigid motion (reflections allowed, as in the evaluation), in % of the
//! second shape's diameter: the no-swap baseline of the disentanglement error (DESIGN.md §8)
//! measured on the data itself. The **style change** is the same measure between two styles in
//! one pose. The 100 FAUST registrations read a mean pose change of about 10 % of the diameter.

use crate::align::{Reflections, aligned_mean_distance, diameter};
use crate::{Dataset, ShapeEntry};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The changes of a set of shape pairs, in % of the diameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChangeSummary {
    /// Number of pairs measured.
    pub pairs: usize,
    /// Mean change.
    pub mean_percent: f64,
    /// Smallest change.
    pub min_percent: f64,
    /// Largest change.
    pub max_percent: f64,
}

impl ChangeSummary {
    fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        Some(Self {
            pairs: values.len(),
            mean_percent: values.iter().sum::<f64>() / values.len() as f64,
            min_percent: values.iter().copied().fold(f64::INFINITY, f64::min),
            max_percent: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        })
    }
}

/// Pose and style change of a collection (see the module docs); `None` where no pair exists
/// (a single style has no style change, a single pose per style no pose change).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Variation {
    /// Over every two shapes with the same style label and different pose labels.
    pub pose: Option<ChangeSummary>,
    /// Over every two shapes with the same pose label and different style labels.
    pub style: Option<ChangeSummary>,
}

/// The change from `source` to `target` (see the module docs), in % of the target's diameter.
pub fn change_percent(source: &[[f64; 3]], target: &[[f64; 3]]) -> f64 {
    change_with_diameter(source, target, diameter(target))
}

fn change_with_diameter(source: &[[f64; 3]], target: &[[f64; 3]], diameter: f64) -> f64 {
    100.0 * aligned_mean_distance(source, target, Reflections::Allow)
        / diameter.max(f64::MIN_POSITIVE)
}

/// The unordered pairs `(k, l)`, `k < l`, of a labelled collection that the two changes are
/// measured over ([`label_pairs`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabelPairs {
    /// Shapes of one style in two poses.
    pub pose: Vec<(usize, usize)>,
    /// Shapes of one pose in two styles.
    pub style: Vec<(usize, usize)>,
}

/// The [`LabelPairs`] of shapes with labels `styles[k]`, `poses[k]`.
///
/// # Panics
/// If the two slices differ in length.
pub fn label_pairs(styles: &[&str], poses: &[&str]) -> LabelPairs {
    assert_eq!(styles.len(), poses.len(), "label_pairs: one style and one pose label per shape");
    let n = styles.len();
    let all = (0..n).flat_map(|k| (k + 1..n).map(move |l| (k, l)));
    let pose = all.clone().filter(|&(k, l)| styles[k] == styles[l] && poses[k] != poses[l]);
    let style = all.filter(|&(k, l)| poses[k] == poses[l] && styles[k] != styles[l]);
    LabelPairs { pose: pose.collect(), style: style.collect() }
}

/// The pose and style change of shapes in correspondence, `shapes[k]` with labels
/// `styles[k]`, `poses[k]`; each unordered pair is measured once (`k < l`, onto `l`).
///
/// # Panics
/// If the three slices differ in length or two shapes differ in vertex count (a contract
/// violation: the loaders check correspondence).
pub fn variation(shapes: &[&[[f64; 3]]], styles: &[&str], poses: &[&str]) -> Variation {
    assert_eq!(shapes.len(), styles.len(), "variation: one style and one pose label per shape");
    let pairs = label_pairs(styles, poses);
    let diameters: Vec<f64> = shapes.par_iter().map(|s| diameter(s)).collect();
    let measure = |pairs: &[(usize, usize)]| {
        let values: Vec<f64> = pairs
            .par_iter()
            .map(|&(k, l)| change_with_diameter(shapes[k], shapes[l], diameters[l]))
            .collect();
        ChangeSummary::of(&values)
    };
    Variation { pose: measure(&pairs.pose), style: measure(&pairs.style) }
}

/// [`variation`] of shapes labelled by their manifest entries (`entries[k]` names `shapes[k]`).
pub fn variation_of_entries(shapes: &[&[[f64; 3]]], entries: &[ShapeEntry]) -> Variation {
    let styles: Vec<&str> = entries.iter().map(|s| s.style.as_str()).collect();
    let poses: Vec<&str> = entries.iter().map(|s| s.pose.as_str()).collect();
    variation(shapes, &styles, &poses)
}

impl Dataset {
    /// [`variation`] of every shape of the dataset, by its manifest's labels.
    pub fn variation(&self) -> Variation {
        let shapes: Vec<&[[f64; 3]]> = self.meshes.iter().map(|m| m.positions()).collect();
        variation_of_entries(&shapes, &self.manifest.shapes)
    }
}

/// Two lines: `pose change: mean X % of the diameter (min …, max …; N pairs of one style in two
/// poses)` and the same for the style change (`no pair` where there is none).
impl std::fmt::Display for Variation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let lines = [
            ("pose", self.pose, "of one style in two poses"),
            ("style", self.style, "of one pose in two styles"),
        ];
        for (k, (what, summary, of)) in lines.into_iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            match summary {
                Some(s) => write!(
                    f,
                    "{what} change: mean {:.2} % of the diameter (min {:.2} %, max {:.2} %; {} pairs {of})",
                    s.mean_percent, s.min_percent, s.max_percent, s.pairs
                )?,
                None => write!(f, "{what} change: no pair {of}")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(scale_x: f64, bend: f64) -> Vec<[f64; 3]> {
        // Four corners of a unit square, the last lifted by `bend` out of the plane.
        vec![[0.0, 0.0, 0.0], [scale_x, 0.0, 0.0], [scale_x, 1.0, 0.0], [0.0, 1.0, bend]]
    }

    #[test]
    fn rigid_copies_have_no_change_and_a_known_offset_is_measured() {
        let a = square(1.0, 0.0);
        // A rotated and moved copy: no change.
        let moved: Vec<[f64; 3]> = a.iter().map(|p| [-p[1] + 3.0, p[0], p[2] - 1.0]).collect();
        assert!(change_percent(&a, &moved) < 1e-9);
        // Scaling one axis is not rigid: a positive change.
        assert!(change_percent(&a, &square(2.0, 0.0)) > 1.0);
    }

    #[test]
    fn pairs_are_grouped_by_their_labels() {
        let shapes = [square(1.0, 0.0), square(1.0, 0.5), square(2.0, 0.0), square(2.0, 0.5)];
        let views: Vec<&[[f64; 3]]> = shapes.iter().map(Vec::as_slice).collect();
        let (styles, poses) = (["a", "a", "b", "b"], ["0", "1", "0", "1"]);
        let pairs = label_pairs(&styles, &poses);
        assert_eq!((pairs.pose, pairs.style), (vec![(0, 1), (2, 3)], vec![(0, 2), (1, 3)]));
        let v = variation(&views, &styles, &poses);
        let pose = v.pose.unwrap();
        let style = v.style.unwrap();
        assert_eq!((pose.pairs, style.pairs), (2, 2));
        let expected_pose =
            [change_percent(&shapes[0], &shapes[1]), change_percent(&shapes[2], &shapes[3])];
        assert!((pose.mean_percent - (expected_pose[0] + expected_pose[1]) / 2.0).abs() < 1e-12);
        assert_eq!(pose.max_percent, expected_pose[0].max(expected_pose[1]));
        let expected_style =
            change_percent(&shapes[0], &shapes[2]).min(change_percent(&shapes[1], &shapes[3]));
        assert_eq!(style.min_percent, expected_style);
        // One style: no style change.
        let single = variation(&views[..2], &["a", "a"], &["0", "1"]);
        assert!(single.style.is_none() && single.pose.is_some());
    }
}
