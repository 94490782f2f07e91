//! The intrinsic gradient `G` (`2#F × #V`) and weak divergence `−Gᵀ W` (`#V × 2#F`) on one
//! sparsity pattern built once per connectivity, with values refilled per geometry and the VJP
//! of each refill — the matrix counterpart of [`crate::face_hat_gradients`] for callers that
//! keep `G` as a sparse matrix.

use nalgebra_sparse::{CscMatrix, CsrMatrix, pattern::SparsityPattern};

use crate::CalculusError;
use crate::topology::check_faces;

/// Sparsity pattern of the intrinsic gradient `G` (see [`crate::intrinsic_gradient`] for its
/// layout) with the value slot of every face corner, so that `G` and the divergence can be
/// refilled without search or sort.
///
/// The divergence `−Gᵀ W` reuses the same arrays: the CSC storage of `G` is the CSR storage of
/// `Gᵀ`.
#[derive(Debug, Clone)]
pub struct GradientAssembly {
    pattern: SparsityPattern,
    /// `corner_slots[f][c]`: slot of (row `2f`, column `v_c`); the y row `2f + 1` is the next
    /// slot. Corners repeating a vertex share a slot.
    corner_slots: Vec<[usize; 3]>,
}

impl GradientAssembly {
    /// Builds the pattern of `faces` over `num_vertices` vertices.
    ///
    /// # Panics
    /// If a face refers to a vertex `>= num_vertices`; see [`GradientAssembly::try_new`].
    pub fn new(num_vertices: usize, faces: &[[u32; 3]]) -> Self {
        match Self::try_new(num_vertices, faces) {
            Ok(assembly) => assembly,
            Err(error) => panic!("GradientAssembly::new: {error}"),
        }
    }

