//! Would a decoder confined to a smooth basis lower the geodesic errors of a trained run?
//!
//! Evaluates a run as `limp eval --split test` does, then again with every decoding projected
//! onto the first K manifold harmonics of the mean training shape (the eigenvectors of its cotan
//! Laplacian, `S φ = λ M φ`, orthonormal in the lumped mass `M`), for each K given. With
//! `--offsets` it projects the decodings' offsets from the mean training shape instead, as a
//! decoder that predicts template offsets in that basis would. For each K it also prints the
//! floor of such a decoder: the geodesic error of the held-out shapes themselves, projected.
//!
//! ```sh
//! cargo run --release -p limp-eval --example harmonic_projection -- RUN 100,300,500 [--offsets]
//! ```
//!
//! The eigendecomposition is dense (`n × n`): a few seconds at 1 000 vertices.

use std::error::Error;
use std::path::Path;

use heat_geodesics::{HeatGeodesicSolver, Sources};
use limp_eval::{EvalData, EvalOptions, EvalReport, EvalSplit};
use limp_model::{
    CheckpointError, Encoding, ExternalLoss, LatentPlan, Mode, ModelConfig, ModelError, ShapeCodec,
    StepReport,
};
use nalgebra::{DMatrix, SymmetricEigen};

/// The orthogonal projection (in the mass inner product) onto the span of a basis, around an
/// optional origin: `x ↦ o + Φ Φᵀ M (x − o)`.
struct Projection {
    /// `n × K`, `Φᵀ M Φ = I`.
    basis: DMatrix<f64>,
    mass: Vec<f64>,
    origin: Option<Vec<[f64; 3]>>,
}

impl Projection {
    fn apply(&self, points: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let origin = |i: usize, c: usize| self.origin.as_ref().map_or(0.0, |o| o[i][c]);
        let weighted =
            DMatrix::from_fn(points.len(), 3, |i, c| self.mass[i] * (points[i][c] - origin(i, c)));
        let projected = &self.basis * (self.basis.transpose() * weighted);
        (0..points.len()).map(|i| [0, 1, 2].map(|c| projected[(i, c)] + origin(i, c))).collect()
    }
}

/// A trained model whose decodings are projected: for evaluation only.
struct Projected<'a> {
    model: &'a mut dyn ShapeCodec,
    projection: &'a Projection,
}

impl Projected<'_> {
    fn project_f32(&self, points: &[[f32; 3]]) -> Vec<[f32; 3]> {
        let n = self.model.num_points();
        let mut out = Vec::with_capacity(points.len());
        for shape in points.chunks(n) {
            let shape: Vec<[f64; 3]> = shape.iter().map(|p| p.map(f64::from)).collect();
            out.extend(self.projection.apply(&shape).iter().map(|p| p.map(|c| c as f32)));
        }
        out
    }
}

impl ShapeCodec for Projected<'_> {
    fn config(&self) -> &ModelConfig {
        self.model.config()
    }
    fn mode(&self) -> Mode {
        self.model.mode()
    }
    fn set_mode(&mut self, mode: Mode) {
        self.model.set_mode(mode);
    }
    fn encode(&mut self, positions: &[[f32; 3]]) -> Result<Encoding, ModelError> {
        self.model.encode(positions)
    }
    fn decode(&mut self, codes: &[f32]) -> Result<Vec<[f32; 3]>, ModelError> {
        let points = self.model.decode(codes)?;
        Ok(self.project_f32(&points))
    }
    fn decode_vjp(
        &mut self,
        _: &[f32],
        _: &[[f32; 3]],
    ) -> Result<(Vec<[f32; 3]>, Vec<f32>), ModelError> {
        unreachable!("the evaluation pulls nothing back")
    }
    fn step(&self) -> u64 {
        self.model.step()
    }
    fn set_learning_rate(&mut self, _: f64) {
        unreachable!("a projected model is only evaluated")
    }
    fn train_step(
        &mut self,
        _: &[[f32; 3]],
        _: &LatentPlan,
        _: &mut dyn ExternalLoss,
    ) -> Result<StepReport, ModelError> {
        unreachable!("a projected model is only evaluated")
    }
    fn first_non_finite_weight(&self) -> Option<(String, usize, f32)> {
        self.model.first_non_finite_weight()
    }
    fn save_checkpoint(&self, _: &Path) -> Result<(), CheckpointError> {
        unreachable!("a projected model is only evaluated")
    }
}

