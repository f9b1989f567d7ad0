//! Monte Carlo checks of lsq's uncertainties (issue: honest uncertainties) and of its precision
//! against the paper's closed form. 300 seeded runs of centrifuge12 with Table 2's parameters
//! (Zhang et al. 2022) as the truth; the benchmark `examples/monte_carlo.rs` runs more.

use accelcal::solve::ModelKind;
use accelcal_tests::monte_carlo::{
    MonteCarloConfig, MonteCarloReport, format_lsq_study, format_report, lsq_study,
    paper_reported_standard_deviations, run,
};
use std::sync::OnceLock;

fn report() -> &'static MonteCarloReport {
    static REPORT: OnceLock<MonteCarloReport> = OnceLock::new();
    REPORT.get_or_init(|| {
        let report = run(&MonteCarloConfig { runs: 300, ..MonteCarloConfig::default() });
        println!("{}", format_report(&report));
        report
    })
}

#[test]
fn reported_uncertainties_match_the_scatter() {
    for p in &report().parameters {
        let ratio = p.scatter_ratio();
        assert!((ratio - 1.0).abs() <= 0.15, "{}: scatter/reported = {ratio:.3}", p.name);
    }
}

#[test]
fn intervals_cover_the_truth() {
    for p in &report().parameters {
        assert!(
            (0.90..=0.99).contains(&p.lsq_coverage),
            "{}: 95% interval covers the truth in {:.1}% of runs",
            p.name,
            100.0 * p.lsq_coverage
        );
    }
}

#[test]
fn lsq_is_at_least_as_precise_as_paper() {
    for p in &report().parameters {
        // Exactly, from both estimators' linear maps under the same noise.
        assert!(
            p.lsq_exact <= p.paper_exact * (1.0 + 1e-9),
            "{}: lsq σ {:e} > paper σ {:e}",
            p.name,
            p.lsq_exact,
            p.paper_exact
        );
        // In the runs: on the scale factors the two are equally precise (lsq's extra rows have
        // inputs of 0 or −1 g on that axis), so the sample scatter gets a 3% allowance.
        assert!(
            p.lsq_scatter <= 1.03 * p.paper_scatter,
            "{}: lsq scatter {:e} > paper scatter {:e}",
            p.name,
            p.lsq_scatter,
            p.paper_scatter
        );
        let paper_ratio = p.paper_scatter / p.paper_exact;
        assert!((paper_ratio - 1.0).abs() <= 0.15, "{}: paper scatter/σ = {paper_ratio:.3}", p.name);
        // And lsq is unbiased: its mean is within 4 standard errors of the truth.
        let standard_error = p.lsq_scatter / (report().config.runs as f64).sqrt();
        assert!((p.lsq_mean - p.truth).abs() <= 4.0 * standard_error, "{}: lsq mean is biased", p.name);
    }
}

#[test]
fn paper_reports_its_propagated_uncertainty() {
    let report = report();
    let reported = paper_reported_standard_deviations(&report.config);
    for (p, sigma) in report.parameters.iter().zip(reported) {
        assert!((sigma / p.paper_exact - 1.0).abs() < 1e-6, "{}: {sigma:e} vs {:e}", p.name, p.paper_exact);
    }
}

#[test]
fn quadratic_uncertainties_are_honest_too() {
    let config = MonteCarloConfig { runs: 300, first_seed: 10_001, ..MonteCarloConfig::default() };
    let stats = lsq_study(&config, ModelKind::Quadratic);
    println!("{}", format_lsq_study(&stats, "quadratic lsq, 300 runs"));
    assert_eq!(stats.len(), 15);
    for s in &stats {
        let ratio = s.scatter / s.reported;
        assert!((ratio - 1.0).abs() <= 0.15, "{}: scatter/reported = {ratio:.3}", s.name);
        assert!((0.90..=0.99).contains(&s.coverage), "{}: coverage {:.1}%", s.name, 100.0 * s.coverage);
    }
}
