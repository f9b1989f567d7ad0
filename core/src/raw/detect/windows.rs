//! Windows: per-window sums and moments, filled sample by sample and closed at window boundaries.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use super::Detector;
use super::noise_floor::FLOOR_REFRESH_WINDOWS;
use crate::{Error, Result, Vec3};

/// Mean and sum of squared deviations of some samples, per channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Moments {
    pub(super) n: u64,
    pub(super) mean: Vec3,
    pub(super) m2: Vec3,
}

impl Moments {
    pub(super) const EMPTY: Moments = Moments { n: 0, mean: [0.0; 3], m2: [0.0; 3] };

    /// Chan et al.'s parallel update.
    pub(super) fn merge(&mut self, other: &Moments) {
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *other;
            return;
        }
        let n = self.n + other.n;
        let (na, nb) = (self.n as f64, other.n as f64);
        for c in 0..3 {
            let delta = other.mean[c] - self.mean[c];
            self.mean[c] += delta * nb / n as f64;
            self.m2[c] += other.m2[c] + delta * delta * na * nb / n as f64;
        }
        self.n = n;
    }
}

/// Statistics of one finished window.
#[derive(Debug, Clone, Copy)]
pub(super) struct WindowStats {
    pub(super) first: u64,
    /// One past the last sample.
    pub(super) end: u64,
    pub(super) first_time: Option<f64>,
    pub(super) last_time: Option<f64>,
    /// All samples (for starting a segment).
    pub(super) all: Moments,
    /// Samples within the band of the segment mean (when a segment was open).
    pub(super) inliers: Moments,
    pub(super) spikes: u64,
    pub(super) longest_run: usize,
    /// Σ of squared first differences over all samples, and their count.
    pub(super) diff2: Vec3,
    pub(super) diffs: u64,
    /// Σ of squared first differences between consecutive inliers, and their count.
    pub(super) inlier_diff2: Vec3,
    pub(super) inlier_diffs: u64,
}

/// Accumulators of the window being filled. Sums are relative to `reference` (the segment mean while
/// a segment is open); the inlier sums are the totals minus the outliers' share.
#[derive(Debug, Clone)]
pub(super) struct WindowAccumulator {
    pub(super) first: u64,
    pub(super) n: u64,
    pub(super) first_time: Option<f64>,
    pub(super) last_time: Option<f64>,
    pub(super) reference: Vec3,
    pub(super) sum: Vec3,
    pub(super) sum2: Vec3,
    pub(super) outlier_sum: Vec3,
    pub(super) outlier_sum2: Vec3,
    pub(super) spikes: u64,
    pub(super) longest_run: usize,
    pub(super) diff2: Vec3,
    pub(super) diffs: u64,
    /// Squared differences that touch an outlier.
    pub(super) excluded_diff2: Vec3,
    pub(super) excluded_diffs: u64,
}

impl WindowAccumulator {
    pub(super) fn new(first: u64) -> WindowAccumulator {
        WindowAccumulator {
            first,
            n: 0,
            first_time: None,
            last_time: None,
            reference: [0.0; 3],
            sum: [0.0; 3],
            sum2: [0.0; 3],
            outlier_sum: [0.0; 3],
            outlier_sum2: [0.0; 3],
            spikes: 0,
            longest_run: 0,
            diff2: [0.0; 3],
            diffs: 0,
            excluded_diff2: [0.0; 3],
            excluded_diffs: 0,
        }
    }
}

pub(super) fn moments_from_sums(n: u64, reference: Vec3, sum: Vec3, sum2: Vec3) -> Moments {
    if n == 0 {
        return Moments::EMPTY;
    }
    let nf = n as f64;
    let mut moments = Moments { n, mean: [0.0; 3], m2: [0.0; 3] };
    for c in 0..3 {
        let offset = sum[c] / nf;
        moments.mean[c] = reference[c] + offset;
        moments.m2[c] = (sum2[c] - sum[c] * offset).max(0.0);
    }
    moments
}

impl Detector {
    /// The per-sample loop: fills windows and closes them at their boundaries.
    pub(super) fn process(&mut self, channels: [&[f64]; 3], time: Option<&[f64]>) -> Result<()> {
        self.envelope.push(channels, time);
        let len = channels[0].len();
        let window = self.options.window as u64;
        let rate = self.rate_hz;
        let mut i = 0;
        while i < len {
            let room = (window - (self.next - self.window.first)) as usize;
            let take = room.min(len - i);
            self.fill_window(channels, time, rate, i, take)?;
            i += take;
            if self.next - self.window.first == window {
                self.close_window();
            }
        }
        Ok(())
    }

