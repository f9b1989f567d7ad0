//! The drift of one parameter: a weighted least-squares straight line through its calibrated values
//! against time (GUM, JCGM 100 §H.3, the calibration of a thermometer: a line through values with
//! stated uncertainties, and its χ² check).
//!
//! The time origin is the weighted mean time `t̄`, where the level and the slope are uncorrelated:
//! `value(t) = level + rate·(t − t̄)`, `u²(value(t)) = u²(level) + (t − t̄)²·u²(rate)`.

use crate::error::{Error, Result};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// One calibrated value of a parameter: time in years from the history's origin, value and the
/// standard uncertainty that varies from one calibration to the next (its weight).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub years: f64,
    pub value: f64,
    pub u: f64,
}

/// The fitted line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trend {
    /// The weighted mean time (years from the origin).
    pub mean_years: f64,
    /// The value at `mean_years`.
    pub level: f64,
    pub u_level: f64,
    /// Per year.
    pub rate: f64,
    pub u_rate: f64,
    pub chi2: f64,
    /// Points − 2.
    pub dof: usize,
    /// Probability of a χ² at least this large when the line and the uncertainties are right; `None`
    /// without a degree of freedom.
    pub p_value: Option<f64>,
}

impl Trend {
    /// χ² per degree of freedom, or `None` with two points.
    pub fn chi2_dof(&self) -> Option<f64> {
        (self.dof > 0).then(|| self.chi2 / self.dof as f64)
    }

    /// The value on the line at `years`.
    pub fn value_at(&self, years: f64) -> f64 {
        self.level + self.rate * (years - self.mean_years)
    }

    /// The standard uncertainty of the line at `years`.
    pub fn u_at(&self, years: f64) -> f64 {
        let dt = years - self.mean_years;
        (self.u_level * self.u_level + dt * dt * self.u_rate * self.u_rate).sqrt()
    }

    /// Whether the rate differs from zero by more than `k` of its standard uncertainties.
    pub fn significant(&self, k: f64) -> bool {
        self.rate.abs() > k * self.u_rate
    }

    /// The first time after `after` (years) at which the line reaches `low` or `high`, with its
    /// standard uncertainty from the level's and the rate's (first order: `u(t) = u(value(t))/|rate|`).
    /// `None` when the line never leaves the band after `after` (no rate, or it moves inward).
    pub fn leaves(&self, low: f64, high: f64, after: f64) -> Option<(f64, f64)> {
        if self.rate == 0.0 || !self.rate.is_finite() {
            return None;
        }
        let bound = if self.rate > 0.0 { high } else { low };
        let years = self.mean_years + (bound - self.level) / self.rate;
        if !years.is_finite() || years < after {
            return None;
        }
        let u = self.u_at(years) / self.rate.abs();
        u.is_finite().then_some((years, u))
    }
}

