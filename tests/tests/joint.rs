//! Joint fits of a centrifuge run and a six-position tumble, on plateau tables from the independent
//! generator (`rig_sim`, on the kinematic oracle), not the core's simulator.
//!
//! IEEE 836 takes bias and scale factor from static multi-position tests and the higher-order terms
//! from the centrifuge; the joint fit lets the static positions add to the bias what the centrifuge's
//! rest steps alone give.

use accelcal::plan::{self, Rig, centrifuge12, tumble6};
use accelcal::solve::joint::{Source, merge, sigma_table, sigmas, solve};
use accelcal::solve::{Method, ModelChoice, ModelKind, SolveOptions, calibrate};
use accelcal::{Plan, Plateau};
use accelcal_tests::oracle::from_plan;
use accelcal_tests::rig_sim::{PlateauNoise, noisy_plateau_table, paper_rig, paper_steps, table2_sensor};

/// The paper's sample noise at 250 Hz (2 mV) over 6 s holds.
fn noise(seed: u64) -> PlateauNoise {
    PlateauNoise { std: [2e-3; 3], count: 1500, seed }
}

fn centrifuge_plateaus(second_order: bool, seed: u64) -> Vec<Plateau> {
    noisy_plateau_table(&paper_rig(), &paper_steps(), &table2_sensor(second_order), &noise(seed))
}

/// tumble6's positions as the oracle reads them, at rest on the paper's rig (its rates are zero, so
/// the specific force is the up axis in g whatever the radius).
fn tumble_plateaus(second_order: bool, seed: u64) -> Vec<Plateau> {
    let (_, steps) = from_plan(&tumble6());
    noisy_plateau_table(&paper_rig(), &steps, &table2_sensor(second_order), &noise(seed))
}

/// tumble6 at the paper's gravity, so that the joint fit has one g.
fn tumble_plan() -> Plan {
    let mut plan = tumble6();
    plan.rig.set_gravity_m_s2(centrifuge12().rig.gravity_m_s2());
    plan
}

fn sources(second_order: bool, seed: u64) -> Vec<Source> {
    vec![
        Source {
            name: "run.csv".into(),
            plan: centrifuge12(),
            plateaus: centrifuge_plateaus(second_order, seed),
        },
        Source {
            name: "tumble.csv".into(),
            plan: tumble_plan(),
            plateaus: tumble_plateaus(second_order, seed + 1000),
        },
    ]
}

fn options(model: ModelKind) -> SolveOptions {
    SolveOptions { model: ModelChoice::Fixed(model), ..SolveOptions::default() }
}

/// The must-show: adding the six static positions shrinks every bias uncertainty, and the joint fit
/// still finds the true sensor (within 4σ). With the same noise and samples per plateau each plateau
/// informs the bias about equally, so σ shrinks by about √(48/54) = 0.943 (measured: 0.942 linear,
/// 0.932 quadratic). Ignoring the tumble data (ratio 1) fails the bound of 0.95.
#[test]
fn joint_fit_gives_smaller_bias_uncertainties_than_the_centrifuge_alone() {
    for (second_order, model) in [(false, ModelKind::Linear), (true, ModelKind::Quadratic)] {
        let sources = sources(second_order, 17);
        let joint = solve(&sources, &options(model)).unwrap();
        let alone = calibrate(&centrifuge12(), &sources[0].plateaus, &options(model)).unwrap();
        let joint_sigma = joint.solution.calibration.uncertainty.as_ref().unwrap().bias;
        let alone_sigma = alone.calibration.uncertainty.as_ref().unwrap().bias;
        let ratio: Vec<f64> = (0..3).map(|c| joint_sigma[c] / alone_sigma[c]).collect();
        println!(
            "{model:?}: bias σ joint {joint_sigma:?} V, centrifuge alone {alone_sigma:?} V, ratio {ratio:.3?}"
        );
        println!("{}", sigma_table(&joint));
        assert!(ratio.iter().all(|r| *r < 0.95), "{ratio:?}");
        // The table's "alone" column for the centrifuge is that same fit.
        let from_table = joint.sources[0].alone.as_ref().unwrap();
        assert_eq!(sigmas(from_table), sigmas(&alone));
        // Scale factors and cross terms gain little from six 1 g points next to 30 g steps.
        let truth = table2_sensor(second_order);
        let fitted = &joint.solution.calibration.model;
        let sigma = joint.solution.calibration.uncertainty.as_ref().unwrap();
        for c in 0..3 {
            assert!((fitted.bias[c] - truth.bias[c]).abs() < 4.0 * sigma.bias[c], "bias {c}");
            for j in 0..3 {
                assert!(
                    (fitted.matrix[c][j] - truth.k[c][j]).abs() < 4.0 * sigma.matrix[c][j],
                    "K[{c}][{j}]"
                );
            }
        }
        assert_eq!(joint.solution.calibration.fit.plateaus, 54);
        assert_eq!(joint.solution.calibration.fit.adequate, Some(true));
    }
}

