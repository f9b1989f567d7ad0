//! Evaluation and exports: Table 4 style comparison, plateau CSV, C header, permalinks.

use crate::api::{plateaus_to_js, read_calibration, read_plan, read_plateaus};
use crate::boundary::CalibrationJs;
use crate::{from_js, js_error, to_js};
use accelcal::Vec3;
use accelcal::evaluate::evaluate as evaluate_core;
use accelcal::export::c_header::write_c_header_of;
use accelcal::formats::calibration_json::{read_calibration_record, write_calibration_record};
use accelcal::formats::permalink::{
    decode_permalink, decode_permalink_record, encode_permalink, encode_permalink_record,
};
use accelcal::formats::plateau_csv::{read_plateau_csv, write_plateau_csv};
use serde::Serialize;
use wasm_bindgen::prelude::*;

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct EvaluationErrorJs {
    /// Error on the active (radial) axis, as Table 4 reports it; the largest component without one.
    absolute: f64,
    error: Vec3,
    compensated: Vec3,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct EvaluationRowJs {
    label: String,
    position: usize,
    set_g: f64,
    active_axis: Option<usize>,
    input: Vec3,
    errors: Vec<EvaluationErrorJs>,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct EvaluationSummaryJs {
    max_absolute: f64,
    rms_absolute: f64,
    max: Vec3,
    rms: Vec3,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct EvaluationJs {
    rows: Vec<EvaluationRowJs>,
    summaries: Vec<EvaluationSummaryJs>,
}

/// Evaluates calibrations on one plateau table (the paper's Table 4).
#[wasm_bindgen(unchecked_return_type = "Evaluation")]
pub fn evaluate(
    #[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Plateau[]")] plateaus: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Calibration[]")] calibrations: JsValue,
) -> Result<JsValue, JsError> {
    let plan = read_plan(plan)?;
    let plateaus = read_plateaus(&plan, plateaus)?;
    let calibrations: Vec<CalibrationJs> = from_js("calibrations", calibrations)?;
    let calibrations =
        calibrations.iter().map(|c| c.to_core().map_err(js_error)).collect::<Result<Vec<_>, _>>()?;
    let references: Vec<_> = calibrations.iter().collect();
    let evaluation = evaluate_core(&plan, &plateaus, &references).map_err(js_error)?;
    let rows = evaluation
        .rows
        .iter()
        .map(|row| EvaluationRowJs {
            label: plan.positions.get(row.position).map(|p| p.label.clone()).unwrap_or_default(),
            position: row.position,
            set_g: row.set_g,
            active_axis: row.active_axis,
            input: row.input,
            errors: (row.error.iter().zip(&row.compensated).enumerate())
                .map(|(k, (error, compensated))| EvaluationErrorJs {
                    absolute: row.headline(k),
                    error: *error,
                    compensated: *compensated,
                })
                .collect(),
        })
        .collect();
    let summaries = evaluation
        .summaries
        .iter()
        .map(|s| {
            let (max_absolute, rms_absolute) = s.headline();
            EvaluationSummaryJs { max_absolute, rms_absolute, max: s.max, rms: s.rms }
        })
        .collect();
    to_js(&EvaluationJs { rows, summaries })
}

/// Reads a plateau table (CSV bytes) for the plan.
#[wasm_bindgen(js_name = readPlateauCsv, unchecked_return_type = "Plateau[]")]
pub fn read_plateau_table(
    bytes: &[u8],
    #[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue,
) -> Result<JsValue, JsError> {
    let plan = read_plan(plan)?;
    let plateaus = read_plateau_csv(bytes, &plan).map_err(js_error)?;
    plateaus_to_js(&plan, &plateaus)
}

/// The plateau table as CSV text.
#[wasm_bindgen(js_name = writePlateauCsv)]
pub fn write_plateau_table(
    #[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Plateau[]")] plateaus: JsValue,
) -> Result<String, JsError> {
    let plan = read_plan(plan)?;
    let plateaus = read_plateaus(&plan, plateaus)?;
    Ok(write_plateau_csv(&plan, &plateaus))
}

/// A C header with the bias, K and K⁻¹ as `static const double` arrays; given the record's JSON, the
/// core's header of the record (a thermal record's polynomials, never its one-temperature model).
#[wasm_bindgen(js_name = cHeader)]
pub fn c_header(
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
    record: Option<String>,
) -> Result<String, JsError> {
    let (calibration, extras) = crate::api::calibration_and_extras(calibration, record)?;
    write_c_header_of(&calibration, &extras).map_err(js_error)
}
/// The calibration packed for a URL fragment (without the `#`).
#[wasm_bindgen(js_name = permalinkEncode)]
pub fn permalink_encode(
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
) -> Result<String, JsError> {
    Ok(encode_permalink(&read_calibration(calibration)?))
}

/// Unpacks a URL fragment (with or without the `#`); rejects oversized or malformed ones with a message.
#[wasm_bindgen(js_name = permalinkDecode, unchecked_return_type = "Calibration")]
pub fn permalink_decode(fragment: &str) -> Result<JsValue, JsError> {
    let calibration = decode_permalink(fragment.strip_prefix('#').unwrap_or(fragment)).map_err(js_error)?;
    to_js(&CalibrationJs::from(&calibration))
}

/// A whole version 2 calibration record (its JSON text, with the budget, meta and plateaus) packed
/// for a URL fragment, so that a shared link carries what the certificate states.
#[wasm_bindgen(js_name = permalinkEncodeRecord)]
pub fn permalink_encode_record(json: &str) -> Result<String, JsError> {
    let (calibration, extras) = read_calibration_record(json).map_err(js_error)?;
    Ok(encode_permalink_record(&calibration, &extras))
}

/// The record in a URL fragment, as calibration JSON text (version 2, with its budget when it has one).
#[wasm_bindgen(js_name = permalinkDecodeRecord)]
pub fn permalink_decode_record(fragment: &str) -> Result<String, JsError> {
    let (calibration, extras) =
        decode_permalink_record(fragment.strip_prefix('#').unwrap_or(fragment)).map_err(js_error)?;
    Ok(write_calibration_record(&calibration, &extras))
}
