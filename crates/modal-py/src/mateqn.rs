//! Matrix equations for Python in the peers' forms: python-control's
//! `care`, `dare`, `lyap`, `dlyap` and `gram` (signatures, argument names
//! and returns of `control.mateqn`), and the natives behind
//! `modalspace.linalg`, SciPy's `solve_continuous_are`,
//! `solve_discrete_are`, `solve_continuous_lyapunov`,
//! `solve_discrete_lyapunov` and `solve_sylvester`.

use crate::convert::{core_error, f64_matrix, linalg_error, matrix_to_numpy, parse_name};
use crate::design::complex_to_numpy;
use faer::Mat;
use modal_core::analysis::gramian::{dgram, gram as core_gram, GramKind};
use modal_core::design::riccati::{care_general, dare_general, CareMethod, RiccatiError, RiccatiSettings};
use modal_core::error::ArgumentError;
use modal_core::linalg::{self, check_symmetric, LinalgError};
use numpy::PyArray2;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyAny;

/// A matrix argument as python-control takes it (`np.array(x, ndmin=2)`:
/// a scalar is 1 x 1, a 1-D array one row). Complex input is a `TypeError`
/// saying the solvers are real-only.
fn matrix_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Mat<f64>> {
    let np = obj.py().import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj,))
        .map_err(|_| PyTypeError::new_err(format!("{name}: expected a real numeric array")))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind == "c" {
        return Err(PyTypeError::new_err(format!(
            "{name}: complex matrices are not supported: the Riccati and Lyapunov solvers of modalspace are \
             real-only (pass the real data, or use scipy.linalg for complex equations)"
        )));
    }
    f64_matrix(&np.call_method1("atleast_2d", (arr,))?, name)
}

/// An optional [`matrix_arg`].
fn opt_matrix_arg(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<Mat<f64>>> {
    obj.map(|o| matrix_arg(o, name)).transpose()
}

/// The argument names of a front end, in the core's order `a, b, q, r, s,
/// e` (Riccati) or `a, b, c, q, e` (Lyapunov and Sylvester: the core's `b`
/// is python-control's `Q` in `lyap(A, Q, C)`).
struct Names(&'static [(&'static str, &'static str)]);

const CONTROL_RICCATI: Names = Names(&[
    ("a", "A"),
    ("b", "B"),
    ("q", "Q"),
    ("r", "R"),
    ("s", "S"),
    ("e", "E"),
    ("r + b'xb", "R + B'XB"),
]);
const SCIPY: Names = Names(&[]);
const CONTROL_LYAPUNOV: Names = Names(&[("a", "A"), ("b", "Q"), ("c", "C"), ("q", "Q"), ("e", "E")]);
const SCIPY_SYLVESTER: Names = Names(&[("c", "q")]);

impl Names {
    /// The user's name of the core's argument `arg` (unchanged if unknown).
    fn of(&self, arg: &str) -> &'static str {
        self.0
            .iter()
            .find(|(core, _)| *core == arg)
            .map_or("", |(_, user)| user)
    }

    fn argument(&self, e: ArgumentError) -> ArgumentError {
        match self.of(e.arg()) {
            "" => e,
            user => e.with_arg(user),
        }
    }

    fn linalg(&self, e: LinalgError) -> LinalgError {
        match e {
            LinalgError::Argument(a) => LinalgError::Argument(self.argument(a)),
            other => other,
        }
    }

    fn riccati(&self, e: RiccatiError) -> RiccatiError {
        let rename = |arg: &'static str| match self.of(arg) {
            "" => arg,
            user => user,
        };
        match e {
            RiccatiError::Linalg(l) => RiccatiError::Linalg(self.linalg(l)),
            RiccatiError::NotPositiveDefinite { arg } => RiccatiError::NotPositiveDefinite { arg: rename(arg) },
            RiccatiError::Singular { arg, rcond } => RiccatiError::Singular {
                arg: rename(arg),
                rcond,
            },
            other => other,
        }
    }
}

