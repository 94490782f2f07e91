//! `Triangulation::Fixed`: one intrinsic triangulation kept along a sequence of geometries.
//! Across a change of the Delaunay flips the fixed mode's distances are smooth and its VJP
//! matches finite differences while the Delaunay mode's jump; on its reference geometry it is
//! the Delaunay mode bit for bit; it re-triangulates (and says so) when a replayed triangle
//! becomes invalid; and near the reference its distances are close to the Delaunay mode's.

mod common;

use common::{Mesh, Random, named_mesh};
use heat_geodesics::{HeatError, HeatGeodesicSolver, HeatOptions, Sources, Triangulation};
use mesh_calculus::REPLAY_MARGIN;

fn options(triangulation: Triangulation) -> HeatOptions {
    HeatOptions { triangulation, ..Default::default() }
}

fn solver(mesh: &Mesh, triangulation: Triangulation) -> HeatGeodesicSolver {
    HeatGeodesicSolver::new(mesh.positions.len(), &mesh.faces, options(triangulation)).unwrap()
}

/// `positions + s · direction`.
fn moved(positions: &[[f64; 3]], direction: &[[f64; 3]], s: f64) -> Vec<[f64; 3]> {
    positions.iter().zip(direction).map(|(p, d)| [0, 1, 2].map(|c| p[c] + s * d[c])).collect()
}

/// A seeded direction: every coordinate uniform in [−1, 1).
fn random_direction(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut random = Random(seed);
    (0..n).map(|_| [random.symmetric(), random.symmetric(), random.symmetric()]).collect()
}

/// The sum of all-pairs distances.
fn summed_distances(solver: &mut HeatGeodesicSolver, positions: &[[f64; 3]]) -> f64 {
    solver.distances(positions, &Sources::All).unwrap().values.iter().sum()
}

/// Flips of the Delaunay mode at `positions`.
fn delaunay_flips(solver: &mut HeatGeodesicSolver, positions: &[[f64; 3]]) -> usize {
    solver.prefactor(positions).unwrap();
    solver.num_flips()
}

/// The first `s` in `(0, step · steps]` along `direction` where the Delaunay mode's flip count
/// changes, bisected to an interval `(below, above)` of width ≤ `width`, with the counts on
/// either side.
fn first_flip_change(
    mesh: &Mesh,
    direction: &[[f64; 3]],
    step: f64,
    steps: usize,
    width: f64,
) -> Option<(f64, f64, usize, usize)> {
    let mut solver = solver(mesh, Triangulation::Delaunay);
    let mut flips = |s: f64| delaunay_flips(&mut solver, &moved(&mesh.positions, direction, s));
    let start = flips(0.0);
    let index = (1..=steps).find(|&i| flips(i as f64 * step) != start)?;
    let (mut below, mut above) = ((index - 1) as f64 * step, index as f64 * step);
    while above - below > width {
        let middle = 0.5 * (below + above);
        if flips(middle) == start {
            below = middle;
        } else {
            above = middle;
        }
    }
    Some((below, above, flips(below), flips(above)))
}

/// A directional derivative of the summed distances against its central difference.
#[derive(Debug)]
struct Directional {
    /// `⟨∇L, direction⟩` from the VJP.
    analytic: f64,
    /// `(L(x + εd) − L(x − εd)) / 2ε`.
    fd: f64,
    /// `(fd − analytic) / analytic`.
    error: f64,
    /// Re-triangulations of the fixed mode on the way (0 in Delaunay mode).
    retriangulations: usize,
}

/// The directional derivative of the summed all-pairs distances along `direction` at
/// `positions` against central differences of `step`, on a new solver that factors
/// `reference` first (the fixed mode's reference; `positions` when `None`).
fn directional_error(
    mesh: &Mesh,
    triangulation: Triangulation,
    reference: Option<&[[f64; 3]]>,
    positions: &[[f64; 3]],
    direction: &[[f64; 3]],
    step: f64,
) -> Directional {
    let mut solver = solver(mesh, triangulation);
    solver.prefactor(reference.unwrap_or(positions)).unwrap();
    let (distances, state) = solver.forward(positions, &Sources::All).unwrap();
    let gradient = state.vjp(&vec![1.0; distances.values.len()]).unwrap();
    let analytic: f64 = (gradient.positions.iter().zip(direction))
        .map(|(g, d)| g[0] * d[0] + g[1] * d[1] + g[2] * d[2])
        .sum();
    let plus = summed_distances(&mut solver, &moved(positions, direction, step));
    let minus = summed_distances(&mut solver, &moved(positions, direction, -step));
    let fd = (plus - minus) / (2.0 * step);
    let retriangulations = solver.num_retriangulations();
    Directional { analytic, fd, error: (fd - analytic) / analytic, retriangulations }
}

