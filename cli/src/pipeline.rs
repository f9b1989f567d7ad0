//! From a data file to the plateau table the solvers take: a plateau table is read as it is, a
//! labelled log is averaged per label, a raw log is streamed once through plateau detection and the
//! plateaus assigned to the plan's steps.

use crate::checks::with_flags;
use crate::failure::{CliResult, Failure, InFile};
use crate::input::{DataKind, PlanSpec, ReadArgs, display, read_text, sniff_kind, stream_reader};
use accelcal::export::views::LogViews;
use accelcal::formats::plateau_csv::{read_plateau_csv, write_plateau_csv};
use accelcal::recognise::recognise_labels;
use accelcal::record::DataSet;
use accelcal::session::{DetectionSettings, Session};
use accelcal::{Plan, Plateau};
use std::path::Path;

/// What every command that reads a log takes: quiet, how to read the log, how to find its plateaus.
#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// No notes or progress on stderr.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    #[command(flatten)]
    pub read: ReadArgs,
    #[command(flatten)]
    pub detect: DetectArgs,
}

impl LogArgs {
    /// Checks the reading and detection flags before any file is read.
    pub fn validate(&self) -> CliResult {
        self.read.validate()?;
        self.detect.validate()
    }
}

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
    /// Calibrate on the plateaus found even when missing steps leave a parameter without
    /// redundancy (recorded in the calibration's warnings).
    #[arg(long)]
    pub allow_partial: bool,
    /// Take each plateau mean's type A as s/√n even where batch means show correlated noise (for
    /// comparison; s/√n understates the uncertainty of a filtered logger's means).
    #[arg(long)]
    pub white_noise_type_a: bool,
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
    /// The flags given, for refusing those that have no effect on an input.
    pub fn given(&self) -> Vec<&'static str> {
        let values = [
            ("--min-duration", self.min_duration),
            ("--noise", self.noise),
            ("--settle", self.settle),
            ("--band", self.band),
            ("--max-error", self.max_error),
            ("--max-tilt", self.max_tilt),
        ];
        let mut flags: Vec<&'static str> =
            values.iter().filter(|(_, v)| v.is_some()).map(|(f, _)| *f).collect();
        if self.allow_partial {
            flags.push("--allow-partial");
        }
        if self.white_noise_type_a {
            flags.push("--white-noise-type-a");
        }
        flags
    }

    /// Every given flag within its domain, checked before any file is read: the core's checks
    /// (`DetectOptions::validate`, `AssignOptions::validate`), reported under the flags.
    pub fn validate(&self) -> CliResult {
        let under_flags = |error| with_flags(error, &DETECT_FLAGS, "");
        let settings = self.settings();
        settings.detect_options(None).validate().map_err(under_flags)?;
        settings.assign_options().validate().map_err(under_flags)
    }

    /// The settings in the core's terms (every unset flag keeps the core's default).
    pub fn settings(&self) -> DetectionSettings {
        DetectionSettings {
            min_duration_s: self.min_duration,
            noise: self.noise,
            settle_s: self.settle,
            band_k: self.band,
            max_error_g: self.max_error,
            max_tilt_deg: self.max_tilt,
            allow_partial: self.allow_partial,
            white_noise_type_a: self.white_noise_type_a,
        }
    }
}

/// The plateaus of a data file, and text describing how they were found.
#[derive(Debug)]
pub struct Plateaus {
    /// The plan (given or recognised), the plateau table, the session's findings and the source's
    /// hash, as the core's calibration record takes them.
    pub data: DataSet,
    /// What was read and chosen (columns, assignment report...).
    pub report: String,
    /// The report without per-step detail.
    pub summary: String,
    /// For logs: the core's views (the envelope with the plateaus marked for a raw log, the preview
    /// samples), for the HTML report's detection and raw-versus-compensated plots.
    pub views: Option<LogViews>,
}

impl Plateaus {
    /// The report without the per-step and per-plateau lines, except missing steps.
    pub fn summary(&self) -> String {
        self.summary.clone()
    }

    /// Prints the warnings on stderr unless quiet.
    pub fn warn(&self, quiet: bool) {
        for warning in self.data.warnings() {
            crate::output::note(quiet, &format!("accelcal: warning: {warning}"));
        }
    }

    /// An error when the log does not fit its plan.
    pub fn accept(&self, path: &Path) -> CliResult {
        match self.data.refusal() {
            Some(finding) => Err(Failure::input(format!("{}: {}", path.display(), finding.message))),
            None => Ok(()),
        }
    }
}

