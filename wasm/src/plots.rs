//! Plots as SVG text, drawn by the core (plotters with an embedded font), the HTML report, and the
//! parameter rows the page's tables show.
//!
//! Every plot input is made by the core's adapters (`accelcal::export::svg`); this module only reads
//! the arguments. A raw log's plot inputs (the envelope with its plateaus marked, the preview samples)
//! are kept in a [`LogViews`] handle: the worker's session packs them once ([`LogViews::pack`], a
//! `Uint8Array` in the `RawResult`), the page opens them once into the handle, and `plotDetection`,
//! `plotTimeSeries` and `htmlReport` take the handle.
//!
//! The page shows the SVG through `<img>` from a `blob:` URL, so nothing inside it can run; the core
//! escapes every text it writes into the SVG in any case.

use crate::api::{read_calibration, read_plan, read_plateaus};
use crate::boundary::{CalibrationJs, PlateauJs};
use crate::{from_js, js_error, to_js};
use accelcal::evaluate::evaluate;
use accelcal::export::html_report::{Report, html_report};
use accelcal::export::parameters::parameter_rows;
use accelcal::export::svg::{self, ErrorComparison, PlotSize};
use accelcal::solve::{Calibration, PlateauResidual, model_residuals};
use accelcal::{Plan, Plateau, Vec3};
use serde::{Deserialize, Serialize};
use wasm_bindgen::prelude::*;

#[wasm_bindgen(typescript_custom_section)]
pub const PLOTS_TYPESCRIPT: &'static str = include_str!("../ts/plots.d.ts");

fn size() -> PlotSize {
    PlotSize { width: 960, height: 600 }
}

/// The core's views of one log ([`accelcal::export::views::LogViews`]), opened once by the page.
#[wasm_bindgen]
#[derive(Debug, Clone, PartialEq)]
pub struct LogViews {
    inner: accelcal::export::views::LogViews,
}

#[wasm_bindgen]
impl LogViews {
    /// Opens the packed views of a `RawResult` (its `views` bytes); throws on bytes this module did not
    /// write.
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8]) -> Result<LogViews, JsError> {
        Ok(LogViews { inner: accelcal::export::views::LogViews::unpack(bytes).map_err(js_error)? })
    }

    /// True when the log was scanned for plateaus (a raw log), so there is a detection plot.
    #[wasm_bindgen(getter, js_name = hasEnvelope)]
    pub fn has_envelope(&self) -> bool {
        self.inner.has_envelope()
    }

    /// Samples in the preview.
    #[wasm_bindgen(getter, js_name = previewLength)]
    pub fn preview_length(&self) -> usize {
        self.inner.preview_x.len()
    }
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

/// What the fit plots read: the plan, its plateau table, the calibration and the solver's residuals
/// (none when not given).
type FitInputs = (Plan, Vec<Plateau>, Calibration, Option<Vec<PlateauResidual>>);

fn fit_inputs(
    plan: JsValue,
    plateaus: JsValue,
    calibration: JsValue,
    residuals: JsValue,
) -> Result<FitInputs, JsError> {
    let plan = read_plan(plan)?;
    let plateaus = read_plateaus(&plan, plateaus)?;
    let calibration = read_calibration(calibration)?;
    let residuals = residuals_from(residuals, plateaus.len())?;
    Ok((plan, plateaus, calibration, residuals))
}

/// Output against input per axis with the fit and its residuals.
#[wasm_bindgen(js_name = plotFit)]
pub fn plot_fit(
    #[wasm_bindgen(unchecked_param_type = "Plan")] plan: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Plateau[]")] plateaus: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
    #[wasm_bindgen(unchecked_param_type = "PlateauResidual[] | null")] residuals: JsValue,
) -> Result<String, JsError> {
    let (plan, plateaus, calibration, residuals) = fit_inputs(plan, plateaus, calibration, residuals)?;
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
    let (plan, plateaus, calibration, residuals) = fit_inputs(plan, plateaus, calibration, residuals)?;
    let residuals = residuals.unwrap_or_else(|| model_residuals(&plan, &calibration.model, &plateaus));
    svg::residual_per_plateau(&plan, &plateaus, &residuals, &calibration.output_unit, size())
        .map_err(js_error)
}

/// The channels' envelope with the detected plateaus shaded and labelled.
#[wasm_bindgen(js_name = plotDetection)]
pub fn plot_detection(views: &LogViews, unit: &str) -> Result<String, JsError> {
    svg::envelope(&views.inner.trace(unit).map_err(js_error)?, size()).map_err(js_error)
}

