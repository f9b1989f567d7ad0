//! `accelcal noise`: the overlapping Allan deviation and the IEEE 952 / 1293 noise terms of a static
//! record: the whole log (`--whole`), the times given (`--from`, `--to`), or else the longest plateau
//! the core's detector finds. With a calibration, the same in g of the compensated inputs.

use crate::failure::{CliResult, Failure, InFile};
use crate::input::{ReadArgs, load_calibration, stream_raw};
use crate::output::{note, print, write_file};
use accelcal::export::format::significant;
use accelcal::export::noise_report::noise_report_html;
use accelcal::formats::noise_json::{term_units, write_noise_json};
use accelcal::noise::{NoiseInterval, NoiseLog, NoiseReport, channel_names};
use std::fmt::Write;
use std::path::PathBuf;

/// The unit written for the log's own channels, which the log does not name.
const LOG_UNIT: &str = "output";

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The raw log (static, or with a static part).
    #[arg(value_name = "LOG")]
    pub raw: PathBuf,
    /// Print the JSON (`{"channels": [{"name", "tau_s", "adev", "adev_low", "adev_high", "terms"}]}`).
    #[arg(long)]
    pub json: bool,
    /// Write the HTML report with the log-log Allan plot to this file.
    #[arg(long, short = 'o', value_name = "REPORT.html")]
    pub output: Option<PathBuf>,
    /// Start of the static interval (s, log time).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub from: Option<f64>,
    /// End of the static interval (s, log time).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// The whole log is static: analyse every sample.
    #[arg(long, conflicts_with_all = ["from", "to"])]
    pub whole: bool,
    /// A calibration: also the noise of the compensated inputs, in g.
    #[arg(long, value_name = "CAL.json")]
    pub calibration: Option<PathBuf>,
    /// No notes or progress on stderr.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    #[command(flatten)]
    pub read: ReadArgs,
}

pub fn run(args: &Args) -> CliResult {
    args.read.validate()?;
    for (flag, value) in [("--from", args.from), ("--to", args.to)] {
        if let Some(v) = value
            && !v.is_finite()
        {
            return Err(Failure::input(format!("{flag}: expected a number of seconds, got {v}")));
        }
    }
    if let (Some(from), Some(to)) = (args.from, args.to)
        && from >= to
    {
        return Err(Failure::input(format!("--from ({from} s) must be before --to ({to} s)")));
    }
    let calibration = args.calibration.as_ref().map(|path| load_calibration(path, None)).transpose()?;
    let interval = NoiseInterval::chosen(args.whole, args.from, args.to);
    let mut log = NoiseLog::new(interval, args.read.rate)
        .map_err(|error| Failure::input(format!("{error} (--rate)")))?;
    let header = stream_raw(&args.raw, args.read.options(None)?, args.quiet, |block| {
        log.push(block).in_file(&args.raw)
    })?;
    let names = channel_names(&header);
    let unit = calibration.as_ref().map_or(LOG_UNIT.to_string(), |c| c.output_unit.clone());
    let source = crate::input::file_name(&args.raw);
    let report = log
        .finish(&source, &names, &unit, calibration.as_ref())
        .map_err(|error| Failure::input(format!("{}: {}", args.raw.display(), flags(&error.to_string()))))?;
    if args.json {
        print(&write_noise_json(&report))?;
    } else {
        print(&text_report(&report))?;
    }
    if let Some(path) = &args.output {
        write_file(path, noise_report_html(&report).as_bytes())?;
        note(args.quiet, &format!("wrote {}", path.display()));
    }
    Ok(())
}

/// The core's words for the analysis' parameters in the CLI's flags.
fn flags(message: &str) -> String {
    message
        .replace(
            "analyse the whole log (a static log) or give the interval's times",
            "give --whole for a static log, or --from and --to",
        )
        .replace("no rate was given", "no --rate was given")
        .replace("give the rate", "give --rate")
}

/// The report for people: the interval, then per channel the terms and the deviation per τ.
fn text_report(report: &NoiseReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {}, samples {}..{} ({} s to {} s) at {} Hz",
        report.source,
        report.basis.name(),
        report.first_sample,
        report.first_sample + report.samples,
        significant(report.start_s, 6),
        significant(report.end_s, 6),
        significant(report.rate_hz, 6)
    );
    for channel in &report.channels {
        let terms = &channel.noise.terms;
        let units = term_units(&channel.unit);
        let _ = writeln!(out, "\n{} ({})", channel.name, channel.unit);
        let term = |t: &Option<accelcal::noise::NoiseTerm>, unit: &str| match t {
            Some(t) => format!(
                "{} ± {} {unit} (95 %: {} to {})",
                significant(t.value, 4),
                significant(t.uncertainty, 2),
                significant(t.low, 4),
                significant(t.high, 4)
            ),
            None => "not resolved".to_string(),
        };
        let _ = writeln!(out, "  velocity random walk N: {}", term(&terms.velocity_random_walk, &units[0]));
        if let Some(b) = &terms.bias_instability {
            let _ = writeln!(
                out,
                "  bias instability B: {}{} {} at τ = {} s (95 %: {} to {})",
                if b.floor_reached { "" } else { "at most " },
                significant(b.value, 4),
                units[1],
                significant(b.tau_s, 4),
                significant(b.low, 4),
                significant(b.high, 4)
            );
        }
        let _ = writeln!(out, "  rate random walk K: {}", term(&terms.rate_random_walk, &units[2]));
        let _ = writeln!(out, "  {:>12}  {:>12}  {:>12}  {:>12}", "tau_s", "adev", "low_95", "high_95");
        for p in &channel.noise.allan.points {
            let _ = writeln!(
                out,
                "  {:>12}  {:>12}  {:>12}  {:>12}",
                significant(p.tau_s, 5),
                significant(p.adev, 5),
                significant(p.adev_low, 5),
                significant(p.adev_high, 5)
            );
        }
    }
    out
}
