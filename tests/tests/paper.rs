//! Checks against Zhang et al. 2022 ("Calibration method for high range accelerometer"), Tables 1-4
//! and the second-order coefficients of section 3, as numbers in `data/paper/tables.json`.

use accelcal::evaluate::{Compensation, evaluate_with};
use accelcal::plan::{centrifuge12, element_radius};
use accelcal::simulate::plateaus::{
    Physics, plateaus_from_model, second_order_paper, table2_model, table3_model,
};
use accelcal::solve::{Calibration, FitSummary, Method, ModelKind, SolveOptions, lsq, paper};
use accelcal::{Plateau, SensorModel};
use accelcal_tests::paper::{model_difference, model_from_table, rows, second_order, tables};

/// One place to compare a fitted model with the truth.
fn check_model(
    what: &str,
    got: &SensorModel,
    want: &SensorModel,
    bias_tolerance: f64,
    matrix_tolerance: f64,
) {
    let (bias, matrix) = model_difference(got, want);
    assert!(bias <= bias_tolerance, "{what}: bias error {bias:e} > {bias_tolerance:e}");
    assert!(matrix <= matrix_tolerance, "{what}: matrix error {matrix:e} > {matrix_tolerance:e}");
    if let (Some(a), Some(b)) = (got.second_order, want.second_order) {
        for axis in 0..3 {
            let error = (a[axis] - b[axis]).abs();
            assert!(error <= matrix_tolerance, "{what}: second-order error {error:e} on axis {axis}");
        }
    }
}

fn calibration(model: SensorModel) -> Calibration {
    Calibration {
        method: Method::Paper,
        model,
        output_unit: "V".to_string(),
        gravity_m_s2: 9.797,
        uncertainty: None,
        fit: FitSummary {
            residual_rms: 0.0,
            chi2_dof: None,
            condition: 1.0,
            plateaus: 0,
            ..FitSummary::default()
        },
        plan: centrifuge12(),
        source: "Zhang et al. 2022".to_string(),
        warnings: Vec::new(),
    }
}

#[test]
fn the_models_are_the_papers_tables() {
    let tables = tables();
    check_model(
        "Table 2",
        &table2_model(),
        &model_from_table(&tables, "table2_centrifuge_parameters"),
        0.0,
        0.0,
    );
    check_model(
        "Table 3",
        &table3_model(),
        &model_from_table(&tables, "table3_gravity_parameters"),
        0.0,
        0.0,
    );
    assert_eq!(second_order_paper(), second_order(&tables));
    // k_yx (effect of input y on output x) sits in row x, column y.
    assert_eq!(table2_model().matrix[0][1], -0.00032);
}

#[test]
fn table1_from_centrifuge12() {
    let tables = tables();
    let plan = centrifuge12();
    let accelcal::plan::Rig::Centrifuge(rig) = &plan.rig else { panic!("centrifuge12 is a centrifuge") };
    for row in rows(&tables, "table1_centrifuge_input") {
        let value = |i: usize| row[i].as_f64().unwrap();
        let (set_g, radius, omega_squared, input) = (value(0), value(1), value(2), value(3));
        assert!((plan.omega_squared(set_g).unwrap() - omega_squared).abs() < 0.005, "ω² at {set_g} g");
        // Every position whose active element sits at this radius gives the tabulated input.
        let mut matches = 0;
        for position in &plan.positions {
            let toward = position.toward_centre.unwrap();
            if (element_radius(rig, toward, toward.axis) - radius).abs() > 1e-9 {
                continue;
            }
            let sensed = plan.element_inputs(position, set_g)[toward.axis][toward.axis].abs();
            assert!((sensed - input).abs() < 0.005, "position {}: {sensed} g vs {input} g", position.label);
            matches += 1;
        }
        assert!(matches >= 1, "no position puts an element at {radius} m");
    }
}

#[test]
fn lsq_returns_table2_from_per_element_plateaus() {
    let plan = centrifuge12();
    let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
    let solution = lsq::solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
    check_model("lsq", &solution.calibration.model, &table2_model(), 1e-9, 1e-9);
    let (bias, matrix) = model_difference(&solution.calibration.model, &table2_model());
    println!("lsq against Table 2: bias error {bias:.1e} V, matrix error {matrix:.1e} V/g");
    assert!(solution.calibration.fit.residual_rms < 1e-12);
}

