//! The corner table: flat-array connectivity that edge collapses and flips edit in place.
//!
//! Face `f` owns corners `3f, 3f + 1, 3f + 2`; corner `c` sits at vertex `vertex[c]`, and
//! `opposite[c]` is the corner facing `c` across the edge opposite `c` (or [`NONE`] on the
//! boundary). This is Rossignac's corner table, extended with per-vertex face counts and
//! boundary flags; it is built here from an index soup after checking that the soup is an
//! oriented 2-manifold.

use crate::DecimateError;

/// "No corner": the opposite of a boundary corner, or an unset vertex corner.
pub(crate) const NONE: u32 = u32::MAX;

#[inline]
pub(crate) fn next(corner: u32) -> u32 {
    if corner % 3 == 2 { corner - 2 } else { corner + 1 }
}

#[inline]
pub(crate) fn prev(corner: u32) -> u32 {
    if corner.is_multiple_of(3) { corner + 2 } else { corner - 1 }
}

/// Oriented manifold connectivity of a triangle mesh, editable in place.
#[derive(Debug, Clone)]
pub(crate) struct CornerTable {
    /// `vertex[c]`: the vertex at corner `c` (the faces, flattened).
    pub(crate) vertex: Vec<u32>,
    /// `opposite[c]`: the corner across the edge opposite `c`, or [`NONE`].
    pub(crate) opposite: Vec<u32>,
    /// One corner at each vertex (any live one).
    pub(crate) vertex_corner: Vec<u32>,
    /// Number of live faces around each vertex.
    pub(crate) face_count: Vec<u32>,
    /// Whether each vertex lies on the boundary.
    pub(crate) boundary: Vec<bool>,
    /// Whether each face is still part of the mesh.
    pub(crate) face_alive: Vec<bool>,
}

