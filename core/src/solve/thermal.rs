//! The thermal model: each parameter group of the error model as a polynomial in `ΔT = T − T_ref`.
//!
//! Channel `i` reads `U_i = Σ_r Σ_{d ≤ D(group(r))} θ_{r,d} · ΔT^d · x_r`, with the regressors
//! `x_r` of lsq (1, the element's input on each axis, and its own-axis input squared for the
//! quadratic model). The groups are the bias (`U0`), the scale factors (`k_ii`), the
//! cross-couplings (`k_ij`, `i ≠ j`) and the second-order terms (`K2`); each group has one degree
//! `D` from 0 to 3 for all three channels. The model stays linear in its parameters, so the fit is
//! weighted least squares over every plateau of every file at once, with the plateau variances as
//! weights (GUM, JCGM 100, type A: the covariance `(AᵀWA)⁻¹`). The rig's type B from the plan's
//! `[rig.uncertainty]` joins that covariance through the fit's sensitivity to the means, source by
//! source (`ChannelThermal::budget`).
//!
//! The degrees are chosen from the data as the model order is (`solve::lsq`): starting from all
//! zero, the group whose next degree lowers χ² the most significantly is raised, by the nested F
//! test `F = (Δχ²/Δp) / (χ²/ν)` against `F(Δp, ν)` at 99.9 % when the plateaus carry variances,
//! else by the lower BIC (`N·ln(RSS/N) + p·ln N` summed over the channels); it stops when no group
//! passes. A degree needs one more distinct temperature than itself: data at one temperature gives
//! degree 0 everywhere, said as a finding, and asking for a slope there is refused naming it.
//!
//! Outside the temperatures of the data a polynomial is not evidence: [`ThermalModel::range_c`]
//! states them, and compensation counts the samples outside.

use crate::calibration::ModelKind;
use crate::model::SensorModel;
use crate::solve::ModelChoice;
use crate::solve::support::{birge_ratio, f_quantile_999};
use crate::uncertainty::{Quantity, Source, mean_shift, quantities};
use crate::{Error, Plan, Plateau, Result, Vec3};
use nalgebra::{DMatrix, DVector};

/// The parameter groups whose temperature dependence is modelled, in this order everywhere.
pub const GROUPS: [&str; 4] = ["bias", "scale factors", "cross-couplings", "second-order terms"];

/// The highest degree of a group's polynomial.
pub const MAX_DEGREE: usize = 3;

/// Two temperatures closer than this (°C) count as one; also the margin [`ThermalModel::covers`]
/// allows beyond the calibrated range.
pub const SAME_TEMPERATURE_C: f64 = 0.5;

/// How the selection states that each plateau's variance includes the temperature sensor's
/// uncertainty (`temperature_k`); [`ThermalModel::uncertainty_statement`] looks for it.
const TEMPERATURE_SENSOR_LINE: &str =
    "each plateau's variance includes its slope in temperature times the temperature sensor's";

/// How the selection states which of the rig's type B sources the covariance includes;
/// [`ThermalModel::rig_type_b_sources`] looks for it.
const RIG_TYPE_B_LINE: &str = "the covariance includes the rig's type B from [rig.uncertainty]:";

/// What the thermal fit takes.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalOptions {
    /// `T_ref` (°C): the temperature the degree-0 coefficients hold at; 25 °C is the datasheet habit.
    pub reference_c: f64,
    /// Linear or quadratic error model.
    pub model: ModelKind,
    /// Each group's degree, when given; `None` chooses them from the data.
    pub degrees: Option<[usize; 4]>,
    /// The temperature sensor's standard uncertainty (K), each plateau's reading on its own (the
    /// plan's `[rig.uncertainty] temperature_k`): a first fit gives `∂U/∂T` at every plateau, and
    /// `(∂U/∂T·u)²` joins each plateau's variance before the degrees are chosen again and the model
    /// refitted, so that the χ² test and the covariance count it once (as a per-position
    /// misalignment is counted).
    pub temperature_k: Option<f64>,
}

impl Default for ThermalOptions {
    fn default() -> ThermalOptions {
        ThermalOptions { reference_c: 25.0, model: ModelKind::Linear, degrees: None, temperature_k: None }
    }
}

impl ThermalOptions {
    /// The thermal fit a front end asks for (the CLI's `--thermal --reference-temperature C`, the
    /// page's "Fit temperature dependence", Python's `thermal=True`): `T_ref` (25 °C when not given)
    /// checked as parameter "reference temperature", and the quadratic error model only when the
    /// solver's model is fixed quadratic (else linear); the degrees are chosen from the data.
    pub fn of_settings(reference_c: Option<f64>, model: ModelChoice) -> Result<ThermalOptions> {
        let reference_c = reference_c.unwrap_or(ThermalOptions::default().reference_c);
        crate::limits::check_temperature("reference temperature", reference_c)?;
        let model = match model {
            ModelChoice::Fixed(ModelKind::Quadratic) => ModelKind::Quadratic,
            _ => ModelKind::Linear,
        };
        Ok(ThermalOptions { reference_c, model, ..ThermalOptions::default() })
    }
}

/// One channel's fitted coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelThermal {
    /// `(regressor, degree)` of each parameter: regressor 0 the bias, 1 to 3 the input axes, 4 the
    /// own-axis square.
    pub terms: Vec<(usize, usize)>,
    pub values: Vec<f64>,
    /// Covariance of `values` (k = 1), scaled by the Birge ratio when the channel misfits.
    pub covariance: Vec<Vec<f64>>,
    /// χ² (or the residual sum of squares without variances) and its degrees of freedom.
    pub chi2: f64,
    pub dof: usize,
    /// Each source's standard uncertainty (k = 1) of each value: the noise (type A, with the
    /// temperature sensor and the Birge ratio where they apply), then each rig source the plan
    /// states. Their squares sum to the covariance's diagonal. Empty in files written before it.
    pub budget: Vec<(Source, Vec<f64>)>,
}

