//! What a file is, from its name and its first bytes: the one decision the CLI, the page and the
//! Python package all take through [`sniff`].
//!
//! The rules, in order:
//! 1. Text that starts with `{` (after a BOM and white space) is JSON: accelcal's calibration when it
//!    names the format `"accelcal-calibration"`, imucal's calibration when it carries `K_a` and `b_a`,
//!    else an error naming what was looked for.
//! 2. A name ending in `.toml`, or a first content line that is a TOML table header (`[rig]`) or a
//!    `key = value` pair, is a plan.
//! 3. A delimited table whose first field of the first content line is `position` is a plateau table.
//! 4. A table whose header has a `part` column and imucal's channel names (`acc_x`, `acc_y`,
//!    `acc_z`) is imucal's recorded session: a labelled log whose label column is `part`.
//! 5. A labelled log when a label column is given; else a raw log.
//!
//! A near miss (a JSON object of neither kind, a header `positions` or `set_g,position`) is not
//! taken for the kind it resembles.

use crate::{Error, Result};

/// The kinds of input accelcal reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// Samples over time, plateaus found by detection.
    RawLog,
    /// Samples with a label column naming each sample's position.
    LabelledLog,
    /// imucal's recorded session (`part,…,acc_x,acc_y,acc_z,…`): labelled by `part`.
    ImucalSession,
    /// `position,set_g,ux,uy,uz[,n,sx,sy,sz][,omega_rad_s|rpm]`.
    PlateauTable,
    /// accelcal's calibration JSON (version 1 or 2).
    CalibrationJson,
    /// imucal's calibration JSON (`K_a`, `R_a`, `b_a`).
    ImucalJson,
    /// A plan in TOML.
    PlanToml,
}

impl InputKind {
    pub const ALL: [InputKind; 7] = [
        InputKind::RawLog,
        InputKind::LabelledLog,
        InputKind::ImucalSession,
        InputKind::PlateauTable,
        InputKind::CalibrationJson,
        InputKind::ImucalJson,
        InputKind::PlanToml,
    ];

    /// A stable machine name (the page and Python use it).
    pub fn name(self) -> &'static str {
        match self {
            InputKind::RawLog => "raw-log",
            InputKind::LabelledLog => "labelled-log",
            InputKind::ImucalSession => "imucal-session",
            InputKind::PlateauTable => "plateau-table",
            InputKind::CalibrationJson => "calibration-json",
            InputKind::ImucalJson => "imucal-json",
            InputKind::PlanToml => "plan-toml",
        }
    }

    /// In words, for reports.
    pub fn describe(self) -> &'static str {
        match self {
            InputKind::RawLog => "raw log",
            InputKind::LabelledLog => "labelled log",
            InputKind::ImucalSession => "imucal session (labelled by part)",
            InputKind::PlateauTable => "plateau table",
            InputKind::CalibrationJson => "accelcal calibration JSON",
            InputKind::ImucalJson => "imucal calibration JSON",
            InputKind::PlanToml => "plan (TOML)",
        }
    }

    /// Samples over time (raw or labelled), read by the streaming session.
    pub fn is_log(self) -> bool {
        matches!(self, InputKind::RawLog | InputKind::LabelledLog | InputKind::ImucalSession)
    }

    /// A calibration file of either kind.
    pub fn is_calibration(self) -> bool {
        matches!(self, InputKind::CalibrationJson | InputKind::ImucalJson)
    }
}

/// What [`sniff`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sniffed {
    pub kind: InputKind,
    /// The label column of a labelled log: the one given, or `part` for imucal's session.
    pub label: Option<String>,
}

/// Bytes of the head [`sniff`] needs at most.
pub const SNIFF_BYTES: usize = 64 << 10;

