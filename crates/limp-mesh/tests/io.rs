//! Reading and writing: exact round trips in every format, the conventions of written files,
//! agreement with `tobj` on OBJ, and readers that never panic on arbitrary or mutated input.

use limp_mesh::generators::{grid, icosphere, uv_torus};
use limp_mesh::{
    Location, MeshError, MeshFormat, PlyEncoding, TriMesh, ValidationOptions, read_mesh,
    read_mesh_checked, read_mesh_from_bytes, read_mesh_from_reader, read_ply_with_colors,
    read_ply_with_colors_from_bytes, write_mesh, write_mesh_to_writer, write_ply,
    write_ply_to_writer, write_ply_with_colors,
};
use proptest::prelude::*;
use std::path::PathBuf;

/// Every way this crate writes a mesh, with the format to read it back.
#[derive(Debug, Clone, Copy)]
enum Encoding {
    Obj,
    Off,
    Ply(PlyEncoding),
}

const ENCODINGS: [Encoding; 5] = [
    Encoding::Obj,
    Encoding::Off,
    Encoding::Ply(PlyEncoding::Ascii),
    Encoding::Ply(PlyEncoding::BinaryLittleEndian),
    Encoding::Ply(PlyEncoding::BinaryBigEndian),
];

fn write_bytes(mesh: &TriMesh, encoding: Encoding) -> Vec<u8> {
    let mut bytes = Vec::new();
    match encoding {
        Encoding::Obj => write_mesh_to_writer(&mut bytes, mesh, MeshFormat::Obj).unwrap(),
        Encoding::Off => write_mesh_to_writer(&mut bytes, mesh, MeshFormat::Off).unwrap(),
        Encoding::Ply(ply) => write_ply_to_writer(&mut bytes, mesh, ply, None).unwrap(),
    }
    bytes
}

fn format_of(encoding: Encoding) -> MeshFormat {
    match encoding {
        Encoding::Obj => MeshFormat::Obj,
        Encoding::Off => MeshFormat::Off,
        Encoding::Ply(_) => MeshFormat::Ply,
    }
}

/// Bitwise equality of positions (so `-0.0 != 0.0`) and exact equality of faces.
fn assert_identical(back: &TriMesh, mesh: &TriMesh, what: &str) {
    assert_eq!(back.faces, mesh.faces, "{what}: faces");
    assert_eq!(back.positions.len(), mesh.positions.len(), "{what}: vertex count");
    for (vertex, (got, want)) in back.positions.iter().zip(&mesh.positions).enumerate() {
        assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{what}: vertex {vertex}");
    }
}

fn temporary_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("limp-mesh-io-{name}"))
}

// ============================================================================================
// Round trips
// ============================================================================================

#[test]
fn generated_meshes_round_trip_through_files_in_every_format() {
    // Jitter by thirds so that coordinates need all 17 significant digits.
    let mut torus = uv_torus(1.0, 0.3, 9, 7);
    for position in &mut torus.positions {
        position[0] += 1.0 / 3.0;
    }
    for (name, mesh) in [("icosphere", icosphere(2)), ("torus", torus), ("grid", grid(3, 5))] {
        for extension in ["obj", "off", "ply"] {
            let path = temporary_path(&format!("{name}.{extension}"));
            write_mesh(&path, &mesh).unwrap();
            assert_identical(&read_mesh(&path).unwrap(), &mesh, &path.display().to_string());
        }
        for encoding in [PlyEncoding::Ascii, PlyEncoding::BinaryBigEndian] {
            let path = temporary_path(&format!("{name}-{encoding:?}.ply"));
            write_ply(&path, &mesh, encoding, None).unwrap();
            assert_identical(&read_mesh(&path).unwrap(), &mesh, &path.display().to_string());
        }
    }
}

