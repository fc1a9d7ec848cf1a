//! Design and analysis functions for Python: python-control names for the
//! low-level ones (`place`, `ctrb`, `obsv`), modal ones on a `StateSpace`.

use crate::convert::{core_error, linalg_error, modes_arg, parse_name};
use crate::convert::{f64_matrix, f64_vector, matrix_to_numpy, usize_arg};
use crate::model::PyStateSpace;
use faer::{c64, MatRef};
use modal_core::analysis::closed_loop::{closed_loop as core_closed_loop, ClosedLoop};
use modal_core::analysis::kalman as kalman_matrices;
use modal_core::design::coupled::coupled_pole_placement as core_coupled;
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget, KeptFrequency};
use modal_core::design::lqr::{self as core_lqr, GainSolution};
use modal_core::design::observer::{luenberger as core_luenberger, luenberger_at, ObserverDesign};
use modal_core::design::place::{place_observer_with, place_with, PlaceOptions};
use modal_core::design::riccati::RiccatiError;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

/// A (n,) complex array-like as c64 values.
fn complex_vector(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<c64>> {
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("asarray", (obj,))?;
    let re = f64_vector(&np.call_method1("real", (&arr,))?, name)?;
    let im = f64_vector(&np.call_method1("imag", (&arr,))?, name)?;
    Ok(re.into_iter().zip(im).map(|(r, i)| c64::new(r, i)).collect())
}

/// A matrix as nested lists (rows), for `to_dict`.
fn matrix_rows(m: &faer::Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// c64 values as Python complex numbers, for `to_dict`.
fn complex_list<'py>(py: Python<'py>, v: &[c64]) -> Vec<Bound<'py, pyo3::types::PyComplex>> {
    v.iter()
        .map(|z| pyo3::types::PyComplex::from_doubles(py, z.re, z.im))
        .collect()
}

/// c64 values as a (n,) complex128 numpy array.
pub(crate) fn complex_to_numpy<'py>(py: Python<'py>, v: &[c64]) -> PyResult<Bound<'py, PyAny>> {
    py.import("numpy")?
        .call_method1("asarray", (complex_list(py, v), "complex128"))
}

fn options(pole_tol: Option<f64>) -> PlaceOptions {
    let mut o = PlaceOptions::default();
    if let Some(t) = pole_tol {
        o.pole_tol = t;
    }
    o
}

/// place(A, B, poles, *, pole_tol=1e-6) -> K
///
/// State-feedback gain K (m, n) with eig(A - B K) = poles (python-control
/// semantics). Single input: the unique gain by the eigenvector method;
/// several inputs: robust Kautsky-Nichols-Van Dooren placement. Raises
/// InputError for an uncontrollable pair or impossible request, and
/// ComputationError when the achieved poles miss the request by more than
/// pole_tol (relative): an ill-conditioned placement is refused, never
/// returned silently.
#[pyfunction]
#[pyo3(signature = (A, B, poles, *, pole_tol=None))]
#[allow(non_snake_case)]
pub fn place<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    poles: &Bound<'py, PyAny>,
    pole_tol: Option<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, b, p) = (
        f64_matrix(A, "A")?,
        f64_matrix(B, "B")?,
        complex_vector(poles, "poles")?,
    );
    let opts = options(pole_tol);
    let res = py
        .detach(|| place_with(a.as_ref(), b.as_ref(), &p, &opts))
        .map_err(|e| core_error(py, &e))?;
    Ok(matrix_to_numpy(py, &res.k))
}

/// place_poles(A, B, poles, *, rtol=1e-3, maxiter=30, pole_tol=1e-6) -> dict
///
/// The native part of `modalspace.signal.place_poles`: a dict with
/// "gain_matrix" K (m, n), "computed_poles" (eig(A - B K), in the order of
/// `poles`), "nb_iter" (KNV sweeps, 0 for one input) and "rtol" (relative
/// change of |det X| over the last sweep). rtol stops the sweeps (SciPy's
/// meaning), maxiter caps them; pole_tol as in `place`.
#[pyfunction]
#[pyo3(signature = (A, B, poles, *, rtol=1e-3, maxiter=None, pole_tol=None))]
#[allow(non_snake_case)]
pub fn place_poles<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    poles: &Bound<'py, PyAny>,
    rtol: f64,
    maxiter: Option<&Bound<'py, PyAny>>,
    pole_tol: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let (a, b, p) = (
        f64_matrix(A, "A")?,
        f64_matrix(B, "B")?,
        complex_vector(poles, "poles")?,
    );
    let mut opts = options(pole_tol);
    opts.tol = rtol;
    if let Some(m) = maxiter {
        opts.max_iter = usize_arg(m, "maxiter")?;
    }
    let res = py
        .detach(|| place_with(a.as_ref(), b.as_ref(), &p, &opts))
        .map_err(|e| core_error(py, &e))?;
    let d = PyDict::new(py);
    d.set_item("gain_matrix", matrix_to_numpy(py, &res.k))?;
    d.set_item("computed_poles", complex_to_numpy(py, &res.achieved_poles)?)?;
    d.set_item("nb_iter", res.iterations)?;
    d.set_item("rtol", res.rel_change)?;
    Ok(d)
}

