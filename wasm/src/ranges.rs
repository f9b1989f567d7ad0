//! The page's parallel parse: byte ranges of one file parsed by several workers, merged in order.
//!
//! The coordinating worker pushes the start of the file through its [`RawSession`] until the layout
//! is known, then hands [`RawSession::range_layout`] to helper workers and plans the rest of the file
//! as ranges ([`RawSession::plan_ranges`]). It asks [`RawSession::next_range`] which range a free
//! helper reads next; each helper streams its own `File.slice` into a [`RangeWorker`], which cuts it
//! at its first and last line end and parses the whole lines between ([`RangeWorker::take_range`]).
//! The parts come back in any order to [`RawSession::accept_range`]: the core's
//! [`accelcal::raw::reader::OrderedRanges`] merges them in file order (the CLI's threads use the
//! same type), so the blocks, labels, line numbers and errors are those of a sequential read. The
//! page's JavaScript only moves bytes and messages.

use crate::js_error;
use crate::session::RawSession;
use crate::session::set;
use accelcal::Error;
use accelcal::raw::reader::{ParsedRange, RangeParser, RangeParts, split_whole_lines};
use js_sys::{Array, Float64Array, Object, Reflect, Uint8Array, Uint32Array};
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// Parses ranges of whole lines in a helper worker.
#[wasm_bindgen]
#[derive(Debug)]
pub struct RangeWorker {
    parser: RangeParser,
    /// The bytes of the range being read ([`RangeWorker::append`]): the first `filled`. The buffer
    /// keeps its size between ranges, so that a chunk is copied in without zeroing room for it first.
    bytes: Vec<u8>,
    filled: usize,
    /// The rows of the last range, kept so that the next one parses into their vectors.
    rows: ParsedRange,
}

#[wasm_bindgen]
impl RangeWorker {
    /// `layout`: what [`RawSession::range_layout`] gave.
    #[wasm_bindgen(constructor)]
    pub fn new(layout: &str) -> Result<RangeWorker, JsError> {
        let parser = RangeParser::from_text(layout).map_err(js_error)?;
        Ok(RangeWorker { parser, bytes: Vec::new(), filled: 0, rows: ParsedRange::default() })
    }

    /// Appends bytes of the range being read (a `File.slice(...).stream()` chunk, say), so that the
    /// range is copied once, from the stream into this worker.
    pub fn append(&mut self, chunk: &Uint8Array) {
        // Copied straight from the JavaScript array into the range (no staging copy in between).
        let (at, end) = (self.filled, self.filled + chunk.length() as usize);
        if self.bytes.len() < end {
            self.bytes.resize(end, 0);
        }
        chunk.copy_to(&mut self.bytes[at..end]);
        self.filled = end;
    }

    /// Cuts the appended bytes at their first and last line end and parses the whole lines between;
    /// returns `{ head, tail, parsed, wholeBytes }` (`parsed` null without whole lines) and starts
    /// the next range. The head finishes the line before the range; the tail starts the next one.
    /// `spare`: the `parsed.storage` of an earlier range, handed back once it was merged; the rows
    /// are copied into it when they fit, so that no new memory is mapped and zeroed for each range.
    #[wasm_bindgen(js_name = takeRange, unchecked_return_type = "RangeParts")]
    pub fn take_range(&mut self, spare: Option<Float64Array>) -> Result<JsValue, JsError> {
        let bytes = &self.bytes[..self.filled];
        self.filled = 0;
        let (head, whole) = split_whole_lines(bytes);
        let parts = Object::new();
        set(&parts, "head", Uint8Array::from(&bytes[..head]).into())?;
        set(&parts, "tail", Uint8Array::from(&bytes[whole..]).into())?;
        set(&parts, "wholeBytes", JsValue::from_f64((whole - head) as f64))?;
        let parsed = if whole > head {
            self.parser.parse_into(&bytes[head..whole], &mut self.rows);
            to_object(&self.rows, spare)?
        } else {
            JsValue::NULL
        };
        set(&parts, "parsed", parsed)?;
        Ok(parts.into())
    }
}

#[wasm_bindgen]
impl RawSession {
    /// The layout for [`RangeWorker`]s, once the start of the file has been pushed; `undefined` before.
    #[wasm_bindgen(js_name = rangeLayout)]
    pub fn range_layout(&self) -> Option<String> {
        self.reader.range_parser().map(|parser| parser.to_text())
    }

