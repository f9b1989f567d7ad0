//! Inputs the fuzz targets (fuzz/) found to break a promise of the core: a panic, or a NaN or
//! infinity in an `Ok` value. Each stays here so the fix stays in place.

use accelcal::SensorModel;

/// Compensation must refuse, not return NaN or infinity, when the model or the sample overflows.
fn check_compensation_is_finite_or_refused(model: &SensorModel, output: [f64; 3]) {
    match model.compensate(output) {
        Ok(a) => assert!(a.iter().all(|v| v.is_finite()), "compensate returned {a:?} for {output:?}"),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

#[test]
fn compensation_with_a_nan_bias_is_refused() {
    // Found by the `compensate` target: a NaN bias went straight through the linear inverse.
    let big = 5.256633473081384e83;
    let model = SensorModel::linear(
        [f64::NAN, 5.256633473129608e83, f64::NAN],
        [[5.256633473129608e83, big, big], [big, big, big], [big, big, 2.1219957045e-314]],
    );
    check_compensation_is_finite_or_refused(&model, [-7.142676375503658e304, 1.390671161566996e-309, 0.0]);
    assert!(model.compensate([0.0; 3]).is_err());
}

#[test]
fn compensation_that_overflows_is_refused() {
    let model = SensorModel::linear([-1e308, 0.0, 0.0], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    check_compensation_is_finite_or_refused(&model, [1e308, 0.0, 0.0]);
    assert!(model.compensate([1e308, 0.0, 0.0]).is_err());
}

#[test]
fn a_matrix_whose_inverse_overflows_is_refused() {
    // Found by the `compensate` target: entries near 4e146 overflow the determinant, and the inverse
    // came back with NaN although the condition number looked fine.
    let big = 3.7921287488073793e146;
    let model = SensorModel::linear(
        [5.257442546410731e83, 5.256633473081384e83, 5.256633473081297e83],
        [[3.79212865167117e146, big, big], [big, big, big], [big, 3.792128369223124e146, big]],
    );
    match model.inverse_matrix() {
        Ok(inverse) => assert!(inverse.iter().flatten().all(|v| v.is_finite()), "inverse {inverse:?}"),
        Err(e) => assert!(e.to_string().contains("matrix"), "{e}"),
    }
    check_compensation_is_finite_or_refused(&model, [big, big, 5.256633473081384e83]);
}

/// Reads `data` in one piece and in chunks of `size`: both must give the same samples or error.
fn check_chunking_does_not_matter(data: &[u8], size: usize) {
    use accelcal::raw::reader::{RawReader, ReadOptions, append_block, read_all};
    let whole = read_all(ReadOptions::default(), data).map(|(_, block)| block);
    let mut reader = RawReader::new(ReadOptions::default());
    let mut chunked = Ok(accelcal::raw::SampleBlock::default());
    for chunk in data.chunks(size) {
        match (reader.push(chunk), chunked.as_mut()) {
            (Ok(block), Ok(all)) => append_block(all, block),
            (Err(e), _) => {
                chunked = Err(e);
                break;
            }
            _ => {}
        }
    }
    if let Ok(all) = chunked.as_mut() {
        match reader.finish() {
            Ok(block) => append_block(all, block),
            Err(e) => chunked = Err(e),
        }
    }
    match (&whole, &chunked) {
        (Ok(a), Ok(b)) => assert_eq!(a, b, "chunks of {size} changed the samples"),
        (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "chunks of {size} changed the error"),
        _ => panic!("chunks of {size}: one piece gave {whole:?}, chunks gave {chunked:?}"),
    }
}

#[test]
fn a_byte_order_mark_before_a_comment_does_not_make_chunking_matter() {
    // Found by the `raw_reader` target: the sniffer counted "BOM # comment" as a content line while
    // the input streamed in, but as a comment when it came in one piece, so it looked at one line
    // less (here the line with a NUL byte) and reported a different error.
    let mut data = b"\xef\xbb\xbf# logger export\r\ntime;ux;uy;uz\r\n".to_vec();
    for i in 0..70 {
        let row = match i {
            17 => "0,170;2,494;2,518;2,518;2,518\r\n".to_string(),
            62 => "0,620;2,5\0;2,5;2,5\r\n".to_string(),
            _ => format!("0,{i:03};2,5;2,5;2,5\r\n"),
        };
        data.extend_from_slice(row.as_bytes());
    }
    for size in [1, 2, 3, 17, 100, 4096] {
        check_chunking_does_not_matter(&data, size);
    }
}

/// A log of `rows` samples, no time column, comma-separated with a header.
fn untimed_log(rows: usize) -> Vec<u8> {
    let mut text = String::from("ux,uy,uz\n");
    for i in 0..rows {
        text.push_str(&format!("2.5,{},2.5\n", 2.5 + 1e-3 * (i % 7) as f64));
    }
    text.into_bytes()
}

#[test]
fn a_sample_rate_of_the_smallest_normal_float_is_refused() {
    // Found by the `raw_reader` target: `TimeSource::Rate(2.2e-308)` passed the "positive number"
    // check, and sample 1 was already at 4.5e307 s, sample 4 at infinity. The core now bounds rates
    // to 1 mHz..1 GHz (accelcal::limits::RATE_HZ) in the reader, the detector and the session.
    use accelcal::raw::detect::{DetectOptions, Detector};
    use accelcal::raw::reader::{RawReader, ReadOptions, TimeSource, read_all};
    use accelcal::session::{Session, SessionOptions};
    let rate = f64::MIN_POSITIVE;
    let options = ReadOptions { time: TimeSource::Rate(rate), ..ReadOptions::default() };
    let data = untimed_log(50);

    let names_the_rate = |error: accelcal::Error| {
        let text = error.to_string();
        assert!(text.contains("rate") && text.contains("Hz"), "{text}");
    };
    names_the_rate(read_all(options.clone(), &data).expect_err("read_all took the rate"));
    names_the_rate(RawReader::checked(options.clone()).expect_err("RawReader::checked took the rate"));
    // The unchecked constructor refuses at the first data instead.
    let mut reader = RawReader::new(options.clone());
    let pushed = reader.push(&data).and_then(|_| reader.finish());
    names_the_rate(pushed.expect_err("RawReader::new took the rate"));
    names_the_rate(
        Detector::new(DetectOptions { rate_hz: Some(rate), ..DetectOptions::default() })
            .expect_err("the detector took the rate"),
    );
    let session = SessionOptions { read: options, ..SessionOptions::default() };
    names_the_rate(Session::new(accelcal::plan::tumble6(), session).expect_err("the session took the rate"));

    // The smallest rate accepted keeps every time finite.
    let slow = ReadOptions { time: TimeSource::Rate(1e-3), ..ReadOptions::default() };
    let (_, block) = read_all(slow, &data).expect("1 mHz is a valid rate");
    assert_eq!(block.time_s.len(), 50);
    assert!(block.time_s.iter().all(|t| t.is_finite()));
    assert_eq!(block.time_s[49], 49_000.0);
}

#[test]
fn plateau_means_near_the_top_of_the_float_range_give_a_finite_fit_or_a_refusal() {
    // Found by the `plateau_csv` target: means of 1e300 beside means of about 1 made the residual RMS
    // overflow (the squares of the residuals), under every method.
    use accelcal::formats::plateau_csv::read_plateau_csv;
    use accelcal::solve::{Method, ModelChoice, ModelKind, SolveOptions, calibrate};
    let table = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/data/fuzz/plateau-means-near-1e300.csv"))
        .unwrap();
    let plan = accelcal::plan::centrifuge12();
    let plateaus = read_plateau_csv(&table, &plan).unwrap();
    let models =
        [ModelChoice::Fixed(ModelKind::Linear), ModelChoice::Fixed(ModelKind::Quadratic), ModelChoice::Auto];
    for method in Method::ALL {
        for model in models {
            let options = SolveOptions { method, model, ..SolveOptions::default() };
            if let Ok(solution) = calibrate(&plan, &plateaus, &options) {
                let rms = solution.calibration.fit.residual_rms;
                assert!(rms.is_finite(), "{method} {model:?}: residual RMS {rms}");
            }
        }
    }
}