/// The fitted thermal model.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalModel {
    pub reference_c: f64,
    /// The lowest and highest plateau temperature (°C): where the polynomials are evidence.
    pub range_c: (f64, f64),
    /// The distinct temperatures of the data (°C), in order.
    pub temperatures_c: Vec<f64>,
    pub model: ModelKind,
    /// Each group's degree, in [`GROUPS`] order.
    pub degrees: [usize; 4],
    pub channels: [ChannelThermal; 3],
    /// Whether χ² came from plateau variances (else the residual scatter scaled the covariance).
    pub weighted: bool,
    /// Every channel passes its χ² test at 99.9 % (always true without variances: untestable).
    pub adequate: bool,
    /// How the degrees were chosen, one line per step, and what the data could not determine.
    pub selection: Vec<String>,
}

/// The group of regressor `r` on channel `channel`.
pub fn group_of(regressor: usize, channel: usize) -> usize {
    match regressor {
        0 => 0,
        r if r == channel + 1 => 1,
        4 => 3,
        _ => 2,
    }
}

impl ThermalModel {
    /// The error model at `temperature_c` (°C): each coefficient's polynomial evaluated.
    pub fn model_at(&self, temperature_c: f64) -> SensorModel {
        self.model_with(temperature_c, |channel, k| self.channels[channel].values[k])
    }

    fn model_with(&self, temperature_c: f64, value: impl Fn(usize, usize) -> f64) -> SensorModel {
        let dt = temperature_c - self.reference_c;
        let mut model = SensorModel {
            bias: [0.0; 3],
            matrix: [[0.0; 3]; 3],
            second_order: (self.model == ModelKind::Quadratic).then_some([0.0; 3]),
        };
        for (channel, fit) in self.channels.iter().enumerate() {
            for (k, &(regressor, degree)) in fit.terms.iter().enumerate() {
                let term = value(channel, k) * dt.powi(degree as i32);
                match regressor {
                    0 => model.bias[channel] += term,
                    1..=3 => model.matrix[channel][regressor - 1] += term,
                    _ => {
                        if let Some(k2) = model.second_order.as_mut() {
                            k2[channel] += term;
                        }
                    }
                }
            }
        }
        model
    }

    /// One coefficient's value and standard uncertainty: `group`'s `degree` on `channel` and input
    /// `axis` (the scale factor and bias ignore `axis`); `None` when the model lacks it.
    pub fn coefficient(&self, channel: usize, regressor: usize, degree: usize) -> Option<(f64, f64)> {
        let fit = self.channels.get(channel)?;
        let k = fit.terms.iter().position(|&t| t == (regressor, degree))?;
        Some((fit.values[k], fit.covariance[k][k].max(0.0).sqrt()))
    }

    /// The coefficients of `(T − T_ref)^d`, `d` = 0 to [`MAX_DEGREE`], of regressor `regressor` (0 the
    /// bias, 1 to 3 the input axes, 4 the own-axis square) on `channel`; zero above the group's degree.
    pub fn polynomial(&self, channel: usize, regressor: usize) -> [f64; MAX_DEGREE + 1] {
        let mut out = [0.0; MAX_DEGREE + 1];
        if let Some(fit) = self.channels.get(channel) {
            for (k, &(r, d)) in fit.terms.iter().enumerate() {
                if r == regressor && d <= MAX_DEGREE {
                    out[d] = fit.values[k];
                }
            }
        }
        out
    }

    /// One parameter at `temperature_c`: regressor `regressor` of `channel` (see
    /// [`ThermalModel::polynomial`]) with its standard uncertainty from the channel's covariance,
    /// `√(gᵀΣg)` with `g` the powers of `T − T_ref` of its terms; `None` when the model lacks it.
    pub fn parameter_at(&self, channel: usize, regressor: usize, temperature_c: f64) -> Option<(f64, f64)> {
        let fit = self.channels.get(channel)?;
        let dt = temperature_c - self.reference_c;
        let terms: Vec<(usize, f64)> = fit
            .terms
            .iter()
            .enumerate()
            .filter(|(_, t)| t.0 == regressor)
            .map(|(k, t)| (k, dt.powi(t.1 as i32)))
            .collect();
        if terms.is_empty() {
            return None;
        }
        let value = terms.iter().map(|&(k, g)| fit.values[k] * g).sum();
        let mut variance = 0.0;
        for &(p, gp) in &terms {
            for &(q, gq) in &terms {
                variance += gp * fit.covariance[p][q] * gq;
            }
        }
        Some((value, variance.max(0.0).sqrt()))
    }

    /// The temperature sensor's standard uncertainty (K) the fit counted, when it counted one.
    pub fn temperature_sensor_k(&self) -> Option<&str> {
        self.selection
            .iter()
            .find_map(|line| line.strip_prefix(TEMPERATURE_SENSOR_LINE))
            .and_then(|rest| rest.trim().strip_suffix(" K"))
    }

    /// What the thermal coefficients' uncertainties (and the compensated reading's from them) include.
    pub fn uncertainty_statement(&self) -> String {
        let mut text = if self.weighted {
            "type A from the thermal fit's covariance (the plateaus' noise)".to_string()
        } else {
            "type A from the thermal fit's residual scatter (the plateaus carry no variances)".to_string()
        };
        if let Some(k) = self.temperature_sensor_k() {
            text.push_str(&format!(", with the temperature sensor's {k} K to first order"));
        }
        if !self.adequate {
            text.push_str(", scaled by the Birge ratio (the thermal model fails its χ² test)");
        }
        match self.rig_type_b_sources() {
            Some(sources) => text.push_str(&format!(
                "; and the rig's type B ({sources}) through the thermal model, each channel on its own"
            )),
            // A fit since the rig's type B was propagated always records its noise share.
            None if self.channels.iter().all(|c| c.budget.is_empty()) => text.push_str(
                "; the rig's type B is not included (this calibration was made before accelcal propagated it \
                 into the thermal model)",
            ),
            None => text.push_str(
                "; no rig type B is included (the plan's [rig.uncertainty] states none that applies to its rig)",
            ),
        }
        text
    }

