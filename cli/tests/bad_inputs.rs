//! The bad-input corpus through the `accelcal` binary.
//!
//! Every case of `tests/data/bad/cases.json` runs with its `args` (`{file}` is the case's file,
//! `{dir}` the corpus folder, `{out}` a scratch output file). The exit code must be the listed one;
//! stderr (or, for an accepted run, anything printed) must hold every fragment of `messages` (the file
//! name and the line and column, or the parameter) and no panic; stdout must hold no NaN or infinity. A harmless variant must print the
//! same calibration JSON as its reference, apart from the `source` it names.

// The runners share the manifest's reader; each uses a part of it.
#[allow(dead_code)]
#[path = "../../tests/src/corpus.rs"]
mod corpus;

use corpus::{Case, assert_every_case, mentions_all, parse_cases};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const BAD: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/bad");
const SCRATCH: &str = env!("CARGO_TARGET_TMPDIR");

#[derive(Debug)]
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// The file a case reads: committed, or generated into the scratch folder.
fn file_of(case: &Case) -> PathBuf {
    match case.generated_bytes() {
        Some(bytes) => {
            let path = Path::new(SCRATCH).join(&case.file);
            std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            path
        }
        None => Path::new(BAD).join(&case.file),
    }
}

fn run(case: &Case) -> Run {
    let file = file_of(case);
    let out = Path::new(SCRATCH).join(format!("{}.out", case.name));
    let args: Vec<String> = case
        .args
        .iter()
        .map(|a| {
            a.replace("{file}", &file.to_string_lossy())
                .replace("{dir}", BAD)
                .replace("{out}", &out.to_string_lossy())
        })
        .collect();
    let output = Command::new(env!("CARGO_BIN_EXE_accelcal"))
        .args(&args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run accelcal: {e}"));
    let mut stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    if let Ok(written) = std::fs::read_to_string(&out) {
        stdout.push_str(&written);
        let _ = std::fs::remove_file(&out);
    }
    Run { code: output.status.code(), stdout, stderr: String::from_utf8_lossy(&output.stderr).into_owned() }
}

/// A NaN or infinity written as a number: `NaN`, `nan`, `inf`, `-inf`, `Infinity` as a whole word.
fn has_non_finite(text: &str) -> bool {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .any(|word| matches!(word.to_ascii_lowercase().as_str(), "nan" | "inf" | "infinity"))
}

/// The calibration JSON of a run without the members that name the input file (its name and hash).
fn calibration_of(run: &Run) -> Option<Value> {
    let mut json: Value = serde_json::from_str(&run.stdout).ok()?;
    json.as_object_mut()?.remove("source");
    json.as_object_mut()?.remove("source_sha256");
    Some(json)
}

fn check(case: &Case, runs: &BTreeMap<String, Run>) -> Result<(), String> {
    let run = runs.get(&case.name).ok_or("not run")?;
    if run.code != case.exit {
        return Err(format!("exit {:?}, expected {:?}; stderr: {}", run.code, case.exit, run.stderr.trim()));
    }
    if run.stderr.contains("panicked") {
        return Err(format!("panicked: {}", run.stderr.trim()));
    }
    if has_non_finite(&run.stdout) {
        return Err("a NaN or infinity in the output".to_string());
    }
    // A rejection explains itself on stderr; an accepted run's warnings may be in its report.
    let said = if run.code == Some(0) { format!("{}{}", run.stdout, run.stderr) } else { run.stderr.clone() };
    mentions_all(&said, &case.messages).map_err(|why| format!("the output: {why}"))?;
    if case.expect == "same" {
        let reference = case.same_as.as_deref().ok_or("no same_as")?;
        let want =
            runs.get(reference).and_then(calibration_of).ok_or("its reference printed no calibration")?;
        let got = calibration_of(run).ok_or("printed no calibration JSON")?;
        if got != want {
            return Err(format!("prints a different calibration than {reference}"));
        }
    }
    Ok(())
}

#[test]
fn every_case_exits_and_explains_as_listed() {
    let path = Path::new(BAD).join("cases.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    // Permalinks are a browser input: the CLI has no command for them, every other kind has args.
    let (cases, browser_only): (Vec<Case>, Vec<Case>) =
        parse_cases(&text).into_iter().partition(|c| c.kind != "permalink");
    assert!(browser_only.iter().all(|c| c.args.is_empty()), "a permalink case has CLI args");
    assert!(cases.iter().all(|c| !c.args.is_empty()), "a case has no CLI args");
    assert!(cases.len() >= 30, "only {} cases", cases.len());
    let runs: BTreeMap<String, Run> = cases.iter().map(|c| (c.name.clone(), run(c))).collect();
    assert_every_case(&cases, |c| check(c, &runs));
}

#[test]
fn non_finite_words_are_spotted() {
    assert!(has_non_finite("\"bias\": [NaN, 1.0]"));
    assert!(has_non_finite("x = -inf"));
    assert!(!has_non_finite("information, infer, 1e-5"));
}
