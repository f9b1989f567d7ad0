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
use accelcal::export::svg::{self, EnvelopeTrace, ErrorComparison, PlateauMark, PlotSize, TimeSeries};
use accelcal::session::SessionResult;
use accelcal::solve::{Calibration, PlateauResidual, model_residuals};
use accelcal::{Error, Plan, Plateau, Vec3};
use serde::{Deserialize, Serialize};
use wasm_bindgen::prelude::*;

#[wasm_bindgen(typescript_custom_section)]
pub const PLOTS_TYPESCRIPT: &'static str = r#"
/** One parameter as the tables show it, in the paper's order (plots.rs, the core's parameter rows). */
export interface ParameterRow {
  group: "bias" | "scale factor" | "cross-coupling" | "second order";
  /** U0x, k_xx, k_yx, k2_x...: the calibration JSON's names. */
  name: string;
  /** The output axis the parameter acts on (0, 1, 2). */
  output: number;
  value: number;
  sigma: number | null;
  unit: string;
  /** The value as the CLI and the HTML report print it. */
  valueText: string;
  /** Its standard uncertainty as they print it, or "—". */
  sigmaText: string;
}
"#;

/// Preview samples kept at most.
const MAX_SERIES: usize = 200_000;

/// First bytes of a packed [`LogViews`], with the layout's version.
const MAGIC: &[u8; 8] = b"acclogv1";

fn size() -> PlotSize {
    PlotSize { width: 960, height: 600 }
}

/// The core's plot inputs of one raw or labelled log: the detection envelope with each plateau
/// marked by the step it went to (none for a labelled log) and the evenly spaced preview samples.
#[wasm_bindgen]
#[derive(Debug, Clone, PartialEq)]
pub struct LogViews {
    /// The envelope, its output unit set when drawn.
    trace: Option<EnvelopeTrace>,
    /// Preview: x of each sample (seconds when `timed`, else the sample number) and the channels.
    preview_x: Vec<f64>,
    preview: [Vec<f64>; 3],
    timed: bool,
}

#[wasm_bindgen]
impl LogViews {
    /// Opens the packed views of a `RawResult` (its `views` bytes); throws on bytes this module did not
    /// write.
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8]) -> Result<LogViews, JsError> {
        LogViews::unpack(bytes).map_err(js_error)
    }

    /// True when the log was scanned for plateaus (a raw log), so there is a detection plot.
    #[wasm_bindgen(getter, js_name = hasEnvelope)]
    pub fn has_envelope(&self) -> bool {
        self.trace.is_some()
    }

    /// Samples in the preview.
    #[wasm_bindgen(getter, js_name = previewLength)]
    pub fn preview_length(&self) -> usize {
        self.preview_x.len()
    }
}

impl LogViews {
    /// The views of a finished session, with the preview samples the wrapper kept.
    pub fn from_session(
        result: &SessionResult,
        preview_x: &[f64],
        preview: &[Vec<f64>; 3],
        timed: bool,
    ) -> LogViews {
        let n = preview_x.len().min(preview.iter().map(Vec::len).min().unwrap_or(0)).min(MAX_SERIES);
        LogViews {
            trace: EnvelopeTrace::from_session(result, ""),
            preview_x: preview_x[..n].to_vec(),
            preview: [preview[0][..n].to_vec(), preview[1][..n].to_vec(), preview[2][..n].to_vec()],
            timed,
        }
    }

    /// The views as bytes, for the worker to hand to the page (little-endian; [`LogViews::unpack`]
    /// reads them back).
    pub fn pack(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(64 + 8 * 4 * self.preview_x.len());
        out.extend_from_slice(MAGIC);
        out.push(u8::from(self.timed));
        match &self.trace {
            Some(trace) => {
                out.push(1);
                put_floats(&mut out, &trace.x);
                for channel in trace.min.iter().chain(&trace.max) {
                    put_floats(&mut out, channel);
                }
                put_text(&mut out, &trace.x_label);
                put_len(&mut out, trace.marks.len());
                for mark in &trace.marks {
                    put_floats(&mut out, &[mark.start, mark.end]);
                    out.push(u8::from(mark.assigned));
                    put_text(&mut out, &mark.label);
                }
            }
            None => out.push(0),
        }
        put_floats(&mut out, &self.preview_x);
        for channel in &self.preview {
            put_floats(&mut out, channel);
        }
        out
    }

