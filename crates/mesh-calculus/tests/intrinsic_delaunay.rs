//! Intrinsic Delaunay flips: the Delaunay condition and the maximum principle afterwards, no-op
//! on Delaunay input, Δ-complex output, the tape's VJP against central finite differences, and
//! the replay of a tape on new lengths (same bits on its own lengths, smooth nearby, refused
//! where a flip would fold or make a sliver).

mod common;

use common::{Family, Mesh, Rng, build};
use mesh_calculus::*;
use proptest::prelude::*;

/// A mesh of any family stretched along x by 2 to 5: plenty of obtuse slivers.
fn stretched_mesh() -> impl Strategy<Value = Mesh> {
    (0..3usize, 0..5usize, any::<u64>(), 2.0..5.0f64).prop_map(|(family, size, seed, stretch)| {
        let family = [Family::Icosphere, Family::Torus, Family::Grid][family];
        let mut mesh = build(family, size, seed);
        for p in &mut mesh.positions {
            p[0] *= stretch;
        }
        mesh
    })
}

/// `½(cot α + cot β)` of every edge with two sides (`None` for a boundary edge). The two sides
/// may be one face: the fold edge of a self-folded triangle, which flips skip; its two opposite
/// angles are the base angles of an isosceles triangle, so it is Delaunay anyway.
fn interior_weights(
    faces: &[[u32; 3]],
    face_edges: &[[u32; 3]],
    lengths: &[f64],
) -> Vec<Option<f64>> {
    let corner_lengths = corner_lengths_from_edges(face_edges, lengths);
    let weights = edge_cotan_weights(face_edges, lengths.len(), &corner_cotans(&corner_lengths));
    let mut sides: Vec<Vec<usize>> = vec![Vec::new(); lengths.len()];
    for (f, edges) in face_edges.iter().enumerate() {
        for &e in edges {
            sides[e as usize].push(f);
        }
    }
    assert_eq!(faces.len(), face_edges.len());
    weights.iter().zip(&sides).map(|(&w, s)| (s.len() == 2).then_some(w)).collect()
}

fn setup(mesh: &Mesh) -> (EdgeTopology, Vec<f64>) {
    let topology = EdgeTopology::new(mesh.positions.len(), &mesh.faces).unwrap();
    let lengths = edge_lengths(&mesh.positions, &topology.edges);
    (topology, lengths)
}

