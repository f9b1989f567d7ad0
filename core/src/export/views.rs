//! A log's views: the plot inputs of one raw or labelled log (the detection envelope with each plateau
//! marked by the step it went to, none for a labelled log, and the evenly spaced preview samples),
//! made once from a finished session. The CLI's HTML report draws them; the page's worker packs them
//! ([`LogViews::pack`]) and the page opens them once ([`LogViews::unpack`]).

use crate::export::svg::{EnvelopeTrace, PlateauMark, TimeSeries};
use crate::session::SessionResult;
use crate::solve::Calibration;
use crate::{Error, Result};

/// Preview samples kept at most.
const MAX_SERIES: usize = 200_000;

/// First bytes of a packed [`LogViews`], with the layout's version.
const MAGIC: &[u8; 8] = b"acclogv1";

/// The core's plot inputs of one raw or labelled log: the detection envelope with each plateau
/// marked by the step it went to (none for a labelled log) and the evenly spaced preview samples.
#[derive(Debug, Clone, PartialEq)]
pub struct LogViews {
    /// The envelope, its output unit set when drawn.
    pub trace: Option<EnvelopeTrace>,
    /// Preview: x of each sample (seconds when `timed`, else the sample number) and the channels.
    pub preview_x: Vec<f64>,
    pub preview: [Vec<f64>; 3],
    pub timed: bool,
}

impl LogViews {
    /// The views of no log, for the figures of a calibration alone.
    pub fn none() -> LogViews {
        LogViews { trace: None, preview_x: Vec::new(), preview: Default::default(), timed: false }
    }

    /// The views of a finished session: its envelope (raw logs) and its preview.
    pub fn from_session(result: &SessionResult) -> LogViews {
        let p = &result.preview;
        let n = p.time.len().min(p.channels.iter().map(Vec::len).min().unwrap_or(0)).min(MAX_SERIES);
        LogViews {
            trace: EnvelopeTrace::from_session(result, ""),
            preview_x: p.time[..n].to_vec(),
            preview: [p.channels[0][..n].to_vec(), p.channels[1][..n].to_vec(), p.channels[2][..n].to_vec()],
            timed: p.timed,
        }
    }

    /// True when the log was scanned for plateaus (a raw log), so there is a detection plot.
    pub fn has_envelope(&self) -> bool {
        self.trace.is_some()
    }

    /// What the HTML report of a calibration made from this log draws beyond the record: the envelope
    /// in the calibration's unit (raw logs) and the preview compensated by it. The CLI and Python
    /// take these for `Report::envelope` and `Report::time_series`.
    pub fn report_parts(&self, calibration: &Calibration) -> (Option<EnvelopeTrace>, Option<TimeSeries>) {
        let envelope = self.trace(&calibration.output_unit).ok();
        let series = (!self.preview_x.is_empty()).then(|| self.time_series(calibration).ok()).flatten();
        (envelope, series)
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
    pub fn unpack(bytes: &[u8]) -> Result<LogViews> {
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
    pub fn time_series(&self, calibration: &Calibration) -> Result<TimeSeries> {
        TimeSeries::from_samples(self.preview_x.clone(), self.timed, self.preview.clone(), calibration)
    }

    /// The envelope in `unit`; an error for a labelled log.
    pub fn trace(&self, unit: &str) -> Result<EnvelopeTrace> {
        let mut trace = self.trace.clone().ok_or_else(|| {
            Error::data("this log has no envelope (a labelled log is not scanned for plateaus)")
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
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.at.checked_add(n).filter(|&end| end <= self.bytes.len());
        let slice = end.and_then(|end| self.bytes.get(self.at..end));
        let slice = slice.ok_or_else(|| Error::data("log views: the bytes end too early"))?;
        self.at += n;
        Ok(slice)
    }

    fn flag(&mut self) -> Result<bool> {
        Ok(self.take(1)?.first().is_some_and(|&b| b != 0))
    }

    fn len(&mut self) -> Result<usize> {
        let raw = self.take(4)?;
        let array: [u8; 4] = raw.try_into().map_err(|_| Error::data("log views: a length is cut"))?;
        Ok(u32::from_le_bytes(array) as usize)
    }

    fn floats(&mut self) -> Result<Vec<f64>> {
        let n = self.len()?;
        let raw =
            self.take(n.checked_mul(8).ok_or_else(|| Error::data("log views: a length is too large"))?)?;
        Ok(raw.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect())
    }

    fn text(&mut self) -> Result<String> {
        let n = self.len()?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| Error::data("log views: a label is not UTF-8"))
    }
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
