//! Detection that holds for correlated noise: raw tumble6 and centrifuge12 logs from the independent
//! generator (`rig_sim`) whose noise is first-order low-pass filtered (AR(1), coefficient 0 to 0.99, the
//! σ of a sample kept) have every step detected and assigned, with no refusal, each plateau over most
//! of its true hold (issue 20).

use accelcal::plan::{centrifuge12, tumble6};
use accelcal::session::{Session, SessionOptions, SessionResult};
use accelcal::{Plan, Plateau};

use accelcal_tests::oracle::from_plan;
use accelcal_tests::rig_sim::{Campaign, TrueHold, campaign_csv, paper_rig};

const COEFFICIENTS: [f64; 7] = [0.0, 0.5, 0.8, 0.9, 0.95, 0.98, 0.99];

fn session(plan: &Plan, log: &str) -> SessionResult {
    let mut session = Session::new(plan.clone(), SessionOptions::default()).unwrap();
    for chunk in log.as_bytes().chunks(1 << 16) {
        session.push(chunk).unwrap();
    }
    session.finish().unwrap()
}

/// Every step assigned, no refusal, each plateau inside its true hold; returns the floor used.
fn check(what: &str, plan: &Plan, campaign: &Campaign) -> String {
    let (log, truth) = campaign_csv(campaign);
    let result = session(plan, &log);
    let report = result.report();
    assert!(result.refusal().is_none(), "{what}: refused: {:?}\n{report}", result.refusal());
    let assignment = result.assignment.as_ref().unwrap();
    let missing: Vec<String> = assignment.missing().map(|s| format!("{} {} g", s.label, s.set_g)).collect();
    assert!(missing.is_empty(), "{what}: steps not assigned: {missing:?}\n{report}");
    assert_eq!(result.plateaus.len(), truth.holds.len(), "{what}\n{report}");
    for plateau in &result.plateaus {
        let hold = matching_hold(plateau, &truth.holds, plan);
        let span = plateau.span.unwrap();
        // A static 0 g step may run on into the pause and a quiet handling before it: the plateau
        // covers most of its own hold.
        let overlap = span.end.min(hold.end).saturating_sub(span.start.max(hold.start));
        assert!(2 * overlap > hold.end - hold.start, "{what}: plateau {span:?} misses its hold\n{report}");
    }
    let detection = result.detection.as_ref().unwrap();
    let basis = detection.floor_basis[0];
    assert!(report.contains(&format!("noise floor from {}", basis.name())), "{report}");
    format!("{} {:.2e} (differences {:.2e})", basis.name(), detection.mean_noise[0], detection.noise[0])
}

/// White noise keeps the difference floor; strongly filtered noise uses the window means.
fn check_basis(floors: &[(f64, String)]) {
    for (phi, floor) in floors {
        if *phi == 0.0 {
            assert!(floor.starts_with("sample differences"), "φ = {phi}: {floor}");
        }
        if *phi >= 0.8 {
            assert!(floor.starts_with("window means"), "φ = {phi}: {floor}");
        }
    }
}

fn matching_hold<'a>(plateau: &Plateau, holds: &'a [TrueHold], plan: &Plan) -> &'a TrueHold {
    // The generator's steps are the plan's positions in order.
    holds.iter().find(|h| h.position == plateau.position && h.set_g == plateau.set_g).unwrap_or_else(|| {
        panic!("no hold for {} {} g", plan.positions[plateau.position].label, plateau.set_g)
    })
}

#[test]
fn tumble6_with_low_pass_noise() {
    let plan = tumble6();
    let (_, steps) = from_plan(&plan);
    let mut floors = Vec::new();
    for (k, &phi) in COEFFICIENTS.iter().enumerate() {
        // 2e-4 V per sample, as in the report.
        let campaign = Campaign {
            rig: paper_rig(),
            steps: steps.clone(),
            noise_std: [2e-4; 3],
            noise_ar1: phi,
            ..Campaign::paper(false, 100 + k as u64)
        };
        floors.push((phi, check(&format!("tumble6, φ = {phi}"), &plan, &campaign)));
    }
    eprintln!("tumble6 floors: {floors:?}");
    check_basis(&floors);
}

#[test]
fn centrifuge12_with_low_pass_noise() {
    let plan = centrifuge12();
    let mut floors = Vec::new();
    for (k, &phi) in COEFFICIENTS.iter().enumerate() {
        let campaign = Campaign { noise_ar1: phi, ..Campaign::paper(true, 200 + k as u64) };
        floors.push((phi, check(&format!("centrifuge12, φ = {phi}"), &plan, &campaign)));
    }
    eprintln!("centrifuge12 floors: {floors:?}");
    check_basis(&floors);
}
