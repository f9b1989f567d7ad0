//! Plot inputs from the core's results: detection and assignment, evaluation, sample blocks.

use super::{EnvelopeTrace, ErrorComparison, ErrorRow, PlateauMark, TimeSeries};
use crate::evaluate::Evaluation;
use crate::raw::SampleBlock;
use crate::raw::assign::Assignment;
use crate::raw::detect::DetectedPlateau;
use crate::raw::envelope::Envelope;
use crate::session::SessionResult;
use crate::solve::Calibration;
use crate::{Error, Plateau, Result, Vec3};

/// Inputs closer than this (g) are the same reference input in a comparison.
const SAME_INPUT_G: f64 = 0.005;

/// Smallest reference input (g) along an axis that the comparison shows; at-rest rows are left out
/// as in the paper's Table 4.
const MIN_INPUT_G: f64 = 0.5;

impl EnvelopeTrace {
    /// The envelope of a detection, its plateaus labelled with the plan step each was assigned to
    /// ("3 · 20 g"), or "?" when no step took it (or no assignment is given).
    ///
    /// The x axis is time when every bucket has one, else the sample index.
    pub fn from_detection(
        envelope: &Envelope,
        detected: &[DetectedPlateau],
        assignment: Option<&Assignment>,
        output_unit: &str,
    ) -> EnvelopeTrace {
        let buckets = envelope.buckets();
        let timed = !buckets.is_empty()
            && buckets.iter().all(|b| b.start_time_s.is_some_and(f64::is_finite))
            && detected.iter().all(|p| p.start_time_s.is_some() && p.end_time_s.is_some());
        let x = buckets
            .iter()
            .map(|b| if timed { b.start_time_s.unwrap_or(0.0) } else { b.start as f64 })
            .collect();
        let channel = |pick: fn(&crate::raw::envelope::Bucket) -> crate::Vec3, c: usize| -> Vec<f64> {
            buckets.iter().map(|b| pick(b)[c]).collect()
        };
        let min = [channel(|b| b.min, 0), channel(|b| b.min, 1), channel(|b| b.min, 2)];
        let max = [channel(|b| b.max, 0), channel(|b| b.max, 1), channel(|b| b.max, 2)];
        let marks = detected
            .iter()
            .enumerate()
            .map(|(index, plateau)| {
                let step = assignment.and_then(|a| {
                    a.steps.iter().find(|s| s.plateau == Some(index) || s.merged.contains(&index))
                });
                let (start, end) = if timed {
                    (plateau.start_time_s.unwrap_or(0.0), plateau.end_time_s.unwrap_or(0.0))
                } else {
                    (plateau.start as f64, plateau.end as f64)
                };
                PlateauMark {
                    start,
                    end,
                    label: step.map_or_else(
                        || "?".to_string(),
                        |s| format!("{} · {} g", s.label, crate::export::format::input(s.set_g)),
                    ),
                    assigned: step.is_some(),
                }
            })
            .collect();
        EnvelopeTrace {
            x,
            min,
            max,
            x_label: if timed { "time (s)".to_string() } else { "sample".to_string() },
            output_unit: output_unit.to_string(),
            marks,
        }
    }

    /// The envelope of a session's raw log with its plateaus marked; `None` for a labelled log,
    /// which is not scanned for plateaus.
    pub fn from_session(result: &SessionResult, output_unit: &str) -> Option<EnvelopeTrace> {
        let detection = result.detection.as_ref()?;
        Some(EnvelopeTrace::from_detection(
            &detection.envelope,
            &detection.plateaus,
            result.assignment.as_ref(),
            output_unit,
        ))
    }
}

/// The gravity directions of the plateaus (the axis that pointed up, in the sensor frame, by the
/// calibration's model) for the orientation plot; `None` unless the plan is a gravity-field one
/// (tumble6, free), where the directions are what the fit rests on.
pub fn gravity_directions(calibration: &Calibration, plateaus: &[Plateau]) -> Option<Vec<Vec3>> {
    if !matches!(calibration.plan.rig, crate::plan::Rig::GravityField { .. }) || plateaus.is_empty() {
        return None;
    }
    Some(crate::solve::free::directions(&calibration.model, plateaus))
}

