//! Streaming import of raw logger files: bytes in, [`SampleBlock`]s out.
//!
//! [`RawReader`] is push-based. Give it the file in chunks of any size and split anywhere; each
//! [`RawReader::push`] returns the rows completed so far, and [`RawReader::finish`] the last one. The
//! reader keeps only the unfinished line and, until the layout is known, the first lines it sniffs, so
//! its memory is bounded whatever the file size. The same code serves the CLI and the browser.
//!
//! It reads CSV, TSV, semicolon- and whitespace-separated text, with or without a header, with CRLF or
//! LF line ends, an optional UTF-8 byte order mark, `#` comment lines and blank lines, and decimal
//! commas when the delimiter is a semicolon or a tab. Fields are split by csv-core and numbers parsed
//! by fast-float2, except on the fast path below. The layout (delimiter, header, columns) is sniffed from the first lines unless the
//! [`ReadOptions`] fix it; [`ReaderHeader`] says what was chosen and why.
//!
//! One line is one row: a line break always ends a row, even inside quotes, so that a chunk can be
//! cut at any line end. Fields may be quoted (`"1.5"`, `"acc x"`); an unterminated quote ends with
//! its line. A row must have as many fields as the first row (or the header); numbers must be finite
//! (`NaN`, `inf` and `1e999` are errors naming their line and column). The state between pushes is
//! the unfinished last line (at most [`MAX_LINE_BYTES`]) and, before the layout is known, at most
//! [`SNIFF_BYTES`] of sniffed lines; the sniffer decides only from whole lines within those bytes, so
//! its decision does not depend on where the chunks were cut.
//!
//! Ranges of a log can be parsed elsewhere (other threads, web workers) by a [`RangeParser`], in any
//! order; [`OrderedRanges`] merges them into the reader in file order, with the same blocks, line
//! numbers and errors as [`RawReader::push`].
//!
//! Quote-free lines of plain decimals take a fast path (fields found by byte search, numbers read
//! as exact fixed-point values); it gives the general path's values bit for bit and leaves every
//! other line, and every error, to the general path.

mod layout;
pub(crate) mod lines;
mod ordered;
mod ranges;

pub(crate) use self::layout::check_encoding;
use self::lines::{LabelTable, Layout, LineParser, Rows};
pub use self::ordered::{OrderedRanges, RangeParts};
pub use self::ranges::{ParsedRange, RangeParser, split_whole_lines};
use crate::raw::SampleBlock;
use crate::{Error, Result};
use std::fmt;

/// Longest line accepted (bytes).
pub const MAX_LINE_BYTES: usize = 1 << 20;
/// Most fields accepted in one line.
pub const MAX_FIELDS: usize = 4096;
/// Most distinct labels accepted in a label column.
pub const MAX_LABELS: usize = 4096;
/// Content lines the sniffer looks at.
pub const SNIFF_LINES: usize = 64;
/// Bytes buffered at most before the sniffer decides with what it has.
pub const SNIFF_BYTES: usize = 1 << 20;
/// The start of a large first chunk goes to the sniffer in pieces of this size: an ordinary log shows
/// its [`SNIFF_LINES`] lines in the first piece, and only that piece is copied.
const SNIFF_PIECE_BYTES: usize = 64 << 10;

/// How fields are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delimiter {
    Comma,
    Tab,
    Semicolon,
    /// Runs of spaces and tabs.
    Whitespace,
}

impl Delimiter {
    pub fn name(self) -> &'static str {
        match self {
            Delimiter::Comma => "comma",
            Delimiter::Tab => "tab",
            Delimiter::Semicolon => "semicolon",
            Delimiter::Whitespace => "whitespace",
        }
    }

    /// Parses `comma`/`,`, `tab`/`\t`, `semicolon`/`;`, `whitespace`/`space`.
    pub fn parse(text: &str) -> Option<Delimiter> {
        match text.trim_matches(' ').to_ascii_lowercase().as_str() {
            "comma" | "," | "csv" => Some(Delimiter::Comma),
            "tab" | "\t" | "\\t" | "tsv" => Some(Delimiter::Tab),
            "semicolon" | ";" => Some(Delimiter::Semicolon),
            "whitespace" | "space" | " " => Some(Delimiter::Whitespace),
            _ => None,
        }
    }
}

