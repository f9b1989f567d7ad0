//! A seeded hand-held session for the `free` plan: the sensor turned by hand into random orientations
//! and held still in each, with hand tremor and a settling wobble after each placement.
//!
//! Schedule: `orientations` holds, each preceded by a move from the previous attitude (a smooth turn
//! with a burst of hand acceleration). In a hold the sensed specific force is the hold's up direction
//! turned by a small angle (tremor, plus a damped wobble at the start: settling) and a small linear
//! tremor acceleration; the output is `model.output(a)` plus white noise. The up directions are drawn
//! uniformly over the sphere. Samples are made on demand in sample order, so the output does not depend
//! on how it is cut into blocks.

use super::{
    TrueSegment, Truth, check_length, check_model, check_settings, fill_samples, new_block, phase_at,
};
use crate::raw::SampleBlock;
use crate::{Error, Result, SensorModel, Vec3};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;
use std::f64::consts::{PI, TAU};

/// Mixes the seed into the noise stream so it differs from the schedule's.
const NOISE_STREAM: u64 = 0xD1B5_4A32_D192_ED03;
/// Sinusoids per axis in the tremor.
const TONES: usize = 3;
/// Longest log made (samples).
const MAX_SAMPLES: f64 = 1e11;

/// Parameters of a simulated hand-held session.
#[derive(Debug, Clone, PartialEq)]
pub struct HandheldConfig {
    pub model: SensorModel,
    /// White noise per channel (output unit).
    pub noise_std: Vec3,
    pub rate_hz: f64,
    /// Number of static orientations.
    pub orientations: usize,
    /// Duration of each hold (s), settling included.
    pub hold_s: f64,
    /// Duration of each move between holds (s).
    pub move_s: f64,
    /// Time constant of the settling wobble at the start of a hold (s).
    pub settle_s: f64,
    /// Initial amplitude of the settling wobble (degrees).
    pub settle_deg: f64,
    /// RMS angular tremor while held (degrees).
    pub tremor_deg: f64,
    /// RMS linear tremor acceleration while held (g).
    pub tremor_g: f64,
    /// Peak hand acceleration during a move (g).
    pub move_g: f64,
    pub seed: u64,
    pub time_column: bool,
}

impl Default for HandheldConfig {
    /// Twenty-four orientations of the paper's linear sensor (Table 2), 0.2 mV noise at 200 Hz.
    fn default() -> HandheldConfig {
        HandheldConfig {
            model: super::plateaus::table2_model(),
            noise_std: [0.0002; 3],
            rate_hz: 200.0,
            orientations: 24,
            hold_s: 4.0,
            move_s: 2.0,
            settle_s: 0.15,
            settle_deg: 1.0,
            tremor_deg: 0.01,
            tremor_g: 0.0005,
            move_g: 0.2,
            seed: 1,
            time_column: true,
        }
    }
}

/// Sinusoids per axis: amplitude (rad or g), frequency (Hz), phase (rad).
#[derive(Debug, Clone, PartialEq)]
struct Tones {
    amplitude: [[f64; TONES]; 3],
    frequency: [[f64; TONES]; 3],
    phase: [[f64; TONES]; 3],
}

impl Tones {
    /// RMS `rms` per axis spread over the tones, frequencies in `band`.
    fn random(rng: &mut Pcg64Mcg, rms: f64, band: (f64, f64)) -> Tones {
        let mut t =
            Tones { amplitude: [[0.0; TONES]; 3], frequency: [[0.0; TONES]; 3], phase: [[0.0; TONES]; 3] };
        // A sinusoid of amplitude A has RMS A/√2; TONES of them with equal amplitude add in power.
        let each = rms * (2.0 / TONES as f64).sqrt();
        for axis in 0..3 {
            for tone in 0..TONES {
                t.amplitude[axis][tone] = each;
                t.frequency[axis][tone] = rng.random_range(band.0..band.1);
                t.phase[axis][tone] = rng.random_range(0.0..TAU);
            }
        }
        t
    }

