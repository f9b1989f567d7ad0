//! The exporters of a thermal calibration (issue 19, step e), on the campaign of the independent
//! generator (`accelcal_tests::thermal_sim`: tumble6 at −40…85 °C and centrifuge12 at 25 °C, bias and
//! scale factors quadratic in temperature).
//!
//! Checks: the C header, compiled with gcc, compensates a static log at −25 °C to each orientation's
//! ±1 g (the oracle's truth) within the compensated reading's expanded uncertainty (k = 2, GUM JCGM
//! 100 §6) and agrees with the core's `ThermalModel::compensate` to 1e-12 g; outside the calibrated
//! range it returns its flag; with the degree-2 bias term dropped the same tolerance fails. The
//! figure list has `thermal` only for a thermal record; the report and the certificate carry the
//! thermal section; imucal's JSON is refused.

use accelcal::export::c_header::{write_c_header_of, write_thermal_c_header};
use accelcal::export::certificate::certificate;
use accelcal::export::figures::{FigureSources, figures};
use accelcal::export::html_report::{Report, html_report};
use accelcal::formats::imucal_json::write_imucal_json_of;
use accelcal::record::{CalibrationRecord, DataSet, RecordOptions, calibrate};
use accelcal::solve::thermal::{ThermalModel, ThermalOptions};
use accelcal::{Vec3, solve::ModelKind};
use accelcal_tests::rig_sim::PlateauNoise;
use accelcal_tests::thermal_sim::{ThermalSensor, chamber_campaign, static_readings};
use std::path::{Path, PathBuf};

/// Samples averaged per static orientation, and their noise (V).
const STATIC_COUNT: u64 = 150_000;
const STATIC_NOISE_V: f64 = 2e-3;

fn record(thermal: bool, seed: u64) -> CalibrationRecord {
    let sensor = ThermalSensor::quadratic();
    let data: Vec<DataSet> = chamber_campaign(&sensor, seed)
        .into_iter()
        .map(|s| DataSet::table(s.name, s.plan, s.plateaus))
        .collect();
    let options =
        RecordOptions { thermal: thermal.then(ThermalOptions::default), ..RecordOptions::default() };
    calibrate(&data, &options).unwrap()
}

fn output_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Compiles `header` (saved as `name.h`) with a program that compensates each `(output,
/// temperature)` with `PREFIX_compensate_at`, runs it, and returns per case the status and `a`.
fn run_c(header: &str, prefix: &str, name: &str, cases: &[(Vec3, f64)]) -> Vec<(i32, Vec3)> {
    let dir = output_dir("thermal_c_header");
    std::fs::write(dir.join(format!("{name}.h")), header).unwrap();
    let mut program = format!("#include <stdio.h>\n#include \"{name}.h\"\n\nint main(void)\n{{\n");
    // NaN and infinity have no C99 literal without math.h: computed at run time from a volatile zero.
    program.push_str("    volatile double zero = 0.0;\n    double cases[][4] = {\n");
    let c_number = |v: f64| {
        if v.is_nan() {
            "(zero / zero)".to_string()
        } else if v.is_infinite() {
            format!("({}1.0 / zero)", if v < 0.0 { "-" } else { "" })
        } else {
            format!("{v:e}")
        }
    };
    for (u, t) in cases {
        let row: Vec<String> = [u[0], u[1], u[2], *t].into_iter().map(c_number).collect();
        program.push_str(&format!("        {{ {} }},\n", row.join(", ")));
    }
    program.push_str("    };\n    int k;\n    (void)zero;\n");
    program.push_str("    for (k = 0; k < (int)(sizeof cases / sizeof cases[0]); ++k) {\n");
    program.push_str("        double a[3];\n        double t = cases[k][3];\n");
    program.push_str(&format!("        int status = {prefix}_compensate_at(cases[k], t, a);\n"));
    program.push_str("        printf(\"%d %.17g %.17g %.17g\\n\", status, a[0], a[1], a[2]);\n    }\n");
    program.push_str("    return 0;\n}\n");
    accelcal_tests::c_program::compile_and_run(&dir, name, &program)
        .lines()
        .map(|line| {
            let fields: Vec<&str> = line.split_whitespace().collect();
            let value = |i: usize| fields[i].parse::<f64>().unwrap();
            (fields[0].parse().unwrap(), [value(1), value(2), value(3)])
        })
        .collect()
}

