//! Compensated CSV, streamed: raw-log bytes in, CSV of the compensated inputs (g) out, chunk by chunk.

use crate::api::read_calibration;
use crate::js_error;
use accelcal::export::compensated_csv;
use accelcal::formats::calibration_json::read_calibration_record;
use accelcal::raw::reader::RawReader;
use accelcal::session::ReadSettings;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(js_name = CompensatedCsvWriter)]
#[derive(Debug)]
pub struct CompensatedCsvWriterJs {
    reader: RawReader,
    writer: compensated_csv::CompensatedCsvWriter,
}

#[wasm_bindgen(js_class = CompensatedCsvWriter)]
impl CompensatedCsvWriterJs {
    #[wasm_bindgen(constructor)]
    pub fn new(
        #[wasm_bindgen(unchecked_param_type = "Calibration")] calibration: JsValue,
        #[wasm_bindgen(unchecked_param_type = "ReadOptions")] options: JsValue,
        record: Option<String>,
        temperature: Option<f64>,
    ) -> Result<CompensatedCsvWriterJs, JsError> {
        let calibration = read_calibration(calibration)?;
        let options: ReadSettings = crate::from_js("read options", options)?;
        let reader = RawReader::new(options.read_options().map_err(js_error)?);
        // A thermal model in the calibration JSON: each sample at its temperature, or `temperature`.
        let thermal = match record.as_deref() {
            Some(text) => read_calibration_record(text).map_err(js_error)?.1.thermal,
            None => None,
        };
        let writer = match &thermal {
            Some(thermal) => {
                compensated_csv::CompensatedCsvWriter::thermal(&calibration, thermal, temperature)
            }
            None => compensated_csv::CompensatedCsvWriter::new(&calibration),
        }
        .map_err(js_error)?;
        Ok(CompensatedCsvWriterJs { reader, writer })
    }

    /// Feeds the next bytes of the raw log; returns the CSV rows they completed.
    pub fn push(&mut self, chunk: &[u8]) -> Result<Vec<u8>, JsError> {
        let block = self.reader.push(chunk).map_err(js_error)?;
        let mut out = Vec::new();
        self.writer.write_block(&block, &mut out).map_err(js_error)?;
        Ok(out)
    }

    /// Samples outside the calibrated temperature range, said with their count; null when none.
    pub fn warning(&self) -> Option<String> {
        self.writer.warning()
    }

    /// Ends the log; returns the last rows.
    pub fn finish(&mut self) -> Result<Vec<u8>, JsError> {
        let block = self.reader.finish().map_err(js_error)?;
        let mut out = Vec::new();
        self.writer.write_block(&block, &mut out).map_err(js_error)?;
        self.writer.finish(&mut out);
        Ok(out)
    }
}
