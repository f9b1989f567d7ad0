//! Physical bounds of the options every front end passes, checked once here.
//!
//! Each bound is wide enough for any real rig and logger, and narrow enough that no value inside it
//! makes a time, a duration or a threshold infinite or NaN downstream. A value outside is an
//! [`Error::InvalidParameter`] naming the parameter.

use crate::{Error, Result};

/// Sample rates (Hz): 1 mHz to 1 GHz. With at most 2⁶⁴ samples, `i / rate` stays below 2·10²² s.
pub const RATE_HZ: (f64, f64) = (1e-3, 1e9);
/// Gravity (m/s²) that 1 g of input means: from a small moon to well above any planet's surface.
pub const GRAVITY_M_S2: (f64, f64) = (0.1, 100.0);
/// Durations (s) of plateaus and trims: up to about 115 days.
pub const DURATION_S: (f64, f64) = (0.0, 1e7);
/// Noise levels in the output unit: squares and products with the thresholds stay finite.
pub const NOISE: (f64, f64) = (1e-150, 1e150);
/// Multipliers of σ (band, mean test, noise ratio).
pub const SIGMA_FACTOR: (f64, f64) = (1e-3, 1e6);

/// Sensor temperatures (°C): from above absolute zero to well past any accelerometer's rating.
pub const TEMPERATURE_C: (f64, f64) = (-273.15, 1000.0);

/// `value` in `low < value ≤ high` (finite).
pub fn check_above(parameter: &str, value: f64, (low, high): (f64, f64), unit: &str) -> Result<()> {
    if value.is_finite() && value > low && value <= high {
        Ok(())
    } else {
        Err(Error::invalid(
            parameter,
            format!("must be in ({}, {}]{}, got {}", short(low), short(high), spaced(unit), short(value)),
        ))
    }
}

/// `value` in `low ≤ value ≤ high` (finite).
pub fn check_within(parameter: &str, value: f64, (low, high): (f64, f64), unit: &str) -> Result<()> {
    if value.is_finite() && value >= low && value <= high {
        Ok(())
    } else {
        Err(Error::invalid(
            parameter,
            format!("must be in [{}, {}]{}, got {}", short(low), short(high), spaced(unit), short(value)),
        ))
    }
}

/// A sample rate within [`RATE_HZ`].
pub fn check_rate(parameter: &str, rate_hz: f64) -> Result<()> {
    check_within(parameter, rate_hz, RATE_HZ, "Hz")
}

/// A gravity within [`GRAVITY_M_S2`].
pub fn check_gravity(parameter: &str, gravity_m_s2: f64) -> Result<()> {
    check_within(parameter, gravity_m_s2, GRAVITY_M_S2, "m/s²")
}

/// A temperature within [`TEMPERATURE_C`].
pub fn check_temperature(parameter: &str, temperature_c: f64) -> Result<()> {
    check_above(parameter, temperature_c, TEMPERATURE_C, "°C")
}

/// A number as written in messages: plain, or in scientific notation when very large or small (so
/// 1e300 is not written with 301 digits).
fn short(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 || !value.is_finite() || (1e-4..1e16).contains(&magnitude) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

fn spaced(unit: &str) -> String {
    if unit.is_empty() { String::new() } else { format!(" {unit}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_refuse_what_would_overflow() {
        // The fuzzer's rate: 1/rate is about 4.5e307 s per sample, so times overflow at once.
        assert!(check_rate("rate", f64::MIN_POSITIVE).is_err());
        assert!(check_rate("rate", 1e-3).is_ok());
        assert!(check_rate("rate", f64::INFINITY).is_err());
        assert!(check_rate("rate", f64::NAN).is_err());
        assert!(check_gravity("gravity", 9.80665).is_ok());
        assert!(check_gravity("gravity", -9.81).is_err());
        assert!(check_gravity("gravity", 1e-300).is_err());
        let message = check_gravity("gravity", 0.0).unwrap_err().to_string();
        assert!(message.contains("gravity") && message.contains("[0.1, 100]"), "{message}");
        assert!(check_above("band k", 0.0, SIGMA_FACTOR, "").is_err());
        let message = check_above("noise", 1e300, NOISE, "").unwrap_err().to_string();
        assert!(message.contains("must be in (1e-150, 1e150], got 1e300"), "{message}");
    }
}
