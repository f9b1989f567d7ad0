//! A sensor's calibration history: its calibrations in date order, each parameter's drift, whether it
//! is in tolerance, and when it is due (ISO/IEC 17025 §7.8; ILAC-G24:2022 / OIML D 10:2022 for the
//! intervals). No IO and no clock: the records come in parsed, and today as a [`Date`].
//!
//! Drift weights: a parameter's point carries the standard uncertainty of the components that vary
//! from one calibration to the next: noise (type A) and the per-calibration alignment of the budget.
//! A component shared by every calibration on the same rig (radius, element positions, rate, local g,
//! a closed form's bias) moves all points together and leaves the slope alone, so it is left out of
//! the weights. A calibration without a budget gives its stated uncertainty.

pub mod date;
pub mod drift;
pub mod tolerance;

use crate::error::{Error, Result};
use crate::export::parameters::{Group, ParameterRow, parameter_rows};
use crate::formats::calibration_json::CalibrationExtras;
use crate::solve::Calibration;
use crate::uncertainty::Source;
pub use date::{DAYS_PER_YEAR, Date};
pub use drift::{Point, Trend};
pub use tolerance::{IntervalMethod, IntervalRule, Tolerance, ToleranceSpec};

/// The meta keys a stored record must have.
pub const REQUIRED_META: [&str; 2] = ["serial", "date"];

/// A calibration as the history sees it: parsed, with the store's id and hash.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryRecord {
    pub id: i64,
    pub sha256: String,
    pub date: Date,
    pub calibration: Calibration,
    pub extras: CalibrationExtras,
}

/// The serial and date of a calibration's meta, refused with a message when missing or malformed.
pub fn identity(extras: &CalibrationExtras) -> Result<(String, Date)> {
    let get = |key: &str| -> Result<&str> {
        extras.meta.get(key).map(|v| v.trim()).filter(|v| !v.is_empty()).ok_or_else(|| {
            Error::invalid(
                format!("meta.{key}"),
                format!("is required for a record (calibrate with --meta {key}=…)"),
            )
        })
    };
    let serial = get("serial")?;
    if serial.chars().any(|c| c.is_control()) || serial.chars().count() > 200 {
        return Err(Error::invalid(
            "meta.serial",
            "must be at most 200 characters with no control character",
        ));
    }
    let date = Date::parse(get("date")?, "meta.date")?;
    Ok((serial.to_string(), date))
}

/// A stored record's document read: a version 2 calibration JSON with `meta.serial` and `meta.date`.
/// Returns the calibration, its extras, the serial and the date.
pub fn read_record(text: &str) -> Result<(Calibration, CalibrationExtras, String, Date)> {
    #[derive(serde::Deserialize)]
    struct Version {
        version: u64,
    }
    let (calibration, extras) = crate::formats::calibration_json::read_calibration_record(text)?;
    let version: Version = serde_json::from_str(text).map_err(|e| Error::Format(e.to_string()))?;
    if version.version != 2 {
        return Err(Error::invalid(
            "version",
            format!("a record must be a version 2 calibration JSON, this one is version {}", version.version),
        ));
    }
    let (serial, date) = identity(&extras)?;
    Ok((calibration, extras, serial, date))
}

/// The sensor model a calibration names (`meta.sensor`, else `meta.model`).
pub fn sensor_model(extras: &CalibrationExtras) -> Option<&str> {
    extras
        .meta
        .get("sensor")
        .or_else(|| extras.meta.get("model"))
        .map(|s| s.as_str())
        .filter(|s| !s.is_empty())
}

/// A sensor's status today.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    InTolerance,
    /// A parameter's trend is significant and leaves its band within two intervals of the last
    /// calibration (with no tolerance: a trend beyond 3 u).
    Drifting,
    /// Within the due window before the due date.
    Due,
    Overdue,
    /// The last calibration was found out of tolerance.
    OutOfTolerance,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::InTolerance => "in tolerance",
            Status::Drifting => "drifting",
            Status::Due => "due",
            Status::Overdue => "overdue",
            Status::OutOfTolerance => "out of tolerance",
        }
    }
}

/// One point of a parameter's history.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryPoint {
    pub record: i64,
    pub date: Date,
    pub value: f64,
    /// What varies between calibrations (the weight).
    pub u_varying: f64,
    /// The calibration's combined standard uncertainty.
    pub u_total: Option<f64>,
}

