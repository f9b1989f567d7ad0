//! The streaming raw-log session: the core's [`accelcal::session`] behind a JavaScript handle.
//!
//! The page's worker slices the file and pushes each slice; nothing holds the whole log. The core
//! session does the reading, detection, assignment and the checks that the log fits its plan; this
//! wrapper translates the result (with the core's preview and views); the page calibrates through
//! [`crate::record::calibrate_record`].

use crate::boundary::PlanJs;
use crate::boundary::{PlateauJs, SpanJs, plateaus_from_core};
use crate::record::FindingJs;
use crate::{from_js, js_error};
use accelcal::raw::SampleBlock;
use accelcal::raw::reader::{OrderedRanges, ReaderHeader};
use accelcal::recognise::Candidates;
use accelcal::session::{Analysis, DetectionSettings, ReadSettings, Session, SessionResult};
use accelcal::{Error, Plan, Result, Vec3};
use js_sys::{Float64Array, Object, Reflect};
use serde::{Deserialize, Serialize};
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct SessionOptionsJs {
    plan: PlanJs,
    /// Plan "auto": the core recognises the log's plan among `plan` (the centrifuge candidate),
    /// tumble6 and free, with `plan`'s gravity.
    recognise: Option<bool>,
    #[serde(default)]
    read: ReadSettings,
    #[serde(default)]
    detect: DetectionSettings,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct HeaderJs {
    delimiter: String,
    has_header: bool,
    columns: Vec<String>,
    chosen: Vec<String>,
    reason: String,
    time: String,
    labels: Vec<String>,
    description: String,
    /// The temperature column found or named, or null.
    temperature: Option<String>,
}

impl HeaderJs {
    fn from_core(h: &ReaderHeader) -> HeaderJs {
        HeaderJs {
            delimiter: h.delimiter.name().to_string(),
            has_header: h.has_header,
            columns: h.column_names.clone(),
            chosen: h.channel_names().iter().map(|s| s.to_string()).collect(),
            reason: h.channel_reason.clone(),
            time: h.time_reason.clone(),
            labels: h.labels.clone(),
            description: h.describe(),
            temperature: h.temperature_column.and_then(|c| h.column_names.get(c).cloned()),
        }
    }
}

/// A raw log read chunk by chunk.
#[wasm_bindgen]
#[derive(Debug)]
pub struct RawSession {
    plan: Plan,
    /// The reader, fed in order ([`RawSession::push`]) or by ranges parsed in helper workers.
    pub(crate) reader: OrderedRanges,
    /// The core's analysis until the log ends.
    analysis: Option<Analysis>,
    /// The core's result once the log has ended.
    result: Option<SessionResult>,
    pub(crate) samples: u64,
    pub(crate) failed: bool,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct DetectedJs {
    /// Sample numbers and times, as a plateau's span.
    #[serde(flatten)]
    span: SpanJs,
    mean: Vec3,
    std: Vec3,
    count: f64,
    position: Option<usize>,
    set_g: Option<f64>,
    label: Option<String>,
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct SummaryJs {
    header: Option<HeaderJs>,
    samples: f64,
    bytes: f64,
    plateaus: Vec<PlateauJs>,
    detected: Vec<DetectedJs>,
    missing: Vec<String>,
    extra: Vec<String>,
    report: Vec<String>,
    noise: Option<Vec3>,
    labelled: bool,
    /// Everything the core found, notes, warnings and errors.
    findings: Vec<FindingJs>,
    /// Why the log does not fit its plan (the core's message, as the CLI prints it), or null.
    refusal: Option<String>,
    /// Plan "auto": the plan recognised and why; null when the plan was given.
    plan_choice: Option<PlanChoiceJs>,
    /// The output unit the core guesses from the log.
    unit_guess: GuessedUnitJs,
}

/// The core's guess of a log's output unit ([`accelcal::raw::unit`]) and why.
#[derive(Debug, Serialize)]
pub(crate) struct GuessedUnitJs {
    unit: String,
    reason: String,
}

impl From<accelcal::raw::unit::UnitGuess> for GuessedUnitJs {
    fn from(guess: accelcal::raw::unit::UnitGuess) -> GuessedUnitJs {
        GuessedUnitJs { unit: guess.unit, reason: guess.reason }
    }
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct PlanChoiceJs {
    pub(crate) plan: PlanJs,
    pub(crate) reason: String,
}

#[wasm_bindgen]
impl RawSession {
    /// `options`: the plan, how to read the log, how to detect plateaus.
    #[wasm_bindgen(constructor)]
    pub fn new(
        #[wasm_bindgen(unchecked_param_type = "RawSessionOptions")] options: JsValue,
    ) -> Result<RawSession, JsError> {
        let options: SessionOptionsJs = from_js("session options", options)?;
        let plan = options.plan.to_core().map_err(js_error)?;
        let read = options.read.read_options().map_err(js_error)?;
        let session_options = options.detect.session_options(read);
        let session = if options.recognise.unwrap_or(false) {
            Session::recognising(Candidates::around(&plan), session_options)
        } else {
            Session::new(plan.clone(), session_options)
        };
        let (reader, analysis) = session.map_err(js_error)?.into_parts();
        Ok(RawSession {
            plan,
            reader: OrderedRanges::new(reader, 1),
            analysis: Some(analysis),
            result: None,
            samples: 0,
            failed: false,
        })
    }

    /// Feeds the next bytes of the log; returns the samples read so far.
    pub fn push(&mut self, chunk: &[u8]) -> Result<f64, JsError> {
        self.usable()?;
        let block = self.reader.push(chunk);
        let taken = block.and_then(|block| self.take(block));
        if let Err(error) = taken {
            self.failed = true;
            return Err(js_error(error));
        }
        Ok(self.samples as f64)
    }

    /// Ends the log and returns detection, assignment and the envelope (or the labelled averages).
    #[wasm_bindgen(unchecked_return_type = "RawResult")]
    pub fn finish(&mut self) -> Result<JsValue, JsError> {
        self.usable()?;
        self.failed = true;
        let block = self.reader.finish().map_err(js_error)?;
        self.take(block).map_err(js_error)?;
        let header = self.reader.header().cloned();
        let analysis = self.analysis.take().ok_or_else(|| js_error("the session already finished"))?;
        let result = analysis.finish(header).map_err(js_error)?;
        // A recognised plan replaces the candidate the session started with.
        self.plan = result.plan.clone();
        let summary = summary_js(&self.plan, &result, self.samples, self.reader.bytes_merged() as f64);
        let views = accelcal::export::views::LogViews::from_session(&result).pack();
        self.result = Some(result);
        let object: Object = crate::to_js(&summary)?.unchecked_into();
        set(&object, "views", js_sys::Uint8Array::from(views.as_slice()).into())?;
        set(
            &object,
            "preview",
            preview_js(&self.result.as_ref().map(|r| r.preview.clone()).unwrap_or_default())?,
        )?;
        Ok(object.into())
    }
}

#[wasm_bindgen]
impl RawSession {
    /// The solution of the core's record of the finished session (as [`crate::record::calibrate_record`]
    /// makes it): a log that does not fit its plan is refused with the CLI's message.
    #[wasm_bindgen(unchecked_return_type = "Solution")]
    pub fn calibrate(
        &self,
        #[wasm_bindgen(unchecked_param_type = "SolveOptions")] options: JsValue,
    ) -> Result<JsValue, JsError> {
        let result = self.result.as_ref().ok_or_else(|| js_error("the session has not finished"))?;
        crate::record::solution_of(accelcal::record::DataSet::from_session("", result), options)
    }
}

impl RawSession {
    /// An error once the session has failed or finished.
    pub(crate) fn usable(&self) -> Result<(), JsError> {
        match self.failed {
            true => Err(js_error("the session already failed or finished; start a new one")),
            false => Ok(()),
        }
    }

    pub(crate) fn take(&mut self, block: SampleBlock) -> Result<()> {
        if block.is_empty() {
            return Ok(());
        }
        self.samples += block.len() as u64;
        match &mut self.analysis {
            Some(analysis) => analysis.push_block(&block),
            None => Err(Error::data("the session already finished")),
        }
    }
}

/// The page's view of the core's session result.
fn summary_js(plan: &Plan, result: &SessionResult, samples: u64, bytes: f64) -> SummaryJs {
    let mut summary = SummaryJs {
        header: result.header.as_ref().map(HeaderJs::from_core),
        samples: samples as f64,
        bytes,
        plateaus: plateaus_from_core(plan, &result.plateaus),
        detected: Vec::new(),
        missing: Vec::new(),
        extra: Vec::new(),
        report: result.report().lines().map(str::to_string).collect(),
        noise: None,
        labelled: result.assignment.is_none(),
        findings: result.findings.iter().map(FindingJs::from).collect(),
        refusal: result.refusal().map(|e| e.to_string()),
        plan_choice: result
            .plan_choice
            .as_ref()
            .map(|c| PlanChoiceJs { plan: PlanJs::from(&c.plan), reason: c.reason.clone() }),
        unit_guess: result.unit_guess().into(),
    };
    let (Some(detection), Some(assignment)) = (&result.detection, &result.assignment) else {
        return summary;
    };
    summary.noise = Some(detection.noise);
    summary.detected = detection
        .plateaus
        .iter()
        .zip(assignment.step_of_each())
        .map(|(p, step)| DetectedJs {
            span: SpanJs::of(p.start, p.end, p.start_time_s, p.end_time_s),
            mean: p.mean,
            std: p.std,
            count: p.count as f64,
            position: step.map(|s| s.position),
            set_g: step.map(|s| s.set_g),
            label: step.map(|s| s.label.clone()),
        })
        .collect();
    summary.missing = assignment.missing_lines();
    summary.extra = assignment.unused_lines();
    summary
}

/// Sets a property on a fresh object (cannot fail for a plain object; a failure becomes an error).
pub(crate) fn set(object: &Object, key: &str, value: JsValue) -> Result<(), JsError> {
    Reflect::set(object, &JsValue::from_str(key), &value)
        .map(|_| ())
        .map_err(|_| js_error(format!("cannot set {key}")))
}

/// The core's preview of a log as `{time, channels}` of `Float64Array`s.
fn preview_js(p: &accelcal::raw::preview::Preview) -> Result<JsValue, JsError> {
    let preview = Object::new();
    set(&preview, "time", Float64Array::from(p.time.as_slice()).into())?;
    let channels = js_sys::Array::new();
    for channel in &p.channels {
        channels.push(&Float64Array::from(channel.as_slice()));
    }
    set(&preview, "channels", channels.into())?;
    Ok(preview.into())
}
