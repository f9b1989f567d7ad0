//! The workflow from a raw or labelled log to a calibration, owned by the core so that every front
//! end (the CLI, the page's worker, the benches, the fuzz targets) runs the same steps and says the
//! same things.
//!
//! A [`Session`] takes the log's bytes chunk by chunk ([`Session::push`]) and, at
//! [`Session::finish`], gives a [`SessionResult`]: the reader's header, the detection and assignment
//! (or the per-label averages), the plateau table, and structured [`Finding`]s. A finding of
//! [`Severity::Error`] is a refusal: the log does not fit its plan, and [`SessionResult::refusal`]
//! says what was found and what to try. [`calibrate`] then runs the solver on the plateaus, unless
//! the session refused.
//!
//! When the log carries the rig's measured rate (a column named like `rpm` or `omega`, or one given
//! in [`ReadOptions::angular_rate`]), each centrifuge plateau takes its own mean rate, and its inputs
//! follow from it ([`Plan::plateau_inputs`]); the set point only names the step.
//!
//! Front ends that read on one thread and detect on another split the session
//! ([`Session::into_parts`]) and feed the [`Analysis`] the reader's blocks themselves.
//!
//! # Checks that the log fits its plan
//!
//! - **Scale of the plateaus.** Each detected plateau's mean, with each channel centred on the
//!   midpoint of its extremes and divided by its half-range, is a rough acceleration in units of the
//!   largest input. Static positions in the gravity field all read about the same length (within
//!   √3, whatever the orientations); a centrifuge campaign's rests read about 1/30 of its fastest
//!   steps. A centrifuge plan that meets only plateaus of one length, or a gravity plan that meets
//!   lengths spread by more than 2.5, is refused. A centrifuge run that turned one axis only has one
//!   wide channel and two narrow ones; its lengths may spread little, so a centrifuge plan also asks
//!   for channel ranges within a factor of 4 before it calls a log static.
//! - **Redundancy.** With steps missing, the plateaus that remain must still determine every
//!   parameter with redundancy: the per-channel design of the linear model is full rank, has spare
//!   degrees of freedom, and no plateau has leverage 1 (alone deciding a parameter). Otherwise the log
//!   is refused (with `allow_partial`, the fit runs on what is there and the gap is a warning).
//! - **Orientations.** On a gravity plan, plateaus more than the tilt limit from every orientation of
//!   the plan, when they are a quarter of the plateaus or more, mean a session in other orientations.
//!
//! # No plan
//!
//! A session made with [`Session::recognising`] chooses its plan at the end from what it found
//! ([`crate::recognise`]), then assigns and checks as if that plan had been given; the choice and its
//! reason are in [`SessionResult::plan_choice`] and the report.

use crate::plan::{Plan, Rig};
use crate::plateau::Plateau;
use crate::raw::SampleBlock;
use crate::raw::assign::{AssignOptions, Assignment, assign};
use crate::raw::detect::{DetectOptions, Detection, Detector};
use crate::raw::labelled::LabelAverager;
use crate::raw::preview::Preview;
use crate::raw::reader::{RawReader, ReadOptions, ReaderHeader};
use crate::recognise::{Candidates, PlanChoice, recognise, recognise_labels};
use crate::solve::{Solution, SolveOptions};
use crate::{Error, Result};
use nalgebra::DMatrix;
use std::fmt::Write;

/// How bad a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// For the record.
    Note,
    /// The result stands, but the user should know.
    Warning,
    /// The log does not fit its plan: no calibration is made.
    Error,
}

impl Severity {
    pub const ALL: [Severity; 3] = [Severity::Note, Severity::Warning, Severity::Error];

    pub fn parse(text: &str) -> Option<Severity> {
        Severity::ALL.into_iter().find(|s| s.name() == text)
    }

    pub fn name(self) -> &'static str {
        match self {
            Severity::Note => "note",
            Severity::Warning => "warning",
            Severity::Error => "error",
        }
    }
}

/// What a finding is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FindingKind {
    /// A centrifuge plan met only plateaus of one length (static positions).
    GravitySessionOnCentrifugePlan,
    /// A gravity-field plan met plateaus of very different lengths (an accelerated log).
    AcceleratedLogOnGravityPlan,
    /// Plateaus far from every orientation of a gravity plan.
    OffPlanOrientations,
    /// Steps of the plan without a plateau.
    MissingSteps,
    /// No plateau matches a step of the plan.
    NoPlateaus,
    /// A detected steady segment that the detector left out.
    RejectedSegment,
    /// A channel that never moves: saturated or disconnected.
    FlatChannel,
}

