//! Simulation functions for Python.

use crate::convert::core_error;
use crate::convert::{
    array_shape, f64_array, f64_limits, f64_matrix, f64_vector, input_error, matrix_to_numpy, parse_name, u64_arg,
    usize_arg,
};
use crate::design::PyObserver;
use crate::interrupt::interruptible;
use crate::model::{parse_dof, parse_node, parse_quantity, tuple_items, PyModalModel, PyStateSpace};
use crate::runtime::{design_gain, PyRuntimeController};
use crate::signal::{sampled_signal, PySignal};
use faer::Mat;
use modal_core::design::DynController;
use modal_core::error::ArgumentError;
use modal_core::runtime::ControllerStep;
use modal_core::sim::lsim::{lsim as core_lsim, LsimMethod, Lti};
use modal_core::sim::request::prefilter_needs_sampled;
use modal_core::sim::{Controller, Integrator, Length, OutputRow, RunRequest, Signal};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

/// Outputs and states, (n_t, p) and (n_t, n).
type Response<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// lsim(A, B, C, D, U, T, *, X0=None, method="foh") -> (y, x)
///
/// The native part of `modalspace.lsim` (python-control's layout there):
/// the response of x' = A x + B u, y = C x + D u to inputs U (n_t, m)
/// sampled at the equally spaced times T (s), from X0 at T[0]. U is linearly
/// interpolated between samples, except for method="zoh" which holds each
/// sample. method: "foh" (default: exact for the interpolated input),
/// "zoh", "ode1" (Euler), "ode2" (Heun), "ode3" (Bogacki-Shampine),
/// "ode4"/"rk4", "ode5" (Dormand-Prince), "ode8". A 1-D U is one input.
/// Returns y (n_t, p), x (n_t, n).
#[pyfunction]
#[pyo3(signature = (A, B, C, D, U, T, *, X0=None, method="foh"))]
#[allow(non_snake_case)]
pub fn lsim<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    C: &Bound<'py, PyAny>,
    D: &Bound<'py, PyAny>,
    U: &Bound<'py, PyAny>,
    T: &Bound<'py, PyAny>,
    X0: Option<&Bound<'py, PyAny>>,
    method: &str,
) -> PyResult<Response<'py>> {
    let meth: LsimMethod = parse_name(py, "method", method)?;

    let (a, b, c, d) = (
        f64_matrix(A, "A")?,
        f64_matrix(B, "B")?,
        f64_matrix(C, "C")?,
        f64_matrix(D, "D")?,
    );
    let t = f64_vector(T, "T")?;
    // U's shape first: a broadcast view of many rows is never copied.
    let u_shape = array_shape(U, "U")?;
    let (nt, m) = (t.len(), b.ncols());
    let fits = match u_shape[..] {
        [rows] => m == 1 && rows == nt,
        [rows, cols] => rows == nt && cols == m,
        _ => false,
    };
    if !fits {
        return Err(core_error(
            py,
            &ArgumentError::Shape {
                arg: "U".into(),
                expected: format!("({nt}, {m}) (one row per time of T, one column per input of B)"),
                found: format!("{u_shape:?}"),
            },
        ));
    }
    let np = py.import("numpy")?;
    let u_arr = np.call_method1("asarray", (U, "float64"))?;
    let u = if u_arr.getattr("ndim")?.extract::<usize>()? == 1 {
        f64_matrix(&u_arr.call_method1("reshape", ((-1i64, 1i64),))?, "U")?
    } else {
        f64_matrix(&u_arr, "U")?
    };
    let x0 = X0.map(|x| f64_vector(x, "X0")).transpose()?;
    let sys = Lti {
        a: a.as_ref(),
        b: b.as_ref(),
        c: c.as_ref(),
        d: d.as_ref(),
    };
    let (y, x) =
        interruptible(py, || core_lsim(sys, u.as_ref(), &t, x0.as_deref(), meth))?.map_err(|e| core_error(py, &e))?;
    Ok((matrix_to_numpy(py, &y), matrix_to_numpy(py, &x)))
}

