"""SciPy's calling conventions: ``lsim`` and ``place_poles`` as ``scipy.signal`` has them.

``modalspace.lsim`` follows python-control (X0 at T[0], returns
``(yout, T, xout)``); :func:`lsim` here follows ``scipy.signal.lsim`` (X0 at
t = 0, returns ``(T, yout, xout)``, squeezed). :func:`place_poles` returns
what ``scipy.signal.place_poles`` returns. The numerics are modalspace's
(docs/coming-from-python-control.md lists the differences).
"""

from __future__ import annotations

import warnings
from types import SimpleNamespace
from typing import Any

import numpy as np

from . import _native
from ._conventions import _as_abcd
from .errors import InputError

__all__ = ["lsim", "place_poles"]


def _system(system: Any):
    """(A, B, C, D) of a SciPy-style system: an lti/StateSpace object (or
    any system ``modalspace.lqr`` takes) or a tuple (A, B, C, D)."""
    if isinstance(system, tuple):
        if len(system) != 4:
            raise TypeError(
                f"system: expected a state-space tuple (A, B, C, D), got a tuple of {len(system)}: "
                "pass a transfer function as scipy.signal.lti(*system)"
            )
        a, b, c, d = (np.array(m, dtype=float, ndmin=2) for m in system)
        if c.shape[1] != a.shape[0] and c.size == a.shape[0]:
            c = c.reshape(1, -1)
        return a, b, c, d
    a, b, c, d, discrete = _as_abcd(system, "system", realize=True)
    if discrete:
        raise InputError("system: a discrete-time system; lsim simulates continuous-time systems")
    return a, b, c, d


def lsim(system: Any, U: Any, T: Any, X0: Any = None, interp: bool = True):
    """lsim(system, U, T, X0=None, interp=True) -> (T, yout, xout)

    ``scipy.signal.lsim``: the response of a continuous-time system to U
    ((n_t, m), 1-D for one input, None for no input) at the equally spaced
    times T (s, T[0] >= 0), linearly interpolated between samples
    (interp=True, exact "foh") or held (interp=False, "zoh"). X0 is the state
    at t = 0: for T[0] > 0 the free response carries it to T[0]. yout and
    xout are squeezed as SciPy squeezes them.
    """
    a, b, c, d = _system(system)
    t = np.asarray(T, dtype=float)
    if t.ndim != 1:
        raise InputError(f"T: expected a 1-D array of times, got shape {t.shape}")
    n, m = a.shape[0], b.shape[1]
    u = np.zeros((t.size, m)) if U is None else U
    x0 = None if X0 is None else np.asarray(X0, dtype=float).reshape(-1)
    if t.size and t[0] < 0:
        raise InputError(f"T: the initial time must be >= 0 (X0 is the state at t = 0), got T[0] = {t[0]}")
    if t.size and t[0] > 0 and x0 is not None:
        # The free response from t = 0 to T[0]: exact for a zero input.
        _, x_free = _native.lsim(a, b, c, d, np.zeros((2, m)), [0.0, t[0]], X0=x0, method="foh")
        x0 = x_free[-1]
    y, x = _native.lsim(a, b, c, d, u, t, X0=x0 if x0 is not None else np.zeros(n), method="foh" if interp else "zoh")
    return t, np.squeeze(y), np.squeeze(x)


def _match_columns(computed: np.ndarray, values: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """The columns of `vectors` reordered so column i belongs to computed[i]."""
    free = list(range(values.size))
    cols = []
    for p in computed:
        j = min(free, key=lambda k: abs(values[k] - p))
        free.remove(j)
        cols.append(vectors[:, j])
    return np.stack(cols, axis=1) if cols else vectors


def place_poles(A: Any, B: Any, poles: Any, method: str = "YT", rtol: float = 1e-3, maxiter: int = 30):
    """place_poles(A, B, poles, method="YT", rtol=1e-3, maxiter=30) -> result

    ``scipy.signal.place_poles``: K with eig(A - B K) = poles. The result has
    ``gain_matrix`` K (m, n), ``computed_poles`` (eig(A - B K), matched to
    ``requested_poles``), ``requested_poles``, ``X`` (unit eigenvectors of
    A - B K, column i for computed_poles[i]), ``rtol`` (relative change of
    |det X| over the last sweep; 0 for one input) and ``nb_iter`` (sweeps;
    0 for one input). method "YT" or "KNV0": both run modalspace's KNV
    method-0 sweeps (complex poles included). rtol (0, 1] stops the sweeps,
    maxiter >= 1 caps them; not converging within maxiter warns (UserWarning)
    as SciPy does. An uncontrollable pair, a pole repeated more often than
    rank B, or poles not closed under conjugation raise InputError
    (a ValueError).
    """
    if method not in ("YT", "KNV0"):
        raise InputError(f'method: expected "YT" or "KNV0", got {method!r}')
    if not (0 < rtol <= 1):
        raise InputError(f"rtol: expected a tolerance in (0, 1], got {rtol!r}")
    if isinstance(maxiter, bool) or not isinstance(maxiter, (int, np.integer)) or maxiter < 1:
        raise InputError(f"maxiter: expected an integer >= 1, got {maxiter!r}")
    requested = np.asarray(poles)
    if requested.ndim != 1:
        raise InputError(f"poles: expected a 1-D array, got shape {requested.shape}")
    d = _native.place_poles(A, B, requested, rtol=rtol, maxiter=maxiter)
    k = d["gain_matrix"]
    a, b = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    values, vectors = np.linalg.eig(a - b @ k)
    computed = d["computed_poles"]
    if np.all(np.asarray(computed).imag == 0):
        computed = np.asarray(computed).real
    if d["nb_iter"] == maxiter and d["rtol"] > rtol:
        warnings.warn(
            "Convergence was not reached after maxiter iterations. "
            f"You asked for a tolerance of {rtol}, we got {d['rtol']}.",
            UserWarning,
            stacklevel=2,
        )
    return SimpleNamespace(
        gain_matrix=k,
        computed_poles=computed,
        requested_poles=requested,
        X=_match_columns(np.asarray(d["computed_poles"]), values, vectors),
        rtol=d["rtol"],
        nb_iter=d["nb_iter"],
    )
