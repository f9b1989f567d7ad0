//! The common end of the closed-form solvers (paper, ferraris): residuals, χ² of the linear fit,
//! uncertainty and the [`Solution`]. It sits above both `lsq` and `support`, so neither imports the other
//! in a circle.

use crate::solve::support::{
    ChannelChi2, inflate_when_misfit, passes, residual_rms, residuals, uncertainty_from_covariance,
};
use crate::solve::{
    Calibration, Exclusion, ExclusionReason, FitSummary, Method, Solution, SolveOptions, UncertaintyBasis,
};
use crate::{Error, Plan, Plateau, Result, SensorModel};

/// Parts of a closed-form solution (no covariance).
pub(crate) struct ClosedForm<'a> {
    pub method: Method,
    pub model: SensorModel,
    pub plan: &'a Plan,
    pub plateaus: &'a [Plateau],
    pub used: Vec<usize>,
    pub excluded: Vec<Exclusion>,
    pub warnings: Vec<String>,
    /// Covariance in lsq's linear parameter order (`U0x, k_xx, k_yx, k_zx, U0y, ...`), when known.
    pub covariance: Option<Vec<Vec<f64>>>,
}

/// A [`Solution`] for a closed-form method: residuals with per-element inputs, condition of `K`.
pub(crate) fn closed_form_solution(parts: ClosedForm<'_>, options: &SolveOptions) -> Result<Solution> {
    let values = parts.model.bias.iter().chain(parts.model.matrix.iter().flatten());
    if !values.clone().all(|v| v.is_finite()) {
        return Err(Error::data(format!("the {} solution is not finite", parts.method)));
    }
    let residuals = residuals(parts.plan, &parts.model, parts.plateaus, &parts.used);
    let condition = crate::model::condition_number(&parts.model.matrix);
    let mut covariance = parts.covariance;
    let mut warnings = parts.warnings;
    let mut uncertainty = covariance.as_deref().and_then(uncertainty_from_covariance);
    let saturated = parts
        .excluded
        .iter()
        .filter(|e| matches!(e.reason, ExclusionReason::Saturated(_)))
        .map(|e| e.plateau)
        .collect();
    let mut fit = FitSummary {
        residual_rms: residual_rms(&residuals)?,
        chi2_dof: None,
        condition: if condition.is_finite() { condition } else { f64::MAX },
        plateaus: parts.used.len(),
        uncertainty_basis: if uncertainty.is_some() {
            UncertaintyBasis::PlateauVariances
        } else {
            UncertaintyBasis::Unknown
        },
        excluded: parts.excluded,
        ..FitSummary::default()
    };
    // A closed form does not minimise χ², so its own residuals do not follow the χ² law. Whether a
    // linear model fits these plateaus at all is asked of the least-squares fit of the same plateaus.
    let chi2 = covariance.as_ref().and_then(|_| linear_chi2(parts.plan, parts.plateaus, &parts.used));
    if let Some(tests) = chi2 {
        let adequate = passes(&tests);
        fit.adequate = Some(adequate);
        if !adequate {
            fit.uncertainty_basis = UncertaintyBasis::ScaledForMisfit;
        }
        inflate_when_misfit(
            &parts.plan.rig,
            &tests,
            super::ModelKind::Linear,
            true,
            covariance.as_mut(),
            uncertainty.as_mut(),
            &mut warnings,
        );
    }
    let parameter_names = super::lsq::parameter_names(super::ModelKind::Linear);
    let calibration = Calibration {
        uncertainty,
        fit,
        warnings: warnings.clone(),
        ..Calibration::new(
            parts.method,
            parts.model,
            parts.plan.clone(),
            &options.output_unit,
            &options.source,
        )
    };
    Ok(Solution {
        calibration,
        residuals,
        parameter_names,
        covariance,
        warnings,
        saturated,
        closed_form_bias: None,
    })
}

/// χ² and degrees of freedom of the weighted linear least-squares fit of the plateaus in `used`,
/// when they carry variances.
pub(crate) fn linear_chi2(plan: &Plan, plateaus: &[Plateau], used: &[usize]) -> Option<ChannelChi2> {
    let options = SolveOptions { outlier_threshold: None, ..Default::default() };
    let fit = super::lsq::fit_chi2(plan, plateaus, used, super::ModelKind::Linear, &options).ok()?;
    fit.filter(|tests| tests.iter().all(|(chi2, dof)| chi2.is_finite() && *dof > 0))
}
