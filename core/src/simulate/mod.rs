//! A seeded virtual sensor run through a plan into a raw time series.
//!
//! [`plateaus`] makes plateau tables straight from a model (for the solver checks); the rest of this
//! module makes raw logs with ramps, handling and noise:
//!
//! - [`SimulationConfig`] describes the sensor (a [`SensorModel`], white noise, an optional bias random
//!   walk) and the campaign timing (rate, hold, ramp, rest and handling durations).
//! - [`Simulation`] turns a plan into a schedule of phases and yields [`SampleBlock`]s of bounded size on
//!   demand, so a log of any length is produced in constant memory.
//! - [`handheld`] makes a hand-held session for the `free` plan: random orientations, tremor, settling.
//! - [`csv`] writes blocks as CSV text; [`Truth`] records what was simulated, for the truth JSON of
//!   [`crate::formats::truth_json`].
//!
//! Everything is seeded: the same configuration and plan give the same samples, bit for bit.

pub mod campaign;
pub mod csv;
pub mod handheld;
pub mod plateaus;
pub mod settings;

pub use campaign::{Phase, PhaseKind, Simulation};
pub use settings::{SimulatedLog, SimulationSettings};

use crate::raw::SampleBlock;
use crate::{SensorModel, Vec3};

/// Parameters of a simulated calibration campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationConfig {
    /// The sensor being calibrated.
    pub model: SensorModel,
    /// Standard deviation of the white noise per channel (output unit).
    pub noise_std: Vec3,
    /// Random walk of the bias per channel (output unit per √hour); zero for a stable sensor.
    pub bias_walk_per_sqrt_hour: Vec3,
    /// A logger's first-order low-pass filter on the white noise: AR(1) coefficient φ in [0, 1), the
    /// σ of a sample kept (`x_k = φ·x_{k−1} + √(1 − φ²)·σ·z_k`); 0 leaves the noise white.
    pub noise_low_pass: f64,
    /// Flicker (bias instability) noise per channel: the σ (output unit) of each of
    /// `FLICKER_COMPONENTS` first-order processes with time constants 1, 2, 4, … samples, whose sum has
    /// a 1/f spectrum between them (Keshner 1982); zero for none.
    pub flicker_std: Vec3,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Duration of each non-zero set point, and of each static position in the gravity field (s).
    pub hold_s: f64,
    /// Duration of a spin-up or spin-down between set points (s); ω follows a cosine ramp.
    pub ramp_s: f64,
    /// Duration of the at-rest step (0 g) of a centrifuge position (s).
    pub rest_s: f64,
    /// Rest after the final spin-down of a centrifuge position, before the handling (s). It makes an
    /// extra plateau that is not a plan step; 0 leaves it out.
    pub pause_s: f64,
    /// Handling between positions (s): random attitudes with vibration bursts.
    pub handling_s: f64,
    /// A short stop at a random attitude in the middle of each handling (s); 0 leaves it out. It makes a
    /// tilted plateau that matches no plan step.
    pub handling_stop_s: f64,
    /// Peak vibration during handling (g).
    pub vibration_g: f64,
    /// Include the tangential specific force `α·r` during spin-up and spin-down (on the axis that is
    /// neither radial nor vertical; the sign assumes a positive sense of rotation about the up axis).
    pub tangential: bool,
    /// Seed of every random draw.
    pub seed: u64,
    /// Write a time column.
    pub time_column: bool,
    /// A sensor that follows temperature, and the temperature the log runs through; it replaces
    /// `model` and writes a temperature column.
    pub thermal: Option<ThermalSimulation>,
}

/// The temperature of a simulated log.
#[derive(Debug, Clone, PartialEq)]
pub enum TemperatureProfile {
    /// One temperature (°C) per position of the plan, in its order (the last one holds for any
    /// further positions); the handling before a position is at its temperature.
    Steps(Vec<f64>),
    /// From `from_c` at the first sample to `to_c` at the last, linearly.
    Ramp { from_c: f64, to_c: f64 },
}

/// A thermal sensor (each parameter group a polynomial in `T − T_ref`, as a calibration's thermal
/// model states it) and the temperature profile it runs through.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalSimulation {
    pub sensor: crate::solve::thermal::ThermalModel,
    pub profile: TemperatureProfile,
}

/// The temperatures of the page's temperature example (°C), one per position of centrifuge12 (the last
/// holds for the rest), as the E2E's thermal log has them.
pub const EXAMPLE_TEMPERATURES_C: [f64; 5] = [-40.0, -10.0, 25.0, 55.0, 85.0];

