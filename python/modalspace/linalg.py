"""Matrix equations with SciPy's names, signatures and returns.

``from modalspace.linalg import solve_continuous_are`` gives the same call as
``scipy.linalg.solve_continuous_are``, solved by modalspace's Rust core:

* ``solve_continuous_are(a, b, q, r, e=None, s=None, balanced=True)``:
  ``A'XE + E'XA - (E'XB + S) R^-1 (B'XE + S') + Q = 0``;
* ``solve_discrete_are(a, b, q, r, e=None, s=None, balanced=True)``:
  ``A'XA - E'XE - (A'XB + S) (R + B'XB)^-1 (B'XA + S') + Q = 0``
  (``r`` need not be positive definite, only ``R + B'XB`` at the solution);
* ``solve_continuous_lyapunov(a, q)``: ``A X + X A' = Q``;
* ``solve_discrete_lyapunov(a, q, method=None)``: ``A X A' - X + Q = 0``;
* ``solve_sylvester(a, b, q)``: ``A X + X B = Q``.

Each returns X alone, as SciPy does. ``balanced`` switches modalspace's
balancing on or off (symplectic balancing and a scalar scaling on the
Hamiltonian routes, a power-of-two row and column scaling on the extended
pencil that ``e`` or a singular ``r`` select); the solution is the same up to
rounding. ``method`` of ``solve_discrete_lyapunov`` (SciPy's ``'direct'`` or
``'bilinear'``) is accepted and ignored: the equation is always solved by
Bartels-Stewart on the real Schur form. The solvers are real-only: complex
input is a ``TypeError``. Errors are modalspace's ``InputError`` (bad
arguments, named as here) and ``ComputationError`` (no stabilising solution).
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import numpy.typing as npt

from . import _native
from .errors import InputError

__all__ = [
    "solve_continuous_are",
    "solve_discrete_are",
    "solve_continuous_lyapunov",
    "solve_discrete_lyapunov",
    "solve_sylvester",
]


def solve_continuous_are(
    a: npt.ArrayLike,
    b: npt.ArrayLike,
    q: npt.ArrayLike,
    r: npt.ArrayLike,
    e: Optional[npt.ArrayLike] = None,
    s: Optional[npt.ArrayLike] = None,
    balanced: bool = True,
) -> npt.NDArray[np.float64]:
    """The stabilising X of the (generalized) continuous-time ARE."""
    return _native._solve_are(a, b, q, r, e, s, bool(balanced), False)


def solve_discrete_are(
    a: npt.ArrayLike,
    b: npt.ArrayLike,
    q: npt.ArrayLike,
    r: npt.ArrayLike,
    e: Optional[npt.ArrayLike] = None,
    s: Optional[npt.ArrayLike] = None,
    balanced: bool = True,
) -> npt.NDArray[np.float64]:
    """The stabilising X of the (generalized) discrete-time ARE."""
    return _native._solve_are(a, b, q, r, e, s, bool(balanced), True)


def solve_continuous_lyapunov(a: npt.ArrayLike, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """X with A X + X A' = Q (SciPy's sign)."""
    return _native._solve_lyapunov("continuous", a, q)


def solve_discrete_lyapunov(
    a: npt.ArrayLike, q: npt.ArrayLike, method: Optional[str] = None
) -> npt.NDArray[np.float64]:
    """X with A X A' - X + Q = 0; ``method`` is accepted and ignored."""
    if method not in (None, "direct", "bilinear"):
        raise InputError(f"`method`: unknown {method!r}, expected None, 'direct' or 'bilinear'")
    return _native._solve_lyapunov("discrete", a, q)


def solve_sylvester(a: npt.ArrayLike, b: npt.ArrayLike, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """X with A X + X B = Q."""
    return _native._solve_lyapunov("sylvester", a, q, b)
