//! The three solvers through `calibrate`, on plateau tables of both presets made by the kinematic
//! oracle (`accelcal_tests::oracle`) from the paper's Tables 2 and 3 (Zhang et al. 2022).

use accelcal::plan::{centrifuge12, tumble6};
use accelcal::solve::{Method, Solution, SolveOptions, calibrate};
use accelcal::{Error, Plan, Plateau, SensorModel};
use accelcal_tests::oracle::{Sensor, from_plan};
use accelcal_tests::paper::{model_difference, model_from_table, tables};
use accelcal_tests::rig_sim::{PlateauNoise, noisy_plateau_table, plateau_table};

fn options(method: Method) -> SolveOptions {
    SolveOptions { method, ..SolveOptions::default() }
}

fn table(key: &str) -> SensorModel {
    model_from_table(&tables(), key)
}

/// Noise-free plateaus (`seed` None) or means of 1000 samples of 1 mV noise.
fn plateaus(plan: &Plan, truth: &SensorModel, seed: Option<u64>) -> Vec<Plateau> {
    let (rig, steps) = from_plan(plan);
    let sensor = Sensor::from_model(truth);
    match seed {
        None => plateau_table(&rig, &steps, &sensor),
        Some(seed) => {
            noisy_plateau_table(&rig, &steps, &sensor, &PlateauNoise { std: [1e-3; 3], count: 1000, seed })
        }
    }
}

fn solve(plan: &Plan, plateaus: &[Plateau], method: Method) -> Solution {
    let solution = calibrate(plan, plateaus, &options(method)).unwrap();
    assert_eq!(solution.calibration.method, method);
    solution
}

/// Noise-free: the largest error must stay within `tolerance`.
fn exact(plan: &Plan, truth: &SensorModel, method: Method, tolerance: f64) {
    let solution = solve(plan, &plateaus(plan, truth, None), method);
    let (bias, matrix) = model_difference(&solution.calibration.model, truth);
    println!("{method} on {}, noise-free: {bias:.1e} V, {matrix:.1e} V/g", plan.name);
    assert!(bias <= tolerance && matrix <= tolerance, "{method} on {}: {bias:e} {matrix:e}", plan.name);
}

/// Largest |estimate − truth| / reported σ over the biases and the matrix.
fn worst_z(solution: &Solution, truth: &SensorModel) -> f64 {
    let model = &solution.calibration.model;
    let u = solution.calibration.uncertainty.as_ref().expect("an uncertainty from plateau variances");
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        assert!(u.bias[i] > 0.0 && u.bias[i].is_finite());
        worst = worst.max((model.bias[i] - truth.bias[i]).abs() / u.bias[i]);
        for j in 0..3 {
            assert!(u.matrix[i][j] > 0.0 && u.matrix[i][j].is_finite());
            worst = worst.max((model.matrix[i][j] - truth.matrix[i][j]).abs() / u.matrix[i][j]);
        }
    }
    worst
}

/// Noisy: over ten seeds every parameter lies within 4 of its reported σ (for twelve normal
/// estimates per fit a 4σ excursion happens once in about 1300 fits).
fn within_four_sigma(plan: &Plan, truth: &SensorModel, method: Method, first_seed: u64) {
    let mut worst: f64 = 0.0;
    for seed in first_seed..first_seed + 10 {
        let solution = solve(plan, &plateaus(plan, truth, Some(seed)), method);
        let z = worst_z(&solution, truth);
        assert!(z <= 4.0, "{method} on {}, seed {seed}: the truth is {z:.2}σ away", plan.name);
        worst = worst.max(z);
    }
    println!("{method} on {}, 10 noisy tables: worst |error|/σ {worst:.2}", plan.name);
}

#[test]
fn ferraris_and_lsq_on_a_tumble() {
    let plan = tumble6();
    let truth = table("table3_gravity_parameters");
    exact(&plan, &truth, Method::Ferraris, 1e-15);
    exact(&plan, &truth, Method::Lsq, 1e-12);
    within_four_sigma(&plan, &truth, Method::Ferraris, 11);
    within_four_sigma(&plan, &truth, Method::Lsq, 11);
    // The σ itself, analytically: each channel sees ±1 g on every axis once, so the scale factor is
    // half the difference of two means, σ_k = σ_mean/√2. lsq's bias is the mean of all six,
    // σ_mean/√6; the Ferraris closed form takes it from its own axis' pair only,
    // σ_mean/√2.
    let sigma_mean = 1e-3 / 1000f64.sqrt();
    for (method, bias_plateaus) in [(Method::Ferraris, 2.0), (Method::Lsq, 6.0)] {
        let solution = solve(&plan, &plateaus(&plan, &truth, Some(5)), method);
        let u = solution.calibration.uncertainty.unwrap();
        for axis in 0..3 {
            let ratio = u.matrix[axis][axis] / (sigma_mean / 2f64.sqrt());
            assert!((0.8..1.25).contains(&ratio), "{method}: σ(k) is {ratio:.3} of σ_mean/√2");
            let ratio = u.bias[axis] / (sigma_mean / f64::sqrt(bias_plateaus));
            assert!((0.8..1.25).contains(&ratio), "{method}: σ(U0) is {ratio:.3} of σ_mean/√{bias_plateaus}");
        }
    }
}

#[test]
fn every_method_on_the_centrifuge() {
    let plan = centrifuge12();
    let truth = table("table2_centrifuge_parameters");
    exact(&plan, &truth, Method::Lsq, 1e-12);
    // The paper's closed form carries its simplification (tests/paper.rs states its cause).
    exact(&plan, &truth, Method::Paper, 4e-4);
    within_four_sigma(&plan, &truth, Method::Lsq, 12);
}

#[test]
fn methods_refuse_plans_they_cannot_use() {
    let tumble = tumble6();
    let data = plateaus(&tumble, &table("table3_gravity_parameters"), None);
    let error = calibrate(&tumble, &data, &options(Method::Paper)).unwrap_err();
    assert!(matches!(error, Error::InvalidParameter { .. }), "{error}");
    assert!(error.to_string().contains("centrifuge"), "{error}");
    let centrifuge = centrifuge12();
    let data = plateaus(&centrifuge, &table("table2_centrifuge_parameters"), None);
    let error = calibrate(&centrifuge, &data, &options(Method::Ferraris)).unwrap_err();
    assert!(error.to_string().contains("x_p"), "{error}");
}
