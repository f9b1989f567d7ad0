//! The plateau table: one averaged steady segment per row, the common input of every solver.

use crate::{AXIS_NAMES, Error, Plan, Result, Vec3};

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

    /// Checks what every reader and solver assumes of a row (`name` names it in the error): a
    /// position of `plan` (any for a free plan, which numbers its static intervals itself), a set
    /// point finite and ≥ 0, finite means, standard deviations and variances of the mean finite and
    /// ≥ 0, a rate within 0..10000 rad/s, a temperature within [`crate::limits::TEMPERATURE_C`], and a
    /// span that does not run backwards.
    pub fn check(&self, plan: &Plan, name: &str) -> Result<()> {
        if !plan.is_free() && self.position >= plan.positions.len() {
            let count = plan.positions.len();
            let message = format!(
                "names position {} but the plan {} has {count} positions",
                self.position + 1,
                plan.name
            );
            return Err(Error::invalid(name, message));
        }
        if !(self.set_g.is_finite() && self.set_g >= 0.0) {
            return Err(Error::invalid(name, format!("has a set point of {} g", self.set_g)));
        }
        for axis in 0..3 {
            let channel = AXIS_NAMES[axis];
            if !self.mean[axis].is_finite() {
                return Err(Error::invalid(
                    name,
                    format!("has a mean on channel {channel} that is not finite"),
                ));
            }
            if let Some(std) = self.std.map(|s| s[axis]).filter(|s| !(s.is_finite() && *s >= 0.0)) {
                return Err(Error::invalid(
                    name,
                    format!("has a standard deviation on channel {channel} of {std}"),
                ));
            }
            if let Some(v) = self.mean_variance.map(|v| v[axis]).filter(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(Error::invalid(
                    name,
                    format!("has a variance of the mean on channel {channel} of {v}"),
                ));
            }
        }
        if let Some(omega) = self.omega_rad_s.filter(|w| !(w.is_finite() && (0.0..=1e4).contains(w))) {
            return Err(Error::invalid(
                name,
                format!("has a rate of {omega} rad/s, outside 0 to 10000 rad/s"),
            ));
        }
        if let Some(t) = self.temperature_c {
            crate::limits::check_temperature(name, t)?;
        }
        if self.span.is_some_and(|s| s.start > s.end) {
            return Err(Error::invalid(name, "has a span whose start is after its end (start ≤ end)"));
        }
        Ok(())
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