/// place_observer(A, C, poles, *, pole_tol=1e-6) -> L
///
/// Observer gain L (n, p) with eig(A - L C) = poles (dual of place).
#[pyfunction]
#[pyo3(signature = (A, C, poles, *, pole_tol=None))]
#[allow(non_snake_case)]
pub fn place_observer<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    C: &Bound<'py, PyAny>,
    poles: &Bound<'py, PyAny>,
    pole_tol: Option<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, c, p) = (
        f64_matrix(A, "A")?,
        f64_matrix(C, "C")?,
        complex_vector(poles, "poles")?,
    );
    let opts = options(pole_tol);
    let res = py
        .detach(|| place_observer_with(a.as_ref(), c.as_ref(), &p, &opts))
        .map_err(|e| core_error(py, &e))?;
    Ok(matrix_to_numpy(py, &res.k))
}

/// ctrb(A, B) -> [B, AB, ..., A^(n-1) B] (python-control semantics).
#[pyfunction]
#[allow(non_snake_case)]
pub fn ctrb<'py>(py: Python<'py>, A: &Bound<'py, PyAny>, B: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, b) = (f64_matrix(A, "A")?, f64_matrix(B, "B")?);
    let m = kalman_matrices::ctrb(a.as_ref(), b.as_ref()).map_err(|e| core_error(py, &e))?;
    Ok(matrix_to_numpy(py, &m))
}

/// obsv(A, C) -> [C; CA; ...; C A^(n-1)] (python-control semantics).
#[pyfunction]
#[allow(non_snake_case)]
pub fn obsv<'py>(py: Python<'py>, A: &Bound<'py, PyAny>, C: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, c) = (f64_matrix(A, "A")?, f64_matrix(C, "C")?);
    let m = kalman_matrices::obsv(a.as_ref(), c.as_ref()).map_err(|e| core_error(py, &e))?;
    Ok(matrix_to_numpy(py, &m))
}

/// pbh(A, B) -> (eigenvalues, measures)
///
/// Per-eigenvalue PBH controllability measure: the normalised smallest
/// singular value of [A - lambda I, B] (0 = uncontrollable), sorted by
/// |lambda|. For the observability measure pass (A.T, C.T).
#[pyfunction]
#[allow(non_snake_case)]
pub fn pbh<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Vec<f64>)> {
    let (a, b) = (f64_matrix(A, "A")?, f64_matrix(B, "B")?);
    let modes = kalman_matrices::pbh_controllable_modes(a.as_ref(), b.as_ref()).map_err(|e| core_error(py, &e))?;
    let eig: Vec<c64> = modes.iter().map(|m| m.eigenvalue).collect();
    Ok((complex_to_numpy(py, &eig)?, modes.iter().map(|m| m.measure).collect()))
}

/// An IMSC design: modal gains g (1/s^2), h (1/s) per controlled mode and the
/// physical gain K (u = -K x_c, x_c = [eta_c; eta_c']).
#[pyclass(name = "ImscDesign", module = "modalspace")]
pub struct PyImscDesign {
    inner: ImscDesign,
    modes: Vec<u32>,
}

