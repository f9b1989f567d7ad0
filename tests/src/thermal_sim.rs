//! An independent generator of campaigns at several temperatures, for the thermal model's tests.
//!
//! Its sensor's parameters are polynomials in `T − T_ref` written out here, per parameter of the
//! oracle's own sensor model ([`crate::oracle::Sensor`]), and the plateaus come from the oracle's rig
//! ([`crate::oracle::from_plan`]) with the white averaging noise of [`crate::rig_sim`]; nothing of
//! accelcal's thermal model or simulator is used, so the truth a test compares with is this file's.

use crate::oracle::{RigErrors, Sensor, from_plan};
use crate::rig_sim::{PlateauNoise, noisy_plateau_table, table2_sensor};
use accelcal::plan::{Plan, RigUncertainty, centrifuge12, tumble6};
use accelcal::solve::joint::Source;
use accelcal::{Plateau, Vec3};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

/// A sensor whose every parameter is `p(T) = p₀ + Σ_d p_d·(T − T_ref)^d`.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalSensor {
    pub reference_c: f64,
    /// The parameters at `T_ref`.
    pub base: Sensor,
    /// `per_degree[d − 1]`: each parameter's coefficient of `(T − T_ref)^d` (per °C^d).
    pub per_degree: Vec<Sensor>,
}

impl ThermalSensor {
    /// The parameters at `temperature_c`.
    pub fn at(&self, temperature_c: f64) -> Sensor {
        let dt = temperature_c - self.reference_c;
        let mut sensor = self.base.clone();
        for (index, coefficients) in self.per_degree.iter().enumerate() {
            let power = dt.powi(index as i32 + 1);
            for c in 0..3 {
                sensor.bias[c] += coefficients.bias[c] * power;
                sensor.k2[c] += coefficients.k2[c] * power;
                for j in 0..3 {
                    sensor.k[c][j] += coefficients.k[c][j] * power;
                }
            }
        }
        sensor
    }

    /// The paper's Table 2 sensor (linear) at 25 °C, its bias and scale factors quadratic in
    /// temperature, its cross-couplings constant: per channel a bias slope of 1 to 2 mg/°C with −10
    /// to −20 µg/°C² of curvature, scale factors −150 to −300 ppm/°C with 1.5 to 3 ppm/°C², the
    /// orders of an industrial MEMS part's datasheet.
    pub fn quadratic() -> ThermalSensor {
        let base = table2_sensor(false);
        let zero = Sensor { bias: [0.0; 3], k: [[0.0; 3]; 3], k2: [0.0; 3] };
        let mut slope = zero.clone();
        let mut curvature = zero;
        for c in 0..3 {
            let f = 1.0 + c as f64 / 2.0;
            let k = base.k[c][c];
            slope.bias[c] = 1e-3 * f * k;
            curvature.bias[c] = -1e-5 * f * k;
            slope.k[c][c] = -1.5e-4 * f * k;
            curvature.k[c][c] = 1.5e-6 * f * k;
        }
        ThermalSensor { reference_c: 25.0, base, per_degree: vec![slope, curvature] }
    }

    /// The true degree of each group (bias, scale factors, cross-couplings, second-order terms): the
    /// highest `d` with a non-zero coefficient.
    pub fn degrees(&self) -> [usize; 4] {
        let mut degrees = [0; 4];
        for (index, c) in self.per_degree.iter().enumerate() {
            let d = index + 1;
            let nonzero = |values: Vec<f64>| values.iter().any(|v| *v != 0.0);
            if nonzero(c.bias.to_vec()) {
                degrees[0] = d;
            }
            if nonzero((0..3).map(|i| c.k[i][i]).collect()) {
                degrees[1] = d;
            }
            if nonzero((0..9).filter(|k| k / 3 != k % 3).map(|k| c.k[k / 3][k % 3]).collect()) {
                degrees[2] = d;
            }
            if nonzero(c.k2.to_vec()) {
                degrees[3] = d;
            }
        }
        degrees
    }

    /// The true coefficient of `(T − T_ref)^degree` of regressor `regressor` (0 the bias, 1 to 3
    /// the input axes) on `channel`.
    /// Zero above the sensor's degree; regressor 4 is the own-axis second-order term.
    pub fn coefficient(&self, channel: usize, regressor: usize, degree: usize) -> f64 {
        let sensor = if degree == 0 { Some(&self.base) } else { self.per_degree.get(degree - 1) };
        match (sensor, regressor) {
            (None, _) => 0.0,
            (Some(sensor), 0) => sensor.bias[channel],
            (Some(sensor), 4) => sensor.k2[channel],
            (Some(sensor), r) => sensor.k[channel][r - 1],
        }
    }
}

/// As [`plateaus_at`], each plateau's recorded temperature off the true one by a normal error of
/// `u_k` (a temperature sensor's standard uncertainty), drawn per plateau from `seed`.
pub fn plateaus_read_at(
    plan: &Plan,
    sensor: &ThermalSensor,
    temperature_c: f64,
    noise: &PlateauNoise,
    u_k: f64,
    seed: u64,
) -> Vec<Plateau> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut plateaus = plateaus_at(plan, sensor, temperature_c, noise);
    for plateau in &mut plateaus {
        let z: f64 = StandardNormal.sample(&mut rng);
        plateau.temperature_c = Some(temperature_c + u_k * z);
    }
    plateaus
}

