//! The cotan Laplacian `S` (positive semi-definite stiffness, weak form): a sparsity pattern
//! built once per connectivity, values refilled per geometry, and the VJP of the refill.
//!
//! This is based on: Pinkall & Polthier, "Computing Discrete Minimal Surfaces and Their
//! Conjugates" (1993), eq. (5); the sign and the weak form follow geometry-central's
//! `cotanLaplacian` (= −libigl `cotmatrix`).

use nalgebra_sparse::{CscMatrix, pattern::SparsityPattern};

use crate::CalculusError;
use crate::geometry::{corner_cotans, corner_lengths_from_positions, validate_corner_lengths};
use crate::topology::check_faces;

/// The symmetric `#V × #V` sparsity pattern of `S` (and of `M + tS`, `S + δM`) for one
/// connectivity, with the value slot of every face's nine vertex pairs, so that refilling values
/// after the positions change is one pass over the faces with no search and no allocation
/// beyond the output.
///
/// The pattern holds every diagonal entry (even of an unreferenced vertex, whose row is then
/// zero) and `(i, j)`, `(j, i)` for every pair of distinct vertices sharing a face: on a
/// simplicial mesh `nnz = #V + 2#E`. Δ-complex faces are allowed (two faces meeting along two
/// edges, repeated vertex pairs, even a repeated vertex within a face): contributions to a
/// shared slot are summed.
#[derive(Debug, Clone)]
pub struct LaplacianAssembly {
    pattern: SparsityPattern,
    diagonal_slots: Vec<usize>,
    face_slots: Vec<[usize; 9]>,
}

impl LaplacianAssembly {
    /// Builds the pattern of `faces` over `num_vertices` vertices.
    ///
    /// # Panics
    /// If a face refers to a vertex `>= num_vertices`; use [`LaplacianAssembly::try_new`] on
    /// unchecked user data.
    pub fn new(num_vertices: usize, faces: &[[u32; 3]]) -> Self {
        match Self::try_new(num_vertices, faces) {
            Ok(assembly) => assembly,
            Err(error) => panic!("LaplacianAssembly::new: {error}"),
        }
    }

    /// Builds the pattern of `faces` over `num_vertices` vertices.
    ///
    /// # Errors
    /// [`CalculusError::VertexOutOfRange`] for a vertex index `>= num_vertices`.
    pub fn try_new(num_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, CalculusError> {
        check_faces(num_vertices, faces)?;

        // === Bucket the rows of each column: the diagonal plus both orders of each face pair
        // (a counting pass, then a fill pass; no global sort).
        let mut bucket_offsets = vec![1usize; num_vertices + 1];
        bucket_offsets[0] = 0;
        for face in faces {
            for &v in face {
                bucket_offsets[v as usize + 1] += 2;
            }
        }
        for i in 0..num_vertices {
            bucket_offsets[i + 1] += bucket_offsets[i];
        }
        let mut buckets = vec![0usize; bucket_offsets[num_vertices]];
        let mut next = bucket_offsets[..num_vertices].to_vec();
        for (i, slot) in next.iter_mut().enumerate() {
            buckets[*slot] = i;
            *slot += 1;
        }
        for face in faces {
            for b in 0..3 {
                let col = face[b] as usize;
                for a in [(b + 1) % 3, (b + 2) % 3] {
                    buckets[next[col]] = face[a] as usize;
                    next[col] += 1;
                }
            }
        }

        // === Compressed columns: sort and deduplicate each bucket
        let mut col_offsets = vec![0usize; num_vertices + 1];
        let mut row_indices = Vec::with_capacity(buckets.len());
        for col in 0..num_vertices {
            let bucket = &mut buckets[bucket_offsets[col]..bucket_offsets[col + 1]];
            bucket.sort_unstable();
            let start = row_indices.len();
            for &row in bucket.iter() {
                if row_indices.len() == start || row_indices.last() != Some(&row) {
                    row_indices.push(row);
                }
            }
            col_offsets[col + 1] = row_indices.len();
        }
        let slot = |row: usize, col: usize| -> usize {
            let start = col_offsets[col];
            let rows = &row_indices[start..col_offsets[col + 1]];
            start + rows.binary_search(&row).expect("every face pair is in the pattern")
        };

        // === Slots of the diagonal and of each face's nine pairs
        let diagonal_slots: Vec<usize> = (0..num_vertices).map(|i| slot(i, i)).collect();
        let face_slots: Vec<[usize; 9]> = faces
            .iter()
            .map(|face| {
                let mut slots = [0usize; 9];
                for a in 0..3 {
                    for b in 0..3 {
                        slots[3 * a + b] = slot(face[a] as usize, face[b] as usize);
                    }
                }
                slots
            })
            .collect();

        let pattern = SparsityPattern::try_from_offsets_and_indices(
            num_vertices,
            num_vertices,
            col_offsets,
            row_indices,
        )
        .expect("the pattern is built sorted and in range");
        Ok(Self { pattern, diagonal_slots, face_slots })
    }

    /// The number of vertices (rows and columns).
    pub fn num_vertices(&self) -> usize {
        self.diagonal_slots.len()
    }

    /// The number of faces the pattern was built from.
    pub fn num_faces(&self) -> usize {
        self.face_slots.len()
    }

    /// The number of stored entries.
    pub fn nnz(&self) -> usize {
        self.pattern.nnz()
    }

    /// CSC column offsets (`#V + 1` entries).
    pub fn col_offsets(&self) -> &[usize] {
        self.pattern.major_offsets()
    }

    /// CSC row indices, sorted within each column; the pattern is symmetric.
    pub fn row_indices(&self) -> &[usize] {
        self.pattern.minor_indices()
    }

    /// The pattern itself (clone it to build other matrices on it).
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }

