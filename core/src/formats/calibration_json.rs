//! The calibration JSON: a documented, stable schema that reads back bit for bit.
//!
//! # Schema, version 3
//!
//! Version 3 adds the thermal model (issue 19); a calibration without one is still written as
//! version 2, and versions 1 and 2 still read:
//!
//! ```json
//!   "thermal": {
//!     "reference_c": 25,               // T_ref: every polynomial is in T − T_ref (°C)
//!     "range_c": [-40, 85],            // the plateaus' temperatures: where the polynomials are evidence
//!     "temperatures_c": [-40, -10, 25, 55, 85],
//!     "model": "linear",
//!     "degrees": {"bias": 2, "scale factors": 2, "cross-couplings": 0, "second-order terms": 0},
//!     "channels": [{"terms": [{"parameter": "U0x", "degree": 0, "value": 2.44, "u": 1e-5}, ...],
//!                   "covariance": [[...], ...], "chi2": 40.1, "dof": 66}, ...],  // x, y, z
//!     "weighted": true, "adequate": true,
//!     "selection": ["bias raised to degree 1: F = ... against ... at 99.9 %", ...],
//!     "uncertainty": "type A from the thermal fit's covariance ...; and the rig's type B (...)"
//!   }                                  // what each u covers; derived, not read back
//! ```
//!
//! # Schema, version 2
//!
//! Version 2 adds the uncertainty budget (issue 9; GUM, JCGM 100) and the certificate's data; every
//! new member may be absent or null, and version 1 files (without them) still read:
//!
//! ```json
//!   "uncertainty_scope": "type A only: the rig's uncertainties are not stated",  // or what it covers
//!   "parameter_names": ["U0x", "k_xx", "k_yx", "k_zx", "U0y", ...],  // lsq's order
//!   "covariance": [[...], ...],        // combined covariance (k = 1) in that order
//!   "uncertainty_budget": [            // per parameter, each source's standard uncertainty (k = 1)
//!     {"parameter": "U0x", "noise": 1e-5, "radius": 2e-6, "element_positions": 3e-6, "rate": 1e-6,
//!      "alignment": 8e-5, "gravity": 2e-7, "closed_form_bias": null}, ...],
//!   "budget_notes": ["..."],
//!   "coverage_factor": 2,
//!   "expanded": { "bias": [3], "matrix": [[3], [3], [3]], "second_order": null },  // k·uncertainty
//!   "meta": {"serial": "A123", "operator": "...", ...},  // identity and conditions (--meta)
//!   "plateaus": [{"position": "1", "set_g": 10, "mean": [3], "std": [3], "count": 500,
//!                 "omega_rad_s": null, "temperature_c": 25.1}, ...],  // the plateaus fitted
//!   "source_sha256": "…"               // SHA-256 of the source file, hex
//! ```
//!
//! `"uncertainty"` is the combined standard uncertainty (k = 1) when a budget was made, else the
//! solver's noise-only one. The rest of version 1 is unchanged:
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
//!   "gauge": "imu_tk (...)",           // "ellipsoid" only: how the frame was fixed; else absent
//!   "plan_choice": {                   // only when the plan was recognised (no --plan)
//!     "plan": "tumble6", "reason": "..."
//!   },
//!   "sources": [                       // only for a joint fit of several files
//!     { "file": "run.csv", "plan": "centrifuge12", "plateaus": 48, "plan_choice": null }
//!   ]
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
use crate::solve::thermal::{ChannelThermal, GROUPS, MAX_DEGREE, ThermalModel, group_of};
use crate::solve::{
    Calibration, Exclusion, ExclusionReason, FitSummary, Method, ModelKind, ModelSelection,
    SelectionCriterion, Uncertainty, UncertaintyBasis,
};
use crate::uncertainty::{Contribution, Scope, Source, TYPE_A_ONLY, UncertaintyBudget};
use crate::{Mat3, Plateau, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Value of the `"format"` member.
pub const FORMAT_NAME: &str = "accelcal-calibration";
/// The schema version this module writes for a calibration without a thermal model.
pub const FORMAT_VERSION: u64 = 2;
/// The version written when the calibration carries a thermal model, the newest read.
pub const THERMAL_VERSION: u64 = 3;
/// The oldest version it reads.
pub const OLDEST_VERSION: u64 = 1;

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
    pub second_order: Option<Vec3>,
}

