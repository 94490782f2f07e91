//! The [`Metric`] trait (distances of a decoded point set and their vector–Jacobian product)
//! and its Euclidean implementations.

use crate::target::{LocalMask, PreparedMask, PreparedTarget, Target, coordinates, distance};
use crate::{ErrorForm, LossError};
use rayon::prelude::*;

/// Which rows (source vertices) of a distance matrix a metric evaluates.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SourceRows {
    /// Every vertex, in order: the full `n × n` matrix.
    All,
    /// These vertices, in this order (each row still has all `n` columns).
    Subset(Vec<u32>),
}

impl SourceRows {
    /// The number of rows for a point set of `num_vertices` points.
    pub fn len(&self, num_vertices: usize) -> usize {
        match self {
            Self::All => num_vertices,
            Self::Subset(rows) => rows.len(),
        }
    }

    /// Whether there are no rows at all.
    pub fn is_empty(&self, num_vertices: usize) -> bool {
        self.len(num_vertices) == 0
    }

    /// The source vertex of row `row`.
    pub fn source(&self, row: usize) -> usize {
        match self {
            Self::All => row,
            Self::Subset(rows) => rows[row] as usize,
        }
    }
}

/// The sum of the errors of some pairs and how many pairs entered it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairSum {
    /// `Σ error(pair)`.
    pub value: f64,
    /// The number of pairs summed.
    pub pairs: usize,
}

impl std::ops::AddAssign for PairSum {
    fn add_assign(&mut self, other: Self) {
        self.value += other.value;
        self.pairs += other.pairs;
    }
}

/// A loss that is a sum over the rows of a distance matrix: given one row of decoded
/// distances, it returns the row's error sum and writes `∂(error sum)/∂distance` for each
/// column (zero for the pairs it does not include, the diagonal among them).
pub trait RowObjective: Sync {
    /// Evaluates the row of source vertex `source`; `distances` and `distances_bar` have one
    /// entry per vertex.
    fn row(&self, source: usize, distances: &[f64], distances_bar: &mut [f64]) -> PairSum;

    /// The objective as a [`PairObjective`], when it is one: a metric with a cheap pairwise form
    /// (Euclidean) then evaluates only the pairs that carry an error — each unordered pair once
    /// for a symmetric target, only the included pairs of a local mask. `None` (the default):
    /// every row goes through [`RowObjective::row`].
    fn as_pair_objective(&self) -> Option<&PairObjective<'_>> {
        None
    }
}

/// The objective of every term of this crate: `error(T_ab, D_ab)` summed over the pairs
/// `(a, b)`, `a ≠ b`, of the mask (all pairs without one), where `T` is the target.
#[derive(Debug)]
pub struct PairObjective<'a> {
    target: PreparedTarget<'a>,
    mask: Option<PreparedMask<'a>>,
    form: ErrorForm,
}

impl<'a> PairObjective<'a> {
    /// The objective of `target` over the pairs of `mask` (all off-diagonal pairs for `None`).
    pub fn new(target: &Target<'a>, mask: Option<&LocalMask<'a>>, form: ErrorForm) -> Self {
        Self { target: PreparedTarget::new(target), mask: mask.map(PreparedMask::new), form }
    }
}

thread_local! {
    /// Row buffers of [`PairObjective::row`], reused across rows and calls on each thread.
    static ROW_BUFFERS: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl RowObjective for PairObjective<'_> {
    fn row(&self, source: usize, distances: &[f64], distances_bar: &mut [f64]) -> PairSum {
        match &self.mask {
            Some(mask) => self.masked_row(mask, source, distances, distances_bar),
            None => self.full_row(source, distances, distances_bar),
        }
    }

    fn as_pair_objective(&self) -> Option<&PairObjective<'_>> {
        Some(self)
    }
}

