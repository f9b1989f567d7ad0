//! Centrifuge plans: plateaus aligned to the steps in order by dynamic programming, then refined.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use super::report::format_g;
use super::{AssignOptions, Assignment, Step, StepAssignment, UnusedPlateau, plan_steps, step_error};
use crate::model::SensorModel;
use crate::plan::Plan;
use crate::raw::detect::DetectedPlateau;
use nalgebra::{Matrix4, Vector4};

/// Cost of a step left without a plateau.
const MISSING_COST: f64 = 2.0;
/// Cost of skipping a plateau between two steps of the same position.
const SKIP_INSIDE_COST: f64 = 0.3;
/// Cost of skipping a plateau between positions (handling stops, rests).
const SKIP_BETWEEN_COST: f64 = 0.01;
/// The plateau (index, error in g) taken by each step, in plan order.
type Matches = Vec<Option<(usize, f64)>>;

/// A channel's input must vary by more than this (g) over the steps to give a scale.
const MIN_INPUT_RANGE_G: f64 = 0.5;
/// Relative weight of the pull toward the prior in the refits.
const RIDGE: f64 = 1e-9;
/// The first alignment, with the rough model, accepts this many times `max_error_g`.
const FIRST_PASS_FACTOR: f64 = 4.0;

/// Scale and bias per channel from the ranges of outputs and inputs over the steps of positions
/// `positions` (the part of the plan the log is assumed to cover); no cross-coupling. A channel whose
/// input does not vary there takes the mean scale of the others. `None` when no channel varies.
pub(super) fn range_model(
    steps: &[Step],
    detected: &[DetectedPlateau],
    positions: std::ops::RangeInclusive<usize>,
) -> Option<SensorModel> {
    let mut bias = [0.0; 3];
    let mut matrix = [[0.0; 3]; 3];
    let mut determined = [false; 3];
    let mut spans = [(0.0, 0.0, 0.0); 3];
    for c in 0..3 {
        let (mut u_min, mut u_max) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in detected {
            u_min = u_min.min(p.mean[c]);
            u_max = u_max.max(p.mean[c]);
        }
        let (mut a_min, mut a_max) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in steps.iter().filter(|s| positions.contains(&s.position)) {
            a_min = a_min.min(s.inputs[c][c]);
            a_max = a_max.max(s.inputs[c][c]);
        }
        if !(u_min.is_finite() && a_min.is_finite()) {
            return None;
        }
        let input_range = a_max - a_min;
        let output_range = u_max - u_min;
        if input_range > MIN_INPUT_RANGE_G && output_range > 0.0 {
            matrix[c][c] = output_range / input_range;
            determined[c] = true;
        }
        spans[c] = (0.5 * (u_max + u_min), 0.5 * (a_max + a_min), 0.0);
    }
    let known: Vec<f64> = (0..3).filter(|&c| determined[c]).map(|c| matrix[c][c]).collect();
    if known.is_empty() {
        return None;
    }
    let typical = known.iter().sum::<f64>() / known.len() as f64;
    for c in 0..3 {
        if !determined[c] {
            matrix[c][c] = typical;
        }
        bias[c] = spans[c].0 - matrix[c][c] * spans[c].1;
    }
    Some(SensorModel::linear(bias, matrix))
}

/// Least squares per channel, `u_c = U0_c + K_c · a_c` over the matched pairs, with a slight pull of
/// `K` toward `prior` so that inputs that never vary leave their terms at the prior instead of making
/// the system singular. `None` if the fit is degenerate or gives a scale that is not positive.
pub(super) fn fit_linear(pairs: &[(&Step, &DetectedPlateau)], prior: &SensorModel) -> Option<SensorModel> {
    if pairs.len() < 2 {
        return None;
    }
    let mut bias = [0.0; 3];
    let mut matrix = [[0.0; 3]; 3];
    for c in 0..3 {
        let mut normal = Matrix4::<f64>::zeros();
        let mut rhs = Vector4::<f64>::zeros();
        for (step, plateau) in pairs {
            let a = step.inputs[c];
            let row = Vector4::new(1.0, a[0], a[1], a[2]);
            normal += row * row.transpose();
            rhs += row * plateau.mean[c];
        }
        let weight = RIDGE * (normal[(1, 1)] + normal[(2, 2)] + normal[(3, 3)]).max(1.0);
        for k in 0..3 {
            normal[(1 + k, 1 + k)] += weight;
            rhs[1 + k] += weight * prior.matrix[c][k];
        }
        let solution = normal.lu().solve(&rhs)?;
        if !solution.iter().all(|v| v.is_finite()) || solution[1 + c] <= 0.0 {
            return None;
        }
        bias[c] = solution[0];
        matrix[c] = [solution[1], solution[2], solution[3]];
    }
    let model = SensorModel::linear(bias, matrix);
    let condition = crate::model::condition_number(&model.matrix);
    if condition.is_finite() && condition < 1e6 { Some(model) } else { None }
}