#[test]
fn readers_accept_any_reader() {
    let mesh = icosphere(1);
    for encoding in ENCODINGS {
        let bytes = write_bytes(&mesh, encoding);
        let back = read_mesh_from_reader(std::io::Cursor::new(bytes), format_of(encoding)).unwrap();
        assert_identical(&back, &mesh, &format!("{encoding:?}"));
    }
}

#[test]
fn format_follows_the_extension_case_insensitively() {
    assert_eq!(MeshFormat::from_path("a/b.PLY"), Some(MeshFormat::Ply));
    assert_eq!(MeshFormat::from_path("shape.Obj"), Some(MeshFormat::Obj));
    assert_eq!(MeshFormat::from_path("shape.off"), Some(MeshFormat::Off));
    assert_eq!(MeshFormat::from_path("shape.stl"), None);
    let error = write_mesh(temporary_path("shape.stl"), &icosphere(0)).unwrap_err();
    assert!(matches!(error, MeshError::UnknownFormat { .. }), "{error}");
    let error = read_mesh(temporary_path("missing.obj")).unwrap_err();
    assert!(matches!(error, MeshError::Io { file: Some(_), .. }), "{error}");
}

#[test]
fn colors_round_trip_in_every_ply_encoding() {
    let mesh = grid(2, 2);
    let colors: Vec<[u8; 3]> =
        (0..mesh.num_vertices() as u8).map(|i| [i, 255 - i, i * 7]).collect();
    for encoding in
        [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian, PlyEncoding::BinaryBigEndian]
    {
        let mut bytes = Vec::new();
        write_ply_to_writer(&mut bytes, &mesh, encoding, Some(&colors)).unwrap();
        let back = read_ply_with_colors_from_bytes(&bytes).unwrap();
        assert_identical(&back.mesh, &mesh, &format!("{encoding:?}"));
        assert_eq!(back.colors.as_deref(), Some(colors.as_slice()));
    }
    let path = temporary_path("colored.ply");
    write_ply_with_colors(&path, &mesh, &colors).unwrap();
    assert_eq!(read_ply_with_colors(&path).unwrap().colors, Some(colors.clone()));
    let error = write_ply_with_colors(&path, &mesh, &colors[1..]).unwrap_err();
    assert!(matches!(error.inner(), MeshError::ColorCountMismatch { .. }), "{error}");
    assert!(error.to_string().contains("colored.ply"), "{error}");
    // A refused write leaves the file as it was.
    assert_eq!(read_ply_with_colors(&path).unwrap().colors, Some(colors.clone()));
}

#[test]
fn written_ply_follows_the_usual_header_conventions() {
    let mesh = grid(1, 1);
    let colors = vec![[1, 2, 3]; 4];
    let mut bytes = Vec::new();
    write_ply_to_writer(&mut bytes, &mesh, PlyEncoding::BinaryLittleEndian, Some(&colors)).unwrap();
    let header_end = bytes.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let header = std::str::from_utf8(&bytes[..header_end]).unwrap();
    let expected = "ply\nformat binary_little_endian 1.0\ncomment written by limp-mesh\n\
        element vertex 4\nproperty double x\nproperty double y\nproperty double z\n\
        property uchar red\nproperty uchar green\nproperty uchar blue\n\
        element face 2\nproperty list uchar int vertex_indices\nend_header\n";
    assert_eq!(header, expected);
    // 4 vertices of 3 doubles and 3 bytes, then 2 faces of a count byte and 3 ints.
    assert_eq!(bytes.len() - header_end, 4 * (24 + 3) + 2 * (1 + 12));
}

#[test]
fn written_obj_and_off_follow_the_usual_conventions() {
    let mesh =
        TriMesh::new(vec![[0.1, -2.0, 1e-7], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]);
    let obj = String::from_utf8(write_bytes(&mesh, Encoding::Obj)).unwrap();
    assert!(obj.contains("\nv 0.1 -2.0 1e-7\n"), "{obj}");
    assert!(obj.ends_with("\nf 1 2 3\n"), "OBJ counts from 1: {obj}");
    let off = String::from_utf8(write_bytes(&mesh, Encoding::Off)).unwrap();
    assert!(off.starts_with("OFF\n3 1 0\n0.1 -2.0 1e-7\n"), "{off}");
    assert!(off.ends_with("\n3 0 1 2\n"), "{off}");
}