impl FindingKind {
    pub const ALL: [FindingKind; 7] = [
        FindingKind::GravitySessionOnCentrifugePlan,
        FindingKind::AcceleratedLogOnGravityPlan,
        FindingKind::OffPlanOrientations,
        FindingKind::MissingSteps,
        FindingKind::NoPlateaus,
        FindingKind::RejectedSegment,
        FindingKind::FlatChannel,
    ];

    pub fn parse(text: &str) -> Option<FindingKind> {
        FindingKind::ALL.into_iter().find(|k| k.name() == text)
    }

    /// A stable machine name for files and the page.
    pub fn name(self) -> &'static str {
        match self {
            FindingKind::GravitySessionOnCentrifugePlan => "gravity-session-on-centrifuge-plan",
            FindingKind::AcceleratedLogOnGravityPlan => "accelerated-log-on-gravity-plan",
            FindingKind::OffPlanOrientations => "off-plan-orientations",
            FindingKind::MissingSteps => "missing-steps",
            FindingKind::NoPlateaus => "no-plateaus",
            FindingKind::RejectedSegment => "rejected-segment",
            FindingKind::FlatChannel => "flat-channel",
        }
    }
}

/// Something the session found about the log, with the plateaus (indices into the detected
/// plateaus) it concerns.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    pub kind: FindingKind,
    pub severity: Severity,
    pub message: String,
    pub plateaus: Vec<usize>,
}

/// Everything a session needs besides the bytes.
#[derive(Debug, Clone, Default)]
pub struct SessionOptions {
    pub read: ReadOptions,
    pub detect: DetectOptions,
    pub assign: AssignOptions,
    /// Calibrate on the plateaus that are there when steps are missing, with a warning.
    pub allow_partial: bool,
    /// Each plateau mean's type A as s/√n even where batch means show correlated noise (for
    /// comparison: s/√n understates the uncertainty of a filtered logger's means).
    pub white_noise_type_a: bool,
}

/// How to read a log as a user gives it (the CLI's flags, the page's reading panel, Python's
/// keywords): column names or 1-based indexes as text, blank meaning unset. Mapped to the reader's
/// options once, by [`ReadSettings::read_options`].
///
/// A user's settings are words, not results: this and [`DetectionSettings`] are the two core types
/// with serde derives, in the page's camelCase, so that the wasm boundary takes them as they are.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase", default, deny_unknown_fields)]
pub struct ReadSettings {
    /// The three channel columns, "A,B,C".
    pub columns: Option<String>,
    /// The sample rate (Hz) of a log without a time column; it overrides `time`.
    pub rate_hz: Option<f64>,
    /// comma, tab, semicolon or whitespace.
    pub delimiter: Option<String>,
    pub label: Option<String>,
    pub time: Option<String>,
    /// The measured rate (rpm when its name says so, else rad/s).
    pub rate_column: Option<String>,
    pub temperature_column: Option<String>,
}

impl ReadSettings {
    /// The reader's options, checked ([`ReadOptions::validate`]); errors name `columns`,
    /// `delimiter` or `rate`.
    pub fn read_options(&self) -> Result<ReadOptions> {
        use crate::raw::reader::{ColumnRef, Delimiter, RateSource, TemperatureSource, TimeSource};
        let given = |text: &Option<String>| text.clone().filter(|t| !t.trim().is_empty());
        let mut read = ReadOptions::default();
        if let Some(columns) = given(&self.columns) {
            read.columns = ColumnRef::parse_list(&columns)?;
        }
        if let Some(text) = given(&self.delimiter) {
            read.delimiter = Some(Delimiter::parse(&text).ok_or_else(|| {
                Error::invalid("delimiter", format!("\"{text}\" is not comma, tab, semicolon or whitespace"))
            })?);
        }
        match (self.rate_hz, given(&self.time)) {
            (Some(rate), _) => read.time = TimeSource::Rate(rate),
            (None, Some(column)) => read.time = TimeSource::Column(ColumnRef::parse(&column)),
            (None, None) => {}
        }
        read.label = given(&self.label).map(|label| ColumnRef::parse(&label));
        if let Some(column) = given(&self.rate_column) {
            read.angular_rate = RateSource::Column(ColumnRef::parse(&column));
        }
        if let Some(column) = given(&self.temperature_column) {
            read.temperature = TemperatureSource::Column(ColumnRef::parse(&column));
        }
        read.validate()?;
        Ok(read)
    }
}