#[pymethods]
impl PyImscDesign {
    /// (n_actuators, 2 m_c) physical gain.
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.inner.k)
    }
    /// Displacement gains g_r (1/s^2), one per controlled mode.
    #[getter]
    fn g(&self) -> Vec<f64> {
        self.inner.gains.iter().map(|g| g.g).collect()
    }
    /// Velocity gains h_r (1/s), one per controlled mode.
    #[getter]
    fn h(&self) -> Vec<f64> {
        self.inner.gains.iter().map(|g| g.h).collect()
    }
    /// Controlled mode numbers.
    #[getter]
    fn modes(&self) -> Vec<u32> {
        self.modes.clone()
    }
    /// ||B_L K - G|| / ||G||: 0 when the modal forces are realised exactly.
    #[getter]
    fn allocation_error(&self) -> f64 {
        self.inner.allocation_error
    }
    /// Whether the actuators realise the modal forces exactly.
    #[getter]
    fn exact(&self) -> bool {
        self.inner.is_exact()
    }
    /// A plain dict: "modes", "g" (1/s^2), "h" (1/s), "K" (nested lists,
    /// N per unit modal state), "allocation_error", "exact".
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("modes", self.modes.clone())?;
        d.set_item("g", self.g())?;
        d.set_item("h", self.h())?;
        d.set_item("K", matrix_rows(&self.inner.k))?;
        d.set_item("allocation_error", self.inner.allocation_error)?;
        d.set_item("exact", self.exact())?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        format!(
            "ImscDesign(modes={:?}, g={:?}, h={:?}, exact={})",
            self.modes,
            self.g(),
            self.h(),
            self.exact()
        )
    }
}

fn controlled(py: Python<'_>, plant: &PyStateSpace, modes: &[u32]) -> PyResult<modal_core::plant::ModalPlant> {
    plant.plant.split(modes).map(|(c, _)| c).map_err(|e| core_error(py, &e))
}

pub(crate) fn allocation(allow_inexact: bool) -> Allocation {
    if allow_inexact {
        Allocation::AllowInexact
    } else {
        Allocation::RequireExact
    }
}

/// imsc_pole_placement(plant, modes, *, damping=1/sqrt(2), keep="natural", poles=None, allow_inexact=False) -> ImscDesign
///
/// Independent modal space control by pole placement (thesis 4.2.1) of the
/// controlled `modes` (mode numbers) of `plant`. keep="natural" keeps each
/// mode's undamped natural frequency (g = 0, h = 2 omega (zeta_d - zeta));
/// keep="damped" is the thesis's eq. 4.13 read literally (damped frequency
/// kept; achieved damping zeta_d / sqrt(1 + zeta_d^2)). poles: explicit
/// closed-loop poles (one complex pole with Im >= 0 per mode) instead.
/// With fewer independent actuators than modes the allocation is inexact:
/// an InputError unless allow_inexact=True.
#[pyfunction]
#[pyo3(signature = (plant, modes, *, damping=None, keep="natural", poles=None, allow_inexact=false))]
pub fn imsc_pole_placement(
    py: Python<'_>,
    plant: &PyStateSpace,
    modes: &Bound<'_, PyAny>,
    damping: Option<&Bound<'_, PyAny>>,
    keep: &str,
    poles: Option<&Bound<'_, PyAny>>,
    allow_inexact: bool,
) -> PyResult<PyImscDesign> {
    let modes = modes_arg(modes, "modes")?;
    let ctrl = controlled(py, plant, &modes)?;
    let targets: Vec<ImscTarget> = match poles {
        Some(p) => complex_vector(p, "poles")?
            .into_iter()
            .map(|z| ImscTarget::Pole { re: z.re, im: z.im })
            .collect(),
        None => {
            let z = match damping {
                Some(d) => f64_vector(d, "damping")?,
                None => vec![std::f64::consts::FRAC_1_SQRT_2],
            };
            let keep: KeptFrequency = parse_name(py, "keep", keep)?;
            z.into_iter().map(|z| keep.target(z)).collect()
        }
    };
    let inner =
        ImscDesign::pole_placement(&ctrl, &targets, allocation(allow_inexact)).map_err(|e| core_error(py, &e))?;
    Ok(PyImscDesign { inner, modes })
}