    /// The rig's type B sources the covariance includes ("radius, rate, ..."), when it includes any.
    pub fn rig_type_b_sources(&self) -> Option<&str> {
        self.selection.iter().find_map(|line| line.strip_prefix(RIG_TYPE_B_LINE)).map(str::trim)
    }

    /// Whether `temperature_c` lies inside the calibrated range.
    pub fn covers(&self, temperature_c: f64) -> bool {
        temperature_c >= self.range_c.0 - SAME_TEMPERATURE_C
            && temperature_c <= self.range_c.1 + SAME_TEMPERATURE_C
    }

    /// The input (g) that output `u` means at `temperature_c`.
    pub fn compensate(&self, u: Vec3, temperature_c: f64) -> Result<Vec3> {
        self.model_at(temperature_c).compensate(u)
    }

    /// The standard uncertainty (k = 1) of the compensated input from the coefficients' covariance:
    /// `J·Σ·Jᵀ` per axis, `J` by central differences of the compensation in each coefficient.
    pub fn reading_uncertainty(&self, u: Vec3, temperature_c: f64) -> Result<Vec3> {
        let mut variance = [0.0; 3];
        for (channel, fit) in self.channels.iter().enumerate() {
            let n = fit.values.len();
            let mut jacobian = vec![[0.0; 3]; n];
            for (k, row) in jacobian.iter_mut().enumerate() {
                let step = fit.covariance[k][k].max(0.0).sqrt().max(1e-12 * fit.values[k].abs()).max(1e-15);
                let shifted = |sign: f64| {
                    self.model_with(temperature_c, |c, j| {
                        let v = self.channels[c].values[j];
                        if c == channel && j == k { v + sign * step } else { v }
                    })
                    .compensate(u)
                };
                let (plus, minus) = (shifted(1.0)?, shifted(-1.0)?);
                for axis in 0..3 {
                    row[axis] = (plus[axis] - minus[axis]) / (2.0 * step);
                }
            }
            for axis in 0..3 {
                for p in 0..n {
                    for q in 0..n {
                        variance[axis] += jacobian[p][axis] * fit.covariance[p][q] * jacobian[q][axis];
                    }
                }
            }
        }
        let u = variance.map(|v| v.max(0.0).sqrt());
        if u.iter().all(|v| v.is_finite()) {
            Ok(u)
        } else {
            Err(Error::data("the compensated reading's uncertainty is not finite"))
        }
    }
}

/// Fits the thermal model to `plateaus` under `plan` (for several files, the merged plan of
/// [`crate::solve::joint::merge`]). Every plateau needs a temperature.
pub fn fit(plan: &Plan, plateaus: &[Plateau], options: &ThermalOptions) -> Result<ThermalModel> {
    crate::limits::check_temperature("reference temperature", options.reference_c)?;
    if plateaus.is_empty() {
        return Err(Error::data("the thermal fit needs plateaus"));
    }
    let mut temperatures = Vec::with_capacity(plateaus.len());
    for (index, plateau) in plateaus.iter().enumerate() {
        plateau.check(plan, &format!("plateau {}", index + 1))?;
        match plateau.temperature_c {
            Some(t) if t.is_finite() => temperatures.push(t),
            _ => {
                return Err(Error::data(format!(
                    "plateau {} ({}) has no temperature: read a temperature column (--temperature-column) or \
                     state it with --meta temperature_c=",
                    index + 1,
                    crate::solve::support::describe(plan, index, plateau)
                )));
            }
        }
    }
    let distinct = distinct_temperatures(&temperatures);
    let most = distinct.len() - 1;
    let usable = |p: &Plateau| {
        p.variance_of_mean().filter(|v| v.iter().all(|x| x.is_normal() && x.recip().is_finite()))
    };
    let variances: Option<Vec<Vec3>> = plateaus.iter().map(usable).collect();
    let inputs: Vec<[Vec3; 3]> = plateaus.iter().map(|p| plan.plateau_inputs(p)).collect();
    if let Some(u) = options.temperature_k
        && !(u.is_finite() && (0.0..=10.0).contains(&u))
    {
        return Err(Error::invalid("temperature_k", format!("must be from 0 to 10 K, got {u}")));
    }
    let data = Data {
        plan,
        plateaus,
        inputs: &inputs,
        temperatures: &temperatures,
        variances: variances.as_deref(),
        options,
    };
    let mut selection = Vec::new();
    let degrees = select(&data, &distinct, most, &mut selection)?;
    let Some(u) = options.temperature_k.filter(|u| *u > 0.0) else {
        let degrees = reselect_with_misalignment(&data, &distinct, most, degrees, &mut selection)?;
        return finish(&data, degrees, &temperatures, distinct, selection);
    };
    let Some(variances) = &variances else {
        return finish(&data, degrees, &temperatures, distinct, selection);
    };
    // The temperature sensor's uncertainty through the first fit's slope at each plateau.
    let first = fit_channels(&data, &degrees)?;
    let inflated: Vec<Vec3> = variances
        .iter()
        .enumerate()
        .map(|(row, v)| {
            let dt = temperatures[row] - options.reference_c;
            [0, 1, 2].map(|c| {
                let a = inputs[row][c];
                let slope: f64 = first[c]
                    .terms
                    .iter()
                    .zip(&first[c].values)
                    .filter(|((_, d), _)| *d > 0)
                    .map(|(&(r, d), value)| {
                        value * regressor_value(a, r, c) * d as f64 * dt.powi(d as i32 - 1)
                    })
                    .sum();
                v[c] + (slope * u).powi(2)
            })
        })
        .collect();
    let data = Data { variances: Some(&inflated), ..data };
    selection.clear();
    let degrees = select(&data, &distinct, most, &mut selection)?;
    let degrees = reselect_with_misalignment(&data, &distinct, most, degrees, &mut selection)?;
    selection.push(format!("{TEMPERATURE_SENSOR_LINE} {} K", crate::session::trimmed(u, 3)));
    finish(&data, degrees, &temperatures, distinct, selection)
}

