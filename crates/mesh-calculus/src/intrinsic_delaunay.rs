//! Intrinsic Delaunay triangulation by edge flips on lengths only, recorded on a tape so that
//! the flipped lengths can be differentiated with respect to the input lengths.
//!
//! This is based on: Fisher, Springborn, Schröder, Bobenko, "An Algorithm for the Construction
//! of Intrinsic Delaunay Triangulations with Applications to Digital Geometry Processing"
//! (Computing 2007), and Sharp, Soliman, Crane, "Navigating Intrinsic Triangulations"
//! (SIGGRAPH 2019), §2.4 and §3.3 (Δ-complexes, the flip by planar layout).
//!
//! An edge is Delaunay when the angles opposite it sum to at most π, i.e. `cot α + cot β ≥ 0`.
//! Flipping every non-Delaunay edge (a queue, re-checking the four neighbours of each flip)
//! terminates at the intrinsic Delaunay triangulation, on which every cotan weight is
//! non-negative, so `S` satisfies the discrete maximum principle. The length of a flipped
//! edge comes from laying its two triangles out in the plane: it is a smooth function of the
//! five lengths of the old pair, so the flips' VJP runs the tape backwards through those
//! functions, and it is exact wherever the flip sequence does not change (almost everywhere).

use std::collections::VecDeque;

use crate::CalculusError;
use crate::geometry::{triangle_area, triangle_cotans, validate_corner_lengths};
use crate::topology::EdgeTopology;

/// Marks the missing second side of a boundary edge in the half-edge table.
const NO_SIDE: u32 = u32::MAX;

/// A near-tie edge (`−tolerance ≤ cot α + cot β < 0`) is left alone: flipping it changes S by
/// less than the tolerance, and round-off could otherwise flip an edge and its replacement back
/// and forth. Cotangents are scale-free, so an absolute tolerance suits every mesh scale.
pub const DELAUNAY_TOLERANCE: f64 = 1e-13;

/// The quality margin of a replayed triangulation ([`IntrinsicDelaunay::replay`]): it is kept
/// while each of its triangles, of sides `a, b, c` and semi-perimeter `s`, has
/// `(s − max(a, b, c)) / s` (1/3 when equilateral, 0 when degenerate) above it. At `1e-3` a
/// triangle is a sliver with an angle of about 172° or 0.1°, whose cotangents reach hundreds:
/// still a valid triangle that the operators can be built on, but a geometry this far from the
/// recorded one deserves flips of its own. Scale-free, like the quality it bounds.
pub const REPLAY_MARGIN: f64 = 1e-3;

/// Options of [`IntrinsicDelaunay::with_options`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntrinsicDelaunayOptions {
    /// Flip an edge when `cot α + cot β < −tolerance` (see [`DELAUNAY_TOLERANCE`]).
    pub tolerance: f64,
    /// The most flips allowed before giving up with [`CalculusError::FlipLimitExceeded`];
    /// `None` means `100 · #E + 1000`. The flip algorithm always terminates in exact arithmetic,
    /// but no useful bound on its flip count is known; in practice it flips a fraction of the
    /// edges, so the default bound only trips on a bug or on pathological round-off.
    pub max_flips: Option<usize>,
}

impl Default for IntrinsicDelaunayOptions {
    fn default() -> Self {
        Self { tolerance: DELAUNAY_TOLERANCE, max_flips: None }
    }
}

/// One recorded flip: the edge, the four outer edges of its old pair of triangles
/// (`[jk, ki, il, lj]`, see [`flipped_length`]) and the five lengths it was computed from.
#[derive(Debug, Clone, Copy)]
struct Flip {
    edge: u32,
    outer: [u32; 4],
    old_lengths: [f64; 5],
}

