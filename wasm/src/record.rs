//! The calibration record for the page: one call, [`calibrate_record`], for one file or a joint fit,
//! through the core's [`accelcal::record::calibrate`], as `accelcal calibrate` makes it. Nothing is
//! assembled here: the core's record is converted to camelCase.

use crate::boundary::{PlanJs, PlateauJs, SolutionJs, SolveOptionsJs, plateaus_from_core, plateaus_to_core};
use crate::{from_js, js_error, to_js};
use accelcal::recognise::PlanChoice;
use accelcal::record::{CalibrationRecord, DataSet, JointPart, RecordOptions, calibrate};
use accelcal::session::{Finding, FindingKind, Severity};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use wasm_bindgen::prelude::*;

/// One finding of a log's session, as the page holds it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct FindingJs {
    pub kind: String,
    pub severity: String,
    pub message: String,
    pub plateaus: Vec<usize>,
}

impl From<&Finding> for FindingJs {
    fn from(f: &Finding) -> FindingJs {
        FindingJs {
            kind: f.kind.name().to_string(),
            severity: f.severity.name().to_string(),
            message: f.message.clone(),
            plateaus: f.plateaus.clone(),
        }
    }
}

impl FindingJs {
    fn to_core(&self) -> Result<Finding, String> {
        Ok(Finding {
            kind: FindingKind::parse(&self.kind)
                .ok_or_else(|| format!("unknown finding kind {:?}", self.kind))?,
            severity: Severity::parse(&self.severity)
                .ok_or_else(|| format!("unknown finding severity {:?}", self.severity))?,
            message: self.message.clone(),
            plateaus: self.plateaus.clone(),
        })
    }
}

/// One data file as the page holds it: its plan, plateaus and its session's findings.
#[derive(Debug, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct DataSetJs {
    pub name: String,
    pub plan: PlanJs,
    pub plateaus: Vec<PlateauJs>,
    /// Its session's findings (none for a plateau table); an error is a refusal.
    #[serde(default)]
    pub findings: Vec<FindingJs>,
    /// Why its plan was recognised, when it was (plan "auto").
    pub plan_reason: Option<String>,
    pub source_sha256: Option<String>,
}

