//! The calibration JSON: a documented, stable schema that reads back bit for bit.
//!
//! # Schema, version 1
//!
//! ```json
//! {
//!   "format": "accelcal-calibration",
//!   "version": 1,
//!   "method": "lsq",                   // "lsq" | "paper" | "ferraris" | "ellipsoid"
//!   "model": "linear",                 // "linear" | "quadratic"
//!   "units": {
//!     "output": "V",                   // unit of the output channels U
//!     "input": "g",                    // always "g"
//!     "gravity_m_s2": 9.797            // what 1 g of input means
//!   },
//!   "bias": [2.44773, 2.50304, 2.48719],          // U0, output unit
//!   "matrix": [[0.02202, -0.00032, -0.00013],     // K, output unit per g, row-major:
//!              [-0.00069, 0.04365, 0.00048],      // row = output axis, column = input axis,
//!              [-0.00127, -0.00059, 0.04367]],    // so matrix[0][1] is the paper's k_yx
//!   "second_order": null,              // K2 (output unit per g²) for "quadratic", else null
//!   "uncertainty": {                   // standard uncertainties (1σ), same layout; or null
//!     "bias": [3], "matrix": [[3], [3], [3]], "second_order": [3] | null
//!   },
//!   "fit": {
//!     "residual_rms": 1.2e-5,          // RMS of all channel residuals, output unit
//!     "chi2_dof": 0.98,                // χ² per degree of freedom, or null
//!     "condition": 3.1,                // condition number of the design (lsq) or of K
//!     "plateaus": 48                   // plateaus used
//!   },
//!   "plan": { ... },                   // the full plan, same fields as the plan TOML
//!   "source": "run.csv",               // where the data came from
//!   "gauge": "imu_tk (...)"            // "ellipsoid" only: how the frame was fixed; else absent
//! }
//! ```
//!
//! The model is `U = K·a + U0 (+ K2 ∘ a²)` with `a` in g. `"plan"` has the fields of
//! [`crate::formats::plan_toml`]: `name`, `description`, `rig` (`kind`, `radius_m`, `gravity_m_s2`,
//! `element_positions_m`) and `positions` (`label`, `toward_centre`, `up`, `steps_g`).
//!
//! Numbers are written in the shortest form that reads back to the same `f64`, so a write followed by
//! a read gives the identical calibration. Unknown members are refused (they are usually typos).
//!
//! Reading checks: `"format"` and `"version"` first (a wrong file is named as such), then the shape
//! (syntax and type errors carry line and column), then the values: every number finite, uncertainties
//! non-negative, `K` invertible, `"model"` agreeing with `"second_order"`, and the plan valid.

use crate::error::{Error, Result};
use crate::formats::plan_toml::PlanDocument;
use crate::model::SensorModel;
use crate::solve::{
    Calibration, Exclusion, ExclusionReason, FitSummary, Method, ModelKind, ModelSelection,
    SelectionCriterion, Uncertainty, UncertaintyBasis,
};
use crate::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// Value of the `"format"` member.
pub const FORMAT_NAME: &str = "accelcal-calibration";
/// The schema version this module writes and reads.
pub const FORMAT_VERSION: u64 = 1;

/// The `"units"` member.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitsDocument {
    /// Unit of the output channels.
    pub output: String,
    /// Unit of the input; always `"g"`.
    pub input: String,
    /// The gravity (m/s²) that 1 g of input means.
    pub gravity_m_s2: f64,
}

/// The `"uncertainty"` member: standard uncertainties, laid out like the parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertaintyDocument {
    pub bias: Vec3,
    pub matrix: Mat3,
    #[serde(default)]
    pub second_order: Option<Vec3>,
}

/// The `"fit"` member.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitDocument {
    pub residual_rms: f64,
    #[serde(default)]
    pub chi2_dof: Option<f64>,
    pub condition: f64,
    pub plateaus: usize,
    /// Whether the model passes its χ² test; null when it cannot be tested.
    #[serde(default)]
    pub adequate: Option<bool>,
    /// What the uncertainties rest on: "plateau variances", "plateau variances scaled for misfit",
    /// "residual scatter" or "unknown".
    #[serde(default)]
    pub uncertainty_basis: Option<String>,
    #[serde(default)]
    pub model_selection: Option<ModelSelectionDocument>,
    #[serde(default)]
    pub excluded: Vec<ExclusionDocument>,
}