#[test]
fn fixed_distances_are_smooth_across_a_change_of_the_delaunay_flips() {
    let mesh = named_mesh("bumpy1000");
    let direction = random_direction(mesh.positions.len(), 7);
    // === A change of the Delaunay flips along the direction, bisected to Δs ≤ 1e-13.
    let (below, above, flips_below, flips_above) =
        first_flip_change(&mesh, &direction, 1e-5, 200, 1e-13).expect("a flip change");
    println!("Delaunay flips {flips_below} → {flips_above} between s = {below:e} and {above:e}");
    assert_ne!(flips_below, flips_above);

    // === The summed distances on either side: a jump in Delaunay mode, none in fixed mode
    // (whose reference is the midpoint, on the side of `below` or `above`).
    let reference = moved(&mesh.positions, &direction, 0.5 * (below + above));
    let before = moved(&mesh.positions, &direction, below);
    let after = moved(&mesh.positions, &direction, above);
    let mut delaunay = solver(&mesh, Triangulation::Delaunay);
    let delaunay_jump =
        summed_distances(&mut delaunay, &after) - summed_distances(&mut delaunay, &before);
    let total = summed_distances(&mut delaunay, &reference);
    let mut fixed = solver(&mesh, Triangulation::Fixed);
    fixed.prefactor(&reference).unwrap();
    let fixed_flips = fixed.num_flips();
    let fixed_jump = summed_distances(&mut fixed, &after) - summed_distances(&mut fixed, &before);
    println!(
        "summed distances {total:.6e}: over Δs = {:.1e} they move by {delaunay_jump:.3e} \
         (Delaunay, {:.1e} relative) and {fixed_jump:.1e} (fixed)",
        above - below,
        delaunay_jump.abs() / total,
    );
    assert_eq!(fixed.num_retriangulations(), 0, "the replay stays valid");
    assert_eq!(fixed.num_flips(), fixed_flips, "the same flips on both sides");
    assert!(delaunay_jump.abs() > 1e-6 * total, "a jump: {delaunay_jump:e} of {total:e}");
    assert!(fixed_jump.abs() < 1e-6 * delaunay_jump.abs(), "no jump: {fixed_jump:e}");

    // === Finite differences whose steps straddle the change: the Delaunay mode's are off by
    // the jump over 2ε, the fixed mode's agree with its VJP (to O(ε²)). On the reference both
    // modes have the same VJP, bit for bit.
    for (step, tolerance) in [(1e-4, 1e-3), (1e-5, 1e-5)] {
        let delaunay =
            directional_error(&mesh, Triangulation::Delaunay, None, &reference, &direction, step);
        let fixed =
            directional_error(&mesh, Triangulation::Fixed, None, &reference, &direction, step);
        println!(
            "ε = {step:.0e}: VJP {:.6e}; central difference {:.6e} (Delaunay, error {:.2e}), \
             {:.6e} (fixed, error {:.2e})",
            fixed.analytic, delaunay.fd, delaunay.error, fixed.fd, fixed.error
        );
        assert_eq!(delaunay.analytic.to_bits(), fixed.analytic.to_bits());
        assert_eq!(fixed.retriangulations, 0);
        assert!(delaunay.error.abs() > 0.5, "Delaunay mode across the change: {delaunay:?}");
        assert!(fixed.error.abs() < tolerance, "fixed mode across the change: {fixed:?}");

        // Off the reference: at `after`, where the Delaunay mode has the other flips, the
        // fixed mode replays those of `before`, and its VJP is the replay's derivative.
        let replayed =
            directional_error(&mesh, Triangulation::Fixed, Some(&before), &after, &direction, step);
        println!("ε = {step:.0e}, replayed: error {:.2e}", replayed.error);
        assert_eq!(replayed.retriangulations, 0);
        assert!(replayed.error.abs() < tolerance, "replayed geometry: {replayed:?}");
    }
}

