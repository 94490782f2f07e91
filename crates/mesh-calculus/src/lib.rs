//! Discrete exterior calculus (DEC) operators on triangle meshes, from vertex positions or from
//! edge lengths alone, each with its vector-Jacobian product (VJP) for reverse-mode
//! differentiation.
#![deny(missing_docs)]

mod error;
mod geometry;
mod intrinsic_delaunay;
mod laplacian;
mod mass;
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
pub use intrinsic_delaunay::{DELAUNAY_TOLERANCE, IntrinsicDelaunay, IntrinsicDelaunayOptions};
pub use laplacian::{LaplacianAssembly, cotan_laplacian, intrinsic_cotan_laplacian};
pub use mass::{DualAreaKind, lumped_mass, lumped_mass_vjp, vertex_dual_areas};
pub use operators::{
    diagonal_matrix, edge_cotan_weights, edge_cotan_weights_vjp, exterior_derivative_0,
    exterior_derivative_1, extrinsic_divergence, extrinsic_gradient, hodge_star_0, hodge_star_1,
    hodge_star_2, intrinsic_divergence, intrinsic_gradient,
};
pub use topology::{EdgeTopology, NO_FACE};
