//! Computes reference calibrations natively, at build time, for the browser test that checks that
//! the wasm build gives the same parameters (to 1e-12 relative) on the same input.
//!
//! The input is a seeded, noisy plateau table of the paper's sensor on the centrifuge12 plan, written
//! as plateau CSV (numbers that read back bit for bit); the outputs are the calibration JSON of each
//! method and model. Everything lands in `OUT_DIR/native_parity.txt`, which `tests/browser.rs`
//! includes. The build script runs on the host, so these numbers are the native ones.
//!
//! It also lists the files of the bad-input corpus (`tests/data/bad/`) as `include_bytes!` entries in
//! `OUT_DIR/bad_inputs.rs`, so `tests/bad_inputs.rs` carries every case file into the browser.

use accelcal::formats::calibration_json::write_calibration_json;
use accelcal::formats::plateau_csv::write_plateau_csv;
use accelcal::plan::{centrifuge12, tumble6};
use accelcal::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_from_model, table2_model};
use accelcal::solve::{Method, ModelKind, SolveOptions, calibrate};
use std::fmt::Write;

/// Separates the sections of the output file.
const SEPARATOR: &str = "\n=====\n";

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let mut out = String::new();
    let mut cases = 0;
    for (plan, methods) in
        [(centrifuge12(), vec![Method::Lsq, Method::Paper]), (tumble6(), vec![Method::Lsq, Method::Ferraris])]
    {
        let noise = PlateauNoise { std: [2e-4; 3], count: 4000, seed: 11 };
        let plateaus = match noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise) {
            Ok(plateaus) => plateaus,
            Err(error) => panic!("simulated plateaus for {}: {error}", plan.name),
        };
        for method in methods {
            for model in [ModelKind::Linear, ModelKind::Quadratic] {
                let options = SolveOptions { method, ..SolveOptions::default() }.with_model(model);
                // Combinations a solver refuses (too few positions for K2...) are simply not compared.
                let Ok(solution) = calibrate(&plan, &plateaus, &options) else { continue };
                let _ = write!(
                    out,
                    "{}{SEPARATOR}{}{SEPARATOR}{}{SEPARATOR}{}{SEPARATOR}",
                    plan.name,
                    options.method.name(),
                    write_plateau_csv(&plan, &plateaus),
                    write_calibration_json(&solution.calibration)
                );
                cases += 1;
            }
        }
    }
    assert!(cases >= 4, "only {cases} native reference calibrations");
    let path = std::path::Path::new(&std::env::var("OUT_DIR").unwrap_or_default()).join("native_parity.txt");
    if let Err(error) = std::fs::write(&path, out) {
        panic!("cannot write {}: {error}", path.display());
    }
    write_bad_input_list();
}

/// Writes `BAD_FILES: &[(&str, &[u8])]`, every file of `tests/data/bad/` by name. A missing folder gives
/// an empty list, which the test reports as missing case files.
fn write_bad_input_list() {
    let folder = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/bad");
    println!("cargo:rerun-if-changed={}", folder.display());
    let mut files: Vec<(String, std::path::PathBuf)> = std::fs::read_dir(&folder)
        .map(|entries| {
            entries
                .filter_map(|entry| entry.ok())
                .filter(|entry| entry.path().is_file())
                .map(|entry| (entry.file_name().to_string_lossy().into_owned(), entry.path()))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    let mut out = String::from("pub const BAD_FILES: &[(&str, &[u8])] = &[\n");
    for (name, path) in &files {
        let _ = writeln!(out, "    ({name:?}, include_bytes!({:?})),", path.display().to_string());
    }
    out.push_str("];\n");
    let path = std::path::Path::new(&std::env::var("OUT_DIR").unwrap_or_default()).join("bad_inputs.rs");
    if let Err(error) = std::fs::write(&path, out) {
        panic!("cannot write {}: {error}", path.display());
    }
}
