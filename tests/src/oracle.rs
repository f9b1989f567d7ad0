//! An independent rigid-body model of the rig, written for the tests only.
//!
//! Nothing here calls the core's physics. The model follows one element through a chain of
//! homogeneous 4×4 transforms, from the world to the element:
//!
//! 1. spin axis: the world frame has z up; the arm turns about world z by the angle θ (rate ω,
//!    angular acceleration α);
//! 2. arm: a translation by the true radius along the arm's x axis, which points away from the spin
//!    axis, to the mount centre;
//! 3. fixture: the position's rotation, from the sensor axis that points at the spin axis and the one
//!    that points up (or any attitude), then a small mounting misalignment about the sensor axes;
//! 4. element: a translation by the element's offset from the mount centre, in the sensor frame.
//!
//! The element's world acceleration is the second time derivative of its world position. Only the
//! first transform depends on time, so `r'' = (ω²·T''(θ) + α·T'(θ))·(rest of the chain)·o`, with the
//! derivatives of the rotation about z written out. The specific force, what an accelerometer
//! senses, is that acceleration minus gravity (`−g·ẑ` in the world), turned into the sensor frame
//! and divided by the plan's g.
//!
//! A rig carries its own errors (radius, rate scale, local gravity, element offsets), and each
//! position its own misalignment, so a Monte Carlo study can draw rigs from tolerances.
//! [`Sensor`] is the tests' own error model, `U_i = Σ_j K_ij·f_ij + U0_i + K2_i·f_ii²`, where `f_i` is
//! the specific force at element `i`.

use accelcal::{Plan, SensorModel};

pub type Vec3 = [f64; 3];
pub type Mat3 = [[f64; 3]; 3];
pub type Mat4 = [[f64; 4]; 4];

/// A sensor axis with a sign (the oracle's own type).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Axis {
    /// 0 = x, 1 = y, 2 = z.
    pub index: usize,
    pub positive: bool,
}

impl Axis {
    pub const fn new(index: usize, positive: bool) -> Axis {
        Axis { index, positive }
    }

    /// The unit vector of this axis in the sensor frame.
    pub fn vector(self) -> Vec3 {
        let mut v = [0.0; 3];
        v[self.index] = if self.positive { 1.0 } else { -1.0 };
        v
    }
}

/// How the sensor sits in the fixture.
#[derive(Debug, Clone, PartialEq)]
pub enum Mount {
    /// On the arm: this sensor axis points at the spin axis, that one up.
    Arm { toward_centre: Axis, up: Axis },
    /// Any attitude: the rotation from the sensor frame to the fixture frame (its columns are the
    /// sensor axes in fixture coordinates; the fixture's z is up and its x points away from the spin
    /// axis). For hand-held data in the gravity field.
    Attitude(Mat3),
}

/// One mounting of the sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Position {
    pub mount: Mount,
    /// Small rotations (rad) about the sensor's x, y and z axes, applied after the nominal mounting.
    pub misalignment_rad: Vec3,
}

impl Position {
    /// A nominal mounting on the arm.
    pub fn arm(toward_centre: Axis, up: Axis) -> Position {
        Position { mount: Mount::Arm { toward_centre, up }, misalignment_rad: [0.0; 3] }
    }

    /// A mounting in any attitude.
    pub fn attitude(rotation: Mat3) -> Position {
        Position { mount: Mount::Attitude(rotation), misalignment_rad: [0.0; 3] }
    }

    /// Fixture ← sensor rotation, misalignment included.
    pub fn rotation(&self) -> Mat3 {
        let nominal = match &self.mount {
            Mount::Arm { toward_centre, up } => {
                // Rows are the fixture's axes in sensor coordinates: x away from the spin axis, z up,
                // y = z × x, which makes the matrix a proper rotation.
                let t = toward_centre.vector();
                let u = up.vector();
                let x = [-t[0], -t[1], -t[2]];
                [x, cross(u, x), u]
            }
            Mount::Attitude(r) => *r,
        };
        let [a, b, c] = self.misalignment_rad;
        mul3(nominal, mul3(rot_x(a), mul3(rot_y(b), rot_z(c))))
    }
}

/// Differences between the true rig and its nominal description.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RigErrors {
    /// True radius − nominal radius (m).
    pub radius_m: f64,
    /// True rate = set rate · (1 + this).
    pub rate_scale: f64,
    /// True local gravity − the plan's g (m/s²).
    pub gravity_m_s2: f64,
    /// True element offsets − nominal offsets (m, sensor frame).
    pub element_offsets_m: [Vec3; 3],
}

/// A centrifuge, or a gravity-field stand when every rate is zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    /// Nominal radius R0 (m): set points are stated there.
    pub radius_m: f64,
    /// The plan's g (m/s²): the unit of set points and of specific force.
    pub gravity_m_s2: f64,
    /// Nominal offsets of the x, y and z elements from the mount centre (m, sensor frame).
    pub elements_m: [Vec3; 3],
    pub errors: RigErrors,
}

/// The arm's motion at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Arm angle (rad).
    pub theta: f64,
    /// Rate (rad/s).
    pub omega: f64,
    /// Angular acceleration (rad/s²).
    pub alpha: f64,
}

