//! `cargo xtask bench [--size MB]`: throughput and peak memory on a large simulated campaign log.
//!
//! 1. Simulates a centrifuge12 campaign once into `target/bench/campaign-<MB>mb.csv` (seeded, so the
//!    file is the same every time; it is reused when present).
//! 2. Parses it, and parses and detects plateaus, on one thread and on the rayon pool (the `campaign`
//!    bench of the core crate, built with the bench profile), each run in its own process.
//! 3. Runs `target/release/accelcal detect` and `calibrate` on it, when the CLI has those commands.
//!
//! Prints MB/s (10⁶ bytes per second of wall time) and the peak resident set of each step; for the
//! in-process steps also MB per CPU second, which a busy machine disturbs less than wall time.

use crate::Outcome;
use crate::tools::{cargo, repo_root};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const DEFAULT_MB: u64 = 320;
/// Runs of each in-process measurement; the fastest is reported (the machine may be shared).
const RUNS: usize = 3;

pub fn run(args: &[String]) -> Outcome {
    let mut size_mb = DEFAULT_MB;
    let mut rest = args.iter();
    while let Some(arg) = rest.next() {
        match arg.as_str() {
            "--size" => {
                let value = rest.next().ok_or("--size needs a value in MB")?;
                size_mb = value.parse().map_err(|_| format!("bad --size {value:?}"))?;
            }
            other => return Err(format!("unknown argument {other:?}; usage: cargo xtask bench [--size MB]")),
        }
    }
    let root = repo_root();
    let bench_dir = root.join("target").join("bench");
    std::fs::create_dir_all(&bench_dir).map_err(|e| format!("{}: {e}", bench_dir.display()))?;
    let log = bench_dir.join(format!("campaign-{size_mb}mb.csv"));
    let log_text = log.to_string_lossy().into_owned();

    let size = std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0);
    if size < size_mb * 1_000_000 {
        println!("simulating a centrifuge12 campaign of at least {size_mb} MB into {log_text}");
        let output = campaign_bench(&root, &["generate", &log_text, &size_mb.to_string()])?;
        print!("{output}");
    } else {
        println!("reusing {log_text} ({size} bytes)");
    }
    let size = std::fs::metadata(&log).map(|m| m.len()).map_err(|e| format!("{log_text}: {e}"))?;

    println!("\nin process (core crate, 16 MiB chunks; best of {RUNS} runs):");
    for phase in ["parse", "detect"] {
        for threads in ["1", "2"] {
            let mut best: Option<(f64, String)> = None;
            for _ in 0..RUNS {
                let output = campaign_bench(&root, &[phase, &log_text, threads])?;
                let line = output.lines().find(|l| l.starts_with("phase=")).unwrap_or("").to_string();
                let rate: f64 = field(&line, "mb_per_s").parse().unwrap_or(0.0);
                if best.as_ref().is_none_or(|(b, _)| rate > *b) {
                    best = Some((rate, line));
                }
            }
            let line = best.map(|(_, line)| line).unwrap_or_default();
            let what = if phase == "parse" { "parse" } else { "parse + detect" };
            println!(
                "  {what:<14} {threads} thread{}: {:>6} MB/s   peak RSS {:>6} MiB   ({} MB per CPU second)",
                if threads == "1" { " " } else { "s" },
                field(&line, "mb_per_s"),
                field(&line, "peak_rss_mib"),
                field(&line, "mb_per_cpu_s")
            );
        }
    }

    println!("\nCLI (target/release/accelcal):");
    let build = Command::new(cargo())
        .current_dir(&root)
        .args(["build", "--release", "--quiet", "-p", "accelcal-cli"])
        .status()
        .map_err(|e| format!("cargo build: {e}"))?;
    let cli = root.join("target").join("release").join("accelcal");
    if !build.success() || !cli.exists() {
        println!("  the CLI does not build yet: detect and calibrate not measured");
        return Ok(());
    }
    for (name, args) in [
        ("detect", vec!["detect", log_text.as_str(), "--plan", "centrifuge12", "--quiet"]),
        ("calibrate", vec!["calibrate", log_text.as_str(), "--plan", "centrifuge12", "--quiet"]),
    ] {
        match measure(&cli, &args)? {
            Measured { success: true, seconds, peak_rss_kib, .. } => println!(
                "  {name:<9}: {:>6.0} MB/s   peak RSS {:>6.1} MiB   ({seconds:.2} s)",
                size as f64 / 1e6 / seconds,
                peak_rss_kib as f64 / 1024.0
            ),
            Measured { stderr, .. } => {
                let reason = stderr.lines().next().unwrap_or("no message").to_string();
                println!("  {name:<9}: not available yet in the CLI ({reason})");
            }
        }
    }
    Ok(())
}

/// Runs the core crate's `campaign` bench binary with `args`; returns its standard output.
fn campaign_bench(root: &Path, args: &[&str]) -> Result<String, String> {
    let output = Command::new(cargo())
        .current_dir(root)
        .args(["bench", "--quiet", "-p", "accelcal", "--bench", "campaign", "--"])
        .args(args)
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("cargo bench: {e}"))?;
    if !output.status.success() {
        return Err(format!("the campaign bench failed on {args:?}"));
    }
    Ok(String::from_utf8_lossy(&output.stdout).into_owned())
}

/// The value of `key=value` in a line of figures.
fn field<'a>(line: &'a str, key: &str) -> &'a str {
    line.split_whitespace().find_map(|pair| pair.strip_prefix(key)?.strip_prefix('=')).unwrap_or("?")
}

#[derive(Debug)]
struct Measured {
    success: bool,
    seconds: f64,
    peak_rss_kib: u64,
    stderr: String,
}

/// Runs a program, polling its peak resident set (`VmHWM` in /proc) until it exits.
fn measure(program: &Path, args: &[&str]) -> Result<Measured, String> {
    let start = Instant::now();
    let mut child = Command::new(program)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("{}: {e}", program.display()))?;
    // Drained on a thread so that a chatty child never blocks on a full pipe.
    let stderr_reader = child.stderr.take().map(|mut pipe| {
        std::thread::spawn(move || {
            use std::io::Read;
            let mut text = String::new();
            let _ = pipe.read_to_string(&mut text);
            text
        })
    });
    let status_path = format!("/proc/{}/status", child.id());
    let mut peak_rss_kib = 0;
    let status = loop {
        if let Ok(text) = std::fs::read_to_string(&status_path)
            && let Some(kib) = text
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        {
            peak_rss_kib = peak_rss_kib.max(kib);
        }
        match child.try_wait().map_err(|e| e.to_string())? {
            Some(status) => break status,
            None => std::thread::sleep(Duration::from_millis(5)),
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    let stderr = stderr_reader.and_then(|thread| thread.join().ok()).unwrap_or_default();
    Ok(Measured { success: status.success(), seconds, peak_rss_kib, stderr })
}