#[test]
fn the_vjp_of_a_replayed_geometry_matches_finite_differences_in_every_coordinate() {
    // An icosphere stretched to an ellipsoid 3 × 1 × 1 and jittered (obtuse triangles:
    // flips), and a geometry 0.03 away from it on which the reference's flips are replayed
    // where the geometry's own Delaunay flips are others.
    let mut reference = common::jitter(&common::icosphere(1), 0.05, &mut Random(3));
    reference.positions.iter_mut().for_each(|p| p[0] *= 3.0);
    let direction = random_direction(reference.positions.len(), 17);
    let positions = moved(&reference.positions, &direction, 0.03);
    let mut fixed = solver(&reference, Triangulation::Fixed);
    fixed.prefactor(&reference.positions).unwrap();
    let flips = fixed.num_flips();
    let mut delaunay = solver(&reference, Triangulation::Delaunay);
    delaunay.prefactor(&positions).unwrap();
    println!("{flips} flips replayed; the geometry's own Delaunay flips: {}", delaunay.num_flips());
    let (distances, state) = fixed.forward(&positions, &Sources::All).unwrap();
    assert!(flips > 0 && fixed.num_flips() == flips && fixed.num_retriangulations() == 0);
    assert_ne!(delaunay.num_flips(), flips, "the replay is not the geometry's own Delaunay");
    let mut random = Random(19);
    let bar: Vec<f64> = distances.values.iter().map(|_| random.symmetric()).collect();
    let gradient = state.vjp(&bar).unwrap();
    let error = common::finite_difference_error(&positions, &gradient.positions, 1e-5, |p| {
        let d = fixed.distances(p, &Sources::All).unwrap();
        d.values.iter().zip(&bar).map(|(a, b)| a * b).sum()
    });
    println!("relative error {error:e}");
    assert_eq!(fixed.num_retriangulations(), 0);
    assert!(error <= 1e-5, "relative error {error:e}");
}

/// Bits of the distances and of the gradient of `⟨D̄, D⟩` for a fixed `D̄`.
fn bits(solver: &mut HeatGeodesicSolver, positions: &[[f64; 3]]) -> (Vec<u64>, Vec<u64>) {
    let (distances, state) = solver.forward(positions, &Sources::All).unwrap();
    let bar: Vec<f64> = (0..distances.values.len()).map(|i| 0.5 + (i % 7) as f64).collect();
    let gradient = state.vjp(&bar).unwrap();
    (
        distances.values.iter().map(|d| d.to_bits()).collect(),
        gradient.positions.iter().flatten().map(|g| g.to_bits()).collect(),
    )
}

#[test]
fn on_its_reference_the_fixed_mode_is_the_delaunay_mode_bit_for_bit() {
    let mesh = named_mesh("bumpy1000");
    let direction = random_direction(mesh.positions.len(), 11);
    let other = moved(&mesh.positions, &direction, 1e-3);
    let expected = bits(&mut solver(&mesh, Triangulation::Delaunay), &mesh.positions);

    // The first geometry is the reference; back on it after another, the replay of its own
    // flips gives the same bits again.
    let mut fixed = solver(&mesh, Triangulation::Fixed);
    assert_eq!(bits(&mut fixed, &mesh.positions), expected);
    let flips = fixed.num_flips();
    assert!(flips > 100, "the scan needs flips ({flips})");
    fixed.prefactor(&other).unwrap();
    assert_eq!(bits(&mut fixed, &mesh.positions), expected);
    assert_eq!((fixed.num_flips(), fixed.num_retriangulations()), (flips, 0));

    // An explicit reference replaces the first geometry's: the same bits as a solver that
    // started there.
    let mut anchored = solver(&mesh, Triangulation::Fixed);
    anchored.prefactor(&other).unwrap();
    anchored.set_reference_geometry(&mesh.positions).unwrap();
    let nearby = moved(&mesh.positions, &direction, -2e-3);
    assert_eq!(bits(&mut anchored, &nearby), bits(&mut fixed, &nearby));
    assert_eq!(bits(&mut anchored, &mesh.positions), expected);

    // The other modes have no reference to set; plain mode ignores the choice.
    let refused = solver(&mesh, Triangulation::Delaunay).set_reference_geometry(&mesh.positions);
    assert!(matches!(refused, Err(HeatError::InvalidOption { name: "triangulation", .. })));
    let plain = |triangulation| {
        let options = HeatOptions { robust: false, ..options(triangulation) };
        let mut solver =
            HeatGeodesicSolver::new(mesh.positions.len(), &mesh.faces, options).unwrap();
        (bits(&mut solver, &nearby), solver.num_flips(), solver.num_retriangulations())
    };
    assert_eq!(plain(Triangulation::Fixed), plain(Triangulation::Delaunay));
}

