//! Whole-file measurements on a simulated campaign log, driven by `cargo xtask bench`.
//!
//! Not a criterion bench: each run does one phase on one file and prints one line of figures, so that
//! every phase gets its own process and its own peak memory. Phases:
//!
//! - `generate PATH MB`: simulates a centrifuge12 campaign (the paper's sensor, default timing) at a rate
//!   high enough for a log of at least MB megabytes, and writes it as CSV.
//! - `parse PATH THREADS`: reads the file in 16 MiB chunks and pushes them to the reader in 4 MiB
//!   pieces, on one thread (`RawReader::push`) or on the rayon pool (`RawReader::push_parallel`,
//!   THREADS > 1).
//! - `detect PATH THREADS`: the same, with every block also pushed through the plateau detector; with
//!   THREADS > 1 the detector works on one piece's block while the next piece is parsed
//!   (`RawReader::push_parallel_alongside`).
//!
//! Output lines look like `phase=parse threads=2 bytes=... seconds=... mb_per_s=... peak_rss_mib=...`.

use accelcal::plan::centrifuge12;
use accelcal::raw::detect::{DetectOptions, Detector};
use accelcal::raw::reader::{RawReader, ReadOptions};
use accelcal::simulate::{Simulation, SimulationConfig};
use std::io::{Read, Write};
use std::time::Instant;

/// Bytes read from the file at a time, and pushed to the reader at a time (as the CLI does).
const CHUNK: usize = 16 << 20;
const PUSH: usize = 4 << 20;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let outcome = match args.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
        ["generate", path, megabytes] => generate(path, megabytes),
        ["parse", path, threads] => parse(path, threads, false),
        ["detect", path, threads] => parse(path, threads, true),
        [] => {
            println!("campaign bench: nothing to do (run it through `cargo xtask bench`)");
            Ok(())
        }
        other => Err(format!("unknown arguments {other:?}; expected generate PATH MB or parse PATH THREADS")),
    };
    if let Err(message) = outcome {
        eprintln!("campaign bench: {message}");
        std::process::exit(1);
    }
}

/// Peak resident set of this process (MiB), from /proc/self/status.
fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|line| line.strip_prefix("VmHWM:"))
        .and_then(|rest| rest.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(f64::NAN, |kib| kib / 1024.0)
}

/// CPU time (user + system, s) of this process so far, from /proc/self/stat (in clock ticks of 1/100 s).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name, which is in parentheses and may hold spaces.
    let after = stat.rsplit_once(')').map_or("", |(_, rest)| rest);
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(f64::NAN);
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name.
    (ticks(11) + ticks(12)) / 100.0
}