impl PairObjective<'_> {
    /// Every off-diagonal pair: whole-row loops, branch-free so that they vectorize.
    fn full_row(&self, source: usize, distances: &[f64], distances_bar: &mut [f64]) -> PairSum {
        let n = distances.len();
        ROW_BUFFERS.with_borrow_mut(|buffers| {
            buffers.resize(2 * n, 0.0);
            let (target, errors) = buffers.split_at_mut(n);
            self.target.fill_row(source, target);
            let rows = errors.iter_mut().zip(distances_bar.iter_mut()).zip(distances).zip(&*target);
            rows.for_each(|(((e, bar), &d), &t)| (*e, *bar) = self.form.pair_error(t, d));
            errors[source] = 0.0;
            distances_bar[source] = 0.0;
            PairSum { value: sum_lanes(errors), pairs: n.saturating_sub(1) }
        })
    }

    /// A local mask keeps a few percent of the pairs: find them from the mask's target row,
    /// then read the target and evaluate errors at those columns only.
    fn masked_row(
        &self,
        mask: &PreparedMask<'_>,
        source: usize,
        distances: &[f64],
        distances_bar: &mut [f64],
    ) -> PairSum {
        let n = distances.len();
        ROW_BUFFERS.with_borrow_mut(|buffers| {
            buffers.resize(2 * n, 0.0);
            let (weights, scratch) = buffers.split_at_mut(n);
            mask.fill_weights(source, weights, scratch);
            distances_bar.fill(0.0);
            let mut sum = PairSum::default();
            for b in 0..n {
                if weights[b] != 0.0 {
                    let (error, derivative) =
                        self.form.pair_error(self.target.get(source, b), distances[b]);
                    sum.value += error;
                    sum.pairs += 1;
                    distances_bar[b] = derivative;
                }
            }
            sum
        })
    }
}

/// `Σ values` with four running sums, so the loop vectorizes despite strict float semantics.
pub(crate) fn sum_lanes(values: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let chunks = values.chunks_exact(4);
    let tail: f64 = chunks.remainder().iter().sum();
    for chunk in chunks {
        for k in 0..4 {
            lanes[k] += chunk[k];
        }
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + tail
}

/// `Σ a_i·b_i` with four running sums.
fn dot_lanes(a: &[f64], b: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let chunks = a.chunks_exact(4).zip(b.chunks_exact(4));
    let start = a.len() - a.len() % 4;
    let tail: f64 = a[start..].iter().zip(&b[start..]).map(|(x, y)| x * y).sum();
    for (x, y) in chunks {
        for k in 0..4 {
            lanes[k] += x[k] * y[k];
        }
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + tail
}

/// What [`Metric::forward`] returns: the distances and what is needed to pull a gradient back.
pub struct MetricForward<'a> {
    /// Row-major `rows × n` distances; row `r` holds the distances from the source of row `r`
    /// (see [`SourceRows::source`]) to every vertex.
    pub distances: Vec<f64>,
    tape: Box<dyn MetricTape + 'a>,
}

impl std::fmt::Debug for MetricForward<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MetricForward")
            .field("distances", &self.distances.len())
            .finish_non_exhaustive()
    }
}

impl<'a> MetricForward<'a> {
    /// Pairs distances with the tape that differentiates them.
    pub fn new(distances: Vec<f64>, tape: Box<dyn MetricTape + 'a>) -> Self {
        Self { distances, tape }
    }

    /// `x̄ = (∂D/∂x)ᵀ D̄`: the gradient with respect to the positions of a scalar whose gradient
    /// with respect to the distances is `distances_bar` (same layout as `distances`).
    pub fn vjp(&self, distances_bar: &[f64]) -> Result<Vec<[f64; 3]>, LossError> {
        assert_eq!(
            distances_bar.len(),
            self.distances.len(),
            "distances_bar must match the distances"
        );
        self.tape.vjp(distances_bar)
    }
}

/// The backward half of a metric evaluation.
pub trait MetricTape {
    /// See [`MetricForward::vjp`].
    fn vjp(&self, distances_bar: &[f64]) -> Result<Vec<[f64; 3]>, LossError>;
}

