//! The noise terms of IEEE Std 952 (Annex C) and IEEE Std 1293 read from an Allan
//! deviation: velocity random walk N (`σ(τ) = N/√τ`, N = σ at τ = 1 s on the −1/2 slope), bias
//! instability B (the floor, `σ_min ≈ 0.664·B`, with its τ) and rate random walk K
//! (`σ(τ) = K·√(τ/3)`, K = σ at τ = 3 s on the +1/2 slope).
//!
//! N and K come from one weighted least-squares fit of the Allan variance,
//! `σ²(τ) = N²/τ + F + K²·τ/3`, with F ≥ 0 the flat part, each point weighted by
//! `edf/(2·σ⁴_model)` (the variance of a χ² estimate of σ², NIST SP 1065 §5.2), iterated on the
//! model, with no term below zero (a term that would be is left out and reported as not resolved).
//! The uncertainties of N² and K² are the fit's covariance, scaled by the Birge ratio when the fit's
//! χ² exceeds its degrees of freedom; the 95 % interval is `N² ± 1.96·u(N²)`, square-rooted, never
//! below zero. B is read from the lowest point with that point's χ² interval.

use super::allan::AllanDeviation;

/// What the ± and the intervals of the terms cover, as the JSON, the reports and the page state it.
pub const TERMS_UNCERTAINTY: &str = "± is the standard uncertainty (k = 1) of N and K from the weighted fit of \
the Allan variance (the correlation between τ counted, scaled by the Birge ratio when χ² exceeds its degrees of \
freedom); the 95 % intervals of N and K are N² ± 1.96·u(N²) square-rooted, B's the χ² interval of the lowest \
point; type A only: the record's own scatter";

/// `σ_min / B` for bias instability (flicker) noise: √(2·ln 2/π) (IEEE Std 952, Annex C).
pub const BIAS_INSTABILITY_FACTOR: f64 = 0.664_282_963_862_682_8;
/// Two-sided 95 % normal quantile.
const Z95: f64 = 1.959_963_984_540_054;
/// Reweighting rounds of the fit.
const ROUNDS: usize = 8;

/// A fitted noise coefficient with its standard uncertainty and 95 % interval.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseTerm {
    pub value: f64,
    pub uncertainty: f64,
    pub low: f64,
    pub high: f64,
}

/// The bias instability read at the floor.
#[derive(Debug, Clone, PartialEq)]
pub struct BiasInstability {
    pub value: f64,
    pub low: f64,
    pub high: f64,
    /// τ of the floor (s).
    pub tau_s: f64,
    /// False when the lowest point is the longest τ: the record ends before the floor, and B is an
    /// upper bound.
    pub floor_reached: bool,
}

/// Noise terms of one channel. Units: N in unit·√s (unit/√Hz), B in unit, K in unit/√s.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseTerms {
    pub velocity_random_walk: Option<NoiseTerm>,
    pub bias_instability: Option<BiasInstability>,
    pub rate_random_walk: Option<NoiseTerm>,
    /// The flat part F of the fitted variance (unit²), zero when left out.
    pub flat_variance: f64,
    /// χ² of the fit and its degrees of freedom.
    pub fit_chi2: f64,
    pub fit_dof: usize,
}

impl NoiseTerms {
    /// The fitted Allan deviation at `tau_s` (for drawing the asymptotes' sum).
    pub fn fitted_adev(&self, tau_s: f64) -> f64 {
        let white = self.velocity_random_walk.as_ref().map_or(0.0, |n| n.value * n.value / tau_s);
        let walk = self.rate_random_walk.as_ref().map_or(0.0, |k| k.value * k.value * tau_s / 3.0);
        (white + self.flat_variance + walk).max(0.0).sqrt()
    }
}

