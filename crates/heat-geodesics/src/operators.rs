//! The operators of one geometry: the (possibly intrinsically flipped) triangulation, its
//! per-face quantities, the values of `S`, `M`, `H = M + tS`, `P = S + (δ/A)M`, and the two
//! factorizations (three with the Dirichlet heat `H_D` of [`crate::Boundary::Averaged`]); plus
//! the reverse of their construction, from matrix bars to edge lengths.

use crate::cholesky::{CholeskyBackend, SpdFactorization, SymmetricPattern};
use crate::error::{HeatError, HeatSystem};
use crate::faces::{FaceBars, FaceData};
use crate::options::{HeatOptions, TimeStep};
use mesh_calculus::{
    EdgeTopology, IntrinsicDelaunay, IntrinsicMollification, LaplacianAssembly, REPLAY_MARGIN,
    corner_cotans, corner_cotans_vjp, corner_lengths_from_edges, corner_lengths_from_edges_vjp,
    face_areas, face_areas_vjp, face_hat_gradients, face_hat_gradients_vjp, lumped_mass,
    lumped_mass_vjp, validate_corner_lengths,
};
use std::sync::Arc;

/// A sparsity pattern with its symbolic factorizations, reused while the connectivity of the
/// operators' triangulation stays the same.
#[derive(Debug)]
pub(crate) struct PatternCache {
    /// Faces the pattern was built from.
    pub faces: Vec<[u32; 3]>,
    pub assembly: Arc<LaplacianAssembly>,
    pub heat: Box<dyn SpdFactorization>,
    pub poisson: Box<dyn SpdFactorization>,
    /// `inverse[old] = new` of the factorizations' shared row order: the panels of the
    /// pipeline store vertex `v` in row `inverse[v]`, so the solves need no permuting.
    pub inverse: Arc<[usize]>,
    /// The face order of the panel kernels, `panel_face_order[position] = face`: sorted by
    /// the faces' first row in the panels, so the kernels sweep the panels' rows in order.
    pub panel_face_order: Arc<[u32]>,
    /// `faces` in that order, renumbered into the panels' rows (`inverse[v]` for each corner).
    pub panel_faces: Arc<[[u32; 3]]>,
    /// The pattern by panel columns (`inverse[j]` in order): offsets, panel rows and slots of
    /// the entries (for the outer products of the backward, which then sweep panel rows in
    /// order).
    pub panel_col_offsets: Arc<[usize]>,
    pub panel_rows: Arc<[u32]>,
    pub panel_slots: Arc<[u32]>,
    /// The Dirichlet heat system of [`crate::Boundary::Averaged`] on a mesh with boundary.
    pub dirichlet: Option<DirichletSystem>,
}

/// `H_D`: the heat matrix `H = M + tS` with the off-diagonal entries of the boundary rows and
/// columns set to zero. Its interior block is that of `H` and its boundary rows are decoupled,
/// so with zero right-hand sides on the boundary `H_D⁻¹` solves the heat step with zero
/// (Dirichlet) boundary values on `H`'s pattern, sharing `H`'s symbolic analysis. Keeping the
/// boundary diagonal of `H` (rather than 1) keeps the pivots of the scale of the others.
#[derive(Debug)]
pub(crate) struct DirichletSystem {
    pub factorization: Box<dyn SpdFactorization>,
    /// Slots of `H`'s pattern that are zero in `H_D`.
    pub zeroed_slots: Arc<[u32]>,
    /// Whether each panel row (`inverse[v]`) is a boundary vertex.
    pub panel_boundary: Arc<[bool]>,
}

impl DirichletSystem {
    fn fresh(&self) -> Self {
        Self {
            factorization: self.factorization.fresh(),
            zeroed_slots: Arc::clone(&self.zeroed_slots),
            panel_boundary: Arc::clone(&self.panel_boundary),
        }
    }
}

