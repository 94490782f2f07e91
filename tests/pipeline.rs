//! The cross-crate checks a user of the whole relies on, written against the facade's paths
//! only (`limp::mesh`, `limp::decimate`, …), each with measured errors under tolerances:
//!
//! - a mesh file → decimation → heat geodesics → a geodesic loss term, whose gradient with
//!   respect to the positions matches central finite differences;
//! - the same loss on the decodings of a small model: its gradient pulled back through the
//!   decoder to the latent code, and through one training step to the parameters, matches
//!   finite differences of the composed function;
//! - a prepared procedural dataset → a short training run, stopped and resumed → the
//!   evaluation of the trained run: the loss fell, the trained model reconstructs better than
//!   its first checkpoint, the report's numbers follow their definitions, and resuming a
//!   finished run changes nothing.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use limp::data::align::diameter;
use limp::data::{HeatGeodesicDistances, ProceduralOptions, Split, TemplateOptions};
use limp::decimate::{DecimateOptions, decimate};
use limp::eval::metrics::{aligned_distance, interpolated_target, vertex_distortion};
use limp::eval::{EvalData, EvalOptions, EvalReport, EvalSplit, evaluate};
use limp::geodesics::{Sources, geodesic_distances};
use limp::losses::sampling::SplitMix64;
use limp::losses::{
    DecodedShape, DistanceTarget, HeatGeodesicMetric, LossEvaluator, LossOptions, ShapeTargets,
    TermOptions, TermRequest, TermWeights, disent_extrinsic,
};
use limp::mesh::{TriMesh, ValidationOptions};
use limp::model::checkpoint::{NamedTensor, collect_tensors, restore_tensors};
use limp::model::{
    AdamConfig, BoxError, DecodedCode, DecodedShapes, DfdxVae, ExternalLossValue, LatentPlan, Mode,
    ModelConfig, Preset, ShapeCodec, TrainingOptions,
};
use limp::train::{
    Recipe, StepLog, TrainConfig, TrainObserver, TrainOutcome, TrainedModel, Trainer,
};

// ================================================================================================
// Mesh file → decimation → heat geodesics → loss gradient
// ================================================================================================

/// Vertices kept by the decimation: coarse enough that every all-pairs evaluation below takes
/// a few milliseconds, fine enough that the heat method is within a few percent of the exact
/// distance.
const DECIMATED_VERTICES: usize = 160;

/// The decimated unit sphere and its target geodesics.
struct Sphere {
    mesh: TriMesh,
    /// Heat geodesics of `mesh` with the options of a dataset's targets, `n × n` row-major.
    geodesic: Vec<f64>,
}

/// The 642-vertex icosphere written as OBJ, PLY and OFF, read back (each an exact copy),
/// decimated to [`DECIMATED_VERTICES`], with its heat geodesics.
fn decimated_sphere(dir: &Path) -> Sphere {
    let sphere = limp::mesh::generators::icosphere(3);
    let mut copies = Vec::new();
    for extension in ["obj", "ply", "off"] {
        let path = dir.join(format!("sphere.{extension}"));
        limp::mesh::write_mesh(&path, &sphere).unwrap();
        let back = limp::mesh::read_mesh_checked(&path, &ValidationOptions::strict()).unwrap().mesh;
        assert_eq!(back, sphere, "{extension}: the file holds the mesh exactly");
        copies.push(back);
    }

    // The PLY copy (the three are equal).
    let decimated = decimate(&copies[1], &DecimateOptions::vertices(DECIMATED_VERTICES)).unwrap();
    let mesh = decimated.to_mesh();
    assert_eq!(mesh.positions.len(), DECIMATED_VERTICES, "the vertex target is exact");
    mesh.validate().unwrap();
    assert_eq!(mesh.genus().unwrap(), 0, "decimation keeps the topology");
    assert_eq!(mesh.faces.len(), 2 * DECIMATED_VERTICES - 4, "a closed genus-0 surface");
    // Vertex-subset placement: every output vertex is the input vertex it continues.
    for (i, &v) in decimated.kept_vertices.iter().enumerate() {
        assert_eq!(mesh.positions[i], sphere.positions[v as usize]);
    }

    let options = HeatGeodesicDistances::default().options;
    let geodesic =
        geodesic_distances(&mesh.positions, &mesh.faces, &Sources::All, &options).unwrap().values;
    Sphere { mesh, geodesic }
}

