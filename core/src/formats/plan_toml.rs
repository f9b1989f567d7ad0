//! Plans as TOML, and the plan boundary structs that the calibration JSON embeds.
//!
//! A plan file reads like this (the `centrifuge12` preset, shortened):
//!
//! ```toml
//! name = "centrifuge12"
//! description = "Twelve-position centrifuge plan"
//!
//! [rig]
//! kind = "centrifuge"          # or "gravity_field"
//! radius_m = 0.5               # nominal radius R0 at which set points are stated
//! gravity_m_s2 = 9.797         # 1 g of input
//! # Position of the x, y and z sensing elements from the mount centre (m, sensor frame).
//! element_positions_m = [[0.037, 0.0, 0.0], [0.0, -0.006, 0.0], [0.0, 0.0, -0.006]]
//!
//! [[positions]]
//! label = "1"
//! toward_centre = "+X"         # sensor axis pointing at the spin axis (centrifuge only)
//! up = "-Y"                    # or: down = "+Y"
//! steps_g = [0.0, 10.0, 20.0, 30.0]
//! ```
//!
//! The rig's standard uncertainties (k = 1) go in an optional table; every key is optional, and a
//! key left out is not stated (presets state none):
//!
//! ```toml
//! [rig.uncertainty]
//! radius_m = 0.0002            # R0 (m)
//! element_positions_m = 0.0001 # each component of each element's offset (m)
//! rate_rel = 5e-5              # angular rate, relative, one systematic value for the campaign
//! alignment_deg = 0.05         # mounting, each position on its own, about each of the three axes
//! gravity_rel = 1e-5           # local g, relative
//! temperature_k = 0.5          # the temperature sensor (K), for the thermal model
//! ```
//!
//! A gravity-field rig takes only `alignment_deg` and `gravity_rel`.
//!
//! Rules:
//! - Axes are written `+X`, `-Y`, `Z` (= `+Z`), case-insensitive.
//! - Each position gives exactly one of `up` and `down`.
//! - On a centrifuge the set points may be given as `steps_g` (g at the nominal radius), `omega_rad_s`
//!   or `rpm`; exactly one of them. Angular rates become set points with `ω² = set·g/R0`.
//! - A gravity-field position has no `toward_centre`; its steps default to one static step `[0.0]`.
//! - `element_positions_m` defaults to all elements at the mount centre.
//! - After reading, the plan is validated ([`Plan::validate`]).
//!
//! Syntax and type errors carry the line and column of the offending value.

use crate::Vec3;
use crate::error::{Error, Result};
use crate::plan::{
    Centrifuge, Plan, Position, Rig, RigUncertainty, SignedAxis, set_g_from_omega, set_g_from_rpm,
};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A sensor axis with sign as text (`"+X"`); checked when deserialized, so a bad axis is reported at
/// its place in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AxisText(pub SignedAxis);

impl Serialize for AxisText {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.0.to_string())
    }
}

impl<'de> Deserialize<'de> for AxisText {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<AxisText, D::Error> {
        let text = String::deserialize(deserializer)?;
        match SignedAxis::parse(&text) {
            Some(axis) => Ok(AxisText(axis)),
            None => Err(serde::de::Error::custom(format!(
                "expected a sensor axis such as \"+X\" or \"-Z\", got \"{text}\""
            ))),
        }
    }
}

/// Kind of rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RigKind {
    Centrifuge,
    #[serde(alias = "gravity", alias = "tumble")]
    GravityField,
}

/// The `[rig]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigDocument {
    pub kind: RigKind,
    /// Nominal radius R0 (m); centrifuge only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// Local gravity (m/s²).
    pub gravity_m_s2: f64,
    /// Position of each sensing element from the mount centre (m, sensor frame); centrifuge only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub element_positions_m: Option<[Vec3; 3]>,
    /// The `[rig.uncertainty]` table: standard uncertainties (k = 1) of the rig.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<RigUncertaintyDocument>,
}

twin_structs! {
    /// The `[rig.uncertainty]` table, exactly these keys; its camelCase twin is the page's.
    #[derive(Default)]
    RigUncertaintyDocument / RigUncertaintyCamel {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub radius_m: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub element_positions_m: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub rate_rel: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub alignment_deg: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub gravity_rel: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub temperature_k: Option<f64>,
    }
}