impl PatternCache {
    /// The pattern of `faces` analysed for `backend`; with `boundary` (the boundary vertices,
    /// for [`crate::Boundary::Averaged`]), also the Dirichlet heat system.
    pub fn new(
        num_vertices: usize,
        faces: &[[u32; 3]],
        backend: CholeskyBackend,
        boundary: Option<&[bool]>,
    ) -> Result<Self, HeatError> {
        let assembly =
            LaplacianAssembly::try_new(num_vertices, faces).map_err(HeatError::from_input)?;
        let pattern = SymmetricPattern {
            num_rows: num_vertices,
            col_offsets: assembly.col_offsets(),
            row_indices: assembly.row_indices(),
        };
        let heat = backend
            .analyze(pattern)
            .map_err(|error| HeatError::Factorization { system: HeatSystem::Heat, error })?;
        let poisson = heat.fresh();
        debug_assert_eq!(heat.ordering(), poisson.ordering(), "fresh shares the ordering");
        let mut inverse = vec![0; num_vertices];
        match heat.ordering() {
            Some(forward) => forward.iter().enumerate().for_each(|(new, &old)| inverse[old] = new),
            None => inverse.iter_mut().enumerate().for_each(|(v, new)| *new = v),
        }
        let renumbered: Vec<[u32; 3]> =
            faces.iter().map(|face| face.map(|v| inverse[v as usize] as u32)).collect();
        let mut panel_face_order: Vec<u32> = (0..faces.len() as u32).collect();
        panel_face_order.sort_by_key(|&f| renumbered[f as usize].iter().min().copied());
        let panel_faces = panel_face_order.iter().map(|&f| renumbered[f as usize]).collect();
        let (col_offsets, row_indices) = (assembly.col_offsets(), assembly.row_indices());
        let mut forward = vec![0; num_vertices];
        inverse.iter().enumerate().for_each(|(old, &new)| forward[new] = old);
        let mut panel_col_offsets = Vec::with_capacity(num_vertices + 1);
        let (mut panel_rows, mut panel_slots) = (Vec::new(), Vec::new());
        panel_col_offsets.push(0);
        for &old in &forward {
            for slot in col_offsets[old]..col_offsets[old + 1] {
                panel_rows.push(inverse[row_indices[slot]] as u32);
                panel_slots.push(slot as u32);
            }
            panel_col_offsets.push(panel_rows.len());
        }
        let dirichlet = boundary.map(|boundary| {
            let mut zeroed_slots = Vec::new();
            for column in 0..num_vertices {
                for slot in col_offsets[column]..col_offsets[column + 1] {
                    let row = row_indices[slot];
                    if row != column && (boundary[row] || boundary[column]) {
                        zeroed_slots.push(slot as u32);
                    }
                }
            }
            DirichletSystem {
                factorization: heat.fresh(),
                zeroed_slots: zeroed_slots.into(),
                panel_boundary: forward.iter().map(|&old| boundary[old]).collect(),
            }
        });
        Ok(Self {
            faces: faces.to_vec(),
            assembly: Arc::new(assembly),
            heat,
            poisson,
            inverse: inverse.into(),
            panel_face_order: panel_face_order.into(),
            panel_faces,
            panel_col_offsets: panel_col_offsets.into(),
            panel_rows: panel_rows.into(),
            panel_slots: panel_slots.into(),
            dirichlet,
        })
    }

    /// A cache for the same pattern whose factorizations can be refilled while `self`'s are
    /// still in use (the symbolic analysis is shared).
    pub fn fresh(&self) -> Self {
        Self {
            faces: self.faces.clone(),
            assembly: Arc::clone(&self.assembly),
            heat: self.heat.fresh(),
            poisson: self.poisson.fresh(),
            inverse: Arc::clone(&self.inverse),
            panel_face_order: Arc::clone(&self.panel_face_order),
            panel_col_offsets: Arc::clone(&self.panel_col_offsets),
            panel_rows: Arc::clone(&self.panel_rows),
            panel_slots: Arc::clone(&self.panel_slots),
            panel_faces: Arc::clone(&self.panel_faces),
            dirichlet: self.dirichlet.as_ref().map(DirichletSystem::fresh),
        }
    }
}

