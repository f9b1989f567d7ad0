//! The plan recognised from the data, for a log given without one.
//!
//! The detected plateaus decide, in this order:
//!
//! 1. **Accelerated.** The plateau lengths spread as a centrifuge run's do
//!    ([`crate::session::Spread::looks_accelerated`], the same measure the session's checks use): the
//!    centrifuge candidate (the preset `centrifuge12` in the CLI), with every check of the session.
//! 2. **Six axis-aligned orientations.** Under `tumble6`'s assignment the plateaus that lie off the
//!    axes (tilted beyond the tilt limit, or far from 1 g) are fewer than a quarter of the plateaus, or
//!    hold less than a quarter of their samples (short stops while the sensor is turned from one
//!    position to the next): `tumble6`. The others take a position or repeat one. A gap in the six is
//!    then a missing step, which the session reports with its usual checks.
//! 3. **Otherwise** the orientations are arbitrary: the `free` plan (the ellipsoid fit).
//!
//! A labelled log or a plateau table carries position labels instead of plateaus to look at: the
//! first candidate whose positions name every label is taken.

use crate::plan::{Plan, centrifuge12, free, tumble6};
use crate::raw::assign::{AssignOptions, Assignment, assign};
use crate::raw::detect::DetectedPlateau;
use crate::session::{OFF_ORIENTATION_SHARE, plateau_spread};
use crate::{Error, Result, SensorModel};

/// The plans recognition chooses from.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidates {
    /// Taken for accelerated logs.
    pub centrifuge: Plan,
    /// Taken for static logs in six axis-aligned orientations.
    pub six_position: Plan,
    /// Taken for static logs in other orientations.
    pub free: Plan,
}

impl Candidates {
    /// The presets `centrifuge12`, `tumble6` and `free`, with `gravity` (m/s²) when given.
    pub fn presets(gravity: Option<f64>) -> Candidates {
        let mut candidates = Candidates { centrifuge: centrifuge12(), six_position: tumble6(), free: free() };
        if let Some(g) = gravity {
            for plan in [&mut candidates.centrifuge, &mut candidates.six_position, &mut candidates.free] {
                plan.rig.set_gravity_m_s2(g);
            }
        }
        candidates
    }

    /// The presets at `plan`'s gravity, with `plan` as the centrifuge plan when it is one (a rig
    /// the user described).
    pub fn around(plan: &Plan) -> Candidates {
        let mut candidates = Candidates::presets(Some(plan.rig.gravity_m_s2()));
        if matches!(plan.rig, crate::plan::Rig::Centrifuge(_)) {
            candidates.centrifuge = plan.clone();
        }
        candidates
    }

    /// Every plan checked once.
    pub fn validate(&self) -> Result<()> {
        self.centrifuge.validate()?;
        self.six_position.validate()?;
        self.free.validate()
    }
}

/// The plan chosen and why.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanChoice {
    pub plan: Plan,
    pub reason: String,
}

