//! The uncertainty budget of a calibration (GUM, JCGM 100:2008): type A from the plateau noise, type B
//! from the rig's stated tolerances ([`RigUncertainty`]), combined into one full covariance.
//!
//! # Method
//!
//! Every solver (lsq, both models; paper; ferraris) is linear in the plateau means for a given plan,
//! so its sensitivity to the means, `J_U = ∂θ/∂U`, is found by re-fitting the same plateaus with one
//! mean moved at a time. Then:
//!
//! - **Type A**: `J_U·diag(var)·J_Uᵀ`, with `var = s²/n` of each plateau mean; without deviations and
//!   counts, each channel's residual variance.
//! - **Type B**: each rig quantity `q` (the radius R0; each component of each element's offset; the
//!   rate scale, one systematic value; the local g; and per position three mounting angles) moves
//!   the specific force every element senses. [`specific_force`] gives it under a perturbed rig,
//!   with the same full-vector formula as [`Plan::element_inputs_at_rate`] after rotating the
//!   position's frame. The fitted model turns the change into a change of the means, `∂U/∂q`, and
//!   the estimator's sensitivity is `J_q = J_U·∂U/∂q`, the change a re-fit of the perturbed
//!   plateaus gives with the nominal plan. `u_B² = Σ_q J_q·u_q²·J_qᵀ` (the quantities independent).
//! - **Misalignment is not counted twice**: a per-position mounting error moves each plateau's
//!   input like input noise, so a correct model's residuals exceed the sample noise. The χ² test
//!   here adds the variance the stated misalignment induces in each mean; only a channel that still
//!   fails has its type A scaled by its Birge ratio (the solver's own Birge scaling is not used).
//! - **The paper's closed form** ignores the per-element inputs off its abscissa; its bias on the
//!   fitted sensor is estimated by running it on the means lsq's per-element model predicts, and
//!   enters as one more (fully correlated) source of the size of that bias.
//!
//! With no `[rig.uncertainty]` in the plan the budget is [`Scope::TypeAOnly`] and every output says
//! [`TYPE_A_ONLY`]. The Monte Carlo check (JCGM 101) in the tests verifies the coverage on campaigns
//! from an independent kinematic generator.

// Loops over axes and parameters index several arrays at once, as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::plan::{Position, Rig, RigUncertainty};
use crate::solve::{ModelChoice, ModelKind, Solution, SolveOptions, Uncertainty, calibrate, lsq};
use crate::{AXIS_NAMES, Error, Plan, Plateau, Result, SensorModel, Vec3};

/// What every output shows next to the numbers when the plan states no rig tolerances.
pub const TYPE_A_ONLY: &str = "type A only: the rig's uncertainties are not stated";
/// The coverage factor of the expanded uncertainties (about 95% for a normal distribution).
pub const COVERAGE_FACTOR: f64 = 2.0;

/// A source of uncertainty in the budget.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    Noise,
    Radius,
    ElementPositions,
    Rate,
    Alignment,
    Gravity,
    ClosedFormBias,
}

impl Source {
    pub const ALL: [Source; 7] = [
        Source::Noise,
        Source::Radius,
        Source::ElementPositions,
        Source::Rate,
        Source::Alignment,
        Source::Gravity,
        Source::ClosedFormBias,
    ];

    /// The key used in files.
    pub fn name(self) -> &'static str {
        match self {
            Source::Noise => "noise",
            Source::Radius => "radius",
            Source::ElementPositions => "element_positions",
            Source::Rate => "rate",
            Source::Alignment => "alignment",
            Source::Gravity => "gravity",
            Source::ClosedFormBias => "closed_form_bias",
        }
    }

    /// A heading for tables.
    pub fn title(self) -> &'static str {
        match self {
            Source::Noise => "noise (type A)",
            Source::Radius => "radius",
            Source::ElementPositions => "element positions",
            Source::Rate => "rate",
            Source::Alignment => "alignment",
            Source::Gravity => "gravity",
            Source::ClosedFormBias => "closed-form bias",
        }
    }

    pub fn parse(text: &str) -> Option<Source> {
        Source::ALL.into_iter().find(|s| s.name() == text)
    }
}

/// What the budget covers.
#[derive(Debug, Clone, PartialEq)]
pub enum Scope {
    /// The plan states no rig tolerances: noise only.
    TypeAOnly,
    /// Type A and the stated rig quantities (their plan keys).
    TypeAAndB { stated: Vec<String> },
}

impl Scope {
    /// The sentence outputs print next to the numbers.
    pub fn statement(&self) -> String {
        match self {
            Scope::TypeAOnly => TYPE_A_ONLY.to_string(),
            Scope::TypeAAndB { stated } => {
                format!("type A and type B: noise and the rig's stated uncertainties ({})", stated.join(", "))
            }
        }
    }
}

/// One source's share: its standard uncertainty per parameter (k = 1) and its covariance.
#[derive(Debug, Clone, PartialEq)]
pub struct Contribution {
    pub source: Source,
    pub standard: Vec<f64>,
    pub covariance: Vec<Vec<f64>>,
}

