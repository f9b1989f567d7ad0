//! Permalinks: a calibration packed into a URL fragment, and back.
//!
//! The text is `c1.` followed by the calibration JSON (compact, schema of
//! [`crate::formats::calibration_json`]) compressed with raw DEFLATE and written in unpadded base64url,
//! so it needs no escaping in a URL fragment. The `c1` prefix names this packing; a later packing gets
//! another prefix and this one stays readable.
//!
//! Decoding refuses, each with a message: a missing or unknown prefix, more than
//! [`MAX_PERMALINK_BYTES`] of text, characters outside base64url, data that does not inflate, more than
//! [`MAX_JSON_BYTES`] once inflated, text that is not UTF-8, and anything the calibration JSON reader
//! refuses (wrong format, non-finite numbers, a singular matrix, an invalid plan...). It never panics.
//! Numbers survive bit for bit, since the JSON writes the shortest form that reads back to the same `f64`.

use crate::error::{Error, Result};
use crate::formats::calibration_json::{CalibrationDocument, CalibrationExtras, read_calibration_record};
use crate::solve::Calibration;
use base64::Engine;
use base64::engine::general_purpose::URL_SAFE_NO_PAD;

/// Prefix of the current packing.
pub const PREFIX: &str = "c1.";

/// Longest permalink accepted (16 KiB of fragment text).
pub const MAX_PERMALINK_BYTES: usize = 16 * 1024;

/// Largest calibration JSON a permalink may inflate to (256 KiB).
pub const MAX_JSON_BYTES: usize = 256 * 1024;

/// DEFLATE level used when encoding (the best miniz_oxide has).
const COMPRESSION_LEVEL: u8 = 10;

/// The permalink text for `calibration`, without the leading `#`.
pub fn encode_permalink(calibration: &Calibration) -> String {
    encode_permalink_record(calibration, &CalibrationExtras::default())
}

/// The permalink of a whole version 2 record: the calibration with its uncertainty budget, meta
/// and plateaus, so that a shared link carries what the certificate states.
pub fn encode_permalink_record(calibration: &Calibration, extras: &CalibrationExtras) -> String {
    let document = CalibrationDocument::from_record(calibration, extras);
    // Serializing plain structs of numbers and strings into a String does not fail.
    let json = serde_json::to_string(&document).unwrap_or_default();
    let compressed = miniz_oxide::deflate::compress_to_vec(json.as_bytes(), COMPRESSION_LEVEL);
    let mut out = String::with_capacity(PREFIX.len() + compressed.len() * 4 / 3 + 4);
    out.push_str(PREFIX);
    URL_SAFE_NO_PAD.encode_string(&compressed, &mut out);
    out
}

/// The calibration in a permalink; a leading `#` and surrounding whitespace are allowed.
pub fn decode_permalink(text: &str) -> Result<Calibration> {
    Ok(decode_permalink_record(text)?.0)
}

