//! How hard a collection is: the pose and style change of its points (`limp_data::variation`)
//! and of its geodesic distances, and, for the procedural family, its worst triangles.
//!
//! `cargo run --release -p limp-data --example procedural_variation -- [amplitude] [styles] [poses] [vertices]`
//! measures the procedural family (defaults: 1, 4, 5, 1 000: what `limp prepare --procedural`
//! writes); `-- DATASET_DIR` measures a prepared dataset (its geodesic targets come from, or
//! go into, its cache).
//!
//! Geodesic change between two shapes: `Σ|a − b| / Σ a` over the rows of 64 spread sources
//! (the heat method, robust, t = h²; all rows for a dataset's cached targets).

use heat_geodesics::{HeatOptions, Sources, geodesic_distances};
use limp_data::variation::{label_pairs, variation};
use limp_data::{
    Dataset, LoadOptions, ProceduralFamily, ProceduralOptions, TemplateOptions,
    mean_relative_change,
};
use limp_decimate::metrics::sliver_faces;

/// Mean geodesic change over same-style pairs and over same-pose pairs.
fn geodesic_changes(rows: &[Vec<f64>], styles: &[&str], poses: &[&str]) {
    let pairs = label_pairs(styles, poses);
    let mean = |pairs: &[(usize, usize)]| {
        let total: f64 = pairs.iter().map(|&(k, l)| mean_relative_change(&rows[k], &rows[l])).sum();
        100.0 * total / pairs.len().max(1) as f64
    };
    println!("geodesic change: pose {:.2} %, style {:.2} %", mean(&pairs.pose), mean(&pairs.style));
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    if let Some(dir) = std::env::args().nth(1).filter(|a| std::path::Path::new(a).is_dir()) {
        let data = Dataset::load(&dir, &LoadOptions::default())?;
        println!("{dir}: {} shapes of {} vertices", data.len(), data.num_vertices());
        println!("{}", data.variation());
        let (targets, _) = data.targets(&(0..data.len()).collect::<Vec<_>>())?;
        let rows: Vec<Vec<f64>> = targets
            .iter()
            .map(|t| (0..t.values.len()).map(|i| t.values.get(i)).collect())
            .collect();
        let styles: Vec<&str> = data.manifest.shapes.iter().map(|s| s.style.as_str()).collect();
        let poses: Vec<&str> = data.manifest.shapes.iter().map(|s| s.pose.as_str()).collect();
        geodesic_changes(&rows, &styles, &poses);
        return Ok(());
    }
    let a: Vec<f64> = std::env::args().skip(1).map(|a| a.parse()).collect::<Result<_, _>>()?;
    let options = ProceduralOptions {
        pose_amplitude: a.first().copied().unwrap_or(1.0),
        template: TemplateOptions {
            target_vertices: a.get(3).map_or(1000, |&v| v as usize),
            ..TemplateOptions::default()
        },
        ..ProceduralOptions::default()
    };
    let (num_styles, num_poses) =
        (a.get(1).map_or(4, |&v| v as usize), a.get(2).map_or(5, |&v| v as usize));
    let family = ProceduralFamily::new(&options.template)?;
    println!("template: {:?}", family.stats());
    let (mut meshes, mut styles, mut poses) = (Vec::new(), Vec::new(), Vec::new());
    for s in 0..num_styles {
        for p in 0..num_poses {
            meshes.push(family.shape(&options.style(s), &options.pose(p))?);
            styles.push(s.to_string());
            poses.push(p.to_string());
        }
    }
    let views: Vec<&[[f64; 3]]> = meshes.iter().map(|m| m.positions()).collect();
    let styles: Vec<&str> = styles.iter().map(String::as_str).collect();
    let poses: Vec<&str> = poses.iter().map(String::as_str).collect();
    println!("{}", variation(&views, &styles, &poses));
    let n = family.template().num_vertices();
    let sources = Sources::Vertices((0..64).map(|i| (i * n / 64) as u32).collect());
    let rows = meshes
        .iter()
        .map(|m| {
            Ok(geodesic_distances(m.positions(), m.faces(), &sources, &HeatOptions::default())?
                .values)
        })
        .collect::<Result<Vec<_>, Box<dyn std::error::Error>>>()?;
    geodesic_changes(&rows, &styles, &poses);
    let mut worst = 0;
    for (k, mesh) in meshes.iter().enumerate() {
        let thin = sliver_faces(mesh.positions(), mesh.faces(), 10.0, 165.0).len();
        let slivers = sliver_faces(mesh.positions(), mesh.faces(), 5.0, 150.0).len();
        if thin + slivers > 0 {
            println!(
                "style {} pose {}: {thin} faces with an angle below 10° or above 165°, {slivers} below 5° or above 150°",
                styles[k], poses[k]
            );
        }
        worst = worst.max(thin);
    }
    println!(
        "shapes with an angle below 10° or above 165°: {}",
        if worst == 0 { "none" } else { "see above" }
    );
    Ok(())
}