impl ErrorComparison {
    /// The Table 4 view of an evaluation: for each row, the error on the axis the input is applied
    /// along (the active axis on a centrifuge, the up axis in the gravity field), one value per
    /// calibration. Rows with the same axis and input (the same step in two mountings) keep the larger
    /// error; rows at rest are left out. Inputs are sorted from the largest down, as in the paper.
    pub fn from_evaluation(evaluation: &Evaluation, names: &[String]) -> Result<ErrorComparison> {
        let count = evaluation.summaries.len();
        if names.len() != count {
            return Err(Error::invalid(
                "calibration names",
                format!("{} names for {count} evaluated calibrations", names.len()),
            ));
        }
        let mut rows: Vec<ErrorRow> = Vec::new();
        for row in &evaluation.rows {
            let axis = row.main_axis();
            let Some(&input_g) = row.input.get(axis) else { continue };
            if !(input_g.is_finite() && input_g.abs() >= MIN_INPUT_G) || row.error.len() != count {
                continue;
            }
            let errors: Vec<f64> = row.error.iter().map(|e| e[axis]).collect();
            match rows.iter_mut().find(|r| r.axis == axis && (r.input_g - input_g).abs() <= SAME_INPUT_G) {
                Some(existing) => {
                    for (kept, new) in existing.abs_error_g.iter_mut().zip(&errors) {
                        if new.abs() > kept.abs() || !kept.is_finite() {
                            *kept = *new;
                        }
                    }
                }
                None => rows.push(ErrorRow { axis, input_g, abs_error_g: errors }),
            }
        }
        rows.sort_by(|a, b| a.axis.cmp(&b.axis).then(b.input_g.total_cmp(&a.input_g)));
        Ok(ErrorComparison { calibrations: names.to_vec(), rows })
    }
}

impl TimeSeries {
    /// Samples of one block with their compensation by `calibration`; samples that cannot be
    /// compensated (not finite, or no convergence) are kept raw and left out of the lower panel.
    ///
    /// The x axis is the block's time when it has one, else the sample index.
    pub fn from_block(block: &SampleBlock, calibration: &Calibration) -> Result<TimeSeries> {
        let [x, y, z] = &block.channels;
        let n = x.len().min(y.len()).min(z.len());
        let timed = block.time_s.len() == n;
        let along = if timed {
            block.time_s.clone()
        } else {
            (0..n as u64).map(|k| (block.first_sample + k) as f64).collect()
        };
        TimeSeries::from_samples(
            along,
            timed,
            [x[..n].to_vec(), y[..n].to_vec(), z[..n].to_vec()],
            calibration,
        )
    }