/// A parameter's drift.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterDrift {
    pub parameter: String,
    pub group: Group,
    pub unit: String,
    pub points: Vec<HistoryPoint>,
    /// The weighted line; `None` with fewer than two dated points.
    pub trend: Option<Trend>,
    /// The tolerance band, in the parameter's unit.
    pub band: Option<(f64, f64)>,
    /// The date at which the trend leaves the band, and its standard uncertainty in days; only for a
    /// significant trend (|rate| > 2·u(rate)).
    pub leaves: Option<(Date, f64)>,
}

/// One step of the interval's history.
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalStep {
    pub date: Date,
    /// As found, against the tolerance; `None` for the first calibration (the reference) or without
    /// limits.
    pub in_tolerance: Option<bool>,
    pub interval_days: f64,
}

/// The next due date and how it was set.
#[derive(Debug, Clone, PartialEq)]
pub struct Interval {
    pub rule: IntervalRule,
    pub steps: Vec<IntervalStep>,
    pub interval_days: f64,
    pub next_due: Date,
    /// How the figure was reached, in words.
    pub explanation: String,
}

/// A sensor's history, evaluated on `today`.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorHistory {
    pub serial: String,
    pub sensor_model: Option<String>,
    pub records: Vec<HistoryRecord>,
    pub drift: Vec<ParameterDrift>,
    /// Where the tolerance came from (`serial "A1"`, `model "X"`, `default`), if any.
    pub tolerance_source: Option<String>,
    pub tolerance: Option<Tolerance>,
    pub interval: Interval,
    pub status: Status,
    pub today: Date,
    pub notes: Vec<String>,
}

/// Each parameter's varying standard uncertainty, by name: noise and alignment of the budget combined,
/// else the stated uncertainty.
fn varying_uncertainty(row: &ParameterRow, extras: &CalibrationExtras) -> Option<f64> {
    if let Some(budget) = &extras.budget
        && let Some(index) = budget.parameter_names.iter().position(|n| *n == row.name)
    {
        let part = |source: Source| {
            budget
                .contributions
                .iter()
                .find(|c| c.source == source)
                .and_then(|c| c.standard.get(index))
                .copied()
        };
        let (noise, alignment) = (part(Source::Noise), part(Source::Alignment));
        if noise.is_some() || alignment.is_some() {
            let u = (noise.unwrap_or(0.0).powi(2) + alignment.unwrap_or(0.0).powi(2)).sqrt();
            if u > 0.0 && u.is_finite() {
                return Some(u);
            }
        }
    }
    row.sigma.filter(|s| s.is_finite() && *s > 0.0)
}

/// The scale factor of output axis `axis` in a calibration.
fn scale_of(calibration: &Calibration, axis: usize) -> f64 {
    calibration.model.matrix[axis % 3][axis % 3]
}

/// Whether a calibration is in tolerance against the reference rows (`None` without limits).
fn as_found(tolerance: &Tolerance, reference: &[ParameterRow], calibration: &Calibration) -> Option<bool> {
    if !tolerance.has_limits() {
        return None;
    }
    let rows = parameter_rows(calibration);
    Some(reference.iter().all(|r| {
        let Some(row) = rows.iter().find(|row| row.name == r.name) else { return true };
        match tolerance.band(r, scale_of(calibration, r.output)) {
            Some((low, high)) => (low..=high).contains(&row.value),
            None => true,
        }
    }))
}

fn clamp_days(days: f64, rule: &IntervalRule) -> f64 {
    days.clamp(rule.min_days, rule.max_days)
}

/// Method 1, the staircase, over the calibrations in date order.
fn staircase(rule: &IntervalRule, found: &[(Date, Option<bool>)]) -> (Vec<IntervalStep>, f64, String) {
    let mut interval = rule.initial_days;
    let mut steps = Vec::with_capacity(found.len());
    for (index, &(date, in_tolerance)) in found.iter().enumerate() {
        if index > 0 {
            interval = match in_tolerance {
                Some(true) => clamp_days(interval * rule.lengthen, rule),
                Some(false) => clamp_days(interval * rule.shorten, rule),
                None => interval,
            };
        }
        steps.push(IntervalStep { date, in_tolerance, interval_days: interval });
    }
    let explanation = format!(
        "ILAC-G24:2022 / OIML D 10:2022 method 1 (automatic adjustment, \"staircase\"): start at {:.0} days; \
         each recalibration found in tolerance multiplies the interval by {}, one found out of tolerance by {}; \
         kept within {:.0} to {:.0} days",
        rule.initial_days, rule.lengthen, rule.shorten, rule.min_days, rule.max_days
    );
    (steps, interval, explanation)
}

