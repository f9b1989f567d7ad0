//! The native parallel path: one region of whole lines split at line ends over the rayon pool.
//!
//! Each part is parsed by its own [`LineParser`] into its own rows and label table; the parts are
//! then joined in order and their labels renumbered into the reader's table. Labels keep their
//! order of first appearance, and an error is the one the single-thread path would report first,
//! so the result is identical to [`LineParser::parse_region`] on the whole region.

use super::lines::{LabelTable, Layout, LineParser, Rows};
use crate::{Error, Result};
use rayon::prelude::*;

/// Regions smaller than this are parsed on the calling thread.
const MIN_PARALLEL_BYTES: usize = 256 * 1024;

/// Parses `region` (whole lines, first one numbered `first_line`) into `rows`; returns lines read.
pub(crate) fn parse_region(
    layout: &Layout,
    region: &[u8],
    first_line: u64,
    rows: &mut Rows,
    labels: &mut LabelTable,
    previous_time: Option<f64>,
) -> Result<u64> {
    let threads = rayon::current_num_threads().max(1);
    if threads == 1 || region.len() < MIN_PARALLEL_BYTES {
        let mut parser = LineParser::new(layout.delimiter);
        parser.set_last_time(previous_time);
        return parser.parse_region(layout, region, first_line, rows, labels);
    }
    let parts = split_at_lines(region, threads);
    let results: Vec<Result<(Rows, LabelTable, u64)>> = parts
        .par_iter()
        .map(|part| {
            let mut parser = LineParser::new(layout.delimiter);
            let mut part_rows = Rows::default();
            let mut part_labels = LabelTable::default();
            // Numbered from 1 here; shifted below once the line counts of earlier parts are known.
            let lines = parser.parse_region(layout, part, 1, &mut part_rows, &mut part_labels)?;
            Ok((part_rows, part_labels, lines))
        })
        .collect();
    let total: usize = results.iter().map(|r| r.as_ref().map_or(0, |(part, _, _)| part.len())).sum();
    rows.reserve(total, layout.time.is_some(), layout.label.is_some());
    let mut lines_before = 0;
    for result in results {
        match result {
            Ok((mut part_rows, part_labels, lines)) => {
                if layout.label.is_some() {
                    let mut renumber = Vec::with_capacity(part_labels.names.len());
                    for name in &part_labels.names {
                        let index = labels.intern(name.as_bytes()).map_err(|_| {
                            Error::data(format!(
                                "more than {} distinct labels: is this really a label column?",
                                super::MAX_LABELS
                            ))
                        })?;
                        renumber.push(index);
                    }
                    for label in &mut part_rows.labels {
                        *label = renumber.get(*label as usize).copied().unwrap_or(*label);
                    }
                }
                // Each part checked its own times; the check across the cut is made here.
                let before = rows.time_s.last().copied().or(previous_time);
                if let (Some(previous), Some(&first), Some((column, _))) =
                    (before, part_rows.time_s.first(), layout.time)
                    && first < previous
                {
                    let line = part_rows.first_time_line.unwrap_or(1) + first_line - 1 + lines_before;
                    return Err(super::lines::time_goes_back(line, column, previous, first));
                }
                if let Some(line) = part_rows.first_time_line.as_mut() {
                    *line += first_line - 1 + lines_before;
                }
                rows.append(&mut part_rows);
                lines_before += lines;
            }
            Err(Error::Parse { mut location, message }) => {
                location.line += first_line - 1 + lines_before;
                return Err(Error::Parse { location, message });
            }
            Err(other) => return Err(other),
        }
    }
    Ok(lines_before)
}

/// Cuts `region` into about `count` parts of similar size, each ending just after a `\n`.
fn split_at_lines(region: &[u8], count: usize) -> Vec<&[u8]> {
    let mut parts = Vec::with_capacity(count);
    let mut start = 0;
    for k in 1..count {
        let target = (region.len() * k / count).max(start);
        let Some(offset) = memchr::memchr(b'\n', region.get(target..).unwrap_or(&[])) else {
            break;
        };
        let end = target + offset + 1;
        parts.push(&region[start..end]);
        start = end;
    }
    if start < region.len() {
        parts.push(&region[start..]);
    }
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_end_at_line_ends_and_cover_the_region() {
        let region: Vec<u8> = (0..1000).flat_map(|i| format!("{i},{i},{i}\n").into_bytes()).collect();
        for count in 1..7 {
            let parts = split_at_lines(&region, count);
            assert!(parts.len() <= count);
            assert_eq!(parts.concat(), region);
            assert!(parts.iter().all(|p| p.ends_with(b"\n")));
        }
    }
}
