//! Test plans: a rig (centrifuge or gravity field) and the ordered positions with their steps.
//!
//! Plans are data; [`crate::formats::plan_toml`] reads and writes them. The presets here are the
//! paper's twelve-position centrifuge plan, imucal's six-position tumble and `free` (hand-held static
//! orientations in the gravity field, no positions).

use crate::{AXIS_NAMES, Error, Result, Vec3};
use std::fmt;

/// A sensor axis with a sign, such as `+X` or `-Z`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SignedAxis {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// True for the positive direction.
    pub positive: bool,
}

impl SignedAxis {
    pub const fn new(axis: usize, positive: bool) -> SignedAxis {
        SignedAxis { axis, positive }
    }

    /// The unit vector along this axis in the sensor frame.
    pub fn unit(self) -> Vec3 {
        let mut v = [0.0; 3];
        v[self.axis] = self.sign();
        v
    }

    /// +1.0 or −1.0.
    pub fn sign(self) -> f64 {
        if self.positive { 1.0 } else { -1.0 }
    }

    pub fn negated(self) -> SignedAxis {
        SignedAxis { axis: self.axis, positive: !self.positive }
    }

    /// [`SignedAxis::parse`], or an error under `parameter`.
    pub fn from_name(parameter: &str, text: &str) -> Result<SignedAxis> {
        SignedAxis::parse(text)
            .ok_or_else(|| Error::invalid(parameter, format!("{text:?} is not an axis such as +X or -Z")))
    }

    /// Parses `+X`, `-y`, `X` (= `+X`).
    pub fn parse(text: &str) -> Option<SignedAxis> {
        let text = text.trim();
        let (positive, name) = match text.as_bytes().first()? {
            b'+' => (true, &text[1..]),
            b'-' => (false, &text[1..]),
            _ => (true, text),
        };
        let axis = match name.to_ascii_lowercase().as_str() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return None,
        };
        Some(SignedAxis::new(axis, positive))
    }
}

impl fmt::Display for SignedAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sign = if self.positive { '+' } else { '-' };
        write!(f, "{sign}{}", AXIS_NAMES[self.axis].to_ascii_uppercase())
    }
}

/// A precision centrifuge.
#[derive(Debug, Clone, PartialEq)]
pub struct Centrifuge {
    /// Nominal radius R0 (m) at which set points are stated.
    pub radius_m: f64,
    /// Local gravity (m/s²); 1 g of input.
    pub gravity_m_s2: f64,
    /// Position of each sensing element (x, y, z) from the mount centre, in the sensor frame (m).
    pub element_positions_m: [Vec3; 3],
}

#[derive(Debug, Clone, PartialEq)]
pub enum Rig {
    Centrifuge(Centrifuge),
    /// Static positions in the gravity field (tumble test).
    GravityField {
        gravity_m_s2: f64,
    },
}

impl Rig {
    pub fn gravity_m_s2(&self) -> f64 {
        match self {
            Rig::Centrifuge(c) => c.gravity_m_s2,
            Rig::GravityField { gravity_m_s2 } => *gravity_m_s2,
        }
    }

    pub fn set_gravity_m_s2(&mut self, gravity: f64) {
        match self {
            Rig::Centrifuge(c) => c.gravity_m_s2 = gravity,
            Rig::GravityField { gravity_m_s2 } => *gravity_m_s2 = gravity,
        }
    }
}

/// One mounting of the sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Position {
    /// Name used in files: "1".."12" or "x_p"...
    pub label: String,
    /// Sensor axis pointing at the spin axis; `None` on a gravity rig.
    pub toward_centre: Option<SignedAxis>,
    /// Sensor axis pointing up (away from the ground).
    pub up: SignedAxis,
    /// Set points in g at the nominal radius, in the order they are run (0 = at rest).
    pub steps_g: Vec<f64>,
}

