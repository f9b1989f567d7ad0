//! The hand-written TypeScript of `accelcal_wasm::TYPESCRIPT` against the boundary structs.
//!
//! Each boundary struct is serialized (serde_json, the names serde-wasm-bindgen writes too) from a
//! sample built from core values, and its members are compared with the interface parsed from the
//! TypeScript: the same names, `| null` wherever the struct writes null, and for the structs the page
//! sends back, a member marked `?` may be left out and one marked `| null` may be null. Nested values
//! are followed into the interfaces their types name. A field added to a struct without its
//! TypeScript, or the reverse, fails here.
#![cfg(not(target_arch = "wasm32"))]

use accelcal::plan::{RigUncertainty, preset};
use accelcal::plateau::SampleSpan;
use accelcal::session::{DetectionSettings, ReadSettings};
use accelcal::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_from_model, table2_model};
use accelcal::solve::{Method, ModelChoice, SolveOptions, calibrate};
use accelcal_wasm::boundary::{
    CalibrationJs, ExclusionJs, FitJs, MethodInfoJs, ModelJs, ModelSelectionJs, PlanJs, PlateauJs,
    PositionJs, RigJs, SolutionJs, SolveOptionsJs, SpanJs, plateaus_from_core,
};
use accelcal_wasm::record::{DataSetJs, FindingJs, record_of};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::collections::BTreeMap;

/// One member of an interface: whether it may be left out (`?`) and its type text.
#[derive(Debug, Clone)]
struct Member {
    optional: bool,
    ty: String,
}

type Members = BTreeMap<String, Member>;

/// The text without `/* */` and `//` comments.
fn without_comments(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while !rest.is_empty() {
        if let Some(after) = rest.strip_prefix("/*") {
            rest = after.find("*/").map_or("", |end| &after[end + 2..]);
        } else if let Some(after) = rest.strip_prefix("//") {
            rest = after.find('\n').map_or("", |end| &after[end..]);
        } else {
            let c = rest.chars().next().unwrap_or(' ');
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

/// Splits at `separator` where no bracket is open.
fn split_top(text: &str, separator: char) -> Vec<String> {
    let (mut parts, mut current, mut depth) = (Vec::new(), String::new(), 0i32);
    for c in text.chars() {
        match c {
            '{' | '[' | '(' | '<' => depth += 1,
            '}' | ']' | ')' | '>' => depth -= 1,
            _ => {}
        }
        if c == separator && depth == 0 {
            parts.push(current.trim().to_string());
            current.clear();
        } else {
            current.push(c);
        }
    }
    parts.push(current.trim().to_string());
    parts.retain(|p| !p.is_empty());
    parts
}

/// The members of an object type's body (the text between its braces).
fn members(body: &str) -> Members {
    split_top(body, ';')
        .iter()
        .map(|member| {
            let (name, ty) =
                member.split_once(':').unwrap_or_else(|| panic!("member {member:?} has no type"));
            let name = name.trim();
            let optional = name.ends_with('?');
            (name.trim_end_matches('?').to_string(), Member { optional, ty: ty.trim().to_string() })
        })
        .collect()
}

/// The text inside the braces that open at `open`.
fn braced(text: &str, open: usize) -> &str {
    let mut depth = 0;
    for (i, c) in text[open..].char_indices() {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return &text[open + 1..open + i];
                }
            }
            _ => {}
        }
    }
    panic!("unclosed brace in the TypeScript")
}

/// Every `export interface` and every `export type` that is a union of object types.
struct Declarations {
    interfaces: BTreeMap<String, Members>,
    unions: BTreeMap<String, Vec<Members>>,
}

fn declarations(typescript: &str) -> Declarations {
    let text = without_comments(typescript);
    let mut interfaces = BTreeMap::new();
    let mut unions = BTreeMap::new();
    for (at, _) in text.match_indices("export interface ") {
        let rest = &text[at + "export interface ".len()..];
        let name: String = rest.chars().take_while(|c| c.is_alphanumeric()).collect();
        let open = at + text[at..].find('{').unwrap_or_else(|| panic!("interface {name} has no body"));
        interfaces.insert(name, members(braced(&text, open)));
    }
    for (at, _) in text.match_indices("export type ") {
        let rest = &text[at + "export type ".len()..];
        let name: String = rest.chars().take_while(|c| c.is_alphanumeric()).collect();
        let body = rest.split_once('=').map(|(_, b)| b).unwrap_or_default();
        let end = split_top(body, ';').into_iter().next().unwrap_or_default();
        let variants: Vec<Members> = split_top(&end, '|')
            .iter()
            .filter(|v| v.starts_with('{'))
            .map(|v| members(braced(v, 0)))
            .collect();
        if !variants.is_empty() {
            unions.insert(name, variants);
        }
    }
    Declarations { interfaces, unions }
}

