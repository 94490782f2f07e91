//! Decimates a noisy ~7 000-vertex closed blob to 2 500 vertices and prints the quality report
//! of crates/limp-decimate/README.md (Hausdorff distance, angles, Delaunay-ness, time).
//!
//! Run: `cargo run --release -p limp-decimate --example quality`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use limp_decimate::metrics::{
    bounding_box_diagonal, hausdorff_distance, max_corner_angle_degrees, min_corner_angle_degrees,
    non_delaunay_edge_fraction,
};
use limp_decimate::{DecimateOptions, Placement, decimate_arrays, decimate_collection};

/// Hausdorff samples per face on each side (plus every vertex).
const SAMPLES_PER_FACE: usize = 20;

fn report(name: &str, positions: &[[f64; 3]], faces: &[[u32; 3]], options: &DecimateOptions) {
    let diagonal = bounding_box_diagonal(positions);
    let mut times = Vec::new();
    let mut result = None;
    for _ in 0..7 {
        let start = Instant::now();
        let out = decimate_arrays(positions, faces, options).expect("decimation succeeds");
        times.push(start.elapsed().as_secs_f64() * 1e3);
        result = Some(out);
    }
    times.sort_by(f64::total_cmp);
    let out = result.expect("ran");
    let hausdorff =
        hausdorff_distance(positions, faces, &out.positions, &out.faces, SAMPLES_PER_FACE);
    println!(
        "{name:<34} V={:>5} F={:>5} | Hausdorff {:.4} % of diag | max angle {:6.2}° | min angle \
         {:5.2}° | non-Delaunay {:5.2} % | error {:.2e} | flips {:>4} | relax {} | median {:6.2} ms",
        out.positions.len(),
        out.faces.len(),
        100.0 * hausdorff / diagonal,
        max_corner_angle_degrees(&out.positions, &out.faces),
        min_corner_angle_degrees(&out.positions, &out.faces),
        100.0 * non_delaunay_edge_fraction(&out.positions, &out.faces),
        out.error,
        out.num_flips,
        out.num_relaxations,
        times[times.len() / 2],
    );
}

fn main() {
    let target = 2500;
    for (label, noise) in [("noisy blob (jitter 0.2 h)", 0.2), ("smooth blob (no jitter)", 0.0)] {
        let (positions, faces) = common::noisy_blob(26, noise, 7);
        println!(
            "\n== {label}: {} vertices, {} faces; input max angle {:.2}°, non-Delaunay {:.2} %",
            positions.len(),
            faces.len(),
            max_corner_angle_degrees(&positions, &faces),
            100.0 * non_delaunay_edge_fraction(&positions, &faces)
        );
        let default = DecimateOptions::vertices(target);
        report("default (subset, quality, flips)", &positions, &faces, &default);
        let mut optimal = default.clone();
        optimal.placement = Placement::Optimal;
        report("optimal placement", &positions, &faces, &optimal);
        let mut no_flips = default.clone();
        no_flips.delaunay_flips = false;
        report("no final flips", &positions, &faces, &no_flips);
        let mut plain = default.clone();
        plain.quality_weight = 0.0;
        plain.delaunay_flips = false;
        plain.max_angle_degrees = 180.0;
        plain.min_angle_degrees = 0.0;
        report("plain QEM (no quality, no flips)", &positions, &faces, &plain);
    }
    joint(target);
}

/// Joint decimation of 100 posed copies of the noisy blob: worst shape's numbers.
fn joint(target: usize) {
    let (template, faces) = common::noisy_blob(26, 0.2, 7);
    let shapes: Vec<Vec<[f64; 3]>> = (0..100).map(|i| common::posed(&template, i)).collect();
    let views: Vec<&[[f64; 3]]> = shapes.iter().map(Vec::as_slice).collect();
    let worst = |f: &dyn Fn(usize) -> f64| (0..shapes.len()).map(f).fold(0.0, f64::max);
    let input_angle = worst(&|s| max_corner_angle_degrees(&shapes[s], &faces));
    println!(
        "\n== joint: 100 posed shapes of the noisy blob; worst input max angle {input_angle:.2}°"
    );
    let start = Instant::now();
    let out = decimate_collection(&views, &faces, &DecimateOptions::vertices(target))
        .expect("decimation succeeds");
    let seconds = start.elapsed().as_secs_f64();
    let hausdorff = worst(&|s| {
        hausdorff_distance(&shapes[s], &faces, &out.positions[s], &out.faces, SAMPLES_PER_FACE)
            / bounding_box_diagonal(&shapes[s])
    });
    let mean_non_delaunay = (0..shapes.len())
        .map(|s| non_delaunay_edge_fraction(&out.positions[s], &out.faces))
        .sum::<f64>()
        / shapes.len() as f64;
    println!(
        "{:<34} V={:>5} F={:>5} | worst shape: Hausdorff {:.4} % of diag | max angle {:6.2}° | \
         non-Delaunay {:5.2} % (mean over shapes {:.2} %) | flips {} | relax {} | {:.2} s (one run)",
        "default (subset, quality, flips)",
        out.kept_vertices.len(),
        out.faces.len(),
        100.0 * hausdorff,
        worst(&|s| max_corner_angle_degrees(&out.positions[s], &out.faces)),
        100.0 * worst(&|s| non_delaunay_edge_fraction(&out.positions[s], &out.faces)),
        100.0 * mean_non_delaunay,
        out.num_flips,
        out.num_relaxations,
        seconds
    );
}
