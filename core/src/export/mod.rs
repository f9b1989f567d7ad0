//! Exporters: SVG plots, the HTML report, the certificate, the C header, compensated CSV; and what they
//! share: number formatting (`format`), escaping (`escape`) and the parameter rows (`parameters`).

pub mod c_header;
#[cfg(feature = "plots")]
pub mod certificate;
pub mod compensated_csv;
pub mod escape;
#[cfg(feature = "plots")]
pub mod figures;
pub mod format;
#[cfg(feature = "plots")]
pub mod history_site;
#[cfg(feature = "plots")]
pub mod html_report;
#[cfg(feature = "plots")]
pub mod noise_report;
pub mod parameters;
#[cfg(feature = "plots")]
pub mod svg;
#[cfg(feature = "plots")]
pub mod thermal_section;
#[cfg(feature = "plots")]
pub mod views;

/// Values the exporters' tests share: the paper's plan and Table 2 parameters.
#[cfg(test)]
#[allow(clippy::needless_range_loop)]
// Without plots only the C header's tests use a part of it.
#[cfg_attr(not(feature = "plots"), allow(dead_code))]
pub(crate) mod test_support {
    #[cfg(feature = "plots")]
    use crate::export::svg::{EnvelopeTrace, ErrorComparison, ErrorRow, PlateauMark, TimeSeries};
    use crate::formats::calibration_json::CalibrationExtras;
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

