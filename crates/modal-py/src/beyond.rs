//! Beyond the thesis: sensor/actuator placement, Butterworth prefilter
//! design and constrained control allocation. Conversions only.

use crate::convert::{computation_error, f64_limits, f64_matrix, f64_vector, input_error, vector_to_numpy};
use crate::convert::{core_error, core_error_at, modes_arg, parse_name, usize_arg};
use crate::model::PyModalModel;
use modal_core::analysis::filters::{BandKind, Butterworth, FilterError};
use modal_core::design::allocation::{AllocationError, AllocationMethod, Allocator};
use modal_core::design::placement::{Candidate, Criterion, PlacementError, PlacementProblem, PlacementSettings, Role};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

/// A [`PlacementError`], prefixed by the Python argument it concerns unless
/// it names one itself.
fn placement_error(py: Python<'_>, e: PlacementError) -> PyErr {
    let arg = match &e {
        PlacementError::NoTargets | PlacementError::Overlap(_) | PlacementError::Unreachable(_) => "targets",
        PlacementError::NoCandidates | PlacementError::Plant(_) => "candidates",
        PlacementError::Undamped(_) => "model",
        PlacementError::Argument(_) | PlacementError::Solver(_) => return core_error(py, &e),
    };
    core_error_at(py, arg, &e)
}

/// placement(model, targets, *, k=1, residual=None, candidates=None,
/// role="actuator", quantity="displacement", method="relaxed",
/// criterion="geometric_mean", spillover_weight=0.25) -> dict
///
/// Ranks every candidate (node, dof) by the closed-form modal Gramian
/// measure of the target modes, penalised by the residual modes, and
/// chooses k of them. `candidates` is a list of (node, "dof") pairs
/// (default: every DOF of every node). Returns a dict with "nodes" and
/// "dofs" of the candidates, "score" (one per candidate: score vs node for a
/// beam), "chosen_nodes", "chosen_dofs", "measure" and "upper_bound" (the
/// clarabel relaxation's bound; None for method="greedy").
#[pyfunction]
#[pyo3(signature = (model, targets, *, k=None, residual=None, candidates=None, role="actuator",
    quantity="displacement", method="relaxed", criterion="geometric_mean", spillover_weight=0.25))]
pub fn placement<'py>(
    py: Python<'py>,
    model: &PyModalModel,
    targets: &Bound<'_, PyAny>,
    k: Option<&Bound<'_, PyAny>>,
    residual: Option<&Bound<'_, PyAny>>,
    candidates: Option<&Bound<'_, PyAny>>,
    role: &str,
    quantity: &str,
    method: &str,
    criterion: &str,
    spillover_weight: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let targets = modes_arg(targets, "targets")?;
    let k = k.map(|k| usize_arg(k, "k")).transpose()?.unwrap_or(1);
    let residual = residual.map(|r| modes_arg(r, "residual")).transpose()?;
    let role = match role {
        "actuator" => Role::Actuator,
        "sensor" => Role::Sensor(parse_name(py, "quantity", quantity)?),
        other => {
            return Err(input_error(
                py,
                format!("role: {other:?} is not \"actuator\" or \"sensor\""),
            ))
        }
    };
    let criterion: Criterion = parse_name(py, "criterion", criterion)?;
    let cands = match candidates {
        None => None,
        Some(list) => Some(
            list.try_iter()?
                .enumerate()
                .map(|(i, item)| {
                    let label = format!("candidates[{i}]");
                    let t = crate::model::tuple_items(&item?, &label, "(node, dof)")?;
                    if t.len() != 2 {
                        return Err(input_error(
                            py,
                            format!("{label}: expected (node, dof), got {} items", t.len()),
                        ));
                    }
                    Ok(Candidate {
                        node: crate::model::parse_node(&t[0], &label)?,
                        dof: crate::model::parse_dof(&t[1], &label)?,
                    })
                })
                .collect::<PyResult<Vec<_>>>()?,
        ),
    };
    let settings = PlacementSettings {
        spillover_weight,
        criterion,
        ..Default::default()
    };
    let prob = PlacementProblem::new(
        &model.inner,
        &targets,
        residual.as_deref(),
        cands.as_deref(),
        role,
        settings,
    )
    .map_err(|e| placement_error(py, e))?;
    let sel = match method {
        "relaxed" => py.detach(|| prob.relaxed(k)),
        "greedy" => py.detach(|| prob.greedy(k)),
        other => {
            return Err(input_error(
                py,
                format!("method: {other:?} is not \"relaxed\" or \"greedy\""),
            ))
        }
    }
    .map_err(|e| placement_error(py, e))?;
    let rank = prob.rank();
    let d = PyDict::new(py);
    let nodes: Vec<u64> = prob.candidates().iter().map(|c| c.node).collect();
    d.set_item("nodes", nodes.into_pyarray(py))?;
    d.set_item(
        "dofs",
        prob.candidates().iter().map(|c| c.dof.as_str()).collect::<Vec<_>>(),
    )?;
    d.set_item("score", vector_to_numpy(py, &rank.score))?;
    d.set_item("chosen_nodes", sel.chosen.iter().map(|c| c.node).collect::<Vec<_>>())?;
    d.set_item(
        "chosen_dofs",
        sel.chosen.iter().map(|c| c.dof.as_str()).collect::<Vec<_>>(),
    )?;
    d.set_item("measure", sel.measure)?;
    d.set_item("upper_bound", sel.upper_bound)?;
    Ok(d)
}

