//! imucal's recorded session: `ferraris` on the labelled static positions reproduces imucal's own
//! calibration of that session (imucal's example_cal.json, a Ferraris calibration).
//!
//! imucal stores `K_a` (scale) and `R_a` (rotation) such that a reading is `K_a·R_a·a + b_a` with `a` in
//! m/s². accelcal's matrix maps an input in g, so it must equal `K_a·R_a·g` with imucal's g = 9.81.

use accelcal::plan::{Rig, tumble6};
use accelcal::raw::labelled::average_labelled;
use accelcal::raw::reader::{ColumnRef, ReadOptions};
use accelcal::solve::{Method, SolveOptions};
use accelcal::{Mat3, Plan, Plateau, Vec3};

const SESSION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/imucal/annotated_session.csv");
use accelcal_tests::imucal::GRAVITY as IMUCAL_GRAVITY;
const TOLERANCE: f64 = 1e-9;

fn plan() -> Plan {
    let mut plan = tumble6();
    plan.rig = Rig::GravityField { gravity_m_s2: IMUCAL_GRAVITY };
    plan
}

/// imucal's result as accelcal parameters: bias, and matrix per g (`K_a·R_a·9.81`).
fn imucal_expected() -> (Vec3, Mat3) {
    let model = accelcal_tests::imucal::reference_model();
    (model.bias, model.matrix)
}

/// The session's six static positions, averaged by its `part` label column.
fn labelled_plateaus() -> Vec<Plateau> {
    let bytes = std::fs::read(SESSION).unwrap();
    let options = ReadOptions { label: Some(ColumnRef::Name("part".into())), ..ReadOptions::default() };
    let (header, labelled) = average_labelled(&bytes, &options, &plan()).unwrap();
    assert_eq!(header.channel_names(), ["acc_x", "acc_y", "acc_z"]);
    assert_eq!(labelled.plateaus.len(), 6);
    // The rotation segments are no static position.
    assert_eq!(labelled.notes.len(), 3, "{:?}", labelled.notes);
    assert!(labelled.notes.iter().all(|n| n.contains("_rot")));
    labelled.plateaus
}

#[track_caller]
fn check_close(what: &str, got: f64, expected: f64) {
    let error = (got - expected).abs() / expected.abs();
    assert!(error <= TOLERANCE, "{what}: {got} vs imucal's {expected} (relative error {error:.1e})");
}

#[test]
fn labelled_averages_give_imucal_parameters() {
    let plateaus = labelled_plateaus();
    let mean = |label: &str| plateaus[plan().position_index(label).unwrap()].mean;
    let (bias, per_g) = imucal_expected();
    for i in 0..3 {
        let axis = ["x", "y", "z"][i];
        let (plus, minus) = (mean(&format!("{axis}_p")), mean(&format!("{axis}_a")));
        check_close(&format!("b_a[{i}]"), (plus[i] + minus[i]) / 2.0, bias[i]);
        for (row, expected_row) in per_g.iter().enumerate() {
            check_close(&format!("K[{row}][{i}]"), (plus[row] - minus[row]) / 2.0, expected_row[i]);
        }
    }
    // Counts are those of the labelled rows in the file.
    let counts: Vec<u64> = plateaus.iter().map(|p| p.count.unwrap()).collect();
    assert_eq!(counts, [1028, 1061, 734, 848, 881, 1044]);
}

#[test]
fn ferraris_reproduces_imucal() {
    let plateaus = labelled_plateaus();
    let options = SolveOptions {
        method: Method::Ferraris,
        output_unit: "a.u.".to_string(),
        source: "imucal annotated_session.csv".to_string(),
        ..SolveOptions::default()
    };
    let solution = accelcal::solve::calibrate(&plan(), &plateaus, &options).unwrap();
    let model = &solution.calibration.model;
    let (bias, per_g) = imucal_expected();
    for i in 0..3 {
        check_close(&format!("bias[{i}]"), model.bias[i], bias[i]);
        for (j, expected) in per_g[i].iter().enumerate() {
            check_close(&format!("matrix[{i}][{j}]"), model.matrix[i][j], *expected);
        }
    }
    assert_eq!(solution.calibration.gravity_m_s2, IMUCAL_GRAVITY);
}
