//! imucal's closed form for six static positions (Ferraris et al. 1995, as implemented by imucal's
//! `FerrarisCalibration`).
//!
//! The positions are found by label: `x_p` (+X up, the x channel reads +1 g), `x_a` (−X up), and the
//! same for y and z, as in the `tumble6` preset. With `U_i(l)` the mean of channel `i` in position `l`:
//!
//! ```text
//! bias_i = (U_i(i_p) + U_i(i_a)) / 2
//! K_ij   = (U_i(j_p) − U_i(j_a)) / 2        (output per g)
//! ```
//!
//! imucal states the matrix per m/s², `K_a·R_a = (U_p − U_a)/(2g)`; here the input unit is 1 g of the
//! plan's gravity, so the matrix is imucal's `K_a·R_a·g` and does not itself depend on `g`.
//! Several plateaus in one position are averaged. Only static (0 g) plateaus are used.

use crate::solve::closed_form::{self, ClosedForm};
use crate::solve::support;
use crate::solve::{Method, ModelChoice, ModelKind, Solution, SolveOptions};
use crate::{Error, Plan, Plateau, Result, SensorModel};

/// The six labels, in the order +X, −X, +Y, −Y, +Z, −Z up.
pub const LABELS: [&str; 6] = ["x_p", "x_a", "y_p", "y_a", "z_p", "z_a"];

pub fn solve(plan: &Plan, plateaus: &[Plateau], options: &SolveOptions) -> Result<Solution> {
    plan.validate()?;
    if options.model == ModelChoice::Fixed(ModelKind::Quadratic) {
        return Err(Error::invalid(
            "model",
            "the ferraris closed form is linear only; use the lsq method for a quadratic model",
        ));
    }
    let missing_labels: Vec<&str> =
        LABELS.iter().copied().filter(|label| !plan.positions.iter().any(|p| p.label == *label)).collect();
    if !missing_labels.is_empty() {
        return Err(Error::invalid(
            "plan",
            format!(
                "the ferraris method needs positions labelled {}; {} has no {}",
                LABELS.join(", "),
                plan.name,
                missing_labels.join(", ")
            ),
        ));
    }
    support::validate_plateaus(plan, plateaus)?;
    let support::Screened { used: screened, excluded, warnings } = support::screen(plan, plateaus, options)?;

    // Mean per label, and how the parameters depend on each plateau mean (lsq's order:
    // U0x, k_xx, k_yx, k_zx, U0y, ...).
    let mut means = [[0.0; 3]; 6];
    let mut jacobian = vec![vec![0.0; 3 * plateaus.len()]; 12];
    let mut used = Vec::new();
    let mut empty = Vec::new();
    for (slot, label) in LABELS.iter().enumerate() {
        let members: Vec<usize> = screened
            .iter()
            .copied()
            .filter(|&i| plan.positions[plateaus[i].position].label == *label && plateaus[i].set_g == 0.0)
            .collect();
        if members.is_empty() {
            empty.push(*label);
            continue;
        }
        let n = members.len() as f64;
        let (axis_up, positive) = (slot / 2, slot % 2 == 0);
        let sign = if positive { 1.0 } else { -1.0 };
        for &i in &members {
            for (mean, value) in means[slot].iter_mut().zip(plateaus[i].mean) {
                *mean += value / n;
            }
            for channel in 0..3 {
                // K[channel][axis_up] = (U_channel(axis_up p) − U_channel(axis_up a)) / 2.
                jacobian[4 * channel + 1 + axis_up][3 * i + channel] += sign / (2.0 * n);
            }
            // bias[axis_up] = (U_axis_up(p) + U_axis_up(a)) / 2.
            jacobian[4 * axis_up][3 * i + axis_up] += 1.0 / (2.0 * n);
        }
        used.extend(members);
    }
    if !empty.is_empty() {
        return Err(Error::invalid(
            "plateaus",
            format!(
                "the ferraris method needs a static plateau in each of {}; none for {}",
                LABELS.join(", "),
                empty.join(", ")
            ),
        ));
    }
    used.sort_unstable();

    let mut model = SensorModel::linear([0.0; 3], [[0.0; 3]; 3]);
    for i in 0..3 {
        model.bias[i] = (means[2 * i][i] + means[2 * i + 1][i]) / 2.0;
        for j in 0..3 {
            model.matrix[i][j] = (means[2 * j][i] - means[2 * j + 1][i]) / 2.0;
        }
    }
    let covariance = support::propagate(&jacobian, plateaus);
    closed_form::closed_form_solution(
        ClosedForm { method: Method::Ferraris, model, plan, plateaus, used, excluded, warnings, covariance },
        options,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};
    use crate::simulate::plateaus::{
        Physics, PlateauNoise, noisy_plateaus_from_model, plateaus_from_model, table3_model,
    };

    #[test]
    fn exact_on_noise_free_tumble() {
        let plan = tumble6();
        let truth = table3_model();
        let plateaus = plateaus_from_model(&plan, &truth, Physics::PerElement);
        let solution = solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
        for i in 0..3 {
            assert!((solution.calibration.model.bias[i] - truth.bias[i]).abs() < 1e-15);
            for j in 0..3 {
                assert!((solution.calibration.model.matrix[i][j] - truth.matrix[i][j]).abs() < 1e-15);
            }
        }
        assert!(solution.calibration.uncertainty.is_none());
        assert!(solution.calibration.fit.residual_rms < 1e-15);
    }

    #[test]
    fn uncertainty_from_plateau_variances() {
        let plan = tumble6();
        let noise = PlateauNoise { std: [1e-3; 3], count: 100, seed: 9 };
        let plateaus =
            noisy_plateaus_from_model(&plan, &table3_model(), Physics::PerElement, &noise).unwrap();
        let solution = solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
        let u = solution.calibration.uncertainty.unwrap();
        // Each estimate is half a sum of two means of σ/√100: σ_est ≈ 1e-3/10/√2.
        assert!((u.bias[0] / 7.07e-5 - 1.0).abs() < 0.3, "{}", u.bias[0]);
        assert!((u.matrix[1][2] / 7.07e-5 - 1.0).abs() < 0.3, "{}", u.matrix[1][2]);
        // bias_x and k_xx share the x_p and x_a plateaus: cov = (v(x_p) − v(x_a))/4, small.
        let covariance = solution.covariance.unwrap();
        assert!(covariance[0][1].abs() < 0.5 * covariance[0][0]);
        assert_eq!(covariance[0][2], 0.0);
        assert_eq!(solution.parameter_names[1], "k_xx");
    }

    #[test]
    fn names_missing_labels_and_plateaus() {
        let message = solve(&centrifuge12(), &[], &SolveOptions::default()).unwrap_err().to_string();
        assert!(message.contains("x_p, x_a, y_p, y_a, z_p, z_a"), "{message}");
        let plan = tumble6();
        let plateaus: Vec<Plateau> = plateaus_from_model(&plan, &table3_model(), Physics::PerElement)
            .into_iter()
            .filter(|p| p.position != 1 && p.position != 4)
            .collect();
        let message = solve(&plan, &plateaus, &SolveOptions::default()).unwrap_err().to_string();
        assert!(message.ends_with("none for x_a, z_p"), "{message}");
    }
}
