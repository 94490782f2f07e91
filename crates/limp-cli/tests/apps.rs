//! Runs the built `limp` binary's application subcommands (encode, decode, interpolate,
//! transfer, sample, complete) on a run trained for a few steps by `limp train` on a tiny
//! procedural dataset: every subcommand writes its meshes and PNG, the files read back, and the
//! printed numbers are there. (The quality of the results is tested in `limp-apps`.)

use std::path::{Path, PathBuf};

mod common;
use common::{limp_ok, scratch, stderr, stdout, text};

use limp_data::{ProceduralOptions, TemplateOptions};
use limp_mesh::{TriMesh, read_mesh, read_ply_with_colors};
use limp_train::TrainConfig;
use limp_train::schedule::{Phase, PhaseWeights, Schedule, TermWeights};

fn is_png(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|bytes| bytes.starts_with(b"\x89PNG"))
}

/// A dataset (2 styles × 2 poses, 800 vertices) and a run trained on it for 20 steps.
fn trained_run(root: &Path) -> (PathBuf, PathBuf) {
    let data = root.join("data");
    let options = ProceduralOptions {
        num_styles: 2,
        num_poses: 2,
        test_poses: 0,
        template: TemplateOptions { target_vertices: 800, ..Default::default() },
        ..Default::default()
    };
    limp_data::write_procedural_dataset(&data, &options).unwrap();
    let weights =
        PhaseWeights { kl: 1e-5, terms: TermWeights { reconstruction: 1.0, ..TermWeights::ZERO } };
    let mut config = TrainConfig { seed: 1, up_axis: Some(2), ..TrainConfig::default() };
    config.batch.shapes = 4;
    config.optimizer.learning_rate = 1e-2;
    config.schedule.custom = Some(Schedule {
        phases: vec![Phase { name: "reconstruction".into(), steps: 20, weights }],
        interp_scale: 0.1,
        disent_scale: 1.0,
    });
    let config_path = root.join("train.toml");
    std::fs::write(&config_path, config.to_toml()).unwrap();
    let run = root.join("run");
    limp_ok(&["train", "--config", text(&config_path), "--data", text(&data), "--out", text(&run)]);
    (data, run)
}

#[test]
fn every_application_subcommand_writes_meshes_and_a_preview() {
    let root = scratch("apps");
    let (data, run) = trained_run(&root);
    let out = |name: &str| root.join(name);

    // === encode → codes.json / codes.npy, reconstructions; decode reads them back.
    let printed = stdout(&limp_ok(&[
        "encode",
        text(&run),
        "style000_pose000",
        "style001_pose001",
        "-o",
        text(&out("encode")),
    ]));
    assert!(printed.contains("reconstruction error"), "{printed}");
    assert!(is_png(&out("encode").join("encode.png")));
    let reconstruction =
        read_mesh(out("encode").join("style000_pose000_reconstruction.ply")).unwrap();
    assert_eq!(
        reconstruction.num_vertices(),
        read_mesh(data.join("style000_pose000.ply")).unwrap().num_vertices()
    );
    for codes in ["codes.json", "codes.npy"] {
        let dir = out(&format!("decode-{codes}"));
        limp_ok(&[
            "decode",
            text(&run),
            text(&out("encode").join(codes)),
            "--format",
            "obj",
            "-o",
            text(&dir),
        ]);
        assert!(is_png(&dir.join("decode.png")));
        let names = if codes.ends_with("json") {
            ["style000_pose000", "style001_pose001"]
        } else {
            ["code0", "code1"]
        };
        for name in names {
            assert!(read_mesh(dir.join(format!("{name}.obj"))).is_ok(), "{codes}: {name}.obj");
        }
    }

    // === interpolate: coloured PLYs and the interpolation error.
    let printed = stdout(&limp_ok(&[
        "interpolate",
        text(&run),
        "style000_pose000",
        text(&data.join("style001_pose001.ply")),
        "--steps",
        "3",
        "-o",
        text(&out("interpolate")),
    ]));
    assert!(printed.contains("interpolation error"), "{printed}");
    let middle = read_ply_with_colors(out("interpolate").join("step01_alpha0.500.ply")).unwrap();
    assert!(middle.colors.is_some(), "the distortion is drawn as vertex colours");
    assert!(is_png(&out("interpolate").join("interpolate.png")));

    // === transfer with a grid.
    limp_ok(&[
        "transfer",
        text(&run),
        "--style",
        "style000_pose000",
        "--pose",
        "style001_pose001",
        "--steps",
        "3",
        "--grid",
        "style000_pose000",
        "style001_pose000",
        "style000_pose001",
        "style001_pose001",
        "--grid-size",
        "2",
        "-o",
        text(&out("transfer")),
    ]);
    for file in
        ["transfer.ply", "pose_interpolation02.ply", "style_interpolation00.ply", "grid_r1_c1.ply"]
    {
        assert!(read_mesh(out("transfer").join(file)).is_ok(), "{file}");
    }
    assert!(
        is_png(&out("transfer").join("transfer.png")) && is_png(&out("transfer").join("grid.png"))
    );

    // === sample.
    let printed = stdout(&limp_ok(&[
        "sample",
        text(&run),
        "--count",
        "3",
        "--sigma",
        "3",
        "--seed",
        "4",
        "-o",
        text(&out("sample")),
    ]));
    assert!(printed.contains("3 samples at sigma = 3"), "{printed}");
    assert!(read_mesh(out("sample").join("sample02.ply")).is_ok());
    assert!(is_png(&out("sample").join("sample.png")));

    // === complete: half of a dataset shape (its faces kept), moved.
    let shape = read_mesh(data.join("style001_pose000.ply")).unwrap();
    let cx = shape.positions.iter().map(|p| p[0]).sum::<f64>() / shape.num_vertices() as f64;
    let mut index = vec![u32::MAX; shape.num_vertices()];
    let mut kept = Vec::new();
    for (v, p) in shape.positions.iter().enumerate() {
        if p[0] > cx {
            index[v] = kept.len() as u32;
            kept.push([p[1] + 0.5, -p[0], p[2] - 0.25]);
        }
    }
    let faces: Vec<[u32; 3]> = shape
        .faces
        .iter()
        .filter(|f| f.iter().all(|&v| index[v as usize] != u32::MAX))
        .map(|f| f.map(|v| index[v as usize]))
        .collect();
    let partial = root.join("partial.obj");
    limp_mesh::write_mesh(&partial, &TriMesh::new(kept, faces)).unwrap();
    let printed = stdout(&limp_ok(&[
        "complete",
        text(&run),
        text(&partial),
        "--iterations",
        "10",
        "-o",
        text(&out("complete")),
    ]));
    assert!(
        printed.contains("asymmetric Chamfer distance") && printed.contains("best:"),
        "{printed}"
    );
    let completion = read_ply_with_colors(out("complete").join("completion.ply")).unwrap();
    assert!(completion.colors.is_some());
    assert!(read_mesh(out("complete").join("partial_aligned.ply")).is_ok());
    assert!(is_png(&out("complete").join("complete.png")));

    // === A shape name the dataset does not have is reported by name.
    let failed = common::limp(&["encode", text(&run), "no_such_shape", "-o", text(&out("bad"))]);
    assert!(!failed.status.success());
    assert!(stderr(&failed).contains("no_such_shape"));
    let _ = std::fs::remove_dir_all(&root);
}

