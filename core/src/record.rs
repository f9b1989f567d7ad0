//! The calibration record: everything a front end shows or writes about one calibration, made by
//! one call ([`calibrate`]) from one data set or several fitted jointly, written to the version 2
//! calibration JSON ([`CalibrationRecord::to_json`]) and read back from it
//! ([`CalibrationRecord::from_json`]).
//!
//! # Architecture Invariant
//!
//! The CLI, the wasm crate (and through it the page) and the Python package only convert a record:
//! they never call the solver, the budget or the JSON writer themselves to assemble one. So the same
//! data and options give the same record, byte for byte the same JSON, whichever front end asked.
//!
//! What the record keeps of the plateaus: [`CalibrationRecord::plateaus`] is the table the solver
//! was given (for a joint fit, the merged one); the JSON's `plateaus` member holds those that were
//! not saturated, including those left out by hand or as outliers, which `fit.excluded` names.

use crate::calibration::Calibration;
use crate::evaluate::Evaluation;
use crate::export::parameters::paper_order;
use crate::formats::calibration_json::{
    CalibrationExtras, PlanChoiceDocument, Provenance, SourceDocument, read_calibration_record,
    write_calibration_record,
};
use crate::raw::unit::{UnitGuess, guess_unit};
use crate::recognise::PlanChoice;
use crate::session::{Finding, SessionResult, Severity};
use crate::solve::joint::{self, JointSolution, Source};
use crate::solve::{PlateauResidual, Solution, SolveOptions, model_residuals};
use crate::uncertainty::{TYPE_A_ONLY, budget};
use crate::{Error, Plan, Plateau, Result};
use std::collections::BTreeMap;

/// One data file as a calibration takes it: its plan, its plateau table and how they were found.
#[derive(Debug, Clone, PartialEq)]
pub struct DataSet {
    /// The file (or name) the plateaus came from, as reports name it.
    pub name: String,
    pub plan: Plan,
    pub plateaus: Vec<Plateau>,
    /// The plan recognised from the data and why, when none was given.
    pub plan_choice: Option<PlanChoice>,
    /// What the session found in the log (empty for a plateau table); an error is a refusal.
    pub findings: Vec<Finding>,
    /// SHA-256 of the source file, when the front end hashed it.
    pub source_sha256: Option<String>,
    /// Its output unit guessed from the data, the default when the user names none.
    pub unit: UnitGuess,
}

impl DataSet {
    /// A plateau table under `plan`.
    pub fn table(name: impl Into<String>, plan: Plan, plateaus: Vec<Plateau>) -> DataSet {
        DataSet {
            name: name.into(),
            unit: guess_unit(&[], None, &plateaus),
            plan,
            plateaus,
            plan_choice: None,
            findings: Vec::new(),
            source_sha256: None,
        }
    }

    /// What a session found in a raw or labelled log.
    pub fn from_session(name: impl Into<String>, result: &SessionResult) -> DataSet {
        DataSet {
            name: name.into(),
            plan: result.plan.clone(),
            plateaus: result.plateaus.clone(),
            plan_choice: result.plan_choice.clone(),
            findings: result.findings.clone(),
            source_sha256: None,
            unit: result.unit_guess(),
        }
    }

    /// The first finding of [`Severity::Error`]: why the data does not fit its plan.
    pub fn refusal(&self) -> Option<&Finding> {
        self.findings.iter().find(|f| f.severity == Severity::Error)
    }

    /// The messages of the warnings among the findings.
    pub fn warnings(&self) -> impl Iterator<Item = &String> {
        self.findings.iter().filter(|f| f.severity == Severity::Warning).map(|f| &f.message)
    }

    /// The file as a report names it: with the plan recognised for it and why, or (`name_plan`) the
    /// plan given.
    pub fn label(&self, name_plan: bool) -> String {
        match &self.plan_choice {
            Some(choice) => {
                format!("{} (plan {} recognised: {})", self.name, choice.plan.name, choice.reason)
            }
            None if name_plan => format!("{} (plan {})", self.name, self.plan.name),
            None => self.name.clone(),
        }
    }

    /// The data set with `temperature_c` on every plateau, when none of its plateaus carries one (a
    /// file without a temperature column whose temperature the user states).
    pub fn with_stated_temperature(&self, temperature_c: f64) -> DataSet {
        let mut set = self.clone();
        if set.plateaus.iter().all(|p| p.temperature_c.is_none()) {
            for plateau in &mut set.plateaus {
                plateau.temperature_c = Some(temperature_c);
            }
        }
        set
    }