/// The largest ratio of |C's reading − truth| to the expanded uncertainty (k = 2) of the reading
/// at −25 °C over the six orientations and three axes, and the largest |C − core| (g).
fn check(header: &str, name: &str, model: &ThermalModel) -> (f64, f64) {
    let sensor = ThermalSensor::quadratic();
    let noise = PlateauNoise { std: [STATIC_NOISE_V; 3], count: STATIC_COUNT, seed: 99 };
    let readings = static_readings(&sensor, -25.0, &noise);
    let cases: Vec<(Vec3, f64)> = readings.iter().map(|(_, output)| (*output, -25.0)).collect();
    let results = run_c(header, "accelcal", name, &cases);
    let (mut worst_ratio, mut worst_core) = (0.0f64, 0.0f64);
    for ((truth, output), (status, a)) in readings.iter().zip(&results) {
        assert_eq!(*status, 0, "−25 °C lies inside the calibrated range");
        let core = model.compensate(*output, -25.0).unwrap();
        let u = model.reading_uncertainty(*output, -25.0).unwrap();
        for axis in 0..3 {
            // The reading's own noise: σ/√n of the mean through the scale factor.
            let noise_g =
                STATIC_NOISE_V / (STATIC_COUNT as f64).sqrt() / model.model_at(-25.0).matrix[axis][axis];
            let expanded = 2.0 * (u[axis] * u[axis] + noise_g * noise_g).sqrt();
            worst_ratio = worst_ratio.max((a[axis] - truth[axis]).abs() / expanded);
            worst_core = worst_core.max((a[axis] - core[axis]).abs());
        }
    }
    (worst_ratio, worst_core)
}

/// The C header of the thermal record reads ±1 g at −25 °C within U and as the core does; it flags
/// temperatures outside the range and input that is not finite; it has no single-temperature
/// `accelcal_compensate`. Dropping the degree-2 bias term makes the same check fail.
#[test]
fn the_c_header_follows_temperature() {
    let record = record(true, 3);
    let model = record.extras.thermal.clone().unwrap();
    let header = write_c_header_of(&record.calibration, &record.extras).unwrap();
    assert!(header.contains(
        "static inline int accelcal_compensate_at(const double u[3], double temperature_c, double a[3])"
    ));
    assert!(
        !header.contains("accelcal_compensate("),
        "a thermal header has no fixed-temperature compensation"
    );
    assert!(!header.contains("accelcal_bias[") && !header.contains("accelcal_inverse["));
    assert!(
        header.contains("Calibrated range: -40 to 85 degC") && header.contains("T_ref = 25 degC"),
        "{header}"
    );
    assert!(header.contains("Degrees: bias 2, scale factors 2, cross-couplings 0."), "{header}");
    let (ratio, core) = check(&header, "thermal", &model);
    println!("C header at −25 °C: at most {ratio:.2} U from the truth, {core:e} g from the core");
    assert!(ratio <= 1.0, "the C header's reading is {ratio} U from the truth");
    assert!(core <= 1e-12, "C and the core differ by {core:e} g");

    // Outside the range, and input that is not finite.
    let output = model.model_at(25.0).output([0.0, 0.0, 1.0]);
    let cases = [
        (output, 110.0),
        (output, -60.0),
        (output, 85.4),
        (output, f64::NAN),
        ([f64::INFINITY, 0.0, 0.0], 25.0),
    ];
    let results = run_c(&header, "accelcal", "thermal_flags", &cases);
    let statuses: Vec<i32> = results.iter().map(|r| r.0).collect();
    assert_eq!(statuses, [2, 1, 0, 3, 3], "above, below, inside the 0.5 °C margin, NaN, infinite input");
    // Above the range `a` is the extrapolated polynomials' value, as the core computes it.
    let extrapolated = model.compensate(output, 110.0).unwrap();
    for (c, core) in results[0].1.iter().zip(extrapolated) {
        assert!((c - core).abs() <= 1e-12, "{c} vs {core}");
    }
    assert_eq!(results[3].1, [0.0; 3], "a failed compensation leaves a at zero");

    // The obvious mistake: the degree-2 bias term dropped.
    let mut dropped = model.clone();
    for channel in &mut dropped.channels {
        for (k, term) in channel.terms.iter().enumerate() {
            if *term == (0, 2) {
                channel.values[k] = 0.0;
            }
        }
    }
    let wrong = write_thermal_c_header(&record.calibration, &dropped, "accelcal").unwrap();
    let (ratio, _) = check(&wrong, "dropped", &model);
    println!("without the degree-2 bias term: {ratio:.1} U");
    assert!(ratio > 3.0, "the tolerance does not see a dropped degree-2 term ({ratio} U)");
}

