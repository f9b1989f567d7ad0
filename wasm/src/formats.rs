//! File formats: plans as TOML, calibrations as JSON (accelcal's and imucal's), plateau tables as CSV.

use crate::api::{read_calibration, read_plan};
use crate::boundary::{CalibrationJs, PlanJs};
use crate::{js_error, to_js};
use accelcal::formats::{calibration_json, imucal_json, plan_toml};
use wasm_bindgen::prelude::*;

/// The plan as TOML text (the CLI's `--plan` file).
#[wasm_bindgen(js_name = planToToml)]
pub fn plan_to_toml(#[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue) -> Result<String, JsError> {
    Ok(plan_toml::write_plan_toml(&read_plan(plan)?))
}

/// Reads a plan from TOML text.
#[wasm_bindgen(js_name = planFromToml, unchecked_return_type = "Plan")]
pub fn plan_from_toml(text: &str) -> Result<JsValue, JsError> {
    let plan = plan_toml::read_plan_toml(text).map_err(js_error)?;
    to_js(&PlanJs::from(&plan))
}

/// The calibration as accelcal's calibration JSON.
#[wasm_bindgen(js_name = calibrationToJson)]
pub fn calibration_to_json(
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
) -> Result<String, JsError> {
    Ok(calibration_json::write_calibration_json(&read_calibration(calibration)?))
}

/// Reads accelcal's calibration JSON.
#[wasm_bindgen(js_name = calibrationFromJson, unchecked_return_type = "Calibration")]
pub fn calibration_from_json(text: &str) -> Result<JsValue, JsError> {
    let calibration = calibration_json::read_calibration_json(text).map_err(js_error)?;
    to_js(&CalibrationJs::from(&calibration))
}

/// The calibration in imucal's JSON layout.
#[wasm_bindgen(js_name = imucalToJson)]
pub fn imucal_to_json(
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
) -> Result<String, JsError> {
    imucal_json::write_imucal_json(&read_calibration(calibration)?).map_err(js_error)
}

/// Reads imucal's calibration JSON; 1 g is the gravity of `plan` (default imucal's own, 9.81 m/s²:
/// [`imucal_json::IMUCAL_DEFAULT_GRAVITY_M_S2`]).
#[wasm_bindgen(js_name = imucalFromJson, unchecked_return_type = "Calibration")]
pub fn imucal_from_json(
    text: &str,
    #[wasm_bindgen(unchecked_param_type = "Plan | null | undefined")] plan: JsValue,
) -> Result<JsValue, JsError> {
    let gravity = if plan.is_null() || plan.is_undefined() {
        imucal_json::IMUCAL_DEFAULT_GRAVITY_M_S2
    } else {
        read_plan(plan)?.rig.gravity_m_s2()
    };
    let calibration = imucal_json::read_imucal_json(text, gravity).map_err(js_error)?;
    to_js(&CalibrationJs::from(&calibration))
}
