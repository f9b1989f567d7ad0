//! A rig whose rate differs from its set points: with the measured rate per plateau (the plateau
//! table's `omega_rad_s` or `rpm` column) lsq recovers the sensor; without it, the rate error shows in
//! every scale factor. The data come from the independent kinematic oracle (tests/src/oracle.rs).

use accelcal::formats::plateau_csv::{read_plateau_csv, write_plateau_csv};
use accelcal::plan::centrifuge12;
use accelcal::solve::{ModelKind, SolveOptions, calibrate};
use accelcal_tests::rig_sim::{paper_rig, paper_steps, plateau_table, table2_sensor};

/// The rig turns 0.1% fast: the inputs are 0.2% larger than the set points say.
const RATE_SCALE: f64 = 1e-3;

fn largest_relative_scale_error(model: &accelcal::SensorModel, truth: &accelcal::SensorModel) -> f64 {
    (0..3).map(|i| ((model.matrix[i][i] - truth.matrix[i][i]) / truth.matrix[i][i]).abs()).fold(0.0, f64::max)
}

#[test]
fn each_plateau_uses_its_measured_rate() {
    let plan = centrifuge12();
    let mut rig = paper_rig();
    rig.errors.rate_scale = RATE_SCALE;
    let steps = paper_steps();
    let sensor = table2_sensor(false);
    let truth = sensor.to_model(false);
    let mut plateaus = plateau_table(&rig, &steps, &sensor);
    let options = SolveOptions::default().with_model(ModelKind::Linear);
    let nominal = calibrate(&plan, &plateaus, &options).unwrap().calibration.model;
    // Without the measured rate the scale factors take the rate error twice (ω² ∝ (1 + 1e-3)²).
    let error = largest_relative_scale_error(&nominal, &truth);
    assert!((error - 2e-3).abs() < 1e-4, "nominal rate: scale error {error:e}");
    // With it (written as rpm and read back through the plateau table), the truth to rounding.
    for p in &mut plateaus {
        p.omega_rad_s = Some(rig.true_omega(p.set_g));
    }
    let text = write_plateau_csv(&plan, &plateaus);
    assert!(text.starts_with("position,set_g,ux,uy,uz,omega_rad_s\n"), "{text}");
    let back = read_plateau_csv(text.as_bytes(), &plan).unwrap();
    assert_eq!(back, plateaus);
    let rpm_text = text.replace("omega_rad_s", "rpm");
    let in_rpm = read_plateau_csv(rpm_text.as_bytes(), &plan).unwrap();
    let measured = calibrate(&plan, &back, &options).unwrap().calibration.model;
    let error = largest_relative_scale_error(&measured, &truth);
    assert!(error < 1e-12, "measured rate: scale error {error:e}");
    for i in 0..3 {
        assert!((measured.bias[i] - truth.bias[i]).abs() < 1e-12, "bias {i}");
    }
    // The rpm column is the same rate in other units: rad/s = rpm · 2π/60.
    for (a, b) in in_rpm.iter().zip(&plateaus) {
        let expected = b.omega_rad_s.unwrap() * std::f64::consts::TAU / 60.0;
        assert!((a.omega_rad_s.unwrap() - expected).abs() <= 1e-12 * expected.max(1.0));
    }
}

#[test]
fn a_measured_rate_needs_a_centrifuge_plan() {
    let plan = accelcal::plan::tumble6();
    let message =
        read_plateau_csv(b"position,set_g,ux,uy,uz,rpm\nx_p,0,1,2,3,0\n", &plan).unwrap_err().to_string();
    assert!(message.contains("line 2, column 6") && message.contains("centrifuge plan"), "{message}");
    let message = read_plateau_csv(b"position,set_g,ux,uy,uz,rpm,omega_rad_s\n", &centrifuge12())
        .unwrap_err()
        .to_string();
    assert!(message.contains("not both"), "{message}");
}