/// A distance on the vertices of a decoded shape, differentiable with respect to the positions.
///
/// Implementations hold whatever else they need (the faces for a geodesic metric) from their
/// construction. The methods are object safe, so the terms take `&dyn Metric`.
pub trait Metric: Send + Sync + std::fmt::Debug {
    /// A short name for reports and errors, file-name safe (a target cache keeps each
    /// metric's matrices in a folder of this name).
    fn name(&self) -> &'static str;

    /// Everything besides the positions that changes the distances (options, algorithm
    /// version), as text: a cache of this metric's matrices is keyed by it. Options added
    /// later should enter only when they are not their default, so that older keys stay valid.
    fn fingerprint(&self) -> String;

    /// The rows evaluated for one shape of one step. The default is every row; a metric that
    /// estimates from a random subset of rows draws it from `seed`, so training is reproducible.
    fn select_rows(&self, num_vertices: usize, seed: u64) -> SourceRows {
        let _ = (num_vertices, seed);
        SourceRows::All
    }

    /// The pairs this metric measures, when it is local; `None` (the default) for all pairs.
    fn pair_mask(&self) -> Option<&LocalMask<'_>> {
        None
    }

    /// The distances of `rows` on the point set `positions`, and their tape.
    fn forward<'a>(
        &'a self,
        positions: &'a [[f64; 3]],
        rows: &SourceRows,
    ) -> Result<MetricForward<'a>, LossError>;

    /// The error sum of `objective` over `rows`, and its gradient with respect to `positions`.
    ///
    /// The default runs [`Metric::forward`], the objective row by row in parallel, then the VJP;
    /// metrics with a cheap pairwise form (Euclidean) fuse the three and never store `n²` values.
    fn value_and_gradient(
        &self,
        positions: &[[f64; 3]],
        rows: &SourceRows,
        objective: &dyn RowObjective,
    ) -> Result<(PairSum, Vec<[f64; 3]>), LossError> {
        let n = positions.len();
        let forward = self.forward(positions, rows)?;
        if let Some(index) = forward.distances.iter().position(|d| !d.is_finite()) {
            return Err(LossError::NonFiniteDistance {
                metric: self.name(),
                source_vertex: rows.source(index / n.max(1)),
                vertex: index % n.max(1),
            });
        }
        let mut distances_bar = heat_geodesics::gradient_buffer(forward.distances.len());
        let row_sums: Vec<PairSum> = distances_bar
            .par_chunks_mut(n.max(1))
            .zip(forward.distances.par_chunks(n.max(1)))
            .enumerate()
            .map(|(row, (bar, distances))| objective.row(rows.source(row), distances, bar))
            .collect();
        let mut sum = PairSum::default();
        for row_sum in row_sums {
            sum += row_sum;
        }
        let gradient = forward.vjp(&distances_bar)?;
        Ok((sum, gradient))
    }
}

/// Checks that every coordinate is finite.
pub(crate) fn check_positions(positions: &[[f64; 3]]) -> Result<(), LossError> {
    match positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        Some(vertex) => Err(LossError::NonFinitePosition { vertex }),
        None => Ok(()),
    }
}

/// Euclidean distances `D_{R³}(X)_ab = |x_a − x_b|` between all pairs of points (faces unused).
///
/// Its VJP: each pair `(a, b)` adds `D̄_ab·u` to `x̄_a` and `−D̄_ab·u` to `x̄_b`, with the unit
/// vector `u = (x_a − x_b)/|x_a − x_b|`.
/// Where two points coincide the distance is not differentiable; the pair then contributes
/// zero, a valid subgradient of `|·|` at the origin.
#[derive(Debug, Clone, Copy, Default)]
pub struct EuclideanMetric;