/// The full budget of one calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct UncertaintyBudget {
    /// Parameter names in lsq's order (`U0x, k_xx, k_yx, k_zx, [k2_x,] U0y, ...`).
    pub parameter_names: Vec<String>,
    /// The estimates in the same order.
    pub values: Vec<f64>,
    /// Combined covariance, k = 1.
    pub covariance: Vec<Vec<f64>>,
    /// Per source, in the order of [`Source::ALL`]; sources that do not apply are left out.
    pub contributions: Vec<Contribution>,
    pub scope: Scope,
    pub coverage_factor: f64,
    /// What the propagation found (χ² with the misalignment, Birge scaling...).
    pub notes: Vec<String>,
}

impl UncertaintyBudget {
    /// Combined standard uncertainty (k = 1) per parameter.
    pub fn standard(&self) -> Vec<f64> {
        (0..self.covariance.len()).map(|i| self.covariance[i][i].max(0.0).sqrt()).collect()
    }

    /// Expanded uncertainty (k = [`UncertaintyBudget::coverage_factor`]) per parameter.
    pub fn expanded(&self) -> Vec<f64> {
        self.standard().iter().map(|u| u * self.coverage_factor).collect()
    }

    /// The combined standard uncertainties in the layout of the model.
    pub fn as_uncertainty(&self) -> Uncertainty {
        let width = self.values.len() / 3;
        let standard = self.standard();
        let mut u = Uncertainty { bias: [0.0; 3], matrix: [[0.0; 3]; 3], second_order: None };
        let mut k2 = [0.0; 3];
        for c in 0..3 {
            let base = c * width;
            u.bias[c] = standard.get(base).copied().unwrap_or(0.0);
            for m in 0..3 {
                u.matrix[c][m] = standard.get(base + 1 + m).copied().unwrap_or(0.0);
            }
            if width == 5 {
                k2[c] = standard.get(base + 4).copied().unwrap_or(0.0);
            }
        }
        if width == 5 {
            u.second_order = Some(k2);
        }
        u
    }

    pub fn contribution(&self, source: Source) -> Option<&Contribution> {
        self.contributions.iter().find(|c| c.source == source)
    }
}

/// Parameters of a model in lsq's order.
pub fn parameter_vector(model: &SensorModel, kind: ModelKind) -> Vec<f64> {
    let k2 = model.second_order.unwrap_or([0.0; 3]);
    let mut out = Vec::with_capacity(15);
    for c in 0..3 {
        out.push(model.bias[c]);
        out.extend_from_slice(&model.matrix[c]);
        if kind == ModelKind::Quadratic {
            out.push(k2[c]);
        }
    }
    out
}

/// The rig as it may really have been: every quantity of [`RigUncertainty`] as a value.
#[derive(Debug, Clone, PartialEq)]
pub struct RigState {
    /// R0 (m); unused on a gravity rig.
    pub radius_m: f64,
    /// Element offsets (m).
    pub element_positions_m: [Vec3; 3],
    /// The true rate over the nominal one.
    pub rate_scale: f64,
    /// The true local g over the plan's.
    pub gravity_scale: f64,
}

impl RigState {
    /// The plan's nominal rig.
    pub fn nominal(plan: &Plan) -> RigState {
        match &plan.rig {
            Rig::Centrifuge(c) => RigState {
                radius_m: c.radius_m,
                element_positions_m: c.element_positions_m,
                rate_scale: 1.0,
                gravity_scale: 1.0,
            },
            Rig::GravityField { .. } => RigState {
                radius_m: 0.0,
                element_positions_m: [[0.0; 3]; 3],
                rate_scale: 1.0,
                gravity_scale: 1.0,
            },
        }
    }
}

/// `ω²` (rad²/s²) the rig nominally turned at for a plateau: its measured rate, else its set point at
/// the plan's radius and g.
pub fn nominal_omega_squared(plan: &Plan, plateau: &Plateau) -> f64 {
    match (&plan.rig, plateau.omega_rad_s) {
        (Rig::Centrifuge(_), Some(omega)) => omega * omega,
        (Rig::Centrifuge(c), None) => plateau.set_g * c.gravity_m_s2 / c.radius_m,
        (Rig::GravityField { .. }, _) => 0.0,
    }
}

/// Rotation matrix of the small-angle vector `angles` (rad, about the sensor's x, y, z), by Rodrigues'
/// formula.
pub fn rotation(angles: Vec3) -> [[f64; 3]; 3] {
    let theta = (angles[0] * angles[0] + angles[1] * angles[1] + angles[2] * angles[2]).sqrt();
    let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if theta == 0.0 || !theta.is_finite() {
        return r;
    }
    let k = [angles[0] / theta, angles[1] / theta, angles[2] / theta];
    let (s, c) = theta.sin_cos();
    let cross = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    for i in 0..3 {
        for j in 0..3 {
            let kk = k[i] * k[j] - if i == j { 1.0 } else { 0.0 };
            r[i][j] += s * cross[i][j] + (1.0 - c) * kk;
        }
    }
    r
}

