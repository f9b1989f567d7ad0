//! The sniffer: from the first lines of a log to its [`Layout`] and [`ReaderHeader`].
//!
//! It picks the delimiter (the first of tab, semicolon, comma and whitespace that splits every sampled
//! line into the same number of fields, at least two), decides whether the first line is a header (it
//! has a text field where the next line has a number), whether numbers use a decimal comma, and which
//! columns hold the channels, the time and the label.

use super::lines::{LineParser, Rows, is_blank_or_comment, parse_number};
use super::{ColumnRef, Delimiter, RateSource, ReadOptions, ReaderHeader, TemperatureSource, TimeSource};
use crate::raw::reader::lines::{Fields, Layout};
use crate::{Error, Result};

/// A line kept for sniffing: its number and its split fields.
#[derive(Debug)]
pub(crate) struct SniffedLine {
    pub line_no: u64,
    pub text: Vec<u8>,
    /// Byte offset just past the line (after its `\n`) in the sniffed buffer.
    pub end: usize,
}

/// Collects up to `limit` content lines (not blank, not comments) of `buffer`.
///
/// `buffer` holds whole lines; when `final_tail` is true its last line may lack a `\n`.
pub(crate) fn content_lines(buffer: &[u8], final_tail: bool, limit: usize) -> Vec<SniffedLine> {
    let mut lines = Vec::new();
    let mut start = 0;
    let mut line_no = 0;
    while start < buffer.len() && lines.len() < limit {
        let end = match memchr::memchr(b'\n', &buffer[start..]) {
            Some(offset) => start + offset + 1,
            None if final_tail => buffer.len(),
            None => break,
        };
        line_no += 1;
        let line = &buffer[start..end];
        if !is_blank_or_comment(line) {
            let text = line.strip_suffix(b"\n").unwrap_or(line);
            let text = text.strip_suffix(b"\r").unwrap_or(text);
            lines.push(SniffedLine { line_no, text: text.to_vec(), end });
        }
        start = end;
    }
    lines
}

/// Checks the start of the input for encodings the reader does not take.
pub(crate) fn check_encoding(buffer: &[u8]) -> Result<()> {
    if buffer.starts_with(&[0xff, 0xfe]) || buffer.starts_with(&[0xfe, 0xff]) {
        return Err(Error::Format(
            "the input is UTF-16 text (it starts with a UTF-16 byte order mark); save it as UTF-8"
                .to_string(),
        ));
    }
    if let Some(position) = memchr::memchr(0, buffer) {
        let line = memchr::memchr_iter(b'\n', &buffer[..position]).count() + 1;
        return Err(Error::Format(format!(
            "the input has a NUL byte on line {line}: it looks like binary data or UTF-16 text, not a text log"
        )));
    }
    Ok(())
}

/// The fields of each sampled line.
type SplitLines = Vec<Vec<Vec<u8>>>;

/// Splits every sampled line with `delimiter`; `None` when the line counts disagree or are below 2.
fn split_all(delimiter: Delimiter, lines: &[SniffedLine]) -> Result<SplitLines> {
    let mut parser = LineParser::new(delimiter);
    let mut split = Vec::with_capacity(lines.len());
    for line in lines {
        let count = parser.split(delimiter, &line.text, line.line_no)?;
        split.push((0..count).map(|i| parser.field(i).to_vec()).collect());
    }
    Ok(split)
}

fn consistent(split: &[Vec<Vec<u8>>]) -> bool {
    match split.first() {
        Some(first) => first.len() >= 2 && split.iter().all(|fields| fields.len() == first.len()),
        None => false,
    }
}

fn is_number(field: &[u8], decimal_comma: bool) -> bool {
    let mut scratch = Vec::new();
    parse_number(field, decimal_comma, &mut scratch).is_ok()
}

/// The result of sniffing: what the reader needs, what it tells, and where the data start.
#[derive(Debug)]
pub(crate) struct Sniffed {
    pub layout: Layout,
    pub header: ReaderHeader,
    /// Byte offset in the buffer just past the header line (0 without a header).
    pub data_start: usize,
    /// Lines up to and including the header line (0 without a header).
    pub lines_before_data: u64,
}

