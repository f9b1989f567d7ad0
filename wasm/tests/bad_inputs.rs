//! The bad-input corpus (`tests/data/bad/cases.json`) through the wasm API, in a real browser.
//!
//! Each case goes through the functions the page calls for its kind: a `RawSession` and its `calibrate` for
//! raw and labelled logs, `readPlateauCsv` then `calibrate` for plateau tables, `planFromToml`,
//! `validatePlan`, `readPlateauCsv` and `calibrate` for plans, `calibrationFromJson` or
//! `imucalFromJson` then a `CompensatedCsvWriter` over the case's log for calibrations, and
//! `permalinkDecode` for link fragments. A rejection must be a JS `Error` whose message holds every
//! `core_messages` fragment (case-insensitive, as in the core check); an accepted case must give finite
//! numbers only; a harmless variant must give exactly the calibration of its `same_as` case.
#![cfg(target_arch = "wasm32")]

use accelcal_wasm::{api, compensate, exports, formats, session};
use js_sys::{Array, JSON, Object, Reflect};
use std::collections::BTreeMap;
use wasm_bindgen::{JsCast, JsError, JsValue};
use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

// The runners share the manifest's reader; each uses a part of it.
#[allow(dead_code)]
#[path = "../../tests/src/corpus.rs"]
mod corpus;

use corpus::{Case, assert_every_case, mentions_all, parse_cases};

include!(concat!(env!("OUT_DIR"), "/bad_inputs.rs"));

const MANIFEST: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/bad/cases.json"));

/// Slice size for streamed logs: small, so every file is cut many times, as the page's worker does.
const CHUNK: usize = 4093;

/// Kinds the wasm API reads, each with the page's entry points. Every kind in the manifest must be here
/// or in [`NOT_IN_WASM`].
const KINDS: [&str; 7] = ["raw", "labelled", "plateau", "plan", "calibration", "imucal", "permalink"];

/// Cases the wasm API cannot take, with the reason. Empty: every case runs in the browser.
const NOT_IN_WASM: &[(&str, &str)] = &[];

fn load_cases() -> Vec<Case> {
    parse_cases(MANIFEST)
}

fn get(value: &JsValue, key: &str) -> JsValue {
    Reflect::get(value, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
}

fn file(name: &str) -> &'static [u8] {
    BAD_FILES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, bytes)| *bytes)
        .unwrap_or_else(|| panic!("{name} is not in tests/data/bad"))
}

/// The bytes of a case: the committed file, or the generated one.
fn bytes_of(case: &Case) -> Vec<u8> {
    case.generated_bytes().unwrap_or_else(|| file(&case.file).to_vec())
}

/// Text as the page reads a file (`File.text()`: UTF-8, bad bytes replaced).
fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn set(object: &JsValue, key: &str, value: &JsValue) {
    Reflect::set(object, &JsValue::from_str(key), value).expect("set on a plain object");
}

fn load_plan(spec: &str) -> Result<JsValue, JsError> {
    match api::plan_preset(spec) {
        Ok(plan) => Ok(plan),
        Err(_) => api::validate_plan(formats::plan_from_toml(&text(file(spec)))?),
    }
}

fn solve_options(case: &Case) -> JsValue {
    let options: JsValue = Object::new().into();
    if let Some(method) = &case.method {
        set(&options, "method", &JsValue::from_str(method));
    }
    if let Some(rails) = &case.rails {
        set(&options, "rails", &Array::of2(&JsValue::from(rails[0]), &JsValue::from(rails[1])));
    }
    set(&options, "source", &JsValue::from_str(&case.file));
    options
}

/// A raw or labelled log streamed through a `RawSession` and calibrated by it, as the page does: a
/// log that does not fit its plan is refused there.
fn session_solution(bytes: &[u8], plan: &JsValue, case: &Case) -> Result<JsValue, JsError> {
    let read: JsValue = Object::new().into();
    if let Some(columns) = &case.columns {
        // As the page sends them: the text of the CLI's --columns.
        set(&read, "columns", &JsValue::from_str(columns));
    }
    if let Some(label) = &case.label {
        set(&read, "label", &JsValue::from_str(label));
    }
    let options: JsValue = Object::new().into();
    set(&options, "plan", plan);
    set(&options, "read", &read);
    let mut session = session::RawSession::new(options)?;
    for chunk in bytes.chunks(CHUNK) {
        session.push(chunk)?;
    }
    session.finish()?;
    session.calibrate(solve_options(case))
}

