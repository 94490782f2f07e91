//! Per-triangle measures (normals, extreme angles) used by the guards, on `limp_mesh::vector`.

pub(crate) type Point = [f64; 3];

pub(crate) use limp_mesh::vector::{corner_angle, cross, dot, norm_squared, sub};

/// Twice-area normal of the triangle (p0, p1, p2), counter-clockwise orientation.
#[inline]
pub(crate) fn triangle_normal(p0: Point, p1: Point, p2: Point) -> Point {
    cross(sub(p1, p0), sub(p2, p0))
}

/// Cosines of the largest and of the smallest angle of a triangle, from its three points.
///
/// The largest angle is opposite the longest side (law of cosines). A degenerate triangle
/// (a zero-length side) reports the cosines of a 180° and a 0° angle, the worst possible.
#[inline]
pub(crate) fn extreme_angle_cosines(p0: Point, p1: Point, p2: Point) -> (f64, f64) {
    let mut s = [
        norm_squared(sub(p1, p2)), // opposite corner 0
        norm_squared(sub(p2, p0)), // opposite corner 1
        norm_squared(sub(p0, p1)), // opposite corner 2
    ];
    // Sort the squared sides ascending: s[0] shortest, s[2] longest.
    if s[0] > s[1] {
        s.swap(0, 1);
    }
    if s[1] > s[2] {
        s.swap(1, 2);
    }
    if s[0] > s[1] {
        s.swap(0, 1);
    }
    if s[0] <= 0.0 {
        return (-1.0, 1.0);
    }
    let cos_max = (s[0] + s[1] - s[2]) / (2.0 * (s[0] * s[1]).sqrt());
    let cos_min = (s[1] + s[2] - s[0]) / (2.0 * (s[1] * s[2]).sqrt());
    (cos_max.clamp(-1.0, 1.0), cos_min.clamp(-1.0, 1.0))
}

/// The angles beyond which a triangle is a sliver, as cosines: a largest angle above
/// `max_angle_degrees` ("cap") or a smallest angle below `min_angle_degrees` ("needle").
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SliverThresholds {
    pub(crate) cos_max_angle: f64,
    pub(crate) cos_min_angle: f64,
}

impl SliverThresholds {
    pub(crate) fn from_degrees(min_angle_degrees: f64, max_angle_degrees: f64) -> Self {
        Self {
            cos_max_angle: max_angle_degrees.to_radians().cos(),
            cos_min_angle: min_angle_degrees.to_radians().cos(),
        }
    }

    /// Whether a triangle with these extreme-angle cosines (see [`extreme_angle_cosines`]) is
    /// a sliver. Strict comparisons, so that at 180° / 0° nothing is one, not even a
    /// degenerate triangle.
    #[inline]
    pub(crate) fn is_sliver(&self, (cos_max, cos_min): (f64, f64)) -> bool {
        cos_max < self.cos_max_angle || cos_min > self.cos_min_angle
    }

    /// Whether the triangle (p0, p1, p2) is a sliver.
    #[inline]
    pub(crate) fn is_sliver_triangle(&self, p0: Point, p1: Point, p2: Point) -> bool {
        self.is_sliver(extreme_angle_cosines(p0, p1, p2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_isoceles_triangle_has_a_90_and_a_45_degree_angle() {
        let (cos_max, cos_min) = extreme_angle_cosines([0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert!(cos_max.abs() < 1e-12);
        assert!((cos_min - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
    }

    #[test]
    fn corner_angle_matches_the_definition() {
        let angle = corner_angle([0.0; 3], [1.0, 0.0, 0.0], [0.5, 0.5 * 3f64.sqrt(), 0.0]);
        assert!((angle - std::f64::consts::FRAC_PI_3).abs() < 1e-12);
    }

    #[test]
    fn degenerate_triangle_reports_the_worst_angles() {
        let (cos_max, cos_min) = extreme_angle_cosines([0.0; 3], [0.0; 3], [1.0, 0.0, 0.0]);
        assert_eq!((cos_max, cos_min), (-1.0, 1.0));
    }
}
