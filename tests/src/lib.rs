//! Shared helpers of the end-to-end checks.

pub mod gum;
pub mod monte_carlo;
pub mod paper;
