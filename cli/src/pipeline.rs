//! From a data file to the plateau table the solvers take: a plateau table is read as it is, a
//! labelled log is averaged per label, a raw log is streamed once through plateau detection and the
//! plateaus assigned to the plan's steps.

use crate::checks::{above_up_to, each_given, non_negative, positive, with_flags};
use crate::failure::{CliResult, Failure, InFile};
use crate::input::{DataKind, ReadArgs, read_text, sniff_kind, stream_raw};
use accelcal::export::svg::{EnvelopeTrace, PlateauMark};
use accelcal::formats::plateau_csv::{read_plateau_csv, write_plateau_csv};
use accelcal::plan::{Position, Rig};
use accelcal::raw::assign::{AssignOptions, Assignment, assign};
use accelcal::raw::detect::{DetectOptions, DetectedPlateau, Detection, Detector};
use accelcal::raw::labelled::LabelAverager;
use accelcal::{Plan, Plateau};
use std::fmt::Write;
use std::path::Path;

/// Thresholds of the plateau detector and the assignment; each has a default that suits simulated
/// campaigns and imucal's real session.
#[derive(Debug, Clone, Default, clap::Args)]
#[command(next_help_heading = "Plateau detection")]
pub struct DetectArgs {
    /// Shortest plateau kept, after trimming (s, ≥ 0).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub min_duration: Option<f64>,
    /// Noise standard deviation per channel (output unit, > 0) instead of the estimate from the data.
    #[arg(long, value_name = "STD", allow_negative_numbers = true)]
    pub noise: Option<f64>,
    /// Settling time cut from both ends of each plateau (s, ≥ 0).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub settle: Option<f64>,
    /// Samples must stay within this many noise σ of the plateau mean (> 0).
    #[arg(long, value_name = "K", allow_negative_numbers = true)]
    pub band: Option<f64>,
    /// Largest difference (g, > 0) between a plateau and the step it is assigned to.
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    pub max_error: Option<f64>,
    /// Gravity plans: largest tilt (degrees, in (0, 90]) of a plateau from its axis.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub max_tilt: Option<f64>,
}

/// Core names of detection and assignment options, and the flags that set them.
const DETECT_FLAGS: [(&str, &str); 7] = [
    ("min duration", "--min-duration"),
    ("noise", "--noise"),
    ("trim", "--settle"),
    ("band k", "--band"),
    ("rate", "--rate"),
    ("max error", "--max-error"),
    ("max tilt", "--max-tilt"),
];

impl DetectArgs {
    /// Every given flag within its domain, checked before any file is read.
    pub fn validate(&self) -> CliResult {
        each_given(&[("--min-duration", self.min_duration), ("--settle", self.settle)], |flag, value| {
            non_negative(flag, value, "s")
        })?;
        each_given(&[("--noise", self.noise), ("--band", self.band)], |flag, value| {
            positive(flag, value, "")
        })?;
        each_given(&[("--max-error", self.max_error)], |flag, value| positive(flag, value, "g"))?;
        each_given(&[("--max-tilt", self.max_tilt)], |flag, value| {
            above_up_to(flag, value, 0.0, 90.0, "degrees")
        })
    }

    fn detect_options(&self, rate: Option<f64>) -> DetectOptions {
        let mut options = DetectOptions { rate_hz: rate, ..DetectOptions::default() };
        if let Some(value) = self.min_duration {
            options.min_duration_s = value;
        }
        if let Some(value) = self.noise {
            options.noise = Some([value; 3]);
        }
        if let Some(value) = self.settle {
            options.trim_s = value;
        }
        if let Some(value) = self.band {
            options.band_k = value;
        }
        options
    }

    fn assign_options(&self) -> AssignOptions {
        let mut options = AssignOptions::default();
        if let Some(value) = self.max_error {
            options.max_error_g = value;
        }
        if let Some(value) = self.max_tilt {
            options.max_tilt_deg = value;
        }
        options
    }
}

/// The plateaus of a data file, and text describing how they were found.
#[derive(Debug)]
pub struct Plateaus {
    pub plateaus: Vec<Plateau>,
    /// What was read and chosen (columns, assignment report...).
    pub report: String,
    /// For raw logs: the channels' envelope with the plateaus marked, for the HTML report.
    pub envelope: Option<EnvelopeTrace>,
    /// Doubts about the data that do not stop the run (shown on stderr and in the report).
    pub warnings: Vec<String>,
}