/// Ordered alignment by dynamic programming; returns the plateau of each step.
pub(super) fn align(
    steps: &[Step],
    detected: &[DetectedPlateau],
    model: &SensorModel,
    tolerance: f64,
) -> Vec<Option<(usize, f64)>> {
    let m = steps.len();
    let n = detected.len();
    let width = n + 1;
    // cost[i * width + j]: best cost with the first i steps decided and the first j plateaus consumed.
    let mut cost = vec![f64::INFINITY; (m + 1) * width];
    // 0 = skip plateau, 1 = step missing, 2 = match.
    let mut choice = vec![0u8; (m + 1) * width];
    let mut error = Vec::with_capacity(m * n);
    for step in steps {
        for plateau in detected {
            error.push(step_error(model, step, plateau));
        }
    }
    let skip_cost = |i: usize| {
        // Skipping after step i (1-based count of decided steps), before step i + 1.
        if i > 0 && i < m && steps[i - 1].position == steps[i].position {
            SKIP_INSIDE_COST
        } else {
            SKIP_BETWEEN_COST
        }
    };
    cost[0] = 0.0;
    for i in 0..=m {
        for j in 0..=n {
            let here = i * width + j;
            if i == 0 && j == 0 {
                continue;
            }
            let mut best = f64::INFINITY;
            let mut best_choice = 0u8;
            if j > 0 {
                let c = cost[here - 1] + skip_cost(i);
                if c < best {
                    best = c;
                    best_choice = 0;
                }
            }
            if i > 0 {
                let c = cost[here - width] + MISSING_COST;
                if c < best {
                    best = c;
                    best_choice = 1;
                }
                if j > 0 {
                    let e = error[(i - 1) * n + (j - 1)];
                    if e <= tolerance {
                        let c = cost[here - width - 1] + e / tolerance;
                        if c < best {
                            best = c;
                            best_choice = 2;
                        }
                    }
                }
            }
            cost[here] = best;
            choice[here] = best_choice;
        }
    }
    let mut result = vec![None; m];
    let (mut i, mut j) = (m, n);
    while i > 0 || j > 0 {
        match choice[i * width + j] {
            2 if i > 0 && j > 0 => {
                result[i - 1] = Some((j - 1, error[(i - 1) * n + (j - 1)]));
                i -= 1;
                j -= 1;
            }
            1 if i > 0 => i -= 1,
            _ if j > 0 => j -= 1,
            _ => i -= 1,
        }
    }
    result
}

pub(super) fn step_name(plan: &Plan, step: &Step) -> String {
    let label = plan.positions.get(step.position).map_or("?", |p| p.label.as_str());
    format!("position {label} at {} g", format_g(step.set_g))
}

/// One alignment with the rough model at a wide tolerance, then two with fitted models.
pub(super) fn align_and_refine(
    steps: &[Step],
    detected: &[DetectedPlateau],
    rough: SensorModel,
    options: &AssignOptions,
) -> (Matches, SensorModel) {
    let mut model = rough;
    let mut matches = align(steps, detected, &model, FIRST_PASS_FACTOR * options.max_error_g);
    for _ in 0..2 {
        let pairs: Vec<(&Step, &DetectedPlateau)> = steps
            .iter()
            .zip(&matches)
            .filter_map(|(s, m)| m.and_then(|(j, _)| detected.get(j).map(|p| (s, p))))
            .collect();
        let Some(fitted) = fit_linear(&pairs, &model) else {
            break;
        };
        model = fitted;
        matches = align(steps, detected, &model, options.max_error_g);
    }
    (matches, model)
}