/// Everything the forward pass built from one geometry and the backward pass needs again.
#[derive(Debug)]
pub(crate) struct Operators {
    pub num_vertices: usize,
    /// `#E` of the input (unchanged by flips).
    pub num_input_edges: usize,
    /// The input edge lengths (of [`EdgeTopology::edges`]): the in-face distances of source
    /// points are measured on the input faces.
    pub input_edge_lengths: Vec<f64>,
    /// Faces, face edges and corner lengths of the triangulation the operators are built on.
    pub face_edges: Vec<[u32; 3]>,
    pub corner_lengths: Vec<[f64; 3]>,
    pub delaunay: Option<IntrinsicDelaunay>,
    /// Whether `delaunay` is a replay of a reference's flips ([`crate::Triangulation::Fixed`])
    /// rather than flipped from these lengths.
    pub replayed: bool,
    pub areas: Vec<f64>,
    /// `areas` and the hat gradients `∇φ_c` in the panel kernels' face order.
    pub panel_areas: Vec<f64>,
    pub panel_hat_gradients: Vec<[[f64; 2]; 3]>,
    pub mass: Vec<f64>,
    pub stiffness: Vec<f64>,
    /// The mean edge length `h` the time step is taken from (the input's, or the intrinsic
    /// triangulation's for [`TimeStep::IntrinsicCoefficient`] in robust mode), and `t`.
    pub time_mean_edge_length: f64,
    pub time: f64,
    /// The mollified input lengths (robust mode with a positive margin).
    pub mollification: Option<IntrinsicMollification>,
    /// `δ / A` of the Poisson shift [`crate::PoissonShift::Mass`] (`0` for `Identity`, whose
    /// shift does not depend on the geometry), and `A`.
    pub poisson_mass_scale: f64,
    pub total_area: f64,
    pub pattern: PatternCache,
}

