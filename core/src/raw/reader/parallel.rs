//! The native parallel path: one region of whole lines split at line ends over the rayon pool.
//!
//! Each part is parsed by its own [`RangeParser`] into its own rows and label table; the parts are
//! then merged in order as the browser's workers' ranges are (`ranges::merge_range`), their labels
//! renumbered into the reader's table. Labels keep their
//! order of first appearance, and an error is the one the single-thread path would report first,
//! so the result is identical to [`LineParser::parse_region`] on the whole region.

use super::lines::{LabelTable, Layout, LineParser, Rows};
use super::ranges::{ParsedRange, RangeParser, merge_range};
use crate::Result;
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
    scratch: &mut Vec<ParsedRange>,
) -> Result<u64> {
    let threads = rayon::current_num_threads().max(1);
    if threads == 1 || region.len() < MIN_PARALLEL_BYTES {
        let mut parser = LineParser::new(layout.delimiter);
        parser.set_last_time(previous_time);
        return parser.parse_region(layout, region, first_line, rows, labels);
    }
    let parts = split_at_lines(region, threads);
    let parser = RangeParser { layout: layout.clone() };
    // Each part parses into a range kept from the last call, so no part allocates once they are big
    // enough: freeing and allocating megabytes per push costs page faults, and with several threads
    // every core's TLB flush.
    if scratch.len() < parts.len() {
        scratch.resize_with(parts.len(), ParsedRange::default);
    }
    parts.par_iter().zip(scratch.par_iter_mut()).for_each(|(part, range)| parser.parse_into(part, range));
    let used = &mut scratch[..parts.len()];
    let total: usize = used.iter().map(ParsedRange::len).sum();
    rows.reserve(total, layout.time.is_some(), layout.label.is_some());
    let time_column = layout.time.map(|(column, _)| column);
    let mut lines_before = 0;
    for range in used {
        lines_before +=
            merge_range(rows, labels, range, first_line, lines_before, previous_time, time_column)?;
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
