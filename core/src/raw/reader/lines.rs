//! Turning complete lines into rows: field splitting (csv-core), number parsing (fast-float2), labels.
//!
//! Everything here works on a region of whole lines and a starting line number, so the same code
//! serves the streaming path, the parallel path and the sniffer.

use super::{Delimiter, MAX_FIELDS, MAX_LABELS, MAX_LINE_BYTES};
use crate::{Error, Result};
use std::collections::HashMap;

/// What the sniffer decided: how to split a line and which fields to keep.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Layout {
    pub delimiter: Delimiter,
    pub decimal_comma: bool,
    /// Fields every data row must have.
    pub field_count: usize,
    /// 0-based field indexes of the three channels.
    pub channels: [usize; 3],
    /// 0-based field index of the time column and the factor that turns its unit into seconds.
    pub time: Option<(usize, f64)>,
    /// 0-based field index of the label column.
    pub label: Option<usize>,
    /// A lower estimate of the bytes in one data row, to size buffers (from the sniffed lines).
    pub min_line_bytes: usize,
}

/// Rows parsed from one region, columnar.
#[derive(Debug, Default)]
pub(crate) struct Rows {
    pub time_s: Vec<f64>,
    /// Line number of the first row with a time (for the time check across parallel parts).
    pub first_time_line: Option<u64>,
    pub channels: [Vec<f64>; 3],
    pub labels: Vec<u32>,
}

impl Rows {
    pub fn len(&self) -> usize {
        self.channels[0].len()
    }

    pub fn reserve(&mut self, additional: usize, time: bool, labels: bool) {
        if time {
            self.time_s.reserve(additional);
        }
        for channel in &mut self.channels {
            channel.reserve(additional);
        }
        if labels {
            self.labels.reserve(additional);
        }
    }

    #[cfg(feature = "parallel")]
    pub fn append(&mut self, other: &mut Rows) {
        if self.first_time_line.is_none() {
            self.first_time_line = other.first_time_line;
        }
        self.time_s.append(&mut other.time_s);
        for (mine, theirs) in self.channels.iter_mut().zip(other.channels.iter_mut()) {
            mine.append(theirs);
        }
        self.labels.append(&mut other.labels);
    }
}

/// Distinct label texts in order of first appearance.
#[derive(Debug, Default, Clone)]
pub(crate) struct LabelTable {
    pub names: Vec<String>,
    index: HashMap<Vec<u8>, u32>,
    last: Option<(Vec<u8>, u32)>,
}

impl LabelTable {
    /// The index of `text`, adding it when new; `None` when the table is full.
    pub fn intern(&mut self, text: &[u8]) -> std::result::Result<u32, InternError> {
        if let Some((last_text, last_index)) = &self.last
            && last_text.as_slice() == text
        {
            return Ok(*last_index);
        }
        let index = match self.index.get(text) {
            Some(&index) => index,
            None => {
                let name = std::str::from_utf8(text).map_err(|_| InternError::NotUtf8)?;
                if self.names.len() >= MAX_LABELS {
                    return Err(InternError::Full);
                }
                let index = self.names.len() as u32;
                self.names.push(name.to_string());
                self.index.insert(text.to_vec(), index);
                index
            }
        };
        match &mut self.last {
            Some((last_text, last_index)) => {
                last_text.clear();
                last_text.extend_from_slice(text);
                *last_index = index;
            }
            None => self.last = Some((text.to_vec(), index)),
        }
        Ok(index)
    }
}

#[derive(Debug)]
pub(crate) enum InternError {
    NotUtf8,
    Full,
}

/// Splits lines into fields and parses the kept ones. Holds reusable buffers only.
#[derive(Debug)]
pub(crate) struct LineParser {
    csv: csv_core::Reader,
    output: Vec<u8>,
    ends: Vec<usize>,
    scratch: Vec<u8>,
    /// Time of the last row parsed (s): the time column must not decrease.
    last_time: Option<f64>,
}