/// The calibration and what version 2 adds (its budget, meta, plateaus) in a permalink.
pub fn decode_permalink_record(text: &str) -> Result<(Calibration, CalibrationExtras)> {
    let text = text.trim();
    let text = text.strip_prefix('#').unwrap_or(text);
    if text.len() > MAX_PERMALINK_BYTES {
        return Err(Error::Format(format!(
            "the permalink is {} bytes long; at most {MAX_PERMALINK_BYTES} are accepted",
            text.len()
        )));
    }
    let Some(payload) = text.strip_prefix(PREFIX) else {
        let shown: String = text.chars().take(8).collect();
        return Err(Error::Format(if text.is_empty() {
            "the permalink is empty".to_string()
        } else {
            format!("the permalink starts with {shown:?}, not {PREFIX:?}: not an accelcal calibration link")
        }));
    };
    if let Some((index, bad)) =
        payload.char_indices().find(|(_, c)| !(c.is_ascii_alphanumeric() || *c == '-' || *c == '_'))
    {
        return Err(Error::Format(format!(
            "the permalink has {bad:?} at character {}, which is not base64url",
            PREFIX.len() + index + 1
        )));
    }
    let compressed = URL_SAFE_NO_PAD
        .decode(payload)
        .map_err(|error| Error::Format(format!("the permalink is not valid base64url: {error}")))?;
    let json =
        miniz_oxide::inflate::decompress_to_vec_with_limit(&compressed, MAX_JSON_BYTES).map_err(|error| {
            match error.status {
                miniz_oxide::inflate::TINFLStatus::HasMoreOutput => Error::Format(format!(
                    "the permalink inflates to more than {MAX_JSON_BYTES} bytes; it is refused"
                )),
                _ => Error::Format("the permalink is damaged: its data does not inflate".to_string()),
            }
        })?;
    let json = String::from_utf8(json)
        .map_err(|_| Error::Format("the permalink is damaged: its data is not UTF-8 text".to_string()))?;
    read_calibration_record(&json)
        .map_err(|error| Error::Format(format!("the permalink's calibration: {error}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::calibration_json::write_calibration_json;
    use crate::plan::tumble6;
    use crate::solve::{Calibration, FitSummary, Method};
    use crate::{Plan, SensorModel};
    use proptest::prelude::*;

    fn sample() -> Calibration {
        let plan = crate::plan::centrifuge12();
        let mut model = SensorModel::linear(
            [2.44773, 2.50304, 2.48719],
            [[0.02202, -0.00032, -0.00013], [-0.00069, 0.04365, 0.00048], [-0.00127, -0.00059, 0.04367]],
        );
        model.bias[0] = 1.0 / 3.0;
        model.matrix[1][2] = 0.1 + 0.2;
        model.second_order = Some([1e-6, 3.9e-6, 5e-324]);
        let fit = FitSummary {
            residual_rms: 1.25e-5,
            chi2_dof: Some(0.97),
            condition: 3.5,
            plateaus: 48,
            ..FitSummary::default()
        };
        Calibration { fit, ..Calibration::new(Method::Lsq, model, plan, "V", "run <07>.csv #1 ü") }
    }

    fn check_round_trip(calibration: &Calibration) {
        let link = encode_permalink(calibration);
        assert!(link.starts_with(PREFIX));
        assert!(link.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b)), "{link}");
        let back = decode_permalink(&link).unwrap();
        assert_eq!(&back, calibration);
        // Bit for bit, including signs of zero: the JSON text is the same.
        assert_eq!(write_calibration_json(&back), write_calibration_json(calibration));
        assert_eq!(decode_permalink(&format!("#{link}\n")).unwrap(), back);
    }

    #[test]
    fn a_record_with_its_budget_round_trips() {
        let mut plan = crate::plan::centrifuge12();
        plan.rig_uncertainty = Some(crate::plan::RigUncertainty {
            radius_m: Some(2e-4),
            alignment_deg: Some(0.05),
            ..Default::default()
        });
        let (solution, mut extras) = crate::export::test_support::budgeted_fit(&plan, 2);
        extras.meta.insert("serial".to_string(), "SN-7".to_string());
        let link = encode_permalink_record(&solution.calibration, &extras);
        let (back, back_extras) = decode_permalink_record(&link).unwrap();
        // The link carries what the certificate states: the budget, its meta and plateaus.
        assert_eq!(back_extras.meta.get("serial").map(String::as_str), Some("SN-7"));
        assert_eq!(back_extras.plateaus.len(), 48);
        let (budget, back_budget) = (extras.budget.as_ref().unwrap(), back_extras.budget.as_ref().unwrap());
        assert_eq!(back_budget.as_uncertainty(), budget.as_uncertainty());
        assert_eq!(back.model, solution.calibration.model);
    }

    #[test]
    fn round_trips_are_exact() {
        let calibration = sample();
        check_round_trip(&calibration);
        let link = encode_permalink(&calibration);
        assert!(link.len() < 2000, "a centrifuge12 calibration takes {} bytes", link.len());
        let mut tumble = sample();
        tumble.plan = tumble6();
        tumble.method = Method::Ferraris;
        tumble.model.second_order = None;
        tumble.gravity_m_s2 = 9.80665;
        tumble.model.matrix[0][1] = -0.0;
        check_round_trip(&tumble);
    }

    fn check_refused(text: &str, message_part: &str) {
        let message = decode_permalink(text).unwrap_err().to_string();
        assert!(message.contains(message_part), "{text:.40}: {message}");
    }

    #[test]
    fn malformed_links_are_refused_with_a_message() {
        let good = encode_permalink(&sample());
        check_refused("", "empty");
        check_refused("#", "empty");
        check_refused("c2.abc", "not \"c1.\"");
        check_refused("c1.ab$cd", "'$' at character 6");
        check_refused("c1.a", "base64url");
        check_refused("c1.AAAA", "does not inflate");
        check_refused(&good[..good.len() / 2], "permalink");
        check_refused(&format!("c1.{}", "A".repeat(MAX_PERMALINK_BYTES)), "at most 16384");
        // Valid packing of something that is not a calibration.
        let pack = |json: &[u8]| {
            format!("c1.{}", URL_SAFE_NO_PAD.encode(miniz_oxide::deflate::compress_to_vec(json, 6)))
        };
        check_refused(&pack(b"{\"format\": \"other\", \"version\": 1}"), "calibration");
        check_refused(&pack(&[0xff, 0xfe, 0x00]), "UTF-8");
        // A zip bomb: 1 MiB of spaces packs into about a kilobyte.
        check_refused(&pack(&vec![b' '; 1 << 20]), "more than 262144 bytes");
        // A singular matrix passes the packing but not the reader.
        let mut singular = sample();
        singular.model.matrix[1] = singular.model.matrix[0];
        check_refused(&encode_permalink(&singular), "singular");
    }

    #[test]
    fn plan_in_the_link_is_validated() {
        let mut calibration = sample();
        calibration.plan = Plan { positions: Vec::new(), ..calibration.plan };
        assert!(decode_permalink(&encode_permalink(&calibration)).is_err());
    }

    /// Finite values of every kind: tiny, huge, subnormal, negative zero, awkward decimals.
    fn finite() -> impl Strategy<Value = f64> {
        prop_oneof![
            proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO,
            -10.0..10.0f64,
        ]
    }

    proptest! {
        #[test]
        fn random_calibrations_round_trip_bit_for_bit(
            bias in proptest::array::uniform3(finite()),
            off_diagonal in proptest::array::uniform6(-0.01..0.01f64),
            scale in proptest::array::uniform3(0.001..1000.0f64),
            k2 in proptest::option::of(proptest::array::uniform3(finite())),
            rms in 0.0..1.0f64,
        ) {
            let mut calibration = sample();
            calibration.model.bias = bias;
            let [a, b, c, d, e, f] = off_diagonal;
            calibration.model.matrix = [
                [scale[0], a * scale[0], b * scale[0]],
                [c * scale[1], scale[1], d * scale[1]],
                [e * scale[2], f * scale[2], scale[2]],
            ];
            calibration.model.second_order = k2;
            calibration.fit.residual_rms = rms;
            let back = decode_permalink(&encode_permalink(&calibration)).unwrap();
            prop_assert_eq!(write_calibration_json(&back), write_calibration_json(&calibration));
            let bits = |m: &SensorModel| -> Vec<u64> {
                m.bias.iter().chain(m.matrix.as_flattened()).chain(m.second_order.iter().flatten())
                    .map(|v| v.to_bits()).collect()
            };
            prop_assert_eq!(bits(&back.model), bits(&calibration.model));
        }

        #[test]
        fn arbitrary_text_never_panics(text in ".{0,300}") {
            let _ = decode_permalink(&text);
            let _ = decode_permalink(&format!("c1.{text}"));
        }

        #[test]
        fn damaged_links_never_panic(position in 3usize..400, replacement in "[A-Za-z0-9_-]") {
            let good = encode_permalink(&sample());
            let position = position.min(good.len() - 1);
            let mut damaged = good.clone();
            damaged.replace_range(position..position + 1, &replacement);
            let _ = decode_permalink(&damaged);
            let _ = decode_permalink(&good[..position]);
        }
    }
}
