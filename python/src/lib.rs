//! The Python package `accelcal`: a front end that only converts. A path is read by the CLI's own
//! code (`accelcal_cli`: the same threads, hashing and messages), arrays and DataFrames go through
//! the core's session, and one call of the core (`record::calibrate`, through the CLI's
//! `record_of`) makes the calibration record that every method and property of `Calibration`
//! shows or writes.

mod calibration;
mod errors;
mod inputs;
mod options;
mod plans;
mod samples;

use pyo3::prelude::*;

// The allocator the CLI uses, for the Rust side of this module: the same reading code then costs the
// same here (Python's own objects keep Python's allocator).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Calibration of tri-axial accelerometers (centrifuge and gravity-field methods).
#[pymodule(name = "accelcal")]
fn accelcal_module(module: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = module.py();
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    module.add("AccelcalError", py.get_type::<errors::AccelcalError>())?;
    module.add("RefusedError", py.get_type::<errors::RefusedError>())?;
    module.add_class::<calibration::Calibration>()?;
    module.add_class::<plans::Plan>()?;
    module.add_function(wrap_pyfunction!(inputs::calibrate, module)?)?;
    module.add_function(wrap_pyfunction!(inputs::detect, module)?)?;
    module.add_function(wrap_pyfunction!(plans::plans, module)?)?;
    module.add_function(wrap_pyfunction!(plans::plan, module)?)?;
    module.add_function(wrap_pyfunction!(plans::simulate, module)?)?;
    module.add_function(wrap_pyfunction!(plans::sniff, module)?)?;
    Ok(())
}