impl LineParser {
    pub fn new(delimiter: Delimiter) -> LineParser {
        let separator = match delimiter {
            Delimiter::Comma => b',',
            Delimiter::Tab => b'\t',
            Delimiter::Semicolon => b';',
            // Not used: whitespace lines are split without csv-core.
            Delimiter::Whitespace => b' ',
        };
        let csv = csv_core::ReaderBuilder::new()
            .delimiter(separator)
            .terminator(csv_core::Terminator::Any(b'\n'))
            .build();
        LineParser { csv, output: vec![0; 256], ends: vec![0; 32], scratch: Vec::new(), last_time: None }
    }

    /// Time of the last row parsed, if any.
    #[cfg(feature = "parallel")]
    pub fn last_time(&self) -> Option<f64> {
        self.last_time
    }

    /// Continues after rows parsed elsewhere (the parallel path), whose last time was `time`.
    #[cfg(feature = "parallel")]
    pub fn set_last_time(&mut self, time: Option<f64>) {
        self.last_time = time;
    }

    /// Splits one line (with or without its final `\n`) into fields; returns their count.
    pub fn split(&mut self, delimiter: Delimiter, line: &[u8], line_no: u64) -> Result<usize> {
        if delimiter == Delimiter::Whitespace {
            return self.split_whitespace(line, line_no);
        }
        let mut input = line;
        let mut out_len = 0;
        let mut ends_len = 0;
        let mut at_end = false;
        loop {
            let (result, read, written, ended) =
                self.csv.read_record(input, &mut self.output[out_len..], &mut self.ends[ends_len..]);
            input = &input[read..];
            out_len += written;
            ends_len += ended;
            match result {
                csv_core::ReadRecordResult::Record => break,
                csv_core::ReadRecordResult::End => break,
                csv_core::ReadRecordResult::InputEmpty => {
                    if at_end {
                        break;
                    }
                    // No terminator in the line: signal its end.
                    at_end = true;
                }
                csv_core::ReadRecordResult::OutputFull => {
                    if self.output.len() >= MAX_LINE_BYTES {
                        return Err(Error::parse(line_no, None, "the line is too long"));
                    }
                    let grown = self.output.len() * 2;
                    self.output.resize(grown, 0);
                }
                csv_core::ReadRecordResult::OutputEndsFull => {
                    if self.ends.len() >= MAX_FIELDS {
                        return Err(Error::parse(
                            line_no,
                            None,
                            format!("more than {MAX_FIELDS} fields in one line"),
                        ));
                    }
                    let grown = self.ends.len() * 2;
                    self.ends.resize(grown, 0);
                }
            }
        }
        if at_end {
            self.csv.reset();
        }
        Ok(ends_len)
    }

    fn split_whitespace(&mut self, line: &[u8], line_no: u64) -> Result<usize> {
        self.output.clear();
        let mut count = 0;
        for field in line.split(|b| b.is_ascii_whitespace()).filter(|f| !f.is_empty()) {
            if count >= MAX_FIELDS {
                return Err(Error::parse(
                    line_no,
                    None,
                    format!("more than {MAX_FIELDS} fields in one line"),
                ));
            }
            self.output.extend_from_slice(field);
            if count >= self.ends.len() {
                let grown = self.ends.len() * 2;
                self.ends.resize(grown, 0);
            }
            self.ends[count] = self.output.len();
            count += 1;
        }
        // Keep the buffer usable by the csv-core path.
        if self.output.len() < 256 {
            self.output.resize(256, 0);
        }
        Ok(count)
    }

    /// Field `index` (0-based) of the line last split, trimmed of ASCII whitespace.
    pub fn field(&self, index: usize) -> &[u8] {
        let start = if index == 0 { 0 } else { self.ends.get(index - 1).copied().unwrap_or(0) };
        let end = self.ends.get(index).copied().unwrap_or(start);
        self.output.get(start..end).unwrap_or(&[]).trim_ascii()
    }

    /// Parses field `index` of the line last split; the problem alone on failure.
    #[inline(always)]
    fn value(&mut self, index: usize, decimal_comma: bool) -> std::result::Result<f64, NumberProblem> {
        let start = if index == 0 { 0 } else { self.ends.get(index - 1).copied().unwrap_or(0) };
        let end = self.ends.get(index).copied().unwrap_or(start);
        let text = self.output.get(start..end).unwrap_or(&[]).trim_ascii();
        parse_number(text, decimal_comma, &mut self.scratch)
    }

