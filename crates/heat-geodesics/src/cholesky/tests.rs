//! Tests of the Cholesky backends on SPD matrices assembled in `test_matrices`.

use super::test_matrices::{TestMatrix, grid_laplacian, unit_random};
use super::*;
use proptest::prelude::*;

fn random_block(n: usize, width: usize, seed: u64) -> Vec<f64> {
    let mut state = seed;
    (0..n * width).map(|_| unit_random(&mut state) - 0.5).collect()
}

/// ‖A x − b‖ / ‖b‖ over the whole block.
fn relative_residual(matrix: &TestMatrix, x: &[f64], b: &[f64], width: usize) -> f64 {
    let ax = matrix.multiply(x, width);
    let error: f64 = ax.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum();
    let norm: f64 = b.iter().map(|q| q * q).sum();
    (error / norm).sqrt()
}

fn solve_with(backend: CholeskyBackend, matrix: &TestMatrix, b: &[f64], width: usize) -> Vec<f64> {
    let mut factorization = backend.analyze(matrix.pattern()).unwrap();
    factorization.refactor(&matrix.values).unwrap();
    let mut x = b.to_vec();
    factorization.solve_in_place(&mut x, width);
    x
}

#[test]
fn both_backends_solve_every_panel_width() {
    // Widths cover each kernel lane count, padded remainders, and several panels.
    let matrix = grid_laplacian(13, 17, 1e-3, 7);
    for width in [1, 2, 3, 4, 7, 8, 15, 16, 31, 32, 33, 70] {
        let b = random_block(matrix.num_rows, width, width as u64);
        for backend in [CholeskyBackend::Faer, CholeskyBackend::NalgebraSparse] {
            let x = solve_with(backend, &matrix, &b, width);
            let residual = relative_residual(&matrix, &x, &b, width);
            assert!(residual < 1e-11, "{backend:?} width {width}: residual {residual:e}");
        }
    }
}

#[test]
fn permuted_solves_equal_the_unpermuted_ones() {
    // The permuted entry point runs the same kernel on rows already in the factor's order, so
    // it must give bit-identical values once the rows are put back.
    let matrix = grid_laplacian(11, 9, 1e-2, 5);
    let n = matrix.num_rows;
    for width in [1, 3, 4, 8, 16, 32, 40, 70] {
        let b = random_block(n, width, 100 + width as u64);
        for backend in [CholeskyBackend::Faer, CholeskyBackend::NalgebraSparse] {
            let mut factorization = backend.analyze(matrix.pattern()).unwrap();
            factorization.refactor(&matrix.values).unwrap();
            let mut x = b.clone();
            factorization.solve_in_place(&mut x, width);
            let forward: Vec<usize> =
                factorization.ordering().map_or_else(|| (0..n).collect(), <[usize]>::to_vec);
            let mut permuted: Vec<f64> = forward
                .iter()
                .flat_map(|&old| b[old * width..(old + 1) * width].to_vec())
                .collect();
            factorization.solve_permuted_in_place(&mut permuted, width);
            for (new, &old) in forward.iter().enumerate() {
                assert_eq!(
                    permuted[new * width..(new + 1) * width],
                    x[old * width..(old + 1) * width],
                    "{backend:?} width {width} row {old}"
                );
            }
        }
    }
}

#[test]
fn backends_and_faer_stock_solve_agree() {
    let matrix = grid_laplacian(20, 23, 1e-2, 3);
    let width = 37;
    let b = random_block(matrix.num_rows, width, 11);
    let faer = solve_with(CholeskyBackend::Faer, &matrix, &b, width);
    let nalgebra = solve_with(CholeskyBackend::NalgebraSparse, &matrix, &b, width);
    let mut stock = FaerCholesky::analyze(matrix.pattern()).unwrap();
    stock.refactor(&matrix.values).unwrap();
    let mut faer_stock = b.clone();
    stock.solve_in_place_with_faer(&mut faer_stock, width);
    let scale = faer.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..faer.len() {
        assert!((faer[i] - nalgebra[i]).abs() <= 1e-12 * scale, "faer vs nalgebra at {i}");
        assert!((faer[i] - faer_stock[i]).abs() <= 1e-12 * scale, "kernel vs faer solve at {i}");
    }
}

