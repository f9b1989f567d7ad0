//! Evaluation in the style of the paper's Table 4: compensated input and absolute error per plateau.
//!
//! Each plateau's mean output is compensated with every calibration given, and compared with the
//! plateau's known input. The reference input is the one the paper uses: the specific force at the
//! active (radial) element, e.g. (27.78, −1, 0) g for position 1 at 30 g (Zhang et al. 2022,
//! Table 1 and Table 4). Along each axis this equals that axis' own element's input, since the elements
//! differ only in their radial component, which lies along the active axis. In the gravity field the
//! input is the up direction.
//!
//! Summaries give, per calibration, the largest and the RMS absolute error per axis and over all
//! axes.

use crate::solve::Calibration;
use crate::{AXIS_NAMES, Error, Plan, Plateau, Result, Vec3};

/// One plateau compared with every calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluationRow {
    /// Index into the plateau slice.
    pub plateau: usize,
    /// Index into `plan.positions`.
    pub position: usize,
    pub set_g: f64,
    /// The axis pointing at the spin axis (the one Table 4 reports), if any.
    pub active_axis: Option<usize>,
    /// Reference input (g).
    pub input: Vec3,
    /// Compensated acceleration (g), one per calibration.
    pub compensated: Vec<Vec3>,
    /// `|compensated − input|` (g), one per calibration.
    pub error: Vec<Vec3>,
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
}

#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub rows: Vec<EvaluationRow>,
    /// One per calibration, in the order given.
    pub summaries: Vec<EvaluationSummary>,
}

/// The reference input of a plateau (see the module documentation).
pub fn reference_input(plan: &Plan, position: usize, set_g: f64) -> Option<Vec3> {
    let pos = plan.positions.get(position)?;
    let inputs = plan.element_inputs(pos, set_g);
    Some(match pos.toward_centre {
        Some(toward) => inputs[toward.axis],
        None => inputs[0],
    })
}

pub fn evaluate(plan: &Plan, plateaus: &[Plateau], calibrations: &[&Calibration]) -> Result<Evaluation> {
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
        let Some(input) = reference_input(plan, plateau.position, plateau.set_g) else {
            return Err(Error::invalid(
                name,
                format!("names position {} but the plan has {}", plateau.position + 1, plan.positions.len()),
            ));
        };
        if !(plateau.set_g.is_finite() && plateau.set_g >= 0.0) {
            return Err(Error::invalid(name, format!("has a set point of {} g", plateau.set_g)));
        }
        let mut compensated = Vec::with_capacity(calibrations.len());
        let mut error = Vec::with_capacity(calibrations.len());
        for (calibration, inverse) in calibrations.iter().zip(&inverses) {
            let a = calibration
                .model
                .compensate_with_inverse(inverse, plateau.mean)
                .map_err(|e| Error::invalid(name.clone(), e.to_string()))?;
            error.push([(a[0] - input[0]).abs(), (a[1] - input[1]).abs(), (a[2] - input[2]).abs()]);
            compensated.push(a);
        }
        rows.push(EvaluationRow {
            plateau: index,
            position: plateau.position,
            set_g: plateau.set_g,
            active_axis: plan.positions[plateau.position].toward_centre.map(|t| t.axis),
            input,
            compensated,
            error,
        });
    }
    let summaries = (0..calibrations.len()).map(|c| summarize(&rows, c)).collect();
    Ok(Evaluation { rows, summaries })
}

fn summarize(rows: &[EvaluationRow], calibration: usize) -> EvaluationSummary {
    let mut max = [0.0f64; 3];
    let mut sum = [0.0; 3];
    let mut max_active = 0.0f64;
    for row in rows {
        let Some(error) = row.error.get(calibration) else { continue };
        for axis in 0..3 {
            max[axis] = max[axis].max(error[axis]);
            sum[axis] += error[axis] * error[axis];
        }
        if let Some(active) = row.active_axis {
            max_active = max_active.max(error[active]);
        }
    }
    let n = rows.len().max(1) as f64;
    let rms = [(sum[0] / n).sqrt(), (sum[1] / n).sqrt(), (sum[2] / n).sqrt()];
    EvaluationSummary {
        max,
        rms,
        max_all: max[0].max(max[1]).max(max[2]),
        rms_all: ((sum[0] + sum[1] + sum[2]) / (3.0 * n)).sqrt(),
        max_active,
    }
}

/// A plain-text table of an evaluation (for logs and the CLI's fallback).
pub fn format_table(evaluation: &Evaluation, plan: &Plan, names: &[&str]) -> String {
    let mut out = String::from("position  set_g  axis    input");
    for name in names {
        out.push_str(&format!("  {name:>12}"));
    }
    out.push('\n');
    for row in &evaluation.rows {
        let label = plan.positions.get(row.position).map(|p| p.label.as_str()).unwrap_or("?");
        let axis = row.active_axis.unwrap_or(0);
        out.push_str(&format!(
            "{label:>8}  {:>5}  {:>4}  {:>7.3}",
            row.set_g, AXIS_NAMES[axis], row.input[axis]
        ));
        for error in &row.error {
            out.push_str(&format!("  {:>12.6}", error[axis]));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::centrifuge12;
    use crate::simulate::plateaus::{Physics, plateaus_from_model, table2_model, table3_model};
    use crate::solve::{FitSummary, Method};

    fn calibration(model: crate::SensorModel) -> Calibration {
        Calibration {
            method: Method::Paper,
            model,
            output_unit: "V".to_string(),
            gravity_m_s2: 9.797,
            uncertainty: None,
            fit: FitSummary { residual_rms: 0.0, chi2_dof: None, condition: 1.0, plateaus: 0 },
            plan: centrifuge12(),
            source: String::new(),
        }
    }

    #[test]
    fn own_parameters_give_no_error_and_others_do() {
        let plan = centrifuge12();
        let plateaus = plateaus_from_model(&plan, &table2_model(), Physics::PaperSimplified);
        let (own, other) = (calibration(table2_model()), calibration(table3_model()));
        let evaluation = evaluate(&plan, &plateaus, &[&own, &other]).unwrap();
        assert_eq!(evaluation.rows.len(), 48);
        assert_eq!(evaluation.rows[3].input, [30.0 * 0.463 / 0.5, -1.0, 0.0]);
        assert!(evaluation.summaries[0].max_all < 1e-12);
        assert!(evaluation.summaries[1].max_active > 0.05);
        assert!(evaluation.summaries[1].rms_all <= evaluation.summaries[1].max_all);
        let table = format_table(&evaluation, &plan, &["table 2", "table 3"]);
        assert_eq!(table.lines().count(), 49);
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
