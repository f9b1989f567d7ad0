//! `accelcal compensate`: a raw log of any size through a calibration into inputs in g, streamed.

use crate::failure::{CliResult, Failure};
use crate::input::{ReadArgs, check_gravity, load_calibration, stream_raw};
use crate::output::note;
use accelcal::export::compensated_csv::CompensatedCsvWriter;
use std::fs::File;
use std::io::{BufWriter, Write};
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
    let mut writer = CompensatedCsvWriter::new(&calibration)
        .map_err(|error| Failure::input(format!("{}: {error}", args.calibration.display())))?;
    let options = args.read.options(None)?;
    let file = File::create(&args.output).map_err(|error| Failure::io(&args.output, "create", error))?;
    let mut file = BufWriter::with_capacity(1 << 20, file);
    let mut out = Vec::new();
    let header = stream_raw(&args.input, options, args.quiet, |block| {
        // Slices keep the text buffer small whatever the block size.
        for start in (0..block.len()).step_by(SLICE_SAMPLES) {
            writer
                .write_rows(block, start, start + SLICE_SAMPLES, &mut out)
                .map_err(|error| Failure::input(format!("{}: {error}", args.input.display())))?;
            file.write_all(&out).map_err(|error| Failure::io(&args.output, "write", error))?;
            out.clear();
        }
        Ok(())
    })?;
    writer.finish(&mut out);
    file.write_all(&out)
        .and_then(|()| file.flush())
        .map_err(|error| Failure::io(&args.output, "write", error))?;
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