    /// The error of the first of `columns` that is not a number.
    #[cold]
    #[inline(never)]
    fn first_number_error(&mut self, columns: &[usize], decimal_comma: bool, line_no: u64) -> Error {
        for &column in columns {
            if let Err(error) = self.number(column, decimal_comma, line_no) {
                return error;
            }
        }
        Error::data("a number failed to parse without a reason")
    }

    /// Parses field `index` of the line last split as a finite number.
    #[inline]
    pub fn number(&mut self, index: usize, decimal_comma: bool, line_no: u64) -> Result<f64> {
        let start = if index == 0 { 0 } else { self.ends.get(index - 1).copied().unwrap_or(0) };
        let end = self.ends.get(index).copied().unwrap_or(start);
        let text = self.output.get(start..end).unwrap_or(&[]).trim_ascii();
        match parse_number(text, decimal_comma, &mut self.scratch) {
            Ok(value) => Ok(value),
            Err(problem) => Err(number_error(line_no, index, problem, text)),
        }
    }

    /// Parses a region of whole lines (each ending in `\n`, the last one possibly not) into `rows`.
    ///
    /// `first_line` is the number of the region's first line. Returns the number of lines read.
    pub fn parse_region(
        &mut self,
        layout: &Layout,
        region: &[u8],
        first_line: u64,
        rows: &mut Rows,
        labels: &mut LabelTable,
    ) -> Result<u64> {
        let mut line_no = first_line;
        let mut start = 0;
        let mut lines = 0;
        // Room for the rows up front: growing four vectors while parsing costs page faults and copies.
        let expected_rows = region.len() / layout.min_line_bytes.max(1) + 1;
        rows.reserve(expected_rows, layout.time.is_some(), layout.label.is_some());
        while start < region.len() {
            let end = match memchr::memchr(b'\n', &region[start..]) {
                Some(offset) => start + offset + 1,
                None => region.len(),
            };
            let line = &region[start..end];
            self.parse_line(layout, line, line_no, rows, labels)?;
            line_no += 1;
            lines += 1;
            start = end;
        }
        Ok(lines)
    }

    fn parse_line(
        &mut self,
        layout: &Layout,
        line: &[u8],
        line_no: u64,
        rows: &mut Rows,
        labels: &mut LabelTable,
    ) -> Result<()> {
        if is_blank_or_comment(line) {
            return Ok(());
        }
        let count = self.split(layout.delimiter, line, line_no)?;
        if count != layout.field_count {
            return Err(Error::parse(
                line_no,
                None,
                format!("expected {} fields, found {count}", layout.field_count),
            ));
        }
        // The hot path: small results, one error branch, the message built only on failure.
        let decimal_comma = layout.decimal_comma;
        let [cx, cy, cz] = layout.channels;
        let (x, y, z) = match (
            self.value(cx, decimal_comma),
            self.value(cy, decimal_comma),
            self.value(cz, decimal_comma),
        ) {
            (Ok(x), Ok(y), Ok(z)) => (x, y, z),
            _ => return Err(self.first_number_error(&[cx, cy, cz], decimal_comma, line_no)),
        };
        if let Some((column, scale)) = layout.time {
            let t = match self.value(column, decimal_comma) {
                Ok(t) => t * scale,
                Err(_) => return Err(self.first_number_error(&[column], decimal_comma, line_no)),
            };
            if let Some(previous) = self.last_time
                && t < previous
            {
                return Err(time_goes_back(line_no, column, previous, t));
            }
            self.last_time = Some(t);
            if rows.first_time_line.is_none() {
                rows.first_time_line = Some(line_no);
            }
            rows.time_s.push(t);
        }
        if let Some(column) = layout.label {
            let index = labels.intern(self.field(column)).map_err(|problem| match problem {
                InternError::NotUtf8 => {
                    Error::parse(line_no, Some(column as u64 + 1), "the label is not valid UTF-8 text")
                }
                InternError::Full => Error::parse(
                    line_no,
                    Some(column as u64 + 1),
                    format!("more than {MAX_LABELS} distinct labels: is this really a label column?"),
                ),
            })?;
            rows.labels.push(index);
        }
        rows.channels[0].push(x);
        rows.channels[1].push(y);
        rows.channels[2].push(z);
        Ok(())
    }
}

