//! Plateau tables made straight from a sensor model, without a raw log.
//!
//! The solver checks and the Monte Carlo studies need plateau tables whose truth is known exactly.
//! [`plateaus_from_model`] gives one noise-free plateau per step of every position;
//! [`noisy_plateaus_from_model`] adds the scatter that averaging `count` samples of white noise
//! leaves in the mean, and fills the sample standard deviation as a plateau detector would.
//!
//! The paper's parameter sets are here as models: [`table2_model`] (centrifuge calibration),
//! [`table3_model`] (gravity-field calibration) and [`second_order_paper`].

use crate::{Error, Plan, Plateau, Result, SensorModel, Vec3};
use rand::SeedableRng;
use rand_distr::{ChiSquared, Distribution, Normal};
use rand_pcg::Pcg64;

/// How the specific force reaches the three sensing elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Physics {
    /// Every element reads the specific force at its own location ([`Plan::element_inputs`]).
    PerElement,
    /// The paper's simplification: all three channels read the input of the active element, the one
    /// whose axis points at the spin axis. In the gravity field this is the same as `PerElement`.
    PaperSimplified,
}

/// Zhang et al. 2022, Table 2: parameters found on the centrifuge (V, V/g).
///
/// The paper names `k_ij` the effect of input axis `i` on output axis `j`, so row x of the matrix is
/// `[k_xx, k_yx, k_zx]`.
pub fn table2_model() -> SensorModel {
    SensorModel::linear(
        [2.44773, 2.50304, 2.48719],
        [[0.02202, -0.00032, -0.00013], [-0.00069, 0.04365, 0.00048], [-0.00127, -0.00059, 0.04367]],
    )
}

/// Zhang et al. 2022, Table 3: parameters found by the gravity-field tumble (V, V/g).
pub fn table3_model() -> SensorModel {
    SensorModel::linear(
        [2.44741, 2.49829, 2.48423],
        [[0.02195, -0.00029, -0.00056], [-0.00061, 0.04349, 0.00074], [-0.00040, -0.00075, 0.04347]],
    )
}

/// Zhang et al. 2022, section 3: the own-axis second-order coefficients measured on the centrifuge,
/// 0.0000010, 0.0000039 and 0.00000057 for x, y and z. The text prints the unit as V/g; as
/// coefficients of `a²` they are V/g².
pub fn second_order_paper() -> Vec3 {
    [0.0000010, 0.0000039, 0.00000057]
}

/// Inputs (g) of the three elements in `position` at `set_g` under `physics`.
pub fn plateau_inputs(plan: &Plan, position: usize, set_g: f64, physics: Physics) -> Option<[Vec3; 3]> {
    let pos = plan.positions.get(position)?;
    let inputs = plan.element_inputs(pos, set_g);
    Some(match (physics, pos.toward_centre) {
        (Physics::PaperSimplified, Some(toward)) => {
            let active = inputs[toward.axis];
            [active, active, active]
        }
        _ => inputs,
    })
}

/// One noise-free plateau per step of every position, in plan order.
pub fn plateaus_from_model(plan: &Plan, model: &SensorModel, physics: Physics) -> Vec<Plateau> {
    let mut plateaus = Vec::with_capacity(plan.step_count());
    for (index, position) in plan.positions.iter().enumerate() {
        for &set_g in &position.steps_g {
            let Some(inputs) = plateau_inputs(plan, index, set_g, physics) else {
                continue;
            };
            plateaus.push(Plateau::new(index, set_g, model.output_per_element(&inputs)));
        }
    }
    plateaus
}

/// The noise of a simulated plateau table.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateauNoise {
    /// Standard deviation of one sample per channel (output unit).
    pub std: Vec3,
    /// Samples averaged per plateau (≥ 2).
    pub count: u64,
    /// Seed of the generator (PCG64); the same seed gives the same table.
    pub seed: u64,
}

/// As [`plateaus_from_model`], with the mean of `count` samples of white noise on every channel.
///
/// The mean gets a normal error of standard deviation `std/√count`; the reported standard deviation
/// is drawn as the sample standard deviation of `count` normal samples (`σ·√(χ²ₙ₋₁/(n−1))`), so a
/// solver that weights by it sees what it would see on real averages.
pub fn noisy_plateaus_from_model(
    plan: &Plan,
    model: &SensorModel,
    physics: Physics,
    noise: &PlateauNoise,
) -> Result<Vec<Plateau>> {
    if noise.count < 2 {
        return Err(Error::invalid("count", format!("needs at least 2 samples, got {}", noise.count)));
    }
    for (axis, std) in noise.std.iter().enumerate() {
        if !(std.is_finite() && *std >= 0.0) {
            return Err(Error::invalid(
                format!("noise std {}", crate::AXIS_NAMES[axis]),
                format!("must be a finite number ≥ 0, got {std}"),
            ));
        }
    }
    let count = noise.count as f64;
    let chi2 = ChiSquared::new(count - 1.0).map_err(|e| Error::invalid("count", e.to_string()))?;
    let unit = Normal::new(0.0, 1.0).map_err(|e| Error::invalid("noise", e.to_string()))?;
    let mut rng = Pcg64::seed_from_u64(noise.seed);
    let mut plateaus = plateaus_from_model(plan, model, physics);
    for plateau in &mut plateaus {
        let mut std = [0.0; 3];
        for ((mean, s), sigma) in plateau.mean.iter_mut().zip(std.iter_mut()).zip(noise.std) {
            *mean += sigma / count.sqrt() * unit.sample(&mut rng);
            *s = sigma * (chi2.sample(&mut rng) / (count - 1.0)).sqrt();
        }
        plateau.std = Some(std);
        plateau.count = Some(noise.count);
    }
    Ok(plateaus)
}

