"""python-control's calling conventions over the native functions.

``lqr``, ``dlqr``, ``lqe``, ``dlqe``, ``ctrb``, ``obsv``, ``gram`` and
``lsim`` take what python-control's functions of the same name take: a
system object or the matrices, scalars and 1-D arrays where python-control
accepts them, and its keywords (``integral_action=``, ``method=``). The
numerics are the native ones; this module only reads arguments
(docs/coming-from-python-control.md lists each difference that remains).
"""

from __future__ import annotations

from typing import Any, Optional, Tuple

import numpy as np

from . import _native
from .errors import InputError

_SYSTEM_KINDS = (
    "a state-space system: a modalspace StateSpace, a python-control StateSpace, "
    "a SciPy StateSpace or lti"
)


def _is_system(obj: Any) -> bool:
    """Whether `obj` is a system object rather than a matrix."""
    if isinstance(obj, _native.StateSpace):
        return True
    if isinstance(obj, (np.ndarray, list, tuple, int, float, complex)):
        return False
    return all(hasattr(obj, m) for m in "ABCD") or hasattr(obj, "to_ss")


def _as_abcd(
    sys: Any, name: str = "sys", realize: bool = False
) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
    """(A, B, C, D, discrete) of a system object (see ``_timebase``).

    Accepts a modalspace ``StateSpace`` (its control input B, not B_w), a
    python-control ``StateSpace`` and a SciPy ``StateSpace`` (``.A .B .C .D``).
    With ``realize`` (the functions whose result does not depend on the
    choice of states: lsim's outputs, frf) also a transfer function or
    zeros-poles-gain object, through its own package's ``to_ss()``; the
    state-space designs (lqr, lqe, gram, ctrb, obsv) refuse one, as
    python-control does, since their result depends on the realization.
    ``discrete`` is True when the object has a sampling time (``dt`` neither
    None, False nor 0), as python-control's ``isdtime(sys, strict=True)``.
    Anything else is a ``TypeError`` naming `name`: a transfer function is
    converted by its own package first (``control.ss(sys)``).
    """
    if isinstance(sys, _native.StateSpace):
        return sys.A, sys.B, sys.C, sys.D, False
    state_space = all(hasattr(sys, m) for m in "ABCD")
    if not state_space and not (realize and hasattr(sys, "to_ss")):
        raise TypeError(
            f"{name}: expected {_SYSTEM_KINDS}, got {type(sys).__name__}: "
            f"convert a transfer function to the state space of your choice first (control.ss({name}))"
        )
    ss = sys if state_space else sys.to_ss()
    if not all(hasattr(ss, m) for m in "ABCD"):
        raise TypeError(f"{name}: expected {_SYSTEM_KINDS}, got {type(sys).__name__}")
    mats = tuple(np.array(getattr(ss, m), dtype=float, ndmin=2) for m in "ABCD")
    return mats[0], mats[1], mats[2], mats[3], _timebase(sys) == "discrete"


def _timebase(sys: Any) -> str:
    """"continuous", "discrete" or "either" (python-control's dt=None: no
    timebase given). A modalspace StateSpace and a SciPy lti (dt None) are
    continuous; a sampling time (dt True or > 0) is discrete."""
    if isinstance(sys, _native.StateSpace):
        return "continuous"
    dt = getattr(sys, "dt", 0)
    if dt is None:
        return "continuous" if type(sys).__module__.startswith("scipy") else "either"
    return "continuous" if dt is False or dt == 0 else "discrete"


def _matrix(x: Any) -> Any:
    """A scalar or 1-D array as python-control reads it (``ndmin=2``: a row);
    anything numpy cannot read is passed on for the native check to name."""
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        return x
    return a.reshape(1, -1) if a.ndim < 2 else a


def _check_method(method: Optional[str]) -> None:
    """python-control's ``method=`` chooses its backend; modalspace has one."""
    if method not in (None, "scipy"):
        raise InputError(
            f'method: modalspace has one solver; expected None or "scipy" '
            f"(python-control's names for it), got {method!r}"
        )


