//! Solvers: from a plan and its plateau table to a [`Calibration`].
//!
//! - [`lsq`]: joint weighted least squares with per-element inputs and full uncertainty (default).
//! - [`paper`]: the paper's closed form, eq. 9-20, with its simplification.
//! - [`ferraris`]: imucal's closed form for six static positions.
//! - [`free`]: the ellipsoid fit of static intervals in arbitrary orientations (a `free` plan).
//!
//! A free plan (gravity field, no positions) is calibrated by [`free`] whether the method asked for is
//! `lsq` (the default) or `ellipsoid`; `paper` and `ferraris` refuse it. The result's method is
//! [`Method::Ellipsoid`].

pub(crate) mod closed_form;
pub mod ferraris;
pub mod free;
pub mod lsq;
pub mod paper;
pub(crate) mod support;

use crate::{Error, Mat3, Plan, Plateau, Result, SensorModel, Vec3};
use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Lsq,
    Paper,
    Ferraris,
    /// `|K⁻¹(U − U0)| = 1 g` over static intervals in any orientations ([`free`]).
    Ellipsoid,
}

impl Method {
    pub const ALL: [Method; 4] = [Method::Lsq, Method::Paper, Method::Ferraris, Method::Ellipsoid];

    pub fn name(self) -> &'static str {
        match self {
            Method::Lsq => "lsq",
            Method::Paper => "paper",
            Method::Ferraris => "ferraris",
            Method::Ellipsoid => "ellipsoid",
        }
    }

    pub fn parse(text: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == text)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    Linear,
    Quadratic,
}

impl ModelKind {
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Linear => "linear",
            ModelKind::Quadratic => "quadratic",
        }
    }

    pub fn parse(text: &str) -> Option<ModelKind> {
        [ModelKind::Linear, ModelKind::Quadratic].into_iter().find(|m| m.name() == text)
    }
}

/// Standard uncertainties (1σ) of the parameters, same layout as [`SensorModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    pub bias: Vec3,
    pub matrix: Mat3,
    pub second_order: Option<Vec3>,
}

/// Fit diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct FitSummary {
    /// RMS of all channel residuals (output unit).
    pub residual_rms: f64,
    /// χ² per degree of freedom, when the plateaus carry variances and there are spare degrees of freedom.
    pub chi2_dof: Option<f64>,
    /// Condition number of the design (lsq) or of `K` (closed forms).
    pub condition: f64,
    /// Plateaus used.
    pub plateaus: usize,
    /// Whether the model passes its χ² test on every channel: `None` when it cannot be tested (no
    /// plateau variances, or no spare degrees of freedom).
    pub adequate: Option<bool>,
    /// What the standard uncertainties rest on.
    pub uncertainty_basis: UncertaintyBasis,
    /// The linear-versus-quadratic choice, when the model was chosen from the data.
    pub model_selection: Option<ModelSelection>,
    /// Plateaus left out of the fit, each with its reason.
    pub excluded: Vec<Exclusion>,
}

impl Default for FitSummary {
    fn default() -> FitSummary {
        FitSummary {
            residual_rms: 0.0,
            chi2_dof: None,
            condition: 1.0,
            plateaus: 0,
            adequate: None,
            uncertainty_basis: UncertaintyBasis::Unknown,
            model_selection: None,
            excluded: Vec::new(),
        }
    }
}

/// What a fit's standard uncertainties rest on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UncertaintyBasis {
    /// The plateaus' own variances (`s²/n`), checked by the χ² test.
    PlateauVariances,
    /// The plateaus' variances, scaled by the Birge ratio of a model that fails its χ² test.
    ScaledForMisfit,
    /// The scatter of the residuals (no plateau variances): misfit cannot be tested.
    ResidualScatter,
    /// Not known: an exactly determined fit, or a method that gives none.
    Unknown,
}