/// The flat rhombus `[0, 1, 2], [0, 2, 3]` with vertex 0 at `(x, 0)`, 1 and 3 at `(0, ±½)`
/// and 2 at `(√3/2, 0)`. At `x = −√3/2` the sides are 1 and the diagonal [0, 2] faces two
/// angles of 120°, so robust mode flips it to [1, 3]; at `x = −1/(2√3)` the four vertices are
/// on one circle, the Delaunay mode's flip change; as `x` grows further the angle at vertex 0
/// opens up to 180° at `x = 0`, where the flipped triangle [1, 0, 3] is flat, and the quad is
/// reflex beyond.
fn rhombus(x: f64) -> Mesh {
    let half = 0.5 * 3.0f64.sqrt();
    Mesh {
        positions: vec![[x, 0.0, 0.0], [0.0, 0.5, 0.0], [half, 0.0, 0.0], [0.0, -0.5, 0.0]],
        faces: vec![[0, 1, 2], [0, 2, 3]],
    }
}

/// The quality `(s − max side) / s` of the rhombus' flipped triangle [1, 0, 3].
fn flipped_quality(x: f64) -> f64 {
    let side = (x * x + 0.25).sqrt();
    let s = side + 0.5;
    (s - side.max(1.0)) / s
}

#[test]
fn a_replayed_triangle_that_becomes_invalid_makes_a_new_reference() {
    let half = 0.5 * 3.0f64.sqrt();
    let mut fixed = solver(&rhombus(-half), Triangulation::Fixed);
    let mut delaunay = solver(&rhombus(-half), Triangulation::Delaunay);
    let mut path = Vec::new();
    for step in 0..=40 {
        // From the rhombus to x = −0.02, through the Delaunay mode's flip change.
        let x = -half + (half - 0.02) * step as f64 / 40.0;
        let mesh = rhombus(x);
        let d = fixed.distances(&mesh.positions, &Sources::All).unwrap();
        let e = delaunay.distances(&mesh.positions, &Sources::All).unwrap();
        path.push((x, fixed.num_flips(), fixed.num_retriangulations(), delaunay.num_flips()));
        if fixed.num_retriangulations() > 0 {
            // Flipped afresh: the Delaunay mode's result.
            assert_eq!(d, e, "x = {x}");
        }
    }
    println!("(x, fixed flips, re-triangulations, Delaunay flips): {path:?}");
    // The Delaunay mode stops flipping past the circle; the fixed mode keeps the flip until
    // the triangle [1, 0, 3] is thinner than the margin, then flips afresh (and keeps the
    // unflipped diagonal from there on).
    let circle = -0.5 / 3.0f64.sqrt();
    for &(x, fixed_flips, retriangulations, delaunay_flips) in &path {
        assert_eq!(delaunay_flips, usize::from(x < circle), "x = {x}");
        if flipped_quality(x) > REPLAY_MARGIN {
            assert_eq!((fixed_flips, retriangulations), (1, 0), "x = {x}");
        } else {
            assert_eq!((fixed_flips, retriangulations), (0, 1), "x = {x}");
        }
    }
    assert!(flipped_quality(path[40].0) < REPLAY_MARGIN, "the path ends past the margin");
    assert_eq!(fixed.num_retriangulations(), 1, "one re-triangulation on the way");

    // Back at the rhombus the new reference (no flips) is replayed: the fixed mode keeps
    // the unflipped diagonal where the Delaunay mode flips.
    let start = rhombus(-half);
    fixed.prefactor(&start.positions).unwrap();
    assert_eq!((fixed.num_flips(), fixed.num_retriangulations()), (0, 1));

    // A jump across x = 0 folds the replayed flip (the quad is reflex at vertex 0; both
    // triangles it would make are fine ones): refused, and flipped afresh.
    let mut jumped = solver(&start, Triangulation::Fixed);
    jumped.prefactor(&start.positions).unwrap();
    assert_eq!(jumped.num_flips(), 1);
    jumped.prefactor(&rhombus(0.3).positions).unwrap();
    assert_eq!((jumped.num_flips(), jumped.num_retriangulations()), (0, 1));
}

