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

use crate::model::SensorModel;
use crate::plan::{Plan, Rig};
use crate::plateau::{Plateau, SampleSpan};
use crate::raw::detect::DetectedPlateau;
use crate::{AXIS_NAMES, Error, Result, Vec3};
use nalgebra::{Matrix4, Vector4};
use std::fmt::Write;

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
                    span: Some(SampleSpan {
                        start: combined.start,
                        end: combined.end,
                        start_time_s: combined.start_time_s,
                        end_time_s: combined.end_time_s,
                    }),
                    omega_rad_s: None,
                })
            })
            .collect()
    }

    /// A human-readable report: each step and its plateau (or missing), each unused plateau and why.
    pub fn report(&self) -> String {
        let mut text = String::new();
        let found = self.steps.iter().filter(|s| s.plateau.is_some()).count();
        let _ = writeln!(
            text,
            "{} of {} steps of plan {} assigned; {} detected plateaus, {} unused.",
            found,
            self.steps.len(),
            self.plan_name,
            self.detected.len(),
            self.unused.len()
        );
        for step in &self.steps {
            match step.plateau.and_then(|i| self.detected.get(i).map(|p| (i, p))) {
                Some((index, plateau)) => {
                    let _ = write!(
                        text,
                        "  position {:>4} at {:>6} g: plateau {:>3}, samples {}..{}{}, n = {}, off by {:.3} g",
                        step.label,
                        format_g(step.set_g),
                        index,
                        plateau.start,
                        plateau.end,
                        format_times(plateau),
                        plateau.count,
                        step.error_g.unwrap_or(0.0)
                    );
                    if !step.merged.is_empty() {
                        let list: Vec<String> = step.merged.iter().map(|i| i.to_string()).collect();
                        let _ = write!(text, " (merged with {})", list.join(", "));
                    }
                    text.push('\n');
                }
                None => {
                    let _ = writeln!(
                        text,
                        "  position {:>4} at {:>6} g: MISSING",
                        step.label,
                        format_g(step.set_g)
                    );
                }
            }
        }
        for unused in &self.unused {
            if let Some(p) = self.detected.get(unused.index) {
                let _ = writeln!(
                    text,
                    "  unused plateau {:>3}, samples {}..{}{}: {}",
                    unused.index,
                    p.start,
                    p.end,
                    format_times(p),
                    unused.reason
                );
            }
        }
        text
    }
}

fn format_g(value: f64) -> String {
    let text = format!("{value:.3}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    text.to_string()
}

fn format_times(p: &DetectedPlateau) -> String {
    match (p.start_time_s, p.end_time_s) {
        (Some(a), Some(b)) => format!(" ({a:.2}-{b:.2} s)"),
        _ => String::new(),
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
    merged
}

/// Assigns `detected` plateaus (in time order) to the steps of `plan`.
pub fn assign(plan: &Plan, detected: &[DetectedPlateau], options: &AssignOptions) -> Result<Assignment> {
    plan.validate()?;
    for (name, value) in [
        ("max error", options.max_error_g),
        ("max tilt", options.max_tilt_deg),
        ("max magnitude error", options.max_magnitude_error_g),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(Error::invalid(name, format!("must be a positive number, got {value}")));
        }
    }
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

/// Scale and bias per channel from the ranges of outputs and inputs over the steps of positions
/// `positions` (the part of the plan the log is assumed to cover); no cross-coupling. A channel whose
/// input does not vary there takes the mean scale of the others. `None` when no channel varies.
fn range_model(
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
fn fit_linear(pairs: &[(&Step, &DetectedPlateau)], prior: &SensorModel) -> Option<SensorModel> {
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
fn align(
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

fn step_name(plan: &Plan, step: &Step) -> String {
    let label = plan.positions.get(step.position).map_or("?", |p| p.label.as_str());
    format!("position {label} at {} g", format_g(step.set_g))
}

/// One alignment with the rough model at a wide tolerance, then two with fitted models.
fn align_and_refine(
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

fn assign_in_order(plan: &Plan, detected: &[DetectedPlateau], options: &AssignOptions) -> Assignment {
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

/// Where a plateau points, in g, under a bias and scale estimate.
fn direction(plateau: &DetectedPlateau, bias: &Vec3, scale: &Vec3) -> Vec3 {
    let mut v = [0.0; 3];
    for c in 0..3 {
        v[c] = (plateau.mean[c] - bias[c]) / scale[c].max(f64::MIN_POSITIVE);
    }
    v
}

/// The signed axis closest to `v`, the tilt (degrees) from it and the length of `v`.
fn nearest_axis(v: &Vec3) -> (usize, bool, f64, f64) {
    let length = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let axis = (0..3).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs())).unwrap_or(0);
    let tilt =
        if length > 0.0 { (v[axis].abs() / length).clamp(-1.0, 1.0).acos().to_degrees() } else { 90.0 };
    (axis, v[axis] >= 0.0, tilt, length)
}

fn assign_by_direction(plan: &Plan, detected: &[DetectedPlateau], options: &AssignOptions) -> Assignment {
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