/// Specific force (g of the plan, sensor frame) at each element in `position`, on the rig `state`
/// turning at `rate_scale²·omega_squared`, with the mount turned by the small angles `mount` (rad,
/// about the sensor's x, y, z).
///
/// The mount's rotation `R` turns the lab's directions, seen from the sensor, into `Rᵀ·ê_in` and
/// `Rᵀ·ê_up`; then the formula of [`Plan::element_inputs_at_rate`]:
/// `ω²·(R0·ê_in − p_h)/g + (g_true/g)·ê_up`, `p_h` the part of the offset across `ê_up`. At the
/// nominal state and no rotation it is exactly `element_inputs_at_rate`.
pub fn specific_force(
    plan: &Plan,
    state: &RigState,
    position: &Position,
    omega_squared: f64,
    mount: Vec3,
) -> [Vec3; 3] {
    let r = rotation(mount);
    let turn = |v: Vec3| -> Vec3 {
        // Rᵀ·v
        [
            r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
            r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
            r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
        ]
    };
    let up = turn(position.up.unit());
    let gravity = [up[0] * state.gravity_scale, up[1] * state.gravity_scale, up[2] * state.gravity_scale];
    match (&plan.rig, position.toward_centre) {
        (Rig::Centrifuge(c), Some(toward)) => {
            let inward = turn(toward.unit());
            let per_g = omega_squared * state.rate_scale * state.rate_scale / c.gravity_m_s2;
            let mut inputs = [[0.0; 3]; 3];
            for (element, input) in inputs.iter_mut().enumerate() {
                let p = state.element_positions_m[element];
                let along_up = p[0] * up[0] + p[1] * up[1] + p[2] * up[2];
                for k in 0..3 {
                    let horizontal = p[k] - along_up * up[k];
                    input[k] = per_g * (state.radius_m * inward[k] - horizontal) + gravity[k];
                }
            }
            inputs
        }
        _ => [gravity, gravity, gravity],
    }
}

/// One rig quantity the budget perturbs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Quantity {
    Radius,
    Element { element: usize, axis: usize },
    Rate,
    Gravity,
    Mount { position: usize, axis: usize },
}

impl Quantity {
    pub(crate) fn source(self) -> Source {
        match self {
            Quantity::Radius => Source::Radius,
            Quantity::Element { .. } => Source::ElementPositions,
            Quantity::Rate => Source::Rate,
            Quantity::Gravity => Source::Gravity,
            Quantity::Mount { .. } => Source::Alignment,
        }
    }
}

/// The quantities a plan's stated tolerances cover, each with its standard uncertainty (in the units
/// [`perturbed_inputs`] takes: m, relative, rad).
pub(crate) fn quantities(plan: &Plan, tolerances: &RigUncertainty) -> Vec<(Quantity, f64)> {
    let mut out = Vec::new();
    let centrifuge = matches!(plan.rig, Rig::Centrifuge(_));
    if centrifuge {
        if let Some(u) = tolerances.radius_m.filter(|u| *u > 0.0) {
            out.push((Quantity::Radius, u));
        }
        if let Some(u) = tolerances.element_positions_m.filter(|u| *u > 0.0) {
            for element in 0..3 {
                for axis in 0..3 {
                    out.push((Quantity::Element { element, axis }, u));
                }
            }
        }
        if let Some(u) = tolerances.rate_rel.filter(|u| *u > 0.0) {
            out.push((Quantity::Rate, u));
        }
    }
    if let Some(u) = tolerances.gravity_rel.filter(|u| *u > 0.0) {
        out.push((Quantity::Gravity, u));
    }
    if let Some(u) = tolerances.alignment_deg.filter(|u| *u > 0.0) {
        for position in 0..plan.positions.len() {
            for axis in 0..3 {
                out.push((Quantity::Mount { position, axis }, u.to_radians()));
            }
        }
    }
    out
}

/// Inputs of `plateau` with `quantity` moved by `delta` from the nominal rig.
fn perturbed_inputs(plan: &Plan, plateau: &Plateau, quantity: Quantity, delta: f64) -> [Vec3; 3] {
    let mut state = RigState::nominal(plan);
    let mut mount = [0.0; 3];
    match quantity {
        Quantity::Radius => state.radius_m += delta,
        Quantity::Element { element, axis } => state.element_positions_m[element][axis] += delta,
        Quantity::Rate => state.rate_scale += delta,
        Quantity::Gravity => state.gravity_scale += delta,
        Quantity::Mount { position, axis } => {
            if plateau.position == position {
                mount[axis] = delta;
            }
        }
    }
    match plan.positions.get(plateau.position) {
        Some(position) => specific_force(plan, &state, position, nominal_omega_squared(plan, plateau), mount),
        None => [[0.0; 3]; 3],
    }
}

