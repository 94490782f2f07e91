//! faer 0.24 sparse Cholesky: AMD ordering and simplicial symbolic analysis once per pattern,
//! numeric `L Lᵀ` refactor into a reused buffer, solves by the row-major panel kernel.
//!
//! The simplicial factor is forced (faer's automatic choice switches to supernodal around
//! n ≈ 3–7k, whose many-column solves are slower); AMD is used because faer's `Identity`
//! ordering misreads a full symmetric pattern in 0.24.4.

use super::panel_kernel::{self, PanelFactor};
use super::{FactorizationError, SpdFactorization, SymmetricPattern, first_non_finite};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Par, Side};
use std::sync::Arc;

/// What is computed once per pattern and shared by every numeric factorization of it.
#[derive(Debug)]
struct FaerAnalysis {
    pattern: SymbolicSparseColMat<usize>,
    symbolic: SymbolicCholesky<usize>,
    /// `forward[new] = old` of the fill-reducing permutation.
    forward: Vec<usize>,
    /// Pattern of the simplicial factor L, by columns, diagonal first in each column.
    factor_col_offsets: Vec<usize>,
    factor_row_indices: Vec<usize>,
    /// Elimination tree of L (`usize::MAX` for a root), for sparse right-hand sides.
    parent: Vec<usize>,
}

/// faer's simplicial sparse Cholesky with an AMD ordering (see the module docs).
pub struct FaerCholesky {
    analysis: Arc<FaerAnalysis>,
    factor_values: Vec<f64>,
    /// `1 / L_jj`, so that the panel kernel multiplies instead of dividing.
    inverse_diagonal: Vec<f64>,
    memory: MemBuffer,
    factored: bool,
}

impl std::fmt::Debug for FaerCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FaerCholesky")
            .field("num_rows", &self.analysis.forward.len())
            .field("factor_nonzeros", &self.analysis.factor_row_indices.len())
            .field("factored", &self.factored)
            .finish_non_exhaustive()
    }
}

impl FaerCholesky {
    /// Symbolic analysis of `pattern` (AMD ordering, elimination tree, pattern of L).
    ///
    /// # Panics
    /// When `pattern` breaks the invariants documented on [`SymmetricPattern`].
    pub fn analyze(pattern: SymmetricPattern<'_>) -> Result<Self, FactorizationError> {
        pattern.assert_valid();
        let n = pattern.num_rows;
        let sparsity = SymbolicSparseColMat::new_checked(
            n,
            n,
            pattern.col_offsets.to_vec(),
            None,
            pattern.row_indices.to_vec(),
        );
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_cholesky(
            sparsity.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            params,
        )
        .map_err(|e| FactorizationError::Symbolic(format!("{e:?}")))?;
        let forward = match symbolic.perm() {
            Some(perm) => perm.arrays().0.to_vec(),
            None => (0..n).collect(),
        };
        let (factor_col_offsets, factor_row_indices) = match symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(simplicial) => {
                (simplicial.col_ptr().to_vec(), simplicial.row_idx().to_vec())
            }
            SymbolicCholeskyRaw::Supernodal(_) => {
                return Err(FactorizationError::Symbolic(
                    "faer chose a supernodal factor although simplicial was forced".into(),
                ));
            }
        };
        let parent = panel_kernel::elimination_tree(&factor_col_offsets, &factor_row_indices);
        let analysis = FaerAnalysis {
            pattern: sparsity,
            symbolic,
            forward,
            factor_col_offsets,
            factor_row_indices,
            parent,
        };
        Ok(Self::from_analysis(Arc::new(analysis)))
    }

    fn from_analysis(analysis: Arc<FaerAnalysis>) -> Self {
        let memory = MemBuffer::new(
            analysis.symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
        );
        let n = analysis.forward.len();
        Self {
            factor_values: vec![0.0; analysis.symbolic.len_val()],
            inverse_diagonal: vec![0.0; n],
            memory,
            factored: false,
            analysis,
        }
    }

    fn panel_factor(&self) -> PanelFactor<'_> {
        PanelFactor {
            col_offsets: &self.analysis.factor_col_offsets,
            row_indices: &self.analysis.factor_row_indices,
            values: &self.factor_values,
            inverse_diagonal: &self.inverse_diagonal,
            forward: &self.analysis.forward,
            parent: &self.analysis.parent,
        }
    }

    /// Number of stored entries of the factor L (its fill).
    #[cfg(test)]
    pub fn factor_nonzeros(&self) -> usize {
        self.analysis.factor_row_indices.len()
    }

    /// The pattern of the factor L: column offsets and row indices, the diagonal first in
    /// each column, in the permuted order.
    #[cfg(test)]
    pub fn factor_pattern(&self) -> (&[usize], &[usize]) {
        (&self.analysis.factor_col_offsets, &self.analysis.factor_row_indices)
    }

    /// `X ← A⁻¹ X` with faer's own sparse triangular solves instead of the panel kernel; the
    /// same contract as [`SpdFactorization::solve_in_place`]. Kept to cross-check the kernel.
    #[cfg(test)]
    pub fn solve_in_place_with_faer(&self, block: &mut [f64], width: usize) {
        use faer::sparse::linalg::cholesky::LltRef;
        use faer::{Conj, MatMut};
        let n = self.num_rows();
        assert!(self.factored, "solve before a successful numeric factorization");
        assert_eq!(block.len(), n * width, "block must hold num_rows × width values");
        if width == 0 || n == 0 {
            return;
        }
        let factor = LltRef::<usize, f64>::new(&self.analysis.symbolic, &self.factor_values);
        let mut memory =
            MemBuffer::new(self.analysis.symbolic.solve_in_place_scratch::<f64>(width, Par::Seq));
        let rhs = MatMut::from_row_major_slice_mut(block, n, width);
        factor.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut memory));
    }
}