    /// Value slot of the diagonal entry `(i, i)`.
    pub fn diagonal_slots(&self) -> &[usize] {
        &self.diagonal_slots
    }

    /// `face_slots()[f][3 * a + b]` = value slot of the entry (row `v_a`, column `v_b`), where
    /// `v_a` = `faces[f][a]`. Both orders are present because the pattern is symmetric.
    pub fn face_slots(&self) -> &[[usize; 9]] {
        &self.face_slots
    }

    /// Values of the PSD cotan stiffness `S` on this pattern:
    /// `S_ij = −½ Σ cot θ` over the corners opposite the edges joining `i` and `j`
    /// (`−½(cot α_ij + cot β_ij)` on a simplicial mesh), `S_ii = −Σ_{j≠i} S_ij`.
    /// Weak form (integrated over dual cells): `uᵀ S u = ∫ |∇u|²`. `corner_cotans` has one
    /// triple per face, as [`crate::corner_cotans`] returns.
    pub fn stiffness_values(&self, corner_cotans: &[[f64; 3]]) -> Vec<f64> {
        let mut values = vec![0.0; self.nnz()];
        self.add_stiffness_values(corner_cotans, 1.0, &mut values);
        values
    }

    /// Adds `scale · S` (see [`LaplacianAssembly::stiffness_values`]) to `values`, which must
    /// have one entry per slot: the allocation-free form for `M + tS` and friends.
    pub fn add_stiffness_values(&self, corner_cotans: &[[f64; 3]], scale: f64, values: &mut [f64]) {
        assert_eq!(corner_cotans.len(), self.face_slots.len(), "stiffness: one triple per face");
        assert_eq!(values.len(), self.nnz(), "stiffness: one value per slot");
        for (slots, cot) in self.face_slots.iter().zip(corner_cotans) {
            for c in 0..3 {
                // The edge opposite corner c joins corners a and b.
                let (a, b) = ((c + 1) % 3, (c + 2) % 3);
                let weight = 0.5 * scale * cot[c];
                values[slots[3 * a + b]] -= weight;
                values[slots[3 * b + a]] -= weight;
                values[slots[3 * a + a]] += weight;
                values[slots[3 * b + b]] += weight;
            }
        }
    }

    /// VJP of [`LaplacianAssembly::stiffness_values`]: given `S̄` on the slots, the bar on the
    /// corner cotangents, `c̄_c = ½ (S̄_aa + S̄_bb − S̄_ab − S̄_ba)` for the edge `ab` opposite `c`.
    pub fn stiffness_values_vjp(&self, values_bar: &[f64]) -> Vec<[f64; 3]> {
        assert_eq!(values_bar.len(), self.nnz(), "stiffness_values_vjp: one bar per slot");
        self.face_slots
            .iter()
            .map(|slots| {
                let mut bar = [0.0; 3];
                for c in 0..3 {
                    let (a, b) = ((c + 1) % 3, (c + 2) % 3);
                    bar[c] = 0.5
                        * (values_bar[slots[3 * a + a]] + values_bar[slots[3 * b + b]]
                            - values_bar[slots[3 * a + b]]
                            - values_bar[slots[3 * b + a]]);
                }
                bar
            })
            .collect()
    }

    /// Values of a diagonal matrix (e.g. the lumped mass) on this pattern: zeros off the diagonal.
    pub fn diagonal_values(&self, diagonal: &[f64]) -> Vec<f64> {
        assert_eq!(diagonal.len(), self.num_vertices(), "diagonal_values: one entry per vertex");
        let mut values = vec![0.0; self.nnz()];
        for (&slot, &d) in self.diagonal_slots.iter().zip(diagonal) {
            values[slot] = d;
        }
        values
    }

