//! The wasm API in a real browser (headless Chromium through chromedriver).
#![cfg(target_arch = "wasm32")]

use accelcal_wasm::api;
use wasm_bindgen::JsValue;
use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

#[wasm_bindgen_test]
fn presets_round_trip() {
    for name in api::plan_preset_names() {
        let plan = api::plan_preset(&name).unwrap_or_else(|_| panic!("preset {name}"));
        let back = api::validate_plan(plan).unwrap_or_else(|_| panic!("validate {name}"));
        let name_back = js_sys::Reflect::get(&back, &JsValue::from_str("name")).unwrap();
        assert_eq!(name_back.as_string().as_deref(), Some(name.as_str()));
    }
}
