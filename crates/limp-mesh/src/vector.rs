//! The 3-vector arithmetic of the workspace's mesh code (`[f64; 3]` points) and the corner
//! angles of a triangle, written once for every crate above `limp-mesh`.

/// `a − b`.
#[inline]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a + b`.
#[inline]
pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `s · a`.
#[inline]
pub fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// The dot product `a · b`.
#[inline]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The cross product `a × b`.
#[inline]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `|a|²`.
#[inline]
pub fn norm_squared(a: [f64; 3]) -> f64 {
    dot(a, a)
}

/// The Euclidean length `|a|`.
#[inline]
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// The angle at `apex` of the triangle (`apex`, `p`, `q`), in radians: `atan2(|u × v|, u · v)`
/// with `u = p − apex`, `v = q − apex`, accurate near 0 and near π (unlike `acos`); 0 when a
/// side has zero length.
#[inline]
pub fn corner_angle(apex: [f64; 3], p: [f64; 3], q: [f64; 3]) -> f64 {
    let u = sub(p, apex);
    let v = sub(q, apex);
    norm(cross(u, v)).atan2(dot(u, v))
}

/// The three corner angles of the face `face` of `positions`, in radians, corner `i` at vertex
/// `face[i]`.
pub fn corner_angles(positions: &[[f64; 3]], face: [u32; 3]) -> [f64; 3] {
    let p = face.map(|v| positions[v as usize]);
    std::array::from_fn(|i| corner_angle(p[i], p[(i + 1) % 3], p[(i + 2) % 3]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers_match_their_definitions() {
        let (a, b) = ([1.0, 2.0, 3.0], [-2.0, 0.5, 4.0]);
        assert_eq!(sub(a, b), [3.0, 1.5, -1.0]);
        assert_eq!(add(a, b), [-1.0, 2.5, 7.0]);
        assert_eq!(scale(a, 2.0), [2.0, 4.0, 6.0]);
        assert_eq!(dot(a, b), 11.0);
        let c = cross(a, b);
        assert_eq!(c, [6.5, -10.0, 4.5]);
        assert_eq!((dot(c, a), dot(c, b)), (0.0, 0.0));
        assert_eq!(norm([3.0, 4.0, 12.0]), 13.0);
        assert_eq!(norm_squared([3.0, 4.0, 12.0]), 169.0);
    }

    #[test]
    fn corner_angles_sum_to_pi_and_stay_accurate_at_the_extremes() {
        let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 3f64.sqrt(), 0.0]];
        let angles = corner_angles(&positions, [0, 1, 2]);
        let expected = [90f64, 60.0, 30.0].map(f64::to_radians);
        for (a, e) in angles.iter().zip(expected) {
            assert!((a - e).abs() < 1e-15, "{angles:?}");
        }
        // A needle: acos would lose the 1e-9 angle to rounding; atan2 keeps it.
        let needle = corner_angle([0.0; 3], [1.0, 0.0, 0.0], [1.0, 1e-9, 0.0]);
        assert!((needle - 1e-9).abs() < 1e-20, "{needle}");
        let cap = corner_angle([0.0; 3], [1.0, 0.0, 0.0], [-1.0, 1e-9, 0.0]);
        assert!((cap - (std::f64::consts::PI - 1e-9)).abs() < 1e-15, "{cap}");
        assert_eq!(corner_angle([0.0; 3], [0.0; 3], [1.0, 0.0, 0.0]), 0.0);
    }
}
