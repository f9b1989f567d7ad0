//! A calibration and its parts: the method, the model kind, the uncertainties and the fit summary.
//! What the calibration JSON, imucal's JSON and a permalink store, and what the wasm boundary takes;
//! every reader checks it with [`Calibration::validate`].

use crate::{Mat3, Plan, SensorModel, Vec3};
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
