//! Labelled raw logs: every sample carries a label naming its plan step; samples are averaged per label.
//!
//! A label is a position label or 1-based number (`x_p`, `3`), optionally followed by `@` and the set
//! point in g (`3@20`) for positions with more than one step. [`LabelAverager`] keeps one running mean
//! and variance (Welford) per distinct label, so it streams: its state grows with the number of labels,
//! not samples. [`LabelAverager::finish`] maps labels to plan steps: labels that name no step are left
//! out with a note, several labels naming the same step are merged, and steps without samples are an
//! error that names them.

use crate::plateau::SampleSpan;
use crate::raw::SampleBlock;
use crate::raw::reader::{RawReader, ReadOptions, ReaderHeader};
use crate::{Error, Plan, Plateau, Result, Vec3};

/// Running count, mean and variance of three channels.
///
/// The mean is a compensated (Neumaier) sum divided by the count, exact for integer ADC counts; the
/// variance uses Welford's update of the sum of squared deviations.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunningStats {
    pub count: u64,
    sum: Vec3,
    compensation: Vec3,
    /// Welford's running mean, the centre of `m2`.
    running_mean: Vec3,
    /// Sum of squared deviations from the mean, per channel.
    m2: Vec3,
}

impl RunningStats {
    pub fn push(&mut self, value: Vec3) {
        self.count += 1;
        let n = self.count as f64;
        for (axis, x) in value.into_iter().enumerate() {
            add_compensated(&mut self.sum[axis], &mut self.compensation[axis], x);
            let delta = x - self.running_mean[axis];
            self.running_mean[axis] += delta / n;
            self.m2[axis] += delta * (x - self.running_mean[axis]);
        }
    }

    /// Combines two sets of samples (Chan et al.'s pairwise update for the variance).
    pub fn merge(&mut self, other: &RunningStats) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = *other;
            return;
        }
        let (na, nb) = (self.count as f64, other.count as f64);
        let n = na + nb;
        for axis in 0..3 {
            add_compensated(&mut self.sum[axis], &mut self.compensation[axis], other.sum[axis]);
            add_compensated(&mut self.sum[axis], &mut self.compensation[axis], other.compensation[axis]);
            let delta = other.running_mean[axis] - self.running_mean[axis];
            self.running_mean[axis] += delta * nb / n;
            self.m2[axis] += other.m2[axis] + delta * delta * na * nb / n;
        }
        self.count += other.count;
    }

    /// Mean per channel (0 without samples).
    pub fn mean(&self) -> Vec3 {
        if self.count == 0 {
            return [0.0; 3];
        }
        let n = self.count as f64;
        std::array::from_fn(|axis| (self.sum[axis] + self.compensation[axis]) / n)
    }

    /// Sample standard deviation per channel; `None` below two samples.
    pub fn std(&self) -> Option<Vec3> {
        if self.count < 2 {
            return None;
        }
        let n = (self.count - 1) as f64;
        Some(self.m2.map(|m2| (m2.max(0.0) / n).sqrt()))
    }
}

/// Neumaier's compensated addition: `sum + compensation` carries the rounding lost by `sum`.
fn add_compensated(sum: &mut f64, compensation: &mut f64, value: f64) {
    let total = *sum + value;
    if sum.abs() >= value.abs() {
        *compensation += (*sum - total) + value;
    } else {
        *compensation += (value - total) + *sum;
    }
    *sum = total;
}

/// Statistics of one label, with the range of samples it covers.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LabelStats {
    pub stats: RunningStats,
    /// First sample (inclusive) and one past the last.
    pub first_sample: u64,
    pub end_sample: u64,
    pub first_time_s: Option<f64>,
    pub last_time_s: Option<f64>,
    /// Sum of the samples' temperatures (°C) and how many carried one.
    pub temperature_sum: f64,
    pub temperature_count: u64,
}

impl LabelStats {
    /// The mean temperature (°C), when every sample carried one.
    pub fn temperature_c(&self) -> Option<f64> {
        let mean = self.temperature_sum / self.temperature_count as f64;
        (self.temperature_count == self.stats.count && self.stats.count > 0 && mean.is_finite())
            .then_some(mean)
    }

