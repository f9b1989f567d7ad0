//! The truth JSON of a simulated log: the sensor model, the noise, the seed and where each plan step's
//! steady hold lies. Tests and benchmarks compare a calibration against it.

use crate::simulate::{TrueSegment, Truth};
use crate::{Error, Mat3, Result, SensorModel, Vec3};
use serde::{Deserialize, Serialize};

/// Version written in the file.
pub const TRUTH_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TruthFile {
    format_version: u32,
    plan: String,
    seed: u64,
    rate_hz: f64,
    total_samples: u64,
    /// Output unit per channel; the model maps g to it.
    bias: Vec3,
    /// Row = output axis, column = input axis.
    matrix: Mat3,
    second_order: Option<Vec3>,
    noise_std: Vec3,
    bias_walk_per_sqrt_hour: Vec3,
    segments: Vec<Segment>,
}

/// One entry of `segments`, written as the bare object.
#[derive(Debug, Serialize, Deserialize)]
struct Segment(#[serde(with = "SegmentFile")] TrueSegment);

/// A segment's members: serde's remote derive for the core's [`TrueSegment`], which has no derives.
#[derive(Serialize, Deserialize)]
#[serde(remote = "TrueSegment", deny_unknown_fields)]
struct SegmentFile {
    /// 0-based index into the plan's positions.
    position: usize,
    set_g: f64,
    start: u64,
    end: u64,
    start_time_s: f64,
    end_time_s: f64,
}

/// Writes `truth` as pretty JSON.
pub fn write_truth_json(truth: &Truth) -> String {
    let file = TruthFile {
        format_version: TRUTH_FORMAT_VERSION,
        plan: truth.plan_name.clone(),
        seed: truth.seed,
        rate_hz: truth.rate_hz,
        total_samples: truth.total_samples,
        bias: truth.model.bias,
        matrix: truth.model.matrix,
        second_order: truth.model.second_order,
        noise_std: truth.noise_std,
        bias_walk_per_sqrt_hour: truth.bias_walk_per_sqrt_hour,
        segments: truth.segments.iter().cloned().map(Segment).collect(),
    };
    let mut text = serde_json::to_string_pretty(&file).unwrap_or_default();
    text.push('\n');
    text
}

/// Reads a truth JSON written by [`write_truth_json`].
pub fn read_truth_json(text: &str) -> Result<Truth> {
    let file: TruthFile = serde_json::from_str(text)
        .map_err(|e| Error::parse(e.line() as u64, Some(e.column() as u64), e.to_string()))?;
    if file.format_version != TRUTH_FORMAT_VERSION {
        return Err(Error::Format(format!(
            "truth JSON format version {} is not supported (expected {TRUTH_FORMAT_VERSION})",
            file.format_version
        )));
    }
    for Segment(segment) in &file.segments {
        if segment.end < segment.start || segment.end > file.total_samples {
            return Err(Error::data(format!(
                "truth segment {}..{} lies outside the log of {} samples",
                segment.start, segment.end, file.total_samples
            )));
        }
    }
    Ok(Truth {
        plan_name: file.plan,
        model: SensorModel { bias: file.bias, matrix: file.matrix, second_order: file.second_order },
        noise_std: file.noise_std,
        bias_walk_per_sqrt_hour: file.bias_walk_per_sqrt_hour,
        rate_hz: file.rate_hz,
        seed: file.seed,
        total_samples: file.total_samples,
        segments: file.segments.into_iter().map(|Segment(s)| s).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::{Simulation, SimulationConfig};

    #[test]
    fn round_trip() {
        let plan = crate::plan::centrifuge12();
        let truth = Simulation::new(&plan, &SimulationConfig::default()).unwrap().truth();
        let text = write_truth_json(&truth);
        assert_eq!(read_truth_json(&text).unwrap(), truth);
        assert!(read_truth_json("{").is_err());
        assert!(read_truth_json(&text.replace("\"format_version\": 1", "\"format_version\": 9")).is_err());
    }
}
