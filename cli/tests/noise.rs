//! `accelcal noise`: the Allan deviation of a static log from the tests' own coloured-noise generator
//! equals allantools' `oadev(data, rate, data_type="freq", taus)` to 1e-9 relative at every τ (the
//! peer); the longest static interval of a log with a ramp is found; bad flags name themselves.

// One index runs over three sample vectors.
#![allow(clippy::needless_range_loop)]

use accelcal_tests::allantools;
use accelcal_tests::coloured_noise::{NoiseRecipe, static_log};
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-noise").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `accelcal args` in `dir`, checks the exit code and returns stdout and stderr.
fn check(dir: &Path, args: &[&str], code: i32) -> (String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_accelcal")).args(args).current_dir(dir).output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(code), "accelcal {args:?}\n{stdout}\n{stderr}");
    (stdout, stderr)
}

fn recipes() -> [NoiseRecipe; 3] {
    [
        NoiseRecipe { white: 2e-3, ..Default::default() },
        NoiseRecipe { white: 1e-3, random_walk: 1e-5, ..Default::default() },
        NoiseRecipe { white: 3e-4, low_pass: 0.9, flicker: 5e-5, flicker_octaves: 12, ..Default::default() },
    ]
}

#[test]
fn json_matches_allantools_on_a_static_log() {
    let dir = scratch("allantools");
    let (text, samples) = static_log([2.5, 2.48, 3.1], recipes(), 200.0, 20_000, 17);
    std::fs::write(dir.join("static.csv"), text).unwrap();
    let (stdout, _) = check(&dir, &["noise", "static.csv", "--whole", "--json", "-o", "noise.html", "-q"], 0);
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["interval"]["samples"].as_u64(), Some(20_000));
    let rate = json["rate_hz"].as_f64().unwrap();
    assert!((rate / 200.0 - 1.0).abs() < 1e-9, "rate {rate}");
    for (c, channel) in json["channels"].as_array().unwrap().iter().enumerate() {
        let taus = &channel["tau_s"];
        // Octaves from one sample to a ninth of the record: 1..2048 samples.
        assert_eq!(taus.as_array().unwrap().len(), 12, "{channel}");
        let alphas: Vec<i64> = vec![0; taus.as_array().unwrap().len()];
        let request =
            serde_json::json!({ "rate": rate, "taus": taus, "channels": [samples[c]], "alphas": [alphas] });
        let answer = allantools::reference(&request.to_string());
        let theirs = answer["channels"][0]["adev"].as_array().unwrap();
        let ours = channel["adev"].as_array().unwrap();
        assert_eq!(theirs.len(), ours.len());
        for (k, (a, b)) in ours.iter().zip(theirs).enumerate() {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            assert!((a - b).abs() <= 1e-9 * b.abs(), "channel {c}, τ {}: {a} vs {b}", taus[k]);
        }
        let low = channel["adev_low"].as_array().unwrap();
        let high = channel["adev_high"].as_array().unwrap();
        for k in 0..ours.len() {
            assert!(low[k].as_f64() < ours[k].as_f64() && ours[k].as_f64() < high[k].as_f64());
        }
    }
    // White noise of 2e-3 per sample at 200 Hz: N = 2e-3/√200.
    let n = json["channels"][0]["terms"]["velocity_random_walk"]["value"].as_f64().unwrap();
    assert!((n / (2e-3 / 200f64.sqrt()) - 1.0).abs() < 0.05, "N {n}");
    let html = std::fs::read_to_string(dir.join("noise.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("velocity random walk"));
}

#[test]
fn longest_static_interval_and_given_times() {
    let dir = scratch("interval");
    // 30 s of ramp from 0 to 1, then 60 s static at 1, at 100 Hz.
    let (_, samples) =
        static_log([0.0; 3], [NoiseRecipe { white: 1e-3, ..Default::default() }; 3], 100.0, 9000, 3);
    let mut text = String::from("t,ux,uy,uz\n");
    for i in 0..9000 {
        let level = (i as f64 / 3000.0).min(1.0);
        let t = i as f64 / 100.0;
        text.push_str(&format!(
            "{t:?},{:?},{:?},{:?}\n",
            level + samples[0][i],
            level + samples[1][i],
            samples[2][i]
        ));
    }
    std::fs::write(dir.join("log.csv"), text).unwrap();
    let (stdout, _) = check(&dir, &["noise", "log.csv", "--json", "-q"], 0);
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["interval"]["basis"], "longest static interval");
    let start = json["interval"]["start_s"].as_f64().unwrap();
    let end = json["interval"]["end_s"].as_f64().unwrap();
    assert!((30.0..32.0).contains(&start) && end > 88.0, "{start} .. {end}");
    let (stdout, _) = check(&dir, &["noise", "log.csv", "--from", "40", "--to", "80", "-q"], 0);
    assert!(stdout.contains("given interval, samples 4000..8001"), "{stdout}");
    assert!(stdout.contains("velocity random walk N"));
    let (_, stderr) = check(&dir, &["noise", "log.csv", "--from", "80", "--to", "40"], 1);
    assert!(stderr.contains("--from (80 s) must be before --to (40 s)"), "{stderr}");
    let (_, stderr) = check(&dir, &["noise", "log.csv", "--from", "89.5", "-q"], 1);
    assert!(stderr.contains("at least 64 samples"), "{stderr}");
    let (_, stderr) = check(&dir, &["noise", "missing.csv"], 1);
    assert!(stderr.contains("missing.csv"), "{stderr}");
}

/// `simulate --low-pass`: a filtered logger's tumble is still detected and calibrated, its plateau means
/// on batch means; `--white-noise-type-a` goes back to s/√n; bad values name their flag.
#[test]
fn simulated_low_pass_logger() {
    let dir = scratch("low-pass");
    let simulate = ["simulate", "--plan", "tumble6", "--noise", "2e-4", "--low-pass", "0.95", "--hold", "30"];
    check(&dir, &[&simulate[..], &["-o", "tumble.csv", "-q"]].concat(), 0);
    let (stdout, _) = check(&dir, &["detect", "tumble.csv", "--plan", "tumble6"], 0);
    assert!(stdout.contains("noise floor from window means"), "{stdout}");
    assert!(
        stdout.contains("type A of the plateau means: batch means (correlated noise) on 6 of 6"),
        "{stdout}"
    );
    let (stdout, _) = check(&dir, &["detect", "tumble.csv", "--plan", "tumble6", "--white-noise-type-a"], 0);
    assert!(
        stdout.contains(
            "s/sqrt(n) on all 6 plateaus, as asked (white noise); batch means had found correlated noise on 6"
        ),
        "{stdout}"
    );
    check(&dir, &["calibrate", "tumble.csv", "--plan", "tumble6", "-o", "cal.json", "-q"], 0);
    let (_, stderr) = check(&dir, &["simulate", "--plan", "tumble6", "--low-pass", "1", "-o", "x.csv"], 1);
    assert!(stderr.contains("--low-pass"), "{stderr}");
    let (_, stderr) = check(&dir, &["simulate", "--plan", "tumble6", "--flicker", "-1", "-o", "x.csv"], 1);
    assert!(stderr.contains("--flicker"), "{stderr}");
    let (_, stderr) = check(&dir, &["simulate", "--plan", "free", "--random-walk", "1", "-o", "x.csv"], 1);
    assert!(stderr.contains("not to a free plan"), "{stderr}");
}
