//! The ordered range pipeline: ranges of a log parsed in any order, blocks out in file order.
//!
//! [`OrderedRanges`] is pure state around a [`RawReader`]: no IO, no threads. A driver (the CLI's
//! threads, the page's workers, a test) pushes the start of the file with [`OrderedRanges::push`]
//! until the layout is known, then asks [`OrderedRanges::hand_out`] for range numbers, has each
//! range of bytes parsed wherever it likes ([`RangeParser::parse_parts`]), and gives the parts back
//! with [`OrderedRanges::accept`] in whatever order they come. [`OrderedRanges::next_block`] yields
//! the blocks in file order as soon as the ranges before them have arrived.
//!
//! Invariants:
//! - The blocks, labels, line numbers and the first error are those of [`RawReader::push`] on the
//!   same bytes: a range's lines are numbered once the line counts of the ranges before it are known,
//!   so an error in a late range that arrives first is reported, at its line, only after the earlier
//!   ranges have been merged without an earlier error.
//! - Buffering is bounded: at most `window` ranges are handed out and not yet merged, and the blocks
//!   of the front range are made one at a time, as the driver takes them.
//! - Once a range has arrived with an error, no range after it is handed out.

use super::RawReader;
use super::ranges::{ParsedRange, RangeParser, split_whole_lines};
use crate::raw::SampleBlock;
use crate::{Error, Result};
use std::collections::VecDeque;

/// A range of a log as a parser left it: the bytes before its first line end (they finish the line
/// left over from the range before), its whole lines parsed, and the bytes after its last line end
/// (they start the next range's first line).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RangeParts {
    pub head: Vec<u8>,
    /// `None` when the range holds no whole line.
    pub parsed: Option<ParsedRange>,
    pub tail: Vec<u8>,
    /// The range's length in the file.
    pub bytes: u64,
}

impl RangeParser {
    /// Cuts `bytes` (one range of a log, cut anywhere) at its first and last line end and parses
    /// the whole lines between.
    pub fn parse_parts(&self, bytes: &[u8]) -> RangeParts {
        let (head, whole) = split_whole_lines(bytes);
        RangeParts {
            head: bytes[..head].to_vec(),
            parsed: (whole > head).then(|| self.parse(&bytes[head..whole])),
            tail: bytes[whole..].to_vec(),
            bytes: bytes.len() as u64,
        }
    }
}

/// Which part of the front range is merged next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    Head,
    Parsed,
    Tail,
}

/// Ranges parsed in any order, merged into one reader in file order. See the module documentation.
#[derive(Debug)]
pub struct OrderedRanges {
    reader: RawReader,
    window: usize,
    /// Ranges `0..handed_out` have been handed out.
    handed_out: u64,
    /// Ranges `0..merged` have given all their blocks.
    merged: u64,
    /// Slot `k` holds range `merged + k` once it has arrived.
    waiting: VecDeque<Option<RangeParts>>,
    /// The part of range `merged` that comes next.
    part: Part,
    /// The first range that arrived with an error.
    error_at: Option<u64>,
    /// Bytes merged so far (pushed, and the ranges merged).
    bytes: u64,
    stopped: bool,
    /// The rest of the file as byte ranges, for readers that slice the file themselves.
    plan: Option<BytePlan>,
}

/// Bytes `from..total` of a file in ranges of `range_bytes`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BytePlan {
    from: u64,
    total: u64,
    range_bytes: u64,
}

impl BytePlan {
    /// Where range `index` starts.
    fn start(&self, index: u64) -> u64 {
        self.from.saturating_add(index.saturating_mul(self.range_bytes))
    }
}

impl OrderedRanges {
    /// Merges into `reader`, with at most `window` ranges (at least one) handed out and not merged.
    pub fn new(reader: RawReader, window: usize) -> OrderedRanges {
        OrderedRanges {
            reader,
            window: window.max(1),
            handed_out: 0,
            merged: 0,
            waiting: VecDeque::new(),
            part: Part::Head,
            error_at: None,
            bytes: 0,
            stopped: false,
            plan: None,
        }
    }

