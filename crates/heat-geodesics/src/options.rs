//! Options, sources and the shapes of the results.

use crate::HeatError;
use crate::cholesky::CholeskyBackend;

/// How the heat time step `t` is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum TimeStep {
    /// `t = c·h²`, `h` = mean edge length of the input mesh (recomputed from every geometry,
    /// and differentiated). Crane et al. recommend `c = 1`. The convention of this crate before
    /// [`TimeStep::IntrinsicCoefficient`] became the default, and of limp's training targets.
    Coefficient(f64),
    /// `t = c·h²`, `h` = mean edge length of the triangulation the operators are built on: in
    /// robust mode the intrinsic Delaunay one, after mollification and flips (geometry-central's
    /// and potpourri3d's convention); in plain mode the input mesh (then the same as
    /// [`TimeStep::Coefficient`]). Flips shorten the long edges of obtuse triangles, so this
    /// `h` is the smaller of the two on such meshes. Recomputed from every geometry and
    /// differentiated, through the flips.
    IntrinsicCoefficient(f64),
    /// A fixed `t`, in squared length units.
    Absolute(f64),
}

/// Boundary condition of the heat step `U = (M + tS)⁻¹ E` on a mesh with boundary. Closed
/// meshes have no boundary, and every choice gives the same distances there.
///
/// This is based on: Crane, Weischedel, Wardetzky, "Geodesics in Heat" (2013), §3.2.4.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Boundary {
    /// Zero normal derivative, the natural condition of the cotan operators (the default):
    /// heat is reflected at the boundary, so near it the isolines bend to meet it at right
    /// angles and distances along the boundary come out too short or too long.
    #[default]
    Neumann,
    /// The mean `U = (U_N + U_D)/2` of the Neumann heat `U_N` and the heat `U_D` with zero
    /// (Dirichlet) values on the boundary vertices, which Crane et al. recommend: it lowers the
    /// error near the boundary. One more factorization per geometry (of `M + tS` on the
    /// interior vertices), one more heat solve per source, and one more `n × k` array kept by
    /// [`crate::HeatGeodesicSolver::forward`]. A source on the boundary has `U_D = 0`.
    Averaged,
}

/// Which intrinsic triangulation robust mode builds the operators on, from one geometry to the
/// next. Plain mode (`robust: false`) always uses the input triangulation, which is smooth in
/// the positions already; this choice has no effect there.
///
/// This is based on: Sharp, Soliman, Crane, "Navigating Intrinsic Triangulations" (SIGGRAPH
/// 2019); the replay of a flip sequence is this crate's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Triangulation {
    /// The intrinsic Delaunay triangulation of every geometry, flipped from its own edge
    /// lengths (the default): the most accurate operators, but the flips are chosen from the
    /// geometry, so the distances jump where a move of the positions changes them (see
    /// [`crate::HeatState::vjp`]).
    #[default]
    Delaunay,
    /// One triangulation kept along a sequence of geometries, for optimization, training and
    /// shape completion: the flips of a reference geometry (the first one the solver factors,
    /// or [`crate::HeatGeodesicSolver::set_reference_geometry`]) are replayed on the edge
    /// lengths of every later geometry, in the same order, so the distances are smooth in the
    /// positions and [`crate::HeatState::vjp`] is their derivative across what would be a flip
    /// change of [`Triangulation::Delaunay`]. When a replayed triangle would be invalid (a
    /// flip's quad no longer convex, or a triangle, flipped or not, thinner than
    /// [`mesh_calculus::REPLAY_MARGIN`]), the geometry is flipped to Delaunay afresh and
    /// becomes the new reference ([`crate::HeatGeodesicSolver::num_retriangulations`] counts
    /// those). On the reference geometry itself the result is that of `Delaunay`, bit for bit;
    /// away from it the replayed triangulation is no longer Delaunay, and its accuracy drifts
    /// from robust mode's towards plain mode's as the geometry does.
    Fixed,
}