/// Fits the terms to an Allan deviation.
pub fn noise_terms(allan: &AllanDeviation) -> NoiseTerms {
    let points: Vec<_> = allan.points.iter().filter(|p| p.adev > 0.0 && p.edf > 0.0).collect();
    let longest = points.last().map_or(0.0, |p| p.tau_s);
    let bias_instability = points.iter().min_by(|a, b| a.adev.total_cmp(&b.adev)).map(|p| BiasInstability {
        floor_reached: p.tau_s < longest,
        value: p.adev / BIAS_INSTABILITY_FACTOR,
        low: p.adev_low / BIAS_INSTABILITY_FACTOR,
        high: p.adev_high / BIAS_INSTABILITY_FACTOR,
        tau_s: p.tau_s,
    });
    let regressors = |tau: f64| [1.0 / tau, 1.0, tau / 3.0];
    let mut active = [true; 3];
    let mut solution = None;
    'active: while active.iter().any(|&a| a) && points.len() > active.iter().filter(|&&a| a).count() {
        let mut model: Vec<f64> = points.iter().map(|p| p.adev * p.adev).collect();
        let mut fit = None;
        for _ in 0..ROUNDS {
            let mut normal = [[0.0; 3]; 3];
            let mut rhs = [0.0; 3];
            for (p, &var) in points.iter().zip(&model) {
                let weight = p.edf / (2.0 * var * var);
                let x = regressors(p.tau_s);
                for r in 0..3 {
                    for c in 0..3 {
                        normal[r][c] += weight * x[r] * x[c];
                    }
                    rhs[r] += weight * x[r] * p.adev * p.adev;
                }
            }
            let Some((coefficients, covariance)) = solve_active(normal, rhs, active) else {
                break 'active;
            };
            let next: Vec<f64> = points
                .iter()
                .map(|p| {
                    let x = regressors(p.tau_s);
                    (0..3).map(|k| coefficients[k] * x[k]).sum::<f64>()
                })
                .collect();
            if next.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                fit = Some((coefficients, covariance));
                break;
            }
            model = next;
            fit = Some((coefficients, covariance));
        }
        let Some((coefficients, covariance)) = fit else { break };
        // Leave out the most negative term and refit.
        let worst = (0..3).filter(|&k| active[k] && coefficients[k] < 0.0).min_by(|&a, &b| {
            (coefficients[a] / covariance[a][a].sqrt())
                .total_cmp(&(coefficients[b] / covariance[b][b].sqrt()))
        });
        match worst {
            Some(k) => active[k] = false,
            None => {
                let chi2: f64 = points
                    .iter()
                    .zip(&model)
                    .map(|(p, &var)| {
                        let x = regressors(p.tau_s);
                        let fitted: f64 = (0..3).map(|k| coefficients[k] * x[k]).sum();
                        p.edf / (2.0 * var * var) * (p.adev * p.adev - fitted).powi(2)
                    })
                    .sum();
                let dof = points.len() - active.iter().filter(|&&a| a).count();
                solution = Some((coefficients, covariance, chi2, dof, model));
                break;
            }
        }
    }
    let Some((coefficients, normal_inverse, chi2, dof, model)) = solution else {
        return NoiseTerms {
            velocity_random_walk: None,
            bias_instability,
            rate_random_walk: None,
            flat_variance: 0.0,
            fit_chi2: 0.0,
            fit_dof: 0,
        };
    };
    let covariance = correlated_covariance(&points, &model, &normal_inverse, &coefficients, allan.rate_hz);
    let birge = if dof > 0 { (chi2 / dof as f64).max(1.0) } else { 1.0 };
    let term = |k: usize| {
        (active[k] && coefficients[k] > 0.0).then(|| {
            let square = coefficients[k];
            let u_square = (covariance[k][k] * birge).max(0.0).sqrt();
            let value = square.sqrt();
            NoiseTerm {
                value,
                uncertainty: u_square / (2.0 * value),
                low: (square - Z95 * u_square).max(0.0).sqrt(),
                high: (square + Z95 * u_square).sqrt(),
            }
        })
    };
    NoiseTerms {
        velocity_random_walk: term(0),
        bias_instability,
        rate_random_walk: term(2),
        flat_variance: if active[1] { coefficients[1].max(0.0) } else { 0.0 },
        fit_chi2: chi2,
        fit_dof: dof,
    }
}

/// Solves the normal equations over the active terms; the inactive ones are zero. Returns the
/// coefficients and their covariance, or `None` when the system is singular.
fn solve_active(
    normal: [[f64; 3]; 3],
    rhs: [f64; 3],
    active: [bool; 3],
) -> Option<([f64; 3], [[f64; 3]; 3])> {
    let index: Vec<usize> = (0..3).filter(|&k| active[k]).collect();
    let size = index.len();
    let matrix = nalgebra::DMatrix::from_fn(size, size, |r, c| normal[index[r]][index[c]]);
    let vector = nalgebra::DVector::from_fn(size, |r, _| rhs[index[r]]);
    let inverse = matrix.try_inverse()?;
    let solved = &inverse * vector;
    let mut coefficients = [0.0; 3];
    let mut covariance = [[0.0; 3]; 3];
    for (r, &i) in index.iter().enumerate() {
        coefficients[i] = solved[r];
        for (c, &j) in index.iter().enumerate() {
            covariance[i][j] = inverse[(r, c)];
        }
    }
    coefficients
        .iter()
        .chain(covariance.iter().flatten())
        .all(|v| v.is_finite())
        .then_some((coefficients, covariance))
}

/// Lag grid points per octave-long filter when the correlation sums are evaluated on a coarser grid.
const CORRELATION_GRID: f64 = 48.0;