/// The sensor of the page's temperature example: the paper's Table 2 sensor (linear) about 25 °C,
/// with biases that drift by 30, −25 and 20 µV/°C (about 1.4, −0.6 and 0.5 mg/°C) with a curvature
/// of 0.2, −0.15 and 0.1 µV/°C², and scale factors that change by −100 ppm/°C. Made up to show the
/// thermal fit, not a measured part.
pub fn example_thermal_sensor() -> crate::solve::thermal::ThermalModel {
    use crate::solve::thermal::{ChannelThermal, ThermalModel};
    let base = plateaus::table2_model();
    let slope = [3.0e-5, -2.5e-5, 2.0e-5];
    let curvature = [2.0e-7, -1.5e-7, 1.0e-7];
    let channel = |c: usize| {
        let mut terms = vec![(0, 0), (0, 1), (0, 2)];
        let mut values = vec![base.bias[c], slope[c], curvature[c]];
        for axis in 0..3 {
            terms.push((axis + 1, 0));
            values.push(base.matrix[c][axis]);
        }
        terms.push((c + 1, 1));
        values.push(-100e-6 * base.matrix[c][c]);
        let n = terms.len();
        ChannelThermal {
            terms,
            values,
            covariance: vec![vec![0.0; n]; n],
            chi2: 0.0,
            dof: 0,
            budget: Vec::new(),
        }
    };
    ThermalModel {
        reference_c: 25.0,
        range_c: (-40.0, 85.0),
        temperatures_c: EXAMPLE_TEMPERATURES_C.to_vec(),
        model: crate::calibration::ModelKind::Linear,
        degrees: [2, 1, 0, 0],
        channels: [channel(0), channel(1), channel(2)],
        weighted: false,
        adequate: true,
        selection: Vec::new(),
    }
}

/// The default simulated sensor: Zhang et al. (2022), Table 2, with the paper's second-order
/// coefficients (section 3), in V, V/g and V/g².
pub fn paper_sensor() -> SensorModel {
    SensorModel { second_order: Some(plateaus::second_order_paper()), ..plateaus::table2_model() }
}

impl Default for SimulationConfig {
    /// A short centrifuge campaign with the paper's sensor, 0.2 mV of noise at 1 kHz.
    fn default() -> SimulationConfig {
        SimulationConfig {
            model: paper_sensor(),
            noise_std: [0.0002; 3],
            bias_walk_per_sqrt_hour: [0.0; 3],
            noise_low_pass: 0.0,
            flicker_std: [0.0; 3],
            rate_hz: 1000.0,
            hold_s: 8.0,
            ramp_s: 4.0,
            rest_s: 8.0,
            pause_s: 3.0,
            handling_s: 12.0,
            handling_stop_s: 2.0,
            vibration_g: 0.3,
            tangential: true,
            seed: 1,
            time_column: true,
            thermal: None,
        }
    }
}

/// One plan step as simulated: where its steady hold lies in the log.
#[derive(Debug, Clone, PartialEq)]
pub struct TrueSegment {
    /// Index into `plan.positions`.
    pub position: usize,
    /// Set point (g).
    pub set_g: f64,
    /// First sample of the steady hold (inclusive).
    pub start: u64,
    /// One past the last sample of the hold.
    pub end: u64,
    /// Time of the first and last sample (s).
    pub start_time_s: f64,
    pub end_time_s: f64,
}

/// What a simulation made: enough to check a calibration against.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    pub plan_name: String,
    pub model: SensorModel,
    pub noise_std: Vec3,
    pub bias_walk_per_sqrt_hour: Vec3,
    pub rate_hz: f64,
    pub seed: u64,
    pub total_samples: u64,
    /// The steady holds of the plan's steps, in log order.
    pub segments: Vec<TrueSegment>,
}

impl Truth {
    /// What a log of `total_samples` at `rate_hz` holds, without a bias walk.
    pub(crate) fn new(
        plan_name: &str,
        model: &SensorModel,
        noise_std: Vec3,
        (rate_hz, total_samples): (f64, u64),
        seed: u64,
        segments: Vec<TrueSegment>,
    ) -> Truth {
        let plan_name = plan_name.to_string();
        let model = model.clone();
        Truth {
            plan_name,
            model,
            noise_std,
            bias_walk_per_sqrt_hour: [0.0; 3],
            rate_hz,
            seed,
            total_samples,
            segments,
        }
    }
}

impl TrueSegment {
    /// A hold of `len` samples from `start`, at `rate_hz`.
    pub(crate) fn hold(position: usize, set_g: f64, start: u64, len: u64, rate_hz: f64) -> TrueSegment {
        TrueSegment {
            position,
            set_g,
            start,
            end: start + len,
            start_time_s: start as f64 / rate_hz,
            end_time_s: (start + len).saturating_sub(1) as f64 / rate_hz,
        }
    }
}

