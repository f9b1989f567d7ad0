//! End-to-end checks of the `accelcal` binary: each case runs the built program with arguments in a
//! fresh directory and states the exit code and fragments of stdout and stderr.

use accelcal::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_at_temperatures};
use std::path::{Path, PathBuf};
use std::process::Command;

const IMUCAL_CAL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/imucal/example_cal.json");
const IMUCAL_SESSION: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/imucal/annotated_session.csv");

/// A scratch directory for one test, emptied first.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-tests").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[derive(Debug)]
struct Outcome {
    stdout: String,
    stderr: String,
}

/// Runs `accelcal args` in `dir`; checks the exit code and that stdout and stderr contain the fragments.
fn check(dir: &Path, args: &[&str], code: i32, stdout: &[&str], stderr: &[&str]) -> Outcome {
    let output = Command::new(env!("CARGO_BIN_EXE_accelcal")).args(args).current_dir(dir).output().unwrap();
    let outcome = Outcome {
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
    };
    assert_eq!(output.status.code(), Some(code), "accelcal {args:?}\n{outcome:#?}");
    for fragment in stdout {
        assert!(
            outcome.stdout.contains(fragment),
            "accelcal {args:?}: stdout lacks {fragment:?}\n{outcome:#?}"
        );
    }
    for fragment in stderr {
        assert!(
            outcome.stderr.contains(fragment),
            "accelcal {args:?}: stderr lacks {fragment:?}\n{outcome:#?}"
        );
    }
    outcome
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

#[test]
fn help_on_every_command() {
    let dir = scratch("help");
    check(&dir, &["--help"], 0, &["calibrate", "detect", "evaluate", "compensate", "simulate", "plan"], &[]);
    for (command, fragment) in [
        (&["calibrate"][..], "--method"),
        (&["detect"], "--min-duration"),
        (&["evaluate"], "CAL.json"),
        (&["compensate"], "OUT.csv"),
        (&["simulate"], "--seed"),
        (&["plan"], "show"),
        (&["plan", "show"], "NAME|FILE"),
        (&["plan", "list"], "List"),
        (&["export"], "--imucal"),
    ] {
        let mut args = command.to_vec();
        args.push("--help");
        check(&dir, &args, 0, &[fragment, "Usage: accelcal"], &[]);
    }
    check(&dir, &["--version"], 0, &[env!("CARGO_PKG_VERSION")], &[]);
    // `--method` offers the core's registry, each method with its description.
    for method in accelcal::solve::Method::ALL {
        check(&dir, &["calibrate", "--help"], 0, &[&format!("- {}:", method.name()), method.describe()], &[]);
    }
}

#[test]
fn usage_errors_exit_2() {
    let dir = scratch("usage");
    for (args, fragment) in [
        (&[][..], "Usage: accelcal <COMMAND>"),
        (&["frobnicate"], "unrecognized subcommand 'frobnicate'"),
        (&["calibrate"], "required arguments were not provided"),
        (&["calibrate", "data.csv", "--plan", "tumble6", "--method", "magic"], "invalid value 'magic'"),
        (&["evaluate", "data.csv", "--plan", "tumble6"], "<CAL.json>"),
        (&["simulate", "--plan", "tumble6"], "--output <FILE>"),
        (&["simulate", "--plan", "tumble6", "-o", "x.csv", "--seed", "minus"], "invalid value 'minus'"),
        (&["export", IMUCAL_CAL], "nothing to write"),
    ] {
        check(&dir, args, 2, &[], &[fragment]);
    }
}

#[test]
fn plans() {
    let dir = scratch("plans");
    check(&dir, &["plan", "list"], 0, &["centrifuge12", "tumble6", "48 steps"], &[]);
    let shown = check(
        &dir,
        &["plan", "show", "centrifuge12"],
        0,
        &["kind = \"centrifuge\"", "radius_m = 0.5", "toward_centre = \"+X\"", "up = \"-Y\""],
        &[],
    );
    // The printed preset is a plan file: edited and read back everywhere a plan is taken.
    write(&dir, "mine.toml", &shown.stdout.replace("gravity_m_s2 = 9.797", "gravity_m_s2 = 9.8"));
    check(&dir, &["plan", "show", "mine.toml"], 0, &["gravity_m_s2 = 9.8\n"], &[]);
    check(&dir, &["plan", "show", "tumble6", "--gravity", "9.81"], 0, &["gravity_m_s2 = 9.81\n"], &[]);
    // Errors name the file and the line and column, or the parameter.
    write(&dir, "typo.toml", &shown.stdout.replacen("\nup = \"-Y\"", "\nup = \"-Q\"", 1));
    // The line of the typo, counted in the text written (column 6 is the value's opening quote).
    let typo_line = shown.stdout.lines().position(|l| l == "up = \"-Y\"").unwrap() + 1;
    let at = format!("typo.toml: line {typo_line}, column 6");
    check(&dir, &["plan", "show", "typo.toml"], 1, &[], &[at.as_str(), "\"-Q\""]);
    write(&dir, "skew.toml", &shown.stdout.replacen("\nup = \"-Y\"", "\nup = \"-X\"", 1));
    check(&dir, &["plan", "show", "skew.toml"], 1, &[], &["skew.toml", "position 1 (1)", "not orthogonal"]);
    write(&dir, "broken.toml", "name = \"b\"\n[rig\n");
    check(&dir, &["plan", "show", "broken.toml"], 1, &[], &["broken.toml: line 2"]);
    check(&dir, &["plan", "show", "nowhere"], 1, &[], &["\"nowhere\" is neither a preset"]);
    check(&dir, &["plan", "show", "tumble6", "--gravity=-3"], 1, &[], &["invalid --gravity"]);
}

#[test]
fn imucal_files_convert_both_ways() {
    let dir = scratch("imucal");
    check(
        &dir,
        &["export", IMUCAL_CAL, "-o", "cal.json", "--imucal", "back.json"],
        0,
        &[],
        &["wrote cal.json"],
    );
    let calibration =
        accelcal::formats::calibration_json::read_calibration_json(&read(&dir, "cal.json")).unwrap();
    assert_eq!(calibration.gravity_m_s2, 9.81);
    let again = accelcal::formats::imucal_json::read_imucal_json(&read(&dir, "back.json"), 9.81).unwrap();
    for (a, b) in again.model.matrix.iter().flatten().zip(calibration.model.matrix.iter().flatten()) {
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b}");
    }
    check(&dir, &["export", IMUCAL_CAL, "--gravity", "9.80665", "-o", "g.json"], 0, &[], &[]);
    check(
        &dir,
        &["export", "cal.json", "--report", "cal.html", "--c-header", "cal.h"],
        0,
        &[],
        &["wrote cal.html"],
    );
    assert!(read(&dir, "cal.html").contains("accelcal-calibration"));
    assert!(read(&dir, "g.json").contains("\"gravity_m_s2\": 9.80665"));
}

