//! [`HeatGeodesicMetric`]: geodesic distances of decoded shapes by the differentiable heat
//! method of the `heat-geodesics` crate, all pairs or a random subset of source rows.
//!
//! This is based on: K. Crane, C. Weischedel, M. Wardetzky, "Geodesics in Heat" (ACM TOG 2013),
//! as used by LIMP (supplementary §"Geodesic distance calculation"), through
//! [`heat_geodesics::HeatGeodesicSolver`].

use crate::LossError;
use crate::metric::{Metric, MetricForward, MetricTape, SourceRows, check_positions};
use crate::sampling::sample_source_rows;
use heat_geodesics::{HeatGeodesicSolver, HeatOptions, HeatState, Sources};
use std::sync::Mutex;

/// Which source rows the heat metric evaluates per shape and step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SourceSampling {
    /// Every row: the full `n × n` matrix (one heat solve per vertex).
    #[default]
    All,
    /// `count` distinct rows drawn uniformly from the step's seed: an unbiased estimate of the
    /// all-rows term at about `count / n` of its cost. `count >= n` means every row.
    Random {
        /// Rows per shape and step.
        count: usize,
    },
}

/// Options of [`HeatGeodesicMetric`].
#[derive(Debug, Clone, PartialEq)]
pub struct HeatGeodesicOptions {
    /// Options of the heat method (time step, robust mode, …). Its `symmetrize` field is
    /// ignored: symmetrization is this metric's own option below.
    pub heat: HeatOptions,
    /// All rows or a random subset.
    pub sources: SourceSampling,
    /// Use `(D + Dᵀ)/2` when every row is evaluated (default `true`, as in training losses and
    /// the released code); a row subset is never symmetrized.
    pub symmetrize: bool,
}

impl Default for HeatGeodesicOptions {
    fn default() -> Self {
        Self { heat: HeatOptions::default(), sources: SourceSampling::All, symmetrize: true }
    }
}

impl HeatGeodesicOptions {
    /// What changes the distances, as [`Metric::fingerprint`] gives it: the heat method's
    /// options that change values (not the panel width, the thread count or `sources`, which
    /// picks rows, not their values), and `symmetrize = false` when off. Options added later
    /// enter only when they are not their default, so older keys (caches of target matrices)
    /// stay valid.
    pub fn fingerprint(&self) -> String {
        let heat = &self.heat;
        // The mass-weighted shift was the only one when the key was first written.
        let poisson = match heat.poisson_shift {
            heat_geodesics::PoissonShift::Mass(delta) => {
                format!("poisson_regularization={delta:?}")
            }
            other => format!("poisson_shift={other:?}"),
        };
        let mut key = format!(
            "heat v1 time_step={:?} epsilon={:?} robust={} {poisson} backend={:?}",
            heat.time_step, heat.epsilon, heat.robust, heat.backend
        );
        if heat.boundary != heat_geodesics::Boundary::default() {
            key += &format!(" boundary={:?}", heat.boundary);
        }
        if heat.robust && heat.mollification > 0.0 {
            key += &format!(" mollification={:?}", heat.mollification);
        }
        if heat.robust && heat.triangulation != heat_geodesics::Triangulation::default() {
            // A fixed triangulation's distances depend on the geometries seen before.
            key += &format!(" triangulation={:?}", heat.triangulation);
        }
        if !self.symmetrize {
            key += " symmetrize=false";
        }
        key
    }
}

/// Geodesic distances `D_g(X')` on one mesh connectivity (the faces shared by all decoded
/// shapes), by the heat method, with their exact VJP.
///
/// A [`HeatGeodesicSolver`] caches per-connectivity work and is used by one thread at a time,
/// so the metric keeps a pool: each evaluation takes a solver (building one when all are busy,
/// so there are at most as many as concurrent evaluations) and puts it back.
#[derive(Debug)]
pub struct HeatGeodesicMetric {
    num_vertices: usize,
    faces: Vec<[u32; 3]>,
    heat: HeatOptions,
    sources: SourceSampling,
    symmetrize: bool,
    /// With [`heat_geodesics::Triangulation::Fixed`]: the geometry whose flips every solver
    /// replays (see [`HeatGeodesicMetric::with_reference_geometry`]).
    reference: Option<Vec<[f64; 3]>>,
    /// Idle solvers, each with its re-triangulation count when its reference was last set.
    solvers: Mutex<Vec<(HeatGeodesicSolver, usize)>>,
}