    fn plan_choice_document(&self) -> Option<PlanChoiceDocument> {
        self.plan_choice
            .as_ref()
            .map(|c| PlanChoiceDocument { plan: c.plan.name.clone(), reason: c.reason.clone() })
    }
}

/// What a calibration takes besides the data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RecordOptions {
    pub solve: SolveOptions,
    /// Identity and conditions (sensor, serial, operator, date, temperature_c...), in the JSON's
    /// `meta` and on the certificate.
    pub meta: BTreeMap<String, String>,
    /// Fit the thermal model ([`crate::solve::thermal`]) too, with these options; every plateau then
    /// needs a temperature.
    pub thermal: Option<crate::solve::thermal::ThermalOptions>,
}

/// One file's part in a joint fit.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSource {
    pub name: String,
    pub plan: String,
    /// Its plateaus in the merged table: `first..first + count`.
    pub first: usize,
    pub count: usize,
    /// Its χ² per equation in the joint fit, when the plateaus carry variances.
    pub chi2_per_equation: Option<f64>,
    /// Why it cannot be fitted alone with the joint model, or `None`.
    pub alone_error: Option<String>,
    /// Each parameter's σ fitted alone, in [`JointPart::names`] order.
    pub alone_sigmas: Option<Vec<f64>>,
}

/// What a joint fit adds to a record: each file's part and each parameter's σ with every file and
/// with each alone.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPart {
    pub sources: Vec<JointSource>,
    /// Parameter names in the paper's order, the order of the σ lists.
    pub names: Vec<String>,
    /// Each parameter's σ in the joint fit (the solver's), in `names` order.
    pub sigmas: Option<Vec<f64>>,
    /// The same as a text table (the CLI prints it).
    pub sigma_table: String,
}

impl JointPart {
    fn of(joint: &JointSolution) -> JointPart {
        let order = paper_order(&joint.solution.parameter_names);
        let in_order = |values: Vec<f64>| -> Option<Vec<f64>> {
            let values: Vec<f64> = order.iter().filter_map(|&i| values.get(i).copied()).collect();
            values.iter().all(|v| v.is_finite()).then_some(values)
        };
        JointPart {
            sources: joint
                .sources
                .iter()
                .map(|s| JointSource {
                    name: s.name.clone(),
                    plan: s.plan_name.clone(),
                    first: s.first,
                    count: s.count,
                    chi2_per_equation: s.chi2_per_equation.filter(|v| v.is_finite()),
                    alone_error: s.alone.as_ref().err().cloned(),
                    alone_sigmas: s.alone.as_ref().ok().and_then(joint::sigmas).and_then(in_order),
                })
                .collect(),
            names: order.iter().map(|&i| joint.solution.parameter_names[i].clone()).collect(),
            sigmas: joint::sigmas(&joint.solution).and_then(in_order),
            sigma_table: joint::sigma_table(joint),
        }
    }
}

/// A calibration and everything shown or written about it.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationRecord {
    /// The calibration as written: the budget's combined uncertainty when there is a budget, every
    /// warning, the plan it was fitted under (for a joint fit, the merged plan).
    pub calibration: Calibration,
    /// Version 2's members: budget, meta, the stored plateaus, the source's hash, the provenance.
    pub extras: CalibrationExtras,
    /// The plateau table given to the solver (merged for a joint fit).
    pub plateaus: Vec<Plateau>,
    /// Residuals of every plateau: the solver's, or recomputed from the model for a record read back.
    pub residuals: Vec<PlateauResidual>,
    /// Indices into `plateaus` left out as saturated.
    pub saturated: Vec<usize>,
    /// Every data set's findings, in order (empty for a record read back).
    pub findings: Vec<Finding>,
    /// The files as reports name them.
    pub files: Vec<String>,
    /// A joint fit's parts; `None` for one file.
    pub joint: Option<JointPart>,
    /// The solver's own result (its covariance before the budget), `None` for a record read back.
    pub solution: Option<Solution>,
}

