//! `cargo xtask bench [--size MB]`: throughput and peak memory on a large simulated campaign log.
//!
//! 1. Simulates a centrifuge12 campaign once into `target/bench/campaign-<MB>mb.csv` (seeded, so the
//!    file is the same every time; it is reused when present).
//! 2. Parses it, and parses and detects plateaus, on one thread and on the rayon pool (the `campaign`
//!    bench of the core crate, built with the bench profile), each run in its own process.
//! 3. Runs `target/release/accelcal detect` and `calibrate` on it (the whole pipeline: read, detect,
//!    assign, fit), on one thread (`RAYON_NUM_THREADS=1`) and on all.
//! 4. Times `polars.read_csv` on the same file, on one thread (`POLARS_MAX_THREADS=1`) and on all, when
//!    `python3` can import polars (it says so when it cannot), and prints the pipeline/polars ratios
//!    next to the targets of issue 12.
//! 5. Installs the Python package (`pip install ./python` into the venv of `cargo xtask test --only
//!    python`) and times `accelcal.calibrate(path, plan="centrifuge12")` against `accelcal calibrate
//!    --json` on the same file, run by run in turn (issue 17: at most 1.15×), and accelcal's ferraris
//!    fit of imucal's labelled session as a DataFrame against imucal's own `FerrarisCalibration`.
//!
//! `cargo xtask bench --batch` instead measures `accelcal batch` (issue 18): eight centrifuge12 logs of
//! about 7 MB each against one `calibrate` of a single log of their total size (the same campaign at
//! eight times the sample rate), best of three runs each, and prints the ratio of their MB/s (target
//! ≥ 0.8: many small files cost no more per byte than one big one).
//!
//! Prints MB/s (10⁶ bytes per second of wall time) and the peak resident set of each step; for the
//! in-process steps also MB per CPU second, which a busy machine disturbs less than wall time. Every
//! figure is the best of a few runs, because the machine may be shared.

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
            "--batch" => return batch_bench(&repo_root()),
            "--size" => {
                let value = rest.next().ok_or("--size needs a value in MB")?;
                size_mb = value.parse().map_err(|_| format!("bad --size {value:?}"))?;
            }
            other => {
                return Err(format!(
                    "unknown argument {other:?}; usage: cargo xtask bench [--size MB | --batch]"
                ));
            }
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
    let mut parse_one_thread = 0.0;
    let mut worst_rss_mib: f64 = 0.0;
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
            if phase == "parse" && threads == "1" {
                parse_one_thread = field(&line, "mb_per_s").parse().unwrap_or(0.0);
            }
            worst_rss_mib = worst_rss_mib.max(field(&line, "peak_rss_mib").parse().unwrap_or(0.0));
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
    // The CLI and polars take turns run by run, so that the load of a shared machine falls on both alike.
    let detect_args = ["detect", log_text.as_str(), "--plan", "centrifuge12", "--quiet"];
    let calibrate_args = ["calibrate", log_text.as_str(), "--plan", "centrifuge12", "--quiet"];
    let mut best_cli: [[Option<Measured>; 2]; 2] = Default::default();
    let mut best_polars: [Option<Result<PolarsTiming, String>>; 2] = [None, None];
    for _ in 0..RUNS {
        for (slot, threads) in [(0, Some("1")), (1, None)] {
            for (command, args) in [&detect_args, &calibrate_args].into_iter().enumerate() {
                let run = measure(&cli, args, threads.map(|t| ("RAYON_NUM_THREADS", t)))?;
                let best = &mut best_cli[command][slot];
                if best.as_ref().is_none_or(|b| run.success && (!b.success || run.seconds < b.seconds)) {
                    *best = Some(run);
                }
            }
            if !matches!(best_polars[slot], Some(Err(_))) {
                let run = polars_read_csv(&log_text, threads.map(|_| 1));
                let keep = match (&best_polars[slot], &run) {
                    (Some(Ok(best)), Ok(run)) => run.seconds < best.seconds,
                    _ => true,
                };
                if keep {
                    best_polars[slot] = Some(run);
                }
            }
        }
    }
    let mut pipeline = [0.0f64; 2];
    for (command, name) in ["detect", "calibrate"].into_iter().enumerate() {
        for (slot, label) in ["1 thread", "all threads"].into_iter().enumerate() {
            match &best_cli[command][slot] {
                Some(Measured { success: true, seconds, cpu_seconds, peak_rss_kib, .. }) => {
                    let rate = size as f64 / 1e6 / seconds;
                    if name == "calibrate" {
                        pipeline[slot] = rate;
                    }
                    worst_rss_mib = worst_rss_mib.max(*peak_rss_kib as f64 / 1024.0);
                    println!(
                        "  {name:<9} {label:<11}: {rate:>6.0} MB/s   peak RSS {:>6.1} MiB   ({seconds:.2} s, {:.0} MB per CPU second)",
                        *peak_rss_kib as f64 / 1024.0,
                        size as f64 / 1e6 / cpu_seconds.max(1e-3)
                    )
                }
                Some(Measured { stderr, .. }) => {
                    let reason = stderr.lines().next().unwrap_or("no message").to_string();
                    println!("  {name:<9}: not available yet in the CLI ({reason})");
                }
                None => {}
            }
        }
    }

    // Memory must not grow with the machine: the parallel read's buffers are sized by its thread count.
    for threads in ["8", "32"] {
        let run = measure(&cli, &calibrate_args, Some(("RAYON_NUM_THREADS", threads)))?;
        if run.success {
            worst_rss_mib = worst_rss_mib.max(run.peak_rss_kib as f64 / 1024.0);
            println!(
                "  calibrate {threads:>2} threads (more than this machine's cores): peak RSS {:>6.1} MiB",
                run.peak_rss_kib as f64 / 1024.0
            );
        }
    }

    println!(
        "\npolars.read_csv on the same file (best of {RUNS} runs, each timed inside Python, between the CLI's):"
    );
    match &best_polars {
        [Some(Ok(one)), Some(Ok(all))] => {
            let polars_one = size as f64 / 1e6 / one.seconds;
            let polars_all = size as f64 / 1e6 / all.seconds;
            for (label, run, rate) in [("1 thread   ", one, polars_one), ("all threads", all, polars_all)] {
                println!(
                    "  polars {} {label}: {rate:>6.0} MB/s   ({:.2} s, {:.0} MB per CPU second)",
                    run.version,
                    run.seconds,
                    size as f64 / 1e6 / run.cpu_seconds
                );
            }
            println!("\nratios, whole `accelcal calibrate` over polars.read_csv alone:");
            println!("  1 thread    : {:.2}x", pipeline[0] / polars_one);
            println!("  all threads : {:.2}x   (target 2x, must show 1.25x)", pipeline[1] / polars_all);
        }
        [Some(Err(reason)), _] | [_, Some(Err(reason))] => println!("  polars not measured: {reason}"),
        _ => println!("  polars not measured"),
    }
    python_against_cli(&root, &cli, &log_text)?;
    println!("\ntargets of issue 12:");
    println!(
        "  parse on one thread {parse_one_thread:.0} MB/s (target 1000): {}",
        if parse_one_thread >= 1000.0 { "met" } else { "not met" }
    );
    println!(
        "  peak RSS at most {worst_rss_mib:.1} MiB (target 64): {}",
        if worst_rss_mib <= 64.0 { "met" } else { "not met" }
    );
    Ok(())
}