impl Plateaus {
    /// The report without the per-step and per-plateau lines, except missing steps.
    pub fn summary(&self) -> String {
        let mut text = String::new();
        let mut left_out = 0;
        for line in self.report.lines() {
            let detail = line.starts_with("  position")
                || line.starts_with("  unused")
                || line.starts_with("  rejected");
            if line.starts_with("warning: ") {
                // Printed by [`Plateaus::warn`], also under --json.
                continue;
            }
            if detail && !line.contains("MISSING") {
                left_out += 1;
            } else {
                text.push_str(line);
                text.push('\n');
            }
        }
        if left_out > 0 {
            text.push_str("(`accelcal detect` prints the full assignment report)\n");
        }
        text
    }

    /// Prints the warnings on stderr unless quiet.
    pub fn warn(&self, quiet: bool) {
        for warning in &self.warnings {
            crate::output::note(quiet, &format!("accelcal: warning: {warning}"));
        }
    }
}

/// Reads any data file into plateaus for `plan`.
pub fn plateaus_of(
    path: &Path,
    plan: &Plan,
    read: &ReadArgs,
    label: Option<&str>,
    detect: &DetectArgs,
    quiet: bool,
) -> CliResult<Plateaus> {
    match sniff_kind(path, label)? {
        DataKind::PlateauTable => {
            let plateaus = read_plateau_table(path, plan)?;
            let report = format!(
                "{}: {}, {} plateaus\n",
                path.display(),
                DataKind::PlateauTable.describe(),
                plateaus.len()
            );
            Ok(Plateaus { plateaus, report, envelope: None, warnings: Vec::new() })
        }
        DataKind::Labelled => labelled(path, plan, read, label.unwrap_or_default(), quiet),
        DataKind::Raw => {
            let found = detect_and_assign(path, plan, read, detect, quiet)?;
            if found.plateaus.is_empty() {
                // Say why in the error: with --json or --quiet the report is not shown.
                let first = found.report.lines().map(str::trim).find(|line| line.starts_with("unused"));
                return Err(Failure::input(format!(
                    "{}: no plateau matches a step of plan {}{}; `accelcal detect` prints the full report",
                    path.display(),
                    plan.name,
                    first.map(|line| format!(" (first {line})")).unwrap_or_default()
                )));
            }
            Ok(found)
        }
    }
}

pub fn read_plateau_table(path: &Path, plan: &Plan) -> CliResult<Vec<Plateau>> {
    let text = read_text(path)?;
    read_plateau_csv(text.as_bytes(), plan).in_file(path)
}

fn labelled(path: &Path, plan: &Plan, read: &ReadArgs, label: &str, quiet: bool) -> CliResult<Plateaus> {
    let mut averager = LabelAverager::new();
    let header =
        stream_raw(path, read.options(Some(label))?, quiet, |block| averager.push(block).in_file(path))?;
    let averaged = averager.finish(plan, &header.labels).in_file(path)?;
    let mut report = format!("{}: {}\n{}", path.display(), DataKind::Labelled.describe(), header.describe());
    let _ = writeln!(report, "{} plateaus from {} labels", averaged.plateaus.len(), header.labels.len());
    for note in &averaged.notes {
        let _ = writeln!(report, "note: {note}");
    }
    Ok(Plateaus { plateaus: averaged.plateaus, report, envelope: None, warnings: Vec::new() })
}

/// A raw log: detection and assignment in one streaming pass.
pub fn detect_and_assign(
    path: &Path,
    plan: &Plan,
    read: &ReadArgs,
    detect: &DetectArgs,
    quiet: bool,
) -> CliResult<Plateaus> {
    detect.validate()?;
    let options = detect.detect_options(read.rate);
    let mut detector =
        Detector::new(options).map_err(|error| with_flags(error, &DETECT_FLAGS, "detection: "))?;
    let header = stream_raw(path, read.options(None)?, quiet, |block| detector.push(block).in_file(path))?;
    let detection = detector.finish().in_file(path)?;
    let assignment =
        assign(plan, &detection.plateaus, &detect.assign_options()).map_err(|error| match error {
            accelcal::Error::InvalidParameter { .. } => with_flags(error, &DETECT_FLAGS, ""),
            other => Failure::in_file(path, other),
        })?;
    let mut report = format!("{}: {}\n{}", path.display(), DataKind::Raw.describe(), header.describe());
    let noise = detection.noise;
    let _ = writeln!(
        report,
        "{} samples{}; noise {} {:.3e}, {:.3e}, {:.3e}",
        detection.samples,
        detection.rate_hz.map(|r| format!(" at {} Hz", trimmed(r, 3))).unwrap_or_default(),
        if detection.noise_estimated { "estimated" } else { "given" },
        noise[0],
        noise[1],
        noise[2]
    );
    let _ = writeln!(
        report,
        "{} plateaus detected, {} rejected by the detector",
        detection.plateaus.len(),
        detection.rejected.len()
    );
    for rejected in &detection.rejected {
        let _ = writeln!(
            report,
            "  rejected samples {}..{}: {}",
            rejected.plateau.start, rejected.plateau.end, rejected.reason
        );
    }
    report.push_str(&assignment.report());
    let mut warnings = Vec::new();
    if let Rig::GravityField { .. } = plan.rig {
        warnings.extend(accelerated_plateaus(&assignment, &plan.name));
    }
    for warning in &warnings {
        let _ = writeln!(report, "warning: {warning}");
    }
    let envelope = envelope_trace(&detection, &assignment, &plan.positions);
    Ok(Plateaus { plateaus: assignment.plateaus(), report, envelope: Some(envelope), warnings })
}

