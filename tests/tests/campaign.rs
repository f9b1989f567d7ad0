//! Raw centrifuge12 campaigns from the independent generator (`accelcal_tests::rig_sim`: ramps with
//! the tangential term, handling with vibration, 2 mV of noise) through the core pipeline as the CLI
//! wires it: raw reader → plateau detection → assignment → least squares, with the model chosen
//! from the data (the CLI's default, `--model auto`) or forced.

use accelcal::Plateau;
use accelcal::plan::centrifuge12;
use accelcal::raw::assign::{AssignOptions, assign};
use accelcal::raw::detect::{DetectOptions, Detector};
use accelcal::raw::reader::{ReadOptions, read_all};
use accelcal::solve::{ModelChoice, ModelKind, Solution, SolveOptions, calibrate};
use accelcal_tests::rig_sim::{Campaign, CampaignTruth, campaign_csv};
use std::sync::OnceLock;

/// Bias and scale-factor accuracy the issue asks for (V, V/g).
const BIAS_TOLERANCE_V: f64 = 1e-4;
const MATRIX_TOLERANCE_V_PER_G: f64 = 5e-6;

/// A campaign's truth and the plateaus the reader, the detector and the assignment find in its log.
struct Detected {
    truth: CampaignTruth,
    plateaus: Vec<Plateau>,
}

fn detect(second_order: bool, seed: u64) -> Detected {
    let (log, truth) = campaign_csv(&Campaign::paper(second_order, seed));
    assert_eq!(truth.holds.len(), 48);
    let plan = centrifuge12();
    let (_, block) = read_all(ReadOptions::default(), log.as_bytes()).unwrap();
    let mut detector = Detector::new(DetectOptions::default()).unwrap();
    detector.push(&block).unwrap();
    let detection = detector.finish().unwrap();
    let assignment = assign(&plan, &detection.plateaus, &AssignOptions::default()).unwrap();
    Detected { truth, plateaus: assignment.plateaus() }
}

/// The two campaigns, each generated and detected once: the paper's sensor with K2 (seed 1) and
/// Table 2 alone (seed 2).
fn campaign(second_order: bool) -> &'static Detected {
    static WITH_K2: OnceLock<Detected> = OnceLock::new();
    static LINEAR: OnceLock<Detected> = OnceLock::new();
    if second_order {
        WITH_K2.get_or_init(|| detect(true, 1))
    } else {
        LINEAR.get_or_init(|| detect(false, 2))
    }
}

/// The plateaus fitted with `model` (the CLI's other defaults: outlier test at 4).
fn solve(plateaus: &[Plateau], model: ModelChoice) -> Solution {
    let options = SolveOptions { model, ..SolveOptions::default() };
    calibrate(&centrifuge12(), plateaus, &options).unwrap()
}

/// Largest errors of bias, matrix and (when fitted) second-order terms against the truth.
fn errors(solution: &Solution, truth: &CampaignTruth) -> (f64, f64, f64) {
    let model = &solution.calibration.model;
    let mut bias: f64 = 0.0;
    let mut matrix: f64 = 0.0;
    let mut k2: f64 = 0.0;
    for i in 0..3 {
        bias = bias.max((model.bias[i] - truth.sensor.bias[i]).abs());
        for j in 0..3 {
            matrix = matrix.max((model.matrix[i][j] - truth.sensor.k[i][j]).abs());
        }
        if let Some(second) = model.second_order {
            k2 = k2.max((second[i] - truth.sensor.k2[i]).abs());
        }
    }
    (bias, matrix, k2)
}

