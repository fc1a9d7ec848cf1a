//! The `modalspace._native` extension: a thin layer of conversions over
//! modal-core. The numerics live in modal-core; the Python-facing package
//! (`python/modalspace`) re-exports these classes.

// Python functions take many keyword arguments by design.
#![allow(clippy::too_many_arguments)]

mod beyond;
mod convert;
mod design;
mod frf;
mod interrupt;
mod mateqn;
mod model;
mod robust;
mod runtime;
mod signal;
mod sim;

use pyo3::prelude::*;

/// Runs the `modalspace` CLI (the same Rust code as the binary) on `argv`
/// (program name first) and returns its exit code. With
/// `handle_interrupts` (the console script), SIGINT and SIGTERM end the
/// process with exit code 130 after removing the hidden staging folder;
/// without it, the host process keeps its own handlers.
#[pyfunction]
#[pyo3(signature = (argv, *, handle_interrupts = false))]
fn cli_main(py: Python<'_>, argv: Vec<String>, handle_interrupts: bool) -> i32 {
    if handle_interrupts {
        // The console script owns its process: SIGINT/SIGTERM end it at once
        // (exit 130) after removing the staging folder of `--out`, as the binary does.
        modal_cli::handle_interrupts();
    }
    py.detach(|| modal_cli::run(argv))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // NumPy's C API now, not in the first long call: fetched there while a
    // Ctrl-C is pending, its import fails ("Failed to access NumPy array API
    // capsule").
    numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add_class::<model::PyModalModel>()?;
    m.add_class::<model::PyStateSpace>()?;
    m.add_class::<design::PyImscDesign>()?;
    m.add_class::<design::PyObserver>()?;
    m.add_class::<design::PyClosedLoop>()?;
    m.add_function(wrap_pyfunction!(design::place, m)?)?;
    m.add_function(wrap_pyfunction!(design::place_observer, m)?)?;
    m.add_function(wrap_pyfunction!(design::place_poles, m)?)?;
    m.add_function(wrap_pyfunction!(design::ctrb, m)?)?;
    m.add_function(wrap_pyfunction!(design::obsv, m)?)?;
    m.add_function(wrap_pyfunction!(design::pbh, m)?)?;
    m.add_function(wrap_pyfunction!(design::imsc_pole_placement, m)?)?;
    m.add_function(wrap_pyfunction!(design::imsc_optimal, m)?)?;
    m.add_function(wrap_pyfunction!(design::luenberger, m)?)?;
    m.add_function(wrap_pyfunction!(design::closed_loop, m)?)?;
    m.add_class::<design::PyStateFeedback>()?;
    for f in [
        wrap_pyfunction!(mateqn::care, m)?,
        wrap_pyfunction!(mateqn::dare, m)?,
        wrap_pyfunction!(mateqn::lyap, m)?,
        wrap_pyfunction!(mateqn::dlyap, m)?,
        wrap_pyfunction!(mateqn::gram, m)?,
        wrap_pyfunction!(mateqn::_solve_are, m)?,
        wrap_pyfunction!(mateqn::_solve_lyapunov, m)?,
        wrap_pyfunction!(design::lqr, m)?,
        wrap_pyfunction!(design::dlqr, m)?,
        wrap_pyfunction!(design::lqe, m)?,
        wrap_pyfunction!(design::dlqe, m)?,
        wrap_pyfunction!(design::coupled_pole_placement, m)?,
        wrap_pyfunction!(design::coupled_lqr, m)?,
        wrap_pyfunction!(design::kalman, m)?,
        wrap_pyfunction!(sim::lsim, m)?,
        wrap_pyfunction!(model::read_model, m)?,
    ] {
        m.add_function(f)?;
    }
    m.add_class::<signal::PySignal>()?;
    m.add_class::<runtime::PyRuntimeController>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(frf::frf, m)?)?;
    m.add_function(wrap_pyfunction!(cli_main, m)?)?;
    m.add_class::<robust::PyRobustProblem>()?;
    for f in [
        wrap_pyfunction!(beyond::placement, m)?,
        wrap_pyfunction!(beyond::butter_sos, m)?,
        wrap_pyfunction!(beyond::allocate, m)?,
        wrap_pyfunction!(beyond::force_limited_design, m)?,
        wrap_pyfunction!(beyond::closed_loop_filtered, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