pub(crate) fn sniff(options: &ReadOptions, buffer: &[u8], final_tail: bool) -> Result<Sniffed> {
    // Only the first SNIFF_BYTES count, and only whole lines among them, so that the decision does not
    // depend on how the input was cut into chunks.
    let window = &buffer[..buffer.len().min(super::SNIFF_BYTES)];
    let lines = content_lines(window, final_tail && window.len() == buffer.len(), super::SNIFF_LINES);
    check_encoding(&window[..lines.last().map_or(window.len(), |line| line.end)])?;
    if lines.is_empty() {
        if window.len() == super::SNIFF_BYTES {
            // Blank and comment lines may come first; the unbroken line is the one after them.
            let line = memchr::memchr_iter(b'\n', window).count() as u64 + 1;
            return Err(Error::parse(
                line,
                None,
                format!(
                    "no complete data line in the first {} bytes (only comments, blank lines or one \
                     unfinished line): is this a text log?",
                    super::SNIFF_BYTES
                ),
            ));
        }
        return Err(Error::Format("the input has no data: it is empty or holds only comments".to_string()));
    }

    // Delimiter.
    let (delimiter, delimiter_detected, split) = match options.delimiter {
        Some(delimiter) => (delimiter, false, split_all(delimiter, &lines)?),
        None => {
            // The first delimiter that splits every line alike; failing that (a ragged row among the
            // first lines), the one that splits most lines like the first, so the row is reported.
            let mut found = None;
            let mut best: Option<(usize, Delimiter, SplitLines)> = None;
            for candidate in [Delimiter::Tab, Delimiter::Semicolon, Delimiter::Comma, Delimiter::Whitespace] {
                let split = split_all(candidate, &lines)?;
                if consistent(&split) {
                    found = Some((candidate, split));
                    break;
                }
                let first_count = split.first().map_or(0, Vec::len);
                let agreeing = split.iter().filter(|fields| fields.len() == first_count).count();
                if first_count >= 2 && best.as_ref().is_none_or(|(most, _, _)| agreeing > *most) {
                    best = Some((agreeing, candidate, split));
                }
            }
            let found = found.or(best.map(|(_, candidate, split)| (candidate, split)));
            match found {
                Some((delimiter, split)) => (delimiter, true, split),
                None => {
                    return Err(Error::parse(
                        lines[0].line_no,
                        None,
                        "cannot tell the delimiter: no tab, semicolon, comma or whitespace splits the first \
                         lines into the same number of fields (at least two)",
                    ));
                }
            }
        }
    };

    // Decimal comma.
    let comma_allowed = matches!(delimiter, Delimiter::Semicolon | Delimiter::Tab);
    let decimal_comma = match options.decimal_comma {
        Some(true) if !comma_allowed => {
            return Err(Error::invalid(
                "decimal comma",
                format!("a decimal comma needs a semicolon or tab delimiter, not {}", delimiter.name()),
            ));
        }
        Some(choice) => choice,
        None => {
            comma_allowed
                && split
                    .iter()
                    .flatten()
                    .any(|field| field.contains(&b',') && !is_number(field, false) && is_number(field, true))
        }
    };

    // Header.
    let first = &split[0];
    let has_header = match options.header {
        Some(choice) => choice,
        None => match split.get(1) {
            Some(second) => first
                .iter()
                .zip(second)
                .any(|(a, b)| !is_number(a, decimal_comma) && is_number(b, decimal_comma)),
            None => first.iter().any(|a| !is_number(a, decimal_comma)),
        },
    };
    let field_count = first.len();
    let column_names: Vec<String> = if has_header {
        first.iter().map(|name| String::from_utf8_lossy(name).into_owned()).collect()
    } else {
        (1..=field_count).map(|i| format!("column {i}")).collect()
    };
    let data: &[Vec<Vec<u8>>] = if has_header { &split[1..] } else { &split[..] };
    if let Some((index, fields)) = data.iter().enumerate().find(|(_, fields)| fields.len() != field_count) {
        let line_no = lines[index + usize::from(has_header)].line_no;
        return Err(Error::parse(
            line_no,
            None,
            format!("expected {field_count} fields, found {}", fields.len()),
        ));
    }
    let numeric: Vec<bool> = (0..field_count)
        .map(|column| !data.is_empty() && data.iter().all(|fields| is_number(&fields[column], decimal_comma)))
        .collect();

    let columns = Columns { names: &column_names, has_header };

    // Label column.
    let label = match &options.label {
        Some(reference) => Some(columns.resolve(reference, "label")?),
        None => None,
    };

    // Time column or rate.
    let (time, rate_hz, time_reason) = match &options.time {
        TimeSource::None => (None, None, "no time: none asked for".to_string()),
        TimeSource::Rate(rate) => {
            crate::limits::check_rate("rate", *rate)?;
            (None, Some(*rate), format!("time from the given rate, {rate} Hz"))
        }
        TimeSource::Column(reference) => {
            let column = columns.resolve(reference, "time column")?;
            let scale = time_scale(&column_names[column]).unwrap_or(1.0);
            let reason = format!("time from column {} as given", column_names[column]);
            (Some((column, scale)), None, reason)
        }
        TimeSource::Auto => {
            let found = if has_header {
                (0..field_count).find_map(|column| {
                    let scale = time_scale(&column_names[column])?;
                    (numeric[column] && Some(column) != label).then_some((column, scale))
                })
            } else {
                None
            };
            match found {
                Some((column, scale)) => {
                    let unit = if scale == 1.0 { String::new() } else { format!(", scaled by {scale} to s") };
                    let reason =
                        format!("time from column {} (named like a time){unit}", column_names[column]);
                    (Some((column, scale)), None, reason)
                }
                None => {
                    (None, None, "no time: no column is named like a time and no rate was given".to_string())
                }
            }
        }
    };
    let time_column = time.map(|(column, _)| column);
    // A column named like a time is no default channel, even when the time comes from a rate.
    let named_time = |c: usize| has_header && time_scale(&column_names[c]).is_some();

    // The rig's measured rate.
    let omega = match &options.angular_rate {
        RateSource::None => None,
        RateSource::Column(reference) => {
            let column = columns.resolve(reference, "rate column")?;
            if Some(column) == time_column || Some(column) == label {
                return Err(Error::invalid(
                    "rate column",
                    "the rate column is also the time or label column",
                ));
            }
            Some((column, rate_factor(&column_names[column]).unwrap_or(1.0)))
        }
        RateSource::Auto if has_header => (0..field_count).find_map(|column| {
            let factor = rate_factor(&column_names[column])?;
            (numeric[column] && Some(column) != time_column && Some(column) != label)
                .then_some((column, factor))
        }),
        RateSource::Auto => None,
    };
    let named_rate = |c: usize| omega.is_some_and(|(column, _)| column == c);

    // The sensor's temperature.
    let rate_column = omega.map(|(column, _)| column);
    let temperature = match &options.temperature {
        TemperatureSource::None => None,
        TemperatureSource::Column(reference) => {
            let column = columns.resolve(reference, "temperature column")?;
            if Some(column) == time_column || Some(column) == label || Some(column) == rate_column {
                return Err(Error::invalid(
                    "temperature column",
                    "the temperature column is also the time, label or rate column",
                ));
            }
            Some(column)
        }
        TemperatureSource::Auto if has_header => (0..field_count).find(|&column| {
            is_temperature_name(&column_names[column])
                && numeric[column]
                && Some(column) != time_column
                && Some(column) != label
                && Some(column) != rate_column
        }),
        TemperatureSource::Auto => None,
    };
    let named_temperature = |c: usize| temperature == Some(c);

    // Channels.
    let (channels, channel_reason) = if !options.columns.is_empty() {
        if options.columns.len() != 3 {
            return Err(Error::invalid(
                "columns",
                format!("give exactly three channel columns, not {}", options.columns.len()),
            ));
        }
        let mut chosen = [0; 3];
        for (slot, reference) in chosen.iter_mut().zip(&options.columns) {
            *slot = columns.resolve(reference, "columns")?;
        }
        if chosen[0] == chosen[1] || chosen[0] == chosen[2] || chosen[1] == chosen[2] {
            return Err(Error::invalid("columns", "the three channel columns must differ"));
        }
        (chosen, "as given".to_string())
    } else {
        match named_channels(&column_names, has_header) {
            Some((chosen, pattern)) => (chosen, format!("named like {pattern}")),
            None => {
                let free: Vec<usize> = (0..field_count)
                    .filter(|&c| {
                        Some(c) != time_column
                            && Some(c) != label
                            && !named_time(c)
                            && !named_rate(c)
                            && !named_temperature(c)
                    })
                    .collect();
                let numeric_free: Vec<usize> = free.iter().copied().filter(|&c| numeric[c]).collect();
                // With fewer than three numeric columns, the last three columns are taken anyway, so
                // that the first field that is not a number is reported with its line and column.
                let (candidates, all_numeric) =
                    if numeric_free.len() >= 3 { (numeric_free, true) } else { (free, false) };
                if candidates.len() < 3 {
                    return Err(Error::invalid(
                        "columns",
                        format!(
                            "no columns are named like ux/uy/uz, x/y/z or acc_x/acc_y/acc_z, and three channel \
                             columns are needed but there are only {}; the columns are: {}",
                            candidates.len(),
                            column_names.join(", ")
                        ),
                    ));
                }
                let last = &candidates[candidates.len() - 3..];
                let reason = if !all_numeric {
                    "the last three columns (fewer than three are numeric)"
                } else if has_header {
                    "the last three numeric columns (none are named like ux/uy/uz, x/y/z or acc_x/acc_y/acc_z)"
                } else {
                    "the last three numeric columns (the file has no header)"
                };
                ([last[0], last[1], last[2]], reason.to_string())
            }
        }
    };
    if let Some(label) = label
        && channels.contains(&label)
    {
        return Err(Error::invalid("label", "the label column is also a channel column"));
    }
    if let Some((column, _)) = omega
        && channels.contains(&column)
    {
        return Err(Error::invalid("rate column", "the rate column is also a channel column"));
    }
    if let Some(column) = temperature
        && channels.contains(&column)
    {
        return Err(Error::invalid("temperature column", "the temperature column is also a channel column"));
    }

    let (data_start, lines_before_data) = if has_header { (lines[0].end, lines[0].line_no) } else { (0, 0) };
    // Half the shortest sniffed data row: rows are rarely much shorter than the first ones.
    let min_line_bytes =
        lines[usize::from(has_header)..].iter().map(|l| l.text.len() + 1).min().unwrap_or(2) / 2;
    let fields = Fields { channels, time, label, omega, temperature };
    let layout = Layout { delimiter, decimal_comma, field_count, fields, min_line_bytes };
    let header = ReaderHeader {
        delimiter,
        delimiter_detected,
        decimal_comma,
        has_header,
        column_names,
        channels,
        channel_reason,
        time_column,
        time_scale: time.map(|(_, scale)| scale),
        rate_hz,
        time_reason,
        label_column: label,
        labels: Vec::new(),
        rate_column: omega,
        temperature_column: temperature,
    };
    // The sample lines must parse under the layout too: report the first problem now.
    let mut parser = LineParser::new(delimiter);
    let mut rows = Rows::default();
    let mut table = super::lines::LabelTable::default();
    for line in &lines[usize::from(has_header)..] {
        parser.parse_region(&layout, &line.text, line.line_no, &mut rows, &mut table)?;
    }
    Ok(Sniffed { layout, header, data_start, lines_before_data })
}