/// butter_sos(order, cutoff_hz, *, fs_hz, btype="lowpass") -> ndarray (n_sections, 6)
///
/// Digital Butterworth filter as second-order sections, rows
/// [b0, b1, b2, 1, a1, a2], with the response of
/// scipy.signal.butter(order, cutoff_hz, btype, output="sos", fs=fs_hz):
/// btype="lowpass" (cutoff_hz in Hz; ceil(order/2) rows, a first-order
/// section as [b0, b0, 0, 1, a1, 0] for odd orders) or "bandpass"
/// (cutoff_hz = (low_hz, high_hz); order rows, 2 order poles).
#[pyfunction]
#[pyo3(signature = (order, cutoff_hz, *, fs_hz, btype="lowpass"))]
pub fn butter_sos<'py>(
    py: Python<'py>,
    order: &Bound<'_, PyAny>,
    cutoff_hz: &Bound<'_, PyAny>,
    fs_hz: f64,
    btype: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let filter = butterworth(py, usize_arg(order, "order")?, cutoff_hz, btype)?;
    let rows = filter.sos(fs_hz).map_err(|e| filter_error(py, e))?;
    sos_to_numpy(py, &rows)
}

/// The Butterworth filter of `butter_sos`'s arguments.
pub(crate) fn butterworth(
    py: Python<'_>,
    order: usize,
    cutoff_hz: &Bound<'_, PyAny>,
    btype: &str,
) -> PyResult<Butterworth> {
    match parse_name(py, "btype", btype)? {
        BandKind::LowPass => {
            let fc: f64 = cutoff_hz
                .extract()
                .map_err(|_| input_error(py, "cutoff_hz: expected one frequency (Hz) for btype=\"lowpass\""))?;
            Ok(Butterworth::lowpass(order, fc))
        }
        BandKind::BandPass => {
            let (lo, hi): (f64, f64) = cutoff_hz.extract().map_err(|_| {
                input_error(
                    py,
                    "cutoff_hz: expected a pair (low_hz, high_hz) for btype=\"bandpass\"",
                )
            })?;
            Ok(Butterworth::bandpass(order, lo, hi))
        }
    }
}

