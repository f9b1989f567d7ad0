//! The native side of the browser test: a simulated raw log written to a file, and the calibration the
//! native pipeline (reader → detection → assignment → lsq, every option at its default, as the CLI
//! uses them) computes from that file.

use accelcal::formats::calibration_json::write_calibration_json;
use accelcal::plan::centrifuge12;
use accelcal::raw::assign::{AssignOptions, assign};
use accelcal::raw::detect::{DetectOptions, Detector};
use accelcal::raw::reader::{RawReader, ReadOptions};
use accelcal::simulate::{Simulation, SimulationConfig, csv};
use accelcal::solve::{SolveOptions, calibrate};
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::Path;
use std::time::Instant;

/// Writes a simulated centrifuge12 campaign with the paper's Table 2 sensor to `path`; returns bytes.
pub fn simulate_log(path: &Path, seed: u64, rate_hz: f64, hold_s: f64) -> Result<u64, String> {
    let plan = centrifuge12();
    let config = SimulationConfig { seed, rate_hz, hold_s, ..SimulationConfig::default() };
    let mut simulation = Simulation::new(&plan, &config).map_err(|e| format!("simulation: {e}"))?;
    let file = File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut out = BufWriter::new(file);
    let mut buffer = Vec::with_capacity(1 << 22);
    buffer.extend_from_slice(csv::header(config.time_column).as_bytes());
    let mut bytes = 0u64;
    while let Some(block) = simulation.next_block(65_536) {
        csv::write_block(&mut buffer, &block, config.time_column);
        out.write_all(&buffer).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        bytes += buffer.len() as u64;
        buffer.clear();
    }
    out.flush().map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(bytes)
}

/// Calibrates the log at `log` natively and writes the calibration JSON to `json`; returns seconds.
pub fn calibrate_log(log: &Path, json: &Path) -> Result<f64, String> {
    let started = Instant::now();
    let plan = centrifuge12();
    let name = log.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut file = File::open(log).map_err(|e| format!("cannot open {}: {e}", log.display()))?;
    let mut reader = RawReader::new(ReadOptions::default());
    let mut detector = Detector::new(DetectOptions::default()).map_err(|e| e.to_string())?;
    let mut chunk = vec![0u8; 8 << 20];
    loop {
        let read = file.read(&mut chunk).map_err(|e| format!("cannot read {}: {e}", log.display()))?;
        if read == 0 {
            break;
        }
        let block = reader.push(&chunk[..read]).map_err(|e| format!("{name}: {e}"))?;
        detector.push(&block).map_err(|e| format!("{name}: {e}"))?;
    }
    let block = reader.finish().map_err(|e| format!("{name}: {e}"))?;
    detector.push(&block).map_err(|e| format!("{name}: {e}"))?;
    let detection = detector.finish().map_err(|e| format!("{name}: {e}"))?;
    let assignment =
        assign(&plan, &detection.plateaus, &AssignOptions::default()).map_err(|e| format!("{name}: {e}"))?;
    let options = SolveOptions { source: name.clone(), ..SolveOptions::default() };
    let solution = calibrate(&plan, &assignment.plateaus(), &options).map_err(|e| format!("{name}: {e}"))?;
    let seconds = started.elapsed().as_secs_f64();
    std::fs::write(json, write_calibration_json(&solution.calibration))
        .map_err(|e| format!("cannot write {}: {e}", json.display()))?;
    Ok(seconds)
}