#[test]
fn simulate_then_compensate() {
    let dir = scratch("compensate");
    let simulate =
        ["simulate", "--plan", "tumble6", "--seed", "7", "--hold", "1", "--rate", "200", "--linear"];
    let args = [&simulate[..], &["--truth", "truth.json", "-o", "run.csv"]].concat();
    check(&dir, &args, 0, &[], &["wrote run.csv", "seed 7"]);
    let log = read(&dir, "run.csv");
    assert!(log.starts_with("t,ux,uy,uz\n"), "{}", &log[..40]);
    assert!(read(&dir, "truth.json").contains("segments"));
    // The same seed gives the same file.
    check(&dir, &[&simulate[..], &["-o", "again.csv", "-q"]].concat(), 0, &[], &[]);
    assert_eq!(read(&dir, "again.csv"), log);

    // Compensating with the true sensor (written as a calibration) gives the plan's inputs back.
    let truth = accelcal::formats::truth_json::read_truth_json(&read(&dir, "truth.json")).unwrap();
    let mut calibration =
        accelcal::formats::imucal_json::read_imucal_json(&std::fs::read_to_string(IMUCAL_CAL).unwrap(), 9.81)
            .unwrap();
    calibration.model = truth.model.clone();
    write(&dir, "true.json", &accelcal::formats::calibration_json::write_calibration_json(&calibration));
    check(&dir, &["compensate", "true.json", "run.csv", "-o", "g.csv"], 0, &[], &["samples compensated"]);
    let compensated = read(&dir, "g.csv");
    assert!(compensated.starts_with("t,ax,ay,az\n"));
    let rows: Vec<Vec<f64>> =
        compensated.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), log.lines().count() - 1);
    // In the first hold (x_p: +X up) the compensated x reads about +1 g.
    let first = &truth.segments[0];
    let x: f64 = rows[first.start as usize..first.end as usize].iter().map(|r| r[1]).sum::<f64>()
        / (first.end - first.start) as f64;
    assert!((x - 1.0).abs() < 0.01, "mean x in the first hold: {x}");

    // A sample the quadratic model cannot invert is an error naming the file and the sample.
    let mut folded = calibration.clone();
    folded.model.second_order = Some([-0.01, 0.0, 0.0]);
    write(&dir, "folded.json", &accelcal::formats::calibration_json::write_calibration_json(&folded));
    let failed = check(
        &dir,
        &["compensate", "folded.json", "run.csv", "-o", "x.csv"],
        1,
        &[],
        &["run.csv: sample 1 (counting from 1), line 2: "],
    );
    assert!(failed.stderr.contains("did not converge") || failed.stderr.contains("singular"), "{failed:?}");
    // Comment, blank and header lines are counted in the line, not in the sample. The fold of
    // x = 0.02202·a − 0.01·a² + U0 is 0.0121 V above U0: x = U0 − 0.022 inverts, U0 + 0.022 does not.
    let low = truth.model.bias[0] - 0.022;
    let high = truth.model.bias[0] + 0.022;
    let rest = "2.5030,2.4872";
    write(
        &dir,
        "commented.csv",
        &format!(
            "# logger v1\n\nt,ux,uy,uz\n0.0,{low},{rest}\n# a note\n0.1,{low},{rest}\n\n0.2,{high},{rest}\n0.3,{low},{rest}\n"
        ),
    );

    // Errors name the file: a bad calibration, a malformed log line.
    write(&dir, "not-cal.json", "{\"format\": \"something-else\", \"version\": 1}");
    write(&dir, "cut.json", &read(&dir, "true.json")[..200]);
    let mut broken = log.clone();
    broken.insert_str(log.find("\n0.010000").unwrap() + 1, "0.0,1.0,zebra,2.0\n");
    write(&dir, "broken.csv", &broken);
    let refusals: [(&str, &str, &[&str], &[&str]); 7] = [
        ("folded.json", "commented.csv", &[], &["commented.csv: sample 3 (counting from 1), line 8: "]),
        ("not-cal.json", "run.csv", &[], &["not-cal.json: not an accelcal calibration"]),
        ("cut.json", "run.csv", &[], &["cut.json: line"]),
        ("true.json", "broken.csv", &[], &["broken.csv: line 4", "column 3"]),
        ("true.json", "missing.csv", &[], &["missing.csv: cannot open"]),
        ("true.json", "run.csv", &["--columns", "ux,uy"], &["columns"]),
        ("true.json", "run.csv", &["--rate", "0"], &["invalid --rate"]),
    ];
    for (calibration, log, extra, needles) in refusals {
        check(&dir, &[&["compensate", calibration, log, "-o", "x.csv"][..], extra].concat(), 1, &[], needles);
    }
    let _ = IMUCAL_SESSION;
}

/// Table 2 of Zhang et al. (2022): biases (V) and K (V/g, row = output axis).
fn table2() -> accelcal::SensorModel {
    accelcal::SensorModel::linear(
        [2.44773, 2.50304, 2.48719],
        [[0.02202, -0.00032, -0.00013], [-0.00069, 0.04365, 0.00048], [-0.00127, -0.00059, 0.04367]],
    )
}