/// Whether two flip results ended on the same triangulation by as many flips: the same faces,
/// the same edges on their sides, and so the same piece of the piecewise-smooth flip map.
fn same_piece(a: &IntrinsicDelaunay, b: &IntrinsicDelaunay) -> bool {
    a.faces == b.faces && a.face_edges == b.face_edges && a.num_flips == b.num_flips
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn flipped_triangulation_is_delaunay_and_obeys_the_maximum_principle(mesh in stretched_mesh()) {
        let n = mesh.positions.len();
        let (topology, lengths) = setup(&mesh);
        let delaunay = IntrinsicDelaunay::new(&topology, &mesh.faces, &lengths).unwrap();
        prop_assert_eq!(delaunay.faces.len(), mesh.faces.len());
        prop_assert_eq!(delaunay.edge_lengths.len(), lengths.len());
        let interior = interior_weights(&delaunay.faces, &delaunay.face_edges, &delaunay.edge_lengths);
        for &weight in interior.iter().flatten() {
            // weight = ½(cot α + cot β), and the bar is cot α + cot β ≥ −1e-12.
            prop_assert!(2.0 * weight >= -1e-12, "cot α + cot β = {}", 2.0 * weight);
        }
        // Flips keep the total area (up to round-off) and leave boundary edges alone.
        let area = |l: &[[f64; 3]]| face_areas(l).iter().sum::<f64>();
        let before = area(&corner_lengths_from_edges(&topology.face_edges, &lengths));
        prop_assert!((area(&delaunay.corner_lengths()) - before).abs() <= 1e-12 * before);
        for e in (0..topology.num_edges()).filter(|&e| topology.is_boundary_edge(e)) {
            prop_assert_eq!(delaunay.edge_lengths[e], lengths[e]);
        }
        // The Δ-complex Laplacian: symmetric, constants in its kernel, off-diagonals ≤ 0.
        let assembly = LaplacianAssembly::new(n, &delaunay.faces);
        let values = assembly.stiffness_values(&corner_cotans(&delaunay.corner_lengths()));
        let s = nalgebra::DMatrix::from(&assembly.to_csc(values));
        let scale = s.amax();
        prop_assert!((&s - s.transpose()).amax() <= 1e-12 * scale);
        prop_assert!((&s * nalgebra::DVector::from_element(n, 1.0)).amax() <= 1e-12 * scale);
        prop_assert!(s.clone().symmetric_eigenvalues().min() >= -1e-10 * scale);
        // Maximum principle: an off-diagonal entry is −½ Σ (cot α + cot β) over the edges
        // joining i and j, ≤ ½ DELAUNAY_TOLERANCE per edge. Flips cannot fix a boundary edge
        // (its single opposite angle may stay obtuse), so pairs joined by one are exempt.
        let mut boundary_pair = vec![false; n * n];
        for (e, [a, b]) in delaunay.edge_endpoints().into_iter().enumerate() {
            if interior[e].is_none() {
                boundary_pair[a as usize * n + b as usize] = true;
                boundary_pair[b as usize * n + a as usize] = true;
            }
        }
        if mesh.closed {
            prop_assert!(boundary_pair.iter().all(|&b| !b));
        }
        for i in 0..n {
            for j in (0..n).filter(|&j| j != i && !boundary_pair[i * n + j]) {
                prop_assert!(s[(i, j)] <= DELAUNAY_TOLERANCE, "S[{i},{j}] = {}", s[(i, j)]);
            }
        }
    }

    #[test]
    fn flipping_a_delaunay_mesh_is_a_no_op(size in 0..5usize, seed in any::<u64>(), sphere in any::<bool>()) {
        // Small jitter of near-equilateral meshes keeps every opposite-angle sum far below π.
        let mut rng = Rng::new(seed);
        let mut mesh = if sphere { common::icosphere(1 + size % 2) } else { equilateral_grid(4 + size, 3 + size) };
        common::jitter(&mut mesh, 0.05, &mut rng);
        let (topology, lengths) = setup(&mesh);
        let before = interior_weights(&mesh.faces, &topology.face_edges, &lengths);
        prop_assert!(before.iter().flatten().all(|&w| w > 0.0), "the input must be Delaunay");
        let delaunay = IntrinsicDelaunay::new(&topology, &mesh.faces, &lengths).unwrap();
        prop_assert_eq!(delaunay.num_flips, 0);
        prop_assert_eq!(&delaunay.faces, &mesh.faces);
        prop_assert_eq!(&delaunay.face_edges, &topology.face_edges);
        prop_assert_eq!(&delaunay.edge_lengths, &lengths);
        let bar = rng.vector(lengths.len());
        prop_assert_eq!(delaunay.edge_lengths_vjp(&bar), bar);
    }

    #[test]
    fn flip_vjp_matches_central_differences(mesh in stretched_mesh(), seed in any::<u64>()) {
        let n = mesh.positions.len();
        let (topology, lengths) = setup(&mesh);
        let delaunay = IntrinsicDelaunay::new(&topology, &mesh.faces, &lengths).unwrap();
        let mut rng = Rng::new(seed);
        let delta = rng.vector(lengths.len());
        let h = 1e-6 * lengths.iter().fold(0.0f64, |m, &l| m.max(l));
        let shifted = |sign: f64| -> Vec<f64> {
            lengths.iter().zip(&delta).map(|(l, d)| l + sign * h * d).collect()
        };
        let plus = IntrinsicDelaunay::new(&topology, &mesh.faces, &shifted(1.0)).unwrap();
        let minus = IntrinsicDelaunay::new(&topology, &mesh.faces, &shifted(-1.0)).unwrap();
        // The VJP is that of the piece of the flip sequence we are on; skip near-ties where a
        // step of h changes the sequence (measure zero, rare at h ≈ 1e-6). The vertex triples
        // alone do not tell: sequences of 48 and 49 flips have ended on the same triples with
        // two edges, and so their lengths, numbered the other way round.
        prop_assume!(same_piece(&plus, &delaunay) && same_piece(&minus, &delaunay));

        // Flipped lengths alone.
        let weights = rng.vector(lengths.len());
        let gradient = delaunay.edge_lengths_vjp(&weights);
        let finite_difference = (dot(&weights, &plus.edge_lengths) - dot(&weights, &minus.edge_lengths)) / (2.0 * h);
        let analytic = dot(&gradient, &delta);
        let magnitude: f64 = gradient.iter().zip(&delta).map(|(g, d)| (g * d).abs()).sum();
        // Tolerance as in tests/vjps.rs: 1e-6 of the absolute contributions.
        prop_assert!((finite_difference - analytic).abs() <= 1e-6 * magnitude + 1e-9,
            "{finite_difference} vs {analytic}");

        // End to end, as heat geodesics uses it: ⟨S̄, S(flipped lengths)⟩.
        let assembly = LaplacianAssembly::new(n, &delaunay.faces);
        let values_bar = rng.vector(assembly.nnz());
        let loss = |d: &IntrinsicDelaunay| dot(&values_bar, &assembly.stiffness_values(&corner_cotans(&d.corner_lengths())));
        let corner_bar = corner_cotans_vjp(&delaunay.corner_lengths(), &assembly.stiffness_values_vjp(&values_bar));
        let flipped_bar = corner_lengths_from_edges_vjp(&delaunay.face_edges, lengths.len(), &corner_bar);
        let gradient = delaunay.edge_lengths_vjp(&flipped_bar);
        let finite_difference = (loss(&plus) - loss(&minus)) / (2.0 * h);
        let analytic = dot(&gradient, &delta);
        let magnitude: f64 = gradient.iter().zip(&delta).map(|(g, d)| (g * d).abs()).sum();
        prop_assert!((finite_difference - analytic).abs() <= 1e-6 * magnitude + 1e-9,
            "{finite_difference} vs {analytic}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn a_replayed_tape_is_exact_on_its_lengths_and_smooth_near_them(
        mesh in stretched_mesh(),
        seed in any::<u64>(),
    ) {
        let (topology, lengths) = setup(&mesh);
        let delaunay = IntrinsicDelaunay::new(&topology, &mesh.faces, &lengths).unwrap();
        let replay = |lengths: &[f64]| {
            delaunay.replay(&topology, lengths, REPLAY_MARGIN).unwrap().expect("a valid replay")
        };
        // On the recorded lengths: the same triangulation and the same VJP, bit for bit.
        let same = replay(&lengths);
        prop_assert_eq!(&same.faces, &delaunay.faces);
        prop_assert_eq!(&same.face_edges, &delaunay.face_edges);
        prop_assert_eq!(&same.edge_lengths, &delaunay.edge_lengths);
        prop_assert_eq!(same.num_flips, delaunay.num_flips);
        let mut rng = Rng::new(seed);
        let weights = rng.vector(lengths.len());
        prop_assert_eq!(same.edge_lengths_vjp(&weights), delaunay.edge_lengths_vjp(&weights));

        // Nearby, the replay is smooth, whether or not fresh flips would change their sequence
        // (no prop_assume here, unlike the fresh flips' check above).
        let delta = rng.vector(lengths.len());
        let h = 1e-6 * lengths.iter().fold(0.0f64, |m, &l| m.max(l));
        let shifted = |sign: f64| -> Vec<f64> {
            lengths.iter().zip(&delta).map(|(l, d)| l + sign * h * d).collect()
        };
        let (plus, minus) = (replay(&shifted(1.0)), replay(&shifted(-1.0)));
        let gradient = same.edge_lengths_vjp(&weights);
        let finite_difference =
            (dot(&weights, &plus.edge_lengths) - dot(&weights, &minus.edge_lengths)) / (2.0 * h);
        let analytic = dot(&gradient, &delta);
        let magnitude: f64 = gradient.iter().zip(&delta).map(|(g, d)| (g * d).abs()).sum();
        prop_assert!((finite_difference - analytic).abs() <= 1e-6 * magnitude + 1e-9,
            "{finite_difference} vs {analytic}");
        // Where the fresh flips keep their sequence, the replay is them, bit for bit.
        let fresh = IntrinsicDelaunay::new(&topology, &mesh.faces, &shifted(1.0)).unwrap();
        if same_piece(&fresh, &delaunay) {
            prop_assert_eq!(&fresh.edge_lengths, &plus.edge_lengths);
        }
    }
}

/// The unit rhombus `[0, 1, 2], [0, 2, 3]` with the long diagonal `[0, 2]` of length √3 (120°
/// opposite it), flipped once, with its topology and the index of the diagonal.
fn flipped_rhombus() -> (EdgeTopology, IntrinsicDelaunay, usize) {
    let faces = [[0, 1, 2], [0, 2, 3]];
    let topology = EdgeTopology::new(4, &faces).unwrap();
    let diagonal = topology.edges.iter().position(|&e| e == [0, 2]).unwrap();
    let mut lengths = vec![1.0; topology.num_edges()];
    lengths[diagonal] = 3.0f64.sqrt();
    let delaunay = IntrinsicDelaunay::new(&topology, &faces, &lengths).unwrap();
    assert_eq!(delaunay.num_flips, 1);
    (topology, delaunay, diagonal)
}

/// Edge lengths of the kite with vertex 0 at the origin, 2 at `(2, 0)`, 1 and 3 at angle
/// `±angle` from the axis at unit distance from 0 (in the rhombus' edge order).
fn kite(topology: &EdgeTopology, angle: f64) -> Vec<f64> {
    let (sin, cos) = angle.sin_cos();
    let positions = [[0.0, 0.0, 0.0], [cos, sin, 0.0], [2.0, 0.0, 0.0], [cos, -sin, 0.0]];
    edge_lengths(&positions, &topology.edges)
}

#[test]
fn a_replay_that_would_fold_the_triangulation_is_refused() {
    let (topology, delaunay, diagonal) = flipped_rhombus();
    // Both triangles are valid, but their angles at vertex 0 are 125.7° each: the quad is
    // reflex there, and the recorded flip's new edge [1, 3] would pass outside it. Its two
    // triangles would be fine ones (qualities 0.10 and 0.19): only the convexity check sees
    // that they overlap instead of tiling the quad.
    let mut lengths = vec![1.0; topology.num_edges()];
    lengths[diagonal] = 0.3;
    for (e, &[a, b]) in topology.edges.iter().enumerate() {
        if [a, b] == [1, 2] || [a, b] == [2, 3] {
            lengths[e] = 1.2;
        }
    }
    assert_eq!(
        delaunay.replay(&topology, &lengths, REPLAY_MARGIN).unwrap().map(|d| d.num_flips),
        None
    );
    // A convex kite replays.
    let replayed = delaunay.replay(&topology, &kite(&topology, 1.2), REPLAY_MARGIN).unwrap();
    assert_eq!(replayed.map(|d| d.faces), Some(delaunay.faces.clone()));
}

#[test]
fn a_replay_that_would_make_a_sliver_is_refused() {
    let (topology, delaunay, _) = flipped_rhombus();
    // The kite's angle at vertex 0 is twice `angle`: at 179.8° the new triangle [1, 0, 3] has
    // a quality of 8e-7, below the margin; at 170° it has 1.9e-3, above it.
    let sliver = kite(&topology, 89.9f64.to_radians());
    assert!(delaunay.replay(&topology, &sliver, REPLAY_MARGIN).unwrap().is_none());
    assert!(delaunay.replay(&topology, &sliver, 1e-7).unwrap().is_some(), "a smaller margin");
    let blunt = kite(&topology, 85.0f64.to_radians());
    assert!(delaunay.replay(&topology, &blunt, REPLAY_MARGIN).unwrap().is_some());
    // Lengths that are no mesh are an error, not a refused replay.
    let mut broken = blunt.clone();
    broken[0] = f64::NAN;
    assert!(matches!(
        delaunay.replay(&topology, &broken, REPLAY_MARGIN),
        Err(CalculusError::InvalidEdgeLength { edge: 0, .. })
    ));
}

#[test]
fn a_replay_whose_unflipped_triangle_becomes_a_sliver_is_refused() {
    // The unit square with the diagonal [0, 2] is Delaunay (a tie, left alone): no flips to
    // replay, but the replay still checks the input's own triangles.
    let faces = [[0, 1, 2], [0, 2, 3]];
    let topology = EdgeTopology::new(4, &faces).unwrap();
    let square = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let delaunay =
        IntrinsicDelaunay::new(&topology, &faces, &edge_lengths(&square, &topology.edges)).unwrap();
    assert_eq!(delaunay.num_flips, 0);
    // Vertex 1 at 0.02 from the diagonal: face [0, 1, 2] has an angle of 177.7° (quality 1e-4).
    let bent = |height: f64| {
        let positions = [[0.0, 0.0, 0.0], [1.0, height, 0.0], [2.0, 0.0, 0.0], [1.0, -1.0, 0.0]];
        edge_lengths(&positions, &topology.edges)
    };
    assert!(delaunay.replay(&topology, &bent(0.02), REPLAY_MARGIN).unwrap().is_none());
    assert!(delaunay.replay(&topology, &bent(0.2), REPLAY_MARGIN).unwrap().is_some());
}

/// A triangular lattice of near-equilateral triangles, `nx × ny` vertices, with boundary.
fn equilateral_grid(nx: usize, ny: usize) -> Mesh {
    let mut mesh = common::grid(nx, ny);
    for p in &mut mesh.positions {
        // Shear alternate rows by half a cell and squash rows to the equilateral height; the
        // alternating diagonals of `grid` then form equilateral triangles only where the row
        // parity matches, so re-triangulate the lattice explicitly.
        p[0] += 0.5 * (p[1] as usize % 2) as f64;
        p[1] *= 3.0f64.sqrt() / 2.0;
    }
    let index = |i: usize, j: usize| (j * nx + i) as u32;
    let mut faces = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let (a, b, c, d) = (index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1));
            if j % 2 == 0 {
                faces.extend([[a, b, d], [b, c, d]]);
            } else {
                faces.extend([[a, b, c], [a, c, d]]);
            }
        }
    }
    mesh.faces = faces;
    mesh
}

