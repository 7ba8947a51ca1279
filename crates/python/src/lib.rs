//! `serpens._native`: the extension module of the Python package `serpens`
//! (built by maturin from this crate; the package's Python half is in
//! `python/serpens/`).
//!
//! - [`simulation`]: `Simulation`, a scene stepped from Python, its state
//!   as NumPy arrays, its parameters changed as a scene's transitions do;
//! - [`environment`]: the learning environment's core (action, observation,
//!   reward, termination), in Rust so that no Python runs inside a step;
//! - [`gym`]: its classes, `EnvSpec`, `Environment` and `EnvironmentBatch`
//!   (N worlds across threads), which `serpens.gym` wraps for Gymnasium.
//!
//! Every step releases the GIL. Bad input raises `ValueError` with the
//! message the command line prints; a run that fails raises
//! `serpens.SimulationError`.

use pyo3::prelude::*;

mod environment;
mod gym;
mod session;
mod simulation;

pyo3::create_exception!(
    serpens,
    SimulationError,
    pyo3::exceptions::PyRuntimeError,
    "A run that failed: the CPG or the physics diverged (when and where in the message)."
);

/// The preset scenes' names (`serpens list`).
#[pyfunction]
fn presets() -> Vec<&'static str> {
    serpens_scene::presets::names(serpens_scene::presets::PresetKind::Scene)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<gym::PyEnvSpec>()?;
    m.add_class::<gym::PyEnvironment>()?;
    m.add_class::<gym::PyEnvironmentBatch>()?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    Ok(())
}
