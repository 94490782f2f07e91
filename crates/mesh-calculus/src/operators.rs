//! Sparse operators assembled from the per-face quantities: the per-face gradient (intrinsic
//! 2-D or extrinsic 3-D), the weak divergence, the exterior derivatives `d0`, `d1` and the
//! diagonal Hodge stars, plus the cotan edge weights (the diagonal of `⋆1`) and their VJP.
//!
//! This is based on: Crane, de Goes, Desbrun, Schröder, "Digital Geometry Processing with
//! Discrete Exterior Calculus" (SIGGRAPH 2013 course), §3–4 (`d0`, `d1`, the diagonal Hodge
//! stars, `S = d0ᵀ ⋆1 d0`), and Crane, Weischedel, Wardetzky, "Geodesics in Heat" (2013), §3.2
//! (gradient and integrated divergence).

use nalgebra_sparse::{CooMatrix, CscMatrix};

use crate::CalculusError;
use crate::topology::EdgeTopology;

/// Intrinsic per-face gradient `G`, shape `2#F × #V`: rows `2f` and `2f + 1` are the x and y
/// components, in face `f`'s own layout (see [`crate::face_hat_gradients`]), of the gradient of
/// the piecewise-linear interpolant: `(G u)_f = Σ_c u_{v_c} ∇φ_c`. A pointwise (strong)
/// operator; `S = Gᵀ W G` with `W = diag(A_f) ⊗ I₂`. Repeated vertices in a face are summed.
pub fn intrinsic_gradient(
    num_vertices: usize,
    faces: &[[u32; 3]],
    hat_gradients: &[[[f64; 2]; 3]],
) -> CscMatrix<f64> {
    assert_eq!(faces.len(), hat_gradients.len(), "intrinsic_gradient: one triple per face");
    stacked_gradient(num_vertices, faces, hat_gradients)
}

/// Extrinsic per-face gradient `G`, shape `3#F × #V`: rows `3f..3f + 3` are the x, y, z
/// components in ℝ³ of the gradient of the piecewise-linear interpolant on face `f` (tangent to
/// the face; see [`crate::extrinsic_hat_gradients`]). Strong form; `S = Gᵀ W G` with
/// `W = diag(A_f) ⊗ I₃`. libigl's `grad` holds the same entries with the rows ordered by
/// component first (all x, then all y, then all z).
pub fn extrinsic_gradient(
    num_vertices: usize,
    faces: &[[u32; 3]],
    hat_gradients: &[[[f64; 3]; 3]],
) -> CscMatrix<f64> {
    assert_eq!(faces.len(), hat_gradients.len(), "extrinsic_gradient: one triple per face");
    stacked_gradient(num_vertices, faces, hat_gradients)
}

/// Weak (integrated) divergence of a per-face intrinsic vector field, shape `#V × 2#F`:
/// `div = −Gᵀ W`, i.e. `(div X)_i = −Σ_f A_f ∇φ_i^f · X_f`, the negative area-weighted adjoint of
/// [`intrinsic_gradient`]. Sign: `div ∘ G = −S`, so the weak Laplacian `div ∇` is negative
/// semi-definite, as the smooth one is.
pub fn intrinsic_divergence(
    num_vertices: usize,
    faces: &[[u32; 3]],
    hat_gradients: &[[[f64; 2]; 3]],
    face_areas: &[f64],
) -> CscMatrix<f64> {
    assert_eq!(faces.len(), hat_gradients.len(), "intrinsic_divergence: one triple per face");
    assert_eq!(faces.len(), face_areas.len(), "intrinsic_divergence: one area per face");
    stacked_divergence(num_vertices, faces, hat_gradients, face_areas)
}

/// Weak (integrated) divergence of a per-face field in ℝ³, shape `#V × 3#F`: `div = −Gᵀ W`
/// with the [`extrinsic_gradient`] `G` (see [`intrinsic_divergence`] for the sign).
pub fn extrinsic_divergence(
    num_vertices: usize,
    faces: &[[u32; 3]],
    hat_gradients: &[[[f64; 3]; 3]],
    face_areas: &[f64],
) -> CscMatrix<f64> {
    assert_eq!(faces.len(), hat_gradients.len(), "extrinsic_divergence: one triple per face");
    assert_eq!(faces.len(), face_areas.len(), "extrinsic_divergence: one area per face");
    stacked_divergence(num_vertices, faces, hat_gradients, face_areas)
}

/// Whether corner `c` is the first corner of `face` holding its vertex (a Δ-complex face may
/// repeat a vertex; its entries are then summed into the first occurrence).
#[inline]
fn first_occurrence(face: &[u32; 3], c: usize) -> bool {
    (0..c).all(|k| face[k] != face[c])
}