impl Motion {
    pub fn steady(omega: f64) -> Motion {
        Motion { theta: 0.0, omega, alpha: 0.0 }
    }
}

impl Rig {
    /// The nominal rate (rad/s) of a set point: `set·g` at the nominal radius.
    pub fn set_omega(&self, set_g: f64) -> f64 {
        (set_g * self.gravity_m_s2 / self.radius_m).sqrt()
    }

    /// The rate the rig really turns at for a set point.
    pub fn true_omega(&self, set_g: f64) -> f64 {
        self.set_omega(set_g) * (1.0 + self.errors.rate_scale)
    }

    /// The chain after the turn about z: arm ← element, the same at every instant.
    fn chain(&self, position: &Position, element: usize) -> Mat4 {
        let arm = translation([self.radius_m + self.errors.radius_m, 0.0, 0.0]);
        let fixture = homogeneous(position.rotation());
        let offset = add(self.elements_m[element], self.errors.element_offsets_m[element]);
        mul4(arm, mul4(fixture, translation(offset)))
    }

    /// The element's world position (m) at arm angle `theta`.
    pub fn element_world_position(&self, position: &Position, element: usize, theta: f64) -> Vec3 {
        let r = apply4(mul4(spin(theta), self.chain(position, element)), [0.0, 0.0, 0.0, 1.0]);
        [r[0], r[1], r[2]]
    }

    /// The element's world acceleration (m/s²) from the derivatives of the transform chain.
    pub fn element_world_acceleration(&self, position: &Position, element: usize, motion: Motion) -> Vec3 {
        let rest = self.chain(position, element);
        let first = spin_first_derivative(motion.theta);
        let second = spin_second_derivative(motion.theta);
        let mut derivative = [[0.0; 4]; 4];
        for (i, row) in derivative.iter_mut().enumerate() {
            for (j, value) in row.iter_mut().enumerate() {
                *value = motion.omega * motion.omega * second[i][j] + motion.alpha * first[i][j];
            }
        }
        let a = apply4(mul4(derivative, rest), [0.0, 0.0, 0.0, 1.0]);
        [a[0], a[1], a[2]]
    }

    /// World ← sensor rotation at arm angle `theta`.
    pub fn sensor_rotation(&self, position: &Position, theta: f64) -> Mat3 {
        let turn = spin(theta);
        let turn3 = [
            [turn[0][0], turn[0][1], turn[0][2]],
            [turn[1][0], turn[1][1], turn[1][2]],
            [turn[2][0], turn[2][1], turn[2][2]],
        ];
        mul3(turn3, position.rotation())
    }

    /// Specific force (in the plan's g, sensor frame) at `element` in `position` under `motion`.
    pub fn specific_force(&self, position: &Position, element: usize, motion: Motion) -> Vec3 {
        let a = self.element_world_acceleration(position, element, motion);
        let gravity = self.gravity_m_s2 + self.errors.gravity_m_s2;
        // Acceleration minus gravity, gravity being −g·ẑ.
        let world = [a[0], a[1], a[2] + gravity];
        let r = self.sensor_rotation(position, motion.theta);
        let mut f = [0.0; 3];
        for (k, value) in f.iter_mut().enumerate() {
            // Rᵀ·world: component along sensor axis k.
            *value = (r[0][k] * world[0] + r[1][k] * world[1] + r[2][k] * world[2]) / self.gravity_m_s2;
        }
        f
    }

    /// Specific force at all three elements under `motion`.
    pub fn forces(&self, position: &Position, motion: Motion) -> [Vec3; 3] {
        [0, 1, 2].map(|element| self.specific_force(position, element, motion))
    }

    /// Specific force at all three elements at a steady set point (at the rig's true rate).
    pub fn plateau_forces(&self, position: &Position, set_g: f64) -> [Vec3; 3] {
        self.forces(position, Motion::steady(self.true_omega(set_g)))
    }
}

/// A position and its set points, in the order they are run.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub position: Position,
    pub steps_g: Vec<f64>,
}

/// The oracle's reading of an accelcal plan: its geometry as data, with no core physics. A gravity
/// plan becomes a rig whose rates are all zero (its radius is irrelevant then).
pub fn from_plan(plan: &Plan) -> (Rig, Vec<Step>) {
    let (radius_m, elements_m) = match &plan.rig {
        accelcal::plan::Rig::Centrifuge(c) => (c.radius_m, c.element_positions_m),
        accelcal::plan::Rig::GravityField { .. } => (1.0, [[0.0; 3]; 3]),
    };
    let rig =
        Rig { radius_m, gravity_m_s2: plan.rig.gravity_m_s2(), elements_m, errors: RigErrors::default() };
    let steps = plan
        .positions
        .iter()
        .map(|p| {
            let up = Axis::new(p.up.axis, p.up.positive);
            // A static position only fixes the up axis; any horizontal axis will do for the other.
            let toward = p
                .toward_centre
                .map(|t| Axis::new(t.axis, t.positive))
                .unwrap_or(Axis::new((up.index + 1) % 3, true));
            Step { position: Position::arm(toward, up), steps_g: p.steps_g.clone() }
        })
        .collect();
    (rig, steps)
}

