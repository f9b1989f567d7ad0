//! The streaming raw-log session: bytes in chunk by chunk, then detection, assignment and the envelope.
//!
//! The page's worker slices the file and pushes each slice; nothing holds the whole log. Besides the
//! plateau table the session keeps a decimated preview of the channels (at most [`PREVIEW_POINTS`]
//! samples, evenly spaced) for the raw-versus-compensated plot.

use crate::boundary::PlanJs;
use crate::boundary::{PlateauJs, plateaus_from_core};
use crate::{from_js, js_error};
use accelcal::raw::SampleBlock;
use accelcal::raw::assign::{AssignOptions, Assignment, assign};
use accelcal::raw::detect::{DetectOptions, Detection, Detector};
use accelcal::raw::envelope::Envelope;
use accelcal::raw::labelled::LabelAverager;
use accelcal::raw::reader::{ColumnRef, RawReader, ReadOptions, ReaderHeader, TimeSource};
use accelcal::{Error, Plan, Result, Vec3};
use js_sys::{Float64Array, Object, Reflect};
use serde::{Deserialize, Serialize};
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// Samples kept for the preview plot.
pub const PREVIEW_POINTS: usize = 20_000;

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct ReadOptionsJs {
    #[serde(default)]
    pub columns: Option<Vec<String>>,
    #[serde(default)]
    pub rate_hz: Option<f64>,
    #[serde(default)]
    pub delimiter: Option<String>,
    #[serde(default)]
    pub label: Option<String>,
    #[serde(default)]
    pub time: Option<String>,
}

/// The core's reader options from the page's.
pub fn read_options(options: &ReadOptionsJs) -> Result<ReadOptions> {
    let mut read = ReadOptions::default();
    if let Some(columns) = &options.columns {
        read.columns = ColumnRef::parse_list(&columns.join(","))?;
    }
    if let Some(text) = &options.delimiter {
        read.delimiter = Some(accelcal::raw::reader::Delimiter::parse(text).ok_or_else(|| {
            Error::invalid("delimiter", format!("{text:?} is not comma, tab, semicolon or whitespace"))
        })?);
    }
    if let Some(rate) = options.rate_hz {
        read.time = TimeSource::Rate(rate);
    } else if let Some(column) = &options.time {
        read.time = TimeSource::Column(ColumnRef::parse(column));
    }
    if let Some(label) = options.label.as_deref().filter(|l| !l.trim().is_empty()) {
        read.label = Some(ColumnRef::parse(label));
    }
    // The core's bounds, the same as the CLI's.
    read.validate()?;
    Ok(read)
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct DetectOptionsJs {
    /// Samples must stay within this many σ of the plateau mean (`band_k`).
    #[serde(default)]
    pub band: Option<f64>,
    #[serde(default)]
    pub min_duration_s: Option<f64>,
    /// Noise standard deviation (output unit), the same on every channel, instead of the estimate.
    #[serde(default)]
    pub noise: Option<f64>,
    /// Time cut from both ends of each plateau (s).
    #[serde(default)]
    pub settle_s: Option<f64>,
}

/// The core's detector options from the page's; every unset value keeps the core's default, as the
/// CLI does.
pub fn detect_options(options: &DetectOptionsJs, rate_hz: Option<f64>) -> DetectOptions {
    let mut detect = DetectOptions::default();
    if let Some(band) = options.band {
        detect.band_k = band;
    }
    if let Some(min) = options.min_duration_s {
        detect.min_duration_s = min;
    }
    if let Some(noise) = options.noise {
        detect.noise = Some([noise; 3]);
    }
    if let Some(settle) = options.settle_s {
        detect.trim_s = settle;
    }
    detect.rate_hz = rate_hz;
    detect
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct SessionOptionsJs {
    plan: PlanJs,
    #[serde(default)]
    read: ReadOptionsJs,
    #[serde(default)]
    detect: DetectOptionsJs,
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
        }
    }
}

/// Evenly spaced samples of the whole log: keeps every `stride`-th sample, doubling the stride (and
/// dropping every other kept sample) whenever the buffer is full.
#[derive(Debug, Default)]
struct Preview {
    stride: u64,
    time: Vec<f64>,
    channels: [Vec<f64>; 3],
}

impl Preview {
    fn new() -> Preview {
        Preview { stride: 1, ..Default::default() }
    }