    fn merge(&mut self, other: &LabelStats) {
        if self.stats.count == 0 {
            *self = *other;
            return;
        }
        if other.stats.count == 0 {
            return;
        }
        if other.first_sample < self.first_sample {
            self.first_sample = other.first_sample;
            self.first_time_s = other.first_time_s;
        }
        if other.end_sample > self.end_sample {
            self.end_sample = other.end_sample;
            self.last_time_s = other.last_time_s;
        }
        self.stats.merge(&other.stats);
        self.temperature_sum += other.temperature_sum;
        self.temperature_count += other.temperature_count;
    }

    /// The span, when the label's samples are one contiguous run.
    fn span(&self) -> Option<SampleSpan> {
        (self.end_sample - self.first_sample == self.stats.count).then_some(SampleSpan {
            start: self.first_sample,
            end: self.end_sample,
            start_time_s: self.first_time_s,
            end_time_s: self.last_time_s,
        })
    }
}

/// Plateaus averaged from a labelled log, with notes on what was left out or merged.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledPlateaus {
    /// One per plan step, in plan order.
    pub plateaus: Vec<Plateau>,
    pub notes: Vec<String>,
}

/// Streams [`SampleBlock`]s with labels into per-label statistics.
#[derive(Debug, Clone, Default)]
pub struct LabelAverager {
    labels: Vec<LabelStats>,
    /// Batch means per label, for the variance of its mean under correlated noise.
    batches: Vec<crate::raw::batch::BatchMeans>,
}

impl LabelAverager {
    pub fn new() -> LabelAverager {
        LabelAverager::default()
    }

    /// Adds a block; its `labels` index the reader's label table.
    pub fn push(&mut self, block: &SampleBlock) -> Result<()> {
        let count = block.len();
        if block.labels.len() != count {
            return Err(Error::invalid(
                "label",
                "the samples carry no labels: name the label column (e.g. --label part)",
            ));
        }
        if block.channels.iter().any(|channel| channel.len() != count) {
            return Err(Error::invalid("block", "the three channels have different lengths"));
        }
        let has_time = block.time_s.len() == count;
        let has_temperature = block.temperature_c.len() == count;
        for i in 0..count {
            let label = block.labels[i] as usize;
            if label >= self.labels.len() {
                if label > super::reader::MAX_LABELS {
                    return Err(Error::data("label index out of range"));
                }
                self.labels.resize(label + 1, LabelStats::default());
            }
            if label >= self.batches.len() {
                self.batches.resize(label + 1, Default::default());
            }
            let sample = block.first_sample + i as u64;
            let time = if has_time { Some(block.time_s[i]) } else { None };
            let entry = &mut self.labels[label];
            if entry.stats.count == 0 {
                entry.first_sample = sample;
                entry.first_time_s = time;
            }
            entry.end_sample = sample + 1;
            entry.last_time_s = time;
            if has_temperature {
                entry.temperature_sum += block.temperature_c[i];
                entry.temperature_count += 1;
            }
            let value = [block.channels[0][i], block.channels[1][i], block.channels[2][i]];
            entry.stats.push(value);
            self.batches[label].push(1, value);
        }
        Ok(())
    }

    /// Statistics per label index.
    pub fn label_stats(&self) -> &[LabelStats] {
        &self.labels
    }