/// Standard uncertainties (k = 1) of the rig's quantities, as a plan's `[rig.uncertainty]` states them.
///
/// `None` means not stated. A gravity-field rig takes only `alignment_deg` and `gravity_rel`.
/// [`crate::uncertainty`] propagates them into every fitted parameter.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RigUncertainty {
    /// The nominal radius R0 (m).
    pub radius_m: Option<f64>,
    /// Each component of each element's offset from the mount centre (m).
    pub element_positions_m: Option<f64>,
    /// The angular rate, relative: one systematic value for the whole campaign.
    pub rate_rel: Option<f64>,
    /// Mounting misalignment (degrees), about each of the three axes, each position on its own.
    pub alignment_deg: Option<f64>,
    /// Local gravity, relative.
    pub gravity_rel: Option<f64>,
    /// The temperature sensor's standard uncertainty (K), each plateau's reading on its own: the
    /// thermal model ([`crate::solve::thermal`]) adds `(∂U/∂T·u)²` to each plateau's variance.
    pub temperature_k: Option<f64>,
}

impl RigUncertainty {
    /// The stated keys and values, in the order of the plan file.
    pub fn stated(&self) -> Vec<(&'static str, f64)> {
        [
            ("radius_m", self.radius_m),
            ("element_positions_m", self.element_positions_m),
            ("rate_rel", self.rate_rel),
            ("alignment_deg", self.alignment_deg),
            ("gravity_rel", self.gravity_rel),
        ]
        .into_iter()
        .filter_map(|(key, value)| value.map(|v| (key, v)))
        .collect()
    }

    /// Every stated value is finite and ≥ 0; a gravity-field rig states no centrifuge quantity.
    pub fn validate(&self, rig: &Rig) -> Result<()> {
        for (key, value) in self.stated() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::invalid(
                    format!("rig.uncertainty.{key}"),
                    format!("must be a finite standard uncertainty ≥ 0, got {value}"),
                ));
            }
        }
        if matches!(rig, Rig::GravityField { .. }) {
            for (key, stated) in [
                ("radius_m", self.radius_m.is_some()),
                ("element_positions_m", self.element_positions_m.is_some()),
                ("rate_rel", self.rate_rel.is_some()),
            ] {
                if stated {
                    return Err(Error::invalid(
                        format!("rig.uncertainty.{key}"),
                        "a gravity-field rig takes only alignment_deg and gravity_rel",
                    ));
                }
            }
        }
        if let Some(u) = self.temperature_k
            && !(u.is_finite() && (0.0..=10.0).contains(&u))
        {
            return Err(Error::invalid(
                "rig.uncertainty.temperature_k",
                format!("must be a finite standard uncertainty from 0 to 10 K, got {u}"),
            ));
        }
        if self.alignment_deg.is_some_and(|a| a > 10.0) {
            return Err(Error::invalid(
                "rig.uncertainty.alignment_deg",
                "above 10° the propagation, a linearisation, does not hold",
            ));
        }
        for (key, value) in [("rate_rel", self.rate_rel), ("gravity_rel", self.gravity_rel)] {
            if value.is_some_and(|v| v > 0.1) {
                return Err(Error::invalid(
                    format!("rig.uncertainty.{key}"),
                    "above 0.1 (10%) the propagation, a linearisation, does not hold",
                ));
            }
        }
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub name: String,
    pub description: String,
    pub rig: Rig,
    pub positions: Vec<Position>,
    /// The rig's standard uncertainties, when the plan states them (presets state none).
    pub rig_uncertainty: Option<RigUncertainty>,
}

/// Set points closer than this (g) are the same step.
pub const SET_POINT_TOLERANCE_G: f64 = 1e-6;

