//! The bad-input corpus through the core API.
//!
//! `tests/data/bad/cases.json` lists every case: a file, how to read it (`kind`), the plan and
//! solver, and the expected outcome. A rejected case must give an `Error` whose text holds each of
//! `core_messages` (the line and column, or the parameter). An accepted case must give a finite
//! calibration, and a harmless variant (`"expect": "same"`) exactly the calibration of its reference.
//! The same manifest drives the CLI check (cli/tests/bad_inputs.rs) and the browser's.

use accelcal::formats::calibration_json::read_calibration_json;
use accelcal::formats::imucal_json::read_imucal_json;
use accelcal::formats::permalink::decode_permalink;
use accelcal::formats::plan_toml::read_plan_toml;
use accelcal::formats::plateau_csv::read_plateau_csv;
use accelcal::raw::reader::{ColumnRef, ReadOptions};
use accelcal::session::{Session, SessionOptions};
use accelcal::solve::{Calibration, Method, SolveOptions, calibrate};
use accelcal::{Error, Plan, Result};
use accelcal_tests::corpus::{Case, assert_every_case, mentions_all, parse_cases};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const BAD: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/bad");

/// Chunk size used to stream raw logs, small enough that every file is cut many times.
const CHUNK: usize = 4093;

fn load_cases() -> Vec<Case> {
    let path = Path::new(BAD).join("cases.json");
    parse_cases(&std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

fn path_of(file: &str) -> PathBuf {
    Path::new(BAD).join(file)
}

/// The bytes of a case: the committed file, or the generated one.
fn bytes_of(case: &Case) -> Vec<u8> {
    case.generated_bytes().unwrap_or_else(|| {
        std::fs::read(path_of(&case.file)).unwrap_or_else(|e| panic!("{}: {e}", case.file))
    })
}

fn text(bytes: &[u8]) -> Result<&str> {
    std::str::from_utf8(bytes).map_err(|e| Error::Format(format!("not UTF-8 text: {e}")))
}

fn load_plan(spec: &str) -> Result<Plan> {
    match accelcal::plan::preset(spec) {
        Some(plan) => Ok(plan),
        None => {
            let bytes = std::fs::read(path_of(spec)).map_err(|e| Error::Format(e.to_string()))?;
            let plan = read_plan_toml(text(&bytes)?)?;
            plan.validate()?;
            Ok(plan)
        }
    }
}

fn solve_options(case: &Case) -> SolveOptions {
    let method = case.method.as_deref().and_then(Method::parse).unwrap_or(Method::Lsq);
    SolveOptions { method, rails: case.rails, source: case.file.clone(), ..SolveOptions::default() }
}

/// A raw or labelled log streamed in chunks through the core's session.
fn session_plateaus(bytes: &[u8], plan: &Plan, case: &Case) -> Result<Vec<accelcal::Plateau>> {
    let mut read =
        ReadOptions { label: case.label.as_deref().map(ColumnRef::parse), ..ReadOptions::default() };
    if let Some(columns) = &case.columns {
        read.columns = ColumnRef::parse_list(columns)?;
    }
    let mut session = Session::new(plan.clone(), SessionOptions { read, ..SessionOptions::default() })?;
    for chunk in bytes.chunks(CHUNK) {
        session.push(chunk)?;
    }
    let result = session.finish()?;
    match result.refusal() {
        Some(refusal) => Err(refusal),
        None => Ok(result.plateaus),
    }
}

/// Runs a case through the core. `Ok(Some(_))` for a calibration, `Ok(None)` for a file that only
/// needs to read (a calibration to apply).
fn run(case: &Case) -> Result<Option<Calibration>> {
    let bytes = bytes_of(case);
    match case.kind.as_str() {
        "raw" | "labelled" | "plateau" => {
            let plan = load_plan(case.plan.as_deref().unwrap_or("centrifuge12"))?;
            let plateaus = match case.kind.as_str() {
                "raw" | "labelled" => session_plateaus(&bytes, &plan, case)?,
                _ => read_plateau_csv(&bytes, &plan)?,
            };
            Ok(Some(calibrate(&plan, &plateaus, &solve_options(case))?.calibration))
        }
        "plan" => {
            let plan = read_plan_toml(text(&bytes)?)?;
            plan.validate()?;
            let data = case.data.as_deref().unwrap_or("plateau_clean.csv");
            let table = std::fs::read(path_of(data)).map_err(|e| Error::Format(e.to_string()))?;
            let plateaus = read_plateau_csv(&table, &plan)?;
            Ok(Some(calibrate(&plan, &plateaus, &solve_options(case))?.calibration))
        }
        "calibration" | "imucal" => {
            let text = text(&bytes)?;
            let calibration = if case.kind == "imucal" {
                read_imucal_json(text, 9.81)?
            } else {
                read_calibration_json(text)?
            };
            calibration.model.inverse_matrix()?;
            check_finite(&calibration).map_err(Error::data)?;
            Ok(None)
        }
        "permalink" => {
            let calibration = decode_permalink(text(&bytes)?)?;
            check_finite(&calibration).map_err(Error::data)?;
            Ok(Some(calibration))
        }
        other => Err(Error::Format(format!("unknown kind {other:?} in cases.json"))),
    }
}

/// Every number of a calibration is finite.
fn check_finite(c: &Calibration) -> std::result::Result<(), String> {
    let mut values: Vec<f64> = c.model.bias.to_vec();
    values.extend(c.model.matrix.iter().flatten());
    values.extend(c.model.second_order.iter().flatten());
    if let Some(u) = &c.uncertainty {
        values.extend(u.bias);
        values.extend(u.matrix.iter().flatten());
        values.extend(u.second_order.iter().flatten());
    }
    values.extend([c.gravity_m_s2, c.fit.residual_rms, c.fit.condition]);
    values.extend(c.fit.chi2_dof);
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(format!("the calibration holds {v}")),
        None => Ok(()),
    }
}

/// The parts of a calibration a harmless change of the file must not touch (all but `source`).
fn comparable(c: &Calibration) -> Calibration {
    Calibration { source: String::new(), ..c.clone() }
}

/// One case: `Err` says how it failed its expectation.
fn check(
    case: &Case,
    results: &BTreeMap<String, Result<Option<Calibration>>>,
) -> std::result::Result<(), String> {
    let outcome = results.get(&case.name).ok_or("not run")?;
    match (case.expect.as_str(), outcome) {
        ("reject", Err(error)) => mentions_all(&error.to_string(), &case.core_messages),
        ("reject", Ok(_)) => Err("accepted, expected a rejection".to_string()),
        ("accept" | "same", Err(error)) => Err(format!("rejected: {error}")),
        ("accept", Ok(calibration)) => calibration.as_ref().map_or(Ok(()), check_finite),
        ("same", Ok(calibration)) => {
            let reference = case.same_as.as_deref().ok_or("no same_as")?;
            let Some(Ok(expected)) = results.get(reference) else {
                return Err(format!("its reference {reference} did not give a calibration"));
            };
            match (calibration, expected) {
                (Some(got), Some(want)) if comparable(got) == comparable(want) => Ok(()),
                (Some(got), Some(want)) => Err(format!(
                    "differs from {reference}: bias {:?} vs {:?}, matrix {:?} vs {:?}",
                    got.model.bias, want.model.bias, got.model.matrix, want.model.matrix
                )),
                _ => Err("no calibration to compare".to_string()),
            }
        }
        (other, _) => Err(format!("unknown expectation {other:?}")),
    }
}

#[test]
fn every_case_gives_its_expected_outcome() {
    let cases = load_cases();
    let results: BTreeMap<String, Result<Option<Calibration>>> =
        cases.iter().map(|case| (case.name.clone(), run(case))).collect();
    assert_every_case(&cases, |case| check(case, &results));
}

#[test]
fn the_corpus_is_large_and_every_file_is_listed() {
    let cases = load_cases();
    let rejects = cases.iter().filter(|c| c.expect == "reject").count();
    assert!(rejects >= 30, "only {rejects} rejected cases");
    for case in &cases {
        assert!(
            case.generate.is_some() || path_of(&case.file).is_file(),
            "{}: no file {}",
            case.name,
            case.file
        );
        if let Some(reference) = &case.same_as {
            assert!(cases.iter().any(|c| &c.name == reference), "{}: no case {reference}", case.name);
        }
    }
    // Every committed data file is used by some case (the manifest and README are not data).
    for entry in std::fs::read_dir(BAD).unwrap_or_else(|e| panic!("{BAD}: {e}")) {
        let name = entry.map(|e| e.file_name().to_string_lossy().into_owned()).unwrap_or_default();
        if name == "cases.json" || name == "README.md" {
            continue;
        }
        let used = cases.iter().any(|c| c.uses(&name));
        assert!(used, "{name} is in tests/data/bad but no case uses it");
    }
}

#[test]
fn fragments_are_found_in_any_case() {
    assert!(mentions_all("Line 3, column 2: Bad", &["line 3".to_string(), "bad".to_string()]).is_ok());
    let missing = mentions_all("line 3", &["column".to_string()]).unwrap_err();
    assert!(missing.contains("column"), "{missing}");
}

#[test]
fn a_generated_case_has_its_prefix_and_length() {
    let manifest = r#"{"format": "accelcal-bad-inputs", "version": 1, "cases": [
        {"name": "g", "file": "g.csv", "generate": {"prefix": "x,y\n", "byte": "9", "count": 3},
         "rails": [1, 2], "exit": 2}]}"#;
    let case = &parse_cases(manifest)[0];
    assert_eq!(case.generated_bytes().unwrap(), b"x,y\n999");
    assert_eq!((case.rails, case.exit), (Some([1.0, 2.0]), Some(2)));
    assert!(case.uses("g.csv") && !case.uses("h.csv"));
}