fn nullable(ty: &str) -> bool {
    split_top(ty, '|').iter().any(|part| part == "null")
}

/// What a member's type leads to: the object type its values have, if any.
fn target(ty: &str) -> Option<String> {
    let parts: Vec<String> = split_top(ty, '|').into_iter().filter(|p| p != "null").collect();
    let [single] = parts.as_slice() else { return None };
    let single = single.trim_end_matches("[]").trim();
    Some(single.to_string())
}

impl Declarations {
    /// The members of the object type named or written out in `ty`, for a value `value`.
    fn object(&self, ty: &str, value: &Value) -> Option<Members> {
        if ty.starts_with('{') {
            return Some(members(braced(ty, 0)));
        }
        if let Some(members) = self.interfaces.get(ty) {
            return Some(members.clone());
        }
        // A union of object types: the variant whose literal `kind` is the value's.
        let variants = self.unions.get(ty)?;
        let kind = value.get("kind").and_then(Value::as_str)?;
        variants.iter().find(|v| v.get("kind").is_some_and(|m| m.ty == format!("\"{kind}\""))).cloned()
    }

    /// Compares a serialized value with the object type `ty`, following nested values; `path` names
    /// the place in the error.
    fn compare(&self, path: &str, ty: &str, value: &Value, errors: &mut Vec<String>) {
        self.compare_as(path, ty, value, false, errors);
    }

    /// As [`Self::compare`]; `part`: the TypeScript declares only the members the page reads, so a
    /// member Rust writes beyond them is no error, nor is an optional one Rust leaves out (nested
    /// values are compared whole).
    fn compare_as(&self, path: &str, ty: &str, value: &Value, part: bool, errors: &mut Vec<String>) {
        let Some(expected) = self.object(ty, value) else {
            errors.push(format!("{path}: no TypeScript object type {ty:?}"));
            return;
        };
        let Some(object) = value.as_object() else {
            errors.push(format!("{path}: {value} is not an object, the TypeScript says {ty}"));
            return;
        };
        for key in object.keys().filter(|k| !part && !expected.contains_key(*k)) {
            errors.push(format!("{path}.{key}: written by Rust, missing from the TypeScript {ty}"));
        }
        for (key, member) in &expected {
            let place = format!("{path}.{key}");
            match object.get(key) {
                None if part && member.optional => {}
                None => errors.push(format!("{place}: in the TypeScript {ty}, never written by Rust")),
                Some(Value::Null) if !nullable(&member.ty) => {
                    errors.push(format!("{place}: Rust writes null, the TypeScript type is {}", member.ty))
                }
                Some(nested) => {
                    let Some(inner) = target(&member.ty) else { continue };
                    let element = match nested {
                        Value::Array(items) if member.ty.contains("[]") => items.first(),
                        Value::Object(_) => Some(nested),
                        _ => None,
                    };
                    let is_object = inner.starts_with('{')
                        || self.interfaces.contains_key(&inner)
                        || self.unions.contains_key(&inner);
                    if let (Some(element), true) = (element, is_object) {
                        self.compare(&place, &inner, element, errors);
                    }
                }
            }
        }
    }
}

/// The crate's TypeScript and its record's (`calibrateRecord`).
fn typescript_text() -> String {
    format!("{}\n{}", accelcal_wasm::TYPESCRIPT, accelcal_wasm::record::RECORD_TYPESCRIPT)
}

fn typescript() -> Declarations {
    declarations(&typescript_text())
}

/// The string literals of `export type NAME = "a" | "b";`, in order.
fn string_union(typescript: &str, name: &str) -> Vec<String> {
    let text = without_comments(typescript);
    let start = text.find(&format!("export type {name} =")).unwrap_or_else(|| panic!("no type {name}"));
    let body = text[start..].split_once('=').map(|(_, b)| b).unwrap_or_default();
    let body = body.split(';').next().unwrap_or_default();
    split_top(body, '|').iter().map(|v| v.trim_matches('"').to_string()).collect()
}

/// A struct the page only receives: its serialized sample against the interface.
fn check_output<T: Serialize>(ts: &Declarations, name: &str, sample: &T) -> Vec<String> {
    let value = serde_json::to_value(sample).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut errors = Vec::new();
    ts.compare(name, name, &value, &mut errors);
    errors
}