impl UncertaintyBasis {
    pub fn name(self) -> &'static str {
        match self {
            UncertaintyBasis::PlateauVariances => "plateau variances",
            UncertaintyBasis::ScaledForMisfit => "plateau variances scaled for misfit",
            UncertaintyBasis::ResidualScatter => "residual scatter",
            UncertaintyBasis::Unknown => "unknown",
        }
    }

    pub fn parse(text: &str) -> Option<UncertaintyBasis> {
        [
            UncertaintyBasis::PlateauVariances,
            UncertaintyBasis::ScaledForMisfit,
            UncertaintyBasis::ResidualScatter,
            UncertaintyBasis::Unknown,
        ]
        .into_iter()
        .find(|b| b.name() == text)
    }
}

/// How the model was chosen between linear and quadratic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SelectionCriterion {
    /// Nested-model F test on Δχ² per channel at 99.9% (plateaus with variances).
    FTest,
    /// Bayesian information criterion summed over the channels (no plateau variances).
    Bic,
}

impl SelectionCriterion {
    pub fn name(self) -> &'static str {
        match self {
            SelectionCriterion::FTest => "F test",
            SelectionCriterion::Bic => "BIC",
        }
    }

    pub fn parse(text: &str) -> Option<SelectionCriterion> {
        [SelectionCriterion::FTest, SelectionCriterion::Bic].into_iter().find(|c| c.name() == text)
    }
}

/// Both candidate fits and the choice between them.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSelection {
    pub criterion: SelectionCriterion,
    /// χ²/dof of the linear and the quadratic fit (with variances), or their residual RMS (without).
    pub linear_chi2_dof: Option<f64>,
    pub quadratic_chi2_dof: Option<f64>,
    /// Per channel: the F statistic (F test) or BIC(linear) − BIC(quadratic) (BIC).
    pub statistic: Vec3,
    /// The F test's 99.9% critical value per channel; `None` for BIC (the lower BIC wins).
    pub threshold: Option<Vec3>,
    pub chosen: ModelKind,
}

/// A plateau left out of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Exclusion {
    /// Index into the plateau slice given to the solver.
    pub plateau: usize,
    /// Its position index and set point, so the record stands without the table.
    pub position: usize,
    pub set_g: f64,
    pub reason: ExclusionReason,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ExclusionReason {
    /// At or beyond an output rail, or clipped.
    Saturated(String),
    /// Asked for by the user (`--exclude`).
    ByHand,
    /// Its studentized residual, and the χ² test passing without it.
    Outlier { studentized: f64 },
}

impl ExclusionReason {
    /// Short machine name for files.
    pub fn kind(&self) -> &'static str {
        match self {
            ExclusionReason::Saturated(_) => "saturated",
            ExclusionReason::ByHand => "by hand",
            ExclusionReason::Outlier { .. } => "outlier",
        }
    }

    pub fn describe(&self) -> String {
        match self {
            ExclusionReason::Saturated(why) => format!("saturated: {why}"),
            ExclusionReason::ByHand => "excluded by hand".to_string(),
            ExclusionReason::Outlier { studentized } => {
                format!("outlier: studentized residual {studentized:.1}, and the χ² test passes without it")
            }
        }
    }
}

/// The result of a calibration: what the calibration JSON stores.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub method: Method,
    pub model: SensorModel,
    /// Unit of the output channels ("V", "counts", "m/s²"...); inputs are always g.
    pub output_unit: String,
    /// The gravity (m/s²) that 1 g of input means.
    pub gravity_m_s2: f64,
    pub uncertainty: Option<Uncertainty>,
    pub fit: FitSummary,
    pub plan: Plan,
    /// Where the data came from (file name, "simulated"...).
    pub source: String,
    /// Everything the user was warned about when this calibration was made.
    pub warnings: Vec<String>,
}

impl Calibration {
    pub fn model_kind(&self) -> ModelKind {
        if self.model.second_order.is_some() { ModelKind::Quadratic } else { ModelKind::Linear }
    }
}

/// Residual of one plateau: measured minus predicted mean, per channel.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateauResidual {
    /// Index into the plateau slice given to the solver.
    pub plateau: usize,
    pub residual: Vec3,
    /// Residual divided by its standard deviation, when known.
    pub normalized: Option<Vec3>,
}

