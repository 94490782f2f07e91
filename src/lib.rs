//! # limp
//!
//! LIMP — *Learning Latent Shape Representations with Metric Preservation Priors*
//! (Cosmo et al., ECCV 2020) — in Rust. This facade re-exports the crates of the workspace so
//! that one dependency brings them all; each crate is also usable alone.
#![deny(missing_docs)]

pub use limp_mesh as mesh;