twin_structs! {
    /// The `"fit"` member's shape; `S` is the model selection's, `E` an exclusion's.
    #[serde(bound(
        serialize = "S: serde::Serialize, E: serde::Serialize",
        deserialize = "S: serde::Deserialize<'de>, E: serde::Deserialize<'de>"
    ))]
    FitFields / FitFieldsCamel<S, E> {
        pub residual_rms: f64,
        pub chi2_dof: Option<f64>,
        pub condition: f64,
        pub plateaus: usize,
        /// Whether the model passes its χ² test; null when it cannot be tested.
        pub adequate: Option<bool>,
        /// What the uncertainties rest on: "plateau variances", "plateau variances scaled for misfit",
        /// "residual scatter" or "unknown".
        pub uncertainty_basis: Option<String>,
        pub model_selection: Option<S>,
        /// The plateaus left out; the page's entries name them by index.
        #[serde(default)]
        pub excluded: Vec<E>,
    }
}

/// The `"fit"` member.
pub type FitDocument = FitFields<ModelSelectionDocument, ExclusionDocument>;

twin_structs! {
    /// `"fit.model_selection"`: both candidate fits and the choice.
    ModelSelectionDocument / ModelSelectionDocumentCamel {
        /// "F test" or "BIC".
        pub criterion: String,
        pub linear_chi2_dof: Option<f64>,
        pub quadratic_chi2_dof: Option<f64>,
        /// Per channel: F statistic, or BIC(linear) − BIC(quadratic).
        pub statistic: Vec3,
        /// The F test's 99.9% critical values; null for BIC.
        pub threshold: Option<Vec3>,
        /// "linear" or "quadratic".
        pub chosen: String,
    }
}

impl From<&ModelSelection> for ModelSelectionDocument {
    fn from(m: &ModelSelection) -> ModelSelectionDocument {
        ModelSelectionDocument {
            criterion: m.criterion.name().to_string(),
            linear_chi2_dof: m.linear_chi2_dof,
            quadratic_chi2_dof: m.quadratic_chi2_dof,
            statistic: m.statistic,
            threshold: m.threshold,
            chosen: m.chosen.name().to_string(),
        }
    }
}

impl<E> FitFieldsCamel<ModelSelectionDocumentCamel, E> {
    /// The fit summary's figures for JavaScript, with the exclusions made by `exclusion`.
    pub fn from_summary(fit: &FitSummary, exclusion: impl Fn(&Exclusion) -> E) -> Self {
        FitFieldsCamel {
            residual_rms: fit.residual_rms,
            chi2_dof: fit.chi2_dof,
            condition: fit.condition,
            plateaus: fit.plateaus,
            adequate: fit.adequate,
            uncertainty_basis: Some(fit.uncertainty_basis.name().to_string()),
            model_selection: fit.model_selection.as_ref().map(|m| ModelSelectionDocument::from(m).into()),
            excluded: fit.excluded.iter().map(exclusion).collect(),
        }
    }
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
    pub second_order: Option<Vec3>,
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
    /// The plan recognised from the data and why, when none was given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan_choice: Option<PlanChoiceDocument>,
    /// The files of a joint fit, each with its own plan; empty for one file.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<SourceDocument>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty_scope: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameter_names: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<Vec<Vec<f64>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty_budget: Option<Vec<BudgetRowDocument>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub budget_notes: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage_factor: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expanded: Option<UncertaintyDocument>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub meta: Option<BTreeMap<String, String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plateaus: Option<Vec<PlateauDocument>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source_sha256: Option<String>,
    /// The thermal model (version 3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermal: Option<ThermalDocument>,
}

