//! imucal's calibration JSON (its `FerrarisCalibrationInfo`, `_format_version` "2.0"), both ways.
//!
//! imucal models the accelerometer as `raw = K_a · R_a · a + b_a`, with `a` in `acc_unit` (m/s²),
//! `K_a` a diagonal scale matrix, `R_a` a misalignment matrix whose rows are unit vectors (each row of
//! `R_a` in imucal's example_cal.json has norm 1 to 1e-15) and `b_a` the bias in raw units. Ours is
//! `U = K · a_g + U0` with `a_g` in g, so `K = K_a · R_a · g` and `U0 = b_a`.
//!
//! Export splits `K / g` row by row: `K_a[i][i]` is the norm of row `i`, and row `i` of `R_a` is that
//! row divided by its norm. The product gives `K` back to rounding. A second-order model has no place
//! in imucal's format and is refused. The file also carries gyroscope fields (`K_g`, `R_g`, `K_ga`,
//! `b_g`) that imucal requires; accelcal calibrates accelerometers only, so it writes the identity
//! model there (`K_g = R_g = I`, `K_ga = 0`, `b_g = 0`) and says so in `comment`.
//!
//! Import gives a linear `ferraris` calibration on the `tumble6` plan, with the gravity the caller
//! states (imucal's files do not record it; its examples use 9.81 m/s²). imucal stores no fit
//! diagnostics, so the imported fit summary holds zero residual, no χ², the condition number of `K`
//! and zero plateaus.

use crate::error::{Error, Result};
use crate::formats::calibration_json::json_error;
use crate::model::{SensorModel, condition_number};
use crate::plan::tumble6;
use crate::solve::{Calibration, FitSummary, Method};
use crate::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// imucal's Ferraris calibration file, member for member, in imucal's order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImucalDocument {
    pub acc_unit: String,
    #[serde(default = "default_gyr_unit")]
    pub gyr_unit: String,
    #[serde(default = "default_raw_unit")]
    pub from_acc_unit: String,
    #[serde(default = "default_raw_unit")]
    pub from_gyr_unit: String,
    #[serde(default)]
    pub comment: Option<String>,
    #[serde(rename = "K_a")]
    pub k_a: Mat3,
    #[serde(rename = "R_a")]
    pub r_a: Mat3,
    pub b_a: Vec3,
    #[serde(rename = "K_g", default = "identity")]
    pub k_g: Mat3,
    #[serde(rename = "R_g", default = "identity")]
    pub r_g: Mat3,
    #[serde(rename = "K_ga", default)]
    pub k_ga: Mat3,
    #[serde(default)]
    pub b_g: Vec3,
    #[serde(default = "default_cal_type")]
    pub cal_type: String,
    #[serde(rename = "_format_version", default = "default_version")]
    pub format_version: String,
}

fn default_gyr_unit() -> String {
    "deg/s".to_string()
}
fn default_raw_unit() -> String {
    "a.u.".to_string()
}
fn identity() -> Mat3 {
    IDENTITY
}
fn default_cal_type() -> String {
    "Ferraris".to_string()
}
fn default_version() -> String {
    "2.0".to_string()
}

/// The gravity (m/s²) an imucal file is read with when the caller states none: imucal's own default,
/// the `grav: float = 9.81` of `FerrarisCalibration.__init__` and `TurntableCalibration.__init__` in
/// imucal's `imucal/ferraris_calibration.py`, which its calibrations divide by (its eq. 22 and 23).
/// The CLI and the page both use this one.
pub const IMUCAL_DEFAULT_GRAVITY_M_S2: f64 = 9.81;

/// How many m/s² one `acc_unit` is, relative to `gravity` for "g".
fn acc_unit_in_m_s2(unit: &str, gravity_m_s2: f64) -> Option<f64> {
    match unit.trim() {
        "m/s^2" | "m/s²" | "m/s2" | "m s-2" => Some(1.0),
        "g" => Some(gravity_m_s2),
        _ => None,
    }
}

/// The calibration of a record (its extras) in imucal's format: refused for a calibration with a
/// thermal model, which imucal's format cannot carry (it has no temperature terms, so the file would
/// apply one model at every temperature); otherwise [`write_imucal_json`]. Front ends holding a
/// record call this one.
pub fn write_imucal_json_of(
    calibration: &Calibration,
    extras: &crate::formats::calibration_json::CalibrationExtras,
) -> Result<String> {
    if let Some(thermal) = &extras.thermal {
        return Err(thermal_refusal(thermal));
    }
    write_imucal_json(calibration)
}