    /// Reads what [`LogViews::pack`] wrote; any other bytes are an error, never a panic.
    pub fn unpack(bytes: &[u8]) -> accelcal::Result<LogViews> {
        let mut r = Unpacker { bytes, at: 0 };
        if r.take(MAGIC.len())? != MAGIC {
            return Err(Error::data("these bytes are not the views of a log made by this version"));
        }
        let timed = r.flag()?;
        let trace = if r.flag()? {
            let x = r.floats()?;
            let mut channels: [Vec<f64>; 6] = Default::default();
            for channel in &mut channels {
                *channel = r.floats()?;
                if channel.len() != x.len() {
                    return Err(Error::data("log views: the envelope's channels differ in length"));
                }
            }
            let [a, b, c, d, e, f] = channels;
            let x_label = r.text()?;
            let count = r.len()?;
            let mut marks = Vec::new();
            for _ in 0..count {
                let span = r.floats()?;
                let (Some(&start), Some(&end)) = (span.first(), span.get(1)) else {
                    return Err(Error::data("log views: a plateau mark has no span"));
                };
                let assigned = r.flag()?;
                marks.push(PlateauMark { start, end, assigned, label: r.text()? });
            }
            Some(EnvelopeTrace {
                x,
                min: [a, b, c],
                max: [d, e, f],
                x_label,
                output_unit: String::new(),
                marks,
            })
        } else {
            None
        };
        let preview_x = r.floats()?;
        let preview = [r.floats()?, r.floats()?, r.floats()?];
        if preview.iter().any(|c| c.len() != preview_x.len()) || preview_x.len() > MAX_SERIES {
            return Err(Error::data("log views: the preview's channels differ in length or are too long"));
        }
        if r.at != bytes.len() {
            return Err(Error::data("log views: bytes left after the preview"));
        }
        Ok(LogViews { trace, preview_x, preview, timed })
    }

    /// The preview compensated by `calibration` (the core's time series).
    fn time_series(&self, calibration: &Calibration) -> accelcal::Result<TimeSeries> {
        TimeSeries::from_samples(self.preview_x.clone(), self.timed, self.preview.clone(), calibration)
    }

    /// The envelope in `unit`; an error for a labelled log.
    fn trace(&self, unit: &str) -> Result<EnvelopeTrace, JsError> {
        let mut trace = self.trace.clone().ok_or_else(|| {
            js_error("this log has no envelope (a labelled log is not scanned for plateaus)")
        })?;
        trace.output_unit = unit.to_string();
        Ok(trace)
    }
}

fn put_len(out: &mut Vec<u8>, len: usize) {
    out.extend_from_slice(&u32::try_from(len).unwrap_or(u32::MAX).to_le_bytes());
}

fn put_floats(out: &mut Vec<u8>, values: &[f64]) {
    put_len(out, values.len());
    for value in values {
        out.extend_from_slice(&value.to_le_bytes());
    }
}

fn put_text(out: &mut Vec<u8>, text: &str) {
    put_len(out, text.len());
    out.extend_from_slice(text.as_bytes());
}

