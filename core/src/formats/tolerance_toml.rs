//! The tolerance spec TOML (`--spec`): limits and the interval rule per serial, per sensor model
//! (`meta.sensor` of the calibrations) and a default. The serial's table wins over the model's,
//! which wins over `[default]`.
//!
//! ```toml
//! [default]
//! max_bias_change = 0.005            # |U0 − U0 of the first calibration|, output unit
//! max_relative_scale_change = 0.001  # |k_ii / k_ii of the first calibration − 1|
//! max_cross_coupling = 0.01          # |k_ij| / |k_jj|
//! method = "staircase"               # or "control-chart" (ILAC-G24 / OIML D 10 methods 1 and 2)
//! initial_interval_days = 365
//! min_interval_days = 90
//! max_interval_days = 1095
//! lengthen = 1.25                    # staircase: in tolerance
//! shorten = 0.5                      # staircase: out of tolerance
//! coverage = 2                       # control chart: k of the trend's uncertainty
//! due_window_days = 30
//!
//! [model."ADXL355"]
//! max_bias_change = 0.002
//!
//! [serial."A123"]
//! max_bias_change = 0.001
//! method = "control-chart"
//! ```
//!
//! Every member is optional; the interval figures default to [`IntervalRule::default`]. Unknown
//! members are refused.

use crate::error::{Error, Result};
use crate::history::{IntervalMethod, IntervalRule, Tolerance, ToleranceSpec};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecDocument {
    default: Option<ToleranceDocument>,
    #[serde(default)]
    model: BTreeMap<String, ToleranceDocument>,
    #[serde(default)]
    serial: BTreeMap<String, ToleranceDocument>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ToleranceDocument {
    max_bias_change: Option<f64>,
    max_relative_scale_change: Option<f64>,
    max_cross_coupling: Option<f64>,
    method: Option<String>,
    initial_interval_days: Option<f64>,
    min_interval_days: Option<f64>,
    max_interval_days: Option<f64>,
    lengthen: Option<f64>,
    shorten: Option<f64>,
    coverage: Option<f64>,
    due_window_days: Option<f64>,
}

impl ToleranceDocument {
    fn to_tolerance(&self, name: &str) -> Result<Tolerance> {
        let defaults = IntervalRule::default();
        let method = match self.method.as_deref() {
            None => defaults.method,
            Some(text) => IntervalMethod::parse(text).ok_or_else(|| {
                Error::invalid(
                    format!("{name}.method"),
                    format!("must be \"staircase\" or \"control-chart\", got \"{text}\""),
                )
            })?,
        };
        let tolerance = Tolerance {
            max_bias_change: self.max_bias_change,
            max_relative_scale_change: self.max_relative_scale_change,
            max_cross_coupling: self.max_cross_coupling,
            interval: IntervalRule {
                method,
                initial_days: self.initial_interval_days.unwrap_or(defaults.initial_days),
                min_days: self.min_interval_days.unwrap_or(defaults.min_days),
                max_days: self.max_interval_days.unwrap_or(defaults.max_days),
                lengthen: self.lengthen.unwrap_or(defaults.lengthen),
                shorten: self.shorten.unwrap_or(defaults.shorten),
                coverage: self.coverage.unwrap_or(defaults.coverage),
                due_window_days: self.due_window_days.unwrap_or(defaults.due_window_days),
            },
        };
        tolerance.validate(name)?;
        Ok(tolerance)
    }
}

/// Reads a spec; syntax errors carry the line and column, bad values name the table and member.
pub fn read_tolerance_spec(text: &str) -> Result<ToleranceSpec> {
    let document: SpecDocument = toml::from_str(text).map_err(|error| {
        let message = error.message().to_string();
        match error.span() {
            Some(span) => {
                let before = &text[..span.start.min(text.len())];
                let line = before.matches('\n').count() as u64 + 1;
                let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) as u64 + 1;
                Error::parse(line, Some(column), message)
            }
            None => Error::Format(message),
        }
    })?;
    let mut spec = ToleranceSpec::default();
    if let Some(default) = &document.default {
        spec.default = Some(default.to_tolerance("default")?);
    }
    for (model, table) in &document.model {
        spec.models.push((model.clone(), table.to_tolerance(&format!("model.\"{model}\""))?));
    }
    for (serial, table) in &document.serial {
        spec.serials.push((serial.clone(), table.to_tolerance(&format!("serial.\"{serial}\""))?));
    }
    Ok(spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serial_beats_model_beats_default_and_bad_values_are_named() {
        let text = "[default]\nmax_bias_change = 0.01\n\n[model.\"ADXL355\"]\nmax_bias_change = 0.002\n\
                    method = \"control-chart\"\n\n[serial.\"A1\"]\nmax_relative_scale_change = 1e-3\nlengthen = 1.5\n";
        let spec = read_tolerance_spec(text).unwrap();
        let (source, t) = spec.for_sensor("A1", Some("ADXL355")).unwrap();
        assert_eq!(
            (source.as_str(), t.max_relative_scale_change, t.interval.lengthen),
            ("serial \"A1\"", Some(1e-3), 1.5)
        );
        let (source, t) = spec.for_sensor("B2", Some("ADXL355")).unwrap();
        assert_eq!((source.as_str(), t.interval.method), ("model \"ADXL355\"", IntervalMethod::ControlChart));
        assert_eq!(spec.for_sensor("B2", None).unwrap().1.max_bias_change, Some(0.01));
        let bad = read_tolerance_spec("[default]\nshorten = 2\n").unwrap_err().to_string();
        assert!(bad.contains("default.shorten"), "{bad}");
        let typo = read_tolerance_spec("[default]\nmax_bias = 1\n").unwrap_err().to_string();
        assert!(typo.contains("line 2"), "{typo}");
        let method = read_tolerance_spec("[serial.X]\nmethod = \"yearly\"\n").unwrap_err().to_string();
        assert!(method.contains("serial.\"X\".method"), "{method}");
    }
}
