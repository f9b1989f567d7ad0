//! `--certificate` and `--meta` on `calibrate` and `export` (issue 9): the certificate names the
//! serial, gives k = 2 expanded uncertainties and the budget, and prints the SHA-256 of the
//! calibration JSON and of the source file. (Its page count is checked by printing it with headless
//! Chromium, outside the test suite.)

use accelcal::export::certificate::sha256_hex;
use accelcal::formats::calibration_json::read_calibration_record;
use accelcal::uncertainty::TYPE_A_ONLY;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-tests").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(dir: &Path, args: &[&str]) -> String {
    let output = Command::new(env!("CARGO_BIN_EXE_accelcal")).args(args).current_dir(dir).output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert_eq!(output.status.code(), Some(0), "{args:?}: {}", String::from_utf8_lossy(&output.stderr));
    stdout
}

/// The plateaus of Table 2's sensor (Zhang et al. 2022) with a small deterministic scatter.
fn plateau_table(plan: &accelcal::Plan) -> String {
    let model = accelcal::simulate::plateaus::table2_model();
    let mut text = String::from("position,set_g,ux,uy,uz,n,sx,sy,sz\n");
    let mut k = 0.0f64;
    for position in &plan.positions {
        for &set_g in &position.steps_g {
            k += 1.0;
            let u = model.output_per_element(&plan.element_inputs(position, set_g));
            let wiggle = 5e-6 * (k * 1.7).sin();
            text.push_str(&format!(
                "{},{set_g},{},{},{},1000,0.0002,0.0002,0.0002\n",
                position.label,
                u[0] + wiggle,
                u[1] - wiggle,
                u[2] + 0.5 * wiggle
            ));
        }
    }
    text
}

#[test]
fn calibrate_and_export_write_certificates() {
    let dir = scratch("certificate");
    let plan = accelcal::plan::centrifuge12();
    std::fs::write(dir.join("table.csv"), plateau_table(&plan)).unwrap();
    let toml = accelcal::formats::plan_toml::write_plan_toml(&plan).replacen(
        "\n[[positions]]",
        "\n[rig.uncertainty]\nradius_m = 0.0002\nalignment_deg = 0.05\n\n[[positions]]",
        1,
    );
    std::fs::write(dir.join("rig.toml"), toml).unwrap();
    let report = run(
        &dir,
        &[
            "calibrate",
            "table.csv",
            "--plan",
            "rig.toml",
            "--model",
            "linear",
            "-o",
            "cal.json",
            "--certificate",
            "cert.html",
            "--meta",
            "serial=SN-0042",
            "--meta",
            "operator=Ann",
            "--c-header",
            "cal.h",
        ],
    );
    assert!(report.contains("type A and type B"), "{report}");
    let json = std::fs::read_to_string(dir.join("cal.json")).unwrap();
    let (calibration, extras) = read_calibration_record(&json).unwrap();
    let budget = extras.budget.as_ref().expect("a budget");
    assert_eq!(extras.meta["serial"], "SN-0042");
    assert_eq!(extras.plateaus.len(), 48);
    // The combined uncertainty is what the JSON calls uncertainty; alignment dominates the noise here.
    let u = calibration.uncertainty.as_ref().unwrap();
    assert_eq!(u.matrix[0][0], budget.standard()[1]);
    let alignment = budget.contribution(accelcal::uncertainty::Source::Alignment).unwrap();
    assert!(alignment.standard[0] > budget.contributions[0].standard[0]);
    let table = std::fs::read(dir.join("table.csv")).unwrap();
    assert_eq!(extras.source_sha256.as_deref(), Some(sha256_hex(&table).as_str()));
    let html = std::fs::read_to_string(dir.join("cert.html")).unwrap();
    assert!(html.contains("serial SN-0042"));
    assert!(html.contains("k = 2") && html.contains("Uncertainty budget") && html.contains("alignment"));
    assert!(html.contains(&sha256_hex(json.as_bytes())), "the certificate names the JSON's hash");
    assert!(html.contains(&sha256_hex(&table)));
    assert!(html.contains("@page { size: A4"));
    let header = std::fs::read_to_string(dir.join("cal.h")).unwrap();
    assert!(header.contains("Uncertainty of a compensated reading"));

    // export: from the file alone, with more metadata.
    run(&dir, &["export", "cal.json", "--certificate", "again.html", "--meta", "customer=ACME", "-q"]);
    let again = std::fs::read_to_string(dir.join("again.html")).unwrap();
    assert!(again.contains("serial SN-0042") && again.contains("ACME") && again.contains("Table 4 style"));

    // A plan without tolerances: every output says so.
    let bare = run(&dir, &["calibrate", "table.csv", "--plan", "centrifuge12", "--certificate", "bare.html"]);
    assert!(bare.contains(TYPE_A_ONLY), "{bare}");
    assert!(std::fs::read_to_string(dir.join("bare.html")).unwrap().contains(TYPE_A_ONLY));
}

/// A raw log is hashed while it is read (no second pass): the JSON's `source_sha256` is the file's,
/// for a log of several read chunks, and a run that writes no calibration does not need it.
#[test]
fn a_raw_logs_hash_is_made_while_reading() {
    let dir = scratch("raw-hash");
    let simulate = ["simulate", "--plan", "centrifuge12", "--seed", "3", "--rate", "1000", "--hold", "12"];
    run(&dir, &[&simulate[..], &["-o", "run.csv", "--quiet"]].concat());
    let bytes = std::fs::read(dir.join("run.csv")).unwrap();
    assert!(bytes.len() > 2 * (16 << 20), "the log spans several chunks: {} bytes", bytes.len());
    run(&dir, &["calibrate", "run.csv", "--plan", "centrifuge12", "--quiet", "-o", "cal.json"]);
    let json = std::fs::read_to_string(dir.join("cal.json")).unwrap();
    let (_, extras) = read_calibration_record(&json).unwrap();
    assert_eq!(extras.source_sha256.as_deref(), Some(sha256_hex(&bytes).as_str()));
}
