//! The `accelcal` command line: calibrate tri-axial accelerometers from plateau tables, labelled logs
//! or raw logger files; detect plateaus; evaluate and apply calibrations; simulate campaigns.
//!
//! Exit codes: 0 success, 1 bad input (the message names the file and the line and column, or the
//! parameter), 2 usage.

use accelcal_cli::commands;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

// An allocator that keeps freed pages for reuse: with the system's, every large buffer of every file
// went back to the kernel and was faulted in and zeroed again for the next (a batch of small logs
// spent a third of its time there).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Debug, Parser)]
#[command(
    name = "accelcal",
    version,
    about = "Calibration workbench for tri-axial accelerometers (centrifuge and gravity-field methods)",
    long_about = "Calibration workbench for tri-axial accelerometers: the 12-position centrifuge method of \
                  Zhang et al. (2022), a joint weighted least-squares fit, and gravity-field (tumble) \
                  methods. Data may be a plateau table, a labelled log or a raw logger file.",
    propagate_version = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// Parsed once per run: the size of the largest command's arguments does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
enum Command {
    /// Fit a calibration from a plateau table, a labelled log or a raw log.
    Calibrate(commands::calibrate::Args),
    /// Find the steady plateaus of a raw log and assign them to the plan's steps.
    Detect(commands::detect::Args),
    /// Compare calibrations on a data set with known inputs (the paper's Table 4).
    Evaluate(commands::evaluate::Args),
    /// Turn a raw log's outputs into inputs in g with a calibration.
    Compensate(commands::compensate::Args),
    /// Simulate a calibration campaign into a raw log.
    Simulate(commands::simulate::Args),
    /// List, show or check plans.
    Plan(commands::plan::Args),
    /// Convert a calibration to other formats (imucal JSON, C header, HTML report).
    Export(commands::export::Args),
    /// Calibrate many files, each on its own, in parallel; one summary line per file.
    Batch(commands::batch::BatchArgs),
    /// The calibration record store: add, list, show, verify, export, and a static site of it.
    History(commands::history::Args),
    /// Allan deviation and noise terms (IEEE 952 / 1293) of a static record.
    Noise(commands::noise::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Calibrate(args) => commands::calibrate::run(args),
        Command::Detect(args) => commands::detect::run(args),
        Command::Evaluate(args) => commands::evaluate::run(args),
        Command::Compensate(args) => commands::compensate::run(args),
        Command::Simulate(args) => commands::simulate::run(args),
        Command::Plan(args) => commands::plan::run(args),
        Command::Export(args) => commands::export::run(args),
        Command::History(args) => commands::history::run(args),
        Command::Batch(args) => commands::batch::run(args),
        Command::Noise(args) => commands::noise::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("accelcal: error: {failure}");
            ExitCode::from(failure.code)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    #[test]
    fn command_line_is_consistent() {
        Cli::command().debug_assert();
    }
}
