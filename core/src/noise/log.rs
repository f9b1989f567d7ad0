//! The noise analysis of a log, as `accelcal noise` and the page's Noise view make it: the samples
//! are collected block by block ([`NoiseLog::push`]), then the interval is chosen (the whole log, the
//! times given, or else the longest plateau the core's detector finds) and each channel analysed,
//! and with a calibration also the compensated inputs in g ([`NoiseLog::finish`]).
//!
//! Memory: every sample is kept (the Allan deviation at long τ needs them all).

use super::{IntervalBasis, NamedNoise, NoiseReport, analyse, longest_static};
use crate::raw::SampleBlock;
use crate::raw::detect::{DetectOptions, Detector};
use crate::solve::Calibration;
use crate::{AXIS_NAMES, Error, Result};

/// Which samples of the log are analysed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoiseInterval {
    /// Every sample (a static log).
    Whole,
    /// From `from_s` to `to_s` (log time, s); an open end runs to the log's end.
    Given { from_s: Option<f64>, to_s: Option<f64> },
    /// The longest plateau of the core's detector.
    LongestStatic,
}

impl NoiseInterval {
    /// The interval a front end's options choose, as `accelcal noise` takes its flags: `whole`
    /// (every sample), else the times given (either end may be open), else the longest plateau.
    pub fn chosen(whole: bool, from_s: Option<f64>, to_s: Option<f64>) -> NoiseInterval {
        if whole {
            NoiseInterval::Whole
        } else if from_s.is_some() || to_s.is_some() {
            NoiseInterval::Given { from_s, to_s }
        } else {
            NoiseInterval::LongestStatic
        }
    }

    /// Refuses times that are not finite or out of order, naming the parameter (`from`, `to`).
    pub fn validate(&self) -> Result<()> {
        if let NoiseInterval::Given { from_s, to_s } = *self {
            for (name, value) in [("from", from_s), ("to", to_s)] {
                if let Some(v) = value
                    && !v.is_finite()
                {
                    return Err(Error::invalid(name, format!("expected a number of seconds, got {v}")));
                }
            }
            if let (Some(from), Some(to)) = (from_s, to_s)
                && from >= to
            {
                return Err(Error::invalid("from", format!("{from} s must be before the end, {to} s")));
            }
        }
        Ok(())
    }
}

/// The names of a log's three channels as the noise analysis prints them: the header's, else
/// `channel 0`, `channel 1`, `channel 2`.
pub fn channel_names(header: &crate::raw::reader::ReaderHeader) -> [String; 3] {
    std::array::from_fn(|c| {
        header.column_names.get(header.channels[c]).cloned().unwrap_or_else(|| format!("channel {c}"))
    })
}

/// The samples of a log collected for its noise analysis.
#[derive(Debug)]
pub struct NoiseLog {
    interval: NoiseInterval,
    rate_hz: Option<f64>,
    detector: Option<Detector>,
    time: Vec<f64>,
    channels: [Vec<f64>; 3],
    timed: bool,
}

impl NoiseLog {
    /// A collector for `interval`; `rate_hz` is the sample rate when the log has no time column (or
    /// to override it). Errors name the parameter (`from`, `to`, `rate_hz`).
    pub fn new(interval: NoiseInterval, rate_hz: Option<f64>) -> Result<NoiseLog> {
        interval.validate()?;
        let detector = match interval {
            NoiseInterval::LongestStatic => {
                Some(Detector::new(DetectOptions { rate_hz, ..DetectOptions::default() })?)
            }
            _ => {
                if let Some(rate) = rate_hz {
                    crate::limits::check_rate("rate_hz", rate)?;
                }
                None
            }
        };
        Ok(NoiseLog {
            interval,
            rate_hz,
            detector,
            time: Vec::new(),
            channels: Default::default(),
            timed: true,
        })
    }

    /// Takes the next block of the log.
    pub fn push(&mut self, block: &SampleBlock) -> Result<()> {
        if let Some(detector) = &mut self.detector {
            detector.push(block)?;
        }
        self.timed &= block.time_s.len() == block.len();
        if self.timed {
            self.time.extend_from_slice(&block.time_s);
        }
        for (all, channel) in self.channels.iter_mut().zip(&block.channels) {
            all.extend_from_slice(channel);
        }
        Ok(())
    }

    fn time_of(&self, i: usize) -> Option<f64> {
        let n = self.channels[0].len();
        if self.timed && self.time.len() == n {
            self.time.get(i).copied()
        } else {
            self.rate_hz.map(|rate| i as f64 / rate)
        }
    }

