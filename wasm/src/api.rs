//! Functions on plans, plateau tables and calibrations.

use crate::boundary::{CalibrationJs, MethodInfoJs, PlanJs, PlateauJs, plateaus_from_core, plateaus_to_core};
use crate::{from_js, js_error, to_js};
use accelcal::plan::{PRESET_NAMES, preset};
use wasm_bindgen::prelude::*;

/// The crate version.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

/// Names of the preset plans, in the order to show them.
#[wasm_bindgen(js_name = planPresetNames)]
pub fn plan_preset_names() -> Vec<String> {
    PRESET_NAMES.iter().map(|n| n.to_string()).collect()
}

/// The solvers the core offers (`Method::ALL`), in its order: each one's name and what it does.
#[wasm_bindgen(unchecked_return_type = "MethodInfo[]")]
pub fn methods() -> Result<JsValue, JsError> {
    to_js(&accelcal::solve::Method::ALL.map(MethodInfoJs::from))
}

/// A preset plan by name.
#[wasm_bindgen(js_name = planPreset, unchecked_return_type = "Plan")]
pub fn plan_preset(name: &str) -> Result<JsValue, JsError> {
    let plan = preset(name).ok_or_else(|| {
        js_error(format!("no preset plan {name:?}; the presets are {}", PRESET_NAMES.join(", ")))
    })?;
    to_js(&PlanJs::from(&plan))
}

/// Checks a plan; returns it as the core reads it (axes normalised), or throws naming the bad value.
#[wasm_bindgen(js_name = validatePlan, unchecked_return_type = "Plan")]
pub fn validate_plan(
    #[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue,
) -> Result<JsValue, JsError> {
    let plan = read_plan(plan)?;
    to_js(&PlanJs::from(&plan))
}

/// Fits a calibration to a plateau table: the solution of the core's record (combined uncertainty,
/// every warning), as [`crate::record::calibrate_record`] gives it with the rest of the record.
#[wasm_bindgen(unchecked_return_type = "Solution")]
pub fn calibrate(
    #[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Plateau[]")] plateaus: JsValue,
    #[wasm_bindgen(unchecked_param_type = "SolveOptions")] options: JsValue,
) -> Result<JsValue, JsError> {
    let plan = read_plan(plan)?;
    let plateaus = read_plateaus(&plan, plateaus)?;
    crate::record::solution_of(accelcal::record::DataSet::table("", plan, plateaus), options)
}

/// The output unit the core guesses from a plateau table's means, and why (a raw log's guess is in
/// its `RawResult`).
#[wasm_bindgen(js_name = guessUnit, unchecked_return_type = "GuessedUnit")]
pub fn guess_unit(
    #[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Plateau[]")] plateaus: JsValue,
) -> Result<JsValue, JsError> {
    let plateaus = read_plateaus(&read_plan(plan)?, plateaus)?;
    to_js(&crate::session::GuessedUnitJs::from(accelcal::raw::unit::guess_unit(&[], None, &plateaus)))
}

pub(crate) fn read_plan(plan: JsValue) -> Result<accelcal::Plan, JsError> {
    let plan: PlanJs = from_js("plan", plan)?;
    plan.to_core().map_err(js_error)
}

pub(crate) fn read_plateaus(
    plan: &accelcal::Plan,
    plateaus: JsValue,
) -> Result<Vec<accelcal::Plateau>, JsError> {
    let plateaus: Vec<PlateauJs> = from_js("plateaus", plateaus)?;
    plateaus_to_core(plan, &plateaus).map_err(js_error)
}

pub(crate) fn read_calibration(calibration: JsValue) -> Result<accelcal::solve::Calibration, JsError> {
    let calibration: CalibrationJs = from_js("calibration", calibration)?;
    calibration.to_core().map_err(js_error)
}

/// The calibration with its record's extras: from the record's JSON when given (its calibration), else
/// the calibration alone with none.
pub(crate) fn calibration_and_extras(
    calibration: JsValue,
    record: Option<String>,
) -> Result<(accelcal::solve::Calibration, accelcal::formats::calibration_json::CalibrationExtras), JsError> {
    match record {
        Some(text) => accelcal::formats::calibration_json::read_calibration_record(&text).map_err(js_error),
        None => Ok((read_calibration(calibration)?, Default::default())),
    }
}

pub fn plateaus_to_js(plan: &accelcal::Plan, plateaus: &[accelcal::Plateau]) -> Result<JsValue, JsError> {
    to_js(&plateaus_from_core(plan, plateaus))
}

/// A published calibration as a calibration object: "table3" is the gravity-field calibration of
/// Zhang et al. (2022), Table 3, on the six-position plan; "table2" their centrifuge result, Table 2.
#[wasm_bindgen(js_name = paperCalibration, unchecked_return_type = "Calibration")]
pub fn paper_calibration(name: &str) -> Result<JsValue, JsError> {
    let calibration = accelcal::simulate::plateaus::paper_calibration(name).map_err(js_error)?;
    to_js(&CalibrationJs::from(&calibration))
}

/// How the calibration's frame was fixed (the hand-held ellipsoid fit: imu_tk's gauge), or null for
/// a fit that determines every parameter; the page shows it beside the parameters, as the CLI does.
#[wasm_bindgen(js_name = calibrationGauge)]
pub fn calibration_gauge(
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
) -> Result<Option<String>, JsError> {
    Ok(read_calibration(calibration)?.gauge().map(str::to_string))
}