struct Columns<'a> {
    names: &'a [String],
    has_header: bool,
}

impl Columns<'_> {
    /// The 0-based index of a column given by name (exact, then case-insensitive) or 1-based index.
    fn resolve(&self, reference: &ColumnRef, parameter: &str) -> Result<usize> {
        match reference {
            ColumnRef::Index(index) => {
                if *index >= 1 && *index <= self.names.len() {
                    Ok(index - 1)
                } else {
                    Err(Error::invalid(
                        parameter,
                        format!("column {index} does not exist: the file has {} columns", self.names.len()),
                    ))
                }
            }
            ColumnRef::Name(name) => {
                let wanted = name.trim();
                let found = if self.has_header {
                    self.names.iter().position(|n| n == wanted).or_else(|| {
                        let mut matches =
                            self.names.iter().enumerate().filter(|(_, n)| n.eq_ignore_ascii_case(wanted));
                        match (matches.next(), matches.next()) {
                            (Some((index, _)), None) => Some(index),
                            _ => None,
                        }
                    })
                } else {
                    None
                };
                found.ok_or_else(|| {
                    let available = if self.has_header {
                        format!("the columns are: {}", self.names.join(", "))
                    } else {
                        format!("the file has no header; use 1-based indexes 1..{}", self.names.len())
                    };
                    Error::invalid(parameter, format!("no column named {wanted:?}; {available}"))
                })
            }
        }
    }
}

