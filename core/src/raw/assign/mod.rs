//! Assignment of detected plateaus to the steps of a plan.
//!
//! Both rigs first build a rough linear model from the plateaus themselves, then match and refine:
//!
//! - **Centrifuge plans** are run in order, so the plateaus (in time order) are aligned to the plan's
//!   steps (position by position, step by step) by dynamic programming. A step may take a plateau
//!   whose mean lies within `max_error_g` of the step's predicted output (per channel, in g of that
//!   channel's scale), or stay missing at a high cost. Plateaus may be skipped: cheaply between
//!   positions (stops during handling, rests after a spin-down), dearly between two steps of one
//!   position. The first model comes from the spread of each channel: its range over the plateaus
//!   against the range of its element's input over the steps gives the scale, the midpoints the bias.
//!   The alignment is then repeated twice with a model fitted by least squares to the steps matched so
//!   far (per channel: bias and a row of `K`, with per-element inputs). When steps stay missing, the
//!   log may cover only part of the plan: the same is tried with the ranges of every contiguous run of
//!   positions, and the run that matches most steps wins. A log of one or two positions can be
//!   ambiguous (the same readings fit another pair of positions when the bias is unknown).
//! - **Gravity-field plans** need no order: each plateau's mean, with a bias estimate removed and each
//!   channel divided by its scale estimate, is a vector in g that should be about 1 g long and point
//!   along one axis. The bias and scale come from the extremes of each channel and are refined with the
//!   plateaus that sit on the axes. Tilted plateaus, and those whose length is not about 1 g, are
//!   rejected with the reason; when several plateaus share an orientation the longest is kept, or all
//!   are merged (`merge_duplicates`).
//!
//! The model assumes positive scale factors.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]
mod centrifuge;
mod gravity_field;
mod report;

use crate::model::SensorModel;
use crate::plan::{Plan, Rig};
use crate::plateau::{Plateau, SampleSpan};
use crate::raw::detect::DetectedPlateau;
use crate::{Error, Result, Vec3};
use centrifuge::assign_in_order;
use gravity_field::assign_by_direction;

#[derive(Debug, Clone, PartialEq)]
pub struct AssignOptions {
    /// Largest difference (g) between a plateau and a step's predicted output on any channel.
    pub max_error_g: f64,
    /// Gravity plans: largest angle (degrees) between a plateau's vector and its axis.
    pub max_tilt_deg: f64,
    /// Gravity plans: largest difference (g) between a plateau's vector length and 1 g.
    pub max_magnitude_error_g: f64,
    /// Gravity plans: merge several plateaus of one orientation instead of keeping the longest.
    pub merge_duplicates: bool,
}

impl AssignOptions {
    /// Checks every option against its bound; [`assign`] and the session call it.
    pub fn validate(&self) -> Result<()> {
        use crate::limits::check_above;
        check_above("max error", self.max_error_g, (0.0, 1e3), "g")?;
        check_above("max tilt", self.max_tilt_deg, (0.0, 90.0), "degrees")?;
        check_above("max magnitude error", self.max_magnitude_error_g, (0.0, 1.0), "g")
    }
}

impl Default for AssignOptions {
    fn default() -> AssignOptions {
        AssignOptions {
            max_error_g: 0.5,
            max_tilt_deg: 10.0,
            max_magnitude_error_g: 0.15,
            merge_duplicates: false,
        }
    }
}

/// One plan step and the plateau given to it.
#[derive(Debug, Clone, PartialEq)]
pub struct StepAssignment {
    /// Index into `plan.positions`.
    pub position: usize,
    pub label: String,
    pub set_g: f64,
    /// Index into the detected plateaus; `None` when the step is missing.
    pub plateau: Option<usize>,
    /// Other detected plateaus merged into this step (gravity plans with `merge_duplicates`).
    pub merged: Vec<usize>,
    /// Largest channel difference (g) between the plateau and the step's predicted output.
    pub error_g: Option<f64>,
}

/// A detected plateau that no step took, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct UnusedPlateau {
    pub index: usize,
    pub reason: String,
}

/// The result of [`assign`].
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    pub plan_name: String,
    /// Every step of the plan, in plan order.
    pub steps: Vec<StepAssignment>,
    pub unused: Vec<UnusedPlateau>,
    /// The rough model used for the predictions (output unit per g).
    pub rough_model: SensorModel,
    /// The detected plateaus, as given.
    pub detected: Vec<DetectedPlateau>,
}

impl Assignment {
    /// Steps without a plateau.
    pub fn missing(&self) -> impl Iterator<Item = &StepAssignment> {
        self.steps.iter().filter(|s| s.plateau.is_none())
    }

