//! An independent generator of raw campaign logs and plateau tables, built on [`crate::oracle`].
//!
//! It is not accelcal's simulator and uses none of its physics. A campaign runs each position as:
//! the at-rest step, then for every further set point a cosine spin-up and a hold, then a spin-down,
//! a short pause and the handling to the next position (the sensor turning from one attitude to the
//! next with vibration). During a ramp the specific force comes from the oracle at the instantaneous
//! rate and angular acceleration, so it carries the tangential term. Every sample gets Gaussian noise
//! from a seeded PCG generator. The log is written as text (`t,ux,uy,uz`) to any [`std::fmt::Write`].
//!
//! The truth is exposed: the sensor, and per hold its time span, rate and exact specific force
//! (constant over a hold, so the exact mean).

use crate::oracle::{self, Axis, Motion, Position, Rig, RigErrors, Sensor, Step, Vec3};
use accelcal::Plateau;
use rand::{RngExt, SeedableRng};
use rand_distr::{ChiSquared, Distribution, StandardNormal};
use rand_pcg::Pcg64;
use std::f64::consts::{PI, TAU};
use std::fmt::Write;

/// The paper's rig (Zhang et al. 2022, section 2.1 and Table 1), from `tables.json`: R0 = 0.5 m and
/// g = 9.797 m/s². The element offsets follow from Table 1's radii: the x element is at 0.463 m when
/// +X points inward (0.037 m along +X), the y and z elements at 0.506 m when +Y or +Z points inward
/// (0.006 m along −Y and −Z).
pub fn paper_rig() -> Rig {
    let tables = crate::paper::tables();
    let radius = tables["nominal_radius_m"].as_f64().unwrap_or(f64::NAN);
    let gravity = tables["local_gravity_m_s2"].as_f64().unwrap_or(f64::NAN);
    let radius_at = |set: f64, input: f64| {
        crate::paper::rows(&tables, "table1_centrifuge_input")
            .iter()
            .find(|row| row[0].as_f64() == Some(set) && row[3].as_f64() == Some(input))
            .and_then(|row| row[1].as_f64())
            .unwrap_or(f64::NAN)
    };
    // 27.78 g at 30 g: the x element inward; 30.36 g: the y or z element inward.
    // Table 1 gives millimetres; round away the binary noise of the difference.
    let micrometres = |m: f64| (m * 1e6).round() / 1e6;
    let x = micrometres(radius - radius_at(30.0, 27.78));
    let yz = micrometres(radius - radius_at(30.0, 30.36));
    Rig {
        radius_m: radius,
        gravity_m_s2: gravity,
        elements_m: [[x, 0.0, 0.0], [0.0, yz, 0.0], [0.0, 0.0, yz]],
        errors: RigErrors::default(),
    }
}

/// The paper's twelve positions (its Fig. 2): each axis inward then outward, with one of the other
/// axes pointing down; set points 0, 10, 20, 30 g.
pub fn paper_steps() -> Vec<Step> {
    // (axis toward the centre, sign), (axis pointing down).
    let layout = [
        (0, true, 1),
        (0, false, 1),
        (0, true, 2),
        (0, false, 2),
        (1, true, 0),
        (1, false, 0),
        (1, true, 2),
        (1, false, 2),
        (2, true, 0),
        (2, false, 0),
        (2, true, 1),
        (2, false, 1),
    ];
    layout
        .iter()
        .map(|&(toward, positive, down)| Step {
            position: Position::arm(Axis::new(toward, positive), Axis::new(down, false)),
            steps_g: vec![0.0, 10.0, 20.0, 30.0],
        })
        .collect()
}

/// Table 2 of the paper (from `tables.json`, not from the core) as the tests' sensor, with the
/// paper's second-order coefficients (section 3) when `second_order`.
pub fn table2_sensor(second_order: bool) -> Sensor {
    let tables = crate::paper::tables();
    let mut sensor =
        Sensor::from_model(&crate::paper::model_from_table(&tables, "table2_centrifuge_parameters"));
    if second_order {
        sensor.k2 = crate::paper::second_order(&tables);
    }
    sensor
}

/// One noise-free plateau per step, in plan order (positions indexed as in `steps`).
pub fn plateau_table(rig: &Rig, steps: &[Step], sensor: &Sensor) -> Vec<Plateau> {
    let mut plateaus = Vec::new();
    for (index, step) in steps.iter().enumerate() {
        for &set_g in &step.steps_g {
            let forces = rig.plateau_forces(&step.position, set_g);
            plateaus.push(Plateau::new(index, set_g, sensor.output(&forces)));
        }
    }
    plateaus
}

/// The averaging noise of a plateau table: the core's plain parameter struct (per-channel σ of one
/// sample, samples per plateau, seed). Only the numbers are shared; the noise is drawn here.
pub use accelcal::simulate::plateaus::PlateauNoise;