/// What an accepted case gave: the calibration, and for a calibration file also the compensated CSV.
struct Outcome {
    calibration: JsValue,
    compensated: Option<String>,
}

fn run(case: &Case) -> Result<Outcome, JsError> {
    let bytes = bytes_of(case);
    let solved = |plan: JsValue, plateaus: JsValue| -> Result<Outcome, JsError> {
        let solution = api::calibrate(plan, plateaus, solve_options(case))?;
        Ok(Outcome { calibration: get(&solution, "calibration"), compensated: None })
    };
    match case.kind.as_str() {
        "raw" | "labelled" => {
            let plan = load_plan(case.plan.as_deref().unwrap_or("centrifuge12"))?;
            let solution = session_solution(&bytes, &plan, case)?;
            Ok(Outcome { calibration: get(&solution, "calibration"), compensated: None })
        }
        "plateau" => {
            let plan = load_plan(case.plan.as_deref().unwrap_or("centrifuge12"))?;
            let plateaus = exports::read_plateau_table(&bytes, plan.clone())?;
            solved(plan, plateaus)
        }
        "plan" => {
            let plan = api::validate_plan(formats::plan_from_toml(&text(&bytes))?)?;
            let data = case.data.as_deref().unwrap_or("plateau_clean.csv");
            let plateaus = exports::read_plateau_table(file(data), plan.clone())?;
            solved(plan, plateaus)
        }
        "calibration" | "imucal" => {
            let calibration = if case.kind == "imucal" {
                formats::imucal_from_json(&text(&bytes), JsValue::NULL)?
            } else {
                formats::calibration_from_json(&text(&bytes))?
            };
            let mut writer = compensate::CompensatedCsvWriterJs::new(
                calibration.clone(),
                Object::new().into(),
                None,
                None,
            )?;
            let mut out = Vec::new();
            for chunk in file(case.data.as_deref().unwrap_or("raw_clean.csv")).chunks(CHUNK) {
                out.extend(writer.push(chunk)?);
            }
            out.extend(writer.finish()?);
            Ok(Outcome { calibration, compensated: Some(text(&out)) })
        }
        "permalink" => {
            let calibration = exports::permalink_decode(&text(&bytes))?;
            Ok(Outcome { calibration, compensated: None })
        }
        other => panic!("{}: kind {other:?} has no wasm entry point listed", case.name),
    }
}

/// Every number in a JS value (objects, arrays, typed arrays left aside) is finite; `Err` names the path.
fn check_finite(value: &JsValue, path: &str) -> Result<usize, String> {
    if let Some(number) = value.as_f64() {
        return if number.is_finite() { Ok(1) } else { Err(format!("{path} is {number}")) };
    }
    if value.is_object() {
        let mut count = 0;
        let keys = Object::keys(value.unchecked_ref::<Object>());
        for key in keys.iter() {
            let key = key.as_string().unwrap_or_default();
            count += check_finite(&get(value, &key), &format!("{path}.{key}"))?;
        }
        return Ok(count);
    }
    Ok(0)
}

/// The calibration as JSON text without `source` (the file name, which a harmless variant changes).
fn comparable(calibration: &JsValue) -> String {
    let copy = JSON::parse(&JSON::stringify(calibration).map(String::from).unwrap_or_default())
        .unwrap_or(JsValue::NULL);
    let _ = Reflect::delete_property(copy.unchecked_ref::<Object>(), &JsValue::from_str("source"));
    JSON::stringify(&copy).map(String::from).unwrap_or_default()
}

