//! The JavaScript shapes of core values: camelCase boundary structs and their conversions.
//!
//! Core types carry no serde derives, but for the user's settings (`accelcal::session::ReadSettings`,
//! `DetectionSettings`); these structs, the camelCase twins of `accelcal::formats` and those settings
//! are the serialized forms the page sees. Every conversion from JavaScript checks what the core assumes (finite
//! numbers, known axes, indices in range), so a malformed object becomes an error and never a panic
//! further in.

use accelcal::formats::calibration_json::{FitFieldsCamel, ModelSelectionDocumentCamel};
use accelcal::formats::plan_toml::{RigUncertaintyCamel, RigUncertaintyDocument};
use accelcal::plan::{Centrifuge, Position, Rig, SignedAxis};
use accelcal::plateau::SampleSpan;
use accelcal::solve::thermal::ThermalOptions;
use accelcal::solve::{Calibration, FitSummary, Method, ModelChoice, Solution, SolveOptions, Uncertainty};
use accelcal::{Mat3, Plan, Plateau, Result, SensorModel, Vec3};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct PlanJs {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub rig: RigJs,
    pub positions: Vec<PositionJs>,
    /// The rig's `[rig.uncertainty]` standard uncertainties (k = 1); null when the plan states none.
    pub rig_uncertainty: Option<RigUncertaintyCamel>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "camelCase", rename_all_fields = "camelCase", deny_unknown_fields)]