/// `"fit.model_selection"`: both candidate fits and the choice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSelectionDocument {
    /// "F test" or "BIC".
    pub criterion: String,
    #[serde(default)]
    pub linear_chi2_dof: Option<f64>,
    #[serde(default)]
    pub quadratic_chi2_dof: Option<f64>,
    /// Per channel: F statistic, or BIC(linear) − BIC(quadratic).
    pub statistic: Vec3,
    /// The F test's 99.9% critical values; null for BIC.
    #[serde(default)]
    pub threshold: Option<Vec3>,
    /// "linear" or "quadratic".
    pub chosen: String,
}

/// One entry of `"fit.excluded"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExclusionDocument {
    /// The position's label and the set point (g).
    pub position: String,
    pub set_g: f64,
    /// "saturated", "by hand" or "outlier".
    pub kind: String,
    /// In words.
    pub reason: String,
    /// For outliers, the studentized residual.
    #[serde(default)]
    pub studentized: Option<f64>,
}

/// The whole calibration document, member for member.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationDocument {
    pub format: String,
    pub version: u64,
    pub method: String,
    pub model: String,
    pub units: UnitsDocument,
    pub bias: Vec3,
    pub matrix: Mat3,
    #[serde(default)]
    pub second_order: Option<Vec3>,
    #[serde(default)]
    pub uncertainty: Option<UncertaintyDocument>,
    pub fit: FitDocument,
    pub plan: PlanDocument,
    #[serde(default)]
    pub source: String,
    /// Every warning given when the calibration was made.
    #[serde(default)]
    pub warnings: Vec<String>,
    /// How the input frame was fixed, for a method that sees only `|a|` (the ellipsoid fit): see
    /// [`crate::solve::free::GAUGE`]. Absent for the other methods.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gauge: Option<String>,
}

/// Only the members that say what the file is, read before anything else.
#[derive(Deserialize)]
struct Header {
    #[serde(default)]
    format: Option<serde_json::Value>,
    #[serde(default)]
    version: Option<serde_json::Value>,
}

impl CalibrationDocument {
    pub fn from_calibration(calibration: &Calibration) -> CalibrationDocument {
        CalibrationDocument {
            format: FORMAT_NAME.to_string(),
            version: FORMAT_VERSION,
            method: calibration.method.name().to_string(),
            model: calibration.model_kind().name().to_string(),
            units: UnitsDocument {
                output: calibration.output_unit.clone(),
                input: "g".to_string(),
                gravity_m_s2: calibration.gravity_m_s2,
            },
            bias: calibration.model.bias,
            matrix: calibration.model.matrix,
            second_order: calibration.model.second_order,
            uncertainty: calibration.uncertainty.as_ref().map(|u| UncertaintyDocument {
                bias: u.bias,
                matrix: u.matrix,
                second_order: u.second_order,
            }),
            fit: FitDocument {
                residual_rms: calibration.fit.residual_rms,
                chi2_dof: calibration.fit.chi2_dof,
                condition: calibration.fit.condition,
                plateaus: calibration.fit.plateaus,
                adequate: calibration.fit.adequate,
                uncertainty_basis: Some(calibration.fit.uncertainty_basis.name().to_string()),
                model_selection: calibration.fit.model_selection.as_ref().map(|m| ModelSelectionDocument {
                    criterion: m.criterion.name().to_string(),
                    linear_chi2_dof: m.linear_chi2_dof,
                    quadratic_chi2_dof: m.quadratic_chi2_dof,
                    statistic: m.statistic,
                    threshold: m.threshold,
                    chosen: m.chosen.name().to_string(),
                }),
                excluded: calibration
                    .fit
                    .excluded
                    .iter()
                    .map(|e| ExclusionDocument {
                        position: calibration
                            .plan
                            .positions
                            .get(e.position)
                            .map_or_else(|| (e.position + 1).to_string(), |p| p.label.clone()),
                        set_g: e.set_g,
                        kind: e.reason.kind().to_string(),
                        reason: e.reason.describe(),
                        studentized: match e.reason {
                            ExclusionReason::Outlier { studentized } => Some(studentized),
                            _ => None,
                        },
                    })
                    .collect(),
            },
            plan: PlanDocument::from_plan(&calibration.plan),
            source: calibration.source.clone(),
            warnings: calibration.warnings.clone(),
            gauge: (calibration.method == Method::Ellipsoid).then(|| crate::solve::free::GAUGE.to_string()),
        }
    }

