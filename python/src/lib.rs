//! `import tendon`: the Python module over the same model files, solver and simulator as
//! the CLI, the FMU and the C ABI. A thin shell: models are read and changed by
//! `tendon-model` (the CLI's path), solved and reported by `tendon_model::solve`, stepped
//! by `tendon-core`'s `Simulator`; this crate converts between Python and those types and
//! turns their errors into exceptions.
//!
//! Errors: a refused model, value, id or shape raises `ValueError` with the message the CLI
//! prints (file, field, value, limit); a posture without equilibrium raises
//! `tendon.NotConverged` from `Model.solve` and `Simulator.step`, and is a row flag in
//! `Model.sweep`.

mod fit;
mod model;
mod simulator;
mod thesis;

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    _tendon,
    NotConverged,
    PyRuntimeError,
    "The solver found no equilibrium: the message says why (iterations, residual)."
);

/// A `ValueError` with `message`.
pub(crate) fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// The compiled capacity of the networks the module solves: the CLI's, so both give the
/// same numbers for the same model.
pub(crate) const MAX_NODES: usize = 32;
pub(crate) const MAX_ELEMENTS: usize = 64;
/// Joints a simulator holds.
pub(crate) const MAX_JOINTS: usize = 16;

#[pymodule]
fn _tendon(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NotConverged", m.py().get_type::<NotConverged>())?;
    m.add_class::<model::Model>()?;
    m.add_class::<model::Solution>()?;
    m.add_class::<model::Sweep>()?;
    m.add_class::<simulator::Simulator>()?;
    m.add_class::<fit::FitResult>()?;
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    m.add_class::<fit::DesignResult>()?;
    m.add_function(wrap_pyfunction!(fit::design, m)?)?;
    m.add_function(wrap_pyfunction!(thesis::thesis_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(thesis::thesis_muscle, m)?)?;
    m.add("MAX_NODES", MAX_NODES)?;
    m.add("MAX_ELEMENTS", MAX_ELEMENTS)?;
    m.add("MAX_JOINTS", MAX_JOINTS)?;
    Ok(())
}