/// imsc_optimal(plant, modes, *, R=1e-3, allow_inexact=False) -> ImscDesign
///
/// Meirovitch's steady-state optimal IMSC (thesis 4.2.2): per mode the LQR
/// gain of its 2x2 system with Q_r = diag(omega_r^2, 1) and control weight
/// R (scalar or one per mode).
#[pyfunction]
#[pyo3(signature = (plant, modes, *, R=None, allow_inexact=false))]
#[allow(non_snake_case)]
pub fn imsc_optimal(
    py: Python<'_>,
    plant: &PyStateSpace,
    modes: &Bound<'_, PyAny>,
    R: Option<&Bound<'_, PyAny>>,
    allow_inexact: bool,
) -> PyResult<PyImscDesign> {
    let modes = modes_arg(modes, "modes")?;
    let ctrl = controlled(py, plant, &modes)?;
    let r = match R {
        Some(r) => f64_vector(r, "R")?,
        None => vec![1e-3],
    };
    let inner = ImscDesign::optimal(&ctrl, &r, allocation(allow_inexact)).map_err(|e| core_error(py, &e))?;
    Ok(PyImscDesign { inner, modes })
}

/// An observer on a set of modes: gain L (2 m_o, n_sensors).
#[pyclass(name = "Observer", module = "modalspace")]
pub struct PyObserver {
    pub(crate) inner: ObserverDesign,
}

#[pymethods]
impl PyObserver {
    /// (2 m_o, n_sensors) observer gain.
    #[getter(L)]
    fn l<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.inner.l)
    }
    /// Observed mode numbers.
    #[getter]
    fn modes(&self) -> Vec<u32> {
        self.inner.modes.clone()
    }
    /// Requested poles of A_o - L C_o (1/s).
    #[getter]
    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        complex_to_numpy(py, &self.inner.poles)
    }
    /// Achieved poles, recomputed from L.
    #[getter]
    fn achieved_poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        complex_to_numpy(py, &self.inner.achieved_poles)
    }
    /// A plain dict: "modes", "L" (nested lists), "poles" and
    /// "achieved_poles" (lists of complex, 1/s).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("modes", self.inner.modes.clone())?;
        d.set_item("L", matrix_rows(&self.inner.l))?;
        d.set_item("poles", complex_list(py, &self.inner.poles))?;
        d.set_item("achieved_poles", complex_list(py, &self.inner.achieved_poles))?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        format!(
            "Observer(modes={:?}, L shape=({}, {}))",
            self.inner.modes,
            self.inner.l.nrows(),
            self.inner.l.ncols()
        )
    }
}

/// luenberger(plant, modes, *, factor=5.0, poles=None, pole_tol=1e-6) -> Observer
///
/// Luenberger observer on `modes` of `plant` (dual pole placement) with
/// poles `factor` times the plant's (thesis: 5-10), or explicit `poles`.
/// Refuses (ComputationError) a gain whose poles miss the request.
#[pyfunction]
#[pyo3(signature = (plant, modes, *, factor=5.0, poles=None, pole_tol=None))]
pub fn luenberger(
    py: Python<'_>,
    plant: &PyStateSpace,
    modes: &Bound<'_, PyAny>,
    factor: f64,
    poles: Option<&Bound<'_, PyAny>>,
    pole_tol: Option<f64>,
) -> PyResult<PyObserver> {
    let modes = modes_arg(modes, "modes")?;
    let obs_plant = controlled(py, plant, &modes)?;
    let opts = options(pole_tol);
    let inner = match poles {
        Some(p) => {
            let p = complex_vector(p, "poles")?;
            py.detach(|| luenberger_at(&obs_plant, &p, &opts))
        }
        None => py.detach(|| core_luenberger(&obs_plant, factor, &opts)),
    }
    .map_err(|e| core_error(py, &e))?;
    Ok(PyObserver { inner })
}

/// The closed loop of a plant (every modelled mode) with a controller and
/// optional observer on some modes, with its eigenvalues and spillover.
#[pyclass(name = "ClosedLoop", module = "modalspace")]
pub struct PyClosedLoop {
    pub(crate) inner: ClosedLoop,
}

