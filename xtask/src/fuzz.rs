//! `cargo xtask fuzz [SECONDS] [TARGET...]`: runs every cargo-fuzz target in turn.
//!
//! Each target runs for SECONDS (default 60) on the nightly toolchain, starting from its committed
//! seeds in `fuzz/seeds/<target>/` and growing its working corpus in `fuzz/corpus/<target>/` (not
//! committed). libFuzzer's log goes to `fuzz/logs/<target>.log`; the summary line per target gives the
//! executions, the corpus size and the findings (files libFuzzer wrote to `fuzz/artifacts/<target>/`).
//! The command fails when any target crashed. cargo-fuzz is installed when missing.

use crate::Outcome;
use crate::tools::repo_root;
use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const DEFAULT_SECONDS: u64 = 60;
/// libFuzzer's memory cap per target; a parser that needs more than this on a small input is a finding.
const RSS_LIMIT_MB: u64 = 2048;
/// Inputs longer than this are not generated; the readers stream, so longer inputs add nothing new.
const MAX_INPUT_LEN: u64 = 65536;

pub fn run(args: &[String]) -> Outcome {
    let mut seconds = DEFAULT_SECONDS;
    let mut wanted = Vec::new();
    for arg in args {
        match arg.parse::<u64>() {
            Ok(s) if s > 0 => seconds = s,
            _ if arg == "--help" || arg == "-h" => {
                println!("usage: cargo xtask fuzz [SECONDS] [TARGET...]  (default {DEFAULT_SECONDS} s each)");
                return Ok(());
            }
            _ if arg.starts_with('-') || arg.parse::<f64>().is_ok() => {
                return Err(format!(
                    "unexpected argument {arg:?}; usage: cargo xtask fuzz [SECONDS] [TARGET...]"
                ));
            }
            _ => wanted.push(arg.clone()),
        }
    }

    let root = repo_root();
    let fuzz_dir = root.join("fuzz");
    ensure_cargo_fuzz()?;
    let targets = list_targets(&fuzz_dir)?;
    for name in &wanted {
        if !targets.contains(name) {
            return Err(format!("no fuzz target {name:?}; the targets are {}", targets.join(", ")));
        }
    }
    let selected: Vec<&String> = targets.iter().filter(|t| wanted.is_empty() || wanted.contains(t)).collect();

    let mut reports = Vec::new();
    for target in selected {
        println!("fuzz {target}: {seconds} s");
        reports.push(run_target(&root, &fuzz_dir, target, seconds)?);
    }

    println!();
    println!("{:<18} {:>12} {:>10} {:>8} {:>9}  status", "target", "execs", "execs/s", "corpus", "findings");
    for r in &reports {
        println!(
            "{:<18} {:>12} {:>10} {:>8} {:>9}  {}",
            r.target,
            r.execs.map_or("?".to_string(), |v| v.to_string()),
            r.execs_per_s.map_or("?".to_string(), |v| v.to_string()),
            r.corpus,
            r.findings.len(),
            if r.success { "ok" } else { "CRASH" },
        );
        for f in &r.findings {
            println!("    finding: {}", f.display());
        }
    }
    let failed: Vec<&str> = reports.iter().filter(|r| !r.success).map(|r| r.target.as_str()).collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!("crash in {} (see fuzz/logs/ and fuzz/artifacts/)", failed.join(", ")))
    }
}

struct Report {
    target: String,
    execs: Option<u64>,
    execs_per_s: Option<u64>,
    corpus: usize,
    findings: Vec<PathBuf>,
    success: bool,
}