/// `∂U/∂q·u_q` for every used plateau and channel: how far one standard uncertainty of `quantity`
/// moves each mean, through the fitted `model`.
fn mean_shifts(
    plan: &Plan,
    model: &SensorModel,
    plateaus: &[Plateau],
    quantity: Quantity,
    u: f64,
) -> Vec<Vec3> {
    plateaus.iter().map(|plateau| mean_shift(plan, model, plateau, quantity, u)).collect()
}

/// How far one standard uncertainty `u` of `quantity` moves `plateau`'s mean through `model`
/// (central difference over ±u); zero for another position's misalignment.
pub(crate) fn mean_shift(
    plan: &Plan,
    model: &SensorModel,
    plateau: &Plateau,
    quantity: Quantity,
    u: f64,
) -> Vec3 {
    if let Quantity::Mount { position, .. } = quantity
        && plateau.position != position
    {
        return [0.0; 3];
    }
    let plus = model.output_per_element(&perturbed_inputs(plan, plateau, quantity, u));
    let minus = model.output_per_element(&perturbed_inputs(plan, plateau, quantity, -u));
    [(plus[0] - minus[0]) / 2.0, (plus[1] - minus[1]) / 2.0, (plus[2] - minus[2]) / 2.0]
}

/// The plateaus a solution used (those it left out, saturated or excluded, dropped), and the options
/// for re-fitting them the same way: the model it chose, no screening, no outlier search.
fn used_plateaus(
    plateaus: &[Plateau],
    solution: &Solution,
    options: &SolveOptions,
    kind: ModelKind,
) -> (Vec<Plateau>, SolveOptions) {
    let left_out = |i: usize| {
        solution.saturated.contains(&i) || solution.calibration.fit.excluded.iter().any(|e| e.plateau == i)
    };
    let used = plateaus.iter().enumerate().filter(|(i, _)| !left_out(*i)).map(|(_, p)| p.clone()).collect();
    let refit = SolveOptions {
        model: ModelChoice::Fixed(kind),
        rails: None,
        outlier_threshold: None,
        exclude: Vec::new(),
        ..options.clone()
    };
    (used, refit)
}

/// `∂θ/∂U`: column `3·j + c` is the change of every parameter per unit change of plateau `j`'s mean on
/// channel `c`. lsq's comes from its weighted pseudo-inverse ([`lsq::mean_sensitivity`]), the others'
/// from [`finite_difference_sensitivity`].
fn mean_sensitivity(
    plan: &Plan,
    plateaus: &[Plateau],
    options: &SolveOptions,
    kind: ModelKind,
) -> Result<Vec<Vec<f64>>> {
    match options.method {
        crate::solve::Method::Lsq if !plan.is_free() => lsq::mean_sensitivity(plan, plateaus, kind, options),
        _ => finite_difference_sensitivity(plan, plateaus, options, kind),
    }
}

/// `∂θ/∂U` by one-sided differences of re-fits. The estimators are linear in the means, so a
/// one-sided difference is exact up to rounding (the test `type_a_only_matches_the_lsq_covariance`
/// checks it against lsq's covariance).
fn finite_difference_sensitivity(
    plan: &Plan,
    plateaus: &[Plateau],
    options: &SolveOptions,
    kind: ModelKind,
) -> Result<Vec<Vec<f64>>> {
    // lsq's own fit, without its diagnostics: a moved mean fails the χ² test, and the search for a
    // missing term it then starts is most of a calibration's cost. The closed forms are cheap.
    let model_of = |plateaus: &[Plateau]| -> Result<SensorModel> {
        match options.method {
            crate::solve::Method::Lsq if !plan.is_free() => lsq::fitted_model(plan, plateaus, kind, options),
            _ => Ok(calibrate(plan, plateaus, options)?.calibration.model),
        }
    };
    let base = parameter_vector(&model_of(plateaus)?, kind);
    let mut work = plateaus.to_vec();
    let mut columns = Vec::with_capacity(3 * plateaus.len());
    for j in 0..plateaus.len() {
        for c in 0..3 {
            let original = work[j].mean[c];
            let step = 1e-3 * (1.0 + original.abs());
            work[j].mean[c] = original + step;
            let moved = parameter_vector(&model_of(&work)?, kind);
            work[j].mean[c] = original;
            columns.push(moved.iter().zip(&base).map(|(a, b)| (a - b) / step).collect());
        }
    }
    Ok(columns)
}

fn outer(a: &[f64]) -> Vec<Vec<f64>> {
    a.iter().map(|x| a.iter().map(|y| x * y).collect()).collect()
}

fn add_into(total: &mut [Vec<f64>], part: &[Vec<f64>]) {
    for (row, other) in total.iter_mut().zip(part) {
        for (v, w) in row.iter_mut().zip(other) {
            *v += w;
        }
    }
}

