//! Sparse symmetric positive definite factorizations behind one trait: faer's simplicial
//! Cholesky with a row-major panel solve (the default), and nalgebra-sparse's `CscCholesky` as
//! a slow, independent reference.
//!
//! Both are analysed once per sparsity pattern (fill-reducing AMD ordering, elimination tree,
//! pattern of L) and refactored numerically, into reused buffers, every time the values change.
//! Right-hand sides are handed over as a row-major block (`n × width`, row = unknown, column =
//! one right-hand side), the layout the heat-method pipeline works in.

mod faer_backend;
mod nalgebra_backend;
mod panel_kernel;

pub use faer_backend::FaerCholesky;
pub use nalgebra_backend::NalgebraCholesky;

use std::fmt;

/// Pattern of a symmetric sparse matrix in compressed sparse column form, with both triangles
/// stored, the row indices of each column sorted, and every diagonal entry present.
///
/// Values handed to [`SpdFactorization::refactor`] follow the slot order of `row_indices`.
#[derive(Clone, Copy, Debug)]
pub struct SymmetricPattern<'a> {
    /// Number of rows (= columns).
    pub num_rows: usize,
    /// Column offsets, `num_rows + 1` entries.
    pub col_offsets: &'a [usize],
    /// Row index of each stored slot.
    pub row_indices: &'a [usize],
}

impl SymmetricPattern<'_> {
    /// Panics with a message when the pattern breaks the documented invariants; this is a
    /// contract between the crates of the workspace, never user data.
    pub(crate) fn assert_valid(&self) {
        let n = self.num_rows;
        assert_eq!(self.col_offsets.len(), n + 1, "pattern: col_offsets must have n + 1 entries");
        assert_eq!(self.col_offsets[0], 0, "pattern: col_offsets must start at 0");
        assert_eq!(
            self.col_offsets[n],
            self.row_indices.len(),
            "pattern: last column offset must equal the number of slots"
        );
        for column in 0..n {
            let rows = &self.row_indices[self.col_offsets[column]..self.col_offsets[column + 1]];
            assert!(rows.windows(2).all(|w| w[0] < w[1]), "pattern: column {column} not sorted");
            assert!(rows.last().is_none_or(|&r| r < n), "pattern: row index out of range");
            assert!(rows.binary_search(&column).is_ok(), "pattern: diagonal {column} missing");
        }
    }
}

/// Why a factorization failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FactorizationError {
    /// The matrix is not numerically positive definite: the pivot of this (permuted) column
    /// was zero, negative or not finite.
    #[error("matrix is not positive definite (pivot {pivot:?} of the permuted matrix)")]
    NotPositiveDefinite {
        /// Index of the failing pivot in the factor's own (permuted) order; `None` where the
        /// backend does not report it.
        pivot: Option<usize>,
    },
    /// A value handed to the factorization is NaN or infinite.
    #[error("matrix value at slot {slot} is not finite")]
    NonFiniteValue {
        /// Slot in the pattern's `row_indices` order.
        slot: usize,
    },
    /// The symbolic analysis failed (out of memory or index overflow).
    #[error("symbolic analysis failed: {0}")]
    Symbolic(String),
}

/// A Cholesky factorization `A = L Lᵀ` (with a fill-reducing permutation) of a symmetric
/// positive definite matrix over a fixed [`SymmetricPattern`].
pub trait SpdFactorization: Send + Sync + fmt::Debug {
    /// Number of rows of the factored matrix.
    fn num_rows(&self) -> usize;

    /// Numeric factorization of the matrix with these values (slot order of the pattern).
    /// Reuses the symbolic analysis and the value buffers of earlier calls.
    fn refactor(&mut self, values: &[f64]) -> Result<(), FactorizationError>;

    /// `X ← A⁻¹ X` for the row-major block `X` of `block.len() / width` rows and `width`
    /// columns. Runs on the calling thread; callers parallelize over blocks.
    ///
    /// # Panics
    /// When no numeric factorization succeeded yet, or the block's size is not
    /// `num_rows() * width`.
    fn solve_in_place(&self, block: &mut [f64], width: usize);