    /// Cuts the rest of the file, bytes `from..total` (what was pushed ends at `from`), into ranges
    /// of `range_bytes`, at most `window` handed out and not merged, for a reader that slices the
    /// file itself ([`OrderedRanges::next_byte_range`]).
    pub fn plan_bytes(&mut self, from: u64, total: u64, range_bytes: u64, window: usize) -> Result<()> {
        if range_bytes == 0 || from > total {
            return Err(Error::invalid(
                "byte ranges",
                format!("bad byte counts {from}, {total}, {range_bytes}"),
            ));
        }
        self.set_window(window);
        self.plan = Some(BytePlan { from, total, range_bytes });
        Ok(())
    }

    /// The next planned range, `(index, start, end)` in bytes of the file, or `None` while none may be
    /// handed out (no plan, the window is full, a range had an error, or none is left).
    pub fn next_byte_range(&mut self) -> Option<(u64, u64, u64)> {
        let plan = self.plan?;
        if plan.start(self.handed_out) >= plan.total {
            return None;
        }
        let index = self.hand_out()?;
        Some((index, plan.start(index), plan.start(index + 1).min(plan.total)))
    }

    /// Whether every planned range has been merged (true without a plan).
    pub fn byte_ranges_done(&self) -> bool {
        self.plan.is_none_or(|plan| self.outstanding() == 0 && plan.start(self.handed_out) >= plan.total)
    }

    /// Changes the window; ranges already handed out stay valid.
    pub fn set_window(&mut self, window: usize) {
        self.window = window.max(1);
    }

    /// A parser for the ranges, once the layout is known; `None` before.
    pub fn range_parser(&self) -> Option<RangeParser> {
        self.reader.range_parser()
    }

    /// Feeds bytes in file order, as [`RawReader::push`]: the start of the file until the layout is
    /// known, or a whole file read on one thread. Refused while a range is handed out and not merged.
    pub fn push(&mut self, bytes: &[u8]) -> Result<SampleBlock> {
        self.usable()?;
        if self.outstanding() > 0 {
            return Err(Error::data("bytes pushed in order while parsed ranges are still to be merged"));
        }
        let block = self.reader.push(bytes);
        self.stopped = block.is_err();
        self.bytes += bytes.len() as u64;
        block
    }

    /// Whether [`OrderedRanges::hand_out`] would give a range: the layout is known, the window has
    /// room, and no range handed out so far has an error.
    pub fn room(&self) -> bool {
        !self.stopped
            && self.error_at.is_none()
            && self.outstanding() < self.window as u64
            && self.reader.range_parser().is_some()
    }

    /// The number of the next range to parse (its bytes follow those of the range before it
    /// directly; the first follows the bytes pushed), or `None` when [`OrderedRanges::room`] is false.
    pub fn hand_out(&mut self) -> Option<u64> {
        if !self.room() {
            return None;
        }
        let index = self.handed_out;
        self.handed_out += 1;
        self.waiting.push_back(None);
        Some(index)
    }

    /// Ranges handed out so far; the next one handed out has this number.
    pub fn handed_out(&self) -> u64 {
        self.handed_out
    }

    /// Ranges handed out and not yet merged.
    pub fn outstanding(&self) -> u64 {
        self.handed_out - self.merged
    }

    /// Takes the parts of range `index`, in any order; refuses a range not handed out or given twice.
    pub fn accept(&mut self, index: u64, parts: RangeParts) -> Result<()> {
        self.usable()?;
        if let Some(parsed) = &parts.parsed {
            parsed.check()?;
        }
        let slot = index
            .checked_sub(self.merged)
            .and_then(|k| usize::try_from(k).ok())
            .and_then(|k| self.waiting.get_mut(k))
            .filter(|slot| slot.is_none() && index < self.handed_out)
            .ok_or_else(|| Error::data(format!("range {index} was not handed out, or came twice")))?;
        if parts.parsed.as_ref().is_some_and(|p| p.error.is_some()) {
            self.error_at = Some(self.error_at.map_or(index, |at| at.min(index)));
        }
        *slot = Some(parts);
        Ok(())
    }

