//! The reusable solver, the one-off function, and the forward/backward drivers that run the
//! per-panel pipeline over column panels in parallel.
//!
//! This is based on: Crane, Weischedel, Wardetzky, "Geodesics in Heat: A New Approach to
//! Computing Distance Based on Heat Flow" (ACM TOG 2013), Algorithm 1; the backward pass is the
//! reverse of each step (DESIGN.md §4).

use crate::HeatError;
use crate::connectivity::{boundary_vertices, check_orientation, vertex_components};
use crate::faces::{
    FaceBars, LANES, Lane, LaneBuffer, accumulate_outer_product_on_pattern,
    normalized_gradient_divergence, normalized_gradient_divergence_vjp,
};
use crate::memory::try_zeroed_values;
use crate::operators::Operators;
use crate::options::{Boundary, DistanceMatrix, HeatGradient, HeatOptions, Sources, Triangulation};
use crate::positions::Positions;
use crate::sources::{Columns, Corner, Shift, SurfacePoint, column_shifts, shift_of};
use mesh_calculus::{
    EdgeTopology, IntrinsicDelaunay, corner_lengths_from_edges, edge_lengths, edge_lengths_vjp,
    validate_corner_lengths,
};
use rayon::prelude::*;
use std::sync::Arc;

/// Heat-method geodesic distances on one mesh connectivity, reused across geometries.
///
/// Built once per connectivity (edge topology, sparsity pattern, symbolic factorizations); each
/// call with new positions refactors numerically. In robust mode the intrinsic Delaunay flips
/// may change the operators' connectivity between geometries; the symbolic analysis is then
/// redone for the new pattern only. With [`Triangulation::Fixed`] the solver keeps the flips of
/// a reference geometry and replays them on later ones
/// ([`HeatGeodesicSolver::set_reference_geometry`],
/// [`HeatGeodesicSolver::num_retriangulations`]).
#[derive(Debug)]
pub struct HeatGeodesicSolver {
    num_vertices: usize,
    faces: Vec<[u32; 3]>,
    topology: Arc<EdgeTopology>,
    /// Component of each vertex, when the mesh has more than one.
    components: Option<Arc<[u32]>>,
    /// Whether each vertex is on the boundary, for [`Boundary::Averaged`] on a mesh with
    /// boundary.
    boundary: Option<Arc<[bool]>>,
    options: HeatOptions,
    pool: Option<Arc<rayon::ThreadPool>>,
    /// Panel buffers handed back by dropped [`HeatState`]s.
    recycled: Arc<RecycledPanels>,
    /// Operators of the last geometry (for [`HeatGeodesicSolver::solve`]) and their pattern.
    current: Option<Arc<Operators>>,
    /// [`Triangulation::Fixed`]: the triangulation flipped from the reference geometry, whose
    /// flips are replayed on later geometries.
    reference: Option<IntrinsicDelaunay>,
    /// [`Triangulation::Fixed`]: how many geometries were flipped afresh because a replay of
    /// the reference was invalid.
    retriangulations: usize,
}