/// Seeded values uniform in `[-1, 1)`.
fn random_values(seed: u64, count: usize) -> Vec<f64> {
    let mut rng = SplitMix64::new(seed);
    (0..count).map(|_| (rng.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0).collect()
}

/// The sphere stretched along x, bent, and jittered by up to 2 % of its radius: a "decoding"
/// whose geodesics differ from the sphere's everywhere.
fn deformed(positions: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let jitter = random_values(3, 3 * positions.len());
    positions
        .iter()
        .zip(jitter.chunks_exact(3))
        .map(|(&[x, y, z], j)| {
            [1.15 * x + 0.02 * j[0], y + 0.1 * (2.0 * x).sin() + 0.02 * j[1], z + 0.02 * j[2]]
        })
        .collect()
}

/// The loss metric of the targets' definition, as training builds it.
fn geodesic_metric(mesh: &TriMesh) -> HeatGeodesicMetric {
    HeatGeodesicDistances::default().metric(mesh.positions.len(), &mesh.faces).unwrap()
}

#[test]
fn a_decimated_mesh_file_has_accurate_geodesics_and_exact_loss_gradients() {
    let dir = tempfile::tempdir().unwrap();
    let Sphere { mesh, geodesic } = decimated_sphere(dir.path());
    let n = mesh.positions.len();

    // === The heat geodesics against the exact ones: the kept vertices lie on the unit
    // sphere, where the geodesic distance of two points is the angle between them.
    let (mut error_sum, mut exact_sum, mut worst) = (0.0, 0.0, 0.0f64);
    for (i, p) in mesh.positions.iter().enumerate() {
        assert_eq!(geodesic[i * n + i], 0.0, "zero distance at the source");
        for (j, q) in mesh.positions.iter().enumerate() {
            let dot = (p[0] * q[0] + p[1] * q[1] + p[2] * q[2]).clamp(-1.0, 1.0);
            let error = (geodesic[i * n + j] - dot.acos()).abs();
            assert_eq!(geodesic[i * n + j], geodesic[j * n + i], "the targets are symmetric");
            error_sum += error;
            exact_sum += dot.acos();
            worst = worst.max(error);
        }
    }
    let mean_relative = error_sum / exact_sum;
    eprintln!("heat vs exact geodesics: mean relative {mean_relative:.4}, max {worst:.4} rad");
    // The heat method with t = h² is first-order accurate; at 160 vertices (edges ≈ 0.3) it
    // measures 3.3 % off on average and 0.19 rad at worst.
    assert!(mean_relative < 0.05 && worst < 0.3, "{mean_relative} (mean), {worst} (max)");

    // === A geodesic loss term on a deformed copy, and its gradient.
    let targets = ShapeTargets {
        euclidean: DistanceTarget::euclidean(&mesh.positions),
        geodesic: DistanceTarget::dense(&geodesic, n).unwrap(),
    };
    let metric = geodesic_metric(&mesh);
    let options = TermOptions::default();
    let loss = |x: &[[f64; 3]]| disent_extrinsic(&metric, x, &targets, &options, 0).unwrap();
    let decoded = deformed(&mesh.positions);
    let at = loss(&decoded);
    assert!(at.value > 1e-4, "the deformation changes the geodesics: {}", at.value);
    assert_eq!(loss(&mesh.positions).value, 0.0, "the undeformed shape has no loss");

    // Central differences in f64. The loss is smooth in the positions (the robust mode's
    // intrinsic flips are piecewise constant, and a step of 1e-6 of the radius does not cross
    // a flip); the truncation error is O(h²) ≈ 1e-12 and the rounding error about
    // 1e-16 · |loss| / h ≈ 1e-12. Measured: 3e-8 of the largest entry; the tolerance is 1e-6.
    let h = 1e-6;
    let largest = at.gradient.iter().flatten().fold(0.0f64, |m, g| m.max(g.abs()));
    let mut worst_error = 0.0f64;
    // Every coordinate of eight vertices spread over the mesh …
    for vertex in (0..n).step_by(n / 8) {
        for c in 0..3 {
            let (mut plus, mut minus) = (decoded.clone(), decoded.clone());
            plus[vertex][c] += h;
            minus[vertex][c] -= h;
            let difference = (loss(&plus).value - loss(&minus).value) / (2.0 * h);
            worst_error = worst_error.max((difference - at.gradient[vertex][c]).abs());
        }
    }
    // … and the derivative along three random directions, which sees every entry at once.
    for seed in 0..3 {
        let direction = random_values(10 + seed, 3 * n);
        let step = |sign: f64| -> Vec<[f64; 3]> {
            decoded
                .iter()
                .zip(direction.chunks_exact(3))
                .map(|(p, d)| [0, 1, 2].map(|c| p[c] + sign * h * d[c]))
                .collect()
        };
        let difference = (loss(&step(1.0)).value - loss(&step(-1.0)).value) / (2.0 * h);
        let analytic: f64 = at.gradient.iter().flatten().zip(&direction).map(|(g, d)| g * d).sum();
        worst_error = worst_error.max((difference - analytic).abs() / (3.0 * n as f64).sqrt());
    }
    eprintln!(
        "∂loss/∂x: largest entry {largest:.3e}, worst finite-difference error {worst_error:.3e}"
    );
    assert!(worst_error < 1e-6 * largest, "{worst_error} against {largest}");
}

// ================================================================================================
// The same loss through a small model
// ================================================================================================

/// The loss the model is trained under: the disent-ext term (heat geodesics of the decoding
/// against the sphere's), through the trainer's entry point, on a single decoding.
struct GeodesicLoss<'a> {
    evaluator: LossEvaluator,
    targets: ShapeTargets<'a>,
}

