//! Symmetric positive definite test matrices assembled by hand, for the backend tests.

/// A symmetric matrix with a full (both triangles), sorted CSC pattern.
#[derive(Debug, Clone)]
pub(crate) struct TestMatrix {
    pub num_rows: usize,
    pub col_offsets: Vec<usize>,
    pub row_indices: Vec<usize>,
    pub values: Vec<f64>,
}

impl TestMatrix {
    pub fn pattern(&self) -> super::SymmetricPattern<'_> {
        super::SymmetricPattern {
            num_rows: self.num_rows,
            col_offsets: &self.col_offsets,
            row_indices: &self.row_indices,
        }
    }

    /// `A x` for a row-major block of `width` columns.
    pub fn multiply(&self, x: &[f64], width: usize) -> Vec<f64> {
        let mut out = vec![0.0; x.len()];
        for column in 0..self.num_rows {
            for slot in self.col_offsets[column]..self.col_offsets[column + 1] {
                let row = self.row_indices[slot];
                for c in 0..width {
                    out[row * width + c] += self.values[slot] * x[column * width + c];
                }
            }
        }
        out
    }
}

/// Deterministic pseudo-random numbers in [0, 1) (SplitMix64), so tests need no rand crate.
pub(crate) fn unit_random(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// `shift·I + L` where L is the weighted graph Laplacian of a `rows × columns` grid with
/// diagonal links (a triangulated grid's pattern), random positive weights, and vertex order
/// shuffled so that the ordering matters. SPD for any `shift > 0`.
pub(crate) fn grid_laplacian(rows: usize, columns: usize, shift: f64, seed: u64) -> TestMatrix {
    let n = rows * columns;
    let mut state = seed;
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (unit_random(&mut state) * (i + 1) as f64) as usize;
        order.swap(i, j.min(i));
    }
    let mut entries: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    let mut diagonal = vec![shift; n];
    let index = |r: usize, c: usize| order[r * columns + c];
    for r in 0..rows {
        for c in 0..columns {
            let mut neighbours = Vec::new();
            if c + 1 < columns {
                neighbours.push(index(r, c + 1));
            }
            if r + 1 < rows {
                neighbours.push(index(r + 1, c));
            }
            if r + 1 < rows && c + 1 < columns {
                neighbours.push(index(r + 1, c + 1));
            }
            let a = index(r, c);
            for b in neighbours {
                let weight = 0.1 + unit_random(&mut state);
                entries[a].push((b, -weight));
                entries[b].push((a, -weight));
                diagonal[a] += weight;
                diagonal[b] += weight;
            }
        }
    }
    let mut col_offsets = vec![0];
    let mut row_indices = Vec::new();
    let mut values = Vec::new();
    for (column, mut list) in entries.into_iter().enumerate() {
        list.push((column, diagonal[column]));
        list.sort_by_key(|&(row, _)| row);
        for (row, value) in list {
            row_indices.push(row);
            values.push(value);
        }
        col_offsets.push(row_indices.len());
    }
    TestMatrix { num_rows: n, col_offsets, row_indices, values }
}
