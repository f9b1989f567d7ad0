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
    pub fields: Fields,
    /// A lower estimate of the bytes in one data row, to size buffers (from the sniffed lines).
    pub min_line_bytes: usize,
}

/// The fields a layout keeps, by 0-based index.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Fields {
    /// The three channels.
    pub channels: [usize; 3],
    /// The time column and the factor that turns its unit into seconds.
    pub time: Option<(usize, f64)>,
    pub label: Option<usize>,
    /// The measured-rate column and its factor to rad/s.
    pub omega: Option<(usize, f64)>,
    /// The temperature column (°C).
    pub temperature: Option<usize>,
}

/// Rows parsed from one region, columnar.
#[derive(Debug, Default)]
pub(crate) struct Rows {
    pub time_s: Vec<f64>,
    /// Line number of the first row with a time (for the time check across parallel parts).
    pub first_time_line: Option<u64>,
    pub channels: [Vec<f64>; 3],
    pub labels: Vec<u32>,
    /// Measured rate (rad/s) per row, when the layout has a rate column.
    pub omega: Vec<f64>,
    /// Temperature (°C) per row, when the layout has a temperature column.
    pub temperature: Vec<f64>,
}

impl Rows {
    pub fn len(&self) -> usize {
        self.channels[0].len()
    }

