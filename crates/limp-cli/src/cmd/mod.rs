//! The subcommands of `limp`, one module each.

pub mod apps_common;
pub mod checks;
pub mod complete;
pub mod decimate;
pub mod decode;
pub mod encode;
pub mod eval;
pub mod geodesics;
pub mod interpolate;
pub mod prepare;
pub mod sample;
pub mod train;
pub mod transfer;
