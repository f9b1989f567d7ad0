//! `accelcal calibrate`: data in, calibration out, printed in the paper's layout.

use crate::checks::non_negative;
use crate::checks::with_flags;
use crate::commands::export::ExportArgs;
use crate::failure::{CliResult, Failure};
use crate::input::{PlanArgs, ReadArgs, split_data_arg};
use crate::output::{note, print, write_file};
use crate::pipeline::{LogArgs, Plateaus, plateau_table_text, plateaus_of};
use crate::report::describe;
use accelcal::export::html_report::Report;
use accelcal::record::{self, CalibrationRecord, DataSet, RecordOptions};
use accelcal::solve::joint::{Source, merge};
use accelcal::solve::thermal::ThermalOptions;
use accelcal::solve::{Method, ModelChoice, ModelKind, SolveOptions};
use std::path::{Path, PathBuf};

/// `--method`: the core's solvers (`Method::ALL`), each with its description as the help.
fn method_parser() -> impl clap::builder::TypedValueParser<Value = Method> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(Method::ALL.map(|m| PossibleValue::new(m.name()).help(m.describe())))
        .try_map(|name| Method::parse(&name).ok_or("not a method of the core"))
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
    #[arg(long, value_parser = method_parser(), default_value = Method::Lsq.name())]
    pub method: Method,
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
    /// Unit of the output channels, stored in the calibration (default: guessed from the data:
    /// counts for integer samples, m/s² or g by the length at rest, else V).
    #[arg(long)]
    pub unit: Option<String>,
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
    /// Add the calibration to the record store (needs --meta serial=… --meta date=…).
    #[arg(long)]
    pub record: bool,
    /// Also fit the thermal model: each parameter group (bias, scale factors, cross-couplings,
    /// second-order terms) as a polynomial in T − T_ref up to degree 3, each degree chosen from the
    /// data; every plateau needs a temperature (a temperature column, a plateau table's temperature_c,
    /// or --meta temperature_c=).
    #[arg(long)]
    pub thermal: bool,
    /// T_ref of the thermal model (°C).
    #[arg(long, value_name = "C", default_value_t = 25.0, allow_negative_numbers = true)]
    pub reference_temperature: f64,
    #[command(flatten)]
    pub store: crate::commands::history::StoreArgs,
    #[command(flatten)]
    pub log: LogArgs,
    #[command(flatten)]
    pub exports: ExportArgs,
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

fn solve_options(args: &Args) -> CliResult<SolveOptions> {
    let options = SolveOptions {
        method: args.method,
        model: match (args.method, args.model) {
            (Method::Lsq, ModelArg::Auto) => ModelChoice::Auto,
            (_, ModelArg::Auto | ModelArg::Linear) => ModelChoice::Fixed(ModelKind::Linear),
            (_, ModelArg::Quadratic) => ModelChoice::Fixed(ModelKind::Quadratic),
        },
        // Checked here when given; else the data's guess (`record_of`).
        output_unit: args.unit.clone().unwrap_or_else(|| "V".to_string()),
        source: String::new(),
        rails: args.rails.as_deref().map(parse_rails).transpose()?,
        outlier_threshold: (args.outlier_threshold > 0.0).then_some(args.outlier_threshold),
        exclude: Vec::new(),
        allow_exact: args.allow_exact,
    };
    options.validate().map_err(|error| with_flags(error, &SOLVE_FLAGS, ""))?;
    Ok(options)
}

/// Core names of solver options, and the flags that set them.
const SOLVE_FLAGS: [(&str, &str); 4] = [
    ("rails", "--rails"),
    ("outlier threshold", "--outlier-threshold"),
    ("output unit", "--unit"),
    ("exclude", "--exclude"),
];

/// Reads one data file with its plan (given or recognised), refusing it when it does not fit.
pub fn read_data(args: &Args, text: &str) -> CliResult<(PathBuf, Plateaus)> {
    let (path, file_plan) = split_data_arg(text);
    let found = read_file(args, &path, file_plan.as_deref())?;
    found.accept(&path)?;
    Ok((path, found))
}

/// Reads one data file of `args.data` with its own plan (`file_plan`, else `--plan`, else
/// recognised), hashed when a calibration will name it; a refusal is left in its findings.
pub fn read_file(args: &Args, path: &Path, file_plan: Option<&str>) -> CliResult<Plateaus> {
    let spec = args.plan.spec(file_plan)?;
    // The source is hashed while it is read when a calibration file will name it.
    let read = ReadArgs { hash_source: writes_calibration(args), ..args.log.read.clone() };
    let mut found = plateaus_of(path, &spec, &read, args.label.as_deref(), &args.log.detect, args.log.quiet)?;
    note(args.log.quiet || args.json, &found.summary());
    if let Some(choice) = &found.data.plan_choice {
        note(
            args.log.quiet || args.json,
            &format!("accelcal: note: {}: plan {} recognised", path.display(), choice.plan.name),
        );
    }
    if args.unit.is_none() {
        let unit = &found.data.unit;
        let text = format!(
            "accelcal: note: {}: output unit {}: {} (--unit sets it)",
            path.display(),
            unit.unit,
            unit.reason
        );
        note(args.log.quiet || args.json, &text);
    }
    found.warn(args.log.quiet);
    if found.data.refusal().is_none()
        && writes_calibration(args)
        && found.data.source_sha256.is_none()
        && args.data.len() <= 1
    {
        found.data.source_sha256 = Some(crate::commands::export::hash_file(path)?);
    }
    Ok(found)
}

