//! The campaign schedule and the streaming sample generator.
//!
//! A plan becomes a list of phases (holds, ramps, handling) with fixed sample counts; random choices
//! of the handling (attitudes, vibration) are drawn once when the schedule is built. Samples are then
//! made phase by phase on demand, with the white noise drawn in sample order, so the output never
//! depends on how it is cut into blocks.
//!
//! Physics: on the centrifuge each element senses `plan.element_inputs(position, set_g)` at the
//! instantaneous `set_g = ω²·R0/g`; during a ramp ω follows a cosine between the set points and, when
//! enabled, the tangential specific force `−α·r_i·(ê_up × ê_in)/g` is added. During handling every
//! element senses the same gravity vector along a smoothly turning attitude plus vibration.

/// First-order components summed into flicker noise (time constants 1 to 2^15 samples).
pub const FLICKER_COMPONENTS: usize = 16;

use super::{
    SimulationConfig, TemperatureProfile, TrueSegment, Truth, check_length, check_model, check_settings,
    fill_samples, new_block, phase_at,
};
use crate::plan::{Rig, element_radius};
use crate::raw::SampleBlock;
use crate::{Error, Plan, Result, SensorModel, Vec3};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;
use std::f64::consts::{PI, TAU};

/// Mixes the seed into the stream of the noise so it differs from the stream of the schedule.
const NOISE_STREAM: u64 = 0x9E37_79B9_7F4A_7C15;
/// Longest log made (samples): far beyond any real campaign, and exact in f64 times.
const MAX_SAMPLES: f64 = 1e13;
/// Sinusoids per axis in a vibration burst.
const VIBRATION_TONES: usize = 3;

/// What the sensor does during one phase.
#[derive(Debug, Clone, PartialEq)]
pub enum PhaseKind {
    /// Steady at a set point. `step` is true for a plan step, false for an extra rest.
    Hold { position: usize, set_g: f64, step: bool },
    /// Spin-up or spin-down between two set points of a position.
    Ramp { position: usize, from_g: f64, to_g: f64 },
    /// Remounting: the gravity vector turns from `from_up` through `via` to `to_up` (sensor frame),
    /// with a still stop of `stop` samples at `via` and vibration while moving.
    Handling { from_up: Vec3, via: Vec3, to_up: Vec3, stop: u64, vibration: Box<Vibration> },
}

/// Vibration of a handling phase: a few sinusoids per axis (g, Hz, rad).
#[derive(Debug, Clone, PartialEq)]
pub struct Vibration {
    pub amplitude_g: [[f64; VIBRATION_TONES]; 3],
    pub frequency_hz: [[f64; VIBRATION_TONES]; 3],
    pub phase_rad: [[f64; VIBRATION_TONES]; 3],
}

/// One phase of the schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    pub kind: PhaseKind,
    /// First sample of the phase.
    pub start: u64,
    /// Number of samples.
    pub len: u64,
}

/// A streaming simulated log: call [`Simulation::next_block`] until it returns `None`.
#[derive(Debug, Clone)]
pub struct Simulation {
    config: SimulationConfig,
    plan: Plan,
    phases: Vec<Phase>,
    total: u64,
    /// Next sample to make.
    cursor: u64,
    /// Phase that holds `cursor`.
    phase: usize,
    noise: Pcg64Mcg,
    bias_offset: Vec3,
    walk_step: Vec3,
    /// The low-pass filtered white noise per channel, in units of σ.
    filtered: Vec3,
    /// The flicker components per channel.
    flicker: Vec<[f64; FLICKER_COMPONENTS]>,
    /// Noiseless output of the current hold, computed once per phase.
    hold_output: Option<(usize, Vec3)>,
    /// The sensor at the current sample's temperature, and that temperature.
    current_model: SensorModel,
    current_temperature_c: Option<f64>,
    /// The plan position each phase belongs to (a handling to the position it leads to).
    phase_positions: Vec<usize>,
    /// The temperatures of the samples made for the current block.
    temperatures: Vec<f64>,
}

fn samples_for(seconds: f64, rate_hz: f64) -> u64 {
    (seconds * rate_hz).round().max(0.0) as u64
}

