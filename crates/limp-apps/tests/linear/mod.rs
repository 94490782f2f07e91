//! An exact model for the tests and the completion bench: a linear decoder
//! `dec(z) = B + Σ_k z_k W_k` on an anisotropic 642-vertex icosphere, whose encoder is the
//! least-squares inverse and whose VJP is `⟨W_k, x̄⟩`.
#![allow(dead_code)]

use limp_apps::{AppError, LatentModel, ShapeModel};
use limp_model::LatentSplit;

/// `dec(z) = B + Σ_k z_k W_k`; `enc` is the least-squares inverse (W has orthogonal-ish columns,
/// so it is solved exactly by a small normal system).
pub struct LinearModel {
    base: Vec<[f64; 3]>,
    modes: Vec<Vec<[f64; 3]>>,
    faces: Vec<[u32; 3]>,
    split: LatentSplit,
}

impl LinearModel {
    pub fn new() -> Self {
        // 642 vertices: the part's points are matched to decoded vertices, not to the surface.
        let sphere = limp_mesh::generators::icosphere(3);
        // An ellipsoid with two bends: no proper rotation maps it (or its deformations by
        // other codes) onto itself, so a covered part determines the code.
        let base: Vec<[f64; 3]> = sphere
            .positions
            .iter()
            .map(|p| [1.6 * p[0] + 0.15 * p[2] * p[2], p[1], 0.7 * p[2] + 0.3 * p[1] * p[1]])
            .collect();
        // Smooth, distinct deformation fields: stretches and bends along different axes.
        let fields: [fn([f64; 3]) -> [f64; 3]; 4] = [
            |p| [0.3 * p[0], 0.0, 0.0],
            |p| [0.0, 0.25 * p[1] * p[0], 0.0],
            |p| [0.0, 0.0, 0.3 * (2.0 * p[0]).sin()],
            |p| [0.2 * p[1] * p[1], 0.0, 0.1 * p[2]],
        ];
        let modes = fields.iter().map(|f| base.iter().map(|&p| f(p)).collect()).collect();
        Self { base, modes, faces: sphere.faces, split: LatentSplit { intrinsic: 2, extrinsic: 2 } }
    }

    /// `B + Σ_k z_k W_k`.
    pub fn decode_one(&self, code: &[f32]) -> Vec<[f64; 3]> {
        let mut x = self.base.clone();
        for (mode, &z) in self.modes.iter().zip(code) {
            for (p, w) in x.iter_mut().zip(mode) {
                for k in 0..3 {
                    p[k] += f64::from(z) * w[k];
                }
            }
        }
        x
    }
}

/// `Σ_i a_i · b_i` over two point lists.
pub fn dot(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p[0] * q[0] + p[1] * q[1] + p[2] * q[2]).sum()
}

impl LatentModel for LinearModel {
    fn latent_split(&self) -> LatentSplit {
        self.split
    }
    fn encode(&mut self, shapes: &[&[[f64; 3]]]) -> Result<Vec<Vec<f32>>, AppError> {
        // Normal equations G z = r, G_kl = ⟨W_k, W_l⟩, r_k = ⟨W_k, X − B⟩, by Gauss–Jordan.
        let m = self.modes.len();
        Ok(shapes
            .iter()
            .map(|shape| {
                let residual: Vec<[f64; 3]> = shape
                    .iter()
                    .zip(&self.base)
                    .map(|(x, b)| [x[0] - b[0], x[1] - b[1], x[2] - b[2]])
                    .collect();
                let mut a: Vec<Vec<f64>> = (0..m)
                    .map(|k| {
                        let mut row: Vec<f64> =
                            (0..m).map(|l| dot(&self.modes[k], &self.modes[l])).collect();
                        row.push(dot(&self.modes[k], &residual));
                        row
                    })
                    .collect();
                for col in 0..m {
                    let pivot = a[col][col];
                    for j in col..=m {
                        a[col][j] /= pivot;
                    }
                    for row in 0..m {
                        if row != col {
                            let factor = a[row][col];
                            for j in col..=m {
                                a[row][j] -= factor * a[col][j];
                            }
                        }
                    }
                }
                (0..m).map(|k| a[k][m] as f32).collect()
            })
            .collect())
    }
    fn decode(&mut self, codes: &[Vec<f32>]) -> Result<Vec<Vec<[f64; 3]>>, AppError> {
        Ok(codes.iter().map(|c| self.decode_one(c)).collect())
    }
}

impl ShapeModel for LinearModel {
    fn num_vertices(&self) -> usize {
        self.base.len()
    }
    fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }
    fn decode_vjp(
        &mut self,
        code: &[f32],
        points_bar: &[[f64; 3]],
    ) -> Result<(Vec<[f64; 3]>, Vec<f64>), AppError> {
        let gradient = self.modes.iter().map(|w| dot(w, points_bar)).collect();
        Ok((self.decode_one(code), gradient))
    }
}
