//! Noise characterisation of a static record: the overlapping Allan deviation with χ² intervals
//! ([`allan`]) and the IEEE 952 / 1293 noise terms fitted to it ([`terms`]). No IO; the samples come
//! in as a slice per channel.

pub mod allan;
mod edf;
pub mod terms;

pub use allan::{AllanDeviation, AllanPoint, allan_deviation, allan_deviation_at, octave_factors};
pub use terms::{BiasInstability, NoiseTerm, NoiseTerms, noise_terms};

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