/// Calibrates one data set, or several jointly (lsq), into a record: refuses a data set whose
/// session refused it, fits, makes the uncertainty budget from the plan's `[rig.uncertainty]`, and
/// gathers warnings (the sessions' first), plateaus, provenance and meta.
pub fn calibrate(data: &[DataSet], options: &RecordOptions) -> Result<CalibrationRecord> {
    let stated;
    let data = match stated_temperature(&options.meta)? {
        Some(temperature) => {
            stated = data.iter().map(|set| set.with_stated_temperature(temperature)).collect::<Vec<_>>();
            &stated[..]
        }
        None => data,
    };
    let [first, rest @ ..] = data else {
        return Err(Error::invalid("data", "a calibration needs at least one data set"));
    };
    for set in data {
        if let Some(refusal) = set.refusal() {
            return Err(Error::data(if data.len() > 1 {
                format!("{}: {}", set.name, refusal.message)
            } else {
                refusal.message.clone()
            }));
        }
    }
    options.solve.validate()?;
    let mut solve = options.solve.clone();
    let (solution, plan, plateaus, joint_part, provenance) = if rest.is_empty() {
        solve.source = first.name.clone();
        let solution = crate::solve::calibrate(&first.plan, &first.plateaus, &solve)?;
        let provenance = Provenance { plan_choice: first.plan_choice_document(), sources: Vec::new() };
        (solution, first.plan.clone(), first.plateaus.clone(), None, provenance)
    } else {
        let sources: Vec<Source> = data
            .iter()
            .map(|s| Source { name: s.name.clone(), plan: s.plan.clone(), plateaus: s.plateaus.clone() })
            .collect();
        let names: Vec<&str> = data.iter().map(|s| s.name.as_str()).collect();
        let joined = names.join(", ");
        let fail = |error: Error| error.context(format!("joint fit of {joined}"));
        solve.source = names.join(" + ");
        let joint = joint::solve(&sources, &solve).map_err(fail)?;
        let provenance = Provenance {
            plan_choice: None,
            sources: data
                .iter()
                .map(|s| SourceDocument {
                    file: s.name.clone(),
                    plan: s.plan.name.clone(),
                    plateaus: s.plateaus.len(),
                    plan_choice: s.plan_choice_document(),
                })
                .collect(),
        };
        let part = JointPart::of(&joint);
        (joint.solution, joint.plan, joint.plateaus, Some(part), provenance)
    };
    let mut warnings: Vec<String> = data.iter().flat_map(DataSet::warnings).cloned().collect();
    warnings.extend(solution.warnings.iter().cloned());
    let mut calibration = solution.calibration.clone();
    let mut extras =
        CalibrationExtras { meta: options.meta.clone(), provenance, ..CalibrationExtras::default() };
    // The uncertainty budget (GUM): the combined uncertainty replaces the solver's noise-only one.
    match budget(&plan, &plateaus, &solution, &solve) {
        Ok(b) => {
            calibration.uncertainty = Some(b.as_uncertainty());
            extras.budget = Some(b);
        }
        Err(error) => warnings.push(format!("no uncertainty budget: {error}")),
    }
    calibration.warnings = warnings;
    extras.plateaus = stored_plateaus(&plateaus, &solution.saturated);
    extras.source_sha256 = if rest.is_empty() { first.source_sha256.clone() } else { None };
    if let Some(thermal) = &options.thermal {
        // The thermal fit takes the plateaus the solver used: not the saturated, not those left out.
        let used: Vec<Plateau> = plateaus
            .iter()
            .enumerate()
            .filter(|(i, p)| {
                !solution.saturated.contains(i)
                    && !calibration
                        .fit
                        .excluded
                        .iter()
                        .any(|e| e.position == p.position && e.set_g == p.set_g)
            })
            .map(|(_, p)| p.clone())
            .collect();
        // The temperature sensor's uncertainty from the plan when the options do not state one.
        let stated = plan.rig_uncertainty.as_ref().and_then(|u| u.temperature_k);
        let thermal = crate::solve::thermal::ThermalOptions {
            temperature_k: thermal.temperature_k.or(stated),
            ..thermal.clone()
        };
        let thermal = crate::solve::thermal::fit(&plan, &used, &thermal)?;
        calibration.warnings.push(format!(
            "thermal model over {} to {} °C (T_ref {} °C): the bias, matrix and uncertainties above are one \
             model over all temperatures; compensation follows each sample's temperature through the thermal model",
            crate::session::trimmed(thermal.range_c.0, 2),
            crate::session::trimmed(thermal.range_c.1, 2),
            crate::session::trimmed(thermal.reference_c, 2)
        ));
        extras.thermal = Some(thermal);
    }
    Ok(CalibrationRecord {
        calibration,
        extras,
        residuals: solution.residuals.clone(),
        saturated: solution.saturated.clone(),
        plateaus,
        findings: data.iter().flat_map(|s| s.findings.iter().cloned()).collect(),
        files: data.iter().map(|s| s.label(!rest.is_empty())).collect(),
        joint: joint_part,
        solution: Some(solution),
    })
}

