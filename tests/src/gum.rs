//! A Monte Carlo check of the uncertainty budget after GUM Supplement 1 (JCGM 101:2008).
//!
//! Each run draws a rig from the stated tolerances (radius, each element offset component, the rate
//! scale, local g, and three mounting angles per position), makes a `centrifuge12` campaign's
//! plateaus from it with the independent kinematic oracle ([`crate::oracle`], not the core's
//! `Plan::element_inputs`), adds the noise of each plateau mean, and calibrates with the nominal
//! plan. The budget's ±2u intervals must cover the truth in about 95% of the estimates, and its u
//! must match the scatter of the estimates.

use crate::oracle;
use accelcal::plan::{Centrifuge, Plan, RigUncertainty, centrifuge12};
use accelcal::simulate::plateaus::{second_order_paper, table2_model};
use accelcal::solve::{Method, ModelKind, SolveOptions, calibrate, lsq};
use accelcal::uncertainty::{budget, parameter_vector};
use accelcal::{Plateau, SensorModel, Vec3};

/// The tolerances of the issue: 0.2 mm radius, 0.1 mm lever arm, 5e-5 rate, 0.05° per mount, 1e-5 g.
pub fn issue_tolerances() -> RigUncertainty {
    RigUncertainty {
        radius_m: Some(2e-4),
        element_positions_m: Some(1e-4),
        rate_rel: Some(5e-5),
        alignment_deg: Some(0.05),
        gravity_rel: Some(1e-5),
        temperature_k: None,
    }
}

/// A small seeded generator (SplitMix64) with normal deviates by Box–Muller.
#[derive(Debug, Clone)]
pub struct Normal {
    state: u64,
    spare: Option<f64>,
}

