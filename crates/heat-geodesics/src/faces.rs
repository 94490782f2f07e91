//! Per-face work of the heat method on row-major panels of right-hand sides: the normalized
//! heat gradient and its weak divergence (forward), and the reverse of both (backward).
//!
//! A panel stores `blocks` lane blocks of [`LANES`] columns per vertex: the value of column
//! `LANES·b + l` at vertex `v` is `panel[v * blocks + b][l]`. Working on whole lane blocks lets
//! the compiler vectorize across columns, including the per-face reductions of the backward.
//!
//! This is based on: Crane, Weischedel, Wardetzky, "Geodesics in Heat" (2013), Algorithm 1,
//! steps II–III, in the weak (integrated) form of DESIGN.md §4.

/// Columns per lane block.
pub(crate) const LANES: usize = 8;

/// One lane block: the values of [`LANES`] columns at one vertex.
pub(crate) type Lane = [f64; LANES];

/// The per-face data the face kernels read.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FaceData<'a> {
    /// Faces of the triangulation the operators are built on.
    pub faces: &'a [[u32; 3]],
    /// `A_f`.
    pub areas: &'a [f64],
    /// `∇φ_c` of each corner in the face's 2-D layout.
    pub hat_gradients: &'a [[[f64; 2]; 3]],
}

/// `Y = Γ / sqrt(|Γ|² + ε²)` with `Γ = Σ_c u_c ∇φ_c`, for one lane block; returns
/// `(Γ, Y, 1/sqrt(|Γ|² + ε²))` with zeros where `|Γ|² + ε² = 0`.
#[inline(always)]
fn normalized_gradient(
    u: [&Lane; 3],
    g: &[[f64; 2]; 3],
    epsilon_squared: f64,
) -> ([Lane; 2], [Lane; 2], Lane) {
    let mut gamma = [[0.0; LANES]; 2];
    let mut y = [[0.0; LANES]; 2];
    let mut inverse = [0.0; LANES];
    for l in 0..LANES {
        let gx = u[0][l] * g[0][0] + u[1][l] * g[1][0] + u[2][l] * g[2][0];
        let gy = u[0][l] * g[0][1] + u[1][l] * g[1][1] + u[2][l] * g[2][1];
        let squared = gx * gx + gy * gy + epsilon_squared;
        // An exactly zero gradient (ε = 0) has no direction; it contributes nothing.
        let r = if squared > 0.0 { 1.0 / squared.sqrt() } else { 0.0 };
        gamma[0][l] = gx;
        gamma[1][l] = gy;
        y[0][l] = gx * r;
        y[1][l] = gy * r;
        inverse[l] = r;
    }
    (gamma, y, inverse)
}

// === Forward: normalize the heat gradient and take the weak divergence

/// `B = −Gᵀ W Y` for every column of the panel `u` (`B_v = −Σ_{f∋v} A_f ∇φ_v^f · Y_f`),
/// written into `divergence` (overwritten).
pub(crate) fn normalized_gradient_divergence(
    mesh: FaceData<'_>,
    epsilon: f64,
    blocks: usize,
    u: &[Lane],
    divergence: &mut [Lane],
) {
    divergence.fill([0.0; LANES]);
    let epsilon_squared = epsilon * epsilon;
    for (f, face) in mesh.faces.iter().enumerate() {
        let g = &mesh.hat_gradients[f];
        let area = mesh.areas[f];
        let rows = face.map(|v| v as usize * blocks);
        for b in 0..blocks {
            let (_, y, _) =
                normalized_gradient([&u[rows[0] + b], &u[rows[1] + b], &u[rows[2] + b]], g, epsilon_squared);
            for c in 0..3 {
                let target = &mut divergence[rows[c] + b];
                for l in 0..LANES {
                    target[l] -= area * (g[c][0] * y[0][l] + g[c][1] * y[1][l]);
                }
            }
        }
    }
}

// === Backward: reverse of the divergence and of the normalization

/// Per-face bars accumulated over columns by [`normalized_gradient_divergence_vjp`].
#[derive(Clone, Debug)]
pub(crate) struct FaceBars {
    /// `Ā_f`.
    pub areas: Vec<f64>,
    /// `∂L/∂(∇φ_c)` per face.
    pub hat_gradients: Vec<[[f64; 2]; 3]>,
}

impl FaceBars {
    pub fn zeros(num_faces: usize) -> Self {
        Self { areas: vec![0.0; num_faces], hat_gradients: vec![[[0.0; 2]; 3]; num_faces] }
    }

    pub fn add(&mut self, other: &FaceBars) {
        for (a, b) in self.areas.iter_mut().zip(&other.areas) {
            *a += b;
        }
        for (a, b) in self.hat_gradients.iter_mut().zip(&other.hat_gradients) {
            for c in 0..3 {
                a[c][0] += b[c][0];
                a[c][1] += b[c][1];
            }
        }
    }
}