/// Chooses a plan for the detected plateaus (see the module documentation).
pub fn recognise(
    detected: &[DetectedPlateau],
    candidates: &Candidates,
    options: &AssignOptions,
) -> Result<PlanChoice> {
    let count = detected.len();
    if count == 0 {
        return Err(Error::data(
            "no plateau was detected, so no plan can be recognised; give one with --plan",
        ));
    }
    let probe = Assignment {
        plan_name: String::new(),
        steps: Vec::new(),
        unused: Vec::new(),
        rough_model: SensorModel::linear([0.0; 3], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        detected: detected.to_vec(),
    };
    let spread = plateau_spread(&probe);
    if let Some(spread) = spread.filter(|s| s.looks_accelerated()) {
        return Ok(PlanChoice {
            plan: candidates.centrifuge.clone(),
            reason: format!(
                "the {count} plateaus' lengths differ by a factor of {:.1}, but a sensor at rest reads 1 g in every \
                 attitude: an accelerated log, so the centrifuge plan {}",
                spread.lengths, candidates.centrifuge.name
            ),
        });
    }
    let six = &candidates.six_position;
    let assignment = assign(six, detected, options)?;
    let found = assignment.steps.iter().filter(|s| s.plateau.is_some()).count();
    let off: Vec<usize> = assignment
        .unused
        .iter()
        .filter(|u| ["tilted", "reads", "points"].iter().any(|p| u.reason.starts_with(p)))
        .map(|u| u.index)
        .collect();
    let samples: u64 = detected.iter().map(|p| p.count).sum();
    let off_samples: u64 = off.iter().filter_map(|&i| detected.get(i)).map(|p| p.count).sum();
    let by_samples = if samples > 0 { off_samples as f64 / samples as f64 } else { 1.0 };
    let by_number = off.len() as f64 / count as f64;
    let steps = six.step_count();
    let lengths = spread
        .map(|s| format!("lengths within a factor of {:.2}", s.lengths))
        .unwrap_or_else(|| "too few plateaus to compare their lengths".to_string());
    if found > 0 && by_number.min(by_samples) < OFF_ORIENTATION_SHARE {
        let repeats = count - found - off.len();
        return Ok(PlanChoice {
            plan: six.clone(),
            reason: format!(
                "static plateaus ({lengths}); {found} of {steps} axis-aligned orientations of {} found{}{}: the \
                 six-position plan {}",
                six.name,
                if repeats > 0 { format!(", {repeats} more plateaus repeat them") } else { String::new() },
                if off.is_empty() {
                    ", none off the axes".to_string()
                } else {
                    format!(
                        ", {} of {count} off the axes with {:.0}% of the samples (less than a quarter: stops \
                         while turning)",
                        off.len(),
                        100.0 * by_samples
                    )
                },
                six.name
            ),
        });
    }
    Ok(PlanChoice {
        plan: candidates.free.clone(),
        reason: format!(
            "static plateaus ({lengths}) in orientations other than {}'s six: {} of {count} lie off the axes, \
             with {:.0}% of the samples ({found} of its {steps} orientations found), so the free plan {} \
             (ellipsoid fit)",
            six.name,
            off.len(),
            100.0 * by_samples,
            candidates.free.name
        ),
    })
}

/// Chooses a plan for position labels (a labelled log, a plateau table): labels with a set point
/// (`3@20`) name centrifuge steps; labels that are the six-position plan's own names (`x_p`) name its
/// positions. Labels naming neither are left to the plan's own notes.
pub fn recognise_labels(labels: &[String], candidates: &Candidates) -> Result<PlanChoice> {
    let named = |plan: &Plan| -> Vec<&str> {
        labels
            .iter()
            .map(String::as_str)
            .filter(|l| crate::raw::labelled::step_of_label(plan, l).is_ok() && l.parse::<usize>().is_err())
            .collect()
    };
    let centrifuge = &candidates.centrifuge;
    let accelerated: Vec<&str> = named(centrifuge)
        .into_iter()
        .filter(|l| {
            l.split_once('@')
                .and_then(|(_, s)| s.trim().trim_end_matches('g').trim().parse::<f64>().ok())
                .is_some_and(|s| s > 0.0)
        })
        .collect();
    if !accelerated.is_empty() {
        return Ok(PlanChoice {
            plan: centrifuge.clone(),
            reason: format!(
                "{} labels name accelerated steps of plan {} (e.g. {}): the centrifuge plan",
                accelerated.len(),
                centrifuge.name,
                accelerated[0]
            ),
        });
    }
    let six = &candidates.six_position;
    let positions: Vec<&str> =
        named(six).into_iter().filter(|l| six.positions.iter().any(|p| p.label == *l)).collect();
    if !positions.is_empty() {
        return Ok(PlanChoice {
            plan: six.clone(),
            reason: format!("the labels {} are positions of plan {}", positions.join(", "), six.name),
        });
    }
    Err(Error::data(format!(
        "the labels ({}) name steps of neither {} (like 3@20) nor {} (like x_p), so no plan can be recognised; \
         give one with --plan",
        if labels.is_empty() { "none".to_string() } else { labels.join(", ") },
        centrifuge.name,
        six.name
    )))
}
