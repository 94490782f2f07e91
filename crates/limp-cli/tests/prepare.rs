//! Runs the built `limp` binary: `limp prepare --from DIR --layout ...` on small FAUST-like,
//! TOSCA-like and labelled collections of procedural creatures (one template, so one
//! connectivity), and the messages it gives on bad input.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod common;
use common::{limp, scratch, stderr, stdout, text};

use limp_data::{
    DatasetManifest, ProceduralFamily, ProceduralOptions, ShapeEntry, Split, TemplateOptions,
    write_shape,
};
use limp_mesh::{TriMesh, read_mesh};

/// A procedural family on a small template (about 800 vertices: big enough to decimate, small
/// enough that every test stays quick).
fn family() -> ProceduralFamily {
    ProceduralFamily::new(&TemplateOptions { target_vertices: 800, ..TemplateOptions::default() })
        .unwrap()
}

/// Creature `(style, pose)` of the default procedural options.
fn creature(family: &ProceduralFamily, style: usize, pose: usize) -> TriMesh {
    let options = ProceduralOptions::default();
    family.shape(&options.style(style), &options.pose(pose)).unwrap()
}

/// Writes `tr_reg_XXX.ply` for each id: subject id / 10 is the style, id % 10 the pose.
fn write_faust_like(dir: &Path, ids: &[u32]) -> BTreeMap<u32, TriMesh> {
    let family = family();
    ids.iter()
        .map(|&id| {
            let mesh = creature(&family, (id / 10) as usize, (id % 10) as usize);
            write_shape(&dir.join(format!("tr_reg_{id:03}.ply")), &mesh).unwrap();
            (id, mesh)
        })
        .collect()
}

/// Every file of `dir` (recursively) with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(snapshot(&path));
        } else {
            files.insert(path.clone(), std::fs::read(&path).unwrap());
        }
    }
    files
}

fn kept_vertices(data: &Path) -> Vec<u32> {
    std::fs::read_to_string(data.join("kept_vertices.txt"))
        .unwrap()
        .lines()
        .map(|line| line.parse().unwrap())
        .collect()
}

/// The summary line that starts with `label`.
fn summary_line<'a>(stdout: &'a str, label: &str) -> &'a str {
    stdout
        .lines()
        .find(|line| line.starts_with(label))
        .unwrap_or_else(|| panic!("no `{label}` line in\n{stdout}"))
}

