//! Checks of numeric flags at the edge, and numbers written for people.
//!
//! A value clap could not parse as a number is a usage error (exit 2). A number outside its flag's
//! domain is bad input (exit 1): the message names the flag as typed and the allowed range.
//! Core errors about option values name the core's parameter; [`with_flags`] renames it to the flag.

use crate::failure::{CliResult, Failure};

/// `value` must be finite and > 0.
pub fn positive(flag: &str, value: f64, unit: &str) -> CliResult {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(out_of_range(flag, &format!("> 0{}", spaced(unit)), value))
    }
}

/// `value` must be finite and ≥ 0.
pub fn non_negative(flag: &str, value: f64, unit: &str) -> CliResult {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(out_of_range(flag, &format!("≥ 0{}", spaced(unit)), value))
    }
}

/// Each of `values` that is given must pass `check`.
pub fn each_given(values: &[(&str, Option<f64>)], check: impl Fn(&str, f64) -> CliResult) -> CliResult {
    for (flag, value) in values {
        if let Some(value) = value {
            check(flag, *value)?;
        }
    }
    Ok(())
}

fn spaced(unit: &str) -> String {
    if unit.is_empty() { String::new() } else { format!(" {unit}") }
}

fn out_of_range(flag: &str, range: &str, value: f64) -> Failure {
    Failure::input(format!("invalid {flag}: must be {range}, got {}", number(value)))
}

/// A core error whose parameter is one of `names` (core name → flag) is reported under the flag;
/// any other error keeps its text. `context` prefixes the message.
pub fn with_flags(error: accelcal::Error, names: &[(&str, &str)], context: &str) -> Failure {
    if let accelcal::Error::InvalidParameter { parameter, message } = &error
        && let Some((_, flag)) = names.iter().find(|(name, _)| name == parameter)
    {
        return Failure::input(format!("invalid {flag}: {message}"));
    }
    Failure::input(format!("{context}{error}"))
}

/// Numbers for people are written by the core's formatters, as in the HTML report and the page:
/// `number` the shortest form that reads back the same (with an exponent when very large or small),
/// `fixed` a fixed number of decimals in a column.
pub use accelcal::export::format::{exact as number, fixed};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_stay_short() {
        for (value, text) in [
            (9.81, "9.81"),
            (1e308, "1e308"),
            (-2.5e-7, "-2.5e-7"),
            (123456.5, "123456.5"),
            (1234567.0, "1.234567e6"),
            (0.0, "0"),
        ] {
            assert_eq!(number(value), text);
        }
        assert_eq!(fixed(0.25, 8, 3), "   0.250");
        assert_eq!(fixed(-1.5e300, 8, 3), "-1.500e300");
    }

    #[test]
    fn ranges_are_named() {
        let message = |r: CliResult| r.err().map(|f| f.message).unwrap_or_default();
        assert_eq!(message(positive("--rate", -5.0, "Hz")), "invalid --rate: must be > 0 Hz, got -5");
        assert_eq!(message(non_negative("--settle", -1.0, "s")), "invalid --settle: must be ≥ 0 s, got -1");
        assert!(positive("--noise", f64::NAN, "").is_err());
    }
}