impl HeatGeodesicSolver {
    /// Checks the connectivity and options, indexes the edges and finds the connected
    /// components (and, for [`Boundary::Averaged`], the boundary vertices), in `O(#F log #F)`.
    ///
    /// Accepted: any number of components (distances between them are `+∞`), boundaries, and
    /// non-manifold (bowtie) vertices, where several fans of faces share a vertex: the
    /// operators are defined there, and heat and distance pass through the shared vertex as a
    /// path on the surface does.
    ///
    /// # Errors
    /// [`HeatError::EmptyMesh`], [`HeatError::NonManifold`] (out-of-range index, repeated
    /// vertex in a face, an edge with more than two faces),
    /// [`HeatError::InconsistentOrientation`] (in plain and robust mode alike),
    /// [`HeatError::UnreferencedVertex`], [`HeatError::InvalidOption`].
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
        check_orientation(faces, &topology)?;
        let mut referenced = vec![false; num_vertices];
        for &v in faces.iter().flatten() {
            referenced[v as usize] = true;
        }
        if let Some(vertex) = referenced.iter().position(|r| !r) {
            return Err(HeatError::UnreferencedVertex { vertex });
        }
        let components = vertex_components(num_vertices, faces).map(Arc::from);
        let boundary = match options.boundary {
            Boundary::Neumann => None,
            Boundary::Averaged => boundary_vertices(num_vertices, &topology).map(Arc::from),
        };
        Self::with_parts(num_vertices, faces.to_vec(), topology, components, boundary, options)
    }

    /// A solver on a triangle soup that [`HeatGeodesicSolver::new`] refuses: the union of the
    /// local triangulations of a point cloud ([`crate::PointCloudHeatSolver`]), whose edges
    /// may have any number of faces, whose triangles may repeat and which has no orientation.
    /// Every vertex must be in a face. `topology` must index the soup's edges (`edges`,
    /// `face_edges`); its `edge_faces` is not read, since plain mode with
    /// [`Boundary::Neumann`] (which the options must be) needs nothing but edge lengths and
    /// face edges.
    pub(crate) fn from_triangle_soup(
        num_vertices: usize,
        faces: Vec<[u32; 3]>,
        topology: EdgeTopology,
        options: HeatOptions,
    ) -> Result<Self, HeatError> {
        debug_assert!(!options.robust && options.boundary == Boundary::Neumann, "{options:?}");
        debug_assert_eq!(topology.face_edges.len(), faces.len(), "the topology is the soup's");
        options.validate()?;
        let components = vertex_components(num_vertices, &faces).map(Arc::from);
        Self::with_parts(num_vertices, faces, topology, components, None, options)
    }

    /// The solver of checked parts, with its worker pool and nothing factored yet.
    fn with_parts(
        num_vertices: usize,
        faces: Vec<[u32; 3]>,
        topology: EdgeTopology,
        components: Option<Arc<[u32]>>,
        boundary: Option<Arc<[bool]>>,
        options: HeatOptions,
    ) -> Result<Self, HeatError> {
        let pool = worker_pool(options.threads)?;
        Ok(Self {
            num_vertices,
            faces,
            topology: Arc::new(topology),
            components,
            boundary,
            options,
            pool,
            recycled: Arc::default(),
            current: None,
            reference: None,
            retriangulations: 0,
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

    /// How many times [`Triangulation::Fixed`] found a replayed triangulation invalid (a flip's
    /// quad no longer convex, or a triangle thinner than [`mesh_calculus::REPLAY_MARGIN`]) and
    /// flipped the geometry afresh, making it the new reference. The distances may jump at each
    /// of those geometries, as they do at a flip change of [`Triangulation::Delaunay`]; between
    /// them they are smooth. The first reference does not count. Always 0 in the other modes.
    pub fn num_retriangulations(&self) -> usize {
        self.retriangulations
    }

    /// Makes `positions` the reference geometry of [`Triangulation::Fixed`]: its intrinsic
    /// Delaunay flips are computed now and replayed on every later geometry (while the replay
    /// is valid), in place of those of the first geometry factored. Nothing is factored; the
    /// current geometry, if any, keeps its operators. Re-anchoring like this (once per epoch,
    /// or per outer iteration of a shape completion) keeps the replayed triangulation close to
    /// Delaunay while the distances stay smooth within each stretch.
    ///
    /// # Errors
    /// [`HeatError::InvalidOption`] (`triangulation`) unless the options are robust with
    /// [`Triangulation::Fixed`]; [`HeatError::PositionsShape`] (an array that is not `n × 3`),
    /// [`HeatError::PositionCountMismatch`], [`HeatError::NonFinitePosition`],
    /// [`HeatError::DegenerateFace`], [`HeatError::IntrinsicDelaunay`].
    pub fn set_reference_geometry<P: Positions + ?Sized>(
        &mut self,
        positions: &P,
    ) -> Result<(), HeatError> {
        if !self.replays_flips() {
            return Err(HeatError::InvalidOption {
                name: "triangulation",
                reason: "a reference geometry needs robust mode with Triangulation::Fixed".into(),
            });
        }
        let positions = positions.to_f64_positions()?;
        self.check_positions(&positions)?;
        let lengths = edge_lengths(&positions, &self.topology.edges);
        let input = corner_lengths_from_edges(&self.topology.face_edges, &lengths);
        validate_corner_lengths(&input).map_err(HeatError::from_input)?;
        let delaunay = IntrinsicDelaunay::new(&self.topology, &self.faces, &lengths)
            .map_err(HeatError::IntrinsicDelaunay)?;
        self.reference = Some(delaunay);
        Ok(())
    }

    /// Whether the options replay a reference's flips ([`Triangulation::Fixed`] in robust
    /// mode).
    fn replays_flips(&self) -> bool {
        self.options.robust && self.options.triangulation == Triangulation::Fixed
    }

    /// Heat time step `t` of the current geometry, if any.
    pub fn time_step(&self) -> Option<f64> {
        self.current.as_ref().map(|o| o.time)
    }

    /// Builds the operators of `positions` and factors them (reusing the symbolic analysis when
    /// the operators' pattern is unchanged), so that [`HeatGeodesicSolver::solve`],
    /// [`HeatGeodesicSolver::distance_from`] and the other queries can follow, as many times
    /// as wanted, without another factorization.
    ///
    /// `positions` are `f64` or `f32` triples (or nalgebra values, see [`Positions`]).
    ///
    /// # Errors
    /// [`HeatError::PositionsShape`] (an array that is not `n × 3`),
    /// [`HeatError::PositionCountMismatch`], [`HeatError::NonFinitePosition`],
    /// [`HeatError::DegenerateFace`], [`HeatError::IntrinsicDelaunay`],
    /// [`HeatError::Factorization`].
    pub fn prefactor<P: Positions + ?Sized>(&mut self, positions: &P) -> Result<(), HeatError> {
        self.prefactor_f64(&positions.to_f64_positions()?)
    }

    fn check_positions(&self, positions: &[[f64; 3]]) -> Result<(), HeatError> {
        if positions.len() != self.num_vertices {
            return Err(HeatError::PositionCountMismatch {
                expected: self.num_vertices,
                found: positions.len(),
            });
        }
        if let Some(vertex) = positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(HeatError::NonFinitePosition { vertex });
        }
        Ok(())
    }

    fn prefactor_f64(&mut self, positions: &[[f64; 3]]) -> Result<(), HeatError> {
        let num_vertices = self.num_vertices();
        self.check_positions(positions)?;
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
            self.boundary.as_deref(),
            cache,
            if self.replays_flips() { self.reference.as_ref() } else { None },
        )?;
        if self.replays_flips() && !operators.replayed {
            // Flipped afresh: the first reference, or a re-triangulation where the replay of
            // the reference was invalid. Either way this geometry is the reference now.
            if self.reference.is_some() {
                self.retriangulations += 1;
            }
            self.reference = operators.delaunay.clone();
        }
        self.current = Some(Arc::new(operators));
        Ok(())
    }

    /// Distances from `sources` with the operators of the last [`HeatGeodesicSolver::prefactor`]
    /// (or `distances` / `forward`) call: two solves per panel of sources, no factorization.
    ///
    /// # Errors
    /// [`HeatError::NotPrefactored`] when no geometry is factored, those of the sources, and
    /// [`HeatError::OutOfMemory`] when the distances cannot be allocated.
    pub fn solve(&self, sources: &Sources) -> Result<DistanceMatrix, HeatError> {
        self.check_symmetrize(sources)?;
        let operators = self.current.as_ref().ok_or(HeatError::NotPrefactored)?;
        let columns = Columns::from_sources(sources, operators.num_vertices)?;
        let values = self.solve_columns(operators, &columns)?;
        Ok(DistanceMatrix {
            sources: columns.into_vertices(),
            num_vertices: operators.num_vertices,
            values,
        })
    }

    /// The distance from `vertex` to every vertex, with the operators of the last
    /// [`HeatGeodesicSolver::prefactor`] call: `Φ − Φ_vertex` (clamped at `0`, `+∞` in other
    /// components), the row of [`HeatGeodesicSolver::solve`] for `Sources::Vertices(vec![vertex])`.
    ///
    /// # Errors
    /// As [`HeatGeodesicSolver::solve`] ([`HeatError::SymmetrizeNeedsAllSources`] with
    /// `symmetrize`).
    pub fn distance_from(&self, vertex: u32) -> Result<Vec<f64>, HeatError> {
        Ok(self.solve(&Sources::Vertices(vec![vertex]))?.values)
    }

    /// The distance from the nearest of `points` to every vertex, with the operators of the
    /// last [`HeatGeodesicSolver::prefactor`] call; one point gives the distance from that
    /// point. One heat solve with every point's heat in one right-hand side, then one Poisson
    /// solve, shifted as geometry-central does (see [`HeatGeodesicSolver::solve_points`]).
    ///
    /// # Errors
    /// [`HeatError::EmptySourceSet`] for no points, those of
    /// [`HeatGeodesicSolver::solve_points`].
    pub fn distance_from_points(&self, points: &[SurfacePoint]) -> Result<Vec<f64>, HeatError> {
        self.solve_points(&[points])
    }

    /// Distances from sets of points on the surface, one row per set (row-major,
    /// `sets.len() × n`): row `r` is the distance to the nearest point of `sets[r]`, with the
    /// operators of the last [`HeatGeodesicSolver::prefactor`] call.
    ///
    /// Each row is one heat solve whose right-hand side holds every point of the set (a vertex
    /// puts `1` on itself, a face point its barycentric weights on the face's corners), then a
    /// Poisson solve for `Φ`, shifted by the constant `c = Σ_j w_j (Φ_{u_j} − d_j) / Σ_j w_j`
    /// over the sets' corners `j` (vertex `u_j`, weight `w_j`, `d_j` the distance in the face
    /// from the point to `u_j`, `0` for a vertex point), as geometry-central's
    /// `HeatMethodDistanceSolver::computeDistance` does. So a single vertex gives `Φ − Φ_s`, a
    /// single face point matches the exact distances to its face's corners on average, and
    /// for several points the mean of `Φ` over them (less their `d_j`) becomes `0`: a point
    /// whose value falls below that mean is clamped at `0` with its neighbourhood, one above
    /// it keeps a small positive value. On a mesh with several components, each component a
    /// set touches gets its own `c` from its own points, and the others are `+∞`.
    ///
    /// # Errors
    /// [`HeatError::NotPrefactored`], [`HeatError::SymmetrizeNeedsAllSources`] with
    /// `symmetrize`, [`HeatError::EmptySourceSet`], [`HeatError::SourceOutOfRange`],
    /// [`HeatError::SourceFaceOutOfRange`], [`HeatError::NonFiniteBarycentric`],
    /// [`HeatError::NegativeBarycentric`], [`HeatError::BarycentricSum`],
    /// [`HeatError::OutOfMemory`].
    pub fn solve_points<S: AsRef<[SurfacePoint]>>(
        &self,
        sets: &[S],
    ) -> Result<Vec<f64>, HeatError> {
        self.check_points()?;
        let mut columns = Columns::from_point_sets(sets, self.num_vertices, &self.faces)?;
        let operators = self.current.as_ref().ok_or(HeatError::NotPrefactored)?;
        columns.measure(&self.topology.face_edges, &operators.input_edge_lengths);
        self.solve_columns(operators, &columns)
    }

    fn solve_columns(
        &self,
        operators: &Operators,
        columns: &Columns,
    ) -> Result<Vec<f64>, HeatError> {
        let order = processing_order(&operators.pattern.inverse, columns);
        let pool = self.pool.as_deref();
        let components = self.components.as_deref();
        let (values, _, _) =
            run_forward(operators, &self.options, pool, components, columns, &order, None)?;
        Ok(values)
    }

    /// Distances from `sources` on the mesh with these positions: non-negative, and
    /// `f64::INFINITY` between components ([`DistanceMatrix`]).
    pub fn distances<P: Positions + ?Sized>(
        &mut self,
        positions: &P,
        sources: &Sources,
    ) -> Result<DistanceMatrix, HeatError> {
        self.check_symmetrize(sources)?;
        self.prefactor(positions)?;
        self.solve(sources)
    }

    /// Distances (as [`HeatGeodesicSolver::distances`]) and the state needed for their
    /// vector-Jacobian product.
    pub fn forward<P: Positions + ?Sized>(
        &mut self,
        positions: &P,
        sources: &Sources,
    ) -> Result<(DistanceMatrix, HeatState), HeatError> {
        self.check_symmetrize(sources)?;
        let columns = Columns::from_sources(sources, self.num_vertices)?;
        let (values, state) = self.forward_columns(&positions.to_f64_positions()?, columns)?;
        let distances = DistanceMatrix {
            sources: state.columns.vertices().to_vec(),
            num_vertices: self.num_vertices,
            values,
        };
        Ok((distances, state))
    }

    /// Distances from sets of points (as [`HeatGeodesicSolver::solve_points`], row-major
    /// `sets.len() × n`) on the mesh with these positions, and the state for their
    /// vector-Jacobian product. The product includes the dependence of the shift on the
    /// positions (through the in-face distances `d_j`); the points' barycentric coordinates
    /// are constants.
    ///
    /// # Errors
    /// Those of [`HeatGeodesicSolver::prefactor`] and [`HeatGeodesicSolver::solve_points`].
    pub fn forward_points<P: Positions + ?Sized, S: AsRef<[SurfacePoint]>>(
        &mut self,
        positions: &P,
        sets: &[S],
    ) -> Result<(Vec<f64>, HeatState), HeatError> {
        self.check_points()?;
        let columns = Columns::from_point_sets(sets, self.num_vertices, &self.faces)?;
        self.forward_columns(&positions.to_f64_positions()?, columns)
    }

    fn forward_columns(
        &mut self,
        positions: &[[f64; 3]],
        mut columns: Columns,
    ) -> Result<(Vec<f64>, HeatState), HeatError> {
        self.prefactor_f64(positions)?;
        let operators = Arc::clone(self.current.as_ref().expect("prefactor succeeded"));
        columns.measure(&self.topology.face_edges, &operators.input_edge_lengths);
        let order = processing_order(&operators.pattern.inverse, &columns);
        let kept = Panels {
            heat: self.recycled.take(),
            dirichlet: if operators.pattern.dirichlet.is_some() {
                self.recycled.take()
            } else {
                LaneBuffer::default()
            },
            poisson: self.recycled.take(),
        };
        let pool = self.pool.as_deref();
        let components = self.components.as_deref();
        let (values, stored, clamped) =
            run_forward(&operators, &self.options, pool, components, &columns, &order, Some(kept))?;
        let Panels { heat, dirichlet, poisson } = stored.expect("forward keeps the panels");
        let state = HeatState {
            operators,
            topology: Arc::clone(&self.topology),
            components: self.components.clone(),
            positions: positions.to_vec(),
            options: self.options.clone(),
            pool: self.pool.clone(),
            recycled: Arc::clone(&self.recycled),
            columns,
            order,
            clamped,
            heat,
            dirichlet,
            poisson,
        };
        Ok((values, state))
    }

    fn check_symmetrize(&self, sources: &Sources) -> Result<(), HeatError> {
        if self.options.symmetrize && *sources != Sources::All {
            return Err(HeatError::SymmetrizeNeedsAllSources);
        }
        Ok(())
    }

    /// Point sources give no square matrix to symmetrize.
    fn check_points(&self) -> Result<(), HeatError> {
        if self.options.symmetrize {
            return Err(HeatError::SymmetrizeNeedsAllSources);
        }
        Ok(())
    }
}

