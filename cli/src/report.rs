//! Calibration parameters as text, in the layout of the paper's Table 2: biases, scale factors,
//! cross-couplings (and second-order terms), each with its standard uncertainty and unit. The rows,
//! their order, names and digits are the core's (`accelcal::export::parameters`), as in the HTML
//! report and the page.

use crate::checks::number;
use accelcal::export::format::significant;
use accelcal::export::parameters::{Group, parameter_rows};
use accelcal::solve::Calibration;
use std::fmt::Write;

/// The whole parameter report, then the fit diagnostics and the warnings.
pub fn describe(calibration: &Calibration, warnings: &[String]) -> String {
    let mut text = String::new();
    let unit = &calibration.output_unit;
    let model = &calibration.model;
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
    if let Some(gauge) = calibration.gauge() {
        let _ = writeln!(text, "Gauge: {gauge}");
    }

    let rows = parameter_rows(calibration);
    for (group, heading) in [
        (Group::Bias, format!("Biases ({unit})")),
        (Group::ScaleFactor, format!("Scale factors ({unit}/g)")),
        (Group::CrossCoupling, format!("Cross-couplings ({unit}/g; k_ab: effect of input a on output b)")),
        (Group::SecondOrder, format!("Second-order coefficients ({unit}/g²)")),
    ] {
        let group_rows: Vec<_> = rows.iter().filter(|r| r.group == group).collect();
        if group_rows.is_empty() {
            continue;
        }
        let _ = writeln!(text, "\n{heading}");
        for row in group_rows {
            let _ =
                writeln!(text, "  {:<5} {}", row.name, value_with_sigma(&row.value_text, &row.sigma_text));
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

/// A value and its uncertainty as the core writes them, aligned: a sign on every value, the
/// uncertainty after "±" when there is one.
fn value_with_sigma(value: &str, sigma: &str) -> String {
    let signed = if value.starts_with('-') { value.to_string() } else { format!("+{value}") };
    if sigma == accelcal::export::format::MISSING {
        format!("{signed:>14}")
    } else {
        format!("{signed:>14} ± {sigma}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_in_the_papers_order_with_the_cores_digits() {
        let mut calibration = accelcal::formats::calibration_json::read_calibration_json(
            &accelcal::formats::calibration_json::write_calibration_json(&example()),
        )
        .unwrap();
        calibration.warnings.clear();
        let text = describe(&calibration, &[]);
        let names: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("  ").and_then(|l| l.split_whitespace().next()))
            .filter(|n| n.starts_with("U0") || n.starts_with("k"))
            .collect();
        assert_eq!(
            names,
            ["U0x", "U0y", "U0z", "k_xx", "k_yy", "k_zz", "k_yx", "k_zx", "k_xy", "k_zy", "k_xz", "k_yz"]
        );
        let k_yx = text.lines().find(|l| l.starts_with("  k_yx")).unwrap();
        assert!(k_yx.contains("-0.00032000") && k_yx.contains(" ± "), "{text}");
        assert_eq!(value_with_sigma("2.447730", "0.000011"), "     +2.447730 ± 0.000011");
    }

    /// The paper's Table 2 sensor fitted by least squares on its own noise-free plateaus.
    fn example() -> Calibration {
        let plan = accelcal::plan::centrifuge12();
        let model = accelcal::simulate::plateaus::table2_model();
        let plateaus = accelcal::simulate::plateaus::plateaus_from_model(
            &plan,
            &model,
            accelcal::simulate::plateaus::Physics::PerElement,
        );
        let options = accelcal::solve::SolveOptions {
            model: accelcal::solve::ModelChoice::Fixed(accelcal::solve::ModelKind::Linear),
            ..Default::default()
        };
        accelcal::solve::calibrate(&plan, &plateaus, &options).unwrap().calibration
    }
}