    /// Samples at `x` (seconds when `timed`, else sample numbers; as many as each channel) with their
    /// compensation, as [`TimeSeries::from_block`]; for a decimated preview of a log.
    pub fn from_samples(
        x: Vec<f64>,
        timed: bool,
        raw: [Vec<f64>; 3],
        calibration: &Calibration,
    ) -> Result<TimeSeries> {
        if raw.iter().any(|c| c.len() != x.len()) {
            return Err(Error::data("the time series' channels differ in length"));
        }
        let inverse = calibration.model.inverse_matrix()?;
        let mut compensated: [Vec<f64>; 3] = Default::default();
        for ((&ux, &uy), &uz) in raw[0].iter().zip(&raw[1]).zip(&raw[2]) {
            let a =
                calibration.model.compensate_with_inverse(&inverse, [ux, uy, uz]).unwrap_or([f64::NAN; 3]);
            for (column, value) in compensated.iter_mut().zip(a) {
                column.push(value);
            }
        }
        Ok(TimeSeries {
            time: x,
            raw,
            compensated,
            output_unit: calibration.output_unit.clone(),
            time_label: if timed { "time (s)".to_string() } else { "sample".to_string() },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluate::evaluate;
    use crate::export::test_support;
    use crate::plan::centrifuge12;
    use crate::simulate::plateaus::{Physics, plateaus_from_model, table2_model, table3_model};

    #[test]
    fn evaluation_becomes_table4_rows() {
        let plan = centrifuge12();
        let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        let mut centrifuge = test_support::calibration();
        centrifuge.model = table2_model();
        let mut gravity = centrifuge.clone();
        gravity.model = table3_model();
        let evaluation = evaluate(&plan, &plateaus, &[&gravity, &centrifuge]).unwrap();
        let names = vec!["gravity".to_string(), "centrifuge".to_string()];
        let comparison = ErrorComparison::from_evaluation(&evaluation, &names).unwrap();
        let x: Vec<f64> = comparison
            .rows
            .iter()
            .filter(|r| r.axis == 0)
            .map(|r| (r.input_g * 100.0).round() / 100.0)
            .collect();
        // Zhang et al. (2022), Table 4: the x inputs.
        assert_eq!(x, [27.78, 18.52, 9.26, -10.74, -21.48, -32.22]);
        assert_eq!(comparison.rows.len(), 18);
        // The true model leaves only the per-element input differences (< 2 mg); the gravity-field
        // model leaves up to about a tenth of a g, as in Table 4.
        for row in &comparison.rows {
            assert!(row.abs_error_g[1] < 2e-3, "{row:?}");
        }
        let worst = comparison.rows.iter().map(|r| r.abs_error_g[0]).fold(0.0, f64::max);
        assert!(worst > 0.05, "{worst}");
        assert!(ErrorComparison::from_evaluation(&evaluation, &names[..1]).is_err());
    }

    #[test]
    fn detection_becomes_an_envelope_with_marks() {
        let mut envelope = Envelope::new(64);
        let values: Vec<f64> = (0..200).map(|i| if i < 100 { 1.0 } else { 2.0 }).collect();
        let time: Vec<f64> = (0..200).map(|i| f64::from(i) * 0.01).collect();
        envelope.push([&values, &values, &values], Some(&time));
        let plateau = DetectedPlateau {
            start: 10,
            end: 90,
            start_time_s: Some(0.1),
            end_time_s: Some(0.89),
            count: 80,
            spikes: 0,
            mean: [1.0; 3],
            std: [0.0; 3],
            noise: [0.0; 3],
            mean_variance: None,
        };
        let trace = EnvelopeTrace::from_detection(&envelope, &[plateau], None, "V");
        assert_eq!(trace.x_label, "time (s)");
        assert_eq!(trace.x.len(), envelope.buckets().len());
        assert_eq!(trace.marks[0], PlateauMark { start: 0.1, end: 0.89, label: "?".into(), assigned: false });
        assert!(super::super::envelope(&trace, super::super::PlotSize::default()).is_ok());
    }

    #[test]
    fn blocks_are_compensated_sample_by_sample() {
        let calibration = test_support::calibration();
        let model = &calibration.model;
        let inputs = [[0.0, 0.0, 1.0], [27.78, -1.0, 0.0]];
        let outputs: Vec<crate::Vec3> = inputs.iter().map(|&a| model.output(a)).collect();
        let block = SampleBlock {
            first_sample: 5,
            time_s: Vec::new(),
            channels: [
                vec![outputs[0][0], outputs[1][0], f64::NAN],
                vec![outputs[0][1], outputs[1][1], 1.0],
                vec![outputs[0][2], outputs[1][2], 1.0],
            ],
            labels: Vec::new(),
            omega_rad_s: vec![],
            temperature_c: vec![],
        };
        let series = TimeSeries::from_block(&block, &calibration).unwrap();
        assert_eq!(series.time, [5.0, 6.0, 7.0]);
        assert_eq!(series.time_label, "sample");
        for (k, input) in inputs.iter().enumerate() {
            for (column, want) in series.compensated.iter().zip(input) {
                assert!((column[k] - want).abs() < 1e-12);
            }
        }
        assert!(series.compensated[0][2].is_nan());
        assert!(
            !super::super::raw_vs_compensated(&series, super::super::PlotSize::default())
                .unwrap()
                .contains("NaN")
        );
    }
}