    /// Cuts the rest of the file, bytes `from..total` (what was pushed ends at `from`), into ranges
    /// of `range_bytes`, at most `in_flight` handed out and not yet merged.
    #[wasm_bindgen(js_name = planRanges)]
    pub fn plan_ranges(
        &mut self,
        from: f64,
        total: f64,
        range_bytes: f64,
        in_flight: u32,
    ) -> Result<(), JsError> {
        let [from, total, range_bytes] = [(from, "from"), (total, "total"), (range_bytes, "rangeBytes")]
            .map(|(value, key)| whole(&JsValue::from_f64(value), key));
        self.reader.plan_bytes(from?, total?, range_bytes?, in_flight as usize).map_err(js_error)
    }

    /// The next range for a helper, `{ index, start, end }` (bytes of the file), or `undefined` while
    /// none may be handed out (the window is full, a range had an error, or none is left).
    #[wasm_bindgen(js_name = nextRange, unchecked_return_type = "RangeJob | undefined")]
    pub fn next_range(&mut self) -> Result<JsValue, JsError> {
        let Some((index, start, end)) = self.reader.next_byte_range().filter(|_| !self.failed) else {
            return Ok(JsValue::UNDEFINED);
        };
        let job = Object::new();
        for (key, value) in [("index", index), ("start", start), ("end", end)] {
            set(&job, key, JsValue::from_f64(value as f64))?;
        }
        Ok(job.into())
    }

    /// Takes the parts a [`RangeWorker`] made of range `index`, in any order, and feeds the ranges
    /// that are now complete in file order to the analysis; returns the samples so far.
    #[wasm_bindgen(js_name = acceptRange)]
    pub fn accept_range(
        &mut self,
        index: f64,
        #[wasm_bindgen(unchecked_param_type = "RangeParts")] parts: JsValue,
    ) -> Result<f64, JsError> {
        self.usable()?;
        let accepted = parts_from_object(&parts)
            .and_then(|parts| self.reader.accept(whole(&JsValue::from_f64(index), "index")?, parts));
        let merged = accepted.and_then(|()| {
            while let Some(block) = self.reader.next_block() {
                self.take(block?)?;
            }
            Ok(())
        });
        if let Err(error) = merged {
            self.failed = true;
            return Err(js_error(error));
        }
        Ok(self.samples as f64)
    }

    /// Whether every planned range has been merged.
    #[wasm_bindgen(js_name = rangesDone)]
    pub fn ranges_done(&self) -> bool {
        self.reader.byte_ranges_done()
    }

    /// Bytes of the file merged so far (pushed, and the ranges merged), for the progress.
    #[wasm_bindgen(js_name = bytesMerged)]
    pub fn bytes_merged(&self) -> f64 {
        self.reader.bytes_merged() as f64
    }
}

/// A range's parts as a [`RangeWorker`] posted them.
fn parts_from_object(object: &JsValue) -> accelcal::Result<RangeParts> {
    let bytes = |key: &str| {
        get(object, key)?
            .dyn_into::<Uint8Array>()
            .map(|array| array.to_vec())
            .map_err(|_| Error::data(format!("range parts: {key} is not a Uint8Array")))
    };
    let (head, tail) = (bytes("head")?, bytes("tail")?);
    let parsed = get(object, "parsed")?;
    let parsed = if parsed.is_null() || parsed.is_undefined() { None } else { Some(from_object(&parsed)?) };
    let whole_bytes = whole(&get(object, "wholeBytes")?, "wholeBytes")?;
    Ok(RangeParts { bytes: head.len() as u64 + whole_bytes + tail.len() as u64, head, parsed, tail })
}

/// A count (line, column) as a number, or null.
fn count_or_null(value: Option<u64>) -> JsValue {
    value.map_or(JsValue::NULL, |v| JsValue::from_f64(v as f64))
}

