//! Thin wasm-bindgen wrapper over the accelcal core (filled by the browser work).