    /// The row order of [`SpdFactorization::solve_permuted_in_place`], `ordering[new] = old`
    /// (the fill-reducing permutation); `None` for the identity. Factorizations made by
    /// [`SpdFactorization::fresh`] share it.
    fn ordering(&self) -> Option<&[usize]> {
        None
    }

    /// [`SpdFactorization::solve_in_place`] on a block whose rows are in
    /// [`SpdFactorization::ordering`]'s order (row `new` holds unknown `ordering[new]`), which
    /// spares the backend permuting the block on every call.
    ///
    /// # Panics
    /// As [`SpdFactorization::solve_in_place`].
    fn solve_permuted_in_place(&self, block: &mut [f64], width: usize) {
        self.solve_in_place(block, width);
    }

    /// [`SpdFactorization::solve_permuted_in_place`] on a block that is zero outside the
    /// (permuted) rows `rows`, such as columns of the identity: a backend may skip the
    /// columns of L that the forward substitution cannot reach from those rows. The result is
    /// the same as the dense solve's (bit for bit in the faer backend).
    ///
    /// # Panics
    /// As [`SpdFactorization::solve_in_place`], and where a row is out of range.
    fn solve_permuted_sparse_in_place(&self, block: &mut [f64], width: usize, rows: &[usize]) {
        let _ = rows;
        self.solve_permuted_in_place(block, width);
    }

    /// A factorization of the same pattern that shares this one's symbolic analysis and has
    /// no numeric values yet (cheap: no reordering is redone).
    fn fresh(&self) -> Box<dyn SpdFactorization>;
}

/// The factorization backends of this crate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum CholeskyBackend {
    /// faer 0.24 simplicial Cholesky, AMD ordering, solves by this crate's row-major panel
    /// kernel (SIMD over the columns of a panel). The fast default.
    #[default]
    Faer,
    /// nalgebra-sparse `CscCholesky` on the AMD-permuted matrix, one column at a time. A slow
    /// independent reference for tests.
    NalgebraSparse,
}

impl CholeskyBackend {
    /// Symbolic analysis of `pattern` with this backend.
    pub(crate) fn analyze(
        self,
        pattern: SymmetricPattern<'_>,
    ) -> Result<Box<dyn SpdFactorization>, FactorizationError> {
        Ok(match self {
            CholeskyBackend::Faer => Box::new(FaerCholesky::analyze(pattern)?),
            CholeskyBackend::NalgebraSparse => Box::new(NalgebraCholesky::analyze(pattern)?),
        })
    }
}

/// Fill-reducing approximate minimum degree ordering of `pattern` (faer's AMD): returns
/// `forward`, with `forward[new] = old`.
pub(crate) fn amd_ordering(
    pattern: SymmetricPattern<'_>,
) -> Result<Vec<usize>, FactorizationError> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::SymbolicSparseColMatRef;
    use faer::sparse::linalg::amd;
    let n = pattern.num_rows;
    let symbolic =
        SymbolicSparseColMatRef::new_checked(n, n, pattern.col_offsets, None, pattern.row_indices);
    let mut forward = vec![0usize; n];
    let mut inverse = vec![0usize; n];
    let mut memory = MemBuffer::try_new(amd::order_scratch::<usize>(n, pattern.row_indices.len()))
        .map_err(|e| FactorizationError::Symbolic(format!("{e:?}")))?;
    amd::order(
        &mut forward,
        &mut inverse,
        symbolic,
        amd::Control::default(),
        MemStack::new(&mut memory),
    )
    .map_err(|e| FactorizationError::Symbolic(format!("{e:?}")))?;
    Ok(forward)
}

/// Index of the first non-finite value, if any.
pub(crate) fn first_non_finite(values: &[f64]) -> Option<usize> {
    values.iter().position(|v| !v.is_finite())
}

#[cfg(test)]
pub(crate) mod test_matrices;

#[cfg(test)]
mod tests;
