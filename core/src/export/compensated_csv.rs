//! Compensated samples as CSV, written block by block so a log of any size streams through.
//!
//! Each sample's outputs `U` become the input `a = K⁻¹(U − U0)` in g (Newton iteration when the model
//! has second-order terms). The first line is `t,ax,ay,az` when the log has times, else
//! `sample,ax,ay,az` with the 0-based sample number. Numbers are written in the shortest form that
//! reads back to the same `f64`.
//!
//! With a thermal model ([`CompensatedCsvWriter::thermal`]) each sample is compensated with the model
//! at its own temperature (the log's temperature column, else one temperature given for the whole
//! log; neither is an error naming `--temperature`). Samples outside the calibrated temperature
//! range are counted ([`CompensatedCsvWriter::outside`]) and said ([`CompensatedCsvWriter::warning`]):
//! there the polynomials are extrapolated, not evidence.

use crate::error::{Error, Result};
use crate::raw::SampleBlock;
use crate::solve::Calibration;
use crate::solve::thermal::ThermalModel;
use crate::{Mat3, SensorModel};
use std::io::Write;

/// Streaming writer: give it [`SampleBlock`]s in order, it appends CSV rows to a byte buffer.
#[derive(Debug, Clone)]
pub struct CompensatedCsvWriter {
    model: SensorModel,
    inverse: Mat3,
    header_written: bool,
    rows: u64,
    number: NumberBuffer,
    thermal: Option<Thermal>,
}

/// What compensation at each sample's temperature needs.
#[derive(Debug, Clone)]
struct Thermal {
    model: ThermalModel,
    /// The temperature of every sample when the log carries none.
    fixed_c: Option<f64>,
    /// Samples outside the calibrated range so far.
    outside: u64,
    /// The model and its inverse at the last temperature seen.
    last: Option<(f64, SensorModel, Mat3)>,
}

/// Scratch space for formatting one number.
#[derive(Default)]
struct NumberBuffer(zmij::Buffer);

impl std::fmt::Debug for NumberBuffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("NumberBuffer")
    }
}

impl Clone for NumberBuffer {
    fn clone(&self) -> NumberBuffer {
        NumberBuffer::default()
    }
}

/// Appends the shortest decimal that reads back to `value` (values here are finite; a non-finite
/// time is written as `nan`/`inf` by the standard formatter).
fn push_number(out: &mut Vec<u8>, buffer: &mut NumberBuffer, value: f64) {
    if value.is_finite() {
        out.extend_from_slice(buffer.0.format_finite(value).as_bytes());
    } else {
        let _ = write!(out, "{value}");
    }
}

impl CompensatedCsvWriter {
    /// Fails when the calibration's `K` cannot be inverted.
    pub fn new(calibration: &Calibration) -> Result<CompensatedCsvWriter> {
        let inverse = calibration.model.inverse_matrix()?;
        Ok(CompensatedCsvWriter {
            model: calibration.model.clone(),
            inverse,
            header_written: false,
            rows: 0,
            number: NumberBuffer::default(),
            thermal: None,
        })
    }

    /// A writer that compensates each sample at its temperature through `thermal`: the log's
    /// temperature column, else `temperature_c` for every sample.
    pub fn thermal(
        calibration: &Calibration,
        thermal: &ThermalModel,
        temperature_c: Option<f64>,
    ) -> Result<CompensatedCsvWriter> {
        if let Some(t) = temperature_c {
            crate::limits::check_temperature("temperature", t)?;
        }
        let mut writer = CompensatedCsvWriter::new(calibration)?;
        writer.thermal =
            Some(Thermal { model: thermal.clone(), fixed_c: temperature_c, outside: 0, last: None });
        Ok(writer)
    }

    /// Samples compensated outside the thermal model's calibrated range so far.
    pub fn outside(&self) -> u64 {
        self.thermal.as_ref().map_or(0, |t| t.outside)
    }

