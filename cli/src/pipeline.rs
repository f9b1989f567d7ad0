//! From a data file to the plateau table the solvers take: a plateau table is read as it is, a
//! labelled log is averaged per label, a raw log is streamed through plateau detection and the
//! plateaus assigned to the plan's steps.

use crate::failure::{CliResult, Failure};
use crate::input::{DataKind, ReadArgs, read_text, sniff_kind};
use accelcal::{Plan, Plateau};
use std::path::Path;

/// Thresholds of the plateau detector; every one has a default that suits simulated and real runs.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct DetectArgs {
    /// Shortest steady segment kept as a plateau (s, or samples without time).
    #[arg(long, value_name = "S")]
    pub min_duration: Option<f64>,
    /// Noise level per channel (output unit, standard deviation) instead of the estimate from the data.
    #[arg(long, value_name = "STD")]
    pub noise: Option<f64>,
    /// Time trimmed at both ends of each plateau (s).
    #[arg(long, value_name = "S")]
    pub settle: Option<f64>,
}

/// The plateaus of a data file, and text describing how they were found.
#[derive(Debug)]
pub struct Plateaus {
    #[allow(dead_code)]
    pub kind: DataKind,
    pub plateaus: Vec<Plateau>,
    /// What was read and chosen (columns, assignment report...), for stderr or stdout.
    pub report: String,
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
    let kind = sniff_kind(path, label)?;
    match kind {
        DataKind::PlateauTable => {
            let plateaus = read_plateau_table(path, plan)?;
            let report = format!("{}: {}, {} plateaus\n", path.display(), kind.describe(), plateaus.len());
            Ok(Plateaus { kind, plateaus, report })
        }
        DataKind::Labelled => labelled(path, plan, read, label.unwrap_or_default(), quiet),
        DataKind::Raw => detect_and_assign(path, plan, read, detect, quiet),
    }
}

pub fn read_plateau_table(path: &Path, plan: &Plan) -> CliResult<Vec<Plateau>> {
    let _text = read_text(path)?;
    let _ = plan;
    Err(Failure::input(format!("{}: plateau tables cannot be read by this build yet", path.display())))
}

fn labelled(path: &Path, plan: &Plan, read: &ReadArgs, label: &str, quiet: bool) -> CliResult<Plateaus> {
    let _ = (plan, read, label, quiet);
    Err(Failure::input(format!("{}: labelled logs cannot be read by this build yet", path.display())))
}

/// A raw log: detection and assignment in one streaming pass.
pub fn detect_and_assign(
    path: &Path,
    plan: &Plan,
    read: &ReadArgs,
    detect: &DetectArgs,
    quiet: bool,
) -> CliResult<Plateaus> {
    let _ = (plan, read, detect, quiet);
    Err(Failure::input(format!("{}: plateau detection is not in this build yet", path.display())))
}

/// The plateau table CSV of `plateaus`.
pub fn plateau_table_text(plan: &Plan, plateaus: &[Plateau]) -> CliResult<String> {
    let _ = (plan, plateaus);
    Err(Failure::input("writing plateau tables is not in this build yet"))
}
