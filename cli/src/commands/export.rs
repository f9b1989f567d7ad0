//! `accelcal export`: a calibration file (accelcal's JSON or imucal's) into other formats.
//!
//! The same `--imucal`, `--c-header`, `--report`, `--certificate` and `--meta` flags work on
//! `accelcal calibrate`.

use crate::failure::{CliResult, Failure, InFile, Plain};
use crate::input::{check_gravity, display, for_each_chunk, load_calibration, read_text};
use crate::output::{note, write_file};
use accelcal::export::c_header::write_c_header_of;
use accelcal::export::certificate::{Sha256Stream, certificate, parse_meta};
use accelcal::export::html_report::{Report, html_report};
use accelcal::formats::calibration_json::CalibrationExtras;
use accelcal::formats::imucal_json::{thermal_refusal, write_imucal_json_of};
use accelcal::record::CalibrationRecord;
use accelcal::uncertainty::TYPE_A_ONLY;
use std::path::{Path, PathBuf};

fn meta_argument(text: &str) -> Result<(String, String), String> {
    parse_meta(text)
}

/// Files a calibration can be exported to.
#[derive(Debug, Clone, Default, clap::Args)]
#[command(next_help_heading = "Exports")]
pub struct ExportArgs {
    /// Write imucal's calibration JSON (K_a, R_a, b_a) to this file; refused for a thermal
    /// calibration (imucal's format has no temperature terms).
    #[arg(long, value_name = "FILE")]
    pub imucal: Option<PathBuf>,
    /// Write a C header with the compensation constants (K⁻¹, U0, K2) to this file; for a thermal
    /// calibration, the polynomials in temperature and `accelcal_compensate_at(u, temperature_c, a)`.
    #[arg(long, value_name = "FILE")]
    pub c_header: Option<PathBuf>,
    /// Write a self-contained HTML report (parameters, fit, plots, the calibration JSON) to this file.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Write a calibration certificate (self-contained HTML, A4 print layout) to this file.
    #[arg(long, value_name = "FILE")]
    pub certificate: Option<PathBuf>,
    /// Identity and conditions, stored in the calibration JSON and shown on the certificate
    /// (repeatable): sensor, serial, customer, operator, date, temperature_c, rig, traceability, notes.
    #[arg(long = "meta", value_name = "KEY=VALUE", value_parser = meta_argument)]
    pub meta: Vec<(String, String)>,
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
            || self.certificate.is_some()
            || self.orientation_svg.is_some()
    }

    /// Writes every requested file of a record; `report` holds what the HTML report shows beyond
    /// the record (the log's envelope).
    pub fn write_with(&self, record: &CalibrationRecord, report: &Report<'_>, quiet: bool) -> CliResult {
        let calibration = &record.calibration;
        // Refused before any file is written: imucal's format has no temperature terms.
        if let (Some(_), Some(thermal)) = (&self.imucal, &record.extras.thermal) {
            return Err(Failure::input(format!("--imucal: {}", thermal_refusal(thermal))));
        }
        if let Some(path) = &self.imucal {
            let text = write_imucal_json_of(calibration, &record.extras).plain()?;
            write_file(path, text.as_bytes())?;
            note(quiet, &format!("wrote {} (imucal calibration JSON)", path.display()));
        }
        if let Some(path) = &self.report {
            let text = html_report(report).plain()?;
            write_file(path, text.as_bytes())?;
            note(quiet, &format!("wrote {} (HTML report)", path.display()));
        }
        if let Some(path) = &self.orientation_svg {
            let directions = accelcal::solve::free::directions(&calibration.model, &record.plateaus);
            let text = accelcal::export::svg::orientation_plot(&directions, Default::default()).plain()?;
            write_file(path, text.as_bytes())?;
            note(quiet, &format!("wrote {} (orientation plot)", path.display()));
        }
        if let Some(path) = &self.c_header {
            let text = write_c_header_of(calibration, &record.extras).plain()?;
            write_file(path, text.as_bytes())?;
            note(quiet, &format!("wrote {} (C header)", path.display()));
        }
        if let Some(path) = &self.certificate {
            let text = certificate(calibration, &record.extras).plain()?;
            write_file(path, text.as_bytes())?;
            note(quiet, &format!("wrote {} (calibration certificate)", path.display()));
        }
        Ok(())
    }

    /// The `--meta` pairs.
    pub fn meta(&self) -> std::collections::BTreeMap<String, String> {
        self.meta.iter().cloned().collect()
    }
}

/// SHA-256 (hex) of a file, read chunk by chunk as the logs are ([`for_each_chunk`]).
pub fn hash_file(path: &Path) -> CliResult<String> {
    let mut stream = Sha256Stream::new();
    for_each_chunk(path, true, |chunk| {
        stream.update(chunk);
        Ok(())
    })?;
    Ok(stream.finish())
}

/// The lines the text report adds about the uncertainties: what they cover, and the budget's notes.
pub fn scope_lines(extras: &CalibrationExtras) -> String {
    let mut text = String::from("\nUncertainties (k = 1; expanded U = 2u): ");
    match &extras.budget {
        Some(b) => {
            text.push_str(&b.scope.statement());
            text.push('\n');
            for line in &b.notes {
                text.push_str(&format!("  note: {line}\n"));
            }
        }
        None => {
            text.push_str(TYPE_A_ONLY);
            text.push('\n');
        }
    }
    text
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
    let record = {
        let text = read_text(&args.calibration)?;
        if text.contains("\"accelcal-calibration\"") {
            CalibrationRecord::from_json(&text).in_file(&args.calibration)?
        } else {
            let calibration = load_calibration(&args.calibration, args.gravity)?;
            CalibrationRecord::from_parts(calibration, Default::default())
        }
    }
    .with_meta(&args.exports.meta());
    if let Some(path) = &args.output {
        write_file(path, record.to_json().as_bytes())?;
        note(args.quiet, &format!("wrote {} (accelcal calibration JSON)", path.display()));
    }
    let files = [display(&args.calibration)];
    let report = Report { files: &files, ..Report::of_record(&record) };
    args.exports.write_with(&record, &report, args.quiet)
}
