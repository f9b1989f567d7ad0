//! The preview of a log: at most [`PREVIEW_POINTS`] evenly spaced samples of the whole log, kept as
//! the blocks stream past, for the raw-versus-compensated plot of the HTML report and the page.

use crate::raw::SampleBlock;

/// Samples kept for the preview plot.
pub const PREVIEW_POINTS: usize = 20_000;

/// Evenly spaced samples of the whole log: keeps every `stride`-th sample, doubling the stride (and
/// dropping every other kept sample) whenever the buffer is full.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Preview {
    stride: u64,
    pub time: Vec<f64>,
    pub channels: [Vec<f64>; 3],
    /// True while every block had times (`time` then holds seconds, else sample numbers).
    pub timed: bool,
}

impl Preview {
    pub fn new() -> Preview {
        // Room for every kept sample up front: the buffers then never grow (and are never copied).
        let room = || Vec::with_capacity(PREVIEW_POINTS + 1);
        Preview { stride: 1, timed: true, time: room(), channels: [room(), room(), room()] }
    }

    pub fn push(&mut self, block: &SampleBlock) {
        let has_time = block.time_s.len() == block.len();
        self.timed &= has_time;
        // Only the kept samples are visited: the next multiple of the stride, then stride by stride.
        let next_kept = |sample: u64, stride: u64| (stride - sample % stride) % stride;
        let mut i = next_kept(block.first_sample, self.stride) as usize;
        while i < block.len() {
            let sample = block.first_sample + i as u64;
            if self.channels[0].len() >= PREVIEW_POINTS {
                self.halve();
                let skip = next_kept(sample, self.stride) as usize;
                if skip > 0 {
                    i += skip;
                    continue;
                }
            }
            self.time.push(if has_time { block.time_s[i] } else { sample as f64 });
            for (axis, channel) in self.channels.iter_mut().enumerate() {
                channel.push(block.channels[axis][i]);
            }
            i += self.stride as usize;
        }
    }

    fn halve(&mut self) {
        let keep = |v: &mut Vec<f64>| {
            let mut index = 0;
            v.retain(|_| {
                index += 1;
                (index - 1) % 2 == 0
            });
        };
        keep(&mut self.time);
        for channel in &mut self.channels {
            keep(channel);
        }
        self.stride *= 2;
    }
}

impl Preview {
    /// Samples kept.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every sample looked at: keeps those on the stride, halving when full (the plain form).
    fn plain_preview(blocks: &[SampleBlock]) -> (Vec<f64>, [Vec<f64>; 3]) {
        let mut preview = Preview::new();
        for block in blocks {
            for i in 0..block.len() {
                let sample = block.first_sample + i as u64;
                if !sample.is_multiple_of(preview.stride) {
                    continue;
                }
                if preview.channels[0].len() >= PREVIEW_POINTS {
                    preview.halve();
                    if !sample.is_multiple_of(preview.stride) {
                        continue;
                    }
                }
                preview.time.push(block.time_s[i]);
                for (axis, channel) in preview.channels.iter_mut().enumerate() {
                    channel.push(block.channels[axis][i]);
                }
            }
        }
        (preview.time, preview.channels)
    }

    #[test]
    fn the_preview_keeps_the_samples_the_plain_form_keeps() {
        for sizes in
            [&[1usize, 7, 1000, 33_333, 2, 90_001][..], &[20_000, 20_000, 20_001, 65_536], &[3; 40_000]]
        {
            let mut blocks = Vec::new();
            let mut first = 0u64;
            for &size in sizes {
                let values = |axis: f64| (0..size).map(|i| (first + i as u64) as f64 + axis / 4.0).collect();
                blocks.push(SampleBlock {
                    first_sample: first,
                    time_s: values(0.0),
                    channels: [values(1.0), values(2.0), values(3.0)],
                    labels: Vec::new(),
                    omega_rad_s: Vec::new(),
                    temperature_c: vec![],
                });
                first += size as u64;
            }
            let mut preview = Preview::new();
            for block in &blocks {
                preview.push(block);
            }
            let (time, channels) = plain_preview(&blocks);
            assert!(preview.time.len() > PREVIEW_POINTS / 2, "{sizes:?}: {}", preview.time.len());
            assert_eq!((&preview.time, &preview.channels), (&time, &channels), "{sizes:?}");
        }
    }
}