/// `limp eval` on the same kind of run: the report, its definitions and the figures.
#[test]
fn eval_writes_the_report_with_definitions_and_the_figures() {
    let root = scratch("eval");
    let (_, run) = trained_run(&root);
    let out = root.join("eval");
    let printed = stdout(&limp_ok(&["eval", "--run", text(&run), "--out", text(&out)]));
    for definition in [
        limp_eval::report::INTERPOLATION_DEFINITION,
        limp_eval::report::DISENTANGLEMENT_DEFINITION,
        limp_eval::report::RECONSTRUCTION_DEFINITION,
        limp_eval::report::DISTORTION_DEFINITION,
        limp_eval::report::FRAME_DEFINITION,
    ] {
        assert!(printed.contains(definition), "{printed}");
    }
    let markdown = std::fs::read_to_string(out.join("eval.md")).unwrap();
    assert!(printed.contains(&markdown));

    // 2 styles × 2 poses: 6 pairs × 3 α, and 4 swaps that have a ground truth.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let report = &json["report"];
    let samples = report["interpolation"].as_array().unwrap();
    assert_eq!(samples.len(), 18);
    let mean = samples.iter().map(|s| s["error"].as_f64().unwrap()).sum::<f64>() / 18.0;
    assert!((report["interpolation_error"].as_f64().unwrap() - mean).abs() < 1e-12);
    assert_eq!(report["disentanglement"].as_array().unwrap().len(), 4);
    assert_eq!(report["reconstruction"].as_array().unwrap().len(), 4);
    assert_eq!(report["failed_decodings"].as_u64(), Some(0));

    // Figures: PNGs, and one coloured PLY per decoding of each interpolation strip.
    for png in ["data.png", "style-pose-grid.png", "loss-curves.png"] {
        assert!(is_png(&out.join(png)), "{png}");
    }
    let strips: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.is_dir() && p.file_name().unwrap().to_string_lossy().starts_with("interpolation-")
        })
        .collect();
    assert_eq!(strips.len(), 2, "a same-style and a different-style pair");
    for strip in &strips {
        assert!(is_png(&strip.with_extension("png")));
        let frame = read_ply_with_colors(strip.join("frame-03.ply")).unwrap();
        assert_eq!(frame.colors.map(|c| c.len()), Some(frame.mesh.num_vertices()));
    }

    // Without figures nothing but the report; a missing run is named.
    let bare = root.join("bare");
    limp_ok(&["eval", "--run", text(&run), "--out", text(&bare), "--no-figures"]);
    assert!(bare.join("metrics.json").exists() && !bare.join("data.png").exists());
    let missing = common::limp(&["eval", "--run", text(&root.join("nope"))]);
    assert!(!missing.status.success());
    assert!(stderr(&missing).contains("nope"));
    let _ = std::fs::remove_dir_all(&root);
}
