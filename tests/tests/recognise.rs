//! The plan recognised from the data: simulated centrifuge, tumble and hand-held logs (the core's
//! simulator and the independent generator `rig_sim`), and imucal's recorded session.

use accelcal::plan::{Rig, centrifuge12, tumble6};
use accelcal::raw::SampleBlock;
use accelcal::raw::reader::{ColumnRef, ReadOptions, TimeSource};
use accelcal::recognise::{Candidates, recognise_labels};
use accelcal::session::{Session, SessionOptions, SessionResult, calibrate};
use accelcal::simulate::handheld::{Handheld, HandheldConfig};
use accelcal::simulate::{Simulation, SimulationConfig};
use accelcal::solve::{Solution, SolveOptions};
use accelcal::{Plan, Vec3};
use accelcal_tests::oracle::from_plan;
use accelcal_tests::rig_sim::{Campaign, campaign_csv, paper_rig};

const IMUCAL_SESSION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/imucal/annotated_session.csv");
use accelcal_tests::imucal::GRAVITY as IMUCAL_GRAVITY;

/// Sample blocks through a recognising session, as the page's worker feeds them.
fn recognise_blocks(blocks: &[SampleBlock], gravity: Option<f64>) -> SessionResult {
    let session = Session::recognising(Candidates::presets(gravity), SessionOptions::default()).unwrap();
    let (_, mut analysis) = session.into_parts();
    for block in blocks {
        analysis.push_block(block).unwrap();
    }
    analysis.finish(None).unwrap()
}

/// A log's bytes through a recognising session.
fn recognise_bytes(bytes: &[u8], read: ReadOptions, gravity: Option<f64>) -> SessionResult {
    let options = SessionOptions { read, ..SessionOptions::default() };
    let mut session = Session::recognising(Candidates::presets(gravity), options).unwrap();
    for chunk in bytes.chunks(1 << 16) {
        session.push(chunk).unwrap();
    }
    session.finish().unwrap()
}

fn core_campaign(plan: &Plan, seed: u64) -> Vec<SampleBlock> {
    let config = SimulationConfig { rate_hz: 250.0, seed, ..SimulationConfig::default() };
    let mut simulation = Simulation::new(plan, &config).unwrap();
    std::iter::from_fn(|| simulation.next_block(4096)).collect()
}

#[track_caller]
fn check_choice(result: &SessionResult, expected: &str, what: &str) {
    let choice = result.plan_choice.as_ref().unwrap();
    assert_eq!(choice.plan.name, expected, "{what}: {}", choice.reason);
    assert_eq!(result.plan.name, expected);
    assert!(result.report().contains(&format!("plan {expected} recognised: ")), "{}", result.report());
    assert!(result.refusal().is_none(), "{what}: {:?}", result.refusal());
}

#[test]
fn core_simulator_campaigns_are_recognised() {
    for seed in [1, 2] {
        let result = recognise_blocks(&core_campaign(&centrifuge12(), seed), None);
        check_choice(&result, "centrifuge12", "centrifuge12 campaign");
        assert!(result.plan_choice.as_ref().unwrap().reason.contains("accelerated"));
        assert_eq!(result.plateaus.len(), 48);
        let result = recognise_blocks(&core_campaign(&tumble6(), seed), None);
        check_choice(&result, "tumble6", "tumble6 campaign");
        assert_eq!(result.plateaus.len(), 6);
        calibrate(&result, &SolveOptions::default()).unwrap();
    }
}

#[test]
fn hand_held_sessions_are_recognised_as_free() {
    for seed in 0..4 {
        let config = HandheldConfig { seed, ..HandheldConfig::default() };
        let mut simulation = Handheld::new(&config).unwrap();
        let blocks: Vec<SampleBlock> = std::iter::from_fn(|| simulation.next_block(4096)).collect();
        let result = recognise_blocks(&blocks, None);
        check_choice(&result, "free", &format!("hand-held seed {seed}"));
        assert_eq!(result.plateaus.len(), config.orientations, "{}", result.report());
        calibrate(&result, &SolveOptions::default()).unwrap();
    }
}

