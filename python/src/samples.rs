//! Samples in memory (a numpy array or a pandas DataFrame's columns) through the core's session, as
//! a log's parsed rows go: the columns are chosen by the core's reader from their names, exactly as
//! for a CSV file with that header, and the samples are handed over in blocks without a Python-side
//! copy.

use accelcal::raw::SampleBlock;
use accelcal::raw::reader::ReaderHeader;
use accelcal::record::DataSet;
use accelcal::session::Analysis;
use accelcal_cli::failure::{CliResult, Failure};
use numpy::ndarray::{ArrayView1, Axis, Slice};

/// Samples handed to the analysis at a time.
const BLOCK_ROWS: usize = 1 << 16;

/// Rows of each column written into the header text the reader sniffs.
const SNIFF_ROWS: usize = 16;

/// One column of the samples, viewed in place.
#[derive(Debug)]
pub enum Column<'a> {
    Numbers(ArrayView1<'a, f64>),
    /// Labels as indexes into `names` (a negative index: no label), e.g. pandas' `factorize` codes.
    Labels {
        codes: ArrayView1<'a, i64>,
        names: Vec<String>,
    },
    /// A column that is neither (text): it only takes its place for the choice of columns.
    Other,
}

/// The samples of one array or DataFrame.
#[derive(Debug)]
pub struct Samples<'a> {
    /// How messages name it (`array`, `DataFrame`, or the caller's name).
    pub name: String,
    pub names: Vec<String>,
    pub columns: Vec<Column<'a>>,
    pub rows: usize,
}