/// The weighted line through `points`; at least two distinct times and positive finite uncertainties.
pub fn fit(points: &[Point]) -> Result<Trend> {
    if points.len() < 2 {
        return Err(Error::data("a trend needs at least two calibrations"));
    }
    if let Some(bad) =
        points.iter().find(|p| !(p.u.is_finite() && p.u > 0.0 && p.value.is_finite() && p.years.is_finite()))
    {
        return Err(Error::data(format!(
            "a calibration at {:.3} years has no positive finite uncertainty or value",
            bad.years
        )));
    }
    let weights: Vec<f64> = points.iter().map(|p| 1.0 / (p.u * p.u)).collect();
    let sum_w: f64 = weights.iter().sum();
    let mean_years = points.iter().zip(&weights).map(|(p, w)| w * p.years).sum::<f64>() / sum_w;
    let level = points.iter().zip(&weights).map(|(p, w)| w * p.value).sum::<f64>() / sum_w;
    let s_tt: f64 = points.iter().zip(&weights).map(|(p, w)| w * (p.years - mean_years).powi(2)).sum();
    let spread = points.iter().map(|p| p.years).fold(f64::NEG_INFINITY, f64::max)
        - points.iter().map(|p| p.years).fold(f64::INFINITY, f64::min);
    if !(s_tt > 0.0 && spread > 0.0) {
        return Err(Error::data("a trend needs calibrations on at least two different dates"));
    }
    let rate =
        points.iter().zip(&weights).map(|(p, w)| w * (p.years - mean_years) * (p.value - level)).sum::<f64>()
            / s_tt;
    let chi2: f64 = points
        .iter()
        .zip(&weights)
        .map(|(p, w)| w * (p.value - level - rate * (p.years - mean_years)).powi(2))
        .sum();
    let dof = points.len() - 2;
    let p_value = (dof > 0)
        .then(|| ChiSquared::new(dof as f64).ok().map(|d| 1.0 - d.cdf(chi2)))
        .flatten()
        .filter(|p| p.is_finite());
    let trend = Trend {
        mean_years,
        level,
        u_level: (1.0 / sum_w).sqrt(),
        rate,
        u_rate: (1.0 / s_tt).sqrt(),
        chi2,
        dof,
        p_value,
    };
    let finite =
        [trend.level, trend.u_level, trend.rate, trend.u_rate, trend.chi2].iter().all(|v| v.is_finite());
    if finite {
        Ok(trend)
    } else {
        Err(Error::data("the trend is not finite (values too large or too close)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_line_and_textbook_uncertainties() {
        // Equal weights: u(rate) = u/√Σ(t − t̄)²; times 0..4 give Σ = 10.
        let points: Vec<Point> =
            (0..5).map(|i| Point { years: i as f64, value: 2.0 + 0.5 * i as f64, u: 0.1 }).collect();
        let trend = fit(&points).unwrap();
        assert!((trend.rate - 0.5).abs() < 1e-12 && (trend.mean_years - 2.0).abs() < 1e-12);
        assert!((trend.u_rate - 0.1 / 10f64.sqrt()).abs() < 1e-12);
        assert!((trend.u_level - 0.1 / 5f64.sqrt()).abs() < 1e-12);
        assert!(trend.chi2 < 1e-20 && trend.dof == 3);
        assert!((trend.p_value.unwrap() - 1.0).abs() < 1e-9);
        // From 2 + 0.5 t, the band [0, 4] is left at t = 4.
        let (years, u) = trend.leaves(0.0, 4.0, 0.0).unwrap();
        assert!((years - 4.0).abs() < 1e-12);
        assert!((u - trend.u_at(4.0) / 0.5).abs() < 1e-12);
        assert!(trend.leaves(0.0, 4.0, 5.0).is_none());
    }

    #[test]
    fn chi2_of_a_known_scatter_and_refusals() {
        // Residuals ±1σ around a flat line: χ² = n − (what the line absorbs), here 4 with alternate signs.
        let points: Vec<Point> = (0..4)
            .map(|i| Point { years: i as f64, value: if i % 2 == 0 { 1.0 } else { -1.0 }, u: 1.0 })
            .collect();
        let trend = fit(&points).unwrap();
        // Slope of ±1 alternating on 0..3: Σ(t−1.5)(y) / Σ(t−1.5)² = (−1.5+(−0.5)(−1)+0.5+(1.5)(−1))... = −2/5.
        assert!((trend.rate + 0.4).abs() < 1e-12, "{}", trend.rate);
        assert!((trend.chi2 - 3.2).abs() < 1e-12, "{}", trend.chi2);
        assert!(fit(&points[..1]).is_err());
        let same_day = [Point { years: 1.0, value: 1.0, u: 1.0 }, Point { years: 1.0, value: 2.0, u: 1.0 }];
        assert!(fit(&same_day).is_err());
        let no_u = [Point { years: 0.0, value: 1.0, u: 0.0 }, Point { years: 1.0, value: 2.0, u: 1.0 }];
        assert!(fit(&no_u).is_err());
    }
}