/// `"thermal"`: each parameter group as a polynomial in `T − T_ref` ([`crate::solve::thermal`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalDocument {
    pub reference_c: f64,
    pub range_c: [f64; 2],
    pub temperatures_c: Vec<f64>,
    pub model: String,
    /// Each group's degree, by the group's name.
    pub degrees: BTreeMap<String, usize>,
    /// Channels x, y, z.
    pub channels: Vec<ThermalChannelDocument>,
    pub weighted: bool,
    pub adequate: bool,
    pub selection: Vec<String>,
    /// What each `u` covers ([`ThermalModel::uncertainty_statement`]): written for the reader of the
    /// file, derived from the rest when read (absent in the first version 3 files).
    #[serde(default)]
    pub uncertainty: String,
}

/// One channel of `"thermal"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalChannelDocument {
    pub terms: Vec<ThermalTermDocument>,
    /// Covariance of the terms' values (k = 1), in the terms' order.
    pub covariance: Vec<Vec<f64>>,
    pub chi2: f64,
    pub dof: usize,
}

/// One coefficient: of parameter `parameter` (lsq's names), the coefficient of `(T − T_ref)^degree`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalTermDocument {
    pub parameter: String,
    pub degree: usize,
    pub value: f64,
    /// Standard uncertainty (k = 1).
    pub u: f64,
    /// Each source's standard uncertainty (k = 1), by the budget's source names ("noise", "radius",
    /// ...); their squares sum to `u²`. Absent in the first version 3 files.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub u_by_source: BTreeMap<String, f64>,
}

impl ThermalDocument {
    pub fn from_model(thermal: &ThermalModel) -> ThermalDocument {
        let channels = thermal
            .channels
            .iter()
            .enumerate()
            .map(|(channel, fit)| {
                let names = crate::solve::lsq::channel_parameter_names(channel, thermal.model);
                ThermalChannelDocument {
                    terms: fit
                        .terms
                        .iter()
                        .enumerate()
                        .map(|(k, &(regressor, degree))| ThermalTermDocument {
                            parameter: names.get(regressor).cloned().unwrap_or_default(),
                            degree,
                            value: fit.values[k],
                            u: fit.covariance[k][k].max(0.0).sqrt(),
                            u_by_source: fit
                                .budget
                                .iter()
                                .filter_map(|(source, u)| Some((source.name().to_string(), *u.get(k)?)))
                                .collect(),
                        })
                        .collect(),
                    covariance: fit.covariance.clone(),
                    chi2: fit.chi2,
                    dof: fit.dof,
                }
            })
            .collect();
        ThermalDocument {
            reference_c: thermal.reference_c,
            range_c: [thermal.range_c.0, thermal.range_c.1],
            temperatures_c: thermal.temperatures_c.clone(),
            model: thermal.model.name().to_string(),
            degrees: GROUPS.iter().zip(thermal.degrees).map(|(g, d)| (g.to_string(), d)).collect(),
            channels,
            weighted: thermal.weighted,
            adequate: thermal.adequate,
            selection: thermal.selection.clone(),
            uncertainty: thermal.uncertainty_statement(),
        }
    }