/// A plateau table of `plan` made from `model` with per-element inputs, with n and std columns.
fn plateau_table(plan: &accelcal::Plan, model: &accelcal::SensorModel) -> String {
    let mut text = String::from("position,set_g,ux,uy,uz,n,sx,sy,sz\n");
    for position in &plan.positions {
        for &set_g in &position.steps_g {
            let u = model.output_per_element(&plan.element_inputs(position, set_g));
            text.push_str(&format!(
                "{},{set_g},{},{},{},1000,0.0002,0.0002,0.0002\n",
                position.label, u[0], u[1], u[2]
            ));
        }
    }
    text
}

/// A scratch directory for the test `name` holding `file`, a plateau table of `plan` from Table 2.
fn table_dir(name: &str, plan: &accelcal::Plan, file: &str) -> PathBuf {
    let dir = scratch(name);
    write(&dir, file, &plateau_table(plan, &table2()));
    dir
}

fn read_calibration(dir: &Path, name: &str) -> accelcal::solve::Calibration {
    accelcal::formats::calibration_json::read_calibration_json(&read(dir, name)).unwrap()
}

#[test]
fn calibrate_and_evaluate_plateau_tables() {
    let plan = accelcal::plan::centrifuge12();
    let dir = table_dir("tables", &plan, "table.csv");
    let report = check(
        &dir,
        &["calibrate", "table.csv", "--plan", "centrifuge12", "-o", "lsq.json"],
        0,
        &[
            "Biases (V)",
            "U0x",
            "Scale factors (V/g)",
            "k_xx",
            "Cross-couplings",
            "k_yx",
            "±",
            "condition number",
        ],
        &["wrote lsq.json"],
    );
    assert!(report.stdout.contains("+0.02202"), "{}", report.stdout);
    let lsq = read_calibration(&dir, "lsq.json");
    let truth = table2();
    for (a, b) in lsq.model.matrix.iter().flatten().zip(truth.matrix.iter().flatten()) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    assert_eq!(lsq.source, "table.csv");
    assert_eq!(lsq.fit.plateaus, 48);
    // --json prints exactly what -o writes.
    let json = check(
        &dir,
        &["calibrate", "table.csv", "--plan", "centrifuge12", "--json"],
        0,
        &["\"accelcal-calibration\""],
        &[],
    );
    assert_eq!(json.stdout, read(&dir, "lsq.json"));
    // The saved plateau table gives the same calibration again.
    check(
        &dir,
        &["calibrate", "table.csv", "--plan", "centrifuge12", "--save-plateaus", "saved.csv", "-q"],
        0,
        &[],
        &[],
    );
    let again = check(&dir, &["calibrate", "saved.csv", "--plan", "centrifuge12", "--json"], 0, &[], &[]);
    let again = accelcal::formats::calibration_json::read_calibration_json(&again.stdout).unwrap();
    assert_eq!(again.model, lsq.model);
    let paper = check(
        &dir,
        &["calibrate", "table.csv", "--plan", "centrifuge12", "--method", "paper", "--json", "-q"],
        0,
        &[],
        &[],
    );
    let paper = accelcal::formats::calibration_json::read_calibration_json(&paper.stdout).unwrap();
    assert_eq!(paper.method, accelcal::solve::Method::Paper);
    write(&dir, "paper.json", &accelcal::formats::calibration_json::write_calibration_json(&paper));
    check(
        &dir,
        &[
            "evaluate",
            "table.csv",
            "--plan",
            "centrifuge12",
            "lsq.json",
            "paper.json",
            "--report",
            "eval.html",
        ],
        0,
        &["[1] lsq.json", "[2] paper.json", "position", "max", "rms"],
        &["wrote eval.html"],
    );
    assert!(read(&dir, "eval.html").contains("<svg"));
    // The summary lines carry the figures of the core's evaluation.
    let plateaus =
        accelcal::formats::plateau_csv::read_plateau_csv(read(&dir, "table.csv").as_bytes(), &plan).unwrap();
    let evaluation = accelcal::evaluate::evaluate(&plan, &plateaus, &[&lsq, &paper]).unwrap();
    let printed = check(
        &dir,
        &["evaluate", "table.csv", "--plan", "centrifuge12", "lsq.json", "paper.json", "-q"],
        0,
        &[],
        &[],
    );
    for (index, summary) in evaluation.summaries.iter().enumerate() {
        let line = format!("[{}] max {:>12.6}", index + 1, summary.max[0]);
        assert!(printed.stdout.contains(&line), "{line:?} not in\n{}", printed.stdout);
        assert!(printed.stdout.contains(&format!("{:>14.6}", summary.max_active)));
    }
    check(
        &dir,
        &["calibrate", "table.csv", "--plan", "centrifuge12", "--model", "quadratic", "--json"],
        0,
        &["\"quadratic\""],
        &[],
    );

    // Bad tables name the file and line; undetermined parameters are named.
    let mut bad = plateau_table(&plan, &table2());
    bad = bad.replacen("\n2,0,", "\n2,zero,", 1);
    write(&dir, "bad.csv", &bad);
    check(&dir, &["calibrate", "bad.csv", "--plan", "centrifuge12"], 1, &[], &["bad.csv: line 6"]);
    let few: String = plateau_table(&plan, &table2()).lines().take(9).map(|l| format!("{l}\n")).collect();
    write(&dir, "few.csv", &few);
    check(
        &dir,
        &["calibrate", "few.csv", "--plan", "centrifuge12"],
        1,
        &[],
        &["few.csv", "cannot determine"],
    );
    check(&dir, &["calibrate", "table.csv", "--plan", "tumble6"], 1, &[], &["table.csv"]);
    check(
        &dir,
        &["evaluate", "table.csv", "--plan", "centrifuge12", "missing.json"],
        1,
        &[],
        &["missing.json: cannot read"],
    );
}

