//! Checks and helpers shared by the solvers: plateau validation, saturation, residuals.

use crate::solve::{Exclusion, ExclusionReason, PlateauResidual, SolveOptions, Uncertainty};
use crate::{AXIS_NAMES, Error, Plan, Plateau, Result, SensorModel};

/// "plateau 5 (position 2, 10 g)": how messages name a plateau (1-based).
pub(crate) fn describe(plan: &Plan, index: usize, plateau: &Plateau) -> String {
    let label = plan.positions.get(plateau.position).map(|p| p.label.as_str()).unwrap_or("?");
    format!("plateau {} (position {}, {} g)", index + 1, label, plateau.set_g)
}

/// Every plateau names a position of the plan and carries finite numbers.
pub(crate) fn validate_plateaus(plan: &Plan, plateaus: &[Plateau]) -> Result<()> {
    if plateaus.is_empty() {
        return Err(Error::data("the plateau table is empty"));
    }
    for (index, plateau) in plateaus.iter().enumerate() {
        let name = format!("plateau {}", index + 1);
        // A free plan's intervals are fitted by the ellipsoid fit, not by a fixed-position solver.
        if plan.positions.is_empty() {
            let message =
                format!("names position {} but the plan {} has 0 positions", plateau.position + 1, plan.name);
            return Err(Error::invalid(name, message));
        }
        plateau.check(plan, &name)?;
    }
    Ok(())
}

/// What the whole table says about each channel, for telling clipping from missing noise figures.
struct ChannelSpread {
    /// Some plateau shows a positive standard deviation on the channel.
    dithers: [bool; 3],
    lowest: [f64; 3],
    highest: [f64; 3],
}

fn channel_spread(plateaus: &[Plateau]) -> ChannelSpread {
    let mut spread =
        ChannelSpread { dithers: [false; 3], lowest: [f64::INFINITY; 3], highest: [f64::NEG_INFINITY; 3] };
    for plateau in plateaus {
        for axis in 0..3 {
            if plateau.std.is_some_and(|s| s[axis] > 0.0) {
                spread.dithers[axis] = true;
            }
            spread.lowest[axis] = spread.lowest[axis].min(plateau.mean[axis]);
            spread.highest[axis] = spread.highest[axis].max(plateau.mean[axis]);
        }
    }
    spread
}

/// Why a plateau looks saturated, or `None`.
///
/// A channel is saturated when its mean sits at or beyond a rail. Without rails, a channel is taken
/// as clipped when it did not move at all over more than one sample (a standard deviation of exactly
/// zero: real converters dither) while other plateaus or channels of the table do move, and its
/// mean is the highest or lowest of that channel over the table (pinned at an extreme; a channel
/// stuck in every plateau is both). A table in which nothing moves at all is noise-free or lacks
/// noise figures, and is not saturated.
fn saturation(plateau: &Plateau, rails: Option<[f64; 2]>, spread: &ChannelSpread) -> Option<String> {
    for axis in 0..3 {
        let mean = plateau.mean[axis];
        if let Some([low, high]) = rails {
            if mean <= low {
                return Some(format!("channel {} sits at the low rail ({mean} ≤ {low})", AXIS_NAMES[axis]));
            }
            if mean >= high {
                return Some(format!("channel {} sits at the high rail ({mean} ≥ {high})", AXIS_NAMES[axis]));
            }
        }
        if let (Some(std), Some(count)) = (plateau.std, plateau.count)
            && count > 1
            && std[axis] == 0.0
            && spread.dithers.iter().any(|d| *d)
        {
            let extreme = if mean >= spread.highest[axis] {
                "highest"
            } else if mean <= spread.lowest[axis] {
                "lowest"
            } else {
                continue;
            };
            return Some(format!(
                "channel {} is flat (standard deviation 0 over {count} samples while the rest of the \
                 table dithers) and pinned at the {extreme} mean of that channel ({mean})",
                AXIS_NAMES[axis]
            ));
        }
    }
    None
}

/// How many saturated plateaus the error for an all-saturated table names.
const LISTED_SATURATED: usize = 4;

/// The plateaus a solver uses, and those it leaves out.
pub(crate) struct Screened {
    pub used: Vec<usize>,
    /// Saturated and excluded by hand, in table order.
    pub excluded: Vec<Exclusion>,
    pub warnings: Vec<String>,
}

impl Screened {
    /// Indices of the plateaus left out as saturated.
    pub fn saturated(&self) -> Vec<usize> {
        self.excluded
            .iter()
            .filter(|e| matches!(e.reason, ExclusionReason::Saturated(_)))
            .map(|e| e.plateau)
            .collect()
    }
}