/// An intrinsic Delaunay triangulation of a mesh's edge lengths, reached by flips, with the tape
/// of those flips for the VJP.
///
/// The result is in general a Δ-complex: two edges may join the same pair of vertices and a
/// face may list a vertex twice. Edges are identified by index (`face_edges`), never by
/// endpoints; [`crate::LaplacianAssembly`] sums duplicate entries, so
/// `LaplacianAssembly::new(n, &delaunay.faces)` with [`IntrinsicDelaunay::corner_lengths`] gives
/// the intrinsic Delaunay Laplacian.
#[derive(Debug, Clone)]
pub struct IntrinsicDelaunay {
    /// Faces after flipping (vertex indices unchanged; `#F` unchanged; still consistently
    /// oriented).
    pub faces: Vec<[u32; 3]>,
    /// `face_edges[f][c]` = index of the edge opposite corner `c` of `faces[f]`.
    pub face_edges: Vec<[u32; 3]>,
    /// Lengths after flipping; `#E` unchanged (edge `e` may now join other vertices).
    pub edge_lengths: Vec<f64>,
    /// The number of flips performed.
    pub num_flips: usize,
    tape: Vec<Flip>,
}

impl IntrinsicDelaunay {
    /// Flips the intrinsic triangulation `(faces, edge_lengths)` to Delaunay with the default
    /// options. `topology` must be `EdgeTopology::new(_, faces)`.
    ///
    /// # Errors
    /// See [`IntrinsicDelaunay::with_options`].
    pub fn new(
        topology: &EdgeTopology,
        faces: &[[u32; 3]],
        edge_lengths: &[f64],
    ) -> Result<Self, CalculusError> {
        Self::with_options(topology, faces, edge_lengths, IntrinsicDelaunayOptions::default())
    }

    /// Flips the intrinsic triangulation `(faces, edge_lengths)` to Delaunay.
    ///
    /// Boundary edges and edges whose two sides are the same face are never flipped.
    ///
    /// # Errors
    /// [`CalculusError::FaceCountMismatch`] / [`CalculusError::EdgeCountMismatch`] when the
    /// inputs do not match `topology`; [`CalculusError::InvalidEdgeLength`] for a length that is
    /// not finite and positive; [`CalculusError::DegenerateFace`] for lengths violating the
    /// triangle inequality; [`CalculusError::InconsistentOrientation`] when two faces traverse an
    /// edge in the same direction; [`CalculusError::FlipLimitExceeded`] when the flip bound is
    /// hit.
    pub fn with_options(
        topology: &EdgeTopology,
        faces: &[[u32; 3]],
        edge_lengths: &[f64],
        options: IntrinsicDelaunayOptions,
    ) -> Result<Self, CalculusError> {
        // === Preconditions
        let num_edges = topology.edges.len();
        if faces.len() != topology.face_edges.len() {
            return Err(CalculusError::FaceCountMismatch {
                expected: topology.face_edges.len(),
                found: faces.len(),
            });
        }
        if edge_lengths.len() != num_edges {
            return Err(CalculusError::EdgeCountMismatch {
                expected: num_edges,
                found: edge_lengths.len(),
            });
        }
        if let Some(edge) = edge_lengths.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(CalculusError::InvalidEdgeLength { edge, length: edge_lengths[edge] });
        }
        let mut state = FlipState {
            faces: faces.to_vec(),
            face_edges: topology.face_edges.clone(),
            lengths: edge_lengths.to_vec(),
            sides: vec![[NO_SIDE; 2]; num_edges],
        };
        validate_corner_lengths(&state.corner_lengths())?;

        // === Half-edge table: the (face, corner) on each side of every edge
        for (f, edges) in state.face_edges.iter().enumerate() {
            for c in 0..3 {
                let sides = &mut state.sides[edges[c] as usize];
                let slot = if sides[0] == NO_SIDE { 0 } else { 1 };
                sides[slot] = (3 * f + c) as u32;
            }
        }
        for (e, sides) in state.sides.iter().enumerate() {
            if sides[1] == NO_SIDE {
                continue;
            }
            let (f0, c0) = split(sides[0]);
            let (f1, c1) = split(sides[1]);
            // Consistent orientation: the second face runs the edge backwards.
            if state.faces[f0][(c0 + 1) % 3] != state.faces[f1][(c1 + 2) % 3] {
                return Err(CalculusError::InconsistentOrientation { edge: topology.edges[e] });
            }
        }

