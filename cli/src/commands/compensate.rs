//! `accelcal compensate`: a raw log of any size through a calibration into inputs in g, streamed.

use crate::checks::with_flags;
use crate::failure::{CliResult, Failure, InFile};
use crate::input::{ReadArgs, check_gravity, load_calibration, read_text, stream_raw};
use crate::output::note;
use accelcal::export::compensated_csv::CompensatedCsvWriter;
use accelcal::raw::reader::{RawReader, ReadOptions};
use std::fs::File;
use std::io::{BufRead, Read};
use std::io::{BufWriter, Write};
use std::path::Path;
use std::path::PathBuf;

/// Samples compensated between two writes of the output.
const SLICE_SAMPLES: usize = 1 << 15;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The calibration: accelcal's JSON, or imucal's calibration JSON.
    #[arg(value_name = "CAL.json")]
    pub calibration: PathBuf,
    /// The raw log to compensate.
    #[arg(value_name = "IN.csv")]
    pub input: PathBuf,
    /// Where to write `t,ax,ay,az` (g).
    #[arg(long, short = 'o', value_name = "OUT.csv")]
    pub output: PathBuf,
    /// Gravity (m/s²) for an imucal calibration, which does not record it (default 9.81).
    #[arg(long, value_name = "M_S2", allow_negative_numbers = true)]
    pub gravity: Option<f64>,
    /// The log's temperature (°C) for a calibration with a thermal model, when the log has no
    /// temperature column.
    #[arg(long, value_name = "C", allow_negative_numbers = true)]
    pub temperature: Option<f64>,
    /// No notes or progress on stderr.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    #[command(flatten)]
    pub read: ReadArgs,
}

pub fn run(args: &Args) -> CliResult {
    if let Some(gravity) = args.gravity {
        check_gravity(gravity)?;
    }
    args.read.validate()?;
    let calibration = load_calibration(&args.calibration, args.gravity)?;
    let thermal = thermal_model(&args.calibration)?;
    let mut writer = match &thermal {
        Some(thermal) => CompensatedCsvWriter::thermal(&calibration, thermal, args.temperature)
            .map_err(|error| with_flags(error, &[("temperature", "--temperature")], ""))?,
        None if args.temperature.is_some() => {
            return Err(Failure::input(format!(
                "--temperature has no effect: {} has no thermal model",
                args.calibration.display()
            )));
        }
        None => CompensatedCsvWriter::new(&calibration)
            .map_err(|error| Failure::input(format!("{}: {error}", args.calibration.display())))?,
    };
    let options = args.read.options(None)?;
    let reading = options.clone();
    // The first sample that cannot be compensated (0-based) and why.
    let mut failed: Option<(u64, String)> = None;
    let file = File::create(&args.output).map_err(|error| Failure::io(&args.output, "create", error))?;
    let mut file = BufWriter::with_capacity(1 << 20, file);
    let mut out = Vec::new();
    let streamed = stream_raw(&args.input, options, args.quiet, |block| {
        // Slices keep the text buffer small whatever the block size.
        for start in (0..block.len()).step_by(SLICE_SAMPLES) {
            writer.write_rows(block, start, start + SLICE_SAMPLES, &mut out).map_err(|error| {
                let message = error.to_string();
                match split_sample(&message) {
                    Some((sample, reason)) => failed = Some((sample, reason.to_string())),
                    None => failed = Some((u64::MAX, message)),
                }
                Failure::input(String::new())
            })?;
            file.write_all(&out).map_err(|error| Failure::io(&args.output, "write", error))?;
            out.clear();
        }
        Ok(())
    });
    let header = match (streamed, failed) {
        (Ok(header), None) => header,
        (_, Some((sample, reason))) => {
            drop(file);
            return Err(Failure::input(sample_failure(&args.input, &reading, sample, &reason)));
        }
        (Err(failure), None) => return Err(failure),
    };
    writer.finish(&mut out);
    file.write_all(&out)
        .and_then(|()| file.flush())
        .map_err(|error| Failure::io(&args.output, "write", error))?;
    if let Some(warning) = writer.warning() {
        eprintln!("warning: {}: {warning}", args.input.display());
    }
    let names = header.channel_names();
    note(
        args.quiet,
        &format!(
            "wrote {}: {} samples compensated (channels {}, {}, {}: {})",
            args.output.display(),
            writer.rows(),
            names[0],
            names[1],
            names[2],
            header.channel_reason
        ),
    );
    Ok(())
}

/// The thermal model of an accelcal calibration JSON, if it has one (an imucal file has none).
fn thermal_model(path: &Path) -> CliResult<Option<accelcal::solve::thermal::ThermalModel>> {
    let text = read_text(path)?;
    if !text.contains("\"thermal\"") {
        return Ok(None);
    }
    let (_, extras) = accelcal::formats::calibration_json::read_calibration_record(&text).in_file(path)?;
    Ok(extras.thermal)
}

/// The core's `sample N (counted from 0): reason` as `(N, reason)`.
fn split_sample(message: &str) -> Option<(u64, &str)> {
    let rest = message.strip_prefix("sample ")?;
    let (number, reason) = rest.split_once(" (counted from 0): ")?;
    Some((number.parse().ok()?, reason))
}

/// `path: sample N (counting from 1), line L: reason`; the line is left out when it cannot be found.
fn sample_failure(path: &Path, options: &ReadOptions, sample: u64, reason: &str) -> String {
    if sample == u64::MAX {
        return format!("{}: {reason}", path.display());
    }
    let line = line_of_sample(path, options, sample).map(|line| format!(", line {line}")).unwrap_or_default();
    format!("{}: sample {} (counting from 1){line}: {reason}", path.display(), sample + 1)
}

/// The 1-based line of the 0-based data row `sample`, counted as the reader counts: every line
/// break ends a line, blank and `#` comment lines hold no row, and a header line holds none.
fn line_of_sample(path: &Path, options: &ReadOptions, sample: u64) -> Option<u64> {
    let mut file = File::open(path).ok()?;
    let has_header = {
        let mut head = Vec::new();
        Read::take(&mut file, 2 << 20).read_to_end(&mut head).ok()?;
        let mut reader = RawReader::new(options.clone());
        reader.push(&head).ok()?;
        if reader.header().is_none() {
            reader.finish().ok()?;
        }
        reader.header()?.has_header
    };
    let file = File::open(path).ok()?;
    let mut lines = std::io::BufReader::with_capacity(1 << 20, file).split(b'\n');
    let mut rows_ahead = sample + u64::from(has_header);
    let mut number = 0u64;
    while let Some(Ok(mut line)) = lines.next() {
        number += 1;
        if number == 1 && line.starts_with(b"\xef\xbb\xbf") {
            line.drain(..3);
        }
        let blank_or_comment = line.iter().find(|b| !b.is_ascii_whitespace()).is_none_or(|&b| b == b'#');
        if blank_or_comment {
            continue;
        }
        if rows_ahead == 0 {
            return Some(number);
        }
        rows_ahead -= 1;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::split_sample;

    #[test]
    fn core_sample_messages_are_split() {
        assert_eq!(split_sample("sample 41 (counted from 0): singular"), Some((41, "singular")));
        assert_eq!(split_sample("the matrix is singular"), None);
    }
}
