//! Shared helpers of the end-to-end checks.

pub mod monte_carlo;
pub mod oracle;
pub mod paper;
pub mod rig_sim;