#[test]
fn labelled_imucal_session_matches_imucal() {
    let dir = scratch("labelled");
    let out = check(
        &dir,
        &[
            "calibrate",
            IMUCAL_SESSION,
            "--plan",
            "tumble6",
            "--gravity",
            "9.81",
            "--method",
            "ferraris",
            "--label",
            "part",
            "--columns",
            "acc_x,acc_y,acc_z",
            "--unit",
            "a.u.",
            "--json",
        ],
        0,
        &["\"ferraris\""],
        &[],
    );
    let ours = accelcal::formats::calibration_json::read_calibration_json(&out.stdout).unwrap();
    let imucal =
        accelcal::formats::imucal_json::read_imucal_json(&std::fs::read_to_string(IMUCAL_CAL).unwrap(), 9.81)
            .unwrap();
    for (a, b) in ours.model.matrix.iter().flatten().zip(imucal.model.matrix.iter().flatten()) {
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} vs {b}");
    }
    for (a, b) in ours.model.bias.iter().zip(imucal.model.bias) {
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} vs {b}");
    }
    // A label or channel column the session lacks is named in the error.
    for (label, columns, missing) in
        [("nope", "acc_x,acc_y,acc_z", "nope"), ("part", "acc_x,acc_y,acc_q", "acc_q")]
    {
        let args = ["calibrate", IMUCAL_SESSION, "--plan", "tumble6", "--label", label, "--columns", columns];
        check(&dir, &args, 1, &[], &["annotated_session.csv", missing]);
    }
}

#[test]
fn raw_logs_detect_assign_and_calibrate() {
    let dir = scratch("raw");
    check(
        &dir,
        &[
            "simulate",
            "--plan",
            "centrifuge12",
            "--seed",
            "5",
            "--rate",
            "250",
            "--truth",
            "truth.json",
            "-o",
            "run.csv",
            "-q",
        ],
        0,
        &[],
        &[],
    );
    let detected = check(
        &dir,
        &["detect", "run.csv", "--plan", "centrifuge12", "-o", "plateaus.csv"],
        0,
        &["48 of 48 steps"],
        &["wrote plateaus.csv (48 plateaus)"],
    );
    assert!(detected.stdout.contains("channels: ux, uy, uz"), "{}", detected.stdout);
    assert!(read(&dir, "plateaus.csv").starts_with("position,"));
    // The streamed, threaded path gives the plateaus of the core run on the whole file at once.
    {
        use accelcal::raw::{assign, detect, reader};
        let plan = accelcal::plan::centrifuge12();
        let bytes = std::fs::read(dir.join("run.csv")).unwrap();
        let (_, block) = reader::read_all(reader::ReadOptions::default(), &bytes).unwrap();
        let detection = detect::detect_blocks([&block], &detect::DetectOptions::default()).unwrap();
        let assignment =
            assign::assign(&plan, &detection.plateaus, &assign::AssignOptions::default()).unwrap();
        let table = accelcal::formats::plateau_csv::write_plateau_csv(&plan, &assignment.plateaus());
        assert_eq!(read(&dir, "plateaus.csv"), table);
    }
    // The plateau table and the raw log give the same calibration.
    let quadratic = |data: &'static str, out: &'static str| {
        ["calibrate", data, "--plan", "centrifuge12", "--model", "quadratic", "-o", out, "-q"]
    };
    check(&dir, &quadratic("plateaus.csv", "table.json"), 0, &[], &[]);
    check(&dir, &quadratic("run.csv", "raw.json"), 0, &["k2_x"], &[]);
    let from_table = read_calibration(&dir, "table.json");
    let from_raw = read_calibration(&dir, "raw.json");
    assert_eq!(from_table.model.bias, from_raw.model.bias);
    // Within its reported uncertainty of the simulated truth.
    let truth = accelcal::formats::truth_json::read_truth_json(&read(&dir, "truth.json")).unwrap();
    let sigma = from_raw.uncertainty.as_ref().unwrap();
    for axis in 0..3 {
        let error = (from_raw.model.bias[axis] - truth.model.bias[axis]).abs();
        assert!(error < 5.0 * sigma.bias[axis], "bias {axis}: error {error}, sigma {}", sigma.bias[axis]);
    }
    check(&dir, &["compensate", "raw.json", "run.csv", "-o", "g.csv", "-q"], 0, &[], &[]);
    // With no --model the second-order terms of the simulated sensor are found: imucal's format,
    // linear only, is refused with the reason.
    check(
        &dir,
        &["calibrate", "run.csv", "--plan", "centrifuge12", "--imucal", "im.json", "-q"],
        1,
        &[],
        &["imucal's format has no second-order terms"],
    );
    // Exports on calibrate: HTML report with plots, C header, imucal JSON (linear only).
    check(
        &dir,
        &[
            "calibrate",
            "run.csv",
            "--plan",
            "centrifuge12",
            "--model",
            "linear",
            "--report",
            "r.html",
            "--c-header",
            "cal.h",
            "--imucal",
            "im.json",
        ],
        0,
        &[],
        &["wrote r.html (HTML report)", "wrote cal.h (C header)", "wrote im.json (imucal calibration JSON)"],
    );
    let html = read(&dir, "r.html");
    assert!(
        html.contains("id=\"accelcal-calibration\"") && html.matches("<svg").count() >= 2,
        "report lacks plots"
    );
    // A raw log's report has its detection and its raw-versus-compensated plot (the core's views).
    for id in ["detection", "time-series"] {
        assert!(html.contains(&format!("<figure data-figure=\"{id}\"")), "the report lacks {id}");
    }
    assert!(read(&dir, "cal.h").contains("accelcal_compensate"));
    assert!(read(&dir, "im.json").contains("\"K_a\""));
    check(&dir, &["export", "raw.json", "--imucal", "no.json"], 1, &[], &["second-order"]);
    check(&dir, &["evaluate", "run.csv", "--plan", "centrifuge12", "raw.json", "-q"], 0, &["max"], &[]);

    check(&dir, &["simulate", "--plan", "tumble6", "--seed", "2", "-o", "tumble.csv", "-q"], 0, &[], &[]);
    check(
        &dir,
        &["calibrate", "tumble.csv", "--plan", "tumble6", "--method", "ferraris"],
        0,
        &["Biases"],
        &["6 of 6 steps"],
    );
    check(
        &dir,
        &["detect", "tumble.csv", "--plan", "tumble6", "--min-duration=-1"],
        1,
        &[],
        &["invalid --min-duration: must be in [0, 10000000] s, got -1"],
    );

    // A static log under a gravity-field plan draws no doubt; a centrifuge log under it is refused
    // (exit 1) with what was found and what to try, also with --json and -q; detect still prints
    // its report.
    let tumble = check(&dir, &["detect", "tumble.csv", "--plan", "tumble6"], 0, &[], &[]);
    assert!(!tumble.stderr.contains("warning") && !tumble.stdout.contains("warning"), "{tumble:#?}");
    let accelerated =
        "this log looks accelerated (a centrifuge run?) and plan tumble6 expects static positions";
    let refused = check(&dir, &["calibrate", "run.csv", "--plan", "tumble6"], 1, &[], &[accelerated]);
    assert!(refused.stderr.contains("try a centrifuge plan such as --plan centrifuge12"), "{refused:#?}");
    check(
        &dir,
        &["calibrate", "run.csv", "--plan", "tumble6", "--json", "-o", "no.json"],
        1,
        &[],
        &[accelerated],
    );
    assert!(!dir.join("no.json").exists(), "a refused log wrote a calibration");
    check(
        &dir,
        &["detect", "run.csv", "--plan", "tumble6"],
        1,
        &["6 of 6 steps of plan tumble6"],
        &[accelerated],
    );
    check(&dir, &["calibrate", "run.csv", "--plan", "tumble6", "-q", "--json"], 1, &[], &[accelerated]);
    // A gravity-field log under the centrifuge plan.
    let static_log = check(&dir, &["calibrate", "tumble.csv", "--plan", "centrifuge12"], 1, &[], &[]);
    assert!(
        static_log.stderr.contains("of 48 steps of centrifuge12 are missing")
            && static_log.stderr.contains("this looks like a gravity-field session; try --plan tumble6"),
        "{static_log:#?}"
    );
    // A flag that does nothing on a plateau table is refused by name.
    check(
        &dir,
        &["calibrate", "plateaus.csv", "--plan", "centrifuge12", "--rate", "100"],
        1,
        &[],
        &["--rate has no effect on a plateau table"],
    );
    let table_only = [
        "calibrate",
        "plateaus.csv",
        "--plan",
        "centrifuge12",
        "--columns",
        "ax,ay,az",
        "--min-duration",
        "2",
    ];
    check(&dir, &table_only, 1, &[], &["--columns, --min-duration have no effect on a plateau table"]);

    // A centrifuge calibration against a gravity-field one of the same sensor: simulate the tumble
    // with the centrifuge calibration as the sensor, calibrate it, evaluate both on the centrifuge log.
    check(
        &dir,
        &["simulate", "--plan", "tumble6", "--sensor", "raw.json", "--seed", "3", "-o", "same.csv", "-q"],
        0,
        &[],
        &[],
    );
    check(
        &dir,
        &["calibrate", "same.csv", "--plan", "tumble6", "--method", "ferraris", "-o", "tumble.json", "-q"],
        0,
        &[],
        &[],
    );
    let tumble_cal = read_calibration(&dir, "tumble.json");
    for axis in 0..3 {
        let (a, b) = (tumble_cal.model.matrix[axis][axis], from_raw.model.matrix[axis][axis]);
        assert!((a - b).abs() < 0.01 * b.abs(), "scale {axis}: tumble {a}, centrifuge {b}");
    }
    check(
        &dir,
        &["evaluate", "run.csv", "--plan", "centrifuge12", "raw.json", "tumble.json", "-q"],
        0,
        &["[1] raw.json", "[2] tumble.json", "[2] max"],
        &[],
    );
}

