//! Exporters: SVG plots, the HTML report, the C header, compensated CSV.

pub mod c_header;
pub mod compensated_csv;
pub mod html_report;
pub mod svg;

/// Values the exporters' tests share: the paper's plan and Table 2 parameters.
#[cfg(test)]
pub(crate) mod test_support {
    use crate::plan::centrifuge12;
    use crate::solve::{Calibration, FitSummary, Method, PlateauResidual, Uncertainty};
    use crate::{Plan, Plateau, SensorModel};

    /// Table 2 of Zhang et al. (2022) with the paper's second-order coefficients.
    pub fn table2_model() -> SensorModel {
        SensorModel {
            bias: [2.44773, 2.50304, 2.48719],
            matrix: [
                [0.02202, -0.00032, -0.00013],
                [-0.00069, 0.04365, 0.00048],
                [-0.00127, -0.00059, 0.04367],
            ],
            second_order: Some([0.0000010, 0.0000039, 0.00000057]),
        }
    }

    /// Deterministic noise in [−1, 1).
    pub fn noise(state: &mut u64) -> f64 {
        *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// Plateaus of every step of centrifuge12 from the Table 2 model, with ~0.2 mV of noise.
    pub fn plateaus(plan: &Plan) -> Vec<Plateau> {
        let model = table2_model();
        let mut state = 7;
        let mut out = Vec::new();
        for (index, position) in plan.positions.iter().enumerate() {
            for &set_g in &position.steps_g {
                let mut mean = model.output_per_element(&plan.element_inputs(position, set_g));
                for value in &mut mean {
                    *value += 2e-4 * noise(&mut state);
                }
                let mut plateau = Plateau::new(index, set_g, mean);
                plateau.std = Some([1e-3, 1.2e-3, 0.9e-3]);
                plateau.count = Some(1000);
                out.push(plateau);
            }
        }
        out
    }

    pub fn calibration() -> Calibration {
        let plan = centrifuge12();
        let model = table2_model();
        Calibration {
            method: Method::Lsq,
            model,
            output_unit: "V".to_string(),
            gravity_m_s2: 9.797,
            uncertainty: Some(Uncertainty {
                bias: [1.1e-5, 1.3e-5, 1.2e-5],
                matrix: [[2.1e-6, 3.0e-6, 3.1e-6], [3.2e-6, 2.2e-6, 3.0e-6], [3.3e-6, 3.1e-6, 2.3e-6]],
                second_order: Some([4.0e-8, 4.1e-8, 4.2e-8]),
            }),
            fit: FitSummary { residual_rms: 1.15e-4, chi2_dof: Some(1.04), condition: 412.5, plateaus: 48 },
            plan,
            source: "run-07.csv".to_string(),
        }
    }

    pub fn residuals(plan: &Plan, plateaus: &[Plateau], calibration: &Calibration) -> Vec<PlateauResidual> {
        plateaus
            .iter()
            .enumerate()
            .map(|(index, p)| {
                let predicted = calibration
                    .model
                    .output_per_element(&plan.element_inputs(&plan.positions[p.position], p.set_g));
                let residual = [p.mean[0] - predicted[0], p.mean[1] - predicted[1], p.mean[2] - predicted[2]];
                let sigma = 1e-3 / (1000f64).sqrt();
                PlateauResidual {
                    plateau: index,
                    residual,
                    normalized: Some([residual[0] / sigma, residual[1] / sigma, residual[2] / sigma]),
                }
            })
            .collect()
    }
}
