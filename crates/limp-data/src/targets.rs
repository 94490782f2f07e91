//! The target metric a dataset owns: `dataset.toml`'s `[targets]` table says which distance
//! matrices training compares its decodings with (today the heat-method geodesics, with their
//! time step and robust mode), and [`Dataset`] serves them from its cache.
//!
//! ```toml
//! [targets]
//! metric = "heat-geodesic"
//! time_coefficient = 1.0   # t = c·h², h = mean edge length
//! robust = true            # intrinsic Delaunay
//! fingerprint = "heat v1 time_step=Coefficient(1.0) epsilon=0.0 robust=true …"
//! ```
//!
//! A manifest without the table (written before it existed) has the default targets. The
//! fingerprint is the cache key of the metric ([`limp_losses::Metric::fingerprint`]); a manifest whose
//! fingerprint this build does not compute for the same options is refused, so a dataset never
//! silently pairs its cache with another definition of the distances.

use crate::{CacheOutcome, DataError, Dataset, HeatGeodesicDistances, TargetMatrix};
use limp_losses::HeatGeodesicMetric;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Which distances a dataset's target matrices are.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum TargetKind {
    /// Heat-method geodesic distances, all pairs, symmetrized ([`HeatGeodesicDistances`]).
    #[default]
    #[serde(rename = "heat-geodesic")]
    HeatGeodesic,
}

/// The `[targets]` table of `dataset.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Which distances.
    #[serde(default)]
    pub metric: TargetKind,
    /// The heat time step `t = c·h²`: the coefficient `c`.
    #[serde(default = "TargetSpec::default_time_coefficient")]
    pub time_coefficient: f64,
    /// Intrinsic Delaunay triangulation before the heat method.
    #[serde(default = "TargetSpec::default_robust")]
    pub robust: bool,
    /// The metric's cache fingerprint when written; checked against this build's on read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fingerprint: Option<String>,
}

impl Default for TargetSpec {
    /// The definition of [`HeatGeodesicDistances::default`], with its fingerprint.
    fn default() -> Self {
        let mut spec = Self {
            metric: TargetKind::HeatGeodesic,
            time_coefficient: Self::default_time_coefficient(),
            robust: Self::default_robust(),
            fingerprint: None,
        };
        spec.fingerprint = Some(spec.metric_computer().fingerprint());
        spec
    }
}

impl TargetSpec {
    /// The coefficient of [`HeatGeodesicDistances::default`]'s `t = c·h²` (input-mesh `h`).
    fn default_time_coefficient() -> f64 {
        match HeatGeodesicDistances::default().options.time_step {
            heat_geodesics::TimeStep::Coefficient(c) => c,
            other => unreachable!("the default targets' time step is a coefficient: {other:?}"),
        }
    }

    fn default_robust() -> bool {
        HeatGeodesicDistances::default().options.robust
    }

    /// The metric that computes the targets.
    pub fn metric_computer(&self) -> HeatGeodesicDistances {
        match self.metric {
            TargetKind::HeatGeodesic => {
                let mut metric = HeatGeodesicDistances::default();
                metric.options.time_step =
                    heat_geodesics::TimeStep::Coefficient(self.time_coefficient);
                metric.options.robust = self.robust;
                metric
            }
        }
    }

    /// Checks the time step and that the recorded fingerprint, if any, is the one this build
    /// computes; `path` names the manifest in the error.
    pub fn check(&self, path: &Path) -> Result<(), DataError> {
        let invalid = |message: String| DataError::Manifest { path: path.into(), message };
        if !(self.time_coefficient.is_finite() && self.time_coefficient > 0.0) {
            return Err(invalid(format!(
                "[targets] time_coefficient = {}: must be positive",
                self.time_coefficient
            )));
        }
        if let Some(recorded) = &self.fingerprint {
            let computed = self.metric_computer().fingerprint();
            if *recorded != computed {
                return Err(invalid(format!(
                    "[targets] fingerprint \"{recorded}\" is not what this build computes for \
                     these options (\"{computed}\"): the targets of this dataset were made by \
                     another definition of the distances; prepare it again, or remove the \
                     fingerprint line to accept this build's"
                )));
            }
        }
        Ok(())
    }
}

/// Where a set of target matrices came from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TargetCounts {
    /// Computed (and stored in the cache).
    pub computed: usize,
    /// Read from the cache.
    pub cached: usize,
}

impl Dataset {
    /// The metric of the dataset's targets (`dataset.toml`'s `[targets]`).
    pub fn target_metric(&self) -> HeatGeodesicDistances {
        self.manifest.target_metric()
    }

    /// The target matrices of the shapes `indices` (in that order), read from the default cache
    /// or computed and stored there, shapes in parallel; with where they came from.
    pub fn targets(
        &self,
        indices: &[usize],
    ) -> Result<(Vec<TargetMatrix>, TargetCounts), DataError> {
        self.each_target(indices, |matrix| matrix)
    }

    /// Fills the default cache with every shape's target matrix (without keeping them).
    pub fn fill_target_cache(&self) -> Result<TargetCounts, DataError> {
        let indices: Vec<usize> = (0..self.len()).collect();
        self.each_target(&indices, drop).map(|(_, counts)| counts)
    }

