//! Inputs the fuzz targets (fuzz/) found to break a promise of the core: a panic, or a NaN or
//! infinity in an `Ok` value. Each stays here so the fix stays in place.

use accelcal::SensorModel;

/// Compensation must refuse, not return NaN or infinity, when the model or the sample overflows.
fn check_compensation_is_finite_or_refused(model: &SensorModel, output: [f64; 3]) {
    match model.compensate(output) {
        Ok(a) => assert!(a.iter().all(|v| v.is_finite()), "compensate returned {a:?} for {output:?}"),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

#[test]
fn compensation_with_a_nan_bias_is_refused() {
    // Found by the `compensate` target: a NaN bias went straight through the linear inverse.
    let big = 5.256633473081384e83;
    let model = SensorModel::linear(
        [f64::NAN, 5.256633473129608e83, f64::NAN],
        [[5.256633473129608e83, big, big], [big, big, big], [big, big, 2.1219957045e-314]],
    );
    check_compensation_is_finite_or_refused(&model, [-7.142676375503658e304, 1.390671161566996e-309, 0.0]);
    assert!(model.compensate([0.0; 3]).is_err());
}

#[test]
fn compensation_that_overflows_is_refused() {
    let model = SensorModel::linear([-1e308, 0.0, 0.0], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    check_compensation_is_finite_or_refused(&model, [1e308, 0.0, 0.0]);
    assert!(model.compensate([1e308, 0.0, 0.0]).is_err());
}

#[test]
fn a_matrix_whose_inverse_overflows_is_refused() {
    // Found by the `compensate` target: entries near 4e146 overflow the determinant, and the inverse
    // came back with NaN although the condition number looked fine.
    let big = 3.7921287488073793e146;
    let model = SensorModel::linear(
        [5.257442546410731e83, 5.256633473081384e83, 5.256633473081297e83],
        [[3.79212865167117e146, big, big], [big, big, big], [big, 3.792128369223124e146, big]],
    );
    match model.inverse_matrix() {
        Ok(inverse) => assert!(inverse.iter().flatten().all(|v| v.is_finite()), "inverse {inverse:?}"),
        Err(e) => assert!(e.to_string().contains("matrix"), "{e}"),
    }
    check_compensation_is_finite_or_refused(&model, [big, big, 5.256633473081384e83]);
}
