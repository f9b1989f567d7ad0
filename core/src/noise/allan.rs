//! The overlapping Allan deviation of rate-like samples (IEEE 1139; NIST SP 1065 eq. 11), with
//! χ² confidence intervals from Greenhall and Riley's equivalent degrees of freedom.
//!
//! Invariant: the estimator is the one `allantools.oadev(y, rate, data_type="freq", taus)` computes:
//! the mean is removed, the phase is `x_0 = 0, x_{k+1} = x_k + (y_k − ȳ)/rate` (N + 1 points for N
//! samples), and `σ²(m) = Σ_{i=0}^{n−1} (x_{i+2m} − 2x_{i+m} + x_i)² · rate² / (2 m² n)` with
//! `n = N + 1 − 2m`.

use super::edf::{greenhall_edf, noise_alpha};
use crate::{Error, Result};

/// Fewest samples the analysis accepts: the shortest τ needs nine averaging windows and the noise
/// identification thirty samples.
pub const MIN_SAMPLES: usize = 64;
/// The confidence of the intervals: 95 %, two-sided.
pub const CONFIDENCE: f64 = 0.95;

/// The deviation at one averaging time.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanPoint {
    /// Averaging factor: τ = m / rate.
    pub factor: u64,
    pub tau_s: f64,
    /// Overlapping Allan deviation, in the samples' unit.
    pub adev: f64,
    /// The 95 % interval of `adev` (χ² with `edf` degrees of freedom, NIST SP 1065 eq. 45).
    pub adev_low: f64,
    pub adev_high: f64,
    /// Equivalent degrees of freedom (Greenhall and Riley 2004).
    pub edf: f64,
    /// Power-law exponent α of the noise at this τ (lag-1 autocorrelation, Riley and Greenhall 2004),
    /// as used for `edf`: 0 white, −1 flicker, −2 random walk of the samples.
    pub alpha: i32,
    /// Second differences summed.
    pub terms: u64,
}

/// The Allan deviation of one channel.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanDeviation {
    pub rate_hz: f64,
    pub samples: u64,
    pub points: Vec<AllanPoint>,
}

/// Octave-spaced averaging factors 1, 2, 4, … up to a ninth of `samples`.
pub fn octave_factors(samples: usize) -> Vec<u64> {
    let top = (samples / 9).max(1) as u64;
    std::iter::successors(Some(1u64), |m| m.checked_mul(2)).take_while(|&m| m <= top).collect()
}

/// The overlapping Allan deviation at octave-spaced τ from one sample to a ninth of the record.
pub fn allan_deviation(samples: &[f64], rate_hz: f64) -> Result<AllanDeviation> {
    allan_deviation_at(samples, rate_hz, &octave_factors(samples.len()))
}

/// The overlapping Allan deviation at the given averaging factors (each at least 1 and below half
/// the record).
pub fn allan_deviation_at(samples: &[f64], rate_hz: f64, factors: &[u64]) -> Result<AllanDeviation> {
    crate::limits::check_rate("rate", rate_hz)?;
    let n = samples.len();
    if n < MIN_SAMPLES {
        return Err(Error::data(format!(
            "the Allan deviation needs at least {MIN_SAMPLES} samples, got {n}"
        )));
    }
    if let Some(k) = samples.iter().position(|v| !v.is_finite()) {
        return Err(Error::data(format!("sample {k} is not finite")));
    }
    if let Some(&bad) = factors.iter().find(|&&m| m == 0 || 2 * m > n as u64) {
        return Err(Error::invalid(
            "averaging factor",
            format!("must be 1 to {} for {n} samples, got {bad}", n / 2),
        ));
    }
    let mean = samples.iter().sum::<f64>() / n as f64;
    // Phase in sample periods: the factor 1/rate cancels against the rate² of the estimator.
    let mut phase = Vec::with_capacity(n + 1);
    phase.push(0.0);
    let mut running = 0.0;
    for &y in samples {
        running += y - mean;
        phase.push(running);
    }
    let mut points = Vec::with_capacity(factors.len());
    let mut last_alpha = None;
    for &factor in factors {
        let m = factor as usize;
        let terms = phase.len() - 2 * m;
        let mut sum = 0.0;
        for i in 0..terms {
            let v = phase[i + 2 * m] - 2.0 * phase[i + m] + phase[i];
            sum += v * v;
        }
        let adev = (sum / (2.0 * terms as f64)).sqrt() / m as f64;
        // Noise identification needs 30 averages; longer τ keep the last type found.
        let alpha = noise_alpha(samples, m).or(last_alpha).unwrap_or(0);
        last_alpha = Some(alpha);
        let edf = greenhall_edf(alpha, m as f64, phase.len() as f64);
        let (adev_low, adev_high) = interval(adev, edf);
        points.push(AllanPoint {
            factor,
            tau_s: factor as f64 / rate_hz,
            adev,
            adev_low,
            adev_high,
            edf,
            alpha,
            terms: terms as u64,
        });
    }
    Ok(AllanDeviation { rate_hz, samples: n as u64, points })
}

