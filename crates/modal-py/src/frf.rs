//! `frf`: open- and closed-loop frequency responses at given frequencies (Hz).

use crate::convert::core_error;
use crate::convert::{f64_matrix, f64_vector, input_error};
use crate::design::{PyClosedLoop, PyObserver};
use crate::interrupt::interruptible;
use crate::model::PyStateSpace;
use crate::runtime::design_gain;
use modal_core::analysis::closed_loop::closed_loop as core_closed_loop;
use modal_core::analysis::frf::{
    closed_loop_frf, plant_frf, ClosedLoopOutput, Frf, LoopFrf, PlantInput, ResolventMethod, StateSpaceFrf,
};
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray3};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict, PyTuple};

fn resolvent(py: Python<'_>, method: &str) -> PyResult<ResolventMethod> {
    match method {
        "auto" => Ok(ResolventMethod::Auto),
        "eigen" => Ok(ResolventMethod::Eigen),
        "hessenberg" => Ok(ResolventMethod::Hessenberg),
        "lu" => Ok(ResolventMethod::DenseLu),
        _ => Err(input_error(
            py,
            format!("method: expected \"auto\", \"eigen\", \"hessenberg\" or \"lu\", got {method:?}"),
        )),
    }
}

/// Real and imaginary parts, each (n_f, n_out, n_in).
type Parts<'py> = (Bound<'py, PyArray3<f64>>, Bound<'py, PyArray3<f64>>);

fn parts<'py>(py: Python<'py>, h: &Frf) -> Parts<'py> {
    let shape = (h.frequencies_hz().len(), h.n_outputs(), h.n_inputs());
    let re = Array3::from_shape_fn(shape, |(k, i, j)| h.at(k)[(i, j)].re);
    let im = Array3::from_shape_fn(shape, |(k, i, j)| h.at(k)[(i, j)].im);
    (re.into_pyarray(py), im.into_pyarray(py))
}

