//! A model that does not fit its data: χ² test, warning and Birge-ratio inflation of the
//! uncertainties. The data are centrifuge12 plateaus made by the kinematic oracle from the paper's
//! sensor with its second-order terms (Zhang et al. 2022, Table 2 and section 3, read from
//! `tables.json`), 8000 samples per plateau (8 s at 1 kHz, 0.2 mV of noise).

use accelcal::plan::{centrifuge12, tumble6};
use accelcal::solve::{Method, ModelKind, SolveOptions, calibrate};
use accelcal::{Plan, Plateau, SensorModel};
use accelcal_tests::oracle::{Sensor, from_plan};
use accelcal_tests::rig_sim::{PlateauNoise, noisy_plateau_table, table2_sensor};

fn noisy(plan: &Plan, model: &SensorModel, seed: u64) -> Vec<Plateau> {
    let (rig, steps) = from_plan(plan);
    let noise = PlateauNoise { std: [2e-4; 3], count: 8000, seed };
    noisy_plateau_table(&rig, &steps, &Sensor::from_model(model), &noise)
}

fn paper_sensor() -> SensorModel {
    table2_sensor(true).to_model(true)
}

fn table2_model() -> SensorModel {
    table2_sensor(false).to_model(false)
}

fn misfit_warning(warnings: &[String]) -> Option<&String> {
    warnings.iter().find(|w| w.contains("does not fit"))
}

/// Solves and checks: whether the misfit warning appears, and the largest |estimate − truth|/σ over
/// the scale factors and cross-couplings.
fn check(
    plan: &Plan,
    plateaus: &[Plateau],
    truth: &SensorModel,
    method: Method,
    model: ModelKind,
    warned: bool,
) -> f64 {
    let options =
        SolveOptions { method, outlier_threshold: None, ..SolveOptions::default() }.with_model(model);
    let solution = calibrate(plan, plateaus, &options).unwrap();
    let warning = misfit_warning(&solution.warnings);
    assert_eq!(warning.is_some(), warned, "{method} {model:?}: {:?}", solution.warnings);
    // The closed forms take the test from the linear least-squares fit of the same plateaus.
    let chi2_dof = solution.calibration.fit.chi2_dof.unwrap_or(f64::NAN);
    assert_eq!(chi2_dof.is_nan(), method != Method::Lsq);
    if let Some(text) = warning {
        if method == Method::Lsq {
            assert!(text.contains("channel x: χ²/dof = "), "{text}");
            assert!(chi2_dof > 100.0, "{chi2_dof}");
        } else {
            assert!(text.contains("of the linear least-squares fit of the same plateaus"), "{text}");
        }
        assert!(text.contains("Birge"), "{text}");
        assert_eq!(text.contains("--model quadratic"), model == ModelKind::Linear, "{text}");
    }
    let u = solution.calibration.uncertainty.as_ref().unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let z = (solution.calibration.model.matrix[i][j] - truth.matrix[i][j]).abs() / u.matrix[i][j];
            worst = worst.max(z);
        }
    }
    println!("{method} {model:?}: χ²/dof {chi2_dof:.3}, worst |error|/σ {worst:.2}");
    worst
}

#[test]
fn a_linear_fit_of_second_order_data_is_flagged_and_inflated() {
    let plan = centrifuge12();
    let truth = paper_sensor();
    for seed in 1..=5 {
        let plateaus = noisy(&plan, &truth, seed);
        let worst = check(&plan, &plateaus, &truth, Method::Lsq, ModelKind::Linear, true);
        assert!(worst < 3.5, "seed {seed}: the truth is {worst:.1}σ away after inflation");
        check(&plan, &plateaus, &truth, Method::Paper, ModelKind::Linear, true);
        let worst = check(&plan, &plateaus, &truth, Method::Lsq, ModelKind::Quadratic, false);
        assert!(worst < 4.5, "seed {seed}: quadratic fit {worst:.1}σ away");
    }
}

#[test]
fn a_model_that_fits_is_not_flagged() {
    let plan = centrifuge12();
    let truth = table2_model();
    for seed in 1..=5 {
        let plateaus = noisy(&plan, &truth, seed);
        check(&plan, &plateaus, &truth, Method::Lsq, ModelKind::Linear, false);
    }
    let tumble = tumble6();
    for seed in 1..=5 {
        let plateaus = noisy(&tumble, &truth, seed);
        check(&tumble, &plateaus, &truth, Method::Lsq, ModelKind::Linear, false);
        check(&tumble, &plateaus, &truth, Method::Ferraris, ModelKind::Linear, false);
    }
}

#[test]
fn the_test_rarely_trips_when_the_model_fits() {
    let plan = centrifuge12();
    let truth = table2_model();
    let options = SolveOptions { outlier_threshold: None, ..SolveOptions::default() };
    let mut tripped = 0;
    for seed in 100..400 {
        let solution = calibrate(&plan, &noisy(&plan, &truth, seed), &options).unwrap();
        if misfit_warning(&solution.warnings).is_some() {
            tripped += 1;
        }
    }
    // Three tests at a false-alarm rate of 0.1% each: about 0.9 trips in 300 fits.
    assert!(tripped <= 4, "tripped in {tripped} of 300 fits");
}

/// The σ a fitting model reports against the scatter of its estimates over 200 seeded tables (a
/// Monte Carlo check in the sense of JCGM 101): with 200 runs the sample scatter is within ±15% of
/// the true σ at about 3 standard errors.
#[test]
fn the_reported_sigma_of_a_fitting_model_is_the_scatter() {
    let plan = centrifuge12();
    let truth = paper_sensor();
    let options =
        SolveOptions { outlier_threshold: None, ..SolveOptions::default() }.with_model(ModelKind::Quadratic);
    let runs = 200;
    // (U0x, k_xx, k_yx, U0z, k_zz): estimates and reported σ.
    let pick = |m: &SensorModel| [m.bias[0], m.matrix[0][0], m.matrix[0][1], m.bias[2], m.matrix[2][2]];
    let mut estimates = vec![Vec::new(); 5];
    let mut reported = [0.0; 5];
    for seed in 1000..1000 + runs {
        let solution = calibrate(&plan, &noisy(&plan, &truth, seed), &options).unwrap();
        let u = solution.calibration.uncertainty.as_ref().unwrap();
        let sigma = [u.bias[0], u.matrix[0][0], u.matrix[0][1], u.bias[2], u.matrix[2][2]];
        for (k, value) in pick(&solution.calibration.model).iter().enumerate() {
            estimates[k].push(*value);
            reported[k] += sigma[k] * sigma[k] / runs as f64;
        }
    }
    for (k, name) in ["U0x", "k_xx", "k_yx", "U0z", "k_zz"].iter().enumerate() {
        let n = estimates[k].len() as f64;
        let mean = estimates[k].iter().sum::<f64>() / n;
        let scatter = (estimates[k].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let ratio = scatter / reported[k].sqrt();
        println!("{name}: scatter {scatter:.3e}, reported {:.3e}, ratio {ratio:.3}", reported[k].sqrt());
        assert!((ratio - 1.0).abs() <= 0.15, "{name}: scatter/reported σ = {ratio:.3}");
        assert!((mean - pick(&truth)[k]).abs() <= 4.0 * scatter / n.sqrt(), "{name}: biased mean");
    }
}
