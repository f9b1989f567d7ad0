//! Plateau detection and assignment on simulated campaigns and on imucal's recorded session.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use accelcal::Plan;
use accelcal::formats::truth_json::{read_truth_json, write_truth_json};
use accelcal::plan;
use accelcal::raw::SampleBlock;
use accelcal::raw::assign::{AssignOptions, Assignment, assign};
use accelcal::raw::detect::{DetectOptions, Detection, detect_blocks};
use accelcal::raw::reader::{ColumnRef, RawReader, ReadOptions, TimeSource};
use accelcal::simulate::{Simulation, SimulationConfig, Truth, csv};
use accelcal::solve::{Method, ModelKind, SolveOptions, calibrate};
use accelcal::{AXIS_NAMES, SensorModel};

const IMUCAL_SESSION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/imucal/annotated_session.csv");
/// imucal's session is sampled at 204.8 Hz (imucal's README).
const IMUCAL_RATE_HZ: f64 = 204.8;

fn simulate(plan: &Plan, config: &SimulationConfig, block: usize) -> (Vec<SampleBlock>, Truth) {
    let mut simulation = Simulation::new(plan, config).unwrap();
    let truth = simulation.truth();
    let mut blocks = Vec::new();
    while let Some(b) = simulation.next_block(block) {
        blocks.push(b);
    }
    (blocks, truth)
}

fn imucal_options(label: bool) -> ReadOptions {
    ReadOptions {
        columns: ["acc_x", "acc_y", "acc_z"].iter().map(|n| ColumnRef::Name(n.to_string())).collect(),
        time: TimeSource::Rate(IMUCAL_RATE_HZ),
        label: if label { Some(ColumnRef::Name("part".to_string())) } else { None },
        ..Default::default()
    }
}

/// Reads imucal's session in chunks of `chunk` bytes; returns the blocks and the reader's label table.
fn read_imucal(chunk: usize, label: bool) -> (Vec<SampleBlock>, Vec<String>) {
    let bytes = std::fs::read(IMUCAL_SESSION).unwrap();
    let mut reader = RawReader::new(imucal_options(label));
    let mut blocks = Vec::new();
    for piece in bytes.chunks(chunk) {
        blocks.push(reader.push(piece).unwrap());
    }
    blocks.push(reader.finish().unwrap());
    let labels = reader.header().map(|h| h.labels.clone()).unwrap_or_default();
    (blocks, labels)
}

/// Every step assigned, each to a plateau inside that step's true hold; the unused ones are the extras.
fn check_against_truth(plan: &Plan, truth: &Truth, detection: &Detection, assignment: &Assignment) {
    assert_eq!(assignment.steps.len(), plan.step_count());
    assert_eq!(truth.segments.len(), plan.step_count());
    for (step, segment) in assignment.steps.iter().zip(&truth.segments) {
        assert_eq!((step.position, step.set_g), (segment.position, segment.set_g));
        let index = step.plateau.unwrap_or_else(|| panic!("{}", assignment.report()));
        let plateau = &detection.plateaus[index];
        // A slow approach to the final attitude at the end of a handling cannot be told from the
        // plateau until it exceeds the noise; allow 5 % of the plateau outside the hold.
        let inside = plateau.end.min(segment.end).saturating_sub(plateau.start.max(segment.start));
        assert!(
            inside * 20 >= (plateau.end - plateau.start) * 19,
            "position {} at {} g: plateau {}..{} outside the hold {}..{}",
            step.label,
            step.set_g,
            plateau.start,
            plateau.end,
            segment.start,
            segment.end
        );
        // Trimmed by 0.5 s (in whole windows) at both ends, but the rest of the hold kept.
        let hold = segment.end - segment.start;
        let lost = (1.6 * truth.rate_hz) as u64;
        assert!(plateau.count + lost >= hold, "only {} of {hold} samples", plateau.count);
    }
    // No plateau that lies mostly inside a true hold is left unused.
    for unused in &assignment.unused {
        let p = &detection.plateaus[unused.index];
        assert!(
            !truth.segments.iter().any(|s| {
                let inside = p.end.min(s.end).saturating_sub(p.start.max(s.start));
                inside * 2 > p.end - p.start
            }),
            "plateau {} inside a step's hold was not used: {}",
            unused.index,
            unused.reason
        );
    }
}