/// `K#F × #V` gradient written straight into CSC: column `v` lists rows `K f + d` of the faces
/// around `v` in face order, so no sort is needed.
fn stacked_gradient<const K: usize>(
    num_vertices: usize,
    faces: &[[u32; 3]],
    hat_gradients: &[[[f64; K]; 3]],
) -> CscMatrix<f64> {
    let mut col_offsets = vec![0usize; num_vertices + 1];
    for face in faces {
        for c in (0..3).filter(|&c| first_occurrence(face, c)) {
            col_offsets[face[c] as usize + 1] += K;
        }
    }
    for v in 0..num_vertices {
        col_offsets[v + 1] += col_offsets[v];
    }
    let nnz = col_offsets[num_vertices];
    let mut next = col_offsets[..num_vertices].to_vec();
    let mut row_indices = vec![0usize; nnz];
    let mut values = vec![0.0; nnz];
    for (f, (face, g)) in faces.iter().zip(hat_gradients).enumerate() {
        for c in (0..3).filter(|&c| first_occurrence(face, c)) {
            let v = face[c] as usize;
            for d in 0..K {
                let sum: f64 = (c..3).filter(|&k| face[k] == face[c]).map(|k| g[k][d]).sum();
                row_indices[next[v]] = K * f + d;
                values[next[v]] = sum;
                next[v] += 1;
            }
        }
    }
    CscMatrix::try_from_csc_data(K * faces.len(), num_vertices, col_offsets, row_indices, values)
        .expect("the gradient pattern is built sorted")
}

/// `#V × K#F` weak divergence `−Gᵀ W` written straight into CSC: column `K f + d` lists the
/// (sorted, distinct) vertices of face `f`.
fn stacked_divergence<const K: usize>(
    num_vertices: usize,
    faces: &[[u32; 3]],
    hat_gradients: &[[[f64; K]; 3]],
    face_areas: &[f64],
) -> CscMatrix<f64> {
    let mut col_offsets = Vec::with_capacity(K * faces.len() + 1);
    let mut row_indices = Vec::with_capacity(3 * K * faces.len());
    let mut values = Vec::with_capacity(3 * K * faces.len());
    col_offsets.push(0);
    for ((face, g), &area) in faces.iter().zip(hat_gradients).zip(face_areas) {
        let mut corners = [0usize, 1, 2];
        corners.sort_unstable_by_key(|&c| face[c]);
        for d in 0..K {
            for (k, &c) in corners.iter().enumerate() {
                if k > 0 && face[corners[k - 1]] == face[c] {
                    *values.last_mut().expect("a previous entry") -= area * g[c][d];
                    continue;
                }
                row_indices.push(face[c] as usize);
                values.push(-area * g[c][d]);
            }
            col_offsets.push(row_indices.len());
        }
    }
    CscMatrix::try_from_csc_data(num_vertices, K * faces.len(), col_offsets, row_indices, values)
        .expect("the divergence pattern is built sorted")
}

/// Exterior derivative on 0-forms, shape `#E × #V`: `(d0 u)_e = u_b − u_a` for edge `e = [a, b]`
/// (edges oriented from the smaller to the larger index, as [`EdgeTopology::edges`]).
/// Purely combinatorial.
pub fn exterior_derivative_0(num_vertices: usize, edges: &[[u32; 2]]) -> CscMatrix<f64> {
    let mut coo = CooMatrix::new(edges.len(), num_vertices);
    for (e, &[a, b]) in edges.iter().enumerate() {
        coo.push(e, a as usize, -1.0);
        coo.push(e, b as usize, 1.0);
    }
    CscMatrix::from(&coo)
}

/// Exterior derivative on 1-forms, shape `#F × #E`: `(d1 ω)_f = Σ_c ±ω_{e(f,c)}`, `+` where face
/// `f` (counter-clockwise) traverses edge `e(f, c)` from its first to its second endpoint.
/// `d1 d0 = 0`. Needs a simplicial mesh (edges determined by their endpoints).
pub fn exterior_derivative_1(faces: &[[u32; 3]], topology: &EdgeTopology) -> CscMatrix<f64> {
    assert_eq!(faces.len(), topology.face_edges.len(), "exterior_derivative_1: faces of topology");
    let mut coo = CooMatrix::new(faces.len(), topology.edges.len());
    for (f, (face, edges)) in faces.iter().zip(&topology.face_edges).enumerate() {
        for c in 0..3 {
            let e = edges[c] as usize;
            let from = face[(c + 1) % 3];
            let sign = if topology.edges[e][0] == from { 1.0 } else { -1.0 };
            coo.push(f, e, sign);
        }
    }
    CscMatrix::from(&coo)
}

