//! A calibration and its parts: the method, the model kind, the uncertainties and the fit summary.
//! What the calibration JSON, imucal's JSON and a permalink store, and what the wasm boundary takes;
//! every reader checks it with [`Calibration::validate`].

use crate::{Error, Mat3, Plan, Result, SensorModel, Vec3};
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

    /// [`Method::parse`], or an error under `method` listing the methods.
    pub fn from_name(text: &str) -> Result<Method> {
        Method::parse(text)
            .ok_or_else(|| Error::invalid("method", format!("{text:?} is not {}", Method::names("or"))))
    }

    /// What the method does, in a sentence (the CLI's help, the page's selector).
    pub fn describe(self) -> &'static str {
        match self {
            Method::Lsq => "joint weighted least squares with per-element inputs and uncertainties",
            Method::Paper => "the paper's closed form (Zhang et al. 2022, eq. 9-20)",
            Method::Ferraris => "imucal's closed form for six static positions",
            Method::Ellipsoid => "|K⁻¹(U − U0)| = 1 g over static intervals in any orientations",
        }
    }

    /// The method names joined with `sep`, for messages ("lsq, paper, ferraris or ellipsoid").
    pub fn names(last: &str) -> String {
        let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        match names.split_last() {
            Some((tail, head)) if !head.is_empty() => format!("{} {last} {tail}", head.join(", ")),
            _ => names.join(", "),
        }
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

impl FitSummary {
    /// The plateaus left out as outliers (indices into the table given).
    pub fn outliers(&self) -> Vec<usize> {
        let outlier = |e: &&Exclusion| matches!(e.reason, ExclusionReason::Outlier { .. });
        self.excluded.iter().filter(outlier).map(|e| e.plateau).collect()
    }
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

    /// [`UncertaintyBasis::parse`], or an error under `parameter` listing the bases.
    pub fn from_name(parameter: &str, text: &str) -> Result<UncertaintyBasis> {
        UncertaintyBasis::parse(text).ok_or_else(|| {
            let bases = "\"plateau variances\", \"plateau variances scaled for misfit\", \"residual scatter\", \"unknown\"";
            Error::invalid(parameter, format!("\"{text}\" is not one of {bases}"))
        })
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
    /// How the frame was fixed, for a fit that determines only the bias and the metric (the
    /// hand-held ellipsoid fit); `None` for the others, which determine every parameter.
    pub fn gauge(&self) -> Option<&'static str> {
        (self.method == Method::Ellipsoid).then_some(crate::solve::free::GAUGE)
    }

    /// A calibration of `model` on `plan` with the plan's gravity, no uncertainty, a default fit
    /// summary and no warnings; solvers and readers fill in the rest.
    pub fn new(
        method: Method,
        model: SensorModel,
        plan: Plan,
        output_unit: &str,
        source: &str,
    ) -> Calibration {
        Calibration {
            method,
            model,
            output_unit: output_unit.to_string(),
            gravity_m_s2: plan.rig.gravity_m_s2(),
            uncertainty: None,
            fit: FitSummary::default(),
            plan,
            source: source.to_string(),
            warnings: Vec::new(),
        }
    }

    pub fn model_kind(&self) -> ModelKind {
        if self.model.second_order.is_some() { ModelKind::Quadratic } else { ModelKind::Linear }
    }

    /// Checks that the calibration can be used and stored: finite parameters, an invertible `K`,
    /// finite non-negative uncertainties laid out like the model, a gravity within
    /// [`crate::limits::GRAVITY_M_S2`] that agrees with the plan's (the plan's rig is the source; the
    /// field is a copy kept for the files), a model selection that chose this model, finite fit
    /// figures, and a valid plan. Every reader and the wasm boundary call it.
    pub fn validate(&self) -> Result<()> {
        let finite = |name: &str, values: &[f64]| {
            if values.iter().all(|v| v.is_finite()) {
                Ok(())
            } else {
                Err(Error::invalid(name, "contains a value that is not finite"))
            }
        };
        let non_negative = |name: &str, values: &[f64]| {
            if values.iter().all(|v| v.is_finite() && *v >= 0.0) {
                Ok(())
            } else {
                Err(Error::invalid(name, "uncertainties must be finite and ≥ 0"))
            }
        };
        finite("bias", &self.model.bias)?;
        for (row, values) in self.model.matrix.iter().enumerate() {
            finite(&format!("matrix row {}", row + 1), values)?;
        }
        if let Some(k2) = &self.model.second_order {
            finite("second_order", k2)?;
        }
        self.model.inverse_matrix()?;
        if let Some(u) = &self.uncertainty {
            non_negative("uncertainty.bias", &u.bias)?;
            for (row, values) in u.matrix.iter().enumerate() {
                non_negative(&format!("uncertainty.matrix row {}", row + 1), values)?;
            }
            match (&u.second_order, self.model.second_order.is_some()) {
                (Some(k2), true) => non_negative("uncertainty.second_order", k2)?,
                (None, _) => {}
                (Some(_), false) => {
                    return Err(Error::invalid(
                        "uncertainty.second_order",
                        "must be absent for a linear model",
                    ));
                }
            }
        }
        crate::limits::check_gravity("gravity", self.gravity_m_s2)?;
        let plan_gravity = self.plan.rig.gravity_m_s2();
        if (self.gravity_m_s2 - plan_gravity).abs() > 1e-9 * plan_gravity.abs() {
            return Err(Error::invalid(
                "gravity",
                format!("{} m/s² disagrees with the plan's {plan_gravity} m/s²", self.gravity_m_s2),
            ));
        }
        if let Some(selection) = &self.fit.model_selection
            && selection.chosen != self.model_kind()
        {
            return Err(Error::invalid(
                "model",
                format!(
                    "is {} but the model selection chose {}",
                    self.model_kind().name(),
                    selection.chosen.name()
                ),
            ));
        }
        let fit = &self.fit;
        if !(fit.residual_rms.is_finite() && fit.residual_rms >= 0.0) {
            return Err(Error::invalid("fit.residual_rms", format!("must be ≥ 0, got {}", fit.residual_rms)));
        }
        if let Some(chi2) = fit.chi2_dof
            && !(chi2.is_finite() && chi2 >= 0.0)
        {
            return Err(Error::invalid("fit.chi2_dof", format!("must be ≥ 0 or absent, got {chi2}")));
        }
        if !(fit.condition.is_finite() && fit.condition > 0.0) {
            return Err(Error::invalid("fit.condition", format!("must be positive, got {}", fit.condition)));
        }
        self.plan.validate()
    }
}

#[cfg(test)]
mod tests {
    use crate::export::test_support;

    fn refused(edit: impl Fn(&mut super::Calibration), parameter: &str, fragment: &str) {
        let mut calibration = test_support::calibration();
        assert!(calibration.validate().is_ok());
        edit(&mut calibration);
        let error = calibration.validate().expect_err(fragment);
        let text = error.to_string();
        assert!(text.contains(parameter) && text.contains(fragment), "{text}");
    }

    #[test]
    fn validate_refuses_what_cannot_be_used() {
        refused(
            |c| c.model.matrix = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]],
            "matrix",
            "singular",
        );
        refused(|c| c.model.bias[1] = f64::NAN, "bias", "not finite");
        refused(|c| c.gravity_m_s2 = -9.81, "gravity", "[0.1, 100]");
        refused(|c| c.plan.rig.set_gravity_m_s2(9.81), "gravity", "disagrees with the plan");
        refused(
            |c| {
                if let Some(u) = c.uncertainty.as_mut() {
                    u.matrix[2][0] = -1e-6;
                }
            },
            "uncertainty.matrix row 3",
            "≥ 0",
        );
        refused(
            |c| {
                if let Some(u) = c.uncertainty.as_mut() {
                    u.second_order = Some([1e-9; 3]);
                }
                c.model.second_order = None;
            },
            "uncertainty.second_order",
            "linear",
        );
        refused(|c| c.fit.condition = 0.0, "fit.condition", "positive");
        refused(|c| c.plan.positions.clear(), "positions", "needs positions");
    }
}
