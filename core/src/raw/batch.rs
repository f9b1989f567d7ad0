//! Batch means: the variance of a plateau's mean that holds for correlated noise, in bounded memory.
//!
//! The samples arrive in chunks (a detector window, a run of labelled samples), each as its count and
//! mean. Chunks fill batches of a target size; when `MAX_BATCHES` are full, neighbours merge in pairs
//! and the size doubles, so a plateau of any length ends with 16 to 31 full batches (fewer when short) and at most
//! `MAX_BATCHES + 1` numbers per channel are held. The variance of the mean is then
//! `b/(b−1)·Σ (n_i/N)²·(m_i − m̄)²` (for equal batches `s²(batch means)/b`), which for white noise
//! is `σ²/n` and for correlated noise counts the correlation within each batch (metrology notes,
//! "Batch means"; Law and Kelton, Simulation Modeling and Analysis, §9.5.3).
//!
//! Rule: the batch estimate replaces `s²/n` (never going below it) when there are at least `MIN_BATCHES` batches and its
//! ratio to `s²/n` exceeds the 95 % quantile of `χ²_{b−1}/(b−1)`, the largest ratio white noise gives
//! in 19 of 20 plateaus. Otherwise the noise is taken as white, and the plain `s²/n` stays.

use crate::Vec3;

/// Full batches at which neighbours merge.
const MAX_BATCHES: usize = 32;
/// Fewest batches the estimate needs.
pub const MIN_BATCHES: usize = 10;

/// Batch sums of one plateau.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BatchMeans {
    /// Samples per full batch (at least; chunks are not split).
    size: u64,
    /// Full batches: count and sum relative to `reference`.
    full: Vec<(u64, Vec3)>,
    open: (u64, Vec3),
    reference: Option<Vec3>,
    /// Samples of the first chunk: the initial batch size.
    chunk: u64,
}

impl BatchMeans {
    /// Adds `count` samples whose mean is `mean`.
    pub fn push(&mut self, count: u64, mean: Vec3) {
        if count == 0 || !mean.iter().all(|v| v.is_finite()) {
            return;
        }
        let reference = *self.reference.get_or_insert(mean);
        if self.size == 0 {
            self.size = count;
            self.chunk = count;
        }
        let n = count as f64;
        self.open.0 += count;
        for c in 0..3 {
            self.open.1[c] += (mean[c] - reference[c]) * n;
        }
        if self.open.0 >= self.size {
            self.full.push(std::mem::take(&mut self.open));
            if self.full.len() >= MAX_BATCHES {
                self.full = self
                    .full
                    .chunks(2)
                    .map(|pair| {
                        let mut merged = pair[0];
                        if let Some(second) = pair.get(1) {
                            merged.0 += second.0;
                            for c in 0..3 {
                                merged.1[c] += second.1[c];
                            }
                        }
                        merged
                    })
                    .collect();
                self.size *= 2;
            }
        }
    }

    /// Full batches so far (an open batch of at least half the size counts at the end).
    pub fn batches(&self) -> usize {
        self.full.len() + usize::from(self.open.0 * 2 >= self.size && self.open.0 > 0)
    }

    /// The variance of the overall mean per channel from the batches, or `None` with fewer than
    /// `MIN_BATCHES`.
    pub fn variance_of_mean(&self) -> Option<Vec3> {
        let mut batches = self.full.clone();
        if self.open.0 > 0 {
            if self.open.0 * 2 >= self.size || batches.is_empty() {
                batches.push(self.open);
            } else if let Some(last) = batches.last_mut() {
                last.0 += self.open.0;
                for c in 0..3 {
                    last.1[c] += self.open.1[c];
                }
            }
        }
        let b = batches.len();
        if b < MIN_BATCHES {
            return None;
        }
        let total: u64 = batches.iter().map(|(n, _)| n).sum();
        let total = total as f64;
        let mut variance = [0.0; 3];
        for c in 0..3 {
            let mean = batches.iter().map(|(_, s)| s[c]).sum::<f64>() / total;
            let sum: f64 = batches
                .iter()
                .map(|&(n, s)| {
                    let weight = n as f64 / total;
                    let deviation = s[c] / n as f64 - mean;
                    weight * weight * deviation * deviation
                })
                .sum();
            variance[c] = sum * b as f64 / (b - 1) as f64;
        }
        variance.iter().all(|v| v.is_finite()).then_some(variance)
    }

    /// The rule above: the batch variance of the mean when the batches show correlation, else `None`.
    pub fn chosen_variance(&self, std: Vec3, count: u64) -> Option<Vec3> {
        let batch = self.variance_of_mean()?;
        let b = self.batches().max(MIN_BATCHES);
        let threshold = white_ratio_95(b - 1);
        let n = count.max(1) as f64;
        let correlated = (0..3).any(|c| {
            let naive = std[c] * std[c] / n;
            naive > 0.0 && batch[c] / naive > threshold
        });
        correlated.then(|| std::array::from_fn(|c| batch[c].max(std[c] * std[c] / n)))
    }
}

/// The 95 % quantile of χ²_dof/dof (statrs).
fn white_ratio_95(dof: usize) -> f64 {
    let q = crate::noise::allan::chi_squared_quantile(dof as f64, 0.95) / dof as f64;
    if q.is_finite() { q } else { f64::MAX }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_batches_merge_and_equal_batches_give_the_spread_over_b() {
        let mut batches = BatchMeans::default();
        // 40 chunks of 32 samples alternating ±1: merged into pairs, every batch mean is 0.
        for k in 0..40 {
            let v = if k % 2 == 0 { 1.0 } else { -1.0 };
            batches.push(32, [v, 0.0, 2.0 * v]);
        }
        assert!(batches.batches() >= MIN_BATCHES && batches.batches() < MAX_BATCHES);
        let variance = batches.variance_of_mean().unwrap();
        assert!(variance.iter().all(|v| v.abs() < 1e-24), "{variance:?}");
        // 12 chunks with means 0..11: s² of 0..11 is 13, over 12 batches 13/12.
        let mut ramp = BatchMeans::default();
        for k in 0..12 {
            ramp.push(10, [k as f64; 3]);
        }
        let variance = ramp.variance_of_mean().unwrap();
        assert!((variance[0] - 13.0 / 12.0).abs() < 1e-12, "{variance:?}");
        assert!(BatchMeans::default().variance_of_mean().is_none());
    }
}