        // === Flip loop over a queue of edges to (re)check
        let max_flips = options.max_flips.unwrap_or(100 * num_edges + 1000);
        let mut queue: VecDeque<u32> = (0..num_edges as u32).collect();
        let mut queued = vec![true; num_edges];
        let mut tape = Vec::new();
        while let Some(e) = queue.pop_front() {
            queued[e as usize] = false;
            let Some(flip) = state.flip_if_not_delaunay(e, options.tolerance) else {
                continue;
            };
            if tape.len() == max_flips {
                // Loop exit on the guard: the flip was computed but not applied.
                return Err(CalculusError::FlipLimitExceeded { max_flips });
            }
            state.apply(&flip);
            for &outer in &flip.outer {
                if !queued[outer as usize] {
                    queued[outer as usize] = true;
                    queue.push_back(outer);
                }
            }
            tape.push(flip);
        }
        // Loop exit: the queue is empty, so every edge was checked after its last change.
        Ok(Self {
            faces: state.faces,
            face_edges: state.face_edges,
            edge_lengths: state.lengths,
            num_flips: tape.len(),
            tape,
        })
    }

    /// Replays this triangulation's flips, in their recorded order, on new lengths of the same
    /// input mesh: the result has the same faces and face edges, and the length of every
    /// flipped edge is recomputed from the new lengths by the planar layout of its quad, flip
    /// after flip. No flip is chosen from the new geometry, so wherever the replay is valid the
    /// replayed lengths are a smooth function of the input lengths (a fresh
    /// [`IntrinsicDelaunay::new`] jumps where its flip sequence changes). The result need not
    /// be Delaunay; its tape holds the new lengths, so its
    /// [`IntrinsicDelaunay::edge_lengths_vjp`] is the exact derivative of the replay. On the
    /// lengths this triangulation was flipped from, the replay gives the same bits.
    ///
    /// A replayed flip is valid when its quad is strictly convex (the new edge crosses the old
    /// one between its endpoints, so the two new triangles tile the old pair: the replay is
    /// still a triangulation of the same surface) and both new triangles have a quality
    /// `(s − max side) / s` above `margin` (see [`REPLAY_MARGIN`]); so must every triangle of
    /// the result, flipped or not. A triangle is held to the smaller of `margin` and half its
    /// quality in this triangulation, so that a replay close to the recorded lengths always
    /// succeeds, also where the recorded triangle is already thin.
    ///
    /// Returns `Ok(None)` where a replayed triangle is invalid: the new lengths need flips of
    /// their own.
    /// `topology` must be the one this triangulation was flipped from (`EdgeTopology::new(_,
    /// faces)` of the same input faces).
    ///
    /// # Errors
    /// As [`IntrinsicDelaunay::with_options`] for the new lengths:
    /// [`CalculusError::FaceCountMismatch`], [`CalculusError::EdgeCountMismatch`],
    /// [`CalculusError::InvalidEdgeLength`], [`CalculusError::DegenerateFace`] (a face of the
    /// input).
    pub fn replay(
        &self,
        topology: &EdgeTopology,
        edge_lengths: &[f64],
        margin: f64,
    ) -> Result<Option<Self>, CalculusError> {
        // === Preconditions, as for a fresh flip
        if topology.face_edges.len() != self.faces.len() {
            return Err(CalculusError::FaceCountMismatch {
                expected: self.faces.len(),
                found: topology.face_edges.len(),
            });
        }
        if edge_lengths.len() != self.edge_lengths.len() {
            return Err(CalculusError::EdgeCountMismatch {
                expected: self.edge_lengths.len(),
                found: edge_lengths.len(),
            });
        }
        if let Some(edge) = edge_lengths.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(CalculusError::InvalidEdgeLength { edge, length: edge_lengths[edge] });
        }
        validate_corner_lengths(&crate::geometry::corner_lengths_from_edges(
            &topology.face_edges,
            edge_lengths,
        ))?;

        // === The recorded flips, in order, on the new lengths
        let required = |recorded: [f64; 3]| margin.min(0.5 * triangle_quality(recorded));
        let mut lengths = edge_lengths.to_vec();
        let mut tape = Vec::with_capacity(self.tape.len());
        for recorded in &self.tape {
            let [a, b, c, d] = recorded.outer;
            let old_lengths = [
                lengths[recorded.edge as usize],
                lengths[a as usize],
                lengths[b as usize],
                lengths[c as usize],
                lengths[d as usize],
            ];
            let new_length = flipped_length(old_lengths);
            let recorded_length = flipped_length(recorded.old_lengths);
            let [_, ra, rb, rc, rd] = recorded.old_lengths;
            let [_, na, nb, nc, nd] = old_lengths;
            // The new triangles (k, i, l) and (l, j, k), as `flip_if_not_delaunay` lays them out.
            let valid = new_length.is_finite()
                && quad_is_convex(old_lengths)
                && triangle_quality([nc, new_length, nb]) > required([rc, recorded_length, rb])
                && triangle_quality([na, new_length, nd]) > required([ra, recorded_length, rd]);
            if !valid {
                // Loop exit: this flip would fold the triangulation or make a sliver.
                return Ok(None);
            }
            lengths[recorded.edge as usize] = new_length;
            tape.push(Flip { edge: recorded.edge, outer: recorded.outer, old_lengths });
        }
        // Loop exit: every recorded flip was replayed.

        // === Every triangle of the result, the input's unflipped ones included
        let recorded = self.corner_lengths();
        let replayed = crate::geometry::corner_lengths_from_edges(&self.face_edges, &lengths);
        if recorded.iter().zip(&replayed).any(|(&r, &l)| triangle_quality(l) <= required(r)) {
            return Ok(None);
        }
        Ok(Some(Self {
            faces: self.faces.clone(),
            face_edges: self.face_edges.clone(),
            edge_lengths: lengths,
            num_flips: tape.len(),
            tape,
        }))
    }

    /// Per-face corner lengths of the flipped triangulation
    /// (`corner_lengths[f][c] = edge_lengths[face_edges[f][c]]`).
    pub fn corner_lengths(&self) -> Vec<[f64; 3]> {
        crate::geometry::corner_lengths_from_edges(&self.face_edges, &self.edge_lengths)
    }

    /// The two endpoints of every edge after flipping (in the order a face traverses it; an
    /// edge may join a vertex to itself or duplicate another edge's endpoints).
    pub fn edge_endpoints(&self) -> Vec<[u32; 2]> {
        let mut endpoints = vec![[0u32; 2]; self.edge_lengths.len()];
        for (face, edges) in self.faces.iter().zip(&self.face_edges) {
            for c in 0..3 {
                endpoints[edges[c] as usize] = [face[(c + 1) % 3], face[(c + 2) % 3]];
            }
        }
        endpoints
    }

    /// VJP of the flips: given the bar on the flipped edge lengths, the bar on the input edge
    /// lengths (runs the tape backwards; each flipped length depends on five earlier ones).
    pub fn edge_lengths_vjp(&self, edge_lengths_bar: &[f64]) -> Vec<f64> {
        assert_eq!(edge_lengths_bar.len(), self.edge_lengths.len(), "one bar per edge");
        let mut bar = edge_lengths_bar.to_vec();
        for flip in self.tape.iter().rev() {
            let e = flip.edge as usize;
            let new_bar = bar[e];
            let partials = flipped_length_partials(flip.old_lengths);
            // The old edge e is replaced by the new one, so its bar is overwritten, not summed.
            bar[e] = new_bar * partials[0];
            for (k, &outer) in flip.outer.iter().enumerate() {
                bar[outer as usize] += new_bar * partials[k + 1];
            }
        }
        bar
    }
}