struct Unpacker<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Unpacker<'a> {
    fn take(&mut self, n: usize) -> accelcal::Result<&'a [u8]> {
        let end = self.at.checked_add(n).filter(|&end| end <= self.bytes.len());
        let slice = end.and_then(|end| self.bytes.get(self.at..end));
        let slice = slice.ok_or_else(|| Error::data("log views: the bytes end too early"))?;
        self.at += n;
        Ok(slice)
    }

    fn flag(&mut self) -> accelcal::Result<bool> {
        Ok(self.take(1)?.first().is_some_and(|&b| b != 0))
    }

    fn len(&mut self) -> accelcal::Result<usize> {
        let raw = self.take(4)?;
        let array: [u8; 4] = raw.try_into().map_err(|_| Error::data("log views: a length is cut"))?;
        Ok(u32::from_le_bytes(array) as usize)
    }

    fn floats(&mut self) -> accelcal::Result<Vec<f64>> {
        let n = self.len()?;
        let raw =
            self.take(n.checked_mul(8).ok_or_else(|| Error::data("log views: a length is too large"))?)?;
        Ok(raw.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect())
    }

    fn text(&mut self) -> accelcal::Result<String> {
        let n = self.len()?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| Error::data("log views: a label is not UTF-8"))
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
        None => model_residuals(&plan, &calibration.model, &plateaus),
    };
    svg::residual_per_plateau(&plan, &plateaus, &residuals, &calibration.output_unit, size())
        .map_err(js_error)
}

/// The channels' envelope with the detected plateaus shaded and labelled.
#[wasm_bindgen(js_name = plotDetection)]
pub fn plot_detection(views: &LogViews, unit: &str) -> Result<String, JsError> {
    svg::envelope(&views.trace(unit)?, size()).map_err(js_error)
}

/// Raw output and compensated acceleration over time (after the paper's Fig. 4).
#[wasm_bindgen(js_name = plotTimeSeries)]
pub fn plot_time_series(
    views: &LogViews,
    #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
) -> Result<String, JsError> {
    let calibration = read_calibration(calibration)?;
    svg::raw_vs_compensated(&views.time_series(&calibration).map_err(js_error)?, size()).map_err(js_error)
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
        Some(views) if views.has_envelope() => Some(views.trace(&calibration.output_unit)?),
        _ => None,
    };
    let series = match &views {
        Some(views) if views.preview_length() > 0 => Some(views.time_series(&calibration).map_err(js_error)?),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn views() -> LogViews {
        let x: Vec<f64> = (0..50).map(f64::from).collect();
        let trace = EnvelopeTrace {
            x: x.clone(),
            min: [x.clone(), x.clone(), x.clone()],
            max: [x.clone(), x.clone(), vec![f64::NAN; 50]],
            x_label: "time (s)".to_string(),
            output_unit: String::new(),
            marks: vec![
                PlateauMark { start: 1.0, end: 9.5, label: "3 · 20 g".to_string(), assigned: true },
                PlateauMark { start: 20.0, end: 30.0, label: "?".to_string(), assigned: false },
            ],
        };
        LogViews { trace: Some(trace), preview_x: x.clone(), preview: [x.clone(), x.clone(), x], timed: true }
    }

    #[test]
    fn packed_views_open_to_the_same_values() {
        let original = views();
        assert_eq!(LogViews::unpack(&original.pack()).unwrap().pack(), original.pack());
        let opened = LogViews::unpack(&original.pack()).unwrap();
        assert_eq!(opened.trace.as_ref().unwrap().marks, original.trace.as_ref().unwrap().marks);
        assert!(opened.trace.as_ref().unwrap().max[2].iter().all(|v| v.is_nan()));
        let labelled = LogViews { trace: None, ..original };
        assert_eq!(LogViews::unpack(&labelled.pack()).unwrap(), labelled);
    }

    #[test]
    fn cut_or_changed_bytes_are_errors() {
        let bytes = views().pack();
        for end in 0..bytes.len() {
            assert!(LogViews::unpack(&bytes[..end]).is_err(), "cut at {end}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(LogViews::unpack(&longer).is_err());
        let mut state = 17u64;
        for _ in 0..2000 {
            let mut changed = bytes.clone();
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let at = (state >> 33) as usize % changed.len();
            changed[at] = (state >> 17) as u8;
            let _ = LogViews::unpack(&changed);
        }
    }
}
