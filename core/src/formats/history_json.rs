//! The history JSON: one sensor's history (`accelcal history show --json`), the list of sensors
//! (`history list --json`) and a whole exported store (`history export`).
//!
//! A sensor:
//!
//! ```json
//! {
//!   "serial": "A123", "sensor": "ADXL355", "status": "in tolerance",  // or "drifting", "due",
//!                                                                       // "overdue", "out of tolerance"
//!   "today": "2026-01-05", "last_calibration": "2025-06-01", "next_due": "2026-06-01",
//!   "tolerance_source": "model \"ADXL355\"",                           // or null
//!   "interval": {"method": "staircase", "interval_days": 365, "explanation": "...",
//!                "initial_days": 365, "min_days": 90, "max_days": 1095, "lengthen": 1.25,
//!                "shorten": 0.5, "coverage": 2, "due_window_days": 30,
//!                "steps": [{"date": "...", "in_tolerance": true, "interval_days": 456.25}]},
//!   "calibrations": [{"id": 3, "date": "...", "sha256": "...", "method": "lsq", "model": "linear"}],
//!   "drift": [{"parameter": "U0x", "unit": "V", "rate_per_year": 1e-4, "u_rate_per_year": 2e-5,
//!              "chi2": 2.1, "dof": 3, "chi2_dof": 0.7, "p_value": 0.55, "significant": true,
//!              "level": 2.5, "u_level": 1e-5, "level_date": "...",
//!              "tolerance_low": 2.49, "tolerance_high": 2.51,
//!              "leaves_tolerance": "2031-02-03", "u_leaves_tolerance_days": 120,
//!              "points": [{"record": 3, "date": "...", "value": 2.5, "u": 1e-5, "u_total": 2e-5}]}],
//!   "notes": ["..."]
//! }
//! ```
//!
//! `rate_per_year` is per mean Gregorian year (365.2425 days); `u` of a point is the part of its
//! uncertainty that varies between calibrations (the trend's weight), `u_total` its combined standard
//! uncertainty. Members without a value (`chi2_dof` with two calibrations, no tolerance) are null.