/// The mutable triangulation during flipping.
struct FlipState {
    faces: Vec<[u32; 3]>,
    face_edges: Vec<[u32; 3]>,
    lengths: Vec<f64>,
    /// Half-edges `3f + c` on each side of every edge; [`NO_SIDE`] on the boundary.
    sides: Vec<[u32; 2]>,
}

#[inline]
fn split(half_edge: u32) -> (usize, usize) {
    ((half_edge / 3) as usize, (half_edge % 3) as usize)
}

impl FlipState {
    fn corner_lengths(&self) -> Vec<[f64; 3]> {
        crate::geometry::corner_lengths_from_edges(&self.face_edges, &self.lengths)
    }

    fn face_lengths(&self, f: usize) -> [f64; 3] {
        let e = self.face_edges[f];
        [self.lengths[e[0] as usize], self.lengths[e[1] as usize], self.lengths[e[2] as usize]]
    }

    /// The flip of edge `e` if it is interior, has two distinct faces and is not Delaunay, and
    /// its two new triangles are numerically valid.
    fn flip_if_not_delaunay(&self, e: u32, tolerance: f64) -> Option<Flip> {
        let [side0, side1] = self.sides[e as usize];
        if side1 == NO_SIDE {
            return None;
        }
        let (f0, c0) = split(side0);
        let (f1, c1) = split(side1);
        if f0 == f1 {
            return None;
        }
        let l0 = self.face_lengths(f0);
        let l1 = self.face_lengths(f1);
        let cot0 = triangle_cotans(l0, triangle_area(l0))[c0];
        let cot1 = triangle_cotans(l1, triangle_area(l1))[c1];
        if cot0 + cot1 >= -tolerance {
            return None;
        }
        // Face f0 = (k, i, j) from corner c0 runs the edge i → j; face f1 = (l, j, i) from
        // corner c1 runs it back. Outer edges: a = jk, b = ki (in f0), c = il, d = lj (in f1).
        let a = self.face_edges[f0][(c0 + 1) % 3];
        let b = self.face_edges[f0][(c0 + 2) % 3];
        let c = self.face_edges[f1][(c1 + 1) % 3];
        let d = self.face_edges[f1][(c1 + 2) % 3];
        let old_lengths = [
            self.lengths[e as usize],
            self.lengths[a as usize],
            self.lengths[b as usize],
            self.lengths[c as usize],
            self.lengths[d as usize],
        ];
        let new_length = flipped_length(old_lengths);
        // A non-Delaunay pair always forms a convex quad, so its flip is valid in exact
        // arithmetic; this only refuses a flip that round-off would make degenerate.
        let valid = |l: [f64; 3]| triangle_area(l) > 0.0;
        if !(new_length.is_finite()
            && valid([old_lengths[3], new_length, old_lengths[2]])
            && valid([old_lengths[1], new_length, old_lengths[4]]))
        {
            return None;
        }
        Some(Flip { edge: e, outer: [a, b, c, d], old_lengths })
    }

