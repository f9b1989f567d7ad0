//! The uncertainty budget against a GUM Supplement 1 (JCGM 101:2008) Monte Carlo: campaigns whose
//! plateaus come from the independent kinematic oracle (tests/src/oracle.rs, not the core's inputs), on rigs
//! drawn from the tolerances of issue 9, calibrated with the nominal plan. The full 1000-run table
//! is `examples/coverage.rs`; this test runs fewer, with windows to match.

use accelcal::plan::{RigUncertainty, centrifuge12};
use accelcal::solve::{ModelKind, SolveOptions, calibrate};
use accelcal::uncertainty::{RigState, Scope, Source, TYPE_A_ONLY, budget, specific_force};
use accelcal_tests::gum::{
    CoverageConfig, Normal, TrueRig, campaign, coverage_study, format_coverage, lab_frame_inputs, truth_model,
};

#[test]
fn the_oracle_agrees_with_the_core_at_the_nominal_rig_and_under_a_tilt() {
    let plan = centrifuge12();
    let mut random = Normal::new(7);
    let tolerances = RigUncertainty { alignment_deg: Some(0.5), ..RigUncertainty::default() };
    let rig = TrueRig::draw(&plan, &tolerances, &mut random);
    let nominal = TrueRig { mounts: vec![[0.0; 3]; 12], ..rig.clone() };
    for (index, position) in plan.positions.iter().enumerate() {
        let ours = lab_frame_inputs(&plan, &nominal, index, 30.0);
        let core = plan.element_inputs(position, 30.0);
        // A tilt of about 0.5°: the two compose the three rotations differently (the oracle x, then y,
        // then z; the core one rotation vector), so they agree to
        // second order in the angles (30 g · (0.009 rad)² ≈ 2.4e-3 g); a sign error would be 0.5 g.
        let tilted = lab_frame_inputs(&plan, &rig, index, 30.0);
        let omega2 = plan.omega_squared(30.0).unwrap();
        let core_tilted =
            specific_force(&plan, &RigState::nominal(&plan), position, omega2, rig.mounts[index]);
        for e in 0..3 {
            for k in 0..3 {
                assert!((ours[e][k] - core[e][k]).abs() < 1e-12, "position {index} element {e}");
                assert!((tilted[e][k] - core_tilted[e][k]).abs() < 3e-3, "position {index} element {e}");
            }
        }
    }
}

#[test]
fn without_tolerances_the_budget_says_type_a_only() {
    let plan = centrifuge12();
    let config = CoverageConfig::default();
    let mut random = Normal::new(3);
    let rig = TrueRig::draw(&plan, &RigUncertainty::default(), &mut random);
    let plateaus = campaign(&plan, &rig, &truth_model(ModelKind::Linear), &config, &mut random);
    let options = SolveOptions::default();
    let solution = calibrate(&plan, &plateaus, &options).unwrap();
    let b = budget(&plan, &plateaus, &solution, &options).unwrap();
    assert_eq!(b.scope, Scope::TypeAOnly);
    assert_eq!(b.scope.statement(), TYPE_A_ONLY);
    assert_eq!(b.contributions.iter().map(|c| c.source).collect::<Vec<_>>(), vec![Source::Noise]);
}

#[test]
fn paper_budget_carries_its_closed_form_bias() {
    let mut plan = centrifuge12();
    plan.rig_uncertainty = Some(accelcal_tests::gum::issue_tolerances());
    let config = CoverageConfig::default();
    let mut random = Normal::new(5);
    let rig = TrueRig::draw(&plan, &plan.rig_uncertainty.clone().unwrap(), &mut random);
    let plateaus = campaign(&plan, &rig, &truth_model(ModelKind::Linear), &config, &mut random);
    let options = SolveOptions { method: accelcal::solve::Method::Paper, ..SolveOptions::default() };
    let solution = calibrate(&plan, &plateaus, &options).unwrap();
    let b = budget(&plan, &plateaus, &solution, &options).unwrap();
    let bias = b.contribution(Source::ClosedFormBias).unwrap();
    // The paper's module documents 3.2e-4 V on U0z for Table 2's sensor.
    assert!((bias.standard[8] - 3.2e-4).abs() < 0.5e-4, "U0z bias {:e}", bias.standard[8]);
    assert!(b.notes.iter().any(|n| n.contains("closed form")));
}

#[test]
fn two_u_intervals_cover_the_truth() {
    let config = CoverageConfig { runs: 50, first_seed: 50_001, ..CoverageConfig::default() };
    let rows = coverage_study(&config);
    println!("{}", format_coverage(&rows, &config));
    let pooled = rows.iter().map(|r| r.coverage).sum::<f64>() / rows.len() as f64;
    // Issue 9's Must show: 92% to 98.5% of the parameter estimates (600 here; the example runs 1000).
    assert!((0.92..=0.985).contains(&pooled), "pooled coverage {:.1}%", 100.0 * pooled);
    for r in &rows {
        // 50 runs: one parameter's coverage has a standard deviation of 3.1%.
        assert!((0.82..=1.0).contains(&r.coverage), "{}: {:.1}%", r.name, 100.0 * r.coverage);
        // The sample scatter of 50 runs is known to about 10%.
        assert!((r.ratio() - 1.0).abs() <= 0.33, "{}: u/scatter {:.3}", r.name, r.ratio());
        // The noise alone covers far less: the rig dominates (issue 9 measured 57% with ±2σ of lsq).
        assert!(r.coverage_type_a < 0.6, "{}: type A alone covers {:.1}%", r.name, 100.0 * r.coverage_type_a);
    }
}
