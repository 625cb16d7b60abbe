//! `ppsmc._native`: the Python extension module of ppsmc (PyO3). The Python package `ppsmc`
//! (`python/ppsmc/`) re-exports it and adds `ppsmc.sweep` with its local and Ray backends.
//!
//! | Python | Rust |
//! |---|---|
//! | `Scenario` (`from_toml`, `from_dict`, `run`, `controller`) | [`ppsmc_sim::scenario::Scenario`] |
//! | `RunResult` (NumPy signals, `metrics` = the `summary.json` entry) | [`ppsmc_sim::scenario::ScenarioRun`] |
//! | `Controller` (`start`, `update`, `update_into`, `reset`, `telemetry`) | [`ppsmc_sim::scenario::SliceController`] |
//! | `Sweep`, `SweepResult`, `merge`, `merge_dirs` | [`ppsmc_sim::sweep`] |
//! | `register_controller(name, factory)` | [`ppsmc_sim::scenario::Registry::controller`] |
//! | `ScenarioError(ValueError)`, `ControlError(RuntimeError)`, `SweepError(RuntimeError)` | the Rust errors |
//!
//! Built by maturin (`pip install ./python`); see `python/README.md`.

mod controller;
mod convert;
mod design;
mod errors;
mod registry;
mod scenario;
mod source;
mod sweep;
mod testing;

use pyo3::prelude::*;

/// The native part of the ``ppsmc`` package; use ``import ppsmc``.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<scenario::PyRunResult>()?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<sweep::PySweep>()?;
    m.add_class::<sweep::PySweepResult>()?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("ControlError", py.get_type::<errors::ControlError>())?;
    m.add("SweepError", py.get_type::<errors::SweepError>())?;
    m.add_function(wrap_pyfunction!(registry::register_controller, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::merge_results_py, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::merge_dirs, m)?)?;
    m.add_function(wrap_pyfunction!(testing::_rust_replay, m)?)?;
    m.add_function(wrap_pyfunction!(testing::_rust_step_ns, m)?)?;
    m.add_function(wrap_pyfunction!(testing::_rust_run_seconds, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MAX_JOINTS", ppsmc_sim::scenario::MAX_JOINTS)?;
    Ok(())
}