/// How `simulate` closes the loop (owned, so the run can leave the GIL).
enum Loop {
    Open,
    TrueState {
        modes: Vec<u32>,
        k: Mat<f64>,
    },
    Observer {
        modes: Vec<u32>,
        k: Mat<f64>,
        observer_modes: Vec<u32>,
        l: Mat<f64>,
    },
    Sampled {
        ctrl: Box<DynController>,
        ts: f64,
    },
}

/// The integrator of a solver name.
pub(crate) fn integrator(py: Python<'_>, solver: &str) -> PyResult<Integrator> {
    parse_name(py, "solver", solver)
}

/// A (rows, width) float64 array from row-major samples.
fn rows<'py>(py: Python<'py>, v: Vec<f64>, n: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let width = v.len().checked_div(n).unwrap_or(0);
    Ok(Array2::from_shape_vec((n, width), v)
        .map_err(|e| input_error(py, e.to_string()))?
        .into_pyarray(py))
}

/// simulate(plant, *, dt_s, duration_s=None, n_steps=None, disturbances=None, controller=None, observer=None, solver="rk4", x0=None, x_hat0=None, decimation=1, sensor_noise=None, actuator_noise_n=None, seed=0, u_min_n=None, u_max_n=None, keep_states=True) -> dict
///
/// Time simulation of `plant` (every modelled mode, so spillover acts) in
/// open or closed loop; `modalspace.simulate` wraps the dict in a
/// SimulationResult. Steps t_k = k dt_s, k = 0 .. n_steps - 1 (n_steps, or
/// duration_s / dt_s + 1). See modalspace.simulate for every argument.
#[pyfunction]
#[pyo3(signature = (plant, *, dt_s, duration_s=None, n_steps=None, disturbances=None, controller=None, observer=None, solver="rk4", x0=None, x_hat0=None, decimation=None, sensor_noise=None, actuator_noise_n=None, seed=None, u_min_n=None, u_max_n=None, keep_states=true, outputs=None, model=None, prefilter=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    plant: &PyStateSpace,
    dt_s: f64,
    duration_s: Option<f64>,
    n_steps: Option<&Bound<'py, PyAny>>,
    disturbances: Option<&Bound<'py, PyAny>>,
    controller: Option<&Bound<'py, PyAny>>,
    observer: Option<PyRef<'py, PyObserver>>,
    solver: &str,
    x0: Option<&Bound<'py, PyAny>>,
    x_hat0: Option<&Bound<'py, PyAny>>,
    decimation: Option<&Bound<'py, PyAny>>,
    sensor_noise: Option<&Bound<'py, PyAny>>,
    actuator_noise_n: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    u_min_n: Option<&Bound<'py, PyAny>>,
    u_max_n: Option<&Bound<'py, PyAny>>,
    keep_states: bool,
    outputs: Option<&Bound<'py, PyAny>>,
    model: Option<PyRef<'py, PyModalModel>>,
    prefilter: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &plant.plant;
    let n_steps = n_steps.map(|n| usize_arg(n, "n_steps")).transpose()?;
    let decimation = decimation.map(|d| usize_arg(d, "decimation")).transpose()?.unwrap_or(1);
    let seed = seed.map(|s| u64_arg(s, "seed")).transpose()?.unwrap_or(0);
    let pre_rows = prefilter.map(|f| sos_rows(f)).transpose()?;
    let length = match (n_steps, duration_s) {
        (Some(_), Some(_)) => return Err(input_error(py, "duration_s, n_steps: give one, not both")),
        (Some(s), None) => Length::Steps(s),
        (None, Some(d)) => Length::DurationS(d),
        (None, None) => return Err(input_error(py, "duration_s or n_steps: one is needed")),
    };
    let solver = integrator(py, solver)?;
    let extra = output_rows(py, outputs, model.as_deref(), plant)?;
    let signals = disturbance_signals(py, disturbances, p.disturbance_names().len(), dt_s)?;
    let vector = |v: Option<&Bound<'py, PyAny>>, name: &str| v.map(|v| f64_vector(v, name)).transpose();
    let x0 = vector(x0, "x0")?;
    let mut x_hat0 = vector(x_hat0, "x_hat0")?;
    let (sensor_noise, actuator_noise_n) = (
        vector(sensor_noise, "sensor_noise")?,
        vector(actuator_noise_n, "actuator_noise_n")?,
    );
    let limits = |v: Option<&Bound<'py, PyAny>>, name: &str| v.map(|v| f64_limits(v, name)).transpose();
    let (u_min_n, u_max_n) = (limits(u_min_n, "u_min_n")?, limits(u_max_n, "u_max_n")?);
    let lp = match (controller, &observer) {
        (None, Some(_)) => return Err(input_error(py, "observer: needs a controller (a design)")),
        (None, None) => Loop::Open,
        (Some(c), _) => match c.cast::<PyRuntimeController>() {
            Ok(rt) => {
                if observer.is_some() {
                    return Err(input_error(
                        py,
                        "observer: a RuntimeController carries its own observer",
                    ));
                }
                let rt = rt.get();
                let mut ctrl = rt.lock(py)?.clone();
                if let Some(xh) = x_hat0.take() {
                    if xh.len() != ctrl.n_states() {
                        return Err(input_error(
                            py,
                            format!("x_hat0: expected {} values, got {}", ctrl.n_states(), xh.len()),
                        ));
                    }
                    ctrl.set_estimate(&xh);
                }
                Loop::Sampled {
                    ctrl: Box::new(ctrl),
                    ts: rt.design.ts,
                }
            }
            Err(_) => {
                let (k, modes) = design_gain(c, "controller")?;
                match &observer {
                    None => Loop::TrueState { modes, k },
                    Some(o) => Loop::Observer {
                        modes,
                        k,
                        observer_modes: o.inner.modes.clone(),
                        l: o.inner.l.clone(),
                    },
                }
            }
        },
    };
    if pre_rows.is_some() && !matches!(lp, Loop::Sampled { .. }) {
        return Err(core_error(py, &prefilter_needs_sampled()));
    }
    let rec = interruptible(py, || {
        let mut lp = lp;
        let controller = match &mut lp {
            Loop::Open => Controller::Open,
            Loop::TrueState { modes, k } => Controller::StateFeedback { modes, k },
            Loop::Observer {
                modes,
                k,
                observer_modes,
                l,
            } => Controller::Observer {
                modes,
                k,
                observer_modes,
                l,
            },
            Loop::Sampled { ctrl, ts } => Controller::Sampled {
                controller: &mut **ctrl,
                sample_time_s: *ts,
                prefilter: pre_rows.as_deref(),
            },
        };
        RunRequest {
            solver,
            controller,
            disturbances: &signals,
            x0: x0.as_deref(),
            x_hat0: x_hat0.as_deref(),
            decimation,
            sensor_noise: sensor_noise.as_deref(),
            actuator_noise_n: actuator_noise_n.as_deref(),
            seed,
            u_min_n: u_min_n.as_deref(),
            u_max_n: u_max_n.as_deref(),
            outputs: &extra,
            keep_states,
            ..RunRequest::new(dt_s, length)
        }
        .run(p)
    })?
    .map_err(|e| core_error(py, &e))?;
    let nr = rec.t.len();
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_vec(py, rec.t))?;
    d.set_item("y", rows(py, rec.y, nr)?)?;
    d.set_item("u", rows(py, rec.u, nr)?)?;
    d.set_item("w", rows(py, rec.w, nr)?)?;
    if keep_states {
        d.set_item("x", rows(py, rec.x, nr)?)?;
        d.set_item("x_hat", rows(py, rec.x_hat, nr)?)?;
    }
    d.set_item("outputs", rows(py, rec.extra, nr)?)?;
    d.set_item("output_names", extra.iter().map(|r| r.name.clone()).collect::<Vec<_>>())?;
    d.set_item("sensor_names", p.sensor_names().to_vec())?;
    d.set_item("actuator_names", p.actuator_names().to_vec())?;
    d.set_item("disturbance_names", p.disturbance_names().to_vec())?;
    d.set_item("mode_numbers", p.mode_numbers().to_vec())?;
    Ok(d)
}

