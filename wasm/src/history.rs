//! The page's history view (issue 18): calibration documents (from a history that
//! `accelcal history export` wrote, or kept in this browser) grouped per serial, each sensor's drift
//! and status from the core, and each parameter's history plotted by the core's drift plot. Only
//! strings cross: the documents, JSON text of the history documents, SVG text.

use crate::js_error;
use accelcal::export::svg::drift::drift_plots;
use accelcal::formats::history_json::{SensorDocument, SensorSummaryDocument, documents_of_export, to_json};
use accelcal::history::{Date, SensorHistory, histories_of_documents, history_of_serial};
use serde::Serialize;
use wasm_bindgen::prelude::*;

/// Every sensor's history from `documents` (the core's grouping), with the documents skipped.
pub fn histories(documents: &[String], today: &str) -> Result<(Vec<SensorHistory>, usize), String> {
    let today = Date::parse(today, "today").map_err(|e| e.to_string())?;
    histories_of_documents(documents, None, today).map_err(|e| e.to_string())
}

#[derive(Serialize)]
struct SensorsJs {
    sensors: Vec<SensorSummaryDocument>,
    skipped: usize,
}

fn history_of(documents: &[String], serial: &str, today: &str) -> Result<SensorHistory, JsError> {
    history_of_serial(documents, None, serial, Date::parse(today, "today").map_err(js_error)?)
        .map_err(js_error)
}

/// The calibration documents of an exported history (`accelcal history export`).
#[wasm_bindgen(js_name = historyDocumentsOfExport)]
pub fn history_documents_of_export(text: &str) -> Result<Vec<String>, JsError> {
    documents_of_export(text).map_err(js_error)
}

/// JSON text `{"sensors": [...], "skipped": n}`: each sensor as `accelcal history list --json` gives it.
#[wasm_bindgen(js_name = historySensors)]
pub fn history_sensors(documents: Vec<String>, today: &str) -> Result<String, JsError> {
    let (histories, skipped) = histories(&documents, today).map_err(js_error)?;
    let sensors = histories.iter().map(SensorSummaryDocument::from_history).collect();
    Ok(to_json(&SensorsJs { sensors, skipped }))
}

/// One sensor's history as `accelcal history show --json` gives it (JSON text).
#[wasm_bindgen(js_name = historySensor)]
pub fn history_sensor(documents: Vec<String>, serial: &str, today: &str) -> Result<String, JsError> {
    Ok(to_json(&SensorDocument::from_history(&history_of(&documents, serial, today)?)))
}

/// Each parameter's history of one sensor as SVG text, in the parameters' order.
#[wasm_bindgen(js_name = historyPlots)]
pub fn history_plots(documents: Vec<String>, serial: &str, today: &str) -> Result<Vec<String>, JsError> {
    drift_plots(&history_of(&documents, serial, today)?).into_iter().map(|p| p.map_err(js_error)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use accelcal::formats::calibration_json::{CalibrationExtras, write_calibration_record};
    use accelcal::formats::history_json::{EXPORT_FORMAT, HistoryExportDocument};
    use accelcal::plan::tumble6;
    use accelcal::simulate::plateaus::{Physics, PlateauNoise, noisy_plateaus_from_model, table2_model};
    use accelcal::solve::{SolveOptions, calibrate};

    fn document(serial: &str, date: &str, seed: u64) -> String {
        let plan = tumble6();
        let noise = PlateauNoise { std: [1e-3; 3], count: 100, seed };
        let plateaus =
            noisy_plateaus_from_model(&plan, &table2_model(), Physics::PerElement, &noise).unwrap();
        let solution = calibrate(&plan, &plateaus, &SolveOptions::default()).unwrap();
        let mut extras = CalibrationExtras { plateaus, ..CalibrationExtras::default() };
        extras.meta.insert("serial".into(), serial.into());
        extras.meta.insert("date".into(), date.into());
        write_calibration_record(&solution.calibration, &extras)
    }

    #[test]
    fn documents_group_per_serial_and_unidentified_ones_are_skipped() {
        let mut documents: Vec<String> = ["2021-01-01", "2022-01-01", "2023-01-01"]
            .iter()
            .enumerate()
            .map(|(i, d)| document("A<1>", d, i as u64 + 1))
            .collect();
        documents.push(document("B2", "2022-06-01", 9));
        documents.push(documents[3].replacen("\"serial\": \"B2\"", "\"operator\": \"B2\"", 1));
        let (histories, skipped) = histories(&documents, "2023-06-01").unwrap();
        assert_eq!(skipped, 1);
        assert_eq!(
            histories.iter().map(|h| (h.serial.as_str(), h.records.len())).collect::<Vec<_>>(),
            vec![("A<1>", 3), ("B2", 1)]
        );
        let export = HistoryExportDocument {
            format: EXPORT_FORMAT.into(),
            version: 1,
            today: "2023-06-01".into(),
            sensors: Vec::new(),
            records: documents[..3]
                .iter()
                .enumerate()
                .map(|(i, d)| accelcal::formats::history_json::RecordDocument {
                    id: i as i64 + 1,
                    serial: "A<1>".into(),
                    date: String::new(),
                    sha256: String::new(),
                    source_sha256: None,
                    added_at: String::new(),
                    added_by: String::new(),
                    supersedes: (i == 2).then_some(1),
                    reason: (i == 2).then(|| "fixed".to_string()),
                    document: d.clone(),
                })
                .collect(),
        };
        let kept = documents_of_export(&to_json(&export)).unwrap();
        assert_eq!(kept, vec![documents[1].clone(), documents[2].clone()]);
        assert!(documents_of_export("{\"format\": \"x\"}").is_err());
    }
}