#[test]
fn faust_layout_decimates_jointly_keeps_labels_and_fills_the_training_cache() {
    let dir = scratch("faust");
    let (raw, data) = (dir.join("raw"), dir.join("data"));
    std::fs::create_dir_all(&raw).unwrap();
    let ids = [0, 1, 2, 10, 11, 15, 80, 81, 83, 90, 92, 99];
    let inputs = write_faust_like(&raw, &ids);
    std::fs::write(raw.join("readme.txt"), "not a mesh").unwrap();
    let before = snapshot(&raw);
    let input_vertices = inputs[&0].num_vertices();
    let target = 300;
    assert!(input_vertices > 2 * target, "the template has {input_vertices} vertices");

    let args = [
        "prepare",
        "--from",
        text(&raw),
        "--layout",
        "faust",
        "--vertices",
        "300",
        "--out",
        text(&data),
    ];
    let run = limp(&args);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(snapshot(&raw), before, "the input directory changed");

    // Labels and split follow the FAUST rules: subject = id / 10, pose = id % 10, test from 80.
    let manifest = DatasetManifest::read(&data).unwrap();
    let found: Vec<(PathBuf, String, String, Split)> = manifest
        .shapes
        .iter()
        .map(|s| (s.file.clone(), s.style.clone(), s.pose.clone(), s.split))
        .collect();
    let expected: Vec<(PathBuf, String, String, Split)> = ids
        .iter()
        .map(|id| {
            let split = if *id < 80 { Split::Train } else { Split::Test };
            (
                format!("tr_reg_{id:03}.ply").into(),
                (id / 10).to_string(),
                (id % 10).to_string(),
                split,
            )
        })
        .collect();
    assert_eq!(found, expected);
    // FAUST is y-up, and the dataset says so.
    assert_eq!(manifest.up_axis, Some(1));
    assert_eq!(manifest.layout.as_deref(), Some("faust"));

    // Exactly `target` vertices, one face list, and each output vertex is its input vertex.
    let kept = kept_vertices(&data);
    assert_eq!(kept.len(), target);
    assert!(kept.windows(2).all(|w| w[0] < w[1]), "kept vertices are not increasing");
    assert!((*kept.last().unwrap() as usize) < input_vertices);
    let first = read_mesh(data.join("tr_reg_000.ply")).unwrap();
    for (id, input) in &inputs {
        let mesh = read_mesh(data.join(format!("tr_reg_{id:03}.ply"))).unwrap();
        assert_eq!(mesh.num_vertices(), target, "tr_reg_{id:03}");
        assert_eq!(mesh.faces, first.faces, "tr_reg_{id:03} has other faces");
        mesh.validate().unwrap();
        for (output, &vertex) in kept.iter().enumerate() {
            assert_eq!(mesh.positions[output], input.positions[vertex as usize], "tr_reg_{id:03}");
        }
    }

    // Training's loader finds every target matrix in the cache.
    for split in [Split::Train, Split::Test] {
        let (set, report) = limp_train::load_training_set(&data, split).unwrap();
        assert_eq!((report.cached, report.computed), (6, 0), "{split:?}");
        assert_eq!(set.shapes.len(), 6);
        assert_eq!(set.shapes[0].geodesic.len(), target * target);
    }

    // The summary names the counts before and after.
    let out = stdout(&run);
    assert!(summary_line(&out, "shapes (train / test)").contains("6 / 6"), "{out}");
    let vertices = summary_line(&out, "vertices");
    assert!(vertices.contains(&input_vertices.to_string()) && vertices.contains("300"), "{out}");
    let faces = summary_line(&out, "faces");
    assert!(faces.contains(&inputs[&0].num_faces().to_string()), "{out}");
    assert!(faces.contains(&first.num_faces().to_string()), "{out}");
    assert!(out.contains("Hausdorff") && out.contains("12 computed, 0 already cached"), "{out}");
    let slivers = "slivers (an angle below 5° or above 150° on some shape): ";
    assert!(out.lines().any(|l| l.starts_with(slivers) && l.ends_with(" remain")), "{out}");
    assert!(summary_line(&out, "sliver faces").split_whitespace().count() == 4, "{out}");

    // The pose and style change of the output, printed and recorded in prepare.json: 4
    // subjects with 3 poses each (12 pairs of one style), poses shared by 2–4 subjects (10 pairs).
    assert!(out.contains("12 pairs of one style in two poses"), "{out}");
    assert!(out.contains("10 pairs of one pose in two styles"), "{out}");
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data.join("prepare.json")).unwrap()).unwrap();
    let dataset = limp_data::Dataset::load(&data, &limp_data::LoadOptions::default()).unwrap();
    let expected = dataset.variation();
    let recorded = &record["variation"]["pose"];
    assert_eq!(recorded["pairs"], 12);
    // The record is measured before writing; the files may round the positions to f32.
    let (recorded_mean, expected_mean) =
        (recorded["mean_percent"].as_f64().unwrap(), expected.pose.unwrap().mean_percent);
    assert!((recorded_mean - expected_mean).abs() < 1e-4 * expected_mean, "{recorded_mean}");
    assert_eq!(record["variation"]["style"]["pairs"], 10);

    // Preparing again replaces the previous dataset and reuses its cache.
    let again = limp(&args);
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(stdout(&again).contains("0 computed, 12 already cached"), "{}", stdout(&again));
    assert_eq!(kept_vertices(&data), kept);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn generic_layout_takes_labels_and_split_from_the_labels_file() {
    let dir = scratch("generic");
    let (raw, data) = (dir.join("raw"), dir.join("data"));
    std::fs::create_dir_all(&raw).unwrap();
    let family = family();
    let names = [("walk.obj", 0, 0), ("run.off", 0, 1), ("sit.ply", 1, 0), ("jump.ply", 1, 1)];
    for (name, style, pose) in names {
        write_shape(&raw.join(name), &creature(&family, style, pose)).unwrap();
    }
    let labels = dir.join("labels.txt");
    std::fs::write(
        &labels,
        "# file style pose split\nsit.ply bob sitting\nwalk.obj alice walking train\n\
         jump.ply, bob, jumping, test\nrun.off alice running test\n",
    )
    .unwrap();
    let run = limp(&[
        "prepare",
        "--from",
        text(&raw),
        "--layout",
        "generic",
        "--labels",
        text(&labels),
        "--vertices",
        "250",
        "--format",
        "off",
        "--no-targets",
        "--out",
        text(&data),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let manifest = DatasetManifest::read(&data).unwrap();
    assert_eq!(manifest.name, "raw");
    assert_eq!(manifest.up_axis, None, "a generic layout does not know its up axis");
    let found: Vec<(String, String, String, Split)> = manifest
        .shapes
        .iter()
        .map(|s| (s.file.display().to_string(), s.style.clone(), s.pose.clone(), s.split))
        .collect();
    let row = |file: &str, style: &str, pose: &str, split| {
        (file.to_string(), style.to_string(), pose.to_string(), split)
    };
    assert_eq!(
        found,
        vec![
            row("sit.off", "bob", "sitting", Split::Train),
            row("walk.off", "alice", "walking", Split::Train),
            row("jump.off", "bob", "jumping", Split::Test),
            row("run.off", "alice", "running", Split::Test),
        ]
    );
    for shape in &manifest.shapes {
        assert_eq!(read_mesh(data.join(&shape.file)).unwrap().num_vertices(), 250);
    }
    // --no-targets left the cache empty: the loader computes both training matrices.
    assert!(stdout(&run).contains("skipped (--no-targets)"), "{}", stdout(&run));
    let (_, report) = limp_train::load_training_set(&data, Split::Train).unwrap();
    assert_eq!((report.cached, report.computed), (0, 2));

    // Without --labels the generic layout explains what it needs.
    let run = limp(&[
        "prepare",
        "--from",
        text(&raw),
        "--layout",
        "generic",
        "--out",
        text(&dir.join("other")),
    ]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("--labels FILE"), "{}", stderr(&run));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn tosca_split_option_and_copying_when_the_target_is_not_below_the_input() {
    let dir = scratch("tosca");
    let (raw, data) = (dir.join("raw"), dir.join("data"));
    std::fs::create_dir_all(&raw).unwrap();
    let family = family();
    let mut inputs = BTreeMap::new();
    for (class, style) in [("cat", 0), ("dog", 1)] {
        for index in 0..3 {
            let mesh = creature(&family, style, index);
            write_shape(&raw.join(format!("{class}{index}.ply")), &mesh).unwrap();
            inputs.insert(format!("{class}{index}"), mesh);
        }
    }
    let input_vertices = inputs["cat0"].num_vertices();
    let run = limp(&[
        "prepare",
        "--from",
        text(&raw),
        "--layout",
        "tosca",
        "--test-every",
        "2",
        "--vertices",
        "100000",
        "--no-targets",
        "--up-axis",
        "2",
        "--out",
        text(&data),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(stdout(&run).contains("copied without decimating"), "{}", stdout(&run));
    let copied = format!("has {input_vertices} vertices, at or below --vertices 100000");
    assert!(stdout(&run).contains(&copied), "{}", stdout(&run));
    let manifest = DatasetManifest::read(&data).unwrap();
    assert_eq!(manifest.up_axis, Some(2), "--up-axis is written to dataset.toml");
    for shape in &manifest.shapes {
        let index: u32 = shape.pose.parse().unwrap();
        let expected = if index % 2 == 1 { Split::Test } else { Split::Train };
        assert_eq!(shape.split, expected, "{}", shape.file.display());
        assert!(shape.file.display().to_string().starts_with(&shape.style));
        let mesh = read_mesh(data.join(&shape.file)).unwrap();
        assert_eq!(mesh, inputs[&shape.name()], "{} was not copied as it is", shape.name());
    }
    let kept = kept_vertices(&data);
    assert_eq!(kept, (0..input_vertices as u32).collect::<Vec<_>>());

    // FAUST has a fixed split: a split option is refused with the reason.
    let run = limp(&[
        "prepare",
        "--from",
        text(&raw),
        "--layout",
        "faust",
        "--test-every",
        "2",
        "--out",
        text(&dir.join("other")),
    ]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("fixed split"), "{}", stderr(&run));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn mismatched_connectivity_and_unreadable_meshes_are_named() {
    let dir = scratch("mismatch");
    let (raw, data) = (dir.join("raw"), dir.join("data"));
    std::fs::create_dir_all(&raw).unwrap();
    let inputs = write_faust_like(&raw, &[0, 1, 2, 3]);
    // Same vertices and faces, but the first two faces swapped: not the same connectivity list.
    let mut swapped = inputs[&2].clone();
    swapped.faces.swap(0, 1);
    write_shape(&raw.join("tr_reg_002.ply"), &swapped).unwrap();
    let args = [
        "prepare",
        "--from",
        text(&raw),
        "--layout",
        "faust",
        "--vertices",
        "200",
        "--out",
        text(&data),
    ];
    let run = limp(&args);
    assert!(!run.status.success());
    let message = stderr(&run);
    assert!(message.contains("tr_reg_002.ply: face 0 is"), "{message}");
    assert!(message.contains("tr_reg_000.ply"), "{message}");
    assert!(!data.exists(), "a failed prepare wrote {}", data.display());

    // Another vertex count.
    write_shape(&raw.join("tr_reg_002.ply"), &inputs[&2]).unwrap();
    let larger = ProceduralFamily::new(&TemplateOptions {
        target_vertices: 1000,
        ..TemplateOptions::default()
    })
    .unwrap();
    let other = creature(&larger, 0, 3);
    write_shape(&raw.join("tr_reg_003.ply"), &other).unwrap();
    let run = limp(&args);
    assert!(!run.status.success());
    let message = stderr(&run);
    let expected = format!("tr_reg_003.ply: {} vertices, but", other.num_vertices());
    assert!(message.contains(&expected), "{message}");
    assert!(message.contains(&format!("has {}", inputs[&0].num_vertices())), "{message}");

    // A mesh that does not parse: the message names the file and the line.
    std::fs::remove_file(raw.join("tr_reg_003.ply")).unwrap();
    std::fs::write(raw.join("tr_reg_003.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n").unwrap();
    let run = limp(&args);
    assert!(!run.status.success());
    let message = stderr(&run);
    assert!(message.contains("tr_reg_003.obj") && message.contains("line 3"), "{message}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_non_empty_output_that_is_no_dataset_needs_force() {
    let dir = scratch("force");
    let (raw, data) = (dir.join("raw"), dir.join("data"));
    std::fs::create_dir_all(&raw).unwrap();
    std::fs::create_dir_all(&data).unwrap();
    write_faust_like(&raw, &[0, 1, 80]);
    std::fs::write(data.join("notes.txt"), "keep me").unwrap();
    let mut args = vec![
        "prepare",
        "--from",
        text(&raw),
        "--layout",
        "faust",
        "--vertices",
        "200",
        "--no-targets",
        "--out",
        text(&data),
    ];
    let run = limp(&args);
    assert!(!run.status.success());
    let message = stderr(&run);
    assert!(message.contains("holds no dataset") && message.contains("--force"), "{message}");
    assert!(!data.join("dataset.toml").exists());

    args.push("--force");
    let run = limp(&args);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(std::fs::read_to_string(data.join("notes.txt")).unwrap(), "keep me");
    assert_eq!(DatasetManifest::read(&data).unwrap().shapes.len(), 3);

    // A dataset that `limp prepare --from` did not write is not replaced without --force.
    let handmade = dir.join("handmade");
    std::fs::create_dir_all(&handmade).unwrap();
    write_shape(&handmade.join("mine.off"), &limp_mesh::generators::octahedron()).unwrap();
    let entry = ShapeEntry {
        file: "mine.off".into(),
        style: "0".into(),
        pose: "0".into(),
        split: Split::Train,
    };
    DatasetManifest::new("handmade", vec![entry]).write(&handmade).unwrap();
    let mut args = args.clone();
    let position = args.iter().position(|a| *a == text(&data)).unwrap();
    args[position] = text(&handmade);
    args.pop();
    let run = limp(&args);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("did not write"), "{}", stderr(&run));
    assert_eq!(DatasetManifest::read(&handmade).unwrap().name, "handmade");
    args.push("--force");
    let run = limp(&args);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(handmade.join("mine.off").is_file(), "--force removed a file it did not write");

    // Writing into the input directory is refused, even with --force.
    let run = limp(&[
        "prepare",
        "--from",
        text(&raw),
        "--layout",
        "faust",
        "--force",
        "--out",
        text(&raw),
    ]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("overlap"), "{}", stderr(&run));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn procedural_pose_amplitude_scales_the_articulations() {
    // Amplitude 0: every pose of a style is its rest pose, so the shapes of a style coincide;
    // the default amplitude moves them apart; an amplitude out of range is named.
    let dir = scratch("amplitude");
    // The pose change `limp prepare` prints: "pose change: mean X % of the diameter …".
    let printed_pose_change = |output: &std::process::Output| -> f64 {
        let text = String::from_utf8_lossy(&output.stdout).into_owned();
        let line = text.lines().find(|l| l.starts_with("pose change: mean ")).expect("printed");
        line["pose change: mean ".len()..].split(' ').next().unwrap().parse().unwrap()
    };
    let changes = std::cell::RefCell::new(Vec::new());
    let shapes = |amplitude: &str| -> Vec<TriMesh> {
        let out = dir.join(format!("amplitude-{amplitude}"));
        let output = limp(&[
            "prepare",
            "--procedural",
            "--styles",
            "1",
            "--poses",
            "3",
            "--pose-amplitude",
            amplitude,
            "--out",
            text(&out),
        ]);
        assert!(output.status.success(), "{}", stderr(&output));
        changes.borrow_mut().push(printed_pose_change(&output));
        (0..3).map(|p| read_mesh(out.join(format!("style000_pose{p:03}.ply"))).unwrap()).collect()
    };
    let largest_gap = |meshes: &[TriMesh]| {
        let first = &meshes[0].positions;
        meshes[1..]
            .iter()
            .flat_map(|m| m.positions.iter().zip(first))
            .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).powi(2)).sum::<f64>().sqrt())
            .fold(0.0f64, f64::max)
    };
    assert!(largest_gap(&shapes("0")) < 1e-12, "amplitude 0 keeps the rest pose");
    // The creature stands on the xy plane: its dataset is z-up, and no other axis is taken.
    let manifest = DatasetManifest::read(dir.join("amplitude-0")).unwrap();
    assert_eq!(manifest.up_axis, Some(2));
    assert_eq!(manifest.layout.as_deref(), Some("procedural"));
    let axis =
        limp(&["prepare", "--procedural", "--up-axis", "1", "--out", text(&dir.join("axis"))]);
    assert!(!axis.status.success() && stderr(&axis).contains("--up-axis"), "{}", stderr(&axis));
    assert!(largest_gap(&shapes("1")) > 0.05, "amplitude 1 articulates");
    // Printed: no change at amplitude 0, FAUST's order (≈ 9 %) at the default.
    let changes = changes.into_inner();
    assert_eq!(changes[0], 0.0, "{changes:?}");
    assert!((5.0..15.0).contains(&changes[1]), "{changes:?}");
    let refused = limp(&[
        "prepare",
        "--procedural",
        "--pose-amplitude",
        "2",
        "--out",
        text(&dir.join("refused")),
    ]);
    assert!(!refused.status.success());
    assert!(stderr(&refused).contains("pose_amplitude"), "{}", stderr(&refused));
}

/// Two unit icospheres (42 vertices each) touching at one vertex, glued there: 83 vertices, and
/// vertex `pinch` carries two fans of faces (a bow tie). Returns the mesh and `pinch`.
fn glued_spheres() -> (TriMesh, u32) {
    let sphere = limp_mesh::generators::icosphere(1);
    let n = sphere.num_vertices() as u32;
    let position = |v: u32| sphere.positions[v as usize];
    let farthest = |sign: f64| {
        (0..n).max_by(|&a, &b| (sign * position(a)[0]).total_cmp(&(sign * position(b)[0]))).unwrap()
    };
    // The second sphere is the first moved by twice its +x vertex, so its -x vertex lands there.
    let (pinch, antipode) = (farthest(1.0), farthest(-1.0));
    let shift = position(pinch).map(|x| 2.0 * x);
    let mut positions = sphere.positions.clone();
    let index = |v: u32| match v {
        _ if v == antipode => pinch,
        _ if v < antipode => n + v,
        _ => n + v - 1,
    };
    for v in (0..n).filter(|&v| v != antipode) {
        let p = position(v);
        positions.push([p[0] + shift[0], p[1] + shift[1], p[2] + shift[2]]);
    }
    let mut faces = sphere.faces.clone();
    faces.extend(sphere.faces.iter().map(|f| f.map(index)));
    (TriMesh::new(positions, faces), pinch)
}

/// Pose `s` of a mesh: a shear and an anisotropic stretch (linear, so nothing degenerates).
fn linear_pose(mesh: &TriMesh, s: usize) -> TriMesh {
    let t = s as f64;
    let positions = mesh
        .positions
        .iter()
        .map(|&[x, y, z]| [x * (1.0 + 0.1 * t), y * (1.0 - 0.05 * t) + 0.1 * t * x, z + 0.02 * t])
        .collect();
    TriMesh::new(positions, mesh.faces.clone())
}

#[test]
fn split_pinched_gives_each_fan_of_a_pinched_vertex_its_own_copy_on_every_shape() {
    let dir = scratch("pinched");
    let (raw, data) = (dir.join("raw"), dir.join("data"));
    std::fs::create_dir_all(&raw).unwrap();
    let (glued, pinch) = glued_spheres();
    let shapes: Vec<TriMesh> = (0..3).map(|s| linear_pose(&glued, s)).collect();
    for (s, shape) in shapes.iter().enumerate() {
        limp_mesh::write_mesh(raw.join(format!("pinch{s}.obj")), shape).unwrap();
    }
    let args = |vertices: &'static str, split: bool| {
        let mut args = vec!["prepare", "--from", text(&raw), "--layout", "tosca", "--all-train"];
        args.extend(["--no-targets", "--vertices", vertices, "--out", text(&data)]);
        if split {
            args.push("--split-pinched");
        }
        args
    };

    // Without the option the pinched vertex stops the preparation, with a hint.
    let run = limp(&args("60", false));
    assert!(!run.status.success());
    let message = stderr(&run);
    assert!(message.contains("pinch0.obj") && message.contains(&format!("vertex {pinch}")));
    assert!(message.contains("non-manifold") && message.contains("--split-pinched"), "{message}");

    // Decimated: every output vertex is an input vertex (a copy names the vertex it copies).
    let run = limp(&args("60", true));
    assert!(run.status.success(), "{}", stderr(&run));
    let out = stdout(&run);
    assert!(out.contains(&format!("pinched vertices split (--split-pinched): 1 (vertex {pinch})")));
    assert!(out.contains("1 copies added, 84 vertices to decimate"), "{out}");
    let kept = kept_vertices(&data);
    assert_eq!(kept.len(), 60);
    assert!(kept.iter().all(|&v| v < 83), "{kept:?}");
    let first = read_mesh(data.join("pinch0.ply")).unwrap();
    for (s, input) in shapes.iter().enumerate() {
        let mesh = read_mesh(data.join(format!("pinch{s}.ply"))).unwrap();
        mesh.validate().unwrap();
        assert_eq!(mesh.faces, first.faces, "pinch{s}");
        for (output, &vertex) in kept.iter().enumerate() {
            assert_eq!(mesh.positions[output], input.positions[vertex as usize], "pinch{s}");
        }
    }

    // Copied: the copy is the last vertex, and both spheres come out as separate manifolds.
    let run = limp(&args("1000", true));
    assert!(run.status.success(), "{}", stderr(&run));
    let kept = kept_vertices(&data);
    let mut expected: Vec<u32> = (0..83).collect();
    expected.push(pinch);
    assert_eq!(kept, expected);
    for (s, input) in shapes.iter().enumerate() {
        let mesh = read_mesh(data.join(format!("pinch{s}.ply"))).unwrap();
        mesh.validate().unwrap();
        assert_eq!(mesh.num_vertices(), 84);
        assert_eq!(mesh.positions[83], input.positions[pinch as usize], "pinch{s}");
        let uses = |faces: &[[u32; 3]], v: u32| faces.iter().filter(|f| f.contains(&v)).count();
        let half = uses(&glued.faces, pinch) / 2;
        assert_eq!((uses(&mesh.faces, pinch), uses(&mesh.faces, 83)), (half, half), "one fan each");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// A 6 × 6 grid with bumps that vary with `s` (49 vertices, 72 faces).
fn bumpy_grid(s: usize) -> TriMesh {
    let mut grid = limp_mesh::generators::grid(6, 6);
    for p in &mut grid.positions {
        p[2] = 0.1 * (3.0 * p[0] + s as f64).sin() * (2.0 * p[1]).cos();
    }
    grid
}

/// `mesh` with the diagonal of grid cell `cell` flipped (faces 2·cell and 2·cell + 1 of
/// `generators::grid`, (a, b, c) and (a, c, d), become (d, a, b) and (b, c, d)).
fn with_cell_flipped(mesh: &TriMesh, cell: usize) -> TriMesh {
    let mut flipped = mesh.clone();
    let ([a, b, c], [_, _, d]) = (mesh.faces[2 * cell], mesh.faces[2 * cell + 1]);
    flipped.faces[2 * cell] = [d, a, b];
    flipped.faces[2 * cell + 1] = [b, c, d];
    flipped
}

#[test]
fn faces_from_gives_every_shape_one_triangulation_checked_on_every_shape() {
    let dir = scratch("faces-from");
    let (raw, data) = (dir.join("raw"), dir.join("data"));
    std::fs::create_dir_all(&raw).unwrap();
    // Each file triangulates its shape differently: grid1 has one cell's diagonal flipped.
    let shapes: Vec<TriMesh> = (0..3).map(bumpy_grid).collect();
    let files = [shapes[0].clone(), with_cell_flipped(&shapes[1], 14), shapes[2].clone()];
    for (s, file) in files.iter().enumerate() {
        limp_mesh::write_mesh(raw.join(format!("grid{s}.off")), file).unwrap();
    }
    let run_with = |faces_from: Option<&Path>| {
        let mut args = vec!["prepare", "--from", text(&raw), "--layout", "tosca", "--all-train"];
        args.extend(["--no-targets", "--vertices", "30", "--force", "--out", text(&data)]);
        if let Some(file) = faces_from {
            args.extend(["--faces-from", text(file)]);
        }
        limp(&args)
    };

    // Without --faces-from the files disagree.
    let run = run_with(None);
    assert!(!run.status.success());
    let message = stderr(&run);
    assert!(
        message.contains("grid1.off: face 28 is") && message.contains("grid0.off"),
        "{message}"
    );

    // With it, every shape takes grid0's faces.
    let template = raw.join("grid0.off");
    let run = run_with(Some(&template));
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(stdout(&run).contains("(--faces-from)"), "{}", stdout(&run));
    let kept = kept_vertices(&data);
    assert_eq!(kept.len(), 30);
    let first = read_mesh(data.join("grid0.ply")).unwrap();
    for (s, input) in shapes.iter().enumerate() {
        let mesh = read_mesh(data.join(format!("grid{s}.ply"))).unwrap();
        mesh.validate().unwrap();
        assert_eq!(mesh.faces, first.faces, "grid{s}");
        for (output, &vertex) in kept.iter().enumerate() {
            assert_eq!(mesh.positions[output], input.positions[vertex as usize], "grid{s}");
        }
    }

    // A triangulation of another vertex count is refused, naming both files.
    let small = dir.join("small.off");
    limp_mesh::write_mesh(&small, &limp_mesh::generators::grid(5, 5)).unwrap();
    let message = stderr(&run_with(Some(&small)));
    assert!(message.contains("grid0.off: 49 vertices, but --faces-from"), "{message}");
    assert!(message.contains("small.off has 36"), "{message}");

    // One that is no oriented manifold is refused, naming its file.
    let mut reversed = shapes[0].clone();
    reversed.faces[10].swap(0, 1);
    let bad = dir.join("reversed.off");
    limp_mesh::write_mesh(&bad, &reversed).unwrap();
    let message = stderr(&run_with(Some(&bad)));
    assert!(message.contains("reversed.off") && message.contains("same direction"), "{message}");

    // A face that has zero area on one shape is refused, naming the shape's file and the face.
    let mut flat = files[2].clone();
    let [a, b, c] = flat.faces[40];
    let (pa, pb) = (flat.positions[a as usize], flat.positions[b as usize]);
    flat.positions[c as usize] = [0, 1, 2].map(|k| 0.5 * (pa[k] + pb[k]));
    limp_mesh::write_mesh(raw.join("grid2.off"), &flat).unwrap();
    let message = stderr(&run_with(Some(&template)));
    assert!(message.contains("grid2.off") && message.contains("zero area"), "{message}");
    assert!(message.contains(&format!("{:?}", [a, b, c])), "{message}");
    std::fs::remove_dir_all(dir).unwrap();
}