#[test]
fn amd_reduces_fill_on_a_shuffled_grid() {
    // A 30×30 grid in natural order has a bandwidth-30 factor (~27k entries); a shuffled order
    // without reordering would be far worse. AMD must beat the banded fill.
    let matrix = grid_laplacian(30, 30, 1.0, 5);
    let factorization = FaerCholesky::analyze(matrix.pattern()).unwrap();
    assert!(factorization.factor_nonzeros() < 20_000, "fill {}", factorization.factor_nonzeros());
}

#[test]
fn refactor_uses_the_new_values_and_fresh_shares_the_analysis() {
    let first = grid_laplacian(9, 11, 0.5, 1);
    let mut second = first.clone();
    for value in &mut second.values {
        *value *= 3.0;
    }
    let b = random_block(first.num_rows, 5, 2);
    for backend in [CholeskyBackend::Faer, CholeskyBackend::NalgebraSparse] {
        let mut factorization = backend.analyze(first.pattern()).unwrap();
        factorization.refactor(&first.values).unwrap();
        factorization.refactor(&second.values).unwrap();
        let mut x = b.clone();
        factorization.solve_in_place(&mut x, 5);
        assert!(relative_residual(&second, &x, &b, 5) < 1e-12, "{backend:?} refactor");
        let mut other = factorization.fresh();
        other.refactor(&first.values).unwrap();
        let mut y = b.clone();
        other.solve_in_place(&mut y, 5);
        assert!(relative_residual(&first, &y, &b, 5) < 1e-12, "{backend:?} fresh");
    }
}

#[test]
fn indefinite_and_non_finite_matrices_are_reported() {
    let mut matrix = grid_laplacian(6, 6, 1.0, 9);
    for backend in [CholeskyBackend::Faer, CholeskyBackend::NalgebraSparse] {
        let mut factorization = backend.analyze(matrix.pattern()).unwrap();
        let mut indefinite = matrix.values.clone();
        for column in 0..matrix.num_rows {
            for slot in matrix.col_offsets[column]..matrix.col_offsets[column + 1] {
                if matrix.row_indices[slot] == column && column == 17 {
                    indefinite[slot] = -5.0;
                }
            }
        }
        assert!(matches!(
            factorization.refactor(&indefinite),
            Err(FactorizationError::NotPositiveDefinite { .. })
        ));
        let mut poisoned = matrix.values.clone();
        poisoned[4] = f64::NAN;
        assert_eq!(
            factorization.refactor(&poisoned),
            Err(FactorizationError::NonFiniteValue { slot: 4 })
        );
    }
    matrix.values[0] = f64::INFINITY;
    let mut factorization = CholeskyBackend::Faer.analyze(matrix.pattern()).unwrap();
    assert_eq!(
        factorization.refactor(&matrix.values),
        Err(FactorizationError::NonFiniteValue { slot: 0 })
    );
}

#[test]
#[should_panic(expected = "solve before a successful numeric factorization")]
fn solving_after_a_failed_factorization_panics() {
    let matrix = grid_laplacian(4, 4, 1.0, 1);
    let mut factorization = FaerCholesky::analyze(matrix.pattern()).unwrap();
    let mut bad = matrix.values.clone();
    bad[0] = f64::NAN;
    let _ = factorization.refactor(&bad);
    let mut x = vec![1.0; 16];
    factorization.solve_in_place(&mut x, 1);
}