/// The tests' own sensor error model.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// U0 (output unit).
    pub bias: Vec3,
    /// K, row = output channel, column = input axis (output per g).
    pub k: Mat3,
    /// Own-axis second-order coefficients (output per g²); zero for a linear sensor.
    pub k2: Vec3,
}

impl Sensor {
    /// Outputs when element `i` senses `forces[i]` (g).
    pub fn output(&self, forces: &[Vec3; 3]) -> Vec3 {
        let mut u = [0.0; 3];
        for (i, value) in u.iter_mut().enumerate() {
            let f = forces[i];
            *value = self.bias[i]
                + self.k[i][0] * f[0]
                + self.k[i][1] * f[1]
                + self.k[i][2] * f[2]
                + self.k2[i] * f[i] * f[i];
        }
        u
    }

    /// From an accelcal model (its parameters only).
    pub fn from_model(model: &SensorModel) -> Sensor {
        Sensor { bias: model.bias, k: model.matrix, k2: model.second_order.unwrap_or([0.0; 3]) }
    }

    /// As an accelcal model; `second_order` says whether to carry K2.
    pub fn to_model(&self, second_order: bool) -> SensorModel {
        SensorModel {
            bias: self.bias,
            matrix: self.k,
            second_order: if second_order { Some(self.k2) } else { None },
        }
    }
}

/// Rotation about sensor x by `a` (rad).
pub fn rot_x(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

pub fn rot_y(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

pub fn rot_z(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// Rotation by `angle` (rad) about the unit vector `axis` (Rodrigues).
pub fn axis_angle(axis: Vec3, angle: f64) -> Mat3 {
    let n = norm(axis);
    if n == 0.0 {
        return identity3();
    }
    let [x, y, z] = [axis[0] / n, axis[1] / n, axis[2] / n];
    let (s, c) = angle.sin_cos();
    let v = 1.0 - c;
    [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
    ]
}

/// Axis (unit) and angle (rad) of a rotation matrix.
pub fn to_axis_angle(r: Mat3) -> (Vec3, f64) {
    let cos = ((r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0).clamp(-1.0, 1.0);
    let angle = cos.acos();
    let axis = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]];
    let n = norm(axis);
    if n > 1e-9 {
        return ([axis[0] / n, axis[1] / n, axis[2] / n], angle);
    }
    if angle < 1e-6 {
        return ([1.0, 0.0, 0.0], 0.0);
    }
    // Half a turn: the axis is the column of largest diagonal of (R + I)/2.
    let b = [
        [(r[0][0] + 1.0) / 2.0, r[0][1] / 2.0, r[0][2] / 2.0],
        [r[1][0] / 2.0, (r[1][1] + 1.0) / 2.0, r[1][2] / 2.0],
        [r[2][0] / 2.0, r[2][1] / 2.0, (r[2][2] + 1.0) / 2.0],
    ];
    let k = (0..3).max_by(|&i, &j| b[i][i].total_cmp(&b[j][j])).unwrap_or(0);
    let column = [b[0][k], b[1][k], b[2][k]];
    let n = norm(column);
    ([column[0] / n, column[1] / n, column[2] / n], angle)
}

pub fn identity3() -> Mat3 {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

pub fn mul3(a: Mat3, b: Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

pub fn transpose3(a: Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = a[j][i];
        }
    }
    m
}

pub fn apply3(a: Mat3, v: Vec3) -> Vec3 {
    [0, 1, 2].map(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2])
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

pub fn norm(a: Vec3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn translation(v: Vec3) -> Mat4 {
    [[1.0, 0.0, 0.0, v[0]], [0.0, 1.0, 0.0, v[1]], [0.0, 0.0, 1.0, v[2]], [0.0, 0.0, 0.0, 1.0]]
}

fn homogeneous(r: Mat3) -> Mat4 {
    [
        [r[0][0], r[0][1], r[0][2], 0.0],
        [r[1][0], r[1][1], r[1][2], 0.0],
        [r[2][0], r[2][1], r[2][2], 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

/// The turn of the arm about world z.
fn spin(theta: f64) -> Mat4 {
    let (s, c) = theta.sin_cos();
    [[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
}

/// d/dθ of [`spin`]: the translation row and the z axis do not move.
fn spin_first_derivative(theta: f64) -> Mat4 {
    let (s, c) = theta.sin_cos();
    [[-s, -c, 0.0, 0.0], [c, -s, 0.0, 0.0], [0.0; 4], [0.0; 4]]
}

/// d²/dθ² of [`spin`].
fn spin_second_derivative(theta: f64) -> Mat4 {
    let (s, c) = theta.sin_cos();
    [[-c, s, 0.0, 0.0], [-s, -c, 0.0, 0.0], [0.0; 4], [0.0; 4]]
}

fn mul4(a: Mat4, b: Mat4) -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            m[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn apply4(a: Mat4, v: [f64; 4]) -> [f64; 4] {
    [0, 1, 2, 3].map(|i| (0..4).map(|k| a[i][k] * v[k]).sum())
}
