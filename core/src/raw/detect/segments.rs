//! Segments: windows grown into plateaus, with spike tolerance and the end trims.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use super::windows::{Moments, WindowStats};
use super::{DetectedPlateau, Detector};
use crate::Vec3;
use std::collections::VecDeque;

/// A window may start a segment when its standard deviation is at most this times its difference noise.
pub(super) const STATIONARY_RATIO: f64 = 1.5;

/// The segment being grown.
#[derive(Debug, Clone)]
pub(super) struct OpenSegment {
    /// Running mean of every accepted window (used for the tests).
    pub(super) running: Moments,
    /// Accepted windows so far.
    pub(super) windows: u64,
    /// The most recent accepted windows, not yet committed (the end trim).
    pub(super) recent: VecDeque<WindowStats>,
    /// Committed windows: past the start trim, before the end trim.
    pub(super) kept: Moments,
    pub(super) kept_first: Option<(u64, Option<f64>)>,
    pub(super) kept_last: Option<(u64, Option<f64>)>,
    pub(super) kept_spikes: u64,
    pub(super) kept_inlier_diff2: Vec3,
    pub(super) kept_inlier_diffs: u64,
    /// Batch sums of the kept windows, for the variance of the mean.
    pub(super) kept_batches: crate::raw::batch::BatchMeans,
    /// Own difference noise over all accepted windows.
    pub(super) own_diff2: Vec3,
    pub(super) own_diffs: u64,
    /// Failing windows in a row.
    pub(super) failures: usize,
}

impl Detector {
    /// Noise used for the tests of the open segment, per sample: for the band and for the window-mean
    /// test. Each is its floor, or the segment's own difference noise scaled by the floor's ratio to the
    /// difference floor when larger (a rig that vibrates at speed). For white noise both are the
    /// difference floor.
    pub(super) fn segment_sigma(&self, segment: &OpenSegment) -> (Vec3, Vec3) {
        let mut band = self.band_floor;
        let mut mean = self.mean_floor;
        if segment.own_diffs > 0 {
            for c in 0..3 {
                let own = (segment.own_diff2[c] / (2.0 * segment.own_diffs as f64)).sqrt();
                let ratio = own / self.floor[c];
                if ratio.is_finite() && ratio > 1.0 {
                    // Exactly the larger of the two for white noise, as before the window-mean floor.
                    band[c] = if band[c] == self.floor[c] { own } else { band[c] * ratio };
                    mean[c] = if mean[c] == self.floor[c] { own } else { mean[c] * ratio };
                }
            }
        }
        (band, mean)
    }

    pub(super) fn set_band(&mut self) {
        self.band = match &self.segment {
            Some(segment) => {
                let (sigma, _) = self.segment_sigma(segment);
                [
                    sigma[0] * self.options.band_k,
                    sigma[1] * self.options.band_k,
                    sigma[2] * self.options.band_k,
                ]
            }
            None => [f64::INFINITY; 3],
        };
    }

    /// Decides what a finished window does to the open segment.
    pub(super) fn judge_window(&mut self, stats: WindowStats) {
        let Some(mut segment) = self.segment.take() else {
            self.try_start(&stats);
            return;
        };
        let (_, sigma) = self.segment_sigma(&segment);
        let n = stats.inliers.n;
        let mut pass = n * 2 >= stats.all.n
            && stats.longest_run <= self.options.spike_run
            && stats.spikes * 4 <= stats.all.n;
        if pass {
            let spread = (1.0 / n as f64 + 1.0 / segment.running.n as f64).sqrt();
            for c in 0..3 {
                if (stats.inliers.mean[c] - segment.running.mean[c]).abs()
                    > self.options.mean_k * sigma[c] * spread
                {
                    pass = false;
                }
            }
        }
        if pass {
            segment.failures = 0;
            self.accept(&mut segment, stats);
            self.segment = Some(segment);
        } else if segment.failures < self.options.spike_windows {
            segment.failures += 1;
            self.segment = Some(segment);
        } else {
            self.close_segment(segment);
            self.try_start(&stats);
        }
    }