/// As [`plateau_table`], each mean the average of `count` samples of white noise: a normal error of
/// `σ/√n`, and a sample standard deviation drawn as `σ·√(χ²ₙ₋₁/(n−1))`.
pub fn noisy_plateau_table(rig: &Rig, steps: &[Step], sensor: &Sensor, noise: &PlateauNoise) -> Vec<Plateau> {
    let n = noise.count.max(2) as f64;
    let chi2 = ChiSquared::new(n - 1.0).unwrap_or_else(|e| panic!("χ² with {} dof: {e}", n - 1.0));
    let mut rng = Pcg64::seed_from_u64(noise.seed);
    let mut plateaus = plateau_table(rig, steps, sensor);
    for plateau in &mut plateaus {
        let mut std = [0.0; 3];
        for c in 0..3 {
            let z: f64 = StandardNormal.sample(&mut rng);
            plateau.mean[c] += noise.std[c] / n.sqrt() * z;
            std[c] = noise.std[c] * (chi2.sample(&mut rng) / (n - 1.0)).sqrt();
        }
        plateau.std = Some(std);
        plateau.count = Some(noise.count.max(2));
    }
    plateaus
}

/// A raw campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct Campaign {
    pub rig: Rig,
    pub steps: Vec<Step>,
    pub sensor: Sensor,
    /// Noise per channel (output unit): the standard deviation of each sample.
    pub noise_std: Vec3,
    /// AR(1) coefficient φ of the noise (a logger's first-order low-pass filter): each channel's
    /// noise is `x_k = φ·x_{k−1} + √(1 − φ²)·σ·z_k`, so its σ stays `noise_std`; 0 is white.
    pub noise_ar1: f64,
    pub rate_hz: f64,
    /// Each set point, the at-rest one included (s).
    pub hold_s: f64,
    /// Each spin-up or spin-down (s).
    pub ramp_s: f64,
    /// At rest after the last spin-down of a position (s); shorter than a detectable plateau.
    pub pause_s: f64,
    /// Turning the sensor from one position's attitude to the next (s).
    pub handling_s: f64,
    /// Peak vibration during handling (g).
    pub vibration_g: f64,
    pub seed: u64,
    /// Also write the rig's measured rate, in rpm, as a column `rpm` (the true rate of each sample).
    pub rpm_column: bool,
}

impl Campaign {
    /// The paper's plan and rig, Table 2's sensor (with K2 when `second_order`), 2 mV of noise at
    /// 250 Hz, 6 s holds.
    pub fn paper(second_order: bool, seed: u64) -> Campaign {
        Campaign {
            rig: paper_rig(),
            steps: paper_steps(),
            sensor: table2_sensor(second_order),
            noise_std: [2e-3; 3],
            noise_ar1: 0.0,
            rate_hz: 250.0,
            hold_s: 6.0,
            ramp_s: 3.0,
            pause_s: 1.0,
            handling_s: 5.0,
            vibration_g: 0.3,
            seed,
            rpm_column: false,
        }
    }
}

/// One hold as generated.
#[derive(Debug, Clone, PartialEq)]
pub struct TrueHold {
    /// Index into the campaign's steps.
    pub position: usize,
    pub set_g: f64,
    /// First and one past the last sample of the hold.
    pub start: u64,
    pub end: u64,
    /// The rig's true rate (rad/s).
    pub omega_rad_s: f64,
    /// Exact specific force at each element (g): constant over the hold.
    pub forces: [Vec3; 3],
    /// Noise-free output.
    pub output: Vec3,
}

/// What a campaign made.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignTruth {
    pub sensor: Sensor,
    pub holds: Vec<TrueHold>,
    pub samples: u64,
}

/// Writes the campaign's log (`t,ux,uy,uz`, one sample a line) to `out`.
pub fn write_campaign<W: Write>(campaign: &Campaign, out: &mut W) -> std::fmt::Result {
    generate(campaign, out).map(|_| ())
}

/// The campaign's log as text, and its truth.
pub fn campaign_csv(campaign: &Campaign) -> (String, CampaignTruth) {
    let mut text = String::new();
    let truth = generate(campaign, &mut text).unwrap_or_else(|e| panic!("writing to a String: {e}"));
    (text, truth)
}

/// Sample-by-sample state of the generator.
struct Writer<'a, W: Write> {
    campaign: &'a Campaign,
    out: &'a mut W,
    rng: Pcg64,
    sample: u64,
    theta: f64,
    /// The AR(1) noise per channel, in units of σ.
    filtered: Vec3,
}