/// Reads any data file into plateaus for `plan`, or for the plan recognised from it.
pub fn plateaus_of(
    path: &Path,
    plan: &PlanSpec,
    read: &ReadArgs,
    label: Option<&str>,
    detect: &DetectArgs,
    quiet: bool,
) -> CliResult<Plateaus> {
    let kind = sniff_kind(path, label)?;
    refuse_unused_flags(kind, read, detect)?;
    match kind {
        DataKind::PlateauTable => {
            let (plan, plan_choice) = match plan {
                PlanSpec::Given(plan) => ((**plan).clone(), None),
                PlanSpec::Recognise(candidates) => {
                    let labels = plateau_table_labels(path)?;
                    let choice = recognise_labels(&labels, candidates).in_file(path)?;
                    (choice.plan.clone(), Some(choice))
                }
            };
            let plateaus = read_plateau_table(path, &plan)?;
            let recognised = plan_choice
                .as_ref()
                .map(|c| format!("plan {} recognised: {}\n", c.plan.name, c.reason))
                .unwrap_or_default();
            let report = format!(
                "{}: {}, {} plateaus\n{recognised}",
                path.display(),
                DataKind::PlateauTable.describe(),
                plateaus.len()
            );
            let data = DataSet { plan_choice, ..DataSet::table(display(path), plan, plateaus) };
            Ok(Plateaus { data, summary: report.clone(), report, views: None })
        }
        DataKind::Labelled | DataKind::Raw => run_session(path, plan, read, label, detect, quiet),
    }
}

/// A flag that does nothing for this kind of input is an error naming it.
pub fn refuse_unused_flags(kind: DataKind, read: &ReadArgs, detect: &DetectArgs) -> CliResult {
    let unused: Vec<&str> = match kind {
        DataKind::PlateauTable => read.given().into_iter().chain(detect.given()).collect(),
        // Samples are averaged per label: nothing is detected or assigned.
        DataKind::Labelled => detect.given().into_iter().filter(|f| *f != "--white-noise-type-a").collect(),
        DataKind::Raw => Vec::new(),
    };
    match unused.as_slice() {
        [] => Ok(()),
        flags => Err(Failure::input(format!(
            "{} ha{} no effect on a {}; leave {} out",
            flags.join(", "),
            if flags.len() == 1 { "s" } else { "ve" },
            kind.describe(),
            if flags.len() == 1 { "it" } else { "them" }
        ))),
    }
}

/// The labels of a plateau table's positions, for recognising the plan (the core's rule).
fn plateau_table_labels(path: &Path) -> CliResult<Vec<String>> {
    Ok(accelcal::formats::sniff::plateau_table_labels(&read_text(path)?))
}

pub fn read_plateau_table(path: &Path, plan: &Plan) -> CliResult<Vec<Plateau>> {
    let text = read_text(path)?;
    read_plateau_csv(text.as_bytes(), plan).in_file(path)
}

/// A raw or labelled log through the core's session: read on one thread, analysed on another.
fn run_session(
    path: &Path,
    plan: &PlanSpec,
    read: &ReadArgs,
    label: Option<&str>,
    detect: &DetectArgs,
    quiet: bool,
) -> CliResult<Plateaus> {
    let (reader, mut analysis) = session_of(plan, read, label, detect)?.into_parts();
    let (header, source_sha256) = stream_reader(path, reader, quiet, read.hash_source, |block| {
        analysis.push_block(block).in_file(path)
    })?;
    let result = analysis.finish(Some(header)).in_file(path)?;
    let kind = if result.assignment.is_some() { DataKind::Raw } else { DataKind::Labelled };
    let heading = format!("{}: {}\n", path.display(), kind.describe());
    let views = Some(LogViews::from_session(&result));
    Ok(Plateaus {
        data: DataSet { source_sha256, ..DataSet::from_session(display(path), &result) },
        report: format!("{heading}{}", result.report()),
        summary: format!("{heading}{}", result.summary()),
        views,
    })
}

/// The core's session for `plan` under the reading and detection flags: what reads a log, and what
/// the Python package feeds with the samples of an array.
pub fn session_of(
    plan: &PlanSpec,
    read: &ReadArgs,
    label: Option<&str>,
    detect: &DetectArgs,
) -> CliResult<Session> {
    detect.validate()?;
    let options = detect.settings().session_options(read.options(label)?);
    match plan {
        PlanSpec::Given(plan) => Session::new((**plan).clone(), options),
        PlanSpec::Recognise(candidates) => Session::recognising((**candidates).clone(), options),
    }
    .map_err(|error| with_flags(error, &DETECT_FLAGS, ""))
}

/// A raw log: detection and assignment in one streaming pass.
pub fn detect_and_assign(
    path: &Path,
    plan: &PlanSpec,
    read: &ReadArgs,
    detect: &DetectArgs,
    quiet: bool,
) -> CliResult<Plateaus> {
    refuse_unused_flags(DataKind::Raw, read, detect)?;
    run_session(path, plan, read, None, detect, quiet)
}

/// The plateau table CSV of `plateaus`.
pub fn plateau_table_text(plan: &Plan, plateaus: &[Plateau]) -> CliResult<String> {
    Ok(write_plateau_csv(plan, plateaus))
}