/// `J_U·shift`: the parameter change for a change of every mean.
fn apply(columns: &[Vec<f64>], shifts: &[Vec3], width: usize) -> Vec<f64> {
    let mut out = vec![0.0; width];
    for (j, shift) in shifts.iter().enumerate() {
        for (c, s) in shift.iter().enumerate() {
            if *s == 0.0 {
                continue;
            }
            if let Some(column) = columns.get(3 * j + c) {
                for (o, g) in out.iter_mut().zip(column) {
                    *o += g * s;
                }
            }
        }
    }
    out
}

/// The uncertainty budget of `solution`, which [`calibrate`] made from `plan`, `plateaus` and
/// `options`. Its rig part comes from `plan.rig_uncertainty`.
pub fn budget(
    plan: &Plan,
    plateaus: &[Plateau],
    solution: &Solution,
    options: &SolveOptions,
) -> Result<UncertaintyBudget> {
    let kind = solution.calibration.model_kind();
    let (used, refit) = used_plateaus(plateaus, solution, options, kind);
    let names = lsq::parameter_names(kind);
    let width = names.len();
    let nominal = calibrate(plan, &used, &refit)?;
    let model = nominal.calibration.model.clone();
    let values = parameter_vector(&model, kind);
    let columns = mean_sensitivity(plan, &used, &refit, kind)?;
    let mut notes = Vec::new();

    // Variances of the means: the plateaus' own, else each channel's residual scatter.
    let usable = |p: &Plateau| p.variance_of_mean().filter(|v| v.iter().all(|x| x.is_normal()));
    let known: Option<Vec<Vec3>> = used.iter().map(usable).collect();
    // The consistent per-element fit (lsq) whose residuals the χ² test judges.
    let check_options = SolveOptions { method: crate::solve::Method::Lsq, ..refit.clone() };
    let check = calibrate(plan, &used, &check_options)?;
    let per_channel_width = width / 3;
    let dof = used.len().saturating_sub(per_channel_width);
    let mut variances: Vec<Vec3> = match &known {
        Some(v) => v.clone(),
        None => {
            if dof == 0 {
                return Err(Error::data(
                    "the plateaus carry no standard deviations and the fit has no spare degrees of freedom: \
                     the noise cannot be estimated",
                ));
            }
            let mut s2 = [0.0; 3];
            for r in &check.residuals {
                for c in 0..3 {
                    s2[c] += r.residual[c] * r.residual[c] / dof as f64;
                }
            }
            notes.push(
                "the plateaus carry no standard deviations: type A comes from the residual scatter"
                    .to_string(),
            );
            vec![s2; used.len()]
        }
    };

    let tolerances = plan.rig_uncertainty.clone().unwrap_or_default();
    let stated: Vec<String> = tolerances.stated().iter().map(|(k, _)| k.to_string()).collect();
    let quantities = quantities(plan, &tolerances);
    let mut by_source: Vec<(Source, Vec<Vec<f64>>)> = Vec::new();
    let mut induced = vec![[0.0; 3]; used.len()];
    for (quantity, u) in &quantities {
        let shifts = mean_shifts(plan, &model, &used, *quantity, *u);
        if let Quantity::Mount { .. } = quantity {
            for (v, s) in induced.iter_mut().zip(&shifts) {
                for c in 0..3 {
                    v[c] += s[c] * s[c];
                }
            }
        }
        let delta = apply(&columns, &shifts, width);
        let part = outer(&delta);
        match by_source.iter_mut().find(|(s, _)| *s == quantity.source()) {
            Some((_, total)) => add_into(total, &part),
            None => by_source.push((quantity.source(), part)),
        }
    }

    // The χ² test with the misalignment's induced variance in the weights.
    if known.is_some() && dof > 0 {
        for c in 0..3 {
            let mut chi2 = 0.0;
            let mut chi2_noise = 0.0;
            for (r, (var, extra)) in check.residuals.iter().zip(variances.iter().zip(&induced)) {
                chi2 += r.residual[c] * r.residual[c] / (var[c] + extra[c]);
                chi2_noise += r.residual[c] * r.residual[c] / var[c];
            }
            let limit = crate::solve::support::chi2_quantile_999(dof);
            let axis = AXIS_NAMES[c];
            if chi2 > limit {
                let factor = chi2 / dof as f64;
                for v in variances.iter_mut() {
                    v[c] *= factor;
                }
                notes.push(format!(
                    "channel {axis}: the residuals exceed the noise{} (χ²/dof = {:.2} > {:.2}, the 99.9% \
                     limit); its type A is scaled by the Birge ratio {:.2}",
                    if quantities.iter().any(|(q, _)| matches!(q, Quantity::Mount { .. })) {
                        " and the stated misalignment"
                    } else {
                        ""
                    },
                    factor,
                    limit / dof as f64,
                    factor.sqrt()
                ));
            } else if chi2_noise > limit {
                notes.push(format!(
                    "channel {axis}: the residuals exceed the noise alone (χ²/dof = {:.2}) but agree with the \
                     noise and the stated misalignment (χ²/dof = {:.2}); the misalignment is counted once, in \
                     type B",
                    chi2_noise / dof as f64,
                    chi2 / dof as f64
                ));
            }
        }
    }

    // Type A.
    let mut type_a = vec![vec![0.0; width]; width];
    for (j, var) in variances.iter().enumerate() {
        for c in 0..3 {
            let Some(column) = columns.get(3 * j + c) else { continue };
            for p in 0..width {
                if column[p] == 0.0 {
                    continue;
                }
                for q in 0..width {
                    type_a[p][q] += column[p] * column[q] * var[c];
                }
            }
        }
    }
    let mut contributions = vec![contribution(Source::Noise, type_a)];
    for source in Source::ALL {
        if let Some((_, covariance)) = by_source.iter().find(|(s, _)| *s == source) {
            contributions.push(contribution(source, covariance.clone()));
        }
    }

    // The closed form's bias on this sensor.
    if options.method == crate::solve::Method::Paper {
        let truth = &check.calibration.model;
        let predicted: Vec<Plateau> = used
            .iter()
            .map(|p| Plateau { mean: truth.output_per_element(&plan.plateau_inputs(p)), ..p.clone() })
            .collect();
        let closed = calibrate(plan, &predicted, &refit)?;
        let bias: Vec<f64> = parameter_vector(&closed.calibration.model, kind)
            .iter()
            .zip(parameter_vector(truth, kind))
            .map(|(a, b)| a - b)
            .collect();
        contributions.push(contribution(Source::ClosedFormBias, outer(&bias)));
        notes.push(
            "the paper's closed form ignores the inputs off its abscissa; its bias on this sensor (estimated \
             from the per-element model) is counted as one more source"
                .to_string(),
        );
    }

    let mut covariance = vec![vec![0.0; width]; width];
    for part in &contributions {
        add_into(&mut covariance, &part.covariance);
    }
    if !covariance.iter().flatten().chain(&values).all(|v| v.is_finite()) {
        return Err(Error::data("the uncertainty propagation overflowed (values too large)"));
    }
    let scope = if quantities.is_empty() { Scope::TypeAOnly } else { Scope::TypeAAndB { stated } };
    Ok(UncertaintyBudget {
        parameter_names: names,
        values,
        covariance,
        contributions,
        scope,
        coverage_factor: COVERAGE_FACTOR,
        notes,
    })
}

