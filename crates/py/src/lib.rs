//! The Python package `gagrasp` (its native module `gagrasp._gagrasp`): sampling with a trained
//! model, the physics evaluator, refinement, grasp files and hand points, numpy in and out, over
//! the same library functions the `gagrasp` binary calls. Every call checks its arguments before
//! any work, releases the GIL while it works, and raises a Python exception for every failure,
//! a panic included ([`errors`]).

use pyo3::prelude::*;

mod errors;
mod evaluate;
mod grasps;
mod inputs;
mod options;
mod outputs;
mod refine;
mod sampling;
mod shadowhand;
mod trained;

/// candle's large temporaries are slow under the system allocator (docs: STACK_NOTES).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The sampling options of `Model.sample` with their defaults (those of `gagrasp sample`).
#[pyfunction]
fn sampler_defaults(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    sampling::defaults(py)
}

/// The physics engines this module can evaluate on (`evaluate(..., engine=)`): "rapier", and
/// "mujoco" when the module was built with the `mujoco` feature.
#[pyfunction]
fn engines() -> Vec<&'static str> {
    sim::Engine::ALL
        .into_iter()
        .filter(|e| e.is_available())
        .map(sim::Engine::name)
        .collect()
}

#[pymodule]
fn _gagrasp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    gatr::threads::single_candle_pool();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<trained::Model>()?;
    m.add_function(wrap_pyfunction!(sampler_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(engines, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(refine::refine, m)?)?;
    m.add_function(wrap_pyfunction!(grasps::load_grasps, m)?)?;
    m.add_function(wrap_pyfunction!(grasps::save_grasps, m)?)?;
    m.add_function(wrap_pyfunction!(grasps::hand_points, m)?)?;
    Ok(())
}