impl Samples<'_> {
    /// A CSV text of the column names and the first rows: what the core's reader chooses the
    /// channel, time, rate and label columns from, as it would for a file with this header.
    fn header_text(&self) -> String {
        let quoted = |text: &str| format!("\"{}\"", text.replace('"', "\"\""));
        let mut text = self.names.iter().map(|n| quoted(n)).collect::<Vec<_>>().join(",");
        text.push('\n');
        for row in 0..self.rows.min(SNIFF_ROWS) {
            let fields: Vec<String> = self
                .columns
                .iter()
                .map(|column| match column {
                    // Only whether a column is numeric matters here; bad values are named later.
                    Column::Numbers(values) => {
                        let value = values[row];
                        if value.is_finite() { format!("{value}") } else { "0".to_string() }
                    }
                    Column::Labels { codes, names } => usize::try_from(codes[row])
                        .ok()
                        .and_then(|code| names.get(code))
                        .map_or_else(|| quoted("?"), |name| quoted(name)),
                    Column::Other => quoted("text"),
                })
                .collect();
            text.push_str(&fields.join(","));
            text.push('\n');
        }
        text
    }

    /// The reader's choice of columns for these names, from the session's reading half.
    pub fn layout(&self, reader: &mut accelcal::raw::reader::RawReader) -> CliResult<ReaderHeader> {
        if self.rows == 0 {
            return Err(Failure::input(format!("{}: no samples (0 rows)", self.name)));
        }
        let in_name = |error: accelcal::Error| Failure::input(format!("{}: {error}", self.name));
        reader.push(self.header_text().as_bytes()).map_err(in_name)?;
        reader.finish().map_err(in_name)?;
        let mut header = reader
            .header()
            .cloned()
            .ok_or_else(|| Failure::input(format!("{}: no samples found", self.name)))?;
        if let Some(column) = header.label_column
            && let Some(Column::Labels { names, .. }) = self.columns.get(column)
        {
            header.labels = names.clone();
        }
        Ok(header)
    }

    fn numbers(&self, column: usize, role: &str) -> CliResult<&ArrayView1<'_, f64>> {
        match self.columns.get(column) {
            Some(Column::Numbers(values)) => Ok(values),
            _ => Err(Failure::input(format!(
                "{}: the {role} column {:?} is not numeric",
                self.name,
                self.names.get(column).map_or("", String::as_str)
            ))),
        }
    }

    /// Every sample, block after block, into `analysis`; `progress` is told the rows done.
    pub fn feed(
        &self,
        header: &ReaderHeader,
        analysis: &mut Analysis,
        progress: &mut dyn FnMut(u64, u64) -> CliResult,
    ) -> CliResult {
        let channels = [
            self.numbers(header.channels[0], "channel")?,
            self.numbers(header.channels[1], "channel")?,
            self.numbers(header.channels[2], "channel")?,
        ];
        let time = match header.time_column {
            Some(column) => Some((self.numbers(column, "time")?, header.time_scale.unwrap_or(1.0))),
            None => None,
        };
        let omega = match header.rate_column {
            Some((column, factor)) => Some((self.numbers(column, "rate")?, factor)),
            None => None,
        };
        let temperature = match header.temperature_column {
            Some(column) => Some(self.numbers(column, "temperature")?),
            None => None,
        };
        let labels = match header.label_column.and_then(|c| self.columns.get(c)) {
            Some(Column::Labels { codes, names }) => Some((codes, names.len())),
            Some(_) => {
                return Err(Failure::input(format!("{}: the label column holds no labels", self.name)));
            }
            None => None,
        };
        let column_name = |column: usize| self.names.get(column).map_or("", String::as_str).to_string();
        let mut block = SampleBlock::default();
        let mut previous_time: Option<f64> = None;
        let mut start = 0;
        while start < self.rows {
            let end = (start + BLOCK_ROWS).min(self.rows);
            block.first_sample = start as u64;
            for (axis, values) in channels.iter().enumerate() {
                let out = &mut block.channels[axis];
                out.clear();
                out.extend(values.slice_axis(Axis(0), Slice::from(start..end)).iter().copied());
                if let Some(offset) = out.iter().position(|v| !v.is_finite()) {
                    return Err(Failure::input(format!(
                        "{}: row {}, column {:?}: {} is not a finite number",
                        self.name,
                        start + offset,
                        column_name(header.channels[axis]),
                        out[offset]
                    )));
                }
            }
            block.time_s.clear();
            if let Some((values, scale)) = time {
                for (offset, value) in values.slice_axis(Axis(0), Slice::from(start..end)).iter().enumerate()
                {
                    let t = value * scale;
                    let row = start + offset;
                    let name = column_name(header.time_column.unwrap_or(0));
                    if !t.is_finite() {
                        return Err(Failure::input(format!(
                            "{}: row {row}, column {name:?}: {value} is not a finite time",
                            self.name
                        )));
                    }
                    if let Some(previous) = previous_time
                        && t < previous
                    {
                        return Err(Failure::input(format!(
                            "{}: row {row}, column {name:?}: the time goes back from {previous} s to {t} s",
                            self.name
                        )));
                    }
                    previous_time = Some(t);
                    block.time_s.push(t);
                }
            } else if let Some(rate) = header.rate_hz {
                // As the reader numbers samples of a log without a time column.
                block.time_s.extend((start as u64..end as u64).map(|i| i as f64 / rate));
            }
            block.omega_rad_s.clear();
            if let Some((values, factor)) = omega {
                for (offset, value) in values.slice_axis(Axis(0), Slice::from(start..end)).iter().enumerate()
                {
                    if !value.is_finite() {
                        return Err(Failure::input(format!(
                            "{}: row {}: the rate {value} is not a finite number",
                            self.name,
                            start + offset
                        )));
                    }
                    block.omega_rad_s.push(value * factor);
                }
            }
            block.temperature_c.clear();
            if let Some(values) = temperature {
                let values = values.slice_axis(Axis(0), Slice::from(start..end));
                if let Some(offset) = values.iter().position(|v| !v.is_finite()) {
                    return Err(Failure::input(format!(
                        "{}: row {}: the temperature {} is not a finite number",
                        self.name,
                        start + offset,
                        values[offset]
                    )));
                }
                block.temperature_c.extend(values.iter().copied());
            }
            block.labels.clear();
            if let Some((codes, count)) = labels {
                for (offset, code) in codes.slice_axis(Axis(0), Slice::from(start..end)).iter().enumerate() {
                    match u32::try_from(*code).ok().filter(|&c| (c as usize) < count) {
                        Some(code) => block.labels.push(code),
                        None => {
                            return Err(Failure::input(format!(
                                "{}: row {}: the sample has no label",
                                self.name,
                                start + offset
                            )));
                        }
                    }
                }
            }
            analysis.push_block(&block).map_err(|error| Failure::input(format!("{}: {error}", self.name)))?;
            start = end;
            progress(start as u64, self.rows as u64)?;
        }
        Ok(())
    }

    /// The data set of these samples: the session's plateaus (or label averages) and findings.
    pub fn data_set(
        &self,
        session: accelcal::session::Session,
        progress: &mut dyn FnMut(u64, u64) -> CliResult,
    ) -> CliResult<DataSet> {
        let (mut reader, mut analysis) = session.into_parts();
        let header = self.layout(&mut reader)?;
        self.feed(&header, &mut analysis, progress)?;
        let result = analysis
            .finish(Some(header))
            .map_err(|error| Failure::input(format!("{}: {error}", self.name)))?;
        Ok(DataSet::from_session(self.name.clone(), &result))
    }
}