/// Share of the detected plateaus that may read far from 1 g before a gravity-field plan is doubted.
const ACCELERATED_SHARE: f64 = 0.25;

/// Readings this far (g) from 1 g, under the assignment's rough model, are not static positions.
const STATIC_TOLERANCE_G: f64 = 0.15;

/// A gravity-field plan expects every steady plateau to read about 1 g (the sensor at rest, in any
/// attitude). Many steady plateaus far from 1 g mean the sensor was accelerated, as on a centrifuge:
/// the 1 g scale the assignment inferred, and so the fit, are then likely wrong.
fn accelerated_plateaus(assignment: &Assignment, plan_name: &str) -> Option<String> {
    let lengths: Vec<f64> = assignment
        .detected
        .iter()
        .filter_map(|p| assignment.rough_model.compensate(p.mean).ok())
        .map(|a| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt())
        .filter(|length| length.is_finite())
        .collect();
    let far: Vec<f64> = lengths.iter().copied().filter(|l| (l - 1.0).abs() > STATIC_TOLERANCE_G).collect();
    if far.len() < 3 || (far.len() as f64) < ACCELERATED_SHARE * lengths.len() as f64 {
        return None;
    }
    let low = far.iter().copied().fold(f64::INFINITY, f64::min);
    let high = far.iter().copied().fold(0.0, f64::max);
    Some(format!(
        "{} of {} steady plateaus read far from 1 g ({:.2} g to {:.2} g on the assignment's rough scale): \
         a sensor at rest reads 1 g, so this log looks accelerated (a centrifuge run?), and plan {plan_name} \
         expects static positions only; the fitted scale factors are likely wrong; check --plan",
        far.len(),
        lengths.len(),
        low,
        high
    ))
}

/// The detector's envelope as a plot trace, in seconds when the log has times, with each detected
/// plateau marked (grey when no step took it).
fn envelope_trace(detection: &Detection, assignment: &Assignment, positions: &[Position]) -> EnvelopeTrace {
    let buckets = detection.envelope.buckets();
    let timed = !buckets.is_empty() && buckets.iter().all(|b| b.start_time_s.is_some());
    let x =
        buckets.iter().map(|b| if timed { b.start_time_s.unwrap_or(0.0) } else { b.start as f64 }).collect();
    let channel =
        |c: usize, max: bool| buckets.iter().map(|b| if max { b.max[c] } else { b.min[c] }).collect();
    let along = |p: &DetectedPlateau| -> (f64, f64) {
        match (timed, p.start_time_s, p.end_time_s) {
            (true, Some(start), Some(end)) => (start, end),
            _ => (p.start as f64, p.end as f64),
        }
    };
    let mut marks = Vec::new();
    for step in &assignment.steps {
        if let Some(plateau) = step.plateau.and_then(|i| assignment.detected.get(i)) {
            let (start, end) = along(plateau);
            let label = positions.get(step.position).map_or(step.label.as_str(), |p| p.label.as_str());
            marks.push(PlateauMark {
                start,
                end,
                label: format!("{label} · {} g", trimmed(step.set_g, 3)),
                assigned: true,
            });
        }
    }
    for unused in &assignment.unused {
        if let Some(plateau) = assignment.detected.get(unused.index) {
            let (start, end) = along(plateau);
            marks.push(PlateauMark { start, end, label: String::new(), assigned: false });
        }
    }
    EnvelopeTrace {
        x,
        min: [channel(0, false), channel(1, false), channel(2, false)],
        max: [channel(0, true), channel(1, true), channel(2, true)],
        x_label: if timed { "time (s)".to_string() } else { "sample".to_string() },
        output_unit: String::new(),
        marks,
    }
}

/// The plateau table CSV of `plateaus`.
pub fn plateau_table_text(plan: &Plan, plateaus: &[Plateau]) -> CliResult<String> {
    Ok(write_plateau_csv(plan, plateaus))
}

/// `value` with at most `decimals` decimals, trailing zeros dropped.
fn trimmed(value: f64, decimals: usize) -> String {
    if value.is_finite() && value.abs() >= 1e6 {
        return crate::checks::number(value);
    }
    let text = format!("{value:.decimals$}");
    if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_string() } else { text }
}