    /// Replaces the pair (k, i, j), (l, j, i) by (k, i, l), (l, j, k), the new edge kl keeping
    /// index `e`.
    fn apply(&mut self, flip: &Flip) {
        let e = flip.edge;
        let [a, b, c, d] = flip.outer;
        let [side0, side1] = self.sides[e as usize];
        let (f0, c0) = split(side0);
        let (f1, c1) = split(side1);
        let k = self.faces[f0][c0];
        let i = self.faces[f0][(c0 + 1) % 3];
        let j = self.faces[f0][(c0 + 2) % 3];
        let l = self.faces[f1][c1];

        // Locate every outer edge's old side before writing any (two outer edges may be the
        // same edge in a Δ-complex, and a new side may equal another edge's old one).
        let old_sides = [
            (a, 3 * f0 + (c0 + 1) % 3),
            (b, 3 * f0 + (c0 + 2) % 3),
            (c, 3 * f1 + (c1 + 1) % 3),
            (d, 3 * f1 + (c1 + 2) % 3),
        ];
        let new_sides = [3 * f1, 3 * f0 + 2, 3 * f0, 3 * f1 + 2];
        let slots: [usize; 4] = old_sides.map(|(edge, side)| {
            let sides = self.sides[edge as usize];
            if sides[0] == side as u32 { 0 } else { 1 }
        });
        for n in 0..4 {
            self.sides[old_sides[n].0 as usize][slots[n]] = new_sides[n] as u32;
        }
        self.sides[e as usize] = [(3 * f0 + 1) as u32, (3 * f1 + 1) as u32];

        self.faces[f0] = [k, i, l];
        self.face_edges[f0] = [c, e, b];
        self.faces[f1] = [l, j, k];
        self.face_edges[f1] = [a, e, d];
        self.lengths[e as usize] = flipped_length(flip.old_lengths);
    }
}