/// Why a thermal calibration is not written as imucal JSON, and what to do instead.
pub fn thermal_refusal(thermal: &crate::solve::thermal::ThermalModel) -> Error {
    let t = |v: f64| crate::session::trimmed(v, 2);
    Error::data(format!(
        "cannot write imucal's calibration JSON: this calibration has a thermal model (T_ref {} °C, calibrated from {} to {} °C) and imucal's \
             calibration JSON has no temperature terms: it would apply one model at every temperature. \
             Use accelcal's calibration JSON or the C header, which carry the thermal model, or calibrate \
             without --thermal to export to imucal",
        t(thermal.reference_c),
        t(thermal.range_c.0),
        t(thermal.range_c.1)
    ))
}

/// The calibration in imucal's format. Fails for a quadratic model, or when a row of `K` is zero.
/// It sees no thermal model: a front end holding a record calls [`write_imucal_json_of`].
pub fn write_imucal_json(calibration: &Calibration) -> Result<String> {
    if calibration.model.second_order.is_some() {
        return Err(Error::invalid(
            "model",
            "imucal's format has no second-order terms; calibrate with the linear model to export it",
        ));
    }
    let gravity = calibration.gravity_m_s2;
    if !(gravity.is_finite() && gravity > 0.0) {
        return Err(Error::invalid("gravity", format!("must be positive, got {gravity}")));
    }
    let mut k_a = [[0.0; 3]; 3];
    let mut r_a = [[0.0; 3]; 3];
    for (i, row) in calibration.model.matrix.iter().enumerate() {
        let per_m_s2 = [row[0] / gravity, row[1] / gravity, row[2] / gravity];
        let norm = (per_m_s2[0] * per_m_s2[0] + per_m_s2[1] * per_m_s2[1] + per_m_s2[2] * per_m_s2[2]).sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(Error::invalid(
                format!("matrix row {}", i + 1),
                "must be finite and not all zero to split into K_a and R_a",
            ));
        }
        k_a[i][i] = norm;
        for j in 0..3 {
            r_a[i][j] = per_m_s2[j] / norm;
        }
    }
    let document = ImucalDocument {
        acc_unit: "m/s^2".to_string(),
        gyr_unit: default_gyr_unit(),
        from_acc_unit: calibration.output_unit.clone(),
        from_gyr_unit: default_raw_unit(),
        comment: Some(format!(
            "Accelerometer calibration exported by accelcal (method {}, g = {} m/s^2). The gyroscope \
             fields are placeholders (identity model): accelcal does not calibrate gyroscopes.",
            calibration.method, gravity
        )),
        k_a,
        r_a,
        b_a: calibration.model.bias,
        k_g: IDENTITY,
        r_g: IDENTITY,
        k_ga: [[0.0; 3]; 3],
        b_g: [0.0; 3],
        cal_type: default_cal_type(),
        format_version: default_version(),
    };
    serde_json::to_string_pretty(&document)
        .map(|mut text| {
            text.push('\n');
            text
        })
        .map_err(|error| Error::Format(error.to_string()))
}

