//! The uncertainty budget and the certificate for the page (issue 9). Plans come as TOML text, so
//! that the `[rig.uncertainty]` table travels with them; calibrations as version 2 JSON text.

use crate::api::read_plateaus;
use crate::boundary::SolveOptionsJs;
use crate::{from_js, js_error, to_js};
use accelcal::export::certificate::{Sha256Stream, certificate, sha256_hex};
use accelcal::export::svg::reading_uncertainty::reading_uncertainty_svg;
use accelcal::formats::calibration_json::{
    CalibrationExtras, read_calibration_record, write_calibration_record,
};
use accelcal::formats::plan_toml::read_plan_toml;
use accelcal::uncertainty::{TYPE_A_ONLY, budget, calibrated_range};
use serde::Serialize;
use std::collections::BTreeMap;
use wasm_bindgen::prelude::*;

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct BudgetedJs {
    /// The version 2 calibration JSON: combined uncertainty, covariance, budget, meta, plateaus.
    calibration_json: String,
    /// What the uncertainties cover; "type A only: ..." when the plan states no tolerances.
    scope: String,
    notes: Vec<String>,
    warnings: Vec<String>,
}

/// Calibrates and makes the uncertainty budget from the plan's `[rig.uncertainty]`.
#[wasm_bindgen(js_name = calibrateWithBudget, unchecked_return_type = "Budgeted")]
pub fn calibrate_with_budget(
    plan_toml: &str,
    #[wasm_bindgen(unchecked_param_type = "Plateau[]")] plateaus: JsValue,
    #[wasm_bindgen(unchecked_param_type = "SolveOptions")] options: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Record<string, string>")] meta: JsValue,
    source_sha256: Option<String>,
) -> Result<JsValue, JsError> {
    let plan = read_plan_toml(plan_toml).map_err(|e| js_error(format!("plan: {e}")))?;
    let plateaus = read_plateaus(&plan, plateaus)?;
    let options: SolveOptionsJs = from_js("options", options)?;
    let options = options.to_core().map_err(js_error)?;
    let meta: BTreeMap<String, String> = from_js("meta", meta)?;
    let solution = accelcal::solve::calibrate(&plan, &plateaus, &options).map_err(js_error)?;
    let mut calibration = solution.calibration.clone();
    let mut warnings = solution.warnings.clone();
    let mut extras = CalibrationExtras { meta, source_sha256, ..CalibrationExtras::default() };
    match budget(&plan, &plateaus, &solution, &options) {
        Ok(b) => {
            calibration.uncertainty = Some(b.as_uncertainty());
            extras.budget = Some(b);
        }
        Err(error) => warnings.push(format!("no uncertainty budget: {error}")),
    }
    extras.plateaus = plateaus
        .iter()
        .enumerate()
        .filter(|(i, _)| {
            !solution.saturated.contains(i) && !calibration.fit.excluded.iter().any(|e| e.plateau == *i)
        })
        .map(|(_, p)| p.clone())
        .collect();
    let scope = extras.budget.as_ref().map_or(TYPE_A_ONLY.to_string(), |b| b.scope.statement());
    let notes = extras.budget.as_ref().map(|b| b.notes.clone()).unwrap_or_default();
    to_js(&BudgetedJs {
        calibration_json: write_calibration_record(&calibration, &extras),
        scope,
        notes,
        warnings,
    })
}

/// The certificate (HTML) of a version 2 calibration JSON; `meta` adds to (and replaces) its meta.
#[wasm_bindgen(js_name = certificateHtml)]
pub fn certificate_html(
    calibration_json: &str,
    #[wasm_bindgen(unchecked_param_type = "Record<string, string>")] meta: JsValue,
) -> Result<String, JsError> {
    let (calibration, mut extras) = read_calibration_record(calibration_json).map_err(js_error)?;
    let meta: BTreeMap<String, String> = from_js("meta", meta)?;
    extras.meta.extend(meta);
    certificate(&calibration, &extras).map_err(js_error)
}

/// The compensated-reading uncertainty plot (SVG) of a version 2 calibration JSON with a budget.
#[wasm_bindgen(js_name = readingUncertaintySvg)]
pub fn reading_uncertainty_plot(calibration_json: &str, width: u32, height: u32) -> Result<String, JsError> {
    let (calibration, extras) = read_calibration_record(calibration_json).map_err(js_error)?;
    let budget = extras.budget.ok_or_else(|| js_error("the calibration carries no uncertainty budget"))?;
    reading_uncertainty_svg(
        &calibration.model,
        &budget.covariance,
        calibrated_range(&calibration.plan),
        &budget.scope.statement(),
        width,
        height,
    )
    .map_err(js_error)
}

/// SHA-256 (hex) of some bytes.
#[wasm_bindgen(js_name = sha256Hex)]
pub fn sha256_of(bytes: &[u8]) -> String {
    sha256_hex(bytes)
}

/// SHA-256 over a file read in slices (the worker feeds it `File.slice`s).
#[wasm_bindgen]
#[derive(Debug, Default)]
pub struct Sha256Hasher {
    inner: Option<Sha256Stream>,
}

#[wasm_bindgen]
impl Sha256Hasher {
    #[wasm_bindgen(constructor)]
    pub fn new() -> Sha256Hasher {
        Sha256Hasher { inner: Some(Sha256Stream::new()) }
    }

    pub fn update(&mut self, bytes: &[u8]) {
        if let Some(stream) = self.inner.as_mut() {
            stream.update(bytes);
        }
    }

    /// The hex digest; the hasher is spent afterwards (a second call throws).
    pub fn finish(&mut self) -> Result<String, JsError> {
        self.inner
            .take()
            .map(Sha256Stream::finish)
            .ok_or_else(|| js_error("this hasher has already finished"))
    }
}

#[wasm_bindgen(typescript_custom_section)]
pub const BUDGET_TYPESCRIPT: &'static str = r#"
export interface Budgeted {
  calibrationJson: string;
  scope: string;
  notes: string[];
  warnings: string[];
}
"#;
