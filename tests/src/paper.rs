//! The paper's tables (Zhang et al. 2022), read from `data/paper/tables.json`.

use accelcal::{Mat3, SensorModel};
use serde_json::Value;

/// The parsed `tables.json`.
pub fn tables() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/paper/tables.json");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("parsing {path}: {e}"))
}

fn number(value: &Value, path: &[&str]) -> f64 {
    let mut node = value;
    for key in path {
        node = &node[*key];
    }
    node.as_f64().unwrap_or_else(|| panic!("tables.json has no number at {}", path.join(".")))
}

/// A parameter table (`table2_centrifuge_parameters` or `table3_gravity_parameters`) as a model.
///
/// The paper's `k_ij` is the effect of input axis `i` on output axis `j`, so it goes in
/// `matrix[j][i]` (row = output axis).
pub fn model_from_table(tables: &Value, key: &str) -> SensorModel {
    let table = &tables[key];
    let axes = ["x", "y", "z"];
    let mut matrix: Mat3 = [[0.0; 3]; 3];
    for (output, out_name) in axes.iter().enumerate() {
        for (input, in_name) in axes.iter().enumerate() {
            let name = format!("{in_name}{out_name}");
            matrix[output][input] = if input == output {
                number(table, &["scale_v_per_g", &name])
            } else {
                number(table, &["cross_v_per_g", &name])
            };
        }
    }
    let bias =
        [number(table, &["bias_v", "x"]), number(table, &["bias_v", "y"]), number(table, &["bias_v", "z"])];
    SensorModel::linear(bias, matrix)
}

/// The second-order coefficients (V/g²).
pub fn second_order(tables: &Value) -> [f64; 3] {
    let node = &tables["second_order_v_per_g2"];
    [number(node, &["x"]), number(node, &["y"]), number(node, &["z"])]
}

/// Rows of a table as arrays of values.
pub fn rows<'a>(tables: &'a Value, key: &str) -> &'a Vec<Value> {
    tables[key]["rows"].as_array().unwrap_or_else(|| panic!("tables.json has no rows in {key}"))
}

/// Largest absolute difference of the biases and of the matrices of two models.
pub fn model_difference(a: &SensorModel, b: &SensorModel) -> (f64, f64) {
    a.largest_differences(b)
}