    fn push(&mut self, block: &SampleBlock) {
        let has_time = block.time_s.len() == block.len();
        for i in 0..block.len() {
            let sample = block.first_sample + i as u64;
            if !sample.is_multiple_of(self.stride) {
                continue;
            }
            if self.channels[0].len() >= PREVIEW_POINTS {
                self.halve();
                if !sample.is_multiple_of(self.stride) {
                    continue;
                }
            }
            self.time.push(if has_time { block.time_s[i] } else { sample as f64 });
            for (axis, channel) in self.channels.iter_mut().enumerate() {
                channel.push(block.channels[axis][i]);
            }
        }
    }

    fn halve(&mut self) {
        let keep = |v: &mut Vec<f64>| {
            let mut index = 0;
            v.retain(|_| {
                index += 1;
                (index - 1) % 2 == 0
            });
        };
        keep(&mut self.time);
        for channel in &mut self.channels {
            keep(channel);
        }
        self.stride *= 2;
    }
}

/// A raw log read chunk by chunk.
#[wasm_bindgen]
#[derive(Debug)]
pub struct RawSession {
    plan: Plan,
    reader: RawReader,
    sink: Sink,
    preview: Preview,
    samples: u64,
    bytes: f64,
    failed: bool,
}

/// Where the samples go: plateau detection, or averaging per label for labelled logs.
#[derive(Debug)]
enum Sink {
    Detect(Option<Box<Detector>>),
    Labelled(LabelAverager),
}

#[derive(Debug, Serialize)]
#[serde(rename_all = "camelCase")]
struct DetectedJs {
    start: f64,
    end: f64,
    start_time_s: Option<f64>,
    end_time_s: Option<f64>,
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
        let read = read_options(&options.read).map_err(js_error)?;
        let sink = if read.label.is_some() {
            Sink::Labelled(LabelAverager::new())
        } else {
            let detect = detect_options(&options.detect, options.read.rate_hz);
            Sink::Detect(Some(Box::new(Detector::new(detect).map_err(js_error)?)))
        };
        Ok(RawSession {
            plan,
            reader: RawReader::new(read),
            sink,
            preview: Preview::new(),
            samples: 0,
            bytes: 0.0,
            failed: false,
        })
    }

    /// Feeds the next bytes of the log; returns the samples read so far.
    pub fn push(&mut self, chunk: &[u8]) -> Result<f64, JsError> {
        if self.failed {
            return Err(js_error("the session already failed or finished; start a new one"));
        }
        let block = self.reader.push(chunk);
        let taken = block.and_then(|block| self.take(block));
        if let Err(error) = taken {
            self.failed = true;
            return Err(js_error(error));
        }
        self.bytes += chunk.len() as f64;
        Ok(self.samples as f64)
    }

    /// Ends the log and returns detection, assignment and the envelope (or the labelled averages).
    #[wasm_bindgen(unchecked_return_type = "RawResult")]
    pub fn finish(&mut self) -> Result<JsValue, JsError> {
        if self.failed {
            return Err(js_error("the session already failed or finished; start a new one"));
        }
        self.failed = true;
        let block = self.reader.finish().map_err(js_error)?;
        self.take(block).map_err(js_error)?;
        let header = self.reader.header().cloned();
        let mut summary = SummaryJs {
            header: header.as_ref().map(HeaderJs::from_core),
            samples: self.samples as f64,
            bytes: self.bytes,
            plateaus: Vec::new(),
            detected: Vec::new(),
            missing: Vec::new(),
            extra: Vec::new(),
            report: Vec::new(),
            noise: None,
            labelled: false,
        };
        let mut envelope = JsValue::NULL;
        match &mut self.sink {
            Sink::Labelled(averager) => {
                let names = header.map(|h| h.labels).unwrap_or_default();
                let labelled = averager.finish(&self.plan, &names).map_err(js_error)?;
                summary.plateaus = plateaus_from_core(&self.plan, &labelled.plateaus);
                summary.report = labelled.notes;
                summary.labelled = true;
            }
            Sink::Detect(detector) => {
                let detector = detector.take().ok_or_else(|| js_error("the session already finished"))?;
                let detection = detector.finish().map_err(js_error)?;
                let assignment =
                    assign(&self.plan, &detection.plateaus, &AssignOptions::default()).map_err(js_error)?;
                describe_assignment(&self.plan, &detection, &assignment, &mut summary);
                envelope = envelope_js(&detection.envelope)?;
            }
        }
        let object: Object = crate::to_js(&summary)?.unchecked_into();
        set(&object, "envelope", envelope)?;
        set(&object, "preview", self.preview_js()?)?;
        Ok(object.into())
    }
}