/// The degrees chosen again with the plan's stated misalignment in each plateau's variance, as the
/// χ² test counts it ([`misalignment_variances`] through a fit at `degrees`): a mounting error
/// scatters the means far beyond their noise, and an F test blind to it takes that scatter for
/// misfit and leaves real terms out. For the choice only: the fit keeps the noise's weights, and
/// the misalignment joins the covariance once, as type B. Given degrees and plateaus without
/// variances are left as they are.
fn reselect_with_misalignment(
    data: &Data<'_>,
    distinct: &[f64],
    most: usize,
    degrees: [usize; 4],
    selection: &mut Vec<String>,
) -> Result<[usize; 4]> {
    let Some(variances) = data.variances.filter(|_| data.options.degrees.is_none()) else {
        return Ok(degrees);
    };
    let first = ThermalModel {
        reference_c: data.options.reference_c,
        range_c: (0.0, 0.0),
        temperatures_c: Vec::new(),
        model: data.options.model,
        degrees,
        channels: fit_channels(data, &degrees)?,
        weighted: true,
        adequate: true,
        selection: Vec::new(),
    };
    let Some(induced) = misalignment_variances(data, &first) else { return Ok(degrees) };
    let widened: Vec<Vec3> =
        variances.iter().zip(&induced).map(|(v, extra)| [0, 1, 2].map(|c| v[c] + extra[c])).collect();
    let mut chosen = Vec::new();
    let degrees = select(&Data { variances: Some(&widened), ..*data }, distinct, most, &mut chosen)?;
    *selection = chosen;
    selection.push(
        "the degrees were chosen with the stated misalignment's scatter in each plateau's variance (for the F \
         test only: the fit keeps the noise's weights and counts the misalignment once, in type B)"
            .to_string(),
    );
    Ok(degrees)
}

/// The degrees as given (checked against the data's temperatures) or chosen.
fn select(data: &Data<'_>, distinct: &[f64], most: usize, selection: &mut Vec<String>) -> Result<[usize; 4]> {
    let options = data.options;
    let degrees = match options.degrees {
        Some(degrees) => {
            for (group, &degree) in degrees.iter().enumerate() {
                if degree > MAX_DEGREE {
                    return Err(Error::invalid(
                        "thermal degree",
                        format!("{degree} for the {}: at most {MAX_DEGREE}", GROUPS[group]),
                    ));
                }
                if degree > most {
                    return Err(Error::data(format!(
                        "{} cannot determine a degree-{degree} polynomial of the {} in temperature: the data \
                         holds {}; calibrate at {} or more temperatures",
                        temperature_list(distinct),
                        GROUPS[group],
                        if distinct.len() == 1 {
                            "one temperature".to_string()
                        } else {
                            format!("{} temperatures", distinct.len())
                        },
                        degree + 1
                    )));
                }
            }
            selection.push(format!("degrees as given: {}", degree_list(&degrees, options.model)));
            degrees
        }
        None => choose_degrees(data, most, selection)?,
    };
    if most == 0 {
        selection.push(format!(
            "one temperature ({}): no temperature dependence can be determined, every group is degree 0",
            temperature_list(distinct)
        ));
    }
    Ok(degrees)
}

/// The final fit at `degrees`, with the χ² test.
fn finish(
    data: &Data<'_>,
    degrees: [usize; 4],
    temperatures: &[f64],
    distinct: Vec<f64>,
    mut selection: Vec<String>,
) -> Result<ThermalModel> {
    let options = data.options;
    let channels = fit_channels(data, &degrees)?;
    let weighted = data.variances.is_some();
    let low = temperatures.iter().copied().fold(f64::INFINITY, f64::min);
    let high = temperatures.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut model = ThermalModel {
        reference_c: options.reference_c,
        range_c: (low, high),
        temperatures_c: distinct,
        model: options.model,
        degrees,
        channels,
        weighted,
        adequate: true,
        selection: Vec::new(),
    };
    // The χ² test counts what the stated rig uncertainties do to the means, with their
    // correlations (one radius moves every spinning plateau; one mounting, each step of its
    // position): across rigs and temperatures they are not absorbed by the parameters as they are in
    // one file's fit. They join the covariance once, as type B.
    let shifts = rig_shifts(data, &model);
    let chi2 = match (data.variances, shifts.is_empty()) {
        (Some(variances), false) => [0, 1, 2].map(|c| {
            let terms = &model.channels[c].terms;
            generalized_chi2(data, variances, &shifts, terms, c).unwrap_or(model.channels[c].chi2)
        }),
        _ => [0, 1, 2].map(|c| model.channels[c].chi2),
    };
    for (c, (channel, chi2)) in model.channels.iter_mut().zip(chi2).enumerate() {
        if weighted
            && chi2 != channel.chi2
            && birge_ratio(channel.chi2, channel.dof).is_some()
            && birge_ratio(chi2, channel.dof).is_none()
        {
            // As the main budget says it: the χ² in the tables is the noise's alone.
            selection.push(format!(
                "channel {}: the residuals exceed the noise alone (χ²/dof = {:.2}) but agree with the noise and \
                 the stated rig uncertainties (χ²/dof = {:.2}, with their correlations); the rig is counted \
                 once, in type B",
                crate::AXIS_NAMES[c],
                channel.chi2 / channel.dof.max(1) as f64,
                chi2 / channel.dof.max(1) as f64
            ));
        }
        if weighted && let Some(ratio) = birge_ratio(chi2, channel.dof) {
            model.adequate = false;
            for row in &mut channel.covariance {
                for v in row.iter_mut() {
                    *v *= ratio * ratio;
                }
            }
        }
    }
    if !model.adequate {
        selection.push(
            "the thermal model fails its χ² test at 99.9 %: uncertainties scaled by the Birge ratio"
                .to_string(),
        );
    }
    for channel in &mut model.channels {
        let noise = (0..channel.values.len()).map(|k| channel.covariance[k][k].max(0.0).sqrt()).collect();
        channel.budget = vec![(Source::Noise, noise)];
    }
    model.selection = selection;
    add_rig_type_b(data, &shifts, &mut model)?;
    Ok(model)
}