impl Normal {
    pub fn new(seed: u64) -> Normal {
        Normal { state: seed ^ 0x9E37_79B9_7F4A_7C15, spare: None }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal deviate.
    pub fn sample(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let (u, v) = (self.uniform(), self.uniform());
        let r = (-2.0 * u.ln()).sqrt();
        let angle = std::f64::consts::TAU * v;
        self.spare = Some(r * angle.sin());
        r * angle.cos()
    }
}

/// One rig as it really was.
#[derive(Debug, Clone)]
pub struct TrueRig {
    pub radius_m: f64,
    pub element_positions_m: [Vec3; 3],
    pub rate_scale: f64,
    pub gravity_scale: f64,
    /// Mounting angles (rad) per position, about the sensor's x, y, z.
    pub mounts: Vec<Vec3>,
}

impl TrueRig {
    pub fn draw(plan: &Plan, tolerances: &RigUncertainty, random: &mut Normal) -> TrueRig {
        let Some(c) = centrifuge(plan) else { panic!("a centrifuge plan") };
        let mut draw = |u: Option<f64>| u.unwrap_or(0.0) * random.sample();
        let radius_m = c.radius_m + draw(tolerances.radius_m);
        let mut element_positions_m = c.element_positions_m;
        for p in &mut element_positions_m {
            for v in p.iter_mut() {
                *v += draw(tolerances.element_positions_m);
            }
        }
        let rate_scale = 1.0 + draw(tolerances.rate_rel);
        let gravity_scale = 1.0 + draw(tolerances.gravity_rel);
        let alignment = tolerances.alignment_deg.map(f64::to_radians);
        let mounts =
            plan.positions.iter().map(|_| [draw(alignment), draw(alignment), draw(alignment)]).collect();
        TrueRig { radius_m, element_positions_m, rate_scale, gravity_scale, mounts }
    }
}

fn centrifuge(plan: &Plan) -> Option<&Centrifuge> {
    match &plan.rig {
        accelcal::plan::Rig::Centrifuge(c) => Some(c),
        _ => None,
    }
}

/// Specific force (g of the plan) at each element of position `position_index` at `set_g`, on the
/// true rig, from the independent kinematic oracle ([`crate::oracle`]): the rig turns at the rate
/// the plan asks for times its true rate scale, with its true radius, offsets, g and mounting.
pub fn lab_frame_inputs(plan: &Plan, rig: &TrueRig, position_index: usize, set_g: f64) -> [Vec3; 3] {
    let (mut oracle_rig, steps) = oracle::from_plan(plan);
    let Some(c) = centrifuge(plan) else { panic!("a centrifuge plan") };
    oracle_rig.errors = oracle::RigErrors {
        radius_m: rig.radius_m - c.radius_m,
        rate_scale: rig.rate_scale - 1.0,
        gravity_m_s2: c.gravity_m_s2 * (rig.gravity_scale - 1.0),
        element_offsets_m: [0, 1, 2]
            .map(|e| [0, 1, 2].map(|k| rig.element_positions_m[e][k] - c.element_positions_m[e][k])),
    };
    let mut position = steps[position_index].position.clone();
    position.misalignment_rad = rig.mounts[position_index];
    oracle_rig.plateau_forces(&position, set_g)
}

/// Output of element `channel` for its input, `U = U0 + K·a (+ K2·a²)`.
fn output(model: &SensorModel, channel: usize, a: Vec3) -> f64 {
    let row = model.matrix[channel];
    let k2 = model.second_order.map_or(0.0, |k| k[channel]);
    model.bias[channel] + row[0] * a[0] + row[1] * a[1] + row[2] * a[2] + k2 * a[channel] * a[channel]
}

#[derive(Debug, Clone)]
pub struct CoverageConfig {
    pub runs: usize,
    pub first_seed: u64,
    pub method: Method,
    pub model: ModelKind,
    /// Standard deviation of one sample per channel (V), and samples per plateau.
    pub noise_std: Vec3,
    pub count: u64,
    pub tolerances: RigUncertainty,
}

impl Default for CoverageConfig {
    fn default() -> CoverageConfig {
        CoverageConfig {
            runs: 1000,
            first_seed: 1,
            method: Method::Lsq,
            model: ModelKind::Linear,
            noise_std: [1e-3, 1.5e-3, 1.5e-3],
            count: 500,
            tolerances: issue_tolerances(),
        }
    }
}

/// One parameter over all runs.
#[derive(Debug, Clone)]
pub struct CoverageRow {
    pub name: String,
    pub truth: f64,
    /// Sample standard deviation of the estimates about the truth's mean offset.
    pub scatter: f64,
    /// RMS of the budget's combined standard uncertainty.
    pub reported: f64,
    /// RMS of the noise-only (type A) part.
    pub type_a: f64,
    /// Fraction of runs with the truth inside ±2u.
    pub coverage: f64,
    /// Fraction with the truth inside ±2u_A (type A alone).
    pub coverage_type_a: f64,
}

impl CoverageRow {
    /// Analytic u over the Monte Carlo scatter.
    pub fn ratio(&self) -> f64 {
        self.reported / self.scatter
    }
}

/// The truth of a config: Table 2 (Zhang et al. 2022), with the paper's K2 when quadratic.
pub fn truth_model(kind: ModelKind) -> SensorModel {
    let mut model = table2_model();
    if kind == ModelKind::Quadratic {
        model.second_order = Some(second_order_paper());
    }
    model
}

/// The plateaus of one campaign on `rig`, noise from `random`.
pub fn campaign(
    plan: &Plan,
    rig: &TrueRig,
    truth: &SensorModel,
    config: &CoverageConfig,
    random: &mut Normal,
) -> Vec<Plateau> {
    let mut plateaus = Vec::new();
    for (index, position) in plan.positions.iter().enumerate() {
        for &set in &position.steps_g {
            let inputs = lab_frame_inputs(plan, rig, index, set);
            let mean = [0, 1, 2].map(|c| {
                output(truth, c, inputs[c])
                    + config.noise_std[c] / (config.count as f64).sqrt() * random.sample()
            });
            let mut plateau = Plateau::new(index, set, mean);
            plateau.std = Some(config.noise_std);
            plateau.count = Some(config.count);
            plateaus.push(plateau);
        }
    }
    plateaus
}

/// Runs the study; panics (naming the run) when a calibration or budget fails.
pub fn coverage_study(config: &CoverageConfig) -> Vec<CoverageRow> {
    let mut plan = centrifuge12();
    plan.rig_uncertainty = Some(config.tolerances.clone());
    let truth_model = truth_model(config.model);
    let truth = parameter_vector(&truth_model, config.model);
    let names = lsq::parameter_names(config.model);
    let options = SolveOptions {
        method: config.method,
        model: accelcal::solve::ModelChoice::Fixed(config.model),
        ..SolveOptions::default()
    };
    let width = truth.len();
    let mut estimates = vec![Vec::with_capacity(config.runs); width];
    let mut reported_sq = vec![0.0; width];
    let mut type_a_sq = vec![0.0; width];
    let mut covered = vec![0usize; width];
    let mut covered_a = vec![0usize; width];
    for run in 0..config.runs {
        let mut random = Normal::new(config.first_seed + run as u64);
        let rig = TrueRig::draw(&plan, &config.tolerances, &mut random);
        let plateaus = campaign(&plan, &rig, &truth_model, config, &mut random);
        let solution = calibrate(&plan, &plateaus, &options).unwrap_or_else(|e| panic!("run {run}: {e}"));
        let b = budget(&plan, &plateaus, &solution, &options)
            .unwrap_or_else(|e| panic!("budget of run {run}: {e}"));
        let estimate = parameter_vector(&solution.calibration.model, config.model);
        let u = b.standard();
        let u_a = &b.contributions[0].standard;
        for p in 0..width {
            estimates[p].push(estimate[p]);
            reported_sq[p] += u[p] * u[p];
            type_a_sq[p] += u_a[p] * u_a[p];
            let error = (estimate[p] - truth[p]).abs();
            if error <= 2.0 * u[p] {
                covered[p] += 1;
            }
            if error <= 2.0 * u_a[p] {
                covered_a[p] += 1;
            }
        }
    }
    let runs = config.runs as f64;
    (0..width)
        .map(|p| {
            let mean = estimates[p].iter().sum::<f64>() / runs;
            let variance = estimates[p].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (runs - 1.0);
            CoverageRow {
                name: names[p].clone(),
                truth: truth[p],
                scatter: variance.sqrt(),
                reported: (reported_sq[p] / runs).sqrt(),
                type_a: (type_a_sq[p] / runs).sqrt(),
                coverage: covered[p] as f64 / runs,
                coverage_type_a: covered_a[p] as f64 / runs,
            }
        })
        .collect()
}

/// The table the example prints (and the README shows).
pub fn format_coverage(rows: &[CoverageRow], config: &CoverageConfig) -> String {
    let t = &config.tolerances;
    let mut out = format!(
        "GUM Monte Carlo (JCGM 101): {} runs, {} {}, centrifuge12, Table 2 truth; rig drawn from u(R0) = {} m, \
         u(p) = {} m, u(ω)/ω = {}, u(mount) = {}°, u(g)/g = {}; noise {:?} V, {} samples per plateau\n",
        config.runs,
        config.method,
        config.model.name(),
        t.radius_m.unwrap_or(0.0),
        t.element_positions_m.unwrap_or(0.0),
        t.rate_rel.unwrap_or(0.0),
        t.alignment_deg.unwrap_or(0.0),
        t.gravity_rel.unwrap_or(0.0),
        config.noise_std,
        config.count
    );
    out.push_str(&format!(
        "{:<6} {:>12} {:>11} {:>11} {:>8} {:>10} {:>11} {:>12}\n",
        "param", "truth", "MC scatter", "budget u", "u/scat", "cover ±2u", "type A u", "cover ±2u_A"
    ));
    for r in rows {
        out.push_str(&format!(
            "{:<6} {:>12.5e} {:>11.3e} {:>11.3e} {:>8.3} {:>9.1}% {:>11.3e} {:>11.1}%\n",
            r.name,
            r.truth,
            r.scatter,
            r.reported,
            r.ratio(),
            100.0 * r.coverage,
            r.type_a,
            100.0 * r.coverage_type_a
        ));
    }
    let total: f64 = rows.iter().map(|r| r.coverage).sum::<f64>() / rows.len().max(1) as f64;
    let total_a: f64 = rows.iter().map(|r| r.coverage_type_a).sum::<f64>() / rows.len().max(1) as f64;
    out.push_str(&format!(
        "all parameters: ±2u covers the truth in {:.1}% of the estimates (type A alone: {:.1}%)\n",
        100.0 * total,
        100.0 * total_a
    ));
    out
}
