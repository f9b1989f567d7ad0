//! accelcal: calibration of tri-axial accelerometers on a centrifuge or in the gravity field.
//!
//! The crate holds the error model ([`model`]), test plans and rigs ([`plan`]), the plateau table that
//! every solver consumes ([`plateau`]), the solvers ([`solve`]), evaluation in the style of the paper's
//! Table 4 ([`evaluate`]), a seeded simulator ([`simulate`]), raw-log import and plateau detection
//! ([`raw`]), file formats ([`formats`]) and exporters ([`export`]).
//!
//! # Architecture Invariant
//!
//! The core does no IO, reads no clock and owns no global random state. Everything comes in as values
//! (bytes, numbers, plans) and leaves as values. It compiles for `wasm32-unknown-unknown` unchanged
//! and starts no thread (front ends parse ranges on theirs, merged by `raw::reader::OrderedRanges`).
//! No function panics on any input: bad data gives an [`Error`] that names the line and column, or
//! the parameter the data cannot determine. No NaN or infinity reaches an output value.
//!
//! Matrices are row-major, `[[f64; 3]; 3]`, with row = output axis and column = input axis.
#![cfg_attr(not(test), warn(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod calibration;
pub mod error;
pub mod evaluate;
pub mod export;
pub mod formats;
pub mod hash;
pub mod history;
pub mod limits;
pub mod model;
pub mod noise;
pub mod plan;
pub mod plateau;
pub mod raw;
pub mod recognise;
pub mod record;
pub mod session;
// The unit tests use the simulator whatever the features (its dependencies are dev-dependencies too).
#[cfg(any(feature = "simulate", test))]
pub mod simulate;
pub mod solve;
pub mod uncertainty;

pub use error::{Error, Result};
pub use model::SensorModel;
pub use plan::Plan;
pub use plateau::Plateau;

/// A vector in the sensor frame: x, y, z.
pub type Vec3 = [f64; 3];
/// A 3×3 matrix, row-major: `m[row][column]`, row = output axis, column = input axis.
pub type Mat3 = [[f64; 3]; 3];

/// Axis names in the order used everywhere.
pub const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];
