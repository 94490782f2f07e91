//! Shared helpers of the integration tests: small mesh generators, seeded noise, rigid motions,
//! central finite differences and test-only metrics.
#![allow(dead_code)]

use limp_losses::sampling::SplitMix64;
use limp_losses::{LossError, Metric, MetricForward, SourceRows, TermOutput};

/// A small triangle mesh.
#[derive(Debug, Clone)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    pub faces: Vec<[u32; 3]>,
}

/// A uniform number in `[low, high)`.
pub fn uniform(generator: &mut SplitMix64, low: f64, high: f64) -> f64 {
    let unit = (generator.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    low + (high - low) * unit
}

/// The unit icosphere after `subdivisions` midpoint subdivisions (12, 42, 162 vertices):
/// `limp_mesh::generators::icosphere`.
pub fn icosphere(subdivisions: usize) -> Mesh {
    let mesh = limp_mesh::generators::icosphere(subdivisions as u32);
    Mesh { positions: mesh.positions, faces: mesh.faces }
}

/// A torus with `rings × segments` vertices, radii `major > minor`.
pub fn torus(rings: usize, segments: usize, major: f64, minor: f64) -> Mesh {
    let mut positions = Vec::with_capacity(rings * segments);
    for i in 0..rings {
        let u = 2.0 * std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let v = 2.0 * std::f64::consts::PI * j as f64 / segments as f64;
            let r = major + minor * v.cos();
            positions.push([r * u.cos(), r * u.sin(), minor * v.sin()]);
        }
    }
    let index = |i: usize, j: usize| ((i % rings) * segments + (j % segments)) as u32;
    let mut faces = Vec::with_capacity(2 * rings * segments);
    for i in 0..rings {
        for j in 0..segments {
            faces.push([index(i, j), index(i + 1, j), index(i + 1, j + 1)]);
            faces.push([index(i, j), index(i + 1, j + 1), index(i, j + 1)]);
        }
    }
    Mesh { positions, faces }
}

/// An icosphere whose radius varies smoothly with direction (seeded bumps).
pub fn bumpy_sphere(subdivisions: usize, amplitude: f64, seed: u64) -> Mesh {
    let mut mesh = icosphere(subdivisions);
    let mut generator = SplitMix64::new(seed);
    let frequencies: Vec<[f64; 4]> = (0..3)
        .map(|_| {
            [
                uniform(&mut generator, -3.0, 3.0),
                uniform(&mut generator, -3.0, 3.0),
                uniform(&mut generator, -3.0, 3.0),
                uniform(&mut generator, 0.0, 6.3),
            ]
        })
        .collect();
    for p in &mut mesh.positions {
        let bump: f64 = frequencies
            .iter()
            .map(|f| (f[0] * p[0] + f[1] * p[1] + f[2] * p[2] + f[3]).sin())
            .sum();
        let scale = 1.0 + amplitude * bump / 3.0;
        *p = [p[0] * scale, p[1] * scale, p[2] * scale];
    }
    mesh
}

/// The positions moved by independent uniform noise in `[-amount, amount]³`.
pub fn jittered(positions: &[[f64; 3]], amount: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut generator = SplitMix64::new(seed);
    positions
        .iter()
        .map(|p| {
            let mut q = *p;
            for c in &mut q {
                *c += uniform(&mut generator, -amount, amount);
            }
            q
        })
        .collect()
}

