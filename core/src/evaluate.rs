//! Evaluation in the style of the paper's Table 4: compensated input and absolute error per plateau.
//!
//! Each plateau's mean output is compensated with every calibration given, and compared with the
//! plateau's known input.
//!
//! # Per-element inputs
//!
//! On a centrifuge the three sensing elements sit at different places on the arm, so they sense
//! different specific forces (radially, from their radii, and across the radius, from the horizontal
//! part of their offsets). [`evaluate`] compensates with that geometry ([`Compensation::PerElement`]):
//! it finds the input at the active (radial) element that, with each element's difference from it
//! ([`Plan::plateau_inputs`]), reproduces all three outputs. The truth is the active element's input
//! vector. With the true model the error is then zero on every axis; a plain `K⁻¹(U − U0)` would
//! leave the cross-coupling of each off-axis channel times its element's extra input (about 0.065 g
//! at 30 g on centrifuge12 with Table 2's parameters, Zhang et al. 2022), hiding an active-axis error
//! below 1 mg.
//!
//! [`Compensation::Plain`] is what `compensate` does to a stream (one input for all three channels)
//! against the input at the active element, the paper's own reference (Table 1's 27.78 g for the x
//! element at 0.463 m; Table 4).
//!
//! # Active axis
//!
//! The axis Table 4 reports: on a centrifuge the one pointing at the spin axis, in the gravity field
//! the one pointing up or down.
//!
//! Summaries give, per calibration, the largest and the RMS absolute error per axis and over all
//! axes, and the same for the active axis of each row (overall and split by which axis is active).

use crate::solve::Calibration;
use crate::{Error, Mat3, Plan, Plateau, Result, SensorModel, Vec3};

/// How outputs are turned back into inputs for the comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compensation {
    /// Each channel read at its own element's location (see the module documentation).
    #[default]
    PerElement,
    /// One input for all three channels, as `compensate` does to a stream.
    Plain,
}

/// One plateau compared with every calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluationRow {
    /// Index into the plateau slice.
    pub plateau: usize,
    /// Index into `plan.positions`.
    pub position: usize,
    pub set_g: f64,
    /// The axis Table 4 reports: toward the spin axis on a centrifuge, the vertical one in the gravity
    /// field.
    pub active_axis: Option<usize>,
    /// True input (g): the specific force at the active element (see the module documentation).
    pub input: Vec3,
    /// Compensated acceleration (g), one per calibration.
    pub compensated: Vec<Vec3>,
    /// `|compensated − input|` (g), one per calibration.
    pub error: Vec<Vec3>,
}

impl EvaluationRow {
    /// The row's headline error for calibration `k` (g): on the active axis, as Table 4 reports it,
    /// or the largest component without one; the rule [`EvaluationSummary::headline`] summarises.
    pub fn headline(&self, k: usize) -> f64 {
        let Some(error) = self.error.get(k) else { return 0.0 };
        match self.active_axis {
            Some(axis) => error.get(axis).copied().unwrap_or(0.0),
            None => error.iter().fold(0.0, |m: f64, v| m.max(*v)),
        }
    }

    /// The axis a comparison shows for this row: the active axis, or else the one with the largest input.
    pub fn main_axis(&self) -> usize {
        self.active_axis.filter(|a| *a < 3).unwrap_or_else(|| {
            (0..3).max_by(|&a, &b| self.input[a].abs().total_cmp(&self.input[b].abs())).unwrap_or(0)
        })
    }
}

/// Error statistics of one calibration over all rows.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluationSummary {
    /// Largest absolute error per axis (g).
    pub max: Vec3,
    /// RMS absolute error per axis (g).
    pub rms: Vec3,
    /// Largest absolute error over all axes (g).
    pub max_all: f64,
    /// RMS over all axes (g).
    pub rms_all: f64,
    /// Largest absolute error on the active axis of each row (g): Table 4's figure. Zero without
    /// rows that have an active axis.
    pub max_active: f64,
    /// RMS of the active-axis errors (g); zero without rows that have an active axis.
    pub rms_active: f64,
    /// Largest active-axis error per axis, over the rows where that axis is active (g): Table 4's
    /// x, y and z blocks.
    pub max_active_by_axis: Vec3,
    /// RMS of the same (g).
    pub rms_active_by_axis: Vec3,
    /// Rows in which each axis is active.
    pub active_rows: [usize; 3],
}

