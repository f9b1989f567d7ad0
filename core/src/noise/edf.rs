//! Noise identification and equivalent degrees of freedom of the overlapping Allan variance.
//!
//! - `noise_alpha`: the lag-1 autocorrelation method of Riley and Greenhall ("Power law noise
//!   identification using the lag 1 autocorrelation", 2004), as allantools' `autocorr_noise_id`
//!   does it for frequency data: average in blocks of `m`, remove a linear trend, difference until
//!   `δ = r1/(1 + r1) < 0.25` (at most twice), then `α = −round(2δ) − 2d`.
//! - `greenhall_edf`: Greenhall and Riley, "Uncertainty of stability variances based on finite
//!   differences" (2004), for the overlapping unmodified Allan variance (d = 2, F = m, S = m),
//!   cases 2 to 4 with their tables 2 and 3, as allantools' `edf_greenhall` computes them.

/// Fewest block averages the noise identification accepts (Riley and Greenhall's minimum).
const MIN_AVERAGES: usize = 30;
/// Greenhall's `J_max`: the longest sum evaluated directly.
const J_MAX: f64 = 100.0;

/// The power-law exponent α at averaging factor `m`, or `None` with fewer than 30 averages or no
/// variation.
pub(crate) fn noise_alpha(samples: &[f64], m: usize) -> Option<i32> {
    let blocks = samples.len() / m.max(1);
    if blocks < MIN_AVERAGES {
        return None;
    }
    let mut x: Vec<f64> = samples.chunks_exact(m).map(|chunk| chunk.iter().sum::<f64>() / m as f64).collect();
    detrend_linear(&mut x);
    let mut d = 0;
    loop {
        let r1 = lag1_autocorrelation(&x)?;
        let rho = r1 / (1.0 + r1);
        if rho < 0.25 || d >= 2 {
            let alpha = -(2.0 * rho).round_ties_even() - 2.0 * d as f64;
            // A strongly negative r1 (over-differenced) gives a large α; the variance needs −4..2.
            return (!alpha.is_nan()).then_some(alpha.clamp(-4.0, 2.0) as i32);
        }
        x = x.windows(2).map(|pair| pair[1] - pair[0]).collect();
        d += 1;
    }
}

/// Removes the least-squares line over the index 0..n.
fn detrend_linear(x: &mut [f64]) {
    let n = x.len() as f64;
    let t_mean = (n - 1.0) / 2.0;
    let x_mean = x.iter().sum::<f64>() / n;
    let (mut sxt, mut stt) = (0.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        let t = i as f64 - t_mean;
        sxt += t * (v - x_mean);
        stt += t * t;
    }
    let slope = if stt > 0.0 { sxt / stt } else { 0.0 };
    for (i, v) in x.iter_mut().enumerate() {
        *v -= x_mean + slope * (i as f64 - t_mean);
    }
}

/// Riley and Greenhall's eq. 2; `None` when the values do not vary.
fn lag1_autocorrelation(x: &[f64]) -> Option<f64> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let numerator: f64 = x.windows(2).map(|pair| (pair[0] - mean) * (pair[1] - mean)).sum();
    let denominator: f64 = x.iter().map(|v| (v - mean) * (v - mean)).sum();
    let r1 = numerator / denominator;
    (denominator > 0.0 && r1.is_finite()).then_some(r1)
}