impl fmt::Display for Delimiter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A column, by header name or by 1-based index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ColumnRef {
    Name(String),
    /// 1-based.
    Index(usize),
}

impl ColumnRef {
    /// A positive integer is an index; anything else a name.
    pub fn parse(text: &str) -> ColumnRef {
        let text = text.trim();
        match text.parse::<usize>() {
            Ok(index) if index >= 1 => ColumnRef::Index(index),
            _ => ColumnRef::Name(text.to_string()),
        }
    }

    /// Parses a comma-separated list such as `acc_x,acc_y,acc_z` or `2,3,4`.
    pub fn parse_list(text: &str) -> Result<Vec<ColumnRef>> {
        let list: Vec<ColumnRef> = text.split(',').map(ColumnRef::parse).collect();
        if list.len() != 3 || list.iter().any(|c| matches!(c, ColumnRef::Name(n) if n.is_empty())) {
            return Err(Error::invalid(
                "columns",
                format!("expected three column names or 1-based indexes separated by commas, not {text:?}"),
            ));
        }
        Ok(list)
    }
}

impl fmt::Display for ColumnRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ColumnRef::Name(name) => f.write_str(name),
            ColumnRef::Index(index) => write!(f, "{index}"),
        }
    }
}

/// Where sample times come from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum TimeSource {
    /// A column named like a time (`t`, `time`, `timestamp`, `time_ms`, `Time [s]`...), if any.
    #[default]
    Auto,
    /// This column, in seconds (or in the unit its name says: `_ms`, `[us]`...).
    Column(ColumnRef),
    /// A constant sample rate (Hz): sample `i` is at `i / rate` s.
    Rate(f64),
    /// No time.
    None,
}

/// Where the rig's measured angular rate comes from, if anywhere.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum RateSource {
    /// A column named like a rate (`rpm`, `omega`, `omega_rad_s`, `rate_rad_s`...), if any.
    #[default]
    Auto,
    /// This column: in rpm when its name says so, else in rad/s.
    Column(ColumnRef),
    /// No measured rate.
    None,
}

/// Where each sample's temperature comes from, if anywhere.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum TemperatureSource {
    /// A column named like a temperature (`temperature_c`, `temperature`, `temp`, `temp_c`,
    /// `Temperature [°C]`...), if any.
    #[default]
    Auto,
    /// This column, in °C.
    Column(ColumnRef),
    /// No temperature.
    None,
}

/// What to read; every `None` is sniffed from the first lines.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReadOptions {
    pub delimiter: Option<Delimiter>,
    /// Whether the first content line is a header.
    pub header: Option<bool>,
    /// Read `1,5` as 1.5 (only with a semicolon or tab delimiter).
    pub decimal_comma: Option<bool>,
    /// The three channel columns; empty for the default choice.
    pub columns: Vec<ColumnRef>,
    pub time: TimeSource,
    /// A column whose text labels each sample (e.g. the position it was taken in).
    pub label: Option<ColumnRef>,
    /// The centrifuge's measured angular rate per sample.
    pub angular_rate: RateSource,
    /// The sensor's temperature per sample (°C).
    pub temperature: TemperatureSource,
}

impl ReadOptions {
    /// Checks the given sample rate against [`crate::limits::RATE_HZ`]; the reader checks it again
    /// when it settles the layout, so even [`RawReader::new`] never produces an infinite time.
    pub fn validate(&self) -> Result<()> {
        if let TimeSource::Rate(rate) = self.time {
            crate::limits::check_rate("rate", rate)?;
        }
        Ok(())
    }
}

