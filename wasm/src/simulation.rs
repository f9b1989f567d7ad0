//! The seeded simulator as a stream of CSV bytes, for "Try the example" and the tests.

use crate::boundary::{ModelJs, PlanJs};
use crate::{from_js, js_error};
use accelcal::formats::truth_json::write_truth_json;
use accelcal::simulate::plateaus::{paper_calibration, table2_model};
use accelcal::simulate::{
    EXAMPLE_TEMPERATURES_C, SimulatedLog, SimulationSettings, TemperatureProfile, ThermalSimulation, csv,
    example_thermal_sensor,
};
use accelcal::{Error, SensorModel};
use serde::Deserialize;
use wasm_bindgen::prelude::*;

/// Samples per chunk of CSV (about 1.5 MB of text at 4 columns).
const CHUNK_SAMPLES: usize = 40_000;

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
struct SimulationOptionsJs {
    plan: PlanJs,
    /// "table2" (the default), "table3", or a model.
    model: Option<ModelChoice>,
    seed: Option<f64>,
    rate_hz: Option<f64>,
    hold_s: Option<f64>,
    noise_std: Option<[f64; 3]>,
    /// The temperature example: the core's example thermal sensor through its temperature steps.
    #[serde(default)]
    thermal_example: bool,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum ModelChoice {
    Named(String),
    Model(ModelJs),
}

fn model_of(choice: Option<ModelChoice>) -> Result<SensorModel, Error> {
    match choice {
        None => Ok(table2_model()),
        Some(ModelChoice::Named(name)) => Ok(paper_calibration(&name)?.model),
        Some(ModelChoice::Model(m)) => Ok(m.to_core()),
    }
}

/// A simulated campaign log, produced chunk by chunk as CSV bytes.
#[wasm_bindgen(js_name = Simulation)]
#[derive(Debug)]
pub struct SimulationJs {
    simulation: SimulatedLog,
    header_done: bool,
    time_column: bool,
    temperature_column: bool,
}

#[wasm_bindgen(js_class = Simulation)]
impl SimulationJs {
    /// `options`: the plan, the sensor ("table2" by default: Zhang et al. 2022, Table 2), seed, rate...
    #[wasm_bindgen(constructor)]
    pub fn new(
        #[wasm_bindgen(unchecked_param_type = "SimulationOptions")] options: JsValue,
    ) -> Result<SimulationJs, JsError> {
        let options: SimulationOptionsJs = from_js("simulation options", options)?;
        let plan = options.plan.to_core().map_err(js_error)?;
        let seed =
            options.seed.map(|seed| crate::whole_number("seed", seed)).transpose().map_err(js_error)?;
        let settings = SimulationSettings {
            model: Some(model_of(options.model).map_err(js_error)?),
            seed: seed.unwrap_or(SimulationSettings::default().seed),
            rate_hz: options.rate_hz,
            hold_s: options.hold_s,
            noise_std: options.noise_std,
            thermal: options.thermal_example.then(|| ThermalSimulation {
                sensor: example_thermal_sensor(),
                profile: TemperatureProfile::Steps(EXAMPLE_TEMPERATURES_C.to_vec()),
            }),
            ..SimulationSettings::default()
        };
        let simulation = settings.simulate(&plan).map_err(js_error)?;
        let (time_column, temperature_column) = simulation.columns();
        Ok(SimulationJs { simulation, header_done: false, time_column, temperature_column })
    }

    /// Samples the whole log has.
    #[wasm_bindgen(js_name = totalSamples)]
    pub fn total_samples(&self) -> f64 {
        self.simulation.total_samples() as f64
    }

    /// About how many bytes of CSV the log makes (for a progress bar).
    #[wasm_bindgen(js_name = estimatedBytes)]
    pub fn estimated_bytes(&self) -> f64 {
        self.simulation.total_samples() as f64 * if self.time_column { 40.0 } else { 30.0 }
    }

    /// The next chunk of CSV text, or `undefined` at the end.
    #[wasm_bindgen(js_name = nextChunk)]
    pub fn next_chunk(&mut self) -> Option<Vec<u8>> {
        let mut out = Vec::new();
        if !self.header_done {
            out.extend_from_slice(
                csv::header_with_temperature(self.time_column, self.temperature_column).as_bytes(),
            );
            self.header_done = true;
        }
        match self.simulation.next_block(CHUNK_SAMPLES) {
            Some(block) => csv::write_block(&mut out, &block, self.time_column),
            None if out.is_empty() => return None,
            None => {}
        }
        Some(out)
    }

    /// The truth of the simulation (model, noise, true segments) as JSON text.
    pub fn truth(&self) -> String {
        write_truth_json(&self.simulation.truth())
    }
}
