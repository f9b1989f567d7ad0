//! `accelcal noise`: the overlapping Allan deviation and the IEEE 952 / 1293 noise terms of a static
//! record: the whole log (`--whole`), the times given (`--from`, `--to`), or else the longest plateau
//! the core's detector finds. With a calibration, the same in g of the compensated inputs.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use crate::failure::{CliResult, Failure, InFile};
use crate::input::{ReadArgs, load_calibration, stream_raw};
use crate::output::{note, print, write_file};
use accelcal::export::format::significant;
use accelcal::export::noise_report::noise_report_html;
use accelcal::formats::noise_json::{term_units, write_noise_json};
use accelcal::noise::{IntervalBasis, NamedNoise, NoiseReport, analyse, longest_static};
use accelcal::raw::detect::{DetectOptions, Detector};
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
    let given = args.from.is_some() || args.to.is_some();
    let detect = !args.whole && !given;
    let mut detector = Detector::new(DetectOptions { rate_hz: args.read.rate, ..DetectOptions::default() })
        .map_err(|error| Failure::input(format!("{error} (--rate)")))?;
    let mut time: Vec<f64> = Vec::new();
    let mut channels: [Vec<f64>; 3] = Default::default();
    let mut timed = true;
    let header = stream_raw(&args.raw, args.read.options(None)?, args.quiet, |block| {
        if detect {
            detector.push(block).in_file(&args.raw)?;
        }
        timed &= block.time_s.len() == block.len();
        if timed {
            time.extend_from_slice(&block.time_s);
        }
        for c in 0..3 {
            channels[c].extend_from_slice(&block.channels[c]);
        }
        Ok(())
    })?;
    let n = channels[0].len();
    let time_of = |i: usize| -> Option<f64> {
        if timed && time.len() == n {
            time.get(i).copied()
        } else {
            args.read.rate.map(|rate| i as f64 / rate)
        }
    };
    let (basis, start, end) = if args.whole {
        (IntervalBasis::WholeLog, 0, n)
    } else if given {
        if time_of(0).is_none() {
            return Err(Failure::input(format!(
                "{}: --from/--to need times: the log has no time column; give --rate",
                args.raw.display()
            )));
        }
        let from = args.from.unwrap_or(f64::NEG_INFINITY);
        let to = args.to.unwrap_or(f64::INFINITY);
        let start = (0..n).find(|&i| time_of(i).is_some_and(|t| t >= from)).unwrap_or(n);
        let end = (start..n).find(|&i| time_of(i).is_some_and(|t| t > to)).unwrap_or(n);
        (IntervalBasis::Given, start, end)
    } else {
        let detection = detector.finish().in_file(&args.raw)?;
        match longest_static(&detection) {
            Some(plateau) => (IntervalBasis::LongestStatic, plateau.start as usize, plateau.end as usize),
            None => {
                return Err(Failure::input(format!(
                    "{}: no static interval found; give --whole for a static log, or --from and --to",
                    args.raw.display()
                )));
            }
        }
    };
    let samples = end.saturating_sub(start);
    let (start_s, end_s) = match (time_of(start), time_of(end.max(1) - 1)) {
        (Some(a), Some(b)) => (a, b),
        _ => {
            return Err(Failure::input(format!(
                "{}: the Allan deviation needs a rate: the log has no time column; give --rate",
                args.raw.display()
            )));
        }
    };
    let rate_hz = match args.read.rate {
        Some(rate) => rate,
        None if samples > 1 && end_s > start_s => (samples - 1) as f64 / (end_s - start_s),
        None => {
            return Err(Failure::input(format!(
                "{}: the interval's times do not give a rate; give --rate",
                args.raw.display()
            )));
        }
    };
    let names: Vec<String> = (0..3)
        .map(|c| {
            header.column_names.get(header.channels[c]).cloned().unwrap_or_else(|| format!("channel {c}"))
        })
        .collect();
    let unit = calibration.as_ref().map_or(LOG_UNIT.to_string(), |c| c.output_unit.clone());
    let mut analysed = Vec::new();
    for c in 0..3 {
        let noise = analyse(&channels[c][start..end], rate_hz)
            .map_err(|error| Failure::input(format!("{}: {}: {error}", args.raw.display(), names[c])))?;
        analysed.push(NamedNoise { name: names[c].clone(), unit: unit.clone(), noise });
    }
    if let Some(calibration) = &calibration {
        let inverse = calibration.model.inverse_matrix().map_err(|error| {
            Failure::input(format!(
                "{}: {error}",
                args.calibration.as_ref().map_or(String::new(), |p| p.display().to_string())
            ))
        })?;
        let mut inputs: [Vec<f64>; 3] = Default::default();
        for i in start..end {
            let u = [channels[0][i], channels[1][i], channels[2][i]];
            let a = calibration.model.compensate_with_inverse(&inverse, u).in_file(&args.raw)?;
            for c in 0..3 {
                inputs[c].push(a[c]);
            }
        }
        for c in 0..3 {
            let noise = analyse(&inputs[c], rate_hz).in_file(&args.raw)?;
            let name = format!("a{}", accelcal::AXIS_NAMES[c]);
            analysed.push(NamedNoise { name, unit: "g".to_string(), noise });
        }
    }
    let report = NoiseReport {
        source: crate::input::file_name(&args.raw),
        basis,
        first_sample: start as u64,
        samples: samples as u64,
        start_s,
        end_s,
        rate_hz,
        channels: analysed,
    };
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