/// Given `B̄` (panel `divergence_bar`) and the heat panel `u`, adds `Ū = Gᵀ Γ̄` to `u_bar` and
/// the face bars (`Ā_f`, `∇φ̄`) summed over the panel's columns to `bars`:
/// `Ȳ_f = −A_f Σ_c B̄_c ∇φ_c`, `Γ̄_f = (Ȳ_f − Y_f (Y_f·Ȳ_f)) / sqrt(|Γ_f|² + ε²)`.
pub(crate) fn normalized_gradient_divergence_vjp(
    mesh: FaceData<'_>,
    epsilon: f64,
    blocks: usize,
    u: &[Lane],
    divergence_bar: &[Lane],
    u_bar: &mut [Lane],
    bars: &mut FaceBars,
) {
    let epsilon_squared = epsilon * epsilon;
    for (f, face) in mesh.faces.iter().enumerate() {
        let g = &mesh.hat_gradients[f];
        let area = mesh.areas[f];
        let rows = face.map(|v| v as usize * blocks);
        let mut area_bar = [0.0; LANES];
        let mut g_bar = [[[0.0; LANES]; 2]; 3];
        for b in 0..blocks {
            let uc = [&u[rows[0] + b], &u[rows[1] + b], &u[rows[2] + b]];
            let (_, y, inverse) = normalized_gradient(uc, g, epsilon_squared);
            let db = [
                divergence_bar[rows[0] + b],
                divergence_bar[rows[1] + b],
                divergence_bar[rows[2] + b],
            ];
            let mut gamma_bar = [[0.0; LANES]; 2];
            for l in 0..LANES {
                // B_c = −A ∇φ_c·Y  ⇒  Ȳ = −A Σ_c B̄_c ∇φ_c, Ā = −Σ_c B̄_c ∇φ_c·Y, ∇φ̄_c = −A B̄_c Y.
                let mut ybar_x = 0.0;
                let mut ybar_y = 0.0;
                for c in 0..3 {
                    ybar_x -= area * db[c][l] * g[c][0];
                    ybar_y -= area * db[c][l] * g[c][1];
                    area_bar[l] -= db[c][l] * (g[c][0] * y[0][l] + g[c][1] * y[1][l]);
                    g_bar[c][0][l] -= area * db[c][l] * y[0][l];
                    g_bar[c][1][l] -= area * db[c][l] * y[1][l];
                }
                let along = y[0][l] * ybar_x + y[1][l] * ybar_y;
                gamma_bar[0][l] = (ybar_x - y[0][l] * along) * inverse[l];
                gamma_bar[1][l] = (ybar_y - y[1][l] * along) * inverse[l];
            }
            // Γ = Σ_c u_c ∇φ_c  ⇒  ū_c = ∇φ_c·Γ̄, ∇φ̄_c += u_c Γ̄.
            for c in 0..3 {
                let target = &mut u_bar[rows[c] + b];
                for l in 0..LANES {
                    target[l] += g[c][0] * gamma_bar[0][l] + g[c][1] * gamma_bar[1][l];
                    g_bar[c][0][l] += uc[c][l] * gamma_bar[0][l];
                    g_bar[c][1][l] += uc[c][l] * gamma_bar[1][l];
                }
            }
        }
        bars.areas[f] += area_bar.iter().sum::<f64>();
        for c in 0..3 {
            bars.hat_gradients[f][c][0] += g_bar[c][0].iter().sum::<f64>();
            bars.hat_gradients[f][c][1] += g_bar[c][1].iter().sum::<f64>();
        }
    }
}

/// `bar[slot(i, j)] −= Σ_columns left[i] · right[j]` over the slots of a CSC pattern: the
/// restriction of `−L Rᵀ` to the pattern (the matrix bar of a solve `X = A⁻¹ B` is
/// `−B̄_solved Xᵀ`).
pub(crate) fn accumulate_outer_product_on_pattern(
    col_offsets: &[usize],
    row_indices: &[usize],
    blocks: usize,
    left: &[Lane],
    right: &[Lane],
    bar: &mut [f64],
) {
    for j in 0..col_offsets.len() - 1 {
        let right_row = &right[j * blocks..(j + 1) * blocks];
        for slot in col_offsets[j]..col_offsets[j + 1] {
            let i = row_indices[slot];
            let left_row = &left[i * blocks..(i + 1) * blocks];
            let mut sum = [0.0; LANES];
            for (l, r) in left_row.iter().zip(right_row) {
                for k in 0..LANES {
                    sum[k] += l[k] * r[k];
                }
            }
            bar[slot] -= sum.iter().sum::<f64>();
        }
    }
}
