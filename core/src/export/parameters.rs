//! The calibration's parameters as rows, in the one order every table uses: the paper's (Zhang et al.
//! 2022, Tables 2 and 3): biases `U0x U0y U0z`, scale factors `k_xx k_yy k_zz`, cross-couplings
//! `k_yx k_zx k_xy k_zy k_xz k_yz` (`k_ij` is the effect of input axis i on output axis j, so the
//! off-diagonal entries of K row by row), then the second-order terms `k2_x k2_y k2_z`. The names are
//! those of the calibration JSON's `parameter_names`.

use super::format::value_and_sigma;
use crate::AXIS_NAMES;
use crate::solve::Calibration;

/// Which part of the model a parameter belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    Bias,
    ScaleFactor,
    CrossCoupling,
    SecondOrder,
}

impl Group {
    /// The group's name as the tables head it.
    pub fn name(self) -> &'static str {
        match self {
            Group::Bias => "bias",
            Group::ScaleFactor => "scale factor",
            Group::CrossCoupling => "cross-coupling",
            Group::SecondOrder => "second order",
        }
    }
}

/// One parameter with its standard uncertainty and unit, and both as text.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterRow {
    pub group: Group,
    /// `U0x`, `k_yx`, `k2_z`...
    pub name: String,
    /// The output axis the parameter acts on (0, 1, 2).
    pub output: usize,
    pub value: f64,
    pub sigma: Option<f64>,
    /// The output unit, per g or per g² for the matrix and the second-order terms.
    pub unit: String,
    /// [`value_and_sigma`]'s text of the value (ASCII minus, `e` exponent).
    pub value_text: String,
    /// [`value_and_sigma`]'s text of the uncertainty, or a dash.
    pub sigma_text: String,
}

/// The cross-couplings in the paper's order, as (output, input) entries of K.
pub const CROSS_COUPLINGS: [(usize, usize); 6] = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)];

/// The name of K's entry (`output`, `input`): `k_` then the input axis, then the output axis.
pub fn matrix_name(output: usize, input: usize) -> String {
    format!("k_{}{}", AXIS_NAMES[input % 3], AXIS_NAMES[output % 3])
}

/// Every parameter name of the full model (with second-order terms) in the paper's order.
pub fn paper_names() -> Vec<String> {
    let mut names: Vec<String> = AXIS_NAMES.iter().map(|a| format!("U0{a}")).collect();
    names.extend((0..3).map(|axis| matrix_name(axis, axis)));
    names.extend(CROSS_COUPLINGS.iter().map(|&(output, input)| matrix_name(output, input)));
    names.extend(AXIS_NAMES.iter().map(|a| format!("k2_{a}")));
    names
}

/// The indexes of `names` (a solver's `parameter_names`) in the paper's order; names it does not
/// know keep their order after the known ones.
pub fn paper_order(names: &[String]) -> Vec<usize> {
    let paper = paper_names();
    let mut order: Vec<usize> = (0..names.len()).collect();
    order.sort_by_key(|&i| paper.iter().position(|p| *p == names[i]).unwrap_or(paper.len()));
    order
}

/// Every parameter of the calibration in the paper's order.
pub fn parameter_rows(calibration: &Calibration) -> Vec<ParameterRow> {
    let model = &calibration.model;
    let u = calibration.uncertainty.as_ref();
    let unit = &calibration.output_unit;
    let mut rows = Vec::with_capacity(15);
    let mut push =
        |group: Group, name: String, output: usize, value: f64, sigma: Option<f64>, unit: String| {
            let (value_text, sigma_text) = value_and_sigma(value, sigma);
            rows.push(ParameterRow { group, name, output, value, sigma, unit, value_text, sigma_text });
        };
    for (axis, name) in AXIS_NAMES.iter().enumerate() {
        push(Group::Bias, format!("U0{name}"), axis, model.bias[axis], u.map(|u| u.bias[axis]), unit.clone());
    }
    let per_g = format!("{unit}/g");
    for axis in 0..3 {
        let sigma = u.map(|u| u.matrix[axis][axis]);
        push(
            Group::ScaleFactor,
            matrix_name(axis, axis),
            axis,
            model.matrix[axis][axis],
            sigma,
            per_g.clone(),
        );
    }
    for (output, input) in CROSS_COUPLINGS {
        let sigma = u.map(|u| u.matrix[output][input]);
        let value = model.matrix[output][input];
        push(Group::CrossCoupling, matrix_name(output, input), output, value, sigma, per_g.clone());
    }
    if let Some(k2) = model.second_order {
        let per_g2 = format!("{unit}/g²");
        for (axis, name) in AXIS_NAMES.iter().enumerate() {
            let sigma = u.and_then(|u| u.second_order).map(|s| s[axis]);
            push(Group::SecondOrder, format!("k2_{name}"), axis, k2[axis], sigma, per_g2.clone());
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::test_support;

    #[test]
    fn solver_order_becomes_the_papers() {
        // lsq lists each output axis's equation in turn.
        let solver: Vec<String> =
            ["U0x", "k_xx", "k_yx", "k_zx", "k2_x", "U0y", "k_xy", "k_yy", "k_zy", "k2_y"]
                .iter()
                .map(|s| s.to_string())
                .collect();
        let ordered: Vec<&str> = paper_order(&solver).iter().map(|&i| solver[i].as_str()).collect();
        assert_eq!(ordered, ["U0x", "U0y", "k_xx", "k_yy", "k_yx", "k_zx", "k_xy", "k_zy", "k2_x", "k2_y"]);
        let calibration = test_support::calibration();
        let rows: Vec<String> = parameter_rows(&calibration).into_iter().map(|r| r.name).collect();
        assert_eq!(rows, paper_names(), "the rows and the names agree");
    }

    #[test]
    fn rows_follow_the_papers_table_2() {
        let calibration = test_support::calibration();
        let rows = parameter_rows(&calibration);
        let names: Vec<&str> = rows.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "U0x", "U0y", "U0z", "k_xx", "k_yy", "k_zz", "k_yx", "k_zx", "k_xy", "k_zy", "k_xz", "k_yz",
                "k2_x", "k2_y", "k2_z"
            ]
        );
        // Table 2 of the paper: k_yx = −0.00032, k_xz = −0.00127 V/g.
        assert_eq!(rows[6].value, -0.00032);
        assert_eq!(rows[10].value, -0.00127);
        assert_eq!(rows[10].output, 2);
        assert_eq!((rows[0].value_text.as_str(), rows[0].sigma_text.as_str()), ("2.447730", "0.000011"));
        assert_eq!(rows[6].unit, "V/g");
        assert_eq!(rows[14].unit, "V/g²");
        let mut linear = calibration.clone();
        linear.model.second_order = None;
        linear.uncertainty = None;
        let rows = parameter_rows(&linear);
        assert_eq!(rows.len(), 12);
        assert!(rows.iter().all(|r| r.sigma.is_none() && r.sigma_text == super::super::format::MISSING));
    }
}