/// Raw output and compensated acceleration over time (after the paper's Fig. 4).
#[wasm_bindgen(js_name = plotTimeSeries)]
pub fn plot_time_series(
    views: &LogViews,
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
) -> Result<String, JsError> {
    let calibration = read_calibration(calibration)?;
    svg::raw_vs_compensated(&views.inner.time_series(&calibration).map_err(js_error)?, size())
        .map_err(js_error)
}

/// The gravity directions of the plateaus on equal-area discs, for a gravity-field plan (tumble6,
/// free); `undefined` for a centrifuge plan. The same plot as the CLI's report.
#[wasm_bindgen(js_name = plotOrientation)]
pub fn plot_orientation(
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Plateau[]")] plateaus: JsValue,
) -> Result<Option<String>, JsError> {
    let calibration = read_calibration(calibration)?;
    let plateaus = read_plateaus(&calibration.plan, plateaus)?;
    match svg::gravity_directions(&calibration, &plateaus) {
        Some(directions) => svg::orientation_plot(&directions, size()).map(Some).map_err(js_error),
        None => Ok(None),
    }
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct ParameterRowJs {
    group: &'static str,
    name: String,
    output: usize,
    value: f64,
    sigma: Option<f64>,
    unit: String,
    value_text: String,
    sigma_text: String,
}

/// The calibration's parameters in the paper's order with the CLI's and the report's text.
#[wasm_bindgen(js_name = parameterRows, unchecked_return_type = "ParameterRow[]")]
pub fn parameter_rows_js(
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
) -> Result<JsValue, JsError> {
    let calibration = read_calibration(calibration)?;
    let rows: Vec<ParameterRowJs> = parameter_rows(&calibration)
        .into_iter()
        .map(|r| ParameterRowJs {
            group: r.group.name(),
            name: r.name,
            output: r.output,
            value: r.value,
            sigma: r.sigma.filter(|s| s.is_finite()),
            unit: r.unit,
            value_text: r.value_text,
            sigma_text: r.sigma_text,
        })
        .collect();
    to_js(&rows)
}

/// The core's Table 4 rows of several calibrations on one plateau table.
fn comparison(
    plan: &Plan,
    plateaus: &[Plateau],
    calibrations: &[Calibration],
    names: &[String],
) -> Result<ErrorComparison, JsError> {
    let references: Vec<&Calibration> = calibrations.iter().collect();
    let evaluation = evaluate(plan, plateaus, &references).map_err(js_error)?;
    ErrorComparison::from_evaluation(&evaluation, names).map_err(js_error)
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
    // Wide: three panels of up to sixteen labelled groups each.
    let wide = PlotSize { width: 1400, height: 640 };
    svg::error_comparison(&comparison(&plan, &plateaus, &calibrations, &names)?, wide).map_err(js_error)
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
#[wasm_bindgen(js_name = htmlReport)]
pub fn html_report_js(
    #[wasm_bindgen(unchecked_param_type = "ReportOptions")] options: JsValue,
    #[wasm_bindgen(unchecked_param_type = "PlateauResidual[] | null")] residuals: JsValue,
) -> Result<String, JsError> {
    report_with(options, None, residuals)
}

/// The HTML report of a calibration made from a log, with the log's detection plot and its
/// raw-versus-compensated plot.
#[wasm_bindgen(js_name = htmlReportOfLog)]
pub fn html_report_of_log(
    #[wasm_bindgen(unchecked_param_type = "ReportOptions")] options: JsValue,
    views: &LogViews,
    #[wasm_bindgen(unchecked_param_type = "PlateauResidual[] | null")] residuals: JsValue,
) -> Result<String, JsError> {
    report_with(options, Some(views), residuals)
}

fn report_with(options: JsValue, views: Option<&LogViews>, residuals: JsValue) -> Result<String, JsError> {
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
            Some(comparison(&plan, &plateaus, &calibrations, &c.names)?)
        }
        None => None,
    };
    let envelope = match &views {
        Some(views) if views.has_envelope() => {
            Some(views.inner.trace(&calibration.output_unit).map_err(js_error)?)
        }
        _ => None,
    };
    let series = match &views {
        Some(views) if views.preview_length() > 0 => {
            Some(views.inner.time_series(&calibration).map_err(js_error)?)
        }
        _ => None,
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