fn unit(v: Vec3) -> Vec3 {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 { [v[0] / n, v[1] / n, v[2] / n] } else { [0.0, 0.0, 1.0] }
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Spherical interpolation between unit vectors (falls back to a normalised lerp when nearly opposite).
fn slerp(a: Vec3, b: Vec3, t: f64) -> Vec3 {
    let dot = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).clamp(-1.0, 1.0);
    let angle = dot.acos();
    if angle < 1e-9 {
        return a;
    }
    let sin = angle.sin();
    if sin < 1e-6 {
        // Opposite: go through any perpendicular direction.
        let helper = if a[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let perpendicular = unit(cross(a, helper));
        let phi = t * PI;
        return unit([
            a[0] * phi.cos() + perpendicular[0] * phi.sin(),
            a[1] * phi.cos() + perpendicular[1] * phi.sin(),
            a[2] * phi.cos() + perpendicular[2] * phi.sin(),
        ]);
    }
    let wa = ((1.0 - t) * angle).sin() / sin;
    let wb = (t * angle).sin() / sin;
    unit([wa * a[0] + wb * b[0], wa * a[1] + wb * b[1], wa * a[2] + wb * b[2]])
}

fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn random_unit(rng: &mut Pcg64Mcg) -> Vec3 {
    let v: Vec3 = [rng.sample(StandardNormal), rng.sample(StandardNormal), rng.sample(StandardNormal)];
    unit(v)
}

fn random_vibration(rng: &mut Pcg64Mcg, peak_g: f64) -> Vibration {
    let mut vibration = Vibration {
        amplitude_g: [[0.0; VIBRATION_TONES]; 3],
        frequency_hz: [[0.0; VIBRATION_TONES]; 3],
        phase_rad: [[0.0; VIBRATION_TONES]; 3],
    };
    for axis in 0..3 {
        for tone in 0..VIBRATION_TONES {
            vibration.amplitude_g[axis][tone] = peak_g * rng.random_range(0.2..1.0) / VIBRATION_TONES as f64;
            vibration.frequency_hz[axis][tone] = rng.random_range(2.0..40.0);
            vibration.phase_rad[axis][tone] = rng.random_range(0.0..TAU);
        }
    }
    vibration
}

impl Simulation {
    /// Builds the schedule of `plan` under `config`.
    pub fn new(plan: &Plan, config: &SimulationConfig) -> Result<Simulation> {
        plan.validate()?;
        let durations = [
            ("hold", config.hold_s),
            ("ramp", config.ramp_s),
            ("rest", config.rest_s),
            ("pause", config.pause_s),
            ("handling", config.handling_s),
            ("handling stop", config.handling_stop_s),
        ];
        check_settings(config.rate_hz, &durations, "a duration ≥ 0 s", &config.noise_std)?;
        let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
        if !(0.0..1.0).contains(&config.noise_low_pass) {
            return Err(Error::invalid(
                "low pass",
                format!("must be an AR(1) coefficient from 0 to below 1, got {}", config.noise_low_pass),
            ));
        }
        if config.flicker_std.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(Error::invalid("flicker", "must be finite and not negative"));
        }
        if !finite(&config.bias_walk_per_sqrt_hour) || !config.vibration_g.is_finite() {
            return Err(Error::invalid("bias walk or vibration", "must be finite"));
        }
        check_model(&config.model)?;
        let per_position =
            config.hold_s.max(config.rest_s) * 8.0 + config.ramp_s * 8.0 + config.pause_s + config.handling_s;
        let estimate = per_position * config.rate_hz * plan.step_count().max(plan.positions.len()) as f64;
        check_length(estimate, MAX_SAMPLES, config.hold_s * config.rate_hz)?;
        if let Some(thermal) = &config.thermal {
            let temperatures: Vec<f64> = match &thermal.profile {
                TemperatureProfile::Steps(steps) if steps.is_empty() => {
                    return Err(Error::invalid("temperature steps", "give at least one temperature"));
                }
                TemperatureProfile::Steps(steps) => steps.clone(),
                TemperatureProfile::Ramp { from_c, to_c } => vec![*from_c, *to_c],
            };
            for t in temperatures {
                crate::limits::check_temperature("temperature", t)?;
                check_model(&thermal.sensor.model_at(t))?;
            }
        }
        let phases = build_schedule(plan, config);
        let mut phase_positions = vec![0; phases.len()];
        let mut next = plan.positions.len().saturating_sub(1);
        for (index, phase) in phases.iter().enumerate().rev() {
            if let PhaseKind::Hold { position, .. } | PhaseKind::Ramp { position, .. } = phase.kind {
                next = position;
            }
            phase_positions[index] = next;
        }
        let total = phases.last().map_or(0, |p| p.start + p.len);
        let dt = 1.0 / config.rate_hz;
        let walk_scale = (dt / 3600.0).sqrt();
        let walk = config.bias_walk_per_sqrt_hour;
        Ok(Simulation {
            config: config.clone(),
            plan: plan.clone(),
            phases,
            total,
            cursor: 0,
            phase: 0,
            noise: Pcg64Mcg::seed_from_u64(config.seed ^ NOISE_STREAM),
            bias_offset: [0.0; 3],
            walk_step: [walk[0] * walk_scale, walk[1] * walk_scale, walk[2] * walk_scale],
            filtered: [0.0; 3],
            flicker: vec![[0.0; FLICKER_COMPONENTS]; 3],
            hold_output: None,
            current_model: config.model.clone(),
            current_temperature_c: None,
            phase_positions,
            temperatures: Vec::new(),
        })
    }

    /// The temperature (°C) at `sample` (in the current phase), when the simulation has a thermal
    /// sensor.
    fn temperature_at(&self, sample: u64) -> Option<f64> {
        let thermal = self.config.thermal.as_ref()?;
        Some(match &thermal.profile {
            TemperatureProfile::Steps(steps) => {
                let position = self.phase_positions.get(self.phase).copied().unwrap_or(0);
                steps.get(position).or(steps.last()).copied().unwrap_or(f64::NAN)
            }
            TemperatureProfile::Ramp { from_c, to_c } => {
                let s = sample as f64 / self.total.saturating_sub(1).max(1) as f64;
                from_c + (to_c - from_c) * s
            }
        })
    }

    pub fn config(&self) -> &SimulationConfig {
        &self.config
    }

    pub fn phases(&self) -> &[Phase] {
        &self.phases
    }

    /// Samples in the whole log.
    pub fn total_samples(&self) -> u64 {
        self.total
    }

    /// Samples not yet made.
    pub fn remaining(&self) -> u64 {
        self.total - self.cursor
    }

    /// What was simulated: the model, the noise and the steady holds of the plan's steps.
    pub fn truth(&self) -> Truth {
        let rate = self.config.rate_hz;
        let segments = self
            .phases
            .iter()
            .filter_map(|phase| match phase.kind {
                PhaseKind::Hold { position, set_g, step: true } => {
                    Some(TrueSegment::hold(position, set_g, phase.start, phase.len, rate))
                }
                _ => None,
            })
            .collect();
        let config = &self.config;
        Truth {
            bias_walk_per_sqrt_hour: config.bias_walk_per_sqrt_hour,
            ..Truth::new(
                &self.plan.name,
                &config.model,
                config.noise_std,
                (rate, self.total),
                config.seed,
                segments,
            )
        }
    }

    /// The next block of at most `max_samples` samples (at least 1), or `None` at the end of the log.
    pub fn next_block(&mut self, max_samples: usize) -> Option<SampleBlock> {
        new_block(|block| self.fill_block(block, max_samples))
    }

    /// As [`Simulation::next_block`], reusing `block`'s buffers. Returns false at the end of the log.
    pub fn fill_block(&mut self, block: &mut SampleBlock, max_samples: usize) -> bool {
        let (first, count) = (self.cursor, (max_samples.max(1) as u64).min(self.remaining()) as usize);
        let time_rate = self.config.time_column.then_some(self.config.rate_hz);
        let filled = fill_samples(block, first, count, time_rate, |sample| self.next_sample(sample));
        block.temperature_c.clear();
        std::mem::swap(&mut block.temperature_c, &mut self.temperatures);
        self.cursor += count as u64;
        filled
    }

    /// The output at `sample`, the next one, with its noise and bias walk.
    fn next_sample(&mut self, sample: u64) -> Vec3 {
        self.phase = phase_at(self.phase, sample, |i| self.phases.get(i).map(|p| p.start + p.len));
        if let Some(thermal) = &self.config.thermal {
            let t = self.temperature_at(sample);
            if t != self.current_temperature_c {
                self.current_model = thermal.sensor.model_at(t.unwrap_or(thermal.sensor.reference_c));
                self.current_temperature_c = t;
                self.hold_output = None;
            }
            self.temperatures.push(t.unwrap_or(f64::NAN));
        }
        let clean = self.clean_output(sample);
        [0, 1, 2].map(|channel| {
            self.bias_offset[channel] +=
                self.walk_step[channel] * self.noise.sample::<f64, _>(StandardNormal);
            let mut noise: f64 = self.noise.sample(StandardNormal);
            let phi = self.config.noise_low_pass;
            if phi > 0.0 {
                self.filtered[channel] = phi * self.filtered[channel] + (1.0 - phi * phi).sqrt() * noise;
                noise = self.filtered[channel];
            }
            let mut flicker = 0.0;
            let flicker_std = self.config.flicker_std[channel];
            if flicker_std > 0.0 {
                for (k, state) in self.flicker[channel].iter_mut().enumerate() {
                    let a = (-1.0 / f64::from(1u32 << k)).exp();
                    let z: f64 = self.noise.sample(StandardNormal);
                    *state = a * *state + (1.0 - a * a).sqrt() * flicker_std * z;
                    flicker += *state;
                }
            }
            clean[channel] + self.bias_offset[channel] + self.config.noise_std[channel] * noise + flicker
        })
    }

    /// Noiseless output at `sample` in the current phase.
    fn clean_output(&mut self, sample: u64) -> Vec3 {
        let phase_index = self.phase;
        let Some(phase) = self.phases.get(phase_index) else {
            return self.current_model.bias;
        };
        let model = &self.current_model;
        match &phase.kind {
            PhaseKind::Hold { position, set_g, .. } => {
                if let Some((cached, value)) = self.hold_output
                    && cached == phase_index
                {
                    return value;
                }
                let value = match self.plan.positions.get(*position) {
                    Some(p) => model.output_per_element(&self.plan.element_inputs(p, *set_g)),
                    None => model.bias,
                };
                self.hold_output = Some((phase_index, value));
                value
            }
            PhaseKind::Ramp { position, from_g, to_g } => {
                let Some(p) = self.plan.positions.get(*position) else {
                    return model.bias;
                };
                let Rig::Centrifuge(centrifuge) = &self.plan.rig else {
                    return model.output_per_element(&self.plan.element_inputs(p, *to_g));
                };
                let per_g = centrifuge.gravity_m_s2 / centrifuge.radius_m;
                let omega_from = (from_g * per_g).max(0.0).sqrt();
                let omega_to = (to_g * per_g).max(0.0).sqrt();
                let duration = phase.len as f64 / self.config.rate_hz;
                let tau = ((sample - phase.start) as f64 + 0.5) / phase.len.max(1) as f64;
                let omega = omega_from + (omega_to - omega_from) * 0.5 * (1.0 - (PI * tau).cos());
                let set_g = omega * omega / per_g;
                let mut inputs = self.plan.element_inputs(p, set_g);
                if self.config.tangential
                    && duration > 0.0
                    && let Some(toward) = p.toward_centre
                {
                    let alpha = (omega_to - omega_from) * 0.5 * PI / duration * (PI * tau).sin();
                    let direction = cross(p.up.unit(), toward.unit());
                    for (element, input) in inputs.iter_mut().enumerate() {
                        let radius = element_radius(centrifuge, toward, element);
                        let tangential_g = -alpha * radius / centrifuge.gravity_m_s2;
                        for k in 0..3 {
                            input[k] += tangential_g * direction[k];
                        }
                    }
                }
                model.output_per_element(&inputs)
            }
            PhaseKind::Handling { from_up, via, to_up, stop, vibration } => {
                let offset = sample - phase.start;
                let moving = phase.len.saturating_sub(*stop);
                let first = moving / 2;
                let second = moving - first;
                let time = offset as f64 / self.config.rate_hz;
                let (direction, envelope) = if offset < first {
                    let t = (offset as f64 + 0.5) / first.max(1) as f64;
                    (slerp(*from_up, *via, smoothstep(t)), (PI * t).sin())
                } else if offset < first + stop {
                    (*via, 0.0)
                } else {
                    let t = ((offset - first - stop) as f64 + 0.5) / second.max(1) as f64;
                    (slerp(*via, *to_up, smoothstep(t)), (PI * t).sin())
                };
                let mut input = direction;
                if envelope > 0.0 {
                    for (axis, value) in input.iter_mut().enumerate() {
                        for tone in 0..VIBRATION_TONES {
                            *value += envelope
                                * vibration.amplitude_g[axis][tone]
                                * (TAU * vibration.frequency_hz[axis][tone] * time
                                    + vibration.phase_rad[axis][tone])
                                    .sin();
                        }
                    }
                }
                model.output_per_element(&[input, input, input])
            }
        }
    }
}