/// The shift `P = S + R` that makes the Poisson system of step 4 definite: the cotan stiffness
/// `S` alone is singular (it annihilates constants). The right-hand side sums to zero, so `R`
/// leaves the constant part alone and scales each other eigencomponent of the solution by
/// `λ / (λ + r)`: the distances shrink, most in their smoothest part, by about `r / λ₁`
/// relative (`λ₁` the first nonzero eigenvalue of `S` against `R`'s weights). Both choices are
/// invariant under a scaling of the mesh (cotangents are dimensionless).
///
/// That shrinking is a bias, whose sign of effect on the error depends on the mesh: on the
/// decimated FAUST scans of the crate README's accuracy table (`t = h²`, where the heat method
/// overestimates) `Identity(1e-6)` gives 2.556 % and 1.900 % where `Mass(1e-6)` gives 2.566 %
/// and 1.919 %; on icospheres (40 sampled sources against great circles) it is the other way,
/// and grows with the vertex count: 1.047 % against 1.040 % at 2 562 vertices, 0.728 % against
/// 0.615 % at 40 962. Prefer `Mass` for meshes of more than about 10 000 vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum PoissonShift {
    /// `R = δ I` (the default, `δ = 1e-6`: geometry-central's robust heat method on a manifold
    /// mesh). The same shift at every vertex, so the perturbation, about `δ n / (λ₁ A)` relative
    /// with `λ₁` the first nonzero Laplace–Beltrami eigenvalue and `A` the area (`λ₁ A ≈ 25` on a
    /// sphere), grows with the vertex count `n`: 4e-5 at 1 000 vertices, 4e-3 at 100 000.
    /// potpourri3d, which builds a general (not manifold) geometry-central mesh, runs the method
    /// on the intrinsic tufted cover, where every face counts twice: its distances are those of
    /// `Identity(5e-7)`, to rounding (`tests/potpourri3d.rs`: 2.5e-14 relative).
    Identity(f64),
    /// `R = (δ / A) M`, `A` = total area, `M` the lumped mass: a perturbation of about
    /// `δ / (λ₁ A)` relative at any resolution (4e-8 for `δ = 1e-6` on a sphere). The crate's
    /// convention before `Identity` became the default, and that of limp's training targets.
    /// Differentiated (through `M` and `A`).
    Mass(f64),
}

impl Default for PoissonShift {
    fn default() -> Self {
        PoissonShift::Identity(1e-6)
    }
}

impl PoissonShift {
    /// `(r, s)` of `R = r I + s M` for a mesh of total area `A` (one of the two is zero).
    pub(crate) fn coefficients(self, total_area: f64) -> (f64, f64) {
        match self {
            PoissonShift::Identity(delta) => (delta, 0.0),
            PoissonShift::Mass(delta) => (0.0, delta / total_area),
        }
    }
}

/// The default [`HeatOptions::mollification`]: geometry-central's robust heat method mollifies
/// with `δ = 1e-5 ·` mean edge length.
pub const DEFAULT_MOLLIFICATION: f64 = 1e-5;

/// Options of the heat method. Build with `HeatOptions { robust: false, ..Default::default() }`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatOptions {
    /// Heat time step (default `IntrinsicCoefficient(1.0)`).
    pub time_step: TimeStep,
    /// Normalization `Y = Γ / sqrt(|Γ|² + ε²)` of the heat gradient Γ. Default `0`: the exact
    /// unit field, with `Y = 0` where Γ is exactly zero. A positive ε smooths the
    /// normalization where `|Γ| ≲ ε`; since Γ scales like `1/s³` when the mesh is scaled by `s`,
    /// a fixed ε breaks scale equivariance.
    pub epsilon: f64,
    /// Intrinsic Delaunay triangulation by edge flips before building the operators (default
    /// `true`). Plain cotan operators give large errors on meshes with obtuse triangles.
    pub robust: bool,
    /// Relative margin of the intrinsic mollification in robust mode (Sharp & Crane 2020, §4.5):
    /// before flipping, every edge length grows by the smallest `ε ≥ 0` that makes each face
    /// satisfy the triangle inequality with margin `δ = mollification · mean edge length`, so
    /// that near-degenerate faces keep bounded cotangents (default `1e-5`, as geometry-central's
    /// robust heat method; `0` turns it off; no effect in plain mode). A mesh whose faces all
    /// satisfy the margin gets `ε = 0` and is unchanged bit for bit; `ε` is differentiated.
    pub mollification: f64,
    /// In robust mode, whether the flips are chosen afresh for every geometry or replayed from
    /// a reference geometry (default [`Triangulation::Delaunay`]; see [`Triangulation`]).
    pub triangulation: Triangulation,
    /// The shift that makes the Poisson system definite (default
    /// `PoissonShift::Identity(1e-6)`, geometry-central's; see [`PoissonShift`]).
    pub poisson_shift: PoissonShift,
    /// Return `(D + Dᵀ)/2` (needs `Sources::All`; default `false`).
    pub symmetrize: bool,
    /// Right-hand sides solved together in one panel (default 32: one SIMD panel of the
    /// solve kernel; memory per worker ≈ 5 · 8 · n · chunk_columns bytes).
    pub chunk_columns: usize,
    /// Worker threads for the column panels; `0` = rayon's global pool (default).
    pub threads: usize,
    /// Sparse Cholesky backend (default faer).
    pub backend: CholeskyBackend,
    /// Boundary condition of the heat step on meshes with boundary (default
    /// [`Boundary::Neumann`]; no effect on closed meshes).
    pub boundary: Boundary,
}

