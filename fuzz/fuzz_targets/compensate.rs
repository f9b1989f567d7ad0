//! Compensation of one sample with an arbitrary model: `Ok` must be finite and reproduce the sample.
#![no_main]

use accelcal::SensorModel;
use accelcal_fuzz::{check_model, finite_all};
use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;

#[derive(Debug, Arbitrary)]
struct Input {
    bias: [f64; 3],
    matrix: [[f64; 3]; 3],
    second_order: Option<[f64; 3]>,
    output: [f64; 3],
}

fuzz_target!(|input: Input| {
    let model = SensorModel { bias: input.bias, matrix: input.matrix, second_order: input.second_order };
    if let Ok(inverse) = model.inverse_matrix() {
        for row in &inverse {
            finite_all("inverse", row);
        }
    }
    if let Ok(a) = model.compensate(input.output) {
        finite_all("compensated input", &a);
        check_model(&model);
    }
});
