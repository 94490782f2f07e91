//! Error quadrics: the summed squared distance to a set of weighted planes.
//!
//! This is based on: M. Garland and P. S. Heckbert, "Surface simplification using quadric
//! error metrics", SIGGRAPH 1997 (§5, with area-weighted face planes and boundary planes).

use std::cmp::Ordering;

use crate::geometry::{Point, cross, dot, norm_squared, sub};

/// `Q(x) = xᵀ A x + 2 bᵀ x + c`, with `A` symmetric, plus the total weight of its planes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Quadric {
    /// Upper triangle of A: xx, xy, xz, yy, yz, zz.
    a: [f64; 6],
    b: [f64; 3],
    c: f64,
    /// Sum of the plane weights (an area): `Q / weight` is a mean squared distance.
    pub(crate) weight: f64,
}

impl Quadric {
    /// The plane through `point` with unit normal `normal`, scaled by `weight`.
    pub(crate) fn plane(normal: Point, point: Point, weight: f64) -> Self {
        let [x, y, z] = normal;
        let d = -dot(normal, point);
        Self {
            a: [
                weight * x * x,
                weight * x * y,
                weight * x * z,
                weight * y * y,
                weight * y * z,
                weight * z * z,
            ],
            b: [weight * d * x, weight * d * y, weight * d * z],
            c: weight * d * d,
            weight,
        }
    }

    /// The plane of a face, weighted by its area; `None` for a zero-area face.
    pub(crate) fn face(p0: Point, p1: Point, p2: Point) -> Option<Self> {
        let n = cross(sub(p1, p0), sub(p2, p0));
        let length = norm_squared(n).sqrt();
        (length > 0.0).then(|| {
            let unit = [n[0] / length, n[1] / length, n[2] / length];
            Self::plane(unit, p0, 0.5 * length)
        })
    }

    /// The plane through the edge (p, q) perpendicular to the face normal `face_normal`,
    /// weighted by `weight · |q − p|²`; `None` when the edge or the normal is degenerate.
    pub(crate) fn boundary_edge(
        p: Point,
        q: Point,
        face_normal: Point,
        weight: f64,
    ) -> Option<Self> {
        let edge = sub(q, p);
        let m = cross(edge, face_normal);
        let length = norm_squared(m).sqrt();
        (length > 0.0).then(|| {
            let unit = [m[0] / length, m[1] / length, m[2] / length];
            let mut quadric = Self::plane(unit, p, weight * norm_squared(edge));
            // Boundary planes constrain position but are not surface area.
            quadric.weight = 0.0;
            quadric
        })
    }

    pub(crate) fn add(&mut self, other: &Self) {
        for i in 0..6 {
            self.a[i] += other.a[i];
        }
        for i in 0..3 {
            self.b[i] += other.b[i];
        }
        self.c += other.c;
        self.weight += other.weight;
    }

    pub(crate) fn sum(&self, other: &Self) -> Self {
        let mut out = *self;
        out.add(other);
        out
    }

    /// `Q(x)`, clamped at 0 (rounding can make it slightly negative).
    #[inline]
    pub(crate) fn evaluate(&self, x: Point) -> f64 {
        let a = &self.a;
        let ax = [
            a[0] * x[0] + a[1] * x[1] + a[2] * x[2],
            a[1] * x[0] + a[3] * x[1] + a[4] * x[2],
            a[2] * x[0] + a[4] * x[1] + a[5] * x[2],
        ];
        (dot(x, ax) + 2.0 * dot(self.b, x) + self.c).max(0.0)
    }

    /// The minimizer of `Q`, or `None` when `A` is (numerically) singular.
    pub(crate) fn minimizer(&self) -> Option<Point> {
        let a = &self.a;
        let (m00, m01, m02, m11, m12, m22) = (a[0], a[1], a[2], a[3], a[4], a[5]);
        let c00 = m11 * m22 - m12 * m12;
        let c01 = m02 * m12 - m01 * m22;
        let c02 = m01 * m12 - m02 * m11;
        let det = m00 * c00 + m01 * c01 + m02 * c02;
        // Relative singularity test: det is cubic in A, so compare with the cube of its scale.
        // Below 1e-9 the solve amplifies rounding enough to throw the point far off the surface
        // (flat or cylindrical neighbourhoods have an exactly singular A).
        let scale = (m00 + m11 + m22) / 3.0;
        // Written so that a NaN determinant also counts as singular.
        if det.abs().partial_cmp(&(1e-9 * scale * scale * scale)) != Some(Ordering::Greater) {
            return None;
        }
        let c11 = m00 * m22 - m02 * m02;
        let c12 = m01 * m02 - m00 * m12;
        let c22 = m00 * m11 - m01 * m01;
        let r = [-self.b[0], -self.b[1], -self.b[2]];
        let x = [
            (c00 * r[0] + c01 * r[1] + c02 * r[2]) / det,
            (c01 * r[0] + c11 * r[1] + c12 * r[2]) / det,
            (c02 * r[0] + c12 * r[1] + c22 * r[2]) / det,
        ];
        x.iter().all(|v| v.is_finite()).then_some(x)
    }

    /// The point of the segment [p, q] minimizing `Q` (the fallback of a singular system).
    pub(crate) fn segment_minimizer(&self, p: Point, q: Point) -> Point {
        let d = sub(q, p);
        let a = &self.a;
        let ad = [
            a[0] * d[0] + a[1] * d[1] + a[2] * d[2],
            a[1] * d[0] + a[3] * d[1] + a[4] * d[2],
            a[2] * d[0] + a[4] * d[1] + a[5] * d[2],
        ];
        let curvature = dot(d, ad);
        // Q(p + t d) = Q(p) + 2 t dᵀ(A p + b) + t² dᵀ A d.
        let slope = dot(ad, p) + dot(self.b, d);
        let t = if curvature > 0.0 { (-slope / curvature).clamp(0.0, 1.0) } else { 0.5 };
        [p[0] + t * d[0], p[1] + t * d[1], p[2] + t * d[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_quadric_is_the_weighted_squared_distance() {
        let q = Quadric::plane([0.0, 0.0, 1.0], [0.0, 0.0, 2.0], 3.0);
        assert!((q.evaluate([5.0, -1.0, 4.0]) - 3.0 * 4.0).abs() < 1e-12);
        assert_eq!(q.evaluate([1.0, 1.0, 2.0]), 0.0);
    }

    #[test]
    fn three_orthogonal_planes_meet_at_their_minimizer() {
        let mut q = Quadric::plane([1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 1.0);
        q.add(&Quadric::plane([0.0, 1.0, 0.0], [0.0, 2.0, 0.0], 1.0));
        q.add(&Quadric::plane([0.0, 0.0, 1.0], [0.0, 0.0, 3.0], 1.0));
        let x = q.minimizer().unwrap();
        for (got, want) in x.iter().zip([1.0, 2.0, 3.0]) {
            assert!((got - want).abs() < 1e-12);
        }
    }

    #[test]
    fn a_single_plane_is_singular_and_the_segment_fallback_stays_on_the_segment() {
        let q = Quadric::plane([0.0, 0.0, 1.0], [0.0; 3], 1.0);
        assert!(q.minimizer().is_none());
        // The segment crosses the plane at t = 0.25.
        let x = q.segment_minimizer([0.0, 0.0, -1.0], [0.0, 0.0, 3.0]);
        assert!(x[2].abs() < 1e-12);
    }
}