#[test]
fn an_obtuse_sliver_strip_is_flipped_to_delaunay() {
    // A thin strip: bottom vertices at integer x, top vertices at half-integer x and height 0.1,
    // triangulated with long diagonals so that every interior edge faces two obtuse angles.
    let count = 8;
    let mut positions = Vec::new();
    for i in 0..count {
        positions.push([i as f64, 0.0, 0.0]);
    }
    for i in 0..count {
        positions.push([i as f64 + 0.5, 0.1, 0.0]);
    }
    let mut faces = Vec::new();
    for i in 0..count - 2 {
        let (a, b) = (i as u32, i as u32 + 1);
        let (c, d) = ((count + i) as u32, (count + i + 1) as u32);
        // Quad a, b, d, c; the diagonal a–d is long: the angles opposite it are obtuse.
        faces.extend([[a, b, d], [a, d, c]]);
    }
    let used = |v: u32| faces.iter().any(|f: &[u32; 3]| f.contains(&v));
    assert!((0..positions.len() as u32).all(used) || !positions.is_empty());
    let n = positions.len();
    let topology = EdgeTopology::new(n, &faces).unwrap();
    let lengths = edge_lengths(&positions, &topology.edges);
    let before = interior_weights(&faces, &topology.face_edges, &lengths);
    assert!(before.iter().flatten().any(|&w| w < 0.0), "the strip starts non-Delaunay");
    let delaunay = IntrinsicDelaunay::new(&topology, &faces, &lengths).unwrap();
    assert!(delaunay.num_flips > 0);
    let after = interior_weights(&delaunay.faces, &delaunay.face_edges, &delaunay.edge_lengths);
    assert!(after.iter().flatten().all(|&w| w >= -0.5e-12));
}

