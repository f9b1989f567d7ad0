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
pub mod joint;
pub mod lsq;
pub mod paper;
pub(crate) mod support;
pub mod thermal;

use crate::{Error, Plan, Plateau, Result, Vec3};

pub use crate::calibration::{
    Calibration, Exclusion, ExclusionReason, FitSummary, Method, ModelKind, ModelSelection,
    SelectionCriterion, Uncertainty, UncertaintyBasis,
};

/// Residual of one plateau: measured minus predicted mean, per channel.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateauResidual {
    /// Index into the plateau slice given to the solver.
    pub plateau: usize,
    pub residual: Vec3,
    /// Residual divided by its standard deviation, when known.
    pub normalized: Option<Vec3>,
}

/// Residuals of `model` on every plateau of `plan` (measured minus predicted mean at each element's
/// input, normalized when the plateau has a variance): the solvers' own computation, for views of a
/// calibration that came without its solver's residuals (a loaded file, a comparison).
pub fn model_residuals(
    plan: &Plan,
    model: &crate::SensorModel,
    plateaus: &[Plateau],
) -> Vec<PlateauResidual> {
    let all: Vec<usize> = (0..plateaus.len()).collect();
    support::residuals(plan, model, plateaus, &all)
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

    /// [`ModelChoice::parse`], or an error under `model`.
    pub fn from_name(text: &str) -> crate::Result<ModelChoice> {
        ModelChoice::parse(text).ok_or_else(|| {
            crate::Error::invalid("model", format!("{text:?} is not auto, linear or quadratic"))
        })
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
    /// Checks every option against its domain; [`crate::record::calibrate`] calls it, and front ends
    /// map the parameter names to their flags.
    pub fn validate(&self) -> Result<()> {
        if let Some(rails) = self.rails
            && !(rails.iter().all(|r| r.is_finite()) && rails[0] < rails[1])
        {
            return Err(Error::invalid("rails", "must be two finite numbers, low < high"));
        }
        if let Some(threshold) = self.outlier_threshold
            && !(threshold.is_finite() && threshold > 0.0)
        {
            return Err(Error::invalid("outlier threshold", "must be a number > 0 (or off)"));
        }
        if self.output_unit.trim().is_empty() {
            return Err(Error::invalid("output unit", "must not be empty"));
        }
        if let Some((_, set_g)) = self.exclude.iter().find(|(_, s)| !(s.is_finite() && *s >= 0.0)) {
            return Err(Error::invalid("exclude", format!("the set point {set_g} is not a number ≥ 0")));
        }
        Ok(())
    }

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