/// A number out of its flag's domain is bad input (exit 1) naming the flag as typed and the range;
/// a value that is not a number is a usage error (exit 2). Checked before any file is read.
#[test]
fn numeric_flags_are_checked_at_the_edge() {
    let plan = accelcal::plan::centrifuge12();
    let dir = table_dir("flags", &plan, "table.csv");
    write(
        &dir,
        "cal.json",
        &accelcal::formats::calibration_json::write_calibration_json(
            &accelcal::solve::calibrate(
                &plan,
                &accelcal::formats::plateau_csv::read_plateau_csv(read(&dir, "table.csv").as_bytes(), &plan)
                    .unwrap(),
                &accelcal::solve::SolveOptions::default(),
            )
            .unwrap()
            .calibration,
        ),
    );
    let calibrate = ["calibrate", "missing.csv", "--plan", "tumble6"];
    let detect = ["detect", "missing.csv", "--plan", "tumble6"];
    let simulate = ["simulate", "--plan", "tumble6", "-o", "sim.csv"];
    let compensate = ["compensate", "cal.json", "missing.csv", "-o", "out.csv"];
    let export = ["export", "cal.json", "-o", "x.json"];
    let evaluate = ["evaluate", "table.csv", "cal.json", "--plan", "centrifuge12"];
    let (rate, gravity) = (
        "invalid --rate: must be in [0.001, 1000000000] Hz, got",
        "invalid --gravity: must be in [0.1, 100] m/s², got",
    );
    let seed = format!("invalid --seed: must be an integer from 0 to {}, got", u64::MAX);
    // Each bad value, the commands that take the flag, and the start of the message.
    let bad_values: [(&[&[&str]], &str, &str, &str); 24] = [
        (&[&calibrate], "--settle", "-1", "invalid --settle: must be in [0, 10000000] s, got"),
        (&[&calibrate], "--min-duration", "-0.5", "invalid --min-duration: must be in [0, 10000000] s, got"),
        (&[&calibrate], "--noise", "-1", "invalid --noise: must be in (1e-150, 1e150], got"),
        (&[&calibrate], "--band", "0", "invalid --band: must be in (0.001, 1000000], got"),
        (&[&calibrate, &simulate, &compensate], "--rate", "-5", rate),
        (&[&calibrate], "--gravity", "-1", gravity),
        (&[&calibrate], "--gravity", "nan", "invalid --gravity: must be in [0.1, 100] m/s², got NaN"),
        (&[&calibrate], "--max-error", "0", "invalid --max-error: must be in (0, 1000] g, got"),
        (&[&calibrate], "--max-tilt", "200", "invalid --max-tilt: must be in (0, 90] degrees, got"),
        (&[&calibrate], "--max-tilt", "0", "invalid --max-tilt: must be in (0, 90] degrees, got"),
        (&[&calibrate], "--outlier-threshold", "-1", "invalid --outlier-threshold: must be ≥ 0, got"),
        (&[&detect], "--settle", "inf", "invalid --settle: must be in [0, 10000000] s, got"),
        (&[&detect], "--max-tilt", "90.5", "invalid --max-tilt"),
        (&[&detect], "--rate", "2.2e-308", rate),
        (&[&detect], "--gravity", "0.05", gravity),
        (&[&detect], "--rate", "0", rate),
        (&[&simulate], "--hold", "0", "invalid --hold: must be > 0 s, got"),
        (&[&simulate], "--noise", "-1", "invalid --noise: must be ≥ 0, got"),
        (&[&simulate], "--seed", "-1", &seed),
        (&[&simulate], "--seed", "18446744073709551616", "invalid --seed"),
        (&[&simulate], "--gravity", "1e-400", "invalid --gravity: must be in [0.1, 100] m/s², got 0"),
        (&[&compensate], "--gravity", "-2", gravity),
        (&[&export], "--gravity", "0", "invalid --gravity"),
        (&[&evaluate], "--band", "-3", "invalid --band"),
    ];
    for (commands, flag, value, message) in bad_values {
        // A message that ends at "got" goes on with the value as given.
        let message =
            if message.ends_with("got") { format!("{message} {value}") } else { message.to_string() };
        for command in commands {
            let mut args = command.to_vec();
            args.extend([flag, value]);
            check(&dir, &args, 1, &[], &[&message]);
            // The same with `--flag=value`.
            let joined = format!("{flag}={value}");
            let mut args = command.to_vec();
            args.push(&joined);
            check(&dir, &args, 1, &[], &[&message]);
        }
    }
    // Only the core knows this limit; its message is given under the flag.
    check(
        &dir,
        &[&simulate[..], &["--hold", "0.001", "--rate", "200"]].concat(),
        1,
        &[],
        &["invalid --hold: "],
    );
    for (command, flag, value) in [
        (&calibrate[..], "--noise", "abc"),
        (&calibrate, "--max-tilt", "ten"),
        (&detect, "--settle", "1s"),
        (&simulate, "--rate", "fast"),
        (&compensate, "--gravity", "g"),
    ] {
        let mut args = command.to_vec();
        args.extend([flag, value]);
        check(&dir, &args, 2, &[], &[&format!("invalid value '{value}' for '{flag}")]);
    }
}