    /// The next block in file order, if the ranges it depends on have arrived; `None` otherwise.
    /// Empty blocks are skipped. After an error (returned once) nothing more comes.
    pub fn next_block(&mut self) -> Option<Result<SampleBlock>> {
        while !self.stopped {
            let front = self.waiting.front_mut()?.as_mut()?;
            let block = match self.part {
                Part::Head => {
                    self.part = Part::Parsed;
                    self.reader.push(&front.head)
                }
                Part::Parsed => {
                    self.part = Part::Tail;
                    match front.parsed.as_mut() {
                        Some(parsed) => self.reader.push_parsed(parsed),
                        None => continue,
                    }
                }
                Part::Tail => {
                    let block = self.reader.push(&front.tail);
                    self.bytes += front.bytes;
                    self.waiting.pop_front();
                    self.merged += 1;
                    self.part = Part::Head;
                    block
                }
            };
            match block {
                Ok(block) if block.is_empty() => {}
                Ok(block) => return Some(Ok(block)),
                Err(error) => {
                    self.stopped = true;
                    self.waiting.clear();
                    return Some(Err(error));
                }
            }
        }
        None
    }

    /// Ends the input, as [`RawReader::finish`]; every range handed out must have been merged.
    pub fn finish(&mut self) -> Result<SampleBlock> {
        self.usable()?;
        if self.outstanding() > 0 {
            return Err(Error::data(format!("{} parsed ranges were never merged", self.outstanding())));
        }
        self.stopped = true;
        self.reader.finish()
    }

    /// What the reader found and chose, as [`RawReader::header`].
    pub fn header(&self) -> Option<&super::ReaderHeader> {
        self.reader.header()
    }

    /// Bytes merged so far: those pushed and those of the ranges whose blocks are all out.
    pub fn bytes_merged(&self) -> u64 {
        self.bytes
    }

