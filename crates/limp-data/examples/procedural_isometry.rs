//! Measures the procedural family: template size and triangle quality, and how much geodesic
//! distances change between poses of one style (small) and between styles in one pose (large).
//!
//! `cargo run --release -p limp-data --example procedural_isometry -- [target_vertices] [styles] [poses] [style_low] [style_high] [oversampling]`
//!
//! An `oversampling` above 1 extracts that many times the vertices and decimates with
//! `limp-decimate` (`TemplateOptions::decimation_oversampling`); the default is no decimation.
//!
//! Geodesic distances from 128 spread sources, two ways: the heat method (`heat-geodesics`,
//! robust, t = h²) and shortest paths along mesh edges (Dijkstra, a proxy). The change between
//! two shapes is `Σ|a − b| / Σ a` over all (source, vertex) pairs.

use heat_geodesics::{HeatOptions, Sources, geodesic_distances};
use limp_data::{
    ProceduralFamily, ProceduralOptions, TemplateOptions, edge_graph_distances,
    mean_relative_change,
};

fn summary(values: &[f64]) -> String {
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    let max = values.iter().copied().fold(0.0, f64::max);
    format!(
        "mean {:.2} %, min {:.2} %, max {:.2} % over {} pairs",
        100.0 * mean,
        100.0 * min,
        100.0 * max,
        values.len()
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arguments: Vec<f64> =
        std::env::args().skip(1).map(|a| a.parse()).collect::<Result<_, _>>()?;
    let defaults = ProceduralOptions::default();
    let target_vertices = arguments.first().map_or(2000, |&a| a as usize);
    let num_styles = arguments.get(1).map_or(4, |&a| a as usize);
    let num_poses = arguments.get(2).map_or(4, |&a| a as usize);
    let options = ProceduralOptions {
        template: TemplateOptions {
            target_vertices,
            decimation_oversampling: arguments.get(5).copied().unwrap_or(1.0),
            ..TemplateOptions::default()
        },
        style_low: arguments.get(3).copied().unwrap_or(defaults.style_low),
        style_high: arguments.get(4).copied().unwrap_or(defaults.style_high),
        ..defaults
    };
    let start = std::time::Instant::now();
    let family = ProceduralFamily::new(&options.template)?;
    println!("template built in {:.2} s: {:?}", start.elapsed().as_secs_f64(), family.stats());

    let n = family.template().num_vertices();
    let sources: Vec<u32> = (0..128).map(|i| (i * n / 128) as u32).collect();
    for method in ["heat method", "edge-graph Dijkstra"] {
        let mut table = vec![vec![Vec::new(); num_poses]; num_styles];
        for s in 0..num_styles {
            for p in 0..num_poses {
                let mesh = family.shape(&options.style(s), &options.pose(p))?;
                table[s][p] = if method == "heat method" {
                    let sources = Sources::Vertices(sources.clone());
                    geodesic_distances(
                        &mesh.positions,
                        &mesh.faces,
                        &sources,
                        &HeatOptions::default(),
                    )?
                    .values
                } else {
                    edge_graph_distances(&mesh.positions, &mesh.faces, &sources)
                };
            }
        }
        let (mut same_style, mut same_pose) = (Vec::new(), Vec::new());
        for s in 0..num_styles {
            for p in 0..num_poses {
                for q in p + 1..num_poses {
                    same_style.push(mean_relative_change(&table[s][p], &table[s][q]));
                }
                for t in s + 1..num_styles {
                    same_pose.push(mean_relative_change(&table[s][p], &table[t][p]));
                }
            }
        }
        println!("{method}: same style, two poses: {}", summary(&same_style));
        println!("{method}: two styles, same pose: {}", summary(&same_pose));
    }
    Ok(())
}
