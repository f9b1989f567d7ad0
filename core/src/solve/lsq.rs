//! Joint weighted least squares over every plateau and all three channels (the default method).
//!
//! Channel `i` of a plateau gives one equation in the four unknowns of output row `i`:
//!
//! ```text
//! U_i = U0_i + K_i0·a_x + K_i1·a_y + K_i2·a_z (+ K2_i·a_i²)
//! ```
//!
//! where `a` is the specific force at element `i`'s own location ([`Plan::element_inputs`]), so the
//! fit needs none of the paper's simplification. The rows of different channels share no unknowns and
//! their noise is independent, so the joint problem splits exactly into three fits, one per channel;
//! the covariance is block diagonal.
//!
//! # Parameter order
//!
//! [`Solution::parameter_names`] lists the unknowns channel by channel, in the paper's naming
//! (`k_ij` = effect of input axis `i` on output axis `j`):
//!
//! `U0x, k_xx, k_yx, k_zx, [k2_x,] U0y, k_xy, k_yy, k_zy, [k2_y,] U0z, k_xz, k_yz, k_zz, [k2_z]`.
//!
//! # Weights and uncertainties
//!
//! When every plateau carries a standard deviation and a sample count, each equation is weighted by
//! `1/var_of_mean = n/s²`, the covariance is `(AᵀWA)⁻¹` and χ²/dof tells whether the scatter agrees
//! with those variances. Without them the weights are one and the covariance is scaled by the
//! residual variance of its channel.
//!
//! A weighted fit whose χ² lies above the 99.9% quantile of its degrees of freedom (Wilson–Hilferty
//! approximation) does not fit its data, e.g. a linear model of a sensor with second-order terms.
//! The test is made per channel (the channels share no parameters). A failing channel gets a warning
//! and its covariance is multiplied by its χ²/dof (its uncertainties by the Birge ratio √(χ²/dof)), so
//! that they cover the misfit. A fit that agrees with its variances trips one of the three tests
//! about three times in a thousand runs. The closed forms ([`crate::solve::paper`],
//! [`crate::solve::ferraris`]) take the same test from the linear least-squares fit of their
//! plateaus.
//!
//! The solve uses the SVD of the weighted design with its columns scaled to unit length; its
//! condition number is reported. A design of lower rank is refused with [`Error::Undetermined`]
//! naming the parameters that lie in its null space.
//!
//! # Robustness
//!
//! Saturated plateaus (see [`SolveOptions::rails`]) are left out with a warning. A plateau whose
//! studentized residual `e/(s·√(1−h))` exceeds [`SolveOptions::outlier_threshold`] on any channel is
//! flagged, where `e` is the weighted residual, `h` the leverage and `s` the scatter of the other
//! rows (external studentization; with known weights `s` is at least 1, so a fit that agrees with its
//! variances is judged by them). The fit is repeated without the worst one until none is left (at
//! most a quarter of the plateaus, and at most 32), and the repeated fit is returned in
//! [`Solution::refit_without`].
//! The main result keeps every usable plateau. With 48 plateaus × 3 channels of pure white noise a
//! threshold of 4 flags about one run in a hundred.

use crate::solve::support::{self, describe};
use crate::solve::{
    Calibration, FitSummary, Method, ModelKind, PlateauResidual, Refit, Solution, SolveOptions, Uncertainty,
};
use crate::{AXIS_NAMES, Error, Plan, Plateau, Result, SensorModel};
use nalgebra::{DMatrix, DVector};

/// Singular values below this fraction of the largest mark a rank-deficient design.
const RANK_TOLERANCE: f64 = 1e-10;
/// Null-space components above this name a parameter as undetermined.
const NULL_COMPONENT: f64 = 1e-6;
/// At most this many plateaus (and at most a quarter of them) are left out as outliers.
const MAX_OUTLIER_REMOVALS: usize = 32;

