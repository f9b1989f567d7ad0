//! Reading the CLI's inputs: plans, calibrations, and data files in fixed-size chunks.

use crate::checks::with_flags;
use crate::failure::{CliResult, Failure, InFile};
use crate::progress::bytes_bar;
use accelcal::Plan;
use accelcal::export::certificate::Sha256Stream;
use accelcal::formats::calibration_json::read_calibration_json;
use accelcal::formats::imucal_json::read_imucal_json;
use accelcal::formats::plan_toml::read_plan_toml;
use accelcal::formats::sniff::{InputKind, SNIFF_BYTES, sniff};
use accelcal::plan::{PRESET_NAMES, preset};
use accelcal::raw::SampleBlock;
use accelcal::raw::reader::{OrderedRanges, ParsedRange, RangeParts, RawReader, ReadOptions, ReaderHeader};
use accelcal::recognise::Candidates;
use accelcal::solve::Calibration;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Raw files are read in chunks of this size (two in memory: one read while the other is parsed),
/// so memory stays bounded whatever the file size.
pub const CHUNK_BYTES: usize = 8 << 20;

/// The sequential reader (one thread: `RAYON_NUM_THREADS=1`, or each file of a batch) reads and
/// pushes pieces of this size, two buffers going round: a file costs two such buffers and blocks of
/// this much text, which the allocator reuses, rather than page faults on fresh megabytes (a batch of
/// eight 7 MB logs: 10 000 page faults instead of 19 000 with 4 MiB pieces of one read per file).
pub const PUSH_BYTES: usize = 1 << 20;

/// Gravity assumed for imucal files when `--gravity` is not given: the core's imucal default.
pub const IMUCAL_DEFAULT_GRAVITY: f64 = accelcal::formats::imucal_json::IMUCAL_DEFAULT_GRAVITY_M_S2;

/// The options every command with a plan takes.
#[derive(Debug, Clone, clap::Args)]
pub struct PlanArgs {
    /// A preset name (centrifuge12, tumble6, free) or a plan TOML file (see `accelcal plan show`).
    /// Without it, calibrate, detect and evaluate recognise the plan from the data (accelerated
    /// plateaus: centrifuge12; six axis-aligned static orientations: tumble6; else free); a data file
    /// written FILE@PLAN has its own plan.
    #[arg(long, value_name = "NAME|FILE")]
    pub plan: Option<String>,
    /// Local gravity in m/s²; overrides the plan's.
    #[arg(long, value_name = "M_S2", allow_negative_numbers = true)]
    pub gravity: Option<f64>,
}

impl PlanArgs {
    /// The plan, for a command that needs one given.
    pub fn load(&self) -> CliResult<Plan> {
        match &self.plan {
            Some(spec) => load_plan(spec, self.gravity),
            None => Err(Failure::input("this command needs --plan NAME|FILE (a preset or a plan TOML file)")),
        }
    }

    /// The plan given (`file_plan`, from FILE@PLAN, before `--plan`), or recognition from the data.
    pub fn spec(&self, file_plan: Option<&str>) -> CliResult<PlanSpec> {
        match file_plan.or(self.plan.as_deref()) {
            Some(spec) => Ok(PlanSpec::Given(Box::new(load_plan(spec, self.gravity)?))),
            None => {
                if let Some(gravity) = self.gravity {
                    check_gravity(gravity)?;
                }
                Ok(PlanSpec::Recognise(Box::new(Candidates::presets(self.gravity))))
            }
        }
    }
}

/// The plan of a data file: given, or to be recognised from the data among the presets.
#[derive(Debug, Clone)]
pub enum PlanSpec {
    Given(Box<Plan>),
    Recognise(Box<Candidates>),
}