/// A quadratic thermal model's header (with its K2 polynomials and another prefix) agrees with the
/// core's Newton iteration to 1e-12 g.
#[test]
fn a_quadratic_thermal_header_agrees_with_the_core() {
    let sensor = ThermalSensor::quadratic();
    let (plan, plateaus, _) = accelcal::solve::joint::merge(&chamber_campaign(&sensor, 4)).unwrap();
    let options = ThermalOptions { model: ModelKind::Quadratic, ..ThermalOptions::default() };
    let model = accelcal::solve::thermal::fit(&plan, &plateaus, &options).unwrap();
    let calibration = record(false, 4).calibration;
    let header = write_thermal_c_header(&calibration, &model, "imu2").unwrap();
    assert!(header.contains("imu2_thermal_second_order[3][4]") && header.contains("IMU2_TEMPERATURE_ABOVE"));
    let cases: Vec<(Vec3, f64)> =
        [(-40.0, [1.0, 0.0, 0.0]), (0.0, [0.0, -1.0, 0.0]), (85.0, [0.3, 0.4, -0.8])]
            .iter()
            .map(|&(t, a)| (model.model_at(t).output(a), t))
            .collect();
    for (case, (status, a)) in cases.iter().zip(run_c(&header, "imu2", "quadratic", &cases)) {
        assert_eq!(status, 0);
        let core = model.compensate(case.0, case.1).unwrap();
        for axis in 0..3 {
            assert!((a[axis] - core[axis]).abs() <= 1e-12, "{a:?} vs {core:?}");
        }
    }
}

