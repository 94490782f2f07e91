//! The heat method on a point cloud without faces: geodesic distances through a Laplacian built
//! from the `k` nearest neighbours of every point, with their exact VJP with respect to the
//! point positions.
//!
//! This is based on: Sharp, Crane, "A Laplacian for Nonmanifold Triangle Meshes" (SGP 2020),
//! §5.6, and geometry-central's `PointCloudHeatSolver` (also potpourri3d's): the Laplacian of a
//! point cloud is that of the union of local triangulations, on which the mesh heat method of
//! Crane, Weischedel, Wardetzky, "Geodesics in Heat" (2013) runs unchanged.
//!
//! # The method
//! Built once, from reference positions ([`PointCloudHeatSolver::new`]):
//! 1. the `k` nearest neighbours of every point (a k-d tree, ties by index);
//! 2. per point, the tangent plane of its neighbours (PCA: the two principal directions of
//!    their offsets), the neighbours projected to it, and the fan of triangles around the point
//!    in the 2-D Delaunay triangulation of that neighbourhood (triangles with a corner wider
//!    than 170° in 3-D are left out: they span a gap at the cloud's boundary);
//! 3. the union of all fans, as a triangle soup: a triangle contributed by `m` points appears
//!    `m` times (once per point whose fan has it), the weight Sharp and Crane give it before
//!    dividing the whole Laplacian by 3 (a global factor that the heat method does not see,
//!    see below).
//!
//! Per geometry, the mesh heat method in plain mode on that soup, with the positions handed in:
//! `S`, `M`, the hat gradients and the areas are those of the soup's triangles in 3-D (their
//! edge lengths `|x_a − x_b|`), `t = c·h²` with `h` the mean length of the soup's distinct
//! edges. Scaling `S`, `M` and the areas together by 3 changes `U` by `1/3`, which the
//! normalization removes, and `B` and `P` by 3 each (but for the Poisson shift, which becomes a
//! third as large against them: immaterial at `δ = 1e-6`), so the distances are those of the
//! Sharp–Crane weights.
//!
//! # Fixed structure, smooth distances
//! Neighbourhoods, tangent planes and fans are discrete choices: they are made once, from the
//! reference positions, and kept for every later geometry, as [`crate::HeatGeodesicSolver::new`]
//! keeps the faces. For that fixed soup the distances are a smooth function of the positions
//! (wherever its triangles stay non-degenerate), and [`PointCloudState::vjp`] is their exact
//! derivative; it does not see how the neighbourhoods would change if they were rebuilt from
//! the moved points. Build a new solver when the points have moved far.
//!
//! # Differences from geometry-central
//! geometry-central mollifies the soup, builds its intrinsic tufted cover and flips that to
//! intrinsic Delaunay, so that every cotan weight is non-negative. This crate's intrinsic flips
//! need a manifold mesh, so the soup is used as it is: a local Delaunay fan has few obtuse
//! triangles, and the 170° rule removes the hull slivers that would carry large negative
//! weights. `S` stays positive semi-definite either way (a sum of per-triangle PSD matrices).

mod local_triangulation;
mod neighbours;

use crate::options::Boundary;
use crate::{
    DistanceMatrix, HeatError, HeatGeodesicSolver, HeatOptions, HeatState, Positions, Sources,
};
use local_triangulation::{local_triangles, soup_topology};
use neighbours::KdTree;
use rayon::prelude::*;

/// Two points closer than this, relative to the distance from the first to its `k`-th
/// nearest neighbour, are coincident: the triangles between them would have edges of rounding
/// size, and no tangent plane separates them.
const COINCIDENT_TOLERANCE: f64 = 1e-9;

/// Options of the point-cloud heat method.
///
/// Build with `PointCloudOptions { neighbours: 20, ..Default::default() }`.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloudOptions {
    /// `k`, the neighbours of each point that its local triangulation is built from (default
    /// 30, as geometry-central). More neighbours cost time only: the Delaunay fan uses the
    /// nearest few, and the rest only confirm that no closer point was missed.
    pub neighbours: usize,
    /// The heat method's options. Must be plain mode (`robust: false`: intrinsic flips need a
    /// manifold mesh) with [`Boundary::Neumann`] (a point cloud has no boundary edges for the
    /// Dirichlet heat); the default sets `robust: false`.
    pub heat: HeatOptions,
}

impl Default for PointCloudOptions {
    fn default() -> Self {
        Self { neighbours: 30, heat: HeatOptions { robust: false, ..HeatOptions::default() } }
    }
}

