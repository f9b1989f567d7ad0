//! The figures as SVG text, drawn by the core from its one figure list
//! ([`accelcal::export::figures`]), the HTML report, and the parameter rows the page's tables show.
//!
//! `figures` gives the page the list (id, caption, SVG) that the CLI's report and the certificate
//! take, so the page shows what they show. A raw log's plot inputs (the envelope with its plateaus
//! marked, the preview samples) are kept in a [`LogViews`] handle: the worker's session packs them
//! once ([`LogViews::pack`], a `Uint8Array` in the `RawResult`), the page opens them once into the
//! handle, and `figures`, `plotDetection` and `htmlReport` take the handle.
//!
//! The page shows the SVG through `<img>` from a `blob:` URL, so nothing inside it can run; the core
//! escapes every text it writes into the SVG in any case.

use crate::api::read_calibration;
use crate::boundary::{CalibrationJs, PlateauJs, ResidualJs};
use crate::{from_js, js_error, to_js};
use accelcal::evaluate::evaluate;
use accelcal::export::figures::{FigureKind, FigureSources, figures as figures_of};
use accelcal::export::html_report::{Report, html_report};
use accelcal::export::parameters::parameter_rows;
use accelcal::export::svg::{self, ErrorComparison};
use accelcal::formats::calibration_json::read_calibration_record;
use accelcal::solve::{Calibration, PlateauResidual};
use serde::{Deserialize, Serialize};
use wasm_bindgen::prelude::*;

#[wasm_bindgen(typescript_custom_section)]
pub const PLOTS_TYPESCRIPT: &'static str = include_str!("../ts/plots.d.ts");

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

    /// The views of no log, for the figures of a calibration alone.
    pub fn empty() -> LogViews {
        LogViews { inner: accelcal::export::views::LogViews::none() }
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
    let list: Vec<ResidualJs> = from_js("residuals", value)?;
    let mut out = Vec::with_capacity(list.len());
    for r in list {
        if r.plateau >= plateaus {
            return Err(js_error(format!("a residual names plateau {} of {plateaus}", r.plateau)));
        }
        out.push(PlateauResidual { plateau: r.plateau, residual: r.residual, normalized: r.normalized });
    }
    Ok(Some(out))
}

/// The channels' envelope with the detected plateaus shaded and labelled (the Detection view, before
/// any calibration): the list's detection figure.
#[wasm_bindgen(js_name = plotDetection)]
pub fn plot_detection(views: &LogViews, unit: &str) -> Result<String, JsError> {
    svg::envelope(&views.inner.trace(unit).map_err(js_error)?, FigureKind::Detection.size()).map_err(js_error)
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
    compare: Option<CompareIn>,
    /// The record's version 2 calibration JSON: its budget gives the reading-uncertainty figure.
    record: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct CompareIn {
    plan: crate::boundary::PlanJs,
    plateaus: Vec<PlateauJs>,
    calibrations: Vec<CalibrationJs>,
    names: Vec<String>,
}

/// A self-contained HTML report (parameters, tables, figures, the calibration JSON embedded), with
/// the log's detection and raw-versus-compensated figures when `views` are a log's (not
/// `LogViews.empty()`).
#[wasm_bindgen(js_name = htmlReport)]
pub fn html_report_js(
    #[wasm_bindgen(unchecked_param_type = "ReportOptions")] options: JsValue,
    views: &LogViews,
    #[wasm_bindgen(unchecked_param_type = "PlateauResidual[] | null")] residuals: JsValue,
) -> Result<String, JsError> {
    with_report(options, views, residuals, |report| html_report(report).map_err(js_error))
}

#[derive(Debug, Serialize)]
pub(crate) struct FigureJs {
    id: String,
    caption: String,
    svg: Option<String>,
    error: Option<String>,
}

/// The figures the HTML report shows for the same options, in its order: `[{id, caption, svg,
/// error}]`, the SVG or why it could not be drawn. `only` keeps the figures of those ids.
#[wasm_bindgen(unchecked_return_type = "Figure[]")]
pub fn figures(
    #[wasm_bindgen(unchecked_param_type = "ReportOptions")] options: JsValue,
    views: &LogViews,
    #[wasm_bindgen(unchecked_param_type = "PlateauResidual[] | null")] residuals: JsValue,
    only: Option<Vec<String>>,
) -> Result<JsValue, JsError> {
    let kinds = only.map(|ids| FigureKind::parse_list(&ids)).transpose().map_err(js_error)?;
    let sources = |report: &Report<'_>| {
        figures_of(&FigureSources { report: Some(report), noise: None }, kinds.as_deref())
    };
    to_js(&with_report(options, views, residuals, |report| Ok(figures_js(sources(report))))?)
}

/// The core's figures for the page.
pub(crate) fn figures_js(list: Vec<accelcal::export::figures::Figure>) -> Vec<FigureJs> {
    list.into_iter()
        .map(|f| {
            let (svg, error) = match f.svg {
                Ok(svg) => (Some(svg), None),
                Err(e) => (None, Some(e.to_string())),
            };
            FigureJs { id: f.id, caption: f.caption, svg, error }
        })
        .collect()
}

fn with_report<T>(
    options: JsValue,
    views: &LogViews,
    residuals: JsValue,
    then: impl FnOnce(&Report<'_>) -> Result<T, JsError>,
) -> Result<T, JsError> {
    let options: ReportIn = from_js("report options", options)?;
    let calibration = options.calibration.to_core().map_err(js_error)?;
    let plateaus =
        crate::boundary::plateaus_to_core(&calibration.plan, &options.plateaus).map_err(js_error)?;
    let residuals = residuals_from(residuals, plateaus.len())?;
    // The core's Table 4 rows of the compared calibrations on one plateau table.
    let comparison = match options.compare {
        Some(c) => {
            let plan = c.plan.to_core().map_err(js_error)?;
            let plateaus = crate::boundary::plateaus_to_core(&plan, &c.plateaus).map_err(js_error)?;
            let calibrations: Vec<Calibration> =
                c.calibrations.iter().map(|x| x.to_core().map_err(js_error)).collect::<Result<_, _>>()?;
            let evaluation = evaluate(&plan, &plateaus, &calibrations.iter().collect::<Vec<_>>());
            Some(
                ErrorComparison::from_evaluation(&evaluation.map_err(js_error)?, &c.names)
                    .map_err(js_error)?,
            )
        }
        None => None,
    };
    let extras = match &options.record {
        Some(json) => read_calibration_record(json).map_err(js_error)?.1,
        None => Default::default(),
    };
    let (envelope, series) = views.inner.report_parts(&calibration);
    let report = Report {
        title: &options.title,
        plateaus: &plateaus,
        residuals: residuals.as_deref(),
        warnings: &options.warnings,
        files: &options.files,
        comparison: comparison.as_ref(),
        envelope: envelope.as_ref(),
        time_series: series.as_ref(),
        budget: extras.budget.as_ref(),
        thermal: extras.thermal.as_ref(),
        ..Report::new(&calibration)
    };
    then(&report)
}
