//! Simulation functions for Python.

use crate::convert::core_error;
use crate::convert::{f64_array, f64_matrix, f64_vector, input_error, matrix_to_numpy};
use crate::design::PyObserver;
use crate::model::{parse_dof, parse_node, parse_quantity, tuple_items, PyModalModel, PyStateSpace};
use crate::runtime::{design_gain, sim_error, PyRuntimeController};
use crate::signal::{sampled_signal, PySignal};
use faer::Mat;
use modal_core::design::DynController;
use modal_core::runtime::ControllerStep;
use modal_core::sim::lsim::{lsim as core_lsim, LsimMethod, Lti};
use modal_core::sim::prefilter::PrefilteredController;
use modal_core::sim::{
    simulate as core_simulate, simulate_outputs_into, Channels, Control, Integrator, Method, Noise, OutputRow,
    Recorder, Sample, Scenario, Signal, SimOptions, Sink,
};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

/// Outputs and states, (n_t, p) and (n_t, n).
type Response<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// lsim(A, B, C, D, U, T, *, X0=None, method="rk4") -> (y, x)
///
/// Response of x' = A x + B u, y = C x + D u to inputs U (n_t, m) sampled at
/// the equally spaced times T (s), as scipy.signal.lsim: U is linearly
/// interpolated between samples, except for method="zoh" which holds each
/// sample. method: "ode1" (Euler), "ode2" (Heun), "ode3" (Bogacki-Shampine),
/// "ode4"/"rk4", "ode5" (Dormand-Prince), "ode8", "zoh", "foh" (exact for
/// linear inputs). A 1-D U is one input. Returns y (n_t, p), x (n_t, n).
#[pyfunction]
#[pyo3(signature = (A, B, C, D, U, T, *, X0=None, method="rk4"))]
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
    let meth = LsimMethod::from_name(method).ok_or_else(|| {
        PyValueError::new_err(format!(
            "method: expected one of ode1, ode2, ode3, ode4 (rk4), ode5, ode8, zoh, foh; got {method:?}"
        ))
    })?;
    let (a, b, c, d) = (
        f64_matrix(A, "A")?,
        f64_matrix(B, "B")?,
        f64_matrix(C, "C")?,
        f64_matrix(D, "D")?,
    );
    let t = f64_vector(T, "T")?;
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
    let (y, x) = py
        .detach(|| core_lsim(sys, u.as_ref(), &t, x0.as_deref(), meth))
        .map_err(|e| core_error(py, &e))?;
    Ok((matrix_to_numpy(py, &y), matrix_to_numpy(py, &x)))
}

/// How `simulate` closes the loop (owned, so the run can leave the GIL).
enum Loop {
    Open,
    TrueState { modes: Vec<u32>, k: Mat<f64> },
    Observer { modes: Vec<u32>, k: Mat<f64>, l: Mat<f64> },
    Discrete { ctrl: DynController, substeps: usize },
}

/// Keeps what `simulate` returns; states only when asked.
struct Keep {
    states: bool,
    rec: Recorder,
}

impl Sink for Keep {
    fn record(&mut self, s: &Sample<'_>) {
        let r = &mut self.rec;
        r.t.push(s.t);
        r.w.extend_from_slice(s.w);
        r.y.extend_from_slice(s.y);
        r.u.extend_from_slice(s.u);
        r.extra.extend_from_slice(s.extra);
        if self.states {
            r.x.extend_from_slice(s.x);
            r.x_hat.extend_from_slice(s.x_hat);
        }
    }
}

/// The integrator of a solver name.
pub(crate) fn integrator(py: Python<'_>, solver: &str) -> PyResult<Integrator> {
    match solver.to_ascii_lowercase().as_str() {
        "exact" | "zoh" | "foh" => Ok(Integrator::Exact),
        name => Method::from_name(name).map(Integrator::RungeKutta).ok_or_else(|| {
            input_error(
                py,
                format!("solver: expected one of ode1, ode2, ode3, ode4 (rk4), ode5, ode8, exact (zoh, foh); got {solver:?}"),
            )
        }),
    }
}