/// The detection and assignment settings a user can give (the CLI's flags, the page's detection
/// panel, Python's keywords): each unset value keeps the core's default.
/// The page sends it as it is (camelCase; `band` for `band_k`, as the CLI's `--band`).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase", default, deny_unknown_fields)]
pub struct DetectionSettings {
    /// Shortest plateau kept, after trimming (s).
    pub min_duration_s: Option<f64>,
    /// The same noise standard deviation on every channel, instead of the estimate from the data.
    pub noise: Option<f64>,
    /// Time cut from both ends of each plateau (s).
    pub settle_s: Option<f64>,
    /// Samples must stay within this many σ of the plateau mean.
    #[serde(rename = "band")]
    pub band_k: Option<f64>,
    /// Largest difference (g) between a plateau and the step it is assigned to.
    pub max_error_g: Option<f64>,
    /// Gravity plans: largest tilt (degrees) of a plateau from its axis.
    pub max_tilt_deg: Option<f64>,
    /// Calibrate on the plateaus found even when missing steps leave a parameter without redundancy.
    pub allow_partial: bool,
    /// See [`SessionOptions::white_noise_type_a`].
    pub white_noise_type_a: bool,
}

impl DetectionSettings {
    /// The detector's options, with the log's sample rate when one was given.
    pub fn detect_options(&self, rate_hz: Option<f64>) -> DetectOptions {
        let defaults = DetectOptions::default();
        DetectOptions {
            rate_hz,
            min_duration_s: self.min_duration_s.unwrap_or(defaults.min_duration_s),
            noise: self.noise.map(|n| [n; 3]),
            trim_s: self.settle_s.unwrap_or(defaults.trim_s),
            band_k: self.band_k.unwrap_or(defaults.band_k),
            ..defaults
        }
    }

    /// The assignment's options.
    pub fn assign_options(&self) -> AssignOptions {
        let defaults = AssignOptions::default();
        AssignOptions {
            max_error_g: self.max_error_g.unwrap_or(defaults.max_error_g),
            max_tilt_deg: self.max_tilt_deg.unwrap_or(defaults.max_tilt_deg),
            ..defaults
        }
    }

    /// A session's options: how to read the log (a given sample rate also times the detector), and
    /// these settings.
    pub fn session_options(&self, read: ReadOptions) -> SessionOptions {
        let rate_hz = match read.time {
            crate::raw::reader::TimeSource::Rate(rate) => Some(rate),
            _ => None,
        };
        SessionOptions {
            detect: self.detect_options(rate_hz),
            assign: self.assign_options(),
            allow_partial: self.allow_partial,
            white_noise_type_a: self.white_noise_type_a,
            read,
        }
    }
}

/// What consumes the samples: plateau detection, or per-label averages.
#[derive(Debug)]
enum Sink {
    Detect(Box<Detector>),
    Labelled(LabelAverager),
}

/// The sample-consuming half of a session.
#[derive(Debug)]
pub struct Analysis {
    plan: Plan,
    /// The plans to choose from, when the plan is recognised at the end.
    candidates: Option<Candidates>,
    sink: Sink,
    assign: AssignOptions,
    allow_partial: bool,
    white_noise_type_a: bool,
    samples: u64,
    rate: RateSums,
    /// The sensor's temperature, summed in the same runs.
    temperature: RateSums,
    preview: Preview,
}

/// Samples per run of [`RateSums`].
const RATE_RUN: u64 = 64;

/// Sums of the measured rate (or the temperature) over fixed runs of [`RATE_RUN`] samples, aligned to
/// the sample index (so chunking changes nothing), for each plateau's mean in bounded memory (8 bytes
/// per run).
#[derive(Debug, Default)]
struct RateSums {
    sums: Vec<f64>,
    current: f64,
    /// Some sample carried a rate.
    seen: bool,
}

impl RateSums {
    /// Adds a block's `values` (one per sample, else nothing); `magnitude` sums their absolute values.
    fn push(&mut self, block: &SampleBlock, values: &[f64], magnitude: bool) {
        if values.len() != block.len() {
            return;
        }
        self.seen = true;
        for (i, value) in values.iter().enumerate() {
            self.current += if magnitude { value.abs() } else { *value };
            if (block.first_sample + i as u64 + 1).is_multiple_of(RATE_RUN) {
                self.sums.push(self.current);
                self.current = 0.0;
            }
        }
    }

    /// The mean rate over the whole runs inside samples `start..end` (at most a run short of the span
    /// at each end: the rate is steady on a plateau); `None` when no whole run fits or no rate was read.
    fn mean(&self, start: u64, end: u64) -> Option<f64> {
        if !self.seen {
            return None;
        }
        let first = start.div_ceil(RATE_RUN) as usize;
        let last = (end / RATE_RUN) as usize;
        if last <= first || last > self.sums.len() {
            return None;
        }
        let total: f64 = self.sums[first..last].iter().sum();
        let mean = total / ((last - first) as u64 * RATE_RUN) as f64;
        mean.is_finite().then_some(mean)
    }
}