impl Operators {
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.pattern.faces
    }

    /// The face data for the panel kernels: faces in the panel face order, numbered in the
    /// panels' row order.
    pub fn face_data(&self) -> FaceData<'_> {
        FaceData {
            faces: &self.pattern.panel_faces,
            areas: &self.panel_areas,
            hat_gradients: &self.panel_hat_gradients,
        }
    }

    /// Builds the operators of `edge_lengths` on `faces` (described by `topology`) and factors
    /// both systems (three with `boundary`, the boundary vertices of
    /// [`crate::Boundary::Averaged`]). `cache` is reused when its pattern matches the
    /// triangulation; it must have been built with the same `boundary`. In robust mode,
    /// `reference` (flipped from an earlier geometry of `topology`) is replayed on these lengths
    /// where the replay is valid, and these lengths are flipped afresh where it is not or where
    /// there is none.
    pub fn build(
        num_vertices: usize,
        topology: &EdgeTopology,
        faces: &[[u32; 3]],
        edge_lengths: &[f64],
        options: &HeatOptions,
        boundary: Option<&[bool]>,
        cache: Option<PatternCache>,
        reference: Option<&IntrinsicDelaunay>,
    ) -> Result<Self, HeatError> {
        // === Input geometry: reject degenerate faces of the input by their own index, unless
        // robust mode mollifies them (then only non-positive lengths are refused).
        let mollification = if options.robust && options.mollification > 0.0 {
            let mollified = IntrinsicMollification::new(
                &topology.face_edges,
                edge_lengths,
                options.mollification,
            )
            .map_err(HeatError::from_input)?;
            Some(mollified)
        } else {
            None
        };
        // The lengths the triangulation starts from (the input's, mollified or not; plain mode
        // never mollifies, so there they are the input's), checked face by face.
        let lengths = mollification.as_ref().map_or(edge_lengths, |m| &m.edge_lengths[..]);
        let input_corner_lengths = corner_lengths_from_edges(&topology.face_edges, lengths);
        validate_corner_lengths(&input_corner_lengths).map_err(HeatError::from_input)?;
        let mean_edge_length = edge_lengths.iter().sum::<f64>() / edge_lengths.len() as f64;

        // === Triangulation: the input, a replay of the reference's flips, or the intrinsic
        // Delaunay flip of these lengths.
        let mut replayed = false;
        let (delaunay, triangulation_faces, face_edges, corner_lengths) = if options.robust {
            let replay = match reference {
                Some(reference) => reference
                    .replay(topology, lengths, REPLAY_MARGIN)
                    .map_err(HeatError::IntrinsicDelaunay)?,
                None => None,
            };
            replayed = replay.is_some();
            let delaunay = match replay {
                Some(replay) => replay,
                None => IntrinsicDelaunay::new(topology, faces, lengths)
                    .map_err(HeatError::IntrinsicDelaunay)?,
            };
            let corner_lengths = delaunay.corner_lengths();
            validate_corner_lengths(&corner_lengths).map_err(HeatError::IntrinsicDelaunay)?;
            let flipped_faces = delaunay.faces.clone();
            let face_edges = delaunay.face_edges.clone();
            (Some(delaunay), flipped_faces, face_edges, corner_lengths)
        } else {
            (None, faces.to_vec(), topology.face_edges.clone(), input_corner_lengths)
        };
        let time_mean_edge_length = match (&options.time_step, &delaunay) {
            (TimeStep::IntrinsicCoefficient(_), Some(delaunay)) => {
                delaunay.edge_lengths.iter().sum::<f64>() / delaunay.edge_lengths.len() as f64
            }
            _ => mean_edge_length,
        };
        let time = match options.time_step {
            TimeStep::Coefficient(c) | TimeStep::IntrinsicCoefficient(c) => {
                c * time_mean_edge_length * time_mean_edge_length
            }
            TimeStep::Absolute(t) => t,
        };

        // === Per-face geometry and the matrices.
        let areas = face_areas(&corner_lengths);
        let cotans = corner_cotans(&corner_lengths);
        let hat_gradients = face_hat_gradients(&corner_lengths);
        let mass = lumped_mass(num_vertices, &triangulation_faces, &areas);
        let total_area: f64 = areas.iter().sum();
        let (poisson_identity, poisson_mass_scale) = options.poisson_shift.coefficients(total_area);

        let mut pattern = match cache {
            Some(cache) if cache.faces == triangulation_faces => cache,
            _ => PatternCache::new(num_vertices, &triangulation_faces, options.backend, boundary)?,
        };
        let stiffness = pattern.assembly.stiffness_values(&cotans);
        let diagonal = pattern.assembly.diagonal_slots();
        let mut heat_values: Vec<f64> = stiffness.iter().map(|s| time * s).collect();
        let mut poisson_values = stiffness.clone();
        for (i, &slot) in diagonal.iter().enumerate() {
            heat_values[slot] += mass[i];
            poisson_values[slot] += poisson_identity + poisson_mass_scale * mass[i];
        }

        // === Numeric factorizations (symbolic analysis reused from the pattern cache).
        pattern
            .heat
            .refactor(&heat_values)
            .map_err(|error| HeatError::Factorization { system: HeatSystem::Heat, error })?;
        if let Some(dirichlet) = &mut pattern.dirichlet {
            let mut dirichlet_values = heat_values;
            for &slot in dirichlet.zeroed_slots.iter() {
                dirichlet_values[slot as usize] = 0.0;
            }
            dirichlet.factorization.refactor(&dirichlet_values).map_err(|error| {
                HeatError::Factorization { system: HeatSystem::DirichletHeat, error }
            })?;
        }
        pattern
            .poisson
            .refactor(&poisson_values)
            .map_err(|error| HeatError::Factorization { system: HeatSystem::Poisson, error })?;

        let panel_areas = pattern.panel_face_order.iter().map(|&f| areas[f as usize]).collect();
        let panel_hat_gradients =
            pattern.panel_face_order.iter().map(|&f| hat_gradients[f as usize]).collect();

        Ok(Self {
            num_vertices,
            num_input_edges: topology.num_edges(),
            input_edge_lengths: edge_lengths.to_vec(),
            face_edges,
            corner_lengths,
            delaunay,
            replayed,
            areas,
            panel_areas,
            panel_hat_gradients,
            mass,
            stiffness,
            time_mean_edge_length,
            mollification,
            time,
            poisson_mass_scale,
            total_area,
            pattern,
        })
    }

    /// Reverse of [`Operators::build`]: from the bars on the values of `P` and `H` (on the
    /// pattern) and the per-face bars of the divergence, the bar on the input edge lengths.
    pub fn vjp(
        &self,
        options: &HeatOptions,
        poisson_bar: &[f64],
        heat_bar: &[f64],
        face_bars: &FaceBars,
    ) -> Vec<f64> {
        let assembly = &self.pattern.assembly;
        let diagonal = assembly.diagonal_slots();
        // === Matrices: P = S + r I + (δ/A) M (r constant), H = M + t S.
        let stiffness_bar: Vec<f64> =
            poisson_bar.iter().zip(heat_bar).map(|(p, h)| p + self.time * h).collect();
        let mut mass_bar = vec![0.0; self.num_vertices];
        let mut scale_bar = 0.0;
        for (i, &slot) in diagonal.iter().enumerate() {
            mass_bar[i] = self.poisson_mass_scale * poisson_bar[slot] + heat_bar[slot];
            scale_bar += poisson_bar[slot] * self.mass[i];
        }
        let time_bar: f64 = heat_bar.iter().zip(&self.stiffness).map(|(h, s)| h * s).sum();
        // δ/A with A = Σ_f A_f: every face area gets −scale_bar · δ / A².
        let total_area_bar = -scale_bar * self.poisson_mass_scale / self.total_area;

        // === Per-face geometry back to the corner lengths.
        let cotans_bar = assembly.stiffness_values_vjp(&stiffness_bar);
        let mut corner_bar = corner_cotans_vjp(&self.corner_lengths, &cotans_bar);
        let mut areas_bar = lumped_mass_vjp(self.faces(), &mass_bar);
        for (a, f) in areas_bar.iter_mut().zip(&face_bars.areas) {
            *a += f + total_area_bar;
        }
        let from_areas = face_areas_vjp(&self.corner_lengths, &areas_bar);
        let from_gradients = face_hat_gradients_vjp(&self.corner_lengths, &face_bars.hat_gradients);
        for ((total, a), g) in corner_bar.iter_mut().zip(&from_areas).zip(&from_gradients) {
            for c in 0..3 {
                total[c] += a[c] + g[c];
            }
        }

        // === Corner lengths → (flipped) edge lengths → input edge lengths.
        let triangulation_bar =
            corner_lengths_from_edges_vjp(&self.face_edges, self.num_input_edges, &corner_bar);
        let mut triangulation_bar = triangulation_bar;
        // t = c·h², h = mean edge length of the triangulation (or of the input, below):
        // ∂t/∂ℓ_e = 2 c h / #E.
        let time_per_edge =
            |c: f64, edges: usize| time_bar * 2.0 * c * self.time_mean_edge_length / edges as f64;
        if let (TimeStep::IntrinsicCoefficient(c), Some(_)) = (options.time_step, &self.delaunay) {
            let per_edge = time_per_edge(c, triangulation_bar.len());
            triangulation_bar.iter_mut().for_each(|e| *e += per_edge);
        }
        let mut edge_bar = match &self.delaunay {
            Some(delaunay) => delaunay.edge_lengths_vjp(&triangulation_bar),
            None => triangulation_bar,
        };
        if let Some(mollification) = &self.mollification {
            edge_bar = mollification.edge_lengths_vjp(&edge_bar);
        }
        let input_time = match options.time_step {
            TimeStep::Coefficient(c) => Some(c),
            TimeStep::IntrinsicCoefficient(c) if self.delaunay.is_none() => Some(c),
            _ => None,
        };
        if let Some(c) = input_time {
            let per_edge = time_per_edge(c, edge_bar.len());
            edge_bar.iter_mut().for_each(|e| *e += per_edge);
        }
        edge_bar
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cholesky::test_matrices::unit_random;
    use crate::options::PoissonShift;

    /// The octahedron, as faces and its 12 edge lengths; stretching edge `[0, 2]` makes the
    /// angles opposite it obtuse, so robust mode flips it.
    fn octahedron(stretch: f64) -> (EdgeTopology, Vec<[u32; 3]>, Vec<f64>) {
        let faces = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let topology = EdgeTopology::new(6, &faces).unwrap();
        let mut state = 5;
        let lengths = topology
            .edges
            .iter()
            .map(|&e| if e == [0, 2] { stretch } else { 1.4 + 0.1 * unit_random(&mut state) })
            .collect();
        (topology, faces, lengths)
    }

    /// `⟨P̄, P⟩ + ⟨H̄, H⟩ + ⟨Ā, A⟩ + ⟨∇φ̄, ∇φ⟩` for the operators of `lengths`.
    fn loss(
        topology: &EdgeTopology,
        faces: &[[u32; 3]],
        lengths: &[f64],
        options: &HeatOptions,
        bars: (&[f64], &[f64], &FaceBars),
    ) -> (f64, usize) {
        let operators =
            Operators::build(6, topology, faces, lengths, options, None, None, None).unwrap();
        let diagonal = operators.pattern.assembly.diagonal_slots().to_vec();
        let (identity_shift, _) = options.poisson_shift.coefficients(operators.total_area);
        let mut poisson = operators.stiffness.clone();
        let mut heat: Vec<f64> = operators.stiffness.iter().map(|s| operators.time * s).collect();
        for (i, &slot) in diagonal.iter().enumerate() {
            poisson[slot] += identity_shift + operators.poisson_mass_scale * operators.mass[i];
            heat[slot] += operators.mass[i];
        }
        let (poisson_bar, heat_bar, face_bars) = bars;
        let mut total: f64 = poisson.iter().zip(poisson_bar).map(|(a, b)| a * b).sum::<f64>()
            + heat.iter().zip(heat_bar).map(|(a, b)| a * b).sum::<f64>();
        let hat_gradients = face_hat_gradients(&operators.corner_lengths);
        for f in 0..faces.len() {
            total += operators.areas[f] * face_bars.areas[f];
            for c in 0..3 {
                for k in 0..2 {
                    total += hat_gradients[f][c][k] * face_bars.hat_gradients[f][c][k];
                }
            }
        }
        (total, operators.delaunay.as_ref().map_or(0, |d| d.num_flips))
    }

    #[test]
    fn geometry_vjp_matches_central_differences_in_plain_and_robust_mode() {
        let (topology, faces, lengths) = octahedron(2.6);
        let variants = [
            HeatOptions { robust: false, ..Default::default() },
            HeatOptions::default(),
            HeatOptions {
                time_step: TimeStep::Absolute(0.3),
                poisson_shift: PoissonShift::Mass(0.1),
                ..Default::default()
            },
            HeatOptions {
                time_step: TimeStep::Absolute(0.3),
                poisson_shift: PoissonShift::Identity(0.1),
                ..Default::default()
            },
        ];
        for options in variants {
            let reference =
                Operators::build(6, &topology, &faces, &lengths, &options, None, None, None)
                    .unwrap();
            let mut state = 11;
            let nnz = reference.stiffness.len();
            let poisson_bar: Vec<f64> = (0..nnz).map(|_| unit_random(&mut state) - 0.5).collect();
            let heat_bar: Vec<f64> = (0..nnz).map(|_| unit_random(&mut state) - 0.5).collect();
            let mut face_bars = FaceBars::zeros(faces.len());
            for f in 0..faces.len() {
                face_bars.areas[f] = unit_random(&mut state) - 0.5;
                face_bars.hat_gradients[f] = [0, 1, 2]
                    .map(|_| [unit_random(&mut state) - 0.5, unit_random(&mut state) - 0.5]);
            }
            let bars = (&poisson_bar[..], &heat_bar[..], &face_bars);
            let (_, flips) = loss(&topology, &faces, &lengths, &options, bars);
            assert_eq!(flips > 0, options.robust, "robust mode must flip the stretched edge");
            let analytic = reference.vjp(&options, &poisson_bar, &heat_bar, &face_bars);
            let step = 1e-6;
            for e in 0..lengths.len() {
                let mut plus = lengths.clone();
                plus[e] += step;
                let mut minus = lengths.clone();
                minus[e] -= step;
                let (high, flips_plus) = loss(&topology, &faces, &plus, &options, bars);
                let (low, flips_minus) = loss(&topology, &faces, &minus, &options, bars);
                assert_eq!((flips_plus, flips_minus), (flips, flips), "same flips on both sides");
                let fd = (high - low) / (2.0 * step);
                assert!(
                    (fd - analytic[e]).abs() <= 1e-6 * (1.0 + analytic[e].abs()),
                    "{options:?} edge {e}: {fd} vs {}",
                    analytic[e]
                );
            }
        }
    }
}
