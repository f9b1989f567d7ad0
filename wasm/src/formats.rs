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

/// The calibration in imucal's JSON layout; given the record's JSON, a thermal record is refused
/// (imucal's layout has no temperature terms).
#[wasm_bindgen(js_name = imucalToJson)]
pub fn imucal_to_json(
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
    record: Option<String>,
) -> Result<String, JsError> {
    let (calibration, extras) = crate::api::calibration_and_extras(calibration, record)?;
    imucal_json::write_imucal_json_of(&calibration, &extras).map_err(js_error)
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

/// What [`sniff_input`] found.
#[derive(Debug, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct SniffedJs {
    /// The core's machine name: raw-log, labelled-log, imucal-session, plateau-table, calibration-json,
    /// imucal-json or plan-toml.
    pub kind: String,
    pub description: String,
    /// The label column of a labelled log (given, or `part` for imucal's session).
    pub label: Option<String>,
}

/// The core's decision ([`accelcal::formats::sniff::sniff`]), as the page takes it.
pub fn sniffed(name: &str, head: &[u8], label: Option<&str>) -> accelcal::Result<SniffedJs> {
    let found = accelcal::formats::sniff::sniff(name, head, label)?;
    Ok(SniffedJs {
        kind: found.kind.name().to_string(),
        description: found.kind.describe().to_string(),
        label: found.label,
    })
}

/// What a dropped file is, from its name and first bytes (up to 64 KiB): the CLI's decision.
#[wasm_bindgen(js_name = sniffInput, unchecked_return_type = "Sniffed")]
pub fn sniff_input(name: &str, head: &[u8], label: Option<String>) -> Result<JsValue, JsError> {
    to_js(&sniffed(name, head, label.as_deref()).map_err(js_error)?)
}

/// The plan a plateau table's position labels name (`x_p`… → tumble6, `3@20` → centrifuge12), and
/// why, as the CLI recognises it; `centrifuge` is the centrifuge plan to take (the page's current one).
#[wasm_bindgen(js_name = recognisePlateauTable, unchecked_return_type = "PlanChoice")]
pub fn recognise_plateau_table(
    text: &str,
    #[wasm_bindgen(unchecked_param_type = "Plan")] centrifuge: JsValue,
) -> Result<JsValue, JsError> {
    let candidates = accelcal::recognise::Candidates::around(&read_plan(centrifuge)?);
    let labels = accelcal::formats::sniff::plateau_table_labels(text);
    let choice = accelcal::recognise::recognise_labels(&labels, &candidates).map_err(js_error)?;
    to_js(&crate::session::PlanChoiceJs { plan: PlanJs::from(&choice.plan), reason: choice.reason })
}

#[cfg(test)]
mod tests {
    /// The core's shared sniffing cases give the same kinds across the boundary.
    #[test]
    fn the_page_sniffs_as_the_core_does() {
        let cases: Vec<serde_json::Value> =
            serde_json::from_str(include_str!("../../tests/data/sniff.json")).unwrap();
        for case in &cases {
            let text = case["text"].as_str().unwrap();
            let found =
                super::sniffed(case["name"].as_str().unwrap(), text.as_bytes(), case["label"].as_str());
            assert_eq!(
                found.ok().map(|s| s.kind),
                case["kind"].as_str().map(String::from),
                "{}",
                case["what"]
            );
        }
    }
}
