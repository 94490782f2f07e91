//! Preparing a collection, end to end through `limp::data::prepare`: read the meshes, check the
//! shared connectivity, decimate the whole collection with one collapse sequence, measure it
//! (angles, slivers, sampled Hausdorff distance, pose and style change), write the dataset, and
//! fill its cache with the all-pairs heat-geodesic targets — what `limp prepare --from DIR
//! --layout faust` costs.
//!
//! The collection is FAUST-like in its names (`tr_reg_XXX.ply`: subject = id / 10, pose = id %
//! 10) and made of procedural creatures: 2 subjects × 4 poses on a 2 000-vertex template,
//! decimated to 500 vertices. Two cases: with the targets (cache emptied before every
//! iteration, so they are computed) and without (`targets: false`), whose difference is the
//! targets' share.

use criterion::{Criterion, criterion_group, criterion_main};
use limp::data::prepare::{Layout, PrepareOptions, prepare};
use limp::data::{ProceduralFamily, ProceduralOptions, TemplateOptions, write_shape};
use std::time::Duration;

fn collection(dir: &std::path::Path) {
    let family = ProceduralFamily::new(&TemplateOptions {
        target_vertices: 2000,
        ..TemplateOptions::default()
    })
    .expect("the procedural template");
    let options = ProceduralOptions::default();
    for subject in 0..2 {
        for pose in 0..4 {
            let mesh = family.shape(&options.style(subject), &options.pose(pose)).unwrap();
            let id = 10 * subject + pose;
            write_shape(&dir.join(format!("tr_reg_{id:03}.ply")), &mesh).unwrap();
        }
    }
}

fn bench(c: &mut Criterion) {
    let scratch = tempfile::tempdir().unwrap();
    let raw = scratch.path().join("raw");
    std::fs::create_dir(&raw).unwrap();
    collection(&raw);
    let mut group = c.benchmark_group("prepare");
    group.sample_size(10).measurement_time(Duration::from_secs(20));
    for targets in [true, false] {
        let name = if targets {
            "8 shapes, 2000 → 500 v, with targets"
        } else {
            "8 shapes, 2000 → 500 v"
        };
        let options =
            PrepareOptions { vertices: 500, targets, ..PrepareOptions::new(Layout::Faust) };
        let out = scratch.path().join(if targets { "with" } else { "without" });
        group.bench_function(name, |b| {
            b.iter(|| {
                // A fresh output each time: a kept cache would turn the targets into reads.
                let _ = std::fs::remove_dir_all(&out);
                prepare(&raw, &out, &options).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
