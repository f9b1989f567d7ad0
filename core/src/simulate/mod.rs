//! A seeded virtual sensor run through a plan into a raw time series.
//!
//! [`plateaus`] makes plateau tables straight from a model (for the solver checks); the rest of this
//! module makes raw logs with ramps, handling and noise.

pub mod plateaus;