    /// The warning about samples outside the calibrated temperature range, when there were any.
    pub fn warning(&self) -> Option<String> {
        let thermal = self.thermal.as_ref()?;
        (thermal.outside > 0).then(|| {
            format!(
                "{} of {} samples lie outside the calibrated temperature range {} to {} °C: their \
                 compensation extrapolates the thermal polynomials and is not covered by the calibration",
                thermal.outside,
                self.rows,
                crate::session::trimmed(thermal.model.range_c.0, 2),
                crate::session::trimmed(thermal.model.range_c.1, 2)
            )
        })
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Appends the rows of `block` to `out`, and the header before the first block.
    ///
    /// On error nothing of this block is kept in `out`.
    pub fn write_block(&mut self, block: &SampleBlock, out: &mut Vec<u8>) -> Result<()> {
        self.write_rows(block, 0, block.len(), out)
    }

    /// As [`CompensatedCsvWriter::write_block`] for the samples `start..end` of `block` only, so a
    /// caller can flush `out` between slices of a large block. Slices must come in order.
    pub fn write_rows(
        &mut self,
        block: &SampleBlock,
        start: usize,
        end: usize,
        out: &mut Vec<u8>,
    ) -> Result<()> {
        let length = block.len();
        if block.channels.iter().any(|c| c.len() != length) {
            return Err(Error::data("sample block channels differ in length"));
        }
        let end = end.min(length);
        if start >= end {
            return Ok(());
        }
        let has_time = block.time_s.len() == length;
        if !self.header_written {
            out.extend_from_slice(if has_time { b"t,ax,ay,az\n" } else { b"sample,ax,ay,az\n" });
            self.header_written = true;
        }
        let rollback = out.len();
        let has_temperature = block.temperature_c.len() == length;
        if let Some(thermal) = &self.thermal
            && !has_temperature
            && thermal.fixed_c.is_none()
        {
            return Err(Error::invalid(
                "temperature",
                "the calibration has a thermal model and the log has no temperature column: give the \
                 log's temperature with --temperature C, or name its column with --temperature-column",
            ));
        }
        let outside_before = self.outside();
        for i in start..end {
            let u = [block.channels[0][i], block.channels[1][i], block.channels[2][i]];
            let sample = block.first_sample + i as u64;
            let compensated = match self.thermal.as_mut() {
                None => self.model.compensate_with_inverse(&self.inverse, u),
                Some(thermal) => {
                    let t = if has_temperature {
                        block.temperature_c[i]
                    } else {
                        thermal.fixed_c.unwrap_or(f64::NAN)
                    };
                    if !t.is_finite() {
                        out.truncate(rollback);
                        return Err(Error::data(format!(
                            "sample {sample} (counted from 0): the temperature is not finite"
                        )));
                    }
                    if !thermal.model.covers(t) {
                        thermal.outside += 1;
                    }
                    if thermal.last.as_ref().is_none_or(|(last, _, _)| *last != t) {
                        let model = thermal.model.model_at(t);
                        match model.inverse_matrix() {
                            Ok(inverse) => thermal.last = Some((t, model, inverse)),
                            Err(error) => {
                                out.truncate(rollback);
                                if let Some(thermal) = self.thermal.as_mut() {
                                    thermal.outside = outside_before;
                                }
                                return Err(Error::data(format!(
                                    "sample {sample} (counted from 0): at {t} °C: {error}"
                                )));
                            }
                        }
                    }
                    match &thermal.last {
                        Some((_, model, inverse)) => model.compensate_with_inverse(inverse, u),
                        None => Err(Error::data("no thermal model")),
                    }
                }
            };
            let a = match compensated {
                Ok(a) if a.iter().all(|v| v.is_finite()) => a,
                Ok(_) => {
                    out.truncate(rollback);
                    return Err(Error::data(format!(
                        "sample {sample} (counted from 0): the compensated value overflows"
                    )));
                }
                Err(error) => {
                    out.truncate(rollback);
                    return Err(Error::data(format!("sample {sample} (counted from 0): {error}")));
                }
            };
            if has_time {
                push_number(out, &mut self.number, block.time_s[i]);
            } else {
                // Writing into a Vec cannot fail.
                let _ = write!(out, "{sample}");
            }
            for value in a {
                out.push(b',');
                push_number(out, &mut self.number, value);
            }
            out.push(b'\n');
        }
        self.rows += (end - start) as u64;
        Ok(())
    }

    /// Ends the stream: writes the header if no sample came.
    pub fn finish(&mut self, out: &mut Vec<u8>) {
        if !self.header_written {
            out.extend_from_slice(b"t,ax,ay,az\n");
            self.header_written = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::centrifuge12;
    use crate::solve::{FitSummary, Method};

    fn calibration(second_order: Option<[f64; 3]>) -> Calibration {
        // Table 2 of Zhang et al. (2022), V and V/g.
        let mut model = SensorModel::linear(
            [2.44773, 2.50304, 2.48719],
            [[0.02202, -0.00032, -0.00013], [-0.00069, 0.04365, 0.00048], [-0.00127, -0.00059, 0.04367]],
        );
        model.second_order = second_order;
        Calibration {
            fit: FitSummary { condition: 2.0, plateaus: 48, ..FitSummary::default() },
            ..Calibration::new(Method::Lsq, model, centrifuge12(), "V", "")
        }
    }

    fn block(first_sample: u64, inputs: &[[f64; 3]], model: &SensorModel, with_time: bool) -> SampleBlock {
        let mut block = SampleBlock { first_sample, ..SampleBlock::default() };
        for (i, a) in inputs.iter().enumerate() {
            let u = model.output(*a);
            for (channel, value) in block.channels.iter_mut().zip(u) {
                channel.push(value);
            }
            if with_time {
                block.time_s.push((first_sample + i as u64) as f64 * 0.001);
            }
        }
        block
    }

    fn parse(text: &str) -> Vec<Vec<f64>> {
        text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect()
    }

    #[test]
    fn streams_blocks_and_recovers_inputs() {
        for second_order in [None, Some([0.0000010, 0.0000039, 0.00000057])] {
            let calibration = calibration(second_order);
            let inputs = [[27.78, -1.0, 0.0], [0.0, 0.0, 1.0], [-100.0, 50.0, 99.0]];
            let mut writer = CompensatedCsvWriter::new(&calibration).unwrap();
            let mut out = Vec::new();
            writer.write_block(&block(0, &inputs[..2], &calibration.model, true), &mut out).unwrap();
            writer.write_block(&block(2, &inputs[2..], &calibration.model, true), &mut out).unwrap();
            writer.finish(&mut out);
            let text = String::from_utf8(out).unwrap();
            assert!(text.starts_with("t,ax,ay,az\n"), "{text}");
            let rows = parse(&text);
            assert_eq!(rows.len(), 3);
            assert_eq!(writer.rows(), 3);
            for (row, a) in rows.iter().zip(inputs) {
                for axis in 0..3 {
                    assert!((row[axis + 1] - a[axis]).abs() < 1e-9, "{row:?} vs {a:?}");
                }
            }
            assert_eq!(rows[2][0], 0.002);
            // Numbers read back to the very values the model gives.
            for (row, a) in rows.iter().zip(inputs) {
                let exact = calibration.model.compensate(calibration.model.output(a)).unwrap();
                assert_eq!(&row[1..], &exact[..]);
            }
        }
    }

    #[test]
    fn slices_give_the_same_text_as_whole_blocks() {
        let calibration = calibration(Some([0.0000010, 0.0000039, 0.00000057]));
        let inputs: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, -(i as f64), 0.5]).collect();
        let data = block(3, &inputs, &calibration.model, true);
        let mut whole = Vec::new();
        CompensatedCsvWriter::new(&calibration).unwrap().write_block(&data, &mut whole).unwrap();
        let mut writer = CompensatedCsvWriter::new(&calibration).unwrap();
        let mut sliced = Vec::new();
        for start in (0..10).step_by(3) {
            writer.write_rows(&data, start, start + 3, &mut sliced).unwrap();
        }
        assert_eq!(sliced, whole);
        assert_eq!(writer.rows(), 10);
    }

    #[test]
    fn without_time_the_sample_number_is_written() {
        let calibration = calibration(None);
        let mut writer = CompensatedCsvWriter::new(&calibration).unwrap();
        let mut out = Vec::new();
        writer.write_block(&block(7, &[[1.0, 2.0, 3.0]], &calibration.model, false), &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.starts_with("sample,ax,ay,az\n7,"), "{text}");
    }

    #[test]
    fn empty_stream_has_a_header() {
        let mut writer = CompensatedCsvWriter::new(&calibration(None)).unwrap();
        let mut out = Vec::new();
        writer.write_block(&SampleBlock::default(), &mut out).unwrap();
        writer.finish(&mut out);
        assert_eq!(out, b"t,ax,ay,az\n");
    }

    #[test]
    fn failures_name_the_sample_and_keep_nothing() {
        // A strong negative K2 on x: outputs past the parabola's vertex have no real solution.
        let calibration = calibration(Some([-0.01, 0.0, 0.0]));
        let mut writer = CompensatedCsvWriter::new(&calibration).unwrap();
        let mut out = Vec::new();
        let mut bad = block(40, &[[0.0; 3], [0.0; 3]], &calibration.model, true);
        bad.channels[0][1] = 100.0;
        let error = writer.write_block(&bad, &mut out).unwrap_err().to_string();
        assert!(error.contains("sample 41"), "{error}");
        assert!(error.contains("did not converge") || error.contains("singular"), "{error}");
        assert_eq!(out, b"t,ax,ay,az\n");
        let mut not_finite = block(0, &[[0.0; 3]], &calibration.model, false);
        not_finite.channels[2][0] = f64::NAN;
        assert!(writer.write_block(&not_finite, &mut out).unwrap_err().to_string().contains("sample 0"));
    }

    #[test]
    fn singular_calibrations_are_refused() {
        let mut calibration = calibration(None);
        calibration.model.matrix[1] = calibration.model.matrix[0];
        assert!(CompensatedCsvWriter::new(&calibration).is_err());
    }
}
