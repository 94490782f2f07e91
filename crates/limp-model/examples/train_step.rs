//! Runs training steps (batch 16, N = 2 500 by default) of a preset and prints their median time;
//! run it under `/usr/bin/time -v` for the peak memory.
//!
//! `cargo run --release -p limp-model --example train_step -- small 10 [batch] [points]`
//! (environment: `LIMP_CACHE=0` turns dfdx's allocation cache off, `LIMP_KERNELS=reference`
//! uses dfdx's own ops instead of the fused kernels)

use std::time::Instant;

use limp_model::{
    BoxError, DecodedShapes, DfdxVae, ExternalLossValue, LatentPlan, ModelConfig, Preset,
    ShapeCodec, TrainingOptions,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    let preset = Preset::from_name(arguments.first().map_or("small", String::as_str))?;
    let steps: usize = arguments.get(1).map_or(Ok(10), |text| text.parse())?;
    let batch: usize = arguments.get(2).map_or(Ok(16), |text| text.parse())?;
    let points: usize = arguments.get(3).map_or(Ok(2500), |text| text.parse())?;

    let config = ModelConfig::preset(preset, points);
    // LIMP_CACHE=0 turns dfdx's allocation cache off; LIMP_KERNELS=reference uses dfdx's own ops.
    let device = dfdx::prelude::Cpu::default();
    if std::env::var("LIMP_CACHE").as_deref() != Ok("0") {
        dfdx::tensor::Cache::enable_cache(&device);
    }
    let mut model = DfdxVae::with_device(device, config, TrainingOptions::default())?;
    if std::env::var("LIMP_KERNELS").as_deref() == Ok("reference") {
        model.set_kernels(limp_model::Kernels::Reference);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let shapes: Vec<[f32; 3]> = (0..batch * points)
        .map(|_| [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)])
        .collect();
    let targets = shapes.clone();
    let mut loss = move |decoded: &DecodedShapes<'_>| -> Result<ExternalLossValue, BoxError> {
        let mut value = 0.0;
        let gradient = decoded
            .positions
            .iter()
            .zip(&targets)
            .map(|(p, t)| {
                let d = [p[0] - f64::from(t[0]), p[1] - f64::from(t[1]), p[2] - f64::from(t[2])];
                value += d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                d.map(|x| 2.0 * x)
            })
            .collect();
        Ok(ExternalLossValue { value, positions_gradient: gradient })
    };
    let plan = LatentPlan::reconstructions(batch, 1e-3);
    let mut times = Vec::with_capacity(steps);
    for _ in 0..steps {
        let start = Instant::now();
        let report = model.train_step(&shapes, &plan, &mut loss)?;
        times.push(start.elapsed().as_secs_f64());
        println!(
            "step {} loss {:.4} kl {:.4} {:.3} s",
            report.step,
            report.external_loss,
            report.kl,
            times.last().unwrap()
        );
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{preset:?}: {} trainable parameters, batch {batch}, N {points}: median step {:.3} s over {steps} steps",
        model.num_trainable_parameters(),
        times[times.len() / 2]
    );
    Ok(())
}
