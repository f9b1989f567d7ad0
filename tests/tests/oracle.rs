//! The kinematic oracle (`accelcal_tests::oracle`) against analytic values and against the core's
//! per-element inputs, and the core's plateau tables against the oracle's.

// Loops over the three channels and axes read best with an index.
#![allow(clippy::needless_range_loop)]

use accelcal::plan::{Centrifuge, Plan, Position, Rig, SignedAxis, centrifuge12, tumble6};
use accelcal::simulate::plateaus::{Physics, plateaus_from_model, table2_model};
use accelcal_tests::oracle::{self, Axis, Motion, RigErrors, Sensor, from_plan};
use accelcal_tests::rig_sim::{paper_rig, paper_steps, plateau_table, table2_sensor};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

const TOLERANCE_G: f64 = 1e-12;

fn max_difference(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            worst = worst.max((a[i][j] - b[i][j]).abs());
        }
    }
    worst
}

/// The oracle and `Plan::element_inputs` at every step of every position of `plan`; the largest
/// difference (g).
fn compare_plan(plan: &Plan, extra_set_points: &[f64]) -> f64 {
    let (rig, steps) = from_plan(plan);
    let mut worst: f64 = 0.0;
    for (position, step) in plan.positions.iter().zip(&steps) {
        let set_points = step.steps_g.iter().chain(extra_set_points);
        for &set_g in set_points {
            let set_g = if matches!(plan.rig, Rig::GravityField { .. }) { 0.0 } else { set_g };
            let core = plan.element_inputs(position, set_g);
            let ours = rig.plateau_forces(&step.position, set_g);
            let difference = max_difference(&core, &ours);
            assert!(
                difference <= TOLERANCE_G,
                "{} position {} at {set_g} g: core {core:?}, oracle {ours:?}",
                plan.name,
                position.label
            );
            worst = worst.max(difference);
        }
    }
    worst
}

#[test]
fn agrees_with_the_core_on_the_presets() {
    let worst = compare_plan(&centrifuge12(), &[5.0, 50.0]);
    println!("centrifuge12: oracle vs Plan::element_inputs, largest difference {worst:.1e} g");
    let worst = compare_plan(&tumble6(), &[]);
    println!("tumble6: largest difference {worst:.1e} g");
}

#[test]
fn the_paper_preset_is_the_core_preset() {
    let (rig, steps) = from_plan(&centrifuge12());
    assert_eq!(paper_rig(), rig, "Table 1's geometry");
    assert_eq!(paper_steps(), steps, "the twelve positions of the paper's Fig. 2");
}

fn random_axis_pair(rng: &mut Pcg64) -> (SignedAxis, SignedAxis) {
    let toward = rng.random_range(0..3usize);
    let up = (toward + rng.random_range(1..3usize)) % 3;
    (SignedAxis::new(toward, rng.random_range(0..2) == 1), SignedAxis::new(up, rng.random_range(0..2) == 1))
}

#[test]
fn agrees_with_the_core_on_random_plans() {
    let mut rng = Pcg64::seed_from_u64(20_261_215);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let radius_m = rng.random_range(0.2..3.0);
        let reach = 0.2 * radius_m;
        let mut elements = [[0.0; 3]; 3];
        for element in &mut elements {
            for value in element.iter_mut() {
                *value = rng.random_range(-reach..reach);
            }
        }
        let positions = (0..rng.random_range(1..8))
            .map(|i| {
                let (toward, up) = random_axis_pair(&mut rng);
                let steps_g = (0..rng.random_range(1..5)).map(|_| rng.random_range(0.0..60.0)).collect();
                Position { label: format!("p{i}"), toward_centre: Some(toward), up, steps_g }
            })
            .collect();
        let plan = Plan {
            name: "random".to_string(),
            description: String::new(),
            rig: Rig::Centrifuge(Centrifuge {
                radius_m,
                gravity_m_s2: rng.random_range(9.7..9.9),
                element_positions_m: elements,
            }),
            positions,
            rig_uncertainty: None,
        };
        plan.validate().unwrap();
        worst = worst.max(compare_plan(&plan, &[]));
        // At a measured rate too, through Plan::plateau_inputs.
        let (rig, steps) = from_plan(&plan);
        for (index, step) in steps.iter().enumerate() {
            let omega = rng.random_range(0.0..40.0);
            let plateau = accelcal::Plateau {
                omega_rad_s: Some(omega),
                ..accelcal::Plateau::new(index, 1.0, [0.0; 3])
            };
            let core = plan.plateau_inputs(&plateau);
            let ours = rig.forces(&step.position, Motion::steady(omega));
            let difference = max_difference(&core, &ours);
            assert!(
                difference <= TOLERANCE_G * omega.max(1.0).powi(2),
                "at {omega} rad/s: {core:?} vs {ours:?}"
            );
            worst = worst.max(difference / omega.max(1.0).powi(2));
        }
    }
    println!("200 random plans: largest difference {worst:.1e} g (per (rad/s)² above 1)");
}

