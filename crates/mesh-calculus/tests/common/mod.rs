//! Small mesh generators for the property tests: jittered icospheres, tori and grids with
//! boundary, random rigid motions and scales, all seeded so a failing case replays exactly.
#![allow(dead_code)]

use proptest::prelude::*;

/// A triangle mesh as plain buffers.
#[derive(Debug, Clone)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    pub faces: Vec<[u32; 3]>,
    /// Whether the mesh has no boundary.
    pub closed: bool,
}

/// SplitMix64: a tiny deterministic generator, so that a proptest seed pins the whole mesh.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [-1, 1).
    pub fn symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    pub fn vector(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.symmetric()).collect()
    }
    pub fn points(&mut self, n: usize) -> Vec<[f64; 3]> {
        (0..n).map(|_| [self.symmetric(), self.symmetric(), self.symmetric()]).collect()
    }
}

/// Unit icosphere after `subdivisions` 1-to-4 splits (12, 42, 162, 642, ... vertices):
/// `limp_mesh::generators::icosphere`.
pub fn icosphere(subdivisions: usize) -> Mesh {
    let mesh = limp_mesh::generators::icosphere(subdivisions as u32);
    Mesh { positions: mesh.positions, faces: mesh.faces, closed: true }
}

/// Torus with `major × minor` vertices, radii 1 and 0.4, quads split along one diagonal.
pub fn torus(major: usize, minor: usize) -> Mesh {
    let mut positions = Vec::with_capacity(major * minor);
    for i in 0..major {
        let u = std::f64::consts::TAU * i as f64 / major as f64;
        for j in 0..minor {
            let v = std::f64::consts::TAU * j as f64 / minor as f64;
            let r = 1.0 + 0.4 * v.cos();
            positions.push([r * u.cos(), r * u.sin(), 0.4 * v.sin()]);
        }
    }
    let index = |i: usize, j: usize| ((i % major) * minor + (j % minor)) as u32;
    let mut faces = Vec::with_capacity(2 * major * minor);
    for i in 0..major {
        for j in 0..minor {
            let (a, b, c, d) = (index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    Mesh { positions, faces, closed: true }
}

/// Planar grid of `nx × ny` vertices on [0, nx−1] × [0, ny−1], quads split along alternating
/// diagonals, with boundary.
pub fn grid(nx: usize, ny: usize) -> Mesh {
    let mut positions = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            positions.push([i as f64, j as f64, 0.0]);
        }
    }
    let index = |i: usize, j: usize| (j * nx + i) as u32;
    let mut faces = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let (a, b, c, d) = (index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1));
            if (i + j) % 2 == 0 {
                faces.extend([[a, b, c], [a, c, d]]);
            } else {
                faces.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    Mesh { positions, faces, closed: false }
}

/// Mean edge length over the faces (each interior edge counted twice; fine for a jitter scale).
pub fn mean_face_edge_length(mesh: &Mesh) -> f64 {
    let mut total = 0.0;
    for face in &mesh.faces {
        for c in 0..3 {
            let p = mesh.positions[face[c] as usize];
            let q = mesh.positions[face[(c + 1) % 3] as usize];
            total += ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        }
    }
    total / (3 * mesh.faces.len()) as f64
}

/// Moves every vertex by up to `amount` × the mean edge length in each coordinate.
pub fn jitter(mesh: &mut Mesh, amount: f64, rng: &mut Rng) {
    let scale = amount * mean_face_edge_length(mesh);
    for p in &mut mesh.positions {
        for x in p.iter_mut() {
            *x += scale * rng.symmetric();
        }
    }
}

/// A random rotation (from a random unit quaternion), scale and translation.
#[derive(Debug, Clone, Copy)]
pub struct Similarity {
    pub rotation: [[f64; 3]; 3],
    pub scale: f64,
    pub translation: [f64; 3],
}

impl Similarity {
    pub fn random(rng: &mut Rng) -> Self {
        let q = loop {
            let q = [rng.symmetric(), rng.symmetric(), rng.symmetric(), rng.symmetric()];
            let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n > 0.1 && n <= 1.0 {
                break q.map(|x| x / n);
            }
        };
        let [w, x, y, z] = q;
        let rotation = [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
        ];
        // Scales from 1/8 to 8, translations up to 10 units.
        let scale = 8f64.powf(rng.symmetric());
        let translation = [10.0 * rng.symmetric(), 10.0 * rng.symmetric(), 10.0 * rng.symmetric()];
        Self { rotation, scale, translation }
    }

    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let mut out = [0.0; 3];
        for i in 0..3 {
            out[i] = self.scale * (r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2])
                + self.translation[i];
        }
        out
    }
}