/// The Riccati settings of `method` (python-control's `None`, `'scipy'`,
/// `'slycot'`: our default chain; or one of ours by name) and
/// `stabilizing`.
fn settings(py: Python<'_>, method: Option<&str>, stabilizing: bool, balance: bool) -> PyResult<RiccatiSettings> {
    let method = match method {
        None | Some("scipy") | Some("slycot") => CareMethod::Auto,
        Some(m) => parse_name::<CareMethod>(py, "method", m).map_err(|_| {
            core_error(
                py,
                &ArgumentError::unknown_name(
                    "method",
                    m,
                    &["scipy", "slycot", "auto", "schur", "eigen-newton", "doubling", "pencil"],
                ),
            )
        })?,
    };
    Ok(RiccatiSettings {
        method,
        stabilizing,
        balance,
        ..RiccatiSettings::default()
    })
}

/// `method` of `lyap` / `dlyap`: python-control's names only (one solver).
fn lyapunov_method(py: Python<'_>, method: Option<&str>) -> PyResult<()> {
    match method {
        None | Some("scipy") | Some("slycot") => Ok(()),
        Some(m) => Err(core_error(
            py,
            &ArgumentError::unknown_name("method", m, &["scipy", "slycot"]),
        )),
    }
}

/// The Riccati arguments converted: `A, B, Q, R` (identity if `None`),
/// `S`, `E`.
type RiccatiArgs = (
    Mat<f64>,
    Mat<f64>,
    Mat<f64>,
    Mat<f64>,
    Option<Mat<f64>>,
    Option<Mat<f64>>,
);

fn riccati_args(
    [a, b, q]: [&Bound<'_, PyAny>; 3],
    [r, s, e]: [Option<&Bound<'_, PyAny>>; 3],
    names: [&str; 6],
) -> PyResult<RiccatiArgs> {
    let (a, b, q) = (
        matrix_arg(a, names[0])?,
        matrix_arg(b, names[1])?,
        matrix_arg(q, names[2])?,
    );
    let r = match r {
        Some(r) => matrix_arg(r, names[3])?,
        None => Mat::identity(b.ncols(), b.ncols()),
    };
    Ok((a, b, q, r, opt_matrix_arg(s, names[4])?, opt_matrix_arg(e, names[5])?))
}

/// Solves the continuous or discrete generalized equation with the GIL
/// released; errors renamed to the front end's names.
fn solve_riccati(
    py: Python<'_>,
    args: &RiccatiArgs,
    discrete: bool,
    settings: &RiccatiSettings,
    names: &Names,
) -> PyResult<modal_core::design::RiccatiSolution> {
    let (a, b, q, r, s, e) = args;
    let solver = if discrete { dare_general } else { care_general };
    py.detach(|| {
        solver(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            s.as_ref().map(|m| m.as_ref()),
            e.as_ref().map(|m| m.as_ref()),
            settings,
        )
    })
    .map_err(|err| linalg_error(py, &names.riccati(err)))
}

type Xlg<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyAny>, Bound<'py, PyArray2<f64>>);

fn xlg<'py>(py: Python<'py>, sol: &modal_core::design::RiccatiSolution) -> PyResult<Xlg<'py>> {
    Ok((
        matrix_to_numpy(py, &sol.x),
        complex_to_numpy(py, &sol.closed_loop_eigs)?,
        matrix_to_numpy(py, &sol.gain),
    ))
}

/// care(A, B, Q, R=None, S=None, E=None, *, stabilizing=True, method=None) -> (X, L, G)
///
/// python-control's care: the stabilising solution X of
/// A'XE + E'XA - (E'XB + S) R^-1 (B'XE + S') + Q = 0 (E = I and S = 0 when
/// omitted, R = I when None), the closed-loop eigenvalues L (of A - B G,
/// generalized with respect to E) and the gain G = R^-1 (B'XE + S').
/// stabilizing=False returns the anti-stabilising solution. method: None,
/// 'scipy' or 'slycot' (our default chain), or 'auto', 'schur',
/// 'eigen-newton', 'doubling', 'pencil'. Scalars and 1-D arrays are taken
/// as python-control takes them; complex input is a TypeError.
#[pyfunction]
#[pyo3(signature = (A, B, Q, R=None, S=None, E=None, *, stabilizing=true, method=None))]
#[allow(non_snake_case)]
pub fn care<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: Option<&Bound<'py, PyAny>>,
    S: Option<&Bound<'py, PyAny>>,
    E: Option<&Bound<'py, PyAny>>,
    stabilizing: bool,
    method: Option<&str>,
) -> PyResult<Xlg<'py>> {
    let st = settings(py, method, stabilizing, true)?;
    let args = riccati_args([A, B, Q], [R, S, E], ["A", "B", "Q", "R", "S", "E"])?;
    xlg(py, &solve_riccati(py, &args, false, &st, &CONTROL_RICCATI)?)
}