    /// Wraps values on this pattern into a CSC matrix (clones the pattern, O(nnz)).
    pub fn to_csc(&self, values: Vec<f64>) -> CscMatrix<f64> {
        CscMatrix::try_from_pattern_and_values(self.pattern.clone(), values)
            .expect("to_csc: one value per slot of the pattern")
    }
}

/// One-off PSD cotan Laplacian `S` of a mesh from its positions (`#V × #V`, weak form, see
/// [`LaplacianAssembly::stiffness_values`]). Use [`LaplacianAssembly`] to refill values when
/// only the positions change.
///
/// # Errors
/// [`CalculusError::VertexOutOfRange`], [`CalculusError::NonFinitePosition`], or
/// [`CalculusError::DegenerateFace`] for a face of zero area.
pub fn cotan_laplacian(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
) -> Result<CscMatrix<f64>, CalculusError> {
    check_faces(positions.len(), faces)?;
    if let Some(vertex) = positions.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(CalculusError::NonFinitePosition { vertex });
    }
    let corner_lengths = corner_lengths_from_positions(positions, faces);
    intrinsic_cotan_laplacian(positions.len(), faces, &corner_lengths)
}

/// One-off PSD cotan Laplacian `S` from per-face corner lengths (intrinsic; Δ-complex faces
/// allowed), `#V × #V`, weak form.
///
/// # Errors
/// [`CalculusError::VertexOutOfRange`], or [`CalculusError::DegenerateFace`] for lengths that
/// do not form a triangle of positive area.
pub fn intrinsic_cotan_laplacian(
    num_vertices: usize,
    faces: &[[u32; 3]],
    corner_lengths: &[[f64; 3]],
) -> Result<CscMatrix<f64>, CalculusError> {
    if corner_lengths.len() != faces.len() {
        return Err(CalculusError::FaceCountMismatch {
            expected: faces.len(),
            found: corner_lengths.len(),
        });
    }
    validate_corner_lengths(corner_lengths)?;
    let assembly = LaplacianAssembly::try_new(num_vertices, faces)?;
    let values = assembly.stiffness_values(&corner_cotans(corner_lengths));
    Ok(assembly.to_csc(values))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_right_triangle_stiffness() {
        // Right angle at vertex 0: the hypotenuse edge [1, 2] gets weight ½ cot 90° = 0 and
        // the legs get ½ cot 45° = ½.
        let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let s = cotan_laplacian(&positions, &[[0, 1, 2]]).unwrap();
        let entry = |i, j| s.get_entry(i, j).unwrap().into_value();
        assert!((entry(0, 1) + 0.5).abs() < 1e-15);
        assert!((entry(0, 2) + 0.5).abs() < 1e-15);
        assert!(entry(1, 2).abs() < 1e-15);
        assert!((entry(0, 0) - 1.0).abs() < 1e-15);
        assert!((entry(1, 1) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn delta_complex_duplicates_are_summed() {
        // Two faces over the same three vertices (a "pillow"): every pair appears twice.
        let faces = [[0, 1, 2], [0, 2, 1]];
        let assembly = LaplacianAssembly::new(3, &faces);
        assert_eq!(assembly.nnz(), 9);
        let cot = [[1.0, 2.0, 3.0], [1.0, 3.0, 2.0]];
        let values = assembly.stiffness_values(&cot);
        let s = assembly.to_csc(values);
        // Edge [1, 2] is opposite corner 0 in both faces: −½(1 + 1).
        assert!((s.get_entry(1, 2).unwrap().into_value() + 1.0).abs() < 1e-15);
        // A face with a repeated vertex contributes nothing to that vertex pair.
        let degenerate = LaplacianAssembly::new(2, &[[0, 1, 1]]);
        let values = degenerate.stiffness_values(&[[5.0, 1.0, 1.0]]);
        let s = degenerate.to_csc(values);
        assert!((s.get_entry(0, 1).unwrap().into_value() + 1.0).abs() < 1e-15);
        assert!((s.get_entry(1, 1).unwrap().into_value() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn errors_are_reported() {
        let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(
            cotan_laplacian(&positions, &[[0, 1, 2]]).unwrap_err(),
            CalculusError::DegenerateFace { face: 0 }
        );
        assert!(matches!(
            cotan_laplacian(&positions, &[[0, 1, 3]]),
            Err(CalculusError::VertexOutOfRange { face: 0, vertex: 3, .. })
        ));
        let nan = [[0.0, 0.0, 0.0], [1.0, f64::NAN, 0.0], [0.0, 1.0, 0.0]];
        assert_eq!(
            cotan_laplacian(&nan, &[[0, 1, 2]]).unwrap_err(),
            CalculusError::NonFinitePosition { vertex: 1 }
        );
    }
}