impl<'a> GeodesicLoss<'a> {
    fn new(sphere: &'a Sphere) -> Self {
        let n = sphere.mesh.positions.len();
        let weights = TermWeights { disent_extrinsic: 1.0, ..TermWeights::ZERO };
        let evaluator = LossEvaluator::new(
            Box::new(geodesic_metric(&sphere.mesh)),
            LossOptions { weights, ..LossOptions::default() },
        )
        .unwrap();
        let targets = ShapeTargets {
            euclidean: DistanceTarget::euclidean(&sphere.mesh.positions),
            geodesic: DistanceTarget::dense(&sphere.geodesic, n).unwrap(),
        };
        Self { evaluator, targets }
    }

    /// The loss of one decoding and its gradient with respect to the decoded positions.
    fn evaluate(&self, positions: &[[f64; 3]]) -> (f64, Vec<[f64; 3]>) {
        let shape = DecodedShape {
            positions,
            request: TermRequest::DisentExtrinsic { target: self.targets },
        };
        let mut batch = self.evaluator.evaluate(&[shape], 0);
        assert!(batch.skipped.is_empty(), "{:?}", batch.skipped);
        (batch.total, batch.gradients.remove(0))
    }

    /// The loss of the model's decoding of `code`.
    fn of_code(&self, model: &mut DfdxVae, code: &[f32]) -> f64 {
        self.evaluate(&to_f64(&model.decode(code).unwrap())).0
    }
}

fn to_f64(points: &[[f32; 3]]) -> Vec<[f64; 3]> {
    points.iter().map(|p| p.map(f64::from)).collect()
}

fn to_f32(points: &[[f64; 3]]) -> Vec<[f32; 3]> {
    points.iter().map(|p| p.map(|x| x as f32)).collect()
}

fn tensor<'t>(tensors: &'t mut [NamedTensor], name: &str) -> &'t mut NamedTensor {
    tensors.iter_mut().find(|t| t.name == name).unwrap_or_else(|| panic!("no tensor {name}"))
}

/// A `small`-preset model, in eval mode, whose decodings are `shape` plus a code-dependent
/// offset (up to 4 % of the radius for the codes below): the output layer's bias is set to
/// `shape` and its weight scaled down. A fresh decoder's output is a cloud of points whose triangles under the
/// sphere's faces are arbitrary (folded, near-degenerate), where the heat method is not the
/// smooth function a finite-difference check needs.
fn model_decoding_near(shape: &[[f64; 3]], adam: AdamConfig) -> DfdxVae {
    let config = ModelConfig::preset(Preset::Small, shape.len());
    let mut model = DfdxVae::new(config, TrainingOptions { adam, seed: 3 }).unwrap();
    model.set_mode(Mode::Eval);
    let mut tensors = collect_tensors(model.network());
    let bias = tensor(&mut tensors, "decoder.out.bias");
    bias.values = shape.iter().flatten().map(|&x| x as f32).collect();
    for w in &mut tensor(&mut tensors, "decoder.out.weight").values {
        *w *= 0.3;
    }
    restore_tensors(model.network_mut(), &tensors).unwrap();
    model
}