/// The error for a time that is earlier than the row before (`column` 0-based).
pub(crate) fn time_goes_back(line_no: u64, column: usize, previous: f64, time: f64) -> Error {
    Error::parse(
        line_no,
        Some(column as u64 + 1),
        format!("the time goes back from {previous} s to {time} s; times must not decrease"),
    )
}

#[cold]
#[inline(never)]
fn number_error(line_no: u64, index: usize, problem: NumberProblem, text: &[u8]) -> Error {
    Error::parse(line_no, Some(index as u64 + 1), problem.message(text))
}

/// True for a line that holds only whitespace, or whose first non-blank byte is `#`.
pub(crate) fn is_blank_or_comment(line: &[u8]) -> bool {
    match line.iter().find(|b| !b.is_ascii_whitespace()) {
        None => true,
        Some(&b) => b == b'#',
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum NumberProblem {
    Empty,
    NotANumber,
    NotFinite,
}

impl NumberProblem {
    pub fn message(self, text: &[u8]) -> String {
        match self {
            NumberProblem::Empty => "expected a number, found an empty field".to_string(),
            NumberProblem::NotANumber => format!("expected a number, found {}", quoted(text)),
            NumberProblem::NotFinite => format!("expected a finite number, found {}", quoted(text)),
        }
    }
}

/// Parses trimmed `text` as a finite number; `decimal_comma` reads `1,5` as 1.5.
#[inline(always)]
pub(crate) fn parse_number(
    text: &[u8],
    decimal_comma: bool,
    scratch: &mut Vec<u8>,
) -> std::result::Result<f64, NumberProblem> {
    if text.is_empty() {
        return Err(NumberProblem::Empty);
    }
    let parsed = if decimal_comma && text.contains(&b',') {
        if text.contains(&b'.') {
            return Err(NumberProblem::NotANumber);
        }
        scratch.clear();
        scratch.extend(text.iter().map(|&b| if b == b',' { b'.' } else { b }));
        fast_float2::parse::<f64, _>(scratch.as_slice())
    } else {
        fast_float2::parse::<f64, _>(text)
    };
    match parsed {
        Ok(value) if value.is_finite() => Ok(value),
        Ok(_) => Err(NumberProblem::NotFinite),
        Err(_) => Err(NumberProblem::NotANumber),
    }
}

/// Field text for a message: quoted, escaped, and cut when long.
pub(crate) fn quoted(text: &[u8]) -> String {
    const LIMIT: usize = 40;
    let shown = String::from_utf8_lossy(&text[..text.len().min(LIMIT)]).into_owned();
    if text.len() > LIMIT { format!("{shown:?}...") } else { format!("{shown:?}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_number(text: &str, decimal_comma: bool, expected: std::result::Result<f64, NumberProblem>) {
        let mut scratch = Vec::new();
        assert_eq!(parse_number(text.as_bytes(), decimal_comma, &mut scratch), expected, "{text:?}");
    }

    #[test]
    fn numbers() {
        check_number("1.5", false, Ok(1.5));
        check_number("-2052", false, Ok(-2052.0));
        check_number("+3e2", false, Ok(300.0));
        check_number("1,5", true, Ok(1.5));
        check_number("1,5", false, Err(NumberProblem::NotANumber));
        check_number("1.5", true, Ok(1.5));
        check_number("1,5.2", true, Err(NumberProblem::NotANumber));
        check_number("", false, Err(NumberProblem::Empty));
        check_number("abc", false, Err(NumberProblem::NotANumber));
        check_number("NaN", false, Err(NumberProblem::NotFinite));
        check_number("inf", false, Err(NumberProblem::NotFinite));
        check_number("-Infinity", false, Err(NumberProblem::NotFinite));
        check_number("1e999", false, Err(NumberProblem::NotFinite));
        check_number("1e-999", false, Ok(0.0));
        check_number("0x10", false, Err(NumberProblem::NotANumber));
    }

    #[test]
    fn quoting_cuts_long_fields() {
        assert_eq!(quoted(b"abc"), "\"abc\"");
        assert!(quoted(&[b'a'; 100]).ends_with("\"..."));
        assert_eq!(quoted(&[0xff]), "\"\u{fffd}\"");
    }
}