    pub(super) fn try_start(&mut self, stats: &WindowStats) {
        if stats.all.n < self.options.window as u64 || stats.diffs == 0 {
            return;
        }
        let dof = (stats.all.n - 1) as f64;
        for c in 0..3 {
            let diff_sigma = (stats.diff2[c] / (2.0 * stats.diffs as f64)).sqrt();
            let std = (stats.all.m2[c] / dof).sqrt();
            if diff_sigma > self.options.max_noise_ratio * self.floor[c] {
                return;
            }
            if std > STATIONARY_RATIO * diff_sigma.max(self.floor[c]) * self.stationary_factor[c] {
                return;
            }
        }
        let mut segment = OpenSegment {
            running: Moments::EMPTY,
            windows: 0,
            recent: VecDeque::new(),
            kept: Moments::EMPTY,
            kept_first: None,
            kept_last: None,
            kept_spikes: 0,
            kept_inlier_diff2: [0.0; 3],
            kept_inlier_diffs: 0,
            kept_batches: Default::default(),
            own_diff2: [0.0; 3],
            own_diffs: 0,
            failures: 0,
        };
        // The first window has no band test: its samples are all inliers.
        let first = WindowStats {
            inliers: stats.all,
            inlier_diff2: stats.diff2,
            inlier_diffs: stats.diffs,
            spikes: 0,
            ..*stats
        };
        self.accept(&mut segment, first);
        self.segment = Some(segment);
    }

    pub(super) fn accept(&self, segment: &mut OpenSegment, stats: WindowStats) {
        segment.running.merge(&stats.inliers);
        for c in 0..3 {
            segment.own_diff2[c] += stats.inlier_diff2[c];
        }
        segment.own_diffs += stats.inlier_diffs;
        segment.windows += 1;
        segment.recent.push_back(stats);
        let trim = self.trim_windows as usize;
        while segment.recent.len() > trim {
            let Some(oldest) = segment.recent.pop_front() else {
                break;
            };
            // Windows 0..trim of the segment are the start trim.
            if segment.windows - (segment.recent.len() as u64) > self.trim_windows {
                segment.kept.merge(&oldest.inliers);
                segment.kept_batches.push(oldest.inliers.n, oldest.inliers.mean);
                if segment.kept_first.is_none() {
                    segment.kept_first = Some((oldest.first, oldest.first_time));
                }
                segment.kept_last = Some((oldest.end, oldest.last_time));
                segment.kept_spikes += oldest.spikes;
                for c in 0..3 {
                    segment.kept_inlier_diff2[c] += oldest.inlier_diff2[c];
                }
                segment.kept_inlier_diffs += oldest.inlier_diffs;
            }
        }
    }

    pub(super) fn close_segment(&mut self, segment: OpenSegment) {
        let (Some((start, start_time_s)), Some((end, end_time_s))) = (segment.kept_first, segment.kept_last)
        else {
            return;
        };
        let kept = segment.kept;
        if kept.n < self.min_samples || kept.n < 2 {
            return;
        }
        let dof = (kept.n - 1) as f64;
        let mut std = [0.0; 3];
        let mut noise = [0.0; 3];
        for c in 0..3 {
            std[c] = (kept.m2[c] / dof).sqrt();
            if segment.kept_inlier_diffs > 0 {
                noise[c] = (segment.kept_inlier_diff2[c] / (2.0 * segment.kept_inlier_diffs as f64)).sqrt();
            }
        }
        self.plateaus.push(DetectedPlateau {
            start,
            end,
            start_time_s,
            end_time_s,
            count: kept.n,
            spikes: segment.kept_spikes,
            mean: kept.mean,
            std,
            noise,
            mean_variance: segment.kept_batches.chosen_variance(std, kept.n),
        });
    }
}