impl Metric for EuclideanMetric {
    fn name(&self) -> &'static str {
        "euclidean"
    }

    fn fingerprint(&self) -> String {
        "euclidean v1".into()
    }

    fn forward<'a>(
        &'a self,
        positions: &'a [[f64; 3]],
        rows: &SourceRows,
    ) -> Result<MetricForward<'a>, LossError> {
        check_positions(positions)?;
        let n = positions.len();
        let mut distances = vec![0.0; rows.len(n) * n];
        distances.par_chunks_mut(n.max(1)).enumerate().for_each(|(row, out)| {
            let origin = positions[rows.source(row)];
            for (o, p) in out.iter_mut().zip(positions) {
                *o = distance(&origin, p);
            }
        });
        let tape = EuclideanTape { positions, rows: rows.clone() };
        Ok(MetricForward::new(distances, Box::new(tape)))
    }

    fn value_and_gradient(
        &self,
        positions: &[[f64; 3]],
        rows: &SourceRows,
        objective: &dyn RowObjective,
    ) -> Result<(PairSum, Vec<[f64; 3]>), LossError> {
        check_positions(positions)?;
        if let Some(pairs) = objective.as_pair_objective() {
            match &pairs.mask {
                Some(mask) => return Ok(euclidean_listed(positions, rows, pairs, mask)),
                None if pairs.target.is_symmetric() && *rows == SourceRows::All => {
                    return Ok(euclidean_upper(positions, pairs));
                }
                None => {}
            }
        }
        Ok(euclidean_rows(positions, rows, |_, source, distances, bar| {
            objective.row(source, distances, bar)
        }))
    }
}

struct EuclideanTape<'a> {
    positions: &'a [[f64; 3]],
    rows: SourceRows,
}

impl MetricTape for EuclideanTape<'_> {
    fn vjp(&self, distances_bar: &[f64]) -> Result<Vec<[f64; 3]>, LossError> {
        let n = self.positions.len();
        let rows = &self.rows;
        let (_, gradient) = euclidean_rows(self.positions, rows, |row, _, _, bar| {
            bar.copy_from_slice(&distances_bar[row * n..(row + 1) * n]);
            PairSum::default()
        });
        Ok(gradient)
    }
}

/// Rows processed by one rayon task of a Euclidean pass at least; the number of tasks is capped
/// so that their private gradient buffers stay small.
const MIN_ROWS_PER_TASK: usize = 16;
const MAX_TASKS: usize = 64;

/// Buffers of one task of a Euclidean pass: its gradient (three coordinate arrays) and row
/// scratch space.
struct RowTask {
    gradient: [Vec<f64>; 3],
    distances: Vec<f64>,
    bar: Vec<f64>,
    scratch: Vec<f64>,
    columns: Vec<u32>,
}

/// Runs `process(row, task)` for every row, the rows split into a fixed number of tasks (it
/// depends on the row count only) whose partial results are added in task order, so that the
/// result does not depend on the thread count or on scheduling.
fn row_tasks<F>(n: usize, num_rows: usize, process: F) -> (PairSum, Vec<[f64; 3]>)
where
    F: Fn(usize, &mut RowTask) -> PairSum + Sync,
{
    let rows_per_task = MIN_ROWS_PER_TASK.max(num_rows.div_ceil(MAX_TASKS));
    let num_tasks = num_rows.div_ceil(rows_per_task);
    let partials: Vec<(PairSum, [Vec<f64>; 3])> = (0..num_tasks)
        .into_par_iter()
        .map(|task| {
            let mut buffers = RowTask {
                gradient: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
                distances: vec![0.0; n],
                bar: vec![0.0; n],
                scratch: vec![0.0; n],
                columns: Vec::new(),
            };
            let mut sum = PairSum::default();
            for row in task * rows_per_task..((task + 1) * rows_per_task).min(num_rows) {
                sum += process(row, &mut buffers);
            }
            (sum, buffers.gradient)
        })
        .collect();
    let mut sum = PairSum::default();
    let mut gradient = vec![[0.0; 3]; n];
    for (partial_sum, partial_gradient) in partials {
        sum += partial_sum;
        for (c, partial) in partial_gradient.iter().enumerate() {
            for (g, &p) in gradient.iter_mut().zip(partial) {
                g[c] += p;
            }
        }
    }
    (sum, gradient)
}

