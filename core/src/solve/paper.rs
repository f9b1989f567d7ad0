//! The paper's closed form (Zhang et al. 2022, eq. 9-20), kept exactly as published.
//!
//! The twelve positions of [`crate::plan::centrifuge12`] come in six pairs, the same axis pointing
//! inward and then outward. Each pair gives two straight lines `U = k·a + b` (eq. 9-15), one for the
//! channel of the active (radial) axis and one for the channel of the axis pointing down, numbered by
//! channel within the pair as in eq. 15:
//!
//! | pair   | active, down | first line                   | second line                   |
//! |--------|--------------|------------------------------|-------------------------------|
//! | 1, 2   | X, Y         | U_x: k1 = k_xx, b1 = U0x − k_yx | U_y: k2 = k_xy, b2 = U0y − k_yy |
//! | 3, 4   | X, Z         | U_x: k3 = k_xx, b3 = U0x − k_zx | U_z: k4 = k_xz, b4 = U0z − k_zz |
//! | 5, 6   | Y, X         | U_x: k5 = k_yx, b5 = U0x − k_xx | U_y: k6 = k_yy, b6 = U0y − k_xy |
//! | 7, 8   | Y, Z         | U_y: k7 = k_yy, b7 = U0y − k_zy | U_z: k8 = k_yz, b8 = U0z − k_zz |
//! | 9, 10  | Z, X         | U_x: k9 = k_zx, b9 = U0x − k_xx | U_z: k10 = k_zz, b10 = U0z − k_xz |
//! | 11, 12 | Z, Y         | U_y: k11 = k_zy, b11 = U0y − k_yy | U_z: k12 = k_zz, b12 = U0z − k_yz |
//!
//! (`k_ij` = effect of input axis `i` on output axis `j`, the paper's naming.) Each line is an
//! ordinary least-squares fit over every plateau of its two positions. Then (eq. 16-19, restated in
//! the issue since the extraction lost them) `k_xx = (k1+k3)/2`, `k_yy = (k6+k7)/2`,
//! `k_zz = (k10+k12)/2`, `k_xy = k2`, `k_xz = k4`, `k_yx = k5`, `k_yz = k8`, `k_zx = k9`,
//! `k_zy = k11`, and the biases by eq. 20, each the mean of four estimates.
//!
//! # The simplification and its cost
//!
//! The abscissa of both lines of a pair is the input of the active element (Table 1's 27.78 g for
//! the x element at 0.463 m, and so on). The element of the down channel sits elsewhere and senses a
//! different centripetal input, so its line absorbs the difference. In positions 3/4 the z element
//! sits at 0.5 m and senses ±set g while the abscissa is the x element's 0.926·set or −1.074·set:
//! the z line's intercept `b4` takes about `k_xz · 0.074 · mean(set)`, and eq. 20 passes a quarter of
//! it to `U0z`. With the paper's own parameters (Table 2) and noise-free per-element plateaus of
//! `centrifuge12` (steps 0, 10, 20, 30 g), the largest errors this causes are 3.2e-4 V on `U0z`
//! (0.0074 g at k_zz = 0.04367 V/g) and 2.5e-6 V/g on a cross-coupling (`k_xz`); the scale factors
//! are exact. The test `simplification_cost_is_as_documented` measures it; [`crate::solve::lsq`]
//! has no such error.
//!
//! # Uncertainty
//!
//! When every plateau carries a standard deviation and count, the covariance is propagated exactly
//! through the (linear) estimator, in lsq's parameter order. The simplification's bias on the data
//! at hand is then estimated and added in quadrature: the closed form is run on noise-free plateaus
//! made from the linear least-squares model of the same plateaus (each element's own input), and
//! its difference from that model is [`crate::solve::Solution::closed_form_bias`].

use crate::solve::closed_form::{self, ClosedForm};
use crate::solve::support;
use crate::solve::{Method, ModelChoice, ModelKind, Solution, SolveOptions};
use crate::{Error, Plan, Plateau, Result, SensorModel};