/// Numbers in human output keep a sensible length whatever their size.
#[test]
fn extreme_numbers_print_short() {
    let dir = table_dir("extreme", &accelcal::plan::tumble6(), "tumble.csv");
    // The core bounds gravity to 0.1..100 m/s²; the refusal still writes 1e308 short.
    let report = check(
        &dir,
        &["calibrate", "tumble.csv", "--plan", "tumble6", "--gravity", "1e308"],
        1,
        &[],
        &["invalid --gravity: must be in [0.1, 100] m/s², got 1e308"],
    );
    let longest = report.stderr.lines().map(|l| l.chars().count()).max().unwrap_or(0);
    assert!(longest < 160, "a line of {longest} characters:\n{}", report.stderr);
    check(
        &dir,
        &["calibrate", "tumble.csv", "--plan", "tumble6", "--gravity", "9.80665"],
        0,
        &["g = 9.80665 m/s²"],
        &[],
    );
}

/// With no --plan the plan is recognised from the data, said on stderr and in the output, and stored
/// in the JSON; several files (FILE@PLAN) are fitted jointly with a table of σ with and without each.
#[test]
fn plans_recognised_and_joint_fits() {
    let dir = scratch("recognise");
    for (plan, seed, file) in
        [("centrifuge12", "5", "run.csv"), ("tumble6", "3", "tumble.csv"), ("free", "4", "hand.csv")]
    {
        check(
            &dir,
            &["simulate", "--plan", plan, "--seed", seed, "--rate", "250", "-o", file, "-q"],
            0,
            &[],
            &[],
        );
    }
    for (file, plan) in [("run.csv", "centrifuge12"), ("tumble.csv", "tumble6"), ("hand.csv", "free")] {
        let out = format!("{plan}.json");
        check(
            &dir,
            &["calibrate", file, "-o", &out],
            0,
            &[&format!("plan {plan} recognised: ")],
            &[&format!("{file}: plan {plan} recognised")],
        );
        let json: serde_json::Value = serde_json::from_str(&read(&dir, &out)).unwrap();
        assert_eq!(json["plan_choice"]["plan"], plan);
        assert!(json["plan_choice"]["reason"].as_str().unwrap().len() > 20);
        assert_eq!(json["plan"]["name"], plan);
    }
    // detect recognises too; an explicit plan leaves no plan_choice.
    check(&dir, &["detect", "tumble.csv"], 0, &["plan tumble6 recognised", "6 of 6 steps"], &[]);
    check(&dir, &["calibrate", "tumble.csv", "--plan", "tumble6", "-o", "given.json", "-q"], 0, &[], &[]);
    assert!(!read(&dir, "given.json").contains("plan_choice"));
    // imucal's session, unlabelled and with no plan: tumble6.
    check(
        &dir,
        &["calibrate", IMUCAL_SESSION, "--gravity", "9.81", "--unit", "a.u.", "-q"],
        0,
        &["plan tumble6 recognised", "6 more plateaus repeat them"],
        &[],
    );
    // Labelled logs and plateau tables are recognised from their labels.
    check(
        &dir,
        &["calibrate", IMUCAL_SESSION, "--label", "part", "--gravity", "9.81", "--method", "ferraris", "-q"],
        0,
        &["plan tumble6 recognised: the labels x_a, x_p"],
        &[],
    );
    check(&dir, &["detect", "run.csv", "--plan", "centrifuge12", "-o", "plateaus.csv", "-q"], 0, &[], &[]);
    check(
        &dir,
        &["calibrate", "plateaus.csv", "-q"],
        0,
        &["plan centrifuge12 recognised", "plateaus          48"],
        &[],
    );
    // A joint fit: the centrifuge with its plan, the tumble recognised.
    let joint = check(
        &dir,
        &["calibrate", "run.csv@centrifuge12", "tumble.csv", "-o", "joint.json"],
        0,
        &[
            "plan joint(centrifuge12 + tumble6)",
            "Joint fit",
            "1. alone",
            "2. tumble.csv (tumble6, 6 plateaus",
            "states g = 9.80665",
        ],
        &["tumble.csv: plan tumble6 recognised"],
    );
    let bias_row = joint.stdout.lines().find(|l| l.starts_with("U0x ")).unwrap();
    let values: Vec<f64> = bias_row.split_whitespace().skip(1).map(|v| v.parse().unwrap()).collect();
    assert!(values[0] < values[1], "{bias_row}");
    let json: serde_json::Value = serde_json::from_str(&read(&dir, "joint.json")).unwrap();
    let sources = json["sources"].as_array().unwrap();
    assert_eq!(sources.len(), 2);
    assert_eq!(sources[0]["plan"], "centrifuge12");
    assert_eq!(sources[0]["plateaus"], 48);
    assert!(sources[0]["plan_choice"].is_null());
    assert_eq!(sources[1]["plan_choice"]["plan"], "tumble6");
    assert_eq!(json["fit"]["plateaus"], 54);
    // Per-file refusals and joint refusals name the file.
    check(
        &dir,
        &["calibrate", "run.csv", "tumble.csv@centrifuge12"],
        1,
        &[],
        &["tumble.csv", "gravity-field session"],
    );
    check(&dir, &["calibrate", "run.csv", "hand.csv"], 1, &[], &["hand.csv has the free plan"]);
    check(&dir, &["calibrate", "run.csv", "tumble.csv", "--method", "paper"], 1, &[], &["uses lsq"]);
    check(&dir, &["calibrate", "run.csv@nonsense"], 1, &[], &["\"nonsense\" is neither a preset"]);
    check(&dir, &["calibrate", "missing.csv"], 1, &[], &["missing.csv"]);
    check(&dir, &["simulate", "-o", "x.csv"], 1, &[], &["needs --plan"]);
}

