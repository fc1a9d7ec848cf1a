//! `RuntimeController`: the firmware's discrete modal observer controller
//! (the dense predictor kernel `modal_runtime::kernel::predictor_step`, through `design::DynController`), built
//! from a design, for prototyping the exact rig loop in Python.

use crate::convert::core_error;
use crate::convert::{
    f64_limits, f64_matrix, f64_vector, input_error, matrix_to_numpy, modal_space_error, vector_to_numpy,
};
use crate::design::{gain_of, PyObserver};
use crate::model::PyStateSpace;
use faer::Mat;
use modal_core::design::place::PlaceOptions;
use modal_core::design::{DiscreteDesign, DiscreteObserverGain, DynController};
use modal_core::runtime::ControllerStep;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};
use std::sync::{Mutex, MutexGuard, TryLockError};

/// The K (n_actuators, 2 m) and mode numbers of a design argument.
pub(crate) fn design_gain(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Mat<f64>, Vec<u32>)> {
    gain_of(obj).ok_or_else(|| {
        PyTypeError::new_err(format!(
            "{name}: expected an ImscDesign or StateFeedback, got {}",
            obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        ))
    })
}

/// The discrete modal observer controller of the rig (predictor form), one
/// `step(y) -> u` per sample of `sample_time_s`:
///
/// 1. u = clip(-K x_hat, u_min_n, u_max_n)
/// 2. e = y - Cd x_hat - Dd u
/// 3. x_hat <- Ad x_hat + Bd u + Ld e
///
/// Ad = exp(A_o Ts), Bd the zero-order-hold input matrix of the design's
/// modes; the force of sample k depends on y up to k - 1 (plus the
/// feedthrough), and the observer uses the saturated force. The arithmetic is
/// the dense predictor kernel of modal-runtime, the kernel of the firmware and of
/// `simulate`, so results agree to the bit.
///
/// Threads: one controller steps one loop at a time. A call that steps or
/// changes the estimate (step, run, reset, set_estimate, simulate with it)
/// while another thread is inside one raises `ModalSpaceError` ("in use by
/// another thread"); build one controller per thread.
#[pyclass(name = "RuntimeController", module = "modalspace", frozen)]
pub struct PyRuntimeController {
    pub(crate) design: DiscreteDesign,
    ctrl: Mutex<DynController>,
}