#[derive(Debug)]
struct PolarsTiming {
    version: String,
    seconds: f64,
    cpu_seconds: f64,
}

/// Times `polars.read_csv(path)` in `python3`: the faster of two reads in one process (timed inside
/// Python, so the interpreter's start and the import are not counted); `threads` sets `POLARS_MAX_THREADS`.
fn polars_read_csv(path: &str, threads: Option<usize>) -> Result<PolarsTiming, String> {
    const SCRIPT: &str = "import sys, time\n\
        import polars\n\
        best = None\n\
        for _ in range(int(sys.argv[2])):\n    \
            start, cpu = time.perf_counter(), time.process_time()\n    \
            frame = polars.read_csv(sys.argv[1])\n    \
            seconds, cpu = time.perf_counter() - start, time.process_time() - cpu\n    \
            best = (seconds, cpu) if best is None or seconds < best[0] else best\n    \
            del frame\n\
        print(polars.__version__, best[0], polars.thread_pool_size(), best[1])\n";
    let mut command = Command::new("python3");
    command.args(["-c", SCRIPT, path, "2"]);
    if let Some(threads) = threads {
        command.env("POLARS_MAX_THREADS", threads.to_string());
    }
    let output = command.output().map_err(|e| format!("python3 not found ({e})"))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let last = stderr.lines().last().unwrap_or("no message");
        return Err(format!("python3 could not run polars ({last}); `pip install polars` to compare"));
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let mut words = stdout.split_whitespace();
    let version = words.next().unwrap_or("?").to_string();
    let seconds: f64 = words.next().and_then(|w| w.parse().ok()).ok_or("polars printed no time")?;
    let pool: usize = words.next().and_then(|w| w.parse().ok()).unwrap_or(0);
    let cpu_seconds: f64 = words.next().and_then(|w| w.parse().ok()).unwrap_or(f64::NAN);
    if let Some(threads) = threads
        && pool != threads
    {
        return Err(format!("polars ran on {pool} threads, not {threads}"));
    }
    Ok(PolarsTiming { version, seconds, cpu_seconds })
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
    /// User and system time (s), read from /proc while the program ran.
    cpu_seconds: f64,
    peak_rss_kib: u64,
    stderr: String,
}