impl SpdFactorization for FaerCholesky {
    fn num_rows(&self) -> usize {
        self.analysis.forward.len()
    }

    fn refactor(&mut self, values: &[f64]) -> Result<(), FactorizationError> {
        let analysis = &*self.analysis;
        assert_eq!(values.len(), analysis.pattern.row_idx().len(), "one value per pattern slot");
        self.factored = false;
        if let Some(slot) = first_non_finite(values) {
            return Err(FactorizationError::NonFiniteValue { slot });
        }
        let matrix = SparseColMatRef::new(analysis.pattern.as_ref(), values);
        analysis
            .symbolic
            .factorize_numeric_llt(
                &mut self.factor_values,
                matrix,
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.memory),
                Default::default(),
            )
            .map_err(|e| match e {
                faer::linalg::solvers::LltError::NonPositivePivot { index } => {
                    FactorizationError::NotPositiveDefinite { pivot: Some(index) }
                }
            })?;
        for (column, inverse) in self.inverse_diagonal.iter_mut().enumerate() {
            // The simplicial factor stores the diagonal first in each column.
            let diagonal = self.factor_values[analysis.factor_col_offsets[column]];
            if !(diagonal.is_finite() && diagonal > 0.0) {
                return Err(FactorizationError::NotPositiveDefinite { pivot: Some(column) });
            }
            *inverse = 1.0 / diagonal;
        }
        self.factored = true;
        Ok(())
    }

    fn solve_in_place(&self, block: &mut [f64], width: usize) {
        let n = self.num_rows();
        assert!(self.factored, "solve before a successful numeric factorization");
        assert_eq!(block.len(), n * width, "block must hold num_rows × width values");
        panel_kernel::solve_block(&self.panel_factor(), block, width);
    }

    fn ordering(&self) -> Option<&[usize]> {
        Some(&self.analysis.forward)
    }

    fn solve_permuted_in_place(&self, block: &mut [f64], width: usize) {
        let n = self.num_rows();
        assert!(self.factored, "solve before a successful numeric factorization");
        assert_eq!(block.len(), n * width, "block must hold num_rows × width values");
        panel_kernel::solve_permuted_block(&self.panel_factor(), block, width, None);
    }

    fn solve_permuted_sparse_in_place(&self, block: &mut [f64], width: usize, rows: &[usize]) {
        let n = self.num_rows();
        assert!(self.factored, "solve before a successful numeric factorization");
        assert_eq!(block.len(), n * width, "block must hold num_rows × width values");
        assert!(rows.iter().all(|&row| row < n), "nonzero row out of range");
        panel_kernel::solve_permuted_block(&self.panel_factor(), block, width, Some(rows));
    }

    fn fresh(&self) -> Box<dyn SpdFactorization> {
        Box::new(Self::from_analysis(Arc::clone(&self.analysis)))
    }
}
