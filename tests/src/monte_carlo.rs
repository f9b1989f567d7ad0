//! Monte Carlo study of the solvers on seeded noisy `centrifuge12` plateau tables.
//!
//! Every run draws a plateau table from Table 2's parameters (Zhang et al. 2022) with per-element
//! physics and white noise, and solves it with `lsq` and `paper`. Per parameter the study compares
//! the scatter of the estimates with the standard uncertainty `lsq` reports, counts how often the
//! 95% interval (±1.96σ) covers the truth, and compares the scatter of both methods.

use accelcal::plan::centrifuge12;
use accelcal::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_from_model, table2_model};
use accelcal::solve::{ModelKind, SolveOptions, lsq, paper};
use accelcal::{SensorModel, Vec3};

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

pub fn run(config: &MonteCarloConfig) -> MonteCarloReport {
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
        let noise =
            PlateauNoise { std: config.noise_std, count: config.count, seed: config.first_seed + run as u64 };
        let plateaus = noisy_plateaus_from_model(&plan, &truth_model, Physics::PerElement, &noise)
            .unwrap_or_else(|e| panic!("simulating run {run}: {e}"));
        let fit = lsq::solve(&plan, &plateaus, &options).unwrap_or_else(|e| panic!("lsq on run {run}: {e}"));
        let closed =
            paper::solve(&plan, &plateaus, &options).unwrap_or_else(|e| panic!("paper on run {run}: {e}"));
        if fit.refit_without.is_some() {
            flagged += 1;
        }
        let covariance = fit.covariance.as_ref().unwrap_or_else(|| panic!("lsq gave no covariance on run {run}"));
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
            }
        })
        .collect();
    MonteCarloReport { config: config.clone(), parameters, runs_with_outlier_flags: flagged }
}

/// The table the benchmark prints.
pub fn format_report(report: &MonteCarloReport) -> String {
    let c = &report.config;
    let mut out = format!(
        "Monte Carlo: {} runs of centrifuge12 (Table 2 truth, per-element physics), noise σ = {:?} V, \
         {} samples per plateau, seeds {}..{}\n",
        c.runs,
        c.noise_std,
        c.count,
        c.first_seed,
        c.first_seed + c.runs as u64 - 1
    );
    out.push_str(&format!(
        "{:<6} {:>12} {:>12} {:>12} {:>8} {:>9} {:>12} {:>12} {:>12}\n",
        "param", "truth", "lsq scatter", "lsq σ", "ratio", "cover95", "paper scat", "paper/lsq", "paper bias"
    ));
    for p in &report.parameters {
        out.push_str(&format!(
            "{:<6} {:>12.5e} {:>12.3e} {:>12.3e} {:>8.3} {:>8.1}% {:>12.3e} {:>12.2} {:>12.2e}\n",
            p.name,
            p.truth,
            p.lsq_scatter,
            p.lsq_reported,
            p.scatter_ratio(),
            100.0 * p.lsq_coverage,
            p.paper_scatter,
            p.paper_scatter / p.lsq_scatter,
            p.paper_mean - p.truth
        ));
    }
    out.push_str(&format!("runs in which lsq flagged an outlier: {}\n", report.runs_with_outlier_flags));
    out
}
