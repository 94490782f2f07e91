//! Signed distance fields of the creature: round cones (capsules with different end radii)
//! joined by a smooth minimum.
//!
//! This is based on: I. Quilez, "distance functions" (round cone, exact) and "smooth minimum"
//! (the polynomial smooth minimum), <https://iquilezles.org/articles/>.

use super::linear::{Vector, dot, scale, sub};

/// A round cone: the union of the spheres centred on the segment `a → b` whose radius goes
/// linearly from `radius_a` to `radius_b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RoundCone {
    pub(crate) a: Vector,
    pub(crate) b: Vector,
    pub(crate) radius_a: f64,
    pub(crate) radius_b: f64,
}

impl RoundCone {
    /// Exact signed distance (negative inside). Requires `|radius_a − radius_b| < |b − a|`.
    pub(crate) fn distance(&self, p: Vector) -> f64 {
        let ba = sub(self.b, self.a);
        let l2 = dot(ba, ba);
        let rr = self.radius_a - self.radius_b;
        let a2 = l2 - rr * rr;
        let il2 = 1.0 / l2;
        let pa = sub(p, self.a);
        let y = dot(pa, ba);
        let z = y - l2;
        let lateral = sub(scale(pa, l2), scale(ba, y));
        let x2 = dot(lateral, lateral);
        let y2 = y * y * l2;
        let z2 = z * z * l2;
        let k = rr.signum() * rr * rr * x2;
        if z.signum() * a2 * z2 > k {
            return (x2 + z2).sqrt() * il2 - self.radius_b;
        }
        if y.signum() * a2 * y2 < k {
            return (x2 + y2).sqrt() * il2 - self.radius_a;
        }
        ((x2 * a2 * il2).sqrt() + y * rr) * il2 - self.radius_a
    }
}

/// Polynomial smooth minimum of `a` and `b` with blend radius `k` (`k = 0` is `min`): equal to
/// `min(a, b)` when `|a − b| ≥ k`, below it by at most `k / 4` in between, C¹ everywhere.
pub(crate) fn smooth_min(a: f64, b: f64, k: f64) -> f64 {
    if k <= 0.0 {
        return a.min(b);
    }
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// The smooth union of round cones, applied left to right.
pub(crate) fn union_distance(cones: &[RoundCone], blend: f64, p: Vector) -> f64 {
    let mut value = cones[0].distance(p);
    for cone in &cones[1..] {
        value = smooth_min(value, cone.distance(p), blend);
    }
    value
}

/// Central-difference gradient of the union's distance.
pub(crate) fn union_gradient(cones: &[RoundCone], blend: f64, p: Vector, step: f64) -> Vector {
    let mut gradient = [0.0; 3];
    for axis in 0..3 {
        let mut plus = p;
        let mut minus = p;
        plus[axis] += step;
        minus[axis] -= step;
        gradient[axis] = (union_distance(cones, blend, plus) - union_distance(cones, blend, minus))
            / (2.0 * step);
    }
    gradient
}

/// Distance from `p` to the union of spheres along the cone, by dense sampling of the segment;
/// the definition the exact formula must match outside the cone.
#[cfg(test)]
fn sampled_distance(cone: &RoundCone, p: Vector) -> f64 {
    use super::linear::norm;
    (0..=20_000)
        .map(|i| {
            let t = f64::from(i) / 20_000.0;
            let centre = super::linear::add(cone.a, scale(sub(cone.b, cone.a), t));
            norm(sub(p, centre)) - (cone.radius_a + (cone.radius_b - cone.radius_a) * t)
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::super::linear::{add, norm};
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn round_cone_matches_the_union_of_spheres(
            a in proptest::array::uniform3(-1.0..1.0f64),
            direction in proptest::array::uniform3(-1.0..1.0f64),
            length in 0.3..1.5f64,
            radius_a in 0.05..0.4f64,
            radius_ratio in 0.3..1.5f64,
            p in proptest::array::uniform3(-2.5..2.5f64),
        ) {
            prop_assume!(norm(direction) > 0.1);
            let b = add(a, scale(direction, length / norm(direction)));
            let radius_b = (radius_a * radius_ratio).min(radius_a + 0.9 * length);
            let cone = RoundCone { a, b, radius_a, radius_b };
            let exact = cone.distance(p);
            let sampled = sampled_distance(&cone, p);
            // Outside, the distance to the union equals the minimum over spheres; inside, the
            // sign must agree. Sampling the segment at 2e4 points bounds the sampling error.
            if sampled > 1e-3 {
                prop_assert!((exact - sampled).abs() < 1e-3, "exact {exact} sampled {sampled}");
            } else if sampled < -1e-3 {
                prop_assert!(exact < 0.0);
            }
        }
    }

    #[test]
    fn smooth_min_is_min_far_apart_and_below_it_nearby() {
        assert_eq!(smooth_min(0.1, 0.5, 0.2), 0.1);
        assert!((smooth_min(0.3, 0.3, 0.2) - (0.3 - 0.05)).abs() < 1e-15);
        assert!(smooth_min(0.3, 0.35, 0.2) < 0.3);
    }
}