impl<W: Write> Writer<'_, W> {
    fn emit(&mut self, forces: &[Vec3; 3], omega: f64) -> std::fmt::Result {
        let clean = self.campaign.sensor.output(forces);
        let t = self.sample as f64 / self.campaign.rate_hz;
        write!(self.out, "{t:.4}")?;
        let phi = self.campaign.noise_ar1;
        for (c, value) in clean.iter().enumerate() {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            let noise = if phi == 0.0 {
                z
            } else {
                self.filtered[c] = phi * self.filtered[c] + (1.0 - phi * phi).sqrt() * z;
                self.filtered[c]
            };
            write!(self.out, ",{:.7}", value + self.campaign.noise_std[c] * noise)?;
        }
        if self.campaign.rpm_column {
            write!(self.out, ",{:.6}", omega * 60.0 / TAU)?;
        }
        self.out.write_char('\n')?;
        self.sample += 1;
        Ok(())
    }

    fn samples(&self, seconds: f64) -> u64 {
        (seconds * self.campaign.rate_hz).round() as u64
    }

    /// A steady spin (or rest) at `omega`.
    fn hold(&mut self, position: &Position, omega: f64, seconds: f64) -> std::fmt::Result {
        let forces = self.campaign.rig.forces(position, Motion::steady(omega));
        for _ in 0..self.samples(seconds) {
            self.emit(&forces, omega)?;
            self.theta = (self.theta + omega / self.campaign.rate_hz) % TAU;
        }
        Ok(())
    }

    /// A cosine change of rate from `from` to `to`.
    fn ramp(&mut self, position: &Position, from: f64, to: f64, seconds: f64) -> std::fmt::Result {
        let n = self.samples(seconds);
        for i in 0..n {
            let s = i as f64 / n as f64;
            let omega = from + (to - from) * (1.0 - (PI * s).cos()) / 2.0;
            let alpha = (to - from) * PI / (2.0 * seconds) * (PI * s).sin();
            let motion = Motion { theta: self.theta, omega, alpha };
            let forces = self.campaign.rig.forces(position, motion);
            self.emit(&forces, omega)?;
            self.theta = (self.theta + omega / self.campaign.rate_hz) % TAU;
        }
        Ok(())
    }

    /// The arm at rest; the sensor turns from `from` to `to`, with a wobble and vibration.
    fn handling(&mut self, from: &Position, to: &Position, seconds: f64) -> std::fmt::Result {
        let start = from.rotation();
        let end = to.rotation();
        let (axis, angle) = oracle::to_axis_angle(oracle::mul3(oracle::transpose3(start), end));
        let peak = self.campaign.vibration_g;
        // Three tones per axis, random in frequency and phase.
        let tones: Vec<(usize, f64, f64, f64)> = (0..9)
            .map(|k| {
                (k % 3, peak * self.rng.random_range(0.2..1.0) / 3.0, self.rng.random_range(3.0..30.0), {
                    self.rng.random_range(0.0..TAU)
                })
            })
            .collect();
        let n = self.samples(seconds);
        for i in 0..n {
            let s = i as f64 / n as f64;
            let t = i as f64 / self.campaign.rate_hz;
            let smooth = (1.0 - (PI * s).cos()) / 2.0;
            let envelope = (PI * s).sin();
            let wobble = oracle::rot_x(0.05 * envelope * (TAU * 1.3 * t).sin());
            let rotation =
                oracle::mul3(oracle::mul3(start, oracle::axis_angle(axis, smooth * angle)), wobble);
            let mut forces = self.campaign.rig.forces(&Position::attitude(rotation), Motion::steady(0.0));
            let mut shake = [0.0; 3];
            for &(c, amplitude, frequency, phase) in &tones {
                shake[c] += envelope * amplitude * (TAU * frequency * t + phase).sin();
            }
            for element in &mut forces {
                for c in 0..3 {
                    element[c] += shake[c];
                }
            }
            self.emit(&forces, 0.0)?;
        }
        Ok(())
    }
}

fn generate<W: Write>(campaign: &Campaign, out: &mut W) -> Result<CampaignTruth, std::fmt::Error> {
    out.write_str(if campaign.rpm_column { "t,ux,uy,uz,rpm\n" } else { "t,ux,uy,uz\n" })?;
    let mut writer = Writer {
        campaign,
        out,
        rng: Pcg64::seed_from_u64(campaign.seed),
        sample: 0,
        theta: 0.0,
        filtered: [0.0; 3],
    };
    let rig = &campaign.rig;
    let mut holds = Vec::new();
    for (index, step) in campaign.steps.iter().enumerate() {
        if index > 0 {
            writer.handling(&campaign.steps[index - 1].position, &step.position, campaign.handling_s)?;
        }
        let mut omega = 0.0;
        for &set_g in &step.steps_g {
            let target = rig.true_omega(set_g);
            if target != omega {
                writer.ramp(&step.position, omega, target, campaign.ramp_s)?;
            }
            let start = writer.sample;
            writer.hold(&step.position, target, campaign.hold_s)?;
            let forces = rig.forces(&step.position, Motion::steady(target));
            holds.push(TrueHold {
                position: index,
                set_g,
                start,
                end: writer.sample,
                omega_rad_s: target,
                forces,
                output: campaign.sensor.output(&forces),
            });
            omega = target;
        }
        if omega != 0.0 {
            writer.ramp(&step.position, omega, 0.0, campaign.ramp_s)?;
            writer.hold(&step.position, 0.0, campaign.pause_s)?;
        }
    }
    Ok(CampaignTruth { sensor: campaign.sensor.clone(), holds, samples: writer.sample })
}