/// The temperature stated in `meta` (`temperature_c`, °C), checked; `None` when not stated.
pub fn stated_temperature(meta: &BTreeMap<String, String>) -> Result<Option<f64>> {
    let Some(text) = meta.get("temperature_c") else {
        return Ok(None);
    };
    let value: f64 = text.trim().parse().map_err(|_| {
        Error::invalid("meta temperature_c", format!("expected a temperature in °C, found {text:?}"))
    })?;
    crate::limits::check_temperature("meta temperature_c", value)?;
    Ok(Some(value))
}

/// The plateaus the JSON stores: every one given, but the saturated.
fn stored_plateaus(plateaus: &[Plateau], saturated: &[usize]) -> Vec<Plateau> {
    plateaus.iter().enumerate().filter(|(i, _)| !saturated.contains(i)).map(|(_, p)| p.clone()).collect()
}

impl CalibrationRecord {
    /// The version 2 calibration JSON.
    pub fn to_json(&self) -> String {
        write_calibration_record(&self.calibration, &self.extras)
    }

    /// A record read back from a calibration JSON (version 1 or 2): residuals recomputed from the
    /// model on the stored plateaus; no findings, no solver result.
    pub fn from_json(text: &str) -> Result<CalibrationRecord> {
        let (calibration, extras) = read_calibration_record(text)?;
        Ok(CalibrationRecord::from_parts(calibration, extras))
    }

    /// A record of a calibration and its version 2 members, as read from a file.
    pub fn from_parts(calibration: Calibration, extras: CalibrationExtras) -> CalibrationRecord {
        let plateaus = extras.plateaus.clone();
        let residuals = model_residuals(&calibration.plan, &calibration.model, &plateaus);
        let files = if extras.provenance.sources.is_empty() {
            (!calibration.source.is_empty()).then(|| calibration.source.clone()).into_iter().collect()
        } else {
            extras.provenance.sources.iter().map(|s| format!("{} (plan {})", s.file, s.plan)).collect()
        };
        CalibrationRecord {
            calibration,
            extras,
            plateaus,
            residuals,
            saturated: Vec::new(),
            findings: Vec::new(),
            files,
            joint: None,
            solution: None,
        }
    }

    /// The warnings, the data's first.
    pub fn warnings(&self) -> &[String] {
        &self.calibration.warnings
    }

    /// The fit's solution with the record's calibration (the combined uncertainty) and every warning;
    /// for a record read from a file, which keeps no fit, the calibration and its residuals alone.
    pub fn full_solution(&self) -> Solution {
        let bare = || Solution {
            calibration: self.calibration.clone(),
            residuals: self.residuals.clone(),
            parameter_names: Vec::new(),
            covariance: None,
            warnings: Vec::new(),
            saturated: Vec::new(),
            closed_form_bias: None,
        };
        let solution = self.solution.clone().unwrap_or_else(bare);
        Solution { calibration: self.calibration.clone(), warnings: self.warnings().to_vec(), ..solution }
    }

    /// What the uncertainties cover.
    pub fn scope(&self) -> String {
        self.extras.budget.as_ref().map_or(TYPE_A_ONLY.to_string(), |b| b.scope.statement())
    }

    /// The budget's notes.
    pub fn budget_notes(&self) -> &[String] {
        self.extras.budget.as_ref().map(|b| b.notes.as_slice()).unwrap_or_default()
    }

    /// The record with `meta` added to (and replacing) its own.
    pub fn with_meta(mut self, meta: &BTreeMap<String, String>) -> CalibrationRecord {
        self.extras.meta.extend(meta.iter().map(|(k, v)| (k.clone(), v.clone())));
        self
    }

    /// The stored plateaus the fit used (not saturated, not excluded), as indices into `plateaus`.
    pub fn used(&self) -> Vec<usize> {
        let excluded: Vec<usize> = self.calibration.fit.excluded.iter().map(|e| e.plateau).collect();
        (0..self.plateaus.len()).filter(|i| !self.saturated.contains(i) && !excluded.contains(i)).collect()
    }