/// Checks that `plan` has the twelve positions of the paper, in its order.
fn check_layout(plan: &Plan) -> Result<()> {
    if !matches!(plan.rig, crate::plan::Rig::Centrifuge(_)) {
        return Err(Error::invalid("plan", "the paper's method needs a centrifuge plan (centrifuge12)"));
    }
    let reference = crate::plan::centrifuge12();
    if plan.positions.len() != reference.positions.len() {
        return Err(Error::invalid(
            "plan",
            format!(
                "the paper's method needs the twelve positions of centrifuge12; {} has {}",
                plan.name,
                plan.positions.len()
            ),
        ));
    }
    for (index, (have, want)) in plan.positions.iter().zip(&reference.positions).enumerate() {
        if have.toward_centre != want.toward_centre || have.up != want.up {
            let show = |p: &crate::plan::Position| {
                let toward = p.toward_centre.map(|t| t.to_string()).unwrap_or_else(|| "none".to_string());
                format!("{toward} toward the centre, {} up", p.up)
            };
            return Err(Error::invalid(
                format!("position {}", index + 1),
                format!(
                    "has {} but the paper's method needs the centrifuge12 layout ({})",
                    show(have),
                    show(want)
                ),
            ));
        }
    }
    Ok(())
}

/// One fitted line and how its slope and intercept depend on each plateau mean.
struct Line {
    k: f64,
    b: f64,
    channel: usize,
    /// (plateau index, ∂k/∂mean, ∂b/∂mean).
    terms: Vec<(usize, f64, f64)>,
}

/// Ordinary least-squares line `y = k·x + b` through `(plateau, x, y)`, or `None` with fewer than
/// two distinct abscissae.
fn fit_line(points: &[(usize, f64, f64)], channel: usize) -> Option<Line> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let mean_x = points.iter().map(|p| p.1).sum::<f64>() / n;
    let mean_y = points.iter().map(|p| p.2).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.1 - mean_x).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.1 - mean_x) * (p.2 - mean_y)).sum();
    let spread = points.iter().fold(0.0f64, |m, p| m.max(p.1.abs()));
    if sxx.is_nan() || sxx <= (1e-9 * (1.0 + spread)).powi(2) * n {
        return None;
    }
    let k = sxy / sxx;
    let b = mean_y - k * mean_x;
    let terms = points
        .iter()
        .map(|&(index, x, _)| {
            let dk = (x - mean_x) / sxx;
            (index, dk, 1.0 / n - mean_x * dk)
        })
        .collect();
    (k.is_finite() && b.is_finite()).then_some(Line { k, b, channel, terms })
}

/// The twelve lines, numbered 1..=12 as in eq. 15 (index 0 of the result is line 1).
fn fit_lines(plan: &Plan, plateaus: &[Plateau], used: &[usize]) -> Result<Vec<Line>> {
    let mut lines = Vec::with_capacity(12);
    let mut missing = Vec::new();
    let mut missing_pairs = Vec::new();
    for pair in 0..6 {
        let first = &plan.positions[2 * pair];
        let (Some(toward), down) = (first.toward_centre, first.up.axis) else {
            return Err(Error::invalid(
                format!("position {}", 2 * pair + 1),
                "has no axis toward the centre",
            ));
        };
        let active = toward.axis;
        let mut channels = [active, down];
        channels.sort_unstable();
        for (line, &channel) in channels.iter().enumerate() {
            let number = 2 * pair + line + 1;
            let points: Vec<(usize, f64, f64)> = used
                .iter()
                .filter_map(|&i| Some((i, plateaus.get(i)?)))
                .filter(|(_, p)| p.position / 2 == pair)
                .filter_map(|(i, p)| {
                    plan.positions.get(p.position)?;
                    let input = plan.plateau_inputs(p)[active][active];
                    Some((i, input, p.mean[channel]))
                })
                .collect();
            match fit_line(&points, channel) {
                Some(fitted) => lines.push(fitted),
                None => {
                    missing.push(format!("k{number}"));
                    missing.push(format!("b{number}"));
                    let pair_name = format!("{} and {}", 2 * pair + 1, 2 * pair + 2);
                    if !missing_pairs.contains(&pair_name) {
                        missing_pairs.push(pair_name);
                    }
                }
            }
        }
    }
    if !missing.is_empty() {
        return Err(Error::Undetermined {
            parameters: missing,
            reason: format!(
                "the lines of positions {} need plateaus at two or more different set points",
                missing_pairs.join("; ")
            ),
        });
    }
    Ok(lines)
}

/// Parameters in lsq's order (`U0x, k_xx, k_yx, k_zx, U0y, ...`).
fn parameter_vector(model: &SensorModel) -> [f64; 12] {
    let mut out = [0.0; 12];
    for channel in 0..3 {
        out[4 * channel] = model.bias[channel];
        out[4 * channel + 1..4 * channel + 4].copy_from_slice(&model.matrix[channel]);
    }
    out
}