    /// Empties every column, keeping their capacity.
    pub fn clear(&mut self) {
        self.time_s.clear();
        self.first_time_line = None;
        for channel in &mut self.channels {
            channel.clear();
        }
        self.labels.clear();
        self.omega.clear();
        self.temperature.clear();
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
    pub fn last_time(&self) -> Option<f64> {
        self.last_time
    }

    /// Continues after rows parsed elsewhere (the parallel path), whose last time was `time`.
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
        rows.reserve(expected_rows, layout.fields.time.is_some(), layout.fields.label.is_some());
        let fast = FastLayout::new(layout);
        while start < region.len() {
            if let Some(fast) = fast.as_ref()
                && let Some(row) = fast.line(region, start)
                && self.take_fast_row(layout, region, &row, line_no, rows, labels)
            {
                line_no += 1;
                lines += 1;
                start = row.next;
                continue;
            }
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

    /// Stores a row the fast path read; false (nothing changed) when the general path must
    /// take the line, so that it reports the error.
    #[inline(always)]
    fn take_fast_row(
        &mut self,
        layout: &Layout,
        region: &[u8],
        row: &FastRow,
        line_no: u64,
        rows: &mut Rows,
        labels: &mut LabelTable,
    ) -> bool {
        let mut time = None;
        if let Some((_, scale)) = layout.fields.time {
            let t = row.values[3] * scale;
            if self.last_time.is_some_and(|previous| t < previous) {
                return false;
            }
            time = Some(t);
        }
        let mut label = None;
        if layout.fields.label.is_some() {
            let text = region.get(row.label.0..row.label.1).unwrap_or(&[]).trim_ascii();
            match labels.intern(text) {
                Ok(index) => label = Some(index),
                Err(_) => return false,
            }
        }
        if let Some(t) = time {
            self.last_time = Some(t);
            if rows.first_time_line.is_none() {
                rows.first_time_line = Some(line_no);
            }
            rows.time_s.push(t);
        }
        if let Some(index) = label {
            rows.labels.push(index);
        }
        if let Some((_, factor)) = layout.fields.omega {
            rows.omega.push(row.values[4] * factor);
        }
        if layout.fields.temperature.is_some() {
            rows.temperature.push(row.values[5]);
        }
        rows.channels[0].push(row.values[0]);
        rows.channels[1].push(row.values[1]);
        rows.channels[2].push(row.values[2]);
        true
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
        let [cx, cy, cz] = layout.fields.channels;
        let (x, y, z) = match (
            self.value(cx, decimal_comma),
            self.value(cy, decimal_comma),
            self.value(cz, decimal_comma),
        ) {
            (Ok(x), Ok(y), Ok(z)) => (x, y, z),
            _ => return Err(self.first_number_error(&[cx, cy, cz], decimal_comma, line_no)),
        };
        if let Some((column, scale)) = layout.fields.time {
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
        if let Some(column) = layout.fields.label {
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
        if let Some((column, factor)) = layout.fields.omega {
            match self.value(column, decimal_comma) {
                Ok(omega) => rows.omega.push(omega * factor),
                Err(_) => return Err(self.first_number_error(&[column], decimal_comma, line_no)),
            }
        }
        if let Some(column) = layout.fields.temperature {
            match self.value(column, decimal_comma) {
                Ok(temperature) => rows.temperature.push(temperature),
                Err(_) => return Err(self.first_number_error(&[column], decimal_comma, line_no)),
            }
        }
        rows.channels[0].push(x);
        rows.channels[1].push(y);
        rows.channels[2].push(z);
        Ok(())
    }
}

/// Longest line the fast path takes; longer ones go to the general path, which enforces the limits.
const FAST_MAX_LINE: usize = 4096;

/// Powers of ten exactly representable as f64.
const POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18,
    1e19, 1e20, 1e21, 1e22,
];

/// What the fast path does with a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Skip,
    /// Parsed into `FastRow::values[slot]`: 0 to 2 the channels, 3 the time, 4 the measured rate, 5
    /// the temperature.
    Number(u8),
    Label,
}

/// The fast path's view of a layout: one separator byte and what each field is for.
///
/// It takes only lines that the general path would read without error and to the same values:
/// fields without quotes, plain decimals without spaces, exponents or more digits than are exact.
/// Anything else it declines, and the general path reads the line.
#[derive(Debug)]
pub(crate) struct FastLayout {
    separator: u8,
    /// The decimal separator besides `.` (`,` with a decimal comma).
    comma: Option<u8>,
    roles: Vec<Role>,
}

/// One line read by the fast path.
#[derive(Debug)]
pub(crate) struct FastRow {
    /// Channels x, y, z, the time (unscaled), the measured rate (unscaled) and the temperature.
    pub values: [f64; 6],
    /// Byte range of the label field in the region.
    pub label: (usize, usize),
    /// Where the next line starts.
    pub next: usize,
}

impl FastLayout {
    pub fn new(layout: &Layout) -> Option<FastLayout> {
        let separator = match layout.delimiter {
            Delimiter::Comma => b',',
            Delimiter::Tab => b'\t',
            Delimiter::Semicolon => b';',
            Delimiter::Whitespace => return None,
        };
        if layout.field_count == 0 || layout.field_count > MAX_FIELDS {
            return None;
        }
        let mut roles = vec![Role::Skip; layout.field_count];
        for (slot, &column) in layout.fields.channels.iter().enumerate() {
            *roles.get_mut(column)? = Role::Number(slot as u8);
        }
        if let Some((column, _)) = layout.fields.time {
            if roles.get(column)? != &Role::Skip {
                return None;
            }
            roles[column] = Role::Number(3);
        }
        if let Some(column) = layout.fields.label {
            if roles.get(column)? != &Role::Skip {
                return None;
            }
            roles[column] = Role::Label;
        }
        if let Some((column, _)) = layout.fields.omega {
            if roles.get(column)? != &Role::Skip {
                return None;
            }
            roles[column] = Role::Number(4);
        }
        if let Some(column) = layout.fields.temperature {
            if roles.get(column)? != &Role::Skip {
                return None;
            }
            roles[column] = Role::Number(5);
        }
        let comma = (layout.decimal_comma && separator != b',').then_some(b',');
        Some(FastLayout { separator, comma, roles })
    }

    /// Reads the line starting at `start`, or `None` to leave it to the general path.
    #[inline(always)]
    pub fn line(&self, region: &[u8], start: usize) -> Option<FastRow> {
        // Blank and comment lines are the general path's.
        match region.get(start) {
            Some(&b) if b == b'#' || b.is_ascii_whitespace() => return None,
            _ => {}
        }
        let mut row = FastRow { values: [0.0; 6], label: (0, 0), next: 0 };
        let mut at = start;
        let last = self.roles.len() - 1;
        for (index, &role) in self.roles.iter().enumerate() {
            let end = match role {
                Role::Number(slot) => {
                    let (value, end) = fast_number(region, at, self.comma)?;
                    row.values[slot as usize] = value;
                    end
                }
                Role::Skip | Role::Label => {
                    let rest = region.get(at..)?;
                    let end =
                        memchr::memchr3(self.separator, b'\n', b'"', rest).map_or(region.len(), |i| at + i);
                    if role == Role::Label {
                        row.label = (at, end);
                    }
                    end
                }
            };
            // The field must end at the separator, or at the line's end for the last field.
            match region.get(end) {
                Some(&b) if b == self.separator && index < last => at = end + 1,
                Some(b'\n') if index == last => {
                    row.next = end + 1;
                }
                Some(b'\r') if index == last && matches!(region.get(end + 1), None | Some(b'\n')) => {
                    row.next = (end + 2).min(region.len());
                }
                None if index == last => row.next = region.len(),
                _ => return None,
            }
        }
        if row.next - start > FAST_MAX_LINE {
            return None;
        }
        Some(row)
    }
}

/// Appends the decimal digits from `at` to `mantissa` (wrapping); returns where they end.
#[inline(always)]
fn read_digits(bytes: &[u8], mut at: usize, mantissa: &mut u64) -> usize {
    while let Some(&b) = bytes.get(at) {
        let digit = b.wrapping_sub(b'0');
        if digit > 9 {
            break;
        }
        *mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(digit));
        at += 1;
    }
    at
}

/// The optional sign and the integer digits at `at`: whether negative, their value, how many there
/// are and where they end; `None` without a digit.
#[inline(always)]
fn sign_and_integer(bytes: &[u8], mut at: usize) -> Option<(bool, u64, usize, usize)> {
    let negative = match bytes.get(at) {
        Some(b'-') => {
            at += 1;
            true
        }
        Some(b'+') => {
            at += 1;
            false
        }
        _ => false,
    };
    let mut mantissa = 0;
    let integer_start = at;
    at = read_digits(bytes, at, &mut mantissa);
    let digits = at - integer_start;
    (digits > 0).then_some((negative, mantissa, digits, at))
}

/// Parses `[+-]digits[.digits]` at `start`; the value and where the number ends.
///
/// Exact: with at most 19 digits, a mantissa below 2^53 and at most 22 decimals, both the mantissa
/// and the power of ten are exact doubles, so one division (or none) gives the correctly rounded
/// value, which is what the general parser returns. Other forms give `None`.
///
/// Digit runs of up to seven are read eight bytes at a time (SWAR); longer runs and numbers close
/// to the end of the region take the byte loop, which gives the same result.
#[inline(always)]
fn fast_number(bytes: &[u8], start: usize, comma: Option<u8>) -> Option<(f64, usize)> {
    let (negative, mut mantissa, integer_digits, mut at) = sign_and_integer(bytes, start)?;
    if integer_digits > 7 {
        return fast_number_bytewise(bytes, start, comma);
    }
    let mut decimals = 0;
    if let Some(&next) = bytes.get(at)
        && (next == b'.' || Some(next) == comma)
    {
        at += 1;
        let Some(fraction_word) = load_word(bytes, at) else {
            return fast_number_bytewise(bytes, start, comma);
        };
        decimals = leading_digits(fraction_word);
        if decimals == 0 {
            return None;
        }
        if decimals == 8 {
            return fast_number_bytewise(bytes, start, comma);
        }
        // At most 14 digits in all: the mantissa is below 10^14 < 2^53, exact.
        mantissa = mantissa * POWERS_OF_TEN_U64[decimals] + digits_value(fraction_word, decimals);
        at += decimals;
    }
    // Below 2^53, so the signed conversion (one instruction) is exact.
    let magnitude = mantissa as i64 as f64 / POWERS_OF_TEN[decimals];
    Some((if negative { -magnitude } else { magnitude }, at))
}

/// Powers of ten up to 10^7, for joining the fraction's digits to the integer's.
const POWERS_OF_TEN_U64: [u64; 8] = [1, 10, 100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000];

/// The eight bytes at `at` as a little-endian word (the first byte lowest), if there are eight.
#[inline(always)]
fn load_word(bytes: &[u8], at: usize) -> Option<u64> {
    let eight: [u8; 8] = bytes.get(at..at.checked_add(8)?)?.try_into().ok()?;
    Some(u64::from_le_bytes(eight))
}

/// How many of the word's bytes, from the first, are ASCII digits (0 to 8).
#[inline(always)]
fn leading_digits(word: u64) -> usize {
    // A digit byte has the high nibble 3, and adding 6 keeps it 3. A carry out of a byte happens
    // only from a byte of 0xFA or more, which is not a digit, so it cannot hide an earlier one.
    let high = word & 0xF0F0_F0F0_F0F0_F0F0;
    let after_six = (word.wrapping_add(0x0606_0606_0606_0606) & 0xF0F0_F0F0_F0F0_F0F0) >> 4;
    let not_digit = (high | after_six) ^ 0x3333_3333_3333_3333;
    (not_digit.trailing_zeros() / 8) as usize
}

/// The value of the first `count` (1 to 7) digit bytes of the word.
#[inline(always)]
fn digits_value(word: u64, count: usize) -> u64 {
    // Moved to the top so that the bytes left empty are leading zeros, then summed in pairs,
    // fours and eights (each step multiplies the earlier, more significant, half by 10^k).
    let digits = (word & 0x0F0F_0F0F_0F0F_0F0F) << (8 * (8 - count));
    let pairs = (digits.wrapping_mul((10 << 8) + 1) >> 8) & 0x00FF_00FF_00FF_00FF;
    let fours = (pairs.wrapping_mul((100 << 16) + 1) >> 16) & 0x0000_FFFF_0000_FFFF;
    fours.wrapping_mul((10_000 << 32) + 1) >> 32
}

/// The byte-at-a-time form of [`fast_number`], for long digit runs and the region's last bytes.
fn fast_number_bytewise(bytes: &[u8], start: usize, comma: Option<u8>) -> Option<(f64, usize)> {
    let (negative, mut mantissa, integer_digits, mut at) = sign_and_integer(bytes, start)?;
    let mut decimals = 0;
    if let Some(&b) = bytes.get(at)
        && (b == b'.' || Some(b) == comma)
    {
        at += 1;
        let fraction_start = at;
        at = read_digits(bytes, at, &mut mantissa);
        decimals = at - fraction_start;
        if decimals == 0 {
            return None;
        }
    }
    if integer_digits + decimals > 19 || mantissa > (1 << 53) || decimals >= POWERS_OF_TEN.len() {
        return None;
    }
    let magnitude = mantissa as f64 / POWERS_OF_TEN[decimals];
    Some((if negative { -magnitude } else { magnitude }, at))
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
    use proptest::prelude::*;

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
    fn fast_numbers_equal_the_general_parser() {
        let mut scratch = Vec::new();
        for text in [
            "0",
            "-0",
            "+0",
            "1.5",
            "-2.447903",
            "0.000083",
            "9007199254740992",
            "9007199254740993",
            "123456789.0123456789",
            "1234567890123456789",
            "0.0000000000000000000001",
            "-12,5",
            "00012.50",
        ] {
            let comma = text.contains(',').then_some(b',');
            let general = parse_number(text.as_bytes(), comma.is_some(), &mut scratch).unwrap();
            // Alone (the byte loop) and followed by a field (eight bytes at a time).
            let line = format!("{text};12345678\n");
            let (in_line, _) = fast_number(line.as_bytes(), 0, comma).unwrap_or((f64::NAN, 0));
            if !in_line.is_nan() {
                assert_eq!(in_line.to_bits(), general.to_bits(), "{text} in a line");
            }
            match fast_number(text.as_bytes(), 0, comma) {
                Some((value, end)) => {
                    assert_eq!(value.to_bits(), general.to_bits(), "{text}");
                    assert_eq!(end, text.len(), "{text}");
                }
                // Only numbers beyond the exact range are declined.
                None => assert!(
                    [
                        "9007199254740993",
                        "123456789.0123456789",
                        "1234567890123456789",
                        "0.0000000000000000000001"
                    ]
                    .contains(&text),
                    "{text} declined"
                ),
            }
        }
        for text in ["", "-", ".5", "1.", "1e3", "1.5e-3", " 1", "1 ", "nan", "0x1", "--1", "1.2.3"] {
            let taken = fast_number(text.as_bytes(), 0, None).filter(|&(_, end)| end == text.len());
            assert!(taken.is_none(), "{text:?} taken");
        }
    }

    /// A random decimal: sign, integer digits, optional fraction, in the ranges the fast path takes
    /// and beyond them.
    fn decimal() -> impl Strategy<Value = String> {
        (0..3usize, "[0-9]{1,21}", proptest::option::of("[0-9]{1,24}")).prop_map(
            |(sign, integer, fraction)| {
                let sign = ["", "-", "+"][sign];
                match fraction {
                    Some(fraction) => format!("{sign}{integer}.{fraction}"),
                    None => format!("{sign}{integer}"),
                }
            },
        )
    }

    /// A field as logs write them: mostly plain decimals, sometimes what only the general path reads.
    fn field() -> impl Strategy<Value = String> {
        prop_oneof![
            6 => decimal(),
            1 => decimal().prop_map(|d| format!(" {d} ")),
            1 => decimal().prop_map(|d| format!("\"{d}\"")),
            1 => (decimal(), -30..30i32).prop_map(|(d, e)| format!("{d}e{e}")),
            1 => "[a-z#\" ]{0,4}",
            1 => Just(String::new()),
        ]
    }

    /// A random layout and lines for it: delimiter, columns, time and label, comments, blank lines,
    /// CRLF ends, short and long rows.
    fn region() -> impl Strategy<Value = (Layout, String)> {
        (0..3usize, 3..7usize, any::<bool>(), any::<bool>(), any::<bool>(), any::<u64>()).prop_flat_map(
            |(delimiter, field_count, time, label, crlf, seed)| {
                let delimiter = [Delimiter::Comma, Delimiter::Semicolon, Delimiter::Tab][delimiter];
                let separator = [",", ";", "\t"][match delimiter {
                    Delimiter::Comma => 0,
                    Delimiter::Semicolon => 1,
                    _ => 2,
                }];
                // Columns from a seeded permutation.
                let mut order: Vec<usize> = (0..field_count).collect();
                let mut state = seed | 1;
                for i in (1..order.len()).rev() {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    order.swap(i, (state % (i as u64 + 1)) as usize);
                }
                let channels = [order[0], order[1], order[2]];
                let time = (time && field_count > 3).then(|| (order[3], 1e-3));
                let label = (label && field_count > 4).then(|| order[4]);
                // Sometimes a rate column where no label is.
                let omega = (label.is_none() && field_count > 4 && seed % 2 == 0).then(|| (order[4], 0.5));
                // Sometimes a temperature column in the sixth field.
                let temperature = (field_count > 5 && seed % 5 == 1).then(|| order[5]);
                let decimal_comma = delimiter != Delimiter::Comma && seed % 3 == 0;
                let fields = Fields { channels, time, label, omega, temperature };
                let layout = Layout { delimiter, decimal_comma, field_count, fields, min_line_bytes: 4 };
                let line = proptest::collection::vec(field(), field_count - 1..field_count + 2).prop_map(
                    move |fields| {
                        let fields: Vec<String> = if decimal_comma {
                            fields.into_iter().map(|f| f.replace('.', ",")).collect()
                        } else {
                            fields
                        };
                        fields.join(separator)
                    },
                );
                let lines = proptest::collection::vec(
                    prop_oneof![8 => line, 1 => Just(String::new()), 1 => Just("# note".to_string())],
                    1..40,
                );
                (
                    Just(layout),
                    lines.prop_map(move |lines| {
                        let end = if crlf { "\r\n" } else { "\n" };
                        lines.join(end)
                    }),
                )
            },
        )
    }

    /// The rows of `region` read line by line by the general path alone.
    fn general_only(layout: &Layout, region: &[u8]) -> (Result<u64>, Rows, Vec<String>) {
        let mut parser = LineParser::new(layout.delimiter);
        let mut rows = Rows::default();
        let mut labels = LabelTable::default();
        let mut outcome = Ok(0);
        for (k, line) in region.split_inclusive(|&b| b == b'\n').enumerate() {
            if let Err(error) = parser.parse_line(layout, line, k as u64 + 1, &mut rows, &mut labels) {
                outcome = Err(error);
                break;
            }
            outcome = Ok(k as u64 + 1);
        }
        (outcome, rows, labels.names)
    }

    fn bits(values: &[f64]) -> Vec<u64> {
        values.iter().map(|v| v.to_bits()).collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn fast_number_is_the_general_parser(text in decimal(), comma in any::<bool>()) {
            let text = if comma { text.replace('.', ",") } else { text };
            let mut scratch = Vec::new();
            let general = parse_number(text.as_bytes(), comma, &mut scratch);
            if let Some((value, end)) = fast_number(text.as_bytes(), 0, comma.then_some(b',')) {
                prop_assert_eq!(end, text.len());
                prop_assert_eq!(Ok(value.to_bits()), general.map(f64::to_bits));
            }
        }

        /// The word-at-a-time path (a number with bytes after it) against the general parser,
        /// whatever follows the number.
        #[test]
        fn fast_number_in_a_line_is_the_general_parser(
            text in decimal(),
            comma in any::<bool>(),
            after in "[;\t\n\r ,.a-z0-9]{0,12}",
        ) {
            let text = if comma { text.replace('.', ",") } else { text };
            let separator = if comma { ";" } else { "," };
            let line = format!("{text}{separator}{after}");
            let mut scratch = Vec::new();
            let general = parse_number(text.as_bytes(), comma, &mut scratch);
            if let Some((value, end)) = fast_number(line.as_bytes(), 0, comma.then_some(b',')) {
                prop_assert_eq!(end, text.len());
                prop_assert_eq!(Ok(value.to_bits()), general.map(f64::to_bits));
            }
            // Everything within the exact range is taken, whatever comes after it.
            let digits = text.bytes().filter(u8::is_ascii_digit).count();
            let decimals = text.split([',', '.']).nth(1).map_or(0, str::len);
            if digits <= 15 && decimals <= 22 {
                prop_assert!(fast_number(line.as_bytes(), 0, comma.then_some(b',')).is_some(), "{line:?}");
            }
        }

        #[test]
        fn fast_path_rows_are_the_general_rows((layout, text) in region()) {
            let (expected, expected_rows, expected_labels) = general_only(&layout, text.as_bytes());
            let mut parser = LineParser::new(layout.delimiter);
            let mut rows = Rows::default();
            let mut labels = LabelTable::default();
            let outcome = parser.parse_region(&layout, text.as_bytes(), 1, &mut rows, &mut labels);
            match (&outcome, &expected) {
                (Ok(lines), Ok(_)) => {
                    prop_assert_eq!(*lines as usize, text.split_inclusive('\n').count());
                    for c in 0..3 {
                        prop_assert_eq!(bits(&rows.channels[c]), bits(&expected_rows.channels[c]));
                    }
                    prop_assert_eq!(bits(&rows.time_s), bits(&expected_rows.time_s));
                    prop_assert_eq!(&rows.labels, &expected_rows.labels);
                    prop_assert_eq!(rows.first_time_line, expected_rows.first_time_line);
                    prop_assert_eq!(labels.names, expected_labels);
                }
                (Err(error), Err(expected)) => prop_assert_eq!(error, expected),
                _ => prop_assert!(false, "fast {:?} general {:?}", outcome, expected),
            }
        }
    }

    #[test]
    fn quoting_cuts_long_fields() {
        assert_eq!(quoted(b"abc"), "\"abc\"");
        assert!(quoted(&[b'a'; 100]).ends_with("\"..."));
        assert_eq!(quoted(&[0xff]), "\"\u{fffd}\"");
    }
}