    /// Maps the labels (`names`, the reader's label table) to the plan's steps.
    pub fn finish(&self, plan: &Plan, names: &[String]) -> Result<LabelledPlateaus> {
        let steps: Vec<(usize, f64)> = plan
            .positions
            .iter()
            .enumerate()
            .flat_map(|(p, position)| position.steps_g.iter().map(move |&s| (p, s)))
            .collect();
        let mut per_step: Vec<(LabelStats, Vec<&str>)> =
            vec![(LabelStats::default(), Vec::new()); steps.len()];
        // The label of a step named by exactly one label, for its batch means.
        let mut only_label: Vec<Option<usize>> = vec![None; steps.len()];
        let mut notes = Vec::new();
        for (index, stats) in self.labels.iter().enumerate() {
            if stats.stats.count == 0 {
                continue;
            }
            let name = names.get(index).map_or("", String::as_str);
            match step_of_label(plan, name) {
                Ok(step) => {
                    let Some(slot) = steps.iter().position(|&(p, s)| {
                        p == step.0 && (s - step.1).abs() <= crate::plan::SET_POINT_TOLERANCE_G
                    }) else {
                        continue;
                    };
                    per_step[slot].0.merge(stats);
                    per_step[slot].1.push(name);
                    only_label[slot] = (per_step[slot].1.len() == 1).then_some(index);
                }
                Err(reason) => {
                    notes.push(format!("label {name:?} ({} samples) left out: {reason}", stats.stats.count))
                }
            }
        }
        let mut missing = Vec::new();
        let mut plateaus = Vec::with_capacity(steps.len());
        for (slot, (&(position, set_g), (stats, names))) in steps.iter().zip(&per_step).enumerate() {
            let step_name = step_name(plan, position, set_g);
            if stats.stats.count == 0 {
                missing.push(step_name);
                continue;
            }
            if names.len() > 1 {
                let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
                notes.push(format!("labels {} all name {step_name}: merged", quoted.join(", ")));
            }
            plateaus.push(Plateau {
                position,
                set_g,
                mean: stats.stats.mean(),
                std: stats.stats.std(),
                count: Some(stats.stats.count),
                mean_variance: match (only_label[slot], stats.stats.std()) {
                    (Some(label), Some(std)) => {
                        self.batches.get(label).and_then(|b| b.chosen_variance(std, stats.stats.count))
                    }
                    _ => None,
                },
                span: stats.span(),
                omega_rad_s: None,
                temperature_c: stats.temperature_c(),
            });
        }
        if !missing.is_empty() {
            let found: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
            return Err(Error::data(format!(
                "no samples are labelled for {} of plan {}; the labels found are: {}",
                missing.join(", "),
                plan.name,
                if found.is_empty() { "none".to_string() } else { found.join(", ") }
            )));
        }
        Ok(LabelledPlateaus { plateaus, notes })
    }
}

fn step_name(plan: &Plan, position: usize, set_g: f64) -> String {
    let label = plan.positions.get(position).map_or("?", |p| p.label.as_str());
    let single = plan.positions.get(position).is_some_and(|p| p.steps_g.len() == 1);
    if single { format!("position {label}") } else { format!("position {label} at {set_g} g") }
}

/// The plan step a label names: `x_p`, `3`, or `3@20` (set point in g).
pub fn step_of_label(plan: &Plan, label: &str) -> std::result::Result<(usize, f64), String> {
    let (position_text, set_text) = match label.split_once('@') {
        Some((position, set)) => (position, Some(set.trim().trim_end_matches('g').trim())),
        None => (label, None),
    };
    let Some(position) = plan.position_index(position_text) else {
        return Err(format!("not a position of plan {}", plan.name));
    };
    let steps = plan.positions.get(position).map_or(&[][..], |p| p.steps_g.as_slice());
    match set_text {
        Some(text) => {
            let set_g: f64 = text.parse().map_err(|_| format!("{text:?} is not a set point in g"))?;
            match plan.step_index(position, set_g) {
                Some(step) => Ok((position, steps[step])),
                None => Err(format!("{set_g} g is not a step of position {position_text}")),
            }
        }
        None => match steps {
            [only] => Ok((position, *only)),
            _ => Err(format!(
                "position {position_text} has {} steps: label its samples like {position_text}@{}",
                steps.len(),
                steps.last().copied().unwrap_or(0.0)
            )),
        },
    }
}