impl RigUncertaintyDocument {
    pub fn from_rig_uncertainty(u: &RigUncertainty) -> RigUncertaintyDocument {
        RigUncertaintyDocument {
            radius_m: u.radius_m,
            element_positions_m: u.element_positions_m,
            rate_rel: u.rate_rel,
            alignment_deg: u.alignment_deg,
            gravity_rel: u.gravity_rel,
            temperature_k: u.temperature_k,
        }
    }

    pub fn to_rig_uncertainty(&self) -> RigUncertainty {
        RigUncertainty {
            radius_m: self.radius_m,
            element_positions_m: self.element_positions_m,
            rate_rel: self.rate_rel,
            alignment_deg: self.alignment_deg,
            gravity_rel: self.gravity_rel,
            temperature_k: self.temperature_k,
        }
    }
}

/// One `[[positions]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionDocument {
    pub label: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub toward_centre: Option<AxisText>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up: Option<AxisText>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub down: Option<AxisText>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps_g: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega_rad_s: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpm: Option<Vec<f64>>,
}

/// A whole plan, as stored in TOML files and in the `"plan"` member of the calibration JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanDocument {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub rig: RigDocument,
    /// Empty for a free plan.
    #[serde(default)]
    pub positions: Vec<PositionDocument>,
}

impl PlanDocument {
    /// The document of a plan, with `up` and `steps_g` written out.
    pub fn from_plan(plan: &Plan) -> PlanDocument {
        let rig = match &plan.rig {
            Rig::Centrifuge(c) => RigDocument {
                kind: RigKind::Centrifuge,
                radius_m: Some(c.radius_m),
                gravity_m_s2: c.gravity_m_s2,
                element_positions_m: Some(c.element_positions_m),
                uncertainty: plan.rig_uncertainty.as_ref().map(RigUncertaintyDocument::from_rig_uncertainty),
            },
            Rig::GravityField { gravity_m_s2 } => RigDocument {
                kind: RigKind::GravityField,
                radius_m: None,
                gravity_m_s2: *gravity_m_s2,
                element_positions_m: None,
                uncertainty: plan.rig_uncertainty.as_ref().map(RigUncertaintyDocument::from_rig_uncertainty),
            },
        };
        let positions = plan
            .positions
            .iter()
            .map(|p| PositionDocument {
                label: p.label.clone(),
                toward_centre: p.toward_centre.map(AxisText),
                up: Some(AxisText(p.up)),
                down: None,
                steps_g: Some(p.steps_g.clone()),
                omega_rad_s: None,
                rpm: None,
            })
            .collect();
        PlanDocument { name: plan.name.clone(), description: plan.description.clone(), rig, positions }
    }

    /// The plan this document describes, validated.
    pub fn to_plan(&self) -> Result<Plan> {
        let rig = match self.rig.kind {
            RigKind::Centrifuge => {
                let Some(radius_m) = self.rig.radius_m else {
                    return Err(Error::invalid("rig.radius_m", "a centrifuge needs its nominal radius"));
                };
                Rig::Centrifuge(Centrifuge {
                    radius_m,
                    gravity_m_s2: self.rig.gravity_m_s2,
                    element_positions_m: self.rig.element_positions_m.unwrap_or([[0.0; 3]; 3]),
                })
            }
            RigKind::GravityField => {
                if self.rig.radius_m.is_some() || self.rig.element_positions_m.is_some() {
                    return Err(Error::invalid(
                        "rig",
                        "a gravity-field rig has no radius_m or element_positions_m",
                    ));
                }
                Rig::GravityField { gravity_m_s2: self.rig.gravity_m_s2 }
            }
        };
        // Angular rates need a sane rig before conversion.
        let probe = Plan {
            name: self.name.clone(),
            description: String::new(),
            rig: rig.clone(),
            positions: vec![],
            rig_uncertainty: None,
        };
        check_rig(&probe)?;
        let mut positions = Vec::with_capacity(self.positions.len());
        for (index, p) in self.positions.iter().enumerate() {
            let name = format!("position {} ({})", index + 1, p.label);
            let up = match (p.up, p.down) {
                (Some(up), None) => up.0,
                (None, Some(down)) => down.0.negated(),
                (Some(_), Some(_)) => return Err(Error::invalid(name, "gives both up and down; give one")),
                (None, None) => return Err(Error::invalid(name, "needs up or down")),
            };
            let given = [p.steps_g.is_some(), p.omega_rad_s.is_some(), p.rpm.is_some()];
            if given.iter().filter(|&&g| g).count() > 1 {
                return Err(Error::invalid(name, "gives more than one of steps_g, omega_rad_s and rpm"));
            }
            let steps_g = match (&rig, &p.steps_g, &p.omega_rad_s, &p.rpm) {
                (_, Some(steps), _, _) => steps.clone(),
                (Rig::Centrifuge(c), None, Some(omega), None) => {
                    check_rates(&name, "omega_rad_s", omega)?;
                    omega.iter().map(|&w| set_g_from_omega(c, w)).collect()
                }
                (Rig::Centrifuge(c), None, None, Some(rpm)) => {
                    check_rates(&name, "rpm", rpm)?;
                    rpm.iter().map(|&r| set_g_from_rpm(c, r)).collect()
                }
                (Rig::GravityField { .. }, None, None, None) => vec![0.0],
                (Rig::GravityField { .. }, _, _, _) => {
                    return Err(Error::invalid(name, "a gravity-field position has no angular rates"));
                }
                (Rig::Centrifuge(_), None, None, None) => {
                    return Err(Error::invalid(name, "needs steps_g, omega_rad_s or rpm"));
                }
                (Rig::Centrifuge(_), None, Some(_), Some(_)) => {
                    return Err(Error::invalid(name, "gives both omega_rad_s and rpm"));
                }
            };
            positions.push(Position {
                label: p.label.clone(),
                toward_centre: p.toward_centre.map(|a| a.0),
                up,
                steps_g,
            });
        }
        let rig_uncertainty = self.rig.uncertainty.as_ref().map(RigUncertaintyDocument::to_rig_uncertainty);
        let plan = Plan {
            name: self.name.clone(),
            description: self.description.clone(),
            rig,
            positions,
            rig_uncertainty,
        };
        plan.validate()?;
        Ok(plan)
    }
}

