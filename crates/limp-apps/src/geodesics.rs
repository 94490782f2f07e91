//! All-pairs geodesic matrices of shapes that share one connectivity, and the per-vertex
//! metric distortion of a shape against a target matrix.

use heat_geodesics::{HeatGeodesicSolver, HeatOptions, Sources};

use crate::error::AppError;

/// The heat-method options the applications measure with: robust (intrinsic Delaunay),
/// `t = h²`, symmetrized — those of the training targets
/// ([`limp_data::HeatGeodesicDistances`]), taken from there so the two cannot drift apart.
pub fn measurement_options() -> HeatOptions {
    limp_data::HeatGeodesicDistances::default().options
}

/// All-pairs geodesic distances of many shapes on one set of faces (one solver, reused).
#[derive(Debug)]
pub struct GeodesicMeter {
    solver: HeatGeodesicSolver,
    num_vertices: usize,
}

impl GeodesicMeter {
    /// A meter for shapes of `num_vertices` vertices meshed by `faces`.
    pub fn new(num_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, AppError> {
        let solver = HeatGeodesicSolver::new(num_vertices, faces, measurement_options())
            .map_err(|source| AppError::Geodesics { shape: "the shared faces".into(), source })?;
        Ok(Self { solver, num_vertices })
    }

    /// `D_g(X)`, `n × n` row-major, symmetric. `shape` names X in errors.
    pub fn all_pairs(&mut self, positions: &[[f64; 3]], shape: &str) -> Result<Vec<f64>, AppError> {
        assert_eq!(positions.len(), self.num_vertices, "GeodesicMeter: one position per vertex");
        let distances = self
            .solver
            .distances(positions, &Sources::All)
            .map_err(|source| AppError::Geodesics { shape: shape.to_string(), source })?;
        Ok(distances.values)
    }
}

/// Per-vertex distortion of a distance matrix `d` against a target `t` (both `n × n`
/// row-major): `δ_i = mean_{j≠i} |d_ij − t_ij| / mean_{k≠l} t_kl`.
///
/// Its mean over the vertices is the interpolation error of DESIGN.md §8 (mean absolute
/// deviation over the pairs divided by the mean target distance); the diagonal, zero in any
/// distance matrix, is left out of both means. A zero target (all points at one place) has no
/// scale; the distortion is then `f64::INFINITY` where `d` differs from it and 0 where it does
/// not. Fewer than two points have no pairs: all zeros.
pub fn vertex_distortion(d: &[f64], t: &[f64], n: usize) -> Vec<f64> {
    assert_eq!(d.len(), n * n, "vertex_distortion: d is n × n");
    assert_eq!(t.len(), n * n, "vertex_distortion: t is n × n");
    if n < 2 {
        return vec![0.0; n];
    }
    let target_sum: f64 = (0..n)
        .map(|i| {
            t[i * n..(i + 1) * n]
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, v)| v)
                .sum::<f64>()
        })
        .sum();
    let mean_target = target_sum / (n * (n - 1)) as f64;
    (0..n)
        .map(|i| {
            let row = i * n..(i + 1) * n;
            let pairs = d[row.clone()].iter().zip(&t[row]).enumerate().filter(|&(j, _)| j != i);
            let deviation = pairs.map(|(_, (a, b))| (a - b).abs()).sum::<f64>() / (n - 1) as f64;
            if mean_target > 0.0 {
                deviation / mean_target
            } else if deviation == 0.0 {
                0.0
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distortion_follows_its_definition() {
        // Two points: t = [[0, 2], [2, 0]], d = [[0, 3], [1, 0]]: mean off-diagonal t = 2,
        // row 0 deviates by 1, row 1 by 1.
        let t = [0.0, 2.0, 2.0, 0.0];
        let d = [0.0, 3.0, 1.0, 0.0];
        assert_eq!(vertex_distortion(&d, &t, 2), vec![0.5, 0.5]);
        assert_eq!(vertex_distortion(&t, &t, 2), vec![0.0, 0.0]);
        // The diagonal is left out: a (meaningless) nonzero diagonal changes nothing.
        assert_eq!(vertex_distortion(&[7.0, 3.0, 1.0, 9.0], &t, 2), vec![0.5, 0.5]);
        // A zero target: infinite where d differs, zero where it does not; one point: zero.
        let zero = [0.0; 4];
        assert_eq!(vertex_distortion(&d, &zero, 2), vec![f64::INFINITY, f64::INFINITY]);
        assert_eq!(vertex_distortion(&zero, &zero, 2), vec![0.0, 0.0]);
        assert_eq!(vertex_distortion(&[5.0], &[1.0], 1), vec![0.0]);
        // Scaling both leaves it unchanged.
        let scaled = |m: &[f64]| m.iter().map(|x| 3.0 * x).collect::<Vec<_>>();
        assert_eq!(vertex_distortion(&scaled(&d), &scaled(&t), 2), vec![0.5, 0.5]);
    }

    #[test]
    fn geodesics_of_an_octahedron_are_symmetric_and_scale() {
        let mesh = limp_mesh::generators::octahedron();
        let mut meter = GeodesicMeter::new(mesh.num_vertices(), mesh.faces()).unwrap();
        let d = meter.all_pairs(mesh.positions(), "octahedron").unwrap();
        let n = mesh.num_vertices();
        for i in 0..n {
            assert_eq!(d[i * n + i], 0.0);
            for j in 0..n {
                assert!((d[i * n + j] - d[j * n + i]).abs() < 1e-12);
            }
        }
        let big: Vec<[f64; 3]> = mesh.positions().iter().map(|p| p.map(|c| 2.0 * c)).collect();
        let d2 = meter.all_pairs(&big, "big octahedron").unwrap();
        assert!(
            vertex_distortion(&d2, &d.iter().map(|x| 2.0 * x).collect::<Vec<_>>(), n)
                .iter()
                .all(|&x| x < 1e-9)
        );
    }
}