/// closed_loop_filtered(plant, modes, K, L, *, order, cutoff_hz, btype="lowpass") -> ClosedLoop
///
/// The closed loop of closed_loop(plant, modes, K, L) with the analog
/// Butterworth filter (order, cutoff_hz in Hz, or (low_hz, high_hz) for
/// btype="bandpass") on every sensor reading before the observer: state
/// z = [x (2N); filter states (n_sensors n_f); x_hat (2 m_o)], C_y the raw
/// sensor readings, eigenvalues and max_real_part (1/s) of the filtered
/// loop: the spillover analysis with the prefilter.
#[pyfunction]
#[pyo3(signature = (plant, modes, K, L, *, order, cutoff_hz, btype="lowpass"))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn closed_loop_filtered(
    py: Python<'_>,
    plant: &crate::model::PyStateSpace,
    modes: &Bound<'_, PyAny>,
    K: &Bound<'_, PyAny>,
    L: &Bound<'_, PyAny>,
    order: &Bound<'_, PyAny>,
    cutoff_hz: &Bound<'_, PyAny>,
    btype: &str,
) -> PyResult<crate::design::PyClosedLoop> {
    let modes = modes_arg(modes, "modes")?;
    let k = f64_matrix(K, "K")?;
    let l = f64_matrix(L, "L")?;
    let filter = butterworth(py, usize_arg(order, "order")?, cutoff_hz, btype)?
        .analog()
        .map_err(|e| filter_error(py, e))?;
    let inner = py
        .detach(|| modal_core::analysis::filters::closed_loop_filtered(&plant.plant, &modes, &k, &l, &filter))
        .map_err(|e| core_error(py, &e))?;
    Ok(crate::design::PyClosedLoop { inner })
}

/// A [`FilterError`] as an InputError; a band edge (`low_hz`, `high_hz`)
/// is also named by its Python argument, `cutoff_hz`.
pub(crate) fn filter_error(py: Python<'_>, e: FilterError) -> PyErr {
    let FilterError::Argument(a) = &e;
    match a.arg() {
        "low_hz" | "high_hz" => core_error_at(py, "cutoff_hz", &e),
        _ => core_error(py, &e),
    }
}

fn sos_to_numpy<'py>(py: Python<'py>, rows: &[[f64; 6]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let arr = Array2::from_shape_vec((rows.len(), 6), flat).map_err(|e| computation_error(py, e.to_string()))?;
    Ok(arr.into_pyarray(py))
}

/// allocate(B_L, f, F_max, *, method="qp") -> ndarray (n_actuators,)
///
/// Actuator forces (N) realising the modal force demand f: the
/// box-constrained least squares argmin ||B_L F - f|| with |F_i| <= F_max
/// (clarabel, method="qp") or clamp(pinv(B_L) f) (method="saturation").
/// F_max: one value (N) or one per actuator.
#[pyfunction]
#[pyo3(signature = (B_L, f, F_max, *, method="qp"))]
#[allow(non_snake_case)]
pub fn allocate<'py>(
    py: Python<'py>,
    B_L: &Bound<'_, PyAny>,
    f: &Bound<'_, PyAny>,
    F_max: &Bound<'_, PyAny>,
    method: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let b = f64_matrix(B_L, "B_L")?;
    let demand = f64_vector(f, "f")?;
    let limits = f64_limits(F_max, "F_max")?;
    let method: AllocationMethod = parse_name(py, "method", method)?;
    let err = |e: AllocationError| core_error(py, &e);
    let mut alloc = Allocator::new(&b, &limits, method).map_err(err)?;
    let mut out = vec![0.0; b.ncols()];
    alloc.allocate(&demand, &mut out).map_err(err)?;
    Ok(vector_to_numpy(py, &out))
}

