//! Beyond the thesis: sensor/actuator placement, Butterworth prefilter
//! design and constrained control allocation. Conversions only.

use crate::convert::{computation_error, f64_matrix, f64_vector, input_error, vector_to_numpy};
use crate::model::PyModalModel;
use modal_core::analysis::filters::{butter_lowpass_sos, FilterError};
use modal_core::design::placement::{Candidate, Criterion, PlacementError, PlacementProblem, PlacementSettings, Role};
use modal_core::model::Dof;
use modal_core::plant::Quantity;
use modal_core::sim::allocation::{AllocationError, AllocationMethod, Allocator};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

fn placement_error(py: Python<'_>, e: PlacementError) -> PyErr {
    let arg = match &e {
        PlacementError::NoTargets | PlacementError::Overlap(_) | PlacementError::Unreachable(_) => "targets",
        PlacementError::NoCandidates | PlacementError::Plant(_) | PlacementError::BadIndex { .. } => "candidates",
        PlacementError::BadCount { .. } => "k",
        PlacementError::InvalidParameter { name, .. } => name,
        PlacementError::Undamped(_) | PlacementError::Model(_) => "model",
        PlacementError::Solver(_) => return computation_error(py, e.to_string()),
    };
    input_error(py, format!("{arg}: {e}"))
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
#[pyo3(signature = (model, targets, *, k=1, residual=None, candidates=None, role="actuator",
    quantity="displacement", method="relaxed", criterion="geometric_mean", spillover_weight=0.25))]
pub fn placement<'py>(
    py: Python<'py>,
    model: &PyModalModel,
    targets: Vec<u32>,
    k: usize,
    residual: Option<Vec<u32>>,
    candidates: Option<Vec<(u64, String)>>,
    role: &str,
    quantity: &str,
    method: &str,
    criterion: &str,
    spillover_weight: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let role = match role {
        "actuator" => Role::Actuator,
        "sensor" => Role::Sensor(
            quantity
                .parse::<Quantity>()
                .map_err(|e| input_error(py, format!("quantity: {e}")))?,
        ),
        other => {
            return Err(input_error(
                py,
                format!("role: {other:?} is not \"actuator\" or \"sensor\""),
            ))
        }
    };
    let criterion = match criterion {
        "geometric_mean" => Criterion::GeometricMean,
        "worst_mode" => Criterion::WorstMode,
        other => {
            return Err(input_error(
                py,
                format!("criterion: {other:?} is not \"geometric_mean\" or \"worst_mode\""),
            ))
        }
    };
    let cands = match candidates {
        None => None,
        Some(list) => Some(
            list.into_iter()
                .map(|(node, dof)| {
                    dof.parse::<Dof>()
                        .map(|dof| Candidate { node, dof })
                        .map_err(|e| input_error(py, format!("candidates: {}", e.0)))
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

/// butter_sos(order, cutoff_hz, *, fs_hz) -> ndarray (order/2, 6)
///
/// Digital Butterworth low-pass as second-order sections, rows
/// [b0, b1, b2, 1, a1, a2] (as scipy.signal.butter(order, cutoff_hz,
/// output="sos", fs=fs_hz)); even orders.
#[pyfunction]
#[pyo3(signature = (order, cutoff_hz, *, fs_hz))]
pub fn butter_sos<'py>(
    py: Python<'py>,
    order: usize,
    cutoff_hz: f64,
    fs_hz: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = butter_lowpass_sos(order, cutoff_hz, fs_hz).map_err(|e| {
        let arg = match &e {
            FilterError::Order(_) => "order",
            FilterError::Frequency { name, .. } => name,
        };
        input_error(py, format!("{arg}: {e}"))
    })?;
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
    let limits = f64_vector(F_max, "F_max")?;
    let method = match method {
        "qp" => AllocationMethod::ConstrainedQp,
        "saturation" => AllocationMethod::PseudoInverseSaturation,
        other => {
            return Err(input_error(
                py,
                format!("method: {other:?} is not \"qp\" or \"saturation\""),
            ))
        }
    };
    let err = |e: AllocationError| {
        let arg = match &e {
            AllocationError::Limit { .. } => "F_max",
            AllocationError::Shape { what, .. } if *what == "force limits" => "F_max",
            AllocationError::Shape { .. } => "f",
            AllocationError::NonFinite(w) if *w == "B_L" => "B_L",
            AllocationError::NonFinite(_) => "f",
            AllocationError::Solver(_) => return computation_error(py, e.to_string()),
        };
        input_error(py, format!("{arg}: {e}"))
    };
    let mut alloc = Allocator::new(&b, &limits, method).map_err(err)?;
    let mut out = vec![0.0; b.ncols()];
    alloc.allocate(&demand, &mut out).map_err(err)?;
    Ok(vector_to_numpy(py, &out))
}
