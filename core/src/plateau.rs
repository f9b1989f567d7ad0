//! The plateau table: one averaged steady segment per row, the common input of every solver.

use crate::Vec3;

/// Where a plateau came from in a raw log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleSpan {
    /// First sample (0-based, inclusive).
    pub start: u64,
    /// One past the last sample.
    pub end: u64,
    /// Time of the first and last sample (s), when the log has time or a rate.
    pub start_time_s: Option<f64>,
    pub end_time_s: Option<f64>,
}

/// One steady segment: the sensor in plan position `position` at set point `set_g`.
#[derive(Debug, Clone, PartialEq)]
pub struct Plateau {
    /// Index into `plan.positions` (0-based).
    pub position: usize,
    /// Set point (g at the nominal radius); 0 at rest and in the gravity field.
    pub set_g: f64,
    /// Mean output per channel.
    pub mean: Vec3,
    /// Sample standard deviation per channel, when known.
    pub std: Option<Vec3>,
    /// Number of samples averaged, when known.
    pub count: Option<u64>,
    /// The variance of the mean per channel from an estimator that holds for correlated noise (batch
    /// means, [`crate::raw::batch`]), when the data showed correlation; `None`: `s²/n` holds.
    pub mean_variance: Option<Vec3>,
    /// The segment of the raw log, when detected from one.
    pub span: Option<SampleSpan>,
    /// The rig's measured mean angular rate (rad/s) over the plateau, when the log carried one. The
    /// inputs then follow from it, and the set point serves only to assign the plateau.
    pub omega_rad_s: Option<f64>,
    /// The sensor's mean temperature (°C) over the plateau, when the data carried one.
    pub temperature_c: Option<f64>,
}

impl Plateau {
    pub fn new(position: usize, set_g: f64, mean: Vec3) -> Plateau {
        Plateau {
            position,
            set_g,
            mean,
            std: None,
            count: None,
            mean_variance: None,
            span: None,
            omega_rad_s: None,
            temperature_c: None,
        }
    }

    /// What the type A of the mean rests on: the batch means, or `s²/n` (white noise).
    pub fn uncertainty_basis(&self) -> &'static str {
        if self.mean_variance.is_some() { "batch means" } else { "s/sqrt(n)" }
    }

    /// Variance of the mean per channel: from batch means when recorded, else `s²/n` when both are
    /// known and positive.
    pub fn variance_of_mean(&self) -> Option<Vec3> {
        if let Some(variance) = self.mean_variance
            && variance.iter().all(|v| v.is_finite() && *v > 0.0)
        {
            return Some(variance);
        }
        let std = self.std?;
        let count = self.count? as f64;
        if count < 2.0 || !std.iter().all(|s| s.is_finite() && *s > 0.0) {
            return None;
        }
        Some([std[0] * std[0] / count, std[1] * std[1] / count, std[2] * std[2] / count])
    }
}