    /// Reads or computes the target matrix of each shape of `indices` (in parallel), keeps what
    /// `keep` makes of it, and counts where the matrices came from.
    fn each_target<T: Send>(
        &self,
        indices: &[usize],
        keep: impl Fn(TargetMatrix) -> T + Sync,
    ) -> Result<(Vec<T>, TargetCounts), DataError> {
        let metrics = self.bound_metrics(indices)?;
        let cache = self.default_cache();
        let results: Vec<Result<(T, CacheOutcome), DataError>> = indices
            .par_iter()
            .map(|&index| {
                let name = self.manifest.shapes[index].name();
                let metric = metrics.for_shape(self, index);
                let matrix = cache.load_or_compute(
                    &name,
                    &self.shape_path(index),
                    &self.meshes[index],
                    metric,
                )?;
                let outcome = matrix.outcome;
                Ok((keep(matrix), outcome))
            })
            .collect();
        let mut counts = TargetCounts::default();
        let mut kept = Vec::with_capacity(results.len());
        for result in results {
            let (value, outcome) = result?;
            match outcome {
                CacheOutcome::Hit => counts.cached += 1,
                CacheOutcome::Built(_) => counts.computed += 1,
            }
            kept.push(value);
        }
        Ok((kept, counts))
    }

    /// The target metric bound to each distinct connectivity among `indices` (one for a
    /// dataset whose shapes share their faces, as training needs).
    fn bound_metrics(&self, indices: &[usize]) -> Result<BoundMetrics, DataError> {
        let definition = self.target_metric();
        let mut bound: Vec<(usize, HeatGeodesicMetric)> = Vec::new();
        for &index in indices {
            let faces = &self.meshes[index].faces;
            if bound.iter().any(|(first, _)| self.meshes[*first].faces == *faces) {
                continue;
            }
            let metric =
                definition.metric(self.meshes[index].num_vertices(), faces).map_err(|error| {
                    DataError::MetricFailed {
                        path: self.shape_path(index),
                        metric: definition.name().into(),
                        message: error.to_string(),
                    }
                })?;
            bound.push((index, metric));
        }
        Ok(BoundMetrics(bound))
    }
}

/// The target metric per connectivity: `(first shape with those faces, metric)`.
struct BoundMetrics(Vec<(usize, HeatGeodesicMetric)>);

impl BoundMetrics {
    fn for_shape(&self, dataset: &Dataset, index: usize) -> &HeatGeodesicMetric {
        let faces = &dataset.meshes[index].faces;
        let (_, metric) = self
            .0
            .iter()
            .find(|(first, _)| dataset.meshes[*first].faces == *faces)
            .expect("every shape's connectivity has its metric");
        metric
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DatasetManifest, ShapeEntry, Split};

    fn manifest() -> DatasetManifest {
        let shape = ShapeEntry {
            file: "a.ply".into(),
            style: "0".into(),
            pose: "0".into(),
            split: Split::Train,
        };
        DatasetManifest::new("x", vec![shape])
    }

    #[test]
    fn the_manifest_records_its_targets_and_reads_them_back() {
        let text = manifest().to_toml();
        assert!(
            text.contains("[targets]") && text.contains("metric = \"heat-geodesic\""),
            "{text}"
        );
        let fingerprint = HeatGeodesicDistances::default().fingerprint();
        assert!(text.contains(&fingerprint), "{text}");
        let back = DatasetManifest::from_toml(&text, Path::new("m")).unwrap();
        assert_eq!(back.target_metric(), HeatGeodesicDistances::default());

        // Another time step is another metric, with another cache key.
        let mut other = manifest();
        other.targets = TargetSpec { time_coefficient: 0.5, fingerprint: None, ..other.targets };
        let back = DatasetManifest::from_toml(&other.to_toml(), Path::new("m")).unwrap();
        assert_eq!(
            back.target_metric().options.time_step,
            heat_geodesics::TimeStep::Coefficient(0.5)
        );
        assert_ne!(back.target_metric().fingerprint(), fingerprint);
    }

    #[test]
    fn a_manifest_without_targets_has_the_default_ones() {
        let text = "name = \"x\"\n[[shapes]]\nfile = \"a.ply\"\nstyle = \"0\"\npose = \"0\"\nsplit = \"train\"\n";
        let read = DatasetManifest::from_toml(text, Path::new("m")).unwrap();
        assert_eq!(read.target_metric(), HeatGeodesicDistances::default());
    }

    #[test]
    fn a_fingerprint_this_build_does_not_compute_is_refused() {
        let text = manifest().to_toml();
        let fingerprint = HeatGeodesicDistances::default().fingerprint();
        let tampered = text.replace(&fingerprint, "heat v0 something else");
        let error = DatasetManifest::from_toml(&tampered, Path::new("d/dataset.toml")).unwrap_err();
        let message = error.to_string();
        assert!(message.contains("d/dataset.toml") && message.contains("fingerprint"), "{message}");
        let zero = text.replace("time_coefficient = 1.0", "time_coefficient = 0.0");
        assert!(DatasetManifest::from_toml(&zero, Path::new("m")).is_err());
        let unknown = text.replace("[targets]", "[targets]\ncolour = 3");
        assert!(DatasetManifest::from_toml(&unknown, Path::new("m")).is_err());
    }
}