/// `g_b −= s_b·(o − q_b)` for the columns of one row and `g_a += Σ_b s_b·(o − q_b)` for its
/// source, per coordinate: the pull-back of `s_b = D̄_ab / D_ab` (see [`EuclideanMetric`]).
/// `gradient`, `coordinates` and `s` start at the row's first column.
fn pull_back_row(
    gradient: &mut [Vec<f64>; 3],
    coordinates: [&[f64]; 3],
    source: usize,
    first_column: usize,
    s: &[f64],
) {
    let [gx, gy, gz] = gradient;
    for (g, q) in [gx, gy, gz].into_iter().zip(coordinates) {
        let o = q[source];
        let columns = &q[first_column..first_column + s.len()];
        g[first_column..first_column + s.len()]
            .iter_mut()
            .zip(s)
            .zip(columns)
            .for_each(|((g, &s), &q)| *g -= s * (o - q));
        g[source] += o * sum_lanes(s) - dot_lanes(s, columns);
    }
}

/// The fused Euclidean pass: for each row, compute the distances, let `row_bar(row, source,
/// distances, bar)` turn them into `∂/∂distance`, and pull that back to the positions at once.
/// Coordinates are laid out as three arrays so that the per-row loops vectorize.
fn euclidean_rows<F>(
    positions: &[[f64; 3]],
    rows: &SourceRows,
    row_bar: F,
) -> (PairSum, Vec<[f64; 3]>)
where
    F: Fn(usize, usize, &[f64], &mut [f64]) -> PairSum + Sync,
{
    let n = positions.len();
    let [x, y, z] = coordinates(positions);
    row_tasks(n, rows.len(n), |row, task| {
        let a = rows.source(row);
        let (ox, oy, oz) = (x[a], y[a], z[a]);
        let distances = &mut task.distances;
        distances.iter_mut().zip(&x).zip(&y).zip(&z).for_each(|(((d, &px), &py), &pz)| {
            *d = ((ox - px) * (ox - px) + (oy - py) * (oy - py) + (oz - pz) * (oz - pz)).sqrt();
        });
        let sum = row_bar(row, a, distances, &mut task.bar);
        // `bar` becomes s = D̄_ab / D_ab (0 for coincident points).
        task.bar
            .iter_mut()
            .zip(distances.iter())
            .for_each(|(b, &d)| *b = if d > 0.0 { *b / d } else { 0.0 });
        pull_back_row(&mut task.gradient, [&x, &y, &z], a, 0, &task.bar);
        sum
    })
}

/// [`euclidean_rows`] for an unmasked objective whose target is symmetric, over every row:
/// each unordered pair `(a, b)`, `a < b`, is evaluated once, from row `a`, and counted for both
/// orders (twice its error, twice its derivative, two pairs) — half the work of full rows.
fn euclidean_upper(
    positions: &[[f64; 3]],
    objective: &PairObjective<'_>,
) -> (PairSum, Vec<[f64; 3]>) {
    let n = positions.len();
    let [x, y, z] = coordinates(positions);
    row_tasks(n, n, |a, task| {
        let start = a + 1;
        let len = n - start;
        let (ox, oy, oz) = (x[a], y[a], z[a]);
        let distances = &mut task.distances[..len];
        let columns = x[start..].iter().zip(&y[start..]).zip(&z[start..]);
        distances.iter_mut().zip(columns).for_each(|(d, ((&px, &py), &pz))| {
            *d = ((ox - px) * (ox - px) + (oy - py) * (oy - py) + (oz - pz) * (oz - pz)).sqrt();
        });
        let target = &mut task.scratch[..len];
        objective.target.fill_row_from(a, start, target);
        let (bar, errors) = (&mut task.bar[..len], target);
        let form = objective.form;
        bar.iter_mut().zip(errors.iter_mut()).zip(distances.iter()).for_each(|((b, e), &d)| {
            let (error, derivative) = form.pair_error(*e, d);
            *e = error;
            *b = if d > 0.0 { 2.0 * derivative / d } else { 0.0 };
        });
        let sum = PairSum { value: 2.0 * sum_lanes(errors), pairs: 2 * len };
        pull_back_row(&mut task.gradient, [&x, &y, &z], a, start, bar);
        sum
    })
}

