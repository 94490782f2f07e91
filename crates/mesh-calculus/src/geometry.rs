//! Per-edge and per-face geometry from positions or from edge lengths — lengths, areas, angles,
//! cotangents, hat-function gradients — each with its vector-Jacobian product (VJP).
//!
//! Every per-face quantity is a function of the face's three *corner lengths* `l[c]` (the length
//! of the edge opposite corner `c`), so the same code serves extrinsic meshes and intrinsic
//! triangulations. The VJP of a function `y = f(x)` takes `ȳ = ∂L/∂y` and returns
//! `x̄ = (∂y/∂x)ᵀ ȳ`.
//!
//! These kernels assume valid triangles (positive lengths obeying the strict triangle inequality);
//! check user data once with [`validate_corner_lengths`]. On an invalid triangle the area is
//! clamped to zero and the cotangents are then infinite or NaN.

use crate::CalculusError;

// === Small vector helpers (plain arrays keep the per-face loops allocation-free)

#[inline]
pub(crate) fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
pub(crate) fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub(crate) fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline]
fn add_to3(target: &mut [f64; 3], v: [f64; 3], scale: f64) {
    target[0] += scale * v[0];
    target[1] += scale * v[1];
    target[2] += scale * v[2];
}

// === Per-triangle kernels

/// Area of a triangle with side lengths `l`, by Kahan's numerically stable form of Heron's
/// formula ("Miscalculating Area and Angles of a Needle-like Triangle", 2014, §2).
#[inline]
pub fn triangle_area(l: [f64; 3]) -> f64 {
    // Kahan's form needs a ≥ b ≥ c; the parentheses below are essential, not decoration.
    let (mut a, mut b, mut c) = (l[0], l[1], l[2]);
    if a < b {
        std::mem::swap(&mut a, &mut b);
    }
    if b < c {
        std::mem::swap(&mut b, &mut c);
    }
    if a < b {
        std::mem::swap(&mut a, &mut b);
    }
    let product = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    0.25 * product.max(0.0).sqrt()
}

/// Cotangents of the three corner angles of a triangle with corner lengths `l` and area `area`:
/// `cot θ_c = (l_{c+1}² + l_{c+2}² − l_c²) / (4A)` (law of cosines over `sin θ_c = 2A/(l_{c+1} l_{c+2})`).
#[inline]
pub fn triangle_cotans(l: [f64; 3], area: f64) -> [f64; 3] {
    let squared = [l[0] * l[0], l[1] * l[1], l[2] * l[2]];
    let inverse = 0.25 / area;
    [
        (squared[1] + squared[2] - squared[0]) * inverse,
        (squared[2] + squared[0] - squared[1]) * inverse,
        (squared[0] + squared[1] - squared[2]) * inverse,
    ]
}

/// VJP of [`triangle_cotans`] (with the area itself a function of `l`): bar on `l`.
///
/// With `∂A/∂l_k = ½ l_k cot θ_k` this collapses to
/// `l̄_k = l_k/(2A) · (Σ_c c̄_c − 2 c̄_k − cot θ_k Σ_c c̄_c cot θ_c)`.
#[inline]
pub fn triangle_cotans_vjp(l: [f64; 3], area: f64, cotans: [f64; 3], bar: [f64; 3]) -> [f64; 3] {
    let total = bar[0] + bar[1] + bar[2];
    let weighted = bar[0] * cotans[0] + bar[1] * cotans[1] + bar[2] * cotans[2];
    let scale = 0.5 / area;
    [
        scale * l[0] * (total - 2.0 * bar[0] - cotans[0] * weighted),
        scale * l[1] * (total - 2.0 * bar[1] - cotans[1] * weighted),
        scale * l[2] * (total - 2.0 * bar[2] - cotans[2] * weighted),
    ]
}