/// The three wrong-plan cases of a careful user: each exits 1 naming the plan, what was found and what
/// to try, and writes no calibration.
#[test]
fn logs_under_a_plan_they_do_not_fit_are_refused() {
    let dir = scratch("wrong-plans");
    check(&dir, &["simulate", "--plan", "tumble6", "--seed", "3", "-o", "tumble.csv", "-q"], 0, &[], &[]);
    check(&dir, &["simulate", "--plan", "free", "--seed", "2", "-o", "hand.csv", "-q"], 0, &[], &[]);
    // imucal's real six-position session under the centrifuge plan.
    let imucal =
        check(&dir, &["calibrate", IMUCAL_SESSION, "--plan", "centrifuge12", "-o", "a.json"], 1, &[], &[]);
    assert!(
        imucal.stderr.contains("of 48 steps of centrifuge12 are missing")
            && imucal.stderr.contains("this looks like a gravity-field session; try --plan tumble6"),
        "{imucal:#?}"
    );
    // A simulated tumble under the centrifuge plan.
    let tumble =
        check(&dir, &["calibrate", "tumble.csv", "--plan", "centrifuge12", "-o", "b.json"], 1, &[], &[]);
    assert!(tumble.stderr.contains("steps of centrifuge12 are missing"), "{tumble:#?}");
    // A hand-held session in arbitrary orientations under the six-position tumble.
    let hand = check(&dir, &["calibrate", "hand.csv", "--plan", "tumble6", "-o", "c.json"], 1, &[], &[]);
    assert!(hand.stderr.contains("plan tumble6") && hand.stderr.contains("try --plan free"), "{hand:#?}");
    for name in ["a.json", "b.json", "c.json"] {
        assert!(!dir.join(name).exists(), "{name} was written for a refused log");
    }
    // The hand-held session under its own plan calibrates.
    check(&dir, &["calibrate", "hand.csv", "--plan", "free", "-o", "d.json", "-q"], 0, &[], &[]);
}

