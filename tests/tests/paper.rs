//! Checks against Zhang et al. 2022 ("Calibration method for high range accelerometer"), Tables 1-4
//! and the second-order coefficients of section 3, as numbers in `data/paper/tables.json`.

use accelcal::evaluate::{Compensation, evaluate_with};
use accelcal::plan::{centrifuge12, element_radius};
use accelcal::simulate::plateaus::{second_order_paper, table2_model, table3_model};
use accelcal::solve::{Calibration, Method, ModelKind, SolveOptions, lsq, paper};
use accelcal::{Plateau, SensorModel};
use accelcal_tests::oracle::from_plan;
use accelcal_tests::paper::{model_difference, model_from_table, rows, second_order, tables};
use accelcal_tests::rig_sim::{plateau_table, table2_sensor};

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
    Calibration::new(Method::Paper, model, centrifuge12(), "V", "Zhang et al. 2022")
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

/// Table 2 as a sensor on the oracle's rig: one noise-free plateau per step of centrifuge12, each
/// element reading the full specific force at its own place.
fn table2_plateaus(second_order: bool) -> Vec<Plateau> {
    let (rig, steps) = from_plan(&centrifuge12());
    plateau_table(&rig, &steps, &table2_sensor(second_order))
}

/// Largest relative error over the biases and the matrix entries.
fn relative_error(got: &SensorModel, want: &SensorModel) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        worst = worst.max(((got.bias[i] - want.bias[i]) / want.bias[i]).abs());
        for j in 0..3 {
            worst = worst.max(((got.matrix[i][j] - want.matrix[i][j]) / want.matrix[i][j]).abs());
        }
    }
    worst
}

#[test]
fn lsq_returns_table2_from_the_oracles_plateaus() {
    let plan = centrifuge12();
    let truth = table2_sensor(false).to_model(false);
    let solution = lsq::solve(&plan, &table2_plateaus(false), &SolveOptions::default()).unwrap();
    let model = &solution.calibration.model;
    let (bias, matrix) = model_difference(model, &truth);
    let relative = relative_error(model, &truth);
    println!("lsq against Table 2: bias {bias:.1e} V, matrix {matrix:.1e} V/g, relative {relative:.1e}");
    check_model("lsq", model, &truth, 1e-7, 1e-7);
    assert!(relative <= 1e-9, "relative error {relative:e}");
    assert_eq!(solution.calibration.fit.plateaus, 48);
    assert!(solution.calibration.fit.residual_rms < 1e-12);
}

/// The paper's closed form on the same table. Its abscissa for both lines of a position pair is
/// the active element's input, and it only uses the radial and vertical channels: the down
/// channel's element sits elsewhere and senses another input, and that line's intercept, so eq.
/// 20's bias, absorbs `k·Δa`. The scale factors come from the active channels and stay exact.
#[test]
fn paper_misses_table2_by_its_simplification() {
    let plan = centrifuge12();
    let truth = table2_sensor(false).to_model(false);
    let model =
        paper::solve(&plan, &table2_plateaus(false), &SolveOptions::default()).unwrap().calibration.model;
    let (bias, matrix) = model_difference(&model, &truth);
    let mut scale: f64 = 0.0;
    for axis in 0..3 {
        scale = scale.max((model.matrix[axis][axis] - truth.matrix[axis][axis]).abs());
    }
    let u0z = model.bias[2] - truth.bias[2];
    let k_xz = model.matrix[2][0] - truth.matrix[2][0];
    println!(
        "paper on Table 2: bias error {bias:.2e} V (U0z {u0z:+.2e} V), matrix error {matrix:.2e} V/g \
         (k_xz {k_xz:+.2e} V/g), scale factors {scale:.0e} V/g"
    );
    // Positions 3/4: the z element senses ±set g at 0.5 m, the abscissa is the x element's
    // 0.926·set or −1.074·set; eq. 20 passes about k_xz·0.074·mean(set)/4 = −0.00127·0.074·15/4
    // ≈ −3.5e-4 V to U0z, less the other lines' smaller shares: 3.25e-4 V measured.
    assert!((3.0e-4..3.6e-4).contains(&u0z.abs()), "U0z error {u0z:e} V");
    assert!(u0z * truth.matrix[2][0] > 0.0, "the sign follows k_xz");
    assert!(bias <= 4e-4 && matrix <= 4e-6, "bias {bias:e} V, matrix {matrix:e} V/g");
    assert!(scale <= 1e-12, "scale factors {scale:e} V/g");
    // With the three elements at the mount centre every element senses the active input, and the
    // closed form is exact: the offsets are the whole cause.
    let mut centred = plan.clone();
    let accelcal::plan::Rig::Centrifuge(c) = &mut centred.rig else { panic!("a centrifuge") };
    c.element_positions_m = [[0.0; 3]; 3];
    let (rig, steps) = from_plan(&centred);
    let plateaus = plateau_table(&rig, &steps, &table2_sensor(false));
    let model = paper::solve(&centred, &plateaus, &SolveOptions::default()).unwrap().calibration.model;
    check_model("paper, elements at the mount centre", &model, &truth, 1e-9, 1e-9);
}