/// Dense permuted solve and sparse permuted solve of the block that is `values` in `rows`
/// (factor order) and zero elsewhere.
fn dense_and_sparse_solves(
    factorization: &dyn SpdFactorization,
    rows: &[usize],
    width: usize,
    seed: u64,
) -> (Vec<f64>, Vec<f64>) {
    let n = factorization.num_rows();
    let mut state = seed;
    let mut block = vec![0.0; n * width];
    for &row in rows {
        for value in &mut block[row * width..(row + 1) * width] {
            *value = unit_random(&mut state) - 0.5;
        }
    }
    let mut dense = block.clone();
    factorization.solve_permuted_in_place(&mut dense, width);
    factorization.solve_permuted_sparse_in_place(&mut block, width, rows);
    (dense, block)
}

#[test]
fn sparse_right_hand_sides_solve_bit_for_bit_like_dense_ones() {
    // The sparse forward sweep skips only columns whose values are exact zeros in the dense
    // sweep, so the results must be the same bits, for every kernel width and row set.
    let matrix = grid_laplacian(17, 13, 1e-2, 21);
    let n = matrix.num_rows;
    let mut factorization = FaerCholesky::analyze(matrix.pattern()).unwrap();
    factorization.refactor(&matrix.values).unwrap();
    let row_sets: [Vec<usize>; 5] = [
        vec![0],
        vec![n - 1],
        (40..72).collect(),
        vec![3, 150, 7, 150, 99],
        (0..n).step_by(5).collect(),
    ];
    for width in [1, 3, 8, 16, 32, 40] {
        for (set, rows) in row_sets.iter().enumerate() {
            let (dense, sparse) =
                dense_and_sparse_solves(&factorization, rows, width, (set * 100 + width) as u64);
            let same = dense.iter().zip(&sparse).all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "width {width}, row set {set}: sparse solve differs");
        }
    }
    // The nalgebra backend's default (a dense solve) meets the same contract.
    let mut reference = CholeskyBackend::NalgebraSparse.analyze(matrix.pattern()).unwrap();
    reference.refactor(&matrix.values).unwrap();
    let (dense, sparse) = dense_and_sparse_solves(&*reference, &row_sets[2], 8, 5);
    assert_eq!(dense, sparse);
}

#[test]
fn the_reach_is_where_the_forward_substitution_is_structurally_nonzero() {
    // Reference: propagate nonzeros through L's columns in order (j reached ⇒ every row below
    // the diagonal of column j reached), the definition of the sparse forward solve's pattern.
    let matrix = grid_laplacian(12, 9, 1.0, 3);
    let factorization = FaerCholesky::analyze(matrix.pattern()).unwrap();
    let (col_offsets, row_indices) = factorization.factor_pattern();
    let n = matrix.num_rows;
    let parent = panel_kernel::elimination_tree(col_offsets, row_indices);
    for rows in [vec![0], vec![n / 2, 3], (0..n).step_by(7).collect::<Vec<_>>(), vec![]] {
        let mut reached = vec![false; n];
        rows.iter().for_each(|&r| reached[r] = true);
        for j in 0..n {
            if reached[j] {
                for &i in &row_indices[col_offsets[j]..col_offsets[j + 1]] {
                    reached[i] = true;
                }
            }
        }
        let expected: Vec<usize> = (0..n).filter(|&j| reached[j]).collect();
        assert_eq!(panel_kernel::reach(&parent, &rows), expected, "rows {rows:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn random_grids_solve_to_machine_precision(
        rows in 1usize..14, columns in 1usize..14, width in 1usize..40,
        shift in 1e-4f64..10.0, seed in any::<u64>(),
    ) {
        let matrix = grid_laplacian(rows, columns, shift, seed);
        let b = random_block(matrix.num_rows, width, seed ^ 1);
        let faer = solve_with(CholeskyBackend::Faer, &matrix, &b, width);
        let nalgebra = solve_with(CholeskyBackend::NalgebraSparse, &matrix, &b, width);
        prop_assert!(relative_residual(&matrix, &faer, &b, width) < 1e-10);
        prop_assert!(relative_residual(&matrix, &nalgebra, &b, width) < 1e-10);
    }
}