impl PointCloudOptions {
    /// Checks every field's domain.
    pub fn validate(&self) -> Result<(), PointCloudError> {
        let invalid = |name, reason: &str| {
            Err(PointCloudError::InvalidOption { name, reason: reason.to_string() })
        };
        if self.neighbours < 2 {
            return invalid("neighbours", "must be at least 2 (two neighbours make one triangle)");
        }
        if self.heat.robust {
            return invalid(
                "heat.robust",
                "must be false: the intrinsic Delaunay flips need a manifold mesh, and the local \
                 triangulations of a point cloud are a triangle soup",
            );
        }
        if self.heat.boundary != Boundary::Neumann {
            return invalid("heat.boundary", "must be Boundary::Neumann for a point cloud");
        }
        self.heat.validate().map_err(PointCloudError::from)
    }
}

/// Everything that can go wrong computing heat geodesics on a point cloud or their gradient.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PointCloudError {
    /// The cloud has fewer than `neighbours + 1` points.
    #[error("{num_points} points are too few for {neighbours} neighbours each")]
    TooFewPoints {
        /// Points handed in.
        num_points: usize,
        /// The `neighbours` option.
        neighbours: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("point {point} has a non-finite coordinate")]
    NonFinitePoint {
        /// The point index.
        point: usize,
    },
    /// Two points coincide (closer than 1e-9 times the distance from `point` to its farthest
    /// neighbour).
    #[error("points {point} and {other} coincide; merge or remove duplicates")]
    CoincidentPoints {
        /// The first point (in index order) that has a coincident neighbour.
        point: usize,
        /// That neighbour.
        other: usize,
    },
    /// The point's local triangulation has no triangle: its neighbours lie (nearly) on one line
    /// through it, or every candidate triangle has a corner wider than 170°.
    #[error("point {point} has a degenerate neighbourhood: its neighbours are (nearly) collinear")]
    DegenerateNeighbourhood {
        /// The point index.
        point: usize,
    },
    /// A triangle of the local triangulations (fixed at construction) has no area at the
    /// positions handed in.
    #[error("local triangle {triangle} (points {points:?}) is degenerate at these positions")]
    DegenerateTriangle {
        /// Index into [`PointCloudHeatSolver::triangles`].
        triangle: usize,
        /// Its points.
        points: [u32; 3],
    },
    /// The positions do not match the solver's point count.
    #[error("expected {expected} points, got {found}")]
    PointCountMismatch {
        /// Points of the solver's cloud.
        expected: usize,
        /// Points handed in.
        found: usize,
    },
    /// An option is out of its domain.
    #[error("invalid option `{name}`: {reason}")]
    InvalidOption {
        /// The option's field name.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The heat method on the local triangulations failed (a factorization, memory, the
    /// sources, the shape or values of an incoming gradient).
    #[error(transparent)]
    Heat(HeatError),
}

impl From<HeatError> for PointCloudError {
    fn from(error: HeatError) -> Self {
        match error {
            HeatError::InvalidOption { name, reason } => {
                PointCloudError::InvalidOption { name, reason }
            }
            HeatError::PositionCountMismatch { expected, found } => {
                PointCloudError::PointCountMismatch { expected, found }
            }
            HeatError::NonFinitePosition { vertex } => {
                PointCloudError::NonFinitePoint { point: vertex }
            }
            other => PointCloudError::Heat(other),
        }
    }
}

/// Heat-method geodesic distances on one point cloud's neighbourhood structure, reused across
/// geometries: the neighbourhoods and local triangulations are built once from reference
/// positions (see the module docs), and each call with new positions refactors numerically.
#[derive(Debug)]
pub struct PointCloudHeatSolver {
    neighbours: usize,
    /// `neighbours` indices per point, nearest first.
    neighbourhoods: Vec<u32>,
    /// The union of the local triangulations, each point's fan after the previous point's.
    triangles: Vec<[u32; 3]>,
    solver: HeatGeodesicSolver,
}

