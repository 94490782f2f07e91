//! The applications on an exact model: a linear decoder `dec(z) = B + Σ_k z_k W_k` on an
//! anisotropic icosphere (its VJP is `⟨W_k, x̄⟩`), so every answer is known in closed form:
//! completion recovers the code of a cut, moved, shuffled view; interpolation is vertex-wise
//! linear; the swap combines the factors exactly.

use limp_apps::complete::{CompletionOptions, complete};
use limp_apps::interpolate::{InterpolationOptions, interpolate};
use limp_apps::transfer::transfer;
use limp_apps::{AppError, LatentModel, ShapeModel};
use limp_model::LatentSplit;
use limp_train::align::{Reflections, RigidMotion, aligned_mean_distance, mean_point_distance};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `dec(z) = B + Σ_k z_k W_k`; `enc` is the least-squares inverse (W has orthogonal-ish columns,
/// so it is solved exactly by a small normal system).
struct LinearModel {
    base: Vec<[f64; 3]>,
    modes: Vec<Vec<[f64; 3]>>,
    faces: Vec<[u32; 3]>,
    split: LatentSplit,
}

impl LinearModel {
    fn new() -> Self {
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

    fn decode_one(&self, code: &[f32]) -> Vec<[f64; 3]> {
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

fn dot(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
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

fn random_rotation(rng: &mut ChaCha8Rng) -> [[f64; 3]; 3] {
    let q: [f64; 4] = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
    let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let [w, x, y, z] = q.map(|c| c / norm);
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

#[test]
fn completion_recovers_the_code_of_a_cut_moved_view() {
    let mut model = LinearModel::new();
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let training: Vec<Vec<f32>> =
        (0..6).map(|_| (0..4).map(|_| rng.gen_range(-1.0f32..1.0)).collect()).collect();
    for trial in 0..3 {
        let truth_code: Vec<f32> = (0..4).map(|_| rng.gen_range(-1.0f32..1.0)).collect();
        let truth = model.decode_one(&truth_code);
        // Keep the vertices on one side of a random plane through the centre; move and shuffle.
        let normal: [f64; 3] = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
        let kept: Vec<[f64; 3]> =
            truth.iter().copied().filter(|p| dot(&[*p], &[normal]) > -0.2).collect();
        let motion = RigidMotion {
            rotation: random_rotation(&mut rng),
            translation: std::array::from_fn(|_| rng.gen_range(-2.0..2.0)),
        };
        let mut partial = motion.apply_all(&kept);
        for i in (1..partial.len()).rev() {
            partial.swap(i, rng.gen_range(0..=i));
        }
        // Every training code as a restart: the joint (code, pose) energy has local minima
        // where a rigid motion compensates a wrong deformation.
        let options =
            CompletionOptions { restarts: training.len(), iterations: 300, ..Default::default() };
        let completion = complete(&mut model, &partial, &training, &options).unwrap();
        for r in &completion.restarts {
            eprintln!("  {:?}: {:.4} -> {:.4}", r.start, r.initial.mean, r.best.mean);
        }
        let error = aligned_mean_distance(&completion.positions, &truth, Reflections::Forbid);
        let mean_code =
            limp_apps::sample::CodeStatistics::from_codes(&training).unwrap().mean_code();
        let from_mean =
            aligned_mean_distance(&model.decode_one(&mean_code), &truth, Reflections::Forbid);
        eprintln!(
            "trial {trial}: {} of {} points, Chamfer {:.2e}, shape error {error:.2e} (mean code {from_mean:.3}), code {:?} vs {:?}",
            partial.len(),
            truth.len(),
            completion.chamfer.mean,
            completion.code,
            truth_code
        );
        assert!(completion.chamfer.mean < 1e-2, "the part is covered");
        assert!(error < 0.1 * from_mean, "the full shape is recovered: {error} vs {from_mean}");
    }
}

#[test]
fn interpolation_of_a_linear_decoder_is_vertex_wise_linear() {
    let mut model = LinearModel::new();
    let a = model.decode_one(&[0.5, -0.2, 0.1, 0.3]);
    let b = model.decode_one(&[-0.4, 0.6, -0.3, 0.0]);
    let options = InterpolationOptions { steps: 3, measure_distortion: true };
    let result = interpolate(&mut model, &a, &b, &options).unwrap();
    let middle: Vec<[f64; 3]> =
        a.iter().zip(&b).map(|(p, q)| std::array::from_fn(|k| 0.5 * (p[k] + q[k]))).collect();
    assert!(mean_point_distance(&result.shapes[0].positions, &a) < 1e-6);
    assert!(mean_point_distance(&result.shapes[1].positions, &middle) < 1e-6);
    assert!(mean_point_distance(&result.shapes[2].positions, &b) < 1e-6);
    // The endpoints reproduce the inputs' metric up to the f32 code: no distortion there.
    let distortion: Vec<f64> = result.shapes.iter().map(|s| s.mean_distortion.unwrap()).collect();
    assert!(distortion[0] < 1e-5 && distortion[2] < 1e-5, "{distortion:?}");
    // A vertex-wise linear blend of two non-isometric shapes does distort the blended metric.
    assert!(distortion[1] > 1e-4, "{distortion:?}");
}

#[test]
fn the_swap_of_separable_factors_is_exact() {
    // Modes 0–1 are the "style" (z_int), modes 2–3 the "pose" (z_ext).
    let mut model = LinearModel::new();
    let (style, pose) = ([0.7f32, -0.3, 0.2, 0.5], [-0.1f32, 0.4, -0.6, 0.1]);
    let (a, b) = (model.decode_one(&style), model.decode_one(&pose));
    let truth = model.decode_one(&[0.7, -0.3, -0.6, 0.1]);
    let result = transfer(&mut model, &a, &b, 3).unwrap();
    assert!(mean_point_distance(&result.swapped, &truth) < 1e-5);
    assert!(mean_point_distance(&result.pose_row[0], &a) < 1e-5);
    assert!(mean_point_distance(&result.style_row[0], &b) < 1e-5);
}