/// Decides what a file is from its name, its first bytes (up to [`SNIFF_BYTES`]) and the label
/// column given, if any (see the module documentation). An error says what the text resembles and
/// why it is refused.
pub fn sniff(name: &str, head: &[u8], label: Option<&str>) -> Result<Sniffed> {
    let head = &head[..head.len().min(SNIFF_BYTES)];
    let text = String::from_utf8_lossy(head);
    let text = text.trim_start_matches('\u{feff}');
    let plain = |kind| Ok(Sniffed { kind, label: None });
    if text.trim_start().starts_with('{') {
        return if text.contains("\"accelcal-calibration\"") {
            plain(InputKind::CalibrationJson)
        } else if text.contains("\"K_a\"") && text.contains("\"b_a\"") {
            plain(InputKind::ImucalJson)
        } else {
            Err(Error::Format(
                "a JSON file that is neither accelcal's calibration (\"format\": \"accelcal-calibration\") nor \
                 imucal's (K_a, R_a, b_a)"
                    .to_string(),
            ))
        };
    }
    let first =
        text.lines().map(str::trim).find(|line| !line.is_empty() && !line.starts_with('#')).unwrap_or("");
    if name.to_ascii_lowercase().ends_with(".toml") || looks_like_toml(first) {
        return plain(InputKind::PlanToml);
    }
    let fields: Vec<String> = first
        .split([',', ';', '\t', ' '])
        .filter(|f| !f.is_empty())
        .map(|f| f.trim_matches(|c| c == '"' || c == '\'').to_ascii_lowercase())
        .collect();
    if fields.first().is_some_and(|f| f == "position") {
        return plain(InputKind::PlateauTable);
    }
    if let Some(label) = label {
        return Ok(Sniffed { kind: InputKind::LabelledLog, label: Some(label.to_string()) });
    }
    let has = |name: &str| fields.iter().any(|f| f == name);
    if has("part") && has("acc_x") && has("acc_y") && has("acc_z") {
        return Ok(Sniffed { kind: InputKind::ImucalSession, label: Some("part".to_string()) });
    }
    plain(InputKind::RawLog)
}

/// A TOML table header (`[rig]`, `[[positions]]`) or `key = value` with a bare key.
fn looks_like_toml(line: &str) -> bool {
    if line.starts_with('[') {
        return line.ends_with(']')
            && line.trim_matches(['[', ']']).chars().all(|c| c.is_alphanumeric() || "_.-".contains(c));
    }
    match line.split_once('=') {
        Some((key, _)) => {
            let key = key.trim();
            !key.is_empty() && key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        }
        None => false,
    }
}

/// The distinct values of a plateau table's `position` column (its first), with `@set_g` when the
/// set point is not 0: what [`crate::recognise::recognise_labels`] takes to choose the plan.
pub fn plateau_table_labels(text: &str) -> Vec<String> {
    let mut labels: Vec<String> = Vec::new();
    let rows = text
        .trim_start_matches('\u{feff}')
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'));
    for line in rows.skip(1) {
        let mut fields = line.split([',', ';', '\t']).map(|f| f.trim().trim_matches('"'));
        let position = fields.next().unwrap_or("");
        let set = fields.next().and_then(|s| s.parse::<f64>().ok()).filter(|v| v.is_finite()).unwrap_or(0.0);
        let label = if set > 0.0 { format!("{position}@{set}") } else { position.to_string() };
        if !labels.contains(&label) {
            labels.push(label);
        }
    }
    labels
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each kind and each near miss, with what it must be taken for (`null`: refused), shared with
    /// the CLI's, the page's and the Python package's tests.
    const CASES: &str = include_str!("../../../tests/data/sniff.json");

    #[test]
    fn each_kind_and_each_near_miss() {
        let cases: Vec<serde_json::Value> = serde_json::from_str(CASES).unwrap();
        for case in &cases {
            let text = case["text"].as_str().unwrap();
            let found = sniff(case["name"].as_str().unwrap(), text.as_bytes(), case["label"].as_str());
            let found = found.ok().map(|s| s.kind.name());
            assert_eq!(found, case["kind"].as_str(), "{}", case["what"]);
        }
        assert!(InputKind::ALL.iter().all(|k| cases.iter().any(|c| c["kind"] == k.name())));
        let imucal = sniff("s.csv", b"part,samples,acc_x,acc_y,acc_z\n", None).unwrap();
        assert_eq!(imucal.label.as_deref(), Some("part"));
    }

    #[test]
    fn plateau_table_labels_carry_the_set_point() {
        let labels = plateau_table_labels("position,set_g,ux,uy,uz\n3,20,1,2,3\n3,20,1,2,3\nx_p,0,1,2,3\n");
        assert_eq!(labels, ["3@20", "x_p"]);
    }
}
