//! The accelerometer error model (paper eq. 5-7, IEEE 1293 terms).
//!
//! `U = K·a + U0 + K2 ∘ a²`, where `a` is the specific force in g along the sensor axes, `U` the three
//! output channels in the file's unit, `K` the scale/cross-coupling matrix (row = output axis, column =
//! input axis, so `K[0][1]` is the paper's k_yx), `U0` the biases and `K2` the optional own-axis
//! second-order coefficients.

use crate::{Error, Mat3, Result, Vec3};
use nalgebra::{Matrix3, Vector3};

/// Parameters of one tri-axial accelerometer.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorModel {
    /// `U0`: output at zero input, one per channel.
    pub bias: Vec3,
    /// `K`: output per g, row = output axis, column = input axis.
    pub matrix: Mat3,
    /// `K2`: own-axis second-order coefficient, output per g².
    pub second_order: Option<Vec3>,
}

/// Newton iteration stops when the step is below this (g).
pub const COMPENSATION_TOLERANCE_G: f64 = 1e-13;
const COMPENSATION_MAX_ITERATIONS: usize = 50;

impl SensorModel {
    pub fn linear(bias: Vec3, matrix: Mat3) -> SensorModel {
        SensorModel { bias, matrix, second_order: None }
    }

    /// The largest absolute difference from `other` of the biases and of the matrices.
    pub fn largest_differences(&self, other: &SensorModel) -> (f64, f64) {
        let bias = (0..3).map(|i| (self.bias[i] - other.bias[i]).abs()).fold(0.0, f64::max);
        let matrix = self.matrix.iter().flatten().zip(other.matrix.iter().flatten());
        (bias, matrix.map(|(a, b)| (a - b).abs()).fold(0.0, f64::max))
    }

    /// Output when all three elements sense the same specific force `a` (g).
    pub fn output(&self, a: Vec3) -> Vec3 {
        self.output_per_element(&[a, a, a])
    }

    /// Output when element `i` senses `inputs[i]` (g): each sensing element reads the specific force
    /// at its own location, which differs between elements on a centrifuge.
    pub fn output_per_element(&self, inputs: &[Vec3; 3]) -> Vec3 {
        let mut out = [0.0; 3];
        for (channel, value) in out.iter_mut().enumerate() {
            let a = inputs[channel];
            let row = self.matrix[channel];
            *value = self.bias[channel] + row[0] * a[0] + row[1] * a[1] + row[2] * a[2];
            if let Some(k2) = self.second_order {
                *value += k2[channel] * a[channel] * a[channel];
            }
        }
        out
    }

    /// `K⁻¹`, or an error when `K` is singular or badly conditioned.
    pub fn inverse_matrix(&self) -> Result<Mat3> {
        let k = to_matrix(&self.matrix);
        if !k.iter().all(|v| v.is_finite()) {
            return Err(Error::invalid("matrix", "contains a value that is not finite"));
        }
        let condition = condition_number(&self.matrix);
        if !(condition.is_finite() && condition < 1e12) {
            return Err(Error::invalid("matrix", format!("is singular (condition number {condition:.3e})")));
        }
        match k.try_inverse() {
            // Entries near the top of the float range overflow the determinant: no usable inverse.
            Some(inverse) if inverse.iter().all(|v| v.is_finite()) => Ok(from_matrix(&inverse)),
            Some(_) => Err(Error::invalid("matrix", "has no finite inverse (its entries are too large)")),
            None => Err(Error::invalid("matrix", "is singular")),
        }
    }

    /// Input (g) that produced the output `u`: `a = K⁻¹(U − U0)`, or with `K2` by Newton iteration.
    ///
    /// Fails when `K` is singular, when `u` is not finite, or when the iteration does not converge.
    pub fn compensate(&self, u: Vec3) -> Result<Vec3> {
        let inverse = self.inverse_matrix()?;
        self.compensate_with_inverse(&inverse, u)
    }

