//! Plots as SVG text, drawn by the core (plotters with an embedded font), and the HTML report.
//!
//! The page shows the SVG through `<img>` from a `blob:` URL, so nothing inside it can run; the core
//! escapes every text it writes into the SVG in any case.

use crate::api::{read_calibration, read_plan, read_plateaus};
use crate::boundary::{CalibrationJs, PlateauJs};
use crate::{from_js, js_error};
use accelcal::evaluate::evaluate;
use accelcal::export::html_report::{Report, html_report};
use accelcal::export::svg::{
    self, EnvelopeTrace, ErrorComparison, ErrorRow, PlateauMark, PlotSize, TimeSeries,
};
use accelcal::solve::{Calibration, PlateauResidual};
use accelcal::{Error, Plan, Plateau, Vec3};
use js_sys::{Float64Array, Reflect};
use serde::Deserialize;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// Samples kept at most from a preview series.
const MAX_SERIES: usize = 200_000;

fn size() -> PlotSize {
    PlotSize { width: 960, height: 600 }
}

fn get(value: &JsValue, key: &str) -> Result<JsValue, JsError> {
    Reflect::get(value, &JsValue::from_str(key)).map_err(|_| js_error(format!("missing {key}")))
}

/// A `Float64Array` member (or one of an array of three), copied out.
fn floats(value: &JsValue, what: &str) -> Result<Vec<f64>, JsError> {
    let array: Float64Array =
        value.clone().dyn_into().map_err(|_| js_error(format!("{what} must be a Float64Array")))?;
    if array.length() as usize > MAX_SERIES {
        return Err(js_error(format!("{what} has more than {MAX_SERIES} values")));
    }
    Ok(array.to_vec())
}

fn three(value: &JsValue, what: &str) -> Result<[Vec<f64>; 3], JsError> {
    let mut out: [Vec<f64>; 3] = Default::default();
    for (axis, slot) in out.iter_mut().enumerate() {
        let item =
            Reflect::get_u32(value, axis as u32).map_err(|_| js_error(format!("{what}[{axis}] missing")))?;
        *slot = floats(&item, &format!("{what}[{axis}]"))?;
    }
    Ok(out)
}

fn residuals_from(value: JsValue, plateaus: usize) -> Result<Option<Vec<PlateauResidual>>, JsError> {
    if value.is_null() || value.is_undefined() {
        return Ok(None);
    }
    #[derive(Deserialize)]
    #[serde(rename_all = "camelCase")]
    struct ResidualIn {
        plateau: usize,
        residual: Vec3,
        #[serde(default)]
        normalized: Option<Vec3>,
    }
    let list: Vec<ResidualIn> = from_js("residuals", value)?;
    let mut out = Vec::with_capacity(list.len());
    for r in list {
        if r.plateau >= plateaus {
            return Err(js_error(format!("a residual names plateau {} of {plateaus}", r.plateau)));
        }
        out.push(PlateauResidual { plateau: r.plateau, residual: r.residual, normalized: r.normalized });
    }
    Ok(Some(out))
}

/// Residuals of a calibration's model on plateaus (mean minus prediction at each element's input).
fn model_residuals(plan: &Plan, plateaus: &[Plateau], calibration: &Calibration) -> Vec<PlateauResidual> {
    plateaus
        .iter()
        .enumerate()
        .filter_map(|(index, p)| {
            plan.positions.get(p.position)?;
            let predicted = calibration.model.output_per_element(&plan.plateau_inputs(p));
            let residual = [p.mean[0] - predicted[0], p.mean[1] - predicted[1], p.mean[2] - predicted[2]];
            Some(PlateauResidual { plateau: index, residual, normalized: None })
        })
        .collect()
}

/// Output against input per axis with the fit and its residuals.
#[wasm_bindgen(js_name = plotFit)]
pub fn plot_fit(
    #[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Plateau[]")] plateaus: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
    #[wasm_bindgen(unchecked_param_type = "PlateauResidual[] | null")] residuals: JsValue,
) -> Result<String, JsError> {
    let plan = read_plan(plan)?;
    let plateaus = read_plateaus(&plan, plateaus)?;
    let calibration = read_calibration(calibration)?;
    let residuals = residuals_from(residuals, plateaus.len())?;
    svg::output_vs_input(&plan, &plateaus, &calibration, residuals.as_deref(), size()).map_err(js_error)
}

