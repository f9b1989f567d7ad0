//! The certificate for the page, from version 2 calibration JSON text (the record
//! [`crate::record::calibrate_record`] made); its figures come from the core's figure list.

use crate::{from_js, js_error};
use accelcal::export::certificate::{Sha256Stream, certificate, sha256_hex};
use accelcal::record::CalibrationRecord;
use std::collections::BTreeMap;
use wasm_bindgen::prelude::*;

/// The certificate (HTML) of a version 2 calibration JSON; `meta` adds to (and replaces) its meta,
/// and `source_sha256` names the source when the record does not (the page hashes the file when
/// the certificate is asked for).
#[wasm_bindgen(js_name = certificateHtml)]
pub fn certificate_html(
    calibration_json: &str,
    #[wasm_bindgen(unchecked_param_type = "Record<string, string>")] meta: JsValue,
    source_sha256: Option<String>,
) -> Result<String, JsError> {
    let meta: BTreeMap<String, String> = from_js("meta", meta)?;
    let mut record = CalibrationRecord::from_json(calibration_json).map_err(js_error)?.with_meta(&meta);
    if record.extras.source_sha256.is_none() {
        record.extras.source_sha256 = source_sha256;
    }
    certificate(&record.calibration, &record.extras).map_err(js_error)
}

/// SHA-256 (hex) of some bytes.
#[wasm_bindgen(js_name = sha256Hex)]
pub fn sha256_of(bytes: &[u8]) -> String {
    sha256_hex(bytes)
}

/// SHA-256 over a file read in slices (the worker feeds it `File.slice`s).
#[wasm_bindgen]
#[derive(Debug, Default)]
pub struct Sha256Hasher {
    inner: Option<Sha256Stream>,
}

#[wasm_bindgen]
impl Sha256Hasher {
    #[wasm_bindgen(constructor)]
    pub fn new() -> Sha256Hasher {
        Sha256Hasher { inner: Some(Sha256Stream::new()) }
    }

    pub fn update(&mut self, bytes: &[u8]) {
        if let Some(stream) = self.inner.as_mut() {
            stream.update(bytes);
        }
    }

    /// The hex digest; the hasher is spent afterwards (a second call throws).
    pub fn finish(&mut self) -> Result<String, JsError> {
        self.inner
            .take()
            .map(Sha256Stream::finish)
            .ok_or_else(|| js_error("this hasher has already finished"))
    }
}