/// A simulator's common settings: a rate within [`crate::limits::RATE_HZ`], each named value finite and ≥ 0 (else an error
/// naming it, saying it must be `what`), and white noise per channel finite and ≥ 0.
pub(crate) fn check_settings(
    rate_hz: f64,
    values: &[(&str, f64)],
    what: &str,
    noise_std: &Vec3,
) -> crate::Result<()> {
    crate::limits::check_rate("rate", rate_hz)?;
    if let Some((name, value)) = values.iter().find(|(_, value)| !(value.is_finite() && *value >= 0.0)) {
        return Err(crate::Error::invalid(*name, format!("must be {what}, got {value}")));
    }
    if !noise_std.iter().all(|s| s.is_finite() && *s >= 0.0) {
        return Err(crate::Error::invalid("noise", "must be finite and ≥ 0 per channel"));
    }
    Ok(())
}

/// A log's length: about `estimate` samples, fewer than `max_samples`, with a hold of at least one
/// sample (`hold_samples`).
pub(crate) fn check_length(estimate: f64, max_samples: f64, hold_samples: f64) -> crate::Result<()> {
    if !(estimate.is_finite() && estimate < max_samples) {
        return Err(crate::Error::invalid(
            "durations",
            format!("make a log of about {estimate:.3e} samples, more than {max_samples:.0e}"),
        ));
    }
    if hold_samples < 1.0 {
        return Err(crate::Error::invalid("hold", "is shorter than one sample"));
    }
    Ok(())
}

/// A simulated sensor's model: every parameter finite.
pub(crate) fn check_model(model: &SensorModel) -> crate::Result<()> {
    let parameters =
        model.bias.iter().chain(model.matrix.iter().flatten()).chain(model.second_order.iter().flatten());
    if parameters.into_iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(crate::Error::invalid("model", "contains a value that is not finite"))
    }
}

/// The phase holding `sample`, moving forward from `current`; `end(i)` is one past the last sample of
/// phase `i`, `None` past the last phase.
pub(crate) fn phase_at(mut current: usize, sample: u64, end: impl Fn(usize) -> Option<u64>) -> usize {
    while end(current + 1).is_some() && end(current).is_some_and(|e| sample >= e) {
        current += 1;
    }
    current
}

/// A new block filled by `fill`, or `None` when `fill` says the log has ended.
pub(crate) fn new_block(fill: impl FnOnce(&mut SampleBlock) -> bool) -> Option<SampleBlock> {
    let mut block = SampleBlock::default();
    fill(&mut block).then_some(block)
}

/// Clears `block` and fills it with `count` samples from `first`, each made by `make`; with a rate,
/// the time column too. False when there is nothing left (`count` is 0).
pub(crate) fn fill_samples(
    block: &mut SampleBlock,
    first: u64,
    count: usize,
    time_rate_hz: Option<f64>,
    mut make: impl FnMut(u64) -> Vec3,
) -> bool {
    block.first_sample = first;
    block.time_s.clear();
    block.labels.clear();
    for channel in &mut block.channels {
        channel.clear();
        channel.reserve(count);
    }
    if count == 0 {
        return false;
    }
    if time_rate_hz.is_some() {
        block.time_s.reserve(count);
    }
    for sample in first..first + count as u64 {
        let values = make(sample);
        for (channel, value) in block.channels.iter_mut().zip(values) {
            channel.push(value);
        }
        if let Some(rate) = time_rate_hz {
            block.time_s.push(sample as f64 / rate);
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The example thermal sensor is the paper's Table 2 sensor at 25 °C and its stated polynomials
    /// elsewhere: at 85 °C the x bias is 2.44773 V + 30 µV/°C·60 °C + 0.2 µV/°C²·3600 °C² and k_xx has
    /// lost 100 ppm/°C·60 °C; the cross-couplings do not move.
    #[test]
    fn the_example_thermal_sensor_is_table_2_at_25_degrees_and_its_polynomials_elsewhere() {
        let sensor = example_thermal_sensor();
        let table2 = plateaus::table2_model();
        assert_eq!(sensor.model_at(25.0).bias, table2.bias);
        assert_eq!(sensor.model_at(25.0).matrix, table2.matrix);
        let hot = sensor.model_at(85.0);
        assert!((hot.bias[0] - (2.44773 + 3e-5 * 60.0 + 2e-7 * 3600.0)).abs() < 1e-12, "{}", hot.bias[0]);
        assert!((hot.matrix[0][0] - 0.02202 * (1.0 - 100e-6 * 60.0)).abs() < 1e-12, "{}", hot.matrix[0][0]);
        assert_eq!(hot.matrix[1][0], table2.matrix[1][0]);
        assert!(hot.second_order.is_none());
    }
}
