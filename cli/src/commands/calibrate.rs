//! `accelcal calibrate`: data in, calibration out, printed in the paper's layout.

use crate::checks::non_negative;
use crate::commands::export::ExportArgs;
use crate::failure::{CliResult, Failure};
use crate::input::{PlanArgs, ReadArgs, display};
use crate::output::{note, print, write_file};
use crate::pipeline::{DetectArgs, plateau_table_text, plateaus_of};
use crate::report::describe;
use accelcal::export::html_report::Report;
use accelcal::formats::calibration_json::write_calibration_record;
use accelcal::solve::{Method, ModelKind, SolveOptions, calibrate};
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Joint weighted least squares with per-element inputs and uncertainties.
    Lsq,
    /// The paper's closed form (Zhang et al. 2022, eq. 9-20).
    Paper,
    /// imucal's closed form for six static positions.
    Ferraris,
}

impl MethodArg {
    pub fn method(self) -> Method {
        match self {
            MethodArg::Lsq => Method::Lsq,
            MethodArg::Paper => Method::Paper,
            MethodArg::Ferraris => Method::Ferraris,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// U = K·a + U0.
    Linear,
    /// U = K·a + U0 + K2·a² (own-axis second order).
    Quadratic,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Plateau table CSV (header starting with `position`), labelled log (with --label) or raw log.
    #[arg(value_name = "DATA")]
    pub data: PathBuf,
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Solver.
    #[arg(long, value_enum, default_value_t = MethodArg::Lsq)]
    pub method: MethodArg,
    /// Error model.
    #[arg(long, value_enum, default_value_t = ModelArg::Linear)]
    pub model: ModelArg,
    /// Column naming each sample's position (a labelled log).
    #[arg(long, value_name = "COL")]
    pub label: Option<String>,
    /// Unit of the output channels, stored in the calibration.
    #[arg(long, default_value = "V")]
    pub unit: String,
    /// Output rails LOW,HIGH: plateaus at or beyond them are saturated and left out.
    #[arg(long, value_name = "LOW,HIGH", allow_hyphen_values = true)]
    pub rails: Option<String>,
    /// Studentized residual above which a plateau is flagged as an outlier (lsq); 0 turns it off.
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
    /// No notes or progress on stderr.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    #[command(flatten)]
    pub read: ReadArgs,
    #[command(flatten)]
    pub detect: DetectArgs,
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

pub fn run(args: &Args) -> CliResult {
    non_negative("--outlier-threshold", args.outlier_threshold, "")?;
    args.read.validate()?;
    args.detect.validate()?;
    let plan = args.plan.load()?;
    let options = SolveOptions {
        method: args.method.method(),
        model: match args.model {
            ModelArg::Linear => ModelKind::Linear,
            ModelArg::Quadratic => ModelKind::Quadratic,
        },
        output_unit: args.unit.clone(),
        source: display(&args.data),
        rails: args.rails.as_deref().map(parse_rails).transpose()?,
        outlier_threshold: (args.outlier_threshold > 0.0).then_some(args.outlier_threshold),
    };
    let found = plateaus_of(&args.data, &plan, &args.read, args.label.as_deref(), &args.detect, args.quiet)?;
    note(args.quiet || args.json, &found.summary());
    found.warn(args.quiet);
    if let Some(path) = &args.save_plateaus {
        write_file(path, plateau_table_text(&plan, &found.plateaus)?.as_bytes())?;
    }
    let solution = calibrate(&plan, &found.plateaus, &options)
        .map_err(|error| Failure::input(format!("{}: {error}", args.data.display())))?;
    let mut warnings: Vec<String> = found.warnings.iter().chain(&solution.warnings).cloned().collect();
    // The uncertainty budget (issue 9): the combined uncertainty replaces the solver's noise-only one.
    let hash_source = (args.output.is_some() || args.json || args.exports.certificate.is_some())
        .then_some(args.data.as_path());
    let (budgeted, extras) = crate::commands::export::with_budget(
        &plan,
        &found.plateaus,
        &solution,
        &options,
        &args.exports,
        hash_source,
        &mut warnings,
    )?;
    let calibration = &budgeted;
    let json = write_calibration_record(calibration, &extras);
    if let Some(path) = &args.output {
        write_file(path, json.as_bytes())?;
        note(args.quiet, &format!("wrote {}", path.display()));
    }
    let files = [display(&args.data)];
    let mut envelope = found.envelope.clone();
    if let Some(trace) = &mut envelope {
        trace.output_unit = calibration.output_unit.clone();
    }
    let report = Report {
        calibration,
        title: "",
        plateaus: &found.plateaus,
        residuals: Some(&solution.residuals),
        warnings: &warnings,
        files: &files,
        comparison: None,
        envelope: envelope.as_ref(),
        time_series: None,
    };
    args.exports.write_with(calibration, &extras, &report, args.quiet)?;
    if args.json {
        print(&json)
    } else {
        let mut text = describe(calibration, &warnings);
        text.push_str(&crate::commands::export::scope_lines(&extras));
        if let Some(refit) = &solution.refit_without {
            text.push_str(&format!(
                "\nA refit without the flagged plateaus ({}) gives:\n\n",
                refit.excluded.iter().map(|i| (i + 1).to_string()).collect::<Vec<_>>().join(", ")
            ));
            text.push_str(&describe(&refit.solution.calibration, &refit.solution.warnings));
        }
        print(&text)
    }
}