/// A data argument `FILE` or `FILE@PLAN`: split at the last `@` when the whole is not a file and the
/// part after it is a preset or a file.
pub fn split_data_arg(text: &str) -> (PathBuf, Option<String>) {
    if !Path::new(text).exists()
        && let Some((file, plan)) = text.rsplit_once('@')
        && !file.is_empty()
        && (preset(plan).is_some() || Path::new(plan).exists() || Path::new(file).exists())
    {
        return (PathBuf::from(file), Some(plan.to_string()));
    }
    (PathBuf::from(text), None)
}

/// A preset by name, else a TOML file; then the gravity override, then validation.
pub fn load_plan(spec: &str, gravity: Option<f64>) -> CliResult<Plan> {
    let mut plan = match preset(spec) {
        Some(plan) => plan,
        None => {
            let path = Path::new(spec);
            if !path.exists() {
                return Err(Failure::input(format!(
                    "invalid --plan: \"{spec}\" is neither a preset ({}) nor a file",
                    PRESET_NAMES.join(", ")
                )));
            }
            let text = read_text(path)?;
            read_plan_toml(&text).in_file(path)?
        }
    };
    if let Some(gravity) = gravity {
        check_gravity(gravity)?;
        plan.rig.set_gravity_m_s2(gravity);
    }
    plan.validate().map_err(|error| Failure::input(format!("plan {spec}: {error}")))?;
    Ok(plan)
}

pub fn check_gravity(gravity: f64) -> CliResult {
    accelcal::limits::check_gravity("gravity", gravity)
        .map_err(|error| with_flags(error, &[("gravity", "--gravity")], ""))
}

/// A calibration file: accelcal's JSON, or imucal's (recognised by its `K_a` member).
///
/// imucal files do not record gravity: `gravity` (from `--gravity`) or 9.81 m/s² is used.
pub fn load_calibration(path: &Path, gravity: Option<f64>) -> CliResult<Calibration> {
    let text = read_text(path)?;
    if looks_like_imucal(&text) {
        let gravity = gravity.unwrap_or(IMUCAL_DEFAULT_GRAVITY);
        check_gravity(gravity)?;
        let mut calibration = read_imucal_json(&text, gravity).in_file(path)?;
        calibration.source = path.display().to_string();
        Ok(calibration)
    } else {
        read_calibration_json(&text).in_file(path)
    }
}

fn looks_like_imucal(text: &str) -> bool {
    text.contains("\"K_a\"") && !text.contains("\"accelcal-calibration\"")
}

/// A whole small file as text (plans, calibrations, plateau tables).
pub fn read_text(path: &Path) -> CliResult<String> {
    let bytes = std::fs::read(path).map_err(|error| Failure::io(path, "read", error))?;
    String::from_utf8(bytes).map_err(|error| {
        let offset = error.utf8_error().valid_up_to();
        let bytes = error.as_bytes();
        let line = bytes[..offset].iter().filter(|&&b| b == b'\n').count() + 1;
        Failure::input(format!("{}: line {line}: not valid UTF-8 text", path.display()))
    })
}

/// What a data file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataKind {
    /// A plateau table (`position,set_g,ux,uy,uz...`).
    PlateauTable,
    /// A raw log with a label column naming each sample's position.
    Labelled,
    /// A raw log: plateaus are detected and assigned.
    Raw,
}

impl DataKind {
    pub fn describe(self) -> &'static str {
        match self {
            DataKind::PlateauTable => "plateau table",
            DataKind::Labelled => "labelled log",
            DataKind::Raw => "raw log",
        }
    }
}

