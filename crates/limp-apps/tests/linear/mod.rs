//! An exact model for the tests and the completion bench: a linear decoder
//! `dec(z) = B + Σ_k z_k W_k` on an anisotropic 642-vertex icosphere, whose encoder is the
//! least-squares inverse and whose VJP is `⟨W_k, x̄⟩`. It computes in f64 and meets the
//! [`ShapeCodec`]'s f32 interface by rounding; it is never trained.
#![allow(dead_code)]

use std::path::Path;

use limp_model::{
    CheckpointError, Encoding, ExternalLoss, LatentPlan, LatentSplit, Mode, ModelConfig,
    ModelError, Preset, ShapeCodec, StepReport,
};

/// `dec(z) = B + Σ_k z_k W_k`; `enc` is the least-squares inverse (W has orthogonal-ish columns,
/// so it is solved exactly by a small normal system).
pub struct LinearModel {
    base: Vec<[f64; 3]>,
    modes: Vec<Vec<[f64; 3]>>,
    faces: Vec<[u32; 3]>,
    config: ModelConfig,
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
        // Only N and the split are read: the widths of a preset are those of no network here.
        let mut config = ModelConfig::preset(Preset::Small, base.len());
        config.latent = LatentSplit { intrinsic: 2, extrinsic: 2 };
        Self { base, modes, faces: sphere.faces, config }
    }

    /// The faces of every decoding.
    pub fn faces(&self) -> Vec<[u32; 3]> {
        self.faces.clone()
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

impl LinearModel {
    /// The least-squares code of a shape: normal equations G z = r, G_kl = ⟨W_k, W_l⟩,
    /// r_k = ⟨W_k, X − B⟩, by Gauss–Jordan.
    fn encode_one(&self, shape: &[[f64; 3]]) -> Vec<f32> {
        let m = self.modes.len();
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
    }
}

fn to_f32(points: &[[f64; 3]]) -> Vec<[f32; 3]> {
    points.iter().map(|p| p.map(|c| c as f32)).collect()
}

impl ShapeCodec for LinearModel {
    fn config(&self) -> &ModelConfig {
        &self.config
    }
    fn mode(&self) -> Mode {
        Mode::Eval
    }
    fn set_mode(&mut self, _: Mode) {}
    fn encode(&mut self, positions: &[[f32; 3]]) -> Result<Encoding, ModelError> {
        let shapes: Vec<Vec<[f64; 3]>> = positions
            .chunks(self.base.len())
            .map(|s| s.iter().map(|p| p.map(f64::from)).collect())
            .collect();
        let mean: Vec<f32> = shapes.iter().flat_map(|s| self.encode_one(s)).collect();
        let latent = self.modes.len();
        Ok(Encoding { log_variance: vec![0.0; mean.len()], mean, batch: shapes.len(), latent })
    }
    fn decode(&mut self, codes: &[f32]) -> Result<Vec<[f32; 3]>, ModelError> {
        Ok(codes.chunks(self.modes.len()).flat_map(|c| to_f32(&self.decode_one(c))).collect())
    }
    fn decode_vjp(
        &mut self,
        codes: &[f32],
        points_bar: &[[f32; 3]],
    ) -> Result<(Vec<[f32; 3]>, Vec<f32>), ModelError> {
        let bar: Vec<[f64; 3]> = points_bar.iter().map(|p| p.map(f64::from)).collect();
        let gradient = bar
            .chunks(self.base.len())
            .flat_map(|bar| self.modes.iter().map(|w| dot(w, bar) as f32).collect::<Vec<_>>())
            .collect();
        Ok((self.decode(codes)?, gradient))
    }
    fn step(&self) -> u64 {
        0
    }
    fn set_learning_rate(&mut self, _: f64) {}
    fn train_step(
        &mut self,
        _: &[[f32; 3]],
        _: &LatentPlan,
        _: &mut dyn ExternalLoss,
    ) -> Result<StepReport, ModelError> {
        unreachable!("the exact model is never trained")
    }
    fn first_non_finite_weight(&self) -> Option<(String, usize, f32)> {
        None
    }
    fn save_checkpoint(&self, _: &Path) -> Result<(), CheckpointError> {
        unreachable!("the exact model is never saved")
    }
}
