//! Speed of shape completion's parts: nearest-neighbour queries through the k-d tree (build +
//! queries, the inner loop of every ICP and gradient step) and a whole `complete` on an exact
//! linear decoder over a 642-vertex shape.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use limp_apps::complete::{CompletionOptions, complete};
use limp_apps::nearest::NearestNeighbors;
use limp_apps::{AppError, LatentModel, ShapeModel};
use limp_model::LatentSplit;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `dec(z) = B + Σ_k z_k W_k` on an icosphere of 642 vertices with two bends.
struct LinearModel {
    base: Vec<[f64; 3]>,
    modes: Vec<Vec<[f64; 3]>>,
    faces: Vec<[u32; 3]>,
}

impl LinearModel {
    fn new() -> Self {
        let sphere = limp_mesh::generators::icosphere(3);
        let base: Vec<[f64; 3]> = sphere
            .positions
            .iter()
            .map(|p| [1.6 * p[0] + 0.15 * p[2] * p[2], p[1], 0.7 * p[2] + 0.3 * p[1] * p[1]])
            .collect();
        let fields: [fn([f64; 3]) -> [f64; 3]; 4] = [
            |p| [0.3 * p[0], 0.0, 0.0],
            |p| [0.0, 0.25 * p[1] * p[0], 0.0],
            |p| [0.0, 0.0, 0.3 * (2.0 * p[0]).sin()],
            |p| [0.2 * p[1] * p[1], 0.0, 0.1 * p[2]],
        ];
        let modes = fields.iter().map(|f| base.iter().map(|&p| f(p)).collect()).collect();
        Self { base, modes, faces: sphere.faces }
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

impl LatentModel for LinearModel {
    fn latent_split(&self) -> LatentSplit {
        LatentSplit { intrinsic: 2, extrinsic: 2 }
    }
    fn encode(&mut self, shapes: &[&[[f64; 3]]]) -> Result<Vec<Vec<f32>>, AppError> {
        Ok(shapes.iter().map(|_| vec![0.0; 4]).collect())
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
        let gradient = self
            .modes
            .iter()
            .map(|w| {
                w.iter().zip(points_bar).map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).sum()
            })
            .collect();
        Ok((self.decode_one(code), gradient))
    }
}

fn benches(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let model = LinearModel::new();
    let shape = model.decode_one(&[0.3, -0.2, 0.5, 0.1]);
    let queries: Vec<[f64; 3]> =
        (0..400).map(|_| std::array::from_fn(|_| rng.gen_range(-1.5..1.5))).collect();
    let mut group = c.benchmark_group("nearest");
    group.throughput(Throughput::Elements(queries.len() as u64));
    group.bench_function("build 642 + 400 queries", |b| {
        b.iter(|| {
            let tree = NearestNeighbors::new(&shape).unwrap();
            queries.iter().map(|q| tree.nearest(q).1).sum::<f64>()
        })
    });
    group.finish();

    let partial: Vec<[f64; 3]> = shape.iter().copied().filter(|p| p[0] > 0.0).collect();
    let training: Vec<Vec<f32>> =
        (0..6).map(|_| (0..4).map(|_| rng.gen_range(-1.0f32..1.0)).collect()).collect();
    let mut group = c.benchmark_group("complete");
    group.sample_size(10);
    group.throughput(Throughput::Elements(partial.len() as u64));
    group.bench_function("linear model, 642 vertices, default options", |b| {
        let mut model = LinearModel::new();
        b.iter(|| complete(&mut model, &partial, &training, &CompletionOptions::default()).unwrap())
    });
    group.finish();
}

criterion_group!(completion, benches);
criterion_main!(completion);