pub enum RigJs {
    Centrifuge { radius_m: f64, gravity_m_s2: f64, element_positions_m: [Vec3; 3] },
    GravityField { gravity_m_s2: f64 },
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct PositionJs {
    pub label: String,
    pub toward_centre: Option<String>,
    pub up: String,
    pub steps_g: Vec<f64>,
}

impl From<&Plan> for PlanJs {
    fn from(plan: &Plan) -> PlanJs {
        let rig = match &plan.rig {
            Rig::Centrifuge(c) => RigJs::Centrifuge {
                radius_m: c.radius_m,
                gravity_m_s2: c.gravity_m_s2,
                element_positions_m: c.element_positions_m,
            },
            Rig::GravityField { gravity_m_s2 } => RigJs::GravityField { gravity_m_s2: *gravity_m_s2 },
        };
        let positions = plan
            .positions
            .iter()
            .map(|p| PositionJs {
                label: p.label.clone(),
                toward_centre: p.toward_centre.map(|a| a.to_string()),
                up: p.up.to_string(),
                steps_g: p.steps_g.clone(),
            })
            .collect();
        let rig_uncertainty =
            plan.rig_uncertainty.as_ref().map(|u| RigUncertaintyDocument::from_rig_uncertainty(u).into());
        PlanJs {
            name: plan.name.clone(),
            description: plan.description.clone(),
            rig,
            positions,
            rig_uncertainty,
        }
    }
}

impl PlanJs {
    /// The core plan, validated.
    pub fn to_core(&self) -> Result<Plan> {
        let rig = match &self.rig {
            RigJs::Centrifuge { radius_m, gravity_m_s2, element_positions_m } => {
                Rig::Centrifuge(Centrifuge {
                    radius_m: *radius_m,
                    gravity_m_s2: *gravity_m_s2,
                    element_positions_m: *element_positions_m,
                })
            }
            RigJs::GravityField { gravity_m_s2 } => Rig::GravityField { gravity_m_s2: *gravity_m_s2 },
        };
        let mut positions = Vec::with_capacity(self.positions.len());
        for (index, p) in self.positions.iter().enumerate() {
            let toward_centre = match &p.toward_centre {
                Some(text) if !text.trim().is_empty() => {
                    Some(SignedAxis::from_name(&format!("position {} toward centre", index + 1), text)?)
                }
                _ => None,
            };
            positions.push(Position {
                label: p.label.clone(),
                toward_centre,
                up: SignedAxis::from_name(&format!("position {} up", index + 1), &p.up)?,
                steps_g: p.steps_g.clone(),
            });
        }
        let plan = Plan {
            name: self.name.clone(),
            description: self.description.clone(),
            rig,
            positions,
            rig_uncertainty: self
                .rig_uncertainty
                .clone()
                .map(|u| RigUncertaintyDocument::from(u).to_rig_uncertainty()),
        };
        plan.validate()?;
        Ok(plan)
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct SpanJs {
    pub start: f64,
    pub end: f64,
    pub start_time_s: Option<f64>,
    pub end_time_s: Option<f64>,
}

impl SpanJs {
    /// Sample numbers `start..end` and their times, as JavaScript numbers.
    pub fn of(start: u64, end: u64, start_time_s: Option<f64>, end_time_s: Option<f64>) -> SpanJs {
        SpanJs { start: start as f64, end: end as f64, start_time_s, end_time_s }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct PlateauJs {
    /// Index into the plan's positions (0-based).
    pub position: usize,
    /// The position's label (informative on input).
    #[serde(default)]
    pub label: String,
    pub set_g: f64,
    pub mean: Vec3,
    pub std: Option<Vec3>,
    pub count: Option<f64>,
    pub span: Option<SpanJs>,
    /// The rig's measured mean rate (rad/s) over the plateau, when the log carried one.
    pub omega_rad_s: Option<f64>,
    /// The variance of each channel's mean from batch means (correlated noise), when it was used.
    pub mean_variance: Option<Vec3>,
    /// The sensor's mean temperature (°C) over the plateau, when the data carried one.
    pub temperature_c: Option<f64>,
}

impl PlateauJs {
    pub fn from_core(plan: &Plan, p: &Plateau) -> PlateauJs {
        PlateauJs {
            position: p.position,
            label: plan.positions.get(p.position).map(|pos| pos.label.clone()).unwrap_or_default(),
            set_g: p.set_g,
            mean: p.mean,
            std: p.std,
            count: p.count.map(|c| c as f64),
            span: p.span.map(|s| SpanJs::of(s.start, s.end, s.start_time_s, s.end_time_s)),
            omega_rad_s: p.omega_rad_s,
            mean_variance: p.mean_variance,
            temperature_c: p.temperature_c,
        }
    }

    /// The core's plateau, checked by [`Plateau::check`]; counts and sample numbers must be whole.
    pub fn to_core(&self, plan: &Plan, row: usize) -> Result<Plateau> {
        let name = format!("plateau {}", row + 1);
        let whole = |what: &str, v: f64| crate::whole_number(&format!("{name} {what}"), v);
        let span = match &self.span {
            Some(s) => Some(SampleSpan {
                start: whole("span start", s.start)?,
                end: whole("span end", s.end)?,
                start_time_s: s.start_time_s.filter(|t| t.is_finite()),
                end_time_s: s.end_time_s.filter(|t| t.is_finite()),
            }),
            None => None,
        };
        let plateau = Plateau {
            position: self.position,
            set_g: self.set_g,
            mean: self.mean,
            std: self.std,
            count: self.count.map(|c| whole("count", c)).transpose()?,
            mean_variance: self.mean_variance,
            span,
            omega_rad_s: self.omega_rad_s,
            temperature_c: self.temperature_c,
        };
        plateau.check(plan, &name)?;
        Ok(plateau)
    }
}

/// Converts a plateau list from JavaScript, checking every row against the plan.
pub fn plateaus_to_core(plan: &Plan, plateaus: &[PlateauJs]) -> Result<Vec<Plateau>> {
    plateaus.iter().enumerate().map(|(row, p)| p.to_core(plan, row)).collect()
}

pub fn plateaus_from_core(plan: &Plan, plateaus: &[Plateau]) -> Vec<PlateauJs> {
    plateaus.iter().map(|p| PlateauJs::from_core(plan, p)).collect()
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct ModelJs {
    pub bias: Vec3,
    pub matrix: Mat3,
    pub second_order: Option<Vec3>,
}

/// The fit summary: the calibration JSON's `"fit"` member in camelCase, with the page's exclusions.
pub type FitJs = FitFieldsCamel<ModelSelectionJs, ExclusionJs>;

/// The calibration JSON's `"fit.model_selection"` in camelCase.
pub type ModelSelectionJs = ModelSelectionDocumentCamel;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct ExclusionJs {
    /// Index into the plateau table given.
    pub plateau: usize,
    /// Position index (0-based) and set point.
    pub position: usize,
    pub set_g: f64,
    /// "saturated", "by hand" or "outlier".
    pub kind: String,
    pub reason: String,
}

fn fit_from_core(fit: &FitSummary) -> FitJs {
    FitJs::from_summary(fit, |e| ExclusionJs {
        plateau: e.plateau,
        position: e.position,
        set_g: e.set_g,
        kind: e.reason.kind().to_string(),
        reason: e.reason.describe(),
    })
}

/// The fit summary; the model selection and exclusions are records of how it was made and do not
/// come back from the page.
fn fit_to_core(fit: &FitJs) -> Result<FitSummary> {
    let uncertainty_basis = match &fit.uncertainty_basis {
        Some(text) => accelcal::solve::UncertaintyBasis::from_name("fit.uncertaintyBasis", text)?,
        None => accelcal::solve::UncertaintyBasis::Unknown,
    };
    Ok(FitSummary {
        residual_rms: fit.residual_rms,
        chi2_dof: fit.chi2_dof,
        condition: fit.condition,
        plateaus: fit.plateaus,
        adequate: fit.adequate,
        uncertainty_basis,
        ..FitSummary::default()
    })
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct CalibrationJs {
    pub method: String,
    pub model: ModelJs,
    pub output_unit: String,
    pub gravity_m_s2: f64,
    pub uncertainty: Option<ModelJs>,
    pub fit: FitJs,
    pub plan: PlanJs,
    #[serde(default)]
    pub source: String,
    #[serde(default)]
    pub warnings: Vec<String>,
}

impl From<&Calibration> for CalibrationJs {
    fn from(c: &Calibration) -> CalibrationJs {
        CalibrationJs {
            method: c.method.name().to_string(),
            model: ModelJs { bias: c.model.bias, matrix: c.model.matrix, second_order: c.model.second_order },
            output_unit: c.output_unit.clone(),
            gravity_m_s2: c.gravity_m_s2,
            uncertainty: c.uncertainty.as_ref().map(|u| ModelJs {
                bias: u.bias,
                matrix: u.matrix,
                second_order: u.second_order,
            }),
            fit: fit_from_core(&c.fit),
            plan: PlanJs::from(&c.plan),
            source: c.source.clone(),
            warnings: c.warnings.clone(),
        }
    }
}

impl ModelJs {
    pub fn to_core(&self) -> SensorModel {
        SensorModel { bias: self.bias, matrix: self.matrix, second_order: self.second_order }
    }
}

impl CalibrationJs {
    /// The core's calibration, checked by [`Calibration::validate`].
    pub fn to_core(&self) -> Result<Calibration> {
        let calibration = Calibration {
            method: Method::from_name(&self.method)?,
            model: self.model.to_core(),
            output_unit: self.output_unit.clone(),
            gravity_m_s2: self.gravity_m_s2,
            uncertainty: self.uncertainty.as_ref().map(|u| Uncertainty {
                bias: u.bias,
                matrix: u.matrix,
                second_order: u.second_order,
            }),
            fit: fit_to_core(&self.fit)?,
            plan: self.plan.to_core()?,
            source: self.source.clone(),
            warnings: self.warnings.clone(),
        };
        calibration.validate()?;
        Ok(calibration)
    }
}

/// One solver of the core's registry (`Method::ALL`), as the page's selector offers it.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct MethodInfoJs {
    pub name: String,
    pub description: String,
}

impl From<Method> for MethodInfoJs {
    fn from(method: Method) -> MethodInfoJs {
        MethodInfoJs { name: method.name().to_string(), description: method.describe().to_string() }
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct SolveOptionsJs {
    pub method: Option<String>,
    pub model: Option<String>,
    pub output_unit: Option<String>,
    pub source: Option<String>,
    /// Output rails `[low, high]`: plateaus at or beyond them are saturated and left out.
    pub rails: Option<[f64; 2]>,
    /// Studentized residual above which a plateau is a candidate outlier (lsq); 0 turns it off.
    pub outlier_threshold: Option<f64>,
    /// Plateaus to leave out by hand.
    #[serde(default)]
    pub exclude: Vec<ExcludeJs>,
    pub allow_exact: Option<bool>,
    /// Also fit the thermal model (the CLI's `--thermal`), with this T_ref (°C; 25 when null).
    pub thermal: Option<bool>,
    pub reference_temperature: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct ExcludeJs {
    pub position: usize,
    pub set_g: f64,
}

impl SolveOptionsJs {
    pub fn to_core(&self) -> Result<SolveOptions> {
        let mut options = SolveOptions { model: ModelChoice::Auto, ..SolveOptions::default() };
        if let Some(text) = &self.method {
            options.method = Method::from_name(text)?;
        }
        if let Some(text) = &self.model {
            options.model = ModelChoice::from_name(text)?;
        }
        if let Some(unit) = &self.output_unit {
            options.output_unit = unit.clone();
        }
        if let Some(source) = &self.source {
            options.source = source.clone();
        }
        options.rails = self.rails;
        // 0 turns the outlier search off; the core's check refuses anything else that is not > 0.
        options.outlier_threshold = self.outlier_threshold.filter(|t| *t != 0.0);
        options.exclude = self.exclude.iter().map(|e| (e.position, e.set_g)).collect();
        options.allow_exact = self.allow_exact.unwrap_or(false);
        options.validate()?;
        Ok(options)
    }

    /// The thermal fit asked for, through the core's mapping of the settings (as the CLI's).
    pub fn thermal_options(&self, solve: &SolveOptions) -> Result<Option<ThermalOptions>> {
        let asked = self.thermal.unwrap_or(false);
        asked.then(|| ThermalOptions::of_settings(self.reference_temperature, solve.model)).transpose()
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct ResidualJs {
    pub plateau: usize,
    pub residual: Vec3,
    pub normalized: Option<Vec3>,
}

#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct SolutionJs {
    pub calibration: CalibrationJs,
    pub residuals: Vec<ResidualJs>,
    pub parameter_names: Vec<String>,
    pub covariance: Option<Vec<Vec<f64>>>,
    pub warnings: Vec<String>,
    /// Plateaus left out as saturated (indices into the table given).
    pub saturated: Vec<usize>,
    /// Plateaus left out as outliers (leaving them out made the χ² test pass).
    pub outliers: Vec<usize>,
}

impl From<&Solution> for SolutionJs {
    fn from(s: &Solution) -> SolutionJs {
        SolutionJs {
            calibration: CalibrationJs::from(&s.calibration),
            residuals: s
                .residuals
                .iter()
                .map(|r| ResidualJs { plateau: r.plateau, residual: r.residual, normalized: r.normalized })
                .collect(),
            parameter_names: s.parameter_names.clone(),
            covariance: s.covariance.clone(),
            warnings: s.warnings.clone(),
            saturated: s.saturated.clone(),
            outliers: s.calibration.fit.outliers(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use accelcal::plan::{PRESET_NAMES, RigUncertainty, preset};

    /// The plateau row converts, or fails with a message containing `needle`.
    fn check(plateau: PlateauJs, needle: &str) {
        let plan = preset("centrifuge12").unwrap();
        match plateau.to_core(&plan, 4) {
            Ok(p) => assert!(needle.is_empty(), "accepted {p:?}"),
            Err(error) => {
                let message = error.to_string();
                assert!(!needle.is_empty() && message.contains(needle), "{message:?} lacks {needle:?}");
                assert!(message.contains("plateau 5"), "{message:?} does not name the row");
            }
        }
    }

    fn row() -> PlateauJs {
        PlateauJs {
            position: 2,
            label: String::new(),
            set_g: 10.0,
            mean: [2.4, 2.5, 2.6],
            std: Some([1e-4; 3]),
            count: Some(1000.0),
            span: Some(SpanJs { start: 10.0, end: 20.0, start_time_s: None, end_time_s: None }),
            omega_rad_s: Some(34.3),
            mean_variance: None,
            temperature_c: None,
        }
    }

    #[test]
    fn plateau_rows_are_checked() {
        check(row(), "");
        check(PlateauJs { position: 12, ..row() }, "has 12 positions");
        check(PlateauJs { mean: [f64::NAN, 0.0, 0.0], ..row() }, "not finite");
        check(PlateauJs { std: Some([0.0, f64::INFINITY, 0.0]), ..row() }, "standard deviation");
        check(PlateauJs { set_g: f64::NEG_INFINITY, ..row() }, "set point");
        check(PlateauJs { count: Some(2.5), ..row() }, "whole number");
        check(PlateauJs { count: Some(-1.0), ..row() }, "whole number");
        check(PlateauJs { omega_rad_s: Some(f64::NAN), ..row() }, "rad/s");
        let backwards = SpanJs { start: 20.0, end: 10.0, start_time_s: None, end_time_s: None };
        check(PlateauJs { span: Some(backwards), ..row() }, "start ≤ end");
    }

    #[test]
    fn plans_cross_both_ways_and_rig_uncertainty_is_checked() {
        let mut stated = preset("centrifuge12").unwrap();
        stated.rig_uncertainty = Some(RigUncertainty {
            radius_m: Some(2e-4),
            element_positions_m: None,
            rate_rel: Some(5e-5),
            alignment_deg: Some(0.05),
            gravity_rel: Some(1e-5),
            temperature_k: Some(0.5),
        });
        let presets = PRESET_NAMES.iter().map(|name| preset(name).unwrap());
        for plan in presets.chain([stated.clone()]) {
            assert_eq!(PlanJs::from(&plan).to_core().unwrap(), plan, "{}", plan.name);
        }
        let mut js = PlanJs::from(&stated);
        js.rig_uncertainty =
            Some(RigUncertaintyCamel { radius_m: Some(-1.0), ..RigUncertaintyCamel::default() });
        assert!(js.to_core().unwrap_err().to_string().contains("rig.uncertainty.radius_m"));
        let mut js = PlanJs::from(&preset("tumble6").unwrap());
        js.rig_uncertainty =
            Some(RigUncertaintyCamel { rate_rel: Some(1e-4), ..RigUncertaintyCamel::default() });
        assert!(js.to_core().unwrap_err().to_string().contains("rate_rel"));
    }

    #[test]
    fn plans_and_options_name_the_bad_value() {
        let mut plan = PlanJs::from(&preset("centrifuge12").unwrap());
        plan.positions[3].up = "W".to_string();
        assert!(plan.to_core().unwrap_err().to_string().contains("position 4 up"));
        let mut plan = PlanJs::from(&preset("tumble6").unwrap());
        plan.rig = RigJs::GravityField { gravity_m_s2: f64::NAN };
        assert!(plan.to_core().unwrap_err().to_string().contains("gravity"));
        let options = SolveOptionsJs { method: Some("magic".to_string()), ..SolveOptionsJs::default() };
        assert!(options.to_core().unwrap_err().to_string().contains("method"));
        let options = SolveOptionsJs { method: None, rails: Some([1.0, 0.0]), ..options };
        assert!(options.to_core().unwrap_err().to_string().contains("rails"));
    }

    /// A valid calibration on the paper's plan, through the boundary.
    fn calibration_js() -> CalibrationJs {
        let plan = preset("centrifuge12").unwrap();
        let calibration = accelcal::solve::Calibration {
            method: accelcal::solve::Method::Lsq,
            model: accelcal::simulate::plateaus::table2_model(),
            output_unit: "V".to_string(),
            gravity_m_s2: plan.rig.gravity_m_s2(),
            uncertainty: Some(accelcal::solve::Uncertainty {
                bias: [1e-5; 3],
                matrix: [[1e-6; 3]; 3],
                second_order: None,
            }),
            fit: accelcal::solve::FitSummary::default(),
            plan,
            source: "test".to_string(),
            warnings: Vec::new(),
        };
        CalibrationJs::from(&calibration)
    }

    #[test]
    fn calibrations_are_validated_at_the_boundary() {
        assert!(calibration_js().to_core().is_ok());
        let refused = |edit: &dyn Fn(&mut CalibrationJs), needle: &str| {
            let mut js = calibration_js();
            edit(&mut js);
            let message = js.to_core().expect_err(needle).to_string();
            assert!(message.contains(needle), "{message:?} lacks {needle:?}");
        };
        // What the boundary accepted before Calibration::validate.
        refused(&|c| c.model.matrix = [[0.02, 0.0, 0.0], [0.04, 0.0, 0.0], [0.0, 0.0, 0.04]], "singular");
        refused(&|c| c.gravity_m_s2 = -9.797, "gravity");
        refused(&|c| c.gravity_m_s2 = 9.81, "disagrees with the plan");
        refused(
            &|c| {
                if let Some(u) = c.uncertainty.as_mut() {
                    u.bias[0] = -1e-5;
                }
            },
            "≥ 0",
        );
    }
}