/// A streaming session over one log.
#[derive(Debug)]
pub struct Session {
    reader: RawReader,
    analysis: Analysis,
}

impl Session {
    /// Checks the plan and every option once; a value out of its domain is an error naming it.
    pub fn new(plan: Plan, options: SessionOptions) -> Result<Session> {
        plan.validate()?;
        options.read.validate()?;
        options.assign.validate()?;
        options.detect.validate()?;
        let sink = if options.read.label.is_some() {
            Sink::Labelled(LabelAverager::new())
        } else {
            Sink::Detect(Box::new(Detector::new(options.detect.clone())?))
        };
        Ok(Session {
            reader: RawReader::new(options.read),
            analysis: Analysis {
                plan,
                candidates: None,
                sink,
                assign: options.assign,
                allow_partial: options.allow_partial,
                white_noise_type_a: options.white_noise_type_a,
                samples: 0,
                rate: RateSums::default(),
                temperature: RateSums::default(),
                preview: Preview::new(),
            },
        })
    }

    /// A session without a plan: it is recognised from the plateaus (or the labels) at the end,
    /// among `candidates`.
    pub fn recognising(candidates: Candidates, options: SessionOptions) -> Result<Session> {
        candidates.validate()?;
        let mut session = Session::new(candidates.centrifuge.clone(), options)?;
        session.analysis.candidates = Some(candidates);
        Ok(session)
    }

    /// Feeds the next bytes of the log.
    pub fn push(&mut self, bytes: &[u8]) -> Result<()> {
        let block = self.reader.push(bytes)?;
        self.analysis.push_block(&block)
    }

    /// Samples read so far.
    pub fn samples(&self) -> u64 {
        self.analysis.samples
    }

    /// The reader's header, once the first data line has been read.
    pub fn header(&self) -> Option<&ReaderHeader> {
        self.reader.header()
    }

    /// Ends the log.
    pub fn finish(mut self) -> Result<SessionResult> {
        let block = self.reader.finish()?;
        self.analysis.push_block(&block)?;
        let header = self.reader.header().cloned();
        self.analysis.finish(header)
    }

    /// The reader and the analysis, for a front end that reads on its own thread.
    pub fn into_parts(self) -> (RawReader, Analysis) {
        (self.reader, self.analysis)
    }
}

impl Analysis {
    /// Takes one block of samples from the reader.
    pub fn push_block(&mut self, block: &SampleBlock) -> Result<()> {
        if block.is_empty() {
            return Ok(());
        }
        self.samples += block.len() as u64;
        // The direction of turning does not matter: the inputs go with ω².
        self.rate.push(block, &block.omega_rad_s, true);
        self.temperature.push(block, &block.temperature_c, false);
        self.preview.push(block);
        match &mut self.sink {
            Sink::Detect(detector) => detector.push(block),
            Sink::Labelled(averager) => averager.push(block),
        }
    }

    /// Samples taken so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Detection and assignment (or the label averages) and the checks; `header` is the reader's.
    pub fn finish(self, header: Option<ReaderHeader>) -> Result<SessionResult> {
        let white_noise_type_a = self.white_noise_type_a;
        let mut result = self.finish_sink(header)?;
        if white_noise_type_a {
            let mut set_aside = 0;
            for plateau in &mut result.plateaus {
                set_aside += usize::from(plateau.mean_variance.take().is_some());
            }
            result.white_noise_set_aside = Some(set_aside);
        }
        Ok(result)
    }