/// What a data file holds, by the core's [`sniff`] (the page and Python take the same decision).
/// imucal's recorded session without `--label` is read as a raw log (its plateaus detected); a
/// calibration or plan file is an error naming what it is.
pub fn sniff_kind(path: &Path, label: Option<&str>) -> CliResult<DataKind> {
    let mut file = File::open(path).map_err(|error| Failure::io(path, "open", error))?;
    let mut head = vec![0u8; SNIFF_BYTES];
    let mut filled = 0;
    while filled < head.len() {
        match file.read(&mut head[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(error) if error.kind() == std::io::ErrorKind::Interrupted => {}
            Err(error) => return Err(Failure::io(path, "read", error)),
        }
    }
    let sniffed = sniff(&display(path), &head[..filled], label).in_file(path)?;
    match sniffed.kind {
        InputKind::PlateauTable => Ok(DataKind::PlateauTable),
        InputKind::LabelledLog => Ok(DataKind::Labelled),
        InputKind::RawLog | InputKind::ImucalSession => Ok(DataKind::Raw),
        other => Err(Failure::input(format!(
            "{}: this is {} {}, not data (a log or a plateau table)",
            path.display(),
            if other == InputKind::ImucalJson || other == InputKind::CalibrationJson { "an" } else { "a" },
            other.describe()
        ))),
    }
}

/// Streams `path` in [`CHUNK_BYTES`] chunks through `each`, with a progress bar for long files.
pub fn for_each_chunk(path: &Path, quiet: bool, mut each: impl FnMut(&[u8]) -> CliResult) -> CliResult {
    with_chunks(path, quiet, READ_BUFFERS, CHUNK_BYTES, |chunks| {
        while let Some(buffer) = chunks.next()? {
            each(&buffer)?;
            chunks.recycle(buffer);
        }
        Ok(())
    })
}

/// Buffers in turn between the reading thread and the parser: one read while the other is parsed.
const READ_BUFFERS: usize = 2;

/// The filled buffers of a file in order, from a reading thread that fills the buffers given back.
pub(crate) struct Chunks<'a> {
    path: &'a Path,
    chunk_bytes: usize,
    full: std::sync::mpsc::Receiver<std::io::Result<Vec<u8>>>,
    empty: std::sync::mpsc::SyncSender<Vec<u8>>,
    bar: &'a indicatif::ProgressBar,
    done: bool,
}

impl Chunks<'_> {
    /// The next filled buffer, `None` after the last.
    pub fn next(&mut self) -> CliResult<Option<Vec<u8>>> {
        if self.done {
            return Ok(None);
        }
        let Ok(filled) = self.full.recv() else {
            self.done = true;
            return Ok(None);
        };
        let buffer = filled.map_err(|error| Failure::io(self.path, "read", error))?;
        // A short buffer is the file's last.
        self.done = buffer.len() < self.chunk_bytes;
        self.bar.inc(buffer.len() as u64);
        crate::progress::report(self.bar)?;
        Ok((!buffer.is_empty()).then_some(buffer))
    }

    /// Gives a buffer back to the reading thread, which may have stopped already after the last
    /// (short) chunk: so a refused buffer is no error.
    pub fn recycle(&self, buffer: Vec<u8>) {
        let _ = self.empty.send(buffer);
    }
}