    /// The plateau table for the solvers: one row per assigned step, with span, std and count.
    pub fn plateaus(&self) -> Vec<Plateau> {
        self.steps
            .iter()
            .filter_map(|step| {
                let index = step.plateau?;
                let first = self.detected.get(index)?;
                let mut combined = first.clone();
                for &other in &step.merged {
                    if let Some(p) = self.detected.get(other) {
                        combined = merge_plateaus(&combined, p);
                    }
                }
                Some(Plateau {
                    position: step.position,
                    set_g: step.set_g,
                    mean: combined.mean,
                    std: Some(combined.std),
                    count: Some(combined.count),
                    mean_variance: combined.mean_variance,
                    span: Some(SampleSpan {
                        start: combined.start,
                        end: combined.end,
                        start_time_s: combined.start_time_s,
                        end_time_s: combined.end_time_s,
                    }),
                    omega_rad_s: None,
                    temperature_c: None,
                })
            })
            .collect()
    }
}

/// Pools two plateaus: counts add, means and variances combine.
pub fn merge_plateaus(a: &DetectedPlateau, b: &DetectedPlateau) -> DetectedPlateau {
    let n = a.count + b.count;
    let (na, nb, nf) = (a.count as f64, b.count as f64, n as f64);
    let mut merged = a.clone();
    for c in 0..3 {
        let delta = b.mean[c] - a.mean[c];
        merged.mean[c] = a.mean[c] + delta * nb / nf.max(1.0);
        let m2 = a.std[c] * a.std[c] * (na - 1.0).max(0.0)
            + b.std[c] * b.std[c] * (nb - 1.0).max(0.0)
            + delta * delta * na * nb / nf.max(1.0);
        merged.std[c] = (m2 / (nf - 1.0).max(1.0)).sqrt();
        merged.noise[c] =
            ((a.noise[c] * a.noise[c] * na + b.noise[c] * b.noise[c] * nb) / nf.max(1.0)).sqrt();
    }
    merged.start = a.start.min(b.start);
    merged.end = a.end.max(b.end);
    merged.start_time_s = if a.start <= b.start { a.start_time_s } else { b.start_time_s };
    merged.end_time_s = if a.end >= b.end { a.end_time_s } else { b.end_time_s };
    merged.count = n;
    merged.spikes = a.spikes + b.spikes;
    // The variance of the pooled mean: (na²·va + nb²·vb)/n², each from batch means or s²/n.
    merged.mean_variance = (a.mean_variance.is_some() || b.mean_variance.is_some()).then(|| {
        let of = |p: &DetectedPlateau, c: usize| {
            p.mean_variance.map_or(p.std[c] * p.std[c] / (p.count.max(1) as f64), |v| v[c])
        };
        std::array::from_fn(|c| (na * na * of(a, c) + nb * nb * of(b, c)) / (nf * nf).max(1.0))
    });
    merged
}

/// Assigns `detected` plateaus (in time order) to the steps of `plan`.
pub fn assign(plan: &Plan, detected: &[DetectedPlateau], options: &AssignOptions) -> Result<Assignment> {
    plan.validate()?;
    options.validate()?;
    if let Some(i) = detected.iter().position(|p| !p.mean.iter().chain(&p.std).all(|v| v.is_finite())) {
        return Err(Error::data(format!("detected plateau {i} has a value that is not finite")));
    }
    if plan.is_free() {
        return Ok(crate::raw::free::assign_free(plan, detected, options));
    }
    match plan.rig {
        Rig::Centrifuge(_) => Ok(assign_in_order(plan, detected, options)),
        Rig::GravityField { .. } => Ok(assign_by_direction(plan, detected, options)),
    }
}

/// A plan step with the input of each channel's element (g).
struct Step {
    position: usize,
    set_g: f64,
    /// `inputs[c]`: specific force at element `c`.
    inputs: [Vec3; 3],
}

fn plan_steps(plan: &Plan) -> Vec<Step> {
    let mut steps = Vec::new();
    for (index, position) in plan.positions.iter().enumerate() {
        for &set_g in &position.steps_g {
            steps.push(Step { position: index, set_g, inputs: plan.element_inputs(position, set_g) });
        }
    }
    steps
}

