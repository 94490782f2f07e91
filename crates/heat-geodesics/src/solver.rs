//! The reusable solver, the one-off function, and the forward/backward drivers that run the
//! per-panel pipeline over column panels in parallel.
//!
//! This is based on: Crane, Weischedel, Wardetzky, "Geodesics in Heat: A New Approach to
//! Computing Distance Based on Heat Flow" (ACM TOG 2013), Algorithm 1; the backward pass is the
//! reverse of each step (DESIGN.md §4).

use crate::HeatError;
use crate::faces::{
    FaceBars, LANES, Lane, accumulate_outer_product_on_pattern, normalized_gradient_divergence,
    normalized_gradient_divergence_vjp,
};
use crate::operators::Operators;
use crate::options::{DistanceMatrix, HeatGradient, HeatOptions, Sources};
use mesh_calculus::{EdgeTopology, edge_lengths, edge_lengths_vjp};
use rayon::prelude::*;
use std::sync::Arc;

/// Heat-method geodesic distances on one mesh connectivity, reused across geometries.
///
/// Built once per connectivity (edge topology, sparsity pattern, symbolic factorizations); each
/// call with new positions refactors numerically. In robust mode the intrinsic Delaunay flips
/// may change the operators' connectivity between geometries; the symbolic analysis is then
/// redone for the new pattern only.
#[derive(Debug)]
pub struct HeatGeodesicSolver {
    num_vertices: usize,
    faces: Vec<[u32; 3]>,
    topology: Arc<EdgeTopology>,
    options: HeatOptions,
    pool: Option<Arc<rayon::ThreadPool>>,
    /// Heat and Poisson panel buffers handed back by dropped [`HeatState`]s.
    recycled: Arc<RecycledPanels>,
    /// Operators of the last geometry (for [`HeatGeodesicSolver::solve`]) and their pattern.
    current: Option<Arc<Operators>>,
}

