//! The free plan: the ellipsoid fit of static intervals in arbitrary orientations (Tedaldi, Pretto and
//! Menegatti, ICRA 2014, as in imu_tk), checked on intervals made here from an independent truth, on
//! simulated hand-held logs, and on imucal's recorded session.
//!
//! Only the bias and the metric `K⁻ᵀK⁻¹` are free of the gauge (a rotation of the input frame), so
//! every accuracy check compares those, never `K` itself.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use accelcal::formats::calibration_json::{read_calibration_json, write_calibration_json};
use accelcal::plan;
use accelcal::raw::SampleBlock;
use accelcal::raw::assign::{AssignOptions, assign};
use accelcal::raw::detect::{DetectOptions, detect_blocks};
use accelcal::raw::reader::{ColumnRef, RawReader, ReadOptions, TimeSource};
use accelcal::simulate::handheld::{Handheld, HandheldConfig};
use accelcal::solve::free::{GAUGE, coverage, metric_with_uncertainty};
use accelcal::solve::{Method, Solution, SolveOptions, calibrate};
use accelcal::{Error, Mat3, Plateau, SensorModel, Vec3};

/// A small seeded generator (SplitMix64) and normal draws (Box–Muller), independent of the core's.
struct Random(u64);

impl Random {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// A uniformly random rotation (unit quaternion from four normals) applied to `v`.
    fn rotate(&mut self, v: Vec3) -> Vec3 {
        let q = [self.normal(), self.normal(), self.normal(), self.normal()];
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        let [w, x, y, z] = q.map(|c| c / n);
        let r = [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
        ];
        [0, 1, 2].map(|i| (0..3).map(|j| r[i][j] * v[j]).sum())
    }
}

/// A sensor in counts with cross-coupling that is not upper triangular (so a fit that compared `K`
/// itself, not the metric, would fail), near imucal's scale and bias.
fn truth() -> SensorModel {
    SensorModel::linear(
        [-6.0, -48.3, -29.0],
        [[2046.0, 14.3, -22.4], [-16.0, 2040.5, 47.4], [43.0, -23.1, 2107.0]],
    )
}

/// Inverse of a 3×3 matrix by cofactors.
fn inverse(m: &Mat3) -> Mat3 {
    let c = |r: usize, k: usize| {
        let (r1, r2, k1, k2) = ((r + 1) % 3, (r + 2) % 3, (k + 1) % 3, (k + 2) % 3);
        m[r1][k1] * m[r2][k2] - m[r1][k2] * m[r2][k1]
    };
    let det: f64 = (0..3).map(|k| m[0][k] * c(0, k)).sum();
    std::array::from_fn(|i| std::array::from_fn(|j| c(j, i) / det))
}

/// `K⁻ᵀK⁻¹`, computed here.
fn metric_of(model: &SensorModel) -> Mat3 {
    let p = inverse(&model.matrix);
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| p[k][i] * p[k][j]).sum()))
}

/// `intervals` static intervals of `count` samples with noise `std` (counts): the up direction is a
/// random rotation of +Z, the output `U = K·a + U0` with the mean's noise `std/√count`.
fn intervals(seed: u64, intervals: usize, std: f64, count: u64) -> Vec<Plateau> {
    let mut random = Random(seed);
    let model = truth();
    (0..intervals)
        .map(|k| {
            let a = random.rotate([0.0, 0.0, 1.0]);
            let clean: Vec3 =
                [0, 1, 2].map(|i| model.bias[i] + (0..3).map(|j| model.matrix[i][j] * a[j]).sum::<f64>());
            let mean = clean.map(|u| u + std / (count as f64).sqrt() * random.normal());
            Plateau { std: Some([std; 3]), count: Some(count), ..Plateau::new(k, 0.0, mean) }
        })
        .collect()
}

fn options() -> SolveOptions {
    SolveOptions { output_unit: "counts".to_string(), ..SolveOptions::default() }
}

fn free_fit(plateaus: &[Plateau]) -> accelcal::Result<Solution> {
    calibrate(&plan::free(), plateaus, &options())
}

/// The bias and the six metric entries with their standard uncertainties.
fn rotation_free(solution: &Solution) -> ([f64; 9], [f64; 9]) {
    let calibration = &solution.calibration;
    let u = calibration.uncertainty.as_ref().unwrap();
    let (m, s) = metric_with_uncertainty(&calibration.model, solution.covariance.as_ref().unwrap()).unwrap();
    let upper = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
    let mut value = [0.0; 9];
    let mut sigma = [0.0; 9];
    value[..3].copy_from_slice(&calibration.model.bias);
    sigma[..3].copy_from_slice(&u.bias);
    for (k, &(i, j)) in upper.iter().enumerate() {
        value[3 + k] = m[i][j];
        sigma[3 + k] = s[i][j];
    }
    (value, sigma)
}