/// A column name reduced for matching: lower case, unit in brackets dropped, separators as `_`.
fn normalized(name: &str) -> (String, Option<String>) {
    let lower = name.trim().to_lowercase();
    let (base, unit) = match lower.find(['[', '(']) {
        Some(at) => {
            let unit = lower[at + 1..].trim_end_matches([']', ')']).trim().to_string();
            (lower[..at].to_string(), Some(unit))
        }
        None => (lower, None),
    };
    let base: String =
        base.trim().chars().map(|c| if c == ' ' || c == '-' || c == '.' { '_' } else { c }).collect();
    (base.trim_matches('_').to_string(), unit)
}

/// Channel name patterns, in order of preference; `{}` stands for the axis letter.
const CHANNEL_PATTERNS: [&str; 9] =
    ["u{}", "{}", "acc_{}", "acc{}", "a{}", "accel_{}", "accel{}", "acceleration_{}", "{}_acc"];

fn named_channels(names: &[String], has_header: bool) -> Option<([usize; 3], String)> {
    if !has_header {
        return None;
    }
    let normalized: Vec<String> = names.iter().map(|n| normalized(n).0).collect();
    for pattern in CHANNEL_PATTERNS {
        let mut chosen = [0; 3];
        let mut all = true;
        for (slot, axis) in chosen.iter_mut().zip(["x", "y", "z"]) {
            let wanted = pattern.replace("{}", axis);
            match normalized.iter().position(|n| *n == wanted) {
                Some(index) => *slot = index,
                None => all = false,
            }
        }
        if all {
            let shown: Vec<String> = ["x", "y", "z"].iter().map(|a| pattern.replace("{}", a)).collect();
            return Some((chosen, shown.join("/")));
        }
    }
    None
}

