//! The permalink decoder on arbitrary text, and on arbitrary bytes packed the way links are.
//!
//! Byte 0 chooses: even, the rest is taken as the link text itself; odd, the rest is deflated and
//! base64url-encoded behind the `c1.` prefix first, so the fuzzer reaches the JSON behind the
//! packing. Checks: no panic; an accepted calibration is finite and encodes back to a link that
//! decodes to the same calibration.
#![no_main]

use accelcal::formats::permalink::{PREFIX, decode_permalink, encode_permalink};
use accelcal_fuzz::{check_calibration, pack_link};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let link = if mode % 2 == 0 {
        match std::str::from_utf8(rest) {
            Ok(text) => text.to_string(),
            Err(_) => return,
        }
    } else {
        format!("{PREFIX}{}", pack_link(rest))
    };
    let Ok(calibration) = decode_permalink(&link) else {
        return;
    };
    check_calibration(&calibration);
    let again = encode_permalink(&calibration);
    match decode_permalink(&again) {
        Ok(decoded) => assert_eq!(decoded, calibration, "the calibration changed in a permalink round trip"),
        Err(e) => panic!("an encoded permalink does not decode: {e}"),
    }
});