    fn finish_sink(self, header: Option<ReaderHeader>) -> Result<SessionResult> {
        let mut plan = self.plan;
        let mut plan_choice = None;
        match self.sink {
            Sink::Labelled(averager) => {
                let names = header.as_ref().map(|h| h.labels.clone()).unwrap_or_default();
                if let Some(candidates) = &self.candidates {
                    let choice = recognise_labels(&names, candidates)?;
                    plan = choice.plan.clone();
                    plan_choice = Some(choice);
                }
                let averaged = averager.finish(&plan, &names)?;
                Ok(SessionResult {
                    plan,
                    header,
                    samples: self.samples,
                    detection: None,
                    assignment: None,
                    plateaus: averaged.plateaus,
                    notes: averaged.notes,
                    findings: Vec::new(),
                    plan_choice,
                    preview: self.preview,
                    white_noise_set_aside: None,
                })
            }
            Sink::Detect(detector) => {
                let detection = detector.finish()?;
                if let Some(candidates) = &self.candidates {
                    let choice = recognise(&detection.plateaus, candidates, &self.assign)?;
                    plan = choice.plan.clone();
                    plan_choice = Some(choice);
                }
                let assignment = assign(&plan, &detection.plateaus, &self.assign)?;
                let mut plateaus = assignment.plateaus();
                if matches!(plan.rig, Rig::Centrifuge(_)) {
                    for plateau in &mut plateaus {
                        plateau.omega_rad_s =
                            plateau.span.and_then(|span| self.rate.mean(span.start, span.end));
                    }
                }
                for plateau in &mut plateaus {
                    plateau.temperature_c =
                        plateau.span.and_then(|span| self.temperature.mean(span.start, span.end));
                }
                let mut findings = Vec::new();
                for (index, rejected) in detection.rejected.iter().enumerate() {
                    findings.push(Finding {
                        kind: FindingKind::RejectedSegment,
                        severity: Severity::Note,
                        message: format!(
                            "the steady segment at samples {}..{} was left out: {}",
                            rejected.plateau.start, rejected.plateau.end, rejected.reason
                        ),
                        plateaus: vec![index],
                    });
                }
                findings.extend(check_plan_fit(&plan, &assignment, &plateaus, self.allow_partial));
                Ok(SessionResult {
                    plan,
                    header,
                    samples: self.samples,
                    detection: Some(detection),
                    assignment: Some(assignment),
                    plateaus,
                    notes: Vec::new(),
                    findings,
                    plan_choice,
                    preview: self.preview,
                    white_noise_set_aside: None,
                })
            }
        }
    }
}

/// What a session found in one log.
#[derive(Debug, Clone)]
pub struct SessionResult {
    pub plan: Plan,
    /// Evenly spaced samples of the whole log, for the raw-versus-compensated plot.
    pub preview: Preview,
    pub header: Option<ReaderHeader>,
    pub samples: u64,
    /// Raw logs: the detector's result.
    pub detection: Option<Detection>,
    /// Raw logs: which plateau went to which step.
    pub assignment: Option<Assignment>,
    /// The plateau table for the solvers.
    pub plateaus: Vec<Plateau>,
    /// Labelled logs: notes of the averaging.
    pub notes: Vec<String>,
    pub findings: Vec<Finding>,
    /// The plan recognised and why, for a session made without one.
    pub plan_choice: Option<PlanChoice>,
    /// With [`SessionOptions::white_noise_type_a`]: on how many plateaus batch means had found
    /// correlated noise and were set aside for s/√n.
    pub white_noise_set_aside: Option<usize>,
}

impl SessionResult {
    /// The log's output unit guessed from its channel columns, its preview and its plateaus.
    pub fn unit_guess(&self) -> crate::raw::unit::UnitGuess {
        let names = self.header.as_ref().map(|h| h.channel_names()).unwrap_or_default();
        let samples = Some(&self.preview.channels).filter(|c| !c[0].is_empty());
        crate::raw::unit::guess_unit(&names, samples, &self.plateaus)
    }

    /// The first finding of [`Severity::Error`], as the error a front end reports.
    pub fn refusal(&self) -> Option<Error> {
        self.findings.iter().find(|f| f.severity == Severity::Error).map(|f| Error::data(f.message.clone()))
    }

    /// The messages of the findings of [`Severity::Warning`].
    pub fn warnings(&self) -> Vec<String> {
        self.findings.iter().filter(|f| f.severity == Severity::Warning).map(|f| f.message.clone()).collect()
    }