#[test]
fn analytic_values() {
    let rig = paper_rig();
    let steps = paper_steps();
    let omega = rig.set_omega(30.0);
    // An element on the spin axis senses only gravity, whatever the rate: +Y points down in
    // position 1, so the y axis reads −1 g.
    let mut on_axis = rig.clone();
    on_axis.elements_m = [[rig.radius_m, 0.0, 0.0], [rig.radius_m, 0.0, 0.0], [rig.radius_m, 0.0, 0.0]];
    // Position 1 has +X toward the centre: +0.5 m along X reaches the axis.
    let forces = on_axis.forces(&steps[0].position, Motion::steady(omega));
    for f in forces {
        assert!((f[0]).abs() < 1e-12 && (f[1] + 1.0).abs() < 1e-12 && f[2].abs() < 1e-12, "{f:?}");
    }
    // Radial value: ω²r/g at the element's radius (Table 1: 27.78 g at 0.463 m).
    let forces = rig.forces(&steps[0].position, Motion::steady(omega));
    let want = omega * omega * 0.463 / rig.gravity_m_s2;
    assert!((forces[0][0] - want).abs() < 1e-12, "{} vs {want}", forces[0][0]);
    assert!((forces[0][0] - 27.78).abs() < 0.005);
    // At rest every element senses 1 g along the up axis, −Y in position 1.
    let rest = rig.forces(&steps[0].position, Motion::steady(0.0));
    assert_eq!(rest[1], [0.0, -1.0, 0.0]);
    // The arm angle changes nothing in the sensor frame.
    for theta in [0.3, 2.0, -1.0] {
        let turned = rig.forces(&steps[6].position, Motion { theta, omega, alpha: 0.0 });
        let straight = rig.forces(&steps[6].position, Motion::steady(omega));
        assert!(max_difference(&turned, &straight) < 1e-12);
    }
    // The tangential term: α·r along the direction of motion, |f_t| = α·r/g, orthogonal to the
    // radial and vertical axes. Position 7: +Y in, +Z down, so X is tangential.
    let alpha = 5.0;
    let at_rest = rig.forces(&steps[6].position, Motion { theta: 0.0, omega: 0.0, alpha });
    let r_y = rig.radius_m - (-0.006);
    assert!((at_rest[1][0].abs() - alpha * r_y / rig.gravity_m_s2).abs() < 1e-12, "{:?}", at_rest[1]);
    assert!(at_rest[1][1].abs() < 1e-12 && (at_rest[1][2] + 1.0).abs() < 1e-12);
}

#[test]
fn rig_errors_enter_as_their_definitions_say() {
    let nominal = paper_rig();
    let steps = paper_steps();
    let mut rig = nominal.clone();
    rig.errors = RigErrors { radius_m: 2e-3, rate_scale: 1e-3, gravity_m_s2: 0.02, ..RigErrors::default() };
    // Position 1 at 30 g: the x element at R0 + δR − 0.037 m, turning at (1 + ε)·ω_set; the up axis
    // (−Y) reads the true gravity in the plan's g.
    let omega = nominal.set_omega(30.0) * (1.0 + 1e-3);
    let f = rig.plateau_forces(&steps[0].position, 30.0);
    let radial = omega * omega * (0.5 + 2e-3 - 0.037) / 9.797;
    assert!((f[0][0] - radial).abs() < 1e-12, "{} vs {radial}", f[0][0]);
    assert!((f[0][1] + (9.797 + 0.02) / 9.797).abs() < 1e-12, "{}", f[0][1]);
    // An element offset error moves the element: 1 mm further out along +X (toward the centre).
    rig.errors =
        RigErrors { element_offsets_m: [[1e-3, 0.0, 0.0], [0.0; 3], [0.0; 3]], ..RigErrors::default() };
    let f = rig.plateau_forces(&steps[0].position, 30.0);
    let omega = nominal.set_omega(30.0);
    assert!((f[0][0] - omega * omega * (0.5 - 0.038) / 9.797).abs() < 1e-12);
}

#[test]
fn the_chain_derivative_matches_finite_differences() {
    let mut rig = paper_rig();
    rig.errors = RigErrors {
        radius_m: 1e-3,
        rate_scale: 2e-4,
        gravity_m_s2: 0.01,
        element_offsets_m: [[1e-3, 0.0, 2e-3], [0.0; 3], [-1e-3, 1e-3, 0.0]],
    };
    let mut steps = paper_steps();
    steps[3].position.misalignment_rad = [0.01, -0.02, 0.005];
    let omega = 12.0;
    let h = 1e-4;
    for step in &steps {
        for element in 0..3 {
            let theta = 0.7;
            let r = |t: f64| rig.element_world_position(&step.position, element, theta + omega * t);
            let (a, b, c) = (r(-h), r(0.0), r(h));
            let numeric = [0, 1, 2].map(|k| (a[k] - 2.0 * b[k] + c[k]) / (h * h));
            let analytic =
                rig.element_world_acceleration(&step.position, element, Motion { theta, omega, alpha: 0.0 });
            for k in 0..3 {
                assert!(
                    (numeric[k] - analytic[k]).abs() < 1e-4 * omega * omega,
                    "{numeric:?} vs {analytic:?}"
                );
            }
            // For constant ω it is ω × (ω × r).
            let w = [0.0, 0.0, omega];
            let centripetal = oracle::cross(w, oracle::cross(w, b));
            for k in 0..3 {
                assert!((centripetal[k] - analytic[k]).abs() < 1e-10, "{centripetal:?} vs {analytic:?}");
            }
        }
    }
}