/// Length of the other diagonal kl of the quad formed by triangles (i, j, k) and (j, i, l)
/// laid out in the plane on either side of ij, from `[|ij|, |jk|, |ki|, |il|, |lj|]`.
///
/// With `i = (0, 0)`, `j = (L, 0)`, k above and l below the axis:
/// `Δx = (|ki|² − |jk|² + |lj|² − |il|²) / (2L)`, `Δy = 2 (A_ijk + A_jil) / L`, `|kl| = |(Δx, Δy)|`.
pub(crate) fn flipped_length(lengths: [f64; 5]) -> f64 {
    let [l, a, b, c, d] = lengths;
    let dx = (b * b - a * a + d * d - c * c) / (2.0 * l);
    let dy = 2.0 * (triangle_area([l, a, b]) + triangle_area([l, c, d])) / l;
    dx.hypot(dy)
}

/// Whether the quad of [`flipped_length`]'s layout is strictly convex at `i` and `j`: its
/// diagonal kl crosses the axis strictly between `i = (0, 0)` and `j = (L, 0)`. With k at
/// height `2A_ijk/L` and l at depth `2A_jil/L`, the crossing is at the fraction
/// `A_ijk / (A_ijk + A_jil)` of the way from k to l.
fn quad_is_convex(lengths: [f64; 5]) -> bool {
    let [l, a, b, c, d] = lengths;
    let kx = (l * l + b * b - a * a) / (2.0 * l);
    let lx = (l * l + c * c - d * d) / (2.0 * l);
    let (above, below) = (triangle_area([l, a, b]), triangle_area([l, c, d]));
    let x = kx + (lx - kx) * (above / (above + below));
    0.0 < x && x < l
}

/// `(s − max side) / s`, `s` the semi-perimeter: 1/3 for an equilateral triangle, 0 for a
/// degenerate one, negative when the triangle inequality fails.
fn triangle_quality(l: [f64; 3]) -> f64 {
    let s = 0.5 * (l[0] + l[1] + l[2]);
    (s - l[0].max(l[1]).max(l[2])) / s
}