/// Cotan weight of each edge, `w_e = ½ Σ cot θ` over the (one or two) corners opposite `e`:
/// the diagonal of the Hodge star `⋆1` (ratio of dual to primal edge length). Shape `#E`.
/// Works on Δ-complexes: `face_edges` may be those of [`crate::IntrinsicDelaunay`].
pub fn edge_cotan_weights(
    face_edges: &[[u32; 3]],
    num_edges: usize,
    corner_cotans: &[[f64; 3]],
) -> Vec<f64> {
    assert_eq!(face_edges.len(), corner_cotans.len(), "edge_cotan_weights: one triple per face");
    let mut weights = vec![0.0; num_edges];
    for (edges, cot) in face_edges.iter().zip(corner_cotans) {
        for c in 0..3 {
            weights[edges[c] as usize] += 0.5 * cot[c];
        }
    }
    weights
}

/// VJP of [`edge_cotan_weights`]: bar on the corner cotangents, `c̄_{f,c} = ½ w̄_{e(f,c)}`.
pub fn edge_cotan_weights_vjp(face_edges: &[[u32; 3]], weights_bar: &[f64]) -> Vec<[f64; 3]> {
    face_edges
        .iter()
        .map(|e| {
            [
                0.5 * weights_bar[e[0] as usize],
                0.5 * weights_bar[e[1] as usize],
                0.5 * weights_bar[e[2] as usize],
            ]
        })
        .collect()
}

/// A diagonal CSC matrix with the given diagonal (shape `n × n`).
pub fn diagonal_matrix(diagonal: &[f64]) -> CscMatrix<f64> {
    let n = diagonal.len();
    CscMatrix::try_from_csc_data(n, n, (0..=n).collect(), (0..n).collect(), diagonal.to_vec())
        .expect("a diagonal pattern is valid")
}

/// Hodge star on 0-forms, `⋆0 = diag(vertex dual areas)`, shape `#V × #V`
/// (pass [`crate::lumped_mass`] or [`crate::vertex_dual_areas`]).
pub fn hodge_star_0(vertex_dual_areas: &[f64]) -> CscMatrix<f64> {
    diagonal_matrix(vertex_dual_areas)
}

/// Hodge star on 1-forms, `⋆1 = diag(w_e)` with the cotan weights of [`edge_cotan_weights`],
/// shape `#E × #E`. `S = d0ᵀ ⋆1 d0`.
pub fn hodge_star_1(edge_cotan_weights: &[f64]) -> CscMatrix<f64> {
    diagonal_matrix(edge_cotan_weights)
}

/// Hodge star on 2-forms, `⋆2 = diag(1 / A_f)`, shape `#F × #F`.
///
/// # Errors
/// [`CalculusError::DegenerateFace`] for a face whose area is not finite and positive.
pub fn hodge_star_2(face_areas: &[f64]) -> Result<CscMatrix<f64>, CalculusError> {
    if let Some(face) = face_areas.iter().position(|a| !(a.is_finite() && *a > 0.0)) {
        return Err(CalculusError::DegenerateFace { face });
    }
    let inverse: Vec<f64> = face_areas.iter().map(|a| 1.0 / a).collect();
    Ok(diagonal_matrix(&inverse))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_vertices_are_summed_in_gradient_and_divergence() {
        // Face 0 lists vertex 1 twice (a Δ-complex face); its two columns merge into one.
        let faces = [[0, 1, 1], [0, 1, 2]];
        let g = [[[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]], [[7.0, 8.0], [9.0, 10.0], [11.0, 12.0]]];
        let gradient = intrinsic_gradient(3, &faces, &g);
        let entry = |m: &CscMatrix<f64>, i, j| m.get_entry(i, j).map_or(0.0, |e| e.into_value());
        assert_eq!(entry(&gradient, 0, 1), 8.0);
        assert_eq!(entry(&gradient, 1, 1), 10.0);
        assert_eq!(entry(&gradient, 2, 2), 11.0);
        assert_eq!(gradient.nnz(), 2 * 2 + 2 * 3);
        let divergence = intrinsic_divergence(3, &faces, &g, &[0.5, 2.0]);
        let areas_of_rows = [0.5, 0.5, 2.0, 2.0];
        for i in 0..4 {
            for j in 0..3 {
                let expected = -areas_of_rows[i] * entry(&gradient, i, j);
                assert_eq!(entry(&divergence, j, i), expected);
            }
        }
    }
}