fn run_target(root: &Path, fuzz_dir: &Path, target: &str, seconds: u64) -> Result<Report, String> {
    let corpus = fuzz_dir.join("corpus").join(target);
    let seeds = fuzz_dir.join("seeds").join(target);
    let artifacts = fuzz_dir.join("artifacts").join(target);
    let logs = fuzz_dir.join("logs");
    for dir in [&corpus, &artifacts, &logs] {
        fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let before = files_in(&artifacts);
    let log_path = logs.join(format!("{target}.log"));
    let log =
        fs::File::create(&log_path).map_err(|e| format!("cannot create {}: {e}", log_path.display()))?;
    let log_err = log.try_clone().map_err(|e| e.to_string())?;

    let mut command = Command::new("cargo");
    command.current_dir(root).args(["+nightly", "fuzz", "run", "--debug-assertions", target]).arg(&corpus);
    if seeds.is_dir() {
        command.arg(&seeds);
    }
    command
        .arg("--")
        .arg(format!("-max_total_time={seconds}"))
        .arg(format!("-rss_limit_mb={RSS_LIMIT_MB}"))
        .arg(format!("-max_len={MAX_INPUT_LEN}"))
        .arg("-print_final_stats=1")
        .stdout(Stdio::from(log))
        .stderr(Stdio::from(log_err));
    let status = command.status().map_err(|e| format!("cannot run cargo +nightly fuzz: {e}"))?;

    let text = fs::read_to_string(&log_path).unwrap_or_default();
    let findings: Vec<PathBuf> = files_in(&artifacts).difference(&before).cloned().collect();
    if !status.success() && findings.is_empty() {
        let tail: Vec<&str> = text.lines().rev().take(20).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        return Err(format!("fuzz target {target} failed without a finding:\n{}", tail.join("\n")));
    }
    Ok(Report {
        target: target.to_string(),
        execs: final_stat(&text, "stat::number_of_executed_units:"),
        execs_per_s: final_stat(&text, "stat::average_exec_per_sec:"),
        corpus: files_in(&corpus).len(),
        findings,
        success: status.success(),
    })
}

/// The value of a `-print_final_stats=1` line such as `stat::number_of_executed_units: 123`.
fn final_stat(log: &str, key: &str) -> Option<u64> {
    log.lines().rev().find_map(|line| line.trim().strip_prefix(key)?.trim().parse().ok())
}

fn files_in(dir: &Path) -> BTreeSet<PathBuf> {
    fs::read_dir(dir)
        .map(|entries| entries.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file()).collect())
        .unwrap_or_default()
}

fn list_targets(fuzz_dir: &Path) -> Result<Vec<String>, String> {
    let dir = fuzz_dir.join("fuzz_targets");
    let mut targets: Vec<String> = files_in(&dir)
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "rs"))
        .filter_map(|p| Some(p.file_stem()?.to_string_lossy().into_owned()))
        .collect();
    targets.sort();
    if targets.is_empty() {
        return Err(format!("no fuzz targets in {}", dir.display()));
    }
    Ok(targets)
}

/// Installs cargo-fuzz for the nightly toolchain when `cargo +nightly fuzz` is not there.
fn ensure_cargo_fuzz() -> Outcome {
    let present = Command::new("cargo")
        .args(["+nightly", "fuzz", "--version"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if present {
        return Ok(());
    }
    let nightly = Command::new("cargo")
        .args(["+nightly", "--version"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !nightly {
        return Err("fuzzing needs the nightly toolchain: rustup toolchain install nightly".to_string());
    }
    println!("installing cargo-fuzz (cargo +nightly install cargo-fuzz)");
    let install = |locked: bool| {
        let mut command = Command::new("cargo");
        command.args(["+nightly", "install", "cargo-fuzz"]);
        if locked {
            command.arg("--locked");
        }
        command.status().is_ok_and(|s| s.success())
    };
    if install(true) || install(false) { Ok(()) } else { Err("cannot install cargo-fuzz".to_string()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_final_execution_count() {
        let log = "#1024\tpulse  cov: 10\nDone 4242 runs in 2 second(s)\nstat::number_of_executed_units: 4242\n\
                   stat::average_exec_per_sec:     2121\n";
        assert_eq!(final_stat(log, "stat::number_of_executed_units:"), Some(4242));
        assert_eq!(final_stat(log, "stat::average_exec_per_sec:"), Some(2121));
        assert_eq!(final_stat("no stats here", "stat::number_of_executed_units:"), None);
    }

    #[test]
    fn lists_the_committed_targets() {
        let targets = list_targets(&repo_root().join("fuzz")).unwrap_or_default();
        assert!(targets.iter().any(|t| t == "raw_reader"), "targets found: {targets:?}");
    }
}