impl HeatGeodesicSolver {
    /// Checks the connectivity and options and indexes the edges.
    ///
    /// # Errors
    /// [`HeatError::EmptyMesh`], [`HeatError::NonManifold`] (out-of-range index, repeated
    /// vertex in a face, an edge with more than two faces), [`HeatError::UnreferencedVertex`],
    /// [`HeatError::InvalidOption`].
    pub fn new(
        num_vertices: usize,
        faces: &[[u32; 3]],
        options: HeatOptions,
    ) -> Result<Self, HeatError> {
        options.validate()?;
        if num_vertices == 0 || faces.is_empty() {
            return Err(HeatError::EmptyMesh { num_vertices, num_faces: faces.len() });
        }
        let topology = EdgeTopology::new(num_vertices, faces).map_err(HeatError::NonManifold)?;
        let mut referenced = vec![false; num_vertices];
        for &v in faces.iter().flatten() {
            referenced[v as usize] = true;
        }
        if let Some(vertex) = referenced.iter().position(|r| !r) {
            return Err(HeatError::UnreferencedVertex { vertex });
        }
        let pool = match options.threads {
            0 => None,
            threads => Some(Arc::new(
                rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| {
                    HeatError::InvalidOption { name: "threads", reason: e.to_string() }
                })?,
            )),
        };
        Ok(Self {
            num_vertices,
            faces: faces.to_vec(),
            topology: Arc::new(topology),
            options,
            pool,
            recycled: Arc::default(),
            current: None,
        })
    }

    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.num_vertices
    }

    /// The options.
    pub fn options(&self) -> &HeatOptions {
        &self.options
    }

    /// The input edges (the order of [`HeatGradient::edge_lengths`]).
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.topology.edges
    }

    /// Intrinsic flips done for the current geometry (0 in plain mode or before any call).
    pub fn num_flips(&self) -> usize {
        self.current.as_ref().and_then(|o| o.delaunay.as_ref()).map_or(0, |d| d.num_flips)
    }

    /// Heat time step `t` of the current geometry, if any.
    pub fn time_step(&self) -> Option<f64> {
        self.current.as_ref().map(|o| o.time)
    }

    /// Builds the operators of `positions` and factors them (reusing the symbolic analysis when
    /// the operators' pattern is unchanged), so that [`HeatGeodesicSolver::solve`] can follow.
    ///
    /// # Errors
    /// [`HeatError::PositionCountMismatch`], [`HeatError::NonFinitePosition`],
    /// [`HeatError::DegenerateFace`], [`HeatError::IntrinsicDelaunay`],
    /// [`HeatError::Factorization`].
    pub fn prefactor(&mut self, positions: &[[f64; 3]]) -> Result<(), HeatError> {
        let num_vertices = self.num_vertices();
        if positions.len() != num_vertices {
            return Err(HeatError::PositionCountMismatch {
                expected: num_vertices,
                found: positions.len(),
            });
        }
        if let Some(vertex) = positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(HeatError::NonFinitePosition { vertex });
        }
        let lengths = edge_lengths(positions, &self.topology.edges);
        // Reuse the previous factorizations' buffers when nobody else holds them, else start
        // fresh ones that share the symbolic analysis.
        let cache = self.current.take().map(|current| match Arc::try_unwrap(current) {
            Ok(operators) => operators.pattern,
            Err(shared) => shared.pattern.fresh(),
        });
        let operators = Operators::build(
            num_vertices,
            &self.topology,
            &self.faces,
            &lengths,
            &self.options,
            cache,
        )?;
        self.current = Some(Arc::new(operators));
        Ok(())
    }

    /// Distances from `sources` with the operators of the last [`HeatGeodesicSolver::prefactor`]
    /// (or `distances` / `forward`) call: two solves per panel of sources, no factorization.
    ///
    /// # Errors
    /// [`HeatError::NotPrefactored`] when no geometry is factored, and those of the sources.
    pub fn solve(&self, sources: &Sources) -> Result<DistanceMatrix, HeatError> {
        self.check_symmetrize(sources)?;
        let operators = self.current.as_ref().ok_or(HeatError::NotPrefactored)?;
        let sources = sources.resolve(operators.num_vertices)?;
        let (distances, _) =
            run_forward(operators, &self.options, self.pool.as_deref(), sources, None)?;
        Ok(distances)
    }

    /// Distances from `sources` on the mesh with these positions.
    pub fn distances(
        &mut self,
        positions: &[[f64; 3]],
        sources: &Sources,
    ) -> Result<DistanceMatrix, HeatError> {
        self.check_symmetrize(sources)?;
        self.prefactor(positions)?;
        self.solve(sources)
    }

    /// Distances and the state needed for their vector-Jacobian product.
    pub fn forward(
        &mut self,
        positions: &[[f64; 3]],
        sources: &Sources,
    ) -> Result<(DistanceMatrix, HeatState), HeatError> {
        self.check_symmetrize(sources)?;
        self.prefactor(positions)?;
        let operators = Arc::clone(self.current.as_ref().expect("prefactor succeeded"));
        let resolved = sources.resolve(operators.num_vertices)?;
        let kept = Some((self.recycled.take(), self.recycled.take()));
        let (distances, stored) =
            run_forward(&operators, &self.options, self.pool.as_deref(), resolved.clone(), kept)?;
        let (heat, poisson) = stored.expect("forward keeps the panels");
        let state = HeatState {
            operators,
            topology: Arc::clone(&self.topology),
            positions: positions.to_vec(),
            options: self.options.clone(),
            pool: self.pool.clone(),
            recycled: Arc::clone(&self.recycled),
            sources: resolved,
            heat,
            poisson,
        };
        Ok((distances, state))
    }

    fn check_symmetrize(&self, sources: &Sources) -> Result<(), HeatError> {
        if self.options.symmetrize && *sources != Sources::All {
            return Err(HeatError::SymmetrizeNeedsAllSources);
        }
        Ok(())
    }
}

/// One-off distances: builds a [`HeatGeodesicSolver`], factors, solves.
pub fn geodesic_distances(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    sources: &Sources,
    options: &HeatOptions,
) -> Result<DistanceMatrix, HeatError> {
    HeatGeodesicSolver::new(positions.len(), faces, options.clone())?.distances(positions, sources)
}

/// Everything the backward pass needs from one forward pass: the operators (shared with the
/// solver, which leaves them alone), and the heat `U` and Poisson `Φ` panels.
///
/// Memory: `2 · n · k` values for `k` sources (two `n × k` f64 arrays), plus the operators.
#[derive(Debug)]
pub struct HeatState {
    operators: Arc<Operators>,
    topology: Arc<EdgeTopology>,
    positions: Vec<[f64; 3]>,
    options: HeatOptions,
    pool: Option<Arc<rayon::ThreadPool>>,
    recycled: Arc<RecycledPanels>,
    sources: Vec<u32>,
    heat: Vec<Lane>,
    poisson: Vec<Lane>,
}