    /// An lsq fit of noisy centrifuge plateaus on `plan` (the paper's Table 2 model), with its GUM budget
    /// and the plateaus in the extras.
    pub fn budgeted_fit(plan: &Plan, seed: u64) -> (crate::solve::Solution, CalibrationExtras) {
        use crate::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_from_model};
        let noise = PlateauNoise { std: [1e-3; 3], count: 100, seed };
        let model = crate::simulate::plateaus::table2_model();
        let plateaus = noisy_plateaus_from_model(plan, &model, Physics::PerElement, &noise).unwrap();
        let options = crate::solve::SolveOptions::default();
        let solution = crate::solve::calibrate(plan, &plateaus, &options).unwrap();
        let budget = crate::uncertainty::budget(plan, &plateaus, &solution, &options).unwrap();
        (solution, CalibrationExtras { budget: Some(budget), plateaus, ..CalibrationExtras::default() })
    }

    /// Deterministic noise in [−1, 1).
    pub fn noise(state: &mut u64) -> f64 {
        *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// The whole-log noise report of `count` samples of uniform noise at `rate_hz` on ux, uy, uz (V),
    /// through the core's [`crate::noise::NoiseLog`], with the channels in g too under `calibration`.
    pub fn noise_report(
        source: &str,
        count: usize,
        rate_hz: f64,
        calibration: Option<&Calibration>,
    ) -> crate::noise::NoiseReport {
        let mut state = 5;
        let mut channel = || (0..count).map(|_| 0.5 * noise(&mut state)).collect::<Vec<f64>>();
        let block = crate::raw::SampleBlock {
            time_s: (0..count).map(|i| i as f64 / rate_hz).collect(),
            channels: [channel(), channel(), channel()],
            ..crate::raw::SampleBlock::default()
        };
        let mut log = crate::noise::NoiseLog::new(crate::noise::NoiseInterval::Whole, Some(rate_hz)).unwrap();
        log.push(&block).unwrap();
        let names = ["ux", "uy", "uz"].map(String::from);
        log.finish(source, &names, "V", calibration).unwrap()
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
            uncertainty: Some(Uncertainty {
                bias: [1.1e-5, 1.3e-5, 1.2e-5],
                matrix: [[2.1e-6, 3.0e-6, 3.1e-6], [3.2e-6, 2.2e-6, 3.0e-6], [3.3e-6, 3.1e-6, 2.3e-6]],
                second_order: Some([4.0e-8, 4.1e-8, 4.2e-8]),
            }),
            fit: FitSummary {
                residual_rms: 1.15e-4,
                chi2_dof: Some(1.04),
                condition: 412.5,
                plateaus: 48,
                ..FitSummary::default()
            },
            ..Calibration::new(Method::Lsq, model, plan, "V", "run-07.csv")
        }
    }

    pub fn residuals(plan: &Plan, plateaus: &[Plateau], calibration: &Calibration) -> Vec<PlateauResidual> {
        plateaus
            .iter()
            .enumerate()
            .map(|(index, p)| {
                let predicted = calibration.model.output_per_element(&plan.plateau_inputs(p));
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

    #[cfg(feature = "plots")]
    pub fn envelope_trace() -> EnvelopeTrace {
        let model = table2_model();
        let plan = centrifuge12();
        let mut trace = EnvelopeTrace {
            x: Vec::new(),
            min: Default::default(),
            max: Default::default(),
            x_label: "time (s)".to_string(),
            output_unit: "V".to_string(),
            marks: Vec::new(),
        };
        let mut state = 3;
        let mut t = 0.0;
        for (index, position) in plan.positions.iter().enumerate().take(4) {
            let mut previous = model.output_per_element(&plan.element_inputs(position, 0.0));
            for &set_g in &position.steps_g {
                let level = model.output_per_element(&plan.element_inputs(position, set_g));
                // Ramp from the previous level, then a steady plateau.
                for k in 0..40 {
                    let f = f64::from(k) / 40.0;
                    trace.x.push(t);
                    for c in 0..3 {
                        let v = previous[c] + (level[c] - previous[c]) * f;
                        trace.min[c].push(v - 0.01 - 0.003 * noise(&mut state).abs());
                        trace.max[c].push(v + 0.01 + 0.003 * noise(&mut state).abs());
                    }
                    t += 0.5;
                }
                let start = t;
                for _ in 0..120 {
                    trace.x.push(t);
                    for c in 0..3 {
                        trace.min[c].push(level[c] - 0.002 - 0.001 * noise(&mut state).abs());
                        trace.max[c].push(level[c] + 0.002 + 0.001 * noise(&mut state).abs());
                    }
                    t += 0.5;
                }
                trace.marks.push(PlateauMark {
                    start,
                    end: t,
                    label: format!("{} · {} g", position.label, set_g),
                    assigned: true,
                });
                previous = level;
            }
            let _ = index;
        }
        trace.marks.push(PlateauMark { start: t, end: t + 30.0, label: "?".to_string(), assigned: false });
        for _ in 0..60 {
            trace.x.push(t);
            for c in 0..3 {
                trace.min[c].push(model.bias[c] - 0.002);
                trace.max[c].push(model.bias[c] + 0.002);
            }
            t += 0.5;
        }
        trace
    }

    #[cfg(feature = "plots")]
    pub fn time_series() -> TimeSeries {
        let model = table2_model();
        let plan = centrifuge12();
        let inverse = model.inverse_matrix().unwrap();
        let mut series = TimeSeries {
            time: Vec::new(),
            raw: Default::default(),
            compensated: Default::default(),
            output_unit: "V".to_string(),
            time_label: "time (s)".to_string(),
        };
        let mut state = 11;
        let mut t = 0.0;
        for position in plan.positions.iter().take(2) {
            for &set_g in &position.steps_g {
                let u = model.output_per_element(&plan.element_inputs(position, set_g));
                for _ in 0..300 {
                    let raw = [
                        u[0] + 0.002 * noise(&mut state),
                        u[1] + 0.002 * noise(&mut state),
                        u[2] + 0.002 * noise(&mut state),
                    ];
                    let a = model.compensate_with_inverse(&inverse, raw).unwrap();
                    series.time.push(t);
                    for c in 0..3 {
                        series.raw[c].push(raw[c]);
                        series.compensated[c].push(a[c]);
                    }
                    t += 0.1;
                }
            }
        }
        series
    }

    #[cfg(feature = "plots")]
    pub fn comparison() -> ErrorComparison {
        // Zhang et al. (2022), Table 4.
        let rows = [
            (0, 27.78, 0.123, 0.021),
            (0, 18.52, 0.074, 0.002),
            (0, 9.26, 0.023, 0.014),
            (0, -10.74, 0.025, 0.005),
            (0, -21.48, 0.034, 0.004),
            (0, -32.22, 0.058, 0.005),
            (1, 30.36, 0.280, 0.009),
            (1, 20.24, 0.178, 0.037),
            (1, 10.12, 0.117, 0.046),
            (1, -9.88, 0.062, 0.019),
            (1, -19.76, 0.051, 0.001),
            (1, -29.64, 0.030, 0.008),
            (2, 30.36, 0.196, 0.001),
            (2, 20.24, 0.139, 0.011),
            (2, 10.12, 0.094, 0.015),
            (2, -9.88, 0.029, 0.001),
            (2, -19.76, 0.013, 0.003),
            (2, -29.64, 0.086, 0.035),
        ];
        ErrorComparison {
            calibrations: vec!["gravity field (Table 3)".to_string(), "centrifuge (Table 2)".to_string()],
            rows: rows
                .iter()
                .map(|&(axis, input_g, gravity, centrifuge)| ErrorRow {
                    axis,
                    input_g,
                    abs_error_g: vec![gravity, centrifuge],
                })
                .collect(),
        }
    }
}
