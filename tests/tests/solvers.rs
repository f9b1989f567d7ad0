//! The three solvers through `calibrate`, on synthetic plateau tables of both presets.

use accelcal::Error;
use accelcal::plan::{centrifuge12, tumble6};
use accelcal::simulate::plateaus::{
    Physics, PlateauNoise, noisy_plateaus_from_model, plateaus_from_model, table2_model, table3_model,
};
use accelcal::solve::{Method, SolveOptions, calibrate};
use accelcal_tests::paper::model_difference;

fn options(method: Method) -> SolveOptions {
    SolveOptions { method, ..SolveOptions::default() }
}

/// One place to run a method and compare with the truth.
fn check(
    plan: &accelcal::Plan,
    truth: &accelcal::SensorModel,
    noise: Option<u64>,
    method: Method,
    tolerance: f64,
) {
    let plateaus = match noise {
        None => plateaus_from_model(plan, truth, Physics::PerElement),
        Some(seed) => {
            let noise = PlateauNoise { std: [1e-3; 3], count: 1000, seed };
            noisy_plateaus_from_model(plan, truth, Physics::PerElement, &noise).unwrap()
        }
    };
    let solution = calibrate(plan, &plateaus, &options(method)).unwrap();
    assert_eq!(solution.calibration.method, method);
    let (bias, matrix) = model_difference(&solution.calibration.model, truth);
    assert!(bias <= tolerance && matrix <= tolerance, "{method} on {}: {bias:e} {matrix:e}", plan.name);
    if noise.is_some() {
        let u = solution.calibration.uncertainty.as_ref().expect("an uncertainty from plateau variances");
        assert!(u.bias.iter().all(|v| *v > 0.0 && v.is_finite()));
    }
}

#[test]
fn ferraris_and_lsq_on_a_tumble() {
    let plan = tumble6();
    check(&plan, &table3_model(), None, Method::Ferraris, 1e-15);
    check(&plan, &table3_model(), None, Method::Lsq, 1e-12);
    // With noise of 1 mV over 1000 samples both stay within a few σ of the mean (3e-5 V).
    check(&plan, &table3_model(), Some(11), Method::Ferraris, 2e-4);
    check(&plan, &table3_model(), Some(11), Method::Lsq, 2e-4);
}

#[test]
fn every_method_on_the_centrifuge() {
    let plan = centrifuge12();
    check(&plan, &table2_model(), None, Method::Lsq, 1e-12);
    check(&plan, &table2_model(), None, Method::Paper, 4e-4);
    check(&plan, &table2_model(), Some(12), Method::Lsq, 1e-4);
}

#[test]
fn methods_refuse_plans_they_cannot_use() {
    let tumble = tumble6();
    let plateaus = plateaus_from_model(&tumble, &table3_model(), Physics::PerElement);
    let error = calibrate(&tumble, &plateaus, &options(Method::Paper)).unwrap_err();
    assert!(matches!(error, Error::InvalidParameter { .. }), "{error}");
    let centrifuge = centrifuge12();
    let plateaus = plateaus_from_model(&centrifuge, &table2_model(), Physics::PerElement);
    let error = calibrate(&centrifuge, &plateaus, &options(Method::Ferraris)).unwrap_err();
    assert!(error.to_string().contains("x_p"), "{error}");
}
