//! Plan TOML import on arbitrary text.
//!
//! Checks: no panic; an accepted plan is valid and finite, and writing it out and reading it back
//! gives the same plan.
#![no_main]

use accelcal::formats::plan_toml::{read_plan_toml, write_plan_toml};
use accelcal_fuzz::check_plan;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(plan) = read_plan_toml(text) else {
        return;
    };
    check_plan(&plan);
    if let Err(e) = plan.validate() {
        panic!("read_plan_toml accepted a plan that does not validate: {e}");
    }
    let written = write_plan_toml(&plan);
    match read_plan_toml(&written) {
        Ok(again) => assert_eq!(again, plan, "the plan changed in a TOML round trip:\n{written}"),
        Err(e) => panic!("a written plan does not read back: {e}\n{written}"),
    }
});