fn check_rig(plan: &Plan) -> Result<()> {
    let gravity = plan.rig.gravity_m_s2();
    if !(gravity.is_finite() && gravity > 0.0) {
        return Err(Error::invalid("gravity", format!("must be a positive number of m/s², got {gravity}")));
    }
    if let Rig::Centrifuge(c) = &plan.rig
        && !(c.radius_m.is_finite() && c.radius_m > 0.0)
    {
        return Err(Error::invalid(
            "radius",
            format!("must be a positive number of metres, got {}", c.radius_m),
        ));
    }
    Ok(())
}

fn check_rates(name: &str, field: &str, rates: &[f64]) -> Result<()> {
    for &rate in rates {
        if !(rate.is_finite() && rate >= 0.0) {
            return Err(Error::invalid(name, format!("has {field} {rate}; rates are ≥ 0")));
        }
    }
    Ok(())
}

/// Comment lines at the top of written plans: what the fields mean.
const PLAN_FILE_HELP: &str = "\
# accelcal test plan. [rig] kind: \"centrifuge\" or \"gravity_field\"; radius_m: nominal radius R0 (m);
# gravity_m_s2: 1 g; element_positions_m: x, y, z sensing elements from the mount centre (m, sensor frame).
# Each [[positions]]: label; toward_centre: sensor axis pointing at the spin axis (centrifuge only);
# up = \"-Y\" or down = \"+Y\"; steps_g: set points in g at R0, or omega_rad_s = [...] or rpm = [...].
# Optional [rig.uncertainty]: the rig's standard uncertainties (k = 1), each key optional, unstated when left out:
#   radius_m = 0.0002            # R0 (m)
#   element_positions_m = 0.0001 # each component of each element's offset (m)
#   rate_rel = 5e-5              # angular rate, relative, one systematic value for the campaign
#   alignment_deg = 0.05         # mounting, each position on its own, about each of the three axes
#   gravity_rel = 1e-5           # local g, relative
#   temperature_k = 0.5          # the temperature sensor (K), per plateau: the thermal model (--thermal)
# A gravity_field rig takes only alignment_deg and gravity_rel. Without the table the uncertainties are
# type A only: the rig's uncertainties are not stated.

";

/// The plan as TOML text, in the layout shown in the module documentation, after a comment that
/// explains the fields.
pub fn write_plan_toml(plan: &Plan) -> String {
    let document = PlanDocument::from_plan(plan);
    match toml::to_string(&document) {
        Ok(text) => format!("{PLAN_FILE_HELP}{text}"),
        // The document holds only strings, numbers and arrays, which TOML always represents.
        Err(error) => format!("# cannot write this plan as TOML: {error}\n"),
    }
}

/// Reads and validates a plan from TOML text.
pub fn read_plan_toml(text: &str) -> Result<Plan> {
    let document: PlanDocument = toml::from_str(text).map_err(|error| toml_error(text, &error))?;
    document.to_plan()
}

