//! Prints the GUM Monte Carlo coverage table (JCGM 101) of the uncertainty budget:
//! `cargo run -p accelcal-tests --release --example coverage [RUNS] [lsq|paper] [linear|quadratic] [FIRST_SEED]`.
//!
//! Target (issue 9): at k = 2 every parameter's interval covers the truth in 93-97% of 1000+ runs,
//! and the budget's u is within 10% of the Monte Carlo scatter.

use accelcal::solve::{Method, ModelKind};
use accelcal_tests::gum::{CoverageConfig, coverage_study, format_coverage};

fn main() {
    let mut args = std::env::args().skip(1);
    let runs = args.next().and_then(|a| a.parse().ok()).unwrap_or(1000);
    let method = args.next().and_then(|a| Method::parse(&a)).unwrap_or(Method::Lsq);
    let model = args.next().and_then(|a| ModelKind::parse(&a)).unwrap_or(ModelKind::Linear);
    let first_seed = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let config = CoverageConfig { runs, method, model, first_seed, ..CoverageConfig::default() };
    let start = std::time::Instant::now();
    let rows = coverage_study(&config);
    print!("{}", format_coverage(&rows, &config));
    let inside = rows.iter().filter(|r| (0.93..=0.97).contains(&r.coverage)).count();
    let close = rows.iter().filter(|r| (r.ratio() - 1.0).abs() <= 0.10).count();
    println!(
        "coverage in 93-97%: {inside} of {}; u within 10% of the scatter: {close} of {}; {:.1} ms per run",
        rows.len(),
        rows.len(),
        start.elapsed().as_secs_f64() * 1e3 / runs.max(1) as f64
    );
}
