//! Keyword arguments as the CLI's `calibrate` arguments: each keyword is the flag of the same name
//! (`max_error` is `--max-error`), parsed by the CLI's own clap definition, so defaults, checks and
//! messages are the CLI's.

use crate::errors;
use accelcal_cli::commands::calibrate::Args;
use clap::Parser;
use pyo3::PyResult;
use std::collections::BTreeMap;

/// The CLI's `calibrate` arguments, parsed alone.
#[derive(Debug, Parser)]
#[command(name = "calibrate", no_binary_name = true)]
struct Line {
    #[command(flatten)]
    args: Args,
}

/// The keyword arguments of `accelcal.calibrate` and `accelcal.detect`, as given.
#[derive(Debug, Clone, Default)]
pub struct Options {
    pub plan: Option<String>,
    pub method: String,
    pub model: String,
    pub columns: Option<String>,
    pub label: Option<String>,
    pub rate: Option<f64>,
    pub gravity: Option<f64>,
    pub unit: Option<String>,
    pub meta: BTreeMap<String, String>,
    pub exclude: Vec<String>,
    pub rails: Option<(f64, f64)>,
    pub outlier_threshold: Option<f64>,
    pub allow_exact: bool,
    pub allow_partial: bool,
    pub white_noise_type_a: bool,
    pub delimiter: Option<String>,
    pub rate_column: Option<String>,
    pub temperature_column: Option<String>,
    /// Also fit the thermal model (`--thermal`), with `reference_temperature` as T_ref.
    pub thermal: bool,
    pub reference_temperature: Option<f64>,
    pub min_duration: Option<f64>,
    pub noise: Option<f64>,
    pub settle: Option<f64>,
    pub band: Option<f64>,
    pub max_error: Option<f64>,
    pub max_tilt: Option<f64>,
    /// Hash a file's bytes as they are read, as `--json` does (the calibration names its source).
    pub hash: bool,
}

impl Options {
    /// The command line these keywords stand for, with `data` as the files (or names of arrays).
    /// Values are joined to their flags (`--plan=x`), so none is read as a flag.
    fn command_line(&self, data: &[String]) -> Vec<String> {
        let mut line: Vec<String> = Vec::new();
        let mut text = |flag: &str, value: &Option<String>| {
            if let Some(value) = value {
                line.push(format!("--{flag}={value}"));
            }
        };
        text("plan", &self.plan);
        text("columns", &self.columns);
        text("label", &self.label);
        text("unit", &self.unit);
        text("delimiter", &self.delimiter);
        text("rate-column", &self.rate_column);
        text("temperature-column", &self.temperature_column);
        text("rails", &self.rails.map(|(low, high)| format!("{low},{high}")));
        let numbers = [
            ("rate", self.rate),
            ("gravity", self.gravity),
            ("outlier-threshold", self.outlier_threshold),
            ("min-duration", self.min_duration),
            ("noise", self.noise),
            ("settle", self.settle),
            ("band", self.band),
            ("max-error", self.max_error),
            ("max-tilt", self.max_tilt),
            ("reference-temperature", self.reference_temperature),
        ];
        for (flag, value) in numbers {
            if let Some(value) = value {
                line.push(format!("--{flag}={value}"));
            }
        }
        line.push(format!("--method={}", self.method));
        line.push(format!("--model={}", self.model));
        for (key, value) in &self.meta {
            line.push(format!("--meta={key}={value}"));
        }
        for exclude in &self.exclude {
            line.push(format!("--exclude={exclude}"));
        }
        if self.allow_exact {
            line.push("--allow-exact".to_string());
        }
        if self.allow_partial {
            line.push("--allow-partial".to_string());
        }
        if self.thermal {
            line.push("--thermal".to_string());
        }
        if self.white_noise_type_a {
            line.push("--white-noise-type-a".to_string());
        }
        // The calibration JSON is what Python returns: the source is hashed as for `--json`.
        if self.hash {
            line.push("--json".to_string());
        }
        line.push("--quiet".to_string());
        line.push("--".to_string());
        line.extend(data.iter().cloned());
        line
    }

    /// The CLI's arguments for these keywords and `data`, or the CLI's complaint about a value.
    pub fn args(&self, data: &[String]) -> PyResult<Args> {
        let line = self.command_line(data);
        match Line::try_parse_from(&line) {
            Ok(parsed) => Ok(parsed.args),
            Err(error) => {
                let text = error.to_string();
                let first = text.split("\n\n").next().unwrap_or(&text).trim();
                let first = first.strip_prefix("error: ").unwrap_or(first);
                let lines: Vec<&str> = first.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
                let text = without_value_names(&lines.join("; ").replace('\'', "\""));
                Err(errors::message(errors::pythonic(&text)))
            }
        }
    }
}

/// clap's message without the value names of flags (`--model <MODEL>` reads `--model`).
fn without_value_names(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(" <") {
        let after = &rest[start + 2..];
        match after.find('>') {
            Some(end)
                if end > 0 && after[..end].chars().all(|c| c.is_ascii_uppercase() || "_:,.|".contains(c)) =>
            {
                out.push_str(&rest[..start]);
                rest = &after[end + 1..];
            }
            _ => {
                out.push_str(&rest[..start + 2]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::without_value_names;

    #[test]
    fn value_names_are_left_out() {
        assert_eq!(
            without_value_names("invalid value \"cubic\" for \"--model <MODEL>\"; [possible values: a, b]"),
            "invalid value \"cubic\" for \"--model\"; [possible values: a, b]"
        );
        assert_eq!(without_value_names("a < b <c>"), "a < b <c>");
    }
}