    /// The calibration, after checking every value.
    pub fn to_calibration(&self) -> Result<Calibration> {
        check_header(Some(&serde_json::Value::from(self.format.clone())), Some(&self.version.into()))?;
        let method = Method::parse(&self.method).ok_or_else(|| {
            Error::invalid(
                "method",
                format!("\"{}\" is not one of lsq, paper, ferraris, ellipsoid", self.method),
            )
        })?;
        let kind = ModelKind::parse(&self.model).ok_or_else(|| {
            Error::invalid("model", format!("\"{}\" is not one of linear, quadratic", self.model))
        })?;
        match (kind, self.second_order.is_some()) {
            (ModelKind::Linear, true) => {
                return Err(Error::invalid("second_order", "must be null for a linear model"));
            }
            (ModelKind::Quadratic, false) => {
                return Err(Error::invalid("second_order", "a quadratic model needs three coefficients"));
            }
            _ => {}
        }
        if self.units.input != "g" {
            return Err(Error::invalid(
                "units.input",
                format!("must be \"g\", got \"{}\"", self.units.input),
            ));
        }
        let gravity = self.units.gravity_m_s2;
        if !(gravity.is_finite() && gravity > 0.0) {
            return Err(Error::invalid("units.gravity_m_s2", format!("must be positive, got {gravity}")));
        }
        check_finite("bias", &self.bias)?;
        for (row, values) in self.matrix.iter().enumerate() {
            check_finite(&format!("matrix row {}", row + 1), values)?;
        }
        if let Some(k2) = &self.second_order {
            check_finite("second_order", k2)?;
        }
        let model = SensorModel { bias: self.bias, matrix: self.matrix, second_order: self.second_order };
        model.inverse_matrix()?;
        let uncertainty = match &self.uncertainty {
            None => None,
            Some(u) => {
                check_non_negative("uncertainty.bias", &u.bias)?;
                for (row, values) in u.matrix.iter().enumerate() {
                    check_non_negative(&format!("uncertainty.matrix row {}", row + 1), values)?;
                }
                if let Some(k2) = &u.second_order {
                    check_non_negative("uncertainty.second_order", k2)?;
                }
                Some(Uncertainty { bias: u.bias, matrix: u.matrix, second_order: u.second_order })
            }
        };
        let fit = &self.fit;
        if !(fit.residual_rms.is_finite() && fit.residual_rms >= 0.0) {
            return Err(Error::invalid("fit.residual_rms", format!("must be ≥ 0, got {}", fit.residual_rms)));
        }
        if let Some(chi2) = fit.chi2_dof
            && !(chi2.is_finite() && chi2 >= 0.0)
        {
            return Err(Error::invalid("fit.chi2_dof", format!("must be ≥ 0 or null, got {chi2}")));
        }
        if !(fit.condition.is_finite() && fit.condition > 0.0) {
            return Err(Error::invalid("fit.condition", format!("must be positive, got {}", fit.condition)));
        }
        let plan = self.plan.to_plan().map_err(prefix_plan)?;
        let uncertainty_basis = match &fit.uncertainty_basis {
            Some(text) => UncertaintyBasis::parse(text).ok_or_else(|| {
                Error::invalid(
                    "fit.uncertainty_basis",
                    format!(
                        "\"{text}\" is not one of \"plateau variances\", \"plateau variances scaled for \
                         misfit\", \"residual scatter\", \"unknown\""
                    ),
                )
            })?,
            None if uncertainty.is_some() => UncertaintyBasis::PlateauVariances,
            None => UncertaintyBasis::Unknown,
        };
        let model_selection = match &fit.model_selection {
            None => None,
            Some(m) => {
                let criterion = SelectionCriterion::parse(&m.criterion).ok_or_else(|| {
                    Error::invalid(
                        "fit.model_selection.criterion",
                        format!("\"{}\" is not \"F test\" or \"BIC\"", m.criterion),
                    )
                })?;
                let chosen = ModelKind::parse(&m.chosen).ok_or_else(|| {
                    Error::invalid(
                        "fit.model_selection.chosen",
                        format!("\"{}\" is not one of linear, quadratic", m.chosen),
                    )
                })?;
                check_finite("fit.model_selection.statistic", &m.statistic)?;
                Some(ModelSelection {
                    criterion,
                    linear_chi2_dof: m.linear_chi2_dof.filter(|v| v.is_finite()),
                    quadratic_chi2_dof: m.quadratic_chi2_dof.filter(|v| v.is_finite()),
                    statistic: m.statistic,
                    threshold: m.threshold,
                    chosen,
                })
            }
        };
        let mut excluded = Vec::with_capacity(fit.excluded.len());
        for (index, e) in fit.excluded.iter().enumerate() {
            let name = format!("fit.excluded[{index}]");
            let position = plan.position_index(&e.position).ok_or_else(|| {
                Error::invalid(&name, format!("names no position of the plan: {:?}", e.position))
            })?;
            let reason = match (e.kind.as_str(), e.studentized) {
                ("saturated", _) => ExclusionReason::Saturated(e.reason.clone()),
                ("by hand", _) => ExclusionReason::ByHand,
                ("outlier", Some(studentized)) if studentized.is_finite() => {
                    ExclusionReason::Outlier { studentized }
                }
                (kind, _) => {
                    return Err(Error::invalid(
                        &name,
                        format!(
                            "kind \"{kind}\" is not saturated, by hand, or outlier with its studentized residual"
                        ),
                    ));
                }
            };
            excluded.push(Exclusion { plateau: index, position, set_g: e.set_g, reason });
        }
        let calibration = Calibration {
            method,
            model,
            output_unit: self.units.output.clone(),
            gravity_m_s2: gravity,
            uncertainty,
            fit: FitSummary {
                residual_rms: fit.residual_rms,
                chi2_dof: fit.chi2_dof,
                condition: fit.condition,
                plateaus: fit.plateaus,
                adequate: fit.adequate,
                uncertainty_basis,
                model_selection,
                excluded,
            },
            plan,
            source: self.source.clone(),
            warnings: self.warnings.clone(),
        };
        calibration.validate()?;
        Ok(calibration)
    }
}

