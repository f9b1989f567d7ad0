//! Numbers written for people: the one set of formatters behind the CLI's text, the HTML report, the
//! certificate and the page's tables.
//!
//! Every function returns plain text with an ASCII minus and `e` exponents; [`html`] turns such a number
//! into the typographic form the HTML documents use (a real minus, `×10<sup>n</sup>`). Nothing here
//! writes `NaN` or `inf`: a value that is not finite is a dash.

/// What a value that is not finite is written as.
pub const MISSING: &str = "—";

/// Magnitudes written without a power of ten: 1e-4 up to (not including) 1e6.
fn plain_range(exponent: i32) -> bool {
    (-4..6).contains(&exponent)
}

fn exponent_of(value: f64) -> i32 {
    value.abs().log10().floor() as i32
}

/// `value` with `digits` significant digits, in plain notation for magnitudes 1e-4 to 1e6 and with an
/// `e` exponent otherwise.
pub fn significant(value: f64, digits: usize) -> String {
    if !value.is_finite() {
        return MISSING.to_string();
    }
    if value == 0.0 {
        return "0".to_string();
    }
    let digits = digits.max(1);
    let exponent = exponent_of(value);
    if plain_range(exponent) {
        let decimals = (digits as i32 - 1 - exponent).clamp(0, 15) as usize;
        format!("{value:.decimals$}")
    } else {
        format!("{value:.prec$e}", prec = digits - 1)
    }
}

/// An input the user gave or the plan derived (a set point, a radius, an input in g), at the
/// precision it is known to: at most six significant digits, trailing zeros dropped, so a computed
/// 10.120000000000001 reads 10.12.
pub fn input(value: f64) -> String {
    if !value.is_finite() {
        return MISSING.to_string();
    }
    if value == 0.0 {
        return "0".to_string();
    }
    let text = significant(value, 6);
    match text.split_once('e') {
        Some((mantissa, exponent)) => format!("{}e{exponent}", trim_zeros(mantissa)),
        None => trim_zeros(&text).to_string(),
    }
}

fn trim_zeros(text: &str) -> &str {
    if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.') } else { text }
}

/// The shortest decimal that reads back to the same `f64` (for values stored exactly, such as g),
/// with an exponent when very large or very small (so 1e308 is not 309 digits).
pub fn exact(value: f64) -> String {
    if !value.is_finite() {
        return MISSING.to_string();
    }
    if value == 0.0 || plain_range(exponent_of(value)) { format!("{value}") } else { format!("{value:e}") }
}

/// `value` with `decimals` decimals, right-aligned in `width`; with an exponent (same decimals) when
/// |value| ≥ 1e6, where a fixed layout would run over.
pub fn fixed(value: f64, width: usize, decimals: usize) -> String {
    if !value.is_finite() {
        format!("{MISSING:>width$}")
    } else if value.abs() >= 1e6 {
        format!("{value:>width$.decimals$e}")
    } else {
        format!("{value:>width$.decimals$}")
    }
}

/// A parameter and its standard uncertainty: the value with at least six significant digits and down
/// to the second significant digit of the uncertainty, the uncertainty with two. Without an
/// uncertainty, the value with six significant digits and a dash.
pub fn value_and_sigma(value: f64, sigma: Option<f64>) -> (String, String) {
    let Some(sigma) = sigma.filter(|s| s.is_finite() && *s > 0.0) else {
        return (significant(value, 6), MISSING.to_string());
    };
    if !value.is_finite() {
        return (MISSING.to_string(), significant(sigma, 2));
    }
    let sigma_exponent = exponent_of(sigma);
    let value_exponent = if value == 0.0 { sigma_exponent } else { exponent_of(value) };
    if !plain_range(value_exponent) {
        return (format!("{value:.5e}"), significant(sigma, 2));
    }
    if !(-12..6).contains(&sigma_exponent) {
        // An uncertainty beyond fifteen digits (a noise-free fit) or larger than any reading.
        return (significant(value, 6), significant(sigma, 2));
    }
    let sigma_decimals = (1 - sigma_exponent).clamp(0, 15) as usize;
    let decimals = (sigma_decimals as i32).max(5 - value_exponent).clamp(0, 15) as usize;
    (format!("{value:.decimals$}"), format!("{sigma:.sigma_decimals$}"))
}

/// A number written by this module in HTML: a real minus and `×10<sup>n</sup>` for the exponent.
pub fn html(number: &str) -> String {
    let minus = |text: &str| match text.strip_prefix('-') {
        Some(rest) => format!("−{rest}"),
        None => text.to_string(),
    };
    match number.split_once('e') {
        Some((mantissa, exponent)) => format!("{}×10<sup>{}</sup>", minus(mantissa), minus(exponent)),
        None => minus(number),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_and_exponents() {
        assert_eq!(significant(0.0220234, 4), "0.02202");
        assert_eq!(significant(0.02202, 6), "0.0220200");
        assert_eq!(significant(412.5, 5), "412.50");
        assert_eq!(significant(1234567.0, 3), "1.23e6");
        assert_eq!(significant(-2.5e-7, 3), "-2.50e-7");
        assert_eq!(significant(f64::NAN, 3), MISSING);
        assert_eq!(significant(f64::INFINITY, 3), MISSING);
    }

    #[test]
    fn inputs_read_as_typed() {
        assert_eq!(input(0.1 + 10.02), "10.12");
        assert_eq!(input(10.120000000000001), "10.12");
        assert_eq!(input(-29.64), "-29.64");
        assert_eq!(input(30.0), "30");
        assert_eq!(input(0.0), "0");
        assert_eq!(input(1.5e-7), "1.5e-7");
        assert_eq!(input(123456789.0), "1.23457e8");
    }

    #[test]
    fn exact_and_fixed() {
        for (value, text) in [(9.81, "9.81"), (1e308, "1e308"), (-2.5e-7, "-2.5e-7"), (0.0, "0")] {
            assert_eq!(exact(value), text);
        }
        assert_eq!(fixed(0.25, 8, 3), "   0.250");
        assert_eq!(fixed(-1.5e300, 8, 3), "-1.500e300");
        assert_eq!(fixed(f64::NAN, 4, 3), "   —");
    }

    #[test]
    fn values_with_their_uncertainty() {
        let pair = |a: &str, b: &str| (a.to_string(), b.to_string());
        assert_eq!(value_and_sigma(2.44773, Some(1.1e-5)), pair("2.447730", "0.000011"));
        assert_eq!(value_and_sigma(2.44773, None), pair("2.44773", MISSING));
        assert_eq!(value_and_sigma(-0.00032, Some(3.0e-6)), pair("-0.000320000", "0.0000030"));
        assert_eq!(value_and_sigma(5.7e-7, Some(4.2e-8)), pair("5.70000e-7", "4.2e-8"));
        assert_eq!(value_and_sigma(2.44773, Some(2.8e-16)), pair("2.44773", "2.8e-16"));
    }

    #[test]
    fn html_numbers() {
        assert_eq!(html("-2.50e-7"), "−2.50×10<sup>−7</sup>");
        assert_eq!(html("0.0220200"), "0.0220200");
        assert_eq!(html("-3"), "−3");
    }
}
