//! End-to-end checks of the exporters: the C header compiles with gcc and computes what the core
//! computes; the plots and the report are written under the target directory for people to look at.

use accelcal::export::c_header::{parse_array, write_c_header};
use accelcal::export::html_report::{Report, extract_calibration_json, html_report};
use accelcal::export::svg::{self, ErrorComparison, ErrorRow, PlotSize};
use accelcal::formats::calibration_json::{read_calibration_json, write_calibration_json};
use accelcal::formats::permalink::{decode_permalink, encode_permalink};
use accelcal::plan::centrifuge12;
use accelcal::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_from_model, table2_model};
use accelcal::solve::{Calibration, FitSummary, Method, Uncertainty};
use accelcal::{Plateau, SensorModel, Vec3};
use std::path::{Path, PathBuf};

/// The paper's centrifuge calibration (Zhang et al. 2022, Table 2) with its second-order terms.
fn paper_calibration() -> Calibration {
    let mut model = table2_model();
    model.second_order = Some([0.0000010, 0.0000039, 0.00000057]);
    let uncertainty =
        Uncertainty { bias: [1.2e-5; 3], matrix: [[2.5e-6; 3]; 3], second_order: Some([4e-8; 3]) };
    let fit = FitSummary {
        residual_rms: 3.1e-5,
        chi2_dof: Some(1.02),
        condition: 2.03,
        plateaus: 48,
        ..FitSummary::default()
    };
    Calibration {
        uncertainty: Some(uncertainty),
        fit,
        ..Calibration::new(Method::Lsq, model, centrifuge12(), "V", "simulated from Table 2")
    }
}

fn plateaus(model: &SensorModel) -> Vec<Plateau> {
    let noise = PlateauNoise { std: [1e-3; 3], count: 2000, seed: 2022 };
    noisy_plateaus_from_model(&centrifuge12(), model, Physics::PerElement, &noise).unwrap()
}

fn output_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Inputs (g) that the C program compensates: the paper's Table 1 inputs along each axis, and a few
/// mixed ones up to 100 g.
const INPUTS: [Vec3; 6] = [
    [27.78, -1.0, 0.0],
    [-32.22, 0.0, 1.0],
    [0.0, 30.36, -1.0],
    [1.0, 0.0, -29.64],
    [100.0, -100.0, 100.0],
    [0.0, 0.0, 0.0],
];

fn check_c_header(calibration: &Calibration, name: &str) {
    let header = write_c_header(calibration).unwrap();
    let dir = output_dir("c_header");
    std::fs::write(dir.join(format!("{name}.h")), &header).unwrap();
    let model = &calibration.model;
    let outputs: Vec<Vec3> = INPUTS.iter().map(|&a| model.output(a)).collect();
    let mut program = format!("#include <stdio.h>\n#include \"{name}.h\"\n\nint main(void)\n{{\n");
    program.push_str("    static const double u[][3] = {\n");
    for u in &outputs {
        program.push_str(&format!("        {{ {:e}, {:e}, {:e} }},\n", u[0], u[1], u[2]));
    }
    program.push_str("    };\n    int k, i, j;\n");
    program.push_str("    for (i = 0; i < 3; ++i) printf(\"bias %.17g\\n\", accelcal_bias[i]);\n");
    program.push_str(
        "    for (i = 0; i < 3; ++i) for (j = 0; j < 3; ++j) printf(\"inverse %.17g\\n\", accelcal_inverse[i][j]);\n",
    );
    program.push_str("    for (k = 0; k < (int)(sizeof u / sizeof u[0]); ++k) {\n");
    program.push_str("        double a[3];\n        accelcal_compensate(u[k], a);\n");
    program
        .push_str("        printf(\"a %.17g %.17g %.17g\\n\", a[0], a[1], a[2]);\n    }\n    return 0;\n}\n");
    let text = accelcal_tests::c_program::compile_and_run(&dir, name, &program);
    let values = |tag: &str| -> Vec<f64> {
        text.lines()
            .filter_map(|line| line.strip_prefix(tag))
            .flat_map(|rest| rest.split_whitespace().map(|v| v.parse::<f64>().unwrap()))
            .collect()
    };
    // The numbers C read are the numbers Rust wrote, bit for bit.
    let bias = values("bias ");
    assert_eq!(bias.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), model.bias.map(f64::to_bits).to_vec());
    let inverse = model.inverse_matrix().unwrap();
    let c_inverse = values("inverse ");
    for (c, rust) in c_inverse.iter().zip(inverse.as_flattened()) {
        assert_eq!(c.to_bits(), rust.to_bits(), "{c} vs {rust}");
    }
    assert_eq!(parse_array(&header, "accelcal_bias").unwrap(), model.bias.to_vec());
    // C's compensation agrees with the core's and recovers the input.
    let compensated = values("a ");
    assert_eq!(compensated.len(), 3 * INPUTS.len());
    for (k, input) in INPUTS.iter().enumerate() {
        let rust = model.compensate(outputs[k]).unwrap();
        for axis in 0..3 {
            let c = compensated[3 * k + axis];
            assert!(
                (c - rust[axis]).abs() < 1e-11,
                "{name} input {k} axis {axis}: C {c}, Rust {}",
                rust[axis]
            );
            assert!(
                (c - input[axis]).abs() < 1e-10,
                "{name} input {k} axis {axis}: C {c}, truth {}",
                input[axis]
            );
        }
    }
}