    /// As [`SensorModel::compensate`] with `K⁻¹` computed once by the caller (for streams).
    pub fn compensate_with_inverse(&self, inverse: &Mat3, u: Vec3) -> Result<Vec3> {
        if !u.iter().all(|v| v.is_finite()) {
            return Err(Error::data("output sample is not finite"));
        }
        let centred = [u[0] - self.bias[0], u[1] - self.bias[1], u[2] - self.bias[2]];
        let mut a = mat_vec(inverse, centred);
        let Some(k2) = self.second_order else {
            // A non-finite bias, or an output far outside the model's range, overflows here.
            if !a.iter().all(|v| v.is_finite()) {
                return Err(Error::data(format!(
                    "compensation of output ({}, {}, {}) is not a finite acceleration",
                    u[0], u[1], u[2]
                )));
            }
            return Ok(a);
        };
        let k = to_matrix(&self.matrix);
        for _ in 0..COMPENSATION_MAX_ITERATIONS {
            // f(a) = K·a + K2∘a² − (U − U0); J = K + diag(2·K2∘a).
            let predicted = mat_vec(&self.matrix, a);
            let residual = Vector3::new(
                predicted[0] + k2[0] * a[0] * a[0] - centred[0],
                predicted[1] + k2[1] * a[1] * a[1] - centred[1],
                predicted[2] + k2[2] * a[2] * a[2] - centred[2],
            );
            let mut jacobian = k;
            for i in 0..3 {
                jacobian[(i, i)] += 2.0 * k2[i] * a[i];
            }
            let Some(step) = jacobian.lu().solve(&residual) else {
                return Err(Error::data("second-order compensation hit a singular Jacobian"));
            };
            for i in 0..3 {
                a[i] -= step[i];
            }
            if !a.iter().all(|v| v.is_finite()) {
                break;
            }
            if step.amax() <= COMPENSATION_TOLERANCE_G * (1.0 + a.iter().fold(0.0f64, |m, v| m.max(v.abs())))
            {
                return Ok(a);
            }
        }
        Err(Error::data(format!(
            "second-order compensation did not converge for output ({}, {}, {})",
            u[0], u[1], u[2]
        )))
    }
}

/// 2-norm condition number of a 3×3 matrix (ratio of largest to smallest singular value).
pub fn condition_number(m: &Mat3) -> f64 {
    let svd = to_matrix(m).svd(false, false);
    let max = svd.singular_values.max();
    let min = svd.singular_values.min();
    if min > 0.0 { max / min } else { f64::INFINITY }
}

pub fn mat_vec(m: &Mat3, v: Vec3) -> Vec3 {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

pub fn to_matrix(m: &Mat3) -> Matrix3<f64> {
    Matrix3::from_fn(|row, column| m[row][column])
}

pub fn from_matrix(m: &Matrix3<f64>) -> Mat3 {
    let mut out = [[0.0; 3]; 3];
    for (row, out_row) in out.iter_mut().enumerate() {
        for (column, value) in out_row.iter_mut().enumerate() {
            *value = m[(row, column)];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_round_trip(model: &SensorModel, a: Vec3) {
        let u = model.output(a);
        let back = model.compensate(u).unwrap();
        for i in 0..3 {
            assert!((back[i] - a[i]).abs() < 1e-12, "axis {i}: {} vs {}", back[i], a[i]);
        }
    }

    #[test]
    fn linear_and_quadratic_round_trips() {
        let mut model = SensorModel::linear(
            [2.44773, 2.50304, 2.48719],
            [[0.02202, -0.00032, -0.00013], [-0.00069, 0.04365, 0.00048], [-0.00127, -0.00059, 0.04367]],
        );
        check_round_trip(&model, [27.78, -1.0, 0.0]);
        model.second_order = Some([0.0000010, 0.0000039, 0.00000057]);
        check_round_trip(&model, [27.78, -1.0, 0.0]);
        check_round_trip(&model, [-100.0, 100.0, -100.0]);
    }

    #[test]
    fn singular_matrix_is_an_error() {
        let model = SensorModel::linear([0.0; 3], [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(model.compensate([0.0; 3]).is_err());
    }
}
