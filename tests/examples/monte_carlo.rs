//! Prints the Monte Carlo coverage table: `cargo run -p accelcal-tests --release --example monte_carlo [RUNS]`.
//!
//! Target: every parameter's 95% interval covers the truth in 93-97% of the runs.

use accelcal::solve::ModelKind;
use accelcal_tests::monte_carlo::{MonteCarloConfig, format_lsq_study, format_report, lsq_study, run};

fn main() {
    let runs = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(2000);
    let config = MonteCarloConfig { runs, ..MonteCarloConfig::default() };
    let start = std::time::Instant::now();
    let report = run(&config);
    print!("{}", format_report(&report));
    let inside = report.parameters.iter().filter(|p| (0.93..=0.97).contains(&p.lsq_coverage)).count();
    println!(
        "parameters with coverage in 93-97%: {inside} of {}; {:.1} ms per run (lsq + paper)",
        report.parameters.len(),
        start.elapsed().as_secs_f64() * 1e3 / runs.max(1) as f64
    );
    let quadratic = lsq_study(&config, ModelKind::Quadratic);
    let title = format!("lsq, quadratic model (truth: Table 2 with the paper's K2), {runs} runs");
    print!("\n{}", format_lsq_study(&quadratic, &title));
    let inside = quadratic.iter().filter(|p| (0.93..=0.97).contains(&p.coverage)).count();
    println!("parameters with coverage in 93-97%: {inside} of {}", quadratic.len());
}