    /// The thermal model, checked: finite numbers, degrees within 0..3, each channel's terms those
    /// its degrees give, in order, and a square covariance.
    pub fn to_model(&self) -> Result<ThermalModel> {
        let bad = |what: &str| Error::invalid("thermal", what.to_string());
        let model = match self.model.as_str() {
            "linear" => ModelKind::Linear,
            "quadratic" => ModelKind::Quadratic,
            other => return Err(bad(&format!("model \"{other}\" is not linear or quadratic"))),
        };
        let mut degrees = [0; 4];
        for (slot, group) in degrees.iter_mut().zip(GROUPS) {
            *slot = *self.degrees.get(group).ok_or_else(|| bad(&format!("degrees lacks \"{group}\"")))?;
            if *slot > MAX_DEGREE {
                return Err(bad(&format!("the degree of the {group} is above {MAX_DEGREE}")));
            }
        }
        if self.degrees.len() != GROUPS.len() {
            return Err(bad(
                "degrees names a group that is not bias, scale factors, cross-couplings or second-order terms",
            ));
        }
        let numbers = [self.reference_c, self.range_c[0], self.range_c[1]];
        if !numbers.iter().chain(&self.temperatures_c).all(|v| v.is_finite())
            || self.range_c[0] > self.range_c[1]
        {
            return Err(bad("a temperature is not finite, or the range is reversed"));
        }
        if self.channels.len() != 3 {
            return Err(bad("needs three channels"));
        }
        let mut channels = Vec::with_capacity(3);
        for (channel, document) in self.channels.iter().enumerate() {
            let names = crate::solve::lsq::channel_parameter_names(channel, model);
            let expected: Vec<(usize, usize)> = (0..names.len())
                .flat_map(|r| (0..=degrees[group_of(r, channel)]).map(move |d| (r, d)))
                .collect();
            let terms: Vec<(usize, usize)> = document
                .terms
                .iter()
                .map(|t| (names.iter().position(|n| *n == t.parameter).unwrap_or(usize::MAX), t.degree))
                .collect();
            let n = expected.len();
            let mut budget: Vec<(Source, Vec<f64>)> = Vec::new();
            for term in &document.terms {
                for name in term.u_by_source.keys() {
                    let source = Source::parse(name).ok_or_else(|| {
                        bad(&format!("u_by_source names \"{name}\", not a source of the budget"))
                    })?;
                    if !budget.iter().any(|(s, _)| *s == source) {
                        budget.push((source, Vec::new()));
                    }
                }
            }
            budget.sort_by_key(|(source, _)| Source::ALL.iter().position(|s| s == source));
            for (source, values) in &mut budget {
                *values = document
                    .terms
                    .iter()
                    .map(|t| t.u_by_source.get(source.name()).copied().unwrap_or(0.0))
                    .collect();
            }
            let finite = document.terms.iter().all(|t| t.value.is_finite() && t.u.is_finite())
                && budget.iter().flat_map(|(_, u)| u).all(|u| u.is_finite() && *u >= 0.0)
                && document.covariance.iter().flatten().all(|v| v.is_finite())
                && document.chi2.is_finite();
            if terms != expected
                || document.covariance.len() != n
                || document.covariance.iter().any(|r| r.len() != n)
                || !finite
            {
                return Err(bad(&format!(
                    "channel {} does not hold the terms its degrees give, with finite values and a {n}×{n} covariance",
                    ["x", "y", "z"][channel]
                )));
            }
            channels.push(ChannelThermal {
                terms,
                values: document.terms.iter().map(|t| t.value).collect(),
                covariance: document.covariance.clone(),
                chi2: document.chi2,
                dof: document.dof,
                budget,
            });
        }
        let [x, y, z]: [ChannelThermal; 3] = channels.try_into().map_err(|_| bad("needs three channels"))?;
        Ok(ThermalModel {
            reference_c: self.reference_c,
            range_c: (self.range_c[0], self.range_c[1]),
            temperatures_c: self.temperatures_c.clone(),
            model,
            degrees,
            channels: [x, y, z],
            weighted: self.weighted,
            adequate: self.adequate,
            selection: self.selection.clone(),
        })
    }
}

/// `"plan_choice"`: a recognised plan's name and the reason.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanChoiceDocument {
    pub plan: String,
    pub reason: String,
}

/// One entry of `"sources"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceDocument {
    pub file: String,
    pub plan: String,
    pub plateaus: usize,
    pub plan_choice: Option<PlanChoiceDocument>,
}

/// Where a calibration's data came from, beyond `"source"`: written by
/// [`write_calibration_json_with`], read by [`read_provenance`]. The calibration itself does not
/// depend on it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Provenance {
    pub plan_choice: Option<PlanChoiceDocument>,
    pub sources: Vec<SourceDocument>,
}

/// One row of `"uncertainty_budget"`: a parameter and each source's standard uncertainty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetRowDocument {
    pub parameter: String,
    pub noise: Option<f64>,
    pub radius: Option<f64>,
    pub element_positions: Option<f64>,
    pub rate: Option<f64>,
    pub alignment: Option<f64>,
    pub gravity: Option<f64>,
    pub closed_form_bias: Option<f64>,
}

