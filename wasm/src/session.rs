//! The streaming raw-log session: bytes in chunk by chunk, then detection, assignment and the envelope.
//!
//! The page's worker slices the file and pushes each slice; nothing holds the whole log. Besides the
//! plateau table the session keeps a decimated preview of the channels (at most [`PREVIEW_POINTS`]
//! samples, evenly spaced) for the raw-versus-compensated plot.

use crate::boundary::PlanJs;
use crate::{from_js, js_error};
use accelcal::raw::SampleBlock;
use accelcal::raw::reader::{ColumnRef, RawReader, ReadOptions, ReaderHeader, TimeSource};
use accelcal::{Error, Plan, Result};
use js_sys::{Float64Array, Object, Reflect};
use serde::{Deserialize, Serialize};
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
        if !(rate.is_finite() && rate > 0.0) {
            return Err(Error::invalid(
                "sample rate",
                format!("must be a positive number of Hz, got {rate}"),
            ));
        }
        read.time = TimeSource::Rate(rate);
    } else if let Some(column) = &options.time {
        read.time = TimeSource::Column(ColumnRef::parse(column));
    }
    if let Some(label) = options.label.as_deref().filter(|l| !l.trim().is_empty()) {
        read.label = Some(ColumnRef::parse(label));
    }
    Ok(read)
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct DetectOptionsJs {
    #[serde(default)]
    pub threshold: Option<f64>,
    #[serde(default)]
    pub min_duration_s: Option<f64>,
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
            if sample % self.stride != 0 {
                continue;
            }
            if self.channels[0].len() >= PREVIEW_POINTS {
                self.halve();
                if sample % self.stride != 0 {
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
    preview: Preview,
    samples: u64,
    bytes: f64,
    failed: bool,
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
        Ok(RawSession {
            plan,
            reader: RawReader::new(read),
            preview: Preview::new(),
            samples: 0,
            bytes: 0.0,
            failed: false,
        })
    }

    /// Feeds the next bytes of the log; returns the samples read so far.
    pub fn push(&mut self, chunk: &[u8]) -> Result<f64, JsError> {
        if self.failed {
            return Err(js_error("the session already failed; start a new one"));
        }
        let block = match self.reader.push(chunk) {
            Ok(block) => block,
            Err(error) => {
                self.failed = true;
                return Err(js_error(error));
            }
        };
        self.bytes += chunk.len() as f64;
        self.take(block);
        Ok(self.samples as f64)
    }

    /// Ends the log and returns detection, assignment and the envelope.
    #[wasm_bindgen(unchecked_return_type = "RawResult")]
    pub fn finish(&mut self) -> Result<JsValue, JsError> {
        if self.failed {
            return Err(js_error("the session already failed; start a new one"));
        }
        let block = self.reader.finish().map_err(js_error)?;
        self.take(block);
        let header = self.reader.header().map(HeaderJs::from_core);
        let _ = &self.plan;
        let result = Object::new();
        set(&result, "header", crate::to_js(&header)?)?;
        set(&result, "samples", JsValue::from_f64(self.samples as f64))?;
        set(&result, "bytes", JsValue::from_f64(self.bytes))?;
        set(&result, "preview", self.preview_js()?)?;
        Err(js_error("plateau detection is not available in this build"))
    }
}

impl RawSession {
    fn take(&mut self, block: SampleBlock) {
        self.samples += block.len() as u64;
        self.preview.push(&block);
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

/// Sets a property on a fresh object (cannot fail for a plain object; a failure becomes an error).
pub(crate) fn set(object: &Object, key: &str, value: JsValue) -> Result<(), JsError> {
    Reflect::set(object, &JsValue::from_str(key), &value)
        .map(|_| ())
        .map_err(|_| js_error(format!("cannot set {key}")))
}
