//! The core session end to end: arbitrary bytes → reader → detector → assignment → plan checks →
//! solver, the path every front end takes.
//!
//! Byte 0 picks the plan and the solver, byte 1 the chunk sizes; the rest is a raw log. Checks: no
//! panic, and every stage's `Ok` output is finite: detected plateaus, the envelope, the assigned
//! table, the findings and the solution; a refused log gives no solution.
#![no_main]

use accelcal::raw::detect::DetectOptions;
use accelcal::session::{Session, SessionOptions, calibrate};
use accelcal_fuzz::{
    check_plateau, check_solution, chunk_sizes, chunks, finite, finite_all, plan_from_byte, solve_options,
};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|input: &[u8]| {
    if input.len() < 2 {
        return;
    }
    let plan = plan_from_byte(input[0]);
    let sizes = chunk_sizes(input[1]);
    let data = &input[2..];
    // A short warm-up keeps small inputs on the same code path as long logs.
    let detect = DetectOptions { warmup_samples: 256, ..DetectOptions::default() };
    let Ok(mut session) = Session::new(plan, SessionOptions { detect, ..SessionOptions::default() }) else {
        panic!("the default session options are refused");
    };
    for chunk in chunks(data, &sizes) {
        if session.push(chunk).is_err() {
            return;
        }
    }
    let Ok(result) = session.finish() else {
        return;
    };
    if let Some(detection) = &result.detection {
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
    }
    for plateau in &result.plateaus {
        check_plateau(plateau);
    }
    for finding in &result.findings {
        assert!(!finding.message.contains("NaN") && !finding.message.contains("inf"), "{}", finding.message);
    }
    let _ = result.report();
    if let Ok(solution) = calibrate(&result, &solve_options(input[0])) {
        assert!(result.refusal().is_none(), "a refused log was calibrated");
        check_solution(&solution);
    }
});