#[pymethods]
impl PyClosedLoop {
    /// Closed-loop state matrix.
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.inner.a)
    }
    /// Disturbance input matrix.
    #[getter(B_w)]
    fn b_w<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.inner.b_w)
    }
    /// Sensor output matrix (y = C_y z + D_y w).
    #[getter(C_y)]
    fn c_y<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.inner.c_y)
    }
    /// Sensor feedthrough from the disturbances.
    #[getter(D_y)]
    fn d_y<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.inner.d_y)
    }
    /// Actuator command output matrix (u = C_u z).
    #[getter(C_u)]
    fn c_u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.inner.c_u)
    }
    /// Every closed-loop eigenvalue (1/s).
    #[getter]
    fn eigenvalues<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        complex_to_numpy(py, &self.inner.eigenvalues)
    }
    /// Largest real part (1/s): negative means stable.
    #[getter]
    fn max_real_part(&self) -> f64 {
        self.inner.max_real_part
    }
    /// Stability verdict (every real part below -1e-9 1/s).
    #[getter]
    fn stable(&self) -> bool {
        self.inner.is_stable(1e-9)
    }
    /// Control spillover B_r K.
    #[getter]
    fn control_spillover<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.inner.control_spillover)
    }
    /// Observation spillover L C_r.
    #[getter]
    fn observation_spillover<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.inner.observation_spillover)
    }
    /// Poles with Im >= 0 as (natural frequency in Hz, damping ratio) pairs,
    /// by increasing frequency.
    #[getter]
    fn modal_damping(&self) -> Vec<(f64, f64)> {
        self.inner
            .poles
            .iter()
            .map(|p| (p.natural_frequency_hz, p.damping))
            .collect()
    }
    /// A plain dict of the verdict and poles.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("stable", self.stable())?;
        d.set_item("max_real_part", self.inner.max_real_part)?;
        d.set_item("modal_damping", self.modal_damping())?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        format!(
            "ClosedLoop({} states, {}, max real part {:.4} 1/s)",
            self.inner.a.nrows(),
            if self.stable() { "stable" } else { "UNSTABLE" },
            self.inner.max_real_part
        )
    }
}

/// closed_loop(plant, modes, K, L=None) -> ClosedLoop
///
/// The full closed loop: `plant` with every modelled mode, u = -K x_hat with
/// K (n_actuators, 2 m_o) over the modes `modes`; with an observer gain L
/// (2 m_o, n_sensors) on the same modes, or on the true modal states when
/// L is None. Reports eigenvalues, stability and spillover (thesis 4.4).
#[pyfunction]
#[pyo3(signature = (plant, modes, K, L=None))]
#[allow(non_snake_case)]
pub fn closed_loop(
    py: Python<'_>,
    plant: &PyStateSpace,
    modes: &Bound<'_, PyAny>,
    K: &Bound<'_, PyAny>,
    L: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyClosedLoop> {
    let modes = modes_arg(modes, "modes")?;
    let k = f64_matrix(K, "K")?;
    let l = L.map(|l| f64_matrix(l, "L")).transpose()?;
    let inner = py
        .detach(|| core_closed_loop(&plant.plant, &modes, &k, l.as_ref()))
        .map_err(|e| core_error(py, &e))?;
    Ok(PyClosedLoop { inner })
}

type Gain<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyAny>);

fn gain_tuple<'py>(py: Python<'py>, g: &GainSolution) -> PyResult<Gain<'py>> {
    Ok((
        matrix_to_numpy(py, &g.gain),
        matrix_to_numpy(py, &g.x),
        complex_to_numpy(py, &g.eigenvalues)?,
    ))
}

fn opt_matrix(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<faer::Mat<f64>>> {
    obj.map(|o| f64_matrix(o, name)).transpose()
}

/// The shared body of the Riccati-based wrappers: converts the named matrix
/// arguments and the optional last one (S, N or NN), runs `solve` with the
/// GIL released and maps its error (no stabilising solution: a
/// `LinAlgError`, also `numpy.linalg.LinAlgError`).
fn riccati_call<'py, const N: usize, T: Send>(
    py: Python<'py>,
    args: [(&Bound<'py, PyAny>, &str); N],
    optional: (Option<&Bound<'py, PyAny>>, &str),
    solve: impl FnOnce([MatRef<'_, f64>; N], Option<MatRef<'_, f64>>) -> Result<T, RiccatiError> + Send,
) -> PyResult<T> {
    let mats = args
        .iter()
        .map(|(obj, name)| f64_matrix(obj, name))
        .collect::<PyResult<Vec<_>>>()?;
    let extra = opt_matrix(optional.0, optional.1)?;
    py.detach(|| {
        solve(
            core::array::from_fn(|i| mats[i].as_ref()),
            extra.as_ref().map(|m| m.as_ref()),
        )
    })
    .map_err(|e| linalg_error(py, &e))
}

/// lqr(A, B, Q, R, N=None) -> (K, X, E)
///
/// python-control's lqr: u = -K x, K = R^-1 (B'X + N'), E = eig(A - B K).
#[pyfunction]
#[pyo3(signature = (A, B, Q, R, N=None))]
#[allow(non_snake_case)]
pub fn lqr<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: &Bound<'py, PyAny>,
    N: Option<&Bound<'py, PyAny>>,
) -> PyResult<Gain<'py>> {
    let args = [(A, "A"), (B, "B"), (Q, "Q"), (R, "R")];
    let sol = riccati_call(py, args, (N, "N"), |[a, b, q, r], n| core_lqr::lqr(a, b, q, r, n))?;
    gain_tuple(py, &sol)
}

/// dlqr(A, B, Q, R, N=None) -> (K, X, E): python-control's dlqr.
#[pyfunction]
#[pyo3(signature = (A, B, Q, R, N=None))]
#[allow(non_snake_case)]
pub fn dlqr<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: &Bound<'py, PyAny>,
    N: Option<&Bound<'py, PyAny>>,
) -> PyResult<Gain<'py>> {
    let args = [(A, "A"), (B, "B"), (Q, "Q"), (R, "R")];
    let sol = riccati_call(py, args, (N, "N"), |[a, b, q, r], n| core_lqr::dlqr(a, b, q, r, n))?;
    gain_tuple(py, &sol)
}