/// frf(system, frequencies_hz, *, controller=None, observer=None, input="disturbance", output="sensors", method="auto") -> dict
///
/// The native part of `modalspace.frf` (see there): a dict with "re", "im"
/// (n_f, n_out, n_in), "output_names", "input_names" and "route".
#[pyfunction]
#[pyo3(signature = (system, frequencies_hz, *, controller=None, observer=None, input="disturbance", output="sensors", method="auto"))]
pub fn frf<'py>(
    py: Python<'py>,
    system: &Bound<'py, PyAny>,
    frequencies_hz: &Bound<'py, PyAny>,
    controller: Option<&Bound<'py, PyAny>>,
    observer: Option<PyRef<'py, PyObserver>>,
    input: &str,
    output: &str,
    method: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let f = f64_vector(frequencies_hz, "frequencies_hz")?;
    if f.is_empty() {
        return Err(input_error(py, "frequencies_hz: empty (need at least one frequency)"));
    }
    let meth = resolvent(py, method)?;
    let to_sensors = match output {
        "sensors" => true,
        "actuators" => false,
        _ => {
            return Err(input_error(
                py,
                format!("output: expected \"sensors\" or \"actuators\", got {output:?}"),
            ))
        }
    };
    let from_w = match input {
        "disturbance" => true,
        "control" => false,
        _ => {
            return Err(input_error(
                py,
                format!("input: expected \"disturbance\" or \"control\", got {input:?}"),
            ))
        }
    };
    let names = |v: &[String]| v.to_vec();
    let numbered = |p: &str, n: usize| (0..n).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
    let (h, outs, ins, route) = if let Ok(ss) = system.cast::<PyStateSpace>() {
        let ss = ss.borrow();
        let plant = &ss.plant;
        let in_names = names(if from_w {
            plant.disturbance_names()
        } else {
            plant.actuator_names()
        });
        match controller {
            None => {
                if observer.is_some() {
                    return Err(input_error(py, "observer: needs a controller (a design)"));
                }
                if !to_sensors {
                    return Err(input_error(py, "output: \"actuators\" needs a controller"));
                }
                let which = if from_w {
                    PlantInput::Disturbance
                } else {
                    PlantInput::Control
                };
                let h = py
                    .detach(|| plant_frf(plant, which, &f))
                    .map_err(|e| core_error(py, &e))?;
                (h, names(plant.sensor_names()), in_names, "modal sum (open loop)")
            }
            Some(c) => {
                let (k, modes) = design_gain(c, "controller")?;
                let l = match &observer {
                    None => None,
                    Some(o) if o.inner.modes == modes => Some(o.inner.l.clone()),
                    Some(o) => {
                        return Err(input_error(
                            py,
                            format!(
                                "observer: its modes {:?} differ from the controller's {:?}",
                                o.inner.modes, modes
                            ),
                        ))
                    }
                };
                let resp = py.detach(|| {
                    let cl = core_closed_loop(plant, &modes, &k, l.as_ref()).map_err(|e| e.to_string())?;
                    let lf = LoopFrf::new(plant, &modes, &k, l.as_ref(), &cl).map_err(|e| e.to_string())?;
                    lf.eval(&f).map_err(|e| e.to_string())
                });
                let resp = resp.map_err(|e| input_error(py, e))?;
                let h = match (to_sensors, from_w) {
                    (true, true) => resp.y_w,
                    (true, false) => resp.y_v,
                    (false, true) => resp.u_w,
                    (false, false) => resp.u_v,
                };
                let outs = names(if to_sensors {
                    plant.sensor_names()
                } else {
                    plant.actuator_names()
                });
                (h, outs, in_names, "modal loop (Woodbury)")
            }
        }
    } else {
        if controller.is_some() || observer.is_some() {
            return Err(input_error(
                py,
                "controller, observer: only with a StateSpace system (a ClosedLoop or (A, B, C, D) is already closed)",
            ));
        }
        if let Ok(cl) = system.cast::<PyClosedLoop>() {
            if !from_w {
                return Err(input_error(
                    py,
                    "input: a ClosedLoop's FRF starts from its disturbances",
                ));
            }
            let which = if to_sensors {
                ClosedLoopOutput::Sensors
            } else {
                ClosedLoopOutput::Actuators
            };
            let cl = cl.borrow();
            let cl = &cl.inner;
            let h = interruptible(py, || closed_loop_frf(cl, which, &f, meth))?.map_err(|e| core_error(py, &e))?;
            let (no, ni) = (h.n_outputs(), h.n_inputs());
            let outs = numbered(if to_sensors { "y" } else { "u" }, no);
            (h, outs, numbered("w", ni), "state space (closed loop)")
        } else {
            let t = system.cast::<PyTuple>().map_err(|_| {
                PyTypeError::new_err("system: expected a StateSpace, a ClosedLoop or a tuple (A, B, C, D)")
            })?;
            if t.len() != 4 {
                return Err(PyTypeError::new_err(format!(
                    "system: expected a tuple (A, B, C, D), got {} items",
                    t.len()
                )));
            }
            let m: Vec<faer::Mat<f64>> = ["A", "B", "C", "D"]
                .iter()
                .enumerate()
                .map(|(i, n)| f64_matrix(&t.get_item(i)?, n))
                .collect::<PyResult<_>>()?;
            let (h, used) = interruptible(py, || {
                let mut ss = StateSpaceFrf::new(m[0].as_ref(), m[1].as_ref(), m[2].as_ref(), m[3].as_ref(), meth)?;
                ss.eval(&f).map(|h| (h, ss.method()))
            })?
            .map_err(|e| core_error(py, &e))?;
            let route = match used {
                ResolventMethod::Eigen => "state space (eigen)",
                ResolventMethod::Hessenberg => "state space (hessenberg)",
                _ => "state space (lu)",
            };
            let (no, ni) = (h.n_outputs(), h.n_inputs());
            (h, numbered("y", no), numbered("u", ni), route)
        }
    };
    let d = PyDict::new(py);
    let (re, im) = parts(py, &h);
    d.set_item("re", re)?;
    d.set_item("im", im)?;
    d.set_item("output_names", outs)?;
    d.set_item("input_names", ins)?;
    d.set_item("route", route)?;
    Ok(d)
}
