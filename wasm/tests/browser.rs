//! The wasm API in a real browser (headless Chromium through chromedriver): `cargo xtask test` runs it.
#![cfg(target_arch = "wasm32")]

use accelcal_wasm::{api, compensate, exports, formats, plots, record, session, simulation};
use js_sys::{Error as JsErrorObject, Reflect};
use wasm_bindgen::{JsCast, JsError, JsValue};
use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

fn get(value: &JsValue, key: &str) -> JsValue {
    Reflect::get(value, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
}

fn number_at(value: &JsValue, path: &[&str], index: &[u32]) -> f64 {
    let mut v = value.clone();
    for key in path {
        v = get(&v, key);
    }
    for i in index {
        v = Reflect::get_u32(&v, *i).unwrap_or(JsValue::UNDEFINED);
    }
    v.as_f64().unwrap_or(f64::NAN)
}

/// The failure is a JS `Error` whose message contains `needle`.
fn check_error<T: std::fmt::Debug>(result: Result<T, JsError>, needle: &str) {
    let error = JsValue::from(result.expect_err("expected an error"));
    let error: JsErrorObject = error.dyn_into().expect("a JS Error object");
    let message = String::from(error.message());
    assert!(message.contains(needle), "message {message:?} lacks {needle:?}");
}

fn plan(name: &str) -> JsValue {
    api::plan_preset(name).expect("preset")
}

fn object(json: &str) -> JsValue {
    js_sys::JSON::parse(json).expect("JSON")
}

fn simulated_log(seed: u32) -> Vec<Vec<u8>> {
    let options = js_sys::Object::new();
    Reflect::set(&options, &"plan".into(), &plan("centrifuge12")).unwrap();
    Reflect::set(&options, &"seed".into(), &JsValue::from(seed)).unwrap();
    // A short, slow log: debug-built wasm is slow and a test must not hold the page for long.
    Reflect::set(&options, &"rateHz".into(), &JsValue::from(100.0)).unwrap();
    let mut simulation = simulation::SimulationJs::new(options.into()).expect("simulation");
    let mut chunks = Vec::new();
    while let Some(chunk) = simulation.next_chunk() {
        chunks.push(chunk);
    }
    chunks
}

#[wasm_bindgen_test]
fn presets_round_trip_through_validation_and_toml() {
    for name in api::plan_preset_names() {
        let preset = plan(&name);
        let back = api::validate_plan(preset.clone()).expect("validate");
        assert_eq!(get(&back, "name").as_string().as_deref(), Some(name.as_str()));
        let toml = formats::plan_to_toml(preset).expect("toml");
        let again = formats::plan_from_toml(&toml).expect("from toml");
        assert_eq!(js_sys::JSON::stringify(&again).unwrap(), js_sys::JSON::stringify(&back).unwrap());
    }
}

#[wasm_bindgen_test]
fn bad_inputs_are_js_errors_with_the_core_message() {
    check_error(api::plan_preset("nope"), "no preset plan");
    let mut bad = js_sys::JSON::stringify(&plan("centrifuge12")).unwrap().as_string().unwrap();
    bad = bad.replace("\"radiusM\":0.5", "\"radiusM\":-1");
    check_error(api::validate_plan(object(&bad)), "radius");
    check_error(api::validate_plan(JsValue::from_str("not a plan")), "plan");
    check_error(api::validate_plan(JsValue::NULL), "plan");
    check_error(formats::plan_from_toml("name = ["), "line");
    check_error(formats::calibration_from_json("{\"format\": \"something-else\"}"), "format");
    check_error(formats::calibration_from_json("\u{0}\u{1}garbage"), "line 1, column 1");
    check_error(api::paper_calibration("table9"), "table2 or table3");
    // A member the boundary struct does not know is refused, at any depth, not dropped.
    let typo = js_sys::JSON::stringify(&plan("centrifuge12")).unwrap().as_string().unwrap();
    check_error(
        api::validate_plan(object(&typo.replacen("\"name\"", "\"nmae\":1,\"name\"", 1))),
        "unknown field `nmae`",
    );
    check_error(
        api::validate_plan(object(&typo.replacen("\"stepsG\"", "\"steps_g\":[],\"stepsG\"", 1))),
        "unknown field `steps_g`",
    );
}

#[wasm_bindgen_test]
fn calibration_json_round_trips_exactly() {
    let calibration = api::paper_calibration("table3").expect("table 3");
    let json = formats::calibration_to_json(calibration.clone()).expect("to json");
    let back = formats::calibration_from_json(&json).expect("from json");
    for (row, column) in [(0, 0), (0, 1), (1, 2), (2, 2)] {
        let a = number_at(&calibration, &["model", "matrix"], &[row, column]);
        let b = number_at(&back, &["model", "matrix"], &[row, column]);
        assert_eq!(a.to_bits(), b.to_bits());
    }
    // Zhang et al. (2022), Table 3 (gravity field) and Table 2 (centrifuge), in V and V/g; row =
    // output axis, so row x holds k_xx, k_yx, k_zx. Table 2's k_xx (0.02202) is 7e-5 from Table 3's
    // and a transposed Table 3 puts −0.00061 at row x, column y: 1e-9 tells all three apart.
    let table3 = (
        [2.44741, 2.49829, 2.48423],
        [[0.02195, -0.00029, -0.00056], [-0.00061, 0.04349, 0.00074], [-0.00040, -0.00075, 0.04347]],
    );
    let table2 = (
        [2.44773, 2.50304, 2.48719],
        [[0.02202, -0.00032, -0.00013], [-0.00069, 0.04365, 0.00048], [-0.00127, -0.00059, 0.04367]],
    );
    for (name, value, (bias, matrix)) in [
        ("table3", back.clone(), table3),
        ("table2", api::paper_calibration("table2").expect("table 2"), table2),
    ] {
        for (row, (&want_bias, want_row)) in bias.iter().zip(&matrix).enumerate() {
            let got = number_at(&value, &["model", "bias"], &[row as u32]);
            assert!((got - want_bias).abs() < 1e-9, "{name}: U0 {row}: {got} vs {want_bias}");
            for (column, &want) in want_row.iter().enumerate() {
                let got = number_at(&value, &["model", "matrix"], &[row as u32, column as u32]);
                assert!((got - want).abs() < 1e-9, "{name}: K[{row}][{column}] = {got}, the paper's {want}");
            }
        }
    }
    let imucal = formats::imucal_to_json(back.clone(), None).expect("imucal");
    let from_imucal = formats::imucal_from_json(&imucal, plan("tumble6")).expect("imucal back");
    let a = number_at(&back, &["model", "bias"], &[1]);
    let b = number_at(&from_imucal, &["model", "bias"], &[1]);
    assert!((a - b).abs() <= 1e-12 * a.abs(), "{a} vs {b}");
}

#[wasm_bindgen_test]
fn the_simulator_streams_a_csv_log_the_reader_reads() {
    let chunks = simulated_log(3);
    assert!(chunks.len() >= 2, "{} chunks", chunks.len());
    let head = String::from_utf8_lossy(&chunks[0][..40]).into_owned();
    assert!(head.starts_with("t,ux,uy,uz\n"), "{head}");
    let options = js_sys::Object::new();
    Reflect::set(&options, &"plan".into(), &plan("centrifuge12")).unwrap();
    let mut session = session::RawSession::new(options.into()).expect("session");
    let mut samples = 0.0;
    for chunk in &chunks {
        samples = session.push(chunk).expect("push");
    }
    let rows: usize = chunks.iter().map(|c| c.iter().filter(|&&b| b == b'\n').count()).sum();
    assert_eq!(samples as usize, rows - 1, "samples vs data rows");
    // Detection and assignment find every step of the plan, and the envelope comes as Float64Arrays.
    let result = session.finish().expect("finish");
    let plateaus: js_sys::Array = get(&result, "plateaus").dyn_into().expect("plateaus array");
    let missing: js_sys::Array = get(&result, "missing").dyn_into().expect("missing array");
    assert_eq!((plateaus.length(), missing.length()), (48, 0));
    let views = log_views(&result);
    assert!(views.has_envelope() && views.preview_length() > 1000, "{}", views.preview_length());
    assert!(get(&get(&result, "preview"), "time").is_instance_of::<js_sys::Float64Array>());
    check_error(session.push(b"1,2,3\n"), "start a new one");
}

/// The `views` bytes of a `RawResult`, opened as the page opens them.
fn log_views(result: &JsValue) -> plots::LogViews {
    let bytes: js_sys::Uint8Array = get(result, "views").dyn_into().expect("views as a Uint8Array");
    plots::LogViews::new(&bytes.to_vec()).expect("views open")
}

/// A simulated centrifuge12 log pushed through a session under `plan_name`, finished.
fn finished_session(seed: u32, plan_name: &str) -> (session::RawSession, JsValue) {
    let options = js_sys::Object::new();
    Reflect::set(&options, &"plan".into(), &plan(plan_name)).unwrap();
    let mut session = session::RawSession::new(options.into()).expect("session");
    for chunk in &simulated_log(seed) {
        session.push(chunk).expect("push");
    }
    let result = session.finish().expect("finish");
    (session, result)
}

/// The plots of a log take the handle the session's result opens into: the detection plot marks
/// the assigned steps, the time series is compensated by the session's calibration, and the report
/// of the log holds both; bytes that are not views are an error.
#[wasm_bindgen_test]
fn log_plots_take_the_views_handle() {
    let (session, result) = finished_session(5, "centrifuge12");
    let views = log_views(&result);
    let detection = plots::plot_detection(&views, "V").expect("detection plot");
    assert!(detection.starts_with("<svg role=\"img\""), "{}", &detection[..80.min(detection.len())]);
    // Marks are labelled by the core's adapter with position and set point ("3·30").
    assert!(detection.contains("·30") || detection.contains("·10"), "no mark labelled with a step");
    let solution = session.calibrate(object("{}")).expect("calibrate");
    let calibration = get(&solution, "calibration");
    let options = js_sys::Object::new();
    Reflect::set(&options, &"calibration".into(), &calibration).unwrap();
    Reflect::set(&options, &"plateaus".into(), &get(&result, "plateaus")).unwrap();
    let residuals = get(&solution, "residuals");
    let list: js_sys::Array = plots::figures(options.clone().into(), &views, residuals.clone(), None)
        .expect("figures")
        .dyn_into()
        .unwrap();
    let ids: Vec<String> = list.iter().filter_map(|f| get(&f, "id").as_string()).collect();
    assert_eq!(ids, ["fit", "residuals", "detection", "time-series"]);
    for figure in list.iter() {
        let svg = get(&figure, "svg").as_string().expect("drawn");
        assert!(svg.contains("<svg") && !svg.contains("NaN"));
    }
    let report = plots::html_report_js(options.clone().into(), &views, residuals).expect("report of the log");
    for figure in list.iter() {
        let (id, caption) =
            (get(&figure, "id").as_string().unwrap(), get(&figure, "caption").as_string().unwrap());
        assert!(report.contains(&format!("data-figure=\"{id}\"")), "the report lacks {id}");
        // The report writes the caption as HTML text.
        let written = accelcal::export::escape::escape(&caption);
        assert!(
            report.contains(&format!("<figcaption>{written}</figcaption>")),
            "the report lacks {caption}"
        );
    }
    let none = plots::LogViews::empty();
    let plain = plots::html_report_js(options.into(), &none, JsValue::NULL).expect("report");
    assert!(!plain.contains("data-figure=\"detection\"") && plain.contains("data-figure=\"residuals\""));
    // The handle is the same after each call (taken by reference).
    assert!(views.has_envelope());
    check_error(plots::LogViews::new(b"not views"), "not the views of a log");
    let mut bytes: Vec<u8> = {
        let b: js_sys::Uint8Array = get(&result, "views").dyn_into().unwrap();
        b.to_vec()
    };
    bytes.truncate(bytes.len() - 3);
    check_error(plots::LogViews::new(&bytes), "end too early");
}

/// The parameter rows the page's tables show are the core's, in the paper's order; the orientation
/// plot is drawn for a gravity-field calibration and not for a centrifuge one.
#[wasm_bindgen_test]
fn parameter_rows_and_the_orientation_plot() {
    use accelcal::simulate::plateaus::{Physics, plateaus_from_model, table3_model};
    let table3 = api::paper_calibration("table3").expect("table 3");
    let rows: js_sys::Array = plots::parameter_rows_js(table3.clone()).expect("rows").dyn_into().unwrap();
    let names: Vec<String> = rows.iter().filter_map(|r| get(&r, "name").as_string()).collect();
    let core = accelcal::formats::calibration_json::read_calibration_json(
        &formats::calibration_to_json(table3.clone()).expect("JSON"),
    )
    .expect("read back");
    let expected = accelcal::export::parameters::parameter_rows(&core);
    assert_eq!(names, expected.iter().map(|r| r.name.clone()).collect::<Vec<_>>());
    assert_eq!(&names[..7], ["U0x", "U0y", "U0z", "k_xx", "k_yy", "k_zz", "k_yx"]);
    // Table 3 of the paper: k_yx = −0.00029 V/g, printed as the CLI prints it.
    assert_eq!(get(&rows.get(6), "valueText").as_string().as_deref(), Some("-0.000290000"));
    let plan = accelcal::plan::tumble6();
    let plateaus = plateaus_from_model(&plan, &table3_model(), Physics::PerElement);
    let plateaus = api::plateaus_to_js(&plan, &plateaus).expect("plateaus");
    let orientation = |calibration: JsValue, plateaus: JsValue| -> Option<String> {
        let options = js_sys::Object::new();
        Reflect::set(&options, &"calibration".into(), &calibration).unwrap();
        Reflect::set(&options, &"plateaus".into(), &plateaus).unwrap();
        let only = Some(vec!["orientation".to_string()]);
        let list: js_sys::Array =
            plots::figures(options.into(), &plots::LogViews::empty(), JsValue::NULL, only)
                .expect("figures")
                .dyn_into()
                .unwrap();
        list.iter().next().map(|f| get(&f, "svg").as_string().expect("drawn"))
    };
    let svg = orientation(table3, plateaus.clone()).expect("a gravity-field plan");
    // One direction per position, split between the discs (the horizontal axes lie near the rim).
    assert!(svg.contains("Gravity directions of 6 intervals"), "{svg}");
    let count = |disc: &str| -> usize {
        let at = svg.find(disc).map(|i| i + disc.len()).unwrap_or(0);
        svg[at..].trim_start().split(|c: char| !c.is_ascii_digit()).next().unwrap_or("").parse().unwrap_or(99)
    };
    assert_eq!(count("+Z up hemisphere:") + count("−Z up hemisphere:"), 6);
    let table2 = api::paper_calibration("table2").expect("table 2");
    let centrifuge =
        plateaus_from_model(&accelcal::plan::centrifuge12(), &table3_model(), Physics::PerElement);
    let centrifuge = api::plateaus_to_js(&accelcal::plan::centrifuge12(), &centrifuge).expect("plateaus");
    assert_eq!(orientation(table2, centrifuge), None);
}

/// A log under a plan it does not fit: the core session refuses it, with the message the CLI
/// prints (cli/tests/cli.rs checks the same sentence), and `calibrate` is a JS Error.
#[wasm_bindgen_test]
fn a_log_that_does_not_fit_its_plan_is_refused_with_the_cli_message() {
    let (session, result) = finished_session(4, "tumble6");
    let refusal = get(&result, "refusal").as_string().expect("a refusal");
    let cli_sentence =
        "this log looks accelerated (a centrifuge run?) and plan tumble6 expects static positions";
    assert!(refusal.contains(cli_sentence), "{refusal}");
    let findings: js_sys::Array = get(&result, "findings").dyn_into().expect("findings array");
    let severities: Vec<String> = findings.iter().filter_map(|f| get(&f, "severity").as_string()).collect();
    assert!(severities.iter().any(|s| s == "error"), "{severities:?}");
    check_error(session.calibrate(object("{}")), cli_sentence);
    // The same log under its own plan calibrates through the session, the model chosen by the F test.
    let (session, result) = finished_session(4, "centrifuge12");
    assert!(get(&result, "refusal").is_null());
    let solution = session.calibrate(object("{}")).expect("calibrate");
    let selection = get(&get(&get(&solution, "calibration"), "fit"), "modelSelection");
    assert_eq!(get(&selection, "criterion").as_string().as_deref(), Some("F test"));
    let chosen = get(&selection, "chosen").as_string().unwrap_or_default();
    assert!(chosen == "linear" || chosen == "quadratic", "{chosen}");
}

/// Plan "auto": the session recognises the log's plan, taking the given centrifuge plan as the
/// candidate for accelerated logs, and says why; a gravity-field plan given leaves the preset.
#[wasm_bindgen_test]
fn plan_auto_recognises_the_log_with_the_centrifuge_plan_last_chosen() {
    let chunks = simulated_log(6);
    let mut own = formats::plan_from_toml(&formats::plan_to_toml(plan("centrifuge12")).unwrap()).unwrap();
    Reflect::set(&own, &"name".into(), &"my-rig".into()).unwrap();
    for (given, expected) in [(own.clone(), "my-rig"), (plan("tumble6"), "centrifuge12")] {
        let options = js_sys::Object::new();
        Reflect::set(&options, &"plan".into(), &given).unwrap();
        Reflect::set(&options, &"recognise".into(), &JsValue::TRUE).unwrap();
        let mut session = session::RawSession::new(options.into()).expect("session");
        for chunk in &chunks {
            session.push(chunk).expect("push");
        }
        let result = session.finish().expect("finish");
        let choice = get(&result, "planChoice");
        let name = get(&get(&choice, "plan"), "name").as_string().unwrap_or_default();
        assert_eq!(name, expected);
        let reason = get(&choice, "reason").as_string().unwrap_or_default();
        assert!(reason.contains("accelerated"), "{reason}");
        assert!(get(&result, "refusal").is_null());
        assert_eq!(js_sys::Array::from(&get(&result, "plateaus")).length(), 48);
    }
    // Without recognise the plan is given: no choice.
    let options = js_sys::Object::new();
    Reflect::set(&options, &"plan".into(), &plan("centrifuge12")).unwrap();
    let mut session = session::RawSession::new(options.into()).expect("session");
    for chunk in &chunks {
        session.push(chunk).expect("push");
    }
    assert!(get(&session.finish().expect("finish"), "planChoice").is_null());
    // The rig's tolerances cross the boundary into the plan TOML and the budget.
    let tolerances = object(r#"{"radiusM": 2e-4, "alignmentDeg": 0.05}"#);
    Reflect::set(&own, &"rigUncertainty".into(), &tolerances).unwrap();
    own = api::validate_plan(own).expect("validated");
    let toml = formats::plan_to_toml(own.clone()).expect("toml");
    assert!(toml.contains("[rig.uncertainty]") && toml.contains("radius_m = 0.0002"), "{toml}");
    let options = js_sys::Object::new();
    Reflect::set(&options, &"plan".into(), &own).unwrap();
    let mut session = session::RawSession::new(options.into()).expect("session");
    for chunk in &chunks {
        session.push(chunk).expect("push");
    }
    let plateaus = get(&session.finish().expect("finish"), "plateaus");
    let data_set = js_sys::Object::new();
    Reflect::set(&data_set, &"name".into(), &"run.csv".into()).unwrap();
    Reflect::set(&data_set, &"plan".into(), &own).unwrap();
    Reflect::set(&data_set, &"plateaus".into(), &plateaus).unwrap();
    let data = js_sys::Array::of1(&data_set);
    let budgeted = record::calibrate_record(data.into(), object("{}"), object("{}")).expect("budget");
    let scope = get(&budgeted, "scope").as_string().unwrap_or_default();
    assert!(scope.contains("type B") && scope.contains("radius_m"), "{scope}");
}

#[wasm_bindgen_test]
fn garbage_never_panics_the_session() {
    let options = js_sys::Object::new();
    Reflect::set(&options, &"plan".into(), &plan("centrifuge12")).unwrap();
    let mut session = session::RawSession::new(options.into()).expect("session");
    let garbage: Vec<u8> = (0..200_000u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect();
    let pushed = session.push(&garbage);
    let finished = session.finish();
    assert!(pushed.is_err() || finished.is_err(), "garbage gave a result");
    check_error(session::RawSession::new(JsValue::from(42)), "session options");
}

#[wasm_bindgen_test]
fn compensation_inverts_the_model() {
    // A log from the Table 2 sensor compensated with the Table 2 calibration reads back about 1 g at rest.
    let calibration = api::paper_calibration("table2").expect("table 2");
    let chunks = simulated_log(5);
    let mut writer =
        compensate::CompensatedCsvWriterJs::new(calibration, js_sys::Object::new().into(), None, None)
            .expect("w");
    let mut out = Vec::new();
    for chunk in &chunks {
        out.extend(writer.push(chunk).expect("push"));
    }
    out.extend(writer.finish().expect("finish"));
    let text = String::from_utf8(out).expect("utf-8");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,ax,ay,az"));
    let first: Vec<f64> = lines.next().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let magnitude = (first[1] * first[1] + first[2] * first[2] + first[3] * first[3]).sqrt();
    assert!((magnitude - 1.0).abs() < 0.05, "|a| at rest = {magnitude}");
}

/// The reference calibrations the build script computed natively (see build.rs).
const NATIVE: &str = include_str!(concat!(env!("OUT_DIR"), "/native_parity.txt"));

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[wasm_bindgen_test]
fn native_and_wasm_give_the_same_parameters() {
    let sections: Vec<&str> = NATIVE.split("\n=====\n").collect();
    let mut compared = 0;
    let mut worst: f64 = 0.0;
    for case in sections.chunks(4).filter(|c| c.len() == 4) {
        let (plan_name, method, table, native_json) = (case[0], case[1], case[2], case[3]);
        let plan = plan(plan_name);
        let plateaus = exports::read_plateau_table(table.as_bytes(), plan.clone()).expect("plateau table");
        let native = formats::calibration_from_json(native_json).expect("native calibration");
        let model = if get(&get(&native, "model"), "secondOrder").is_null() { "linear" } else { "quadratic" };
        let options = object(&format!("{{\"method\": \"{method}\", \"model\": \"{model}\"}}"));
        let solution = api::calibrate(plan, plateaus, options).expect("wasm calibrate");
        let wasm = get(&solution, "calibration");
        for (path, rows, columns) in [("bias", 1, 3), ("matrix", 3, 3)] {
            for row in 0..rows {
                for column in 0..columns {
                    let index: Vec<u32> = if rows == 1 { vec![column] } else { vec![row, column] };
                    let a = number_at(&native, &["model", path], &index);
                    let b = number_at(&wasm, &["model", path], &index);
                    assert!(a.is_finite() && b.is_finite(), "{plan_name} {method} {model} {path}");
                    worst = worst.max(relative(a, b));
                }
            }
        }
        if model == "quadratic" {
            for i in 0..3 {
                let a = number_at(&native, &["model", "secondOrder"], &[i]);
                let b = number_at(&wasm, &["model", "secondOrder"], &[i]);
                worst = worst.max(relative(a, b));
            }
        }
        compared += 1;
    }
    assert!(compared >= 4, "compared {compared} calibrations");
    assert!(worst <= 1e-12, "largest relative difference {worst:e}");
}

#[wasm_bindgen_test]
fn plots_reports_and_permalinks() {
    let calibration = api::paper_calibration("table2").expect("table 2");
    let plan = plan("centrifuge12");
    let table = NATIVE.split("\n=====\n").nth(2).expect("a plateau table");
    let plateaus = exports::read_plateau_table(table.as_bytes(), plan.clone()).expect("plateaus");
    let options = js_sys::Object::new();
    Reflect::set(&options, &"calibration".into(), &calibration).unwrap();
    Reflect::set(&options, &"plateaus".into(), &plateaus).unwrap();
    let only = Some(vec!["fit".to_string(), "residuals".to_string()]);
    let list: js_sys::Array = plots::figures(options.into(), &plots::LogViews::empty(), JsValue::NULL, only)
        .expect("figures")
        .dyn_into()
        .unwrap();
    assert_eq!(list.length(), 2);
    for figure in list.iter() {
        let svg = get(&figure, "svg").as_string().expect("plot");
        assert!(svg.starts_with("<svg") || svg.contains("<svg"), "{}", &svg[..60.min(svg.len())]);
    }
    let fragment = exports::permalink_encode(calibration.clone()).expect("encode");
    let back = exports::permalink_decode(&format!("#{fragment}")).expect("decode");
    for i in 0..3 {
        let a = number_at(&calibration, &["model", "bias"], &[i]);
        assert_eq!(a.to_bits(), number_at(&back, &["model", "bias"], &[i]).to_bits());
    }
    check_error(exports::permalink_decode(&"A".repeat(100_000)), "at most 16384");
    check_error(exports::permalink_decode("c1.%%%"), "not base64url");
    let header = exports::c_header(calibration, None).expect("C header");
    assert!(header.contains("static const double"));
}

#[wasm_bindgen_test]
fn labelled_logs_are_averaged_per_label() {
    let mut text = String::from("part,acc_x,acc_y,acc_z\n");
    let labels = ["x_p", "x_a", "y_p", "y_a", "z_p", "z_a"];
    for (index, label) in labels.iter().enumerate() {
        for sample in 0..50 {
            let wiggle = if sample % 2 == 0 { 1e-4 } else { -1e-4 };
            text.push_str(&format!("{label},{},{},2.5\n", 2.0 + index as f64 * 0.1 + wiggle, 2.5 - wiggle));
        }
    }
    let options = object("{\"read\": {\"label\": \"part\"}}");
    Reflect::set(&options, &"plan".into(), &plan("tumble6")).unwrap();
    let mut session = session::RawSession::new(options).expect("session");
    let bytes = text.as_bytes();
    // Cut the log mid-line: the reader joins the pieces.
    session.push(&bytes[..1000]).expect("first part");
    session.push(&bytes[1000..]).expect("second part");
    let result = session.finish().expect("finish");
    assert_eq!(get(&result, "labelled").as_bool(), Some(true));
    let views = log_views(&result);
    assert!(!views.has_envelope());
    check_error(plots::plot_detection(&views, "V"), "labelled log");
    let plateaus: js_sys::Array = get(&result, "plateaus").dyn_into().expect("plateaus");
    assert_eq!(plateaus.length(), 6);
    let third = plateaus.get(2);
    let mean_x = number_at(&third, &["mean"], &[0]);
    assert!((mean_x - 2.2).abs() < 1e-9, "mean x of y_p {mean_x}");
    assert_eq!(number_at(&third, &["count"], &[]), 50.0);
}

/// Pushes `log` through a session the way the page's worker does with helper workers: sequentially
/// until the layout is known, then in `range`-byte ranges planned by the session, each handed to a
/// `RangeWorker` in `piece`-byte stream chunks; up to three are parsed and given back newest first,
/// so each waits in the session for the ranges before it. Returns the result, or the first error's
/// message.
fn ranged_read(log: &[u8], range: usize, piece: usize) -> Result<JsValue, String> {
    let message = |error: JsError| {
        let error: JsErrorObject = JsValue::from(error).dyn_into().expect("a JS Error object");
        String::from(error.message())
    };
    let options = js_sys::Object::new();
    Reflect::set(&options, &"plan".into(), &plan("centrifuge12")).unwrap();
    let mut session = session::RawSession::new(options.into()).expect("session");
    let mut offset = 0;
    while session.range_layout().is_none() && offset < log.len() {
        let end = (offset + 1000).min(log.len());
        session.push(&log[offset..end]).map_err(message)?;
        offset = end;
    }
    let layout = session.range_layout().expect("the layout is known after the first lines");
    let mut worker = accelcal_wasm::ranges::RangeWorker::new(&layout).expect("range worker");
    session.plan_ranges(offset as f64, log.len() as f64, range as f64, 3).map_err(message)?;
    let mut parsed = Vec::new();
    while !session.ranges_done() {
        loop {
            let job = session.next_range().map_err(message)?;
            if job.is_undefined() {
                break;
            }
            let at = |key: &str| get(&job, key).as_f64().unwrap() as usize;
            for chunk in log[at("start")..at("end")].chunks(piece) {
                worker.append(&js_sys::Uint8Array::from(chunk));
            }
            parsed.push((at("index"), worker.take_range(None).expect("take range")));
        }
        let (index, parts) = parsed.pop().expect("a range handed out");
        session.accept_range(index as f64, parts).map_err(message)?;
    }
    session.finish().map_err(message)
}

/// The page's parallel read (ranges cut anywhere, streamed into helpers in any piece size, merged in
/// order) gives the sequential read's samples, plateaus and report, and its first error.
#[wasm_bindgen_test]
fn ranges_merged_in_order_are_the_sequential_read() {
    let log: Vec<u8> = simulated_log(5).concat();
    let options = js_sys::Object::new();
    Reflect::set(&options, &"plan".into(), &plan("centrifuge12")).unwrap();
    let mut sequential = session::RawSession::new(options.into()).expect("session");
    sequential.push(&log).expect("push");
    let expected = sequential.finish().expect("finish");
    let summary = |result: &JsValue| {
        let keep = js_sys::Object::new();
        for key in ["samples", "plateaus", "report", "findings"] {
            Reflect::set(&keep, &key.into(), &get(result, key)).unwrap();
        }
        String::from(js_sys::JSON::stringify(&keep).unwrap())
    };
    for (range, piece) in [(7919, 1000), (65_536, 65_536), (100_003, 4096), (31, 7)] {
        let ranged = ranged_read(&log, range, piece).expect("ranged read");
        assert_eq!(summary(&ranged), summary(&expected), "ranges of {range} bytes, pieces of {piece}");
    }
    // A bad number far into the log: the same first error, with the same line and column.
    let mut broken = log.clone();
    let at = broken.len() * 3 / 4;
    let line_start = at + broken[at..].iter().position(|&b| b == b'\n').unwrap() + 1;
    let field = line_start + broken[line_start..].iter().position(|&b| b == b',').unwrap() + 1;
    broken[field] = b'z';
    let options = js_sys::Object::new();
    Reflect::set(&options, &"plan".into(), &plan("centrifuge12")).unwrap();
    let mut sequential = session::RawSession::new(options.into()).expect("session");
    let error = JsValue::from(sequential.push(&broken).expect_err("a bad number is an error"));
    let expected: String = error.dyn_into::<JsErrorObject>().unwrap().message().into();
    assert!(expected.contains("column 2"), "{expected}");
    for range in [7919, 100_003] {
        assert_eq!(
            ranged_read(&broken, range, 1000).expect_err("ranged"),
            expected,
            "ranges of {range} bytes"
        );
    }
}
