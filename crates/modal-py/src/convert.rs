//! numpy <-> core conversions and error mapping. No numerics here.

use faer::Mat;
use modal_core::error::{ArgumentError, Classify, ErrorKind};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyAny;

/// The `modalspace.errors` exception classes.
fn error_class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("modalspace.errors")?.getattr(name)
}

/// The one conversion of a modal-core error: an `InputError` or a
/// `ComputationError` as its [`Classify::kind`] says, with its message.
pub fn core_error(py: Python<'_>, e: &impl Classify) -> PyErr {
    classified(py, e.kind(), e.to_string())
}

/// [`core_error`] with the message prefixed by `context` (the Python
/// argument the error concerns, or what failed).
pub fn core_error_at(py: Python<'_>, context: &str, e: &impl Classify) -> PyErr {
    classified(py, e.kind(), format!("{context}: {e}"))
}

/// The conversion of an error of a matrix equation (Riccati, Lyapunov):
/// an `InputError` for bad input, otherwise a `LinAlgError` (a
/// `ComputationError` that is also `numpy.linalg.LinAlgError`, the class
/// SciPy raises when no stabilising solution exists).
pub fn linalg_error(py: Python<'_>, e: &impl Classify) -> PyErr {
    match e.kind() {
        ErrorKind::Input => input_error(py, e.to_string()),
        ErrorKind::Computation => error_instance(py, "LinAlgError", e.to_string()),
    }
}

fn classified(py: Python<'_>, kind: ErrorKind, msg: String) -> PyErr {
    match kind {
        ErrorKind::Input => input_error(py, msg),
        ErrorKind::Computation => computation_error(py, msg),
    }
}

/// An instance of the `modalspace.errors` class `name` with message `msg`.
fn error_instance(py: Python<'_>, name: &str, msg: String) -> PyErr {
    match error_class(py, name) {
        Ok(cls) => PyErr::from_value(
            cls.call1((msg,))
                .unwrap_or_else(|e| e.into_value(py).into_bound(py).into_any()),
        ),
        Err(e) => e,
    }
}

/// `s` read as a `T` by the core's `FromStr`: an unknown name is an
/// `InputError` naming the argument `arg` and the known names.
pub fn parse_name<T: std::str::FromStr<Err = ArgumentError>>(py: Python<'_>, arg: &str, s: &str) -> PyResult<T> {
    s.parse()
        .map_err(|e: ArgumentError| core_error(py, &e.with_arg(arg.to_string())))
}

/// An `InputError` (subclass of `ModalSpaceError` and `ValueError`).
pub fn input_error(py: Python<'_>, msg: impl Into<String>) -> PyErr {
    error_instance(py, "InputError", msg.into())
}

/// A `ModalSpaceError` (the base class), for errors that are neither the
/// input's nor the computation's: an object in use by another thread.
pub fn modal_space_error(py: Python<'_>, msg: impl Into<String>) -> PyErr {
    error_instance(py, "ModalSpaceError", msg.into())
}

/// A `ComputationError` (subclass of `ModalSpaceError` and `RuntimeError`).
pub fn computation_error(py: Python<'_>, msg: impl Into<String>) -> PyErr {
    error_instance(py, "ComputationError", msg.into())
}

/// A float64 array-like argument, copied to row-major order with its shape,
/// every entry finite.
///
/// Accepts anything `numpy.asarray` turns into a real numeric array (lists,
/// int arrays, C or Fortran order); complex, string and object arrays are a
/// `TypeError` naming `name`; a wrong number of dimensions or a NaN or
/// infinite entry an `InputError` naming it.
pub fn f64_array(obj: &Bound<'_, PyAny>, name: &str, ndim: usize) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let (data, shape) = f64_array_any(obj, name, ndim)?;
    ArgumentError::check_finite(name.to_string(), &data).map_err(|e| core_error(obj.py(), &e))?;
    Ok((data, shape))
}