    fn usable(&self) -> Result<()> {
        if self.stopped {
            return Err(Error::data("the read stopped at an earlier error, or has finished"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::{ColumnRef, ReadOptions, ReaderHeader, append_block, read_all};
    use super::*;

    /// In which order the ranges handed out arrive.
    #[derive(Debug, Clone, Copy)]
    enum Order {
        Sequential,
        /// The last handed out first: every range waits for all after it in the window.
        NewestFirst,
        /// Seeded random picks among the ranges handed out.
        Random(u64),
    }

    /// What an ordered read gave, and whether ranges arrived while earlier ones were pending.
    struct Outcome {
        read: Result<(ReaderHeader, SampleBlock)>,
        arrived_early: bool,
        error_arrived_early: bool,
        handed_out: u64,
    }

    /// Reads `text` through [`OrderedRanges`]: the first `first` bytes pushed (then more ranges in
    /// order until the layout is known), the rest in ranges of `range` bytes parsed when handed out
    /// and accepted in `order`, at most `window` pending.
    fn ordered_read(
        options: &ReadOptions,
        text: &[u8],
        first: usize,
        range: usize,
        window: usize,
        order: Order,
    ) -> Outcome {
        let mut merge = OrderedRanges::new(RawReader::new(options.clone()), window);
        let mut all = SampleBlock::default();
        let (mut arrived_early, mut error_arrived_early) = (false, false);
        let take = |all: &mut SampleBlock, block: SampleBlock| {
            // Blocks come numbered in file order.
            assert_eq!(block.first_sample, all.first_sample + all.len() as u64);
            append_block(all, block);
        };
        let mut read = || -> Result<()> {
            let first = first.min(text.len());
            take(&mut all, merge.push(&text[..first])?);
            let mut ranges = text[first..].chunks(range.max(1));
            // In order until the layout is known, as every driver does.
            let parser = loop {
                if let Some(parser) = merge.range_parser() {
                    break parser;
                }
                match ranges.next() {
                    Some(bytes) => take(&mut all, merge.push(bytes)?),
                    None => return merge.finish().map(|block| take(&mut all, block)),
                }
            };
            let mut pending: Vec<(u64, RangeParts)> = Vec::new();
            let mut state = match order {
                Order::Random(seed) => seed,
                _ => 1,
            };
            let mut ranges = ranges.peekable();
            loop {
                while let Some(block) = merge.next_block() {
                    take(&mut all, block?);
                }
                while ranges.peek().is_some() && merge.room() {
                    let index = merge.hand_out().expect("room");
                    pending.push((index, parser.parse_parts(ranges.next().expect("peeked"))));
                }
                assert!(pending.len() <= window, "at most the window is pending");
                if pending.is_empty() {
                    break;
                }
                let pick = match order {
                    Order::Sequential => 0,
                    Order::NewestFirst => pending.len() - 1,
                    Order::Random(_) => {
                        state ^= state << 13;
                        state ^= state >> 7;
                        state ^= state << 17;
                        (state % pending.len() as u64) as usize
                    }
                };
                let (index, parts) = pending.remove(pick);
                if pending.iter().any(|(earlier, _)| *earlier < index) {
                    arrived_early = true;
                    error_arrived_early |= parts.parsed.as_ref().is_some_and(|p| p.error.is_some());
                }
                merge.accept(index, parts)?;
            }
            take(&mut all, merge.finish()?);
            Ok(())
        };
        let outcome = read();
        let read = outcome.and_then(|()| {
            let header = merge.header().cloned().ok_or_else(|| Error::data("no header"))?;
            Ok((header, all))
        });
        Outcome { read, arrived_early, error_arrived_early, handed_out: merge.handed_out }
    }

    /// One case: the ordered read in every order and window gives the sequential read's blocks and
    /// header, or its error to the line and column; `late_error` says the error lies in the whole lines
    /// of a range after the first (its parser finds it), so that arriving first it waits for the
    /// ranges before it.
    fn check(what: &str, options: &ReadOptions, text: &str, first: usize, range: usize, late_error: bool) {
        let sequential = read_all(options.clone(), text.as_bytes());
        let orders =
            [Order::Sequential, Order::NewestFirst, Order::Random(7), Order::Random(1234), Order::Random(99)];
        let mut error_arrived_early = false;
        for window in [1, 2, 5] {
            for order in orders {
                let outcome = ordered_read(options, text.as_bytes(), first, range, window, order);
                assert_eq!(outcome.read, sequential, "{what}: window {window}, {order:?}");
                if window > 1 && matches!(order, Order::NewestFirst) && outcome.handed_out > 1 {
                    assert!(outcome.arrived_early, "{what}: ranges should arrive out of order");
                }
                error_arrived_early |= outcome.error_arrived_early;
            }
        }
        assert_eq!(
            error_arrived_early, late_error,
            "{what}: a range with an error arrived before earlier ones"
        );
    }

    /// `lines` data lines of a logger's CSV with time (a header and a comment first), `bad` replacing
    /// the data line numbered `bad.0` (1-based among data lines).
    fn log(lines: usize, bad: Option<(usize, &str)>, line_end: &str) -> String {
        let mut text = format!("# logger{line_end}t,ux,uy,uz{line_end}");
        for i in 1..=lines {
            match bad {
                Some((at, line)) if at == i => text.push_str(line),
                _ => text.push_str(&format!(
                    "{:.3},{:.4},{},{:.2}",
                    i as f64 * 0.01,
                    0.1 * i as f64,
                    i % 7,
                    -2.5
                )),
            }
            text.push_str(if i % 50 == 0 { "\n\n# note\n" } else { line_end });
        }
        text
    }

    #[test]
    fn ranges_in_any_order_read_as_one_pass() {
        let plain = ReadOptions::default();
        // Line 2 + 300 of the file is data line 300 (after the comment and header, plus two note
        // lines per 50 data lines before it: 2 + 300 + 2·5 = 312).
        let bad_number = log(400, Some((300, "3.0,1.0,x,2.0")), "\n");
        let time_back = log(400, Some((250, "0.5,1.0,2.0,3.0")), "\n");
        // The line end before the row whose time goes back: a range starting there has it first.
        let back_cut = time_back.find("\n0.5,1.0,2.0,3.0").expect("the bad row");
        let short_row = log(400, Some((390, "3.9,1.0,2.0")), "\n");
        let early_and_late = {
            let text = log(400, Some((120, "1.2,1.0,,2.0")), "\n");
            text.replacen("3.500,", "3.500,nan", 1)
        };
        let unterminated = log(200, None, "\n");
        let cases: [(&str, &str, usize, usize, bool); 13] = [
            ("plain, lines across the cuts", &log(400, None, "\n"), 3000, 1000, false),
            ("CRLF, ranges shorter than a line", &log(300, None, "\r\n"), 3000, 7, false),
            ("ranges of one line end", &log(200, None, "\n"), 2500, 23, false),
            ("unterminated last line", unterminated.trim_end(), 2000, 333, false),
            ("a bad number in a late range", &bad_number, 2000, 500, true),
            ("a bad number in a line across a cut", &bad_number, 2000, 7, false),
            ("the time goes back at a range's first row", &time_back, back_cut - 3 * 400, 400, false),
            ("the time goes back inside a range", &time_back, back_cut - 3 * 400 - 50, 400, true),
            ("a short row in the last range", &short_row, 2000, 600, true),
            ("an earlier error wins over a later one", &early_and_late, 2000, 300, true),
            ("no ranges after the start", &log(80, None, "\n"), 100_000, 100, false),
            ("the layout known only after a few ranges", &log(200, None, "\n"), 10, 50, false),
            ("empty input", "", 0, 10, false),
        ];
        for (what, text, first, range, late_error) in cases {
            check(what, &plain, text, first, range, late_error);
        }
        // Labels: each range has its own table, renumbered into the reader's in order of appearance.
        let mut labelled = String::from("part,ux,uy,uz\n");
        for i in 0..600 {
            labelled.push_str(&format!(
                "{},{},{},{}\n",
                ["x_p", "y_a", "z_rot", "x_a"][(i / 37) % 4],
                i,
                1,
                2
            ));
        }
        let options = ReadOptions { label: Some(ColumnRef::Name("part".into())), ..ReadOptions::default() };
        check("labels", &options, &labelled, 1500, 211, false);
    }

    #[test]
    fn misuse_is_refused() {
        let text = log(200, None, "\n");
        let mut merge = OrderedRanges::new(RawReader::new(ReadOptions::default()), 2);
        assert_eq!(merge.hand_out(), None, "no range before the layout is known");
        assert!(merge.push(&text.as_bytes()[..3000]).is_ok());
        let parser = merge.range_parser().expect("layout known");
        let (first, second) = (merge.hand_out(), merge.hand_out());
        assert_eq!(
            (first, second, merge.hand_out()),
            (Some(0), Some(1), None),
            "the window bounds the ranges"
        );
        assert!(merge.accept(2, RangeParts::default()).is_err(), "not handed out");
        assert!(merge.push(b"1,2,3,4\n").is_err(), "bytes in order while ranges are pending");
        assert!(merge.accept(1, parser.parse_parts(&text.as_bytes()[3100..3200])).is_ok());
        assert!(merge.accept(1, RangeParts::default()).is_err(), "twice");
        assert!(merge.next_block().is_none(), "range 1 waits for range 0");
        assert!(merge.finish().is_err(), "ranges still pending");
    }
}