/// What one standard uncertainty of each quantity the plan's `[rig.uncertainty]` states does to
/// every plateau's mean, through `model` at the plateau's temperature; empty when it states none.
fn rig_shifts(data: &Data<'_>, model: &ThermalModel) -> Vec<(Quantity, Vec<Vec3>)> {
    let Some(tolerances) = &data.plan.rig_uncertainty else { return Vec::new() };
    let models: Vec<SensorModel> = data.temperatures.iter().map(|t| model.model_at(*t)).collect();
    quantities(data.plan, tolerances)
        .into_iter()
        .map(|(quantity, u)| {
            let shifts = data
                .plateaus
                .iter()
                .zip(&models)
                .map(|(plateau, fitted)| mean_shift(data.plan, fitted, plateau, quantity, u))
                .collect();
            (quantity, shifts)
        })
        .collect()
}

/// Regressor `r` of `channel` for the element's input `a`: 1, an input axis, or the own axis squared.
fn regressor_value(a: Vec3, r: usize, channel: usize) -> f64 {
    match r {
        0 => 1.0,
        1..=3 => a[r - 1],
        _ => a[channel] * a[channel],
    }
}

/// The χ² of `channel`'s terms fitted by generalized least squares against the means' covariance
/// `C`: each plateau's noise variance, and every rig quantity's shift `s` as `s·sᵀ`. With that `C`
/// it follows χ² with the fit's degrees of freedom (the noise-weighted fit's residuals measured
/// with `C` would not: they are not the ones that minimise it). `None` when `C` cannot be factored.
fn generalized_chi2(
    data: &Data<'_>,
    variances: &[Vec3],
    shifts: &[(Quantity, Vec<Vec3>)],
    terms: &[(usize, usize)],
    channel: usize,
) -> Option<f64> {
    let n = data.plateaus.len();
    let mut covariance =
        DMatrix::<f64>::from_fn(n, n, |i, j| if i == j { variances[i][channel] } else { 0.0 });
    for (_, shift) in shifts {
        let column = DVector::<f64>::from_iterator(n, shift.iter().map(|s| s[channel]));
        covariance.ger(1.0, &column, &column, 1.0);
    }
    let lower = covariance.cholesky()?.l();
    let mut design = DMatrix::<f64>::from_fn(n, terms.len(), |row, column| {
        let (regressor, degree) = terms[column];
        let dt = data.temperatures[row] - data.options.reference_c;
        regressor_value(data.inputs[row][channel], regressor, channel) * dt.powi(degree as i32)
    });
    let target = DVector::<f64>::from_iterator(n, data.plateaus.iter().map(|p| p.mean[channel]));
    // Whitened by C's factor, the problem is ordinary least squares.
    let target = lower.solve_lower_triangular(&target)?;
    design = lower.solve_lower_triangular(&design)?;
    for mut column in design.column_iter_mut() {
        let norm = column.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        column /= norm;
    }
    let solution = design.clone().svd(true, true).solve(&target, 1e-12).ok()?;
    let chi2 = (target - design * solution).norm_squared();
    chi2.is_finite().then_some(chi2)
}

/// The variance the plan's stated misalignment adds to each plateau's mean (each position's own
/// mounting), or `None` when the plan states none.
fn misalignment_variances(data: &Data<'_>, model: &ThermalModel) -> Option<Vec<Vec3>> {
    let tolerances = data.plan.rig_uncertainty.as_ref()?;
    let mounts: Vec<(Quantity, f64)> = quantities(data.plan, tolerances)
        .into_iter()
        .filter(|(q, _)| matches!(q, Quantity::Mount { .. }))
        .collect();
    if mounts.is_empty() {
        return None;
    }
    let induced = data
        .plateaus
        .iter()
        .zip(data.temperatures)
        .map(|(plateau, t)| {
            let fitted = model.model_at(*t);
            let mut sum = [0.0; 3];
            for (quantity, u) in &mounts {
                let shift = mean_shift(data.plan, &fitted, plateau, *quantity, *u);
                for c in 0..3 {
                    sum[c] += shift[c] * shift[c];
                }
            }
            sum
        })
        .collect();
    Some(induced)
}