/// Hat-function gradients of a triangle in its intrinsic layout (corner 0 at the origin,
/// corner 1 at `(l_2, 0)`, corner 2 above the x axis), from `l_2` and the cotangents at
/// corners 0 and 1: `∇φ_0 = (−1, −cot θ_1)/l_2`, `∇φ_1 = (1, −cot θ_0)/l_2`,
/// `∇φ_2 = (0, cot θ_0 + cot θ_1)/l_2`.
#[inline]
fn triangle_hat_gradients(l2: f64, cotans: [f64; 3]) -> [[f64; 2]; 3] {
    let inverse = 1.0 / l2;
    [
        [-inverse, -cotans[1] * inverse],
        [inverse, -cotans[0] * inverse],
        [0.0, (cotans[0] + cotans[1]) * inverse],
    ]
}

// === Edge lengths

/// Length of each edge `[a, b]`: `ℓ_e = |x_b − x_a|`. Shape `#E`.
pub fn edge_lengths(positions: &[[f64; 3]], edges: &[[u32; 2]]) -> Vec<f64> {
    edges
        .iter()
        .map(|&[a, b]| {
            let d = sub3(positions[b as usize], positions[a as usize]);
            dot3(d, d).sqrt()
        })
        .collect()
}

/// VJP of [`edge_lengths`]: bar on the positions (`#V` entries, `#V = positions.len()`),
/// `x̄_b += ℓ̄_e (x_b − x_a)/ℓ_e`, `x̄_a −= ` the same.
pub fn edge_lengths_vjp(
    positions: &[[f64; 3]],
    edges: &[[u32; 2]],
    lengths_bar: &[f64],
) -> Vec<[f64; 3]> {
    assert_eq!(edges.len(), lengths_bar.len(), "edge_lengths_vjp: one bar per edge");
    let mut bar = vec![[0.0; 3]; positions.len()];
    for (&[a, b], &length_bar) in edges.iter().zip(lengths_bar) {
        let d = sub3(positions[b as usize], positions[a as usize]);
        let scale = length_bar / dot3(d, d).sqrt();
        add_to3(&mut bar[b as usize], d, scale);
        add_to3(&mut bar[a as usize], d, -scale);
    }
    bar
}

// === Corner lengths

/// Gathers per-face corner lengths: `corner_lengths[f][c] = ℓ[face_edges[f][c]]`, the length of
/// the edge opposite corner `c`. Shape `#F × 3`.
pub fn corner_lengths_from_edges(face_edges: &[[u32; 3]], edge_lengths: &[f64]) -> Vec<[f64; 3]> {
    face_edges
        .iter()
        .map(|e| {
            [edge_lengths[e[0] as usize], edge_lengths[e[1] as usize], edge_lengths[e[2] as usize]]
        })
        .collect()
}

/// VJP of [`corner_lengths_from_edges`]: scatters (sums) the per-corner bars onto the edges.
pub fn corner_lengths_from_edges_vjp(
    face_edges: &[[u32; 3]],
    num_edges: usize,
    bar: &[[f64; 3]],
) -> Vec<f64> {
    assert_eq!(face_edges.len(), bar.len(), "corner_lengths_from_edges_vjp: one bar per face");
    let mut edge_bar = vec![0.0; num_edges];
    for (e, b) in face_edges.iter().zip(bar) {
        for c in 0..3 {
            edge_bar[e[c] as usize] += b[c];
        }
    }
    edge_bar
}