impl PyRuntimeController {
    /// The controller's state, or `ModalSpaceError` while another thread
    /// holds it (a `run` with the GIL released).
    pub(crate) fn lock(&self, py: Python<'_>) -> PyResult<MutexGuard<'_, DynController>> {
        self.ctrl.try_lock().map_err(|e| match e {
            TryLockError::WouldBlock => modal_space_error(
                py,
                "RuntimeController: in use by another thread (a controller steps one loop at a time; build one per thread)",
            ),
            TryLockError::Poisoned(_) => modal_space_error(py, "RuntimeController: a previous call panicked; build a new one"),
        })
    }
}

#[pymethods]
impl PyRuntimeController {
    /// RuntimeController(plant, design, *, sample_time_s, observer=None, observer_factor=None, Ld=None, u_min_n=None, u_max_n=None, pole_tol=1e-6)
    ///
    /// plant: the StateSpace (its modes of `design` are the observer's);
    /// design: ImscDesign or StateFeedback, K (n_actuators, 2 m).
    /// sample_time_s: Ts (s), > 0. The discrete observer gain Ld, by one of:
    /// observer (an Observer on the same modes: its continuous poles s are
    /// placed at exp(s Ts)), observer_factor (the plant's poles times the
    /// factor, mapped by exp(s Ts)), Ld ((2 m, n_sensors) explicit);
    /// default observer_factor=5.0. Force limits (N), scalars or one per
    /// actuator; u_max_n alone gives u_min_n = -u_max_n. Default: none.
    #[new]
    #[pyo3(signature = (plant, design, *, sample_time_s, observer=None, observer_factor=None, Ld=None, u_min_n=None, u_max_n=None, pole_tol=None))]
    #[allow(non_snake_case)]
    fn new(
        py: Python<'_>,
        plant: &PyStateSpace,
        design: &Bound<'_, PyAny>,
        sample_time_s: f64,
        observer: Option<PyRef<'_, PyObserver>>,
        observer_factor: Option<f64>,
        Ld: Option<&Bound<'_, PyAny>>,
        u_min_n: Option<&Bound<'_, PyAny>>,
        u_max_n: Option<&Bound<'_, PyAny>>,
        pole_tol: Option<f64>,
    ) -> PyResult<Self> {
        let (k, modes) = design_gain(design, "design")?;
        let (obs_plant, _) = plant
            .plant
            .split(&modes)
            .map_err(|e| input_error(py, format!("design: {e}")))?;
        let given = [observer.is_some(), observer_factor.is_some(), Ld.is_some()];
        if given.iter().filter(|g| **g).count() > 1 {
            return Err(input_error(py, "observer, observer_factor, Ld: give at most one"));
        }
        let ld = Ld.map(|l| f64_matrix(l, "Ld")).transpose()?;
        let mut opts = PlaceOptions::default();
        if let Some(t) = pole_tol {
            opts.pole_tol = t;
        }
        if let Some(f) = observer_factor {
            if !(f.is_finite() && f > 0.0) {
                return Err(input_error(
                    py,
                    format!("observer_factor: must be finite and > 0, got {f}"),
                ));
            }
        }
        if let Some(o) = &observer {
            if o.inner.modes != modes {
                return Err(input_error(
                    py,
                    format!(
                        "observer: its modes {:?} differ from the design's {:?}",
                        o.inner.modes, modes
                    ),
                ));
            }
        }
        let gain = match (&observer, &ld) {
            (Some(o), _) => DiscreteObserverGain::ContinuousPoles(&o.inner.poles),
            (None, Some(l)) => DiscreteObserverGain::Gain(l),
            (None, None) => DiscreteObserverGain::PoleFactor(observer_factor.unwrap_or(5.0)),
        };
        let nu = k.nrows();
        let limits = |obj: Option<&Bound<'_, PyAny>>, name: &str| -> PyResult<Option<Vec<f64>>> {
            let Some(obj) = obj else { return Ok(None) };
            let v = f64_limits(obj, name)?;
            let v = match v.len() {
                1 => vec![v[0]; nu],
                n if n == nu => v,
                n => {
                    return Err(input_error(
                        py,
                        format!("{name}: expected a scalar or {nu} values (one per actuator), got {n}"),
                    ))
                }
            };
            Ok(Some(v))
        };
        let (lo, hi) = (limits(u_min_n, "u_min_n")?, limits(u_max_n, "u_max_n")?);
        let ts = sample_time_s;
        let mut d = py
            .detach(|| DiscreteDesign::new(&obs_plant, &k, gain, ts, &opts))
            .map_err(|e| core_error(py, &e))?;
        if lo.is_some() || hi.is_some() {
            let hi = hi.unwrap_or_else(|| vec![f64::INFINITY; nu]);
            let lo = lo.unwrap_or_else(|| hi.iter().map(|h| -h).collect());
            d = d
                .with_limits(&lo, &hi)
                .map_err(|e| input_error(py, format!("u_min_n, u_max_n: {e}")))?;
        }
        Ok(Self {
            ctrl: Mutex::new(d.to_dyn()),
            design: d,
        })
    }

