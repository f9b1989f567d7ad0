//! Detect, assign and fit end to end: arbitrary bytes → reader → detector → assignment → solver.
//!
//! Byte 0 picks the plan and the solver, byte 1 the chunk sizes; the rest is a raw log. Checks: no
//! panic, and every stage's `Ok` output is finite: samples, detected plateaus, the envelope, the
//! assigned table and the solution.
#![no_main]

use accelcal::raw::assign::{AssignOptions, assign};
use accelcal::raw::detect::{DetectOptions, Detector};
use accelcal::raw::reader::{RawReader, ReadOptions};
use accelcal_fuzz::{
    check_block, check_plateau, chunk_sizes, chunks, finite, finite_all, plan_from_byte, solve_all,
};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|input: &[u8]| {
    if input.len() < 2 {
        return;
    }
    let plan = plan_from_byte(input[0]);
    let sizes = chunk_sizes(input[1]);
    let data = &input[2..];

    let mut reader = RawReader::new(ReadOptions::default());
    // A short warm-up keeps small inputs on the same code path as long logs.
    let options = DetectOptions { warmup_samples: 256, ..DetectOptions::default() };
    let Ok(mut detector) = Detector::new(options) else {
        panic!("the default detector options are refused");
    };
    for chunk in chunks(data, &sizes) {
        let Ok(block) = reader.push(chunk) else {
            return;
        };
        check_block(&block);
        if detector.push(&block).is_err() {
            return;
        }
    }
    let Ok(block) = reader.finish() else {
        return;
    };
    check_block(&block);
    if detector.push(&block).is_err() {
        return;
    }
    let Ok(detection) = detector.finish() else {
        return;
    };
    finite_all("noise floor", &detection.noise);
    if let Some(rate) = detection.rate_hz {
        finite("rate", rate);
    }
    for p in detection.plateaus.iter().chain(detection.rejected.iter().map(|r| &r.plateau)) {
        finite_all("detected mean", &p.mean);
        finite_all("detected std", &p.std);
        finite_all("detected noise", &p.noise);
        assert!(p.start <= p.end && p.count <= p.end - p.start, "inconsistent span {p:?}");
    }
    for bucket in detection.envelope.buckets() {
        finite_all("envelope min", &bucket.min);
        finite_all("envelope max", &bucket.max);
    }
    let Ok(assignment) = assign(&plan, &detection.plateaus, &AssignOptions::default()) else {
        return;
    };
    let plateaus = assignment.plateaus();
    for plateau in &plateaus {
        check_plateau(plateau);
    }
    let _ = assignment.report();
    solve_all(&plan, &plateaus, input[0]);
});