/// Partial derivatives of [`flipped_length`] with respect to its five inputs.
pub(crate) fn flipped_length_partials(lengths: [f64; 5]) -> [f64; 5] {
    let [l, a, b, c, d] = lengths;
    let area0 = triangle_area([l, a, b]);
    let area1 = triangle_area([l, c, d]);
    // ∂A/∂(side) = ½ side · cot(opposite angle).
    let cot0 = triangle_cotans([l, a, b], area0);
    let cot1 = triangle_cotans([l, c, d], area1);
    let area0_d = [0.5 * l * cot0[0], 0.5 * a * cot0[1], 0.5 * b * cot0[2]];
    let area1_d = [0.5 * l * cot1[0], 0.5 * c * cot1[1], 0.5 * d * cot1[2]];
    let dx = (b * b - a * a + d * d - c * c) / (2.0 * l);
    let dy = 2.0 * (area0 + area1) / l;
    let length = dx.hypot(dy);
    let (ux, uy) = (dx / length, dy / length);
    [
        ux * (-dx / l) + uy * (2.0 * (area0_d[0] + area1_d[0]) / l - dy / l),
        ux * (-a / l) + uy * (2.0 * area0_d[1] / l),
        ux * (b / l) + uy * (2.0 * area0_d[2] / l),
        ux * (-c / l) + uy * (2.0 * area1_d[1] / l),
        ux * (d / l) + uy * (2.0 * area1_d[2] / l),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flipped_length_of_a_unit_square_is_its_diagonal() {
        let s = std::f64::consts::SQRT_2;
        assert!((flipped_length([s, 1.0, 1.0, 1.0, 1.0]) - s).abs() < 1e-15);
        // A rhombus of side 1 with the long diagonal √3 has the short diagonal 1.
        let long = 3.0f64.sqrt();
        assert!((flipped_length([long, 1.0, 1.0, 1.0, 1.0]) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn flipped_length_partials_match_central_differences() {
        let lengths = [1.3, 0.9, 0.8, 1.1, 0.7];
        let partials = flipped_length_partials(lengths);
        // Step 1e-6: central differences have O(h²) ≈ 1e-12 truncation, well below 1e-8.
        let h = 1e-6;
        for k in 0..5 {
            let (mut plus, mut minus) = (lengths, lengths);
            plus[k] += h;
            minus[k] -= h;
            let fd = (flipped_length(plus) - flipped_length(minus)) / (2.0 * h);
            assert!((fd - partials[k]).abs() < 1e-8, "input {k}: {fd} vs {}", partials[k]);
        }
    }

    #[test]
    fn an_obtuse_pair_is_flipped_once() {
        // Rhombus with the long diagonal [0, 2]: both angles opposite it are 120°.
        let faces = [[0, 1, 2], [0, 2, 3]];
        let topology = EdgeTopology::new(4, &faces).unwrap();
        let mut lengths = vec![1.0; topology.num_edges()];
        let diagonal = topology.edges.iter().position(|&e| e == [0, 2]).unwrap();
        lengths[diagonal] = 3.0f64.sqrt();
        let delaunay = IntrinsicDelaunay::new(&topology, &faces, &lengths).unwrap();
        assert_eq!(delaunay.num_flips, 1);
        assert!((delaunay.edge_lengths[diagonal] - 1.0).abs() < 1e-14);
        let endpoints = delaunay.edge_endpoints()[diagonal];
        assert!(endpoints == [1, 3] || endpoints == [3, 1]);
        // Both new faces are equilateral.
        for l in delaunay.corner_lengths() {
            for x in l {
                assert!((x - 1.0).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn a_tight_flip_bound_is_an_error() {
        let faces = [[0, 1, 2], [0, 2, 3]];
        let topology = EdgeTopology::new(4, &faces).unwrap();
        let mut lengths = vec![1.0; topology.num_edges()];
        lengths[1] = 1.9;
        let options = IntrinsicDelaunayOptions { max_flips: Some(0), ..Default::default() };
        assert_eq!(
            IntrinsicDelaunay::with_options(&topology, &faces, &lengths, options).unwrap_err(),
            CalculusError::FlipLimitExceeded { max_flips: 0 }
        );
    }

    #[test]
    fn inconsistent_orientation_is_rejected() {
        let faces = [[0, 1, 2], [0, 3, 2]];
        let topology = EdgeTopology::new(4, &faces).unwrap();
        let lengths = vec![1.0; topology.num_edges()];
        assert_eq!(
            IntrinsicDelaunay::new(&topology, &faces, &lengths).unwrap_err(),
            CalculusError::InconsistentOrientation { edge: [0, 2] }
        );
    }
}