/// A struct the page also sends: as [`check_output`], and every member the TypeScript lets the page
/// leave out or set to null must be read back.
fn check_both<T: Serialize + DeserializeOwned>(ts: &Declarations, name: &str, sample: &T) -> Vec<String> {
    let mut errors = check_output(ts, name, sample);
    let value = serde_json::to_value(sample).unwrap_or_else(|e| panic!("{name}: {e}"));
    let Some(expected) = ts.object(name, &value) else { return errors };
    for (key, member) in &expected {
        let mut edited = value.clone();
        if member.optional {
            edited.as_object_mut().map(|o| o.remove(key));
            if let Err(error) = serde_json::from_value::<T>(edited.clone()) {
                errors.push(format!("{name}.{key} is optional in the TypeScript, Rust needs it: {error}"));
            }
        }
        if nullable(&member.ty) {
            edited[key.as_str()] = Value::Null;
            if let Err(error) = serde_json::from_value::<T>(edited) {
                errors.push(format!("{name}.{key} may be null in the TypeScript, Rust refuses it: {error}"));
            }
        }
    }
    errors
}

/// A solution with every optional part present: a stated rig uncertainty, an exclusion by hand, a
/// model selection, uncertainties and residuals.
fn solution() -> (accelcal::Plan, Vec<accelcal::Plateau>, accelcal::solve::Solution) {
    let mut plan = preset("centrifuge12").unwrap();
    // Every tolerance stated, so each member of RigUncertainty holds a number.
    let stated = 1e-4;
    plan.rig_uncertainty = Some(RigUncertainty {
        radius_m: Some(stated),
        element_positions_m: Some(stated),
        rate_rel: Some(stated),
        alignment_deg: Some(stated),
        gravity_rel: Some(stated),
        temperature_k: Some(stated),
    });
    let noise = PlateauNoise { std: [1e-3; 3], count: 200, seed: 3 };
    let mut plateaus =
        noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
    plateaus[0].span =
        Some(SampleSpan { start: 10, end: 20, start_time_s: Some(0.1), end_time_s: Some(0.2) });
    plateaus[0].omega_rad_s = Some(34.3);
    let exclude = vec![(0, plan.positions[0].steps_g[0])];
    let options = SolveOptions { exclude, model: ModelChoice::Auto, ..SolveOptions::default() };
    let solution = calibrate(&plan, &plateaus, &options).unwrap();
    (plan, plateaus, solution)
}

fn solve_options() -> SolveOptionsJs {
    SolveOptionsJs {
        method: Some("lsq".to_string()),
        model: Some("auto".to_string()),
        output_unit: Some("V".to_string()),
        source: Some("run.csv".to_string()),
        rails: Some([0.0, 5.0]),
        outlier_threshold: Some(4.0),
        exclude: vec![accelcal_wasm::boundary::ExcludeJs { position: 1, set_g: 10.0 }],
        allow_exact: Some(false),
        thermal: Some(true),
        reference_temperature: Some(20.0),
    }
}

/// A data set as the page sends it: a log's plan, plateaus, a finding of its session, the plan's reason.
fn data_set(name: &str, plan: &accelcal::Plan, plateaus: &[accelcal::Plateau]) -> DataSetJs {
    DataSetJs {
        name: name.to_string(),
        plan: PlanJs::from(plan),
        plateaus: plateaus_from_core(plan, plateaus),
        findings: vec![FindingJs {
            kind: "missing-steps".to_string(),
            severity: "warning".to_string(),
            message: "two steps were not seen".to_string(),
            plateaus: vec![3],
        }],
        plan_reason: Some("accelerated plateaus".to_string()),
        source_sha256: Some("00".repeat(32)),
    }
}

/// The page's method selector and its `MethodName` are the core's registry, in its order.
#[test]
fn the_methods_are_the_cores_registry() {
    let names: Vec<String> = Method::ALL.iter().map(|m| m.name().to_string()).collect();
    assert_eq!(string_union(&typescript_text(), "MethodName"), names);
    let ts = typescript();
    for method in Method::ALL {
        let errors = check_output(&ts, "MethodInfo", &MethodInfoJs::from(method));
        assert!(errors.is_empty(), "{errors:?}");
    }
}

