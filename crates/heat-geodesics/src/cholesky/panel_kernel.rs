//! Row-major panel solve over a simplicial Cholesky factor: the right-hand sides of a panel
//! are stored side by side (`[f64; LANES]` per unknown), so each nonzero of L costs one
//! contiguous SIMD update across the panel instead of `LANES` scattered scalar updates.
//!
//! Right-hand sides that are nonzero in a few rows only (the heat method's columns of the
//! identity) take a sparse forward substitution: `L⁻¹ b` is nonzero only on the columns of L
//! that the elimination tree reaches from the nonzero rows of `b` (Gilbert and Peierls, "Sparse
//! partial pivoting in time proportional to arithmetic operations", SIAM J. Sci. Stat. Comput.
//! 1988), so the forward sweep visits those columns alone; the backward sweep stays dense.
//!
//! The kernel is compiled three times: for AVX-512 + FMA, AVX2 + FMA, and the baseline target;
//! the best one the CPU supports is picked at run time (the default x86-64 target has no AVX,
//! and `mul_add` without FMA hardware is a slow library call).

use std::cell::RefCell;

/// A simplicial factor `P A Pᵀ = L Lᵀ` as plain slices.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PanelFactor<'a> {
    /// Column offsets of L (`n + 1`).
    pub col_offsets: &'a [usize],
    /// Row indices of L by column, the diagonal first in each column.
    pub row_indices: &'a [usize],
    /// Values of L, aligned with `row_indices`.
    pub values: &'a [f64],
    /// `1 / L_jj`.
    pub inverse_diagonal: &'a [f64],
    /// `forward[new] = old`.
    pub forward: &'a [usize],
    /// Elimination tree: `parent[j]` is the first off-diagonal row of column `j` of L, or
    /// `usize::MAX` for a root.
    pub parent: &'a [usize],
}

/// The elimination tree of a factor pattern (columns with the diagonal first): the parent of
/// column `j` is its smallest off-diagonal row, `usize::MAX` where there is none.
pub(crate) fn elimination_tree(col_offsets: &[usize], row_indices: &[usize]) -> Vec<usize> {
    (0..col_offsets.len().saturating_sub(1))
        .map(|j| {
            let below = &row_indices[col_offsets[j] + 1..col_offsets[j + 1]];
            below.iter().copied().min().unwrap_or(usize::MAX)
        })
        .collect()
}

/// The columns of L a forward substitution visits for right-hand sides that are zero outside
/// `rows` (factor order): the union of the elimination-tree paths from `rows` to the roots, in
/// ascending order (children precede parents, the order the substitution needs).
pub(crate) fn reach(parent: &[usize], rows: &[usize]) -> Vec<usize> {
    let mut marked = vec![false; parent.len()];
    let mut columns = Vec::new();
    for &row in rows {
        let mut j = row;
        while j != usize::MAX && !marked[j] {
            marked[j] = true;
            columns.push(j);
            j = parent[j];
        }
    }
    columns.sort_unstable();
    columns
}