impl PointCloudHeatSolver {
    /// Finds the neighbourhoods of `points` and their local triangulations, and sets up the heat
    /// method on them (the connected components of the soup, its sparsity pattern). About
    /// `O(n (log n + k²))`, in parallel over the points. `points` are `f64` or `f32` triples
    /// (see [`Positions`]), here and in every method below.
    ///
    /// # Errors
    /// [`PointCloudError::InvalidOption`], [`PointCloudError::TooFewPoints`],
    /// [`PointCloudError::NonFinitePoint`], [`PointCloudError::CoincidentPoints`],
    /// [`PointCloudError::DegenerateNeighbourhood`] (each naming the first offending point);
    /// [`PointCloudError::Heat`] with [`HeatError::PositionsShape`] for an array of points that
    /// is not `n × 3`.
    pub fn new<P: Positions + ?Sized>(
        points: &P,
        options: PointCloudOptions,
    ) -> Result<Self, PointCloudError> {
        options.validate()?;
        let points = points.to_f64_positions().map_err(PointCloudError::Heat)?;
        let points: &[[f64; 3]] = &points;
        let k = options.neighbours;
        let num_points = points.len();
        if num_points < k + 1 {
            return Err(PointCloudError::TooFewPoints { num_points, neighbours: k });
        }
        if let Some(point) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(PointCloudError::NonFinitePoint { point });
        }
        let build = || -> Result<(Vec<u32>, Vec<[u32; 3]>), PointCloudError> {
            // === Neighbourhoods
            let tree = KdTree::new(points);
            let found: Vec<Vec<(f64, u32)>> =
                (0..num_points as u32).into_par_iter().map(|i| tree.nearest(i, k)).collect();
            for (point, nearest) in found.iter().enumerate() {
                let (closest, other) = nearest[0];
                let farthest = nearest[k - 1].0;
                if closest <= COINCIDENT_TOLERANCE * COINCIDENT_TOLERANCE * farthest {
                    return Err(PointCloudError::CoincidentPoints { point, other: other as usize });
                }
            }
            let neighbourhoods: Vec<u32> =
                found.iter().flat_map(|nearest| nearest.iter().map(|&(_, j)| j)).collect();
            // === Local triangulations
            let fans: Vec<Vec<[u32; 3]>> = (0..num_points)
                .into_par_iter()
                .map(|i| local_triangles(points, i as u32, &neighbourhoods[i * k..(i + 1) * k]))
                .collect();
            if let Some(point) = fans.iter().position(Vec::is_empty) {
                return Err(PointCloudError::DegenerateNeighbourhood { point });
            }
            Ok((neighbourhoods, fans.concat()))
        };
        let (neighbourhoods, triangles) = match options.heat.threads {
            0 => build()?,
            threads => rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| PointCloudError::InvalidOption {
                    name: "heat.threads",
                    reason: e.to_string(),
                })?
                .install(build)?,
        };
        // === The heat method on the soup
        let topology = soup_topology(&triangles);
        let solver = HeatGeodesicSolver::from_triangle_soup(
            num_points,
            triangles.clone(),
            topology,
            options.heat,
        )?;
        Ok(Self { neighbours: k, neighbourhoods, triangles, solver })
    }

    /// Number of points.
    pub fn num_points(&self) -> usize {
        self.solver.num_vertices()
    }

    /// The heat options.
    pub fn heat_options(&self) -> &HeatOptions {
        self.solver.options()
    }

    /// The `k` nearest neighbours of `point` in the reference positions, nearest first.
    ///
    /// # Panics
    /// If `point` is not a point of the cloud.
    pub fn neighbourhood(&self, point: usize) -> &[u32] {
        &self.neighbourhoods[point * self.neighbours..(point + 1) * self.neighbours]
    }

    /// The union of the local triangulations: the triangle soup the operators are built on,
    /// point by point, `[point, a, b]` for each triangle of `point`'s fan (repeats included).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Heat time step `t` of the current geometry, if any.
    pub fn time_step(&self) -> Option<f64> {
        self.solver.time_step()
    }

    /// Builds the operators of `points` on the fixed local triangulations and factors them,
    /// so that [`PointCloudHeatSolver::solve`] can follow.
    ///
    /// # Errors
    /// [`PointCloudError::PointCountMismatch`], [`PointCloudError::NonFinitePoint`],
    /// [`PointCloudError::DegenerateTriangle`], [`PointCloudError::Heat`] (factorization).
    pub fn prefactor<P: Positions + ?Sized>(&mut self, points: &P) -> Result<(), PointCloudError> {
        self.solver.prefactor(points).map_err(|error| self.point_error(error))
    }

    /// Distances from `sources` (point indices) with the operators of the last
    /// [`PointCloudHeatSolver::prefactor`] (or `distances` / `forward`) call.
    ///
    /// # Errors
    /// [`PointCloudError::Heat`]: nothing factored yet, a source out of range, out of memory.
    pub fn solve(&self, sources: &Sources) -> Result<DistanceMatrix, PointCloudError> {
        self.solver.solve(sources).map_err(|error| self.point_error(error))
    }

    /// Distances from `sources` (point indices) with these positions: non-negative, and
    /// `f64::INFINITY` between points of different components of the local triangulations
    /// (clusters that no neighbourhood joins).
    ///
    /// # Errors
    /// Those of [`PointCloudHeatSolver::prefactor`] and [`PointCloudHeatSolver::solve`].
    pub fn distances<P: Positions + ?Sized>(
        &mut self,
        points: &P,
        sources: &Sources,
    ) -> Result<DistanceMatrix, PointCloudError> {
        self.solver.distances(points, sources).map_err(|error| self.point_error(error))
    }

    /// Distances (as [`PointCloudHeatSolver::distances`]) and the state needed for their
    /// vector-Jacobian product.
    ///
    /// # Errors
    /// Those of [`PointCloudHeatSolver::distances`].
    pub fn forward<P: Positions + ?Sized>(
        &mut self,
        points: &P,
        sources: &Sources,
    ) -> Result<(DistanceMatrix, PointCloudState), PointCloudError> {
        let (distances, state) =
            self.solver.forward(points, sources).map_err(|error| self.point_error(error))?;
        Ok((distances, PointCloudState { state }))
    }

    /// A heat-method error in the terms of the cloud.
    fn point_error(&self, error: HeatError) -> PointCloudError {
        match error {
            HeatError::DegenerateFace { face } => {
                PointCloudError::DegenerateTriangle { triangle: face, points: self.triangles[face] }
            }
            other => PointCloudError::from(other),
        }
    }
}