#[test]
fn c_header_compiles_and_compensates_like_the_core() {
    let calibration = paper_calibration();
    check_c_header(&calibration, "quadratic");
    let mut linear = calibration.clone();
    linear.model.second_order = None;
    check_c_header(&linear, "linear");
}

#[test]
fn report_and_plots_are_written_and_read_back() {
    let calibration = paper_calibration();
    let plateaus = plateaus(&calibration.model);
    let dir = output_dir("export");
    let size = PlotSize::default();
    let plan = &calibration.plan;
    // Drawn at the size the figure list gives the report's fit figure.
    let fit_size = accelcal::export::figures::FigureKind::Fit.size();
    let fit = svg::output_vs_input(plan, &plateaus, &calibration, None, fit_size).unwrap();
    std::fs::write(dir.join("output_vs_input.svg"), &fit).unwrap();
    // Zhang et al. (2022), Table 4, the x rows.
    let comparison = ErrorComparison {
        calibrations: vec!["gravity field".to_string(), "centrifuge".to_string()],
        rows: [(27.78, 0.123, 0.021), (18.52, 0.074, 0.002), (9.26, 0.023, 0.014), (-10.74, 0.025, 0.005)]
            .iter()
            .map(|&(input_g, gravity, centrifuge)| ErrorRow {
                axis: 0,
                input_g,
                abs_error_g: vec![gravity, centrifuge],
            })
            .collect(),
    };
    let bars = svg::error_comparison(&comparison, size).unwrap();
    std::fs::write(dir.join("error_comparison.svg"), &bars).unwrap();
    let files = vec!["run-07.csv".to_string()];
    let report = Report {
        plateaus: &plateaus,
        files: &files,
        comparison: Some(&comparison),
        ..Report::new(&calibration)
    };
    let html = html_report(&report).unwrap();
    std::fs::write(dir.join("report.html"), &html).unwrap();
    assert!(html.contains(&fit.trim()[..200]), "the report embeds the same fit plot");
    let back = read_calibration_json(extract_calibration_json(&html).unwrap()).unwrap();
    assert_eq!(write_calibration_json(&back), write_calibration_json(&calibration));
    let link = encode_permalink(&calibration);
    std::fs::write(dir.join("permalink.txt"), &link).unwrap();
    assert_eq!(decode_permalink(&link).unwrap(), calibration);
    println!("permalink of a centrifuge12 calibration: {} bytes; report: {} bytes", link.len(), html.len());
}