thread_local! {
    /// Permuted panel of the current thread, reused across calls to avoid page faults.
    static PANEL: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
    /// One panel of columns copied out of a permuted block of unusual width.
    static PERMUTED_PANEL: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// `X ← A⁻¹ X` for the row-major `n × width` block `X` (unpermuted rows): the rows are
/// gathered into the factor's order, solved by [`solve_permuted_block`], and scattered back.
pub(crate) fn solve_block(factor: &PanelFactor<'_>, block: &mut [f64], width: usize) {
    let n = factor.forward.len();
    assert_eq!(block.len(), n * width);
    if n == 0 || width == 0 {
        return;
    }
    PANEL.with(|panel| {
        let mut panel = panel.borrow_mut();
        panel.clear();
        panel.resize(n * width, 0.0);
        gather(factor.forward, block, width, &mut panel);
        solve_permuted_block(factor, &mut panel, width, None);
        scatter(factor.forward, &panel, width, block);
    });
}

/// `X ← A⁻¹ X` for the row-major `n × width` block `X` whose rows are already in the factor's
/// order (row `new` holds unknown `forward[new]`): no gather or scatter where `width` is one of
/// the kernel's panel widths, else each panel of columns is copied out and back.
///
/// With `nonzero_rows`, the block must be zero outside those rows (factor order), and the
/// forward sweep visits only their [`reach`].
pub(crate) fn solve_permuted_block(
    factor: &PanelFactor<'_>,
    block: &mut [f64],
    width: usize,
    nonzero_rows: Option<&[usize]>,
) {
    let n = factor.forward.len();
    assert_eq!(block.len(), n * width);
    if n == 0 || width == 0 {
        return;
    }
    let reached = nonzero_rows.map(|rows| reach(factor.parent, rows));
    let reached = reached.as_deref();
    match width {
        32 => return solve_panel::<32>(factor, block.as_chunks_mut::<32>().0, reached),
        16 => return solve_panel::<16>(factor, block.as_chunks_mut::<16>().0, reached),
        8 => return solve_panel::<8>(factor, block.as_chunks_mut::<8>().0, reached),
        4 => return solve_panel::<4>(factor, block.as_chunks_mut::<4>().0, reached),
        1 => return solve_panel::<1>(factor, block.as_chunks_mut::<1>().0, reached),
        _ => {}
    }
    PERMUTED_PANEL.with(|panel| {
        let mut panel = panel.borrow_mut();
        let mut first = 0;
        while first < width {
            let remaining = width - first;
            // The widest panel that fits in the remaining columns.
            let lanes = match remaining {
                32.. => 32,
                16.. => 16,
                8.. => 8,
                4.. => 4,
                _ => 1,
            };
            panel.clear();
            panel.resize(n * lanes, 0.0);
            for (row, target) in panel.chunks_exact_mut(lanes).enumerate() {
                target.copy_from_slice(&block[row * width + first..row * width + first + lanes]);
            }
            match lanes {
                32 => solve_panel::<32>(factor, panel.as_chunks_mut::<32>().0, reached),
                16 => solve_panel::<16>(factor, panel.as_chunks_mut::<16>().0, reached),
                8 => solve_panel::<8>(factor, panel.as_chunks_mut::<8>().0, reached),
                4 => solve_panel::<4>(factor, panel.as_chunks_mut::<4>().0, reached),
                _ => solve_panel::<1>(factor, panel.as_chunks_mut::<1>().0, reached),
            }
            for (row, source) in panel.chunks_exact(lanes).enumerate() {
                block[row * width + first..row * width + first + lanes].copy_from_slice(source);
            }
            first += lanes;
        }
    });
}

/// `panel[new] = block[forward[new]]`, rows of `width` values.
fn gather(forward: &[usize], block: &[f64], width: usize, panel: &mut [f64]) {
    for (new, &old) in forward.iter().enumerate() {
        panel[new * width..(new + 1) * width]
            .copy_from_slice(&block[old * width..(old + 1) * width]);
    }
}

/// Inverse of [`gather`].
fn scatter(forward: &[usize], panel: &[f64], width: usize, block: &mut [f64]) {
    for (new, &old) in forward.iter().enumerate() {
        block[old * width..(old + 1) * width]
            .copy_from_slice(&panel[new * width..(new + 1) * width]);
    }
}

/// `reached`: the columns of the forward sweep ([`reach`]), or `None` for all of them.
fn solve_panel<const LANES: usize>(
    factor: &PanelFactor<'_>,
    x: &mut [[f64; LANES]],
    reached: Option<&[usize]>,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features this function is compiled for.
            unsafe { solve_panel_avx512::<LANES>(factor, x, reached) };
            return;
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features this function is compiled for.
            unsafe { solve_panel_avx2::<LANES>(factor, x, reached) };
            return;
        }
    }
    substitute::<LANES, false>(factor, x, reached);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn solve_panel_avx512<const LANES: usize>(
    factor: &PanelFactor<'_>,
    x: &mut [[f64; LANES]],
    reached: Option<&[usize]>,
) {
    substitute::<LANES, true>(factor, x, reached);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn solve_panel_avx2<const LANES: usize>(
    factor: &PanelFactor<'_>,
    x: &mut [[f64; LANES]],
    reached: Option<&[usize]>,
) {
    substitute::<LANES, true>(factor, x, reached);
}

/// `x − l·y`, fused where the caller is compiled with FMA.
#[inline(always)]
fn subtract_product<const FUSED: bool>(x: f64, l: f64, y: f64) -> f64 {
    if FUSED { (-l).mul_add(y, x) } else { x - l * y }
}

/// Forward then backward substitution, `x ← L⁻ᵀ L⁻¹ x`, on a permuted panel; the forward
/// sweep visits the `reached` columns only where given (the others hold zeros throughout).
#[inline(always)]
fn substitute<const LANES: usize, const FUSED: bool>(
    factor: &PanelFactor<'_>,
    x: &mut [[f64; LANES]],
    reached: Option<&[usize]>,
) {
    let n = x.len();
    let col_offsets = factor.col_offsets;
    let row_indices = factor.row_indices;
    let values = factor.values;
    let inverse_diagonal = factor.inverse_diagonal;
    // === Forward: L y = b, column by column (L is stored by columns).
    match reached {
        Some(columns) => {
            for &j in columns {
                forward_column::<LANES, FUSED>(factor, x, j);
            }
        }
        None => {
            for j in 0..n {
                forward_column::<LANES, FUSED>(factor, x, j);
            }
        }
    }
    // === Backward: Lᵀ x = y, each unknown a dot product over one column of L.
    for j in (0..n).rev() {
        let mut accumulator = x[j];
        for k in col_offsets[j] + 1..col_offsets[j + 1] {
            let (i, l) = (row_indices[k], values[k]);
            let xi = x[i];
            for c in 0..LANES {
                accumulator[c] = subtract_product::<FUSED>(accumulator[c], l, xi[c]);
            }
        }
        for c in 0..LANES {
            accumulator[c] *= inverse_diagonal[j];
        }
        x[j] = accumulator;
    }
}

/// One column of the forward substitution: `y_j = x_j / L_jj`, then `x_i −= L_ij y_j` below.
/// A function, not a closure, so that it inherits the caller's target features when inlined.
#[inline(always)]
fn forward_column<const LANES: usize, const FUSED: bool>(
    factor: &PanelFactor<'_>,
    x: &mut [[f64; LANES]],
    j: usize,
) {
    let mut xj = x[j];
    for c in 0..LANES {
        xj[c] *= factor.inverse_diagonal[j];
    }
    x[j] = xj;
    for k in factor.col_offsets[j] + 1..factor.col_offsets[j + 1] {
        let (i, l) = (factor.row_indices[k], factor.values[k]);
        let xi = &mut x[i];
        for c in 0..LANES {
            xi[c] = subtract_product::<FUSED>(xi[c], l, xj[c]);
        }
    }
}