/// The shape of an array-like argument, without copying it (a broadcast
/// view of a billion rows stays a view): for checks before [`f64_array`].
pub fn array_shape(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<usize>> {
    let np = obj.py().import("numpy")?;
    np.call_method1("shape", (obj,))
        .and_then(|s| s.extract())
        .map_err(|_| PyTypeError::new_err(format!("{name}: expected a real numeric array, got {}", type_name(obj))))
}

/// [`f64_array`] without the finiteness check: for arguments whose every
/// entry the core checks itself with a finer name (`ModalModel`'s
/// `frequencies_hz[mode 1]`), and for force limits (+-inf allowed).
pub fn f64_array_any(obj: &Bound<'_, PyAny>, name: &str, ndim: usize) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj,))
        .map_err(|_| PyTypeError::new_err(format!("{name}: expected a real numeric array, got {}", type_name(obj))))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u" | "b") {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(PyTypeError::new_err(format!(
            "{name}: expected a real numeric (float64) array, got dtype {dtype}"
        )));
    }
    let arr = np.call_method1("asarray", (arr, "float64"))?;
    let arr = arr
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| PyTypeError::new_err(format!("{name}: expected a float64 array")))?;
    let shape = arr.shape().to_vec();
    if shape.len() != ndim {
        return Err(input_error(
            py,
            format!("{name}: expected a {ndim}-D array, got shape {shape:?}"),
        ));
    }
    // A broadcast view of a billion entries is no copy until here.
    let count = shape.iter().fold(1u128, |n, &d| n.saturating_mul(d as u128));
    modal_core::memory::check(name.to_string(), count, "values", 8, "pass fewer values")
        .map_err(|e| core_error(py, &e))?;
    let ro = arr.readonly();
    let data: Vec<f64> = ro.as_array().iter().copied().collect();
    Ok((data, shape))
}

/// A 1-D float64 array argument; a scalar is accepted as length 1. Every
/// entry finite (an `InputError` naming `name` otherwise).
pub fn f64_vector(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    if let Ok(v) = obj.extract::<f64>() {
        ArgumentError::check_finite(name.to_string(), &[v]).map_err(|e| core_error(obj.py(), &e))?;
        return Ok(vec![v]);
    }
    Ok(f64_array(obj, name, 1)?.0)
}

/// Force limits (N): a scalar or 1-D array, +-inf allowed (no limit), NaN
/// an `InputError` naming `name`.
pub fn f64_limits(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let v = match obj.extract::<f64>() {
        Ok(v) => vec![v],
        Err(_) => f64_array_any(obj, name, 1)?.0,
    };
    if let Some(i) = v.iter().position(|x| x.is_nan()) {
        return Err(core_error(
            obj.py(),
            &ArgumentError::out_of_range(format!("{name}[{i}]"), "NaN", "a number or +-inf"),
        ));
    }
    Ok(v)
}

/// A 2-D float64 array argument as a faer matrix, every entry finite.
pub fn f64_matrix(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Mat<f64>> {
    let (data, shape) = f64_array(obj, name, 2)?;
    Ok(Mat::from_fn(shape[0], shape[1], |i, j| data[i * shape[1] + j]))
}

/// An integer argument of type `T`: a Python (or NumPy) integer that fits
/// `T`. Negative or too large values are an `InputError` naming `name`
/// (never Python's `OverflowError`); a non-integer a `TypeError` naming it.
fn int_arg<T: TryFrom<i128>>(obj: &Bound<'_, PyAny>, name: &str, max: u128) -> PyResult<T> {
    let py = obj.py();
    let range = || format!("an integer in 0 ..= {max}");
    let out_of_range = |value: String| core_error(py, &ArgumentError::out_of_range(name.to_string(), value, range()));
    if obj.is_instance_of::<pyo3::types::PyFloat>() {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected an integer, got float {}",
            obj.repr().map(|r| r.to_string()).unwrap_or_default()
        )));
    }
    match obj.extract::<i128>() {
        Ok(v) => T::try_from(v).map_err(|_| out_of_range(v.to_string())),
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(py) => {
            Err(out_of_range(obj.str().map(|s| s.to_string()).unwrap_or_default()))
        }
        Err(_) => Err(PyTypeError::new_err(format!(
            "{name}: expected an integer, got {}",
            type_name(obj)
        ))),
    }
}

/// A non-negative integer argument (a count, a size, an index).
pub fn usize_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    int_arg(obj, name, usize::MAX as u128)
}

/// A 64-bit unsigned integer argument (a seed, a node id).
pub fn u64_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<u64> {
    int_arg(obj, name, u64::MAX as u128)
}

/// A mode number argument (>= 1: mode numbers are 1-based labels).
pub fn mode_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<u32> {
    let n: u32 = int_arg(obj, name, u32::MAX as u128)?;
    if n == 0 {
        return Err(core_error(
            obj.py(),
            &ArgumentError::out_of_range(name.to_string(), 0, "a mode number >= 1"),
        ));
    }
    Ok(n)
}

/// A list of mode numbers (each as [`mode_arg`], named `name[i]`).
pub fn modes_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<u32>> {
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected a list of mode numbers, got a string"
        )));
    }
    obj.try_iter()
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "{name}: expected a list of mode numbers, got {}",
                type_name(obj)
            ))
        })?
        .enumerate()
        .map(|(i, m)| mode_arg(&m?, &format!("{name}[{i}]")))
        .collect()
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// A faer matrix as a new (rows, cols) float64 numpy array.
pub fn matrix_to_numpy<'py>(py: Python<'py>, m: &Mat<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// A slice as a new 1-D float64 numpy array.
pub fn vector_to_numpy<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    v.to_vec().into_pyarray(py)
}