/// As [`noisy_plateaus_from_model`] at each of `temperatures` (°C) in turn, with the sensor's model at
/// that temperature (`model_at`) and every plateau carrying it; the seed advances by one per
/// temperature.
pub fn noisy_plateaus_at_temperatures(
    plan: &Plan,
    model_at: impl Fn(f64) -> SensorModel,
    temperatures: &[f64],
    physics: Physics,
    noise: &PlateauNoise,
) -> Result<Vec<Plateau>> {
    let mut plateaus = Vec::new();
    for (index, &t) in temperatures.iter().enumerate() {
        crate::limits::check_temperature("temperature", t)?;
        let noise = PlateauNoise { seed: noise.seed.wrapping_add(index as u64), ..noise.clone() };
        for mut plateau in noisy_plateaus_from_model(plan, &model_at(t), physics, &noise)? {
            plateau.temperature_c = Some(t);
            plateaus.push(plateau);
        }
    }
    Ok(plateaus)
}

/// A calibration the paper published, by name: "table2" is the centrifuge result of Zhang et al.
/// (2022), Table 2, on centrifuge12; "table3" their gravity-field calibration, Table 3, on the
/// six-position plan at the same site (g = 9.797 m/s²). No fit stands behind them: no residuals,
/// no uncertainty.
pub fn paper_calibration(name: &str) -> Result<crate::solve::Calibration> {
    use crate::solve::{Calibration, FitSummary, Method};
    let (model, plan, method, source) = match name {
        "table2" => {
            (table2_model(), crate::plan::centrifuge12(), Method::Paper, "Zhang et al. 2022, Table 2")
        }
        "table3" => {
            let mut plan = crate::plan::tumble6();
            plan.rig.set_gravity_m_s2(9.797);
            (table3_model(), plan, Method::Ferraris, "Zhang et al. 2022, Table 3 (gravity field)")
        }
        _ => {
            return Err(crate::Error::invalid(
                "model",
                format!("no published calibration {name:?}; use table2 or table3"),
            ));
        }
    };
    let fit =
        FitSummary { condition: crate::model::condition_number(&model.matrix), ..FitSummary::default() };
    Ok(Calibration {
        method,
        fit,
        model,
        output_unit: "V".to_string(),
        gravity_m_s2: plan.rig.gravity_m_s2(),
        uncertainty: None,
        plan,
        source: source.to_string(),
        warnings: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};

    #[test]
    fn one_plateau_per_step() {
        let plan = centrifuge12();
        let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        assert_eq!(plateaus.len(), 48);
        assert_eq!(plateaus[3].position, 0);
        assert_eq!(plateaus[3].set_g, 30.0);
        assert_eq!(plateaus_from_model(&tumble6(), &table2_model(), Physics::PerElement).len(), 6);
    }

    #[test]
    fn simplified_physics_uses_the_active_element() {
        let plan = centrifuge12();
        // Position 1 at 30 g: the x element sits at 0.463 m (Table 1: 27.78 g), the y element at 0.5 m.
        let per_element = plateau_inputs(&plan, 0, 30.0, Physics::PerElement).unwrap();
        let simplified = plateau_inputs(&plan, 0, 30.0, Physics::PaperSimplified).unwrap();
        assert!((per_element[0][0] - 27.78).abs() < 1e-12);
        assert!((per_element[1][0] - 30.0).abs() < 1e-12);
        assert_eq!(simplified[1], per_element[0]);
        assert_eq!(simplified[2], per_element[0]);
    }

    #[test]
    fn noise_is_seeded_and_sized() {
        let plan = centrifuge12();
        let noise = PlateauNoise { std: [1e-3, 2e-3, 0.0], count: 400, seed: 7 };
        let a = noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        let b = noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        assert_eq!(a, b);
        let clean = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        let mut sum = [0.0; 3];
        for (noisy, clean) in a.iter().zip(&clean) {
            for (axis, total) in sum.iter_mut().enumerate() {
                *total += (noisy.mean[axis] - clean.mean[axis]).powi(2);
            }
            assert_eq!(noisy.count, Some(400));
            assert!((noisy.std.unwrap()[1] / 2e-3 - 1.0).abs() < 0.25);
        }
        let rms_y = (sum[1] / 48.0).sqrt();
        assert!(rms_y > 0.5e-4 && rms_y < 1.5e-4, "rms {rms_y}");
        assert_eq!(sum[2], 0.0);
        let bad = PlateauNoise { std: [f64::NAN, 0.0, 0.0], count: 10, seed: 1 };
        assert!(noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &bad).is_err());
        let few = PlateauNoise { std: [1.0; 3], count: 1, seed: 1 };
        assert!(noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &few).is_err());
    }
}