/// A joint fit of one source is lsq on that source: the same model and covariance, bit for bit.
#[test]
fn one_source_is_plain_lsq() {
    let plateaus = centrifuge_plateaus(true, 3);
    let source = Source { name: "run.csv".into(), plan: centrifuge12(), plateaus: plateaus.clone() };
    let joint = solve(&[source], &options(ModelKind::Quadratic)).unwrap();
    let alone = calibrate(&centrifuge12(), &plateaus, &options(ModelKind::Quadratic)).unwrap();
    assert_eq!(joint.solution.calibration.model, alone.calibration.model);
    assert_eq!(joint.solution.covariance, alone.covariance);
}

/// Static positions merged into the centrifuge rig keep their inputs exactly (ê_up in g).
#[test]
fn merged_plan_keeps_each_source_inputs() {
    let sources = sources(false, 5);
    let (plan, plateaus, warnings) = merge(&sources).unwrap();
    assert!(matches!(plan.rig, Rig::Centrifuge(_)));
    assert!(warnings.is_empty(), "{warnings:?}");
    let originals: Vec<(&Plan, &Plateau)> =
        sources.iter().flat_map(|s| s.plateaus.iter().map(move |p| (&s.plan, p))).collect();
    assert_eq!(originals.len(), plateaus.len());
    for ((source_plan, original), merged) in originals.iter().zip(&plateaus) {
        assert_eq!(source_plan.plateau_inputs(original), plan.plateau_inputs(merged));
    }
    assert_eq!(plan.positions[12].label, "2.x_p");
    // Another gravity is noted, not refused.
    let mut other = sources.clone();
    other[1].plan = tumble6();
    let (_, _, warnings) = merge(&other).unwrap();
    assert!(warnings.len() == 1 && warnings[0].contains("9.80665"), "{warnings:?}");
}

#[test]
fn joint_fits_refuse_what_they_cannot_do() {
    let sources = sources(false, 7);
    // A free session has no inputs to join.
    let mut with_free = sources.clone();
    with_free[1].plan = plan::free();
    let message = solve(&with_free, &options(ModelKind::Linear)).unwrap_err().to_string();
    assert!(message.contains("free") && message.contains("tumble.csv"), "{message}");
    // Two centrifuge rigs.
    let mut other_rig = sources.clone();
    let mut plan = centrifuge12();
    if let Rig::Centrifuge(c) = &mut plan.rig {
        c.radius_m = 0.7;
    }
    other_rig[1] = Source { name: "other.csv".into(), plan, plateaus: centrifuge_plateaus(false, 8) };
    let message = solve(&other_rig, &options(ModelKind::Linear)).unwrap_err().to_string();
    assert!(message.contains("different centrifuge rigs"), "{message}");
    // Only lsq fits several plans.
    let paper = SolveOptions { method: Method::Paper, ..options(ModelKind::Linear) };
    assert!(solve(&sources, &paper).unwrap_err().to_string().contains("lsq"));
    // A plateau naming a position its plan lacks.
    let mut bad = sources.clone();
    bad[1].plateaus[0].position = 9;
    assert!(solve(&bad, &options(ModelKind::Linear)).is_err());
    assert!(solve(&[], &options(ModelKind::Linear)).is_err());
}

/// A file of another sensor (its y bias 0.5 mV off, about ten standard deviations of a plateau mean)
/// is named as disagreeing with the joint model; matching files are not.
#[test]
fn a_file_that_does_not_belong_is_named() {
    let sources = sources(false, 21);
    let joint = solve(&sources, &options(ModelKind::Linear)).unwrap();
    assert!(
        !joint.solution.warnings.iter().any(|w| w.contains("disagrees")),
        "{:?}",
        joint.solution.warnings
    );
    let mut shifted = sources.clone();
    for plateau in &mut shifted[1].plateaus {
        plateau.mean[1] += 5e-4;
    }
    let joint = solve(&shifted, &options(ModelKind::Linear)).unwrap();
    let warning = joint.solution.warnings.iter().find(|w| w.contains("disagrees")).unwrap();
    assert!(warning.starts_with("tumble.csv"), "{warning}");
    let chi2 = joint.sources[1].chi2_per_equation.unwrap();
    assert!(chi2 > 10.0, "{chi2}");
}
