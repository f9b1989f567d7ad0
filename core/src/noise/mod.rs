//! Noise characterisation of a static record: the overlapping Allan deviation with χ² intervals
//! ([`allan`]) and the IEEE 952 / 1293 noise terms fitted to it ([`terms`]). No IO; the samples come
//! in as a slice per channel.

pub mod allan;
mod edf;
mod log;
pub mod terms;

pub use allan::{AllanDeviation, AllanPoint, allan_deviation, allan_deviation_at, octave_factors};
pub use log::{NoiseInterval, NoiseLog, channel_names};
pub use terms::{BiasInstability, NoiseTerm, NoiseTerms, TERMS_UNCERTAINTY, noise_terms};

use crate::Result;

/// The Allan deviation of one channel at octave-spaced τ and its fitted noise terms.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelNoise {
    pub allan: AllanDeviation,
    pub terms: NoiseTerms,
}

/// Analyses one channel sampled at `rate_hz`.
pub fn analyse(samples: &[f64], rate_hz: f64) -> Result<ChannelNoise> {
    let allan = allan_deviation(samples, rate_hz)?;
    let terms = noise_terms(&allan);
    Ok(ChannelNoise { allan, terms })
}

/// The Allan deviation of one named channel (`ux`, or `ax` in g through a calibration).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedNoise {
    pub name: String,
    pub unit: String,
    pub noise: ChannelNoise,
}

/// How the analysed samples were chosen from the log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntervalBasis {
    /// Every sample of the log.
    WholeLog,
    /// The longest plateau the detector found.
    LongestStatic,
    /// The times the user gave.
    Given,
}

impl IntervalBasis {
    pub fn name(self) -> &'static str {
        match self {
            IntervalBasis::WholeLog => "whole log",
            IntervalBasis::LongestStatic => "longest static interval",
            IntervalBasis::Given => "given interval",
        }
    }
}

/// The noise analysis of a static record: which samples, and each channel's deviation and terms.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseReport {
    pub source: String,
    pub basis: IntervalBasis,
    /// First sample analysed (0-based in the log) and how many.
    pub first_sample: u64,
    pub samples: u64,
    /// Times of the first and last sample analysed (s).
    pub start_s: f64,
    pub end_s: f64,
    pub rate_hz: f64,
    pub channels: Vec<NamedNoise>,
}

/// The longest plateau of a detection (by samples), the static interval a noise analysis takes when
/// no interval is given.
pub fn longest_static(
    detection: &crate::raw::detect::Detection,
) -> Option<&crate::raw::detect::DetectedPlateau> {
    detection.plateaus.iter().max_by_key(|p| (p.end - p.start, std::cmp::Reverse(p.start)))
}
