//! Runs the built `limp` binary: `limp decimate` on a mesh and on a collection, and the
//! messages it gives on bad input.

mod common;
use common::{limp, scratch, stderr, text};

use limp_mesh::{TriMesh, generators, read_mesh, write_mesh};

#[test]
fn decimates_one_mesh_to_the_exact_count() {
    let dir = scratch("single");
    let input = dir.join("sphere.obj");
    write_mesh(&input, &generators::icosphere(3)).unwrap();
    let output = dir.join("small.ply");
    let run = limp(&["decimate", text(&input), "-o", text(&output), "--vertices", "200"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("642 → 200 vertices"), "{stdout}");
    assert!(stdout.contains("achieved error") && stdout.contains("max angle"), "{stdout}");
    let mesh = read_mesh(&output).unwrap();
    assert_eq!(mesh.num_vertices(), 200);
    mesh.validate().unwrap();
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn decimates_a_collection_with_shared_faces_and_the_kept_map() {
    let dir = scratch("collection");
    let shapes = dir.join("shapes");
    std::fs::create_dir_all(&shapes).unwrap();
    let template = generators::icosphere(3);
    for (i, stretch) in [1.0, 1.5, 0.7].iter().enumerate() {
        let positions =
            template.positions.iter().map(|p| [p[0] * stretch, p[1], p[2] / stretch]).collect();
        write_mesh(
            shapes.join(format!("shape_{i}.off")),
            &TriMesh::new(positions, template.faces.clone()),
        )
        .unwrap();
    }
    let out = dir.join("out");
    let run =
        limp(&["decimate", "--collection", text(&shapes), "-o", text(&out), "--vertices", "150"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let kept: Vec<u32> = std::fs::read_to_string(out.join("kept_vertices.txt"))
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(kept.len(), 150);
    let first = read_mesh(out.join("shape_0.off")).unwrap();
    for i in 0..3 {
        let mesh = read_mesh(out.join(format!("shape_{i}.off"))).unwrap();
        assert_eq!(mesh.faces, first.faces, "shape {i} has other faces");
        let input = read_mesh(shapes.join(format!("shape_{i}.off"))).unwrap();
        for (o, &v) in kept.iter().enumerate() {
            for k in 0..3 {
                assert!((mesh.positions[o][k] - input.positions[v as usize][k]).abs() < 1e-9);
            }
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_input_fails_with_a_message_naming_the_file() {
    let dir = scratch("bad");
    let missing = dir.join("missing.obj");
    let out = dir.join("out.obj");
    let run = limp(&["decimate", text(&missing), "-o", text(&out), "--vertices", "10"]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("missing.obj"), "{}", stderr(&run));

    let garbage = dir.join("garbage.obj");
    std::fs::write(&garbage, "v 0 0 0\nv 1 0\nf 1 2 3\n").unwrap();
    let run = limp(&["decimate", text(&garbage), "-o", text(&out), "--vertices", "10"]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("garbage.obj"), "{}", stderr(&run));

    let tetrahedron = dir.join("tetrahedron.ply");
    write_mesh(&tetrahedron, &generators::tetrahedron()).unwrap();
    let run = limp(&["decimate", text(&tetrahedron), "-o", text(&out), "--vertices", "3"]);
    assert!(!run.status.success());
    let message = stderr(&run);
    assert!(message.contains("tetrahedron.ply") && message.contains("cannot reach"), "{message}");

    // A collection whose second shape has other faces is refused, naming that file.
    let (a, b) = (dir.join("a.obj"), dir.join("b.obj"));
    write_mesh(&a, &generators::icosphere(1)).unwrap();
    write_mesh(&b, &generators::octahedron()).unwrap();
    let run = limp(&[
        "decimate",
        "--collection",
        text(&a),
        text(&b),
        "-o",
        text(&dir.join("o")),
        "--vertices",
        "10",
    ]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("b.obj"), "{}", stderr(&run));
    std::fs::remove_dir_all(dir).unwrap();
}