/// The record of a plateau left out.
pub(crate) fn exclusion(plateaus: &[Plateau], index: usize, reason: ExclusionReason) -> Exclusion {
    let (position, set_g) = plateaus.get(index).map_or((0, 0.0), |p| (p.position, p.set_g));
    Exclusion { plateau: index, position, set_g, reason }
}

/// Plateaus to use: the saturated ones and those excluded by hand left out, with warnings. An error
/// naming the first few saturated plateaus and why when none is left, and one naming an exclusion
/// that matches no plateau.
pub(crate) fn screen(plan: &Plan, plateaus: &[Plateau], options: &SolveOptions) -> Result<Screened> {
    for &(position, set_g) in &options.exclude {
        let matches = plateaus
            .iter()
            .any(|p| p.position == position && (p.set_g - set_g).abs() <= crate::plan::SET_POINT_TOLERANCE_G);
        if !matches {
            let label = plan.positions.get(position).map_or("?", |p| p.label.as_str());
            return Err(Error::invalid(
                "exclude",
                format!("no plateau of position {label} at {set_g} g in the data of plan {}", plan.name),
            ));
        }
    }
    let (used, saturated, mut warnings) = screen_saturated(plan, plateaus, options)?;
    let mut excluded: Vec<Exclusion> = saturated;
    let mut kept = Vec::with_capacity(used.len());
    for index in used {
        let plateau = &plateaus[index];
        let by_hand = options.exclude.iter().any(|&(position, set_g)| {
            plateau.position == position
                && (plateau.set_g - set_g).abs() <= crate::plan::SET_POINT_TOLERANCE_G
        });
        if by_hand {
            warnings.push(format!("{} left out by hand", describe(plan, index, plateau)));
            excluded.push(exclusion(plateaus, index, ExclusionReason::ByHand));
        } else {
            kept.push(index);
        }
    }
    if kept.is_empty() {
        return Err(Error::data("every plateau is excluded, nothing is left to fit"));
    }
    excluded.sort_by_key(|e| e.plateau);
    Ok(Screened { used: kept, excluded, warnings })
}

/// Plateaus to use, the saturated ones left out, and warnings. An error naming the first few
/// saturated plateaus and why when none is left.
fn screen_saturated(
    plan: &Plan,
    plateaus: &[Plateau],
    options: &SolveOptions,
) -> Result<(Vec<usize>, Vec<Exclusion>, Vec<String>)> {
    let spread = channel_spread(plateaus);
    let mut used = Vec::new();
    let mut saturated = Vec::new();
    let mut warnings = Vec::new();
    let mut reasons = Vec::new();
    for (index, plateau) in plateaus.iter().enumerate() {
        match saturation(plateau, options.rails, &spread) {
            Some(reason) => {
                warnings.push(format!("{} left out as saturated: {reason}", describe(plan, index, plateau)));
                if reasons.len() < LISTED_SATURATED {
                    reasons.push(format!("{}: {reason}", describe(plan, index, plateau)));
                }
                saturated.push(exclusion(plateaus, index, ExclusionReason::Saturated(reason)));
            }
            None => used.push(index),
        }
    }
    if used.is_empty() && !plateaus.is_empty() {
        let more = saturated.len().saturating_sub(reasons.len());
        return Err(Error::data(format!(
            "every plateau is saturated, nothing is left to fit: {}{}",
            reasons.join("; "),
            if more > 0 { format!("; and {more} more") } else { String::new() }
        )));
    }
    let with_counts: Vec<&Plateau> =
        plateaus.iter().filter(|p| p.std.is_some() && p.count.is_some_and(|n| n > 1)).collect();
    if !with_counts.is_empty() && with_counts.iter().all(|p| p.std.is_some_and(|s| s == [0.0; 3])) {
        warnings.push(
            "every plateau has a standard deviation of 0: taken as noise unknown, not as \
             saturation: the plateaus are weighted equally (lsq takes its uncertainties from the scatter \
             of the residuals)"
                .to_string(),
        );
    }
    Ok((used, saturated, warnings))
}