/// Reads imucal's calibration JSON as a `ferraris` calibration on `tumble6` with the given gravity.
pub fn read_imucal_json(text: &str, gravity_m_s2: f64) -> Result<Calibration> {
    crate::limits::check_gravity("gravity", gravity_m_s2)?;
    let document: ImucalDocument = serde_json::from_str(text).map_err(|error| json_error(&error))?;
    if !document.format_version.starts_with("2.") {
        return Err(Error::Format(format!(
            "unsupported imucal _format_version \"{}\"; this build reads 2.x",
            document.format_version
        )));
    }
    let Some(unit_m_s2) = acc_unit_in_m_s2(&document.acc_unit, gravity_m_s2) else {
        return Err(Error::invalid("acc_unit", format!("\"{}\" is not m/s^2 or g", document.acc_unit)));
    };
    // Output per acc_unit, then per g: K = K_a · R_a · (g / unit).
    let per_g = gravity_m_s2 / unit_m_s2;
    let mut matrix = [[0.0; 3]; 3];
    for (i, row) in matrix.iter_mut().enumerate() {
        for (j, value) in row.iter_mut().enumerate() {
            let product: f64 = (0..3).map(|k| document.k_a[i][k] * document.r_a[k][j]).sum();
            *value = product * per_g;
        }
    }
    if !document.b_a.iter().all(|v| v.is_finite()) {
        return Err(Error::invalid("b_a", "contains a value that is not finite"));
    }
    let model = SensorModel::linear(document.b_a, matrix);
    model.inverse_matrix().map_err(|error| match error {
        Error::InvalidParameter { message, .. } => Error::invalid("K_a·R_a", message),
        other => other,
    })?;
    let mut plan = tumble6();
    plan.rig.set_gravity_m_s2(gravity_m_s2);
    let calibration = Calibration {
        method: Method::Ferraris,
        fit: FitSummary {
            residual_rms: 0.0,
            chi2_dof: None,
            condition: condition_number(&model.matrix),
            plateaus: 0,
            ..FitSummary::default()
        },
        model,
        output_unit: document.from_acc_unit.clone(),
        gravity_m_s2,
        uncertainty: None,
        plan,
        source: match &document.comment {
            Some(comment) if !comment.trim().is_empty() => format!("imucal {}: {comment}", document.cal_type),
            _ => format!("imucal {} calibration", document.cal_type),
        },
        warnings: Vec::new(),
    };
    calibration.validate()?;
    Ok(calibration)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A thermal calibration is refused, saying what was found and what to do; without the thermal
    /// model the same calibration is written.
    #[test]
    fn a_thermal_calibration_is_refused() {
        let mut calibration = crate::export::test_support::calibration();
        calibration.model.second_order = None;
        let extras = crate::formats::calibration_json::CalibrationExtras {
            thermal: Some(crate::solve::thermal::example_model()),
            ..Default::default()
        };
        let error = write_imucal_json_of(&calibration, &extras).unwrap_err().to_string();
        assert!(error.contains("thermal model (T_ref 25 °C, calibrated from -20 to 70 °C)"), "{error}");
        assert!(error.contains("no temperature terms") && error.contains("without --thermal"), "{error}");
        assert!(write_imucal_json_of(&calibration, &Default::default()).is_ok());
    }

    const EXAMPLE: &str =
        include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/imucal/example_cal.json"));

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
    }

    #[test]
    fn example_round_trip() {
        let imported = read_imucal_json(EXAMPLE, 9.81).unwrap();
        assert_eq!(imported.method, Method::Ferraris);
        assert_eq!(imported.plan.name, "tumble6");
        assert_eq!(imported.gravity_m_s2, 9.81);
        assert_eq!(imported.output_unit, "a.u.");
        // imucal's example_cal.json: K_a[0][0] = 208.54567263762615, R_a[0][0] = 0.9999125214309234.
        assert!(close(imported.model.matrix[0][0], 208.54567263762615 * 0.9999125214309234 * 9.81));
        // R_a[0][1] is the effect of input y on output x: matrix[0][1] (k_yx).
        assert!(close(imported.model.matrix[0][1], 208.54567263762615 * 0.007122056140390757 * 9.81));
        assert_eq!(imported.model.bias, [-6.018868019671572, -48.287874016760156, -28.96636637224333]);

        let exported = write_imucal_json(&imported).unwrap();
        let original: ImucalDocument = serde_json::from_str(EXAMPLE).unwrap();
        let written: ImucalDocument = serde_json::from_str(&exported).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    close(written.k_a[i][j], original.k_a[i][j])
                        || original.k_a[i][j] == 0.0 && written.k_a[i][j] == 0.0
                );
                assert!(close(written.r_a[i][j], original.r_a[i][j]), "R_a[{i}][{j}]");
            }
        }
        assert_eq!(written.k_g, IDENTITY);
        assert_eq!(written.k_ga, [[0.0; 3]; 3]);
        assert_eq!(written.cal_type, "Ferraris");
        assert_eq!(written.format_version, "2.0");

        let again = read_imucal_json(&exported, 9.81).unwrap();
        for (a, b) in again.model.matrix.iter().flatten().zip(imported.model.matrix.iter().flatten()) {
            assert!(close(*a, *b), "{a} vs {b}");
        }
        assert_eq!(again.model.bias, imported.model.bias);
    }

    #[test]
    fn field_order_and_names_match_imucal() {
        let exported = write_imucal_json(&read_imucal_json(EXAMPLE, 9.81).unwrap()).unwrap();
        let keys: Vec<&str> =
            EXAMPLE.lines().filter_map(|l| l.trim().strip_prefix('"')?.split('"').next()).collect();
        let written: Vec<&str> =
            exported.lines().filter_map(|l| l.trim().strip_prefix('"')?.split('"').next()).collect();
        assert_eq!(written, keys);
    }

    fn check(text: &str, gravity: f64, fragment: &str) {
        let message = read_imucal_json(text, gravity).unwrap_err().to_string();
        assert!(message.contains(fragment), "{message:?} lacks {fragment:?}");
    }

    #[test]
    fn bad_files() {
        check(EXAMPLE, 0.0, "invalid gravity");
        check(&EXAMPLE.replace("\"K_a\"", "\"K_x\""), 9.81, "missing field `K_a`");
        check(&EXAMPLE.replace("\"m/s^2\"", "\"furlong\""), 9.81, "invalid acc_unit");
        check(&EXAMPLE.replace("\"2.0\"", "\"1.0\""), 9.81, "_format_version");
        check(&EXAMPLE.replace("208.54567263762615", "0.0"), 9.81, "K_a·R_a");
        check("{\n \"acc_unit\": 3\n}", 9.81, "line 2");
    }

    #[test]
    fn quadratic_models_are_refused() {
        let mut calibration = read_imucal_json(EXAMPLE, 9.81).unwrap();
        calibration.model.second_order = Some([1e-6; 3]);
        assert!(write_imucal_json(&calibration).unwrap_err().to_string().contains("second-order"));
    }
}