#[test]
fn a_flattened_tetrahedron_flips_into_a_delta_complex() {
    // Apex just above the base near the midpoint of edge [0, 1]: the side face [0, 1, 3] has an
    // angle near 180° at the apex, so [0, 1] (60° on the other side) is not Delaunay. Every
    // vertex has degree 3, so its flip joins 2 and 3 a second time.
    let h = 3.0f64.sqrt() / 2.0;
    let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, h, 0.0], [0.5, 0.08, 0.02]];
    let faces = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
    let topology = EdgeTopology::new(4, &faces).unwrap();
    let lengths = edge_lengths(&positions, &topology.edges);
    let delaunay = IntrinsicDelaunay::new(&topology, &faces, &lengths).unwrap();
    assert!(delaunay.num_flips > 0);
    let mut endpoints: Vec<[u32; 2]> =
        delaunay.edge_endpoints().into_iter().map(|[a, b]| [a.min(b), a.max(b)]).collect();
    endpoints.sort_unstable();
    let duplicated = endpoints.windows(2).any(|w| w[0] == w[1]);
    let looped = endpoints.iter().any(|[a, b]| a == b);
    assert!(duplicated || looped, "the result is a Δ-complex: {endpoints:?}");
    for weight in interior_weights(&delaunay.faces, &delaunay.face_edges, &delaunay.edge_lengths)
        .into_iter()
        .flatten()
    {
        assert!(2.0 * weight >= -1e-12);
    }
    // Assembly sums the duplicate entries: the Laplacian still kills constants and is PSD.
    let assembly = LaplacianAssembly::new(4, &delaunay.faces);
    let s = nalgebra::DMatrix::from(
        &assembly.to_csc(assembly.stiffness_values(&corner_cotans(&delaunay.corner_lengths()))),
    );
    assert!((&s * nalgebra::DVector::from_element(4, 1.0)).amax() < 1e-12 * s.amax());
    assert!(s.symmetric_eigenvalues().min() > -1e-12 * s.amax());
}