/// What the reader found and chose.
#[derive(Debug, Clone, PartialEq)]
pub struct ReaderHeader {
    pub delimiter: Delimiter,
    /// True when the delimiter was sniffed rather than given.
    pub delimiter_detected: bool,
    pub decimal_comma: bool,
    pub has_header: bool,
    /// Names from the header, or `column 1`, `column 2`... without one.
    pub column_names: Vec<String>,
    /// 0-based indexes of the x, y and z channel columns.
    pub channels: [usize; 3],
    /// Why these channels ("as given", "named like acc_x/acc_y/acc_z", ...).
    pub channel_reason: String,
    /// 0-based index of the time column.
    pub time_column: Option<usize>,
    /// Factor from the time column's unit to seconds.
    pub time_scale: Option<f64>,
    /// The given sample rate.
    pub rate_hz: Option<f64>,
    pub time_reason: String,
    /// 0-based index of the label column.
    pub label_column: Option<usize>,
    /// Distinct labels seen so far; `SampleBlock::labels` index into this.
    pub labels: Vec<String>,
    /// 0-based index of the measured-rate column and its factor to rad/s.
    pub rate_column: Option<(usize, f64)>,
    /// 0-based index of the temperature column (°C).
    pub temperature_column: Option<usize>,
}

impl ReaderHeader {
    pub fn channel_names(&self) -> [&str; 3] {
        self.channels.map(|c| self.column_names.get(c).map_or("", String::as_str))
    }

    /// A short human summary, one fact per line.
    pub fn describe(&self) -> String {
        let names = self.channel_names();
        let mut text = format!(
            "delimiter: {}{}\nheader: {}\nchannels: {}, {}, {} ({})\ntime: {}\n",
            self.delimiter,
            if self.delimiter_detected { " (detected)" } else { "" },
            if self.has_header { "yes" } else { "no" },
            names[0],
            names[1],
            names[2],
            self.channel_reason,
            self.time_reason,
        );
        if self.decimal_comma {
            text.push_str("decimal comma: yes\n");
        }
        if let Some(column) = self.label_column {
            let name = self.column_names.get(column).map_or("", String::as_str);
            text.push_str(&format!("labels: column {name}, {} distinct\n", self.labels.len()));
        }
        if let Some((column, factor)) = self.rate_column {
            let name = self.column_names.get(column).map_or("", String::as_str);
            let unit = if factor == 1.0 { "rad/s" } else { "rpm" };
            text.push_str(&format!("measured rate: column {name}, in {unit}\n"));
        }
        if let Some(column) = self.temperature_column {
            let name = self.column_names.get(column).map_or("", String::as_str);
            text.push_str(&format!("temperature: column {name}, in °C\n"));
        }
        text
    }
}

/// The push-based reader. See the module documentation.
#[derive(Debug)]
pub struct RawReader {
    options: ReadOptions,
    /// Set once the first lines are sniffed.
    layout: Option<Layout>,
    header: Option<ReaderHeader>,
    /// The unfinished last line, or everything until the layout is known.
    pending: Vec<u8>,
    /// Lines fully consumed so far.
    lines_done: u64,
    /// Samples returned so far.
    samples_done: u64,
    labels: LabelTable,
    parser: Option<LineParser>,
    state: State,
    /// How far the sniff buffer was scanned for line ends, and the content lines found in it.
    sniff_scanned: usize,
    sniff_content: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Reading,
    Finished,
    Failed,
}

impl RawReader {
    /// A reader whose options are checked first ([`ReadOptions::validate`]).
    pub fn checked(options: ReadOptions) -> Result<RawReader> {
        options.validate()?;
        Ok(RawReader::new(options))
    }

    pub fn new(options: ReadOptions) -> RawReader {
        RawReader {
            options,
            layout: None,
            header: None,
            pending: Vec::new(),
            lines_done: 0,
            samples_done: 0,
            labels: LabelTable::default(),
            parser: None,
            state: State::Reading,
            sniff_scanned: 0,
            sniff_content: 0,
        }
    }

    /// What was found and chosen; `None` until enough lines have come to decide.
    pub fn header(&self) -> Option<&ReaderHeader> {
        self.header.as_ref()
    }

    /// Lines consumed so far (including header, comments and blank lines).
    pub fn lines_read(&self) -> u64 {
        self.lines_done
    }

