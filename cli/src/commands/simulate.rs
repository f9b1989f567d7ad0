//! `accelcal simulate`: a seeded virtual sensor run through a plan into a raw log, streamed to a file.

use crate::checks::{each_given, non_negative, number, positive, with_flags};
use crate::failure::{CliResult, Failure, InFile};
use crate::input::{PlanArgs, load_calibration, read_text};
use crate::output::{note, write_file};
use crate::progress::count_bar;
use accelcal::formats::calibration_json::read_calibration_record;
use accelcal::formats::truth_json::write_truth_json;
use accelcal::raw::SampleBlock;
use accelcal::simulate::handheld::{Handheld, HandheldConfig};
use accelcal::simulate::{Simulation, SimulationConfig, TemperatureProfile, ThermalSimulation, Truth, csv};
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

/// A centrifuge or tumble campaign, or a hand-held session for a free plan.
enum Source {
    Campaign(Box<Simulation>),
    Handheld(Box<Handheld>),
}

impl Source {
    fn total_samples(&self) -> u64 {
        match self {
            Source::Campaign(s) => s.total_samples(),
            Source::Handheld(s) => s.total_samples(),
        }
    }

    fn rate_hz(&self) -> f64 {
        match self {
            Source::Campaign(s) => s.config().rate_hz,
            Source::Handheld(s) => s.config().rate_hz,
        }
    }

    fn fill_block(&mut self, block: &mut SampleBlock, max_samples: usize) -> bool {
        match self {
            Source::Campaign(s) => s.fill_block(block, max_samples),
            Source::Handheld(s) => s.fill_block(block, max_samples),
        }
    }

    fn truth(&self) -> Truth {
        match self {
            Source::Campaign(s) => s.truth(),
            Source::Handheld(s) => s.truth(),
        }
    }
}

/// Core names of simulation parameters, and the flags that set them.
const SIMULATE_FLAGS: [(&str, &str); 7] = [
    ("low pass", "--low-pass"),
    ("flicker", "--flicker"),
    ("rate", "--rate"),
    ("hold", "--hold"),
    ("rest", "--hold"),
    ("noise", "--noise"),
    ("durations", "--hold and --rate"),
];

pub fn run(args: &Args) -> CliResult {
    if let Some(rate) = args.rate {
        accelcal::limits::check_rate("rate", rate)
            .map_err(|error| with_flags(error, &[("rate", "--rate")], ""))?;
    }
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
    let mut config = SimulationConfig { seed, time_column: !args.no_time, ..SimulationConfig::default() };
    if let Some(path) = &args.sensor {
        config.model = load_calibration(path, args.plan.gravity)?.model;
    }
    if args.linear {
        config.model.second_order = None;
    }
    config.thermal = thermal_simulation(args)?;
    if config.thermal.is_some() && plan.is_free() {
        return Err(Failure::input(
            "--thermal-sensor applies to centrifuge and tumble campaigns, not to a free plan",
        ));
    }
    if let Some(rate) = args.rate {
        config.rate_hz = rate;
    }
    if let Some(hold) = args.hold {
        config.hold_s = hold;
        config.rest_s = hold;
    }
    if let Some(noise) = args.noise {
        config.noise_std = [noise; 3];
    }
    if let Some(phi) = args.low_pass {
        config.noise_low_pass = phi;
    }
    if let Some(flicker) = args.flicker {
        config.flicker_std = [flicker; 3];
    }
    if let Some(walk) = args.random_walk {
        config.bias_walk_per_sqrt_hour = [walk; 3];
    }
    if plan.is_free() && (args.low_pass.is_some() || args.flicker.is_some() || args.random_walk.is_some()) {
        return Err(Failure::input(
            "--low-pass, --flicker and --random-walk apply to centrifuge and tumble campaigns, not to a free plan's \
             hand-held session",
        ));
    }
    // A free plan has no positions: a hand-held session in random orientations instead.
    let mut simulation = if plan.is_free() {
        let handheld = HandheldConfig {
            model: config.model.clone(),
            noise_std: args.noise.map_or(HandheldConfig::default().noise_std, |n| [n; 3]),
            rate_hz: args.rate.unwrap_or(HandheldConfig::default().rate_hz),
            hold_s: args.hold.unwrap_or(HandheldConfig::default().hold_s),
            seed,
            time_column: config.time_column,
            ..HandheldConfig::default()
        };
        Source::Handheld(Box::new(
            Handheld::new(&handheld).map_err(|error| with_flags(error, &SIMULATE_FLAGS, "simulate: "))?,
        ))
    } else {
        Source::Campaign(Box::new(
            Simulation::new(&plan, &config)
                .map_err(|error| with_flags(error, &SIMULATE_FLAGS, "simulate: "))?,
        ))
    };
    let config = SimulationConfig { rate_hz: simulation.rate_hz(), ..config };
    let total = simulation.total_samples();
    let mut file = File::create(&args.output).map_err(|error| Failure::io(&args.output, "create", error))?;
    let bar = count_bar(total, args.quiet, "simulating");
    let mut out = Vec::with_capacity(BLOCK_SAMPLES * 48);
    out.extend_from_slice(
        csv::header_with_temperature(config.time_column, config.thermal.is_some()).as_bytes(),
    );
    let mut block = SampleBlock::default();
    while simulation.fill_block(&mut block, BLOCK_SAMPLES) {
        csv::write_block(&mut out, &block, config.time_column);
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
            number(config.rate_hz),
            total as f64 / config.rate_hz,
            plan.name,
            truth.segments.len(),
            config.seed
        ),
    );
    Ok(())
}
