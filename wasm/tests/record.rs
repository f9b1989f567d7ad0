//! The page's calibration record (`calibrateRecord`) in a real browser: the core's joint fit across the
//! boundary, the σ with all files and each alone, and refusals in the CLI's words.
#![cfg(target_arch = "wasm32")]

use accelcal::plan::{centrifuge12, tumble6};
use accelcal::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_from_model, table2_model};
use accelcal::solve::SolveOptions;
use accelcal::solve::joint::{Source, sigmas, solve};
use accelcal::{Plan, Plateau};
use accelcal_wasm::boundary::{PlanJs, plateaus_from_core};
use accelcal_wasm::record::calibrate_record;
use js_sys::{Array, Error as JsErrorObject, Object, Reflect};
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

fn get(value: &JsValue, key: &str) -> JsValue {
    Reflect::get(value, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
}

fn numbers(value: &JsValue) -> Vec<f64> {
    Array::from(value).iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect()
}

fn table(plan: &Plan, seed: u64) -> Vec<Plateau> {
    let noise = PlateauNoise { std: [2e-3; 3], count: 1500, seed };
    noisy_plateaus_from_model(plan, &table2_model(), Physics::PerElement, &noise).expect("plateaus")
}

fn source_js(name: &str, plan: &Plan, plateaus: &[Plateau], refusal: Option<&str>) -> JsValue {
    let object = Object::new();
    let set = |key: &str, value: JsValue| Reflect::set(&object, &key.into(), &value).expect("set");
    set("name", name.into());
    set("plan", accelcal_wasm::to_js(&PlanJs::from(plan)).expect("plan"));
    set("plateaus", accelcal_wasm::to_js(&plateaus_from_core(plan, plateaus)).expect("plateaus"));
    let findings = Array::new();
    if let Some(message) = refusal {
        let finding = js_sys::JSON::parse(r#"{"kind":"no-plateaus","severity":"error","plateaus":[]}"#)
            .expect("finding");
        Reflect::set(&finding, &"message".into(), &JsValue::from(message)).expect("set");
        findings.push(&finding);
    }
    set("findings", findings.into());
    object.into()
}

fn message(error: wasm_bindgen::JsError) -> String {
    let error: JsErrorObject = JsValue::from(error).dyn_into().expect("a JS Error");
    String::from(error.message())
}

fn linear() -> JsValue {
    js_sys::JSON::parse(r#"{"model":"linear"}"#).expect("options")
}

#[wasm_bindgen_test]
fn the_joint_fit_is_the_cores_and_the_static_data_shrink_the_bias_sigma() {
    let mut tumble = tumble6();
    tumble.rig.set_gravity_m_s2(centrifuge12().rig.gravity_m_s2());
    let run = table(&centrifuge12(), 3);
    let still = table(&tumble, 4);
    let given = Array::new();
    given.push(&source_js("run.csv", &centrifuge12(), &run, None));
    given.push(&source_js("tumble.csv", &tumble, &still, None));
    let fit = calibrate_record(given.into(), linear(), Object::new().into()).expect("joint fit");

    let sources = vec![
        Source { name: "run.csv".into(), plan: centrifuge12(), plateaus: run.clone() },
        Source { name: "tumble.csv".into(), plan: tumble.clone(), plateaus: still.clone() },
    ];
    let options = SolveOptions {
        model: accelcal::solve::ModelChoice::Fixed(accelcal::solve::ModelKind::Linear),
        ..SolveOptions::default()
    };
    let core = solve(&sources, &options).expect("core joint fit");
    let bias = numbers(&get(&get(&get(&get(&fit, "solution"), "calibration"), "model"), "bias"));
    assert_eq!(bias, core.solution.calibration.model.bias.to_vec());
    // The σ lists come in the paper's order (biases, scale factors, cross-couplings), named by `names`.
    let joint = get(&fit, "joint");
    let names: Vec<String> =
        Array::from(&get(&joint, "names")).iter().filter_map(|v| v.as_string()).collect();
    assert_eq!(names[..6], ["U0x", "U0y", "U0z", "k_xx", "k_yy", "k_zz"]);
    let joint_sigmas = numbers(&get(&joint, "sigmas"));
    let core_sigmas = sigmas(&core.solution).expect("core σ");
    for (name, sigma) in names.iter().zip(&joint_sigmas) {
        let i = core.solution.parameter_names.iter().position(|n| n == name).expect("a core parameter");
        assert_eq!(*sigma, core_sigmas[i], "{name}");
    }
    let fits = Array::from(&get(&joint, "sources"));
    assert_eq!(fits.length(), 2);
    let alone = numbers(&get(&fits.get(0), "aloneSigmas"));
    for axis in ["U0x", "U0y", "U0z"] {
        let i = names.iter().position(|n| n == axis).expect("bias parameter");
        assert!(joint_sigmas[i] < alone[i], "{axis}: {} vs {}", joint_sigmas[i], alone[i]);
    }
    assert_eq!(get(&fits.get(1), "count").as_f64(), Some(still.len() as f64));
    let files: Vec<String> = Array::from(&get(&fit, "files")).iter().filter_map(|v| v.as_string()).collect();
    assert_eq!(files, ["run.csv (plan centrifuge12)", "tumble.csv (plan tumble6)"]);
    let json = get(&fit, "calibrationJson").as_string().expect("JSON");
    assert!(json.contains("\"sources\"") && json.contains("tumble.csv"), "{json}");
    assert_eq!(Array::from(&get(&fit, "plateaus")).length() as usize, run.len() + still.len());
}

#[wasm_bindgen_test]
fn refusals_name_the_file_as_the_cli_does() {
    let run = table(&centrifuge12(), 5);
    let still = table(&tumble6(), 6);
    let refused = Array::new();
    refused.push(&source_js("run.csv", &centrifuge12(), &run, None));
    refused.push(&source_js("tumble.csv", &tumble6(), &still, Some("this log does not fit")));
    let error =
        message(calibrate_record(refused.into(), linear(), Object::new().into()).expect_err("refused"));
    assert_eq!(error, "tumble.csv: this log does not fit");

    let free = Array::new();
    free.push(&source_js("run.csv", &centrifuge12(), &run, None));
    free.push(&source_js("hand.csv", &accelcal::plan::preset("free").expect("free"), &[], None));
    let error =
        message(calibrate_record(free.into(), linear(), Object::new().into()).expect_err("free plan"));
    assert!(error.starts_with("joint fit of run.csv, hand.csv: ") && error.contains("free plan"), "{error}");

    let paper = Array::new();
    paper.push(&source_js("run.csv", &centrifuge12(), &run, None));
    paper.push(&source_js("tumble.csv", &tumble6(), &still, None));
    let options = js_sys::JSON::parse(r#"{"method":"paper"}"#).expect("options");
    let error = message(calibrate_record(paper.into(), options, Object::new().into()).expect_err("paper"));
    assert!(error.contains("uses lsq"), "{error}");
}