#[test]
fn misalignment_and_attitudes_move_gravity_as_a_rotation() {
    let rig = paper_rig();
    let mut position = oracle::Position::arm(Axis::new(0, true), Axis::new(2, true));
    position.misalignment_rad = [0.0, 0.01, 0.0];
    let f = rig.forces(&position, Motion::steady(0.0))[0];
    // Tilted by 0.01 rad about sensor y: gravity (+Z up) leans into −X... or +X, by sin(0.01).
    assert!((f[0].abs() - 0.01f64.sin()).abs() < 1e-12 && (f[2] - 0.01f64.cos()).abs() < 1e-12, "{f:?}");
    // Any attitude: 1 g in magnitude, along the sensor's view of world up.
    let mut rng = Pcg64::seed_from_u64(3);
    for _ in 0..50 {
        let axis = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        let rotation = oracle::axis_angle(axis, rng.random_range(0.0..6.0));
        let f = rig.forces(&oracle::Position::attitude(rotation), Motion::steady(0.0))[2];
        let up = oracle::apply3(oracle::transpose3(rotation), [0.0, 0.0, 1.0]);
        assert!(max_difference(&[f, [0.0; 3], [0.0; 3]], &[up, [0.0; 3], [0.0; 3]]) < 1e-12);
        let (back_axis, back_angle) = oracle::to_axis_angle(rotation);
        let again = oracle::axis_angle(back_axis, back_angle);
        assert!(max_difference(&again, &rotation) < 1e-9);
    }
}

#[test]
fn the_core_plateau_tables_agree_with_the_oracle() {
    // The core's noise-free tables (accelcal::simulate::plateaus) may feed tests once they agree.
    let plan = centrifuge12();
    let (rig, steps) = from_plan(&plan);
    let sensor = table2_sensor(true);
    let ours = plateau_table(&rig, &steps, &sensor);
    let core = plateaus_from_model(&plan, &sensor.to_model(true), Physics::PerElement);
    assert_eq!(ours.len(), core.len());
    let mut worst: f64 = 0.0;
    for (a, b) in ours.iter().zip(&core) {
        assert_eq!((a.position, a.set_g), (b.position, b.set_g));
        for c in 0..3 {
            worst = worst.max((a.mean[c] - b.mean[c]).abs());
        }
    }
    println!("core plateau table vs oracle: largest difference {worst:.1e} V");
    assert!(worst < 1e-12);
    // Table 2 as the tests read it is the core's Table 2.
    assert_eq!(Sensor::from_model(&table2_model()), table2_sensor(false));
}

#[test]
fn the_core_simulators_holds_agree_with_the_oracle() {
    // The core's raw-log simulator (accelcal::simulate), noise-free, against the oracle's outputs:
    // every sample of every steady hold, so tests that use it (detect.rs) rest on the oracle.
    use accelcal::simulate::{Simulation, SimulationConfig};
    for plan in [centrifuge12(), tumble6()] {
        let (rig, steps) = from_plan(&plan);
        let sensor = table2_sensor(true);
        let config = SimulationConfig {
            model: sensor.to_model(true),
            noise_std: [0.0; 3],
            rate_hz: 50.0,
            ..SimulationConfig::default()
        };
        let mut simulation = Simulation::new(&plan, &config).unwrap();
        let truth = simulation.truth();
        let mut worst: f64 = 0.0;
        let mut checked = 0;
        let mut segment = 0;
        while let Some(block) = simulation.next_block(4096) {
            for i in 0..block.len() {
                let sample = block.first_sample + i as u64;
                while segment < truth.segments.len() && truth.segments[segment].end <= sample {
                    segment += 1;
                }
                let Some(hold) = truth.segments.get(segment) else { break };
                if sample < hold.start {
                    continue;
                }
                let want = sensor.output(&rig.plateau_forces(&steps[hold.position].position, hold.set_g));
                for c in 0..3 {
                    worst = worst.max((block.channels[c][i] - want[c]).abs());
                }
                checked += 1;
            }
        }
        println!(
            "core simulator vs oracle on {}: {checked} hold samples, largest difference {worst:.1e} V",
            plan.name
        );
        assert!(checked > 0);
        assert!(worst < 1e-12, "{}: {worst:e} V", plan.name);
    }
}
