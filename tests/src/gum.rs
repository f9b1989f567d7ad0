//! A Monte Carlo check of the uncertainty budget after GUM Supplement 1 (JCGM 101:2008).
//!
//! Each run draws a rig from the stated tolerances (radius, each element offset component, the rate
//! scale, local g, and three mounting angles per position), makes a `centrifuge12` campaign's
//! plateaus from it with a kinematic model written here in the lab frame (not the core's
//! `Plan::element_inputs`), adds the noise of each plateau mean, and calibrates with the nominal
//! plan. The budget's ±2u intervals must cover the truth in about 95% of the estimates, and its u
//! must match the scatter of the estimates.

use accelcal::plan::{Centrifuge, Plan, Position, RigUncertainty, centrifuge12};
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

type Mat = [[f64; 3]; 3];

fn mat_mul(a: &Mat, b: &Mat) -> Mat {
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

fn apply(m: &Mat, v: Vec3) -> Vec3 {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

fn apply_transposed(m: &Mat, v: Vec3) -> Vec3 {
    [0, 1, 2].map(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2])
}

/// Elementary rotations about x, then y, then z (sensor frame), composed.
fn mount_rotation(angles: Vec3) -> Mat {
    let (sx, cx) = angles[0].sin_cos();
    let (sy, cy) = angles[1].sin_cos();
    let (sz, cz) = angles[2].sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
    let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
    let rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
    mat_mul(&rz, &mat_mul(&ry, &rx))
}

/// The sensor-to-lab matrix of a position: the lab has the spin axis along +Z, the arm along +X
/// with the mount centre at (R0, 0, 0). The axis toward the centre maps to −X, the up axis to +Z.
fn sensor_to_lab(position: &Position) -> Mat {
    let Some(toward) = position.toward_centre else { panic!("a centrifuge position") };
    let inward = toward.unit();
    let up = position.up.unit();
    // Lab X is −inward, lab Z is up, lab Y = Z × X, all in sensor coordinates; the rows of the
    // lab-to-sensor matrix's transpose.
    let x = [-inward[0], -inward[1], -inward[2]];
    let z = up;
    let y = [z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]];
    // Rows = lab axes in sensor coordinates: this is lab-from-sensor.
    [x, y, z]
}

/// Specific force (g of the plan) at each element, from the lab-frame kinematics: the element at
/// `c + M·p` turns about the lab Z axis at ω, so its acceleration is `−ω²·(x, y, 0)`; the specific
/// force is that minus gravity `(0, 0, −g_true)`, seen in the sensor frame.
pub fn lab_frame_inputs(plan: &Plan, rig: &TrueRig, position_index: usize, set_g: f64) -> [Vec3; 3] {
    let Some(c) = centrifuge(plan) else { panic!("a centrifuge plan") };
    let position = &plan.positions[position_index];
    // The rig was driven at the rate the plan asks for, ω² = set·g/R0 (nominal values).
    let omega2 = set_g * c.gravity_m_s2 / c.radius_m * rig.rate_scale * rig.rate_scale;
    let lab_from_sensor = mat_mul(&sensor_to_lab(position), &mount_rotation(rig.mounts[position_index]));
    let mut out = [[0.0; 3]; 3];
    for (element, input) in out.iter_mut().enumerate() {
        let offset = apply(&lab_from_sensor, rig.element_positions_m[element]);
        let place = [rig.radius_m + offset[0], offset[1], offset[2]];
        let acceleration = [-omega2 * place[0], -omega2 * place[1], 0.0];
        let g_true = c.gravity_m_s2 * rig.gravity_scale;
        let specific = [acceleration[0], acceleration[1], acceleration[2] + g_true];
        let sensor = apply_transposed(&lab_from_sensor, specific);
        *input = sensor.map(|v| v / c.gravity_m_s2);
    }
    out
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