/// dare(A, B, Q, R=None, S=None, E=None, *, stabilizing=True, method=None) -> (X, L, G)
///
/// python-control's dare: the stabilising solution X of
/// A'XA - E'XE - (A'XB + S) (B'XB + R)^-1 (B'XA + S') + Q = 0, L the
/// closed-loop eigenvalues (of A - B G, generalized with respect to E),
/// G = (B'XB + R)^-1 (B'XA + S'). R need not be positive definite (only
/// R + B'XB at the solution). Other arguments as care.
#[pyfunction]
#[pyo3(signature = (A, B, Q, R=None, S=None, E=None, *, stabilizing=true, method=None))]
#[allow(non_snake_case)]
pub fn dare<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: Option<&Bound<'py, PyAny>>,
    S: Option<&Bound<'py, PyAny>>,
    E: Option<&Bound<'py, PyAny>>,
    stabilizing: bool,
    method: Option<&str>,
) -> PyResult<Xlg<'py>> {
    let st = settings(py, method, stabilizing, true)?;
    let args = riccati_args([A, B, Q], [R, S, E], ["A", "B", "Q", "R", "S", "E"])?;
    xlg(py, &solve_riccati(py, &args, true, &st, &CONTROL_RICCATI)?)
}

/// The SciPy Riccati entries (`modalspace.linalg.solve_continuous_are`
/// and `solve_discrete_are`): X only, SciPy's argument names; `balanced`
/// switches our balancing (symplectic balancing and scaling of the
/// Hamiltonian routes, the row and column scaling of the pencil).
#[pyfunction]
#[pyo3(signature = (a, b, q, r, e, s, balanced, discrete))]
pub fn _solve_are<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    r: &Bound<'py, PyAny>,
    e: Option<&Bound<'py, PyAny>>,
    s: Option<&Bound<'py, PyAny>>,
    balanced: bool,
    discrete: bool,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let st = settings(py, None, true, balanced)?;
    let args = riccati_args([a, b, q], [Some(r), s, e], ["a", "b", "q", "r", "s", "e"])?;
    Ok(matrix_to_numpy(py, &solve_riccati(py, &args, discrete, &st, &SCIPY)?.x))
}

/// Runs a Lyapunov-type solve with the GIL released, errors renamed.
fn solve_linalg(
    py: Python<'_>,
    names: &Names,
    solve: impl FnOnce() -> Result<Mat<f64>, LinalgError> + Send,
) -> PyResult<Mat<f64>> {
    py.detach(solve).map_err(|e| linalg_error(py, &names.linalg(e)))
}

/// `lyap` and `dlyap`: the Lyapunov, Sylvester or descriptor form by
/// which of `C` and `E` is given.
fn lyapunov<'py>(
    py: Python<'py>,
    [a, q]: [&Bound<'py, PyAny>; 2],
    [c, e]: [Option<&Bound<'py, PyAny>>; 2],
    method: Option<&str>,
    discrete: bool,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    lyapunov_method(py, method)?;
    let (a, q) = (matrix_arg(a, "A")?, matrix_arg(q, "Q")?);
    let (c, e) = (opt_matrix_arg(c, "C")?, opt_matrix_arg(e, "E")?);
    let symmetric_q = || check_symmetric(q.as_ref(), "Q").map_err(|err| core_error(py, &err));
    let names = &CONTROL_LYAPUNOV;
    let x = match (c, e) {
        (None, None) => {
            symmetric_q()?;
            let solver = if discrete { linalg::dlyap } else { linalg::lyap };
            solve_linalg(py, names, || solver(a.as_ref(), q.as_ref()))?
        }
        (Some(c), None) => {
            let solver = if discrete {
                linalg::dsylvester
            } else {
                linalg::sylvester
            };
            solve_linalg(py, names, || solver(a.as_ref(), q.as_ref(), c.as_ref()))?
        }
        (None, Some(e)) => {
            symmetric_q()?;
            let solver = if discrete {
                linalg::dlyap_descriptor
            } else {
                linalg::lyap_descriptor
            };
            solve_linalg(py, names, || solver(a.as_ref(), q.as_ref(), e.as_ref()))?
        }
        (Some(_), Some(_)) => {
            return Err(core_error(
                py,
                &ArgumentError::out_of_range(
                    "E",
                    "given together with C",
                    "C (the Sylvester equation) or E (the descriptor equation), not both",
                ),
            ))
        }
    };
    Ok(matrix_to_numpy(py, &x))
}

/// lyap(A, Q, C=None, E=None, *, method=None) -> X
///
/// python-control's lyap: A X + X A' + Q = 0 (Q symmetric); with C the
/// Sylvester equation A X + X Q + C = 0; with E the descriptor equation
/// A X E' + E X A' + Q = 0 (E nonsingular). method: None, 'scipy' or
/// 'slycot' (one solver: Bartels-Stewart on real Schur forms).
#[pyfunction]
#[pyo3(signature = (A, Q, C=None, E=None, *, method=None))]
#[allow(non_snake_case)]
pub fn lyap<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    C: Option<&Bound<'py, PyAny>>,
    E: Option<&Bound<'py, PyAny>>,
    method: Option<&str>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    lyapunov(py, [A, Q], [C, E], method, false)
}