/// Largest per-channel difference (g) between a plateau and a step's prediction.
fn step_error(model: &SensorModel, step: &Step, plateau: &DetectedPlateau) -> f64 {
    let predicted = model.output_per_element(&step.inputs);
    let mut worst: f64 = 0.0;
    for c in 0..3 {
        let scale = model.matrix[c][c].abs().max(f64::MIN_POSITIVE);
        worst = worst.max((plateau.mean[c] - predicted[c]).abs() / scale);
    }
    if worst.is_finite() { worst } else { f64::INFINITY }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};
    use crate::simulate::paper_sensor;

    /// A detected plateau reading `mean`, `count` samples long, starting at `start`.
    fn plateau(mean: Vec3, start: u64, count: u64) -> DetectedPlateau {
        DetectedPlateau {
            start,
            end: start + count,
            start_time_s: None,
            end_time_s: None,
            count,
            spikes: 0,
            mean,
            std: [1e-4; 3],
            noise: [1e-4; 3],
            mean_variance: None,
        }
    }

    /// One plateau per step of `plan`, in order, read through `model`; extras inserted after `extra_after`.
    fn campaign(plan: &Plan, model: &SensorModel, extra_after: &[(usize, Vec3)]) -> Vec<DetectedPlateau> {
        let mut out = Vec::new();
        let mut k = 0;
        for position in &plan.positions {
            for &set_g in &position.steps_g {
                let mean = model.output_per_element(&plan.element_inputs(position, set_g));
                out.push(plateau(mean, out.len() as u64 * 1000, 500));
                for (after, input) in extra_after {
                    if *after == k {
                        out.push(plateau(model.output(*input), out.len() as u64 * 1000, 300));
                    }
                }
                k += 1;
            }
        }
        out
    }

    fn check_order(assignment: &Assignment, expected: &[Option<usize>]) {
        let got: Vec<Option<usize>> = assignment.steps.iter().map(|s| s.plateau).collect();
        assert_eq!(got, expected, "{}", assignment.report());
    }

    #[test]
    fn centrifuge_extras_and_missing_steps() {
        let plan = centrifuge12();
        let model = paper_sensor();
        // A tilted stop after position 1 and a rest after position 2's last step.
        let extras = [(3, [0.3, -0.9, 0.3]), (7, [0.0, -1.0, 0.0])];
        let detected = campaign(&plan, &model, &extras);
        assert_eq!(detected.len(), 50);
        let assignment = assign(&plan, &detected, &AssignOptions::default()).unwrap();
        let mut expected: Vec<Option<usize>> = (0..4).map(Some).collect();
        expected.extend((5..9).map(Some));
        expected.extend((10..50).map(Some));
        check_order(&assignment, &expected);
        assert_eq!(assignment.unused.iter().map(|u| u.index).collect::<Vec<_>>(), vec![4, 9]);
        assert_eq!(assignment.plateaus().len(), 48);

        // Drop position 3's 20 g plateau: that step is missing, the others unchanged.
        let mut fewer = detected.clone();
        fewer.remove(12);
        let assignment = assign(&plan, &fewer, &AssignOptions::default()).unwrap();
        let missing: Vec<(String, f64)> = assignment.missing().map(|s| (s.label.clone(), s.set_g)).collect();
        assert_eq!(missing, vec![("3".to_string(), 20.0)], "{}", assignment.report());
        assert!(assignment.report().contains("MISSING"));
    }

    #[test]
    fn a_log_that_stopped_early() {
        let plan = centrifuge12();
        let detected = campaign(&plan, &paper_sensor(), &[]);
        for positions in [3, 4, 6, 9] {
            let part = &detected[..positions * 4];
            let assignment = assign(&plan, part, &AssignOptions::default()).unwrap();
            let mut expected: Vec<Option<usize>> = (0..positions * 4).map(Some).collect();
            expected.resize(48, None);
            check_order(&assignment, &expected);
        }
    }

    #[test]
    fn gravity_by_direction() {
        let plan = tumble6();
        let model = SensorModel::linear(
            [10.0, -20.0, 5.0],
            [[2000.0, 15.0, -8.0], [4.0, 2050.0, 20.0], [-6.0, 9.0, 1980.0]],
        );
        let reading = |a: Vec3, start: u64, count: u64| plateau(model.output(a), start, count);
        let mut detected = vec![
            reading([0.0, 0.0, 1.0], 0, 400),
            reading([0.0, 0.0, -1.0], 1000, 400),
            reading([0.5, 0.0, 0.866], 2000, 400),
            reading([0.0, -1.0, 0.0], 3000, 400),
            reading([0.0, 1.0, 0.0], 4000, 400),
            reading([-1.0, 0.0, 0.0], 5000, 400),
            reading([1.0, 0.0, 0.0], 6000, 300),
            reading([1.0, 0.0, 0.0], 7000, 500),
            reading([0.0, 0.0, 0.5], 8000, 400),
        ];
        let assignment = assign(&plan, &detected, &AssignOptions::default()).unwrap();
        // x_p, x_a, y_p, y_a, z_p, z_a.
        check_order(&assignment, &[Some(7), Some(5), Some(4), Some(3), Some(0), Some(1)]);
        let reasons: Vec<(usize, &str)> =
            assignment.unused.iter().map(|u| (u.index, u.reason.as_str())).collect();
        assert!(
            reasons[0].0 == 2 && reasons[0].1.starts_with("tilted: 29.") && reasons[0].1.contains("+Z"),
            "{reasons:?}"
        );
        assert!(reasons[1].0 == 6 && reasons[1].1.contains("longer plateau 7"), "{reasons:?}");
        assert!(reasons[2].0 == 8 && reasons[2].1.contains("reads 0.50"), "{reasons:?}");

        let merged =
            assign(&plan, &detected, &AssignOptions { merge_duplicates: true, ..Default::default() })
                .unwrap();
        assert_eq!(merged.steps[0].merged, vec![6]);
        assert_eq!(merged.plateaus()[0].count, Some(800));

        detected[0].mean[1] = f64::NAN;
        assert!(assign(&plan, &detected, &AssignOptions::default()).is_err());
        assert!(assign(&plan, &[], &AssignOptions { max_error_g: -1.0, ..Default::default() }).is_err());
        let empty = assign(&plan, &[], &AssignOptions::default()).unwrap();
        assert_eq!(empty.missing().count(), 6);
    }
}