/// The pool of `threads` workers for the column panels; `None` (rayon's global pool) for `0`.
fn worker_pool(threads: usize) -> Result<Option<Arc<rayon::ThreadPool>>, HeatError> {
    match threads {
        0 => Ok(None),
        threads => rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map(|pool| Some(Arc::new(pool)))
            .map_err(|e| HeatError::InvalidOption { name: "threads", reason: e.to_string() }),
    }
}

/// One-off distances: builds a [`HeatGeodesicSolver`], factors, solves. The distances are
/// non-negative, and `f64::INFINITY` between vertices of different components
/// ([`DistanceMatrix`]). For many source sets on one geometry, build the solver once and
/// call [`HeatGeodesicSolver::prefactor`] then [`HeatGeodesicSolver::solve`].
pub fn geodesic_distances<P: Positions + ?Sized>(
    positions: &P,
    faces: &[[u32; 3]],
    sources: &Sources,
    options: &HeatOptions,
) -> Result<DistanceMatrix, HeatError> {
    let positions = positions.to_f64_positions()?;
    HeatGeodesicSolver::new(positions.len(), faces, options.clone())?
        .distances(&*positions, sources)
}

/// One-off distance from `vertex` to every vertex of the mesh (`n` values; `0` at `vertex`,
/// `+∞` in other components): builds a [`HeatGeodesicSolver`], factors, solves one source.
/// For many queries on one geometry, use [`HeatGeodesicSolver::prefactor`] and then
/// [`HeatGeodesicSolver::distance_from`].
///
/// # Errors
/// Those of [`HeatGeodesicSolver::new`], [`HeatGeodesicSolver::prefactor`] and
/// [`HeatGeodesicSolver::solve`].
pub fn distance_from<P: Positions + ?Sized>(
    positions: &P,
    faces: &[[u32; 3]],
    vertex: u32,
    options: &HeatOptions,
) -> Result<Vec<f64>, HeatError> {
    let positions = positions.to_f64_positions()?;
    let mut solver = HeatGeodesicSolver::new(positions.len(), faces, options.clone())?;
    solver.prefactor(&*positions)?;
    solver.distance_from(vertex)
}