fn contribution(source: Source, covariance: Vec<Vec<f64>>) -> Contribution {
    let standard = (0..covariance.len()).map(|i| covariance[i][i].max(0.0).sqrt()).collect();
    Contribution { source, standard, covariance }
}

/// The model of a budget's parameter vector (lsq's order).
pub fn model_of(values: &[f64]) -> Option<SensorModel> {
    let width = match values.len() {
        12 => 4,
        15 => 5,
        _ => return None,
    };
    let mut model = SensorModel::linear([0.0; 3], [[0.0; 3]; 3]);
    let mut k2 = [0.0; 3];
    for c in 0..3 {
        model.bias[c] = values[c * width];
        model.matrix[c] = [values[c * width + 1], values[c * width + 2], values[c * width + 3]];
        if width == 5 {
            k2[c] = values[c * width + 4];
        }
    }
    if width == 5 {
        model.second_order = Some(k2);
    }
    Some(model)
}

/// Standard uncertainty (g, k = 1) of each axis of a compensated reading of the specific force
/// `input` (g, every element), from the calibration's parameter covariance (lsq's order) alone; the
/// reading's own noise is not included.
///
/// The compensated value solves `U = K·a + U0 (+ K2∘a²)` for `a`; a parameter change `δθ` moves it by
/// `δa = −J⁻¹·(∂U/∂θ)·δθ` with `J = K (+ 2·diag(K2∘a))`.
pub fn compensated_uncertainty(model: &SensorModel, covariance: &[Vec<f64>], input: Vec3) -> Result<Vec3> {
    let width = if model.second_order.is_some() { 5 } else { 4 };
    if covariance.len() != 3 * width || covariance.iter().any(|row| row.len() != 3 * width) {
        return Err(Error::invalid(
            "covariance",
            format!("must be {0}×{0} for this model, got {1} rows", 3 * width, covariance.len()),
        ));
    }
    let mut jacobian = SensorModel::linear([0.0; 3], model.matrix);
    if let Some(k2) = model.second_order {
        for c in 0..3 {
            jacobian.matrix[c][c] += 2.0 * k2[c] * input[c];
        }
    }
    let inverse = jacobian.inverse_matrix()?;
    // g[axis][parameter] = ∂a_axis/∂θ.
    let mut gains = vec![vec![0.0; 3 * width]; 3];
    for c in 0..3 {
        let mut du = vec![0.0; width];
        du[0] = 1.0;
        du[1..4].copy_from_slice(&input);
        if width == 5 {
            du[4] = input[c] * input[c];
        }
        for axis in 0..3 {
            for (k, d) in du.iter().enumerate() {
                gains[axis][c * width + k] = -inverse[axis][c] * d;
            }
        }
    }
    let mut out = [0.0; 3];
    for axis in 0..3 {
        let g = &gains[axis];
        let mut variance = 0.0;
        for p in 0..3 * width {
            for q in 0..3 * width {
                variance += g[p] * covariance[p][q] * g[q];
            }
        }
        out[axis] = variance.max(0.0).sqrt();
    }
    if out.iter().all(|v| v.is_finite()) {
        Ok(out)
    } else {
        Err(Error::data("the compensated reading's uncertainty is not finite"))
    }
}

