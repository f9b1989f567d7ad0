//! `accelcal detect`: plateaus of a raw log, assigned to the plan; the report, and the plateau table.

use crate::failure::CliResult;
use crate::input::PlanArgs;
use crate::output::{note, print, write_file};
use crate::pipeline::{LogArgs, detect_and_assign, plateau_table_text};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The raw log.
    #[arg(value_name = "RAW")]
    pub raw: PathBuf,
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Write the plateau table (position,set_g,ux,uy,uz,n,sx,sy,sz) to this file.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub log: LogArgs,
}

pub fn run(args: &Args) -> CliResult {
    args.log.validate()?;
    let spec = args.plan.spec(None)?;
    let found = detect_and_assign(&args.raw, &spec, &args.log.read, &args.log.detect, args.log.quiet)?;
    let plan = &found.data.plan;
    found.warn(args.log.quiet);
    // The report is printed even when the log does not fit its plan: it shows what was found.
    print(&found.report)?;
    found.accept(&args.raw)?;
    if let Some(path) = &args.output {
        write_file(path, plateau_table_text(plan, &found.data.plateaus)?.as_bytes())?;
        note(args.log.quiet, &format!("wrote {} ({} plateaus)", path.display(), found.data.plateaus.len()));
    }
    Ok(())
}