/// The rig's type B, from the plan's `[rig.uncertainty]` as [`crate::uncertainty::budget`] takes it
/// (radius, element positions, rate, gravity, each position's mounting): one standard uncertainty of
/// each quantity moves every plateau's mean, through the fitted model at that plateau's temperature;
/// the fit is linear in the means, so its sensitivity to the means gives each coefficient's change
/// exactly, and its outer product joins the channel's covariance. Correlations between channels
/// (one radius error moves all three) are not kept: each channel's covariance is its own block.
fn add_rig_type_b(data: &Data<'_>, shifts: &[(Quantity, Vec<Vec3>)], model: &mut ThermalModel) -> Result<()> {
    if shifts.is_empty() {
        return Ok(());
    }
    let sensitivities = [0, 1, 2]
        .map(|c| fit_channel_with_sensitivity(data, &model.degrees, c).map(|(_, sensitivity)| sensitivity));
    let [Ok(x), Ok(y), Ok(z)] = sensitivities else {
        return Err(Error::data("the thermal fit failed when its rig type B was propagated"));
    };
    let sensitivities = [x, y, z];
    let mut sources: Vec<&'static str> = Vec::new();
    // Each source's variance of each value, per channel.
    let mut variances: Vec<(Source, [Vec<f64>; 3])> = Vec::new();
    for &(quantity, ref shifts) in shifts {
        for (c, (channel, sensitivity)) in model.channels.iter_mut().zip(&sensitivities).enumerate() {
            let delta: Vec<f64> = sensitivity
                .iter()
                .map(|row| row.iter().zip(shifts.iter()).map(|(g, shift)| g * shift[c]).sum())
                .collect();
            for (row, dp) in channel.covariance.iter_mut().zip(&delta) {
                for (v, dq) in row.iter_mut().zip(&delta) {
                    *v += dp * dq;
                }
            }
            let source = quantity.source();
            let slot = match variances.iter().position(|(s, _)| *s == source) {
                Some(at) => at,
                None => {
                    variances.push((source, [0, 1, 2].map(|other| vec![0.0; sensitivities[other].len()])));
                    variances.len() - 1
                }
            };
            for (total, d) in variances[slot].1[c].iter_mut().zip(&delta) {
                *total += d * d;
            }
        }
        let key = quantity.source().name();
        if !sources.contains(&key) {
            sources.push(key);
        }
    }
    variances.sort_by_key(|(source, _)| Source::ALL.iter().position(|s| s == source));
    for (source, per_channel) in variances {
        for (channel, variance) in model.channels.iter_mut().zip(per_channel) {
            channel.budget.push((source, variance.iter().map(|v| v.sqrt()).collect()));
        }
    }
    let finite = model.channels.iter().all(|c| c.covariance.iter().flatten().all(|v| v.is_finite()));
    if !finite {
        return Err(Error::data("the thermal model's rig type B overflowed (values too large)"));
    }
    model.selection.push(format!("{RIG_TYPE_B_LINE} {}", sources.join(", ")));
    Ok(())
}

#[derive(Clone, Copy)]
struct Data<'a> {
    plan: &'a Plan,
    plateaus: &'a [Plateau],
    inputs: &'a [[Vec3; 3]],
    temperatures: &'a [f64],
    variances: Option<&'a [Vec3]>,
    options: &'a ThermalOptions,
}

fn distinct_temperatures(temperatures: &[f64]) -> Vec<f64> {
    let mut sorted = temperatures.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mut distinct: Vec<f64> = Vec::new();
    for t in sorted {
        if distinct.last().is_none_or(|last| t - last > SAME_TEMPERATURE_C) {
            distinct.push(t);
        }
    }
    distinct
}

fn temperature_list(temperatures: &[f64]) -> String {
    let shown: Vec<String> =
        temperatures.iter().map(|t| format!("{} °C", crate::session::trimmed(*t, 2))).collect();
    shown.join(", ")
}

fn degree_list(degrees: &[usize; 4], model: ModelKind) -> String {
    let groups = if model == ModelKind::Quadratic { 4 } else { 3 };
    let shown: Vec<String> = (0..groups).map(|g| format!("{} {}", GROUPS[g], degrees[g])).collect();
    shown.join(", ")
}

/// Forward selection of the degrees (see the module documentation).
fn choose_degrees(data: &Data<'_>, most: usize, selection: &mut Vec<String>) -> Result<[usize; 4]> {
    let groups = if data.options.model == ModelKind::Quadratic { 4 } else { 3 };
    let mut degrees = [0; 4];
    let mut current = fit_channels(data, &degrees)?;
    let observations = 3 * data.plateaus.len();
    loop {
        let mut best: Option<(f64, usize, [ChannelThermal; 3], String)> = None;
        for group in 0..groups {
            if degrees[group] >= most.min(MAX_DEGREE) {
                continue;
            }
            let mut trial = degrees;
            trial[group] += 1;
            let Ok(candidate) = fit_channels(data, &trial) else { continue };
            let (chi2_a, _) = totals(&current);
            let (chi2_b, dof_b) = totals(&candidate);
            let added = count(&candidate) - count(&current);
            if dof_b == 0 || added == 0 {
                continue;
            }
            let (score, said) = if data.variances.is_some() {
                let f = ((chi2_a - chi2_b) / added as f64) / (chi2_b / dof_b as f64);
                let critical = f_quantile_999(added, dof_b);
                (
                    f / critical,
                    format!(
                        "F = {} against {} at 99.9 %",
                        crate::session::trimmed(f, 3),
                        crate::session::trimmed(critical, 3)
                    ),
                )
            } else {
                let n = observations as f64;
                let bic = |fit: &[ChannelThermal; 3]| {
                    let (rss, _) = totals(fit);
                    n * (rss / n).max(f64::MIN_POSITIVE).ln() + count(fit) as f64 * n.ln()
                };
                let (before, after) = (bic(&current), bic(&candidate));
                // A score above 1 means the BIC fell.
                (
                    if after < before { 1.0 + (before - after) } else { 0.0 },
                    format!(
                        "BIC {} → {}",
                        crate::session::trimmed(before, 2),
                        crate::session::trimmed(after, 2)
                    ),
                )
            };
            if score > 1.0 && best.as_ref().is_none_or(|b| score > b.0) {
                best = Some((score, group, candidate, said));
            }
        }
        let Some((_, group, candidate, said)) = best else { break };
        degrees[group] += 1;
        selection.push(format!("{} raised to degree {}: {said}", GROUPS[group], degrees[group]));
        current = candidate;
    }
    selection.push(format!("chosen: {}", degree_list(&degrees, data.options.model)));
    Ok(degrees)
}

fn totals(fit: &[ChannelThermal; 3]) -> (f64, usize) {
    (fit.iter().map(|c| c.chi2).sum(), fit.iter().map(|c| c.dof).sum())
}