    /// Builds the pattern of `faces` over `num_vertices` vertices (Δ-complex faces allowed).
    ///
    /// # Errors
    /// [`CalculusError::VertexOutOfRange`] for a vertex index `>= num_vertices`.
    pub fn try_new(num_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, CalculusError> {
        check_faces(num_vertices, faces)?;
        // Column v holds rows 2f, 2f + 1 of each face around v, in face order, so each column
        // comes out sorted.
        let mut col_offsets = vec![0usize; num_vertices + 1];
        for face in faces {
            for c in (0..3).filter(|&c| first_occurrence(face, c)) {
                col_offsets[face[c] as usize + 1] += 2;
            }
        }
        for v in 0..num_vertices {
            col_offsets[v + 1] += col_offsets[v];
        }
        let mut next = col_offsets[..num_vertices].to_vec();
        let mut row_indices = vec![0usize; col_offsets[num_vertices]];
        let mut corner_slots = vec![[0usize; 3]; faces.len()];
        for (f, face) in faces.iter().enumerate() {
            for c in 0..3 {
                if let Some(k) = (0..c).find(|&k| face[k] == face[c]) {
                    corner_slots[f][c] = corner_slots[f][k];
                    continue;
                }
                let v = face[c] as usize;
                corner_slots[f][c] = next[v];
                row_indices[next[v]] = 2 * f;
                row_indices[next[v] + 1] = 2 * f + 1;
                next[v] += 2;
            }
        }
        let pattern = SparsityPattern::try_from_offsets_and_indices(
            num_vertices,
            2 * faces.len(),
            col_offsets,
            row_indices,
        )
        .expect("the gradient pattern is built sorted and in range");
        Ok(Self { pattern, corner_slots })
    }

    /// The number of stored entries.
    pub fn nnz(&self) -> usize {
        self.pattern.nnz()
    }

    /// `corner_slots()[f][c]`: value slot of `G`'s entry (row `2f`, column `faces[f][c]`); the
    /// entry of row `2f + 1` is the next slot.
    pub fn corner_slots(&self) -> &[[usize; 3]] {
        &self.corner_slots
    }

    /// Values of `G` on this pattern from [`crate::face_hat_gradients`].
    pub fn gradient_values(&self, hat_gradients: &[[[f64; 2]; 3]]) -> Vec<f64> {
        assert_eq!(hat_gradients.len(), self.corner_slots.len(), "one triple per face");
        let mut values = vec![0.0; self.nnz()];
        for (slots, g) in self.corner_slots.iter().zip(hat_gradients) {
            for c in 0..3 {
                values[slots[c]] += g[c][0];
                values[slots[c] + 1] += g[c][1];
            }
        }
        values
    }

    /// VJP of [`GradientAssembly::gradient_values`]: bar on the hat gradients.
    pub fn gradient_values_vjp(&self, values_bar: &[f64]) -> Vec<[[f64; 2]; 3]> {
        assert_eq!(values_bar.len(), self.nnz(), "one bar per slot");
        self.corner_slots
            .iter()
            .map(|slots| slots.map(|s| [values_bar[s], values_bar[s + 1]]))
            .collect()
    }

    /// `G` as a `2#F × #V` CSC matrix.
    pub fn to_gradient_csc(&self, values: Vec<f64>) -> CscMatrix<f64> {
        let (rows, cols) = (self.pattern.minor_dim(), self.pattern.major_dim());
        let (offsets, indices) = (self.pattern.major_offsets(), self.pattern.minor_indices());
        CscMatrix::try_from_csc_data(rows, cols, offsets.to_vec(), indices.to_vec(), values)
            .expect("to_gradient_csc: one value per slot")
    }

    /// Values of the weak divergence `−Gᵀ W` on this pattern: `−A_f ∇φ_c` (see
    /// [`crate::intrinsic_divergence`] for shape and sign).
    pub fn divergence_values(
        &self,
        hat_gradients: &[[[f64; 2]; 3]],
        face_areas: &[f64],
    ) -> Vec<f64> {
        assert_eq!(face_areas.len(), self.corner_slots.len(), "one area per face");
        let mut values = self.gradient_values(hat_gradients);
        for (slots, &area) in self.corner_slots.iter().zip(face_areas) {
            // A repeated vertex shares its slot; scale each slot once.
            for c in (0..3).filter(|&c| (0..c).all(|k| slots[k] != slots[c])) {
                values[slots[c]] *= -area;
                values[slots[c] + 1] *= -area;
            }
        }
        values
    }

    /// VJP of [`GradientAssembly::divergence_values`]: bars on the hat gradients and on the
    /// face areas.
    pub fn divergence_values_vjp(
        &self,
        hat_gradients: &[[[f64; 2]; 3]],
        face_areas: &[f64],
        values_bar: &[f64],
    ) -> (Vec<[[f64; 2]; 3]>, Vec<f64>) {
        assert_eq!(values_bar.len(), self.nnz(), "one bar per slot");
        let mut hat_bar = Vec::with_capacity(self.corner_slots.len());
        let mut areas_bar = Vec::with_capacity(self.corner_slots.len());
        for ((slots, g), &area) in self.corner_slots.iter().zip(hat_gradients).zip(face_areas) {
            let bar = slots.map(|s| [values_bar[s], values_bar[s + 1]]);
            let mut area_bar = 0.0;
            for c in 0..3 {
                area_bar -= g[c][0] * bar[c][0] + g[c][1] * bar[c][1];
            }
            hat_bar.push(bar.map(|b| [-area * b[0], -area * b[1]]));
            areas_bar.push(area_bar);
        }
        (hat_bar, areas_bar)
    }

    /// The weak divergence as a `#V × 2#F` CSR matrix (the transpose layout of `G`).
    pub fn to_divergence_csr(&self, values: Vec<f64>) -> CsrMatrix<f64> {
        CsrMatrix::try_from_pattern_and_values(self.pattern.clone(), values)
            .expect("to_divergence_csr: one value per slot")
    }
}

/// Whether corner `c` is the first corner of `face` holding its vertex.
#[inline]
fn first_occurrence(face: &[u32; 3], c: usize) -> bool {
    (0..c).all(|k| face[k] != face[c])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{face_areas, face_hat_gradients, intrinsic_divergence, intrinsic_gradient};

    #[test]
    fn assembly_matches_the_one_off_builders() {
        // Two faces of a square plus a Δ-complex face repeating vertex 1.
        let faces = [[0, 1, 2], [0, 2, 3], [1, 3, 1]];
        let corner_lengths = [[1.0, 1.2, 0.9], [1.1, 1.0, 1.2], [0.8, 0.7, 0.7]];
        let hat = face_hat_gradients(&corner_lengths);
        let areas = face_areas(&corner_lengths);
        let assembly = GradientAssembly::new(4, &faces);
        let g = assembly.to_gradient_csc(assembly.gradient_values(&hat));
        let expected = intrinsic_gradient(4, &faces, &hat);
        assert_eq!(nalgebra::DMatrix::from(&g), nalgebra::DMatrix::from(&expected));
        let div = assembly.to_divergence_csr(assembly.divergence_values(&hat, &areas));
        let expected = intrinsic_divergence(4, &faces, &hat, &areas);
        let difference = nalgebra::DMatrix::from(&div) - nalgebra::DMatrix::from(&expected);
        assert!(difference.amax() < 1e-15);
    }

    #[test]
    fn divergence_vjp_is_the_transpose() {
        // The divergence values are bilinear in (hat gradients, areas): check both partial
        // adjoints against the forward map.
        let faces = [[0, 1, 2], [0, 2, 3]];
        let hat = [[[1.0, 2.0], [-0.5, 0.25], [0.3, -1.0]], [[0.7, 0.1], [0.2, -0.4], [1.5, 0.6]]];
        let areas = [0.8, 1.7];
        let assembly = GradientAssembly::new(4, &faces);
        let bar: Vec<f64> = (0..assembly.nnz()).map(|k| (k as f64 * 0.37).sin()).collect();
        let (hat_bar, areas_bar) = assembly.divergence_values_vjp(&hat, &areas, &bar);
        let forward = assembly.divergence_values(&hat, &areas);
        let lhs: f64 = forward.iter().zip(&bar).map(|(v, b)| v * b).sum();
        let through_hat: f64 = (0..2)
            .flat_map(|f| (0..3).map(move |c| (f, c)))
            .map(|(f, c)| hat[f][c][0] * hat_bar[f][c][0] + hat[f][c][1] * hat_bar[f][c][1])
            .sum();
        let through_areas: f64 = areas.iter().zip(&areas_bar).map(|(a, b)| a * b).sum();
        assert!((lhs - through_hat).abs() < 1e-14);
        assert!((lhs - through_areas).abs() < 1e-14);
    }
}
