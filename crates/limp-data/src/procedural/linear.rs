//! The 3 × 3 matrix helpers of the procedural family (affine maps of bones), on the vector
//! arithmetic of `limp_mesh::vector`.

pub(crate) type Vector = [f64; 3];
/// Row-major 3 × 3 matrix.
pub(crate) type Matrix = [[f64; 3]; 3];

pub(crate) const IDENTITY: Matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

pub(crate) use limp_mesh::vector::{add, cross, dot, norm, scale, sub};

pub(crate) fn normalize(a: Vector) -> Vector {
    scale(a, 1.0 / norm(a))
}

pub(crate) fn apply(m: &Matrix, v: Vector) -> Vector {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

pub(crate) fn multiply(a: &Matrix, b: &Matrix) -> Matrix {
    let mut out = [[0.0; 3]; 3];
    for row in 0..3 {
        for col in 0..3 {
            out[row][col] = (0..3).map(|k| a[row][k] * b[k][col]).sum();
        }
    }
    out
}

pub(crate) fn transpose(m: &Matrix) -> Matrix {
    let mut out = [[0.0; 3]; 3];
    for row in 0..3 {
        for col in 0..3 {
            out[row][col] = m[col][row];
        }
    }
    out
}

/// Rotation by the rotation vector `axis · angle` (Rodrigues' formula).
pub(crate) fn rotation(rotation_vector: Vector) -> Matrix {
    let angle = norm(rotation_vector);
    // Below this angle the axis is numerically undefined and the rotation is the identity to
    // within f64 rounding.
    if angle < 1e-12 {
        return IDENTITY;
    }
    let [x, y, z] = scale(rotation_vector, 1.0 / angle);
    let (sin, cos) = angle.sin_cos();
    let one_minus = 1.0 - cos;
    [
        [cos + x * x * one_minus, x * y * one_minus - z * sin, x * z * one_minus + y * sin],
        [y * x * one_minus + z * sin, cos + y * y * one_minus, y * z * one_minus - x * sin],
        [z * x * one_minus - y * sin, z * y * one_minus + x * sin, cos + z * z * one_minus],
    ]
}

/// An orthonormal frame whose third column is `axis` (normalized): columns are the frame axes.
pub(crate) fn frame_along(axis: Vector) -> Matrix {
    let w = normalize(axis);
    let helper = if w[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let u = normalize(cross(helper, w));
    let v = cross(w, u);
    [[u[0], v[0], w[0]], [u[1], v[1], w[1]], [u[2], v[2], w[2]]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_orthonormal_and_turns_about_its_axis() {
        let r = rotation([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let turned = apply(&r, [1.0, 0.0, 0.0]);
        assert!(norm(sub(turned, [0.0, 1.0, 0.0])) < 1e-12);
        let r = rotation([0.3, -0.7, 0.2]);
        let product = multiply(&r, &transpose(&r));
        for row in 0..3 {
            for col in 0..3 {
                assert!((product[row][col] - IDENTITY[row][col]).abs() < 1e-12);
            }
        }
        let f = frame_along([0.2, 0.1, -3.0]);
        assert!(norm(sub([f[0][2], f[1][2], f[2][2]], normalize([0.2, 0.1, -3.0]))) < 1e-12);
        let product = multiply(&transpose(&f), &f);
        assert!((0..3).all(|i| (0..3).all(|j| (product[i][j] - IDENTITY[i][j]).abs() < 1e-12)));
    }
}