impl Default for HeatOptions {
    fn default() -> Self {
        Self {
            time_step: TimeStep::IntrinsicCoefficient(1.0),
            epsilon: 0.0,
            robust: true,
            mollification: DEFAULT_MOLLIFICATION,
            triangulation: Triangulation::Delaunay,
            poisson_shift: PoissonShift::default(),
            symmetrize: false,
            chunk_columns: 32,
            threads: 0,
            backend: CholeskyBackend::Faer,
            boundary: Boundary::Neumann,
        }
    }
}

impl HeatOptions {
    /// Checks every field's domain.
    pub fn validate(&self) -> Result<(), HeatError> {
        let invalid =
            |name, reason: &str| Err(HeatError::InvalidOption { name, reason: reason.to_string() });
        match self.time_step {
            TimeStep::Coefficient(c)
            | TimeStep::IntrinsicCoefficient(c)
            | TimeStep::Absolute(c)
                if !(c.is_finite() && c > 0.0) =>
            {
                return invalid("time_step", "must be finite and positive");
            }
            _ => {}
        }
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0) {
            return invalid("epsilon", "must be finite and non-negative");
        }
        if !(self.mollification.is_finite() && self.mollification >= 0.0) {
            return invalid("mollification", "must be finite and non-negative");
        }
        let (PoissonShift::Identity(delta) | PoissonShift::Mass(delta)) = self.poisson_shift;
        if !(delta.is_finite() && delta > 0.0) {
            return invalid("poisson_shift", "must be finite and positive");
        }
        if self.chunk_columns == 0 {
            return invalid("chunk_columns", "must be at least 1");
        }
        Ok(())
    }
}

/// Which vertices distances are measured from, one row of distances per source vertex.
///
/// Points inside faces and the distance to the nearest of a set of sources are
/// [`crate::SurfacePoint`]s, taken by [`crate::HeatGeodesicSolver::distance_from_points`],
/// [`crate::HeatGeodesicSolver::solve_points`] and [`crate::HeatGeodesicSolver::forward_points`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sources {
    /// Every vertex, in order: the all-pairs matrix.
    All,
    /// These vertices, in this order (repeats allowed).
    Vertices(Vec<u32>),
}

impl Sources {
    /// The source list for a mesh of `num_vertices` vertices.
    pub(crate) fn resolve(&self, num_vertices: usize) -> Result<Vec<u32>, HeatError> {
        match self {
            Sources::All => Ok((0..num_vertices as u32).collect()),
            Sources::Vertices(list) => {
                if let Some(&bad) = list.iter().find(|&&s| s as usize >= num_vertices) {
                    return Err(HeatError::SourceOutOfRange { source_vertex: bad, num_vertices });
                }
                Ok(list.clone())
            }
        }
    }
}

/// Distances from each source to every vertex, row-major: `values[r * num_vertices + v]` is
/// the distance from `sources[r]` to vertex `v`.
///
/// Every value is `≥ 0` (exactly `0` at the source, negative heat-method values clamped at
/// `0`) and finite, except `f64::INFINITY` between vertices of different connected components
/// of the mesh (see the crate docs for what the gradient does with those).
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceMatrix {
    /// The source of each row.
    pub sources: Vec<u32>,
    /// Number of columns.
    pub num_vertices: usize,
    /// `sources.len() × num_vertices` values.
    pub values: Vec<f64>,
}

impl DistanceMatrix {
    /// Row `r`: distances from `sources[r]`.
    pub fn row(&self, r: usize) -> &[f64] {
        &self.values[r * self.num_vertices..(r + 1) * self.num_vertices]
    }

    /// Distance from `sources[r]` to vertex `v`.
    pub fn get(&self, r: usize, v: usize) -> f64 {
        self.values[r * self.num_vertices + v]
    }
}

/// Gradient of a scalar loss with respect to the inputs of the forward pass.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatGradient {
    /// `∂L/∂x_i`, one per vertex.
    pub positions: Vec<[f64; 3]>,
    /// `∂L/∂ℓ_e` for the input edges, in `mesh_calculus::EdgeTopology` order (the positions'
    /// gradient is this one pushed through `ℓ_e = |x_a − x_b|`).
    pub edge_lengths: Vec<f64>,
}