/// One-off distances on a point cloud: builds a [`PointCloudHeatSolver`] from `points`,
/// factors, solves.
///
/// # Errors
/// Those of [`PointCloudHeatSolver::new`] and [`PointCloudHeatSolver::distances`].
pub fn point_cloud_distances<P: Positions + ?Sized>(
    points: &P,
    sources: &Sources,
    options: &PointCloudOptions,
) -> Result<DistanceMatrix, PointCloudError> {
    let points = points.to_f64_positions().map_err(PointCloudError::Heat)?;
    PointCloudHeatSolver::new(&points[..], options.clone())?.distances(&points[..], sources)
}

/// Everything the backward pass of [`PointCloudHeatSolver::forward`] needs (that of the heat
/// method on the local triangulations: see [`HeatState`] for its memory).
#[derive(Debug)]
pub struct PointCloudState {
    state: HeatState,
}

impl PointCloudState {
    /// The sources of the forward pass (rows of the distances).
    pub fn sources(&self) -> &[u32] {
        self.state.sources()
    }

    /// Vector-Jacobian product: given `distances_bar = ∂L/∂D` (the row-major layout of
    /// [`DistanceMatrix::values`]), returns `∂L/∂x_i` for every point. Exact for the fixed
    /// neighbourhoods and local triangulations (including the dependence of `t` on the
    /// positions); distances clamped at zero and infinite ones are constants, and their entries
    /// of `distances_bar` are ignored.
    ///
    /// # Errors
    /// [`PointCloudError::Heat`] with [`HeatError::GradientShapeMismatch`],
    /// [`HeatError::NonFiniteGradient`] or [`HeatError::NonFiniteResult`].
    pub fn vjp(&self, distances_bar: &[f64]) -> Result<Vec<[f64; 3]>, PointCloudError> {
        Ok(self.state.vjp(distances_bar).map_err(PointCloudError::Heat)?.positions)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 7 × 7 lattice of unit spacing, lifted onto a gentle paraboloid.
    fn bowl() -> Vec<[f64; 3]> {
        (0..49)
            .map(|v| {
                let (x, y) = ((v % 7) as f64 - 3.0, (v / 7) as f64 - 3.0);
                [x, y, 0.05 * (x * x + y * y)]
            })
            .collect()
    }

    #[test]
    fn every_point_is_in_its_own_triangles_and_the_soup_is_one_component() {
        let points = bowl();
        let options = PointCloudOptions { neighbours: 12, ..Default::default() };
        let mut solver = PointCloudHeatSolver::new(&points, options).unwrap();
        let mut own = vec![0; points.len()];
        for t in solver.triangles() {
            own[t[0] as usize] += 1;
        }
        assert!(own.iter().all(|&count| count >= 1), "{own:?}");
        // The centre's axis neighbours, then its diagonal ones, each tie by index.
        assert_eq!(solver.neighbourhood(24)[..8], [17, 23, 25, 31, 16, 18, 30, 32]);
        let distances = solver.distances(&points, &Sources::Vertices(vec![0])).unwrap();
        assert!(distances.values.iter().all(|d| d.is_finite()), "one component");
    }

    #[test]
    fn the_structure_does_not_depend_on_the_number_of_threads() {
        let points = bowl();
        let build = |threads| {
            let heat = HeatOptions { robust: false, threads, ..Default::default() };
            let options = PointCloudOptions { neighbours: 10, heat };
            let solver = PointCloudHeatSolver::new(&points, options).unwrap();
            (solver.neighbourhoods.clone(), solver.triangles.clone())
        };
        assert_eq!(build(1), build(2));
    }
}
