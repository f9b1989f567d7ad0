//! The simulation settings a user gives (the CLI's flags, the page's options, Python's keywords),
//! mapped once to a simulator: a campaign under a plan with positions, or a hand-held session for a
//! free plan.

use super::handheld::{Handheld, HandheldConfig};
use super::{Simulation, SimulationConfig, ThermalSimulation, Truth};
use crate::raw::SampleBlock;
use crate::{Error, Plan, Result, SensorModel, Vec3};

/// Each unset value keeps the simulator's default.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationSettings {
    /// The sensor; [`SimulationConfig`]'s (the paper's Table 2 sensor with its K2) when unset.
    pub model: Option<SensorModel>,
    /// Leave out the sensor's second-order terms.
    pub linear: bool,
    pub seed: u64,
    pub rate_hz: Option<f64>,
    /// Each steady set point and each at-rest step (s).
    pub hold_s: Option<f64>,
    /// White noise per channel (output unit, standard deviation).
    pub noise_std: Option<Vec3>,
    /// Campaigns only: the logger's AR(1) low-pass coefficient, flicker σ, bias random walk per √h.
    pub low_pass: Option<f64>,
    pub flicker: Option<f64>,
    pub random_walk: Option<f64>,
    pub time_column: bool,
    /// Campaigns only: a thermal sensor through a temperature profile.
    pub thermal: Option<ThermalSimulation>,
}

impl Default for SimulationSettings {
    fn default() -> SimulationSettings {
        let defaults = SimulationConfig::default();
        SimulationSettings {
            model: None,
            linear: false,
            seed: defaults.seed,
            rate_hz: None,
            hold_s: None,
            noise_std: None,
            low_pass: None,
            flicker: None,
            random_walk: None,
            time_column: defaults.time_column,
            thermal: None,
        }
    }
}

/// A simulated log being made: a campaign, or a hand-held session for a free plan.
#[derive(Debug)]
pub enum SimulatedLog {
    Campaign(Box<Simulation>),
    Handheld(Box<Handheld>),
}

impl SimulationSettings {
    /// The simulator of `plan` under these settings; settings that apply to campaigns only are
    /// refused for a free plan (naming the first).
    pub fn simulate(&self, plan: &Plan) -> Result<SimulatedLog> {
        let mut model = self.model.clone().unwrap_or_else(|| SimulationConfig::default().model);
        if self.linear {
            model.second_order = None;
        }
        if plan.is_free() {
            let campaign_only = [
                ("low pass", self.low_pass.is_some()),
                ("flicker", self.flicker.is_some()),
                ("random walk", self.random_walk.is_some()),
                ("thermal sensor", self.thermal.is_some()),
            ];
            if let Some((name, _)) = campaign_only.iter().find(|(_, given)| *given) {
                return Err(Error::invalid(
                    *name,
                    "applies to centrifuge and tumble campaigns, not to a free plan's hand-held session",
                ));
            }
            let defaults = HandheldConfig::default();
            let config = HandheldConfig {
                model,
                noise_std: self.noise_std.unwrap_or(defaults.noise_std),
                rate_hz: self.rate_hz.unwrap_or(defaults.rate_hz),
                hold_s: self.hold_s.unwrap_or(defaults.hold_s),
                seed: self.seed,
                time_column: self.time_column,
                ..defaults
            };
            return Ok(SimulatedLog::Handheld(Box::new(Handheld::new(&config)?)));
        }
        let defaults = SimulationConfig::default();
        let hold_s = self.hold_s.unwrap_or(defaults.hold_s);
        let config = SimulationConfig {
            model,
            seed: self.seed,
            time_column: self.time_column,
            rate_hz: self.rate_hz.unwrap_or(defaults.rate_hz),
            hold_s,
            rest_s: self.hold_s.unwrap_or(defaults.rest_s),
            noise_std: self.noise_std.unwrap_or(defaults.noise_std),
            noise_low_pass: self.low_pass.unwrap_or(defaults.noise_low_pass),
            flicker_std: self.flicker.map_or(defaults.flicker_std, |f| [f; 3]),
            bias_walk_per_sqrt_hour: self.random_walk.map_or(defaults.bias_walk_per_sqrt_hour, |w| [w; 3]),
            thermal: self.thermal.clone(),
            ..defaults
        };
        Ok(SimulatedLog::Campaign(Box::new(Simulation::new(plan, &config)?)))
    }
}

impl SimulatedLog {
    pub fn total_samples(&self) -> u64 {
        match self {
            SimulatedLog::Campaign(s) => s.total_samples(),
            SimulatedLog::Handheld(s) => s.total_samples(),
        }
    }

    pub fn rate_hz(&self) -> f64 {
        match self {
            SimulatedLog::Campaign(s) => s.config().rate_hz,
            SimulatedLog::Handheld(s) => s.config().rate_hz,
        }
    }

    /// Whether the log has a time column, and a temperature column (a thermal campaign).
    pub fn columns(&self) -> (bool, bool) {
        match self {
            SimulatedLog::Campaign(s) => (s.config().time_column, s.config().thermal.is_some()),
            SimulatedLog::Handheld(s) => (s.config().time_column, false),
        }
    }

    /// Fills `block` with up to `max_samples` next samples; false at the end of the log.
    pub fn fill_block(&mut self, block: &mut SampleBlock, max_samples: usize) -> bool {
        match self {
            SimulatedLog::Campaign(s) => s.fill_block(block, max_samples),
            SimulatedLog::Handheld(s) => s.fill_block(block, max_samples),
        }
    }

    /// The next block of up to `max_samples` samples, or `None` at the end of the log.
    pub fn next_block(&mut self, max_samples: usize) -> Option<SampleBlock> {
        match self {
            SimulatedLog::Campaign(s) => s.next_block(max_samples),
            SimulatedLog::Handheld(s) => s.next_block(max_samples),
        }
    }

    pub fn truth(&self) -> Truth {
        match self {
            SimulatedLog::Campaign(s) => s.truth(),
            SimulatedLog::Handheld(s) => s.truth(),
        }
    }
}