/// Per-channel noise standard deviations: a scalar for every channel or one each.
fn noise(py: Python<'_>, obj: Option<&Bound<'_, PyAny>>, name: &str, n: usize, seed: u64) -> PyResult<Option<Noise>> {
    let Some(obj) = obj else { return Ok(None) };
    let v = f64_vector(obj, name)?;
    let std = match v.len() {
        1 => vec![v[0]; n],
        m if m == n => v,
        m => {
            return Err(input_error(
                py,
                format!("{name}: expected a scalar or {n} values, got {m}"),
            ))
        }
    };
    if std.iter().any(|s| !(s.is_finite() && *s >= 0.0)) {
        return Err(input_error(
            py,
            format!("{name}: standard deviations must be finite and >= 0"),
        ));
    }
    Ok(Some(Noise { std, seed }))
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
#[pyo3(signature = (plant, *, dt_s, duration_s=None, n_steps=None, disturbances=None, controller=None, observer=None, solver="rk4", x0=None, x_hat0=None, decimation=1, sensor_noise=None, actuator_noise_n=None, seed=0, u_min_n=None, u_max_n=None, keep_states=true, outputs=None, model=None, prefilter=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    plant: &PyStateSpace,
    dt_s: f64,
    duration_s: Option<f64>,
    n_steps: Option<usize>,
    disturbances: Option<&Bound<'py, PyAny>>,
    controller: Option<&Bound<'py, PyAny>>,
    observer: Option<PyRef<'py, PyObserver>>,
    solver: &str,
    x0: Option<&Bound<'py, PyAny>>,
    x_hat0: Option<&Bound<'py, PyAny>>,
    decimation: usize,
    sensor_noise: Option<&Bound<'py, PyAny>>,
    actuator_noise_n: Option<&Bound<'py, PyAny>>,
    seed: u64,
    u_min_n: Option<&Bound<'py, PyAny>>,
    u_max_n: Option<&Bound<'py, PyAny>>,
    keep_states: bool,
    outputs: Option<&Bound<'py, PyAny>>,
    model: Option<PyRef<'py, PyModalModel>>,
    prefilter: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &plant.plant;
    let pre_rows = prefilter.map(|f| sos_rows(py, f)).transpose()?;
    let (nu, ny, nw, n) = (
        p.actuator_names().len(),
        p.sensor_names().len(),
        p.disturbance_names().len(),
        p.n_states(),
    );
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(input_error(py, format!("dt_s: must be finite and > 0, got {dt_s}")));
    }
    let steps = match (n_steps, duration_s) {
        (Some(_), Some(_)) => return Err(input_error(py, "duration_s, n_steps: give one, not both")),
        (Some(s), None) => s,
        (None, Some(d)) if d.is_finite() && d >= 0.0 => (d / dt_s + 1e-9).floor() as usize + 1,
        (None, Some(d)) => return Err(input_error(py, format!("duration_s: must be finite and >= 0, got {d}"))),
        (None, None) => return Err(input_error(py, "duration_s or n_steps: one is needed")),
    };
    if steps == 0 {
        return Err(input_error(py, "n_steps: must be >= 1"));
    }
    if decimation == 0 {
        return Err(input_error(py, "decimation: must be >= 1"));
    }
    let integ = integrator(py, solver)?;
    let extra = output_rows(py, outputs, model.as_deref(), plant)?;
    let signals = disturbance_signals(py, disturbances, nw, dt_s)?;
    let x0 = x0.map(|v| f64_vector(v, "x0")).transpose()?;
    let mut x_hat0 = x_hat0.map(|v| f64_vector(v, "x_hat0")).transpose()?;
    for (name, v, len) in [("x0", &x0, Some(n)), ("x_hat0", &x_hat0, None)] {
        if let Some(v) = v {
            if len.is_some_and(|l| l != v.len()) {
                return Err(input_error(
                    py,
                    format!("{name}: expected {n} values ([eta; eta_dot]), got {}", v.len()),
                ));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(input_error(py, format!("{name}: NaN or infinite entries")));
            }
        }
    }
    let lp = match (controller, &observer) {
        (None, Some(_)) => return Err(input_error(py, "observer: needs a controller (a design)")),
        (None, None) => Loop::Open,
        (Some(c), _) => {
            if let Ok(rt) = c.cast::<PyRuntimeController>() {
                if observer.is_some() {
                    return Err(input_error(
                        py,
                        "observer: a RuntimeController carries its own observer",
                    ));
                }
                let rt = rt.borrow();
                let ratio = rt.design.ts / dt_s;
                let substeps = ratio.round();
                if substeps < 1.0 || (ratio - substeps).abs() > 1e-9 * ratio {
                    return Err(input_error(
                        py,
                        format!(
                            "dt_s: the controller's sample time {} s must be an integer multiple of dt_s = {dt_s} s",
                            rt.design.ts
                        ),
                    ));
                }
                let mut ctrl = rt.ctrl.clone();
                if let Some(xh) = x_hat0.take() {
                    if xh.len() != ctrl.n_states() {
                        return Err(input_error(
                            py,
                            format!("x_hat0: expected {} values, got {}", ctrl.n_states(), xh.len()),
                        ));
                    }
                    ctrl.set_estimate(&xh);
                }
                Loop::Discrete {
                    ctrl,
                    substeps: substeps as usize,
                }
            } else {
                let (k, modes) = design_gain(c, "controller")?;
                match &observer {
                    None => Loop::TrueState { modes, k },
                    Some(o) => {
                        if o.inner.modes != modes {
                            return Err(input_error(
                                py,
                                format!(
                                    "observer: its modes {:?} differ from the controller's {:?}",
                                    o.inner.modes, modes
                                ),
                            ));
                        }
                        Loop::Observer {
                            modes,
                            k,
                            l: o.inner.l.clone(),
                        }
                    }
                }
            }
        }
    };
    if pre_rows.is_some() && !matches!(lp, Loop::Discrete { .. }) {
        return Err(input_error(
            py,
            "prefilter: digital sections need a RuntimeController (sampled at its rate); \
             closed_loop_filtered gives the continuous loop with the analog filter",
        ));
    }
    let limits = match (u_min_n, u_max_n) {
        (None, None) => None,
        (lo, hi) => {
            if matches!(lp, Loop::Discrete { .. }) {
                return Err(input_error(
                    py,
                    "u_min_n, u_max_n: a RuntimeController applies its own limits",
                ));
            }
            let side = |obj: Option<&Bound<'py, PyAny>>, name: &str| -> PyResult<Option<Vec<f64>>> {
                let Some(obj) = obj else { return Ok(None) };
                let v = f64_vector(obj, name)?;
                match v.len() {
                    _ if v.iter().any(|x| x.is_nan()) => Err(input_error(py, format!("{name}: NaN"))),
                    1 => Ok(Some(vec![v[0]; nu])),
                    m if m == nu => Ok(Some(v)),
                    m => Err(input_error(
                        py,
                        format!("{name}: expected a scalar or {nu} values, got {m}"),
                    )),
                }
            };
            let hi = side(hi, "u_max_n")?.unwrap_or(vec![f64::INFINITY; nu]);
            let lo = side(lo, "u_min_n")?.unwrap_or_else(|| hi.iter().map(|h| -h).collect());
            if lo.iter().zip(&hi).any(|(l, h)| l > h) {
                return Err(input_error(py, "u_min_n, u_max_n: need u_min_n <= u_max_n"));
            }
            Some((lo, hi))
        }
    };
    let mut opts = SimOptions::new(dt_s, steps, integ);
    opts.decimation = decimation;
    opts.sensor_noise = noise(py, sensor_noise, "sensor_noise", ny, seed)?;
    opts.actuator_noise = noise(
        py,
        actuator_noise_n,
        "actuator_noise_n",
        nu,
        seed ^ 0x0005_eed0_fac7_u64,
    )?;
    opts.limits = limits;
    let n_rec = steps.div_ceil(decimation);
    let lti = matches!(lp, Loop::TrueState { .. } | Loop::Observer { .. }) && integ == Integrator::Exact;
    let rec = if lti {
        for (given, name) in [
            (opts.sensor_noise.is_some(), "sensor_noise"),
            (opts.actuator_noise.is_some(), "actuator_noise_n"),
            (opts.limits.is_some(), "u_min_n, u_max_n"),
            (!extra.is_empty(), "outputs"),
        ] {
            if given {
                return Err(input_error(
                    py,
                    format!(
                        "{name}: solver=\"exact\" steps a continuous loop as one LTI system (no noise, limits \
                         or extra outputs); use a Runge-Kutta solver"
                    ),
                ));
            }
        }
        let scenario = Scenario {
            disturbances: &signals,
            x0: x0.as_deref(),
            x_hat0: x_hat0.as_deref(),
        };
        exact_loop(py, p, &scenario, &opts, &lp, keep_states)?
    } else {
        let mut sink = Keep {
            states: keep_states,
            rec: Recorder {
                t: Vec::with_capacity(n_rec),
                ..Default::default()
            },
        };
        let run = py.detach(|| {
            let scenario = Scenario {
                disturbances: &signals,
                x0: x0.as_deref(),
                x_hat0: x_hat0.as_deref(),
            };
            let mut lp = lp;
            let mut pre;
            let control = match &mut lp {
                Loop::Open => Control::Open,
                Loop::TrueState { modes, k } => Control::StateFeedback { modes, k },
                Loop::Observer { modes, k, l } => Control::Observer { modes, k, l },
                Loop::Discrete { ctrl, substeps } => Control::Discrete {
                    controller: match &pre_rows {
                        Some(rows) => {
                            pre = PrefilteredController::from_rows(ctrl, rows);
                            &mut pre
                        }
                        None => ctrl,
                    },
                    substeps: *substeps,
                },
            };
            core_simulate(p, &extra, &scenario, &opts, control, &mut sink)
        });
        run.map_err(|e| sim_error(py, e))?;
        sink.rec
    };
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

