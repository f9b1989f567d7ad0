//! `accelcal calibrate`: data in, calibration out, printed in the paper's layout.

use crate::checks::non_negative;
use crate::commands::export::ExportArgs;
use crate::failure::{CliResult, Failure};
use crate::input::{PlanArgs, ReadArgs, display, split_data_arg};
use crate::output::{note, print, write_file};
use crate::pipeline::{LogArgs, Plateaus, plateau_table_text, plateaus_of};
use crate::report::describe;
use accelcal::export::html_report::Report;
use accelcal::formats::calibration_json::{
    CalibrationExtras, PlanChoiceDocument, Provenance, SourceDocument, write_calibration_record,
};
use accelcal::recognise::PlanChoice;
use accelcal::solve::joint::{Source, merge, sigma_table, solve as solve_joint};
use accelcal::solve::{Method, ModelChoice, ModelKind, SolveOptions, calibrate};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Joint weighted least squares with per-element inputs and uncertainties.
    Lsq,
    /// The paper's closed form (Zhang et al. 2022, eq. 9-20).
    Paper,
    /// imucal's closed form for six static positions.
    Ferraris,
    /// |K⁻¹(U − U0)| = 1 g over static intervals in any orientations (what lsq does on a free plan).
    Ellipsoid,
}

impl MethodArg {
    pub fn method(self) -> Method {
        match self {
            MethodArg::Lsq => Method::Lsq,
            MethodArg::Paper => Method::Paper,
            MethodArg::Ferraris => Method::Ferraris,
            MethodArg::Ellipsoid => Method::Ellipsoid,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// Fit both and choose: F test on Δχ² at 99.9% with plateau variances, BIC without.
    Auto,
    /// U = K·a + U0.
    Linear,
    /// U = K·a + U0 + K2·a² (own-axis second order).
    Quadratic,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Plateau table CSV (header starting with `position`), labelled log (with --label) or raw log.
    /// DATA@PLAN gives a file its own plan (else --plan, else the plan is recognised from the data).
    /// Several files are fitted jointly: one model to all their plateaus (lsq).
    #[arg(value_name = "DATA", required = true, num_args = 1..)]
    pub data: Vec<String>,
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Solver.
    #[arg(long, value_enum, default_value_t = MethodArg::Lsq)]
    pub method: MethodArg,
    /// Error model (lsq); the closed forms are linear.
    #[arg(long, value_enum, default_value_t = ModelArg::Auto)]
    pub model: ModelArg,
    /// Leave out a plateau by hand: its position (label or number) and set point, e.g. 6:20.
    /// Repeatable; recorded in the calibration.
    #[arg(long, value_name = "POSITION:STEP")]
    pub exclude: Vec<String>,
    /// Accept an exactly determined fit (no spare degree of freedom); its uncertainty is unknown.
    #[arg(long)]
    pub allow_exact: bool,
    /// Column naming each sample's position (a labelled log).
    #[arg(long, value_name = "COL")]
    pub label: Option<String>,
    /// Unit of the output channels, stored in the calibration.
    #[arg(long, default_value = "V")]
    pub unit: String,
    /// Output rails LOW,HIGH: plateaus at or beyond them are saturated and left out.
    #[arg(long, value_name = "LOW,HIGH", allow_hyphen_values = true)]
    pub rails: Option<String>,
    /// When the model fails its χ² test, a plateau whose studentized residual exceeds this is left
    /// out if that alone makes the test pass (lsq, at most two); 0 turns the search off.
    #[arg(long, value_name = "T", default_value_t = 4.0, allow_negative_numbers = true)]
    pub outlier_threshold: f64,
    /// Write the calibration JSON to this file.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Print the calibration JSON to stdout instead of the parameter report.
    #[arg(long)]
    pub json: bool,
    /// Also write the plateau table that was fitted.
    #[arg(long, value_name = "FILE")]
    pub save_plateaus: Option<PathBuf>,
    #[command(flatten)]
    pub log: LogArgs,
    #[command(flatten)]
    pub exports: ExportArgs,
    /// Add the calibration to the record store (needs --meta serial=… --meta date=…).
    #[arg(long)]
    pub record: bool,
    #[command(flatten)]
    pub store: crate::commands::history::StoreArgs,
}

fn parse_rails(text: &str) -> CliResult<[f64; 2]> {
    let values: Vec<Option<f64>> = text.split(',').map(|v| v.trim().parse::<f64>().ok()).collect();
    match values.as_slice() {
        [Some(low), Some(high)] if low.is_finite() && high.is_finite() && low < high => Ok([*low, *high]),
        _ => {
            Err(Failure::input(format!("invalid --rails: expected LOW,HIGH with LOW < HIGH, got \"{text}\"")))
        }
    }
}

/// `POSITION:STEP` of `--exclude`: a position label or 1-based number, and a set point in g.
fn parse_exclude(plan: &accelcal::Plan, text: &str) -> CliResult<(usize, f64)> {
    let bad = |why: String| Failure::input(format!("invalid --exclude {text:?}: {why}"));
    let (position, step) =
        text.rsplit_once(':').ok_or_else(|| bad("expected POSITION:STEP, e.g. 6:20".to_string()))?;
    let index = plan
        .position_index(position)
        .ok_or_else(|| bad(format!("plan {} has no position {position:?}", plan.name)))?;
    let set_g = step
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v >= 0.0)
        .ok_or_else(|| bad(format!("the step {step:?} is not a set point in g (≥ 0)")))?;
    if plan.step_index(index, set_g).is_none() {
        return Err(bad(format!(
            "position {} of plan {} has no step at {set_g} g (its steps: {})",
            plan.positions[index].label,
            plan.name,
            plan.positions[index].steps_g.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(", ")
        )));
    }
    Ok((index, set_g))
}

fn solve_options(args: &Args, source: String) -> CliResult<SolveOptions> {
    Ok(SolveOptions {
        method: args.method.method(),
        model: match (args.method, args.model) {
            (MethodArg::Lsq, ModelArg::Auto) => ModelChoice::Auto,
            (_, ModelArg::Auto | ModelArg::Linear) => ModelChoice::Fixed(ModelKind::Linear),
            (_, ModelArg::Quadratic) => ModelChoice::Fixed(ModelKind::Quadratic),
        },
        output_unit: args.unit.clone(),
        source,
        rails: args.rails.as_deref().map(parse_rails).transpose()?,
        outlier_threshold: (args.outlier_threshold > 0.0).then_some(args.outlier_threshold),
        exclude: Vec::new(),
        allow_exact: args.allow_exact,
    })
}

/// Reads one data file with its plan (given or recognised), refusing it when it does not fit.
fn read_data(args: &Args, text: &str) -> CliResult<(PathBuf, Plateaus)> {
    let (path, file_plan) = split_data_arg(text);
    let spec = args.plan.spec(file_plan.as_deref())?;
    // The source is hashed while it is read when a calibration file will name it.
    let read = ReadArgs { hash_source: writes_calibration(args), ..args.log.read.clone() };
    let found = plateaus_of(&path, &spec, &read, args.label.as_deref(), &args.log.detect, args.log.quiet)?;
    note(args.log.quiet || args.json, &found.summary());
    if let Some(choice) = &found.plan_choice {
        note(
            args.log.quiet || args.json,
            &format!("accelcal: note: {}: plan {} recognised", path.display(), choice.plan.name),
        );
    }
    found.warn(args.log.quiet);
    found.accept(&path)?;
    Ok((path, found))
}

/// Whether the run writes a calibration (file, JSON on stdout or certificate), which names its source by hash.
fn writes_calibration(args: &Args) -> bool {
    args.output.is_some() || args.json || args.exports.certificate.is_some() || args.record
}

fn choice_document(choice: &Option<PlanChoice>) -> Option<PlanChoiceDocument> {
    choice.as_ref().map(|c| PlanChoiceDocument { plan: c.plan.name.clone(), reason: c.reason.clone() })
}

pub fn run(args: &Args) -> CliResult {
    non_negative("--outlier-threshold", args.outlier_threshold, "")?;
    args.log.validate()?;
    if args.data.len() > 1 {
        return run_joint(args);
    }
    let OneFile { path, found, solution, calibration: budgeted, extras, warnings } =
        calibrate_file(args, &args.data[0])?;
    let calibration = &budgeted;
    let files = [file_label(&path, &found, false)];
    let mut envelope = found.envelope.clone();
    if let Some(trace) = &mut envelope {
        trace.output_unit = calibration.output_unit.clone();
    }
    let report = Report {
        plateaus: &found.plateaus,
        residuals: Some(&solution.residuals),
        warnings: &warnings,
        files: &files,
        envelope: envelope.as_ref(),
        budget: extras.budget.as_ref(),
        ..Report::new(calibration)
    };
    let tail = match &found.plan_choice {
        Some(choice) => format!("\nplan {} recognised: {}\n", choice.plan.name, choice.reason),
        None => String::new(),
    };
    finish(args, &extras, &report, &tail)
}

/// One data file calibrated: the calibration with its budget and extras, as `run` prints and writes
/// it (and `batch` records it).
pub struct OneFile {
    pub path: PathBuf,
    pub found: Plateaus,
    pub solution: accelcal::solve::Solution,
    pub calibration: accelcal::solve::Calibration,
    pub extras: CalibrationExtras,
    pub warnings: Vec<String>,
}

/// Reads and fits one data file (`data`, maybe `FILE@PLAN`) with `args`' options.
pub fn calibrate_file(args: &Args, data: &str) -> CliResult<OneFile> {
    let (path, found) = read_data(args, data)?;
    let plan = found.plan.clone();
    let mut options = solve_options(args, display(&path))?;
    options.exclude = args.exclude.iter().map(|text| parse_exclude(&plan, text)).collect::<CliResult<_>>()?;
    if let Some(path) = &args.save_plateaus {
        write_file(path, plateau_table_text(&plan, &found.plateaus)?.as_bytes())?;
    }
    let mut solution = calibrate(&plan, &found.plateaus, &options)
        .map_err(|error| Failure::input(format!("{}: {error}", path.display())))?;
    let mut warnings: Vec<String> = found.warnings.iter().chain(&solution.warnings).cloned().collect();
    // The uncertainty budget (issue 9): the combined uncertainty replaces the solver's noise-only one.
    let source_sha256 = match (writes_calibration(args), &found.source_sha256) {
        (false, _) => None,
        (true, Some(hash)) => Some(hash.clone()),
        (true, None) => Some(crate::commands::export::hash_file(&path)?),
    };
    let (mut budgeted, mut extras) = crate::commands::export::with_budget(
        &plan,
        &found.plateaus,
        &solution,
        &options,
        &args.exports,
        source_sha256,
        &mut warnings,
    )?;
    extras.provenance = Provenance { plan_choice: choice_document(&found.plan_choice), sources: Vec::new() };
    solution.calibration.warnings = warnings.clone();
    budgeted.warnings = warnings.clone();
    Ok(OneFile { path, found, solution, calibration: budgeted, extras, warnings })
}

/// A data file as the report names it: with the plan recognised for it and why, or (`name_plan`) the
/// plan given.
fn file_label(path: &Path, found: &Plateaus, name_plan: bool) -> String {
    match &found.plan_choice {
        Some(choice) => {
            format!("{} (plan {} recognised: {})", display(path), choice.plan.name, choice.reason)
        }
        None if name_plan => format!("{} (plan {})", display(path), found.plan.name),
        None => display(path),
    }
}

/// The end of a calibration, of one file or joint: the calibration JSON to `--output`, the exports,
/// then the JSON (`--json`) or the parameter report followed by `tail` on stdout.
fn finish(args: &Args, extras: &CalibrationExtras, report: &Report<'_>, tail: &str) -> CliResult {
    let calibration = report.calibration;
    let json = write_calibration_record(calibration, extras);
    if let Some(path) = &args.output {
        write_file(path, json.as_bytes())?;
        note(args.log.quiet, &format!("wrote {}", path.display()));
    }
    args.exports.write_with(calibration, extras, report, args.log.quiet)?;
    if args.record {
        crate::commands::history::record_calibration(
            &args.store,
            &json,
            &calibration.source,
            args.log.quiet,
        )?;
    }
    if args.json {
        print(&json)
    } else {
        let text = describe(calibration, report.warnings) + &crate::commands::export::scope_lines(extras);
        print(&(text + tail))
    }
}

/// Several files, each with its own plan: one model fitted to all their plateaus.
fn run_joint(args: &Args) -> CliResult {
    let mut sources = Vec::new();
    let mut read = Vec::new();
    for text in &args.data {
        let (path, found) = read_data(args, text)?;
        sources.push(Source {
            name: display(&path),
            plan: found.plan.clone(),
            plateaus: found.plateaus.clone(),
        });
        read.push((path, found));
    }
    let names: Vec<String> = sources.iter().map(|s| s.name.clone()).collect();
    let fail = |error: accelcal::Error| Failure::input(format!("joint fit of {}: {error}", names.join(", ")));
    let (merged, _, _) = merge(&sources).map_err(fail)?;
    let mut options = solve_options(args, names.join(" + "))?;
    options.exclude =
        args.exclude.iter().map(|text| parse_exclude(&merged, text)).collect::<CliResult<_>>()?;
    let mut joint = solve_joint(&sources, &options).map_err(fail)?;
    if let Some(path) = &args.save_plateaus {
        write_file(path, plateau_table_text(&joint.plan, &joint.plateaus)?.as_bytes())?;
    }
    let mut warnings: Vec<String> =
        read.iter().flat_map(|(_, f)| f.warnings.iter()).chain(&joint.solution.warnings).cloned().collect();
    // The same budget as one file's, on the merged plan (one rig's tolerances).
    let (mut budgeted, mut extras) = crate::commands::export::with_budget(
        &joint.plan,
        &joint.plateaus,
        &joint.solution,
        &options,
        &args.exports,
        None,
        &mut warnings,
    )?;
    joint.solution.calibration.warnings = warnings.clone();
    budgeted.warnings = warnings.clone();
    let calibration = &budgeted;
    let provenance = Provenance {
        plan_choice: None,
        sources: read
            .iter()
            .map(|(path, found)| SourceDocument {
                file: display(path),
                plan: found.plan.name.clone(),
                plateaus: found.plateaus.len(),
                plan_choice: choice_document(&found.plan_choice),
            })
            .collect(),
    };
    extras.provenance = provenance;
    let files: Vec<String> = read.iter().map(|(path, found)| file_label(path, found, true)).collect();
    let report = Report {
        plateaus: &joint.plateaus,
        residuals: Some(&joint.solution.residuals),
        warnings: &warnings,
        files: &files,
        budget: extras.budget.as_ref(),
        ..Report::new(calibration)
    };
    let tail = format!(
        "\nJoint fit: each parameter's standard uncertainty with all files, and with each file alone\n{}",
        sigma_table(&joint)
    );
    finish(args, &extras, &report, &tail)
}