/// Names of the unknowns of output row `channel`.
pub fn channel_parameter_names(channel: usize, model: ModelKind) -> Vec<String> {
    let c = AXIS_NAMES[channel];
    let mut names = vec![format!("U0{c}"), format!("k_x{c}"), format!("k_y{c}"), format!("k_z{c}")];
    if model == ModelKind::Quadratic {
        names.push(format!("k2_{c}"));
    }
    names
}

/// All parameter names in covariance order (see the module documentation).
pub fn parameter_names(model: ModelKind) -> Vec<String> {
    (0..3).flat_map(|c| channel_parameter_names(c, model)).collect()
}

pub fn solve(plan: &Plan, plateaus: &[Plateau], options: &SolveOptions) -> Result<Solution> {
    plan.validate()?;
    support::validate_plateaus(plan, plateaus)?;
    let (used, saturated, saturation_warnings) = support::screen_saturated(plan, plateaus, options)?;
    let first = fit(plan, plateaus, &used, options)?;
    let mut solution = first.solution;
    solution.saturated = saturated;
    let mut warnings = saturation_warnings;
    warnings.append(&mut solution.warnings);
    solution.warnings = warnings;

    let Some(threshold) = options.outlier_threshold.filter(|t| t.is_finite() && *t > 0.0) else {
        return Ok(solution);
    };
    let max_removals = (used.len() / 4).min(MAX_OUTLIER_REMOVALS);
    let mut current_used = used;
    let mut worst = first.worst;
    let mut excluded = Vec::new();
    let mut studentized = Vec::new();
    let mut refit: Option<Solution> = None;
    while let Some((index, value)) = worst.filter(|&(_, t)| t > threshold) {
        if excluded.len() >= max_removals {
            solution.warnings.push(format!(
                "{} and maybe more still look like outliers; stopped after leaving out {} plateaus",
                describe(plan, index, &plateaus[index]),
                excluded.len()
            ));
            break;
        }
        let trial: Vec<usize> = current_used.iter().copied().filter(|&i| i != index).collect();
        match fit(plan, plateaus, &trial, options) {
            Ok(next) => {
                solution.warnings.push(format!(
                    "{} is an outlier (studentized residual {value:.1} > {threshold}); the fit was \
                     repeated without it",
                    describe(plan, index, &plateaus[index])
                ));
                excluded.push(index);
                studentized.push(value);
                current_used = trial;
                worst = next.worst;
                refit = Some(next.solution);
            }
            Err(error) => {
                solution.warnings.push(format!(
                    "{} looks like an outlier (studentized residual {value:.1} > {threshold}) but the \
                     fit cannot do without it: {error}",
                    describe(plan, index, &plateaus[index])
                ));
                break;
            }
        }
    }
    if let Some(mut refit_solution) = refit {
        refit_solution.saturated = solution.saturated.clone();
        solution.warnings.push(format!(
            "the fit without the {} outlier plateau{} has residual RMS {:.3e} (with them {:.3e}); both \
             results are reported",
            excluded.len(),
            if excluded.len() == 1 { "" } else { "s" },
            refit_solution.calibration.fit.residual_rms,
            solution.calibration.fit.residual_rms
        ));
        solution.refit_without = Some(Box::new(Refit { excluded, studentized, solution: refit_solution }));
    }
    Ok(solution)
}

/// χ² and degrees of freedom of one weighted fit (`None` when the plateaus carry no variances).
pub(crate) fn fit_chi2(
    plan: &Plan,
    plateaus: &[Plateau],
    used: &[usize],
    options: &SolveOptions,
) -> Result<Option<support::ChannelChi2>> {
    Ok(fit(plan, plateaus, used, options)?.chi2)
}

/// One fit and the worst studentized residual (plateau index, value) when it can be judged.
struct Fit {
    solution: Solution,
    worst: Option<(usize, f64)>,
    /// χ² and degrees of freedom per channel when the fit is weighted.
    chi2: Option<support::ChannelChi2>,
}