#[test]
fn the_loss_gradient_reaches_the_latent_code_through_the_decoder() {
    let dir = tempfile::tempdir().unwrap();
    let sphere = decimated_sphere(dir.path());
    let loss = GeodesicLoss::new(&sphere);
    let mut model = model_decoding_near(&sphere.mesh.positions, AdamConfig::default());
    let input = to_f32(&deformed(&sphere.mesh.positions));
    let code = model.encode(&input).unwrap().mean;

    let decoded = to_f64(&model.decode(&code).unwrap());
    let (value, gradient) = loss.evaluate(&decoded);
    assert!(value > 1e-5, "the decoding is not the sphere: {value}");
    let (_, code_gradient) = model.decode_vjp(&code, &to_f32(&gradient)).unwrap();

    // Central differences of `loss ∘ decode` in every code entry. The model computes in f32:
    // each decoded coordinate (about 1 in size) is rounded to about 6e-8, which moves the loss
    // by about |∂loss/∂x|₁ · 6e-8; a step of 1e-2 divides that by 2e-2. The decoder is piecewise
    // linear (LeakyReLU), so the difference is exact but for the loss's curvature, O(h²), and
    // for a kink crossed within ±h. Measured: 7e-5 of the largest entry; the tolerance is 1e-3.
    let h = 1e-2f32;
    let largest = code_gradient.iter().fold(0.0f32, |m, g| m.max(g.abs()));
    let mut worst_error = 0.0f32;
    for k in 0..code.len() {
        let (mut plus, mut minus) = (code.clone(), code.clone());
        plus[k] += h;
        minus[k] -= h;
        let step = f64::from(plus[k]) - f64::from(minus[k]);
        let difference =
            (loss.of_code(&mut model, &plus) - loss.of_code(&mut model, &minus)) / step;
        worst_error = worst_error.max((difference as f32 - code_gradient[k]).abs());
    }
    eprintln!(
        "∂loss/∂z: largest entry {largest:.3e}, worst finite-difference error {worst_error:.3e}"
    );
    assert!(largest > 0.0);
    assert!(worst_error < 1e-3 * largest, "{worst_error} against {largest}");
}

