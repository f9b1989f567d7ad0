//! The CLI's parallel read (ranges parsed on several threads, merged in file order) against its
//! one-thread read: the same samples, plateaus and errors, byte for byte, on a log several ranges
//! long with comments, blank lines, CRLF ends, quoted and exponent fields, and lines cut at every
//! kind of place by the range boundaries.

use std::path::{Path, PathBuf};
use std::process::Command;

const IMUCAL_CAL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/imucal/example_cal.json");

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-tests").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `accelcal args` in `dir` on `threads` threads: exit code, stdout, stderr.
fn run(dir: &Path, threads: usize, args: &[&str]) -> (Option<i32>, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_accelcal"))
        .args(args)
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// A raw log of about `bytes` bytes: four tumble-like holds of a slowly varying signal, with every
/// line form the reader accepts somewhere in it. Returns the text and where each data line starts.
fn log(bytes: usize) -> (String, Vec<usize>) {
    let mut text = String::from("# logger 7\nt,ux,uy,uz\n");
    let mut starts = Vec::new();
    let mut state: u64 = 12345;
    let mut noise = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 2e-4
    };
    let mut i = 0u64;
    while text.len() < bytes {
        let hold = (i / 60_000) % 4;
        let base = [2.5, 2.52, 2.48, 2.5][hold as usize];
        let (x, y, z) = (base + noise(), 2.5 - (base - 2.5) + noise(), 2.47 + noise());
        starts.push(text.len());
        match i % 9973 {
            0 => text.push_str(&format!("{:.6},{x:.6},\"{y:.6}\",{z:.6}\n", i as f64 * 1e-3)),
            1 => text.push_str(&format!("{:.6},{x:e},{y:.7},{z:.6}\r\n", i as f64 * 1e-3)),
            2 => text.push_str(&format!("{:.3},{x:.12},{y:.6},+{z:.6}\n", i as f64 * 1e-3)),
            3 => {
                text.push_str("# a note\n\n");
                starts.pop();
                i += 1;
                continue;
            }
            _ => text.push_str(&format!("{:.6},{x:.6},{y:.6},{z:.6}\n", i as f64 * 1e-3)),
        }
        i += 1;
    }
    (text, starts)
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset].bytes().filter(|&b| b == b'\n').count() + 1
}

#[test]
fn several_threads_read_as_one() {
    let dir = scratch("threads");
    // Five ranges and a bit on two threads, thirteen on eight.
    let (text, _) = log(21 << 20);
    std::fs::write(dir.join("run.csv"), &text).unwrap();
    std::fs::copy(IMUCAL_CAL, dir.join("cal.json")).unwrap();
    let mut outputs = Vec::new();
    // Two threads read 4 MiB ranges, three 3.2 MiB, eight 1.6 MiB.
    for threads in [1, 2, 3, 8] {
        let out = format!("g{threads}.csv");
        let (code, _, stderr) = run(&dir, threads, &["compensate", "cal.json", "run.csv", "-o", &out]);
        assert_eq!(code, Some(0), "{threads} threads: {stderr}");
        let (code, detected, stderr) = run(&dir, threads, &["detect", "run.csv", "--plan", "tumble6", "-q"]);
        assert!(code.is_some(), "{threads} threads: {stderr}");
        outputs.push((std::fs::read(dir.join(&out)).unwrap(), detected, stderr, code));
    }
    let rows = text.lines().filter(|l| l.starts_with(|c: char| c.is_ascii_digit())).count();
    let compensated = outputs[0].0.split(|&b| b == b'\n').filter(|l| !l.is_empty()).count() - 1;
    assert_eq!(compensated, rows, "one thread compensates every data row");
    for (threads, output) in [2, 3, 8].iter().zip(&outputs[1..]) {
        assert!(output.0 == outputs[0].0, "{threads} threads: the compensated CSV differs");
        assert_eq!((&output.1, &output.2, output.3), (&outputs[0].1, &outputs[0].2, outputs[0].3));
    }
}

#[test]
fn several_threads_report_the_first_error_as_one() {
    let dir = scratch("threads-errors");
    let (text, starts) = log(13 << 20);
    std::fs::copy(IMUCAL_CAL, dir.join("cal.json")).unwrap();
    // A bad number in the fourth range and a later one; a time going back across the cut of two
    // ranges; a line too short just after the first range's end.
    let range = 4 << 20;
    let at = |offset: usize| *starts.iter().find(|&&s| s >= offset).unwrap();
    let bad = at(3 * range + 1000);
    let mut broken = text.clone();
    broken.replace_range(bad..bad + 1, "x");
    let later = at(3 * range + 5000);
    broken.replace_range(later..later + 1, "y");
    let expected_bad = (line_of(&text, bad), 1);
    let cut = at(2 * range);
    let mut back = text.clone();
    back.replace_range(cut..cut + text[cut..].find(',').unwrap(), "0.5");
    let mut short = text.clone();
    let end_of_first = at(range + 3);
    let next = text[end_of_first..].find('\n').unwrap() + end_of_first;
    short.replace_range(end_of_first..next, "1.0,2.0");
    let cases = [
        ("bad.csv", broken, format!("line {}, column {}", expected_bad.0, expected_bad.1)),
        ("back.csv", back, format!("line {}, column 1", line_of(&text, cut))),
        ("short.csv", short, format!("line {}", line_of(&text, end_of_first))),
    ];
    for (name, content, fragment) in cases {
        std::fs::write(dir.join(name), &content).unwrap();
        let mut seen = Vec::new();
        for threads in [1, 2, 3] {
            let (code, _, stderr) = run(&dir, threads, &["compensate", "cal.json", name, "-o", "x.csv"]);
            assert_eq!(code, Some(1), "{name}, {threads} threads: {stderr}");
            assert!(
                stderr.contains(name) && stderr.contains(&fragment),
                "{name}, {threads} threads: {stderr}"
            );
            seen.push(stderr);
        }
        assert!(seen.iter().all(|s| s == &seen[0]), "{name}: {seen:#?}");
    }
}
