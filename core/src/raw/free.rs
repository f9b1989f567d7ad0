//! Detected plateaus as the static intervals of a free plan (no positions, no steps).
//!
//! Every detected plateau is a candidate. A rough ellipsoid fit of their means
//! ([`crate::solve::free::rough_model`]) gives each one's magnitude in g; plateaus farther than the
//! assignment's `max_magnitude_error_g` from 1 g were not static (a moving vehicle, a hand pushing) and
//! are left unused with the reason, and the rough fit is repeated without them. With fewer than nine
//! plateaus there is no rough fit and all are kept; the solver then says what is missing.
//!
//! The result is an [`Assignment`] whose steps are the intervals, labelled 1, 2, … in log order, each
//! with its own `position` index, so the plateau table and the reports work unchanged.

use crate::raw::assign::{AssignOptions, Assignment, StepAssignment, UnusedPlateau};
use crate::raw::detect::DetectedPlateau;
use crate::solve::free::rough_model;
use crate::{Plan, SensorModel, Vec3};

/// Rounds of the rough fit and rejection.
const ROUNDS: usize = 3;

fn magnitude(model: &SensorModel, mean: Vec3) -> Option<f64> {
    let a = model.compensate(mean).ok()?;
    let length = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    length.is_finite().then_some(length)
}

/// The detected plateaus of a free plan as its intervals.
pub fn assign_free(plan: &Plan, detected: &[DetectedPlateau], options: &AssignOptions) -> Assignment {
    let mut kept: Vec<usize> = (0..detected.len()).collect();
    let mut unused: Vec<UnusedPlateau> = Vec::new();
    let mut model = None;
    for _ in 0..ROUNDS {
        let means: Vec<Vec3> = kept.iter().map(|&i| detected[i].mean).collect();
        let Some(rough) = rough_model(&means) else { break };
        let mut rejected = Vec::new();
        for &i in &kept {
            let length = magnitude(&rough, detected[i].mean);
            if length.is_none_or(|l| (l - 1.0).abs() > options.max_magnitude_error_g) {
                rejected.push((i, length));
            }
        }
        model = Some(rough);
        // Reject only a minority per round: a bad rough fit must not empty the table.
        if rejected.is_empty() || rejected.len() * 2 > kept.len() {
            break;
        }
        for (i, length) in rejected {
            kept.retain(|&k| k != i);
            unused.push(UnusedPlateau {
                index: i,
                reason: match length {
                    Some(l) => format!(
                        "reads {l:.3} g under a rough ellipsoid fit, more than {} g from 1 g: not static",
                        options.max_magnitude_error_g
                    ),
                    None => "has no magnitude under the rough ellipsoid fit".to_string(),
                },
            });
        }
    }
    unused.sort_by_key(|u| u.index);
    let steps = kept
        .iter()
        .enumerate()
        .map(|(k, &i)| StepAssignment {
            position: k,
            label: (k + 1).to_string(),
            set_g: 0.0,
            plateau: Some(i),
            merged: Vec::new(),
            error_g: model.as_ref().and_then(|m| magnitude(m, detected[i].mean)).map(|l| (l - 1.0).abs()),
        })
        .collect();
    let rough_model = model.unwrap_or_else(|| {
        SensorModel::linear([0.0; 3], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    });
    Assignment { plan_name: plan.name.clone(), steps, unused, rough_model, detected: detected.to_vec() }
}
