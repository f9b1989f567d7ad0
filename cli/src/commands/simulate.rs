//! `accelcal simulate`: a seeded virtual sensor run through a plan into a raw log, streamed to a file.

use crate::checks::{each_given, non_negative, number, positive, with_flags};
use crate::failure::{CliResult, Failure, InFile};
use crate::input::{PlanArgs, load_calibration, read_text};
use crate::output::{note, write_file};
use crate::progress::count_bar;
use accelcal::formats::calibration_json::read_calibration_record;
use accelcal::formats::truth_json::write_truth_json;
use accelcal::raw::SampleBlock;
use accelcal::simulate::{SimulationSettings, TemperatureProfile, ThermalSimulation, csv};
use std::fs::File;
use std::io::Write;
use std::path::PathBuf;

/// Samples per block handed from the simulator to the writer.
const BLOCK_SAMPLES: usize = 1 << 16;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub plan: PlanArgs,
    /// The raw log to write (CSV: t,ux,uy,uz).
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: PathBuf,
    /// Also write what was simulated (model, noise, where each step's hold lies) as JSON.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// Seed of every random draw (0 to 2^64 − 1); the same seed gives the same file.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: i128,
    /// Sample rate (Hz, > 0).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Duration of each steady set point and of each at-rest step (s, > 0).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub hold: Option<f64>,
    /// White noise per channel (output unit, standard deviation, ≥ 0).
    #[arg(long, value_name = "STD", allow_negative_numbers = true)]
    pub noise: Option<f64>,
    /// A logger's first-order low-pass filter on the white noise: AR(1) coefficient in [0, 1); the
    /// σ of a sample stays --noise.
    #[arg(long, value_name = "PHI", allow_negative_numbers = true)]
    pub low_pass: Option<f64>,
    /// Flicker (bias instability) noise: σ of each of 16 first-order components with time constants
    /// of 1 to 32768 samples (output unit, ≥ 0).
    #[arg(long, value_name = "STD", allow_negative_numbers = true)]
    pub flicker: Option<f64>,
    /// Random walk of the bias (output unit per √hour, ≥ 0).
    #[arg(long, value_name = "PER_SQRT_HOUR", allow_negative_numbers = true)]
    pub random_walk: Option<f64>,
    /// Simulate this calibration's sensor instead of the paper's Table 2 sensor (with its K2).
    #[arg(long, value_name = "CAL.json")]
    pub sensor: Option<PathBuf>,
    /// Leave out the second-order terms of the simulated sensor.
    #[arg(long)]
    pub linear: bool,
    /// Write no time column.
    #[arg(long)]
    pub no_time: bool,
    /// Simulate the thermal model of this calibration (made with `calibrate --thermal`): every
    /// parameter follows its polynomial in temperature, and a temperature_c column is written. Needs
    /// --temperature-steps or --temperature-ramp.
    #[arg(long, value_name = "CAL.json")]
    pub thermal_sensor: Option<PathBuf>,
    /// One temperature (°C) per position of the plan, comma separated (the last holds for the rest).
    #[arg(long, value_name = "T1,T2,...", allow_hyphen_values = true)]
    pub temperature_steps: Option<String>,
    /// A linear temperature ramp over the whole log (°C).
    #[arg(long, value_name = "FROM,TO", allow_hyphen_values = true)]
    pub temperature_ramp: Option<String>,
    /// No notes or progress on stderr.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