/// Whether the run writes a calibration (file, JSON on stdout or certificate), which names its source by hash.
fn writes_calibration(args: &Args) -> bool {
    args.output.is_some() || args.json || args.exports.certificate.is_some() || args.record
}

/// The flags of `args` within their domains, checked before any file is read.
pub fn check(args: &Args) -> CliResult {
    non_negative("--outlier-threshold", args.outlier_threshold, "")?;
    args.log.validate()?;
    solve_options(args).map(drop)
}

/// The options checked, every file of `args.data` read (refused when it does not fit its plan), and
/// the record of them all: what `run` prints or writes.
pub fn record_of_files(args: &Args) -> CliResult<(CalibrationRecord, Vec<(PathBuf, Plateaus)>)> {
    check(args)?;
    let mut read = Vec::new();
    for text in &args.data {
        read.push(read_data(args, text)?);
    }
    let data: Vec<DataSet> = read.iter().map(|(_, found)| found.data.clone()).collect();
    Ok((record_of(args, &data)?, read))
}

/// One record of data sets (read by [`read_file`], or made from samples by a library caller) under
/// the solver flags, `--exclude` and `--meta` of `args`.
pub fn record_of(args: &Args, data: &[DataSet]) -> CliResult<CalibrationRecord> {
    let mut solve = solve_options(args)?;
    if args.unit.is_none()
        && let Some(first) = data.first()
    {
        solve.output_unit = first.unit.unit.clone();
    }
    let fitted_plan = match data {
        [one] => one.plan.clone(),
        many => {
            let sources: Vec<Source> = many
                .iter()
                .map(|s| Source { name: s.name.clone(), plan: s.plan.clone(), plateaus: s.plateaus.clone() })
                .collect();
            merge(&sources)
                .map_err(|error| Failure::input(format!("joint fit of {}: {error}", joined(data))))?
                .0
        }
    };
    solve.exclude =
        args.exclude.iter().map(|text| parse_exclude(&fitted_plan, text)).collect::<CliResult<_>>()?;
    let meta = args.exports.meta();
    let thermal = args
        .thermal
        .then(|| ThermalOptions::of_settings(Some(args.reference_temperature), solve.model))
        .transpose()
        .map_err(|error| with_flags(error, &[("reference temperature", "--reference-temperature")], ""))?;
    record::calibrate(data, &RecordOptions { solve, meta, thermal }).map_err(|error| match data {
        [one] => Failure::input(format!("{}: {error}", one.name)),
        _ => Failure::input(error.to_string()),
    })
}

/// Every file read, then one call of the core for the whole record (one file, or a joint fit).
pub fn run(args: &Args) -> CliResult {
    let (record, read) = record_of_files(args)?;
    let data: Vec<DataSet> = read.iter().map(|(_, found)| found.data.clone()).collect();
    if let Some(path) = &args.save_plateaus {
        write_file(path, plateau_table_text(&record.calibration.plan, &record.plateaus)?.as_bytes())?;
    }
    let mut report = Report::of_record(&record);
    // One log's views: its detection envelope, and its preview compensated by the calibration; made
    // only for the HTML report that shows them.
    let views = match read.as_slice() {
        [(_, found)] if args.exports.report.is_some() => found.views.as_ref(),
        _ => None,
    };
    let (envelope, series) = views.map(|v| v.report_parts(&record.calibration)).unwrap_or_default();
    report.envelope = envelope.as_ref();
    report.time_series = series.as_ref();
    let tail = match (&record.joint, data.as_slice()) {
        (Some(joint), _) => format!(
            "\nJoint fit: each parameter's standard uncertainty with all files, and with each file alone\n{}",
            joint.sigma_table
        ),
        (None, [one]) => match &one.plan_choice {
            Some(choice) => format!("\nplan {} recognised: {}\n", choice.plan.name, choice.reason),
            None => String::new(),
        },
        (None, _) => String::new(),
    };
    finish(args, &record, &report, &tail)
}

fn joined(data: &[DataSet]) -> String {
    data.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ")
}

/// The end of a calibration: the calibration JSON to `--output`, the exports, then the JSON
/// (`--json`) or the parameter report followed by `tail` on stdout.
fn finish(args: &Args, record: &CalibrationRecord, report: &Report<'_>, tail: &str) -> CliResult {
    let json = record.to_json();
    if let Some(path) = &args.output {
        write_file(path, json.as_bytes())?;
        note(args.log.quiet, &format!("wrote {}", path.display()));
    }
    args.exports.write_with(record, report, args.log.quiet)?;
    if args.record {
        crate::commands::history::record_calibration(
            &args.store,
            &json,
            &record.calibration.source,
            args.log.quiet,
        )?;
    }
    if args.json {
        print(&json)
    } else {
        let text = describe(&record.calibration, record.warnings())
            + &crate::commands::export::scope_lines(&record.extras);
        print(&(text + tail))
    }
}