/// A TOML error as an [`Error::Parse`] with line and column (1-based, column in characters).
pub(crate) fn toml_error(text: &str, error: &toml::de::Error) -> Error {
    let message = error.message().to_string();
    match error.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            Error::parse(line, Some(column), message)
        }
        None => Error::Format(message),
    }
}

/// 1-based line and column (in characters) of a byte offset.
pub(crate) fn line_column(text: &str, offset: usize) -> (u64, u64) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() as u64 + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() as u64 + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{PRESET_NAMES, preset};

    #[test]
    fn presets_round_trip() {
        for name in PRESET_NAMES {
            let plan = preset(name).unwrap();
            let text = write_plan_toml(&plan);
            assert!(text.contains("[rig]"), "{text}");
            assert!(text.contains("[[positions]]"), "{text}");
            let back = read_plan_toml(&text).unwrap();
            assert_eq!(back, plan, "{text}");
        }
    }

    #[test]
    fn written_toml_is_readable() {
        let text = write_plan_toml(&preset("centrifuge12").unwrap());
        assert!(text.contains("kind = \"centrifuge\""), "{text}");
        assert!(text.contains("toward_centre = \"+X\""), "{text}");
        assert!(text.contains("up = \"-Y\""), "{text}");
        let tumble = write_plan_toml(&preset("tumble6").unwrap());
        assert!(tumble.contains("kind = \"gravity_field\""), "{tumble}");
        assert!(!tumble.lines().any(|l| l.starts_with("radius_m")), "{tumble}");
        assert!(text.lines().any(|l| l.starts_with("radius_m = 0.5")), "{text}");
    }

    const HEAD: &str = "name = \"t\"\n[rig]\nkind = \"centrifuge\"\nradius_m = 0.5\ngravity_m_s2 = 9.797\n";

    /// Reads `text` and compares the outcome: `Ok(steps of the first position)` or an error fragment.
    fn check(text: &str, expected: std::result::Result<&[f64], &str>) {
        let result = read_plan_toml(text);
        match (result, expected) {
            (Ok(plan), Ok(steps)) => {
                assert_eq!(plan.positions[0].steps_g.len(), steps.len());
                for (a, b) in plan.positions[0].steps_g.iter().zip(steps) {
                    assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "{a} vs {b}");
                }
            }
            (Err(error), Err(fragment)) => {
                let message = error.to_string();
                assert!(message.contains(fragment), "{message:?} lacks {fragment:?}");
            }
            (result, expected) => panic!("{text}\n got {result:?}, expected {expected:?}"),
        }
    }

    #[test]
    fn plan_files() {
        let position = |body: &str| format!("{HEAD}[[positions]]\nlabel = \"a\"\n{body}\n");
        check(&position("toward_centre = \"+X\"\nup = \"-Y\"\nsteps_g = [0.0, 30.0]"), Ok(&[0.0, 30.0]));
        check(&position("toward_centre = \"+X\"\ndown = \"+Y\"\nsteps_g = [5.0]"), Ok(&[5.0]));
        // ω² = set·g/R0: 30 g at 0.5 m with g = 9.797 is ω² = 587.82 (Zhang et al. 2022, Table 1).
        let omega = 587.82f64.sqrt();
        check(
            &position(&format!("toward_centre = \"+X\"\nup = \"-Y\"\nomega_rad_s = [0.0, {omega}]")),
            Ok(&[0.0, 30.0]),
        );
        let rpm = omega * 60.0 / std::f64::consts::TAU;
        check(&position(&format!("toward_centre = \"+X\"\nup = \"-Y\"\nrpm = [{rpm}]")), Ok(&[30.0]));
        // Errors with a place in the file.
        check(&position("toward_centre = \"+W\"\nup = \"-Y\"\nsteps_g = [0.0]"), Err("line 8, column 17"));
        check(&position("toward_centre = \"+X\"\nup = \"-Y\"\nsteps_g = [0.0, \"a\"]"), Err("line 10"));
        check(&position("toward_centre = \"+X\"\nup = \"-Y\"\nsteps = [0.0]"), Err("line 10"));
        check("name = \"t\"\n[rig\n", Err("line 2"));
        // Errors naming the parameter.
        check(&position("toward_centre = \"+X\"\nup = \"+X\"\nsteps_g = [0.0]"), Err("not orthogonal"));
        check(
            &position("toward_centre = \"+X\"\nup = \"-Y\"\ndown = \"+Y\"\nsteps_g = [0.0]"),
            Err("both up and down"),
        );
        check(&position("toward_centre = \"+X\"\nsteps_g = [0.0]"), Err("needs up or down"));
        check(&position("toward_centre = \"+X\"\nup = \"-Y\""), Err("needs steps_g"));
        check(
            &position("toward_centre = \"+X\"\nup = \"-Y\"\nsteps_g = [0.0]\nrpm = [1.0]"),
            Err("more than one"),
        );
        check(&position("toward_centre = \"+X\"\nup = \"-Y\"\nsteps_g = [-1.0]"), Err("set points are ≥ 0"));
        check(&position("up = \"-Y\"\nsteps_g = [0.0]"), Err("toward the centre"));
        check(&position("toward_centre = \"+X\"\nup = \"-Y\"\nrpm = [-3.0]"), Err("rates are ≥ 0"));
        let negative = HEAD.replace("radius_m = 0.5", "radius_m = -0.5");
        check(
            &format!(
                "{negative}[[positions]]\nlabel = \"a\"\ntoward_centre = \"+X\"\nup = \"-Y\"\nrpm = [1.0]\n"
            ),
            Err("invalid radius"),
        );
        check(&format!("positions = []\n{HEAD}"), Err("needs positions"));
        // A gravity-field plan without positions is a free plan.
        let free =
            read_plan_toml("name = \"f\"\n[rig]\nkind = \"gravity_field\"\ngravity_m_s2 = 9.81\n").unwrap();
        assert!(free.is_free());
        assert_eq!(read_plan_toml(&write_plan_toml(&crate::plan::free())).unwrap(), crate::plan::free());
        let tumble = "name = \"g\"\n[rig]\nkind = \"gravity_field\"\ngravity_m_s2 = 9.81\n[[positions]]\nlabel = \"x_p\"\nup = \"+X\"\n";
        check(tumble, Ok(&[0.0]));
        check(&format!("{tumble}rpm = [3.0]\n"), Err("no angular rates"));
    }

    #[test]
    fn rig_uncertainty_round_trips_and_is_checked() {
        let mut plan = preset("centrifuge12").unwrap();
        plan.rig_uncertainty = Some(RigUncertainty {
            radius_m: Some(2e-4),
            element_positions_m: Some(1e-4),
            rate_rel: Some(5e-5),
            alignment_deg: Some(0.05),
            gravity_rel: None,
            temperature_k: None,
        });
        let text = write_plan_toml(&plan);
        assert!(text.contains("[rig.uncertainty]"), "{text}");
        assert!(!text.lines().any(|l| l.starts_with("gravity_rel")), "{text}");
        assert_eq!(read_plan_toml(&text).unwrap(), plan);
        // The help documents every key.
        for key in
            ["radius_m", "element_positions_m", "rate_rel", "alignment_deg", "gravity_rel", "temperature_k"]
        {
            assert!(PLAN_FILE_HELP.contains(&format!("#   {key} = ")), "{key}");
        }
        let base = write_plan_toml(&preset("centrifuge12").unwrap());
        let with = |table: &str| {
            base.replacen("\n[[positions]]", &format!("\n[rig.uncertainty]\n{table}\n[[positions]]"), 1)
        };
        check(&with("radius = 0.001"), Err("unknown field `radius`"));
        check(&with("radius_m = -0.001"), Err("rig.uncertainty.radius_m"));
        check(&with("alignment_deg = 20.0"), Err("linearisation"));
        assert!(read_plan_toml(&with("gravity_rel = 1e-5")).unwrap().rig_uncertainty.is_some());
        let stated = read_plan_toml(&with("temperature_k = 0.5")).unwrap().rig_uncertainty.unwrap();
        assert_eq!(stated.temperature_k, Some(0.5));
        check(&with("temperature_k = -1.0"), Err("rig.uncertainty.temperature_k"));
        let tumble = write_plan_toml(&preset("tumble6").unwrap());
        let tumble_with = |table: &str| {
            tumble.replacen("\n[[positions]]", &format!("\n[rig.uncertainty]\n{table}\n[[positions]]"), 1)
        };
        check(&tumble_with("radius_m = 0.001"), Err("takes only alignment_deg and gravity_rel"));
        let ok = read_plan_toml(&tumble_with("alignment_deg = 0.1\ngravity_rel = 1e-5")).unwrap();
        assert_eq!(ok.rig_uncertainty.unwrap().alignment_deg, Some(0.1));
    }

    #[test]
    fn line_column_counts_characters() {
        assert_eq!(line_column("ab\ncé d", 7), (2, 4));
        assert_eq!(line_column("", 5), (1, 1));
    }
}