/// Runs `body` on the chunks of `path` (`buffers` of `chunk_bytes` go round between the reading
/// thread and `body`); any return of `body`, an error too, stops the reading thread.
fn with_chunks<T>(
    path: &Path,
    quiet: bool,
    buffers: usize,
    chunk_bytes: usize,
    body: impl FnOnce(&mut Chunks<'_>) -> CliResult<T>,
) -> CliResult<T> {
    let file = File::open(path).map_err(|error| Failure::io(path, "open", error))?;
    let metadata = file.metadata().ok();
    let total = metadata.as_ref().map_or(0, |m| m.len());
    // A small file gets buffers of its size, not of the chunk's: a batch of small logs would
    // otherwise fault in and zero megabytes it never fills. A file that grows meanwhile reads on.
    let chunk_bytes = match metadata {
        Some(m) if m.is_file() => {
            chunk_bytes.min(usize::try_from(total).unwrap_or(usize::MAX).max(1 << 16) + 1)
        }
        _ => chunk_bytes,
    };
    let bar = bytes_bar(total, quiet, &file_name(path));
    let (full_sender, full) = std::sync::mpsc::sync_channel::<std::io::Result<Vec<u8>>>(1);
    let (empty, empty_receiver) = std::sync::mpsc::sync_channel::<Vec<u8>>(buffers);
    for _ in 0..buffers {
        let _ = empty.send(Vec::with_capacity(chunk_bytes));
    }
    let outcome = std::thread::scope(|scope| {
        scope.spawn(move || fill_buffers(file, chunk_bytes, empty_receiver, full_sender));
        // Owned here, so that any return of `body` drops both ends and stops the reader.
        let mut chunks = Chunks { path, chunk_bytes, full, empty, bar: &bar, done: false };
        body(&mut chunks)
    });
    bar.finish_and_clear();
    outcome
}

/// The reading thread of [`with_chunks`]: fills each buffer it is given (to `chunk_bytes`, or less
/// at the end of the file) and sends it on; stops after the last, after an error, or when the other
/// side hangs up.
fn fill_buffers(
    mut file: File,
    chunk_bytes: usize,
    empty: std::sync::mpsc::Receiver<Vec<u8>>,
    full: std::sync::mpsc::SyncSender<std::io::Result<Vec<u8>>>,
) {
    for mut buffer in empty {
        buffer.clear();
        buffer.reserve_exact(chunk_bytes);
        // `read_to_end` fills the spare capacity without zeroing it first, as `resize` would.
        if let Err(error) = (&mut file).take(chunk_bytes as u64).read_to_end(&mut buffer) {
            let _ = full.send(Err(error));
            return;
        }
        let last = buffer.len() < chunk_bytes;
        if full.send(Ok(buffer)).is_err() || last {
            return;
        }
    }
}

pub fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// `path` as given, for messages and the calibration's `source`.
pub fn display(path: &Path) -> String {
    path.display().to_string()
}

/// How to read a raw log's columns.
#[derive(Debug, Clone, Default, clap::Args)]
#[command(next_help_heading = "Reading logs")]
pub struct ReadArgs {
    /// The three channel columns, by header name or 1-based index (default: columns named like
    /// ux/uy/uz, x/y/z or acc_x/acc_y/acc_z, else the last three numeric columns).
    #[arg(long, value_name = "A,B,C")]
    pub columns: Option<String>,
    /// Sample rate in Hz, when the log has no time column.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Field delimiter: comma, tab, semicolon or whitespace (default: detected).
    #[arg(long, value_name = "NAME")]
    pub delimiter: Option<String>,
    /// The centrifuge's measured rate, by header name or 1-based index: in rpm when its name says
    /// so (rpm, speed_rpm...), else in rad/s. Default: a column named like rpm, omega or rate_rad_s.
    #[arg(long, value_name = "COL")]
    pub rate_column: Option<String>,
    /// The sensor's temperature in °C, by header name or 1-based index. Default: a column named like
    /// temperature_c, temperature, temp or temp_c.
    #[arg(long, value_name = "COL")]
    pub temperature_column: Option<String>,
    /// Not a flag: hash the log's bytes (SHA-256) as they are read, for the calibration's provenance.
    #[arg(skip)]
    pub hash_source: bool,
}

impl ReadArgs {
    /// The flags given, for refusing those that have no effect on an input.
    pub fn given(&self) -> Vec<&'static str> {
        let mut flags = Vec::new();
        if self.columns.is_some() {
            flags.push("--columns");
        }
        if self.rate.is_some() {
            flags.push("--rate");
        }
        if self.delimiter.is_some() {
            flags.push("--delimiter");
        }
        if self.rate_column.is_some() {
            flags.push("--rate-column");
        }
        if self.temperature_column.is_some() {
            flags.push("--temperature-column");
        }
        flags
    }

    /// The numeric flags within their domain, checked before any file is read.
    /// The core's check of the rate (`ReadOptions::validate`), reported under `--rate`.
    pub fn validate(&self) -> CliResult {
        match self.rate {
            Some(rate) => accelcal::limits::check_rate("rate", rate)
                .map_err(|error| with_flags(error, &[("rate", "--rate")], "")),
            None => Ok(()),
        }
    }

    /// The reader's options, by the core's mapping of the settings; errors name the flags.
    pub fn options(&self, label: Option<&str>) -> CliResult<ReadOptions> {
        let settings = accelcal::session::ReadSettings {
            columns: self.columns.clone(),
            rate_hz: self.rate,
            delimiter: self.delimiter.clone(),
            label: label.map(str::to_string),
            time: None,
            rate_column: self.rate_column.clone(),
            temperature_column: self.temperature_column.clone(),
        };
        settings.read_options().map_err(|error| with_flags(error, &READ_FLAGS, ""))
    }
}