/// A thermal calibration from tumble tables at −40, 25 and 85 °C (a bias rising 1 mV/°C): the JSON
/// is version 3 with the thermal model; compensating a log that reaches 110 °C warns with the count
/// of samples outside −40…85 °C; a log without temperatures is refused naming --temperature, which
/// then gives one.
#[test]
fn thermal_calibration_and_compensation() {
    let dir = scratch("thermal");
    let plan = accelcal::plan::tumble6();
    let mut files = Vec::new();
    // A bias rising 1 mV/°C; means of 1000 samples of σ = 1 mV.
    let bias_at = |t: f64| accelcal::SensorModel {
        bias: [2.5 + 1e-3 * (t - 25.0); 3],
        ..accelcal::SensorModel::linear([0.0; 3], [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]])
    };
    let noise = PlateauNoise { std: [1e-3; 3], count: 1000, seed: 7 };
    let temperatures = [-40.0, 25.0, 85.0];
    let all =
        noisy_plateaus_at_temperatures(&plan, bias_at, &temperatures, Physics::PerElement, &noise).unwrap();
    for t in temperatures {
        let plateaus: Vec<_> = all.iter().filter(|p| p.temperature_c == Some(t)).cloned().collect();
        let name = format!("tumble_{t}.csv");
        write(&dir, &name, &accelcal::formats::plateau_csv::write_plateau_csv(&plan, &plateaus));
        files.push(format!("{name}@tumble6"));
    }
    let mut args = vec!["calibrate"];
    args.extend(files.iter().map(String::as_str));
    args.extend(["--thermal", "--model", "linear", "-o", "cal.json", "-q"]);
    let mut bad = args.clone();
    bad.extend(["--reference-temperature", "-500"]);
    check(&dir, &bad, 1, &[], &["invalid --reference-temperature"]);
    check(&dir, &args, 0, &[], &[]);
    let json = read(&dir, "cal.json");
    assert!(json.contains("\"version\": 3") && json.contains("\"thermal\""), "{json}");
    assert!(json.contains("\"bias\": 1"), "the bias is degree 1: {json}");
    // imucal's format has no temperature terms: refused, before any file is written, on both commands.
    let refusal =
        ["--imucal: cannot write imucal's calibration JSON", "no temperature terms", "without --thermal"];
    let mut imucal = args.clone();
    imucal.extend(["--imucal", "imu.json"]);
    check(&dir, &imucal, 1, &[], &refusal);
    check(&dir, &["export", "cal.json", "--imucal", "imu.json", "--c-header", "x.h"], 1, &[], &refusal);
    assert!(!dir.join("imu.json").exists() && !dir.join("x.h").exists());
    // The C header carries the polynomials; the report and the certificate the thermal section.
    let exports =
        ["export", "cal.json", "--c-header", "cal.h", "--report", "r.html", "--certificate", "c.html", "-q"];
    check(&dir, &exports, 0, &[], &[]);
    let header = read(&dir, "cal.h");
    assert!(
        header.contains("accelcal_compensate_at(") && !header.contains("accelcal_compensate("),
        "{header}"
    );
    assert!(header.contains("Calibrated range: -40 to 85 degC"), "{header}");
    for page in ["r.html", "c.html"] {
        let html = read(&dir, page);
        assert!(html.contains("id=\"thermal-model\"") && html.contains("data-figure=\"thermal\""), "{page}");
    }
    let mut log = String::from("t,ux,uy,uz,temp\n");
    for i in 0..100 {
        let t = if i < 30 { 110.0 } else { 25.0 };
        log.push_str(&format!("{},{},2.5,2.5,{t}\n", i as f64 / 100.0, 3.0 + 1e-3 * (t - 25.0)));
    }
    write(&dir, "hot.csv", &log);
    check(
        &dir,
        &["compensate", "cal.json", "hot.csv", "-o", "out.csv"],
        0,
        &[],
        &["30 of 100 samples lie outside"],
    );
    let compensated = read(&dir, "out.csv");
    let first = compensated.lines().nth(1).unwrap();
    let ax: f64 = first.split(',').nth(1).unwrap().parse().unwrap();
    assert!((ax - 1.0).abs() < 1e-3, "{first}");
    write(&dir, "plain.csv", "t,ux,uy,uz\n0,3,2.5,2.5\n0.01,3,2.5,2.5\n");
    check(&dir, &["compensate", "cal.json", "plain.csv", "-o", "out.csv"], 1, &[], &["--temperature"]);
    check(
        &dir,
        &["compensate", "cal.json", "plain.csv", "-o", "out.csv", "--temperature", "25"],
        0,
        &[],
        &[],
    );
    // The calibration's thermal model as a simulated sensor, one temperature per position: the
    // log's temperature_c column is averaged per detected plateau.
    let steps = [15.0, 20.0, 25.0, 30.0, 35.0, 40.0];
    let simulate = [
        "simulate",
        "--plan",
        "tumble6",
        "--thermal-sensor",
        "cal.json",
        "--temperature-steps",
        "15,20,25,30,35,40",
        "--rate",
        "200",
        "-o",
        "sim.csv",
        "-q",
    ];
    check(&dir, &simulate, 0, &[], &[]);
    assert!(read(&dir, "sim.csv").starts_with("t,ux,uy,uz,temperature_c\n"));
    check(&dir, &["detect", "sim.csv", "--plan", "tumble6", "-o", "plateaus.csv", "-q"], 0, &[], &[]);
    let table =
        accelcal::formats::plateau_csv::read_plateau_csv(read(&dir, "plateaus.csv").as_bytes(), &plan)
            .unwrap();
    assert_eq!(table.len(), 6);
    for plateau in &table {
        let t = plateau.temperature_c.unwrap();
        assert!((t - steps[plateau.position]).abs() < 1e-9, "position {}: {t} °C", plateau.position);
    }
    check(
        &dir,
        &["simulate", "--plan", "tumble6", "--thermal-sensor", "cal.json", "-o", "x.csv"],
        1,
        &[],
        &["--temperature-steps"],
    );
    // A ramp: the temperature column runs linearly from the first sample's to the last's, so each
    // row's temperature follows from its time.
    let ramp =
        ["simulate", "--plan", "tumble6", "--thermal-sensor", "cal.json", "--temperature-ramp", "-10,50"];
    check(&dir, &[&ramp[..], &["--rate", "100", "-o", "ramp.csv", "-q"]].concat(), 0, &[], &[]);
    let text = read(&dir, "ramp.csv");
    let rows: Vec<[f64; 2]> = text
        .lines()
        .skip(1)
        .map(|line| {
            let fields: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
            [fields[0], fields[4]]
        })
        .collect();
    let ([t0, first], [t1, last]) = (rows[0], rows[rows.len() - 1]);
    assert!((first + 10.0).abs() < 1e-3 && (last - 50.0).abs() < 1e-3, "ramp from {first} to {last} °C");
    for [t, temperature] in &rows {
        let expected = -10.0 + 60.0 * (t - t0) / (t1 - t0);
        assert!((temperature - expected).abs() < 0.01, "at {t} s: {temperature} °C, a ramp gives {expected}");
    }
    check(&dir, &[&ramp[..6], &["-10", "-o", "x.csv"]].concat(), 1, &[], &["--temperature-ramp", "FROM,TO"]);
    check(&dir, &[&ramp[..], &["--temperature-steps", "1,2", "-o", "x.csv"]].concat(), 1, &[], &["not both"]);
}