/// lqe(A, G, C, QN, RN, NN=None) -> (L, P, E)
///
/// python-control's lqe: steady-state Kalman gain of x' = Ax + Gw,
/// y = Cx + v; E = eig(A - L C).
#[pyfunction]
#[pyo3(signature = (A, G, C, QN, RN, NN=None))]
#[allow(non_snake_case)]
pub fn lqe<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    G: &Bound<'py, PyAny>,
    C: &Bound<'py, PyAny>,
    QN: &Bound<'py, PyAny>,
    RN: &Bound<'py, PyAny>,
    NN: Option<&Bound<'py, PyAny>>,
) -> PyResult<Gain<'py>> {
    let args = [(A, "A"), (G, "G"), (C, "C"), (QN, "QN"), (RN, "RN")];
    let sol = riccati_call(py, args, (NN, "NN"), |[a, g, c, qn, rn], nn| {
        core_lqr::lqe(a, g, c, qn, rn, nn)
    })?;
    gain_tuple(py, &sol)
}

/// dlqe(A, G, C, QN, RN, NN=None) -> (L, P, E): python-control's dlqe
/// (predictor form x[k+1] = A x + B u + L (y - C x)).
#[pyfunction]
#[pyo3(signature = (A, G, C, QN, RN, NN=None))]
#[allow(non_snake_case)]
pub fn dlqe<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    G: &Bound<'py, PyAny>,
    C: &Bound<'py, PyAny>,
    QN: &Bound<'py, PyAny>,
    RN: &Bound<'py, PyAny>,
    NN: Option<&Bound<'py, PyAny>>,
) -> PyResult<Gain<'py>> {
    let args = [(A, "A"), (G, "G"), (C, "C"), (QN, "QN"), (RN, "RN")];
    let sol = riccati_call(py, args, (NN, "NN"), |[a, g, c, qn, rn], nn| {
        core_lqr::dlqe(a, g, c, qn, rn, nn)
    })?;
    gain_tuple(py, &sol)
}

/// A state-feedback gain on the controlled modes with its closed-loop poles.
#[pyclass(name = "StateFeedback", module = "modalspace")]
pub struct PyStateFeedback {
    k: faer::Mat<f64>,
    modes: Vec<u32>,
    poles: Vec<c64>,
}

#[pymethods]
impl PyStateFeedback {
    /// (n_actuators, 2 m_c) gain, u = -K x_c.
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_to_numpy(py, &self.k)
    }
    /// Controlled mode numbers.
    #[getter]
    fn modes(&self) -> Vec<u32> {
        self.modes.clone()
    }
    /// Closed-loop poles of A_c - B_c K.
    #[getter]
    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        complex_to_numpy(py, &self.poles)
    }
    /// A plain dict: "modes", "K" (nested lists), "poles" (list of complex, 1/s).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("modes", self.modes.clone())?;
        d.set_item("K", matrix_rows(&self.k))?;
        d.set_item("poles", complex_list(py, &self.poles))?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        format!(
            "StateFeedback(modes={:?}, K shape=({}, {}))",
            self.modes,
            self.k.nrows(),
            self.k.ncols()
        )
    }
}