impl Plan {
    /// Checks the domain of every value; the solvers assume a validated plan.
    pub fn validate(&self) -> Result<()> {
        crate::limits::check_gravity("gravity", self.rig.gravity_m_s2())?;
        if let Rig::Centrifuge(c) = &self.rig {
            if !(c.radius_m.is_finite() && c.radius_m > 0.0) {
                return Err(Error::invalid(
                    "radius",
                    format!("must be a positive number of metres, got {}", c.radius_m),
                ));
            }
            for (i, p) in c.element_positions_m.iter().enumerate() {
                if !p.iter().all(|v| v.is_finite()) {
                    return Err(Error::invalid(
                        format!("element position {}", AXIS_NAMES[i]),
                        "must be finite",
                    ));
                }
                let offset = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                if offset >= c.radius_m {
                    return Err(Error::invalid(
                        format!("element position {}", AXIS_NAMES[i]),
                        format!(
                            "is {offset} m from the mount centre, not inside the radius {} m",
                            c.radius_m
                        ),
                    ));
                }
            }
        }
        if let Some(u) = &self.rig_uncertainty {
            u.validate(&self.rig)?;
        }
        if self.positions.is_empty() && !self.is_free() {
            return Err(Error::invalid("positions", "a centrifuge plan needs positions"));
        }
        for (index, position) in self.positions.iter().enumerate() {
            let name = format!("position {} ({})", index + 1, position.label);
            if position.label.trim().is_empty() {
                return Err(Error::invalid(name, "has an empty label"));
            }
            if self.positions[..index].iter().any(|p| p.label == position.label) {
                return Err(Error::invalid(name, "repeats the label of an earlier position"));
            }
            match (&self.rig, position.toward_centre) {
                (Rig::Centrifuge(_), None) => {
                    return Err(Error::invalid(name, "needs an axis toward the centre on a centrifuge"));
                }
                (_, Some(toward)) if toward.axis == position.up.axis => {
                    return Err(Error::invalid(
                        name,
                        format!(
                            "is not orthogonal: {toward} toward the centre and {} up share an axis",
                            position.up
                        ),
                    ));
                }
                _ => {}
            }
            if position.steps_g.is_empty() {
                return Err(Error::invalid(name, "has no steps"));
            }
            for &step in &position.steps_g {
                if !(step.is_finite() && step >= 0.0) {
                    return Err(Error::invalid(name, format!("has a step of {step} g; set points are ≥ 0")));
                }
            }
            if matches!(self.rig, Rig::GravityField { .. }) && position.steps_g.iter().any(|&s| s != 0.0) {
                return Err(Error::invalid(name, "a gravity-field plan has only static (0 g) steps"));
            }
        }
        Ok(())
    }

    /// A gravity-field plan without positions: static intervals in arbitrary orientations, calibrated
    /// by the ellipsoid fit ([`crate::solve::free`]).
    pub fn is_free(&self) -> bool {
        self.positions.is_empty() && matches!(self.rig, Rig::GravityField { .. })
    }

    /// Index of the position with this label, or with this 1-based number.
    pub fn position_index(&self, label: &str) -> Option<usize> {
        let label = label.trim();
        if let Some(i) = self.positions.iter().position(|p| p.label == label) {
            return Some(i);
        }
        match label.parse::<usize>() {
            Ok(n) if n >= 1 && n <= self.positions.len() => Some(n - 1),
            _ => None,
        }
    }

    /// Index of the step with this set point in a position.
    pub fn step_index(&self, position: usize, set_g: f64) -> Option<usize> {
        self.positions.get(position)?.steps_g.iter().position(|&s| (s - set_g).abs() <= SET_POINT_TOLERANCE_G)
    }

    /// Total number of steps over all positions.
    pub fn step_count(&self) -> usize {
        self.positions.iter().map(|p| p.steps_g.len()).sum()
    }

    /// Specific force (g, sensor frame) at each sensing element in `position` at set point `set_g`.
    ///
    /// The rate is the nominal one of the set point, `ω² = set·g/R0`; see [`Plan::element_inputs_at_rate`].
    pub fn element_inputs(&self, position: &Position, set_g: f64) -> [Vec3; 3] {
        let omega_squared = match &self.rig {
            Rig::Centrifuge(c) => set_g * c.gravity_m_s2 / c.radius_m,
            Rig::GravityField { .. } => 0.0,
        };
        self.element_inputs_at_rate(position, omega_squared)
    }

