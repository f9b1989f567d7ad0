//! Monte Carlo study of the solvers on seeded noisy `centrifuge12` plateau tables.
//!
//! Every run draws a plateau table from Table 2's parameters (Zhang et al. 2022, read from
//! `tables.json`) on the kinematic oracle's rig ([`crate::oracle`], the full specific force at each
//! element) with white noise, and solves it with `lsq` and `paper` under the nominal plan. Per parameter the study compares
//! the scatter of the estimates with the standard uncertainty `lsq` reports, counts how often the
//! 95% interval (±1.96σ) covers the truth, and compares the scatter of both methods.

use crate::oracle::{Rig, Sensor, Step, from_plan};
use crate::rig_sim::{PlateauNoise, noisy_plateau_table, plateau_table, table2_sensor};
use accelcal::plan::centrifuge12;
use accelcal::solve::{ModelKind, SolveOptions, lsq, paper};
use accelcal::{Plateau, SensorModel, Vec3};

fn table2_model() -> SensorModel {
    table2_sensor(false).to_model(false)
}

/// The oracle's rig and positions for centrifuge12 (nominal, no rig errors).
fn nominal_rig() -> (Rig, Vec<Step>) {
    from_plan(&centrifuge12())
}

fn clean_plateaus(model: &SensorModel) -> Vec<Plateau> {
    let (rig, steps) = nominal_rig();
    plateau_table(&rig, &steps, &Sensor::from_model(model))
}

fn noisy_plateaus(model: &SensorModel, config: &MonteCarloConfig, seed: u64) -> Vec<Plateau> {
    let (rig, steps) = nominal_rig();
    let noise = PlateauNoise { std: config.noise_std, count: config.count, seed };
    noisy_plateau_table(&rig, &steps, &Sensor::from_model(model), &noise)
}

/// Two-sided 95% quantile of the normal distribution.
pub const Z95: f64 = 1.959964;

#[derive(Debug, Clone)]
pub struct MonteCarloConfig {
    pub runs: usize,
    pub first_seed: u64,
    /// Standard deviation of one sample per channel (V).
    pub noise_std: Vec3,
    /// Samples averaged per plateau.
    pub count: u64,
}

impl Default for MonteCarloConfig {
    fn default() -> MonteCarloConfig {
        MonteCarloConfig { runs: 300, first_seed: 1, noise_std: [1e-3, 1.5e-3, 1.5e-3], count: 500 }
    }
}

/// Statistics of one parameter over all runs.
#[derive(Debug, Clone)]
pub struct ParameterStats {
    pub name: String,
    pub truth: f64,
    pub lsq_mean: f64,
    /// Sample standard deviation of the lsq estimates.
    pub lsq_scatter: f64,
    /// RMS of the standard uncertainties lsq reported.
    pub lsq_reported: f64,
    /// Fraction of runs whose 95% interval covers the truth.
    pub lsq_coverage: f64,
    pub paper_mean: f64,
    pub paper_scatter: f64,
    /// Exact standard deviation of lsq under the configured noise (its covariance with the true
    /// variances).
    pub lsq_exact: f64,
    /// Exact standard deviation of paper under the configured noise (the variances propagated
    /// through its linear map).
    pub paper_exact: f64,
}

impl ParameterStats {
    /// Scatter over reported uncertainty (1 when the uncertainties are honest).
    pub fn scatter_ratio(&self) -> f64 {
        self.lsq_scatter / self.lsq_reported
    }
}

#[derive(Debug, Clone)]
pub struct MonteCarloReport {
    pub config: MonteCarloConfig,
    pub parameters: Vec<ParameterStats>,
    /// Runs in which lsq flagged an outlier (it keeps the full fit as its main result).
    pub runs_with_outlier_flags: usize,
}

/// Parameters of a model in lsq's covariance order (U0x, k_xx, k_yx, k_zx, U0y, ...).
pub fn parameter_vector(model: &SensorModel) -> Vec<f64> {
    (0..3).flat_map(|c| [model.bias[c], model.matrix[c][0], model.matrix[c][1], model.matrix[c][2]]).collect()
}

fn mean_and_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, variance.sqrt())
}