impl Drop for HeatState {
    fn drop(&mut self) {
        self.recycled.give(std::mem::take(&mut self.heat));
        self.recycled.give(std::mem::take(&mut self.poisson));
    }
}

/// Panel buffers of dropped [`HeatState`]s, reused by the next forward pass: all-pairs panels
/// are tens of megabytes, which the allocator maps fresh (and the kernel zeroes page by page)
/// on every allocation. Holds at most one state's pair.
#[derive(Default)]
struct RecycledPanels(std::sync::Mutex<Vec<Vec<Lane>>>);

impl RecycledPanels {
    /// Keeps at most two buffers.
    const CAPACITY: usize = 2;

    fn take(&self) -> Vec<Lane> {
        self.0.lock().map(|mut buffers| buffers.pop()).ok().flatten().unwrap_or_default()
    }

    fn give(&self, buffer: Vec<Lane>) {
        if buffer.capacity() == 0 {
            return;
        }
        if let Ok(mut buffers) = self.0.lock()
            && buffers.len() < Self::CAPACITY
        {
            buffers.push(buffer);
        }
    }
}

impl std::fmt::Debug for RecycledPanels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let held = self.0.lock().map_or(0, |buffers| buffers.len());
        f.debug_struct("RecycledPanels").field("buffers", &held).finish()
    }
}

/// Columns per panel and lane blocks per panel row for `k` sources.
fn panel_shape(options: &HeatOptions, num_sources: usize) -> (usize, usize) {
    let columns = options.chunk_columns.min(num_sources).max(1);
    (columns, columns.div_ceil(LANES))
}

fn install<R: Send>(pool: Option<&rayon::ThreadPool>, work: impl FnOnce() -> R + Send) -> R {
    match pool {
        Some(pool) => pool.install(work),
        None => work(),
    }
}

/// Lane block and lane of panel column `column`.
fn lane_of(column: usize) -> (usize, usize) {
    (column / LANES, column % LANES)
}

type StoredPanels = Option<(Vec<Lane>, Vec<Lane>)>;

/// Forward over all panels; with `keep` (two buffers to reuse, any contents), also returns the
/// `U` and `Φ` panels in them.
fn run_forward(
    operators: &Operators,
    options: &HeatOptions,
    pool: Option<&rayon::ThreadPool>,
    sources: Vec<u32>,
    keep: StoredPanels,
) -> Result<(DistanceMatrix, StoredPanels), HeatError> {
    let n = operators.num_vertices;
    let k = sources.len();
    let mut values = vec![0.0; n * k];
    if k == 0 {
        let empty = keep.map(|_| (Vec::new(), Vec::new()));
        return Ok((DistanceMatrix { sources, num_vertices: n, values }, empty));
    }
    let (columns, blocks) = panel_shape(options, k);
    let panel_len = n * blocks;
    let num_panels = k.div_ceil(columns);
    let run_panel = |panel: usize, heat: &mut [Lane], poisson: &mut [Lane], out: &mut [f64]| {
        let panel_sources = &sources[panel * columns..(panel * columns + columns).min(k)];
        forward_panel(operators, options.epsilon, blocks, panel_sources, heat, poisson, out)
    };
    let stored = install(pool, || -> Result<StoredPanels, HeatError> {
        if let Some((mut heat, mut poisson)) = keep {
            // Every panel is overwritten (heat zeroed then solved, Φ accumulated from zero).
            heat.resize(panel_len * num_panels, [0.0; LANES]);
            poisson.resize(panel_len * num_panels, [0.0; LANES]);
            heat.par_chunks_mut(panel_len)
                .zip(poisson.par_chunks_mut(panel_len))
                .zip(values.par_chunks_mut(columns * n))
                .enumerate()
                .try_for_each(|(p, ((h, q), out))| run_panel(p, h, q, out))?;
            Ok(Some((heat, poisson)))
        } else {
            values
                .par_chunks_mut(columns * n)
                .enumerate()
                .with_min_len(num_panels.div_ceil(rayon::current_num_threads()))
                .try_for_each_init(
                    || (vec![[0.0; LANES]; panel_len], vec![[0.0; LANES]; panel_len]),
                    |(h, q), (p, out)| run_panel(p, h, q, out),
                )?;
            Ok(None)
        }
    })?;
    if options.symmetrize {
        symmetrize_in_place(&mut values, n);
    }
    Ok((DistanceMatrix { sources, num_vertices: n, values }, stored))
}