fn prefix_plan(error: Error) -> Error {
    match error {
        Error::InvalidParameter { parameter, message } => {
            Error::InvalidParameter { parameter: format!("plan {parameter}"), message }
        }
        other => other,
    }
}

fn check_header(format: Option<&serde_json::Value>, version: Option<&serde_json::Value>) -> Result<()> {
    match format.and_then(|f| f.as_str()) {
        Some(FORMAT_NAME) => {}
        Some(other) => {
            return Err(Error::Format(format!(
                "not an accelcal calibration: \"format\" is \"{other}\", expected \"{FORMAT_NAME}\""
            )));
        }
        None => {
            return Err(Error::Format(format!(
                "not an accelcal calibration: no \"format\": \"{FORMAT_NAME}\" member"
            )));
        }
    }
    match version.and_then(|v| v.as_u64()) {
        Some(FORMAT_VERSION) => Ok(()),
        Some(other) => Err(Error::Format(format!(
            "unsupported calibration version {other}; this build reads version {FORMAT_VERSION}"
        ))),
        None => Err(Error::Format(format!(
            "the calibration has no integer \"version\" (expected {FORMAT_VERSION})"
        ))),
    }
}

fn check_finite(name: &str, values: &[f64; 3]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::invalid(name, "contains a value that is not finite"))
    }
}

