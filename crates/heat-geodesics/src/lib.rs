//! Differentiable heat-method geodesic distances on triangle meshes: from a vertex, a point
//! inside a face, the nearest of a set of sources, or all pairs, with an exact
//! vector-Jacobian product (VJP) with respect to the vertex positions, and a robust mode built
//! on the intrinsic Delaunay triangulation.
//!
//! This is based on: Crane, Weischedel, Wardetzky, "Geodesics in Heat" (ACM TOG 2013) and, for
//! the robust mode, Sharp, Soliman, Crane, "Navigating Intrinsic Triangulations" (SIGGRAPH
//! 2019). Everything is a function of edge lengths; positions enter through `ℓ = |x_i − x_j|`.
//!
//! # One call
//! ```
//! use heat_geodesics::{HeatOptions, distance_from};
//! // A regular octahedron with its poles at ±z (vertices 4 and 5).
//! let positions = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0],
//!                  [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
//! let faces = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//!              [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
//! let distances = distance_from(&positions, &faces, 4, &HeatOptions::default())?;
//! assert_eq!(distances[4], 0.0);                 // zero at the source
//! assert!(distances[5] > distances[0]);          // the far pole is farthest
//! # Ok::<(), heat_geodesics::HeatError>(())
//! ```
//!
//! # Many queries on one geometry
//! The solver is built once per connectivity and factored once per geometry
//! ([`HeatGeodesicSolver::prefactor`]); every query after that is two triangular solves per
//! panel of sources, as geometry-central's `HeatMethodDistanceSolver` is used.
//! ```
//! use heat_geodesics::{HeatGeodesicSolver, HeatOptions, Sources, SurfacePoint};
//! # let positions = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0],
//! #                  [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
//! # let faces = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//! #              [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
//! let mut solver = HeatGeodesicSolver::new(6, &faces, HeatOptions::default())?;
//! solver.prefactor(&positions)?;                                  // the one factorization
//! let from_pole = solver.distance_from(4)?;                       // n values
//! let inside = SurfacePoint::Face { face: 0, barycentric: [0.2, 0.3, 0.5] };
//! let from_point = solver.distance_from_points(&[inside])?;      // from a point of face 0
//! let poles = [SurfacePoint::Vertex(4), SurfacePoint::Vertex(5)];
//! let to_nearer_pole = solver.distance_from_points(&poles)?;     // one field, two sources
//! let all_pairs = solver.solve(&Sources::All)?;                   // 6 × 6, row = source
//! assert_eq!(all_pairs.row(4), &from_pole[..]);                 // the same solve
//! assert!(to_nearer_pole.iter().all(|&d| d < from_pole[5]));      // nothing is a pole apart
//! # assert!(from_point.iter().all(|d| d.is_finite()));
//! # Ok::<(), heat_geodesics::HeatError>(())
//! ```
//!
//! # Gradients
//! [`HeatGeodesicSolver::forward`] (or [`HeatGeodesicSolver::forward_points`]) keeps what
//! [`HeatState::vjp`] needs to pull a gradient `∂L/∂D` back to the positions:
//! ```
//! use heat_geodesics::{HeatGeodesicSolver, HeatOptions, Sources};
//! # let positions = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0],
//! #                  [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
//! # let faces = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//! #              [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
//! let mut solver = HeatGeodesicSolver::new(6, &faces, HeatOptions::default())?;
//! let (distances, state) = solver.forward(&positions, &Sources::All)?;
//! // Gradient of the sum of all distances with respect to the positions:
//! let gradient = state.vjp(&vec![1.0; distances.values.len()])?;
//! assert_eq!(gradient.positions.len(), 6);
//! # Ok::<(), heat_geodesics::HeatError>(())
//! ```
//!
//! # Optimization: one triangulation along a sequence of geometries
//! Robust mode flips each geometry's intrinsic triangulation to Delaunay, and those flips are
//! chosen from the geometry: where a move of the positions changes them, the distances jump
//! (see [`HeatState::vjp`]), and an optimizer stepping through the jumps, or a finite
//! difference across one, sees gradients that are wrong. [`Triangulation::Fixed`] keeps one
//! triangulation instead: the flips of a reference geometry (the first one factored, or
//! [`HeatGeodesicSolver::set_reference_geometry`]) are replayed on every later geometry while
//! every replayed triangle stays valid, so the distances are smooth along an optimization, a
//! training run or a shape completion, and [`HeatState::vjp`] is their derivative. Where a
//! replayed triangle would fold or become a sliver the solver flips that geometry afresh and
//! makes it the new reference ([`HeatGeodesicSolver::num_retriangulations`] counts those).
//! ```
//! use heat_geodesics::{HeatGeodesicSolver, HeatOptions, Sources, Triangulation};
//! # let positions = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0],
//! #                  [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
//! # let faces = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//! #              [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
//! let options = HeatOptions { triangulation: Triangulation::Fixed, ..Default::default() };
//! let mut solver = HeatGeodesicSolver::new(6, &faces, options)?;
//! let mut x = positions.to_vec();
//! for _ in 0..3 {
//!     // A step of gradient descent on the sum of all distances.
//!     let (distances, state) = solver.forward(&x, &Sources::All)?;
//!     let gradient = state.vjp(&vec![1.0; distances.values.len()])?;
//!     for (p, g) in x.iter_mut().zip(&gradient.positions) {
//!         (0..3).for_each(|c| p[c] -= 1e-3 * g[c]);
//!     }
//! }
//! assert_eq!(solver.num_retriangulations(), 0); // one triangulation all along
//! # Ok::<(), heat_geodesics::HeatError>(())
//! ```
//! A geometry costs what it costs in the Delaunay mode, within noise: the flips are a small
//! part of a factorization (on the 1 001-vertex test scan, `prefactor` takes 0.62 ms replayed
//! and 0.55 ms flipped afresh, on a loaded 2-core machine), and a replay keeps the operators'
//! sparsity pattern, so no symbolic analysis is redone while it lasts. The price is accuracy
//! away from the reference: the replayed triangulation is no longer Delaunay, and its
//! distances drift from robust mode's towards plain mode's as the geometry moves (on the
//! 1 001-vertex test scan, random moves of 1e-4 and 1e-3 per coordinate leave them 1.2e-4 and
//! 3.4e-4 from the Delaunay mode's, mean relative, against plain mode's 1.6e-2; a move of 1e-2
//! re-triangulates). Set a new reference now and then (once per epoch, or per outer iteration
//! of a shape completion) to keep it close to Delaunay.
//!
//! # What it computes
//! For sources `E` (columns of the identity for vertex sources; a point of a face puts its
//! barycentric weights on the face's corners, and a set of points is one column holding all
//! of them), with `S` the PSD cotan stiffness, `M` the lumped mass, `G` the per-face hat
//! gradients and `W = diag(A_f)`:
//! 0. in robust mode, the input lengths mollified ([`HeatOptions::mollification`]) and flipped
//!    to their intrinsic Delaunay triangulation, on which everything below is built;
//! 1. heat `U = (M + tS)⁻¹ E` (with [`Boundary::Averaged`], the mean of that and the heat
//!    with zero boundary values), `t = c·h²` with `h` the mean edge length of that
//!    triangulation by default ([`TimeStep::IntrinsicCoefficient`], geometry-central's
//!    convention; [`TimeStep::Coefficient`] takes the input mesh's);
//! 2. `Y_f = Γ_f / sqrt(|Γ_f|² + ε²)`, `Γ = G U`;
//! 3. `B = −Gᵀ W Y`;
//! 4. Poisson `Φ = (S + R)⁻¹ B`, `R = δI` by default ([`PoissonShift`]);
//! 5. `D_{v,s} = max(Φ_{v,s} − c_s, 0)` for `v` in the component of `s`, `+∞` for `v` in
//!    another component; optionally `(D + Dᵀ)/2`. For a vertex source `c_s = Φ_{s,s}`; for
//!    points, `c_s = Σ_j w_j (Φ_{u_j,s} − d_j) / Σ_j w_j` over the points' corners `u_j`
//!    (weight `w_j`, in-face distance `d_j` from the point), as geometry-central shifts
//!    ([`HeatGeodesicSolver::solve_points`]).
//!
//! # Principal types
//! - [`HeatGeodesicSolver`]: built once per connectivity; [`HeatGeodesicSolver::prefactor`]
//!   then [`HeatGeodesicSolver::solve`] ([`Sources`] → [`DistanceMatrix`]),
//!   [`HeatGeodesicSolver::distance_from`], [`HeatGeodesicSolver::distance_from_points`] and
//!   [`HeatGeodesicSolver::solve_points`] for many queries on one geometry;
//!   [`HeatGeodesicSolver::distances`], [`HeatGeodesicSolver::forward`] and
//!   [`HeatGeodesicSolver::forward_points`] (distances + [`HeatState`]) factor and solve.
//! - [`HeatState::vjp`]: `∂L/∂D` → [`HeatGradient`] (positions and input edge lengths);
//!   [`gradient_buffer`] allocates a large `∂L/∂D` with huge-page advice.
//! - One-off functions: [`distance_from`], [`distance_from_points`], [`geodesic_distances`].
//! - [`SurfacePoint`]: a vertex or a point of a face (barycentric coordinates).
//! - [`Positions`]: `f64` or `f32` triples (nalgebra types and ndarray arrays with the
//!   `nalgebra` and `ndarray` features).
//! - [`HeatOptions`] (with [`TimeStep`], [`Boundary`], [`Triangulation`], [`PoissonShift`],
//!   [`CholeskyBackend`]), [`HeatError`].
//! - [`PointCloudHeatSolver`]: the heat method on a point cloud without faces, through the
//!   union of the local Delaunay triangulations of the `k` nearest neighbours (Sharp & Crane
//!   2020), fixed from reference positions; [`PointCloudHeatSolver::forward`] then
//!   [`PointCloudState::vjp`] (`∂L/∂points`), [`point_cloud_distances`] the one-off function;
//!   [`PointCloudOptions`], [`PointCloudError`].
//!
//! # Meshes and what the distances are on them
//! - **Orientation**: neighbouring faces must traverse their shared edge in opposite
//!   directions, in plain and robust mode alike; [`HeatGeodesicSolver::new`] refuses
//!   otherwise ([`HeatError::InconsistentOrientation`], naming both faces and the edge). The
//!   distances do not depend on the orientation, so reorienting the faces changes nothing else;
//!   non-orientable surfaces are not supported.
//! - **Non-manifold (bowtie) vertices**, where several fans of faces meet at one vertex, are
//!   accepted: heat and distance pass through the shared vertex, as a path on the surface does.
//!   (Edges with more than two faces are refused.)
//! - **Several components**: the distance between vertices of different components is
//!   `f64::INFINITY` (and stays so after symmetrization); within a component the distances
//!   are those of the component alone, up to the Poisson shift ([`PoissonShift::Mass`] uses
//!   the total area) and the time step (`h` is the mean over all edges).
//! - **No negative distances**: `Φ − Φ_s` can dip below zero next to a source on meshes with
//!   boundary or obtuse triangles (on a flat lattice of 163° angles, 8 % of all pairs in
//!   plain mode, down to −2.2 where the distance is 15; a few pairs in robust mode, next to
//!   obtuse angles opposite boundary edges, which no flip removes); such entries are clamped
//!   at `0`, and nothing else changes. A vertex source itself is always exactly `0` (for
//!   points inside faces and sets of sources, see [`HeatGeodesicSolver::solve_points`]).
//! - **Boundaries**: by default the heat step has Neumann (natural) boundary conditions;
//!   [`Boundary::Averaged`] averages it with the zero-Dirichlet heat as Crane et al. recommend
//!   (§3.2.4), which is more accurate near the boundary. Closed meshes are unaffected by the
//!   choice.
//!
//! # The gradient of clamped and infinite distances
//! A clamped distance is the constant `0` and an infinite one the constant `+∞`: both have a
//! zero derivative, and [`HeatState::vjp`] drops whatever `∂L/∂D` it is given for them. A loss
//! must not be evaluated over infinite distances in the first place: its value would be
//! infinite or NaN, and with it the incoming gradient — which [`HeatState::vjp`] refuses
//! ([`HeatError::NonFiniteGradient`]) rather than propagate. Exclude those pairs (every pair
//! whose vertices lie in different components), or refuse the mesh: the training losses of
//! `limp-losses` refuse non-finite distances (`LossError::NonFiniteDistance`).
//!
//! # Speed
//! Sources are solved in panels of 32 columns, SIMD across the columns, one panel per worker
//! at a time. A panel's sources are neighbours in the factor's order, so the heat solve's
//! forward substitution visits only the columns the elimination tree reaches from them. On a
//! 2-core machine, all pairs of a 2 562-vertex mesh take about 65 ms forward and 175 ms
//! forward + VJP.
//!
//! # Features
//! - `nalgebra` (off by default): [`Positions`] for slices and vectors of `nalgebra::Point3`
//!   and `Vector3` (`f64` or `f32`) and for `Matrix3xX` (the `f64` matrix is borrowed without
//!   a copy).
//! - `ndarray` (off by default): [`Positions`] for `n × 3` arrays and views of `f64` or `f32`
//!   (an `f64` array in standard layout is borrowed; another shape is
//!   [`HeatError::PositionsShape`]). `Array2::from(gradient.positions)` gives the gradient
//!   back as an `n × 3` array.
//!
//! # Current state / limitations
//! - Distances are the heat method's approximation (about 1 % mean error on a 2 562-vertex
//!   sphere at the default `t = h²`), not exact geodesics; they are not symmetric unless `symmetrize`.
//! - The VJP is exact for the computed distances; through the intrinsic flips it holds the
//!   flip sequence fixed. With [`Triangulation::Delaunay`] (the default) the distances are
//!   only piecewise smooth, jumping where the flips change (see [`HeatState::vjp`]);
//!   [`Triangulation::Fixed`] is smooth between re-triangulations, and jumps at each of them.
//! - [`Triangulation::Fixed`] follows one sequence of geometries per solver: a solver shared
//!   by unrelated shapes (a pool serving a batch) replays one shape's flips on another and
//!   re-triangulates often. Keep one solver per trajectory, or go back to one reference after
//!   every re-triangulation ([`HeatGeodesicSolver::set_reference_geometry`]), as limp-losses'
//!   `HeatGeodesicMetric::with_reference_geometry` does for a training set's template.
//! - Memory of [`HeatGeodesicSolver::forward`]: three `n × k` f64 arrays (distances, `U`, `Φ`),
//!   four with [`Boundary::Averaged`] on a mesh with boundary (and `U_D`). An all-pairs
//!   matrix of a 27 894-vertex mesh alone is 6.2 GB: callers with large meshes ask for source
//!   subsets ([`Sources::Vertices`]), for example in blocks written out one after the other.
//!   Where the distances or the kept panels cannot be allocated, the call returns
//!   [`HeatError::OutOfMemory`] rather than aborting the process.
//! - Mollification (on by default in robust mode) repairs flat or nearly flat faces; plain
//!   mode refuses a zero-area face. With geometry-central's conventions the distances agree
//!   with potpourri3d's to 0.01 percentage point of mean relative error on decimated FAUST
//!   meshes (README).
//! - Source points: the heat of a point of a face goes to the input face's corners and its
//!   in-face distances `d_j` are measured in the input face, also in robust mode (where the
//!   intrinsic triangulation has the same vertices but may have flipped that face); on the
//!   unit icosphere (n = 2 562) points inside faces have a mean relative error of 0.5 %. The
//!   barycentric coordinates are constants for the VJP (no gradient with respect to them).
//! - Several sources in one field: the shift makes the mean of `Φ − d` over the sources zero
//!   (geometry-central's choice), not the minimum, so a source whose `Φ` is below that mean is
//!   clamped at `0` with a small neighbourhood and one above it keeps a small positive value
//!   (0.0009 on the unit icosphere, `h` = 0.075). The field is within 1.6 % (mean) of the
//!   minimum of the single-source fields there, rounding off the crease where they meet.
//! - Point clouds: the local triangulations are used as a soup, without the intrinsic tufted
//!   cover and flips of geometry-central (about 1.0 % on an icosphere's points, 1.5 % on
//!   jittered ones); their VJP holds the neighbourhoods fixed.
#![deny(missing_docs)]

// The sparse Cholesky backends are internal: a caller picks one through
// `HeatOptions::backend` (`CholeskyBackend`, re-exported below) and never calls them.
mod cholesky;
mod connectivity;
mod error;
mod faces;
mod memory;
mod operators;
mod options;
mod point_cloud;
mod positions;
mod solver;
mod sources;

pub use cholesky::{CholeskyBackend, FactorizationError};
pub use error::{HeatError, HeatSystem};
pub use memory::gradient_buffer;
pub use options::{
    Boundary, DEFAULT_MOLLIFICATION, DistanceMatrix, HeatGradient, HeatOptions, PoissonShift,
    Sources, TimeStep, Triangulation,
};
pub use point_cloud::{
    PointCloudError, PointCloudHeatSolver, PointCloudOptions, PointCloudState,
    point_cloud_distances,
};
pub use positions::Positions;
pub use solver::{
    HeatGeodesicSolver, HeatState, distance_from, distance_from_points, geodesic_distances,
};
pub use sources::{BARYCENTRIC_TOLERANCE, SurfacePoint};

/// The README's example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