fn truth_values() -> [f64; 9] {
    let model = truth();
    let m = metric_of(&model);
    [model.bias[0], model.bias[1], model.bias[2], m[0][0], m[0][1], m[0][2], m[1][1], m[1][2], m[2][2]]
}

#[test]
fn noise_free_intervals_give_the_bias_and_metric_exactly() {
    let mut plateaus = intervals(7, 14, 7.0, 400);
    let mut random = Random(99);
    let model = truth();
    for p in &mut plateaus {
        let a = random.rotate([0.0, 0.0, 1.0]);
        p.mean = [0, 1, 2].map(|i| model.bias[i] + (0..3).map(|j| model.matrix[i][j] * a[j]).sum::<f64>());
    }
    let solution = free_fit(&plateaus).unwrap();
    assert_eq!(solution.calibration.method, Method::Ellipsoid);
    let k = solution.calibration.model.matrix;
    // The gauge: upper triangular with a positive diagonal.
    assert_eq!([k[1][0], k[2][0], k[2][1]], [0.0; 3]);
    assert!(k[0][0] > 0.0 && k[1][1] > 0.0 && k[2][2] > 0.0);
    let (value, _) = rotation_free(&solution);
    let expected = truth_values();
    for i in 0..9 {
        let scale = if i < 3 { 1.0 } else { expected[3].abs() };
        assert!((value[i] - expected[i]).abs() < 1e-8 * scale, "{i}: {} vs {}", value[i], expected[i]);
    }
    // K itself is only equal up to a rotation: its lower triangle differs from the truth's.
    assert!((k[1][0] - model.matrix[1][0]).abs() > 10.0);
}

/// Coverage over 200 seeds: each of the bias and metric entries lies within 2σ of the truth in
/// about 95% of the fits (binomial σ of the rate 1.5%).
#[test]
fn uncertainties_cover_the_truth_over_seeds() {
    let seeds = 200;
    let expected = truth_values();
    let mut inside = [0usize; 9];
    let mut chi2 = 0.0;
    for seed in 0..seeds {
        let plateaus = intervals(1000 + seed, 24, 7.0, 400);
        let solution = free_fit(&plateaus).unwrap();
        chi2 += solution.calibration.fit.chi2_dof.unwrap();
        let (value, sigma) = rotation_free(&solution);
        for i in 0..9 {
            if (value[i] - expected[i]).abs() <= 2.0 * sigma[i] {
                inside[i] += 1;
            }
        }
    }
    let rates: Vec<f64> = inside.iter().map(|&n| n as f64 / seeds as f64).collect();
    let pooled = inside.iter().sum::<usize>() as f64 / (9 * seeds) as f64;
    println!(
        "2σ coverage over {seeds} seeds (U0x U0y U0z Mxx Mxy Mxz Myy Myz Mzz): {rates:.3?}, pooled {pooled:.3}, mean χ²/dof {:.3}",
        chi2 / seeds as f64
    );
    for (i, rate) in rates.iter().enumerate() {
        assert!((0.90..=0.99).contains(rate), "parameter {i}: {rate}");
    }
    assert!((0.93..=0.975).contains(&pooled), "pooled {pooled}");
    assert!((0.85..1.15).contains(&(chi2 / seeds as f64)));
}

