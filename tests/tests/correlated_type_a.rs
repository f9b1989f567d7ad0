//! The type A of a plateau mean under correlated noise: on tumble6 logs from the independent generator
//! (`rig_sim`) whose noise is first-order low-pass filtered (AR(1), φ = 0.9), the ±2u intervals of the
//! detected plateau means cover the true (noise-free) means in 92–98.5 % of cases with the batch-means
//! variance, where the naive s/√n covers under 70 % (metrology notes: Var(mean) ≈ σ²/n·(1 + φ)/(1 − φ)).

use accelcal::plan::tumble6;
use accelcal::session::{Session, SessionOptions};
use accelcal_tests::oracle::from_plan;
use accelcal_tests::rig_sim::{Campaign, campaign_csv, paper_rig};

#[test]
fn batch_means_cover_the_true_means() {
    let plan = tumble6();
    let (_, steps) = from_plan(&plan);
    let (mut cases, mut covered, mut naive_covered, mut batch_based) = (0usize, 0usize, 0usize, 0usize);
    for seed in 0..60 {
        let campaign = Campaign {
            rig: paper_rig(),
            steps: steps.clone(),
            noise_std: [2e-4; 3],
            noise_ar1: 0.9,
            rate_hz: 100.0,
            hold_s: 60.0,
            ..Campaign::paper(false, 5000 + seed)
        };
        let (log, truth) = campaign_csv(&campaign);
        let mut session = Session::new(plan.clone(), SessionOptions::default()).unwrap();
        session.push(log.as_bytes()).unwrap();
        let result = session.finish().unwrap();
        assert!(result.refusal().is_none(), "seed {seed}: {}", result.report());
        assert_eq!(result.plateaus.len(), 6, "seed {seed}: {}", result.report());
        for plateau in &result.plateaus {
            let hold = truth.holds.iter().find(|h| h.position == plateau.position).unwrap();
            let variance = plateau.variance_of_mean().unwrap();
            let (std, n) = (plateau.std.unwrap(), plateau.count.unwrap() as f64);
            batch_based += usize::from(plateau.uncertainty_basis() == "batch means");
            for c in 0..3 {
                let error = (plateau.mean[c] - hold.output[c]).abs();
                cases += 1;
                covered += usize::from(error <= 2.0 * variance[c].sqrt());
                naive_covered += usize::from(error <= 2.0 * std[c] / n.sqrt());
            }
        }
    }
    let rate = covered as f64 / cases as f64;
    let naive = naive_covered as f64 / cases as f64;
    eprintln!(
        "±2u coverage over {cases} plateau means: batch means {rate:.3}, s/√n {naive:.3}; {batch_based} of {} plateaus on batch means",
        cases / 3
    );
    assert_eq!(batch_based * 3, cases, "every plateau of correlated noise uses batch means");
    assert!((0.92..=0.985).contains(&rate), "batch means cover {rate}");
    assert!(naive < 0.70, "s/√n covers {naive}");
}
