//! Rigid alignment of two point sets in correspondence (orthogonal Procrustes).
//!
//! This is based on: W. Kabsch, "A solution for the best rotation to relate two sets of
//! vectors", Acta Cryst. A32 (1976), and Schönemann's orthogonal Procrustes solution (1966).
//! LIMP's losses compare distance matrices, which are invariant to rotations *and* reflections,
//! so evaluation aligns with an orthogonal matrix when asked (DESIGN.md §8).

use nalgebra::{Matrix3, Vector3};

/// A rigid (or improper, when reflections are allowed) motion `x ↦ R x + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidMotion {
    /// The orthogonal matrix `R` (row-major); `det R = -1` only for reflections.
    pub rotation: [[f64; 3]; 3],
    /// The translation `t`.
    pub translation: [f64; 3],
}

impl RigidMotion {
    /// The identity motion.
    pub const IDENTITY: RigidMotion = RigidMotion {
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        translation: [0.0; 3],
    };

    /// Applies the motion to one point.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let t = &self.translation;
        [
            r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2] + t[0],
            r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2] + t[1],
            r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2] + t[2],
        ]
    }

    /// Applies the motion to every point.
    pub fn apply_all(&self, points: &[[f64; 3]]) -> Vec<[f64; 3]> {
        points.iter().map(|&p| self.apply(p)).collect()
    }
}

/// Whether the alignment may use a reflection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reflections {
    /// Proper rotations only (`det R = +1`).
    Forbid,
    /// Any orthogonal matrix (`det R = ±1`), whichever fits better.
    Allow,
}

/// The motion `M` minimizing `Σ_i |M(source_i) − target_i|²`.
///
/// # Panics
/// If the two sets have different lengths (a contract violation of the caller).
pub fn align(source: &[[f64; 3]], target: &[[f64; 3]], reflections: Reflections) -> RigidMotion {
    assert_eq!(source.len(), target.len(), "align: point sets must correspond one to one");
    if source.is_empty() {
        return RigidMotion::IDENTITY;
    }
    let centroid = |pts: &[[f64; 3]]| {
        pts.iter().fold(Vector3::zeros(), |acc, p| acc + Vector3::from(*p)) / pts.len() as f64
    };
    let (cs, ct) = (centroid(source), centroid(target));
    // Cross-covariance H = Σ (s - s̄)(t - t̄)ᵀ; the optimal R is V Uᵀ for H = U Σ Vᵀ.
    let mut h = Matrix3::zeros();
    for (s, t) in source.iter().zip(target) {
        h += (Vector3::from(*s) - cs) * (Vector3::from(*t) - ct).transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u.expect("3x3 SVD has U"), svd.v_t.expect("3x3 SVD has V"));
    let mut r = v_t.transpose() * u.transpose();
    if reflections == Reflections::Forbid && r.determinant() < 0.0 {
        // Flip the axis of the smallest singular value: the best proper rotation.
        let mut d = Matrix3::identity();
        let smallest = (0..3)
            .min_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]))
            .unwrap();
        d[(smallest, smallest)] = -1.0;
        r = v_t.transpose() * d * u.transpose();
    }
    let t = ct - r * cs;
    RigidMotion {
        rotation: [
            [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
            [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
            [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
        ],
        translation: [t.x, t.y, t.z],
    }
}

/// Mean of `|a_i − b_i|` over corresponding points.
pub fn mean_point_distance(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len(), "mean_point_distance: point sets must correspond one to one");
    if a.is_empty() {
        return 0.0;
    }
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .sum();
    sum / a.len() as f64
}

/// Aligns `source` to `target` and returns the mean point-to-point distance after alignment.
pub fn aligned_mean_distance(
    source: &[[f64; 3]],
    target: &[[f64; 3]],
    reflections: Reflections,
) -> f64 {
    let motion = align(source, target, reflections);
    mean_point_distance(&motion.apply_all(source), target)
}

/// Largest distance between two points of the set (exact, `O(n²)`; 0 for fewer than two points).
pub fn diameter(points: &[[f64; 3]]) -> f64 {
    let mut best = 0.0f64;
    for (i, p) in points.iter().enumerate() {
        for q in &points[i + 1..] {
            let d = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
            best = best.max(d);
        }
    }
    best.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn rotation(axis: [f64; 3], angle: f64) -> Matrix3<f64> {
        *nalgebra::Rotation3::from_axis_angle(
            &nalgebra::Unit::new_normalize(Vector3::from(axis)),
            angle,
        )
        .matrix()
    }

    fn cloud(seed: u64, n: usize) -> Vec<[f64; 3]> {
        // A deterministic, non-degenerate (not coplanar) cloud.
        let mut x = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut next = || {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        (0..n).map(|_| [next() * 2.0, next(), next() * 0.5]).collect()
    }

    fn transform(points: &[[f64; 3]], r: Matrix3<f64>, t: [f64; 3]) -> Vec<[f64; 3]> {
        points
            .iter()
            .map(|p| {
                let q = r * Vector3::from(*p) + Vector3::from(t);
                [q.x, q.y, q.z]
            })
            .collect()
    }

    proptest! {
        #[test]
        fn recovers_a_rigid_motion(seed in 0u64..1000, ax in -1.0f64..1.0, ay in -1.0f64..1.0,
                                   angle in -3.0f64..3.0, tx in -5.0f64..5.0) {
            let src = cloud(seed, 40);
            let r = rotation([ax, ay, 0.7], angle);
            let dst = transform(&src, r, [tx, 1.0, -2.0]);
            let d = aligned_mean_distance(&src, &dst, Reflections::Forbid);
            prop_assert!(d < 1e-9, "residual {d}");
        }
    }

    #[test]
    fn reflections_only_when_allowed() {
        let src = cloud(7, 50);
        let mirror = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
        let dst = transform(&src, rotation([0.2, 1.0, 0.3], 1.1) * mirror, [0.5, 0.0, 0.0]);
        let allowed = align(&src, &dst, Reflections::Allow);
        let r = Matrix3::from_row_slice(&allowed.rotation.concat());
        assert!((r.determinant() + 1.0).abs() < 1e-9, "a reflection was needed");
        assert!(mean_point_distance(&allowed.apply_all(&src), &dst) < 1e-9);
        let forbidden = align(&src, &dst, Reflections::Forbid);
        let r = Matrix3::from_row_slice(&forbidden.rotation.concat());
        assert!((r.determinant() - 1.0).abs() < 1e-9, "proper rotation only");
        assert!(
            mean_point_distance(&forbidden.apply_all(&src), &dst) > 1e-2,
            "cannot fit a mirror image"
        );
    }

    #[test]
    fn alignment_never_increases_the_error() {
        let src = cloud(3, 30);
        let noisy: Vec<[f64; 3]> = cloud(4, 30)
            .iter()
            .zip(&src)
            .map(|(n, p)| [p[0] + 0.1 * n[0], p[1] + 0.1 * n[1], p[2]])
            .collect();
        let dst = transform(&noisy, rotation([1.0, 0.0, 0.0], 0.4), [1.0, 2.0, 3.0]);
        let before = mean_point_distance(&src, &dst);
        let after = aligned_mean_distance(&src, &dst, Reflections::Forbid);
        assert!(after < before && after < 0.1, "before {before}, after {after}");
    }
}