impl DataSetJs {
    fn to_core(&self) -> Result<DataSet, String> {
        let plan = self.plan.to_core().map_err(|e| format!("{}: plan: {e}", self.name))?;
        let plateaus = plateaus_to_core(&plan, &self.plateaus).map_err(|e| format!("{}: {e}", self.name))?;
        let findings = self.findings.iter().map(FindingJs::to_core).collect::<Result<_, _>>()?;
        let plan_choice =
            self.plan_reason.as_ref().map(|reason| PlanChoice { plan: plan.clone(), reason: reason.clone() });
        Ok(DataSet {
            plan_choice,
            findings,
            source_sha256: self.source_sha256.clone(),
            ..DataSet::table(self.name.clone(), plan, plateaus)
        })
    }
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct JointSourceJs {
    name: String,
    plan: String,
    first: usize,
    count: usize,
    chi2_per_equation: Option<f64>,
    alone_error: Option<String>,
    alone_sigmas: Option<Vec<f64>>,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct JointPartJs {
    sources: Vec<JointSourceJs>,
    names: Vec<String>,
    sigmas: Option<Vec<f64>>,
    sigma_table: String,
}

impl From<&JointPart> for JointPartJs {
    fn from(part: &JointPart) -> JointPartJs {
        JointPartJs {
            sources: part
                .sources
                .iter()
                .map(|s| JointSourceJs {
                    name: s.name.clone(),
                    plan: s.plan.clone(),
                    first: s.first,
                    count: s.count,
                    chi2_per_equation: s.chi2_per_equation,
                    alone_error: s.alone_error.clone(),
                    alone_sigmas: s.alone_sigmas.clone(),
                })
                .collect(),
            names: part.names.clone(),
            sigmas: part.sigmas.clone(),
            sigma_table: part.sigma_table.clone(),
        }
    }
}

/// The record as the page reads it.
#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct RecordJs {
    pub solution: SolutionJs,
    plan: PlanJs,
    plateaus: Vec<PlateauJs>,
    calibration_json: String,
    scope: String,
    notes: Vec<String>,
    files: Vec<String>,
    joint: Option<JointPartJs>,
    headline_error_g: Option<f64>,
}

impl From<&CalibrationRecord> for RecordJs {
    fn from(record: &CalibrationRecord) -> RecordJs {
        let solution = SolutionJs::from(&record.full_solution());
        RecordJs {
            solution,
            plan: PlanJs::from(&record.calibration.plan),
            plateaus: plateaus_from_core(&record.calibration.plan, &record.plateaus),
            calibration_json: record.to_json(),
            scope: record.scope(),
            notes: record.budget_notes().to_vec(),
            files: record.files.clone(),
            joint: record.joint.as_ref().map(JointPartJs::from),
            headline_error_g: record.headline_error().filter(|v| v.is_finite()),
        }
    }
}

/// The record of one data set, or of several fitted jointly (lsq), as the CLI's `calibrate` makes it.
/// A data set whose session refused it is refused with the session's message.
#[wasm_bindgen(js_name = calibrateRecord, unchecked_return_type = "CalibrationRecord")]
pub fn calibrate_record(
    #[wasm_bindgen(unchecked_param_type = "DataSet[]")] data: JsValue,
    #[wasm_bindgen(unchecked_param_type = "SolveOptions")] options: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Record<string, string>")] meta: JsValue,
) -> Result<JsValue, JsError> {
    let given: Vec<DataSetJs> = from_js("data sets", data)?;
    let options: SolveOptionsJs = from_js("solve options", options)?;
    let meta: BTreeMap<String, String> = from_js("meta", meta)?;
    to_js(&record_of(&given, &options, meta).map_err(js_error)?)
}

/// The record of the page's data sets; the error is the message the page shows.
pub fn record_of(
    given: &[DataSetJs],
    options: &SolveOptionsJs,
    meta: BTreeMap<String, String>,
) -> Result<RecordJs, String> {
    let data = given.iter().map(DataSetJs::to_core).collect::<Result<Vec<_>, _>>()?;
    let solve = options.to_core().map_err(|e| e.to_string())?;
    let thermal = options.thermal_options(&solve).map_err(|e| e.to_string())?;
    let record = calibrate(&data, &RecordOptions { solve, meta, thermal }).map_err(|e| e.to_string())?;
    Ok(RecordJs::from(&record))
}

/// The solution of the record of one data set (the combined uncertainty, every warning), for the
/// calls that return only the solution.
pub(crate) fn solution_of(data: DataSet, options: JsValue) -> Result<JsValue, JsError> {
    let options: SolveOptionsJs = from_js("solve options", options)?;
    let solve = options.to_core().map_err(js_error)?;
    let data = [DataSet { name: solve.source.clone(), ..data }];
    let record =
        calibrate(&data, &RecordOptions { solve, meta: BTreeMap::new(), thermal: None }).map_err(js_error)?;
    to_js(&RecordJs::from(&record).solution)
}

/// The record of a calibration JSON (version 1 or 2), as the page shows a loaded file.
#[wasm_bindgen(js_name = recordFromJson, unchecked_return_type = "CalibrationRecord")]
pub fn record_from_json(text: &str) -> Result<JsValue, JsError> {
    let record = CalibrationRecord::from_json(text).map_err(js_error)?;
    to_js(&RecordJs::from(&record))
}

pub const RECORD_TYPESCRIPT: &str = include_str!("../ts/record.d.ts");

#[wasm_bindgen(typescript_custom_section)]
const RECORD_TYPESCRIPT_SECTION: &'static str = RECORD_TYPESCRIPT;

#[cfg(test)]
#[cfg(not(target_arch = "wasm32"))]
mod tests {
    use super::*;
    use accelcal::plan::{centrifuge12, tumble6};
    use accelcal::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_from_model, table2_model};
    use std::collections::BTreeSet;

    fn data_set(name: &str, plan: &accelcal::Plan, seed: u64) -> DataSetJs {
        let noise = PlateauNoise { std: [2e-3; 3], count: 1500, seed };
        let plateaus = noisy_plateaus_from_model(plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        DataSetJs {
            name: name.into(),
            plan: PlanJs::from(plan),
            plateaus: plateaus_from_core(plan, &plateaus),
            findings: vec![FindingJs {
                kind: "missing-steps".into(),
                severity: "warning".into(),
                message: "a warning of the session".into(),
                plateaus: vec![],
            }],
            plan_reason: Some("recognised".into()),
            source_sha256: None,
        }
    }

    /// The member names of `interface` in [`RECORD_TYPESCRIPT`].
    fn members(interface: &str) -> BTreeSet<String> {
        let start = RECORD_TYPESCRIPT.find(&format!("export interface {interface} {{")).unwrap();
        let body = &RECORD_TYPESCRIPT[start..];
        let body = &body[body.find('{').unwrap() + 1..body.find("\n}").unwrap()];
        body.lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with("/**") && !l.starts_with('*'))
            .map(|l| l.split([':', '?']).next().unwrap().trim().to_string())
            .collect()
    }

