//! The applications on a model trained on the tiny procedural family (see `common`): the
//! interpolation's endpoints, transfer against the procedural ground truth, completion of a cut
//! and moved partial view against the mean shape, sampling, codes files, and the decoder VJP of
//! the trained model against finite differences. Every number compared is printed.

mod common;

use limp_apps::codes::{LatentCodes, NamedCode};
use limp_apps::complete::{CompletionOptions, StartCode, complete};
use limp_apps::geodesics::{GeodesicMeter, vertex_distortion};
use limp_apps::interpolate::{InterpolationOptions, interpolate};
use limp_apps::nearest::asymmetric_chamfer;
use limp_apps::sample::{CodeStatistics, sample_codes};
use limp_apps::shapes::{load_shape, training_codes};
use limp_apps::transfer::transfer;
use limp_data::align::{Reflections, RigidMotion, aligned_mean_distance, mean_point_distance};
use limp_model::ShapeCodec;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Mean point-to-point distance after the best rigid alignment (reflections allowed, as the
/// losses cannot tell a mirror image: DESIGN.md §8).
fn aligned_error(shape: &[[f64; 3]], truth: &[[f64; 3]]) -> f64 {
    aligned_mean_distance(shape, truth, Reflections::Allow)
}

#[test]
fn interpolation_endpoints_are_the_reconstructions() {
    let fixture = common::fixture();
    let mut model = fixture.open();
    let (a, b) = (fixture.shape(0, 0), fixture.shape(2, 1));
    let options = InterpolationOptions { steps: 4, measure_distortion: true };
    let faces = model.faces().to_vec();
    let interpolation = interpolate(&mut model, &faces, &a, &b, &options).unwrap();
    let reconstructions = {
        let codes = model.encode_shapes(&[&a, &b]).unwrap();
        model.decode_codes(&codes).unwrap()
    };
    let first = &interpolation.shapes[0];
    let last = interpolation.shapes.last().unwrap();
    assert_eq!((first.alpha, last.alpha), (0.0, 1.0));
    // The endpoints decode the encodings (up to f32 rounding of a different batch size).
    assert!(mean_point_distance(&first.positions, &reconstructions[0]) < 1e-5);
    assert!(mean_point_distance(&last.positions, &reconstructions[1]) < 1e-5);
    // ... and so lie within the reconstruction error of the inputs: the mean error over all
    // training shapes, with a margin for per-shape spread.
    let names: Vec<(usize, usize)> = (0..3).flat_map(|s| (0..2).map(move |p| (s, p))).collect();
    let training: Vec<Vec<[f64; 3]>> = names.iter().map(|&(s, p)| fixture.shape(s, p)).collect();
    let refs: Vec<&[[f64; 3]]> = training.iter().map(Vec::as_slice).collect();
    let training_codes = model.encode_shapes(&refs).unwrap();
    let decoded = model.decode_codes(&training_codes).unwrap();
    let errors: Vec<f64> =
        decoded.iter().zip(&training).map(|(x, y)| aligned_error(x, y)).collect();
    let mut pairs = Vec::new();
    for i in 0..6 {
        for j in i + 1..6 {
            pairs.push(aligned_error(&training[i], &training[j]));
        }
    }
    eprintln!("ground-truth pairwise aligned distances {pairs:.3?}");
    let mean_error = errors.iter().sum::<f64>() / errors.len() as f64;
    let (error_a, error_b) =
        (aligned_error(&first.positions, &a), aligned_error(&last.positions, &b));
    let diameter =
        limp_mesh::TriMesh::new(a.clone(), model.faces().to_vec()).diameter_estimate().unwrap();
    eprintln!(
        "interpolation: endpoint errors {error_a:.4} / {error_b:.4}, mean reconstruction error \
         {mean_error:.4} (shape diameter {diameter:.3}); per-shape {errors:.4?}"
    );
    let worst = errors.iter().cloned().fold(0.0, f64::max);
    assert!(error_a <= worst + 1e-9 && error_b <= worst + 1e-9);
    assert!(mean_error < 0.05 * diameter, "the model reconstructs: {mean_error} vs {diameter}");
    // Alignment for viewing never moves a decoding away from its frame's blend target.
    assert!(
        mean_point_distance(&first.aligned, &a) <= mean_point_distance(&first.positions, &a) + 1e-9
    );

    // The distortion of the α = 0 decoding is its definition against D_g(A).
    let n = model.num_points();
    let mut meter = GeodesicMeter::new(n, model.faces()).unwrap();
    let expected = vertex_distortion(
        &meter.all_pairs(&first.positions, "decoding").unwrap(),
        &meter.all_pairs(&a, "A").unwrap(),
        n,
    );
    let measured = first.vertex_distortion.as_ref().unwrap();
    assert!(measured.iter().zip(&expected).all(|(x, y)| (x - y).abs() < 1e-12));
    let interior = interpolation.interior_mean_distortion().unwrap();
    let means: Vec<f64> = interpolation.shapes.iter().map(|s| s.mean_distortion.unwrap()).collect();
    eprintln!("interpolation: mean distortion per α {means:.4?}, interior {interior:.4}");
    assert!(means.iter().all(|d| d.is_finite() && *d >= 0.0));
}

#[test]
fn transfer_is_closer_to_the_ground_truth_than_either_input() {
    let fixture = common::fixture();
    let mut model = fixture.open();
    let mut report = Vec::new();
    let mut failures = Vec::new();
    // (style A, pose A) and (style B, pose B) with both factors different; the truth is the
    // dataset's shape (style A, pose B).
    let cases = [((0, 0), (1, 1)), ((1, 1), (2, 0)), ((2, 0), (0, 1)), ((0, 1), (2, 0))];
    for ((style_a, pose_a), (style_b, pose_b)) in cases {
        let (a, b) = (fixture.shape(style_a, pose_a), fixture.shape(style_b, pose_b));
        let truth = fixture.shape(style_a, pose_b);
        let result = transfer(&mut model, &a, &b, 3).unwrap();
        let swapped = aligned_error(&result.swapped, &truth);
        let (input_a, input_b) = (aligned_error(&a, &truth), aligned_error(&b, &truth));
        let rec_a = aligned_error(&result.reconstructions[0], &truth);
        let rec_b = aligned_error(&result.reconstructions[1], &truth);
        let line = format!(
            "(s{style_a}p{pose_a}, s{style_b}p{pose_b}) → s{style_a}p{pose_b}: swap {swapped:.4}; \
             inputs A {input_a:.4}, B {input_b:.4}; reconstructions A {rec_a:.4}, B {rec_b:.4}"
        );
        // The acceptance: closer to the truth than either input and than either input's
        // reconstruction (the model's own rendering of A's pose and of B's style), by 10 %.
        let nearest_other = input_a.min(input_b).min(rec_a).min(rec_b);
        if swapped >= 0.9 * nearest_other {
            failures.push(line.clone());
        }
        report.push(line);
        // The rows end where they should: pose row at the swap, style row at the swap too.
        assert!(mean_point_distance(result.pose_row.last().unwrap(), &result.swapped) < 1e-5);
        assert!(mean_point_distance(result.style_row.last().unwrap(), &result.swapped) < 1e-5);
    }
    eprintln!(
        "transfer (mean point distance to the truth after rigid alignment):\n  {}",
        report.join("\n  ")
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Vertices of `shape` on one side of a plane through its centroid, moved by a seeded rigid
/// motion: a partial view with unknown correspondence and pose.
fn cut_and_move(shape: &[[f64; 3]], normal: [f64; 3], seed: u64) -> Vec<[f64; 3]> {
    let n = shape.len() as f64;
    let centroid: [f64; 3] = std::array::from_fn(|k| shape.iter().map(|p| p[k]).sum::<f64>() / n);
    let kept: Vec<[f64; 3]> = shape
        .iter()
        .copied()
        .filter(|p| (0..3).map(|k| (p[k] - centroid[k]) * normal[k]).sum::<f64>() > 0.0)
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // A random rotation from a random unit quaternion, and a translation of about the shape size.
    let q: [f64; 4] = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
    let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let [w, x, y, z] = q.map(|c| c / norm);
    let rotation = [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ];
    let translation = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
    let mut moved = RigidMotion { rotation, translation }.apply_all(&kept);
    // Shuffle: the part's order says nothing about correspondence.
    for i in (1..moved.len()).rev() {
        moved.swap(i, rng.gen_range(0..=i));
    }
    moved
}

/// The codes of the fixture's training shapes, without their names.
fn training_code_vectors(
    model: &mut limp_train::TrainedModel,
    data: &std::path::Path,
) -> Vec<Vec<f32>> {
    training_codes(model, data).unwrap().into_iter().map(|(_, code)| code).collect()
}

#[test]
fn completion_of_a_cut_view_beats_the_mean_shape() {
    let fixture = common::fixture();
    let mut model = fixture.open();
    let codes = training_code_vectors(&mut model, &fixture.data_dir);
    let mean_code = CodeStatistics::from_codes(&codes).unwrap().mean_code();
    let mean_shape = model.decode_codes(&[mean_code]).unwrap().remove(0);
    let faces = model.faces().to_vec();
    let mut report = Vec::new();
    // Held-out poses (pose 2 is the test split) and a training pose, cut across different axes.
    for (case, (style, pose, normal)) in
        [(1, 2, [1.0, 0.0, 0.0]), (2, 2, [0.0, 0.0, 1.0]), (0, 1, [0.3, 1.0, 0.0])]
            .into_iter()
            .enumerate()
    {
        let truth = fixture.shape(style, pose);
        let partial = cut_and_move(&truth, normal, 40 + case as u64);
        let started = std::time::Instant::now();
        let completion =
            complete(&mut model, &faces, &partial, &codes, &CompletionOptions::default()).unwrap();
        let seconds = started.elapsed().as_secs_f64();
        let completed = aligned_error(&completion.positions, &truth);
        let from_mean = aligned_error(&mean_shape, &truth);
        let mean_chamfer =
            completion.screening.iter().find(|(start, _)| *start == StartCode::Mean).unwrap().1;
        report.push(format!(
            "s{style}p{pose} ({} of {} vertices): completion error {completed:.4}, mean shape \
             {from_mean:.4}; Chamfer {:.4} (mean code after pose search {:.4}), from {:?}, {seconds:.1} s",
            partial.len(),
            truth.len(),
            completion.chamfer.mean,
            mean_chamfer.mean,
            completion.start
        ));
        // The achieved distance is what it says: the part moved by the motion, to the decoding.
        let check = asymmetric_chamfer(&completion.partial_aligned, &completion.positions).unwrap();
        assert!((check.mean - completion.chamfer.mean).abs() < 1e-9);
        assert!(completion.chamfer.mean_squared <= mean_chamfer.mean_squared + 1e-12);
        assert!(completed < 0.8 * from_mean, "{}", report.last().unwrap());
    }
    eprintln!("completion:\n  {}", report.join("\n  "));
}

#[test]
fn sampling_is_seeded_and_its_spread_scales_with_sigma() {
    let fixture = common::fixture();
    let mut model = fixture.open();
    let codes = training_code_vectors(&mut model, &fixture.data_dir);
    let statistics = CodeStatistics::from_codes(&codes).unwrap();
    let spread = |sigma: f64, model: &mut limp_train::TrainedModel| {
        let samples = sample_codes(&statistics, 16, sigma, 9).unwrap();
        assert_eq!(samples, sample_codes(&statistics, 16, sigma, 9).unwrap());
        let shapes = model.decode_codes(&samples).unwrap();
        let n = shapes[0].len();
        // Mean over vertices of the distance to the samples' mean shape.
        let centre: Vec<[f64; 3]> = (0..n)
            .map(|v| std::array::from_fn(|k| shapes.iter().map(|s| s[v][k]).sum::<f64>() / 16.0))
            .collect();
        shapes.iter().map(|s| mean_point_distance(s, &centre)).sum::<f64>() / 16.0
    };
    let (zero, one, three) =
        (spread(0.0, &mut model), spread(1.0, &mut model), spread(3.0, &mut model));
    eprintln!("sampling: decoded spread at sigma 0 / 1 / 3: {zero:.5} / {one:.5} / {three:.5}");
    assert!(zero < 1e-6, "sigma 0 decodes the mean code every time");
    assert!(three > 1.5 * one && one > 0.0);
}

#[test]
fn codes_round_trip_through_files_and_shape_names() {
    let fixture = common::fixture();
    let mut model = fixture.open();
    let by_name = load_shape("style001_pose000", model.dataset_dir()).unwrap();
    assert_eq!(by_name.positions, fixture.shape(1, 0));
    let path = fixture.data_dir.join(fixture.options.file_name(1, 0));
    let by_path = load_shape(path.to_str().unwrap(), None).unwrap();
    assert_eq!(by_path, by_name);
    assert!(
        load_shape("no_such_shape", model.dataset_dir())
            .unwrap_err()
            .to_string()
            .contains("no_such_shape")
    );

    let code = model.encode_shapes(&[&by_name.positions]).unwrap().remove(0);
    let codes = LatentCodes {
        latent: model.latent_split(),
        codes: vec![NamedCode { name: by_name.name.clone(), code: code.clone() }],
    };
    let dir = tempfile::tempdir().unwrap();
    for file in ["codes.json", "codes.npy"] {
        codes.write(&dir.path().join(file)).unwrap();
        let back = LatentCodes::read(&dir.path().join(file), model.latent_split()).unwrap();
        assert_eq!(back.vectors(), vec![code.clone()]);
    }
}

#[test]
fn the_trained_decoder_vjp_matches_finite_differences() {
    let fixture = common::fixture();
    let mut model = fixture.open();
    let shape = fixture.shape(0, 0);
    let code = model.encode_shapes(&[&shape]).unwrap().remove(0);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let weights: Vec<[f64; 3]> = (0..model.num_points())
        .map(|_| std::array::from_fn(|_| rng.gen_range(-1.0..1.0)))
        .collect();
    let (points, gradient) = model.decode_code_vjp(&code, &weights).unwrap();
    assert!(
        mean_point_distance(&points, &model.decode_codes(std::slice::from_ref(&code)).unwrap()[0])
            < 1e-6
    );
    let inner = |model: &mut limp_train::TrainedModel, code: Vec<f32>| -> f64 {
        let x = model.decode_codes(&[code]).unwrap().remove(0);
        x.iter().zip(&weights).map(|(p, w)| (0..3).map(|k| p[k] * w[k]).sum::<f64>()).sum()
    };
    // Along random unit directions (the decoder is piecewise linear: a small step stays on one
    // piece; f32 rounding of Σ|w ⊙ x| ≈ 1e-4 gives ≈ 1e-4 / 2h of noise).
    let step = 1e-2f32;
    for trial in 0..4 {
        let direction: Vec<f32> = (0..code.len()).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let norm = direction.iter().map(|d| d * d).sum::<f32>().sqrt();
        let plus: Vec<f32> =
            code.iter().zip(&direction).map(|(c, d)| c + step * d / norm).collect();
        let minus: Vec<f32> =
            code.iter().zip(&direction).map(|(c, d)| c - step * d / norm).collect();
        let finite_difference =
            (inner(&mut model, plus) - inner(&mut model, minus)) / (2.0 * f64::from(step));
        let predicted: f64 =
            gradient.iter().zip(&direction).map(|(g, d)| g * f64::from(d / norm)).sum();
        eprintln!(
            "decoder VJP, direction {trial}: finite difference {finite_difference:.5}, VJP {predicted:.5}"
        );
        assert!(
            (finite_difference - predicted).abs() < 2e-2 * predicted.abs() + 2e-2,
            "{finite_difference} vs {predicted}"
        );
    }
}