/// One file of a campaign: its plan and its noisy plateaus at `temperature_c`, each carrying it.
pub fn plateaus_at(
    plan: &Plan,
    sensor: &ThermalSensor,
    temperature_c: f64,
    noise: &PlateauNoise,
) -> Vec<Plateau> {
    let (rig, steps) = from_plan(plan);
    let mut plateaus = noisy_plateau_table(&rig, &steps, &sensor.at(temperature_c), noise);
    for plateau in &mut plateaus {
        plateau.temperature_c = Some(temperature_c);
    }
    plateaus
}

/// The campaign: tumble6 in a chamber at −40, −10, 25, 55 and 85 °C and a centrifuge12 run
/// at 25 °C, as six files; 2 mV of noise, 1500 samples a plateau.
pub fn chamber_campaign(sensor: &ThermalSensor, seed: u64) -> Vec<Source> {
    chamber_campaign_read(sensor, seed, 0.0)
}

/// [`chamber_campaign`] with each plateau's temperature read with a standard uncertainty of `u_k`.
pub fn chamber_campaign_read(sensor: &ThermalSensor, seed: u64, u_k: f64) -> Vec<Source> {
    let mut sources = Vec::new();
    for (k, &t) in [-40.0, -10.0, 25.0, 55.0, 85.0].iter().enumerate() {
        let noise = PlateauNoise { std: [2e-3; 3], count: 1500, seed: seed * 16 + k as u64 };
        let plan = tumble6();
        let plateaus = plateaus_read_at(&plan, sensor, t, &noise, u_k, seed * 16 + 8 + k as u64);
        sources.push(Source { name: format!("tumble_{t}C.csv"), plan, plateaus });
    }
    let noise = PlateauNoise { std: [2e-3; 3], count: 1500, seed: seed * 16 + 7 };
    let plan = centrifuge12();
    let plateaus = plateaus_read_at(&plan, sensor, 25.0, &noise, u_k, seed * 16 + 15);
    sources.push(Source { name: "centrifuge_25C.csv".into(), plan, plateaus });
    sources
}

/// The six static orientations' true specific force (g, from the oracle's rig at rest) and the
/// sensor's mean outputs there at `temperature_c`, averaged over `noise.count` samples.
pub fn static_readings(
    sensor: &ThermalSensor,
    temperature_c: f64,
    noise: &PlateauNoise,
) -> Vec<(Vec3, Vec3)> {
    let plan = tumble6();
    let (rig, steps) = from_plan(&plan);
    let plateaus = plateaus_at(&plan, sensor, temperature_c, noise);
    plateaus.iter().map(|p| (rig.plateau_forces(&steps[p.position].position, 0.0)[0], p.mean)).collect()
}

/// [`chamber_campaign`] on a rig that really was off its plan: errors drawn from `tolerances`
/// (normal, with the standard uncertainties the plans state), as a lab's would be. The centrifuge's
/// radius, rate scale and element offsets are its own; the local gravity is the same for every
/// file; each file's positions are mounted anew, each with its own small rotation. Every plan
/// states the tolerances that apply to its rig.
pub fn chamber_campaign_on_drawn_rig(
    sensor: &ThermalSensor,
    seed: u64,
    tolerances: &RigUncertainty,
) -> Vec<Source> {
    let mut rng = Pcg64::seed_from_u64(seed ^ 0x7269_6762);
    let mut draw = |u: Option<f64>| -> f64 {
        let z: f64 = StandardNormal.sample(&mut rng);
        u.unwrap_or(0.0) * z
    };
    let gravity_rel = draw(tolerances.gravity_rel);
    let centrifuge_errors = RigErrors {
        radius_m: draw(tolerances.radius_m),
        rate_scale: draw(tolerances.rate_rel),
        gravity_m_s2: 0.0,
        element_offsets_m: [[0.0; 3]; 3].map(|e: Vec3| e.map(|_| draw(tolerances.element_positions_m))),
    };
    let static_tolerances = RigUncertainty {
        alignment_deg: tolerances.alignment_deg,
        gravity_rel: tolerances.gravity_rel,
        ..RigUncertainty::default()
    };
    let alignment_rad = tolerances.alignment_deg.map(f64::to_radians);
    let mut files: Vec<(String, Plan, f64, RigErrors)> = [-40.0, -10.0, 25.0, 55.0, 85.0]
        .iter()
        .map(|&t| {
            let plan = Plan { rig_uncertainty: Some(static_tolerances.clone()), ..tumble6() };
            (format!("tumble_{t}C.csv"), plan, t, RigErrors::default())
        })
        .collect();
    let plan = Plan { rig_uncertainty: Some(tolerances.clone()), ..centrifuge12() };
    files.push(("centrifuge_25C.csv".into(), plan, 25.0, centrifuge_errors));
    let mut sources = Vec::new();
    for (k, (name, plan, t, errors)) in files.into_iter().enumerate() {
        let (mut rig, mut steps) = from_plan(&plan);
        rig.errors = RigErrors { gravity_m_s2: rig.gravity_m_s2 * gravity_rel, ..errors };
        for step in &mut steps {
            step.position.misalignment_rad = [draw(alignment_rad), draw(alignment_rad), draw(alignment_rad)];
        }
        let noise = PlateauNoise { std: [2e-3; 3], count: 1500, seed: seed * 16 + k as u64 };
        let mut plateaus = noisy_plateau_table(&rig, &steps, &sensor.at(t), &noise);
        for plateau in &mut plateaus {
            plateau.temperature_c = Some(t);
        }
        sources.push(Source { name, plan, plateaus });
    }
    sources
}