    pub(super) fn fill_window(
        &mut self,
        channels: [&[f64]; 3],
        time: Option<&[f64]>,
        rate: Option<f64>,
        at: usize,
        take: usize,
    ) -> Result<()> {
        let end = at + take;
        let [xs, ys, zs] = channels;
        let (xs, ys, zs) = (&xs[at..end], &ys[at..end], &zs[at..end]);
        let sample_time = |index: usize, sample: u64| match time {
            Some(t) => t.get(index).copied(),
            None => rate.map(|r| sample as f64 / r),
        };
        let w = &mut self.window;
        if w.n == 0 {
            w.first_time = sample_time(at, self.next);
            let reference = match &self.segment {
                Some(segment) => segment.running.mean,
                None => [xs[0], ys[0], zs[0]],
            };
            w.reference = reference;
        }
        let reference = w.reference;
        let band = self.band;
        let spike_run = self.options.spike_run;
        let (mut sum, mut sum2, mut diff2) = (w.sum, w.sum2, w.diff2);
        let (mut outlier_sum, mut outlier_sum2) = (w.outlier_sum, w.outlier_sum2);
        let mut excluded_diff2 = w.excluded_diff2;
        let mut excluded_diffs = w.excluded_diffs;
        let mut spikes = w.spikes;
        let mut longest_run = w.longest_run;
        let mut previous_inlier = self.previous_inlier;
        let mut run = self.current_run;
        let mut resolution = self.resolution;
        let mut previous = match self.previous {
            Some(p) => p,
            None => {
                // The first sample of the log has no difference.
                w.diffs = w.diffs.wrapping_sub(1);
                [xs[0], ys[0], zs[0]]
            }
        };
        for ((&x, &y), &z) in xs.iter().zip(ys).zip(zs) {
            let v = [x, y, z];
            let mut d = [0.0; 3];
            let mut e = [0.0; 3];
            for c in 0..3 {
                d[c] = v[c] - reference[c];
                sum[c] += d[c];
                sum2[c] += d[c] * d[c];
                e[c] = v[c] - previous[c];
                diff2[c] += e[c] * e[c];
                let step = e[c].abs();
                // A comparison, not `f64::min`, which is a libm call in WebAssembly; the same for
                // every step, NaN included (it compares false and is skipped).
                if step > 0.0 && step < resolution[c] {
                    resolution[c] = step;
                }
            }
            let inlier = d[0].abs() <= band[0] && d[1].abs() <= band[1] && d[2].abs() <= band[2];
            if inlier && previous_inlier {
                run = 0;
            } else {
                // Rare: a spike, or the sample after one.
                if inlier {
                    run = 0;
                } else {
                    for c in 0..3 {
                        outlier_sum[c] += d[c];
                        outlier_sum2[c] += d[c] * d[c];
                    }
                    spikes += 1;
                    run += 1;
                    longest_run = longest_run.max(run.min(spike_run + 1));
                }
                for c in 0..3 {
                    excluded_diff2[c] += e[c] * e[c];
                }
                excluded_diffs += 1;
            }
            previous = v;
            previous_inlier = inlier;
        }
        // A sample that is not finite makes the sums so; find it for the message.
        if !(sum.iter().chain(&sum2).all(|v| v.is_finite())) {
            for (c, values) in [xs, ys, zs].iter().enumerate() {
                if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                    return Err(Error::data(format!(
                        "sample {} of channel {} is not finite",
                        self.next + k as u64,
                        crate::AXIS_NAMES[c]
                    )));
                }
            }
            return Err(Error::data(format!("samples from {} on overflow the sums", self.next)));
        }
        w.sum = sum;
        w.sum2 = sum2;
        w.diff2 = diff2;
        w.diffs = w.diffs.wrapping_add(take as u64);
        w.outlier_sum = outlier_sum;
        w.outlier_sum2 = outlier_sum2;
        w.excluded_diff2 = excluded_diff2;
        w.excluded_diffs = excluded_diffs;
        w.spikes = spikes;
        w.longest_run = longest_run;
        w.n += take as u64;
        self.next += take as u64;
        w.last_time = sample_time(end - 1, self.next - 1);
        self.previous = Some(previous);
        self.previous_inlier = previous_inlier;
        self.current_run = run;
        self.resolution = resolution;
        Ok(())
    }

    pub(super) fn take_window(&mut self) -> WindowStats {
        let next_first = self.next;
        let w = std::mem::replace(&mut self.window, WindowAccumulator::new(next_first));
        let mut inlier_sum = [0.0; 3];
        let mut inlier_sum2 = [0.0; 3];
        let mut inlier_diff2 = [0.0; 3];
        for c in 0..3 {
            inlier_sum[c] = w.sum[c] - w.outlier_sum[c];
            inlier_sum2[c] = (w.sum2[c] - w.outlier_sum2[c]).max(0.0);
            inlier_diff2[c] = (w.diff2[c] - w.excluded_diff2[c]).max(0.0);
        }
        WindowStats {
            first: w.first,
            end: w.first + w.n,
            first_time: w.first_time,
            last_time: w.last_time,
            all: moments_from_sums(w.n, w.reference, w.sum, w.sum2),
            inliers: moments_from_sums(w.n - w.spikes, w.reference, inlier_sum, inlier_sum2),
            spikes: w.spikes,
            longest_run: w.longest_run,
            diff2: w.diff2,
            diffs: w.diffs,
            inlier_diff2,
            inlier_diffs: w.diffs.saturating_sub(w.excluded_diffs),
        }
    }

    pub(super) fn close_window(&mut self) {
        let stats = self.take_window();
        if stats.end > self.seeded_until && stats.all.n == self.options.window as u64 {
            self.add_to_histogram(stats.diff2, stats.diffs);
            let dof = (stats.all.n - 1) as f64;
            let std = stats.all.m2.map(|m2| (m2 / dof).sqrt());
            self.add_window_shape(stats.all.mean, std);
            if self.histogram_windows.is_multiple_of(FLOOR_REFRESH_WINDOWS) {
                self.refresh_floor();
            }
        }
        self.judge_window(stats);
        self.set_band();
    }
}
