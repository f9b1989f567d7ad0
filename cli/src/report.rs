//! Calibration parameters as text, in the layout of the paper's Table 2: biases, scale factors,
//! cross-couplings (and second-order terms), each with its standard uncertainty and unit.

use crate::checks::number;
use accelcal::AXIS_NAMES;
use accelcal::solve::Calibration;
use std::fmt::Write;

/// Cross-coupling `k_ab` (effect of input a on output b) is `K[b][a]`; the paper's order.
const CROSS_COUPLINGS: [(usize, usize); 6] = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)];

/// The whole parameter report, then the fit diagnostics and the warnings.
pub fn describe(calibration: &Calibration, warnings: &[String]) -> String {
    let mut text = String::new();
    let unit = &calibration.output_unit;
    let model = &calibration.model;
    let uncertainty = calibration.uncertainty.as_ref();
    let _ = writeln!(
        text,
        "Calibration: method {}, {} model, plan {}, g = {} m/s²",
        calibration.method,
        calibration.model_kind().name(),
        calibration.plan.name,
        number(calibration.gravity_m_s2)
    );
    if !calibration.source.is_empty() {
        let _ = writeln!(text, "Data: {}", calibration.source);
    }
    let _ = writeln!(
        text,
        "Model: U = K·a + U0{} (a in g, U in {unit})",
        if model.second_order.is_some() { " + K2·a²" } else { "" }
    );
    if calibration.method == accelcal::solve::Method::Ellipsoid {
        let _ = writeln!(text, "Gauge: {}", accelcal::solve::free::GAUGE);
    }

    let _ = writeln!(text, "\nBiases ({unit})");
    for (axis, name) in AXIS_NAMES.iter().enumerate() {
        let sigma = uncertainty.map(|u| u.bias[axis]);
        let _ = writeln!(text, "  U0{name}  {}", value_with_sigma(model.bias[axis], sigma));
    }
    let _ = writeln!(text, "\nScale factors ({unit}/g)");
    for (axis, axis_name) in AXIS_NAMES.iter().enumerate() {
        let sigma = uncertainty.map(|u| u.matrix[axis][axis]);
        let name = format!("k_{0}{0}", axis_name);
        let _ = writeln!(text, "  {name}  {}", value_with_sigma(model.matrix[axis][axis], sigma));
    }
    let _ = writeln!(text, "\nCross-couplings ({unit}/g; k_ab: effect of input a on output b)");
    for (input, output) in CROSS_COUPLINGS {
        let sigma = uncertainty.map(|u| u.matrix[output][input]);
        let name = format!("k_{}{}", AXIS_NAMES[input], AXIS_NAMES[output]);
        let _ = writeln!(text, "  {name}  {}", value_with_sigma(model.matrix[output][input], sigma));
    }
    if let Some(k2) = model.second_order {
        let _ = writeln!(text, "\nSecond-order coefficients ({unit}/g²)");
        for (axis, axis_name) in AXIS_NAMES.iter().enumerate() {
            let sigma = uncertainty.and_then(|u| u.second_order).map(|s| s[axis]);
            let name = format!("K2{axis_name}");
            let _ = writeln!(text, "  {name}   {}", value_with_sigma(k2[axis], sigma));
        }
    }
    let fit = &calibration.fit;
    let _ = writeln!(text, "\nFit");
    let _ = writeln!(text, "  plateaus          {}", fit.plateaus);
    let _ = writeln!(text, "  residual RMS      {} {unit}", significant(fit.residual_rms, 4));
    match fit.chi2_dof {
        Some(chi2) => {
            let _ = writeln!(text, "  chi2/dof          {}", significant(chi2, 4));
        }
        None => {
            let _ = writeln!(
                text,
                "  chi2/dof          n/a (no plateau variances or no spare degrees of freedom)"
            );
        }
    }
    let _ = writeln!(text, "  condition number  {}", significant(fit.condition, 4));
    if !warnings.is_empty() {
        let _ = writeln!(text, "\nWarnings");
        for warning in warnings {
            let _ = writeln!(text, "  - {warning}");
        }
    }
    text
}

/// `value ± sigma`, with the value rounded to two significant digits of sigma; in scientific
/// notation when the value is very large or very small.
pub fn value_with_sigma(value: f64, sigma: Option<f64>) -> String {
    let magnitude = value.abs();
    let extreme = value != 0.0 && !(1e-4..1e6).contains(&magnitude);
    match sigma {
        Some(sigma) if sigma.is_finite() && sigma > 0.0 && extreme => {
            let digits = (magnitude.log10().floor() - sigma.log10().floor()) as i32 + 1;
            format!("{value:>+14.prec$e} ± {sigma:.2e}", prec = digits.clamp(1, 15) as usize)
        }
        Some(sigma) if sigma.is_finite() && sigma > 0.0 => {
            let decimals = (1 - sigma.log10().floor() as i32).clamp(0, 15) as usize;
            format!("{value:>+14.decimals$} ± {sigma:.2e}")
        }
        _ => format!("{:>14}", significant(value, 7)),
    }
}

/// `value` with `digits` significant digits, in plain or scientific notation as fits.
pub fn significant(value: f64, digits: usize) -> String {
    if value == 0.0 || !value.is_finite() {
        return format!("{value}");
    }
    let exponent = value.abs().log10().floor() as i32;
    if (-4..6).contains(&exponent) {
        let decimals = (digits as i32 - 1 - exponent).clamp(0, 15) as usize;
        format!("{value:.decimals$}")
    } else {
        format!("{value:.prec$e}", prec = digits.saturating_sub(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(significant(0.0220234, 4), "0.02202");
        assert_eq!(significant(1234567.0, 3), "1.23e6");
        assert_eq!(value_with_sigma(2.4477312, Some(0.0000123)), "     +2.447731 ± 1.23e-5");
        assert_eq!(value_with_sigma(0.02202, None).trim(), "0.02202000");
        assert_eq!(value_with_sigma(2.4477312e300, Some(1.23e295)).trim(), "+2.447731e300 ± 1.23e295");
        assert_eq!(value_with_sigma(-3.5e-9, Some(2.0e-12)).trim(), "-3.5000e-9 ± 2.00e-12");
    }
}
