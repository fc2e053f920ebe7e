//! The park shuttle's lateral control and the `vpt` command.
//!
//! For now this crate holds the `vpt rules` commands over the fuzzy engine; the controller
//! plugins, the incremental PID of the paper's eqs 3-6..3-11 and the CAN output follow.

#![deny(missing_docs)]
#![cfg_attr(not(test), warn(clippy::unwrap_used, clippy::expect_used))]

pub mod can;
pub mod cli;
pub mod error;
pub mod plot;

pub use error::{Error, Result};