impl HeatGeodesicMetric {
    /// The metric of the connectivity `faces` on `num_vertices` vertices.
    ///
    /// # Errors
    /// [`LossError::Geodesic`] when the connectivity or the heat options are refused by
    /// [`HeatGeodesicSolver::new`]; [`LossError::InvalidOption`] for zero sampled rows.
    pub fn new(
        num_vertices: usize,
        faces: &[[u32; 3]],
        options: HeatGeodesicOptions,
    ) -> Result<Self, LossError> {
        if options.sources == (SourceSampling::Random { count: 0 }) {
            return Err(LossError::InvalidOption {
                name: "sources",
                reason: "zero sampled rows".into(),
            });
        }
        let mut heat = options.heat;
        heat.symmetrize = false;
        let solver = HeatGeodesicSolver::new(num_vertices, faces, heat.clone())?;
        Ok(Self {
            num_vertices,
            faces: faces.to_vec(),
            heat,
            sources: options.sources,
            symmetrize: options.symmetrize,
            reference: None,
            solvers: Mutex::new(vec![(solver, 0)]),
        })
    }

    /// The same metric replaying the intrinsic flips of `reference` (for example the template
    /// of a training set) on every shape it measures, which makes the distances a smooth
    /// function of the positions wherever that replay stays valid
    /// ([`heat_geodesics::Triangulation::Fixed`], which the options must select in robust
    /// mode). A shape on which the replay is refused is flipped afresh (its distances are then
    /// the Delaunay mode's), and the solver that measured it goes back to `reference` before it
    /// measures another: every evaluation starts from the same reference, whichever solver of
    /// the pool or thread runs it, so results do not depend on scheduling.
    ///
    /// # Errors
    /// [`LossError::InvalidOption`] unless the options are robust with a fixed triangulation;
    /// [`LossError::Geodesic`] when `reference` is refused (vertex count, degenerate face).
    pub fn with_reference_geometry(mut self, reference: &[[f64; 3]]) -> Result<Self, LossError> {
        if !(self.heat.robust && self.heat.triangulation == heat_geodesics::Triangulation::Fixed) {
            return Err(LossError::InvalidOption {
                name: "reference",
                reason: "a reference geometry needs robust mode with Triangulation::Fixed".into(),
            });
        }
        check_positions(reference)?;
        let mut solvers = std::mem::take(
            &mut *self.solvers.lock().unwrap_or_else(|poisoned| poisoned.into_inner()),
        );
        for (solver, count) in &mut solvers {
            solver.set_reference_geometry(reference)?;
            *count = solver.num_retriangulations();
        }
        self.solvers = Mutex::new(solvers);
        self.reference = Some(reference.to_vec());
        Ok(self)
    }

    /// The number of vertices of the connectivity.
    pub fn num_vertices(&self) -> usize {
        self.num_vertices
    }

    /// The row sampling in use.
    pub fn sampling(&self) -> SourceSampling {
        self.sources
    }

    fn take_solver(&self) -> Result<(HeatGeodesicSolver, usize), LossError> {
        let pooled = self.solvers.lock().unwrap_or_else(|poisoned| poisoned.into_inner()).pop();
        match pooled {
            Some(pooled) => Ok(pooled),
            None => {
                let mut solver =
                    HeatGeodesicSolver::new(self.num_vertices, &self.faces, self.heat.clone())?;
                if let Some(reference) = &self.reference {
                    solver.set_reference_geometry(reference)?;
                }
                let count = solver.num_retriangulations();
                Ok((solver, count))
            }
        }
    }

