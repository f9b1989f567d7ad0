//! Joint fits for the page: several files, each with its own plan, fitted as one model through the
//! core's [`accelcal::solve::joint`], with the uncertainty budget of the merged plan and each
//! parameter's σ with every file and with each file alone, as `accelcal calibrate A@PLAN B@PLAN` does.

use crate::boundary::{PlanJs, PlateauJs, SolutionJs, SolveOptionsJs, plateaus_from_core, plateaus_to_core};
use crate::{from_js, js_error, to_js};
use accelcal::export::parameters::paper_order;
use accelcal::formats::calibration_json::{
    CalibrationExtras, PlanChoiceDocument, Provenance, SourceDocument, write_calibration_record,
};
use accelcal::solve::joint::{JointSolution, Source, sigma_table, sigmas, solve};
use accelcal::uncertainty::{TYPE_A_ONLY, budget};
use serde::{Deserialize, Serialize};
use wasm_bindgen::prelude::*;

/// One file of a joint fit, as the page holds it.
#[derive(Debug, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct JointSourceJs {
    name: String,
    plan: PlanJs,
    plateaus: Vec<PlateauJs>,
    /// Why the file does not fit its plan (its session's refusal), or null.
    #[serde(default)]
    refusal: Option<String>,
    /// The warnings of its session, which lead the fit's as in the CLI.
    #[serde(default)]
    warnings: Vec<String>,
    /// Why its plan was recognised, when it was (plan "auto").
    #[serde(default)]
    plan_reason: Option<String>,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct JointSourceFitJs {
    name: String,
    plan: String,
    /// Its plateaus in the merged table: `first..first + count`.
    first: usize,
    count: usize,
    chi2_per_equation: Option<f64>,
    /// Why the file cannot be fitted alone with the joint model, or null.
    alone_error: Option<String>,
    /// Each parameter's σ fitted alone (in `JointJs::names` order), null without one.
    alone_sigmas: Option<Vec<f64>>,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct JointJs {
    /// The joint solution; with a budget, its uncertainty is the combined one (as the CLI's JSON).
    solution: SolutionJs,
    /// The merged plan and plateau table that were fitted.
    plan: PlanJs,
    plateaus: Vec<PlateauJs>,
    /// The version 2 calibration JSON (budget, sources, plateaus), as `calibrate -o` writes it.
    calibration_json: String,
    scope: String,
    notes: Vec<String>,
    /// The files and their plans in the CLI's words.
    files: Vec<String>,
    sources: Vec<JointSourceFitJs>,
    /// The parameter names in the paper's order, the order of `sigmas` and `alone_sigmas`.
    names: Vec<String>,
    /// Each parameter's σ in the joint fit (the solver's, from its covariance), null without one.
    sigmas: Option<Vec<f64>>,
    /// The CLI's table of σ with all files and with each alone.
    sigma_table: String,
}

/// Fits one model to the plateaus of several files (lsq). A file that does not fit its plan is
/// refused with its session's message, and the joint fit's own errors name the files, as in the CLI.
#[wasm_bindgen(js_name = calibrateJoint, unchecked_return_type = "JointFit")]
pub fn calibrate_joint(
    #[wasm_bindgen(unchecked_param_type = "JointSource[]")] sources: JsValue,
    #[wasm_bindgen(unchecked_param_type = "SolveOptions")] options: JsValue,
) -> Result<JsValue, JsError> {
    let given: Vec<JointSourceJs> = from_js("joint sources", sources)?;
    let options: SolveOptionsJs = from_js("solve options", options)?;
    to_js(&joint_fit(&given, &options).map_err(js_error)?)
}

/// The joint fit of the page's files; the error is the message the page shows.
fn joint_fit(given: &[JointSourceJs], options: &SolveOptionsJs) -> Result<JointJs, String> {
    let mut sources = Vec::new();
    for source in given {
        if let Some(refusal) = &source.refusal {
            return Err(format!("{}: {refusal}", source.name));
        }
        let plan = source.plan.to_core().map_err(|e| format!("{}: plan: {e}", source.name))?;
        let plateaus =
            plateaus_to_core(&plan, &source.plateaus).map_err(|e| format!("{}: {e}", source.name))?;
        sources.push(Source { name: source.name.clone(), plan, plateaus });
    }
    let names: Vec<String> = sources.iter().map(|s| s.name.clone()).collect();
    let fail = |error: accelcal::Error| format!("joint fit of {}: {error}", names.join(", "));
    let mut options = options.to_core().map_err(|e| e.to_string())?;
    options.source = names.join(" + ");
    let joint = solve(&sources, &options).map_err(fail)?;
    let mut warnings: Vec<String> =
        given.iter().flat_map(|s| s.warnings.iter()).chain(&joint.solution.warnings).cloned().collect();
    let mut calibration = joint.solution.calibration.clone();
    let mut extras = CalibrationExtras::default();
    match budget(&joint.plan, &joint.plateaus, &joint.solution, &options) {
        Ok(b) => {
            calibration.uncertainty = Some(b.as_uncertainty());
            extras.budget = Some(b);
        }
        Err(error) => warnings.push(format!("no uncertainty budget: {error}")),
    }
    calibration.warnings = warnings.clone();
    extras.plateaus = fitted_plateaus(&joint);
    extras.provenance = Provenance {
        plan_choice: None,
        sources: given
            .iter()
            .zip(&sources)
            .map(|(g, s)| SourceDocument {
                file: s.name.clone(),
                plan: s.plan.name.clone(),
                plateaus: s.plateaus.len(),
                plan_choice: g
                    .plan_reason
                    .as_ref()
                    .map(|reason| PlanChoiceDocument { plan: s.plan.name.clone(), reason: reason.clone() }),
            })
            .collect(),
    };
    let scope = extras.budget.as_ref().map_or(TYPE_A_ONLY.to_string(), |b| b.scope.statement());
    let notes = extras.budget.as_ref().map(|b| b.notes.clone()).unwrap_or_default();
    let mut solution = SolutionJs::from(&joint.solution);
    solution.calibration = (&calibration).into();
    solution.warnings = warnings;
    let files = given
        .iter()
        .zip(&sources)
        .map(|(g, s)| match &g.plan_reason {
            Some(reason) => format!("{} (plan {} recognised: {reason})", s.name, s.plan.name),
            None => format!("{} (plan {})", s.name, s.plan.name),
        })
        .collect();
    let order = paper_order(&joint.solution.parameter_names);
    let in_order =
        |values: Vec<f64>| -> Vec<f64> { order.iter().filter_map(|&i| values.get(i).copied()).collect() };
    let fits = joint
        .sources
        .iter()
        .map(|s| JointSourceFitJs {
            name: s.name.clone(),
            plan: s.plan_name.clone(),
            first: s.first,
            count: s.count,
            chi2_per_equation: s.chi2_per_equation.filter(|v| v.is_finite()),
            alone_error: s.alone.as_ref().err().cloned(),
            alone_sigmas: s.alone.as_ref().ok().and_then(sigmas).and_then(finite_or_nothing).map(in_order),
        })
        .collect();
    Ok(JointJs {
        solution,
        plan: PlanJs::from(&joint.plan),
        plateaus: plateaus_from_core(&joint.plan, &joint.plateaus),
        calibration_json: write_calibration_record(&calibration, &extras),
        scope,
        notes,
        files,
        sources: fits,
        names: order.iter().map(|&i| joint.solution.parameter_names[i].clone()).collect(),
        sigmas: sigmas(&joint.solution).and_then(finite_or_nothing).map(in_order),
        sigma_table: sigma_table(&joint),
    })
}

/// The plateaus the joint fit used (not saturated, not left out), as the calibration JSON stores them.
fn fitted_plateaus(joint: &JointSolution) -> Vec<accelcal::Plateau> {
    let solution = &joint.solution;
    joint
        .plateaus
        .iter()
        .enumerate()
        .filter(|(i, _)| {
            !solution.saturated.contains(i)
                && !solution.calibration.fit.excluded.iter().any(|e| e.plateau == *i)
        })
        .map(|(_, p)| p.clone())
        .collect()
}

/// σ values that are all finite, or none (no NaN reaches the page).
fn finite_or_nothing(values: Vec<f64>) -> Option<Vec<f64>> {
    values.iter().all(|v| v.is_finite()).then_some(values)
}

pub const JOINT_TYPESCRIPT: &str = r#"
/** One file of a joint fit: its plan and plateaus as the page holds them. */
export interface JointSource {
  name: string;
  plan: Plan;
  plateaus: Plateau[];
  /** Why the file does not fit its plan (its session's refusal), or null. */
  refusal?: string | null;
  /** Its session's warnings, which lead the fit's. */
  warnings?: string[];
  /** Why its plan was recognised (plan "auto"), or null. */
  planReason?: string | null;
}

export interface JointSourceFit {
  name: string;
  plan: string;
  /** Its plateaus in the merged table: first .. first + count. */
  first: number;
  count: number;
  chi2PerEquation: number | null;
  /** Why the file cannot be fitted alone with the joint model, or null. */
  aloneError: string | null;
  /** Each parameter's σ fitted alone, in JointFit.names order; null without one. */
  aloneSigmas: number[] | null;
}

export interface JointFit {
  /** The joint solution; with a budget its uncertainty is the combined one. */
  solution: Solution;
  plan: Plan;
  plateaus: Plateau[];
  /** The version 2 calibration JSON with the budget and the sources. */
  calibrationJson: string;
  scope: string;
  notes: string[];
  /** The files and their plans, in the CLI's words. */
  files: string[];
  sources: JointSourceFit[];
  /** The parameter names in the paper's order (Zhang et al. 2022, Table 2), the order of the σ lists. */
  names: string[];
  /** Each parameter's σ in the joint fit (solver's, from its covariance), in names order. */
  sigmas: number[] | null;
  /** The CLI's table of each parameter's σ with all files and with each file alone. */
  sigmaTable: string;
}
"#;

#[wasm_bindgen(typescript_custom_section)]
const JOINT_TYPESCRIPT_SECTION: &'static str = JOINT_TYPESCRIPT;

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::*;
    use accelcal::plan::{centrifuge12, tumble6};
    use accelcal::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_from_model, table2_model};
    use std::collections::BTreeSet;

    fn source(name: &str, plan: &accelcal::Plan, seed: u64) -> JointSourceJs {
        let noise = PlateauNoise { std: [2e-3; 3], count: 1500, seed };
        let plateaus = noisy_plateaus_from_model(plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        JointSourceJs {
            name: name.into(),
            plan: PlanJs::from(plan),
            plateaus: plateaus_from_core(plan, &plateaus),
            refusal: None,
            warnings: vec!["a warning of the session".into()],
            plan_reason: Some("recognised".into()),
        }
    }

    /// The member names of `interface` in [`JOINT_TYPESCRIPT`].
    fn members(interface: &str) -> BTreeSet<String> {
        let start = JOINT_TYPESCRIPT.find(&format!("export interface {interface} {{")).unwrap();
        let body = &JOINT_TYPESCRIPT[start..];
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
        let given = [source("run.csv", &centrifuge12(), 1), source("tumble.csv", &tumble6(), 2)];
        let fit = joint_fit(&given, &SolveOptionsJs::default()).unwrap();
        let json = serde_json::to_value(&fit).unwrap();
        assert_eq!(keys(&json), members("JointFit"));
        assert_eq!(keys(&json["sources"][0]), members("JointSourceFit"));
        assert_eq!(keys(&serde_json::to_value(&given[0]).unwrap()), members("JointSource"));
        // The session's warnings lead the fit's; the files are in the CLI's words.
        assert_eq!(fit.solution.warnings[0], "a warning of the session");
        assert_eq!(fit.files[1], "tumble.csv (plan tumble6 recognised: recognised)");
        assert!(fit.calibration_json.contains("\"plan_choice\""));
    }

    #[test]
    fn a_refused_file_is_named_first() {
        let mut given = vec![source("run.csv", &centrifuge12(), 1), source("tumble.csv", &tumble6(), 2)];
        given[1].refusal = Some("does not fit".into());
        assert_eq!(joint_fit(&given, &SolveOptionsJs::default()).unwrap_err(), "tumble.csv: does not fit");
        given[1].refusal = None;
        given.truncate(1);
        given.push(JointSourceJs {
            plan: PlanJs::from(&accelcal::plan::preset("free").unwrap()),
            plateaus: vec![],
            ..source("hand.csv", &tumble6(), 3)
        });
        let error = joint_fit(&given, &SolveOptionsJs::default()).unwrap_err();
        assert!(
            error.starts_with("joint fit of run.csv, hand.csv: ") && error.contains("free plan"),
            "{error}"
        );
    }
}
