//! Ranges of a log parsed elsewhere (another thread, another web worker).
//!
//! A [`RangeParser`] carries the layout that a [`RawReader`] sniffed; it turns a range of whole
//! lines into a [`ParsedRange`] without knowing what came before: its lines are numbered from 1, its
//! labels have their own table, and the time check stops at its first row. [`RawReader::push_parsed`]
//! then merges the range in order: it shifts line numbers, renumbers labels into the reader's table,
//! checks the time across the cut, and numbers the samples. The blocks are those that
//! [`RawReader::push`] gives on the same bytes, and an error is the one it would report first.
//!
//! A range holds whole lines, each ending in `\n`. A range of arbitrary bytes is cut by
//! [`split_whole_lines`] into the bytes up to its first line end (they finish the line left over
//! from the range before), the whole lines after it, and the unfinished rest;
//! [`super::OrderedRanges`] puts the three back in file order.

use super::lines::{Fields, LabelTable, Layout, LineParser, Rows, time_goes_back};
use super::{Delimiter, MAX_LABELS, RawReader};
use crate::raw::SampleBlock;
use crate::{Error, Result};

/// Parses ranges of whole lines with a layout sniffed by a [`RawReader`].
#[derive(Debug, Clone, PartialEq)]
pub struct RangeParser {
    pub(crate) layout: Layout,
}

/// The rows of one range, columnar, with what the merge needs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParsedRange {
    pub time_s: Vec<f64>,
    pub channels: [Vec<f64>; 3],
    /// Measured rate (rad/s) per row, when the layout has a rate column.
    pub omega_rad_s: Vec<f64>,
    /// Temperature (°C) per row, when the layout has a temperature column.
    pub temperature_c: Vec<f64>,
    /// Indexes into `label_names`.
    pub labels: Vec<u32>,
    /// This range's labels in order of first appearance.
    pub label_names: Vec<String>,
    /// Lines the range held (up to its error, if any).
    pub lines: u64,
    /// Line of the first row with a time, counted from 1 in the range.
    pub first_time_line: Option<u64>,
    /// The first error in the range, its line counted from 1 in the range; the rows before it are kept.
    pub error: Option<Error>,
}

impl ParsedRange {
    pub fn len(&self) -> usize {
        self.channels[0].len()
    }

