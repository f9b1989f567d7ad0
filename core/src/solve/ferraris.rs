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

use crate::solve::support::{self, ClosedForm};
use crate::solve::{Method, ModelKind, Solution, SolveOptions, Uncertainty};
use crate::{Error, Plan, Plateau, Result, SensorModel, Vec3};

/// The six labels, in the order +X, −X, +Y, −Y, +Z, −Z up.
pub const LABELS: [&str; 6] = ["x_p", "x_a", "y_p", "y_a", "z_p", "z_a"];

pub fn solve(plan: &Plan, plateaus: &[Plateau], options: &SolveOptions) -> Result<Solution> {
    plan.validate()?;
    if options.model == ModelKind::Quadratic {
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
    let (screened, saturated, warnings) = support::screen_saturated(plan, plateaus, options);

    // Mean (and variance of the mean, when every plateau has one) per label.
    let mut means = [[0.0; 3]; 6];
    let mut variances: Option<[Vec3; 6]> = Some([[0.0; 3]; 6]);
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
        for &i in &members {
            let plateau = &plateaus[i];
            for (mean, value) in means[slot].iter_mut().zip(plateau.mean) {
                *mean += value / n;
            }
            match (plateau.variance_of_mean(), variances.as_mut()) {
                (Some(v), Some(all)) => {
                    for axis in 0..3 {
                        all[slot][axis] += v[axis] / (n * n);
                    }
                }
                _ => variances = None,
            }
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
    let mut uncertainty = Uncertainty { bias: [0.0; 3], matrix: [[0.0; 3]; 3], second_order: None };
    for i in 0..3 {
        let (p, a) = (2 * i, 2 * i + 1);
        model.bias[i] = (means[p][i] + means[a][i]) / 2.0;
        for j in 0..3 {
            model.matrix[i][j] = (means[2 * j][i] - means[2 * j + 1][i]) / 2.0;
        }
        if let Some(v) = &variances {
            uncertainty.bias[i] = ((v[p][i] + v[a][i]) / 4.0).sqrt();
            for j in 0..3 {
                uncertainty.matrix[i][j] = ((v[2 * j][i] + v[2 * j + 1][i]) / 4.0).sqrt();
            }
        }
    }
    support::closed_form_solution(
        ClosedForm {
            method: Method::Ferraris,
            model,
            plan,
            plateaus,
            used,
            saturated,
            warnings,
            uncertainty: variances.map(|_| uncertainty),
        },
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