impl BudgetRowDocument {
    fn slot(&mut self, source: Source) -> &mut Option<f64> {
        match source {
            Source::Noise => &mut self.noise,
            Source::Radius => &mut self.radius,
            Source::ElementPositions => &mut self.element_positions,
            Source::Rate => &mut self.rate,
            Source::Alignment => &mut self.alignment,
            Source::Gravity => &mut self.gravity,
            Source::ClosedFormBias => &mut self.closed_form_bias,
        }
    }
}

/// One fitted plateau in `"plateaus"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateauDocument {
    /// The position's label in the plan.
    pub position: String,
    pub set_g: f64,
    pub mean: Vec3,
    pub std: Option<Vec3>,
    pub count: Option<u64>,
    pub omega_rad_s: Option<f64>,
    /// Each channel's variance of the mean from batch means (correlated noise), when it was used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_variance: Option<Vec3>,
    /// The sensor's mean temperature over the plateau (°C), when the data carried one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_c: Option<f64>,
}

/// A calibration with what version 2 adds: its budget, the certificate's metadata, the plateaus it
/// was fitted to and the source file's hash.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CalibrationExtras {
    pub budget: Option<UncertaintyBudget>,
    /// `--meta key=value` pairs (sensor, serial, customer, operator, date, temperature_c, rig,
    /// traceability, notes...).
    pub meta: BTreeMap<String, String>,
    pub plateaus: Vec<Plateau>,
    pub source_sha256: Option<String>,
    /// The plan choice and the sources of a joint fit.
    pub provenance: Provenance,
    /// The thermal model, when the calibration has one (version 3).
    pub thermal: Option<ThermalModel>,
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
                model_selection: calibration.fit.model_selection.as_ref().map(ModelSelectionDocument::from),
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
            gauge: calibration.gauge().map(str::to_string),
            plan_choice: None,
            sources: Vec::new(),
            uncertainty_scope: calibration.uncertainty.as_ref().map(|_| TYPE_A_ONLY.to_string()),
            parameter_names: None,
            covariance: None,
            uncertainty_budget: None,
            budget_notes: None,
            coverage_factor: None,
            expanded: None,
            meta: None,
            plateaus: None,
            source_sha256: None,
            thermal: None,
        }
    }

    /// The document with version 2's members; the budget's combined uncertainty replaces the solver's.
    pub fn from_record(calibration: &Calibration, extras: &CalibrationExtras) -> CalibrationDocument {
        let mut document = CalibrationDocument::from_calibration(calibration);
        document.plan_choice = extras.provenance.plan_choice.clone();
        document.sources = extras.provenance.sources.clone();
        if let Some(budget) = &extras.budget {
            let combined = budget.as_uncertainty();
            let k = budget.coverage_factor;
            let scale = |v: Vec3| v.map(|x| x * k);
            document.expanded = Some(UncertaintyDocument {
                bias: scale(combined.bias),
                matrix: combined.matrix.map(scale),
                second_order: combined.second_order.map(scale),
            });
            document.uncertainty = Some(UncertaintyDocument {
                bias: combined.bias,
                matrix: combined.matrix,
                second_order: combined.second_order,
            });
            document.uncertainty_scope = Some(budget.scope.statement());
            document.parameter_names = Some(budget.parameter_names.clone());
            document.covariance = Some(budget.covariance.clone());
            document.coverage_factor = Some(k);
            document.budget_notes = (!budget.notes.is_empty()).then(|| budget.notes.clone());
            let rows = budget
                .parameter_names
                .iter()
                .enumerate()
                .map(|(p, name)| {
                    let mut row = BudgetRowDocument {
                        parameter: name.clone(),
                        noise: None,
                        radius: None,
                        element_positions: None,
                        rate: None,
                        alignment: None,
                        gravity: None,
                        closed_form_bias: None,
                    };
                    for c in &budget.contributions {
                        *row.slot(c.source) = c.standard.get(p).copied();
                    }
                    row
                })
                .collect();
            document.uncertainty_budget = Some(rows);
        }
        if !extras.meta.is_empty() {
            document.meta = Some(extras.meta.clone());
        }
        if !extras.plateaus.is_empty() {
            let label =
                |i: usize| calibration.plan.positions.get(i).map(|p| p.label.clone()).unwrap_or_default();
            document.plateaus = Some(
                extras
                    .plateaus
                    .iter()
                    .map(|p| PlateauDocument {
                        position: label(p.position),
                        set_g: p.set_g,
                        mean: p.mean,
                        std: p.std,
                        count: p.count,
                        omega_rad_s: p.omega_rad_s,
                        mean_variance: p.mean_variance,
                        temperature_c: p.temperature_c,
                    })
                    .collect(),
            );
        }
        document.source_sha256 = extras.source_sha256.clone();
        if let Some(thermal) = &extras.thermal {
            document.version = THERMAL_VERSION;
            document.thermal = Some(ThermalDocument::from_model(thermal));
        }
        document
    }

    /// Version 2's members, checked.
    pub fn to_extras(&self, plan: &crate::Plan) -> Result<CalibrationExtras> {
        let mut extras = CalibrationExtras {
            meta: self.meta.clone().unwrap_or_default(),
            source_sha256: self.source_sha256.clone(),
            provenance: Provenance { plan_choice: self.plan_choice.clone(), sources: self.sources.clone() },
            thermal: self.thermal.as_ref().map(ThermalDocument::to_model).transpose()?,
            ..CalibrationExtras::default()
        };
        if let Some(hash) = &extras.source_sha256
            && !(hash.len() == 64 && hash.bytes().all(|b| b.is_ascii_hexdigit()))
        {
            return Err(Error::invalid("source_sha256", "must be 64 hexadecimal digits"));
        }
        for (index, p) in self.plateaus.iter().flatten().enumerate() {
            let name = format!("plateaus[{index}]");
            // A plan without positions (hand-held orientations) names none.
            let free = plan.positions.is_empty() && p.position.is_empty();
            let position =
                free.then_some(0).or_else(|| plan.position_index(&p.position)).ok_or_else(|| {
                    Error::invalid(&name, format!("names position \"{}\" that the plan lacks", p.position))
                })?;
            let plateau = Plateau {
                position,
                set_g: p.set_g,
                mean: p.mean,
                std: p.std,
                count: p.count,
                mean_variance: p.mean_variance,
                span: None,
                omega_rad_s: p.omega_rad_s,
                temperature_c: p.temperature_c,
            };
            plateau.check(plan, &name)?;
            extras.plateaus.push(plateau);
        }
        if self.parameter_names.is_some() != self.covariance.is_some() {
            return Err(Error::invalid("covariance", "and parameter_names come together or not at all"));
        }
        if let (Some(names), Some(covariance)) = (&self.parameter_names, &self.covariance) {
            let n = names.len();
            let expected = if self.model == "quadratic" { 15 } else { 12 };
            if n != expected || covariance.len() != n || covariance.iter().any(|row| row.len() != n) {
                return Err(Error::invalid(
                    "covariance",
                    format!("must be {expected}×{expected}, matching parameter_names and the model"),
                ));
            }
            if !covariance.iter().flatten().all(|v| v.is_finite()) || (0..n).any(|i| covariance[i][i] < 0.0) {
                return Err(Error::invalid("covariance", "must be finite with a non-negative diagonal"));
            }
            let mut contributions: Vec<Contribution> = Vec::new();
            for (p, row) in self.uncertainty_budget.iter().flatten().enumerate() {
                let mut row = row.clone();
                for source in Source::ALL {
                    if let Some(value) = *row.slot(source) {
                        if !(value.is_finite() && value >= 0.0) {
                            return Err(Error::invalid(
                                format!("uncertainty_budget[{p}].{}", source.name()),
                                "must be finite and ≥ 0",
                            ));
                        }
                        let entry = match contributions.iter_mut().position(|c| c.source == source) {
                            Some(i) => &mut contributions[i],
                            None => {
                                contributions.push(Contribution {
                                    source,
                                    standard: vec![0.0; n],
                                    covariance: vec![vec![0.0; n]; n],
                                });
                                let last = contributions.len() - 1;
                                &mut contributions[last]
                            }
                        };
                        if p < n {
                            entry.standard[p] = value;
                            entry.covariance[p][p] = value * value;
                        }
                    }
                }
            }
            contributions.sort_by_key(|c| Source::ALL.iter().position(|s| *s == c.source));
            let values = {
                let model =
                    SensorModel { bias: self.bias, matrix: self.matrix, second_order: self.second_order };
                crate::uncertainty::parameter_vector(
                    &model,
                    if self.model == "quadratic" { ModelKind::Quadratic } else { ModelKind::Linear },
                )
            };
            let scope = match self.uncertainty_scope.as_deref() {
                None | Some(TYPE_A_ONLY) => Scope::TypeAOnly,
                Some(_) => Scope::TypeAAndB {
                    stated: plan
                        .rig_uncertainty
                        .as_ref()
                        .map(|u| u.stated().iter().map(|(k, _)| k.to_string()).collect())
                        .unwrap_or_default(),
                },
            };
            let coverage_factor = self.coverage_factor.unwrap_or(crate::uncertainty::COVERAGE_FACTOR);
            if !(coverage_factor.is_finite() && coverage_factor > 0.0) {
                return Err(Error::invalid("coverage_factor", "must be positive"));
            }
            extras.budget = Some(UncertaintyBudget {
                parameter_names: names.clone(),
                values,
                covariance: covariance.clone(),
                contributions,
                scope,
                coverage_factor,
                notes: self.budget_notes.clone().unwrap_or_default(),
            });
        }
        Ok(extras)
    }

    /// The calibration, after checking every value.
    pub fn to_calibration(&self) -> Result<Calibration> {
        check_header(Some(&serde_json::Value::from(self.format.clone())), Some(&self.version.into()))?;
        let method = named("method", &self.method, Method::parse, &Method::names("or"))?;
        let kind = model_kind("model", &self.model)?;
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
            Some(text) => UncertaintyBasis::from_name("fit.uncertainty_basis", text)?,
            None if uncertainty.is_some() => UncertaintyBasis::PlateauVariances,
            None => UncertaintyBasis::Unknown,
        };
        let model_selection = match &fit.model_selection {
            None => None,
            Some(m) => {
                let criterion = named(
                    "fit.model_selection.criterion",
                    &m.criterion,
                    SelectionCriterion::parse,
                    "\"F test\" or \"BIC\"",
                )?;
                let chosen = model_kind("fit.model_selection.chosen", &m.chosen)?;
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

/// A name read with `parse`; the error names the member (`parameter`) and the `choices`.
fn named<T>(parameter: &str, text: &str, parse: impl Fn(&str) -> Option<T>, choices: &str) -> Result<T> {
    parse(text).ok_or_else(|| Error::invalid(parameter, format!("\"{text}\" is not {choices}")))
}

/// A model name: linear or quadratic; `parameter` names the member in the error.
fn model_kind(parameter: &str, text: &str) -> Result<ModelKind> {
    named(parameter, text, ModelKind::parse, "one of linear, quadratic")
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
        Some(v) if (OLDEST_VERSION..=THERMAL_VERSION).contains(&v) => Ok(()),
        Some(other) => Err(Error::Format(format!(
            "unsupported calibration version {other}; this build reads versions {OLDEST_VERSION} to \
             {THERMAL_VERSION}"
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
    write_calibration_json_with(calibration, &Provenance::default())
}

/// [`write_calibration_json`] with the plan choice and the sources of a joint fit.
pub fn write_calibration_json_with(calibration: &Calibration, provenance: &Provenance) -> String {
    let mut document = CalibrationDocument::from_calibration(calibration);
    document.plan_choice = provenance.plan_choice.clone();
    document.sources = provenance.sources.clone();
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
    Ok(read_calibration_record(text)?.0)
}

/// A calibration with its budget, metadata and plateaus as version 2 JSON.
pub fn write_calibration_record(calibration: &Calibration, extras: &CalibrationExtras) -> String {
    let document = CalibrationDocument::from_record(calibration, extras);
    match serde_json::to_string_pretty(&document) {
        Ok(mut text) => {
            text.push('\n');
            text
        }
        Err(error) => format!("{{\"error\": \"{error}\"}}\n"),
    }
}

/// Reads a version 1 or 2 calibration with what version 2 adds (empty for version 1). The
/// returned calibration's `uncertainty` is the file's: the combined one when it has a budget.
pub fn read_calibration_record(text: &str) -> Result<(Calibration, CalibrationExtras)> {
    let header: Header = serde_json::from_str(text).map_err(|error| json_error(&error))?;
    check_header(header.format.as_ref(), header.version.as_ref())?;
    let document: CalibrationDocument = serde_json::from_str(text).map_err(|error| json_error(&error))?;
    let calibration = document.to_calibration()?;
    let extras = document.to_extras(&calibration.plan)?;
    Ok((calibration, extras))
}

/// The plan choice and sources of a calibration file (empty when it has none).
pub fn read_provenance(text: &str) -> Result<Provenance> {
    let header: Header = serde_json::from_str(text).map_err(|error| json_error(&error))?;
    check_header(header.format.as_ref(), header.version.as_ref())?;
    let document: CalibrationDocument = serde_json::from_str(text).map_err(|error| json_error(&error))?;
    Ok(Provenance { plan_choice: document.plan_choice, sources: document.sources })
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
        assert_eq!(value["version"], 2);
        assert_eq!(value["uncertainty_scope"], TYPE_A_ONLY);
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
        check(|v| v["version"] = json!(4), "unsupported calibration version 4");
        check(|v| v["covariance"] = json!([[1.0]]), "invalid covariance");
        check(|v| v["source_sha256"] = json!("abc"), "64 hexadecimal");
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
    fn version_1_files_still_read() {
        let calibration = sample(false);
        let mut value: serde_json::Value =
            serde_json::from_str(&write_calibration_json(&calibration)).unwrap();
        value["version"] = serde_json::json!(1);
        value.as_object_mut().unwrap().remove("uncertainty_scope");
        let (back, extras) = read_calibration_record(&value.to_string()).unwrap();
        assert_eq!(back, calibration);
        assert_eq!(extras, CalibrationExtras::default());
    }

    #[test]
    fn a_record_round_trips() {
        let mut plan = centrifuge12();
        plan.rig_uncertainty =
            Some(crate::plan::RigUncertainty { radius_m: Some(2e-4), ..Default::default() });
        let (solution, fitted) = crate::export::test_support::budgeted_fit(&plan, 1);
        let (budget, plateaus) = (fitted.budget.clone().unwrap(), fitted.plateaus.clone());
        let mut meta = BTreeMap::new();
        meta.insert("serial".to_string(), "SN-42".to_string());
        let extras = CalibrationExtras { meta, source_sha256: Some("ab".repeat(32)), ..fitted };
        let text = write_calibration_record(&solution.calibration, &extras);
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(value["coverage_factor"], 2.0);
        assert_eq!(value["meta"]["serial"], "SN-42");
        assert!(value["uncertainty_scope"].as_str().unwrap().contains("radius_m"));
        assert_eq!(value["uncertainty_budget"][1]["parameter"], "k_xx");
        assert!(value["uncertainty_budget"][1]["radius"].as_f64().unwrap() > 0.0);
        assert_eq!(value["expanded"]["matrix"][0][0], 2.0 * budget.standard()[1]);
        assert_eq!(value["uncertainty"]["matrix"][0][0], budget.standard()[1]);
        let (back, read) = read_calibration_record(&text).unwrap();
        assert_eq!(back.uncertainty.unwrap(), budget.as_uncertainty());
        let read_budget = read.budget.unwrap();
        assert_eq!(read_budget.covariance, budget.covariance);
        assert_eq!(read_budget.scope, budget.scope);
        assert_eq!(
            read.plateaus,
            plateaus.iter().map(|p| Plateau { span: None, ..p.clone() }).collect::<Vec<_>>()
        );
        assert_eq!(read.meta["serial"], "SN-42");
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