/// Runs a program, polling its peak resident set (`VmHWM` in /proc) until it exits.
fn measure(program: &Path, args: &[&str], env: Option<(&str, &str)>) -> Result<Measured, String> {
    let start = Instant::now();
    let mut command = Command::new(program);
    if let Some((key, value)) = env {
        command.env(key, value);
    }
    let mut child = command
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
    let stat_path = format!("/proc/{}/stat", child.id());
    let mut peak_rss_kib = 0;
    let mut cpu_seconds = 0.0f64;
    let status = loop {
        // User and system time so far; the last reading before the exit misses at most one poll.
        if let Ok(text) = std::fs::read_to_string(&stat_path) {
            let after = text.rsplit_once(')').map_or("", |(_, rest)| rest);
            let fields: Vec<&str> = after.split_whitespace().collect();
            let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(0.0);
            cpu_seconds = cpu_seconds.max((ticks(11) + ticks(12)) / 100.0);
        }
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
    Ok(Measured { success: status.success(), seconds, cpu_seconds, peak_rss_kib, stderr })
}

/// Times one `accelcal.calibrate` of `path` inside Python (after the import), the best of the runs
/// asked; with `imucal`, instead times accelcal's ferraris fit of imucal's session as a DataFrame and
/// imucal's `FerrarisCalibration` on the same frame (best of 20 each).
const PYTHON_SCRIPT: &str = "import sys, time\n\
import accelcal\n\
if sys.argv[1] == 'imucal':\n    \
    import pandas\n    \
    from imucal import FerrarisCalibration, ferraris_regions_from_df\n    \
    frame = pandas.read_csv(sys.argv[2])\n    \
    def ours():\n        \
        accelcal.calibrate(frame, label='part', method='ferraris', gravity=9.81, unit='a.u.')\n    \
    def theirs():\n        \
        regions = ferraris_regions_from_df(frame.set_index('part'))\n        \
        FerrarisCalibration(grav=9.81).compute(regions, sampling_rate_hz=204.8, from_acc_unit='a.u.', from_gyr_unit='a.u.')\n    \
    for f in (ours, theirs):\n        \
        best = None\n        \
        for _ in range(20):\n            \
            start = time.perf_counter(); f(); seconds = time.perf_counter() - start\n            \
            best = seconds if best is None or seconds < best else best\n        \
        print(best)\n\
else:\n    \
    start = time.perf_counter()\n    \
    accelcal.calibrate(sys.argv[2], plan='centrifuge12')\n    \
    print(time.perf_counter() - start)\n";

/// The Python package against the CLI on the same log, in turns, and against imucal on its session.
fn python_against_cli(root: &Path, cli: &Path, log: &str) -> Outcome {
    println!("\nPython package (accelcal.calibrate, timed inside Python after the import):");
    let python = crate::test::python_with_package(root)?;
    let run_python = |args: &[&str]| -> Result<Vec<f64>, String> {
        let output = Command::new(&python)
            .args(["-c", PYTHON_SCRIPT])
            .args(args)
            .output()
            .map_err(|e| format!("{}: {e}", python.display()))?;
        if !output.status.success() {
            let stderr = String::from_utf8_lossy(&output.stderr);
            return Err(format!("python {args:?} failed: {}", stderr.lines().last().unwrap_or("")));
        }
        Ok(String::from_utf8_lossy(&output.stdout).lines().filter_map(|l| l.trim().parse().ok()).collect())
    };
    // The CLI with --json hashes the source as the package does; both write nothing to disk.
    let cli_args = ["calibrate", log, "--plan", "centrifuge12", "--json", "--quiet"];
    let (mut best_cli, mut best_python) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..RUNS {
        let run = measure(cli, &cli_args, None)?;
        if !run.success {
            return Err(format!("accelcal calibrate failed: {}", run.stderr));
        }
        best_cli = best_cli.min(run.seconds);
        let seconds = run_python(&["log", log])?.first().copied().ok_or("python printed no time")?;
        best_python = best_python.min(seconds);
    }
    let ratio = best_python / best_cli;
    println!("  accelcal calibrate --json (CLI process) : {best_cli:.2} s");
    println!("  accelcal.calibrate(path) (Python)       : {best_python:.2} s");
    println!(
        "  ratio Python / CLI: {ratio:.3}x (must show at most 1.15x): {}",
        if ratio <= 1.15 { "met" } else { "not met" }
    );
    let session = root.join("tests").join("data").join("imucal").join("annotated_session.csv");
    match run_python(&["imucal", &session.to_string_lossy()])?.as_slice() {
        [ours, theirs] => println!(
            "  imucal's session as a DataFrame, ferraris: accelcal {:.2} ms, imucal FerrarisCalibration {:.2} ms ({:.1}x)",
            ours * 1e3,
            theirs * 1e3,
            theirs / ours
        ),
        _ => println!("  imucal not measured: the script printed no times"),
    }
    Ok(())
}

/// `accelcal batch` over eight logs of about 7 MB against `calibrate` of one log of their total size.
fn batch_bench(root: &Path) -> Outcome {
    let status = Command::new(cargo())
        .current_dir(root)
        .args(["build", "--release", "--package", "accelcal-cli"])
        .status()
        .map_err(|e| format!("cargo build: {e}"))?;
    if !status.success() {
        return Err("cargo build --release --package accelcal-cli failed".into());
    }
    let cli = root.join("target").join("release").join("accelcal");
    let dir = root.join("target").join("bench").join("batch");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let simulate = |name: &str, rate: &str, seed: &str| -> Result<u64, String> {
        let path = dir.join(name);
        if !path.exists() {
            let text = path.to_string_lossy().into_owned();
            let args =
                ["simulate", "--plan", "centrifuge12", "--rate", rate, "--seed", seed, "-o", &text, "-q"];
            let measured = measure(&cli, &args, None)?;
            if !measured.success {
                return Err(format!("simulate {name}: {}", measured.stderr));
            }
        }
        std::fs::metadata(&path).map(|m| m.len()).map_err(|e| format!("{name}: {e}"))
    };
    let mut small = Vec::new();
    let mut small_bytes = 0;
    for i in 0..8 {
        let name = format!("small-{i}.csv");
        small_bytes += simulate(&name, "250", &(i + 1).to_string())?;
        small.push(dir.join(name).to_string_lossy().into_owned());
    }
    let big_bytes = simulate("big.csv", "2000", "1")?;
    let big = dir.join("big.csv").to_string_lossy().into_owned();
    let best = |args: &[&str]| -> Result<f64, String> {
        let mut best = f64::INFINITY;
        for _ in 0..RUNS {
            let measured = measure(&cli, args, None)?;
            if !measured.success {
                return Err(format!("accelcal {}: {}", args.join(" "), measured.stderr));
            }
            best = best.min(measured.seconds);
        }
        Ok(best)
    };
    let mut batch_args = vec!["batch", "--plan", "centrifuge12", "-q"];
    batch_args.extend(small.iter().map(String::as_str));
    let batch_s = best(&batch_args)?;
    let single_s = best(&["calibrate", &big, "--plan", "centrifuge12", "-q"])?;
    let batch_rate = small_bytes as f64 / 1e6 / batch_s;
    let single_rate = big_bytes as f64 / 1e6 / single_s;
    println!(
        "batch of 8 logs ({:.1} MB in all): {batch_s:.2} s, {batch_rate:.1} MB/s; one calibrate of {:.1} MB: \
         {single_s:.2} s, {single_rate:.1} MB/s; ratio {:.2} (target ≥ 0.8; best of {RUNS} runs each)",
        small_bytes as f64 / 1e6,
        big_bytes as f64 / 1e6,
        batch_rate / single_rate
    );
    Ok(())
}