    /// Puts a solver back; one that re-triangulated goes back to the reference first.
    fn return_solver(&self, (mut solver, count): (HeatGeodesicSolver, usize)) {
        let mut count = count;
        if let Some(reference) = &self.reference
            && solver.num_retriangulations() != count
        {
            // The reference was accepted when the metric was built: it is accepted again.
            if solver.set_reference_geometry(reference).is_err() {
                return;
            }
            count = solver.num_retriangulations();
        }
        self.solvers.lock().unwrap_or_else(|poisoned| poisoned.into_inner()).push((solver, count));
    }
}

impl Metric for HeatGeodesicMetric {
    fn name(&self) -> &'static str {
        "heat-geodesic"
    }

    fn fingerprint(&self) -> String {
        HeatGeodesicOptions {
            heat: self.heat.clone(),
            sources: self.sources,
            symmetrize: self.symmetrize,
        }
        .fingerprint()
    }

    fn select_rows(&self, num_vertices: usize, seed: u64) -> SourceRows {
        match self.sources {
            SourceSampling::Random { count } if count < num_vertices => {
                SourceRows::Subset(sample_source_rows(num_vertices, count, seed))
            }
            _ => SourceRows::All,
        }
    }

    fn forward<'a>(
        &'a self,
        positions: &'a [[f64; 3]],
        rows: &SourceRows,
    ) -> Result<MetricForward<'a>, LossError> {
        let n = self.num_vertices;
        if positions.len() != n {
            return Err(LossError::VertexCount { target: n, decoded: positions.len() });
        }
        check_positions(positions)?;
        let sources = match rows {
            SourceRows::All => Sources::All,
            SourceRows::Subset(list) => Sources::Vertices(list.clone()),
        };
        let (mut solver, count) = self.take_solver()?;
        let result = solver.forward(positions, &sources);
        self.return_solver((solver, count));
        let (distances, state) = result?;
        let symmetrize = self.symmetrize && *rows == SourceRows::All;
        let mut values = distances.values;
        if symmetrize {
            symmetrize_in_place(&mut values, n);
        }
        Ok(MetricForward::new(values, Box::new(HeatTape { state, symmetrize, num_vertices: n })))
    }
}

/// `D ← (D + Dᵀ)/2` for a row-major `n × n` matrix, in square blocks so that both the row and
/// the column side of each block stay in cache.
fn symmetrize_in_place(values: &mut [f64], n: usize) {
    const BLOCK: usize = 64;
    for row_block in (0..n).step_by(BLOCK) {
        for column_block in (row_block..n).step_by(BLOCK) {
            for a in row_block..(row_block + BLOCK).min(n) {
                let first_column = if column_block == row_block { a + 1 } else { column_block };
                for b in first_column..(column_block + BLOCK).min(n) {
                    let mean = 0.5 * (values[a * n + b] + values[b * n + a]);
                    values[a * n + b] = mean;
                    values[b * n + a] = mean;
                }
            }
        }
    }
}

struct HeatTape {
    state: HeatState,
    symmetrize: bool,
    num_vertices: usize,
}

impl MetricTape for HeatTape {
    fn vjp(&self, distances_bar: &[f64]) -> Result<Vec<[f64; 3]>, LossError> {
        let gradient = if self.symmetrize {
            // The adjoint of (D + Dᵀ)/2 is the same map.
            let mut bar = distances_bar.to_vec();
            symmetrize_in_place(&mut bar, self.num_vertices);
            self.state.vjp(&bar)?
        } else {
            self.state.vjp(distances_bar)?
        };
        Ok(gradient.positions)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetrization_is_the_mean_with_the_transpose() {
        for n in [1, 3, 64, 65, 130] {
            let original: Vec<f64> = (0..n * n).map(|i| ((i * 7919) % 101) as f64).collect();
            let mut values = original.clone();
            symmetrize_in_place(&mut values, n);
            for a in 0..n {
                for b in 0..n {
                    assert_eq!(
                        values[a * n + b],
                        0.5 * (original[a * n + b] + original[b * n + a])
                    );
                }
            }
        }
    }
}