/// Method 2, the control chart: the first day after the last calibration on which a trend widened by
/// `coverage` standard uncertainties meets its band.
fn control_chart(rule: &IntervalRule, drift: &[ParameterDrift], origin: Date, last: Date) -> (f64, String) {
    let mut limiting: Option<(f64, String)> = None;
    for parameter in drift {
        let (Some(trend), Some((low, high))) = (&parameter.trend, parameter.band) else { continue };
        let max_day = rule.max_days.ceil() as i64;
        let mut reached = None;
        for day in 0..=max_day {
            let years = last.plus_days(day).years_since(origin);
            let (value, u) = (trend.value_at(years), rule.coverage * trend.u_at(years));
            if value + u > high || value - u < low {
                reached = Some(day as f64);
                break;
            }
        }
        if let Some(day) = reached
            && limiting.as_ref().is_none_or(|(d, _)| day < *d)
        {
            limiting = Some((day, parameter.parameter.clone()));
        }
    }
    let head = format!(
        "ILAC-G24:2022 / OIML D 10:2022 method 2 (control chart): the interval ends where a parameter's trend \
         ± {} u(trend) first reaches its tolerance band, kept within {:.0} to {:.0} days",
        rule.coverage, rule.min_days, rule.max_days
    );
    match limiting {
        Some((day, name)) => (
            clamp_days(day, rule),
            format!("{head}; limited by {name}, which reaches it {day:.0} days after the last calibration"),
        ),
        None => {
            (rule.max_days, format!("{head}; no trend reaches its band within {:.0} days", rule.max_days))
        }
    }
}

/// The history of one sensor from its current records (superseded ones left out by the caller).
pub fn sensor_history(
    serial: &str,
    mut records: Vec<HistoryRecord>,
    spec: Option<&ToleranceSpec>,
    today: Date,
) -> Result<SensorHistory> {
    if records.is_empty() {
        return Err(Error::data(format!("no calibration of sensor \"{serial}\"")));
    }
    records.sort_by(|a, b| a.date.cmp(&b.date).then(a.id.cmp(&b.id)));
    let mut notes = Vec::new();
    let sensor_model = records.iter().rev().find_map(|r| sensor_model(&r.extras)).map(str::to_string);
    let found = spec.and_then(|s| s.for_sensor(serial, sensor_model.as_deref()));
    let (tolerance_source, tolerance) = match found {
        Some((source, t)) => (Some(source), Some(t.clone())),
        None => (None, None),
    };
    let origin = records[0].date;
    let reference = parameter_rows(&records[0].calibration);
    let last = &records[records.len() - 1];
    let last_scale = |axis: usize| scale_of(&last.calibration, axis);
    let mut drift = Vec::with_capacity(reference.len());
    for reference_row in &reference {
        let mut points = Vec::with_capacity(records.len());
        let mut unit = reference_row.unit.clone();
        for record in &records {
            let rows = parameter_rows(&record.calibration);
            let Some(row) = rows.into_iter().find(|r| r.name == reference_row.name) else { continue };
            if row.unit != reference_row.unit {
                notes.push(format!(
                    "{}: calibration {} is in {} and the first in {}; left out of its trend",
                    row.name, record.id, row.unit, reference_row.unit
                ));
                continue;
            }
            unit = row.unit.clone();
            match varying_uncertainty(&row, &record.extras) {
                Some(u) => points.push(HistoryPoint {
                    record: record.id,
                    date: record.date,
                    value: row.value,
                    u_varying: u,
                    u_total: row.sigma,
                }),
                None => notes.push(format!(
                    "{}: calibration {} states no uncertainty; left out of its trend",
                    row.name, record.id
                )),
            }
        }
        let fit_points: Vec<Point> = points
            .iter()
            .map(|p| Point { years: p.date.years_since(origin), value: p.value, u: p.u_varying })
            .collect();
        let trend = if fit_points.len() >= 2 { drift::fit(&fit_points).ok() } else { None };
        let band = tolerance.as_ref().and_then(|t| t.band(reference_row, last_scale(reference_row.output)));
        let leaves = match (&trend, band) {
            // Only a trend that differs from zero (|rate| > 2u) says when the band is left.
            (Some(trend), Some((low, high))) if trend.significant(2.0) => trend
                .leaves(low, high, origin.years_since(origin))
                .map(|(years, u_years)| {
                    (origin.plus_days((years * DAYS_PER_YEAR).round() as i64), u_years * DAYS_PER_YEAR)
                })
                .filter(|(date, u)| u.is_finite() && date.days.abs() < 3_000_000),
            _ => None,
        };
        drift.push(ParameterDrift {
            parameter: reference_row.name.clone(),
            group: reference_row.group,
            unit,
            points,
            trend,
            band,
            leaves,
        });
    }
    let rule = tolerance.as_ref().map(|t| t.interval).unwrap_or_default();
    let found: Vec<(Date, Option<bool>)> = records
        .iter()
        .enumerate()
        .map(|(index, r)| {
            let judged = tolerance.as_ref().and_then(|t| as_found(t, &reference, &r.calibration));
            (r.date, if index == 0 { None } else { judged })
        })
        .collect();
    let (steps, interval_days, explanation) = match rule.method {
        IntervalMethod::Staircase => staircase(&rule, &found),
        IntervalMethod::ControlChart => {
            let (steps, _, _) = staircase(&rule, &found);
            let (days, text) = if records.len() >= 2 && tolerance.as_ref().is_some_and(Tolerance::has_limits)
            {
                control_chart(&rule, &drift, origin, last.date)
            } else {
                (
                    rule.initial_days,
                    format!(
                        "ILAC-G24:2022 / OIML D 10:2022 method 2 (control chart) needs two calibrations and a tolerance; \
                     the initial interval of {:.0} days applies",
                        rule.initial_days
                    ),
                )
            };
            (steps.into_iter().map(|s| IntervalStep { interval_days: days, ..s }).collect(), days, text)
        }
    };
    let next_due = last.date.plus_days(interval_days.round() as i64);
    if tolerance.is_none() {
        notes.push("no tolerance applies to this sensor: the default interval rule is used".to_string());
    }
    let last_in_tolerance = tolerance.as_ref().and_then(|t| as_found(t, &reference, &last.calibration));
    let horizon = last.date.plus_days((2.0 * interval_days).round() as i64);
    let drifting =
        drift.iter().any(|p| match (&p.trend, tolerance.as_ref().is_some_and(Tolerance::has_limits)) {
            (Some(trend), true) => {
                trend.significant(2.0) && p.leaves.is_some_and(|(date, _)| date <= horizon)
            }
            (Some(trend), false) => trend.significant(3.0),
            _ => false,
        });
    let status = if last_in_tolerance == Some(false) {
        Status::OutOfTolerance
    } else if today > next_due {
        Status::Overdue
    } else if (next_due.days - today.days) as f64 <= rule.due_window_days {
        Status::Due
    } else if drifting {
        Status::Drifting
    } else {
        Status::InTolerance
    };
    Ok(SensorHistory {
        serial: serial.to_string(),
        sensor_model,
        records,
        drift,
        tolerance_source,
        tolerance,
        interval: Interval { rule, steps, interval_days, next_due, explanation },
        status,
        today,
        notes,
    })
}