impl EvaluationSummary {
    /// The one headline figure of a check, with its RMS: the active-axis errors (Table 4's) when
    /// some row has an active axis, else every component's. The certificate, the report, the page
    /// and the batch summary all show this.
    pub fn headline(&self) -> (f64, f64) {
        if self.active_rows.iter().any(|&n| n > 0) {
            (self.max_active, self.rms_active)
        } else {
            (self.max_all, self.rms_all)
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub rows: Vec<EvaluationRow>,
    /// One per calibration, in the order given.
    pub summaries: Vec<EvaluationSummary>,
}

/// The input at the active element of a plateau (Table 4's reference, see the module documentation).
pub fn reference_input(plan: &Plan, position: usize, set_g: f64) -> Option<Vec3> {
    let pos = plan.positions.get(position)?;
    let inputs = plan.element_inputs(pos, set_g);
    Some(match pos.toward_centre {
        Some(toward) => inputs[toward.axis],
        None => inputs[0],
    })
}

/// The active axis of a position: toward the spin axis, or else the one pointing up.
pub fn active_axis(plan: &Plan, position: usize) -> Option<usize> {
    let pos = plan.positions.get(position)?;
    Some(pos.toward_centre.map_or(pos.up.axis, |t| t.axis))
}

/// Iterations of the per-element compensation; a linear model needs two, a quadratic a few more.
const MAX_ITERATIONS: usize = 50;

/// The input at element `reference` given the outputs `u`, when element `i` senses that input plus
/// `offsets[i]`.
fn compensate_per_element(model: &SensorModel, inverse: &Mat3, u: Vec3, offsets: &[Vec3; 3]) -> Result<Vec3> {
    let mut a = model.compensate_with_inverse(inverse, u)?;
    if offsets.iter().all(|o| o.iter().all(|v| *v == 0.0)) {
        return Ok(a);
    }
    for _ in 0..MAX_ITERATIONS {
        let shifted = [0, 1, 2].map(|i| [a[0] + offsets[i][0], a[1] + offsets[i][1], a[2] + offsets[i][2]]);
        let per_element = model.output_per_element(&shifted);
        let shared = model.output(a);
        let corrected = [0, 1, 2].map(|i| u[i] - (per_element[i] - shared[i]));
        let next = model.compensate_with_inverse(inverse, corrected)?;
        let step = (0..3).map(|i| (next[i] - a[i]).abs()).fold(0.0, f64::max);
        let size = next.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        a = next;
        if step <= 1e-13 * size {
            return Ok(a);
        }
    }
    // A quadratic term so strong that the iteration does not settle: keep the last estimate.
    if a.iter().all(|v| v.is_finite()) {
        Ok(a)
    } else {
        Err(Error::data("the per-element compensation is not finite"))
    }
}

/// [`evaluate_with`] with [`Compensation::PerElement`].
pub fn evaluate(plan: &Plan, plateaus: &[Plateau], calibrations: &[&Calibration]) -> Result<Evaluation> {
    evaluate_with(plan, plateaus, calibrations, Compensation::PerElement)
}

pub fn evaluate_with(
    plan: &Plan,
    plateaus: &[Plateau],
    calibrations: &[&Calibration],
    compensation: Compensation,
) -> Result<Evaluation> {
    plan.validate()?;
    if calibrations.is_empty() {
        return Err(Error::invalid("calibrations", "give at least one calibration to evaluate"));
    }
    let inverses = calibrations
        .iter()
        .enumerate()
        .map(|(i, c)| {
            c.model
                .inverse_matrix()
                .map_err(|e| Error::invalid(format!("calibration {}", i + 1), e.to_string()))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut rows = Vec::with_capacity(plateaus.len());
    for (index, plateau) in plateaus.iter().enumerate() {
        let name = format!("plateau {}", index + 1);
        let (Some(_), Some(reference), Some(active)) = (
            plan.positions.get(plateau.position),
            reference_input(plan, plateau.position, plateau.set_g),
            active_axis(plan, plateau.position),
        ) else {
            return Err(Error::invalid(
                name,
                format!("names position {} but the plan has {}", plateau.position + 1, plan.positions.len()),
            ));
        };
        if !(plateau.set_g.is_finite() && plateau.set_g >= 0.0) {
            return Err(Error::invalid(name, format!("has a set point of {} g", plateau.set_g)));
        }
        let inputs = plan.plateau_inputs(plateau);
        let (input, offsets) = match compensation {
            Compensation::PerElement => {
                (reference, [0, 1, 2].map(|i| [0, 1, 2].map(|k| inputs[i][k] - reference[k])))
            }
            Compensation::Plain => (reference, [[0.0; 3]; 3]),
        };
        let mut compensated = Vec::with_capacity(calibrations.len());
        let mut error = Vec::with_capacity(calibrations.len());
        for (calibration, inverse) in calibrations.iter().zip(&inverses) {
            let a = compensate_per_element(&calibration.model, inverse, plateau.mean, &offsets)
                .map_err(|e| Error::invalid(name.clone(), e.to_string()))?;
            error.push([(a[0] - input[0]).abs(), (a[1] - input[1]).abs(), (a[2] - input[2]).abs()]);
            compensated.push(a);
        }
        rows.push(EvaluationRow {
            plateau: index,
            position: plateau.position,
            set_g: plateau.set_g,
            active_axis: Some(active),
            input,
            compensated,
            error,
        });
    }
    let summaries = (0..calibrations.len()).map(|c| summarize(&rows, c)).collect();
    Ok(Evaluation { rows, summaries })
}

/// [`evaluate`] of a calibration with a thermal model: each plateau compensated with the model at
/// its own temperature ([`ThermalModel::model_at`]), as `compensate` does each sample, so the
/// check is of the calibration a user applies. A plateau without a temperature is an error.
pub fn evaluate_thermal(
    plan: &Plan,
    plateaus: &[Plateau],
    calibration: &Calibration,
    thermal: &crate::solve::thermal::ThermalModel,
) -> Result<Evaluation> {
    let mut rows = Vec::with_capacity(plateaus.len());
    for (index, plateau) in plateaus.iter().enumerate() {
        let Some(temperature) = plateau.temperature_c else {
            return Err(Error::invalid(
                format!("plateau {}", index + 1),
                "has no temperature, which the thermal model needs",
            ));
        };
        let at = Calibration { model: thermal.model_at(temperature), ..calibration.clone() };
        let one = evaluate(plan, std::slice::from_ref(plateau), &[&at])
            .map_err(|error| error.context(format!("plateau {}", index + 1)))?;
        rows.extend(one.rows.into_iter().map(|row| EvaluationRow { plateau: index, ..row }));
    }
    let summaries = vec![summarize(&rows, 0)];
    Ok(Evaluation { rows, summaries })
}

/// The Table 4 style check of one calibration on its own plateaus: [`evaluate_thermal`] when it has
/// a thermal model, else [`evaluate`] (the record's `self_check` and the certificate).
pub fn self_check(
    plan: &Plan,
    plateaus: &[Plateau],
    calibration: &Calibration,
    thermal: Option<&crate::solve::thermal::ThermalModel>,
) -> Result<Evaluation> {
    match thermal {
        Some(thermal) => evaluate_thermal(plan, plateaus, calibration, thermal),
        None => evaluate(plan, plateaus, &[calibration]),
    }
}

fn summarize(rows: &[EvaluationRow], calibration: usize) -> EvaluationSummary {
    let mut max = [0.0f64; 3];
    let mut sum = [0.0; 3];
    let mut max_by_axis = [0.0f64; 3];
    let mut sum_by_axis = [0.0; 3];
    let mut active_rows = [0usize; 3];
    for row in rows {
        let Some(error) = row.error.get(calibration) else { continue };
        for axis in 0..3 {
            max[axis] = max[axis].max(error[axis]);
            sum[axis] += error[axis] * error[axis];
        }
        if let Some(active) = row.active_axis.filter(|a| *a < 3) {
            max_by_axis[active] = max_by_axis[active].max(error[active]);
            sum_by_axis[active] += error[active] * error[active];
            active_rows[active] += 1;
        }
    }
    let n = rows.len().max(1) as f64;
    let rms = [(sum[0] / n).sqrt(), (sum[1] / n).sqrt(), (sum[2] / n).sqrt()];
    let rms_active_by_axis = [0, 1, 2].map(|a| (sum_by_axis[a] / active_rows[a].max(1) as f64).sqrt());
    let active_total = active_rows.iter().sum::<usize>().max(1) as f64;
    EvaluationSummary {
        max,
        rms,
        max_all: max[0].max(max[1]).max(max[2]),
        rms_all: ((sum[0] + sum[1] + sum[2]) / (3.0 * n)).sqrt(),
        max_active: max_by_axis[0].max(max_by_axis[1]).max(max_by_axis[2]),
        rms_active: (sum_by_axis.iter().sum::<f64>() / active_total).sqrt(),
        max_active_by_axis: max_by_axis,
        rms_active_by_axis,
        active_rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};
    use crate::simulate::plateaus::{Physics, plateaus_from_model, table2_model, table3_model};
    use crate::solve::Method;

    fn calibration(model: crate::SensorModel) -> Calibration {
        Calibration::new(Method::Paper, model, centrifuge12(), "V", "")
    }

    #[test]
    fn own_parameters_give_no_error_and_others_do() {
        let plan = centrifuge12();
        let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PaperSimplified);
        let (own, other) = (calibration(table2_model()), calibration(table3_model()));
        let evaluation = evaluate_with(&plan, &plateaus, &[&own, &other], Compensation::Plain).unwrap();
        assert_eq!(evaluation.rows.len(), 48);
        assert_eq!(evaluation.rows[3].input, [30.0 * 0.463 / 0.5, -1.0, 0.0]);
        assert!(evaluation.summaries[0].max_all < 1e-12);
        assert!(evaluation.summaries[1].max_active > 0.05);
        assert!(evaluation.summaries[1].rms_all <= evaluation.summaries[1].max_all);
        // Every row has an active axis on a centrifuge: the headline is the active-axis figure, and a
        // row's headline is its error on that axis.
        assert_eq!(
            evaluation.summaries[1].headline(),
            (evaluation.summaries[1].max_active, evaluation.summaries[1].rms_active)
        );
        let row = &evaluation.rows[3];
        assert_eq!(row.headline(1), row.error[1][row.active_axis.unwrap()]);
        assert_eq!(row.headline(7), 0.0);
    }

    fn check_perfect(
        plan: &Plan,
        truth: crate::SensorModel,
        compensation: Compensation,
        largest: f64,
    ) -> f64 {
        let plateaus = plateaus_from_model(plan, &truth, Physics::PerElement);
        let evaluation = evaluate_with(plan, &plateaus, &[&calibration(truth)], compensation).unwrap();
        let summary = &evaluation.summaries[0];
        assert!(summary.max_all <= largest, "{compensation:?}: {summary:?}");
        summary.max_all
    }

    #[test]
    fn per_element_compensation_leaves_no_error_with_the_true_model() {
        let plan = centrifuge12();
        check_perfect(&plan, table2_model(), Compensation::PerElement, 1e-12);
        let mut quadratic = table2_model();
        quadratic.second_order = Some(crate::simulate::plateaus::second_order_paper());
        check_perfect(&plan, quadratic, Compensation::PerElement, 1e-10);
        // Plain compensation leaves the element geometry on the off-axis channels: in positions 7, 8,
        // 11 and 12 the x element, 0.037 m across the radius, senses −0.074·30 g = −2.22 g along x
        // that the active element does not.
        let plain = check_perfect(&plan, table2_model(), Compensation::Plain, 2.23);
        assert!(plain > 2.2, "{plain}");
        check_perfect(&tumble6(), table3_model(), Compensation::PerElement, 1e-12);
    }

    #[test]
    fn active_axis_summary_per_axis() {
        let plan = centrifuge12();
        let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PerElement);
        let (own, other) = (calibration(table2_model()), calibration(table3_model()));
        let evaluation = evaluate(&plan, &plateaus, &[&own, &other]).unwrap();
        let summary = &evaluation.summaries[1];
        assert_eq!(summary.active_rows, [16, 16, 16]);
        assert!(summary.max_active_by_axis.iter().all(|e| *e > 0.01), "{summary:?}");
        assert_eq!(summary.max_active, summary.max_active_by_axis.iter().fold(0.0, |m, v| v.max(m)));
        assert!(summary.rms_active <= summary.max_active && summary.rms_active > 0.0);
        assert!(evaluation.summaries[0].max_active < 1e-12);
    }

    #[test]
    fn gravity_plans_report_the_vertical_axis() {
        let plan = tumble6();
        let plateaus = plateaus_from_model(&plan, &table3_model(), Physics::PerElement);
        let (own, other) = (calibration(table3_model()), calibration(table2_model()));
        let evaluation = evaluate(&plan, &plateaus, &[&own, &other]).unwrap();
        let axes: Vec<Option<usize>> = evaluation.rows.iter().map(|r| r.active_axis).collect();
        assert_eq!(axes, [Some(0), Some(0), Some(1), Some(1), Some(2), Some(2)]);
        assert_eq!(evaluation.rows[1].input, [-1.0, 0.0, 0.0]);
        assert!(evaluation.summaries[0].max_active < 1e-12);
        assert!(evaluation.summaries[1].max_active > 1e-3, "{:?}", evaluation.summaries[1]);
        assert_eq!(evaluation.summaries[1].active_rows, [2, 2, 2]);
    }

    #[test]
    fn rejects_singular_calibrations_and_bad_positions() {
        let plan = centrifuge12();
        let singular = calibration(crate::SensorModel::linear([0.0; 3], [[0.0; 3]; 3]));
        assert!(evaluate(&plan, &[], &[&singular]).is_err());
        let mut plateau = Plateau::new(99, 0.0, [0.0; 3]);
        let good = calibration(table2_model());
        assert!(evaluate(&plan, std::slice::from_ref(&plateau), &[&good]).is_err());
        plateau.position = 0;
        assert!(evaluate(&plan, &[plateau], &[]).is_err());
    }
}