/// Equivalent degrees of freedom of the overlapping Allan variance at factor `m` over `phase_points`
/// phase points (samples + 1), for noise exponent `alpha` (clamped to −2..2, where the variance
/// converges). Never below 1.
pub(crate) fn greenhall_edf(alpha: i32, m: f64, phase_points: f64) -> f64 {
    let alpha = alpha.clamp(-2, 2);
    let d = 2.0;
    let s = m;
    let big_m = 1.0 + (phase_points - 1.0 - m * d).floor();
    let j = big_m.min((d + 1.0) * s);
    let r = big_m / s;
    let inverse = match alpha {
        2 => (1.0 / big_m) * (70.0 / 36.0 - 1.0 / r),
        1 => {
            let (a0, a1) = (790.0, 410.0);
            let (b0, b1) = (15.23, 12.0);
            let scale = b0 + b1 * m.ln();
            if j <= J_MAX {
                basic_sum(j, big_m, s, Filter::Finite(m), 1) / (sz(0.0, Filter::Finite(m), 1).powi(2) * big_m)
            } else if r > d + 1.0 {
                (a0 - a1 / r) / (scale * scale * r)
            } else {
                let m_prime = J_MAX / r;
                basic_sum(J_MAX, J_MAX, m_prime, Filter::Finite(m_prime), 1) / (scale * scale * J_MAX)
            }
        }
        _ => {
            let (a0, a1) = match alpha {
                0 => (2.0 / 3.0, 1.0 / 3.0),
                -1 => (0.852, 0.375),
                _ => (1.079, 0.368),
            };
            if j <= J_MAX {
                let filter = if m * (d + 1.0) <= J_MAX { Filter::Finite(m) } else { Filter::Infinite };
                basic_sum(j, big_m, s, filter, alpha) / (sz(0.0, filter, alpha).powi(2) * big_m)
            } else if r > d + 1.0 {
                (a0 - a1 / r) / r
            } else {
                let m_prime = J_MAX / r;
                basic_sum(J_MAX, J_MAX, m_prime, Filter::Infinite, alpha)
                    / (sz(0.0, Filter::Infinite, alpha).powi(2) * J_MAX)
            }
        }
    };
    let edf = 1.0 / inverse;
    if edf.is_finite() && edf >= 1.0 { edf } else { (big_m / m).max(1.0) }
}

/// Greenhall's filter factor F: finite, or the limit F → ∞.
#[derive(Debug, Clone, Copy)]
enum Filter {
    Finite(f64),
    Infinite,
}

/// Greenhall's eq. 10.
fn basic_sum(j: f64, big_m: f64, s: f64, filter: Filter, alpha: i32) -> f64 {
    let mut sum = sz(0.0, filter, alpha).powi(2) + (1.0 - j / big_m) * sz(j / s, filter, alpha).powi(2);
    for k in 1..(j as u64) {
        let k = k as f64;
        sum += 2.0 * (1.0 - k / big_m) * sz(k / s, filter, alpha).powi(2);
    }
    sum
}

/// Greenhall's eq. 9 for d = 2.
fn sz(t: f64, filter: Filter, alpha: i32) -> f64 {
    6.0 * sx(t, filter, alpha) - 4.0 * sx(t - 1.0, filter, alpha) - 4.0 * sx(t + 1.0, filter, alpha)
        + sx(t - 2.0, filter, alpha)
        + sx(t + 2.0, filter, alpha)
}

/// Greenhall's eq. 8.
fn sx(t: f64, filter: Filter, alpha: i32) -> f64 {
    match filter {
        Filter::Infinite => sw(t, alpha + 2),
        Filter::Finite(f) => f * f * (2.0 * sw(t, alpha) - sw(t - 1.0 / f, alpha) - sw(t + 1.0 / f, alpha)),
    }
}

/// Greenhall's eq. 7.
fn sw(t: f64, alpha: i32) -> f64 {
    let log_term = |power: i32| if t == 0.0 { 0.0 } else { t.powi(power) * t.abs().ln() };
    match alpha {
        2 => -t.abs(),
        1 => log_term(2),
        0 => t.abs().powi(3),
        -1 => log_term(4),
        -2 => t.abs().powi(5),
        -3 => log_term(6),
        _ => t.abs().powi(7),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_noise_edf_approaches_the_large_sample_form() {
        // Greenhall's table 2 for white FM (α = 0, d = 2): 1/edf ≈ (1/r)(2/3 − 1/(3r)), r = M/m.
        let (m, n) = (64.0, 100_001.0);
        let r = (n - 2.0 * m) / m;
        let expected = 1.0 / ((2.0 / 3.0 - 1.0 / (3.0 * r)) / r);
        let edf = greenhall_edf(0, m, n);
        assert!((edf / expected - 1.0).abs() < 0.01, "{edf} vs {expected}");
    }

    #[test]
    fn alternating_samples_are_over_differenced() {
        let samples: Vec<f64> = (0..200).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
        assert_eq!(noise_alpha(&samples, 1), Some(2));
        assert_eq!(noise_alpha(&samples[..40], 2), None);
        assert_eq!(noise_alpha(&[1.0; 100], 1), None);
    }
}