#[test]
fn one_training_step_moves_the_parameters_along_the_loss_gradient() {
    let dir = tempfile::tempdir().unwrap();
    let sphere = decimated_sphere(dir.path());
    let loss = GeodesicLoss::new(&sphere);
    // Adam's first step moves a parameter by `lr · g / (|g| + ε)` (m̂ = g, √v̂ = |g|): with
    // ε ≫ |g| and lr = SCALE · ε it moves by SCALE · g, so the step itself reads out the
    // gradient that reached each parameter through the trainer's path (plan, external-loss
    // bridge, backward), up to a relative |g| / ε < 1e-6.
    const SCALE: f64 = 1e3;
    let epsilon = 1e6;
    let adam = AdamConfig { learning_rate: SCALE * epsilon, epsilon, ..AdamConfig::default() };
    let mut model = model_decoding_near(&sphere.mesh.positions, adam);
    let input = to_f32(&deformed(&sphere.mesh.positions));

    let before = collect_tensors(model.network());
    // In eval mode the code is μ (no sampling noise), so the step is a deterministic function.
    let plan = LatentPlan { decoded: vec![DecodedCode::reconstruction(0)], kl_weight: 0.0 };
    let mut external = |shapes: &DecodedShapes<'_>| -> Result<ExternalLossValue, BoxError> {
        let (value, positions_gradient) = loss.evaluate(shapes.shape(0));
        Ok(ExternalLossValue { value, positions_gradient })
    };
    let report = model.train_step(&input, &plan, &mut external).unwrap();
    let after = collect_tensors(model.network());

    // `loss(decode(encode(input)))` as a function of one parameter.
    let mut tensors = before.clone();
    let mut loss_at = |model: &mut DfdxVae, name: &str, index: usize, value: f32| -> f64 {
        tensor(&mut tensors, name).values[index] = value;
        restore_tensors(model.network_mut(), &tensors).unwrap();
        let code = model.encode(&input).unwrap().mean;
        let value = loss.of_code(model, &code);
        tensors.clone_from(&before);
        value
    };
    // The step's loss is the loss of the parameters it started from.
    let unchanged = before.iter().find(|t| t.name == "decoder.out.bias").unwrap().values[0];
    let start = loss_at(&mut model, "decoder.out.bias", 0, unchanged);
    assert!((start - report.external_loss).abs() <= 1e-6 * start, "{start} vs {report:?}");

    // In each checked tensor (from the decoder's output back to the encoder's first layer),
    // the entry with the largest gradient and one fixed entry, by central differences. The
    // step trades the loss's curvature against f32 rounding. A decoder parameter moves the
    // decoded points by up to h (the output bias by exactly h), and the geodesic loss curves
    // on that scale: with h = 1e-3 the output bias is 0.7 % off, O(h²). An encoder parameter
    // moves them a hundred times less, and its difference is the rounding of every decoded
    // coordinate (≈ 6e-8 each, ≈ 5e-9 in the quotient) unless h is larger: 3e-3, where the
    // first layer is 1 % off (its largest entry is the smallest, 8e-7). The tolerance, 2 % of
    // the tensor's largest entry, is twice the worst error measured; a wrong link of the chain
    // (a lost factor or term, a sign) is off by tens of percent.
    for name in [
        "decoder.out.bias",
        "decoder.out.weight",
        "decoder.hidden.layer0.weight",
        "encoder.mean_head.weight",
        "encoder.fc.layer0.weight",
        "encoder.points.layer2.weight",
        "encoder.points.layer0.weight",
    ] {
        let h = if name.starts_with("decoder") { 1e-3f32 } else { 3e-3 };
        let old = before.iter().find(|t| t.name == name).unwrap();
        let new = after.iter().find(|t| t.name == name).unwrap();
        let gradient: Vec<f64> = old
            .values
            .iter()
            .zip(&new.values)
            .map(|(&a, &b)| (f64::from(a) - f64::from(b)) / SCALE)
            .collect();
        let (argmax, largest) = gradient
            .iter()
            .map(|g| g.abs())
            .enumerate()
            .fold((0, 0.0f64), |best, (i, g)| if g > best.1 { (i, g) } else { best });
        assert!(largest > 0.0, "{name}: no gradient reached it");
        let mut worst_error = 0.0f64;
        for index in [argmax, gradient.len() / 3] {
            let value = old.values[index];
            let (plus, minus) = (value + h, value - h);
            let difference = (loss_at(&mut model, name, index, plus)
                - loss_at(&mut model, name, index, minus))
                / (f64::from(plus) - f64::from(minus));
            worst_error = worst_error.max((difference - gradient[index]).abs());
        }
        eprintln!(
            "∂loss/∂{name}: largest {largest:.3e}, worst finite-difference error {worst_error:.3e}"
        );
        assert!(worst_error < 2e-2 * largest, "{name}: {worst_error} against {largest}");
    }
}

// ================================================================================================
// A prepared dataset → training → evaluation
// ================================================================================================

/// Keeps every step's log.
#[derive(Default)]
struct Record(Vec<StepLog>);

impl TrainObserver for Record {
    fn step(&mut self, log: &StepLog) {
        self.0.push(log.clone());
    }
}

/// Steps of the four phases of [`short_recipe`].
const PHASE_STEPS: [usize; 4] = [20, 3, 6, 3];

/// The `procedural` recipe (the default run) with its four phases cut to [`PHASE_STEPS`], so
/// that every phase and term runs within two seconds: a constant step size of 3e-3 (the
/// recipe's 1e-3, decaying, barely moves the reconstruction in 32 steps), 16 sampled
/// geodesic rows instead of 64.
fn short_recipe() -> TrainConfig {
    let mut config = Recipe::Procedural.config().unwrap();
    let schedule = config.schedule.custom.as_mut().expect("the recipe lists its phases");
    assert_eq!(schedule.phases.len(), 4);
    for (phase, steps) in schedule.phases.iter_mut().zip(PHASE_STEPS) {
        phase.steps = steps;
    }
    config.optimizer.learning_rate = 3e-3;
    config.optimizer.final_factor = 1.0;
    config.geodesic.sources = 16;
    config
}

