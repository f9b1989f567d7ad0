//! `accelcal evaluate`: compensated inputs and errors of one or more calibrations (the paper's Table 4).

use crate::failure::{CliResult, Failure};
use crate::input::{PlanArgs, ReadArgs, load_calibration};
use crate::output::note;
use crate::pipeline::{DetectArgs, plateaus_of};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Data with known inputs: a plateau table, labelled log (with --label) or raw log.
    #[arg(value_name = "DATA")]
    pub data: PathBuf,
    /// One or more calibrations (accelcal's JSON or imucal's), shown side by side.
    #[arg(value_name = "CAL.json", required = true)]
    pub calibrations: Vec<PathBuf>,
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Column naming each sample's position (a labelled log).
    #[arg(long, value_name = "COL")]
    pub label: Option<String>,
    #[command(flatten)]
    pub read: ReadArgs,
    #[command(flatten)]
    pub detect: DetectArgs,
    /// No notes or progress on stderr.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

pub fn run(args: &Args) -> CliResult {
    let plan = args.plan.load()?;
    let calibrations = args
        .calibrations
        .iter()
        .map(|path| load_calibration(path, args.plan.gravity))
        .collect::<CliResult<Vec<_>>>()?;
    let found = plateaus_of(&args.data, &plan, &args.read, args.label.as_deref(), &args.detect, args.quiet)?;
    note(args.quiet, &found.report);
    let _ = calibrations;
    Err(Failure::input("evaluate is not in this build yet"))
}
