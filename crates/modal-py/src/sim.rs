//! Simulation functions for Python.

use crate::convert::{f64_matrix, f64_vector, input_error, matrix_to_numpy};
use modal_core::sim::lsim::{lsim as core_lsim, LsimMethod, Lti};
use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyAny;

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
        .map_err(|e| input_error(py, e.to_string()))?;
    Ok((matrix_to_numpy(py, &y), matrix_to_numpy(py, &x)))
}
