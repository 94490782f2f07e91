//! The applications on an exact model: a linear decoder `dec(z) = B + Σ_k z_k W_k` on an
//! anisotropic icosphere (its VJP is `⟨W_k, x̄⟩`), so every answer is known in closed form:
//! completion recovers the code of a cut, moved, shuffled view; interpolation is vertex-wise
//! linear; the swap combines the factors exactly.

use limp_apps::complete::{CompletionOptions, complete};
use limp_apps::interpolate::{InterpolationOptions, interpolate};
use limp_apps::transfer::transfer;
use limp_data::align::{Reflections, RigidMotion, aligned_mean_distance, mean_point_distance};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod linear;
use linear::{LinearModel, dot};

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
        let faces = model.faces();
        let completion = complete(&mut model, &faces, &partial, &training, &options).unwrap();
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
    let faces = model.faces();
    let result = interpolate(&mut model, &faces, &a, &b, &options).unwrap();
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