fn count(fit: &[ChannelThermal; 3]) -> usize {
    fit.iter().map(|c| c.values.len()).sum()
}

fn fit_channels(data: &Data<'_>, degrees: &[usize; 4]) -> Result<[ChannelThermal; 3]> {
    let fits =
        [fit_channel(data, degrees, 0)?, fit_channel(data, degrees, 1)?, fit_channel(data, degrees, 2)?];
    Ok(fits)
}

/// One channel's weighted least squares by SVD of the column-scaled design.
fn fit_channel(data: &Data<'_>, degrees: &[usize; 4], channel: usize) -> Result<ChannelThermal> {
    fit_channel_with_sensitivity(data, degrees, channel).map(|(fit, _)| fit)
}

/// [`fit_channel`], and `∂θ/∂U`: row `k` holds coefficient `k`'s change per unit change of each
/// plateau's mean on this channel (the fit is linear in the means).
fn fit_channel_with_sensitivity(
    data: &Data<'_>,
    degrees: &[usize; 4],
    channel: usize,
) -> Result<(ChannelThermal, Vec<Vec<f64>>)> {
    let regressors = if data.options.model == ModelKind::Quadratic { 5 } else { 4 };
    let terms: Vec<(usize, usize)> =
        (0..regressors).flat_map(|r| (0..=degrees[group_of(r, channel)]).map(move |d| (r, d))).collect();
    let rows = data.plateaus.len();
    let width = terms.len();
    if rows <= width {
        return Err(Error::data(format!(
            "the thermal model has {width} parameters per channel and only {rows} plateaus: no redundancy"
        )));
    }
    let mut design = DMatrix::<f64>::zeros(rows, width);
    let mut target = DVector::<f64>::zeros(rows);
    for row in 0..rows {
        let a = data.inputs[row][channel];
        let dt = data.temperatures[row] - data.options.reference_c;
        let weight = data.variances.map_or(1.0, |v| 1.0 / v[row][channel]);
        let root = weight.sqrt();
        for (column, &(regressor, degree)) in terms.iter().enumerate() {
            design[(row, column)] = root * regressor_value(a, regressor, channel) * dt.powi(degree as i32);
        }
        target[row] = root * data.plateaus[row].mean[channel];
    }
    let scales: Vec<f64> = (0..width).map(|c| design.column(c).norm()).collect();
    if scales.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(Error::data("a thermal term never varies in the data: its coefficient is undetermined"));
    }
    for (c, scale) in scales.iter().enumerate() {
        design.column_mut(c).scale_mut(1.0 / scale);
    }
    let svd = design.clone().svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
        return Err(Error::data("the thermal fit's decomposition failed"));
    };
    let largest = svd.singular_values.max();
    if svd.singular_values.iter().any(|s| s.is_nan() || *s <= 1e-10 * largest) {
        return Err(Error::data(
            "the thermal model's terms cannot be told apart in this data (its design is rank deficient): \
             more temperatures or orientations are needed",
        ));
    }
    let projected = u.transpose() * &target;
    let mut solution = DVector::<f64>::zeros(width);
    for k in 0..width {
        solution += v_t.row(k).transpose() * (projected[k] / svd.singular_values[k]);
    }
    let residual = &target - &design * &solution;
    let chi2 = residual.norm_squared();
    let dof = rows - width;
    let mut covariance = vec![vec![0.0; width]; width];
    let scatter = if data.variances.is_some() { 1.0 } else { chi2 / dof as f64 };
    for p in 0..width {
        for q in 0..width {
            let mut sum = 0.0;
            for k in 0..width {
                sum += v_t[(k, p)] * v_t[(k, q)] / (svd.singular_values[k] * svd.singular_values[k]);
            }
            covariance[p][q] = sum * scatter / (scales[p] * scales[q]);
        }
    }
    let values: Vec<f64> = (0..width).map(|k| solution[k] / scales[k]).collect();
    if !values.iter().chain(covariance.iter().flatten()).all(|v| v.is_finite()) || !chi2.is_finite() {
        return Err(Error::data("the thermal fit gave a value that is not finite"));
    }
    let sensitivity = (0..width)
        .map(|p| {
            (0..rows)
                .map(|row| {
                    let root = data.variances.map_or(1.0, |v| v[row][channel].recip().sqrt());
                    let through: f64 =
                        (0..width).map(|k| v_t[(k, p)] * u[(row, k)] / svd.singular_values[k]).sum();
                    through * root / scales[p]
                })
                .collect()
        })
        .collect();
    Ok((ChannelThermal { terms, values, covariance, chi2, dof, budget: Vec::new() }, sensitivity))
}

