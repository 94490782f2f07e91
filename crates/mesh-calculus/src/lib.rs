//! Discrete exterior calculus (DEC) operators on triangle meshes, from vertex positions or from
//! edge lengths alone, each with its vector-Jacobian product (VJP) for reverse-mode
//! differentiation.
//!
//! Inputs are plain slices — positions `&[[f64; 3]]` or per-edge lengths `&[f64]`, faces
//! `&[[u32; 3]]` (counter-clockwise seen from outside) — and outputs are `Vec`s or
//! [`nalgebra_sparse::CscMatrix`]. No mesh type is required. Everything per face is a function
//! of the face's three *corner lengths* (`corner_lengths[f][c]` = length of the edge opposite
//! corner `c`), so the same code serves extrinsic meshes and intrinsic triangulations
//! (including Δ-complexes after intrinsic flips).
//!
//! # Principal types
//! - [`EdgeTopology`]: the unique edges of a simplicial mesh, each face's three edges and each
//!   edge's faces.
//! - [`LaplacianAssembly`]: the sparsity pattern of `S` (and of `M + tS`) built once per
//!   connectivity; values are refilled per geometry by one loop over the faces, with the VJP of
//!   the refill.
//! - [`GradientAssembly`]: the same for the intrinsic gradient `G` and the weak divergence.
//! - [`IntrinsicDelaunay`]: intrinsic Delaunay flips on edge lengths with a tape and its VJP;
//!   [`IntrinsicDelaunay::replay`] re-applies a tape's flips to new lengths of the same mesh
//!   (smooth in them while every replayed triangle stays valid, see [`REPLAY_MARGIN`]).
//! - [`IntrinsicMollification`]: Sharp & Crane's uniform length shift that keeps
//!   near-degenerate faces away from zero area, with its VJP.
//! - [`CalculusError`]: what can be wrong with the caller's data, naming the face/edge/vertex.
//!
//! # Operators
//!
//! | operator | function | shape | sign / form | source |
//! |---|---|---|---|---|
//! | cotan Laplacian `S` | [`LaplacianAssembly::stiffness_values`], [`cotan_laplacian`] | `#V × #V` | PSD, `S_ij = −½(cot α_ij + cot β_ij)`, `S_ii = −Σ_j S_ij`; weak form (`uᵀSu = ∫|∇u|²`); = −libigl `cotmatrix` | Pinkall & Polthier 1993, eq. 5 |
//! | lumped mass `M` | [`lumped_mass`] | `#V` (diagonal) | `M_ii = Σ_{f∋i} A_f/3` (barycentric) | — |
//! | dual areas | [`vertex_dual_areas`] | `#V` | barycentric or mixed Voronoi | Meyer et al. 2003, Fig. 4 |
//! | intrinsic gradient `G` | [`intrinsic_gradient`] | `2#F × #V`, rows `2f, 2f+1` = x, y in face `f`'s layout | strong (pointwise per face); `S = Gᵀ W G`, `W = diag(A) ⊗ I₂` | Crane et al. 2013 (heat method), §3.2 |
//! | extrinsic gradient `G` | [`extrinsic_gradient`] | `3#F × #V`, rows `3f..3f+3` = x, y, z | strong; `S = Gᵀ W G`, `W = diag(A) ⊗ I₃` | same; = libigl `grad` up to row order |
//! | divergence | [`intrinsic_divergence`], [`extrinsic_divergence`] | `#V × 2#F` / `#V × 3#F` | weak (integrated), `div = −Gᵀ W`, so `div ∘ G = −S` | Crane et al. 2013, §3.2 |
//! | `d0` | [`exterior_derivative_0`] | `#E × #V` | `(d0 u)_e = u_b − u_a`, edge `[a, b]`, `a < b` | Crane et al. 2013 (DEC course), §3 |
//! | `d1` | [`exterior_derivative_1`] | `#F × #E` | `+1` where the face runs the edge `a → b`; `d1 d0 = 0` | same |
//! | `⋆0`, `⋆1`, `⋆2` | [`hodge_star_0`], [`hodge_star_1`], [`hodge_star_2`] | diagonal `#V`, `#E`, `#F` | dual areas; cotan weights [`edge_cotan_weights`]; `1/A_f`; `S = d0ᵀ ⋆1 d0` | same, §4 |
//!
//! Per-face building blocks, each with a `_vjp`: [`edge_lengths`], [`corner_lengths_from_edges`],
//! [`corner_lengths_from_positions`], [`face_areas`] (Kahan's stable Heron), [`corner_cotans`],
//! [`face_hat_gradients`] (intrinsic 2-D), [`extrinsic_hat_gradients`] (3-D), [`lumped_mass`],
//! [`edge_cotan_weights`]; plus [`corner_angles`]. A VJP takes the bar (the cotangent
//! `∂L/∂output`) of a function's output and returns the bar of its input; chaining them takes a
//! bar on `S`'s values, `M`, face areas or `G`'s entries back to edge lengths and positions.
//!
//! # Example
//! ```
//! use mesh_calculus::*;
//!
//! // A regular tetrahedron: every edge has the same cotan weight.
//! let positions = [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]];
//! let faces = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]];
//! let topology = EdgeTopology::new(4, &faces)?;
//! let lengths = edge_lengths(&positions, &topology.edges);
//! let corner_lengths = corner_lengths_from_edges(&topology.face_edges, &lengths);
//! let assembly = LaplacianAssembly::new(4, &faces);
//! let stiffness = assembly.to_csc(assembly.stiffness_values(&corner_cotans(&corner_lengths)));
//! // S_01 = −½(cot 60° + cot 60°) = −1/√3, and S·1 = 0.
//! let s01 = stiffness.get_entry(0, 1).unwrap().into_value();
//! assert!((s01 + 1.0 / 3f64.sqrt()).abs() < 1e-12);
//! let mass = lumped_mass(4, &faces, &face_areas(&corner_lengths));
//! assert!((mass.iter().sum::<f64>() - 8.0 * 3f64.sqrt()).abs() < 1e-12);
//!
//! // Reverse mode: a bar on S's values back to the positions.
//! let values_bar = vec![1.0; assembly.nnz()];
//! let corner_bar = corner_cotans_vjp(&corner_lengths, &assembly.stiffness_values_vjp(&values_bar));
//! let lengths_bar = corner_lengths_from_edges_vjp(&topology.face_edges, lengths.len(), &corner_bar);
//! let positions_bar = edge_lengths_vjp(&positions, &topology.edges, &lengths_bar);
//! // Σ S_ij = 0 for every geometry, so this bar vanishes.
//! assert!(positions_bar.iter().flatten().all(|x| x.abs() < 1e-12));
//! # Ok::<(), CalculusError>(())
//! ```
//!
//! # Current state / limitations
//! - The per-face kernels assume valid triangles; check user data once with
//!   [`validate_corner_lengths`] (the one-off [`cotan_laplacian`] and [`IntrinsicDelaunay`] do).
//! - [`EdgeTopology`], [`exterior_derivative_0`] and [`exterior_derivative_1`] need a simplicial
//!   manifold mesh (edges determined by their endpoints); the Laplacian, mass, gradient,
//!   divergence and [`edge_cotan_weights`] also accept the Δ-complex faces of
//!   [`IntrinsicDelaunay`].
//! - Intrinsic Delaunay makes every interior cotan weight non-negative; a boundary edge facing
//!   an obtuse angle keeps its negative weight (fixing it needs vertex insertion, not flips), so
//!   the maximum principle holds on closed meshes and away from such boundary edges.
//! - [`IntrinsicDelaunay::replay`] keeps the recorded combinatorics, so its result need not be
//!   Delaunay; a refused replay (`Ok(None)`) leaves the caller to flip the new lengths afresh.
//! - The mixed Voronoi dual area has no VJP (the project's mass is barycentric).
//! - Single-threaded: callers parallelize over shapes.
#![deny(missing_docs)]