/// The heat method for the sources of one panel; `out` receives their distance rows.
fn forward_panel(
    operators: &Operators,
    epsilon: f64,
    blocks: usize,
    sources: &[u32],
    heat: &mut [Lane],
    poisson: &mut [Lane],
    out: &mut [f64],
) -> Result<(), HeatError> {
    let n = operators.num_vertices;
    let width = blocks * LANES;
    // Panels hold vertex v in row inverse[v], the factorizations' own order.
    let inverse = &operators.pattern.inverse;
    // === Solve heat: U = H⁻¹ E, E = the sources' columns of the identity.
    heat.fill([0.0; LANES]);
    for (column, &s) in sources.iter().enumerate() {
        let (b, l) = lane_of(column);
        heat[inverse[s as usize] * blocks + b][l] = 1.0;
    }
    operators.pattern.heat.solve_permuted_in_place(heat.as_flattened_mut(), width);
    // === Normalize the gradient and take the divergence: B = −Gᵀ W Y.
    normalized_gradient_divergence(operators.face_data(), epsilon, blocks, heat, poisson);
    // === Integrate: Φ = P⁻¹ B.
    operators.pattern.poisson.solve_permuted_in_place(poisson.as_flattened_mut(), width);
    // === Shift: D_{:,s} = Φ_{:,s} − Φ_{s,s}, one panel row (vertex) at a time.
    let at_source: Vec<f64> = (sources.iter().enumerate())
        .map(|(column, &s)| {
            let (b, l) = lane_of(column);
            poisson[inverse[s as usize] * blocks + b][l]
        })
        .collect();
    for (v, &row) in inverse.iter().enumerate() {
        let panel_row = &poisson[row * blocks..(row + 1) * blocks];
        for (column, &shift) in at_source.iter().enumerate() {
            let (b, l) = lane_of(column);
            out[column * n + v] = panel_row[b][l] - shift;
        }
    }
    for (column, &s) in sources.iter().enumerate() {
        let row = &out[column * n..(column + 1) * n];
        if let Some(v) = row.iter().position(|d| !d.is_finite()) {
            return Err(HeatError::NonFiniteResult {
                quantity: "distance",
                row: s as usize,
                column: v,
            });
        }
    }
    Ok(())
}

/// `D ← (D + Dᵀ)/2` for a square row-major matrix.
fn symmetrize_in_place(values: &mut [f64], n: usize) {
    for i in 0..n {
        for j in i + 1..n {
            let mean = 0.5 * (values[i * n + j] + values[j * n + i]);
            values[i * n + j] = mean;
            values[j * n + i] = mean;
        }
    }
}

/// Per-worker sums of the backward pass.
struct BackwardSums {
    poisson_bar: Vec<f64>,
    heat_bar: Vec<f64>,
    faces: FaceBars,
}

impl HeatState {
    /// The sources of the forward pass (rows of the distances).
    pub fn sources(&self) -> &[u32] {
        &self.sources
    }