    /// Feeds the next chunk; returns the rows it completed (possibly none).
    pub fn push(&mut self, chunk: &[u8]) -> Result<SampleBlock> {
        self.guarded(|reader| reader.push_inner(chunk))
    }

    /// Ends the input; returns the rows of the last, unterminated line if any.
    ///
    /// An input without any data row is an error.
    pub fn finish(&mut self) -> Result<SampleBlock> {
        self.guarded(|reader| {
            let block = reader.finish_inner()?;
            reader.state = State::Finished;
            Ok(block)
        })
    }

    fn guarded(&mut self, work: impl FnOnce(&mut RawReader) -> Result<SampleBlock>) -> Result<SampleBlock> {
        match self.state {
            State::Reading => {}
            State::Finished => return Err(Error::data("the reader was already finished")),
            State::Failed => return Err(Error::data("the reader stopped at an earlier error")),
        }
        let outcome = work(self);
        if outcome.is_err() {
            self.state = State::Failed;
            self.pending = Vec::new();
        }
        outcome
    }

    fn push_inner(&mut self, chunk: &[u8]) -> Result<SampleBlock> {
        let mut rows = Rows::default();
        self.push_into(chunk, &mut rows)?;
        Ok(self.block(rows))
    }

    /// Parses the whole lines of `chunk` (after what is pending) into `rows`.
    fn push_into(&mut self, chunk: &[u8], rows: &mut Rows) -> Result<()> {
        if self.layout.is_none() {
            // Only what the sniffer looks at is copied, a piece at a time until it has seen enough;
            // once the layout is known, the rest of a large first chunk is parsed where it lies (the
            // rows are the same for any chunking).
            if chunk.len() > SNIFF_PIECE_BYTES {
                let mut rest = chunk;
                while self.layout.is_none() && rest.len() > SNIFF_PIECE_BYTES {
                    let (head, tail) = rest.split_at(SNIFF_PIECE_BYTES);
                    self.push_into(head, rows)?;
                    rest = tail;
                }
                return self.push_into(rest, rows);
            }
            self.pending.extend_from_slice(chunk);
            if !self.ready_to_sniff() {
                return Ok(());
            }
            self.sniff(false)?;
            // Parse the complete lines of the sniffed buffer.
            let buffer = std::mem::take(&mut self.pending);
            let end = memchr::memrchr(b'\n', &buffer).map_or(0, |i| i + 1);
            self.parse_complete(&buffer[..end], rows)?;
            self.pending = buffer[end..].to_vec();
            return self.check_pending();
        }
        let mut rest = chunk;
        if !self.pending.is_empty() {
            match memchr::memchr(b'\n', chunk) {
                None => {
                    self.pending.extend_from_slice(chunk);
                    return self.check_pending();
                }
                Some(at) => {
                    let mut line = std::mem::take(&mut self.pending);
                    line.extend_from_slice(&chunk[..=at]);
                    self.parse_complete(&line, rows)?;
                    line.clear();
                    self.pending = line;
                    rest = &chunk[at + 1..];
                }
            }
        }
        let end = memchr::memrchr(b'\n', rest).map_or(0, |i| i + 1);
        self.parse_complete(&rest[..end], rows)?;
        self.pending.extend_from_slice(&rest[end..]);
        self.check_pending()
    }

    fn finish_inner(&mut self) -> Result<SampleBlock> {
        let mut rows = Rows::default();
        if self.layout.is_none() {
            self.sniff(true)?;
        }
        let tail = std::mem::take(&mut self.pending);
        self.parse_complete(&tail, &mut rows)?;
        let block = self.block(rows);
        if self.samples_done == 0 {
            let detail =
                if self.header.as_ref().is_some_and(|h| h.has_header) { " after the header" } else { "" };
            return Err(Error::Format(format!("the input has no data rows{detail}")));
        }
        Ok(block)
    }

