//! Metric computers for the target cache: Euclidean distances, geodesic distances by the heat
//! method (`heat-geodesics`: all pairs, symmetrized, robust mode), and shortest paths along mesh
//! edges (Dijkstra), a cheap proxy for geodesic distances that overestimates them by a few
//! percent on irregular triangulations.

use crate::cache::MetricComputer;
use limp_mesh::{TriMesh, VertexNeighbors};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// `D_ij = |x_i − x_j|`, all pairs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EuclideanDistances;

impl MetricComputer for EuclideanDistances {
    fn name(&self) -> &str {
        "euclidean"
    }

    fn fingerprint(&self) -> String {
        "euclidean v1".into()
    }

    fn compute(&self, mesh: &TriMesh) -> Result<Vec<f64>, String> {
        Ok(euclidean_distances(&mesh.positions))
    }
}

/// All-pairs Euclidean distances of a point set, `#V × #V` row-major.
pub fn euclidean_distances(positions: &[[f64; 3]]) -> Vec<f64> {
    let n = positions.len();
    let mut values = vec![0.0; n * n];
    values.par_chunks_mut(n.max(1)).enumerate().for_each(|(row, out)| {
        for (col, value) in out.iter_mut().enumerate() {
            *value = distance(positions[row], positions[col]);
        }
    });
    values
}

/// Geodesic distances by the heat method, all pairs, symmetrized (`(D + Dᵀ)/2`), with the
/// options' robust mode (intrinsic Delaunay; on by default).
#[derive(Debug, Clone, PartialEq)]
pub struct HeatGeodesicDistances {
    /// Options of the heat method; `symmetrize` is forced on (the targets are symmetric).
    pub options: heat_geodesics::HeatOptions,
}

impl Default for HeatGeodesicDistances {
    fn default() -> Self {
        Self { options: heat_geodesics::HeatOptions { symmetrize: true, ..Default::default() } }
    }
}

impl MetricComputer for HeatGeodesicDistances {
    fn name(&self) -> &str {
        "heat-geodesic"
    }

    fn fingerprint(&self) -> String {
        // Only what changes the values: panel width and thread count do not. Options added
        // later enter only when they are not their default, so older keys stay valid.
        let options = &self.options;
        let mut key = format!(
            "heat v1 time_step={:?} epsilon={:?} robust={} poisson_regularization={:?} backend={:?}",
            options.time_step,
            options.epsilon,
            options.robust,
            options.poisson_regularization,
            options.backend
        );
        if options.boundary != heat_geodesics::Boundary::default() {
            key += &format!(" boundary={:?}", options.boundary);
        }
        key
    }

    fn compute(&self, mesh: &TriMesh) -> Result<Vec<f64>, String> {
        let options = heat_geodesics::HeatOptions { symmetrize: true, ..self.options.clone() };
        heat_geodesics::geodesic_distances(
            &mesh.positions,
            &mesh.faces,
            &heat_geodesics::Sources::All,
            &options,
        )
        .map(|matrix| matrix.values)
        .map_err(|error| error.to_string())
    }
}

/// Shortest-path distances along the edges of the mesh, all pairs: a proxy for geodesic
/// distances (exact on the edge graph, longer than the surface geodesic by the zig-zag of
/// paths along edges).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EdgeGraphDistances;

impl MetricComputer for EdgeGraphDistances {
    fn name(&self) -> &str {
        "edge-graph"
    }

    fn fingerprint(&self) -> String {
        "edge-graph dijkstra v1".into()
    }

    fn compute(&self, mesh: &TriMesh) -> Result<Vec<f64>, String> {
        let sources: Vec<u32> = (0..mesh.num_vertices() as u32).collect();
        let values = edge_graph_distances(&mesh.positions, &mesh.faces, &sources);
        if let Some(index) = values.iter().position(|value| value.is_infinite()) {
            let n = mesh.num_vertices();
            return Err(format!(
                "vertex {} cannot be reached from vertex {} (the mesh is not connected)",
                index % n,
                index / n
            ));
        }
        Ok(values)
    }
}

/// Edge-graph shortest-path distances from each source, `#sources × #V` row-major; an
/// unreachable vertex reads `f64::INFINITY`.
pub fn edge_graph_distances(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    sources: &[u32],
) -> Vec<f64> {
    let n = positions.len();
    let adjacency = VertexNeighbors::from_faces(n, faces);
    let mut values = vec![f64::INFINITY; sources.len() * n];
    values.par_chunks_mut(n.max(1)).zip(sources).for_each(|(row, &source)| {
        dijkstra(positions, &adjacency, source as usize, row);
    });
    values
}

#[derive(PartialEq)]
struct Candidate {
    distance: f64,
    vertex: usize,
}

impl Eq for Candidate {}

impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap and we pop the nearest vertex first.
        other.distance.total_cmp(&self.distance).then(other.vertex.cmp(&self.vertex))
    }
}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

fn dijkstra(positions: &[[f64; 3]], adjacency: &VertexNeighbors, source: usize, out: &mut [f64]) {
    out.fill(f64::INFINITY);
    out[source] = 0.0;
    let mut heap = BinaryHeap::new();
    heap.push(Candidate { distance: 0.0, vertex: source });
    while let Some(Candidate { distance: settled, vertex }) = heap.pop() {
        if settled > out[vertex] {
            continue;
        }
        for &neighbour in adjacency.of(vertex) {
            let neighbour = neighbour as usize;
            let candidate = settled + self::distance(positions[vertex], positions[neighbour]);
            if candidate < out[neighbour] {
                out[neighbour] = candidate;
                heap.push(Candidate { distance: candidate, vertex: neighbour });
            }
        }
    }
}

pub(crate) fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3×3 grid of unit squares, split along one diagonal: shortest paths are known by hand.
    fn grid() -> TriMesh {
        let mut positions = Vec::new();
        for y in 0..4 {
            for x in 0..4 {
                positions.push([f64::from(x), f64::from(y), 0.0]);
            }
        }
        let mut faces = Vec::new();
        for y in 0..3u32 {
            for x in 0..3u32 {
                let corner = y * 4 + x;
                faces.push([corner, corner + 1, corner + 5]);
                faces.push([corner, corner + 5, corner + 4]);
            }
        }
        TriMesh::new(positions, faces)
    }

    #[test]
    fn dijkstra_follows_edges_and_diagonals() {
        let mesh = grid();
        let values = EdgeGraphDistances.compute(&mesh).unwrap();
        let n = mesh.num_vertices();
        // Corner 0 to corner 15 along three diagonals; to corner 3 along three unit edges.
        assert!((values[15] - 3.0 * 2f64.sqrt()).abs() < 1e-12);
        assert!((values[3] - 3.0).abs() < 1e-12);
        // Corner 3 to corner 12: the diagonals point the other way, so 6 unit steps.
        assert!((values[3 * n + 12] - 6.0).abs() < 1e-12);
        for row in 0..n {
            for col in 0..n {
                assert!((values[row * n + col] - values[col * n + row]).abs() < 1e-12);
                assert!(
                    values[row * n + col]
                        >= distance(mesh.positions[row], mesh.positions[col]) - 1e-12
                );
            }
        }
    }

    #[test]
    fn disconnected_meshes_are_an_error_naming_the_vertices() {
        let mut mesh = grid();
        mesh.positions.push([9.0, 9.0, 9.0]);
        let error = EdgeGraphDistances.compute(&mesh).unwrap_err();
        assert!(error.contains("vertex 16"), "{error}");
    }

    #[test]
    fn heat_geodesics_are_symmetric_and_close_to_great_circles() {
        let mut sphere = limp_mesh::generators::icosphere(3);
        for p in &mut sphere.positions {
            let length = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            *p = p.map(|c| c / length);
        }
        let metric = HeatGeodesicDistances::default();
        let values = metric.compute(&sphere).unwrap();
        let n = sphere.num_vertices();
        let (mut error, mut total) = (0.0, 0.0);
        for row in 0..n {
            for col in 0..n {
                assert!((values[row * n + col] - values[col * n + row]).abs() < 1e-12);
                let [a, b] = [sphere.positions[row], sphere.positions[col]];
                let exact = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).clamp(-1.0, 1.0).acos();
                error += (values[row * n + col] - exact).abs();
                total += exact;
            }
        }
        // Crane et al. report about 1 % mean error at this resolution with t = h².
        assert!(error / total < 0.03, "mean relative error {}", error / total);
        let plain = HeatGeodesicDistances {
            options: heat_geodesics::HeatOptions { robust: false, ..Default::default() },
        };
        assert_ne!(plain.fingerprint(), metric.fingerprint());
        // The boundary treatment changes the values, so the key; the default keeps the key of
        // the caches written before the option existed.
        let averaged = HeatGeodesicDistances {
            options: heat_geodesics::HeatOptions {
                boundary: heat_geodesics::Boundary::Averaged,
                ..Default::default()
            },
        };
        assert_ne!(averaged.fingerprint(), metric.fingerprint());
        assert!(!metric.fingerprint().contains("boundary"), "{}", metric.fingerprint());
    }

    #[test]
    fn euclidean_is_the_definition() {
        let mesh = grid();
        let values = EuclideanDistances.compute(&mesh).unwrap();
        assert_eq!(values[15], 18f64.sqrt());
        assert_eq!(values[16 * 5 + 5], 0.0);
    }
}
