//! The noise analysis as JSON (`accelcal noise --json`): per channel the τ, the overlapping Allan
//! deviation and its 95 % interval, and the fitted noise terms with their units.
//!
//! Shape: `{"source", "interval": {"basis", "first_sample", "samples", "start_s", "end_s"}, "rate_hz",
//! "confidence", "uncertainty_scope", "channels": [{"name", "unit", "tau_s": [...], "adev": [...], "adev_low": [...],
//! "adev_high": [...], "edf": [...], "terms": {...}}]}`. A term the data does not resolve is null.

use crate::noise::{NoiseReport, NoiseTerm, allan::CONFIDENCE};
use serde::Serialize;

#[derive(Debug, Serialize)]
struct NoiseJson<'a> {
    source: &'a str,
    interval: IntervalJson,
    rate_hz: f64,
    confidence: f64,
    /// What the terms' ± and intervals cover.
    uncertainty_scope: &'static str,
    channels: Vec<ChannelJson<'a>>,
}

#[derive(Debug, Serialize)]
struct IntervalJson {
    basis: &'static str,
    first_sample: u64,
    samples: u64,
    start_s: f64,
    end_s: f64,
}

#[derive(Debug, Serialize)]
struct ChannelJson<'a> {
    name: &'a str,
    unit: &'a str,
    tau_s: Vec<f64>,
    adev: Vec<f64>,
    adev_low: Vec<f64>,
    adev_high: Vec<f64>,
    edf: Vec<f64>,
    terms: TermsJson,
}

#[derive(Debug, Serialize)]
struct TermsJson {
    velocity_random_walk: Option<TermJson>,
    bias_instability: Option<BiasJson>,
    rate_random_walk: Option<TermJson>,
    fit_chi2: f64,
    fit_dof: usize,
}

#[derive(Debug, Serialize)]
struct TermJson {
    value: f64,
    uncertainty: f64,
    low: f64,
    high: f64,
    unit: String,
}

#[derive(Debug, Serialize)]
struct BiasJson {
    value: f64,
    low: f64,
    high: f64,
    tau_s: f64,
    /// False when B is an upper bound (the lowest point is the longest τ).
    floor_reached: bool,
    unit: String,
}

/// Units of the terms for samples in `unit`: N in unit/√Hz, B in unit, K in unit/√s.
pub fn term_units(unit: &str) -> [String; 3] {
    [format!("{unit}/√Hz"), unit.to_string(), format!("{unit}/√s")]
}

/// The report as pretty JSON.
pub fn write_noise_json(report: &NoiseReport) -> String {
    let term = |t: &Option<NoiseTerm>, unit: &str| {
        t.as_ref().map(|t| TermJson {
            value: t.value,
            uncertainty: t.uncertainty,
            low: t.low,
            high: t.high,
            unit: unit.to_string(),
        })
    };
    let json = NoiseJson {
        source: &report.source,
        interval: IntervalJson {
            basis: report.basis.name(),
            first_sample: report.first_sample,
            samples: report.samples,
            start_s: report.start_s,
            end_s: report.end_s,
        },
        rate_hz: report.rate_hz,
        confidence: CONFIDENCE,
        uncertainty_scope: crate::noise::TERMS_UNCERTAINTY,
        channels: report
            .channels
            .iter()
            .map(|channel| {
                let points = &channel.noise.allan.points;
                let terms = &channel.noise.terms;
                let units = term_units(&channel.unit);
                ChannelJson {
                    name: &channel.name,
                    unit: &channel.unit,
                    tau_s: points.iter().map(|p| p.tau_s).collect(),
                    adev: points.iter().map(|p| p.adev).collect(),
                    adev_low: points.iter().map(|p| p.adev_low).collect(),
                    adev_high: points.iter().map(|p| p.adev_high).collect(),
                    edf: points.iter().map(|p| p.edf).collect(),
                    terms: TermsJson {
                        velocity_random_walk: term(&terms.velocity_random_walk, &units[0]),
                        bias_instability: terms.bias_instability.as_ref().map(|b| BiasJson {
                            value: b.value,
                            low: b.low,
                            high: b.high,
                            tau_s: b.tau_s,
                            floor_reached: b.floor_reached,
                            unit: units[1].clone(),
                        }),
                        rate_random_walk: term(&terms.rate_random_walk, &units[2]),
                        fit_chi2: terms.fit_chi2,
                        fit_dof: terms.fit_dof,
                    },
                }
            })
            .collect(),
    };
    // Every number is finite (the analysis guarantees it), so this cannot fail.
    serde_json::to_string_pretty(&json).unwrap_or_default() + "\n"
}
