//! `accelcal.plans()`, `accelcal.plan(...)`, the `Plan` object, and `accelcal.simulate(...)`.

use crate::errors;
use accelcal::formats::plan_toml::{read_plan_toml, write_plan_toml};
use accelcal::plan::{PRESET_NAMES, Rig, preset};
use accelcal::raw::SampleBlock;
use accelcal::simulate::SimulationSettings;
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::prelude::*;

/// A calibration plan: the rig, the positions and their steps. Pass it as `plan=` or print its
/// TOML (`to_toml()`) to edit.
#[derive(Debug)]
#[pyclass(frozen, module = "accelcal")]
pub struct Plan {
    plan: accelcal::Plan,
}

impl Plan {
    pub fn toml(&self) -> String {
        write_plan_toml(&self.plan)
    }
}

#[pymethods]
impl Plan {
    #[getter]
    fn name(&self) -> String {
        self.plan.name.clone()
    }

    #[getter]
    fn description(&self) -> String {
        self.plan.description.clone()
    }

    /// "centrifuge" or "gravity field".
    #[getter]
    fn rig(&self) -> &'static str {
        match self.plan.rig {
            Rig::Centrifuge(_) => "centrifuge",
            Rig::GravityField { .. } => "gravity field",
        }
    }

    /// Local gravity (m/s²).
    #[getter]
    fn gravity(&self) -> f64 {
        self.plan.rig.gravity_m_s2()
    }

    /// The positions' labels.
    #[getter]
    fn positions(&self) -> Vec<String> {
        self.plan.positions.iter().map(|p| p.label.clone()).collect()
    }

    /// Each position's set points (g).
    #[getter]
    fn steps(&self) -> Vec<(String, Vec<f64>)> {
        self.plan.positions.iter().map(|p| (p.label.clone(), p.steps_g.clone())).collect()
    }

    /// The plan as TOML (what `accelcal plan show` prints).
    fn to_toml(&self) -> String {
        self.toml()
    }

    fn __repr__(&self) -> String {
        format!(
            "<accelcal.Plan {} ({}, {} positions, {} steps)>",
            self.plan.name,
            self.rig(),
            self.plan.positions.len(),
            self.plan.step_count()
        )
    }
}

/// The preset plans' names: centrifuge12 (the paper's), tumble6 (imucal's six positions), free.
#[pyfunction]
pub fn plans() -> Vec<&'static str> {
    PRESET_NAMES.to_vec()
}

/// A plan: a preset name, a plan TOML file, or plan TOML text; `gravity` (m/s²) overrides the plan's.
#[pyfunction]
#[pyo3(signature = (name_or_toml, gravity=None))]
pub fn plan(name_or_toml: &str, gravity: Option<f64>) -> PyResult<Plan> {
    // Plan text or a name/path, as the core's sniff tells plan TOML from anything else.
    let looks_like_toml = accelcal::formats::sniff::sniff("", name_or_toml.as_bytes(), None)
        .is_ok_and(|s| s.kind == accelcal::formats::sniff::InputKind::PlanToml);
    if preset(name_or_toml).is_some() || !looks_like_toml {
        return accelcal_cli::input::load_plan(name_or_toml, gravity)
            .map(|plan| Plan { plan })
            .map_err(errors::failure);
    }
    let mut plan = read_plan_toml(name_or_toml).map_err(errors::core)?;
    if let Some(gravity) = gravity {
        accelcal_cli::input::check_gravity(gravity).map_err(errors::failure)?;
        plan.rig.set_gravity_m_s2(gravity);
    }
    plan.validate().map_err(errors::core)?;
    Ok(Plan { plan })
}

/// What a file is, by the core's decision from its name and first bytes (the CLI's and the page's):
/// `{"kind": "raw-log" | "labelled-log" | "imucal-session" | "plateau-table" | "calibration-json" |
/// "imucal-json" | "plan-toml", "description": ..., "label": ...}`.
#[pyfunction]
#[pyo3(signature = (name, head, label=None))]
pub fn sniff(
    name: &str,
    head: &[u8],
    label: Option<&str>,
) -> PyResult<std::collections::BTreeMap<&'static str, Option<String>>> {
    let found = accelcal::formats::sniff::sniff(name, head, label).map_err(errors::core)?;
    Ok([
        ("kind", Some(found.kind.name().to_string())),
        ("description", Some(found.kind.describe().to_string())),
        ("label", found.label),
    ]
    .into_iter()
    .collect())
}

/// Samples per block taken from the simulator.
const BLOCK_SAMPLES: usize = 1 << 16;

/// A simulated campaign under a plan (the paper's sensor by default, with its K2), as the CLI's
/// `accelcal simulate` writes it: an N×4 array (t in s, ux, uy, uz), or N×3 with `time=False`.
/// A free plan gives a hand-held session in random orientations.
#[pyfunction]
#[pyo3(signature = (plan="centrifuge12", *, seed=1, rate=None, hold=None, noise=None, linear=false, time=true, gravity=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    plan: &str,
    seed: u64,
    rate: Option<f64>,
    hold: Option<f64>,
    noise: Option<f64>,
    linear: bool,
    time: bool,
    gravity: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let plan = accelcal_cli::input::load_plan(plan, gravity).map_err(errors::failure)?;
    // The core checks the values, as for the CLI.
    let settings = SimulationSettings {
        linear,
        seed,
        rate_hz: rate,
        hold_s: hold,
        noise_std: noise.map(|n| [n; 3]),
        time_column: time,
        ..SimulationSettings::default()
    };
    let width = if time { 4 } else { 3 };
    let values = py.detach(|| -> accelcal::Result<Vec<f64>> {
        let mut simulation = settings.simulate(&plan)?;
        let mut block = SampleBlock::default();
        let mut values = Vec::new();
        while simulation.fill_block(&mut block, BLOCK_SAMPLES) {
            for i in 0..block.len() {
                if time {
                    values.push(block.time_s.get(i).copied().unwrap_or(0.0));
                }
                values.extend(block.channels.iter().map(|c| c[i]));
            }
        }
        Ok(values)
    });
    let values = values.map_err(errors::core)?;
    let rows = values.len() / width;
    let array = Array2::from_shape_vec((rows, width), values).map_err(|e| errors::message(e.to_string()))?;
    Ok(array.into_pyarray(py).into_any())
}