/// Covariance of the parameters (lsq's order) when every used plateau has a variance: the
/// estimator is linear in the plateau means, so `J·diag(var)·Jᵀ` is exact.
fn covariance(lines: &[Line], plateaus: &[Plateau]) -> Option<Vec<Vec<f64>>> {
    let mut jacobian = vec![vec![0.0; 3 * plateaus.len()]; 12];
    for (line_index, line) in lines.iter().enumerate() {
        let number = line_index + 1;
        let mut unit = [0.0; 13];
        unit[number] = 1.0;
        let by_k = parameter_vector(&model_from_lines(&unit, &[0.0; 13]));
        let by_b = parameter_vector(&model_from_lines(&[0.0; 13], &unit));
        for &(index, dk, db) in &line.terms {
            for (p, row) in jacobian.iter_mut().enumerate() {
                row[3 * index + line.channel] += by_k[p] * dk + by_b[p] * db;
            }
        }
    }
    support::propagate(&jacobian, plateaus)
}

/// The model from the twelve lines by eq. 16-20.
pub fn model_from_lines(k: &[f64; 13], b: &[f64; 13]) -> SensorModel {
    let k_xx = (k[1] + k[3]) / 2.0;
    let k_yy = (k[6] + k[7]) / 2.0;
    let k_zz = (k[10] + k[12]) / 2.0;
    let (k_xy, k_xz, k_yx, k_yz, k_zx, k_zy) = (k[2], k[4], k[5], k[8], k[9], k[11]);
    // Eq. 20.
    let u0x = ((b[1] + k[5]) + (b[3] + k[9]) + (b[5] + k_xx) + (b[9] + k_xx)) / 4.0;
    let u0y = ((b[6] + k[2]) + (b[7] + k[11]) + (b[2] + k_yy) + (b[11] + k_yy)) / 4.0;
    let u0z = ((b[10] + k[4]) + (b[12] + k[8]) + (b[4] + k_zz) + (b[8] + k_zz)) / 4.0;
    // Row = output axis: row x is [k_xx, k_yx, k_zx].
    SensorModel::linear([u0x, u0y, u0z], [[k_xx, k_yx, k_zx], [k_xy, k_yy, k_zy], [k_xz, k_yz, k_zz]])
}

pub fn solve(plan: &Plan, plateaus: &[Plateau], options: &SolveOptions) -> Result<Solution> {
    plan.validate()?;
    if options.model == ModelChoice::Fixed(ModelKind::Quadratic) {
        return Err(Error::invalid(
            "model",
            "the paper's closed form is linear only; use the lsq method for a quadratic model",
        ));
    }
    check_layout(plan)?;
    support::validate_plateaus(plan, plateaus)?;
    let support::Screened { used, excluded, mut warnings } = support::screen(plan, plateaus, options)?;
    let lines = fit_lines(plan, plateaus, &used)?;
    let mut k = [0.0; 13];
    let mut b = [0.0; 13];
    for (index, line) in lines.iter().enumerate() {
        k[index + 1] = line.k;
        b[index + 1] = line.b;
    }
    let model = model_from_lines(&k, &b);
    let mut covariance = covariance(&lines, plateaus);
    warnings.push(
        "paper method: both lines of a pair use the active element's input (the paper's simplification); \
         lsq uses each element's own input"
            .to_string(),
    );
    let bias = closed_form_bias(plan, plateaus, &used, options);
    if let Some(bias) = &bias {
        if let Some(covariance) = covariance.as_mut() {
            for (p, value) in bias.iter().enumerate() {
                covariance[p][p] += value * value;
            }
        }
        let names = super::lsq::parameter_names(ModelKind::Linear);
        if let Some((p, value)) = bias.iter().enumerate().max_by(|a, b| a.1.abs().total_cmp(&b.1.abs())) {
            warnings.push(format!(
                "paper method: its simplification biases the result on these plateaus (the closed form run on \
                 the least-squares model's noise-free plateaus), by up to {value:.3e} on {}; the bias is added \
                 to each parameter's uncertainty",
                names[p]
            ));
        }
    }
    let mut solution = closed_form::closed_form_solution(
        ClosedForm { method: Method::Paper, model, plan, plateaus, used, excluded, warnings, covariance },
        options,
    )?;
    solution.closed_form_bias = bias.map(|b| b.to_vec());
    Ok(solution)
}