/// Table 4's rows with the outputs Table 2 predicts at their inputs (all elements reading the active
/// element's input, as the paper's data and compensation take it), compensated with `gravity`:
/// per row (axis, input, signed error of `gravity` on the active axis, paper's gravity column,
/// paper's centrifuge column).
fn table4_rows(gravity: &SensorModel) -> Vec<(usize, f64, f64, f64, f64)> {
    let tables = tables();
    let plan = centrifuge12();
    let (rig, steps) = from_plan(&plan);
    let sensor = table2_sensor(false);
    // Table 4's x rows come from positions 1/2 (Y down), y from 5/6 and z from 9/10 (X down).
    let pairs = [(0usize, 1usize), (4, 5), (8, 9)];
    let mut chosen: Vec<Plateau> = Vec::new();
    let mut expected = Vec::new();
    for row in rows(&tables, "table4_absolute_error_g") {
        let axis = ["x", "y", "z"].iter().position(|a| *a == row[0].as_str().unwrap()).unwrap();
        let input = row[1].as_f64().unwrap();
        let (inward, outward) = pairs[axis];
        let position = if input > 0.0 { inward } else { outward };
        let (set_g, forces) = steps[position]
            .steps_g
            .iter()
            .map(|&set| (set, rig.plateau_forces(&steps[position].position, set)))
            .find(|(_, f)| (f[axis][axis] - input).abs() < 0.005)
            .unwrap_or_else(|| panic!("no step of position {} gives {input} g", position + 1));
        let active = forces[axis];
        chosen.push(Plateau::new(position, set_g, sensor.output(&[active; 3])));
        expected.push((axis, input, row[2].as_f64().unwrap(), row[3].as_f64().unwrap()));
    }
    let gravity = calibration(gravity.clone());
    let evaluation = evaluate_with(&plan, &chosen, &[&gravity], Compensation::Plain).unwrap();
    evaluation
        .rows
        .iter()
        .zip(&expected)
        .map(|(row, &(axis, input, paper_gravity, paper_centrifuge))| {
            assert_eq!(row.active_axis, Some(axis));
            (axis, input, row.compensated[0][axis] - row.input[axis], paper_gravity, paper_centrifuge)
        })
        .collect()
}

fn transposed(model: &SensorModel) -> SensorModel {
    let mut m = model.clone();
    for i in 0..3 {
        for j in 0..3 {
            m.matrix[i][j] = model.matrix[j][i];
        }
    }
    m
}

/// Table 4's two columns come from the same measured outputs. With `d` the error of a parameter set
/// on the outputs Table 2 predicts, and the paper's centrifuge column `e2` the distance of the real
/// outputs from that prediction, the gravity column should be `|d ± e2|`. The x rows agree within
/// 0.012 g, what the five printed decimals of Table 3 allow at 32 g (±0.5e-5 V/g on 0.022 V/g is
/// 0.007 g) plus Table 4's own rounding; read transposed (k_ij as the effect of j on i), Table 3
/// misses by 0.023 g. The y and z rows do not fit this reading for either matrix (up to 0.05 g
/// apart: the paper's two sessions differ by more than its tables say), so they only get the
/// size check below.
#[test]
fn table4_x_rows_tell_table3_from_its_transpose() {
    let table3 = model_from_table(&tables(), "table3_gravity_parameters");
    let gap = |model: &SensorModel| {
        table4_rows(model)
            .iter()
            .filter(|row| row.0 == 0)
            .map(|&(_, _, d, paper_gravity, paper_centrifuge)| {
                let gap = |value: f64| (value.abs() - paper_gravity).abs();
                gap(d + paper_centrifuge).min(gap(d - paper_centrifuge))
            })
            .fold(0.0, f64::max)
    };
    let right = gap(&table3);
    let wrong = gap(&transposed(&table3));
    println!("Table 4 x rows: largest gap {right:.4} g with Table 3, {wrong:.4} g with it transposed");
    assert!(right <= 0.012, "Table 3: {right:.4} g");
    assert!(wrong > 0.012, "transposed Table 3 passes: {wrong:.4} g");
}

/// The size check on every row: Table 3's error within 0.07 g of the gravity column, and Table 3
/// far worse than the centrifuge column (the paper's conclusion).
#[test]
fn table4_gravity_parameters_are_far_worse_on_the_centrifuge() {
    let table3 = model_from_table(&tables(), "table3_gravity_parameters");
    let mut worse = 0;
    for (axis, input, d, paper_gravity, paper_centrifuge) in table4_rows(&table3) {
        println!("axis {axis} {input:>7.2} g: Table 3 {:.3} g (paper {paper_gravity:.3} g)", d.abs());
        assert!((d.abs() - paper_gravity).abs() <= 0.07, "axis {axis} at {input} g: {d} vs {paper_gravity}");
        if d.abs() > paper_centrifuge {
            worse += 1;
        }
    }
    // In the paper the gravity column is the larger in every row; here in 16 of 18 (the two
    // exceptions lie near where Table 3's error changes sign, at −29.64 g on y and −19.76 g on z).
    println!("Table 3 worse than the paper's centrifuge column in {worse} of 18 rows");
    assert!(worse >= 16, "Table 3 beats the centrifuge column in {} rows", 18 - worse);
}

#[test]
fn quadratic_lsq_recovers_the_second_order_coefficients() {
    let plan = centrifuge12();
    let truth = table2_sensor(true).to_model(true);
    let plateaus = table2_plateaus(true);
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