/// SOS rows (n_sections, 6) [b0, b1, b2, a0, a1, a2]; the run request checks their values.
fn sos_rows(obj: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 6]>> {
    let m = f64_matrix(obj, "prefilter")?;
    if m.ncols() != 6 {
        return Err(input_error(
            obj.py(),
            format!(
                "prefilter: expected (n_sections, 6) rows [b0, b1, b2, a0, a1, a2], got ({}, {})",
                m.nrows(),
                m.ncols()
            ),
        ));
    }
    Ok((0..m.nrows()).map(|i| core::array::from_fn(|j| m[(i, j)])).collect())
}

/// Extra physical outputs: items (node, dof, quantity) at the user's node
/// ids of `model`, the ModalModel the plant was built from.
fn output_rows(
    py: Python<'_>,
    outputs: Option<&Bound<'_, PyAny>>,
    model: Option<&PyModalModel>,
    plant: &PyStateSpace,
) -> PyResult<Vec<OutputRow>> {
    let Some(outputs) = outputs else { return Ok(Vec::new()) };
    let model = model.ok_or_else(|| input_error(py, "model: outputs need the ModalModel the plant was built from"))?;
    let items = outputs
        .try_iter()
        .map_err(|_| PyTypeError::new_err("outputs: expected a list of (node, dof, quantity)"))?;
    let mut rows = Vec::new();
    for (k, item) in items.enumerate() {
        let label = format!("outputs[{k}]");
        let t = tuple_items(&item?, &label, "(node, dof, quantity)")?;
        if t.len() != 3 {
            return Err(input_error(
                py,
                format!("{label}: expected (node, dof, quantity), got {} items", t.len()),
            ));
        }
        let (node, dof, q) = (
            parse_node(&t[0], &label)?,
            parse_dof(&t[1], &label)?,
            parse_quantity(&t[2], &label)?,
        );
        let row = OutputRow::at(&model.inner, &plant.plant, node, dof, q)
            .map_err(|e| input_error(py, format!("{label}: {e}")))?;
        rows.push(row);
    }
    Ok(rows)
}

