//! Gravity-field plans: plateaus matched to positions by the axis they point along.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use super::{AssignOptions, Assignment, StepAssignment, UnusedPlateau};
use crate::model::SensorModel;
use crate::plan::Plan;
use crate::raw::detect::DetectedPlateau;
use crate::{AXIS_NAMES, Vec3};

/// Where a plateau points, in g, under a bias and scale estimate.
pub(super) fn direction(plateau: &DetectedPlateau, bias: &Vec3, scale: &Vec3) -> Vec3 {
    let mut v = [0.0; 3];
    for c in 0..3 {
        v[c] = (plateau.mean[c] - bias[c]) / scale[c].max(f64::MIN_POSITIVE);
    }
    v
}

/// The signed axis closest to `v`, the tilt (degrees) from it and the length of `v`.
pub(super) fn nearest_axis(v: &Vec3) -> (usize, bool, f64, f64) {
    let length = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let axis = (0..3).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs())).unwrap_or(0);
    let tilt =
        if length > 0.0 { (v[axis].abs() / length).clamp(-1.0, 1.0).acos().to_degrees() } else { 90.0 };
    (axis, v[axis] >= 0.0, tilt, length)
}

pub(super) fn assign_by_direction(
    plan: &Plan,
    detected: &[DetectedPlateau],
    options: &AssignOptions,
) -> Assignment {
    // First estimate: midpoints and half ranges of each channel.
    let mut bias = [0.0; 3];
    let mut scale = [1.0; 3];
    for c in 0..3 {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in detected {
            lo = lo.min(p.mean[c]);
            hi = hi.max(p.mean[c]);
        }
        if lo.is_finite() && hi >= lo {
            bias[c] = 0.5 * (hi + lo);
            scale[c] = 0.5 * (hi - lo);
        }
    }
    // A channel whose axis was never turned up or down (missing positions), or that is stuck, spans
    // only its noise; its tiny range would make every plateau look tilted towards it. Borrow the
    // widest channel's scale.
    let widest = scale.iter().fold(0.0f64, |m, &s| m.max(s));
    for s in &mut scale {
        if *s < 0.2 * widest {
            *s = widest;
        }
        if !(s.is_finite() && *s > 0.0) {
            *s = 1.0;
        }
    }
    // Refine with the plateaus that point along an axis: those on another axis read the bias, those
    // on this axis give the scale.
    for _ in 0..2 {
        let classes: Vec<(usize, bool, f64, f64)> =
            detected.iter().map(|p| nearest_axis(&direction(p, &bias, &scale))).collect();
        let mut new_bias = bias;
        let mut new_scale = scale;
        for c in 0..3 {
            let mut zero: Vec<f64> = detected
                .iter()
                .zip(&classes)
                .filter(|(_, k)| k.0 != c && k.2 <= options.max_tilt_deg)
                .map(|(p, _)| p.mean[c])
                .collect();
            if zero.is_empty() {
                continue;
            }
            zero.sort_by(f64::total_cmp);
            new_bias[c] = zero[zero.len() / 2];
            let mut scales = Vec::new();
            for (p, k) in detected.iter().zip(&classes) {
                if k.0 == c && k.2 <= options.max_tilt_deg {
                    let s = if k.1 { p.mean[c] - new_bias[c] } else { new_bias[c] - p.mean[c] };
                    if s > 0.0 {
                        scales.push(s);
                    }
                }
            }
            if !scales.is_empty() {
                scales.sort_by(f64::total_cmp);
                new_scale[c] = scales[scales.len() / 2];
            }
        }
        bias = new_bias;
        scale = new_scale;
    }
    let mut matrix = [[0.0; 3]; 3];
    for c in 0..3 {
        matrix[c][c] = scale[c];
    }
    let rough_model = SensorModel::linear(bias, matrix);

    // Candidates per position: plateaus whose vector points along the position's up axis.
    let mut candidates: Vec<Vec<(usize, f64)>> = vec![Vec::new(); plan.positions.len()];
    let mut unused = Vec::new();
    for (j, plateau) in detected.iter().enumerate() {
        let v = direction(plateau, &bias, &scale);
        let (axis, positive, tilt, length) = nearest_axis(&v);
        let axis_name =
            format!("{}{}", if positive { '+' } else { '-' }, AXIS_NAMES[axis].to_ascii_uppercase());
        if tilt > options.max_tilt_deg {
            unused.push(UnusedPlateau {
                index: j,
                reason: format!("tilted: {tilt:.1}° from {axis_name}, more than {}°", options.max_tilt_deg),
            });
            continue;
        }
        if (length - 1.0).abs() > options.max_magnitude_error_g {
            unused.push(UnusedPlateau {
                index: j,
                reason: format!("reads {length:.3} g along {axis_name}; a static position reads about 1 g"),
            });
            continue;
        }
        match plan.positions.iter().position(|p| p.up.axis == axis && p.up.positive == positive) {
            Some(k) => {
                let error =
                    (0..3).map(|c| (v[c] - plan.positions[k].up.unit()[c]).abs()).fold(0.0f64, f64::max);
                candidates[k].push((j, error));
            }
            None => unused.push(UnusedPlateau {
                index: j,
                reason: format!("points {axis_name}, which is up in no position of the plan"),
            }),
        }
    }
    let mut steps = Vec::new();
    for (k, position) in plan.positions.iter().enumerate() {
        let list = &candidates[k];
        // The longest plateau wins (ties: the earliest).
        let best = list
            .iter()
            .copied()
            .max_by(|a, b| detected[a.0].count.cmp(&detected[b.0].count).then(b.0.cmp(&a.0)));
        let mut merged = Vec::new();
        if let Some((chosen, _)) = best {
            for &(j, _) in list {
                if j == chosen {
                    continue;
                }
                if options.merge_duplicates {
                    merged.push(j);
                } else {
                    unused.push(UnusedPlateau {
                        index: j,
                        reason: format!(
                            "also {} up; the longer plateau {chosen} (n = {}) was kept",
                            position.up, detected[chosen].count
                        ),
                    });
                }
            }
        }
        for &set_g in &position.steps_g {
            steps.push(StepAssignment {
                position: k,
                label: position.label.clone(),
                set_g,
                plateau: best.map(|b| b.0),
                merged: merged.clone(),
                error_g: best.map(|b| b.1),
            });
        }
    }
    unused.sort_by_key(|u| u.index);
    Assignment { plan_name: plan.name.clone(), steps, unused, rough_model, detected: detected.to_vec() }
}
