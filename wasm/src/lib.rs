//! accelcal-wasm: the accelcal core for the browser, through wasm-bindgen.
//!
//! A thin layer. Values cross as camelCase objects ([`boundary`]) converted with serde-wasm-bindgen
//! (maps become plain objects), bulk series as `Float64Array`, bytes as `Uint8Array`. Every failure is
//! a JavaScript `Error` whose message is the core's, made by the one helper [`js_error`]. Inputs from
//! JavaScript are checked before they reach the core, and the core itself never panics, so no input can
//! abort the module; the panic hook is there to make a bug readable in the console, not to catch input.
//!
//! The TypeScript shapes of the objects are written out in [`TYPESCRIPT`] and attached to each function
//! with `unchecked_param_type` / `unchecked_return_type`, so the generated `.d.ts` has no `any`.

pub mod api;
pub mod boundary;
pub mod certificate;
pub mod compensate;
pub mod exports;
pub mod formats;
pub mod history;
pub mod noise;
pub mod plots;
pub mod ranges;
pub mod record;
pub mod session;
pub mod simulation;

use serde::Serialize;
use serde::de::DeserializeOwned;
use std::fmt::Display;
use wasm_bindgen::prelude::*;

/// Installs the panic hook when the module starts.
#[wasm_bindgen(start)]
pub fn start() {
    console_error_panic_hook::set_once();
}

/// The one way errors leave this crate: a JS `Error` carrying the message.
pub fn js_error(error: impl Display) -> JsError {
    JsError::new(&error.to_string())
}

/// A JavaScript number that stands for a count, a sample number, a byte offset or a seed: a whole
/// number from 0 to 9e15 (exact as a double); `parameter` names it in the error.
pub fn whole_number(parameter: &str, value: f64) -> accelcal::Result<u64> {
    match value.is_finite() && value >= 0.0 && value.fract() == 0.0 && value <= 9.0e15 {
        true => Ok(value as u64),
        false => Err(accelcal::Error::invalid(parameter, format!("{value} is not a whole number ≥ 0"))),
    }
}

/// Serializes a boundary value for JavaScript; maps become objects, `None` becomes `null`.
pub fn to_js<T: Serialize + ?Sized>(value: &T) -> Result<JsValue, JsError> {
    value.serialize(&serde_wasm_bindgen::Serializer::json_compatible()).map_err(js_error)
}

/// Reads a boundary value from JavaScript; `what` names it in the error. A member the struct does not
/// know is refused, as `deny_unknown_fields` says ([`refuse_unknown_members`]).
pub fn from_js<T: DeserializeOwned>(what: &str, value: JsValue) -> Result<T, JsError> {
    let parsed =
        serde_wasm_bindgen::from_value(value.clone()).map_err(|e| js_error(format!("{what}: {e}")))?;
    refuse_unknown_members::<T>(what, value)?;
    Ok(parsed)
}

/// serde-wasm-bindgen reads a struct by asking the object for each member the struct names, so an
/// unknown member (a typo such as `setg`) is never seen and `deny_unknown_fields` never fires. The
/// same value read through serde_json sees every member; only its unknown-member error counts here,
/// since the value was read already (and serde_json would take a NaN for null).
fn refuse_unknown_members<T: DeserializeOwned>(what: &str, value: JsValue) -> Result<(), JsError> {
    let Ok(json) = serde_wasm_bindgen::from_value::<serde_json::Value>(value) else { return Ok(()) };
    match serde_json::from_value::<T>(json) {
        Err(error) if error.to_string().starts_with("unknown field") => {
            Err(js_error(format!("{what}: {error}")))
        }
        _ => Ok(()),
    }
}

/// The TypeScript shapes of the boundary objects, written out by hand; `wasm/tests/typescript.rs`
/// checks them against the boundary structs.
pub const TYPESCRIPT: &str = include_str!("../ts/boundary.d.ts");

#[wasm_bindgen(typescript_custom_section)]
const TYPESCRIPT_SECTION: &'static str = TYPESCRIPT;