    /// The analysis of the chosen interval: each channel named by `names` in `unit`, then with a
    /// calibration the compensated inputs `ax`, `ay`, `az` in g.
    pub fn finish(
        mut self,
        source: &str,
        names: &[String; 3],
        unit: &str,
        calibration: Option<&Calibration>,
    ) -> Result<NoiseReport> {
        let n = self.channels[0].len();
        let (basis, start, end) = match self.interval {
            NoiseInterval::Whole => (IntervalBasis::WholeLog, 0, n),
            NoiseInterval::Given { from_s, to_s } => {
                if self.time_of(0).is_none() {
                    return Err(Error::invalid(
                        "rate_hz",
                        "an interval in seconds needs times: the log has no time column and no rate was given",
                    ));
                }
                let from = from_s.unwrap_or(f64::NEG_INFINITY);
                let to = to_s.unwrap_or(f64::INFINITY);
                let start = (0..n).find(|&i| self.time_of(i).is_some_and(|t| t >= from)).unwrap_or(n);
                let end = (start..n).find(|&i| self.time_of(i).is_some_and(|t| t > to)).unwrap_or(n);
                (IntervalBasis::Given, start, end)
            }
            NoiseInterval::LongestStatic => {
                let detection = match self.detector.take() {
                    Some(detector) => detector.finish()?,
                    None => return Err(Error::data("the log was not scanned for static intervals")),
                };
                match longest_static(&detection) {
                    Some(plateau) => {
                        let start = usize::try_from(plateau.start).unwrap_or(n).min(n);
                        let end = usize::try_from(plateau.end).unwrap_or(n).min(n);
                        (IntervalBasis::LongestStatic, start, end)
                    }
                    None => {
                        return Err(Error::data(
                            "no static interval found: analyse the whole log (a static log) or give the \
                             interval's times",
                        ));
                    }
                }
            }
        };
        let samples = end.saturating_sub(start);
        let (Some(start_s), Some(end_s)) = (self.time_of(start), self.time_of(end.max(1) - 1)) else {
            return Err(Error::invalid(
                "rate_hz",
                "the Allan deviation needs a rate: the log has no time column and no rate was given",
            ));
        };
        let rate_hz = match self.rate_hz {
            Some(rate) => rate,
            None if samples > 1 && end_s > start_s => (samples - 1) as f64 / (end_s - start_s),
            None => {
                return Err(Error::invalid(
                    "rate_hz",
                    "the interval's times do not give a rate: give the rate",
                ));
            }
        };
        let mut channels = Vec::new();
        for (c, name) in names.iter().enumerate() {
            let noise = analyse(&self.channels[c][start..end], rate_hz)
                .map_err(|error| Error::data(format!("{name}: {error}")))?;
            channels.push(NamedNoise { name: name.clone(), unit: unit.to_string(), noise });
        }
        if let Some(calibration) = calibration {
            let inverse = calibration.model.inverse_matrix()?;
            let mut inputs: [Vec<f64>; 3] = Default::default();
            for i in start..end {
                let u = [self.channels[0][i], self.channels[1][i], self.channels[2][i]];
                let a = calibration.model.compensate_with_inverse(&inverse, u)?;
                for (input, value) in inputs.iter_mut().zip(a) {
                    input.push(value);
                }
            }
            for (input, axis) in inputs.iter().zip(AXIS_NAMES) {
                let noise = analyse(input, rate_hz)?;
                channels.push(NamedNoise { name: format!("a{axis}"), unit: "g".to_string(), noise });
            }
        }
        Ok(NoiseReport {
            source: source.to_string(),
            basis,
            first_sample: start as u64,
            samples: samples as u64,
            start_s,
            end_s,
            rate_hz,
            channels,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(first: u64, values: &[f64], rate: f64) -> SampleBlock {
        SampleBlock {
            first_sample: first,
            time_s: (0..values.len()).map(|i| (first as f64 + i as f64) / rate).collect(),
            channels: [values.to_vec(), values.iter().map(|v| 2.0 * v).collect(), values.to_vec()],
            labels: Vec::new(),
            omega_rad_s: Vec::new(),
            temperature_c: Vec::new(),
        }
    }

    fn names() -> [String; 3] {
        ["ux".to_string(), "uy".to_string(), "uz".to_string()]
    }

    /// Chunking does not change the analysis: the samples of a block split in two give the
    /// same report as the whole block, and equal the analysis of the samples themselves.
    #[test]
    fn blocks_are_the_samples_they_hold() {
        let mut state = 3u64;
        let values: Vec<f64> = (0..2000)
            .map(|_| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect();
        let mut whole = NoiseLog::new(NoiseInterval::Whole, None).unwrap();
        whole.push(&block(0, &values, 100.0)).unwrap();
        let whole = whole.finish("a.csv", &names(), "V", None).unwrap();
        let mut split = NoiseLog::new(NoiseInterval::Whole, None).unwrap();
        split.push(&block(0, &values[..700], 100.0)).unwrap();
        split.push(&block(700, &values[700..], 100.0)).unwrap();
        assert_eq!(split.finish("a.csv", &names(), "V", None).unwrap(), whole);
        assert!((whole.rate_hz / 100.0 - 1.0).abs() < 1e-12);
        assert_eq!(whole.channels[0].noise, analyse(&values, whole.rate_hz).unwrap());
        let mut given =
            NoiseLog::new(NoiseInterval::Given { from_s: Some(5.0), to_s: Some(15.0) }, None).unwrap();
        given.push(&block(0, &values, 100.0)).unwrap();
        let given = given.finish("a.csv", &names(), "V", None).unwrap();
        assert_eq!((given.first_sample, given.samples), (500, 1001));
    }

    #[test]
    fn bad_intervals_name_their_parameter() {
        let error =
            NoiseLog::new(NoiseInterval::Given { from_s: Some(8.0), to_s: Some(4.0) }, None).unwrap_err();
        assert!(error.to_string().contains("from"), "{error}");
        let error =
            NoiseLog::new(NoiseInterval::Given { from_s: Some(f64::NAN), to_s: None }, None).unwrap_err();
        assert!(error.to_string().contains("from"), "{error}");
        let mut untimed = NoiseLog::new(NoiseInterval::Whole, None).unwrap();
        let mut b = block(0, &[1.0; 100], 10.0);
        b.time_s.clear();
        untimed.push(&b).unwrap();
        assert!(untimed.finish("a.csv", &names(), "V", None).unwrap_err().to_string().contains("rate"));
        let mut flat = NoiseLog::new(NoiseInterval::LongestStatic, Some(10.0)).unwrap();
        flat.push(&block(0, &[1.0; 10], 10.0)).unwrap();
        assert!(flat.finish("a.csv", &names(), "V", None).is_err());
    }
}
