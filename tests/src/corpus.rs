//! The bad-input corpus's manifest (`tests/data/bad/cases.json`) and the checks its three runners share.
//!
//! The core's runner (`tests/tests/bad_inputs.rs`) uses it as `accelcal_tests::corpus`; the CLI's
//! (`cli/tests/bad_inputs.rs`) and the browser's (`wasm/tests/bad_inputs.rs`) include this file with
//! `#[path]`, since they cannot depend on this crate (the browser build must not take its native
//! dependencies). So it uses only std and serde_json.

use serde_json::Value;

/// One case of the manifest: a file, how to read it, and what must come out.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    /// How the file is read: raw, labelled, plateau, plan, calibration, imucal, permalink.
    pub kind: String,
    pub file: String,
    /// "reject", "accept" or "same" (the calibration of `same_as`).
    pub expect: String,
    pub same_as: Option<String>,
    pub plan: Option<String>,
    pub method: Option<String>,
    pub columns: Option<String>,
    pub label: Option<String>,
    pub rails: Option<[f64; 2]>,
    /// A plateau table a plan case is tried with.
    pub data: Option<String>,
    /// Fragments the core's (and the page's) error must hold.
    pub core_messages: Vec<String>,
    /// Fragments the CLI's output must hold.
    pub messages: Vec<String>,
    /// The CLI's arguments, with `{file}`, `{dir}` and `{out}` to fill in.
    pub args: Vec<String>,
    /// The CLI's exit code.
    pub exit: Option<i32>,
    /// A generated file: its prefix, then `count` copies of one byte.
    pub generate: Option<(String, u8, usize)>,
}

fn text_field(value: &Value, key: &str) -> Option<String> {
    value.get(key).and_then(Value::as_str).map(str::to_string)
}

fn strings(value: &Value, key: &str) -> Vec<String> {
    value
        .get(key)
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_str).map(str::to_string).collect())
        .unwrap_or_default()
}

/// The cases of the manifest's text; panics (a test failure) on a malformed manifest.
pub fn parse_cases(manifest: &str) -> Vec<Case> {
    let doc: Value = serde_json::from_str(manifest).unwrap_or_else(|e| panic!("cases.json: {e}"));
    assert_eq!(doc["format"], "accelcal-bad-inputs");
    assert_eq!(doc["version"], 1);
    let cases = doc["cases"].as_array().unwrap_or_else(|| panic!("cases.json has no cases array"));
    cases
        .iter()
        .map(|c| Case {
            name: text_field(c, "name").unwrap_or_default(),
            kind: text_field(c, "kind").unwrap_or_default(),
            file: text_field(c, "file").unwrap_or_default(),
            expect: text_field(c, "expect").unwrap_or_default(),
            same_as: text_field(c, "same_as"),
            plan: text_field(c, "plan"),
            method: text_field(c, "method"),
            columns: text_field(c, "columns"),
            label: text_field(c, "label"),
            rails: c
                .get("rails")
                .and_then(Value::as_array)
                .map(|r| [0, 1].map(|i| r.get(i).and_then(Value::as_f64).unwrap_or(f64::NAN))),
            data: text_field(c, "data"),
            core_messages: strings(c, "core_messages"),
            messages: strings(c, "messages"),
            args: strings(c, "args"),
            exit: c.get("exit").and_then(Value::as_i64).map(|code| code as i32),
            generate: c.get("generate").map(|g| {
                let prefix = g["prefix"].as_str().unwrap_or_default().to_string();
                let byte = g["byte"].as_str().and_then(|s| s.bytes().next()).unwrap_or(b'7');
                (prefix, byte, g["count"].as_u64().unwrap_or(0) as usize)
            }),
        })
        .collect()
}

impl Case {
    /// The bytes of a generated case, or `None` for a committed file.
    pub fn generated_bytes(&self) -> Option<Vec<u8>> {
        let (prefix, byte, count) = self.generate.as_ref()?;
        let mut bytes = prefix.as_bytes().to_vec();
        bytes.resize(prefix.len() + count, *byte);
        Some(bytes)
    }

    /// Whether the case uses the corpus file `name` (as its file, its data or its plan).
    pub fn uses(&self, name: &str) -> bool {
        self.file == name || self.data.as_deref() == Some(name) || self.plan.as_deref() == Some(name)
    }
}

/// `Err` names the first fragment that `message` does not hold (case-insensitive).
pub fn mentions_all(message: &str, fragments: &[String]) -> Result<(), String> {
    let lower = message.to_lowercase();
    match fragments.iter().find(|f| !lower.contains(&f.to_lowercase())) {
        Some(fragment) => Err(format!("{message:?} does not mention {fragment:?}")),
        None => Ok(()),
    }
}

/// Checks every case and fails with the list of those that failed, each with its reason.
pub fn assert_every_case(cases: &[Case], check: impl Fn(&Case) -> Result<(), String>) {
    let failures: Vec<String> = cases
        .iter()
        .filter_map(|case| check(case).err().map(|why| format!("{} ({}): {why}", case.name, case.file)))
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}