    /// Its columns of one length (each optional column empty or full) and every label an index into
    /// `label_names`: what the merge assumes of a range that crossed a boundary (a worker's message).
    pub fn check(&self) -> Result<()> {
        let len = self.len();
        let fits = |column: usize| column == 0 || column == len;
        if self.channels.iter().any(|c| c.len() != len)
            || ![self.time_s.len(), self.labels.len(), self.omega_rad_s.len(), self.temperature_c.len()]
                .into_iter()
                .all(fits)
        {
            return Err(Error::data("parsed range: its columns differ in length"));
        }
        if self.labels.iter().any(|&l| l as usize >= self.label_names.len()) {
            return Err(Error::data("parsed range: a label index is out of range"));
        }
        Ok(())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Cuts `bytes` into the part up to its first `\n`, the whole lines after it, and the unfinished
/// rest: returns the two cut offsets. Without a `\n`, everything is the first part.
pub fn split_whole_lines(bytes: &[u8]) -> (usize, usize) {
    match memchr::memchr(b'\n', bytes) {
        None => (bytes.len(), bytes.len()),
        Some(first) => {
            let last = memchr::memrchr(b'\n', bytes).unwrap_or(first);
            (first + 1, last + 1)
        }
    }
}

impl RangeParser {
    /// Parses `bytes`, whole lines (the last may lack its `\n` only at the end of the input).
    pub fn parse(&self, bytes: &[u8]) -> ParsedRange {
        let mut out = ParsedRange::default();
        self.parse_into(bytes, &mut out);
        out
    }

    /// [`RangeParser::parse`] into `out`, whose vectors are cleared and reused (their capacity kept),
    /// so that a caller parsing range after range allocates only while the ranges grow.
    pub fn parse_into(&self, bytes: &[u8], out: &mut ParsedRange) {
        let mut parser = LineParser::new(self.layout.delimiter);
        let mut rows = Rows {
            time_s: std::mem::take(&mut out.time_s),
            first_time_line: None,
            channels: std::mem::take(&mut out.channels),
            labels: std::mem::take(&mut out.labels),
            omega: std::mem::take(&mut out.omega_rad_s),
            temperature: std::mem::take(&mut out.temperature_c),
        };
        rows.clear();
        let mut labels = LabelTable::default();
        let outcome = parser.parse_region(&self.layout, bytes, 1, &mut rows, &mut labels);
        let (lines, error) = match outcome {
            Ok(lines) => (lines, None),
            Err(error) => {
                let line = match &error {
                    Error::Parse { location, .. } => location.line.saturating_sub(1),
                    _ => 0,
                };
                (line, Some(error))
            }
        };
        *out = ParsedRange {
            time_s: rows.time_s,
            channels: rows.channels,
            omega_rad_s: rows.omega,
            temperature_c: rows.temperature,
            labels: rows.labels,
            label_names: labels.names,
            lines,
            first_time_line: rows.first_time_line,
            error,
        };
    }

    /// The layout as text, to hand to another worker ([`RangeParser::from_text`] reads it back).
    pub fn to_text(&self) -> String {
        let layout = &self.layout;
        let optional = |value: Option<usize>| value.map_or("-".to_string(), |v| v.to_string());
        format!(
            "{} {} {} {} {} {} {} {} {} {} {} {} {}",
            layout.delimiter.name(),
            u8::from(layout.decimal_comma),
            layout.field_count,
            layout.fields.channels[0],
            layout.fields.channels[1],
            layout.fields.channels[2],
            optional(layout.fields.time.map(|(column, _)| column)),
            layout.fields.time.map_or(0, |(_, scale)| scale.to_bits()),
            optional(layout.fields.label),
            layout.min_line_bytes,
            optional(layout.fields.omega.map(|(column, _)| column)),
            layout.fields.omega.map_or(0, |(_, factor)| factor.to_bits()),
            optional(layout.fields.temperature),
        )
    }

    /// Reads what [`RangeParser::to_text`] wrote.
    pub fn from_text(text: &str) -> Result<RangeParser> {
        let bad = || Error::invalid("range layout", format!("not a layout: {text:?}"));
        let words: Vec<&str> = text.split(' ').collect();
        let [delimiter, comma, count, x, y, z, time, scale, label, min, rate, factor, temperature] =
            words.as_slice()
        else {
            return Err(bad());
        };
        let number = |word: &str| word.parse::<usize>().map_err(|_| bad());
        let optional = |word: &str| if word == "-" { Ok(None) } else { number(word).map(Some) };
        let field_count = number(count)?;
        let channels = [number(x)?, number(y)?, number(z)?];
        let scale = f64::from_bits(scale.parse::<u64>().map_err(|_| bad())?);
        let time = optional(time)?.map(|column| (column, scale));
        let label = optional(label)?;
        let factor = f64::from_bits(factor.parse::<u64>().map_err(|_| bad())?);
        let omega = optional(rate)?.map(|column| (column, factor));
        let temperature = optional(temperature)?;
        let in_range = |column: usize| column < field_count;
        if field_count > super::MAX_FIELDS
            || !channels.iter().all(|&c| in_range(c))
            || !time.is_none_or(|(c, s)| in_range(c) && s.is_finite())
            || !label.is_none_or(in_range)
            || !omega.is_none_or(|(c, f)| in_range(c) && f.is_finite())
            || !temperature.is_none_or(in_range)
        {
            return Err(bad());
        }
        let layout = Layout {
            delimiter: Delimiter::parse(delimiter).ok_or_else(bad)?,
            decimal_comma: *comma == "1",
            field_count,
            fields: Fields { channels, time, label, omega, temperature },
            min_line_bytes: number(min)?.max(1),
        };
        Ok(RangeParser { layout })
    }
}

impl RawReader {
    /// A parser for ranges of this log; `None` until the layout is known.
    pub fn range_parser(&self) -> Option<RangeParser> {
        self.layout.clone().map(|layout| RangeParser { layout })
    }

    /// Merges a range parsed by a [`RangeParser`] of this reader; returns its rows as a block.
    ///
    /// The range must follow the bytes pushed so far directly, and those must end at a line end.
    /// Its rows move into the block; the range is left empty, to be parsed into again.
    pub(crate) fn push_parsed(&mut self, range: &mut ParsedRange) -> Result<SampleBlock> {
        self.guarded(|reader| {
            if !reader.pending.is_empty() || reader.layout.is_none() {
                return Err(Error::data("a parsed range must follow a line end, after the layout is known"));
            }
            let previous_time = reader.parser.as_ref().and_then(|p| p.last_time());
            let mut merged = Rows::default();
            let time_column = reader.layout.as_ref().and_then(|l| l.fields.time).map(|(column, _)| column);
            let first_line = reader.lines_done + 1;
            let lines = merge_range(
                &mut merged,
                &mut reader.labels,
                range,
                first_line,
                0,
                previous_time,
                time_column,
            )?;
            reader.lines_done += lines;
            if let Some(&time) = merged.time_s.last()
                && let Some(parser) = reader.parser.as_mut()
            {
                parser.set_last_time(Some(time));
            }
            Ok(reader.block(merged))
        })
    }
}

/// Appends `theirs` to `mine`, leaving `theirs` empty: into a vector without room the whole vector
/// moves (no copy), else the elements do and `theirs` keeps its capacity.
fn move_rows<T>(mine: &mut Vec<T>, theirs: &mut Vec<T>) {
    if mine.is_empty() && mine.capacity() < theirs.len() {
        std::mem::swap(mine, theirs);
    } else {
        mine.append(theirs);
    }
}

/// Appends `range` to `rows`: labels renumbered into `labels`, the time checked across the cut,
/// line numbers shifted. `first_line` is the line number of the region the ranges come from, and
/// `lines_before` the lines of the ranges already merged from it. Returns the range's lines.
fn merge_range(
    rows: &mut Rows,
    labels: &mut LabelTable,
    range: &mut ParsedRange,
    first_line: u64,
    lines_before: u64,
    previous_time: Option<f64>,
    time_column: Option<usize>,
) -> Result<u64> {
    let shift = first_line - 1 + lines_before;
    if !range.label_names.is_empty() {
        let mut renumber = Vec::with_capacity(range.label_names.len());
        for name in &range.label_names {
            let index = labels.intern(name.as_bytes()).map_err(|_| {
                Error::data(format!("more than {MAX_LABELS} distinct labels: is this really a label column?"))
            })?;
            renumber.push(index);
        }
        for label in &mut range.labels {
            *label = renumber.get(*label as usize).copied().unwrap_or(*label);
        }
    }
    // The range checked its own times; the check across the cut is made here.
    let before = rows.time_s.last().copied().or(previous_time);
    if let (Some(previous), Some(&first), Some(column)) = (before, range.time_s.first(), time_column)
        && first < previous
    {
        let line = range.first_time_line.unwrap_or(1) + shift;
        return Err(time_goes_back(line, column, previous, first));
    }
    if let Some(error) = range.error.take() {
        return Err(match error {
            Error::Parse { mut location, message } => {
                location.line += shift;
                Error::Parse { location, message }
            }
            other => other,
        });
    }
    // Into empty rows (a block) the vectors move; into rows with room the elements do.
    if rows.first_time_line.is_none() {
        rows.first_time_line = range.first_time_line.map(|line| line + shift);
    }
    move_rows(&mut rows.time_s, &mut range.time_s);
    for (mine, theirs) in rows.channels.iter_mut().zip(range.channels.iter_mut()) {
        move_rows(mine, theirs);
    }
    move_rows(&mut rows.labels, &mut range.labels);
    move_rows(&mut rows.omega, &mut range.omega_rad_s);
    move_rows(&mut rows.temperature, &mut range.temperature_c);
    Ok(range.lines)
}