    /// The full report: what was read, detected and assigned, and every finding.
    pub fn report(&self) -> String {
        let mut text = String::new();
        if let Some(header) = &self.header {
            text.push_str(&header.describe());
        }
        if let Some(choice) = &self.plan_choice {
            let _ = writeln!(text, "plan {} recognised: {}", choice.plan.name, choice.reason);
        }
        if let Some(detection) = &self.detection {
            let noise = detection.noise;
            let _ = writeln!(
                text,
                "{} samples{}; noise {} {:.3e}, {:.3e}, {:.3e}",
                detection.samples,
                detection.rate_hz.map(|r| format!(" at {} Hz", trimmed(r, 3))).unwrap_or_default(),
                if detection.noise_estimated { "estimated" } else { "given" },
                noise[0],
                noise[1],
                noise[2]
            );
            let correlated: Vec<String> = (0..3)
                .filter(|&c| detection.floor_basis[c] == crate::raw::detect::FloorBasis::WindowMeans)
                .map(|c| format!("{} {:.3e}", crate::AXIS_NAMES[c], detection.mean_noise[c]))
                .collect();
            let _ = if correlated.is_empty() {
                writeln!(text, "noise floor from sample differences (white noise)")
            } else {
                writeln!(
                    text,
                    "noise floor from window means (correlated noise) on {}",
                    correlated.join(", ")
                )
            };
            let _ = writeln!(
                text,
                "{} plateaus detected, {} rejected by the detector",
                detection.plateaus.len(),
                detection.rejected.len()
            );
            for rejected in &detection.rejected {
                let _ = writeln!(
                    text,
                    "  rejected samples {}..{}: {}",
                    rejected.plateau.start, rejected.plateau.end, rejected.reason
                );
            }
        }
        // Which estimator gave each plateau mean's type A (see `Plateau::mean_variance`).
        let batch = self.plateaus.iter().filter(|p| p.mean_variance.is_some()).count();
        let type_a = match self.white_noise_set_aside {
            Some(set_aside) => format!(
                "type A of the plateau means: s/sqrt(n) on all {} plateaus, as asked (white noise); batch means \
                 had found correlated noise on {set_aside}\n",
                self.plateaus.len()
            ),
            None => format!(
                "type A of the plateau means: batch means (correlated noise) on {batch} of {} plateaus, s/sqrt(n) \
                 on the rest\n",
                self.plateaus.len()
            ),
        };
        if let Some(assignment) = &self.assignment {
            text.push_str(&assignment.report());
            text.push_str(&type_a);
        } else {
            let _ = writeln!(text, "{} plateaus from {} samples", self.plateaus.len(), self.samples);
            text.push_str(&type_a);
            for note in &self.notes {
                let _ = writeln!(text, "note: {note}");
            }
        }
        for finding in self.findings.iter().filter(|f| f.severity > Severity::Note) {
            let _ = writeln!(text, "{}: {}", finding.severity.name(), finding.message);
        }
        text
    }

    /// The report without the per-step and per-plateau lines, except missing steps.
    pub fn summary(&self) -> String {
        let mut text = String::new();
        let mut left_out = 0;
        for line in self.report().lines() {
            if line.starts_with("warning: ") || line.starts_with("error: ") {
                continue;
            }
            let detail = line.starts_with("  position")
                || line.starts_with("  unused")
                || line.starts_with("  rejected");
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
}

/// Calibrates the session's plateaus, unless the session refused the log. The solution's warnings
/// begin with the session's.
pub fn calibrate(result: &SessionResult, options: &SolveOptions) -> Result<Solution> {
    if let Some(refusal) = result.refusal() {
        return Err(refusal);
    }
    let mut solution = crate::solve::calibrate(&result.plan, &result.plateaus, options)?;
    let mut warnings = result.warnings();
    warnings.append(&mut solution.warnings);
    solution.set_warnings(warnings);
    Ok(solution)
}

/// A gravity plan doubts a log whose plateau lengths spread by more than this factor.
const ACCELERATED_SPREAD: f64 = 2.5;
/// A centrifuge plan doubts a log whose plateau lengths spread by less than this factor.
const STATIC_SPREAD: f64 = 2.0;
/// Channel ranges further apart than this factor mean that one axis was accelerated.
const RANGE_SPREAD: f64 = 4.0;
/// Share of off-orientation plateaus that makes a gravity plan doubt a log.
pub const OFF_ORIENTATION_SHARE: f64 = 0.25;
/// Leverage this close to 1 means a plateau alone decides a parameter.
const FULL_LEVERAGE: f64 = 1.0 - 1e-6;

/// How the detected plateau means spread (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Longest over shortest rough length of the plateau means.
    pub lengths: f64,
    /// Widest over narrowest channel range of the plateau means.
    pub ranges: f64,
}

impl Spread {
    /// Every plateau reads about the same magnitude, on channels of like ranges: static positions.
    pub fn looks_static(self) -> bool {
        self.lengths < STATIC_SPREAD && self.ranges < RANGE_SPREAD
    }

