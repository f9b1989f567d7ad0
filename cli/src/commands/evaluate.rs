//! `accelcal evaluate`: compensated inputs and errors of one or more calibrations, side by side, in
//! the layout of the paper's Table 4, with the largest and RMS error per axis and per calibration.

use crate::checks::{fixed, number};
use crate::failure::{CliResult, Failure, Plain};
use crate::input::{PlanArgs, display, file_name, load_calibration, split_data_arg};
use crate::output::{note, print, write_file};
use crate::pipeline::{LogArgs, plateaus_of};
use accelcal::AXIS_NAMES;
use accelcal::evaluate::{Evaluation, evaluate};
use accelcal::export::html_report::{Report, html_report};
use accelcal::export::svg::ErrorComparison;
use accelcal::{Plan, solve::Calibration};
use std::fmt::Write;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Data with known inputs: a plateau table, labelled log (with --label) or raw log; DATA@PLAN
    /// gives its plan, else --plan or the plan recognised from the data.
    #[arg(value_name = "DATA")]
    pub data: String,
    /// One or more calibrations (accelcal's JSON or imucal's), shown side by side.
    #[arg(value_name = "CAL.json", required = true)]
    pub calibrations: Vec<PathBuf>,
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Column naming each sample's position (a labelled log).
    #[arg(long, value_name = "COL")]
    pub label: Option<String>,
    /// Also write an HTML report of the first calibration with the error comparison plot and table.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub log: LogArgs,
}

pub fn run(args: &Args) -> CliResult {
    args.log.validate()?;
    let quiet = args.log.quiet;
    let (data, file_plan) = split_data_arg(&args.data);
    let spec = args.plan.spec(file_plan.as_deref())?;
    let calibrations = args
        .calibrations
        .iter()
        .map(|path| load_calibration(path, args.plan.gravity))
        .collect::<CliResult<Vec<Calibration>>>()?;
    let found = plateaus_of(&data, &spec, &args.log.read, args.label.as_deref(), &args.log.detect, quiet)?;
    note(quiet, &found.summary());
    found.warn(quiet);
    found.accept(&data)?;
    let plan = found.data.plan.clone();
    let references: Vec<&Calibration> = calibrations.iter().collect();
    let evaluation = evaluate(&plan, &found.data.plateaus, &references)
        .map_err(|error| Failure::input(format!("{}: {error}", data.display())))?;
    let names: Vec<String> = args.calibrations.iter().map(|p| file_name(p)).collect();
    if let (Some(path), Some(first)) = (&args.report, calibrations.first()) {
        let comparison = ErrorComparison::from_evaluation(&evaluation, &names).plain()?;
        let files: Vec<String> =
            std::iter::once(&data).chain(&args.calibrations).map(|p| display(p)).collect();
        let report = Report {
            plateaus: &found.data.plateaus,
            files: &files,
            comparison: Some(&comparison),
            ..Report::new(first)
        };
        write_file(path, html_report(&report).plain()?.as_bytes())?;
        note(quiet, &format!("wrote {} (HTML report)", path.display()));
    }
    print(&table(&evaluation, &plan, &names))
}

/// One row per plateau: position, set point, the reference input, then per calibration the
/// compensated value and the absolute error on each axis (g).
pub fn table(evaluation: &Evaluation, plan: &Plan, names: &[String]) -> String {
    let mut text = String::new();
    let _ = writeln!(text, "Compensated acceleration and absolute error (g), plan {}", plan.name);
    for (index, name) in names.iter().enumerate() {
        let _ = writeln!(text, "  [{}] {name}", index + 1);
    }
    let _ = write!(text, "\n{:>8} {:>6} {:>4} {:>10}", "position", "set_g", "axis", "input");
    for index in 0..names.len() {
        let _ =
            write!(text, " {:>12} {:>10}", format!("[{}] a", index + 1), format!("[{}] |err|", index + 1));
    }
    text.push('\n');
    for row in &evaluation.rows {
        let label = plan.positions.get(row.position).map_or("?", |p| p.label.as_str());
        for (axis, axis_name) in AXIS_NAMES.iter().enumerate() {
            let marker = if row.active_axis == Some(axis) { "*" } else { " " };
            let (label, set) = if axis == 0 {
                (label.to_string(), number(row.set_g))
            } else {
                (String::new(), String::new())
            };
            let _ =
                write!(text, "{label:>8} {set:>6} {axis_name:>3}{marker} {}", fixed(row.input[axis], 10, 5));
            for (compensated, error) in row.compensated.iter().zip(&row.error) {
                let _ = write!(text, " {} {}", fixed(compensated[axis], 12, 6), fixed(error[axis], 10, 6));
            }
            text.push('\n');
        }
    }
    let _ = writeln!(text, "\n(* the axis toward the centre, as in the paper's Table 4)\n");
    let _ =
        writeln!(text, "{:<6} {:>12} {:>12} {:>12} {:>12} {:>14}", "", "x", "y", "z", "all", "active axis");
    for (index, summary) in evaluation.summaries.iter().enumerate() {
        let max = [summary.max[0], summary.max[1], summary.max[2], summary.max_all];
        let rms = [summary.rms[0], summary.rms[1], summary.rms[2], summary.rms_all];
        for (what, values, active) in [("max", max, Some(summary.max_active)), ("rms", rms, None)] {
            let _ = write!(text, "[{}] {what}", index + 1);
            for value in values {
                let _ = write!(text, " {}", fixed(value, 12, 6));
            }
            if let Some(active) = active {
                let _ = write!(text, " {}", fixed(active, 14, 6));
            }
            text.push('\n');
        }
    }
    text
}