/// A proper rotation from a (not necessarily unit) quaternion.
pub fn rotation(quaternion: [f64; 4]) -> [[f64; 3]; 3] {
    let norm = quaternion.iter().map(|q| q * q).sum::<f64>().sqrt();
    let [w, x, y, z] = quaternion.map(|q| q / norm);
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

/// `R·v`.
pub fn rotate(matrix: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for r in 0..3 {
        out[r] = matrix[r][0] * v[0] + matrix[r][1] * v[1] + matrix[r][2] * v[2];
    }
    out
}

/// `R·p + t` for every point.
pub fn rigid_motion(
    positions: &[[f64; 3]],
    matrix: &[[f64; 3]; 3],
    translation: [f64; 3],
) -> Vec<[f64; 3]> {
    positions
        .iter()
        .map(|p| {
            let q = rotate(matrix, p);
            [q[0] + translation[0], q[1] + translation[1], q[2] + translation[2]]
        })
        .collect()
}

/// Dense row-major Euclidean distance matrix.
pub fn euclidean_matrix(positions: &[[f64; 3]]) -> Vec<f64> {
    let n = positions.len();
    let mut out = vec![0.0; n * n];
    for a in 0..n {
        for b in 0..n {
            let d: f64 = (0..3).map(|c| (positions[a][c] - positions[b][c]).powi(2)).sum();
            out[a * n + b] = d.sqrt();
        }
    }
    out
}

/// Checks an analytic gradient against central differences of `value` (step `step`), with
/// `|analytic − numeric| ≤ absolute + relative·|analytic|` per coordinate.
pub fn assert_gradient_matches(
    label: &str,
    positions: &[[f64; 3]],
    analytic: &[[f64; 3]],
    value: impl Fn(&[[f64; 3]]) -> f64,
    step: f64,
    absolute: f64,
    relative: f64,
) {
    assert_eq!(analytic.len(), positions.len(), "{label}: gradient length");
    let mut worst = 0.0_f64;
    let mut moved = positions.to_vec();
    for v in 0..positions.len() {
        for c in 0..3 {
            moved[v][c] = positions[v][c] + step;
            let plus = value(&moved);
            moved[v][c] = positions[v][c] - step;
            let minus = value(&moved);
            moved[v][c] = positions[v][c];
            let numeric = (plus - minus) / (2.0 * step);
            let error = (numeric - analytic[v][c]).abs();
            worst = worst.max(error);
            assert!(
                error <= absolute + relative * analytic[v][c].abs(),
                "{label}: vertex {v} coordinate {c}: analytic {} vs numeric {numeric}",
                analytic[v][c]
            );
        }
    }
    let largest = analytic.iter().flatten().fold(0.0_f64, |m, g| m.max(g.abs()));
    assert!(
        largest > 100.0 * absolute,
        "{label}: the gradient is too small ({largest}) for the check to mean anything"
    );
    let _ = worst;
}

/// The largest absolute gradient coordinate.
pub fn max_abs(gradient: &[[f64; 3]]) -> f64 {
    gradient.iter().flatten().fold(0.0_f64, |m, g| m.max(g.abs()))
}

/// Runs a term and returns its output, panicking on an error.
pub fn ok(output: Result<TermOutput, LossError>) -> TermOutput {
    output.unwrap_or_else(|error| panic!("term failed: {error}"))
}

/// A metric that evaluates fixed rows of another one and never fuses (it exercises the default
/// forward → objective → VJP path of [`Metric::value_and_gradient`]).
#[derive(Debug)]
pub struct FixedRows<M> {
    pub inner: M,
    pub rows: SourceRows,
}

impl<M: Metric> Metric for FixedRows<M> {
    fn name(&self) -> &'static str {
        "fixed-rows"
    }

    fn fingerprint(&self) -> String {
        self.inner.fingerprint()
    }

    fn select_rows(&self, _num_vertices: usize, _seed: u64) -> SourceRows {
        self.rows.clone()
    }

    fn pair_mask(&self) -> Option<&limp_losses::LocalMask<'_>> {
        self.inner.pair_mask()
    }

    fn forward<'a>(
        &'a self,
        positions: &'a [[f64; 3]],
        rows: &SourceRows,
    ) -> Result<MetricForward<'a>, LossError> {
        self.inner.forward(positions, rows)
    }
}

/// The central-difference gradient of `value` at `positions`.
pub fn numeric_gradient(
    positions: &[[f64; 3]],
    value: impl Fn(&[[f64; 3]]) -> f64,
    step: f64,
) -> Vec<[f64; 3]> {
    let mut moved = positions.to_vec();
    let mut gradient = vec![[0.0; 3]; positions.len()];
    for v in 0..positions.len() {
        for c in 0..3 {
            moved[v][c] = positions[v][c] + step;
            let plus = value(&moved);
            moved[v][c] = positions[v][c] - step;
            let minus = value(&moved);
            moved[v][c] = positions[v][c];
            gradient[v][c] = (plus - minus) / (2.0 * step);
        }
    }
    gradient
}

/// `‖a − b‖ / ‖b‖` over all coordinates.
pub fn relative_difference(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let difference: f64 =
        a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| (x - y) * (x - y)).sum();
    let norm: f64 = b.iter().flatten().map(|y| y * y).sum();
    (difference / norm).sqrt()
}
