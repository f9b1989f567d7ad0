//! A raw campaign whose rig turns faster than its set points, logged with the rig's measured rate (an
//! `rpm` column) by the independent generator (tests/src/rig_sim.rs, the kinematic oracle): through the
//! core session each plateau takes its own mean rate and lsq lands on the truth; read without the rate
//! column, the rate error shows in every scale factor.

use accelcal::plan::centrifuge12;
use accelcal::raw::reader::{RateSource, ReadOptions};
use accelcal::session::{Session, SessionOptions, calibrate};
use accelcal::solve::{ModelKind, SolveOptions};
use accelcal_tests::rig_sim::{Campaign, campaign_csv};

fn fit(csv: &str, angular_rate: RateSource) -> (accelcal::SensorModel, Vec<accelcal::Plateau>, String) {
    let read = ReadOptions { angular_rate, ..ReadOptions::default() };
    let mut session =
        Session::new(centrifuge12(), SessionOptions { read, ..SessionOptions::default() }).unwrap();
    for chunk in csv.as_bytes().chunks(1 << 16) {
        session.push(chunk).unwrap();
    }
    let result = session.finish().unwrap();
    let report = result.report();
    let options = SolveOptions::default().with_model(ModelKind::Linear);
    let solution = calibrate(&result, &options).unwrap();
    (solution.calibration.model, result.plateaus, report)
}

fn worst_scale_error(model: &accelcal::SensorModel, truth: &accelcal::SensorModel) -> f64 {
    (0..3).map(|i| ((model.matrix[i][i] - truth.matrix[i][i]) / truth.matrix[i][i]).abs()).fold(0.0, f64::max)
}

#[test]
fn each_plateau_takes_its_measured_rate_from_the_log() {
    let mut campaign = Campaign::paper(false, 21);
    campaign.rig.errors.rate_scale = 1e-3;
    campaign.rpm_column = true;
    campaign.noise_std = [2e-4; 3];
    let (csv, truth) = campaign_csv(&campaign);
    let truth_model = truth.sensor.to_model(false);
    let (measured, plateaus, report) = fit(&csv, RateSource::Auto);
    assert!(report.contains("measured rate: column rpm, in rpm"), "{report}");
    assert_eq!(plateaus.len(), 48);
    // Each plateau's rate is the true one of its hold (a spinning plateau is steady).
    for p in plateaus.iter().filter(|p| p.set_g > 0.0) {
        let hold = truth.holds.iter().find(|h| h.position == p.position && h.set_g == p.set_g).unwrap();
        let omega = p.omega_rad_s.unwrap();
        assert!(
            (omega - hold.omega_rad_s).abs() < 1e-6 * hold.omega_rad_s,
            "{omega} vs {}",
            hold.omega_rad_s
        );
    }
    let error = worst_scale_error(&measured, &truth_model);
    assert!(error < 2e-5, "with the measured rate: scale error {error:e}");
    // Without it, the scale factors take the rate error twice: (1 + 1e-3)² − 1.
    let (nominal, plateaus, _) = fit(&csv, RateSource::None);
    assert!(plateaus.iter().all(|p| p.omega_rad_s.is_none()));
    let error = worst_scale_error(&nominal, &truth_model);
    assert!((error - 2e-3).abs() < 2e-4, "with the nominal rate: scale error {error:e}");
}
