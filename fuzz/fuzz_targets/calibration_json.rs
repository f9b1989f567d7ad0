//! Calibration JSON import on arbitrary text.
//!
//! Checks: no panic; an accepted calibration is finite, its plan valid, and it survives a write and
//! read bit for bit.
#![no_main]

use accelcal::formats::calibration_json::{read_calibration_json, write_calibration_json};
use accelcal_fuzz::{check_calibration, check_model};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(calibration) = read_calibration_json(text) else {
        return;
    };
    check_calibration(&calibration);
    if let Err(e) = calibration.plan.validate() {
        panic!("read_calibration_json accepted a plan that does not validate: {e}");
    }
    let written = write_calibration_json(&calibration);
    match read_calibration_json(&written) {
        Ok(again) => assert_eq!(again, calibration, "the calibration changed in a round trip:\n{written}"),
        Err(e) => panic!("a written calibration does not read back: {e}\n{written}"),
    }
    // Whatever is accepted can be used: compensation gives a finite value or a clear refusal.
    if let Ok(a) = calibration.model.compensate(calibration.model.bias) {
        accelcal_fuzz::finite_all("compensated bias", &a);
    }
    check_model(&calibration.model);
});