/// Reads a whole labelled log from memory and averages it per label.
pub fn average_labelled(
    bytes: &[u8],
    options: &ReadOptions,
    plan: &Plan,
) -> Result<(ReaderHeader, LabelledPlateaus)> {
    if options.label.is_none() {
        return Err(Error::invalid("label", "a labelled log needs its label column (e.g. --label part)"));
    }
    let mut reader = RawReader::new(options.clone());
    let mut averager = LabelAverager::new();
    averager.push(&reader.push(bytes)?)?;
    averager.push(&reader.finish()?)?;
    let header = reader.header().cloned().ok_or_else(|| Error::data("the reader found no layout"))?;
    let plateaus = averager.finish(plan, &header.labels)?;
    Ok((header, plateaus))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};
    use crate::raw::reader::ColumnRef;

    #[test]
    fn welford_matches_two_pass_and_merges() {
        let values: Vec<Vec3> =
            (0..101).map(|i| [i as f64, (i as f64 * 0.37).sin() * 1e3, 1e6 + (i % 7) as f64]).collect();
        let mut all = RunningStats::default();
        values.iter().for_each(|v| all.push(*v));
        let (mut a, mut b) = (RunningStats::default(), RunningStats::default());
        values[..40].iter().for_each(|v| a.push(*v));
        values[40..].iter().for_each(|v| b.push(*v));
        a.merge(&b);
        for axis in 0..3 {
            let n = values.len() as f64;
            let mean = values.iter().map(|v| v[axis]).sum::<f64>() / n;
            let var = values.iter().map(|v| (v[axis] - mean).powi(2)).sum::<f64>() / (n - 1.0);
            for stats in [all, a] {
                assert!((stats.mean()[axis] - mean).abs() <= 1e-12 * mean.abs().max(1.0));
                assert!((stats.std().unwrap()[axis] - var.sqrt()).abs() <= 1e-9 * var.sqrt().max(1.0));
            }
        }
        assert_eq!(a.count, 101);
    }

    fn check_labels(plan: &Plan, label: &str, expected: std::result::Result<(usize, f64), &str>) {
        let got = step_of_label(plan, label);
        match expected {
            Ok(step) => assert_eq!(got, Ok(step), "{label}"),
            Err(part) => assert!(got.as_ref().is_err_and(|e| e.contains(part)), "{label}: {got:?}"),
        }
    }

    #[test]
    fn labels_name_steps() {
        let tumble = tumble6();
        let centrifuge = centrifuge12();
        check_labels(&tumble, "x_p", Ok((0, 0.0)));
        check_labels(&tumble, "z_a", Ok((5, 0.0)));
        check_labels(&tumble, "2", Ok((1, 0.0)));
        check_labels(&tumble, "x_rot", Err("not a position"));
        check_labels(&centrifuge, "3@20", Ok((2, 20.0)));
        check_labels(&centrifuge, "3@20g", Ok((2, 20.0)));
        check_labels(&centrifuge, "3@25", Err("not a step"));
        check_labels(&centrifuge, "3", Err("has 4 steps"));
    }

    fn options() -> ReadOptions {
        ReadOptions { label: Some(ColumnRef::Name("part".to_string())), ..ReadOptions::default() }
    }

    #[test]
    fn averages_merges_and_reports() {
        let mut text = String::from("part,x,y,z\n");
        for (label, value) in
            [("x_p", 1.0), ("x_a", -1.0), ("y_p", 2.0), ("y_a", -2.0), ("z_p", 3.0), ("z_a", -3.0)]
        {
            for k in 0..3 {
                text.push_str(&format!("{label},{value},{},{}\n", value + k as f64, 0.5));
            }
        }
        text.push_str("moving,9,9,9\n1,3,3,3\n");
        let (header, result) = average_labelled(text.as_bytes(), &options(), &tumble6()).unwrap();
        assert_eq!(header.labels.len(), 8);
        let x_p = &result.plateaus[0];
        assert_eq!(x_p.count, Some(4));
        assert_eq!(x_p.mean, [1.5, 2.25, 1.125]);
        assert_eq!(x_p.span, None, "x_p's samples are not contiguous after merging label 1");
        assert_eq!(result.plateaus[1].span.map(|s| (s.start, s.end)), Some((3, 6)));
        assert_eq!(result.notes.len(), 2, "{:?}", result.notes);
        assert!(result.notes.iter().any(|n| n.contains("\"moving\" (1 samples) left out")));
        assert!(result.notes.iter().any(|n| n.contains("merged")));
    }

    #[test]
    fn missing_steps_are_named() {
        let text = "part,x,y,z\nx_p,1,0,0\nz_a,0,0,-1\n";
        let error = average_labelled(text.as_bytes(), &options(), &tumble6()).unwrap_err();
        let message = error.to_string();
        assert!(message.contains("position x_a, position y_p, position y_a, position z_p"), "{message}");
        assert!(!message.contains("position z_a,"), "{message}");
    }

    #[test]
    fn unlabelled_or_ragged_blocks_are_refused() {
        let mut averager = LabelAverager::new();
        let block = SampleBlock { channels: [vec![1.0], vec![2.0], vec![3.0]], ..SampleBlock::default() };
        assert!(averager.push(&block).is_err());
        let ragged = SampleBlock { channels: [vec![1.0], vec![], vec![3.0]], labels: vec![0], ..block };
        assert!(averager.push(&ragged).is_err());
    }
}