/// Mean reconstruction error of the training shapes, % of the diameter.
fn training_reconstruction(report: &EvalReport) -> f64 {
    let train: Vec<f64> =
        report.reconstruction.iter().filter(|r| !r.test).map(|r| r.percent_of_diameter).collect();
    train.iter().sum::<f64>() / train.len() as f64
}

#[test]
fn a_prepared_dataset_trains_resumes_and_evaluates() {
    let root = tempfile::tempdir().unwrap();
    let (data_dir, run_dir) = (root.path().join("data"), root.path().join("run"));

    // === Prepare: 3 styles × 3 poses of the creature at its smallest resolution, pose 2 of
    // every style held out; the training targets are computed into the dataset's cache.
    let options = ProceduralOptions {
        num_styles: 3,
        num_poses: 3,
        test_poses: 1,
        template: TemplateOptions { target_vertices: 800, ..Default::default() },
        ..Default::default()
    };
    limp::data::write_procedural_dataset(&data_dir, &options).unwrap();
    let (data, load) = limp::train::load_training_set(&data_dir, Split::Train).unwrap();
    assert_eq!((load.shapes, load.computed, load.cached), (6, 6, 0));

    // === Train one step, and open that run as the "untrained" reference.
    let config = short_recipe();
    let total = config.schedule.schedule().total_steps() as u64;
    let never = AtomicBool::new(false);
    let mut first = Record::default();
    let mut trainer = Trainer::new(config.clone(), data.clone(), &run_dir, false).unwrap();
    assert_eq!(
        trainer.run(Some(1), &never, &mut first).unwrap(),
        TrainOutcome::Finished { steps: 1 }
    );
    drop(trainer);
    limp::train::record_dataset(&run_dir, &data_dir).unwrap();
    let eval_data = EvalData::load(&data_dir).unwrap();
    let eval_options = EvalOptions {
        split: EvalSplit::All,
        max_pairs: 4,
        max_disentanglement_pairs: 8,
        ..EvalOptions::default()
    };
    let mut early = TrainedModel::open(&run_dir, None).unwrap();
    let early = evaluate(&mut early, &eval_data, &eval_options).unwrap();

    // === Resume to the end of the schedule.
    let mut rest = Record::default();
    let mut trainer = Trainer::new(config.clone(), data.clone(), &run_dir, true).unwrap();
    assert_eq!(
        trainer.run(None, &never, &mut rest).unwrap(),
        TrainOutcome::Finished { steps: total }
    );
    let logs: Vec<StepLog> = first.0.into_iter().chain(rest.0).collect();
    let steps: Vec<u64> = logs.iter().map(|l| l.step).collect();
    assert_eq!(steps, (1..=total).collect::<Vec<_>>(), "the resumed run goes on where it stopped");
    let metrics = trainer.paths().metrics();
    let lines = std::fs::read_to_string(&metrics).unwrap().lines().count();
    assert_eq!(lines as u64, total, "one metrics line per step, across the resume");
    let phases: std::collections::BTreeSet<usize> = logs.iter().map(|l| l.phase).collect();
    assert_eq!(phases.len(), 4, "every phase ran");
    for log in &logs {
        assert!(log.problem.is_none() && log.total.is_finite(), "step {}: {log:?}", log.step);
    }
    let names: Vec<&str> =
        logs.iter().flat_map(|l| l.terms.iter().map(|t| t.name.as_str())).collect();
    for term in ["reconstruction", "interpolation-geodesic", "disent-extrinsic"] {
        assert!(names.contains(&term), "{term} never ran: {names:?}");
    }
    // The reconstruction term falls over the reconstruction phase: its mean over the phase's
    // last five steps (one step alone is noisy) measures 11 % of the first step's.
    let recon =
        |log: &StepLog| log.terms.iter().find(|t| t.name == "reconstruction").unwrap().value;
    let start = recon(&logs[0]);
    let end = logs[PHASE_STEPS[0] - 5..PHASE_STEPS[0]].iter().map(recon).sum::<f64>() / 5.0;
    eprintln!("reconstruction term: {start:.4} at step 1, {end:.4} over steps 16-20");
    assert!(end < 0.25 * start, "{start} -> {end}");

    // === Evaluate the finished run.
    let mut model = TrainedModel::open(&run_dir, None).unwrap();
    let report = evaluate(&mut model, &eval_data, &eval_options).unwrap();
    assert_eq!(report.num_vertices, eval_data.num_vertices());
    assert_eq!(report.reconstruction.len(), 9);
    assert_eq!(report.interpolation.len(), 4 * eval_options.alphas.len());
    assert_eq!(report.failed_decodings, 0);
    for r in &report.reconstruction {
        assert!(r.percent_of_diameter.is_finite() && (0.0..100.0).contains(&r.percent_of_diameter));
    }
    let interpolation = report.interpolation_error.unwrap();
    let disentanglement = report.disentanglement_percent.unwrap();
    assert!(interpolation.is_finite() && (0.0..1.0).contains(&interpolation), "{interpolation}");
    assert!(disentanglement.is_finite() && (0.0..100.0).contains(&disentanglement));
    let (before, after) = (training_reconstruction(&early), training_reconstruction(&report));
    eprintln!(
        "reconstruction (training shapes, % of diameter): {before:.2} after 1 step, {after:.2} \
         after {total}; interpolation error {interpolation:.4}, disentanglement {disentanglement:.2} %"
    );
    // Measured: 31 % of the diameter after one step, 14 % after 32.
    assert!(
        after < 0.7 * before,
        "training did not improve the reconstruction: {before} -> {after}"
    );

    // The reconstruction error is what its definition says: the mean point distance after the
    // best rigid motion, over the diameter.
    for (k, shape) in eval_data.shapes.iter().enumerate().step_by(4) {
        let code = model.encode_shapes(&[&shape.positions]).unwrap();
        let decoded = model.decode_codes(&code).unwrap().remove(0);
        let percent =
            100.0 * aligned_distance(&decoded, &shape.positions) / diameter(&shape.positions);
        let reported = report.reconstruction[k].percent_of_diameter;
        assert!(
            (percent - reported).abs() <= 1e-9 * reported,
            "{}: {percent} vs {reported}",
            shape.name
        );
    }
    // So is the interpolation error of a decoding: the mean over the vertices of the per-vertex
    // distortion of its heat geodesics against the interpolated targets of its ends.
    let n = eval_data.num_vertices();
    let index = |name: &str| eval_data.shapes.iter().position(|s| s.name == name).unwrap();
    for sample in report.interpolation.iter().step_by(5) {
        let (first, second) =
            (&eval_data.shapes[index(&sample.first)], &eval_data.shapes[index(&sample.second)]);
        let codes = model.encode_shapes(&[&first.positions, &second.positions]).unwrap();
        let code = model.latent_split().lerp(&codes[0], &codes[1], sample.alpha);
        let decoded = model.decode_codes(&[code]).unwrap().remove(0);
        let distances =
            geodesic_distances(&decoded, &eval_data.faces, &Sources::All, &eval_data.heat)
                .unwrap()
                .values;
        let target = interpolated_target(&first.geodesic, &second.geodesic, sample.alpha);
        let error = vertex_distortion(&distances, &target, n).iter().sum::<f64>() / n as f64;
        assert!(
            (error - sample.error).abs() <= 1e-9 * sample.error,
            "{} → {} at {}: {error} vs {}",
            sample.first,
            sample.second,
            sample.alpha,
            sample.error
        );
    }

    // === Resuming the finished run is a no-op: no step, the same checkpoint and log.
    drop(trainer);
    let checkpoint = run_dir.join("checkpoint.safetensors");
    let files = || [std::fs::read(&checkpoint).unwrap(), std::fs::read(&metrics).unwrap()];
    let written = files();
    let mut again = Record::default();
    let mut trainer = Trainer::new(config, data, &run_dir, true).unwrap();
    assert_eq!(trainer.paths().checkpoint(), checkpoint);
    assert_eq!(
        trainer.run(None, &never, &mut again).unwrap(),
        TrainOutcome::Finished { steps: total }
    );
    assert!(again.0.is_empty(), "a finished run takes no step");
    assert!(files() == written, "resuming a finished run changes neither checkpoint nor log");
}