/// A campaign from a sensor with (`second_order`) or without K2, fitted with `model`: every plateau
/// used, within the accuracy, and the model `expected` the one fitted.
fn check(second_order: bool, model: ModelChoice, expected: ModelKind) {
    let Detected { truth, plateaus } = campaign(second_order);
    let used = plateaus.len();
    let solution = solve(plateaus, model);
    let (bias, matrix, k2) = errors(&solution, truth);
    let fit = &solution.calibration.fit;
    println!(
        "K2 {second_order}, {}: {} samples, {used} plateaus assigned, {} fitted, bias error \
         {bias:.2e} V, matrix error {matrix:.2e} V/g, K2 error {k2:.1e} V/g², χ²/dof {:?}, selection {:?}, \
         excluded {:?}, warnings {:?}",
        model.name(),
        truth.samples,
        fit.plateaus,
        fit.chi2_dof,
        fit.model_selection.as_ref().map(|s| (s.chosen, s.statistic)),
        fit.excluded,
        solution.warnings
    );
    assert_eq!(solution.calibration.model_kind(), expected, "the model fitted");
    if model == ModelChoice::Auto {
        let selection = fit.model_selection.as_ref().expect("a model selection record");
        assert_eq!(selection.chosen, expected);
    }
    assert_eq!(used, 48, "every step of centrifuge12 assigned");
    assert_eq!(fit.plateaus, 48, "every plateau in the fit");
    assert!(fit.excluded.is_empty(), "excluded {:?}", fit.excluded);
    assert!(bias <= BIAS_TOLERANCE_V, "bias error {bias:e} V");
    assert!(matrix <= MATRIX_TOLERANCE_V_PER_G, "matrix error {matrix:e} V/g");
}

// Over seeds 1-8 the errors were at most 2.3e-5 V and 1.8e-6 V/g with either sensor (about 2σ of the
// fit under 2 mV of noise and 1250 samples per plateau).

#[test]
fn a_second_order_sensor_picks_the_quadratic_model() {
    check(true, ModelChoice::Auto, ModelKind::Quadratic);
}

#[test]
fn a_linear_sensor_picks_the_linear_model() {
    check(false, ModelChoice::Auto, ModelKind::Linear);
}

#[test]
fn forced_models_on_the_same_campaigns() {
    check(true, ModelChoice::Fixed(ModelKind::Quadratic), ModelKind::Quadratic);
    check(false, ModelChoice::Fixed(ModelKind::Linear), ModelKind::Linear);
}

/// The tolerance can see a dropped term: the paper's K2 (1e-6 V/g² on x, about 1 mV at 32 g) fitted
/// with the linear model moves the biases by about 4e-4 V.
#[test]
fn the_linear_model_on_a_second_order_sensor_misses_the_tolerance() {
    let Detected { truth, plateaus } = campaign(true);
    let solution = solve(plateaus, ModelChoice::Fixed(ModelKind::Linear));
    let (bias, matrix, _) = errors(&solution, truth);
    println!("linear fit of a second-order sensor: bias error {bias:.2e} V, matrix error {matrix:.2e} V/g");
    assert_eq!(plateaus.len(), 48);
    assert!(bias > 3.0 * BIAS_TOLERANCE_V, "bias error {bias:e} V");
}

/// The generator itself: without noise every sample of a hold is the hold's exact output (to the
/// 1e-7 V the log prints), and the time column advances by one sample period.
#[test]
fn the_logs_holds_carry_the_truth() {
    let mut campaign = Campaign::paper(true, 9);
    campaign.noise_std = [0.0; 3];
    campaign.rate_hz = 50.0;
    let (log, truth) = campaign_csv(&campaign);
    let rows: Vec<Vec<f64>> =
        log.lines().skip(1).map(|line| line.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(log.lines().next(), Some("t,ux,uy,uz"));
    assert_eq!(rows.len() as u64, truth.samples);
    for (i, row) in rows.iter().enumerate() {
        assert!((row[0] - i as f64 / 50.0).abs() < 1e-4, "time of sample {i}");
    }
    for hold in &truth.holds {
        assert_eq!(hold.end - hold.start, 300, "6 s at 50 Hz");
        for row in &rows[hold.start as usize..hold.end as usize] {
            for c in 0..3 {
                assert!((row[c + 1] - hold.output[c]).abs() <= 5.1e-8, "{row:?} vs {:?}", hold.output);
            }
        }
    }
    // Position 1 at 30 g reads its x element's Table 1 input, 27.78 g.
    let hold = truth.holds.iter().find(|h| h.position == 0 && h.set_g == 30.0).unwrap();
    assert!((hold.forces[0][0] - 27.78).abs() < 0.005);
}
