//! The Allan deviation and noise terms against allantools (the peer: oadev for frequency data, its
//! noise identification, Greenhall's edf and the χ² interval) and against known coefficients, on static
//! records from the tests' own coloured-noise generator.

use accelcal::noise::{allan_deviation, analyse};
use accelcal_tests::allantools;
use accelcal_tests::coloured_noise::{NoiseRecipe, NoiseStream};

const RATE_HZ: f64 = 100.0;

fn recipes() -> Vec<(&'static str, NoiseRecipe)> {
    vec![
        ("white", NoiseRecipe { white: 2e-3, ..Default::default() }),
        ("white and random walk", NoiseRecipe { white: 2e-3, random_walk: 2e-5, ..Default::default() }),
        ("low-pass 0.9", NoiseRecipe { white: 2e-4, low_pass: 0.9, ..Default::default() }),
        ("flicker", NoiseRecipe { white: 1e-4, flicker: 1e-4, flicker_octaves: 14, ..Default::default() }),
    ]
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// Every τ of every recipe: the deviation to 1e-9, the noise type where allantools identifies one,
/// the edf to 1e-9 and the interval to 1e-6 (statrs's χ² quantiles against scipy's).
fn check(name: &str, samples: &[f64]) {
    let ours = allan_deviation(samples, RATE_HZ).unwrap();
    let taus: Vec<f64> = ours.points.iter().map(|p| p.tau_s).collect();
    let alphas: Vec<i32> = ours.points.iter().map(|p| p.alpha).collect();
    let request =
        serde_json::json!({ "rate": RATE_HZ, "taus": taus, "channels": [samples], "alphas": [alphas] });
    let answer = allantools::reference(&request.to_string());
    let theirs = &answer["channels"][0];
    let number = |key: &str, k: usize| theirs[key][k].as_f64().unwrap();
    assert_eq!(theirs["adev"].as_array().unwrap().len(), ours.points.len(), "{name}: τ count");
    for (k, point) in ours.points.iter().enumerate() {
        let at = format!("{name}, τ = {} s", point.tau_s);
        assert!(relative(point.tau_s, number("taus", k)) < 1e-12, "{at}: τ");
        assert!(
            relative(point.adev, number("adev", k)) < 1e-9,
            "{at}: adev {} vs {}",
            point.adev,
            number("adev", k)
        );
        if let Some(alpha) = theirs["alpha"][k].as_i64() {
            assert_eq!(i64::from(point.alpha), alpha, "{at}: noise type");
        }
        assert!(
            relative(point.edf, number("edf", k)) < 1e-9,
            "{at}: edf {} vs {}",
            point.edf,
            number("edf", k)
        );
        assert!(relative(point.adev_low, number("low", k)) < 1e-6, "{at}: low");
        assert!(relative(point.adev_high, number("high", k)) < 1e-6, "{at}: high");
    }
}

#[test]
fn matches_allantools_on_coloured_noise() {
    for (index, (name, recipe)) in recipes().into_iter().enumerate() {
        let samples = NoiseStream::new(recipe, 40 + index as u64).take(30_000);
        // A large level checks that the mean is removed as allantools removes it.
        let offset: Vec<f64> = samples.iter().map(|v| 2.5 + v).collect();
        check(name, &offset);
    }
}

/// IEEE 952 Annex C: N and K within their stated 95 % intervals in 90–99 % of seeds, on white noise plus a
/// random walk of known coefficients. The discrete random walk of step q has the Allan variance
/// q²·(m/3 + 1/(6m)) exactly, so it adds q²/(6·rate) to N².
#[test]
fn noise_terms_cover_known_coefficients() {
    let (white, step) = (2e-3, 2e-5);
    let true_n = (white * white / RATE_HZ + step * step / (6.0 * RATE_HZ)).sqrt();
    let true_k = step * RATE_HZ.sqrt();
    let seeds = 300;
    let (mut n_covered, mut k_covered) = (0, 0);
    for seed in 0..seeds {
        let recipe = NoiseRecipe { white, random_walk: step, ..Default::default() };
        let samples = NoiseStream::new(recipe, 1000 + seed).take(40_000);
        let terms = analyse(&samples, RATE_HZ).unwrap().terms;
        let n = terms.velocity_random_walk.expect("N is resolved");
        let k = terms.rate_random_walk.expect("K is resolved");
        n_covered += usize::from(n.low <= true_n && true_n <= n.high);
        k_covered += usize::from(k.low <= true_k && true_k <= k.high);
    }
    let (n_rate, k_rate) = (n_covered as f64 / seeds as f64, k_covered as f64 / seeds as f64);
    eprintln!("coverage of the 95 % intervals: N {n_rate:.3}, K {k_rate:.3}");
    assert!((0.90..=0.99).contains(&n_rate), "N covered in {n_rate}");
    assert!((0.90..=0.99).contains(&k_rate), "K covered in {k_rate}");
}
