//! The views both front ends show come from the core's adapters: the parameter rows (the CLI's report,
//! the HTML report and the page's tables) in the order of the paper's Tables 2 and 3, the Table 4 rows
//! of the comparison, the residuals and the gravity directions of the orientation plot. The expected
//! values come from `data/paper/tables.json` and from the plans' own axes, not from the adapters.

use accelcal::evaluate::evaluate;
use accelcal::export::format::html;
use accelcal::export::html_report::{Report, html_report};
use accelcal::export::parameters::{Group, parameter_rows};
use accelcal::export::svg::{ErrorComparison, gravity_directions};
use accelcal::plan::{centrifuge12, tumble6};
use accelcal::simulate::plateaus::{Physics, plateaus_from_model};
use accelcal::solve::{Calibration, FitSummary, Method, model_residuals};
use accelcal::{Plan, SensorModel};
use accelcal_tests::paper::{model_from_table, rows, tables};

fn calibration(model: SensorModel, plan: Plan) -> Calibration {
    Calibration {
        method: Method::Paper,
        fit: FitSummary { condition: 1.0, ..FitSummary::default() },
        model,
        output_unit: "V".to_string(),
        gravity_m_s2: plan.rig.gravity_m_s2(),
        uncertainty: None,
        plan,
        source: String::new(),
        warnings: Vec::new(),
    }
}

/// The keys of one object of tables.json in the order the file lists them (the paper's order).
fn keys_in_file_order(object: &str) -> Vec<String> {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/paper/tables.json")).unwrap();
    let start = text.find(&format!("\"{object}\"")).unwrap();
    let body = &text[start..];
    let body = &body[body.find('{').unwrap() + 1..body.find('}').unwrap()];
    body.split(',').map(|pair| pair.split(':').next().unwrap().trim().trim_matches('"').to_string()).collect()
}

#[test]
fn parameter_rows_follow_the_papers_tables_2_and_3() {
    let tables = tables();
    for key in ["table2_centrifuge_parameters", "table3_gravity_parameters"] {
        let model = model_from_table(&tables, key);
        let rows = parameter_rows(&calibration(model, centrifuge12()));
        let names: Vec<&str> = rows.iter().map(|r| r.name.as_str()).collect();
        let mut expected: Vec<String> = ["x", "y", "z"].iter().map(|a| format!("U0{a}")).collect();
        for (group, object) in
            [(Group::ScaleFactor, "scale_v_per_g"), (Group::CrossCoupling, "cross_v_per_g")]
        {
            let keys = keys_in_file_order(object);
            expected.extend(keys.iter().map(|k| format!("k_{k}")));
            for k in &keys {
                let row = rows.iter().find(|r| r.name == format!("k_{k}")).unwrap();
                assert_eq!(row.group, group, "{k}");
                // The paper's value under the same name.
                assert_eq!(row.value, tables[key][object][k.as_str()].as_f64().unwrap(), "{key} k_{k}");
            }
        }
        assert_eq!(names, expected, "{key}");
    }
}

#[test]
fn the_html_report_prints_the_rows_in_that_order_with_their_digits() {
    let tables = tables();
    let mut model = model_from_table(&tables, "table2_centrifuge_parameters");
    model.second_order = Some([1.0e-6, 3.9e-6, 5.7e-7]);
    let calibration = calibration(model, centrifuge12());
    let report = html_report(&Report::new(&calibration)).unwrap();
    let mut at = 0;
    for row in parameter_rows(&calibration) {
        let cell =
            format!("<b>{}</b></td><td>{}</td><td>{}</td>", row.name, html(&row.value_text), row.sigma_text);
        let found = report[at..].find(&cell).unwrap_or_else(|| panic!("{cell} not after byte {at}"));
        at += found + cell.len();
    }
    assert!(report.contains("<b>k2_z</b></td><td>5.70000×10<sup>−7</sup></td>"));
}

#[test]
fn comparison_rows_are_the_inputs_of_table_4() {
    let tables = tables();
    let plan = centrifuge12();
    let table2 = model_from_table(&tables, "table2_centrifuge_parameters");
    let table3 = model_from_table(&tables, "table3_gravity_parameters");
    let plateaus = plateaus_from_model(&plan, &table2, Physics::PerElement);
    let (gravity, centrifuge) = (calibration(table3, plan.clone()), calibration(table2, plan.clone()));
    let evaluation = evaluate(&plan, &plateaus, &[&gravity, &centrifuge]).unwrap();
    let names = vec!["gravity".to_string(), "centrifuge".to_string()];
    let comparison = ErrorComparison::from_evaluation(&evaluation, &names).unwrap();
    let expected = rows(&tables, "table4_absolute_error_g");
    assert_eq!(comparison.rows.len(), expected.len());
    for (row, want) in comparison.rows.iter().zip(expected) {
        let axis = ["x", "y", "z"].iter().position(|a| *a == want[0].as_str().unwrap()).unwrap();
        assert_eq!(row.axis, axis);
        assert!((row.input_g - want[1].as_f64().unwrap()).abs() < 0.006, "{row:?} vs {want}");
        // The model the plateaus came from leaves (almost) nothing; the other one leaves a visible error.
        assert!(row.abs_error_g[1] < 2e-3 && row.abs_error_g.iter().all(|e| e.is_finite()), "{row:?}");
    }
}

#[test]
fn residuals_and_gravity_directions_come_from_the_model() {
    let tables = tables();
    let model = model_from_table(&tables, "table3_gravity_parameters");
    let plan = tumble6();
    let plateaus = plateaus_from_model(&plan, &model, Physics::PerElement);
    let residuals = model_residuals(&plan, &model, &plateaus);
    assert_eq!(residuals.len(), 6);
    assert!(residuals.iter().flat_map(|r| r.residual).all(|v| v.abs() < 1e-12));
    let tumble = calibration(model.clone(), plan.clone());
    let directions = gravity_directions(&tumble, &plateaus).expect("a gravity-field plan");
    // Each direction is the position's up axis.
    for (direction, position) in directions.iter().zip(&plan.positions) {
        let up = position.up.unit();
        let dot: f64 = (0..3).map(|k| direction[k] * up[k]).sum();
        assert!(dot > 1.0 - 1e-9, "{} up {up:?}, direction {direction:?}", position.label);
    }
    let spun = calibration(model, centrifuge12());
    assert_eq!(gravity_directions(&spun, &plateaus), None);
}