    /// Specific force (g, sensor frame) at each sensing element in `position` turning at `ω²`
    /// (rad²/s²).
    ///
    /// On a centrifuge turning at constant ω about a vertical axis, element `i` at offset `p_i` from
    /// the mount centre senses `ω²·(R0·ê_in − p_h)/g + ê_up`, where `p_h = p_i − (p_i·ê_up)·ê_up` is
    /// the horizontal part of its offset (the part along the spin axis does not turn). Its radial
    /// part is `ω²·(R0 − ê_in·p_i)/g`, the paper's Table 1; the rest, `−ω²·p_t/g` across the radius,
    /// is what the paper's closed form never meets. Not modelled: Coriolis (zero for a fixed element),
    /// the angular acceleration while the speed changes (plateaus are at constant speed), arm stretch
    /// and spindle wobble. In the gravity field every element senses `ê_up`.
    pub fn element_inputs_at_rate(&self, position: &Position, omega_squared: f64) -> [Vec3; 3] {
        let up = position.up.unit();
        match (&self.rig, position.toward_centre) {
            (Rig::Centrifuge(c), Some(toward)) => {
                let inward = toward.unit();
                let per_g = omega_squared / c.gravity_m_s2;
                let mut inputs = [[0.0; 3]; 3];
                for (element, input) in inputs.iter_mut().enumerate() {
                    let p = c.element_positions_m[element];
                    let along_up = dot(p, up);
                    for k in 0..3 {
                        let horizontal = p[k] - along_up * up[k];
                        input[k] = per_g * (c.radius_m * inward[k] - horizontal) + up[k];
                    }
                }
                inputs
            }
            _ => [up, up, up],
        }
    }

    /// Specific force (g, sensor frame) at each element for a plateau: at the plateau's measured rate
    /// when the log carried one, else at its set point's nominal rate.
    pub fn plateau_inputs(&self, plateau: &crate::Plateau) -> [Vec3; 3] {
        let Some(position) = self.positions.get(plateau.position) else {
            return [[0.0; 3]; 3];
        };
        match plateau.omega_rad_s {
            Some(omega) if matches!(self.rig, Rig::Centrifuge(_)) => {
                self.element_inputs_at_rate(position, omega * omega)
            }
            _ => self.element_inputs(position, plateau.set_g),
        }
    }

    /// Specific force (g) at the mount centre: what the paper's simplification uses for every element.
    pub fn nominal_input(&self, position: &Position, set_g: f64) -> Vec3 {
        let up = position.up.unit();
        match position.toward_centre {
            Some(toward) if matches!(self.rig, Rig::Centrifuge(_)) => {
                let inward = toward.unit();
                [set_g * inward[0] + up[0], set_g * inward[1] + up[1], set_g * inward[2] + up[2]]
            }
            _ => up,
        }
    }