/// A whole campaign: simulated log, detection, assignment, the lsq fit, evaluation against the
/// gravity-field parameters; every plot and the report are written for people to look at.
#[test]
fn a_simulated_campaign_exports_everything() {
    use accelcal::evaluate::evaluate;
    use accelcal::export::svg::{EnvelopeTrace, TimeSeries};
    use accelcal::raw::assign::{AssignOptions, assign};
    use accelcal::raw::detect::{DetectOptions, detect_blocks};
    use accelcal::simulate::plateaus::table3_model;
    use accelcal::simulate::{Simulation, SimulationConfig};
    use accelcal::solve::{ModelKind, SolveOptions, calibrate};

    let plan = centrifuge12();
    let config = SimulationConfig::default();
    let mut simulation = Simulation::new(&plan, &config).unwrap();
    let mut blocks = Vec::new();
    while let Some(block) = simulation.next_block(65536) {
        blocks.push(block);
    }
    let detection = detect_blocks(blocks.iter(), &DetectOptions::default()).unwrap();
    let assignment = assign(&plan, &detection.plateaus, &AssignOptions::default()).unwrap();
    let plateaus = assignment.plateaus();
    let options = SolveOptions {
        model: accelcal::solve::ModelChoice::Fixed(ModelKind::Quadratic),
        source: "simulated <campaign>.csv".to_string(),
        ..SolveOptions::default()
    };
    let solution = calibrate(&plan, &plateaus, &options).unwrap();
    let mut gravity = solution.calibration.clone();
    gravity.model = table3_model();
    gravity.source = "Table 3".to_string();
    let evaluation = evaluate(&plan, &plateaus, &[&gravity, &solution.calibration]).unwrap();
    let names = vec!["gravity field (Table 3)".to_string(), "centrifuge (lsq)".to_string()];
    let comparison = ErrorComparison::from_evaluation(&evaluation, &names).unwrap();
    let trace =
        EnvelopeTrace::from_detection(&detection.envelope, &detection.plateaus, Some(&assignment), "V");
    let series = TimeSeries::from_block(&blocks[0], &solution.calibration).unwrap();

    let dir = output_dir("campaign");
    let size = PlotSize::default();
    let calibration = &solution.calibration;
    let plots = [
        (
            "output_vs_input",
            svg::output_vs_input(&plan, &plateaus, calibration, Some(&solution.residuals), size),
        ),
        ("residual_per_plateau", svg::residual_per_plateau(&plan, &plateaus, &solution.residuals, "V", size)),
        ("envelope", svg::envelope(&trace, size)),
        ("raw_vs_compensated", svg::raw_vs_compensated(&series, size)),
        ("error_comparison", svg::error_comparison(&comparison, size)),
    ];
    for (name, svg) in plots {
        let svg = svg.unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!svg.contains("NaN"), "{name}");
        std::fs::write(dir.join(format!("{name}.svg")), svg).unwrap();
    }
    // Every step of the plan was found and is labelled in the envelope.
    assert_eq!(assignment.missing().count(), 0);
    assert!(trace.marks.iter().filter(|m| m.assigned).count() >= plan.step_count());
    let files = vec!["simulated <campaign>.csv".to_string()];
    let report = Report {
        plateaus: &plateaus,
        residuals: Some(&solution.residuals),
        warnings: &solution.warnings,
        files: &files,
        comparison: Some(&comparison),
        envelope: Some(&trace),
        time_series: Some(&series),
        ..Report::new(calibration)
    };
    let html = html_report(&report).unwrap();
    assert!(!html.contains("<campaign>"), "user text reached the page unescaped");
    std::fs::write(dir.join("report.html"), &html).unwrap();
    let back = read_calibration_json(extract_calibration_json(&html).unwrap()).unwrap();
    assert_eq!(&back, calibration);
    std::fs::write(dir.join("calibration.h"), write_c_header(calibration).unwrap()).unwrap();
    assert_eq!(&decode_permalink(&encode_permalink(calibration)).unwrap(), calibration);
}