#[test]
fn paper_returns_table2_within_its_simplification() {
    let plan = centrifuge12();
    // Under per-element physics the simplification costs 3.2e-4 V on U0z (0.0074 g) and 2.5e-6 V/g
    // on k_xz; see the module documentation of accelcal::solve::paper.
    let per_element = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
    let model = paper::solve(&plan, &per_element, &SolveOptions::default()).unwrap().calibration.model;
    check_model("paper, per-element data", &model, &table2_model(), 4e-4, 4e-6);
    let (bias, matrix) = model_difference(&model, &table2_model());
    println!("paper on per-element data: bias error {bias:.2e} V, matrix error {matrix:.2e} V/g");
    assert!(bias > 1e-4, "the simplification should show on the biases, got {bias:e}");
    // With data made under the paper's own simplification it is exact.
    let simplified = plateaus_from_model(&plan, &table2_model(), Physics::PaperSimplified);
    let model = paper::solve(&plan, &simplified, &SolveOptions::default()).unwrap().calibration.model;
    check_model("paper, simplified data", &model, &table2_model(), 1e-9, 1e-9);
}

/// Table 4: the gravity-field parameters (Table 3) compensate centrifuge outputs far worse than the
/// centrifuge parameters (Table 2). The outputs are those Table 2 predicts at Table 4's inputs.
#[test]
fn table4_gravity_against_centrifuge_parameters() {
    let tables = tables();
    let plan = centrifuge12();
    let all = plateaus_from_model(&plan, &table2_model(), Physics::PaperSimplified);
    // Table 4's x rows come from positions 1/2 (Y down), y from 5/6 and z from 9/10 (X down).
    let pairs = [(0usize, 1usize), (4, 5), (8, 9)];
    let mut chosen: Vec<Plateau> = Vec::new();
    let mut expected = Vec::new();
    for row in rows(&tables, "table4_absolute_error_g") {
        let axis = ["x", "y", "z"].iter().position(|a| *a == row[0].as_str().unwrap()).unwrap();
        let input = row[1].as_f64().unwrap();
        let gravity_error = row[2].as_f64().unwrap();
        let (inward, outward) = pairs[axis];
        let position = if input > 0.0 { inward } else { outward };
        let plateau = all
            .iter()
            .find(|p| {
                p.position == position
                    && (plan.element_inputs(&plan.positions[position], p.set_g)[axis][axis] - input).abs()
                        < 0.005
            })
            .unwrap_or_else(|| panic!("no plateau of position {} gives {input} g", position + 1));
        chosen.push(plateau.clone());
        expected.push((axis, input, gravity_error));
    }
    let gravity = calibration(table3_model());
    let centrifuge = calibration(table2_model());
    // The paper's data and its compensation both take one input for all three elements.
    let evaluation = evaluate_with(&plan, &chosen, &[&gravity, &centrifuge], Compensation::Plain).unwrap();
    let mut largest_gap: f64 = 0.0;
    for (row, &(axis, input, gravity_error)) in evaluation.rows.iter().zip(&expected) {
        assert_eq!(row.active_axis, Some(axis));
        assert!((row.input[axis] - input).abs() < 0.005);
        let with_table3 = row.error[0][axis];
        let with_table2 = row.error[1][axis];
        largest_gap = largest_gap.max((with_table3 - gravity_error).abs());
        println!(
            "axis {} {input:>7.2} g: Table 3 {with_table3:.3} g (paper {gravity_error:.3} g), Table 2 {with_table2:.1e} g",
            ["x", "y", "z"][axis]
        );
        assert!(
            (with_table3 - gravity_error).abs() <= 0.07,
            "axis {axis} at {input} g: Table 3 gives {with_table3:.3} g, the paper's column {gravity_error} g"
        );
        assert!(with_table2 < 1e-9, "axis {axis} at {input} g: Table 2 gives {with_table2:e} g");
    }
    assert!(evaluation.summaries[0].max_active > 1000.0 * evaluation.summaries[1].max_all);
    println!("Table 4: largest gap to the paper's gravity column {largest_gap:.3} g");
}

#[test]
fn quadratic_lsq_recovers_the_second_order_coefficients() {
    let plan = centrifuge12();
    let mut truth = table2_model();
    truth.second_order = Some(second_order_paper());
    let plateaus = plateaus_from_model(&plan, &truth, Physics::PerElement);
    let options = SolveOptions::default().with_model(ModelKind::Quadratic);
    let model = lsq::solve(&plan, &plateaus, &options).unwrap().calibration.model;
    check_model("quadratic lsq", &model, &truth, 1e-9, 1e-11);
    let (bias, matrix) = model_difference(&model, &truth);
    println!("quadratic lsq: bias error {bias:.1e} V, matrix error {matrix:.1e} V/g");
    let k2 = model.second_order.unwrap();
    for (axis, want) in second_order_paper().iter().enumerate() {
        assert!((k2[axis] / want - 1.0).abs() < 1e-6, "axis {axis}: {} vs {want}", k2[axis]);
    }
    // A linear fit of the same data leaves the curvature in the residuals.
    let linear = lsq::solve(&plan, &plateaus, &SolveOptions::default()).unwrap();
    assert!(linear.calibration.fit.residual_rms > 1e-5);
}
