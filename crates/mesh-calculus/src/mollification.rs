//! Intrinsic mollification: the smallest uniform increase of all edge lengths that makes every
//! face satisfy the triangle inequality with a margin, and its VJP.
//!
//! This is based on: Sharp & Crane, "A Laplacian for Nonmanifold Triangle Meshes" (SGP 2020),
//! §4.5: with `δ = δ_rel · mean edge length`, `ε = max(0, max over faces and corners of
//! δ − l_{c+1} − l_{c+2} + l_c)` and every length becomes `ℓ + ε`. A uniform shift leaves good
//! triangles nearly unchanged and keeps near-degenerate ones away from zero area, so the
//! cotangents stay bounded.

use crate::CalculusError;

/// Sharp & Crane's default relative margin (geometry-central's `mollifyFactor`): small enough
/// to leave a decent mesh unchanged to ~1e-6 relative, large enough to bound cotangents of
/// needles by ~1e6.
pub const DEFAULT_MOLLIFY_FACTOR: f64 = 1e-6;

/// Mollified edge lengths with what the VJP needs.
#[derive(Debug, Clone)]
pub struct IntrinsicMollification {
    /// `ℓ + ε` for every edge.
    pub edge_lengths: Vec<f64>,
    /// The uniform shift `ε ≥ 0` that was added.
    pub epsilon: f64,
    relative_delta: f64,
    /// The edges `[l_c, l_{c+1}, l_{c+2}]` of the face corner that set `ε` (none when `ε = 0`).
    active: Option<[u32; 3]>,
}

impl IntrinsicMollification {
    /// Mollifies `edge_lengths` of the faces `face_edges` (any Δ-complex) with margin
    /// `δ = relative_delta · mean edge length`.
    ///
    /// # Errors
    /// [`CalculusError::InvalidEdgeLength`] for a length that is not finite and positive.
    pub fn new(
        face_edges: &[[u32; 3]],
        edge_lengths: &[f64],
        relative_delta: f64,
    ) -> Result<Self, CalculusError> {
        if let Some(edge) = edge_lengths.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(CalculusError::InvalidEdgeLength { edge, length: edge_lengths[edge] });
        }
        let mean = edge_lengths.iter().sum::<f64>() / edge_lengths.len().max(1) as f64;
        let delta = relative_delta * mean;
        let mut epsilon = 0.0;
        let mut active = None;
        for edges in face_edges {
            for c in 0..3 {
                let (e, p, q) = (edges[c], edges[(c + 1) % 3], edges[(c + 2) % 3]);
                let violation = delta - edge_lengths[p as usize] - edge_lengths[q as usize]
                    + edge_lengths[e as usize];
                if violation > epsilon {
                    epsilon = violation;
                    active = Some([e, p, q]);
                }
            }
        }
        let lengths = edge_lengths.iter().map(|l| l + epsilon).collect();
        Ok(Self { edge_lengths: lengths, epsilon, relative_delta, active })
    }

    /// VJP: bar on the mollified lengths → bar on the input lengths. `ε` is piecewise linear
    /// in `ℓ` (exact away from ties between corners).
    pub fn edge_lengths_vjp(&self, edge_lengths_bar: &[f64]) -> Vec<f64> {
        assert_eq!(edge_lengths_bar.len(), self.edge_lengths.len(), "one bar per edge");
        let mut bar = edge_lengths_bar.to_vec();
        if let Some([e, p, q]) = self.active {
            // ε = δ_rel · mean(ℓ) − ℓ_p − ℓ_q + ℓ_e, and every output depends on ε.
            let epsilon_bar: f64 = edge_lengths_bar.iter().sum();
            let through_mean = epsilon_bar * self.relative_delta / bar.len() as f64;
            for b in &mut bar {
                *b += through_mean;
            }
            bar[e as usize] += epsilon_bar;
            bar[p as usize] -= epsilon_bar;
            bar[q as usize] -= epsilon_bar;
        }
        bar
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_face_gets_the_margin_and_a_good_one_is_untouched() {
        // Face 0 is flat (1 + 1 = 2); face 1 is equilateral.
        let face_edges = [[0, 1, 2], [3, 4, 5]];
        let lengths = [2.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        let mollified = IntrinsicMollification::new(&face_edges, &lengths, 1e-3).unwrap();
        let delta = 1e-3 * 7.0 / 6.0;
        assert!((mollified.epsilon - delta).abs() < 1e-15);
        let l = &mollified.edge_lengths;
        assert!((l[1] + l[2] - l[0] - delta).abs() < 1e-15);
        let good = IntrinsicMollification::new(&[[0, 1, 2]], &[1.0, 1.0, 1.0], 1e-3).unwrap();
        assert_eq!(good.epsilon, 0.0);
        assert_eq!(good.edge_lengths_vjp(&[1.0, 2.0, 3.0]), vec![1.0, 2.0, 3.0]);
    }

    #[test]
    fn vjp_matches_central_differences() {
        let face_edges = [[0, 1, 2], [2, 3, 4]];
        let lengths = [1.999, 1.0, 1.0, 1.3, 0.9];
        let bar = [0.3, -1.0, 2.0, 0.5, 1.5];
        let loss = |l: &[f64]| -> f64 {
            let m = IntrinsicMollification::new(&face_edges, l, 1e-2).unwrap();
            m.edge_lengths.iter().zip(&bar).map(|(a, b)| a * b).sum()
        };
        let gradient = IntrinsicMollification::new(&face_edges, &lengths, 1e-2)
            .unwrap()
            .edge_lengths_vjp(&bar);
        // Piecewise linear: central differences are exact up to round-off away from ties.
        let h = 1e-7;
        for k in 0..lengths.len() {
            let (mut plus, mut minus) = (lengths, lengths);
            plus[k] += h;
            minus[k] -= h;
            let fd = (loss(&plus) - loss(&minus)) / (2.0 * h);
            assert!((fd - gradient[k]).abs() < 1e-7, "edge {k}: {fd} vs {}", gradient[k]);
        }
    }
}
