//! imucal's recorded session and its calibration (`tests/data/imucal`), the references the imucal
//! checks compare against.

use accelcal::SensorModel;

/// The annotated six-position session of imucal's README.
pub const SESSION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/imucal/annotated_session.csv");
/// imucal's Ferraris calibration of that session.
pub const CALIBRATION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/imucal/example_cal.json");
/// The gravity imucal used for this calibration.
pub const GRAVITY: f64 = 9.81;

/// imucal's example_cal.json as accelcal parameters: the bias `b_a` and the output-per-g matrix
/// `K_a·R_a·9.81` (its README), read straight from the file.
pub fn reference_model() -> SensorModel {
    let text = std::fs::read_to_string(CALIBRATION).unwrap_or_else(|e| panic!("{CALIBRATION}: {e}"));
    let json: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{CALIBRATION}: {e}"));
    let get = |name: &str, i: usize, j: usize| {
        json[name][i][j].as_f64().unwrap_or_else(|| panic!("{CALIBRATION}: no number {name}[{i}][{j}]"))
    };
    let matrix = std::array::from_fn(|i| {
        std::array::from_fn(|j| (0..3).map(|k| get("K_a", i, k) * get("R_a", k, j)).sum::<f64>() * GRAVITY)
    });
    let bias =
        [0, 1, 2].map(|i| json["b_a"][i].as_f64().unwrap_or_else(|| panic!("{CALIBRATION}: no b_a[{i}]")));
    SensorModel::linear(bias, matrix)
}