    /// The Table 4 style check of the calibration on its own stored plateaus, when it has any; with a
    /// thermal model, each plateau at its own temperature ([`crate::evaluate::evaluate_thermal`]).
    pub fn self_check(&self) -> Option<Evaluation> {
        if self.extras.plateaus.is_empty() {
            return None;
        }
        crate::evaluate::self_check(
            &self.calibration.plan,
            &self.extras.plateaus,
            &self.calibration,
            self.extras.thermal.as_ref(),
        )
        .ok()
    }

    /// The headline error (g) of the self check: see [`crate::evaluate::EvaluationSummary::headline`].
    pub fn headline_error(&self) -> Option<f64> {
        self.self_check().and_then(|e| e.summaries.first().map(|s| s.headline().0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::centrifuge12;
    use crate::session::FindingKind;
    use crate::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_from_model, table2_model};

    fn run(seed: u64) -> DataSet {
        let plan = centrifuge12();
        let noise = PlateauNoise { std: [2e-3; 3], count: 1500, seed };
        let plateaus =
            noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        DataSet::table("run.csv", plan, plateaus)
    }

    /// A plateau left out by hand stays in the JSON's plateaus and is named in `fit.excluded`; the
    /// record reads back to the same JSON.
    #[test]
    fn excluded_plateaus_are_kept_and_the_json_reads_back() {
        let data = [run(1)];
        let exclude = (data[0].plateaus[5].position, data[0].plateaus[5].set_g);
        let solve = SolveOptions { exclude: vec![exclude], ..SolveOptions::default() };
        let record = calibrate(&data, &RecordOptions { solve, ..RecordOptions::default() }).unwrap();
        assert_eq!(record.extras.plateaus.len(), data[0].plateaus.len());
        assert_eq!(record.calibration.fit.excluded.len(), 1);
        assert_eq!(record.used().len(), data[0].plateaus.len() - 1);
        let json = record.to_json();
        assert_eq!(CalibrationRecord::from_json(&json).unwrap().to_json(), json);
        assert!(record.headline_error().is_some_and(|e| e.is_finite() && e < 0.01));
    }

    /// A data set whose session refused it gives the refusal, not a calibration; an empty list and
    /// options out of their domain are errors naming the parameter.
    #[test]
    fn refusals_and_bad_options() {
        let mut refused = run(2);
        refused.findings.push(Finding {
            kind: FindingKind::NoPlateaus,
            severity: Severity::Error,
            message: "no plateau matches a step".into(),
            plateaus: Vec::new(),
        });
        let error = calibrate(&[refused], &RecordOptions::default()).unwrap_err();
        assert_eq!(error.to_string(), "no plateau matches a step");
        assert!(calibrate(&[], &RecordOptions::default()).unwrap_err().to_string().contains("data"));
        let solve = SolveOptions { rails: Some([1.0, 0.0]), ..SolveOptions::default() };
        let error = calibrate(&[run(3)], &RecordOptions { solve, ..RecordOptions::default() }).unwrap_err();
        assert!(error.to_string().starts_with("invalid rails"), "{error}");
    }

    /// `--meta temperature_c=` states the temperature of plateaus that carry none; it lands in the
    /// JSON's plateaus and reads back; plateaus with their own temperature keep it; a bad value is an
    /// error naming the member.
    #[test]
    fn a_stated_temperature_reaches_the_plateaus() {
        let meta = |value: &str| BTreeMap::from([("temperature_c".to_string(), value.to_string())]);
        let options = RecordOptions { meta: meta("-25.5"), ..RecordOptions::default() };
        let record = calibrate(&[run(4)], &options).unwrap();
        assert!(record.plateaus.iter().all(|p| p.temperature_c == Some(-25.5)));
        let back = CalibrationRecord::from_json(&record.to_json()).unwrap();
        assert!(back.extras.plateaus.iter().all(|p| p.temperature_c == Some(-25.5)));
        let mut measured = run(4);
        measured.plateaus[0].temperature_c = Some(30.0);
        let record = calibrate(&[measured], &options).unwrap();
        assert_eq!(record.plateaus[0].temperature_c, Some(30.0));
        assert_eq!(record.plateaus[1].temperature_c, None);
        for bad in ["warm", "-300", "NaN"] {
            let options = RecordOptions { meta: meta(bad), ..RecordOptions::default() };
            let error = calibrate(&[run(4)], &options).unwrap_err().to_string();
            assert!(error.contains("meta temperature_c"), "{bad}: {error}");
        }
    }
}