    fn at(&self, time: f64) -> Vec3 {
        let mut out = [0.0; 3];
        for (axis, value) in out.iter_mut().enumerate() {
            for tone in 0..TONES {
                *value += self.amplitude[axis][tone]
                    * (TAU * self.frequency[axis][tone] * time + self.phase[axis][tone]).sin();
            }
        }
        out
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Move { from: Vec3, to: Vec3, push: Vec3 },
    Hold { up: Vec3, wobble_axis: Vec3 },
}

#[derive(Debug, Clone, PartialEq)]
struct Phase {
    kind: Kind,
    start: u64,
    len: u64,
}

/// A streaming hand-held log: call [`Handheld::next_block`] until it returns `None`.
#[derive(Debug, Clone)]
pub struct Handheld {
    config: HandheldConfig,
    phases: Vec<Phase>,
    angular: Tones,
    linear: Tones,
    total: u64,
    cursor: u64,
    phase: usize,
    noise: Pcg64Mcg,
}

fn unit(v: Vec3) -> Vec3 {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 { [v[0] / n, v[1] / n, v[2] / n] } else { [0.0, 0.0, 1.0] }
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `v` turned by the rotation vector `w` (Rodrigues).
fn rotate(v: Vec3, w: Vec3) -> Vec3 {
    let angle = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    if angle < 1e-15 {
        return v;
    }
    let k = [w[0] / angle, w[1] / angle, w[2] / angle];
    let (s, c) = angle.sin_cos();
    let kv = cross(k, v);
    let kd = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
    [0, 1, 2].map(|i| v[i] * c + kv[i] * s + k[i] * kd * (1.0 - c))
}

/// Turns `from` toward `to` by the fraction `t` of the angle between them.
fn turn(from: Vec3, to: Vec3, t: f64) -> Vec3 {
    let dot = (from[0] * to[0] + from[1] * to[1] + from[2] * to[2]).clamp(-1.0, 1.0);
    let angle = dot.acos();
    let mut axis = cross(from, to);
    if (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt() < 1e-9 {
        let helper = if from[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        axis = cross(from, helper);
    }
    let axis = unit(axis);
    rotate(from, [0, 1, 2].map(|i| axis[i] * angle * t))
}

fn random_unit(rng: &mut Pcg64Mcg) -> Vec3 {
    unit([rng.sample(StandardNormal), rng.sample(StandardNormal), rng.sample(StandardNormal)])
}

impl Handheld {
    pub fn new(config: &HandheldConfig) -> Result<Handheld> {
        let parameters = [
            ("hold", config.hold_s),
            ("move", config.move_s),
            ("settle", config.settle_s),
            ("settle amplitude", config.settle_deg),
            ("tremor", config.tremor_deg),
            ("tremor acceleration", config.tremor_g),
            ("move acceleration", config.move_g),
        ];
        check_settings(config.rate_hz, &parameters, "a finite number ≥ 0", &config.noise_std)?;
        check_model(&config.model)?;
        if config.orientations == 0 {
            return Err(Error::invalid("orientations", "must be at least 1"));
        }
        let estimate = (config.hold_s + config.move_s) * config.rate_hz * config.orientations as f64;
        check_length(estimate, MAX_SAMPLES, config.hold_s * config.rate_hz)?;
        let mut rng = Pcg64Mcg::seed_from_u64(config.seed);
        let angular = Tones::random(&mut rng, config.tremor_deg.to_radians(), (6.0, 12.0));
        let linear = Tones::random(&mut rng, config.tremor_g, (4.0, 12.0));
        let samples = |s: f64| (s * config.rate_hz).round().max(0.0) as u64;
        let mut phases = Vec::with_capacity(2 * config.orientations);
        let mut cursor = 0;
        let mut previous: Option<Vec3> = None;
        for _ in 0..config.orientations {
            let up = random_unit(&mut rng);
            let wobble_axis = random_unit(&mut rng);
            if let Some(from) = previous {
                let push = random_unit(&mut rng).map(|v| v * config.move_g);
                let len = samples(config.move_s);
                if len > 0 {
                    phases.push(Phase { kind: Kind::Move { from, to: up, push }, start: cursor, len });
                    cursor += len;
                }
            }
            let len = samples(config.hold_s).max(1);
            phases.push(Phase { kind: Kind::Hold { up, wobble_axis }, start: cursor, len });
            cursor += len;
            previous = Some(up);
        }
        Ok(Handheld {
            config: config.clone(),
            phases,
            angular,
            linear,
            total: cursor,
            cursor: 0,
            phase: 0,
            noise: Pcg64Mcg::seed_from_u64(config.seed ^ NOISE_STREAM),
        })
    }

    pub fn config(&self) -> &HandheldConfig {
        &self.config
    }

    pub fn total_samples(&self) -> u64 {
        self.total
    }

    /// The up direction (sensor frame, unit) of each hold, in log order.
    pub fn up_directions(&self) -> Vec<Vec3> {
        self.phases
            .iter()
            .filter_map(|p| match p.kind {
                Kind::Hold { up, .. } => Some(up),
                Kind::Move { .. } => None,
            })
            .collect()
    }

    /// What was simulated; each hold is a segment with its index as `position`.
    pub fn truth(&self) -> Truth {
        let rate = self.config.rate_hz;
        let segments = self
            .phases
            .iter()
            .filter(|p| matches!(p.kind, Kind::Hold { .. }))
            .enumerate()
            .map(|(k, p)| TrueSegment::hold(k, 0.0, p.start, p.len, rate))
            .collect();
        Truth::new(
            "free",
            &self.config.model,
            self.config.noise_std,
            (rate, self.total),
            self.config.seed,
            segments,
        )
    }

    /// The next block of at most `max_samples` samples (at least 1), or `None` at the end of the log.
    pub fn next_block(&mut self, max_samples: usize) -> Option<SampleBlock> {
        new_block(|block| self.fill_block(block, max_samples))
    }

    /// As [`Handheld::next_block`], reusing `block`'s buffers. Returns false at the end of the log.
    pub fn fill_block(&mut self, block: &mut SampleBlock, max_samples: usize) -> bool {
        let (first, count) =
            (self.cursor, (max_samples.max(1) as u64).min(self.total - self.cursor) as usize);
        let time_rate = self.config.time_column.then_some(self.config.rate_hz);
        let filled = fill_samples(block, first, count, time_rate, |sample| {
            self.phase = phase_at(self.phase, sample, |i| self.phases.get(i).map(|p| p.start + p.len));
            let clean = self.config.model.output(self.specific_force(sample));
            [0, 1, 2].map(|channel| {
                let noise: f64 = self.noise.sample(StandardNormal);
                clean[channel] + self.config.noise_std[channel] * noise
            })
        });
        self.cursor += count as u64;
        filled
    }

    /// Specific force (g, sensor frame) at `sample` in the current phase.
    fn specific_force(&self, sample: u64) -> Vec3 {
        let Some(phase) = self.phases.get(self.phase) else { return [0.0, 0.0, 1.0] };
        let time = sample as f64 / self.config.rate_hz;
        let since = (sample - phase.start) as f64 / self.config.rate_hz;
        match &phase.kind {
            Kind::Move { from, to, push } => {
                let t = ((sample - phase.start) as f64 + 0.5) / phase.len.max(1) as f64;
                let eased = t * t * (3.0 - 2.0 * t);
                let direction = turn(*from, *to, eased);
                let envelope = (PI * t).sin();
                [0, 1, 2].map(|i| direction[i] + envelope * push[i] * (TAU * t).sin())
            }
            Kind::Hold { up, wobble_axis } => {
                let mut w = self.angular.at(time);
                if self.config.settle_s > 0.0 {
                    let decay = (-since / self.config.settle_s).exp();
                    let wobble = self.config.settle_deg.to_radians() * decay * (TAU * 3.0 * since).cos();
                    for i in 0..3 {
                        w[i] += wobble * wobble_axis[i];
                    }
                }
                let turned = rotate(*up, w);
                let shake = self.linear.at(time);
                [0, 1, 2].map(|i| turned[i] + shake[i])
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_do_not_change_the_log() {
        let config =
            HandheldConfig { orientations: 4, hold_s: 1.0, move_s: 0.5, ..HandheldConfig::default() };
        let whole: Vec<f64> =
            Handheld::new(&config).unwrap().next_block(1 << 20).unwrap().channels[2].clone();
        let mut pieces = Vec::new();
        let mut simulation = Handheld::new(&config).unwrap();
        while let Some(block) = simulation.next_block(37) {
            pieces.extend(block.channels[2].iter().copied());
        }
        assert_eq!(whole, pieces);
        assert_eq!(whole.len() as u64, Handheld::new(&config).unwrap().total_samples());
        assert_eq!(Handheld::new(&config).unwrap().truth().segments.len(), 4);
    }

    #[test]
    fn bad_configs_are_errors() {
        for config in [
            HandheldConfig { rate_hz: 0.0, ..HandheldConfig::default() },
            HandheldConfig { orientations: 0, ..HandheldConfig::default() },
            HandheldConfig { tremor_deg: f64::NAN, ..HandheldConfig::default() },
            HandheldConfig { hold_s: 1e12, ..HandheldConfig::default() },
        ] {
            assert!(Handheld::new(&config).is_err());
        }
    }
}
