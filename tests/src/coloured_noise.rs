//! An independent generator of coloured noise for static logs, written apart from the core's
//! simulator: white, first-order low-pass (AR(1)), flicker (a sum of first-order processes with
//! time constants one per octave, whose spectrum approaches 1/f between them: Keshner, "1/f noise",
//! Proc. IEEE 70, 1982) and random walk, each seeded.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use std::fmt::Write;

/// The noise of one channel: the sum of its parts, each with its standard deviations per sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoiseRecipe {
    /// White noise σ (unit).
    pub white: f64,
    /// AR(1) coefficient φ of a first-order low-pass filter applied to the white part (0 = none);
    /// the filter keeps the white part's σ: `x_k = φ·x_{k−1} + √(1 − φ²)·w_k`.
    pub low_pass: f64,
    /// Flicker noise: σ of each first-order component (unit), summed over `flicker_octaves`.
    pub flicker: f64,
    pub flicker_octaves: u32,
    /// Random walk: σ of one step (unit per sample).
    pub random_walk: f64,
}

/// A seeded stream of samples of a recipe around zero.
#[derive(Debug)]
pub struct NoiseStream {
    recipe: NoiseRecipe,
    rng: Pcg64,
    low_pass_state: f64,
    flicker_states: Vec<f64>,
    walk: f64,
}

impl NoiseStream {
    pub fn new(recipe: NoiseRecipe, seed: u64) -> NoiseStream {
        let mut rng = Pcg64::seed_from_u64(seed);
        // The filtered part starts in its stationary distribution.
        let low_pass_state = recipe.white * rng_normal(&mut rng);
        let flicker_states =
            (0..recipe.flicker_octaves).map(|_| recipe.flicker * rng_normal(&mut rng)).collect();
        NoiseStream { recipe, rng, low_pass_state, flicker_states, walk: 0.0 }
    }

    pub fn next_sample(&mut self) -> f64 {
        let r = self.recipe;
        let phi = r.low_pass;
        self.low_pass_state =
            phi * self.low_pass_state + (1.0 - phi * phi).sqrt() * r.white * rng_normal(&mut self.rng);
        let mut value = self.low_pass_state;
        for (k, state) in self.flicker_states.iter_mut().enumerate() {
            // Time constant 2^k samples.
            let a = (-1.0 / f64::from(1u32 << k.min(30))).exp();
            *state = a * *state + (1.0 - a * a).sqrt() * r.flicker * rng_normal(&mut self.rng);
            value += *state;
        }
        self.walk += r.random_walk * rng_normal(&mut self.rng);
        value + self.walk
    }

    pub fn take(&mut self, count: usize) -> Vec<f64> {
        (0..count).map(|_| self.next_sample()).collect()
    }
}

fn rng_normal(rng: &mut Pcg64) -> f64 {
    StandardNormal.sample(rng)
}

/// A static log of three channels, `t,ux,uy,uz`, at `rate_hz`, each channel a level plus its own
/// stream (seeds `seed`, `seed + 1`, `seed + 2`); also returns the samples. Values are written in
/// full (shortest round-trip) precision, so a reader gets exactly the samples returned.
pub fn static_log(
    levels: [f64; 3],
    recipes: [NoiseRecipe; 3],
    rate_hz: f64,
    count: usize,
    seed: u64,
) -> (String, [Vec<f64>; 3]) {
    let channels: [Vec<f64>; 3] = std::array::from_fn(|c| {
        let mut stream = NoiseStream::new(recipes[c], seed + c as u64);
        stream.take(count).into_iter().map(|v| levels[c] + v).collect()
    });
    let mut text = String::from("t,ux,uy,uz\n");
    for i in 0..count {
        let _ = writeln!(
            text,
            "{:?},{:?},{:?},{:?}",
            i as f64 / rate_hz,
            channels[0][i],
            channels[1][i],
            channels[2][i]
        );
    }
    (text, channels)
}