/// Core names of reading options, and the flags that set them.
const READ_FLAGS: [(&str, &str); 3] =
    [("columns", "--columns"), ("delimiter", "--delimiter"), ("rate", "--rate")];

/// Sample blocks parsed ahead of the consumer at most.
const BLOCKS_IN_FLIGHT: usize = 2;

/// Streams a raw log through the reader (parsing on all cores natively) and hands every block of
/// samples, in order, to `each` on a second thread, so that detection or compensation of one block
/// overlaps the parsing of the next. Returns the reader's final header.
///
/// An error of `each` stops the reading; it is reported before a later error of the reader.
pub fn stream_raw(
    path: &Path,
    options: ReadOptions,
    quiet: bool,
    each: impl FnMut(&SampleBlock) -> CliResult + Send,
) -> CliResult<ReaderHeader> {
    stream_reader(path, RawReader::new(options), quiet, false, each).map(|(header, _)| header)
}

/// [`stream_raw`] with a reader made elsewhere (the reading half of a core session).
pub fn stream_reader(
    path: &Path,
    reader: RawReader,
    quiet: bool,
    hash: bool,
    each: impl FnMut(&SampleBlock) -> CliResult + Send,
) -> CliResult<(ReaderHeader, Option<String>)> {
    let (sender, receiver) = std::sync::mpsc::sync_channel::<SampleBlock>(BLOCKS_IN_FLIGHT);
    std::thread::scope(|scope| {
        let consumer = scope.spawn(move || -> CliResult {
            let mut each = each;
            for block in receiver {
                each(&block)?;
            }
            Ok(())
        });
        let produced = produce_blocks(path, reader, quiet, hash, &sender);
        drop(sender);
        let consumed = consumer.join().unwrap_or_else(|_| {
            Err(Failure::input(format!("{}: internal error while processing", path.display())))
        });
        consumed?;
        produced
    })
}

/// The reading half of [`stream_raw`]: stops quietly when the consumer has hung up. With `hash`,
/// each chunk is also hashed (SHA-256) while the chunks before it are parsed, so the provenance of a
/// calibration costs no second read of the file.
fn produce_blocks(
    path: &Path,
    reader: RawReader,
    quiet: bool,
    hash: bool,
    sender: &std::sync::mpsc::SyncSender<SampleBlock>,
) -> CliResult<(ReaderHeader, Option<String>)> {
    let mut consumer_gone = false;
    let mut hasher = hash.then(Sha256Stream::new);
    let mut deliver = |block: accelcal::Result<SampleBlock>| -> CliResult {
        let block = block.in_file(path)?;
        if !block.is_empty() && sender.send(block).is_err() {
            consumer_gone = true;
            // The consumer's own error is what gets reported.
            return Err(Failure::input(String::new()));
        }
        Ok(())
    };
    // Past a few threads the merge and detection, in order on one thread each, are what limit.
    let workers = rayon::current_num_threads().min(MAX_PARSING_THREADS);
    let mut merge = OrderedRanges::new(reader, RANGES_IN_FLIGHT + workers - 1);
    let read = if workers > 1 {
        let range_bytes = (TEXT_IN_FLIGHT_BYTES / (RANGES_IN_FLIGHT + workers)).clamp(1 << 20, 4 << 20);
        with_chunks(path, quiet, RANGES_IN_FLIGHT + workers, range_bytes, |chunks| {
            parse_in_ranges(chunks, &mut merge, workers, hasher.as_mut(), &mut deliver)
        })
    } else {
        with_chunks(path, quiet, READ_BUFFERS, PUSH_BYTES, |chunks| {
            while let Some(buffer) = chunks.next()? {
                if let Some(hasher) = hasher.as_mut() {
                    hasher.update(&buffer);
                }
                deliver(merge.push(&buffer))?;
                chunks.recycle(buffer);
            }
            Ok(())
        })
    };
    let finished = read.and_then(|()| deliver(merge.finish()));
    if consumer_gone {
        return Err(Failure::input(String::new()));
    }
    finished?;
    let Some(header) = merge.header().cloned() else {
        return Err(Failure::input(format!("{}: no samples found", path.display())));
    };
    Ok((header, hasher.map(Sha256Stream::finish)))
}