/// dlyap(A, Q, C=None, E=None, *, method=None) -> X
///
/// python-control's dlyap: A X A' - X + Q = 0 (Q symmetric); with C the
/// Sylvester form A X Q' - X + C = 0; with E the descriptor form
/// A X A' - E X E' + Q = 0 (E nonsingular).
#[pyfunction]
#[pyo3(signature = (A, Q, C=None, E=None, *, method=None))]
#[allow(non_snake_case)]
pub fn dlyap<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    C: Option<&Bound<'py, PyAny>>,
    E: Option<&Bound<'py, PyAny>>,
    method: Option<&str>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    lyapunov(py, [A, Q], [C, E], method, true)
}

/// The SciPy Lyapunov and Sylvester entries (`modalspace.linalg`), SciPy's
/// signs: `kind` "continuous" solves a X + X a' = q, "discrete"
/// a X a' - X + q = 0, "sylvester" a X + X b = q.
#[pyfunction]
#[pyo3(signature = (kind, a, q, b=None))]
pub fn _solve_lyapunov<'py>(
    py: Python<'py>,
    kind: &str,
    a: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    b: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, q) = (matrix_arg(a, "a")?, matrix_arg(q, "q")?);
    let mq = -&q;
    let x = match (kind, b) {
        ("continuous", _) => solve_linalg(py, &SCIPY, || linalg::lyap(a.as_ref(), mq.as_ref()))?,
        ("discrete", _) => solve_linalg(py, &SCIPY, || linalg::dlyap(a.as_ref(), q.as_ref()))?,
        ("sylvester", Some(b)) => {
            let b = matrix_arg(b, "b")?;
            solve_linalg(py, &SCIPY_SYLVESTER, || {
                linalg::sylvester(a.as_ref(), b.as_ref(), mq.as_ref())
            })?
        }
        (k, _) => {
            return Err(core_error(
                py,
                &ArgumentError::unknown_name("kind", k, &["continuous", "discrete", "sylvester"]),
            ))
        }
    };
    Ok(matrix_to_numpy(py, &x))
}

/// gram(A, BC, type, *, discrete=False) -> W
///
/// The controllability ('c', pass B) or observability ('o', pass C)
/// Gramian of a stable system, or its upper triangular Cholesky factor R
/// with W = R' R ('cf', 'of'; python-control's convention). discrete=True:
/// the discrete-time Gramian (A X A' - X + B B' = 0).
#[pyfunction]
#[pyo3(signature = (A, BC, r#type, *, discrete=false))]
#[allow(non_snake_case)]
pub fn gram<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    BC: &Bound<'py, PyAny>,
    r#type: &str,
    discrete: bool,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let kind = match r#type {
        "c" => GramKind::Controllability,
        "o" => GramKind::Observability,
        "cf" => GramKind::ControllabilityFactor,
        "of" => GramKind::ObservabilityFactor,
        t => {
            return Err(core_error(
                py,
                &ArgumentError::unknown_name("type", t, &["c", "o", "cf", "of"]),
            ))
        }
    };
    let (a, bc) = (f64_matrix(A, "A")?, f64_matrix(BC, "BC")?);
    let solver = if discrete { dgram } else { core_gram };
    let w = py
        .detach(|| solver(a.as_ref(), bc.as_ref(), kind))
        .map_err(|e| linalg_error(py, &e))?;
    Ok(matrix_to_numpy(py, &w))
}