/// coupled_pole_placement(plant, modes, *, damping=1/sqrt(2), pole_tol=1e-6) -> StateFeedback
///
/// Pole placement on the whole controlled modal state (A_c, B_c): each mode
/// gets damping `damping` at its undamped natural frequency. Works with
/// fewer actuators than modes, as long as each mode is controllable.
#[pyfunction]
#[pyo3(signature = (plant, modes, *, damping=None, pole_tol=None))]
pub fn coupled_pole_placement(
    py: Python<'_>,
    plant: &PyStateSpace,
    modes: &Bound<'_, PyAny>,
    damping: Option<&Bound<'_, PyAny>>,
    pole_tol: Option<f64>,
) -> PyResult<PyStateFeedback> {
    let modes = modes_arg(modes, "modes")?;
    let ctrl = controlled(py, plant, &modes)?;
    let z = match damping {
        Some(d) => f64_vector(d, "damping")?,
        None => vec![std::f64::consts::FRAC_1_SQRT_2],
    };
    let targets: Vec<ImscTarget> = z.into_iter().map(ImscTarget::Damping).collect();
    let opts = options(pole_tol);
    let d = core_coupled(&ctrl, &targets, &opts).map_err(|e| core_error(py, &e))?;
    Ok(PyStateFeedback {
        k: d.k,
        modes,
        poles: d.achieved_poles,
    })
}

/// coupled_lqr(plant, modes, *, R=1e-3) -> StateFeedback
///
/// LQR on the controlled modal state with the energy weighting
/// Q = 1/2 blockdiag(Omega^2, I) and R scalar or one per actuator.
#[pyfunction]
#[pyo3(signature = (plant, modes, *, R=None))]
#[allow(non_snake_case)]
pub fn coupled_lqr(
    py: Python<'_>,
    plant: &PyStateSpace,
    modes: &Bound<'_, PyAny>,
    R: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyStateFeedback> {
    let modes = modes_arg(modes, "modes")?;
    let ctrl = controlled(py, plant, &modes)?;
    let r = match R {
        Some(r) => f64_vector(r, "R")?,
        None => vec![1e-3],
    };
    let sol = py
        .detach(|| core_lqr::coupled_lqr(&ctrl, &r))
        .map_err(|e| core_error(py, &e))?;
    Ok(PyStateFeedback {
        k: sol.gain,
        modes,
        poles: sol.eigenvalues,
    })
}

/// kalman(plant, modes, *, process_noise=1.0, sensor_noise=1e-12) -> Observer
///
/// Steady-state Kalman observer on `modes`: process noise (N^2 s, per
/// disturbance input, or per actuator when the plant has none) and sensor
/// noise covariances (per sensor, in the sensor's units squared times s).
#[pyfunction]
#[pyo3(signature = (plant, modes, *, process_noise=None, sensor_noise=None))]
pub fn kalman(
    py: Python<'_>,
    plant: &PyStateSpace,
    modes: &Bound<'_, PyAny>,
    process_noise: Option<&Bound<'_, PyAny>>,
    sensor_noise: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyObserver> {
    let modes = modes_arg(modes, "modes")?;
    let obs_plant = controlled(py, plant, &modes)?;
    let qn = process_noise
        .map(|p| f64_vector(p, "process_noise"))
        .transpose()?
        .unwrap_or(vec![1.0]);
    let rn = sensor_noise
        .map(|p| f64_vector(p, "sensor_noise"))
        .transpose()?
        .unwrap_or(vec![1e-12]);
    let sol = py
        .detach(|| core_lqr::kalman_observer(&obs_plant, &qn, &rn))
        .map_err(|e| core_error(py, &e))?;
    Ok(PyObserver {
        inner: ObserverDesign {
            modes,
            l: sol.gain,
            poles: sol.eigenvalues.clone(),
            achieved_poles: sol.eigenvalues,
        },
    })
}

/// The state-feedback gain of a design object (`ImscDesign` or
/// `StateFeedback`): K (n_actuators, 2 m) and its mode numbers; `None` for
/// any other object.
pub(crate) fn gain_of(obj: &Bound<'_, PyAny>) -> Option<(faer::Mat<f64>, Vec<u32>)> {
    if let Ok(d) = obj.cast::<PyImscDesign>() {
        let d = d.borrow();
        return Some((d.inner.k.clone(), d.modes.clone()));
    }
    if let Ok(d) = obj.cast::<PyStateFeedback>() {
        let d = d.borrow();
        return Some((d.k.clone(), d.modes.clone()));
    }
    None
}
