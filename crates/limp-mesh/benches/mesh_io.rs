//! Reading and writing speed: a 7 000-vertex binary PLY (the FAUST scale), and the same mesh
//! as ASCII PLY, OBJ and OFF; then validation and topology on that mesh. The files are
//! generated in a temporary folder, from a seeded jittered torus.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use limp_mesh::generators::uv_torus;
use limp_mesh::{PlyEncoding, TriMesh, read_mesh, write_mesh, write_ply};
use std::hint::black_box;
use std::path::PathBuf;

/// A torus of 100 × 70 = 7 000 vertices and 14 000 faces, jittered with a seeded generator
/// so coordinates have all their digits.
fn faust_sized_mesh() -> TriMesh {
    let mut mesh = uv_torus(1.0, 0.3, 100, 70);
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    for position in &mut mesh.positions {
        for coordinate in position.iter_mut() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            *coordinate += 1e-3 * ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        }
    }
    mesh
}

fn bench_mesh_io(c: &mut Criterion) {
    let mesh = faust_sized_mesh();
    assert_eq!(mesh.num_vertices(), 7000);
    let folder = std::env::temp_dir().join(format!("limp-mesh-bench-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    let path = |name: &str| -> PathBuf { folder.join(name) };

    let files = [
        ("binary_ply", path("mesh_le.ply"), Some(PlyEncoding::BinaryLittleEndian)),
        ("ascii_ply", path("mesh_ascii.ply"), Some(PlyEncoding::Ascii)),
        ("obj", path("mesh.obj"), None),
        ("off", path("mesh.off"), None),
    ];
    for (_, file, encoding) in &files {
        match encoding {
            Some(encoding) => write_ply(file, &mesh, *encoding, None).unwrap(),
            None => write_mesh(file, &mesh).unwrap(),
        }
        assert_eq!(read_mesh(file).unwrap(), mesh);
    }

    let mut group = c.benchmark_group("read_7000_vertices");
    group.throughput(Throughput::Elements(mesh.num_vertices() as u64));
    for (name, file, _) in &files {
        group.bench_function(*name, |b| b.iter(|| read_mesh(black_box(file)).unwrap()));
    }
    group.finish();

    let mut group = c.benchmark_group("write_7000_vertices");
    group.throughput(Throughput::Elements(mesh.num_vertices() as u64));
    let out = path("written.ply");
    group.bench_function("binary_ply", |b| b.iter(|| write_mesh(black_box(&out), &mesh).unwrap()));
    group.finish();

    let _ = std::fs::remove_dir_all(&folder);

    let mut group = c.benchmark_group("topology_7000_vertices");
    group.throughput(Throughput::Elements(mesh.num_faces() as u64));
    group.bench_function("validate", |b| b.iter(|| black_box(&mesh).validate().unwrap()));
    group.bench_function("edges", |b| b.iter(|| black_box(&mesh).edges()));
    group.bench_function("vertex_one_rings", |b| {
        b.iter(|| black_box(&mesh).vertex_one_rings().unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench_mesh_io);
criterion_main!(benches);