def _split(args: tuple, func: str, per_system: str, per_matrix: str, n_sys: int, n_mat: int):
    """(matrices taken from the system or the first arguments, the rest,
    discrete): `n_sys` system matrices in the system form, `n_mat`
    positional matrices otherwise."""
    if not args:
        raise TypeError(f"{func}: not enough input arguments: expected {per_system} or {per_matrix}")
    if _is_system(args[0]):
        a, b, c, _, discrete = _as_abcd(args[0])
        return (a, b, c)[:n_sys], args[1:], discrete
    if len(args) < n_mat:
        raise TypeError(f"{func}: not enough input arguments: expected {per_system} or {per_matrix}")
    return tuple(_matrix(m) for m in args[:n_mat]), args[n_mat:], False


def _weights(func: str, rest: tuple, names: Tuple[str, str, str]):
    if len(rest) < 2:
        raise TypeError(f"{func}: not enough input arguments: {names[0]} and {names[1]} are needed")
    if len(rest) > 3:
        raise TypeError(f"{func}: too many positional arguments after {names[1]}: only {names[2]} can follow")
    return [_matrix(w) for w in rest[:2]] + [_matrix(rest[2]) if len(rest) == 3 else None]


def _integral_augment(a: Any, b: Any, integral_action: Any):
    """python-control's integral action: the states z' = C_i x appended."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ci = integral_action
    if not isinstance(ci, np.ndarray) or ci.ndim != 2:
        raise TypeError("integral_action: expected a 2-D numpy array C_i (n_integrators, n_states)")
    if a.ndim != 2 or ci.shape[1] != a.shape[0]:
        raise InputError(f"integral_action: expected {a.shape[0]} columns (one per state), got shape {ci.shape}")
    ni = ci.shape[0]
    a_aug = np.block([[a, np.zeros((a.shape[0], ni))], [ci, np.zeros((ni, ni))]])
    return a_aug, np.vstack([b, np.zeros((ni, b.shape[1]))])


def _regulator(func: str, *args: Any, method: Optional[str], integral_action: Any, discrete_form: bool):
    _check_method(method)
    (a, b), rest, discrete = _split(args, func, "(sys, Q, R[, N])", "(A, B, Q, R[, N])", 2, 2)
    q, r, n = _weights(func, rest, ("Q", "R", "N"))
    if integral_action is not None:
        a, b = _integral_augment(a, b, integral_action)
    solve = _native.dlqr if (discrete or discrete_form) else _native.lqr
    return solve(a, b, q, r, n)


def lqr(*args: Any, method: Optional[str] = None, integral_action: Any = None):
    """lqr(sys, Q, R[, N]) or lqr(A, B, Q, R[, N]) -> (K, S, E)

    python-control's lqr: u = -K x minimises the integral of
    x'Qx + u'Ru + 2x'Nu; S the Riccati solution, E = eig(A - B K). `sys` is
    any system object ``_as_abcd`` takes (a discrete-time one is solved by
    ``dlqr``, as python-control does); Q, R, N scalars or arrays (a scalar
    is a 1x1 matrix). integral_action: C_i (n_i, n), the integrals of C_i x
    appended to the state, Q and R then sized for n + n_i states. method:
    None or "scipy" (modalspace has one solver). A pair with no stabilising
    solution raises ``LinAlgError`` (a ``ComputationError`` that is also
    ``numpy.linalg.LinAlgError``).
    """
    return _regulator("lqr", *args, method=method, integral_action=integral_action, discrete_form=False)


def dlqr(*args: Any, method: Optional[str] = None, integral_action: Any = None):
    """dlqr(dsys, Q, R[, N]) or dlqr(A, B, Q, R[, N]) -> (K, S, E): python-control's dlqr
    (u[k] = -K x[k]; arguments as ``lqr``). A system must be discrete-time."""
    if args and _is_system(args[0]) and _timebase(args[0]) == "continuous":
        raise InputError("dsys: expected a discrete-time system (a sampling time dt); use lqr for continuous time")
    return _regulator("dlqr", *args, method=method, integral_action=integral_action, discrete_form=True)


def _estimator(func: str, *args: Any, method: Optional[str], discrete_form: bool):
    _check_method(method)
    (a, g, c), rest, discrete = _split(args, func, "(sys, QN, RN[, NN])", "(A, G, C, QN, RN[, NN])", 3, 3)
    qn, rn, nn = _weights(func, rest, ("QN", "RN", "NN"))
    solve = _native.dlqe if (discrete or discrete_form) else _native.lqe
    return solve(a, g, c, qn, rn, nn)


def lqe(*args: Any, method: Optional[str] = None):
    """lqe(sys, QN, RN[, NN]) or lqe(A, G, C, QN, RN[, NN]) -> (L, P, E)

    python-control's lqe: the steady-state Kalman gain of x' = Ax + Bu + Gw,
    y = Cx + Du + v with E[ww'] = QN, E[vv'] = RN, E[wv'] = NN; E = eig(A - L C).
    With a system, G is its B (as python-control); a discrete-time system
    is solved by ``dlqe``. Scalars are 1x1 matrices; method as ``lqr``.
    """
    return _estimator("lqe", *args, method=method, discrete_form=False)


def dlqe(*args: Any, method: Optional[str] = None):
    """dlqe(dsys, QN, RN[, NN]) or dlqe(A, G, C, QN, RN[, NN]) -> (L, P, E):
    python-control's dlqe (predictor form). A system must be discrete-time."""
    if args and _is_system(args[0]) and _timebase(args[0]) == "continuous":
        raise InputError("dsys: expected a discrete-time system (a sampling time dt); use lqe for continuous time")
    return _estimator("dlqe", *args, method=method, discrete_form=True)


def _blocks(t: Any, n: int) -> Optional[int]:
    if t is None:
        return None
    if isinstance(t, bool) or not isinstance(t, (int, np.integer)):
        raise TypeError(f"t: expected an integer number of blocks, got {type(t).__name__}")
    if not 1 <= t <= n:
        raise InputError(f"t: expected a number of blocks in 1 ..= {n} (the number of states), got {t}")
    return int(t)


def ctrb(A: Any, B: Any = None, t: Any = None) -> np.ndarray:
    """ctrb(A, B[, t]) or ctrb(sys[, t=...]) -> [B, AB, ..., A^(t-1) B]

    python-control's ctrb: a 1-D B is one column (n, 1); t blocks (default
    n, the number of states; at most n).
    """
    if _is_system(A):
        a, b, _, _, _ = _as_abcd(A)
    else:
        a, b = _matrix(A), B
        if isinstance(b, (list, tuple, np.ndarray)) and np.ndim(b) == 1:
            b = np.asarray(b).reshape(-1, 1)
        b = _matrix(b)
    w = _native.ctrb(a, b)
    k = _blocks(t, np.shape(a)[0])
    return w if k is None else w[:, : k * np.shape(b)[1]]


def obsv(A: Any, C: Any = None, t: Any = None) -> np.ndarray:
    """obsv(A, C[, t]) or obsv(sys[, t=...]) -> [C; CA; ...; C A^(t-1)]

    python-control's obsv: a 1-D C is one row (1, n); t blocks (default n).
    """
    if _is_system(A):
        a, _, c, _, _ = _as_abcd(A)
    else:
        a, c = _matrix(A), _matrix(C)
    w = _native.obsv(a, c)
    k = _blocks(t, np.shape(a)[0])
    return w if k is None else w[: k * np.shape(c)[0], :]


def gram(sys: Any, type: str, *args: Any, discrete: bool = False) -> np.ndarray:
    """gram(sys, type) or gram(A, BC, type, discrete=False) -> W

    python-control's gram: the controllability ("c", from B) or
    observability ("o", from C) Gramian of a stable system, or its upper
    Cholesky factor R with W = R'R ("cf", "of"); a system with a sampling
    time gets the discrete Gramian.
    The matrix form (A, BC, type) is modalspace's own.
    """
    if not _is_system(sys):
        if not args:
            raise TypeError("gram: expected gram(sys, type) or gram(A, BC, type)")
        return _native.gram(sys, type, args[0], discrete=discrete)
    a, b, c, _, discrete = _as_abcd(sys)
    if not isinstance(type, str):
        raise TypeError(f"type: expected a string, got {type.__class__.__name__}")
    bc = c if type.startswith("o") else b
    return _native.gram(a, bc, type, discrete=discrete)


def _squeeze_siso(y: np.ndarray, siso: bool) -> np.ndarray:
    return y[:, 0] if siso else y


def _input_rows(U: Any, n_t: int, m: int) -> Any:
    """U as (n_t, m): a scalar is held for every time and input."""
    if isinstance(U, (int, float, np.number)) or (isinstance(U, np.ndarray) and U.ndim == 0):
        return np.full((n_t, m), float(U))
    return U


def _initial(X0: Any, n: int) -> Any:
    if X0 is None:
        return None
    if isinstance(X0, (int, float, np.number)) or (isinstance(X0, np.ndarray) and X0.ndim == 0):
        return np.full(n, float(X0))
    return np.asarray(X0).reshape(-1) if isinstance(X0, (list, tuple, np.ndarray)) else X0


def lsim(*args: Any, X0: Any = None, method: str = "foh", **kw: Any):
    """lsim(sys, U=0, T=None, X0=0) or lsim(A, B, C, D, U, T, *, X0=None) -> (yout, T, xout)

    control.matlab.lsim's layout: yout (n_t, p) ((n_t,) for one input and
    one output), T (n_t,) s, xout (n_t, n). U (n_t, m), a 1-D U for one input
    or a scalar held constant, sampled at the equally spaced times T (s)
    and interpolated linearly between them; X0 is the state at T[0]
    (python-control's convention; modalspace.signal.lsim is SciPy's, X0 at
    t = 0). method: "foh" (default, exact for the interpolated input),
    "zoh" (each sample held), "ode1" ... "ode8"/"rk4" (fixed-step
    integrators). A discrete-time system is refused (InputError).
    """
    if args and _is_system(args[0]):
        names = ("U", "T", "X0")
        if len(args) > 4:
            raise TypeError("lsim: expected lsim(sys, U=0, T=None, X0=0)")
        given = dict(zip(names, args[1:]))
        for k in kw:
            if k not in names[:2] or k in given:
                raise TypeError(f"lsim: unrecognized keyword {k!r} (or given twice)")
        given.update(kw)
        if X0 is not None:
            given["X0"] = X0
        a, b, c, d, discrete = _as_abcd(args[0], realize=True)
        if discrete:
            raise InputError("sys: a discrete-time system; lsim simulates continuous-time systems")
        if given.get("T") is None:
            raise InputError("T: the times are needed for a continuous-time system")
        U, T, x0 = given.get("U", 0.0), given["T"], given.get("X0")
    else:
        if kw or len(args) != 6:
            raise TypeError("lsim: expected lsim(sys, U, T, X0) or lsim(A, B, C, D, U, T, *, X0=None)")
        a, b, c, d, U, T = args
        x0 = X0
    t = np.asarray(T, dtype=float).reshape(-1) if isinstance(T, (list, tuple, np.ndarray)) else T
    n_t = np.size(t)
    m, n = np.shape(_matrix(b))[1], np.shape(_matrix(a))[0]
    y, x = _native.lsim(
        _matrix(a), _matrix(b), _matrix(c), _matrix(d), _input_rows(U, n_t, m), t, X0=_initial(x0, n), method=method
    )
    return _squeeze_siso(y, m == 1 and y.shape[1] == 1), t, x