/// force_limited_design(plant, modes, limit_n, *, disturbances, dt_s, duration_s,
/// family="imsc_optimal", r_range=(1e-9, 1.0), damping_range=(0.01, 0.99),
/// solver="rk4", tolerance=1e-3, allow_inexact=False) -> dict
///
/// The most aggressive design of `family` ("lqr": coupled LQR with the
/// energy weighting, R = r I; "imsc_optimal": IMSC optimal with one R;
/// "imsc_damping": IMSC pole placement to a damping ratio) whose simulated
/// peak actuator force (N) under `disturbances` (Signal objects or arrays
/// sampled at dt_s, one per plant disturbance) stays within `limit_n`, found
/// by bisection on simulated peaks (true-state feedback on `modes`, every
/// modelled mode in the plant). Returns a dict: "parameter" (R, or the
/// damping ratio), "K" (n_actuators, 2 m_c), "peak_force_n", "rms_force_n",
/// "peak_output", "max_real_part" (1/s), "exceeding" ((parameter, peak N)
/// of the more aggressive end of the final bracket, or None) and
/// "simulations".
#[pyfunction]
#[pyo3(signature = (plant, modes, limit_n, *, disturbances, dt_s, duration_s, family="imsc_optimal",
    r_range=(1e-9, 1.0), damping_range=(0.01, 0.99), solver="rk4", tolerance=1e-3, allow_inexact=false))]
#[allow(clippy::too_many_arguments)]
pub fn force_limited_design<'py>(
    py: Python<'py>,
    plant: &crate::model::PyStateSpace,
    modes: &Bound<'_, PyAny>,
    limit_n: f64,
    disturbances: &Bound<'py, PyAny>,
    dt_s: f64,
    duration_s: f64,
    family: &str,
    r_range: (f64, f64),
    damping_range: (f64, f64),
    solver: &str,
    tolerance: f64,
    allow_inexact: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let modes = modes_arg(modes, "modes")?;
    use modal_core::design::force_limit::{FamilyName, ForceLimitError, ForceLimitProblem, ForceLimitSettings};
    use modal_core::sim::{Length, SimOptions};
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(input_error(
            py,
            format!("duration_s: must be finite and > 0, got {duration_s}"),
        ));
    }
    let alloc = crate::design::allocation(allow_inexact);
    let family = parse_name::<FamilyName>(py, "family", family)?.family(r_range, damping_range, alloc);
    let steps = Length::DurationS(duration_s)
        .n_steps(dt_s)
        .map_err(|e| core_error(py, &e))?;
    let nw = plant.plant.disturbance_names().len();
    let signals = crate::sim::disturbance_signals(py, Some(disturbances), nw, dt_s)?;
    let options = SimOptions::new(dt_s, steps, crate::sim::integrator(py, solver)?);
    let problem = ForceLimitProblem {
        plant: &plant.plant,
        modes: &modes,
        limit_n,
        disturbances: &signals,
        sim: &options,
        family,
    };
    let settings = ForceLimitSettings {
        tolerance,
        ..ForceLimitSettings::default()
    };
    let sol = py.detach(|| problem.solve(&settings)).map_err(|e| match &e {
        // The Python keyword behind a bound of the range.
        ForceLimitError::Argument(a) if matches!(a.arg(), "r_min" | "r_max") => core_error_at(py, "r_range", &e),
        ForceLimitError::Argument(a) if matches!(a.arg(), "zeta_min" | "zeta_max") => {
            core_error_at(py, "damping_range", &e)
        }
        ForceLimitError::Infeasible { .. } => core_error_at(py, "limit_n", &e),
        _ => core_error(py, &e),
    })?;
    let d = PyDict::new(py);
    d.set_item("parameter", sol.parameter)?;
    d.set_item("K", crate::convert::matrix_to_numpy(py, &sol.k))?;
    d.set_item("peak_force_n", sol.peak_force_n)?;
    d.set_item("rms_force_n", sol.rms_force_n)?;
    d.set_item("peak_output", sol.peak_output)?;
    d.set_item("max_real_part", sol.max_real_part)?;
    d.set_item("exceeding", sol.exceeding)?;
    d.set_item("simulations", sol.simulations)?;
    Ok(d)
}
