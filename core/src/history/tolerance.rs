//! A sensor type's tolerances and the rule that sets its recalibration interval.
//!
//! Limits, each optional:
//! - `max_bias_change`: |U0 − U0 of the first calibration| in the output unit;
//! - `max_relative_scale_change`: |k_ii / k_ii of the first calibration − 1|;
//! - `max_cross_coupling`: |k_ij| / |k_jj| on the same output axis j (datasheets' cross-axis sensitivity).
//!
//! A calibration is in tolerance when every value lies in its band ("simple acceptance", ILAC-G8:2019
//! §4.2.1: the measured value against the limit, its uncertainty not added).

use crate::error::{Error, Result};
use crate::export::parameters::{Group, ParameterRow};

/// How the next due date is set (ILAC-G24:2022 / OIML D 10:2022).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntervalMethod {
    /// Method 1, automatic adjustment ("staircase"): each recalibration found in tolerance multiplies
    /// the interval by `lengthen`, one found out of it by `shorten`, within `[min, max]` days.
    Staircase,
    /// Method 2, control chart: the interval ends where a parameter's trend, widened by `coverage`
    /// standard uncertainties of the trend, first reaches its tolerance band; within `[min, max]` days.
    ControlChart,
}

impl IntervalMethod {
    pub fn name(self) -> &'static str {
        match self {
            IntervalMethod::Staircase => "staircase",
            IntervalMethod::ControlChart => "control-chart",
        }
    }

    pub fn parse(text: &str) -> Option<IntervalMethod> {
        match text {
            "staircase" => Some(IntervalMethod::Staircase),
            "control-chart" => Some(IntervalMethod::ControlChart),
            _ => None,
        }
    }
}

/// The interval rule and its figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalRule {
    pub method: IntervalMethod,
    pub initial_days: f64,
    pub min_days: f64,
    pub max_days: f64,
    /// Staircase: factor after a recalibration found in tolerance (> 1).
    pub lengthen: f64,
    /// Staircase: factor after one found out of tolerance (< 1).
    pub shorten: f64,
    /// Control chart: standard uncertainties of the trend added before it meets the band.
    pub coverage: f64,
    /// A sensor is "due" this many days before its due date.
    pub due_window_days: f64,
}

impl Default for IntervalRule {
    /// One year to start, ×1.25 in tolerance, ×0.5 out, between 90 days and 3 years, k = 2, due 30 days
    /// ahead.
    fn default() -> IntervalRule {
        IntervalRule {
            method: IntervalMethod::Staircase,
            initial_days: 365.0,
            min_days: 90.0,
            max_days: 1095.0,
            lengthen: 1.25,
            shorten: 0.5,
            coverage: 2.0,
            due_window_days: 30.0,
        }
    }
}

/// The limits of one sensor or sensor type, with its interval rule.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tolerance {
    pub max_bias_change: Option<f64>,
    pub max_relative_scale_change: Option<f64>,
    pub max_cross_coupling: Option<f64>,
    pub interval: IntervalRule,
}

impl Tolerance {
    /// Refuses limits and figures that are not positive and finite, naming the member (`name` is the
    /// table, `serial."A1"`).
    pub fn validate(&self, name: &str) -> Result<()> {
        let positive = |what: &str, value: f64| -> Result<()> {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(
                    format!("{name}.{what}"),
                    format!("must be a positive number, got {value}"),
                ))
            }
        };
        for (what, value) in [
            ("max_bias_change", self.max_bias_change),
            ("max_relative_scale_change", self.max_relative_scale_change),
            ("max_cross_coupling", self.max_cross_coupling),
        ] {
            if let Some(value) = value {
                positive(what, value)?;
            }
        }
        let rule = &self.interval;
        positive("initial_interval_days", rule.initial_days)?;
        positive("min_interval_days", rule.min_days)?;
        positive("max_interval_days", rule.max_days)?;
        positive("coverage", rule.coverage)?;
        if !(rule.due_window_days.is_finite() && rule.due_window_days >= 0.0) {
            return Err(Error::invalid(format!("{name}.due_window_days"), "must be zero or more days"));
        }
        if rule.min_days > rule.max_days || !(rule.min_days..=rule.max_days).contains(&rule.initial_days) {
            return Err(Error::invalid(
                format!("{name}.initial_interval_days"),
                "must lie between min_interval_days and max_interval_days",
            ));
        }
        if !(rule.lengthen.is_finite() && rule.lengthen > 1.0) {
            return Err(Error::invalid(format!("{name}.lengthen"), "must be a factor above 1"));
        }
        if !(rule.shorten.is_finite() && rule.shorten > 0.0 && rule.shorten < 1.0) {
            return Err(Error::invalid(format!("{name}.shorten"), "must be a factor between 0 and 1"));
        }
        Ok(())
    }

    /// The band `[low, high]` of a parameter, given its row in the reference (first) calibration and
    /// the output axis' scale factor of the calibration judged; `None` when no limit applies.
    pub fn band(&self, reference: &ParameterRow, scale_of_output: f64) -> Option<(f64, f64)> {
        match reference.group {
            Group::Bias => self.max_bias_change.map(|m| (reference.value - m, reference.value + m)),
            Group::ScaleFactor => self.max_relative_scale_change.map(|m| {
                (reference.value - m * reference.value.abs(), reference.value + m * reference.value.abs())
            }),
            Group::CrossCoupling => {
                self.max_cross_coupling.map(|m| (-m * scale_of_output.abs(), m * scale_of_output.abs()))
            }
            Group::SecondOrder => None,
        }
    }

    /// Whether any limit is set.
    pub fn has_limits(&self) -> bool {
        self.max_bias_change.is_some()
            || self.max_relative_scale_change.is_some()
            || self.max_cross_coupling.is_some()
    }
}

/// Tolerances per serial, per sensor model, and a default, as read from the spec TOML
/// ([`crate::formats::tolerance_toml`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ToleranceSpec {
    pub default: Option<Tolerance>,
    pub models: Vec<(String, Tolerance)>,
    pub serials: Vec<(String, Tolerance)>,
}

impl ToleranceSpec {
    /// The serial's own entry, else its model's, else the default; with where it came from.
    pub fn for_sensor(&self, serial: &str, model: Option<&str>) -> Option<(String, &Tolerance)> {
        if let Some((name, t)) = self.serials.iter().find(|(s, _)| s == serial) {
            return Some((format!("serial \"{name}\""), t));
        }
        if let Some(model) = model
            && let Some((name, t)) = self.models.iter().find(|(m, _)| m == model)
        {
            return Some((format!("model \"{name}\""), t));
        }
        self.default.as_ref().map(|t| ("default".to_string(), t))
    }
}