/// The record the page reads (`calibrateRecord`): one file, with no joint part, and a joint fit of two,
/// whose part and sources are followed; the data sets the page sends, with and without their extras.
#[test]
fn the_typescript_matches_the_record() {
    let ts = typescript();
    let (plan, plateaus, _) = solution();
    let tumble = preset("tumble6").unwrap();
    let noise = PlateauNoise { std: [1e-3; 3], count: 200, seed: 4 };
    let static_plateaus =
        noisy_plateaus_from_model(&tumble, &table2_model(), Physics::PerElement, &noise).unwrap();
    let one = [data_set("run.csv", &plan, &plateaus)];
    let two = [data_set("run.csv", &plan, &plateaus), data_set("tumble.csv", &tumble, &static_plateaus)];
    let mut errors = Vec::new();
    for (given, joint) in [(&one[..], false), (&two[..], true)] {
        let record = record_of(given, &SolveOptionsJs::default(), BTreeMap::new()).unwrap();
        let value = serde_json::to_value(&record).unwrap();
        assert_eq!(value["joint"].is_object(), joint, "{}", value["joint"]);
        errors.extend(check_output(&ts, "CalibrationRecord", &record));
    }
    errors.extend(check_both(&ts, "DataSet", &one[0]));
    let bare = DataSetJs {
        findings: vec![],
        plan_reason: None,
        source_sha256: None,
        ..data_set("t.csv", &plan, &plateaus)
    };
    errors.extend(check_both(&ts, "DataSet", &bare));
    errors.extend(check_both(&ts, "Finding", &one[0].findings[0]));
    // The members of the calibration JSON the page reads, with a budget (stated rig tolerances) and a
    // thermal model (plateaus at five temperatures), and without either (a plateau table of a plan
    // that states no tolerances).
    let bare_plan = preset("centrifuge12").unwrap();
    let without = [data_set("bare.csv", &bare_plan, &plateaus)];
    let mut warm = plateaus.clone();
    for (i, plateau) in warm.iter_mut().enumerate() {
        plateau.temperature_c = Some(-40.0 + 30.0 * (i % 5) as f64);
    }
    let thermal = [data_set("warm.csv", &plan, &warm)];
    let thermal_options = SolveOptionsJs { thermal: Some(true), ..SolveOptionsJs::default() };
    for (given, options, budget) in
        [(&thermal[..], &thermal_options, true), (&without[..], &SolveOptionsJs::default(), false)]
    {
        let record = record_of(given, options, BTreeMap::new()).unwrap();
        let json = serde_json::to_value(&record).unwrap()["calibrationJson"].as_str().unwrap().to_string();
        let document: Value = serde_json::from_str(&json).unwrap();
        ts.compare_as("calibrationJson", "CalibrationDocument", &document, true, &mut errors);
        // With a budget, every member the page reads is written (a renamed one would hide as optional).
        let read = ts.interfaces.get("CalibrationDocument").cloned().unwrap_or_default();
        for key in read.keys().filter(|k| budget && document.get(k.as_str()).is_none()) {
            errors.push(format!("calibrationJson.{key}: the page reads it, a record with a budget lacks it"));
        }
    }
    assert!(errors.is_empty(), "the TypeScript and the record's structs disagree:\n{}", errors.join("\n"));
}

