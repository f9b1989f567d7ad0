//! Drift of simulated sensors recalibrated over years (issue 18's must-show): each sensor drifts
//! linearly with rates drawn by this test; each calibration is an lsq fit of a noisy plateau table
//! from the independent rig model (`rig_sim`, the paper's rig and positions). The history's
//! `rate_per_year` (the history JSON that `accelcal history show --json` prints) must lie within
//! 2·`u_rate_per_year` of the true rate for 90–99 % of the parameters: a normal estimate with the right
//! uncertainty does so 95.4 % of the time (GUM, JCGM 100 §G.3).

use accelcal::formats::calibration_json::{CalibrationExtras, write_calibration_record};
use accelcal::formats::history_json::{SensorDocument, to_json};
use accelcal::history::{DAYS_PER_YEAR, Date, HistoryRecord, read_record, sensor_history};
use accelcal::plan::centrifuge12;
use accelcal::solve::{ModelChoice, ModelKind, SolveOptions, calibrate};
use accelcal_tests::oracle::Sensor;
use accelcal_tests::rig_sim::{PlateauNoise, noisy_plateau_table, paper_rig, paper_steps, table2_sensor};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

const SENSORS: usize = 40;
const CALIBRATIONS: usize = 6;

/// The true sensor after `years`, from its state at 0 and its rates per year.
fn drifted(start: &Sensor, rates: &Sensor, years: f64) -> Sensor {
    let mut sensor = start.clone();
    for i in 0..3 {
        sensor.bias[i] += rates.bias[i] * years;
        for j in 0..3 {
            sensor.k[i][j] += rates.k[i][j] * years;
        }
    }
    sensor
}

/// The true rate of a parameter named as in the calibration JSON.
fn true_rate(rates: &Sensor, name: &str) -> f64 {
    let axis = |c: u8| (c - b'x') as usize;
    let bytes = name.as_bytes();
    match name {
        _ if name.starts_with("U0") => rates.bias[axis(bytes[2])],
        // k_ij: input axis i, output axis j, so K[j][i].
        _ if name.starts_with("k_") => rates.k[axis(bytes[3])][axis(bytes[2])],
        _ => panic!("unexpected parameter {name}"),
    }
}

/// One version 2 calibration document of `sensor` on `date`.
fn calibration_document(serial: &str, date: Date, sensor: &Sensor, seed: u64) -> String {
    let plan = centrifuge12();
    let noise = PlateauNoise { std: [2e-3; 3], count: 200, seed };
    let plateaus = noisy_plateau_table(&paper_rig(), &paper_steps(), sensor, &noise);
    let options = SolveOptions { model: ModelChoice::Fixed(ModelKind::Linear), ..SolveOptions::default() };
    let solution = calibrate(&plan, &plateaus, &options).unwrap();
    // Every third calibration carries its GUM budget (its noise component weighs it), the rest the
    // solver's stated uncertainty: both kinds of record.
    let budget = seed
        .is_multiple_of(3)
        .then(|| accelcal::uncertainty::budget(&plan, &plateaus, &solution, &options).unwrap());
    let mut extras = CalibrationExtras { budget, plateaus, ..CalibrationExtras::default() };
    extras.meta.insert("serial".into(), serial.into());
    extras.meta.insert("date".into(), date.to_string());
    write_calibration_record(&solution.calibration, &extras)
}

#[test]
fn drift_rates_cover_the_truth_within_two_standard_uncertainties() {
    let mut rng = Pcg64::seed_from_u64(18);
    let base = table2_sensor(false);
    let first = Date::from_civil(2019, 3, 1).unwrap();
    let (mut inside, mut total, mut chi2_dof_sum, mut chi2_count) = (0usize, 0usize, 0.0, 0usize);
    for s in 0..SENSORS {
        let serial = format!("SIM-{s:03}");
        // Rates of a few σ per year: bias ~1e-4 V/yr, K ~2e-5 V/g/yr.
        let mut rates = Sensor { bias: [0.0; 3], k: [[0.0; 3]; 3], k2: [0.0; 3] };
        for i in 0..3 {
            rates.bias[i] = rng.random_range(-1e-4..1e-4);
            for j in 0..3 {
                rates.k[i][j] = rng.random_range(-2e-5..2e-5);
            }
        }
        let mut records = Vec::new();
        for c in 0..CALIBRATIONS {
            // Roughly yearly, with a few weeks of scatter.
            let days = (c as f64 * DAYS_PER_YEAR * 0.9 + rng.random_range(0.0..60.0)).round() as i64;
            let date = first.plus_days(days);
            let sensor = drifted(&base, &rates, days as f64 / DAYS_PER_YEAR);
            let text = calibration_document(&serial, date, &sensor, (s * 100 + c) as u64 + 1);
            let (calibration, extras, read_serial, read_date) = read_record(&text).unwrap();
            assert_eq!((read_serial.as_str(), read_date), (serial.as_str(), date));
            records.push(HistoryRecord {
                id: c as i64 + 1,
                sha256: String::new(),
                date,
                calibration,
                extras,
            });
        }
        let history = sensor_history(&serial, records, None, first.plus_days(3000)).unwrap();
        let json = to_json(&SensorDocument::from_history(&history));
        let document: SensorDocument = serde_json::from_str(&json).unwrap();
        assert_eq!(document.drift.len(), 12);
        for drift in &document.drift {
            let rate = drift.rate_per_year.unwrap();
            let u = drift.u_rate_per_year.unwrap();
            assert!(u > 0.0);
            total += 1;
            if (rate - true_rate(&rates, &drift.parameter)).abs() <= 2.0 * u {
                inside += 1;
            }
            chi2_dof_sum += drift.chi2_dof.unwrap();
            chi2_count += 1;
        }
    }
    let coverage = inside as f64 / total as f64;
    let mean_chi2_dof = chi2_dof_sum / chi2_count as f64;
    println!(
        "drift coverage: {inside}/{total} = {:.1} % within 2u; mean χ²/dof {mean_chi2_dof:.3}",
        100.0 * coverage
    );
    assert!((0.90..=0.99).contains(&coverage), "coverage {coverage}");
    // χ²/dof with 4 dof per parameter averages 1 when the weights are right (σ of the mean 0.035 here).
    assert!((0.85..=1.15).contains(&mean_chi2_dof), "mean χ²/dof {mean_chi2_dof}");
}