    fn ready_to_sniff(&mut self) -> bool {
        if self.pending.len() >= SNIFF_BYTES {
            return true;
        }
        while let Some(offset) = memchr::memchr(b'\n', &self.pending[self.sniff_scanned..]) {
            let start = self.sniff_scanned;
            // The sniffer drops a byte order mark first; count the first line as it will see it.
            let from = if start == 0 && self.pending.starts_with(b"\xef\xbb\xbf") { 3 } else { start };
            if !lines::is_blank_or_comment(&self.pending[from..start + offset]) {
                self.sniff_content += 1;
            }
            self.sniff_scanned = start + offset + 1;
            if self.sniff_content >= SNIFF_LINES {
                return true;
            }
        }
        false
    }

    /// Decides the layout from the buffered start of the input and drops the header line.
    fn sniff(&mut self, final_tail: bool) -> Result<()> {
        if self.pending.starts_with(b"\xef\xbb\xbf") {
            self.pending.drain(..3);
        }
        let sniffed = layout::sniff(&self.options, &self.pending, final_tail)?;
        self.pending.drain(..sniffed.data_start);
        self.lines_done = sniffed.lines_before_data;
        self.parser = Some(LineParser::new(sniffed.layout.delimiter));
        self.layout = Some(sniffed.layout);
        self.header = Some(sniffed.header);
        Ok(())
    }

    fn check_pending(&self) -> Result<()> {
        if self.pending.len() > MAX_LINE_BYTES {
            return Err(Error::parse(
                self.lines_done + 1,
                None,
                format!("no line break within {MAX_LINE_BYTES} bytes: is this a text log?"),
            ));
        }
        Ok(())
    }

    /// Parses whole lines (the last may lack its `\n` only at the end of input).
    fn parse_complete(&mut self, region: &[u8], rows: &mut Rows) -> Result<()> {
        if region.is_empty() {
            return Ok(());
        }
        let Some(layout) = self.layout.as_ref() else {
            return Err(Error::data("the reader has no layout yet"));
        };
        let parser = self.parser.get_or_insert_with(|| LineParser::new(layout.delimiter));
        let lines = parser.parse_region(layout, region, self.lines_done + 1, rows, &mut self.labels)?;
        self.lines_done += lines;
        Ok(())
    }

    /// Packs rows into a block: numbers it, fills times from the rate, publishes new labels.
    fn block(&mut self, rows: Rows) -> SampleBlock {
        let first_sample = self.samples_done;
        let count = rows.len();
        self.samples_done += count as u64;
        let mut time_s = rows.time_s;
        if let Some(header) = self.header.as_mut() {
            if let Some(rate) = header.rate_hz {
                time_s = (0..count as u64).map(|i| (first_sample + i) as f64 / rate).collect();
            }
            if header.labels.len() < self.labels.names.len() {
                header.labels.extend_from_slice(&self.labels.names[header.labels.len()..]);
            }
        }
        SampleBlock {
            first_sample,
            time_s,
            channels: rows.channels,
            labels: rows.labels,
            omega_rad_s: rows.omega,
            temperature_c: rows.temperature,
        }
    }
}

/// Reads a whole in-memory log: `push` then `finish`, the blocks joined.
pub fn read_all(options: ReadOptions, bytes: &[u8]) -> Result<(ReaderHeader, SampleBlock)> {
    let mut reader = RawReader::new(options);
    let mut all = reader.push(bytes)?;
    let last = reader.finish()?;
    append_block(&mut all, last);
    let header = reader.header.take().ok_or_else(|| Error::data("the reader found no layout"))?;
    Ok((header, all))
}

/// Appends `next` to `all` (blocks from the same reader, in order).
pub fn append_block(all: &mut SampleBlock, mut next: SampleBlock) {
    if all.is_empty() && all.time_s.is_empty() && all.labels.is_empty() {
        all.first_sample = next.first_sample;
    }
    all.time_s.append(&mut next.time_s);
    for (mine, theirs) in all.channels.iter_mut().zip(next.channels.iter_mut()) {
        mine.append(theirs);
    }
    all.labels.append(&mut next.labels);
    all.omega_rad_s.append(&mut next.omega_rad_s);
    all.temperature_c.append(&mut next.temperature_c);
}

#[cfg(test)]
mod tests;