pub(super) fn assign_in_order(
    plan: &Plan,
    detected: &[DetectedPlateau],
    options: &AssignOptions,
) -> Assignment {
    let steps = plan_steps(plan);
    let last = plan.positions.len().saturating_sub(1);
    // First assume the log covers the whole plan; if steps are left missing, try every contiguous run
    // of positions (a log that starts late or stops early) and keep the hypothesis matching most.
    let mut best: Option<(Matches, SensorModel)> = None;
    let score = |matches: &[Option<(usize, f64)>]| {
        let found = matches.iter().filter(|m| m.is_some()).count();
        let error: f64 = matches.iter().flatten().map(|m| m.1).sum();
        (found, error)
    };
    // In order of preference (ties keep the earlier): the whole plan, a log that stopped early, one that
    // started late, then any other run.
    let mut hypotheses = vec![(0, last)];
    hypotheses.extend((0..last).rev().map(|b| (0, b)));
    hypotheses.extend((1..=last).map(|a| (a, last)));
    hypotheses.extend((1..last).flat_map(|a| (a..last).map(move |b| (a, b))));
    for (first, final_position) in hypotheses {
        if let Some((matches, _)) = &best
            && matches.iter().all(|m| m.is_some())
        {
            break;
        }
        let Some(rough) = range_model(&steps, detected, first..=final_position) else {
            continue;
        };
        let candidate = align_and_refine(&steps, detected, rough, options);
        let better = match &best {
            None => true,
            Some((matches, _)) => {
                let (found, error) = score(&candidate.0);
                let (best_found, best_error) = score(matches);
                found > best_found || (found == best_found && error < best_error)
            }
        };
        if better {
            best = Some(candidate);
        }
    }
    let (matches, model) = best.unwrap_or_else(|| {
        (
            vec![None; steps.len()],
            SensorModel::linear([0.0; 3], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        )
    });
    let mut used = vec![None; detected.len()];
    let step_assignments: Vec<StepAssignment> = steps
        .iter()
        .zip(&matches)
        .enumerate()
        .map(|(k, (step, m))| {
            if let Some((j, _)) = m
                && let Some(slot) = used.get_mut(*j)
            {
                *slot = Some(k);
            }
            StepAssignment {
                position: step.position,
                label: plan.positions.get(step.position).map_or(String::new(), |p| p.label.clone()),
                set_g: step.set_g,
                plateau: m.map(|(j, _)| j),
                merged: Vec::new(),
                error_g: m.map(|(_, e)| e),
            }
        })
        .collect();
    let mut unused = Vec::new();
    for (j, plateau) in detected.iter().enumerate() {
        if used[j].is_some() {
            continue;
        }
        // The assigned steps just before and after this plateau.
        let before = (0..j).rev().find_map(|i| used[i]);
        let after = (j + 1..detected.len()).find_map(|i| used[i]);
        let context = match (before, after) {
            (Some(b), _) => format!("after {}", step_name(plan, &steps[b])),
            (None, Some(a)) => format!("before {}", step_name(plan, &steps[a])),
            (None, None) => "no step assigned around it".to_string(),
        };
        // The closest step, preferring those near this place in the plan when several fit.
        let anchor = before.or(after).unwrap_or(0);
        let closest =
            steps.iter().enumerate().map(|(k, s)| (k, step_error(&model, s, plateau))).min_by(|a, b| {
                let fits = |e: f64| e <= options.max_error_g;
                fits(b.1)
                    .cmp(&fits(a.1))
                    .then_with(|| {
                        if fits(a.1) && fits(b.1) {
                            a.0.abs_diff(anchor).cmp(&b.0.abs_diff(anchor))
                        } else {
                            std::cmp::Ordering::Equal
                        }
                    })
                    .then(a.1.total_cmp(&b.1))
            });
        let reason = match closest {
            Some((k, e)) if e <= options.max_error_g => {
                let taken = matches[k]
                    .map_or(String::from("is missing"), |(other, _)| format!("took plateau {other}"));
                format!(
                    "{context}: reads like {} ({e:.3} g off), which {taken}; an extra rest or pause",
                    step_name(plan, &steps[k])
                )
            }
            Some((k, e)) => format!(
                "{context}: matches no step, the closest is {} at {e:.2} g off (a stop during handling?)",
                step_name(plan, &steps[k])
            ),
            None => "the plan has no steps".to_string(),
        };
        unused.push(UnusedPlateau { index: j, reason });
    }
    Assignment {
        plan_name: plan.name.clone(),
        steps: step_assignments,
        unused,
        rough_model: model,
        detected: detected.to_vec(),
    }
}
