//! nalgebra-sparse `CscCholesky` as a reference backend: it has no ordering of its own, so the
//! matrix is permuted by faer's AMD ordering before the symbolic analysis, and values are
//! gathered into the permuted slot order on every refactor. Solves run one column at a time.

use super::{
    FactorizationError, SpdFactorization, SymmetricPattern, amd_ordering, first_non_finite,
};
use nalgebra_sparse::factorization::{CholeskyError, CscCholesky, CscSymbolicCholesky};
use nalgebra_sparse::na::DMatrixViewMut;
use nalgebra_sparse::pattern::SparsityPattern;
use std::sync::Arc;

#[derive(Debug)]
struct NalgebraAnalysis {
    symbolic: CscSymbolicCholesky,
    /// `forward[new] = old`.
    forward: Vec<usize>,
    /// `permuted_values[slot] = values[gather[slot]]`.
    gather: Vec<usize>,
}

/// nalgebra-sparse Cholesky of the AMD-permuted matrix (see the module docs).
#[derive(Debug)]
pub struct NalgebraCholesky {
    analysis: Arc<NalgebraAnalysis>,
    permuted_values: Vec<f64>,
    factor: Option<CscCholesky<f64>>,
}

impl NalgebraCholesky {
    /// Symbolic analysis of `pattern` (AMD ordering, then nalgebra-sparse's elimination).
    ///
    /// # Panics
    /// When `pattern` breaks the invariants documented on [`SymmetricPattern`].
    pub fn analyze(pattern: SymmetricPattern<'_>) -> Result<Self, FactorizationError> {
        pattern.assert_valid();
        let n = pattern.num_rows;
        let forward = amd_ordering(pattern)?;
        let mut inverse = vec![0usize; n];
        for (new, &old) in forward.iter().enumerate() {
            inverse[old] = new;
        }
        // Permuted matrix B[new_i, new_j] = A[forward[new_i], forward[new_j]], rows sorted.
        let mut offsets = Vec::with_capacity(n + 1);
        let mut indices = Vec::with_capacity(pattern.row_indices.len());
        let mut gather = Vec::with_capacity(pattern.row_indices.len());
        let mut column_entries: Vec<(usize, usize)> = Vec::new();
        offsets.push(0);
        for &old_column in &forward {
            column_entries.clear();
            for slot in pattern.col_offsets[old_column]..pattern.col_offsets[old_column + 1] {
                column_entries.push((inverse[pattern.row_indices[slot]], slot));
            }
            column_entries.sort_unstable();
            for &(new_row, slot) in &column_entries {
                indices.push(new_row);
                gather.push(slot);
            }
            offsets.push(indices.len());
        }
        let sparsity = SparsityPattern::try_from_offsets_and_indices(n, n, offsets, indices)
            .map_err(|e| FactorizationError::Symbolic(format!("{e:?}")))?;
        let symbolic = CscSymbolicCholesky::factor(sparsity);
        Ok(Self::from_analysis(Arc::new(NalgebraAnalysis { symbolic, forward, gather })))
    }

    fn from_analysis(analysis: Arc<NalgebraAnalysis>) -> Self {
        let permuted_values = vec![0.0; analysis.gather.len()];
        Self { analysis, permuted_values, factor: None }
    }
}

impl SpdFactorization for NalgebraCholesky {
    fn num_rows(&self) -> usize {
        self.analysis.forward.len()
    }

    fn refactor(&mut self, values: &[f64]) -> Result<(), FactorizationError> {
        assert_eq!(values.len(), self.analysis.gather.len(), "one value per pattern slot");
        if let Some(slot) = first_non_finite(values) {
            self.factor = None;
            return Err(FactorizationError::NonFiniteValue { slot });
        }
        for (permuted, &slot) in self.permuted_values.iter_mut().zip(&self.analysis.gather) {
            *permuted = values[slot];
        }
        let result = match self.factor.as_mut() {
            Some(factor) => factor.refactor(&self.permuted_values),
            None => {
                CscCholesky::factor_numerical(self.analysis.symbolic.clone(), &self.permuted_values)
                    .map(|factor| self.factor = Some(factor))
            }
        };
        result.map_err(|error| {
            self.factor = None;
            match error {
                CholeskyError::NotPositiveDefinite => {
                    FactorizationError::NotPositiveDefinite { pivot: None }
                }
                other => FactorizationError::Symbolic(format!("{other:?}")),
            }
        })?;
        // nalgebra-sparse does not check the pivots for NaN; a NaN factor must not be used.
        match self.factor.as_ref().and_then(|f| first_non_finite(f.l().values())) {
            Some(_) => {
                self.factor = None;
                Err(FactorizationError::NotPositiveDefinite { pivot: None })
            }
            None => Ok(()),
        }
    }

    fn solve_in_place(&self, block: &mut [f64], width: usize) {
        let n = self.num_rows();
        let factor = self.factor.as_ref().expect("solve before a successful numeric factorization");
        assert_eq!(block.len(), n * width, "block must hold num_rows × width values");
        let forward = &self.analysis.forward;
        let mut column = vec![0.0; n];
        for c in 0..width {
            for (new, &old) in forward.iter().enumerate() {
                column[new] = block[old * width + c];
            }
            factor.solve_mut(DMatrixViewMut::from_slice(&mut column, n, 1));
            for (new, &old) in forward.iter().enumerate() {
                block[old * width + c] = column[new];
            }
        }
    }

    fn ordering(&self) -> Option<&[usize]> {
        Some(&self.analysis.forward)
    }

    fn solve_permuted_in_place(&self, block: &mut [f64], width: usize) {
        let n = self.num_rows();
        let factor = self.factor.as_ref().expect("solve before a successful numeric factorization");
        assert_eq!(block.len(), n * width, "block must hold num_rows × width values");
        let mut column = vec![0.0; n];
        for c in 0..width {
            for (new, value) in column.iter_mut().enumerate() {
                *value = block[new * width + c];
            }
            factor.solve_mut(DMatrixViewMut::from_slice(&mut column, n, 1));
            for (new, &value) in column.iter().enumerate() {
                block[new * width + c] = value;
            }
        }
    }

    fn fresh(&self) -> Box<dyn SpdFactorization> {
        Box::new(Self::from_analysis(Arc::clone(&self.analysis)))
    }
}