impl RawSession {
    fn take(&mut self, block: SampleBlock) -> Result<()> {
        if block.is_empty() {
            return Ok(());
        }
        self.samples += block.len() as u64;
        self.preview.push(&block);
        match &mut self.sink {
            Sink::Detect(Some(detector)) => detector.push(&block),
            Sink::Detect(None) => Err(Error::data("the session already finished")),
            Sink::Labelled(averager) => averager.push(&block),
        }
    }

    fn preview_js(&self) -> Result<JsValue, JsError> {
        let preview = Object::new();
        set(&preview, "time", Float64Array::from(self.preview.time.as_slice()).into())?;
        let channels = js_sys::Array::new();
        for channel in &self.preview.channels {
            channels.push(&Float64Array::from(channel.as_slice()));
        }
        set(&preview, "channels", channels.into())?;
        Ok(preview.into())
    }
}

fn describe_assignment(plan: &Plan, detection: &Detection, assignment: &Assignment, summary: &mut SummaryJs) {
    summary.plateaus = plateaus_from_core(plan, &assignment.plateaus());
    summary.noise = Some(detection.noise);
    let mut step_of = vec![None; detection.plateaus.len()];
    for step in &assignment.steps {
        if let Some(index) = step.plateau
            && let Some(slot) = step_of.get_mut(index)
        {
            *slot = Some(step);
        }
    }
    summary.detected = detection
        .plateaus
        .iter()
        .zip(&step_of)
        .map(|(p, step)| DetectedJs {
            start: p.start as f64,
            end: p.end as f64,
            start_time_s: p.start_time_s,
            end_time_s: p.end_time_s,
            mean: p.mean,
            std: p.std,
            count: p.count as f64,
            position: step.map(|s| s.position),
            set_g: step.map(|s| s.set_g),
            label: step.map(|s| s.label.clone()),
        })
        .collect();
    summary.missing =
        assignment.missing().map(|s| format!("position {} at {} g", s.label, s.set_g)).collect();
    summary.extra = assignment
        .unused
        .iter()
        .map(|u| match detection.plateaus.get(u.index) {
            Some(p) => match (p.start_time_s, p.end_time_s) {
                (Some(a), Some(b)) => format!("{a:.1}–{b:.1} s: {}", u.reason),
                _ => format!("samples {}–{}: {}", p.start, p.end, u.reason),
            },
            None => u.reason.clone(),
        })
        .collect();
    summary.report.push(format!(
        "{} steady segments; noise floor {:.3e}, {:.3e}, {:.3e} ({}).",
        detection.plateaus.len(),
        detection.noise[0],
        detection.noise[1],
        detection.noise[2],
        if detection.noise_estimated { "estimated" } else { "given" }
    ));
    for r in &detection.rejected {
        summary.report.push(format!(
            "Left out the steady segment at samples {}–{}: {}",
            r.plateau.start, r.plateau.end, r.reason
        ));
    }
}

/// The envelope as `Float64Array`s: bucket start (time in s when known, else sample), min and max.
fn envelope_js(envelope: &Envelope) -> Result<JsValue, JsError> {
    let buckets = envelope.buckets();
    let time: Vec<f64> = buckets.iter().map(|b| b.start_time_s.unwrap_or(b.start as f64)).collect();
    let object = Object::new();
    set(&object, "time", Float64Array::from(time.as_slice()).into())?;
    set(&object, "timeIsSeconds", JsValue::from_bool(buckets.iter().all(|b| b.start_time_s.is_some())))?;
    for (key, pick_min) in [("min", true), ("max", false)] {
        let channels = js_sys::Array::new();
        for axis in 0..3 {
            let values: Vec<f64> =
                buckets.iter().map(|b| if pick_min { b.min[axis] } else { b.max[axis] }).collect();
            channels.push(&Float64Array::from(values.as_slice()));
        }
        set(&object, key, channels.into())?;
    }
    Ok(object.into())
}

/// Sets a property on a fresh object (cannot fail for a plain object; a failure becomes an error).
pub(crate) fn set(object: &Object, key: &str, value: JsValue) -> Result<(), JsError> {
    Reflect::set(object, &JsValue::from_str(key), &value)
        .map(|_| ())
        .map_err(|_| js_error(format!("cannot set {key}")))
}