    /// `ω²` (rad²/s²) for a set point.
    pub fn omega_squared(&self, set_g: f64) -> Option<f64> {
        match &self.rig {
            Rig::Centrifuge(c) => Some(set_g * c.gravity_m_s2 / c.radius_m),
            Rig::GravityField { .. } => None,
        }
    }
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Radius (m) of sensing element `element` when `toward` points at the spin axis.
pub fn element_radius(centrifuge: &Centrifuge, toward: SignedAxis, element: usize) -> f64 {
    let inward = toward.unit();
    let p = centrifuge.element_positions_m[element];
    centrifuge.radius_m - (inward[0] * p[0] + inward[1] * p[1] + inward[2] * p[2])
}

/// Converts an angular rate to a set point in g at the nominal radius.
pub fn set_g_from_omega(centrifuge: &Centrifuge, omega_rad_s: f64) -> f64 {
    omega_rad_s * omega_rad_s * centrifuge.radius_m / centrifuge.gravity_m_s2
}

/// Converts revolutions per minute to a set point in g at the nominal radius.
pub fn set_g_from_rpm(centrifuge: &Centrifuge, rpm: f64) -> f64 {
    set_g_from_omega(centrifuge, rpm * std::f64::consts::TAU / 60.0)
}

/// Names of the presets, in the order shown to users.
pub const PRESET_NAMES: [&str; 3] = ["centrifuge12", "tumble6", "free"];

/// A preset plan by name.
pub fn preset(name: &str) -> Option<Plan> {
    match name {
        "centrifuge12" => Some(centrifuge12()),
        "tumble6" => Some(tumble6()),
        "free" => Some(free()),
        _ => None,
    }
}

/// The paper's twelve-position plan (Zhang et al. 2022, section 2.1 and Table 1).
///
/// R0 = 0.5 m and g = 9.797 m/s² follow from Table 1 (587.82 rad²/s² = 30 g · 9.797 / 0.5). The element
/// offsets reproduce Table 1's radii 0.463/0.537 m (x) and 0.506/0.494 m (y, z).
pub fn centrifuge12() -> Plan {
    const X: usize = 0;
    const Y: usize = 1;
    const Z: usize = 2;
    // (toward centre, down) per position, as in the paper's Fig. 2.
    let layout = [
        ((X, true), (Y, true)),
        ((X, false), (Y, true)),
        ((X, true), (Z, true)),
        ((X, false), (Z, true)),
        ((Y, true), (X, true)),
        ((Y, false), (X, true)),
        ((Y, true), (Z, true)),
        ((Y, false), (Z, true)),
        ((Z, true), (X, true)),
        ((Z, false), (X, true)),
        ((Z, true), (Y, true)),
        ((Z, false), (Y, true)),
    ];
    let positions = layout
        .iter()
        .enumerate()
        .map(|(i, &((toward, toward_positive), (down, down_positive)))| Position {
            label: (i + 1).to_string(),
            toward_centre: Some(SignedAxis::new(toward, toward_positive)),
            up: SignedAxis::new(down, down_positive).negated(),
            steps_g: vec![0.0, 10.0, 20.0, 30.0],
        })
        .collect();
    Plan {
        name: "centrifuge12".to_string(),
        description: "Twelve-position centrifuge plan of Zhang et al. (2022): each axis radial, inward and \
                      outward, with each other axis down; set points 0, 10, 20, 30 g at 0.5 m."
            .to_string(),
        rig: Rig::Centrifuge(Centrifuge {
            radius_m: 0.5,
            gravity_m_s2: 9.797,
            element_positions_m: [[0.037, 0.0, 0.0], [0.0, -0.006, 0.0], [0.0, 0.0, -0.006]],
        }),
        positions,
        rig_uncertainty: None,
    }
}

/// Six static positions, one per axis direction up, labelled as in imucal (`x_p`: +X up).
pub fn tumble6() -> Plan {
    let positions = [
        ("x_p", 0, true),
        ("x_a", 0, false),
        ("y_p", 1, true),
        ("y_a", 1, false),
        ("z_p", 2, true),
        ("z_a", 2, false),
    ]
    .iter()
    .map(|&(label, axis, positive)| Position {
        label: label.to_string(),
        toward_centre: None,
        up: SignedAxis::new(axis, positive),
        steps_g: vec![0.0],
    })
    .collect();
    Plan {
        name: "tumble6".to_string(),
        description: "Six static positions in the gravity field, each axis up and down (Ferraris)."
            .to_string(),
        rig: Rig::GravityField { gravity_m_s2: 9.80665 },
        positions,
        rig_uncertainty: None,
    }
}

/// Static orientations in the gravity field chosen by hand, no positions: the gravity direction of
/// each static interval is unknown and the ellipsoid fit finds bias and metric from `|a| = 1 g`.
pub fn free() -> Plan {
    Plan {
        name: "free".to_string(),
        description: "Static orientations in the gravity field, held by hand in any attitudes (at least \
                      ten, spread over the sphere); fitted by |a| = 1 g (Tedaldi et al. 2014)."
            .to_string(),
        rig: Rig::GravityField { gravity_m_s2: 9.80665 },
        positions: Vec::new(),
        rig_uncertainty: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate() {
        for name in PRESET_NAMES {
            preset(name).unwrap().validate().unwrap();
        }
        assert!(free().is_free() && !tumble6().is_free());
        let mut empty = centrifuge12();
        empty.positions.clear();
        assert!(empty.validate().is_err());
    }

    #[test]
    fn signed_axis_parses_and_prints() {
        for text in ["+X", "-Y", "+Z"] {
            assert_eq!(SignedAxis::parse(text).unwrap().to_string(), text);
        }
        assert_eq!(SignedAxis::parse("y"), Some(SignedAxis::new(1, true)));
        assert_eq!(SignedAxis::parse("w"), None);
        assert_eq!(SignedAxis::parse(""), None);
    }
}
