//! Property test: on any plateau table the solvers and the evaluation return an error or finite
//! numbers; they never panic and never put NaN or infinity in a result.

use accelcal::evaluate::evaluate;
use accelcal::plan::{centrifuge12, tumble6};
use accelcal::simulate::plateaus::{Physics, plateaus_from_model, table2_model, table3_model};
use accelcal::solve::{Method, ModelKind, Solution, SolveOptions, calibrate};
use accelcal::{Plan, Plateau};
use proptest::prelude::*;

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -5.0f64..5.0,
        1 => Just(0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(1e-300),
    ]
}

/// Tables that start from a clean one and get some rows disturbed, removed or added.
fn table(plan: Plan, clean: Vec<Plateau>) -> impl Strategy<Value = (Plan, Vec<Plateau>)> {
    let len = clean.len();
    let edit = (0..len + 2, 0usize..6, value(), 0usize..3, 0usize..15);
    prop::collection::vec(edit, 0..8).prop_map(move |edits| {
        let mut plateaus = clean.clone();
        for (row, kind, v, axis, position) in edits {
            if plateaus.is_empty() {
                break;
            }
            let row = row % plateaus.len();
            match kind {
                0 => plateaus[row].mean[axis] = v,
                1 => {
                    plateaus.remove(row);
                }
                2 => plateaus[row].position = position,
                3 => plateaus[row].set_g = v.abs() * 10.0,
                4 => {
                    plateaus[row].std = Some([v.abs(); 3]);
                    plateaus[row].count = Some(position as u64);
                }
                _ => plateaus.push(Plateau::new(position, 10.0, [v; 3])),
            }
        }
        (plan.clone(), plateaus)
    })
}

fn cases() -> impl Strategy<Value = (Plan, Vec<Plateau>)> {
    let centrifuge = centrifuge12();
    let tumble = tumble6();
    let c = plateaus_from_model(&centrifuge, &table2_model(), Physics::PerElement);
    let t = plateaus_from_model(&tumble, &table3_model(), Physics::PerElement);
    prop_oneof![table(centrifuge, c), table(tumble, t)]
}

fn check_finite(solution: &Solution) -> Result<(), TestCaseError> {
    let c = &solution.calibration;
    let mut numbers: Vec<f64> = c.model.bias.iter().chain(c.model.matrix.iter().flatten()).copied().collect();
    numbers.extend(c.model.second_order.iter().flatten());
    if let Some(u) = &c.uncertainty {
        numbers.extend(u.bias.iter().chain(u.matrix.iter().flatten()).chain(u.second_order.iter().flatten()));
    }
    numbers.extend(solution.covariance.iter().flatten().flatten());
    numbers.extend(solution.residuals.iter().flat_map(|r| r.residual));
    numbers.extend(solution.residuals.iter().flat_map(|r| r.normalized.into_iter().flatten()));
    numbers.push(c.fit.residual_rms);
    numbers.push(c.fit.condition);
    numbers.extend(c.fit.chi2_dof);
    prop_assert!(numbers.iter().all(|v| v.is_finite()), "{} gave a non-finite number", c.method);
    numbers.extend(solution.closed_form_bias.iter().flatten());
    if let Some(selection) = &c.fit.model_selection {
        numbers.extend(selection.statistic);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn never_nan_never_panic((plan, plateaus) in cases(), quadratic in any::<bool>()) {
        let model = if quadratic { ModelKind::Quadratic } else { ModelKind::Linear };
        for method in Method::ALL {
            let options = SolveOptions { method, rails: Some([-4.0, 4.5]), ..SolveOptions::default() }.with_model(model);
            if let Ok(solution) = calibrate(&plan, &plateaus, &options) {
                check_finite(&solution)?;
                if let Ok(evaluation) = evaluate(&plan, &plateaus, &[&solution.calibration]) {
                    for row in &evaluation.rows {
                        prop_assert!(row.compensated.iter().flatten().all(|v| v.is_finite()));
                    }
                }
            }
        }
    }
}
