//! One model fitted to the plateaus of several logs, each with its own plan (a centrifuge run and a
//! six-position tumble, say): IEEE 836 takes bias and scale factor from static positions and the
//! higher-order terms from the centrifuge, and a joint fit lets each set of plateaus constrain what it
//! determines best.
//!
//! The plans are merged into one: the positions of every source in turn, labelled `k.label` with `k`
//! the source's 1-based number, and the plateaus renumbered to match. Each position keeps its own
//! inputs: a gravity-field position joins a centrifuge rig as a position at rest (set point 0 only,
//! no measured rate), where [`Plan::element_inputs`] gives exactly its `ê_up`. The merged plan is then
//! fitted by [`crate::solve::lsq`] unchanged, with its uncertainties, χ² test per channel, outlier
//! refit, model selection and refusals. At most one centrifuge rig can take part (the rig sets the
//! per-element inputs); the joint fit uses its gravity, and a static source recorded with another g
//! is noted (its inputs are ±1 g of local gravity whatever the number). Free plans cannot join: their
//! gravity directions are unknowns of the ellipsoid fit, not inputs.
//!
//! Each source's share of the χ² is tested too: its squared normalised residuals summed over its
//! equations (3 per plateau) above the 99.9% quantile of χ² with that many degrees of freedom (a
//! conservative test, since the fit used some of them) mean that this file does not agree with the
//! others (another sensor, temperature or rig), and give a warning naming it.
//!
//! [`solve`] also fits each source alone with the joint fit's model, so that a report can say what
//! each source added: the parameters' standard uncertainties with and without it.

use crate::plan::{Plan, Position, Rig, SignedAxis};
use crate::solve::{Method, ModelChoice, Solution, SolveOptions};
use crate::{Error, Plateau, Result};

/// One log's plateaus under its own plan.
#[derive(Debug, Clone)]
pub struct Source {
    /// The file (or name) the plateaus came from.
    pub name: String,
    pub plan: Plan,
    pub plateaus: Vec<Plateau>,
}

/// What a source contributed to a joint fit.
#[derive(Debug, Clone)]
pub struct SourceFit {
    pub name: String,
    pub plan_name: String,
    /// Plateaus of this source in the merged table, `first..first + count`.
    pub first: usize,
    pub count: usize,
    /// Σ of the squared normalised residuals of this source's plateaus over its equations (3 per
    /// plateau), when the plateaus carry variances: about 1 when this source agrees with the model.
    pub chi2_per_equation: Option<f64>,
    /// The source fitted alone with the joint fit's model, or why it cannot be.
    pub alone: std::result::Result<Solution, String>,
}

/// A joint fit and each source's part in it.
#[derive(Debug, Clone)]
pub struct JointSolution {
    pub solution: Solution,
    pub sources: Vec<SourceFit>,
    /// The merged plan and plateau table that were fitted.
    pub plan: Plan,
    pub plateaus: Vec<Plateau>,
}