/// The highest input (g) on each axis among a plan's steps: the calibrated range.
pub fn calibrated_range(plan: &Plan) -> Vec3 {
    let mut range = [0.0f64; 3];
    for position in &plan.positions {
        for &step in &position.steps_g {
            let input = plan.nominal_input(position, step);
            for axis in 0..3 {
                range[axis] = range[axis].max(input[axis].abs());
            }
        }
    }
    range
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};
    use crate::simulate::plateaus::{
        Physics, PlateauNoise, noisy_plateaus_from_model, second_order_paper, table2_model,
    };

    /// lsq's analytic `∂θ/∂U` against one-sided differences of its own re-fits, on the plateaus and
    /// options the budget takes from `solution` (what it leaves out, the model it chose).
    fn check_sensitivity(plan: &Plan, plateaus: &[Plateau], options: &SolveOptions) {
        let solution = calibrate(plan, plateaus, options).unwrap();
        let kind = solution.calibration.model_kind();
        let (used, refit) = used_plateaus(plateaus, &solution, options, kind);
        assert!(refit.method == crate::solve::Method::Lsq && !plan.is_free());
        let analytic = mean_sensitivity(plan, &used, &refit, kind).unwrap();
        let differences = finite_difference_sensitivity(plan, &used, &refit, kind).unwrap();
        assert_eq!(analytic.len(), 3 * used.len());
        assert_eq!(analytic.len(), differences.len());
        for (index, (a, d)) in analytic.iter().zip(&differences).enumerate() {
            let scale = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 0.0, "column {index} is zero");
            for (p, (x, y)) in a.iter().zip(d).enumerate() {
                assert!((x - y).abs() <= 1e-9 * scale, "column {index}, parameter {p}: {x:e} against {y:e}");
            }
        }
    }

    #[test]
    fn lsq_sensitivity_is_its_weighted_pseudo_inverse() {
        let noise = PlateauNoise { std: [1e-3, 1.5e-3, 1.5e-3], count: 500, seed: 4 };
        let options = SolveOptions::default();
        // Linear, weighted by the plateaus' own variances.
        let centrifuge = centrifuge12();
        let linear =
            noisy_plateaus_from_model(&centrifuge, &table2_model(), Physics::PerElement, &noise).unwrap();
        check_sensitivity(&centrifuge, &linear, &options);
        // The same without deviations: equal weights.
        let mut unweighted = linear.clone();
        for p in &mut unweighted {
            p.std = None;
            p.count = None;
            p.mean_variance = None;
        }
        check_sensitivity(&centrifuge, &unweighted, &options);
        // Quadratic, on a sensor with second-order terms.
        let mut curved = table2_model();
        curved.second_order = Some(second_order_paper());
        let quadratic = noisy_plateaus_from_model(&centrifuge, &curved, Physics::PerElement, &noise).unwrap();
        check_sensitivity(&centrifuge, &quadratic, &options.clone().with_model(ModelKind::Quadratic));
        // A tumble alone, and jointly with the centrifuge.
        let tumble = tumble6();
        let static_plateaus =
            noisy_plateaus_from_model(&tumble, &table2_model(), Physics::PerElement, &noise).unwrap();
        check_sensitivity(&tumble, &static_plateaus, &options);
        let sources = [
            crate::solve::joint::Source {
                name: "a".into(),
                plan: centrifuge.clone(),
                plateaus: linear.clone(),
            },
            crate::solve::joint::Source { name: "b".into(), plan: tumble, plateaus: static_plateaus },
        ];
        let (joint_plan, joint_plateaus, _) = crate::solve::joint::merge(&sources).unwrap();
        check_sensitivity(&joint_plan, &joint_plateaus, &options);
        // An outlier the solve leaves out: the budget's plateaus are the other 47.
        let mut bumped = linear;
        bumped[22].mean[1] += 2e-3;
        let solution = calibrate(&centrifuge, &bumped, &options).unwrap();
        assert_eq!(solution.calibration.fit.excluded.len(), 1);
        check_sensitivity(&centrifuge, &bumped, &options);
    }

    #[test]
    fn nominal_force_is_the_plans() {
        let plan = centrifuge12();
        let state = RigState::nominal(&plan);
        for position in &plan.positions {
            for &set in &position.steps_g {
                let omega2 = plan.omega_squared(set).unwrap();
                let ours = specific_force(&plan, &state, position, omega2, [0.0; 3]);
                let theirs = plan.element_inputs(position, set);
                for e in 0..3 {
                    for k in 0..3 {
                        assert!((ours[e][k] - theirs[e][k]).abs() < 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn a_small_tilt_leaks_gravity_into_the_axis() {
        // Position 1: +X toward the centre, −Y up. A tilt of 1 mrad about z moves the 1 g of gravity
        // by 1 mrad into x (sign from the rotation) and the 30 g radial input by 30 mrad into y.
        let plan = centrifuge12();
        let position = &plan.positions[0];
        let mut state = RigState::nominal(&plan);
        state.element_positions_m = [[0.0; 3]; 3];
        let omega2 = plan.omega_squared(30.0).unwrap();
        let f = specific_force(&plan, &state, position, omega2, [0.0, 0.0, 1e-3])[0];
        // Rᵀ·ê_in = (cos, −sin, 0), Rᵀ·ê_up = (−sin, −cos, 0): f = 30·(cos, −sin, 0) + (−sin, −cos, 0).
        assert!((f[0] - (30.0 - 1e-3)).abs() < 3e-5, "{f:?}");
        assert!((f[1] - (-1.0 - 30.0e-3)).abs() < 1e-5, "{f:?}");
        let norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        assert!((norm - (900.0f64 + 1.0).sqrt()).abs() < 1e-9, "a rotation keeps the magnitude");
    }

    #[test]
    fn type_a_only_matches_the_lsq_covariance() {
        let plan = centrifuge12();
        let noise = PlateauNoise { std: [1e-3, 1.5e-3, 1.5e-3], count: 500, seed: 9 };
        let plateaus =
            noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        let options = SolveOptions::default();
        let solution = calibrate(&plan, &plateaus, &options).unwrap();
        let b = budget(&plan, &plateaus, &solution, &options).unwrap();
        assert_eq!(b.scope, Scope::TypeAOnly);
        assert_eq!(b.contributions.len(), 1);
        let reference = solution.covariance.unwrap();
        for p in 0..12 {
            for q in 0..12 {
                let scale = (reference[p][p] * reference[q][q]).sqrt();
                assert!((b.covariance[p][q] - reference[p][q]).abs() < 1e-6 * scale, "{p},{q}");
            }
        }
    }

    #[test]
    fn radius_sensitivity_agrees_with_a_refit_under_a_perturbed_plan() {
        // Data space (this module) against plan space: the same plateaus re-fitted with R0 changed,
        // the plateaus carrying their rate so that only the lever arm moves.
        let mut plan = centrifuge12();
        let noise = PlateauNoise { std: [1e-3, 1.5e-3, 1.5e-3], count: 500, seed: 2 };
        let mut plateaus =
            noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        for p in &mut plateaus {
            p.omega_rad_s = Some(plan.omega_squared(p.set_g).unwrap().sqrt());
        }
        let u = 2e-4;
        plan.rig_uncertainty = Some(RigUncertainty { radius_m: Some(u), ..RigUncertainty::default() });
        let options = SolveOptions::default();
        let solution = calibrate(&plan, &plateaus, &options).unwrap();
        let b = budget(&plan, &plateaus, &solution, &options).unwrap();
        let radius = b.contribution(Source::Radius).unwrap();
        let refit = |delta: f64| {
            let mut moved = plan.clone();
            if let Rig::Centrifuge(c) = &mut moved.rig {
                c.radius_m += delta;
            }
            parameter_vector(
                &calibrate(&moved, &plateaus, &options).unwrap().calibration.model,
                ModelKind::Linear,
            )
        };
        let (plus, minus) = (refit(u), refit(-u));
        for p in 0..12 {
            let plan_space = ((plus[p] - minus[p]) / 2.0).abs();
            let data_space = radius.standard[p];
            assert!(
                (plan_space - data_space).abs() <= 1e-3 * plan_space.max(1e-12) + 1e-14,
                "{}: plan space {plan_space:e}, data space {data_space:e}",
                b.parameter_names[p]
            );
        }
        // The scale factors move by about u/R0 relative.
        assert!((radius.standard[1] / b.values[1] - u / 0.5).abs() < 0.1 * u / 0.5);
    }

    #[test]
    fn compensated_uncertainty_is_the_bias_term_at_zero() {
        let model = table2_model();
        let mut covariance = vec![vec![0.0; 12]; 12];
        covariance[0][0] = 1e-8; // U0x
        covariance[1][1] = 1e-10; // k_xx
        let u = compensated_uncertainty(&model, &covariance, [0.0; 3]).unwrap();
        let inverse = model.inverse_matrix().unwrap();
        assert!((u[0] - inverse[0][0].abs() * 1e-4).abs() < 1e-12);
        let at_30 = compensated_uncertainty(&model, &covariance, [30.0, 0.0, 0.0]).unwrap();
        let expected = (inverse[0][0].powi(2) * (1e-8 + 900.0 * 1e-10)).sqrt();
        assert!((at_30[0] - expected).abs() < 1e-9 * expected);
        assert!(compensated_uncertainty(&model, &covariance[..11], [0.0; 3]).is_err());
    }
}