    fn keys(value: &serde_json::Value) -> BTreeSet<String> {
        value.as_object().unwrap().keys().cloned().collect()
    }

    /// The TypeScript the page is checked against says what the structs carry, both ways.
    #[test]
    fn the_typescript_names_every_member() {
        let given = [data_set("run.csv", &centrifuge12(), 1), data_set("tumble.csv", &tumble6(), 2)];
        let record = record_of(&given, &SolveOptionsJs::default(), BTreeMap::new()).unwrap();
        let json = serde_json::to_value(&record).unwrap();
        assert_eq!(keys(&json), members("CalibrationRecord"));
        assert_eq!(keys(&json["joint"]), members("JointPart"));
        assert_eq!(keys(&json["joint"]["sources"][0]), members("JointSourceFit"));
        assert_eq!(keys(&serde_json::to_value(&given[0]).unwrap()), members("DataSet"));
        // The session's warnings lead the fit's; the files are in the CLI's words.
        assert_eq!(record.solution.warnings[0], "a warning of the session");
        assert_eq!(record.files[1], "tumble.csv (plan tumble6 recognised: recognised)");
        assert!(record.calibration_json.contains("\"sources\""));
    }

    #[test]
    fn a_refused_file_is_named_first() {
        let mut given = vec![data_set("run.csv", &centrifuge12(), 1), data_set("tumble.csv", &tumble6(), 2)];
        given[1].findings[0].severity = "error".into();
        given[1].findings[0].message = "does not fit".into();
        let error = record_of(&given, &SolveOptionsJs::default(), BTreeMap::new()).unwrap_err();
        assert_eq!(error, "tumble.csv: does not fit");
        given[1].findings.clear();
        given.truncate(1);
        given.push(DataSetJs {
            plan: PlanJs::from(&accelcal::plan::preset("free").unwrap()),
            plateaus: vec![],
            ..data_set("hand.csv", &tumble6(), 3)
        });
        let error = record_of(&given, &SolveOptionsJs::default(), BTreeMap::new()).unwrap_err();
        assert!(
            error.starts_with("joint fit of run.csv, hand.csv: ") && error.contains("free plan"),
            "{error}"
        );
    }

    /// One file gives the same JSON as the core's record of the same data: nothing is added here.
    #[test]
    fn one_file_is_the_cores_record() {
        let given = [data_set("run.csv", &centrifuge12(), 5)];
        let record = record_of(&given, &SolveOptionsJs::default(), BTreeMap::new()).unwrap();
        let data = [given[0].to_core().unwrap()];
        let solve = SolveOptionsJs::default().to_core().unwrap();
        let core = calibrate(&data, &RecordOptions { solve, meta: BTreeMap::new(), thermal: None }).unwrap();
        assert_eq!(record.calibration_json, core.to_json());
        assert!(record.calibration_json.contains("\"plan_choice\""));
    }

    /// "Fit temperature dependence" gives the core's thermal record, as the CLI's `--thermal
    /// --reference-temperature 20` maps it; a bad T_ref and a plateau without a temperature are refused.
    #[test]
    fn a_thermal_fit_is_the_cores_record() {
        let mut given = [data_set("warm.csv", &centrifuge12(), 6)];
        for (i, plateau) in given[0].plateaus.iter_mut().enumerate() {
            plateau.temperature_c = Some(-40.0 + 30.0 * (i % 5) as f64);
        }
        let options = SolveOptionsJs {
            thermal: Some(true),
            reference_temperature: Some(20.0),
            ..SolveOptionsJs::default()
        };
        let record = record_of(&given, &options, BTreeMap::new()).unwrap();
        let data = [given[0].to_core().unwrap()];
        let solve = SolveOptionsJs::default().to_core().unwrap();
        let thermal = Some(accelcal::solve::thermal::ThermalOptions {
            reference_c: 20.0,
            ..accelcal::solve::thermal::ThermalOptions::default()
        });
        let core = calibrate(&data, &RecordOptions { solve, meta: BTreeMap::new(), thermal }).unwrap();
        assert_eq!(record.calibration_json, core.to_json());
        assert!(record.calibration_json.contains("\"reference_c\": 20"), "{}", record.calibration_json);
        let bad = SolveOptionsJs { reference_temperature: Some(-500.0), ..options.clone() };
        let error = record_of(&given, &bad, BTreeMap::new()).unwrap_err();
        assert!(error.contains("reference temperature"), "{error}");
        given[0].plateaus[3].temperature_c = None;
        let error = record_of(&given, &options, BTreeMap::new()).unwrap_err();
        assert!(error.contains("temperature"), "{error}");
    }
}
