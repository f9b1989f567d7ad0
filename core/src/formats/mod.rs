//! File formats: bytes or text in, core values out, and back. Serialization lives here, not in the types.

pub mod calibration_json;
pub mod imucal_json;
pub mod permalink;
pub mod plan_toml;
pub mod plateau_csv;
#[cfg(any(feature = "simulate", test))]
pub mod truth_json;
