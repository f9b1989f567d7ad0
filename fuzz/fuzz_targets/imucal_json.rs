//! imucal calibration JSON import on arbitrary text.
//!
//! Byte 0 picks the gravity; the rest is the JSON. Checks: no panic; an accepted calibration is
//! finite; when it exports again, the export reads back to the same model within rounding.
#![no_main]

use accelcal::formats::imucal_json::{read_imucal_json, write_imucal_json};
use accelcal_fuzz::check_calibration;
use libfuzzer_sys::fuzz_target;

const GRAVITIES: [f64; 4] = [9.81, 9.80665, 1.0, 1e-300];

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let gravity = GRAVITIES[usize::from(pick) % GRAVITIES.len()];
    let Ok(calibration) = read_imucal_json(text, gravity) else {
        return;
    };
    check_calibration(&calibration);
    let Ok(written) = write_imucal_json(&calibration) else {
        return;
    };
    let again = match read_imucal_json(&written, gravity) {
        Ok(again) => again,
        Err(e) => panic!("an exported imucal file does not read back: {e}\n{written}"),
    };
    check_calibration(&again);
    for i in 0..3 {
        let scale = calibration.model.bias[i].abs().max(1.0);
        let d = (again.model.bias[i] - calibration.model.bias[i]).abs();
        assert!(d <= 1e-12 * scale, "bias {i} changed in a round trip: {d}");
        let row_scale = calibration.model.matrix[i].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for j in 0..3 {
            let d = (again.model.matrix[i][j] - calibration.model.matrix[i][j]).abs();
            assert!(d <= 1e-9 * row_scale, "matrix {i},{j} changed in a round trip: {d} of {row_scale}");
        }
    }
});