/// The history of sensor `serial` among `documents` (grouped as [`histories_of_documents`] groups
/// them), or an error when none of them calibrates it.
pub fn history_of_serial(
    documents: &[String],
    spec: Option<&ToleranceSpec>,
    serial: &str,
    today: Date,
) -> Result<SensorHistory> {
    let (histories, _) = histories_of_documents(documents, spec, today)?;
    histories
        .into_iter()
        .find(|h| h.serial == serial)
        .ok_or_else(|| Error::data(format!("no calibration of sensor \"{serial}\"")))
}

/// Every sensor's history from calibration documents (JSON texts; the page's stored calibrations or
/// an exported history), grouped by serial; documents without a serial and date, or not version 2, are
/// counted as skipped. Records are numbered by their place in `documents`.
pub fn histories_of_documents(
    documents: &[String],
    spec: Option<&ToleranceSpec>,
    today: Date,
) -> Result<(Vec<SensorHistory>, usize)> {
    let mut groups: std::collections::BTreeMap<String, Vec<HistoryRecord>> = Default::default();
    let mut skipped = 0;
    for (index, text) in documents.iter().enumerate() {
        match read_record(text) {
            Ok((calibration, extras, serial, date)) => {
                groups.entry(serial).or_default().push(HistoryRecord {
                    id: index as i64 + 1,
                    sha256: crate::hash::sha256_hex(text.as_bytes()),
                    date,
                    calibration,
                    extras,
                })
            }
            Err(_) => skipped += 1,
        }
    }
    let histories = groups
        .into_iter()
        .map(|(serial, records)| sensor_history(&serial, records, spec, today))
        .collect::<Result<Vec<_>>>()?;
    Ok((histories, skipped))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::test_support::calibration;

    fn record(id: i64, date: &str, scale: f64, bias: f64) -> HistoryRecord {
        let mut calibration = calibration();
        calibration.model.matrix[0][0] = scale;
        calibration.model.bias[0] = bias;
        HistoryRecord {
            id,
            sha256: format!("{id:064}"),
            date: Date::parse(date, "date").unwrap(),
            calibration,
            extras: CalibrationExtras::default(),
        }
    }

    fn check(history: &SensorHistory, parameter: &str) -> ParameterDrift {
        history.drift.iter().find(|d| d.parameter == parameter).cloned().unwrap()
    }

    #[test]
    fn staircase_lengthens_in_tolerance_and_shortens_out_of_it() {
        let tolerance = Tolerance { max_bias_change: Some(0.01), ..Tolerance::default() };
        let spec = ToleranceSpec { default: Some(tolerance), ..ToleranceSpec::default() };
        let records = vec![
            record(1, "2020-01-01", 0.022, 2.4),
            record(2, "2021-01-01", 0.022, 2.405),
            record(3, "2022-01-01", 0.022, 2.42),
        ];
        let today = Date::parse("2022-02-01", "today").unwrap();
        let history = sensor_history("A1", records, Some(&spec), today).unwrap();
        let steps: Vec<f64> = history.interval.steps.iter().map(|s| s.interval_days).collect();
        // 365 → in tolerance ×1.25 → out of tolerance ×0.5.
        assert_eq!(steps, vec![365.0, 456.25, 228.125]);
        assert_eq!(history.status, Status::OutOfTolerance);
        assert_eq!(history.interval.next_due.to_string(), "2022-08-17");
        let bias = check(&history, "U0x");
        assert_eq!(bias.band, Some((2.4 - 0.01, 2.4 + 0.01)));
        // The test calibration states σ(U0x) = 1.1e-5 and no budget: points weigh equally.
        // About (2.42 − 2.40) / (731 days), the middle point sitting half a day off the centre.
        assert!((bias.trend.unwrap().rate - 0.02 * DAYS_PER_YEAR / 731.0).abs() < 1e-5);
    }

    #[test]
    fn control_chart_ends_where_the_widened_trend_meets_the_band() {
        // Scale factor drifting +1e-5 V/g a year (exactly) against a 0.1 % band on 0.022: the band's
        // edge 0.022022 is reached 2.2 years after the first calibration.
        let rule = IntervalRule {
            method: IntervalMethod::ControlChart,
            max_days: 3000.0,
            ..IntervalRule::default()
        };
        let tolerance =
            Tolerance { max_relative_scale_change: Some(1e-3), interval: rule, ..Tolerance::default() };
        let spec = ToleranceSpec { models: vec![], serials: vec![("A1".into(), tolerance)], default: None };
        let records: Vec<HistoryRecord> = (0..5)
            .map(|i| {
                let date =
                    Date::from_civil(2020, 1, 1).unwrap().plus_days((i as f64 * DAYS_PER_YEAR * 0.25) as i64);
                record(
                    i + 1,
                    &date.to_string(),
                    0.022 + 1e-5 * date.years_since(Date::from_civil(2020, 1, 1).unwrap()),
                    2.4,
                )
            })
            .collect();
        let history =
            sensor_history("A1", records, Some(&spec), Date::from_civil(2021, 1, 2).unwrap()).unwrap();
        let scale = check(&history, "k_xx");
        let (leaves, _) = scale.leaves.unwrap();
        assert!((leaves.years_since(Date::from_civil(2020, 1, 1).unwrap()) - 2.2).abs() < 0.01, "{leaves}");
        // The widened trend meets the band earlier than the trend itself.
        let last = history.records.last().unwrap().date;
        assert!(history.interval.next_due < leaves && history.interval.next_due > last);
        assert!(
            history.interval.explanation.contains("method 2")
                && history.interval.explanation.contains("k_xx")
        );
        assert_eq!(history.tolerance_source.as_deref(), Some("serial \"A1\""));
    }

    #[test]
    fn identity_is_required() {
        let mut extras = CalibrationExtras::default();
        assert!(identity(&extras).unwrap_err().to_string().contains("meta.serial"));
        extras.meta.insert("serial".into(), "S1".into());
        extras.meta.insert("date".into(), "2024-02-30".into());
        assert!(identity(&extras).unwrap_err().to_string().contains("meta.date"));
        extras.meta.insert("date".into(), "2024-02-29".into());
        assert_eq!(identity(&extras).unwrap().0, "S1");
    }
}