/// The sources' plans as one plan, and their plateaus renumbered into it; warnings about gravity.
pub fn merge(sources: &[Source]) -> Result<(Plan, Vec<Plateau>, Vec<String>)> {
    if sources.is_empty() {
        return Err(Error::data("a joint fit needs at least one source"));
    }
    let mut rig: Option<(usize, Rig)> = None;
    for (k, source) in sources.iter().enumerate() {
        source
            .plan
            .validate()
            .map_err(|e| Error::data(format!("{}: plan {}: {e}", source.name, source.plan.name)))?;
        if source.plan.is_free() {
            return Err(Error::invalid(
                "plan",
                format!(
                    "{} has the free plan {}: a free session cannot join a joint fit (its gravity directions are \
                     unknowns of the ellipsoid fit, not inputs); give it a plan with positions (tumble6) or fit \
                     it alone",
                    source.name, source.plan.name
                ),
            ));
        }
        if let Rig::Centrifuge(c) = &source.plan.rig {
            match &rig {
                Some((first, Rig::Centrifuge(other))) if other != c => {
                    return Err(Error::invalid(
                        "plan",
                        format!(
                            "{} and {} use different centrifuge rigs (radius, element positions or gravity): a \
                             joint fit takes one rig",
                            sources[*first].name, source.name
                        ),
                    ));
                }
                Some((_, Rig::Centrifuge(_))) => {}
                _ => rig = Some((k, source.plan.rig.clone())),
            }
        }
    }
    let (rig_source, rig) = rig.unwrap_or_else(|| (0, sources[0].plan.rig.clone()));
    let gravity = rig.gravity_m_s2();
    let mut warnings = Vec::new();
    for source in sources {
        let g = source.plan.rig.gravity_m_s2();
        if g != gravity {
            warnings.push(format!(
                "{} (plan {}) states g = {g} m/s², the joint fit uses {gravity} m/s² from {} (plan {}): its \
                 static inputs are ±1 g of local gravity either way; set --gravity to state one value",
                source.name, source.plan.name, sources[rig_source].name, sources[rig_source].plan.name
            ));
        }
    }
    let centrifuge = matches!(rig, Rig::Centrifuge(_));
    let mut positions = Vec::new();
    let mut plateaus = Vec::new();
    for (k, source) in sources.iter().enumerate() {
        let offset = positions.len();
        let static_source = !matches!(source.plan.rig, Rig::Centrifuge(_));
        for position in &source.plan.positions {
            let toward_centre = match (centrifuge && static_source, position.toward_centre) {
                // At rest the radial axis does not enter the inputs; any axis across `up` validates.
                (true, _) => Some(SignedAxis::new((position.up.axis + 1) % 3, true)),
                (false, toward) => toward,
            };
            positions.push(Position {
                label: format!("{}.{}", k + 1, position.label),
                toward_centre,
                up: position.up,
                steps_g: position.steps_g.clone(),
            });
        }
        for plateau in &source.plateaus {
            if plateau.position >= source.plan.positions.len() {
                return Err(Error::invalid(
                    format!("{} plateau", source.name),
                    format!(
                        "names position {} but plan {} has {}",
                        plateau.position + 1,
                        source.plan.name,
                        source.plan.positions.len()
                    ),
                ));
            }
            let mut joined = plateau.clone();
            joined.position += offset;
            if static_source {
                joined.omega_rad_s = None;
            }
            plateaus.push(joined);
        }
    }
    let names: Vec<&str> = sources.iter().map(|s| s.plan.name.as_str()).collect();
    let plan = Plan {
        name: format!("joint({})", names.join(" + ")),
        description: format!(
            "Joint fit of {} sources: {}",
            sources.len(),
            sources.iter().map(|s| format!("{} ({})", s.name, s.plan.name)).collect::<Vec<_>>().join(", ")
        ),
        rig,
        positions,
        // The rig's tolerances are the centrifuge's (or the first source's): one rig per joint fit.
        rig_uncertainty: sources
            .iter()
            .find(|s| matches!(s.plan.rig, Rig::Centrifuge(_)))
            .or(sources.first())
            .and_then(|s| s.plan.rig_uncertainty.clone()),
    };
    plan.validate()?;
    Ok((plan, plateaus, warnings))
}

