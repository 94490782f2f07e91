//! The distances of a dataset's target matrices: the heat-method geodesic definition the
//! dataset records ([`HeatGeodesicDistances`], bound to a connectivity as a
//! [`limp_losses::Metric`]), all-pairs Euclidean distances, and shortest paths along mesh edges
//! (Dijkstra), a cheap proxy for geodesic distances that overestimates them by a few percent on
//! irregular triangulations.

use limp_losses::{HeatGeodesicMetric, HeatGeodesicOptions, SourceSampling};
use limp_mesh::VertexNeighbors;
use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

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

/// The definition of a dataset's geodesic targets: heat-method distances, all pairs,
/// symmetrized (`(D + Dᵀ)/2`), with the options' robust mode (intrinsic Delaunay; on by
/// default). [`HeatGeodesicDistances::metric`] binds it to a connectivity as the one distance
/// trait of the workspace, [`limp_losses::Metric`] (forward, VJP, fingerprint), which the
/// cache computes its matrices with and the losses differentiate.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatGeodesicDistances {
    /// Options of the heat method; `symmetrize` is forced on (the targets are symmetric).
    pub options: heat_geodesics::HeatOptions,
}

impl Default for HeatGeodesicDistances {
    /// Robust mode, symmetrized, `t = h²` with `h` the mean edge length of the *input* mesh
    /// ([`heat_geodesics::TimeStep::Coefficient`]), no mollification and the mass-weighted
    /// Poisson shift ([`heat_geodesics::PoissonShift::Mass`]`(1e-6)`): the definition every
    /// dataset and training run has used, kept when `heat-geodesics`' own defaults moved to
    /// geometry-central's conventions (intrinsic `h`, mollification, `δI`), so that targets,
    /// their caches and trained results stay what they were.
    fn default() -> Self {
        Self {
            options: heat_geodesics::HeatOptions {
                symmetrize: true,
                time_step: heat_geodesics::TimeStep::Coefficient(1.0),
                mollification: 0.0,
                poisson_shift: heat_geodesics::PoissonShift::Mass(1e-6),
                ..Default::default()
            },
        }
    }
}

impl HeatGeodesicDistances {
    /// The options of the metric: every row, symmetrized.
    pub fn metric_options(&self) -> HeatGeodesicOptions {
        HeatGeodesicOptions {
            heat: heat_geodesics::HeatOptions { symmetrize: true, ..self.options.clone() },
            sources: SourceSampling::All,
            symmetrize: true,
        }
    }

    /// The metric on the connectivity `faces` of `num_vertices` vertices.
    pub fn metric(
        &self,
        num_vertices: usize,
        faces: &[[u32; 3]],
    ) -> Result<HeatGeodesicMetric, limp_losses::LossError> {
        HeatGeodesicMetric::new(num_vertices, faces, self.metric_options())
    }

    /// The cache key of the metric ([`limp_losses::Metric::fingerprint`]).
    pub fn fingerprint(&self) -> String {
        self.metric_options().fingerprint()
    }

    /// The name of the metric ([`limp_losses::Metric::name`]), the cache's folder.
    pub fn name(&self) -> &'static str {
        "heat-geodesic"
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
    use limp_mesh::TriMesh;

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

    fn all_pairs(mesh: &TriMesh) -> Vec<f64> {
        let sources: Vec<u32> = (0..mesh.num_vertices() as u32).collect();
        edge_graph_distances(&mesh.positions, &mesh.faces, &sources)
    }

    #[test]
    fn dijkstra_follows_edges_and_diagonals() {
        let mesh = grid();
        let values = all_pairs(&mesh);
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
    fn an_unreachable_vertex_is_infinitely_far() {
        let mut mesh = grid();
        mesh.positions.push([9.0, 9.0, 9.0]);
        let values = all_pairs(&mesh);
        assert_eq!(values[16], f64::INFINITY);
        assert_eq!(values[16 * 17 + 16], 0.0);
    }

    #[test]
    fn heat_geodesics_are_symmetric_and_close_to_great_circles() {
        let mut sphere = limp_mesh::generators::icosphere(3);
        for p in &mut sphere.positions {
            let length = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            *p = p.map(|c| c / length);
        }
        let metric = HeatGeodesicDistances::default();
        let bound = metric.metric(sphere.num_vertices(), &sphere.faces).unwrap();
        let values =
            limp_losses::Metric::forward(&bound, &sphere.positions, &limp_losses::SourceRows::All)
                .unwrap()
                .distances;
        // The metric is the one-off heat method, symmetrized, bit for bit.
        let direct = heat_geodesics::geodesic_distances(
            &sphere.positions,
            &sphere.faces,
            &heat_geodesics::Sources::All,
            &metric.options,
        )
        .unwrap();
        assert!(values.iter().zip(&direct.values).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(limp_losses::Metric::fingerprint(&bound), metric.fingerprint());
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

    /// Caches written before the definition moved to `limp-losses` keep their key: the
    /// default fingerprint is the one those files were written with.
    #[test]
    fn the_default_fingerprint_keeps_the_key_of_existing_caches() {
        assert_eq!(
            HeatGeodesicDistances::default().fingerprint(),
            "heat v1 time_step=Coefficient(1.0) epsilon=0.0 robust=true \
             poisson_regularization=1e-6 backend=Faer"
        );
    }

    #[test]
    fn euclidean_is_the_definition() {
        let mesh = grid();
        let values = euclidean_distances(&mesh.positions);
        assert_eq!(values[15], 18f64.sqrt());
        assert_eq!(values[16 * 5 + 5], 0.0);
    }
}