fn row(name: &str, floor: Option<f64>, report: &EvalReport) {
    let fraction = |v: Option<f64>| v.map_or("–".into(), |v| format!("{:.2} %", 100.0 * v));
    let percent = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.2} %"));
    let reconstruction = |test| percent(limp_eval::report::reconstruction_percent(report, test));
    println!(
        "| {name} | {} | {} | {} | {} | {} ({}) | {} / {} |",
        percent(floor),
        fraction(report.interpolation_error),
        fraction(report.interpolation_error_decoded_endpoints),
        fraction(report.endpoint_geodesic_error),
        percent(report.disentanglement_percent),
        percent(report.disentanglement_baseline_percent),
        reconstruction(false),
        reconstruction(true),
    );
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(run), Some(sizes)) = (args.first(), args.get(1)) else {
        return Err("usage: harmonic_projection RUN K[,K...] [--offsets]".into());
    };
    let offsets = args.iter().skip(2).any(|a| a == "--offsets");
    let sizes: Vec<usize> = sizes.split(',').map(str::parse).collect::<Result<_, _>>()?;

    let mut model = limp_train::TrainedModel::open(Path::new(run), None)?;
    let data_dir = model.dataset_dir().ok_or("the run records no dataset")?.to_path_buf();
    let data = EvalData::load(&data_dir)?;
    let n = model.num_points();
    if let Some(&k) = sizes.iter().find(|&&k| k == 0 || k > n) {
        return Err(format!("K = {k}: the basis has 1 to {n} harmonics").into());
    }

    // The mean training shape and its manifold harmonics.
    let training: Vec<_> = data.shapes.iter().filter(|s| !s.test).collect();
    let mut mean = vec![[0.0f64; 3]; n];
    for shape in &training {
        for (m, p) in mean.iter_mut().zip(&shape.positions) {
            for c in 0..3 {
                m[c] += p[c] / training.len() as f64;
            }
        }
    }
    let stiffness = DMatrix::from(&mesh_calculus::cotan_laplacian(&mean, &data.faces)?);
    let corner_lengths = mesh_calculus::corner_lengths_from_positions(&mean, &data.faces);
    let mass =
        mesh_calculus::lumped_mass(n, &data.faces, &mesh_calculus::face_areas(&corner_lengths));
    let symmetric = DMatrix::from_fn(n, n, |i, j| stiffness[(i, j)] / (mass[i] * mass[j]).sqrt());
    let eigen = SymmetricEigen::new(symmetric);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]));

    let options = EvalOptions { split: EvalSplit::Test, ..EvalOptions::default() };
    let mut solver = HeatGeodesicSolver::new(n, &data.faces, data.heat.clone())?;
    println!(
        "| decodings | projected held-out shapes' geodesic error | interpolation | against the decoded endpoints | at the endpoints | disentanglement (no swap) | reconstruction train / test |"
    );
    println!("|---|---|---|---|---|---|---|");
    row("as decoded", None, &limp_eval::evaluate(&mut model, &data, &options)?);
    for &k in &sizes {
        let basis =
            DMatrix::from_fn(n, k, |i, c| eigen.eigenvectors[(i, order[c])] / mass[i].sqrt());
        let projection =
            Projection { basis, mass: mass.clone(), origin: offsets.then(|| mean.clone()) };
        // The floor of a decoder confined to the basis: the held-out shapes, projected.
        let mut floor = Vec::new();
        for shape in data.shapes.iter().filter(|s| s.test) {
            let distances = solver.distances(&projection.apply(&shape.positions), &Sources::All)?;
            let target: Vec<f64> = shape.geodesic.iter().map(|&d| f64::from(d)).collect();
            let delta = limp_apps::geodesics::vertex_distortion(&distances.values, &target, n);
            floor.push(delta.iter().sum::<f64>() / n as f64);
        }
        let floor = 100.0 * floor.iter().sum::<f64>() / floor.len().max(1) as f64;
        let what = if offsets { "offsets from the mean" } else { "positions" };
        let mut projected = Projected { model: &mut model, projection: &projection };
        let report = limp_eval::evaluate(&mut projected, &data, &options)?;
        row(&format!("{what} on {k} harmonics"), Some(floor), &report);
    }
    Ok(())
}