/// Text in flight in the parallel path (ranges being read, parsed or waiting to be merged), whatever
/// the number of threads: with the ranges' rows and the blocks waiting for detection, peak memory
/// stays within a few tens of megabytes. Ranges are 2 MiB on two threads and smaller on more, 1 MiB
/// at least (so up to 10 MiB in flight on 8 threads). At 16 MiB (4 MiB ranges) the peak RSS on two
/// threads was 58 to 69 MiB on the bench's 338 MB log; at 8 MiB it was 33 to 37 MiB in single runs
/// and 38, 44 and 45 MiB on 2, 8 and 32 threads in the bench, at the same speed.
const TEXT_IN_FLIGHT_BYTES: usize = 8 << 20;

/// Parsing threads at most in the parallel path.
const MAX_PARSING_THREADS: usize = 8;

/// Ranges read ahead of the parsing threads (besides one per thread).
const RANGES_IN_FLIGHT: usize = 2;

/// The parallel path: chunk after chunk is parsed on `workers` threads, whichever is free, and the
/// core's [`OrderedRanges`] merges the parsed ranges in file order, as it does for the page's
/// workers. No thread waits for the others at every chunk, so reading, parsing, merging and
/// detection overlap; the blocks, line numbers and errors are those of a sequential read.
fn parse_in_ranges(
    chunks: &mut Chunks<'_>,
    merge: &mut OrderedRanges,
    workers: usize,
    mut hasher: Option<&mut Sha256Stream>,
    deliver: &mut impl FnMut(accelcal::Result<SampleBlock>) -> CliResult,
) -> CliResult {
    let mut next_chunk = |chunks: &mut Chunks<'_>| -> CliResult<Option<Vec<u8>>> {
        let buffer = chunks.next()?;
        if let (Some(hasher), Some(buffer)) = (hasher.as_mut(), &buffer) {
            hasher.update(buffer);
        }
        Ok(buffer)
    };
    // In order until the start of the file has given the layout.
    let parser = loop {
        if let Some(parser) = merge.range_parser() {
            break parser;
        }
        let Some(buffer) = next_chunk(chunks)? else {
            return Ok(());
        };
        deliver(merge.push(&buffer))?;
        chunks.recycle(buffer);
    };
    let stopped = || Failure::input("the parsing threads stopped".to_string());
    let (job_sender, jobs) = std::sync::mpsc::channel::<(u64, Vec<u8>)>();
    let jobs = std::sync::Mutex::new(jobs);
    let (done_sender, done) = std::sync::mpsc::channel::<(u64, Vec<u8>, RangeParts)>();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            let (jobs, done_sender, parser) = (&jobs, done_sender.clone(), &parser);
            scope.spawn(move || {
                while let Some((index, buffer)) = jobs.lock().ok().and_then(|jobs| jobs.recv().ok()) {
                    // A panic must not leave the merge waiting for this range for ever: it comes
                    // back as the range's error.
                    let parts =
                        std::panic::catch_unwind(|| parser.parse_parts(&buffer)).unwrap_or_else(|_| {
                            let error = Some(accelcal::Error::data("internal error while parsing"));
                            RangeParts {
                                parsed: Some(ParsedRange { error, ..ParsedRange::default() }),
                                ..RangeParts::default()
                            }
                        });
                    if done_sender.send((index, buffer, parts)).is_err() {
                        return;
                    }
                }
            });
        }
        drop(done_sender);
        // Dropping the job sender (at any return) ends the workers.
        let job_sender = job_sender;
        let mut end_of_file = false;
        loop {
            while let Some(block) = merge.next_block() {
                deliver(block)?;
            }
            if !end_of_file && merge.room() {
                match next_chunk(chunks)? {
                    None => end_of_file = true,
                    Some(buffer) => {
                        let index = merge.hand_out().ok_or_else(stopped)?;
                        job_sender.send((index, buffer)).map_err(|_| stopped())?;
                    }
                }
            } else if merge.outstanding() == 0 {
                return Ok(());
            } else {
                let (index, buffer, parts) = done.recv().map_err(|_| stopped())?;
                chunks.recycle(buffer);
                merge.accept(index, parts).map_err(|_| stopped())?;
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The core's shared sniffing cases (tests/data/sniff.json), each written to a file: the CLI takes
    /// the core's decision, reading a log or table as data and refusing calibrations, plans and near
    /// misses of JSON.
    #[test]
    fn the_cli_sniffs_as_the_core_does() {
        let cases: Vec<serde_json::Value> =
            serde_json::from_str(include_str!("../../tests/data/sniff.json")).unwrap();
        let dir = std::env::temp_dir().join(format!("accelcal-sniff-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (i, case) in cases.iter().enumerate() {
            let path = dir.join(format!("{i}-{}", case["name"].as_str().unwrap()));
            std::fs::write(&path, case["text"].as_str().unwrap()).unwrap();
            let found = sniff_kind(&path, case["label"].as_str());
            let expected = match case["kind"].as_str() {
                Some("raw-log" | "imucal-session") => Some(DataKind::Raw),
                Some("labelled-log") => Some(DataKind::Labelled),
                Some("plateau-table") => Some(DataKind::PlateauTable),
                _ => None,
            };
            assert_eq!(found.as_ref().ok().copied(), expected, "{}", case["what"]);
            if let (Err(error), Some(kind)) = (&found, case["kind"].as_str()) {
                let kind = InputKind::ALL.into_iter().find(|k| k.name() == kind).unwrap();
                assert!(error.to_string().contains(kind.describe()), "{error}");
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Every byte reaches `each`, in order, once, whatever the file's size against the chunk size
    /// (the reading thread hands over the last, short chunk after its buffers have gone round).
    #[test]
    fn chunks_cover_the_file() {
        let dir = std::env::temp_dir().join(format!("accelcal-chunks-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for size in
            [0, 1, CHUNK_BYTES - 1, CHUNK_BYTES, CHUNK_BYTES + 1, 3 * CHUNK_BYTES, 4 * CHUNK_BYTES + 7]
        {
            let bytes: Vec<u8> = (0..size).map(|i| (i % 251) as u8).collect();
            let path = dir.join(format!("{size}.bin"));
            std::fs::write(&path, &bytes).unwrap();
            let mut seen = Vec::with_capacity(size);
            for_each_chunk(&path, true, |chunk| {
                seen.extend_from_slice(chunk);
                Ok(())
            })
            .unwrap();
            assert!(seen == bytes, "{size} bytes: {} seen", seen.len());
            // An error of `each` stops the reading (and the reading thread) at once.
            let mut calls = 0;
            let stopped = for_each_chunk(&path, true, |_| {
                calls += 1;
                Err(Failure::input("stop".to_string()))
            });
            assert_eq!((stopped.is_err(), calls), (size > 0, usize::from(size > 0)), "{size} bytes");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