    /// step(y) -> u: one sample. y: (n_sensors,) measurements (sensor
    /// units, finite); returns the (n_actuators,) forces (N) and advances
    /// the estimate.
    fn step<'py>(&self, py: Python<'py>, y: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (_, ny, nu) = self.design.sizes();
        let y = f64_vector(y, "y")?;
        check_samples(py, &y, ny, "y")?;
        let mut u = vec![0.0; nu];
        self.lock(py)?.step(&y, &mut u);
        Ok(PyArray1::from_vec(py, u))
    }

    /// run(Y) -> U: `step` over the rows of Y (n_samples, n_sensors),
    /// returning U (n_samples, n_actuators) (N); the GIL is released.
    #[allow(non_snake_case)]
    fn run<'py>(&self, py: Python<'py>, Y: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (_, ny, nu) = self.design.sizes();
        let (data, shape) = crate::convert::f64_array(Y, "Y", 2)?;
        if shape[1] != ny {
            return Err(input_error(
                py,
                format!("Y: expected shape (n_samples, {ny}), got {shape:?}"),
            ));
        }
        check_samples(py, &data, data.len(), "Y")?;
        let mut guard = self.lock(py)?;
        let ctrl = &mut *guard;
        let u = py.detach(|| {
            let mut u = vec![0.0; shape[0] * nu];
            for (y, u) in data.chunks_exact(ny.max(1)).zip(u.chunks_exact_mut(nu.max(1))) {
                ctrl.step(y, u);
            }
            u
        });
        Ok(Array2::from_shape_vec((shape[0], nu), u)
            .map_err(|e| input_error(py, e.to_string()))?
            .into_pyarray(py))
    }

    /// Back to a zero estimate.
    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        self.lock(py)?.reset();
        Ok(())
    }

    /// The (2 m,) estimate x_hat = [eta_hat; eta_hat'] the next step uses.
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vector_to_numpy(py, self.lock(py)?.estimate()))
    }

    /// set_estimate(x_hat): sets the (2 m,) estimate.
    fn set_estimate(&self, py: Python<'_>, x_hat: &Bound<'_, PyAny>) -> PyResult<()> {
        let x = f64_vector(x_hat, "x_hat")?;
        check_samples(py, &x, self.design.sizes().0, "x_hat")?;
        self.lock(py)?.set_estimate(&x);
        Ok(())
    }

    /// Sample time Ts (s).
    #[getter]
    fn sample_time_s(&self) -> f64 {
        self.design.ts
    }
    /// Observer mode numbers, in state order.
    #[getter]
    fn modes(&self) -> Vec<u32> {
        self.design.modes.clone()
    }
    /// (2 m, 2 m) Ad = exp(A_o Ts).
    #[getter(Ad)]
    fn ad<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.design.ad)
    }
    /// (2 m, n_actuators) zero-order-hold Bd.
    #[getter(Bd)]
    fn bd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.design.bd)
    }
    /// (2 m, n_sensors) predictor-form observer gain Ld.
    #[getter(Ld)]
    fn ld<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.design.ld)
    }
    /// (n_sensors, 2 m) Cd.
    #[getter(Cd)]
    fn cd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.design.cd)
    }
    /// (n_sensors, n_actuators) Dd.
    #[getter(Dd)]
    fn dd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.design.dd)
    }
    /// (n_actuators, 2 m) K.
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.design.k)
    }
    /// (n_actuators,) lower force limits (N).
    #[getter]
    fn u_min_n<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_to_numpy(py, &self.design.u_min)
    }
    /// (n_actuators,) upper force limits (N).
    #[getter]
    fn u_max_n<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_to_numpy(py, &self.design.u_max)
    }
    /// Number of measurements per sample.
    #[getter]
    fn n_inputs(&self) -> usize {
        self.design.sizes().1
    }
    /// Number of actuator forces per sample.
    #[getter]
    fn n_outputs(&self) -> usize {
        self.design.sizes().2
    }
    /// Number of observer states 2 m.
    #[getter]
    fn n_states(&self) -> usize {
        self.design.sizes().0
    }
    /// A plain dict of the matrices (nested lists), limits, Ts and modes.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let rows = |m: &Mat<f64>| -> Vec<Vec<f64>> {
            (0..m.nrows())
                .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
                .collect()
        };
        d.set_item("sample_time_s", self.design.ts)?;
        d.set_item("modes", self.design.modes.clone())?;
        for (name, m) in [
            ("Ad", &self.design.ad),
            ("Bd", &self.design.bd),
            ("Ld", &self.design.ld),
            ("Cd", &self.design.cd),
            ("Dd", &self.design.dd),
            ("K", &self.design.k),
        ] {
            d.set_item(name, rows(m))?;
        }
        d.set_item("u_min_n", self.design.u_min.clone())?;
        d.set_item("u_max_n", self.design.u_max.clone())?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        let (nx, ny, nu) = self.design.sizes();
        format!(
            "RuntimeController(modes={:?}, Ts={} s, {nx} states, {ny} sensors, {nu} actuators)",
            self.design.modes, self.design.ts
        )
    }
}

/// `v` (finite, as every converted array) has `n` entries (a multiple of
/// the row length for 2-D data).
fn check_samples(py: Python<'_>, v: &[f64], n: usize, name: &str) -> PyResult<()> {
    if v.len() != n {
        return Err(input_error(py, format!("{name}: expected {n} values, got {}", v.len())));
    }
    Ok(())
}