/// [`euclidean_rows`] for an objective with a local mask: only the included pairs of each row
/// are evaluated (a few percent of them), in column order.
fn euclidean_listed(
    positions: &[[f64; 3]],
    rows: &SourceRows,
    objective: &PairObjective<'_>,
    mask: &PreparedMask<'_>,
) -> (PairSum, Vec<[f64; 3]>) {
    let n = positions.len();
    row_tasks(n, rows.len(n), |row, task| {
        let a = rows.source(row);
        mask.fill_columns(a, &mut task.scratch, &mut task.columns);
        let origin = positions[a];
        let mut sum = PairSum::default();
        let mut source_gradient = [0.0; 3];
        let [gx, gy, gz] = &mut task.gradient;
        for &b in &task.columns {
            let b = b as usize;
            let offset = [0, 1, 2].map(|c| origin[c] - positions[b][c]);
            let d = (offset[0] * offset[0] + offset[1] * offset[1] + offset[2] * offset[2]).sqrt();
            let (error, derivative) = objective.form.pair_error(objective.target.get(a, b), d);
            sum.value += error;
            sum.pairs += 1;
            let s = if d > 0.0 { derivative / d } else { 0.0 };
            for (c, g) in [&mut *gx, &mut *gy, &mut *gz].into_iter().enumerate() {
                g[b] -= s * offset[c];
                source_gradient[c] += s * offset[c];
            }
        }
        for (c, g) in [gx, gy, gz].into_iter().enumerate() {
            g[a] += source_gradient[c];
        }
        sum
    })
}

/// Euclidean distances restricted to the pairs of a [`LocalMask`]: the *local Euclidean*
/// metric of the interpolation term (paper §3: "local Euclidean distances from each point to
/// points within a small neighborhood"). The mask comes from the target geodesic distances, so
/// one metric is built per target.
#[derive(Debug, Clone, Copy)]
pub struct LocalEuclideanMetric<'a> {
    mask: LocalMask<'a>,
}

impl<'a> LocalEuclideanMetric<'a> {
    /// The local metric of the pairs whose target geodesic distance is below
    /// `fraction · max(target)` (10 % by default: [`LocalMask::DEFAULT_FRACTION`]).
    pub fn new(geodesic_target: Target<'a>, fraction: f64) -> Result<Self, LossError> {
        Ok(Self { mask: LocalMask::new(geodesic_target, fraction)? })
    }

    /// The mask of measured pairs.
    pub fn mask(&self) -> &LocalMask<'a> {
        &self.mask
    }
}

impl Metric for LocalEuclideanMetric<'_> {
    fn name(&self) -> &'static str {
        "local-euclidean"
    }

    /// The distances are the Euclidean ones; the mask (which pairs) is the target's.
    fn fingerprint(&self) -> String {
        "euclidean v1".into()
    }

    fn pair_mask(&self) -> Option<&LocalMask<'_>> {
        Some(&self.mask)
    }

    /// All Euclidean distances of `rows`; the pairs outside the mask are present but carry no
    /// error in any objective built with [`Metric::pair_mask`].
    fn forward<'b>(
        &'b self,
        positions: &'b [[f64; 3]],
        rows: &SourceRows,
    ) -> Result<MetricForward<'b>, LossError> {
        EuclideanMetric.forward(positions, rows)
    }

    fn value_and_gradient(
        &self,
        positions: &[[f64; 3]],
        rows: &SourceRows,
        objective: &dyn RowObjective,
    ) -> Result<(PairSum, Vec<[f64; 3]>), LossError> {
        EuclideanMetric.value_and_gradient(positions, rows, objective)
    }
}