    /// Magnitudes far apart: an accelerated log. (Channel ranges alone say nothing here: a gravity
    /// session in which one axis is never vertical has one narrow channel.)
    pub fn looks_accelerated(self) -> bool {
        self.lengths > ACCELERATED_SPREAD
    }
}

/// The spread of the detected plateau means; `None` with fewer than three or a channel that never
/// moves.
pub fn plateau_spread(assignment: &Assignment) -> Option<Spread> {
    let means: Vec<[f64; 3]> = assignment.detected.iter().map(|p| p.mean).collect();
    if means.len() < 3 {
        return None;
    }
    let mut low = [f64::INFINITY; 3];
    let mut high = [f64::NEG_INFINITY; 3];
    for m in &means {
        for c in 0..3 {
            low[c] = low[c].min(m[c]);
            high[c] = high[c].max(m[c]);
        }
    }
    let half: [f64; 3] = std::array::from_fn(|c| (high[c] - low[c]) / 2.0);
    if half.iter().any(|h| !(h.is_finite() && *h > 0.0)) {
        return None;
    }
    let lengths: Vec<f64> = means
        .iter()
        .map(|m| (0..3).map(|c| ((m[c] - (high[c] + low[c]) / 2.0) / half[c]).powi(2)).sum::<f64>().sqrt())
        .collect();
    let shortest = lengths.iter().copied().fold(f64::INFINITY, f64::min);
    let longest = lengths.iter().copied().fold(0.0, f64::max);
    let widest = half.iter().copied().fold(0.0, f64::max);
    let narrowest = half.iter().copied().fold(f64::INFINITY, f64::min);
    let spread = Spread { lengths: longest / shortest.max(1e-12), ranges: widest / narrowest };
    (spread.lengths.is_finite() && spread.ranges.is_finite()).then_some(spread)
}

/// The checks of the module documentation.
fn check_plan_fit(
    plan: &Plan,
    assignment: &Assignment,
    plateaus: &[Plateau],
    allow_partial: bool,
) -> Vec<Finding> {
    let mut findings = Vec::new();
    let total = assignment.steps.len();
    let missing: Vec<String> =
        assignment.missing().map(|s| format!("{} at {} g", s.label, trimmed(s.set_g, 3))).collect();
    let found = total - missing.len();
    let detected = assignment.detected.len();
    let spread = plateau_spread(assignment);
    let centrifuge = matches!(plan.rig, Rig::Centrifuge(_));
    if let Some(finding) = flat_channel(assignment) {
        findings.push(finding);
        return findings;
    }
    let tilted: Vec<usize> = if centrifuge {
        Vec::new()
    } else {
        assignment.unused.iter().filter(|u| u.reason.starts_with("tilted")).map(|u| u.index).collect()
    };
    let mostly_tilted = !tilted.is_empty() && tilted.len() as f64 >= OFF_ORIENTATION_SHARE * detected as f64;
    if plateaus.is_empty() && mostly_tilted {
        findings.push(Finding {
            kind: FindingKind::OffPlanOrientations,
            severity: Severity::Error,
            message: format!(
                "no plateau matches a step of plan {}: {} of the {detected} plateaus are more than the tilt limit \
                 from every orientation of the plan; this looks like a session in other orientations \
                 (hand-held?); try --plan free",
                plan.name,
                tilted.len()
            ),
            plateaus: tilted,
        });
        return findings;
    }
    if plateaus.is_empty() {
        let first = assignment.unused.first().map(|u| format!("; first unused plateau: {}", u.reason));
        findings.push(Finding {
            kind: FindingKind::NoPlateaus,
            severity: Severity::Error,
            message: format!(
                "no plateau matches a step of plan {} ({detected} detected{})",
                plan.name,
                first.unwrap_or_default()
            ),
            plateaus: Vec::new(),
        });
        return findings;
    }
    if centrifuge && let Some(spread) = spread.filter(|s| s.looks_static()) {
        findings.push(Finding {
            kind: FindingKind::GravitySessionOnCentrifugePlan,
            severity: Severity::Error,
            message: format!(
                "{} of {total} steps of {} are missing and every plateau reads about the same magnitude (the \
                 {detected} plateaus' lengths differ by a factor of {:.2} at most; a centrifuge run spreads \
                 them by about its largest set point): this looks like a gravity-field session; try --plan \
                 tumble6, or --plan free for arbitrary orientations",
                missing.len(),
                plan.name,
                spread.lengths
            ),
            plateaus: (0..detected).collect(),
        });
        return findings;
    }
    if !centrifuge && let Some(spread) = spread.filter(|s| s.looks_accelerated()) {
        findings.push(Finding {
            kind: FindingKind::AcceleratedLogOnGravityPlan,
            severity: Severity::Error,
            message: format!(
                "the {detected} plateaus' lengths differ by a factor of {:.1}, but a sensor at rest reads 1 g in \
                 every attitude: this log looks accelerated (a centrifuge run?) and plan {} expects static \
                 positions only; try a centrifuge plan such as --plan centrifuge12",
                spread.lengths,
                plan.name
            ),
            plateaus: (0..detected).collect(),
        });
        return findings;
    }
    if !centrifuge && mostly_tilted {
        // With every step found, the others are stops while handling: for the record only.
        let severity = match (missing.is_empty(), allow_partial) {
            (true, _) => Severity::Note,
            (false, true) => Severity::Warning,
            (false, false) => Severity::Error,
        };
        findings.push(Finding {
            kind: FindingKind::OffPlanOrientations,
            severity,
            message: format!(
                "{} of the {detected} plateaus are more than the tilt limit from every orientation of plan {}{}: \
                 this looks like a session in other orientations (hand-held?); try --plan free",
                tilted.len(),
                plan.name,
                if missing.is_empty() {
                    String::new()
                } else {
                    format!(", and {} of its {total} steps are missing ({})", missing.len(), missing.join(", "))
                }
            ),
            plateaus: tilted,
        });
        if severity == Severity::Error {
            return findings;
        }
    }

    if !missing.is_empty() {
        let redundancy = redundancy_gap(plan, plateaus);
        let listed = if missing.len() > 6 {
            format!("{}, and {} more", missing[..6].join(", "), missing.len() - 6)
        } else {
            missing.join(", ")
        };
        let (severity, tail) = match (&redundancy, allow_partial) {
            (None, _) => (
                Severity::Warning,
                "the plateaus found still determine every parameter with redundancy".to_string(),
            ),
            (Some(gap), true) => {
                (Severity::Warning, format!("{gap}; calibrating on what is there, as allowed"))
            }
            (Some(gap), false) => (
                Severity::Error,
                format!(
                    "{gap}; check that the log and the plan belong together (--plan), or calibrate on what is there \
                     with --allow-partial"
                ),
            ),
        };
        findings.push(Finding {
            kind: FindingKind::MissingSteps,
            severity,
            message: format!(
                "{} of {total} steps of {} are missing ({listed}); {found} found: {tail}",
                missing.len(),
                plan.name
            ),
            plateaus: Vec::new(),
        });
    }
    findings
}

/// A channel that does not move at all in any detected plateau (standard deviation exactly 0 while
/// another channel dithers) is stuck at a rail or disconnected: nothing can be calibrated on it.
fn flat_channel(assignment: &Assignment) -> Option<Finding> {
    let detected = &assignment.detected;
    if detected.len() < 2 || !detected.iter().any(|p| p.std.iter().any(|s| *s > 0.0)) {
        return None;
    }
    let channel = (0..3).find(|&c| detected.iter().all(|p| p.std[c] == 0.0 && p.count > 1))?;
    let value = detected[0].mean[channel];
    Some(Finding {
        kind: FindingKind::FlatChannel,
        severity: Severity::Error,
        message: format!(
            "channel {} is flat in all {} plateaus (standard deviation 0, first reading {value}) while the others \
             dither: it is saturated at a rail or disconnected, so no calibration can be made",
            crate::AXIS_NAMES[channel],
            detected.len()
        ),
        plateaus: (0..detected.len()).collect(),
    })
}

/// Why the plateaus do not determine the linear model with redundancy, or `None` when they do.
fn redundancy_gap(plan: &Plan, plateaus: &[Plateau]) -> Option<String> {
    let rows = plateaus.len();
    if rows <= 4 {
        return Some(format!("{rows} plateaus cannot determine 4 unknowns per channel with any to spare"));
    }
    for channel in 0..3 {
        let mut design = DMatrix::<f64>::zeros(rows, 4);
        for (row, plateau) in plateaus.iter().enumerate() {
            let a = plan.plateau_inputs(plateau)[channel];
            design[(row, 0)] = 1.0;
            design[(row, 1)] = a[0];
            design[(row, 2)] = a[1];
            design[(row, 3)] = a[2];
        }
        for mut column in design.column_iter_mut() {
            let norm = column.norm();
            if norm > 0.0 {
                column /= norm;
            }
        }
        let Some(svd) = design.try_svd(true, false, f64::EPSILON, 10_000) else {
            return Some("the design of the fit cannot be decomposed".to_string());
        };
        let sigma = &svd.singular_values;
        if sigma.min() <= 1e-10 * sigma.max() {
            return Some(format!(
                "the inputs of channel {} do not vary enough to determine its bias and scale factors",
                crate::AXIS_NAMES[channel]
            ));
        }
        let u = svd.u?;
        for (row, plateau) in plateaus.iter().enumerate() {
            if u.row(row).norm_squared() >= FULL_LEVERAGE {
                let label = plan.positions.get(plateau.position).map_or("?", |p| p.label.as_str());
                return Some(format!(
                    "the plateau of position {label} at {} g alone decides a parameter of channel {} (nothing \
                     checks it)",
                    trimmed(plateau.set_g, 3),
                    crate::AXIS_NAMES[channel]
                ));
            }
        }
    }
    None
}

/// `value` with at most `decimals` decimals, trailing zeros dropped.
pub fn trimmed(value: f64, decimals: usize) -> String {
    if !value.is_finite() || value.abs() >= 1e6 {
        return format!("{value:e}");
    }
    let text = format!("{value:.decimals$}");
    if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_string() } else { text }
}