#[test]
fn writers_refuse_meshes_no_reader_would_accept() {
    let nan = TriMesh::new(vec![[f64::NAN, 0.0, 0.0]; 3], vec![[0, 1, 2]]);
    let out_of_range = TriMesh::new(vec![[0.0; 3]; 3], vec![[0, 1, 3]]);
    for encoding in [MeshFormat::Obj, MeshFormat::Off, MeshFormat::Ply] {
        let mut sink = Vec::new();
        let error = write_mesh_to_writer(&mut sink, &nan, encoding).unwrap_err();
        assert!(matches!(error, MeshError::NonFiniteCoordinate { vertex: 0, .. }), "{error}");
        let error = write_mesh_to_writer(&mut sink, &out_of_range, encoding).unwrap_err();
        assert!(matches!(error, MeshError::IndexOutOfRange { face: 0, corner: 2, .. }), "{error}");
    }
}

#[test]
fn parse_errors_name_the_file_and_line() {
    let path = temporary_path("broken.off");
    std::fs::write(&path, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 nope 0\n3 0 1 2\n").unwrap();
    let error = read_mesh(&path).unwrap_err();
    let message = error.to_string();
    assert!(message.contains("broken.off") && message.contains("line 5"), "{message}");
    let MeshError::Parse { file, location, .. } = error else { panic!("{message}") };
    assert_eq!(file.as_deref(), Some(path.as_path()));
    assert_eq!(location, Location::Line(5));
}

#[test]
fn checked_reads_name_the_file_in_validation_errors_and_repair_on_request() {
    // A grid with one extra vertex that no face uses.
    let mut mesh = grid(2, 2);
    mesh.positions.push([9.0, 9.0, 9.0]);
    let path = temporary_path("loose-vertex.ply");
    write_mesh(&path, &mesh).unwrap();
    let error = read_mesh_checked(&path, &ValidationOptions::strict()).unwrap_err();
    assert!(error.to_string().contains("loose-vertex.ply"), "{error}");
    assert!(
        matches!(error.inner(), MeshError::UnreferencedVertex { vertex: 9, count: 1 }),
        "{error}"
    );
    let repaired = read_mesh_checked(&path, &ValidationOptions::repair_all()).unwrap();
    assert_eq!(repaired.mesh, grid(2, 2));
    assert_eq!(repaired.vertex_map[9], None);
}

#[test]
fn float_ply_coordinates_and_uint_lists_are_read_exactly() {
    // A file as many scanners write it: float coordinates, uint indices, a quad.
    let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n\
        property float y\nproperty float z\nproperty float confidence\nelement face 1\n\
        property list uint uint vertex_indices\nend_header\n"
        .to_vec();
    let corners = [[0.1f32, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    for corner in corners {
        for value in corner.into_iter().chain([0.5]) {
            bytes.extend_from_slice(&value.to_le_bytes());
        }
    }
    for value in [4u32, 0, 1, 2, 3] {
        bytes.extend_from_slice(&value.to_le_bytes());
    }
    let mesh = read_mesh_from_bytes(&bytes, MeshFormat::Ply).unwrap();
    assert_eq!(mesh.positions[0][0], f64::from(0.1f32));
    assert_eq!(mesh.faces, vec![[0, 1, 2], [0, 2, 3]], "quads become fans from corner 0");
}

// ============================================================================================
// Agreement with tobj
// ============================================================================================

#[test]
fn obj_reader_agrees_with_tobj_on_every_face() {
    let text = "# quads, a pentagon, slashes, negative indices, a group, normals and texcoords\n\
        v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0.25\nv 2 2 2\n\
        vt 0 0\nvt 1 0\nvn 0 0 1\n\
        o first\nf 1/1/1 2/2/1 3//1\ng second\nf 1 3 4 -2\nf -6 -5 -4 -3 -2\n";
    let ours = read_mesh_from_bytes(text.as_bytes(), MeshFormat::Obj).unwrap();
    let options = tobj::LoadOptions { triangulate: true, ..Default::default() };
    let (models, _) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .unwrap();
    let mut theirs: Vec<[[f64; 3]; 3]> = Vec::new();
    for model in &models {
        let positions = &model.mesh.positions;
        for triangle in model.mesh.indices.chunks(3) {
            theirs.push(
                triangle
                    .iter()
                    .map(|&i| {
                        let i = i as usize;
                        [positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]]
                    })
                    .collect::<Vec<_>>()
                    .try_into()
                    .unwrap(),
            );
        }
    }
    let ours_corners: Vec<[[f64; 3]; 3]> =
        ours.faces.iter().map(|face| face.map(|vertex| ours.positions[vertex as usize])).collect();
    assert_eq!(ours_corners, theirs);
    // Our reader keeps the unused sixth vertex and the file's vertex order; tobj does not.
    assert_eq!(ours.num_vertices(), 6);
}

// ============================================================================================
// Files written by other tools (tests/data/reference.py, with plyfile and trimesh)
// ============================================================================================

/// The `.expected` file beside a reference file: exact positions, fan-triangulated faces and
/// colors, as Python printed them.
fn expected(name: &str) -> (TriMesh, Vec<[u8; 3]>) {
    let path = format!("{}/tests/data/{name}.expected", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let (mut mesh, mut colors) = (TriMesh::default(), Vec::new());
    for line in text.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words[0] {
            "v" => mesh.positions.push([1, 2, 3].map(|i| words[i].parse().unwrap())),
            "f" => mesh.faces.push([1, 2, 3].map(|i| words[i].parse().unwrap())),
            "c" => colors.push([1, 2, 3].map(|i| words[i].parse().unwrap())),
            other => panic!("{path}: unknown line kind {other}"),
        }
    }
    (mesh, colors)
}

#[test]
fn files_written_by_plyfile_and_trimesh_read_exactly() {
    for name in [
        "plyfile_float_big_endian.ply",
        "plyfile_double_ascii.ply",
        "plyfile_short_little_endian.ply",
        "trimesh.obj",
        "trimesh.off",
    ] {
        let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
        let (mesh, colors) = expected(name);
        assert_identical(&read_mesh(&path).unwrap(), &mesh, name);
        if name.ends_with(".ply") {
            let colored = read_ply_with_colors(&path).unwrap();
            let want = (!colors.is_empty()).then_some(colors);
            assert_eq!(colored.colors, want, "{name}: colors");
        }
    }
}

// ============================================================================================
// Property tests
// ============================================================================================

/// Finite doubles of every kind: normal, subnormal, zero, both signs.
fn coordinate() -> impl Strategy<Value = f64> {
    use proptest::num::f64::{NEGATIVE, NORMAL, POSITIVE, SUBNORMAL, ZERO};
    prop_oneof![
        3 => -10.0..10.0f64,
        1 => POSITIVE | NEGATIVE | NORMAL | SUBNORMAL | ZERO,
    ]
}

/// Meshes whose faces index existing vertices (possibly degenerate: I/O does not care).
fn any_mesh(max_vertices: usize, max_faces: usize) -> impl Strategy<Value = TriMesh> {
    (1..=max_vertices).prop_flat_map(move |vertices| {
        let positions =
            proptest::collection::vec([coordinate(), coordinate(), coordinate()], vertices);
        let index = 0..vertices as u32;
        let faces = proptest::collection::vec([index.clone(), index.clone(), index], 0..=max_faces);
        (positions, faces).prop_map(|(positions, faces)| TriMesh::new(positions, faces))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_meshes_round_trip_bitwise(mesh in any_mesh(40, 60)) {
        for encoding in ENCODINGS {
            let bytes = write_bytes(&mesh, encoding);
            let back = read_mesh_from_bytes(&bytes, format_of(encoding)).unwrap();
            assert_identical(&back, &mesh, &format!("{encoding:?}"));
        }
    }
}

/// What every successful read guarantees, whatever the input.
fn assert_reader_contract(result: Result<TriMesh, MeshError>) {
    if let Ok(mesh) = result {
        assert!(TriMesh::try_new(mesh.positions, mesh.faces).is_ok(), "indices in range, finite");
    }
}

proptest! {
    // With `ply_reader_never_panics_on_arbitrary_bodies` below, the readers get
    // 3 000 + 3 000 + 3 000 + 1 000 = 10 000 arbitrary-bytes cases, plus 2 000 mutated or
    // plausible files.
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn obj_reader_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        assert_reader_contract(read_mesh_from_bytes(&bytes, MeshFormat::Obj));
    }

    #[test]
    fn off_reader_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        assert_reader_contract(read_mesh_from_bytes(&bytes, MeshFormat::Off));
    }

    #[test]
    fn ply_reader_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        assert_reader_contract(read_mesh_from_bytes(&bytes, MeshFormat::Ply));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn ply_reader_never_panics_on_arbitrary_bodies(
        encoding in prop_oneof![Just("ascii"), Just("binary_little_endian"), Just("binary_big_endian")],
        body in proptest::collection::vec(any::<u8>(), 0..256),
    ) {
        // A valid header, so the bytes reach the body decoder.
        let mut bytes = format!(
            "ply\nformat {encoding} 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
        ).into_bytes();
        bytes.extend_from_slice(&body);
        assert_reader_contract(read_mesh_from_bytes(&bytes, MeshFormat::Ply));
    }
}

/// One edit of a valid file.
#[derive(Debug, Clone)]
enum Mutation {
    /// Overwrite a byte.
    Set(proptest::sample::Index, u8),
    /// Insert a byte.
    Insert(proptest::sample::Index, u8),
    /// Remove up to 8 bytes.
    Remove(proptest::sample::Index, usize),
    /// Cut the file short.
    Truncate(proptest::sample::Index),
    /// Replace a whitespace-separated word by a number (counts, indices, coordinates).
    Number(proptest::sample::Index, String),
    /// Overwrite four bytes by a small integer of either byte order (binary indices, counts).
    Integer(proptest::sample::Index, [u8; 4]),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let index = any::<proptest::sample::Index>;
    let number = prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("4294967295".to_string()),
        Just("99999999999999999999".to_string()),
        Just("nan".to_string()),
        Just("1e400".to_string()),
        (0u32..20).prop_map(|n| n.to_string()),
    ];
    prop_oneof![
        1 => (index(), any::<u8>()).prop_map(|(at, byte)| Mutation::Set(at, byte)),
        1 => (index(), any::<u8>()).prop_map(|(at, byte)| Mutation::Insert(at, byte)),
        1 => (index(), 1..8usize).prop_map(|(at, length)| Mutation::Remove(at, length)),
        1 => index().prop_map(Mutation::Truncate),
        3 => (index(), number).prop_map(|(at, text)| Mutation::Number(at, text)),
        1 => (index(), 0u32..20, any::<bool>()).prop_map(|(at, value, big_endian)| {
            Mutation::Integer(at, if big_endian { value.to_be_bytes() } else { value.to_le_bytes() })
        }),
    ]
}

fn apply(bytes: &mut Vec<u8>, mutation: &Mutation) {
    if bytes.is_empty() {
        return;
    }
    match mutation {
        Mutation::Set(at, byte) => {
            let at = at.index(bytes.len());
            bytes[at] = *byte;
        }
        Mutation::Insert(at, byte) => bytes.insert(at.index(bytes.len() + 1), *byte),
        Mutation::Remove(at, length) => {
            let at = at.index(bytes.len());
            bytes.drain(at..(at + length).min(bytes.len()));
        }
        Mutation::Truncate(at) => bytes.truncate(at.index(bytes.len())),
        Mutation::Number(at, text) => {
            let starts: Vec<usize> = (0..bytes.len())
                .filter(|&i| {
                    !bytes[i].is_ascii_whitespace()
                        && (i == 0 || bytes[i - 1].is_ascii_whitespace())
                })
                .collect();
            if starts.is_empty() {
                return;
            }
            let start = starts[at.index(starts.len())];
            let end = (start..bytes.len())
                .find(|&i| bytes[i].is_ascii_whitespace())
                .unwrap_or(bytes.len());
            bytes.splice(start..end, text.bytes());
        }
        Mutation::Integer(at, raw) => {
            let at = at.index(bytes.len());
            let end = (at + 4).min(bytes.len());
            bytes[at..end].copy_from_slice(&raw[..end - at]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn readers_never_panic_on_mutated_valid_files(
        mesh in any_mesh(6, 6),
        which in 0..ENCODINGS.len(),
        mutations in proptest::collection::vec(mutation(), 1..4),
    ) {
        let encoding = ENCODINGS[which];
        let mut bytes = write_bytes(&mesh, encoding);
        for mutation in &mutations {
            apply(&mut bytes, mutation);
        }
        assert_reader_contract(read_mesh_from_bytes(&bytes, format_of(encoding)));
        if let Encoding::Ply(_) = encoding {
            let _ = read_ply_with_colors_from_bytes(&bytes);
        }
    }
}

/// A plausible PLY header: random elements and properties of random types, any order.
fn plausible_ply_header() -> impl Strategy<Value = String> {
    let scalar = prop_oneof![
        Just("char"),
        Just("uchar"),
        Just("short"),
        Just("ushort"),
        Just("int"),
        Just("uint"),
        Just("float"),
        Just("double"),
        Just("int8"),
        Just("uint32"),
        Just("float64"),
        Just("long"),
    ];
    let name = prop_oneof![
        Just("x"),
        Just("y"),
        Just("z"),
        Just("red"),
        Just("green"),
        Just("blue"),
        Just("nx"),
        Just("vertex_indices"),
        Just("vertex_index"),
        Just("flags"),
    ];
    let property = prop_oneof![
        (scalar.clone(), name.clone()).prop_map(|(t, n)| format!("property {t} {n}\n")),
        (scalar.clone(), scalar, name).prop_map(|(c, t, n)| format!("property list {c} {t} {n}\n")),
    ];
    let element_name = prop_oneof![Just("vertex"), Just("face"), Just("edge"), Just("material")];
    let count = prop_oneof![0usize..6, Just(usize::MAX), Just(1 << 40)];
    let element = (element_name, count, proptest::collection::vec(property, 0..5)).prop_map(
        |(name, count, properties)| format!("element {name} {count}\n{}", properties.concat()),
    );
    let format =
        prop_oneof![Just("ascii"), Just("binary_little_endian"), Just("binary_big_endian")];
    (format, proptest::collection::vec(element, 0..4)).prop_map(|(format, elements)| {
        format!("ply\nformat {format} 1.0\n{}end_header\n", elements.concat())
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn ply_reader_never_panics_on_plausible_headers(
        header in plausible_ply_header(),
        body in proptest::collection::vec(prop_oneof![any::<u8>(), Just(b' '), Just(b'1'), Just(b'\n')], 0..200),
    ) {
        let mut bytes = header.into_bytes();
        bytes.extend_from_slice(&body);
        assert_reader_contract(read_mesh_from_bytes(&bytes, MeshFormat::Ply));
        let _ = read_ply_with_colors_from_bytes(&bytes);
    }
}
