//! `--plan free` end to end: a simulated hand-held session calibrated from its raw log, the plateau
//! table it saves read back, and imucal's session (refused with its rate, calibrated without).

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use accelcal::formats::calibration_json::read_calibration_json;
use accelcal::formats::truth_json::read_truth_json;
use accelcal::solve::free::metric_with_uncertainty;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const IMUCAL_CAL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/imucal/example_cal.json");
const IMUCAL_SESSION: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/imucal/annotated_session.csv");

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-free").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_accelcal")).args(args).current_dir(dir).output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn a_simulated_hand_held_log_calibrates_under_free() {
    let dir = scratch("hand");
    let out =
        run(&dir, &["simulate", "--plan", "free", "-o", "hand.csv", "--truth", "truth.json", "--seed", "4"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let args = ["calibrate", "hand.csv", "--plan", "free", "-o", "cal.json", "--save-plateaus", "t.csv"];
    let out = run(&dir, &[&args[..], &["--orientation-svg", "o.svg"]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report = text(&out.stdout);
    assert!(report.contains("method ellipsoid") && report.contains("Gauge: imu_tk"), "{report}");
    let svg = std::fs::read_to_string(dir.join("o.svg")).unwrap();
    assert!(svg.contains("Gravity directions of 24 intervals"), "{svg}");
    let json = std::fs::read_to_string(dir.join("cal.json")).unwrap();
    assert!(json.contains("\"gauge\""), "{json}");
    let calibration = read_calibration_json(&json).unwrap();
    let truth = read_truth_json(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap();
    // The bias within 4σ of the simulated sensor's (Zhang et al. 2022, Table 2).
    let u = calibration.uncertainty.as_ref().unwrap();
    for c in 0..3 {
        let z = (calibration.model.bias[c] - truth.model.bias[c]).abs() / u.bias[c];
        assert!(z < 4.0, "bias {c}: {z:.2}σ");
    }
    // The metric within 1e-3 relative (its σ is about 2e-4).
    let truth_metric = accelcal::solve::free::metric(&truth.model).unwrap();
    let zero = vec![vec![0.0; 12]; 12];
    let (fitted, _) = metric_with_uncertainty(&calibration.model, &zero).unwrap();
    for i in 0..3 {
        let relative = (fitted[i][i] - truth_metric[i][i]).abs() / truth_metric[i][i];
        assert!(relative < 1e-3, "metric {i}{i}: {relative:.2e}");
    }
    // The saved interval table reads back under the free plan and gives the same calibration.
    let out = run(&dir, &["calibrate", "t.csv", "--plan", "free", "-o", "again.json"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let again = read_calibration_json(&std::fs::read_to_string(dir.join("again.json")).unwrap()).unwrap();
    for c in 0..3 {
        assert!((again.model.bias[c] - calibration.model.bias[c]).abs() < 1e-4 * u.bias[c].max(1e-12) + 1e-9);
    }
}

/// imucal's session with its rate (204.8 Hz) gives its six positions only: refused, naming tumble6.
/// Without a rate the detector also keeps six short pauses around the rotations, and the free fit
/// finds imucal's bias (example_cal.json's b_a) within 0.5 counts, with a warning that the directions
/// cluster.
#[test]
fn imucal_session_under_free() {
    let dir = scratch("imucal");
    let columns = ["--columns", "acc_x,acc_y,acc_z", "--unit", "counts", "--gravity", "9.81"];
    let mut args = vec!["calibrate", IMUCAL_SESSION, "--plan", "free", "--rate", "204.8"];
    args.extend(columns);
    let out = run(&dir, &args);
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("the data have 6") && stderr.contains("--plan tumble6"), "{stderr}");

    let mut args = vec!["calibrate", IMUCAL_SESSION, "--plan", "free", "-o", "cal.json"];
    args.extend(columns);
    let out = run(&dir, &args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("cluster in a few orientations"), "{}", text(&out.stdout));
    let calibration = read_calibration_json(&std::fs::read_to_string(dir.join("cal.json")).unwrap()).unwrap();
    let imucal: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(IMUCAL_CAL).unwrap()).unwrap();
    let imucal_bias = [0, 1, 2].map(|c| imucal["b_a"][c].as_f64().unwrap());
    for c in 0..3 {
        let difference = (calibration.model.bias[c] - imucal_bias[c]).abs();
        assert!(difference < 0.5, "bias {c}: {difference} counts");
    }
}