/// Residual per plateau, grouped by position.
#[wasm_bindgen(js_name = plotResiduals)]
pub fn plot_residuals(
    #[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Plateau[]")] plateaus: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
    #[wasm_bindgen(unchecked_param_type = "PlateauResidual[] | null")] residuals: JsValue,
) -> Result<String, JsError> {
    let plan = read_plan(plan)?;
    let plateaus = read_plateaus(&plan, plateaus)?;
    let calibration = read_calibration(calibration)?;
    let residuals = match residuals_from(residuals, plateaus.len())? {
        Some(r) => r,
        None => model_residuals(&plan, &plateaus, &calibration),
    };
    svg::residual_per_plateau(&plan, &plateaus, &residuals, &calibration.output_unit, size())
        .map_err(js_error)
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
struct DetectedIn {
    start: f64,
    end: f64,
    #[serde(default)]
    start_time_s: Option<f64>,
    #[serde(default)]
    end_time_s: Option<f64>,
    #[serde(default)]
    position: Option<usize>,
    #[serde(default)]
    set_g: Option<f64>,
    #[serde(default)]
    label: Option<String>,
}

fn envelope_trace(raw: &JsValue, output_unit: &str) -> Result<Option<EnvelopeTrace>, JsError> {
    let envelope = get(raw, "envelope")?;
    if envelope.is_null() || envelope.is_undefined() {
        return Ok(None);
    }
    let x = floats(&get(&envelope, "time")?, "envelope.time")?;
    let seconds = get(&envelope, "timeIsSeconds")?.as_bool().unwrap_or(false);
    let min = three(&get(&envelope, "min")?, "envelope.min")?;
    let max = three(&get(&envelope, "max")?, "envelope.max")?;
    if min.iter().chain(max.iter()).any(|c| c.len() != x.len()) {
        return Err(js_error(Error::data("the envelope's channels differ in length")));
    }
    let detected: Vec<DetectedIn> = from_js("detected plateaus", get(raw, "detected")?)?;
    let marks = detected
        .iter()
        .map(|d| {
            let (start, end) = match (seconds, d.start_time_s, d.end_time_s) {
                (true, Some(a), Some(b)) => (a, b),
                _ => (d.start, d.end),
            };
            let label = match (&d.label, d.set_g) {
                (Some(label), Some(set)) => format!("{label} · {set} g"),
                _ => "extra".to_string(),
            };
            PlateauMark { start, end, label, assigned: d.position.is_some() }
        })
        .collect();
    Ok(Some(EnvelopeTrace {
        x,
        min,
        max,
        x_label: if seconds { "time (s)".to_string() } else { "sample".to_string() },
        output_unit: output_unit.to_string(),
        marks,
    }))
}

/// The channels' envelope with the detected plateaus shaded and labelled.
#[wasm_bindgen(js_name = plotDetection)]
pub fn plot_detection(
    #[wasm_bindgen(unchecked_param_type = "RawResult")] raw: JsValue,
    unit: &str,
) -> Result<String, JsError> {
    let trace = envelope_trace(&raw, unit)?
        .ok_or_else(|| js_error("this log has no envelope (a labelled log is not scanned for plateaus)"))?;
    svg::envelope(&trace, size()).map_err(js_error)
}

fn time_series(preview: &JsValue, calibration: &Calibration) -> Result<TimeSeries, JsError> {
    let time = floats(&get(preview, "time")?, "preview.time")?;
    let raw = three(&get(preview, "channels")?, "preview.channels")?;
    if raw.iter().any(|c| c.len() != time.len()) {
        return Err(js_error(Error::data("the preview's channels differ in length")));
    }
    let inverse = calibration.model.inverse_matrix().map_err(js_error)?;
    let mut compensated: [Vec<f64>; 3] = Default::default();
    for ((x, y), z) in raw[0].iter().zip(&raw[1]).zip(&raw[2]) {
        let u = [*x, *y, *z];
        let a = calibration.model.compensate_with_inverse(&inverse, u).unwrap_or([f64::NAN; 3]);
        for axis in 0..3 {
            compensated[axis].push(a[axis]);
        }
    }
    Ok(TimeSeries {
        time,
        raw,
        compensated,
        output_unit: calibration.output_unit.clone(),
        time_label: "time (s)".to_string(),
    })
}

/// Raw output and compensated acceleration over time (after the paper's Fig. 4).
#[wasm_bindgen(js_name = plotTimeSeries)]
pub fn plot_time_series(
    #[wasm_bindgen(unchecked_param_type = "Preview")] preview: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
) -> Result<String, JsError> {
    let calibration = read_calibration(calibration)?;
    svg::raw_vs_compensated(&time_series(&preview, &calibration)?, size()).map_err(js_error)
}

fn comparison(
    plan: &Plan,
    plateaus: &[Plateau],
    calibrations: &[Calibration],
    names: Vec<String>,
) -> Result<ErrorComparison, JsError> {
    let references: Vec<&Calibration> = calibrations.iter().collect();
    let evaluation = evaluate(plan, plateaus, &references).map_err(js_error)?;
    let rows = evaluation
        .rows
        .iter()
        .map(|row| {
            let axis = row.main_axis();
            ErrorRow {
                axis,
                input_g: row.input.get(axis).copied().unwrap_or(0.0),
                abs_error_g: row.error.iter().map(|e| e.get(axis).copied().unwrap_or(f64::NAN)).collect(),
            }
        })
        .collect();
    Ok(ErrorComparison { calibrations: names, rows })
}

fn read_calibrations(value: JsValue) -> Result<Vec<Calibration>, JsError> {
    let list: Vec<CalibrationJs> = from_js("calibrations", value)?;
    list.iter().map(|c| c.to_core().map_err(js_error)).collect()
}

/// Absolute error per input for several calibrations, grouped bars (the paper's Table 4).
#[wasm_bindgen(js_name = plotComparison)]
pub fn plot_comparison(
    #[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Plateau[]")] plateaus: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Calibration[]")] calibrations: JsValue,
    names: Vec<String>,
) -> Result<String, JsError> {
    let plan = read_plan(plan)?;
    let plateaus = read_plateaus(&plan, plateaus)?;
    let calibrations = read_calibrations(calibrations)?;
    if names.len() != calibrations.len() {
        return Err(js_error(Error::invalid("names", "one name per calibration")));
    }
    // Wide: three panels of up to sixteen labelled groups each.
    let wide = PlotSize { width: 1400, height: 640 };
    svg::error_comparison(&comparison(&plan, &plateaus, &calibrations, names)?, wide).map_err(js_error)
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct ReportIn {
    calibration: CalibrationJs,
    #[serde(default)]
    title: String,
    #[serde(default)]
    plateaus: Vec<PlateauJs>,
    #[serde(default)]
    warnings: Vec<String>,
    #[serde(default)]
    files: Vec<String>,
    #[serde(default)]
    compare: Option<CompareIn>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct CompareIn {
    plan: crate::boundary::PlanJs,
    plateaus: Vec<PlateauJs>,
    calibrations: Vec<CalibrationJs>,
    names: Vec<String>,
}

/// A self-contained HTML report (parameters, tables, plots, the calibration JSON embedded).
///
/// `raw` (optional) adds the detection plot and the raw-versus-compensated plot.
#[wasm_bindgen(js_name = htmlReport)]
pub fn html_report_js(
    #[wasm_bindgen(unchecked_param_type = "ReportOptions")] options: JsValue,
    #[wasm_bindgen(unchecked_param_type = "RawResult | null")] raw: JsValue,
    #[wasm_bindgen(unchecked_param_type = "PlateauResidual[] | null")] residuals: JsValue,
) -> Result<String, JsError> {
    let options: ReportIn = from_js("report options", options)?;
    let calibration = options.calibration.to_core().map_err(js_error)?;
    let plateaus =
        crate::boundary::plateaus_to_core(&calibration.plan, &options.plateaus).map_err(js_error)?;
    let residuals = residuals_from(residuals, plateaus.len())?;
    let comparison = match options.compare {
        Some(c) => {
            let plan = c.plan.to_core().map_err(js_error)?;
            let plateaus = crate::boundary::plateaus_to_core(&plan, &c.plateaus).map_err(js_error)?;
            let calibrations = c
                .calibrations
                .iter()
                .map(|x| x.to_core().map_err(js_error))
                .collect::<Result<Vec<_>, _>>()?;
            if c.names.len() != calibrations.len() {
                return Err(js_error(Error::invalid("names", "one name per calibration")));
            }
            Some(comparison(&plan, &plateaus, &calibrations, c.names)?)
        }
        None => None,
    };
    let (envelope, series) = if raw.is_null() || raw.is_undefined() {
        (None, None)
    } else {
        let envelope = envelope_trace(&raw, &calibration.output_unit)?;
        let preview = get(&raw, "preview")?;
        let series = if preview.is_object() { Some(time_series(&preview, &calibration)?) } else { None };
        (envelope, series)
    };
    let mut report = Report::new(&calibration);
    report.title = &options.title;
    report.plateaus = &plateaus;
    report.residuals = residuals.as_deref();
    report.warnings = &options.warnings;
    report.files = &options.files;
    report.comparison = comparison.as_ref();
    report.envelope = envelope.as_ref();
    report.time_series = series.as_ref();
    html_report(&report).map_err(js_error)
}