/// One-off distance from the nearest of `points` (vertices or points inside faces) to every
/// vertex of the mesh: [`HeatGeodesicSolver::distance_from_points`] on a new solver.
///
/// # Errors
/// Those of [`HeatGeodesicSolver::new`], [`HeatGeodesicSolver::prefactor`] and
/// [`HeatGeodesicSolver::solve_points`].
pub fn distance_from_points<P: Positions + ?Sized>(
    positions: &P,
    faces: &[[u32; 3]],
    points: &[SurfacePoint],
    options: &HeatOptions,
) -> Result<Vec<f64>, HeatError> {
    let positions = positions.to_f64_positions()?;
    let mut solver = HeatGeodesicSolver::new(positions.len(), faces, options.clone())?;
    solver.prefactor(&*positions)?;
    solver.distance_from_points(points)
}

/// Everything the backward pass needs from one forward pass: the operators (shared with the
/// solver, which leaves them alone), and the heat `U` and Poisson `Φ` panels.
///
/// Memory: `2 · n · k` values for `k` sources (two `n × k` f64 arrays; three with
/// [`Boundary::Averaged`] on a mesh with boundary), plus the operators.
#[derive(Debug)]
pub struct HeatState {
    operators: Arc<Operators>,
    topology: Arc<EdgeTopology>,
    components: Option<Arc<[u32]>>,
    positions: Vec<[f64; 3]>,
    options: HeatOptions,
    pool: Option<Arc<rayon::ThreadPool>>,
    recycled: Arc<RecycledPanels>,
    /// The rows: their heat sources and shifts.
    columns: Columns,
    /// The panels' order of the sources ([`processing_order`]).
    order: Vec<usize>,
    /// For each source in the panels' order, whether its row has a distance clamped at zero.
    clamped: Vec<bool>,
    heat: LaneBuffer,
    dirichlet: LaneBuffer,
    poisson: LaneBuffer,
}

impl Drop for HeatState {
    fn drop(&mut self) {
        self.recycled.give(std::mem::take(&mut self.heat));
        self.recycled.give(std::mem::take(&mut self.dirichlet));
        self.recycled.give(std::mem::take(&mut self.poisson));
    }
}

/// Panel buffers of dropped [`HeatState`]s, reused by the next forward pass: all-pairs panels
/// are tens of megabytes, which the allocator maps fresh (and the kernel zeroes page by page)
/// on every allocation. Holds at most one state's panels.
#[derive(Default)]
struct RecycledPanels(std::sync::Mutex<Vec<LaneBuffer>>);

impl RecycledPanels {
    /// Keeps at most three buffers (heat, Dirichlet heat, Poisson).
    const CAPACITY: usize = 3;

    fn take(&self) -> LaneBuffer {
        self.0.lock().map(|mut buffers| buffers.pop()).ok().flatten().unwrap_or_default()
    }