/// Measured minus predicted mean with per-element inputs, for the plateaus in `used`.
pub(crate) fn residuals(
    plan: &Plan,
    model: &SensorModel,
    plateaus: &[Plateau],
    used: &[usize],
) -> Vec<PlateauResidual> {
    let mut out = Vec::with_capacity(used.len());
    for &index in used {
        let Some(plateau) = plateaus.get(index) else { continue };
        let Some(_) = plan.positions.get(plateau.position) else { continue };
        let predicted = model.output_per_element(&plan.plateau_inputs(plateau));
        let residual =
            [plateau.mean[0] - predicted[0], plateau.mean[1] - predicted[1], plateau.mean[2] - predicted[2]];
        let normalized = plateau
            .variance_of_mean()
            .map(|variance| {
                [
                    residual[0] / variance[0].sqrt(),
                    residual[1] / variance[1].sqrt(),
                    residual[2] / variance[2].sqrt(),
                ]
            })
            .filter(|n| n.iter().all(|v| v.is_finite()));
        out.push(PlateauResidual { plateau: index, residual, normalized });
    }
    out
}

/// RMS over all channels of the residuals, scaled by the largest so that residuals near the top of
/// the float range do not overflow their squares. An error when a residual itself overflowed.
pub(crate) fn residual_rms(residuals: &[PlateauResidual]) -> Result<f64> {
    let values = || residuals.iter().flat_map(|r| r.residual.iter().copied());
    let largest = values().fold(0.0_f64, |m, v| m.max(v.abs()));
    if !largest.is_finite() {
        return Err(Error::data("the residuals of the fit overflow (values too large for the model)"));
    }
    if largest == 0.0 {
        return Ok(0.0);
    }
    let sum: f64 = values().map(|v| (v / largest) * (v / largest)).sum();
    Ok(largest * (sum / (3 * residuals.len()) as f64).sqrt())
}

/// `J·diag(var)·Jᵀ` for parameters linear in the plateau means; `jacobian[p][3·plateau + channel]`
/// is `∂p/∂mean`. `None` unless every plateau with a non-zero coefficient has a variance of the mean.
pub(crate) fn propagate(jacobian: &[Vec<f64>], plateaus: &[Plateau]) -> Option<Vec<Vec<f64>>> {
    let mut variances = vec![0.0; 3 * plateaus.len()];
    for (index, plateau) in plateaus.iter().enumerate() {
        let involved =
            jacobian.iter().any(|row| (0..3).any(|c| row.get(3 * index + c).is_some_and(|v| *v != 0.0)));
        if !involved {
            continue;
        }
        let variance = plateau.variance_of_mean()?;
        if !variance.iter().all(|v| v.is_finite()) {
            return None;
        }
        variances[3 * index..3 * index + 3].copy_from_slice(&variance);
    }
    let size = jacobian.len();
    let mut covariance = vec![vec![0.0; size]; size];
    for p in 0..size {
        for q in p..size {
            let value: f64 =
                jacobian[p].iter().zip(&jacobian[q]).zip(&variances).map(|((a, b), v)| a * b * v).sum();
            covariance[p][q] = value;
            covariance[q][p] = value;
        }
    }
    covariance.iter().flatten().all(|v| v.is_finite()).then_some(covariance)
}

/// Standard uncertainties from a covariance in lsq's linear parameter order.
pub(crate) fn uncertainty_from_covariance(covariance: &[Vec<f64>]) -> Option<Uncertainty> {
    let sd = |i: usize| covariance.get(i).and_then(|row| row.get(i)).map(|v| v.max(0.0).sqrt());
    let mut u = Uncertainty { bias: [0.0; 3], matrix: [[0.0; 3]; 3], second_order: None };
    for channel in 0..3 {
        u.bias[channel] = sd(4 * channel)?;
        for input in 0..3 {
            u.matrix[channel][input] = sd(4 * channel + 1 + input)?;
        }
    }
    Some(u)
}

/// Upper 99.9% point of the standard normal distribution.
const Z_999: f64 = 3.090_232_306;

/// The 99.9% quantile of the χ² distribution with `dof` degrees of freedom, by the Wilson–Hilferty
/// cube-root approximation (Wilson and Hilferty 1931): `k·(1 − 2/(9k) + z·√(2/(9k)))³`. Within
/// about 1% of the exact quantile from 3 degrees of freedom up, and conservative below.
pub(crate) fn chi2_quantile_999(dof: usize) -> f64 {
    let k = dof.max(1) as f64;
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + Z_999 * c.sqrt()).powi(3)
}

/// The scale factor for the uncertainties when the χ² of a weighted fit is too large for its
/// degrees of freedom, or `None` when it passes.
///
/// The test rejects χ² above its 99.9% quantile; a model that fits trips it about once in a
/// thousand fits. The factor is the Birge ratio √(χ²/dof).
pub(crate) fn birge_ratio(chi2: f64, dof: usize) -> Option<f64> {
    if dof == 0 || !chi2.is_finite() || chi2 <= chi2_quantile_999(dof) {
        return None;
    }
    let ratio = (chi2 / dof as f64).sqrt();
    (ratio.is_finite() && ratio > 1.0).then_some(ratio)
}