#[test]
fn a_large_move_of_the_scan_re_triangulates_and_then_replays_again() {
    let mesh = named_mesh("bumpy1000");
    let mut random = Random(3);
    // Half a mean edge length (≈ 0.05) of jitter: far from the reference.
    let far = common::jitter(&mesh, 0.05, &mut random).positions;
    let mut fixed = solver(&mesh, Triangulation::Fixed);
    fixed.prefactor(&mesh.positions).unwrap();
    let d = fixed.distances(&far, &Sources::All).unwrap();
    assert_eq!(fixed.num_retriangulations(), 1, "the replay is invalid that far away");
    let e = solver(&mesh, Triangulation::Delaunay).distances(&far, &Sources::All).unwrap();
    assert_eq!(d, e, "flipped afresh: the Delaunay mode's distances");
    // The far geometry is the reference now: a small move from it replays.
    let direction = random_direction(mesh.positions.len(), 5);
    fixed.prefactor(&moved(&far, &direction, 1e-4)).unwrap();
    assert_eq!(fixed.num_retriangulations(), 1);
}

#[test]
fn near_the_reference_the_fixed_distances_are_close_to_the_delaunay_ones() {
    let mesh = named_mesh("bumpy1000");
    let direction = random_direction(mesh.positions.len(), 13);
    let sources = Sources::Vertices((0..1001).step_by(10).collect());
    let mut fixed = solver(&mesh, Triangulation::Fixed);
    fixed.prefactor(&mesh.positions).unwrap();
    let mut delaunay = solver(&mesh, Triangulation::Delaunay);
    let plain_options = HeatOptions { robust: false, ..Default::default() };
    let mut plain =
        HeatGeodesicSolver::new(mesh.positions.len(), &mesh.faces, plain_options).unwrap();
    // Mean |a − b| / mean b over the pairs.
    let difference = |a: &[f64], b: &[f64]| {
        let total: f64 = b.iter().sum();
        a.iter().zip(b).map(|(a, b)| (a - b).abs()).sum::<f64>() / total
    };
    let reference_flips = fixed.num_flips();
    for (s, bound) in [(1e-4, 5e-4), (1e-3, 2e-3), (1e-2, 0.0)] {
        let positions = moved(&mesh.positions, &direction, s);
        let f = fixed.distances(&positions, &sources).unwrap();
        let d = delaunay.distances(&positions, &sources).unwrap();
        let p = plain.distances(&positions, &sources).unwrap();
        let (fixed_off, plain_off) =
            (difference(&f.values, &d.values), difference(&p.values, &d.values));
        println!(
            "s = {s:.0e}: fixed vs Delaunay {fixed_off:.2e}, plain vs Delaunay {plain_off:.2e} \
             (Delaunay flips {} against the reference's {reference_flips}, re-triangulations {})",
            delaunay.num_flips(),
            fixed.num_retriangulations()
        );
        if s < 1e-2 {
            // Replayed: a few edges differ from the Delaunay mode's (4 at 1e-4, 12 at 1e-3).
            assert_eq!(fixed.num_retriangulations(), 0, "s = {s}");
            assert!(fixed_off < bound && fixed_off < 0.05 * plain_off, "s = {s}: {fixed_off}");
        } else {
            // A move of up to 1.7e-2 (a sixth of an edge) makes a replayed triangle thinner
            // than the margin: flipped afresh, the Delaunay mode's distances.
            assert_eq!(fixed.num_retriangulations(), 1, "s = {s}");
            assert_eq!(fixed_off, bound, "s = {s}");
        }
    }
}