/// One `Signal` per plant disturbance from None, a list of Signal objects,
/// or an array (n_samples,) / (n_samples, n_disturbances) sampled at dt_s.
pub(crate) fn disturbance_signals(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
    nw: usize,
    dt_s: f64,
) -> PyResult<Vec<Signal>> {
    let Some(obj) = obj else { return Ok(Vec::new()) };
    if let Ok(s) = obj.cast::<PySignal>() {
        return disturbance_signals(py, Some(&pyo3::types::PyList::new(py, [s])?.into_any()), nw, dt_s);
    }
    let listed: Option<Vec<Signal>> = match obj.cast::<pyo3::types::PyList>() {
        Ok(list) => list
            .iter()
            .map(|s| s.cast::<PySignal>().ok().map(|s| s.get().inner.clone()))
            .collect(),
        Err(_) => None,
    };
    let signals: Vec<Signal> = match listed {
        Some(s) => s,
        None => {
            let np = py.import("numpy")?;
            let arr = np.call_method1("asarray", (obj,)).map_err(|_| {
                PyTypeError::new_err("disturbances: expected a list of Signal objects or a numeric array")
            })?;
            let arr = if arr.getattr("ndim")?.extract::<usize>()? == 1 {
                arr.call_method1("reshape", ((-1i64, 1i64),))?
            } else {
                arr
            };
            let (data, shape) = f64_array(&arr, "disturbances", 2)?;
            if shape[1] != nw {
                return Err(input_error(
                    py,
                    format!(
                        "disturbances: expected shape (n_samples, {nw}) (one column per plant disturbance), got {shape:?}"
                    ),
                ));
            }
            (0..shape[1])
                .map(|j| {
                    let col = (0..shape[0]).map(|i| data[i * shape[1] + j]).collect();
                    sampled_signal(py, col, "disturbances", dt_s, 0.0)
                })
                .collect::<PyResult<_>>()?
        }
    };
    if signals.len() != nw {
        return Err(input_error(
            py,
            format!(
                "disturbances: the plant has {nw} disturbance inputs, got {} signals",
                signals.len()
            ),
        ));
    }
    Ok(signals)
}
