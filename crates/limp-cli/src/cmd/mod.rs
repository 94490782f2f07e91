//! The subcommands of `limp`, one module each.

pub mod decimate;
pub mod geodesics;
