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
    /// Notes for the user (plateaus left out, simplifications...).
    pub warnings: Vec<String>,
    /// Plateaus (indices into the solver's slice) left out as saturated, see [`SolveOptions::rails`].
    pub saturated: Vec<usize>,
    /// When some plateaus were flagged as outliers: the fit repeated without them. The main result
    /// keeps every usable plateau; this one is what the warnings recommend.
    pub refit_without: Option<Box<Refit>>,
}

/// A fit repeated without plateaus flagged as outliers.
#[derive(Debug, Clone, PartialEq)]
pub struct Refit {
    /// Plateaus (indices into the solver's slice) left out, in the order they were flagged.
    pub excluded: Vec<usize>,
    /// Their studentized residuals (largest over the channels) when they were flagged.
    pub studentized: Vec<f64>,
    pub solution: Solution,
}

/// Options shared by the solvers.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    pub method: Method,
    pub model: ModelKind,
    pub output_unit: String,
    pub source: String,
    /// Output rails `[low, high]` (output unit): a plateau whose mean on any channel is at or beyond
    /// a rail is saturated and left out with a warning. Whatever the rails, a plateau whose channel has
    /// a standard deviation of exactly zero over more than one sample, while the rest of the table
    /// dithers, and whose mean on that channel is the channel's highest or lowest, is saturated too
    /// (clipping). A table with zero deviations everywhere is taken as noise unknown (unit weights).
    pub rails: Option<[f64; 2]>,
    /// A plateau whose studentized residual exceeds this on any channel is flagged as an outlier and
    /// the fit repeated without it (lsq). `None` turns the test off.
    pub outlier_threshold: Option<f64>,
}

impl Default for SolveOptions {
    fn default() -> SolveOptions {
        SolveOptions {
            method: Method::Lsq,
            model: ModelKind::Linear,
            output_unit: "V".to_string(),
            source: String::new(),
            rails: None,
            outlier_threshold: Some(4.0),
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