fn check_non_negative(name: &str, values: &[f64; 3]) -> Result<()> {
    if values.iter().all(|v| v.is_finite() && *v >= 0.0) {
        Ok(())
    } else {
        Err(Error::invalid(name, "uncertainties must be finite and ≥ 0"))
    }
}

/// A serde_json error as an [`Error::Parse`] at its line and column.
pub(crate) fn json_error(error: &serde_json::Error) -> Error {
    if error.line() == 0 {
        Error::Format(error.to_string())
    } else {
        // serde_json appends " at line L column C" to the message; the location is carried separately.
        let message = error.to_string();
        let message = match message.rfind(" at line ") {
            Some(index) => message[..index].to_string(),
            None => message,
        };
        Error::parse(error.line() as u64, Some(error.column() as u64), message)
    }
}

/// The calibration as pretty-printed JSON (schema above), ending with a newline.
pub fn write_calibration_json(calibration: &Calibration) -> String {
    let document = CalibrationDocument::from_calibration(calibration);
    match serde_json::to_string_pretty(&document) {
        Ok(mut text) => {
            text.push('\n');
            text
        }
        // Serializing plain structs of numbers and strings into a String does not fail.
        Err(error) => format!("{{\"error\": \"{error}\"}}\n"),
    }
}

/// Reads a calibration written by [`write_calibration_json`] (or by hand, following the schema).
pub fn read_calibration_json(text: &str) -> Result<Calibration> {
    let header: Header = serde_json::from_str(text).map_err(|error| json_error(&error))?;
    check_header(header.format.as_ref(), header.version.as_ref())?;
    let document: CalibrationDocument = serde_json::from_str(text).map_err(|error| json_error(&error))?;
    document.to_calibration()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};

    /// Table 2 of Zhang et al. (2022) as a model, with awkward digits to test the round trip.
    fn sample(quadratic: bool) -> Calibration {
        let mut model = SensorModel::linear(
            [2.44773, 2.50304, 2.48719],
            [[0.02202, -0.00032, -0.00013], [-0.00069, 0.04365, 0.00048], [-0.00127, -0.00059, 0.04367]],
        );
        model.matrix[1][2] = 0.1 + 0.2;
        model.bias[0] = std::f64::consts::PI * 1e-7;
        let mut uncertainty =
            Uncertainty { bias: [1e-5, 2e-5, 3e-5], matrix: [[1e-7; 3]; 3], second_order: None };
        if quadratic {
            model.second_order = Some([0.0000010, 0.0000039, 1.0 / 3.0 * 1e-6]);
            uncertainty.second_order = Some([1e-9, 2e-9, 5e-324]);
        }
        Calibration {
            method: if quadratic { Method::Lsq } else { Method::Paper },
            model,
            output_unit: "V".to_string(),
            gravity_m_s2: 9.797,
            uncertainty: Some(uncertainty),
            fit: FitSummary {
                residual_rms: 1.0 / 7.0 * 1e-5,
                chi2_dof: Some(0.987654321),
                condition: 3.25,
                plateaus: 48,
                ..FitSummary::default()
            },
            plan: centrifuge12(),
            source: "run \"1\".csv".to_string(),
            warnings: Vec::new(),
        }
    }

    #[test]
    fn round_trip_is_exact() {
        for quadratic in [false, true] {
            let calibration = sample(quadratic);
            let text = write_calibration_json(&calibration);
            let back = read_calibration_json(&text).unwrap();
            assert_eq!(back, calibration);
            for (a, b) in back.model.matrix.iter().flatten().zip(calibration.model.matrix.iter().flatten()) {
                assert_eq!(a.to_bits(), b.to_bits());
            }
            assert_eq!(write_calibration_json(&back), text);
        }
        let mut tumble = sample(false);
        tumble.method = Method::Ferraris;
        tumble.plan = tumble6();
        // One gravity: the copy follows the plan's.
        tumble.gravity_m_s2 = tumble.plan.rig.gravity_m_s2();
        tumble.uncertainty = None;
        tumble.fit.chi2_dof = None;
        assert_eq!(read_calibration_json(&write_calibration_json(&tumble)).unwrap(), tumble);
    }

    #[test]
    fn written_layout_follows_the_schema() {
        let text = write_calibration_json(&sample(false));
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(value["format"], "accelcal-calibration");
        assert_eq!(value["version"], 1);
        assert_eq!(value["method"], "paper");
        assert_eq!(value["model"], "linear");
        assert_eq!(value["units"]["input"], "g");
        assert_eq!(value["units"]["output"], "V");
        assert!(value["second_order"].is_null());
        // Row = output axis: matrix[0][1] is k_yx = −0.00032 in Table 2.
        assert_eq!(value["matrix"][0][1], -0.00032);
        assert_eq!(value["plan"]["rig"]["kind"], "centrifuge");
        assert_eq!(value["plan"]["positions"][0]["toward_centre"], "+X");
        assert_eq!(value["fit"]["plateaus"], 48);
    }

    /// Edits the written sample with `edit` and checks the error message contains `fragment`.
    fn check(edit: impl Fn(&mut serde_json::Value), fragment: &str) {
        let mut value: serde_json::Value =
            serde_json::from_str(&write_calibration_json(&sample(true))).unwrap();
        edit(&mut value);
        let text = serde_json::to_string_pretty(&value).unwrap();
        let message = read_calibration_json(&text).unwrap_err().to_string();
        assert!(message.contains(fragment), "{message:?} lacks {fragment:?}");
    }

    #[test]
    fn bad_documents() {
        use serde_json::json;
        check(|v| v["format"] = json!("imucal"), "\"format\" is \"imucal\"");
        check(|v| v.as_object_mut().unwrap().clear(), "no \"format\"");
        check(|v| v["version"] = json!(2), "unsupported calibration version 2");
        check(|v| v["method"] = json!("magic"), "invalid method");
        check(|v| v["model"] = json!("cubic"), "invalid model");
        check(|v| v["model"] = json!("linear"), "must be null for a linear model");
        check(|v| v["second_order"] = json!(null), "needs three coefficients");
        check(|v| v["units"]["input"] = json!("m/s2"), "invalid units.input");
        check(|v| v["units"]["gravity_m_s2"] = json!(-1.0), "invalid units.gravity_m_s2");
        check(|v| v["matrix"] = json!([[1, 0, 0], [1, 0, 0], [0, 0, 1]]), "singular");
        check(|v| v["matrix"][2] = json!([0, 0, 1e308]), "singular");
        check(|v| v["bias"] = json!([1, 2]), "invalid length 2");
        check(|v| v["bias"][1] = json!(null), "invalid type: null");
        check(|v| v["uncertainty"]["bias"][0] = json!(-1.0), "uncertainty.bias");
        check(|v| v["fit"]["condition"] = json!(-0.5), "fit.condition");
        check(|v| v["fit"]["residual_rms"] = json!(-0.5), "fit.residual_rms");
        check(|v| v["biass"] = json!([0, 0, 0]), "unknown field `biass`");
        check(|v| v["plan"]["rig"]["radius_m"] = json!(-0.5), "invalid plan radius");
        check(|v| v["plan"]["positions"][0]["up"] = json!("+X"), "not orthogonal");
        check(|v| v["plan"]["positions"][0]["up"] = json!("sideways"), "expected a sensor axis");
    }

    #[test]
    fn syntax_errors_have_line_and_column() {
        let error =
            read_calibration_json("{\n  \"format\": \"accelcal-calibration\",\n  oops\n}").unwrap_err();
        assert!(
            matches!(error, Error::Parse { location, .. } if location.line == 3 && location.column == Some(3)),
            "{error:?}"
        );
        let error = read_calibration_json("").unwrap_err();
        assert!(error.to_string().contains("EOF"), "{error}");
    }
}