/// The covariance of the fitted coefficients with the correlation between the Allan variances at
/// different τ: the sandwich `G·Σ·Gᵀ`, `G = (AᵀWA)⁻¹AᵀW`, where `Σ_ij = ρ_ij·√(V_i·V_j)`,
/// `V_i = 2σ_i⁴/edf_i`, and ρ_ij is the correlation of the two estimates for Gaussian white noise
/// plus a random walk of the fitted strengths: with `v^m_i` the difference of adjacent means of m
/// samples, `Cov(σ̂²(m1), σ̂²(m2)) ∝ Σ_L Cov(v^{m1}_0, v^{m2}_L)² · min(n1, n2)/(n1·n2)`.
fn correlated_covariance(
    points: &[&super::allan::AllanPoint],
    model: &[f64],
    normal_inverse: &[[f64; 3]; 3],
    coefficients: &[f64; 3],
    rate_hz: f64,
) -> [[f64; 3]; 3] {
    let white = coefficients[0].max(0.0) * rate_hz;
    let walk = coefficients[2].max(0.0) * 3.0 / rate_hz / 3.0;
    let count = points.len();
    let sums: Vec<Vec<f64>> = (0..count)
        .map(|i| (0..count).map(|j| lag_sum(points[i].factor, points[j].factor, white, walk)).collect())
        .collect();
    let regressors = |tau: f64| [1.0 / tau, 1.0, tau / 3.0];
    // G = (AᵀWA)⁻¹AᵀW, column by point.
    let gain: Vec<[f64; 3]> = points
        .iter()
        .zip(model)
        .map(|(p, &var)| {
            let weight = p.edf / (2.0 * var * var);
            let x = regressors(p.tau_s);
            std::array::from_fn(|r| weight * (0..3).map(|c| normal_inverse[r][c] * x[c]).sum::<f64>())
        })
        .collect();
    let mut covariance = [[0.0; 3]; 3];
    for i in 0..count {
        for j in 0..count {
            let rho = if i == j {
                1.0
            } else {
                let (ni, nj) = (points[i].terms as f64, points[j].terms as f64);
                let denominator = (ni * nj * sums[i][i] * sums[j][j]).sqrt();
                let value = sums[i][j] * ni.min(nj) / denominator;
                if value.is_finite() { value.clamp(-1.0, 1.0) } else { 0.0 }
            };
            let v_i = 2.0 * model[i] * model[i] / points[i].edf;
            let v_j = 2.0 * model[j] * model[j] / points[j].edf;
            let sigma = rho * (v_i * v_j).sqrt();
            for r in 0..3 {
                for c in 0..3 {
                    covariance[r][c] += gain[i][r] * sigma * gain[j][c];
                }
            }
        }
    }
    covariance
}

/// `Σ_L c(L)²` with `c(L) = Cov(v^{m1}_0, v^{m2}_L)` for white samples of variance `white` plus a
/// random walk of step variance `walk`. `v^m_i = Σ_k h_m(k − i)·y_k` with `h_m = −1/m` on `[0, m)` and
/// `+1/m` on `[m, 2m)`; for the walk `v^m_i = Σ_j e_j·H_m(j − i)` with `H_m` the triangle rising from 0
/// at 0 to 1 at m and back to 0 at 2m. Long filters are summed on a grid of stride `s` (a Riemann sum).
fn lag_sum(m1: u64, m2: u64, white: f64, walk: f64) -> f64 {
    let (a, b) = (m1 as f64, m2 as f64);
    let stride = (a.max(b) / CORRELATION_GRID).ceil().max(1.0) as i64;
    let (m1, m2) = (m1 as i64, m2 as i64);
    let box_overlap = |a0: i64, a1: i64, b0: i64, b1: i64| (a1.min(b1) - a0.max(b0)).max(0) as f64;
    let white_c = |lag: i64| {
        // h1 boxes against h2 shifted by lag.
        let mut sum = 0.0;
        for (s1, lo1, hi1) in [(-1.0, 0, m1), (1.0, m1, 2 * m1)] {
            for (s2, lo2, hi2) in [(-1.0, 0, m2), (1.0, m2, 2 * m2)] {
                sum += s1 * s2 * box_overlap(lo1, hi1, lo2 + lag, hi2 + lag);
            }
        }
        sum / (a * b)
    };
    let triangle = |t: i64, m: i64| {
        if t <= 0 || t >= 2 * m {
            0.0
        } else if t <= m {
            t as f64 / m as f64
        } else {
            (2 * m - t) as f64 / m as f64
        }
    };
    let walk_c = |lag: i64| {
        let start = 1.max(lag + 1);
        let end = (2 * m1).min(2 * m2 + lag);
        let mut sum = 0.0;
        let mut t = start;
        while t < end {
            sum += triangle(t, m1) * triangle(t - lag, m2);
            t += stride;
        }
        sum * stride as f64
    };
    let mut total = 0.0;
    let mut lag = -2 * m2;
    while lag <= 2 * m1 {
        let c = white * white_c(lag) + if walk > 0.0 { walk * walk_c(lag) } else { 0.0 };
        total += c * c;
        lag += stride;
    }
    total * stride as f64
}