fn generate(path: &str, megabytes: &str) -> Result<(), String> {
    let target: f64 = megabytes.parse().map_err(|_| format!("bad size {megabytes:?}"))?;
    let plan = centrifuge12();
    let mut config = SimulationConfig::default();
    // Bytes per sample of the CSV: measured on a short run at the default rate.
    let probe = Simulation::new(&plan, &config).map_err(|e| e.to_string())?;
    let samples_at_default = probe.total_samples() as f64;
    let bytes_per_sample = 37.0;
    let factor = (target * 1e6 / (samples_at_default * bytes_per_sample)).max(1.0);
    config.rate_hz = (config.rate_hz * factor / 1000.0).ceil() * 1000.0;
    let mut simulation = Simulation::new(&plan, &config).map_err(|e| e.to_string())?;
    let file = std::fs::File::create(path).map_err(|e| format!("{path}: {e}"))?;
    let mut file = std::io::BufWriter::with_capacity(1 << 20, file);
    let start = Instant::now();
    let mut text = Vec::with_capacity(CHUNK);
    text.extend_from_slice(accelcal::simulate::csv::header(config.time_column).as_bytes());
    let mut written = 0u64;
    while let Some(block) = simulation.next_block(100_000) {
        accelcal::simulate::csv::write_block(&mut text, &block, config.time_column);
        file.write_all(&text).map_err(|e| e.to_string())?;
        written += text.len() as u64;
        text.clear();
    }
    file.flush().map_err(|e| e.to_string())?;
    println!(
        "phase=generate rate_hz={} samples={} bytes={written} seconds={:.2}",
        config.rate_hz,
        simulation.total_samples(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn parse(path: &str, threads: &str, detect: bool) -> Result<(), String> {
    let threads: usize = threads.parse().map_err(|_| format!("bad thread count {threads:?}"))?;
    let mut file = std::fs::File::open(path).map_err(|e| format!("{path}: {e}"))?;
    let mut buffer = vec![0u8; CHUNK];
    let mut reader = RawReader::new(ReadOptions::default());
    let mut detector = Detector::new(DetectOptions::default()).map_err(|e| e.to_string())?;
    let start = Instant::now();
    let cpu_start = cpu_seconds();
    let (mut bytes, mut rows, mut checksum) = (0u64, 0u64, 0.0f64);
    // With threads > 1 and detection, the block of one piece is detected while the next is parsed.
    let mut previous: Option<accelcal::raw::SampleBlock> = None;
    loop {
        let count = file.read(&mut buffer).map_err(|e| e.to_string())?;
        bytes += count as u64;
        // Each read is pushed in pieces, as the CLI does, so blocks stay a few megabytes.
        for piece in buffer[..count].chunks(PUSH) {
            let block = if threads > 1 && detect {
                let pending = previous.take();
                let detector = &mut detector;
                let (block, detected) = push_parallel_alongside(&mut reader, piece, move || match pending {
                    Some(block) => detector.push(&block),
                    None => Ok(()),
                });
                detected.map_err(|e| e.to_string())?;
                block
            } else if threads > 1 {
                push_parallel(&mut reader, piece)
            } else {
                reader.push(piece)
            }
            .map_err(|e| format!("{path}: {e}"))?;
            rows += block.len() as u64;
            checksum += block.channels[0].last().copied().unwrap_or(0.0);
            if detect {
                if threads > 1 {
                    previous = Some(block);
                } else {
                    detector.push(&block).map_err(|e| e.to_string())?;
                }
            }
        }
        if count == 0 {
            let block = reader.finish().map_err(|e| format!("{path}: {e}"))?;
            rows += block.len() as u64;
            checksum += block.channels[0].last().copied().unwrap_or(0.0);
            if detect {
                if let Some(earlier) = previous.take() {
                    detector.push(&earlier).map_err(|e| e.to_string())?;
                }
                detector.push(&block).map_err(|e| e.to_string())?;
            }
            break;
        }
    }
    let plateaus = if detect { detector.finish().map_err(|e| e.to_string())?.plateaus.len() } else { 0 };
    let seconds = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - cpu_start;
    println!(
        "phase={} threads={threads} plateaus={plateaus} bytes={bytes} rows={rows} seconds={seconds:.3} mb_per_s={:.0} \
         cpu_seconds={cpu:.2} mb_per_cpu_s={:.0} peak_rss_mib={:.1} checksum={checksum:.3}",
        if detect { "detect" } else { "parse" },
        bytes as f64 / 1e6 / seconds,
        bytes as f64 / 1e6 / cpu,
        peak_rss_mib()
    );
    Ok(())
}

#[cfg(feature = "parallel")]
fn push_parallel(reader: &mut RawReader, chunk: &[u8]) -> accelcal::Result<accelcal::raw::SampleBlock> {
    reader.push_parallel(chunk)
}

#[cfg(feature = "parallel")]
fn push_parallel_alongside<R: Send>(
    reader: &mut RawReader,
    chunk: &[u8],
    work: impl FnOnce() -> R + Send,
) -> (accelcal::Result<accelcal::raw::SampleBlock>, R) {
    reader.push_parallel_alongside(chunk, work)
}

#[cfg(not(feature = "parallel"))]
fn push_parallel_alongside<R: Send>(
    reader: &mut RawReader,
    chunk: &[u8],
    work: impl FnOnce() -> R + Send,
) -> (accelcal::Result<accelcal::raw::SampleBlock>, R) {
    let result = work();
    (reader.push(chunk), result)
}

#[cfg(not(feature = "parallel"))]
fn push_parallel(reader: &mut RawReader, chunk: &[u8]) -> accelcal::Result<accelcal::raw::SampleBlock> {
    reader.push(chunk)
}
