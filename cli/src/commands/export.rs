//! `accelcal export`: a calibration file (accelcal's JSON or imucal's) into other formats.
//!
//! The same `--imucal`, `--c-header` and `--report` flags work on `accelcal calibrate`.

use crate::failure::{CliResult, Failure, Plain};
use crate::input::{check_gravity, display, load_calibration};
use crate::output::{note, write_file};
use accelcal::export::c_header::write_c_header;
use accelcal::export::html_report::{Report, html_report};
use accelcal::formats::calibration_json::write_calibration_json;
use accelcal::formats::imucal_json::write_imucal_json;
use accelcal::solve::Calibration;
use std::path::PathBuf;

/// Files a calibration can be exported to.
#[derive(Debug, Clone, Default, clap::Args)]
#[command(next_help_heading = "Exports")]
pub struct ExportArgs {
    /// Write imucal's calibration JSON (K_a, R_a, b_a) to this file.
    #[arg(long, value_name = "FILE")]
    pub imucal: Option<PathBuf>,
    /// Write a C header with the compensation constants (K⁻¹, U0, K2) to this file.
    #[arg(long, value_name = "FILE")]
    pub c_header: Option<PathBuf>,
    /// Write a self-contained HTML report (parameters, fit, plots, the calibration JSON) to this file.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Write the gravity directions of the plateaus on equal-area discs (both hemispheres) as SVG; for
    /// `calibrate`, which has the plateaus.
    #[arg(long, value_name = "FILE")]
    pub orientation_svg: Option<PathBuf>,
}

impl ExportArgs {
    pub fn any(&self) -> bool {
        self.imucal.is_some()
            || self.c_header.is_some()
            || self.report.is_some()
            || self.orientation_svg.is_some()
    }

    /// Writes every requested file; `report` holds what the HTML report shows beyond the calibration.
    pub fn write(&self, calibration: &Calibration, report: &Report<'_>, quiet: bool) -> CliResult {
        if let Some(path) = &self.imucal {
            let text = write_imucal_json(calibration).plain()?;
            write_file(path, text.as_bytes())?;
            note(quiet, &format!("wrote {} (imucal calibration JSON)", path.display()));
        }
        if let Some(path) = &self.report {
            let text = html_report(&Report { calibration, ..*report }).plain()?;
            write_file(path, text.as_bytes())?;
            note(quiet, &format!("wrote {} (HTML report)", path.display()));
        }
        if let Some(path) = &self.orientation_svg {
            let directions = accelcal::solve::free::directions(&calibration.model, report.plateaus);
            let text = accelcal::export::svg::orientation_plot(&directions, Default::default()).plain()?;
            write_file(path, text.as_bytes())?;
            note(quiet, &format!("wrote {} (orientation plot)", path.display()));
        }
        if let Some(path) = &self.c_header {
            let text = write_c_header(calibration).plain()?;
            write_file(path, text.as_bytes())?;
            note(quiet, &format!("wrote {} (C header)", path.display()));
        }
        Ok(())
    }
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The calibration: accelcal's JSON, or imucal's calibration JSON.
    #[arg(value_name = "CAL.json")]
    pub calibration: PathBuf,
    /// Gravity (m/s²) for an imucal input, which does not record it (default 9.81).
    #[arg(long, value_name = "M_S2", allow_negative_numbers = true)]
    pub gravity: Option<f64>,
    /// Write accelcal's calibration JSON to this file (e.g. to convert an imucal file).
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// No notes on stderr.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    #[command(flatten)]
    pub exports: ExportArgs,
}

pub fn run(args: &Args) -> CliResult {
    if args.output.is_none() && !args.exports.any() {
        return Err(Failure::usage("export: nothing to write; give -o and/or an export flag (see --help)"));
    }
    if let Some(gravity) = args.gravity {
        check_gravity(gravity)?;
    }
    let calibration = load_calibration(&args.calibration, args.gravity)?;
    if let Some(path) = &args.output {
        write_file(path, write_calibration_json(&calibration).as_bytes())?;
        note(args.quiet, &format!("wrote {} (accelcal calibration JSON)", path.display()));
    }
    let files = [display(&args.calibration)];
    let report = Report { files: &files, ..Report::new(&calibration) };
    args.exports.write(&calibration, &report, args.quiet)
}