/// The independent generator's logs: the paper's campaign and a tumble on the same rig.
#[test]
fn independent_campaigns_are_recognised() {
    let (log, _) = campaign_csv(&Campaign::paper(true, 4));
    let result = recognise_bytes(log.as_bytes(), ReadOptions::default(), None);
    check_choice(&result, "centrifuge12", "rig_sim paper campaign");
    let (_, steps) = from_plan(&tumble6());
    let tumble = Campaign { rig: paper_rig(), steps, ..Campaign::paper(false, 5) };
    let (log, _) = campaign_csv(&tumble);
    let result = recognise_bytes(log.as_bytes(), ReadOptions::default(), None);
    check_choice(&result, "tumble6", "rig_sim tumble");
    assert_eq!(result.plateaus.len(), 6);
}

/// The bias difference from imucal's as an acceleration (m/s²): K⁻¹·Δb times imucal's g.
fn bias_error_m_s2(solution: &Solution) -> Vec3 {
    // K⁻¹(U − U0) of imucal's model at the fitted bias.
    let a = accelcal_tests::imucal::reference_model().compensate(solution.calibration.model.bias).unwrap();
    a.map(|v| v * IMUCAL_GRAVITY)
}

/// imucal's session without its labels and with no plan (imucal's README; its example_cal.json is
/// its Ferraris calibration on the human annotation). Read as the CLI reads it without flags (no
/// rate: 12 plateaus, the six positions and six pauses a few tenths of a degree from them) and with
/// its rate (204.8 Hz: 6 plateaus). Every plateau lies within the tilt limit of an axis, so tumble6
/// wins over free: the pauses repeat positions, and the free fit of such clustered directions
/// determines the metric's cross terms poorly (tests/free.rs). The bias is within 0.05 m/s² of imucal's.
#[test]
fn imucal_session_without_plan_is_tumble6_and_matches_imucal() {
    let bytes = std::fs::read(IMUCAL_SESSION).unwrap();
    for rate in [None, Some(204.8)] {
        let read = ReadOptions {
            columns: ["acc_x", "acc_y", "acc_z"].iter().map(|n| ColumnRef::Name(n.to_string())).collect(),
            time: rate.map_or(TimeSource::default(), TimeSource::Rate),
            ..ReadOptions::default()
        };
        let result = recognise_bytes(&bytes, read, Some(IMUCAL_GRAVITY));
        check_choice(&result, "tumble6", "imucal");
        let detected = result.detection.as_ref().unwrap().plateaus.len();
        assert_eq!(detected, if rate.is_none() { 12 } else { 6 });
        assert_eq!(result.plateaus.len(), 6);
        assert!(
            matches!(result.plan.rig, Rig::GravityField { gravity_m_s2 } if gravity_m_s2 == IMUCAL_GRAVITY)
        );
        let solution = calibrate(&result, &SolveOptions::default()).unwrap();
        let error = bias_error_m_s2(&solution);
        println!(
            "imucal, no plan, rate {rate:?}: {detected} plateaus, {}; bias − imucal's = {error:.4?} m/s²",
            result.plan_choice.as_ref().unwrap().reason
        );
        assert!(error.iter().all(|e| e.abs() < 0.05), "{error:?}");
    }
}

#[test]
fn labels_name_their_plan() {
    let candidates = Candidates::presets(None);
    let names = |l: &[&str]| l.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let imucal = names(&["x_a", "x_p", "x_rot", "y_a", "y_p", "z_a", "z_p"]);
    assert_eq!(recognise_labels(&imucal, &candidates).unwrap().plan.name, "tumble6");
    let centrifuge = names(&["1", "1@10", "2@30"]);
    assert_eq!(recognise_labels(&centrifuge, &candidates).unwrap().plan.name, "centrifuge12");
    // Bare numbers name positions of any plan: no choice is made from them.
    assert!(recognise_labels(&names(&["1", "2", "3"]), &candidates).is_err());
    assert!(recognise_labels(&[], &candidates).is_err());
}

/// A log with no plateaus gives an error, not a choice.
#[test]
fn nothing_detected_is_an_error() {
    let session = Session::recognising(Candidates::presets(None), SessionOptions::default()).unwrap();
    let message = session.finish().unwrap_err().to_string();
    assert!(!message.is_empty());
}