/// A linear thermal model written out by hand for the exporters' tests: the bias of every channel
/// `2.5 V + 1 mV/°C·(T − 25 °C)`, `K = 0.5 V/g` on the diagonal, over −20 to 70 °C, with a covariance
/// that correlates each bias's two coefficients.
#[cfg(test)]
pub(crate) fn example_model() -> ThermalModel {
    let channel = |c: usize| {
        let mut values = vec![2.5, 1e-3, 0.0, 0.0, 0.0];
        values[2 + c] = 0.5;
        let mut covariance = vec![vec![0.0; 5]; 5];
        for (k, row) in covariance.iter_mut().enumerate() {
            row[k] = [1e-10, 1e-14, 1e-12, 1e-12, 1e-12][k];
        }
        covariance[0][1] = 5e-13;
        covariance[1][0] = 5e-13;
        ChannelThermal {
            terms: vec![(0, 0), (0, 1), (1, 0), (2, 0), (3, 0)],
            values,
            covariance,
            chi2: 10.0,
            dof: 13,
            budget: Vec::new(),
        }
    };
    ThermalModel {
        reference_c: 25.0,
        range_c: (-20.0, 70.0),
        temperatures_c: vec![-20.0, 25.0, 70.0],
        model: ModelKind::Linear,
        degrees: [1, 0, 0, 0],
        channels: [channel(0), channel(1), channel(2)],
        weighted: true,
        adequate: true,
        selection: vec!["bias raised to degree 1: F = 900 against 11 at 99.9 %".to_string()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::tumble6;
    use crate::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_at_temperatures};

    /// A parameter at a temperature is its polynomial, with `u² = Σ_pq g_p·Σ_pq·g_q` (GUM, JCGM 100
    /// eq. 13), written out here for a degree-1 bias; the padded polynomial holds zero above it.
    #[test]
    fn a_parameter_at_a_temperature_and_its_uncertainty() {
        let model = example_model();
        let (value, u) = model.parameter_at(1, 0, 45.0).unwrap();
        assert!((value - (2.5 + 1e-3 * 20.0)).abs() < 1e-15, "{value}");
        let expected = (1e-10 + 20.0 * 20.0 * 1e-14 + 2.0 * 20.0 * 5e-13f64).sqrt();
        assert!((u - expected).abs() < 1e-18, "{u} vs {expected}");
        assert_eq!(model.parameter_at(1, 0, 25.0), Some((2.5, 1e-5)));
        assert_eq!(model.polynomial(2, 0), [2.5, 1e-3, 0.0, 0.0]);
        assert_eq!(model.polynomial(2, 3), [0.5, 0.0, 0.0, 0.0]);
        assert_eq!(model.parameter_at(0, 4, 25.0), None, "a linear model has no second-order term");
        let statement = model.uncertainty_statement();
        assert!(statement.starts_with("type A from the thermal fit's covariance"), "{statement}");
        // The example has no breakdown, as a file written before the rig's type B was propagated.
        assert!(
            statement.contains("the rig's type B is not included (this calibration was made before"),
            "{statement}"
        );
        let mut fresh = model.clone();
        fresh.channels.iter_mut().for_each(|c| c.budget = vec![(Source::Noise, vec![0.0; c.values.len()])]);
        assert!(fresh.uncertainty_statement().contains("no rig type B is included"));
        assert_eq!(model.rig_type_b_sources(), None);
        assert_eq!(model.temperature_sensor_k(), None);
        let mut sensed = model.clone();
        sensed.selection.push(format!("{TEMPERATURE_SENSOR_LINE} 0.5 K"));
        assert_eq!(sensed.temperature_sensor_k(), Some("0.5"));
        assert!(
            sensed.uncertainty_statement().contains("with the temperature sensor's 0.5 K to first order")
        );
        sensed.selection.push(format!("{RIG_TYPE_B_LINE} radius, alignment"));
        assert_eq!(sensed.rig_type_b_sources(), Some("radius, alignment"));
        assert!(sensed.uncertainty_statement().contains("and the rig's type B (radius, alignment)"));
    }

    /// A linear sensor whose bias rises 1 mV/°C on every channel: at three temperatures the bias
    /// comes out degree 1 with that slope, the rest degree 0; at one temperature a slope is refused.
    #[test]
    fn a_bias_slope_is_found_and_one_temperature_refuses_a_slope() {
        let plan = tumble6();
        // Means of 1000 samples of σ = 1 mV.
        let noise = PlateauNoise { std: [1e-3; 3], count: 1000, seed: 1 };
        let model_at = |t: f64| {
            SensorModel::linear(
                [2.5 + 1e-3 * (t - 25.0); 3],
                [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]],
            )
        };
        let plateaus = noisy_plateaus_at_temperatures(
            &plan,
            model_at,
            &[-20.0, 25.0, 70.0],
            Physics::PerElement,
            &noise,
        )
        .unwrap();
        let thermal = fit(&plan, &plateaus, &ThermalOptions::default()).unwrap();
        assert_eq!(thermal.degrees, [1, 0, 0, 0], "{:?}", thermal.selection);
        let (slope, _) = thermal.coefficient(0, 0, 1).unwrap();
        assert!((slope - 1e-3).abs() < 1e-6, "{slope}");
        let at_25: Vec<Plateau> =
            plateaus.iter().filter(|p| p.temperature_c == Some(25.0)).cloned().collect();
        let options = ThermalOptions { degrees: Some([1, 0, 0, 0]), ..ThermalOptions::default() };
        let error = fit(&plan, &at_25, &options).unwrap_err().to_string();
        assert!(error.contains("25 °C cannot determine a degree-1 polynomial of the bias"), "{error}");
        let mut missing = plateaus.clone();
        missing[2].temperature_c = None;
        let error = fit(&plan, &missing, &ThermalOptions::default()).unwrap_err().to_string();
        assert!(error.contains("plateau 3") && error.contains("no temperature"), "{error}");
    }

    /// The front ends' settings: 25 °C by default, the quadratic model only when fixed quadratic, and
    /// a reference temperature outside the physical bounds refused by name.
    #[test]
    fn settings_map_to_thermal_options() {
        let options = ThermalOptions::of_settings(None, ModelChoice::Auto).unwrap();
        assert_eq!(options, ThermalOptions::default());
        let quadratic = ThermalOptions::of_settings(Some(-10.5), ModelChoice::Fixed(ModelKind::Quadratic));
        assert_eq!(quadratic.unwrap().model, ModelKind::Quadratic);
        assert_eq!(quadratic_or_linear(ModelChoice::Fixed(ModelKind::Linear)), ModelKind::Linear);
        for bad in [f64::NAN, -300.0, 1e4] {
            let error = ThermalOptions::of_settings(Some(bad), ModelChoice::Auto).unwrap_err().to_string();
            assert!(error.contains("reference temperature"), "{bad}: {error}");
        }
    }

    fn quadratic_or_linear(model: ModelChoice) -> ModelKind {
        ThermalOptions::of_settings(Some(20.0), model).unwrap().model
    }
}
