//! One training step (forward + backward + Adam) at batch 16, N = 2 500, for the `small` and
//! `faust` presets, with a cheap external loss (mean squared error to the input) so that the
//! network dominates.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use limp_model::{
    BoxError, DecodedShapes, DfdxVae, ExternalLossValue, LatentPlan, ModelConfig, Preset,
    ShapeCodec, TrainingOptions,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const BATCH: usize = 16;
const POINTS: usize = 2500;

fn squared_error(
    targets: Vec<[f32; 3]>,
) -> impl FnMut(&DecodedShapes<'_>) -> Result<ExternalLossValue, BoxError> {
    move |shapes: &DecodedShapes<'_>| {
        let mut value = 0.0;
        let gradient = shapes
            .positions
            .iter()
            .zip(&targets)
            .map(|(point, target)| {
                let d = [
                    point[0] - f64::from(target[0]),
                    point[1] - f64::from(target[1]),
                    point[2] - f64::from(target[2]),
                ];
                value += d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                d.map(|x| 2.0 * x)
            })
            .collect();
        Ok(ExternalLossValue { value, positions_gradient: gradient })
    }
}

fn training_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("training_step_b16_n2500");
    group.throughput(Throughput::Elements(BATCH as u64));
    group.sample_size(10);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let points: Vec<[f32; 3]> = (0..BATCH * POINTS)
        .map(|_| [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)])
        .collect();
    let plan = LatentPlan::reconstructions(BATCH, 1e-3);
    for (name, preset) in [("small", Preset::Small), ("faust", Preset::Faust)] {
        let mut model =
            DfdxVae::new(ModelConfig::preset(preset, POINTS), TrainingOptions::default()).unwrap();
        let mut loss = squared_error(points.clone());
        group.bench_function(name, |b| {
            b.iter(|| model.train_step(&points, &plan, &mut loss).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, training_step);
criterion_main!(benches);