/// The two-sided `CONFIDENCE` interval of a deviation with `edf` degrees of freedom:
/// `σ·√(edf/χ²(1 − p/2))` to `σ·√(edf/χ²(p/2))` (NIST SP 1065 eq. 45).
pub fn interval(deviation: f64, edf: f64) -> (f64, f64) {
    let tail = (1.0 - CONFIDENCE) / 2.0;
    let low_quantile = chi_squared_quantile(edf, tail);
    let high_quantile = chi_squared_quantile(edf, 1.0 - tail);
    let low = deviation * (edf / high_quantile).sqrt();
    let high = deviation * (edf / low_quantile).sqrt();
    (finite_or(low, 0.0), finite_or(high, f64::MAX))
}

/// The `p` quantile of χ² with `dof` degrees of freedom (statrs); a bad `dof` gives NaN, which
/// `interval` maps to an open bound.
pub(crate) fn chi_squared_quantile(dof: f64, p: f64) -> f64 {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    match ChiSquared::new(dof) {
        Ok(chi) => chi.inverse_cdf(p),
        Err(_) => f64::NAN,
    }
}

fn finite_or(value: f64, fallback: f64) -> f64 {
    if value.is_finite() { value } else { fallback }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_stop_at_a_ninth() {
        assert_eq!(octave_factors(100), vec![1, 2, 4, 8]);
        assert_eq!(octave_factors(72), vec![1, 2, 4, 8]);
        assert_eq!(octave_factors(71), vec![1, 2, 4]);
    }

    #[test]
    fn white_noise_of_two_values_alternating() {
        // y = ±1 alternating: every pair of adjacent single-sample means differs by 2, so σ(1) = √2;
        // means over two samples are all 0, so σ(2) = 0 (an analytic value).
        let samples: Vec<f64> = (0..128).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
        let allan = allan_deviation_at(&samples, 10.0, &[1, 2]).unwrap();
        assert!((allan.points[0].adev - 2f64.sqrt()).abs() < 1e-12);
        assert!(allan.points[1].adev.abs() < 1e-12);
        assert!((allan.points[0].tau_s - 0.1).abs() < 1e-15);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(allan_deviation(&[0.0; 10], 1.0).is_err());
        assert!(allan_deviation(&[0.0; 100], f64::NAN).is_err());
        let mut samples = vec![0.0; 100];
        samples[5] = f64::INFINITY;
        assert!(allan_deviation(&samples, 1.0).unwrap_err().to_string().contains("sample 5"));
        assert!(allan_deviation_at(&[0.0; 100], 1.0, &[51]).is_err());
        let flat = allan_deviation(&[2.5; 100], 1.0).unwrap();
        assert!(
            flat.points.iter().all(|p| p.adev == 0.0 && p.adev_low.is_finite() && p.adev_high.is_finite())
        );
    }
}