use crate::history::{DAYS_PER_YEAR, SensorHistory};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointDocument {
    pub record: i64,
    pub date: String,
    pub value: f64,
    pub u: f64,
    pub u_total: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriftDocument {
    pub parameter: String,
    pub unit: String,
    pub rate_per_year: Option<f64>,
    pub u_rate_per_year: Option<f64>,
    pub chi2: Option<f64>,
    pub dof: Option<usize>,
    pub chi2_dof: Option<f64>,
    pub p_value: Option<f64>,
    /// |rate| > 2·u(rate).
    pub significant: Option<bool>,
    pub level: Option<f64>,
    pub u_level: Option<f64>,
    pub level_date: Option<String>,
    pub tolerance_low: Option<f64>,
    pub tolerance_high: Option<f64>,
    pub leaves_tolerance: Option<String>,
    pub u_leaves_tolerance_days: Option<f64>,
    pub points: Vec<PointDocument>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntervalStepDocument {
    pub date: String,
    pub in_tolerance: Option<bool>,
    pub interval_days: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntervalDocument {
    pub method: String,
    pub interval_days: f64,
    pub explanation: String,
    pub initial_days: f64,
    pub min_days: f64,
    pub max_days: f64,
    pub lengthen: f64,
    pub shorten: f64,
    pub coverage: f64,
    pub due_window_days: f64,
    pub steps: Vec<IntervalStepDocument>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationEntryDocument {
    pub id: i64,
    pub date: String,
    pub sha256: String,
    pub method: String,
    pub model: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorDocument {
    pub serial: String,
    pub sensor: Option<String>,
    pub status: String,
    pub today: String,
    pub last_calibration: String,
    pub next_due: String,
    pub tolerance_source: Option<String>,
    pub interval: IntervalDocument,
    pub calibrations: Vec<CalibrationEntryDocument>,
    pub drift: Vec<DriftDocument>,
    pub notes: Vec<String>,
}

/// One line of `history list --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSummaryDocument {
    pub serial: String,
    pub sensor: Option<String>,
    pub calibrations: usize,
    pub last_calibration: String,
    pub status: String,
    pub next_due: String,
    pub method: String,
}

/// A finite value or null.
fn finite(value: f64) -> Option<f64> {
    value.is_finite().then_some(value)
}

impl SensorDocument {
    pub fn from_history(history: &SensorHistory) -> SensorDocument {
        let origin = history.records.first().map(|r| r.date).unwrap_or(history.today);
        let drift = history
            .drift
            .iter()
            .map(|d| {
                let trend = d.trend.as_ref();
                DriftDocument {
                    parameter: d.parameter.clone(),
                    unit: d.unit.clone(),
                    rate_per_year: trend.and_then(|t| finite(t.rate)),
                    u_rate_per_year: trend.and_then(|t| finite(t.u_rate)),
                    chi2: trend.filter(|t| t.dof > 0).and_then(|t| finite(t.chi2)),
                    dof: trend.map(|t| t.dof),
                    chi2_dof: trend.and_then(|t| t.chi2_dof()).and_then(finite),
                    p_value: trend.and_then(|t| t.p_value).and_then(finite),
                    significant: trend.map(|t| t.significant(2.0)),
                    level: trend.and_then(|t| finite(t.level)),
                    u_level: trend.and_then(|t| finite(t.u_level)),
                    level_date: trend
                        .map(|t| origin.plus_days((t.mean_years * DAYS_PER_YEAR).round() as i64).to_string()),
                    tolerance_low: d.band.and_then(|b| finite(b.0)),
                    tolerance_high: d.band.and_then(|b| finite(b.1)),
                    leaves_tolerance: d.leaves.map(|(date, _)| date.to_string()),
                    u_leaves_tolerance_days: d.leaves.and_then(|(_, u)| finite(u)),
                    points: d
                        .points
                        .iter()
                        .map(|p| PointDocument {
                            record: p.record,
                            date: p.date.to_string(),
                            value: p.value,
                            u: p.u_varying,
                            u_total: p.u_total.and_then(finite),
                        })
                        .collect(),
                }
            })
            .collect();
        let rule = &history.interval.rule;
        SensorDocument {
            serial: history.serial.clone(),
            sensor: history.sensor_model.clone(),
            status: history.status.name().to_string(),
            today: history.today.to_string(),
            last_calibration: history.records.last().map(|r| r.date.to_string()).unwrap_or_default(),
            next_due: history.interval.next_due.to_string(),
            tolerance_source: history.tolerance_source.clone(),
            interval: IntervalDocument {
                method: rule.method.name().to_string(),
                interval_days: history.interval.interval_days,
                explanation: history.interval.explanation.clone(),
                initial_days: rule.initial_days,
                min_days: rule.min_days,
                max_days: rule.max_days,
                lengthen: rule.lengthen,
                shorten: rule.shorten,
                coverage: rule.coverage,
                due_window_days: rule.due_window_days,
                steps: history
                    .interval
                    .steps
                    .iter()
                    .map(|s| IntervalStepDocument {
                        date: s.date.to_string(),
                        in_tolerance: s.in_tolerance,
                        interval_days: s.interval_days,
                    })
                    .collect(),
            },
            calibrations: history
                .records
                .iter()
                .map(|r| CalibrationEntryDocument {
                    id: r.id,
                    date: r.date.to_string(),
                    sha256: r.sha256.clone(),
                    method: r.calibration.method.name().to_string(),
                    model: r.calibration.model_kind().name().to_string(),
                })
                .collect(),
            drift,
            notes: history.notes.clone(),
        }
    }
}

impl SensorSummaryDocument {
    pub fn from_history(history: &SensorHistory) -> SensorSummaryDocument {
        SensorSummaryDocument {
            serial: history.serial.clone(),
            sensor: history.sensor_model.clone(),
            calibrations: history.records.len(),
            last_calibration: history.records.last().map(|r| r.date.to_string()).unwrap_or_default(),
            status: history.status.name().to_string(),
            next_due: history.interval.next_due.to_string(),
            method: history.interval.rule.method.name().to_string(),
        }
    }
}

/// Pretty JSON of any of these documents, ending with a newline.
pub fn to_json<T: Serialize>(document: &T) -> String {
    match serde_json::to_string_pretty(document) {
        Ok(mut text) => {
            text.push('\n');
            text
        }
        Err(error) => format!("{{\"error\": \"{error}\"}}\n"),
    }
}

/// One stored record in an export.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordDocument {
    pub id: i64,
    pub serial: String,
    pub date: String,
    pub sha256: String,
    pub source_sha256: Option<String>,
    pub added_at: String,
    pub added_by: String,
    pub supersedes: Option<i64>,
    pub reason: Option<String>,
    /// The calibration JSON, as stored.
    pub document: String,
}

/// `accelcal history export`: every sensor's history and every record, superseded ones too.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HistoryExportDocument {
    /// `accelcal-history`.
    pub format: String,
    pub version: u64,
    pub today: String,
    pub sensors: Vec<SensorDocument>,
    pub records: Vec<RecordDocument>,
}

/// Value of an export's `"format"`.
pub const EXPORT_FORMAT: &str = "accelcal-history";

/// The calibration documents of an exported history (`accelcal history export`), superseded ones
/// left out.
pub fn documents_of_export(text: &str) -> crate::Result<Vec<String>> {
    let export: HistoryExportDocument = serde_json::from_str(text)
        .map_err(|e| crate::Error::Format(format!("not an accelcal history export: {e}")))?;
    if export.format != EXPORT_FORMAT || export.version != 1 {
        return Err(crate::Error::Format(format!(
            "not an accelcal history export of version 1 (format {:?})",
            export.format
        )));
    }
    let superseded: Vec<i64> = export.records.iter().filter_map(|r| r.supersedes).collect();
    Ok(export.records.into_iter().filter(|r| !superseded.contains(&r.id)).map(|r| r.document).collect())
}