mod error;
mod geometry;
mod gradient_assembly;
mod intrinsic_delaunay;
mod laplacian;
mod mass;
mod mollification;
mod operators;
mod topology;

pub use error::CalculusError;
pub use geometry::{
    corner_angles, corner_cotans, corner_cotans_vjp, corner_lengths_from_edges,
    corner_lengths_from_edges_vjp, corner_lengths_from_positions,
    corner_lengths_from_positions_vjp, edge_lengths, edge_lengths_vjp, extrinsic_hat_gradients,
    extrinsic_hat_gradients_vjp, face_areas, face_areas_vjp, face_hat_gradients,
    face_hat_gradients_vjp, triangle_area, triangle_cotans, triangle_cotans_vjp,
    validate_corner_lengths,
};
pub use gradient_assembly::GradientAssembly;
pub use intrinsic_delaunay::{
    DELAUNAY_TOLERANCE, IntrinsicDelaunay, IntrinsicDelaunayOptions, REPLAY_MARGIN,
};
pub use laplacian::{LaplacianAssembly, cotan_laplacian, intrinsic_cotan_laplacian};
pub use mass::{DualAreaKind, lumped_mass, lumped_mass_vjp, vertex_dual_areas};
pub use mollification::{DEFAULT_MOLLIFY_FACTOR, IntrinsicMollification};
pub use operators::{
    diagonal_matrix, edge_cotan_weights, edge_cotan_weights_vjp, exterior_derivative_0,
    exterior_derivative_1, extrinsic_divergence, extrinsic_gradient, hodge_star_0, hodge_star_1,
    hodge_star_2, intrinsic_divergence, intrinsic_gradient,
};
pub use topology::{EdgeTopology, NO_FACE};

/// The README's example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