/// The phases of a campaign: per position its steps with ramps between, handling between positions.
fn build_schedule(plan: &Plan, config: &SimulationConfig) -> Vec<Phase> {
    let rate = config.rate_hz;
    let mut rng = Pcg64Mcg::seed_from_u64(config.seed);
    let mut phases: Vec<Phase> = Vec::new();
    let mut cursor = 0u64;
    let mut push = |phases: &mut Vec<Phase>, kind: PhaseKind, len: u64| {
        if len > 0 {
            phases.push(Phase { kind, start: cursor, len });
            cursor += len;
        }
    };
    let centrifuge = matches!(plan.rig, Rig::Centrifuge(_));
    let mut previous_up: Option<Vec3> = None;
    for (index, position) in plan.positions.iter().enumerate() {
        let up = position.up.unit();
        if let Some(from_up) = previous_up {
            let via = random_unit(&mut rng);
            let vibration = Box::new(random_vibration(&mut rng, config.vibration_g));
            let stop = samples_for(config.handling_stop_s.min(config.handling_s * 0.5), rate);
            push(
                &mut phases,
                PhaseKind::Handling { from_up, via, to_up: up, stop, vibration },
                samples_for(config.handling_s, rate),
            );
        }
        previous_up = Some(up);
        if !centrifuge {
            for &set_g in &position.steps_g {
                push(
                    &mut phases,
                    PhaseKind::Hold { position: index, set_g, step: true },
                    samples_for(config.hold_s, rate),
                );
            }
            continue;
        }
        let mut current = 0.0;
        for &set_g in &position.steps_g {
            if set_g != current {
                push(
                    &mut phases,
                    PhaseKind::Ramp { position: index, from_g: current, to_g: set_g },
                    samples_for(config.ramp_s, rate),
                );
                current = set_g;
            }
            let hold = if set_g == 0.0 { config.rest_s } else { config.hold_s };
            push(
                &mut phases,
                PhaseKind::Hold { position: index, set_g, step: true },
                samples_for(hold, rate).max(1),
            );
        }
        if current != 0.0 {
            push(
                &mut phases,
                PhaseKind::Ramp { position: index, from_g: current, to_g: 0.0 },
                samples_for(config.ramp_s, rate),
            );
        }
        push(
            &mut phases,
            PhaseKind::Hold { position: index, set_g: 0.0, step: false },
            samples_for(config.pause_s, rate),
        );
    }
    phases
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};

    fn collect(plan: &Plan, config: &SimulationConfig, block: usize) -> Vec<f64> {
        let mut simulation = Simulation::new(plan, config).unwrap();
        let mut all = Vec::new();
        while let Some(b) = simulation.next_block(block) {
            for i in 0..b.len() {
                all.extend([b.channels[0][i], b.channels[1][i], b.channels[2][i]]);
            }
        }
        all
    }

    /// The low-pass option: within a hold the noise's lag-1 autocorrelation is φ and its σ stays
    /// `noise_std` (the AR(1) process's analytic values); flicker adds variance.
    #[test]
    fn low_pass_noise_has_its_autocorrelation() {
        let plan = crate::plan::tumble6();
        let config =
            SimulationConfig { noise_low_pass: 0.9, noise_std: [1e-3; 3], hold_s: 60.0, ..short_config() };
        let mut simulation = Simulation::new(&plan, &config).unwrap();
        let blocks: Vec<SampleBlock> = std::iter::from_fn(|| simulation.next_block(1 << 16)).collect();
        let truth = simulation.truth();
        let segment = &truth.segments[0];
        let samples: Vec<f64> = blocks
            .iter()
            .flat_map(|b| b.channels[0].iter().copied())
            .skip(segment.start as usize)
            .take((segment.end - segment.start) as usize)
            .collect();
        let n = samples.len() as f64;
        let mean = samples.iter().sum::<f64>() / n;
        let variance = samples.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let lag1 =
            samples.windows(2).map(|p| (p[0] - mean) * (p[1] - mean)).sum::<f64>() / (n - 1.0) / variance;
        assert!((lag1 - 0.9).abs() < 0.02, "lag-1 autocorrelation {lag1}");
        assert!((variance.sqrt() / 1e-3 - 1.0).abs() < 0.15, "σ {}", variance.sqrt());
        assert!(Simulation::new(&plan, &SimulationConfig { noise_low_pass: 1.0, ..config.clone() }).is_err());
        let flicker = SimulationConfig { noise_low_pass: 0.0, flicker_std: [1e-3, 0.0, 0.0], ..config };
        assert!(Simulation::new(&plan, &flicker).is_ok());
    }

    fn short_config() -> SimulationConfig {
        SimulationConfig {
            rate_hz: 50.0,
            hold_s: 1.0,
            ramp_s: 0.5,
            rest_s: 1.0,
            handling_s: 2.0,
            ..Default::default()
        }
    }

    #[test]
    fn blocks_do_not_change_the_samples() {
        let plan = centrifuge12();
        let config = short_config();
        let a = collect(&plan, &config, 7);
        let b = collect(&plan, &config, 1000);
        assert_eq!(a, b);
        let other = collect(&plan, &SimulationConfig { seed: 2, ..config }, 1000);
        assert_ne!(a, other);
    }

    #[test]
    fn holds_read_the_model_output() {
        let plan = centrifuge12();
        let config = SimulationConfig { noise_std: [0.0; 3], ..short_config() };
        let mut simulation = Simulation::new(&plan, &config).unwrap();
        let truth = simulation.truth();
        assert_eq!(truth.segments.len(), 48);
        let all = collect(&plan, &config, 333);
        for segment in &truth.segments {
            let expected = config
                .model
                .output_per_element(&plan.element_inputs(&plan.positions[segment.position], segment.set_g));
            for sample in segment.start..segment.end {
                for c in 0..3 {
                    assert_eq!(all[sample as usize * 3 + c], expected[c]);
                }
            }
        }
        assert_eq!(all.len() as u64, simulation.total_samples() * 3);
        assert!(simulation.next_block(10).is_some());
    }

    #[test]
    fn bias_walk_moves_the_holds() {
        let plan = tumble6();
        let quiet = SimulationConfig { noise_std: [0.0; 3], hold_s: 100.0, ..short_config() };
        let walking = SimulationConfig { bias_walk_per_sqrt_hour: [0.01, 0.0, 0.0], ..quiet.clone() };
        let steady = collect(&plan, &quiet, 1000);
        let drifted = collect(&plan, &walking, 1000);
        // Over the first hold (5000 samples, 100 s) the x channel wanders, y and z do not.
        let spread = |values: &[f64], channel: usize| {
            let hold: Vec<f64> = values.chunks(3).take(5000).map(|s| s[channel]).collect();
            hold.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - hold.iter().cloned().fold(f64::INFINITY, f64::min)
        };
        assert_eq!(spread(&steady, 0), 0.0);
        assert!(spread(&drifted, 0) > 1e-4, "{}", spread(&drifted, 0));
        assert_eq!(spread(&drifted, 1), 0.0);
    }

    #[test]
    fn gravity_plan_and_bad_config() {
        let plan = tumble6();
        let simulation = Simulation::new(&plan, &short_config()).unwrap();
        assert_eq!(simulation.truth().segments.len(), 6);
        assert!(Simulation::new(&plan, &SimulationConfig { rate_hz: 0.0, ..short_config() }).is_err());
        assert!(Simulation::new(&plan, &SimulationConfig { ramp_s: f64::NAN, ..short_config() }).is_err());
        assert!(Simulation::new(&plan, &SimulationConfig { rate_hz: 1e300, ..short_config() }).is_err());
        assert!(Simulation::new(&plan, &SimulationConfig { handling_s: 1e200, ..short_config() }).is_err());
    }
}