/// The figure list has `thermal` only for a thermal record; the report and the certificate carry
/// the thermal section, with coefficients near the generator's truth and user text escaped;
/// imucal's JSON is refused naming what to do.
#[test]
fn the_report_the_certificate_and_imucal() {
    let sensor = ThermalSensor::quadratic();
    let mut thermal = record(true, 6);
    let plain = record(false, 6);
    let ids = |record: &CalibrationRecord| -> Vec<String> {
        let report = Report::of_record(record);
        figures(&FigureSources { report: Some(&report), noise: None }, None)
            .into_iter()
            .map(|f| f.id)
            .collect()
    };
    assert!(ids(&thermal).contains(&"thermal".to_string()), "{:?}", ids(&thermal));
    assert!(!ids(&plain).contains(&"thermal".to_string()), "{:?}", ids(&plain));

    thermal.calibration.output_unit = "V<script>".to_string();
    let report = html_report(&Report::of_record(&thermal)).unwrap();
    let certificate = certificate(&thermal.calibration, &thermal.extras).unwrap();
    let model = thermal.extras.thermal.as_ref().unwrap();
    for (name, html) in [("report", &report), ("certificate", &certificate)] {
        let section =
            &html[html.find("id=\"thermal-model\"").unwrap_or_else(|| panic!("{name}: no section"))..];
        assert!(!html.contains("V<script>"), "{name}: the unit is not escaped");
        assert!(section.contains("<th class=\"l\">T_ref</th><td class=\"l\">25 °C</td>"), "{name}");
        assert!(section.contains("<td class=\"l\">−40 to 85 °C</td>"), "{name}");
        assert!(section.contains("−40, −10, 25, 55, 85 °C"), "{name}");
        assert!(section.contains("Degree of the bias</th><td class=\"l\">2</td>"), "{name}");
        assert!(section.contains("bias raised to degree 2: F = "), "{name}");
        assert!(section.contains("type A from the thermal fit&#39;s covariance"), "{name}");
        assert!(section.contains("no rig type B is included"), "{name}");
        assert!(section.contains("<th>u: noise (type A)</th>") && !section.contains("u: radius"), "{name}");
        assert!(section.contains("data-figure=\"thermal\"") && section.contains("<svg"), "{name}");
        assert!(section.contains("85 °C (highest)"), "{name}");
        assert!(!html.contains("NaN") && !html.contains("inf<"), "{name}");
        // The degree-1 bias coefficient of x as shown, against the generator's truth (±3u).
        let (value, u) = model.coefficient(0, 0, 1).unwrap();
        let truth = sensor.coefficient(0, 0, 1);
        assert!((value - truth).abs() <= 3.0 * u, "{value} vs {truth} ± {u}");
        let shown = accelcal::export::format::value_and_sigma(value, Some(u));
        // Without rig tolerances the one source is the noise, all of u.
        let row = format!(
            "<td class=\"l\">U0x</td><td>1</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">V&lt;script&gt;/°C</td>",
            accelcal::export::format::html(&shown.0),
            accelcal::export::format::html(&shown.1),
            accelcal::export::format::html(&accelcal::export::format::significant(u, 2))
        );
        assert!(section.contains(&row), "{name}: {row}");
    }
    assert!(certificate.contains("calibration JSON (version 3)"));
    assert!(certificate.contains("This calibration has a thermal model."));
    // The report's embedded JSON keeps the thermal model.
    let embedded = accelcal::export::html_report::extract_calibration_json(&report).unwrap();
    let back = CalibrationRecord::from_json(embedded).unwrap();
    assert_eq!(back.extras.thermal.as_ref(), Some(model));
    let plain_report = html_report(&Report::of_record(&plain)).unwrap();
    assert!(!plain_report.contains("thermal-model"));

    let error = write_imucal_json_of(&thermal.calibration, &thermal.extras).unwrap_err().to_string();
    assert!(
        error.contains("thermal model")
            && error.contains("no temperature terms")
            && error.contains("--thermal"),
        "{error}"
    );
    assert!(write_imucal_json_of(&plain.calibration, &plain.extras).is_ok());
    if let Ok(dir) = std::env::var("ACCELCAL_PLOT_DIR") {
        std::fs::write(format!("{dir}/thermal_report.html"), &report).unwrap();
        std::fs::write(format!("{dir}/thermal_certificate.html"), &certificate).unwrap();
    }
}

/// The self check (Table 4 style, the certificate's and batch's headline) of a thermal calibration
/// compensates each plateau at its own temperature: on the independent generator's campaign over
/// −40…85 °C it is at least 10× closer than the one-temperature model of the same data, whose bias
/// misses the quadratic drift, and the certificate says which model it checks.
#[test]
fn the_self_check_of_a_thermal_calibration_follows_temperature() {
    let thermal = record(true, 11);
    let plain = record(false, 11);
    let (with, without) = (thermal.headline_error().unwrap(), plain.headline_error().unwrap());
    eprintln!("self check: thermal {with:.3e} g, one-temperature {without:.3e} g");
    assert!(with.is_finite() && with < 0.1 * without, "thermal {with} g against one-temperature {without} g");
    let extras = &thermal.extras;
    let html = certificate(&thermal.calibration, extras).unwrap();
    assert!(html.contains("Compensated input (the thermal model at each plateau's temperature)"));
    // A plateau without a temperature cannot be checked against a thermal model: an error, not a number.
    let mut plateaus = extras.plateaus.clone();
    plateaus[3].temperature_c = None;
    let error = accelcal::evaluate::evaluate_thermal(
        &thermal.calibration.plan,
        &plateaus,
        &thermal.calibration,
        extras.thermal.as_ref().unwrap(),
    )
    .unwrap_err();
    assert!(error.to_string().contains("plateau 4"), "{error}");
}