/// SOS rows (n_sections, 6) [b0, b1, b2, a0, a1, a2], finite, a0 != 0.
fn sos_rows(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 6]>> {
    let m = f64_matrix(obj, "prefilter")?;
    if m.ncols() != 6 || m.nrows() == 0 {
        return Err(input_error(
            py,
            format!(
                "prefilter: expected (n_sections, 6) rows [b0, b1, b2, a0, a1, a2], got ({}, {})",
                m.nrows(),
                m.ncols()
            ),
        ));
    }
    let rows: Vec<[f64; 6]> = (0..m.nrows()).map(|i| core::array::from_fn(|j| m[(i, j)])).collect();
    if rows.iter().any(|r| r.iter().any(|v| !v.is_finite()) || r[3] == 0.0) {
        return Err(input_error(py, "prefilter: entries must be finite with a0 != 0"));
    }
    Ok(rows)
}

/// A continuous linear loop (state feedback or observer) stepped exactly
/// in its eigenbasis (`simulate_outputs_into`): the same record as the
/// Runge-Kutta path, without extra outputs. `lp` is TrueState or Observer.
fn exact_loop(
    py: Python<'_>,
    p: &modal_core::plant::ModalPlant,
    scenario: &Scenario<'_>,
    opts: &SimOptions,
    lp: &Loop,
    keep_states: bool,
) -> PyResult<Recorder> {
    let (ny, nu, nw, n) = (
        p.sensor_names().len(),
        p.actuator_names().len(),
        p.disturbance_names().len(),
        p.n_states(),
    );
    let n_obs = match lp {
        Loop::Observer { modes, .. } => 2 * modes.len(),
        _ => 0,
    };
    let n_rec = opts.n_steps.div_ceil(opts.decimation);
    let width = ny + nu + if keep_states { n + n_obs } else { 0 };
    let mut rows = vec![0.0; n_rec * width];
    let mut w = vec![0.0; n_rec * nw];
    let channels = Channels {
        forces: true,
        states: keep_states,
    };
    py.detach(|| {
        let control = match lp {
            Loop::TrueState { modes, k } => Control::StateFeedback { modes, k },
            Loop::Observer { modes, k, l } => Control::Observer { modes, k, l },
            _ => Control::Open,
        };
        simulate_outputs_into(p, scenario, opts, control, channels, &mut rows, &mut w)
    })
    .map_err(|e| sim_error(py, e))?;
    // Columns by iterator (a copy call per 1-value row costs more than the copy).
    let cols = |from: usize, to: usize| -> Vec<f64> {
        rows.chunks_exact(width.max(1))
            .flat_map(|r| r[from..to].iter().copied())
            .collect()
    };
    let (x, x_hat) = match keep_states {
        true => (cols(ny + nu, ny + nu + n), cols(ny + nu + n, width)),
        false => (Vec::new(), Vec::new()),
    };
    let rec = Recorder {
        t: (0..n_rec).map(|r| (r * opts.decimation) as f64 * opts.dt).collect(),
        w,
        y: cols(0, ny),
        u: cols(ny, ny + nu),
        x,
        x_hat,
        extra: Vec::new(),
    };
    Ok(rec)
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