#[test]
fn simulated_centrifuge_campaign() {
    let plan = plan::centrifuge12();
    let config = SimulationConfig { seed: 11, ..Default::default() };
    assert!(config.model.second_order.is_some());
    let (blocks, truth) = simulate(&plan, &config, 4096);
    let detection = detect_blocks(&blocks, &DetectOptions::default()).unwrap();
    let assignment = assign(&plan, &detection.plateaus, &AssignOptions::default()).unwrap();
    println!("{}", assignment.report());
    check_against_truth(&plan, &truth, &detection, &assignment);
    // The extras: a rest after each spin-down and a stop during each handling.
    assert!(assignment.unused.len() >= 12, "{}", assignment.report());
    for c in 0..3 {
        let ratio = detection.noise[c] / config.noise_std[c];
        assert!((ratio - 1.0).abs() < 0.05, "noise estimate {:?}", detection.noise);
    }
    let table = assignment.plateaus();
    assert_eq!(table.len(), 48);
    assert!(table.iter().all(|p| p.span.is_some() && p.std.is_some() && p.count.is_some()));

    // The quadratic lsq fit on the detected plateaus lands within 4σ of the simulated sensor.
    let options = SolveOptions::default().with_model(ModelKind::Quadratic);
    let solution = calibrate(&plan, &table, &options).unwrap();
    let worst = check_within_uncertainty(&solution.calibration, &truth.model, 4.0);
    println!("lsq on detected plateaus: worst parameter {worst:.2} σ from the truth");
}

/// Each parameter within `k` of its reported standard uncertainty; returns the worst |error|/σ.
fn check_within_uncertainty(calibration: &accelcal::solve::Calibration, truth: &SensorModel, k: f64) -> f64 {
    let fit = &calibration.model;
    let sigma = calibration.uncertainty.as_ref().expect("lsq reports uncertainties");
    let mut worst: f64 = 0.0;
    let mut check = |name: String, value: f64, expected: f64, s: f64| {
        assert!(s > 0.0 && s.is_finite(), "{name}: σ = {s}");
        let z = (value - expected).abs() / s;
        assert!(z <= k, "{name}: {value} vs truth {expected}, {z:.1} σ (σ = {s:.3e})");
        worst = worst.max(z);
    };
    for i in 0..3 {
        check(format!("U0{}", AXIS_NAMES[i]), fit.bias[i], truth.bias[i], sigma.bias[i]);
        for j in 0..3 {
            check(format!("K[{i}][{j}]"), fit.matrix[i][j], truth.matrix[i][j], sigma.matrix[i][j]);
        }
        let (Some(k2), Some(true_k2), Some(s2)) = (fit.second_order, truth.second_order, sigma.second_order)
        else {
            panic!("quadratic fit without second-order terms");
        };
        check(format!("K2{}", AXIS_NAMES[i]), k2[i], true_k2[i], s2[i]);
    }
    worst
}

#[test]
fn simulated_campaign_with_drops_and_spikes() {
    // A longer handling stop and no pause: still every step, and stops never taken for steps.
    let plan = plan::centrifuge12();
    let config = SimulationConfig {
        seed: 5,
        pause_s: 0.0,
        handling_stop_s: 4.0,
        rate_hz: 500.0,
        time_column: false,
        ..Default::default()
    };
    let (mut blocks, truth) = simulate(&plan, &config, 1000);
    // A few isolated spikes inside holds.
    for segment in truth.segments.iter().step_by(5) {
        let sample = (segment.start + segment.end) / 2;
        for block in &mut blocks {
            if sample >= block.first_sample && sample < block.first_sample + block.len() as u64 {
                block.channels[0][(sample - block.first_sample) as usize] += 0.05;
            }
        }
    }
    let options = DetectOptions { rate_hz: Some(500.0), ..Default::default() };
    let detection = detect_blocks(&blocks, &options).unwrap();
    assert!(detection.plateaus.iter().map(|p| p.spikes).sum::<u64>() >= 10);
    let assignment = assign(&plan, &detection.plateaus, &AssignOptions::default()).unwrap();
    check_against_truth(&plan, &truth, &detection, &assignment);

    // Remove two plateaus: their steps are reported missing, the rest still assigned.
    let mut plateaus = detection.plateaus.clone();
    let drop: Vec<usize> = [5, 30].iter().map(|&k| assignment.steps[k].plateau.unwrap()).collect();
    let kept: Vec<_> =
        plateaus.drain(..).enumerate().filter(|(i, _)| !drop.contains(i)).map(|(_, p)| p).collect();
    let partial = assign(&plan, &kept, &AssignOptions::default()).unwrap();
    let missing: Vec<usize> =
        partial.steps.iter().enumerate().filter(|(_, s)| s.plateau.is_none()).map(|(k, _)| k).collect();
    assert_eq!(missing, vec![5, 30], "{}", partial.report());
    assert!(partial.report().contains("MISSING"));
}

