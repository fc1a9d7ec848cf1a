"""pytest plugin for a child run of a peer's own test file with modalspace's functions substituted.

Loaded by tests/python/test_peer_suites.py as ``-p plugin`` (this folder on
PYTHONPATH). The environment names the table (MODALSPACE_PEER_TABLE, a key
of TABLES) and the JSON file the outcomes go to (MODALSPACE_PEER_OUT). With
MODALSPACE_PEER_BASELINE=1 nothing is substituted (the peer's own timing).

After collection, each name of the table is replaced by modalspace's
function: in the test module's globals, in the peer namespaces the tests
call through (``control.lqr``), and in parametrized arguments that hold the
peer's function object. Only those names: the peer's internals (its ss(),
its StateSpace) stay its own. python-control's exception classes that the
tests expect are read as the builtin classes they derive from, the classes
modalspace's convention promises (ControlDimension -> ValueError,
ControlArgument -> TypeError); message patterns (``match=``) stay theirs. Each substitute counts its calls per test, so
a test that calls none of them is recorded as "unexercised", not as a pass.
"""

from __future__ import annotations

import functools
import json
import os
import time
from typing import Any, Callable, Dict

import numpy as np
import pytest

import modalspace as ms
import modalspace.signal as ms_signal

_current = {"id": None}
_calls: Dict[str, int] = {}
_results: Dict[str, Dict[str, Any]] = {}


def _counted(f: Callable) -> Callable:
    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        if _current["id"] is not None:
            _calls[_current["id"]] = _calls.get(_current["id"], 0) + 1
        return f(*args, **kwargs)

    return wrapper


def forced_response_layout(sys, T=None, U=0.0, X0=0.0, return_x=None, **kw):
    """python-control's forced_response layout over ms.lsim (control.matlab.lsim's layout):
    U (m, n_t) in, (T, y (p, n_t)[, x (n, n_t)]) out, squeezed for SISO as forced_response
    squeezes. The keywords ms.lsim does not take (transpose, squeeze, params,
    interpolate) are refused, so those cases are reported, never passed silently."""
    layout = sorted(set(kw) & {"transpose", "squeeze", "params", "interpolate"})
    if layout:
        raise NotImplementedError(f"forced_response keywords modalspace does not take: {layout}")
    u = np.asarray(U, dtype=float)
    u = u if u.ndim == 0 else (u.reshape(-1) if u.ndim == 1 else u.T)
    y, t, x = ms.lsim(sys, u, T, X0, **kw)
    y = y if y.ndim == 1 else y.T
    return (t, y, x.T) if return_x else (t, y)


def _modalspace_linalg() -> Dict[str, Callable]:
    """SciPy-named matrix equations, when this build has modalspace.linalg."""
    try:
        import modalspace.linalg as ms_linalg  # noqa: F401  (the matrix-equations branch)
    except ImportError:
        return {}
    names = [
        "solve_continuous_are",
        "solve_discrete_are",
        "solve_continuous_lyapunov",
        "solve_discrete_lyapunov",
        "solve_lyapunov",
        "solve_sylvester",
    ]
    return {n: getattr(ms_linalg, n) for n in names if hasattr(ms_linalg, n)}


def _control_names(*names: str) -> Dict[str, Callable]:
    return {n: getattr(ms, n) for n in names if hasattr(ms, n)}


# Per peer file: name -> modalspace function. The namespaces are patched by
# attribute name where they have it.
_CONTROL = ("lqr", "dlqr", "lqe", "dlqe", "ctrb", "obsv", "gram", "place", "care", "dare", "lyap", "dlyap")
TABLES: Dict[str, Callable[[], Dict[str, Callable]]] = {
    "scipy_solvers": _modalspace_linalg,
    "scipy_ltisys": lambda: {"lsim": ms_signal.lsim, "place_poles": ms_signal.place_poles},
    "control_mateqn": lambda: _control_names("care", "dare", "lyap", "dlyap"),
    "control_statefbk": lambda: _control_names(*_CONTROL),
    "control_stochsys": lambda: _control_names("lqe", "dlqe"),
    "control_timeresp": lambda: {"forced_response": forced_response_layout},
}
_NAMESPACES = {
    "scipy_solvers": ["scipy.linalg"],
    "scipy_ltisys": [],
    "control_mateqn": ["control"],
    "control_statefbk": ["control"],
    "control_stochsys": ["control"],
    "control_timeresp": ["control"],
}


# python-control's exception classes -> the builtin class each derives from.
_EXCEPTIONS = {"ControlDimension": ValueError, "ControlArgument": TypeError}


def _substitute(session: pytest.Session) -> None:
    table = os.environ["MODALSPACE_PEER_TABLE"]
    subs: Dict[str, Any] = {n: _counted(f) for n, f in TABLES[table]().items()}
    if table.startswith("control_"):
        subs.update(_EXCEPTIONS)
    originals: Dict[int, Callable] = {}
    modules = {id(item.module): item.module for item in session.items if getattr(item, "module", None)}
    targets = list(modules.values()) + [__import__(ns, fromlist=["_"]) for ns in _NAMESPACES[table]]
    for target in targets:
        for name, f in subs.items():
            peer = getattr(target, name, None)
            if peer is not None:
                originals[id(peer)] = f
                setattr(target, name, f)
    for item in session.items:
        params = getattr(getattr(item, "callspec", None), "params", {})
        for k, v in params.items():
            if callable(v) and id(v) in originals:
                params[k] = originals[id(v)]


def pytest_collection_finish(session: pytest.Session) -> None:
    if os.environ.get("MODALSPACE_PEER_BASELINE") != "1":
        _substitute(session)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    _current["id"] = item.nodeid
    start = time.perf_counter()
    yield
    _results.setdefault(item.nodeid, {})["seconds"] = time.perf_counter() - start
    _current["id"] = None


def pytest_runtest_logreport(report) -> None:
    r = _results.setdefault(report.nodeid, {"outcome": "passed"})
    if report.failed:
        r["outcome"] = "failed"
        lines = (report.longreprtext or "").splitlines()
        errors = [ln[1:].strip() for ln in lines if ln.startswith("E ")]
        r["message"] = (errors[:2] or lines[-1:])
    elif report.skipped and r.get("outcome") != "failed":
        r["outcome"] = "skipped"
    if hasattr(report, "wasxfail"):
        r["outcome"] = "xfailed" if report.skipped else "xpassed"


def pytest_sessionfinish(session, exitstatus) -> None:
    for nodeid, r in _results.items():
        r["calls"] = _calls.get(nodeid, 0)
    with open(os.environ["MODALSPACE_PEER_OUT"], "w") as f:
        json.dump(_results, f, indent=1, sort_keys=True)