struct ChannelFit {
    parameters: Vec<f64>,
    /// `(AᵀWA)⁻¹`, already scaled by the residual variance when the weights are unknown.
    covariance: Option<DMatrix<f64>>,
    chi2: f64,
    dof: usize,
    condition: f64,
    /// Externally studentized residual per row, when it can be computed.
    studentized: Vec<Option<f64>>,
}

fn fit(plan: &Plan, plateaus: &[Plateau], used: &[usize], options: &SolveOptions) -> Result<Fit> {
    let kind = options.model;
    // Variances so small that their inverse overflows count as unknown.
    let usable = |p: &Plateau| {
        p.variance_of_mean().filter(|v| v.iter().all(|x| x.is_normal() && x.recip().is_finite()))
    };
    let variances: Option<Vec<[f64; 3]>> = used.iter().map(|&i| plateaus.get(i).and_then(usable)).collect();
    let mut warnings = Vec::new();
    let some_have_variances = used.iter().any(|&i| usable(&plateaus[i]).is_some());
    if variances.is_none() && some_have_variances {
        warnings.push(
            "some plateaus lack a standard deviation or count: all are weighted equally and the \
             uncertainties come from the scatter of the residuals"
                .to_string(),
        );
    }
    let mut inputs = Vec::with_capacity(used.len());
    for &index in used {
        let plateau = &plateaus[index];
        inputs.push(plan.plateau_inputs(plateau));
    }

    let mut channels = Vec::with_capacity(3);
    let mut undetermined = Vec::new();
    let mut reasons = Vec::new();
    for channel in 0..3 {
        let width = if kind == ModelKind::Quadratic { 5 } else { 4 };
        let rows = used.len().max(width);
        // Rows beyond the plateaus stay zero: they change nothing but give the SVD a full V.
        let mut design = DMatrix::<f64>::zeros(rows, width);
        let mut target = DVector::<f64>::zeros(rows);
        let mut weights = vec![0.0; used.len()];
        for (row, (&index, input)) in used.iter().zip(&inputs).enumerate() {
            let a = input[channel];
            let weight = match &variances {
                Some(v) => 1.0 / v[row][channel],
                None => 1.0,
            };
            weights[row] = weight;
            let root = weight.sqrt();
            design[(row, 0)] = root;
            design[(row, 1)] = root * a[0];
            design[(row, 2)] = root * a[1];
            design[(row, 3)] = root * a[2];
            if width == 5 {
                design[(row, 4)] = root * a[channel] * a[channel];
            }
            target[row] = root * plateaus[index].mean[channel];
        }
        if !design.iter().chain(target.iter()).all(|v| v.is_finite()) {
            return Err(Error::data(format!(
                "the least-squares problem of channel {} overflows (values too large)",
                AXIS_NAMES[channel]
            )));
        }
        match fit_channel(design, target, used.len(), variances.is_some()) {
            Ok(result) => channels.push(result),
            Err(ChannelFailure::NotConverged) => {
                return Err(Error::data(format!(
                    "the least-squares solve of channel {} did not converge",
                    AXIS_NAMES[channel]
                )));
            }
            Err(ChannelFailure::Undetermined(null_columns)) => {
                let names = channel_parameter_names(channel, kind);
                for column in null_columns {
                    if let Some(name) = names.get(column) {
                        undetermined.push(name.clone());
                    }
                }
                reasons.push(AXIS_NAMES[channel]);
            }
        }
    }
    if !undetermined.is_empty() {
        let mut positions: Vec<&str> = Vec::new();
        for &i in used {
            let label = plan.positions[plateaus[i].position].label.as_str();
            if !positions.contains(&label) {
                positions.push(label);
            }
        }
        return Err(Error::Undetermined {
            parameters: undetermined,
            reason: format!(
                "the inputs of the {} plateaus used ({} {}) do not vary independently enough to \
                 separate them (channel{} {}); add positions or set points",
                used.len(),
                if positions.len() == 1 { "position" } else { "positions" },
                positions.join(", "),
                if reasons.len() == 1 { "" } else { "s" },
                reasons.join(", ")
            ),
        });
    }

    let width = channels.first().map(|c| c.parameters.len()).unwrap_or(4);
    let mut model = SensorModel::linear([0.0; 3], [[0.0; 3]; 3]);
    let mut second_order = [0.0; 3];
    let total = 3 * width;
    let mut covariance = vec![vec![0.0; total]; total];
    let mut have_covariance = true;
    let mut chi2 = 0.0;
    let mut dof = 0;
    let mut condition: f64 = 1.0;
    for (channel, result) in channels.iter().enumerate() {
        model.bias[channel] = result.parameters[0];
        model.matrix[channel] = [result.parameters[1], result.parameters[2], result.parameters[3]];
        if width == 5 {
            second_order[channel] = result.parameters[4];
        }
        match &result.covariance {
            Some(block) => {
                for r in 0..width {
                    for c in 0..width {
                        covariance[channel * width + r][channel * width + c] = block[(r, c)];
                    }
                }
            }
            None => have_covariance = false,
        }
        chi2 += result.chi2;
        dof += result.dof;
        condition = condition.max(result.condition);
    }
    if width == 5 {
        model.second_order = Some(second_order);
    }
    let finite = model.bias.iter().chain(model.matrix.iter().flatten()).chain(second_order.iter());
    if !finite.clone().all(|v| v.is_finite()) || !covariance.iter().flatten().all(|v| v.is_finite()) {
        return Err(Error::data("the least-squares solution is not finite (the data overflow)"));
    }
    let weighted = variances.is_some();
    if !have_covariance {
        warnings.push(
            "no spare degrees of freedom and no plateau variances: the uncertainties are unknown".to_string(),
        );
    }
    let mut uncertainty = have_covariance.then(|| {
        let sd = |i: usize| covariance[i][i].max(0.0).sqrt();
        let mut u = Uncertainty { bias: [0.0; 3], matrix: [[0.0; 3]; 3], second_order: None };
        let mut k2 = [0.0; 3];
        for (channel, k2) in k2.iter_mut().enumerate() {
            let base = channel * width;
            u.bias[channel] = sd(base);
            u.matrix[channel] = [sd(base + 1), sd(base + 2), sd(base + 3)];
            if width == 5 {
                *k2 = sd(base + 4);
            }
        }
        if width == 5 {
            u.second_order = Some(k2);
        }
        u
    });

    let channel_chi2: support::ChannelChi2 =
        [0, 1, 2].map(|c| channels.get(c).map_or((0.0, 0), |result| (result.chi2, result.dof)));
    if weighted && have_covariance {
        support::inflate_when_misfit(
            &channel_chi2,
            kind,
            false,
            Some(&mut covariance),
            uncertainty.as_mut(),
            &mut warnings,
        );
    }
    let residuals: Vec<PlateauResidual> = support::residuals(plan, &model, plateaus, used);
    let mut worst: Option<(usize, f64)> = None;
    for (row, &index) in used.iter().enumerate() {
        for result in &channels {
            if let Some(Some(t)) = result.studentized.get(row) {
                let t = t.abs();
                if worst.is_none_or(|(_, w)| t > w) {
                    worst = Some((index, t));
                }
            }
        }
    }
    let fit = FitSummary {
        residual_rms: support::residual_rms(&residuals),
        chi2_dof: (weighted && dof > 0).then(|| chi2 / dof as f64),
        condition,
        plateaus: used.len(),
    };
    let calibration = Calibration {
        method: Method::Lsq,
        model,
        output_unit: options.output_unit.clone(),
        gravity_m_s2: plan.rig.gravity_m_s2(),
        uncertainty,
        fit,
        plan: plan.clone(),
        source: options.source.clone(),
    };
    let solution = Solution {
        calibration,
        residuals,
        parameter_names: parameter_names(options.model),
        covariance: have_covariance.then_some(covariance),
        warnings,
        saturated: Vec::new(),
        refit_without: None,
    };
    Ok(Fit { solution, worst, chi2: (weighted && dof > 0).then_some(channel_chi2) })
}