/// Fits one model to all sources' plateaus (lsq only), and each source alone with that model.
pub fn solve(sources: &[Source], options: &SolveOptions) -> Result<JointSolution> {
    if options.method != Method::Lsq {
        return Err(Error::invalid(
            "method",
            format!("a joint fit of several files uses lsq; {} fits one plan's plateaus", options.method),
        ));
    }
    let (plan, plateaus, gravity_warnings) = merge(sources)?;
    let names: Vec<String> = sources.iter().map(|s| s.name.clone()).collect();
    let options = SolveOptions { source: names.join(" + "), ..options.clone() };
    let mut solution = crate::solve::calibrate(&plan, &plateaus, &options)?;
    let mut warnings = gravity_warnings;
    warnings.append(&mut solution.warnings);
    solution.set_warnings(warnings);
    let kind = solution.calibration.model_kind();
    let mut fits = Vec::new();
    let mut disagree = Vec::new();
    let mut first = 0;
    for source in sources {
        let count = source.plateaus.len();
        let range = first..first + count;
        let mut sum = 0.0;
        let mut equations = 0usize;
        let mut weighted = true;
        for residual in solution.residuals.iter().filter(|r| range.contains(&r.plateau)) {
            match residual.normalized {
                Some(z) => {
                    sum += z.iter().map(|v| v * v).sum::<f64>();
                    equations += 3;
                }
                None => weighted = false,
            }
        }
        let alone_options = SolveOptions {
            model: ModelChoice::Fixed(kind),
            source: source.name.clone(),
            exclude: Vec::new(),
            ..options.clone()
        };
        let alone = crate::solve::calibrate(&source.plan, &source.plateaus, &alone_options)
            .map_err(|e| e.to_string());
        if weighted && equations > 0 && sum > crate::solve::support::chi2_quantile_999(equations) {
            disagree.push(format!(
                "{} (plan {}) disagrees with the joint model: its {count} plateaus give χ² = {sum:.1} over \
                 {equations} equations, above the 99.9% quantile {:.1}; check that every file is of the same \
                 sensor, rig and conditions",
                source.name,
                source.plan.name,
                crate::solve::support::chi2_quantile_999(equations)
            ));
        }
        fits.push(SourceFit {
            name: source.name.clone(),
            plan_name: source.plan.name.clone(),
            first,
            count,
            chi2_per_equation: (weighted && equations > 0).then(|| sum / equations as f64),
            alone,
        });
        first += count;
    }
    if !disagree.is_empty() {
        let mut warnings = solution.warnings.clone();
        warnings.append(&mut disagree);
        solution.set_warnings(warnings);
    }
    Ok(JointSolution { solution, sources: fits, plan, plateaus })
}

/// The standard uncertainty of every parameter (in [`Solution::parameter_names`] order) from a
/// solution's covariance, `None` without one.
pub fn sigmas(solution: &Solution) -> Option<Vec<f64>> {
    let covariance = solution.covariance.as_ref()?;
    Some(
        (0..covariance.len())
            .map(|i| covariance[i].get(i).copied().unwrap_or(f64::NAN).max(0.0).sqrt())
            .collect(),
    )
}

/// A table of each parameter's σ in the joint fit and in each source's fit alone, in the paper's
/// parameter order.
pub fn sigma_table(joint: &JointSolution) -> String {
    use std::fmt::Write;
    let mut text = String::new();
    let names = &joint.solution.parameter_names;
    let Some(together) = sigmas(&joint.solution) else {
        return "the joint fit has no uncertainties to compare\n".to_string();
    };
    let alone: Vec<Option<Vec<f64>>> =
        joint.sources.iter().map(|s| s.alone.as_ref().ok().and_then(sigmas)).collect();
    let _ = write!(text, "{:<8} {:>12}", "σ", "joint");
    for (k, source) in joint.sources.iter().enumerate() {
        let _ = write!(
            text,
            " {:>12}",
            format!("{}. {}", k + 1, if source.alone.is_ok() { "alone" } else { "(none)" })
        );
    }
    text.push('\n');
    for i in crate::export::parameters::paper_order(names) {
        let name = &names[i];
        let _ = write!(text, "{:<8} {:>12.4e}", name, together.get(i).copied().unwrap_or(0.0));
        for sigmas in &alone {
            match sigmas.as_ref().and_then(|s| s.get(i)).filter(|v| v.is_finite()) {
                Some(v) => {
                    let _ = write!(text, " {v:>12.4e}");
                }
                None => {
                    let _ = write!(text, " {:>12}", "—");
                }
            }
        }
        text.push('\n');
    }
    for (k, source) in joint.sources.iter().enumerate() {
        let _ = write!(text, "{}. {} ({}, {} plateaus", k + 1, source.name, source.plan_name, source.count);
        if let Some(chi2) = source.chi2_per_equation {
            let _ = write!(text, ", χ² per equation in the joint fit {chi2:.2}");
        }
        match &source.alone {
            Ok(_) => text.push_str(")\n"),
            Err(why) => {
                let _ = writeln!(text, "; alone: {why})");
            }
        }
    }
    text
}