#[test]
fn simulated_tumble() {
    let plan = plan::tumble6();
    let config = SimulationConfig { seed: 3, hold_s: 6.0, handling_stop_s: 3.0, ..Default::default() };
    let (blocks, truth) = simulate(&plan, &config, 4096);
    let detection = detect_blocks(&blocks, &DetectOptions::default()).unwrap();
    let assignment = assign(&plan, &detection.plateaus, &AssignOptions::default()).unwrap();
    println!("{}", assignment.report());
    check_against_truth(&plan, &truth, &detection, &assignment);
    // The five stops at random attitudes are found and rejected as tilted (or as a repeat).
    assert_eq!(assignment.unused.len(), detection.plateaus.len() - 6);
    assert!(assignment.unused.iter().any(|u| u.reason.starts_with("tilted")), "{}", assignment.report());
}

#[test]
fn imucal_session_by_gravity_direction() {
    let (blocks, _) = read_imucal(1 << 16, false);
    let detection = detect_blocks(&blocks, &DetectOptions::default()).unwrap();
    let plan = plan::tumble6();
    let assignment = assign(&plan, &detection.plateaus, &AssignOptions::default()).unwrap();
    println!("{}", assignment.report());
    // The labels, read separately, say which position each sample was in.
    let (labelled, names) = read_imucal(1 << 16, true);
    let labels: Vec<&str> =
        labelled.iter().flat_map(|b| b.labels.iter().map(|&l| names[l as usize].as_str())).collect();
    assert_eq!(labels.len() as u64, detection.samples);
    for step in &assignment.steps {
        let plateau = &detection.plateaus[step.plateau.unwrap()];
        let span = &labels[plateau.start as usize..plateau.end as usize];
        assert!(span.iter().all(|&l| l == step.label), "{} got samples labelled {:?}", step.label, span[0]);
        assert!(plateau.count >= 400, "{} samples", plateau.count);
    }

    // ferraris on the detected plateaus against imucal's own result on the labelled ones.
    let options =
        SolveOptions { method: Method::Ferraris, output_unit: "counts".to_string(), ..Default::default() };
    let mut plan = plan;
    plan.rig.set_gravity_m_s2(9.81);
    let solution = calibrate(&plan, &assignment.plateaus(), &options).unwrap();
    let model = &solution.calibration.model;
    let (bias, matrix) = imucal_reference();
    let mut worst_bias: f64 = 0.0;
    let mut worst_matrix: f64 = 0.0;
    for i in 0..3 {
        worst_bias = worst_bias.max((model.bias[i] - bias[i]).abs());
        for j in 0..3 {
            worst_matrix = worst_matrix.max((model.matrix[i][j] - matrix[i][j]).abs());
        }
    }
    // Relative to 1 g of output (about 2050 counts).
    let scale = (matrix[0][0] + matrix[1][1] + matrix[2][2]) / 3.0;
    println!(
        "ferraris on detected plateaus vs imucal's example_cal.json: bias within {worst_bias:.2} counts \
         ({:.2e} g), matrix within {worst_matrix:.2} counts/g ({:.2e} of scale)",
        worst_bias / scale,
        worst_matrix / scale
    );
    assert!(worst_bias < 0.6, "bias differs by {worst_bias} counts");
    assert!(worst_matrix / scale < 5e-4, "matrix differs by {worst_matrix} counts/g");
}

fn imucal_reference() -> ([f64; 3], [[f64; 3]; 3]) {
    let model = accelcal_tests::imucal::reference_model();
    (model.bias, model.matrix)
}