/// The thermal sensor and temperature profile of `--thermal-sensor` and `--temperature-steps` or
/// `--temperature-ramp`.
fn thermal_simulation(args: &Args) -> CliResult<Option<ThermalSimulation>> {
    let numbers = |flag: &str, text: &str| -> CliResult<Vec<f64>> {
        text.split(',')
            .map(|part| {
                part.trim().parse::<f64>().ok().filter(|t| t.is_finite()).ok_or_else(|| {
                    Failure::input(format!("invalid {flag}: {part:?} is not a temperature in °C"))
                })
            })
            .collect()
    };
    let profile = match (&args.temperature_steps, &args.temperature_ramp) {
        (Some(_), Some(_)) => {
            return Err(Failure::input("give --temperature-steps or --temperature-ramp, not both"));
        }
        (Some(text), None) => Some(TemperatureProfile::Steps(numbers("--temperature-steps", text)?)),
        (None, Some(text)) => match numbers("--temperature-ramp", text)?.as_slice() {
            &[from_c, to_c] => Some(TemperatureProfile::Ramp { from_c, to_c }),
            _ => return Err(Failure::input("invalid --temperature-ramp: give FROM,TO in °C")),
        },
        (None, None) => None,
    };
    let Some(path) = &args.thermal_sensor else {
        if profile.is_some() {
            return Err(Failure::input("--temperature-steps and --temperature-ramp need --thermal-sensor"));
        }
        return Ok(None);
    };
    let Some(profile) = profile else {
        return Err(Failure::input("--thermal-sensor needs --temperature-steps or --temperature-ramp"));
    };
    let text = read_text(path)?;
    let (_, extras) = read_calibration_record(&text).in_file(path)?;
    let sensor = extras.thermal.ok_or_else(|| {
        Failure::input(format!(
            "{}: has no thermal model (make one with calibrate --thermal)",
            path.display()
        ))
    })?;
    Ok(Some(ThermalSimulation { sensor, profile }))
}

/// Core names of simulation parameters, and the flags that set them.
const SIMULATE_FLAGS: [(&str, &str); 9] = [
    ("low pass", "--low-pass"),
    ("flicker", "--flicker"),
    ("random walk", "--random-walk"),
    ("thermal sensor", "--thermal-sensor"),
    ("rate", "--rate"),
    ("hold", "--hold"),
    ("rest", "--hold"),
    ("noise", "--noise"),
    ("durations", "--hold and --rate"),
];

pub fn run(args: &Args) -> CliResult {
    each_given(&[("--hold", args.hold)], |flag, value| positive(flag, value, "s"))?;
    each_given(
        &[("--noise", args.noise), ("--flicker", args.flicker), ("--random-walk", args.random_walk)],
        |flag, value| non_negative(flag, value, ""),
    )?;
    let seed = u64::try_from(args.seed).map_err(|_| {
        Failure::input(format!(
            "invalid --seed: must be an integer from 0 to {}, got {}",
            u64::MAX,
            args.seed
        ))
    })?;
    let plan = args.plan.load()?;
    let settings = SimulationSettings {
        model: match &args.sensor {
            Some(path) => Some(load_calibration(path, args.plan.gravity)?.model),
            None => None,
        },
        linear: args.linear,
        seed,
        rate_hz: args.rate,
        hold_s: args.hold,
        noise_std: args.noise.map(|n| [n; 3]),
        low_pass: args.low_pass,
        flicker: args.flicker,
        random_walk: args.random_walk,
        time_column: !args.no_time,
        thermal: thermal_simulation(args)?,
    };
    // A free plan has no positions: a hand-held session in random orientations instead.
    let mut simulation =
        settings.simulate(&plan).map_err(|error| with_flags(error, &SIMULATE_FLAGS, "simulate: "))?;
    let (time_column, temperature_column) = simulation.columns();
    let total = simulation.total_samples();
    let mut file = File::create(&args.output).map_err(|error| Failure::io(&args.output, "create", error))?;
    let bar = count_bar(total, args.quiet, "simulating");
    let mut out = Vec::with_capacity(BLOCK_SAMPLES * 48);
    out.extend_from_slice(csv::header_with_temperature(time_column, temperature_column).as_bytes());
    let mut block = SampleBlock::default();
    while simulation.fill_block(&mut block, BLOCK_SAMPLES) {
        csv::write_block(&mut out, &block, time_column);
        file.write_all(&out).map_err(|error| Failure::io(&args.output, "write", error))?;
        out.clear();
        bar.inc(block.len() as u64);
    }
    file.write_all(&out)
        .and_then(|()| file.flush())
        .map_err(|error| Failure::io(&args.output, "write", error))?;
    bar.finish_and_clear();
    let truth = simulation.truth();
    if let Some(path) = &args.truth {
        write_file(path, write_truth_json(&truth).as_bytes())?;
    }
    note(
        args.quiet,
        &format!(
            "wrote {}: {total} samples at {} Hz ({:.1} s), plan {}, {} steps, seed {}",
            args.output.display(),
            number(simulation.rate_hz()),
            total as f64 / simulation.rate_hz(),
            plan.name,
            truth.segments.len(),
            seed
        ),
    );
    Ok(())
}