/// Whether `name` looks like a temperature column in °C: `temperature_c`, `temperature`, `temp`,
/// `temp_c`, `temp_degc`, `sensor_temp`, `Temperature [°C]`... (not kelvin or fahrenheit).
fn is_temperature_name(name: &str) -> bool {
    let (base, unit) = normalized(name);
    if unit.as_deref().is_some_and(|u| !matches!(u, "c" | "°c" | "degc" | "deg_c" | "celsius")) {
        return false;
    }
    let stem = ["_degc", "_deg_c", "_celsius", "_c"]
        .iter()
        .find_map(|suffix| base.strip_suffix(suffix))
        .unwrap_or(&base);
    let stem = ["sensor_", "imu_", "chip_", "die_"].iter().find_map(|p| stem.strip_prefix(p)).unwrap_or(stem);
    matches!(stem, "temperature" | "temp")
}

/// When `name` looks like a time column, the factor from its unit to seconds.
/// The factor to rad/s of a column named like an angular rate: `rpm`, `speed_rpm`, `omega`,
/// `omega_rad_s`, `rate_rad_s`, `w_rad_s`, `Rate [rpm]`...; `None` for other names.
fn rate_factor(name: &str) -> Option<f64> {
    let lower = name.trim().to_ascii_lowercase();
    let compact: String = lower.chars().filter(|c| c.is_ascii_alphanumeric()).collect();
    let rpm = std::f64::consts::TAU / 60.0;
    if compact == "rpm" || compact.ends_with("rpm") {
        return Some(rpm);
    }
    let named = ["omega", "omegarads", "raterads", "wrads", "angularrate", "angularraterads", "omegaradpers"];
    named.contains(&compact.as_str()).then_some(1.0)
}

fn time_scale(name: &str) -> Option<f64> {
    let (base, bracket_unit) = normalized(name);
    let unit_scale = |unit: &str| match unit {
        "" | "s" | "sec" | "secs" | "seconds" => Some(1.0),
        "ms" => Some(1e-3),
        "us" | "µs" => Some(1e-6),
        "ns" => Some(1e-9),
        _ => None,
    };
    let (stem, suffix_unit) = match base.rsplit_once('_') {
        Some((stem, unit)) if unit_scale(unit).is_some() => (stem.to_string(), Some(unit.to_string())),
        _ => (base.clone(), None),
    };
    let stems = ["t", "time", "timestamp", "times", "ts", "elapsed", "seconds", "sec", "secs"];
    if !stems.contains(&stem.as_str()) {
        return None;
    }
    let unit = bracket_unit.or(suffix_unit).unwrap_or_default();
    unit_scale(&unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_names() {
        let cases = [
            ("t", Some(1.0)),
            ("Time", Some(1.0)),
            ("timestamp", Some(1.0)),
            ("time_s", Some(1.0)),
            ("Time [ms]", Some(1e-3)),
            ("t_us", Some(1e-6)),
            ("time (s)", Some(1.0)),
            ("samples", None),
            ("x", None),
            ("time [furlong]", None),
        ];
        for (name, expected) in cases {
            assert_eq!(time_scale(name), expected, "{name}");
        }
    }

    #[test]
    fn channel_names() {
        let names = |list: &[&str]| list.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let cases: [(&[&str], Option<[usize; 3]>); 5] = [
            (&["t", "ux", "uy", "uz"], Some([1, 2, 3])),
            (&["time", "X", "Y", "Z"], Some([1, 2, 3])),
            (&["part", "samples", "acc_x", "acc_y", "acc_z", "gyr_x"], Some([2, 3, 4])),
            (&["Acc X [g]", "Acc Y [g]", "Acc Z [g]"], Some([0, 1, 2])),
            (&["a", "b", "c"], None),
        ];
        for (list, expected) in cases {
            assert_eq!(named_channels(&names(list), true).map(|(c, _)| c), expected, "{list:?}");
        }
    }
}