#[test]
fn chunking_does_not_change_plateaus() {
    let (reference, _) = read_imucal(1 << 20, false);
    let expected = detect_blocks(&reference, &DetectOptions::default()).unwrap();
    assert_eq!(expected.plateaus.len(), 6);
    for chunk in [1, 2, 3, 7, 64, 1000, 4093] {
        let (blocks, _) = read_imucal(chunk, false);
        assert_eq!(
            detect_blocks(&blocks, &DetectOptions::default()).unwrap(),
            expected,
            "chunks of {chunk} bytes"
        );
    }
    let plan = plan::centrifuge12();
    let config = SimulationConfig { rate_hz: 300.0, ..Default::default() };
    let (blocks, _) = simulate(&plan, &config, 1 << 20);
    let expected = detect_blocks(&blocks, &DetectOptions::default()).unwrap();
    for size in [1, 31, 32, 33, 4096] {
        let (blocks, _) = simulate(&plan, &config, size);
        assert_eq!(detect_blocks(&blocks, &DetectOptions::default()).unwrap(), expected, "blocks of {size}");
    }
}

#[test]
fn simulated_campaigns_over_seeds_and_rates() {
    // Different handling paths, vibration levels and rates; every step is found each time.
    let plan = plan::centrifuge12();
    for (seed, rate) in [(30, 1000.0), (41, 200.0), (42, 300.0), (43, 2500.0)] {
        let config = SimulationConfig {
            seed,
            rate_hz: rate,
            vibration_g: 0.25 * (seed % 4) as f64,
            hold_s: 6.0,
            ..Default::default()
        };
        let (blocks, truth) = simulate(&plan, &config, 4096);
        let detection = detect_blocks(&blocks, &DetectOptions::default()).unwrap();
        let assignment = assign(&plan, &detection.plateaus, &AssignOptions::default()).unwrap();
        check_against_truth(&plan, &truth, &detection, &assignment);
        let options = SolveOptions::default().with_model(ModelKind::Quadratic);
        let solution = calibrate(&plan, &assignment.plateaus(), &options).unwrap();
        check_within_uncertainty(&solution.calibration, &truth.model, 4.0);
    }
    let plan = plan::tumble6();
    for seed in 50..56 {
        let config = SimulationConfig { seed, hold_s: 5.0, ..Default::default() };
        let (blocks, truth) = simulate(&plan, &config, 4096);
        let detection = detect_blocks(&blocks, &DetectOptions::default()).unwrap();
        let assignment = assign(&plan, &detection.plateaus, &AssignOptions::default()).unwrap();
        check_against_truth(&plan, &truth, &detection, &assignment);
    }
}

#[test]
fn simulated_csv_through_the_reader() {
    // The CSV text and truth JSON a user would get, read back as a user's file would be.
    let plan = plan::centrifuge12();
    let config = SimulationConfig { seed: 8, rate_hz: 400.0, ..Default::default() };
    let (blocks, truth) = simulate(&plan, &config, 1000);
    let mut bytes = csv::header(true).as_bytes().to_vec();
    for block in &blocks {
        csv::write_block(&mut bytes, block, true);
    }
    let (again, _) = simulate(&plan, &config, 333);
    let mut bytes_again = csv::header(true).as_bytes().to_vec();
    for block in &again {
        csv::write_block(&mut bytes_again, block, true);
    }
    assert_eq!(bytes, bytes_again, "same seed, same bytes");
    let truth = read_truth_json(&write_truth_json(&truth)).unwrap();

    let mut reader = RawReader::new(ReadOptions::default());
    let mut detector = accelcal::raw::detect::Detector::new(DetectOptions::default()).unwrap();
    for chunk in bytes.chunks(100_000) {
        detector.push(&reader.push(chunk).unwrap()).unwrap();
    }
    detector.push(&reader.finish().unwrap()).unwrap();
    let header = reader.header().unwrap();
    assert_eq!(header.channel_names(), ["ux", "uy", "uz"]);
    let detection = detector.finish().unwrap();
    assert!((detection.rate_hz.unwrap() - 400.0).abs() < 1e-6);
    let assignment = assign(&plan, &detection.plateaus, &AssignOptions::default()).unwrap();
    check_against_truth(&plan, &truth, &detection, &assignment);
}
