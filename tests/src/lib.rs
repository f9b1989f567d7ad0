//! Shared helpers of the end-to-end checks.

// Loops over the three channels and axes read best with an index.
#![allow(clippy::needless_range_loop)]

pub mod allantools;
pub mod c_program;
pub mod coloured_noise;
pub mod corpus;
pub mod gum;
pub mod imucal;
pub mod monte_carlo;
pub mod oracle;
pub mod paper;
pub mod rig_sim;
pub mod thermal_sim;
