//! Vertex dual areas: the lumped (diagonal) mass matrix, barycentric by default, mixed Voronoi
//! as an option.
//!
//! This is based on: Meyer, Desbrun, Schröder, Barr, "Discrete Differential-Geometry Operators
//! for Triangulated 2-Manifolds" (2003), §3.3 and Fig. 4 (mixed Voronoi area).

use crate::geometry::{triangle_area, triangle_cotans};

/// How the area of a face is shared among its three vertices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum DualAreaKind {
    /// `A_f / 3` to each corner (the project's default mass).
    #[default]
    Barycentric,
    /// Meyer et al.'s mixed area: the Voronoi area of a non-obtuse face; for an obtuse face,
    /// `A_f / 2` to the obtuse corner and `A_f / 4` to the other two.
    MixedVoronoi,
}

/// Lumped barycentric mass, the diagonal of `M`: `M_ii = Σ_{f ∋ i} A_f / 3`. Shape `#V`.
///
/// A face that lists a vertex twice (Δ-complex) gives that vertex two thirds of its area.
pub fn lumped_mass(num_vertices: usize, faces: &[[u32; 3]], face_areas: &[f64]) -> Vec<f64> {
    assert_eq!(faces.len(), face_areas.len(), "lumped_mass: one area per face");
    let mut mass = vec![0.0; num_vertices];
    for (face, &area) in faces.iter().zip(face_areas) {
        let third = area / 3.0;
        for &v in face {
            mass[v as usize] += third;
        }
    }
    mass
}

/// VJP of [`lumped_mass`]: bar on the face areas, `Ā_f = Σ_{c} M̄_{v_c} / 3`.
pub fn lumped_mass_vjp(faces: &[[u32; 3]], mass_bar: &[f64]) -> Vec<f64> {
    faces
        .iter()
        .map(|face| {
            (mass_bar[face[0] as usize] + mass_bar[face[1] as usize] + mass_bar[face[2] as usize])
                / 3.0
        })
        .collect()
}

/// Dual area of every vertex from the corner lengths (see [`DualAreaKind`]). Shape `#V`; the
/// entries sum to the total area for either kind.
pub fn vertex_dual_areas(
    num_vertices: usize,
    faces: &[[u32; 3]],
    corner_lengths: &[[f64; 3]],
    kind: DualAreaKind,
) -> Vec<f64> {
    assert_eq!(faces.len(), corner_lengths.len(), "vertex_dual_areas: one triple per face");
    let mut areas = vec![0.0; num_vertices];
    for (face, &l) in faces.iter().zip(corner_lengths) {
        let area = triangle_area(l);
        let shares = match kind {
            DualAreaKind::Barycentric => [area / 3.0; 3],
            DualAreaKind::MixedVoronoi => mixed_voronoi_shares(l, area),
        };
        for c in 0..3 {
            areas[face[c] as usize] += shares[c];
        }
    }
    areas
}

/// The three corners' mixed-Voronoi shares of one face (Meyer et al. 2003, Fig. 4).
fn mixed_voronoi_shares(l: [f64; 3], area: f64) -> [f64; 3] {
    let cot = triangle_cotans(l, area);
    // A negative cotangent means an obtuse angle; a right angle still uses the Voronoi formula,
    // which there coincides with the A/2, A/4 split.
    if let Some(obtuse) = (0..3).find(|&c| cot[c] < 0.0) {
        let mut shares = [area / 4.0; 3];
        shares[obtuse] = area / 2.0;
        return shares;
    }
    // Voronoi area of corner c: (|e_{c+1}|² cot θ_{c+1} + |e_{c+2}|² cot θ_{c+2}) / 8, where
    // e_{c+1} and e_{c+2} are the two edges at corner c.
    let squared = [l[0] * l[0], l[1] * l[1], l[2] * l[2]];
    let mut shares = [0.0; 3];
    for c in 0..3 {
        let (p, q) = ((c + 1) % 3, (c + 2) % 3);
        shares[c] = (squared[p] * cot[p] + squared[q] * cot[q]) / 8.0;
    }
    shares
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equilateral_shares_agree() {
        // On an equilateral triangle the Voronoi cell of each corner is exactly a third.
        let l = [1.0; 3];
        let area = triangle_area(l);
        for share in mixed_voronoi_shares(l, area) {
            assert!((share - area / 3.0).abs() < 1e-15);
        }
    }

    #[test]
    fn obtuse_face_splits_half_and_quarters() {
        // The angle opposite the longest side 1.9 is obtuse (1.9² > 1 + 1).
        let l = [1.0, 1.0, 1.9];
        let area = triangle_area(l);
        let shares = mixed_voronoi_shares(l, area);
        assert_eq!(shares, [area / 4.0, area / 4.0, area / 2.0]);
    }

    #[test]
    fn lumped_mass_vjp_is_the_transpose() {
        let faces = [[0, 1, 2], [0, 2, 3]];
        let areas = [0.7, 1.3];
        let mass_bar = [1.0, -2.0, 0.5, 3.0];
        let mass = lumped_mass(4, &faces, &areas);
        let lhs: f64 = mass.iter().zip(&mass_bar).map(|(m, b)| m * b).sum();
        let area_bar = lumped_mass_vjp(&faces, &mass_bar);
        let rhs: f64 = areas.iter().zip(&area_bar).map(|(a, b)| a * b).sum();
        assert!((lhs - rhs).abs() < 1e-14);
    }
}
