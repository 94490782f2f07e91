//! Meshes and helpers shared by the integration tests: icospheres, a grid, a small OBJ/OFF
//! reader for the committed reference meshes, and a seeded random generator.
#![allow(dead_code)]

use std::collections::HashMap;

/// A triangle mesh as plain arrays.
#[derive(Debug, Clone)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    pub faces: Vec<[u32; 3]>,
}

/// Unit icosphere: an icosahedron subdivided `level` times, vertices projected to the sphere
/// (`10·4^level + 2` vertices: 2 562 at level 4).
pub fn icosphere(level: usize) -> Mesh {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<[f64; 3]> = vec![
        [-1.0, phi, 0.0],
        [1.0, phi, 0.0],
        [-1.0, -phi, 0.0],
        [1.0, -phi, 0.0],
        [0.0, -1.0, phi],
        [0.0, 1.0, phi],
        [0.0, -1.0, -phi],
        [0.0, 1.0, -phi],
        [phi, 0.0, -1.0],
        [phi, 0.0, 1.0],
        [-phi, 0.0, -1.0],
        [-phi, 0.0, 1.0],
    ];
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for p in &mut positions {
        *p = normalize(*p);
    }
    for _ in 0..level {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(faces.len() * 4);
        for &[a, b, c] in &faces {
            let mut midpoint = |i: u32, j: u32| {
                *midpoints.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    let (p, q) = (positions[i as usize], positions[j as usize]);
                    positions.push(normalize([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                    (positions.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (midpoint(a, b), midpoint(b, c), midpoint(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    Mesh { positions, faces }
}

pub fn normalize(p: [f64; 3]) -> [f64; 3] {
    let norm = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    [p[0] / norm, p[1] / norm, p[2] / norm]
}

/// Great-circle distance between two points of the unit sphere.
pub fn great_circle(p: [f64; 3], q: [f64; 3]) -> f64 {
    let cross = [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]];
    let sin = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
    let cos = p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    sin.atan2(cos)
}

/// Reads the vertices and triangles of a small OBJ (`v`, `f` lines; `f a/b/c` forms) or OFF file.
pub fn read_mesh(path: &str) -> Mesh {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    if path.ends_with(".off") {
        let mut tokens = text
            .lines()
            .map(|l| l.split('#').next().unwrap_or(""))
            .flat_map(str::split_whitespace)
            .skip(1);
        let mut next = || tokens.next().expect("truncated OFF");
        let (nv, nf): (usize, usize) = (next().parse().unwrap(), next().parse().unwrap());
        let _edges = next();
        for _ in 0..nv {
            positions.push([
                next().parse().unwrap(),
                next().parse().unwrap(),
                next().parse().unwrap(),
            ]);
        }
        for _ in 0..nf {
            assert_eq!(next(), "3", "only triangles");
            faces.push([next().parse().unwrap(), next().parse().unwrap(), next().parse().unwrap()]);
        }
    } else {
        for line in text.lines() {
            let mut parts = line.split_whitespace();
            match parts.next() {
                Some("v") => {
                    let p: Vec<f64> = parts.take(3).map(|x| x.parse().unwrap()).collect();
                    positions.push([p[0], p[1], p[2]]);
                }
                Some("f") => {
                    let f: Vec<u32> = parts
                        .map(|x| x.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                        .collect();
                    assert_eq!(f.len(), 3, "only triangles");
                    faces.push([f[0], f[1], f[2]]);
                }
                _ => {}
            }
        }
    }
    Mesh { positions, faces }
}

/// Seeded SplitMix64 uniform numbers in [0, 1).
#[derive(Debug, Clone)]
pub struct Random(pub u64);

impl Random {
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [−1, 1).
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }
}

/// Moves every vertex by up to `amount` (relative to 1) in each coordinate.
pub fn jitter(mesh: &Mesh, amount: f64, random: &mut Random) -> Mesh {
    let positions = mesh
        .positions
        .iter()
        .map(|p| {
            [
                p[0] + amount * random.symmetric(),
                p[1] + amount * random.symmetric(),
                p[2] + amount * random.symmetric(),
            ]
        })
        .collect();
    Mesh { positions, faces: mesh.faces.clone() }
}

/// Mean over pairs (s ≠ v) of |d − g| / g, and mean |d − g| / mean g.
pub fn relative_errors(distances: &[f64], exact: &[f64]) -> (f64, f64) {
    let (mut relative, mut count, mut absolute, mut total) = (0.0, 0usize, 0.0, 0.0);
    for (d, g) in distances.iter().zip(exact) {
        if *g > 1e-12 {
            relative += (d - g).abs() / g;
            count += 1;
            absolute += (d - g).abs();
            total += g;
        }
    }
    (relative / count as f64, absolute / total)
}

/// A `columns × rows` torus (radii 3 and 1), `columns · rows` vertices.
pub fn torus(columns: usize, rows: usize) -> Mesh {
    let mut positions = Vec::with_capacity(columns * rows);
    for j in 0..rows {
        let v = 2.0 * std::f64::consts::PI * j as f64 / rows as f64;
        for i in 0..columns {
            let u = 2.0 * std::f64::consts::PI * i as f64 / columns as f64;
            let r = 3.0 + v.cos();
            positions.push([r * u.cos(), r * u.sin(), v.sin()]);
        }
    }
    let index = |i: usize, j: usize| ((j % rows) * columns + i % columns) as u32;
    let mut faces = Vec::with_capacity(2 * columns * rows);
    for j in 0..rows {
        for i in 0..columns {
            let (a, b, c, d) = (index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1));
            faces.extend([[a, b, c], [a, c, d]]);
        }
    }
    Mesh { positions, faces }
}

/// The benchmark meshes by name: `bumpy1000` (the committed decimated mesh, n = 1001),
/// `sphere2562` (icosphere level 4), `torus6890` (130 × 53).
pub fn named_mesh(name: &str) -> Mesh {
    match name {
        "bumpy1000" => {
            read_mesh(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bumpy_decimated.off"))
        }
        "sphere2562" => icosphere(4),
        "torus6890" => torus(130, 53),
        other => panic!("unknown mesh {other} (bumpy1000, sphere2562, torus6890)"),
    }
}