/// A calibration with the details a report shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub calibration: Calibration,
    pub residuals: Vec<PlateauResidual>,
    /// Names of the parameters in covariance order (e.g. "U0x", "k_xx", "k_yx"...).
    pub parameter_names: Vec<String>,
    /// Covariance of the parameters (row-major, `parameter_names.len()` square), when computed.
    pub covariance: Option<Vec<Vec<f64>>>,
    /// Notes for the user (plateaus left out, simplifications...); the same as
    /// `calibration.warnings`.
    pub warnings: Vec<String>,
    /// Plateaus (indices into the solver's slice) left out as saturated, see [`SolveOptions::rails`].
    pub saturated: Vec<usize>,
    /// The paper method's own systematic error per parameter (covariance order): the closed form run
    /// on noise-free plateaus of the least-squares model of the same data, minus that model.
    pub closed_form_bias: Option<Vec<f64>>,
}

impl Solution {
    /// Sets the warnings of the solution and of its calibration together.
    pub(crate) fn set_warnings(&mut self, warnings: Vec<String>) {
        self.calibration.warnings = warnings.clone();
        self.warnings = warnings;
    }
}

/// Which model the least-squares fit uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelChoice {
    /// Fit both and choose from the data (F test with variances, BIC without).
    Auto,
    Fixed(ModelKind),
}

impl ModelChoice {
    pub fn name(self) -> &'static str {
        match self {
            ModelChoice::Auto => "auto",
            ModelChoice::Fixed(kind) => kind.name(),
        }
    }

    pub fn parse(text: &str) -> Option<ModelChoice> {
        if text == "auto" {
            return Some(ModelChoice::Auto);
        }
        ModelKind::parse(text).map(ModelChoice::Fixed)
    }
}

/// Options shared by the solvers.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    pub method: Method,
    pub model: ModelChoice,
    pub output_unit: String,
    pub source: String,
    /// Output rails `[low, high]` (output unit): a plateau whose mean on any channel is at or beyond
    /// a rail is saturated and left out with a warning. Whatever the rails, a plateau whose channel has
    /// a standard deviation of exactly zero over more than one sample, while the rest of the table
    /// dithers, and whose mean on that channel is the channel's highest or lowest, is saturated too
    /// (clipping). A table with zero deviations everywhere is taken as noise unknown (unit weights).
    pub rails: Option<[f64; 2]>,
    /// When a weighted fit fails its χ² test, a plateau whose studentized residual exceeds this is
    /// a candidate outlier (lsq); it is left out only when that makes the test pass. `None` turns
    /// the search off.
    pub outlier_threshold: Option<f64>,
    /// Plateaus to leave out, by position index and set point (`--exclude POSITION:STEP`).
    pub exclude: Vec<(usize, f64)>,
    /// Accept an exactly determined fit (no spare degree of freedom); its uncertainty is unknown.
    pub allow_exact: bool,
}

impl SolveOptions {
    /// The options with the model fixed (closed forms are linear).
    pub fn with_model(self, model: ModelKind) -> SolveOptions {
        SolveOptions { model: ModelChoice::Fixed(model), ..self }
    }
}

impl Default for SolveOptions {
    fn default() -> SolveOptions {
        SolveOptions {
            method: Method::Lsq,
            model: ModelChoice::Fixed(ModelKind::Linear),
            output_unit: "V".to_string(),
            source: String::new(),
            rails: None,
            outlier_threshold: Some(4.0),
            exclude: Vec::new(),
            allow_exact: false,
        }
    }
}

/// Calibrates with the method in `options`.
pub fn calibrate(plan: &Plan, plateaus: &[Plateau], options: &SolveOptions) -> Result<Solution> {
    plan.validate()?;
    if plan.is_free() && matches!(options.method, Method::Paper | Method::Ferraris) {
        return Err(Error::invalid(
            "method",
            format!(
                "{} needs a plan with positions; plan {} is free (no positions): use lsq or ellipsoid",
                options.method, plan.name
            ),
        ));
    }
    match options.method {
        Method::Lsq if plan.is_free() => free::solve(plan, plateaus, options),
        Method::Ellipsoid => free::solve(plan, plateaus, options),
        Method::Lsq => lsq::solve(plan, plateaus, options),
        Method::Paper => paper::solve(plan, plateaus, options),
        Method::Ferraris => ferraris::solve(plan, plateaus, options),
    }
}
