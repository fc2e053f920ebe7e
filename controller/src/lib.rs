//! The park shuttle's lateral control and the `vpt` command.
//!
//! The lateral controllers as plugins ([`plugins`]: the paper's fuzzy-PID, a crisp PID, pure
//! pursuit, Stanley), the incremental PID of the paper's eqs 3-6..3-11 ([`pid`]), the steering
//! limits ([`steering`]), the safety supervisor that has the last word on every frame
//! ([`supervisor`]), CAN frames and sinks ([`can`]) and the `vpt` command ([`cli`]).

#![deny(missing_docs)]
#![cfg_attr(not(test), warn(clippy::unwrap_used, clippy::expect_used))]

pub mod camera;
pub mod can;
pub mod cli;
pub mod error;
pub mod outputs;
pub mod pid;
pub mod plot;
pub mod plugins;
pub mod record;
#[cfg(feature = "sim")]
pub mod robustness;
pub mod run;
pub mod shard;
pub mod sidecar;
#[cfg(feature = "sim")]
pub mod sim;
pub mod steering;
pub mod supervisor;
#[cfg(feature = "sim")]
pub mod tune;

pub use error::{Error, Result};