    /// Vector-Jacobian product: given `distances_bar = ∂L/∂D` (same row-major layout as
    /// [`DistanceMatrix::values`]), returns `∂L/∂positions` and `∂L/∂(input edge lengths)`.
    /// Exact for what the forward computed, including the dependence of `t` on the positions in
    /// `TimeStep::Coefficient` mode and the intrinsic flips (piecewise: the flip sequence is
    /// held fixed).
    ///
    /// # Errors
    /// [`HeatError::GradientShapeMismatch`], [`HeatError::NonFiniteGradient`],
    /// [`HeatError::NonFiniteResult`].
    pub fn vjp(&self, distances_bar: &[f64]) -> Result<HeatGradient, HeatError> {
        let operators = &*self.operators;
        let n = operators.num_vertices;
        let k = self.sources.len();
        if distances_bar.len() != n * k {
            return Err(HeatError::GradientShapeMismatch {
                expected: n * k,
                found: distances_bar.len(),
            });
        }
        if let Some(index) = distances_bar.iter().position(|v| !v.is_finite()) {
            return Err(HeatError::NonFiniteGradient { index });
        }
        let num_slots = operators.stiffness.len();
        let num_faces = operators.areas.len();
        let sums = if k == 0 {
            BackwardSums {
                poisson_bar: vec![0.0; num_slots],
                heat_bar: vec![0.0; num_slots],
                faces: FaceBars::zeros(num_faces),
            }
        } else {
            // === Symmetrization: D̄ ← (D̄ + D̄ᵀ)/2.
            let symmetric;
            let distances_bar = if self.options.symmetrize {
                let mut copy = distances_bar.to_vec();
                symmetrize_in_place(&mut copy, n);
                symmetric = copy;
                &symmetric[..]
            } else {
                distances_bar
            };
            let (columns, blocks) = panel_shape(&self.options, k);
            let panel_len = n * blocks;
            let num_panels = k.div_ceil(columns);
            let zeros = || BackwardSums {
                poisson_bar: vec![0.0; num_slots],
                heat_bar: vec![0.0; num_slots],
                faces: FaceBars::zeros(num_faces),
            };
            install(self.pool.as_deref(), || {
                distances_bar
                    .par_chunks(columns * n)
                    .zip(self.heat.par_chunks(panel_len))
                    .zip(self.poisson.par_chunks(panel_len))
                    .enumerate()
                    // One accumulator per worker, not per work-stealing split: each holds
                    // 2·nnz + 7·#F sums and two panels.
                    .with_min_len(num_panels.div_ceil(rayon::current_num_threads()))
                    .fold(
                        || (zeros(), vec![[0.0; LANES]; panel_len], vec![[0.0; LANES]; panel_len]),
                        |(mut sums, mut first, mut second), (p, ((bar, heat), poisson))| {
                            let sources =
                                &self.sources[p * columns..(p * columns + columns).min(k)];
                            self.backward_panel(
                                blocks,
                                sources,
                                bar,
                                heat,
                                poisson,
                                &mut first,
                                &mut second,
                                &mut sums,
                            );
                            (sums, first, second)
                        },
                    )
                    .map(|(sums, _, _)| sums)
                    .reduce(zeros, |mut a, b| {
                        a.poisson_bar.iter_mut().zip(&b.poisson_bar).for_each(|(x, y)| *x += y);
                        a.heat_bar.iter_mut().zip(&b.heat_bar).for_each(|(x, y)| *x += y);
                        a.faces.add(&b.faces);
                        a
                    })
            })
        };
        // === Geometry: matrix and face bars → edge lengths → positions.
        let face_bars = sums.faces.unordered(&operators.pattern.panel_face_order);
        let edge_lengths_bar =
            operators.vjp(&self.options, &sums.poisson_bar, &sums.heat_bar, &face_bars);
        if let Some(e) = edge_lengths_bar.iter().position(|v| !v.is_finite()) {
            return Err(HeatError::NonFiniteResult {
                quantity: "edge length gradient",
                row: e,
                column: 0,
            });
        }
        let positions = edge_lengths_vjp(&self.positions, &self.topology.edges, &edge_lengths_bar);
        if let Some(v) = positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(HeatError::NonFiniteResult {
                quantity: "position gradient",
                row: v,
                column: 0,
            });
        }
        Ok(HeatGradient { positions, edge_lengths: edge_lengths_bar })
    }

    /// Reverse of [`forward_panel`] for one panel, accumulating into `sums`.
    #[allow(clippy::too_many_arguments)]
    fn backward_panel(
        &self,
        blocks: usize,
        sources: &[u32],
        distances_bar: &[f64],
        heat: &[Lane],
        poisson: &[Lane],
        first: &mut [Lane],
        second: &mut [Lane],
        sums: &mut BackwardSums,
    ) {
        let operators = &*self.operators;
        let n = operators.num_vertices;
        let width = blocks * LANES;
        // Panels hold vertex v in row inverse[v], the factorizations' own order.
        let inverse = &operators.pattern.inverse;
        // === Shift: Φ̄ = D̄, then Φ̄_{s,s} −= Σ_v D̄_{v,s}.
        first.fill([0.0; LANES]);
        for (v, &row) in inverse.iter().enumerate() {
            let panel_row = &mut first[row * blocks..(row + 1) * blocks];
            for column in 0..sources.len() {
                let (b, l) = lane_of(column);
                panel_row[b][l] = distances_bar[column * n + v];
            }
        }
        for (column, &s) in sources.iter().enumerate() {
            let (b, l) = lane_of(column);
            let row = &distances_bar[column * n..(column + 1) * n];
            first[inverse[s as usize] * blocks + b][l] -= row.iter().sum::<f64>();
        }
        // === Integrate: B̄ = P⁻¹ Φ̄ (P symmetric), P̄ = −B̄ Φᵀ on P's pattern.
        operators.pattern.poisson.solve_permuted_in_place(first.as_flattened_mut(), width);
        accumulate_outer_product_on_pattern(
            &operators.pattern.panel_col_offsets,
            &operators.pattern.panel_rows,
            &operators.pattern.panel_slots,
            blocks,
            first,
            poisson,
            &mut sums.poisson_bar,
        );
        // === Divergence and normalization: Ū = Gᵀ Γ̄, plus the face bars.
        second.fill([0.0; LANES]);
        normalized_gradient_divergence_vjp(
            operators.face_data(),
            self.options.epsilon,
            blocks,
            heat,
            first,
            second,
            &mut sums.faces,
        );
        // === Heat: Z = H⁻¹ Ū, H̄ = −Z Uᵀ on H's pattern.
        operators.pattern.heat.solve_permuted_in_place(second.as_flattened_mut(), width);
        accumulate_outer_product_on_pattern(
            &operators.pattern.panel_col_offsets,
            &operators.pattern.panel_rows,
            &operators.pattern.panel_slots,
            blocks,
            second,
            heat,
            &mut sums.heat_bar,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An octahedron with vertex `v` pushed out by `1 + 0.1·v·scale` (not symmetric).
    fn octahedron(scale: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let directions =
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut positions: Vec<[f64; 3]> = directions
            .iter()
            .chain(&[[0.0, 0.0, -1.0]])
            .enumerate()
            .map(|(v, d)| d.map(|c| c * (1.0 + 0.1 * v as f64 * scale)))
            .collect();
        positions[4][0] += 0.05 * scale;
        let faces = vec![
            [0, 1, 4],
            [1, 2, 4],
            [2, 3, 4],
            [3, 0, 4],
            [1, 0, 5],
            [2, 1, 5],
            [3, 2, 5],
            [0, 3, 5],
        ];
        (positions, faces)
    }

    /// Forward + VJP with `solver`, bits of the distances and the position gradient.
    fn run(
        solver: &mut HeatGeodesicSolver,
        positions: &[[f64; 3]],
        sources: &Sources,
    ) -> (Vec<u64>, Vec<u64>) {
        let (distances, state) = solver.forward(positions, sources).unwrap();
        let bar: Vec<f64> = (0..distances.values.len()).map(|i| 0.3 + (i % 5) as f64).collect();
        let gradient = state.vjp(&bar).unwrap();
        let bits = |values: &mut dyn Iterator<Item = f64>| values.map(f64::to_bits).collect();
        (
            bits(&mut distances.values.iter().copied()),
            bits(&mut gradient.positions.iter().flatten().copied()),
        )
    }

    #[test]
    fn recycled_panels_give_the_same_bits_as_fresh_ones() {
        let (first, faces) = octahedron(1.0);
        let (second, _) = octahedron(2.0);
        let options = HeatOptions { chunk_columns: 3, ..Default::default() };
        let mut reused = HeatGeodesicSolver::new(6, &faces, options.clone()).unwrap();
        let calls = [
            (&first, Sources::All),
            (&second, Sources::Vertices(vec![4, 1])),
            (&second, Sources::All),
            (&first, Sources::Vertices(vec![0, 1, 2, 3, 5])),
        ];
        for (positions, sources) in calls {
            let mut fresh = HeatGeodesicSolver::new(6, &faces, options.clone()).unwrap();
            let expected = run(&mut fresh, positions, &sources);
            assert_eq!(run(&mut reused, positions, &sources), expected, "{sources:?}");
            // A state still alive while the next forward runs takes no recycled buffer.
            let (_, held) = reused.forward(positions, &sources).unwrap();
            assert_eq!(run(&mut reused, positions, &sources), expected, "{sources:?}, held");
            drop(held);
        }
    }
}
