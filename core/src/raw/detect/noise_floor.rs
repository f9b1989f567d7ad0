//! The noise floor: a log-spaced histogram of window noise estimates, seeded in the warm-up.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use super::Detector;
use crate::{Result, Vec3};

/// Histogram bins per octave of the noise estimates.
pub(super) const BINS_PER_OCTAVE: f64 = 16.0;
/// The histogram spans 2^-64 .. 2^64 (in the output unit).
pub(super) const HISTOGRAM_OCTAVES: f64 = 128.0;
pub(super) const HISTOGRAM_BINS: usize = (BINS_PER_OCTAVE * HISTOGRAM_OCTAVES) as usize;
/// Quantile of the window noise estimates taken as the floor.
pub(super) const FLOOR_QUANTILE: f64 = 0.2;
/// Normal quantile at `FLOOR_QUANTILE`.
pub(super) const FLOOR_QUANTILE_Z: f64 = -0.841_621_233_572_914_2;
/// The floor is refreshed every this many windows.
pub(super) const FLOOR_REFRESH_WINDOWS: u64 = 64;
/// The end trim holds at most this many windows, which bounds the memory of a huge `trim_s`.
pub(super) const MAX_TRIM_WINDOWS: u64 = 1 << 16;

pub(super) fn histogram_bin(value: f64) -> usize {
    if value > 0.0 {
        let position = (value.log2() + HISTOGRAM_OCTAVES / 2.0) * BINS_PER_OCTAVE;
        position.clamp(0.0, (HISTOGRAM_BINS - 1) as f64) as usize
    } else {
        0
    }
}

pub(super) fn bin_value(position: f64) -> f64 {
    (position / BINS_PER_OCTAVE - HISTOGRAM_OCTAVES / 2.0).exp2()
}

impl Detector {
    /// Seeds the rate and the noise floor from the buffered samples, then replays them.
    pub(super) fn end_warmup(&mut self) -> Result<()> {
        let Some(buffer) = self.warmup.take() else {
            return Ok(());
        };
        let n = buffer.len();
        let has_time = buffer.time_s.len() == n && n > 1;
        if self.rate_hz.is_none() && has_time {
            let span = buffer.time_s[n - 1] - buffer.time_s[0];
            if span.is_finite() && span > 0.0 {
                self.rate_hz = Some((n - 1) as f64 / span);
            }
        }
        let window = self.options.window;
        match self.rate_hz {
            Some(rate) => {
                let min = (self.options.min_duration_s * rate).round() as u64;
                self.min_samples = self.options.min_samples.max(min).max(2);
                let trim = (self.options.trim_s * rate).ceil() as u64;
                self.trim_windows = trim.div_ceil(window as u64).min(MAX_TRIM_WINDOWS);
            }
            None => {
                self.min_samples = self.options.min_samples.max(2);
                self.trim_windows = 1;
            }
        }
        // Seed the histogram with the buffer's full windows.
        for start in (0..n).step_by(window) {
            let end = (start + window).min(n);
            if end - start < window {
                break;
            }
            let mut diff2 = [0.0; 3];
            for c in 0..3 {
                let values = &buffer.channels[c][start..end];
                for pair in values.windows(2) {
                    let d = pair[1] - pair[0];
                    diff2[c] += d * d;
                    if d != 0.0 {
                        self.resolution[c] = self.resolution[c].min(d.abs());
                    }
                }
            }
            self.add_to_histogram(diff2, (window - 1) as u64);
        }
        self.seeded_until = (n / window * window) as u64;
        self.refresh_floor();
        let channels = [&buffer.channels[0][..], &buffer.channels[1][..], &buffer.channels[2][..]];
        let time = if has_time { Some(buffer.time_s.as_slice()) } else { None };
        self.process(channels, time)
    }

    pub(super) fn add_to_histogram(&mut self, diff2: Vec3, diffs: u64) {
        if diffs == 0 {
            return;
        }
        for c in 0..3 {
            let sigma = (diff2[c] / (2.0 * diffs as f64)).sqrt();
            self.histogram[c][histogram_bin(sigma)] += 1;
        }
        self.histogram_windows += 1;
    }

    /// Recomputes the floor from the histogram (unless the noise was given).
    pub(super) fn refresh_floor(&mut self) {
        if self.options.noise.is_some() || self.histogram_windows == 0 {
            return;
        }
        let dof = (self.options.window - 1) as f64;
        // Wilson–Hilferty: quantile of s/σ for a χ² with `dof` degrees of freedom.
        let a = 2.0 / (9.0 * dof);
        let quantile_ratio = (1.0 - a + FLOOR_QUANTILE_Z * a.sqrt()).powi(3).sqrt();
        let target = FLOOR_QUANTILE * self.histogram_windows as f64;
        for c in 0..3 {
            let mut cumulative = 0.0;
            let mut value = 0.0;
            for (bin, &count) in self.histogram[c].iter().enumerate() {
                let next = cumulative + count as f64;
                if next >= target && count > 0 {
                    let fraction = ((target - cumulative) / count as f64).clamp(0.0, 1.0);
                    value = if bin == 0 { 0.0 } else { bin_value(bin as f64 + fraction) };
                    break;
                }
                cumulative = next;
            }
            let resolution = if self.resolution[c].is_finite() { self.resolution[c] } else { 0.0 };
            // A quantised channel cannot resolve less than about half a step of noise.
            let estimate = (value / quantile_ratio).max(0.5 * resolution);
            self.floor[c] = if estimate > 0.0 { estimate } else { f64::MIN_POSITIVE };
        }
    }
}