/// Which family a generated mesh comes from.
#[derive(Debug, Clone, Copy)]
pub enum Family {
    Icosphere,
    Torus,
    Grid,
}

/// Smallest and largest corner angle of the mesh, in degrees.
pub fn corner_angle_range(mesh: &Mesh) -> (f64, f64) {
    let corner_lengths = mesh_calculus::corner_lengths_from_positions(&mesh.positions, &mesh.faces);
    mesh_calculus::corner_angles(&corner_lengths)
        .iter()
        .flatten()
        .map(|angle| angle.to_degrees())
        .fold((180.0f64, 0.0f64), |(smallest, largest), angle| {
            (smallest.min(angle), largest.max(angle))
        })
}

/// Corner angles every generated mesh keeps, in degrees. The unjittered families lie inside
/// (the coarsest torus spans 19.6°–118.4°); a jitter that leaves them, which happens on the
/// coarse tori, is drawn again smaller. Without the bound a corner of 179.5° turned up, whose
/// cotangent's third derivative is too large for the finite-difference checks' step.
pub const CORNER_ANGLES: (f64, f64) = (10.0, 150.0);

/// Builds one mesh of a family, jittered (redrawn at a smaller amount until every corner angle
/// lies in [`CORNER_ANGLES`]), then moved by a random similarity.
pub fn build(family: Family, size: usize, seed: u64) -> Mesh {
    let mut rng = Rng::new(seed);
    let base = match family {
        Family::Icosphere => icosphere(1 + size % 2),
        Family::Torus => torus(6 + size, 5 + size / 2),
        Family::Grid => grid(4 + size, 3 + size),
    };
    let mut amount = 0.15;
    let mut mesh = loop {
        let mut candidate = base.clone();
        jitter(&mut candidate, amount, &mut rng);
        let (smallest, largest) = corner_angle_range(&candidate);
        if smallest >= CORNER_ANGLES.0 && largest <= CORNER_ANGLES.1 {
            break candidate;
        }
        amount *= 0.8;
    };
    let motion = Similarity::random(&mut rng);
    for p in &mut mesh.positions {
        *p = motion.apply(*p);
    }
    mesh
}

/// A strategy over all three families, small sizes and seeds.
pub fn any_mesh() -> impl Strategy<Value = Mesh> {
    (0..3usize, 0..5usize, any::<u64>()).prop_map(|(family, size, seed)| {
        let family = [Family::Icosphere, Family::Torus, Family::Grid][family];
        build(family, size, seed)
    })
}

/// The closed families only.
pub fn closed_mesh() -> impl Strategy<Value = Mesh> {
    (0..2usize, 0..5usize, any::<u64>()).prop_map(|(family, size, seed)| {
        let family = [Family::Icosphere, Family::Torus][family];
        build(family, size, seed)
    })
}

/// Dense copy of a sparse matrix, for entry-wise comparisons on small meshes.
pub fn dense(matrix: &nalgebra_sparse::CscMatrix<f64>) -> nalgebra::DMatrix<f64> {
    nalgebra::DMatrix::from(matrix)
}

/// Largest absolute entry of a dense matrix (0 for an empty one).
pub fn max_abs(matrix: &nalgebra::DMatrix<f64>) -> f64 {
    matrix.iter().fold(0.0, |m, x| m.max(x.abs()))
}
