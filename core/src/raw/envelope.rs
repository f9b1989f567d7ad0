//! A min/max envelope of each channel in a bounded number of buckets, for plots of whole logs.
//!
//! The length of the log is not known in advance: buckets start one sample wide, and whenever they
//! are all used, neighbours are merged in pairs and the width doubles. Bucket edges sit at multiples of
//! the width from sample 0, so the envelope never depends on how the samples were cut into blocks. At
//! the end there are between half the capacity and the capacity of buckets (or one per sample for short
//! logs).

use crate::Vec3;

/// Default capacity: about two thousand buckets.
pub const DEFAULT_BUCKETS: usize = 2000;

/// One bucket: the samples `start..end` and the extremes of each channel over them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bucket {
    pub start: u64,
    pub end: u64,
    /// Time of the first and last sample, when known.
    pub start_time_s: Option<f64>,
    pub end_time_s: Option<f64>,
    pub min: Vec3,
    pub max: Vec3,
}

impl Bucket {
    fn merge(&mut self, other: &Bucket) {
        self.end = other.end;
        self.end_time_s = other.end_time_s;
        for c in 0..3 {
            self.min[c] = self.min[c].min(other.min[c]);
            self.max[c] = self.max[c].max(other.max[c]);
        }
    }
}

/// Minimum and maximum of a non-empty slice, in a form the compiler vectorises.
fn extremes(values: &[f64]) -> (f64, f64) {
    let mut lo = [f64::INFINITY; 4];
    let mut hi = [f64::NEG_INFINITY; 4];
    let mut chunks = values.chunks_exact(4);
    for chunk in &mut chunks {
        for k in 0..4 {
            lo[k] = if chunk[k] < lo[k] { chunk[k] } else { lo[k] };
            hi[k] = if chunk[k] > hi[k] { chunk[k] } else { hi[k] };
        }
    }
    for &v in chunks.remainder() {
        lo[0] = if v < lo[0] { v } else { lo[0] };
        hi[0] = if v > hi[0] { v } else { hi[0] };
    }
    (lo[0].min(lo[1]).min(lo[2].min(lo[3])), hi[0].max(hi[1]).max(hi[2].max(hi[3])))
}

/// The streaming envelope builder and its result.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    capacity: usize,
    /// Samples per bucket (a power of two).
    width: u64,
    buckets: Vec<Bucket>,
    samples: u64,
}

impl Default for Envelope {
    fn default() -> Envelope {
        Envelope::new(DEFAULT_BUCKETS)
    }
}

impl Envelope {
    /// An empty envelope with room for `capacity` buckets (at least 2).
    pub fn new(capacity: usize) -> Envelope {
        let capacity = capacity.max(2);
        Envelope { capacity, width: 1, buckets: Vec::with_capacity(capacity), samples: 0 }
    }

    pub fn buckets(&self) -> &[Bucket] {
        &self.buckets
    }

    /// Samples per bucket.
    pub fn width(&self) -> u64 {
        self.width
    }

    /// Samples seen.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Adds consecutive samples: `channels[c][i]`, with times when `time_s` has the same length.
    pub fn push(&mut self, channels: [&[f64]; 3], time_s: Option<&[f64]>) {
        let len = channels[0].len().min(channels[1].len()).min(channels[2].len());
        let mut i = 0;
        while i < len {
            let bucket_index = self.samples / self.width;
            let bucket_end = (bucket_index + 1) * self.width;
            let take = ((bucket_end - self.samples) as usize).min(len - i);
            let mut min = [f64::INFINITY; 3];
            let mut max = [f64::NEG_INFINITY; 3];
            for c in 0..3 {
                (min[c], max[c]) = extremes(&channels[c][i..i + take]);
            }
            let first_time = time_s.and_then(|t| t.get(i).copied());
            let last_time = time_s.and_then(|t| t.get(i + take - 1).copied());
            let start = self.samples;
            let end = self.samples + take as u64;
            let bucket = Bucket { start, end, start_time_s: first_time, end_time_s: last_time, min, max };
            match self.buckets.last_mut() {
                Some(last) if last.end == start && !start.is_multiple_of(self.width) => last.merge(&bucket),
                _ => {
                    if self.buckets.len() == self.capacity {
                        self.halve();
                    }
                    // After halving the new samples may continue the last (now wider) bucket.
                    match self.buckets.last_mut() {
                        Some(last) if !start.is_multiple_of(self.width) => last.merge(&bucket),
                        _ => self.buckets.push(bucket),
                    }
                }
            }
            self.samples = end;
            i += take;
        }
    }

    /// Merges neighbouring buckets in pairs and doubles the width.
    fn halve(&mut self) {
        let mut merged = Vec::with_capacity(self.capacity);
        for pair in self.buckets.chunks(2) {
            let mut bucket = pair[0];
            if let Some(second) = pair.get(1) {
                bucket.merge(second);
            }
            merged.push(bucket);
        }
        self.buckets = merged;
        self.width *= 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn build(values: &[f64], block: usize, capacity: usize) -> Envelope {
        let mut envelope = Envelope::new(capacity);
        for chunk in values.chunks(block) {
            let times: Vec<f64> = (0..chunk.len()).map(|i| (envelope.samples() + i as u64) as f64).collect();
            envelope.push([chunk, chunk, chunk], Some(&times));
        }
        envelope
    }

    #[test]
    fn bounded_and_independent_of_blocks() {
        let values: Vec<f64> = (0..10_007).map(|i| ((i * 7919) % 1000) as f64).collect();
        let a = build(&values, 1, 100);
        let b = build(&values, 333, 100);
        assert_eq!(a, b);
        assert!(a.buckets().len() <= 100 && a.buckets().len() >= 50);
        let mut next = 0;
        for bucket in a.buckets() {
            assert_eq!(bucket.start, next);
            next = bucket.end;
            let slice = &values[bucket.start as usize..bucket.end as usize];
            let max = slice.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(bucket.max[1], max);
            assert_eq!(bucket.start_time_s, Some(bucket.start as f64));
            assert_eq!(bucket.end_time_s, Some((bucket.end - 1) as f64));
        }
        assert_eq!(next, values.len() as u64);
    }
}