/// The rows as one message: the number columns are views of one `storage` array (`spare` when the
/// rows fit in it), so that the helper transfers one buffer and can be given it back.
fn to_object(range: &ParsedRange, spare: Option<Float64Array>) -> Result<JsValue, JsError> {
    let object = Object::new();
    let columns: [(&str, &[f64]); 6] = [
        ("time", &range.time_s),
        ("x", &range.channels[0]),
        ("y", &range.channels[1]),
        ("z", &range.channels[2]),
        ("omega", &range.omega_rad_s),
        ("temperature", &range.temperature_c),
    ];
    let needed: usize = columns.iter().map(|(_, column)| column.len()).sum();
    let needed = u32::try_from(needed).map_err(|_| JsError::new("a parsed range has too many rows"))?;
    let storage = match spare {
        Some(spare) if spare.length() >= needed => spare,
        // A little room, so that the next range, a few rows longer, fits too.
        _ => Float64Array::new_with_length(needed.saturating_add(needed / 16)),
    };
    let mut at = 0;
    for (key, column) in columns {
        let end = at + column.len() as u32;
        let view = storage.subarray(at, end);
        view.copy_from(column);
        set(&object, key, view.into())?;
        at = end;
    }
    set(&object, "storage", storage.into())?;
    set(&object, "labels", Uint32Array::from(range.labels.as_slice()).into())?;
    let names = Array::new();
    for name in &range.label_names {
        names.push(&JsValue::from_str(name));
    }
    set(&object, "labelNames", names.into())?;
    set(&object, "lines", JsValue::from_f64(range.lines as f64))?;
    set(&object, "firstTimeLine", count_or_null(range.first_time_line))?;
    let error = match &range.error {
        None => JsValue::NULL,
        Some(error) => {
            let described = Object::new();
            if let Error::Parse { location, message } = error {
                set(&described, "line", JsValue::from_f64(location.line as f64))?;
                set(&described, "column", count_or_null(location.column))?;
                set(&described, "message", JsValue::from_str(message))?;
            } else {
                set(&described, "message", JsValue::from_str(&error.to_string()))?;
            }
            described.into()
        }
    };
    set(&object, "error", error)?;
    Ok(object.into())
}

fn get(object: &JsValue, key: &str) -> accelcal::Result<JsValue> {
    Reflect::get(object, &JsValue::from_str(key)).map_err(|_| Error::data(format!("parsed range: no {key}")))
}

fn floats(object: &JsValue, key: &str) -> accelcal::Result<Vec<f64>> {
    get(object, key)?
        .dyn_into::<Float64Array>()
        .map(|array| array.to_vec())
        .map_err(|_| Error::data(format!("parsed range: {key} is not a Float64Array")))
}

/// A count, line number or byte offset of a range.
fn whole(value: &JsValue, key: &str) -> accelcal::Result<u64> {
    crate::whole_number(&format!("range {key}"), value.as_f64().unwrap_or(f64::NAN))
}

fn from_object(object: &JsValue) -> accelcal::Result<ParsedRange> {
    let labels = get(object, "labels")?
        .dyn_into::<Uint32Array>()
        .map(|array| array.to_vec())
        .map_err(|_| Error::data("parsed range: labels is not a Uint32Array"))?;
    let names = get(object, "labelNames")?
        .dyn_into::<Array>()
        .map_err(|_| Error::data("parsed range: labelNames is not an array"))?;
    let label_names: Vec<String> = names.iter().map(|name| name.as_string().unwrap_or_default()).collect();
    let first_time_line = get(object, "firstTimeLine")?;
    let first_time_line =
        if first_time_line.is_null() { None } else { Some(whole(&first_time_line, "firstTimeLine")?) };
    let error = get(object, "error")?;
    let error = if error.is_null() || error.is_undefined() {
        None
    } else {
        let message = get(&error, "message")?.as_string().unwrap_or_default();
        let line = get(&error, "line")?;
        if line.is_undefined() {
            Some(Error::data(message))
        } else {
            let column = get(&error, "column")?;
            let column = if column.is_null() { None } else { Some(whole(&column, "column")?) };
            Some(Error::parse(whole(&line, "line")?, column, message))
        }
    };
    Ok(ParsedRange {
        time_s: floats(object, "time")?,
        channels: [floats(object, "x")?, floats(object, "y")?, floats(object, "z")?],
        omega_rad_s: floats(object, "omega")?,
        temperature_c: floats(object, "temperature")?,
        labels,
        label_names,
        lines: whole(&get(object, "lines")?, "lines")?,
        first_time_line,
        error,
    })
}

#[wasm_bindgen(typescript_custom_section)]
pub const RANGE_TYPESCRIPT: &'static str = include_str!("../ts/ranges.d.ts");
