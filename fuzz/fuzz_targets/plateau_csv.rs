//! The plateau-table reader on arbitrary bytes, then every solver on what it accepts.
//!
//! Byte 0 picks the plan (centrifuge12 or tumble6), the rest is the table. Checks: no panic; every
//! accepted plateau is finite and names a step of the plan; a table that reads also writes and reads
//! back the same; every solver gives a finite solution or an error.
#![no_main]

use accelcal::formats::plateau_csv::{read_plateau_csv, write_plateau_csv};
use accelcal_fuzz::{check_plateau, plan_from_byte, solve_all};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, table)) = data.split_first() else {
        return;
    };
    let plan = plan_from_byte(pick);
    let Ok(plateaus) = read_plateau_csv(table, &plan) else {
        return;
    };
    for plateau in &plateaus {
        check_plateau(plateau);
        assert!(
            plan.step_index(plateau.position, plateau.set_g).is_some(),
            "plateau off the plan: {plateau:?}"
        );
    }
    let written = write_plateau_csv(&plan, &plateaus);
    match read_plateau_csv(written.as_bytes(), &plan) {
        Ok(again) => assert_eq!(again, plateaus, "the table changed in a round trip:\n{written}"),
        Err(e) => panic!("a written table does not read back: {e}\n{written}"),
    }
    solve_all(&plan, &plateaus, pick);
});