#[test]
fn too_few_or_badly_spread_intervals_are_refused_or_warned() {
    // Nine intervals: exactly determined, refused.
    let nine = intervals(3, 9, 7.0, 400);
    match free_fit(&nine) {
        Err(Error::Undetermined { parameters, reason }) => {
            assert_eq!(parameters.len(), 9);
            assert!(
                reason.contains("at least 10 static intervals") && reason.contains("the data have 9"),
                "{reason}"
            );
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    assert!(free_fit(&intervals(3, 10, 7.0, 400)).is_ok());
    // Six axis-aligned intervals: refused, pointing at tumble6.
    let model = truth();
    let six: Vec<Plateau> = (0..6)
        .map(|k| {
            let mut a = [0.0; 3];
            a[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
            Plateau::new(k, 0.0, model.output(a))
        })
        .collect();
    let message = free_fit(&six).unwrap_err().to_string();
    assert!(message.contains("tumble6"), "{message}");
    // Every up direction with z > 0.3: fitted, with a warning to add −Z up.
    let mut random = Random(5);
    let upper: Vec<Plateau> = (0..16)
        .map(|k| {
            let a = loop {
                let a = random.rotate([0.0, 0.0, 1.0]);
                if a[2] > 0.3 {
                    break a;
                }
            };
            let u = model.output(a).map(|v| v + 0.3 * random.normal());
            Plateau { std: Some([7.0; 3]), count: Some(500), ..Plateau::new(k, 0.0, u) }
        })
        .collect();
    let solution = free_fit(&upper).unwrap();
    assert!(
        solution.warnings.iter().any(|w| w.contains("add orientations with −Z up")),
        "{:?}",
        solution.warnings
    );
    // Paper and ferraris refuse a free plan.
    for method in [Method::Paper, Method::Ferraris] {
        let options = SolveOptions { method, ..options() };
        assert!(calibrate(&plan::free(), &upper, &options).is_err());
    }
}

#[test]
fn an_interval_that_was_not_static_is_left_out() {
    let mut plateaus = intervals(21, 20, 7.0, 400);
    // A push of about 0.01 g along the output during interval 8: some 60 standard deviations of a mean.
    for c in 0..3 {
        plateaus[7].mean[c] += 12.0;
    }
    let solution = free_fit(&plateaus).unwrap();
    let excluded = &solution.calibration.fit.excluded;
    assert_eq!(excluded.len(), 1);
    assert_eq!(excluded[0].plateau, 7);
    assert!(
        solution.warnings.iter().any(|w| w.contains("interval 8 left out as an outlier")),
        "{:?}",
        solution.warnings
    );
    // Without it the fit agrees with the noise and with the truth.
    assert_eq!(solution.calibration.fit.adequate, Some(true));
    assert!(solution.calibration.fit.chi2_dof.unwrap() < 2.0);
    let expected = truth_values();
    let (value, sigma) = rotation_free(&solution);
    let worst = (0..9).map(|i| (value[i] - expected[i]).abs() / sigma[i]).fold(0.0, f64::max);
    assert!(worst < 4.0, "{worst}");
    // With the outlier test off the push stays in: the χ² test fails and the uncertainties grow.
    let off = SolveOptions { outlier_threshold: None, ..options() };
    let kept = calibrate(&plan::free(), &plateaus, &off).unwrap();
    assert_eq!(kept.calibration.fit.adequate, Some(false));
    assert!(kept.warnings.iter().any(|w| w.contains("Birge")));
    assert!(free_fit(&intervals(21, 20, 7.0, 400)).unwrap().calibration.fit.excluded.is_empty());
}

#[test]
fn coverage_measures_the_largest_gap() {
    let axes: Vec<Vec3> = (0..6)
        .map(|k| {
            let mut a = [0.0; 3];
            a[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
            a
        })
        .collect();
    // The six axes leave gaps around the cube's corners: 54.7° (arccos 1/√3).
    let six = coverage(&axes);
    assert!((six.largest_gap_deg - 54.7356).abs() < 1.0, "{}", six.largest_gap_deg);
    // Without −Z the gap is around −Z, 90° wide.
    let five = coverage(&axes[..5]);
    assert!((five.largest_gap_deg - 90.0).abs() < 1e-6 && five.nearest_axis == "−Z", "{five:?}");
    assert_eq!(coverage(&[]).largest_gap_deg, 180.0);
}

#[test]
fn the_json_states_the_gauge_and_reads_back() {
    let solution = free_fit(&intervals(11, 16, 7.0, 400)).unwrap();
    let json = write_calibration_json(&solution.calibration);
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(value["method"], "ellipsoid");
    assert_eq!(value["gauge"], GAUGE);
    assert!(value["plan"]["positions"].as_array().unwrap().is_empty());
    assert_eq!(read_calibration_json(&json).unwrap(), solution.calibration);
}

fn simulate(config: &HandheldConfig) -> (Vec<SampleBlock>, Handheld) {
    let mut simulation = Handheld::new(config).unwrap();
    let reference = simulation.clone();
    let mut blocks = Vec::new();
    while let Some(block) = simulation.next_block(4096) {
        blocks.push(block);
    }
    (blocks, reference)
}

/// Simulated hand-held logs through detection and the free fit: the bias and metric of the simulated
/// sensor within their uncertainties, over seeds.
#[test]
fn simulated_hand_held_sessions_recover_the_sensor() {
    let model = truth();
    let expected = truth_values();
    let seeds = 60;
    let mut inside = 0;
    let mut worst: f64 = 0.0;
    for seed in 0..seeds {
        let config =
            HandheldConfig { model: model.clone(), noise_std: [7.0; 3], seed, ..HandheldConfig::default() };
        let (blocks, simulation) = simulate(&config);
        let detection = detect_blocks(&blocks, &DetectOptions::default()).unwrap();
        let assignment = assign(&plan::free(), &detection.plateaus, &AssignOptions::default()).unwrap();
        let plateaus = assignment.plateaus();
        assert_eq!(plateaus.len(), simulation.up_directions().len(), "seed {seed}: {}", assignment.report());
        let solution = free_fit(&plateaus).unwrap();
        let (value, sigma) = rotation_free(&solution);
        for i in 0..9 {
            let z = (value[i] - expected[i]).abs() / sigma[i];
            worst = worst.max(z);
            if z <= 2.0 {
                inside += 1;
            }
        }
    }
    let rate = inside as f64 / (9 * seeds) as f64;
    println!(
        "hand-held logs, {seeds} seeds: {rate:.3} of bias and metric entries within 2σ, worst {worst:.2}σ"
    );
    assert!((0.91..=0.99).contains(&rate), "{rate}");
    assert!(worst < 4.5, "{worst}");
}

const IMUCAL_SESSION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/imucal/annotated_session.csv");
use accelcal_tests::imucal::GRAVITY as IMUCAL_GRAVITY;

/// imucal's session without its labels; with its rate (204.8 Hz, imucal's README) or, as the CLI
/// reads it without flags, with none.
fn imucal_detected(rate: bool) -> Vec<accelcal::raw::detect::DetectedPlateau> {
    let bytes = std::fs::read(IMUCAL_SESSION).unwrap();
    let options = ReadOptions {
        columns: ["acc_x", "acc_y", "acc_z"].iter().map(|n| ColumnRef::Name(n.to_string())).collect(),
        time: if rate { TimeSource::Rate(204.8) } else { TimeSource::default() },
        ..Default::default()
    };
    let mut reader = RawReader::new(options);
    let mut blocks = vec![reader.push(&bytes).unwrap()];
    blocks.push(reader.finish().unwrap());
    detect_blocks(&blocks, &DetectOptions::default()).unwrap().plateaus
}

/// imucal's session holds six static orientations, one per axis direction: six equations for the nine
/// parameters of the free fit. It is refused, naming the count and pointing at tumble6, and the same
/// detected plateaus under tumble6 (what plan recognition will pick) give imucal's bias within
/// 0.05 m/s².
#[test]
fn imucal_session_is_six_positions_not_a_free_session() {
    let detected = imucal_detected(true);
    let mut free = plan::free();
    free.rig.set_gravity_m_s2(IMUCAL_GRAVITY);
    let assignment = assign(&free, &detected, &AssignOptions::default()).unwrap();
    assert_eq!(assignment.plateaus().len(), 6, "{}", assignment.report());
    let message = calibrate(&free, &assignment.plateaus(), &options()).unwrap_err().to_string();
    assert!(message.contains("the data have 6") && message.contains("tumble6"), "{message}");

    let mut tumble = plan::tumble6();
    tumble.rig.set_gravity_m_s2(IMUCAL_GRAVITY);
    let plateaus = assign(&tumble, &detected, &AssignOptions::default()).unwrap().plateaus();
    let solution = calibrate(&tumble, &plateaus, &options()).unwrap();
    let reference = accelcal_tests::imucal::reference_model();
    let difference: Vec3 = [0, 1, 2].map(|c| solution.calibration.model.bias[c] - reference.bias[c]);
    // The bias difference as an acceleration: K⁻¹·Δb in g, times imucal's g.
    let p = inverse(&reference.matrix);
    let in_m_s2: Vec3 =
        [0, 1, 2].map(|i| (0..3).map(|j| p[i][j] * difference[j]).sum::<f64>() * IMUCAL_GRAVITY);
    println!(
        "imucal, detected plateaus under tumble6 (lsq) vs imucal's Ferraris: bias {difference:.3?} counts = {in_m_s2:.4?} m/s²"
    );
    assert!(in_m_s2.iter().all(|v| v.abs() < 0.05), "{in_m_s2:?}");
}

/// Read as the CLI reads it with no flags (no rate, so detection keeps plateaus from 32 samples), the
/// session gives 12 static intervals: the six positions and six short pauses before and after the
/// three turntable rotations, a few tenths of a degree off the positions' directions. The free fit
/// then determines the bias well and the cross terms of the metric poorly, and says so; both agree
/// with imucal's Ferraris result (example_cal.json) within the free fit's uncertainties.
#[test]
fn imucal_session_under_free_agrees_with_ferraris() {
    let plateaus =
        assign(&plan::free(), &imucal_detected(false), &AssignOptions::default()).unwrap().plateaus();
    assert_eq!(plateaus.len(), 12);
    let mut free = plan::free();
    free.rig.set_gravity_m_s2(IMUCAL_GRAVITY);
    let solution = calibrate(&free, &plateaus, &options()).unwrap();
    let reference = accelcal_tests::imucal::reference_model();
    let (value, sigma) = rotation_free(&solution);
    let m = metric_of(&reference);
    let expected = [
        reference.bias[0],
        reference.bias[1],
        reference.bias[2],
        m[0][0],
        m[0][1],
        m[0][2],
        m[1][1],
        m[1][2],
        m[2][2],
    ];
    let p = inverse(&reference.matrix);
    let difference: Vec3 = [0, 1, 2].map(|c| value[c] - expected[c]);
    let in_m_s2: Vec3 =
        [0, 1, 2].map(|i| (0..3).map(|j| p[i][j] * difference[j]).sum::<f64>() * IMUCAL_GRAVITY);
    let z: Vec<f64> = (0..9).map(|i| (value[i] - expected[i]) / sigma[i]).collect();
    // Metric differences relative to the diagonal scale.
    let relative: Vec<String> =
        (3..9).map(|i| format!("{:.1e}", (value[i] - expected[i]) / m[0][0])).collect();
    println!(
        "imucal under free vs Ferraris: bias {difference:.3?} counts = {in_m_s2:.4?} m/s²; bias σ {:.3?} counts; metric relative difference {relative:?}; in σ {z:.2?}; warnings {:?}",
        &sigma[..3],
        solution.warnings
    );
    assert!(in_m_s2.iter().all(|v| v.abs() < 0.05), "{in_m_s2:?}");
    assert!(z.iter().all(|v| v.abs() < 3.0), "{z:?}");
    // The diagonal of the metric within 5e-3, and the clustering said.
    for (i, j) in [(0, 0), (1, 1), (2, 2)] {
        let metric = accelcal::solve::free::metric(&solution.calibration.model).unwrap();
        assert!(((metric[i][j] - m[i][j]) / m[i][j]).abs() < 5e-3);
    }
    assert!(solution.warnings.iter().any(|w| w.contains("cluster")), "{:?}", solution.warnings);
}

/// Arbitrary tables (any size, values from 1e-300 to 1e300, zero and missing deviations, repeated
/// rows) give an error or a finite calibration, never a panic or a NaN; the same for the detected-
/// plateau path's rough fit.
#[test]
fn arbitrary_tables_never_panic() {
    let mut random = Random(2024);
    let mut fitted = 0;
    for case in 0..200 {
        let n = (random.next_u64() % 30) as usize;
        let magnitude = 10f64.powi((random.next_u64() % 601) as i32 - 300);
        let repeated = case % 7 == 0;
        let mut plateaus: Vec<Plateau> = (0..n)
            .map(|k| {
                let mean = [random.normal(), random.normal(), random.normal()].map(|v| v * magnitude);
                let mut p = Plateau::new(k, 0.0, mean);
                match random.next_u64() % 4 {
                    0 => {}
                    1 => p.std = Some([0.0; 3]),
                    _ => p.std = Some([random.uniform() * magnitude; 3]),
                }
                p.count = Some(random.next_u64() % 1000);
                p
            })
            .collect();
        // Every other table is a real session at some scale, with its noise scaled alike.
        if case % 2 == 0 {
            for (p, real) in plateaus.iter_mut().zip(intervals(case, n, 7.0, 400)) {
                p.mean = real.mean.map(|v| v * magnitude);
                p.std = p.std.map(|_| [7.0 * magnitude; 3]);
            }
        }
        if repeated && n > 1 {
            let first = plateaus[0].clone();
            for p in &mut plateaus {
                p.mean = first.mean;
            }
        }
        if let Ok(solution) = free_fit(&plateaus) {
            fitted += 1;
            let c = &solution.calibration;
            assert!(
                c.model.bias.iter().chain(c.model.matrix.iter().flatten()).all(|v| v.is_finite()),
                "case {case}"
            );
            assert!(solution.covariance.unwrap().iter().flatten().all(|v| v.is_finite()), "case {case}");
            assert!(c.fit.residual_rms.is_finite() && c.fit.condition.is_finite(), "case {case}");
        }
        let means: Vec<Vec3> = plateaus.iter().map(|p| p.mean).collect();
        if let Some(model) = accelcal::solve::free::rough_model(&means) {
            assert!(model.bias.iter().chain(model.matrix.iter().flatten()).all(|v| v.is_finite()));
        }
    }
    assert!(fitted >= 40, "only {fitted} tables were fitted");
}