/// The paper method's reported standard deviations without its closed-form bias: the noise part.
pub fn paper_reported_standard_deviations(config: &MonteCarloConfig) -> Vec<f64> {
    let plan = centrifuge12();
    let mut plateaus = clean_plateaus(&table2_model());
    for plateau in &mut plateaus {
        plateau.std = Some(config.noise_std);
        plateau.count = Some(config.count);
    }
    let solution = paper::solve(&plan, &plateaus, &SolveOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    // The reported variance is the noise's plus the square of the closed form's own bias.
    let bias = solution.closed_form_bias.unwrap_or_else(|| panic!("paper gave no closed-form bias"));
    let covariance = solution.covariance.unwrap_or_else(|| panic!("paper gave no covariance"));
    (0..covariance.len()).map(|p| (covariance[p][p] - bias[p] * bias[p]).max(0.0).sqrt()).collect()
}

/// Exact standard deviations of lsq and paper under the configured noise, per parameter.
///
/// lsq's come from its covariance on noise-free plateaus that carry the true deviations. paper is
/// linear in the plateau means, so its map is found column by column (a unit change of one mean)
/// and the variances of the means propagated through it.
pub fn exact_standard_deviations(config: &MonteCarloConfig) -> (Vec<f64>, Vec<f64>) {
    let plan = centrifuge12();
    let options = SolveOptions::default();
    let mut plateaus = clean_plateaus(&table2_model());
    for plateau in &mut plateaus {
        plateau.std = Some(config.noise_std);
        plateau.count = Some(config.count);
    }
    let fit = lsq::solve(&plan, &plateaus, &options).unwrap_or_else(|e| panic!("lsq: {e}"));
    let covariance = fit.covariance.unwrap_or_else(|| panic!("lsq gave no covariance"));
    let lsq_exact: Vec<f64> = (0..covariance.len()).map(|p| covariance[p][p].sqrt()).collect();
    let estimate = |plateaus: &[accelcal::Plateau]| {
        // Drop the deviations so that only the means matter.
        let plateaus: Vec<accelcal::Plateau> =
            plateaus.iter().map(|p| accelcal::Plateau { std: None, count: None, ..p.clone() }).collect();
        let plateaus = &plateaus[..];
        let solution = paper::solve(&plan, plateaus, &options).unwrap_or_else(|e| panic!("paper: {e}"));
        parameter_vector(&solution.calibration.model)
    };
    let base = estimate(&plateaus);
    let mut paper_variance = vec![0.0; base.len()];
    let step = 1e-3;
    for index in 0..plateaus.len() {
        for channel in 0..3 {
            let mut changed = plateaus.clone();
            changed[index].mean[channel] += step;
            let moved = estimate(&changed);
            let variance_of_mean = config.noise_std[channel].powi(2) / config.count as f64;
            for (p, total) in paper_variance.iter_mut().enumerate() {
                let gain = (moved[p] - base[p]) / step;
                *total += gain * gain * variance_of_mean;
            }
        }
    }
    (lsq_exact, paper_variance.iter().map(|v| v.sqrt()).collect())
}

pub fn run(config: &MonteCarloConfig) -> MonteCarloReport {
    let (lsq_exact, paper_exact) = exact_standard_deviations(config);
    let plan = centrifuge12();
    let truth_model = table2_model();
    let truth = parameter_vector(&truth_model);
    let names = lsq::parameter_names(ModelKind::Linear);
    let options = SolveOptions::default();
    let width = truth.len();
    let mut lsq_estimates = vec![Vec::with_capacity(config.runs); width];
    let mut paper_estimates = vec![Vec::with_capacity(config.runs); width];
    let mut reported_sq = vec![0.0; width];
    let mut covered = vec![0usize; width];
    let mut flagged = 0;
    for run in 0..config.runs {
        let plateaus = noisy_plateaus(&truth_model, config, config.first_seed + run as u64);
        let fit = lsq::solve(&plan, &plateaus, &options).unwrap_or_else(|e| panic!("lsq on run {run}: {e}"));
        let closed =
            paper::solve(&plan, &plateaus, &options).unwrap_or_else(|e| panic!("paper on run {run}: {e}"));
        if !fit.calibration.fit.excluded.is_empty() {
            flagged += 1;
        }
        let covariance =
            fit.covariance.as_ref().unwrap_or_else(|| panic!("lsq gave no covariance on run {run}"));
        let estimate = parameter_vector(&fit.calibration.model);
        let closed_estimate = parameter_vector(&closed.calibration.model);
        for p in 0..width {
            let sigma = covariance[p][p].sqrt();
            lsq_estimates[p].push(estimate[p]);
            paper_estimates[p].push(closed_estimate[p]);
            reported_sq[p] += sigma * sigma;
            if (estimate[p] - truth[p]).abs() <= Z95 * sigma {
                covered[p] += 1;
            }
        }
    }
    let runs = config.runs as f64;
    let parameters = (0..width)
        .map(|p| {
            let (lsq_mean, lsq_scatter) = mean_and_std(&lsq_estimates[p]);
            let (paper_mean, paper_scatter) = mean_and_std(&paper_estimates[p]);
            ParameterStats {
                name: names[p].clone(),
                truth: truth[p],
                lsq_mean,
                lsq_scatter,
                lsq_reported: (reported_sq[p] / runs).sqrt(),
                lsq_coverage: covered[p] as f64 / runs,
                paper_mean,
                paper_scatter,
                lsq_exact: lsq_exact[p],
                paper_exact: paper_exact[p],
            }
        })
        .collect();
    MonteCarloReport { config: config.clone(), parameters, runs_with_outlier_flags: flagged }
}

/// The table the benchmark prints.
pub fn format_report(report: &MonteCarloReport) -> String {
    let c = &report.config;
    let mut out = format!(
        "Monte Carlo: {} runs of centrifuge12 (Table 2 truth, oracle plateaus), noise σ = {:?} V, \
         {} samples per plateau, seeds {}..{}\n",
        c.runs,
        c.noise_std,
        c.count,
        c.first_seed,
        c.first_seed + c.runs as u64 - 1
    );
    out.push_str(&format!(
        "{:<6} {:>12} {:>12} {:>12} {:>8} {:>9} {:>12} {:>10} {:>10} {:>12}\n",
        "param",
        "truth",
        "lsq scatter",
        "lsq σ",
        "ratio",
        "cover95",
        "paper scat",
        "paper/lsq",
        "exact p/l",
        "paper bias"
    ));
    for p in &report.parameters {
        out.push_str(&format!(
            "{:<6} {:>12.5e} {:>12.3e} {:>12.3e} {:>8.3} {:>8.1}% {:>12.3e} {:>10.3} {:>10.3} {:>12.2e}\n",
            p.name,
            p.truth,
            p.lsq_scatter,
            p.lsq_reported,
            p.scatter_ratio(),
            100.0 * p.lsq_coverage,
            p.paper_scatter,
            p.paper_scatter / p.lsq_scatter,
            p.paper_exact / p.lsq_exact,
            p.paper_mean - p.truth
        ));
    }
    out.push_str(&format!("runs in which lsq flagged an outlier: {}\n", report.runs_with_outlier_flags));
    out
}

/// lsq alone on one model kind: scatter, reported uncertainty and coverage per parameter.
#[derive(Debug, Clone)]
pub struct LsqStats {
    pub name: String,
    pub truth: f64,
    pub scatter: f64,
    pub reported: f64,
    pub coverage: f64,
}

/// Parameters in lsq's order for `kind` (with `k2_i` after each row when quadratic).
pub fn parameter_vector_for(model: &SensorModel, kind: ModelKind) -> Vec<f64> {
    let k2 = model.second_order.unwrap_or([0.0; 3]);
    (0..3)
        .flat_map(|c| {
            let mut row = vec![model.bias[c], model.matrix[c][0], model.matrix[c][1], model.matrix[c][2]];
            if kind == ModelKind::Quadratic {
                row.push(k2[c]);
            }
            row
        })
        .collect()
}

/// Runs lsq with `kind` on data from Table 2 (plus the paper's second-order terms when quadratic).
pub fn lsq_study(config: &MonteCarloConfig, kind: ModelKind) -> Vec<LsqStats> {
    let plan = centrifuge12();
    let mut truth_model = table2_model();
    if kind == ModelKind::Quadratic {
        truth_model.second_order = Some(table2_sensor(true).k2);
    }
    let truth = parameter_vector_for(&truth_model, kind);
    let names = lsq::parameter_names(kind);
    let options = SolveOptions::default().with_model(kind);
    let width = truth.len();
    let mut estimates = vec![Vec::with_capacity(config.runs); width];
    let mut reported_sq = vec![0.0; width];
    let mut covered = vec![0usize; width];
    for run in 0..config.runs {
        let plateaus = noisy_plateaus(&truth_model, config, config.first_seed + run as u64);
        let fit = lsq::solve(&plan, &plateaus, &options).unwrap_or_else(|e| panic!("lsq on run {run}: {e}"));
        let covariance = fit.covariance.as_ref().unwrap_or_else(|| panic!("no covariance on run {run}"));
        let estimate = parameter_vector_for(&fit.calibration.model, kind);
        for p in 0..width {
            let sigma = covariance[p][p].sqrt();
            estimates[p].push(estimate[p]);
            reported_sq[p] += sigma * sigma;
            if (estimate[p] - truth[p]).abs() <= Z95 * sigma {
                covered[p] += 1;
            }
        }
    }
    let runs = config.runs as f64;
    (0..width)
        .map(|p| LsqStats {
            name: names[p].clone(),
            truth: truth[p],
            scatter: mean_and_std(&estimates[p]).1,
            reported: (reported_sq[p] / runs).sqrt(),
            coverage: covered[p] as f64 / runs,
        })
        .collect()
}

/// A table of [`lsq_study`] results.
pub fn format_lsq_study(stats: &[LsqStats], title: &str) -> String {
    let mut out = format!(
        "{title}\n{:<6} {:>12} {:>12} {:>12} {:>8} {:>9}\n",
        "param", "truth", "scatter", "σ", "ratio", "cover95"
    );
    for s in stats {
        out.push_str(&format!(
            "{:<6} {:>12.5e} {:>12.3e} {:>12.3e} {:>8.3} {:>8.1}%\n",
            s.name,
            s.truth,
            s.scatter,
            s.reported,
            s.scatter / s.reported,
            100.0 * s.coverage
        ));
    }
    out
}