enum ChannelFailure {
    /// These columns lie in the null space of the design.
    Undetermined(Vec<usize>),
    NotConverged,
}

/// Solves one channel's weighted problem (`design` and `target` already multiplied by √w).
/// `rows` is the number of real equations.
fn fit_channel(
    mut design: DMatrix<f64>,
    target: DVector<f64>,
    rows: usize,
    weighted: bool,
) -> std::result::Result<ChannelFit, ChannelFailure> {
    let width = design.ncols();
    let mut scale = vec![1.0; width];
    for (column, s) in scale.iter_mut().enumerate() {
        let norm = design.column(column).norm();
        if norm > 0.0 && norm.is_finite() {
            *s = norm;
            design.column_mut(column).scale_mut(1.0 / norm);
        }
    }
    // A bounded iteration count: finite input converges in far fewer sweeps.
    let Some(svd) = design.clone().try_svd(true, true, f64::EPSILON, 10_000) else {
        return Err(ChannelFailure::NotConverged);
    };
    let (Some(u), Some(v_t)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
        return Err(ChannelFailure::NotConverged);
    };
    let sigma = &svd.singular_values;
    let sigma_max = sigma.max();
    let mut null_columns: Vec<usize> = Vec::new();
    for k in 0..sigma.len() {
        if sigma[k].is_nan() || sigma[k] <= RANK_TOLERANCE * sigma_max {
            for column in 0..width {
                if v_t[(k, column)].abs() > NULL_COMPONENT && !null_columns.contains(&column) {
                    null_columns.push(column);
                }
            }
        }
    }
    if sigma_max.is_nan() || sigma_max <= 0.0 {
        return Err(ChannelFailure::Undetermined((0..width).collect()));
    }
    if !null_columns.is_empty() {
        null_columns.sort_unstable();
        return Err(ChannelFailure::Undetermined(null_columns));
    }
    // x_scaled = V Σ⁻¹ Uᵀ b; covariance of x_scaled = V Σ⁻² Vᵀ.
    let projected = u.transpose() * &target;
    let mut solution_scaled = DVector::<f64>::zeros(width);
    let mut covariance = DMatrix::<f64>::zeros(width, width);
    for k in 0..sigma.len() {
        let inverse = 1.0 / sigma[k];
        let row = v_t.row(k);
        for r in 0..width {
            solution_scaled[r] += row[r] * projected[k] * inverse;
            for c in 0..width {
                covariance[(r, c)] += row[r] * row[c] * inverse * inverse;
            }
        }
    }
    let mut parameters = vec![0.0; width];
    for r in 0..width {
        parameters[r] = solution_scaled[r] / scale[r];
        for c in 0..width {
            covariance[(r, c)] /= scale[r] * scale[c];
        }
    }
    let sigma_min = sigma.min();
    let condition = sigma_max / sigma_min;

    // Residuals (weighted), leverages and studentized residuals.
    let fitted = &design * &solution_scaled;
    let mut residuals = vec![0.0; rows];
    let mut chi2 = 0.0;
    let mut plain_scale: f64 = 0.0;
    for row in 0..rows {
        residuals[row] = target[row] - fitted[row];
        chi2 += residuals[row] * residuals[row];
        plain_scale = plain_scale.max(target[row].abs());
    }
    let dof = rows.saturating_sub(width);
    let mut covariance = Some(covariance);
    if !weighted {
        if dof > 0 {
            let s2 = chi2 / dof as f64;
            if let Some(c) = covariance.as_mut() {
                c.scale_mut(s2);
            }
        } else {
            covariance = None;
        }
    }
    let leverage: Vec<f64> = (0..rows).map(|row| u.row(row).norm_squared()).collect();
    // Residuals at rounding level (noise-free data) say nothing about outliers.
    let rounding = rows as f64 * (1e-12 * (1.0 + plain_scale)).powi(2);
    let studentized = (0..rows)
        .map(|row| {
            if dof < 2 || chi2 <= rounding {
                return None;
            }
            let free = 1.0 - leverage[row];
            if free.is_nan() || free <= 1e-9 {
                return None;
            }
            let e = residuals[row];
            // Scatter of the other rows: the noise scale when the weights are unknown. With known
            // weights the scale is 1, raised when the other rows scatter more than their variances
            // say (the plateau deviations underestimate the noise of the means).
            let mut s2 = (chi2 - e * e / free) / (dof - 1) as f64;
            if weighted {
                s2 = s2.max(1.0);
            }
            if s2.is_nan() || s2 <= 0.0 {
                return None;
            }
            let t = e / (s2 * free).sqrt();
            t.is_finite().then_some(t)
        })
        .collect();
    Ok(ChannelFit {
        parameters,
        covariance,
        chi2,
        dof,
        condition: if condition.is_finite() { condition } else { f64::MAX },
        studentized,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};
    use crate::simulate::plateaus::{
        Physics, PlateauNoise, noisy_plateaus_from_model, plateaus_from_model, second_order_paper,
        table2_model,
    };

    fn max_difference(a: &SensorModel, b: &SensorModel) -> f64 {
        let mut worst: f64 = 0.0;
        for i in 0..3 {
            worst = worst.max((a.bias[i] - b.bias[i]).abs());
            for j in 0..3 {
                worst = worst.max((a.matrix[i][j] - b.matrix[i][j]).abs());
            }
            if let (Some(x), Some(y)) = (a.second_order, b.second_order) {
                worst = worst.max((x[i] - y[i]).abs());
            }
        }
        worst
    }

    fn check_undetermined(plan: &Plan, plateaus: &[Plateau], model: ModelKind, expected: &[&str]) {
        let options = SolveOptions { model, ..SolveOptions::default() };
        match solve(plan, plateaus, &options) {
            Err(Error::Undetermined { parameters, reason }) => {
                assert_eq!(parameters, expected);
                assert!(reason.contains("add positions or set points"), "{reason}");
            }
            other => panic!("expected undetermined {expected:?}, got {other:?}"),
        }
    }

    #[test]
    fn recovers_table2_from_noise_free_plateaus() {
        let plan = centrifuge12();
        let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        let solution = solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
        assert!(max_difference(&solution.calibration.model, &table2_model()) < 1e-12);
        assert_eq!(solution.parameter_names.len(), 12);
        assert_eq!(solution.parameter_names[2], "k_yx");
        assert!(solution.calibration.fit.chi2_dof.is_none());
        assert!(solution.refit_without.is_none());
        assert!(solution.calibration.fit.condition > 1.0 && solution.calibration.fit.condition < 100.0);
    }

    #[test]
    fn quadratic_recovers_second_order() {
        let plan = centrifuge12();
        let mut truth = table2_model();
        truth.second_order = Some(second_order_paper());
        let plateaus = plateaus_from_model(&plan, &truth, Physics::PerElement);
        let options = SolveOptions { model: ModelKind::Quadratic, ..SolveOptions::default() };
        let solution = solve(&plan, &plateaus, &options).unwrap();
        assert!(max_difference(&solution.calibration.model, &truth) < 1e-11);
        assert_eq!(solution.parameter_names.len(), 15);
    }

    #[test]
    fn undetermined_plans_name_the_parameters() {
        let plan = centrifuge12();
        let all = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        let first: Vec<Plateau> = all.iter().filter(|p| p.position == 0).cloned().collect();
        // One position: y is always −1 g (inseparable from the bias), z always 0 at the x and y
        // elements; the z element, offset across the radius, senses a z input proportional to its x
        // input, so k_xz and k_zz cannot be told apart either.
        check_undetermined(
            &plan,
            &first,
            ModelKind::Linear,
            &["U0x", "k_yx", "k_zx", "U0y", "k_yy", "k_zy", "U0z", "k_xz", "k_yz", "k_zz"],
        );
        // At rest only: the three gravity inputs sum to −1 g, like minus the bias column.
        let rest: Vec<Plateau> = all.iter().filter(|p| p.set_g == 0.0).cloned().collect();
        check_undetermined(
            &plan,
            &rest,
            ModelKind::Linear,
            &["U0x", "k_xx", "k_yx", "k_zx", "U0y", "k_xy", "k_yy", "k_zy", "U0z", "k_xz", "k_yz", "k_zz"],
        );
        // A tumble with ±1 g on two axes only: a² of the third is always 0.
        let tumble = tumble6();
        let static_plateaus: Vec<Plateau> =
            plateaus_from_model(&tumble, &table2_model(), Physics::PerElement)
                .into_iter()
                .filter(|p| p.position < 4)
                .collect();
        check_undetermined(
            &tumble,
            &static_plateaus,
            ModelKind::Quadratic,
            &["k_zx", "k_zy", "k_zz", "k2_z"],
        );
    }

    #[test]
    fn weighted_fit_reports_chi2_and_uncertainty() {
        let plan = centrifuge12();
        let noise = PlateauNoise { std: [1e-3, 1e-3, 1e-3], count: 1000, seed: 3 };
        let plateaus =
            noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        let solution = solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
        let chi2 = solution.calibration.fit.chi2_dof.unwrap();
        assert!(chi2 > 0.5 && chi2 < 1.6, "chi2/dof {chi2}");
        let u = solution.calibration.uncertainty.as_ref().unwrap();
        assert!(u.matrix[0][0] > 1e-7 && u.matrix[0][0] < 1e-5);
        let covariance = solution.covariance.as_ref().unwrap();
        assert!((covariance[1][1].sqrt() - u.matrix[0][0]).abs() < 1e-18);
        assert_eq!(covariance[0][4], 0.0);
        assert!(solution.residuals.iter().all(|r| r.normalized.is_some()));
    }

    #[test]
    fn saturated_plateaus_are_left_out() {
        let plan = centrifuge12();
        let noise = PlateauNoise { std: [1e-3, 1e-3, 1e-3], count: 1000, seed: 4 };
        let mut plateaus =
            noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        // Position 1 at 30 g clipped at a 5 V rail on x; position 2 at 30 g stuck flat on z.
        plateaus[3].mean[0] = 5.0;
        let highest_z = plateaus.iter().map(|p| p.mean[2]).fold(f64::NEG_INFINITY, f64::max);
        plateaus[7].mean[2] = highest_z;
        plateaus[7].std = Some([1e-3, 1e-3, 0.0]);
        let options = SolveOptions { rails: Some([0.0, 5.0]), ..SolveOptions::default() };
        let solution = solve(&plan, &plateaus, &options).unwrap();
        assert_eq!(solution.saturated, vec![3, 7]);
        assert_eq!(solution.calibration.fit.plateaus, 46);
        assert!(solution.warnings[0].contains("high rail"), "{:?}", solution.warnings);
        assert!(solution.warnings[1].contains("flat"));
        assert!(max_difference(&solution.calibration.model, &table2_model()) < 1e-4);
    }

    #[test]
    fn clipping_is_found_without_rails() {
        let plan = centrifuge12();
        let noise = PlateauNoise { std: [1e-3, 1e-3, 1e-3], count: 1000, seed: 6 };
        let mut plateaus =
            noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        // Position 1 at 30 g pinned flat at the top of x; position 5 at 10 g flat on y but mid-range
        // (not pinned): only the first is saturated.
        let highest_x = plateaus.iter().map(|p| p.mean[0]).fold(f64::NEG_INFINITY, f64::max);
        plateaus[3].mean[0] = highest_x + 0.01;
        plateaus[3].std = Some([0.0, 1e-3, 1e-3]);
        plateaus[17].std = Some([1e-3, 0.0, 1e-3]);
        let solution = solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
        assert_eq!(solution.saturated, vec![3]);
        assert!(solution.warnings[0].contains("plateau 4 (position 1, 30 g) left out as saturated"));
        assert!(solution.warnings[0].contains("pinned at the highest mean"), "{:?}", solution.warnings);
    }

    #[test]
    fn zero_deviations_everywhere_mean_unknown_noise() {
        let plan = centrifuge12();
        let mut plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        for p in &mut plateaus {
            p.std = Some([0.0; 3]);
            p.count = Some(500);
        }
        let solution = solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
        assert!(solution.saturated.is_empty());
        assert!(max_difference(&solution.calibration.model, &table2_model()) < 1e-12);
        assert!(solution.calibration.fit.chi2_dof.is_none());
        assert!(solution.warnings.iter().any(|w| w.contains("noise unknown")), "{:?}", solution.warnings);
    }

    #[test]
    fn an_all_saturated_table_names_the_plateaus() {
        let plan = centrifuge12();
        let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        let options = SolveOptions { rails: Some([0.5, 0.6]), ..SolveOptions::default() };
        let message = solve(&plan, &plateaus, &options).unwrap_err().to_string();
        assert!(message.contains("every plateau is saturated"), "{message}");
        assert!(message.contains("plateau 1 (position 1, 0 g): channel x sits at the"), "{message}");
        assert!(message.contains("plateau 4 (position 1, 30 g)"), "{message}");
        assert!(!message.contains("plateau 5 "), "{message}");
        assert!(message.ends_with("and 44 more"), "{message}");
    }

    #[test]
    fn an_outlier_is_flagged_and_the_fit_repeated() {
        let plan = centrifuge12();
        let noise = PlateauNoise { std: [1e-3, 1e-3, 1e-3], count: 1000, seed: 5 };
        let mut plateaus =
            noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        // A bump during position 6 at 20 g: 2 mV on y, about 60 standard deviations of the mean.
        plateaus[22].mean[1] += 2e-3;
        let solution = solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
        let refit = solution.refit_without.as_ref().expect("a refit");
        assert_eq!(refit.excluded, vec![22]);
        assert!(refit.studentized[0] > 4.0);
        assert!(solution.warnings.iter().any(|w| w.contains("plateau 23 (position 6, 20 g)")));
        let before = max_difference(&solution.calibration.model, &table2_model());
        let after = max_difference(&refit.solution.calibration.model, &table2_model());
        assert!(after < before / 3.0, "before {before}, after {after}");
        assert_eq!(refit.solution.calibration.fit.plateaus, 47);
        let off = SolveOptions { outlier_threshold: None, ..SolveOptions::default() };
        assert!(solve(&plan, &plateaus, &off).unwrap().refit_without.is_none());
        // Without deviations and counts the residual scatter sets the scale; the bump still shows.
        for p in &mut plateaus {
            p.std = None;
            p.count = None;
        }
        let unweighted = solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
        assert_eq!(unweighted.refit_without.as_ref().map(|r| r.excluded.clone()), Some(vec![22]));
        assert!(unweighted.calibration.fit.chi2_dof.is_none());
    }

    #[test]
    fn bad_plateaus_are_errors() {
        let plan = centrifuge12();
        let mut plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        plateaus[1].mean[2] = f64::NAN;
        assert!(matches!(
            solve(&plan, &plateaus, &SolveOptions::default()),
            Err(Error::InvalidParameter { .. })
        ));
        plateaus[1].mean[2] = 1.0;
        plateaus[2].position = 40;
        assert!(solve(&plan, &plateaus, &SolveOptions::default()).is_err());
        assert!(solve(&plan, &[], &SolveOptions::default()).is_err());
        // Huge values and tiny deviations give an error or a finite answer, never NaN.
        let mut huge = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        for p in &mut huge {
            p.mean = p.mean.map(|v| v * 1e300);
        }
        if let Ok(s) = solve(&plan, &huge, &SolveOptions::default()) {
            assert!(s.calibration.model.bias.iter().all(|v| v.is_finite()));
        }
        let mut tiny = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        for p in &mut tiny {
            p.std = Some([1e-170; 3]);
            p.count = Some(10);
        }
        let s = solve(&plan, &tiny, &SolveOptions::default()).unwrap();
        assert!(s.covariance.unwrap().iter().flatten().all(|v| v.is_finite()));
    }
}