impl CornerTable {
    /// Builds the table after checking that `faces` is an oriented, edge- and vertex-manifold
    /// mesh on `num_vertices` vertices, every vertex of which is used.
    pub(crate) fn new(num_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, DecimateError> {
        // === Preconditions on the index soup
        if num_vertices == 0 || faces.is_empty() {
            return Err(DecimateError::EmptyMesh { num_vertices, num_faces: faces.len() });
        }
        // Corner indices are u32 with NONE reserved.
        if faces.len() >= (u32::MAX / 3) as usize || num_vertices >= u32::MAX as usize {
            return Err(DecimateError::InvalidOptions {
                reason: format!("mesh too large for 32-bit indices ({} faces)", faces.len()),
            });
        }
        for (face, f) in faces.iter().enumerate() {
            for &vertex in f {
                if vertex as usize >= num_vertices {
                    return Err(DecimateError::VertexOutOfRange { face, vertex, num_vertices });
                }
            }
            if f[0] == f[1] || f[0] == f[2] {
                return Err(DecimateError::RepeatedVertex { face, vertex: f[0] });
            }
            if f[1] == f[2] {
                return Err(DecimateError::RepeatedVertex { face, vertex: f[1] });
            }
        }
        let vertex: Vec<u32> = faces.iter().flatten().copied().collect();
        let num_corners = vertex.len();

        // === Pair half-edges into opposite corners
        // Corner c faces the directed edge vertex[next c] → vertex[prev c].
        // Sorted by the undirected edge packed into one u64 (low vertex in the high half).
        let mut half_edges: Vec<(u64, u32)> = (0..num_corners as u32)
            .map(|c| {
                let (from, to) = (vertex[next(c) as usize], vertex[prev(c) as usize]);
                ((u64::from(from.min(to)) << 32) | u64::from(from.max(to)), c)
            })
            .collect();
        half_edges.sort_unstable();
        let mut opposite = vec![NONE; num_corners];
        let mut i = 0;
        while i < half_edges.len() {
            let (key, c0) = half_edges[i];
            let mut j = i + 1;
            while j < half_edges.len() && half_edges[j].0 == key {
                j += 1;
            }
            match j - i {
                1 => {}
                2 => {
                    let c1 = half_edges[i + 1].1;
                    let from0 = vertex[next(c0) as usize];
                    let from1 = vertex[next(c1) as usize];
                    if from0 == from1 {
                        let to0 = vertex[prev(c0) as usize];
                        return Err(DecimateError::InconsistentOrientation {
                            vertices: [from0, to0],
                        });
                    }
                    opposite[c0 as usize] = c1;
                    opposite[c1 as usize] = c0;
                }
                _ => {
                    let vertices = [(key >> 32) as u32, key as u32];
                    return Err(DecimateError::NonManifoldEdge { vertices });
                }
            }
            i = j;
        }

        // === Per-vertex incidence
        let mut face_count = vec![0u32; num_vertices];
        let mut vertex_corner = vec![NONE; num_vertices];
        for (c, &v) in vertex.iter().enumerate() {
            face_count[v as usize] += 1;
            vertex_corner[v as usize] = c as u32;
        }
        if let Some(v) = face_count.iter().position(|&n| n == 0) {
            return Err(DecimateError::UnreferencedVertex { vertex: v as u32 });
        }
        let mut table = Self {
            vertex,
            opposite,
            vertex_corner,
            face_count,
            boundary: vec![false; num_vertices],
            face_alive: vec![true; faces.len()],
        };

        // === Vertex manifoldness: one fan reaches every face of the vertex
        let mut fan = Vec::new();
        for v in 0..num_vertices as u32 {
            let boundary = table.gather_corners(v, &mut fan);
            if fan.len() != table.face_count[v as usize] as usize {
                return Err(DecimateError::NonManifoldVertex { vertex: v });
            }
            table.boundary[v as usize] = boundary;
        }
        Ok(table)
    }

    /// Fills `out` with the live corners around `v`, in fan order starting at the boundary if
    /// there is one, and returns whether `v` is on the boundary.
    pub(crate) fn gather_corners(&self, v: u32, out: &mut Vec<u32>) -> bool {
        out.clear();
        self.walk_fan(v, |c| out.push(c))
    }

    /// As [`Self::gather_corners`], with each corner `c` stored as
    /// `[c, vertex[next c], vertex[prev c]]`, the form the collapse guards read.
    pub(crate) fn gather_ring(&self, v: u32, out: &mut Vec<[u32; 3]>) -> bool {
        out.clear();
        self.walk_fan(v, |c| {
            out.push([c, self.vertex[next(c) as usize], self.vertex[prev(c) as usize]]);
        })
    }

    fn walk_fan(&self, v: u32, mut visit: impl FnMut(u32)) -> bool {
        let start = self.vertex_corner[v as usize];
        // The fan cannot be longer than the number of faces; the cap keeps a corrupted table
        // from looping (our own bug, caught by the debug assertion below).
        let cap = self.face_count[v as usize] as usize + 1;
        // Rewind to the first corner of the fan (across the edge opposite next(c)).
        let mut first = start;
        let mut boundary = false;
        for _ in 0..cap {
            let o = self.opposite[next(first) as usize];
            if o == NONE {
                boundary = true;
                break;
            }
            let candidate = next(o);
            if candidate == start {
                break;
            }
            first = candidate;
        }
        // Walk forward (across the edge opposite prev(c)).
        let mut corner = first;
        visit(corner);
        let mut count = 1;
        for _ in 0..cap {
            let o = self.opposite[prev(corner) as usize];
            if o == NONE {
                break;
            }
            corner = prev(o);
            if corner == first {
                break;
            }
            visit(corner);
            count += 1;
        }
        debug_assert!(count <= cap, "corner fan of vertex {v} does not close");
        boundary
    }

    /// The three vertices of a face (live or not).
    #[inline]
    pub(crate) fn face(&self, face: usize) -> [u32; 3] {
        [self.vertex[3 * face], self.vertex[3 * face + 1], self.vertex[3 * face + 2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetrahedron() -> Vec<[u32; 3]> {
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    }

    #[test]
    fn tetrahedron_fans_close_and_have_no_boundary() {
        let table = CornerTable::new(4, &tetrahedron()).unwrap();
        let mut fan = Vec::new();
        for v in 0..4 {
            assert!(!table.gather_corners(v, &mut fan));
            assert_eq!(fan.len(), 3);
            assert!(fan.iter().all(|&c| table.vertex[c as usize] == v));
        }
        assert!(table.opposite.iter().all(|&o| o != NONE));
    }

    #[test]
    fn open_fan_starts_at_the_boundary() {
        // Two triangles sharing edge (1, 2): every vertex is on the boundary.
        let table = CornerTable::new(4, &[[0, 1, 2], [2, 1, 3]]).unwrap();
        let mut fan = Vec::new();
        assert!(table.gather_corners(1, &mut fan));
        assert_eq!(fan.len(), 2);
        assert!(table.boundary.iter().all(|&b| b));
    }

    #[test]
    fn defects_are_named() {
        let flipped = vec![[0, 1, 2], [0, 1, 3]];
        assert_eq!(
            CornerTable::new(4, &flipped).unwrap_err(),
            DecimateError::InconsistentOrientation { vertices: [0, 1] }
        );
        let fin = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        assert!(matches!(
            CornerTable::new(5, &fin).unwrap_err(),
            DecimateError::NonManifoldEdge { vertices: [0, 1] }
        ));
        // Two triangles touching at vertex 0 only (a bow tie).
        let bow_tie = vec![[0, 1, 2], [0, 3, 4]];
        assert_eq!(
            CornerTable::new(5, &bow_tie).unwrap_err(),
            DecimateError::NonManifoldVertex { vertex: 0 }
        );
        assert_eq!(
            CornerTable::new(4, &[[0, 1, 2]]).unwrap_err(),
            DecimateError::UnreferencedVertex { vertex: 3 }
        );
        assert!(matches!(
            CornerTable::new(3, &[[0, 1, 3]]).unwrap_err(),
            DecimateError::VertexOutOfRange { face: 0, vertex: 3, .. }
        ));
        assert_eq!(
            CornerTable::new(3, &[[0, 1, 1]]).unwrap_err(),
            DecimateError::RepeatedVertex { face: 0, vertex: 1 }
        );
    }
}