    fn give(&self, buffer: LaneBuffer) {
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

/// The order in which the panels take the columns, `order[position] = index into columns`:
/// by the columns' first source rows in the factorizations' order, so that the sources of one
/// panel sit in neighbouring rows and the sparse heat solve reaches few columns of the factor
/// for them.
fn processing_order(inverse: &[usize], columns: &Columns) -> Vec<usize> {
    let first_row =
        |c: usize| columns.column(c).iter().map(|corner| inverse[corner.vertex as usize]).min();
    let mut order: Vec<usize> = (0..columns.len()).collect();
    order.sort_by_key(|&c| first_row(c));
    order
}

/// Vertices per tile of the copies between distance rows and panels.
const VERTEX_TILE: usize = 64;

/// Panel groups of the backward pass (the unit of its deterministic sums, see
/// [`HeatState::vjp`]): enough for the work to spread over 16 workers, few enough that the
/// groups' sums (`2·nnz + 7·#F` values each) stay small next to the panels.
const BACKWARD_GROUPS: usize = 16;

/// Runs `work(&mut state, item)` for every item on the workers of the current rayon pool,
/// each worker with one `state` made by `init` (panel buffers, backward sums), and returns
/// the workers' states.
///
/// Workers take the next item from a shared queue, so every worker of the pool takes part and
/// a worker slowed by a busy core takes fewer items. (Splitting a parallel iterator with
/// `with_min_len` to get one state per worker does not do this: rayon splits a piece only
/// while `len / 2 ≥ min_len`, so 81 panels with a minimum of 41 ran on one thread.)
fn on_workers<I, S>(
    items: impl ExactSizeIterator<Item = I> + Send,
    init: impl Fn() -> S + Sync,
    work: impl Fn(&mut S, I) -> Result<(), HeatError> + Sync,
) -> Result<Vec<S>, HeatError>
where
    I: Send,
    S: Send,
{
    let workers = rayon::current_num_threads().min(items.len());
    let queue = std::sync::Mutex::new(items);
    let failed = std::sync::atomic::AtomicBool::new(false);
    (0..workers)
        .into_par_iter()
        .map(|_| {
            let mut state = init();
            loop {
                if failed.load(std::sync::atomic::Ordering::Relaxed) {
                    break;
                }
                // A poisoned queue means another worker panicked; its panic propagates.
                let Some(item) = queue.lock().ok().and_then(|mut items| items.next()) else {
                    break;
                };
                if let Err(error) = work(&mut state, item) {
                    failed.store(true, std::sync::atomic::Ordering::Relaxed);
                    return Err(error);
                }
            }
            Ok(state)
        })
        .collect()
}

/// Lane block and lane of panel column `column`.
fn lane_of(column: usize) -> (usize, usize) {
    (column / LANES, column % LANES)
}

/// The panels a forward pass keeps for the backward pass, all panels after each other: the
/// heat `U_N = H⁻¹ E`, the Dirichlet heat `U_D = H_D⁻¹ E` (empty unless
/// [`Boundary::Averaged`] on a mesh with boundary), and the Poisson solution `Φ`.
#[derive(Debug, Default)]
struct Panels {
    heat: LaneBuffer,
    dirichlet: LaneBuffer,
    poisson: LaneBuffer,
}

/// What one forward pass returns: the distances (row-major, one row per column), the panels
/// when asked to keep them, and for each column in the panels' order whether a distance of its
/// row was clamped at zero.
type ForwardResult = (Vec<f64>, Option<Panels>, Vec<bool>);

/// Forward over all panels, which take the columns in `order` ([`processing_order`]); with
/// `keep` (buffers to reuse, any contents), also returns the panels in them.
fn run_forward(
    operators: &Operators,
    options: &HeatOptions,
    pool: Option<&rayon::ThreadPool>,
    components: Option<&[u32]>,
    columns: &Columns,
    order: &[usize],
    keep: Option<Panels>,
) -> Result<ForwardResult, HeatError> {
    let n = operators.num_vertices;
    let k = columns.len();
    let out_of_memory = |what, len: usize, element: usize| HeatError::OutOfMemory {
        what,
        bytes: len as u64 * element as u64,
    };
    let mut values =
        try_zeroed_values(n * k).ok_or_else(|| out_of_memory("distances", n * k, 8))?;
    if k == 0 {
        let empty = keep.map(|_| Panels::default());
        return Ok((values, empty, Vec::new()));
    }
    let (panel_columns, blocks) = panel_shape(options, k);
    let panel_len = n * blocks;
    // The Dirichlet heat and the mean heat need panels only with a Dirichlet system.
    let dirichlet_len = if operators.pattern.dirichlet.is_some() { panel_len } else { 0 };
    let num_panels = k.div_ceil(panel_columns);
    // The distance rows in the panels' order (disjoint borrows of `values`).
    let mut rows: Vec<Option<&mut [f64]>> = values.chunks_mut(n).map(Some).collect();
    let mut ordered_rows: Vec<&mut [f64]> =
        order.iter().map(|&i| rows[i].take().expect("the order is a permutation")).collect();
    let mut clamped = vec![false; k];
    let run_panel = |panel: usize, buffers: PanelBuffers<'_, '_>, mean: &mut [Lane]| {
        let range = panel * panel_columns..(panel * panel_columns + panel_columns).min(k);
        let sources: Vec<&[Corner]> = order[range].iter().map(|&c| columns.column(c)).collect();
        forward_panel(operators, options.epsilon, components, blocks, &sources, buffers, mean)
    };
    let stored = install(pool, || -> Result<Option<Panels>, HeatError> {
        if let Some(mut panels) = keep {
            // Every panel is overwritten (heat zeroed then solved, Φ accumulated from zero).
            let kept_len = (2 * panel_len + dirichlet_len) * num_panels;
            if !(panels.heat.try_resize(panel_len * num_panels)
                && panels.dirichlet.try_resize(dirichlet_len * num_panels)
                && panels.poisson.try_resize(panel_len * num_panels))
            {
                return Err(out_of_memory("kept panels", kept_len, 8 * LANES));
            }
            let dirichlet: Vec<&mut [Lane]> = if dirichlet_len > 0 {
                panels.dirichlet.chunks_mut(dirichlet_len).collect()
            } else {
                (0..num_panels).map(|_| &mut [][..]).collect()
            };
            let work = panels
                .heat
                .chunks_mut(panel_len)
                .zip(dirichlet)
                .zip(panels.poisson.chunks_mut(panel_len))
                .zip(ordered_rows.chunks_mut(panel_columns).zip(clamped.chunks_mut(panel_columns)))
                .enumerate();
            on_workers(
                work,
                || LaneBuffer::zeros(dirichlet_len),
                |mean, (p, (((heat, dirichlet), poisson), (out, clamped)))| {
                    let buffers = PanelBuffers { heat, dirichlet, poisson, out, clamped };
                    run_panel(p, buffers, mean)
                },
            )?;
            Ok(Some(panels))
        } else {
            on_workers(
                ordered_rows
                    .chunks_mut(panel_columns)
                    .zip(clamped.chunks_mut(panel_columns))
                    .enumerate(),
                || {
                    let panel = || LaneBuffer::zeros(panel_len);
                    let dirichlet = || LaneBuffer::zeros(dirichlet_len);
                    (panel(), dirichlet(), panel(), dirichlet())
                },
                |(heat, dirichlet, poisson, mean), (p, (out, clamped))| {
                    let buffers = PanelBuffers { heat, dirichlet, poisson, out, clamped };
                    run_panel(p, buffers, mean)
                },
            )?;
            Ok(None)
        }
    })?;
    drop(ordered_rows);
    if options.symmetrize {
        symmetrize_in_place(&mut values, n);
    }
    Ok((values, stored, clamped))
}

/// The buffers of one panel of the forward pass.
struct PanelBuffers<'a, 'r> {
    /// `U_N` (output).
    heat: &'a mut [Lane],
    /// `U_D` (output; empty without a Dirichlet system).
    dirichlet: &'a mut [Lane],
    /// `Φ` (output).
    poisson: &'a mut [Lane],
    /// The panel's distance rows.
    out: &'a mut [&'r mut [f64]],
    /// Whether a distance of each row was clamped at zero.
    clamped: &'a mut [bool],
}

/// The heat method for the columns of one panel (each given by its source corners);
/// `buffers.out` receives their distance rows. `mean` is scratch for the mean heat (empty
/// without a Dirichlet system).
fn forward_panel(
    operators: &Operators,
    epsilon: f64,
    components: Option<&[u32]>,
    blocks: usize,
    sources: &[&[Corner]],
    buffers: PanelBuffers<'_, '_>,
    mean: &mut [Lane],
) -> Result<(), HeatError> {
    let PanelBuffers { heat, dirichlet, poisson, out, clamped } = buffers;
    let width = blocks * LANES;
    // Panels hold vertex v in row inverse[v], the factorizations' own order.
    let inverse = &operators.pattern.inverse;
    // === Solve heat: U = H⁻¹ E, E = the sources' weights (a vertex source is a column of the
    // identity). E is zero outside the sources' rows: the forward substitution reaches few
    // columns.
    heat.fill([0.0; LANES]);
    let mut source_rows = Vec::with_capacity(sources.len());
    for (column, corners) in sources.iter().enumerate() {
        let (b, l) = lane_of(column);
        for corner in corners.iter() {
            let row = inverse[corner.vertex as usize];
            heat[row * blocks + b][l] += corner.weight;
            source_rows.push(row);
        }
    }
    operators.pattern.heat.solve_permuted_sparse_in_place(
        heat.as_flattened_mut(),
        width,
        &source_rows,
    );
    let heat: &[Lane] = match &operators.pattern.dirichlet {
        None => heat,
        Some(system) => {
            // === Dirichlet heat and the mean: U_D = H_D⁻¹ E with E zero on the boundary
            // (a source on the boundary has U_D = 0), U = (U_N + U_D)/2.
            dirichlet.fill([0.0; LANES]);
            let mut interior_rows = Vec::with_capacity(source_rows.len());
            for (column, corners) in sources.iter().enumerate() {
                let (b, l) = lane_of(column);
                for corner in corners.iter() {
                    let row = inverse[corner.vertex as usize];
                    if !system.panel_boundary[row] {
                        dirichlet[row * blocks + b][l] += corner.weight;
                        interior_rows.push(row);
                    }
                }
            }
            system.factorization.solve_permuted_sparse_in_place(
                dirichlet.as_flattened_mut(),
                width,
                &interior_rows,
            );
            for ((m, u), d) in mean.iter_mut().zip(&*heat).zip(&*dirichlet) {
                for l in 0..LANES {
                    m[l] = 0.5 * (u[l] + d[l]);
                }
            }
            mean
        }
    };
    // === Normalize the gradient and take the divergence: B = −Gᵀ W Y.
    normalized_gradient_divergence(operators.face_data(), epsilon, blocks, heat, poisson);
    // === Integrate: Φ = P⁻¹ B.
    operators.pattern.poisson.solve_permuted_in_place(poisson.as_flattened_mut(), width);
    // === Shift: D_{:,s} = Φ_{:,s} − c_s, c_s = Φ_{s,s} for a vertex source (the weighted
    // mean over the corners of its points for point sources, see `column_shifts`), in tiles
    // of vertices, so that each distance row is written in runs of whole cache lines and the
    // tile's panel rows stay in L1.
    let shifts: Vec<Vec<Shift>> = (sources.iter().enumerate())
        .map(|(column, corners)| {
            let (b, l) = lane_of(column);
            column_shifts(corners, components, |v| poisson[inverse[v as usize] * blocks + b][l])
        })
        .collect();
    for start in (0..inverse.len()).step_by(VERTEX_TILE) {
        let tile = start..(start + VERTEX_TILE).min(inverse.len());
        for (column, (row, shifts)) in out.iter_mut().zip(&shifts).enumerate() {
            let (b, l) = lane_of(column);
            let shift = shifts[0].value;
            for (d, &panel_row) in row[tile.clone()].iter_mut().zip(&inverse[tile.clone()]) {
                *d = poisson[panel_row * blocks + b][l] - shift;
            }
        }
    }
    // === Other components and clamping: D = +∞ in the components without a source (Φ is 0
    // on a component without heat, which says nothing about distance), D = max(D, 0)
    // elsewhere (Φ − c dips below zero near a boundary or a bad triangle, and a distance
    // cannot). The backward pass redoes the same comparisons from the kept Φ.
    for (column, ((row, shifts), clamped)) in out.iter_mut().zip(&shifts).zip(clamped).enumerate() {
        // One pass, without an early exit, so that it vectorizes.
        let (mut finite, mut negative) = (true, false);
        for &d in row.iter() {
            finite &= d.is_finite();
            negative |= d < 0.0;
        }
        if !finite {
            let vertex = row.iter().position(|d| !d.is_finite()).unwrap_or(0);
            return Err(HeatError::NonFiniteResult {
                quantity: "distance",
                row: sources[column][0].vertex as usize,
                column: vertex,
            });
        }
        if let Some(components) = components {
            if let [only] = &shifts[..] {
                for (d, &component) in row.iter_mut().zip(components) {
                    if component != only.component {
                        *d = f64::INFINITY;
                    }
                }
            } else {
                // Sources in several components: each has its own shift.
                let (b, l) = lane_of(column);
                for (v, (d, &component)) in row.iter_mut().zip(components).enumerate() {
                    *d = match shift_of(shifts, component) {
                        Some(shift) => poisson[inverse[v] * blocks + b][l] - shift,
                        None => f64::INFINITY,
                    };
                }
            }
            negative = row.iter().any(|&d| d < 0.0);
        }
        if negative {
            row.iter_mut().for_each(|d| *d = d.max(0.0));
        }
        *clamped = negative;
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
    /// `∂L/∂d_j` of each source corner's in-face distance (empty without face points).
    offsets_bar: Vec<f64>,
}

impl HeatState {
    /// The source vertices of a [`HeatGeodesicSolver::forward`] (one per row of the
    /// distances); empty after [`HeatGeodesicSolver::forward_points`], whose rows are the
    /// caller's point sets ([`HeatState::num_rows`] of them).
    pub fn sources(&self) -> &[u32] {
        self.columns.vertices()
    }

    /// Number of rows of the distances of the forward pass.
    pub fn num_rows(&self) -> usize {
        self.columns.len()
    }

    /// Vector-Jacobian product: given `distances_bar = ∂L/∂D` (same row-major layout as
    /// [`DistanceMatrix::values`], or as the values of [`HeatGeodesicSolver::forward_points`]),
    /// returns `∂L/∂positions` and `∂L/∂(input edge lengths)`.
    /// Exact for what the forward computed, including the dependence of `t` on the positions in
    /// `TimeStep::Coefficient` mode and the intrinsic flips (piecewise: the flip sequence is
    /// held fixed).
    ///
    /// **With [`Triangulation::Delaunay`] (the default of robust mode) the distances are
    /// only piecewise smooth in the positions.** The intrinsic Delaunay flips are chosen from
    /// each geometry. Where a move of the positions changes the triangulation they reach — an
    /// edge whose two opposite angles sum to π (its quad's four vertices on one circle) is
    /// flipped on one side and not on the other — the distances jump: the cotan stiffness `S`
    /// is continuous there (both diagonals of such a quad give the same weights), but the
    /// lumped mass `M` and the per-face gradients of the quad's two triangles are not. Such
    /// changes are dense: on the decimated 1 001-vertex bumpy sphere of the tests, the
    /// Delaunay triangulations of two geometries a random move of 1e-4 per coordinate apart
    /// differ in 4 edges. Along one random direction there, the summed all-pairs distances
    /// (1.55e6) jump by 8.3 (5.4e-6 relative) as the flip count goes 657 → 658, and central
    /// differences across that change are off by 130 % with a step of 1e-4 and by 1 200 %
    /// with 1e-5. This product is the exact derivative of the piece the forward pass was on
    /// (the flip sequence held fixed): a true gradient almost everywhere, but an optimizer
    /// stepping across a change, or a finite difference straddling one, sees the jump.
    ///
    /// [`Triangulation::Fixed`] replays the flips of a reference geometry instead of choosing
    /// them, so the distances are smooth and this product is their derivative across such
    /// changes: on the same direction, central differences of step 1e-4 agree with it to
    /// 6e-5 (1e-5: 6e-7, the O(ε²) truncation). It jumps only where it re-triangulates
    /// ([`HeatGeodesicSolver::num_retriangulations`]). Plain mode (`robust: false`) has no
    /// flips and is smooth wherever the triangles stay non-degenerate.
    ///
    /// Distances clamped at zero and infinite distances (between components) are constants:
    /// their entries of `distances_bar` are ignored. A loss over infinite distances is itself
    /// infinite or NaN; its gradient is refused ([`HeatError::NonFiniteGradient`]).
    ///
    /// # Errors
    /// [`HeatError::GradientShapeMismatch`], [`HeatError::NonFiniteGradient`],
    /// [`HeatError::NonFiniteResult`].
    pub fn vjp(&self, distances_bar: &[f64]) -> Result<HeatGradient, HeatError> {
        let operators = &*self.operators;
        let n = operators.num_vertices;
        let k = self.columns.len();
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
        let num_offsets =
            if self.columns.has_face_points() { self.columns.num_corners() } else { 0 };
        let zeros = || BackwardSums {
            poisson_bar: vec![0.0; num_slots],
            heat_bar: vec![0.0; num_slots],
            faces: FaceBars::zeros(num_faces),
            offsets_bar: vec![0.0; num_offsets],
        };
        let sums = if k == 0 {
            zeros()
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
            // D̄'s rows and the sources in the panels' order.
            let ordered_bar: Vec<&[f64]> =
                self.order.iter().map(|&i| &distances_bar[i * n..(i + 1) * n]).collect();
            // The panels in a fixed number of contiguous groups, each with its own sums,
            // added in group order: the gradient's bits depend neither on the scheduling nor
            // on the number of threads (resumed training repeats an uninterrupted run).
            let groups = num_panels.min(BACKWARD_GROUPS);
            let group_panels = |g: usize| g * num_panels / groups..(g + 1) * num_panels / groups;
            let dirichlet_len = if self.dirichlet.is_empty() { 0 } else { panel_len };
            let workers = install(self.pool.as_deref(), || {
                on_workers(
                    0..groups,
                    || {
                        let scratch = Scratch {
                            first: LaneBuffer::zeros(panel_len),
                            second: LaneBuffer::zeros(panel_len),
                            third: LaneBuffer::zeros(dirichlet_len),
                        };
                        (Vec::new(), scratch)
                    },
                    |(done, scratch), g| {
                        let mut sums = zeros();
                        for p in group_panels(g) {
                            let panel = p * columns..(p * columns + columns).min(k);
                            let kept = KeptPanel {
                                heat: &self.heat[p * panel_len..(p + 1) * panel_len],
                                dirichlet: &self.dirichlet
                                    [p * dirichlet_len..(p + 1) * dirichlet_len],
                                poisson: &self.poisson[p * panel_len..(p + 1) * panel_len],
                                clamped: &self.clamped[panel.clone()],
                            };
                            let (columns, bar) = (&self.order[panel.clone()], &ordered_bar[panel]);
                            self.backward_panel(blocks, columns, bar, kept, scratch, &mut sums);
                        }
                        done.push((g, sums));
                        Ok(())
                    },
                )
            })?;
            let mut sums: Vec<(usize, BackwardSums)> =
                workers.into_iter().flat_map(|(done, _)| done).collect();
            sums.sort_by_key(|&(g, _)| g);
            let mut sums = sums.into_iter().map(|(_, sums)| sums);
            let mut total = sums.next().unwrap_or_else(zeros);
            for group in sums {
                total.poisson_bar.iter_mut().zip(&group.poisson_bar).for_each(|(x, y)| *x += y);
                total.heat_bar.iter_mut().zip(&group.heat_bar).for_each(|(x, y)| *x += y);
                total.faces.add(&group.faces);
                total.offsets_bar.iter_mut().zip(&group.offsets_bar).for_each(|(x, y)| *x += y);
            }
            total
        };
        // === Geometry: matrix and face bars → edge lengths → positions.
        let face_bars = sums.faces.unordered(&operators.pattern.panel_face_order);
        let mut edge_lengths_bar =
            operators.vjp(&self.options, &sums.poisson_bar, &sums.heat_bar, &face_bars);
        // === Source points: the in-face distances d_j of the shift.
        self.columns.offsets_vjp(
            &self.topology.face_edges,
            &operators.input_edge_lengths,
            &sums.offsets_bar,
            &mut edge_lengths_bar,
        );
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

    /// Reverse of [`forward_panel`] for one panel (`columns` indexes [`HeatState::columns`]),
    /// accumulating into `sums`.
    fn backward_panel(
        &self,
        blocks: usize,
        columns: &[usize],
        distances_bar: &[&[f64]],
        kept: KeptPanel<'_>,
        scratch: &mut Scratch,
        sums: &mut BackwardSums,
    ) {
        let operators = &*self.operators;
        let KeptPanel { heat, dirichlet, poisson, clamped } = kept;
        let Scratch { first, second, third } = scratch;
        let width = blocks * LANES;
        // Panels hold vertex v in row inverse[v], the factorizations' own order.
        let inverse = &operators.pattern.inverse;
        let components = self.components.as_deref();
        let shifts: Vec<Vec<Shift>> = (columns.iter().enumerate())
            .map(|(column, &c)| {
                let (b, l) = lane_of(column);
                let corners = self.columns.column(c);
                column_shifts(corners, components, |v| poisson[inverse[v as usize] * blocks + b][l])
            })
            .collect();
        // === Other components and clamping: a distance set to +∞ or clamped at zero is a
        // constant, so its D̄ goes no further.
        let masked: Vec<Vec<f64>>;
        let distances_bar = if components.is_some() || clamped.contains(&true) {
            masked = (shifts.iter().zip(distances_bar).enumerate())
                .map(|(column, (shifts, row))| {
                    self.masked_bar(blocks, column, shifts, row, poisson)
                })
                .collect();
            masked.iter().map(|row| &row[..]).collect()
        } else {
            distances_bar.to_vec()
        };
        // === Shift: Φ̄ = D̄, then c̄ = −Σ_v D̄_{v,s} goes to the corners of the sources:
        // Φ̄_{u_j} += c̄ w_j / W and d̄_j −= c̄ w_j / W (for a vertex source, Φ̄_{s,s} −=
        // Σ_v D̄_{v,s}). Φ̄ is written in tiles of vertices (each row of D̄ read in runs of
        // whole cache lines, the tile's panel rows in L1).
        first.fill([0.0; LANES]);
        let mut row_sums = vec![0.0; columns.len()];
        for start in (0..inverse.len()).step_by(VERTEX_TILE) {
            let tile = start..(start + VERTEX_TILE).min(inverse.len());
            for (column, (row, sum)) in distances_bar.iter().zip(&mut row_sums).enumerate() {
                let (b, l) = lane_of(column);
                let mut tile_sum = 0.0;
                for (&d, &panel_row) in row[tile.clone()].iter().zip(&inverse[tile.clone()]) {
                    first[panel_row * blocks + b][l] = d;
                    tile_sum += d;
                }
                *sum += tile_sum;
            }
        }
        for (column, ((&c, shifts), sum)) in columns.iter().zip(&shifts).zip(row_sums).enumerate() {
            let (b, l) = lane_of(column);
            // Σ_v D̄_v over each component with a shift: the whole row when there is one (D̄
            // is zero in the other components).
            let component_sums = match (&shifts[..], components) {
                ([_], _) | (_, None) => vec![sum],
                (_, Some(components)) => {
                    let mut sums = vec![0.0; shifts.len()];
                    for (&bar, &component) in distances_bar[column].iter().zip(components) {
                        if let Ok(i) = shifts.binary_search_by_key(&component, |s| s.component) {
                            sums[i] += bar;
                        }
                    }
                    sums
                }
            };
            let first_corner = self.columns.first_corner(c);
            for (j, corner) in self.columns.column(c).iter().enumerate() {
                let i = match &shifts[..] {
                    [_] => 0,
                    _ => {
                        let component = components.map_or(0, |cs| cs[corner.vertex as usize]);
                        shifts
                            .binary_search_by_key(&component, |s| s.component)
                            .expect("every corner's component has a shift")
                    }
                };
                let share = corner.weight / shifts[i].weight;
                first[inverse[corner.vertex as usize] * blocks + b][l] +=
                    -component_sums[i] * share;
                if let Some(bar) = sums.offsets_bar.get_mut(first_corner + j) {
                    *bar += component_sums[i] * share;
                }
            }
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
        // === Divergence and normalization: Ū = Gᵀ Γ̄, plus the face bars. With a Dirichlet
        // system the normalized heat is the mean U = (U_N + U_D)/2, redone as the forward did.
        let mean: &[Lane] = match &operators.pattern.dirichlet {
            None => heat,
            Some(_) => {
                for ((m, u), d) in third.iter_mut().zip(heat).zip(dirichlet) {
                    for l in 0..LANES {
                        m[l] = 0.5 * (u[l] + d[l]);
                    }
                }
                &third[..]
            }
        };
        second.fill([0.0; LANES]);
        normalized_gradient_divergence_vjp(
            operators.face_data(),
            self.options.epsilon,
            blocks,
            mean,
            first,
            second,
            &mut sums.faces,
        );
        // === Heat: Z = H⁻¹ Ū, H̄ = −Z Uᵀ on H's pattern.
        if let Some(system) = &operators.pattern.dirichlet {
            // U = (U_N + U_D)/2: each heat gets Ū/2. U_D is zero on the boundary whatever H
            // is, so its Ū is dropped there; then Z_D is zero on the boundary rows, and H̄_D
            // vanishes on the slots H_D zeroes: what is left is a bar on H's own values.
            for ((z, u), &on_boundary) in
                third.chunks_mut(blocks).zip(second.chunks(blocks)).zip(&*system.panel_boundary)
            {
                for (z, u) in z.iter_mut().zip(u) {
                    for l in 0..LANES {
                        z[l] = if on_boundary { 0.0 } else { 0.5 * u[l] };
                    }
                }
            }
            system.factorization.solve_permuted_in_place(third.as_flattened_mut(), width);
            accumulate_outer_product_on_pattern(
                &operators.pattern.panel_col_offsets,
                &operators.pattern.panel_rows,
                &operators.pattern.panel_slots,
                blocks,
                third,
                dirichlet,
                &mut sums.heat_bar,
            );
            second.iter_mut().flatten().for_each(|u| *u *= 0.5);
        }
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

    /// Row `column` of a panel's `D̄` with zeros where the forward pass set the distance to
    /// +∞ (another component) or clamped it at zero: the comparisons of [`forward_panel`],
    /// redone on the same values of the kept `Φ` and the same `shifts`, give the same answers.
    fn masked_bar(
        &self,
        blocks: usize,
        column: usize,
        shifts: &[Shift],
        distances_bar: &[f64],
        poisson: &[Lane],
    ) -> Vec<f64> {
        let inverse = &self.operators.pattern.inverse;
        let (b, l) = lane_of(column);
        let components = self.components.as_deref();
        (distances_bar.iter().enumerate())
            .map(|(v, &bar)| {
                let shift = match components {
                    None => Some(shifts[0].value),
                    Some(components) => shift_of(shifts, components[v]),
                };
                match shift {
                    Some(shift) if poisson[inverse[v] * blocks + b][l] - shift >= 0.0 => bar,
                    // Another component (+∞), or clamped at zero.
                    _ => 0.0,
                }
            })
            .collect()
    }
}

/// The kept panels of one panel of the backward pass and which of its rows were clamped.
struct KeptPanel<'a> {
    heat: &'a [Lane],
    /// Empty without a Dirichlet system.
    dirichlet: &'a [Lane],
    poisson: &'a [Lane],
    clamped: &'a [bool],
}

/// A backward worker's panel buffers (`third` is empty without a Dirichlet system).
struct Scratch {
    first: LaneBuffer,
    second: LaneBuffer,
    third: LaneBuffer,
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

    /// A closed mesh of `2 + rings · segments` vertices: a bumpy, uneven sphere (not symmetric).
    fn bumpy_sphere(rings: usize, segments: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut positions = vec![[0.0, 0.0, 1.0]];
        for ring in 1..=rings {
            let polar = std::f64::consts::PI * ring as f64 / (rings + 1) as f64;
            for segment in 0..segments {
                let azimuth = std::f64::consts::TAU * segment as f64 / segments as f64;
                let radius = 1.0 + 0.1 * (3.0 * azimuth + 2.0 * polar).sin();
                positions.push([
                    radius * polar.sin() * azimuth.cos(),
                    radius * polar.sin() * azimuth.sin(),
                    radius * polar.cos(),
                ]);
            }
        }
        positions.push([0.0, 0.1, -1.0]);
        let ring_vertex =
            |ring: usize, segment: usize| (1 + ring * segments + segment % segments) as u32;
        let south = positions.len() as u32 - 1;
        let mut faces = Vec::new();
        for segment in 0..segments {
            faces.push([0, ring_vertex(0, segment), ring_vertex(0, segment + 1)]);
            faces.push([
                south,
                ring_vertex(rings - 1, segment + 1),
                ring_vertex(rings - 1, segment),
            ]);
            for ring in 0..rings - 1 {
                let (a, b) = (ring_vertex(ring, segment), ring_vertex(ring, segment + 1));
                let (c, d) = (ring_vertex(ring + 1, segment), ring_vertex(ring + 1, segment + 1));
                faces.push([a, c, b]);
                faces.push([b, c, d]);
            }
        }
        (positions, faces)
    }

    #[test]
    fn results_have_the_same_bits_on_any_number_of_threads() {
        // The forward is per column; the backward's sums are grouped by panels, not by workers.
        let (positions, faces) = bumpy_sphere(9, 14);
        let n = positions.len();
        let sources = [Sources::All, Sources::Vertices(vec![5, 0, 77, 5, 31])];
        for robust in [false, true] {
            for sources in &sources {
                let results: Vec<_> = [1, 2, 3]
                    .iter()
                    .map(|&threads| {
                        let options =
                            HeatOptions { robust, threads, chunk_columns: 4, ..Default::default() };
                        let mut solver = HeatGeodesicSolver::new(n, &faces, options).unwrap();
                        run(&mut solver, &positions, sources)
                    })
                    .collect();
                assert!(results[1..].iter().all(|r| *r == results[0]), "{robust} {sources:?}");
            }
        }
    }

    #[test]
    fn many_panels_give_the_results_of_one() {
        // Panels take the sources in the factor's order, not the caller's; rows and gradients
        // must still land where the caller put the sources. One panel of 256 columns is the
        // reference: its columns are in the same order, without any panel boundary.
        let (positions, faces) = bumpy_sphere(9, 14);
        let n = positions.len();
        let subset = Sources::Vertices(vec![100, 3, 57, 3, 0, 127, 64, 12, 99, 31, 45]);
        for robust in [false, true] {
            for sources in [Sources::All, subset.clone()] {
                let outcome = |chunk_columns: usize| {
                    let options = HeatOptions { robust, chunk_columns, ..Default::default() };
                    let mut solver = HeatGeodesicSolver::new(n, &faces, options).unwrap();
                    let (distances, state) = solver.forward(&positions, &sources).unwrap();
                    let bar: Vec<f64> =
                        (0..distances.values.len()).map(|i| ((i * 7) % 13) as f64 - 6.0).collect();
                    (distances.values, state.vjp(&bar).unwrap().positions)
                };
                let (one_distances, one_gradient) = outcome(256);
                for chunk_columns in [3, 8, 32] {
                    let (distances, gradient) = outcome(chunk_columns);
                    assert_eq!(distances, one_distances, "{robust} {sources:?} {chunk_columns}");
                    let scale = one_gradient.iter().flatten().fold(0.0f64, |m, g| m.max(g.abs()));
                    for (g, h) in gradient.iter().flatten().zip(one_gradient.iter().flatten()) {
                        assert!(
                            (g - h).abs() <= 1e-12 * scale,
                            "{robust} {chunk_columns}: {g} vs {h}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn every_worker_of_the_pool_takes_items() {
        // The first item waits (up to 20 s) until an item has run on another thread: a helper
        // that ran every item on one worker fails here instead of being slow.
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let first_thread = std::sync::Mutex::new(None);
        let other_ran = std::sync::atomic::AtomicBool::new(false);
        let states = pool
            .install(|| {
                on_workers(0..81usize, Vec::new, |taken: &mut Vec<usize>, item| {
                    taken.push(item);
                    let thread = rayon::current_thread_index();
                    let first = *first_thread.lock().unwrap().get_or_insert(thread);
                    if first != thread {
                        other_ran.store(true, std::sync::atomic::Ordering::SeqCst);
                    }
                    if item == 0 {
                        let start = std::time::Instant::now();
                        while !other_ran.load(std::sync::atomic::Ordering::SeqCst)
                            && start.elapsed().as_secs() < 20
                        {
                            std::thread::yield_now();
                        }
                    }
                    Ok(())
                })
            })
            .unwrap();
        assert!(other_ran.load(std::sync::atomic::Ordering::SeqCst), "one worker took all");
        assert_eq!(states.len(), 2, "one state per worker");
        let mut taken: Vec<usize> = states.into_iter().flatten().collect();
        taken.sort_unstable();
        assert_eq!(taken, (0..81).collect::<Vec<_>>(), "every item exactly once");
    }

    #[test]
    fn a_failing_item_stops_the_workers_and_is_returned() {
        let result = on_workers(
            0..50usize,
            || (),
            |(), item| {
                if item == 7 {
                    return Err(HeatError::NotPrefactored);
                }
                Ok(())
            },
        );
        assert!(matches!(result, Err(HeatError::NotPrefactored)));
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