/// The closed form's own systematic error on these plateaus, per parameter in lsq's order: the
/// closed form run on the noise-free plateaus of the linear least-squares model of the same data,
/// minus that model. `None` when the least-squares fit cannot be made.
fn closed_form_bias(
    plan: &Plan,
    plateaus: &[Plateau],
    used: &[usize],
    options: &SolveOptions,
) -> Option<[f64; 12]> {
    let lsq_options = SolveOptions {
        outlier_threshold: None,
        allow_exact: true,
        exclude: Vec::new(),
        rails: None,
        ..options.clone()
    }
    .with_model(ModelKind::Linear);
    let subset: Vec<Plateau> = used.iter().map(|&i| plateaus[i].clone()).collect();
    let reference = super::lsq::solve(plan, &subset, &lsq_options).ok()?.calibration.model;
    let ideal: Vec<Plateau> = subset
        .iter()
        .map(|p| {
            let mut q = p.clone();
            q.mean = reference.output_per_element(&plan.plateau_inputs(p));
            q
        })
        .collect();
    let all: Vec<usize> = (0..ideal.len()).collect();
    let lines = fit_lines(plan, &ideal, &all).ok()?;
    let mut k = [0.0; 13];
    let mut b = [0.0; 13];
    for (index, line) in lines.iter().enumerate() {
        k[index + 1] = line.k;
        b[index + 1] = line.b;
    }
    let closed = parameter_vector(&model_from_lines(&k, &b));
    let truth = parameter_vector(&reference);
    let bias: [f64; 12] = std::array::from_fn(|p| closed[p] - truth[p]);
    bias.iter().all(|v| v.is_finite()).then_some(bias)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};
    use crate::simulate::plateaus::{Physics, plateaus_from_model, table2_model};

    fn max_difference(a: &SensorModel, b: &SensorModel) -> (f64, f64) {
        a.largest_differences(b)
    }

    #[test]
    fn exact_under_its_own_simplification() {
        let plan = centrifuge12();
        let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PaperSimplified);
        let solution = solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
        let (bias, matrix) = max_difference(&solution.calibration.model, &table2_model());
        assert!(bias < 1e-12 && matrix < 1e-12, "{bias} {matrix}");
    }

    #[test]
    fn simplification_cost_is_as_documented() {
        let plan = centrifuge12();
        let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        let model = solve(&plan, &plateaus, &SolveOptions::default()).unwrap().calibration.model;
        let (bias, matrix) = max_difference(&model, &table2_model());
        assert!(bias > 2.5e-4 && bias < 4e-4, "bias error {bias}");
        assert!(matrix > 1.5e-6 && matrix < 4e-6, "matrix error {matrix}");
        // The largest errors are on U0z and k_xz (matrix[2][0]).
        assert_eq!((model.bias[2] - table2_model().bias[2]).abs(), bias);
        assert_eq!((model.matrix[2][0] - table2_model().matrix[2][0]).abs(), matrix);
    }

    #[test]
    fn its_own_bias_is_estimated_and_covered() {
        use crate::simulate::plateaus::{PlateauNoise, noisy_plateaus_from_model};
        let plan = centrifuge12();
        let truth = table2_model();
        // Low noise: the simplification's 3.2e-4 V on U0z is hundreds of noise σ.
        let noise = PlateauNoise { std: [1e-5; 3], count: 1000, seed: 11 };
        let plateaus = noisy_plateaus_from_model(&plan, &truth, Physics::PerElement, &noise).unwrap();
        let solution = solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
        let bias = solution.closed_form_bias.as_ref().unwrap();
        let error = solution.calibration.model.bias[2] - truth.bias[2];
        assert!((bias[8] - error).abs() < 1e-6, "estimated {} vs actual {error}", bias[8]);
        let u = solution.calibration.uncertainty.as_ref().unwrap();
        assert!(
            error.abs() <= 1.01 * u.bias[2] && u.bias[2] < 2.0 * error.abs(),
            "{error} vs u {}",
            u.bias[2]
        );
        assert!(solution.warnings.iter().any(|w| w.contains("U0z")), "{:?}", solution.warnings);
    }

    #[test]
    fn refuses_other_layouts_and_thin_data() {
        let plan = tumble6();
        let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        assert!(matches!(
            solve(&plan, &plateaus, &SolveOptions::default()),
            Err(Error::InvalidParameter { .. })
        ));
        let mut swapped = centrifuge12();
        swapped.positions.swap(0, 1);
        let message = solve(
            &swapped,
            &plateaus_from_model(&swapped, &table2_model(), Physics::PerElement),
            &SolveOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(message.contains("position 1"), "{message}");
        let plan = centrifuge12();
        let thin: Vec<Plateau> = plateaus_from_model(&plan, &table2_model(), Physics::PerElement)
            .into_iter()
            .filter(|p| p.position >= 2 || p.set_g == 0.0)
            .collect();
        match solve(&plan, &thin, &SolveOptions::default()) {
            Err(Error::Undetermined { parameters, .. }) => assert_eq!(parameters, ["k1", "b1", "k2", "b2"]),
            other => panic!("{other:?}"),
        }
    }
}