/// χ² and degrees of freedom of each channel's weighted fit.
pub(crate) type ChannelChi2 = [(f64, usize); 3];

/// Every channel passes its χ² test at 99.9%.
pub(crate) fn passes(tests: &ChannelChi2) -> bool {
    tests.iter().all(|&(chi2, dof)| birge_ratio(chi2, dof).is_none())
}

/// χ²/dof over all channels together.
pub(crate) fn total_chi2_dof(tests: &ChannelChi2) -> f64 {
    let chi2: f64 = tests.iter().map(|t| t.0).sum();
    let dof: usize = tests.iter().map(|t| t.1).sum();
    chi2 / dof.max(1) as f64
}

/// The 99.9% quantile of Fisher's F distribution with `d1` and `d2` degrees of freedom (statrs).
pub(crate) fn f_quantile_999(d1: usize, d2: usize) -> f64 {
    use statrs::distribution::{ContinuousCDF, FisherSnedecor};
    match FisherSnedecor::new(d1.max(1) as f64, d2.max(1) as f64) {
        Ok(f) => {
            let q = f.inverse_cdf(0.999);
            if q.is_finite() { q } else { f64::MAX }
        }
        Err(_) => f64::MAX,
    }
}

/// Scales the covariance and uncertainties of each channel whose χ² fails its test by that
/// channel's Birge ratio, and says so. The parameters of output row `c` are entries
/// `c·width .. (c+1)·width` of the covariance (lsq's order); a covariance entry between two rows is
/// scaled by both ratios.
pub(crate) fn inflate_when_misfit(
    plan_rig: &crate::plan::Rig,
    tests: &ChannelChi2,
    model: super::ModelKind,
    closed_form: bool,
    covariance: Option<&mut Vec<Vec<f64>>>,
    uncertainty: Option<&mut Uncertainty>,
    warnings: &mut Vec<String>,
) {
    let ratios = tests.map(|(chi2, dof)| birge_ratio(chi2, dof));
    if ratios.iter().all(Option::is_none) {
        return;
    }
    let mut failing = Vec::new();
    for (axis, ((chi2, dof), ratio)) in tests.iter().zip(&ratios).enumerate() {
        if let Some(ratio) = ratio {
            failing.push(format!(
                "channel {}: χ²/dof = {:.4} over {dof} degrees of freedom (99.9% limit {:.3}), uncertainties \
                 ×{ratio:.4}",
                AXIS_NAMES[axis],
                chi2 / *dof as f64,
                chi2_quantile_999(*dof) / *dof as f64
            ));
        }
    }
    let gravity_field = !matches!(plan_rig, crate::plan::Rig::Centrifuge(_));
    let hint = match model {
        _ if gravity_field => {
            "; in the gravity field this usually means a mount that is not exactly the plan's orientation (a \
             tilted position reads less than 1 g on its axis) or plateau deviations that understate the noise of \
             their means (drift); for orientations of your own use --plan free"
        }
        super::ModelKind::Linear => {
            "; if the sensor has a second-order response fit `--model quadratic` (lsq), otherwise look for \
             drifting or mislabelled plateaus"
        }
        super::ModelKind::Quadratic => {
            "; look for drifting or mislabelled plateaus, or standard deviations that understate the noise"
        }
    };
    let whose = if closed_form { " (χ² of the linear least-squares fit of the same plateaus)" } else { "" };
    warnings.push(format!(
        "the model does not fit the data{whose}: {}; the uncertainties and covariance of those channels \
         were multiplied by √(χ²/dof) (Birge ratio){hint}",
        failing.join("; ")
    ));
    let factor = ratios.map(|r| r.unwrap_or(1.0));
    if let Some(covariance) = covariance {
        let width = (covariance.len() / 3).max(1);
        for (p, row) in covariance.iter_mut().enumerate() {
            for (q, value) in row.iter_mut().enumerate() {
                let (a, b) = (factor.get(p / width).copied(), factor.get(q / width).copied());
                *value *= a.unwrap_or(1.0) * b.unwrap_or(1.0);
            }
        }
    }
    if let Some(u) = uncertainty {
        for (axis, ratio) in factor.iter().enumerate() {
            u.bias[axis] *= ratio;
            for value in u.matrix[axis].iter_mut() {
                *value *= ratio;
            }
            if let Some(k2) = u.second_order.as_mut() {
                k2[axis] *= ratio;
            }
        }
    }
}
