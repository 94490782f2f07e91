//! Applications of a trained LIMP model: encoding and decoding, interpolation along the latent
//! line with the geodesic distortion of every decoding, style and pose transfer through the
//! split code `z = (z_int | z_ext)`, sampling around the training codes, and completion of
//! partial scans by optimization over the latent space.
//!
//! This is based on: Cosmo et al., "LIMP: Learning Latent Shape Representations with Metric
//! Preservation Priors" (ECCV 2020), §4 (interpolation, disentanglement) and the supplementary
//! material (sampling, shape completion after Litany et al., CVPR 2018).
//!
//! # Principal items
//! - The model is any [`limp_model::ShapeCodec`] (`&mut dyn ShapeCodec`): shapes as f64
//!   positions in, codes out, and back, and the decoder's VJP; the faces of the decodings come
//!   with it where an application meshes them (a run opened from its directory,
//!   `limp_train::TrainedModel`, is a codec and has its faces). This crate does not depend on
//!   the training crate.
//! - [`interpolate`](interpolate::interpolate): decodings at `(1−α) z_A + α z_B`
//!   ([`LatentSplit::lerp`](limp_model::LatentSplit::lerp)), aligned for viewing, with
//!   per-vertex distortion against `(1−α) D_g(A) + α D_g(B)`.
//! - [`transfer`](transfer::transfer): `dec(z_int(A) | z_ext(B))`
//!   ([`LatentSplit::swap`](limp_model::LatentSplit::swap)), style and pose interpolations;
//!   [`bilinear_grid`](transfer::bilinear_grid) between four codes.
//! - [`sample_codes`](sample::sample_codes): codes with `sigma ×` the training spread.
//! - [`complete`](complete::complete): the code whose decoding best covers a partial scan
//!   (asymmetric Chamfer distance, unknown rigid pose, restarts); nearest neighbours from a
//!   k-d tree ([`NearestNeighbors`](nearest::NearestNeighbors), the `kiddo` crate).
//! - [`LatentCodes`](codes::LatentCodes): codes as JSON or `.npy` files; [`shapes`]: shapes by
//!   file or dataset name; [`output`]: meshes (PLY with vertex colours) and PNG previews.
//!
//! # Example
//! ```
//! use limp_apps::transfer::bilinear_grid_codes;
//! use limp_apps::nearest::asymmetric_chamfer;
//! use limp_model::LatentSplit;
//!
//! // Codes of 3 intrinsic + 1 extrinsic coordinates: the swap keeps A's style, B's pose.
//! let split = LatentSplit { intrinsic: 3, extrinsic: 1 };
//! let (a, b) = ([1.0f32, 2.0, 3.0, 4.0], [5.0f32, 6.0, 7.0, 8.0]);
//! assert_eq!(split.swap(&a, &b), vec![1.0, 2.0, 3.0, 8.0]);
//! let grid = bilinear_grid_codes(split, [&a, &b, &b, &a], 3, 3);
//! assert_eq!(grid[4], vec![3.0, 4.0, 5.0, 6.0]); // the centre is the mean of the corners
//!
//! // A tetrahedron covers the midpoint of its edge 0–1 to within half the edge.
//! let tetrahedron = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let chamfer = asymmetric_chamfer(&[[0.5, 0.0, 0.0]], &tetrahedron)?;
//! assert_eq!(chamfer.mean, 0.5);
//! # Ok::<(), limp_apps::AppError>(())
//! ```
//!
//! # Current state / limitations
//! - Completion measures coverage against the decoded *vertices*, not the surface: with a
//!   coarse decoder (hundreds of vertices) the achieved distance is bounded below by the vertex
//!   spacing unless the part's points are themselves vertices. The part's scale must match the
//!   training data (only a rigid motion is searched). The pose search (168 rotations × 7
//!   placements, point-to-plane ICP) is global in practice but not guaranteed, and the joint
//!   (code, pose) energy has local minima where a rigid motion compensates a wrong deformation:
//!   more restarts ([`CompletionOptions::restarts`](complete::CompletionOptions)) help. About
//!   2–4 s per completion at 800 vertices and a ~400-point part on this machine (debug-free
//!   test profile).
//! - The completion's gradient holds the nearest-neighbour correspondences fixed within a step;
//!   the energy is only piecewise smooth in the code, so the line search stops at a local
//!   minimum of the piecewise energy.
//! - Transfer is only as disentangled as the model. On the tiny procedural model of the tests
//!   (3 styles × 2 poses, ≈ 40 s of training) the swap lands about 3× closer to the ground
//!   truth than either input's reconstruction; a model trained without the disentanglement
//!   terms, or for fewer steps, can put pose into `z_int` and give a swap no better than A's
//!   reconstruction (seen while tuning that test).
//! - Decodings come out in the decoder's own frame (the losses compare distance matrices, which
//!   do not see rotations); [`output::aligned_for_viewing`] moves them onto a reference.
//! - Distortion measurement runs all-pairs heat geodesics on every decoding (`O(n²)` memory per
//!   shape): fine at a few thousand vertices, costly beyond.
#![deny(missing_docs)]

pub mod codes;
pub mod complete;
mod error;
pub mod geodesics;
pub mod interpolate;
mod model;
pub mod nearest;
pub mod output;
pub mod sample;
pub mod shapes;
pub mod transfer;

pub use error::AppError;
