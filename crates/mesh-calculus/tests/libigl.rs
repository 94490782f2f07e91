//! Cross-check against libigl 2.6 (`cotmatrix`, `massmatrix` barycentric and Voronoi, `grad`,
//! `intrinsic_delaunay_cotmatrix`) on a small irregular torus; the reference file and the
//! Python script that wrote it are in `tests/data/`. libigl's cotmatrix is negative
//! semi-definite, so it must equal −S.

use mesh_calculus::*;
use nalgebra::DMatrix;

/// Entries are O(1–10) here; 1e-10 absolute is far below any formula difference and well
/// above the round-off of two different summation orders.
const TOLERANCE: f64 = 1e-10;

struct Reference {
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    cotmatrix: DMatrix<f64>,
    intrinsic_delaunay_cotmatrix: DMatrix<f64>,
    mass_barycentric: Vec<f64>,
    mass_voronoi: Vec<f64>,
    gradients: Vec<[[f64; 3]; 3]>,
}

fn read_reference() -> Reference {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/libigl_reference.txt");
    let text = std::fs::read_to_string(path).expect("reading the libigl reference");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let mut section = |name: &str| -> Vec<Vec<f64>> {
        let header = lines.next().expect("a section header");
        let (found, count) = header.split_once(' ').expect("`name count`");
        assert_eq!(found, name, "sections come in the order the script writes them");
        let count: usize = count.parse().unwrap();
        (0..count)
            .map(|_| lines.next().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let positions: Vec<[f64; 3]> = section("vertices").iter().map(|r| [r[0], r[1], r[2]]).collect();
    let faces: Vec<[u32; 3]> =
        section("faces").iter().map(|r| [r[0] as u32, r[1] as u32, r[2] as u32]).collect();
    let n = positions.len();
    let mut symmetric = |name: &str| {
        let mut matrix = DMatrix::zeros(n, n);
        for r in section(name) {
            let (i, j) = (r[0] as usize, r[1] as usize);
            matrix[(i, j)] = r[2];
            matrix[(j, i)] = r[2];
        }
        matrix
    };
    let cotmatrix = symmetric("cotmatrix");
    let intrinsic_delaunay_cotmatrix = symmetric("intrinsic_delaunay_cotmatrix");
    let mass_barycentric = section("massmatrix_barycentric").iter().map(|r| r[0]).collect();
    let mass_voronoi = section("massmatrix_voronoi").iter().map(|r| r[0]).collect();
    let gradients = section("grad")
        .iter()
        .map(|r| [0, 1, 2].map(|c| [r[3 * c], r[3 * c + 1], r[3 * c + 2]]))
        .collect();
    Reference {
        positions,
        faces,
        cotmatrix,
        intrinsic_delaunay_cotmatrix,
        mass_barycentric,
        mass_voronoi,
        gradients,
    }
}

#[test]
fn cotan_laplacian_is_minus_libigl_cotmatrix() {
    let reference = read_reference();
    let s = DMatrix::from(&cotan_laplacian(&reference.positions, &reference.faces).unwrap());
    let difference = (&s + &reference.cotmatrix).amax();
    assert!(difference < TOLERANCE, "max |S + L_igl| = {difference}");
    // The mesh is irregular enough to have positive off-diagonal entries (obtuse pairs).
    assert!(s.iter().enumerate().any(|(k, &x)| k % (s.nrows() + 1) != 0 && x > 0.0));
}

#[test]
fn lumped_mass_and_mixed_voronoi_match_libigl_massmatrix() {
    let reference = read_reference();
    let n = reference.positions.len();
    let corner_lengths = corner_lengths_from_positions(&reference.positions, &reference.faces);
    let mass = lumped_mass(n, &reference.faces, &face_areas(&corner_lengths));
    let voronoi =
        vertex_dual_areas(n, &reference.faces, &corner_lengths, DualAreaKind::MixedVoronoi);
    for v in 0..n {
        assert!((mass[v] - reference.mass_barycentric[v]).abs() < TOLERANCE, "vertex {v}");
        assert!((voronoi[v] - reference.mass_voronoi[v]).abs() < TOLERANCE, "vertex {v}");
    }
}

#[test]
fn extrinsic_gradient_matches_libigl_grad() {
    let reference = read_reference();
    let gradients = extrinsic_hat_gradients(&reference.positions, &reference.faces);
    for (f, (ours, theirs)) in gradients.iter().zip(&reference.gradients).enumerate() {
        for c in 0..3 {
            for d in 0..3 {
                assert!(
                    (ours[c][d] - theirs[c][d]).abs() < TOLERANCE,
                    "face {f} corner {c} axis {d}: {} vs {}",
                    ours[c][d],
                    theirs[c][d]
                );
            }
        }
    }
}

#[test]
fn intrinsic_delaunay_laplacian_matches_libigl() {
    let reference = read_reference();
    let n = reference.positions.len();
    let topology = EdgeTopology::new(n, &reference.faces).unwrap();
    let lengths = edge_lengths(&reference.positions, &topology.edges);
    let delaunay = IntrinsicDelaunay::new(&topology, &reference.faces, &lengths).unwrap();
    assert!(delaunay.num_flips > 0, "the stretched torus is not Delaunay to begin with");
    let assembly = LaplacianAssembly::new(n, &delaunay.faces);
    let values = assembly.stiffness_values(&corner_cotans(&delaunay.corner_lengths()));
    let s = DMatrix::from(&assembly.to_csc(values));
    let difference = (&s + &reference.intrinsic_delaunay_cotmatrix).amax();
    assert!(difference < TOLERANCE, "max |S_Delaunay + L_igl| = {difference}");
}