#[test]
fn the_typescript_matches_the_boundary_structs() {
    let ts = typescript();
    let (plan, plateaus, solution) = solution();
    let solution_js = SolutionJs::from(&solution);
    let calibration = &solution_js.calibration;
    assert!(calibration.fit.model_selection.is_some() && !calibration.fit.excluded.is_empty());
    let mut errors = check_output(&ts, "Solution", &solution_js);
    errors.extend(check_both(&ts, "Calibration", calibration));
    errors.extend(check_both(&ts, "Plan", &calibration.plan));
    errors.extend(check_both(&ts, "Plan", &PlanJs::from(&preset("tumble6").unwrap())));
    let rig_uncertainty = calibration.plan.rig_uncertainty.clone().unwrap_or_default();
    errors.extend(check_both::<accelcal::formats::plan_toml::RigUncertaintyCamel>(
        &ts,
        "RigUncertainty",
        &rig_uncertainty,
    ));
    errors.extend(check_both::<RigJs>(&ts, "Rig", &calibration.plan.rig));
    errors.extend(check_both::<PositionJs>(&ts, "Position", &calibration.plan.positions[0]));
    errors.extend(check_both::<ModelJs>(&ts, "Model", &calibration.model));
    errors.extend(check_both::<FitJs>(&ts, "FitSummary", &calibration.fit));
    if let Some(selection) = &calibration.fit.model_selection {
        errors.extend(check_both::<ModelSelectionJs>(&ts, "ModelSelection", selection));
    }
    errors.extend(check_both::<ExclusionJs>(&ts, "Exclusion", &calibration.fit.excluded[0]));
    let plateau = PlateauJs::from_core(&plan, &plateaus[0]);
    errors.extend(check_both(&ts, "Plateau", &plateau));
    if let Some(span) = &plateau.span {
        errors.extend(check_both::<SpanJs>(&ts, "SampleSpan", span));
    }
    errors.extend(check_both(&ts, "SolveOptions", &solve_options()));
    errors.extend(check_output(&ts, "PlateauResidual", &solution_js.residuals[0]));
    // The same with every optional part absent, so each null that Rust writes is seen.
    let bare = accelcal::solve::Calibration::new(Method::Paper, table2_model(), plan.clone(), "V", "");
    errors.extend(check_both(&ts, "Calibration", &CalibrationJs::from(&bare)));
    let bare_plateau = accelcal::Plateau::new(0, 10.0, [2.4, 2.5, 2.6]);
    errors.extend(check_both(&ts, "Plateau", &PlateauJs::from_core(&plan, &bare_plateau)));
    let span = SpanJs { start: 0.0, end: 1.0, start_time_s: None, end_time_s: None };
    errors.extend(check_both(&ts, "SampleSpan", &span));
    errors.extend(check_both(&ts, "SolveOptions", &SolveOptionsJs::default()));
    // The user's reading and detection settings cross as the core's own structs.
    let read = ReadSettings {
        columns: Some("ax,ay,az".into()),
        rate_hz: Some(100.0),
        delimiter: Some("comma".into()),
        label: Some("part".into()),
        time: Some("t".into()),
        rate_column: Some("rpm".into()),
        temperature_column: Some("temp".into()),
    };
    errors.extend(check_both(&ts, "ReadOptions", &read));
    let detect = DetectionSettings {
        min_duration_s: Some(2.0),
        noise: Some(1e-3),
        settle_s: Some(0.5),
        band_k: Some(5.0),
        max_error_g: Some(0.2),
        max_tilt_deg: Some(10.0),
        allow_partial: true,
        white_noise_type_a: true,
    };
    errors.extend(check_both(&ts, "DetectOptions", &detect));
    assert!(errors.is_empty(), "the TypeScript and the boundary structs disagree:\n{}", errors.join("\n"));
}

/// The check sees a member missing on either side, a null the TypeScript does not allow, and an
/// optional member that Rust cannot do without.
#[test]
fn the_check_finds_each_kind_of_disagreement() {
    let ts = declarations(
        "export interface Span { start: number; end: number; startTimeS: number | null; endTimeS?: number }",
    );
    let span = SpanJs { start: 1.0, end: 2.0, start_time_s: None, end_time_s: None };
    let errors = check_both(&ts, "Span", &span);
    assert!(errors.iter().any(|e| e.contains("endTimeS: Rust writes null")), "{errors:?}");
    let ts = declarations("export interface Span { start: number; end: number; startTimeS: number | null }");
    let errors = check_both(&ts, "Span", &span);
    assert!(errors.iter().any(|e| e.contains("endTimeS: written by Rust")), "{errors:?}");
    let ts = declarations(
        "export interface Span { start?: number; end: number; startTimeS: number | null; \
         endTimeS: number | null; more: string }",
    );
    let errors = check_both(&ts, "Span", &span);
    assert!(errors.iter().any(|e| e.contains("more: in the TypeScript")), "{errors:?}");
    assert!(errors.iter().any(|e| e.contains("start is optional in the TypeScript")), "{errors:?}");
    // The real declarations parse into the interfaces the page uses.
    let real = typescript();
    for name in ["Plan", "Calibration", "FitSummary", "Solution", "RawResult"] {
        assert!(real.interfaces.contains_key(name), "{name} not parsed");
    }
    assert_eq!(real.unions.get("Rig").map(Vec::len), Some(2));
    for name in
        ["CalibrationRecord", "JointPart", "JointSourceFit", "DataSet", "MethodInfo", "CalibrationDocument"]
    {
        assert!(real.interfaces.contains_key(name), "{name} not parsed");
    }
    // A partial interface: extra members of Rust are fine, a member it lacks or nulls is not.
    let ts = declarations(
        "export interface Part { start: number; gone?: number; endTimeS: number; missing: string }",
    );
    let mut errors = Vec::new();
    ts.compare_as("span", "Part", &serde_json::to_value(&span).unwrap(), true, &mut errors);
    assert_eq!(errors.len(), 2, "{errors:?}");
    assert!(
        errors[0].contains("endTimeS: Rust writes null") && errors[1].contains("missing: in the TypeScript")
    );
    // A union of names is read in order, so a name missing or added is seen.
    assert_eq!(string_union("export type M = \"a\" | \"b\";\nexport type N = \"c\";", "M"), ["a", "b"]);
}