/// One case: `Err` says how it failed its expectation.
fn check(case: &Case, results: &BTreeMap<String, Result<Outcome, JsValue>>) -> Result<(), String> {
    let outcome = results.get(&case.name).ok_or("not run")?;
    match (case.expect.as_str(), outcome) {
        ("reject", Err(error)) => {
            let value = error.clone();
            let error: js_sys::Error = value.dyn_into().map_err(|v| format!("{v:?} is not a JS Error"))?;
            let message = String::from(error.message());
            if message.trim().is_empty() {
                return Err("the error has an empty message".to_string());
            }
            mentions_all(&message, &case.core_messages)
        }
        ("reject", Ok(_)) => Err("accepted, expected a rejection".to_string()),
        ("accept" | "same", Err(error)) => {
            let value = error.clone();
            let message = value.dyn_into::<js_sys::Error>().map(|e| String::from(e.message()));
            Err(format!("rejected: {message:?}"))
        }
        ("accept", Ok(outcome)) => {
            let numbers = check_finite(&outcome.calibration, "calibration")?;
            if numbers < 12 {
                return Err(format!("only {numbers} numbers in the calibration"));
            }
            if let Some(csv) = &outcome.compensated {
                let mut rows = 0;
                for line in csv.lines().skip(1) {
                    for field in line.split(',') {
                        let value: f64 = field.parse().map_err(|_| format!("compensated field {field:?}"))?;
                        if !value.is_finite() {
                            return Err(format!("compensated value {value}"));
                        }
                    }
                    rows += 1;
                }
                if rows == 0 {
                    return Err("no compensated rows".to_string());
                }
            }
            Ok(())
        }
        ("same", Ok(outcome)) => {
            let reference = case.same_as.as_deref().ok_or("no same_as")?;
            let Some(Ok(expected)) = results.get(reference) else {
                return Err(format!("its reference {reference} did not give a calibration"));
            };
            let (got, want) = (comparable(&outcome.calibration), comparable(&expected.calibration));
            if got.len() < 100 || got != want {
                return Err(format!("differs from {reference}:\n{got}\nvs\n{want}"));
            }
            Ok(())
        }
        (other, _) => Err(format!("unknown expectation {other:?}")),
    }
}

/// Runs the cases of the given kinds and checks each; returns how many ran.
fn check_kinds(kinds: &[&str]) -> usize {
    let cases: Vec<Case> = load_cases()
        .into_iter()
        .filter(|c| kinds.contains(&c.kind.as_str()))
        .filter(|c| !NOT_IN_WASM.iter().any(|(name, _)| *name == c.name))
        .collect();
    let results: BTreeMap<String, Result<Outcome, JsValue>> =
        cases.iter().map(|case| (case.name.clone(), run(case).map_err(JsValue::from))).collect();
    assert_every_case(&cases, |case| check(case, &results));
    cases.len()
}

#[wasm_bindgen_test]
fn raw_logs() {
    assert_eq!(check_kinds(&["raw"]), 29);
}

#[wasm_bindgen_test]
fn labelled_logs() {
    assert_eq!(check_kinds(&["labelled"]), 4);
}

#[wasm_bindgen_test]
fn plateau_tables() {
    assert_eq!(check_kinds(&["plateau"]), 23);
}

#[wasm_bindgen_test]
fn plans() {
    assert_eq!(check_kinds(&["plan"]), 11);
}

#[wasm_bindgen_test]
fn calibration_files() {
    assert_eq!(check_kinds(&["calibration", "imucal"]), 14);
}

#[wasm_bindgen_test]
fn permalinks() {
    assert_eq!(check_kinds(&["permalink"]), 9);
}

/// Nothing is left out silently: every case has a kind the tests above run, or is listed, with its
/// reason, in [`NOT_IN_WASM`]; every case file is embedded.
#[wasm_bindgen_test]
fn every_case_is_run_or_listed() {
    let cases = load_cases();
    assert_eq!(cases.len(), 90, "the manifest changed: update the counts above");
    for case in &cases {
        assert!(
            KINDS.contains(&case.kind.as_str()),
            "{}: kind {:?} is not run in wasm",
            case.name,
            case.kind
        );
        if case.generate.is_none() {
            file(&case.file);
        }
    }
    for (name, reason) in NOT_IN_WASM {
        assert!(cases.iter().any(|c| c.name == *name), "{name} is not a case");
        assert!(!reason.is_empty());
    }
    assert!(NOT_IN_WASM.is_empty(), "update the count of cases left out");
    let run = cases.iter().filter(|c| !NOT_IN_WASM.iter().any(|(n, _)| *n == c.name)).count();
    assert_eq!(run, 29 + 4 + 23 + 11 + 14 + 9);
}
