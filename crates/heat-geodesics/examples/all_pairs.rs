//! Times all-pairs heat geodesics (forward, forward + VJP, one source after prefactoring) on a
//! benchmark mesh; run under `/usr/bin/time -v` for the peak memory.
//!
//! `cargo run --release -p heat-geodesics --example all_pairs -- sphere2562 [--plain] [--repeat 5] [--no-vjp] [--threads N]`
//! (meshes: bumpy1000, sphere2562, torus6890).

#[path = "../tests/common/mod.rs"]
mod common;

use heat_geodesics::{HeatGeodesicSolver, HeatOptions, Sources};
use std::time::Instant;

/// CPU seconds used so far by this process, all threads (from /proc/self/stat, 10 ms ticks):
/// on a loaded machine, CPU time per call is steadier than wall time.
fn process_cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(f64::NAN);
    (ticks(11) + ticks(12)) / 100.0
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("sphere2562", String::as_str);
    let robust = !args.iter().any(|a| a == "--plain");
    let with_vjp = !args.iter().any(|a| a == "--no-vjp");
    let repeat = args
        .iter()
        .position(|a| a == "--repeat")
        .and_then(|i| args.get(i + 1))
        .map_or(Ok(5), |r| r.parse())?;
    let mesh = common::named_mesh(name);
    let n = mesh.positions.len();
    let threads = args
        .iter()
        .position(|a| a == "--threads")
        .and_then(|i| args.get(i + 1))
        .map_or(Ok(0), |r| r.parse())?;
    let options = HeatOptions { robust, threads, ..Default::default() };
    let mut solver = HeatGeodesicSolver::new(n, &mesh.faces, options)?;
    let (mut forward, mut both, mut single) = (Vec::new(), Vec::new(), Vec::new());
    let (mut forward_cpu, mut both_cpu) = (0.0, 0.0);
    for _ in 0..repeat {
        let (start, cpu) = (Instant::now(), process_cpu_seconds());
        let distances = solver.distances(&mesh.positions, &Sources::All)?;
        forward.push(start.elapsed().as_secs_f64());
        forward_cpu += process_cpu_seconds() - cpu;
        drop(distances);
        if with_vjp {
            let (start, cpu) = (Instant::now(), process_cpu_seconds());
            let (distances, state) = solver.forward(&mesh.positions, &Sources::All)?;
            let gradient = state.vjp(&distances.values)?;
            both.push(start.elapsed().as_secs_f64());
            both_cpu += process_cpu_seconds() - cpu;
            assert!(gradient.positions.iter().flatten().all(|g| g.is_finite()));
        }
        solver.prefactor(&mesh.positions)?;
        let start = Instant::now();
        let one = solver.solve(&Sources::Vertices(vec![0]))?;
        single.push(start.elapsed().as_secs_f64());
        assert_eq!(one.values[0], 0.0);
    }
    println!(
        "{name}: n = {n}, robust = {robust}, flips = {}, forward all pairs {:.1} ms, forward+vjp {}, one source after prefactor {:.3} ms (medians of {repeat}); CPU time per call: forward {:.1} ms, forward+vjp {:.1} ms (threads option {threads})",
        solver.num_flips(),
        1e3 * median(forward),
        if with_vjp { format!("{:.1} ms", 1e3 * median(both)) } else { "-".into() },
        1e3 * median(single),
        1e3 * forward_cpu / repeat as f64,
        1e3 * both_cpu / repeat as f64,
    );
    Ok(())
}