/// Per-face corner lengths straight from positions (no edge list needed):
/// `corner_lengths[f][c] = |x_{v_{c+2}} − x_{v_{c+1}}|`. Shape `#F × 3`.
pub fn corner_lengths_from_positions(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<[f64; 3]> {
    faces
        .iter()
        .map(|face| {
            let p = [
                positions[face[0] as usize],
                positions[face[1] as usize],
                positions[face[2] as usize],
            ];
            let mut l = [0.0; 3];
            for c in 0..3 {
                let d = sub3(p[(c + 2) % 3], p[(c + 1) % 3]);
                l[c] = dot3(d, d).sqrt();
            }
            l
        })
        .collect()
}

/// VJP of [`corner_lengths_from_positions`]: bar on the positions (`positions.len()` entries).
pub fn corner_lengths_from_positions_vjp(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    bar: &[[f64; 3]],
) -> Vec<[f64; 3]> {
    assert_eq!(faces.len(), bar.len(), "corner_lengths_from_positions_vjp: one bar per face");
    let mut positions_bar = vec![[0.0; 3]; positions.len()];
    for (face, b) in faces.iter().zip(bar) {
        for c in 0..3 {
            let (from, to) = (face[(c + 1) % 3] as usize, face[(c + 2) % 3] as usize);
            let d = sub3(positions[to], positions[from]);
            let scale = b[c] / dot3(d, d).sqrt();
            add_to3(&mut positions_bar[to], d, scale);
            add_to3(&mut positions_bar[from], d, -scale);
        }
    }
    positions_bar
}

/// Checks that every face's corner lengths are finite, positive and form a triangle of positive
/// area (strict triangle inequality, as Kahan's formula evaluates it).
///
/// # Errors
/// [`CalculusError::DegenerateFace`] naming the first face that fails.
pub fn validate_corner_lengths(corner_lengths: &[[f64; 3]]) -> Result<(), CalculusError> {
    for (f, &l) in corner_lengths.iter().enumerate() {
        let positive = l.iter().all(|x| x.is_finite() && *x > 0.0);
        // The area is never NaN for finite positive lengths (Kahan's product is clamped).
        if !positive || triangle_area(l) <= 0.0 {
            return Err(CalculusError::DegenerateFace { face: f });
        }
    }
    Ok(())
}

// === Face areas

/// Area of each face from its corner lengths (Kahan's stable Heron formula). Shape `#F`.
pub fn face_areas(corner_lengths: &[[f64; 3]]) -> Vec<f64> {
    corner_lengths.iter().map(|&l| triangle_area(l)).collect()
}

/// VJP of [`face_areas`]: `l̄_c = Ā · ½ l_c cot θ_c` (the derivative of Heron's formula).
pub fn face_areas_vjp(corner_lengths: &[[f64; 3]], areas_bar: &[f64]) -> Vec<[f64; 3]> {
    assert_eq!(corner_lengths.len(), areas_bar.len(), "face_areas_vjp: one bar per face");
    corner_lengths
        .iter()
        .zip(areas_bar)
        .map(|(&l, &area_bar)| {
            let area = triangle_area(l);
            let cot = triangle_cotans(l, area);
            let scale = 0.5 * area_bar;
            [scale * l[0] * cot[0], scale * l[1] * cot[1], scale * l[2] * cot[2]]
        })
        .collect()
}

// === Corner angles and cotangents

/// Interior angle at each corner, `θ_c = atan2(4A, l_{c+1}² + l_{c+2}² − l_c²)` (accurate for
/// needles and for angles near π, unlike `acos`). Shape `#F × 3`, radians.
pub fn corner_angles(corner_lengths: &[[f64; 3]]) -> Vec<[f64; 3]> {
    corner_lengths
        .iter()
        .map(|&l| {
            let four_area = 4.0 * triangle_area(l);
            let squared = [l[0] * l[0], l[1] * l[1], l[2] * l[2]];
            [
                four_area.atan2(squared[1] + squared[2] - squared[0]),
                four_area.atan2(squared[2] + squared[0] - squared[1]),
                four_area.atan2(squared[0] + squared[1] - squared[2]),
            ]
        })
        .collect()
}

/// Cotangent of the angle at each corner, from lengths only (see [`triangle_cotans`]).
/// Shape `#F × 3`.
pub fn corner_cotans(corner_lengths: &[[f64; 3]]) -> Vec<[f64; 3]> {
    corner_lengths.iter().map(|&l| triangle_cotans(l, triangle_area(l))).collect()
}

/// VJP of [`corner_cotans`]: bar on the corner lengths.
pub fn corner_cotans_vjp(corner_lengths: &[[f64; 3]], cotans_bar: &[[f64; 3]]) -> Vec<[f64; 3]> {
    assert_eq!(corner_lengths.len(), cotans_bar.len(), "corner_cotans_vjp: one bar per face");
    corner_lengths
        .iter()
        .zip(cotans_bar)
        .map(|(&l, &bar)| {
            let area = triangle_area(l);
            triangle_cotans_vjp(l, area, triangle_cotans(l, area), bar)
        })
        .collect()
}

// === Hat-function gradients

/// Intrinsic hat-function gradients: `hat_gradients[f][c]` is the gradient (a 2-vector) of the
/// piecewise-linear hat function of corner `c` of face `f`, in the face's own 2-D layout
/// (corner 0 at `(0, 0)`, corner 1 at `(l_2, 0)`, corner 2 at `y > 0`).
///
/// The three gradients of a face sum to zero, `∇φ_c ⟂` the edge opposite `c`, `|∇φ_c| = 1/h_c`.
pub fn face_hat_gradients(corner_lengths: &[[f64; 3]]) -> Vec<[[f64; 2]; 3]> {
    corner_lengths
        .iter()
        .map(|&l| triangle_hat_gradients(l[2], triangle_cotans(l, triangle_area(l))))
        .collect()
}

/// VJP of [`face_hat_gradients`]: bar on the corner lengths.
pub fn face_hat_gradients_vjp(corner_lengths: &[[f64; 3]], bar: &[[[f64; 2]; 3]]) -> Vec<[f64; 3]> {
    assert_eq!(corner_lengths.len(), bar.len(), "face_hat_gradients_vjp: one bar per face");
    corner_lengths
        .iter()
        .zip(bar)
        .map(|(&l, g_bar)| {
            let area = triangle_area(l);
            let cot = triangle_cotans(l, area);
            let inverse = 1.0 / l[2];
            let g = triangle_hat_gradients(l[2], cot);
            // Every component is proportional to 1/l_2, so ∂/∂l_2 at fixed cotangents is −g/l_2.
            let mut weighted = 0.0;
            for c in 0..3 {
                weighted += g[c][0] * g_bar[c][0] + g[c][1] * g_bar[c][1];
            }
            let cot_bar =
                [(g_bar[2][1] - g_bar[1][1]) * inverse, (g_bar[2][1] - g_bar[0][1]) * inverse, 0.0];
            let mut l_bar = triangle_cotans_vjp(l, area, cot, cot_bar);
            l_bar[2] -= weighted * inverse;
            l_bar
        })
        .collect()
}

/// Extrinsic hat-function gradients from positions: `hat_gradients[f][c] = n × e_c / (2A)` in
/// ℝ³, where `n` is the unit normal of face `f` (right-hand rule on its vertex order) and
/// `e_c = x_{v_{c+2}} − x_{v_{c+1}}` the edge opposite corner `c`. Shape `#F × 3 × 3`.
pub fn extrinsic_hat_gradients(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<[[f64; 3]; 3]> {
    faces
        .iter()
        .map(|face| {
            let p = [
                positions[face[0] as usize],
                positions[face[1] as usize],
                positions[face[2] as usize],
            ];
            // With N = (x_1 − x_0) × (x_2 − x_0), |N| = 2A, so n × e / (2A) = N × e / |N|².
            let normal = cross3(sub3(p[1], p[0]), sub3(p[2], p[0]));
            let inverse = 1.0 / dot3(normal, normal);
            let mut g = [[0.0; 3]; 3];
            for c in 0..3 {
                let u = cross3(normal, sub3(p[(c + 2) % 3], p[(c + 1) % 3]));
                g[c] = [u[0] * inverse, u[1] * inverse, u[2] * inverse];
            }
            g
        })
        .collect()
}

/// VJP of [`extrinsic_hat_gradients`]: bar on the positions (`positions.len()` entries).
pub fn extrinsic_hat_gradients_vjp(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    bar: &[[[f64; 3]; 3]],
) -> Vec<[f64; 3]> {
    assert_eq!(faces.len(), bar.len(), "extrinsic_hat_gradients_vjp: one bar per face");
    let mut positions_bar = vec![[0.0; 3]; positions.len()];
    for (face, g_bar) in faces.iter().zip(bar) {
        let v = [face[0] as usize, face[1] as usize, face[2] as usize];
        let p = [positions[v[0]], positions[v[1]], positions[v[2]]];
        let a = sub3(p[1], p[0]);
        let b = sub3(p[2], p[0]);
        let normal = cross3(a, b);
        let squared = dot3(normal, normal);
        let inverse = 1.0 / squared;
        // g_c = u_c / s with u_c = N × e_c and s = N·N.
        let mut normal_bar = [0.0; 3];
        let mut s_bar = 0.0;
        for c in 0..3 {
            let e = sub3(p[(c + 2) % 3], p[(c + 1) % 3]);
            let u = cross3(normal, e);
            let u_bar = [g_bar[c][0] * inverse, g_bar[c][1] * inverse, g_bar[c][2] * inverse];
            s_bar -= dot3(g_bar[c], u) * inverse * inverse;
            add_to3(&mut normal_bar, cross3(e, u_bar), 1.0);
            let e_bar = cross3(u_bar, normal);
            add_to3(&mut positions_bar[v[(c + 2) % 3]], e_bar, 1.0);
            add_to3(&mut positions_bar[v[(c + 1) % 3]], e_bar, -1.0);
        }
        add_to3(&mut normal_bar, normal, 2.0 * s_bar);
        let a_bar = cross3(b, normal_bar);
        let b_bar = cross3(normal_bar, a);
        add_to3(&mut positions_bar[v[1]], a_bar, 1.0);
        add_to3(&mut positions_bar[v[2]], b_bar, 1.0);
        add_to3(&mut positions_bar[v[0]], a_bar, -1.0);
        add_to3(&mut positions_bar[v[0]], b_bar, -1.0);
    }
    positions_bar
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 3-4-5 right triangle: the right angle is opposite the side of length 5.
    const RIGHT: [f64; 3] = [3.0, 4.0, 5.0];

    #[test]
    fn right_triangle_area_angles_and_cotans() {
        assert!((triangle_area(RIGHT) - 6.0).abs() < 1e-14);
        let cot = triangle_cotans(RIGHT, 6.0);
        // Angle opposite 3 has cot = 4/3, opposite 4 has cot = 3/4, opposite 5 is right.
        assert!((cot[0] - 4.0 / 3.0).abs() < 1e-14);
        assert!((cot[1] - 0.75).abs() < 1e-14);
        assert!(cot[2].abs() < 1e-14);
        let angles = corner_angles(&[RIGHT])[0];
        assert!((angles[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-14);
        assert!((angles.iter().sum::<f64>() - std::f64::consts::PI).abs() < 1e-14);
    }

    #[test]
    fn kahan_area_survives_a_needle() {
        // A needle: naive Heron loses every digit here; Kahan's form keeps them.
        let l = [1.0, 1.0, 1e-9];
        let exact = 0.5 * 1e-9 * (1.0f64 - 0.25e-18).sqrt();
        assert!(((triangle_area(l) - exact) / exact).abs() < 1e-14);
    }

    #[test]
    fn hat_gradients_match_the_layout() {
        // Corner lengths of the layout (0,0), (3,0), (0,4)... corner 2 at (0, 4): l_2 = 3,
        // l_1 = |(0,4) − (0,0)| = 4, l_0 = |(0,4) − (3,0)| = 5.
        let g = face_hat_gradients(&[[5.0, 4.0, 3.0]])[0];
        // φ_0 = 1 − x/3 − y/4, φ_1 = x/3, φ_2 = y/4.
        let expected = [[-1.0 / 3.0, -0.25], [1.0 / 3.0, 0.0], [0.0, 0.25]];
        for c in 0..3 {
            for d in 0..2 {
                assert!((g[c][d] - expected[c][d]).abs() < 1e-14, "corner {c} axis {d}");
            }
        }
    }

    #[test]
    fn validation_rejects_flat_and_invalid_triangles() {
        assert!(validate_corner_lengths(&[RIGHT]).is_ok());
        assert_eq!(
            validate_corner_lengths(&[RIGHT, [1.0, 1.0, 2.0]]),
            Err(CalculusError::DegenerateFace { face: 1 })
        );
        assert!(validate_corner_lengths(&[[1.0, f64::NAN, 1.0]]).is_err());
        assert!(validate_corner_lengths(&[[1.0, -1.0, 1.0]]).is_err());
    }
}
